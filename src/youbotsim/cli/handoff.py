"""``youbotsim handoff --seed S [--blueprint B] [--part-type T] [--video out.mp4] [--set name=value ...]``:
one handoff on the physics.

A 2-robot scene with the square blueprint: ``youbot1`` (delivery) picks beam 0 from the cache,
off-centre, and hands it to ``youbot0`` (assembly), which waits facing its cell
(:mod:`youbotsim.skills.scenario`). ``--blueprint stairs`` (and ``--part-type red_cube``) hands
over a 40 mm cube instead, on the floor (too short for two grippers side by side). Prints the
outcome (success, or the failure's reason), the mode (in the air or on the floor), the part's
final pose error in the receiver's grip (ground truth against the receiver's belief) and the
handoff's duration. Exit code 0 on success, 1 on failure, 2 on bad input.

``--set`` takes any :class:`~youbotsim.skills.params.SkillParams` field for both robots
(``grip_force=0.5``), ``receiver.FIELD`` (or ``assembly.FIELD``) for the receiver alone
(``receiver.grip_force=0.05``: the paper's loose grip of the assembly robot), ``giver.FIELD``
(or ``delivery.FIELD``) for the giver alone, as a trial takes them, and the world's ``localization.*`` and
``network.*`` fields (``network.latency_s=2``); ``--list-params`` prints them with their defaults.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from youbotsim.cli.args import bounded_float, check_bound, help_with_bound, integer, path_text
from youbotsim.limits import BOUNDS

#: the handoff scenario's simulated time limit [s] (run_handoff's default), for the progress bar
HANDOFF_MAX_TIME = 150.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=integer, default=None, metavar="S",
                   help=help_with_bound("the trial's seed (required, except with --list-params)", "seed"))
    p.add_argument("--blueprint", type=path_text, default="square",
                   help="scene blueprint: a shipped name (square, stairs, ...) or a file (default square)")
    p.add_argument("--part-type", default=None, metavar="TYPE",
                   help="type of the part handed over (default: the blueprint's first part type)")
    p.add_argument("--video", type=path_text, default=None, help="write an MP4 of the trial to this file")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="override a skill, localization.* or network.* parameter (repeatable)")
    p.add_argument("--fps", type=bounded_float("fps"), default=20.0,
                   help=f"video frames per simulated second (default 20; > 0, at most {BOUNDS['fps'].high:g})")
    p.add_argument("--list-params", action="store_true", help="print the parameters and exit")


def _list_params() -> None:
    """Print every skill, localization and network parameter with its default."""
    from dataclasses import fields

    from youbotsim.physics.world import WorldConfig
    from youbotsim.skills.params import describe

    for name, default, doc in describe():
        print(f"{name} = {default!r}: {doc}")
    wc = WorldConfig()
    for prefix, obj in (("localization.", wc.localization), ("network.", wc.network)):
        for f in fields(obj):
            print(f"{prefix}{f.name} = {getattr(obj, f.name)!r}")


def _check_scene(args: argparse.Namespace) -> str:
    """The scenario's blueprint file, checked with its part type, physically, and the video
    file, before any physics.

    Raises:
        ConfigError, BlueprintError: naming the flag, or the blueprint's part type and field.
    """
    from youbotsim.blueprint import check_physical
    from youbotsim.cli.validate import blueprint_file
    from youbotsim.errors import ConfigError
    from youbotsim.outputs import check_output_file
    from youbotsim.skills.scenario import check_scenario

    blueprint = blueprint_file(args.blueprint)
    try:
        bp, part_type = check_scenario(blueprint, args.part_type)
    except ConfigError as exc:
        flag = "--part-type" if exc.key == "part_type" else "--blueprint"
        raise ConfigError(flag, None, exc.message) from None
    check_physical(bp, robots=2)  # what the scene and the gripper can hold
    if max(bp.part_types[part_type].supply, bp.type_counts().get(part_type, 0)) < 1:
        raise ConfigError("--part-type", part_type, "has no part in the cache (supply 0 and no part in the blueprint)")
    if args.video:
        from youbotsim.viz.gl import check_gl_backend

        check_output_file(args.video, "--video", ".mp4")
        check_gl_backend()
    return blueprint


def run(args: argparse.Namespace) -> int:
    from youbotsim.cli.progress import SimProgress, world_ticker
    from youbotsim.errors import ConfigError
    from youbotsim.experiments.handoff import handoff_parameters, refuse_agent_keys
    from youbotsim.skills.params import parse_set_pairs
    from youbotsim.skills.scenario import run_handoff

    if args.list_params:
        _list_params()
        return 0
    if args.seed is None:
        raise ConfigError("--seed", None, "is required (only --list-params runs without it)")
    check_bound(args.seed, "seed", "--seed")
    pairs = parse_set_pairs(args.sets)
    refuse_agent_keys(list(pairs))
    # as a trial reads them: giver.X / delivery.X for the giver, receiver.X / assembly.X for
    # the receiver (skill parameters only), the rest for both and the world
    params, world_config, receiver_params = handoff_parameters(tuple(pairs.items()))
    blueprint = _check_scene(args)
    recorder = None
    on_tick = None
    holder: dict = {}
    if args.video:
        from youbotsim.viz.video import VideoRecorder

        def on_tick(world):  # type: ignore[no-untyped-def]
            if "rec" not in holder:
                holder["rec"] = VideoRecorder(world.model, args.video, fps=args.fps)
            holder["rec"](world)

    progress = SimProgress(f"handoff {Path(blueprint).stem}", HANDOFF_MAX_TIME)
    try:
        res = run_handoff(args.seed, params, world_config, on_tick=world_ticker(progress, on_tick),
                          receiver_params=receiver_params, blueprint=blueprint,
                          part_type=args.part_type)
    finally:
        progress.close()
        if "rec" in holder:
            recorder = holder["rec"]
            recorder.close()
    print(f"handoff seed {args.seed}: {'success' if res.success else 'FAILED: ' + str(res.reason)}")
    print(f"  part {res.part_name} handed over {'on the floor' if res.on_floor else 'in the air'}")
    if math.isfinite(res.pose_error):
        print(f"  part pose error in the receiver's grip: {res.pose_error * 1e3:.1f} mm, "
              f"{math.degrees(res.yaw_error):.2f} deg")
    else:
        print("  part pose error in the receiver's grip: n/a (the receiver holds nothing)")
    if math.isfinite(res.handoff_duration):
        print(f"  handoff duration (first offer to the receiver leaving with the part): {res.handoff_duration:.1f} s")
    else:
        print("  handoff duration: n/a (the handoff never completed)")
    rtf = res.real_time_factor
    print(f"  trial: {res.sim_time:.1f} s simulated in {res.wall_time:.1f} s "
          f"({rtf:.2g}x real time); offers {res.offers}, grasp attempts "
          f"{res.attempts}, re-targets {res.retargets}, robot contacts {len(res.collisions)}")
    if recorder is not None:
        print(f"  video: {recorder.path} ({recorder.frames} frames, "
              f"{recorder.seconds_per_frame * 1e3:.0f} ms per frame)")
    return 0 if res.success else 1
