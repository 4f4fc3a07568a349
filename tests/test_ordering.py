"""Tests of the ordering core: placeability, eq. (2), Algorithms 2 and 3 (paper Sections II-III)."""

from __future__ import annotations

import math
import random

import pytest
from _blueprints import make_blueprint
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import REPO, blueprint_file
from youbotsim.sim.abstract import AbstractSim, SupplyEvent, Timing
from youbotsim.team.agents import AgentConfig
from youbotsim.blueprint import load_blueprint
from youbotsim.errors import ConfigError
from youbotsim.scheduling.ordering import OrderingState


def _iii_b_blueprint():
    """Section III-B: task A frees 2k parts and takes 3τ; task B frees k parts and takes τ."""
    k = 2
    parts = [("A", "slow", (), ()), ("B", "fast", (), ())]
    parts += [(f"a{i}", "leaf", ("A",), ()) for i in range(2 * k)]
    parts += [(f"b{i}", "leaf", ("B",), ()) for i in range(k)]
    return make_blueprint(parts, {"slow": 3.0, "fast": 1.0, "leaf": 1.0})


def test_section_iii_b_twice_the_value_three_times_the_time_comes_second():
    bp = _iii_b_blueprint()
    for priority in ("direct", "descendants"):
        s = OrderingState(bp, priority=priority)
        assert s.f("A") == 2 * s.f("B")
        assert s.score("B") > s.score("A")
    # End to end: one assembly and one delivery robot place B before A.
    r = AbstractSim(bp, 1, 1, seed=3, timing=Timing(jitter=0.0)).run()
    order = [p for _, p, _ in r.placements]
    assert r.completed and not r.violations
    assert order.index("B") < order.index("A")


def test_without_the_time_the_more_valuable_task_would_come_first():
    # The same structure with equal τ: A (2k successors) now outranks B.
    bp = make_blueprint(
        [("A", "t", (), ()), ("B", "t", (), ())] + [(f"a{i}", "t", ("A",), ()) for i in range(4)] + [(f"b{i}", "t", ("B",), ()) for i in range(2)],
        {"t": 1.0},
    )
    s = OrderingState(bp)
    assert s.score("A") > s.score("B")


def test_score_is_two_to_the_f_times_tau_ref_over_tau():
    bp = _iii_b_blueprint()
    s = OrderingState(bp)
    tau_ref = (3.0 + 1.0 + 6 * 1.0) / 8
    assert s.tau_ref == pytest.approx(tau_ref)
    assert s.score("A") == pytest.approx(2 ** (4 * tau_ref / 3.0))
    assert s.score("B") == pytest.approx(2 ** (2 * tau_ref / 1.0))
    assert s.score("a0") == 1.0  # a leaf: f = 0


def _panel_blueprint():
    """frame -> panel (G_p); seat is a G_r predecessor of the panel (the panel blocks it)."""
    parts = [
        ("frame", "frame", (), ()),
        ("other", "frame", (), ()),
        ("o2", "frame", ("other",), ()),
        ("panel", "panel", ("frame",), ("seat",)),
        ("seat", "seat", (), ()),
        ("lid", "frame", (), ("panel",)),  # placing lid would block the panel
    ]
    return make_blueprint(parts, {"frame": 1.0, "panel": 1.0, "seat": 1.0})


def test_section_iii_a_extinguished_type_has_zero_demanding_mass():
    bp = _panel_blueprint()
    for aware in (True, False):
        s = OrderingState(bp, supply_aware=aware, cell_of={p: "r0" for p in bp.ids})
        s.place("frame")
        s.place("seat")
        assert s.is_placeable("panel")
        assert s.demanding_mass("r0", "panel") > 0
        s.set_available("panel", False)
        assert s.xi_s("panel") and not s.is_placeable("panel")
        assert s.demanding_mass("r0", "panel") == 0.0
        assert s.is_ready("panel")  # physically it could go, if one were in a gripper
        s.set_available("panel", True)
        assert s.is_placeable("panel")


def test_section_iii_a_predecessors_lose_weight_only_when_supply_aware():
    bp = _panel_blueprint()
    for priority in ("direct", "descendants"):
        aware = OrderingState(bp, supply_aware=True, priority=priority)
        orig = OrderingState(bp, supply_aware=False, priority=priority)
        before = aware.score("frame")
        assert before == orig.score("frame") > 1.0
        aware.set_available("panel", False)
        orig.set_available("panel", False)
        assert aware.score("frame") < before  # Algorithm 2 took its edge to the panel away
        assert orig.score("frame") == before
        assert aware.score("seat") == before  # G_r is untouched: the seat keeps its weight
        aware.set_available("panel", True)
        assert aware.score("frame") == before


