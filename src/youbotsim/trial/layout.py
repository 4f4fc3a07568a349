"""Where a trial puts the part cache and the robots at deployment, and the plan-view box the
team uses (what a video of the trial frames)."""

from __future__ import annotations

from typing import Any

#: where the trial puts the part cache (x, y) [m]: far enough south of the build area that a
#: robot approaching a south-side placement clears the cache's north-row pick stations by the
#: navigator's two robot radii plus margin
CACHE_CENTER = (0.0, -2.4)
#: the assembly robots start in a row this far north of the build-area origin, facing south [m]
ASSEMBLY_ROW_Y = 2.6
#: the delivery robots start in a row this far south of the origin, behind the cache, facing
#: north [m]: a delivery robot with nothing to do waits where it stands, out of the way of
#: placements and of the north cell (1.05 m behind the cache's south pick stations; the
#: navigator keeps 0.85 m between robots)
DELIVERY_ROW_Y = -3.9
#: distance between neighbouring start poses in a row [m] (two robot radii plus 0.2 m)
START_SPACING = 1.0


def start_poses(n_assembly: int, n_delivery: int) -> tuple[tuple[float, float, float], ...]:
    """Start poses (x [m], y [m], yaw [rad]) of the team in robot order (assembly robots
    first): see :data:`ASSEMBLY_ROW_Y` and :data:`DELIVERY_ROW_Y`."""
    from youbotsim.physics.scene import default_start_poses

    north = default_start_poses(n_assembly, START_SPACING, ASSEMBLY_ROW_Y, per_row=8)
    south = [(x, 2.0 * CACHE_CENTER[1] - y, -yaw) for (x, y, yaw) in
             default_start_poses(n_delivery, START_SPACING, 2.0 * CACHE_CENTER[1] - DELIVERY_ROW_Y, per_row=8)]
    return tuple(north) + tuple(south)


def plan_extent(scene: Any, layout: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """Plan-view box ((x_min, y_min), (x_max, y_max)) [m] around everything the team uses:
    start poses, homes, waiting poses, giver stations and the cache with its south pick
    stations, robots' disks included.

    Args:
        scene: the :class:`~youbotsim.physics.scene.TeamScene`.
        layout: the executor's team layout (``homes``, ``waits``, ``cells``).
    """
    pts = [(x, y) for x, y, _ in scene.start_poses]
    pts += [p[:2] for p in layout.homes.values()] + [p[:2] for p in layout.waits.values()]
    pts += [c.giver_station[:2] for c in layout.cells.values()]
    c, h = scene.cache.center, scene.cache.half_extents
    pts += [(c[0] - h[0], c[1] - h[1] - 0.45), (c[0] + h[0], c[1] + h[1])]
    r = scene.robot_geometry.radius
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return (min(xs) - r, min(ys) - r), (max(xs) + r, max(ys) + r)
