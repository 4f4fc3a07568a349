"""Benchmark: wall time of `youbotsim reproduce all` (issue #13's target: 2 minutes or less on 2 cores).

Runs every trial of Tables I-III (fresh output folder, so nothing is reused) and prints the
total wall time and, from the records, the wall time per trial of each experiment.

    MUJOCO_GL=egl .venv/bin/python experiments/benchmarks/bench_reproduce.py --jobs 2 [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from youbotsim.experiments import runner as E
from youbotsim.experiments import stats


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default=None, help="output folder (default: a fresh temporary one)")
    args = p.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_reproduce_"))
    specs = E.specs_for(E.REPRODUCTIONS)
    t0 = time.perf_counter()
    c0 = os.times()
    summary = E.run_trials(specs, out / "records", jobs=args.jobs, desc="reproduce all", force=True)
    wall = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.children_user + c1.children_system) - (c0.children_user + c0.children_system)
    print(f"reproduce all: {len(summary.ran)} trials, {len(summary.failed)} failed, wall {wall:.1f} s "
          f"({wall / 60:.2f} min) with {args.jobs} jobs, CPU {cpu:.1f} s; load average {os.getloadavg()[0]:.1f}")
    for name in ("table1", "table2", "table3"):
        recs = E.load_records(out / "records", name)
        w = stats.summarize([r.get("wall", {}).get("wall_time_s") for r in recs])
        sim = stats.summarize([r.get("runtime_s") for r in recs])
        print(f"  {name}: {w.n} trials, wall per trial {w.mean:.1f} s (sd {w.std:.1f}), simulated {sim.mean:.0f} s")
    print(f"records: {out / 'records'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
