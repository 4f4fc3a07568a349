"""``youbotsim reproduce NAME --out DIR``: the paper's tables and Fig. 6, side by side with ours.

NAME is one of ``table1``, ``table2``, ``table3``, ``handoffs``, ``fig6``, ``outage_return``
(Table III's claim over a range of return times; not part of ``all``) or ``all``. The trials
of each experiment (``experiments/NAME.yaml``) run in a process pool with a progress bar; each
trial's record is written to ``DIR/records/<experiment>/<trial>.json`` as it finishes, and a
run started again does only the missing trials. Then ``DIR/NAME.md`` and ``DIR/NAME.csv`` are
derived from the records (``fig6`` also writes ``DIR/fig6.png``). ``--report-only`` rebuilds
the tables without running anything.

``--protocol P`` runs the delivery protocol P (``agent.delivery``) with P's own calibration
(``experiments/calibration.yaml`` holds one per protocol, each fitted on Table I alone); without
it, the file's ``default``. The records carry the protocol in their spec, so give each protocol
its own ``--out`` (a run into a folder made with the other protocol reruns every trial).

Examples::

    youbotsim reproduce table1 --out out/repro
    youbotsim reproduce all --out out/repro --jobs 2
    youbotsim reproduce table3 --out out/repro --trials 1
    youbotsim reproduce table2 --out out/repro-on_demand --protocol on_demand
    youbotsim reproduce table2 --out out/repro --executor ray --ray-address auto
"""

from __future__ import annotations

import argparse

from youbotsim.cli.args import bounded_int, help_with_bound, int_at_least
from youbotsim.errors import ConfigError

_positive_int = int_at_least(1)

#: the delivery protocols (``youbotsim.team.agent.DELIVERY_MODES``, not imported: the CLI starts light)
DELIVERY_PROTOCOLS = ("fetch_first", "on_demand")
NAMES = ("table1", "table2", "table3", "handoffs", "fig6", "outage_return", "all")


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """``--jobs``, ``--executor``, ``--ray-address``, ``--force``, ``--quiet``, ``--no-states``
    (shared with sweep)."""
    p.add_argument("--jobs", type=bounded_int("jobs"), default=None, metavar="J",
                   help=help_with_bound("trials run at once in local worker processes (default: all cores)", "jobs"))
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local process pool (default) or a Ray cluster")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="passed to ray.init(address=...) (default: start a local Ray)")
    p.add_argument("--force", action="store_true", help="rerun trials that already have a record")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-states", action="store_true",
                   help="do not keep each trial's state log (records/<experiment>/<trial>.states.npz, about "
                        "0.5-2 MB a trial, what youbotsim video renders); for large sweeps")


def check_executor(args: argparse.Namespace) -> None:
    """``--executor ray`` needs Ray installed: say so before anything starts.

    Raises:
        ConfigError: Ray is not installed.
    """
    import importlib.util

    if getattr(args, "executor", "local") == "ray" and importlib.util.find_spec("ray") is None:
        raise ConfigError("--executor", "ray", "Ray is not installed (pip install 'ray[default]'); "
                          "use --executor local")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", choices=NAMES, metavar="NAME", help="one of " + ", ".join(NAMES))
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (records/ and the tables)")
    p.add_argument("--trials", type=bounded_int("trials"), default=None, metavar="N",
                   help=help_with_bound("trials per group instead of the config's number (the first N, same seeds)",
                                        "trials"))
    p.add_argument("--protocol", choices=DELIVERY_PROTOCOLS, default=None,
                   help="delivery protocol (agent.delivery), run with its own calibration fitted on Table I "
                        "(default: the default of experiments/calibration.yaml)")
    p.add_argument("--report-only", action="store_true", help="only derive the tables from existing records")
    add_executor_arguments(p)


def run(args: argparse.Namespace) -> int:
    import shlex
    import sys
    from pathlib import Path

    from youbotsim.experiments.config import REPRODUCTIONS, specs_for
    from youbotsim.experiments.pool import run_trials
    from youbotsim.experiments.reports import build_report
    from youbotsim.outputs import check_output_dir

    names = list(REPRODUCTIONS) if args.name == "all" else [args.name]
    out = Path(args.out)
    command = "youbotsim reproduce " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if len(sys.argv) > 2 else ""
    if not command.startswith("youbotsim reproduce " + args.name):
        command = (f"youbotsim reproduce {args.name} --out {args.out}" + (f" --trials {args.trials}" if args.trials else "")
                   + (f" --protocol {args.protocol}" if args.protocol else ""))
    specs = specs_for(names, args.trials, protocol=args.protocol)  # validates every config before anything runs
    if not args.report_only:
        check_executor(args)
    check_output_dir(args.out, "--out")  # records and tables: before any trial runs
    if not args.report_only:
        summary = run_trials(specs, out / "records", jobs=args.jobs, executor=args.executor,
                             ray_address=args.ray_address, progress=not args.quiet, desc=args.name,
                             force=args.force, states=not args.no_states)
        sys.stdout.write(f"{len(summary.ran)} trials run, {len(summary.skipped)} reused, "
                         f"{len(summary.failed)} failed ({len(summary.crashed)} crashed) in {summary.wall_time:.1f} s\n")
    if args.report_only:  # a mistyped --out would otherwise give empty tables without a word
        from youbotsim.experiments.records import record_path

        missing = [s for s in specs if not record_path(out / "records", s).is_file()]
        if len(missing) == len(specs):
            sys.stderr.write(f"youbotsim reproduce: warning: {out / 'records'} holds none of the {len(specs)} "
                             "records these tables are made from: every figure reads 'not measured' (run without "
                             "--report-only to make them)\n")
        elif missing:
            sys.stderr.write(f"youbotsim reproduce: warning: {len(missing)} of the {len(specs)} records are missing "
                             f"from {out / 'records'} (e.g. {missing[0].experiment}/{missing[0].trial}): the tables "
                             "leave them out\n")
    for name in names:
        report = build_report(name, out, trials=args.trials, command=command, protocol=args.protocol)
        met = [r["metric"] + (f" ({r['group']})" if r.get("group") else "") for r in report.rows
               if r.get("met") == "yes" and r.get("group") != "paper"]
        missed = [r["metric"] + (f" ({r['group']})" if r.get("group") else "") for r in report.rows if r.get("met") == "no"]
        unmeasured = [r for r in report.rows if r.get("target") and r.get("met") == "" and not r.get("ours_n")]
        targets = (f"; targets met {len(met)}, missed {len(missed)}" + (f" ({', '.join(missed)})" if missed else "")
                   + (f", not measured {len(unmeasured)} (no completed trial)" if unmeasured else ""))
        sys.stdout.write(f"{name}: {out / (name + '.md')}, {out / (name + '.csv')}"
                         + "".join(f", {f}" for f in report.files) + (targets if met or missed or unmeasured else "") + "\n")
    return 0
