"""``youbotsim view BLUEPRINT --robots N``: MuJoCo's interactive viewer on a team scene.

Needs a display (``DISPLAY`` or ``WAYLAND_DISPLAY``); without one it prints one line and exits
with code 2. The scene starts at its ``home`` keyframe and the physics runs with zero controls
(the robots hold their home pose), so the view is for looking, not for driving a trial.
"""

from __future__ import annotations

import argparse
import os
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("blueprint", help="shipped blueprint name (square, tower, ...) or blueprint YAML file")
    p.add_argument("--robots", type=int, default=4, help="number of youBots (default: 4)")
    p.add_argument(
        "--placed", action="store_true", help="start with the parts at their blueprint poses"
    )


def has_display() -> bool:
    """Whether an X11 or Wayland display is available to open a window on."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run(args: argparse.Namespace) -> int:
    if not has_display():
        sys.stderr.write(
            "youbotsim view: error: no display (DISPLAY and WAYLAND_DISPLAY are unset); "
            "use 'youbotsim render BLUEPRINT --out FILE.png' for a headless still\n"
        )
        return 2
    from youbotsim.blueprint import load_blueprint
    from youbotsim.cli.validate import blueprint_file
    from youbotsim.physics.scene import TeamConfig, build_team_scene

    blueprint = load_blueprint(blueprint_file(args.blueprint))
    scene = build_team_scene(blueprint, TeamConfig(n_robots=args.robots))
    data = scene.make_data()
    if args.placed:
        scene.place_blueprint(data)

    import mujoco.viewer  # imported here: it needs the display

    mujoco.viewer.launch(scene.model, data)
    return 0
