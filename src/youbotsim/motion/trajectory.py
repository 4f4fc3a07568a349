"""Jerk-limited joint and base trajectories with ruckig, planned offline and sampled on the
simulation clock.

Every motion is planned once with ``Ruckig(dofs).calculate(input, trajectory)`` (the offline
interface) and then sampled with ``trajectory.at_time(t - t_start)`` at whatever simulated time
the controller runs. The community build of ruckig has no intermediate waypoints (those go to a
remote API), so a multi-point motion is a chain of state-to-state segments, each starting where
the previous one ends. It also ignores ``max_position`` / ``min_position``: position ranges are
checked here against each segment's ``position_extrema``.

Two kinds of motion:

- **Joint trajectories** (:func:`plan_joint_trajectory`): the arm's five joints, synchronised so
  all joints start and stop together, within :class:`ArmLimits` (90°/s per joint, from
  the youBot spec) and the joint ranges.
- **Base trajectories** (:func:`plan_base_trajectory`): the planar base pose (x, y, yaw) in the
  world frame through a list of waypoints. Each leg is a 2-DOF problem on (arc length s, yaw)
  with time synchronisation, so the base moves on the straight line between waypoints (which is
  what the path planner checked for collisions) and the linear limits of :class:`BaseLimits`
  apply to the speed along the path, not per axis. Legs are rest-to-rest. Yaw is unwrapped so
  each leg turns the short way.

All quantities are SI: positions [m] or [rad], velocities [m/s] or [rad/s], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ruckig import InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from youbotsim.motion.planar import wrap_angle
from youbotsim.errors import ConfigError, PlanningError

FloatArray = NDArray[np.float64]

#: Position changes below this are treated as no motion [m] or [rad].
ZERO_MOVE_TOLERANCE = 1e-9
#: Slack allowed on position ranges when checking extrema [rad].
RANGE_TOLERANCE = 1e-9


def _positive(owner: str, name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ConfigError(owner, name, f"must be a positive finite number, got {value!r}")
    return value


@dataclass(frozen=True)
class ArmLimits:
    """Kinematic limits of the arm joints, the same for each joint.

    Attributes:
        max_velocity: per-joint speed limit [rad/s]; 90°/s from the youBot spec.
        max_acceleration: per-joint acceleration limit [rad/s^2]; controllers on the real arm
            use 0.5 ... 2 rad/s^2 (LUHbots).
        max_jerk: per-joint jerk limit [rad/s^3].
    """

    max_velocity: float = math.pi / 2.0
    max_acceleration: float = 2.0
    max_jerk: float = 10.0

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_acceleration", "max_jerk"):
            _positive("ArmLimits", name, getattr(self, name))


@dataclass(frozen=True)
class BaseLimits:
    """Kinematic limits of the holonomic base.

    Attributes:
        max_linear_velocity: speed along the path [m/s]; 0.8 m/s, the base controller's limit.
        max_angular_velocity: yaw rate [rad/s]; 1.6 rad/s.
        max_linear_acceleration: [m/s^2]; 1.25 m/s^2 from the ROS navigation config.
        max_angular_acceleration: [rad/s^2]; 1.6 rad/s^2.
        max_linear_jerk: [m/s^3]; not in the spec, chosen so the acceleration ramps in 0.25 s.
        max_angular_jerk: [rad/s^3]; same ramp time as the linear jerk.
    """

    max_linear_velocity: float = 0.8
    max_angular_velocity: float = 1.6
    max_linear_acceleration: float = 1.25
    max_angular_acceleration: float = 1.6
    max_linear_jerk: float = 5.0
    max_angular_jerk: float = 6.4

    def __post_init__(self) -> None:
        for name in (
            "max_linear_velocity",
            "max_angular_velocity",
            "max_linear_acceleration",
            "max_angular_acceleration",
            "max_linear_jerk",
            "max_angular_jerk",
        ):
            _positive("BaseLimits", name, getattr(self, name))


def unwrap_yaw(yaw_from: float, yaw_to: float) -> float:
    """The angle equal to ``yaw_to`` modulo 2 pi that is nearest to ``yaw_from`` [rad]."""
    return float(yaw_from) + wrap_angle(float(yaw_to) - float(yaw_from))


class Segment:
    """One ruckig trajectory placed on the simulation clock.

    Before ``t_start`` it holds the start state, after ``t_end`` the final state.

    Args:
        trajectory: a calculated ruckig trajectory.
        t_start: simulated time at which the segment starts [s].
    """

    def __init__(self, trajectory: Trajectory, t_start: float) -> None:
        self._trajectory = trajectory
        self.t_start = float(t_start)
        self.duration = float(trajectory.duration)
        self.t_end = self.t_start + self.duration
        self.dofs = int(trajectory.degrees_of_freedom)

    def sample(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity and acceleration at simulated time ``t`` [s]."""
        tau = min(max(float(t) - self.t_start, 0.0), self.duration)
        p, v, a = self._trajectory.at_time(tau)
        return np.asarray(p, dtype=float), np.asarray(v, dtype=float), np.asarray(a, dtype=float)

    def position_velocity(self, t: float) -> tuple[list[float], list[float]]:
        """:meth:`sample`'s position and velocity as float lists, without building arrays."""
        tau = min(max(float(t) - self.t_start, 0.0), self.duration)
        p, v, _ = self._trajectory.at_time(tau)
        return [float(x) for x in p], [float(x) for x in v]

    def velocity(self, t: float) -> list[float]:
        """Velocity at simulated time ``t`` [s]: :meth:`sample`'s ``v`` as floats, without
        building arrays."""
        tau = min(max(float(t) - self.t_start, 0.0), self.duration)
        return self._trajectory.at_time(tau)[1]

    def first_position(self, t: float) -> float:
        """Position of the first DOF at simulated time ``t`` [s]: :meth:`sample`'s ``p[0]``
        without building arrays."""
        tau = min(max(float(t) - self.t_start, 0.0), self.duration)
        return self._trajectory.at_time(tau)[0][0]

    def position_extrema(self) -> tuple[FloatArray, FloatArray]:
        """Per-DOF minimum and maximum position reached over the segment."""
        ext = self._trajectory.position_extrema
        return (
            np.array([e.min for e in ext], dtype=float),
            np.array([e.max for e in ext], dtype=float),
        )


