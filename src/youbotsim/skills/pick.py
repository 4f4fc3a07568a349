"""Pick a part from its cache slot (paper §VI: known, consistent source location, no vision).

Protocol: open the gripper and take the carry pose; navigate to the slot's station (the
precision controller servoes the arm marker onto where it must be in the carry pose at that
station); average a few fixes into a base estimate; move the tool above the grasp point
(pre-grasp), descend top-down along a straight line, close force-limited, judge the grasp from
the finger encoders (closed on nothing: "grasp missed"), lift, take the carry pose.

The skill succeeds when the motions are done and the encoders say the fingers hold something;
whether the part really is held is for the world's ground truth to tell.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from youbotsim.errors import PlanningError
from youbotsim.motion.navigation import NavGoal
from youbotsim.physics.scene import CacheSlot
from youbotsim.skills.arm import (
    carry_pose,
    grasp_tool_pose,
    inv,
    pose_matrix,
    solve_tool,
    translate,
    vertical_path,
)
from youbotsim.skills.base import (
    SensedFailure,
    Chain,
    ChainSkill,
    Gripper,
    HeldPart,
    Localize,
    MoveArm,
    Navigate,
    RobotContext,
    Skill,
)
from youbotsim.team.protocol import Result
from youbotsim.physics.world import RobotObservation


@dataclass
class PickedPart(HeldPart):
    """A held part that the robot picked where it rested on the floor: what it believes about
    the part in its gripper (:class:`~youbotsim.skills.base.HeldPart`) and how high the part
    frame was above the floor at rest, so the part can be set down on the floor again the
    same way up (the floor handoff of :mod:`youbotsim.skills.handoff`).

    Attributes:
        rest_height: height of the part frame above the floor when the part rests upright [m]
            (the cache slot's pose: its parts lie on the floor).
    """

    rest_height: float = float("nan")


class PickFromCache(ChainSkill):
    """Pick the part of ``slot`` top-down at ``p_part_grasp`` (part frame).

    Args:
        ctx: the robot's context (``ctx.held`` is set on success, a :class:`PickedPart`).
        slot: the cache slot (its known part pose, grasp point and station).
        p_part_grasp: where to grasp, in the part frame [m] (default: the slot's grasp site).
        flip: tool orientation (see :func:`~youbotsim.skills.arm.grasp_tool_pose`); ``None``
            chooses the one with the smaller joint-5 angle.
    """

    name = "pick"

    def __init__(
        self,
        ctx: RobotContext,
        slot: CacheSlot,
        p_part_grasp: Sequence[float] | None = None,
        flip: bool | None = None,
    ) -> None:
        super().__init__()
        self.ctx = ctx
        self.slot = slot
        T_part = pose_matrix(slot.T_world_part)
        if p_part_grasp is None:
            g = np.asarray(slot.p_world_grasp) - np.asarray(slot.T_world_part.position)
            p_part_grasp = T_part[:3, :3].T @ g
        self.p_part_grasp = np.asarray(p_part_grasp, dtype=float)
        self.T_world_part = T_part
        self.flip = flip
        ik = ctx.ik
        self.q_carry = carry_pose(ik)
        station = slot.station
        marker = ik.arm_marker_position(self.q_carry, station)
        self.goal = NavGoal(base_pose=tuple(station), arm_target_xy=(float(marker[0]), float(marker[1])))
        self._T_grasp: np.ndarray | None = None
        self.chain = Chain([
            ("open", lambda o: Gripper(ctx, close=False)),
            ("carry_pose", lambda o: MoveArm(ctx, [self.q_carry])),
            ("navigate", lambda o: Navigate(ctx, self.goal)),
            ("localize", lambda o: Localize(ctx)),
            ("pregrasp", self._pregrasp),
            ("descend", self._descend),
            ("close", lambda o: Gripper(ctx, close=True)),
            ("check_grasp", self._check),
            ("lift", self._lift),
            ("carry", self._carry),
        ])

    # -- steps ---------------------------------------------------------------------------
    def _choose_tool(self, base: np.ndarray, q_now: np.ndarray) -> np.ndarray:
        flips = [self.flip] if self.flip is not None else [False, True]
        best = None
        for f in flips:
            T = grasp_tool_pose(self.T_world_part, self.p_part_grasp, bool(f))
            try:
                q = solve_tool(self.ctx.ik, T, base)
            except PlanningError:
                continue
            if best is None or abs(q[4] - q_now[4]) < abs(best[1][4] - q_now[4]):
                best = (T, q)
        if best is None:
            raise PlanningError(f"the grasp of {self.slot.part_name} is out of reach from the station")
        return best[0]

    def _pregrasp(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        self._T_grasp = self._choose_tool(base, obs.q_arm)
        T_pre = translate(self._T_grasp, (0, 0, self.ctx.params.pregrasp_height))
        return MoveArm(self.ctx, [solve_tool(self.ctx.ik, T_pre, base, obs.q_arm)])

    def _descend(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None and self._T_grasp is not None
        T_pre = translate(self._T_grasp, (0, 0, self.ctx.params.pregrasp_height))
        path = vertical_path(self.ctx.ik, T_pre, self._T_grasp, base)
        return MoveArm(self.ctx, path, self.ctx.params.approach_speed_scale)

    def _check(self, obs: RobotObservation) -> Skill | None:
        if obs.finger_opening < self.ctx.params.grasp_min_opening:
            raise SensedFailure(
                f"grasp missed: the fingers closed to {obs.finger_opening * 1e3:.1f} mm", Result.SLIP
            )
        assert self._T_grasp is not None
        self.ctx.held = PickedPart(self.slot.part_name, self.slot.type_name,
                                   inv(self._T_grasp) @ self.T_world_part,
                                   rest_height=float(self.T_world_part[2, 3]))
        return None

    def _lift(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None and self._T_grasp is not None
        T_up = translate(self._T_grasp, (0, 0, self.ctx.params.lift_height))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, self._T_grasp, T_up, base, n=2),
                       self.ctx.params.approach_speed_scale)

    def _carry(self, obs: RobotObservation) -> Skill:
        assert self.ctx.held is not None
        return MoveArm(self.ctx, [carry_pose(self.ctx.ik, self.ctx.held.T_tool_part, q_ref=obs.q_arm)])
