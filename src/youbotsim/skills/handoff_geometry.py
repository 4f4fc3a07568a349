"""Where a handoff happens and how the giver holds the part for it.

A handoff happens at a *cell*: the beam's centre ``H`` (at ``handoff_height`` minus the grasp
site's height) and a horizontal axis ``u`` from the giver to the receiver. The beam is held
along ``u``; the giver holds it at ``handoff_grasp_offset`` on its own side of the centre
(``H - offset u``), the receiver takes the other half (``H + offset u``): two grippers side
by side on the 0.14 m grip area. Each robot stands facing the other, its joint-1 axis
``handoff_reach`` behind its grasp point (:func:`handoff_cell`).

A part whose grip area takes one gripper only is handed over on the floor instead, at the
same cell (:func:`handoff_on_floor`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.ik import transform, yaw_rotation
from youbotsim.physics.scene import CacheSlot
from youbotsim.skills.arm import carry_pose, grasp_tool_pose, inv, pose_matrix, solve_tool
from youbotsim.skills.base import RobotContext
from youbotsim.skills.params import SkillParams

FloatArray = NDArray[np.float64]

#: height of the beam's grasp site above its part frame origin [m] (models/parts/beam.xml)
GRASP_SITE_Z = 0.008
#: length of the youBot's gripper palm along a part grasped top-down (the tool's x axis) [m]
#: (``gripper_palm_collision`` in models/youbot/youbot.xml, 2 x 0.025)
PALM_LENGTH = 0.050


@dataclass(frozen=True)
class HandoffCell:
    """Where a handoff happens.

    Attributes:
        center: the beam's centre H (x, y) [m].
        axis_yaw: yaw of the axis u from the giver to the receiver [rad].
        giver_station: giver base pose (x [m], y [m], yaw [rad]).
        receiver_station: receiver base pose (x [m], y [m], yaw [rad]).
        T_world_part: the beam's pose while it is handed over (x along u).
    """

    center: tuple[float, float]
    axis_yaw: float
    giver_station: tuple[float, float, float]
    receiver_station: tuple[float, float, float]
    T_world_part: FloatArray


def handoff_cell(center: Sequence[float], axis_yaw: float, ctx: RobotContext) -> HandoffCell:
    """The handoff cell at beam centre ``center`` (x, y) [m] with axis ``axis_yaw`` [rad]."""
    p = ctx.params
    u = np.array([math.cos(axis_yaw), math.sin(axis_yaw)])
    c = np.asarray(center, dtype=float)[:2]
    d = p.handoff_grasp_offset + p.handoff_reach + float(ctx.j1_xy[0])
    g = c - d * u
    r = c + d * u
    T = transform(yaw_rotation(axis_yaw), (c[0], c[1], p.handoff_height - GRASP_SITE_Z))
    return HandoffCell(
        center=(float(c[0]), float(c[1])),
        axis_yaw=float(axis_yaw),
        giver_station=(float(g[0]), float(g[1]), float(axis_yaw)),
        receiver_station=(float(r[0]), float(r[1]), float(axis_yaw + math.pi)),
        T_world_part=T,
    )


def cell_facing(receiver_pose: Sequence[float], heading: float, ctx: RobotContext) -> HandoffCell:
    """The cell in front of a receiver standing at ``receiver_pose`` (x, y) [m] after it turns
    to ``heading`` [rad]: the receiver's station is where it stands."""
    p = ctx.params
    d = p.handoff_grasp_offset + p.handoff_reach + float(ctx.j1_xy[0])
    c = (receiver_pose[0] + d * math.cos(heading), receiver_pose[1] + d * math.sin(heading))
    return handoff_cell(c, heading + math.pi, ctx)


def present_part_pose(cell: HandoffCell, g: float) -> FloatArray:
    """Beam pose at the cell for a giver grasp at part x = ``g`` [m]: the giver's grasp point
    must be on its own side (H - |g| u), so the beam is turned by pi when ``g > 0``."""
    T = cell.T_world_part.copy()
    if g > 0:
        T = T @ transform(yaw_rotation(math.pi), (0, 0, 0))
    return T


def giver_grasp_plan(ctx: RobotContext, slot: CacheSlot, cell: HandoffCell) -> tuple[tuple[float, float, float], bool]:
    """Where on the beam the giver should grasp it in the cache (part frame) and with which
    tool orientation, so that it can also present it at ``cell`` (joint 5 has a 25 degree gap
    in its range, so not every grasp can be turned to every presentation).

    Returns:
        ``(p_part_grasp, flip)`` for :class:`~youbotsim.skills.pick.PickFromCache`.

    Raises:
        PlanningError: no grasp works for both.
    """
    ik = ctx.ik
    T_slot = pose_matrix(slot.T_world_part)
    off = ctx.params.handoff_grasp_offset
    q_carry = carry_pose(ik)
    best = None
    for g in (-off, off):
        p_grasp = (g, 0.0, GRASP_SITE_Z)
        for flip in (False, True):
            T_pick = grasp_tool_pose(T_slot, p_grasp, flip)
            try:
                q_pick = solve_tool(ik, T_pick, slot.station)
            except PlanningError:
                continue
            T_tool_part = inv(T_pick) @ T_slot
            T_present = present_part_pose(cell, g) @ inv(T_tool_part)
            try:
                q_present = solve_tool(ik, T_present, cell.giver_station)
            except PlanningError:
                continue
            score = abs(q_pick[4] - q_carry[4]) + abs(q_present[4])
            if best is None or score < best[0]:
                best = (score, p_grasp, flip)
    if best is None:
        raise PlanningError(f"no grasp of {slot.part_name} can be presented at the handoff cell")
    return best[1], best[2]


def handoff_on_floor(T_tool_part: ArrayLike, params: SkillParams) -> bool:
    """Whether a part held with ``T_tool_part`` must be handed over on the floor.

    The rule: in the air the receiver grasps the mirror image of the giver's grasp point
    about the grip area's centre (part x = 0), so the two tool points are ``2 |g|`` apart
    along the part, ``g`` being the giver's tool point's x in the part frame. Two palms
    (:data:`PALM_LENGTH` along the part) fit side by side only if ``2 |g| >= PALM_LENGTH +
    handoff_palm_margin``. That is a grip area at least two palms (plus the margin) long:
    the log-cabin beam (0.14 m, held at g = ±0.035 m); a 40 mm cube is held at its centre
    (g = 0, the only grasp its grip area takes), so it goes on the floor.

    Args:
        T_tool_part: the held part's pose in the tool frame (``HeldPart.T_tool_part``).
        params: the skill parameters (``handoff_palm_margin``).
    """
    g = float((inv(T_tool_part) @ np.array([0.0, 0.0, 0.0, 1.0]))[0])
    return 2.0 * abs(g) < PALM_LENGTH + params.handoff_palm_margin
