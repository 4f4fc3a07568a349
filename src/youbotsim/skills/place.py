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
from typing import Sequence

import numpy as np

from youbotsim.blueprint import Pose
from youbotsim.errors import PlanningError
from youbotsim.motion.navigation import NavGoal
from youbotsim.motion.planar import backed_off
from youbotsim.skills.arm import (
    CARRY_HEIGHT,
    carry_pose,
    inv,
    outward_yaw,
    pose_matrix,
    solve_tool,
    translate,
    vertical_path,
)
from youbotsim.skills.base import Chain, ChainSkill, Gripper, Localize, MoveArm, Navigate, RobotContext, Skill
from youbotsim.skills.place_plan import (  # noqa: F401  (re-exported: the constants' old home)
    HIGH_APPROACHES,
    HIGH_CLEARANCES,
    HIGH_REACHES,
    HIGH_WITHDRAWS,
    RAMP_POINTS,
    USUAL_LIFTS,
    PlacementPlan,
    plan_placement,
)
from youbotsim.motion.ik import transform, yaw_rotation
from youbotsim.physics.world import RobotObservation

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
        plans: the ways to choose from (:func:`~youbotsim.skills.place_plan.plan_placement`
            for the held grasp, all the usual or all the high way, e.g. one station candidate
            of the site plan with the part either way round); the skill takes the one needing
            the least wrist rotation. Default: planned from ``approach_yaw`` /
            ``structure_center``.
        retreat_pose: where to back off to after the release (x [m], y [m], yaw [rad]);
            default ``retreat_distance`` straight back.
        carry_height: height of the carry pose it drives in with, turns the part at and
            returns to after the release [m] (default
            :data:`~youbotsim.skills.arm.CARRY_HEIGHT`): raised where the carried part would
            pass over a taller placed part (:mod:`youbotsim.site.sweep`).
        straight: drive in to the station and back off along straight lines, not the grid
            path (:attr:`~youbotsim.motion.navigation.NavGoal.straight`).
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
        plans: Sequence[PlacementPlan] | None = None,
        retreat_pose: Sequence[float] | None = None,
        carry_height: float | None = None,
        straight: bool = False,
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
        #: where the robot backs off to after the release (default: ``retreat_distance``
        #: straight back from the station)
        self.retreat_pose = None if retreat_pose is None else tuple(float(v) for v in retreat_pose)
        #: the carry pose's height (``None``: CARRY_HEIGHT) and whether the drives are straight
        self.carry_height = None if carry_height is None else float(carry_height)
        self.straight = bool(straight)
        carry_h = CARRY_HEIGHT if self.carry_height is None else self.carry_height
        # reachability, checked now so a bad target fails at once
        self._options: list[PlacementPlan] = list(plans) if plans is not None else self._plan_options()
        if not self._options:
            raise PlanningError(f"placement of {self.held.part_name}: no plan given")
        if len({o.high for o in self._options}) > 1:
            raise PlanningError("the alternatives of one placement must all take the same way")
        #: a high target: see the module docstring
        self.high = self._options[0].high
        self._select(self._options[0])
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
        carry_empty = ("carry_empty", lambda o: MoveArm(ctx, [carry_pose(ik, q_ref=o.q_arm, height=self.carry_height)]))
        backs = retreat and p.retreat_distance > 0.0
        if (self.high or float(self.T_tool_target[2, 3]) + CARRY_CLEARANCE > carry_h) and backs:
            # the carry pose is over the structure from a high station: back away first
            steps += [("retreat", self._retreat), carry_empty]
        else:
            steps.append(carry_empty)
            if backs:
                steps.append(("retreat", self._retreat))
        self.chain = Chain(steps)

    def _carry(self, q_arm: np.ndarray) -> np.ndarray:
        if not self.high:
            return carry_pose(self.ctx.ik, self.held.T_tool_part, q_ref=q_arm, height=self.carry_height)
        # the pitched carry pose of a plan, in the station's frame (the base has the station's
        # heading wherever it is): the way whose carry pose needs the least wrist rotation
        # (turning a held beam by pi here swings it into the robot)
        best = None
        for option in self._options:
            q = solve_tool(self.ctx.ik, option.approach[0], option.station, q_arm)
            if best is None or abs(q[4] - q_arm[4]) < abs(best[0][4] - q_arm[4]):
                best = (q, option)
        assert best is not None
        self._select(best[1])
        return best[0]

    def _select(self, option: PlacementPlan) -> None:
        self.plan = option
        self.T_world_part = option.T_world_part
        self.T_tool_target = option.T_world_tool
        self.station = option.station
        self._withdraw_plan: list[np.ndarray] = list(option.withdraw)
        self.clearance: float = option.clearance
        self._approach_plan: list[np.ndarray] = list(option.approach)

    def _plan_options(self) -> list[PlacementPlan]:
        """Without given plans: every reachable way from the straight-in heading towards
        ``structure_center`` (or ``approach_yaw``), for the target and (``symmetric``) the
        target turned by pi: the usual way when any reaches, else the high way (which faces
        the structure square to the part)."""
        T_nominal = pose_matrix(self.target)
        errors: list[str] = []
        for high in (False, True):
            options: list[PlacementPlan] = []
            for flip in ((0.0, math.pi) if self.symmetric else (0.0,)):
                T_part = T_nominal @ transform(yaw_rotation(flip), (0.0, 0.0, 0.0))
                T_tool = T_part @ inv(self.held.T_tool_part)
                toward = T_part[:3, 3] if high else T_tool[:3, 3]
                yaw = outward_yaw(toward, self.structure_center) if self.approach_yaw is None else float(self.approach_yaw)
                try:
                    options.append(plan_placement(self.ctx.ik, self.ctx.params, T_part, T_tool, yaw, ways=(high,)))
                except PlanningError as exc:
                    errors.append(str(exc))
            if options:
                return options
        raise PlanningError(f"placement of {self.held.part_name} unreachable: {'; '.join(errors)}")

    def _navigate(self, obs: RobotObservation) -> Skill:
        # the way that needs the least wrist rotation from the carry pose
        if not self.high:  # (a high placement chose its way with its carry pose)
            q5 = float(obs.q_arm[4])
            self._select(min(self._options, key=lambda o: abs(o.q5 - q5)))
        q_carry = self._carry(obs.q_arm)
        marker = self.ctx.ik.arm_marker_position(q_carry, self.station)
        self.goal = NavGoal(base_pose=self.station, arm_target_xy=(float(marker[0]), float(marker[1])),
                            straight=self.straight)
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
        T_high[2, 3] = max(T[2, 3], CARRY_HEIGHT if self.carry_height is None else self.carry_height)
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

    def retreat_goal(self) -> tuple[float, float, float]:
        """Where the robot backs off to after the release: :attr:`retreat_pose`, or
        ``retreat_distance`` straight back from the station."""
        if self.retreat_pose is not None:
            return self.retreat_pose  # type: ignore[return-value]
        return backed_off(self.station, self.ctx.params.retreat_distance)

    def _retreat(self, obs: RobotObservation) -> Skill:
        goal = self.retreat_goal()
        return Navigate(self.ctx, NavGoal(base_pose=goal, straight=self.straight))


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
