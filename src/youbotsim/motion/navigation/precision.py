"""The near-goal precision controller (paper §VI-A): "simple proportional feedback control on
the base velocity given the position of the arm".

It drives the arm marker's horizontal position and the base yaw to their targets, saturated
to a creep speed and the base limits, and declares arrival once several consecutive fixes are
within tolerance.
"""

from __future__ import annotations

import collections
import enum
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.blueprint.model import Pose
from youbotsim.motion.navigation.velocity import (
    CommandLog,
    Velocity3,
    _floats3,
    body_command,
    saturate3,
    slew3,
)
from youbotsim.motion.planar import wrap_angle
from youbotsim.motion.trajectory import BaseLimits
from youbotsim.physics.localization import Fix, extrapolate_floats

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PrecisionParams:
    """Parameters of the near-goal proportional controller (paper §VI-A).

    Attributes:
        position_gain: P gain on the arm marker's horizontal position error [1/s].
        yaw_gain: P gain on the base yaw error [1/s].
        position_tolerance: arrival tolerance on the arm marker position [m].
        yaw_tolerance: arrival tolerance on the base yaw [rad].
        settle_fixes: consecutive fresh fixes within tolerance needed to declare arrival.
        max_speed: speed cap of this controller [m/s] (below the base limit: it is a creep).
        extrapolate: dead-reckon the fix forward to the current time with the commanded
            velocities (the robot's own knowledge), which offsets the fix latency.
        timeout_s: time after which the controller gives up [s].
    """

    position_gain: float = 1.5
    yaw_gain: float = 1.5
    position_tolerance: float = 0.003
    yaw_tolerance: float = 0.01
    settle_fixes: int = 3
    max_speed: float = 0.2
    extrapolate: bool = True
    timeout_s: float = 20.0


#: fresh fixes averaged by the fallback arrival test [-] (1 s at the paper's 10 Hz)
MEAN_FIXES = 10
#: the fallback arrival test starts this long after the controller took over [s]: the mean
#: of the latest :data:`MEAN_FIXES` fixes' errors within the tolerances also counts as arrived
#: (fix noise comparable to the tolerance, e.g. 5 mm against 3 mm, leaves the single-fix
#: test, ``settle_fixes`` in a row, almost never met: every drive then timed out)
MEAN_AFTER_S = 10.0


class ControlStatus(enum.Enum):
    """State of a non-blocking base controller."""

    IDLE = "idle"
    TRACKING = "tracking"  #: following the global path
    FINE = "fine"  #: near-goal proportional control on the arm fix
    WAITING = "waiting"  #: path blocked or no path; braking, then retrying
    ARRIVED = "arrived"
    FAILED = "failed"


