"""``youbotsim handoff``: exit codes and output (one physics trial per successful call)."""

from __future__ import annotations

import pytest

from youbotsim.cli.main import main


def test_success_exits_0_and_prints_the_outcome(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["handoff", "--seed", "2"]) == 0
    out = capsys.readouterr().out
    assert "success" in out and "pose error" in out and "duration" in out
    assert "beam_00/ handed over in the air" in out


def test_cube_is_handed_over_on_the_floor(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["handoff", "--seed", "0", "--blueprint", "stairs", "--part-type", "red_cube"]) == 0
    out = capsys.readouterr().out
    assert "success" in out and "red_cube_00/ handed over on the floor" in out


@pytest.mark.parametrize(
    "args, flag",
    [(["--blueprint", "stairs", "--part-type", "beam"], "--part-type"),
     (["--blueprint", "no_such_blueprint"], "--blueprint")],
)
def test_bad_scenario_exits_2_naming_the_flag(args: list[str], flag: str,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["handoff", "--seed", "0", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err


def test_failure_exits_1_with_the_reason(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["handoff", "--seed", "0", "--set", "receiver.grip_force=0.05"]) == 1
    out = capsys.readouterr().out
    assert "FAILED" in out and "fell" in out


@pytest.mark.parametrize(
    "pair, key",
    [("no_such_key=1", "no_such_key"), ("grip_force=strong", "grip_force"),
     ("release_timeout=-3", "release_timeout"), ("network.loss=1.5", "network.loss"),
     ("receiver.grip_force=0", "receiver.grip_force"), ("receiver.bogus=1", "receiver.bogus")],
)
def test_bad_set_exits_2_with_one_line_naming_the_key(
    pair: str, key: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["handoff", "--seed", "0", "--set", pair]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and repr(key) in err


def test_bad_video_name_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["handoff", "--seed", "0", "--video", "out.avi"]) == 2
    assert "--video" in capsys.readouterr().err


def test_list_params(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["handoff", "--seed", "0", "--list-params"]) == 0
    out = capsys.readouterr().out
    assert "grip_force = 10.0" in out and "network.latency_s" in out


@pytest.mark.parametrize("pair", ["giver.grip_force=5", "delivery.grip_force=5"])
def test_the_givers_own_parameters_are_taken_as_a_trial_takes_them(pair: str, capsys: pytest.CaptureFixture[str]) -> None:
    """giver.X (delivery.X) and receiver.X (assembly.X) apply to one robot, as in a trial;
    a world parameter under a robot's prefix is refused, not dropped, and named as given."""
    from youbotsim.experiments.handoff import handoff_parameters

    giver, _world, receiver = handoff_parameters((tuple(pair.split("=")),))
    assert giver.grip_force == 5.0 and receiver.grip_force != 5.0
    assert main(["handoff", "--seed", "0", "--set", "receiver.network.loss=0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'receiver.network.loss'" in err


def test_agent_settings_are_refused_for_a_handoff(tmp_path, capsys) -> None:
    """The handoff scenario has no agents: a user's agent.X was accepted and dropped without a
    word (handoff --set agent.priority=bogus ran). The sweep still takes agent.delivery, which
    picks the calibration that applies."""
    from youbotsim.cli import sweep as S
    from youbotsim.cli.main import main

    assert main(["handoff", "--seed", "0", "--set", "agent.priority=bogus"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'agent.priority': does not apply to a handoff" in err[0], err
    assert main(["sweep", "handoff-tolerance", "--values", "0.004", "--trials", "1", "--out", str(tmp_path / "s"),
                 "--set", "agent.lookahead=perhaps"]) == 2
    assert "'agent.lookahead': does not apply to a handoff" in capsys.readouterr().err
    import argparse

    parser = argparse.ArgumentParser()
    S.add_arguments(parser)
    args = parser.parse_args(["handoff-tolerance", "--values", "0.004", "--out", str(tmp_path / "s"),
                              "--trials", "1", "--set", "agent.delivery=on_demand"])
    specs = S.build_specs(args)
    assert len(specs) == 1 and ("agent.delivery", "on_demand") in specs[0].overrides
