"""Benchmark: the global planner replayed on the calls of real trials, checked bit for bit.

Captures every :func:`~youbotsim.motion.navigation.planner.plan_path` call the navigators make
in the trials (tower 2+2 seed 0 by default; ``--trials`` adds square 1+1 and stairs 1+1 with
the cache outage the digest uses): the cost map it planned on, start, goal, the other robots,
the parameters, and what it returned (waypoints, cells, cost, expansions, or the error's
text). The capture goes to a pickle (``--calls``, default under /tmp; made on demand when the
file is missing or ``--capture`` is given) that holds the cost maps as plain arrays, so any
version of the package can replay it.

Replay: the cost maps are rebuilt (one object per map of the trial, shared by its calls in
their order, as the navigators share theirs), then every call is planned again, each timed by
CPU (``time.process_time``), ``--repeats`` times over fresh maps (a cache inside a version
only helps within one pass, as in a trial). Every result must equal the captured one to the
last bit (float ``==`` on every waypoint coordinate and the cost, the same cells and
expansions, the same error text); a mismatch is reported and the exit status is 1.

``--compare LABEL=SRC ...`` replays each version in its own process (``PYTHONPATH`` = its
``src``), ``--rounds`` times in turn (the machine is shared: side by side in one run), and
prints one table: total CPU over the calls (the fastest pass of each round), CPU per plan
(median, 90th percentile, largest), and whether every result matched.

Usage::

    .venv/bin/python experiments/benchmarks/bench_planner.py [--trials tower] [--repeats 3]
        [--calls /tmp/youbotsim_planner_calls.pkl] [--capture] [--top 10]
    .venv/bin/python experiments/benchmarks/bench_planner.py --rounds 3 \\
        --compare before=/tmp/planner_before/src --compare after=src

Measured figures are in ``experiments/benchmarks/README.md`` (Planner (session 8)).
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import statistics
import sys
import time
from typing import Any

from _side_by_side import print_table, run_json


#: the trials whose plans are captured: name -> (blueprint, assembly, delivery, supply)
TRIALS = {
    "tower": ("tower", 2, 2, None),
    "square": ("square", 1, 1, None),
    "stairs": ("stairs", 1, 1, "red_cube:out_after_first_placed,return+180"),
}
DEFAULT_CALLS = "/tmp/youbotsim_planner_calls.pkl"


def _map_state(cm: Any) -> dict[str, Any]:
    """A cost map as plain values (no class of the package), enough to rebuild it."""
    return {
        "x_min": cm.x_min, "y_min": cm.y_min, "nx": cm.nx, "ny": cm.ny,
        "resolution": cm.resolution, "robot_radius": cm.robot_radius,
        "cost": cm.cost.copy(), "lethal": cm.lethal.copy(),
        "zones": [(z.name, z.center, z.half_extents, z.yaw, z.cost) for z in cm.zones],
    }


def _result(path: Any) -> dict[str, Any]:
    return {"waypoints": path.waypoints, "cells": path.cells, "cost": path.cost,
            "expansions": path.expansions}


def capture(trials: list[str], seed: int = 0) -> dict[str, Any]:
    """Run ``trials`` with ``plan_path`` wrapped in the navigator; return the calls."""
    import youbotsim as ys
    from youbotsim.errors import PlanningError
    from youbotsim.motion.navigation import navigator

    inner = navigator.plan_path
    maps: list[dict[str, Any]] = []
    calls: list[dict[str, Any]] = []
    seen: dict[tuple[int, bytes, bytes], int] = {}  # (id, cost, lethal) -> index in maps
    trial = [""]

    def wrapped(cost_map: Any, start_xy: Any, goal_xy: Any, obstacles: Any = (), params: Any = None) -> Any:
        key = (id(cost_map), cost_map.cost.tobytes(), cost_map.lethal.tobytes())
        if key not in seen:  # a new map, or one changed since its last call
            seen[key] = len(maps)
            maps.append(_map_state(cost_map))
        call = {"trial": trial[0], "map": seen[key], "start_xy": start_xy, "goal_xy": goal_xy,
                "obstacles": tuple(obstacles), "params": params}
        calls.append(call)
        try:
            path = inner(cost_map, start_xy, goal_xy, obstacles, params)
        except PlanningError as exc:
            call["error"] = str(exc)
            raise
        call["result"] = _result(path)
        return path

    navigator.plan_path = wrapped
    try:
        for name in trials:
            bp, a, d, supply = TRIALS[name]
            trial[0] = name
            kw = {"supply": [supply]} if supply else {}
            ys.make(bp, assembly=a, delivery=d, seed=seed, **kw).run()
    finally:
        navigator.plan_path = inner
    return {"trials": trials, "seed": seed, "maps": maps, "calls": calls}


def rebuild_maps(states: list[dict[str, Any]]) -> list[Any]:
    """Fresh :class:`CostMap` objects with the captured grids and zones."""
    from youbotsim.motion.navigation.costmap import CostMap, Zone

    out = []
    for s in states:
        r = s["resolution"]
        # half a cell short of the far edge: ceil() gives back exactly nx, ny cells
        cm = CostMap((s["x_min"], s["x_min"] + (s["nx"] - 0.5) * r),
                     (s["y_min"], s["y_min"] + (s["ny"] - 0.5) * r), r, s["robot_radius"])
        assert cm.shape == (s["nx"], s["ny"])
        cm.cost = s["cost"].copy()
        cm.lethal = s["lethal"].copy()
        cm.zones = [Zone(*z) for z in s["zones"]]
        out.append(cm)
    return out


def _same(got: dict[str, Any], want: dict[str, Any]) -> bool:
    return (got["cells"] == want["cells"] and got["expansions"] == want["expansions"]
            and got["cost"] == want["cost"] and got["waypoints"] == want["waypoints"]
            and all(type(a) is type(b) for p, q in zip(got["waypoints"], want["waypoints"])
                    for a, b in zip(p, q)))


def replay(capt: dict[str, Any], repeats: int) -> dict[str, Any]:
    """Plan every captured call again ``repeats`` times; CPU per call and the mismatches."""
    from youbotsim.errors import PlanningError
    from youbotsim.motion.navigation.planner import plan_path

    calls = capt["calls"]
    per_call = [[] for _ in calls]  # CPU [s] of each pass
    totals = []
    mismatches: list[int] = []
    for rep in range(repeats):
        maps = rebuild_maps(capt["maps"])
        total = 0.0
        for k, c in enumerate(calls):
            cm = maps[c["map"]]
            err = None
            t0 = time.process_time()
            try:
                path = plan_path(cm, c["start_xy"], c["goal_xy"], c["obstacles"], c["params"])
            except PlanningError as exc:
                err = str(exc)
            dt = time.process_time() - t0
            total += dt
            per_call[k].append(dt)
            if rep == 0:
                ok = err == c["error"] if "error" in c else err is None and _same(_result(path), c["result"])
                if not ok:
                    mismatches.append(k)
        totals.append(total)
    best = [min(ts) for ts in per_call]
    return {"n_calls": len(calls), "totals": totals, "per_call_best": best,
            "expansions": [c["result"]["expansions"] if "result" in c else None for c in calls],
            "trial": [c["trial"] for c in calls], "mismatches": mismatches}


def load_or_capture(args: argparse.Namespace) -> dict[str, Any]:
    if args.capture or not os.path.exists(args.calls):
        capt = capture(args.trials, args.seed)
        with open(args.calls, "wb") as f:
            pickle.dump(capt, f)
        sys.stderr.write(f"captured {len(capt['calls'])} calls on {len(capt['maps'])} map(s) "
                         f"of {', '.join(args.trials)} -> {args.calls}\n")
    with open(args.calls, "rb") as f:
        capt = pickle.load(f)
    if capt["trials"] != args.trials or capt["seed"] != args.seed:
        sys.exit(f"{args.calls} holds {capt['trials']} seed {capt['seed']}: use --capture")
    return capt


def _stats(best: list[float]) -> dict[str, float]:
    s = sorted(best)
    return {"median": statistics.median(s), "p90": s[int(0.9 * (len(s) - 1))], "max": s[-1]}


def report(capt: dict[str, Any], f: dict[str, Any], top: int) -> None:
    n, best = f["n_calls"], f["per_call_best"]
    st = _stats(best)
    print(f"{n} plan_path calls of {', '.join(capt['trials'])} seed {capt['seed']} "
          f"({sum(1 for c in capt['calls'] if 'error' in c)} planning errors)")
    print(f"  total CPU per pass: " + ", ".join(f"{t * 1e3:.1f} ms" for t in f["totals"]))
    print(f"  sum of each call's fastest pass: {sum(best) * 1e3:.1f} ms; per call median "
          f"{st['median'] * 1e3:.2f} ms, p90 {st['p90'] * 1e3:.2f} ms, max {st['max'] * 1e3:.2f} ms")
    print(f"  results equal to the captured ones: "
          f"{'all' if not f['mismatches'] else 'NO: calls ' + str(f['mismatches'][:20])}")
    order = sorted(range(n), key=lambda k: -best[k])[:top]
    for k in order:
        c = capt["calls"][k]
        print(f"    call {k:4d} ({c['trial']}): {best[k] * 1e3:6.2f} ms, expansions {f['expansions'][k]}, "
              f"goal ({float(c['goal_xy'][0]):.2f}, {float(c['goal_xy'][1]):.2f}), {len(c['obstacles'])} others")


def compare(args: argparse.Namespace) -> int:
    """Replay each ``--compare`` version in its own process, ``--rounds`` times in turn."""
    load_or_capture(args)  # once, before the versions replay it
    base = [sys.executable, __file__, "--calls", args.calls, "--repeats", str(args.repeats),
            "--seed", str(args.seed), "--json-out", "--trials", *args.trials]
    runs: dict[str, list[dict[str, Any]]] = {}
    for label, _ in args.compare:
        runs[label] = []
    for _ in range(args.rounds):
        for label, src in args.compare:
            f = run_json(base, src)
            runs[label].append(f)
            sys.stderr.write(f"{label}: {min(f['totals']) * 1e3:.0f} ms\n")
    rows = [
        ("total CPU over the calls (fastest pass)", lambda f: f"{min(f['totals']) * 1e3:.0f} ms"),
        ("CPU per plan, median", lambda f: f"{_stats(f['per_call_best'])['median'] * 1e3:.2f} ms"),
        ("CPU per plan, p90", lambda f: f"{_stats(f['per_call_best'])['p90'] * 1e3:.2f} ms"),
        ("CPU per plan, max", lambda f: f"{_stats(f['per_call_best'])['max'] * 1e3:.2f} ms"),
        ("results equal to the capture", lambda f: "all" if not f["mismatches"] else f"{len(f['mismatches'])} differ"),
    ]
    n = next(iter(runs.values()))[0]["n_calls"]
    print(f"{n} plan_path calls of {', '.join(args.trials)} seed {args.seed}, {args.rounds} rounds "
          f"(one cell per round)\n")
    print_table(runs, rows)
    return 0 if all(not f["mismatches"] for fs in runs.values() for f in fs) else 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", nargs="+", default=["tower"], choices=list(TRIALS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--calls", default=DEFAULT_CALLS, help="pickle of the captured calls")
    ap.add_argument("--capture", action="store_true", help="capture again even if --calls exists")
    ap.add_argument("--repeats", type=int, default=3, help="passes over the calls (fresh maps each)")
    ap.add_argument("--top", type=int, default=10, help="costliest calls listed")
    ap.add_argument("--compare", action="append", type=lambda s: tuple(s.split("=", 1)),
                    metavar="LABEL=SRC", help="replay the package in SRC in its own process (repeatable)")
    ap.add_argument("--rounds", type=int, default=2, help="runs of each --compare version, in turn")
    ap.add_argument("--json-out", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.compare:
        return compare(args)
    capt = load_or_capture(args)
    f = replay(capt, args.repeats)
    if args.json_out:
        print(json.dumps(f))
    else:
        report(capt, f, args.top)
    return 1 if f["mismatches"] else 0


if __name__ == "__main__":
    sys.exit(main())
