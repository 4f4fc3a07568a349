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

from youbotsim.cli.args import add_state_log_arguments, check_time_span


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_state_log_arguments(p, "FILE.rrd", "the Rerun recording to write")


def run(args: argparse.Namespace) -> int:
    import time

    from youbotsim.outputs import check_output_file
    from youbotsim.trial.statelog import StateLog
    from youbotsim.viz.rerun_export import import_rerun, records, write_rrd

    check_time_span(args)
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
