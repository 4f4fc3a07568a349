"""The robot as the scene builder sees it: a spec factory, its home state and its planar size.

:class:`RobotAsset` is what :func:`~youbotsim.physics.scene.build_team_scene` needs from a robot
model (:func:`default_robot` is the youBot of ``models/youbot/``); :func:`measure_robot`
compiles one robot alone and returns the :class:`RobotGeometry` the layout is planned with.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import mujoco
import numpy as np

from youbotsim import constants as C
from youbotsim.errors import ConfigError
from youbotsim.physics import robot
from youbotsim.physics.robot import SCENE_XML as YOUBOT_SCENE_XML
from youbotsim.physics.robot import YOUBOT_XML

#: pad-to-pad gap at finger joint 0 is grip_width - this [m] (:data:`robot.MOUNT_GAP_UNDERSIZE`)
FINGER_SQUEEZE = robot.MOUNT_GAP_UNDERSIZE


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
        spec = robot.load_robot_spec(YOUBOT_XML)
        robot.set_grip_width(spec, grip_width)
        return spec

    return RobotAsset(make_spec, qpos, ctrl)


@dataclass(frozen=True)
class RobotGeometry:
    """Planar numbers of one robot, measured from its compiled model at its home arm pose with
    the base at the origin.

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
