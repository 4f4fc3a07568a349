"""The state log beside a trial's record and the videos re-rendered from it (issue #16).

One short trial (the square, 1 + 1, 12 s simulated) is run twice, with and without the log;
the log must leave the record unchanged, replay to the live trial's poses, and render frames
with the site in view and the labels drawn. Clips are a few frames.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import blueprint_file

from youbotsim.cli.main import main
from youbotsim.errors import ConfigError
from youbotsim.trial.config import TrialConfig
from youbotsim.trial.loop import Trial
from youbotsim.trial.statelog import StateLog

SHORT = 12.0
#: bodies whose poses are compared (both robots' bases, a gripper, a beam)
BODIES = ("youbot1/base_link", "youbot1/gripper_palm_link", "youbot0/base_link", "beam_01/part")


def _config() -> TrialConfig:
    return TrialConfig(str(blueprint_file("square")), seed=1, max_time=SHORT)


@pytest.fixture(scope="module")
def logged(tmp_path_factory: pytest.TempPathFactory) -> tuple[Trial, dict[float, np.ndarray], Path]:
    """The trial with its log, the live poses of :data:`BODIES` after every control period,
    and the folder holding ``states.npz``."""
    import mujoco

    qpos: dict[float, np.ndarray] = {}

    def grab(ex) -> None:
        qpos[float(ex.world.t)] = ex.world.data.qpos.copy()

    trial = Trial(_config(), log_states=True, on_step=grab)
    trial.run()
    # the live poses: the trial's own model, its qpos after each control period, kinematics
    m = trial.world.model
    d = mujoco.MjData(m)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in BODIES]
    live: dict[float, np.ndarray] = {}
    for t, q in qpos.items():
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        live[t] = np.concatenate([d.xpos[ids], d.xquat[ids]], axis=1)
    out = tmp_path_factory.mktemp("logged")
    assert trial.state_log is not None
    trial.state_log.save(out / "states.npz")
    return trial, live, out


def test_the_log_leaves_the_record_unchanged(logged) -> None:
    trial, _, _ = logged
    plain = Trial(_config()).run()
    a, b = trial.record.to_dict(), plain.to_dict()
    a.pop("wall"), b.pop("wall")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_the_log_has_20_samples_a_second_and_the_overlay_data(logged) -> None:
    trial, _, out = logged
    log = StateLog.load(out)
    assert log.robots == ["youbot0", "youbot1"] and log.meta["roles"] == ["assembly", "delivery"]
    assert log.t[0] <= 0.05 and log.t[-1] == pytest.approx(trial.world.t)
    gaps = np.diff(log.t)
    assert gaps.max() <= 0.05 + trial.world.control_period + 1e-9 and gaps.min() > 0
    assert len(log.t) == pytest.approx(20 * SHORT, abs=3)
    assert log.qpos.shape == (len(log.t), trial.world.model.nq)
    texts = {log.activity_at(i, 1) for i in range(len(log.t))}
    assert any(t.startswith("fetch") for t in texts), texts  # the delivery robot goes to fetch a beam
    assert log.events[-1][1] == "end" and "time limit" in log.events[-1][2]
    assert (out / "states.npz").stat().st_size < 2_000_000


def test_the_log_replays_to_the_trials_poses(logged) -> None:
    from youbotsim.viz.replay import Replay
    import mujoco

    _, live, out = logged
    log = StateLog.load(out)
    rp = Replay(log)
    ids = [mujoco.mj_name2id(rp.model, mujoco.mjtObj.mjOBJ_BODY, b) for b in BODIES]
    for i in np.linspace(1, len(log.t) - 2, 5).astype(int):
        t = float(log.t[i])
        assert rp.set_time(t) == i
        want = live[t]
        got = np.concatenate([rp.data.xpos[ids], rp.data.xquat[ids]], axis=1)
        assert np.abs(got - want).max() < 1e-5
    moved = np.abs(live[float(log.t[-2])][:, :3] - live[float(log.t[1])][:, :3]).max()
    assert moved > 0.1  # the poses compared are not all the start poses


def _frame(out: Path, **kw):
    from youbotsim.viz.replay_video import FrameMaker, VideoSpec, check_spec

    log = StateLog.load(out)
    spec = check_spec(VideoSpec(width=640, height=360, **kw), log)
    maker = FrameMaker(log, spec)
    return log, maker


def test_a_frame_has_the_site_in_view_and_the_labels_drawn(logged) -> None:
    _, _, out = logged
    log, maker = _frame(out)
    bare_log, bare = _frame(out, overlay=False)
    try:
        t = 6.0
        img, plain = maker.frame(t), bare.frame(t)
        assert img.shape == (360, 640, 3)
        pts = np.array(log.meta["structure"] + log.meta["cache_slots"])
        uv, front = maker.main.project(pts)
        assert front.all()
        assert ((uv[:, 0] > 0) & (uv[:, 0] < 640) & (uv[:, 1] > 0) & (uv[:, 1] < 360)).all(), uv
        anchors, front = maker.main.project(maker.replay.robot_anchors())
        assert front.all()
        differ = np.any(img != plain, axis=2)
        assert differ[:30, :200].mean() > 0.05  # the header
        for u, v in anchors.astype(int):  # each robot's label, just above its anchor
            box = differ[max(0, v - 20):v, max(0, u - 40):u + 40]
            assert box.size and box.mean() > 0.05, (u, v)
        assert differ.mean() < 0.3  # the scene itself is drawn the same
    finally:
        maker.close()
        bare.close()


@pytest.mark.parametrize("camera", ["follow:youbot1", "auto", "grid"])
def test_every_camera_renders(logged, camera: str) -> None:
    _, _, out = logged
    _, maker = _frame(out, camera=camera)
    try:
        img = maker.frame(8.0)
        assert img.shape == (360, 640, 3) and img.std() > 5
    finally:
        maker.close()


def test_bad_camera_and_times_are_refused(logged) -> None:
    _, _, out = logged
    with pytest.raises(ConfigError, match="youbot7"):
        _frame(out, camera="follow:youbot7")
    with pytest.raises(ConfigError, match="--camera"):
        _frame(out, camera="sideways")
    with pytest.raises(ConfigError, match="--from"):
        _frame(out, t_from=100.0)


def _count_frames(path: Path) -> int:
    import imageio.v2 as imageio

    reader = imageio.get_reader(str(path))
    try:
        return sum(1 for _ in reader)
    finally:
        reader.close()


def test_video_command_writes_the_clip(logged, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, _, out = logged
    mp4 = tmp_path / "clip.mp4"
    assert main(["video", str(out), "--out", str(mp4), "--from", "2", "--to", "4", "--size", "320x180",
                 "--fps", "4"]) == 0
    assert _count_frames(mp4) == 9  # 2.0, 2.25 ... 4.0
    assert "9 frames" in capsys.readouterr().out


def test_video_jobs_join_the_chunks(logged, tmp_path: Path) -> None:
    _, _, out = logged
    mp4 = tmp_path / "par.mp4"
    assert main(["video", str(out), "--out", str(mp4), "--to", "5", "--size", "320x180", "--fps", "5",
                 "--jobs", "2"]) == 0
    assert _count_frames(mp4) == 26


def test_video_without_a_log_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["video", str(tmp_path), "--out", str(tmp_path / "a.mp4")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "states.npz" in err


def test_experiments_keep_a_log_per_trial_unless_told_not(tmp_path: Path) -> None:
    from youbotsim.experiments import pool
    from youbotsim.experiments.specs import TrialSpec

    spec = TrialSpec(experiment="exp", trial="t0", blueprint=str(blueprint_file("square")), seed=0, max_time=2.0)
    pool.run_trials([spec], tmp_path / "a", jobs=1, progress=False)
    rec = json.loads((tmp_path / "a" / "exp" / "t0.json").read_text())
    assert pool.STATES_KEY not in rec and rec["failure"].startswith("time limit")
    log = StateLog.load(pool.states_path(tmp_path / "a", spec))
    assert log.t[-1] == pytest.approx(2.0, abs=0.03) and log.meta["seed"] == 0
    pool.run_trials([spec], tmp_path / "b", jobs=1, progress=False, states=False)
    assert (tmp_path / "b" / "exp" / "t0.json").exists()
    assert not pool.states_path(tmp_path / "b", spec).exists()


def test_the_viewer_playback_clock() -> None:
    from youbotsim.viz import player as P

    p = P.Player(duration=100.0)
    assert p.advance(2.0) == 2.0
    p.key(P.KEY_EQUAL)
    assert p.advance(1.0) == 4.0 and p.speed == 2.0
    p.key(P.KEY_SPACE)
    assert p.advance(5.0) == 4.0 and p.paused
    p.key(P.KEY_RIGHT)
    assert p.t == 14.0
    p.key(P.KEY_LEFT), p.key(P.KEY_LEFT)
    assert p.t == 0.0
    p.key(P.KEY_SPACE)
    assert p.advance(1000.0) == 100.0  # stops at the end
    p.key(P.KEY_HOME)
    assert p.t == 0.0
    for _ in range(20):
        p.key(P.KEY_MINUS)
    assert p.speed == P.SPEED_MIN


def test_view_of_a_log_without_a_display_is_one_line(logged, monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    from youbotsim.trial.statelog import StateLog
    from youbotsim.viz.player import Player, status_text

    _, _, out = logged
    log = StateLog.load(out)
    left, right = status_text(log, len(log.t) - 1, Player(log.duration))
    assert left.splitlines()[3:] == log.robots and "assembly:" in right
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "display" in err
    assert "youbotsim video DIR --out FILE.mp4" in err and "render" not in err  # render takes no log


def test_labels_read_part_names_without_the_mjcf_prefix_slash():
    from youbotsim.viz.replay_video import _cut

    assert _cut("fetch beam from beam_00/ / localize") == "fetch beam from beam_00 / localize"
    assert _cut("handoff:take youbot2 / close") == "handoff:take youbot2 / close"
    assert _cut("x" * 60, 48).endswith("...") and len(_cut("x" * 60, 48)) == 48


def test_the_log_and_the_record_name_the_mujoco_version(logged) -> None:
    import mujoco

    trial, _, out = logged
    assert StateLog.load(out).meta["mujoco"] == mujoco.__version__
    assert trial.record.to_dict()["provenance"] == {"mujoco": mujoco.__version__}


def _altered_log(out: Path, folder: Path, mjb: bytes | None = None, version: str | None = None) -> Path:
    import dataclasses

    log = StateLog.load(out)
    meta = dict(log.meta)
    if version is not None:
        meta["mujoco"] = version
    path = folder / "states.npz"
    dataclasses.replace(log, meta=meta, model_mjb=log.model_mjb if mjb is None else mjb).save(path)
    return path


@pytest.mark.parametrize("command, suffix", [("video", ".mp4"), ("export-rerun", ".rrd")])
def test_a_log_of_another_mujoco_version_is_one_line_naming_both(logged, tmp_path: Path, command: str, suffix: str,
                                                                 capsys: pytest.CaptureFixture[str],
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    import mujoco

    _, _, out = logged
    monkeypatch.chdir(tmp_path)
    good = StateLog.load(out).model_mjb
    path = _altered_log(out, tmp_path, mjb=b"\0\0\0\0" + good[4:], version="2.9.9")  # another header
    assert main([command, str(tmp_path), "--out", str(tmp_path / f"x{suffix}")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0], err
    assert "MuJoCo 2.9.9" in err[0] and f"MuJoCo {mujoco.__version__}" in err[0] and "internal" not in err[0]
    assert not (tmp_path / f"x{suffix}").exists()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()  # MuJoCo's warning went into the line


def test_a_damaged_model_in_the_log_is_one_line(logged, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, _, out = logged
    good = StateLog.load(out).model_mjb
    path = _altered_log(out, tmp_path, mjb=good[: len(good) // 2])
    assert main(["video", str(path), "--out", str(tmp_path / "x.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "damaged" in err[0], err
    with pytest.raises(ConfigError, match="damaged"):
        StateLog.load(path)


@pytest.mark.parametrize("what", ["qpos", "t", "shape"])
def test_a_log_with_non_finite_samples_is_one_line(logged, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   what: str) -> None:
    """A log whose positions or times are not finite (a trial never logs such a state) is
    refused when read, naming the file and the field, instead of rendering garbage."""
    import dataclasses

    _, _, out = logged
    log = StateLog.load(out)
    if what == "qpos":
        q = log.qpos.copy()
        q[7, 3] = np.nan
        bad = dataclasses.replace(log, qpos=q)
    elif what == "shape":  # positions not one row per sample: named as such, not as non-finite
        bad = dataclasses.replace(log, qpos=log.qpos[:-3])
    else:
        t = np.array(log.t, dtype=float)
        t[5] = t[4]
        bad = dataclasses.replace(log, t=t)
    path = tmp_path / "states.npz"
    bad.save(path)
    assert main(["video", str(path), "--out", str(tmp_path / "x.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    field = "qpos" if what == "shape" else what
    assert len(err) == 1 and str(path) in err[0] and field in err[0] and "damaged" in err[0], err
    assert ("shape" in err[0]) == (what == "shape"), err
    assert not (tmp_path / "x.mp4").exists()


def _boxes_drawn(monkeypatch: pytest.MonkeyPatch) -> list[tuple[float, float, float, float]]:
    """The overlay's text boxes (x0, y0, x1, y1), in the order drawn, from here on."""
    from youbotsim.viz import overlay

    drawn: list[tuple[float, float, float, float]] = []
    real = overlay._draw_box

    def spy(draw, x, y, lines, font, dims):
        drawn.append((x, y, x + dims[0], y + dims[1]))
        real(draw, x, y, lines, font, dims)

    monkeypatch.setattr(overlay, "_draw_box", spy)
    return drawn


