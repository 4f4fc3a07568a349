"""Videos of simulations: frames at a fixed simulated frame rate, the simulated time on screen.

:class:`VideoRecorder` is called after every control period (``recorder(world)``); frame ``k``
shows the world at the first call at or after ``k / fps`` simulated seconds (when a control
period spans several frame instants the frame is repeated), so the video plays at ``speed``
times real speed whatever the control period. Frames come from
:class:`youbotsim.viz.render.SceneRenderer` (``mujoco.Renderer`` on EGL) and are written by
imageio-ffmpeg (H.264); the simulated time is drawn into the top-left corner with Pillow.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import time  # noqa: E402
from functools import cache  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from youbotsim.errors import ConfigError  # noqa: E402

#: slack of the frame-instant comparison [s]
_EPS = 1e-9


@cache
def _font(size: int) -> Any:
    """Pillow's default font at ``size`` [px] (its small bitmap font without FreeType)."""
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError, ImportError):  # Pillow < 10.1 or no FreeType
        return ImageFont.load_default()


def stamp_text(image: NDArray[np.uint8], text: str, size: int | None = None, margin: int = 10) -> None:
    """Draw ``text`` in white on a darkened box in the top-left corner of an RGB ``image``,
    in place.

    Args:
        size: font size [px] (default: 1/20 of the image height, at least 12).
        margin: distance of the box from the image's edges [px].
    """
    from PIL import Image, ImageDraw

    size = size or max(12, image.shape[0] // 20)
    font = _font(size)
    pad = max(2, size // 4)
    x, y = margin + pad, margin + pad
    left, top, right, bottom = font.getbbox(text)
    y0, y1 = max(0, y + top - pad), min(image.shape[0], y + bottom + pad)
    x0, x1 = max(0, x + left - pad), min(image.shape[1], x + right + pad)
    image[y0:y1, x0:x1] = (image[y0:y1, x0:x1] * 0.3).astype(np.uint8)
    pil = Image.fromarray(image)
    ImageDraw.Draw(pil).text((x, y), text, fill=(255, 255, 255), font=font)
    image[...] = np.asarray(pil)


class VideoRecorder:
    """Record a world to an MP4 at a fixed simulated frame rate.

    Args:
        model: the compiled model (its offscreen buffer must fit the frame size).
        path: output ``.mp4`` file.
        fps: frames per simulated second.
        width, height: frame size [px].
        speed: playback speed relative to simulated time (the file plays ``fps * speed``
            frames per second).
        shadows: draw shadows (about 5x the CPU render cost).
        camera: a camera name (default the team scene's ``overview``) or a free camera
            (:func:`youbotsim.viz.render.overhead_camera`).
        multisamples: anti-aliasing samples (0 roughly halves the CPU cost of a frame);
            ``None``: the model's.
    """

    def __init__(
        self,
        model: Any,
        path: str | os.PathLike[str],
        fps: float = 20.0,
        width: int = 640,
        height: int = 480,
        *,
        speed: float = 1.0,
        shadows: bool = False,
        camera: Any = None,
        multisamples: int | None = None,
    ) -> None:
        import imageio.v2 as imageio

        from youbotsim import constants as C
        from youbotsim.viz.render import SceneRenderer

        if not str(path).lower().endswith(".mp4"):
            raise ConfigError("--video", None, f"must name a .mp4 file, got {str(path)!r}")
        for key, value in (("fps", fps), ("speed", speed)):
            if not value > 0:
                raise ConfigError("VideoRecorder", key, f"must be > 0, got {value!r}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = float(fps)
        self._renderer = SceneRenderer(model, width, height, shadows=shadows,
                                       camera=C.OVERVIEW_CAMERA if camera is None else camera,
                                       multisamples=multisamples)
        self._writer = imageio.get_writer(str(self.path), fps=self.fps * speed, codec="libx264",
                                          macro_block_size=8, quality=7, ffmpeg_log_level="error")
        self._k = 0
        self.frames = 0
        #: wall time spent rendering and encoding [s]
        self.render_seconds = 0.0

    def __call__(self, world: Any) -> None:
        """Write the frames due by the world's current simulated time (``world.t``,
        ``world.data``)."""
        t = float(world.t)
        due = 0
        while (self._k + due) / self.fps <= t + _EPS:
            due += 1
        if not due:
            return
        t0 = time.perf_counter()
        img = self._renderer.render(world.data)
        stamp_text(img, f"t = {t:.1f} s")
        for _ in range(due):
            self._writer.append_data(img)
        self.render_seconds += time.perf_counter() - t0
        self._k += due
        self.frames += due

    @property
    def seconds_per_frame(self) -> float:
        """Mean wall time per frame (render + stamp + encode) [s]."""
        return self.render_seconds / self.frames if self.frames else float("nan")

    def close(self) -> None:
        self._writer.close()
        self._renderer.close()

    def __enter__(self) -> "VideoRecorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
