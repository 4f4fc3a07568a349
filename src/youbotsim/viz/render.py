"""Headless rendering of team scenes (stills and frames for videos).

Importing this module sets ``MUJOCO_GL=egl`` when it is unset, before MuJoCo is imported, so
:class:`mujoco.Renderer` works without a display (Mesa llvmpipe on a machine without a GPU).
If MuJoCo was already imported with another backend, the variable no longer matters; import
this module first in programs that render.

Shadows are off by default: on the CPU renderer they cost about five times a frame without
them, and the scene reads well without them. Pass ``shadows=True`` for a still where they are
worth the time (the team scene's light shines straight down because a slanted directional
light speckles the floor with shadow acne on the CPU renderer). The team scene's offscreen
buffer is 1920 x 1080 (``<visual><global offwidth offheight>``): frames up to that size.
"""

from __future__ import annotations

import os
import sys

#: MuJoCo picks its GL backend when it is first imported: too late to choose one after that
_BACKEND_CHOSEN_ELSEWHERE = "mujoco" in sys.modules and "MUJOCO_GL" not in os.environ
os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from youbotsim import constants as C  # noqa: E402
from youbotsim.errors import ConfigError  # noqa: E402
from youbotsim.viz.gl import check_gl_backend  # noqa: E402

#: geom groups drawn: 0 floor, 1 scene markings, 2 visual geoms (3 collision geoms hidden)
VISIBLE_GEOM_GROUPS = (0, 1, 2)
#: whether this process has opened a GL context (a process that has must not fork renderers)
gl_opened = False


class SceneRenderer:
    """An offscreen renderer for one model.

    Args:
        model: the compiled model (its offscreen buffer must be at least ``width x height``).
        width: image width [px].
        height: image height [px].
        shadows: draw shadows (about 5x slower on the CPU).
        camera: a camera name (default the team scene's ``overview``) or a free camera
            (:func:`overhead_camera`).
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
        camera: str | mujoco.MjvCamera = C.OVERVIEW_CAMERA,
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
        if isinstance(camera, str) and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ConfigError("render", "camera", f"the model has no camera {camera!r}")
        if multisamples is not None:
            if multisamples < 0:
                raise ConfigError("render", "multisamples", f"must be >= 0, got {multisamples}")
            model.vis.quality.offsamples = multisamples
        self.model = model
        self.camera = camera
        check_gl_backend()
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # noqa: BLE001 - whatever the GL library raises: one line
            raise ConfigError("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"),
                              f"no OpenGL context could be made ({type(exc).__name__}: {str(exc)[:200]}); "
                              "headless rendering uses MUJOCO_GL=egl with Mesa") from None
        global gl_opened
        gl_opened = True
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

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (u right, v down) [px] of world ``points`` (N x 3) [m] in the
        last frame rendered, and whether each is in front of the camera."""
        r = self._renderer
        cam = mujoco.mjv_averageCamera(r.scene.camera[0], r.scene.camera[1])
        pos, fwd, up = (np.asarray(v, dtype=float) for v in (cam.pos, cam.forward, cam.up))
        right = np.cross(fwd, up)
        rel = np.asarray(points, dtype=float).reshape(-1, 3) - pos
        z = rel @ fwd
        front = z > 1e-6
        zs = np.where(front, z, 1.0)
        x, y = (rel @ right) * cam.frustum_near / zs, (rel @ up) * cam.frustum_near / zs
        half = cam.frustum_width or 0.5 * (cam.frustum_top - cam.frustum_bottom) * r.width / r.height
        u = (x - (cam.frustum_center - half)) / (2.0 * half) * r.width
        v = (cam.frustum_top - y) / (cam.frustum_top - cam.frustum_bottom) * r.height
        return np.stack([u, v], axis=1), front

    def close(self) -> None:
        """Free the GL context."""
        self._renderer.close()

    def __enter__(self) -> "SceneRenderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


#: the overhead camera looks north and this far down [deg]
OVERHEAD_ELEVATION = 58.0


def overhead_camera(
    model: mujoco.MjModel,
    extent: tuple[tuple[float, float], tuple[float, float]],
    width: int,
    height: int,
) -> mujoco.MjvCamera:
    """A free camera looking north and down at the plan-view box ``extent``
    ((x_min, y_min), (x_max, y_max)) [m], framing it in a ``width`` x ``height`` [px] image.

    The scene's ``overview`` camera frames the start poses, the cache and the build area, but
    not the handoff cells and waiting poses of a team layout: a trial's video uses this one.
    """
    (x0, y0), (x1, y1) = extent
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation = 90.0, -OVERHEAD_ELEVATION
    half_w, half_d = 0.5 * (x1 - x0), 0.5 * (y1 - y0)
    tan_v = math.tan(0.5 * math.radians(float(model.vis.global_.fovy)))
    need = max(half_w / (tan_v * width / height),
               half_d * math.sin(math.radians(OVERHEAD_ELEVATION)) / tan_v + half_d * 0.3)
    cam.distance = 0.95 * need + 0.2
    cam.lookat[:] = (0.5 * (x0 + x1), 0.5 * (y0 + y1) - 0.1 * half_d, 0.0)
    return cam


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
