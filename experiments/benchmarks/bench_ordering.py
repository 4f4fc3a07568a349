#!/usr/bin/env python3
"""Benchmarks of the ordering core and the abstract simulator (not timed tests).

1. Wall time of the 20 Fig. 2 runs (10 original + 10 supply-aware), one process, one core.
   Target: < 10 s.
2. Scheduler update after one placement on a generated 10,000-part blueprint: the time of
   ``OrderingState.place`` plus the follow-up queries an assembly agent makes (its best part
   of the type and its demanding mass). Target: < 10 ms, growing with the parts the placement
   affects, not the blueprint size (shown by also timing 1,000 and 100,000 parts). Also the
   cost of one supply event (Algorithm 2 or 3 on a quarter of the parts), for information.

Run: ``.venv/bin/python experiments/benchmarks/bench_ordering.py [--quick]``.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

from youbotsim.blueprint import Blueprint, Part, PartType, Pose, load_blueprint  # noqa: E402
from youbotsim.experiments.figure2 import simulate  # noqa: E402
from youbotsim.scheduling.ordering import OrderingState  # noqa: E402
from youbotsim.scheduling.partition import partition  # noqa: E402


def generated(n: int, seed: int = 0) -> Blueprint:
    """A layered random structure: 100 parts per layer, each resting on 1-3 parts below."""
    rng = random.Random(seed)
    types = {f"t{i}": PartType(f"t{i}", "x.xml", (0.1, 0.1, 0.1), 1.0 + i, n, 0.05) for i in range(4)}
    width = 100
    parts = []
    for i in range(n):
        layer, k = divmod(i, width)
        dep: tuple[str, ...] = ()
        reach: tuple[str, ...] = ()
        if layer:
            below = [f"p{(layer - 1) * width + j}" for j in range(max(0, k - 2), min(width, k + 3))]
            dep = tuple(sorted(rng.sample(below, rng.randint(1, 3))))
            if rng.random() < 0.2:
                reach = (f"p{(layer - 1) * width + (k + 5) % width}",)
                reach = tuple(r for r in reach if r not in dep)
        pos = (0.2 * (k % 10) + 2.0 * (k // 10 % 2), 0.2 * (k // 10), 0.1 * layer)
        parts.append(Part(f"p{i}", f"t{rng.randrange(4)}", Pose(pos), dep, reach))
    return Blueprint("generated", "<bench>", types, tuple(parts))


def bench_update(n: int, priority: str, samples: int = 300) -> tuple[float, float, float]:
    bp = generated(n)
    t0 = time.perf_counter()
    pa = partition(bp, [f"r{i}" for i in range(6)])
    s = OrderingState(bp, priority=priority, cell_of=pa.cell_of())
    build = time.perf_counter() - t0
    rng = random.Random(1)
    times = []
    cell_of = pa.cell_of()
    cands: list[str] = []
    for _ in range(samples):
        cands = [p for p in cands if s.is_placeable(p)] or s.placeable()[:200]  # untimed
        p = rng.choice(cands)
        t = bp.part(p).type
        c = cell_of[p]
        t1 = time.perf_counter()
        s.place(p)
        s.best_in(c, t)
        s.demanding_mass(c, t)
        times.append(time.perf_counter() - t1)
    times.sort()
    t1 = time.perf_counter()
    s.set_available("t0", False)  # Algorithm 2 on about a quarter of the parts
    s.set_available("t0", True)  # Algorithm 3
    supply = (time.perf_counter() - t1) / 2
    return build, statistics.median(times) * 1e3, times[int(0.99 * len(times)) - 1] * 1e3, supply * 1e3


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the 100,000-part size")
    args = ap.parse_args()

    bp = load_blueprint(ROOT / "blueprints" / "airplane.yaml")
    t0 = time.perf_counter()
    c0 = time.process_time()
    ct: dict[bool, list[float]] = {False: [], True: []}
    for aware in (False, True):
        for k in range(10):
            ct[aware].append(simulate(bp, aware, k).completion_time)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    print(f"fig2: 20 runs in {wall:.2f} s wall, {cpu:.2f} s CPU (target < 10 s); "
          f"completion original {statistics.mean(ct[False]):.1f}, supply-aware {statistics.mean(ct[True]):.1f}")

    sizes = [1_000, 10_000] + ([] if args.quick else [100_000])
    for priority in ("direct", "descendants"):
        for n in sizes:
            if priority == "descendants" and n > 10_000:
                continue  # the bitset build is O(n^2 / 64); not a per-placement cost
            build, med, p99, sup = bench_update(n, priority)
            print(
                f"update [{priority:11s}] n={n:>7,}: build {build:6.2f} s, per placement median {med:.3f} ms, "
                f"p99 {p99:.3f} ms (target < 10 ms); one supply event {sup:.1f} ms"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
