"""Tests of the discrete-event simulator, including Theorem 1 as a property test."""

from __future__ import annotations

import random
from pathlib import Path

from _blueprints import make_blueprint
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from conftest import blueprint_file
from youbotsim.sim.abstract import AbstractSim, SupplyEvent, Timing
from youbotsim.scheduling.supply import parse_supply
from youbotsim.team.agents import AgentConfig
from youbotsim.blueprint import load_blueprint
from youbotsim.physics.network import BernoulliLoss

SQUARE = blueprint_file("square")


def _random_bp(seed: int, n: int, n_types: int):
    rng = random.Random(seed)
    types = {f"t{i}": rng.choice([0.5, 1.0, 2.0, 3.0]) for i in range(n_types)}
    parts, pos = [], {}
    for i in range(n):
        earlier = [f"p{j}" for j in range(i)]
        dep = tuple(sorted(rng.sample(earlier, k=min(len(earlier), rng.randint(0, 3)))))
        reach = tuple(sorted(set(rng.sample(earlier, k=min(len(earlier), rng.randint(0, 1)))) - set(dep)))
        parts.append((f"p{i}", f"t{rng.randrange(n_types)}", dep, reach))
        pos[f"p{i}"] = (rng.uniform(-2, 2), rng.uniform(-2, 2), 0.0)
    return make_blueprint(parts, types, positions=pos)


def _respects_order(bp, placements) -> bool:
    t = {p: time for time, p, _ in placements}
    return all(t[u] < t[p.id] for p in bp.parts for u in tuple(p.depends_on) + tuple(p.reach_first))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    bp_seed=st.integers(0, 10**6),
    n=st.integers(1, 30),
    n_types=st.integers(1, 3),
    n_asm=st.integers(1, 12),
    n_del=st.integers(1, 12),
    outages=st.lists(st.tuples(st.integers(0, 2), st.floats(0, 40), st.floats(0.5, 40)), max_size=3),
    aware=st.booleans(),
    priority=st.sampled_from(["direct", "descendants"]),
    lookahead=st.booleans(),
    delivery=st.sampled_from(["on_demand", "fetch_first"]),
    seed=st.integers(0, 1000),
)
def test_theorem_1_completes_once_supply_returns_and_respects_both_graphs(
    bp_seed, n, n_types, n_asm, n_del, outages, aware, priority, lookahead, delivery, seed
):
    bp = _random_bp(bp_seed, n, n_types)
    events = []
    for ti, start, length in outages:
        t = f"t{ti % n_types}"
        events += [SupplyEvent(start, t, 0), SupplyEvent(start + length, t, n)]
    r = AbstractSim(
        bp, n_asm, n_del, seed, config=AgentConfig(supply_aware=aware, priority=priority, lookahead=lookahead, delivery=delivery),
        supply_events=events, t_max=5000.0
    ).run()
    assert r.completed, f"stopped at t={r.completion_time} with {len(r.placements)}/{n} parts"
    assert not r.violations
    assert sorted(p for _, p, _ in r.placements) == sorted(bp.ids)
    assert _respects_order(bp, r.placements)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    bp_seed=st.integers(0, 10**6),
    n=st.integers(1, 30),
    n_asm=st.integers(2, 6),
    n_del=st.integers(2, 6),
    fail_asm=st.lists(st.floats(0, 60), max_size=2),
    fail_del=st.lists(st.floats(0, 60), max_size=2),
    aware=st.booleans(),
    lookahead=st.booleans(),
    delivery=st.sampled_from(["on_demand", "fetch_first"]),
    seed=st.integers(0, 1000),
)
# the deadlock once found here: both delivery robots fetch a t1 part, the blueprint has one; the
# one whose part is surplus held it with no target anywhere and never fetched the t0 parts (the
# other delivery robot dies at 3 s): now it puts the part back into the cache
@example(bp_seed=0, n=3, n_asm=3, n_del=2, fail_asm=[], fail_del=[3.0], aware=False, lookahead=False,
         delivery="on_demand", seed=1)
@example(bp_seed=0, n=3, n_asm=3, n_del=2, fail_asm=[], fail_del=[3.0], aware=False, lookahead=False,
         delivery="fetch_first", seed=1)
def test_failed_robots_do_not_stop_the_build(bp_seed, n, n_asm, n_del, fail_asm, fail_del, aware, lookahead,
                                             delivery, seed):
    bp = _random_bp(bp_seed, n, 2)
    failures = {f"asm{i}": t for i, t in enumerate(fail_asm[: n_asm - 1])}
    failures.update({f"del{i}": t for i, t in enumerate(fail_del[: n_del - 1])})
    # A robot that dies holding a part takes it along: the cache has spares.
    spares = [SupplyEvent(0.0, t, pt.supply + 4) for t, pt in bp.part_types.items()]
    r = AbstractSim(
        bp, n_asm, n_del, seed, config=AgentConfig(supply_aware=aware, lookahead=lookahead, delivery=delivery),
        supply_events=spares, failures=failures, t_max=5000.0
    ).run()
    assert r.completed, f"stopped at t={r.completion_time} with {len(r.placements)}/{n} parts"
    assert not r.violations and _respects_order(bp, r.placements)
    assert sorted(p for _, p, _ in r.placements) == sorted(bp.ids)  # each part placed once
    assert all(t <= failures.get(a, float("inf")) for t, _, a in r.placements)


