"""The team scene: N youBots, a part cache and the build area, built with :class:`mujoco.MjSpec`.

:func:`build_team_scene` combines three separate pieces (style §3): the arena (floor, light,
build-area marker, cache decals, the ``overview`` camera), the robots (``models/youbot/youbot.xml``
attached once per robot with the prefix :func:`~youbotsim.constants.robot_prefix`) and the parts
(``models/parts/*.xml`` attached once per part with :func:`~youbotsim.constants.part_prefix`).
Building is separate from simulating: the returned :class:`TeamScene` holds the spec, the
compiled model and every pose it chose, so tests and skills can inspect what was built.

Layout (world frame = build-area frame, z up, metres)::

                 y
      robots     ^    start poses on rows north of the build area, facing it (yaw -pi/2)
                 |
      ---------[ + ]---------> x     build area at the origin (site ``build_area``)
                 |
      [====== part cache ======]     an island of floor slots centred at ``cache_center``:
                                     two back-to-back rows, each slot picked from its own side

The cache. The paper's robots have no vision, so every part waits at a fixed, known pose
(:class:`CacheSlot`): parts lie on the floor in slots, long axis along x, in two rows (north
and south of the island's centre line). A slot's ``station`` is a base pose, facing the slot
across the row, from which the grasp site is :data:`CACHE_PICK_REACH` ahead of the arm's joint-1
axis: a comfortable top-down pick (wrist well inside the arm's 0.29 m link reach, the base front
clear of the part). Floor slots rather than a raised shelf: the build area is on the floor too,
so the skills need floor-level picks and places anyway, and a shelf would add contacts and a
second obstacle for the bases without shortening the reach.

Capacity. Each part type of the blueprint gets ``max(supply, number of parts of that type)``
slots (or more through :attr:`TeamConfig.cache_slots`), every slot holding one part. Slots
``0 ... supply - 1`` are the initial supply; the others hold the parts of a later resupply (the
world decides when they become available; physically they are there from the start).

Contacts. Robots and parts collide with each other (contype/conaffinity bit 1). The floor has
only bit 2; parts, the arms and the grippers carry bits 1 and 2, so they rest on or bump into
the floor, while the base boxes carry bit 1 only: the bases ride on their three planar joints
and never touch the floor (no wheel/floor contacts to pay for).

Sleeping. With :attr:`PhysicsOptions.sleep` MuJoCo 4's island sleeping is on
(``mjENBL_SLEEP``); parts in the cache start asleep (body sleep policy ``init``) and wake when
anything touches them. See ``models/parts/README.md`` for the measured effect.

A robot's ``base_x``/``base_y``/``base_yaw`` qpos is its world pose (x [m], y [m], yaw [rad]):
each robot is attached at its start (x, y) with its slide joints' ``ref`` set to that (x, y).
Start a simulation from the ``home`` keyframe (:meth:`TeamScene.reset`); ``qpos0`` has the
robots at their start (x, y) but with yaw 0 and the arm in the candle pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import mujoco
import numpy as np

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.blueprint import Blueprint, PartType, Pose
from youbotsim.errors import ConfigError

#: repository folder of the MJCF models
MODELS_DIR = assets.models_dir()
PARTS_DIR = MODELS_DIR / "parts"

CONTACT_BIT_BODIES = 1  #: robots and parts
CONTACT_BIT_FLOOR = 2  #: the floor (and whatever rests on it: parts)

#: horizontal distance from the arm's joint-1 axis to a cache slot's grasp site at its station [m]
CACHE_PICK_REACH = 0.215
#: clear gap between neighbouring parts in a cache row, along the row [m]
CACHE_GAP_ALONG = 0.06
#: clear gap between the two back-to-back rows of the cache island [m]
CACHE_GAP_ACROSS = 0.06
#: clearance kept between the robots' footprints (circumscribed circles) at their start poses [m]
START_CLEARANCE = 0.05
#: half side of the square build-area marker [m] (the tower's footprint is 0.32 x 0.32 m)
BUILD_AREA_HALF = 0.26


# ------------------------------------------------------------------------------------------
# configuration
# ------------------------------------------------------------------------------------------
_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}


def _finite(source: str, key: str, value: object) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(source, key, f"must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(source, key, f"must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class PhysicsOptions:
    """MuJoCo solver options of the team scene (chosen and measured in ``models/parts/README.md``).

    Attributes:
        timestep: physics timestep [s].
        cone: friction cone, ``"elliptic"`` or ``"pyramidal"``.
        impratio: ratio of frictional to normal constraint impedance (> 1 needs elliptic cones).
        noslip_iterations: iterations of the noslip post-solver (0 = off).
        iterations: main solver iterations.
        ls_iterations: line-search iterations.
        integrator: ``"implicitfast"``, ``"implicit"``, ``"euler"`` or ``"rk4"``.
        solref_timeconst: contact solref time constant of the parts' geoms [s] (>= 2 timestep).
        sleep: enable island sleeping (``mjENBL_SLEEP``).
        sleep_tolerance: velocity under which a tree may fall asleep [m/s, rad/s].
    """

    timestep: float = 0.002
    cone: str = "elliptic"
    impratio: float = 30.0
    noslip_iterations: int = 0
    iterations: int = 100
    ls_iterations: int = 50
    integrator: str = "implicitfast"
    solref_timeconst: float = 0.01
    sleep: bool = True
    sleep_tolerance: float = 1e-3

    def __post_init__(self) -> None:
        src = "PhysicsOptions"
        ts = _finite(src, "timestep", self.timestep)
        if not 0.0 < ts <= 0.01:
            raise ConfigError(src, "timestep", f"must be in (0, 0.01] s, got {self.timestep!r}")
        if self.cone not in _CONES:
            raise ConfigError(src, "cone", f"must be one of {sorted(_CONES)}, got {self.cone!r}")
        imp = _finite(src, "impratio", self.impratio)
        if imp < 1.0:
            raise ConfigError(src, "impratio", f"must be >= 1, got {self.impratio!r}")
        if imp > 1.0 and self.cone != "elliptic":
            raise ConfigError(src, "impratio", "an impratio above 1 needs cone='elliptic'")
        for key in ("noslip_iterations", "iterations", "ls_iterations"):
            v = getattr(self, key)
            least = 0 if key == "noslip_iterations" else 1
            if not isinstance(v, int) or isinstance(v, bool) or v < least:
                raise ConfigError(src, key, f"must be an integer >= {least}, got {v!r}")
        if self.integrator not in _INTEGRATORS:
            raise ConfigError(
                src, "integrator", f"must be one of {sorted(_INTEGRATORS)}, got {self.integrator!r}"
            )
        tc = _finite(src, "solref_timeconst", self.solref_timeconst)
        if tc < 2.0 * ts:
            raise ConfigError(
                src, "solref_timeconst", f"must be >= 2 x timestep = {2 * ts:g} s, got {tc!r}"
            )
        if not isinstance(self.sleep, bool):
            raise ConfigError(src, "sleep", f"must be a bool, got {self.sleep!r}")
        if _finite(src, "sleep_tolerance", self.sleep_tolerance) <= 0.0:
            raise ConfigError(src, "sleep_tolerance", f"must be > 0, got {self.sleep_tolerance!r}")


BasePose = tuple[float, float, float]  #: planar base pose (x [m], y [m], yaw [rad]) in the world


@dataclass(frozen=True)
class TeamConfig:
    """The team and the arena around the blueprint.

    Attributes:
        n_robots: number of youBots (>= 1).
        start_poses: one (x [m], y [m], yaw [rad]) per robot, or ``None`` for the default rows
            north of the build area (:func:`default_start_poses`).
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
    """

    n_robots: int = 4
    start_poses: tuple[BasePose, ...] | None = None
    robot_spacing: float | None = None
    cache_center: tuple[float, float] = (0.0, -1.5)
    cache_slots: Mapping[str, int] = field(default_factory=dict)
    grip_width: float | None = None
    grip_force: float | None = None
    physics: PhysicsOptions = field(default_factory=PhysicsOptions)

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
                clean.append(tuple(_finite(src, f"start_poses[{i}]", c) for c in p))
            object.__setattr__(self, "start_poses", tuple(clean))
        if self.robot_spacing is not None:
            sp = _finite(src, "robot_spacing", self.robot_spacing)
            if sp <= 0.0:
                raise ConfigError(src, "robot_spacing", f"must be > 0, got {self.robot_spacing!r}")
        if len(self.cache_center) != 2:
            raise ConfigError(src, "cache_center", f"must be (x, y), got {self.cache_center!r}")
        object.__setattr__(
            self, "cache_center", tuple(_finite(src, "cache_center", c) for c in self.cache_center)
        )
        for name, k in dict(self.cache_slots).items():
            if not isinstance(k, int) or isinstance(k, bool) or k < 0:
                raise ConfigError(src, "cache_slots", f"{name!r} must be an integer >= 0, got {k!r}")
        if self.grip_width is not None:
            gw = _finite(src, "grip_width", self.grip_width)
            if not 0.014 < gw <= 0.1:
                raise ConfigError(src, "grip_width", f"must be in (0.014, 0.1] m, got {gw!r}")
        if self.grip_force is not None:
            gf = _finite(src, "grip_force", self.grip_force)
            if not 0.0 < gf <= 100.0:
                raise ConfigError(src, "grip_force", f"must be in (0, 100] N, got {gf!r}")
        if not isinstance(self.physics, PhysicsOptions):
            raise ConfigError(src, "physics", f"must be a PhysicsOptions, got {self.physics!r}")


# ------------------------------------------------------------------------------------------
# the robot as the scene sees it
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotAsset:
    """What the scene builder needs from the robot model.

    Attributes:
        make_spec: ``grip_width [m] -> MjSpec`` of one robot, fresh on every call.
        home_qpos: home joint positions by (unprefixed) joint name [m or rad]; base joints
            are overridden by the start poses.
        home_ctrl: home controls by (unprefixed) actuator name.
    """

    make_spec: Callable[[float], mujoco.MjSpec]
    home_qpos: Mapping[str, float]
    home_ctrl: Mapping[str, float]


YOUBOT_XML = MODELS_DIR / "youbot" / "youbot.xml"
YOUBOT_SCENE_XML = MODELS_DIR / "youbot" / "scene.xml"
#: pad-to-pad gap at finger joint 0 is grip_width - this [m] (parts.md; youbotsim.physics.robot)
FINGER_SQUEEZE = 0.014


_SCALAR_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


def default_robot() -> RobotAsset:
    """The youBot of ``models/youbot/``: ``youbot.xml`` with its finger mounts set for the
    part's grip width, and the ``home`` keyframe of ``scene.xml``."""
    key_model = mujoco.MjModel.from_xml_path(str(YOUBOT_SCENE_XML))
    kid = mujoco.mj_name2id(key_model, mujoco.mjtObj.mjOBJ_KEY, C.HOME_KEYFRAME)
    if kid < 0:
        raise ConfigError(str(YOUBOT_SCENE_XML), C.HOME_KEYFRAME, "no home keyframe")
    qpos = {}
    for j in range(key_model.njnt):
        name = mujoco.mj_id2name(key_model, mujoco.mjtObj.mjOBJ_JOINT, j)
        if int(key_model.jnt_type[j]) in _SCALAR_JOINTS:
            qpos[name] = float(key_model.key_qpos[kid, key_model.jnt_qposadr[j]])
    ctrl = {
        mujoco.mj_id2name(key_model, mujoco.mjtObj.mjOBJ_ACTUATOR, a): float(key_model.key_ctrl[kid, a])
        for a in range(key_model.nu)
    }

    def make_spec(grip_width: float) -> mujoco.MjSpec:
        from youbotsim.physics import robot

        spec = robot.load_robot_spec(YOUBOT_XML)
        robot.set_grip_width(spec, grip_width)
        return spec

    return RobotAsset(make_spec, qpos, ctrl)


