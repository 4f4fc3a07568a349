"""Text over a replayed frame, drawn with Pillow: who is who and doing what, the clock, the
parts placed, the events as they happen.

- a header (top left): blueprint, seed, simulated time, parts placed n / N;
- a label at each robot (projected above its base): name, role, current activity;
- the events of the last :data:`EVENT_WINDOW_S` simulated seconds (bottom left): handoffs
  (ok, or FAILED and why), placements with their error in mm, failed activities, robots that
  stopped, and at the end the trial's outcome;
- in a grid of views (``--camera grid``): a title on each robot's tile (name, role, activity)
  instead of a label in the scene, a line between the tiles, and the events in a tile of
  their own when the grid has one to spare.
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


def _measure(draw: Any, lines: Sequence[tuple[str, tuple[int, int, int]]], font: Any) -> tuple[int, int, int, int]:
    """(width, height, line height, padding) of a box holding ``lines`` [px]."""
    pad = max(2, int(getattr(font, "size", 12)) // 4)
    boxes = [draw.textbbox((0, 0), text, font=font) for text, _ in lines]
    line_h = max(b[3] for b in boxes) + pad // 2
    return max(b[2] for b in boxes) + 2 * pad, line_h * len(lines) + pad, line_h, pad


def _draw_box(draw: Any, x: float, y: float, lines: Sequence[tuple[str, tuple[int, int, int]]], font: Any,
              dims: tuple[int, int, int, int]) -> None:
    w, h, line_h, pad = dims
    draw.rectangle([x, y, x + w, y + h], fill=_BOX)
    for k, (text, colour) in enumerate(lines):
        draw.text((x + pad, y + pad // 2 + k * line_h), text, fill=colour + (255,), font=font)


def _text_box(draw: Any, xy: tuple[float, float], lines: Sequence[tuple[str, tuple[int, int, int]]], font: Any,
              size: tuple[int, int], anchor_bottom: bool = False) -> tuple[float, float, float, float]:
    """Lines of coloured text on a translucent box at ``xy`` (its top-left, or its bottom-left
    with ``anchor_bottom``), kept inside the image ``size``; the box drawn (x0, y0, x1, y1)."""
    dims = _measure(draw, lines, font)
    w, h = dims[:2]
    x, y = xy[0], xy[1] - (h if anchor_bottom else 0)
    x, y = min(max(0, x), size[0] - w), min(max(0, y), size[1] - h)
    _draw_box(draw, x, y, lines, font, dims)
    return (x, y, x + w, y + h)


def _overlaps(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _draw_labels(draw: Any, labels: Sequence[tuple[float, float, str, str, str]], font: Any,
                 size: tuple[int, int], keep_clear: Sequence[tuple[float, float, float, float]] = ()) -> None:
    """Each label centred above its anchor; a label that would cover one already drawn, or
    one of the boxes ``keep_clear`` (the header, the event list), moves to the nearest height
    where it covers none: just above or just below one of them (robots side by side at a
    handoff keep both labels readable, and the header stays uncovered). Where no height is
    free it stays above its anchor."""
    placed: list[tuple[float, float, float, float]] = list(keep_clear)
    for u, v, who, what, role in sorted(labels, key=lambda lab: -lab[1]):  # nearest (lowest) first
        lines = [(who, ROLE_COLOURS.get(role, (230, 230, 230))), (what, (240, 240, 240))]
        dims = _measure(draw, lines, font)
        w, h = dims[:2]
        x = min(max(0.0, u - w / 2), size[0] - w)
        y0 = min(max(0.0, v - h), size[1] - h)
        heights = [y0] + [p[1] - h - 2 for p in placed] + [p[3] + 2 for p in placed]
        free = [y for y in heights if 0 <= y <= size[1] - h
                and not any(_overlaps((x, y, x + w, y + h), p) for p in placed)]
        y = min(free, key=lambda c: (abs(c - y0), c)) if free else y0
        placed.append((x, y, x + w, y + h))
        _draw_box(draw, x, y, lines, font, dims)


#: a grid's tile: (x0, y0, x1, y1) [px]
Tile = tuple[int, int, int, int]


def draw_overlay(image: np.ndarray, *, header: str, labels: Sequence[tuple[float, float, str, str, str]],
                 events: Sequence[tuple[float, str, str]], now: float,
                 titles: Sequence[tuple[Tile, str, str, str]] = (), events_tile: Tile | None = None,
                 events_area: Tile | None = None) -> np.ndarray:
    """Draw the overlay onto an RGB ``image`` (returns a new array).

    Args:
        header: the top-left line.
        labels: (u, v, name + role, activity, role) per robot in view, at pixel (u, v).
        events: (t, kind, text) of the events to list, oldest first.
        now: the frame's simulated time [s].
        titles: a grid's robot tiles: (tile, name + role, activity, role), the title drawn in
            the tile's top-left corner, a line around the tile.
        events_tile: a tile of its own for the events (titled, from its top-left corner).
        events_area: otherwise the events go to this area's bottom-left corner (default the
            whole image).
    """
    from PIL import Image, ImageDraw

    h, w = image.shape[:2]
    base = Image.fromarray(image).convert("RGBA")
    layer = Image.new("RGBA", base.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    big, small = _font(max(12, h // 28)), _font(max(10, h // 48))
    boxes = [_text_box(draw, (8, 8), [(header, (255, 255, 255))], big, (w, h))]
    for (x0, y0, x1, y1), who, what, role in titles:
        draw.rectangle([x0, y0, x1 - 1, y1 - 1], outline=(255, 255, 255, 200), width=2)
        _text_box(draw, (x0 + 6, y0 + 6), [(who, ROLE_COLOURS.get(role, (230, 230, 230))), (what, (240, 240, 240))],
                  small, (x1, y1))
    lines = [(f"{t:7.1f} s  {text}", EVENT_COLOURS.get(kind, (255, 255, 255))) for t, kind, text in events]
    if events_tile is not None:
        x0, y0, x1, y1 = events_tile
        draw.rectangle([x0, y0, x1 - 1, y1 - 1], outline=(255, 255, 255, 200), width=2)
        _text_box(draw, (x0 + 6, y0 + 6), [(f"events (the last {EVENT_WINDOW_S:g} s)", (255, 255, 255))] + lines,
                  small, (x1, y1))
    elif lines:
        x0, _, x1, y1 = events_area or (0, 0, w, h)
        boxes.append(_text_box(draw, (x0 + 8, y1 - 8), lines, small, (x1, y1), anchor_bottom=True))
    _draw_labels(draw, labels, small, (w, h), keep_clear=boxes)
    return np.asarray(Image.alpha_composite(base, layer).convert("RGB"))


def recent_events(log_events: Sequence[tuple[float, str, str, str, str]], now: float,
                  window: float = EVENT_WINDOW_S, most: int = EVENT_LINES) -> list[tuple[float, str, str]]:
    """The events at or before ``now`` within ``window`` seconds (the end stays), oldest first."""
    out = [(t, k, text) for t, k, text, _, _ in log_events if t <= now + 1e-9 and (now - t <= window or k == "end")]
    return out[-most:]
