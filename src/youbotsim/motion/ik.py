"""Arm inverse kinematics with mink on a reduced model of one youBot, plus an exact analytic
solution of the 5-DoF arm and forward kinematics from the robot's own knowledge.

**The reduced model.** Each robot solves IK on ``models/youbot/youbot.xml`` compiled alone
(nq = nv = 10: base x, y, yaw, five arm joints, two fingers), never on the world model with
other robots and free parts. Its base joints hold the robot's world base pose
``(x, y, yaw)`` = the planar pose of ``base_footprint`` (the base marker sits above its
centre, so a localization fix gives it directly; see :func:`base_pose_from_fix`). With
``lock_base=True`` (the default) the base DOFs carry a high-cost ``DampingTask`` and are also
reset to the given pose after every step, so only the arm moves; with ``lock_base=False`` the
same solve also places the base.

**Five-DoF targets.** Joints 2-4 are parallel, so the arm after joint 1 is a planar 3-link
chain in the vertical plane of joint 1; the tool's approach axis (``pinch_site`` z) always
lies in that plane, and joint 5 turns the fingers about the approach axis. A top-down grasp
(approach straight down) is therefore possible at any reachable point with any finger yaw.
:func:`tool_target` builds targets that respect this: the approach is tilted by ``pitch`` from
vertical only within the plane through the joint-1 axis and the target, and the fingers close
across the grasped part's y axis (the part's ``yaw``; a yaw and yaw + pi are the same grasp and
the solver takes the one joint 5 reaches best).

**Conventions.** Zero is the straight-up candle pose (singular: the posture task pulls towards
the bent :data:`HOME_ARM`); joint 1 turns about -z, joints 2-4 about the link y axes (positive
leans forward), joint 5 about -z of link 5. The tool frame is ``pinch_site``: z along the
approach (out of the palm), y the fingers' closing axis.

Positions [m], angles [rad], times [s].
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.errors import ConfigError, PlanningError
from youbotsim.motion.planar import wrap_angle
from youbotsim.motion.trajectory import plan_segment
from youbotsim.physics.localization import Fix

FloatArray = NDArray[np.float64]

#: the robot-only model ``models/youbot/youbot.xml``, as the package finds it.
YOUBOT_XML = assets.youbot_xml()

#: Bent home / posture configuration of the arm [rad] (the ``home`` keyframe of scene.xml).
HOME_ARM = np.array([0.0, -0.2, 1.3, 1.6, 0.0])


def yaw_rotation(yaw: float) -> FloatArray:
    """Rotation matrix about world z by ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform(R: ArrayLike, p: ArrayLike) -> FloatArray:
    """Homogeneous 4x4 transform from a rotation matrix and a translation."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(p, dtype=float)
    return T


def base_pose_from_fix(fix: Fix) -> FloatArray:
    """World base pose (x [m], y [m], yaw [rad]) of ``base_footprint`` from a localization fix
    (the base marker sits on the base centre line, so its planar pose is the base pose)."""
    return fix.base_planar


def rotation_error(R_a: ArrayLike, R_b: ArrayLike) -> float:
    """Angle of the rotation between two rotation matrices [rad]."""
    R = np.asarray(R_a, dtype=float).T @ np.asarray(R_b, dtype=float)
    return float(math.acos(min(1.0, max(-1.0, 0.5 * (np.trace(R) - 1.0)))))


@dataclass(frozen=True)
class IKParams:
    """Parameters of the mink solve.

    Attributes:
        position_cost: FrameTask position cost [1/m].
        orientation_cost: FrameTask orientation cost [1/rad].
        posture_cost: PostureTask cost on the arm joints (towards :data:`HOME_ARM`).
        base_lock_cost: DampingTask cost on the base DOFs (and fingers) when the base is locked.
        base_free_cost: DampingTask cost on the base DOFs when the solve may move the base.
        lm_damping: Levenberg-Marquardt damping of the frame task.
        dt: integration step of the iterative solve [s] (scales the step only).
        max_iterations: iteration cap.
        position_tolerance: convergence (and success) tolerance on the tool position [m].
        orientation_tolerance: convergence (and success) tolerance on the orientation [rad].
        solver: QP solver name for ``mink.solve_ik``.
    """

    position_cost: float = 1.0
    orientation_cost: float = 0.5
    posture_cost: float = 1e-3
    base_lock_cost: float = 1e3
    base_free_cost: float = 1e-2
    lm_damping: float = 1e-4
    dt: float = 0.1
    max_iterations: int = 60
    position_tolerance: float = 1e-3
    orientation_tolerance: float = math.radians(1.0)
    solver: str = "daqp"


@dataclass(frozen=True)
class IKResult:
    """Outcome of one IK solve.

    Attributes:
        q_arm: arm joint angles (5,) [rad], within the joint ranges.
        base_pose: base pose (x, y, yaw) used or found [m, m, rad].
        T_world_tool: the tool pose the solution reaches.
        position_error: distance from the target position [m].
        orientation_error: angle from the target orientation [rad].
        approach_error: angle between the reached and the target approach axes [rad].
        iterations: mink iterations (0 when the analytic seed was already exact).
        solve_time: wall time of the solve [s].
        success: both errors within the tolerances.
    """

    q_arm: FloatArray
    base_pose: FloatArray
    T_world_tool: FloatArray
    position_error: float
    orientation_error: float
    approach_error: float
    iterations: int
    solve_time: float
    success: bool


@dataclass
class _Geometry:
    """Planar-chain numbers read from the compiled model (base frame, candle pose)."""

    j1_xy: FloatArray  # joint-1 axis in the base_footprint frame
    a1: float  # joint 2 ahead of the joint-1 axis
    z2: float  # joint-2 height above the floor
    l2: float  # J2 -> J3
    l3: float  # J3 -> J4
    l4: float  # J4 -> tool point
    q_min: FloatArray = field(default_factory=lambda: np.zeros(5))
    q_max: FloatArray = field(default_factory=lambda: np.zeros(5))


class ArmKinematics:
    """Forward and analytic inverse kinematics of one youBot on its own reduced model.

    Args:
        xml_path: the robot-only MJCF (default ``models/youbot/youbot.xml``).
        model: an already compiled robot-only model (instead of ``xml_path``).
    """

    def __init__(self, xml_path: str | Path = YOUBOT_XML, model: mujoco.MjModel | None = None):
        if model is None:
            path = Path(xml_path)
            if not path.is_file():
                raise ConfigError("ArmKinematics", "xml_path", f"no robot model at {path}")
            model = mujoco.MjModel.from_xml_path(str(path))
        self.model = model
        self.data = mujoco.MjData(model)
        m = model
        self._base_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in C.BASE_JOINTS])
        self._base_v = np.array([m.jnt_dofadr[m.joint(n).id] for n in C.BASE_JOINTS])
        self._arm_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in C.ARM_JOINTS])
        self._arm_v = np.array([m.jnt_dofadr[m.joint(n).id] for n in C.ARM_JOINTS])
        self._finger_v = np.array([m.jnt_dofadr[m.joint(n).id] for n in C.FINGER_JOINTS])
        self._finger_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in C.FINGER_JOINTS])
        self.q_min = np.array([m.jnt_range[m.joint(n).id][0] for n in C.ARM_JOINTS])
        self.q_max = np.array([m.jnt_range[m.joint(n).id][1] for n in C.ARM_JOINTS])
        self._tool_site = m.site(C.PINCH_SITE).id
        self._marker_site = m.site(C.ARM_MARKER_SITE).id
        self.geometry = self._read_geometry()

    # --- configuration vectors --------------------------------------------------------

    def full_q(self, q_arm: ArrayLike, base_pose: ArrayLike, fingers: float = 0.0) -> FloatArray:
        """The reduced model's qpos for an arm configuration and a base pose."""
        q = np.zeros(self.model.nq)
        q[self._base_q] = np.asarray(base_pose, dtype=float)
        q[self._arm_q] = np.asarray(q_arm, dtype=float)
        q[self._finger_q] = fingers
        return q

    def arm_of(self, q_full: ArrayLike) -> FloatArray:
        """The arm joints (5,) of a reduced-model qpos."""
        return np.asarray(q_full, dtype=float)[self._arm_q].copy()

    def base_of(self, q_full: ArrayLike) -> FloatArray:
        """The base pose (3,) of a reduced-model qpos."""
        return np.asarray(q_full, dtype=float)[self._base_q].copy()

    def within_limits(self, q_arm: ArrayLike, tol: float = 1e-9) -> bool:
        """Whether ``q_arm`` lies in the joint ranges."""
        q = np.asarray(q_arm, dtype=float)
        return bool(np.all(q >= self.q_min - tol) and np.all(q <= self.q_max + tol))

    # --- forward kinematics -----------------------------------------------------------

    def site_pose(self, site: str | int, q_arm: ArrayLike, base_pose: ArrayLike) -> FloatArray:
        """World pose (4x4) of a site of the robot for arm joints and base pose."""
        d = self.data
        d.qpos[:] = self.full_q(q_arm, base_pose)
        mujoco.mj_kinematics(self.model, d)
        sid = site if isinstance(site, int) else self.model.site(site).id
        return transform(d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid])

    def tool_pose(self, q_arm: ArrayLike, base_pose: ArrayLike) -> FloatArray:
        """``T_world_tool``: world pose of ``pinch_site`` (the tool point between the pads)."""
        return self.site_pose(self._tool_site, q_arm, base_pose)

    def arm_marker_position(self, q_arm: ArrayLike, base_pose: ArrayLike) -> FloatArray:
        """World position of the arm marker (what localization tracks on the palm) [m]."""
        return self.site_pose(self._marker_site, q_arm, base_pose)[:3, 3].copy()

    def grasp_point(
        self, q_arm: ArrayLike, base_pose: ArrayLike, T_tool_grasp: ArrayLike | None = None
    ) -> FloatArray:
        """Where a held part's grasp point is, from the robot's own knowledge.

        The handoff giver's computation (paper §VI-C): forward kinematics of its own model
        from its joint readings and its localized base pose. With the part grasped at its
        ``grasp_site``, that site coincides with the tool point; ``T_tool_grasp`` adds a known
        offset of the grasp within the fingers.

        Returns:
            ``T_world_grasp`` (4x4).
        """
        T = self.tool_pose(q_arm, base_pose)
        return T if T_tool_grasp is None else T @ np.asarray(T_tool_grasp, dtype=float)

    def _read_geometry(self) -> _Geometry:
        d = self.data
        d.qpos[:] = 0.0
        mujoco.mj_kinematics(self.model, d)
        m = self.model

        def body(name: str) -> FloatArray:
            return d.xpos[m.body(name).id].copy()

        p1, p2, p3 = body(C.ARM_BODIES[1]), body(C.ARM_BODIES[2]), body(C.ARM_BODIES[3])
        p4 = body(C.ARM_BODIES[4])
        tool = d.site_xpos[self._tool_site].copy()
        geo = _Geometry(
            j1_xy=p1[:2].copy(), a1=float(p2[0] - p1[0]), z2=float(p2[2]),
            l2=float(np.linalg.norm(p3 - p2)), l3=float(np.linalg.norm(p4 - p3)),
            l4=float(np.linalg.norm(tool - p4)), q_min=self.q_min, q_max=self.q_max,
        )
        lateral = [abs(p[1]) for p in (p1, p2, p3, p4, tool)] + [
            abs(p[0] - p2[0]) for p in (p3, p4, tool)]
        if max(lateral) > 1e-9:
            raise ConfigError("ArmKinematics", "model",
                              "arm links are not a planar chain at the candle pose")
        return geo

    # --- analytic IK --------------------------------------------------------------------

    def analytic(
        self,
        p_base_tool: ArrayLike,
        pitch: float,
        part_yaw_base: float,
        q_seed: ArrayLike | None = None,
        symmetric: bool = True,
    ) -> FloatArray:
        """Exact IK of the planar chain for a tool point, a pitch and a finger yaw.

        Args:
            p_base_tool: tool point in the base_footprint frame [m].
            pitch: tilt of the approach from straight down, outwards in joint 1's plane [rad]
                (0: top-down).
            part_yaw_base: yaw of the grasped part in the base frame [rad]; the fingers close
                across its y axis (exact for pitch 0; an approximation otherwise, which the
                mink solve refines).
            q_seed: preferred configuration: among the solutions in range (forward or over
                the top; elbow either way; yaw or yaw + pi), the nearest one is returned.
            symmetric: accept both finger orientations (yaw and yaw + pi: the same grasp);
                ``False`` keeps only the one whose tool y axis is the part's +y axis.

        Raises:
            PlanningError: the point is out of reach or no solution respects the joint ranges.
        """
        g = self.geometry
        p = np.asarray(p_base_tool, dtype=float)
        dx, dy = p[0] - g.j1_xy[0], p[1] - g.j1_xy[1]
        rho = math.hypot(dx, dy)
        phi = math.atan2(dy, dx)
        seed = HOME_ARM if q_seed is None else np.asarray(q_seed, dtype=float)
        candidates: list[FloatArray] = []
        reasons: list[str] = []
        for flip in (False, True):
            q1 = -phi if not flip else -(phi + math.pi)
            q1 = wrap_angle(q1)
            r_t = rho if not flip else -rho
            # Approach angle from vertical in the arm plane: S = pi - pitch outwards; when
            # reaching over the top the outward direction is -r in the arm plane.
            S = math.pi - pitch if not flip else math.pi + pitch
            r_w = r_t - g.l4 * math.sin(S)
            z_w = p[2] - g.l4 * math.cos(S)
            u, w = r_w - g.a1, z_w - g.z2
            D2 = u * u + w * w
            c3 = (D2 - g.l2 ** 2 - g.l3 ** 2) / (2.0 * g.l2 * g.l3)
            if c3 > 1.0 + 1e-12 or c3 < -1.0 - 1e-12:
                reasons.append(f"wrist {math.sqrt(D2):.3f} m from joint 2 (reach "
                               f"{abs(g.l2 - g.l3):.3f} ... {g.l2 + g.l3:.3f} m)")
                continue
            c3 = min(1.0, max(-1.0, c3))
            for sign in (1.0, -1.0):
                q3 = sign * math.acos(c3)
                q2 = math.atan2(u, w) - math.atan2(g.l3 * math.sin(q3), g.l2 + g.l3 * math.cos(q3))
                q4 = S - q2 - q3
                q4 = wrap_angle(q4)
                # Finger yaw: top-down, the tool y (closing) axis has yaw pi/2 - q1 + q5 in the
                # base frame (joint 5 turns about world up); it must be the part's y axis,
                # part_yaw + pi/2, modulo pi (the gripper is symmetric).
                # k = 0 gives the tool y axis = the part's +y exactly (both branches: the
                # pitch joints do not turn the y axis), k = 1 the flipped fingers.
                for k in ((0, 1) if symmetric else (0,)):
                    q5 = part_yaw_base + q1 + k * math.pi
                    q5 = wrap_angle(q5)
                    candidates.append(np.array([q1, q2, q3, q4, q5]))
        ok = [q for q in candidates if self.within_limits(q)]
        if not ok:
            why = "; ".join(reasons) if reasons else "every solution violates a joint range"
            raise PlanningError(
                f"tool point ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m in the base frame with "
                f"pitch {pitch:.3f} rad is unreachable: {why}"
            )
        return min(ok, key=lambda q: float(np.sum(np.square(q - seed))))


