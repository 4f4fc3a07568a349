"""Place the held part at a pose (paper §VI: precise placement at a blueprint pose).

Protocol: carry pose; navigate to a placement station outside the structure, facing it, so the
approach lies in joint 1's vertical plane and the tool comes straight down; average fixes into a
base estimate; bring the part above its target pose (turning it at carry height, clear of the
base), re-localize (arm motions can turn a parked base by ~10 mrad: its yaw servo is
force-limited), lower it along a straight vertical line to the target (``place_press`` below, so it is set down, not dropped), open, lift the empty
gripper straight up, take the carry pose, back away by ``retreat_distance``.

**High targets.** The top-down reach shrinks with height (joint 4's range): at the tower's
top layer (grasp 0.228 m) neither the usual pre-place height (+``place_clearance``) nor the
straight lift (+``lift_height``) is reachable, and the open fingertips (0.012 m below the tool
point) cannot rise above the grip area's top (0.013 m above it) at all. There the skill keeps
the tool vertical (the part level) and: stands closer (:data:`HIGH_REACHES`), square to the
part, carries the part at the pre-place height so it passes over the layer below, lowers it
from just :data:`HIGH_CLEARANCES` above its target, and after the release slides the open fingers along
the part's x axis off the raised grip area (into the gap before the end support), lifts them
as far as reachable (above the flat section), draws them back towards the base, and backs
away before taking the carry pose.

The skill succeeds when the motions are done. Whether the placement succeeded is ground truth
(:meth:`~youbotsim.world.World.placement_error`) for the world and the metrics, not for the agent.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from youbotsim.blueprint import Pose
from youbotsim.errors import PlanningError
from youbotsim.navigation import NavGoal
from youbotsim.network import Envelope
from youbotsim.ik import transform, yaw_rotation
from youbotsim.skills.arm import (
    CARRY_HEIGHT,
    carry_pose,
    inv,
    outward_yaw,
    pose_matrix,
    solve_tool,
    station_facing,
    translate,
    vertical_path,
)
from youbotsim.skills.base import Chain, Gripper, Localize, MoveArm, Navigate, RobotContext, Skill
from youbotsim.world import RobotCommand, RobotObservation

#: joint 1 to grasp point at a high placement's station, tried farthest first [m]: the base's
#: front edge is then reach - 0.118 m from the grasp point (0.027 m from a log-cabin
#: structure's outer edge at 0.18 m), and the navigator keeps the base centre 0.30 m from the
#: parts (team.PART_CLEARANCE on a 0.05 m grid), so the farthest reachable is best
HIGH_REACHES = (0.205, 0.2, 0.195, 0.19, 0.185, 0.18)
#: a high placement is lowered from this far above its target, highest reachable first [m]
#: (the part's bottom that far above the layer below); the carry pose on the way in is as high
HIGH_CLEARANCES = (0.010, 0.008, 0.006)
#: half-length of the raised grip area along the part's x axis, per part type [m]
#: (/work/brief/parts.md: the beam's 0.140 m); the high-target withdraw slides off its end
GRIP_HALF_LENGTH = {"beam": 0.070}
#: half-width of a finger along the part's x axis (0.0095 m, youbot.xml) plus a margin [m].
#: For the beam the slid fingers (0.071 ... 0.090 m from the centre) then fit the 20 mm gap
#: between the grip area's end (0.070 m) and the end support's inner corner (0.090 m) with
#: 0.5 mm either side: the draw-back passes that corner
FINGER_HALF_WIDTH = 0.010
#: after the slide, the open fingers are drawn back this far towards the base [m]: the far
#: finger (0.0325 m out) passes the flat section (0.010 m half-width) with a margin
HIGH_DRAW_BACK = 0.05
#: shorter straight lifts after a release tried when ``lift_height`` is out of reach [m]; the
#: least lifts the fingertips (0.012 m below the tool point) 3 mm above the top of a 40 mm
#: part grasped at its centre
USUAL_LIFTS = (0.06, 0.045, 0.035)
#: the empty carry pose comes after the retreat when the placed part's top may be this close
#: below the carry height's fingertips or higher: the target tool height plus this [m] (the
#: part's top above the tool point, the fingertips below it, 11 mm margin) above
#: :data:`~youbotsim.skills.arm.CARRY_HEIGHT`
CARRY_CLEARANCE = 0.035
#: lifts tried after the slide, first reachable wins [m] (fingertips above the flat section
#: top, 0.011 m below the tool point at the release, need 0.006 m or more)
HIGH_LIFTS = (0.012, 0.010, 0.008, 0.006)


class PlaceAtPose(Skill):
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
        self.clearance = self._options[0][5]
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

    @property
    def carry_height(self) -> float:
        """Tool height of the carry pose on the way in [m]."""
        if not self.high:
            return CARRY_HEIGHT
        return max(CARRY_HEIGHT, float(self.T_tool_target[2, 3]) + self.clearance)

    def _carry(self, q_arm: np.ndarray) -> np.ndarray:
        return carry_pose(self.ctx.ik, self.held.T_tool_part, q_ref=q_arm, height=self.carry_height)

    def _plan_options(self) -> list[tuple[float, "np.ndarray", "np.ndarray", tuple[float, float, float], list["np.ndarray"], float]]:
        """Every reachable way to put the part at its target: (joint 5 at the target [rad],
        T_world_part, T_world_tool, station, withdraw tool waypoints after the release,
        pre-place clearance [m]).

        The usual way (station at ``place_reach``, lowered from ``place_clearance``, lifted
        straight up by ``lift_height`` or less) when any is reachable; else the high-target
        way (module docstring), which sets :attr:`high`: the farthest station of
        :data:`HIGH_REACHES` (the most room for the base) with the highest clearance of
        :data:`HIGH_CLEARANCES` that reaches everything."""
        ctx = self.ctx
        p = ctx.params
        T_nominal = pose_matrix(self.target)
        errors: list[str] = []
        j1_x = float(ctx.j1_xy[0])
        for high in (False, True):
            options = []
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
                    options.append((float(q[4]), T_part, T_tool, station, withdraw, p.place_clearance))
                    continue
                # high: face the structure square to the part (an off-centre grasp only shifts
                # the station sideways), so the fingers' draw-back runs along the heading
                yaw = (outward_yaw(T_part[:3, 3], self.structure_center) if self.approach_yaw is None
                       else float(self.approach_yaw))
                found = None
                last = ""
                for reach in (r for r in HIGH_REACHES if r <= p.place_reach):
                    station = station_facing(p_grasp, yaw, reach, j1_x)
                    try:
                        q = solve_tool(ctx.ik, T_tool, station)
                        withdraw = self._high_withdraw(T_tool, T_part, station)
                    except PlanningError as exc:
                        last = str(exc)
                        continue
                    for clearance in HIGH_CLEARANCES:
                        z = float(T_tool[2, 3]) + clearance
                        try:
                            solve_tool(ctx.ik, translate(T_tool, (0, 0, clearance)), station)
                            carry_pose(ctx.ik, self.held.T_tool_part, height=max(CARRY_HEIGHT, z))
                        except PlanningError as exc:
                            last = str(exc)
                            continue
                        found = (float(q[4]), T_part, T_tool, station, withdraw, clearance)
                        break
                    if found is not None:
                        break
                if found is None:
                    errors.append(f"high way: {last}")
                    continue
                options.append(found)
            if options:
                self.high = high
                return options
        raise PlanningError(f"placement of {self.held.part_name} unreachable: {'; '.join(errors)}")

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

    def _high_withdraw(self, T_tool: "np.ndarray", T_part: "np.ndarray",
                       station: tuple[float, float, float]) -> list["np.ndarray"]:
        """Tool waypoints of the high-target withdraw (module docstring), checked reachable
        from ``station``: slide along the part's x axis until the fingers clear the grip
        area's end (the nearer end from where the part is held), lift, draw back along the
        part's y axis towards the station.

        Raises:
            PlanningError: the part type has no known grip area, or no such path is reachable.
        """
        ik = self.ctx.ik
        half = GRIP_HALF_LENGTH.get(self.held.type_name)
        if half is None:
            raise PlanningError(f"no high-target withdraw for part type {self.held.type_name}")
        T_release = translate(T_tool, (0, 0, -self.ctx.params.place_press))
        x_grasp = float(inv(self.held.T_tool_part)[0, 3])  # tool point along the part's x [m]
        x_part = T_part[:3, 0].copy()
        x_part[2] = 0.0
        x_part /= float(np.linalg.norm(x_part))
        y_part = np.array([-x_part[1], x_part[0], 0.0])
        to_station = np.array([station[0], station[1], 0.0]) - T_release[:3, 3]
        back = y_part if float(y_part @ to_station) > 0.0 else -y_part
        reasons = []
        ends = sorted((half + FINGER_HALF_WIDTH, -(half + FINGER_HALF_WIDTH)), key=lambda e: abs(e - x_grasp))
        for end in ends:
            T_slid = translate(T_release, (end - x_grasp) * x_part)
            try:
                path = vertical_path(ik, T_release, T_slid, station)
            except PlanningError as exc:
                reasons.append(str(exc))
                continue
            for lift in HIGH_LIFTS:
                T_up = translate(T_slid, (0, 0, lift))
                T_back = translate(T_up, HIGH_DRAW_BACK * back)
                try:
                    solve_tool(ik, T_up, station, path[-1])
                    vertical_path(ik, T_up, T_back, station, n=2)
                except PlanningError as exc:
                    reasons.append(str(exc))
                    continue
                return [T_slid, T_up, T_back]
        raise PlanningError(f"no high-target withdraw: {'; '.join(reasons[:2])}")

    def _navigate(self, obs: RobotObservation) -> Skill:
        # the way that needs the least wrist rotation from the carry pose
        q5 = float(obs.q_arm[4])
        best = min(self._options, key=lambda o: abs(o[0] - q5))
        _, self.T_world_part, self.T_tool_target, self.station, self._withdraw_plan, self.clearance = best
        q_carry = self._carry(obs.q_arm)
        marker = self.ctx.ik.arm_marker_position(q_carry, self.station)
        self.goal = NavGoal(base_pose=self.station, arm_target_xy=(float(marker[0]), float(marker[1])))
        return Navigate(self.ctx, self.goal)

    def _above(self, obs: RobotObservation) -> Skill:
        # turn the part high up (at carry height, clear of the base), then go down to the
        # clearance height above the target
        base = self.ctx.base_estimate
        assert base is not None
        ik = self.ctx.ik
        z_carry = self.carry_height
        T = translate(self.T_tool_target, (0, 0, self.clearance))
        T_high = T.copy()
        T_high[2, 3] = max(T[2, 3], z_carry)
        q_high = solve_tool(ik, T_high, base, obs.q_arm)
        return MoveArm(self.ctx, [q_high, solve_tool(ik, T, base, q_high)])

    def _lower(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        p = self.ctx.params
        # from where the tool is now (FK of the encoders on the fresh base estimate: arm motions
        # can turn a parked base a little)
        T_from = self.ctx.ik.tool_pose(obs.q_arm, base)
        T_to = translate(self.T_tool_target, (0, 0, -p.place_press))
        return MoveArm(self.ctx, vertical_path(self.ctx.ik, T_from, T_to, base), p.approach_speed_scale)

    def _open(self, obs: RobotObservation) -> Skill:
        self.ctx.held = None
        return Gripper(self.ctx, close=False)

    def _withdraw(self, obs: RobotObservation) -> Skill:
        base = self.ctx.base_estimate
        assert base is not None
        p = self.ctx.params
        T_from = translate(self.T_tool_target, (0, 0, -p.place_press))
        if not self.high:
            return MoveArm(self.ctx, vertical_path(self.ctx.ik, T_from, self._withdraw_plan[0], base, n=2),
                           p.approach_speed_scale)
        T_slid, T_up, T_back = self._withdraw_plan
        path = vertical_path(self.ctx.ik, T_from, T_slid, base)
        path.append(solve_tool(self.ctx.ik, T_up, base, path[-1]))
        path += vertical_path(self.ctx.ik, T_up, T_back, base, n=2)
        return MoveArm(self.ctx, path, p.approach_speed_scale)

    def _retreat(self, obs: RobotObservation) -> Skill:
        x, y, yaw = self.station
        d = self.ctx.params.retreat_distance
        goal = (x - d * math.cos(yaw), y - d * math.sin(yaw), yaw)
        return Navigate(self.ctx, NavGoal(base_pose=goal))

    @property
    def phase(self) -> str:
        return self.chain.phase

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        cmd = self.chain.step(obs, inbox)
        if not self.done and self.chain.done:
            if self.chain.status.value == "succeeded":
                self.succeed(obs.t)
            else:
                self.fail(obs.t, self.chain.reason or "failed")
        return cmd
