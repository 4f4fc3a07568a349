"""Tests of ``youbotsim figure2`` (few runs, so it stays fast)."""

from __future__ import annotations

import argparse
import csv
import json

import pytest
from conftest import blueprint_file

from youbotsim.blueprint import load_blueprint
from youbotsim.cli import figure2
from youbotsim.cli.main import main
from youbotsim.errors import ConfigError
from youbotsim.experiments.figure2 import run_figure2


def test_figure2_writes_csv_png_json(tmp_path, capsys):
    rc = figure2.run(argparse.Namespace(runs=2, out=str(tmp_path), seed=5))
    assert rc == 0
    printed = capsys.readouterr().out
    for name in ("figure2.csv", "figure2.png", "figure2.json"):
        assert (tmp_path / name).stat().st_size > 0 and name in printed
    doc = json.loads((tmp_path / "figure2.json").read_text())
    runs = doc["runs"]
    assert [(r["algorithm"], r["seed"]) for r in runs] == [
        ("original", 5), ("original", 6), ("supply_aware", 5), ("supply_aware", 6)
    ]
    assert all(r["completed"] and r["violations"] == 0 and r["completion_time"] > 80.0 for r in runs)
    with open(tmp_path / "figure2.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0]["t"] == "0" and float(rows[-1]["t"]) >= max(r["completion_time"] for r in runs) - 1
    # Same seed, same algorithm state until the outage: the curves coincide before t = 20.
    assert all(r["original"] == r["supply_aware"] for r in rows[:20])
    assert (tmp_path / "figure2.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_figure2_rejects_bad_flags(tmp_path, capsys):
    assert main(["figure2", "--runs", "0", "--out", str(tmp_path / "unused")]) == 2
    assert "runs" in capsys.readouterr().err
    assert main(["figure2", "--priority", "sideways", "--out", str(tmp_path / "unused")]) == 2
    assert "priority" in capsys.readouterr().err
    assert not (tmp_path / "unused").exists()


def test_figure2_needs_the_panel_type():
    with pytest.raises(ConfigError, match="fuselage_panel"):
        run_figure2(load_blueprint(blueprint_file("square")), runs=1, progress=False)
