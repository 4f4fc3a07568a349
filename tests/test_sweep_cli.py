"""Tests of ``youbotsim sweep`` with a fake trial function (no physics)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from _fake_trials import fake_record
from youbotsim.experiments import pool
from youbotsim.experiments import runner as E
from youbotsim.cli.main import main
from youbotsim.cli import sweep as S
from youbotsim.errors import ConfigError


@pytest.fixture
def fake_physics(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pool, "run_spec", fake_record)


def _csv(path: Path) -> list[dict[str, str]]:
    with open(path) as f:
        return list(csv.DictReader(f))


def test_handoff_tolerance_sweep(tmp_path: Path, fake_physics: None) -> None:
    assert main(["sweep", "handoff-tolerance", "--values", "0.001", "0.004", "--trials", "4", "--out", str(tmp_path),
                 "--quiet"]) == 0
    rows = _csv(tmp_path / "sweep-handoff-tolerance.csv")
    assert [float(r["value"]) for r in rows] == [0.001, 0.004]
    assert [int(r["successes"]) for r in rows] == [2, 4]  # the fake misses odd trials below 2 mm
    assert float(rows[1]["handoff_time_s"]) == pytest.approx(10 + 4 + 1.5)
    assert (tmp_path / "sweep-handoff-tolerance.png").read_bytes()[:4] == b"\x89PNG"
    assert "| handoff_position_tolerance [m] |" in (tmp_path / "sweep-handoff-tolerance.md").read_text()
    rec = E.load_records(tmp_path / "records", "sweep-handoff-tolerance")[0]
    assert ["handoff_position_tolerance", "0.001"] in rec["spec"]["overrides"]


def test_sweep_fixed_set_pairs(tmp_path: Path, fake_physics: None) -> None:
    assert main(["sweep", "handoff-tolerance", "--values", "0.004", "--trials", "1", "--out", str(tmp_path),
                 "--set", "localization.position_noise_m=0.005", "--quiet"]) == 0
    rec = E.load_records(tmp_path / "records", "sweep-handoff-tolerance")[0]
    assert ["localization.position_noise_m", "0.005"] in rec["spec"]["overrides"]
    assert main(["sweep", "handoff-tolerance", "--values", "0.004", "--out", str(tmp_path),
                 "--set", "localization.bogus=1"]) == 2


def test_sweep_runs_the_calibration_of_its_protocol(tmp_path: Path, fake_physics: None) -> None:
    """``--set agent.delivery=P`` picks P's calibration (one per protocol, fitted on Table I)."""
    cal = E.EXPERIMENTS_DIR / "calibration.yaml"
    default, fitted = E.calibration_protocols(cal)
    for name in fitted:
        out = tmp_path / name
        assert main(["sweep", "team", "--assembly", "1", "--delivery", "1", "--blueprint", "square", "--trials", "1",
                     "--out", str(out), "--set", f"agent.delivery={name}", "--quiet"]) == 0
        rec = E.load_records(out / "records", "sweep-team")[0]
        pairs = [tuple(kv) for kv in rec["spec"]["overrides"]]
        assert pairs[: len(E.load_calibration(cal, name))] == list(E.load_calibration(cal, name))
    assert S.sweep_defaults()[1] == E.load_calibration(cal, default)
    assert main(["sweep", "team", "--assembly", "1", "--delivery", "1", "--blueprint", "square", "--out",
                 str(tmp_path / "x"), "--set", "agent.delivery=teleport"]) == 2


