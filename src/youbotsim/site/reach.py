"""Placement base poses from reachability: for every part, the stations from which the arm
reaches its target, ranked (:func:`placement_candidates`), and the check that every part has
one (:func:`check_reach`).

**Tool poses.** An assembly robot holds a part the way the handoff left it: a part long
enough for two grippers side by side (at least ``4 handoff_grasp_offset``) is taken in the air
at ``handoff_grasp_offset`` from its grasp site, on either half; a shorter one (a cube) on the
floor at its grasp site. Either way the tool may face either way along the part (joint 5 picks
the nearer). Each such grasp (``T_tool_part``) and each way round of the symmetric part
(turned by pi) gives one tool pose at the target.

**Headings.** For each tool pose: straight in towards the centre of the part's structure
through the grasp point (snapped to the part's axes within 0.1 rad, what the skills always did)
and through the part's centre, the part's four axis directions and its four diagonals.

**A candidate** is a heading whose placement plan (:func:`~youbotsim.skills.place_plan.plan_placement`:
the very test :class:`~youbotsim.skills.place.PlaceAtPose` executes with) reaches, whose
station and the straight lines back to its approach pose (``PLACE_APPROACH`` behind it) and
its retreat pose (``retreat_distance``) lie in map cells more than :data:`PART_CLEARANCE` from
every part of the blueprint (the navigation map's keep-outs), whose base footprint (plus :data:`BASE_MARGIN`)
overlaps no placed part, whose station keeps ``keep_clear_distance`` from the other robots'
stations, and whose motions keep the arm, the gripper and the carried part clear of the placed
parts in 3D (:mod:`youbotsim.site.sweep`: a candidate may get a raised carry pose and straight
drives for that, ``Candidate.carry_height`` / ``straight``). Cost: the heading's angle from the
straight-in heading [rad], plus :data:`HIGH_COST` for the high way.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import AbstractSet, Iterable, Sequence

import numpy as np

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError, PlanningError
from youbotsim.motion.ik import ArmIK, transform, yaw_rotation
from youbotsim.motion.planar import angle_distance, backed_off, wrap_angle
from youbotsim.skills.arm import grasp_tool_pose, inv, outward_yaw, pose_matrix
from youbotsim.skills.params import SkillParams
from youbotsim.skills.place_plan import HIGH_REACHES, PlacementPlan, plan_placement
from youbotsim.site.footprint import Rect, clusters, enclosing_rect, part_rect, points_rects_distance, rects_overlap
from youbotsim.site.sweep import Clearance, Held, arm_shape, clear_carry, part_box_of

#: the robot centre keeps this far from every part's footprint [m] (the navigation map's
#: lethal keep-out): more than the base's front half length (0.285 m), less than a
#: placement station's distance to a beam's long edge (0.347 m)
PART_CLEARANCE = 0.30
#: cell size of the navigation map [m]; its cells lie on a lattice of this pitch through the
#: world origin (:func:`~youbotsim.motion.navigation.arena_cost_map`), so the plan tests the
#: very cells the navigator will
MAP_RESOLUTION = 0.05
#: a placement starts this far behind the placement station, facing the structure [m]: the
#: robot turns out there and drives straight in (turning at the station knocks parts off)
PLACE_APPROACH = 0.2
#: clearance kept between the base footprint at a station and a placed part [m]
BASE_MARGIN = 0.01
#: extra cost of the high way [rad-equivalent]
HIGH_COST = 0.05
#: parts whose footprints come closer than this belong to one structure [m]: less than two
#: stations' depth, so a robot can stand between two structures farther apart
STRUCTURE_GAP = 0.5
#: a robot turns (before it drives in, after it backed off) only where its covering circle
#: keeps this much more from every part [m]: a turn next to a part sweeps the base's corners
#: and the carried part over it
TURN_MARGIN = 0.03
#: where the straight-back approach has no room to turn (between two structures), the robot
#: turns this far to the side instead and drives in sideways (the base is holonomic) [m]
LATERAL_STEPS = tuple(round(0.3 + 0.1 * k, 3) for k in range(13))
#: extra cost of a sideways approach, plus this per metre [rad-equivalent]
LATERAL_COST, LATERAL_COST_PER_M = 0.3, 0.1
#: a part whose top is lower than this passes under a carried part [m]
#: (:data:`~youbotsim.skills.arm.CARRY_HEIGHT` less the held part's depth below the tool)
UNDER_CARRY = 0.14


@dataclass(frozen=True)
class ReachRobot:
    """What the reachability check needs of an assembly robot.

    Attributes:
        ik: its arm model (analytic IK).
        params: its skill parameters.
        base_half: half extents (x, y) of its base footprint [m].
        radius: radius of its covering circle in plan view [m].
    """

    ik: ArmIK
    params: SkillParams
    base_half: tuple[float, float]
    radius: float

    @staticmethod
    def default(params: SkillParams | None = None) -> "ReachRobot":
        """The youBot of the models, with ``params`` (default :class:`SkillParams`)."""
        ik, half, radius = _youbot()
        return ReachRobot(ik, params or SkillParams(), half, radius)


@functools.lru_cache(maxsize=1)
def _youbot() -> tuple[ArmIK, tuple[float, float], float]:
    from youbotsim.physics.robot_geometry import default_robot, measure_robot

    g = measure_robot(default_robot(), 0.024)
    return ArmIK(), g.half_extents, g.radius


@dataclass(frozen=True)
class Candidate:
    """A base pose from which a part can be placed.

    Attributes:
        part_id: the part.
        plan: the placement plan (station, tool poses, way).
        cost: rank (lower first).
        T_tool_part: the grasp it was planned for (the held part in the tool frame).
        approach: where the robot turns before it drives in, facing as at the station
            (``None``: ``PLACE_APPROACH`` straight back).
        retreat: where it backs off to after the release (``None``: ``retreat_distance``
            straight back).
        carry_height: the carry pose's height [m] that clears the placed parts
            (:mod:`youbotsim.site.sweep`; ``None``: the default
            :data:`~youbotsim.skills.arm.CARRY_HEIGHT`).
        straight: the drive in and the drive out go along straight lines (the arm passes
            near placed parts).
    """

    part_id: str
    plan: PlacementPlan
    cost: float
    T_tool_part: np.ndarray = field(repr=False)
    approach: tuple[float, float, float] | None = None
    retreat: tuple[float, float, float] | None = None
    carry_height: float | None = None
    straight: bool = False

    @property
    def station(self) -> tuple[float, float, float]:
        """The base pose (x [m], y [m], yaw [rad])."""
        return self.plan.station


@dataclass(frozen=True)
class Problem:
    """A part that cannot be placed.

    Attributes:
        part_id: the part.
        reason: why (one line).
    """

    part_id: str
    reason: str

    def __str__(self) -> str:
        return f"part {self.part_id!r}: {self.reason}"


@dataclass(frozen=True)
class SiteGeometry:
    """A blueprint's plan view, computed once.

    Attributes:
        rects: part id -> footprint.
        structure_of: part id -> index of its structure.
        structures: footprint of each structure (least-area enclosing rectangle).
    """

    rects: dict[str, Rect]
    structure_of: dict[str, int]
    structures: tuple[Rect, ...]
    #: part id -> the height of its top [m]
    tops: dict[str, float] = field(default_factory=dict)
    #: (part id, grasp key) -> plans of :func:`_plans` (filled as they are asked for), and
    #: the sweeps of :func:`~youbotsim.site.sweep.clear_carry`
    plans: dict = field(default_factory=dict, repr=False, compare=False)
    #: part id -> its collision box (:func:`~youbotsim.site.sweep.part_box_of`)
    part_boxes: dict = field(default_factory=dict, repr=False, compare=False)

    @staticmethod
    def of(blueprint: Blueprint) -> "SiteGeometry":
        ids = list(blueprint.ids)
        rects = [part_rect(blueprint, i) for i in ids]
        groups = clusters(rects, STRUCTURE_GAP)
        of = {ids[k]: g for g, members in enumerate(groups) for k in members}
        boxes = tuple(enclosing_rect(rects[k] for k in members) for members in groups)
        tops = {}
        for i in ids:
            part = blueprint.part(i)
            R = np.array(part.pose.rotation_matrix())
            tops[i] = float(part.pose.position[2] + np.abs(R[2, :]) @ (0.5 * np.asarray(blueprint.type_of(i).size)))
        return SiteGeometry(dict(zip(ids, rects)), of, boxes, tops,
                            part_boxes={i: part_box_of(blueprint, i) for i in ids})

    def center_of(self, part_id: str) -> tuple[float, float]:
        """Centre (x, y) of the structure holding ``part_id`` [m]."""
        return self.structures[self.structure_of[part_id]].center


def held_grasps(blueprint: Blueprint, type_name: str, params: SkillParams) -> list[np.ndarray]:
    """Every way an assembly robot may hold a part of ``type_name`` after a handoff:
    ``T_tool_part`` matrices (see the module doc).

    Raises:
        ConfigError: the type has no part model.
    """
    from youbotsim.physics.cache import grasp_site_offset

    t = blueprint.part_types[type_name]
    site = grasp_site_offset(t)
    off = params.handoff_grasp_offset
    points = [site + np.array([g, 0.0, 0.0]) for g in (-off, off)] if t.size[0] >= 4.0 * off else [site]
    out = []
    for p in points:
        for flip in (False, True):
            T_tool = grasp_tool_pose(np.eye(4), p, flip)
            out.append(inv(T_tool))
    return out


def _tool_poses(T_part: np.ndarray, grasp: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(T_world_part, T_world_tool) for the part at ``T_part`` or turned by pi, held with
    ``grasp`` (= T_tool_part)."""
    out = []
    for flip in (0.0, math.pi):
        Tp = T_part @ transform(yaw_rotation(flip), (0.0, 0.0, 0.0))
        out.append((Tp, Tp @ inv(grasp)))
    return out