def test_robot_labels_keep_off_the_header_and_the_event_list(monkeypatch: pytest.MonkeyPatch) -> None:
    """A robot label whose anchor lies under the header (or over the event list) is drawn
    clear of it, not over it (a new user saw 'parts placed 5 / 6' covered)."""
    from youbotsim.viz import overlay

    drawn = _boxes_drawn(monkeypatch)
    image = np.zeros((360, 640, 3), np.uint8)
    labels = [(60.0, 20.0, "youbot0 assembly", "place / lower", "assembly"),
              (80.0, 350.0, "youbot1 delivery", "fetch", "delivery")]
    overlay.draw_overlay(image, header="square  seed 0  t = 30.0 s  parts placed 5 / 6", labels=labels,
                         events=[(29.0, "placed", "youbot0 placed l1_west: error 1.2 mm")], now=30.0)
    header, events, *robots = drawn
    assert len(robots) == 2
    for box in robots:
        assert not overlay._overlaps(box, header) and not overlay._overlaps(box, events), (box, header, events)


def test_labels_of_robots_side_by_side_under_the_header_cover_neither(monkeypatch: pytest.MonkeyPatch) -> None:
    """Two robots at one handoff just below the header: each label finds a height where it
    covers neither the other nor the header (they were drawn over each other: the second one
    moved above the first, into the header, and then back below it onto the first)."""
    from youbotsim.viz import overlay

    drawn = _boxes_drawn(monkeypatch)
    labels = [(230.0, 95.0, "youbot0 (assembly)", "handoff:take youbot1 / pregrasp", "assembly"),
              (240.0, 96.0, "youbot1 (delivery)", "handoff:give youbot0 / offer", "delivery")]
    overlay.draw_overlay(np.zeros((360, 640, 3), np.uint8), header="square  seed 0  t = 104.0 s  parts placed 1 / 4",
                         labels=labels, events=[], now=104.0)
    header, a, b = drawn
    assert not overlay._overlaps(a, b) and not overlay._overlaps(a, header) and not overlay._overlaps(b, header)


