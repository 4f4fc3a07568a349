"""Supplies and network timeouts that make a trial unbuildable are refused before it runs."""

from __future__ import annotations

import pytest
from _blueprints import make_blueprint

from youbotsim.errors import BlueprintError, ConfigError
from youbotsim.physics.world import NetworkConfig, WorldConfig
from youbotsim.scheduling.supply import parse_supply
from youbotsim.team.agent import AgentConfig
from youbotsim.trial.config import check_timeouts
from youbotsim.trial.schedule import check_supply


def _bp(supply: int = 3):
    return make_blueprint([("a", "beam", (), ()), ("b", "beam", (), ()), ("c", "beam", (), ())],
                          {"beam": 10.0}, supply={"beam": supply})


def test_a_short_supply_names_the_type_and_the_first_part_it_cannot_supply():
    with pytest.raises(BlueprintError) as e:
        check_supply(_bp(supply=1), "bp.yaml", (), 1800.0)
    assert e.value.field == "supply" and "from b on" in str(e.value) and "bp.yaml" in str(e.value)
    check_supply(_bp(supply=3), "bp.yaml", (), 1800.0)


@pytest.mark.parametrize("text, what", [
    ("beam:out@0", "from the start for good"),
    ("beam:out@50,return@20", "restores nothing"),
    ("beam:return@100", "restores nothing"),
    ("beam:2@0", "and never more"),
])
def test_a_schedule_that_leaves_the_type_out_is_refused(text, what):
    bp = _bp()
    with pytest.raises(ConfigError, match=what):
        check_supply(bp, "bp.yaml", parse_supply(text, bp), 1800.0)


def test_a_return_after_the_time_limit_and_an_outage_without_return_are_refused():
    bp = _bp()
    events = parse_supply("beam:out_after_first_placed", bp) + parse_supply("beam:return@100000", bp)
    with pytest.raises(ConfigError, match="time limit"):
        check_supply(bp, "bp.yaml", events, 1800.0)
    with pytest.raises(ConfigError, match="add a return"):
        check_supply(bp, "bp.yaml", parse_supply("beam:out_after_first_placed", bp), 1800.0, n_delivery=1)


@pytest.mark.parametrize("text", ["beam:out_after_first_placed,return+180", "beam:out@100,return@200",
                                  "beam:out@100,return+60", "beam:2@0,return@100",
                                  "beam:3@0"])
def test_schedules_that_can_be_met_pass(text):
    bp = _bp()
    check_supply(bp, "bp.yaml", parse_supply(text, bp), 1800.0)


def test_a_request_timeout_shorter_than_the_round_trip_is_refused():
    slow = WorldConfig(network=NetworkConfig(latency_s=1.0, jitter_s=0.02))
    with pytest.raises(ConfigError) as e:
        check_timeouts(AgentConfig(), slow)
    assert e.value.key == "agent.request_timeout" and "round trip" in str(e.value)
    check_timeouts(AgentConfig(request_timeout=10.0), slow)
    with pytest.raises(ConfigError) as e:
        check_timeouts(AgentConfig(request_timeout=100.0), WorldConfig(network=NetworkConfig(latency_s=30.0)))
    assert e.value.key == "agent.failure_timeout"
    check_timeouts(AgentConfig(), WorldConfig())  # the defaults
