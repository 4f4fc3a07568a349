"""Planar (x, y, yaw) pose arithmetic shared by navigation, the skills and the executor."""

from __future__ import annotations

import math

#: a planar pose in the world frame: x [m], y [m], yaw [rad]
Pose2 = tuple[float, float, float]


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] wrapped into [-pi, pi)."""
    return (float(angle) + math.pi) % (2.0 * math.pi) - math.pi


def angle_distance(a: float, b: float) -> float:
    """The unsigned angle [rad] between headings ``a`` and ``b``, in [0, pi]."""
    return abs(wrap_angle(a - b))


def backed_off(pose: Pose2, distance: float) -> Pose2:
    """``pose`` moved ``distance`` [m] backwards along its own heading (yaw unchanged)."""
    x, y, yaw = pose
    return (x - distance * math.cos(yaw), y - distance * math.sin(yaw), yaw)
