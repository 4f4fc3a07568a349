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
        [--delivery 2] [--seed 0] [--profile] [--top 25] [--physics timestep=0.004 ...]
    .venv/bin/python experiments/benchmarks/bench_trial.py --rounds 2 \\
        --variant before "timestep=0.002" --variant after ""
    .venv/bin/python experiments/benchmarks/bench_trial.py --rounds 2 \\
        --variant main "src=/path/to/main/src" --variant branch "src=src"

``--physics FIELD=VALUE`` sets a :class:`~youbotsim.physics.options.PhysicsOptions` default for
the run; ``--variant LABEL SETTINGS`` runs each variant in its own process, ``--rounds`` times
in turn (the machine is shared: side by side in one run), and prints one table. The awake
degrees of freedom (``MjData.nv_awake``) and awake robots are averaged over control periods.

Measured figures are in ``experiments/benchmarks/README.md`` (Speed).
"""

from __future__ import annotations

import argparse
import copy
import cProfile
import hashlib
import io
import json
import pstats
import sys
import time
from typing import Any, Callable

import mujoco

from _side_by_side import print_table, run_json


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


def set_physics_defaults(overrides: dict[str, str]) -> None:
    """Make ``overrides`` (field -> value text) the :class:`PhysicsOptions` defaults in this
    process: a trial takes the default options, so this is how a benchmark varies them."""
    from dataclasses import fields

    from youbotsim.physics.options import PhysicsOptions

    fs = fields(PhysicsOptions)
    defaults = list(PhysicsOptions.__init__.__defaults__)
    for key, text in overrides.items():
        i = [f.name for f in fs].index(key)
        kind = type(defaults[i])
        defaults[i] = text.lower() in ("1", "true", "on") if kind is bool else kind(text)
    PhysicsOptions.__init__.__defaults__ = tuple(defaults)


def measure(args: argparse.Namespace) -> dict[str, Any]:
    """Run the trial once and return its figures (see the module doc)."""
    import youbotsim as ys

    snapshots: list[mujoco.MjData] = []
    model: list[mujoco.MjModel] = []
    next_snap = [1.0]
    awake = {"periods": 0, "nv": 0, "robots": 0.0}
    trees: list[list[int]] = []  # the robots' tree ids, looked up once (not per period)

    def on_step(ex: Any) -> None:
        w = ex.world
        d = w.data
        if not trees:
            trees.append(robot_trees(w))
        awake["periods"] += 1
        awake["nv"] += d.nv_awake
        tree_awake = d.tree_awake
        awake["robots"] += sum(int(tree_awake[t]) for t in trees[0])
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
    sim = rec["runtime_s"]
    # the trial ran until runtime_s plus the settle period, or stopped at runtime_s
    sim_total = sim + (rec["parameters"]["trial"]["settle_time"] if rec["success"] else 0.0)
    n_steps = timed.steps
    home = bare_steps_home(args.blueprint, args.assembly + args.delivery, n_steps)
    per_step = bare_steps_replayed(model[0], snapshots, args.replay_steps) if snapshots else float("nan")
    errs = [p["position_error_m"] for p in rec["parts"] if p["position_error_m"] is not None]
    # the record without its timing and the blueprint's path: equal digests, the same outcome bit for bit
    same = {k: v for k, v in rec.items() if k != "wall"}
    same["blueprint"] = {k: v for k, v in rec["blueprint"].items() if k != "file"}
    digest = hashlib.sha256(json.dumps(same, sort_keys=True).encode()).hexdigest()[:12]
    out = {
        "outcome": "success" if rec["success"] else f"failure: {rec['failure']}",
        "timestep": rec["parameters"]["timestep"], "runtime_s": sim, "sim_total": sim_total,
        "n_steps": n_steps, "cpu": cpu, "wall": wall, "physics": timed.cpu, "replayed": per_step * n_steps,
        "per_step_replayed": per_step, "n_snapshots": len(snapshots), "home": home,
        "err_max_mm": 1e3 * max(errs) if errs else float("nan"),
        "handoffs": f"{rec['handoffs']['successes']}/{rec['handoffs']['attempts']}",
        "nv": int(model[0].nv) if model else 0,
        "nv_awake_mean": awake["nv"] / max(1, awake["periods"]),
        "robots_awake_mean": awake["robots"] / max(1, awake["periods"]),
        "utilization": {r["name"]: r["utilization"] for r in rec["robots"]},
        "record_digest": digest,
    }
    if prof is not None:
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(args.top)
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(args.top)
        out["profile"] = buf.getvalue()
    return out


def robot_trees(world: Any) -> list[int]:
    """Kinematic tree ids of the world's robots."""
    m = world.model
    return [int(m.body_treeid[m.body(p + "base_footprint").id]) for p in world.scene.robot_prefixes]


