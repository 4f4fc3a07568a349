"""Benchmark: real-time factor of one physics trial and its ratio to bare ``mj_step``.

Runs the tower with 2 assembly + 2 delivery robots (no video) on one core and reports, all in
CPU time of this process (``time.process_time``, so other developers' load matters less):

- the trial's real-time factor (RTF): simulated seconds per CPU second;
- the physics the trial actually needs, two ways:

  * **in-trial**: the CPU time of the trial's own ``mj_step`` calls (each call timed; the
    timer's own cost, calibrated on a no-op, is taken off the trial's total);
  * **replayed states**: bare ``mj_step`` (no Python in between) from copies of the trial's
    ``MjData`` taken every ``--snapshot-period`` simulated seconds, ``--replay-steps`` steps
    from each, with the trial's controls held: the same scene in the same states (robots
    awake, parts held, contacts, the finished layers asleep);

- bare ``mj_step`` from the scene's home keyframe for the trial's number of steps (the old
  baseline: every part asleep in the cache, no contacts, so it flatters the physics);
- the overhead of scheduling, control and sensing over the physics: trial / in-trial physics;
- with ``--profile``: the trial under cProfile, the top functions by own and cumulative time
  (the profiler slows Python code about 2-3x, not ``mj_step``: read the shares, not the times).

Usage::

    .venv/bin/python experiments/benchmarks/bench_trial.py [--blueprint tower] [--assembly 2]
        [--delivery 2] [--seed 0] [--profile] [--top 25]

Measured figures are in ``experiments/benchmarks/README.md`` (Speed).
"""

from __future__ import annotations

import argparse
import copy
import cProfile
import io
import pstats
import sys
import time
from typing import Any, Callable

import mujoco


