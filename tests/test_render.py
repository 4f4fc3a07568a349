"""Headless rendering (youbotsim.viz.render) and the render/view commands."""

from __future__ import annotations

import argparse
from pathlib import Path

from conftest import blueprint_file

from youbotsim.viz import render  # first: it sets MUJOCO_GL before mujoco is imported

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from youbotsim import constants as C
from youbotsim.blueprint import load_blueprint
from youbotsim.cli.main import main
from youbotsim.cli import view
from youbotsim.errors import ConfigError
from youbotsim.physics.scene import TeamConfig, build_team_scene



@pytest.fixture(scope="module")
def square_scene():
    return build_team_scene(load_blueprint(blueprint_file("square")), TeamConfig(n_robots=2))


def _colour_share(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> float:
    return float(np.mean(np.all(np.abs(img.astype(int) - rgb) < tol, axis=-1)))


def test_render_still_is_not_blank(square_scene) -> None:
    d = square_scene.make_data()
    img = render.render_still(square_scene.model, d, 320, 180)
    assert img.shape == (180, 320, 3) and img.dtype == np.uint8
    assert img.std() > 10.0, "a blank frame"
    # the grey floor dominates; the orange robots and the beige beams are visible
    grey = np.mean((np.abs(img[..., 0].astype(int) - img[..., 2]) < 12) & (img.mean(-1) > 90))
    assert grey > 0.3
    assert _colour_share(img, (242, 115, 13)) > 0.001  # youbot_orange
    assert _colour_share(img, (229, 212, 173)) > 0.0003  # foam_beige


def test_renderer_checks_its_arguments(square_scene) -> None:
    m = square_scene.model
    with pytest.raises(ConfigError, match="offscreen buffer"):
        render.SceneRenderer(m, 4000, 3000)
    with pytest.raises(ConfigError, match="camera"):
        render.SceneRenderer(m, 64, 64, camera="nope")
    with pytest.raises(ConfigError):
        render.SceneRenderer(m, 0, 64)


def test_shadows_and_multisamples(square_scene) -> None:
    d = square_scene.make_data()
    model = square_scene.spec.compile()  # a copy: multisamples writes model.vis
    mujoco.mj_resetDataKeyframe(model, d, 0)
    mujoco.mj_forward(model, d)
    with render.SceneRenderer(model, 160, 90, shadows=True, multisamples=0) as r:
        a = r.render(d)
    assert model.vis.quality.offsamples == 0
    with render.SceneRenderer(model, 160, 90, shadows=False, multisamples=0) as r:
        b = r.render(d)
    assert a.std() > 10.0 and b.std() > 10.0
    assert not np.array_equal(a, b)  # shadows change the picture


def test_render_command_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "tower.png"
    rc = main(["render", "tower", "--robots", "1", "--out", str(out), "--width", "320", "--height", "180", "--placed"])
    assert rc == 0 and out.is_file()
    img = imageio.imread(out)
    assert img.shape[:2] == (180, 320) and img.std() > 10.0


def test_render_command_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bp = str(blueprint_file("square"))
    assert main(["render", bp, "--out", str(tmp_path / "x.jpg")]) == 2
    assert main(["render", bp, "--robots", "0", "--out", str(tmp_path / "x.png")]) == 2
    assert main(["render", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("youbotsim render: error:") for line in err)


def test_view_without_display_exits_2(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert not view.has_display()
    rc = view.run(argparse.Namespace(blueprint="square", robots=2, placed=False))
    assert rc == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no display" in err
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-0")
    assert view.has_display()


def test_overview_camera_sees_the_build_area_and_the_cache(square_scene) -> None:
    """Project the build-area centre and every cache slot into the overview image."""
    m = square_scene.model
    d = square_scene.make_data()
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, C.OVERVIEW_CAMERA)
    pos, R = d.cam_xpos[cam], d.cam_xmat[cam].reshape(3, 3)
    tan_v = np.tan(np.radians(0.5 * m.cam_fovy[cam]))
    pts = [np.zeros(3)] + [np.array(s.T_world_part.position) for s in square_scene.cache.slots]
    pts += [np.array([x, y, 0.0]) for x, y, _ in square_scene.start_poses]
    for p in pts:
        c = R.T @ (p - pos)  # camera frame: looks along -z
        assert c[2] < 0
        assert abs(c[1] / -c[2]) < tan_v and abs(c[0] / -c[2]) < tan_v * 16 / 9


def test_stamp_text_draws_white_on_a_dark_box() -> None:
    from youbotsim.viz.video import stamp_text

    img = np.full((180, 320, 3), 90, dtype=np.uint8)
    stamp_text(img, "t = 12.5 s")
    assert (img > 200).any() and (img < 90).any()
    assert (img[120:, :] == 90).all()  # only the top-left corner changes


def test_overhead_camera_frames_its_box(square_scene) -> None:
    extent = ((-3.0, -4.5), (3.0, 3.0))
    cam = render.overhead_camera(square_scene.model, extent, 320, 180)
    assert cam.type == mujoco.mjtCamera.mjCAMERA_FREE and cam.elevation < 0
    d = square_scene.make_data()
    with render.SceneRenderer(square_scene.model, 320, 180, camera=cam) as r:
        assert r.render(d).std() > 10.0


def test_video_recorder_writes_a_frame_per_frame_instant(square_scene, tmp_path: Path) -> None:
    from types import SimpleNamespace

    from youbotsim.viz.video import VideoRecorder

    d = square_scene.make_data()
    with pytest.raises(ConfigError, match="mp4"):
        VideoRecorder(square_scene.model, tmp_path / "v.avi")
    path = tmp_path / "sub" / "v.mp4"
    with VideoRecorder(square_scene.model, path, fps=4.0, width=160, height=96) as rec:
        for t in (0.1, 0.2, 0.3, 1.0):  # frames due at 0 (t = 0.1), 0.25, 0.5 and 0.75, 1.0 (t = 1.0)
            rec(SimpleNamespace(t=t, data=d))
    assert rec.frames == 5 and path.stat().st_size > 0
    assert sum(1 for _ in imageio.get_reader(str(path), format="FFMPEG")) == 5


def test_render_and_view_use_the_site_plan_of_run() -> None:
    """The still and the viewer show the scene ``run`` deploys: the cache where the site plan
    puts it (not the default scene's) and the robots at their planned start poses."""
    from youbotsim.cli.args import planned_scene, scene_roles
    from youbotsim.skills.params import SkillParams
    from youbotsim.trial.deploy import deploy

    path = str(Path(__file__).parent / "data" / "site" / "two_squares.yaml")
    args = argparse.Namespace(blueprint=path, robots=4, assembly=None, delivery=None)
    assert scene_roles(args) == (2, 2)
    bp, scene = planned_scene(args)
    site = deploy(bp, path, ["youbot0", "youbot1"], ["youbot2", "youbot3"], SkillParams())
    assert np.allclose(scene.cache.center, site.cache_center)
    assert np.allclose(np.asarray(scene.start_poses), [site.start_poses[f"youbot{i}"] for i in range(4)])
    default = build_team_scene(bp, TeamConfig(n_robots=4))
    assert not np.allclose(default.cache.center, site.cache_center)
    args3 = argparse.Namespace(blueprint=path, robots=4, assembly=3, delivery=1)
    assert scene_roles(args3) == (3, 1)
