"""Where the robots start, and the check that robots, build areas, structure and cache stay apart.

The scene takes the build areas, the cache centre and the start poses from its
:class:`~youbotsim.physics.team_config.TeamConfig`; a trial gets them from the site plan
(:mod:`youbotsim.site`). Without them the defaults are one build area around all parts
(:func:`default_build_areas`) and rows of robots north of it, facing south
(:func:`default_start_poses`).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.physics.arena import BUILD_AREA_MARGIN
from youbotsim.physics.cache import PartCache
from youbotsim.physics.robot_geometry import RobotGeometry
from youbotsim.physics.team_config import BasePose, BuildArea, TeamConfig

#: clearance kept between the robots' footprints (circumscribed circles) at their start poses [m]
START_CLEARANCE = 0.05
#: room kept for a robot between a build area and the cache island [m]
CACHE_ROOM = 0.5


def default_build_areas(blueprint: Blueprint) -> tuple[BuildArea, ...]:
    """One axis-aligned rectangle around every part's collision box in plan view (the bounds
    of its rotated extents) plus :data:`BUILD_AREA_MARGIN`."""
    lo = np.full(2, np.inf)
    hi = np.full(2, -np.inf)
    for p in blueprint:
        R = np.array(p.pose.rotation_matrix())
        ext = np.abs(R[:2, :]) @ (0.5 * np.asarray(blueprint.part_types[p.type].size, dtype=float))
        xy = np.asarray(p.pose.position[:2], dtype=float)
        lo, hi = np.minimum(lo, xy - ext), np.maximum(hi, xy + ext)
    c = 0.5 * (lo + hi)
    h = 0.5 * (hi - lo) + BUILD_AREA_MARGIN
    return (BuildArea((float(c[0]), float(c[1])), (float(h[0]), float(h[1]))),)


def build_areas(config: TeamConfig, blueprint: Blueprint) -> tuple[BuildArea, ...]:
    """The config's build areas, or :func:`default_build_areas`."""
    return config.build_areas if config.build_areas is not None else default_build_areas(blueprint)


def area_bounds(areas: Sequence[BuildArea]) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned (x, y) bounds (lo, hi) [m] of the build areas' corners."""
    pts = np.concatenate([area_corners(a) for a in areas])
    return pts.min(axis=0), pts.max(axis=0)


def area_corners(a: BuildArea) -> np.ndarray:
    """The four corners (4 x 2) of a build area [m], counter-clockwise."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    hx, hy = a.half_extents
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(a.center)


def start_poses(config: TeamConfig, geometry: RobotGeometry, blueprint: Blueprint) -> tuple[BasePose, ...]:
    """The config's start poses, or the default rows: the first row 0.25 m clear of the build
    areas, neighbours ``config.robot_spacing`` apart (default: the robot's diameter + 0.15 m)."""
    if config.start_poses:
        return config.start_poses
    lo, hi = area_bounds(build_areas(config, blueprint))
    first_row_y = float(hi[1]) + geometry.radius + 0.25
    spacing = config.robot_spacing or 2.0 * geometry.radius + 0.15
    poses = default_start_poses(config.n_robots, spacing, first_row_y)
    cx = 0.5 * float(lo[0] + hi[0])
    return tuple((x + cx, y, yaw) for x, y, yaw in poses)


def default_start_poses(n: int, spacing: float, clear_y: float, per_row: int = 6) -> tuple[BasePose, ...]:
    """Start poses on rows north of the build area, centred on x = 0, facing south.

    Args:
        n: number of robots.
        spacing: distance between neighbours, and between rows [m].
        clear_y: y of the first row [m].
        per_row: robots per row.
    """
    poses = []
    for i in range(n):
        row, col = divmod(i, per_row)
        in_row = min(per_row, n - row * per_row)
        x = (col - 0.5 * (in_row - 1)) * spacing
        poses.append((x, clear_y + row * spacing, -0.5 * math.pi))
    return tuple(poses)


def blueprint_half_extents(blueprint: Blueprint) -> tuple[float, float]:
    """Half extents (x, y) of a box about the origin holding every part's footprint [m]
    (each part's box taken at its worst yaw: its centre +- half its xy diagonal)."""
    hx = hy = 0.0
    for p in blueprint:
        sx, sy, _ = blueprint.part_types[p.type].size
        r = 0.5 * math.hypot(sx, sy)
        hx = max(hx, abs(p.pose.position[0]) + r)
        hy = max(hy, abs(p.pose.position[1]) + r)
    return hx, hy


def check_layout(
    poses: Sequence[BasePose], geometry: RobotGeometry, cache: PartCache, areas: Sequence[BuildArea]
) -> None:
    """Robots apart, off the build areas and the cache; the build areas clear of the cache by
    :data:`CACHE_ROOM`."""
    for k, a in enumerate(areas):
        gap = _rect_rect_gap(a, cache.center, cache.half_extents)
        if gap < CACHE_ROOM:  # room for a robot between the structure and the cache
            raise ConfigError(
                "TeamConfig",
                "cache_center",
                f"the part cache at ({cache.center[0]:.2f}, {cache.center[1]:.2f}) is {max(gap, 0.0):.2f} m "
                f"from build area {k} (centre ({a.center[0]:.2f}, {a.center[1]:.2f}) m, half extents "
                f"{a.half_extents[0]:.2f} x {a.half_extents[1]:.2f} m); keep {CACHE_ROOM} m",
            )
    r = geometry.radius + 0.5 * START_CLEARANCE
    for i, (x, y, _) in enumerate(poses):
        for j in range(i):
            xj, yj, _ = poses[j]
            if math.hypot(x - xj, y - yj) < 2.0 * r:
                raise ConfigError(
                    "TeamConfig",
                    "start_poses",
                    f"robots {j} and {i} overlap (centres {math.hypot(x - xj, y - yj):.2f} m "
                    f"apart, need {2 * r:.2f} m)",
                )
        for a in areas:
            if _circle_hits_rect(x, y, r, a.center, a.half_extents, a.yaw):
                raise ConfigError("TeamConfig", "start_poses", f"robot {i} starts on a build area")
        if _circle_hits_rect(x, y, r, cache.center, cache.half_extents):
            raise ConfigError("TeamConfig", "start_poses", f"robot {i} starts on the part cache")


def _circle_hits_rect(
    x: float, y: float, r: float, c: Sequence[float], h: Sequence[float], yaw: float = 0.0
) -> bool:
    """Whether the circle at (x, y) of radius r overlaps the rectangle centred at c with half
    extents h turned by ``yaw`` (all [m], [rad])."""
    cs, sn = math.cos(yaw), math.sin(yaw)
    dx0, dy0 = x - c[0], y - c[1]
    u, v = cs * dx0 + sn * dy0, -sn * dx0 + cs * dy0
    dx = max(abs(u) - h[0], 0.0)
    dy = max(abs(v) - h[1], 0.0)
    return math.hypot(dx, dy) < r


def _rect_rect_gap(a: BuildArea, c: Sequence[float], h: Sequence[float]) -> float:
    """Clear distance between a build area and the axis-aligned rectangle (c, h) [m]
    (<= 0 when they overlap; the larger of the two axis-aligned gaps of the area's bounds
    when they do not, exact for an unturned area)."""
    k = area_corners(a)
    lo, hi = k.min(axis=0), k.max(axis=0)
    gx = max(lo[0] - (c[0] + h[0]), (c[0] - h[0]) - hi[0])
    gy = max(lo[1] - (c[1] + h[1]), (c[1] - h[1]) - hi[1])
    if gx > 0 and gy > 0:
        return math.hypot(gx, gy)
    return max(gx, gy)
