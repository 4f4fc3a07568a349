"""Complete skill scenarios on the physics: one handoff trial, one pick-and-place.

Used by ``youbotsim handoff``, the tests and the benchmark. A trial builds the 2-robot team
scene of the square blueprint, runs the skills in closed loop through :meth:`World.tick` and
judges the outcome from ground truth only.

The handoff trial: ``youbot1`` (the delivery robot, giver) picks part 0 of a type from the cache
(by default beam 0 of the square blueprint, grasping it off-centre) and brings it to ``youbot0``
(the assembly robot, receiver), which turns in place to face north; the cell is in front of it
(:func:`~youbotsim.skills.handoff.cell_facing`). A part too short for two grippers side by side
(a cube of the stairs blueprint: ``part_type="blue_cube"``) is picked at its grasp site and handed
over on the floor (:func:`~youbotsim.skills.handoff.handoff_on_floor`), the same rule as the team's.
Once the receiver holds the part and has backed away, the trial waits ``settle_time`` and judges.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from youbotsim import assets
from youbotsim.blueprint import Blueprint, load_blueprint
from youbotsim.errors import ConfigError, PhysicsError, PlanningError
from youbotsim.motion.ik import ArmIK
from youbotsim.motion.navigation import CostMap
from youbotsim.motion.planar import backed_off
from youbotsim.physics.scene import CacheSlot, TeamConfig, TeamScene, build_team_scene
from youbotsim.physics.world import World, WorldConfig
from youbotsim.skills.arm import pose_matrix
from youbotsim.skills.base import Radio, RobotContext, Skill, SkillStatus, arena_cost_map
from youbotsim.skills.handoff_geometry import HandoffCell, cell_facing, giver_grasp_plan
from youbotsim.skills.handoff_giver import HandoffGiver
from youbotsim.skills.handoff_outcome import handoff_outcome
from youbotsim.skills.handoff_receiver import HandoffReceiver
from youbotsim.skills.params import SkillParams
from youbotsim.skills.pick import PickFromCache

BLUEPRINTS = assets.blueprints_dir()

#: receiver phases in which it is leaving with the part (the end of the handoff's duration)
LEAVING_PHASES = ("lift", "carry", "retreat", "done")

#: free floor the scenario's cost map adds around the start poses, the cache and the build
#: area [m] (the arena's default), grown by :func:`_scenario_cost_map` when the giver's
#: retreat would leave the map (the stairs' start poses leave less room than the square's)
SCENARIO_MAP_MARGIN = 1.5


@dataclass
class HandoffResult:
    """Outcome of one handoff trial.

    Attributes:
        success: ground truth: the receiver's fingers hold the part, off the floor.
        reason: why it failed: the ground-truth finding, with the first failing skill's own
            report in brackets.
        sim_time: simulated time of the whole trial (pick included) [s].
        handoff_duration: from the giver's first offer to the receiver starting to leave with
            the part (its lift or its retreat, whichever comes first) [s] (NaN if it never got
            that far).
        pose_error: distance of the part's grasp site from where the receiver believes it is
            (its tool pose times its belief), i.e. how far the part sits off its nominal grasp [m].
        yaw_error: the same for the part's yaw [rad].
        giver_reason, receiver_reason: the skills' own reports.
        collisions: robot-robot contacts seen (time, a, b).
        wall_time: wall-clock time of the trial [s].
        offers: offers the giver broadcast; attempts, retargets: the receiver's grasp attempts
            and re-aims at a newer offer.
        lifted_without_release: the receiver backed away after ``release_timeout`` without
            the giver's release report.
        part_name: the part handed over; on_floor: it was a floor handoff.
    """

    success: bool
    reason: str | None
    sim_time: float
    handoff_duration: float
    pose_error: float
    yaw_error: float
    giver_reason: str | None
    receiver_reason: str | None
    collisions: list = field(default_factory=list)
    wall_time: float = 0.0
    offers: int = 0
    attempts: int = 0
    retargets: int = 0
    lifted_without_release: bool = False
    part_name: str = ""
    on_floor: bool = False

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.nan


def make_context(world: World, name: str, params: SkillParams, cost_map: CostMap | None = None,
                 priority: float = 0.0) -> RobotContext:
    """A robot context with its own reduced-model IK and radio (``cost_map`` default: the
    arena's, :func:`~youbotsim.skills.base.arena_cost_map`)."""
    return RobotContext(name, ArmIK(), params, cost_map or arena_cost_map(world.scene),
                        Radio(world.network, name), priority=priority)


def square_blueprint() -> Blueprint:
    """The shipped square blueprint (the scenario's default scene)."""
    return load_blueprint(BLUEPRINTS / "square.yaml")


def scenario_blueprint(name: str) -> Blueprint:
    """A blueprint by file path, or by name among the repository's ``blueprints/``
    (``square``, ``stairs``, ...).

    Raises:
        ConfigError: no such file.
    """
    path = Path(name)
    if not path.suffix:
        path = BLUEPRINTS / f"{name}.yaml"
    if not path.is_file():
        raise ConfigError("handoff scenario", "blueprint", f"no blueprint file {str(path)!r}")
    return load_blueprint(path)


def check_scenario(blueprint: str, part_type: str | None) -> tuple[Blueprint, str]:
    """The scenario's blueprint and part type (default: its first), checked.

    Raises:
        ConfigError: no such blueprint, or the part type is not one of its types (key
            ``blueprint`` or ``part_type``).
    """
    bp = scenario_blueprint(blueprint)
    if part_type is None:
        part_type = next(iter(bp.part_types))
    if part_type not in bp.part_types:
        raise ConfigError("handoff scenario", "part_type",
                          f"{part_type!r} is not a part type of {bp.name} (types: {', '.join(bp.part_types)})")
    return bp, part_type


def run_handoff(
    seed: int,
    params: SkillParams | None = None,
    world_config: WorldConfig | None = None,
    *,
    max_time: float = 150.0,
    settle_time: float = 1.0,
    on_tick: Callable[[World], None] | None = None,
    receiver_params: SkillParams | None = None,
    blueprint: str = "square",
    part_type: str | None = None,
) -> HandoffResult:
    """One handoff trial (see the module doc). Deterministic for a seed.

    Args:
        seed: the trial's seed (localization noise, network latency).
        params: skill parameters of both robots (``grip_force`` is set on their grippers).
        receiver_params: the receiver's own parameters instead (e.g. only its grip weakened,
            the paper's second handoff failure).
        world_config: timing, localization and network.
        max_time: simulated time limit [s]; a trial still running then fails.
        settle_time: time after the receiver is done before judging [s].
        on_tick: called after every control period (e.g. to record video frames).
        blueprint: the scene's blueprint (see :func:`scenario_blueprint`).
        part_type: the type of the part handed over (default: the blueprint's first type).

    Raises:
        ConfigError: an unknown blueprint or part type.
    """
    trial = _HandoffTrial.build(seed, params or SkillParams(), receiver_params, world_config,
                                blueprint, part_type)
    reason = trial.run(max_time, settle_time, on_tick)
    wall = time.perf_counter() - trial.t_wall
    return trial.result(reason, wall)


@dataclass
class _HandoffTrial:
    """One handoff trial's world and skills, and the times it has seen so far [s]."""

    world: World
    gctx: RobotContext
    rctx: RobotContext
    slot: CacheSlot
    cell: HandoffCell
    pick: PickFromCache
    receiver: HandoffReceiver
    #: wall clock at the start (:func:`time.perf_counter`) [s]
    t_wall: float
    #: the giver's skill once its pick has succeeded
    giver: HandoffGiver | None = None
    #: the giver's first offer
    t_offer: float | None = None
    #: the receiver starts to leave with the part
    t_lift: float | None = None
    #: the receiver ended (and the giver, if it started)
    t_done: float | None = None

    @classmethod
    def build(cls, seed: int, params: SkillParams, receiver_params: SkillParams | None,
              world_config: WorldConfig | None, blueprint: str, part_type: str | None) -> "_HandoffTrial":
        """The scene, the world, both robots' contexts and first skills (see :func:`run_handoff`)."""
        rparams = receiver_params or params
        bp, part_type = check_scenario(blueprint, part_type)
        scene = build_team_scene(bp, TeamConfig(n_robots=2))
        world = World(scene, world_config or WorldConfig(), seed=seed)
        receiver_name, giver_name = world.robot_names[0], world.robot_names[1]
        world.set_grip_force(receiver_name, rparams.grip_force)
        world.set_grip_force(giver_name, params.grip_force)
        cm = arena_cost_map(scene, margin=SCENARIO_MAP_MARGIN)
        rctx = make_context(world, receiver_name, rparams, cm, priority=1.0)
        gctx = make_context(world, giver_name, params, cm, priority=0.0)
        slot = next(s for s in scene.cache.slots if s.type_name == part_type)
        x0, y0, _ = scene.start_poses[0]
        cell = cell_facing((x0, y0), math.pi / 2, rctx)
        rctx.cost_map = gctx.cost_map = _scenario_cost_map(scene, params, cell)
        t_wall = time.perf_counter()
        if bp.part_types[part_type].size[0] < 4.0 * params.handoff_grasp_offset:
            # too short for two grippers side by side (the team's rule): grasp at the grasp site
            pick = PickFromCache(gctx, slot)
        else:
            p_grasp, flip = giver_grasp_plan(gctx, slot, cell)
            pick = PickFromCache(gctx, slot, p_part_grasp=p_grasp, flip=flip)
        receiver = HandoffReceiver(rctx, giver_name, slot.part_name, slot.type_name, cell)
        return cls(world, gctx, rctx, slot, cell, pick, receiver, t_wall)

    @property
    def giver_skill(self) -> Skill:
        """What the giver runs now: its pick, then its handoff."""
        return self.giver if self.giver is not None else self.pick

    def run(self, max_time: float, settle_time: float, on_tick: Callable[[World], None] | None) -> str | None:
        """Step the world until the trial ends; why it failed early (``None``: it ran to its end)."""
        world = self.world
        try:
            while world.t < max_time:
                world.tick({self.gctx.name: self.giver_skill.step, self.rctx.name: self.receiver.step})
                if on_tick is not None:
                    on_tick(world)
                reason, over = self._after_tick(settle_time)
                if over:
                    return reason
            return (f"timed out after {max_time:g} s (receiver: {self.receiver.phase}, "
                    f"giver: {self.giver_skill.phase})")
        except PhysicsError as exc:
            return str(exc)
        except PlanningError as exc:
            return f"planning: {exc}"

    def _after_tick(self, settle_time: float) -> tuple[str | None, bool]:
        """Start the giver's handoff once its pick is done and note the trial's times;
        (why the trial failed, whether it is over)."""
        t = self.world.t
        pick, receiver = self.pick, self.receiver
        if self.giver is None and pick.done:
            if pick.status == SkillStatus.FAILED:
                return f"giver's pick: {pick.reason}", True
            self.giver = HandoffGiver(self.gctx, self.rctx.name, self.cell)
        giver = self.giver
        if giver is not None and giver.status == SkillStatus.FAILED and giver.offers_sent == 0:
            return f"giver: {giver.reason}", True
        if giver is not None and self.t_offer is None and giver.offers_sent > 0:
            self.t_offer = t
        if self.t_lift is None and receiver.phase in LEAVING_PHASES and receiver.t_grasped is not None:
            self.t_lift = t
        if receiver.done and (giver is None or giver.done):
            self.t_done = t if self.t_done is None else self.t_done
            if t - self.t_done >= settle_time:
                return None, True
        elif receiver.status == SkillStatus.FAILED and self.t_done is None:
            self.t_done = t
        return None, False

    def result(self, reason: str | None, wall: float) -> HandoffResult:
        """The trial's result, judged from ground truth; ``reason``: why it failed early,
        ``wall``: its wall-clock time [s]."""
        world, giver, pick, receiver = self.world, self.giver, self.pick, self.receiver
        part_name = self.slot.part_name
        out = handoff_outcome(world, part_name, self.gctx.name, self.rctx.name)
        success = out.success and reason is None
        if not success and reason is None:
            reason = out.reason
            skill_reason = receiver.reason or (giver.reason if giver else pick.reason)
            if skill_reason:
                reason = f"{reason} ({skill_reason})"
        pose_err, yaw_err = _grasp_error(world, self.rctx, part_name)
        t_lift, t_offer = self.t_lift, self.t_offer
        return HandoffResult(
            success=success,
            reason=None if success else reason,
            sim_time=world.t,
            handoff_duration=(t_lift - t_offer) if (t_lift is not None and t_offer is not None) else math.nan,
            pose_error=pose_err,
            yaw_error=yaw_err,
            giver_reason=(giver.reason if giver else pick.reason),
            receiver_reason=receiver.reason,
            collisions=list(world.robot_collisions),
            wall_time=wall,
            offers=giver.offers_sent if giver else 0,
            attempts=receiver.attempts,
            retargets=receiver.retargets,
            lifted_without_release=receiver.lift_without_release,
            part_name=part_name,
            on_floor=bool(giver.on_floor) if giver is not None else False,
        )


def _scenario_cost_map(scene: TeamScene, params: SkillParams, cell: HandoffCell) -> CostMap:
    """The arena's cost map (:data:`SCENARIO_MAP_MARGIN`), its margin grown until the giver's
    retreat goal behind its station is inside with room for the robot (the default margin
    where that suffices, so the square's scenario keeps its map)."""
    gx, gy, _ = backed_off(cell.giver_station, params.retreat_distance)
    need = scene.robot_geometry.radius + 0.01  # the map edge is lethal within a radius
    margin = SCENARIO_MAP_MARGIN
    for _ in range(10):
        cm = arena_cost_map(scene, margin=margin)
        x_max = cm.x_min + cm.nx * cm.resolution
        y_max = cm.y_min + cm.ny * cm.resolution
        short = max(cm.x_min + need - gx, gx + need - x_max, cm.y_min + need - gy, gy + need - y_max, 0.0)
        if short <= 0.0:
            return cm
        margin += short + cm.resolution
    return cm


def _grasp_error(world: World, ctx: RobotContext, part_name: str) -> tuple[float, float]:
    """How far the part is from where the receiver believes it holds it (ground truth vs belief):
    (distance [m], angle [rad])."""
    T_true = pose_matrix(world.truth_part_pose(part_name))
    held = ctx.held
    if held is None:
        return math.nan, math.nan
    # the receiver's belief: its true tool pose times its belief of the part in the tool
    pinch = world.truth_pinch(ctx.name)
    T_tool = pose_matrix(pinch)
    T_belief = T_tool @ held.T_tool_part
    dp = float(np.linalg.norm(T_true[:3, 3] - T_belief[:3, 3]))
    R = T_belief[:3, :3].T @ T_true[:3, :3]
    ang = math.acos(min(1.0, max(-1.0, 0.5 * (np.trace(R) - 1.0))))
    return dp, ang
