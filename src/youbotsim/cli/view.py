"""``youbotsim view BLUEPRINT --robots N``: MuJoCo's interactive viewer on a team scene;
``youbotsim view DIR``: a recorded trial played back from its state log (``DIR/states.npz``,
or a ``.states.npz`` file) in the same viewer, without physics: space pauses, ``=`` / ``-``
double / halve the speed, the right / left arrows jump 10 s, Home goes back to the start
(:class:`youbotsim.viz.player.Player`); the clock, the parts placed and each robot's activity
are shown in the viewer's corner.

Needs a display that opens (``DISPLAY`` or ``WAYLAND_DISPLAY``, tried with GLFW before anything
is built); without one it prints one line and exits with code 2, leaving no ``MUJOCO_LOG.TXT``
behind. The scene is the one ``run`` deploys (the site plan, as for ``render``). The scene starts at its ``home`` keyframe and the physics runs with zero controls (the
robots hold their home pose), so the view is for looking, not for driving a trial.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from youbotsim.cli.args import add_scene_team_arguments, check_bound, path_text

#: the file MuJoCo appends its errors to, in the working directory
MUJOCO_LOG = "MUJOCO_LOG.TXT"
_HEADLESS = "use 'youbotsim render BLUEPRINT --out FILE.png' for a headless still"
#: the same for a recorded trial (``render`` takes a blueprint, not a state log)
_HEADLESS_LOG = "use 'youbotsim video DIR --out FILE.mp4' for a headless video of the trial"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("blueprint", type=path_text, help="shipped blueprint name (square, tower, ...) or blueprint YAML file; or a "
                                     "trial's folder (holding states.npz) or a .npz state log to play back")
    add_scene_team_arguments(p)
    p.add_argument(
        "--placed", action="store_true", help="start with the parts at their blueprint poses"
    )


def has_display() -> bool:
    """Whether an X11 or Wayland display is named to open a window on."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def display_problem(hint: str = _HEADLESS) -> str | None:
    """Why no window can be opened (no display named, GLFW missing, the display does not open,
    tried quietly), ending in ``hint`` (what to do instead), or ``None`` when one can."""
    if not has_display():
        return f"no display (DISPLAY and WAYLAND_DISPLAY are unset); {hint}"
    try:
        import glfw
    except Exception as exc:  # noqa: BLE001 - the library or its shared object is missing
        return f"no display: GLFW cannot be loaded ({' '.join(str(exc).split())}); {hint}"
    before = glfw.ERROR_REPORTING
    glfw.ERROR_REPORTING = "ignore"  # its warnings would be lines of their own
    try:
        ok = glfw.init()
        if ok:
            glfw.terminate()
    finally:
        glfw.ERROR_REPORTING = before
    if ok:
        return None
    named = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    return f"no usable display: {named!r} cannot be opened; {hint}"


def _is_log(text: str) -> bool:
    return Path(text).is_dir() or text.lower().endswith(".npz")


def run(args: argparse.Namespace) -> int:
    from youbotsim.cli.args import planned_scene, scene_roles

    if _is_log(args.blueprint):
        return _play(args.blueprint)
    if args.robots is not None:
        check_bound(args.robots, "robots", "--robots")
    scene_roles(args)  # bad role counts are refused before the display is tried
    _blueprint, scene = planned_scene(args)  # and the blueprint, its checks and the scene: no display needed
    problem = display_problem()
    if problem is not None:
        sys.stderr.write(f"youbotsim view: error: {problem}\n")
        return 2
    data = scene.make_data()
    if args.placed:
        scene.place_blueprint(data)

    import mujoco.viewer  # imported here: it needs the display

    log = Path(MUJOCO_LOG)
    had_log = log.exists()
    try:
        mujoco.viewer.launch(scene.model, data)
    finally:
        if not had_log and log.exists():  # MuJoCo's own copy of an error already reported
            log.unlink()
    return 0


def _play(path: str) -> int:
    """Play a state log back in the viewer (the log is checked before the display)."""
    import time

    from youbotsim.trial.statelog import StateLog
    from youbotsim.viz.player import Player, status_text
    from youbotsim.viz.replay import Replay

    log = StateLog.load(path)
    problem = display_problem(_HEADLESS_LOG)
    if problem is not None:
        sys.stderr.write(f"youbotsim view: error: {problem}\n")
        return 2
    import mujoco
    import mujoco.viewer  # imported here: it needs the display

    rp = Replay(log)
    player = Player(log.duration)
    with mujoco.viewer.launch_passive(rp.model, rp.data, key_callback=player.key) as viewer:
        last = time.perf_counter()
        while viewer.is_running():
            now = time.perf_counter()
            player.advance(now - last)
            last = now
            with viewer.lock():
                i = rp.set_time(player.t)
            if hasattr(viewer, "set_texts"):  # outside the lock: it may take it itself
                viewer.set_texts((None, mujoco.mjtGridPos.mjGRID_TOPLEFT, *status_text(log, i, player)))
            viewer.sync()
            time.sleep(1.0 / 60.0)
    return 0