def test_same_seed_same_run_and_other_seed_differs():
    bp = load_blueprint(blueprint_file("tower"))

    def go(seed):
        r = AbstractSim(bp, 2, 2, seed).run()
        return r.completion_time, r.placements, r.samples

    assert go(7) == go(7)
    assert go(7) != go(8)


def test_airplane_with_outage_completes_and_logs():
    bp = load_blueprint(blueprint_file("airplane"))
    ev = [SupplyEvent(20.0, "fuselage_panel", 0), SupplyEvent(80.0, "fuselage_panel", 32)]
    r = AbstractSim(bp, 6, 6, 0, timing=Timing(speed=3.0), supply_events=ev).run()
    assert r.completed and not r.violations and _respects_order(bp, r.placements)
    panels = [t for t, p, _ in r.placements if bp.part(p).type == "fuselage_panel"]
    assert not [t for t in panels if 20.5 < t < 80.0]  # none fetched during the outage can be placed
    u = r.utilization()
    assert all(0.0 < x <= 1.0 for x in u.values())
    ts = [t for t, _ in r.samples]
    assert ts == sorted(ts) and ts[-1] == r.completion_time


def test_robot_failures_are_survived():
    bp = load_blueprint(blueprint_file("airplane"))
    # A dead robot may take a part with it: the cache holds two spares of every type.
    spares = [SupplyEvent(0.0, t, pt.supply + 2) for t, pt in bp.part_types.items()]
    r = AbstractSim(bp, 4, 3, 1, timing=Timing(speed=3.0), supply_events=spares, failures={"asm1": 15.0, "del0": 30.0}).run()
    assert r.completed and not r.violations and _respects_order(bp, r.placements)
    assert all(t <= 15.0 for t, p, a in r.placements if a == "asm1")
    # The dead robot's cell (of the failure-free partition) was finished by the others.
    cell = set(AbstractSim(bp, 4, 3, 1).agents["asm0"].base_partition.cells["asm1"])
    assert any(a != "asm1" for _, p, a in r.placements if p in cell)
    assert all(t <= 30.0 for t0, t, *_ in r.activity_log["del0"])


def test_a_lost_part_stops_the_run_unfinished_instead_of_hanging():
    bp = load_blueprint(blueprint_file("tower"))
    r = AbstractSim(bp, 1, 1, 0, supply_events=[SupplyEvent(0.0, "beam", 11)], stall_timeout=200.0).run()
    assert not r.completed and len(r.placements) == 11 and r.completion_time < 2000.0


def test_lossy_network_still_completes():
    bp = load_blueprint(blueprint_file("tower"))
    r = AbstractSim(bp, 2, 2, 3, loss=BernoulliLoss(0.2)).run()
    assert r.completed and not r.violations and r.messages["lost"] > 0


def test_lookahead_fetches_the_next_layer_while_the_first_is_being_placed():
    """The paper's delivery robot fetches first and then listens for demand: with
    ``lookahead`` the third beam of the square is fetched while the second is still being
    placed (its targets, layer 1, wait for that placement), it is handed over only once a
    target is ready, and the square completes sooner."""
    bp = load_blueprint(SQUARE)
    runs = {la: AbstractSim(bp, 1, 1, 0, config=AgentConfig(lookahead=la)).run() for la in (False, True)}
    for r in runs.values():
        assert r.completed and not r.violations and _respects_order(bp, r.placements)
    second_placed = sorted(t for t, _, _ in runs[True].placements)[1]
    fetches = [t0 for (t0, _t1, kind, _d) in runs[True].activity_log["del0"] if kind.startswith("fetch")]
    assert fetches[2] < second_placed  # fetched ahead
    assert not [t0 for (t0, _t1, kind, _d) in runs[False].activity_log["del0"] if kind.startswith("fetch")][2] < sorted(
        t for t, _, _ in runs[False].placements)[1]
    assert runs[True].completion_time < runs[False].completion_time


def test_a_surplus_part_in_the_last_delivery_robots_gripper_does_not_stop_the_build():
    """Once a deadlock (the first ``@example`` above): the delivery robot left holding a part no
    cell needs puts it back into the cache and fetches the parts still missing."""
    bp = _random_bp(0, 3, 2)
    spares = [SupplyEvent(0.0, t, pt.supply + 4) for t, pt in bp.part_types.items()]
    sim = AbstractSim(bp, 3, 2, 1, config=AgentConfig(supply_aware=False), supply_events=spares,
                      failures={"del0": 3.0}, t_max=5000.0)
    r = sim.run()
    assert r.completed, f"stopped at t={r.completion_time} with {len(r.placements)}/3 parts"
    assert sim.agents["del1"].returned >= 1
    assert [k for (_t0, _t1, k, _d) in r.activity_log["del1"]].count("return") >= 1


