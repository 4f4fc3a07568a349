"""The ``youbotsim`` command line: a thin layer over the package's Python API.

Each subcommand module (``youbotsim.cli.<name>``) provides ``add_arguments(parser)`` and
``run(args) -> int`` and imports heavy dependencies (mujoco, mink) inside ``run``, so that
building the parser stays cheap.
"""

from youbotsim.cli.main import main

__all__ = ["main"]