def _headings(p_grasp: Sequence[float], p_part: Sequence[float], part_yaw: float,
              center: Sequence[float]) -> list[tuple[float, float, float]]:
    """(heading, preferred usual heading, preferred high heading) [rad] to try (module doc)."""
    usual = outward_yaw(p_grasp, center)
    high = outward_yaw(p_part, center)
    yaws = [usual, high] + [part_yaw + k * 0.25 * math.pi for k in range(8)]
    out: list[float] = []
    for y in yaws:
        y = wrap_angle(y)
        if all(angle_distance(y, o) > 1e-3 for o in out):
            out.append(y)
    return [(y, usual, high) for y in out]


def map_cells(points: np.ndarray) -> np.ndarray:
    """Centres (n x 2) of the navigation map's cells holding ``points`` (n x 2) [m]."""
    return (np.floor(np.asarray(points, dtype=float) / MAP_RESOLUTION) + 0.5) * MAP_RESOLUTION


def drive_free(station: Sequence[float], backs: Sequence[float], rects: Sequence[Rect]) -> bool:
    """Whether every map cell on the straight lines from ``station`` back by each of
    ``backs`` [m] (the approach and the retreat) keeps more than :data:`PART_CLEARANCE` from
    every rectangle (the cells the map marks lethal are those within it)."""
    d = np.array([math.cos(station[2]), math.sin(station[2])])
    far = max(backs)
    steps = np.linspace(0.0, far, max(2, int(math.ceil(far / (0.5 * MAP_RESOLUTION))) + 1))
    pts = np.asarray(station[:2], dtype=float) - steps[:, None] * d
    return bool(np.all(points_rects_distance(map_cells(pts), rects) > PART_CLEARANCE))


