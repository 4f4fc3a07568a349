"""``youbotsim demo``: the main job of ``make demo``.

Runs the paper's square (Table I's setting: 1 assembly + 1 delivery robot) on the physics,
headlessly, and writes the trial's ``record.json`` and ``trial.mp4``; then the abstract
simulator's Fig. 2 reproduction (``--no-figure2`` skips it).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from youbotsim.cli.args import check_bound, help_with_bound, integer


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    p.add_argument("--seed", type=integer, default=0, metavar="S",
                   help=help_with_bound("trial seed (default: 0)", "seed"))
    p.add_argument("--no-video", action="store_true", help="skip the video (faster)")
    p.add_argument("--no-figure2", action="store_true", help="skip the Fig. 2 reproduction")


def run(args: argparse.Namespace) -> int:
    import youbotsim as ys
    from youbotsim.cli import figure2
    from youbotsim.cli.progress import run_with_progress
    from youbotsim.outputs import check_output_dir, check_output_file

    check_bound(args.seed, "seed", "--seed")
    out = check_output_dir(args.out, "--out")  # an empty --out is refused, not read as "."
    for folder in (out, out / "square", out / "figure2"):  # before the trial: never lose its record
        check_output_dir(folder, "--out")
    check_output_file(out / "square" / "record.json", "--out")
    if not args.no_video:
        check_output_file(out / "square" / "trial.mp4", "--out", ".mp4")
    print(f"square, 1 assembly + 1 delivery robot, seed {args.seed} (physics; takes a few minutes "
          "with video)", flush=True)
    video = None if args.no_video else out / "square" / "trial.mp4"
    record = run_with_progress(ys.make("square", assembly=1, delivery=1, seed=args.seed, video=video), "demo square")
    record.write(out / "square" / "record.json")
    ok = "success" if record.success else f"failure: {record.failure}"
    print(f"  {ok}; runtime {record.runtime_s:.1f} s simulated")
    print(f"  wrote {out / 'square' / 'record.json'}")
    if not args.no_video:
        print(f"  wrote {out / 'square' / 'trial.mp4'}")
    if not args.no_figure2:
        print("Fig. 2: the airplane in the abstract simulator, 10 + 10 runs", flush=True)
        figure2.run(argparse.Namespace(runs=10, out=str(out / "figure2"), seed=0))
    return 0 if record.success else 1
