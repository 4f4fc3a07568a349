"""The skill compositions the executor runs for the agents' activities, and their recoveries.

==================================  ===========================================================
activity                            skill (built here)
==================================  ===========================================================
``Fetch``                           :func:`pick_skill`: a pick from the cache slot, recovered
                                    if it fails with the gripper among the parts, then a back-off
                                    out of the station
``Fetch`` with every part reserved  :func:`cache_busy`: stand still a little, then fail
``Handoff`` give                    :func:`give_skill`: the giver, then park at a waiting pose
``Handoff`` take                    :func:`receive_skill`: the receiver, recovered if a motion
                                    after the grasp fails
``Place``                           :func:`place_skill`: approach, place, go home; recovered if
                                    it fails after the release
==================================  ===========================================================
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from youbotsim.blueprint import Pose
from youbotsim.errors import PlanningError
from youbotsim.executor.layout import BasePose
from youbotsim.executor.records import PhaseEntry, phase_log_of
from youbotsim.motion.navigation import NavGoal
from youbotsim.motion.planar import backed_off
from youbotsim.physics.network import Envelope
from youbotsim.physics.scene import CacheSlot
from youbotsim.physics.world import RobotCommand, RobotObservation
from youbotsim.skills.arm import carry_pose, translate, vertical_path
from youbotsim.skills.base import Chain, Gripper, MoveArm, Navigate, RobotContext, Skill, SkillStatus
from youbotsim.skills.handoff import HandoffCell, HandoffGiver, HandoffReceiver, giver_grasp_plan
from youbotsim.skills.pick import PickFromCache
from youbotsim.site.reach import PLACE_APPROACH, approach_and_retreat
from youbotsim.skills.place import PlaceAtPose
from youbotsim.skills.place_plan import PlacementPlan
from youbotsim.team.protocol import Result

from youbotsim.executor.claims import min_distance

if TYPE_CHECKING:
    from youbotsim.executor.claims import StationGate

#: after a pick the robot backs straight out of its station this far before it turns [m]
PICK_BACK_OFF = 0.3
#: a fetch that finds every part left reserved by other robots waits this long, then fails [s]
CACHE_BUSY_WAIT = 3.0
#: a placement waits at most this long for a station another robot claims [s] ...
CLAIM_WAIT = 240.0
#: ... at home: a robot farther than this from it drives there first [m]
HOME_NEAR = 0.15
#: a robot waiting for a station that stands in a claim's way steps forward (away from the
#: structure: homes face outward) by the first of these that clears the claim [m] ...
YIELD_STEPS = (0.3, 0.6, 0.9)
#: ... at most this many times in one placement
YIELD_MAX = 3
#: pick steps from which on the gripper may have touched the part in its slot
TOUCH_PHASES = frozenset({"descend", "close", "check_grasp", "lift", "carry"})

#: one step of a chain: its label and the factory of its skill (``None``: skip the step)
Step = tuple[str, Callable[[RobotObservation], Skill | None]]


# ============================================================================ per activity
def pick_skill(ctx: RobotContext, slot: CacheSlot, cell: HandoffCell, part_size: Sequence[float],
               aside: Sequence[BasePose] = ()) -> Skill:
    """Pick the part of ``slot`` (of box size ``part_size`` [m]) with a grasp that can be
    presented at ``cell``, then back straight out of the station: at the station the base's
    corners are about 1 cm from the row, so turning there sweeps the parts. A pick that never
    reached its station (the drive there failed: another robot stood in the way) drives to the
    first reachable of ``aside`` instead, away from the cache's stations, so that two robots
    kept off each other's stations do not stay there for good."""
    if part_size[0] < 4.0 * ctx.params.handoff_grasp_offset:
        # too short for two grippers side by side (cubes): grasp at the grasp site
        pick = PickFromCache(ctx, slot)
    else:
        p_grasp, flip = giver_grasp_plan(ctx, slot, cell)
        pick = PickFromCache(ctx, slot, p_part_grasp=p_grasp, flip=flip)
    back = backed_off(slot.station, PICK_BACK_OFF)
    return Parked(ctx, RecoverFailedPick(ctx, pick), back, label="back_off",
                  failed_park=lambda inner: () if reached_station(inner) else aside)


