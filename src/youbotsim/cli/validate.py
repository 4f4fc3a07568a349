"""``youbotsim validate BLUEPRINT [--physical]``: check a blueprint (a file, or a shipped name
such as ``square``).

Plain ``validate`` checks the format, the numbers, the ids, the graphs and the geometry: a
blueprint for the abstract simulator (the airplane, whose parts have no models) is valid.
``--physical`` also checks what the physics can hold (:mod:`youbotsim.blueprint.physical`): part
models present, grip widths within the gripper's range and shared by every type, parts narrow
enough for the cache, the structure inside the arena, the cache within MuJoCo's material limit
for a team of ``--robots`` robots; ``run``, ``render``, ``view`` and ``handoff`` run the same
check before any physics.

Exit 0 with a one-line summary on stdout (name, part count, parts per type, graph sizes), or
exit 2 with exactly one line on stderr naming the file, the part id and the field at fault.
Never a traceback: an unexpected internal error is also reported as one line (exit 2).
"""

from __future__ import annotations

import argparse
import math
import sys

from youbotsim.cli.args import check_bound, help_with_bound, integer, path_text


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="BLUEPRINT", type=path_text,
                   help="blueprint YAML file (format: blueprints/README.md) or shipped name (square, tower, ...)")
    p.add_argument("--physical", action="store_true",
                   help="also check what the physics can hold (part models, grip widths, cache, arena)")
    p.add_argument("--robots", type=integer, default=None, metavar="N",
                   help=help_with_bound("with --physical: robots in the scene (default: 2)", "robots"))
    p.add_argument("--reach", action="store_true",
                   help="also check that the robots can place every part (placement stations from "
                        "reachability) and that the site plan has room (cache, homes), as a trial does at its start")
    p.add_argument("--assembly", type=integer, default=None, metavar="N",
                   help=help_with_bound("with --reach: assembly robots of the site plan (default 1)", "robots_per_role"))
    p.add_argument("--delivery", type=integer, default=None, metavar="M",
                   help=help_with_bound("with --reach: delivery robots of the site plan (default 1)", "robots_per_role"))


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def blueprint_file(name_or_path: str) -> str:
    """The file of a blueprint given as a path or a shipped name; a name that is neither is
    returned as it is, so loading it reports what is wrong with that path."""
    from youbotsim import assets
    from youbotsim.errors import ConfigError

    try:
        return str(assets.find_blueprint(name_or_path))
    except ConfigError:
        return name_or_path


def _flags_of_checks(args: argparse.Namespace) -> None:
    """``--robots`` goes with ``--physical``, ``--assembly``/``--delivery`` with ``--reach`` (alone
    they would be ignored); then the defaults (2 robots, 1 + 1).

    Raises:
        ConfigError: such a flag without its check.
    """
    from youbotsim.errors import ConfigError

    for key, check in (("robots", "physical"), ("assembly", "reach"), ("delivery", "reach")):
        if getattr(args, key, None) is not None and not getattr(args, check, False):
            raise ConfigError(f"--{key}", None, f"applies with --{check} only (give --{check}, or leave --{key} out)")
    for key, default in (("robots", 2), ("assembly", 1), ("delivery", 1)):
        if getattr(args, key, None) is None:
            setattr(args, key, default)


def run(args: argparse.Namespace) -> int:
    from youbotsim.blueprint import check_physical, load_blueprint
    from youbotsim.errors import BlueprintError, YoubotsimError

    _flags_of_checks(args)
    check_bound(getattr(args, "robots", 2), "robots", "--robots")
    try:
        bp = load_blueprint(blueprint_file(args.file))
        if getattr(args, "physical", False):
            check_physical(bp, getattr(args, "robots", 2))
            from youbotsim.trial.schedule import check_supply

            check_supply(bp, str(args.file), (), math.inf)  # the cache must hold every part
        reach = _reach(bp, args) if getattr(args, "reach", False) else ""
    except (BlueprintError, YoubotsimError) as exc:
        sys.stderr.write(f"youbotsim validate: error: {_one_line(str(exc))}\n")
        return 2
    except Exception as exc:  # noqa: BLE001 - the contract is one line, never a traceback
        sys.stderr.write(
            f"youbotsim validate: error: {_one_line(args.file)}: internal error while validating "
            f"({type(exc).__name__}: {_one_line(str(exc))}); please report it\n"
        )
        return 2
    counts = ", ".join(f"{name} {n}" for name, n in bp.type_counts().items())
    physical = "; the physics can build it" if getattr(args, "physical", False) else ""
    sys.stdout.write(
        f"{bp.source}: OK: blueprint {bp.name!r}: {len(bp)} parts ({counts}); "
        f"{len(bp.gp_edges())} G_p edges, {len(bp.gr_edges())} G_r edges{physical}{reach}\n"
    )
    return 0


def _reach(bp: object, args: argparse.Namespace) -> str:
    """Run the trial's start-up check; the summary's suffix (raises on the first problem)."""
    from youbotsim.site.plan import plan_site
    from youbotsim.site.reach import ReachRobot
    from youbotsim.trial.deploy import check_deployable

    na, nd = getattr(args, "assembly", 1), getattr(args, "delivery", 1)
    check_bound(na, "robots_per_role", "--assembly")
    check_bound(nd, "robots_per_role", "--delivery")
    robot = ReachRobot.default()
    check_deployable(bp, str(args.file), robot)  # type: ignore[arg-type]
    names = [f"youbot{i}" for i in range(na + nd)]
    site = plan_site(bp, names[:na], names[na:], robot)  # type: ignore[arg-type]
    c = site.cache_center
    return (f"; every part reachable; site: {len(site.build_areas)} build area(s), cache at "
            f"({c[0]:.2f}, {c[1]:.2f}) m")