@dataclass(frozen=True)
class RobotGeometry:
    """Planar numbers of one robot measured from its compiled model at qpos = 0.

    Attributes:
        p_base_j1: (x, y) of the arm's joint-1 axis in the base frame [m].
        half_extents: (x, y) half extents of the base's collision footprint [m] (centred on
            ``base_footprint``).
        radius: radius of the circle about ``base_footprint`` enclosing the robot's collision
            geoms in plan view at the home pose [m].
    """

    p_base_j1: tuple[float, float]
    half_extents: tuple[float, float]
    radius: float


def measure_robot(asset: RobotAsset, grip_width: float) -> RobotGeometry:
    """Compile one robot alone and measure its planar geometry."""
    m = asset.make_spec(grip_width).compile()
    d = mujoco.MjData(m)
    for name, v in asset.home_qpos.items():
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid >= 0:
            d.qpos[m.jnt_qposadr[jid]] = v
    for name in C.BASE_JOINTS:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        d.qpos[m.jnt_qposadr[jid]] = 0.0
    mujoco.mj_forward(m, d)
    jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, C.ARM_JOINTS[0])
    j1 = d.xanchor[jid]
    base_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, C.BASE_BODY)
    lo = np.full(2, np.inf)
    hi = np.full(2, -np.inf)
    radius = 0.0
    for g in range(m.ngeom):
        if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
            continue
        corners = _geom_corners(m, d, g)
        radius = max(radius, float(np.max(np.hypot(corners[:, 0], corners[:, 1]))))
        if m.geom_bodyid[g] == base_id:
            lo = np.minimum(lo, corners[:, :2].min(axis=0))
            hi = np.maximum(hi, corners[:, :2].max(axis=0))
    if not np.all(np.isfinite(lo)):
        raise ConfigError("robot model", C.BASE_BODY, "has no collision geoms")
    half = np.maximum(np.abs(lo), np.abs(hi))
    return RobotGeometry((float(j1[0]), float(j1[1])), (float(half[0]), float(half[1])), radius)


