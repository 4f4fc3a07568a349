"""Arm geometry for the skills: top-down tool targets, the held part's pose in the tool frame,
the carry pose, and the stations (base poses) from which a grasp point is reached top-down.

Everything here is the robot's own knowledge: its reduced model (:class:`~youbotsim.motion.ik.ArmIK`),
its base estimate from localization fixes, and the nominal poses it was told (cache slots,
blueprint poses, broadcast grasp locations). Poses are 4x4 homogeneous matrices named
``T_frame_child``; planar base poses are (x [m], y [m], yaw [rad]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.blueprint import Pose
from youbotsim.errors import PlanningError
from youbotsim.motion.ik import ArmIK, HOME_ARM, tool_target, transform, yaw_rotation
from youbotsim.motion.planar import backed_off

FloatArray = NDArray[np.float64]

#: carry pose: tool straight down this far ahead of joint 1 [m] and this high [m]
CARRY_REACH = 0.16
CARRY_HEIGHT = 0.20


def pose_matrix(pose: Pose) -> FloatArray:
    """4x4 matrix of a blueprint :class:`~youbotsim.blueprint.Pose`."""
    R = np.array(pose.rotation_matrix(), dtype=float)
    return transform(R, pose.position)


def matrix_pose(T: ArrayLike) -> Pose:
    """A :class:`~youbotsim.blueprint.Pose` from a 4x4 matrix."""
    import mujoco

    T = np.asarray(T, dtype=float)
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, T[:3, :3].flatten())
    if q[0] < 0:
        q = -q
    return Pose(tuple(float(v) for v in T[:3, 3]), tuple(float(v) for v in q))  # type: ignore[arg-type]


def planar_yaw(T: ArrayLike) -> float:
    """Yaw of a 4x4 pose's x axis in the horizontal plane [rad]."""
    T = np.asarray(T, dtype=float)
    return math.atan2(T[1, 0], T[0, 0])


def inv(T: ArrayLike) -> FloatArray:
    """Inverse of a rigid 4x4 transform."""
    T = np.asarray(T, dtype=float)
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def translate(T: ArrayLike, dp_world: ArrayLike) -> FloatArray:
    """``T`` moved by ``dp_world`` [m] in the world frame."""
    out = np.asarray(T, dtype=float).copy()
    out[:3, 3] += np.asarray(dp_world, dtype=float)
    return out


def grasp_tool_pose(T_world_part: ArrayLike, p_part_grasp: ArrayLike, flip: bool) -> FloatArray:
    """Top-down tool pose that grasps a part at ``p_part_grasp`` (part frame) [m].

    The fingers close across the part's y axis; ``flip`` turns the tool by pi about the
    approach axis (the same grasp for the symmetric gripper, another joint-5 angle).
    """
    T = np.asarray(T_world_part, dtype=float)
    p = T[:3, :3] @ np.asarray(p_part_grasp, dtype=float) + T[:3, 3]
    yaw = planar_yaw(T) + (math.pi if flip else 0.0)
    # tool_target's base pose only orients a tilted approach; top-down it does not matter
    return tool_target(p, yaw, (p[0], p[1], 0.0), 0.0)


def solve_tool(ik: ArmIK, T_world_tool: ArrayLike, base_pose: ArrayLike, q_seed: ArrayLike | None = None) -> FloatArray:
    """Arm joints [rad] reaching ``T_world_tool`` from ``base_pose`` (locked base).

    Raises:
        PlanningError: no solution within the IK tolerances (the message gives the residual).
    """
    res = ik.solve(T_world_tool, base_pose, q_seed=None)
    if not res.success and q_seed is not None:
        res2 = ik.solve(T_world_tool, base_pose, q_seed=q_seed)
        if res2.position_error < res.position_error:
            res = res2
    if not res.success:
        p = np.asarray(T_world_tool)[:3, 3]
        raise PlanningError(
            f"no arm configuration reaches ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m from base "
            f"({', '.join(f'{v:.3f}' for v in base_pose)}): residual "
            f"{res.position_error * 1e3:.1f} mm, {math.degrees(res.orientation_error):.1f} deg"
        )
    return res.q_arm


