"""Tests of ``youbotsim reproduce``: the whole pipeline with a fake trial function (fast), and
one tiny real physics run (slow)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from _fake_trials import fake_record
from youbotsim.experiments import pool
from youbotsim.experiments import runner as E
from youbotsim.cli.main import main


@pytest.fixture
def fake_physics(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pool, "run_spec", fake_record)


def test_reproduce_all_writes_every_table(tmp_path: Path, fake_physics: None, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "repro"
    assert main(["reproduce", "all", "--out", str(out), "--trials", "2", "--jobs", "2", "--quiet"]) == 0
    for name in E.REPRODUCTIONS:
        assert (out / f"{name}.md").is_file() and (out / f"{name}.csv").is_file(), name
    assert (out / "fig6.png").read_bytes()[:4] == b"\x89PNG"
    first = capsys.readouterr().out
    # table1 x2 + trial-03 for fig6, table2 x2, table3 2 x 2
    assert "9 trials run, 0 reused" in first
    t1 = (out / "table1.md").read_text()
    assert "6:11" in t1 and "youbotsim reproduce" in t1
    rec = json.loads((out / "records" / "table3" / "outage-01.json").read_text())
    assert rec["spec"]["supply"] == ["red_cube:out_after_first_placed,return+180"]
    # started again: nothing to run; the tables are rebuilt from the records
    (out / "table2.md").unlink()
    assert main(["reproduce", "all", "--out", str(out), "--trials", "2", "--quiet"]) == 0
    assert "0 trials run, 9 reused" in capsys.readouterr().out
    assert (out / "table2.md").is_file()


def test_reproduce_outage_return(tmp_path: Path, fake_physics: None, capsys: pytest.CaptureFixture) -> None:
    """``reproduce outage_return`` runs the sweep (not part of ``all``) and writes its report."""
    assert "outage_return" not in E.REPRODUCTIONS
    out = tmp_path / "o"
    assert main(["reproduce", "outage_return", "--out", str(out), "--trials", "2", "--quiet"]) == 0
    assert "10 trials run" in capsys.readouterr().out
    md = (out / "outage_return.md").read_text()
    assert "return+240" in md and "Welch" in md and "BBBRRR" in md
    rec = json.loads((out / "records" / "outage_return" / "return120-01.json").read_text())
    assert rec["spec"]["supply"] == ["red_cube:out_after_first_placed,return+120"]


def test_report_only_and_more_trials_reuse(tmp_path: Path, fake_physics: None, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "r"
    assert main(["reproduce", "table1", "--out", str(out), "--trials", "1", "--quiet"]) == 0
    assert main(["reproduce", "table1", "--out", str(out), "--trials", "3", "--quiet"]) == 0
    assert "2 trials run, 1 reused" in capsys.readouterr().out
    (out / "table1.md").unlink()
    assert main(["reproduce", "table1", "--out", str(out), "--trials", "3", "--report-only"]) == 0
    assert "from 3 trial records" in (out / "table1.md").read_text()


def test_protocol_flag_runs_that_protocols_calibration(tmp_path: Path, fake_physics: None,
                                                       capsys: pytest.CaptureFixture) -> None:
    """``--protocol P``: every trial sets ``agent.delivery=P`` and P's calibration, the tables
    say so; the same folder with the other protocol reruns the trials (their spec differs)."""
    cal = E.EXPERIMENTS_DIR / "calibration.yaml"
    default, fitted = E.calibration_protocols(cal)
    for name in fitted:
        out = tmp_path / name
        assert main(["reproduce", "table1", "--out", str(out), "--trials", "1", "--quiet", "--protocol", name]) == 0
        rec = json.loads((out / "records" / "table1" / "trial-00.json").read_text())
        assert [tuple(kv) for kv in rec["spec"]["overrides"]] == list(E.load_calibration(cal, name))
        md = (out / "table1.md").read_text()
        assert f"Delivery protocol `{name}`" in md and "--protocol " + name in md
    out = tmp_path / "default"
    assert main(["reproduce", "table1", "--out", str(out), "--trials", "1", "--quiet"]) == 0
    assert f"Delivery protocol `{default}`" in (out / "table1.md").read_text()
    from youbotsim.cli.reproduce import DELIVERY_PROTOCOLS
    from youbotsim.team.agent import DELIVERY_MODES

    assert sorted(DELIVERY_PROTOCOLS) == sorted(DELIVERY_MODES) == sorted(fitted)
    other = next(n for n in fitted if n != default)
    capsys.readouterr()
    assert main(["reproduce", "table1", "--out", str(out), "--trials", "1", "--quiet", "--protocol", other]) == 0
    assert "1 trials run, 0 reused" in capsys.readouterr().out


def test_fig6_without_records_is_not_measured_like_the_tables(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    (tmp_path / "fig6.png").write_bytes(b"an older chart")
    assert main(["reproduce", "fig6", "--out", str(tmp_path), "--report-only"]) == 0
    page = (tmp_path / "fig6.md").read_text()
    assert "Not measured: no usable record of `table1/trial-" in page
    assert not (tmp_path / "fig6.png").exists()  # no chart of another run beside the page
    assert main(["reproduce", "all", "--out", str(tmp_path), "--report-only"]) == 0
    captured = capsys.readouterr()
    assert "not measured" in captured.out
    # a folder with no records at all (a mistyped --out) is said, not only implied by the tables
    assert "holds none of the" in captured.err and "records these tables are made from" in captured.err


@pytest.mark.parametrize("argv", [
    ["reproduce", "table9", "--out", "x"],
    ["reproduce", "table1", "--out", "x", "--trials", "0"],
    ["reproduce", "table1", "--out", "x", "--jobs", "two"],
    ["reproduce", "table1", "--out", "x", "--executor", "slurm"],
    ["reproduce", "table1", "--out", "x", "--protocol", "teleport"],
    ["reproduce", "table1"],
])
def test_bad_flags_exit_2(argv: list[str], capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_ray_without_ray_is_one_line(tmp_path: Path, fake_physics: None, capsys: pytest.CaptureFixture) -> None:
    try:
        import ray  # noqa: F401
    except ImportError:
        assert main(["reproduce", "table1", "--out", str(tmp_path), "--trials", "1", "--executor", "ray"]) == 2
        assert "Ray is not installed" in capsys.readouterr().err
    else:
        pytest.skip("ray is installed: covered by test_experiments.test_ray_executor")


@pytest.mark.slow
def test_real_physics_square_trial(tmp_path: Path) -> None:
    """One real trial of Table I end to end (about 20 s of CPU)."""
    assert main(["reproduce", "table1", "--out", str(tmp_path), "--trials", "1", "--jobs", "1", "--quiet"]) == 0
    rec = json.loads((tmp_path / "records" / "table1" / "trial-00.json").read_text())
    assert rec["schema"] == "youbotsim.trial/1" and not rec.get("crashed")
    assert rec["spec"]["seed"] == 100 and rec["runtime_s"] > 0
    assert (tmp_path / "records" / "table1" / "trial-00.states.npz").stat().st_size > 1000  # its state log
    assert {r["role"] for r in rec["robots"]} == {"assembly", "delivery"}
    md = (tmp_path / "table1.md").read_text()
    assert "trial-00" in md and "6:11" in md