def report(args: argparse.Namespace, f: dict[str, Any], out: Any = sys.stdout) -> None:
    sim_total, n_steps, cpu, physics = f["sim_total"], f["n_steps"], f["cpu"], f["physics"]
    out.write(f"trial: {args.blueprint} {args.assembly}+{args.delivery} seed {args.seed}, timestep "
              f"{f['timestep'] * 1e3:g} ms: {f['outcome']}, largest placement error {f['err_max_mm']:.1f} mm\n")
    out.write(f"  simulated {sim_total:.1f} s ({n_steps} physics steps), CPU {cpu:.1f} s, wall {f['wall']:.1f} s"
              f"{' (under cProfile)' if args.profile else ''}\n")
    out.write(f"  real-time factor (CPU): {sim_total / cpu:.1f}x\n")
    out.write(f"  physics inside the trial (its mj_step calls): CPU {physics:.1f} s = "
              f"{1e6 * physics / n_steps:.1f} us/step = {sim_total / physics:.1f}x real time\n")
    out.write(f"  bare mj_step from {f['n_snapshots']} copies of the trial's states ({args.replay_steps} steps each): "
              f"{1e6 * f['per_step_replayed']:.1f} us/step = {sim_total / f['replayed']:.1f}x real time\n")
    out.write(f"  bare mj_step from the home keyframe (parts asleep, no contacts), same steps: CPU {f['home']:.1f} s = "
              f"{1e6 * f['home'] / n_steps:.1f} us/step = {sim_total / f['home']:.1f}x real time\n")
    out.write(f"  trial / in-trial physics: {cpu / physics:.2f} (scheduling + control + sensing add "
              f"{100 * (cpu / physics - 1):.0f} % to the physics{' under cProfile' if args.profile else ''}); "
              f"trial / replayed states: {cpu / f['replayed']:.2f}; trial / home: {cpu / f['home']:.2f}\n")
    out.write(f"  awake: {f['nv_awake_mean']:.1f} of {f['nv']} dof, {f['robots_awake_mean']:.2f} robots "
              "(mean over control periods)\n")
    out.write("  utilization: " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in f["utilization"].items()) + "\n")
    out.write(f"  handoffs: {f['handoffs']}\n")
    out.write(f"  record digest (without wall, blueprint path): {f['record_digest']}\n")
    if "profile" in f:
        out.write(f["profile"])


def compare(args: argparse.Namespace) -> None:
    """Run each ``--variant`` in its own process, ``--rounds`` times in turn; print a table."""
    base = [sys.executable, __file__, "--blueprint", args.blueprint, "--assembly", str(args.assembly),
            "--delivery", str(args.delivery), "--seed", str(args.seed), "--json-out"]
    runs: dict[str, list[dict[str, Any]]] = {label: [] for label, _ in args.variant}
    for _ in range(args.rounds):
        for label, sets in args.variant:
            kvs = [kv for kv in sets.split(",") if kv]
            # ``src=DIR``: the variant imports youbotsim from DIR (another checkout's src/)
            src = [kv.split("=", 1)[1] for kv in kvs if kv.startswith("src=")]
            cmd = base + [s for kv in kvs if not kv.startswith("src=") for s in ("--physics", kv)]
            f = run_json(cmd, src[-1] if src else None)
            runs[label].append(f)
            sys.stderr.write(f"{label}: RTF {f['sim_total'] / f['cpu']:.1f}x\n")
    rows = [
        ("outcome", lambda f: f"{f['outcome']}, {f['runtime_s']:.0f} s, err max {f['err_max_mm']:.1f} mm"),
        ("trial CPU", lambda f: f"{f['cpu']:.1f} s"),
        ("real-time factor of the trial", lambda f: f"{f['sim_total'] / f['cpu']:.1f}x"),
        ("physics inside the trial", lambda f: f"{1e6 * f['physics'] / f['n_steps']:.0f} us/step, "
                                               f"{f['sim_total'] / f['physics']:.1f}x"),
        ("bare mj_step from the trial's states", lambda f: f"{1e6 * f['per_step_replayed']:.0f} us/step, "
                                                           f"{f['sim_total'] / f['replayed']:.1f}x"),
        ("trial / in-trial physics", lambda f: f"{f['cpu'] / f['physics']:.2f}"),
        ("overhead (trial - in-trial physics)", lambda f: f"{f['cpu'] - f['physics']:.1f} s"),
        ("awake dof (robots), mean", lambda f: f"{f['nv_awake_mean']:.1f} of {f['nv']} "
                                               f"({f['robots_awake_mean']:.2f})"),
        ("record digest (without wall, blueprint path)", lambda f: f.get("record_digest", "-")),
    ]
    print_table(runs, rows)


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
    ap.add_argument("--physics", action="append", default=[], metavar="FIELD=VALUE",
                    help="a PhysicsOptions default for this run (repeatable), e.g. timestep=0.004")
    ap.add_argument("--variant", nargs=2, action="append", metavar=("LABEL", "FIELD=VALUE,..."),
                    help="compare variants side by side, each in its own process ('' = defaults; "
                         "src=DIR imports youbotsim from DIR, e.g. another checkout's src)")
    ap.add_argument("--rounds", type=int, default=1, help="runs of each --variant, in turn")
    ap.add_argument("--json-out", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.variant:
        compare(args)
        return 0
    set_physics_defaults(dict(kv.split("=", 1) for kv in args.physics))
    f = measure(args)
    if args.json_out:
        print(json.dumps(f))
    else:
        report(args, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
