"""Plan-view geometry of a site: the parts' footprints (rotated rectangles), distances to
them, and the structures a blueprint holds (clusters of parts whose footprints lie close).

Everything is in the world frame (= the blueprint frame: the team scene puts the blueprint
origin at the world origin), metres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from youbotsim.blueprint import Blueprint


@dataclass(frozen=True)
class Rect:
    """A rotated rectangle in plan view.

    Attributes:
        center: (x, y) [m].
        half: half extents along its own axes (x, y) [m].
        yaw: rotation of its x axis about vertical [rad].
    """

    center: tuple[float, float]
    half: tuple[float, float]
    yaw: float = 0.0

    def corners(self) -> np.ndarray:
        """The four corners (4 x 2) [m], counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.half
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)

    def grown(self, margin: float) -> "Rect":
        """The rectangle with ``margin`` [m] added on every side (square corners)."""
        return Rect(self.center, (self.half[0] + margin, self.half[1] + margin), self.yaw)

    def bounds(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounds (x_min, y_min, x_max, y_max) [m]."""
        k = self.corners()
        return float(k[:, 0].min()), float(k[:, 1].min()), float(k[:, 0].max()), float(k[:, 1].max())


def part_rect(blueprint: Blueprint, part_id: str) -> Rect:
    """The footprint of a part's collision box (exact for upright boxes; a tilted box gets
    the rectangle of its rotated extents' bounds, as the blueprint validator's support check)."""
    part = blueprint.part(part_id)
    size = blueprint.type_of(part_id).size
    R = np.array(part.pose.rotation_matrix())
    x, y = float(part.pose.position[0]), float(part.pose.position[1])
    if abs(abs(R[2, 2]) - 1.0) < 1e-3:  # upright: z stays vertical
        return Rect((x, y), (0.5 * size[0], 0.5 * size[1]), part.pose.yaw)
    ext = np.abs(R[:2, :]) @ (0.5 * np.asarray(size))
    return Rect((x, y), (float(ext[0]), float(ext[1])), 0.0)


def point_rect_distance(p: Sequence[float], r: Rect) -> float:
    """Distance from point ``p`` (x, y) to rectangle ``r`` (0 inside) [m]."""
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    dx, dy = p[0] - r.center[0], p[1] - r.center[1]
    u, v = c * dx + s * dy, -s * dx + c * dy
    du, dv = max(abs(u) - r.half[0], 0.0), max(abs(v) - r.half[1], 0.0)
    return math.hypot(du, dv)


def points_rects_distance(points: np.ndarray, rects: Sequence[Rect]) -> np.ndarray:
    """Distance of every point (n x 2) to the nearest of ``rects`` [m] (inf if none)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(rects) or not len(pts):
        return np.full(len(pts), np.inf)
    arr = _rect_array(tuple(rects))
    d = pts[:, None, :] - arr[None, :, 0:2]
    c, s = arr[None, :, 4], arr[None, :, 5]
    u = np.abs(c * d[..., 0] + s * d[..., 1]) - arr[None, :, 2]
    v = np.abs(-s * d[..., 0] + c * d[..., 1]) - arr[None, :, 3]
    return np.hypot(np.maximum(u, 0.0), np.maximum(v, 0.0)).min(axis=1)


def points_within(points: np.ndarray, rects: Sequence[Rect], dist: float) -> np.ndarray:
    """Which points (n x 2) lie within ``dist`` [m] of one of ``rects``: the same as
    ``points_rects_distance(points, rects) <= dist``, with a k-d tree on the rectangles'
    centres so only near pairs are measured (for many points and rectangles)."""
    from scipy.spatial import cKDTree

    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.zeros(len(pts), dtype=bool)
    if not len(rects) or not len(pts):
        return out
    arr = _rect_array(tuple(rects))
    reach = float(np.max(np.hypot(arr[:, 2], arr[:, 3]))) + dist
    tree = cKDTree(arr[:, :2])
    hits = tree.query_ball_point(pts, reach)
    i = np.repeat(np.arange(len(pts)), [len(h) for h in hits])
    if not len(i):
        return out
    j = np.concatenate([np.asarray(h, dtype=int) for h in hits if len(h)])
    d = pts[i] - arr[j, 0:2]
    c, sn = arr[j, 4], arr[j, 5]
    u = np.maximum(np.abs(c * d[:, 0] + sn * d[:, 1]) - arr[j, 2], 0.0)
    v = np.maximum(np.abs(-sn * d[:, 0] + c * d[:, 1]) - arr[j, 3], 0.0)
    close = np.hypot(u, v) <= dist
    out[np.unique(i[close])] = True
    return out


