"""``youbotsim validate [--reach] BLUEPRINT``: check a blueprint (a file, or a shipped name such
as ``square``).

Exit 0 with a one-line summary on stdout (name, part count, parts per type, graph sizes), or
exit 2 with exactly one line on stderr naming the file, the part id and the field at fault.
Never a traceback: an unexpected internal error is also reported as one line (exit 2).

``--reach`` also runs the check a trial runs at its start, without simulating: every part has
a placement base pose the assembly robots' arm reaches (:func:`~youbotsim.site.reach.check_reach`)
and the site plan finds room for the cache (``site:`` section) and the robots' homes.
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="BLUEPRINT",
                   help="blueprint YAML file (format: blueprints/README.md) or shipped name (square, tower, ...)")
    p.add_argument("--reach", action="store_true",
                   help="also check that the robots can place every part (placement stations from "
                        "reachability) and that the site plan has room (cache, homes), as a trial does at its start")
    p.add_argument("--assembly", type=int, default=1, metavar="N", help="assembly robots for --reach's site plan (default 1)")
    p.add_argument("--delivery", type=int, default=1, metavar="M", help="delivery robots for --reach's site plan (default 1)")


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


def run(args: argparse.Namespace) -> int:
    from youbotsim.blueprint import load_blueprint
    from youbotsim.errors import BlueprintError, YoubotsimError

    try:
        bp = load_blueprint(blueprint_file(args.file))
        reach = ""
        if args.reach:
            reach = _reach(bp, args)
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
    sys.stdout.write(
        f"{bp.source}: OK: blueprint {bp.name!r}: {len(bp)} parts ({counts}); "
        f"{len(bp.gp_edges())} G_p edges, {len(bp.gr_edges())} G_r edges{reach}\n"
    )
    return 0


def _reach(bp: object, args: argparse.Namespace) -> str:
    """Run the trial's start-up check; the summary's suffix (raises on the first problem)."""
    from youbotsim.errors import ConfigError
    from youbotsim.site.plan import plan_site
    from youbotsim.site.reach import ReachRobot
    from youbotsim.trial.deploy import check_deployable

    if args.assembly < 1 or args.delivery < 1:
        raise ConfigError("--assembly/--delivery", None, "need at least one robot of each role")
    robot = ReachRobot.default()
    check_deployable(bp, str(args.file), robot)  # type: ignore[arg-type]
    names = [f"youbot{i}" for i in range(args.assembly + args.delivery)]
    site = plan_site(bp, names[: args.assembly], names[args.assembly:], robot)  # type: ignore[arg-type]
    c = site.cache_center
    return (f"; every part reachable; site: {len(site.build_areas)} build area(s), cache at "
            f"({c[0]:.2f}, {c[1]:.2f}) m")
