"""Reachability of a generated blueprint's parts: its G_r edges, behind :func:`reach_first`.

Two rules, both from the robot model:

- *Palm* (:func:`palm_edges`): a part is placed top-down, fingers closing across its y, so the
  gripper palm (``gripper_palm_collision`` of ``youbot.xml``: 0.050 m along the part's x by
  0.094 m across) comes down to just above the part's top. A part ``v`` whose top is higher
  than part ``u``'s and whose footprint comes within :data:`PALM_CLEARANCE` of that palm
  blocks ``u`` once placed: ``u`` must go first, a G_r edge ``u -> v`` (``u`` in
  ``v.reach_first``). Edges already implied by G_p and by the edges kept so far are left out
  (stairs with columns 5 mm apart get "(c, k) before (c +- 1, k + 1)"; the shipped stairs, 20 mm apart, none). Every such edge runs from a lower top to
  a higher one, as every G_p edge does, so they close no cycle.
- *Stations* (:func:`station_edges`): the placement candidates of :mod:`youbotsim.site` (the
  IK the place skill executes with, the navigation keep-outs, the base footprint against
  placed parts, the arm and the carried part against placed parts in 3D,
  :mod:`youbotsim.site.sweep`); a part whose every station some other part would block gets
  ordered before the blockers of its best candidate; a part with no station at all is
  refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Sequence

from typing import TYPE_CHECKING

from youbotsim.blueprint import Blueprint, Pose, footprint_penetration, part_box, part_boxes
from youbotsim.blueprint.geometry import TOLERANCE, Box
from youbotsim.errors import ConfigError

if TYPE_CHECKING:
    from youbotsim.site import ReachRobot

#: horizontal clearance the palm needs around its footprint from a higher part [m]
#: (placement error of a few mm plus the localization noise)
PALM_CLEARANCE = 0.01


@dataclass(frozen=True)
class ReachModel:
    """The robot numbers the rule needs.

    Attributes:
        palm_half: half extents of the palm footprint along the part's x and y [m].
        base_half: half extents of the base's collision footprint (x forward, y left) [m].
        j1_x: arm joint 1 ahead of the base centre [m].
        place_reach: joint 1 to the grasp point at a placement station [m].
    """

    palm_half: tuple[float, float]
    base_half: tuple[float, float]
    j1_x: float
    place_reach: float


@cache
def default_reach_model() -> ReachModel:
    """The youBot of ``models/youbot/`` with the default skill parameters (compiles the model
    once, about 1 s)."""
    import mujoco

    from youbotsim.physics.robot_geometry import default_robot, measure_robot
    from youbotsim.skills.params import SkillParams

    asset = default_robot()
    geom = measure_robot(asset, 0.04)
    m = asset.make_spec(0.04).compile()
    gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "gripper_palm_collision")
    size = m.geom_size[gid]
    # the palm's x is along the part's x, its y along the closing direction (the part's y)
    return ReachModel((float(size[0]), float(size[1])), geom.half_extents, float(geom.p_base_j1[0]),
                      float(SkillParams().place_reach))


def palm_edges(bp: Blueprint, model: ReachModel | None = None) -> dict[str, list[str]]:
    """The G_r predecessors of every part by the palm rule (module docstring), file order.

    ``bp`` must already carry its G_p edges (``depends_on``).
    """
    model = model or default_reach_model()
    boxes = part_boxes(bp)
    ids = bp.ids
    order = sorted(range(len(ids)), key=lambda i: (boxes[i].top, boxes[i].bottom, i))
    palms = [_palm(bp.parts[i].pose, boxes[i], model) for i in range(len(ids))]
    gr: dict[str, list[str]] = {}
    anc: dict[str, set[str]] = {}
    for j in order:
        v = ids[j]
        s: set[str] = set()
        for u in bp.part(v).depends_on:
            s.add(u)
            s |= anc[u]
        blockers = [i for i in range(len(ids))
                    if boxes[i].top < boxes[j].top - TOLERANCE and footprint_penetration(palms[i], boxes[j]) > 0.0]
        for i in sorted(blockers, key=lambda i: (-boxes[i].top, i)):
            u = ids[i]
            if u not in s:
                gr.setdefault(v, []).append(u)
                s.add(u)
                s |= anc[u]
        anc[v] = s
    index = {pid: k for k, pid in enumerate(ids)}
    return {v: sorted(us, key=index.__getitem__) for v, us in gr.items()}


def _palm(pose: Pose, box: Box, model: ReachModel) -> Box:
    """The palm's footprint over a part grasped at its centre, grown by the clearance."""
    size = (2.0 * (model.palm_half[0] + PALM_CLEARANCE), 2.0 * (model.palm_half[1] + PALM_CLEARANCE), 0.01)
    return part_box(Pose.from_yaw((box.centre[0], box.centre[1], box.top), pose.yaw), size)


