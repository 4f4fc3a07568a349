"""Reachability of a generated blueprint's parts: the G_r edges and the stations' clearance.

A conservative geometric rule, measured from the robot model, kept behind
:func:`reach_first` (the G_r edges) and :func:`unreachable` (parts no robot can place):

- *Palm*: a part is placed top-down, fingers closing across its y, so the gripper palm
  (``gripper_palm_collision`` of ``youbot.xml``: 0.050 m along the part's x by 0.094 m across)
  comes down to just above the part's top. A part ``v`` whose top is higher than part ``u``'s
  and whose footprint comes within :data:`PALM_CLEARANCE` of that palm blocks ``u`` once
  placed: ``u`` must go first, a G_r edge ``u -> v`` (``u`` in ``v.reach_first``). Edges
  already implied by G_p and the edges kept so far are left out (the shipped stairs' four
  edges come out exactly).
- *Station*: some base pose must be free for the placement: the base (its collision
  footprint, grown by :data:`STATION_MARGIN`) facing the part from one of
  :data:`HEADINGS` around it, with arm joint 1 ``place_reach`` (the place skill's default)
  from the grasp point, must clear the footprint of every other part. A part without one is
  refused (:func:`unreachable`): the generator only makes shapes whose parts lie on their
  structure's outside.

Every edge runs from a part with a lower top to one with a higher top, and so does every G_p
edge, so the union never has a cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Sequence

from youbotsim.blueprint import Blueprint, Pose, footprint_penetration, part_box, part_boxes
from youbotsim.blueprint.geometry import TOLERANCE, Box

#: horizontal clearance the palm needs around its footprint from a higher part [m]
#: (placement error of a few mm plus the localization noise)
PALM_CLEARANCE = 0.01
#: a station's base footprint is grown by this on every side [m] (the navigator's 0.05 m margin)
STATION_MARGIN = 0.05
#: base headings tried around a part, relative to the part's yaw [rad]
HEADINGS = tuple(k * math.pi / 4.0 for k in range(8))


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


def _ancestors(bp: Blueprint, order: Sequence[str], gr: dict[str, list[str]]) -> dict[str, set[str]]:
    """Every part's ancestors through G_p and the G_r edges in ``gr`` (``order``: lower first)."""
    anc: dict[str, set[str]] = {}
    for pid in order:
        s: set[str] = set()
        for u in list(bp.part(pid).depends_on) + gr.get(pid, []):
            s.add(u)
            s |= anc.get(u, set())
        anc[pid] = s
    return anc


def reach_first(bp: Blueprint, model: ReachModel | None = None) -> dict[str, list[str]]:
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


def station_box(grasp_xy: Sequence[float], heading: float, model: ReachModel) -> Box:
    """The grown base footprint of a robot facing ``heading`` [rad] with joint 1
    ``place_reach`` short of ``grasp_xy`` [m]."""
    back = model.place_reach + model.j1_x
    cx = grasp_xy[0] - back * math.cos(heading)
    cy = grasp_xy[1] - back * math.sin(heading)
    size = (2.0 * (model.base_half[0] + STATION_MARGIN), 2.0 * (model.base_half[1] + STATION_MARGIN), 0.1)
    return part_box(Pose.from_yaw((cx, cy, 0.05), heading), size)


def free_headings(bp: Blueprint, model: ReachModel | None = None) -> dict[str, list[float]]:
    """For every part, the base headings [rad] of :data:`HEADINGS` whose station clears every
    other part's footprint."""
    model = model or default_reach_model()
    boxes = part_boxes(bp)
    out: dict[str, list[float]] = {}
    for i, p in enumerate(bp.parts):
        free = []
        for h in HEADINGS:
            heading = p.pose.yaw + h
            st = station_box(boxes[i].centre, heading, model)
            if all(k == i or footprint_penetration(st, b) <= 0.0 for k, b in enumerate(boxes)):
                free.append(heading)
        out[p.id] = free
    return out


def unreachable(bp: Blueprint, model: ReachModel | None = None) -> list[str]:
    """Ids of the parts that have no free station (file order)."""
    return [pid for pid, hs in free_headings(bp, model).items() if not hs]