def _geom_corners(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> np.ndarray:
    """World corners (8 x 3) of the bounding box of geom ``g`` [m]."""
    t = m.geom_type[g]
    s = m.geom_size[g]
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        h = s.copy()
    elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
        h = np.array([s[0], s[0], s[0]])
    elif t in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        h = np.array([s[0], s[0], s[1] + (s[0] if t == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0)])
    elif t == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        h = s.copy()
    else:  # meshes etc.: fall back on the bounding sphere
        r = m.geom_rbound[g]
        h = np.array([r, r, r])
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    R = d.geom_xmat[g].reshape(3, 3)
    return d.geom_xpos[g] + (signs * h) @ R.T


# ------------------------------------------------------------------------------------------
# what was built
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CacheSlot:
    """One place in the part cache.

    Attributes:
        type_name: part type this slot holds.
        index: index of the slot among the slots of its type (0 ...).
        part_name: prefix of the part that waits here at the start, e.g. ``beam_03/``
            (:func:`~youbotsim.constants.part_prefix` of ``type_name`` and ``index``).
        T_world_part: pose of the part frame (centre of its collision box) at rest in the slot.
        p_world_grasp: the part's ``grasp_site`` at rest in the slot [m].
        station: base pose (x [m], y [m], yaw [rad]) facing the slot from which a top-down pick
            has the grasp site :data:`CACHE_PICK_REACH` ahead of the joint-1 axis.
        initially_supplied: whether the part belongs to the initial supply (index < supply).
    """

    type_name: str
    index: int
    part_name: str
    T_world_part: Pose
    p_world_grasp: tuple[float, float, float]
    station: BasePose
    initially_supplied: bool


@dataclass(frozen=True)
class PartCache:
    """The part cache: every slot, in a fixed order.

    Attributes:
        center: (x, y) of the island's centre [m].
        half_extents: (x, y) half extents of the island's footprint [m].
        slots: all slots, grouped by type, each group in index order.
    """

    center: tuple[float, float]
    half_extents: tuple[float, float]
    slots: tuple[CacheSlot, ...]

    def of_type(self, type_name: str) -> tuple[CacheSlot, ...]:
        """Slots holding parts of ``type_name`` (empty if none)."""
        return tuple(s for s in self.slots if s.type_name == type_name)

    def capacity(self, type_name: str) -> int:
        """Number of slots for ``type_name``."""
        return len(self.of_type(type_name))

    def slot_of(self, part_name: str) -> CacheSlot:
        """The slot where part ``part_name`` (e.g. ``beam_03/``) starts (KeyError if absent)."""
        for s in self.slots:
            if s.part_name == part_name:
                return s
        raise KeyError(part_name)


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


# ------------------------------------------------------------------------------------------
# layout
# ------------------------------------------------------------------------------------------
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


def _slot_counts(blueprint: Blueprint, config: TeamConfig) -> dict[str, int]:
    counts = {name: 0 for name in blueprint.part_types}
    for p in blueprint:
        counts[p.type] += 1
    for name in config.cache_slots:
        if name not in blueprint.part_types:
            raise ConfigError(
                "TeamConfig", "cache_slots", f"part type {name!r} is not in blueprint {blueprint.name!r}"
            )
    return {
        name: max(t.supply, counts[name], int(config.cache_slots.get(name, 0)))
        for name, t in blueprint.part_types.items()
    }


def _grasp_offset(type_: PartType) -> np.ndarray:
    """grasp_site position in the part frame [m], read from the part model."""
    m = mujoco.MjModel.from_xml_path(str(_part_path(type_)))
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, C.GRASP_SITE)
    if sid < 0:
        raise ConfigError(str(_part_path(type_)), C.GRASP_SITE, "the part model has no grasp site")
    return m.site_pos[sid].copy()


