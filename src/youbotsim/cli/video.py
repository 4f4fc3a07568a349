"""``youbotsim video DIR --out FILE.mp4``: a video of a recorded trial, re-rendered from its
state log (``DIR/states.npz``, written by ``youbotsim run``; or an experiment's
``records/<experiment>/<trial>.states.npz``) without running the physics again.

Examples::

    youbotsim video out/t --out out/t/overview.mp4
    youbotsim video out/t --out out/t/handoffs.mp4 --camera auto --from 100 --to 200
    youbotsim video out/t --out out/t/y0.mp4 --camera follow:youbot0 --size 960x540 --fps 10
    youbotsim video out/t --out out/t/grid.mp4 --camera grid --jobs 2
"""

from __future__ import annotations

import argparse
import re

from youbotsim.cli.args import add_state_log_arguments, bounded_float, bounded_int, check_time_span, help_with_bound


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d{1,4})x(\d{1,4})", text.strip().lower())
    if not m:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x720, got {text[:40]!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if w % 2 or h % 2 or not (16 <= w <= 1920 and 16 <= h <= 1080):
        raise argparse.ArgumentTypeError(f"expected even numbers from 16x16 to 1920x1080, got {text!r}")
    return w, h


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_state_log_arguments(p, "FILE.mp4", "the video to write", span=" of the clip")
    p.add_argument("--camera", default="overview", metavar="VIEW",
                   help="overview (the whole site, default), auto (overview + a close-up of the running "
                        "handoff or placement), follow:ROBOT (e.g. follow:youbot2), grid (overview + each robot)")
    p.add_argument("--size", type=_size, default=(1280, 720), metavar="WxH",
                   help="frame size [px] (default 1280x720; even, at most 1920x1080)")
    p.add_argument("--fps", type=bounded_float("fps"), default=5.0, metavar="F",
                   help=help_with_bound("frames per simulated second (default 5; the log has 20)", "fps", low_open=True))
    p.add_argument("--speed", type=bounded_float("speed"), default=6.0, metavar="X",
                   help=help_with_bound("playback speed relative to simulated time (default 6: the file plays "
                                        "fps x speed frames a second)", "speed", low_open=True))
    p.add_argument("--jobs", type=bounded_int("jobs"), default=1, metavar="J",
                   help=help_with_bound("processes rendering chunks in parallel (default 1)", "jobs"))
    p.add_argument("--msaa", type=int, choices=(0, 2, 4, 8), default=0,
                   help="anti-aliasing samples (default 0, the fastest)")
    p.add_argument("--shadows", action="store_true", help="draw shadows (about 5x slower on the CPU)")
    p.add_argument("--no-overlay", action="store_true", help="no labels, clock or events")


def run(args: argparse.Namespace) -> int:
    from youbotsim.outputs import check_output_file
    from youbotsim.trial.statelog import StateLog
    from youbotsim.viz.replay_video import VideoSpec, check_spec, render_video

    check_output_file(args.out, "--out", ".mp4")
    log = StateLog.load(args.log)
    check_time_span(args)
    w, h = args.size
    spec = check_spec(VideoSpec(width=w, height=h, fps=args.fps, speed=args.speed, camera=args.camera,
                                t_from=args.t_from, t_to=args.t_to, multisamples=args.msaa,
                                shadows=args.shadows, overlay=not args.no_overlay), log)
    res = render_video(log if args.jobs == 1 else args.log, args.out, spec, jobs=args.jobs, progress=True)
    print(f"wrote {res.path}: {res.frames} frames ({spec.t_from:.1f} .. {spec.t_to:.1f} s simulated, "
          f"{spec.camera}, {w}x{h}) in {res.wall_s:.1f} s wall ({res.fps_wall:.1f} frames a second, "
          f"{args.jobs} job{'s' if args.jobs > 1 else ''})")
    return 0