def vertical_path(ik: ArmIK, T_from: ArrayLike, T_to: ArrayLike, base_pose: ArrayLike, n: int = 3) -> list[FloatArray]:
    """Joint waypoints along the straight tool line from ``T_from`` to ``T_to`` (``n`` points
    after the start), so a descent stays close to vertical."""
    A = np.asarray(T_from, dtype=float)
    B = np.asarray(T_to, dtype=float)
    out = []
    seed = None
    for k in range(1, n + 1):
        T = B.copy()
        T[:3, 3] = A[:3, 3] + (B[:3, 3] - A[:3, 3]) * k / n
        q = solve_tool(ik, T, base_pose, seed)
        out.append(q)
        seed = q
    return out


def carry_pose(
    ik: ArmIK,
    T_tool_part: ArrayLike | None = None,
    part_yaw_base: float = math.pi / 2,
    q_ref: ArrayLike | None = None,
    height: float | None = None,
) -> FloatArray:
    """Arm joints of the carry pose [rad]: tool straight down, :data:`CARRY_REACH` ahead of
    joint 1, :data:`CARRY_HEIGHT` above the floor (or ``height`` [m]: a placement that carries
    the part over a taller placed part, :mod:`youbotsim.site.sweep`); a held part's long axis
    across the base (``part_yaw_base`` in the base frame, or that plus pi: the one whose joint
    5 is nearest ``q_ref``'s, default 0) so it stays over the robot's width.

    Raises:
        PlanningError: the arm does not reach the carry pose (a ``height`` too high).
    """
    q5_ref = 0.0 if q_ref is None else float(np.asarray(q_ref, dtype=float)[4])
    g = ik.geometry
    p = np.array([g.j1_xy[0] + CARRY_REACH, g.j1_xy[1], CARRY_HEIGHT if height is None else float(height)])
    if T_tool_part is None:
        seed = HOME_ARM.copy()
        seed[4] = q5_ref
        return ik.analytic(p, 0.0, part_yaw_base, q_seed=seed)
    # choose the tool yaw that puts the part's x axis at part_yaw_base
    best = None
    for yaw in (part_yaw_base, part_yaw_base + math.pi):
        T_part = transform(yaw_rotation(yaw), [0, 0, 0])
        T_tool = T_part @ inv(T_tool_part)
        # place the tool point at p, keep its orientation
        T_tool[:3, 3] = p
        try:
            q = solve_tool(ik, T_tool, (0.0, 0.0, 0.0))
        except PlanningError:
            continue
        if best is None or abs(q[4] - q5_ref) < abs(best[4] - q5_ref):
            best = q
    if best is None:
        raise PlanningError("no carry pose for the held part")
    return best


@dataclass(frozen=True)
class Station:
    """A base pose from which a grasp point is reached top-down.

    Attributes:
        base_pose: (x [m], y [m], yaw [rad]).
        T_world_tool: the tool pose at the grasp (nominal, from this base pose).
    """

    base_pose: tuple[float, float, float]
    T_world_tool: FloatArray


def station_facing(p_world_grasp: ArrayLike, approach_yaw: float, reach: float, j1_x: float) -> tuple[float, float, float]:
    """Base pose whose heading is ``approach_yaw`` [rad] and whose joint-1 axis is ``reach``
    [m] behind the grasp point along that heading (so the arm reaches straight ahead)."""
    p = np.asarray(p_world_grasp, dtype=float)
    x, y, yaw = backed_off((p[0], p[1], approach_yaw), reach + j1_x)
    return (float(x), float(y), float(yaw))


def outward_yaw(p_world: ArrayLike, center: Sequence[float] = (0.0, 0.0), default: float = math.pi / 2) -> float:
    """Heading of a robot approaching ``p_world`` from outside a structure centred at
    ``center``: towards the centre along the line through the point (``default`` when the
    point is at the centre) [rad]. The result is snapped to a multiple of pi/2 when within 0.1 rad."""
    p = np.asarray(p_world, dtype=float)
    dx, dy = p[0] - center[0], p[1] - center[1]
    if math.hypot(dx, dy) < 1e-6:
        return default
    yaw = math.atan2(-dy, -dx)
    k = round(yaw / (math.pi / 2))
    if abs(yaw - k * math.pi / 2) < 0.1:
        yaw = k * math.pi / 2
    return yaw