def test_algorithms_2_and_3_move_exactly_the_edges_into_the_type():
    bp = _panel_blueprint()
    s = OrderingState(bp)
    ep, er = set(s.current_gp_edges()), set(s.gr_edges())
    assert ep == set(bp.gp_edges())
    s.set_available("panel", False)
    assert s.ep_lambda["panel"] == [("frame", "panel")]
    assert set(s.current_gp_edges()) == ep - {("frame", "panel")}
    assert set(s.gr_edges()) == er
    s.set_available("panel", False)  # a repeated message must not lose E_p^λ
    assert s.ep_lambda["panel"] == [("frame", "panel")]
    s.set_available("panel", True)
    assert set(s.current_gp_edges()) == ep and "panel" not in s.ep_lambda


def test_no_part_blocking_an_extinguished_part_is_placed_before_resupply():
    bp = _panel_blueprint()
    for aware in (True, False):
        s = OrderingState(bp, supply_aware=aware)
        s.set_available("panel", False)
        for p in ("frame", "seat", "other", "o2"):
            s.place(p)
        assert not s.is_placeable("lid")  # lid waits for the (missing) panel through G_r
        # And end to end: the lid comes after the panel even though the panel arrives late.
        r = AbstractSim(
            bp,
            1,
            1,
            seed=1,
            config=AgentConfig(supply_aware=aware),
            supply_events=[SupplyEvent(0.0, "panel", 0), SupplyEvent(200.0, "panel", 1)],
        ).run()
        t = {p: time for time, p, _ in r.placements}
        assert r.completed and t["panel"] >= 200.0 and t["lid"] > t["panel"]


def test_placeability_needs_both_graphs():
    bp = _panel_blueprint()
    s = OrderingState(bp)
    assert set(s.placeable()) == {"frame", "other", "seat"}
    s.place("frame")
    assert not s.is_placeable("panel")  # the seat (G_r) is still missing
    s.place("seat")
    assert s.is_placeable("panel") and s.place("panel") == ["lid"]


def test_unknown_priority_and_type_are_config_errors():
    bp = _panel_blueprint()
    with pytest.raises(ConfigError):
        OrderingState(bp, priority="bogus")
    with pytest.raises(ConfigError):
        OrderingState(bp).set_available("nope", False)


def test_an_ordering_policy_of_ones_own_ranks_the_placeable_parts():
    """register_priority: f of one's own replaces eq. (2)'s f among the placeable parts only
    (G_p still decides what is placeable), is asked again when Algorithm 2 changes the graph,
    and what it returns is checked (one ConfigError naming the policy and the part)."""
    from youbotsim.scheduling.ordering import GraphView, register_priority, resolve_priority

    bp = _iii_b_blueprint()  # A frees 4 parts in 3 tau; B frees 2 in tau: eq. (2) puts B first
    views: list[GraphView] = []

    def a_first(view: GraphView):
        views.append(view)
        return {p.id: (5.0 if p.id == "A" else 0.0) for p in view.blueprint.parts}

    register_priority("test_a_first", a_first)
    cells = {p: "r" for p in bp.ids}
    default = OrderingState(bp, cell_of=cells)
    assert default.exponent("B") > default.exponent("A")
    s = OrderingState(bp, priority="test_a_first", cell_of=cells)
    assert s.exponent("A") > s.exponent("B") and s.f("A") == 5.0
    assert not s.is_placeable("a0")  # a policy cannot make a part placeable
    assert len(views) == 1 and set(views[0].gp_edges) == set(bp.gp_edges()) and not views[0].extinguished
    s.set_available("leaf", False)  # Algorithm 2: the edges into the leaves leave E_p
    assert len(views) == 2 and views[1].extinguished == {"leaf"} and not views[1].gp_edges
    with pytest.raises(ConfigError, match="built-in"):
        register_priority("direct", a_first)
    # a policy from a file, as --set agent.priority=FILE.py:FUNCTION names it
    path = str(REPO / "tests" / "data" / "policy_reverse.py")
    assert resolve_priority(f"{path}:reverse") == f"{path}:reverse"
    r = OrderingState(bp, priority=f"{path}:reverse", cell_of=cells)
    assert r.f("b1") > r.f("A")
    for fn, match in (("too_few", "'B': no f for this part"), ("raises", "my policy has a bug"),
                      ("nothing", "does not load")):
        with pytest.raises(ConfigError, match=match):
            OrderingState(bp, priority=f"{path}:{fn}")
    with pytest.raises(ConfigError, match="no such file"):
        resolve_priority("/no/such/policy.py:f")