def _part_path(type_: PartType) -> Path:
    path = PARTS_DIR / type_.model
    if not path.is_file():
        raise ConfigError(
            "blueprint", f"part_types.{type_.name}.model", f"no part model file {path}"
        )
    return path


def layout_cache(
    blueprint: Blueprint, config: TeamConfig, geometry: RobotGeometry
) -> PartCache:
    """Lay out the cache slots and their stations (no MuJoCo model needed).

    Types are laid out west to east in the blueprint's type order; slot k of a type sits in
    column k // 2 of that type's block, in the north row for even k and the south row for odd
    k. Parts lie with their long side along x.
    """
    counts = _slot_counts(blueprint, config)
    types = [blueprint.part_types[n] for n in blueprint.part_types if counts[n] > 0]
    half_y_max = max((0.5 * t.size[1] for t in types), default=0.0)
    row_offset = half_y_max + 0.5 * CACHE_GAP_ACROSS  # |y| of each row's centre line
    cx, cy = config.cache_center
    j1_x, j1_y = geometry.p_base_j1
    if abs(j1_y) > 1e-6:
        raise ConfigError("robot model", C.ARM_JOINTS[0], "joint 1 is off the base centre line")
    # the base front must clear the part it picks from
    front_clear = CACHE_PICK_REACH - (geometry.half_extents[0] - j1_x) - half_y_max
    if front_clear < 0.02:
        raise ConfigError(
            "scene", "CACHE_PICK_REACH", f"leaves only {front_clear * 1e3:.0f} mm between base and part"
        )
    blocks = []
    length = 0.0
    for t in types:
        pitch = t.size[0] + CACHE_GAP_ALONG
        ncol = (counts[t.name] + 1) // 2
        blocks.append((t, pitch, ncol, length))
        length += pitch * ncol
    x0 = cx - 0.5 * length
    slots = []
    for t, pitch, ncol, start in blocks:
        offset = _grasp_offset(t)
        for k in range(counts[t.name]):
            col, row = divmod(k, 2)
            north = row == 0
            px = x0 + start + (col + 0.5) * pitch
            py = cy + (row_offset if north else -row_offset)
            pz = 0.5 * t.size[2]
            grasp = (px + offset[0], py + offset[1], pz + offset[2])
            d = CACHE_PICK_REACH + j1_x  # base origin to grasp, along the base's heading
            if north:  # robot north of the row, facing south
                station = (grasp[0], grasp[1] + d, -0.5 * math.pi)
            else:
                station = (grasp[0], grasp[1] - d, 0.5 * math.pi)
            slots.append(
                CacheSlot(
                    type_name=t.name,
                    index=k,
                    part_name=C.part_prefix(t.name, k),
                    T_world_part=Pose((px, py, pz)),
                    p_world_grasp=tuple(float(c) for c in grasp),
                    station=tuple(float(c) for c in station),
                    initially_supplied=k < t.supply,
                )
            )
    half = (0.5 * length, row_offset + half_y_max)
    return PartCache((cx, cy), half, tuple(slots))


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