def bare_steps_home(blueprint: str, n_robots: int, n_steps: int) -> float:
    """CPU seconds of ``n_steps`` bare ``mj_step`` calls on the team scene from its home keyframe."""
    import youbotsim as ys
    from youbotsim.physics.scene import build_team_scene
    from youbotsim.skills.params import SkillParams
    from youbotsim.trial.deploy import deploy, scene_config

    bp = ys.load_blueprint(blueprint)
    names = [f"youbot{i}" for i in range(n_robots)]
    half = max(1, n_robots // 2)
    site = deploy(bp, str(blueprint), names[:half], names[half:], SkillParams())
    scene = build_team_scene(bp, scene_config(site, names, None))
    m, d = scene.model, scene.make_data()
    t0 = time.process_time()
    mujoco.mj_step(m, d, n_steps)  # one call: no Python between the steps
    return time.process_time() - t0


def bare_steps_replayed(model: mujoco.MjModel, snapshots: list[mujoco.MjData], n_steps: int) -> float:
    """CPU seconds per step [s] of bare ``mj_step`` from each snapshot (``n_steps`` each)."""
    total = 0.0
    for snap in snapshots:
        d = copy.copy(snap)
        t0 = time.process_time()
        mujoco.mj_step(model, d, n_steps)
        total += time.process_time() - t0
    return total / (n_steps * len(snapshots))


class _TimedStep:
    """``mujoco.mj_step`` with its CPU time summed (installed for the trial only)."""

    def __init__(self, inner: Callable[..., Any]) -> None:
        self.inner = inner
        self.cpu = 0.0
        self.calls = 0
        self.steps = 0

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        t0 = time.process_time()
        self.inner(m, d, nstep)
        self.cpu += time.process_time() - t0
        self.calls += 1
        self.steps += nstep


def _timer_cost(n: int = 200_000) -> float:
    """CPU seconds [s] one :class:`_TimedStep` call adds around its inner call (no-op inner)."""
    noop = _TimedStep(lambda m, d, n: None)
    t0 = time.process_time()
    for _ in range(n):
        noop(None, None)  # type: ignore[arg-type]
    total = time.process_time() - t0
    return max(0.0, total - noop.cpu) / n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blueprint", default="tower")
    ap.add_argument("--assembly", type=int, default=2)
    ap.add_argument("--delivery", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--profile", action="store_true", help="run the trial under cProfile")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--snapshot-period", type=float, default=10.0, help="simulated s between state copies")
    ap.add_argument("--replay-steps", type=int, default=200, help="bare steps from each state copy")
    args = ap.parse_args()

    import youbotsim as ys

    snapshots: list[mujoco.MjData] = []
    model: list[mujoco.MjModel] = []
    next_snap = [1.0]

    def on_step(ex: Any) -> None:
        w = ex.world
        if w.t >= next_snap[0]:
            next_snap[0] += args.snapshot_period
            snapshots.append(copy.copy(w.data))
            if not model:
                model.append(w.model)

    timer_cost = _timer_cost()
    timed = _TimedStep(mujoco.mj_step)
    # CPU-time profile (the machine is shared: wall time would count other processes)
    prof = cProfile.Profile(time.process_time) if args.profile else None
    mujoco.mj_step = timed  # youbotsim.physics.world calls mujoco.mj_step through the module
    try:
        c0, w0 = time.process_time(), time.perf_counter()
        if prof is not None:
            prof.enable()
        rec = ys.make(args.blueprint, assembly=args.assembly, delivery=args.delivery, seed=args.seed,
                      on_step=on_step).run().to_dict()
        if prof is not None:
            prof.disable()
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    finally:
        mujoco.mj_step = timed.inner
    cpu -= timer_cost * timed.calls  # the timer's own cost is not the trial's
    physics = timed.cpu
    sim = rec["runtime_s"]
    dt = rec["parameters"]["timestep"]
    # the trial ran until runtime_s plus the settle period, or stopped at runtime_s
    sim_total = sim + (rec["parameters"]["trial"]["settle_time"] if rec["success"] else 0.0)
    n_steps = timed.steps
    home = bare_steps_home(args.blueprint, args.assembly + args.delivery, n_steps)
    per_step = bare_steps_replayed(model[0], snapshots, args.replay_steps) if snapshots else float("nan")
    replayed = per_step * n_steps

    out = sys.stdout
    out.write(f"trial: {args.blueprint} {args.assembly}+{args.delivery} seed {args.seed}: "
              f"{'success' if rec['success'] else 'failure: ' + str(rec['failure'])}\n")
    out.write(f"  simulated {sim_total:.1f} s ({n_steps} physics steps), CPU {cpu:.1f} s, wall {wall:.1f} s"
              f"{' (under cProfile)' if prof else ''}\n")
    out.write(f"  real-time factor (CPU): {sim_total / cpu:.1f}x\n")
    out.write(f"  physics inside the trial (its mj_step calls): CPU {physics:.1f} s = "
              f"{1e6 * physics / n_steps:.1f} us/step = {sim_total / physics:.1f}x real time\n")
    out.write(f"  bare mj_step from {len(snapshots)} copies of the trial's states ({args.replay_steps} steps each): "
              f"{1e6 * per_step:.1f} us/step = {sim_total / replayed:.1f}x real time\n")
    out.write(f"  bare mj_step from the home keyframe (parts asleep, no contacts), same steps: CPU {home:.1f} s = "
              f"{1e6 * home / n_steps:.1f} us/step = {sim_total / home:.1f}x real time\n")
    out.write(f"  trial / in-trial physics: {cpu / physics:.2f} (scheduling + control + sensing add "
              f"{100 * (cpu / physics - 1):.0f} % to the physics{' under cProfile' if prof else ''}); "
              f"trial / replayed states: {cpu / replayed:.2f}; trial / home: {cpu / home:.2f}\n")
    out.write("  utilization: " + ", ".join(f"{r['name']} {100 * r['utilization']:.1f} %" for r in rec["robots"]) + "\n")
    h = rec["handoffs"]
    out.write(f"  handoffs: {h['successes']}/{h['attempts']}\n")
    if prof is not None:
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(args.top)
        out.write(buf.getvalue())
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(args.top)
        out.write(buf.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
