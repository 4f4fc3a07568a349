"""Direct robot-to-robot handoff (paper §VI-C), giver and receiver.

Geometry. A handoff happens at a *cell*: the beam's centre ``H`` (at ``handoff_height`` minus
the grasp site's height) and a horizontal axis ``u`` from the giver to the receiver. The beam is
held along ``u``; the giver holds it at ``handoff_grasp_offset`` on its own side of the centre
(``H - offset u``), the receiver takes the other half (``H + offset u``): two grippers side by
side on the 0.14 m grip area. Each robot stands facing the other, its joint-1 axis
``handoff_reach`` behind its grasp point (:func:`handoff_cell`).

Protocol (messages go over the simulated network, :class:`~youbotsim.physics.network.Network`):

1. The giver (delivery robot) drives to its station in the cell, holding the part in the carry
   pose, fine-positions on its arm fix and presents the part (arm to the handoff pose).
2. From its own localized pose (newest base fix) and kinematic model (joint encoders + forward
   kinematics of its reduced model) it computes where the part is and where the receiver must
   grasp it, and broadcasts that (:class:`HandoffOffer`) every ``handoff_offer_period``.
3. The receiver (assembly robot) waits for an offer, drives to the matching station (the giver
   is an obstacle for its planner), fine-positions, localizes, brings its open gripper above the
   offered grasp point, re-targets if the newest offer has moved by more than
   ``handoff_position_tolerance`` / ``handoff_orientation_tolerance``, descends top-down,
   closes and judges the grasp from its finger encoders (a miss: re-open, rise, retry on the
   newest offer, up to ``handoff_retries`` times). Then it reports :class:`HandoffGrasped`.
4. The giver opens on that report, lifts its empty gripper clear of the part (the beam's end
   supports are wider than the open fingers, so it cannot slide out along its axis), reports
   :class:`HandoffReleased`, backs away and takes its carry pose. The receiver backs away with
   the part along the beam's axis once the release report arrives, or, if none arrives within ``release_timeout``, after it (a real robot
   cannot see the other gripper: pulling against a closed gripper is a physical tug that the
   friction decides). Then it lifts the part and takes the carry pose.

The receiver raises its arm to the wait pose (high above the handoff height) as soon as its
side starts, before the giver arrives: a receiver that just placed a part stands at home in its
carry pose, fingertips where the giver presents the beam's far end.

**On the floor.** A part whose grip area takes one gripper only (a 40 mm cube: the palm is
50 mm long; rule in :func:`handoff_on_floor`) cannot be handed over in the air. As in the
authors' prior work, the giver puts it on the floor for the other robot: same cell, same
stations, same messages. The giver sets the part down top-down at the cell centre (like a
placement, its axis along the cell's axis), opens, lifts its open gripper straight up and takes
its carry pose; then it broadcasts the part's pose as computed at the release (averaged fixes,
encoders, FK; level, at the part's resting height), with :attr:`HandoffOffer.on_floor` set,
and waits for the grasp report as in the air. The receiver localizes, comes down top-down on
the offered grasp point from ``pregrasp_height`` (a pick's), closes, judges from its encoders
(retries as in the air), reports, and after the release report lifts the part straight up by
``lift_height`` before it backs away. At the cell the part's grasp point is
``handoff_reach + handoff_grasp_offset`` from each robot's joint 1 (the stations do not move).

Nothing here decides an outcome: the skills only report what they believe. Whether the part
ended in the receiver's fingers is ground truth (:func:`handoff_outcome`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.ik import transform, yaw_rotation
from youbotsim.motion.navigation import NavGoal
from youbotsim.physics.network import Envelope
from youbotsim.physics.scene import CacheSlot
from youbotsim.skills.arm import (
    CARRY_HEIGHT,
    CARRY_REACH,
    carry_pose,
    grasp_tool_pose,
    inv,
    planar_yaw,
    pose_matrix,
    solve_tool,
    translate,
    vertical_path,
)
from youbotsim.skills.base import (
    Chain,
    Gripper,
    HeldPart,
    Localize,
    MoveArm,
    Navigate,
    RobotContext,
    Skill,
    SkillStatus,
)
from youbotsim.skills.params import SkillParams
from youbotsim.skills.pick import PickedPart
from youbotsim.physics.world import RobotCommand, RobotObservation

FloatArray = NDArray[np.float64]

#: height of the beam's grasp site above its part frame origin [m] (models/parts/beam.xml)
GRASP_SITE_Z = 0.008
#: the receiver's arm while it waits for the part and drives to its station [rad]: leaning
#: back from the bent home pose (joint 2 at -0.8 instead of -0.2), the tool 0.174 m ahead of
#: joint 1 and 0.39 m high, no part of the gripper beyond 0.194 m or below 0.369 m. That is
#: 0.08 m short of a floor handoff's part (0.275 m), clear of the giver's wrist and lower arm
#: above it while the giver sets the part down and lifts away (the home pose's fingers, 0.235 m
#: ahead and 0.269 m high, touched the giver's link 3 then: measured), and far above a beam
#: presented in the air (its top 0.187 m high).
WAIT_ARM = np.array([0.0, -0.8, 1.3, 1.6, 0.0])

#: length of the youBot's gripper palm along a part grasped top-down (the tool's x axis) [m]
#: (``gripper_palm_collision`` in models/youbot/youbot.xml, 2 x 0.025; reference/youbot.md)
PALM_LENGTH = 0.050


# --------------------------------------------------------------------------------------------
# messages
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HandoffOffer:
    """Giver -> receiver: where the part is and where to grasp it, as the giver computes it.

    Attributes:
        giver: sender.
        seq: increasing number of the offer.
        stamp: capture time of the base fix the computation used [s].
        T_world_part: the part's pose (4x4) from the giver's fix, encoders and FK.
        p_part_grasp: where the receiver should grasp, in the part frame [m].
        on_floor: the part rests on the floor (a floor handoff: ``stamp`` is then the time
            of the release, and the pose is the one computed then).
    """

    giver: str
    seq: int
    stamp: float
    T_world_part: FloatArray
    p_part_grasp: tuple[float, float, float]
    on_floor: bool = False


@dataclass(frozen=True)
class HandoffGrasped:
    """Receiver -> giver: my fingers are closed on the part (from my encoders)."""

    receiver: str
    offer_seq: int


@dataclass(frozen=True)
class HandoffReleased:
    """Giver -> receiver: my gripper is open."""

    giver: str


# --------------------------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HandoffCell:
    """Where a handoff happens.

    Attributes:
        center: the beam's centre H (x, y) [m].
        axis_yaw: yaw of the axis u from the giver to the receiver [rad].
        giver_station: giver base pose (x, y, yaw).
        receiver_station: receiver base pose (x, y, yaw).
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
    """The cell in front of a receiver standing at ``receiver_pose`` (x, y) after it turns to
    ``heading`` [rad]: the receiver's station is where it stands."""
    p = ctx.params
    d = p.handoff_grasp_offset + p.handoff_reach + float(ctx.j1_xy[0])
    c = (receiver_pose[0] + d * math.cos(heading), receiver_pose[1] + d * math.sin(heading))
    return handoff_cell(c, heading + math.pi, ctx)