def reached_station(skill: Skill) -> bool:
    """Whether a pick's drive to its station succeeded (from its step log)."""
    chain = skill.chain
    return chain is not None and any(lab == "navigate" and st == SkillStatus.SUCCEEDED.value
                                     for (lab, _t0, _t1, st) in chain.log)


def cache_busy(ctx: RobotContext | None = None, aside: Sequence[BasePose] = ()) -> Skill:
    """In stock, but every part left is promised to another robot or has a robot standing at
    its station: wait a little before the agent asks again (not a retry every control
    period). With ``aside`` (the robot stands among the cache's stations), it then drives to
    the first reachable of those poses, so that it does not keep the stations blocked.
    The wait is the step ``wait_cache``: waiting, not busy (:data:`~youbotsim.executor.records.WAIT_PHASES`)."""
    why = "cache busy: every part left is reserved by another robot or has a robot at its station"
    wait = Chain([("wait_cache", lambda o: WaitThenFail(CACHE_BUSY_WAIT, why, Result.CACHE_BUSY))])
    if ctx is None or not aside:
        return wait
    parked = Parked(ctx, wait, aside[0], label="step_aside", alternates=aside[1:])
    parked.chain = wait  # the step aside is logged after the wait
    return parked


def give_skill(ctx: RobotContext, giver: HandoffGiver, park: BasePose, alternates: Sequence[BasePose],
               choose: Callable[[], Sequence[BasePose]] | None = None) -> Skill:
    """Run ``giver``, then park at ``park`` (or the first reachable of ``alternates``; with
    ``choose``, at the poses it gives when the park begins, in its order)."""
    return Parked(ctx, giver, park, alternates=alternates, choose=choose)


def receive_skill(ctx: RobotContext, giver: str, label: str, part_type: str) -> Skill:
    """Take a part of ``part_type`` (labelled ``label``) from ``giver``; if a motion after the
    grasp fails while the robot holds the part, :func:`after_grasp_recovery` takes over."""
    receiver = HandoffReceiver(ctx, giver, label, part_type)
    return ChainWithRecovery(Chain([("take", lambda o: receiver)]), receiver,
                             lambda: after_grasp_recovery(ctx), released=holds_after_release)


def place_skill(ctx: RobotContext, pose: Pose, home: BasePose | None) -> Skill:
    """Place the held part at its blueprint ``pose`` (see :func:`approach_then_place`)."""
    return approach_then_place(ctx, PlaceAtPose(ctx, pose), home)


def approach_then_place(ctx: RobotContext, place: PlaceAtPose, home: BasePose | None,
                        approach: BasePose | None = None) -> Skill:
    """Drive to ``approach`` (default: :data:`PLACE_APPROACH` behind the placement station),
    facing as at the station, run ``place`` (which drives straight in and backs out), then
    return to ``home`` (an idle robot parked at the structure would block the others' paths
    and the cache)."""
    approach = approach or backed_off(place.station, PLACE_APPROACH)
    steps: list[Step] = [
        ("approach", lambda o: Navigate(ctx, NavGoal(approach))),
        ("place", lambda o: place),
    ]
    if home is not None:
        steps.append(("home", lambda o: Navigate(ctx, NavGoal(home))))
    chain = Chain(steps)
    return ChainWithRecovery(chain, place, lambda: after_release_recovery(ctx, place, home))


#: one placement candidate as the executor runs it: its plans (the part either way round),
#: the pose where the robot turns before it drives in and the one it backs off to after the
#: release (``None``: straight back from the station), the carry pose's height (``None``: the
#: default) and whether it drives in and out along straight lines (:mod:`youbotsim.site.sweep`)
PlacementGroup = tuple[Sequence[PlacementPlan], "BasePose | None", "BasePose | None", "float | None", bool]


