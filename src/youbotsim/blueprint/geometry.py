"""Blueprint geometry: collision boxes, their footprints, overlap and support.

Every part is its collision box (``size`` of its type) centred at ``position`` and rotated by
its quaternion. With ``TOLERANCE`` = 1 mm:

- *overlap*: two boxes overlap when they interpenetrate by more than the tolerance along every
  separating axis. The test is exact for any rotation: boxes that are both *upright* (one box
  axis vertical, e.g. any yaw, or a panel stood on its edge) use a 2-D separating-axis test of
  their footprints plus their z intervals; any other pair uses the full 15-axis 3-D
  separating-axis test of oriented boxes. Touching (penetration <= 1 mm) is fine.
- *support*: part a rests on part b when a's lowest point is within the tolerance of b's highest
  point and their footprints overlap with positive area (by more than the tolerance along every
  2-D separating axis). Footprints are exact rotated rectangles for upright boxes; a tilted box
  uses the axis-aligned bounds of its footprint (an over-approximation, documented in the
  README). A part rests on the ground when its lowest point is within the tolerance of z = 0.
  Candidate pairs come from a uniform spatial hash of the parts' axis-aligned bounds, so the
  checks cost O(n) for structures of similar-sized parts.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass
from typing import Sequence

from youbotsim.blueprint.model import Blueprint, Pose, quat_to_matrix
from youbotsim.errors import BlueprintError

#: geometric tolerance of the overlap and support checks [m]
TOLERANCE = 1e-3
#: a box counts as upright when one of its axes is within this angle of vertical [rad]
UPRIGHT_ANGLE = 1e-3


@dataclass(frozen=True)
class Box:
    """A part's collision box in the build-area frame.

    Attributes:
        centre: box centre [m].
        axes: the box's x, y, z axes as unit vectors in the build-area frame.
        half: half extents along those axes [m].
        extent: half extents of the axis-aligned bounds [m].
        footprint: ``(u, a, v, b)``: the horizontal cross-section as a rectangle with unit axes
            u, v (2-D) and half sizes a, b [m]; exact for upright boxes, the axis-aligned bounds
            of the footprint otherwise.
        upright: one box axis is vertical (within ``UPRIGHT_ANGLE``).
    """

    centre: tuple[float, float, float]
    axes: tuple[tuple[float, float, float], ...]
    half: tuple[float, float, float]
    extent: tuple[float, float, float]
    footprint: tuple[tuple[float, float], float, tuple[float, float], float]
    upright: bool

    @property
    def bottom(self) -> float:
        """Lowest z of the box [m]."""
        return self.centre[2] - self.extent[2]

    @property
    def top(self) -> float:
        """Highest z of the box [m]."""
        return self.centre[2] + self.extent[2]


def part_box(pose: Pose, size: Sequence[float]) -> Box:
    """The collision box of a part of full extents ``size`` [m] at ``pose``."""
    R = quat_to_matrix(pose.quaternion)
    axes = tuple((R[0][j], R[1][j], R[2][j]) for j in range(3))
    half = (0.5 * size[0], 0.5 * size[1], 0.5 * size[2])
    extent = tuple(sum(abs(R[i][j]) * half[j] for j in range(3)) for i in range(3))
    vertical = max(range(3), key=lambda j: abs(axes[j][2]))
    upright = abs(axes[vertical][2]) >= math.cos(UPRIGHT_ANGLE)
    if upright:
        j, k = (m for m in range(3) if m != vertical)
        u = _unit2(axes[j][0], axes[j][1])
        v = _unit2(axes[k][0], axes[k][1])
        footprint = (u, half[j], v, half[k])
    else:
        footprint = ((1.0, 0.0), extent[0], (0.0, 1.0), extent[1])
    return Box(tuple(pose.position), axes, half, extent, footprint, upright)  # type: ignore[arg-type]


def _unit2(x: float, y: float) -> tuple[float, float]:
    """The 2-D vector (x, y) scaled to unit length."""
    n = math.hypot(x, y)
    return (x / n, y / n)


def footprint_penetration(a: Box, b: Box) -> float:
    """Smallest overlap of the two footprints over the 2-D separating axes [m].

    Positive: the footprints overlap by at least that much in every direction; <= 0: they
    touch or are apart.
    """
    (ua, aa, va, ba), (ub, ab, vb, bb) = a.footprint, b.footprint
    dx, dy = b.centre[0] - a.centre[0], b.centre[1] - a.centre[1]
    best = math.inf
    for nx, ny in (ua, va, ub, vb):
        ra = aa * abs(ua[0] * nx + ua[1] * ny) + ba * abs(va[0] * nx + va[1] * ny)
        rb = ab * abs(ub[0] * nx + ub[1] * ny) + bb * abs(vb[0] * nx + vb[1] * ny)
        pen = ra + rb - abs(dx * nx + dy * ny)
        if pen < best:
            best = pen
    return best


def box_penetration(a: Box, b: Box) -> float:
    """Smallest overlap of two oriented boxes over the separating axes [m].

    Positive means the boxes interpenetrate by at least that much along every separating axis
    (the 3 + 3 face normals and the 9 edge cross products); <= 0 means touching or apart.
    Exact for any rotation; upright pairs use the equivalent footprint test plus z intervals.
    """
    d = tuple(b.centre[i] - a.centre[i] for i in range(3))
    if a.upright and b.upright:
        pz = a.extent[2] + b.extent[2] - abs(d[2])
        return min(pz, footprint_penetration(a, b))
    axes: list[tuple[float, float, float]] = list(a.axes) + list(b.axes)
    for ea in a.axes:
        for eb in b.axes:
            c = (ea[1] * eb[2] - ea[2] * eb[1], ea[2] * eb[0] - ea[0] * eb[2], ea[0] * eb[1] - ea[1] * eb[0])
            n = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
            if n > 1e-9:
                axes.append((c[0] / n, c[1] / n, c[2] / n))
    best = math.inf
    for n in axes:
        ra = sum(a.half[j] * abs(a.axes[j][0] * n[0] + a.axes[j][1] * n[1] + a.axes[j][2] * n[2]) for j in range(3))
        rb = sum(b.half[j] * abs(b.axes[j][0] * n[0] + b.axes[j][1] * n[1] + b.axes[j][2] * n[2]) for j in range(3))
        pen = ra + rb - abs(d[0] * n[0] + d[1] * n[1] + d[2] * n[2])
        if pen < best:
            best = pen
    return best


def part_boxes(bp: Blueprint) -> list[Box]:
    """The collision box of every part, in file order."""
    return [part_box(p.pose, bp.part_types[p.type].size) for p in bp.parts]


def candidate_pairs(boxes: Sequence[Box], margin: float = TOLERANCE) -> list[tuple[int, int]]:
    """Index pairs (i < j) whose axis-aligned bounds, grown by ``margin`` [m], meet.

    A uniform 3-D spatial hash with cells of twice the median box extent; boxes that would
    span more than 8 cells along an axis are checked against every other box instead. Sorted,
    so the result is deterministic.
    """
    n = len(boxes)
    if n < 2:
        return []
    cell = max(2.0 * statistics.median(2.0 * max(b.extent) for b in boxes), 4.0 * margin)
    grid: dict[tuple[int, int, int], list[int]] = {}
    big: list[int] = []
    lo_hi: list[tuple[tuple[float, ...], tuple[float, ...]]] = []
    for i, b in enumerate(boxes):
        lo = tuple(b.centre[k] - b.extent[k] - margin for k in range(3))
        hi = tuple(b.centre[k] + b.extent[k] + margin for k in range(3))
        lo_hi.append((lo, hi))
        ilo = [math.floor(lo[k] / cell) for k in range(3)]
        ihi = [math.floor(hi[k] / cell) for k in range(3)]
        if any(ihi[k] - ilo[k] >= 8 for k in range(3)):
            big.append(i)
            continue
        for cx in range(ilo[0], ihi[0] + 1):
            for cy in range(ilo[1], ihi[1] + 1):
                for cz in range(ilo[2], ihi[2] + 1):
                    grid.setdefault((cx, cy, cz), []).append(i)
    pairs: set[tuple[int, int]] = set()
    for members in grid.values():
        m = len(members)
        for x in range(m):
            i = members[x]
            for y in range(x + 1, m):
                j = members[y]
                pairs.add((i, j) if i < j else (j, i))
    for i in big:
        for j in range(n):
            if j != i:
                pairs.add((i, j) if i < j else (j, i))

    def meet(i: int, j: int) -> bool:
        (la, ha), (lb, hb) = lo_hi[i], lo_hi[j]
        return all(la[k] <= hb[k] and lb[k] <= ha[k] for k in range(3))

    return sorted(p for p in pairs if meet(*p))


def support_relations(bp: Blueprint, tol: float = TOLERANCE) -> tuple[dict[str, list[str]], set[str]]:
    """What every part rests on, from the geometry alone.

    Returns:
        ``(rests_on, on_ground)``: ``rests_on[id]`` lists (in file order) the parts whose top
        meets this part's bottom over a positive footprint area; ``on_ground`` holds the ids of
        parts whose bottom is at z = 0.

    Raises:
        BlueprintError: two parts overlap, or a part reaches below the ground.
    """
    boxes = part_boxes(bp)
    return _relations(bp, boxes, tol)


def _relations(bp: Blueprint, boxes: Sequence[Box], tol: float) -> tuple[dict[str, list[str]], set[str]]:
    """:func:`support_relations` of the parts' ``boxes`` (file order) with tolerance ``tol`` [m]."""
    src, parts = bp.source, bp.parts
    on_ground: set[str] = set()
    for p, b in zip(parts, boxes):
        if b.bottom < -tol:
            raise BlueprintError(
                src, p.id, "position",
                f"reaches {-b.bottom * 1000:.1f} mm below the ground (bottom at z = {b.bottom:.4f} m)",
            )
        if b.bottom <= tol:
            on_ground.add(p.id)
    rests: dict[int, list[int]] = {}
    for i, j in candidate_pairs(boxes, tol):
        a, b = boxes[i], boxes[j]
        pz = a.extent[2] + b.extent[2] - abs(b.centre[2] - a.centre[2])
        if pz > tol:
            pen = box_penetration(a, b)
            if pen > tol:
                raise BlueprintError(
                    src, parts[j].id, "position",
                    f"overlaps part {parts[i].id!r} by {pen * 1000:.1f} mm (collision boxes "
                    f"interpenetrate; touching within {tol * 1000:g} mm is allowed)",
                )
        elif pz >= -tol and footprint_penetration(a, b) > tol:
            upper, lower = (j, i) if b.centre[2] > a.centre[2] else (i, j)
            rests.setdefault(upper, []).append(lower)
    rests_on = {parts[u].id: [parts[v].id for v in sorted(lows)] for u, lows in rests.items()}
    return rests_on, on_ground
