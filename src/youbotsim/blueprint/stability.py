"""Static stability of the parts: a part, or a part with what stands on it, whose centre of mass
lies outside the region it rests on topples as soon as the gripper lets go.

The *support region* of a part is the convex hull of the areas where its bottom meets its
supports' tops (the overlaps of the footprints, :func:`support_region`), or its own footprint
on the ground. A part is stable when its centre (the centre of mass of a uniform part) lies
inside that region by at least :data:`STABILITY_MARGIN` (:func:`unstable_parts`), judged on its
supports alone, as it stands the moment it is placed.

Example: in a cube wall laid in running bond with a gap between the cubes, an end cube of a full
course above a shorter, shifted course rests on half of one cube: its centre lies over the
gap, outside its support, and it falls.

Parts that are stable one by one can still topple together (:func:`unstable_loads`): three
cubes stacked with each 16 mm beyond the one below rest 4 mm inside their supports each, but
the top two together have their centre of mass 4 mm beyond the edge of the bottom cube, and
they fall when the third is released. So every *upper set* is judged too: a part with
everything that rests on it, directly or higher up (a rigid body at best), must have its
centre of mass inside the hull of the areas where that set rests on parts outside it or on
the ground. The sets are judged at the stages a build can reach: right after each part is
placed with only what must come before it (its ``depends_on`` and ``reach_first``
predecessors, transitively), and the finished structure.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from youbotsim.blueprint.geometry import Box, part_boxes, support_relations
from youbotsim.blueprint.model import Blueprint

#: a part's centre must lie this far inside its support region [m]
STABILITY_MARGIN = 0.002

Point = tuple[float, float]


def footprint_polygon(box: Box) -> list[Point]:
    """The box's footprint as 4 corners, counter-clockwise (x, y) [m]."""
    (ux, uy), a, (vx, vy), b = box.footprint
    cx, cy = box.centre[0], box.centre[1]
    pts = [(cx + su * a * ux + sv * b * vx, cy + su * a * uy + sv * b * vy)
           for su, sv in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    return pts if _area(pts) > 0 else pts[::-1]


def _area(poly: Sequence[Point]) -> float:
    return 0.5 * sum(p[0] * q[1] - q[0] * p[1] for p, q in zip(poly, list(poly[1:]) + [poly[0]]))


def _clip(subject: list[Point], clip: Sequence[Point]) -> list[Point]:
    """Sutherland-Hodgman: ``subject`` clipped by the convex counter-clockwise ``clip``."""
    out = list(subject)
    for a, b in zip(clip, list(clip[1:]) + [clip[0]]):
        if not out:
            break
        inp, out = out, []

        def side(p: Point) -> float:
            return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])

        for p, q in zip(inp, inp[1:] + inp[:1]):
            sp, sq = side(p), side(q)
            if sp >= 0:
                out.append(p)
            if (sp >= 0) != (sq >= 0):
                t = sp / (sp - sq)
                out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def _hull(points: Sequence[Point]) -> list[Point]:
    """Convex hull, counter-clockwise (monotone chain)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts

    def cross(o: Point, a: Point, b: Point) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[Point] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[Point] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def inside_depth(point: Point, hull: Sequence[Point]) -> float:
    """How far ``point`` lies inside the convex counter-clockwise ``hull`` [m] (negative:
    outside; ``-inf`` for a hull of fewer than 3 corners)."""
    if len(hull) < 3:
        return -math.inf
    best = math.inf
    for a, b in zip(hull, list(hull[1:]) + [hull[0]]):
        ex, ey = b[0] - a[0], b[1] - a[1]
        n = math.hypot(ex, ey)
        if n == 0.0:
            continue
        best = min(best, (ex * (point[1] - a[1]) - ey * (point[0] - a[0])) / n)
    return best


def support_region(part: Box, supports: Sequence[Box]) -> list[Point]:
    """The convex hull of the overlaps of ``part``'s footprint with its ``supports``'."""
    mine = footprint_polygon(part)
    pts: list[Point] = []
    for s in supports:
        pts.extend(_clip(mine, footprint_polygon(s)))
    return _hull(pts)


def unstable_parts(bp: Blueprint) -> list[tuple[str, float]]:
    """(part id, how far its centre lies outside its support region [m], negative: inside by
    less than :data:`STABILITY_MARGIN`) of every part that would topple, in file order."""
    rests_on, on_ground = support_relations(bp)
    boxes = dict(zip(bp.ids, part_boxes(bp)))
    out = []
    for pid in bp.ids:
        if pid in on_ground:
            continue
        supports = [boxes[q] for q in rests_on.get(pid, [])]
        if not supports:
            continue  # a part resting on nothing is the geometry check's business
        b = boxes[pid]
        depth = inside_depth((b.centre[0], b.centre[1]), support_region(b, supports))
        if depth < STABILITY_MARGIN:
            out.append((pid, -depth))
    return out


def tilted_on_ground(bp: Blueprint) -> list[tuple[str, float]]:
    """(part id, its tilt from upright [rad]) of every part that stands on the ground on an
    edge or a corner: not upright (no box axis vertical, ``geometry.UPRIGHT_ANGLE``) and resting
    on no part. A box meets the floor with a face only when one of its axes is vertical, so such
    a part falls over when released."""
    rests_on, on_ground = support_relations(bp)
    out = []
    for pid, b in zip(bp.ids, part_boxes(bp)):
        if pid in on_ground and not b.upright and not rests_on.get(pid):
            tilt = min(math.acos(min(1.0, abs(float(a[2])))) for a in b.axes)
            out.append((pid, tilt))
    return out


def _predecessors(bp: Blueprint) -> dict[str, set[str]]:
    """Every part -> the parts that must be placed before it (G_p and G_r, transitively)."""
    by_id = {p.id: p for p in bp.parts}
    out: dict[str, set[str]] = {}

    def visit(pid: str) -> set[str]:
        if pid not in out:
            out[pid] = set()  # (the graphs are acyclic: validation refused cycles)
            acc: set[str] = set()
            for q in (*by_id[pid].depends_on, *by_id[pid].reach_first):
                acc.add(q)
                acc |= visit(q)
            out[pid] = acc
        return out[pid]

    for pid in bp.ids:
        visit(pid)
    return out


def unstable_loads(bp: Blueprint, masses: Mapping[str, float] | None = None) -> list[tuple[str, str, float]]:
    """Upper sets that would topple (module doc), in the order a build meets them.

    Args:
        bp: a blueprint whose geometry passed validation.
        masses: part type -> mass [kg]; ``None``: a part's mass is its box's volume (one density).

    Returns:
        ``(placed, base, depth)``: placing part ``placed`` (after only what must come before it;
        ``placed`` is ``base`` itself for the finished structure) leaves ``base`` and what stands
        on it with their centre of mass ``depth`` [m] outside the area they rest on (negative:
        inside by less than :data:`STABILITY_MARGIN`). At most one entry per ``base``; parts
        that topple alone are :func:`unstable_parts`' and left out.
    """
    rests_on, on_ground = support_relations(bp)
    boxes = dict(zip(bp.ids, part_boxes(bp)))
    kind = {p.id: p.type for p in bp.parts}
    above: dict[str, list[str]] = {pid: [] for pid in bp.ids}
    for pid, sup in rests_on.items():
        for q in sup:
            above[q].append(pid)
    mass = {pid: (masses[kind[pid]] if masses is not None
                  else 8.0 * b.half[0] * b.half[1] * b.half[2]) for pid, b in boxes.items()}
    alone = {pid for pid, _ in unstable_parts(bp)}
    seen: set[str] = set()
    out: list[tuple[str, str, float]] = []

    def judge(placed: str, stage: set[str] | None, bases: list[str]) -> None:
        for v in bases:
            if v in seen or v in alone:
                continue
            upper, todo = {v}, [v]
            while todo:  # v and everything that rests on it in this stage
                for w in above[todo.pop()]:
                    if w not in upper and (stage is None or w in stage):
                        upper.add(w)
                        todo.append(w)
            if len(upper) == 1:
                continue  # v alone: unstable_parts' check
            pts: list[Point] = []
            for u in upper:
                mine = footprint_polygon(boxes[u])
                if u in on_ground:
                    pts.extend(mine)
                for q in rests_on.get(u, []):
                    if q not in upper:
                        pts.extend(_clip(mine, footprint_polygon(boxes[q])))
            m = sum(mass[u] for u in upper)
            com = (sum(mass[u] * boxes[u].centre[0] for u in upper) / m,
                   sum(mass[u] * boxes[u].centre[1] for u in upper) / m)
            depth = inside_depth(com, _hull(pts))
            if depth < STABILITY_MARGIN:
                seen.add(v)
                out.append((placed, v, -depth))

    before = _predecessors(bp)
    for pid in bp.ids:
        stage = before[pid] | {pid}
        below, todo = [], list(rests_on.get(pid, []))
        while todo:  # the parts pid's weight bears on, lowest last
            q = todo.pop()
            if q not in below:
                below.append(q)
                todo.extend(rests_on.get(q, []))
        judge(pid, stage, below)
    judge_all = [pid for pid in bp.ids]
    for v in judge_all:
        judge(v, None, [v])
    return out


__all__ = ["STABILITY_MARGIN", "footprint_polygon", "inside_depth", "support_region", "unstable_loads",
           "unstable_parts"]
