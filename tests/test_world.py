"""The world (youbotsim.physics.world): the one place that steps physics.

Checks the control-period contract, observations (own fix, the others' fixes, no ground truth),
message delivery through :meth:`World.tick`, the grip-force setting, blow-up detection, the
robot-robot contact record and the ground-truth metrics, and that a seed gives a bit-identical
run.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest

from youbotsim.blueprint import Pose
from youbotsim.errors import ConfigError, PhysicsError
from youbotsim.physics.localization import LocalizationConfig
from youbotsim.physics.options import PhysicsOptions
from youbotsim.physics.scene import TeamConfig, TeamScene, build_team_scene
from youbotsim.physics.world import RobotCommand, World, WorldConfig
from youbotsim.skills.scenario import square_blueprint


@lru_cache(maxsize=None)
def _scene(n: int = 2) -> TeamScene:
    return build_team_scene(square_blueprint(), TeamConfig(n_robots=n))


def test_control_period_must_be_a_whole_multiple_of_the_timestep() -> None:
    with pytest.raises(ConfigError, match="control_period"):
        World(_scene(), WorldConfig(control_period=0.005), seed=0)
    w = World(_scene(), WorldConfig(control_period=0.02), seed=0)
    assert w.substeps == round(0.02 / w.model.opt.timestep) and w.control_period == pytest.approx(0.02)


def test_observation_holds_own_and_other_fixes_only_after_the_latency() -> None:
    w = World(_scene(), seed=1)
    o = w.observe("youbot0")
    assert o.fix is None and not o.others  # the first capture is not delivered yet
    for _ in range(10):
        w.step()
    o = w.observe("youbot0")
    assert o.fix is not None and o.fix.robot == "youbot0"
    assert set(o.others) == {"youbot1"}
    assert o.fix.arrival <= o.t
    truth = w.truth_base_pose("youbot0")
    assert np.allclose(o.fix.base_planar[:2], truth[:2], atol=0.01)  # mm noise, not exact
    assert o.q_arm.shape == (5,) and 0.0 <= o.finger_opening <= 0.0231
    q, qd = o.q_arm.copy(), o.qd_arm.copy()
    w.step({"youbot0": RobotCommand(arm_q=(0.5,) * 5)})
    assert np.array_equal(o.q_arm, q) and np.array_equal(o.qd_arm, qd)  # copies, not views


def test_tick_delivers_messages_to_the_named_robot_after_the_latency() -> None:
    w = World(_scene(), WorldConfig(), seed=2)
    got: dict[str, list] = {"youbot0": [], "youbot1": []}

    def ctrl(name: str):
        def f(obs, inbox):
            got[name].extend(e.msg for e in inbox)
            if name == "youbot0" and obs.t == 0.0:
                w.network.send("youbot0", "youbot1", "hello", obs.t)
            return RobotCommand()
        return f

    w.tick({"youbot0": ctrl("youbot0"), "youbot1": ctrl("youbot1")})
    assert got["youbot1"] == []  # latency >= 0.02 s: not yet
    for _ in range(5):
        w.tick({"youbot0": ctrl("youbot0"), "youbot1": ctrl("youbot1")})
    assert got["youbot1"] == ["hello"] and got["youbot0"] == []


def test_body_frame_velocity_command_moves_the_base_forward() -> None:
    w = World(_scene(), seed=0)
    x0 = w.truth_base_pose("youbot0")  # faces -y
    for _ in range(50):
        w.step({"youbot0": RobotCommand(base_velocity=(0.3, 0.0, 0.0))})
    x1 = w.truth_base_pose("youbot0")
    assert x1[1] - x0[1] < -0.2 and abs(x1[0] - x0[0]) < 0.01


def test_set_grip_force_sets_the_actuator_limit_and_rejects_bad_values() -> None:
    w = World(_scene(), seed=0)
    w.set_grip_force("youbot1", 2.5)
    index = w.robot_index("youbot1")
    assert index.name == "youbot1" and index.prefix == "youbot1/"
    a = index.gripper_ctrl
    assert tuple(w.model.actuator_forcerange[a]) == (-2.5, 2.5)
    assert w.model.actuator_gainprm[a, 0] == pytest.approx(500.0)
    with pytest.raises(ConfigError, match="grip_force"):
        w.set_grip_force("youbot1", 0.0)


def test_nan_state_raises_physics_error() -> None:
    w = World(_scene(), seed=0)
    w.data.qvel[0] = math.nan
    with pytest.raises(PhysicsError):
        w.step()


def test_fatal_warning_or_non_finite_state_raises_physics_error() -> None:
    import mujoco

    w = World(_scene(), seed=0)
    w.step()
    w.check_physics()
    w.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number += 1
    with pytest.raises(PhysicsError, match="BADQACC"):
        w.check_physics()
    w = World(_scene(), seed=0)
    w.data.qpos[3] = math.inf  # not stepped: MuJoCo has not seen it
    with pytest.raises(PhysicsError, match="non-finite"):
        w.check_physics()


def test_captures_fall_on_the_substeps_a_per_substep_check_takes() -> None:
    """The world steps the physics in runs between captures; with a capture period that is
    no multiple of the control period (7 Hz) the captures still land on the substep where
    :meth:`Localization.due` first holds, and the clock is MuJoCo's."""
    cfg = WorldConfig(localization=LocalizationConfig(rate_hz=7.0))
    w = World(_scene(), cfg, seed=0)
    taken: list[float] = []
    sample = w.localization.sample_markers

    def spy(t, markers):  # type: ignore[no-untyped-def]
        taken.append(float(t))
        return sample(t, markers)

    w.localization.sample_markers = spy  # type: ignore[method-assign]
    for _ in range(60):
        w.step()
    # reference: MuJoCo's clock (time += timestep), the due test after every substep
    ts = float(w.model.opt.timestep)
    t, k, expected = 0.0, 1, []
    for _ in range(60 * w.substeps):
        t += ts
        if t >= k / 7.0 - 1e-9:
            expected.append(t)
            k += 1
    assert taken == expected and len(expected) == 8
    assert w.t == t