def test_the_team_builds_in_the_order_of_ones_own_policy():
    """The agents rank by the policy named in agent.priority: on the square (abstract
    simulator) the reverse policy places each layer's later-listed beam first; both orders
    keep G_p (a layer before the one on it)."""
    bp = load_blueprint(blueprint_file("square"))
    policy = f"{REPO / 'tests' / 'data' / 'policy_reverse.py'}:reverse"
    orders = {}
    for priority in ("direct", policy):
        r = AbstractSim(bp, 1, 1, seed=0, config=AgentConfig(priority=priority)).run()
        assert r.completed and not r.violations
        orders[priority] = [p for _, p, _ in r.placements]
    assert orders["direct"] == ["l0_south", "l0_north", "l1_west", "l1_east"]
    assert orders[policy] == ["l0_north", "l0_south", "l1_east", "l1_west"]


def test_section_ix_stairs_all_blues_before_the_remaining_reds():
    bp = load_blueprint(blueprint_file("stairs"))
    # One red in the cache: it runs out once the first red is taken; the rest return at t = 1000 s.
    n_red = sum(1 for p in bp.parts if p.type == "red_cube")
    for aware in (True, False):
        r = AbstractSim(
            bp,
            1,
            1,
            seed=0,
            config=AgentConfig(supply_aware=aware),
            timing=Timing(speed=0.3, fetch=5.0, handoff=10.0),
            supply_events=[SupplyEvent(0.0, "red_cube", 1), SupplyEvent(1000.0, "red_cube", n_red - 1)],
        ).run()
        assert r.completed and not r.violations
        kinds = [bp.part(p).type for _, p, _ in r.placements]
        first_red = kinds.index("red_cube")
        rest = kinds[first_red + 1 :]
        last_blue = max(i for i, k in enumerate(rest) if k == "blue_cube") if "blue_cube" in rest else -1
        assert all(k == "red_cube" for k in rest[last_blue + 1 :])
        assert rest.count("red_cube") == n_red - 1 and all(k == "blue_cube" for k in rest[: last_blue + 1])


def _random_bp(rng: random.Random, n: int, n_types: int):
    types = {f"t{i}": rng.choice([0.5, 1.0, 2.0, 3.0]) for i in range(n_types)}
    parts = []
    for i in range(n):
        earlier = [f"p{j}" for j in range(i)]
        dep = tuple(sorted(rng.sample(earlier, k=min(len(earlier), rng.randint(0, 2)))))
        reach = tuple(sorted(set(rng.sample(earlier, k=min(len(earlier), rng.randint(0, 1)))) - set(dep)))
        parts.append((f"p{i}", f"t{rng.randrange(n_types)}", dep, reach))
    return make_blueprint(parts, types)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.integers(2, 40), st.sampled_from(["direct", "descendants"]), st.booleans())
def test_incremental_updates_match_a_fresh_state(seed, n, priority, aware):
    rng = random.Random(seed)
    bp = _random_bp(rng, n, 3)
    cells = {p: f"r{rng.randrange(2)}" for p in bp.ids}
    s = OrderingState(bp, supply_aware=aware, priority=priority, cell_of=cells)
    avail = {t: True for t in bp.part_types}
    for _ in range(3 * n):
        if rng.random() < 0.2:
            t = rng.choice(sorted(bp.part_types))
            avail[t] = not avail[t]
            s.set_available(t, avail[t])
        else:
            ready = [p for p in bp.ids if s.is_ready(p)]
            if ready:
                s.place(rng.choice(ready))
    fresh = OrderingState(bp, supply_aware=aware, priority=priority, available=avail, cell_of=cells)
    for p in bp.ids:
        if s.is_placed(p):
            fresh.place(p)
    # Place in a topological order so the fresh state's counters stay consistent.
    assert s.placeable() == fresh.placeable()
    for p in bp.ids:
        if not s.is_placed(p):
            assert s.score(p) == fresh.score(p)
    for c in ("r0", "r1"):
        for t in bp.part_types:
            assert math.isclose(s.demanding_mass(c, t), fresh.demanding_mass(c, t), rel_tol=1e-12)
            best = s.best_in(c, t)
            assert best == (fresh.placeable_in(c, t) or [None])[0]


def test_next_up_lists_the_parts_waiting_only_for_parts_in_placement():
    # a and b on the floor, c on both, d on c; one cell
    bp = make_blueprint([("a", "beam", (), ()), ("b", "beam", (), ()), ("c", "beam", ("a", "b"), ()), ("d", "beam", ("c",), ())],
                        {"beam": 1.0})
    st_ = OrderingState(bp, cell_of={p: "r" for p in bp.ids})
    assert st_.next_up("r", "beam", ()) == []
    assert st_.next_up("r", "beam", {"a"}) == []  # c still needs b, which is not being placed
    st_.place("b")
    assert st_.next_up("r", "beam", {"a"}) == ["c"]  # not d: c is not being placed
    assert st_.next_up("r", "beam", {"a", "c"}) == ["d"]  # c itself is in placement
    st_.set_available("beam", False)
    assert st_.next_up("r", "beam", {"a"}) == []  # out of stock: nothing to fetch
