"""The team scene builder (youbotsim.physics.scene): structure, layout, and physics of resting parts."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np
import pytest

from conftest import blueprint_file
from youbotsim import constants as C
from youbotsim.blueprint import Blueprint, Part, PartType, Pose, load_blueprint
from youbotsim.errors import ConfigError
from youbotsim.physics.arena import CONTACT_BIT_FLOOR, arena_spec
from youbotsim.physics.scene import (
    CACHE_PICK_REACH,
    FINGER_SQUEEZE,
    PhysicsOptions,
    TeamConfig,
    TeamScene,
    build_team_scene,
    default_start_poses,
)

BLUEPRINTS = ("square", "tower", "stairs")


@lru_cache(maxsize=None)
def blueprint(name: str) -> Blueprint:
    return load_blueprint(blueprint_file(name))


@lru_cache(maxsize=None)
def scene(name: str, n_robots: int = 1, sleep: bool = True, robot_sleep: bool = True) -> TeamScene:
    cfg = TeamConfig(n_robots=n_robots, physics=PhysicsOptions(sleep=sleep, robot_sleep=robot_sleep))
    return build_team_scene(blueprint(name), cfg)


def _id(m: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(m, obj, name)
    assert i >= 0, name
    return i


# --- configuration --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs",
    [
        dict(n_robots=0),
        dict(n_robots=True),
        dict(n_robots=2.0),
        dict(n_robots=2, start_poses=((0.0, 1.0, 0.0),)),
        dict(n_robots=1, start_poses=((0.0, float("nan"), 0.0),)),
        dict(n_robots=1, start_poses=((0.0, 1.0),)),
        dict(robot_spacing=0.0),
        dict(cache_center=(0.0,)),
        dict(cache_slots={"beam": -1}),
        dict(grip_width=0.01),
        dict(grip_force=0.0),
        dict(grip_force=float("inf")),
        dict(physics="fast"),
    ],
)
def test_team_config_rejects_bad_values(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        TeamConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(timestep=0.0),
        dict(timestep=0.02),
        dict(cone="round"),
        dict(cone="pyramidal", impratio=10.0),
        dict(impratio=0.5),
        dict(noslip_iterations=-1),
        dict(iterations=0),
        dict(integrator="verlet"),
        dict(solref_timeconst=0.003),
        dict(sleep_tolerance=0.0),
        dict(robot_sleep="yes"),
        dict(robot_sleep_after=0.0),
    ],
)
def test_physics_options_reject_bad_values(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        PhysicsOptions(**kwargs)


@pytest.mark.parametrize("timestep", [0.002, 0.004, 0.005])
def test_robot_time_constants_are_at_least_two_timesteps(timestep: float) -> None:
    m = build_team_scene(blueprint("square"), TeamConfig(n_robots=1, physics=PhysicsOptions(timestep=timestep))).model
    pads = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "youbot0/" + g) for g in C.FINGER_PAD_GEOMS]
    assert all(m.geom_solref[g][0] == pytest.approx(max(0.004, 2 * timestep)) for g in pads)
    assert m.eq_solref[0][0] == pytest.approx(max(0.004, 2 * timestep))  # the finger coupling
    robot = m.body_treeid[m.body("youbot0/" + C.ROBOT_ROOT_BODY).id]
    assert all(m.geom_solref[g][0] >= 2 * timestep for g in range(m.ngeom)
               if m.body_treeid[m.geom_bodyid[g]] == robot and m.geom_solref[g][0] > 0)


def test_physics_options_reach_the_model() -> None:
    m = scene("square").model
    p = PhysicsOptions()
    assert m.opt.timestep == p.timestep
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.opt.impratio == p.impratio
    assert m.opt.noslip_iterations == p.noslip_iterations
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP
    assert not scene("square", sleep=False).model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP


def test_arena_alone() -> None:
    m = arena_spec(PhysicsOptions(), 5.0).compile()
    floor = m.geom(C.FLOOR_GEOM)
    assert floor.type == mujoco.mjtGeom.mjGEOM_PLANE and list(floor.size[:2]) == [5.0, 5.0]
    assert (floor.contype, floor.conaffinity) == (CONTACT_BIT_FLOOR, CONTACT_BIT_FLOOR)
    assert m.nlight == 1 and m.light_type[0] == mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    assert (m.vis.global_.offwidth, m.vis.global_.offheight) == (1920, 1080)  # 1080p video
    assert m.ntex == 2 and m.nmat == 4 and m.nbody == 1
    assert m.opt.impratio == PhysicsOptions().impratio


# --- structure ------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 4, 5])
def test_scene_structure(n: int) -> None:
    sc = build_team_scene(blueprint("tower"), TeamConfig(n_robots=n))
    m = sc.model
    assert m.nkey == 1 and sc.home_key == 0
    assert sc.robot_prefixes == tuple(C.robot_prefix(i) for i in range(n))
    for prefix in sc.robot_prefixes:
        _id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + C.ROBOT_ROOT_BODY)
        _id(m, mujoco.mjtObj.mjOBJ_SITE, prefix + C.PINCH_SITE)
        for a in (*C.BASE_ACTUATORS, *C.ARM_ACTUATORS, C.GRIPPER_ACTUATOR):
            _id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + a)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, C.robot_prefix(n) + C.ROBOT_ROOT_BODY) < 0
    _id(m, mujoco.mjtObj.mjOBJ_CAMERA, C.OVERVIEW_CAMERA)
    _id(m, mujoco.mjtObj.mjOBJ_GEOM, C.FLOOR_GEOM)
    _id(m, mujoco.mjtObj.mjOBJ_SITE, C.CACHE_SITE)
    site = _id(m, mujoco.mjtObj.mjOBJ_SITE, C.BUILD_AREA_SITE)
    d = sc.make_data()
    np.testing.assert_allclose(d.site_xpos[site][:2], 0.0)  # build area = blueprint origin
    # one part per cache slot, each with a grasp site
    assert len(sc.part_names) == max(sc.blueprint.part_types["beam"].supply, 12)
    for name in sc.part_names:
        _id(m, mujoco.mjtObj.mjOBJ_SITE, name + C.GRASP_SITE)


def test_home_keyframe_puts_robots_and_parts_in_place(models_dir: Path) -> None:
    sc = build_team_scene(blueprint("tower"), TeamConfig(n_robots=4, physics=PhysicsOptions(sleep=False)))
    m, d = sc.model, sc.make_data()
    for prefix, (x, y, yaw) in zip(sc.robot_prefixes, sc.start_poses):
        q = [d.qpos[m.jnt_qposadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, prefix + j)]] for j in C.BASE_JOINTS]
        np.testing.assert_allclose(q, [x, y, yaw])  # base joints = world pose
        base = _id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + C.BASE_BODY)
        np.testing.assert_allclose(d.xpos[base][:2], [x, y], atol=1e-9)
        home = mujoco.MjModel.from_xml_path(str(models_dir / "youbot" / "scene.xml"))
        for j in C.ARM_JOINTS:
            jid_home = _id(home, mujoco.mjtObj.mjOBJ_JOINT, j)
            want = home.key_qpos[0, home.jnt_qposadr[jid_home]]
            assert d.qpos[m.jnt_qposadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, prefix + j)]] == pytest.approx(want)
            assert d.ctrl[_id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + j)] == pytest.approx(want)
    for slot in sc.cache.slots:
        np.testing.assert_allclose(d.xpos[sc.part_body(slot.part_name)], slot.T_world_part.position, atol=1e-12)
        gs = _id(m, mujoco.mjtObj.mjOBJ_SITE, slot.part_name + C.GRASP_SITE)
        np.testing.assert_allclose(d.site_xpos[gs], slot.p_world_grasp, atol=1e-12)
    # nothing touches at home but parts on the floor
    floor = _id(m, mujoco.mjtObj.mjOBJ_GEOM, C.FLOOR_GEOM)
    part_bodies = {sc.part_body(n) for n in sc.part_names}
    for c in d.contact[: d.ncon]:
        assert floor in (c.geom[0], c.geom[1])
        other = c.geom[1] if c.geom[0] == floor else c.geom[0]
        assert m.geom_bodyid[other] in part_bodies


def test_robot_bases_never_touch_the_floor() -> None:
    m = scene("square", 2).model
    floor = _id(m, mujoco.mjtObj.mjOBJ_GEOM, C.FLOOR_GEOM)
    for prefix in (C.robot_prefix(0), C.robot_prefix(1)):
        base = _id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + C.BASE_BODY)
        for g in range(m.ngeom):
            if m.geom_bodyid[g] == base:
                assert not (m.geom_contype[g] & m.geom_conaffinity[floor])
                assert not (m.geom_conaffinity[g] & m.geom_contype[floor])


def test_grip_width_sets_the_finger_mounts() -> None:
    for name, width in (("tower", 0.024), ("stairs", 0.04)):
        sc = scene(name)
        assert sc.grip_width == pytest.approx(width)
        m, d = sc.model, sc.make_data()
        for j in C.FINGER_JOINTS:  # close the fingers to joint 0 and measure the pad gap
            d.qpos[m.jnt_qposadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, C.robot_prefix(0) + j)]] = 0.0
        mujoco.mj_forward(m, d)
        pads = [_id(m, mujoco.mjtObj.mjOBJ_GEOM, C.robot_prefix(0) + g) for g in C.FINGER_PAD_GEOMS]
        centre_gap = np.linalg.norm(d.geom_xpos[pads[0]] - d.geom_xpos[pads[1]])
        face_gap = centre_gap - 2.0 * m.geom_size[pads[0]][1]
        assert face_gap == pytest.approx(width - FINGER_SQUEEZE, abs=1e-9)
    mixed = Blueprint(
        "mixed",
        "<test>",
        {
            "beam": PartType("beam", "beam.xml", (0.32, 0.07, 0.04), 30.0, 1, 0.024),
            "red_cube": PartType("red_cube", "cube_red.xml", (0.04, 0.04, 0.04), 20.0, 1, 0.04),
        },
        (Part("b", "beam", Pose((0.0, 0.0, 0.02))),),
    )
    with pytest.raises(ConfigError, match="grip_width"):
        build_team_scene(mixed, TeamConfig(n_robots=1))
    assert build_team_scene(mixed, TeamConfig(n_robots=1, grip_width=0.03)).grip_width == 0.03


def test_grip_force_reaches_the_gripper_actuators() -> None:
    sc = build_team_scene(blueprint("square"), TeamConfig(n_robots=2, grip_force=2.5))
    for prefix in sc.robot_prefixes:
        a = _id(sc.model, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + C.GRIPPER_ACTUATOR)
        np.testing.assert_allclose(sc.model.actuator_forcerange[a], [-2.5, 2.5])


def test_missing_part_model_is_a_config_error() -> None:
    bp = Blueprint(
        "ghost",
        "<test>",
        {"ghost": PartType("ghost", "ghost.xml", (0.1, 0.1, 0.1), 1.0, 1, 0.024)},
        (Part("g", "ghost", Pose((0.0, 0.0, 0.05))),),
    )
    with pytest.raises(ConfigError, match="ghost.xml"):
        build_team_scene(bp, TeamConfig(n_robots=1))


# --- layout ---------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 4, 7, 13])
def test_default_start_poses_do_not_overlap(n: int) -> None:
    sc = build_team_scene(blueprint("square"), TeamConfig(n_robots=n))
    r = sc.robot_geometry.radius
    pts = np.array([p[:2] for p in sc.start_poses])
    for i in range(n):
        for j in range(i):
            assert np.linalg.norm(pts[i] - pts[j]) > 2 * r
    # and the bodies really do not touch at home
    d = sc.make_data()
    robot_bodies = {b for b in range(sc.model.nbody) if (mujoco.mj_id2name(sc.model, mujoco.mjtObj.mjOBJ_BODY, b) or "").startswith("youbot")}
    for c in d.contact[: d.ncon]:
        b0, b1 = (sc.model.geom_bodyid[g] for g in c.geom)
        assert not (b0 in robot_bodies and b1 in robot_bodies)


def test_bad_start_poses_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="overlap"):
        build_team_scene(blueprint("square"), TeamConfig(n_robots=2, start_poses=((0.0, 1.0, 0.0), (0.3, 1.0, 0.0))))
    with pytest.raises(ConfigError, match="build area"):
        build_team_scene(blueprint("square"), TeamConfig(n_robots=1, start_poses=((0.2, 0.2, 0.0),)))
    with pytest.raises(ConfigError, match="cache"):
        build_team_scene(blueprint("square"), TeamConfig(n_robots=1, start_poses=((0.0, -1.5, 0.0),)))
    assert len(default_start_poses(3, 0.8, 1.0)) == 3


def test_cache_capacity() -> None:
    tower, stairs = scene("tower"), scene("stairs")
    assert tower.cache.capacity("beam") >= 12
    assert stairs.cache.capacity("blue_cube") + stairs.cache.capacity("red_cube") >= 6
    # max(supply, count), or more on request; supply marks the initial stock
    sq = scene("square")
    assert sq.cache.capacity("beam") == 4
    bp = replace(
        blueprint("square"),
        part_types={"beam": replace(blueprint("square").part_types["beam"], supply=2)},
    )
    sc = build_team_scene(bp, TeamConfig(n_robots=1, cache_slots={"beam": 6}))
    slots = sc.cache.of_type("beam")
    assert len(slots) == 6 and [s.initially_supplied for s in slots] == [True, True, False, False, False, False]
    assert sc.cache.slot_of("beam_05/") is slots[5]
    with pytest.raises(ConfigError, match="not in blueprint"):
        build_team_scene(bp, TeamConfig(n_robots=1, cache_slots={"cube": 1}))


def _arm_numbers(m: mujoco.MjModel, d: mujoco.MjData, prefix: str) -> dict[str, float]:
    """Link lengths of the planar chain J2-J3-J4 and J4 -> pinch site [m], at any pose."""
    a = {j: d.xanchor[_id(m, mujoco.mjtObj.mjOBJ_JOINT, prefix + j)].copy() for j in C.ARM_JOINTS}
    pinch = d.site_xpos[_id(m, mujoco.mjtObj.mjOBJ_SITE, prefix + C.PINCH_SITE)]
    return dict(
        a2=float(np.linalg.norm(a["arm_joint_3"] - a["arm_joint_2"])),
        a3=float(np.linalg.norm(a["arm_joint_4"] - a["arm_joint_3"])),
        tool=float(np.linalg.norm(pinch - a["arm_joint_4"])),
    )


@pytest.mark.parametrize("name", ["tower", "stairs"])
def test_top_down_pick_pose_at_each_station_is_clear(name: str) -> None:
    """At every station, the arm IK puts the open gripper around the part, pointing down,
    fingers closing across the part's y, without touching anything; 0.1 m higher too."""
    from youbotsim.physics import robot as youbot

    sc = build_team_scene(blueprint(name), TeamConfig(n_robots=1, physics=PhysicsOptions(sleep=False)))
    m, d = sc.model, sc.make_data()
    prefix = C.robot_prefix(0)
    qadr = lambda j: m.jnt_qposadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, prefix + j)]  # noqa: E731
    pinch = _id(m, mujoco.mjtObj.mjOBJ_SITE, prefix + C.PINCH_SITE)
    robot_bodies = {b for b in range(m.nbody) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "").startswith(prefix)}
    for slot in sc.cache.slots:
        for lift in (0.0, 0.1):
            q = youbot.arm_ik_planar(CACHE_PICK_REACH, slot.p_world_grasp[2] + lift, math.pi, q5=math.pi / 2)
            for j, v in zip(C.BASE_JOINTS, slot.station):
                d.qpos[qadr(j)] = v
            for j, v in zip(C.ARM_JOINTS, q):
                d.qpos[qadr(j)] = v
            mujoco.mj_forward(m, d)
            np.testing.assert_allclose(d.site_xpos[pinch], np.add(slot.p_world_grasp, (0, 0, lift)), atol=2e-3)
            for c in d.contact[: d.ncon]:
                b = {m.geom_bodyid[g] for g in c.geom}
                assert not (b & robot_bodies), f"pick pose for {slot.part_name} touches something (lift {lift})"


