"""The package as shipped: every package listed for the wheel, the assets inside it, and a
plain (non-editable) install that runs from any folder."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from conftest import REPO


def _listed_packages() -> set[str]:
    return set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])


def test_every_python_package_is_listed_for_the_wheel():
    src = REPO / "src"
    found = {".".join(p.parent.relative_to(src).parts) for p in (src / "youbotsim").rglob("__init__.py")}
    listed = {p for p in _listed_packages() if not p.startswith("youbotsim._assets.")}
    assert found == listed


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                    str(REPO), "-w", str(out)], check=True, capture_output=True)
    (whl,) = out.glob("youbotsim-*.whl")
    return whl


def test_the_wheel_ships_the_models_and_the_blueprints(wheel: Path):
    names = set(zipfile.ZipFile(wheel).namelist())
    for rel in ("models/youbot/youbot.xml", "models/youbot/scene.xml", "models/parts/beam.xml",
                "models/parts/cube_red.xml", "blueprints/square.yaml", "blueprints/tower.yaml",
                "blueprints/stairs.yaml", "blueprints/airplane.yaml"):
        assert f"youbotsim/_assets/{rel}" in names, rel
    assert "youbotsim/py.typed" in names


def test_a_plain_install_runs_a_shipped_blueprint_from_any_folder(wheel: Path, tmp_path: Path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(wheel)],
                   check=True, capture_output=True)
    env = dict(os.environ, PYTHONPATH=str(target))
    work = tmp_path / "elsewhere"
    work.mkdir()
    probe = subprocess.run([sys.executable, "-c", "import youbotsim, youbotsim.assets as a; "
                            "print(youbotsim.__file__); print(a.models_dir())"],
                           cwd=work, env=env, capture_output=True, text=True, check=True)
    assert all(line.startswith(str(target)) for line in probe.stdout.split()), probe.stdout
    done = subprocess.run([sys.executable, "-m", "youbotsim", "validate", "square"], cwd=work, env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