def plan_segment(
    p_start: ArrayLike,
    p_goal: ArrayLike,
    max_velocity: ArrayLike,
    max_acceleration: ArrayLike,
    max_jerk: ArrayLike,
    *,
    t_start: float = 0.0,
    v_start: ArrayLike | None = None,
    a_start: ArrayLike | None = None,
    v_goal: ArrayLike | None = None,
    p_min: ArrayLike | None = None,
    p_max: ArrayLike | None = None,
    names: Sequence[str] | None = None,
    synchronization: Synchronization = Synchronization.Time,
) -> Segment:
    """Plan one state-to-state ruckig motion (offline ``calculate``) and check it.

    Args:
        p_start, p_goal: start and target positions, one per DOF.
        max_velocity, max_acceleration, max_jerk: per-DOF limits (> 0).
        t_start: simulated start time [s].
        v_start, a_start: start velocity / acceleration (default zero).
        v_goal: target velocity (default zero: the segment ends at rest).
        p_min, p_max: position ranges checked against the segment's extrema (ruckig's
            community build ignores its own position limits).
        names: DOF names for error messages.
        synchronization: ruckig synchronisation mode (``Time``: all DOFs finish together).

    Raises:
        PlanningError: ruckig returns an error, rejects the input, or the motion leaves
            the position range.
    """
    p0 = np.asarray(p_start, dtype=float).ravel()
    dofs = p0.size
    arr = _checked_vectors(dofs, {
        "p_goal": p_goal,
        "max_velocity": max_velocity,
        "max_acceleration": max_acceleration,
        "max_jerk": max_jerk,
        "v_start": np.zeros(dofs) if v_start is None else v_start,
        "a_start": np.zeros(dofs) if a_start is None else a_start,
        "v_goal": np.zeros(dofs) if v_goal is None else v_goal,
    })
    label = list(names) if names is not None else [f"dof {i}" for i in range(dofs)]
    trajectory = _calculate(p0, arr, synchronization)
    segment = Segment(trajectory, t_start)
    if p_min is not None or p_max is not None:
        _check_range(segment, p_min, p_max, label)
    return segment


