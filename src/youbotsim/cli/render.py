"""``youbotsim render BLUEPRINT --robots N --out FILE.png``: a headless still of a team scene.

The still shows the scene at its ``home`` keyframe (robots at their start poses, parts in the
cache) from the ``overview`` camera; ``--placed`` shows the parts at their blueprint poses
instead (the finished structure). The scene is the one ``run`` deploys (the blueprint's site
plan: its build areas, the cache where the plan puts it, the robots at their planned start
poses), with ``--assembly``/``--delivery`` robots (default: ``--robots`` split, half of them,
rounded up, assembly robots). The blueprint is checked as ``validate --physical --reach``
checks it and the output file before the scene is built.
"""

from __future__ import annotations

import argparse

from youbotsim.cli.args import add_scene_team_arguments, check_bound, help_with_bound, integer, path_text


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("blueprint", type=path_text,
                   help="shipped blueprint name (square, tower, ...) or blueprint YAML file")
    add_scene_team_arguments(p)
    p.add_argument("--out", required=True, help="output PNG file")
    p.add_argument("--width", type=integer, default=1280, metavar="PX",
                   help=help_with_bound("image width [px] (default: 1280)", "width"))
    p.add_argument("--height", type=integer, default=720, metavar="PX",
                   help=help_with_bound("image height [px] (default: 720)", "height"))
    p.add_argument("--shadows", action="store_true", help="draw shadows (slower)")
    p.add_argument(
        "--placed", action="store_true", help="show the parts at their blueprint poses"
    )


def run(args: argparse.Namespace) -> int:
    from youbotsim.viz import render  # sets MUJOCO_GL before mujoco is imported
    from youbotsim.cli.args import planned_scene
    from youbotsim.outputs import check_output_file

    for key, flag in (("robots", "--robots"), ("width", "--width"), ("height", "--height")):
        if getattr(args, key) is not None:
            check_bound(getattr(args, key), key, flag)
    check_output_file(args.out, "--out", ".png")
    _blueprint, scene = planned_scene(args)
    data = scene.make_data()
    if args.placed:
        scene.place_blueprint(data)
    image = render.render_still(
        scene.model, data, args.width, args.height, shadows=args.shadows
    )
    path = render.save_png(image, args.out)
    print(f"wrote {path} ({args.width} x {args.height})")
    return 0