class CandidatePlacement(Skill):
    """Place the held part at ``pose`` from the first of ``groups`` that works: each group is
    one placement station candidate of the site plan (its plans: the part either way round),
    best first. When a group fails before the gripper opened (its navigation found the goal
    blocked or no path, or an arm step failed) while the robot still holds the part, the arm
    goes back to the carry pose, the robot drives home and the next group is tried; ``failed``
    (kept by the caller across attempts) gets each failed group's stations and reason, so no
    attempt tries them again unchanged. Fails with every group's reason when none is left.

    With a ``gate`` (:class:`~youbotsim.executor.claims.StationGate`, several assembly robots
    on the site) the robot claims a group's drive points before it drives there and takes the
    best group no other robot's claim keeps it off; while every group is kept off it stands
    still at home (driving there first if the handoff left it elsewhere) holding a pending
    claim on its best one (see :mod:`youbotsim.executor.claims`),
    and fails after ``claim_wait`` [s] naming the robot whose claim kept it off.

    Args:
        ctx: the robot's context; it holds the part.
        pose: the blueprint pose.
        groups: the candidates, best first (non-empty): each its plans, the pose where the
            robot turns before driving in (``None``: :data:`PLACE_APPROACH` straight back),
            the one it backs off to after the release (``None``: ``retreat_distance`` back),
            its carry height (``None``: the default) and whether its drives are straight.
        home: where to go after a placement (``None``: stay).
        failed: the caller's list of (stations, reason) of failed groups (appended to).
        gate: the robot's claims for this placement (``None``: claim nothing).
        claim_wait: longest wait for a station another robot claims [s].
        resolve: how a group clears the parts already placed in 3D, asked once per group
            when it is next to be tried (:func:`~youbotsim.site.reach.group_clearance`): its
            plans that clear them, the carry height and whether the drives are straight, or
            why none clears (the group is then dropped, its reason kept); ``None``: the
            groups as given.
    """

    def __init__(self, ctx: RobotContext, pose: Pose, groups: Sequence[PlacementGroup],
                 home: BasePose | None, failed: list[tuple[tuple[BasePose, ...], str]],
                 gate: "StationGate | None" = None, claim_wait: float = CLAIM_WAIT,
                 resolve: "Callable[[PlacementGroup], tuple[list[PlacementPlan], float | None, bool] | str] | None" = None
                 ) -> None:
        super().__init__()
        if not groups:
            raise PlanningError("no placement candidate to try")
        self.ctx = ctx
        self.pose = pose
        self.groups = [(list(g[0]), g[1], g[2], g[3], bool(g[4])) for g in groups]
        self.home = home
        self.failed = failed
        self.gate = gate
        self.claim_wait = float(claim_wait)
        self.reasons: list[str] = []
        self._log: list[PhaseEntry] = []
        self._left = list(range(len(self.groups)))  # groups not tried yet, best first
        self._resolve = resolve
        self._resolved: set[int] = set() if resolve is not None else set(self._left)
        self._k = -1
        self._points = [self._drive_points(g) for g in self.groups]
        self._between: Skill | None = None  # carry pose and home between two groups
        self._t_wait = self._t_wait_log = math.nan
        self._homed = False  # went home to wait for a claimed station
        self._yields = 0  # stepped out of another robot's claimed drive points
        self._where: tuple[float, float, float] | None = None  # the latest localization fix
        self.place: PlaceAtPose | None = None
        self.current: Skill | None = None
        self.chain = None
        if gate is None and self._front():
            self._go(self._left[0])

    def _usable(self, k: int) -> bool:
        """Whether group ``k`` clears the placed parts (resolved on first asking; a group
        that does not is dropped from the groups left, with its reason)."""
        if k in self._resolved:
            return True
        assert self._resolve is not None
        plans, approach, retreat = self.groups[k][0], self.groups[k][1], self.groups[k][2]
        way = self._resolve(self.groups[k])
        if isinstance(way, str):
            self._left.remove(k)
            self.reasons.append(f"candidate {k + 1} at {_fmt(plans[0].station)}: {way}")
            return False
        self.groups[k] = (list(way[0]), approach, retreat, way[1], bool(way[2]))
        self._resolved.add(k)
        return True

    def _front(self) -> bool:
        """Resolve the groups left from the best until one clears; False if none does."""
        while self._left and not self._usable(self._left[0]):
            pass
        return bool(self._left)

    @property
    def phase(self) -> str:
        if self._between is not None:
            return self._between.phase
        return self.current.phase if self.current is not None else "wait_station"

    def phase_log(self) -> list[PhaseEntry]:
        now = phase_log_of(self.current) if self.current is not None else []
        return sorted(self._log + now, key=lambda e: e[1])

    def _drive_points(self, group: PlacementGroup) -> np.ndarray:
        """Where the robot stands for ``group``: its stations, approach and retreat (x, y)."""
        plans, approach, retreat = group[0], group[1], group[2]
        st = plans[0].station
        pts = [p.station[:2] for p in plans]
        pts += [q[:2] for q in approach_and_retreat(st, approach, retreat, self.ctx.params.retreat_distance)]
        return np.asarray(pts, dtype=float)

    def _stations(self) -> tuple[BasePose, ...]:
        return tuple(tuple(round(float(v), 6) for v in o.station) for o in self.groups[self._k][0])  # type: ignore[misc]

    def _go(self, k: int) -> None:
        self._left.remove(k)
        self._k = k
        plans, approach, retreat, carry_height, straight = self.groups[k]
        self.place = PlaceAtPose(self.ctx, self.pose, plans=plans, retreat_pose=retreat,
                                 carry_height=carry_height, straight=straight)
        self.current = approach_then_place(self.ctx, self.place, self.home, approach)

    def _choose(self, now: float) -> bool:
        """Claims (module doc of :mod:`youbotsim.executor.claims`): start the best group no
        other robot keeps this one off; True when one started."""
        gate = self.gate
        assert gate is not None
        if math.isnan(self._t_wait):
            self._t_wait = self._t_wait_log = now
        if not self._front():
            self.fail(now, f"every placement candidate failed: {'; '.join(self.reasons)}", Result.BLOCKED)
            return False
        free = next((k for k in list(self._left)
                     if gate.book.blocker(self._points[k], gate.stamp, now) is None and self._usable(k)), None)
        if not self._left:
            self.fail(now, f"every placement candidate failed: {'; '.join(self.reasons)}", Result.BLOCKED)
            return False
        gate.want(self._points[self._left[0] if free is None else free], now)
        if free is None and self._yield(now):
            return False
        if free is None and not self._homed and self.home is not None and self._away_from_home():
            # wait at home, not where the handoff left the robot (a floor handoff ends at the
            # cell, nearer the structure: in another robot's way)
            self._homed = True
            home = self.home
            self._between = _Tolerant(Chain([("wait_home", lambda o: Navigate(self.ctx, NavGoal(home)))]))
            return False
        if free is not None and gate.settled(now):
            gate.activate(now)
            self._log.append(("wait_station", self._t_wait_log, now, "succeeded"))
            self._t_wait = math.nan
            self._go(free)
            return True
        if now - self._t_wait > self.claim_wait:
            who = gate.book.blocker(self._points[self._left[0]], gate.stamp, now)
            by = f" by {who.sender} (placing {who.part})" if who is not None and who.part else (
                f" by {who.sender}" if who is not None else "")
            self._log.append(("wait_station", self._t_wait_log, now, "failed"))
            self.fail(now, f"every placement station kept off for {now - self._t_wait:.0f} s: claimed{by}", Result.BLOCKED)
        return False

    def _yield(self, now: float) -> bool:
        """While waiting: if the robot stands in the way of a claim it must keep off, step
        forward (its heading; at home that is away from the structure) by the first of
        :data:`YIELD_STEPS` that clears every such claim's points. True when it goes."""
        gate, base = self.gate, self._position()
        if gate is None or base is None or self._yields >= YIELD_MAX:
            return False
        here = (float(base[0]), float(base[1]))
        ways = gate.book.in_the_way(here, gate.stamp, now)
        if not ways:
            return False
        yaw = float(base[2])
        for d in YIELD_STEPS:
            goal = (here[0] + d * math.cos(yaw), here[1] + d * math.sin(yaw), yaw)
            if all(min_distance(np.array([goal[:2]]), p) >= gate.book.clearance for p in ways):
                self._yields += 1
                self._homed = True  # wait where it stepped to, not back at home in the way
                self._between = _Tolerant(Chain([("yield", lambda o, g=goal: Navigate(self.ctx, NavGoal(g)))]))
                return True
        return False

    def _position(self) -> Sequence[float] | None:
        """Where the robot stands (x, y, yaw): its latest localization fix, else its base
        estimate. The estimate alone goes stale: a handoff's receiver moves its base after its
        last estimate (the floor handoff's carry), and a waiting robot runs no localization."""
        return self._where if self._where is not None else self.ctx.base_estimate

    def _away_from_home(self) -> bool:
        """The robot (:meth:`_position`) stands more than :data:`HOME_NEAR` from its home."""
        base, home = self._position(), self.home
        if base is None or home is None:
            return False
        return math.hypot(float(base[0]) - home[0], float(base[1]) - home[1]) > HOME_NEAR

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        now = obs.t
        if obs.fix is not None:  # the values of ``fix.base_planar``, without its array
            b = obs.fix.base
            self._where = (float(b.position[0]), float(b.position[1]), b.yaw)
        if self.gate is not None:
            self.gate.tick(now)
        if self._between is not None:
            cmd = self._between.step(obs, inbox)
            if self._between.done:
                self._log += phase_log_of(self._between)
                self._between = None
                self._t_wait_log = now
                if self.gate is None:
                    if self._front():
                        self._go(self._left[0])
                    else:
                        self.fail(now, f"every placement candidate failed: {'; '.join(self.reasons)}",
                                  Result.BLOCKED)
            return cmd
        if self.current is None and self.gate is None and not self._left:  # none cleared at the start
            self.fail(now, f"every placement candidate failed: {'; '.join(self.reasons)}", Result.BLOCKED)
            return RobotCommand()
        if self.current is None and not self._choose(now):
            return RobotCommand()
        assert self.current is not None and self.place is not None
        cmd = self.current.step(obs, inbox)
        if self.gate is not None and self.current.phase in ("home", "recover_carry"):
            self.gate.release(now)  # backed off the station, heading home
        if self.done or not self.current.done:
            return cmd
        if self.gate is not None:
            self.gate.release(now)
        if self.current.status == SkillStatus.SUCCEEDED:
            self.succeed(now)
            return cmd
        reason = self.current.reason or "failed"
        self._log += phase_log_of(self.current)
        self.reasons.append(f"candidate {self._k + 1} at {_fmt(self.groups[self._k][0][0].station)}: {reason}")
        self.failed.append((self._stations(), reason))
        released = gripper_opened(self.place)
        if released or self.ctx.held is None:
            self.fail_as(self.current, now, reason)
            return cmd
        if not self._front():
            self.fail_as(self.current, now, f"every placement candidate failed: {'; '.join(self.reasons)}")
            return cmd
        self.current = None
        carry = MoveArm(self.ctx, [carry_pose(self.ctx.ik, self.ctx.held.T_tool_part, q_ref=obs.q_arm,
                                              height=self.groups[self._k][3])])
        steps: list[Step] = [("retry_carry", lambda o: carry)]
        if self.home is not None:  # wait for the next station away from the structure
            home = self.home
            steps.append(("retry_home", lambda o: Navigate(self.ctx, NavGoal(home))))
        self._between = _Tolerant(Chain(steps))
        return cmd