def _plans(blueprint: Blueprint, part_id: str, robot: ReachRobot, grasp: np.ndarray,
           geo: SiteGeometry) -> list[tuple[PlacementPlan, float, tuple]]:
    """Reachable plans with free stations for one grasp: (plan, cost), unfiltered by placed
    parts and other robots (kept in ``geo.plans``)."""
    key = (part_id, tuple(np.round(grasp[:3, :], 9).ravel()), id(robot))
    if key not in geo.plans:
        geo.plans[key] = _plans_uncached(blueprint, part_id, robot, grasp, geo)
    return geo.plans[key]


def _plans_uncached(blueprint: Blueprint, part_id: str, robot: ReachRobot, grasp: np.ndarray,
                    geo: SiteGeometry) -> list[tuple[PlacementPlan, float, tuple]]:
    part = blueprint.part(part_id)
    T_part = pose_matrix(part.pose)
    center = geo.center_of(part_id)
    p = robot.params
    rects = list(geo.rects.values())
    out = []
    for Tp, Tt in _tool_poses(T_part, grasp):
        for yaw, usual, high in _headings(Tt[:3, 3], Tp[:3, 3], part.pose.yaw, center):
            # the stations either way would take (place_reach, HIGH_REACHES): skip the arm
            # check where every one of them lies in a keep-out
            d = np.array([math.cos(yaw), math.sin(yaw)])
            j1 = float(robot.ik.geometry.j1_xy[0])
            spots = Tt[:2, 3][None, :] - (np.array((p.place_reach,) + HIGH_REACHES) + j1)[:, None] * d[None, :]
            if not np.any(points_rects_distance(map_cells(spots), rects) > PART_CLEARANCE):
                continue
            try:
                plan = plan_placement(robot.ik, p, Tp, Tt, yaw)
            except PlanningError:
                continue
            dkey = ("drive", tuple(np.round(plan.station, 6)), id(robot))
            if dkey not in geo.plans:
                geo.plans[dkey] = drive_in(plan.station, robot, geo)
            drive = geo.plans[dkey]
            if drive is None:
                continue
            cost = angle_distance(yaw, high if plan.high else usual) + (HIGH_COST if plan.high else 0.0) + drive[1]
            out.append((plan, round(cost, 9), drive[0]))
    return out


