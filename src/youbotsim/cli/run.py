"""``youbotsim run BLUEPRINT``: one assembly trial of the decentralized team on the physics.

A thin shell over :func:`youbotsim.make`: ``BLUEPRINT`` is a shipped name (``square``) or a
file. Writes ``DIR/record.json`` (schema: :mod:`youbotsim.trial.record`), the state log
``DIR/states.npz`` (:mod:`youbotsim.trial.statelog`; ``--no-states`` skips it) and, with
``--video``, ``DIR/trial.mp4`` rendered from that log (as ``youbotsim video DIR`` renders it).
Prints one line with the outcome. Exit code 0 when the structure was
completed and stands, 1 when the trial failed, 2 on bad input.

Examples::

    youbotsim run square --assembly 1 --delivery 1 --seed 0 --out out/sq
    youbotsim run tower --assembly 2 --delivery 2 --fail youbot3@120 --out out/t
    youbotsim run stairs --supply red_cube:out_after_first_placed,return+180 --out out/st
    youbotsim run square --set grip_force=2 --set network.latency_s=0.5 --out out/x
    youbotsim run blueprints/square.yaml --set assembly.arm_speed_scale=0.3 --out out/slow_assembler
"""

from __future__ import annotations

import argparse
from pathlib import Path

from youbotsim.cli.args import bounded_float, bounded_int, help_with_bound, path_text
from youbotsim.limits import SIM_TIME_MAX

#: the state log's name in DIR (:data:`youbotsim.trial.statelog.LOG_NAME`; not imported here:
#: building the command line imports every command module)
LOG_NAME = "states.npz"

_robots = bounded_int("robots_per_role")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("blueprint", type=path_text, help="shipped blueprint name (square, tower, ...) or blueprint file")
    p.add_argument("--assembly", type=_robots, default=1, metavar="N",
                   help=help_with_bound("assembly robots (default 1)", "robots_per_role"))
    p.add_argument("--delivery", type=_robots, default=1, metavar="M",
                   help=help_with_bound("delivery robots (default 1)", "robots_per_role"))
    p.add_argument("--seed", type=bounded_int("seed"), default=0, metavar="S",
                   help=help_with_bound("the trial's seed (default 0)", "seed"))
    p.add_argument("--out", required=True, metavar="DIR", help="output folder for record.json (and trial.mp4)")
    p.add_argument("--video", action="store_true",
                   help="also write DIR/trial.mp4, rendered from the state log (the overview camera, labels, "
                        "events; youbotsim video DIR renders other views); without it an earlier trial's "
                        "DIR/trial.mp4 is removed")
    p.add_argument("--no-states", action="store_true",
                   help="do not write the state log DIR/states.npz (without it no video can be made later); "
                        "an earlier trial's DIR/states.npz is removed")
    p.add_argument(
        "--supply", action="append", default=[], metavar="TYPE:EVENTS",
        help="supply change, e.g. red_cube:out_after_first_placed,return+180 "
             "(events: out@T, out_after_first_placed, return@T, return+S, N@T); repeatable",
    )
    p.add_argument("--fail", action="append", default=[], metavar="ROBOT@SECONDS",
                   help="robot (name like youbot3, or index) stops dead at that simulated time; repeatable")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="overrides",
                   help="skill parameter (for every robot, or assembly.X / delivery.X for one role), "
                        "localization.X, network.X, agent.X or trial.X; repeatable. A run uses the "
                        "defaults (agent.delivery=on_demand, no calibration); the reproductions use "
                        "experiments/calibration.yaml (fetch_first and its fit)")
    p.add_argument("--max-time", type=bounded_float("sim_time"), default=None, metavar="S",
                   help=f"simulated time limit [s] (default 1800, or 150 per part per robot of the "
                        f"scarcer role if more; > 0, at most {SIM_TIME_MAX:g})")


def run(args: argparse.Namespace) -> int:
    import sys

    import youbotsim as ys
    from youbotsim.cli.args import check_trial_overrides, physical_blueprint
    from youbotsim.cli.progress import run_with_progress
    from youbotsim.errors import ConfigError
    from youbotsim.outputs import check_output_dir, check_output_file
    from youbotsim.skills.params import parse_set_pairs

    out = Path(args.out)
    pairs = parse_set_pairs(args.overrides)
    check_trial_overrides(pairs)
    # before the trial is built (it builds the scene): what the physics can hold, where it writes
    physical_blueprint(args.blueprint, args.assembly + args.delivery)
    check_output_dir(args.out, "--out")  # the text given: an empty --out is refused, not read as "."
    check_output_file(out / "record.json", "--out")
    check_output_file(out / "trial.mp4", "--out", ".mp4")  # written, or (no --video) an earlier one removed
    if args.video:  # a GL backend that cannot render: said now, not after the trial
        from youbotsim.viz.gl import check_gl_backend

        check_gl_backend()
    check_output_file(out / LOG_NAME, "--out", ".npz")  # written, or (--no-states) an earlier one removed
    try:
        trial = ys.make(args.blueprint, assembly=args.assembly, delivery=args.delivery, seed=args.seed,
                        supply=args.supply, failures=args.fail, params=pairs,
                        max_time=args.max_time, log_states=args.video or not args.no_states)
    except ConfigError as exc:
        if exc.source != "params":
            raise
        raise ConfigError("--set", exc.key, exc.message) from None
    rec = run_with_progress(trial, f"run {trial.blueprint.name}")
    if args.no_states:  # a state log of an earlier trial must not sit beside this record
        (out / LOG_NAME).unlink(missing_ok=True)
    if not args.video:  # nor its video
        (out / "trial.mp4").unlink(missing_ok=True)
    rec.write(out / "record.json")
    states = video = ""
    if trial.state_log is not None and not args.no_states:
        trial.state_log.save(out / LOG_NAME)
        states = f"; states {out / LOG_NAME}"
    if args.video and trial.state_log is not None:
        from youbotsim.viz.replay_video import VideoSpec, render_video

        cfg = trial.config
        res = render_video(trial.state_log, out / "trial.mp4", VideoSpec(
            width=cfg.video_size[0], height=cfg.video_size[1], fps=cfg.video_fps, speed=cfg.video_speed),
            progress=True)
        video = f"; video {res.path} ({res.frames} frames)"
    util = ", ".join(f"{r.name} ({r.role}) {100 * r.utilization:.1f} %" for r in rec.robots)
    h = rec.handoffs
    status = "success" if rec.success else f"failure: {rec.failure}"
    sys.stdout.write(
        f"{trial.blueprint.name} {args.assembly}+{args.delivery} seed {args.seed}: {status}; "
        f"runtime {rec.runtime_s:.1f} s; handoffs {h.successes}/{h.attempts}; utilization {util}; "
        f"record {out / 'record.json'}{states}{video}\n"
    )
    return 0 if rec.success else 1