class NavigateFirst(Skill):
    """Drive to the first of ``goals`` that works: when the navigation to one fails (blocked
    for ``nav_blocked_timeout``, no path), the next is tried; none is tried twice. Fails with
    every goal's reason."""

    def __init__(self, ctx: RobotContext, goals: Sequence[BasePose]) -> None:
        super().__init__()
        if not goals:
            raise PlanningError("no navigation goal to try")
        self.ctx = ctx
        self.goals = list(goals)
        self.reasons: list[str] = []
        self._k = 0
        self.current = Navigate(ctx, NavGoal(self.goals[0]))

    @property
    def phase(self) -> str:
        return "navigate"

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        cmd = self.current.step(obs, inbox)
        if self.done or not self.current.done:
            return cmd
        if self.current.status == SkillStatus.SUCCEEDED:
            self.succeed(obs.t)
            return cmd
        self.reasons.append(f"to {_fmt(self.goals[self._k])}: {self.current.reason}")
        self._k += 1
        if self._k >= len(self.goals):
            self.fail_as(self.current, obs.t, "; ".join(self.reasons) if len(self.reasons) > 1 else (self.current.reason or "failed"))
        else:
            self.current = Navigate(self.ctx, NavGoal(self.goals[self._k]))
        return cmd


class _Tolerant(Skill):
    """Runs ``chain`` and ends when it ends, whatever its outcome (logged by the chain)."""

    def __init__(self, chain: Chain) -> None:
        super().__init__()
        self.chain = chain

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        cmd = self.chain.step(obs, inbox)
        if self.chain.done and not self.done:
            self.succeed(obs.t)
        return cmd