def turn_free(points: np.ndarray, rects: Sequence[Rect], robot: ReachRobot) -> bool:
    """Whether the robot can turn at every one of ``points`` (n x 2): its covering circle
    keeps :data:`TURN_MARGIN` from every rectangle."""
    return bool(np.all(points_rects_distance(points, rects) >= robot.radius + TURN_MARGIN))


def approach_and_retreat(station: Sequence[float], approach: Sequence[float] | None,
                         retreat: Sequence[float] | None, retreat_distance: float
                         ) -> tuple[Sequence[float], Sequence[float]]:
    """A placement's approach and retreat poses: the given ones (:func:`drive_in`'s turning
    points), or :data:`PLACE_APPROACH` and ``retreat_distance`` [m] straight back from
    ``station``."""
    return (approach or backed_off(station, PLACE_APPROACH), retreat or backed_off(station, retreat_distance))


def drive_in(station: Sequence[float], robot: ReachRobot, geo: SiteGeometry
             ) -> tuple[tuple[tuple[float, float, float] | None, tuple[float, float, float] | None], float] | None:
    """How the robot gets to ``station`` and away: ((approach, retreat), extra cost), ``None``
    for straight back (``PLACE_APPROACH``, ``retreat_distance``), or a point
    :data:`LATERAL_STEPS` to either side where it turns (both the approach and the retreat);
    ``None`` if neither works. The drive lines' map cells keep out of the parts' keep-outs,
    the turning points keep the covering circle clear, and a sideways drive keeps the base off
    every part and the carried part clear of parts taller than :data:`UNDER_CARRY`."""
    p = robot.params
    rects = list(geo.rects.values())
    s = np.asarray(station, dtype=float)
    back = [backed_off(station, d)[:2] for d in (PLACE_APPROACH, p.retreat_distance)]
    if drive_free(station, (PLACE_APPROACH, p.retreat_distance), rects) and turn_free(np.array(back), rects, robot):
        return (None, None), 0.0
    perp = np.array([-math.sin(s[2]), math.cos(s[2])])
    tall = [geo.rects[q] for q, top in geo.tops.items() if top > UNDER_CARRY]
    grown = [r.grown(BASE_MARGIN) for r in rects]
    tries = [(lat, side) for lat in LATERAL_STEPS for side in (1.0, -1.0)]
    ends = np.array([s[:2] + side * lat * perp for lat, side in tries])
    can_turn = points_rects_distance(ends, rects) >= robot.radius + TURN_MARGIN
    for (lateral, side), q, ok in zip(tries, ends, can_turn):
        if ok:
            n = max(2, int(math.ceil(lateral / (0.5 * MAP_RESOLUTION))) + 1)
            line = s[:2][None, :] + np.linspace(0.0, 1.0, n)[:, None] * (q - s[:2])[None, :]
            if not np.all(points_rects_distance(map_cells(line), rects) > PART_CLEARANCE):
                continue
            away = line[np.linalg.norm(line - s[:2], axis=1) > 0.15]
            if tall and len(away) and points_rects_distance(away, tall).min() < robot.radius + TURN_MARGIN:
                continue
            if _base_sweep_hits(line[::4], float(s[2]), robot, grown):
                continue
            pose = (float(q[0]), float(q[1]), float(s[2]))
            return (pose, pose), LATERAL_COST + LATERAL_COST_PER_M * lateral
    return None


