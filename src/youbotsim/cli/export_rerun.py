"""``youbotsim export-rerun DIR --out FILE.rrd``: a recorded trial as a Rerun recording, from its
state log (``DIR/states.npz`` or a ``.states.npz`` file) without running the physics again:
every body's world pose over simulated time, the geometry once, each robot's activity as a
text log, placements and handoffs as events with markers in the 3D scene
(:mod:`youbotsim.viz.rerun_export`). Open it with ``rerun FILE.rrd`` and scrub the
``sim_time`` timeline, looking from any angle.

Needs the optional extra ``rerun`` (``pip install 'youbotsim[rerun]'``); without it: one line,
exit code 2.

Examples::

    youbotsim export-rerun out/t --out out/t/trial.rrd
    youbotsim export-rerun out/t --out out/t/clip.rrd --from 100 --to 200
"""

from __future__ import annotations

import argparse

from youbotsim.cli.args import bounded_float


def _seconds(text: str) -> float:
    return bounded_float("sim_time", low_open=False)(text)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", metavar="DIR", help="a trial's folder (holding states.npz) or a .states.npz file")
    p.add_argument("--out", required=True, metavar="FILE.rrd", help="the Rerun recording to write")
    p.add_argument("--from", dest="t_from", type=_seconds, default=0.0, metavar="S",
                   help="start [s of simulated time] (default 0)")
    p.add_argument("--to", dest="t_to", type=_seconds, default=None, metavar="S",
                   help="end [s] (default: the end of the trial)")


def run(args: argparse.Namespace) -> int:
    import time

    from youbotsim.errors import ConfigError
    from youbotsim.outputs import check_output_file
    from youbotsim.trial.statelog import StateLog
    from youbotsim.viz.rerun_export import import_rerun, records, write_rrd

    if args.t_to is not None and args.t_to < args.t_from:
        raise ConfigError("--to", None, f"must not be before --from ({args.t_from:g} s), got {args.t_to:g}")
    check_output_file(args.out, "--out", ".rrd")
    log = StateLog.load(args.log)
    import_rerun()  # the inputs first, then the extra
    t0 = time.perf_counter()
    recs = records(log, args.t_from, args.t_to)
    path = write_rrd(recs, args.out, name=f"youbotsim-{log.meta.get('blueprint', 'trial')}")
    size = path.stat().st_size
    print(f"wrote {path}: {len(recs)} records ({sum(r.kind == 'transform' for r in recs)} body poses), "
          f"{size / 1e6:.2f} MB in {time.perf_counter() - t0:.1f} s wall; open it with: rerun {path}")
    return 0