def _check_layout(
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
    dx = max(abs(x - c[0]) - h[0], 0.0)
    dy = max(abs(y - c[1]) - h[1], 0.0)
    return math.hypot(dx, dy) < r


# ------------------------------------------------------------------------------------------
# the arena
# ------------------------------------------------------------------------------------------
_ARENA = """
<mujoco model="youbot_team">
  <compiler angle="radian" autolimits="true"/>
  <visual>
    <global offwidth="1920" offheight="1080" azimuth="120" elevation="-35"/>
    <quality shadowsize="2048" offsamples="4"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="60"/>
  </visual>
  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.62 0.72 0.82"
             rgb2="0.95 0.96 0.98" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.60 0.61 0.62" rgb2="0.60 0.61 0.62"
             mark="edge" markrgb="0.45 0.46 0.47" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="2 2" texuniform="true" reflectance="0.0"/>
    <material name="build_area" rgba="0.98 0.62 0.10 1"/>
    <material name="cache_pad" rgba="0.30 0.42 0.52 1"/>
    <material name="cache_slot" rgba="0.22 0.30 0.38 1"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0 -1" directional="true" castshadow="true"
           diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </worldbody>
</mujoco>
"""


def _arena_spec(physics: PhysicsOptions, floor_half: float) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_string(_ARENA)
    opt = spec.option
    opt.timestep = physics.timestep
    opt.cone = _CONES[physics.cone]
    opt.impratio = physics.impratio
    opt.noslip_iterations = physics.noslip_iterations
    opt.iterations = physics.iterations
    opt.ls_iterations = physics.ls_iterations
    opt.integrator = _INTEGRATORS[physics.integrator]
    opt.sleep_tolerance = physics.sleep_tolerance
    if physics.sleep:
        opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    spec.worldbody.add_geom(
        name=C.FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[floor_half, floor_half, 0.05],
        material="grid",
        contype=CONTACT_BIT_FLOOR,
        conaffinity=CONTACT_BIT_FLOOR,
        condim=3,
        friction=[0.8, 0.005, 0.0001],
    )
    return spec


def _decal(
    spec: mujoco.MjSpec,
    name: str,
    center: Sequence[float],
    half: Sequence[float],
    material: str,
    height: float,
) -> None:
    """A visual-only floor marking (group 1, no contacts) of half extents ``half`` [m]."""
    spec.worldbody.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[center[0], center[1], 0.5 * height],
        size=[half[0], half[1], 0.5 * height],
        material=material,
        contype=0,
        conaffinity=0,
        group=1,
    )


