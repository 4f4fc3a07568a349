"""The giver's side of the handoff (paper §VI-C): the delivery robot hands its part over.

In the air: it drives to its station in the cell holding the part in the carry pose,
fine-positions on its arm fix and presents the part (arm to the handoff pose). From its own
localized pose (newest base fix) and kinematic model (joint encoders + forward kinematics of
its reduced model) it computes where the part is and where the receiver must grasp it, and
broadcasts that (:class:`~youbotsim.skills.handoff_messages.HandoffOffer`) every
``handoff_offer_period``. On the receiver's grasp report it opens, lifts its empty gripper
clear of the part (the beam's end supports are wider than the open fingers, so it cannot
slide out along its axis), reports the release, backs away and takes its carry pose.

On the floor (:func:`~youbotsim.skills.handoff_geometry.handoff_on_floor`): at the same
station it sets the part down top-down at the cell centre (like a placement, its axis along
the cell's axis), opens, lifts its open gripper straight up and takes its carry pose; then it
broadcasts the part's pose as computed at the release (averaged fixes, encoders, FK; level, at
the part's resting height) and waits for the grasp report as in the air.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.ik import transform, yaw_rotation
from youbotsim.motion.navigation import NavGoal
from youbotsim.motion.planar import backed_off
from youbotsim.physics.network import Envelope
from youbotsim.physics.world import RobotCommand, RobotObservation
from youbotsim.skills.arm import (
    CARRY_HEIGHT,
    CARRY_REACH,
    carry_pose,
    inv,
    planar_yaw,
    solve_tool,
    translate,
    vertical_path,
)
from youbotsim.skills.base import (
    Chain,
    ChainSkill,
    Gripper,
    HeldPart,
    Localize,
    MoveArm,
    Navigate,
    RobotContext,
    Skill,
    SkillStatus,
    StepFactory,
)
from youbotsim.team.protocol import Result
from youbotsim.skills.handoff_geometry import HandoffCell, handoff_on_floor, present_part_pose
from youbotsim.skills.handoff_messages import HandoffGrasped, HandoffOffer, HandoffReleased
from youbotsim.skills.pick import PickedPart
from youbotsim.skills.place import lower_to

FloatArray = NDArray[np.float64]


def rest_height(held: HeldPart) -> float:
    """Height of the held part's frame above the floor at rest [m] (from its pick).

    Raises:
        PlanningError: the robot does not know it (the part did not come from a pick).
    """
    h = held.rest_height if isinstance(held, PickedPart) else math.nan
    if not math.isfinite(h):
        raise PlanningError(f"cannot set {held.part_name} down on the floor: its resting height is unknown")
    return float(h)


class HandoffGiver(ChainSkill):
    """The delivery robot's side of the handoff. ``ctx.held`` must be the part.

    In the air or, for a part whose grip area takes one gripper only
    (:func:`~youbotsim.skills.handoff_geometry.handoff_on_floor`), on the floor (module doc).
    If no grasp report comes within ``handoff_timeout`` of the first offer it backs away (in
    the air keeping the part; a part set down stays on the floor) and fails.

    Args:
        ctx: the giver's context.
        receiver: the receiver's endpoint name.
        cell: the handoff cell.
        on_floor: force the mode (``None``: :func:`handoff_on_floor` decides).

    Raises:
        PlanningError: the part cannot be presented (or set down) at the cell from the giver's
            station.
    """

    name = "handoff_giver"

    def __init__(self, ctx: RobotContext, receiver: str, cell: HandoffCell, on_floor: bool | None = None) -> None:
        super().__init__()
        if ctx.held is None:
            raise PlanningError(f"{ctx.name} holds no part to hand over")
        self.ctx = ctx
        self.receiver = receiver
        self.cell = cell
        self.held: HeldPart = ctx.held
        self.on_floor = handoff_on_floor(self.held.T_tool_part, ctx.params) if on_floor is None else bool(on_floor)
        self.seq = 0
        self.t_last_offer = -math.inf
        self.grasped_by: str | None = None
        self.released_at: float | None = None
        self.offers_sent = 0
        self._fallback: Chain | None = None
        self._gave_up: str | None = None
        self._gave_up_result = Result.TIMEOUT
        #: on the floor: the part's pose where it was released, from the giver's own knowledge
        self.T_world_part_floor: FloatArray | None = None
        self._floor_stamp = math.nan
        #: the giver's tool point in the part frame [m]
        p_part_tool = (inv(self.held.T_tool_part) @ np.array([0, 0, 0, 1.0]))[:3]
        self.chain = Chain(self._floor_steps(p_part_tool) if self.on_floor else self._air_steps(p_part_tool))

    def _air_steps(self, p_part_tool: FloatArray) -> list[tuple[str, StepFactory]]:
        """Plan the handoff in the air (raises PlanningError if the part cannot be presented)."""
        ctx, ik = self.ctx, self.ctx.ik
        g = float(p_part_tool[0])
        self.T_world_part_present = present_part_pose(self.cell, g)
        self.T_tool_present = self.T_world_part_present @ inv(self.held.T_tool_part)
        # the receiver's grasp: the other half of the grip area
        self.p_part_grasp_receiver = (-g, float(p_part_tool[1]), float(p_part_tool[2]))
        self.q_present_nominal = solve_tool(ik, self.T_tool_present, self.cell.giver_station)
        return [
            self._carry_step(),
            ("navigate", self._navigate),
            ("localize", lambda o: Localize(ctx)),
            ("present", self._present),
            ("offer", self._offer),
            ("open", self._open),
            ("withdraw", self._withdraw),
            ("report_released", lambda o: _SendReleased(self)),
            ("retreat", self._retreat),
            ("carry_empty", lambda o: MoveArm(ctx, [carry_pose(ik, q_ref=o.q_arm)])),
        ]

    def _floor_steps(self, p_part_tool: FloatArray) -> list[tuple[str, StepFactory]]:
        """Plan the handoff on the floor (raises PlanningError if the part cannot be set down)."""
        ctx, ik = self.ctx, self.ctx.ik
        # the receiver grasps where the giver held it (the part's only grasp)
        self.p_part_grasp_receiver = tuple(float(v) for v in p_part_tool)
        self._floor_options = self._plan_floor()
        self.T_tool_floor = self._floor_options[0][1]
        return [
            self._carry_step(),
            ("navigate", self._navigate),
            ("localize", lambda o: Localize(ctx)),
            ("above", self._floor_above),
            ("relocalize", lambda o: Localize(ctx, n=3)),
            ("set_down", self._floor_lower),
            ("open", self._floor_open),
            ("withdraw", self._floor_withdraw),
            ("carry_empty", lambda o: MoveArm(ctx, [carry_pose(ik, q_ref=o.q_arm)])),
            ("offer", self._offer),
            ("report_released", lambda o: _SendReleased(self)),
            ("retreat", self._retreat),
        ]

    def _carry_step(self) -> tuple[str, StepFactory]:
        return ("carry_pose", lambda o: MoveArm(self.ctx, [carry_pose(self.ctx.ik, self.held.T_tool_part, q_ref=o.q_arm)]))

    # -- in the air --------------------------------------------------------------------------
    def _navigate(self, obs: RobotObservation) -> Skill:
        q_carry = carry_pose(self.ctx.ik, self.held.T_tool_part, q_ref=obs.q_arm)
        marker = self.ctx.ik.arm_marker_position(q_carry, self.cell.giver_station)
        return Navigate(self.ctx, NavGoal(self.cell.giver_station, (float(marker[0]), float(marker[1]))))

    def _present(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        ik = self.ctx.ik
        q = solve_tool(ik, self.T_tool_present, base, obs.q_arm)
        return MoveArm(self.ctx, [q])

    def _offer(self, obs: RobotObservation) -> Skill:
        return _GiverOffer(self)

    def _open(self, obs: RobotObservation) -> Skill:
        self.ctx.held = None
        return Gripper(self.ctx, close=False)

    def _withdraw(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        T_from = self.T_tool_present
        T_to = translate(T_from, (0, 0, self.ctx.params.handoff_pregrasp_height))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, T_from, T_to, base, n=2))

    def _retreat(self, obs: RobotObservation) -> Skill:
        goal = backed_off(self.cell.giver_station, self.ctx.params.retreat_distance)
        return Navigate(self.ctx, NavGoal(goal), avoid=False)

    # -- on the floor ------------------------------------------------------------------------
    def _plan_floor(self) -> list[tuple[float, FloatArray]]:
        """The reachable ways to set the part down at the cell centre: (joint 5 at the
        set-down [rad], tool pose), the part turned by 0 or pi about its vertical axis (both
        look the same to the receiver, which grasps it where the giver held it). Checked from
        the nominal giver station: the set-down, the pre-place height above it and the lift
        after the release.

        Raises:
            PlanningError: none is reachable.
        """
        ctx = self.ctx
        p = ctx.params
        z = rest_height(self.held)
        c = self.cell.center
        station = self.cell.giver_station
        out = []
        last = ""
        for flip in (0.0, math.pi):
            T_part = transform(yaw_rotation(self.cell.axis_yaw + flip), (c[0], c[1], z))
            T_tool = T_part @ inv(self.held.T_tool_part)
            try:
                q = solve_tool(ctx.ik, T_tool, station)
                solve_tool(ctx.ik, translate(T_tool, (0, 0, p.place_clearance)), station)
                solve_tool(ctx.ik, translate(T_tool, (0, 0, p.lift_height)), station)
            except PlanningError as exc:
                last = str(exc)
                continue
            out.append((float(q[4]), T_tool))
        if not out:
            raise PlanningError(f"{self.held.part_name} cannot be set down at the handoff cell: {last}")
        return out

    def _floor_above(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        ik = self.ctx.ik
        # the way that needs the least wrist rotation from the carry pose
        q5 = float(obs.q_arm[4])
        self.T_tool_floor = min(self._floor_options, key=lambda o: abs(o[0] - q5))[1]
        # turn the part where the carry pose holds it (clear of the base), then bring it
        # above the target (the cell centre is beyond the top-down reach at carry height)
        T = translate(self.T_tool_floor, (0, 0, self.ctx.params.place_clearance))
        heading = np.array([math.cos(base[2]), math.sin(base[2]), 0.0])
        T_turn = T.copy()
        T_turn[:3, 3] = (np.array([base[0], base[1], 0.0])
                         + (float(self.ctx.j1_xy[0]) + CARRY_REACH) * heading)
        T_turn[2, 3] = CARRY_HEIGHT
        q_turn = solve_tool(ik, T_turn, base, obs.q_arm)
        return MoveArm(self.ctx, [q_turn, solve_tool(ik, T, base, q_turn)])

    def _floor_lower(self, obs: RobotObservation) -> Skill:
        assert self.T_tool_floor is not None
        return lower_to(self.ctx, obs.q_arm, self.T_tool_floor)  # as a placement does

    def _floor_open(self, obs: RobotObservation) -> Skill:
        """Work out where the part is (averaged fixes, encoders, FK), then let go. The part
        rests on the floor: its height is its resting height and it stands level, whatever
        the arm's press into the floor reads."""
        base = self.ctx.base_estimate
        assert base is not None
        T = self.ctx.ik.tool_pose(obs.q_arm, base) @ self.held.T_tool_part
        yaw = planar_yaw(T)
        self.T_world_part_floor = transform(yaw_rotation(yaw), (T[0, 3], T[1, 3], rest_height(self.held)))
        self._floor_stamp = obs.t
        return self._open(obs)

    def _floor_withdraw(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        p = self.ctx.params
        T_from = translate(self.T_tool_floor, (0, 0, -p.place_press))
        T_to = translate(self.T_tool_floor, (0, 0, p.lift_height))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, T_from, T_to, base, n=2), p.approach_speed_scale)

    # -- offers --------------------------------------------------------------------------------
    def compute_offer(self, obs: RobotObservation) -> HandoffOffer | None:
        """The part's pose from the newest base fix, the encoders and FK (paper §VI-C); on the
        floor, the pose computed at the release (the part no longer moves with the arm)."""
        if self.on_floor:
            if self.T_world_part_floor is None:
                return None
            self.seq += 1
            return HandoffOffer(self.ctx.name, self.seq, self._floor_stamp, self.T_world_part_floor.copy(),
                                self.p_part_grasp_receiver, on_floor=True, part=self.held.part_name)
        fix = obs.fix
        if fix is None or self.held is None:
            return None
        T_world_tool = self.ctx.ik.tool_pose(obs.q_arm, fix.base_planar)
        T_world_part = T_world_tool @ self.held.T_tool_part
        self.seq += 1
        return HandoffOffer(self.ctx.name, self.seq, fix.stamp, T_world_part, self.p_part_grasp_receiver,
                            part=self.held.part_name)

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        for env in inbox:
            m = env.msg
            if isinstance(m, HandoffGrasped) and self.grasped_by is None:
                self.grasped_by = m.receiver
        if self._fallback is not None:
            cmd = self._fallback.step(obs, inbox)
            if self._fallback.done and not self.done:
                self.fail(obs.t, self._gave_up or "gave up", self._gave_up_result)
                self._check_still_held(obs)
            return cmd
        cmd = self.chain.step(obs, inbox)
        if not self.done and self.chain.done:
            if self.chain.status == SkillStatus.FAILED and self.chain.phase == "offer":
                # no grasp report in time: back away, then report the failure
                self._gave_up = self.chain.reason
                self._gave_up_result = self.chain.result or Result.TIMEOUT
                self._fallback = Chain([("retreat", self._retreat)])
            else:
                self.end_as(self.chain, obs.t)
        return cmd

    def _check_still_held(self, obs: RobotObservation) -> None:
        """After backing away from a handoff given up: the finger encoders say whether the
        part is still between the fingers (a receiver that grasped without its report heard
        may have kept it); if they closed past :attr:`SkillParams.grasp_min_opening`, the
        giver no longer holds it, and its failure says so."""
        if self.held is None or self.ctx.held is None:
            return
        if obs.finger_opening < self.ctx.params.grasp_min_opening:
            self.ctx.held = None
            self.reason = (f"{self.reason}; the fingers closed to {obs.finger_opening * 1e3:.1f} mm "
                           f"after backing away: {self.held.part_name} is no longer held")


