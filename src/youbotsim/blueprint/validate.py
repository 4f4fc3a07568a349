"""Validation of a :class:`~youbotsim.blueprint.model.Blueprint`, in this order: part-type
values, unique ids, each part's type, pose and references, cycles in G_p, G_r and G_p ∪ G_r,
then (optionally) the geometry: no part below the ground, no overlaps, none floating, every
part it rests on listed in ``depends_on``.

The first problem found raises :class:`~youbotsim.errors.BlueprintError` naming the part and
the field.
"""

from __future__ import annotations

import difflib
import math
from typing import Any, Mapping

from youbotsim.blueprint.geometry import part_box, support_relations
from youbotsim.blueprint.graphs import find_cycle
from youbotsim.blueprint.model import Blueprint, Part, PartType
from youbotsim.blueprint.yaml_source import describe, line_note
from youbotsim.errors import BlueprintError
from youbotsim.limits import SUPPLY_MAX

#: largest accepted |coordinate| of a part position [m]
MAX_COORDINATE = 100.0
#: accepted range of a collision-box extent [m]
MIN_SIZE, MAX_SIZE = 1e-3, 10.0
#: largest accepted assembly duration tau [s] (one day)
MAX_TAU = 86400.0
#: largest accepted initial supply count
MAX_SUPPLY = SUPPLY_MAX


def validate_blueprint(bp: Blueprint, check_geometry: bool = True) -> None:
    """Check a blueprint's values, references, graphs and (optionally) geometry.

    Raises:
        BlueprintError: the first problem found, naming the part and the field.
    """
    src = bp.source
    for tname, pt in bp.part_types.items():
        if tname != pt.name:
            raise BlueprintError(src, tname, "part_types", f"type is filed under {tname!r} but named {pt.name!r}")
        check_type_values(pt, src)
    seen: dict[str, int] = {}
    for i, p in enumerate(bp.parts):
        if p.id in seen:
            raise BlueprintError(src, p.id, "id", f"duplicate id: parts[{seen[p.id]}] and parts[{i}] are both {p.id!r}")
        seen[p.id] = i
    for p in bp.parts:
        if p.type not in bp.part_types:
            raise BlueprintError(src, p.id, "type", f"unknown part type {p.type!r}")
        _check_pose(p, src)
        for key, refs in (("depends_on", p.depends_on), ("reach_first", p.reach_first)):
            listed: set[str] = set()
            for ref in refs:
                if ref == p.id:
                    raise BlueprintError(src, p.id, key, f"a part cannot list itself: cycle {p.id} -> {p.id}")
                if ref not in seen:
                    close = difflib.get_close_matches(ref, list(seen), n=1, cutoff=0.8)
                    hint = f"; did you mean {close[0]!r}?" if close else ""
                    raise BlueprintError(src, p.id, key, f"refers to unknown part {ref!r}{hint}")
                if ref in listed:
                    raise BlueprintError(src, p.id, key, f"lists {ref!r} twice")
                listed.add(ref)
    _check_cycles(bp)
    if check_geometry:
        check_supports(bp)


def check_type_values(pt: PartType, source: str, props: Mapping[str, Any] | None = None) -> None:
    """Check the values of part type ``pt``; ``props``, its loaded YAML mapping, adds line numbers."""
    try:
        _check_type_values_unlabelled(pt, source, props)
    except BlueprintError as exc:
        raise as_type_error(exc, pt.name) from None


def _check_type_values_unlabelled(
    pt: PartType, source: str, props: Mapping[str, Any] | None = None
) -> None:
    t = pt.name

    def at(key: str) -> str:
        return line_note(props, key) if props is not None else ""

    if not pt.model.endswith(".xml") or pt.model.startswith("/") or ".." in pt.model.split("/"):
        raise BlueprintError(
            source, t, "model",
            f"must be an MJCF file name relative to models/parts/ ending in .xml, got {describe(pt.model)}{at('model')}",
        )
    if len(pt.size) != 3:
        raise BlueprintError(source, t, "size", f"must have 3 extents, got {describe(pt.size)}{at('size')}")
    for s in pt.size:
        if not math.isfinite(s) or not MIN_SIZE <= s <= MAX_SIZE:
            raise BlueprintError(
                source, t, "size",
                f"extents must be between {MIN_SIZE} and {MAX_SIZE} m, got {list(pt.size)}{at('size')}",
            )
    if not math.isfinite(pt.tau) or pt.tau <= 0.0:
        raise BlueprintError(source, t, "tau", f"assembly duration must be > 0 s, got {pt.tau}{at('tau')}")
    if pt.tau > MAX_TAU:
        raise BlueprintError(source, t, "tau", f"assembly duration must be <= {MAX_TAU:g} s, got {pt.tau}{at('tau')}")
    if isinstance(pt.supply, bool) or not isinstance(pt.supply, int) or not 0 <= pt.supply <= MAX_SUPPLY:
        raise BlueprintError(
            source, t, "supply", f"must be a whole number between 0 and {MAX_SUPPLY}, got {describe(pt.supply)}{at('supply')}"
        )
    if not math.isfinite(pt.grip_width) or not 0.0 < pt.grip_width <= max(pt.size):
        raise BlueprintError(
            source, t, "grip_width",
            f"must be > 0 and no larger than the part ({max(pt.size)} m), got {pt.grip_width}{at('grip_width')}",
        )