def _fmt(pose: Sequence[float]) -> str:
    return f"({pose[0]:.3f}, {pose[1]:.3f}) m heading {math.degrees(pose[2]):.0f} deg"


# ============================================================================ recoveries
def after_release_recovery(ctx: RobotContext, place: PlaceAtPose, home: BasePose | None) -> Chain:
    """When a placement fails after the gripper opened at the target (the part is down; e.g.
    the straight withdrawal is out of reach), raise the open gripper as far straight up as
    the arm reaches, back away, take the carry pose and go home."""

    def rise(o: RobotObservation) -> Skill | None:
        T_from = translate(place.T_tool_target, (0, 0, -ctx.params.place_press))
        return straight_up(ctx, T_from, place.T_tool_target, (ctx.params.lift_height, 0.06, 0.04, 0.03, 0.02))

    def retreat(o: RobotObservation) -> Skill:
        # the placement's own retreat failed (e.g. its goal in another robot's disk): not
        # again unchanged, a shorter one instead
        failed = any(lab == "retreat" and st == "failed" for (lab, _t0, _t1, st) in place.phase_log())
        short = backed_off(place.station, 0.5 * ctx.params.retreat_distance)
        return NavigateFirst(ctx, [short] if failed else [place.retreat_goal(), short])

    # back away before folding the arm: a joint move to the carry pose at the station sweeps
    # the open fingers back through the part just placed
    steps: list[Step] = [
        ("recover_rise", rise),
        ("recover_retreat", retreat),
        ("recover_carry", lambda o: MoveArm(ctx, [carry_pose(ctx.ik, q_ref=o.q_arm, height=place.carry_height)])),
    ]
    if home is not None:
        steps.append(("home", lambda o: Navigate(ctx, NavGoal(home))))
    return Chain(steps)