def _add_build_area(spec: mujoco.MjSpec) -> None:
    h, w, t = BUILD_AREA_HALF, 0.012, 0.0012
    for i, (c, half) in enumerate(
        [((0, h), (h + w, w)), ((0, -h), (h + w, w)), ((h, 0), (w, h - w)), ((-h, 0), (w, h - w))]
    ):
        _decal(spec, f"build_area_edge{i}", c, half, "build_area", t)
    spec.worldbody.add_site(
        name=C.BUILD_AREA_SITE,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0, 0, 0.0005],
        size=[h, h, 0.0005],
        rgba=[0.98, 0.62, 0.10, 0.25],
        group=4,
    )


def _add_cache_decals(spec: mujoco.MjSpec, cache: PartCache, blueprint: Blueprint) -> None:
    margin = 0.02
    _decal(
        spec,
        "cache_pad",
        cache.center,
        (cache.half_extents[0] + margin, cache.half_extents[1] + margin),
        "cache_pad",
        0.0008,
    )
    for s in cache.slots:
        size = blueprint.part_types[s.type_name].size
        name = f"cache_slot_{s.part_name.rstrip('/')}"
        half = (0.5 * size[0] + 0.008, 0.5 * size[1] + 0.008)
        _decal(spec, name, s.T_world_part.position, half, "cache_slot", 0.0012)
    spec.worldbody.add_site(
        name=C.CACHE_SITE,
        pos=[cache.center[0], cache.center[1], 0.001],
        size=[0.01, 0.01, 0.01],
        group=4,
    )


