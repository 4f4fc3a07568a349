"""Vicon-like localization: noisy, delayed, 10 Hz pose fixes of each robot's base and arm.

The paper's robots were tracked by a 12-camera Vicon system "to millimeter and milliradian
precision"; base and manipulator carried separate markers: the base fix served navigation and
collision avoidance, the arm fix the fine positioning before manipulation. This module models
that system as a sampler that never touches MuJoCo:

- the world calls :meth:`Localization.sample` with the *true* marker poses (read from its own
  ``MjData``) whenever :meth:`Localization.due` says a capture is due; frames are captured at
  ``k / rate_hz`` on the simulation clock (at the first call at or after that instant);
- each capture adds Gaussian noise (position per axis, orientation as a random rotation vector)
  and is delivered after a latency (a fixed part plus optional non-negative jitter);
- a robot's agent sees only :meth:`Localization.latest`: the newest fix delivered by time ``t``.

Agents that want an estimate between fixes extrapolate it themselves with what the robot knows
(:func:`extrapolate_planar` with its commanded velocity, as the navigation controllers do).

Determinism: all randomness comes from the ``numpy.random.Generator`` passed in, drawn in a
fixed order (robots in the order given at construction, base before arm, noise before jitter).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.blueprint import Pose
from youbotsim.errors import ConfigError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class LocalizationConfig:
    """Parameters of the motion-capture model (all tunable with ``--set``).

    Attributes:
        rate_hz: capture rate [Hz]; the paper's fixes were broadcast at 10 Hz.
        latency_s: fixed delay from capture to delivery [s]; Vicon processing plus the ROS
            topic over WiFi. Default 0.05 s.
        latency_jitter_s: scale of an extra, exponentially distributed (so non-negative) delay
            per fix [s]; 0 disables it. Default 0.01 s. With jitter a newer fix can overtake an
            older one; :meth:`Localization.latest` always returns the newest *capture*.
        position_noise_m: standard deviation of the position noise, per axis [m]. Default 1 mm.
        orientation_noise_rad: standard deviation of the orientation noise, per axis of a
            rotation vector [rad]. Default 1 mrad.
        dropout_probability: chance that a capture is lost entirely (occlusion) [0, 1).
            Default 0.
    """

    rate_hz: float = 10.0
    latency_s: float = 0.05
    latency_jitter_s: float = 0.01
    position_noise_m: float = 0.001
    orientation_noise_rad: float = 0.001
    dropout_probability: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0.0):
            raise ConfigError("LocalizationConfig", "rate_hz", f"must be > 0, got {self.rate_hz!r}")
        for name in ("latency_s", "latency_jitter_s", "position_noise_m", "orientation_noise_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError("LocalizationConfig", name, f"must be >= 0, got {value!r}")
        if not (0.0 <= self.dropout_probability < 1.0):
            raise ConfigError(
                "LocalizationConfig", "dropout_probability",
                f"must be in [0, 1), got {self.dropout_probability!r}",
            )

    @property
    def period_s(self) -> float:
        """Capture period [s]."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class MarkerTruth:
    """The true poses of one robot's two markers, as the world reads them from its state.

    Attributes:
        base: world pose of the base marker (position [m], quaternion w, x, y, z).
        arm: world pose of the arm marker (on the gripper palm).
    """

    base: Pose
    arm: Pose


@dataclass(frozen=True)
class Fix:
    """One delivered localization frame of one robot.

    Attributes:
        robot: robot name.
        stamp: simulated capture time [s] (the instant the poses are of).
        arrival: simulated delivery time [s] (``stamp`` + latency).
        base: noisy world pose of the base marker.
        arm: noisy world pose of the arm marker.
    """

    robot: str
    stamp: float
    arrival: float
    base: Pose
    arm: Pose

    @property
    def base_planar(self) -> FloatArray:
        """The base marker as a planar pose (x [m], y [m], yaw [rad])."""
        p = self.base.position
        return np.array([p[0], p[1], self.base.yaw])

    @property
    def arm_xy(self) -> FloatArray:
        """The arm marker's horizontal position (x, y) [m]."""
        return np.array(self.arm.position[:2], dtype=float)

    def age(self, t: float) -> float:
        """How old the captured poses are at simulated time ``t`` [s]."""
        return float(t) - self.stamp


