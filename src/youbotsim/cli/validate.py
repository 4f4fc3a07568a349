"""``youbotsim validate FILE``: check a blueprint.

Exit 0 with a one-line summary on stdout (name, part count, parts per type, graph sizes), or
exit 2 with exactly one line on stderr naming the file, the part id and the field at fault.
Never a traceback: an unexpected internal error is also reported as one line (exit 2).
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="blueprint YAML file (format: blueprints/README.md)")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def run(args: argparse.Namespace) -> int:
    from youbotsim.blueprint import load_blueprint
    from youbotsim.errors import BlueprintError

    try:
        bp = load_blueprint(args.file)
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