class PrecisionController:
    """Proportional feedback on the base velocity from the arm's localization fix.

    Drives the arm marker's horizontal position to ``arm_target_xy`` and the base yaw to
    ``yaw_target``. Between fixes it may dead-reckon with its own commands
    (``params.extrapolate``). Arrived: ``settle_fixes`` fresh fixes in a row within the
    tolerances, or, from :data:`MEAN_AFTER_S` on, the mean error of the latest
    :data:`MEAN_FIXES` fresh fixes within them. Output: world-frame velocity (vx, vy, wz), saturated to
    ``min(params.max_speed, limits.max_linear_velocity)`` and the yaw-rate limit, and
    slew-limited to the base accelerations.

    Args:
        arm_target_xy: where the arm marker should be (x, y) [m], world frame.
        yaw_target: base heading to hold [rad].
        t_start: simulated time the controller takes over [s].
        limits: base limits.
        params: gains and tolerances.
        v_initial: the velocity command in force when it takes over (for a smooth handover).
    """

    def __init__(
        self,
        arm_target_xy: ArrayLike,
        yaw_target: float,
        t_start: float,
        limits: BaseLimits = BaseLimits(),
        params: PrecisionParams = PrecisionParams(),
        v_initial: ArrayLike | None = None,
    ) -> None:
        self.target = np.asarray(arm_target_xy, dtype=float)[:2].copy()
        self._target_xy = (float(self.target[0]), float(self.target[1]))
        self.yaw_target = float(yaw_target)
        self.t_start = float(t_start)
        self.limits = limits
        self.params = params
        self.status = ControlStatus.FINE
        #: the command in force (vx, vy, wz) as floats
        self._v: Velocity3 = (0.0, 0.0, 0.0) if v_initial is None else tuple(_floats3(v_initial))  # type: ignore[assignment]
        self._t_last: float | None = None
        self._log = CommandLog()
        self._good = 0
        self._last_stamp: float | None = None
        #: the latest fresh fixes' raw errors (x [m], y [m], yaw [rad]), for the mean test
        self._recent: collections.deque[tuple[float, float, float]] = collections.deque(maxlen=MEAN_FIXES)
        self._creep = BaseLimits(
            max_linear_velocity=min(params.max_speed, limits.max_linear_velocity),
            max_angular_velocity=limits.max_angular_velocity,
        )
        self.error_xy = math.inf  #: last estimated arm-marker position error [m]
        self.error_yaw = math.inf  #: last estimated yaw error [rad]

    def step_body(self, t: float, fix: Fix | None) -> FloatArray:
        """:meth:`step`, with the command rotated into the robot's own frame
        (:func:`body_command`)."""
        return body_command(self.step(t, fix), fix, t, self._log)

    def step(self, t: float, fix: Fix | None) -> FloatArray:
        """World-frame velocity command at time ``t`` [s] given the latest delivered fix."""
        return np.array(self.step3(t, fix))

    def _marker(self, fix: Fix) -> Pose:
        """The marker this controller servoes on: the arm's."""
        return fix.arm

    def step3(self, t: float, fix: Fix | None) -> Velocity3:
        """:meth:`step` on floats."""
        dt = 0.0 if self._t_last is None else float(t) - self._t_last
        self._t_last = float(t)
        if self.status in (ControlStatus.ARRIVED, ControlStatus.FAILED):
            return self._stop(t, dt)
        if t - self.t_start > self.params.timeout_s:
            self.status = ControlStatus.FAILED
            return self._stop(t, dt)
        if fix is None:
            v_des: Velocity3 = (0.0, 0.0, 0.0)
        else:
            marker = self._marker(fix)
            # the estimate and the error on floats (the same operations as on arrays)
            ex, ey, eyaw = float(marker.position[0]), float(marker.position[1]), fix.base.yaw
            if self.params.extrapolate:
                ex, ey, eyaw = extrapolate_floats(ex, ey, eyaw, fix.stamp, t, self._log.since(fix.stamp))
            tx, ty = self._target_xy
            e = (tx - ex, ty - ey, wrap_angle(self.yaw_target - eyaw))
            self.error_xy = float(math.hypot(e[0], e[1]))
            self.error_yaw = abs(float(e[2]))
            if fix.stamp != self._last_stamp:
                self._last_stamp = fix.stamp
                raw = math.hypot(tx - marker.position[0], ty - marker.position[1])
                raw_yaw = abs(wrap_angle(self.yaw_target - fix.base.yaw))
                if raw <= self.params.position_tolerance and raw_yaw <= self.params.yaw_tolerance:
                    self._good += 1
                else:
                    self._good = 0
                self._recent.append((tx - float(marker.position[0]), ty - float(marker.position[1]),
                                     wrap_angle(self.yaw_target - fix.base.yaw)))
                if self._good >= self.params.settle_fixes or self._mean_arrived(t):
                    self.status = ControlStatus.ARRIVED
                    return self._stop(t, dt)
            v_des = saturate3(self.params.position_gain * e[0], self.params.position_gain * e[1],
                              self.params.yaw_gain * e[2], self._creep)
        self._v = slew3(*v_des, self._v, dt, self.limits)
        self._log.add(t, self._v)
        return self._v

    def _mean_arrived(self, t: float) -> bool:
        """The fallback arrival test: from :data:`MEAN_AFTER_S` on, the mean error of the
        latest :data:`MEAN_FIXES` fresh fixes within the tolerances."""
        if t - self.t_start < MEAN_AFTER_S or len(self._recent) < MEAN_FIXES:
            return False
        n = float(len(self._recent))
        mx = sum(e[0] for e in self._recent) / n
        my = sum(e[1] for e in self._recent) / n
        myaw = sum(e[2] for e in self._recent) / n
        return math.hypot(mx, my) <= self.params.position_tolerance and abs(myaw) <= self.params.yaw_tolerance

    def _stop(self, t: float, dt: float) -> Velocity3:
        """Brake towards standstill (slew-limited); the command."""
        self._v = slew3(0.0, 0.0, 0.0, self._v, dt, self.limits)
        self._log.add(t, self._v)
        return self._v


class BaseFixPrecisionController(PrecisionController):
    """Precision control on the base fix instead of the arm fix (for a goal without an arm
    target): ``arm_target_xy`` is then the base position target (x, y) [m]."""

    def _marker(self, fix: Fix) -> Pose:
        """The marker this controller servoes on: the base's."""
        return fix.base