def _add_overview_camera(
    spec: mujoco.MjSpec,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    fovy_deg: float = 40.0,
    aspect: float = 16 / 9,
    azimuth_deg: float = -75.0,
    elevation_deg: float = 42.0,
) -> None:
    """A fixed camera that frames the box [lo, hi] [m] in a ``aspect`` (width / height) image.

    It looks from azimuth ``azimuth_deg`` (from +x towards +y) and ``elevation_deg`` above the
    horizon at the box centre, as close as it can with every box corner inside the view.
    """
    center = 0.5 * (lo + hi)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    back = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    forward = -back
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = math.tan(math.radians(0.5 * fovy_deg))
    tan_h = tan_v * aspect
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    rel = corners - center
    xc, yc, zc = rel @ right, rel @ up, rel @ forward
    dist = float(np.max(np.concatenate([np.abs(xc) / tan_h - zc, np.abs(yc) / tan_v - zc])))
    pos = center + 1.04 * dist * back
    R = np.column_stack([right, up, -forward])  # the camera looks along its -z
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.flatten())
    spec.worldbody.add_camera(name=C.OVERVIEW_CAMERA, pos=pos.tolist(), quat=quat.tolist(), fovy=fovy_deg)


# ------------------------------------------------------------------------------------------
# the builder
# ------------------------------------------------------------------------------------------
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
    first_row_y = BUILD_AREA_HALF + geometry.radius + 0.25
    spacing = config.robot_spacing or 2.0 * geometry.radius + 0.15
    poses = config.start_poses or default_start_poses(config.n_robots, spacing, first_row_y)
    _check_layout(poses, geometry, cache, blueprint)

    # extent of everything, for the floor and the camera
    pts = [np.array([-BUILD_AREA_HALF, -BUILD_AREA_HALF]), np.array([BUILD_AREA_HALF, BUILD_AREA_HALF])]
    c, h = np.array(cache.center), np.array(cache.half_extents)
    pts += [c - h, c + h]
    for x, y, _ in poses:
        pts += [np.array([x, y]) - geometry.radius, np.array([x, y]) + geometry.radius]
    lo2, hi2 = np.min(pts, axis=0), np.max(pts, axis=0)
    floor_half = float(np.max(np.abs(np.concatenate([lo2, hi2])))) + 3.0

    spec = _arena_spec(config.physics, floor_half)
    _add_build_area(spec)
    _add_cache_decals(spec, cache, blueprint)
    _add_overview_camera(spec, np.array([*lo2, 0.0]), np.array([*hi2, 0.45]))

    # robots: each attached at its start (x, y), with its slide joints' reference positions
    # at that (x, y), so base_x/base_y qpos stay world coordinates and qpos0 has no overlaps
    prefixes = tuple(C.robot_prefix(i) for i in range(config.n_robots))
    for prefix, (x0, y0, _) in zip(prefixes, poses):
        frame = spec.worldbody.add_frame(pos=[x0, y0, 0.0])
        child = robot.make_spec(grip_width)
        if config.grip_force is not None:
            from youbotsim.physics import robot as youbot

            youbot.set_grip_force(child, config.grip_force)
        spec.attach(child, prefix=prefix, frame=frame)
        for name, ref in zip(C.BASE_JOINTS[:2], (x0, y0)):
            spec.joint(prefix + name).ref = ref

    # parts, each attached at its slot
    tc = config.physics.solref_timeconst
    part_specs: dict[str, mujoco.MjSpec] = {}
    for s in cache.slots:
        t = blueprint.part_types[s.type_name]
        if t.name not in part_specs:
            part_specs[t.name] = mujoco.MjSpec.from_file(str(_part_path(t)))
        child = part_specs[t.name].copy()
        for g in child.geoms:
            if g.contype or g.conaffinity:
                g.solref = [tc, 1.0]
        body = child.body(C.PART_BODY)
        if body is None:
            raise ConfigError(str(_part_path(t)), C.PART_BODY, "the part model has no such body")
        if config.physics.sleep:
            body.sleep = mujoco.mjtSleepPolicy.mjSLEEP_INIT
        frame = spec.worldbody.add_frame(
            pos=list(s.T_world_part.position), quat=list(s.T_world_part.quaternion)
        )
        spec.attach(child, prefix=s.part_name, frame=frame)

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
    )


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
