"""Fit free parameters on Table I only: run the Table I trials for each candidate
value of one parameter and report how close the mean runtime and the utilizations come to the
paper's. The chosen value goes into experiments/calibration.yaml by hand (with this output in
experiments/README.md); Tables II and III are then predicted with it untouched.

Each delivery protocol has its own calibration (calibration.yaml, ``protocols:``): ``--protocol
P`` starts from P's fitted values (default: the file's default protocol) and runs P.

    .venv/bin/python experiments/calibrate.py approach_speed_scale 0.15 0.2 0.25 --trials 3 --out out/calib
    .venv/bin/python experiments/calibrate.py assembly.arm_speed_scale 0.12 0.15 --protocol on_demand --out out/calib
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from youbotsim.experiments import runner as E
from youbotsim.experiments import stats


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("parameter")
    p.add_argument("values", nargs="+")
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--jobs", type=int, default=None)
    p.add_argument("--out", default="out/calib")
    p.add_argument("--set", action="append", default=[], help="other fixed name=value pairs")
    p.add_argument("--protocol", choices=("fetch_first", "on_demand"), default=None,
                   help="delivery protocol: start from its calibration (default: calibration.yaml's default)")
    args = p.parse_args(argv)
    exp = E.load_experiment(E.experiment_path("table1"), protocol=args.protocol)
    tag = f"{args.protocol}-" if args.protocol else ""
    paper = E.load_paper_results()["table1_square"]
    p_rt = stats.summarize([stats.parse_mss(t["runtime"]) for t in paper["trials"]]).mean
    fixed = tuple(tuple(s.split("=", 1)) for s in args.set)
    specs = []
    for v in args.values:
        base = [(k, x) for k, x in exp.overrides if k != args.parameter and k not in dict(fixed)]
        for s in E.trial_specs(exp, args.trials):
            specs.append(dataclasses.replace(s, experiment=f"calib-{tag}{args.parameter}={v}",
                                             overrides=tuple(base) + fixed + ((args.parameter, v),)))
    E.run_trials(specs, Path(args.out) / "records", jobs=args.jobs, desc="calibration")
    print("base: " + " ".join(f"{k}={x}" for k, x in specs[0].overrides))
    print(f"paper: runtime {p_rt:.1f} s, assembly 86.1 %, delivery 64.7 %")
    print("value | runtime mean [s] (n) | vs paper | assembly util % | delivery util % | successes")
    for v in args.values:
        recs = E.load_records(Path(args.out) / "records", f"calib-{tag}{args.parameter}={v}")
        done = [r for r in recs if E.completed(r)]
        rt = stats.summarize([r["runtime_s"] for r in done])
        ua = stats.summarize([x["utilization"] for r in done for x in r["robots"] if x["role"] == "assembly"])
        ud = stats.summarize([x["utilization"] for r in done for x in r["robots"] if x["role"] == "delivery"])
        ok = sum(1 for r in recs if r.get("success"))
        print(f"{v} | {rt.mean:.1f} ({rt.n}) | {100 * (rt.mean / p_rt - 1):+.1f} % | {100 * ua.mean:.1f} | "
              f"{100 * ud.mean:.1f} | {ok}/{len(recs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
