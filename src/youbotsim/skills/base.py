"""The skill protocol and the primitives skills are built from.

A **skill** is a non-blocking state machine. Every control period the world's loop calls
``skill.step(obs, inbox)`` with the robot's :class:`~youbotsim.physics.world.RobotObservation` (encoders,
odometry, its own newest localization fix and the other robots' fixes) and the network messages
delivered to it since the last call, and gets back a :class:`~youbotsim.physics.world.RobotCommand`.
A skill never touches ``MjData``. Its :attr:`Skill.status` is ``RUNNING`` until it ends in
``SUCCEEDED`` or ``FAILED``; on failure :attr:`Skill.reason` says why (for logs) and
:attr:`Skill.result` how, as a :class:`~youbotsim.team.protocol.Result` decided where the
failure was sensed (a wrapper passes its inner skill's on). :attr:`Skill.phase` and
:meth:`Skill.phase_log` name the step it is at and the steps it ran.

Primitives (each a skill of its own):

- :class:`Navigate`: the :class:`~youbotsim.motion.navigation.Navigator` (global planner, tracker,
  precision controller on the arm fix), with the other robots as obstacles at their fixes; its
  world-frame output is turned into the body-frame command with the robot's own fix yaw.
- :class:`MoveArm`: a ruckig joint trajectory (:func:`~youbotsim.motion.trajectory.plan_joint_trajectory`)
  planned once from the encoders, sampled on the simulation clock with the servo velocity
  feed-forward; done when the encoders are within tolerance of the goal.
- :class:`Gripper`: open or close (force-limited) and wait for the finger encoders to settle.
- :class:`Localize`: stand still and average fresh fixes into a base pose estimate.
- :class:`Wait`; :class:`Parallel`, an arm skill and a base skill at once; and :class:`Chain`,
  which runs steps one after another; each step is a factory called with the observation at
  the moment it starts, so targets use the newest fix. :class:`ChainSkill` is the base of the
  skills made of a chain (pick, place, handoff).

:class:`RobotContext` holds what one robot's skills share: its name, its own reduced kinematic
model and mink IK (:class:`~youbotsim.motion.ik.ArmIK`), the parameters, the cost map and its radio.
"""

from __future__ import annotations

import abc
import enum
import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.ik import ArmIK
from youbotsim.physics.localization import Fix
from youbotsim.motion.navigation import (
    ControlStatus,
    CostMap,
    NavGoal,
    Navigator,
    NavigatorParams,
    Obstacle,
    PrecisionParams,
    arena_cost_map,  # re-exported: the skills' users build their maps with it
    obstacles_from_fixes,
    world_to_body3,
)
from youbotsim.physics.network import Envelope, Network
from youbotsim.physics.robot import GRIPPER_OPEN_CTRL, RobotIndex
from youbotsim.team.protocol import Result
from youbotsim.skills.params import SkillParams
from youbotsim.motion.trajectory import ArmLimits, BaseLimits, JointTrajectory, plan_joint_trajectory
from youbotsim.physics.world import RobotCommand, RobotObservation

FloatArray = NDArray[np.float64]

class SkillStatus(enum.Enum):
    """Where a skill is."""

    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


