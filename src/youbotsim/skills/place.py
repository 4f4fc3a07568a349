"""Place the held part at a pose (paper §VI: precise placement at a blueprint pose).

Protocol: carry pose; navigate to a placement station outside the structure, facing it, so the
approach lies in joint 1's vertical plane and the tool comes straight down; average fixes into a
base estimate; bring the part above its target pose (turning it at carry height, clear of the
base), re-localize (arm motions can turn a parked base by ~10 mrad: its yaw servo is
force-limited), lower it along a straight vertical line to the target (``place_press`` below,
so it is set down, not dropped), open, lift the empty gripper straight up (``lift_height``, or
the highest of :data:`USUAL_LIFTS` in reach), take the carry pose, back away by
``retreat_distance`` (back away first when the carry pose would sweep the fingers through the
placed part: :data:`CARRY_CLEARANCE`).

**High targets.** The top-down reach shrinks with height (joint 4's range): at the tower's
top layer (grasp 0.228 m) neither the usual pre-place height (+``place_clearance``) nor the
straight lift (+``lift_height``) is reachable, and the open fingertips (0.012 m below the tool
point) cannot rise above the grip area's top (0.013 m above it) top-down at all. There the
skill stands closer (:data:`HIGH_REACHES`), square to the part, and pitches the approach
outwards (it turns the held part about its own long axis, a few mm at its edges): the part is
carried in and brought over its target high enough that a part hanging in the fingers after a
handoff clears the layer below (:data:`HIGH_APPROACHES`), lowered and turned level along a
vertical line down to :data:`HIGH_CLEARANCES` above the target, set down with a short vertical
stroke, released; the open fingers rise along a vertical line while the approach pitches up
again (:data:`HIGH_WITHDRAWS`), and the robot backs away before taking the carry pose.

The skill succeeds when the motions are done. Whether the placement succeeded is ground truth
(:meth:`~youbotsim.physics.world.World.placement_error`) for the world and the metrics, not for the agent.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from youbotsim.blueprint import Pose
from youbotsim.errors import PlanningError
from youbotsim.motion.navigation import NavGoal
from youbotsim.motion.ik import tool_target, transform, yaw_rotation
from youbotsim.motion.planar import backed_off
from youbotsim.skills.arm import (
    CARRY_HEIGHT,
    CARRY_REACH,
    carry_pose,
    inv,
    outward_yaw,
    pose_matrix,
    solve_tool,
    station_facing,
    translate,
    vertical_path,
)
from youbotsim.skills.base import Chain, ChainSkill, Gripper, Localize, MoveArm, Navigate, RobotContext, Skill
from youbotsim.physics.world import RobotObservation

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
#: the empty carry pose comes after the retreat when the target tool height plus this [m]
#: exceeds :data:`~youbotsim.skills.arm.CARRY_HEIGHT` (the carry pose's fingertips would
#: sweep through the placed part's top)
CARRY_CLEARANCE = 0.035


class PlaceAtPose(ChainSkill):
    """Place the held part (``ctx.held``) at ``T_world_part``.

    Args:
        ctx: the robot's context; it must hold a part.
        T_world_part: target pose of the part frame.
        approach_yaw: heading of the base at the station [rad]; default: towards
            ``structure_center`` from outside (:func:`~youbotsim.skills.arm.outward_yaw`).
        structure_center: (x, y) of the structure [m] (the build area's origin).
        retreat: back away after the release.
        symmetric: the part looks the same turned by pi about its vertical axis (beams,
            cubes), so the target may be reached with the part turned by pi if that needs
            less wrist rotation (and keeps the held part clear of the base).
    """

    name = "place"

    def __init__(
        self,
        ctx: RobotContext,
        T_world_part: Pose,
        approach_yaw: float | None = None,
        structure_center: Sequence[float] = (0.0, 0.0),
        retreat: bool = True,
        symmetric: bool = True,
    ) -> None:
        super().__init__()
        if ctx.held is None:
            raise PlanningError(f"{ctx.name} holds no part to place")
        self.ctx = ctx
        self.held = ctx.held
        self.target = T_world_part
        ik = ctx.ik
        self.symmetric = symmetric
        self.approach_yaw = approach_yaw
        self.structure_center = tuple(structure_center)
        # reachability, checked now so a bad target fails at once
        self.high = False  # a high target: see the module docstring
        self._options = self._plan_options()
        self.T_world_part, self.T_tool_target, self.station = self._options[0][1:4]
        self._withdraw_plan: list[np.ndarray] = self._options[0][4]
        self.clearance: float = self._options[0][5]
        self._approach_plan: list[np.ndarray] = self._options[0][6]
        self.goal: NavGoal | None = None
        p = ctx.params
        steps = [
            ("carry_pose", lambda o: MoveArm(ctx, [self._carry(o.q_arm)])),
            ("navigate", self._navigate),
            ("localize", lambda o: Localize(ctx)),
            ("above", self._above),
            ("relocalize", lambda o: Localize(ctx, n=3)),
            ("lower", self._lower),
            ("open", self._open),
            ("withdraw", self._withdraw),
        ]
        carry_empty = ("carry_empty", lambda o: MoveArm(ctx, [carry_pose(ik, q_ref=o.q_arm)]))
        backs = retreat and p.retreat_distance > 0.0
        if (self.high or float(self.T_tool_target[2, 3]) + CARRY_CLEARANCE > CARRY_HEIGHT) and backs:
            # the carry pose is over the structure from a high station: back away first
            steps += [("retreat", self._retreat), carry_empty]
        else:
            steps.append(carry_empty)
            if backs:
                steps.append(("retreat", self._retreat))
        self.chain = Chain(steps)

    def _carry(self, q_arm: np.ndarray) -> np.ndarray:
        if not self.high:
            return carry_pose(self.ctx.ik, self.held.T_tool_part, q_ref=q_arm)
        # the pitched carry pose of a plan, in the station's frame (the base has the station's
        # heading wherever it is): the way whose carry pose needs the least wrist rotation
        # (turning a held beam by pi here swings it into the robot)
        best = None
        for option in self._options:
            q = solve_tool(self.ctx.ik, option[6][0], option[3], q_arm)
            if best is None or abs(q[4] - q_arm[4]) < abs(best[0][4] - q_arm[4]):
                best = (q, option)
        assert best is not None
        self._select(best[1])
        return best[0]

    def _select(self, option: tuple[Any, ...]) -> None:
        (_, self.T_world_part, self.T_tool_target, self.station, self._withdraw_plan, self.clearance,
         self._approach_plan) = option

    def _plan_options(self) -> list[tuple[Any, ...]]:
        """Every reachable way to put the part at its target: (joint 5 at the target [rad],
        T_world_part, T_world_tool, station, withdraw tool waypoints after the release,
        last stroke's clearance [m], high approach tool waypoints (carry, over the target,
        the ramp down; empty for the usual way)).

        The usual way (station at ``place_reach``, lowered from ``place_clearance``, lifted
        straight up by ``lift_height`` or less) when any is reachable; else the high-target
        way (module docstring), which sets :attr:`high`: the farthest station of
        :data:`HIGH_REACHES` from which everything is reachable."""
        ctx = self.ctx
        p = ctx.params
        T_nominal = pose_matrix(self.target)
        errors: list[str] = []
        j1_x = float(ctx.j1_xy[0])
        for high in (False, True):
            options: list[tuple[Any, ...]] = []
            for flip in ((0.0, math.pi) if self.symmetric else (0.0,)):
                T_part = T_nominal @ transform(yaw_rotation(flip), (0.0, 0.0, 0.0))
                T_tool = T_part @ inv(self.held.T_tool_part)
                p_grasp = T_tool[:3, 3]
                if not high:
                    yaw = (outward_yaw(p_grasp, self.structure_center) if self.approach_yaw is None
                           else float(self.approach_yaw))
                    station = station_facing(p_grasp, yaw, p.place_reach, j1_x)
                    try:
                        q = solve_tool(ctx.ik, T_tool, station)
                        solve_tool(ctx.ik, translate(T_tool, (0, 0, p.place_clearance)), station)
                        withdraw = [self._usual_withdraw(T_tool, station)]
                    except PlanningError as exc:
                        errors.append(f"usual way: {exc}")
                        continue
                    options.append((float(q[4]), T_part, T_tool, station, withdraw, p.place_clearance, []))
                    continue
                # high: face the structure square to the part (an off-centre grasp only shifts
                # the station sideways), so the pitch turns the part about its own x axis
                yaw = (outward_yaw(T_part[:3, 3], self.structure_center) if self.approach_yaw is None
                       else float(self.approach_yaw))
                found = None
                last = ""
                for reach in (r for r in HIGH_REACHES if r <= p.place_reach):
                    station = station_facing(p_grasp, yaw, reach, j1_x)
                    try:
                        q = solve_tool(ctx.ik, T_tool, station)
                        approach, clearance = self._high_approach(T_tool, station, reach)
                        withdraw = self._high_withdraw(T_tool, station)
                    except PlanningError as exc:
                        last = str(exc)
                        continue
                    found = (float(q[4]), T_part, T_tool, station, withdraw, clearance, approach)
                    break
                if found is None:
                    errors.append(f"high way: {last}")
                    continue
                options.append(found)
            if options:
                self.high = high
                return options
        raise PlanningError(f"placement of {self.held.part_name} unreachable: {'; '.join(errors)}")

    def _pitched(self, T_tool: "np.ndarray", station: Sequence[float], dz: float, pitch: float) -> "np.ndarray":
        """``T_tool`` raised by ``dz`` [m] with its approach pitched outwards by ``pitch`` [rad]
        in joint 1's plane from ``station`` (the fingers still close across the same axis)."""
        y = T_tool[:3, 1]
        return tool_target(T_tool[:3, 3] + np.array([0.0, 0.0, dz]), math.atan2(-y[0], y[1]), station, pitch,
                           self.ctx.j1_xy)

    def _ramp(self, T_tool: "np.ndarray", station: Sequence[float], dz0: float, p0: float, dz1: float,
              p1: float) -> list["np.ndarray"]:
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
            T = self._pitched(T_tool, station, dz0 + (dz1 - dz0) * f, p0 + (p1 - p0) * f)
            seed = solve_tool(self.ctx.ik, T, station, seed)
            out.append(T)
        return out

    def _high_approach(self, T_tool: "np.ndarray", station: Sequence[float], reach: float) -> tuple[list["np.ndarray"], float]:
        """(tool waypoints of a high approach: the pitched carry pose, over the target, the
        ramp down to the last stroke's start; that clearance [m]), checked reachable.

        Raises:
            PlanningError: none of :data:`HIGH_APPROACHES` x :data:`HIGH_CLEARANCES` reaches.
        """
        ik = self.ctx.ik
        heading = np.array([math.cos(station[2]), math.sin(station[2]), 0.0])
        last: PlanningError | None = None
        for dz, pitch in HIGH_APPROACHES:
            for clearance in HIGH_CLEARANCES:
                try:
                    T_over = self._pitched(T_tool, station, dz, pitch)
                    solve_tool(ik, T_over, station)
                    T_carry = self._pitched(translate(T_tool, -(reach - CARRY_REACH) * heading), station, dz, pitch)
                    solve_tool(ik, T_carry, station)
                    ramp = self._ramp(T_tool, station, dz, pitch, clearance, 0.0)
                except PlanningError as exc:
                    last = exc
                    continue
                return [T_carry, T_over] + ramp, clearance
        raise PlanningError(f"no high approach: {last}")

    def _high_withdraw(self, T_tool: "np.ndarray", station: Sequence[float]) -> list["np.ndarray"]:
        """Tool waypoints of a high withdraw (the pitch ramp up of :data:`HIGH_WITHDRAWS`),
        checked reachable.

        Raises:
            PlanningError: none reaches.
        """
        last: PlanningError | None = None
        for dz, pitch in HIGH_WITHDRAWS:
            try:
                return self._ramp(T_tool, station, -self.ctx.params.place_press, 0.0, dz, pitch)
            except PlanningError as exc:
                last = exc
        raise PlanningError(f"no high withdraw: {last}")

    def _usual_withdraw(self, T_tool: "np.ndarray", station: tuple[float, float, float]) -> "np.ndarray":
        """End of the straight lift after the release: ``lift_height`` above the target, or
        the highest of :data:`USUAL_LIFTS` the arm reaches from ``station`` (top-down reach
        shrinks with height).

        Raises:
            PlanningError: none is reachable.
        """
        p = self.ctx.params
        T_release = translate(T_tool, (0, 0, -p.place_press))
        last: PlanningError | None = None
        for lift in (p.lift_height,) + tuple(h for h in USUAL_LIFTS if h < p.lift_height):
            T_up = translate(T_tool, (0, 0, lift))
            try:
                vertical_path(self.ctx.ik, T_release, T_up, station, n=2)
            except PlanningError as exc:
                last = exc
                continue
            return T_up
        raise PlanningError(f"no straight lift after the release: {last}")

    def _navigate(self, obs: RobotObservation) -> Skill:
        # the way that needs the least wrist rotation from the carry pose
        if not self.high:  # (a high placement chose its way with its carry pose)
            q5 = float(obs.q_arm[4])
            self._select(min(self._options, key=lambda o: abs(o[0] - q5)))
        q_carry = self._carry(obs.q_arm)
        marker = self.ctx.ik.arm_marker_position(q_carry, self.station)
        self.goal = NavGoal(base_pose=self.station, arm_target_xy=(float(marker[0]), float(marker[1])))
        return Navigate(self.ctx, self.goal)

    def _above(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        ik = self.ctx.ik
        if self.high:
            # over the target, pitched and high, then lowered and turned level (the plan's world
            # poses, solved from the fresh base estimate)
            path: list[np.ndarray] = []
            for T in self._approach_plan[1:]:
                path.append(solve_tool(ik, T, base, path[-1] if path else obs.q_arm))
            return MoveArm(self.ctx, path)
        # turn the part high up (at carry height, clear of the base), then go down to the
        # clearance height above the target
        T = translate(self.T_tool_target, (0, 0, self.clearance))
        T_high = T.copy()
        T_high[2, 3] = max(T[2, 3], CARRY_HEIGHT)
        q_high = solve_tool(ik, T_high, base, obs.q_arm)
        return MoveArm(self.ctx, [q_high, solve_tool(ik, T, base, q_high)])

    def _lower(self, obs: RobotObservation) -> Skill:
        return lower_to(self.ctx, obs.q_arm, self.T_tool_target)

    def _open(self, obs: RobotObservation) -> Skill:
        self.ctx.held = None
        return Gripper(self.ctx, close=False)

    def _withdraw(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        p = self.ctx.params
        ik = self.ctx.ik
        T_from = translate(self.T_tool_target, (0, 0, -p.place_press))
        if not self.high:
            return MoveArm(self.ctx, vertical_path(ik, T_from, self._withdraw_plan[0], base, n=2),
                           p.approach_speed_scale)
        path: list[np.ndarray] = []
        for T in self._withdraw_plan:
            path.append(solve_tool(ik, T, base, path[-1] if path else obs.q_arm))
        return MoveArm(self.ctx, path, p.approach_speed_scale)

    def _retreat(self, obs: RobotObservation) -> Skill:
        goal = backed_off(self.station, self.ctx.params.retreat_distance)
        return Navigate(self.ctx, NavGoal(base_pose=goal))


def lower_to(ctx: RobotContext, q_arm: np.ndarray, T_tool_target: np.ndarray) -> MoveArm:
    """The straight vertical stroke that sets a held part down: from where the tool is now
    (FK of the encoders ``q_arm`` [rad] on the fresh base estimate: arm motions can turn a
    parked base a little) to ``place_press`` below ``T_tool_target``, at the approach speed."""
    base = ctx.base_estimate
    assert base is not None
    p = ctx.params
    T_from = ctx.ik.tool_pose(q_arm, base)
    T_to = translate(T_tool_target, (0, 0, -p.place_press))
    return MoveArm(ctx, vertical_path(ctx.ik, T_from, T_to, base), p.approach_speed_scale)