class _GiverOffer(Skill):
    """Broadcast offers every period until the receiver reports its grasp."""

    name = "offer"

    def __init__(self, giver: HandoffGiver) -> None:
        super().__init__()
        self.giver = giver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        g = self.giver
        p = g.ctx.params
        t0 = self.begin(obs.t)
        if g.grasped_by is not None:
            self.succeed(obs.t)
            return RobotCommand()
        if obs.t - t0 > p.handoff_timeout:
            self.fail(obs.t, f"no grasp report from {g.receiver} within {p.handoff_timeout:g} s", Result.TIMEOUT)
            return RobotCommand()
        if obs.t - g.t_last_offer >= p.handoff_offer_period - 1e-9:
            offer = g.compute_offer(obs)
            if offer is not None:
                g.ctx.radio.send(g.receiver, offer, obs.t)
                g.offers_sent += 1
                g.t_last_offer = obs.t
        return RobotCommand()


class _SendReleased(Skill):
    """Report the release to the receiver and end."""

    def __init__(self, giver: HandoffGiver) -> None:
        super().__init__()
        self.giver = giver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        self.giver.ctx.radio.send(self.giver.receiver, HandoffReleased(self.giver.ctx.name), obs.t)
        self.giver.released_at = obs.t
        self.succeed(obs.t)
        return RobotCommand()
