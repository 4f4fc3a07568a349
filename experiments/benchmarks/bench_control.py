"""Cost of one control step per robot (IK + trajectory sampling + navigation controller), as a
ratio to one physics step of the team scene, on one core.

Two parts:

1. **Closed loop on the physics** (``drive``): the tower scene with ``--robots`` youBots in
   :class:`youbotsim.physics.world.World`. Robot 0 fetches from the cache as a skill would:
   plan a path from its start pose to the station of cache slot 0 on the trials' map
   (:func:`team_map`), drive there with the :class:`Navigator` (commands through
   ``step_body``) while moving the arm along a ruckig joint trajectory to a pre-grasp pose
   6 cm above the slot's grasp site, and once the precision controller reports arrival, lower
   the tool straight down onto the grasp site (:class:`LinearToolMove`: IK at every control
   step) from the latest base fix. Every control step of robot 0 is timed (navigator step +
   trajectory sample + IK when one is due), as is every physics step. The other robots hold
   still. The true tool-point error at the grasp (ground truth, for the report only) shows
   what the fine positioning achieves with noisy, delayed fixes.
2. **Micro-benchmarks**: median cost of each piece alone (IK with and without the analytic
   seed, joint / base trajectory planning and sampling, navigator and precision-controller
   steps, A* planning on the same map), repeated ``--repeats`` times.

All times are CPU time of the benchmark thread (``time.thread_time``), pinned to one core,
so other load on the machine inflates them less than wall time would. Raw records go to
``out/bench/control.json`` first, then a Markdown table is printed.

    .venv/bin/python experiments/benchmarks/bench_control.py [--robots 2] [--repeats 200]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from youbotsim import assets
from youbotsim.blueprint import Blueprint, Pose, load_blueprint
from youbotsim.executor.executor import team_cost_map
from youbotsim.motion.ik import HOME_ARM, ArmIK, LinearToolMove, base_pose_from_fix, tool_target
from youbotsim.motion.navigation import (
    ControlStatus,
    CostMap,
    NavGoal,
    Navigator,
    NavObservation,
    PrecisionController,
    obstacles_from_fixes,
    plan_path,
)
from youbotsim.motion.trajectory import plan_base_trajectory, plan_joint_trajectory
from youbotsim.physics.localization import Fix, LocalizationConfig
from youbotsim.physics.scene import TeamConfig, TeamScene, build_team_scene
from youbotsim.physics.world import RobotCommand, World, WorldConfig

#: CPU time of this thread [s]: other processes on the shared cores do not inflate it
_clock = time.thread_time


def _median_us(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t0 = _clock()
        fn()
        ts.append(_clock() - t0)
    return 1e6 * statistics.median(ts)


def team_map(scene: TeamScene, blueprint: Blueprint) -> CostMap:
    """The map the trials navigate on (:func:`youbotsim.executor.executor.team_cost_map`)."""
    return team_cost_map(scene, blueprint)


def drive(n_robots: int, t_max: float, seed: int) -> dict:
    """Closed loop: robot 0 drives to a cache station and reaches down to the grasp site."""
    bp = load_blueprint(assets.blueprint_path("tower"))
    scene = build_team_scene(bp, TeamConfig(n_robots=n_robots))
    world = World(scene, WorldConfig(localization=LocalizationConfig()), seed=seed)
    names = world.robot_names
    me = names[0]
    ik = ArmIK()
    slot = scene.cache.of_type("beam")[0]
    station = np.array(slot.station)
    grasp = np.array(slot.p_world_grasp)
    part_yaw = slot.T_world_part.yaw if hasattr(slot.T_world_part, "yaw") else 0.0
    q_pre = ik.arm_q_for(grasp + np.array([0.0, 0.0, 0.06]), part_yaw, station)
    arm_target = ik.arm_marker_position(q_pre, station)[:2]
    cm = team_map(scene, bp)
    nav = Navigator(cm, NavGoal(tuple(station), tuple(arm_target)), name=me)
    obs0 = world.observe(me)
    arm_traj = plan_joint_trajectory(obs0.q_arm, [q_pre], q_min=ik.q_min, q_max=ik.q_max,
                                     t_start=world.t)
    phase = "drive"
    lower_traj = None
    t_ctrl, t_phys, tags = [], [], []
    t_arrive = None
    substeps = world.substeps
    while world.t < t_max:
        obs = world.observe(me)
        t0 = _clock()
        fixes = world.localization.latest_all(world.t)
        others = obstacles_from_fixes([f for n, f in fixes.items() if n != me])
        v_body = nav.step_body(NavObservation(obs.t, obs.fix, others))
        if phase == "drive":
            q_cmd = arm_traj.sample(obs.t)[0]
            if nav.status == ControlStatus.ARRIVED:
                phase = "lower"
                t_arrive = obs.t
                base = base_pose_from_fix(obs.fix)
                # straight down from where the tool is (per the robot's own knowledge)
                p_now = ik.tool_pose(obs.q_arm, base)[:3, 3]
                lower_traj = LinearToolMove(ik, p_now, grasp, part_yaw, base, obs.t, obs.q_arm)
            elif nav.status == ControlStatus.FAILED:
                raise RuntimeError(f"navigation failed: {nav.failure}")
        else:
            assert lower_traj is not None
            q_cmd = lower_traj.sample(obs.t)
        t_ctrl.append(_clock() - t0)
        tags.append("plan" if len(tags) == 0 else "lower" if phase == "lower" else
                    nav.status.value)
        cmd = RobotCommand(base_velocity=tuple(float(v) for v in v_body),
                           arm_q=tuple(float(q) for q in q_cmd))
        t1 = _clock()
        world.step({me: cmd})
        t_phys.append((_clock() - t1) / substeps)
        if phase == "lower" and lower_traj is not None and world.t > lower_traj.t_end + 0.5:
            break
    pinch = np.array(world.truth_pinch(me).position)
    err = pinch - grasp
    truth_base = world.truth_base_pose(me)
    by_phase = {}
    for tag in sorted(set(tags)):
        xs = [x for x, g in zip(t_ctrl, tags) if g == tag]
        by_phase[tag] = dict(n=len(xs), median_us=1e6 * statistics.median(xs),
                             mean_us=1e6 * statistics.fmean(xs), max_us=1e6 * max(xs))
    return dict(
        robots=n_robots,
        by_phase=by_phase,
        arrived=t_arrive is not None,
        t_arrive=t_arrive,
        path_waypoints=len(nav.path.waypoints) if nav.path else 0,
        path_length=nav.path.length if nav.path else 0.0,
        plans=nav.n_plans,
        grasp_error_xy_mm=1000 * float(np.hypot(err[0], err[1])),
        grasp_error_z_mm=1000 * float(err[2]),
        base_error_mm=1000 * float(np.hypot(*(truth_base[:2] - station[:2]))),
        control_us_median=1e6 * statistics.median(t_ctrl),
        control_us_mean=1e6 * statistics.fmean(t_ctrl),
        control_us_max=1e6 * max(t_ctrl),
        control_over_physics_mean=statistics.fmean(t_ctrl) / (substeps * statistics.fmean(t_phys)),
        physics_step_us_median=1e6 * statistics.median(t_phys),
        substeps=substeps,
        control_steps=len(t_ctrl),
    )


def micro(repeats: int) -> dict:
    ik = ArmIK()
    base = np.array([0.3, -0.2, 0.7])
    p = np.array([0.3 + 0.4 * math.cos(0.9), -0.2 + 0.4 * math.sin(0.9), 0.08])
    T = tool_target(p, 0.4, base)
    q_exact = ik.solve(T, base).q_arm
    q_near = q_exact + 0.03
    c, s_ = math.cos(base[2]), math.sin(base[2])
    d = p[:2] - base[:2]
    p_base = np.array([c * d[0] + s_ * d[1], -s_ * d[0] + c * d[1], p[2]])
    jt = plan_joint_trajectory(HOME_ARM, [q_exact], q_min=ik.q_min, q_max=ik.q_max)
    bt = plan_base_trajectory((0.0, 0.0, 0.0), [(1.0, 1.0), (2.0, 0.5, 1.0)])
    bp = load_blueprint(assets.blueprint_path("tower"))
    scene = build_team_scene(bp, TeamConfig(n_robots=4))
    cm = team_map(scene, bp)
    start = scene.start_poses[1][:2]  # north of the build area
    station = scene.cache.of_type("beam")[0].station  # south of it

    def fix_at(t: float) -> Fix:
        """A fix as the 10 Hz tracker delivers it: captured at the last 0.1 s tick, 50 ms old."""
        stamp = math.floor((t - 0.05) / 0.1) * 0.1
        x, y = start
        return Fix("r0", stamp, stamp + 0.05, Pose((x, y, 0.1)), Pose((x + 0.45, y, 0.3)))

    pc = PrecisionController((start[0] + 0.46, start[1] + 0.01), 0.0, 0.0)
    nav = Navigator(cm, NavGoal(tuple(station)))
    nav.step(NavObservation(0.2, fix_at(0.2)))  # plans
    k = [10]

    def nav_step():
        k[0] += 1
        t = 0.02 * k[0]
        nav.step(NavObservation(t, fix_at(t)))

    def pc_step():
        k[0] += 1
        t = 0.02 * k[0]
        pc.step(t, fix_at(t))

    rec = {
        "ik_solve_analytic_seed_us": _median_us(lambda: ik.solve(T, base), repeats),
        "ik_solve_near_seed_us": _median_us(lambda: ik.solve(T, base, q_seed=q_near), repeats),
        "ik_solve_home_seed_us": _median_us(lambda: ik.solve(T, base, q_seed=HOME_ARM), repeats),
        "ik_arm_q_for_us": _median_us(lambda: ik.arm_q_for(p, 0.4, base), repeats),
        "ik_analytic_us": _median_us(lambda: ik.analytic(p_base, 0.0, 0.4 - base[2]), repeats),
        "fk_tool_pose_us": _median_us(lambda: ik.tool_pose(q_exact, base), repeats),
        "joint_traj_plan_us": _median_us(
            lambda: plan_joint_trajectory(HOME_ARM, [q_exact], q_min=ik.q_min, q_max=ik.q_max),
            repeats),
        "joint_traj_sample_us": _median_us(lambda: jt.sample(0.7), repeats),
        "base_traj_plan_us": _median_us(
            lambda: plan_base_trajectory((0.0, 0.0, 0.0), [(1.0, 1.0), (2.0, 0.5, 1.0)]), repeats),
        "base_traj_sample_us": _median_us(lambda: bt.sample(1.3), repeats),
        "navigator_track_step_us": _median_us(nav_step, repeats),
        "precision_step_us": _median_us(pc_step, repeats),
        "astar_plan_team_map_us": _median_us(
            lambda: plan_path(cm, start, station[:2]), max(5, repeats // 20)),
    }
    ik.stats.clear()
    for _ in range(50):
        ik.solve(T, base, q_seed=HOME_ARM)
    rec["ik_home_seed_iterations_mean"] = ik.solve_stats()["mean_iterations"]
    return rec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[2, 4])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--t-max", type=float, default=40.0, help="simulated seconds at most")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="out/bench/control.json")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    runs = [drive(n, args.t_max, args.seed) for n in args.robots]
    mic = micro(args.repeats)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = dict(mujoco=mujoco.__version__, machine=platform.machine(),
                python=platform.python_version())
    out.write_text(json.dumps(dict(meta=meta, drive=runs, micro=mic), indent=1))
    print("| robots | control step / robot [us] (median, max) | mj_step [us] | ratio (median) "
          "| ratio per control period | arrived at [s] | grasp error xy / z [mm] |")
    print("|---|---|---|---|---|---|---|")
    for r in runs:
        ratio = r["control_us_median"] / r["physics_step_us_median"]
        print(f"| {r['robots']} | {r['control_us_median']:.0f}, {r['control_us_max']:.0f} | "
              f"{r['physics_step_us_median']:.0f} | {ratio:.2f} | {ratio / r['substeps']:.3f} | "
              f"{r['t_arrive']:.2f} | {r['grasp_error_xy_mm']:.1f} / {r['grasp_error_z_mm']:.1f} |")
    print()
    for r in runs:
        print(f"{r['robots']} robots: whole run, mean control CPU per control period / physics "
              f"CPU per control period = {r['control_over_physics_mean']:.3f} (one robot "
              f"controlled, {r['substeps']} physics steps per control period)")
    print()
    print("| robots | phase | control steps | median [us] | mean [us] | max [us] | "
          "mean / mj_step |")
    print("|---|---|---|---|---|---|---|")
    for r in runs:
        for tag, st in r["by_phase"].items():
            print(f"| {r['robots']} | {tag} | {st['n']} | {st['median_us']:.0f} | "
                  f"{st['mean_us']:.0f} | {st['max_us']:.0f} | "
                  f"{st['mean_us'] / r['physics_step_us_median']:.2f} |")
    print()
    print("| piece | median [us] |")
    print("|---|---|")
    for k, v in mic.items():
        print(f"| {k} | {v:.1f} |")


if __name__ == "__main__":
    main()
