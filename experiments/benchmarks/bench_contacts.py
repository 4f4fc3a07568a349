"""What the grasp contacts cost: bare ``mj_step`` from copies of a handoff trial's states,
grouped by the number of contacts the finger pads make.

One handoff trial on the physics (``youbotsim handoff``'s scenario: the square scene, two
robots, the giver picks a beam and hands it over in the air) is run with a snapshot of
``MjData`` every 0.2 s of simulated time. Each snapshot is stepped ``--steps`` times with no
Python in between (CPU time, ``time.process_time``); the table gives, per number of pad
contacts in the snapshot, the snapshots, the mean contacts and constraint rows (``ncon``,
``nefc``), the solver iterations, the awake degrees of freedom and the median cost of a step.
Read the rows against each other (same process, same run), not as absolute times.

``--tower``: the same from the tower 2 + 2 trial's states instead (a snapshot every 2 s of
simulated time, four robots, twelve beams), with the cost of each stage of ``mj_step``
(MuJoCo's own timers, read through a CPU-time callback, which adds its own cost
to every figure: compare the rows).

    .venv/bin/python experiments/benchmarks/bench_contacts.py [--seed 0] [--steps 50] [--tower]
"""

from __future__ import annotations

import argparse
import copy
import time
from collections import defaultdict

import mujoco
import numpy as np

from youbotsim.skills.scenario import run_handoff


def bare_steps(m: mujoco.MjModel, snaps: list[mujoco.MjData], steps: int) -> tuple[list[float], ...]:
    """Each snapshot copied and stepped ``steps`` times with no Python between: (CPU seconds
    per step, ncon, nefc, solver iterations, awake dof), one entry per snapshot."""
    cost: list[float] = []
    ncon: list[float] = []
    nefc: list[float] = []
    iters: list[float] = []
    awake: list[float] = []
    for d0 in snaps:
        d = copy.copy(d0)
        t0 = time.process_time()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        cost.append((time.process_time() - t0) / steps)
        ncon.append(d.ncon)
        nefc.append(d.nefc)
        iters.append(int(d.solver_niter[0]))
        awake.append(d.nv_awake)
    return cost, ncon, nefc, iters, awake


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--per-group", type=int, default=20, help="snapshots timed per group")
    p.add_argument("--tower", action="store_true", help="the tower 2 + 2 trial's states instead")
    args = p.parse_args()
    if args.tower:
        return tower(args)
    snaps: list[mujoco.MjData] = []
    model: dict[str, mujoco.MjModel] = {}

    def on_tick(world) -> None:  # noqa: ANN001
        model["m"] = world.model
        if int(round(world.data.time / 0.02)) % 10 == 0:
            snaps.append(copy.copy(world.data))

    res = run_handoff(args.seed, on_tick=on_tick)
    print(f"handoff seed {args.seed}: success {res.success}")
    m = model["m"]
    pads = {i for i in range(m.ngeom) if "finger_pad" in (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or "")}
    groups: dict[int, list[mujoco.MjData]] = defaultdict(list)
    for d in snaps:
        mujoco.mj_forward(m, d)
        groups[sum(1 for c in d.contact[: d.ncon] if c.geom1 in pads or c.geom2 in pads)].append(d)
    print(f"| pad contacts | snapshots | ncon | nefc | solver iterations | awake dof of {m.nv} | us per step |")
    print("|---|---|---|---|---|---|---|")
    for n in sorted(groups):
        cost, ncon, nefc, iters, awake = bare_steps(m, groups[n][: args.per_group], args.steps)
        print(f"| {n} | {len(groups[n])} | {np.mean(ncon):.0f} | {np.mean(nefc):.0f} | {np.mean(iters):.1f} | "
              f"{np.mean(awake):.0f} | {1e6 * np.median(cost):.0f} |")
    return 0


def tower(args: argparse.Namespace) -> int:
    """The tower 2 + 2 trial's states, grouped by pad contacts (six per group), with the
    stages of ``mj_step``."""
    import youbotsim as ys

    snaps: list[mujoco.MjData] = []
    model: list[mujoco.MjModel] = []
    nxt = [1.0]

    def on_step(ex) -> None:  # noqa: ANN001
        w = ex.world
        if w.t >= nxt[0]:
            nxt[0] += 2.0
            snaps.append(copy.copy(w.data))
            if not model:
                model.append(w.model)

    rec = ys.make("tower", assembly=2, delivery=2, seed=args.seed, on_step=on_step).run()
    print(f"tower 2 + 2 seed {args.seed}: success {rec.success}, {len(snaps)} snapshots")
    m = model[0]
    pads = {i for i in range(m.ngeom) if "finger_pad" in (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or "")}
    groups: dict[int, list[mujoco.MjData]] = defaultdict(list)
    for d0 in snaps:
        d = copy.copy(d0)
        mujoco.mj_forward(m, d)
        n = sum(1 for c in d.contact[: d.ncon] if c.geom1 in pads or c.geom2 in pads)
        groups[min(n, 24) // 6 * 6].append(d0)
    stages = list(mujoco.mjTIMERSTRING)
    shown = ("step", "position", "pos_collision", "col_broadphase", "col_narrowphase", "pos_make",
             "constraint", "velocity", "actuation", "advance")
    print(f"| pad contacts | snapshots | ncon | nefc | awake dof of {m.nv} | us per step | "
          + " | ".join(f"{s} (timed)" for s in shown[1:]) + " |")
    print("|---" * (6 + len(shown) - 1) + "|")
    for n in sorted(groups):
        # the cost, without the timer callback
        cost, ncon, nefc, _iters, awake = bare_steps(m, groups[n][: args.per_group], args.steps)
        acc = np.zeros(len(stages))
        steps = 0
        mujoco.set_mjcb_time(lambda: time.process_time() * 1e6)
        try:  # the stages, with it (its calls inflate them: compare the rows)
            for d0 in groups[n][: args.per_group]:
                d = copy.copy(d0)
                before = np.array([d.timer[i].duration for i in range(len(stages))])
                for _ in range(args.steps):
                    mujoco.mj_step(m, d)
                acc += np.array([d.timer[i].duration for i in range(len(stages))]) - before
                steps += args.steps
        finally:
            mujoco.set_mjcb_time(None)
        per = {s: a / steps for s, a in zip(stages, acc)}
        label = f"{n}-{n + 5}" if n < 24 else "24+"
        print(f"| {label} | {len(groups[n])} | {np.mean(ncon):.0f} | {np.mean(nefc):.0f} | {np.mean(awake):.0f} | "
              f"{1e6 * np.median(cost):.0f} | " + " | ".join(f"{per[s]:.1f}" for s in shown[1:]) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
