"""Tests of ``youbotsim validate``: exit codes and the one-line reports."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import blueprint_file
from youbotsim.cli.main import main

GOOD = """\
name: two cubes
part_types:
  cube: {model: cube_blue.xml, size: [0.04, 0.04, 0.04], tau: 20.0, supply: 2, grip_width: 0.04}
parts:
  - {id: a, type: cube, position: [0.0, 0.0, 0.02]}
  - {id: b, type: cube, position: [0.0, 0.0, 0.06], depends_on: [a]}
"""


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["validate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    "name, summary",
    [
        ("square", "4 parts (beam 4)"),
        ("tower", "12 parts (beam 12)"),
        ("stairs", "6 parts (blue_cube 3, red_cube 3)"),
        ("airplane", "fuselage_panel 32"),
    ],
)
def test_shipped_blueprints_pass(capsys: pytest.CaptureFixture[str], name: str, summary: str) -> None:
    code, out, err = run_cli(capsys, str(blueprint_file(name)))
    assert (code, err) == (0, "")
    assert out.count("\n") == 1 and f"blueprint {name!r}" in out and summary in out


def _one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    "edit, part_id, field",
    [
        (lambda t: t.replace("depends_on: [a]", "depends_on: []"), "b", "depends_on"),
        (lambda t: t.replace("depends_on: [a]", "depends_on: [z]"), "b", "depends_on"),
        (lambda t: t.replace("id: b", "id: a"), "a", "id"),
        (lambda t: t.replace("[0.0, 0.0, 0.06]", "[0.0, 0.0, .nan]"), "b", "position"),
        (lambda t: t.replace("[0.0, 0.0, 0.06]", "[0.0, 0.0, 0.03]"), "b", "position"),
        (lambda t: t.replace("type: cube, position: [0.0, 0.0, 0.06]", "type: cub, position: [0.0, 0.0, 0.06]"),
         "b", "type"),
        (lambda t: t.replace("depends_on: [a]", "depends_on: [a], reach_frist: []"), "b", "reach_frist"),
        (lambda t: t.replace("[0.0, 0.0, 0.02]}", "[0.0, 0.0, 0.02], depends_on: [b]}"), "a", "depends_on"),
        (lambda t: t.replace("tau: 20.0", "tau: 0"), "cube", "tau"),
    ],
)
def test_errors_are_one_line_naming_file_part_and_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], edit, part_id: str, field: str
) -> None:
    path = tmp_path / "bad.yaml"
    text = edit(GOOD)
    assert text != GOOD
    path.write_text(text)
    code, out, err = run_cli(capsys, str(path))
    assert code == 2 and out == ""
    line = _one_error_line(err)
    assert str(path) in line and (f"part {part_id!r}" in line or f"part type {part_id!r}" in line) and f"field {field!r}" in line


@pytest.mark.parametrize(
    "content, needle",
    [
        (None, "no such file"),
        (b"\x7fELF\x02\x01\x01\x00\x00\x00binary\xff\xfe", "binary"),
        (b"\xff\xfe\xfa garbage", "UTF-8"),
        (b"", "empty"),
        (b"- name: x\n- parts: []\n", "top level must be a mapping"),
        (b"name: x\n  part_types: [\n", "YAML syntax error at line"),
        (b"name: x\nparts: 3\npart_types: {}\n", "non-empty"),
    ],
)
def test_file_level_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes | None,
                           needle: str) -> None:
    path = tmp_path / "f.yaml"
    if content is not None:
        path.write_bytes(content)
    code, out, err = run_cli(capsys, str(path))
    assert code == 2 and out == ""
    line = _one_error_line(err)
    assert str(path) in line and needle in line


def test_directory_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(capsys, str(tmp_path))
    assert code == 2 and "directory" in _one_error_line(err)


def test_cycle_is_printed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "cycle.yaml"
    path.write_text(GOOD.replace("[0.0, 0.0, 0.02]}", "[0.0, 0.0, 0.02], reach_first: [b]}"))
    code, _, err = run_cli(capsys, str(path))
    line = _one_error_line(err)
    assert code == 2 and "a -> b -> a" in line and "field 'reach_first'" in line


def test_as_a_real_process(tmp_path: Path) -> None:
    """The console entry point: exit codes and streams as a user sees them, no traceback."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    cmd = [sys.executable, "-m", "youbotsim.cli.main", "validate"]
    good = subprocess.run(cmd + [str(blueprint_file("tower"))], capture_output=True, text=True, env=env)
    assert good.returncode == 0 and good.stderr == "" and "12 parts" in good.stdout
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD.replace("depends_on: [a]", "depends_on: []"))
    proc = subprocess.run(cmd + [str(bad)], capture_output=True, text=True, env=env)
    assert proc.returncode == 2 and proc.stdout == ""
    line = _one_error_line(proc.stderr)
    assert str(bad) in line and "part 'b'" in line and "field 'depends_on'" in line
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)  # missing FILE argument
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1