def tool_target(
    p_world_tool: ArrayLike,
    yaw: float,
    base_pose: ArrayLike,
    pitch: float = 0.0,
    j1_xy_base: ArrayLike = (0.167, 0.0),
) -> FloatArray:
    """A five-DoF-reachable tool target ``T_world_tool`` for a grasp.

    Args:
        p_world_tool: where the tool point (between the pads) must be [m].
        yaw: world yaw of the grasped part's frame [rad]; the fingers close across its y axis.
        base_pose: the robot's base pose (x, y, yaw) [m, m, rad].
        pitch: tilt of the approach from straight down, outwards in the vertical plane
            through the joint-1 axis and the target [rad]; 0 is top-down.
        j1_xy_base: joint-1 axis in the base frame [m] (the model's value).

    Returns:
        4x4 pose: z axis the approach direction, y axis the closing direction.
    """
    p = np.asarray(p_world_tool, dtype=float)
    bx, by, byaw = (float(v) for v in np.asarray(base_pose, dtype=float))
    j1 = np.array([bx, by]) + yaw_rotation(byaw)[:2, :2] @ np.asarray(j1_xy_base, dtype=float)
    radial = p[:2] - j1
    n = float(np.linalg.norm(radial))
    out = radial / n if n > 1e-9 else np.array([math.cos(byaw), math.sin(byaw)])
    z = np.array([math.sin(pitch) * out[0], math.sin(pitch) * out[1], -math.cos(pitch)])
    y_part = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    y = y_part - float(y_part @ z) * z
    ny = float(np.linalg.norm(y))
    if ny < 1e-9:
        raise PlanningError("the closing axis is parallel to the approach: choose another yaw")
    y /= ny
    x = np.cross(y, z)
    return transform(np.column_stack([x, y, z]), p)