def as_type_error(exc: BlueprintError, tname: str) -> BlueprintError:
    """``exc`` re-labelled so that it names the part *type* ``tname``, not a part."""
    if exc.part == tname and exc.kind == "part":
        return BlueprintError(exc.file, exc.part, exc.field, exc.message, kind="part type")
    return exc


def _check_pose(p: Part, src: str) -> None:
    """A finite position within ``MAX_COORDINATE`` [m] of the origin and a unit quaternion."""
    pos, q = p.pose.position, p.pose.quaternion
    if len(pos) != 3 or not all(math.isfinite(c) for c in pos):
        raise BlueprintError(src, p.id, "position", f"must be 3 finite numbers, got {describe(pos)}")
    if any(abs(c) > MAX_COORDINATE for c in pos):
        raise BlueprintError(
            src, p.id, "position", f"is more than {MAX_COORDINATE:g} m from the origin: {list(pos)}"
        )
    if len(q) != 4 or not all(math.isfinite(c) for c in q):
        raise BlueprintError(src, p.id, "quaternion", f"must be 4 finite numbers, got {describe(q)}")
    if abs(math.sqrt(sum(c * c for c in q)) - 1.0) > 1e-6:
        raise BlueprintError(src, p.id, "quaternion", f"must have unit norm, got {q}")


def _check_cycles(bp: Blueprint) -> None:
    """No cycle in G_p, in G_r, nor in G_p ∪ G_r (checked in that order)."""
    ids = bp.ids
    gp, gr = bp.gp_edges(), bp.gr_edges()
    arrows = "(u -> v means u must be placed before v)"
    for key, label, edges in (("depends_on", "G_p (depends_on)", gp), ("reach_first", "G_r (reach_first)", gr)):
        cyc = find_cycle(ids, edges)
        if cyc is not None:
            # Name the part that declares the closing edge cyc[-2] -> cyc[-1]; start there.
            cyc = _rotate(cyc, len(cyc) - 2)
            raise BlueprintError(bp.source, cyc[0], key, f"cycle in {label}: {' -> '.join(cyc)} {arrows}")
    both = gp + gr
    cyc = find_cycle(ids, both)
    if cyc is not None:
        gp_set = set(gp)
        # Name a part whose reach_first closes the cycle (the cycle must use both graphs).
        k = next(k for k in range(len(cyc) - 1) if (cyc[k], cyc[k + 1]) not in gp_set)
        cyc = _rotate(cyc, k)
        raise BlueprintError(
            bp.source, cyc[0], "reach_first",
            f"cycle in G_p ∪ G_r (depends_on and reach_first together): {' -> '.join(cyc)} {arrows}",
        )


def _rotate(cycle: list[str], k: int) -> list[str]:
    """Rotate closed cycle ``[a, b, ..., a]`` so that it starts at the head of edge k+1.

    The returned cycle starts at ``cycle[k + 1]`` (the part declaring edge k) and is closed.
    """
    core = cycle[:-1]
    start = (k + 1) % len(core)
    out = core[start:] + core[:start]
    return out + [out[0]]


def check_supports(bp: Blueprint) -> None:
    """No part below the ground or overlapping another, none floating, and every part it rests on
    listed in ``depends_on``."""
    rests_on, on_ground = support_relations(bp)
    boxes = None
    for p in bp.parts:
        lows = rests_on.get(p.id, [])
        if not lows and p.id not in on_ground:
            if boxes is None:
                boxes = {q.id: part_box(q.pose, bp.part_types[q.type].size) for q in bp.parts}
            raise BlueprintError(
                bp.source, p.id, "position",
                f"floats: its bottom (z = {boxes[p.id].bottom:.4f} m) is neither on the ground "
                "nor on the top of another part",
            )
        declared = set(p.depends_on)
        for low in lows:
            if low not in declared:
                raise BlueprintError(
                    bp.source, p.id, "depends_on",
                    f"rests on part {low!r} (its bottom meets the top of {low!r}) but does not list "
                    f"it in depends_on",
                )
