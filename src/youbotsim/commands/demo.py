"""``youbotsim demo``: the main job of ``make demo``.

Until the physics team exists (issue #5) this is the Fig. 2 reproduction of the paper's
abstract airplane simulation.
"""

from __future__ import annotations

import argparse


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")


def run(args: argparse.Namespace) -> int:
    from youbotsim.commands import figure2

    ns = argparse.Namespace(runs=10, out=args.out, seed=0)
    return figure2.run(ns)
