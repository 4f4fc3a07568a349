"""Place the held part at a pose (paper §VI: precise placement at a blueprint pose).

Protocol: carry pose; navigate to a placement station outside the structure, facing it, so the
approach lies in joint 1's vertical plane and the tool comes straight down; average fixes into a
base estimate; bring the part above its target pose (turning it at carry height, clear of the
base), re-localize (arm motions can turn a parked base by ~10 mrad: its yaw servo is
force-limited), lower it along a straight vertical line to the target (``place_press`` below, so it is set down, not dropped), open, lift the empty
gripper straight up, take the carry pose, back away by ``retreat_distance``.

The skill succeeds when the motions are done. Whether the placement succeeded is ground truth
(:meth:`~youbotsim.world.World.placement_error`) for the world and the metrics, not for the agent.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from youbotsim.blueprint import Pose
from youbotsim.errors import PlanningError
from youbotsim.navigation import NavGoal
from youbotsim.network import Envelope
from youbotsim.ik import transform, yaw_rotation
from youbotsim.skills.arm import (
    CARRY_HEIGHT,
    carry_pose,
    inv,
    outward_yaw,
    pose_matrix,
    solve_tool,
    station_facing,
    translate,
    vertical_path,
)
from youbotsim.skills.base import Chain, Gripper, Localize, MoveArm, Navigate, RobotContext, Skill
from youbotsim.world import RobotCommand, RobotObservation


class PlaceAtPose(Skill):
    """Place the held part (``ctx.held``) at ``T_world_part``.

    Args:
        ctx: the robot's context; it must hold a part.
        T_world_part: target pose of the part frame.
        approach_yaw: heading of the base at the station [rad]; default: towards
            ``structure_center`` from outside (:func:`~youbotsim.skills.arm.outward_yaw`).
        structure_center: (x, y) of the structure [m] (the build area's origin).
        retreat: back away after the release.
        symmetric: the part looks the same turned by pi about its vertical axis (beams,
            cubes), so the target may be reached with the part turned by pi if that needs
            less wrist rotation (and keeps the held part clear of the base).
    """

    name = "place"

    def __init__(
        self,
        ctx: RobotContext,
        T_world_part: Pose,
        approach_yaw: float | None = None,
        structure_center: Sequence[float] = (0.0, 0.0),
        retreat: bool = True,
        symmetric: bool = True,
    ) -> None:
        super().__init__()
        if ctx.held is None:
            raise PlanningError(f"{ctx.name} holds no part to place")
        self.ctx = ctx
        self.held = ctx.held
        self.target = T_world_part
        ik = ctx.ik
        self.symmetric = symmetric
        self.approach_yaw = approach_yaw
        self.structure_center = tuple(structure_center)
        # reachability, checked now so a bad target fails at once
        self._options = self._plan_options()
        self.T_world_part, self.T_tool_target, self.station = self._options[0][1:]
        self.goal: NavGoal | None = None
        p = ctx.params
        steps = [
            ("carry_pose", lambda o: MoveArm(ctx, [carry_pose(ik, self.held.T_tool_part, q_ref=o.q_arm)])),
            ("navigate", self._navigate),
            ("localize", lambda o: Localize(ctx)),
            ("above", self._above),
            ("relocalize", lambda o: Localize(ctx, n=3)),
            ("lower", self._lower),
            ("open", self._open),
            ("withdraw", self._withdraw),
            ("carry_empty", lambda o: MoveArm(ctx, [carry_pose(ik, q_ref=o.q_arm)])),
        ]
        if retreat and p.retreat_distance > 0.0:
            steps.append(("retreat", self._retreat))
        self.chain = Chain(steps)

    def _plan_options(self) -> list[tuple[float, "np.ndarray", "np.ndarray", tuple[float, float, float]]]:
        """Every reachable way to put the part at its target: (joint 5 at the target [rad],
        T_world_part, T_world_tool, station)."""
        ctx = self.ctx
        T_nominal = pose_matrix(self.target)
        options = []
        errors = []
        for flip in ((0.0, math.pi) if self.symmetric else (0.0,)):
            T_part = T_nominal @ transform(yaw_rotation(flip), (0.0, 0.0, 0.0))
            T_tool = T_part @ inv(self.held.T_tool_part)
            p_grasp = T_tool[:3, 3]
            yaw = (outward_yaw(p_grasp, self.structure_center) if self.approach_yaw is None
                   else float(self.approach_yaw))
            station = station_facing(p_grasp, yaw, ctx.params.place_reach, float(ctx.j1_xy[0]))
            try:
                q = solve_tool(ctx.ik, T_tool, station)
            except PlanningError as exc:
                errors.append(str(exc))
                continue
            options.append((float(q[4]), T_part, T_tool, station))
        if not options:
            raise PlanningError(f"placement of {self.held.part_name} unreachable: {'; '.join(errors)}")
        return options

    def _navigate(self, obs: RobotObservation) -> Skill:
        # the way that needs the least wrist rotation from the carry pose
        q5 = float(obs.q_arm[4])
        best = min(self._options, key=lambda o: abs(o[0] - q5))
        _, self.T_world_part, self.T_tool_target, self.station = best
        q_carry = carry_pose(self.ctx.ik, self.held.T_tool_part, q_ref=obs.q_arm)
        marker = self.ctx.ik.arm_marker_position(q_carry, self.station)
        self.goal = NavGoal(base_pose=self.station, arm_target_xy=(float(marker[0]), float(marker[1])))
        return Navigate(self.ctx, self.goal)

    def _above(self, obs: RobotObservation) -> Skill:
        # turn the part high up (at carry height, clear of the base), then go down to the
        # clearance height above the target
        base = self.ctx.base_estimate
        assert base is not None
        ik = self.ctx.ik
        z_carry = CARRY_HEIGHT
        T = translate(self.T_tool_target, (0, 0, self.ctx.params.place_clearance))
        T_high = T.copy()
        T_high[2, 3] = max(T[2, 3], z_carry)
        q_high = solve_tool(ik, T_high, base, obs.q_arm)
        return MoveArm(self.ctx, [q_high, solve_tool(ik, T, base, q_high)])

    def _lower(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        p = self.ctx.params
        # from where the tool is now (FK of the encoders on the fresh base estimate: arm motions
        # can turn a parked base a little)
        T_from = self.ctx.ik.tool_pose(obs.q_arm, base)
        T_to = translate(self.T_tool_target, (0, 0, -p.place_press))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, T_from, T_to, base), p.approach_speed_scale)

    def _open(self, obs: RobotObservation) -> Skill:
        self.ctx.held = None
        return Gripper(self.ctx, close=False)

    def _withdraw(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        p = self.ctx.params
        T_from = translate(self.T_tool_target, (0, 0, -p.place_press))
        T_to = translate(self.T_tool_target, (0, 0, p.lift_height))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, T_from, T_to, base, n=2), p.approach_speed_scale)

    def _retreat(self, obs: RobotObservation) -> Skill:
        x, y, yaw = self.station
        d = self.ctx.params.retreat_distance
        goal = (x - d * math.cos(yaw), y - d * math.sin(yaw), yaw)
        return Navigate(self.ctx, NavGoal(base_pose=goal))

    @property
    def phase(self) -> str:
        return self.chain.phase

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        cmd = self.chain.step(obs, inbox)
        if not self.done and self.chain.done:
            if self.chain.status.value == "succeeded":
                self.succeed(obs.t)
            else:
                self.fail(obs.t, self.chain.reason or "failed")
        return cmd
