"""Tests of youbotsim.motion.trajectory: ruckig wrappers, limits, chaining, yaw unwrapping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from youbotsim.errors import ConfigError, PlanningError
from youbotsim.motion.trajectory import (
    ArmLimits,
    BaseLimits,
    plan_base_trajectory,
    plan_joint_trajectory,
    plan_segment,
    unwrap_yaw,
    wrap_angle,
)

Q_MIN = np.array([-2.95, -1.13, -2.63, -1.78, -2.92])
Q_MAX = np.array([2.95, 1.57, 2.54, 1.78, 2.92])


def _dense(traj, n: int = 400):
    ts = np.linspace(traj.t_start, traj.t_end, n)
    samples = [traj.sample(t) for t in ts]
    p = np.array([s[0] for s in samples])
    v = np.array([s[1] for s in samples])
    a = np.array([s[2] for s in samples])
    return ts, p, v, a


def test_joint_trajectory_respects_limits_and_reaches_goal() -> None:
    limits = ArmLimits(max_velocity=math.pi / 2, max_acceleration=2.0, max_jerk=10.0)
    q0 = np.array([0.0, 0.3, -0.5, 0.2, 0.0])
    goal = np.array([2.0, -0.8, 1.5, -1.0, 2.5])
    traj = plan_joint_trajectory(q0, [goal], q_min=Q_MIN, q_max=Q_MAX, limits=limits, t_start=3.0)
    ts, p, v, a = _dense(traj)
    assert np.all(np.abs(v) <= limits.max_velocity + 1e-9)
    assert np.all(np.abs(a) <= limits.max_acceleration + 1e-9)
    np.testing.assert_allclose(traj.sample(traj.t_end + 1.0)[0], goal, atol=1e-12)
    np.testing.assert_allclose(traj.sample(0.0)[0], q0, atol=1e-12)  # before start: hold
    np.testing.assert_allclose(traj.sample(traj.t_end + 1.0)[1], 0.0)
    # Time-synchronised: no joint arrives before the others (all still moving near the end).
    mid = traj.sample(traj.t_start + 0.95 * traj.duration)[1]
    assert np.all(np.abs(mid) > 0.0)
    # 2.5 rad at 90 deg/s takes at least 1.59 s
    assert traj.duration >= 2.5 / limits.max_velocity


def test_chained_segments_stop_at_each_waypoint_and_skip_zero_moves() -> None:
    q0 = np.zeros(5)
    w1 = np.array([0.5, 0.2, -0.3, 0.1, 0.0])
    w2 = np.array([-0.5, 0.4, 0.3, -0.1, 1.0])
    traj = plan_joint_trajectory(q0, [q0, w1, w1, w2], q_min=Q_MIN, q_max=Q_MAX)
    assert len(traj.segments) == 2  # zero-length moves to q0 and to w1 again are skipped
    t_mid = traj.segments[0].t_end
    p, v, _ = traj.sample(t_mid)
    np.testing.assert_allclose(p, w1, atol=1e-9)
    np.testing.assert_allclose(v, 0.0, atol=1e-9)
    assert traj.segments[1].t_start == pytest.approx(t_mid)
    # continuity everywhere
    _, pos, _, _ = _dense(traj, 2000)
    assert np.max(np.abs(np.diff(pos, axis=0))) < 0.01
    empty = plan_joint_trajectory(q0, [q0], q_min=Q_MIN, q_max=Q_MAX, t_start=1.0)
    assert empty.segments == [] and empty.duration == 0.0 and empty.done(1.0)
    np.testing.assert_allclose(empty.sample(5.0)[0], q0)


def test_out_of_range_waypoint_and_overshoot_are_errors() -> None:
    bad = np.array([0.0, 2.0, 0.0, 0.0, 0.0])  # joint 1 above 1.57
    with pytest.raises(PlanningError, match="joint 1"):
        plan_joint_trajectory(np.zeros(5), [bad], q_min=Q_MIN, q_max=Q_MAX)
    # Start fast towards the upper limit: ruckig overshoots before returning; the extrema check
    # (which the community build does not do itself) must catch it.
    with pytest.raises(PlanningError, match="above its maximum"):
        plan_joint_trajectory(
            np.array([0.0, 1.4, 0.0, 0.0, 0.0]), [np.array([0.0, 1.5, 0.0, 0.0, 0.0])],
            q_min=Q_MIN, q_max=Q_MAX, v_start=np.array([0.0, 1.5, 0.0, 0.0, 0.0]),
        )


def test_plan_segment_checks_result_and_input() -> None:
    with pytest.raises(PlanningError):
        plan_segment([0.0], [float("nan")], [1.0], [1.0], [1.0])
    seg = plan_segment([0.0, 0.0], [1.0, -2.0], [1.0, 1.0], [2.0, 2.0], [10.0, 10.0], t_start=2.0)
    assert seg.t_end == pytest.approx(2.0 + seg.duration)
    lo, hi = seg.position_extrema()
    np.testing.assert_allclose(lo, [0.0, -2.0], atol=1e-9)
    np.testing.assert_allclose(hi, [1.0, 0.0], atol=1e-9)


def test_limits_validate() -> None:
    with pytest.raises(ConfigError, match="max_velocity"):
        ArmLimits(max_velocity=0.0)
    with pytest.raises(ConfigError, match="max_linear_acceleration"):
        BaseLimits(max_linear_acceleration=-1.0)


def test_yaw_helpers() -> None:
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert unwrap_yaw(3.0, -3.0) == pytest.approx(-3.0 + 2 * math.pi)
    assert unwrap_yaw(-3.0, 3.0) == pytest.approx(3.0 - 2 * math.pi)


def test_base_trajectory_is_straight_within_limits_and_turns_short_way() -> None:
    limits = BaseLimits()
    start = (0.0, 0.0, 3.0)
    wps = [(1.0, 1.0), (2.0, 0.0, -3.0)]
    traj = plan_base_trajectory(start, wps, limits=limits, t_start=1.0)
    assert traj.n_legs == 2
    ts, p, v, a = _dense(traj, 1500)
    speed = np.hypot(v[:, 0], v[:, 1])
    assert np.max(speed) <= limits.max_linear_velocity + 1e-9
    assert np.max(speed) > 0.7  # a 1.41 m leg reaches near full speed
    assert np.max(np.abs(v[:, 2])) <= limits.max_angular_velocity + 1e-9
    assert np.max(np.hypot(a[:, 0], a[:, 1])) <= limits.max_linear_acceleration + 1e-9
    # On the first leg the base stays on the line y = x.
    first = ts <= traj.t_start + 0.5 * traj.duration
    leg1 = p[(p[:, 0] <= 1.0) & first]
    np.testing.assert_allclose(leg1[:, 0], leg1[:, 1], atol=1e-9)
    # yaw from 3.0 to -3.0 the short way: through pi, total change 2 pi - 6 = 0.283 rad
    assert traj.pose_final[2] == pytest.approx(-3.0 + 2 * math.pi)
    assert np.all(np.diff(p[:, 2]) >= -1e-12)
    np.testing.assert_allclose(traj.sample(100.0)[0][:2], [2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(traj.sample(100.0)[1], 0.0)


def test_base_rotation_only_and_zero_move() -> None:
    traj = plan_base_trajectory((1.0, 2.0, 0.0), [(1.0, 2.0, math.pi / 2)])
    assert traj.n_legs == 1
    _, p, v, _ = _dense(traj)
    np.testing.assert_allclose(p[:, :2], [[1.0, 2.0]] * len(p), atol=1e-12)
    assert traj.pose_final[2] == pytest.approx(math.pi / 2)
    assert traj.duration >= (math.pi / 2) / 1.6
    still = plan_base_trajectory((1.0, 2.0, 0.5), [(1.0, 2.0, 0.5 + 2 * math.pi)])
    assert still.n_legs == 0 and still.duration == 0.0


def test_base_positions_match_sample() -> None:
    traj = plan_base_trajectory((0.0, 0.0, 0.0), [(1.0, 0.5), (1.5, -0.5, 1.0)], t_start=2.0)
    ts = np.linspace(0.0, traj.t_end + 1.0, 57)
    expected = np.array([traj.sample(t)[0][:2] for t in ts])
    np.testing.assert_allclose(traj.positions(ts), expected, atol=1e-12)


def test_base_positions_floats_are_the_array_positions_bit_for_bit() -> None:
    """The conflict check's float positions are :meth:`positions` exactly (also with no legs)."""
    for traj in (plan_base_trajectory((0.0, 0.0, 0.0), [(1.0, 0.5), (1.5, -0.5, 1.0)], t_start=2.0),
                 plan_base_trajectory((1.0, 2.0, 0.5), [(1.0, 2.0, 0.5 + 2 * math.pi)])):
        ts = np.linspace(0.0, traj.t_end + 1.0, 57)
        assert np.array_equal(np.array(traj.positions_floats(ts.tolist())), traj.positions(ts))