class Skill(abc.ABC):
    """Base class of every skill: a status, a failure reason, start and end times.

    A subclass implements :meth:`step`, calls :meth:`begin` at its top (the start time is
    that of the first step) and ends itself with :meth:`succeed` or :meth:`fail`. A skill
    made of steps keeps them in :attr:`chain`; its :attr:`phase` and :meth:`phase_log` then
    come from the chain (:class:`ChainSkill` is such a skill).
    """

    name: str = "skill"
    #: the steps the skill runs, if it is made of steps
    chain: "Chain | None" = None

    def __init__(self) -> None:
        self.status = SkillStatus.RUNNING
        #: ``status is not RUNNING``, kept as a plain attribute (read several times a period
        #: by every skill chain; only :meth:`succeed` and :meth:`fail` change the status)
        self.done = False
        self.reason: str | None = None
        #: how it failed (None while running or after a success)
        self.result: Result | None = None
        self.t_start: float | None = None
        self.t_end: float | None = None

    @property
    def phase(self) -> str:
        """The label of the step running now (``""`` for a skill without steps)."""
        return self.chain.phase if self.chain is not None else ""

    def phase_log(self) -> list[tuple[str, float, float, str]]:
        """The steps run so far as (label, t_start [s], t_end [s], status)."""
        return list(self.chain.log) if self.chain is not None else []

    def begin(self, t: float) -> float:
        """Record ``t`` [s] as the start time if this is the first step; the start time [s]."""
        if self.t_start is None:
            self.t_start = t
        return self.t_start

    def succeed(self, t: float) -> None:
        self.status = SkillStatus.SUCCEEDED
        self.done = True
        self.t_end = t

    def fail(self, t: float, reason: str, result: Result = Result.FAILED) -> None:
        """End in failure at ``t`` [s]: ``reason`` for the logs, ``result`` for the agent."""
        self.status = SkillStatus.FAILED
        self.done = True
        self.reason = reason
        self.result = result
        self.t_end = t

    def fail_as(self, child: "Skill", t: float, reason: str | None = None) -> None:
        """Fail at ``t`` [s] as the failed ``child`` did (its result; its reason unless
        ``reason`` is given)."""
        self.fail(t, reason if reason is not None else (child.reason or "failed"), child.result or Result.FAILED)

    def end_as(self, child: "Skill", t: float) -> None:
        """End at ``t`` [s] the way the ended ``child`` did (a failure keeps its reason and
        result)."""
        if child.status == SkillStatus.SUCCEEDED:
            self.succeed(t)
        else:
            self.fail_as(child, t)

    @abc.abstractmethod
    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        """The command for this control period."""

    def follow(self, child: "Skill", obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        """Step ``child`` and, once it has ended, end this skill the same way. Returns the
        child's command."""
        cmd = child.step(obs, inbox)
        if not self.done and child.done:
            self.end_as(child, obs.t)
        return cmd


class Radio:
    """One robot's access to the network: send only (delivery comes through the inbox).

    Args:
        network: the world's message bus.
        name: this robot's endpoint name.
    """

    def __init__(self, network: Network, name: str) -> None:
        self._network = network
        self.name = name

    def send(self, to: str | None, msg: Any, now: float, topic: str | None = None) -> None:
        """Send ``msg`` at simulated time ``now`` [s] (``to=None`` broadcasts)."""
        self._network.send(self.name, to, msg, now, topic=topic)


@dataclass
class RobotContext:
    """What one robot's skills share.

    Attributes:
        name: the robot (endpoint) name, e.g. ``youbot0``.
        ik: the robot's own reduced model with FK, analytic IK and mink IK.
        params: the skill parameters.
        cost_map: the static navigation cost map.
        radio: the robot's network sender.
        base_limits: base limits for the navigator.
        priority: right of way of this robot in traffic (higher goes first).
    """

    name: str
    ik: ArmIK
    params: SkillParams
    cost_map: CostMap
    radio: Radio
    base_limits: BaseLimits = field(default_factory=BaseLimits)
    priority: float = 0.0

    def __post_init__(self) -> None:
        #: the newest averaged base pose estimate (x, y, yaw) from :class:`Localize`
        self.base_estimate: FloatArray | None = None
        #: the part the robot believes it holds
        self.held: "HeldPart | None" = None
        index = RobotIndex(self.ik.model, "")
        #: velocity feed-forward times of the arm servos [s] (the robot's own actuator model)
        self.feedforward = np.asarray(index.arm_feedforward_time, dtype=float).copy()
        self.j1_xy = np.asarray(self.ik.geometry.j1_xy, dtype=float).copy()

    def arm_limits(self, scale: float) -> ArmLimits:
        base = ArmLimits()
        return ArmLimits(base.max_velocity * scale, base.max_acceleration * scale,
                         base.max_jerk * scale)

    def nav_limits(self) -> BaseLimits:
        b = self.base_limits
        return BaseLimits(
            max_linear_velocity=min(b.max_linear_velocity, self.params.base_speed),
            max_angular_velocity=b.max_angular_velocity,
            max_linear_acceleration=b.max_linear_acceleration,
            max_angular_acceleration=b.max_angular_acceleration,
            max_linear_jerk=b.max_linear_jerk,
            max_angular_jerk=b.max_angular_jerk,
        )


def others_as_obstacles(obs: RobotObservation, radius: float) -> list[Obstacle]:
    """The other robots at their newest fixes, as navigation obstacles."""
    return obstacles_from_fixes(list(obs.others.values()), radius=radius)


# --------------------------------------------------------------------------------------------
# primitives
# --------------------------------------------------------------------------------------------
class Navigate(Skill):
    """Drive the base to a goal with the :class:`~youbotsim.motion.navigation.Navigator`.

    Args:
        ctx: the robot's context.
        goal: base pose and (optionally) where the arm marker must end up.
        avoid: treat the other robots (at their newest fixes) as obstacles.

    The arm is not commanded: it holds its last targets while the base drives.
    """

    name = "navigate"

    def __init__(self, ctx: RobotContext, goal: NavGoal, avoid: bool = True) -> None:
        super().__init__()
        p = ctx.params
        params = NavigatorParams(
            blocked_timeout=p.nav_blocked_timeout,
            precision=PrecisionParams(position_tolerance=p.fine_position_tolerance,
                                      timeout_s=p.fine_timeout),
        )
        self.ctx = ctx
        self.avoid = avoid
        self.navigator = Navigator(ctx.cost_map, goal, ctx.nav_limits(), params, name=ctx.name,
                                   priority=ctx.priority)
        # the other robots as obstacles, rebuilt only when a new fix of one arrives (10 Hz)
        self._others_fixes: tuple[Fix, ...] = ()
        self._others: list[Obstacle] = []
        self._others_of: Mapping[str, Fix] | None = None  #: the mapping they were built from

    def _obstacles(self, obs: RobotObservation) -> list[Obstacle]:
        others = obs.others
        if others is self._others_of and type(others) is MappingProxyType:
            return self._others  # the world's read-only view, unchanged until a fix arrives
        self._others_of = others
        fixes = tuple(others.values())
        if len(fixes) != len(self._others_fixes) or any(
                a is not b for a, b in zip(fixes, self._others_fixes)):
            self._others_fixes = fixes
            self._others = obstacles_from_fixes(list(fixes), radius=self.ctx.cost_map.robot_radius)
        return self._others

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        others = self._obstacles(obs) if self.avoid else []
        fix = obs.fix
        vx, vy, wz = self.navigator.step3(obs.t, fix, others)
        st = self.navigator.status
        if st is ControlStatus.ARRIVED and not self.done:
            self.succeed(obs.t)
        elif st is ControlStatus.FAILED and not self.done:
            # the base did not get where it was sent (no path, blocked, no precise fix)
            self.fail(obs.t, f"navigation: {self.navigator.failure}", Result.BLOCKED)
        if fix is None:
            return RobotCommand()
        return RobotCommand(base_velocity=world_to_body3(vx, vy, wz, fix.base.yaw))  # yaw = base_planar[2]


class MoveArm(Skill):
    """Move the arm through joint waypoints on a jerk-limited ruckig trajectory.

    The trajectory is planned at the first :meth:`step` from the encoder readings and sampled on
    the simulation clock; the command is the servo reference with the velocity feed-forward.
    Succeeds when the planned motion has ended and every joint is within
    ``arm_settle_tolerance`` of the goal; fails ``arm_settle_timeout`` after the planned end.

    Args:
        ctx: the robot's context.
        waypoints: joint targets [rad] (each (5,)), visited in order.
        speed_scale: fraction of the arm limits.
    """

    name = "move_arm"

    def __init__(self, ctx: RobotContext, waypoints: Sequence[Sequence[float]], speed_scale: float | None = None) -> None:
        super().__init__()
        self.ctx = ctx
        self.waypoints = [np.asarray(w, dtype=float) for w in waypoints]
        self.scale = ctx.params.arm_speed_scale if speed_scale is None else speed_scale
        self.trajectory: JointTrajectory | None = None

    @property
    def q_goal(self) -> FloatArray:
        return self.waypoints[-1].copy()

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t = obs.t
        self.begin(t)
        if self.trajectory is None:
            ik = self.ctx.ik
            try:
                # from the encoders clipped to the ranges: a joint pressed on its limit (e.g.
                # joint 4 on a high placement) reads a hair beyond it, which ruckig rejects
                q0 = np.clip(obs.q_arm, ik.q_min, ik.q_max)
                self.trajectory = plan_joint_trajectory(
                    q0, self.waypoints, q_min=ik.q_min, q_max=ik.q_max,
                    limits=self.ctx.arm_limits(self.scale), t_start=t,
                )
            except PlanningError as exc:
                self.fail(t, f"arm trajectory: {exc}", Result.NO_PATH)
                return RobotCommand()
        q, qd = self.trajectory.position_velocity(t)
        if not self.done and self.trajectory.done(t):
            err = float(np.max(np.abs(obs.q_arm - self.q_goal)))
            if err <= self.ctx.params.arm_settle_tolerance:
                self.succeed(t)
            elif t > self.trajectory.t_end + self.ctx.params.arm_settle_timeout:
                self.fail(t, f"arm did not reach its target (error {err:.3f} rad)", Result.BLOCKED)
        # q + feedforward * qd, element by element on floats (the same bits as on arrays)
        ff = self.ctx.feedforward.tolist()
        return RobotCommand(arm_q=tuple(a + f * b for a, f, b in zip(q, ff, qd)))


class Gripper(Skill):
    """Open, or close force-limited, and wait until the finger encoders are still.

    Args:
        ctx: the robot's context.
        close: close (``True``) or open (``False``).
    """

    name = "gripper"

    def __init__(self, ctx: RobotContext, close: bool) -> None:
        super().__init__()
        self.ctx = ctx
        self.close = close
        self._hist: list[tuple[float, float]] = []
        self.opening: float | None = None

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t = obs.t
        t0 = self.begin(t)
        self._hist.append((t, obs.finger_opening))
        settle = self.ctx.params.grasp_settle_time
        if not self.done and t - t0 >= settle:
            window = [o for (tk, o) in self._hist if tk >= t - 0.5 * settle]
            if max(window) - min(window) < 2e-4:
                self.opening = obs.finger_opening
                self.succeed(t)
            elif t - t0 > 4.0 * settle + 2.0:
                self.opening = obs.finger_opening
                self.fail(t, "fingers did not settle", Result.BLOCKED)
        return RobotCommand(gripper_opening=0.0 if self.close else GRIPPER_OPEN_CTRL)


class Wait(Skill):
    """Hold still for ``duration`` [s]."""

    name = "wait"

    def __init__(self, duration: float) -> None:
        super().__init__()
        self.duration = float(duration)

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t0 = self.begin(obs.t)
        if obs.t - t0 >= self.duration and not self.done:
            self.succeed(obs.t)
        return RobotCommand()


#: a step of a :class:`Chain`: called with the observation when the step starts; returns the
class SensedFailure(PlanningError):
    """A step found, from what the robot senses, that it cannot go on (e.g. the fingers
    closed on nothing); a :class:`Chain` fails with :attr:`result`."""

    def __init__(self, message: str, result: Result) -> None:
        super().__init__(message)
        self.result = result


#: skill to run, or ``None`` to skip; it may raise PlanningError (the chain then fails).
StepFactory = Callable[[RobotObservation], "Skill | None"]


class Chain(Skill):
    """Run named steps one after another; fail with the first failing step's reason.

    Args:
        steps: ``(label, factory)`` pairs.
    """

    name = "chain"

    def __init__(self, steps: Sequence[tuple[str, StepFactory]]) -> None:
        super().__init__()
        self.steps = list(steps)
        self.k = 0
        self.current: Skill | None = None
        self.log: list[tuple[str, float, float, str]] = []  #: (label, t_start, t_end, status)

    @property
    def phase(self) -> str:
        return self.steps[self.k][0] if self.k < len(self.steps) else "done"

    def phase_log(self) -> list[tuple[str, float, float, str]]:
        return list(self.log)

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        while not self.done:
            if self.current is None:
                if self.k >= len(self.steps):
                    self.succeed(obs.t)
                    break
                label, factory = self.steps[self.k]
                try:
                    self.current = factory(obs)
                except PlanningError as exc:
                    self.fail(obs.t, f"{label}: {exc}", getattr(exc, "result", Result.NO_PATH))
                    break
                if self.current is None:
                    self.k += 1
                    continue
                self._t_step = obs.t
            cmd = self.current.step(obs, inbox)
            if self.current.status == SkillStatus.RUNNING:
                return cmd
            label = self.steps[self.k][0]
            self.log.append((label, self._t_step, obs.t, self.current.status.value))
            if self.current.status == SkillStatus.FAILED:
                self.fail_as(self.current, obs.t, f"{label}: {self.current.reason}")
                return cmd
            self.current = None
            self.k += 1
            if cmd.arm_q is not None or cmd.gripper_opening is not None:
                # the finished step's last command goes out; the next step starts next period
                return cmd
        return RobotCommand()


class ChainSkill(Skill):
    """A skill made of steps: it runs :attr:`chain` and ends as the chain ends.

    A subclass builds ``self.chain`` in its constructor and supplies the steps' factories.
    """

    chain: Chain

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        return self.follow(self.chain, obs, inbox)


class Parallel(Skill):
    """Run an arm skill and a base skill at once; done when both are (fails if either does).

    The command takes the base velocity from ``base`` and the arm and gripper from ``arm``.
    """

    def __init__(self, arm: Skill, base: Skill) -> None:
        super().__init__()
        self.arm = arm
        self.base = base

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        self.begin(obs.t)
        a = self.arm.step(obs, inbox) if not self.arm.done else RobotCommand()
        b = self.base.step(obs, inbox)
        for s in (self.arm, self.base):
            if s.status == SkillStatus.FAILED and not self.done:
                self.fail_as(s, obs.t)
        if not self.done and self.arm.done and self.base.done:
            self.succeed(obs.t)
        return RobotCommand(base_velocity=b.base_velocity, arm_q=a.arm_q, gripper_opening=a.gripper_opening)


class Localize(Skill):
    """Stand still and average ``n`` fresh localization fixes into a base pose estimate.

    Sets :attr:`base_pose` (x [m], y [m], yaw [rad]) and stores it in ``ctx.base_estimate``.
    A fix counts once its capture time is after this step started (so the base had stopped).
    """

    name = "localize"

    def __init__(self, ctx: RobotContext, n: int = 5) -> None:
        super().__init__()
        self.ctx = ctx
        self.n = int(n)
        self._fixes: list[Fix] = []
        self.base_pose: FloatArray | None = None

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        t0 = self.begin(obs.t)
        f = obs.fix
        if f is not None and f.stamp > t0 + 0.05 and (
                not self._fixes or f.stamp > self._fixes[-1].stamp):
            self._fixes.append(f)
        if not self.done:
            if len(self._fixes) >= self.n:
                poses = np.array([fx.base_planar for fx in self._fixes])
                yaw = math.atan2(np.mean(np.sin(poses[:, 2])), np.mean(np.cos(poses[:, 2])))
                self.base_pose = np.array([poses[:, 0].mean(), poses[:, 1].mean(), yaw])
                self.ctx.base_estimate = self.base_pose.copy()
                self.succeed(obs.t)
            elif obs.t - t0 > 2.0 + self.n * 0.5:
                self.fail(obs.t, "no localization fixes", Result.BLOCKED)
        return RobotCommand()


@dataclass
class HeldPart:
    """What a robot believes about the part in its gripper.

    Attributes:
        part_name: the part (e.g. ``beam_00/``).
        type_name: its type.
        T_tool_part: the part's pose in the tool (``pinch_site``) frame, from the grasp as planned.
    """

    part_name: str
    type_name: str
    T_tool_part: FloatArray
