"""Tests of youbotsim.motion.ik on the real robot model (models/youbot/youbot.xml).

Every reached pose is checked by an independent forward-kinematics pass of MuJoCo on a fresh
MjData, never by the solver's own bookkeeping.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np
import pytest

from youbotsim import constants as C
from youbotsim.blueprint import Pose
from youbotsim.errors import PlanningError
from youbotsim.motion.ik import HOME_ARM, ArmIK, base_pose_from_fix, tool_target, yaw_rotation
from youbotsim.physics.localization import Fix

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def ik() -> ArmIK:
    return ArmIK()


FK = Callable[..., tuple[np.ndarray, np.ndarray]]


@pytest.fixture(scope="module")
def fk(models_dir: Path) -> FK:
    """Pinch-site position and rotation by MuJoCo on a fresh model + data."""

    def _fk(q_arm: np.ndarray, base: np.ndarray,
            xml: str = "youbot.xml") -> tuple[np.ndarray, np.ndarray]:
        model = mujoco.MjModel.from_xml_path(str(models_dir / "youbot" / xml))
        data = mujoco.MjData(model)
        for name, v in zip(C.BASE_JOINTS, base):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = v
        for name, v in zip(C.ARM_JOINTS, q_arm):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = v
        mujoco.mj_kinematics(model, data)
        s = model.site(C.PINCH_SITE).id
        return data.site_xpos[s].copy(), data.site_xmat[s].reshape(3, 3).copy()

    return _fk


def _reachable_targets(ik: ArmIK, n: int, seed: int, base: np.ndarray):
    """Random top-down grasp targets inside the reachable band (r from the J1 axis, z)."""
    rng = np.random.default_rng(seed)
    j1 = base[:2] + yaw_rotation(base[2])[:2, :2] @ ik.geometry.j1_xy
    out = []
    for _ in range(n):
        r = rng.uniform(0.14, 0.29)
        th = base[2] + rng.uniform(-1.5, 1.5)
        z = rng.uniform(0.02, 0.18)
        yaw = rng.uniform(-math.pi, math.pi)
        out.append((np.array([j1[0] + r * math.cos(th), j1[1] + r * math.sin(th), z]), yaw))
    return out


def test_analytic_solution_matches_model_forward_kinematics(ik: ArmIK, fk: FK) -> None:
    for p in ([0.45, 0.0, 0.15], [0.40, 0.12, 0.05], [0.30, -0.15, 0.10]):
        q = ik.analytic(np.array(p), 0.0, 0.4)
        pos, R = fk(q, np.zeros(3))
        np.testing.assert_allclose(pos, p, atol=1e-9)
        np.testing.assert_allclose(R[:, 2], [0.0, 0.0, -1.0], atol=1e-9)
        # fingers close across the part's y axis (yaw 0.4), up to the gripper's symmetry
        assert abs(abs(R[:, 1] @ np.array([-math.sin(0.4), math.cos(0.4), 0.0])) - 1.0) < 1e-9


def test_top_down_targets_reached_within_1mm_1deg(ik: ArmIK, fk: FK) -> None:
    base = np.array([0.8, -0.4, 2.2])
    for p, yaw in _reachable_targets(ik, 25, seed=1, base=base):
        q = ik.arm_q_for(p, yaw, base)
        pos, R = fk(q, base)
        assert np.linalg.norm(pos - p) < 1e-3
        approach = math.acos(min(1.0, -R[2, 2]))
        assert approach < 1.0 * DEG  # straight down
        closing = abs(R[:, 1] @ np.array([-math.sin(yaw), math.cos(yaw), 0.0]))
        assert math.acos(min(1.0, closing)) < 1.0 * DEG
        assert ik.within_limits(q)


def test_mink_converges_from_home_and_reports_stats(ik: ArmIK, fk: FK) -> None:
    base = np.zeros(3)
    ik.stats.clear()
    solved = 0
    targets = _reachable_targets(ik, 10, seed=2, base=base)
    for p, yaw in targets:
        T = tool_target(p, yaw, base)
        res = ik.solve(T, base, q_seed=HOME_ARM)  # plain mink, no analytic seed
        pos, R = fk(res.q_arm, base)
        # the reported residual is the true one
        assert res.position_error == pytest.approx(np.linalg.norm(pos - T[:3, 3]), abs=1e-9)
        assert ik.within_limits(res.q_arm)
        solved += res.success
    assert solved >= 7  # local minima from a far seed are possible, and then reported
    stats = ik.solve_stats()
    assert stats["calls"] == 10 and stats["mean_iterations"] >= 1
    print(f"mink from home: {solved}/10 solved, {stats}")


def test_pitched_approach_stays_in_joint1_plane(ik: ArmIK, fk: FK) -> None:
    base = np.array([0.0, 0.0, 0.3])
    for pitch in (0.25, -0.2):
        p = np.array([0.40 * math.cos(0.5), 0.40 * math.sin(0.5), 0.12])
        q = ik.arm_q_for(p, 0.2, base, pitch=pitch)
        pos, R = fk(q, base)
        assert np.linalg.norm(pos - p) < 1e-3
        # J1's plane: vertical, through the J1 axis, heading base_yaw - q1 (J1 turns about -z)
        heading = base[2] - q[0]
        normal = np.array([-math.sin(heading), math.cos(heading), 0.0])
        assert abs(R[:, 2] @ normal) < 1e-6  # the approach axis lies in the plane
        tilt = math.acos(min(1.0, -R[2, 2]))
        assert tilt == pytest.approx(abs(pitch), abs=1.0 * DEG)


def test_unreachable_targets_are_reported(ik: ArmIK, fk: FK) -> None:
    base = np.zeros(3)
    with pytest.raises(PlanningError, match="residual"):
        ik.arm_q_for(np.array([0.9, 0.0, 0.1]), 0.0, base)  # 0.73 m from J1: too far
    with pytest.raises(PlanningError):
        ik.arm_q_for(np.array([0.35, 0.0, 0.45]), 0.0, base)  # top-down too high for J4
    with pytest.raises(PlanningError, match="unreachable"):
        ik.analytic(np.array([0.9, 0.0, 0.1]), 0.0, 0.0)
    res = ik.solve(tool_target(np.array([0.9, 0.0, 0.1]), 0.0, base), base)
    assert not res.success and res.position_error > 0.1
    assert ik.within_limits(res.q_arm)
    pos, _ = fk(res.q_arm, base)
    np.testing.assert_allclose(pos, res.T_world_tool[:3, 3], atol=1e-9)


def test_base_placement_solve(ik: ArmIK, fk: FK) -> None:
    target = np.array([1.0, 0.5, 0.10])
    res = ik.base_and_arm_for(target, 0.3, np.array([0.55, 0.45, 0.1]))
    assert res.success
    pos, R = fk(res.q_arm, res.base_pose)
    assert np.linalg.norm(pos - target) < 1e-3 and -R[2, 2] > math.cos(1.0 * DEG)


def test_locked_base_is_not_moved(ik: ArmIK) -> None:
    base = np.array([0.2, 0.3, -0.4])
    p, yaw = _reachable_targets(ik, 1, seed=3, base=base)[0]
    res = ik.solve(tool_target(p, yaw, base), base, q_seed=HOME_ARM)
    np.testing.assert_array_equal(res.base_pose, base)


def test_giver_grasp_point_from_own_knowledge_matches_scene(ik: ArmIK, fk: FK) -> None:
    """Handoff step 2: joint readings + localized base pose -> where the grasp point is."""
    q = np.array([0.3, 0.9, 1.0, 1.1, -0.5])
    base = np.array([0.7, -0.2, 1.0])
    h = 0.5 * base[2]
    quat = (math.cos(h), 0.0, 0.0, math.sin(h))
    fix = Fix("youbot0", 1.0, 1.05, Pose((base[0], base[1], 0.1315), quat),
              Pose((0.0, 0.0, 0.0), quat))
    T = ik.grasp_point(q, base_pose_from_fix(fix))
    pos, R = fk(q, base, xml="scene.xml")  # the robot inside a scene
    np.testing.assert_allclose(T[:3, 3], pos, atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], R, atol=1e-12)
    marker = ik.arm_marker_position(q, base)
    assert np.linalg.norm(marker - pos) == pytest.approx(0.0875 - 0.042, abs=1e-9)


def test_linear_tool_move_goes_straight_down(ik: ArmIK, fk: FK) -> None:
    from youbotsim.motion.ik import LinearToolMove

    base = np.array([0.0, 0.0, -math.pi / 2])
    grasp = np.array([0.0, -0.382, 0.028])  # a cache pick: 0.215 m ahead of the J1 axis
    q_pre = ik.arm_q_for(grasp + np.array([0.0, 0.0, 0.06]), 0.0, base)
    move = LinearToolMove(ik, grasp + np.array([0.0, 0.0, 0.06]), grasp, 0.0, base, 2.0, q_pre)
    assert move.t_end > 2.0 + 0.06 / 0.05  # 6 cm at <= 5 cm/s
    worst = 0.0
    for t in np.linspace(2.0, move.t_end, 25):
        q = move.sample(t)
        pos, R = fk(q, base)
        worst = max(worst, float(np.hypot(pos[0] - grasp[0], pos[1] - grasp[1])))
        assert -R[2, 2] > math.cos(1.0 * DEG)
        assert abs(q[4] - q_pre[4]) < 0.05  # the fingers keep their orientation
    assert worst < 1e-3  # the tool stays on the vertical line
    pos, _ = fk(move.sample(move.t_end + 1.0), base)
    np.testing.assert_allclose(pos, grasp, atol=1e-3)
    with pytest.raises(PlanningError, match="leaves the reach"):
        LinearToolMove(ik, grasp, grasp + np.array([0.0, -0.3, 0.0]), 0.0, base, 0.0, q_pre)


def test_a_tool_tilted_out_of_the_arm_s_plane_is_not_reached(ik: ArmIK) -> None:
    """The five joints tilt the tool only in joint 1's plane: the analytic solution of a
    target tilted sideways comes out turned by the tilt, and ``place_plan.reach`` (what the
    start-up reach check and the placement plans use) refuses it instead of passing it on (a
    beam turned 15 deg about its y axis was 'reachable' up front and then never placed)."""
    from youbotsim.errors import PlanningError
    from youbotsim.skills.arm import station_facing
    from youbotsim.skills.place_plan import reach

    j1 = float(ik.geometry.j1_xy[0])
    p = np.array([0.6, 0.2, 0.08])
    station = station_facing(p, 0.3, 0.27, j1)
    T = tool_target(p, 1.0, station, 0.2, ik.geometry.j1_xy)
    reach(ik, T, station)  # in the plane: reached
    heading = np.array([math.cos(0.3), math.sin(0.3), 0.0])  # the arm's plane holds this and z
    for tilt in (0.05, 0.26):
        c, s = math.cos(tilt), math.sin(tilt)
        k = heading  # a turn about the heading tilts the tool sideways, out of the plane
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + s * K + (1 - c) * K @ K
        T_side = T.copy()
        T_side[:3, :3] = R @ T[:3, :3]
        with pytest.raises(PlanningError, match="tilted out of the arm's plane"):
            reach(ik, T_side, station)
