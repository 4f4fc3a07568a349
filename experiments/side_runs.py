"""Side runs for issue #12 point 4: one of the paper's tables with extra ``--set`` pairs on top
of the default calibration, never a change of either. Prints (and with ``--md`` writes) the
runtime and every reading of "busy" (youbotsim.experiments.busy_readings) beside the paper's.

    python experiments/side_runs.py base table3 --jobs 1 --out out/side --md experiments/results/side_runs/base-table3.md
    python experiments/side_runs.py slow-delivery table3 --set delivery.base_speed=0.5 --jobs 1 --out out/side
    python experiments/side_runs.py base table1 --report-only --out out/repro   # records of a reproduce run
    python experiments/side_runs.py ahead table2 --protocol on_demand --set agent.lookahead=true --jobs 1 --out out/side

Records go to OUT/records/side-TAG-TABLE/ (or, with --report-only and no tag records, the
table's own records under OUT/records/TABLE/, e.g. a `youbotsim reproduce` output).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

from youbotsim.experiments import runner as E
from youbotsim.experiments.busy_readings import side_run_table


def side_specs(table: str, tag: str, extra: Sequence[tuple[str, str]] = (), *, protocol: str | None = None,
               trials: int | None = None, groups: Sequence[str] | None = None,
               blueprint: str | None = None) -> list[E.TrialSpec]:
    """The table's trial specs (its seeds), renamed ``side-TAG-TABLE``, with ``extra`` after the
    calibration's pairs and, if given, another blueprint file."""
    exp = E.load_experiment(E.experiment_path(table), protocol=protocol)
    name = f"side-{tag}-{table}"
    bp = {} if blueprint is None else {"blueprint": E.repo_relative(Path(blueprint).resolve())}
    return [dataclasses.replace(s, experiment=name, overrides=s.overrides + tuple(extra), **bp)
            for s in E.trial_specs(exp, trials) if groups is None or s.group in groups]


def side_report(table: str, tag: str, recs: Sequence[Mapping[str, Any]], groups: Sequence[str] | None = None) -> str:
    """The markdown of a side run: what it added to its protocol's calibration, its blueprint and
    code, then :func:`~youbotsim.experiments.busy_readings.side_run_table`."""
    by_group: dict[str, list] = {}
    for r in recs:
        g = r["spec"]["group"]
        if groups is None or g in groups:
            by_group.setdefault(g, []).append(r)
    commits = sorted({str(r.get("provenance", {}).get("commit")) for r in recs})
    protocols = sorted({str(dict(map(tuple, r["spec"]["overrides"])).get("agent.delivery")) for r in recs})
    # the pairs the records have beyond their protocol's calibration (what the side run added)
    cal = ({tuple(kv) for kv in E.load_experiment(E.experiment_path(table), protocol=protocols[0]).overrides}
           if len(protocols) == 1 and protocols[0] in ("fetch_first", "on_demand") else set())
    added = sorted({tuple(kv) for r in recs for kv in r["spec"]["overrides"]} - cal)
    head = (f"Side run `{tag}` on {table}: calibration `{', '.join(protocols)}` + "
            + (", ".join(f"`{k}={v}`" for k, v in added) or "nothing")
            + "".join(sorted({f"; blueprint `{r['spec']['blueprint']}`" for r in recs}))
            + f"; code {', '.join(commits)}\n\n")
    return head + side_run_table(table, by_group, E.load_paper_results())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("tag", help="name of the side run (its records' experiment is side-TAG-TABLE)")
    p.add_argument("table", choices=("table1", "table2", "table3"))
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="extra pairs after the calibration's (win over it)")
    p.add_argument("--protocol", choices=("fetch_first", "on_demand"), default=None,
                   help="delivery protocol, with its own calibration (default: calibration.yaml's default)")
    p.add_argument("--blueprint", default=None,
                   help="another blueprint file instead of the table's (e.g. a copy with one change)")
    p.add_argument("--trials", type=int, default=None, help="trials per group (default: the config's)")
    p.add_argument("--groups", nargs="+", default=None, help="only these groups (table3: control outage)")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--out", default="out/side")
    p.add_argument("--report-only", action="store_true")
    p.add_argument("--md", default=None, help="also write the table to this file")
    args = p.parse_args(argv)
    extra = tuple(tuple(s.split("=", 1)) for s in args.set)
    if any(len(kv) != 2 for kv in extra):
        p.error("--set takes NAME=VALUE")
    specs = side_specs(args.table, args.tag, extra, protocol=args.protocol, trials=args.trials,
                       groups=args.groups, blueprint=args.blueprint)
    records = Path(args.out) / "records"
    if not args.report_only:
        E.run_trials(specs, records, jobs=args.jobs, desc=specs[0].experiment, states=False)
    recs = E.load_records(records, f"side-{args.tag}-{args.table}") or E.load_records(records, args.table)
    text = side_report(args.table, args.tag, recs, args.groups)
    sys.stdout.write(text)
    if args.md:
        Path(args.md).parent.mkdir(parents=True, exist_ok=True)
        Path(args.md).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
