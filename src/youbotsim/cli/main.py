"""The ``youbotsim`` command line.

Each subcommand lives in ``youbotsim.cli.<name>`` and provides
``add_arguments(parser)`` and ``run(args) -> int``. Modules are imported only when their
subcommand runs, so ``youbotsim validate`` does not pay for importing MuJoCo.

Any :class:`~youbotsim.errors.YoubotsimError` (and any bad flag) ends the process with one line
on stderr and exit code 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from typing import NoReturn, Sequence

from youbotsim.errors import YoubotsimError

#: subcommand -> (module under youbotsim.cli, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("demo", "run the main demonstration job"),
    "validate": ("validate", "check a blueprint file"),
    "generate": ("generate", "generate a blueprint (log cabins, cube walls, pyramids, stairs, sites)"),
    "figure2": ("figure2", "reproduce the paper's Fig. 2 airplane simulation (no physics)"),
    "render": ("render", "render a headless still of a team scene"),
    "view": ("view", "open MuJoCo's interactive viewer on a team scene"),
    "handoff": ("handoff", "run one robot-to-robot handoff on the physics"),
    "run": ("run", "run one assembly trial on the physics"),
    "reproduce": ("reproduce", "reproduce the paper's tables and figures"),
    "sweep": ("sweep", "parameter sweeps the paper could not do"),
}


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:  # noqa: D401 - argparse API
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _available() -> dict[str, tuple[str, str]]:
    found = {}
    for name, (module, help_) in COMMANDS.items():
        if importlib.util.find_spec(f"youbotsim.cli.{module}") is not None:
            found[name] = (module, help_)
    return found


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every installed subcommand."""
    parser = _Parser(prog="youbotsim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, (module, help_) in _available().items():
        p = sub.add_parser(name, help=help_, description=help_)
        mod = importlib.import_module(f"youbotsim.cli.{module}")
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``youbotsim`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._module.run(args) or 0)
    except YoubotsimError as exc:
        sys.stderr.write(f"youbotsim {args.command}: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("youbotsim: interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