def test_the_grid_titles_each_robot_s_tile_and_gives_the_events_a_tile(logged) -> None:
    """--camera grid: the overview, then one tile per robot titled with its name, role and
    activity in the tile's top-left corner (a new user could not tell the tiles apart), the
    events in the tile left over."""
    _, _, out = logged
    log, maker = _frame(out, camera="grid")
    bare_log, bare = _frame(out, camera="grid", overlay=False)
    try:
        t = 8.0
        i = maker.replay.set_time(t)
        _, _, grid = maker._grid_frame(t, i)
        cols, rows, tw, th = maker.grid
        assert cols * rows > 1 + len(log.robots)  # 2 robots: a 2 x 2 grid, one tile to spare
        assert [title[1] for title in grid["titles"]] == [f"{r} ({role})" for r, role in zip(log.robots, log.meta["roles"])]
        tiles = [title[0] for title in grid["titles"]] + [grid["events_tile"]]
        assert len(set(tiles)) == len(tiles) and (0, 0, tw, th) not in tiles
        img, plain = maker.frame(t), bare.frame(t)
        differ = np.any(img != plain, axis=2)
        for x0, y0, x1, y1 in tiles:  # a title (or the events' heading) in each tile's corner
            assert differ[y0 + 8:y0 + 20, x0 + 8:x0 + 80].mean() > 0.1, (x0, y0)
    finally:
        maker.close()
        bare.close()


