"""MuJoCo solver options of the team scene, checked where they are made and applied to a spec.

The defaults are the ones chosen and measured in ``models/parts/README.md``; the one-robot scene
``models/youbot/scene.xml`` carries the same values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from youbotsim.errors import ConfigError

_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}


def finite_number(source: str, key: str, value: object) -> float:
    """``value`` as a finite float, or :class:`ConfigError` naming ``source`` and ``key``."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(source, key, f"must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(source, key, f"must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class PhysicsOptions:
    """MuJoCo solver options of the team scene (chosen and measured in ``models/parts/README.md``).

    Attributes:
        timestep: physics timestep [s].
        cone: friction cone, ``"elliptic"`` or ``"pyramidal"``.
        impratio: ratio of frictional to normal constraint impedance (> 1 needs elliptic cones).
        noslip_iterations: iterations of the noslip post-solver (0 = off).
        iterations: main solver iterations.
        ls_iterations: line-search iterations.
        integrator: ``"implicitfast"``, ``"implicit"``, ``"euler"`` or ``"rk4"``.
        solref_timeconst: contact solref time constant of the parts' geoms [s] (>= 2 timestep).
        sleep: enable island sleeping (``mjENBL_SLEEP``).
        sleep_tolerance: velocity under which a tree may fall asleep [m/s, rad/s].
        robot_sleep: with ``sleep``, a robot whose controls have not changed for
            ``robot_sleep_after`` seconds may fall asleep (MuJoCo keeps actuated trees awake by
            default); :class:`~youbotsim.physics.world.World` wakes it when they change.
            Code that steps the team scene's ``MjData`` without a ``World`` must wake robots
            itself (a nonzero ``qfrc_applied`` on the robot) or turn this off.
        robot_sleep_after: quiet time [s] before a robot may fall asleep (> 0).
    """

    timestep: float = 0.004
    cone: str = "elliptic"
    impratio: float = 30.0
    noslip_iterations: int = 0
    iterations: int = 100
    ls_iterations: int = 50
    integrator: str = "implicitfast"
    solref_timeconst: float = 0.01
    sleep: bool = True
    sleep_tolerance: float = 1e-3
    robot_sleep: bool = True
    robot_sleep_after: float = 0.2

    def __post_init__(self) -> None:
        src = "PhysicsOptions"
        ts = finite_number(src, "timestep", self.timestep)
        if not 0.0 < ts <= 0.01:
            raise ConfigError(src, "timestep", f"must be in (0, 0.01] s, got {self.timestep!r}")
        if self.cone not in _CONES:
            raise ConfigError(src, "cone", f"must be one of {sorted(_CONES)}, got {self.cone!r}")
        imp = finite_number(src, "impratio", self.impratio)
        if imp < 1.0:
            raise ConfigError(src, "impratio", f"must be >= 1, got {self.impratio!r}")
        if imp > 1.0 and self.cone != "elliptic":
            raise ConfigError(src, "impratio", "an impratio above 1 needs cone='elliptic'")
        for key in ("noslip_iterations", "iterations", "ls_iterations"):
            v = getattr(self, key)
            least = 0 if key == "noslip_iterations" else 1
            if not isinstance(v, int) or isinstance(v, bool) or v < least:
                raise ConfigError(src, key, f"must be an integer >= {least}, got {v!r}")
        if self.integrator not in _INTEGRATORS:
            raise ConfigError(
                src, "integrator", f"must be one of {sorted(_INTEGRATORS)}, got {self.integrator!r}"
            )
        tc = finite_number(src, "solref_timeconst", self.solref_timeconst)
        if tc < 2.0 * ts:
            raise ConfigError(
                src, "solref_timeconst", f"must be >= 2 x timestep = {2 * ts:g} s, got {tc!r}"
            )
        if not isinstance(self.sleep, bool):
            raise ConfigError(src, "sleep", f"must be a bool, got {self.sleep!r}")
        if finite_number(src, "sleep_tolerance", self.sleep_tolerance) <= 0.0:
            raise ConfigError(src, "sleep_tolerance", f"must be > 0, got {self.sleep_tolerance!r}")
        if not isinstance(self.robot_sleep, bool):
            raise ConfigError(src, "robot_sleep", f"must be a bool, got {self.robot_sleep!r}")
        if finite_number(src, "robot_sleep_after", self.robot_sleep_after) <= 0.0:
            raise ConfigError(src, "robot_sleep_after", f"must be > 0, got {self.robot_sleep_after!r}")

    def apply(self, spec: mujoco.MjSpec) -> None:
        """Set these options on ``spec.option`` (``solref_timeconst`` goes on the parts' geoms
        when the scene attaches them, not here)."""
        opt = spec.option
        opt.timestep = self.timestep
        opt.cone = _CONES[self.cone]
        opt.impratio = self.impratio
        opt.noslip_iterations = self.noslip_iterations
        opt.iterations = self.iterations
        opt.ls_iterations = self.ls_iterations
        opt.integrator = _INTEGRATORS[self.integrator]
        opt.sleep_tolerance = self.sleep_tolerance
        if self.sleep:
            opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
