"""Small helpers about the youBot model (``models/youbot/youbot.xml``).

Three kinds of helper:

- **Spec edits before compile** (:func:`load_robot_spec`, :func:`set_finger_mount_gap`,
  :func:`set_grip_width`, :func:`set_grip_force`, :func:`set_base_limits`): the team scene builder
  loads one spec per robot, sets the finger mounts for the blueprint's part type and the grip
  force, then attaches it with a prefix. Every edit takes the ``prefix`` under which the robot's
  elements are named (``""`` for a spec of the robot alone, ``"youbot0/"`` once attached).
- **Name lookups on a compiled model** (:class:`RobotIndex`): qpos/dof/actuator/site addresses
  of one robot, by the names in :mod:`youbotsim.constants` (the one index the world, the skills
  and the tests share).
- **Control conversions** (:func:`base_velocity_world_from_body`, :func:`arm_ctrl_from_reference`):
  the base actuators take world-frame velocities; the arm's position servos need a velocity
  feed-forward to track a moving reference without lag.

Conventions (see ``models/youbot/README.md``): arm joint zero is the straight-up candle pose;
finger joint zero is the mount gap (pads ``mount_gap`` apart), each finger opens 0 ... 0.0115 m;
the ``gripper`` actuator's ctrl is the total opening beyond the mount gap [m] (0 = closed,
0.023 = fully open), and its force limit is the force each pad presses with [N]. The letters
after the figures below (A, D, L, W, MAN, MR, nav) name the sources listed in that README.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.errors import ConfigError, PlanningError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Folder of the youBot model files.
MODEL_DIR = assets.models_dir() / "youbot"
#: The robot alone (no floor, light or keyframe): the per-robot IK model.
YOUBOT_XML = MODEL_DIR / "youbot.xml"
#: One robot on a floor, with the ``home`` keyframe.
SCENE_XML = MODEL_DIR / "scene.xml"

# --- gripper ---------------------------------------------------------------------------------
#: Travel of each finger [m] (sources A, D of ``models/youbot/README.md``).
FINGER_STROKE = 0.0115
#: Total opening range of the ``gripper`` actuator [m] (ctrl 0 = closed, this = open).
GRIPPER_OPEN_CTRL = 2.0 * FINGER_STROKE
GRIPPER_CLOSED_CTRL = 0.0
#: ``grip_width - mount_gap`` [m] (``models/parts/README.md``): closing squeezes a part by 7 mm a
#: side, the fully open gap is ``grip_width + 0.009``.
MOUNT_GAP_UNDERSIZE = 0.014
#: Part grip width the model file is set for [m]: the log-cabin beam.
DEFAULT_GRIP_WIDTH = 0.024
#: Force each pad presses on a part with [N]: the ``gripper`` actuator's force limit. The real
#: gripper has no public figure; 10 N holds the 10 g beam with a wide margin.
DEFAULT_GRIP_FORCE = 10.0
#: Opening error [m] at which the gripper servo reaches the force limit; kp = force / this.
GRIPPER_SATURATION_ERROR = 0.005
#: Speed of each finger while the gripper pushes at its force limit [m/s] (D: 0.1 m/s at
#: most). The finger joints' damping is ``grip_force / this``, so closing takes the same time
#: (about 0.25 s for a 24 mm beam) whatever the grip force.
GRIPPER_CLOSING_SPEED = 0.05

# --- arm -------------------------------------------------------------------------------------
#: Home arm pose [rad] (candle zero): bent, non-singular, gripper in front of the base
#: pointing down-forward, 0.29 m above the floor. Same as the ``home`` key of scene.xml.
HOME_ARM_QPOS = (0.0, -0.2, 1.3, 1.6, 0.0)
#: Home finger positions [m]: fully open.
HOME_FINGER_QPOS = (FINGER_STROKE, FINGER_STROKE)
#: Trajectory limits the arm servos are tuned for (tests/test_youbot_model.py): 90 deg/s per
#: joint (A, W, MAN); acceleration and jerk chosen (L's controllers use 0.5 ... 2 rad/s^2).
ARM_MAX_VELOCITY = math.pi / 2.0  #: [rad/s]
ARM_MAX_ACCELERATION = 2.0  #: [rad/s^2]
ARM_MAX_JERK = 10.0  #: [rad/s^3]

# --- base ------------------------------------------------------------------------------------
BASE_MAX_SPEED = 0.8  #: [m/s] per axis, controller limit (L)
BASE_MAX_YAW_RATE = 1.6  #: [rad/s]
BASE_MAX_ACCELERATION = 1.25  #: [m/s^2] (nav)
BASE_MAX_YAW_ACCELERATION = 1.6  #: [rad/s^2]

# --- kinematics (for checks and simple planning; the model file is the authority) -----------
#: Arm mount (arm_link_0) on base_link [m] (A).
P_BASE_MOUNT = (0.143, 0.0, 0.046)
#: base_link above the floor [m] (A).
BASE_LINK_HEIGHT = 0.0815
#: Joint-1 axis ahead of the base centre [m] (A).
J1_AXIS_X = 0.167
#: DH-style lengths [m] (MAN, MR, A): mount -> J2 height, J2 ahead of J1, links 2 and 3,
#: J4 -> tool point (pinch_site).
D1, A1, A2, A3, D5 = 0.147, 0.033, 0.155, 0.135, 0.2175
#: Arm joint ranges [rad], candle zero (W, A-rc); the model file holds the same.
ARM_RANGES = tuple((math.radians(lo), math.radians(hi)) for lo, hi in
                   ((-169.0, 169.0), (-65.0, 90.0), (-151.0, 146.0), (-102.5, 102.5), (-167.5, 167.5)))


def load_robot_spec(path: str | Path = YOUBOT_XML) -> mujoco.MjSpec:
    """Load the youBot (or another model file, e.g. :data:`SCENE_XML`) as an :class:`mujoco.MjSpec`."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), None, "robot model file not found")
    return mujoco.MjSpec.from_file(str(path))