def after_grasp_recovery(ctx: RobotContext) -> Chain:
    """The receiver holds the part but a motion after the grasp failed (e.g. a trajectory to
    the carry pose at a joint limit): take the carry pose kept inside the joint ranges and
    back away."""

    def inside(o: RobotObservation) -> Skill:
        # a joint at (or a hair beyond) its limit makes every planned trajectory "leave the
        # range": servo straight back inside first
        return ServoTo(np.clip(o.q_arm, ctx.ik.q_min + 0.02, ctx.ik.q_max - 0.02), 1.0)

    def carry(o: RobotObservation) -> Skill:
        held = ctx.held
        q = carry_pose(ctx.ik, held.T_tool_part if held is not None else None, q_ref=o.q_arm)
        q = np.clip(q, ctx.ik.q_min + 0.02, ctx.ik.q_max - 0.02)
        return MoveArm(ctx, [q])

    def retreat(o: RobotObservation) -> Skill | None:
        base = ctx.base_estimate
        if base is None:
            return None
        x, y, yaw = (float(v) for v in base)
        return Navigate(ctx, NavGoal(backed_off((x, y, yaw), ctx.params.retreat_distance)), avoid=False)

    return Chain([("recover_inside", inside), ("recover_carry", carry), ("recover_retreat", retreat)])


def straight_up(ctx: RobotContext, T_from: np.ndarray, T_ref: np.ndarray, heights: Sequence[float]) -> Skill | None:
    """A vertical tool stroke from ``T_from`` up to the first of ``heights`` [m] above
    ``T_ref`` that the arm reaches, at the approach speed; ``None`` without a base estimate
    or if none is reachable."""
    base = ctx.base_estimate
    if base is None:
        return None
    for h in heights:
        try:
            path = vertical_path(ctx.ik, T_from, translate(T_ref, (0, 0, h)), base, n=2)
        except PlanningError:
            continue
        return MoveArm(ctx, path, ctx.params.approach_speed_scale)
    return None


def gripper_opened(place: Skill) -> bool:
    """The placement's gripper opened (its ``open`` step succeeded)."""
    return any(lab == "open" and st == "succeeded" for (lab, _t0, _t1, st) in place.phase_log())


def holds_after_release(receiver: Skill) -> bool:
    """The receiver grasped and the giver let go (its steps past ``wait_release`` began)."""
    return any(lab == "wait_release" and st == "succeeded" for (lab, _t0, _t1, st) in receiver.phase_log())