def _base_sweep_hits(centres: np.ndarray, yaw: float, robot: ReachRobot, rects: Sequence[Rect]) -> bool:
    """Whether the base footprint at any of ``centres`` (n x 2, heading ``yaw``) overlaps one
    of ``rects``: a point of its outline (every 2 cm) inside a rectangle, or a rectangle's
    corner inside the footprint."""
    hx, hy = robot.base_half
    k = max(2, int(math.ceil(2 * max(hx, hy) / 0.02)))
    t = np.linspace(-1.0, 1.0, k)
    outline = np.concatenate([np.stack([t * hx, np.full(k, s * hy)], 1) for s in (-1.0, 1.0)]
                             + [np.stack([np.full(k, s * hx), t * hy], 1) for s in (-1.0, 1.0)])
    c, sn = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -sn], [sn, c]])
    pts = (centres[:, None, :] + (outline @ R.T)[None, :, :]).reshape(-1, 2)
    if np.any(points_rects_distance(pts, rects) <= 0.0):
        return True
    corners = np.concatenate([r.corners() for r in rects])
    inside = points_rects_distance(corners[None, :, :].repeat(len(centres), 0).reshape(-1, 2)
                                   - np.repeat(centres, len(corners), 0) + 0.0, [Rect((0.0, 0.0), (hx, hy), yaw)])
    return bool(np.any(inside <= 0.0))


def base_rect(station: Sequence[float], robot: ReachRobot) -> Rect:
    """The base footprint at ``station`` (x, y, yaw)."""
    return Rect((float(station[0]), float(station[1])), tuple(robot.base_half), float(station[2]))  # type: ignore[arg-type]


def placement_candidates(
    blueprint: Blueprint,
    part_id: str,
    robot: ReachRobot | None = None,
    placed: AbstractSet[str] = frozenset(),
    *,
    T_tool_part: np.ndarray | None = None,
    keep_clear: Sequence[Sequence[float]] = (),
    keep_clear_distance: float | None = None,
    geometry: SiteGeometry | None = None,
    sweep: bool = True,
    limit: int | None = None,
) -> list[Candidate]:
    """The ranked placement candidates of ``part_id`` (module doc), best first.

    Args:
        blueprint: the structure.
        part_id: the part.
        robot: the assembly robot (default: the youBot with default parameters).
        placed: parts already in place (their footprints the base must clear, and the arm
            and the carried part in 3D, :mod:`youbotsim.site.sweep`).
        T_tool_part: the grasp the robot holds the part with (default: every grasp a handoff
            may leave, :func:`held_grasps`).
        keep_clear: (x, y) of other robots' stations [m] ...
        keep_clear_distance: ... from which a station keeps this far [m] (default: two robot
            radii plus 0.1 m); a candidate whose approach or retreat pose comes closer is
            kept, ranked after every one whose drive points all keep clear (a robot waiting
            at such a station would block the drive in or out).
        geometry: the blueprint's :class:`SiteGeometry` (computed if not given).
        sweep: drop the candidates whose motions strike a placed part in 3D and give the
            others their carry height (:func:`sweep_clearance`); ``False`` leaves that to the
            caller (the executor resolves it candidate by candidate as it tries them).
        limit: at most this many candidates (the best; the sweep is done in rank order).

    Raises:
        ConfigError: the part's type has no part model.
    """
    robot = robot or ReachRobot.default()
    geo = geometry or SiteGeometry.of(blueprint)
    grasps = [T_tool_part] if T_tool_part is not None else held_grasps(blueprint, blueprint.part(part_id).type, robot.params)
    clear = 2.0 * robot.radius + 0.1 if keep_clear_distance is None else keep_clear_distance
    placed_rects = [geo.rects[q].grown(BASE_MARGIN) for q in placed if q != part_id and q in geo.rects]
    out: list[Candidate] = []
    seen: set[tuple[float, ...]] = set()
    for g in grasps:
        for plan, cost, (approach, retreat) in _plans(blueprint, part_id, robot, g, geo):
            s = plan.station
            if any(math.hypot(s[0] - k[0], s[1] - k[1]) < clear for k in keep_clear):
                continue
            base = base_rect(s, robot)
            if any(rects_overlap(base, r) for r in placed_rects):
                continue
            key = tuple(np.round(np.concatenate([s, plan.T_world_tool[:3, :].ravel()]), 6))
            if key in seen:
                continue
            seen.add(key)
            out.append(Candidate(part_id, plan, cost, g, approach, retreat))
    def crowded(c: Candidate) -> bool:
        pts = approach_and_retreat(c.station, c.approach, c.retreat, robot.params.retreat_distance)
        return any(math.hypot(q[0] - k[0], q[1] - k[1]) < clear for q in pts for k in keep_clear)

    out.sort(key=lambda c: (crowded(c), c.cost, c.plan.high))
    if not sweep:
        return out if limit is None else out[:limit]
    others = sorted(q for q in placed if q != part_id and q in geo.rects)
    kept: list[Candidate] = []
    for c in out:
        if limit is not None and len(kept) >= limit:
            break
        way = sweep_clearance(blueprint, part_id, robot, c.plan, c.T_tool_part, c.approach, c.retreat, others, geo)
        if way.clear:
            kept.append(replace(c, carry_height=way.carry_height, straight=way.straight))
    return kept


