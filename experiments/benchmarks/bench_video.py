"""Benchmark: what the state log costs a trial, how big it is, and how fast videos render from it.

1. One trial (default: the tower, 2 + 2, seed 0) with the state log: the CPU time spent in
   :meth:`StateLogger.append` (each call timed) as a share of the trial's CPU time, the
   log's size on disk, and the samples and events it holds. The trial's record is compared
   with the same trial run without the log (``--no-compare`` skips that second trial).
2. Rendering from the log: frames per wall second at ``--size`` for each camera in
   ``--cameras`` over ``--frames`` frames spread over the trial (``--jobs 1``), and with
   ``--jobs J`` for the overview.

Usage::

    .venv/bin/python experiments/benchmarks/bench_video.py [--blueprint tower] [--assembly 2]
        [--delivery 2] [--seed 0] [--frames 60] [--size 1280x720] [--jobs 2] [--out DIR]

Figures are in README.md (Videos).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def _trial(args: argparse.Namespace, log: bool) -> tuple[object, float, float]:
    from youbotsim import assets
    from youbotsim.trial.config import TrialConfig
    from youbotsim.trial.loop import Trial
    from youbotsim.trial.statelog import StateLogger

    spent = [0.0]
    original = StateLogger.append

    def timed(self, world):  # type: ignore[no-untyped-def]
        t0 = time.process_time()
        original(self, world)
        spent[0] += time.process_time() - t0

    StateLogger.append = timed  # type: ignore[method-assign]
    try:
        cfg = TrialConfig(str(assets.find_blueprint(args.blueprint)), n_assembly=args.assembly,
                          n_delivery=args.delivery, seed=args.seed)
        trial = Trial(cfg, log_states=log)
        c0 = time.process_time()
        trial.run()
        cpu = time.process_time() - c0
    finally:
        StateLogger.append = original  # type: ignore[method-assign]
    return trial, cpu, spent[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blueprint", default="tower")
    ap.add_argument("--assembly", type=int, default=2)
    ap.add_argument("--delivery", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--cameras", default="overview,auto,follow:youbot0,grid")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=None, help="keep states.npz and record.json here")
    ap.add_argument("--no-compare", action="store_true")
    ap.add_argument("--log", default=None, help="skip the trial: render from this state log")
    args = ap.parse_args()
    from youbotsim.trial.statelog import StateLog
    from youbotsim.viz.replay_video import VideoSpec, render_video

    out = Path(args.out or tempfile.mkdtemp(prefix="bench_video_"))
    if args.log:
        _render(args, StateLog.load(args.log), Path(args.log), out)
        return
    trial, cpu, in_log = _trial(args, True)
    rec = trial.record  # type: ignore[attr-defined]
    log = trial.state_log  # type: ignore[attr-defined]
    path = log.save(out / "states.npz")
    rec.write(out / "record.json")
    print(f"trial {args.blueprint} {args.assembly}+{args.delivery} seed {args.seed}: "
          f"{'success' if rec.success else rec.failure}, {trial.world.t:.1f} s simulated, "  # type: ignore[attr-defined]
          f"{cpu:.1f} s CPU; StateLogger.append {in_log:.2f} s CPU = {100 * in_log / cpu:.2f} % of the trial")
    print(f"state log {path}: {path.stat().st_size / 1e6:.2f} MB, {len(log.t)} samples x {log.qpos.shape[1]} "
          f"qpos, {len(log.events)} events")
    if not args.no_compare:
        plain, cpu0, _ = _trial(args, False)
        a, b = rec.to_dict(), plain.record.to_dict()  # type: ignore[attr-defined]
        a.pop("wall"), b.pop("wall")
        same = json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
        print(f"without the log: {cpu0:.1f} s CPU; records identical (apart from wall): {same}")
    _render(args, log, path, out)


def _cpu() -> float:
    """CPU time of this process and its finished children (the ffmpeg encoder) [s]."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _render(args: argparse.Namespace, log: object, path: Path, out: Path) -> None:
    from youbotsim.viz.replay_video import VideoSpec, render_video

    w, h = (int(v) for v in args.size.split("x"))
    step = max(log.duration / args.frames, 1e-3)  # type: ignore[attr-defined]
    for cam in args.cameras.split(","):
        spec = VideoSpec(width=w, height=h, camera=cam, fps=1.0 / step)
        if not cam:
            continue
        c0 = _cpu()
        res = render_video(path, out / f"bench_{cam.replace(':', '_')}.mp4", spec)
        cpu = _cpu() - c0
        print(f"render {cam:16s} {w}x{h}, jobs 1: {res.frames} frames in {res.wall_s:.1f} s = "
              f"{res.fps_wall:.2f} frames/s; CPU {cpu / res.frames:.3f} s a frame (this process + ffmpeg)")
    if args.jobs > 1:
        spec = VideoSpec(width=w, height=h, fps=1.0 / step)
        res = render_video(path, out / "bench_jobs.mp4", spec, jobs=args.jobs)
        print(f"render overview         {w}x{h}, jobs {args.jobs}: {res.frames} frames in {res.wall_s:.1f} s = "
              f"{res.fps_wall:.2f} frames/s")


if __name__ == "__main__":
    main()
