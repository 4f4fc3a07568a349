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
import os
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
    "video": ("video", "render a video of a recorded trial from its state log"),
    "export-rerun": ("export_rerun", "export a recorded trial to a Rerun recording (.rrd) from its state log"),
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


#: set (to anything) to see the traceback of an internal error instead of its one line
TRACEBACK_ENV = "YOUBOTSIM_TRACEBACK"


def one_line(text: object, width: int = 2000) -> str:
    """``text`` on one line (whitespace runs as single spaces), cut to ``width`` characters."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= width else flat[: width - 3] + "..."


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``youbotsim`` console script.

    Exit codes: what the command returns (0 success, 1 a failed trial); 2 for bad input
    (a :class:`~youbotsim.errors.YoubotsimError`, a bad flag, a file that cannot be read or
    written), 130 for Ctrl-C; an internal error is one line too, with exit code 1.
    """
    parser = build_parser()
    args = parser.parse_args(argv)  # a bad flag: one line and SystemExit(2)
    prefix = f"youbotsim {args.command}: error: "
    try:
        from youbotsim.viz.gl import check_mujoco_gl

        check_mujoco_gl()  # a value `import mujoco` refuses would fail every command that imports it
        return int(args._module.run(args) or 0)
    except YoubotsimError as exc:
        sys.stderr.write(prefix + one_line(exc) + "\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("youbotsim: interrupted\n")
        return 130
    except BrokenPipeError:  # stdout closed early (| head): nothing left to say
        _silence_stdout()
        return 1
    except OSError as exc:  # the disk, not the program: name the file and the reason
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(prefix + one_line(f"{where}{exc.strerror or exc}") + "\n")
        return 2
    except MemoryError:
        sys.stderr.write(prefix + "out of memory\n")
        return 2
    except Exception as exc:  # noqa: BLE001 - the contract is one line, never a traceback
        if os.environ.get(TRACEBACK_ENV):
            raise
        sys.stderr.write(prefix + one_line(
            f"internal error ({type(exc).__name__}: {exc}); please report it "
            f"({TRACEBACK_ENV}=1 shows the traceback)") + "\n")
        return 1


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
