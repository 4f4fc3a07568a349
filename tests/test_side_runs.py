"""experiments/side_runs.py (issue #12 point 4): a table's specs with extra pairs after the
calibration's, and the report of their records (no trial is run here)."""

from __future__ import annotations

import json

import pytest
from conftest import REPO, experiment_script

from youbotsim.experiments import runner as E


@pytest.fixture(scope="module")
def sr():
    return experiment_script("side_runs")


def test_specs_keep_the_seeds_and_put_the_extra_pairs_last(sr):
    base = E.trial_specs(E.load_experiment(E.experiment_path("table3")))
    specs = sr.side_specs("table3", "x", [("delivery.base_speed", "0.5")], groups=["control"],
                          blueprint=str(REPO / "experiments" / "side_runs" / "tower_no_spares.yaml"))
    assert [s.seed for s in specs] == [s.seed for s in base if s.group == "control"]
    assert all(s.experiment == "side-x-table3" for s in specs)
    assert specs[0].overrides == base[0].overrides + (("delivery.base_speed", "0.5"),)
    assert specs[0].blueprint == "experiments/side_runs/tower_no_spares.yaml"
    on_demand = sr.side_specs("table1", "y", protocol="on_demand", trials=2)
    assert len(on_demand) == 2 and ("agent.delivery", "on_demand") in on_demand[0].overrides


def _record(spec, runtime, busy):
    return {
        "spec": json.loads(json.dumps(spec)),  # as a record on disk holds it
        "runtime_s": runtime, "success": True, "provenance": {"commit": "abc1234", "modified": False},
        "robots": [{"name": "a", "role": "assembly", "busy_s": busy[0]},
                   {"name": "d", "role": "delivery", "busy_s": busy[1]}],
        "activity_log": {"a": [], "d": []},
    }


def test_report_names_what_the_run_added_and_compares_with_the_paper(sr):
    import dataclasses

    specs = sr.side_specs("table3", "q", [("agent.cache_one_at_a_time", "true")], trials=1)
    recs = [_record(dataclasses.asdict(s), 500.0, (450.0, 400.0)) for s in specs]
    text = sr.side_report("table3", "q", recs)
    head = text.splitlines()[0]
    assert "calibration `fetch_first` + `agent.cache_one_at_a_time=true`" in head
    assert "blueprint `blueprints/stairs.yaml`" in head and "code abc1234" in head
    rows = [line for line in text.splitlines() if line.startswith("| control") or line.startswith("| outage")]
    assert len(rows) == 2 and "| 1/1 | 500.0" in rows[0] and "| 525.0 |" in rows[0]
    assert "| assembly | 89.3 | 90.0 |" in rows[0]
