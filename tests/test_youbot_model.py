"""The youBot model (models/youbot/): compiles, runs clean, matches the spec table, tracks.

Menagerie-style checks (compile, random controls without warnings, the numbers of the table in
``models/youbot/README.md``, scene.xml's solver options = the team scene's) plus physical ones:
arm tracking of a jerk-limited 90 deg/s trajectory, base velocity tracking and acceleration, the
gripper's full stroke.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from ruckig import InputParameter, Result, Ruckig, Trajectory

from youbotsim import constants as C
from youbotsim.physics import robot as R
from youbotsim.physics.options import PhysicsOptions

DEG = math.pi / 180.0

#: Candle-zero ranges [deg] and effort limits [N m] (README: W, A-rc; A).
SPEC_RANGES_DEG = ((-169.0, 169.0), (-65.0, 90.0), (-151.0, 146.0), (-102.5, 102.5), (-167.5, 167.5))
SPEC_EFFORT = (9.5, 9.5, 6.0, 2.0, 1.0)
SPEC_LINK_MASS = (0.961, 1.390, 1.318, 0.821, 0.769, 0.687)


@pytest.fixture(scope="module")
def robot_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(R.YOUBOT_XML))


@pytest.fixture(scope="module")
def scene_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(R.SCENE_XML))


def _step(model: mujoco.MjModel, data: mujoco.MjData, n: int = 1) -> None:
    for _ in range(n):
        mujoco.mj_step(model, data)
    assert not np.any(data.warning.number), f"MuJoCo warnings {data.warning.number}"


def _reset_home(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(C.HOME_KEYFRAME).id)
    mujoco.mj_forward(model, data)
    return data


# --- files and names --------------------------------------------------------------------------


def test_robot_file_is_the_robot_only(robot_model: mujoco.MjModel) -> None:
    assert robot_model.nkey == 0
    assert robot_model.nlight == 0
    assert not np.any(robot_model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)
    assert robot_model.nq == 10 and robot_model.nv == 10 and robot_model.nu == 9


def test_every_constant_name_exists(robot_model: mujoco.MjModel) -> None:
    index = R.RobotIndex(robot_model)
    m = robot_model
    assert m.body(C.ROBOT_ROOT_BODY).id == 1  # root body first, at floor level
    assert np.allclose(m.body_pos[1], 0.0)
    for name in (C.BASE_BODY, *C.ARM_BODIES, C.GRIPPER_PALM_BODY, *C.FINGER_BODIES):
        m.body(name)
    for name in C.FINGER_PAD_GEOMS:
        m.geom(name)
    m.tendon(C.GRIPPER_TENDON)
    # base joints: slide x, slide y, hinge z, in that order
    types = [m.jnt_type[m.joint(n).id] for n in C.BASE_JOINTS]
    assert types == [mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE]
    assert list(index.base_qpos) == [0, 1, 2]
    assert [m.actuator(n).trnid[0] for n in C.ARM_ACTUATORS] == [m.joint(n).id for n in C.ARM_JOINTS]


def test_geom_and_site_groups(robot_model: mujoco.MjModel) -> None:
    m = robot_model
    for g in range(m.ngeom):
        collides = bool(m.geom_contype[g] or m.geom_conaffinity[g])
        assert m.geom_group[g] == (3 if collides else 2), mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
    assert set(m.site_group.tolist()) == {4}


def test_scene_has_the_team_scene_solver_options(scene_model: mujoco.MjModel) -> None:
    spec = mujoco.MjSpec()
    PhysicsOptions().apply(spec)
    team = spec.compile().opt
    for key in ("timestep", "cone", "impratio", "noslip_iterations", "iterations", "ls_iterations",
                "integrator", "solver", "sleep_tolerance", "enableflags", "disableflags"):
        assert getattr(scene_model.opt, key) == getattr(team, key), key


def test_scene_home_key_matches_robot_module(scene_model: mujoco.MjModel) -> None:
    key = scene_model.key(C.HOME_KEYFRAME)
    assert np.allclose(key.qpos, R.home_qpos())
    assert np.allclose(key.ctrl, R.home_ctrl())
    data = _reset_home(scene_model)
    index = R.RobotIndex(scene_model)
    p_pinch = data.site_xpos[index.pinch_site]
    # bent (non-singular) arm: elbow and wrist bent, gripper ahead of the base, above it
    assert abs(R.HOME_ARM_QPOS[2]) > 0.5 and abs(R.HOME_ARM_QPOS[3]) > 0.5
    assert p_pinch[0] > R.J1_AXIS_X + 0.1 and p_pinch[2] > 0.2
    z_tool = data.site_xmat[index.pinch_site].reshape(3, 3)[:, 2]
    assert z_tool[2] < -0.5  # pointing down-forward


# --- spec table ----------------------------------------------------------------------------------


def test_joint_ranges_efforts_and_ctrlranges(robot_model: mujoco.MjModel) -> None:
    m = robot_model
    for name, (lo, hi), effort in zip(C.ARM_JOINTS, SPEC_RANGES_DEG, SPEC_EFFORT):
        j = m.joint(name).id
        assert m.jnt_range[j] == pytest.approx((lo * DEG, hi * DEG), abs=1e-4)
        a = m.actuator(name).id
        assert m.actuator_ctrlrange[a] == pytest.approx(m.jnt_range[j], abs=1e-9)
        assert m.actuator_forcerange[a] == pytest.approx((-effort, effort))
        assert m.jnt_actfrcrange[j] == pytest.approx((-effort, effort))
    for name in C.FINGER_JOINTS:
        assert m.jnt_range[m.joint(name).id] == pytest.approx((0.0, R.FINGER_STROKE))
    assert m.actuator_ctrlrange[m.actuator("base_x").id] == pytest.approx((-0.8, 0.8))
    assert m.actuator_ctrlrange[m.actuator("base_yaw").id] == pytest.approx((-1.6, 1.6))


def test_masses_and_mount(robot_model: mujoco.MjModel) -> None:
    m = robot_model
    for name, mass in zip(C.ARM_BODIES, SPEC_LINK_MASS):
        assert m.body_mass[m.body(name).id] == pytest.approx(mass)
    assert m.body_mass[m.body(C.BASE_BODY).id] == pytest.approx(22.0)
    assert m.body_mass[m.body(C.GRIPPER_PALM_BODY).id] == pytest.approx(0.1)
    for name in C.FINGER_BODIES:
        assert m.body_mass[m.body(name).id] == pytest.approx(0.01)
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    assert data.xpos[m.body(C.BASE_BODY).id] == pytest.approx((0, 0, R.BASE_LINK_HEIGHT))
    assert data.xpos[m.body("arm_link_0").id] == pytest.approx(
        np.add(R.P_BASE_MOUNT, (0, 0, R.BASE_LINK_HEIGHT)))
    assert data.xpos[m.body("arm_link_1").id][0] == pytest.approx(R.J1_AXIS_X)
    base_box = m.geom("base_collision")
    assert 2 * base_box.size == pytest.approx((0.570, 0.360, 0.100))


def test_candle_height_above_mount(robot_model: mujoco.MjModel) -> None:
    m = robot_model
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)  # q = 0 is the candle pose
    index = R.RobotIndex(m)
    p_mount = data.xpos[m.body("arm_link_0").id]
    p_tool = data.site_xpos[index.pinch_site]
    assert p_tool[2] - p_mount[2] == pytest.approx(0.655, abs=0.005)
    assert p_tool[:2] == pytest.approx((R.J1_AXIS_X + R.A1, 0.0), abs=1e-9)  # straight up J2


@pytest.mark.parametrize("q1", [0.0, 1.2, -2.5])
def test_horizontal_reach_from_j1_axis(robot_model: mujoco.MjModel, q1: float) -> None:
    m = robot_model
    data = mujoco.MjData(m)
    index = R.RobotIndex(m)
    data.qpos[index.arm_qpos] = (q1, math.pi / 2, 0.0, 0.0, 0.0)  # stretched out level
    mujoco.mj_forward(m, data)
    p_tool = data.site_xpos[index.pinch_site]
    reach = math.hypot(p_tool[0] - R.J1_AXIS_X, p_tool[1])
    assert reach == pytest.approx(0.54, abs=0.005)


# --- running ---------------------------------------------------------------------------------------


def test_scene_runs_under_random_controls_without_warnings(scene_model: mujoco.MjModel) -> None:
    m = scene_model
    data = _reset_home(m)
    rng = np.random.default_rng(1234)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    hold = int(round(0.1 / m.opt.timestep))
    for _ in range(int(round(2.0 / m.opt.timestep / hold))):
        data.ctrl[:] = rng.uniform(lo, hi)
        _step(m, data, hold)
    assert np.all(np.isfinite(data.qpos))
    assert data.time == pytest.approx(2.0)


def test_home_pose_holds_still(scene_model: mujoco.MjModel) -> None:
    """Gravity compensation plus the servos hold the home pose to well under 0.1 deg."""
    m = scene_model
    data = _reset_home(m)
    _step(m, data, 500)
    index = R.RobotIndex(m)
    assert np.max(np.abs(data.qpos[index.arm_qpos] - R.HOME_ARM_QPOS)) < 0.1 * DEG


def _track_joint(model: mujoco.MjModel, joint: int, q_start: np.ndarray, q_goal: float) -> float:
    """Run one ruckig move of ``joint`` from ``q_start`` and return the max tracking error [rad]."""
    data = _reset_home(model)
    index = R.RobotIndex(model)
    data.qpos[index.arm_qpos] = q_start
    data.ctrl[index.arm_ctrl] = q_start
    mujoco.mj_forward(model, data)
    _step(model, data, 100)
    target = q_start.copy()
    target[joint] = q_goal
    inp = InputParameter(5)
    inp.current_position = list(data.qpos[index.arm_qpos])
    inp.current_velocity = [0.0] * 5
    inp.current_acceleration = [0.0] * 5
    inp.target_position = list(target)
    inp.target_velocity = [0.0] * 5
    inp.target_acceleration = [0.0] * 5
    inp.max_velocity = [R.ARM_MAX_VELOCITY] * 5
    inp.max_acceleration = [R.ARM_MAX_ACCELERATION] * 5
    inp.max_jerk = [R.ARM_MAX_JERK] * 5
    traj = Trajectory(5)
    res = Ruckig(5).calculate(inp, traj)
    assert res in (Result.Working, Result.Finished)
    t0 = data.time
    err = 0.0
    peak_speed = 0.0
    while data.time - t0 < traj.duration + 0.3:
        # the ctrl for the coming step aims at the reference at the end of the step
        t = min(data.time - t0 + model.opt.timestep, traj.duration)
        p, v, _ = traj.at_time(t)
        data.ctrl[index.arm_ctrl] = R.arm_ctrl_from_reference(index, p, v)
        _step(model, data)
        assert data.ncon == 0, "the tracking moves are chosen collision-free"
        err = max(err, float(np.max(np.abs(data.qpos[index.arm_qpos] - np.asarray(p)))))
        peak_speed = max(peak_speed, abs(float(data.qvel[index.arm_dof[joint]])))
    assert peak_speed > 0.98 * R.ARM_MAX_VELOCITY, "the move must reach 90 deg/s"
    return err


#: (joint, start pose, goal) for each joint: big collision-free moves, worst-case inertia for J1.
TRACKING_MOVES = (
    (0, (-2.5, 1.2, 0.2, 0.2, 0.0), 2.5),
    (1, (0.0, -1.0, 0.0, 0.0, 0.0), 1.4),
    (2, (0.0, 0.0, -2.2, 0.0, 0.0), 2.2),
    (3, (0.0, -0.2, 1.3, -1.7, 0.0), 1.7),
    (4, (0.0, -0.2, 1.3, 1.6, -2.8), 2.8),
)


@pytest.mark.parametrize("joint,start,goal", TRACKING_MOVES)
def test_arm_tracks_jerk_limited_90_deg_per_s(scene_model: mujoco.MjModel, joint: int,
                                              start: tuple[float, ...], goal: float) -> None:
    err = _track_joint(scene_model, joint, np.array(start), goal)
    assert err < 1.0 * DEG, f"joint {joint + 1}: max tracking error {err / DEG:.3f} deg"


@pytest.mark.parametrize("joint", range(5))
def test_arm_servo_step_is_well_damped(scene_model: mujoco.MjModel, joint: int) -> None:
    """A 0.3 rad setpoint jump (no trajectory) settles without ringing: overshoot < 3 deg."""
    m = scene_model
    data = _reset_home(m)
    index = R.RobotIndex(m)
    step = -0.3 if joint in (1, 3) else 0.3
    target = float(data.ctrl[index.arm_ctrl[joint]] + step)
    data.ctrl[index.arm_ctrl[joint]] = target
    err = []
    for _ in range(750):
        _step(m, data)
        err.append(float(data.qpos[index.arm_qpos[joint]]) - target)
    overshoot = max(0.0, max(math.copysign(1.0, step) * e for e in err))  # past the target
    assert overshoot < 3.0 * DEG
    assert abs(err[-1]) < 0.05 * DEG


@pytest.mark.parametrize("v_body,yaw", [((0.5, 0.0, 0.0), 0.0), ((0.3, -0.4, 0.0), 0.7),
                                        ((0.0, 0.0, 1.2), 0.0), ((-0.5, 0.2, -1.0), 2.0),
                                        ((0.8, 0.0, 0.0), -1.0), ((0.0, 0.0, -1.6), 0.0)])
def test_base_follows_velocity_command(scene_model: mujoco.MjModel,
                                       v_body: tuple[float, float, float], yaw: float) -> None:
    m = scene_model
    data = _reset_home(m)
    index = R.RobotIndex(m)
    data.qpos[index.base_qpos[2]] = yaw
    mujoco.mj_forward(m, data)
    elapsed = 0.0
    measured = []
    while elapsed < 2.5:
        heading = float(data.qpos[index.base_qpos[2]])
        data.ctrl[index.base_ctrl] = R.base_velocity_world_from_body(v_body, heading)
        _step(m, data)
        elapsed += m.opt.timestep
        if elapsed > 2.0:  # steady state
            measured.append(R.base_velocity_body_from_world(data.qvel[index.base_dof],
                                                            float(data.qpos[index.base_qpos[2]])))
    v = np.mean(measured, axis=0)
    # within 5 % of the commanded speed (a floor of 5 mm/s, 0.01 rad/s for zero commands)
    v_cmd = np.asarray(v_body)
    speed = float(np.linalg.norm(v_cmd[:2]))
    assert np.linalg.norm(v[:2] - v_cmd[:2]) <= max(0.05 * speed, 0.005)
    assert abs(v[2] - v_cmd[2]) <= max(0.05 * abs(v_cmd[2]), 0.01)


def test_base_top_acceleration(scene_model: mujoco.MjModel) -> None:
    """A saturated velocity step accelerates at the spec's 1.25 m/s^2 and 1.6 rad/s^2."""
    m = scene_model
    data = _reset_home(m)
    index = R.RobotIndex(m)
    data.ctrl[index.base_ctrl] = (0.8, 0.0, 1.6)
    n = int(round(0.2 / m.opt.timestep))
    _step(m, data, n)  # 0.2 s: still accelerating
    v0 = data.qvel[index.base_dof].copy()
    _step(m, data, n)
    acc = (data.qvel[index.base_dof] - v0) / (n * m.opt.timestep)
    assert acc[0] == pytest.approx(R.BASE_MAX_ACCELERATION, rel=0.05)
    assert acc[2] == pytest.approx(R.BASE_MAX_YAW_ACCELERATION, rel=0.1)


def test_gripper_full_stroke(scene_model: mujoco.MjModel) -> None:
    m = scene_model
    data = _reset_home(m)
    index = R.RobotIndex(m)
    pads = [m.geom(n).id for n in C.FINGER_PAD_GEOMS]

    def pad_gap() -> float:
        y_palm = data.xmat[m.body(C.GRIPPER_PALM_BODY).id].reshape(3, 3)[:, 1]
        inner = [data.geom_xpos[g] - np.sign(k - 0.5) * m.geom_size[g][1] * y_palm
                 for k, g in zip((1, 0), pads)]
        return float(np.dot(inner[0] - inner[1], y_palm))

    mount_gap = R.mount_gap_for_grip_width(R.DEFAULT_GRIP_WIDTH)
    for ctrl, finger_q in ((R.GRIPPER_CLOSED_CTRL, 0.0), (R.GRIPPER_OPEN_CTRL, R.FINGER_STROKE)):
        data.ctrl[index.gripper_ctrl] = ctrl
        _step(m, data, 500)
        assert data.qpos[index.finger_qpos] == pytest.approx((finger_q, finger_q), abs=2e-4)
        assert pad_gap() == pytest.approx(mount_gap + 2 * finger_q, abs=4e-4)
