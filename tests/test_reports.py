"""Tests of youbotsim.experiments.reports: tables derived from (fake) records, checked by hand."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from _fake_trials import fake_record
from youbotsim.experiments import runner as E
from youbotsim.experiments import reports as R


def _records(tmp_path: Path, name: str, trials: int | None = None) -> tuple[E.Experiment, list[dict]]:
    exp = E.load_experiment(E.experiment_path(name))
    specs = E.trial_specs(exp, trials)
    E.run_trials(specs, tmp_path / "records", trial_fn=fake_record, progress=False, jobs=2)
    return exp, E.load_records(tmp_path / "records", name, specs)


def test_table1_from_records(tmp_path: Path) -> None:
    exp, recs = _records(tmp_path, "table1", trials=4)
    paper = E.load_paper_results()["table1_square"]
    rep = R.derive_team_table(exp, recs, paper, "cmd")
    rows = {r["metric"]: r for r in rep.rows}
    # completed trials are 0..3 (all parts placed): runtimes 360, 370, 380, 390
    assert rows["runtime_s"]["ours_mean"] == pytest.approx(375.0)
    assert rows["runtime_s"]["ours_n"] == 4
    assert rows["runtime_s"]["paper_mean"] == pytest.approx(371.0)
    assert rows["runtime_s"]["met"] == "yes"
    assert rows["assembly_util_pct"]["ours_mean"] == pytest.approx(86.5)
    assert rows["assembly_util_pct"]["met"] == "yes"
    assert rows["delivery_util_pct"]["ours_mean"] == pytest.approx(66.5)
    assert rows["success_rate_pct"]["ours_mean"] == pytest.approx(75.0)  # trial index 2 failed
    assert rows["success_rate_pct"]["met"] == "no"
    assert rows["success_rate_pct"]["paper_mean"] == pytest.approx(90.0)
    assert "6:11" in rep.markdown and "6:15" in rep.markdown and "**no**" in rep.markdown
    md, cs = R.write_report(rep, tmp_path)
    with open(cs) as f:
        got = list(csv.DictReader(f))
    assert [g["metric"] for g in got] == [r["metric"] for r in rep.rows]
    assert float(got[0]["ours_mean"]) == pytest.approx(375.0)


def test_table2_per_robot_columns(tmp_path: Path) -> None:
    exp, recs = _records(tmp_path, "table2", trials=2)
    rep = R.derive_team_table(exp, recs, E.load_paper_results()["table2_tower"], "cmd")
    metrics = [r["metric"] for r in rep.rows]
    assert "assembly_1_util_pct" in metrics and "delivery_2_util_pct" in metrics
    row = next(r for r in rep.rows if r["metric"] == "assembly_1_util_pct")
    assert row["paper_mean"] == pytest.approx((84.8 + 88.9 + 89.9 + 83.3 + 87.8 + 87.2 + 89.7 + 93.0) / 8)


def test_table3_welch_and_order(tmp_path: Path) -> None:
    exp, recs = _records(tmp_path, "table3")
    rep = R.derive_table3(exp, recs, E.load_paper_results()["table3_stairs"], "cmd")
    welch = {(r["metric"], r["group"]): r for r in rep.rows if r["metric"].startswith("welch")}
    # paper's own data: no significant difference
    assert welch[("welch_p_runtime_s", "paper")]["met"] == "yes"
    # ours: completed trials 0 and 1 per group; the outage adds exactly 30 s with equal spread
    ours = welch[("welch_p_runtime_s", "ours")]
    assert ours["ours_ci_low"] < 30.0 < ours["ours_ci_high"]
    assert "Welch" in rep.markdown and "BBBRRR" in rep.markdown


def test_handoffs_aggregate(tmp_path: Path) -> None:
    by = {}
    for name in ("table1", "table2", "table3"):
        _, by[name] = _records(tmp_path, name, trials=2)
    exp = E.load_experiment(E.experiment_path("handoffs"))
    rep = R.derive_handoffs(exp, by, E.load_paper_results()["handoffs"], "cmd")
    row = rep.rows[0]
    # per table: 2 trials x parts handoffs, one failed in trial index 1; table3 has two groups
    attempts = 2 * 4 + 2 * 12 + 4 * 6
    assert row["ours_n"] == attempts
    assert row["ours_mean"] == pytest.approx(100.0 * (attempts - 4) / attempts)
    assert row["paper_mean"] == pytest.approx(100.0 * 112 / 114)
    assert row["met"] == "no"  # fewer than 100 attempts
    assert rep.rows[1]["ours_mean"] == pytest.approx(100.0 * ((attempts - 4) / attempts) ** 12)
    assert "part dropped: 4" in rep.markdown


def test_busy_intervals_leave_out_waiting() -> None:
    rec = {"runtime_s": 100.0, "activity_log": {"a": [
        {"t0": 0.0, "t1": 40.0, "kind": "handoff:take", "phases": [["wait_offer", 5.0, 15.0, "succeeded"]]},
        {"t0": 50.0, "t1": None, "kind": "place", "phases": []}]}}
    assert R.busy_intervals(rec, "a") == [(0.0, 5.0, "handoff"), (15.0, 40.0, "handoff"), (50.0, 100.0, "place")]


def test_activity_chart_png(tmp_path: Path) -> None:
    exp, recs = _records(tmp_path, "table1", trials=1)
    png = R.activity_chart(recs[0], tmp_path / "chart.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fig = E.load_experiment(E.experiment_path("fig6"))
    rep = R.derive_fig6(fig, recs[0], E.load_paper_results()["table1_square"], tmp_path, "cmd")
    assert (tmp_path / "fig6.png").is_file() and "6:22" in rep.markdown  # the paper's trial 4


def test_placement_order_and_formatting() -> None:
    rec = {"parts": [{"type": "red_cube", "placed_at": 3.0}, {"type": "blue_cube", "placed_at": 1.0},
                     {"type": "beam", "placed_at": None}]}
    assert R.placement_order(rec) == "BR"
    assert R._f(math.nan) == "-" and R._pct(0.5) == "50.0"


def test_handoffs_on_the_floor_are_counted_apart(tmp_path: Path) -> None:
    _, recs = _records(tmp_path, "table3", trials=1)
    for r in recs:  # the stairs' cubes go over on the floor
        for h in r["handoffs"]["list"]:
            h["on_floor"] = True
    exp = E.load_experiment(E.experiment_path("handoffs"))
    _, sq = _records(tmp_path / "sq", "table1", trials=1)
    rep = R.derive_handoffs(exp, {"table1": sq, "table3": recs}, E.load_paper_results()["handoffs"], "cmd")
    assert rep.rows[0]["ours_n"] == 4  # the square's beams only
    n_floor = sum(len(r["handoffs"]["list"]) for r in recs)
    assert f"of {n_floor} cubes handed over on the floor" in rep.markdown


def test_outage_return_sweep_report(tmp_path: Path) -> None:
    """experiments/outage_return.yaml: a control and four outage groups; per outage group the
    difference to the control (the fake trial adds exactly 30 s in an outage), Welch's test and
    the placement orders."""
    from youbotsim.experiments.outage import is_outage_sweep

    exp, recs = _records(tmp_path, "outage_return", trials=4)
    assert is_outage_sweep(exp) and not is_outage_sweep(E.load_experiment(E.experiment_path("table3")))
    rep = R.build_report("outage_return", tmp_path, trials=4, write=True)
    diffs = {r["group"]: r for r in rep.rows if r["metric"] == "outage_minus_control_s"}
    assert sorted(diffs) == ["return120", "return180", "return240", "return60"]
    for r in diffs.values():  # every part placed in trials 0..3 (as Table III counts them): +30 s
        assert r["ours_mean"] == pytest.approx(30.0) and r["ours_n"] == 4
        assert r["ours_ci_low"] < 30.0 < r["ours_ci_high"] and r["met"] == "no"  # 30 s > 5 % of 375 s
    p = {r["group"]: r for r in rep.rows if r["metric"] == "welch_p_runtime_s"}
    # t = 30 / (12.91 * sqrt(2 / 4)) = 3.29 with 6 degrees of freedom: p = 0.017
    assert p["return60"]["ours_mean"] == pytest.approx(0.0167, abs=0.002) and p["return60"]["met"] == "no"
    assert "BBBRRR ×4" in rep.markdown and "return+120" in rep.markdown and "Welch" in rep.markdown
    assert (tmp_path / "outage_return.md").is_file() and (tmp_path / "outage_return.csv").is_file()


def test_a_one_trial_outage_table_prints_no_nan(tmp_path: Path) -> None:
    """One trial per group has no spread: the runtime reads '10:07 s', not '10:07 ± nan s'
    (found by a new user's probe of ``reproduce outage_return --trials 1``)."""
    _records(tmp_path, "outage_return", trials=1)
    rep = R.build_report("outage_return", tmp_path, trials=1, write=True)
    assert "nan" not in rep.markdown.lower() and " s |" in rep.markdown
