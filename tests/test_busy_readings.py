"""youbotsim.experiments.busy_readings: a record's runtime split into busy, waits, part in hand
at the cell, holding elsewhere and empty-handed idle."""

from __future__ import annotations

import pytest

from youbotsim.experiments.busy_readings import READINGS, TO_LAST_TASK, robot_times, utilization


def _act(t0, t1, kind, ok=True, wait=0.0):
    return {"t0": t0, "t1": t1, "kind": kind, "detail": "", "ok": ok, "wait_s": wait, "phases": []}


def _record(success=True):
    # delivery: fetch 0-10, holds idle 10-15 (no slot), travels 15-20, waits at the cell 20-30,
    # gives 30-40, idle empty 40-50, fetches 50-60 (a failed pick: nothing in hand), idle to 100
    delivery = [
        _act(0, 10, "fetch"),
        _act(15, 20, "travel:assembly"),
        _act(30, 40, "handoff:give"),
        _act(50, 60, "fetch", ok=False),
    ]
    # assembly: takes 25-45 (5 s of it waiting for the offer), places 45-100
    assembly = [_act(25, 45, "handoff:take", wait=5.0), _act(45, 100, "place")]
    return {
        "runtime_s": 100.0,
        "success": success,
        "robots": [
            {"name": "a", "role": "assembly", "busy_s": 70.0},
            {"name": "d", "role": "delivery", "busy_s": 35.0},
        ],
        "activity_log": {"a": assembly, "d": delivery},
    }


def test_split_adds_up_and_names_each_wait():
    times = {t.robot: t for t in robot_times(_record())}
    d, a = times["d"], times["a"]
    assert (d.at_cell, d.holding, d.waits) == pytest.approx((10.0, 5.0, 0.0))
    assert d.empty == pytest.approx(10.0 + 40.0)
    assert a.waits == pytest.approx(5.0) and a.empty == pytest.approx(25.0)
    for t in (a, d):
        assert t.busy + t.waits + t.at_cell + t.holding + t.empty == pytest.approx(t.runtime)


def test_readings_add_their_fields():
    d = {t.robot: t for t in robot_times(_record())}["d"]
    assert d.share(*READINGS["as counted"]) == pytest.approx(35.0)
    assert d.share(*READINGS["+ at the cell, part in hand"]) == pytest.approx(45.0)
    assert d.share(*READINGS["+ any holding"]) == pytest.approx(50.0)
    assert d.tail == pytest.approx(40.0) and d.share_to_last_task() == pytest.approx(100.0 * 35.0 / 60.0)
    assert utilization([_record()], "assembly", TO_LAST_TASK) == pytest.approx([70.0])


def test_clipped_at_the_runtime_and_failed_trials_left_out():
    rec = _record()
    rec["activity_log"]["d"].append(_act(90, 130, "travel:cache"))
    rec["robots"][1]["busy_s"] = 45.0
    d = {t.robot: t for t in robot_times(rec)}["d"]
    assert d.empty == pytest.approx(10.0 + 30.0)
    assert d.busy + d.waits + d.at_cell + d.holding + d.empty == pytest.approx(100.0)
    assert utilization([rec, _record(success=False)], "delivery") == pytest.approx([45.0])


def test_side_run_table_puts_the_paper_beside_ours():
    from youbotsim.experiments.busy_readings import side_run_table
    from youbotsim.experiments.config import load_paper_results

    text = side_run_table("table1", {"trial": [_record(), _record(success=False)]}, load_paper_results(),
                          readings=("as counted", "+ at the cell, part in hand"))
    rows = [line for line in text.splitlines() if line.startswith("| trial") or line.startswith("| |")]
    assert len(rows) == 2
    assert "| trial | 1/2 | 100.0" in rows[0] and "| 371.0 |" in rows[0]
    # the mean of the paper's ten trials (its Avg row says 86.1)
    assert rows[0].endswith("| assembly | 86.0 | 70.0 | 70.0 |")
    assert rows[1].endswith("| delivery | 64.7 | 35.0 | 45.0 |")


def test_a_part_held_after_driving_out_of_the_caches_way_waits_at_the_cell():
    # fetch 0-10, out of the cache's way 10-18 (to the waiting poses at the cell), idle there
    # with the part 18-30: at the cell, as after a travel to the assembly robot
    rec = _record()
    rec["activity_log"]["d"] = [_act(0, 10, "fetch"), _act(10, 18, "travel:aside"), _act(30, 40, "handoff:give")]
    d = {t.robot: t for t in robot_times(rec)}["d"]
    assert (d.at_cell, d.holding) == pytest.approx((12.0, 0.0))
