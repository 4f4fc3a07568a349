"""Videos of simulations: frames at a fixed simulated frame rate, sim time on screen.

:class:`VideoRecorder` is called after every control period (``recorder(world)``); it renders a
frame whenever the simulated clock has passed the next frame instant (``k / fps``), so the video
plays at real speed whatever the control period. Frames come from
:class:`youbotsim.viz.render.SceneRenderer` (``mujoco.Renderer`` on EGL, shadows off by default:
on the CPU a 640 x 480 frame costs about 10 ms without shadows and 53 ms with them, see
``reference/toolchain-notes.md``; :attr:`VideoRecorder.render_seconds` measures ours) and are
written by imageio-ffmpeg (H.264). The simulated time is stamped into the top-left corner
with a small built-in bitmap font (no font files needed).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from youbotsim.errors import ConfigError  # noqa: E402

# 3x5 bitmap digits and a few signs, rows top to bottom
_GLYPHS = {
    "0": ("111", "101", "101", "101", "111"),
    "1": ("010", "110", "010", "010", "111"),
    "2": ("111", "001", "111", "100", "111"),
    "3": ("111", "001", "111", "001", "111"),
    "4": ("101", "101", "111", "001", "001"),
    "5": ("111", "100", "111", "001", "111"),
    "6": ("111", "100", "111", "101", "111"),
    "7": ("111", "001", "001", "001", "001"),
    "8": ("111", "101", "111", "101", "111"),
    "9": ("111", "101", "111", "001", "111"),
    ".": ("000", "000", "000", "000", "010"),
    "s": ("000", "011", "110", "011", "110"),
    "t": ("010", "111", "010", "010", "011"),
    "=": ("000", "111", "000", "111", "000"),
    " ": ("000", "000", "000", "000", "000"),
}


def stamp_text(image: NDArray[np.uint8], text: str, scale: int = 4, margin: int = 10) -> None:
    """Draw ``text`` (digits, '.', 's', 't', '=', ' ') in white on a dark box, top left, in place."""
    w = len(text) * 4 * scale + 2 * scale
    h = 7 * scale
    image[margin:margin + h, margin:margin + w] = (image[margin:margin + h, margin:margin + w] * 0.3).astype(np.uint8)
    x = margin + scale
    for ch in text:
        glyph = _GLYPHS.get(ch, _GLYPHS[" "])
        for r, row in enumerate(glyph):
            for c, bit in enumerate(row):
                if bit == "1":
                    y0 = margin + scale + r * scale
                    x0 = x + c * scale
                    image[y0:y0 + scale, x0:x0 + scale] = 255
        x += 4 * scale


class VideoRecorder:
    """Record a world to an MP4 at a fixed simulated frame rate.

    Args:
        model: the compiled model (its offscreen buffer must fit the frame size).
        path: output ``.mp4`` file.
        fps: frames per simulated second (also the playback rate: real speed).
        width, height: frame size [px].
        shadows: draw shadows (about 5x the CPU render cost).
        camera: camera name (default the team scene's ``overview``).
    """

    def __init__(
        self,
        model: Any,
        path: str | os.PathLike[str],
        fps: float = 20.0,
        width: int = 640,
        height: int = 480,
        *,
        shadows: bool = False,
        camera: str | None = None,
    ) -> None:
        import imageio.v2 as imageio

        from youbotsim import constants as C
        from youbotsim.viz.render import SceneRenderer

        if not str(path).lower().endswith(".mp4"):
            raise ConfigError("--video", None, f"must name a .mp4 file, got {str(path)!r}")
        if not fps > 0:
            raise ConfigError("VideoRecorder", "fps", f"must be > 0, got {fps!r}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = float(fps)
        self._renderer = SceneRenderer(model, width, height, shadows=shadows,
                                       camera=camera or C.OVERVIEW_CAMERA)
        self._writer = imageio.get_writer(str(self.path), fps=self.fps, codec="libx264",
                                          macro_block_size=8, quality=7)
        self._k = 0
        self.frames = 0
        #: wall time spent rendering and encoding [s]
        self.render_seconds = 0.0

    def __call__(self, world: Any) -> None:
        """Render the frames due by the world's current simulated time."""
        t = float(world.t)
        while self._k / self.fps <= t + 1e-9:
            t0 = time.perf_counter()
            img = self._renderer.render(world.data)
            stamp_text(img, f"t={self._k / self.fps:6.1f} s".replace("  ", " "))
            self._writer.append_data(img)
            self.render_seconds += time.perf_counter() - t0
            self._k += 1
            self.frames += 1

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
