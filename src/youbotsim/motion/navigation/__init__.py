"""Navigation of the holonomic base (paper §VI-A): a grid-based global planner over a static
cost map, a trajectory tracker, and the near-goal proportional controller on the arm fix.

Modules, from the bottom up:

- :mod:`.velocity`: world/body frame rotations, saturation and slew limits of base velocity
  commands, and :func:`body_command` (the body-frame command from the robot's yaw estimate).
- :mod:`.costmap`: :class:`CostMap` (cost zones, clearance bands, lethal obstacles),
  :class:`Obstacle`, and :func:`arena_cost_map`, the map of a team scene.
- :mod:`.planner`: :func:`plan_path` (weighted A* plus :func:`simplify_path`),
  :func:`path_blocked`.
- :mod:`.tracker`: :class:`TrajectoryTracker`, which follows a
  :class:`~youbotsim.motion.trajectory.BaseTrajectory` on the base fix.
- :mod:`.precision`: :class:`PrecisionController`, proportional control of the arm marker
  near the goal.
- :mod:`.navigator`: :class:`Navigator`, the state machine that plans, tracks, waits for other
  robots, replans and hands over to the precision controller.

``step`` methods return the **world frame** ``(vx [m/s], vy [m/s], wz [rad/s])``;
``step_body`` methods return the same command in the **robot's own frame**, which is what
``world.RobotCommand.base_velocity`` takes. Nothing here reads ``MjData``: controllers see
fixes (:class:`~youbotsim.physics.localization.Fix`), the time, and other robots' poses as the
agent knows them.
"""

from youbotsim.motion.navigation.costmap import (
    ARENA_ZONE_MARGIN,
    CACHE_PASSING_COST,
    CACHE_PASSING_MARGIN,
    ROBOT_RADIUS,
    CostMap,
    Obstacle,
    Zone,
    arena_cost_map,
    obstacles_from_fixes,
)
from youbotsim.motion.navigation.navigator import (
    NavGoal,
    Navigator,
    NavigatorParams,
    NavObservation,
)
from youbotsim.motion.navigation.planner import (
    Path,
    PlannerParams,
    dynamic_costs,
    path_blocked,
    plan_path,
    simplify_path,
    truncate_polyline,
)
from youbotsim.motion.navigation.precision import (
    BaseFixPrecisionController,
    ControlStatus,
    PrecisionController,
    PrecisionParams,
)
from youbotsim.motion.navigation.tracker import TrackerParams, TrajectoryTracker
from youbotsim.motion.navigation.velocity import (
    CommandLog,
    body_command,
    body_to_world_velocity,
    saturate_velocity,
    slew_limit,
    world_to_body3,
    world_to_body_velocity,
)

__all__ = [
    "ARENA_ZONE_MARGIN",
    "BaseFixPrecisionController",
    "CACHE_PASSING_COST",
    "CACHE_PASSING_MARGIN",
    "CommandLog",
    "ControlStatus",
    "CostMap",
    "NavGoal",
    "NavObservation",
    "Navigator",
    "NavigatorParams",
    "Obstacle",
    "Path",
    "PlannerParams",
    "PrecisionController",
    "PrecisionParams",
    "ROBOT_RADIUS",
    "TrackerParams",
    "TrajectoryTracker",
    "Zone",
    "arena_cost_map",
    "body_command",
    "body_to_world_velocity",
    "dynamic_costs",
    "obstacles_from_fixes",
    "path_blocked",
    "plan_path",
    "saturate_velocity",
    "simplify_path",
    "slew_limit",
    "truncate_polyline",
    "world_to_body3",
    "world_to_body_velocity",
]