def test_captures_hand_over_the_marker_poses_that_sample_takes() -> None:
    """The world hands the localization its marker poses as plain numbers
    (``sample_markers``): the fixes are the ones ``sample`` makes from the sites' poses as
    :class:`MarkerTruth`, bit for bit, while the robots drive and turn."""
    import copy

    from youbotsim.physics.localization import MarkerTruth
    from youbotsim.physics.world import _site_pose

    w = World(_scene(), WorldConfig(localization=LocalizationConfig(rate_hz=25.0)), seed=3)
    ref = copy.deepcopy(w.localization)  # the same state and stream, fed the old way
    sample = w.localization.sample_markers
    captures = []

    def spy(t, markers):  # type: ignore[no-untyped-def]
        truth = {
            name: MarkerTruth(_site_pose(w.data, w.robot_index(name).base_marker_site),
                              _site_pose(w.data, w.robot_index(name).arm_marker_site))
            for name in w.robot_names
        }
        assert ref.sample(t, truth) == sample(t, markers)
        captures.append(t)

    w.localization.sample_markers = spy  # type: ignore[method-assign]
    for k in range(40):
        w.step({"youbot0": RobotCommand(base_velocity=(0.2, 0.0, 0.8)),
                "youbot1": RobotCommand(base_velocity=(0.0, -0.1, -1.5), arm_q=(0.3 * k / 40,) * 5)})
        for name in w.robot_names:
            got = list(w.localization._channels[name].pending)  # noqa: SLF001
            assert got == list(ref._channels[name].pending)  # noqa: SLF001
            assert [repr(f) for f in got] == [repr(f) for f in ref._channels[name].pending]  # noqa: SLF001
    assert len(captures) == 20


def test_robot_contacts_are_recorded_once_per_episode() -> None:
    poses = ((-0.45, 1.2, 0.0), (0.45, 1.2, math.pi))  # 0.9 m apart, facing each other
    sc = build_team_scene(square_blueprint(), TeamConfig(n_robots=2, start_poses=poses))
    w = World(sc, seed=0)
    for _ in range(120):
        w.tick({"youbot0": lambda o, i: RobotCommand(base_velocity=(0.2, 0, 0)),
                "youbot1": lambda o, i: RobotCommand(base_velocity=(0.2, 0, 0))})
    assert w.robot_collisions, "driving into each other must be seen"
    assert len(w.robot_collisions) <= 3 and w.robot_collisions[0][1:] == ("youbot0", "youbot1")


def test_placement_error_is_symmetric_under_a_half_turn() -> None:
    w = World(_scene(), seed=0)
    name = w.scene.cache.slots[0].part_name
    p = w.truth_part_pose(name)
    assert w.placement_error(name, p) == pytest.approx((0.0, 0.0), abs=1e-6)
    turned = Pose.from_yaw(p.position, math.pi)
    assert w.placement_error(name, turned)[1] < 1e-6
    assert w.placement_error(name, turned, symmetric=False)[1] == pytest.approx(math.pi, abs=1e-6)
    assert w.part_touches_floor(name) or w.part_at_rest(name)


def test_same_seed_gives_a_bit_identical_run() -> None:
    def run(seed: int) -> np.ndarray:
        w = World(_scene(), seed=seed)
        for k in range(30):
            fix = w.observe("youbot0").fix
            v = 0.0 if fix is None else 0.1 * fix.base.position[0]
            w.step({"youbot0": RobotCommand(base_velocity=(v, 0.1, 0.0))})
        return w.data.qpos.copy()

    assert np.array_equal(run(4), run(4))
    assert not np.array_equal(run(4), run(5))


def _tree(w: World, robot: str) -> int:
    return int(w.model.body_treeid[w.model.body(w.robot_index(robot).prefix + "base_footprint").id])


def test_a_robot_at_rest_sleeps_and_wakes_when_its_command_changes() -> None:
    never = TeamConfig(n_robots=2, physics=PhysicsOptions(robot_sleep=False))
    asleep, awake = World(_scene(), seed=0), World(build_team_scene(square_blueprint(), never), seed=0)
    for w in (asleep, awake):
        for _ in range(50):  # 1 s with unchanged controls
            w.step()
    assert all(asleep.data.tree_asleep[_tree(asleep, r)] >= 0 for r in asleep.robot_names)
    assert asleep.data.nv_awake < awake.data.nv_awake
    assert awake.data.tree_asleep[_tree(awake, "youbot0")] < 0  # robot_sleep off: MuJoCo's policy
    x0 = [w.truth_base_pose("youbot0") for w in (asleep, awake)]
    for w in (asleep, awake):
        w.step({"youbot0": RobotCommand(base_velocity=(0.2, 0.0, 0.0))})
        assert w.data.tree_asleep[_tree(w, "youbot0")] < 0  # woken by the new command
        for _ in range(25):
            w.step()
    moved = [np.linalg.norm(w.truth_base_pose("youbot0")[:2] - x[:2]) for w, x in zip((asleep, awake), x0)]
    assert moved[0] > 0.05 and moved[0] == pytest.approx(moved[1], abs=1e-3)
    assert asleep.data.tree_asleep[_tree(asleep, "youbot1")] >= 0  # the other robot slept on
    asleep.set_grip_force("youbot1", 5.0)  # a model change wakes the robot too
    asleep.step()
    assert asleep.data.tree_asleep[_tree(asleep, "youbot1")] < 0
