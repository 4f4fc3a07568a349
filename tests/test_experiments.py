"""Tests of youbotsim.experiments (through its runner namespace): configs, specs, the runner (pool, resume, atomic records,
crashes) with fake trial functions instead of the physics."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest
from conftest import REPO, blueprint_file

from youbotsim.experiments import runner as E
from youbotsim.experiments.pool import states_path
from youbotsim.errors import ConfigError


# ---------------------------------------------------------------- fake trial functions (module level: picklable)
def fake_trial(spec: E.TrialSpec) -> dict:
    """A record-shaped result that depends only on the spec."""
    return {"schema": "fake/1", "success": spec.seed % 5 != 0, "failure": None, "runtime_s": 300.0 + spec.seed,
            "robots": [], "handoffs": {"attempts": 4, "successes": 4, "list": []}, "pid": os.getpid()}


def crashing_trial(spec: E.TrialSpec) -> dict:
    if spec.index == 1:
        raise RuntimeError("boom in the controller")
    if spec.index == 2:
        os.kill(os.getpid(), signal.SIGKILL)  # a hard crash: the worker process dies
    return fake_trial(spec)


def interrupted_trial(spec: E.TrialSpec) -> dict:
    if spec.index == 0:
        raise KeyboardInterrupt  # what Ctrl-C does inside a worker
    if spec.index == 1:
        os.kill(os.getpid(), signal.SIGTERM)
    return fake_trial(spec)


def rendezvous_trial(spec: E.TrialSpec) -> dict:
    """Waits (up to 20 s) until the other trial has started too: only passes if two run at once."""
    folder = Path(dict(spec.overrides)["folder"])
    (folder / f"{spec.trial}.started").touch()
    other = folder / ("trial-01.started" if spec.trial == "trial-00" else "trial-00.started")
    t_end = time.monotonic() + 20.0
    while not other.exists() and time.monotonic() < t_end:
        time.sleep(0.02)
    rec = fake_trial(spec)
    rec["saw_other"] = other.exists()
    return rec


def _specs(n: int, experiment: str = "exp", **kw) -> list[E.TrialSpec]:
    return [E.TrialSpec(experiment=experiment, trial=f"trial-{i:02d}", seed=10 + i, index=i, group="trial", **kw)
            for i in range(n)]


# ---------------------------------------------------------------- configs
@pytest.mark.parametrize("name", ["table1", "table2", "table3", "handoffs", "fig6"])
def test_shipped_configs_load(name: str) -> None:
    exp = E.load_experiment(E.experiment_path(name))
    assert exp.name == name
    if exp.kind == "trials":
        assert exp.total_trials() >= 6 and exp.blueprint.startswith("blueprints/")
        assert E.load_paper_results()[exp.paper]


def test_paper_results_copy_matches_the_shared_reference() -> None:
    shared = Path("/work/shared/reference/paper_results.yaml")
    if not shared.is_file():
        pytest.skip("shared reference not mounted")
    assert (E.EXPERIMENTS_DIR / "paper_results.yaml").read_text() == shared.read_text()


def test_table_sizes_are_the_papers() -> None:
    assert E.load_experiment(E.experiment_path("table1")).total_trials() == 10
    t2 = E.load_experiment(E.experiment_path("table2"))
    assert (t2.total_trials(), t2.n_assembly, t2.n_delivery) == (8, 2, 2)
    t3 = E.load_experiment(E.experiment_path("table3"))
    assert [(g.name, g.trials) for g in t3.groups] == [("control", 3), ("outage", 3)]
    assert t3.groups[1].supply and not t3.groups[0].supply


def _write(tmp_path: Path, text: str, name: str = "exp") -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(text)
    return p


GOOD = "name: exp\nblueprint: {bp}\nteam: {{assembly: 1, delivery: 1}}\ngroups:\n  - {{name: a, trials: 2}}\n"


@pytest.mark.parametrize("body, field", [
    ("name: exp\nblueprint: nowhere.yaml\n", "blueprint"),
    ("name: other\nblueprint: {bp}\n", "name"),
    ("name: exp\nblueprint: {bp}\nbogus: 1\n", "bogus"),
    ("name: exp\nblueprint: {bp}\nteam: {{assembly: 0}}\n", "team.assembly"),
    ("name: exp\nblueprint: {bp}\ngroups:\n  - {{name: a, trials: 0}}\n", "groups[0].trials"),
    ("name: exp\nblueprint: {bp}\ngroups:\n  - {{name: a}}\n  - {{name: a}}\n", "groups[1].name"),
    ("name: exp\nblueprint: {bp}\nset: {{no_such_param: 1}}\n", "no_such_param"),
    ("name: exp\nblueprint: {bp}\ngroups:\n  - {{name: a, supply: ['plutonium:out@3']}}\n", "plutonium"),
    ("name: exp\nkind: aggregate\n", "of"),
    ("name: exp\nkind: sideways\n", "kind"),
    ("- just\n- a list\n", None),
])
def test_bad_configs_name_file_and_field(tmp_path: Path, body: str, field: str | None) -> None:
    bp = blueprint_file("square")
    p = _write(tmp_path, body.format(bp=bp))
    with pytest.raises(ConfigError) as exc:
        E.load_experiment(p)
    assert str(p) in str(exc.value)
    if field is not None:
        assert field in str(exc.value)


def test_calibration_is_applied_first(tmp_path: Path) -> None:
    (tmp_path / "cal.yaml").write_text("set: {base_speed: 0.4, grip_force: 8}\n")
    bp = blueprint_file("square")
    p = _write(tmp_path, GOOD.format(bp=bp) + "calibration: cal.yaml\nset: {grip_force: 9}\n")
    exp = E.load_experiment(p)
    assert exp.overrides == (("base_speed", "0.4"), ("grip_force", "8"), ("grip_force", "9"))
    (tmp_path / "cal.yaml").write_text("set: {base_speed: 7}\n")  # out of range
    with pytest.raises(ConfigError, match="base_speed"):
        E.load_experiment(p)


PER_PROTOCOL = """fitted_on: table1
default: fetch_first
protocols:
  fetch_first: {set: {base_speed: 0.4}}
  on_demand: {set: {base_speed: 0.3, grip_force: 8}}