@pytest.mark.parametrize("name", ["tower", "stairs"])
def test_cache_slots_are_reachable_top_down_from_their_stations(name: str) -> None:
    sc = build_team_scene(blueprint(name), TeamConfig(n_robots=1, physics=PhysicsOptions(sleep=False)))
    m, d = sc.model, sc.make_data()
    prefix = C.robot_prefix(0)
    adr = [m.jnt_qposadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, prefix + j)] for j in C.BASE_JOINTS]
    robot_bodies = {b for b in range(m.nbody) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "").startswith(prefix)}
    for slot in sc.cache.slots:
        d.qpos[adr] = slot.station
        mujoco.mj_forward(m, d)
        # the robot at its station touches no part
        for c in d.contact[: d.ncon]:
            b = {m.geom_bodyid[g] for g in c.geom}
            assert not (b & robot_bodies), f"robot at the station of {slot.part_name} touches something"
        nums = _arm_numbers(m, d, prefix)
        j1 = d.xanchor[_id(m, mujoco.mjtObj.mjOBJ_JOINT, prefix + C.ARM_JOINTS[0])]
        j2 = d.xanchor[_id(m, mujoco.mjtObj.mjOBJ_JOINT, prefix + C.ARM_JOINTS[1])]
        grasp = np.array(slot.p_world_grasp)
        heading = np.array([math.cos(slot.station[2]), math.sin(slot.station[2])])
        ahead = grasp[:2] - j1[:2]
        assert ahead @ heading == pytest.approx(CACHE_PICK_REACH, abs=1e-9)
        assert abs(heading[0] * ahead[1] - heading[1] * ahead[0]) < 1e-9  # on the arm's plane
        # top-down: the wrist (joint 4) straight above the grasp site, J1 turned to face it
        wrist = grasp + np.array([0.0, 0.0, nums["tool"]])
        r = np.linalg.norm(wrist[:2] - j1[:2]) - np.linalg.norm(j2[:2] - j1[:2])
        reach = math.hypot(r, wrist[2] - j2[2])
        assert reach < nums["a2"] + nums["a3"] - 0.05, "no comfortable elbow bend left"
        assert reach > abs(nums["a2"] - nums["a3"]) + 0.05


