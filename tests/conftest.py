"""Shared fixtures: paths that do not depend on the working directory, and the hypothesis
profiles (``ci`` is derandomized and is loaded when the ``CI`` environment variable is set)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from youbotsim import assets

#: the repository checkout the tests run from
REPO = Path(__file__).resolve().parents[1]

settings.register_profile("ci", derandomize=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


def blueprint_file(name: str) -> Path:
    """A shipped blueprint by name (``"tower"``), as the package finds it."""
    return assets.blueprint_path(name)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository checkout (for files that are not package assets: experiments/, README.md)."""
    return REPO


def experiment_script(name: str):  # noqa: ANN201 - a module
    """The script ``experiments/NAME.py`` imported as a module (registered as ``NAME``)."""
    import importlib.util
    import sys

    path = REPO / "experiments" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(name, mod)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def blueprints_dir() -> Path:
    """The folder of the shipped blueprints."""
    return assets.blueprints_dir()


@pytest.fixture(scope="session")
def models_dir() -> Path:
    """The folder of the MJCF models."""
    return assets.models_dir()


@pytest.fixture(autouse=True)
def _not_in_the_checkout(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test runs in its own empty folder, so none can depend on the working directory."""
    monkeypatch.chdir(tmp_path)
