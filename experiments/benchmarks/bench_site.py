"""Speed of the site plan (plan only, no physics): ``python experiments/benchmarks/bench_site.py``.

Prints the CPU time of :func:`youbotsim.site.plan.plan_site` for the shipped blueprints
(the 183-part airplane with 4 + 4 robots among them; target under 1 s) and of the
reachability check :func:`youbotsim.site.reach.check_reach` (the trial's start-up check) for
the ones with part models, best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import time

from youbotsim import assets
from youbotsim.blueprint import load_blueprint
from youbotsim.site.plan import plan_site
from youbotsim.site.reach import ReachRobot, check_reach

CASES = (("square", 1, 1), ("tower", 2, 2), ("stairs", 1, 1), ("airplane", 4, 4))


def best_of(fn, repeat: int) -> float:
    """The least CPU time of ``repeat`` calls of ``fn`` [s] (CPU, not wall: the machine may be shared)."""
    out = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        out.append(time.process_time() - t0)
    return min(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    robot = ReachRobot.default()
    for name, na, nd in CASES:
        bp = load_blueprint(assets.blueprint_path(name))
        asm = [f"a{i}" for i in range(na)]
        dlv = [f"d{i}" for i in range(nd)]
        t_plan = best_of(lambda: plan_site(bp, asm, dlv, robot), args.repeat)
        line = f"{name:9s} {len(bp):4d} parts {na}+{nd}: plan_site {t_plan:.3f} s"
        if name != "airplane":  # the airplane's parts have no models (Fig. 2 runs without physics)
            t_reach = best_of(lambda: check_reach(bp, robot), 1)
            line += f", check_reach {t_reach:.2f} s"
        print(line)


if __name__ == "__main__":
    main()
