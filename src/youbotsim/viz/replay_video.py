"""Videos from a trial's state log: :func:`render_video` (what ``youbotsim video`` and
``youbotsim run --video`` call).

Frame ``k`` shows the logged sample at or before ``t_from + k / fps`` simulated seconds (the
log has 20 samples a second; a higher ``fps`` repeats samples). The file plays ``fps * speed``
frames a second. Every frame is a function of the log alone, so with ``jobs > 1`` contiguous
chunks of frames are rendered in separate processes (each with its own EGL context), encoded
separately with the same settings and joined by ffmpeg's concat demuxer without re-encoding.

Cost knobs (CPU renderer): the frame size (pixels drawn), ``fps`` (frames per simulated
second), ``multisamples`` (anti-aliasing; 0 is the default and about halves a frame's cost),
``shadows`` (about 5x), the camera (``grid`` renders one view per robot more, ``auto`` one inset
more while a handoff or a placement runs) and ``jobs``.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Sequence

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from youbotsim.errors import ConfigError  # noqa: E402
from youbotsim.trial.statelog import StateLog  # noqa: E402

#: slack of the frame-instant arithmetic [s]
_EPS = 1e-9
#: the inset of the ``auto`` camera, as a fraction of the frame's width and height
INSET = 0.42
#: what the inset may hide, weighed: a robot, a part of the structure, a cache slot
INSET_WEIGHTS = (3.0, 1.0, 0.25)
#: longest text on a label or an event line [characters]
TEXT_MAX = 90


@dataclass(frozen=True)
class VideoSpec:
    """What to render.

    Attributes:
        width, height: frame size [px] (even, at most the scene's 1920 x 1080 buffer).
        fps: frames per simulated second.
        speed: playback speed relative to simulated time.
        camera: ``overview``, ``auto``, ``grid`` or ``follow:ROBOT``.
        t_from, t_to: the clip [s of simulated time] (``t_to`` None: the end of the log).
        multisamples: anti-aliasing samples (0: none, the fastest).
        shadows: draw shadows (about 5x slower on the CPU).
        overlay: draw the labels, the clock, the parts count and the events.
    """

    width: int = 1280
    height: int = 720
    fps: float = 5.0
    speed: float = 6.0
    camera: str = "overview"
    t_from: float = 0.0
    t_to: float | None = None
    multisamples: int = 0
    shadows: bool = False
    overlay: bool = True


def check_spec(spec: VideoSpec, log: StateLog) -> VideoSpec:
    """The spec with ``t_to`` resolved against the log; refuses bad values (one line).

    Raises:
        ConfigError: naming the flag.
    """
    from youbotsim.viz.replay import parse_camera

    if spec.width % 2 or spec.height % 2 or not (16 <= spec.width <= 1920 and 16 <= spec.height <= 1080):
        raise ConfigError("--size", f"{spec.width}x{spec.height}", "must be even numbers from 16x16 to 1920x1080")
    if not (spec.fps > 0 and math.isfinite(spec.fps)):
        raise ConfigError("--fps", None, f"must be > 0, got {spec.fps!r}")
    if not (spec.speed > 0 and math.isfinite(spec.speed)):
        raise ConfigError("--speed", None, f"must be > 0, got {spec.speed!r}")
    parse_camera(spec.camera, log.robots)
    t_to = log.duration if spec.t_to is None else min(spec.t_to, log.duration)
    if not 0 <= spec.t_from <= t_to:
        raise ConfigError("--from", None, f"must be within 0 .. {t_to:.2f} s (the clip ends at {t_to:.2f} s), "
                                          f"got {spec.t_from!r}")
    return replace(spec, t_to=t_to)


def frame_times(spec: VideoSpec) -> np.ndarray:
    """Simulated time of every frame [s]."""
    assert spec.t_to is not None
    n = int(math.floor((spec.t_to - spec.t_from) * spec.fps + 1e-6)) + 1
    return spec.t_from + np.arange(n) / spec.fps


#: a part name's trailing "/" (the MJCF attach prefix) before a space or the end
_PREFIX_SLASH = re.compile(r"(?<=\S)/(?=\s|$)")


def _cut(text: str, n: int = TEXT_MAX) -> str:
    """``text`` without the MJCF prefix slash of part names (``beam_00/`` reads ``beam_00``),
    shortened to ``n`` characters."""
    text = _PREFIX_SLASH.sub("", text)
    return text if len(text) <= n else text[: n - 3] + "..."


class FrameMaker:
    """Renders the frames of one spec from one log (one EGL context; one per process).

    Args:
        log: the state log.
        spec: a checked spec (:func:`check_spec`).
    """

    def __init__(self, log: StateLog, spec: VideoSpec) -> None:
        from youbotsim.viz.render import SceneRenderer
        from youbotsim.viz.replay import Replay, fit_camera, parse_camera

        self.log, self.spec = log, spec
        self.replay = rp = Replay(log)
        self.mode, robot = parse_camera(spec.camera, log.robots)
        self.robot = log.robots.index(robot) if robot else None
        W, H = spec.width, spec.height
        self.grid = self._grid_layout() if self.mode == "grid" else None
        tw, th = (self.grid[2], self.grid[3]) if self.grid else (W, H)
        lo, hi = rp.site_box(spec.t_from, spec.t_to or log.duration)
        self.overview = fit_camera(rp.model, lo, hi, tw, th)
        kw = dict(shadows=spec.shadows, multisamples=spec.multisamples)
        self.main = SceneRenderer(rp.model, tw, th, camera=self.overview, **kw)
        self.inset = None
        if self.mode == "auto":
            iw, ih = 2 * int(INSET * W / 2), 2 * int(INSET * H / 2)
            self.inset = SceneRenderer(rp.model, iw, ih, camera=self.overview, **kw)
        meta = log.meta
        self._header0 = f"{meta.get('blueprint', '')}  seed {meta.get('seed', '')}"

    def _grid_layout(self) -> tuple[int, int, int, int]:
        n = 1 + len(self.log.robots)
        cols = math.ceil(math.sqrt(n))
        rows = math.ceil(n / cols)
        return cols, rows, 2 * (self.spec.width // cols // 2), 2 * (self.spec.height // rows // 2)

    def close(self) -> None:
        self.main.close()
        if self.inset is not None:
            self.inset.close()

    def _labels(self, renderer: Any, robots: Sequence[int], i: int, du: int = 0, dv: int = 0
                ) -> list[tuple[float, float, str, str, str]]:
        log, rp = self.log, self.replay
        uv, front = renderer.project(rp.robot_anchors())
        out = []
        w, h = renderer._renderer.width, renderer._renderer.height
        for r in robots:
            u, v = uv[r]
            if front[r] and -50 <= u <= w + 50 and -50 <= v <= h + 50:
                role = log.meta["roles"][r]
                out.append((u + du, v + dv, f"{log.robots[r]} ({role})", _cut(log.activity_at(i, r), 48), role))
        return out

    def frame(self, t: float) -> np.ndarray:
        """The frame at simulated time ``t`` [s] (H x W x 3 uint8)."""
        from youbotsim.viz.overlay import draw_overlay, recent_events

        rp, log = self.replay, self.log
        i = rp.set_time(t)
        everyone = list(range(len(log.robots)))
        grid: dict[str, Any] = {}
        if self.mode == "grid":
            img, labels, grid = self._grid_frame(t, i)
        else:
            self.main.camera = rp.follow_camera(t, [self.robot]) if self.mode == "follow" else self.overview
            img = self.main.render(rp.data)
            labels = self._labels(self.main, everyone, i)
            if self.inset is not None:
                self._draw_inset(img, t, i, labels)
        if not self.spec.overlay:
            return img
        header = (f"{self._header0}   t = {t:6.1f} s   parts placed {int(log.placed[i])} / "
                  f"{log.meta.get('n_parts', '?')}")
        events = [(et, k, _cut(text)) for et, k, text in recent_events(log.events, t)]
        return draw_overlay(img, header=header, labels=labels, events=events, now=t, **grid)

    def _draw_inset(self, img: np.ndarray, t: float, i: int,
                    labels: list[tuple[float, float, str, str, str]]) -> None:
        """The close-up in the corner of the frame that hides the fewest robots and parts
        (the robots it hides lose their labels)."""
        focus = self.replay.one_group(t, self.replay.focus(i))
        if not focus or self.inset is None:
            return
        self.inset.camera = self.replay.follow_camera(t, focus, distance=1.7,
                                                      extra=self.replay.place_targets(i, focus))
        sub = self.inset.render(self.replay.data)
        h, w = sub.shape[:2]
        H, W = img.shape[:2]
        anchors, _ = self.main.project(self.replay.robot_anchors())
        meta = self.log.meta
        structure = np.asarray(meta["structure"], float).reshape(-1, 3)
        cache = np.asarray(meta["cache_slots"], float).reshape(-1, 3)
        pts = np.concatenate([anchors, self.main.project(structure)[0], self.main.project(cache)[0]])
        # what a corner hides: a robot counts most, then a part of the structure, a cache slot least
        weight = np.concatenate([np.full(len(anchors), INSET_WEIGHTS[0]), np.full(len(structure), INSET_WEIGHTS[1]),
                                 np.full(len(cache), INSET_WEIGHTS[2])])
        # bottom right, top right, then the left corners (where the header and the events are)
        corners = [(H - h - 8, W - w - 8, 0.0), (8, W - w - 8, 0.0), (H - h - 8, 8, 0.5), (8, 8, 0.5)]

        def hidden(c: tuple[int, int, float]) -> float:
            y0, x0, text = c
            inside = ((pts[:, 0] > x0 - 3) & (pts[:, 0] < x0 + w + 3) & (pts[:, 1] > y0 - 3) & (pts[:, 1] < y0 + h + 3))
            return text + float(weight[inside].sum())

        y0, x0, _ = min(corners, key=hidden)  # min keeps the first of equals
        img[y0 - 3:y0 + h + 3, x0 - 3:x0 + w + 3] = (255, 255, 255)
        img[y0:y0 + h, x0:x0 + w] = sub
        labels[:] = [lab for lab in labels if not (x0 - 3 < lab[0] < x0 + w + 3 and y0 - 3 < lab[1] < y0 + h + 3)]

    def _grid_frame(self, t: float, i: int
                    ) -> tuple[np.ndarray, list[tuple[float, float, str, str, str]], dict[str, Any]]:
        """The overview in the first tile (labelled as the overview is), then one tile per
        robot titled with its name, role and activity; the events go to the first tile left
        over, or else to the overview's bottom-left corner. Returns the image, the labels and
        :func:`~youbotsim.viz.overlay.draw_overlay`'s grid arguments."""
        assert self.grid is not None
        cols, rows, tw, th = self.grid
        rp, log = self.replay, self.log
        img = np.full((self.spec.height, self.spec.width, 3), 32, np.uint8)
        self.main.camera = self.overview
        img[:th, :tw] = self.main.render(rp.data)
        labels = self._labels(self.main, list(range(len(log.robots))), i)
        titles = []
        for r in range(len(log.robots)):
            k = r + 1
            y0, x0 = (k // cols) * th, (k % cols) * tw
            self.main.camera = rp.follow_camera(t, [r])
            img[y0:y0 + th, x0:x0 + tw] = self.main.render(rp.data)
            role = log.meta["roles"][r]
            titles.append(((x0, y0, x0 + tw, y0 + th), f"{log.robots[r]} ({role})",
                           _cut(log.activity_at(i, r), 48), role))
        spare = 1 + len(log.robots)
        events_tile = None
        if spare < cols * rows:
            y0, x0 = (spare // cols) * th, (spare % cols) * tw
            events_tile = (x0, y0, x0 + tw, y0 + th)
        return img, labels, {"titles": titles, "events_tile": events_tile, "events_area": (0, 0, tw, th)}


def _writer(path: Path, spec: VideoSpec) -> Any:
    import imageio.v2 as imageio

    return imageio.get_writer(str(path), fps=spec.fps * spec.speed, codec="libx264", macro_block_size=2,
                              quality=7, ffmpeg_log_level="error")


def render_frames(log: StateLog, spec: VideoSpec, times: Sequence[float], path: Path,
                  tick: Callable[[int], None] | None = None, maker: FrameMaker | None = None) -> int:
    """Render ``times`` into the MP4 ``path``; returns the frames written (``maker``: reuse
    one, left open)."""
    own = maker is None
    maker = maker or FrameMaker(log, spec)
    writer = _writer(path, spec)
    try:
        for k, t in enumerate(times):
            writer.append_data(maker.frame(float(t)))
            if tick is not None:
                tick(k + 1)
    finally:
        writer.close()
        if own:
            maker.close()
    return len(times)


#: a worker process's frame maker, kept for its next chunk: (log path, spec) -> maker
_WORKER_MAKER: dict[tuple[str, VideoSpec], FrameMaker] = {}


def _worker_init(threads: int) -> None:
    """A worker process starts: give the CPU rasterizer (Mesa llvmpipe) its share of the cores
    (unless ``LP_NUM_THREADS`` is set)."""
    os.environ.setdefault("LP_NUM_THREADS", str(threads))


def _chunk_worker(log_path: str, spec: VideoSpec, times: list[float], out: str) -> int:
    """A worker process: one chunk of frames into its own MP4 (the log, the model and the GL
    context are loaded once per process)."""
    key = (log_path, spec)
    if key not in _WORKER_MAKER:
        _WORKER_MAKER[key] = FrameMaker(StateLog.load(log_path), spec)
    maker = _WORKER_MAKER[key]
    return render_frames(maker.log, spec, times, Path(out), maker=maker)


def _concat(parts: Sequence[Path], out: Path) -> None:
    import imageio_ffmpeg

    listing = out.parent / f".{out.name}.parts.txt"
    listing.write_text("".join(f"file '{p.resolve()}'\n" for p in parts))
    try:
        subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "concat", "-safe", "0",
                        "-i", str(listing), "-c", "copy", str(out)], check=True, capture_output=True)
    except subprocess.CalledProcessError as exc:
        raise ConfigError(str(out), None, f"ffmpeg could not join the chunks: {exc.stderr.decode()[-300:]}") from None
    finally:
        listing.unlink(missing_ok=True)


@dataclass
class VideoResult:
    """What :func:`render_video` did: the file, frames, wall time [s], frames a wall second."""

    path: Path
    frames: int
    wall_s: float

    @property
    def fps_wall(self) -> float:
        return self.frames / self.wall_s if self.wall_s > 0 else float("nan")


def render_video(log: StateLog | str | os.PathLike[str], out: str | os.PathLike[str], spec: VideoSpec = VideoSpec(),
                 jobs: int = 1, progress: bool = False) -> VideoResult:
    """Render a video of a state log (an object, a ``.npz`` or a folder holding ``states.npz``).

    Raises:
        ConfigError: a bad spec or log (one line naming it).
    """
    t0 = time.perf_counter()
    log_obj = log if isinstance(log, StateLog) else StateLog.load(log)
    spec = check_spec(spec, log_obj)
    times = frame_times(spec)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = _bar(len(times), progress)
    try:
        if jobs <= 1 or len(times) < 2 * jobs:
            render_frames(log_obj, spec, times, out, tick=lambda k: bar.update(1) if bar else None)
        else:
            _render_parallel(log, log_obj, spec, times, out, jobs, bar)
    finally:
        if bar is not None:
            bar.close()
    return VideoResult(out, len(times), time.perf_counter() - t0)


def _bar(total: int, progress: bool) -> Any:
    if not progress:
        return None
    from tqdm import tqdm

    from youbotsim.outputs import bar_width

    return tqdm(total=total, desc="video", unit="frame", file=sys.stderr, **bar_width())


def _worker_context() -> Any:
    """How render workers start: forked while this process has opened no GL context (a fork
    does not run the calling script again: ``ys.make(video=...)`` in a script without an
    ``if __name__ == "__main__"`` guard would otherwise run its trial again in every worker
    and fail), spawned after one was opened (a GL context does not survive a fork)."""
    import multiprocessing as mp

    from youbotsim.viz import render

    if not render.gl_opened and "fork" in mp.get_all_start_methods():
        return mp.get_context("fork")
    return mp.get_context("spawn")


def _render_parallel(log: Any, log_obj: StateLog, spec: VideoSpec, times: np.ndarray, out: Path, jobs: int,
                     bar: Any) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    n_chunks = min(len(times) // 10 or 1, 4 * jobs)  # a few chunks a worker: progress and balance
    bounds = np.linspace(0, len(times), n_chunks + 1).astype(int)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
        log_path = str(log) if not isinstance(log, StateLog) else str(log_obj.save(Path(tmp) / "states.npz"))
        parts = [Path(tmp) / f"part{k:04d}.mp4" for k in range(n_chunks)]
        threads = max(1, (os.cpu_count() or 1) // jobs)
        with ProcessPoolExecutor(max_workers=jobs, mp_context=_worker_context(), initializer=_worker_init,
                                 initargs=(threads,)) as pool:
            futures = [pool.submit(_chunk_worker, log_path, spec, times[a:b].tolist(), str(p))
                       for (a, b), p in zip(zip(bounds[:-1], bounds[1:]), parts)]
            for f in as_completed(futures):
                n = f.result()
                if bar is not None:
                    bar.update(n)
        _concat(parts, out)
