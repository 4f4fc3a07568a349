"""Cost of one control step of the skills per robot, as a ratio to one physics step.

Runs seeded handoff trials (:func:`youbotsim.skills.scenario.run_handoff`: the 2-robot square
scene, the giver picks a beam and hands it over; ``--blueprint stairs`` a cube, handed over on
the floor) and times, on the simulation's own calls:

- ``mj_step``: one physics step of the scene (timed inside the world's step);
- per robot and control period: the skill's ``step`` (IK solves, ruckig planning and sampling,
  the navigator, message handling) and the world's ``observe`` for that robot;
- the IK solves (``ArmIK.solve``) and ruckig trajectory plans on their own.

Writes the raw figures to ``out/bench/skills.json`` first, then prints a table.

    .venv/bin/python experiments/benchmarks/bench_skills.py [--trials N] [--blueprint stairs [--part-type red_cube]]
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np

from youbotsim.motion import ik as ik_mod
from youbotsim.motion import trajectory as traj_mod
from youbotsim.physics import world as world_mod
from youbotsim.skills import base as base_mod
from youbotsim.skills.scenario import run_handoff

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--blueprint", default="square", help="scenario blueprint (square: a beam in the air; stairs: a cube on the floor)")
    ap.add_argument("--part-type", default=None, help="part type handed over (default: the blueprint's first)")
    ap.add_argument("--out", default=None, help="raw record (default out/bench/skills[-BLUEPRINT].json)")
    args = ap.parse_args()
    if args.out is None:
        suffix = "" if args.blueprint == "square" else f"-{Path(args.blueprint).stem}"
        args.out = str(ROOT / "out" / "bench" / f"skills{suffix}.json")

    times: dict[str, list[float]] = defaultdict(list)
    step_real = mujoco.mj_step

    physics_total = [0.0]

    def timed_mj_step(m, d, *nstep):  # type: ignore[no-untyped-def]
        # the world may step several physics steps per call (mujoco's nstep argument)
        t0 = time.perf_counter()
        step_real(m, d, *nstep)
        dt = time.perf_counter() - t0
        physics_total[0] += dt
        n = int(nstep[0]) if nstep else 1
        times["mj_step"].extend([dt / n] * n)  # one entry per physics step

    orig_tick = world_mod.World.tick
    orig_observe = world_mod.World.observe
    orig_solve = ik_mod.ArmIK.solve
    orig_plan = base_mod.plan_joint_trajectory

    def tick(self, controllers):  # type: ignore[no-untyped-def]
        wrapped = {}
        for name, ctrl in controllers.items():
            def w(obs, inbox, _c=ctrl):  # type: ignore[no-untyped-def]
                t0 = time.perf_counter()
                out = _c(obs, inbox)
                times["skill_step"].append(time.perf_counter() - t0)
                return out
            wrapped[name] = w
        t0 = time.perf_counter()
        out = orig_tick(self, wrapped)
        times["tick"].append(time.perf_counter() - t0)
        return out

    def observe(self, robot):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = orig_observe(self, robot)
        times["observe"].append(time.perf_counter() - t0)
        return out

    def solve(self, *a, **k):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = orig_solve(self, *a, **k)
        times["ik_solve"].append(time.perf_counter() - t0)
        return out

    def plan(*a, **k):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = orig_plan(*a, **k)
        times["ruckig_plan"].append(time.perf_counter() - t0)
        return out

    world_mod.mujoco.mj_step = timed_mj_step  # the world calls mujoco.mj_step
    world_mod.World.tick = tick
    world_mod.World.observe = observe
    ik_mod.ArmIK.solve = solve
    base_mod.plan_joint_trajectory = plan
    results = []
    t_wall = time.perf_counter()
    try:
        for seed in range(args.trials):
            r = run_handoff(seed, blueprint=args.blueprint, part_type=args.part_type)
            results.append({"seed": seed, "success": r.success, "sim_time": r.sim_time,
                            "wall_time": r.wall_time, "part": r.part_name, "on_floor": r.on_floor})
    finally:
        world_mod.mujoco.mj_step = step_real
        world_mod.World.tick = orig_tick
        world_mod.World.observe = orig_observe
        ik_mod.ArmIK.solve = orig_solve
        base_mod.plan_joint_trajectory = orig_plan
    wall = time.perf_counter() - t_wall

    # a trajectory sample on its own
    seg = traj_mod.plan_joint_trajectory(np.zeros(5), [np.full(5, 0.5)], q_min=-np.ones(5) * 3,
                                         q_max=np.ones(5) * 3)
    ts = np.linspace(0.0, seg.t_end, 2000)
    t0 = time.perf_counter()
    for t in ts:
        seg.sample(float(t))
    sample = (time.perf_counter() - t0) / len(ts)

    stats = {k: {"n": len(v), "mean_s": float(np.mean(v)), "p99_s": float(np.percentile(v, 99)),
                 "max_s": float(np.max(v)), "total_s": float(np.sum(v))} for k, v in times.items()}
    stats["trajectory_sample"] = {"n": len(ts), "mean_s": sample}
    sim = sum(r["sim_time"] for r in results)
    mj = stats["mj_step"]["mean_s"]
    per_robot = stats["skill_step"]["mean_s"] + stats["observe"]["mean_s"]
    record = {
        "blueprint": args.blueprint,
        "trials": results,
        "stats": stats,
        "real_time_factor": sim / wall,
        "physics_share": physics_total[0] / wall,
        "control_step_per_robot_over_mj_step": per_robot / mj,
        "control_step_per_robot_over_control_period_physics": per_robot / (10 * mj),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=2))

    mode = "on the floor" if results and results[0]["on_floor"] else "in the air"
    print(f"{args.trials} handoff trials ({args.blueprint}, {mode}; "
          f"{sum(r['success'] for r in results)} succeeded), {sim:.0f} s simulated in {wall:.1f} s: "
          f"{sim / wall:.0f}x real time; physics (mj_step) {record['physics_share'] * 100:.0f} % of the wall time")
    print("| item | calls | mean [ms] | p99 [ms] | max [ms] |")
    print("|---|---|---|---|---|")
    for k in ("mj_step", "tick", "observe", "skill_step", "ik_solve", "ruckig_plan"):
        s = stats[k]
        print(f"| {k} | {s['n']} | {s['mean_s'] * 1e3:.3f} | {s['p99_s'] * 1e3:.3f} | {s['max_s'] * 1e3:.2f} |")
    print(f"| trajectory sample | {len(ts)} | {sample * 1e3:.4f} | | |")
    print(f"control step per robot (observe + skill step) / one mj_step: "
          f"{record['control_step_per_robot_over_mj_step']:.2f}; / the 10 mj_steps of a control "
          f"period: {record['control_step_per_robot_over_control_period_physics']:.3f}")
    print(f"raw records: {out}")


if __name__ == "__main__":
    main()
