"""mj_step rate and real-time factor of the team scene, on one core.

The scene: the tower blueprint (12 foam beams) with 2 and with 4 youBots, each with and
without MuJoCo 4's island sleeping (``mjENBL_SLEEP``). Three load cases per scene:

- ``idle``: the home keyframe held (robots at their start poses holding the home arm pose,
  the 12 beams in the cache);
- ``busy``: every robot drives and moves its arm (smooth sinusoidal base velocities and arm
  targets inside the ranges), beams in the cache, nobody touching them: the typical load of a
  trial;
- ``tower``: idle robots and the 12 beams stacked at their blueprint poses (the finished
  structure, the contact-heavy end of a trial).

The process is pinned to one CPU and timed by its own CPU time (``time.process_time``), which
other load on a shared machine disturbs much less than wall time (both are recorded). Each
case runs ``--seconds`` of simulated time after a 0.2 s warm-up, ``--repeats`` times; the
median (and the minimum, the least disturbed run) is reported. Raw records go to
``out/bench/mjstep.json`` first, then a Markdown table is printed.

    .venv/bin/python experiments/benchmarks/bench_mjstep.py [--seconds 4] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import mujoco
import numpy as np

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.blueprint import load_blueprint
from youbotsim.physics.options import PhysicsOptions
from youbotsim.physics.scene import TeamConfig, TeamScene, build_team_scene


def _busy_controller(scene: TeamScene):
    """ctrl(t) for the busy case: smooth base and arm motions, fixed per robot."""
    m = scene.model
    rng = np.random.default_rng(0)
    base, arm = [], []
    for prefix in scene.robot_prefixes:
        base += [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + a) for a in C.BASE_ACTUATORS]
        arm += [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + a) for a in C.ARM_ACTUATORS]
    base, arm = np.array(base), np.array(arm)
    home = m.key_ctrl[scene.home_key].copy()
    phase_b = rng.uniform(0, 2 * np.pi, base.size)
    phase_a = rng.uniform(0, 2 * np.pi, arm.size)
    lo, hi = m.actuator_ctrlrange[arm, 0], m.actuator_ctrlrange[arm, 1]
    amp_arm = 0.25 * np.minimum(hi - home[arm], home[arm] - lo).clip(0.05, 0.6)

    def ctrl(t: float, out: np.ndarray) -> None:
        # small circles in place: 0.2 m/s, 0.3 rad/s, period about 4 s
        out[base] = 0.2 * np.sin(1.5 * t + phase_b)
        out[base[2::3]] = 0.3 * np.sin(1.5 * t + phase_b[2::3])
        out[arm] = home[arm] + amp_arm * np.sin(1.2 * t + phase_a)

    return ctrl


def run_case(n_robots: int, sleep: bool, case: str, seconds: float) -> dict:
    bp = load_blueprint(assets.blueprint_path("tower"))
    scene = build_team_scene(bp, TeamConfig(n_robots=n_robots, physics=PhysicsOptions(sleep=sleep)))
    m = scene.model
    d = scene.make_data()
    if case == "tower":
        scene.place_blueprint(d)
    ctrl = _busy_controller(scene) if case == "busy" else None
    dt = m.opt.timestep
    warm = int(round(0.2 / dt))
    n = int(round(seconds / dt))
    ncon = []
    for i in range(warm):
        if ctrl:
            ctrl(d.time, d.ctrl)
        mujoco.mj_step(m, d)
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(n):
        if ctrl:
            ctrl(d.time, d.ctrl)
        mujoco.mj_step(m, d)
        if i % 50 == 0:
            ncon.append(d.ncon)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0  # CPU time of this process: robust to other load
    if np.any(d.warning.number):
        raise RuntimeError(f"warnings in {case}: {d.warning.number}")
    asleep = int(np.sum(d.tree_asleep >= 0))
    return dict(
        robots=n_robots,
        sleep=sleep,
        case=case,
        sim_seconds=seconds,
        wall_seconds=wall,
        cpu_seconds=cpu,
        steps_per_second=n / cpu,
        us_per_step=1e6 * cpu / n,
        wall_us_per_step=1e6 * wall / n,
        realtime_factor=seconds / cpu,
        mean_ncon=float(np.mean(ncon)),
        trees_asleep_at_end=asleep,
        ntree=int(m.ntree),
        nv=int(m.nv),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="out/bench/mjstep.json")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    records = []
    for n in (2, 4):
        for case in ("idle", "busy", "tower"):
            for sleep in (False, True):
                runs = [run_case(n, sleep, case, args.seconds) for _ in range(args.repeats)]
                median = sorted(runs, key=lambda r: r["us_per_step"])[len(runs) // 2]
                median["us_per_step_all"] = [r["us_per_step"] for r in runs]
                median["us_per_step_min"] = min(median["us_per_step_all"])
                records.append(median)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = dict(mujoco=mujoco.__version__, machine=platform.machine(), python=platform.python_version(),
                cpu=platform.processor() or "unknown", timestep=PhysicsOptions().timestep)
    out.write_text(json.dumps(dict(meta=meta, records=records), indent=1))
    lines = [
        "| robots | case | sleep | us / step (median, min) | steps / s | x real time | contacts | trees asleep |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        lines.append(
            f"| {r['robots']} | {r['case']} | {'on' if r['sleep'] else 'off'} | {r['us_per_step']:.0f}, "
            f"{r['us_per_step_min']:.0f} | {r['steps_per_second']:.0f} | {r['realtime_factor']:.1f} | "
            f"{r['mean_ncon']:.0f} | {r['trees_asleep_at_end']}/{r['ntree']} |"
        )
    print("\n".join(lines))  # the table is the script's result


if __name__ == "__main__":
    main()