def station_edges(bp: Blueprint, robot: "ReachRobot | None" = None) -> dict[str, list[str]]:
    """G_r edges from the placement stations (:func:`youbotsim.site.check_reach`): while a
    part ``u`` has no free station once everything not ordered after it is in place, take the
    free candidate (nothing placed) whose blocking parts are fewest and none ordered before
    ``u``, and order ``u`` before each of them (``u -> v``: an edge never closes a cycle, since
    ``v`` is not before ``u``). Returns ``v -> [u ...]`` in file order.

    Raises:
        ConfigError: a part the arm reaches from no free station at all (names the part and
            the reason), or one whose every station is blocked by parts that must come first.
    """
    from youbotsim.site import ReachRobot, SiteGeometry, blocking_parts, check_reach, placement_candidates, sweep_blockers
    from youbotsim.site.reach import descendants

    robot = robot or ReachRobot.default()
    geo = SiteGeometry.of(bp)
    added: dict[str, list[str]] = {}
    for _ in range(len(bp) + 1):
        problems = check_reach(bp, robot, geometry=geo)
        if not problems:
            break
        pr = problems[0]
        after = descendants(bp)
        before = {q for q in bp.ids if pr.part_id in after[q]}
        worst = set(bp.ids) - after[pr.part_id] - {pr.part_id}
        best: set[str] | None = None
        for c in placement_candidates(bp, pr.part_id, robot, frozenset(), geometry=geo):
            blockers = blocking_parts(bp, c, robot, geo) - after[pr.part_id]
            if not blockers & before:
                # and what its arm or the part it carries would strike (site.sweep): with the
                # base's blockers ordered after it, the worst case it may meet
                blockers |= sweep_blockers(bp, c, worst - blockers, robot, geo)
            if not blockers & before and (best is None or len(blockers) < len(best)):
                best = blockers
        if not best:
            raise ConfigError("generate", pr.part_id, f"cannot be placed: {pr.reason}")
        for v in sorted(best):
            added.setdefault(v, []).append(pr.part_id)
        bp = _with_reach(bp, {v: list(bp.part(v).reach_first) + [u for u in added[v] if u not in bp.part(v).reach_first]
                              for v in best})
    else:  # pragma: no cover - every round orders one more part
        raise ConfigError("generate", bp.ids[0], "station edges did not converge")
    index = {pid: k for k, pid in enumerate(bp.ids)}
    return {v: sorted(us, key=index.__getitem__) for v, us in added.items()}


def _with_reach(bp: Blueprint, reach: dict[str, list[str]]) -> Blueprint:
    """``bp`` with the ``reach_first`` of the parts in ``reach`` replaced."""
    import dataclasses

    parts = tuple(dataclasses.replace(p, reach_first=tuple(reach[p.id])) if p.id in reach else p for p in bp.parts)
    return Blueprint(bp.name, bp.source, bp.part_types, parts, bp.description)


def reach_first(bp: Blueprint, model: ReachModel | None = None) -> dict[str, list[str]]:
    """Every part's G_r predecessors: the palm rule (:func:`palm_edges`), then the stations
    (:func:`station_edges`). ``bp`` must carry its G_p edges.

    Raises:
        ConfigError: a part that cannot be placed (names it and the reason).
    """
    gr = palm_edges(bp, model)
    bp = _with_reach(bp, gr)
    for v, us in station_edges(bp).items():
        gr[v] = list(gr.get(v, [])) + [u for u in us if u not in gr.get(v, [])]
    index = {pid: k for k, pid in enumerate(bp.ids)}
    return {v: sorted(us, key=index.__getitem__) for v, us in gr.items()}