# ============================================================================ skill wrappers
class WaitThenFail(Skill):
    """Stands still for ``duration`` [s], then fails with ``reason`` and ``result``."""

    def __init__(self, duration: float, reason: str, result: Result = Result.FAILED) -> None:
        super().__init__()
        self.duration = float(duration)
        self.why = reason
        self.why_result = result

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t0 = self.begin(obs.t)
        if not self.done and obs.t - t0 >= self.duration:
            self.fail(obs.t, self.why, self.why_result)
        return RobotCommand()


class SucceedAtOnce(Skill):
    """Succeeds at once (nothing to do)."""

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if not self.done:
            self.begin(obs.t)
            self.succeed(obs.t)
        return RobotCommand()


class ServoTo(Skill):
    """Hold the arm servo targets at ``q`` [rad] for ``duration`` [s] (no trajectory)."""

    def __init__(self, q: np.ndarray, duration: float) -> None:
        super().__init__()
        self.q = tuple(float(v) for v in q)
        self.duration = float(duration)

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t0 = self.begin(obs.t)
        if not self.done and obs.t - t0 >= self.duration:
            self.succeed(obs.t)
        return RobotCommand(arm_q=self.q)


class ChainWithRecovery(Skill):
    """A chain presented as one skill; ``phase`` shows the inner skill's phase. If the inner
    skill fails after ``released(inner)`` (default: :func:`gripper_opened`, the placement's
    gripper opened at the target), ``recovery`` takes over and the skill reports success if the
    recovery succeeds (what the robot itself knows: it let go of the part at the target pose).

    Args:
        chain: the steps; the one labelled ``place`` or ``take`` runs ``inner``.
        inner: the skill whose phase and log show through.
        recovery: builds the recovery chain (``None``: no recovery).
        released: whether a failure of ``inner`` is recovered.
    """

    def __init__(
        self,
        chain: Chain,
        inner: Skill,
        recovery: Callable[[], Chain] | None = None,
        released: Callable[[Skill], bool] | None = None,
    ) -> None:
        super().__init__()
        self.chain = chain
        self.inner = inner
        self.recovery_factory = recovery
        self.recoverable = released or gripper_opened
        self.recovering: Chain | None = None
        self.recovered_from: str | None = None
        self.recovered_result = Result.FAILED
        self.inner_label = next((lab for lab, _f in chain.steps if lab in ("place", "take")), "")

    @property
    def phase(self) -> str:
        if self.recovering is not None:
            return self.recovering.phase
        p = self.chain.phase
        return self.inner.phase if p == self.inner_label else p

    def phase_log(self) -> list[PhaseEntry]:
        """The steps run so far: this chain's (but the inner skill's own entry), the inner
        skill's and the recovery's, in start order."""
        out = [e for e in self.chain.log if e[0] != self.inner_label]
        out += phase_log_of(self.inner)
        if self.recovering is not None:
            out += list(self.recovering.log)
        return sorted(out, key=lambda e: e[1])

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        if self.recovering is not None:
            cmd = self.recovering.step(obs, inbox)
            if not self.done and self.recovering.done:
                if self.recovering.status == SkillStatus.SUCCEEDED:
                    self.succeed(obs.t)
                else:
                    self.fail(obs.t, f"{self.recovered_from}; recovery: {self.recovering.reason}",
                              self.recovered_result)
            return cmd
        cmd = self.chain.step(obs, inbox)
        if not self.done and self.chain.done:
            if self.chain.status == SkillStatus.SUCCEEDED:
                self.succeed(obs.t)
            elif self.recovery_factory is not None and self.recoverable(self.inner):
                self.recovered_from = self.chain.reason
                self.recovered_result = self.chain.result or Result.FAILED
                self.recovering = self.recovery_factory()
            else:
                self.fail_as(self.chain, obs.t)
        return cmd