def quat_multiply(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Hamilton product ``q1 * q2`` of quaternions (w, x, y, z)."""
    w1, x1, y1, z1 = np.asarray(q1, dtype=float)
    w2, x2, y2, z2 = np.asarray(q2, dtype=float)
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def _quat_multiply_floats(q1: FloatArray, q2: Sequence[float]) -> FloatArray:
    """:func:`quat_multiply` for an array ``q1`` and a tuple ``q2`` (the same operations in
    the same order, so the same bits, without the array conversions)."""
    w1, x1, y1, z1 = q1.tolist()
    w2, x2, y2, z2 = q2
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def quat_from_rotvec(rotvec: ArrayLike) -> FloatArray:
    """Unit quaternion (w, x, y, z) of a rotation vector [rad]."""
    r = np.asarray(rotvec, dtype=float)
    flat = r.ravel(order="K")
    angle = math.sqrt(flat.dot(flat))  # np.linalg.norm(r), without its overhead
    if angle < 1e-12:
        return np.array([1.0, 0.5 * r[0], 0.5 * r[1], 0.5 * r[2]]) / math.sqrt(
            1.0 + 0.25 * angle * angle)
    s = math.sin(0.5 * angle) / angle
    return np.array([math.cos(0.5 * angle), s * r[0], s * r[1], s * r[2]])


def rotation_angle_between(q1: ArrayLike, q2: ArrayLike) -> float:
    """Angle of the rotation taking quaternion ``q1`` to ``q2`` [rad]."""
    d = abs(float(np.dot(np.asarray(q1, dtype=float), np.asarray(q2, dtype=float))))
    return 2.0 * math.acos(min(1.0, d))


def extrapolate_planar(
    pose: ArrayLike, stamp: float, t: float, commands: Iterable[tuple[float, ArrayLike]]
) -> FloatArray:
    """Dead-reckon a planar pose from a fix to time ``t`` with the commanded velocities.

    Args:
        pose: planar pose (x [m], y [m], yaw [rad]) at ``stamp`` [s].
        stamp: time of the pose [s].
        t: time to extrapolate to [s].
        commands: ``(t_k, v_k)`` pairs in increasing time: from ``t_k`` on the robot was
            commanded the world-frame velocity ``v_k`` = (vx [m/s], vy [m/s], wz [rad/s]),
            held until the next pair. Commands before ``stamp`` set the velocity at ``stamp``.

    Returns:
        The extrapolated planar pose. Only what the robot itself knows is used.
    """
    x, y, yaw = (float(v) for v in np.asarray(pose, dtype=float)[:3])
    return np.array(extrapolate_floats(x, y, yaw, stamp, t, list(commands)))


def extrapolate_floats(x: float, y: float, yaw: float, stamp: float, t: float,
                       items: Sequence[tuple[float, ArrayLike]]) -> tuple[float, float, float]:
    """:func:`extrapolate_planar` of the pose (``x``, ``y``, ``yaw``) on floats, with the
    commands as a sequence; returns the extrapolated (x, y, yaw)."""
    if t <= stamp or not items:
        return x, y, yaw
    for k, (tk, vk) in enumerate(items):
        t_next = items[k + 1][0] if k + 1 < len(items) else t
        lo = max(tk, stamp)
        hi = min(t_next, t)
        if hi > lo:
            dt = hi - lo
            x += float(vk[0]) * dt
            y += float(vk[1]) * dt
            yaw += float(vk[2]) * dt
    return x, y, yaw


@dataclass
class _RobotChannel:
    pending: deque[Fix] = field(default_factory=deque)
    latest: Fix | None = None


class Localization:
    """A Vicon-like tracker of several robots.

    Args:
        robots: names of the tracked robots (their order fixes the order of random draws).
        config: noise, rate and latency parameters.
        rng: the generator all noise, jitter and dropouts are drawn from.
        t_first: simulated time of the first capture [s].
    """

    def __init__(
        self,
        robots: Sequence[str],
        config: LocalizationConfig,
        rng: np.random.Generator,
        t_first: float = 0.0,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise ConfigError("Localization", "rng", "must be a numpy.random.Generator")
        names = list(robots)
        if len(set(names)) != len(names):
            raise ConfigError("Localization", "robots", f"duplicate robot names in {names}")
        self.config = config
        self._rng = rng
        self._robots = names
        self._channels = {name: _RobotChannel() for name in names}
        self._t_first = float(t_first)
        self._k_next = 0
        self.n_captures = 0  #: number of captures taken so far (frames, not per robot)
        self._next_arrival = math.inf  #: earliest arrival of a pending fix [s]

    @property
    def robots(self) -> tuple[str, ...]:
        """The tracked robots, in draw order."""
        return tuple(self._robots)

    def next_capture_time(self) -> float:
        """Simulated time of the next scheduled capture [s]."""
        return self._t_first + self._k_next * self.config.period_s

    def due(self, t: float) -> bool:
        """Whether a capture is due at simulated time ``t`` [s] (call :meth:`sample` then)."""
        return float(t) >= self.next_capture_time() - 1e-9

    def sample(self, t: float, true_poses: Mapping[str, MarkerTruth]) -> bool:
        """Capture a frame at ``t`` [s] if one is due; otherwise do nothing.

        Args:
            t: current simulated time [s].
            true_poses: ground-truth marker poses of every tracked robot at ``t``.

        Returns:
            Whether a frame was captured. Missed capture instants (calls sparser than the
            period) are skipped, not captured late in a burst.

        Raises:
            ConfigError: a tracked robot is missing from ``true_poses``.
        """
        if not self.due(t):
            return False
        self._advance(t)
        for name in self._robots:
            truth = true_poses.get(name)
            if truth is None:
                raise ConfigError("Localization.sample", name, "no true pose given for robot")
            b, a = truth.base, truth.arm
            self._capture(name, float(t), b.position, b.quaternion, a.position, a.quaternion)
        return True

    def sample_markers(self, t: float, markers: Sequence[Sequence[Sequence[float]]]) -> bool:
        """:meth:`sample` with the true marker poses as plain numbers, without building a
        :class:`MarkerTruth` per robot (the world's way; the same draws, the same fixes).

        Args:
            t: current simulated time [s].
            markers: per tracked robot, in the order given at construction: base position
                (x, y, z) [m], base quaternion (w, x, y, z), arm position, arm quaternion.

        Returns:
            Whether a frame was captured (see :meth:`sample`).
        """
        if not self.due(t):
            return False
        self._advance(t)
        t = float(t)
        capture = self._capture
        for name, (bp, bq, ap, aq) in zip(self._robots, markers, strict=True):
            capture(name, t, bp, bq, ap, aq)
        return True

    def _advance(self, t: float) -> None:
        """Book a capture at ``t`` [s]: the next one is due one period after ``t``'s instant."""
        period = self.config.period_s
        # Skip instants that passed without a call, so a capture is never more than one call late.
        self._k_next = max(self._k_next, int(math.floor((t - self._t_first) / period + 1e-9)))
        self._k_next += 1
        self.n_captures += 1

    def _capture(self, name: str, t: float, base_p: Sequence[float], base_q: Sequence[float],
                 arm_p: Sequence[float], arm_q: Sequence[float]) -> None:
        """Draw one robot's capture at ``t`` [s] from its true marker poses and queue its fix."""
        cfg = self.config
        rng = self._rng
        # one call for the robot's 12 normal draws: the same stream, in the same order, as
        # four calls of 3 (base position, base rotation, arm position, arm rotation)
        z = rng.normal(0.0, 1.0, 12)
        r = z * cfg.orientation_noise_rad  # the rotation vectors are r[3:6] and r[9:12]
        zl = z.tolist()
        rl = r.tolist()
        base = self._noisy(base_p, base_q, zl, r, rl, 0)
        arm = self._noisy(arm_p, arm_q, zl, r, rl, 6)
        delay = cfg.latency_s
        if cfg.latency_jitter_s > 0.0:
            delay += float(rng.exponential(cfg.latency_jitter_s))
        lost = cfg.dropout_probability > 0.0 and rng.random() < cfg.dropout_probability
        if not lost:
            fix = Fix(name, t, t + delay, base, arm)
            self._channels[name].pending.append(fix)
            if fix.arrival < self._next_arrival:
                self._next_arrival = fix.arrival

    def next_arrival(self) -> float:
        """Simulated time [s] at which the earliest pending fix is delivered (inf: none
        pending): before it, :meth:`latest` and :meth:`latest_all` return what they last did."""
        return self._next_arrival

    def _noisy(self, position: Sequence[float], quaternion: Sequence[float], zl: list[float],
               r: FloatArray, rl: list[float], k: int) -> Pose:
        """The pose (``position``, ``quaternion``) with noise from the six standard normal
        draws ``zl[k:k + 6]`` (position, then rotation vector); ``r`` (and its floats ``rl``):
        the draws times the orientation noise."""
        # the arithmetic of ``p + z[k:k + 3] * noise``, of quat_from_rotvec(r[k + 3:k + 6])
        # and of quat_multiply with it, then of ``qn / np.linalg.norm(qn)``, on floats: the
        # same IEEE operations in the same order, so the same bits; the two norms stay numpy
        # dots (OpenBLAS), so no summation order can differ
        pn = self.config.position_noise_m
        px, py, pz = position
        noisy_position = (px + zl[k] * pn, py + zl[k + 1] * pn, pz + zl[k + 2] * pn)
        dr = r[k + 3:k + 6]
        angle = math.sqrt(dr.dot(dr))
        if angle < 1e-12:
            w1, x1, y1, z1 = quat_from_rotvec(dr).tolist()
        else:
            s = math.sin(0.5 * angle) / angle
            w1, x1, y1, z1 = math.cos(0.5 * angle), s * rl[k + 3], s * rl[k + 4], s * rl[k + 5]
        w2, x2, y2, z2 = quaternion
        w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
        x = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
        y = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
        z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
        qn = np.array((w, x, y, z))
        norm = math.sqrt(qn.dot(qn))
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        if w < 0.0:
            w, x, y, z = -w, -x, -y, -z
        return Pose(noisy_position, (w, x, y, z))

    def latest(self, robot: str, t: float) -> Fix | None:
        """The newest fix of ``robot`` delivered by simulated time ``t`` [s], or ``None``.

        Query with non-decreasing ``t`` (delivered fixes are consumed; an earlier ``t`` after a
        later one still returns the newer fix).

        Raises:
            ConfigError: ``robot`` is not tracked.
        """
        channel = self._channels.get(robot)
        if channel is None:
            raise ConfigError("Localization.latest", robot, f"not a tracked robot {self._robots}")
        if channel.pending:
            keep: deque[Fix] = deque()
            for fix in channel.pending:
                if fix.arrival <= t:
                    if channel.latest is None or fix.stamp > channel.latest.stamp:
                        channel.latest = fix
                else:
                    keep.append(fix)
            if len(keep) != len(channel.pending):
                channel.pending = keep
                self._next_arrival = min((f.arrival for c in self._channels.values() for f in c.pending),
                                         default=math.inf)
        return channel.latest

    def latest_all(self, t: float) -> dict[str, Fix]:
        """The newest delivered fix of every robot that has one by time ``t`` [s]."""
        out = {}
        for name in self._robots:
            fix = self.latest(name, t)
            if fix is not None:
                out[name] = fix
        return out