def test_team_sweep(tmp_path: Path, fake_physics: None) -> None:
    assert main(["sweep", "team", "--assembly", "1..2", "--delivery", "1,3", "--blueprint", "square",
                 "--trials", "2", "--out", str(tmp_path), "--quiet"]) == 0
    rows = _csv(tmp_path / "sweep-team-square.csv")
    assert [(r["assembly"], r["delivery"]) for r in rows] == [("1", "1"), ("1", "3"), ("2", "1"), ("2", "3")]
    assert float(rows[0]["runtime_s"]) == pytest.approx(365.0)
    assert float(rows[3]["runtime_s"]) == pytest.approx(365.0 - 15.0)
    assert (tmp_path / "sweep-team-square.png").is_file()
    assert (tmp_path / "sweep-team-square.md").read_text().startswith("# Sweep: team ratio, square")
    # another blueprint's sweep into the same folder keeps the first one's table
    assert main(["sweep", "team", "--assembly", "1", "--delivery", "1", "--blueprint", "tower",
                 "--out", str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "sweep-team-tower.md").is_file() and len(_csv(tmp_path / "sweep-team-square.csv")) == 4


def test_failure_sweep_is_seeded(tmp_path: Path, fake_physics: None) -> None:
    args = ["sweep", "failures", "--blueprint", "square", "--assembly", "1", "--delivery", "2", "--trials", "3",
            "--baseline", "2", "--roles", "delivery", "--window", "10,50", "--out", str(tmp_path), "--quiet"]
    assert main(args) == 0
    rows = _csv(tmp_path / "sweep-failures-square.csv")
    assert len(rows) == 3 and all(r["role"] == "delivery" and r["robot"] in ("youbot1", "youbot2") for r in rows)
    assert all(10 <= float(r["t_kill_s"]) <= 50 for r in rows)
    # the fake adds 20 s to a trial with a failure; the baseline's mean is 365 s
    assert float(rows[0]["cost_s"]) == pytest.approx(20.0 + 0.0 - 5.0)
    again = S.failure_specs("blueprints/square.yaml", 1, 2, 3, 2, [10, 50], ["delivery"], 7000, ())
    assert [s.fail for s in again] == [s.fail for s in S.failure_specs("blueprints/square.yaml", 1, 2, 3, 2,
                                                                        [10, 50], ["delivery"], 7000, ())]


def test_parse_range() -> None:
    assert S.parse_range("1..4", "--assembly") == [1, 2, 3, 4]
    assert S.parse_range("2,3", "--assembly") == [2, 3]
    for bad in ("0..2", "a..b", ""):
        with pytest.raises(ConfigError):
            S.parse_range(bad, "--assembly")


@pytest.mark.parametrize("argv", [
    ["sweep", "team", "--assembly", "0..2", "--out", "x"],
    ["sweep", "handoff-tolerance", "--values", "abc", "--out", "x"],
    ["sweep", "handoff-tolerance", "--parameter", "nope", "--out", "x"],
    ["sweep", "failures", "--roles", "janitor", "--out", "x"],
    ["sweep", "team", "--blueprint", "castle", "--out", "x"],
])
def test_bad_sweep_flags_exit_2(argv: list[str], capsys: pytest.CaptureFixture) -> None:
    assert main(argv) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, needles", [
    (["--values", "0.004", "0"], ("--values", "'handoff_position_tolerance=0'", "(0, 0.05]")),
    (["--parameter", "bogus", "--values", "1"], ("--parameter", "'bogus'", "unknown parameter")),
    (["--values", "0.001", "0.002", "0.001"], ("--values", "'0.001'", "given twice")),
])
def test_a_bad_swept_value_or_parameter_names_its_flag(argv: list[str], needles: tuple[str, ...],
                                                       capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    # every value is checked before anything runs (the second here, not only the first), and
    # the error names --values or --parameter, not a --set never given
    assert main(["sweep", "handoff-tolerance", *argv, "--trials", "1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(n in err[0] for n in needles), err
    assert not (tmp_path / "records").exists()


@pytest.mark.parametrize("argv, flag", [
    (["sweep", "team", "--count", "5"], "--count"),
    (["sweep", "handoff-tolerance", "--assembly", "1..2", "--values", "0.01"], "--assembly"),
    (["sweep", "team", "--window", "1,2"], "--window"),
    (["sweep", "blueprints", "--values", "0.1"], "--values"),
    (["sweep", "blueprints", "--trials", "2"], "--trials"),
    (["sweep", "failures", "--no-big"], "--no-big"),
])
def test_a_flag_of_another_sweep_is_refused_before_anything_runs(argv: list[str], flag: str, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{flag}: is not a flag of sweep {argv[1]}" in err
    assert not out.exists()  # nothing ran, nothing was written


def test_a_swept_parameter_s_table_is_in_its_own_unit(tmp_path: Path, fake_physics: None) -> None:
    assert main(["sweep", "handoff-tolerance", "--parameter", "grip_force", "--values", "2", "8", "--trials", "1",
                 "--out", str(tmp_path), "--quiet"]) == 0
    assert "| grip_force [N] |" in (tmp_path / "sweep-handoff-tolerance-grip_force.md").read_text()


def test_sweeps_of_two_parameters_into_one_folder_keep_both_tables(tmp_path: Path, fake_physics: None) -> None:
    args = ["--trials", "1", "--out", str(tmp_path), "--quiet"]
    assert main(["sweep", "handoff-tolerance", "--values", "0.001", "0.004", *args]) == 0
    assert main(["sweep", "handoff-tolerance", "--parameter", "grip_force", "--values", "2", "8", *args]) == 0
    assert "| handoff_position_tolerance [m] |" in (tmp_path / "sweep-handoff-tolerance.md").read_text()
    assert "| grip_force [N] |" in (tmp_path / "sweep-handoff-tolerance-grip_force.md").read_text()
    assert [float(r["value"]) for r in _csv(tmp_path / "sweep-handoff-tolerance.csv")] == [0.001, 0.004]
    assert [float(r["value"]) for r in _csv(tmp_path / "sweep-handoff-tolerance-grip_force.csv")] == [2, 8]


def test_param_units_come_from_the_parameters_docs() -> None:
    from youbotsim.skills.params import param_unit

    assert (param_unit("grip_force"), param_unit("base_speed"), param_unit("handoff_orientation_tolerance"),
            param_unit("handoff_retries"), param_unit("arm_speed_scale")) == ("N", "m/s", "rad", "", "")
