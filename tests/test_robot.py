"""youbotsim.physics.robot: spec edits, name index, control conversions, planar IK."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from youbotsim import constants as C
from youbotsim.physics import robot as R
from youbotsim.errors import ConfigError, PlanningError


def _team(n: int) -> mujoco.MjSpec:
    world = mujoco.MjSpec()
    world.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for i in range(n):
        robot = R.load_robot_spec()
        frame = world.worldbody.add_frame(pos=[2.0 * i, 0.0, 0.0])
        world.attach(robot, prefix=C.robot_prefix(i), frame=frame)
    return world


def test_load_missing_file_raises() -> None:
    with pytest.raises(ConfigError, match="not found"):
        R.load_robot_spec("/nonexistent/youbot.xml")


def test_index_with_prefix_in_a_team() -> None:
    spec = _team(2)
    R.set_grip_width(spec, 0.040, prefix=C.robot_prefix(1))
    R.set_grip_force(spec, 3.0, prefix=C.robot_prefix(1))
    model = spec.compile()
    i0, i1 = R.RobotIndex(model, C.robot_prefix(0)), R.RobotIndex(model, C.robot_prefix(1))
    assert set(i0.arm_qpos).isdisjoint(i1.arm_qpos)
    assert list(i1.base_qpos) == [10, 11, 12]
    assert model.actuator_forcerange[i1.gripper_ctrl] == pytest.approx((-3.0, 3.0))
    assert model.actuator_forcerange[i0.gripper_ctrl] == pytest.approx(
        (-R.DEFAULT_GRIP_FORCE, R.DEFAULT_GRIP_FORCE))
    y = [model.body(C.robot_prefix(k) + C.FINGER_BODIES[0]).pos[1] for k in (0, 1)]
    assert y == pytest.approx([0.005, 0.013])
    assert (i0.name, i1.name) == ("youbot0", "youbot1")
    assert R.RobotIndex(R.load_robot_spec().compile()).name == ""
    with pytest.raises(ConfigError, match="no such joint"):
        R.RobotIndex(model, "youbot7/")


def test_default_file_matches_module_defaults() -> None:
    spec = R.load_robot_spec()
    before = spec.compile()
    R.set_grip_width(spec, R.DEFAULT_GRIP_WIDTH)
    R.set_grip_force(spec, R.DEFAULT_GRIP_FORCE)
    R.set_base_limits(spec)
    after = spec.compile()
    for name in ("actuator_forcerange", "actuator_ctrlrange", "actuator_gainprm",
                 "actuator_biasprm", "body_pos", "dof_damping"):
        np.testing.assert_allclose(getattr(after, name), getattr(before, name), rtol=1e-3, atol=1e-9)


def test_set_base_limits_scales_forces() -> None:
    spec = R.load_robot_spec()
    R.set_base_limits(spec, max_speed=0.5, max_yaw_rate=1.0, max_acceleration=0.5,
                      max_yaw_acceleration=0.8)
    model = spec.compile()
    mass, yaw_inertia = R.base_inertia(spec)
    assert mass == pytest.approx(28.066)
    a = [model.actuator(n).id for n in C.BASE_ACTUATORS]
    assert model.actuator_ctrlrange[a[0]] == pytest.approx((-0.5, 0.5))
    assert model.actuator_ctrlrange[a[2]] == pytest.approx((-1.0, 1.0))
    assert model.actuator_forcerange[a[1]] == pytest.approx((-0.5 * mass, 0.5 * mass))
    assert model.actuator_forcerange[a[2]] == pytest.approx((-0.8 * yaw_inertia, 0.8 * yaw_inertia))
    with pytest.raises(ConfigError, match="max_speed"):
        R.set_base_limits(spec, max_speed=0.0)


@pytest.mark.parametrize("bad", [-0.001, 0.08, float("nan")])
def test_mount_gap_range_checked(bad: float) -> None:
    with pytest.raises(ConfigError, match="mount_gap"):
        R.set_finger_mount_gap(R.load_robot_spec(), bad)


def test_grip_width_below_undersize_rejected() -> None:
    with pytest.raises(ConfigError, match="grip_width"):
        R.mount_gap_for_grip_width(0.010)
    assert R.mount_gap_for_grip_width(0.024) == pytest.approx(0.010)


@settings(max_examples=50, deadline=None)
@given(vx=st.floats(-1, 1), vy=st.floats(-1, 1), wz=st.floats(-2, 2), yaw=st.floats(-7, 7))
def test_base_velocity_frames_round_trip(vx: float, vy: float, wz: float, yaw: float) -> None:
    v_world = R.base_velocity_world_from_body((vx, vy, wz), yaw)
    assert np.linalg.norm(v_world[:2]) == pytest.approx(math.hypot(vx, vy), abs=1e-12)
    np.testing.assert_allclose(R.base_velocity_body_from_world(v_world, yaw), (vx, vy, wz), atol=1e-12)


def test_body_forward_is_world_heading() -> None:
    np.testing.assert_allclose(R.base_velocity_world_from_body((1.0, 0.0, 0.0), math.pi / 2),
                               (0.0, 1.0, 0.0), atol=1e-12)


def test_arm_ctrl_feedforward() -> None:
    model = mujoco.MjModel.from_xml_path(str(R.YOUBOT_XML))
    index = R.RobotIndex(model)
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    qd = np.array([1.0, -1.0, 0.5, 0.0, 2.0])
    a = index.arm_ctrl
    tau = (-model.actuator_biasprm[a, 2] + model.dof_damping[index.arm_dof]) / model.actuator_gainprm[a, 0]
    np.testing.assert_allclose(R.arm_ctrl_from_reference(index, q, qd), q + tau * qd)
    with pytest.raises(ConfigError):
        R.arm_ctrl_from_reference(index, q[:4], qd)


@settings(max_examples=40, deadline=None)
@given(reach=st.floats(0.15, 0.40), height=st.floats(0.02, 0.30), q1=st.floats(-2.5, 2.5),
       pitch=st.floats(math.radians(120), math.pi))
def test_planar_ik_matches_forward_kinematics(reach: float, height: float, q1: float,
                                              pitch: float) -> None:
    try:
        q = R.arm_ik_planar(reach, height, pitch, q1=q1)
    except PlanningError:
        return  # out of reach or range: nothing to check
    model = mujoco.MjModel.from_xml_path(str(R.YOUBOT_XML))
    data = mujoco.MjData(model)
    index = R.RobotIndex(model)
    data.qpos[index.arm_qpos] = q
    mujoco.mj_forward(model, data)
    p = data.site_xpos[index.pinch_site]
    heading = -q1  # joint 1 turns about -z
    expect = (R.J1_AXIS_X + reach * math.cos(heading), reach * math.sin(heading), height)
    np.testing.assert_allclose(p, expect, atol=1e-9)
    z_tool = data.site_xmat[index.pinch_site].reshape(3, 3)[:, 2]
    assert z_tool[2] == pytest.approx(math.cos(pitch), abs=1e-9)


def test_planar_ik_reports_unreachable() -> None:
    with pytest.raises(PlanningError, match="out of reach"):
        R.arm_ik_planar(0.9, 0.1, math.pi)
    with pytest.raises(PlanningError, match="arm_joint_4"):
        R.arm_ik_planar(0.183, 0.30, math.pi)  # tool vertical this high: J4 out of range


def test_home_vectors() -> None:
    assert R.home_qpos().shape == (10,) and R.home_ctrl().shape == (9,)
    assert R.home_ctrl()[-1] == R.GRIPPER_OPEN_CTRL