def test_the_close_up_frames_one_group_of_robots(logged, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two handoffs or placements at opposite ends of the site: the ``auto`` close-up frames the
    first robot and those near it, not all of them (a new user saw an inset as wide as the
    overview)."""
    from youbotsim.viz import replay as R

    _, _, out = logged
    rp = R.Replay(StateLog.load(out))
    where = {0: (0.0, 0.0), 1: (0.9, 0.0)}
    monkeypatch.setattr(rp, "smoothed_xy", lambda t, robots: np.array([where[r] for r in robots]))
    assert rp.one_group(10.0, [0, 1]) == [0, 1]  # a giver and its receiver
    where[1] = (R.GROUP_M + 6.0, 0.0)
    assert rp.one_group(10.0, [0, 1]) == [0] and rp.one_group(10.0, [1, 0]) == [1]
    assert rp.one_group(10.0, []) == [] and rp.one_group(10.0, [1]) == [1]


@pytest.mark.parametrize("content", [b"hi\n", b"PK\x03\x04 truncated", b""])
def test_a_file_that_is_not_a_state_log_is_one_line_without_numpy_s_advice(tmp_path: Path, capsys, content) -> None:
    """A text file, a truncated archive or an empty file named states.npz: one line saying it
    is damaged or not a state log, not numpy's advice to load pickles (a new user saw it)."""
    (tmp_path / "states.npz").write_bytes(content)
    assert main(["video", str(tmp_path), "--out", str(tmp_path / "a.mp4"), "--to", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is damaged or not a youbotsim state log" in err[0], err
    assert "pickle" not in err[0] and "allow_pickle" not in err[0]
