"""``youbotsim export-rerun``: a state log as Rerun records (without Rerun) and as an ``.rrd``
file (skipped only when rerun-sdk is not importable). The log is a small hand-built scene with
every geom kind, a driven robot, a part resting then lifted, and events."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import youbotsim
from youbotsim.errors import ConfigError
from youbotsim.trial.statelog import StateLog, _model_binary
from youbotsim.viz.rerun_export import HANDOFF_MARKER_S, records

SRC = str(Path(youbotsim.__file__).resolve().parents[1])

XML = """
<mujoco>
  <asset>
    <mesh name="tet" vertex="0 0 0  1 0 0  0 1 0  0 0 1" scale="0.1 0.1 0.1"/>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
  <worldbody>
    <geom type="plane" size="0 0 0.05"/>
    <geom type="box" size="0.1 0.1 0.1" pos="2 0 0.1" group="3"/>
    <body name="rob/base" pos="0 0 0.1">
      <joint name="rob/base_yaw" type="slide" axis="1 0 0"/>  <!-- the name marks the base -->
      <geom type="cylinder" size="0.05 0.1" material="red"/>
      <body name="rob/arm" pos="0 0 0.2">
        <joint type="hinge" axis="0 0 1"/>
        <geom type="capsule" size="0.02 0.1" pos="0.1 0 0" euler="0 90 0"/>
      </body>
    </body>
    <body name="part0/part" pos="1 0 0.05">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05"/>
      <geom type="mesh" mesh="tet"/>
      <geom type="ellipsoid" size="0.01 0.02 0.03" rgba="0 0 1 0"/>
    </body>
    <body name="lamp" pos="0 0 2"><geom type="sphere" size="0.05"/></body>
  </worldbody>
