"""Which G_r of the stairs gives which placement order, by the real scheduler (no physics).

For every subset of the candidate G_r edges of the stairs (below), the team's unchanged agents
run in the abstract simulator (`youbotsim.sim.abstract`, 1 assembly + 1 delivery robot, no
jitter) twice: control (full supply) and outage (the reds run out when the first red is placed
and come back RETURN s later). Printed per subset: the edges, eq. (2) exponents f·τ_ref/τ at
the start, the order in both groups (B/R and the part ids), whether the control order is the
paper's (shortest stair, middle, tallest: s1_top | s2_base s2_top | s3_base0 s3_base1 s3_top),
whether every blue is placed while the reds are out, and the outage's cost in abstract seconds.

Candidate edges: u -> v ("v, once placed, blocks u") only between different columns and only
from a lower top to a higher one (a part whose top is not above u's cannot be in the way of the
palm coming down onto u, nor of the arm above it); ``--equal-level`` adds the pairs at one
level in both directions (fingers closing along the row, into the gaps).

    PYTHONPATH=src .venv/bin/python experiments/stairs_orders.py [--priority direct] [--return 180]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import sys
from pathlib import Path

from youbotsim.blueprint import Blueprint, load_blueprint
from youbotsim.scheduling.ordering import OrderingState
from youbotsim.scheduling.supply import SupplyEvent
from youbotsim.sim.abstract import AbstractSim, Timing
from youbotsim.team.agents import AgentConfig

PAPER_ORDER = ("s1_top", "s2_base", "s2_top", "s3_base0", "s3_base1", "s3_top")
#: (column, level) of each part of the shipped stairs
CELLS = {"s1_top": (1, 0), "s2_base": (2, 0), "s2_top": (2, 1),
         "s3_base0": (3, 0), "s3_base1": (3, 1), "s3_top": (3, 2)}
#: the abstract world's durations [s]: a 1 + 1 stairs cycle of the physics (fetch, handoff
#: and placement about 20 s each, 0.5 m/s); only the order and the outage's cost are read
TIMING = Timing(speed=0.5, fetch=20.0, handoff=15.0, tau_scale=1.0, jitter=0.0)


def candidate_edges(equal_level: bool) -> list[tuple[str, str]]:
    """u -> v between different columns, v's level above u's (and, optionally, equal)."""
    out = []
    for u, v in itertools.permutations(CELLS, 2):
        (cu, lu), (cv, lv) = CELLS[u], CELLS[v]
        if cu != cv and (lv > lu or (equal_level and lv == lu)):
            out.append((u, v))
    return out


def with_gr(bp: Blueprint, edges: tuple[tuple[str, str], ...]) -> Blueprint:
    """``bp`` with its G_r replaced by ``edges``."""
    reach = {p.id: tuple(u for u, v in edges if v == p.id) for p in bp.parts}
    parts = tuple(dataclasses.replace(p, reach_first=reach[p.id]) for p in bp.parts)
    return Blueprint(bp.name, bp.source, bp.part_types, parts, bp.description)


def acyclic(bp: Blueprint) -> bool:
    """G_p ∪ G_r has no cycle."""
    pred = {p.id: set(p.depends_on) | set(p.reach_first) for p in bp.parts}
    done: set[str] = set()
    while len(done) < len(pred):
        free = [v for v in pred if v not in done and pred[v] <= done]
        if not free:
            return False
        done.update(free)
    return True


def run(bp: Blueprint, config: AgentConfig, ret: float | None, seed: int = 0) -> tuple[list[str], float]:
    """Placement order and completion time of one abstract 1 + 1 run (``ret``: the outage's
    return delay, None: control)."""
    ev = () if ret is None else (SupplyEvent.after_first_placed("red_cube"),
                                 SupplyEvent.after_out(ret, "red_cube"))
    r = AbstractSim(bp, 1, 1, seed, config=config, timing=TIMING, supply_events=ev, t_max=1e4).run()
    if not r.completed or r.violations:
        return [], float("nan")
    return [p for _, p, _ in r.placements], r.completion_time


def row(bp: Blueprint, edges: tuple, config: AgentConfig, ret: float) -> dict:
    """One subset's figures."""
    b = with_gr(bp, edges)
    st = OrderingState(b, priority=config.priority)
    exps = {p: st.exponent(p) for p in b.ids}
    oc, tc = run(b, config, None)
    oo, to = run(b, config, ret)
    col = lambda o: "".join(b.part(p).type[0].upper() for p in o)  # noqa: E731
    first_red = next((i for i, p in enumerate(oo) if b.part(p).type == "red_cube"), None)
    after = oo[first_red + 1:] if first_red is not None else []
    # "every blue while the reds are out": the outage order is R... then all blues left, then reds
    ok_out = bool(oo) and col(after).rstrip("R") == "B" * col(after).count("B")
    red_blue = [(u, v) for u, v in edges if b.part(u).type == "red_cube" and b.part(v).type == "blue_cube"]
    return {"edges": edges, "exp": exps, "control": oc, "outage": oo, "tc": tc, "to": to,
            "c_col": col(oc), "o_col": col(oo), "paper": tuple(oc) == PAPER_ORDER, "blues_out": ok_out,
            "red_blue": red_blue}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--blueprint", default=str(Path(__file__).parents[1] / "blueprints" / "stairs.yaml"))
    p.add_argument("--priority", default="direct", choices=("direct", "descendants"))
    p.add_argument("--delivery", default="on_demand", choices=("on_demand", "fetch_first"))
    p.add_argument("--return", dest="ret", type=float, default=180.0)
    p.add_argument("--equal-level", action="store_true")
    p.add_argument("--only", action="append", default=[], help="one subset, edges as u>v,u>v ('' = none)")
    args = p.parse_args(argv)
    bp = load_blueprint(args.blueprint)
    config = AgentConfig(priority=args.priority, delivery=args.delivery)
    cands = candidate_edges(args.equal_level)
    if args.only:
        subsets = [tuple(tuple(e.split(">")) for e in s.split(",") if e) for s in args.only]
    else:
        subsets = [tuple(c for c, m in zip(cands, mask) if m) for mask in itertools.product((0, 1), repeat=len(cands))]
    rows = [row(bp, s, config, args.ret) for s in subsets if acyclic(with_gr(bp, s))]
    print(f"# {len(rows)} acyclic G_r, priority={args.priority}, delivery={args.delivery}, return +{args.ret:g} s")
    print("| G_r edges (u>v) | red->blue | f·τref/τ at start | control | outage | outage − control [s] | paper's control | all blues while out |")
    print("|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (not r["paper"], not r["blues_out"], r["to"] - r["tc"])):
        e = ", ".join(f"{u}>{v}" for u, v in r["edges"]) or "none"
        ex = " ".join(f"{r['exp'][k]:g}" for k in PAPER_ORDER)
        print(f"| {e} | {len(r['red_blue'])} | {ex} | {r['c_col']} | {r['o_col']} | {r['to'] - r['tc']:.0f} | "
              f"{'yes' if r['paper'] else 'no'} | {'yes' if r['blues_out'] else 'no'} |")
    n_paper = sum(r["paper"] for r in rows)
    n_both = sum(r["paper"] and r["blues_out"] and not r["red_blue"] for r in rows)
    print(f"# paper's control order: {n_paper} of {len(rows)}; with every blue while out and no red->blue edge: {n_both}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
