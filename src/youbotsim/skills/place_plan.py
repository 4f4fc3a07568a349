"""How a held part is put at its target from one heading: the arm plan of a placement.

:func:`plan_placement` is the one reachability test of a placement. The site plan's candidate
search (:mod:`youbotsim.site.reach`) and :class:`~youbotsim.skills.place.PlaceAtPose` both call
it, so a station the plan keeps is one the skill can execute, and the reverse.

From a heading ``approach_yaw`` and the tool pose at the target it tries, in order:

- **the usual way**: the station ``place_reach`` behind the grasp point, the tool lowered from
  ``place_clearance`` above the target, lifted straight up by ``lift_height`` (or the highest
  of :data:`USUAL_LIFTS` in reach) after the release;
- **the high way** (top layers, where the top-down reach is too short): the farthest station of
  :data:`HIGH_REACHES`, a pitched approach over the target (:data:`HIGH_APPROACHES`), a last
  top-down stroke from :data:`HIGH_CLEARANCES` and a pitched withdraw (:data:`HIGH_WITHDRAWS`).
  See :mod:`youbotsim.skills.place` for why.

Every pose is checked with the analytic 5-DoF solution inside the joint ranges
(:meth:`~youbotsim.motion.ik.ArmIK.analytic_tool`): the solution the executed motions start
from (:func:`~youbotsim.skills.arm.solve_tool` seeds mink with it and stops at once when it is
exact), without mink's slow iterations on targets that have none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.ik import ArmIK, rotation_error, tool_target
from youbotsim.skills.arm import CARRY_REACH, station_facing, translate
from youbotsim.skills.params import SkillParams

FloatArray = NDArray[np.float64]

#: joint 1 to grasp point at a high placement's station [m], tried farthest first (the farther
#: the station, the more room between the base and the structure)
HIGH_REACHES = (0.205, 0.2, 0.195, 0.19, 0.185, 0.18)
#: a high placement's last, top-down stroke starts this far above its target, highest
#: reachable first [m]
HIGH_CLEARANCES = (0.010, 0.008, 0.006)
#: a high placement carries the part in and over its target this far above the target
#: (tool height) with the approach pitched this much [m, rad], first reachable wins: high
#: enough that a beam hanging tilted in the fingers after a handoff clears the layer below
HIGH_APPROACHES = ((0.052, math.radians(20.0)), (0.046, math.radians(15.0)))
#: after a high release the open fingers rise along a vertical line to this height above the
#: target while the approach pitches up to this much [m, rad], first reachable wins (the ramp
#: keeps the tilted pads off the grip area while they straddle it)
HIGH_WITHDRAWS = ((0.040, math.radians(15.0)), (0.040, math.radians(20.0)), (0.036, math.radians(15.0)))
#: waypoints of a pitch ramp along a vertical line
RAMP_POINTS = 5
#: shorter straight lifts after a release tried when ``lift_height`` is out of reach [m]; the
#: least still lifts the fingertips clear of a 40 mm part grasped at its centre
USUAL_LIFTS = (0.06, 0.045, 0.035)


@dataclass(frozen=True)
class PlacementPlan:
    """One reachable way to put a held part at its target.

    Attributes:
        approach_yaw: heading of the base at the station [rad].
        station: base pose (x [m], y [m], yaw [rad]).
        T_world_part: the part's target pose (the blueprint pose, or it turned by pi).
        T_world_tool: the tool pose at the target.
        q5: joint 5 at the target [rad].
        high: the high way (else the usual one).
        clearance: the last top-down stroke starts this far above the target [m].
        withdraw: tool poses of the withdraw after the release.
        approach: the high way's tool poses (pitched carry pose, over the target, the ramp
            down); empty for the usual way.
    """

    approach_yaw: float
    station: tuple[float, float, float]
    T_world_part: FloatArray = field(repr=False)
    T_world_tool: FloatArray = field(repr=False)
    q5: float
    high: bool
    clearance: float
    withdraw: tuple[FloatArray, ...] = field(repr=False)
    approach: tuple[FloatArray, ...] = field(repr=False)


def reach(ik: ArmIK, T_world_tool: np.ndarray, base: Sequence[float], seed: np.ndarray | None = None) -> FloatArray:
    """Arm joints [rad] of the analytic solution reaching ``T_world_tool`` from ``base``
    (nearest ``seed``), within the joint ranges.

    Raises:
        PlanningError: none.
    """
    base_pose = np.asarray(base, dtype=float)
    q = ik.analytic_tool(T_world_tool, base_pose, prefer=seed)
    # The analytic solution takes the tool's tilt as a pitch in joint 1's plane: a target
    # tilted out of that plane (a part turned about a horizontal axis) comes out turned by
    # the difference. The five joints cannot do better, so such a target is not reached.
    T = np.asarray(T_world_tool, dtype=float)
    T_got = ik.tool_pose(q, base_pose)
    off = rotation_error(T_got[:3, :3], T[:3, :3])
    miss = float(np.linalg.norm(T_got[:3, 3] - T[:3, 3]))
    if off > ik.params.orientation_tolerance or miss > ik.params.position_tolerance:
        raise PlanningError(f"the arm's five joints reach the tool pose only {miss * 1e3:.1f} mm and "
                            f"{math.degrees(off):.1f} deg off (a tool tilted out of the arm's plane)")
    return q


def plan_placement(
    ik: ArmIK,
    params: SkillParams,
    T_world_part: np.ndarray,
    T_world_tool: np.ndarray,
    approach_yaw: float,
    ways: Sequence[bool] = (False, True),
) -> PlacementPlan:
    """The placement from heading ``approach_yaw`` [rad]: the usual way, else the high way
    (``ways``: which to try, ``False`` the usual, ``True`` the high, in order).

    Raises:
        PlanningError: neither reaches (the message gives each way's reason).
    """
    errors = []
    for high in ways:
        try:
            if high:
                return _high(ik, params, T_world_part, T_world_tool, approach_yaw)
            return _usual(ik, params, T_world_part, T_world_tool, approach_yaw)
        except PlanningError as exc:
            errors.append(f"{'high' if high else 'usual'} way: {exc}")
    raise PlanningError("; ".join(errors))


def _usual(ik: ArmIK, p: SkillParams, T_part: np.ndarray, T_tool: np.ndarray, yaw: float) -> PlacementPlan:
    station = station_facing(T_tool[:3, 3], yaw, p.place_reach, float(ik.geometry.j1_xy[0]))
    q = reach(ik, T_tool, station)
    reach(ik, translate(T_tool, (0, 0, p.place_clearance)), station)
    withdraw = usual_withdraw(ik, p, T_tool, station)
    return PlacementPlan(float(yaw), station, T_part, T_tool, float(q[4]), False, p.place_clearance,
                         (withdraw,), ())


def _high(ik: ArmIK, p: SkillParams, T_part: np.ndarray, T_tool: np.ndarray, yaw: float) -> PlacementPlan:
    last = "no high reach within place_reach"
    for r in (r for r in HIGH_REACHES if r <= p.place_reach):
        station = station_facing(T_tool[:3, 3], yaw, r, float(ik.geometry.j1_xy[0]))
        try:
            q = reach(ik, T_tool, station)
            approach, clearance = high_approach(ik, T_tool, station, r)
            withdraw = high_withdraw(ik, p, T_tool, station)
        except PlanningError as exc:
            last = str(exc)
            continue
        return PlacementPlan(float(yaw), station, T_part, T_tool, float(q[4]), True, clearance,
                             tuple(withdraw), tuple(approach))
    raise PlanningError(last)


def pitched(ik: ArmIK, T_tool: np.ndarray, station: Sequence[float], dz: float, pitch: float) -> FloatArray:
    """``T_tool`` raised by ``dz`` [m] with its approach pitched outwards by ``pitch`` [rad]
    in joint 1's plane from ``station`` (the fingers still close across the same axis)."""
    y = T_tool[:3, 1]
    return tool_target(T_tool[:3, 3] + np.array([0.0, 0.0, dz]), math.atan2(-y[0], y[1]), station, pitch,
                       ik.geometry.j1_xy)


def ramp(ik: ArmIK, T_tool: np.ndarray, station: Sequence[float], dz0: float, p0: float, dz1: float,
         p1: float) -> list[FloatArray]:
    """Tool poses along the vertical line above ``T_tool`` from (``dz0``, ``p0``) to
    (``dz1``, ``p1``) (height above it [m], pitch [rad]), pitch linear in height,
    :data:`RAMP_POINTS` after the start, each checked reachable from ``station``.

    Raises:
        PlanningError: one is out of reach.
    """
    out = []
    seed = None
    for k in range(1, RAMP_POINTS + 1):
        f = k / RAMP_POINTS
        T = pitched(ik, T_tool, station, dz0 + (dz1 - dz0) * f, p0 + (p1 - p0) * f)
        seed = reach(ik, T, station, seed)
        out.append(T)
    return out


def high_approach(ik: ArmIK, T_tool: np.ndarray, station: Sequence[float], r: float) -> tuple[list[FloatArray], float]:
    """(tool waypoints of a high approach: the pitched carry pose, over the target, the ramp
    down to the last stroke's start; that clearance [m]), checked reachable (``r``: joint 1 to
    the grasp point at the station [m]).

    Raises:
        PlanningError: none of :data:`HIGH_APPROACHES` x :data:`HIGH_CLEARANCES` reaches.
    """
    heading = np.array([math.cos(station[2]), math.sin(station[2]), 0.0])
    last: PlanningError | None = None
    for dz, pitch in HIGH_APPROACHES:
        for clearance in HIGH_CLEARANCES:
            try:
                T_over = pitched(ik, T_tool, station, dz, pitch)
                reach(ik, T_over, station)
                T_carry = pitched(ik, translate(T_tool, -(r - CARRY_REACH) * heading), station, dz, pitch)
                reach(ik, T_carry, station)
                steps = ramp(ik, T_tool, station, dz, pitch, clearance, 0.0)
            except PlanningError as exc:
                last = exc
                continue
            return [T_carry, T_over] + steps, clearance
    raise PlanningError(f"no high approach: {last}")


def high_withdraw(ik: ArmIK, p: SkillParams, T_tool: np.ndarray, station: Sequence[float]) -> list[FloatArray]:
    """Tool waypoints of a high withdraw (the pitch ramp up of :data:`HIGH_WITHDRAWS`),
    checked reachable.

    Raises:
        PlanningError: none reaches.
    """
    last: PlanningError | None = None
    for dz, pitch in HIGH_WITHDRAWS:
        try:
            return ramp(ik, T_tool, station, -p.place_press, 0.0, dz, pitch)
        except PlanningError as exc:
            last = exc
    raise PlanningError(f"no high withdraw: {last}")


def usual_withdraw(ik: ArmIK, p: SkillParams, T_tool: np.ndarray, station: Sequence[float]) -> FloatArray:
    """End of the straight lift after the release: ``lift_height`` above the target, or
    the highest of :data:`USUAL_LIFTS` the arm reaches from ``station`` (top-down reach
    shrinks with height); the line from the release up to it is checked (3 points).

    Raises:
        PlanningError: none is reachable.
    """
    T_release = translate(T_tool, (0, 0, -p.place_press))
    last: PlanningError | None = None
    for lift in (p.lift_height,) + tuple(h for h in USUAL_LIFTS if h < p.lift_height):
        T_up = translate(T_tool, (0, 0, lift))
        try:
            seed = None
            for k in (1, 2):
                T = T_up.copy()
                T[:3, 3] = T_release[:3, 3] + (T_up[:3, 3] - T_release[:3, 3]) * k / 2
                seed = reach(ik, T, station, seed)
        except PlanningError as exc:
            last = exc
            continue
        return T_up
    raise PlanningError(f"no straight lift after the release: {last}")