def _checked_vectors(dofs: int, vectors: dict[str, ArrayLike]) -> dict[str, FloatArray]:
    """Each input broadcast to one value per DOF.

    Raises:
        PlanningError: a value is not finite.
    """
    arr: dict[str, FloatArray] = {}
    for key, value in vectors.items():
        a = np.broadcast_to(np.asarray(value, dtype=float), (dofs,)).copy()
        if not np.all(np.isfinite(a)):
            raise PlanningError(f"plan_segment: {key} is not finite: {a.tolist()}")
        arr[key] = a
    return arr


def _calculate(p0: FloatArray, arr: dict[str, FloatArray],
               synchronization: Synchronization) -> Trajectory:
    """Ruckig's offline ``calculate`` from ``p0`` with the checked vectors of
    :func:`_checked_vectors` (target acceleration zero).

    Raises:
        PlanningError: ruckig rejects the input or returns an error.
    """
    dofs = p0.size
    inp = InputParameter(dofs)
    inp.current_position = p0.tolist()
    inp.current_velocity = arr["v_start"].tolist()
    inp.current_acceleration = arr["a_start"].tolist()
    inp.target_position = arr["p_goal"].tolist()
    inp.target_velocity = arr["v_goal"].tolist()
    inp.target_acceleration = [0.0] * dofs
    inp.max_velocity = arr["max_velocity"].tolist()
    inp.max_acceleration = arr["max_acceleration"].tolist()
    inp.max_jerk = arr["max_jerk"].tolist()
    inp.synchronization = synchronization
    trajectory = Trajectory(dofs)
    try:
        result = Ruckig(dofs).calculate(inp, trajectory)
    except RuckigError as exc:
        raise PlanningError(f"ruckig rejected the motion {p0.tolist()} -> "
                            f"{arr['p_goal'].tolist()}: {exc}") from exc
    if result < 0 or result == Result.Error:
        raise PlanningError(
            f"ruckig failed ({result.name}) for the motion {p0.tolist()} -> "
            f"{arr['p_goal'].tolist()}"
        )
    return trajectory


def _check_range(segment: Segment, p_min: ArrayLike | None, p_max: ArrayLike | None,
                 label: Sequence[str]) -> None:
    """Raise :class:`PlanningError` if the segment's extrema leave ``[p_min, p_max]``
    (ruckig's community build ignores its own position limits)."""
    lo, hi = segment.position_extrema()
    dofs = segment.dofs
    if p_min is not None:
        pmin = np.broadcast_to(np.asarray(p_min, dtype=float), (dofs,))
        bad = np.flatnonzero(lo < pmin - RANGE_TOLERANCE)
        if bad.size:
            i = int(bad[0])
            raise PlanningError(
                f"trajectory leaves the range of {label[i]}: reaches {lo[i]:.4f} "
                f"below its minimum {pmin[i]:.4f}"
            )
    if p_max is not None:
        pmax = np.broadcast_to(np.asarray(p_max, dtype=float), (dofs,))
        bad = np.flatnonzero(hi > pmax + RANGE_TOLERANCE)
        if bad.size:
            i = int(bad[0])
            raise PlanningError(
                f"trajectory leaves the range of {label[i]}: reaches {hi[i]:.4f} "
                f"above its maximum {pmax[i]:.4f}"
            )


