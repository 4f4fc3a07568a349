#!/usr/bin/env python3
"""Theorem 1 on random cases of the abstract simulator (a stress script, not part of the tests).

Each case draws, from its own seed: a random structure (1-40 parts, 1-3 types, each part on
0-3 earlier parts, G_r edges to 0-1 more), a team of 1-6 robots per role, 0-3 supply outages
that always return, 0-2 deaths per role (never the last robot of a role) with one spare part of
every type per death, and the agents' options (supply-aware or not, the priority, lookahead,
the delivery protocol ``on_demand`` / ``fetch_first``). A case passes when every part is placed
once, in an order that respects G_p and G_r, with no placement refused for a missing
predecessor. Failing cases are printed with their seed (``--case SEED`` reruns one) so they can
become explicit ``@example``s of the property tests.

Run: ``.venv/bin/python experiments/benchmarks/bench_theorem1.py [--cases N] [--start S]``.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

from youbotsim.blueprint import Blueprint, Part, PartType, Pose  # noqa: E402
from youbotsim.sim.abstract import AbstractSim, SupplyEvent  # noqa: E402
from youbotsim.team.agent import AgentConfig  # noqa: E402


@dataclass(frozen=True)
class Case:
    """One random case (see the module doc)."""

    seed: int
    blueprint: Blueprint
    n_asm: int
    n_del: int
    events: tuple[SupplyEvent, ...]
    failures: dict[str, float]
    config: AgentConfig

    def describe(self) -> str:
        """One line: the case's sizes and options."""
        c = self.config
        return (f"seed {self.seed}: {len(self.blueprint)} parts, {len(self.blueprint.part_types)} types, "
                f"{self.n_asm}+{self.n_del} robots, {len(self.events) // 2} outages, deaths {self.failures}, "
                f"aware={c.supply_aware} priority={c.priority} lookahead={c.lookahead} delivery={c.delivery}")


def random_blueprint(rng: random.Random, n: int, n_types: int, spares: int) -> Blueprint:
    """``n`` parts of ``n_types`` types on random DAGs; the supply covers every part plus
    ``spares`` per type."""
    taus = {f"t{i}": rng.choice([0.5, 1.0, 2.0, 3.0]) for i in range(n_types)}
    parts = []
    for i in range(n):
        earlier = [f"p{j}" for j in range(i)]
        dep = tuple(sorted(rng.sample(earlier, k=min(len(earlier), rng.randint(0, 3)))))
        reach = tuple(sorted(set(rng.sample(earlier, k=min(len(earlier), rng.randint(0, 1)))) - set(dep)))
        pos = (rng.uniform(-2, 2), rng.uniform(-2, 2), 0.0)
        parts.append(Part(f"p{i}", f"t{rng.randrange(n_types)}", Pose(pos), dep, reach))
    count = {t: sum(1 for p in parts if p.type == t) for t in taus}
    types = {t: PartType(t, f"{t}.xml", (0.04, 0.04, 0.04), tau, count[t] + spares, 0.04) for t, tau in taus.items()}
    return Blueprint("random", "<bench_theorem1>", types, tuple(parts))


def make_case(seed: int, max_parts: int = 40, max_robots: int = 6) -> Case:
    """The case of ``seed`` (deterministic)."""
    rng = random.Random(seed)
    n, n_types = rng.randint(1, max_parts), rng.randint(1, 3)
    n_asm, n_del = rng.randint(1, max_robots), rng.randint(1, max_robots)
    failures: dict[str, float] = {}
    for role, k in (("asm", n_asm), ("del", n_del)):
        for i in rng.sample(range(k), min(k - 1, rng.randint(0, 2))):
            failures[f"{role}{i}"] = rng.uniform(0.0, 60.0)
    bp = random_blueprint(rng, n, n_types, spares=len(failures))
    events: list[SupplyEvent] = []
    for _ in range(rng.randint(0, 3)):
        t = f"t{rng.randrange(n_types)}"
        start, length = rng.uniform(0, 40), rng.uniform(0.5, 40)
        events += [SupplyEvent(start, t, 0), SupplyEvent(start + length, t, bp.part_types[t].supply)]
    cfg = AgentConfig(supply_aware=rng.random() < 0.5, priority=rng.choice(["direct", "descendants"]),
                      lookahead=rng.random() < 0.5, delivery=rng.choice(["on_demand", "fetch_first"]))
    return Case(seed, bp, n_asm, n_del, tuple(events), failures, cfg)


def run_case(case: Case, t_max: float = 5000.0) -> str | None:
    """Run ``case``; ``None`` if it passes, else what went wrong."""
    r = AbstractSim(case.blueprint, case.n_asm, case.n_del, case.seed, config=case.config,
                    supply_events=case.events, failures=case.failures, t_max=t_max).run()
    n = len(case.blueprint)
    if r.violations:
        return f"{len(r.violations)} placements refused for a missing predecessor"
    when = {p: t for t, p, _ in r.placements}
    if len(when) != len(r.placements):
        return "a part placed twice"
    late = [p.id for p in case.blueprint.parts for u in tuple(p.depends_on) + tuple(p.reach_first)
            if p.id in when and (u not in when or when[u] >= when[p.id])]
    if late:
        return f"order violated at {late[:3]}"
    if not r.completed:
        return f"incomplete: {len(r.placements)}/{n} placed, stopped at t={r.completion_time:.1f}"
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--start", type=int, default=0, help="seed of the first case")
    ap.add_argument("--case", type=int, default=None, help="run this one case and describe it")
    ap.add_argument("--progress", type=int, default=500, help="print a progress line every N cases")
    args = ap.parse_args(argv)
    if args.case is not None:
        case = make_case(args.case)
        print(case.describe())
        print(run_case(case) or "passes")
        return 0
    t0 = time.perf_counter()
    bad: list[tuple[int, str]] = []
    for k, seed in enumerate(range(args.start, args.start + args.cases), 1):
        why = run_case(make_case(seed))
        if why is not None:
            bad.append((seed, why))
            print(f"FAIL {make_case(seed).describe()}: {why}", flush=True)
        if k % args.progress == 0 and k < args.cases:
            print(f"{k} cases, {len(bad)} failed, {time.perf_counter() - t0:.0f} s", flush=True)
    dt = time.perf_counter() - t0
    incomplete = sum(1 for _, w in bad if w.startswith("incomplete"))
    print(f"{args.cases} cases in {dt:.1f} s ({1e3 * dt / max(1, args.cases):.1f} ms each): "
          f"{incomplete} incomplete, {len(bad) - incomplete} order violations or double placements")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