# --- physics --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", BLUEPRINTS)
@pytest.mark.parametrize("n", [1, 2, 4])
def test_scene_runs_under_random_controls(name: str, n: int) -> None:
    sc = scene(name, n)
    m, d = sc.model, sc.make_data()
    rng = np.random.default_rng(1234 + n)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    hold = int(round(0.2 / m.opt.timestep))
    for i in range(int(round(2.0 / m.opt.timestep))):
        if i % hold == 0:
            d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert not np.any(d.warning.number), dict(zip(mujoco.mjtWarning.__members__, d.warning.number))


def _drift(sc: TeamScene, names: list[str], seconds: float, placed: bool) -> tuple[float, mujoco.MjData]:
    m, d = sc.model, sc.make_data()
    if placed:
        sc.place_blueprint(d)
    bodies = [sc.part_body(n) for n in names]
    start = d.xpos[bodies].copy()
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
    assert not np.any(d.warning.number)
    return float(np.max(np.linalg.norm(d.xpos[bodies] - start, axis=1))), d


@pytest.mark.parametrize("name", ["tower", "stairs"])
def test_structures_stand_at_their_blueprint_poses(name: str) -> None:
    # honest physics: sleeping off, parts at their blueprint poses by initial qpos only
    sc = scene(name, 1, sleep=False)
    names = list(sc.place_blueprint(sc.make_data()).values())
    drift, _ = _drift(sc, names, 10.0, placed=True)
    assert drift < 1e-3, f"{name}: a part moved {drift * 1e3:.2f} mm in 10 s"


