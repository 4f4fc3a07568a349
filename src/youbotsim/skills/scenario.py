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
from typing import TYPE_CHECKING, Callable

import numpy as np

from youbotsim import assets
from youbotsim.blueprint import Blueprint, load_blueprint
from youbotsim.errors import ConfigError, PhysicsError, PlanningError
from youbotsim.motion.ik import ArmIK
from youbotsim.skills.base import Radio, RobotContext, SkillStatus, arena_cost_map
from youbotsim.motion.navigation import CostMap
from youbotsim.skills.handoff import (
    HandoffCell,
    HandoffGiver,
    HandoffReceiver,
    cell_facing,
    giver_grasp_plan,
    handoff_outcome,
)
from youbotsim.skills.params import SkillParams
from youbotsim.skills.pick import PickFromCache
from youbotsim.physics.world import World, WorldConfig

if TYPE_CHECKING:
    from youbotsim.physics.scene import TeamScene

BLUEPRINTS = assets.blueprints_dir()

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


def make_context(world: World, name: str, params: SkillParams, cost_map=None, priority: float = 0.0) -> RobotContext:
    """A robot context with its own reduced-model IK and radio."""
    return RobotContext(name, ArmIK(), params, cost_map or arena_cost_map(world.scene),
                        Radio(world.network, name), priority=priority)


def square_blueprint() -> Blueprint:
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
    from youbotsim.physics.scene import TeamConfig, build_team_scene

    params = params or SkillParams()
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
    giver: HandoffGiver | None = None
    receiver = HandoffReceiver(rctx, giver_name, slot.part_name, slot.type_name, cell)
    t_offer: float | None = None
    t_lift: float | None = None
    reason: str | None = None
    t_done: float | None = None
    try:
        while world.t < max_time:
            g_skill = giver if giver is not None else pick
            world.tick({giver_name: g_skill.step, receiver_name: receiver.step})
            if on_tick is not None:
                on_tick(world)
            if giver is None and pick.done:
                if pick.status == SkillStatus.FAILED:
                    reason = f"giver's pick: {pick.reason}"
                    break
                giver = HandoffGiver(gctx, receiver_name, cell)
            if giver is not None and giver.status == SkillStatus.FAILED and giver.offers_sent == 0:
                reason = f"giver: {giver.reason}"
                break
            if giver is not None and t_offer is None and giver.offers_sent > 0:
                t_offer = world.t
            if t_lift is None and receiver.phase in ("lift", "carry", "retreat", "done") and receiver.t_grasped is not None:
                t_lift = world.t
            if receiver.done and (giver is None or giver.done):
                t_done = world.t if t_done is None else t_done
                if world.t - t_done >= settle_time:
                    break
            elif receiver.status == SkillStatus.FAILED and t_done is None:
                t_done = world.t
        else:
            reason = f"timed out after {max_time:g} s (receiver: {receiver.phase}, giver: {(giver or pick).phase})"
    except PhysicsError as exc:
        reason = str(exc)
    except PlanningError as exc:
        reason = f"planning: {exc}"
    wall = time.perf_counter() - t_wall
    out = handoff_outcome(world, slot.part_name, giver_name, receiver_name)
    success = out.success and reason is None
    if not success and reason is None:
        reason = out.reason
        skill_reason = receiver.reason or (giver.reason if giver else pick.reason)
        if skill_reason:
            reason = f"{reason} ({skill_reason})"
    pose_err, yaw_err = _grasp_error(world, rctx, slot.part_name)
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
        part_name=slot.part_name,
        on_floor=bool(giver.on_floor) if giver is not None else False,
    )


def _scenario_cost_map(scene: "TeamScene", params: SkillParams, cell: HandoffCell) -> CostMap:
    """The arena's cost map (:data:`SCENARIO_MAP_MARGIN`), its margin grown until the giver's
    retreat goal behind its station is inside with room for the robot (the default margin
    where that suffices, so the square's scenario keeps its map)."""
    x, y, yaw = cell.giver_station
    d = params.retreat_distance
    gx, gy = x - d * math.cos(yaw), y - d * math.sin(yaw)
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
    """How far the part is from where the receiver believes it holds it (ground truth vs belief)."""
    from youbotsim.skills.arm import pose_matrix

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
