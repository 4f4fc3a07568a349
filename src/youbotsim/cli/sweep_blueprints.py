"""``youbotsim sweep blueprints --count N --seed S --out DIR [--jobs J]``: the generality sweep
(:mod:`youbotsim.experiments.blueprint_sweep`), registered in :mod:`youbotsim.cli.sweep`.

N generated blueprints of mixed kinds (files kept in ``DIR/blueprints/``), random teams of 1-3
per role, plus (unless ``--no-big``) a 40-cube wall for 4 + 4 robots, on the physics; records in
``DIR/records/sweep-blueprints/`` (resumable); table ``DIR/sweep-blueprints.md`` and ``.csv``.
"""

from __future__ import annotations

import argparse
import shlex
import sys

from youbotsim.cli.args import bounded_float, bounded_int, help_with_bound
from youbotsim.limits import SIM_TIME_MAX

#: defaults of the sweep
DEFAULT_COUNT = 40
DEFAULT_SEED = 8000


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags only this sweep takes (the shared ones are added by ``cli/sweep.py``)."""
    p.add_argument("--count", type=bounded_int("blueprints"), default=None, metavar="N",
                   help=help_with_bound(f"blueprints: how many generated blueprints (default {DEFAULT_COUNT})",
                                        "blueprints"))
    p.add_argument("--no-big", dest="big", action="store_false",
                   help="blueprints: leave out the 40-part structure for 4 + 4 robots")
    p.add_argument("--max-time", dest="max_time", type=bounded_float("sim_time"), default=None, metavar="S",
                   help="blueprints: simulated time limit per trial [s] (default 1800; twice that for the "
                        "40-part structure; at least 150 s per part per robot of the scarcer role; > 0, at most "
                        f"{SIM_TIME_MAX:g})")


def run(args: argparse.Namespace) -> int:
    from youbotsim.cli.args import check_bound, check_trial_overrides
    from youbotsim.cli.sweep import sweep_defaults
    from youbotsim.experiments.blueprint_sweep import MAX_TIME, run_blueprint_sweep
    from youbotsim.outputs import check_output_dir
    from youbotsim.skills.params import parse_set_pairs

    pairs = parse_set_pairs(getattr(args, "overrides", []) or [])
    check_trial_overrides(pairs)
    if args.seed is not None:
        check_bound(args.seed, "seed", "--seed")
    check_output_dir(args.out, "--out")  # the blueprints and records: before any is generated
    _, cal = sweep_defaults(protocol=pairs.get("agent.delivery"))  # that protocol's calibration
    cal = tuple(cal) + tuple(pairs.items())
    count = DEFAULT_COUNT if args.count is None else args.count
    seed = DEFAULT_SEED if args.seed is None else args.seed
    command = ("youbotsim sweep " + " ".join(shlex.quote(a) for a in sys.argv[2:])) if sys.argv[1:2] == ["sweep"] \
        else f"youbotsim sweep blueprints --count {count} --seed {seed} --out {args.out}"
    summary, paths = run_blueprint_sweep(
        count, seed, args.out, calibration=cal, big=args.big, max_time=MAX_TIME if args.max_time is None else args.max_time, jobs=args.jobs,
        executor=args.executor, ray_address=args.ray_address, progress=not args.quiet, force=args.force,
        report_only=args.report_only, command=command, states=not args.no_states)
    if summary is not None:
        sys.stdout.write(f"{len(summary.ran)} trials run, {len(summary.skipped)} reused, "
                         f"{len(summary.failed)} failed ({len(summary.crashed)} crashed) in {summary.wall_time:.1f} s\n")
    sys.stdout.write(f"sweep blueprints: {', '.join(str(p) for p in paths)}\n")
    return 0