@pytest.mark.parametrize("name", ["tower", "stairs"])
def test_structures_fall_asleep(name: str) -> None:
    sc = scene(name, 1, sleep=True)
    names = list(sc.place_blueprint(sc.make_data()).values())
    drift, d = _drift(sc, names, 2.0, placed=True)
    assert drift < 1e-3
    trees = {sc.model.body_treeid[sc.part_body(n)] for n in names}
    assert all(d.tree_asleep[t] >= 0 for t in trees), "resting parts should be asleep"


@pytest.mark.parametrize("name", ["tower", "stairs"])
def test_cache_holds_its_parts_at_rest(name: str) -> None:
    sc = scene(name, 1, sleep=False)
    drift, _ = _drift(sc, list(sc.part_names), 3.0, placed=False)
    assert drift < 1e-3, f"a part left its slot by {drift * 1e3:.2f} mm"
    # with sleeping the cache starts asleep and stays put
    sc = scene(name, 1, sleep=True)
    d = sc.make_data()
    trees = [sc.model.body_treeid[sc.part_body(n)] for n in sc.part_names]
    assert all(d.tree_asleep[t] >= 0 for t in trees)
    drift, _ = _drift(sc, list(sc.part_names), 1.0, placed=False)
    assert drift < 1e-3


@pytest.mark.parametrize("name, part", [("tower", "beam_00/"), ("tower", "beam_03/"), ("stairs", "red_cube_01/")])
def test_a_part_can_be_picked_from_its_slot_by_friction(name: str, part: str) -> None:
    """Robot at the slot's station, open gripper above the part, down, close, lift 0.1 m: the
    part comes up in the fingers (friction only) and its neighbours stay in their slots."""
    from youbotsim.physics import robot as youbot

    # parts may sleep; the robot may not: this test steps MjData itself, without the World,
    # which is what wakes a sleeping robot when its controls change
    sc = scene(name, 1, sleep=True, robot_sleep=False)
    m, d = sc.model, sc.make_data()
    ix = youbot.RobotIndex(m, C.robot_prefix(0))
    slot = sc.cache.slot_of(part)
    z = slot.p_world_grasp[2]
    q_above, q_grasp, q_lift = (
        youbot.arm_ik_planar(CACHE_PICK_REACH, z + dz, math.pi, q5=math.pi / 2) for dz in (0.06, 0.0, 0.1)
    )
    d.qpos[ix.base_qpos] = slot.station  # initial condition: the robot at its station
    d.qpos[ix.arm_qpos] = q_above
    d.ctrl[ix.arm_ctrl] = q_above
    mujoco.mj_forward(m, d)
    others = [sc.part_body(n) for n in sc.part_names if n != part]
    start_others = d.xpos[others].copy()
    body = sc.part_body(part)
    z0 = d.xpos[body][2]
    dt = m.opt.timestep

    def move(q_from: np.ndarray, q_to: np.ndarray, seconds: float, gripper: float) -> None:
        """Smoothstep in joint space, servo velocity feed-forward, then hold (20 %)."""
        n, T = int(round(seconds / dt)), 0.8 * seconds
        for i in range(n):
            t = min((i + 1) * dt, T) / T
            s, ds = t * t * (3 - 2 * t), (6 * t - 6 * t * t) / T if (i + 1) * dt < T else 0.0
            q = q_from + s * (q_to - q_from)
            d.ctrl[ix.arm_ctrl] = youbot.arm_ctrl_from_reference(ix, q, ds * (q_to - q_from))
            d.ctrl[ix.gripper_ctrl] = gripper
            mujoco.mj_step(m, d)

    move(q_above, q_above, 0.3, youbot.GRIPPER_OPEN_CTRL)
    move(q_above, q_grasp, 1.0, youbot.GRIPPER_OPEN_CTRL)
    move(q_grasp, q_grasp, 0.6, youbot.GRIPPER_CLOSED_CTRL)
    move(q_grasp, q_lift, 1.2, youbot.GRIPPER_CLOSED_CTRL)
    assert not np.any(d.warning.number)
    assert d.xpos[body][2] - z0 == pytest.approx(0.1, abs=0.005), "the part did not come up"
    grasp = d.site_xpos[_id(m, mujoco.mjtObj.mjOBJ_SITE, part + C.GRASP_SITE)]
    assert np.linalg.norm(d.site_xpos[ix.pinch_site] - grasp) < 4e-3
    assert np.max(np.linalg.norm(d.xpos[others] - start_others, axis=1)) < 1e-3


def test_same_controls_give_bit_identical_states() -> None:
    sc = scene("stairs", 2)
    finals = []
    for _ in range(2):
        m, d = sc.model, sc.make_data()
        rng = np.random.default_rng(7)
        for i in range(300):
            if i % 50 == 0:
                d.ctrl[:] = rng.uniform(m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
            mujoco.mj_step(m, d)
        finals.append(d.qpos.copy())
    assert np.array_equal(finals[0], finals[1])


def test_cache_too_close_to_the_structure_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="from build area 0"):
        build_team_scene(blueprint("tower"), TeamConfig(n_robots=1, cache_center=(0.0, -0.6)))
    assert build_team_scene(blueprint("tower"), TeamConfig(n_robots=1, cache_center=(0.0, -1.2))).cache