class ArmIK(ArmKinematics):
    """mink IK of one youBot on its reduced model.

    Build one per robot and reuse it (building tasks is the expensive part). Each solve is
    seeded with the analytic solution when the target is five-DoF consistent, so it usually
    converges in one or two iterations; :attr:`stats` records time and iterations per call.

    Args:
        xml_path: the robot-only MJCF.
        params: solver parameters.
    """

    def __init__(self, xml_path: str | Path = YOUBOT_XML, params: IKParams = IKParams()) -> None:
        super().__init__(xml_path)
        self.params = params
        m = self.model
        self.configuration = mink.Configuration(m)
        self.frame_task = mink.FrameTask(
            C.PINCH_SITE, "site", position_cost=params.position_cost,
            orientation_cost=params.orientation_cost, lm_damping=params.lm_damping,
        )
        posture_cost = np.zeros(m.nv)
        posture_cost[self._arm_v] = params.posture_cost
        self.posture_task = mink.PostureTask(m, cost=posture_cost)
        self.posture_task.set_target(self.full_q(HOME_ARM, np.zeros(3), 0.0))
        lock = np.zeros(m.nv)
        lock[self._base_v] = params.base_lock_cost
        lock[self._finger_v] = params.base_lock_cost
        self.lock_task = mink.DampingTask(m, lock)
        free = np.zeros(m.nv)
        free[self._base_v] = params.base_free_cost
        free[self._finger_v] = params.base_lock_cost
        self.free_task = mink.DampingTask(m, free)
        self.limits = [mink.ConfigurationLimit(m)]
        #: per-call records: (iterations, solve time [s])
        self.stats: list[tuple[int, float]] = []
        self._last_iterations = 0

    def solve(
        self,
        T_world_tool: ArrayLike,
        base_pose: ArrayLike,
        q_seed: ArrayLike | None = None,
        lock_base: bool = True,
        prefer: ArrayLike | None = None,
    ) -> IKResult:
        """Solve for a tool pose; the result reports its residual, it never hides a miss.

        Args:
            T_world_tool: target pose of ``pinch_site`` (4x4).
            base_pose: the base pose (locked) or the initial guess (``lock_base=False``).
            q_seed: initial arm configuration for mink (default: the analytic solution when
                one exists, else :data:`HOME_ARM`).
            lock_base: keep the base at ``base_pose``.
            prefer: among the analytic solutions (elbow, over the top), take the one nearest
                this configuration (default :data:`HOME_ARM`); e.g. the current joints.
        """
        t0 = time.perf_counter()
        p = self.params
        T = np.asarray(T_world_tool, dtype=float)
        base = np.asarray(base_pose, dtype=float).copy()
        seed = self._seed(T, base, q_seed, prefer)
        iterations = 0
        T_seed = self.tool_pose(seed, base)
        exact = float(np.linalg.norm(T_seed[:3, 3] - T[:3, 3])) <= 0.1 * p.position_tolerance \
            and rotation_error(T_seed[:3, :3], T[:3, :3]) <= 0.1 * p.orientation_tolerance
        if exact and lock_base:
            # the (analytic) seed already solves it: no QP needed
            q_full = self.full_q(seed, base)
        else:
            q_full = self._iterate(T, base, seed, lock_base)
            iterations = self._last_iterations
        q_arm = np.clip(self.arm_of(q_full), self.q_min, self.q_max)
        base_out = self.base_of(q_full) if not lock_base else base
        T_reached = self.tool_pose(q_arm, base_out)
        pos_err = float(np.linalg.norm(T_reached[:3, 3] - T[:3, 3]))
        ori_err = rotation_error(T_reached[:3, :3], T[:3, :3])
        approach = math.acos(min(1.0, max(-1.0, float(T_reached[:3, 2] @ T[:3, 2]))))
        dt_solve = time.perf_counter() - t0
        self.stats.append((iterations, dt_solve))
        return IKResult(
            q_arm=q_arm, base_pose=base_out, T_world_tool=T_reached, position_error=pos_err,
            orientation_error=ori_err, approach_error=approach, iterations=iterations,
            solve_time=dt_solve,
            success=pos_err <= p.position_tolerance and ori_err <= p.orientation_tolerance,
        )

    def _iterate(self, T: FloatArray, base: FloatArray, seed: FloatArray,
                 lock_base: bool) -> FloatArray:
        """mink iterations from ``seed``; returns the final reduced-model qpos."""
        p = self.params
        self.configuration.update(self.full_q(seed, base))
        target = mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(T[:3, :3]), T[:3, 3])
        self.frame_task.set_target(target)
        post = self.full_q(HOME_ARM, base if lock_base else np.zeros(3))
        self.posture_task.set_target(post)
        tasks = [self.frame_task, self.posture_task,
                 self.lock_task if lock_base else self.free_task]
        iterations = 0
        pos_err, ori_err = self._errors(T)
        while (pos_err > 0.1 * p.position_tolerance or ori_err > 0.1 * p.orientation_tolerance) \
                and iterations < p.max_iterations:
            vel = mink.solve_ik(self.configuration, tasks, p.dt, solver=p.solver,
                                limits=self.limits)
            self.configuration.integrate_inplace(vel, p.dt)
            iterations += 1
            if lock_base:
                qn = self.configuration.q.copy()
                qn[self._base_q] = base
                qn[self._finger_q] = 0.0
                self.configuration.update(qn)
            new_pos, new_ori = self._errors(T)
            stalled = abs(new_pos - pos_err) < 1e-7 and abs(new_ori - ori_err) < 1e-6
            pos_err, ori_err = new_pos, new_ori
            if stalled:
                break
        self._last_iterations = iterations
        return self.configuration.q.copy()

    def _errors(self, T: FloatArray) -> tuple[float, float]:
        sid = self._tool_site
        self.configuration.update()  # forward kinematics for the current q
        d = self.configuration.data
        pos = float(np.linalg.norm(d.site_xpos[sid] - T[:3, 3]))
        ori = rotation_error(d.site_xmat[sid].reshape(3, 3), T[:3, :3])
        return pos, ori

    def _seed(self, T: FloatArray, base: FloatArray, q_seed: ArrayLike | None,
              prefer: ArrayLike | None = None) -> FloatArray:
        if q_seed is not None:
            return np.clip(np.asarray(q_seed, dtype=float), self.q_min, self.q_max)
        try:
            return self._analytic_for(T, base, prefer)
        except PlanningError:
            return HOME_ARM.copy() if prefer is None else np.clip(
                np.asarray(prefer, dtype=float), self.q_min, self.q_max)

    def analytic_tool(self, T_world_tool: ArrayLike, base_pose: ArrayLike,
                      prefer: ArrayLike | None = None) -> FloatArray:
        """Arm joints [rad] of the analytic solution for a full tool pose from ``base_pose``
        (x, y, yaw), within the joint ranges, nearest ``prefer`` (default :data:`HOME_ARM`):
        the seed :meth:`solve` starts from. Cheap (no mink iterations).

        Raises:
            PlanningError: the pose has no such solution.
        """
        return self._analytic_for(np.asarray(T_world_tool, dtype=float), np.asarray(base_pose, dtype=float), prefer)

    def _analytic_for(self, T: FloatArray, base: FloatArray,
                      prefer: ArrayLike | None = None) -> FloatArray:
        """The analytic solution for a full target pose (raises PlanningError if none)."""
        R_wb = yaw_rotation(base[2])
        p_b = R_wb.T @ (T[:3, 3] - np.array([base[0], base[1], 0.0]))
        z_b = R_wb.T @ T[:3, 2]
        y_b = R_wb.T @ T[:3, 1]
        g = self.geometry
        radial = p_b[:2] - g.j1_xy
        horiz = float(np.hypot(z_b[0], z_b[1]))
        pitch = math.atan2(horiz, -z_b[2])
        if horiz > 1e-9 and float(np.dot(z_b[:2], radial)) < 0.0:
            pitch = -pitch
        part_yaw = math.atan2(y_b[1], y_b[0]) - math.pi / 2
        return self.analytic(p_b, pitch, part_yaw, q_seed=prefer, symmetric=False)

    def arm_q_for(
        self,
        p_world_tool: ArrayLike,
        yaw: float,
        base_pose: ArrayLike,
        pitch: float = 0.0,
        q_seed: ArrayLike | None = None,
    ) -> FloatArray:
        """Arm joints that put the tool point at ``p_world_tool`` for a grasp of yaw ``yaw``.

        Tries the grasp yaw and yaw + pi (the same grasp for a symmetric gripper) and returns
        the better solution.

        Args:
            p_world_tool: tool point target [m], world frame.
            yaw: world yaw of the grasped part [rad] (the fingers close across its y axis).
            base_pose: the robot's base pose (x, y, yaw) [m, m, rad], e.g. from its fix.
            pitch: approach tilt from straight down [rad].
            q_seed: preferred configuration (e.g. the current joints).

        Raises:
            PlanningError: no solution within 1 mm / 1 deg (the message gives the residual).
        """
        base = np.asarray(base_pose, dtype=float)
        targets = [tool_target(p_world_tool, yaw + flip, base, pitch, self.geometry.j1_xy)
                   for flip in (0.0, math.pi)]
        # Solve only the finger orientations the analytic solution says exist (cheap), else
        # both, so a miss is still reported with its best residual.
        feasible = []
        for T in targets:
            try:
                self._analytic_for(T, base, q_seed)
                feasible.append(T)
            except PlanningError:
                pass
        best: IKResult | None = None
        best_score = math.inf
        pref = HOME_ARM if q_seed is None else np.asarray(q_seed, dtype=float)
        for T in feasible or targets:
            res = self.solve(T, base, q_seed=None if feasible else q_seed, prefer=q_seed)
            score = res.position_error / self.params.position_tolerance + \
                res.orientation_error / self.params.orientation_tolerance + \
                1e-3 * float(np.sum(np.square(res.q_arm - pref)))
            if best is None or (res.success and not best.success) or (
                    res.success == best.success and score < best_score):
                best, best_score = res, score
        assert best is not None
        if not best.success:
            p = np.asarray(p_world_tool, dtype=float)
            raise PlanningError(
                f"no arm configuration reaches ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m with yaw "
                f"{yaw:.3f} rad from base ({', '.join(f'{v:.3f}' for v in base_pose)}): best "
                f"residual {best.position_error * 1000:.1f} mm, "
                f"{math.degrees(best.orientation_error):.2f} deg"
            )
        return best.q_arm

    def base_and_arm_for(
        self,
        p_world_tool: ArrayLike,
        yaw: float,
        base_guess: ArrayLike,
        pitch: float = 0.0,
    ) -> IKResult:
        """Solve base placement and arm together (base DOFs free with a small damping),
        starting from ``base_guess``; the approach plane follows the guess's joint-1 axis."""
        T = tool_target(p_world_tool, yaw, base_guess, pitch, self.geometry.j1_xy)
        return self.solve(T, base_guess, q_seed=HOME_ARM, lock_base=False)

    def solve_stats(self) -> dict[str, float]:
        """Mean / max solve time [s] and iterations over all calls so far."""
        if not self.stats:
            return {"calls": 0}
        it = np.array([s[0] for s in self.stats], dtype=float)
        ts = np.array([s[1] for s in self.stats])
        return {"calls": float(len(ts)), "mean_time": float(ts.mean()),
                "max_time": float(ts.max()), "mean_iterations": float(it.mean()),
                "max_iterations": float(it.max())}