"""


def test_calibration_per_protocol(tmp_path: Path) -> None:
    """One calibration per delivery protocol: the default's unless another is asked for (by
    the caller or by the config's own ``set: agent.delivery``), ``agent.delivery`` first."""
    (tmp_path / "cal.yaml").write_text(PER_PROTOCOL)
    bp = blueprint_file("square")
    p = _write(tmp_path, GOOD.format(bp=bp) + "calibration: cal.yaml\nset: {grip_force: 9}\n")
    exp = E.load_experiment(p)
    assert exp.protocol == "fetch_first"
    assert exp.overrides == (("agent.delivery", "fetch_first"), ("base_speed", "0.4"), ("grip_force", "9"))
    exp = E.load_experiment(p, protocol="on_demand")
    assert exp.protocol == "on_demand"
    assert exp.overrides == (("agent.delivery", "on_demand"), ("base_speed", "0.3"), ("grip_force", "8"),
                             ("grip_force", "9"))
    from youbotsim.trial.config import resolve_parameters

    assert resolve_parameters(E.trial_specs(exp)[0].trial_config())[2].delivery == "on_demand"
    own = _write(tmp_path, GOOD.format(bp=bp).replace("name: exp", "name: own") + "calibration: cal.yaml\nset: {agent.delivery: on_demand}\n", "own")
    assert E.load_experiment(own).overrides == (("agent.delivery", "on_demand"), ("base_speed", "0.3"),
                                                ("grip_force", "8"))
    with pytest.raises(ConfigError, match="agent.delivery.*fetch_first"):  # the config and the caller disagree
        E.load_experiment(own, protocol="fetch_first")
    with pytest.raises(ConfigError, match="--protocol"):
        E.load_experiment(p, protocol="teleport")
    # a single-set calibration: the asked protocol is put first, the pairs unchanged
    (tmp_path / "single.yaml").write_text("set: {base_speed: 0.4}\n")
    one = _write(tmp_path, GOOD.format(bp=bp).replace("name: exp", "name: one") + "calibration: single.yaml\n", "one")
    assert E.load_experiment(one).overrides == (("base_speed", "0.4"),) and E.load_experiment(one).protocol is None
    assert E.load_experiment(one, protocol="on_demand").overrides == (("agent.delivery", "on_demand"),
                                                                      ("base_speed", "0.4"))
    assert E.calibration_protocols(tmp_path / "cal.yaml") == ("fetch_first", ("fetch_first", "on_demand"))
    assert E.calibration_protocols(tmp_path / "single.yaml") == (None, ())


