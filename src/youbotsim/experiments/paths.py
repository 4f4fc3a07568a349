"""Where the experiments live: the repository root and paths relative to it."""

from __future__ import annotations

import os
from pathlib import Path

from youbotsim import assets

#: the repository root (blueprints and experiments live under it)
REPO = assets.blueprints_dir().parent
#: the folder of the experiment configs
EXPERIMENTS_DIR = REPO / "experiments"


def repo_relative(path: str | os.PathLike[str]) -> str:
    """``path`` relative to the repository when it is inside it (records stay portable)."""
    p = Path(path).resolve()
    try:
        return p.relative_to(REPO).as_posix()
    except ValueError:
        return str(p)


def resolve_path(path: str) -> Path:
    """A path from a spec or config: relative ones are relative to :data:`REPO`."""
    p = Path(path)
    return p if p.is_absolute() else REPO / p


__all__ = ["EXPERIMENTS_DIR", "REPO", "repo_relative", "resolve_path"]
