"""The trajectory tracker: velocity feed-forward plus proportional feedback on the base fix.

A fix is old when it arrives, so the error is taken against the reference *at the fix's
capture time*.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.motion.navigation.velocity import Velocity3, saturate3
from youbotsim.motion.planar import wrap_angle
from youbotsim.motion.trajectory import BaseLimits, BaseTrajectory

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TrackerParams:
    """Gains of the trajectory tracker.

    Attributes:
        position_gain: proportional gain on the position error [1/s].
        yaw_gain: proportional gain on the yaw error [1/s].
    """

    position_gain: float = 1.5
    yaw_gain: float = 1.5


class TrajectoryTracker:
    """Follow a base trajectory: feed-forward velocity plus P feedback on the base fix.

    The fix is compared with the reference at the fix's capture time (it describes the past),
    and the correction is added to the feed-forward at the current time.
    Output: world-frame velocity (vx, vy, wz), saturated to the base limits.
    """

    def __init__(
        self,
        trajectory: BaseTrajectory,
        limits: BaseLimits = BaseLimits(),
        params: TrackerParams = TrackerParams(),
    ) -> None:
        self.trajectory = trajectory
        self.limits = limits
        self.params = params
        # the reference at the newest fix's capture time: the same for every control period
        # until the next fix (10 Hz fixes, 50 Hz control)
        self._ref_stamp: float | None = None
        self._ref_at_stamp: list[float] | None = None

    def command(self, t: float, base_pose: ArrayLike | None, stamp: float | None) -> FloatArray:
        """Velocity command at time ``t`` [s] given the base fix ``base_pose`` (x, y, yaw) of
        capture time ``stamp`` [s] (``None``: feed-forward only)."""
        if base_pose is None or stamp is None:
            return np.array(self.command3(t, None, stamp))
        return np.array(self.command3(t, np.asarray(base_pose, dtype=float).tolist(), stamp))

    def command3(self, t: float, pose: Sequence[float] | None, stamp: float | None) -> Velocity3:
        """:meth:`command` on floats: ``pose`` is the fix's (x, y, yaw) as floats."""
        vx, vy, wz = self.trajectory.velocity(t)
        if pose is not None and stamp is not None:
            if stamp != self._ref_stamp or self._ref_at_stamp is None:
                self._ref_at_stamp = self.trajectory.sample(stamp)[0].tolist()
                self._ref_stamp = stamp
            rx, ry, ryaw = self._ref_at_stamp
            vx += self.params.position_gain * (rx - pose[0])
            vy += self.params.position_gain * (ry - pose[1])
            wz += self.params.yaw_gain * wrap_angle(ryaw - pose[2])
        return saturate3(vx, vy, wz, self.limits)
