"""Headless rendering of team scenes (stills and frames for videos).

Importing this module sets ``MUJOCO_GL=egl`` when it is unset, before MuJoCo is imported, so
:class:`mujoco.Renderer` works without a display (Mesa llvmpipe on this kind of machine).
If MuJoCo was already imported with another backend, the variable no longer matters; import
this module first in programs that render.

Shadows are off by default: on the CPU renderer a 640 x 480 frame costs about 53 ms with
shadows and 10 ms without (``reference/toolchain-notes.md``), and the scene reads well without
them. Pass ``shadows=True`` for a still where they are worth the time (the team scene's light
shines straight down because a slanted directional light speckles the floor with shadow acne on
the CPU renderer). The team scene's offscreen buffer is 1920 x 1080
(``<visual><global offwidth offheight>``): frames up to that size.
"""

from __future__ import annotations

import os
import sys

#: MuJoCo picks its GL backend when it is first imported: too late to choose one after that
_BACKEND_CHOSEN_ELSEWHERE = "mujoco" in sys.modules and "MUJOCO_GL" not in os.environ
os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from youbotsim import constants as C  # noqa: E402
from youbotsim.errors import ConfigError  # noqa: E402

#: geom groups drawn: 0 floor, 1 scene markings, 2 visual geoms (3 collision geoms hidden)
VISIBLE_GEOM_GROUPS = (0, 1, 2)


class SceneRenderer:
    """An offscreen renderer for one model.

    Args:
        model: the compiled model (its offscreen buffer must be at least ``width x height``).
        width: image width [px].
        height: image height [px].
        shadows: draw shadows (about 5x slower on the CPU).
        camera: camera name, default the team scene's ``overview``.
        multisamples: anti-aliasing samples of the offscreen buffer (sets
            ``model.vis.quality.offsamples``; the team scene's default is 4). 0 roughly halves
            the cost of a frame on the CPU renderer: use it for videos.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int = 1280,
        height: int = 720,
        *,
        shadows: bool = False,
        camera: str = C.OVERVIEW_CAMERA,
        multisamples: int | None = None,
    ) -> None:
        if width <= 0 or height <= 0:
            raise ConfigError("render", "size", f"must be positive, got {width} x {height}")
        maxw, maxh = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
        if width > maxw or height > maxh:
            raise ConfigError(
                "render", "size", f"{width} x {height} exceeds the model's offscreen buffer {maxw} x {maxh}"
            )
        if _BACKEND_CHOSEN_ELSEWHERE and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise ConfigError(
                "render",
                "MUJOCO_GL",
                "mujoco was imported before youbotsim.viz.render with MUJOCO_GL unset and there is no "
                "display; set MUJOCO_GL=egl or import youbotsim.viz.render first",
            )
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise ConfigError("render", "camera", f"the model has no camera {camera!r}")
        if multisamples is not None:
            if multisamples < 0:
                raise ConfigError("render", "multisamples", f"must be >= 0, got {multisamples}")
            model.vis.quality.offsamples = multisamples
        self.model = model
        self.camera = camera
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._option = mujoco.MjvOption()
        mujoco.mjv_defaultOption(self._option)
        for g in range(len(self._option.geomgroup)):
            self._option.geomgroup[g] = 1 if g in VISIBLE_GEOM_GROUPS else 0
        self._option.sitegroup[:] = 0
        self._shadows = shadows

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The current frame of ``data`` as an (height, width, 3) uint8 RGB array."""
        r = self._renderer
        r.update_scene(data, camera=self.camera, scene_option=self._option)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self._shadows
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        return r.render().copy()

    def close(self) -> None:
        """Free the GL context."""
        self._renderer.close()

    def __enter__(self) -> "SceneRenderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def render_still(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    width: int = 1280,
    height: int = 720,
    *,
    shadows: bool = False,
    camera: str = C.OVERVIEW_CAMERA,
) -> np.ndarray:
    """One RGB frame [uint8, height x width x 3] of ``data`` seen from ``camera``."""
    with SceneRenderer(model, width, height, shadows=shadows, camera=camera) as r:
        return r.render(data)


def save_png(image: np.ndarray, path: str | os.PathLike[str]) -> Path:
    """Write an RGB image as PNG, creating the folder; return the path."""
    import imageio.v2 as imageio

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(out, image)
    return out
