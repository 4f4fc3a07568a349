"""Tests of ``youbotsim run``: bad input exits 2 with one line; a short run writes its record
(and its video)."""

from __future__ import annotations

import json

import pytest
from conftest import blueprint_file

from youbotsim.cli.main import main

SQUARE = str(blueprint_file("square"))


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "no/such/blueprint.yaml", "--out", "X"],
        ["run", "no_such_shipped_name", "--out", "X"],
        ["run", SQUARE],  # --out missing
        ["run", SQUARE, "--out", "X", "--assembly", "0"],
        ["run", SQUARE, "--out", "X", "--delivery", "two"],
        ["run", SQUARE, "--out", "X", "--seed", "-1"],
        ["run", SQUARE, "--out", "X", "--fail", "youbot5@10"],
        ["run", SQUARE, "--out", "X", "--fail", "youbot1"],
        ["run", SQUARE, "--out", "X", "--supply", "red_cube:out@3"],
        ["run", SQUARE, "--out", "X", "--supply", "beam:whenever"],
        ["run", SQUARE, "--out", "X", "--supply", "beam:99999999999@10"],  # above the supply bound
        ["run", SQUARE, "--out", "X", "--supply", "beam:" + "9" * 5000 + "@10"],  # too long for int()
        ["run", SQUARE, "--out", "X", "--set", "grip_force"],
        ["run", SQUARE, "--out", "X", "--set", "no_such_param=1"],
        ["run", SQUARE, "--out", "X", "--max-time", "0"],
        ["run", SQUARE, "--out", "X", "--set", "assembly.nope=1"],
        ["run", SQUARE, "--out", "X", "--set", "trial.max_time=soon"],
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, tmp_path, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "X").exists()


def test_short_run_writes_record_and_video(tmp_path, capsys):
    out = tmp_path / "trial"
    code = main(["run", "square", "--assembly", "1", "--delivery", "1", "--seed", "1", "--out", str(out),
                 "--max-time", "12", "--video", "--set", "trial.video_fps=2"])
    assert code == 1  # 12 s is too short to build the square: a recorded failure
    rec = json.loads((out / "record.json").read_text())
    assert rec["failure"].startswith("time limit") and rec["seed"] == 1
    assert rec["parameters"]["trial"]["video_fps"] == 2.0
    video = out / "trial.mp4"
    assert video.exists() and video.stat().st_size > 1000
    import imageio.v2 as imageio

    reader = imageio.get_reader(str(video))
    assert sum(1 for _ in reader) == 25  # 0 ... 12 s at 2 frames per simulated second, from the log
    reader.close()
    assert (out / "states.npz").stat().st_size > 1000  # the state log it was rendered from
    line = capsys.readouterr().out.strip()
    assert "failure: time limit" in line and len(line.splitlines()) == 1


def test_a_bad_set_value_names_the_flag(capsys):
    assert main(["run", "square", "--out", "X", "--set", "grip_force=strong"]) == 2
    err = capsys.readouterr().err
    assert "--set" in err and "grip_force" in err


def test_no_states_removes_an_earlier_trials_state_log(tmp_path, capsys):
    out = tmp_path / "trial"
    assert main(["run", "square", "--seed", "0", "--out", str(out), "--max-time", "2"]) == 1
    assert (out / "states.npz").is_file()
    assert main(["run", "square", "--seed", "1", "--out", str(out), "--max-time", "2", "--no-states"]) == 1
    assert not (out / "states.npz").exists()  # no video of the seed-0 trial beside the seed-1 record
    assert json.loads((out / "record.json").read_text())["seed"] == 1
    assert "states.npz" not in capsys.readouterr().out.splitlines()[-1]


def test_a_run_without_video_removes_an_earlier_trials_video(tmp_path):
    out = tmp_path / "trial"
    out.mkdir()
    (out / "trial.mp4").write_bytes(b"an earlier trial's video")
    assert main(["run", "square", "--seed", "1", "--out", str(out), "--max-time", "2", "--no-states"]) == 1
    assert not (out / "trial.mp4").exists()  # no video of another trial beside this record