@pytest.mark.parametrize("text, field", [
    (PER_PROTOCOL.replace("default: fetch_first", "default: on_foot"), "default"),
    (PER_PROTOCOL.replace("default: fetch_first\n", ""), "default"),
    (PER_PROTOCOL.replace("  on_demand:", "  by_carrier_pigeon:"), "protocols.by_carrier_pigeon"),
    (PER_PROTOCOL.replace("{set: {base_speed: 0.4}}", "{set: {base_speed: 0.4}, speed: 3}"), "protocols.fetch_first.speed"),
    (PER_PROTOCOL.replace("{base_speed: 0.4}", "{agent.delivery: on_demand}"), "protocols.fetch_first.set.agent.delivery"),
    (PER_PROTOCOL + "set: {base_speed: 0.4}\n", "set"),
    (PER_PROTOCOL.replace("{set: {base_speed: 0.4}}", "[0.4]"), "protocols.fetch_first"),
    ("fitted_on: table1\ndefault: on_demand\nprotocols: {}\n", "protocols"),
    ("default: on_demand\nset: {base_speed: 0.4}\n", "default"),
    (PER_PROTOCOL.replace("{base_speed: 0.4}", "{base_speed: 7}"), "protocols.fetch_first.set.base_speed"),
    (PER_PROTOCOL.replace("{base_speed: 0.4}", "{assembly.arm_sped_scale: 0.1}"),
     "protocols.fetch_first.set.assembly.arm_sped_scale"),
    ("set: {delivery.base_speed: 8}\n", "'set.delivery.base_speed'"),
])
def test_bad_calibration_names_file_and_field(tmp_path: Path, text: str, field: str) -> None:
    # the calibration file is named, not the experiment that applies it
    (tmp_path / "cal.yaml").write_text(text)
    p = _write(tmp_path, GOOD.format(bp=blueprint_file("square")) + "calibration: cal.yaml\n")
    with pytest.raises(ConfigError) as exc:
        E.load_experiment(p)
    assert field in str(exc.value) and len(str(exc.value).splitlines()) == 1
    assert str(exc.value).startswith(str(tmp_path / "cal.yaml")), str(exc.value)


def test_protocol_of_a_group_is_refused_with_a_per_protocol_calibration(tmp_path: Path) -> None:
    (tmp_path / "cal.yaml").write_text(PER_PROTOCOL)
    body = GOOD.format(bp=blueprint_file("square")).replace("{name: a, trials: 2}",
                                                            "{name: a, trials: 2, set: {agent.delivery: on_demand}}")
    p = _write(tmp_path, body + "calibration: cal.yaml\n")
    with pytest.raises(ConfigError, match=r"groups\[0\]\.set\.agent\.delivery"):
        E.load_experiment(p)


def test_shipped_calibration_has_one_per_protocol() -> None:
    cal = E.EXPERIMENTS_DIR / "calibration.yaml"
    default, fitted = E.calibration_protocols(cal)
    assert set(fitted) == {"fetch_first", "on_demand"} and default in fitted
    for name in fitted:
        pairs = E.load_calibration(cal, name)
        assert pairs[0] == ("agent.delivery", name) and len(pairs) > 1
        t1 = E.load_experiment(E.experiment_path("table1"), protocol=name)
        assert t1.protocol == name and t1.overrides[: len(pairs)] == pairs


def test_unknown_experiment() -> None:
    with pytest.raises(ConfigError, match="table1"):
        E.experiment_path("table9")


# ---------------------------------------------------------------- specs
def test_specs_have_distinct_stable_seeds() -> None:
    t3 = E.load_experiment(E.experiment_path("table3"))
    full = E.trial_specs(t3)
    seeds = [s.seed for s in full]
    assert len(set(seeds)) == len(seeds) == 6
    two = E.trial_specs(t3, trials=2)
    assert [s.trial for s in two] == ["control-00", "control-01", "outage-00", "outage-01"]
    by_id = {s.trial: s for s in full}
    assert all(by_id[s.trial] == s for s in two)  # --trials 2 reuses the full run's first trials
    assert all(s.supply for s in full if s.group == "outage")
    cfg = full[-1].trial_config()
    assert cfg.seed == full[-1].seed and cfg.supply


