"""What the grasp contacts cost: bare ``mj_step`` from copies of a handoff trial's states,
grouped by the number of contacts the finger pads make.

One handoff trial on the physics (``youbotsim handoff``'s scenario: the square scene, two
robots, the giver picks a beam and hands it over in the air) is run with a snapshot of
``MjData`` every 0.2 s of simulated time. Each snapshot is stepped ``--steps`` times with no
Python in between (CPU time, ``time.process_time``); the table gives, per number of pad
contacts in the snapshot, the snapshots, the mean contacts and constraint rows (``ncon``,
``nefc``), the solver iterations, the awake degrees of freedom and the median cost of a step.
Read the rows against each other (same process, same run), not as absolute times.

    .venv/bin/python experiments/benchmarks/bench_contacts.py [--seed 0] [--steps 50]
"""

from __future__ import annotations

import argparse
import copy
import time
from collections import defaultdict

import mujoco
import numpy as np

from youbotsim.skills.scenario import run_handoff


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--per-group", type=int, default=20, help="snapshots timed per group")
    args = p.parse_args()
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
        cost, ncon, nefc, iters, awake = [], [], [], [], []
        for d0 in groups[n][: args.per_group]:
            d = copy.copy(d0)
            t0 = time.process_time()
            for _ in range(args.steps):
                mujoco.mj_step(m, d)
            cost.append((time.process_time() - t0) / args.steps)
            ncon.append(d.ncon)
            nefc.append(d.nefc)
            iters.append(int(d.solver_niter[0]))
            awake.append(d.nv_awake)
        print(f"| {n} | {len(groups[n])} | {np.mean(ncon):.0f} | {np.mean(nefc):.0f} | {np.mean(iters):.1f} | "
              f"{np.mean(awake):.0f} | {1e6 * np.median(cost):.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