def _body(spec: mujoco.MjSpec, name: str) -> mujoco.MjsBody:
    body = spec.body(name)
    if body is None:
        raise ConfigError("robot spec", name, "no such body (wrong prefix?)")
    return body


def _actuator(spec: mujoco.MjSpec, name: str) -> mujoco.MjsActuator:
    act = spec.actuator(name)
    if act is None:
        raise ConfigError("robot spec", name, "no such actuator (wrong prefix?)")
    return act


def set_finger_mount_gap(spec: mujoco.MjSpec, mount_gap: float, prefix: str = "") -> None:
    """Place the finger mounts so the pads are ``mount_gap`` [m] apart at finger joint 0.

    The finger bodies' frames lie on their pad faces, so this sets their y offsets on the palm
    to ``+-mount_gap / 2``. The fully open gap is ``mount_gap + 0.023``.
    """
    gap = float(mount_gap)
    if not (math.isfinite(gap) and 0.0 <= gap <= 0.070):
        raise ConfigError("set_finger_mount_gap", "mount_gap",
                          f"must be within 0 ... 0.070 m (the youBot's mounting range), got {gap!r}")
    for name, sign in zip(C.FINGER_BODIES, (1.0, -1.0)):
        body = _body(spec, prefix + name)
        pos = np.array(body.pos, dtype=float)
        pos[1] = sign * gap / 2.0
        body.pos = pos


def mount_gap_for_grip_width(grip_width: float) -> float:
    """Finger mount gap [m] for a part of ``grip_width`` [m]: ``grip_width - 0.014``."""
    w = float(grip_width)
    if not (math.isfinite(w) and w > MOUNT_GAP_UNDERSIZE):
        raise ConfigError("mount_gap_for_grip_width", "grip_width",
                          f"must exceed {MOUNT_GAP_UNDERSIZE} m, got {w!r}")
    return w - MOUNT_GAP_UNDERSIZE


def set_grip_width(spec: mujoco.MjSpec, grip_width: float, prefix: str = "") -> None:
    """Set the finger mounts for a part of ``grip_width`` [m] (see :func:`mount_gap_for_grip_width`)."""
    set_finger_mount_gap(spec, mount_gap_for_grip_width(grip_width), prefix)


def set_grip_force(spec: mujoco.MjSpec, grip_force: float, prefix: str = "") -> None:
    """Set the force each pad presses on a part with [N] (the ``gripper`` actuator's limit).

    The servo gain follows (``kp = grip_force / 0.005 m``), so a closed gripper is at its force
    limit whenever it squeezes a part by more than 5 mm of its 14 mm undersize; so does the
    finger joints' damping (``grip_force / GRIPPER_CLOSING_SPEED``), which keeps the closing
    speed independent of the force, as a speed-controlled gripper motor would.
    """
    f = float(grip_force)
    if not (math.isfinite(f) and 0.0 < f <= 100.0):
        raise ConfigError("set_grip_force", "grip_force", f"must be within (0, 100] N, got {f!r}")
    act = _actuator(spec, prefix + C.GRIPPER_ACTUATOR)
    kp = f / GRIPPER_SATURATION_ERROR
    act.forcerange = [-f, f]
    gain = np.array(act.gainprm, dtype=float)
    bias = np.array(act.biasprm, dtype=float)
    gain[0] = kp
    bias[1] = -kp
    act.gainprm = gain
    act.biasprm = bias
    for name in C.FINGER_JOINTS:
        joint = spec.joint(prefix + name)
        if joint is None:
            raise ConfigError("robot spec", prefix + name, "no such joint (wrong prefix?)")
        damping = np.array(joint.damping, dtype=float)
        damping[0] = f / GRIPPER_CLOSING_SPEED
        joint.damping = damping