def sweep_clearance(blueprint: Blueprint, part_id: str, robot: ReachRobot, plan: PlacementPlan,
                    T_tool_part: np.ndarray, approach: tuple[float, float, float] | None,
                    retreat: tuple[float, float, float] | None, placed: Sequence[str],
                    geo: SiteGeometry) -> Clearance:
    """How a placement of ``part_id`` by ``plan`` (held by ``T_tool_part``, driving in from
    ``approach`` and out to ``retreat``) clears the ``placed`` parts in 3D: its carry height
    and drives, or the parts it would strike (:func:`~youbotsim.site.sweep.clear_carry`, its
    sweeps kept in ``geo``)."""
    t = blueprint.type_of(part_id)
    grasp_key = tuple(np.round(T_tool_part[:3, :], 9).ravel())
    key = (part_id, grasp_key, tuple(np.round(plan.T_world_tool[:3, :], 9).ravel()),
           tuple(np.round(plan.station, 9)), approach, retreat, id(robot))
    parts = {q: b for q, b in geo.part_boxes.items() if q != part_id}
    return clear_carry(arm_shape(float(t.grip_width)), robot.ik, robot.params, plan,
                       Held(np.asarray(T_tool_part, dtype=float), tuple(t.size)), approach, retreat, parts,
                       placed, geo.tops[part_id], cache=geo.plans, key=key)


def group_clearance(blueprint: Blueprint, part_id: str, robot: ReachRobot, plans: Sequence[PlacementPlan],
                    T_tool_part: np.ndarray, approach: tuple[float, float, float] | None,
                    retreat: tuple[float, float, float] | None, placed: AbstractSet[str],
                    geo: SiteGeometry) -> tuple[list[PlacementPlan], float | None, bool] | str:
    """One carry for the ``plans`` of a placement (the part either way round, one station
    side; the skill picks among them): the plans that clear the ``placed`` parts in 3D with
    the highest carry height any of them needs and straight drives if any needs them, each
    checked at that carry; or, when none clears, why (the parts struck)."""
    from youbotsim.site.sweep import sweep_hits

    others = sorted(q for q in placed if q != part_id and q in geo.rects)
    ways = [(p, sweep_clearance(blueprint, part_id, robot, p, T_tool_part, approach, retreat, others, geo))
            for p in plans]
    ok = [(p, w) for p, w in ways if w.clear]
    if not ok:
        struck = sorted({f"{q} ({stage})" if q else stage for _, w in ways for q, stage in w.blockers})
        return f"the arm or the part it carries would strike {', '.join(struck)}"
    heights = [w.carry_height for _, w in ok if w.carry_height is not None]
    height = max(heights) if heights else None
    straight = any(w.straight for _, w in ok)
    if len(ok) > 1 and (height is not None or straight):
        t = blueprint.type_of(part_id)
        parts = {q: geo.part_boxes[q] for q in others}
        shape = arm_shape(float(t.grip_width))
        kept = []
        for p, w in ok:
            if (w.carry_height, w.straight) == (height, straight):
                kept.append((p, w))
                continue
            try:
                hits = sweep_hits(shape, robot.ik, robot.params, p, Held(np.asarray(T_tool_part, dtype=float), tuple(t.size)),
                                  approach, retreat, parts, geo.tops[part_id], height, straight)
            except PlanningError:
                continue
            if not hits:
                kept.append((p, w))
        ok = kept or ok[:1]
    return [p for p, _ in ok], height, straight


