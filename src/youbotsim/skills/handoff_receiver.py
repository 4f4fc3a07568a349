"""The receiver's side of the handoff (paper §VI-C): the assembly robot takes the part.

It raises its arm to the wait pose (:data:`WAIT_ARM`) as soon as its side starts, before the
giver arrives, and waits for an offer; drives to the matching station (the giver is an
obstacle for its planner), fine-positions, localizes, brings its open gripper above the
offered grasp point, re-targets if the newest offer has moved by more than
``handoff_position_tolerance`` / ``handoff_orientation_tolerance``, descends top-down, closes
and judges the grasp from its finger encoders (a miss: re-open, rise, retry on the newest
offer, up to ``handoff_retries`` times). Then it reports
:class:`~youbotsim.skills.handoff_messages.HandoffGrasped`, and reports again whenever an
offer arrives that the giver sent too long after the report to have heard it
(:meth:`HandoffReceiver.report_unheard`: the giver offers until it hears the report, so its
offers are the report's implicit acknowledgement; with no message lost none is re-sent).

In the air it backs away with the part along the beam's axis once the giver's release report
arrives or, if none arrives within ``release_timeout`` of its latest report, after it (a
real robot cannot see the other gripper: pulling against a closed gripper is a physical tug
that the friction decides);
then it lifts the part and takes the carry pose. On the floor it comes down on the offered
grasp point from ``pregrasp_height`` (a pick's) and, after the release report, lifts the part
straight up by ``lift_height`` before it backs away.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.navigation import NavGoal
from youbotsim.motion.planar import backed_off
from youbotsim.physics.network import Envelope
from youbotsim.physics.world import RobotCommand, RobotObservation
from youbotsim.skills.arm import carry_pose, grasp_tool_pose, inv, solve_tool, translate, vertical_path
from youbotsim.skills.base import (
    SensedFailure,
    Chain,
    ChainSkill,
    Gripper,
    HeldPart,
    Localize,
    MoveArm,
    Navigate,
    Parallel,
    RobotContext,
    Skill,
    StepFactory,
)
from youbotsim.team.protocol import Result
from youbotsim.skills.handoff_geometry import HandoffCell
from youbotsim.skills.handoff_messages import (
    UNKNOWN_PART,
    HandoffGrasped,
    HandoffOffer,
    HandoffReleased,
    offer_difference,
)
from youbotsim.skills.pick import PickedPart

FloatArray = NDArray[np.float64]

#: the receiver's arm while it waits for the part and drives to its station [rad]: leaning back
#: from the bent home pose (joint 2 at -0.8 instead of -0.2), the tool 0.174 m ahead of joint 1
#: and 0.39 m high, clear of the giver's arm while it sets a part down on the floor and far
#: above a beam presented in the air
WAIT_ARM = np.array([0.0, -0.8, 1.3, 1.6, 0.0])

#: an offer sent later after the grasp report than this many times the longest delay seen on
#: the giver's messages (plus one ``handoff_offer_period``) shows that the giver did not hear
#: the report (:meth:`HandoffReceiver.report_unheard`). The report's own latency is unknown
#: to the receiver; twice the longest seen leaves room for a latency longer than any seen so
#: far, so a report still on its way is not repeated (a repeat costs a message, a late one
#: only time: the giver offers on).
REPORT_DELAY_FACTOR = 2.0


class HandoffReceiver(ChainSkill):
    """The assembly robot's side of the handoff. Its gripper must be empty.

    Args:
        ctx: the receiver's context (``ctx.held`` is set once it has the part).
        giver: the giver's endpoint name.
        part_name, type_name: the part expected (for the robot's belief after the handoff).
        cell: the agreed handoff cell, if known in advance: the receiver then drives to its
            nominal station there (facing the cell) before the first offer comes.
    """

    name = "handoff_receiver"

    def __init__(
        self, ctx: RobotContext, giver: str, part_name: str, type_name: str,
        cell: HandoffCell | None = None,
    ) -> None:
        super().__init__()
        self.ctx = ctx
        self.cell = cell
        #: arm pose while waiting and driving (:data:`WAIT_ARM`)
        self.q_wait = WAIT_ARM.copy()
        self.giver = giver
        self.part_name = part_name
        self.type_name = type_name
        self.offer: HandoffOffer | None = None  #: the newest offer received
        self.target: HandoffOffer | None = None  #: the offer the current approach uses
        self.released = False
        self.attempts = 0
        self.retargets = 0
        self.t_grasped: float | None = None
        self.lift_without_release = False
        #: when the grasp was last reported [s] (``None``: not yet)
        self.t_reported: float | None = None
        #: grasp reports sent (more than one: the giver's offers showed it had not heard)
        self.reports = 0
        #: the longest delay seen of a message from the giver, from its send time to this
        #: robot's control period that read it [s]
        self.delay_seen = 0.0
        self._T_tool: FloatArray | None = None
        self.chain = Chain(self._steps(first=True))

    def _steps(self, first: bool) -> list[tuple[str, StepFactory]]:
        """The steps up to the grasp check (``first``: from the start, else a retry's)."""
        ctx = self.ctx
        steps: list[tuple[str, StepFactory]] = []
        if first:
            steps += [
                ("open", lambda o: Gripper(ctx, close=False)),
                ("to_cell", self._to_cell),
                ("wait_offer", lambda o: _WaitOffer(self)),
                ("navigate", self._navigate),
                ("localize", lambda o: Localize(ctx)),
            ]
        steps += [
            ("pregrasp", self._pregrasp),
            ("retarget", self._retarget),
            ("relocalize", lambda o: Localize(ctx, n=3)),
            ("descend", self._descend),
            ("close", lambda o: Gripper(ctx, close=True)),
            ("check_grasp", self._check),
        ]
        return steps

    def _after_grasp_steps(self) -> list[tuple[str, StepFactory]]:
        """The steps after a grasp: report it, wait for the release, leave with the part."""
        ctx = self.ctx
        ik = ctx.ik
        carry = ("carry", lambda o: MoveArm(ctx, [carry_pose(ik, ctx.held.T_tool_part, q_ref=o.q_arm)]))
        head: list[tuple[str, StepFactory]] = [
            ("report_grasped", self._report),
            ("wait_release", lambda o: _WaitRelease(self)),
        ]
        if self.target is not None and self.target.on_floor:
            # off the floor first (as a pick lifts), then back away
            return head + [("lift", self._lift_from_floor), ("retreat", self._retreat), carry]
        # in the air: back away along the part's axis, out of the giver's open fingers
        return head + [("retreat", self._retreat), ("lift", self._lift), carry]

    def _pregrasp_height(self, offer: HandoffOffer) -> float:
        """Height above the grasp point the descent starts from [m]: a pick's
        ``pregrasp_height`` for a part on the floor, ``handoff_pregrasp_height`` in the air."""
        p = self.ctx.params
        return p.pregrasp_height if offer.on_floor else p.handoff_pregrasp_height

    # -- steps -----------------------------------------------------------------------------
    def _grasp_tool(self, offer: HandoffOffer, q_now: FloatArray, base: FloatArray) -> FloatArray:
        best = None
        for flip in (False, True):
            T = grasp_tool_pose(offer.T_world_part, offer.p_part_grasp, flip)
            try:
                q = solve_tool(self.ctx.ik, T, base)
            except PlanningError:
                continue
            if best is None or abs(q[4] - q_now[4]) < abs(best[1][4] - q_now[4]):
                best = (T, q)
        if best is None:
            p = offer.T_world_part[:3, 3]
            raise PlanningError(f"the offered grasp near ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m is out of reach")
        return best[0]

    def station_for(self, offer: HandoffOffer, near: Sequence[float] | None = None) -> tuple[float, float, float]:
        """Receiver base pose for an offer: facing the part's grasp point along the part's
        axis from the side of the receiver's half, ``handoff_reach`` from joint 1.

        On the floor the grasp point is the part's only one, and the giver set the part down
        with its axis along the cell's axis (either way round): the station faces it along
        that axis from the side the receiver is on (``near``: its position (x, y) [m]; the
        giver stands on the other side), ``handoff_reach + handoff_grasp_offset`` from joint
        1, so at a cell that is the cell's receiver station."""
        T = offer.T_world_part
        p_grasp = T[:3, :3] @ np.asarray(offer.p_part_grasp) + T[:3, 3]
        x_axis = T[:2, 0] / np.linalg.norm(T[:2, 0])
        p = self.ctx.params
        reach = p.handoff_reach
        if offer.on_floor:
            reach += p.handoff_grasp_offset
            if near is None:
                near = self.cell.receiver_station[:2] if self.cell is not None else p_grasp[:2] + x_axis
            side = 1.0 if float(np.dot(np.asarray(near[:2], dtype=float) - p_grasp[:2], x_axis)) >= 0.0 else -1.0
        else:
            side = 1.0 if offer.p_part_grasp[0] >= 0 else -1.0
        out = side * x_axis  # from the part's centre towards the receiver
        d = reach + float(self.ctx.j1_xy[0])
        b = p_grasp[:2] + d * out
        return (float(b[0]), float(b[1]), float(math.atan2(-out[1], -out[0])))

    def _to_cell(self, obs: RobotObservation) -> Skill:
        """Raise the arm to the wait pose at once (and drive to the cell's receiver station
        if the cell is known). The arm must be up before the giver comes: a receiver in its
        carry pose has its fingertips where the giver presents the part's far end, and
        raising them later would lift the presented beam."""
        arm = MoveArm(self.ctx, [self.q_wait])
        if self.cell is None:
            return arm
        return Parallel(arm, Navigate(self.ctx, NavGoal(self.cell.receiver_station)))

    def _navigate(self, obs: RobotObservation) -> Skill:
        assert self.offer is not None
        near = obs.fix.base_planar[:2] if obs.fix is not None else None
        station = self.station_for(self.offer, near)
        # the arm waits high, clear of the presented part; the fine controller servoes its marker
        marker = self.ctx.ik.arm_marker_position(self.q_wait, station)
        return Parallel(MoveArm(self.ctx, [self.q_wait]),
                         Navigate(self.ctx, NavGoal(station, (float(marker[0]), float(marker[1])))))

    def _pregrasp(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None and self.offer is not None
        self.attempts += 1
        self.target = self.offer
        self._T_tool = self._grasp_tool(self.target, obs.q_arm, base)
        T_pre = translate(self._T_tool, (0, 0, self._pregrasp_height(self.target)))
        return MoveArm(self.ctx, [solve_tool(self.ctx.ik, T_pre, base, obs.q_arm)])

    def _retarget(self, obs: RobotObservation) -> Skill | None:
        """If the newest offer moved beyond the tolerances, aim again (bounded)."""
        assert self.offer is not None and self.target is not None
        p = self.ctx.params
        dp, dyaw = offer_difference(self.offer, self.target)
        if (dp > p.handoff_position_tolerance or dyaw > p.handoff_orientation_tolerance) \
                and self.retargets < 20:
            self.retargets += 1
            self.attempts -= 1
            k = self.chain.k
            # run pregrasp and this check again on the newest offer
            self.chain.steps[k + 1:k + 1] = [("pregrasp", self._pregrasp), ("retarget", self._retarget)]
        return None

    def _descend(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None and self._T_tool is not None and self.offer is not None
        # aim at the newest offer (the retarget check kept it within tolerance of the target)
        self.target = self.offer
        self._T_tool = self._grasp_tool(self.target, obs.q_arm, base)
        # from where the tool is now (by FK from the encoders and the fresh base estimate)
        T_pre = self.ctx.ik.tool_pose(obs.q_arm, base)
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, T_pre, self._T_tool, base),
                       self.ctx.params.approach_speed_scale)

    def _check(self, obs: RobotObservation) -> Skill | None:
        p = self.ctx.params
        if obs.finger_opening < p.grasp_min_opening:
            if self.attempts > p.handoff_retries:
                raise SensedFailure(
                    f"grasp missed {self.attempts} time(s): the fingers closed to "
                    f"{obs.finger_opening * 1e3:.1f} mm", Result.SLIP
                )
            # re-open, rise, and try again on the newest offer
            k = self.chain.k
            self.chain.steps[k + 1:k + 1] = [
                ("reopen", lambda o: Gripper(self.ctx, close=False)),
                ("rise", self._rise),
            ] + self._steps(first=False)
            return None
        assert self._T_tool is not None and self.target is not None
        T_tool_part = inv(self._T_tool) @ self.target.T_world_part
        if self.target.on_floor:  # it rested on the floor: the robot knows how high
            self.ctx.held = PickedPart(self.part_name, self.type_name, T_tool_part,
                                       rest_height=float(self.target.T_world_part[2, 3]))
        else:
            self.ctx.held = HeldPart(self.part_name, self.type_name, T_tool_part)
        self.t_grasped = obs.t
        k = self.chain.k
        self.chain.steps[k + 1:k + 1] = self._after_grasp_steps()
        return None

    def _rise(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None and self._T_tool is not None and self.target is not None
        T_up = translate(self._T_tool, (0, 0, self._pregrasp_height(self.target)))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, self._T_tool, T_up, base, n=2),
                       self.ctx.params.approach_speed_scale)

    def _report(self, obs: RobotObservation) -> Skill | None:
        self._send_report(obs.t)
        return None

    def _send_report(self, now: float) -> None:
        assert self.target is not None
        self.ctx.radio.send(self.giver, HandoffGrasped(self.ctx.name, self.target.seq), now)
        self.t_reported = now
        self.reports += 1

    def report_unheard(self, sent: float) -> bool:
        """Whether an offer the giver sent at ``sent`` [s] shows that it had not heard the
        latest grasp report: the giver stops offering as soon as it hears one, so an offer sent
        more than :data:`REPORT_DELAY_FACTOR` times the longest delay seen on its messages
        (:attr:`delay_seen`) plus one ``handoff_offer_period`` after the report was sent
        after the report should have reached it (the report or its copies were lost)."""
        if self.t_reported is None or self.released:
            return False
        grace = REPORT_DELAY_FACTOR * self.delay_seen + self.ctx.params.handoff_offer_period
        return sent - self.t_reported > grace

    def _lift(self, obs: RobotObservation) -> Skill:
        # straight up from where the tool is now (the base has backed away): in the base frame
        ik = self.ctx.ik
        zero = (0.0, 0.0, 0.0)
        T_now = ik.tool_pose(obs.q_arm, zero)
        T_up = translate(T_now, (0, 0, self.ctx.params.handoff_pregrasp_height))
        return MoveArm(self.ctx, vertical_path(ik, T_now, T_up, zero, n=2),
                       self.ctx.params.approach_speed_scale)

    def _lift_from_floor(self, obs: RobotObservation) -> Skill:
        """Straight up by ``lift_height`` from the grasp (the base has not moved)."""
        base = self.ctx.base_estimate
        assert base is not None and self._T_tool is not None
        p = self.ctx.params
        T_up = translate(self._T_tool, (0, 0, p.lift_height))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, self._T_tool, T_up, base, n=2),
                       p.approach_speed_scale)

    def _retreat(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        return Navigate(self.ctx, NavGoal(backed_off(base, self.ctx.params.retreat_distance)), avoid=False)

    @property
    def on_floor(self) -> bool | None:
        """Whether the offers came for a part on the floor (``None`` before the first)."""
        return None if self.offer is None else bool(self.offer.on_floor)

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        unheard = False
        for env in inbox:
            m = env.msg
            if isinstance(m, HandoffOffer) and m.giver == self.giver:
                self.delay_seen = max(self.delay_seen, obs.t - env.sent)
                if self.offer is None or m.seq > self.offer.seq:
                    self.offer = m
                if m.part and self.part_name == UNKNOWN_PART:  # its name was lost on the way
                    self.part_name = m.part
                unheard = unheard or self.report_unheard(env.sent)
            elif isinstance(m, HandoffReleased) and m.giver == self.giver:
                self.released = True
        if unheard:  # the giver still offers: it did not hear the report (lost): say it again
            self._send_report(obs.t)
        return super().step(obs, inbox)


class _WaitOffer(Skill):
    """Wait for the first offer; fail after ``offer_wait_timeout``."""

    def __init__(self, receiver: HandoffReceiver) -> None:
        super().__init__()
        self.receiver = receiver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t0 = self.begin(obs.t)
        if self.receiver.offer is not None:
            self.succeed(obs.t)
        elif obs.t - t0 > self.receiver.ctx.params.offer_wait_timeout:
            self.fail(obs.t, f"no location from {self.receiver.giver} within "
                             f"{self.receiver.ctx.params.offer_wait_timeout:g} s", Result.TIMEOUT)
        return RobotCommand()


class _WaitRelease(Skill):
    """Wait for the giver's release report; go on without it ``release_timeout`` after the
    latest grasp report (setting ``lift_without_release``): a report repeated because the
    giver's offers showed it unheard starts the wait again, since the giver still holds the
    part."""

    def __init__(self, receiver: HandoffReceiver) -> None:
        super().__init__()
        self.receiver = receiver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t0 = self.begin(obs.t)
        r = self.receiver
        since = t0 if r.t_reported is None else max(t0, r.t_reported)
        if r.released:
            self.succeed(obs.t)
        elif obs.t - since > r.ctx.params.release_timeout:
            r.lift_without_release = True
            self.succeed(obs.t)
        return RobotCommand()