class Parked(Skill):
    """Runs ``inner``, then (whatever its outcome) drives to ``park``; reports ``inner``'s
    outcome. An idle delivery robot left at a giver station would block the next one; one
    leaving a pick station must back out before it turns. If ``park`` stays blocked, it tries
    ``alternates`` in turn (a robot stuck next to a giver station blocks the others queueing
    there). ``choose``, called when the park begins, may give the poses in the order to try
    instead (e.g. those another robot stands at last). ``failed_park``, given the inner skill
    when it failed, may name other poses to park at instead (the first, then the rest in turn;
    none: ``park`` as usual), with the step labelled ``step_aside``. ``chain`` is the inner skill's chain, with the park step
    appended to its log."""

    def __init__(self, ctx: RobotContext, inner: Skill, park: BasePose, label: str = "park",
                 alternates: Sequence[BasePose] = (),
                 failed_park: Callable[[Skill], Sequence[BasePose]] | None = None,
                 choose: Callable[[], Sequence[BasePose]] | None = None) -> None:
        super().__init__()
        self.ctx = ctx
        self.inner = inner
        self.park_pose = park
        self.label = label
        self.alternates = list(alternates)
        self.failed_park = failed_park
        self.choose = choose
        self.chain = inner.chain
        self._park: Navigate | None = None
        self._t_park = 0.0

    @property
    def phase(self) -> str:
        return self.label if self._park is not None else self.inner.phase

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        if self._park is None:
            cmd = self.inner.step(obs, inbox)
            if not self.inner.done:
                return cmd
            if self.failed_park is not None and self.inner.status != SkillStatus.SUCCEEDED:
                instead = list(self.failed_park(self.inner))
                if instead:
                    self.park_pose, self.alternates, self.label = instead[0], instead[1:], "step_aside"
            elif self.choose is not None:
                # the poses in the order to try, judged now: who stands where has changed
                # since the inner skill began
                order = list(self.choose())
                if order:
                    self.park_pose, self.alternates = order[0], order[1:]
            self._park = Navigate(self.ctx, NavGoal(self.park_pose))
            self._t_park = obs.t
            return cmd
        cmd = self._park.step(obs, inbox)
        if self._park.done and not self.done:
            if self.chain is not None:
                self.chain.log.append((self.label, self._t_park, obs.t, self._park.status.value))
            if self._park.status != SkillStatus.SUCCEEDED and self.alternates:
                self._park = Navigate(self.ctx, NavGoal(self.alternates.pop(0)))
                self._t_park = obs.t
                return cmd
            if self.inner.status == SkillStatus.SUCCEEDED:
                self.succeed(obs.t)
            else:
                self.fail_as(self.inner, obs.t)
        return cmd


class RecoverFailedPick(Skill):
    """Runs a pick; if it fails once the gripper may be down among the parts (from its
    ``descend`` step on, :data:`TOUCH_PHASES`), it opens the gripper, raises the tool straight
    up by ``pregrasp_height`` (from the encoders' tool pose), takes the carry pose, and only
    then reports the pick's failure: otherwise the base backs out with the fingers down beside
    a part and drags it through the other slots.

    ``chain`` is the pick's chain (its log gets the recovery steps appended)."""

    def __init__(self, ctx: RobotContext, pick: PickFromCache) -> None:
        super().__init__()
        self.ctx = ctx
        self.pick = pick
        self.chain = pick.chain
        self._recovery: Chain | None = None

    @property
    def phase(self) -> str:
        return self._recovery.phase if self._recovery is not None else self.pick.phase

    def _rise(self, o: RobotObservation) -> Skill | None:
        base = self.ctx.base_estimate
        if base is None:
            return None
        T_now = self.ctx.ik.tool_pose(o.q_arm, base)
        return straight_up(self.ctx, T_now, T_now, (self.ctx.params.pregrasp_height, 0.06, 0.04, 0.02))

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        if self._recovery is None:
            cmd = self.pick.step(obs, inbox)
            if not self.pick.done or self.done:
                return cmd
            reached = {lab for (lab, *_r) in self.pick.chain.log} | {self.pick.chain.phase}
            if self.pick.status == SkillStatus.SUCCEEDED:
                self.succeed(obs.t)
                return cmd
            if not reached & TOUCH_PHASES:
                self.fail_as(self.pick, obs.t)
                return cmd
            self.ctx.held = None
            self._recovery = Chain([
                ("recover_open", lambda o: Gripper(self.ctx, close=False)),
                ("recover_rise", self._rise),
                ("recover_carry", lambda o: MoveArm(self.ctx, [carry_pose(self.ctx.ik, q_ref=o.q_arm)])),
            ])
            return cmd
        cmd = self._recovery.step(obs, inbox)
        if self._recovery.done and not self.done:
            self.chain.log.extend(self._recovery.log)
            reason = self.pick.reason or "failed"
            if self._recovery.status != SkillStatus.SUCCEEDED:
                reason += f"; recovery: {self._recovery.reason}"
            self.fail_as(self.pick, obs.t, reason)
        return cmd