class JointTrajectory:
    """A chain of joint-space segments on the simulation clock.

    Before the first segment and after the last it holds a position at rest.
    Build it with :func:`plan_joint_trajectory`.

    Attributes:
        segments: the chained segments (may be empty when every move was zero-length).
        t_start, t_end: simulated start and end times [s].
    """

    def __init__(
        self,
        q_start: FloatArray,
        segments: Sequence[Segment],
        t_start: float,
        q_final: FloatArray | None = None,
    ) -> None:
        self._q_start = np.asarray(q_start, dtype=float).copy()
        self.segments = list(segments)
        self.t_start = float(t_start)
        self.t_end = self.segments[-1].t_end if self.segments else self.t_start
        if q_final is not None:
            self._q_end = np.asarray(q_final, dtype=float).copy()
        elif self.segments:
            self._q_end = self.segments[-1].sample(self.t_end)[0]
        else:
            self._q_end = self._q_start

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return self.t_end - self.t_start

    @property
    def q_final(self) -> FloatArray:
        """Final joint positions [rad]."""
        return self._q_end.copy()

    def done(self, t: float) -> bool:
        """Whether the motion has ended at simulated time ``t`` [s]."""
        return float(t) >= self.t_end

    def position_velocity(self, t: float) -> tuple[list[float], list[float]]:
        """:meth:`sample`'s positions and velocities at ``t`` [s], as float lists."""
        if not self.segments:
            return self._q_start.tolist(), [0.0] * len(self._q_start)
        if t <= self.segments[0].t_start:
            return self.segments[0].position_velocity(t)
        for seg in self.segments:
            if t <= seg.t_end:
                return seg.position_velocity(t)
        return self._q_end.tolist(), [0.0] * len(self._q_end)

    def sample(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint positions [rad], velocities [rad/s] and accelerations [rad/s^2] at ``t`` [s]."""
        if not self.segments or t <= self.segments[0].t_start:
            z = np.zeros_like(self._q_start)
            if not self.segments:
                return self._q_start.copy(), z, z.copy()
            return self.segments[0].sample(t)
        for seg in self.segments:
            if t <= seg.t_end:
                return seg.sample(t)
        z = np.zeros_like(self._q_end)
        return self._q_end.copy(), z, z.copy()


def plan_joint_trajectory(
    q_start: ArrayLike,
    waypoints: Sequence[ArrayLike],
    *,
    q_min: ArrayLike,
    q_max: ArrayLike,
    limits: ArmLimits = ArmLimits(),
    t_start: float = 0.0,
    v_start: ArrayLike | None = None,
    a_start: ArrayLike | None = None,
    names: Sequence[str] | None = None,
) -> JointTrajectory:
    """Plan a jerk-limited joint motion through ``waypoints``, stopping at each.

    Args:
        q_start: current joint positions [rad].
        waypoints: joint targets [rad], visited in order; the last is the goal.
        q_min, q_max: joint ranges [rad]; every waypoint and every segment's extrema must lie
            inside them.
        limits: per-joint velocity / acceleration / jerk limits.
        t_start: simulated start time [s].
        v_start, a_start: current joint velocities / accelerations (default zero), e.g. when a
            motion is replaced mid-way.
        names: joint names for error messages.

    Returns:
        The chained trajectory; zero-length moves are skipped.

    Raises:
        PlanningError: a waypoint is out of range, or ruckig fails.
    """
    q0 = np.asarray(q_start, dtype=float).ravel()
    n = q0.size
    lo = np.broadcast_to(np.asarray(q_min, dtype=float), (n,))
    hi = np.broadcast_to(np.asarray(q_max, dtype=float), (n,))
    label = list(names) if names is not None else [f"joint {i}" for i in range(n)]
    segments: list[Segment] = []
    t = float(t_start)
    q = q0
    v = None if v_start is None else np.asarray(v_start, dtype=float)
    a = None if a_start is None else np.asarray(a_start, dtype=float)
    for k, wp in enumerate(waypoints):
        qg = np.asarray(wp, dtype=float).ravel()
        if qg.size != n:
            raise PlanningError(f"joint waypoint {k} has {qg.size} values, expected {n}")
        out = np.flatnonzero((qg < lo - RANGE_TOLERANCE) | (qg > hi + RANGE_TOLERANCE))
        if out.size:
            i = int(out[0])
            raise PlanningError(
                f"joint waypoint {k}: {label[i]} = {qg[i]:.4f} rad is outside "
                f"[{lo[i]:.4f}, {hi[i]:.4f}]"
            )
        moving = (v is not None and bool(np.any(v != 0.0))) or \
            (a is not None and bool(np.any(a != 0.0)))
        if not moving and np.max(np.abs(qg - q)) <= ZERO_MOVE_TOLERANCE:
            continue
        seg = plan_segment(
            q, qg, limits.max_velocity, limits.max_acceleration, limits.max_jerk,
            t_start=t, v_start=v, a_start=a, p_min=lo, p_max=hi, names=label,
        )
        segments.append(seg)
        t = seg.t_end
        q = qg
        v = a = None
    return JointTrajectory(q0, segments, t_start, q_final=q if segments else None)


# --- base ---------------------------------------------------------------------------------


class _BaseLeg:
    """A straight base leg: a 2-DOF (s, yaw) segment mapped to (x, y, yaw)."""

    def __init__(self, xy0: FloatArray, unit: FloatArray, segment: Segment) -> None:
        self.xy0 = xy0
        self.unit = unit
        self.segment = segment
        #: ``xy0`` and ``unit`` as float pairs (for the float forms of the base trajectory)
        self.xy0_floats: tuple[float, float] = (float(xy0[0]), float(xy0[1]))
        self.unit_floats: tuple[float, float] = (float(unit[0]), float(unit[1]))

    def sample(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        p, v, a = self.segment.sample(t)
        u = self.unit
        pose = np.array([self.xy0[0] + u[0] * p[0], self.xy0[1] + u[1] * p[0], p[1]])
        vel = np.array([u[0] * v[0], u[1] * v[0], v[1]])
        acc = np.array([u[0] * a[0], u[1] * a[0], a[1]])
        return pose, vel, acc

    def velocity(self, t: float) -> tuple[float, float, float]:
        """:meth:`sample`'s velocity as floats (the same products)."""
        v = self.segment.velocity(t)
        u = self.unit
        return float(u[0] * v[0]), float(u[1] * v[0]), float(v[1])


class BaseTrajectory:
    """A chain of straight base legs on the simulation clock, in the world frame.

    ``sample(t)`` returns the reference pose (x [m], y [m], yaw [rad], yaw unwrapped, so it may
    leave [-pi, pi)), the world-frame velocity (vx, vy [m/s], yaw rate [rad/s]) and the
    acceleration. Build it with :func:`plan_base_trajectory`.
    """

    def __init__(self, pose_start: FloatArray, legs: Sequence[_BaseLeg], t_start: float) -> None:
        self._pose_start = np.asarray(pose_start, dtype=float).copy()
        self._legs = list(legs)
        self.t_start = float(t_start)
        self.t_end = self._legs[-1].segment.t_end if self._legs else self.t_start
        self._pose_end = self._legs[-1].sample(self.t_end)[0] if self._legs else self._pose_start

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return self.t_end - self.t_start

    @property
    def pose_final(self) -> FloatArray:
        """Final pose (x, y, yaw) [m, m, rad]; yaw unwrapped."""
        return self._pose_end.copy()

    @property
    def n_legs(self) -> int:
        """Number of straight legs that move."""
        return len(self._legs)

    def done(self, t: float) -> bool:
        """Whether the motion has ended at simulated time ``t`` [s]."""
        return float(t) >= self.t_end

    def positions(self, ts: ArrayLike) -> FloatArray:
        """Reference (x, y) [m] at the times ``ts`` [s] (sorted), shape (n, 2); cheaper than
        calling :meth:`sample` for each."""
        times = np.asarray(ts, dtype=float).ravel()
        out = np.empty((times.size, 2))
        k = 0
        for n, t in enumerate(times):
            while k < len(self._legs) and t > self._legs[k].segment.t_end:
                k += 1
            if k >= len(self._legs):
                out[n] = self._pose_end[:2]
                continue
            leg = self._legs[k]
            s_len = leg.segment.first_position(t)
            out[n, 0] = leg.xy0[0] + leg.unit[0] * s_len
            out[n, 1] = leg.xy0[1] + leg.unit[1] * s_len
        if not self._legs:
            out[:] = self._pose_start[:2]
        return out

    def positions_floats(self, ts: Sequence[float]) -> list[tuple[float, float]]:
        """:meth:`positions` as a list of (x, y) float pairs (the same operations, without
        the array)."""
        out: list[tuple[float, float]] = []
        legs = self._legs
        if not legs:
            x, y = self._pose_start[:2].tolist()
            return [(x, y)] * len(ts)
        k, n_legs = 0, len(legs)
        end = tuple(self._pose_end[:2].tolist())
        for t in ts:
            while k < n_legs and t > legs[k].segment.t_end:
                k += 1
            if k >= n_legs:
                out.append(end)  # type: ignore[arg-type]
                continue
            leg = legs[k]
            s_len = leg.segment.first_position(t)
            x0, y0 = leg.xy0_floats
            ux, uy = leg.unit_floats
            out.append((x0 + ux * s_len, y0 + uy * s_len))
        return out

    def velocity(self, t: float) -> tuple[float, float, float]:
        """:meth:`sample`'s world-frame velocity at simulated time ``t`` [s], as floats."""
        for leg in self._legs:
            if t <= leg.segment.t_end:
                return leg.velocity(t)
        return (0.0, 0.0, 0.0)

    def sample(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reference pose, world-frame velocity and acceleration at simulated time ``t`` [s]."""
        if not self._legs:
            z = np.zeros(3)
            return self._pose_start.copy(), z, z.copy()
        for leg in self._legs:
            if t <= leg.segment.t_end:
                return leg.sample(t)
        z = np.zeros(3)
        return self._pose_end.copy(), z, z.copy()


def plan_base_trajectory(
    pose_start: ArrayLike,
    waypoints: Sequence[ArrayLike],
    *,
    limits: BaseLimits = BaseLimits(),
    t_start: float = 0.0,
) -> BaseTrajectory:
    """Plan a jerk-limited base motion through planar waypoints, rest to rest on each leg.

    Args:
        pose_start: current base pose (x [m], y [m], yaw [rad]) in the world frame.
        waypoints: poses (x, y, yaw) to visit in order; each yaw is unwrapped against the
            previous one so the base turns the short way. A waypoint may also be (x, y): its
            yaw is then interpolated along the path between the neighbouring yaws given
            (or the start yaw if none follows).
        limits: base limits; linear limits apply to the speed along each leg.
        t_start: simulated start time [s].

    Raises:
        PlanningError: a waypoint is malformed or ruckig fails.
    """
    start = np.asarray(pose_start, dtype=float).ravel()
    if start.size != 3 or not np.all(np.isfinite(start)):
        raise PlanningError(f"base start pose must be finite (x, y, yaw), got {start.tolist()}")
    pts: list[FloatArray] = [start[:2]]
    yaws: list[float | None] = [float(start[2])]
    for k, wp in enumerate(waypoints):
        w = np.asarray(wp, dtype=float).ravel()
        if w.size not in (2, 3) or not np.all(np.isfinite(w)):
            raise PlanningError(f"base waypoint {k} must be finite (x, y[, yaw]), got {w.tolist()}")
        pts.append(w[:2])
        yaws.append(float(w[2]) if w.size == 3 else None)
    # Unwrap given yaws in order, then fill missing ones by arc-length interpolation.
    last = yaws[0]
    assert last is not None
    for i in range(1, len(yaws)):
        y = yaws[i]
        if y is not None:
            yaws[i] = last = unwrap_yaw(last, y)
    arclen = np.concatenate([[0.0], np.cumsum([np.linalg.norm(pts[i + 1] - pts[i])
                                               for i in range(len(pts) - 1)])])
    known = [i for i, y in enumerate(yaws) if y is not None]
    filled = np.interp(arclen, arclen[known], [yaws[i] for i in known]) if len(known) > 1 \
        else np.full(len(yaws), yaws[0])
    for i in range(len(yaws)):
        if yaws[i] is None:
            # Past the last given yaw, hold it.
            yaws[i] = float(filled[i]) if i < known[-1] else float(yaws[known[-1]])  # type: ignore[arg-type]
    legs: list[_BaseLeg] = []
    t = float(t_start)
    vmax = [limits.max_linear_velocity, limits.max_angular_velocity]
    amax = [limits.max_linear_acceleration, limits.max_angular_acceleration]
    jmax = [limits.max_linear_jerk, limits.max_angular_jerk]
    for i in range(len(pts) - 1):
        d = pts[i + 1] - pts[i]
        length = float(np.linalg.norm(d))
        y0, y1 = float(yaws[i]), float(yaws[i + 1])  # type: ignore[arg-type]
        if length <= ZERO_MOVE_TOLERANCE and abs(y1 - y0) <= ZERO_MOVE_TOLERANCE:
            continue
        unit = d / length if length > ZERO_MOVE_TOLERANCE else np.array([1.0, 0.0])
        seg = plan_segment(
            [0.0, y0], [length if length > ZERO_MOVE_TOLERANCE else 0.0, y1],
            vmax, amax, jmax, t_start=t, names=["path length", "yaw"],
        )
        legs.append(_BaseLeg(pts[i].copy(), unit, seg))
        t = seg.t_end
    return BaseTrajectory(start, legs, t_start)
