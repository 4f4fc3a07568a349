"""``youbotsim validate BLUEPRINT``: check a blueprint (a file, or a shipped name such as ``square``).

Exit 0 with a one-line summary on stdout (name, part count, parts per type, graph sizes), or
exit 2 with exactly one line on stderr naming the file, the part id and the field at fault.
Never a traceback: an unexpected internal error is also reported as one line (exit 2).
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="BLUEPRINT",
                   help="blueprint YAML file (format: blueprints/README.md) or shipped name (square, tower, ...)")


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
    from youbotsim.errors import BlueprintError

    try:
        bp = load_blueprint(blueprint_file(args.file))
    except BlueprintError as exc:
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
        f"{len(bp.gp_edges())} G_p edges, {len(bp.gr_edges())} G_r edges\n"
    )
    return 0
