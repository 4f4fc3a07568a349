"""The claim of blueprints/README.md, 'Why no honest G_r gives the paper's control order',
checked with experiments/stairs_orders.py: the unchanged agents in the abstract simulator."""

from __future__ import annotations

import itertools

import pytest

from conftest import blueprint_file, experiment_script
from youbotsim.blueprint import load_blueprint
from youbotsim.team.agents import AgentConfig

@pytest.fixture(scope="module")
def so():
    return experiment_script("stairs_orders")


def test_candidate_edges_run_between_columns_from_lower_to_higher(so) -> None:
    edges = so.candidate_edges(False)
    assert len(edges) == 7
    assert all(so.CELLS[u][0] != so.CELLS[v][0] and so.CELLS[v][1] > so.CELLS[u][1] for u, v in edges)
    assert len(so.candidate_edges(True)) == 7 + 8  # plus the equal-level pairs, both ways


def test_shipped_stairs_order_and_outage(so) -> None:
    bp = load_blueprint(blueprint_file("stairs"))
    r = so.row(bp, (), AgentConfig(), 180.0)
    assert r["control"] == ["s2_base", "s3_base0", "s1_top", "s3_base1", "s2_top", "s3_top"]
    assert r["c_col"] == r["o_col"] == "BBRBRR" and r["blues_out"] and not r["paper"]
    assert r["to"] > r["tc"]  # one blue left for the outage: the robot waits for the reds


@pytest.mark.slow  # 128 abstract runs per priority
@pytest.mark.parametrize("priority", ["direct", "descendants"])
def test_no_lower_to_higher_gr_gives_the_papers_control_order(so, priority) -> None:
    bp = load_blueprint(blueprint_file("stairs"))
    cands = so.candidate_edges(False)
    n = 0
    for mask in itertools.product((0, 1), repeat=len(cands)):
        edges = tuple(c for c, m in zip(cands, mask) if m)
        if not so.acyclic(so.with_gr(bp, edges)):
            continue
        n += 1
        order, _ = so.run(so.with_gr(bp, edges), AgentConfig(priority=priority), None)
        assert len(order) == 6 and tuple(order) != so.PAPER_ORDER, edges
    assert n == 128
