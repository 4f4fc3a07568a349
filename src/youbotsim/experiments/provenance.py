"""The code version a record was made with (its ``provenance``): the git commit, whether the
working tree differs from it, and the MuJoCo version."""

from __future__ import annotations

import subprocess
from typing import Any

from youbotsim.experiments.paths import REPO


def code_version() -> dict[str, Any]:
    """The git commit of :data:`~youbotsim.experiments.paths.REPO` and whether the working tree
    differs from it, and the MuJoCo version (records carry it as ``provenance``: they are keyed
    by spec, not by code)."""

    def git(*args: str) -> str | None:
        try:
            r = subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=10)
        except (OSError, subprocess.SubprocessError):
            return None
        return r.stdout.strip() if r.returncode == 0 else None

    commit = git("rev-parse", "--short", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no", "--", "src", "models", "blueprints")
    return {"commit": commit, "modified": None if status is None else bool(status), "mujoco": mujoco_version()}


def mujoco_version() -> str | None:
    """``mujoco.__version__`` (the physics a record was made with: another MuJoCo version can
    move a trial's numbers), or ``None`` without MuJoCo."""
    try:
        import mujoco
    except ImportError:
        return None
    return str(mujoco.__version__)


__all__ = ["code_version", "mujoco_version"]
