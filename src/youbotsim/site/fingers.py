"""The fingers' room: a part whose closed fingers would strike another part.

An assembly robot places a part held top-down, the fingers closed across the part's y axis at
one of its grasp points (:func:`~youbotsim.site.reach.held_grasps`), and lowers it onto its
pose. Each finger is a slab beside the part: from the part's face (``grip_width / 2`` from the
grasp point) out by the pad and the finger (:data:`FINGER_DEPTH`), :data:`FINGER_HALF_WIDTH`
either side of the grasp point along the part's x, from :data:`FINGERTIP_BELOW` below the grasp
point to :data:`FINGER_ROOT_ABOVE` above it (``models/youbot/youbot.xml``: the pads' and the
fingers' collision boxes around ``pinch_site``). A part already standing inside a slab is
pushed by the finger as the held part comes down (two cubes side by side along their y
axes: the neighbour falls over). The reachability check sees the stations and the arm, not
the fingers, so this check adds: ``q`` *blocks* ``p`` when ``q``'s box overlaps a finger slab
of every grasp ``p`` may be held by; then ``p`` must be placed before ``q``. If ``q`` is not
ordered after ``p`` (G_p and G_r), the team may place ``q`` first and knock it over: the
blueprint is refused up front (list ``p`` in ``q``'s ``reach_first``); if ``p`` and ``q`` block
each other, no order helps (a finger gap is needed).

Parts not upright (turned about x or y) are held otherwise and are left out.

**The held part's own room** (:func:`side_problems`). The last stroke lowers the held part
straight down onto its pose, within the placement's error of a few millimetres sideways. Two
parts that stand side by side, their heights overlapping, closer than :data:`SIDE_GAP_MIN`
(the blueprint's own tolerance for "touching", ``blueprint.TOLERANCE``) leave the second of
them no room: it comes down against the first one's face (the cubes' sandpaper, friction 1.2),
wedges and knocks it over. In ``generate pyramid --seed 12304 --gap 0 --base 4`` (cubes
touching) at 1 + 3, seed 2, r0_k1_c2 came down against r0_k1_c1 at t = 726 s and five cubes
fell; at 1 mm the same pyramid, and stairs with 1 mm gaps, were built. Whichever of the two
comes second strikes the first, so no order helps: such a pair is refused up front.
"""

from __future__ import annotations

import math

from dataclasses import dataclass

import numpy as np

from youbotsim.blueprint import TOLERANCE, Blueprint, part_boxes
from youbotsim.blueprint.geometry import Box, candidate_pairs
from youbotsim.errors import ConfigError
from youbotsim.site.reach import descendants, held_grasps
from youbotsim.skills.arm import pose_matrix
from youbotsim.skills.params import SkillParams

#: the pad (2 mm) and the finger's collision box (14 mm) beside the held part's face [m]
FINGER_DEPTH = 0.016
#: half the fingers' width along the part's x [m]
FINGER_HALF_WIDTH = 0.0095
#: the fingertips below the grasp point, the fingers' root above it [m]
FINGERTIP_BELOW = 0.012
FINGER_ROOT_ABOVE = 0.033
#: overlap below which a touch is not counted (the pads' resting penetration, noise) [m]
SLACK = 0.001


@dataclass(frozen=True)
class FingerProblem:
    """``part`` cannot be placed once ``blocker`` stands: its fingers would strike it."""

    part: str
    blocker: str
    mutual: bool

    @property
    def reason(self) -> str:
        if self.mutual:
            return (f"its fingers would strike {self.blocker}, and those of {self.blocker} would strike it, "
                    f"in either order: leave a gap of {FINGER_DEPTH * 1e3:.0f} mm or more beside the finger "
                    "faces (the parts' y sides)")
        return (f"its fingers would strike {self.blocker}, which may be placed before it: list {self.part} "
                f"in the reach_first of {self.blocker}")


def _upright(R: np.ndarray) -> bool:
    return bool(abs(R[2, 2]) > 1.0 - 1e-6)


def _boxes_overlap(c1: np.ndarray, R1: np.ndarray, h1: np.ndarray,
                   c2: np.ndarray, R2: np.ndarray, h2: np.ndarray, slack: float) -> bool:
    """Whether two oriented boxes (centre, rotation with the box axes as columns, half
    extents) overlap by more than ``slack`` along every separating axis (SAT)."""
    d = c2 - c1
    reach = math.sqrt(float(h1 @ h1)) + math.sqrt(float(h2 @ h2))  # the boxes' bounding spheres
    if slack >= 0.0 and float(d @ d) > reach * reach:
        return False  # apart: some axis below separates them by more than 0 >= -slack
    axes = [R1[:, i] for i in range(3)] + [R2[:, i] for i in range(3)]
    for i in range(3):
        for j in range(3):
            a = np.cross(R1[:, i], R2[:, j])
            n = float(np.linalg.norm(a))
            if n > 1e-9:
                axes.append(a / n)
    for a in axes:
        r1 = float(np.sum(h1 * np.abs(R1.T @ a)))
        r2 = float(np.sum(h2 * np.abs(R2.T @ a)))
        if abs(float(d @ a)) >= r1 + r2 - slack:
            return False
    return True