_RECT_ARRAYS: dict[tuple[Rect, ...], np.ndarray] = {}


def _rect_array(rects: tuple[Rect, ...]) -> np.ndarray:
    """(k x 6) centre x, y, half x, y, cos, sin of the rectangles (memoised by value)."""
    arr = _RECT_ARRAYS.get(rects)
    if arr is None:
        arr = np.array([[r.center[0], r.center[1], r.half[0], r.half[1], math.cos(r.yaw), math.sin(r.yaw)]
                        for r in rects])
        if len(_RECT_ARRAYS) > 256:
            _RECT_ARRAYS.clear()
        _RECT_ARRAYS[rects] = arr
    return arr


def rects_overlap(a: Rect, b: Rect) -> bool:
    """Whether two rotated rectangles overlap with positive area (separating-axis test)."""
    ka, kb = a.corners(), b.corners()
    for yaw in (a.yaw, a.yaw + 0.5 * math.pi, b.yaw, b.yaw + 0.5 * math.pi):
        n = np.array([math.cos(yaw), math.sin(yaw)])
        pa, pb = ka @ n, kb @ n
        if pa.max() <= pb.min() + 1e-9 or pb.max() <= pa.min() + 1e-9:
            return False
    return True


def clusters(rects: Sequence[Rect], gap: float) -> list[list[int]]:
    """Groups of rectangles (indices, each group sorted, groups by first index) whose
    footprints are linked by chains of neighbours less than ``gap`` [m] apart: the separate
    structures of a site."""
    n = len(rects)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    boxes = np.array([r.bounds() for r in rects]) if n else np.zeros((0, 4))
    order = np.argsort(boxes[:, 0]) if n else np.zeros(0, dtype=int)
    # sweep along x: only pairs whose x intervals come within the gap are tested
    active: list[int] = []
    for i in order:
        x0 = boxes[i, 0]
        active = [j for j in active if boxes[j, 2] + gap >= x0]
        for j in active:
            if boxes[j, 1] - gap > boxes[i, 3] or boxes[i, 1] - gap > boxes[j, 3]:
                continue
            if find(i) == find(j):
                continue
            gx = max(boxes[i, 0] - boxes[j, 2], boxes[j, 0] - boxes[i, 2], 0.0)
            gy = max(boxes[i, 1] - boxes[j, 3], boxes[j, 1] - boxes[i, 3], 0.0)
            box_gap = math.hypot(gx, gy)  # a lower bound, exact for axis-aligned rectangles
            if box_gap >= gap:
                continue
            if (_aligned(rects[i]) and _aligned(rects[j])) or _rect_distance(rects[i], rects[j]) < gap:
                parent[find(i)] = find(j)
        active.append(int(i))
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted((sorted(g) for g in groups.values()), key=lambda g: g[0])


def _aligned(r: Rect) -> bool:
    """Whether a rectangle's axes are the world's (its yaw a multiple of pi/2 within 1e-9)."""
    k = r.yaw / (0.5 * math.pi)
    return abs(k - round(k)) < 1e-9


def _rect_distance(a: Rect, b: Rect) -> float:
    """Distance between two rectangles (0 if they overlap) [m]."""
    if rects_overlap(a, b):
        return 0.0
    da = min(point_rect_distance(p, b) for p in a.corners())
    db = min(point_rect_distance(p, a) for p in b.corners())
    return min(da, db)


def enclosing_rect(rects: Iterable[Rect], margin: float = 0.0) -> Rect:
    """The least-area rectangle holding ``rects`` among those aligned with one of the
    rectangles' own axes (or the world's), grown by ``margin`` [m]."""
    rects = list(rects)
    pts = np.concatenate([r.corners() for r in rects])
    best: tuple[float, Rect] | None = None
    yaws = sorted({round(r.yaw % (0.5 * math.pi), 9) for r in rects} | {0.0})
    for yaw in yaws:
        c, s = math.cos(yaw), math.sin(yaw)
        u = pts @ np.array([c, s])
        v = pts @ np.array([-s, c])
        hu, hv = 0.5 * (u.max() - u.min()), 0.5 * (v.max() - v.min())
        cu, cv = 0.5 * (u.max() + u.min()), 0.5 * (v.max() + v.min())
        area = hu * hv
        if best is None or area < best[0] - 1e-12:
            center = (cu * c - cv * s, cu * s + cv * c)
            best = (area, Rect((float(center[0]), float(center[1])), (float(hu), float(hv)), float(yaw)))
    assert best is not None
    return best[1].grown(margin)
