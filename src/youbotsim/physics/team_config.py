"""The team and the arena around the blueprint, as the scene builder takes them.

:class:`TeamConfig` checks its fields where it is made; :func:`resolve_grip_width` settles the
one finger-mount setting every robot of a team uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.physics.options import PhysicsOptions, finite_number

BasePose = tuple[float, float, float]  #: planar base pose (x [m], y [m], yaw [rad]) in the world


@dataclass(frozen=True)
class BuildArea:
    """A rectangle of floor where a structure is built (plan view).

    Attributes:
        center: (x, y) [m].
        half_extents: half sizes along its own axes (x, y) [m].
        yaw: rotation about vertical [rad].
    """

    center: tuple[float, float]
    half_extents: tuple[float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        src = "BuildArea"
        if len(self.center) != 2 or len(self.half_extents) != 2:
            raise ConfigError(src, "center/half_extents", "must be (x, y) pairs")
        object.__setattr__(self, "center", tuple(finite_number(src, "center", c) for c in self.center))
        half = tuple(finite_number(src, "half_extents", c) for c in self.half_extents)
        if min(half) <= 0.0:
            raise ConfigError(src, "half_extents", f"must be > 0, got {half!r}")
        object.__setattr__(self, "half_extents", half)
        object.__setattr__(self, "yaw", finite_number(src, "yaw", self.yaw))


@dataclass(frozen=True)
class TeamConfig:
    """The team and the arena around the blueprint.

    Attributes:
        n_robots: number of youBots (>= 1).
        start_poses: one (x [m], y [m], yaw [rad]) per robot, or ``None`` for the default rows
            north of the build area (:func:`~youbotsim.physics.layout.default_start_poses`).
        robot_spacing: distance between neighbouring default start poses [m]; ``None`` for the
            robot's plan-view diameter plus 0.15 m.
        cache_center: (x, y) of the cache island's centre [m].
        cache_slots: per part type, a minimum number of cache slots (the cache always has at
            least ``max(supply, count)`` slots of each type of the blueprint).
        grip_width: finger-mount setting [m]; ``None`` takes the blueprint's part types'
            ``grip_width`` (which must then agree).
        grip_force: force each finger pad presses with [N] (the gripper actuator's limit);
            ``None`` keeps the robot model's default (``youbotsim.physics.robot.DEFAULT_GRIP_FORCE``).
        physics: solver options.
        build_areas: where the structures are built (floor markings, the layout check);
            ``None``: one rectangle around all parts (:func:`~youbotsim.physics.layout.default_build_areas`).
    """

    n_robots: int = 4
    start_poses: tuple[BasePose, ...] | None = None
    robot_spacing: float | None = None
    cache_center: tuple[float, float] = (0.0, -1.5)
    cache_slots: Mapping[str, int] = field(default_factory=dict)
    grip_width: float | None = None
    grip_force: float | None = None
    physics: PhysicsOptions = field(default_factory=PhysicsOptions)
    build_areas: tuple[BuildArea, ...] | None = None

    def __post_init__(self) -> None:
        src = "TeamConfig"
        n = self.n_robots
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ConfigError(src, "n_robots", f"must be an integer >= 1, got {n!r}")
        if self.start_poses is not None:
            poses = tuple(self.start_poses)
            if len(poses) != n:
                raise ConfigError(
                    src, "start_poses", f"needs one pose per robot ({n}), got {len(poses)}"
                )
            clean = []
            for i, p in enumerate(poses):
                if len(p) != 3:
                    raise ConfigError(src, "start_poses", f"pose {i} must be (x, y, yaw), got {p!r}")
                clean.append(tuple(finite_number(src, f"start_poses[{i}]", c) for c in p))
            object.__setattr__(self, "start_poses", tuple(clean))
        if self.robot_spacing is not None:
            sp = finite_number(src, "robot_spacing", self.robot_spacing)
            if sp <= 0.0:
                raise ConfigError(src, "robot_spacing", f"must be > 0, got {self.robot_spacing!r}")
        if len(self.cache_center) != 2:
            raise ConfigError(src, "cache_center", f"must be (x, y), got {self.cache_center!r}")
        object.__setattr__(
            self, "cache_center", tuple(finite_number(src, "cache_center", c) for c in self.cache_center)
        )
        for name, k in dict(self.cache_slots).items():
            if not isinstance(k, int) or isinstance(k, bool) or k < 0:
                raise ConfigError(src, "cache_slots", f"{name!r} must be an integer >= 0, got {k!r}")
        if self.grip_width is not None:
            gw = finite_number(src, "grip_width", self.grip_width)
            if not 0.014 < gw <= 0.1:
                raise ConfigError(src, "grip_width", f"must be in (0.014, 0.1] m, got {gw!r}")
        if self.grip_force is not None:
            gf = finite_number(src, "grip_force", self.grip_force)
            if not 0.0 < gf <= 100.0:
                raise ConfigError(src, "grip_force", f"must be in (0, 100] N, got {gf!r}")
        if self.build_areas is not None:
            areas = tuple(self.build_areas)
            if not areas or not all(isinstance(a, BuildArea) for a in areas):
                raise ConfigError(src, "build_areas", f"must be a non-empty tuple of BuildArea, got {areas!r}")
            object.__setattr__(self, "build_areas", areas)
        if not isinstance(self.physics, PhysicsOptions):
            raise ConfigError(src, "physics", f"must be a PhysicsOptions, got {self.physics!r}")


def resolve_grip_width(blueprint: Blueprint, config: TeamConfig) -> float:
    """The finger-mount setting [m]: the config's, or the one all part types share."""
    if config.grip_width is not None:
        return float(config.grip_width)
    widths = sorted({round(t.grip_width, 6) for t in blueprint.part_types.values()})
    if not widths:
        raise ConfigError(blueprint.source, "part_types", "the blueprint has no part types")
    if len(widths) > 1:
        raise ConfigError(
            blueprint.source,
            "grip_width",
            f"part types need different finger mounts {widths}; set TeamConfig.grip_width",
        )
    return widths[0]
