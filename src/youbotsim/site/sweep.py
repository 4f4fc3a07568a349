"""The arm's room in 3D: whether a placement's motions keep the arm, the gripper and the part
it holds clear of the parts already placed, heights included.

The reachability check (:mod:`youbotsim.site.reach`) keeps the robot *centre* out of every
part's keep-out in plan view and the base footprint off every placed part. The arm reaches
beyond that: in the carry pose the tool point is :data:`~youbotsim.skills.arm.CARRY_REACH`
ahead of joint 1 (a third of a metre ahead of the base centre) and a station stands
``place_reach`` behind the grasp point, so the carried part and the fingers pass over the
parts in front of the target. Over a low structure they pass high above; beside a column as
tall as the target they strike it: ``CARRY_HEIGHT`` 0.20 m holds a 40 mm cube at 0.18-0.22 m,
and a 5-high stair's top is at 0.20 m (``generate stairs --seed 11 --steps 6``, 1 + 1: the
right finger struck the top of the 5-high column while the robot drove in to place the top of
its 5-high neighbour, t = 1378 s, and the column fell).

**The sweep** (:func:`sweep_hits`) follows what the place skill
(:class:`~youbotsim.skills.place.PlaceAtPose`) moves, step for step, as oriented boxes: the
robot model's collision geoms (``models/youbot/youbot.xml``: the arm links, the palm, the
fingers and their pads at the held part's finger opening; cylinders as their bounding boxes),
placed by forward kinematics of the very joint trajectories the skill plans (ruckig, the same
limits), and the held part's box (its type's size, in the grasp it is held by). Stages:

- ``raise``: at the approach pose, from the carry pose the robot arrived in to a raised one;
- ``drive_in``: the base from the approach pose to the station, the arm in the carry pose;
- ``above``: the arm from the carry pose to over the target and down to the last stroke's
  start (the usual way: turned at the carry height, then down; the high way: its pitched
  approach and ramp);
- ``carry_empty`` and ``retreat``: after the release, the empty gripper (fingers open) from
  the withdraw pose to the empty carry pose and the base back to the retreat pose, in the
  skill's order (a target near the carry height backs off first).

Not swept: the last vertical stroke onto the target and the lift straight up after the
release (what stands in the palm's and the fingers' way there, the palm rule of
``youbotsim.generate.reach`` orders and the fingers' room, :mod:`youbotsim.site.fingers`,
refuses); the drives on the navigation map to the approach pose and from the retreat pose
(both are turning points whose covering circle keeps ``TURN_MARGIN`` from every part's
footprint, wider than the carry pose reaches: ``tests/test_sweep.py``); picks, handoffs and
recoveries.

**Sampling.** An arm motion is sampled evenly in time and its intervals halved until, for
every box that may come near a part there (its corners at both ends, grown by its step, meet
the part's bounds), no corner moves more than :data:`SAMPLE_STEP` from one sample to the
next; a drive is a translation, tested over halved segments (or cells) with its boxes grown
by the half length in the plane, down to :data:`SAMPLE_STEP`. So a clear sweep keeps the
clearance less :data:`SAMPLE_STEP` between samples.

**Drives.** The navigator plans the drive in and out on its grid (A* through cell centres,
cost-aware shortcuts), and a short drive is not always the straight line: the build area's
zone ends about 0.4 m outside the structure, near the stations, so a path from an approach
pose outside it keeps out as long as it can and enters late, an L (on that stairs trial 5 of
21 drive-ins left the line by 12-75 mm; ``tests/test_navigation.py`` has one 0.17 m off).
Such a path stays between the line and the zone's edge near the station, so a default drive
is swept over the rectangle along its line, as wide to either side as the drive is long (plus
:data:`GRID_MARGIN`); a placement that comes near a placed part there drives the straight
lines instead (``NavGoal.straight``, tracked within a few mm), and those are swept.

**A hit** is a moving box overlapping a placed part's box grown by :data:`SWEEP_CLEARANCE`
(sideways and above) by more than :data:`SLACK`. At the station, parts no higher than the
target are grown sideways only: the arm brings the held part down over its target to the
clearance height the plan chose above it, and a neighbour level with the target (a wall's
next cube, 9 mm away) is what that last stretch passes beside by design.

**The remedy** (:func:`clear_carry`): a carry height raised until the carried part and the
gripper (:meth:`ArmShape.depth_below_tool` below the tool point) clear the tallest part
struck by :data:`SWEEP_CLEARANCE`, as far as the arm reaches (top-down, at ``CARRY_REACH``:
0.241 m), with straight drives; a placement no height clears is dropped, and a part none of
whose placements clears once every part not ordered after it stands is refused up front
(:func:`~youbotsim.site.reach.check_reach`, naming the parts struck and the stage).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

from youbotsim import constants as C
from youbotsim.errors import PlanningError
from youbotsim.motion.ik import ArmIK
from youbotsim.motion.planar import backed_off
from youbotsim.motion.trajectory import ArmLimits, plan_joint_trajectory
from youbotsim.skills.arm import CARRY_HEIGHT, carry_pose, translate
from youbotsim.skills.params import SkillParams
from youbotsim.skills.place_plan import PlacementPlan, reach

FloatArray = NDArray[np.float64]

#: the moving robot and the part it carries keep this far from a placed part, sideways and
#: above [m]: the palm rule's clearance (``youbotsim.generate.reach.PALM_CLEARANCE``: the
#: placement error of a few mm plus the localization noise), here also the arm's tracking
#: (0.2-0.3 deg at the joints, ~2 mm at the tool) and a straight drive's (< 3 mm measured)
SWEEP_CLEARANCE = 0.01
#: overlap below which a touch is not counted [m] (as :data:`youbotsim.site.fingers.SLACK`)
SLACK = 0.001
#: a swept box moves at most this far between two samples [m]: a point it passes between two
#: samples lies within this of where it was at one of them, so at least half the clearance
#: is kept between the samples
SAMPLE_STEP = 0.5 * SWEEP_CLEARANCE
#: half a cell of the navigation map (its resolution,
#: :data:`youbotsim.site.reach.MAP_RESOLUTION`, 0.05 m): how far the centres of the cells a
#: grid path passes lie from the points of the region it keeps to [m]
GRID_MARGIN = 0.025
#: a placement is dropped when its carry pose would have to rise above this [m] (no part of a
#: blueprint can stand higher than the arm reaches it anyway; a bound for the search)
CARRY_HEIGHT_LIMIT = 0.6

@dataclass(frozen=True)
class PartBox:
    """A placed part's collision box: centre [m], rotation (box axes as columns), half
    extents [m], and its top [m]."""

    centre: FloatArray
    R: FloatArray
    half: FloatArray
    top: float


def part_box_of(blueprint, part_id: str) -> PartBox:
    """The blueprint box of ``part_id`` (its type's size at its pose)."""
    from youbotsim.skills.arm import pose_matrix

    part = blueprint.part(part_id)
    T = pose_matrix(part.pose)
    half = 0.5 * np.asarray(blueprint.type_of(part_id).size, dtype=float)
    top = float(T[2, 3] + np.abs(T[2, :3]) @ half)
    return PartBox(T[:3, 3].copy(), T[:3, :3].copy(), half, top)


#: the eight corners of a unit box (signs)
_SIGNS = np.array([[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)])


def _corners(c: FloatArray, R: FloatArray, h: FloatArray) -> FloatArray:
    """The corners (n x 8 x 3) of boxes (centres n x 3, rotations n x 3 x 3, halves n x 3)."""
    return c[:, None, :] + np.einsum("nij,nkj->nki", R, _SIGNS[None] * h[:, None, :])



def _below(m: mujoco.MjModel, body: int, root: int) -> bool:
    """Whether ``body`` is ``root`` or hangs below it in ``m``'s kinematic tree."""
    while body > 0:
        if body == root:
            return True
        body = int(m.body_parentid[body])
    return False

class ArmShape:
    """The moving collision geometry of one robot for a part of one grip width, from the robot
    model: every collision geom of the arm (``arm_link_0`` down to the fingers' pads; the base
    footprint is the plan-view check's), cylinders and capsules as their bounding boxes.

    Args:
        grip_width: the part's grip width [m] (the finger mounts, as the scene sets them).
    """

    def __init__(self, grip_width: float) -> None:
        from youbotsim.physics.robot_geometry import default_robot

        m = default_robot().make_spec(float(grip_width)).compile()
        self.model = m
        self.data = mujoco.MjData(m)
        jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        self._arm_q = np.array([m.jnt_qposadr[jid(n)] for n in C.ARM_JOINTS])
        self._base_q = np.array([m.jnt_qposadr[jid(n)] for n in C.BASE_JOINTS])
        self._finger_q = np.array([m.jnt_qposadr[jid(n)] for n in C.FINGER_JOINTS])
        f = jid(C.FINGER_JOINTS[0])
        #: finger joint when the pads rest on a part of the grip width (the mounts are
        #: ``MOUNT_GAP_UNDERSIZE`` narrower), and fully open [m]
        from youbotsim.physics.robot import MOUNT_GAP_UNDERSIZE

        self.finger_hold = 0.5 * MOUNT_GAP_UNDERSIZE
        self.finger_open = float(m.jnt_range[f][1])
        arm_root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, C.ARM_BODIES[0])

        geoms, half = [], []
        for g in range(m.ngeom):
            if not (m.geom_contype[g] or m.geom_conaffinity[g]) or not _below(m, int(m.geom_bodyid[g]), arm_root):
                continue
            s = m.geom_size[g]
            t = int(m.geom_type[g])
            if t == int(mujoco.mjtGeom.mjGEOM_BOX):
                h = s[:3]
            elif t == int(mujoco.mjtGeom.mjGEOM_CYLINDER):
                h = (s[0], s[0], s[1])
            elif t == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
                h = (s[0], s[0], s[1] + s[0])
            else:  # spheres, ellipsoids, meshes: the bounding sphere's cube
                r = float(m.geom_rbound[g])
                h = (r, r, r)
            geoms.append(g)
            half.append(np.asarray(h, dtype=float))
        self.geoms = np.array(geoms, dtype=int)
        self.half = np.array(half, dtype=float)
        self._tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, C.PINCH_SITE)
        self._arm_jnt = np.array([jid(n) for n in C.ARM_JOINTS])
        # the gripper: what joint 5 turns (the palm, the fingers and their pads)
        wrist_body = int(m.jnt_bodyid[self._arm_jnt[4]])
        self.gripper = np.array([_below(m, int(m.geom_bodyid[g]), wrist_body) for g in self.geoms], dtype=bool)

    def boxes(self, q_arm: Sequence[float], base: Sequence[float], fingers: float
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(centres, rotations, half extents) of the arm's boxes and ``T_world_tool``, for arm
        joints ``q_arm`` [rad], base pose (x [m], y [m], yaw [rad]) and finger joint [m]."""
        d = self.data
        d.qpos[self._arm_q] = q_arm
        d.qpos[self._base_q] = base
        d.qpos[self._finger_q] = fingers
        mujoco.mj_kinematics(self.model, d)
        g = self.geoms
        T = np.empty((4, 4))
        T[:3, :3] = d.site_xmat[self._tool].reshape(3, 3)
        T[:3, 3] = d.site_xpos[self._tool]
        T[3] = (0.0, 0.0, 0.0, 1.0)
        return d.geom_xpos[g], d.geom_xmat[g].reshape(-1, 3, 3), self.half, T

    def depth_below_tool(self, q_carry: Sequence[float], held: "Held | None") -> float:
        """How far the lowest point of the gripper (what joint 5 turns) and the held part lies
        below the tool point in the carry pose ``q_carry`` [m] (>= 0)."""
        c, R, h, T = self.boxes(q_carry, (0.0, 0.0, 0.0), self.finger_hold if held else self.finger_open)
        c, R, h = c[self.gripper], R[self.gripper], h[self.gripper]
        if held is not None:
            hc, hR, hh = held.box(T)
            c, R, h = np.vstack([c, hc[None]]), np.concatenate([R, hR[None]]), np.vstack([h, hh[None]])
        low = c[:, 2] - np.einsum("nj,nj->n", np.abs(R[:, 2, :]), h)
        return max(0.0, float(T[2, 3] - low.min()))


@functools.lru_cache(maxsize=8)
def arm_shape(grip_width: float) -> ArmShape:
    """The :class:`ArmShape` for ``grip_width`` [m] (compiled once)."""
    return ArmShape(grip_width)


@dataclass(frozen=True)
class Held:
    """The held part: its grasp (``T_tool_part``) and its type's full size [m]."""

    T_tool_part: FloatArray
    size: tuple[float, float, float]

    def box(self, T_world_tool: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        T = T_world_tool @ self.T_tool_part
        return T[:3, 3].copy(), T[:3, :3].copy(), 0.5 * np.asarray(self.size, dtype=float)


def _overlaps(c1: FloatArray, R1: FloatArray, h1: FloatArray, c2: FloatArray, R2: FloatArray,
              h2: FloatArray, slack: float) -> NDArray[np.bool_]:
    """Pairwise (row i of the first set with row i of the second) whether two oriented boxes
    (centres n x 3, rotations n x 3 x 3 with the box axes as columns, half extents n x 3)
    overlap by more than ``slack`` along every separating axis (the 15 axes of the
    separating-axis test, written in the first box's frame)."""
    C = np.einsum("nki,nkj->nij", R1, R2)  # R1^T R2
    A = np.abs(C) + 1e-12
    t = np.einsum("nki,nk->ni", R1, c2 - c1)  # the centre offset in box 1's frame
    # box 1's axes, then box 2's
    sep = np.any(np.abs(t) > h1 + np.einsum("nij,nj->ni", A, h2) - slack, axis=1)
    if sep.all():
        return ~sep
    tb = np.einsum("nij,ni->nj", C, t)
    sep |= np.any(np.abs(tb) > np.einsum("nij,ni->nj", A, h1) + h2 - slack, axis=1)
    # the nine cross axes a_i x b_j (rows i, columns j), unnormalized: length sqrt(1 - C_ij^2)
    I1, I2 = _NEXT, _NEXT2
    ra = h1[:, I1][:, :, None] * A[:, I2, :] + h1[:, I2][:, :, None] * A[:, I1, :]
    rb = h2[:, I1][:, None, :] * A[:, :, I2] + h2[:, I2][:, None, :] * A[:, :, I1]
    d = np.abs(t[:, I2][:, :, None] * C[:, I1, :] - t[:, I1][:, :, None] * C[:, I2, :])
    length = np.sqrt(np.clip(1.0 - C * C, 0.0, 1.0))
    sep |= np.any((length > 1e-6) & (d > ra + rb - slack * length), axis=(1, 2))
    return ~sep


#: the next and the one after of each axis index (cross products of the axes)
_NEXT = np.array([1, 2, 0])
_NEXT2 = np.array([2, 0, 1])


class _Sweep:
    """Sweeps a placement's stages (see :func:`sweep_hits`) against parts, keeping the first
    stage that strikes each.

    Every test is of an *interval* of a motion: the boxes at its start, grown by how far any
    of their points can move over it (a drive: the distance; an arm motion:
    ``sum_i |dq_i| levers[k, i]``, :attr:`ArmShape.levers`). An interval whose grown boxes
    strike no part (grown by the clearance) is clear; one that strikes is halved until its
    boxes move at most :data:`SAMPLE_STEP`, and then counts as a strike. So a strike means a
    box comes within the clearance of the part, give or take :data:`SAMPLE_STEP`, and a
    clear sweep keeps the clearance.
    """

    def __init__(self, shape: ArmShape, ik: ArmIK, params: SkillParams, parts: Mapping[str, PartBox],
                 target_top: float) -> None:
        from youbotsim.blueprint.geometry import TOLERANCE

        self.shape, self.ik = shape, ik
        lim = ArmLimits()
        sc = params.arm_speed_scale
        self.limits = ArmLimits(lim.max_velocity * sc, lim.max_acceleration * sc, lim.max_jerk * sc)
        self.ids = list(parts)
        pb = [parts[q] for q in self.ids]
        n = len(pb)
        self.centre = np.array([b.centre for b in pb]).reshape(n, 3)
        self.R = np.array([b.R for b in pb]).reshape(n, 3, 3)
        # grown sideways and above by the clearance (along each box's own axes: the one
        # nearest vertical takes the vertical growth); at the station, parts no higher than
        # the target sideways only (module doc)
        half = {}
        for kind in ("drive", "arm"):
            rows = []
            for b in pb:
                g = np.full(3, SWEEP_CLEARANCE)
                if kind == "arm" and not b.top > target_top + TOLERANCE:
                    g[int(np.argmax(np.abs(b.R[2, :])))] = 0.0
                rows.append(b.half + g)
            half[kind] = np.array(rows).reshape(n, 3)
        self.half = half
        self.ext = {k: np.einsum("nij,nj->ni", np.abs(self.R), v) for k, v in half.items()}
        self.hits: dict[str, str] = {}
        #: per part: not struck yet
        self.open = np.ones(n, dtype=bool)

    def _meets(self, lo: FloatArray, hi: FloatArray) -> NDArray[np.bool_]:
        """Per box of bounds ``lo``, ``hi`` (n x 3): whether they meet the bounds of a part not
        struck yet, grown by the clearance."""
        pc, pe = self.centre[self.open], self.ext["drive"][self.open]
        return np.any(np.all((pc - pe <= hi[:, None, :]) & (pc + pe >= lo[:, None, :]), axis=2), axis=1)

    def _strikes(self, kind: str, c: FloatArray, R: FloatArray, h: FloatArray, grow: FloatArray,
                 flat: bool = False) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """(box index, part index) pairs of boxes (each grown by ``grow``: in every direction,
        or ``flat`` in the horizontal plane only) striking parts not struck yet."""
        open_ = self.open
        if not open_.any():
            return np.empty(0, np.intp), np.empty(0, np.intp)
        if flat:  # a disc of radius grow about each box fits in the box grown by the
            # horizontal length of each of its axes times grow
            hg = h + grow[:, None] * np.sqrt(np.clip(1.0 - R[:, 2, :] ** 2, 0.0, 1.0))
        else:
            hg = h + grow[:, None]
        bext = np.einsum("nij,nj->ni", np.abs(R), hg)
        pc, pe = self.centre, self.ext[kind]
        near = np.all(np.abs(c[:, None, :] - pc[None, :, :]) <= bext[:, None, :] + pe[None, :, :], axis=2)
        near &= open_[None, :]
        bi, pi = np.nonzero(near)
        if not len(bi):
            return bi, pi
        hit = _overlaps(c[bi], R[bi], hg[bi], pc[pi], self.R[pi], self.half[kind][pi], SLACK)
        return bi[hit], pi[hit]

    def _strike(self, name: str, parts: NDArray[np.intp]) -> None:
        for q in parts.tolist():
            self.hits.setdefault(self.ids[q], name)
            self.open[q] = False

    @staticmethod
    def _with_held(c, R, h, T, held: Held | None):
        """The arm's boxes (copied) and the held part's."""
        if held is None:
            return c.copy(), R.copy(), h
        hc, hR, hh = held.box(T)
        return (np.concatenate([c, hc[None]]), np.concatenate([R, hR[None]]), np.concatenate([h, hh[None]]))

    def drive(self, name: str, q_arm: FloatArray, start: Sequence[float], end: Sequence[float],
              held: Held | None, straight: bool) -> None:
        """The base from ``start`` to ``end`` at ``start``'s heading, the arm at ``q_arm``:
        along the straight line, or (the grid path, module doc) anywhere in the rectangle along
        it from :data:`GRID_MARGIN` before ``start`` to as far beyond ``end``, and as far to
        either side as the drive is long plus :data:`GRID_MARGIN`."""
        fingers = self.shape.finger_hold if held else self.shape.finger_open
        c0, R, h, T = self.shape.boxes(q_arm, (0.0, 0.0, float(start[2])), fingers)
        c0, R, h = self._with_held(c0, R, h, T, held)
        a = np.asarray(start[:2], dtype=float)
        b = np.asarray(end[:2], dtype=float)
        n = len(c0)
        length = float(np.linalg.norm(b - a))
        along = (b - a) / length if length > 0.0 else np.array([math.cos(float(start[2])), math.sin(float(start[2]))])
        frame = np.array([along, [-along[1], along[0]]])  # rows: along, across
        # cells in the drive's frame (u along from start, v across), halved along their longer
        # side while they may strike a part, all of one level at once
        if straight:
            cells = [(np.array([0.0, 0.0]), np.array([length, 0.0]))]
        else:
            side = length + GRID_MARGIN
            cells = [(np.array([-GRID_MARGIN, -side]), np.array([length + GRID_MARGIN, side]))]
        while cells:
            mids = np.array([0.5 * (p + q) for p, q in cells])
            radii = np.array([0.5 * float(np.linalg.norm(q - p)) for p, q in cells])
            off = np.column_stack([a[None, :] + mids @ frame, np.zeros(len(cells))])
            c = (c0[None, :, :] + off[:, None, :]).reshape(-1, 3)
            bi, _ = self._strikes("drive", c, np.tile(R, (len(cells), 1, 1)), np.tile(h, (len(cells), 1)),
                                  np.repeat(radii, n), flat=True)
            nxt, leaves = [], []
            for k in np.unique(bi // n).tolist():
                p, q = cells[k]
                if radii[k] > SAMPLE_STEP:
                    j = int(np.argmax(q - p))
                    m1, m2 = q.copy(), p.copy()
                    m1[j] = m2[j] = mids[k][j]
                    nxt += [(p, m1), (m2, q)]
                else:  # a sample at the middle (no point of the cell is farther than r from it)
                    leaves.append(k)
            if leaves:
                c = (c0[None, :, :] + off[leaves][:, None, :]).reshape(-1, 3)
                m = len(leaves)
                self._strike(name, self._strikes("drive", c, np.tile(R, (m, 1, 1)), np.tile(h, (m, 1)),
                                                 np.zeros(m * n))[1])
            cells = nxt

    def arm(self, name: str, q_from: FloatArray, waypoints: Sequence[FloatArray], base: Sequence[float],
            held: Held | None) -> None:
        """The arm along the jerk-limited joint trajectory the skill plans (``MoveArm``),
        sampled even in time and intervals halved until no corner of a box moves more than
        :data:`SAMPLE_STEP` from one sample to the next (over such a step a point of the arm
        stays within a hundredth of a millimetre of the chord: the curvature of the paths is
        that of the links, centimetres and more), then every sample against the parts."""
        ik = self.ik
        traj = plan_joint_trajectory(np.clip(q_from, ik.q_min, ik.q_max), list(waypoints), q_min=ik.q_min,
                                     q_max=ik.q_max, limits=self.limits)
        shape = self.shape
        fingers = shape.finger_hold if held else shape.finger_open
        samples: dict[float, tuple[FloatArray, ...]] = {}

        def at(t: float) -> tuple[FloatArray, ...]:
            if t not in samples:
                c, R, h, T = shape.boxes(traj.sample(t)[0], base, fingers)
                c, R, h = self._with_held(c, R, h, T, held)
                samples[t] = (c, R, h, _corners(c, R, h))
            return samples[t]

        times = np.linspace(traj.t_start, traj.t_end, 9).tolist()
        for _ in range(16):
            corners = np.array([at(t)[3] for t in times])  # samples x boxes x 8 x 3
            step = np.linalg.norm(np.diff(corners, axis=0), axis=3).max(axis=2)  # intervals x boxes
            # only a box that may come near a part across an interval needs fine steps there:
            # its corners at both ends, grown by its step, meet the parts' bounds
            both = np.concatenate([corners[:-1], corners[1:]], axis=2)  # intervals x boxes x 16 x 3
            m, n = step.shape
            near = self._meets((both.min(axis=2) - step[:, :, None]).reshape(-1, 3),
                               (both.max(axis=2) + step[:, :, None]).reshape(-1, 3)).reshape(m, n)
            if not near.any():
                return
            wide = np.nonzero(np.where(near, step, 0.0).max(axis=1) > SAMPLE_STEP)[0]
            if not len(wide):
                break
            times = sorted(times + [0.5 * (times[k] + times[k + 1]) for k in wide.tolist()])
        # every sample at an end of an interval near a part, its boxes near on either side
        use = np.zeros((len(times), near.shape[1]), dtype=bool)
        use[:-1] |= near
        use[1:] |= near
        cs, Rs, hs = [], [], []
        for k, t in enumerate(times):
            if use[k].any():
                c, R, h, _ = at(t)
                cs.append(c[use[k]]), Rs.append(R[use[k]]), hs.append(h[use[k]])
        c, R, h = np.concatenate(cs), np.concatenate(Rs), np.concatenate(hs)
        _, pi = self._strikes("arm", c, R, h, np.zeros(len(c)))
        self._strike(name, pi)


def sweep_hits(shape: ArmShape, ik: ArmIK, params: SkillParams, plan: PlacementPlan, held: Held,
               approach: Sequence[float] | None, retreat: Sequence[float] | None,
               parts: Mapping[str, PartBox], target_top: float, carry_height: float | None = None,
               straight: bool = False) -> dict[str, str]:
    """The parts of ``parts`` that placing ``held`` by ``plan`` strikes, each with the first
    stage (module doc) that strikes it: driving in from ``approach`` and backing off to
    ``retreat`` (``None``: straight back by ``PLACE_APPROACH`` / ``retreat_distance``), the
    carry pose at ``carry_height`` [m] (``None``: :data:`~youbotsim.skills.arm.CARRY_HEIGHT`),
    the drives ``straight`` or on the grid; ``target_top``: the top of the part placed [m].
    What a part is struck by does not depend on the other parts (so the hits against every
    part can be kept and narrowed to those placed).

    Mirrors :class:`~youbotsim.skills.place.PlaceAtPose` step for step.

    Raises:
        PlanningError: a pose of it is out of the arm's reach.
    """
    from youbotsim.site.reach import PLACE_APPROACH

    if not parts:
        return {}
    p = params
    h = CARRY_HEIGHT if carry_height is None else float(carry_height)
    station = plan.station
    A = tuple(approach) if approach is not None else backed_off(station, PLACE_APPROACH)
    Rt = tuple(retreat) if retreat is not None else backed_off(station, p.retreat_distance)
    sw = _Sweep(shape, ik, p, parts, target_top)
    _stages(sw, ik, p, plan, held, A, Rt, station, h, carry_height, straight)
    return sw.hits


def _stages(sw: _Sweep, ik: ArmIK, p: SkillParams, plan: PlacementPlan, held: Held, A: Sequence[float],
            Rt: Sequence[float], station: Sequence[float], h: float, carry_height: float | None,
            straight: bool) -> None:
    """The stages of :func:`sweep_hits`, in the skill's order."""
    from youbotsim.skills.place import CARRY_CLEARANCE

    T = plan.T_world_tool
    if not plan.high:
        q_carry = carry_pose(ik, held.T_tool_part, height=h)
        if carry_height is not None and h != CARRY_HEIGHT:
            sw.arm("raise", carry_pose(ik, held.T_tool_part), [q_carry], A, held)
        sw.drive("drive_in", q_carry, A, station, held, straight)
        T_clear = translate(T, (0, 0, plan.clearance))
        T_high = T_clear.copy()
        T_high[2, 3] = max(T_clear[2, 3], h)
        q_high = reach(ik, T_high, station)  # as solve_tool seeds them (nearest HOME_ARM)
        q_clear = reach(ik, T_clear, station)
        sw.arm("above", q_carry, [q_high, q_clear], station, held)
        q_up = reach(ik, plan.withdraw[0], station, q_clear)
        back_first = float(T[2, 3]) + CARRY_CLEARANCE > h
    else:
        q_carry = reach(ik, plan.approach[0], station)
        sw.drive("drive_in", q_carry, A, station, held, straight)
        path, q = [], q_carry
        for Tw in plan.approach[1:]:
            q = reach(ik, Tw, station, q)
            path.append(q)
        sw.arm("above", q_carry, path, station, held)
        q = path[-1]
        for Tw in plan.withdraw:
            q = reach(ik, Tw, station, q)
        q_up = q
        back_first = True
    q_empty = carry_pose(ik, height=h)
    if p.retreat_distance <= 0.0:
        sw.arm("carry_empty", q_up, [q_empty], station, None)
    elif back_first:
        sw.drive("retreat", q_up, station, Rt, None, straight)
        sw.arm("carry_empty", q_up, [q_empty], Rt, None)
    else:
        sw.arm("carry_empty", q_up, [q_empty], station, None)
        sw.drive("retreat", q_empty, station, Rt, None, straight)


@dataclass(frozen=True)
class Clearance:
    """How a placement clears the placed parts in 3D.

    Attributes:
        carry_height: the carry pose's height [m] (``None``: the default
            :data:`~youbotsim.skills.arm.CARRY_HEIGHT`).
        straight: the drives in and out go along their straight lines (not the grid path).
        blockers: when it does not clear: the placed parts struck at the highest carry pose
            tried, each with the stage (empty when it clears).
    """

    carry_height: float | None
    straight: bool
    blockers: tuple[tuple[str, str], ...] = ()

    @property
    def clear(self) -> bool:
        return not self.blockers


def clear_carry(shape: ArmShape, ik: ArmIK, params: SkillParams, plan: PlacementPlan, held: Held,
                approach: Sequence[float] | None, retreat: Sequence[float] | None,
                parts: Mapping[str, PartBox], placed: Iterable[str], target_top: float,
                cache: dict | None = None, key: tuple = ()) -> Clearance:
    """The way ``plan`` clears the ``placed`` parts (module doc): unchanged when the default
    carry pose and the grid drives clear them; else straight drives at the lowest carry height
    that clears them (raised over the parts struck); blocked when none does.

    ``parts``: every other part's box. Each sweep is kept in ``cache`` under ``key`` with the
    parts it was swept against, and serves any set of placed parts among them (what strikes
    a part does not depend on the others): the reachability check asks about ever smaller
    sets.
    """
    placed = sorted(q for q in placed if q in parts)
    if not placed:
        return Clearance(None, False)
    cache = {} if cache is None else cache
    chosen = frozenset(placed)

    def hits(height: float | None, straight: bool) -> dict[str, str] | None:
        k = ("sweep",) + key + (None if height is None else round(height, 6), straight)
        entry = cache.get(k)
        if entry is None or not chosen <= entry[0]:
            against = chosen | (entry[0] if entry is not None else frozenset())
            try:
                found: dict[str, str] | None = sweep_hits(shape, ik, params, plan, held, approach, retreat,
                                                          {q: parts[q] for q in sorted(against)}, target_top,
                                                          height, straight)
            except PlanningError:
                found = None
            cache[k] = entry = (against, found)
        return None if entry[1] is None else {q: st for q, st in entry[1].items() if q in chosen}

    depth_key = ("depth",) + key
    if depth_key not in cache:
        q_carry = reach(ik, plan.approach[0], plan.station) if plan.high else carry_pose(ik, held.T_tool_part)
        cache[depth_key] = shape.depth_below_tool(q_carry, held)
    depth = cache[depth_key]

    def need(struck: Mapping[str, str]) -> float:
        """The carry height that takes the carried part over every part struck [m]."""
        return max(parts[q].top for q in struck) + SWEEP_CLEARANCE + depth

    grid = hits(None, False)
    if grid is None:
        return Clearance(None, False, (("", "out of the arm's reach"),))
    if not grid:
        return Clearance(None, False)
    at_station = {q: st for q, st in grid.items() if st not in ("drive_in", "retreat")}
    if plan.high or (at_station and need(at_station) <= CARRY_HEIGHT + 1e-9):
        # struck at the station, lower than the carry pose (or the high way, whose carry pose
        # is its own): neither a straight drive nor a higher carry helps that
        line = hits(None, True) if not at_station else grid
        struck = {} if line is None else dict(at_station or line)
        if not struck:
            return Clearance(None, True)
        return Clearance(None, True, tuple(sorted(struck.items())))
    height: float | None = None
    struck: dict[str, str] = {}
    for _ in range(len(placed) + 1):
        line = hits(height, True)
        if line is None:
            break
        struck = line
        if not struck:
            return Clearance(height, True)
        now = CARRY_HEIGHT if height is None else height
        if need(struck) <= now + 1e-9 or need(struck) > CARRY_HEIGHT_LIMIT:
            break  # raising does not help what is struck (or not that far)
        height = math.ceil(need(struck) * 1e3) / 1e3  # whole millimetres: one sweep per height
    return Clearance(height, True, tuple(sorted(struck.items())) or (("", "out of the arm's reach"),))


__all__ = [
    "SWEEP_CLEARANCE", "ArmShape", "Clearance", "Held", "PartBox", "arm_shape", "clear_carry",
    "part_box_of", "sweep_hits",
]