_BENCH = Path(__file__).resolve().parents[1] / "experiments" / "benchmarks" / "bench_theorem1.py"


@pytest.mark.parametrize("case_seed", [24, 82, 152])
def test_bench_theorem1_cases_that_once_hung_complete(case_seed):
    """Cases of ``bench_theorem1.py`` that once never ended (an idle delivery robot's hold timer
    woke it at a time its own check, off by a rounding, found too early: the simulator spun at one
    instant); each now completes in order."""
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("bench_theorem1", _BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_theorem1", mod)
    spec.loader.exec_module(mod)
    assert mod.run_case(mod.make_case(case_seed)) is None


def test_fetch_first_fetches_before_any_slot_and_completes():
    """``agent.delivery=fetch_first``: the delivery robot's first activity after reaching the
    cache is a fetch with no slot request before it; the tower still completes in order."""
    bp = load_blueprint(blueprint_file("tower"))
    sim = AbstractSim(bp, 2, 2, 0, config=AgentConfig(delivery="fetch_first"))
    r = sim.run()
    assert r.completed and not r.violations and _respects_order(bp, r.placements)
    first = [k for (_t0, _t1, k, _d) in r.activity_log["del0"]][:2]
    assert first == ["travel:cache", "fetch"]
    with pytest.raises(Exception):
        AgentConfig(delivery="whenever")


def test_the_abstract_simulator_refuses_a_timed_return_without_a_count():
    from youbotsim.errors import ConfigError

    bp = load_blueprint(SQUARE)
    with pytest.raises(ConfigError, match="return\\+S"):
        AbstractSim(bp, 1, 1, 0, supply_events=[SupplyEvent.at(5.0, "beam", None)])


@pytest.mark.parametrize("ret", [60.0, 240.0])
def test_triggered_outage_as_in_a_physics_trial(ret):
    """Table III's outage in the abstract simulator: the reds run out when the first red is
    placed and the held-back reds come back ``ret`` s later; no red is placed in between, every
    blue left is, and the parts held back are the ones that come back (the build completes with
    the blueprint's supply)."""
    bp = load_blueprint(blueprint_file("stairs"))
    ev = parse_supply(f"red_cube:out_after_first_placed,return+{ret:g}", bp)
    sim = AbstractSim(bp, 1, 1, 0, timing=Timing(speed=0.5, fetch=20.0, handoff=15.0, jitter=0.0), supply_events=ev)
    r = sim.run()
    assert r.completed and not r.violations
    reds = [t for t, p, _ in r.placements if bp.part(p).type == "red_cube"]
    blues = [t for t, p, _ in r.placements if bp.part(p).type == "blue_cube"]
    (t_out, rule_out, n_out), (t_back, rule_back, n_back) = sim.supply_log
    assert (rule_out, n_out) == ("red_cube:out_after_first_placed", 0) and t_out == reds[0]
    assert rule_back == f"red_cube:return+{ret:g}" and t_back == pytest.approx(t_out + ret) and n_back >= 1
    assert not [t for t in reds[1:] if t < t_back]
    if ret == 240.0:  # the blue work left after the first red takes less than 240 s here
        assert max(blues) < t_back


def test_the_cache_learns_everything_by_messages_and_counts_each_part_once_under_loss():
    """The abstract cache is a network endpoint: every fetch is a ``CacheTake`` it answered,
    every part put back a ``CacheReturned``; with a fifth of all messages lost (requests and
    answers re-sent), no take is counted twice: the parts in the cache, in place and in
    grippers add up to the supply. (Seed 1: with re-sent takes counted again, the cache runs
    dry and the tower stops at 7 of 12.)"""
    from youbotsim.team.protocol import CacheReturned, CacheTake

    bp = load_blueprint(blueprint_file("tower"))
    sim = AbstractSim(bp, 2, 2, 1, loss=BernoulliLoss(0.2), t_max=20000.0)
    r = sim.run()
    assert r.completed and not r.violations and _respects_order(bp, r.placements)
    takes = [m for _r, m in sim.cache_endpoint.log if isinstance(m, CacheTake)]
    fetched = [k for log in r.activity_log.values() for (_t0, _t1, k, _d) in log if k == "fetch"]
    assert len(takes) >= len(fetched) > 0  # each fetch asked the cache (an out-of-stock take fails)
    back = [m for _r, m in sim.cache_endpoint.log if isinstance(m, CacheReturned)]
    returned = sum(a.returned for a in sim.agents.values() if hasattr(a, "returned"))
    assert len(back) == returned
    for t, pt in bp.part_types.items():
        placed = sum(1 for p in r.placements if bp.part(p[1]).type == t)
        in_hand = sum(1 for a in sim.agents.values()
                      if getattr(a, "holding", None) == t or getattr(a, "held_type", None) == t)
        assert sim.cache[t] + placed + in_hand == pt.supply, (t, sim.cache[t], placed, in_hand)
