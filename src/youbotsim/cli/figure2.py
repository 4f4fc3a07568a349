"""``youbotsim figure2``: the paper's Fig. 2 on the abstract simulator (no physics).

A thin shell over :mod:`youbotsim.experiments.figure2`: parses the flags, runs the experiment,
writes ``figure2.json``, ``figure2_raw.json``, ``figure2.csv`` and ``figure2.png`` into
``--out`` and prints the completion times and the paper's claims checked.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from youbotsim import assets
from youbotsim.cli.args import check_bound, help_with_bound, integer, path_text
from youbotsim.errors import ConfigError


def add_arguments(p: argparse.ArgumentParser) -> None:
    # bounds checked in run (ConfigError, exit 2), so that demo's call of run meets them too
    p.add_argument("--runs", type=integer, default=10, metavar="N",
                   help=help_with_bound("runs per algorithm (default: 10)", "runs"))
    p.add_argument("--out", default="out/figure2", help="output folder (default: out/figure2)")
    p.add_argument("--seed", type=integer, default=0, metavar="S",
                   help=help_with_bound("seed of the first run (default: 0)", "seed"))
    p.add_argument("--priority", default="direct", help="f of eq. (2): direct, descendants or a policy of your own, FILE.py:FUNCTION (default: direct)")
    p.add_argument("--blueprint", type=path_text, default=None, help="blueprint file or shipped name (default: the shipped airplane)")


def _blueprint_path(arg: str | None) -> Path:
    from youbotsim.experiments.figure2 import BLUEPRINT

    if arg:
        return assets.find_blueprint(arg)  # a file, or a shipped name as everywhere else
    return assets.blueprint_path(BLUEPRINT)


def run(args: argparse.Namespace) -> int:
    """Run Fig. 2 as the flags say; print the summary and the files written."""
    from youbotsim.blueprint import load_blueprint
    from youbotsim.experiments.figure2 import run_figure2, write_figure2
    from youbotsim.outputs import check_output_dir
    from youbotsim.scheduling.ordering import resolve_priority

    runs = int(args.runs)
    check_bound(runs, "runs", "--runs")
    seed = int(getattr(args, "seed", 0) or 0)
    check_bound(seed, "seed", "--seed")
    priority = getattr(args, "priority", "direct") or "direct"
    try:
        resolve_priority(priority)
    except ConfigError as exc:
        raise ConfigError("--priority", None, f"{priority!r}: {exc.message}") from None
    bp = load_blueprint(_blueprint_path(getattr(args, "blueprint", None)))
    check_output_dir(args.out, "--out")  # before the runs: never run them only to lose them
    fig = run_figure2(bp, runs, seed, priority)
    written = write_figure2(fig, args.out)

    o, s = fig.summary["original"], fig.summary["supply_aware"]
    print(
        f"figure2: {runs} runs per algorithm; completion original {o['completion_time_mean']:.1f} ± {o['completion_time_sd']:.1f}, "
        f"supply-aware {s['completion_time_mean']:.1f} ± {s['completion_time_sd']:.1f} steps"
    )
    for c in fig.claims.values():
        print(f"  {'yes' if c['holds'] else 'NO '}  {c['claim']}: {c['ours']}")
    for f in written:
        print(f"wrote {f}")
    return 0
