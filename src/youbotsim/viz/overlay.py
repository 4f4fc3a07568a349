"""Text over a replayed frame, drawn with Pillow: who is who and doing what, the clock, the
parts placed, the events as they happen.

- a header (top left): blueprint, seed, simulated time, parts placed n / N;
- a label at each robot (projected above its base): name, role, current activity;
- the events of the last :data:`EVENT_WINDOW_S` simulated seconds (bottom left): handoffs
  (ok, or FAILED and why), placements with their error in mm, failed activities, robots that
  stopped, and at the end the trial's outcome.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from youbotsim.viz.video import _font

#: events stay on screen this long [s of simulated time]
EVENT_WINDOW_S = 20.0
#: at most this many event lines
EVENT_LINES = 6
#: label colours by role, and of events by kind (RGB)
ROLE_COLOURS = {"assembly": (255, 196, 64), "delivery": (110, 200, 255)}
EVENT_COLOURS = {"handoff_ok": (120, 235, 120), "placed": (120, 235, 120), "handoff_failed": (255, 110, 110),
                 "activity_failed": (255, 160, 90), "stopped": (255, 110, 110), "end": (255, 255, 255)}
_BOX = (0, 0, 0, 150)


def _text_box(draw: Any, xy: tuple[float, float], lines: Sequence[tuple[str, tuple[int, int, int]]], font: Any,
              size: tuple[int, int], anchor_bottom: bool = False, centre: bool = False) -> None:
    """Lines of coloured text on a translucent box at ``xy`` (top-left; or bottom-centre of
    the box with ``anchor_bottom`` and ``centre``), kept inside the image ``size``."""
    pad = max(2, int(font.size) // 4) if hasattr(font, "size") else 3
    boxes = [draw.textbbox((0, 0), text, font=font) for text, _ in lines]
    line_h = max(b[3] for b in boxes) + pad // 2
    w = max(b[2] for b in boxes) + 2 * pad
    h = line_h * len(lines) + pad
    x, y = xy
    if centre:
        x -= w / 2
    if anchor_bottom:
        y -= h
    x = min(max(0, x), size[0] - w)
    y = min(max(0, y), size[1] - h)
    draw.rectangle([x, y, x + w, y + h], fill=_BOX)
    for k, (text, colour) in enumerate(lines):
        draw.text((x + pad, y + pad // 2 + k * line_h), text, fill=colour + (255,), font=font)


def draw_overlay(image: np.ndarray, *, header: str, labels: Sequence[tuple[float, float, str, str, str]],
                 events: Sequence[tuple[float, str, str]], now: float) -> np.ndarray:
    """Draw the overlay onto an RGB ``image`` (returns a new array).

    Args:
        header: the top-left line.
        labels: (u, v, name + role, activity, role) per robot in view, at pixel (u, v).
        events: (t, kind, text) of the events to list, oldest first.
        now: the frame's simulated time [s].
    """
    from PIL import Image, ImageDraw

    h, w = image.shape[:2]
    base = Image.fromarray(image).convert("RGBA")
    layer = Image.new("RGBA", base.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    big, small = _font(max(12, h // 28)), _font(max(10, h // 48))
    _text_box(draw, (8, 8), [(header, (255, 255, 255))], big, (w, h))
    for u, v, who, what, role in labels:
        colour = ROLE_COLOURS.get(role, (230, 230, 230))
        _text_box(draw, (u, v), [(who, colour), (what, (240, 240, 240))], small, (w, h),
                  anchor_bottom=True, centre=True)
    if events:
        lines = [(f"{t:7.1f} s  {text}", EVENT_COLOURS.get(kind, (255, 255, 255))) for t, kind, text in events]
        _text_box(draw, (8, h - 8), lines, small, (w, h), anchor_bottom=True)
    return np.asarray(Image.alpha_composite(base, layer).convert("RGB"))


def recent_events(log_events: Sequence[tuple[float, str, str, str, str]], now: float,
                  window: float = EVENT_WINDOW_S, most: int = EVENT_LINES) -> list[tuple[float, str, str]]:
    """The events at or before ``now`` within ``window`` seconds (the end stays), oldest first."""
    out = [(t, k, text) for t, k, text, _, _ in log_events if t <= now + 1e-9 and (now - t <= window or k == "end")]
    return out[-most:]
