"""Benchmark: real-time factor of one physics trial and its ratio to bare ``mj_step``.

Runs the tower with 2 assembly + 2 delivery robots (no video) on one core and reports, all in
CPU time of this process (``time.process_time``, so other developers' load matters less):

- the trial's real-time factor: simulated seconds per CPU second;
- bare ``mj_step`` on the same scene, from its home keyframe, for the same number of steps;
- the ratio trial / bare physics, and (with ``--profile``) where the time goes: the share
  inside ``mj_step`` during the trial itself and the top functions by own time.

Usage::

    .venv/bin/python experiments/benchmarks/bench_trial.py [--blueprint tower] [--assembly 2]
        [--delivery 2] [--seed 0] [--profile] [--top 25]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[2]


def bare_steps(blueprint: str, n_robots: int, n_steps: int) -> float:
    """CPU seconds of ``n_steps`` bare ``mj_step`` calls on the team scene at its home keyframe."""
    from youbotsim.blueprint import load_blueprint
    from youbotsim.scene import TeamConfig, build_team_scene

    scene = build_team_scene(load_blueprint(ROOT / "blueprints" / f"{blueprint}.yaml"), TeamConfig(n_robots=n_robots))
    m, d = scene.model, scene.make_data()
    t0 = time.process_time()
    for _ in range(n_steps):
        mujoco.mj_step(m, d)
    return time.process_time() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blueprint", default="tower")
    ap.add_argument("--assembly", type=int, default=2)
    ap.add_argument("--delivery", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--profile", action="store_true", help="run the trial under cProfile")
    ap.add_argument("--top", type=int, default=25)
    args = ap.parse_args()

    from youbotsim.trial import TrialConfig, run_trial

    cfg = TrialConfig(str(ROOT / "blueprints" / f"{args.blueprint}.yaml"), args.assembly, args.delivery, args.seed)
    # CPU-time profile (the machine is shared: wall time would count other processes)
    prof = cProfile.Profile(time.process_time) if args.profile else None
    c0, w0 = time.process_time(), time.perf_counter()
    if prof is not None:
        prof.enable()
    rec = run_trial(cfg)
    if prof is not None:
        prof.disable()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    sim = rec["runtime_s"]
    dt = rec["parameters"]["timestep"]
    # the trial ran until runtime_s plus the settle period, or stopped at runtime_s
    sim_total = sim + (rec["parameters"]["trial"]["settle_time"] if rec["success"] else 0.0)
    n_steps = int(round(sim_total / dt))
    bare = bare_steps(args.blueprint, args.assembly + args.delivery, n_steps)
    out = sys.stdout
    out.write(f"trial: {args.blueprint} {args.assembly}+{args.delivery} seed {args.seed}: "
              f"{'success' if rec['success'] else 'failure: ' + str(rec['failure'])}\n")
    out.write(f"  simulated {sim_total:.1f} s ({n_steps} physics steps), CPU {cpu:.1f} s, wall {wall:.1f} s"
              f"{' (under cProfile)' if prof else ''}\n")
    out.write(f"  real-time factor (CPU): {sim_total / cpu:.1f}x\n")
    out.write(f"  bare mj_step, same scene at home, same steps: CPU {bare:.1f} s = {sim_total / bare:.1f}x real time\n")
    out.write(f"  trial / bare physics: {cpu / bare:.2f} (scheduling + control + sensing add {100 * (cpu / bare - 1):.0f} %)\n")
    out.write("  utilization: " + ", ".join(f"{r['name']} {100 * r['utilization']:.1f} %" for r in rec["robots"]) + "\n")
    h = rec["handoffs"]
    out.write(f"  handoffs: {h['successes']}/{h['attempts']}\n")
    if prof is not None:
        st = pstats.Stats(prof)
        step_time = sum(v[2] for k, v in st.stats.items() if "mj_step" in k[2])  # type: ignore[attr-defined]
        out.write(f"  time inside mj_step during the trial: {step_time:.1f} s CPU "
                  f"({100 * step_time / cpu:.0f} % of the trial's CPU under the profiler); the rest "
                  f"(scheduling, skills, sensing, world bookkeeping) adds {100 * (cpu - step_time) / step_time:.0f} % "
                  f"to the physics; physics alone runs at {sim_total / step_time:.1f}x real time in this trial\n")
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(args.top)
        out.write(buf.getvalue())
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(args.top)
        out.write(buf.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
