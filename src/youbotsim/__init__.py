"""youbotsim: a MuJoCo simulation of the decentralized KUKA youBot assembly team of
Schoen & Rus, "Decentralized Robotic Assembly with Physical Ordering and Timing Constraints".

The Python entry point (:mod:`youbotsim.api`)::

    import youbotsim as ys
    record = ys.make("square", assembly=1, delivery=1, seed=0).run()

The package is layered, bottom up: ``blueprint`` (YAML blueprints, validation), ``scheduling``
(G_p / G_r, eq. (2), partitioning, Algorithms 2 and 3, supply events), ``team`` (the per-robot
agents), ``sim`` (the discrete-event simulator without physics), ``physics`` (scene, world,
localization, network), ``motion``, ``skills``, ``executor``, ``trial``, ``experiments``,
``viz`` and ``cli``; models and blueprints are found through :mod:`youbotsim.assets`.

Importing the package is cheap: the API names below load their modules on first use.
"""

import importlib as _importlib
import os as _os
from typing import Any as _Any

# Headless rendering goes through EGL (Mesa). MuJoCo picks its GL backend when it is first
# imported, so this must happen before any module of ours imports mujoco.
_os.environ.setdefault("MUJOCO_GL", "egl")

from youbotsim.errors import BlueprintError, ConfigError, PhysicsError, YoubotsimError  # noqa: E402

#: public name -> module that defines it (imported on first access)
_LAZY = {
    "make": "youbotsim.api",
    "load_blueprint": "youbotsim.api",
    "Trial": "youbotsim.trial.loop",
    "TrialConfig": "youbotsim.trial.config",
    "TrialRecord": "youbotsim.trial.record",
    "SupplyEvent": "youbotsim.scheduling.supply",
    "Failure": "youbotsim.trial.schedule",
    "register_priority": "youbotsim.scheduling.ordering",
    "GraphView": "youbotsim.scheduling.ordering",
}

__all__ = ["BlueprintError", "ConfigError", "PhysicsError", "YoubotsimError", "__version__", *_LAZY]
__version__ = "0.1.0"


def __getattr__(name: str) -> _Any:
    if name in _LAZY:
        value = getattr(_importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'youbotsim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
