"""Planar base velocity commands: frame rotations, saturation, slew limiting, and the
body-frame command from the robot's own yaw estimate.

Controllers compute **world-frame** commands ``(vx [m/s], vy [m/s], wz [rad/s])``;
``world.RobotCommand.base_velocity`` takes the **robot's own frame**. :func:`body_command`
rotates with the robot's yaw estimate (latest fix dead-reckoned with its commanded yaw rate),
never the true yaw, so a heading error turns into a small path error as on the real robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.motion.trajectory import BaseLimits
from youbotsim.physics.localization import Fix, extrapolate_planar

FloatArray = NDArray[np.float64]


def world_to_body_velocity(v_world: ArrayLike, yaw: float) -> FloatArray:
    """Rotate a world-frame planar velocity (vx, vy, wz) into the base frame of heading ``yaw``."""
    return np.array(world_to_body3(*_floats3(v_world), yaw))


# The controllers' per-period arithmetic on Python floats: the ``*3`` functions take and
# return the three components as floats (the same IEEE operations, in the same order, as the
# array forms above and below, which wrap them), so a control period builds no arrays.

Velocity3 = tuple[float, float, float]


def world_to_body3(vx: float, vy: float, wz: float, yaw: float) -> Velocity3:
    """:func:`world_to_body_velocity` on floats."""
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * vx + s * vy, -s * vx + c * vy, wz)


def saturate3(vx: float, vy: float, wz: float, limits: BaseLimits) -> Velocity3:
    """:func:`saturate_velocity` on floats."""
    speed = math.hypot(vx, vy)
    if speed > limits.max_linear_velocity:
        k = limits.max_linear_velocity / speed
        vx, vy = vx * k, vy * k
    wz = min(max(wz, -limits.max_angular_velocity), limits.max_angular_velocity)
    return (vx, vy, wz)


def slew3(vx: float, vy: float, wz: float, old: Velocity3, dt: float, limits: BaseLimits,
          factor: float = 1.0) -> Velocity3:
    """:func:`slew_limit` on floats: the command (``vx``, ``vy``, ``wz``) after ``old``."""
    ox, oy, ow = old
    if dt <= 0.0:
        return old
    dx, dy = vx - ox, vy - oy
    max_dv = limits.max_linear_acceleration * factor * dt
    n = math.hypot(dx, dy)
    if n > max_dv:
        k = max_dv / n
        vx, vy = ox + dx * k, oy + dy * k
    max_dw = limits.max_angular_acceleration * factor * dt
    wz = ow + min(max(wz - ow, -max_dw), max_dw)
    return (vx, vy, wz)


def _floats3(v: ArrayLike) -> list[float]:
    """The three components of ``v`` as Python floats (the same values as ``np.asarray(v,
    dtype=float)``; scalar float arithmetic on them gives the same bits as numpy's)."""
    if isinstance(v, np.ndarray):
        out = v.astype(float, copy=False).tolist()
    else:
        out = [float(x) for x in v]
    if len(out) != 3:
        raise ValueError(f"expected a planar velocity (vx, vy, wz), got {len(out)} values")
    return out


def body_to_world_velocity(v_body: ArrayLike, yaw: float) -> FloatArray:
    """Rotate a base-frame planar velocity (vx, vy, wz) into the world frame."""
    v = np.asarray(v_body, dtype=float)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def saturate_velocity(v_world: ArrayLike, limits: BaseLimits) -> FloatArray:
    """Scale the linear part down to ``max_linear_velocity`` (keeping its direction) and clip
    the yaw rate to ``max_angular_velocity``."""
    return np.array(saturate3(*_floats3(v_world), limits))


def slew_limit(
    v_new: ArrayLike, v_old: ArrayLike, dt: float, limits: BaseLimits, factor: float = 1.0
) -> FloatArray:
    """Limit the change of a velocity command over ``dt`` [s] to the base accelerations
    (times ``factor``): linear change by norm, yaw-rate change by magnitude."""
    ox, oy, ow = _floats3(v_old)
    if dt <= 0.0:
        return np.array([ox, oy, ow])
    return np.array(slew3(*_floats3(v_new), (ox, oy, ow), dt, limits, factor))


@dataclass
class CommandLog:
    """The world-frame velocity commands a controller issued, for dead reckoning.

    ``items`` are ``(t_k, v_k)``: from ``t_k`` on, ``v_k`` was commanded. Entries older than
    the last fix used are dropped as the log is queried.
    """

    items: list[tuple[float, Velocity3]] = field(default_factory=list)

    def add(self, t: float, v: ArrayLike) -> None:
        """Record that ``v`` (vx, vy, wz) is commanded from time ``t`` [s] on (kept as floats)."""
        self.items.append((float(t), v if type(v) is tuple else tuple(_floats3(v))))

    def since(self, stamp: float) -> list[tuple[float, FloatArray]]:
        """Commands in force from ``stamp`` [s] on (the one active at ``stamp`` first)."""
        k = 0
        for n, (tk, _) in enumerate(self.items):
            if tk <= stamp:
                k = n
        self.items = self.items[k:]
        return self.items

    def pose_estimate(self, fix: Fix, t: float) -> FloatArray:
        """The base pose (x, y, yaw) at ``t`` [s]: ``fix`` dead-reckoned with the commands."""
        return extrapolate_planar(fix.base_planar, fix.stamp, t, self.since(fix.stamp))


def body_command(v_world: ArrayLike, fix: Fix | None, t: float, log: CommandLog) -> FloatArray:
    """A world-frame command rotated into the robot's own frame (what
    ``world.RobotCommand.base_velocity`` takes), with the robot's yaw estimate at ``t`` [s]:
    its latest fix's yaw dead-reckoned with its own commanded yaw rate since the capture."""
    if fix is None:
        return np.zeros(3)  # no heading known yet: do not move
    yaw = float(log.pose_estimate(fix, t)[2])
    return world_to_body_velocity(v_world, yaw)
