"""Where the package's assets are: the MJCF models and the shipped blueprints, from one place.

The repository keeps them at its top (``models/``, ``blueprints/``); the wheel ships them as
``youbotsim/_assets/models`` and ``youbotsim/_assets/blueprints`` (``pyproject.toml`` maps the
folders). Both are found through :mod:`importlib.resources`, so an
installed package runs from any folder and a checkout runs from its own files.
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from pathlib import Path

from youbotsim.errors import ConfigError



@cache
def _folder(kind: str) -> Path:
    """The folder of ``kind`` (``models`` or ``blueprints``) on the file system."""
    # an installed wheel: a data folder inside the regular package ``youbotsim._assets``
    packaged = Path(str(resources.files("youbotsim._assets"))) / kind
    if packaged.is_dir():
        return packaged
    # a checkout (editable install, or PYTHONPATH=src): the repository's own folder
    checkout = Path(str(resources.files("youbotsim"))).parents[1] / kind
    if checkout.is_dir():
        return checkout
    raise ConfigError("youbotsim installation", kind, "folder is missing")


def models_dir() -> Path:
    """The folder holding ``youbot/`` and ``parts/`` (MJCF)."""
    return _folder("models")


def youbot_xml() -> Path:
    """The youBot model (robot only), ``models/youbot/youbot.xml``."""
    return models_dir() / "youbot" / "youbot.xml"


def youbot_scene_xml() -> Path:
    """The one-robot scene (floor, light, ``home`` keyframe), ``models/youbot/scene.xml``."""
    return models_dir() / "youbot" / "scene.xml"


def parts_dir() -> Path:
    """The folder of the part models (``beam.xml``, ``cube_*.xml``)."""
    return models_dir() / "parts"


def blueprints_dir() -> Path:
    """The folder of the shipped blueprints."""
    return _folder("blueprints")


def shipped_blueprints() -> tuple[str, ...]:
    """Names of the shipped blueprints (``square``, ``tower``, ...), sorted."""
    return tuple(sorted(p.stem for p in blueprints_dir().glob("*.yaml")))


def blueprint_path(name: str) -> Path:
    """The file of a shipped blueprint, by name (``"tower"``) or file name (``"tower.yaml"``)."""
    stem = name[:-5] if name.endswith(".yaml") else name
    path = blueprints_dir() / f"{stem}.yaml"
    if "/" in stem or not path.is_file():
        raise ConfigError(f"blueprint {name!r}", None,
                          f"no shipped blueprint of that name (shipped: {', '.join(shipped_blueprints())})")
    return path


def find_blueprint(name_or_path: str | Path) -> Path:
    """A blueprint file: an existing path as given, else a shipped blueprint by name.

    Raises:
        ConfigError: neither a file nor a shipped name.
    """
    text = str(name_or_path)
    if "\n" in text:  # YAML text, not a path (the OS would say "file name too long")
        raise ConfigError("blueprint", None, "is text with line breaks, not a file path or a shipped name: write it to "
                                             "a .yaml file and pass its path")
    path = Path(name_or_path)
    try:
        if path.is_file():
            return path
    except OSError as exc:  # a name too long for the file system, and the like
        raise ConfigError(text[:80], None, f"is not a usable file path ({exc.strerror or exc})") from None
    if path.suffix in ("", ".yaml") and len(path.parts) == 1:
        try:
            return blueprint_path(path.name)
        except ConfigError:
            pass
    raise ConfigError(str(name_or_path), None,
                      f"no such blueprint file, nor a shipped blueprint (shipped: {', '.join(shipped_blueprints())})")
