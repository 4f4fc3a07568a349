"""Where the robots start, and the check that robots, build area, structure and cache stay apart.

Layout (world frame = build-area frame, z up)::

                 y
      robots     ^    start poses on rows north of the build area, facing it (yaw -pi/2)
                 |
      ---------[ + ]---------> x     build area at the origin
                 |
      [====== part cache ======]     the cache island at TeamConfig.cache_center
"""

from __future__ import annotations

import math
from typing import Sequence

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.physics.arena import BUILD_AREA_HALF
from youbotsim.physics.cache import PartCache
from youbotsim.physics.robot_geometry import RobotGeometry
from youbotsim.physics.team_config import BasePose, TeamConfig

#: clearance kept between the robots' footprints (circumscribed circles) at their start poses [m]
START_CLEARANCE = 0.05


def start_poses(config: TeamConfig, geometry: RobotGeometry) -> tuple[BasePose, ...]:
    """The config's start poses, or the default rows: the first row 0.25 m clear of the build
    area, neighbours ``config.robot_spacing`` apart (default: the robot's diameter + 0.15 m)."""
    first_row_y = BUILD_AREA_HALF + geometry.radius + 0.25
    spacing = config.robot_spacing or 2.0 * geometry.radius + 0.15
    return config.start_poses or default_start_poses(config.n_robots, spacing, first_row_y)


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
    poses: Sequence[BasePose], geometry: RobotGeometry, cache: PartCache, blueprint: Blueprint
) -> None:
    """Robots apart, off the build area and the cache; the structure clear of the cache."""
    bx, by = blueprint_half_extents(blueprint)
    area = (max(BUILD_AREA_HALF, bx), max(BUILD_AREA_HALF, by))
    gap = (
        abs(cache.center[0]) - cache.half_extents[0] - area[0],
        abs(cache.center[1]) - cache.half_extents[1] - area[1],
    )
    if max(gap) < 0.5:  # room for a robot between the structure and the cache
        raise ConfigError(
            "TeamConfig",
            "cache_center",
            f"the part cache at {cache.center} is within 0.5 m of blueprint {blueprint.name!r} "
            f"(footprint +-{area[0]:.2f} x +-{area[1]:.2f} m); move the cache",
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
        # build area: the marker square, or the structure's footprint if larger
        if _circle_hits_rect(x, y, r, (0.0, 0.0), area):
            raise ConfigError("TeamConfig", "start_poses", f"robot {i} starts on the build area")
        if _circle_hits_rect(x, y, r, cache.center, cache.half_extents):
            raise ConfigError("TeamConfig", "start_poses", f"robot {i} starts on the part cache")


def _circle_hits_rect(
    x: float, y: float, r: float, c: tuple[float, float], h: tuple[float, float]
) -> bool:
    """Whether the circle at (x, y) of radius r overlaps the rectangle centred at c with half
    extents h (all [m])."""
    dx = max(abs(x - c[0]) - h[0], 0.0)
    dy = max(abs(y - c[1]) - h[1], 0.0)
    return math.hypot(dx, dy) < r
