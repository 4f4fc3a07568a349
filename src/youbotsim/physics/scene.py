"""The team scene: N youBots, a part cache and the build area, built with :class:`mujoco.MjSpec`.

:func:`build_team_scene` combines three separate pieces: the arena (:mod:`.arena`), the robots
(``models/youbot/youbot.xml`` attached once per robot with the prefix
:func:`~youbotsim.constants.robot_prefix`) and the parts (``models/parts/*.xml`` attached once per
cache slot with :func:`~youbotsim.constants.part_prefix`), laid out by :mod:`.cache` and
:mod:`.layout`. Building is separate from simulating: the returned :class:`TeamScene` holds the
spec, the compiled model and every pose it chose, so tests and skills can inspect what was built.

A robot's ``base_x``/``base_y``/``base_yaw`` qpos is its world pose (x [m], y [m], yaw [rad]):
each robot is attached at its start (x, y) with its slide joints' ``ref`` set to that (x, y).
Start a simulation from the ``home`` keyframe (:meth:`TeamScene.reset`); ``qpos0`` has the
robots at their start (x, y) but with yaw 0 and the arm in the candle pose.

With :attr:`PhysicsOptions.sleep` MuJoCo's island sleeping is on; parts in the cache start
asleep (body sleep policy ``init``) and wake when anything touches them (measured effect in
``models/parts/README.md``).

This module also re-exports the names that used to live here (options, team config, robot
geometry, cache, arena, layout), so ``from youbotsim.physics.scene import ...`` keeps working.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.blueprint import Blueprint, Pose
from youbotsim.errors import ConfigError
from youbotsim.physics import robot as youbot
from youbotsim.physics.arena import (
    BUILD_AREA_MARGIN,
    CONTACT_BIT_BODIES,
    CONTACT_BIT_FLOOR,
    add_build_area,
    add_cache_decals,
    add_overview_camera,
    arena_spec,
)
from youbotsim.physics.cache import (
    CACHE_GAP_ACROSS,
    CACHE_GAP_ALONG,
    CACHE_PICK_REACH,
    PARTS_DIR,
    CacheSlot,
    PartCache,
    layout_cache,
    part_model_path,
    slot_counts,
)
from youbotsim.physics.layout import (
    START_CLEARANCE,
    blueprint_half_extents,
    area_bounds,
    build_areas,
    check_layout,
    default_build_areas,
    default_start_poses,
    start_poses,
)
from youbotsim.physics.options import PhysicsOptions
from youbotsim.physics.robot_geometry import (
    FINGER_SQUEEZE,
    YOUBOT_SCENE_XML,
    YOUBOT_XML,
    RobotAsset,
    RobotGeometry,
    default_robot,
    measure_robot,
)
from youbotsim.physics.team_config import BasePose, BuildArea, TeamConfig, resolve_grip_width

#: folder of the MJCF models
MODELS_DIR = assets.models_dir()

__all__ = [
    "BUILD_AREA_MARGIN", "BuildArea", "CACHE_GAP_ACROSS", "CACHE_GAP_ALONG", "CACHE_PICK_REACH",
    "CONTACT_BIT_BODIES", "CONTACT_BIT_FLOOR", "FINGER_SQUEEZE", "MODELS_DIR", "PARTS_DIR",
    "START_CLEARANCE", "YOUBOT_SCENE_XML", "YOUBOT_XML", "BasePose", "CacheSlot", "PartCache",
    "PhysicsOptions", "RobotAsset", "RobotGeometry", "TeamConfig", "TeamScene",
    "blueprint_half_extents", "build_areas", "build_team_scene", "check_layout", "default_robot",
    "default_build_areas", "default_start_poses", "layout_cache", "measure_robot", "part_model_path",
    "resolve_grip_width", "slot_counts", "start_poses", "wake_bodies",
]


@dataclass
class TeamScene:
    """A built team scene.

    Attributes:
        blueprint: the blueprint the scene was built for.
        config: the team configuration.
        spec: the MjSpec (compiled into ``model``).
        model: the compiled model, with the keyframe ``home``.
        robot_prefixes: ``youbot0/``, ``youbot1/``, ...
        start_poses: the robots' start poses (x [m], y [m], yaw [rad]), in robot order.
        grip_width: finger-mount setting used for every robot [m].
        cache: the part cache.
        robot_geometry: planar numbers of the robot model.
        build_areas: where the structures are built.
    """

    blueprint: Blueprint
    config: TeamConfig
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    robot_prefixes: tuple[str, ...]
    start_poses: tuple[BasePose, ...]
    grip_width: float
    cache: PartCache
    robot_geometry: RobotGeometry
    build_areas: tuple[BuildArea, ...] = ()

    @property
    def home_key(self) -> int:
        """Id of the ``home`` keyframe."""
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, C.HOME_KEYFRAME)

    @property
    def part_names(self) -> tuple[str, ...]:
        """Prefixes of all parts in the scene, in cache order."""
        return tuple(s.part_name for s in self.cache.slots)

    def make_data(self) -> mujoco.MjData:
        """A new MjData reset to the ``home`` keyframe."""
        data = mujoco.MjData(self.model)
        self.reset(data)
        return data

    def reset(self, data: mujoco.MjData) -> None:
        """Reset ``data`` to the ``home`` keyframe and run ``mj_forward``."""
        mujoco.mj_resetDataKeyframe(self.model, data, self.home_key)
        mujoco.mj_forward(self.model, data)

    def part_qpos_slice(self, part_name: str) -> slice:
        """Slice of ``qpos`` holding the free joint (x, y, z, qw, qx, qy, qz) of ``part_name``."""
        jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, part_name + C.PART_JOINT)
        if jid < 0:
            raise KeyError(part_name)
        a = int(self.model.jnt_qposadr[jid])
        return slice(a, a + 7)

    def part_body(self, part_name: str) -> int:
        """Body id of part ``part_name``."""
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, part_name + C.PART_BODY)
        if bid < 0:
            raise KeyError(part_name)
        return bid

    def set_part_pose(self, data: mujoco.MjData, part_name: str, T_world_part: Pose) -> None:
        """Put part ``part_name`` at ``T_world_part`` at rest (qpos and qvel; no mj_forward).

        For initial conditions only (tests, experiments that start from a built structure):
        during a trial parts move by physics alone. Call :func:`wake_bodies` afterwards when
        sleeping is on.
        """
        sl = self.part_qpos_slice(part_name)
        data.qpos[sl] = (*T_world_part.position, *T_world_part.quaternion)
        jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, part_name + C.PART_JOINT)
        a = int(self.model.jnt_dofadr[jid])
        data.qvel[a : a + 6] = 0.0

    def place_blueprint(self, data: mujoco.MjData) -> dict[str, str]:
        """Move parts from the cache to their blueprint poses; return part id -> part name.

        The k-th blueprint part of a type takes the part of cache slot k of that type. Calls
        ``mj_forward``. Wakes the moved parts (a sleeping part would not collide).
        """
        counters: dict[str, int] = {}
        assignment = {}
        for part in self.blueprint:
            k = counters.get(part.type, 0)
            counters[part.type] = k + 1
            name = C.part_prefix(part.type, k)
            self.set_part_pose(data, name, part.pose)
            assignment[part.id] = name
        wake_bodies(self.model, data, [self.part_body(n) for n in assignment.values()])
        return assignment


def wake_bodies(model: mujoco.MjModel, data: mujoco.MjData, bodies: Sequence[int]) -> None:
    """Wake the trees of ``bodies`` and run ``mj_forward`` (needed after moving parts by hand).

    MuJoCo 4 has no public wake call in Python; ``mj_wake`` (inside ``mj_forward``) wakes any
    sleeping tree with a nonzero applied force, so a negligible ``xfrc_applied`` (1e-12 N) is
    set for one ``mj_forward`` and cleared again. Without sleeping this is just ``mj_forward``.
    """
    saved = data.xfrc_applied.copy()
    for b in bodies:
        data.xfrc_applied[b, 2] += 1e-12
    mujoco.mj_forward(model, data)
    data.xfrc_applied[:] = saved
    mujoco.mj_forward(model, data)


def build_team_scene(
    blueprint: Blueprint,
    config: TeamConfig | None = None,
    *,
    robot: RobotAsset | None = None,
) -> TeamScene:
    """Build and compile the team scene for ``blueprint``.

    Args:
        blueprint: the target structure; its part types name the part models.
        config: the team and arena (default :class:`TeamConfig`).
        robot: the robot model (default :func:`default_robot`, the youBot).

    Raises:
        ConfigError: bad configuration, overlapping start poses, missing part model.
    """
    config = config or TeamConfig()
    robot = robot or default_robot()
    grip_width = resolve_grip_width(blueprint, config)
    geometry = measure_robot(robot, grip_width)
    cache = layout_cache(blueprint, config, geometry)
    areas = build_areas(config, blueprint)
    poses = start_poses(config, geometry, blueprint)
    check_layout(poses, geometry, cache, areas)

    lo2, hi2 = _plan_extent(poses, geometry, cache, areas)
    floor_half = float(np.max(np.abs(np.concatenate([lo2, hi2])))) + 3.0
    spec = arena_spec(config.physics, floor_half)
    add_build_area(spec, areas)
    add_cache_decals(spec, cache, blueprint)
    add_overview_camera(spec, np.array([*lo2, 0.0]), np.array([*hi2, 0.45]))

    prefixes = tuple(C.robot_prefix(i) for i in range(config.n_robots))
    _attach_robots(spec, robot, config, grip_width, prefixes, poses)
    _attach_parts(spec, blueprint, config, cache)

    model = spec.compile()
    qpos, ctrl = _home_state(model, robot, prefixes, poses)
    spec.add_key(name=C.HOME_KEYFRAME, qpos=qpos.tolist(), ctrl=ctrl.tolist())
    model = spec.compile()
    return TeamScene(
        blueprint=blueprint,
        config=config,
        spec=spec,
        model=model,
        robot_prefixes=prefixes,
        start_poses=tuple(tuple(float(v) for v in p) for p in poses),
        grip_width=grip_width,
        cache=cache,
        robot_geometry=geometry,
        build_areas=areas,
    )


def _plan_extent(
    poses: Sequence[BasePose], geometry: RobotGeometry, cache: PartCache, areas: Sequence[BuildArea]
) -> tuple[np.ndarray, np.ndarray]:
    """Plan-view (x, y) box [m] around the build areas, the cache and every robot at its start."""
    pts = list(area_bounds(areas))
    c, h = np.array(cache.center), np.array(cache.half_extents)
    pts += [c - h, c + h]
    for x, y, _ in poses:
        pts += [np.array([x, y]) - geometry.radius, np.array([x, y]) + geometry.radius]
    return np.min(pts, axis=0), np.max(pts, axis=0)


def _attach_robots(
    spec: mujoco.MjSpec,
    robot: RobotAsset,
    config: TeamConfig,
    grip_width: float,
    prefixes: Sequence[str],
    poses: Sequence[BasePose],
) -> None:
    """Attach one robot per prefix at its start (x, y), its slide joints' ``ref`` at that
    (x, y), so base_x/base_y qpos are world coordinates and qpos0 has no overlaps."""
    for prefix, (x0, y0, _) in zip(prefixes, poses):
        frame = spec.worldbody.add_frame(pos=[x0, y0, 0.0])
        child = robot.make_spec(grip_width)
        if config.grip_force is not None:
            youbot.set_grip_force(child, config.grip_force)
        youbot.set_min_timeconst(child, 2.0 * config.physics.timestep)
        if config.physics.sleep and config.physics.robot_sleep:
            # actuated trees never sleep by default; the world wakes a robot whose controls change
            child.body(C.ROBOT_ROOT_BODY).sleep = mujoco.mjtSleepPolicy.mjSLEEP_ALLOWED
        spec.attach(child, prefix=prefix, frame=frame)
        for name, ref in zip(C.BASE_JOINTS[:2], (x0, y0)):
            spec.joint(prefix + name).ref = ref


def _attach_parts(
    spec: mujoco.MjSpec, blueprint: Blueprint, config: TeamConfig, cache: PartCache
) -> None:
    """Attach one part per cache slot at its slot, with the parts' contact time constant and,
    with sleeping on, asleep from the start."""
    tc = config.physics.solref_timeconst
    part_specs: dict[str, mujoco.MjSpec] = {}
    for s in cache.slots:
        t = blueprint.part_types[s.type_name]
        if t.name not in part_specs:
            part_specs[t.name] = mujoco.MjSpec.from_file(str(part_model_path(t)))
        child = part_specs[t.name].copy()
        for g in child.geoms:
            if g.contype or g.conaffinity:
                g.solref = [tc, 1.0]
        body = child.body(C.PART_BODY)
        if body is None:
            raise ConfigError(str(part_model_path(t)), C.PART_BODY, "the part model has no such body")
        if config.physics.sleep:
            body.sleep = mujoco.mjtSleepPolicy.mjSLEEP_INIT
        frame = spec.worldbody.add_frame(
            pos=list(s.T_world_part.position), quat=list(s.T_world_part.quaternion)
        )
        spec.attach(child, prefix=s.part_name, frame=frame)


def _home_state(
    model: mujoco.MjModel, robot: RobotAsset, prefixes: Sequence[str], poses: Sequence[BasePose]
) -> tuple[np.ndarray, np.ndarray]:
    """qpos and ctrl of the home keyframe: robots home at their start poses, parts in the cache."""
    qpos = model.qpos0.copy()  # parts: attached at their slots, so qpos0 is the slot pose
    ctrl = np.zeros(model.nu)
    for prefix, pose in zip(prefixes, poses):
        values = dict(robot.home_qpos)
        values.update(zip(C.BASE_JOINTS, pose))
        for name, v in values.items():
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + name)
            if jid < 0:
                raise ConfigError("robot model", name, "home joint not found in the team scene")
            qpos[model.jnt_qposadr[jid]] = v
        for name, v in robot.home_ctrl.items():
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + name)
            if aid < 0:
                raise ConfigError("robot model", name, "home actuator not found in the team scene")
            ctrl[aid] = v
    return qpos, ctrl