class LinearToolMove:
    """A straight-line tool motion at fixed grasp orientation, jerk-limited along the line,
    with IK at every sample: for approaches and retreats (e.g. the last centimetres down onto
    a part), where a joint-space interpolation would sweep the open fingers sideways into it.

    The profile is a 1-DOF ruckig trajectory on the distance along the line (offline, once).
    The IK is solved once at planning, at points every ``ik_spacing`` along the line (each
    seeded with the previous one, so the arm branch and finger orientation never switch);
    :meth:`sample` interpolates the joints between them at the profile's distance, which keeps
    the tool within microns of the line at a few microseconds per call.

    Args:
        ik: the robot's IK solver.
        p_start, p_goal: tool point at the start and the end [m], world frame.
        yaw: world yaw of the grasped part (the fingers close across its y axis) [rad].
        base_pose: the robot's base pose (x, y, yaw) during the move (it holds still) [m, rad].
        t_start: simulated start time [s].
        q_start: arm joints at the start [rad]; fixes which of the two finger orientations
            (yaw, yaw + pi) and which arm branch the move keeps.
        max_speed: tool speed limit [m/s]; max_acceleration [m/s^2]; max_jerk [m/s^3].
        pitch: approach tilt from straight down [rad].
        ik_spacing: distance between the IK solutions along the line [m].

    Raises:
        PlanningError: the goal (or, checked on a few points, the line) is out of reach.
    """

    def __init__(
        self,
        ik: ArmIK,
        p_start: ArrayLike,
        p_goal: ArrayLike,
        yaw: float,
        base_pose: ArrayLike,
        t_start: float,
        q_start: ArrayLike,
        max_speed: float = 0.05,
        max_acceleration: float = 0.25,
        max_jerk: float = 2.5,
        pitch: float = 0.0,
        ik_spacing: float = 0.005,
    ) -> None:
        self.ik = ik
        self.p_start = np.asarray(p_start, dtype=float).copy()
        self.p_goal = np.asarray(p_goal, dtype=float).copy()
        self.base_pose = np.asarray(base_pose, dtype=float).copy()
        self.pitch = float(pitch)
        d = self.p_goal - self.p_start
        self.length = float(np.linalg.norm(d))
        self._unit = d / self.length if self.length > 0.0 else np.zeros(3)
        q0 = np.asarray(q_start, dtype=float)
        # keep the finger orientation the arm already has
        R0 = ik.tool_pose(q0, self.base_pose)[:3, :3]
        y_part = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        self.yaw = float(yaw) if float(R0[:, 1] @ y_part) >= 0.0 else float(yaw) + math.pi
        n = max(1, int(math.ceil(self.length / ik_spacing)))
        self._s = np.linspace(0.0, self.length, n + 1)
        qs = []
        q = q0
        for s_k in self._s:
            q = self._solve(self.p_start + self._unit * s_k, q)
            qs.append(q)
        self._qs = np.array(qs)
        self.q_goal = self._qs[-1].copy()
        if self.length > 1e-9:
            self._segment = plan_segment([0.0], [self.length], [max_speed], [max_acceleration],
                                         [max_jerk], t_start=t_start)
            self.t_end = self._segment.t_end
        else:
            self._segment = None
            self.t_end = float(t_start)
        self.t_start = float(t_start)

    def _solve(self, p: FloatArray, prefer: FloatArray) -> FloatArray:
        T = tool_target(p, self.yaw, self.base_pose, self.pitch, self.ik.geometry.j1_xy)
        res = self.ik.solve(T, self.base_pose, prefer=prefer)
        if not res.success:
            raise PlanningError(
                f"tool line ({', '.join(f'{v:.3f}' for v in self.p_start)}) -> "
                f"({', '.join(f'{v:.3f}' for v in self.p_goal)}) m leaves the reach at "
                f"({', '.join(f'{v:.3f}' for v in p)}) m: residual "
                f"{res.position_error * 1000:.1f} mm"
            )
        return res.q_arm

    def done(self, t: float) -> bool:
        """Whether the move has ended at simulated time ``t`` [s]."""
        return float(t) >= self.t_end

    def point(self, t: float) -> FloatArray:
        """The tool point target at time ``t`` [s]."""
        if self._segment is None:
            return self.p_goal.copy()
        s = float(self._segment.sample(t)[0][0])
        return self.p_start + self._unit * s

    def sample(self, t: float) -> FloatArray:
        """Arm joint targets [rad] at simulated time ``t`` [s]."""
        if t >= self.t_end or self._segment is None:
            return self.q_goal.copy()
        s = float(self._segment.sample(t)[0][0])
        return np.array([np.interp(s, self._s, self._qs[:, k]) for k in range(5)])