</mujoco>
"""


def _log() -> StateLog:
    model = mujoco.MjModel.from_xml_string(XML)
    t = np.arange(41) / 20.0
    q = np.zeros((len(t), model.nq), np.float32)
    q[:, 0] = 0.5 * t  # the base drives
    q[:, 1] = t  # the arm turns
    q[:, 2:9] = [1.0, 0.0, 0.05, 1.0, 0.0, 0.0, 0.0]  # the part rests ...
    q[t >= 1.0, 4] = 0.05 + (t[t >= 1.0] - 1.0)  # ... then rises
    strings = ["idle", "place", "place p0 / lower"]
    act = np.where(t >= 1.0, 2, 0).reshape(-1, 1)
    kind = np.where(t >= 1.0, 1, 0).reshape(-1, 1)
    events = [(0.5, "handoff_ok", "handoff part0/ rob2 -> rob: ok", "rob2,rob", "part0/"),
              (1.5, "placed", "rob placed p0: error 2.0 mm", "rob", "p0"),
              (2.0, "end", "failure: time limit", "", "")]
    meta = {"blueprint": "test", "robots": ["rob"], "roles": ["assembly"], "part_ids": ["p0"],
            "structure": [[0.5, 0.5, 0.05]], "extent": [[-1.0, -1.0], [2.0, 1.0]], "n_parts": 1}
    return StateLog(t=t, qpos=q, activity=act, kind=kind, placed=(t >= 1.5).astype(np.int32), strings=strings,
                    events=events, meta=meta, model_mjb=_model_binary(model))


@pytest.fixture(scope="module")
def log() -> StateLog:
    return _log()


def _latest(recs, path: str, t: float):
    hits = [r for r in recs if r.path == path and r.kind == "transform" and (r.t is None or r.t <= t + 1e-9)]
    return hits[-1]


def test_body_poses_are_the_kinematics_of_the_logged_qpos(log: StateLog) -> None:
    recs = records(log)
    model = log.model()
    data = mujoco.MjData(model)
    for i in (0, 7, 20, 33, 40):
        data.qpos[:] = log.qpos[i]
        mujoco.mj_kinematics(model, data)
        for name in ("rob/base", "rob/arm", "part0/part", "lamp"):
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            r = _latest(recs, f"world/{name}", float(log.t[i]))
            np.testing.assert_allclose(r.data["translation"], data.xpos[b], atol=2e-5)
            q = data.xquat[b]
            assert abs(float(np.dot(r.data["quaternion"], [q[1], q[2], q[3], q[0]]))) > 1 - 1e-6


def test_resting_and_welded_bodies_are_logged_once(log: StateLog) -> None:
    recs = records(log)
    lamp = [r for r in recs if r.path == "world/lamp" and r.kind == "transform"]
    assert len(lamp) == 1 and lamp[0].t is None  # welded to the world: static
    part_t = [r.t for r in recs if r.path == "world/part0/part" and r.kind == "transform"]
    assert part_t[0] == 0.0 and all(t >= 1.0 for t in part_t[1:])  # nothing while it rests
    assert len([r for r in recs if r.path == "world/rob/base" and r.kind == "transform"]) == len(log.t)


def test_geometry_is_static_and_only_what_the_viewer_shows(log: StateLog) -> None:
    geoms = [r for r in records(log) if "/geoms/" in r.path]
    assert all(r.t is None for r in geoms)
    kinds = sorted(r.kind for r in geoms)  # the group-3 box and the transparent ellipsoid are left out
    assert kinds == ["box", "box", "capsule", "cylinder", "mesh", "sphere"]
    by_kind = {r.kind: r for r in geoms}
    assert by_kind["mesh"].path.startswith("world/part0/part/geoms/")
    assert by_kind["mesh"].data["vertices"].shape == (4, 3) and by_kind["mesh"].data["faces"].shape[1] == 3
    assert tuple(by_kind["cylinder"].data["rgba"]) == (255, 0, 0, 255)  # the material's colour
    assert by_kind["cylinder"].data["length"] == pytest.approx(0.2)
    plane = [r for r in geoms if r.path.startswith("world/geoms/")]
    assert len(plane) == 1 and plane[0].data["half_sizes"][0] >= 2.5  # an infinite plane spans the site


def test_activities_events_and_markers(log: StateLog) -> None:
    recs = records(log)
    act = [(r.t, r.data["text"]) for r in recs if r.path == "robots/rob/activity"]
    assert act == [(0.0, "idle"), (1.0, "place p0 / lower")]
    ev = [(r.t, r.data["level"], r.data["text"]) for r in recs if r.path == "events"]
    assert [e[:2] for e in ev] == [(0.5, "INFO"), (1.5, "INFO"), (2.0, "WARN")]
    assert "[placed] rob placed p0: error 2.0 mm" in ev[1][2]
    placed = [r for r in recs if r.path == "world/event_markers/placed/p0"]
    assert len(placed) == 1 and np.allclose(placed[0].data["position"], [0.5, 0.5, 0.05])
    hand = [r for r in recs if r.path == "world/event_markers/handoff/0"]
    assert [r.kind for r in hand] == ["point", "clear"] and hand[1].t == pytest.approx(0.5 + HANDOFF_MARKER_S)
    assert np.allclose(hand[0].data["position"], [1.0, 0.0, 0.05], atol=1e-5)  # the part, then
    labels = [(r.t, r.data["label"]) for r in recs if r.path == "world/rob/base/label"]  # rides on the base
    assert labels == [(0.0, "rob (assembly): idle"), (1.0, "rob (assembly): place p0 / lower")]
    scal = [(r.t, r.data["value"]) for r in recs if r.kind == "scalar"]
    assert scal == [(0.0, 0.0), (1.5, 1.0)]
    timed = [r.t for r in recs if r.t is not None]
    assert timed == sorted(timed) and all(r.t is not None for r in recs[len(recs) - len(timed):])


def test_a_window_keeps_its_samples_and_events(log: StateLog) -> None:
    recs = records(log, 0.72, 1.2)
    times = {r.t for r in recs if r.kind == "transform" and r.t is not None}
    assert min(times) == pytest.approx(0.70) and max(times) == pytest.approx(1.20)  # from the pose shown at 0.72
    assert not [r for r in recs if r.path == "events"]
    assert [r.data["text"] for r in recs if r.path == "robots/rob/activity"] == ["idle", "place p0 / lower"]
    with pytest.raises(ConfigError, match="--to"):
        records(log, 1.0, 0.5)
    with pytest.raises(ConfigError, match="--from"):
        records(log, 5.0)
    with pytest.raises(ConfigError, match="--from"):
        records(log, 5.0, 9.0)


def _rerun():
    try:
        import rerun
    except ImportError:
        pytest.skip("rerun-sdk is not installed")
    return rerun


def test_the_rrd_holds_the_poses_geometry_and_logs(log: StateLog, tmp_path: Path) -> None:
    _rerun()
    from youbotsim.viz.rerun_export import write_rrd

    out = write_rrd(records(log), tmp_path / "a" / "t.rrd")
    assert out.stat().st_size > 0 and not list(out.parent.glob(".*tmp"))
    chunk_mod = pytest.importorskip("rerun.chunk")  # the reader (rerun-sdk 0.46)
    pa = pytest.importorskip("pyarrow")  # a dependency of rerun-sdk
    reader = chunk_mod.RrdReader(out)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1  # with its default layout
    chunks = reader.stream().to_chunks()
    ents = {c.entity_path for c in chunks}
    assert {"/world/rob/base", "/world/part0/part/geoms/5", "/robots/rob/activity", "/events",
            "/world/event_markers/placed/p0", "/world/rob/base/label"} <= ents
    rows = []
    for c in chunks:
        if c.entity_path == "/world/rob/base" and not c.is_static:
            rb = c.to_record_batch()  # durations in ns (not all of them whole microseconds)
            ns = rb.column("sim_time").cast(pa.int64()).to_numpy()
            rows += zip((ns / 1e9).tolist(), rb.column("Transform3D:translation").to_pylist())
    rows.sort(key=lambda row: row[0])
    assert len(rows) == len(log.t)
    assert rows[20][0] == pytest.approx(1.0)
    np.testing.assert_allclose(rows[20][1][0], [0.5, 0.0, 0.1], atol=1e-5)


@pytest.mark.slow
def test_the_rrd_passes_the_viewers_own_check(log: StateLog, tmp_path: Path) -> None:
    """``rerun rrd verify`` (the viewer's loader; its first start took 12 s here) accepts the file."""
    _rerun()
    from youbotsim.viz.rerun_export import write_rrd

    viewer = Path(sys.executable).with_name("rerun")
    if not viewer.exists():
        pytest.skip("no rerun binary beside python")
    out = write_rrd(records(log), tmp_path / "t.rrd")
    proc = subprocess.run([str(viewer), "rrd", "verify", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and "verified without error" in proc.stdout + proc.stderr, proc.stderr


def test_export_rerun_command_writes_the_file(log: StateLog, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    _rerun()
    from youbotsim.cli.main import main

    log.save(tmp_path / "trial" / "states.npz")
    assert main(["export-rerun", str(tmp_path / "trial"), "--out", str(tmp_path / "t.rrd"), "--to", "1"]) == 0
    assert (tmp_path / "t.rrd").stat().st_size > 0
    assert "wrote" in capsys.readouterr().out


def test_without_rerun_the_command_says_how_to_install_it(log: StateLog, tmp_path: Path) -> None:
    log.save(tmp_path / "states.npz")
    code = ("import sys; sys.modules['rerun'] = None; from youbotsim.cli.main import main; "
            f"sys.exit(main(['export-rerun', {str(tmp_path)!r}, '--out', {str(tmp_path / 'x.rrd')!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl"})
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install" in lines[0] and "rerun" in lines[0], proc.stderr
    assert not (tmp_path / "x.rrd").exists()


def test_the_real_team_scene_exports_every_robot(tmp_path: Path) -> None:
    """The shipped youBot model: one sample at home, then youbot0 turns its base by 0.3 rad."""
    from youbotsim import assets
    from youbotsim.blueprint import load_blueprint
    from youbotsim.physics.scene import TeamConfig, build_team_scene

    scene = build_team_scene(load_blueprint(assets.blueprint_path("square")), TeamConfig(n_robots=2))
    model, data = scene.model, scene.make_data()
    q = np.repeat(np.asarray(data.qpos, np.float32)[None], 3, axis=0)
    q[2, model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "youbot0/base_yaw")]] += 0.3
    log = StateLog(t=np.array([0.0, 0.05, 0.1]), qpos=q, activity=np.zeros((3, 2), np.int32),
                   kind=np.zeros((3, 2), np.int32), placed=np.zeros(3, np.int32), strings=["idle"], events=[],
                   meta={"robots": ["youbot0", "youbot1"], "roles": ["assembly", "delivery"]},
                   model_mjb=_model_binary(model))
    recs = records(log)
    visible = sum(1 for g in range(model.ngeom) if model.geom_group[g] <= 2 and model.geom_rgba[g][3] > 0)
    assert len([r for r in recs if "/geoms/" in r.path]) == visible
    labels = {r.path for r in recs if r.path.endswith("/label")}
    assert labels == {"world/youbot0/base_footprint/label", "world/youbot1/base_footprint/label"}
    moved_at_end = {r.path for r in recs if r.kind == "transform" and r.t == pytest.approx(0.1)}
    assert "world/youbot0/base_footprint" in moved_at_end and "world/youbot0/arm_link_0" in moved_at_end
    assert not [p for p in moved_at_end if p.startswith("world/youbot1")]  # youbot1 stood still
    assert not [r for r in recs if r.kind == "transform" and r.t == pytest.approx(0.05)]  # nothing moved
