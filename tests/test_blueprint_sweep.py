"""``youbotsim sweep blueprints``: specs, files, resume and the table with a fake trial function;
a slow test runs generated blueprints of several kinds on the physics."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from _fake_trials import fake_record
from youbotsim.blueprint import load_blueprint
from youbotsim.cli.main import main
from youbotsim.experiments import blueprint_sweep as B
from youbotsim.experiments import pool
from youbotsim.generate import PHYSICS_KINDS, generate, to_yaml


@pytest.fixture
def fake_physics(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pool, "run_spec", fake_record)


def test_specs_cover_the_kinds_and_write_valid_files(tmp_path: Path) -> None:
    specs = B.blueprint_specs(len(PHYSICS_KINDS), 3, tmp_path)
    assert {s.tag("kind") for s in specs[:-1]} == set(PHYSICS_KINDS)
    assert all(1 <= s.n_assembly <= 3 and 1 <= s.n_delivery <= 3 for s in specs[:-1])
    big = specs[-1]
    assert (big.n_assembly, big.n_delivery) == B.BIG_TEAM and big.tag("parts") >= 40
    for s in specs:
        bp = load_blueprint(s.blueprint)
        assert len(bp) == s.tag("parts")
        assert len({t.grip_width for t in bp.part_types.values()}) == 1  # one finger mount
    again = B.blueprint_specs(2, 3, tmp_path / "again", big=False)  # one seed, the same draws
    assert [(s.trial, s.n_assembly, s.n_delivery, s.tag("generator_seed")) for s in specs[:2]] == \
        [(s.trial, s.n_assembly, s.n_delivery, s.tag("generator_seed")) for s in again]
    assert Path(specs[0].blueprint).read_text() == Path(again[0].blueprint).read_text()


def test_failure_classes() -> None:
    assert B.failure_class(None) == ""
    assert B.failure_class("navigation goal (-0.4, 0.0) m lies in an obstacle") == "planning"
    assert B.failure_class("placement of beam_01/ unreachable: usual way: ...") == "planning"
    assert B.failure_class("structure not standing: a out of tolerance") == "physical"
    assert B.failure_class("time limit of 1800 s reached (20 of 25 placed; youbot0: idle)") == "time"


def test_sweep_runs_resumes_and_tabulates(tmp_path: Path, fake_physics: None, capsys: pytest.CaptureFixture) -> None:
    args = ["sweep", "blueprints", "--count", "3", "--seed", "5", "--out", str(tmp_path), "--quiet", "--jobs", "1"]
    assert main(args) == 0
    assert "4 trials run, 0 reused" in capsys.readouterr().out
    assert main(args) == 0
    assert "0 trials run, 4 reused" in capsys.readouterr().out
    with open(tmp_path / "sweep-blueprints.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["trial"] for r in rows][-1] == "big-wall"
    assert {r["team"] for r in rows[-1:]} == {"4+4"}
    by_index = {int(r["trial"][2:5]): r for r in rows if r["trial"].startswith("bp")}
    assert by_index[2]["success"] == "False" and by_index[2]["class"] == "physical"  # the fake fails index 2
    md = (tmp_path / "sweep-blueprints.md").read_text()
    assert "3 of 4 trials succeeded" in md and "| big-wall | wall | 42 | 4+4 |" in md
    assert "big-wall.yaml" in {p.name for p in (tmp_path / "blueprints").iterdir()}


@pytest.mark.parametrize("flag, value", [("--count", "0"), ("--count", "100000"), ("--max-time", "0"),
                                         ("--max-time", "-5"), ("--max-time", "1e9"), ("--max-time", "nan")])
def test_bad_count_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture, flag: str, value: str) -> None:
    with pytest.raises(SystemExit) as info:  # argparse: the bound is in the flag's type
        main(["sweep", "blueprints", flag, value, "--out", str(tmp_path)])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and flag in err[0]
    assert list(tmp_path.iterdir()) == []  # nothing generated


@pytest.mark.parametrize("kwargs, flag", [({"count": 1001}, "--count"), ({"count": 0}, "--count"),
                                          ({"seed": 2**32}, "--seed"), ({"max_time": 0.0}, "--max-time"),
                                          ({"max_time": float("nan")}, "--max-time"), ({"max_time": 1e9}, "--max-time")])
def test_the_sweep_api_has_the_same_bounds(tmp_path: Path, kwargs: dict, flag: str) -> None:
    from youbotsim.errors import ConfigError
    from youbotsim.experiments.blueprint_sweep import blueprint_specs

    args = {"count": 1, "seed": 0, **kwargs}
    with pytest.raises(ConfigError, match=flag):
        blueprint_specs(args.pop("count"), args.pop("seed"), tmp_path, **args)
    assert list(tmp_path.iterdir()) == []


#: (kind, seed, options, assembly, delivery) of the slow test: one turned and offset, one with
#: two structures, and cubes, stairs and beams on cubes
SLOW_CASES = [
    ("cabin", 1, {"layers": 2, "yaw": 0.5236, "offset": (1.5, 1.0)}, 1, 1),
    ("site", 2, {"structures": 2, "kinds": ("row", "stairs")}, 2, 2),
    ("pyramid", 3, {"base": 3, "depth": 1}, 1, 2),
    ("stairs", 4, {"steps": 3}, 1, 1),
    ("wall", 5, {"length": 4, "height": 2, "bond": "running", "depth": 1}, 2, 1),
]


@pytest.mark.slow
@pytest.mark.parametrize("kind,seed,options,n_a,n_d", SLOW_CASES, ids=[c[0] for c in SLOW_CASES])
def test_generated_blueprints_are_built(tmp_path: Path, kind: str, seed: int, options: dict, n_a: int, n_d: int) -> None:
    from youbotsim.trial.runner import TrialConfig, run_trial

    path = tmp_path / f"{kind}.yaml"
    path.write_text(to_yaml(generate(kind, seed, options)))
    record = run_trial(TrialConfig(str(path), n_a, n_d, seed, max_time=900.0), None)
    assert record["success"], record["failure"]
    assert all(p["placed_at"] is not None and p["standing"] for p in record["parts"])


def test_the_big_structure_gets_more_time(tmp_path: Path) -> None:
    specs = B.blueprint_specs(1, 2, tmp_path)
    assert specs[-1].max_time == B.MAX_TIME * B.BIG_TIME_FACTOR
    n_parts, n_bottleneck = dict(specs[0].tags)["parts"], min(specs[0].n_assembly, specs[0].n_delivery)
    assert specs[0].max_time == max(B.MAX_TIME, B.SECONDS_PER_PART * n_parts / n_bottleneck)


def test_the_time_limit_grows_with_the_parts_per_assembly_robot() -> None:
    """A slow trial is not cut short by a limit meant for small structures: 26 parts for one
    assembly robot get 3900 s, 26 for three get the floor unless one delivery robot serves
    them; no limit stays no limit."""
    assert B.time_limit(1800.0, 26, 1) == 3900.0
    assert B.time_limit(1800.0, 26, 3) == 1800.0
    assert B.time_limit(1800.0, 26, 3, 1) == 3900.0 and B.time_limit(1800.0, 26, 1, 3) == 3900.0
    assert B.time_limit(1800.0, 26, 3, 3) == 1800.0
    assert B.time_limit(1800.0, 42, 4, big=True) == 3600.0
    assert B.time_limit(None, 26, 1) is None


def test_a_max_time_raised_to_the_floor_is_said(tmp_path, caplog) -> None:
    from youbotsim.experiments.blueprint_sweep import blueprint_specs

    with caplog.at_level("WARNING"):
        specs = blueprint_specs(2, 8000, tmp_path, big=False, max_time=5.0)
    assert all(s.max_time > 5.0 for s in specs)
    assert "--max-time 5 s raised to 150 s per part" in caplog.text and "2 of 2 trials" in caplog.text
