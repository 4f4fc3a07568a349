"""youbotsim: a MuJoCo simulation of the decentralized KUKA youBot assembly team of
Schoen & Rus, "Decentralized Robotic Assembly with Physical Ordering and Timing Constraints".

The package is layered:

- ``youbotsim.blueprint``: YAML blueprints loaded into frozen dataclasses, and validation.
- ``youbotsim.scheduling.ordering``: G_p / G_r, placeability, the score of eq. (2), demanding mass,
  equal-mass partitioning and the part-supply algorithms (Algorithms 2 and 3).
- ``youbotsim.team.agents`` / ``youbotsim.sim.abstract``: per-robot agents and a discrete-event
  simulator without physics (the paper's Section IV simulator).
- ``youbotsim.physics.scene`` and ``models/``: the MJCF youBot, the parts and the team scene.
"""

import os as _os

# Headless rendering goes through EGL (Mesa). MuJoCo picks its GL backend when it is first
# imported, so this must happen before any module of ours imports mujoco.
_os.environ.setdefault("MUJOCO_GL", "egl")

from youbotsim.errors import YoubotsimError  # noqa: E402

__all__ = ["YoubotsimError", "__version__"]
__version__ = "0.1.0"
