"""``youbotsim render BLUEPRINT --robots N --out FILE.png``: a headless still of a team scene.

The still shows the scene at its ``home`` keyframe (robots at their start poses, parts in the
cache) from the ``overview`` camera; ``--placed`` shows the parts at their blueprint poses
instead (the finished structure).
"""

from __future__ import annotations

import argparse

from youbotsim.errors import ConfigError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("blueprint", help="shipped blueprint name (square, tower, ...) or blueprint YAML file")
    p.add_argument("--robots", type=int, default=4, help="number of youBots (default: 4)")
    p.add_argument("--out", required=True, help="output PNG file")
    p.add_argument("--width", type=int, default=1280, help="image width [px] (default: 1280)")
    p.add_argument("--height", type=int, default=720, help="image height [px] (default: 720)")
    p.add_argument("--shadows", action="store_true", help="draw shadows (slower)")
    p.add_argument(
        "--placed", action="store_true", help="show the parts at their blueprint poses"
    )


def run(args: argparse.Namespace) -> int:
    from youbotsim.viz import render  # sets MUJOCO_GL before mujoco is imported
    from youbotsim.blueprint import load_blueprint
    from youbotsim.cli.validate import blueprint_file
    from youbotsim.physics.scene import TeamConfig, build_team_scene

    if not str(args.out).lower().endswith(".png"):
        raise ConfigError("--out", None, f"must name a .png file, got {args.out!r}")
    blueprint = load_blueprint(blueprint_file(args.blueprint))
    scene = build_team_scene(blueprint, TeamConfig(n_robots=args.robots))
    data = scene.make_data()
    if args.placed:
        scene.place_blueprint(data)
    image = render.render_still(
        scene.model, data, args.width, args.height, shadows=args.shadows
    )
    path = render.save_png(image, args.out)
    print(f"wrote {path} ({args.width} x {args.height})")
    return 0