def set_min_timeconst(spec: mujoco.MjSpec, timeconst: float) -> None:
    """Raise every constraint time constant of ``spec`` below ``timeconst`` [s] to it.

    MuJoCo softens any constraint whose ``solref`` time constant is under two timesteps to two
    timesteps at run time; the team scene calls this with ``2 x timestep`` so that the model says
    what the solver does (the finger pads' and the finger coupling's 4 ms become 2 timesteps
    above a 2 ms step). Covers geoms, equalities and joint and tendon limits; direct
    (negative) solref values are left alone.
    """
    tc = float(timeconst)
    for g in spec.geoms:
        if 0.0 < g.solref[0] < tc:
            g.solref = [tc, g.solref[1]]
    for e in spec.equalities:
        if 0.0 < e.solref[0] < tc:
            e.solref = [tc, e.solref[1]]
    for el in (*spec.joints, *spec.tendons):
        if 0.0 < el.solref_limit[0] < tc:
            el.solref_limit = [tc, el.solref_limit[1]]


def set_base_limits(
    spec: mujoco.MjSpec,
    max_speed: float = BASE_MAX_SPEED,
    max_yaw_rate: float = BASE_MAX_YAW_RATE,
    max_acceleration: float = BASE_MAX_ACCELERATION,
    max_yaw_acceleration: float = BASE_MAX_YAW_ACCELERATION,
    prefix: str = "",
) -> None:
    """Set the base's velocity limits (ctrlrange) and the force limits that cap its acceleration.

    The force limits are the robot's total mass times ``max_acceleration`` [N] and its yaw
    inertia at the home arm pose times ``max_yaw_acceleration`` [N m], so a saturated velocity
    step accelerates the base at about these rates. Works on a spec of the robot alone.

    Args:
        max_speed: per-axis speed limit [m/s].
        max_yaw_rate: yaw-rate limit [rad/s].
        max_acceleration: linear acceleration at the force limit [m/s^2].
        max_yaw_acceleration: yaw acceleration at the torque limit [rad/s^2].
        prefix: name prefix of the robot in ``spec``.
    """
    values = dict(max_speed=max_speed, max_yaw_rate=max_yaw_rate,
                  max_acceleration=max_acceleration, max_yaw_acceleration=max_yaw_acceleration)
    for key, value in values.items():
        if not (math.isfinite(float(value)) and float(value) > 0.0):
            raise ConfigError("set_base_limits", key, f"must be a positive number, got {value!r}")
    mass, yaw_inertia = base_inertia(spec, prefix)
    limits = (
        (C.BASE_ACTUATORS[0], max_speed, mass * max_acceleration),
        (C.BASE_ACTUATORS[1], max_speed, mass * max_acceleration),
        (C.BASE_ACTUATORS[2], max_yaw_rate, yaw_inertia * max_yaw_acceleration),
    )
    for name, vmax, fmax in limits:
        act = _actuator(spec, prefix + name)
        act.ctrlrange = [-float(vmax), float(vmax)]
        act.forcerange = [-float(fmax), float(fmax)]


def base_inertia(spec: mujoco.MjSpec, prefix: str = "") -> tuple[float, float]:
    """Total robot mass [kg] and yaw inertia about the base axis at the home arm pose [kg m^2].

    Compiles a copy of ``spec``; only this robot's subtree and its own yaw DOF enter the figures,
    so parts or other robots in ``spec`` do not count.
    """
    model = spec.copy().compile()
    data = mujoco.MjData(model)
    index = RobotIndex(model, prefix)
    data.qpos[index.arm_qpos] = HOME_ARM_QPOS
    mujoco.mj_forward(model, data)
    mass_matrix = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass_matrix)
    root_id = model.body(prefix + C.ROBOT_ROOT_BODY).id
    yaw_dof = int(index.base_dof[2])
    return float(model.body_subtreemass[root_id]), float(mass_matrix[yaw_dof, yaw_dof])