def _present_part_pose(cell: HandoffCell, g: float) -> FloatArray:
    """Beam pose at the cell for a giver grasp at part x = ``g``: the giver's grasp point must be
    on its own side (H - |g| u), so the beam is turned by pi when ``g > 0``."""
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
            T_present = _present_part_pose(cell, g) @ inv(T_tool_part)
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


# --------------------------------------------------------------------------------------------
# the mode: in the air or on the floor
# --------------------------------------------------------------------------------------------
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


def _rest_height(held: HeldPart) -> float:
    """Height of the held part's frame above the floor at rest [m] (from its pick).

    Raises:
        PlanningError: the robot does not know it (the part did not come from a pick).
    """
    h = held.rest_height if isinstance(held, PickedPart) else math.nan
    if not math.isfinite(h):
        raise PlanningError(f"cannot set {held.part_name} down on the floor: its resting height is unknown")
    return float(h)


# --------------------------------------------------------------------------------------------
# giver
# --------------------------------------------------------------------------------------------
class HandoffGiver(Skill):
    """The delivery robot's side of the handoff. ``ctx.held`` must be the part.

    In the air (module doc) or, for a part whose grip area takes one gripper only
    (:func:`handoff_on_floor`), on the floor: the giver stands at the same station, sets the
    part down top-down at the cell centre (like a placement: above it, re-localize, lower
    it ``place_press`` into the floor, open), lifts its open gripper straight up and takes
    its carry pose, then broadcasts the part's pose on the floor (computed at the release
    from its averaged fixes, encoders and FK; :attr:`HandoffOffer.on_floor`) until the
    receiver reports its grasp, answers :class:`HandoffReleased` and backs away.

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
        #: the giver's tool point in the part frame [m]
        p_part_tool = (inv(self.held.T_tool_part) @ np.array([0, 0, 0, 1.0]))[:3]
        g = float(p_part_tool[0])
        ik = ctx.ik
        self.seq = 0
        self.t_last_offer = -math.inf
        self.t_offer_start: float | None = None
        self.grasped_by: str | None = None
        self.released_at: float | None = None
        self.offers_sent = 0
        self._fallback: Chain | None = None
        self._gave_up: str | None = None
        #: on the floor: the part's pose where it was released, from the giver's own knowledge
        self.T_world_part_floor: FloatArray | None = None
        self._floor_stamp = math.nan
        carry = ("carry_pose", lambda o: MoveArm(ctx, [carry_pose(ik, self.held.T_tool_part, q_ref=o.q_arm)]))
        tail = [
            ("report_released", lambda o: _SendReleased(self)),
            ("retreat", self._retreat),
        ]
        if not self.on_floor:
            self.T_world_part_present = _present_part_pose(cell, g)
            self.T_tool_present = self.T_world_part_present @ inv(self.held.T_tool_part)
            # the receiver's grasp: the other half of the grip area
            self.p_part_grasp_receiver = (-g, float(p_part_tool[1]), float(p_part_tool[2]))
            self.q_present_nominal = solve_tool(ik, self.T_tool_present, cell.giver_station)
            steps = [
                carry,
                ("navigate", self._navigate),
                ("localize", lambda o: Localize(ctx)),
                ("present", self._present),
                ("offer", self._offer),
                ("open", self._open),
                ("withdraw", self._withdraw),
            ] + tail + [("carry_empty", lambda o: MoveArm(ctx, [carry_pose(ik, q_ref=o.q_arm)]))]
        else:
            # the receiver grasps where the giver held it (the part's only grasp)
            self.p_part_grasp_receiver = tuple(float(v) for v in p_part_tool)
            self._floor_options = self._plan_floor()
            self.T_tool_floor = self._floor_options[0][1]
            steps = [
                carry,
                ("navigate", self._navigate),
                ("localize", lambda o: Localize(ctx)),
                ("above", self._floor_above),
                ("relocalize", lambda o: Localize(ctx, n=3)),
                ("set_down", self._floor_lower),
                ("open", self._floor_open),
                ("withdraw", self._floor_withdraw),
                ("carry_empty", lambda o: MoveArm(ctx, [carry_pose(ik, q_ref=o.q_arm)])),
                ("offer", self._offer),
            ] + tail
        self.chain = Chain(steps)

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
        x, y, yaw = self.cell.giver_station
        d = self.ctx.params.retreat_distance
        return Navigate(self.ctx, NavGoal((x - d * math.cos(yaw), y - d * math.sin(yaw), yaw)), avoid=False)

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
        z = _rest_height(self.held)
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
        from youbotsim.skills.place import lower_to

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
        self.T_world_part_floor = transform(yaw_rotation(yaw), (T[0, 3], T[1, 3], _rest_height(self.held)))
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
                                self.p_part_grasp_receiver, on_floor=True)
        fix = obs.fix
        if fix is None or self.held is None:
            return None
        T_world_tool = self.ctx.ik.tool_pose(obs.q_arm, fix.base_planar)
        T_world_part = T_world_tool @ self.held.T_tool_part
        self.seq += 1
        return HandoffOffer(self.ctx.name, self.seq, fix.stamp, T_world_part, self.p_part_grasp_receiver)

    @property
    def phase(self) -> str:
        return self.chain.phase

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        for env in inbox:
            m = env.msg
            if isinstance(m, HandoffGrasped) and self.grasped_by is None:
                self.grasped_by = m.receiver
        if self._fallback is not None:
            cmd = self._fallback.step(obs, inbox)
            if self._fallback.done and not self.done:
                self.fail(obs.t, self._gave_up or "gave up")
            return cmd
        cmd = self.chain.step(obs, inbox)
        if not self.done and self.chain.done:
            if self.chain.status == SkillStatus.SUCCEEDED:
                self.succeed(obs.t)
            elif self.chain.phase == "offer":
                # no grasp report in time: back away (in the air keeping the part; a part set
                # down stays on the floor), then report the failure
                self._gave_up = self.chain.reason
                self._fallback = Chain([("retreat", self._retreat)])
            else:
                self.fail(obs.t, self.chain.reason or "failed")
        return cmd


class _GiverOffer(Skill):
    """Broadcast offers every period until the receiver reports its grasp."""

    name = "offer"

    def __init__(self, giver: HandoffGiver) -> None:
        super().__init__()
        self.giver = giver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        g = self.giver
        p = g.ctx.params
        if self.t_start is None:
            self.t_start = obs.t
        if g.grasped_by is not None:
            self.succeed(obs.t)
            return RobotCommand()
        if obs.t - self.t_start > p.handoff_timeout:
            self.fail(obs.t, f"no grasp report from {g.receiver} within {p.handoff_timeout:g} s")
            return RobotCommand()
        if obs.t - g.t_last_offer >= p.handoff_offer_period - 1e-9:
            offer = g.compute_offer(obs)
            if offer is not None:
                g.ctx.radio.send(g.receiver, offer, obs.t)
                g.offers_sent += 1
                g.t_last_offer = obs.t
        return RobotCommand()


class _SendReleased(Skill):
    def __init__(self, giver: HandoffGiver) -> None:
        super().__init__()
        self.giver = giver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.giver.ctx.radio.send(self.giver.receiver, HandoffReleased(self.giver.ctx.name), obs.t)
        self.giver.released_at = obs.t
        self.succeed(obs.t)
        return RobotCommand()


# --------------------------------------------------------------------------------------------
# receiver
# --------------------------------------------------------------------------------------------
class HandoffReceiver(Skill):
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
        self._T_tool: FloatArray | None = None
        self.chain = Chain(self._steps(first=True))

    def _steps(self, first: bool) -> list:
        ctx = self.ctx
        ik = ctx.ik
        steps = []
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

    def _after_grasp_steps(self) -> list:
        ctx = self.ctx
        ik = ctx.ik
        carry = ("carry", lambda o: MoveArm(ctx, [carry_pose(ik, ctx.held.T_tool_part, q_ref=o.q_arm)]))
        head = [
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
        if the cell is known). The arm must be up before the giver comes: a receiver that
        placed a part waits in its carry pose (fingertips 0.188 m high, 0.16 m ahead of
        joint 1), right where the giver presents the part's far end; raising it later
        lifts the presented beam, which then turns in the giver's fingers and turns the
        giver's base (measured: 2 to 3 cm and 50 mrad in team trials), so the offers move
        out of the receiver's top-down reach."""
        arm = MoveArm(self.ctx, [self.q_wait])
        if self.cell is None:
            return arm
        return _Parallel(arm, Navigate(self.ctx, NavGoal(self.cell.receiver_station)))

    def _navigate(self, obs: RobotObservation) -> Skill:
        assert self.offer is not None
        near = obs.fix.base_planar[:2] if obs.fix is not None else None
        station = self.station_for(self.offer, near)
        # the arm waits high (home pose), clear of the presented part; the fine controller
        # servoes its marker
        marker = self.ctx.ik.arm_marker_position(self.q_wait, station)
        return _Parallel(MoveArm(self.ctx, [self.q_wait]),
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
                raise PlanningError(
                    f"grasp missed {self.attempts} time(s): the fingers closed to "
                    f"{obs.finger_opening * 1e3:.1f} mm"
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
        assert self.target is not None
        self.ctx.radio.send(self.giver, HandoffGrasped(self.ctx.name, self.target.seq), obs.t)
        return None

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
        x, y, yaw = base
        d = self.ctx.params.retreat_distance
        return Navigate(self.ctx, NavGoal((x - d * math.cos(yaw), y - d * math.sin(yaw), yaw)), avoid=False)

    @property
    def on_floor(self) -> bool | None:
        """Whether the offers came for a part on the floor (``None`` before the first)."""
        return None if self.offer is None else bool(self.offer.on_floor)

    @property
    def phase(self) -> str:
        return self.chain.phase

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        for env in inbox:
            m = env.msg
            if isinstance(m, HandoffOffer) and m.giver == self.giver:
                if self.offer is None or m.seq > self.offer.seq:
                    self.offer = m
            elif isinstance(m, HandoffReleased) and m.giver == self.giver:
                self.released = True
        return self.follow(self.chain, obs, inbox)


def offer_difference(a: HandoffOffer, b: HandoffOffer) -> tuple[float, float]:
    """(distance between the two offered grasp points [m], yaw difference of the part [rad])."""
    pa = a.T_world_part[:3, :3] @ np.asarray(a.p_part_grasp) + a.T_world_part[:3, 3]
    pb = b.T_world_part[:3, :3] @ np.asarray(b.p_part_grasp) + b.T_world_part[:3, 3]
    dyaw = abs((planar_yaw(a.T_world_part) - planar_yaw(b.T_world_part) + math.pi) % (2 * math.pi) - math.pi)
    return float(np.linalg.norm(pa - pb)), float(dyaw)


class _WaitOffer(Skill):
    def __init__(self, receiver: HandoffReceiver) -> None:
        super().__init__()
        self.receiver = receiver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        if self.receiver.offer is not None:
            self.succeed(obs.t)
        elif obs.t - self.t_start > self.receiver.ctx.params.offer_wait_timeout:
            self.fail(obs.t, f"no location from {self.receiver.giver} within "
                             f"{self.receiver.ctx.params.offer_wait_timeout:g} s")
        return RobotCommand()


class _WaitRelease(Skill):
    def __init__(self, receiver: HandoffReceiver) -> None:
        super().__init__()
        self.receiver = receiver

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        r = self.receiver
        if r.released:
            self.succeed(obs.t)
        elif obs.t - self.t_start > r.ctx.params.release_timeout:
            r.lift_without_release = True
            self.succeed(obs.t)
        return RobotCommand()


class _Parallel(Skill):
    """Run an arm skill and a base skill at once; done when both are (fails if either does)."""

    def __init__(self, arm: Skill, base: Skill) -> None:
        super().__init__()
        self.arm = arm
        self.base = base

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        a = self.arm.step(obs, inbox) if not self.arm.done else RobotCommand()
        b = self.base.step(obs, inbox)
        for s in (self.arm, self.base):
            if s.status == SkillStatus.FAILED and not self.done:
                self.fail(obs.t, s.reason or "failed")
        if not self.done and self.arm.done and self.base.done:
            self.succeed(obs.t)
        return RobotCommand(base_velocity=b.base_velocity, arm_q=a.arm_q, gripper_opening=a.gripper_opening)


# --------------------------------------------------------------------------------------------
# outcome (ground truth, for metrics and tests)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HandoffOutcome:
    """How a handoff ended, from the physics.

    Attributes:
        success: the part is held by the receiver's fingers (both pads in contact), off the
            floor, and not in the giver's fingers.
        reason: why not, or ``None``.
        held_by: robots whose both pads touch the part.
        on_floor: the part touches the floor.
    """

    success: bool
    reason: str | None
    held_by: tuple[str, ...]
    on_floor: bool


def handoff_outcome(world: "object", part_name: str, giver: str, receiver: str) -> HandoffOutcome:
    """Judge a handoff from the world's ground truth (never called by the skills)."""
    held = tuple(r for r in (giver, receiver) if part_name in world.parts_touching_fingers(r))  # type: ignore[attr-defined]
    on_floor = world.part_touches_floor(part_name)  # type: ignore[attr-defined]
    if receiver in held and giver not in held and not on_floor:
        return HandoffOutcome(True, None, held, on_floor)
    if on_floor:
        why = "the part fell" if not held else "the part rests on the floor"
    elif giver in held and receiver in held:
        why = "both robots still hold the part"
    elif giver in held:
        why = "the part stayed with the giver"
    else:
        why = "the part is in neither gripper"
    return HandoffOutcome(False, why, held, on_floor)
