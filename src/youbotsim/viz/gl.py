"""The GL backend MuJoCo renders with (``MUJOCO_GL``), checked before anything uses it.

MuJoCo reads ``MUJOCO_GL`` when it is first imported and refuses a value it does not know
with a ``RuntimeError`` from ``import mujoco`` itself, so the command line checks the value
before any command imports MuJoCo (:func:`check_mujoco_gl`); a command that will render checks
that the backend can work here before its trial runs (:func:`check_gl_backend`). Nothing here
imports MuJoCo.
"""

from __future__ import annotations

import os
import platform

from youbotsim.errors import ConfigError

#: values of MUJOCO_GL that switch MuJoCo's rendering off (MuJoCo's own list)
GL_OFF = ("disable", "disabled", "off", "false", "0")
#: values that pick MuJoCo's default windowed backend (GLFW), which needs a display
GL_WINDOWED = ("enable", "enabled", "on", "true", "1", "", "glfw", "glx")
#: the headless backends on Linux
GL_HEADLESS = ("egl", "osmesa")
_HINT = "headless rendering uses MUJOCO_GL=egl (unset it, or set it to egl)"


def _value() -> str:
    return os.environ.get("MUJOCO_GL", "egl")


def check_mujoco_gl() -> None:
    """Refuse a ``MUJOCO_GL`` that ``import mujoco`` would refuse (any command imports it).

    Raises:
        ConfigError: naming ``MUJOCO_GL`` and the values it takes.
    """
    gl = _value()
    known = GL_OFF + GL_WINDOWED + (GL_HEADLESS if platform.system() == "Linux" else ())
    if gl.lower().strip() not in known:
        raise ConfigError("MUJOCO_GL", gl, f"is not a value MuJoCo takes (egl, osmesa, glfw, glx, or off); {_HINT}")


def check_gl_backend() -> None:
    """Refuse, before anything runs, a ``MUJOCO_GL`` that cannot render here: one MuJoCo does
    not know, rendering switched off, a windowed backend without a display, or ``osmesa``
    without its library (a trial with ``--video`` would otherwise run to its end and fail when
    its video starts).

    Raises:
        ConfigError: naming ``MUJOCO_GL``.
    """
    import ctypes.util

    check_mujoco_gl()
    gl = _value()
    v = gl.lower().strip()
    if v in GL_OFF:
        raise ConfigError("MUJOCO_GL", gl, f"switches rendering off; {_HINT}")
    if v in GL_WINDOWED and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError("MUJOCO_GL", gl, f"needs a display, and DISPLAY is not set; {_HINT}")
    if v == "osmesa" and ctypes.util.find_library("OSMesa") is None:
        raise ConfigError("MUJOCO_GL", gl, f"needs the OSMesa library, which is not installed; {_HINT}")


__all__ = ["GL_HEADLESS", "GL_OFF", "GL_WINDOWED", "check_gl_backend", "check_mujoco_gl"]