@dataclass(frozen=True)
class RobotIndex:
    """Addresses of one robot's joints, actuators and sites in a compiled model.

    Args:
        model: a compiled model holding the robot.
        prefix: the robot's name prefix (``""`` alone, ``robot_prefix(i)`` in a team scene).

    Attributes (numpy integer arrays, in the order of :mod:`youbotsim.constants`):
        base_qpos, base_dof: of ``base_x``, ``base_y``, ``base_yaw``.
        arm_qpos, arm_dof: of ``arm_joint_1 ... 5``.
        finger_qpos, finger_dof: of the left and right finger joints.
        base_ctrl, arm_ctrl: actuator ids; gripper_ctrl: the ``gripper`` actuator id.
        pinch_site, base_marker_site, arm_marker_site: site ids.
        arm_feedforward_time: per arm servo, (kv + joint damping) / kp [s]: the velocity
            feed-forward gain of :func:`arm_ctrl_from_reference`.
        name: the prefix without its slash (property).
    """

    model: mujoco.MjModel
    prefix: str = ""

    def __post_init__(self) -> None:
        m, p = self.model, self.prefix

        def jid(name: str) -> int:
            i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, p + name)
            if i < 0:
                raise ConfigError("RobotIndex", p + name, "no such joint in the model")
            return i

        def aid(name: str) -> int:
            i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, p + name)
            if i < 0:
                raise ConfigError("RobotIndex", p + name, "no such actuator in the model")
            return i

        def sid(name: str) -> int:
            i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, p + name)
            if i < 0:
                raise ConfigError("RobotIndex", p + name, "no such site in the model")
            return i

        def qpos(names: Sequence[str]) -> IntArray:
            return np.array([m.jnt_qposadr[jid(n)] for n in names], dtype=np.int64)

        def dof(names: Sequence[str]) -> IntArray:
            return np.array([m.jnt_dofadr[jid(n)] for n in names], dtype=np.int64)

        put = object.__setattr__
        put(self, "base_qpos", qpos(C.BASE_JOINTS))
        put(self, "base_dof", dof(C.BASE_JOINTS))
        put(self, "arm_qpos", qpos(C.ARM_JOINTS))
        put(self, "arm_dof", dof(C.ARM_JOINTS))
        put(self, "finger_qpos", qpos(C.FINGER_JOINTS))
        put(self, "finger_dof", dof(C.FINGER_JOINTS))
        put(self, "base_ctrl", np.array([aid(n) for n in C.BASE_ACTUATORS], dtype=np.int64))
        put(self, "arm_ctrl", np.array([aid(n) for n in C.ARM_ACTUATORS], dtype=np.int64))
        put(self, "gripper_ctrl", aid(C.GRIPPER_ACTUATOR))
        put(self, "pinch_site", sid(C.PINCH_SITE))
        put(self, "base_marker_site", sid(C.BASE_MARKER_SITE))
        put(self, "arm_marker_site", sid(C.ARM_MARKER_SITE))
        # Velocity feed-forward time constants of the arm servos: (kv + joint damping) / kp [s].
        kp = m.actuator_gainprm[self.arm_ctrl, 0]
        kv = -m.actuator_biasprm[self.arm_ctrl, 2]
        put(self, "arm_feedforward_time", (kv + m.dof_damping[self.arm_dof]) / kp)

    base_qpos: IntArray = None  # type: ignore[assignment]
    base_dof: IntArray = None  # type: ignore[assignment]
    arm_qpos: IntArray = None  # type: ignore[assignment]
    arm_dof: IntArray = None  # type: ignore[assignment]
    finger_qpos: IntArray = None  # type: ignore[assignment]
    finger_dof: IntArray = None  # type: ignore[assignment]
    base_ctrl: IntArray = None  # type: ignore[assignment]
    arm_ctrl: IntArray = None  # type: ignore[assignment]
    gripper_ctrl: int = -1
    pinch_site: int = -1
    base_marker_site: int = -1
    arm_marker_site: int = -1
    arm_feedforward_time: FloatArray = None  # type: ignore[assignment]

    @property
    def name(self) -> str:
        """The robot's name: its prefix without the slash (``youbot0``; ``""`` for a robot alone)."""
        return self.prefix.rstrip("/")