def _slabs(blueprint: Blueprint, pid: str, grasp_points: list[np.ndarray]) -> list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """Per grasp point, the two finger slabs of ``pid`` as world boxes (centre, R, half)."""
    part = blueprint.part(pid)
    t = blueprint.part_types[part.type]
    T = pose_matrix(part.pose)
    R = T[:3, :3]
    half = np.array([FINGER_HALF_WIDTH, FINGER_DEPTH / 2, (FINGERTIP_BELOW + FINGER_ROOT_ABOVE) / 2])
    out = []
    for g in grasp_points:
        pair = []
        for side in (-1.0, 1.0):
            local = np.array([g[0], side * (t.grip_width / 2 + FINGER_DEPTH / 2),
                              g[2] + (FINGER_ROOT_ABOVE - FINGERTIP_BELOW) / 2])
            pair.append((T[:3, 3] + R @ local, R, half))
        out.append(pair)
    return out


def finger_problems(blueprint: Blueprint, params: SkillParams | None = None) -> list[FingerProblem]:
    """The parts that may not be placeable because a part not ordered after them stands in
    their fingers' way (see the module doc), mutual blocks first."""
    params = params or SkillParams()
    after = descendants(blueprint)
    grasps: dict[str, list[np.ndarray] | None] = {}  # per type: its distinct grasp points (None: no model)
    slabs: dict[str, list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]]] = {}
    boxes: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for p in blueprint.parts:
        T = pose_matrix(p.pose)
        t = blueprint.part_types[p.type]
        boxes[p.id] = (T[:3, 3], T[:3, :3], np.asarray(t.size, dtype=float) / 2)
        if not _upright(T[:3, :3]):
            continue
        if p.type not in grasps:
            try:
                # the grasp points in the part frame (T_tool_part's inverse carries them; the
                # flipped tool grasps at the same point)
                points = {tuple(np.round(np.linalg.inv(G)[:3, 3], 9)) for G in held_grasps(blueprint, p.type, params)}
                grasps[p.type] = [np.array(g) for g in sorted(points)]
            except ConfigError:
                grasps[p.type] = None  # no part model: the reachability check names it
        if grasps[p.type] is not None:
            slabs[p.id] = _slabs(blueprint, p.id, grasps[p.type])
    blocks: dict[str, set[str]] = {}
    for pid, per_grasp in slabs.items():
        c0 = boxes[pid][0]
        reach = float(np.linalg.norm(boxes[pid][2])) + 0.1  # the part's half-diagonal and the fingers
        for q, (c, R, h) in boxes.items():
            if q == pid or float(np.linalg.norm(c - c0)) > reach + float(np.linalg.norm(h)):
                continue
            # q blocks pid when it stands in a finger slab of every grasp pid may be held by
            if all(any(_boxes_overlap(sc, sR, sh, c, R, h, SLACK) for sc, sR, sh in pair) for pair in per_grasp):
                blocks.setdefault(pid, set()).add(q)
    problems = []
    for pid in blueprint.ids:
        for q in sorted(blocks.get(pid, ())):
            if q in after[pid]:
                continue  # q comes after pid in every order the team may follow
            problems.append(FingerProblem(pid, q, pid in blocks.get(q, set())))
    problems.sort(key=lambda f: not f.mutual)
    return problems


#: parts lowered side by side need at least this between them [m] (see the module doc); a
#: micrometre of slack for positions written to six decimals
SIDE_GAP_MIN = TOLERANCE
_SIDE_SLACK = 1e-6


@dataclass(frozen=True)
class SideProblem:
    """``part`` and ``neighbour`` stand side by side ``gap`` [m] apart: whichever is placed
    second is lowered against the other."""

    part: str
    neighbour: str
    gap: float

    @property
    def reason(self) -> str:
        return (f"it and {self.neighbour} stand side by side {max(self.gap, 0.0) * 1e3:.2g} mm apart, their "
                f"heights overlapping: whichever is placed second is lowered against the other's face and "
                f"knocks it over; leave a gap of {SIDE_GAP_MIN * 1e3:g} mm or more between them")


def _footprint_gap(a: Box, b: Box) -> float:
    """Distance between two upright boxes' footprints along the separating axis that keeps
    them farthest apart [m] (negative: they overlap in plan view)."""
    (au, aa, av, ab), (bu, ba, bv, bb) = a.footprint, b.footprint
    d = (b.centre[0] - a.centre[0], b.centre[1] - a.centre[1])
    best = -math.inf
    for n in (au, av, bu, bv):
        ra = aa * abs(au[0] * n[0] + au[1] * n[1]) + ab * abs(av[0] * n[0] + av[1] * n[1])
        rb = ba * abs(bu[0] * n[0] + bu[1] * n[1]) + bb * abs(bv[0] * n[0] + bv[1] * n[1])
        best = max(best, abs(d[0] * n[0] + d[1] * n[1]) - ra - rb)
    return best


def side_problems(blueprint: Blueprint) -> list[SideProblem]:
    """Pairs of upright parts side by side closer than :data:`SIDE_GAP_MIN`, their heights
    overlapping by more than the blueprint's tolerance (see the module doc), in file order of
    the first of each pair."""
    boxes = part_boxes(blueprint)
    ids = blueprint.ids
    out = []
    for i, j in candidate_pairs(boxes, SIDE_GAP_MIN):
        a, b = boxes[i], boxes[j]
        if not (a.upright and b.upright):
            continue
        if min(a.top, b.top) - max(a.bottom, b.bottom) <= TOLERANCE:
            continue  # one stands on the other, or above it
        gap = _footprint_gap(a, b)
        if gap < SIDE_GAP_MIN - _SIDE_SLACK:
            out.append(SideProblem(ids[i], ids[j], gap))
    return out


__all__ = ["FINGER_DEPTH", "SIDE_GAP_MIN", "FingerProblem", "SideProblem", "finger_problems", "side_problems"]
