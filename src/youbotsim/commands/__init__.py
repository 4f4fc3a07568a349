"""CLI subcommands: each module provides ``add_arguments(parser)`` and ``run(args) -> int``.

Command modules must import heavy dependencies (mujoco, mink) inside ``run``, not at module
level, so that building the parser stays cheap.
"""