def test_spec_roundtrip_and_specs_for() -> None:
    s = E.TrialSpec(experiment="x", trial="t", supply=("a:out@1",), fail=("youbot1@3",),
                    overrides=(("grip_force", "3"),), tags=(("value", 0.5),))
    assert E.TrialSpec.from_dict(json.loads(json.dumps(s.to_dict()))) == s
    names = {(sp.experiment, sp.trial) for sp in E.specs_for(["handoffs", "fig6"], trials=1)}
    assert ("table1", "trial-00") in names and ("table3", "outage-00") in names
    assert ("table1", "trial-03") in names  # fig6 charts trial 4 of Table I


# ---------------------------------------------------------------- runner
def test_a_rerun_without_state_logs_removes_the_earlier_ones(tmp_path: Path) -> None:
    spec = _specs(1)[0]
    E.run_trials([spec], tmp_path, jobs=1, trial_fn=fake_trial, progress=False)
    old = states_path(tmp_path, spec)
    old.write_bytes(b"an earlier trial's log")
    E.run_trials([spec], tmp_path, jobs=1, trial_fn=fake_trial, progress=False, force=True, states=False)
    assert (tmp_path / "exp" / "trial-00.json").exists() and not old.exists()


def test_runner_writes_records_and_resumes(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    specs = _specs(4)
    s1 = E.run_trials(specs[:2], tmp_path, jobs=2, trial_fn=fake_trial, progress=False)
    assert sorted(s1.ran) == ["exp/trial-00", "exp/trial-01"] and not s1.skipped
    assert s1.failed == ["exp/trial-00"]  # seed 10: the fake fails it
    rec = json.loads((tmp_path / "exp" / "trial-01.json").read_text())
    assert rec["spec"]["seed"] == 11 and rec["runtime_s"] == 311.0
    assert rec["pid"] != os.getpid()  # ran in a worker process
    assert set(rec["provenance"]) == {"commit", "modified", "mujoco"}
    # "interrupted" after two trials: the rerun does only the missing ones
    s2 = E.run_trials(specs, tmp_path, jobs=2, trial_fn=fake_trial, progress=False)
    assert sorted(s2.ran) == ["exp/trial-02", "exp/trial-03"] and len(s2.skipped) == 2
    assert not list(tmp_path.rglob("*.tmp"))
    # a changed spec (other parameters) is not taken for done, and its replacing is said
    changed = [E.TrialSpec(**{**s.__dict__, "overrides": (("grip_force", "3"),)}) for s in specs[:1]]
    with caplog.at_level("WARNING"):
        assert E.run_trials(changed, tmp_path, trial_fn=fake_trial, progress=False).ran == ["exp/trial-00"]
    assert "1 record(s) in" in caplog.text and "replacing them (e.g. exp/trial-00)" in caplog.text
    # an unreadable (half-written by something else) record is redone
    (tmp_path / "exp" / "trial-03.json").write_text("{not json")
    assert sorted(E.run_trials(specs, tmp_path, trial_fn=fake_trial, progress=False).ran) == ["exp/trial-00", "exp/trial-03"]
    assert len(E.load_records(tmp_path, "exp", specs)) == 4
    assert [r["spec"]["trial"] for r in E.load_records(tmp_path, "exp")] == [s.trial for s in specs]


def test_a_record_of_an_edited_blueprint_file_is_not_reused(tmp_path: Path) -> None:
    """A record that names the digest of the blueprint file it read is reused only while the
    file is unchanged; a record without one (a fake, or older) is kept as before."""
    from youbotsim.blueprint import load_blueprint

    bp = tmp_path / "mine.yaml"
    bp.write_text(Path(blueprint_file("square")).read_text())
    specs = _specs(2, blueprint=str(bp))
    E.run_trials(specs, tmp_path / "r", trial_fn=fake_trial, progress=False)
    for spec in specs[:1]:  # as a physics trial's record says it
        path = tmp_path / "r" / "exp" / f"{spec.trial}.json"
        rec = json.loads(path.read_text())
        rec["blueprint"] = {"name": "square", "file": str(bp), "parts": 4, "sha256": load_blueprint(bp).digest()}
        path.write_text(json.dumps(rec))
    assert E.run_trials(specs, tmp_path / "r", trial_fn=fake_trial, progress=False).ran == []
    bp.write_text(bp.read_text() + "# a comment changes nothing\n")
    assert E.run_trials(specs, tmp_path / "r", trial_fn=fake_trial, progress=False).ran == []
    bp.write_text(bp.read_text().replace("tau: ", "tau: 1", 1))  # (a longer assembly time)
    assert load_blueprint(bp).digest() != json.loads((tmp_path / "r" / "exp" / "trial-00.json").read_text())["blueprint"]["sha256"]
    assert E.run_trials(specs, tmp_path / "r", trial_fn=fake_trial, progress=False).ran == ["exp/trial-00"]


def test_records_reused_from_other_code_are_said(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    specs = _specs(3)
    E.run_trials(specs, tmp_path, trial_fn=fake_trial, progress=False)
    caplog.clear()
    E.run_trials(specs, tmp_path, trial_fn=fake_trial, progress=False)
    assert "other code" not in caplog.text
    for spec in specs[:2]:
        path = tmp_path / "exp" / f"{spec.trial}.json"
        rec = json.loads(path.read_text())
        rec["provenance"] = {"commit": "0123abc", "modified": False, "mujoco": "4.1.0"}
        path.write_text(json.dumps(rec))
    caplog.clear()
    s = E.run_trials(specs, tmp_path, trial_fn=fake_trial, progress=False)
    assert s.ran == [] and len(s.skipped) == 3
    assert "2 of the 3 records reused were made by other code (2 by 0123abc;" in caplog.text
    assert "--force" in caplog.text


def test_crashes_are_recorded_and_the_rest_runs(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    specs = _specs(4)
    s = E.run_trials(specs, tmp_path, jobs=2, trial_fn=crashing_trial, progress=False)
    assert sorted(s.ran) == [f"exp/trial-{i:02d}" for i in range(4)]
    assert sorted(s.crashed) == ["exp/trial-01", "exp/trial-02"]
    raised = json.loads((tmp_path / "exp" / "trial-01.json").read_text())
    assert raised["crashed"] and raised["success"] is False
    assert "RuntimeError: boom in the controller" in raised["failure"] and "Traceback" in raised["traceback"]
    died = json.loads((tmp_path / "exp" / "trial-02.json").read_text())
    assert died["crashed"] and "signal 9" in died["failure"]
    assert json.loads((tmp_path / "exp" / "trial-03.json").read_text())["success"] is True
    # a trial that raised counts as done (it would raise again), said in a warning; one whose
    # worker died (killed, out of memory) was interrupted, and runs again
    with caplog.at_level("WARNING"):
        again = E.run_trials(specs, tmp_path, jobs=1, trial_fn=fake_trial, progress=False)
    assert again.ran == ["exp/trial-02"] and len(again.skipped) == 3
    assert "1 of the records reused are of trials that crashed (e.g. exp/trial-01" in caplog.text
    assert "1 trial(s) in" in caplog.text and "whose worker died when last run are run again" in caplog.text
    assert not json.loads((tmp_path / "exp" / "trial-02.json").read_text()).get("crashed")
    forced = E.run_trials(specs[:1], tmp_path, trial_fn=fake_trial, progress=False, force=True)
    assert forced.ran == ["exp/trial-00"]


def test_interrupted_trials_are_not_recorded(tmp_path: Path) -> None:
    specs = _specs(3)
    s = E.run_trials(specs, tmp_path, jobs=2, trial_fn=interrupted_trial, progress=False)
    assert s.ran == ["exp/trial-02"]
    assert sorted(E.run_trials(specs, tmp_path, trial_fn=fake_trial, progress=False).ran) == ["exp/trial-00", "exp/trial-01"]


def test_pool_runs_trials_at_once(tmp_path: Path) -> None:
    specs = _specs(2, overrides=(("folder", str(tmp_path)),))
    E.run_trials(specs, tmp_path / "rec", jobs=2, trial_fn=rendezvous_trial, progress=False)
    recs = E.load_records(tmp_path / "rec", "exp", specs)
    assert [r["saw_other"] for r in recs] == [True, True]


def test_the_pool_checks_each_blueprint_once_before_it_forks(monkeypatch: pytest.MonkeyPatch) -> None:
    """The pool's parent makes the blueprint checks of the physics trials once per blueprint,
    robots and parameters that several trials share (``pool._precheck``); a trial made after
    it checks nothing again; a blueprint of one trial is left to that trial."""
    from youbotsim.experiments import pool
    from youbotsim.experiments.config import specs_for
    from youbotsim.trial import deploy as D
    from youbotsim.trial.loop import Trial

    monkeypatch.setattr(D, "_CHECKED", {})
    calls = []
    real = D.check_deployable
    monkeypatch.setattr(D, "check_deployable", lambda *a: calls.append(a[1]) or real(*a))
    specs = specs_for(["table1"], 3)
    pool._precheck(specs)
    assert len(calls) == 1 and len(D._CHECKED) == 1
    Trial(specs[2].trial_config()).close()
    assert len(calls) == 1
    pool._precheck(specs_for(["table3"], 1)[:1])
    assert len(calls) == 1 and len(D._CHECKED) == 1


def test_runner_argument_checks(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="jobs"):
        E.run_trials(_specs(1), tmp_path, jobs=0, trial_fn=fake_trial)
    with pytest.raises(ConfigError, match="executor"):
        E.run_trials(_specs(1), tmp_path, executor="slurm", trial_fn=fake_trial)
    with pytest.raises(ConfigError, match="twice"):
        E.run_trials(_specs(1) + _specs(1), tmp_path, trial_fn=fake_trial)


def test_atomic_write_leaves_old_file_on_failure(tmp_path: Path) -> None:
    p = tmp_path / "r.json"
    E.write_json_atomic(p, {"a": 1})
    with pytest.raises(Exception):
        E.write_json_atomic(p, {"a": object()})
    assert json.loads(p.read_text()) == {"a": 1}
    assert not list(tmp_path.glob("*.tmp"))


def test_ray_executor(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray", reason="ray is not installed (optional: pip install 'ray[default]')")
    import sys

    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # Ray workers cannot import the test module
    specs = _specs(3)
    try:
        s = E.run_trials(specs, tmp_path, executor="ray", trial_fn=crashing_trial, progress=False)
    finally:
        ray.shutdown()
    assert len(s.ran) == 3
    assert json.loads((tmp_path / "exp" / "trial-00.json").read_text())["runtime_s"] == 310.0
    assert "boom" in json.loads((tmp_path / "exp" / "trial-01.json").read_text())["failure"]


@pytest.mark.slow
def test_ray_records_are_the_local_ones(tmp_path: Path) -> None:
    """The same spec through a local Ray instance and through the local pool gives the same
    record, every key but the wall clock's and the provenance (a trial on the physics)."""
    ray = pytest.importorskip("ray", reason="ray is not installed (optional: pip install 'ray[default]')")
    exp = E.load_experiment(E.experiment_path("table1"))
    spec = E.trial_specs(exp, 1)[0]
    try:
        E.run_trials([spec], tmp_path / "ray", executor="ray", progress=False, states=False)
    finally:
        ray.shutdown()
    E.run_trials([spec], tmp_path / "local", jobs=1, progress=False, states=False)
    recs = [json.loads(next((tmp_path / d).rglob("*.json")).read_text()) for d in ("ray", "local")]
    for r in recs:
        r.pop("wall", None), r.pop("provenance", None)
    assert recs[0]["success"] and recs[0] == recs[1]


@pytest.mark.parametrize("extra, field", [("report: sweep\n", "report"),
                                          ("report: outage_sweep\n", "groups")])
def test_report_key_is_checked(tmp_path: Path, extra: str, field: str) -> None:
    """``report`` takes '' or outage_sweep; an outage sweep needs a group named control."""
    cfg = tmp_path / "x.yaml"
    cfg.write_text(f"name: x\nblueprint: {blueprint_file('stairs')}\n{extra}"
                   "groups:\n  - {name: a, trials: 1}\n  - {name: b, trials: 1, supply: ['red_cube:out@10']}\n")
    with pytest.raises(ConfigError) as exc:
        E.load_experiment(cfg)
    assert exc.value.key == field


_SLEEPER = """
import os, sys, time
from pathlib import Path
sys.path.insert(0, {tests!r})
from youbotsim.experiments import runner as E

def sleepy(spec):
    Path({folder!r}, "worker.pid").write_text(str(os.getpid()))
    time.sleep(60)
    return {{}}

spec = E.TrialSpec(experiment="exp", trial="trial-00", seed=1, index=0, group="trial")
E.run_trials([spec], {folder!r}, jobs=1, trial_fn=sleepy, progress=False)
"""


def test_sigterm_stops_the_workers_too(tmp_path: Path) -> None:
    """A killed experiment leaves no worker behind (it used to be re-parented and run on)."""
    import subprocess
    import sys

    script = _SLEEPER.format(tests=str(Path(__file__).parent), folder=str(tmp_path))
    p = subprocess.Popen([sys.executable, "-c", script])
    pid_file = tmp_path / "worker.pid"
    t_end = time.monotonic() + 60.0
    while not pid_file.exists() and time.monotonic() < t_end:
        time.sleep(0.1)
    worker = int(pid_file.read_text())
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=30) != 0
    t_end = time.monotonic() + 10.0
    while time.monotonic() < t_end:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(worker, signal.SIGKILL)
        pytest.fail("the worker outlived its experiment")
    assert not list(tmp_path.glob("exp/*.json"))  # no record of the interrupted trial


def test_unreadable_record_files_are_left_out_with_a_warning(tmp_path, caplog):
    folder = tmp_path / "records" / "sweep-team"
    folder.mkdir(parents=True)
    (folder / "a.json").write_text("{not json")
    (folder / "b.json").write_text("[1, 2]")
    (folder / "c.json").write_text(json.dumps({"spec": {"trial": "c"}, "success": True}))
    with caplog.at_level("WARNING"):
        recs = E.load_records(tmp_path / "records", "sweep-team")
    assert [r["spec"]["trial"] for r in recs] == ["c"]
    assert "2 record file(s) are not readable records" in caplog.text and "a.json, b.json" in caplog.text


def test_a_record_made_with_an_edited_policy_file_is_not_reused(tmp_path: Path) -> None:
    """A record made with an ordering policy from a file (its sha256 in parameters) is reused
    only while the file is unchanged; a record without one (a built-in policy) as before."""
    import hashlib

    policy = tmp_path / "mine.py"
    policy.write_text((REPO / "tests" / "data" / "policy_reverse.py").read_text())
    specs = _specs(2)
    E.run_trials(specs, tmp_path / "r", trial_fn=fake_trial, progress=False)
    path = tmp_path / "r" / "exp" / "trial-00.json"
    rec = json.loads(path.read_text())  # as a physics trial's record says it
    rec["parameters"] = {"agent": {"priority": f"{policy}:reverse"},
                         "priority_sha256": hashlib.sha256(policy.read_bytes()).hexdigest()}
    path.write_text(json.dumps(rec))
    assert E.run_trials(specs, tmp_path / "r", trial_fn=fake_trial, progress=False).ran == []
    policy.write_text(policy.read_text() + "\n\ndef another(view):\n    return {}\n")
    assert E.run_trials(specs, tmp_path / "r", trial_fn=fake_trial, progress=False).ran == ["exp/trial-00"]


def test_a_trial_s_record_keeps_the_digest_of_its_policy_file(tmp_path: Path) -> None:
    import hashlib

    from youbotsim.trial.runner import TrialConfig, run_trial

    policy = tmp_path / "mine.py"
    policy.write_text((REPO / "tests" / "data" / "policy_reverse.py").read_text())
    rec = run_trial(TrialConfig(blueprint_file("square"), 1, 1, seed=0, max_time=0.2,
                                overrides=(("agent.priority", f"{policy}:reverse"),)))
    assert rec["parameters"]["agent"]["priority"] == f"{policy}:reverse"
    assert rec["parameters"]["priority_sha256"] == hashlib.sha256(policy.read_bytes()).hexdigest()
    assert "priority_sha256" not in run_trial(TrialConfig(blueprint_file("square"), 1, 1, seed=0,
                                                         max_time=0.2))["parameters"]
