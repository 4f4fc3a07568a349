"""The Python API (youbotsim.make, Trial, TrialRecord): building by name, path or object,
typed parameters, stepping, the typed record."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import REPO, blueprint_file

import youbotsim as ys
from youbotsim.errors import BlueprintError, ConfigError
from youbotsim.trial.config import TrialConfig
from youbotsim.trial.loop import Phase, Trial
from youbotsim.trial.record import PartRecord, RobotRecord, TrialRecord
from youbotsim.trial.runner import run_trial

#: simulated seconds of the short trials here: a few handoffs into the square
SHORT = 30.0


def test_importing_the_package_does_not_import_mujoco():
    code = ("import sys, youbotsim as ys; assert 'mujoco' not in sys.modules; "
            "assert callable(ys.make) and ys.TrialRecord and ys.SupplyEvent and ys.Failure and ys.Trial; "
            "assert 'make' in dir(ys)")
    subprocess.run([sys.executable, "-c", code], check=True, env={"PYTHONPATH": str(REPO / "src")})
    with pytest.raises(AttributeError):
        ys.no_such_name  # noqa: B018


@pytest.mark.parametrize("how", ["name", "path", "object"])
def test_make_takes_a_name_a_path_or_a_blueprint(how):
    path = blueprint_file("square")
    spec = {"name": "square", "path": path, "object": ys.load_blueprint(path)}[how]
    trial = ys.make(spec, seed=0, max_time=SHORT)
    assert isinstance(trial, Trial) and trial.blueprint.name == "square"
    assert trial.blueprint_file == str(path)
    assert not trial.done and trial.phase is Phase.RUNNING
    with pytest.raises(ConfigError, match="not ended"):
        trial.record  # noqa: B018
    assert not hasattr(trial, "record")  # (not an exception)


@pytest.mark.parametrize("change, field", [
    ("gp_cycle", "depends_on"), ("unknown_type", "type"), ("missing_ref", "depends_on"),
    ("nan", "position"), ("duplicate", "id"),
])
def test_a_blueprint_changed_in_python_is_checked_as_a_file_is(change, field):
    """A blueprint object given to ``make`` (built or changed in Python, without a file's
    checks) is validated like a file's: one BlueprintError naming the part and the field, not
    a trial that runs to its time limit or a KeyError."""
    import dataclasses

    bp = ys.load_blueprint("square")
    parts = list(bp.parts)
    first, second = parts[0], parts[1]
    if change == "gp_cycle":
        parts[0] = dataclasses.replace(first, depends_on=(*first.depends_on, second.id))
        parts[1] = dataclasses.replace(second, depends_on=(*second.depends_on, first.id))
    elif change == "unknown_type":
        parts[0] = dataclasses.replace(first, type="bem")
    elif change == "missing_ref":
        parts[0] = dataclasses.replace(first, depends_on=("nope",))
    elif change == "nan":
        pose = dataclasses.replace(first.pose, position=(float("nan"), 0.0, 0.0))
        parts[0] = dataclasses.replace(first, pose=pose)
    else:
        parts[1] = dataclasses.replace(second, id=first.id)
    bad = dataclasses.replace(bp, parts=tuple(parts))
    with pytest.raises(BlueprintError) as info:
        ys.make(bad, seed=0, max_time=SHORT)
    assert info.value.field == field, str(info.value)


def test_load_blueprint_by_name_or_path():
    assert ys.load_blueprint("tower").name == ys.load_blueprint(blueprint_file("tower")).name
    with pytest.raises(ConfigError, match="shipped"):
        ys.load_blueprint("no_such_blueprint")


def test_params_are_typed():
    trial = ys.make("square", assembly=1, delivery=2, params={
        "grip_force": 8.0, "handoff_retries": 2, "network.latency_s": 0.1, "agent.supply_aware": False,
        "agent.priority": "descendants", "trial.stall_timeout": 50, "assembly.arm_speed_scale": 0.5,
    }, max_time=900)
    p = trial.parameters
    assert p.skills.grip_force == 8.0 and p.skills.handoff_retries == 2
    assert p.world.network.latency_s == 0.1
    assert p.agent.supply_aware is False and p.agent.priority == "descendants"
    assert trial.config.stall_timeout == 50 and trial.config.max_time == 900.0
    assert trial.executor.role_params["assembly"].arm_speed_scale == 0.5


@pytest.mark.parametrize("params, key", [
    ({"nope": 1.0}, "nope"),
    ({"grip_force": "strong"}, "grip_force"),
    ({"grip_force": -1.0}, "grip_force"),
    ({"grip_force": object()}, "grip_force"),
    ({"handoff_retries": 1.5}, "handoff_retries"),
    ({"agent.heartbeat_period": 0.0}, "agent.heartbeat_period"),
    ({"trial.max_time": True}, "trial.max_time"),
    ({"assembly.nope": 1}, "assembly.nope"),
    ({"receiver.nope": 1}, "receiver.nope"),  # named as given (it is assembly.nope)
])
def test_bad_params_are_refused_naming_the_key(params, key):
    with pytest.raises(ConfigError) as err:
        ys.make("square", params=params)
    assert err.value.key == key and err.value.source == "params"


def test_the_handoff_role_names_mean_the_trial_roles_that_play_them():
    trial = ys.make("square", params={"receiver.grip_force": 8.0, "giver.arm_speed_scale": 0.5})
    assert dict(trial.config.overrides) == {"assembly.grip_force": 8.0, "delivery.arm_speed_scale": 0.5}
    assert trial.executor.role_params["assembly"].grip_force == 8.0
    assert trial.executor.role_params["delivery"].arm_speed_scale == 0.5


def test_bad_arguments_are_refused():
    with pytest.raises(ConfigError, match="not a part type"):
        ys.make("square", supply=[ys.SupplyEvent.at(1.0, "red_cube", 0)])
    with pytest.raises(ConfigError, match="not a part type"):
        ys.make("square", supply=["red_cube:out@1"])
    with pytest.raises(ConfigError, match="not a robot"):
        ys.make("square", failures=[ys.Failure("youbot5", 1.0)])
    with pytest.raises(ConfigError, match="not a robot"):
        ys.make("square", failures=["youbot5@1"])
    with pytest.raises(ConfigError, match="mp4"):
        ys.make("square", video="trial.avi")
    with pytest.raises(ConfigError):
        ys.make("square", assembly=0)
    with pytest.raises(ConfigError):
        ys.make("square", max_time="long")


class _Sink:
    """A frame sink that counts its calls."""

    def __init__(self) -> None:
        self.frames = 0
        self.closed = False

    def __call__(self, world) -> None:
        self.frames += 1

    def close(self) -> None:
        self.closed = True


@pytest.fixture(scope="module")
def short_record() -> TrialRecord:
    return ys.make("square", seed=3, max_time=SHORT).run()


def test_stepping_gives_the_same_record_as_run(short_record):
    sinks: list[_Sink] = []

    def video(model, extent, config):
        (x0, y0), (x1, y1) = extent
        assert x0 < x1 and y0 < y1
        sinks.append(_Sink())
        return sinks[0]

    trial = Trial(TrialConfig(str(blueprint_file("square")), seed=3, max_time=SHORT), video=video)
    steps = 0
    while not trial.done:
        trial.step()
        steps += 1
    trial.step()  # a no-op once done
    rec = trial.record
    assert rec.comparable() == short_record.comparable()
    assert rec.failure.startswith("time limit") and not rec.success
    assert sinks[0].closed and sinks[0].frames == steps == rec.wall["video_frames"]
    assert steps == round(rec.runtime_s / rec.parameters["control_period"])


def test_run_trial_is_the_same_trial(short_record):
    rec = run_trial(TrialConfig(str(blueprint_file("square")), seed=3, max_time=SHORT))
    assert TrialRecord.from_dict(rec).comparable() == short_record.comparable()


def test_the_record_is_typed_and_round_trips(short_record, tmp_path):
    rec = short_record
    assert isinstance(rec.robots[0], RobotRecord) and isinstance(rec.parts[0], PartRecord)
    assert [r.name for r in rec.robots] == ["youbot0", "youbot1"]
    assert set(rec.utilization) == {"youbot0", "youbot1"}
    assert rec.handoffs.attempts >= rec.handoffs.successes
    d = rec.to_dict()
    assert list(d)[:3] == ["schema", "blueprint", "seed"] and list(d)[-2:] == ["wall", "provenance"]
    assert TrialRecord.from_dict(d).to_dict() == d
    text = rec.to_json()
    again = TrialRecord.from_json(text)
    assert again.to_json() == text and again.comparable() == rec.comparable()
    path = rec.write(tmp_path / "record.json")
    assert json.loads(path.read_text()) == json.loads(text)
    assert TrialRecord.load(path) == again
    with pytest.raises(ConfigError):
        TrialRecord.from_json("[1, 2]")
    with pytest.raises(ConfigError, match="missing keys"):
        TrialRecord.from_dict({"schema": "youbotsim.trial/1"})


def test_typed_failures_and_supply_reach_the_trial():
    rec = ys.make("square", seed=0, failures=[ys.Failure("youbot1", 5.0)], max_time=SHORT).run()
    assert rec.failure == "every delivery robot failed"
    assert rec.robots[1].failed_at == pytest.approx(5.0, abs=0.05)
    assert rec.parameters["fail"] == [["youbot1", 5.0]]
    rec = ys.make("square", seed=0, supply=[ys.SupplyEvent.at(0.0, "beam", 0), ys.SupplyEvent.at(20.0, "beam", None)],
                  max_time=SHORT).run()
    assert rec.supply_log[0]["available"] == 0 and rec.supply_log[1]["available"] > 0
    assert rec.parameters["supply"] == ["beam:out@0", "beam:return@20"]
    # out from the start for good: refused before anything runs (it could only stall)
    with pytest.raises(ys.ConfigError, match="from the start for good"):
        ys.make("square", seed=0, supply=[ys.SupplyEvent.at(0.0, "beam", 0)], max_time=SHORT)


@pytest.mark.parametrize("blueprint, kwargs, needle", [
    ("square", {"video": "/proc/nonexist/x.mp4"}, "video"),
    ("square", {"on_step": 5}, "on_step"),
    ("square", {"supply": None}, "supply"),
    ("square", {"supply": "beam:out@5"}, "put it in a list"),
    ("square", {"params": "grip_force=3"}, "params"),
    ("square", {"params": [("grip_force", 3.0)]}, "params"),
    ("square", {"failures": [("youbot0",)]}, "failures"),
    ("square", {"failures": [3]}, "failures"),
    ("square", {"failures": None}, "failures"),
    (None, {}, "blueprint"),
    (5, {}, "blueprint"),
    ("square", {"assembly": 17}, "assembly"),
    ("square", {"delivery": 17}, "delivery"),
    ("square", {"seed": 2**32}, "seed"),
    ("square", {"seed": 2**70}, "seed"),
    ("square", {"max_time": 1e12}, "max_time"),
])
def test_make_refuses_bad_arguments_up_front_naming_them(blueprint, kwargs, needle):
    with pytest.raises(ConfigError, match=needle):
        ys.make(blueprint, **kwargs)


def test_make_takes_the_bounds_themselves():
    trial = ys.make("square", assembly=16, delivery=1, seed=2**32 - 1, max_time=86400.0)
    assert trial.config.n_assembly == 16 and trial.config.seed == 2**32 - 1


@pytest.mark.parametrize("content, needle", [(bytes(range(256)), "UTF-8"), (b"\xff\xfe{}", "UTF-8"),
                                             (b"[1, 2]", "JSON list"), (b"7", "JSON int"), (b"{", "cannot read")])
def test_loading_a_file_that_is_not_a_record_is_a_config_error(tmp_path, content, needle):
    path = tmp_path / "record.json"
    path.write_bytes(content)
    with pytest.raises(ConfigError, match=needle) as info:
        TrialRecord.load(path)
    assert str(path) in str(info.value)


def test_make_refuses_what_run_refuses_physically(tmp_path):
    # a part type whose size is not its model's: `youbotsim run` refuses it before any scene is
    # built; a trial made from Python must refuse it too, not run and idle to the time limit
    text = blueprint_file("square").read_text().replace("model: beam.xml", "model: cube_blue.xml")
    path = tmp_path / "wrong_size.yaml"
    path.write_text(text)
    with pytest.raises(ys.BlueprintError, match="collision box of its model"):
        ys.make(path, seed=0, max_time=SHORT)


def test_make_refuses_yaml_text_and_unusable_paths_as_config_errors():
    with pytest.raises(ConfigError, match="line breaks"):
        ys.make(blueprint_file("square").read_text())
    with pytest.raises(ConfigError, match="not a usable file path"):
        ys.make("x" * 300)


def test_make_takes_numpy_integers_and_bounds_failure_times():
    import numpy as np

    trial = ys.make("square", seed=np.int64(3), assembly=np.int32(1), max_time=SHORT)
    assert trial.config.seed == 3 and type(trial.config.seed) is int
    with pytest.raises(ConfigError, match="from 0 to 86400"):
        ys.make("square", failures=["youbot0@1e12"])
    with pytest.raises(ConfigError, match="from 0 to 86400"):
        ys.Failure("youbot0", 1e12)


def test_a_video_from_a_script_without_a_main_guard(tmp_path):
    """``ys.make(video=...)`` in a plain script (no ``if __name__ == "__main__"``): the render
    workers are forked, so they do not run the script, and its trial, again (spawned workers
    did, and the pool broke: "An attempt has been made to start a new process before the
    current process has finished its bootstrapping phase")."""
    script = tmp_path / "v.py"
    script.write_text("import youbotsim as ys\nprint('top-level ran')\n"
                      "ys.make('square', assembly=1, delivery=1, seed=0, max_time=3.0, video='v.mp4').run()\n")
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.count("top-level ran") == 1
    assert (tmp_path / "v.mp4").stat().st_size > 1000


@pytest.mark.parametrize("gl, needle", [("bogus", "is not a value MuJoCo takes"), ("glfw", "needs a display"),
                                        ("off", "switches rendering off")])
def test_a_gl_backend_that_cannot_render_is_refused_before_the_trial(monkeypatch, tmp_path, capsys, gl, needle):
    from youbotsim.cli.main import main

    monkeypatch.setenv("MUJOCO_GL", gl)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "square", "--out", str(tmp_path / "o"), "--video", "--max-time", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "MUJOCO_GL" in err[0] and needle in err[0], err
    assert not (tmp_path / "o" / "record.json").exists()  # no trial ran
    with pytest.raises(ConfigError, match="MUJOCO_GL"):
        ys.make("square", video=str(tmp_path / "v.mp4"))


def test_the_default_time_limit_grows_with_the_work():
    """Without max_time: 1800 s, or 150 s per part per robot of the scarcer role if more
    (a generated 29-beam site at 1 + 1 was cut at 1800 s with 24 placed, one every ~75 s;
    it took 2203 s); the shipped blueprints keep 1800 s, and a given limit wins."""
    from youbotsim.trial.config import default_max_time

    assert default_max_time(29, 1, 1) == 4350.0 and default_max_time(29, 3, 2) == 2175.0
    assert default_max_time(12, 2, 2) == 1800.0 and default_max_time(10**6, 1, 1) == 86400.0
    assert ys.make("tower", assembly=2, delivery=2).config.max_time == 1800.0
    assert ys.make("tower", max_time=50.0).config.max_time == 50.0
    assert ys.make("tower", params={"trial.max_time": 60.0}).config.max_time == 60.0