def blocking_parts(blueprint: Blueprint, candidate: Candidate, robot: ReachRobot | None = None,
                   geometry: SiteGeometry | None = None) -> set[str]:
    """The parts (other than the candidate's own) whose footprint the base at the
    candidate's station would overlap, were they placed (for deriving G_r edges)."""
    robot = robot or ReachRobot.default()
    geo = geometry or SiteGeometry.of(blueprint)
    base = base_rect(candidate.station, robot)
    return {q for q, r in geo.rects.items() if q != candidate.part_id and rects_overlap(base, r.grown(BASE_MARGIN))}


def sweep_blockers(blueprint: Blueprint, candidate: Candidate, placed: AbstractSet[str],
                   robot: ReachRobot | None = None, geometry: SiteGeometry | None = None) -> set[str]:
    """The parts of ``placed`` that the arm or the carried part of ``candidate`` would strike
    in 3D at every carry height it may take (:func:`sweep_clearance`; empty when it clears
    them), for deriving G_r edges."""
    robot = robot or ReachRobot.default()
    geo = geometry or SiteGeometry.of(blueprint)
    others = sorted(q for q in placed if q != candidate.part_id and q in geo.rects)
    way = sweep_clearance(blueprint, candidate.part_id, robot, candidate.plan, candidate.T_tool_part,
                          candidate.approach, candidate.retreat, others, geo)
    return {q for q, _ in way.blockers if q}


def descendants(blueprint: Blueprint) -> dict[str, set[str]]:
    """Part -> the parts that G_p and G_r order after it (they cannot be placed before it)."""
    succ: dict[str, list[str]] = {p: [] for p in blueprint.ids}
    for u, v in blueprint.gp_edges() + blueprint.gr_edges():
        succ[u].append(v)
    memo: dict[str, set[str]] = {}
    for start in blueprint.ids:
        if start in memo:
            continue
        stack = [(start, iter(succ[start]))]
        seen_on_path = {start}
        acc: dict[str, set[str]] = {start: set()}
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                memo[node] = acc.pop(node)
                seen_on_path.discard(node)
                if stack:
                    acc[stack[-1][0]] |= memo[node] | {node}
                continue
            if nxt in memo:
                acc[node] |= memo[nxt] | {nxt}
            elif nxt not in seen_on_path:
                seen_on_path.add(nxt)
                acc[nxt] = set()
                stack.append((nxt, iter(succ[nxt])))
    return memo