def arm_ctrl_from_reference(index: RobotIndex, q_ref: ArrayLike, qd_ref: ArrayLike) -> FloatArray:
    """Arm position-servo ctrl that tracks a moving reference without lag [rad].

    A MuJoCo position actuator pulls with ``kp (ctrl - q) - kv qd``; with
    ``ctrl = q_ref + (kv + damping) / kp * qd_ref`` that is a PD law on both position and
    velocity error, which also cancels the joints' viscous damping. Feed ``q_ref``, ``qd_ref``
    from a trajectory sample (e.g. ruckig's ``at_time``) [rad], [rad/s].
    """
    q = np.asarray(q_ref, dtype=float)
    qd = np.asarray(qd_ref, dtype=float)
    if q.shape != (5,) or qd.shape != (5,):
        raise ConfigError("arm_ctrl_from_reference", "q_ref",
                          f"need 5 joint positions and velocities, got {q.shape} and {qd.shape}")
    return q + index.arm_feedforward_time * qd


def base_velocity_world_from_body(v_body: ArrayLike, yaw: float) -> FloatArray:
    """World-frame base velocity command (vx, vy [m/s], yaw rate [rad/s]) from a body-frame one.

    ``v_body`` is (forward, left, yaw rate) in the base frame; ``yaw`` the base heading [rad].
    """
    v = np.asarray(v_body, dtype=float)
    if v.shape != (3,):
        raise ConfigError("base_velocity_world_from_body", "v_body", f"need 3 values, got {v.shape}")
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def base_velocity_body_from_world(v_world: ArrayLike, yaw: float) -> FloatArray:
    """Inverse of :func:`base_velocity_world_from_body`."""
    v = np.asarray(v_world, dtype=float)
    if v.shape != (3,):
        raise ConfigError("base_velocity_body_from_world", "v_world", f"need 3 values, got {v.shape}")
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])


#: Height of the J2 axis above the floor [m] (base_link + mount + d1).
J2_HEIGHT = BASE_LINK_HEIGHT + P_BASE_MOUNT[2] + D1


def arm_ik_planar(reach: float, height: float, pitch: float, q1: float = 0.0, q5: float = 0.0,
                  elbow_up: bool = True) -> FloatArray:
    """Closed-form arm IK in the vertical plane of joint 1 [rad] (candle zero).

    Joints 2-4 form a planar 3-link chain, so a tool point and a tool pitch in that plane fix
    them. For checks, tests and simple top-down moves; the skills use the mink IK.

    Args:
        reach: horizontal distance of the tool point (pinch_site) from the J1 axis, along the
            arm plane [m].
        height: tool point above the base's floor level (base_footprint frame) [m].
        pitch: tool direction in the arm plane, from straight up towards the front [rad]
            (0 = candle, pi / 2 = level forward, pi = pointing down).
        q1: joint 1, which turns the arm plane; at 0 the plane faces the base's +x [rad].
        q5: joint 5, turning the fingers about the tool axis [rad].
        elbow_up: the elbow above the wrist (joint 3 positive).

    Raises:
        PlanningError: the point is out of reach or a joint would leave its range.
    """
    wx = reach - A1 - D5 * math.sin(pitch)
    wz = height - J2_HEIGHT - D5 * math.cos(pitch)
    c3 = (wx * wx + wz * wz - A2 * A2 - A3 * A3) / (2.0 * A2 * A3)
    if abs(c3) > 1.0:
        raise PlanningError(f"arm_ik_planar: wrist ({wx:.3f}, {wz:.3f}) m from J2 is out of reach")
    q3 = math.acos(c3) * (1.0 if elbow_up else -1.0)
    q2 = math.atan2(wx, wz) - math.atan2(A3 * math.sin(q3), A2 + A3 * math.cos(q3))
    q = np.array([q1, q2, q3, pitch - q2 - q3, q5])
    for i, (lo, hi) in enumerate(ARM_RANGES):
        if not lo - 1e-9 <= q[i] <= hi + 1e-9:
            raise PlanningError(f"arm_ik_planar: arm_joint_{i + 1} = {q[i]:.3f} rad is outside "
                                f"[{lo:.3f}, {hi:.3f}] for reach {reach} m, height {height} m, "
                                f"pitch {pitch:.3f} rad")
    return q


def home_qpos() -> FloatArray:
    """The robot's 10 qpos at home with the base at the origin: base (3), arm (5), fingers (2)."""
    return np.array([0.0, 0.0, 0.0, *HOME_ARM_QPOS, *HOME_FINGER_QPOS])


def home_ctrl() -> FloatArray:
    """The robot's 9 ctrl at home: base velocities 0, arm at home, gripper open."""
    return np.array([0.0, 0.0, 0.0, *HOME_ARM_QPOS, GRIPPER_OPEN_CTRL])
