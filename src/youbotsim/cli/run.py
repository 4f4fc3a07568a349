"""``youbotsim run BLUEPRINT``: one assembly trial of the decentralized team on the physics.

Writes ``DIR/record.json`` (schema: :mod:`youbotsim.trial.record`) and, with ``--video``,
``DIR/trial.mp4``. Prints one line with the outcome. Exit code 0 when the structure was
completed and stands, 1 when the trial failed, 2 on bad input.

Examples::

    youbotsim run blueprints/square.yaml --assembly 1 --delivery 1 --seed 0 --out out/sq
    youbotsim run blueprints/tower.yaml --assembly 2 --delivery 2 --fail youbot3@120 --out out/t
    youbotsim run blueprints/stairs.yaml --supply red_cube:out_after_first_placed,return+180 --out out/st
    youbotsim run blueprints/square.yaml --set grip_force=2 --set network.latency_s=0.5 --out out/x
    youbotsim run blueprints/square.yaml --set assembly.arm_speed_scale=0.3 --out out/slow_assembler
"""

from __future__ import annotations

import argparse
from pathlib import Path

from youbotsim.cli.args import int_at_least

_positive_int = int_at_least(1)
_seed = int_at_least(0)


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds > 0, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number of seconds > 0, got {text!r}")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("blueprint", help="blueprint file (e.g. blueprints/tower.yaml)")
    p.add_argument("--assembly", type=_positive_int, default=1, metavar="N", help="assembly robots (default 1)")
    p.add_argument("--delivery", type=_positive_int, default=1, metavar="M", help="delivery robots (default 1)")
    p.add_argument("--seed", type=_seed, default=0, metavar="S", help="the trial's seed (default 0)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder for record.json (and trial.mp4)")
    p.add_argument("--video", action="store_true", help="also write DIR/trial.mp4 (the whole scene from above, sim time shown)")
    p.add_argument(
        "--supply", action="append", default=[], metavar="TYPE:EVENTS",
        help="supply change, e.g. red_cube:out_after_first_placed,return+180 "
             "(events: out@T, out_after_first_placed, return@T, return+S, N@T); repeatable",
    )
    p.add_argument("--fail", action="append", default=[], metavar="ROBOT@SECONDS",
                   help="robot (name like youbot3, or index) stops dead at that simulated time; repeatable")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="overrides",
                   help="skill parameter (for every robot, or assembly.X / delivery.X for one role), "
                        "localization.X, network.X, agent.X or trial.X; repeatable")
    p.add_argument("--max-time", type=_positive_float, default=None, metavar="S",
                   help="simulated time limit [s] (default 1800)")


def run(args: argparse.Namespace) -> int:
    import sys

    from youbotsim.blueprint import load_blueprint
    from youbotsim.skills.params import parse_set_pairs
    from youbotsim.trial.runner import TrialConfig, parse_failure, parse_supply, resolve_parameters, run_trial

    bp_path = Path(args.blueprint)
    blueprint = load_blueprint(bp_path)  # BlueprintError: one line, exit 2
    names = tuple(f"youbot{i}" for i in range(args.assembly + args.delivery))
    supply = tuple(r for text in args.supply for r in parse_supply(text, blueprint))
    failures = tuple(parse_failure(text, names) for text in args.fail)
    pairs = tuple(parse_set_pairs(args.overrides).items())
    kwargs = {} if args.max_time is None else {"max_time": float(args.max_time)}
    config = TrialConfig(str(bp_path), args.assembly, args.delivery, args.seed, supply, failures, pairs, **kwargs)
    resolve_parameters(config)  # bad --set values: one line, exit 2, before anything runs
    out = Path(args.out)
    rec = run_trial(config, out, video=args.video)
    util = ", ".join(f"{r['name']} ({r['role']}) {100 * r['utilization']:.1f} %" for r in rec["robots"])
    h = rec["handoffs"]
    status = "success" if rec["success"] else f"failure: {rec['failure']}"
    sys.stdout.write(
        f"{blueprint.name} {args.assembly}+{args.delivery} seed {args.seed}: {status}; "
        f"runtime {rec['runtime_s']:.1f} s; handoffs {h['successes']}/{h['attempts']}; utilization {util}; "
        f"record {out / 'record.json'}\n"
    )
    return 0 if rec["success"] else 1