def check_reach(blueprint: Blueprint, robot: ReachRobot | None = None,
                parts: Iterable[str] | None = None, geometry: SiteGeometry | None = None) -> list[Problem]:
    """Every part (or those of ``parts``) that some grasp a handoff may leave cannot place:
    no candidate while every part not ordered after it is in place (the worst case the team
    may meet). Empty when all can be placed. ``geometry``: the blueprint's
    :class:`SiteGeometry` (its plans and sweeps kept for the next call; it depends on the
    parts' poses only, not on G_p or G_r).
    """
    robot = robot or ReachRobot.default()
    geo = geometry or SiteGeometry.of(blueprint)
    after = descendants(blueprint)
    everything = set(blueprint.ids)
    problems: list[Problem] = []
    grasps_of: dict[str, list[np.ndarray]] = {}
    for pid in (blueprint.ids if parts is None else parts):
        ptype = blueprint.part(pid).type
        try:
            grasps = grasps_of.setdefault(ptype, held_grasps(blueprint, ptype, robot.params))
        except ConfigError as exc:
            problems.append(Problem(pid, f"type {ptype!r}: {exc.message}"))
            continue
        placed = everything - after[pid] - {pid}
        for g in grasps:
            if placement_candidates(blueprint, pid, robot, placed, T_tool_part=g, geometry=geo, limit=1):
                continue
            free = placement_candidates(blueprint, pid, robot, frozenset(), T_tool_part=g, geometry=geo)
            if free:
                why = _blocked_reason(blueprint, pid, robot, free, placed, geo)
            else:
                why = _unreachable_reason(blueprint, pid, robot, g, geo)
            problems.append(Problem(pid, why))
            break
    return problems


def _blocked_reason(blueprint: Blueprint, pid: str, robot: ReachRobot, free: Sequence[Candidate],
                    placed: AbstractSet[str], geo: SiteGeometry) -> str:
    """Why every one of the ``free`` candidates of ``pid`` fails once ``placed`` stand: the
    base would stand on a part, or the arm or the carried part would strike one in 3D."""
    others = sorted(q for q in placed if q != pid)
    struck: dict[str, str] = {}
    for c in free:
        if blocking_parts(blueprint, c, robot, geo) & placed:
            continue
        way = sweep_clearance(blueprint, pid, robot, c.plan, c.T_tool_part, c.approach, c.retreat, others, geo)
        for q, stage in way.blockers:
            if q:
                struck.setdefault(q, stage)
    if not struck:
        blockers = sorted(set().union(*(blocking_parts(blueprint, c, robot, geo) for c in free)))
        return (f"every placement station is blocked by parts that may be placed before it "
                f"({', '.join(blockers[:6])}{' ...' if len(blockers) > 6 else ''}); list them in reach_first")
    names = sorted(struck)
    stages = sorted(set(struck.values()))
    return (f"from every placement station the arm or the part it carries would strike a part that may be "
            f"placed before it ({', '.join(names[:6])}{' ...' if len(names) > 6 else ''}; while it "
            f"{', '.join(_STAGE_WORDS.get(st, st) for st in stages)}), at every carry height the arm reaches "
            f"(up to {_max_carry_height(robot):.3f} m); list it in their reach_first")


#: how :func:`_blocked_reason` names the stages of a placement (:mod:`youbotsim.site.sweep`)
_STAGE_WORDS = {
    "raise": "raises the carry pose",
    "drive_in": "drives in",
    "above": "brings the part over its target",
    "carry_empty": "folds the empty arm",
    "retreat": "backs off",
}


def _max_carry_height(robot: ReachRobot) -> float:
    """The highest carry pose the arm reaches, to the millimetre [m] (for messages)."""
    from youbotsim.skills.arm import CARRY_HEIGHT, carry_pose
    from youbotsim.site.sweep import CARRY_HEIGHT_LIMIT

    lo, hi = CARRY_HEIGHT, CARRY_HEIGHT_LIMIT
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        try:
            carry_pose(robot.ik, height=mid)
            lo = mid
        except PlanningError:
            hi = mid
    return lo


def _unreachable_reason(blueprint: Blueprint, pid: str, robot: ReachRobot, grasp: np.ndarray,
                        geo: SiteGeometry) -> str:
    """Why no heading works for ``grasp``: the arm or the keep-outs."""
    part = blueprint.part(pid)
    T_part = pose_matrix(part.pose)
    center = geo.center_of(pid)
    reached = 0
    last = ""
    for Tp, Tt in _tool_poses(T_part, grasp):
        for yaw, _u, _h in _headings(Tt[:3, 3], Tp[:3, 3], part.pose.yaw, center):
            try:
                plan_placement(robot.ik, robot.params, Tp, Tt, yaw)
                reached += 1
            except PlanningError as exc:
                last = str(exc)
    if reached:
        return (f"the arm reaches it from {reached} heading(s), but every such station lies within "
                f"{PART_CLEARANCE:.2f} m of a part (the robots' keep-out)")
    return f"the arm reaches it from no heading ({last})"
