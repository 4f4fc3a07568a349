"""The decentralized team on the physics: the agents of :mod:`youbotsim.team.agents` driving skills.

The agents (Algorithm 1, the slot and handoff protocols, failure detection, Algorithms 2 and 3)
are the very ones the abstract simulator runs; here an activity is not a timer but a skill state
machine (:mod:`youbotsim.skills`) on that robot's body, stepped every control period by the
:class:`~youbotsim.physics.world.World`:

==================================  ===========================================================
agent activity                      skill on the robot
==================================  ===========================================================
``Travel`` to the task location     :class:`~youbotsim.skills.base.Navigate` to the robot's
                                    *home*: the receiver station of its handoff cell
``Travel`` to the cache             :class:`Navigate` to the station of the cache slot this
                                    robot will pick from (the cache assigns free slots)
``Fetch``                           :class:`~youbotsim.skills.pick.PickFromCache` of that slot,
                                    with a grasp that can be presented at the target's cell
``Travel`` to an assembly robot     :class:`Navigate` to this delivery robot's waiting pose at
                                    that robot's cell
``Handoff`` give / take             :class:`~youbotsim.skills.handoff.HandoffGiver` /
                                    :class:`~youbotsim.skills.handoff.HandoffReceiver`
``Place``                           :class:`~youbotsim.skills.place.PlaceAtPose` at the
                                    blueprint pose of the part the agent chose
==================================  ===========================================================

Every message, the agents' and the skills', goes through ``world.network``; the agents share no
mutable state (each has its own scheduler state, each robot its own
:class:`~youbotsim.skills.base.RobotContext`). An agent learns the outcome of an activity from
its own skill (what the robot believes: encoders, its fixes), never from ground truth; the
executor records ground truth beside it for the metrics (handoff outcomes, placement errors).

Layout (:func:`plan_layout`): up to three assembly robots work from the west, east and north
sides of the build area (:data:`SIDES`; the cache is south), matched to the directions of their
cells' centroids; each has a *home* :data:`HOME_RADIUS` from the origin, facing outward, and a
handoff cell in front of it (:func:`~youbotsim.skills.handoff.cell_facing`), so the delivery
robots hand parts over outside the build area, on the side away from the structure, and never
drive through it. With four or more, they share the west and east sides, :data:`SIDE_SPACING`
apart (their homes may then get in the way of each other's placement approaches). Each delivery robot has its own waiting pose behind each cell's
giver station, offset sideways, so a second delivery robot can queue while the first hands over.

The cache. The paper's cache is a consistent, known source location restocked by hand; the
executor plays it: it knows which slots still hold a part, hands each delivery robot a free
slot (away from slots other robots are heading to), counts the parts it may give out per type
(the supply n(λ)) and announces changes (:class:`~youbotsim.team.agents.SupplyChange`) and a periodic
:class:`~youbotsim.team.agents.SupplyStatus` from the network endpoint :data:`CACHE`.

Utilization. A robot is busy while an activity runs, except while a receiver waits for the
giver's first offer (the giver is still on its way): that is waiting, as the paper counts it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from youbotsim.team import agents as A
from youbotsim.blueprint import Blueprint
from youbotsim.errors import PlanningError
from youbotsim.motion.ik import ArmIK
from youbotsim.motion.navigation import CostMap, NavGoal
from youbotsim.physics.network import Envelope
from youbotsim.physics.scene import BUILD_AREA_HALF, CacheSlot, TeamScene
from youbotsim.skills.base import Chain, Navigate, Radio, RobotContext, Skill, SkillStatus, arena_cost_map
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
from youbotsim.skills.place import PlaceAtPose
from youbotsim.physics.world import RobotCommand, RobotObservation, World

CACHE = "cache"  #: network endpoint of the part cache

#: a placement starts this far behind the placement station, facing the structure [m]: the
#: robot turns out there (a 0.4 m circle clear of the structure) and drives straight in;
#: turning at the station knocks parts off
PLACE_APPROACH = 0.2
#: distance of an assembly robot's home (its base) from the build-area origin [m]: far enough
#: that a robot waiting at home does not block another's placement approach or its retreat
#: after the release (up to about 0.76 m out, e.g. the top layer's diagonal station plus
#: ``retreat_distance``) by the navigator's two radii plus margin (0.85 m), with 0.09 m to
#: spare. (1.55 m left 0.79 m: in the tower with 3 + 2 robots the north robot's retreat from
#: ``l5_east`` was blocked by the east robot at home, for good.)
HOME_RADIUS = 1.7
#: after a pick the robot backs straight out of its station this far before it turns [m]
PICK_BACK_OFF = 0.3

#: the robot centre keeps this far from the cache island and the structure's parts [m]: more
#: than the base's front half length (0.285 m), less than a pick or placement station's
#: distance to the part's edge (0.347 m for a beam)
PART_CLEARANCE = 0.30

#: free floor the navigation cost map adds around the scene's extents [m]: the handoff cells
#: and waiting poses lie up to about 3.35 m from the origin
COST_MAP_MARGIN = 3.6

#: headings of the sides of the build area an assembly robot works from, one robot per side
#: while they last: west, east, north (south is the cache's side)
SIDES = (math.pi, 0.0, 0.5 * math.pi)
#: lateral spacing of several assembly robots' homes on one side of the build area [m]
SIDE_SPACING = 1.0
#: delivery robots' waiting poses: this far behind the giver station [m] ...
WAIT_BACK = 0.75
#: ... and this far apart sideways [m]. The navigator keeps two robot radii plus its 0.05 m
#: margin (0.85 m) between robot centres, so waiting poses are about 0.95 m or more from the
#: giver station and from each other.
WAIT_LATERAL = 1.2

#: a waiting pose keeps at least this from its cell's giver station [m] (the navigator's two
#: radii plus its margin, 0.85 m, plus 0.1 m for fix noise)
WAIT_CLEAR = 0.95

BasePose = tuple[float, float, float]

#: a cache slot is not handed out while another robot stands or heads within this of its
#: station [m] (two robot disks plus a margin)
CROWDED = 1.0

#: agent message types (everything else on the network is for the skills)
AGENT_MESSAGES = (
    A.Heartbeat, A.SupplyStatus, A.Demand, A.Placing, A.PartPlaced, A.SupplyChange, A.SlotRequest,
    A.SlotReply, A.SlotCancel, A.Arrived, A.HandoffStart, A.HandoffEnd,
)


# ============================================================================ layout
@dataclass(frozen=True)
class TeamLayout:
    """Where the team works (fixed at deployment; every robot is told the same layout).

    Attributes:
        homes: assembly robot -> home base pose (x [m], y [m], yaw [rad]) = the receiver
            station of its cell.
        cells: assembly robot -> its handoff cell.
        waits: (delivery robot, assembly robot) -> the delivery robot's waiting pose there.
    """

    homes: Mapping[str, BasePose]
    cells: Mapping[str, HandoffCell]
    waits: Mapping[tuple[str, str], BasePose]


def plan_layout(team: A.Team, blueprint: Blueprint, ctx: RobotContext, robot_radius: float) -> TeamLayout:
    """The team layout (see the module doc); deterministic in the team and the blueprint.

    Args:
        team: the roster.
        blueprint: the structure (its equal-mass partition places the robots).
        ctx: any robot's context (for the handoff geometry parameters and joint 1).
        robot_radius: plan-view radius of a robot [m].
    """
    from youbotsim.scheduling.partition import partition

    part = partition(blueprint, team.assembly)
    locs = {a: part.task_locations.get(a) or (0.0, 0.0) for a in team.assembly}
    r_home = max(HOME_RADIUS, BUILD_AREA_HALF + robot_radius + 0.1)
    # (side heading [rad], lateral offset [m]) per assembly robot
    placement: dict[str, tuple[float, float]] = {}
    n = len(team.assembly)
    if n <= len(SIDES):
        # one robot per side (west, east, north: the cache is south), matched to the
        # directions of the cells' centroids
        sides = SIDES[:n]

        def mismatch(a: str, heading: float) -> float:
            x, y = locs[a]
            if math.hypot(x, y) < 1e-6:
                return 0.0
            d = math.atan2(y, x) - heading
            return abs((d + math.pi) % (2 * math.pi) - math.pi)

        best = min(
            itertools.permutations(sides),
            key=lambda perm: (round(sum(mismatch(a, h) for a, h in zip(team.assembly, perm)), 9), perm),
        )
        placement = {a: (h, 0.0) for a, h in zip(team.assembly, best)}
    else:
        # several robots per side: west and east only, SIDE_SPACING apart along the side
        order = sorted(team.assembly, key=lambda a: (locs[a][0], locs[a][1], a))
        n_west = (n + 1) // 2
        for heading, robots in ((math.pi, order[:n_west]), (0.0, order[n_west:])):
            robots = sorted(robots, key=lambda a: (locs[a][1], locs[a][0], a))
            m = len(robots)
            for k, a in enumerate(robots):
                y = (k - 0.5 * (m - 1)) * SIDE_SPACING
                placement[a] = (heading, y if heading == 0.0 else -y)
    homes: dict[str, BasePose] = {}
    cells: dict[str, HandoffCell] = {}
    lateral: dict[str, float] = {}
    for a in team.assembly:
        heading, lat = placement[a]
        c, sn = math.cos(heading), math.sin(heading)
        xy = (r_home * c - lat * sn, r_home * sn + lat * c)
        cell = cell_facing(xy, heading, ctx)
        cells[a] = cell
        homes[a] = cell.receiver_station
        lateral[a] = lat
    waits: dict[tuple[str, str], BasePose] = {}
    n_del = len(team.delivery)
    for a, cell in cells.items():
        gx, gy, gyaw = cell.giver_station
        u = np.array([math.cos(gyaw), math.sin(gyaw)])  # giver -> receiver
        v = np.array([-u[1], u[0]])
        heading, lat = placement[a]
        w = np.array([-math.sin(heading), math.cos(heading)])  # along the side
        for j, d in enumerate(team.delivery):
            if n_del == 1 and abs(lat) < 1e-9:
                back, off = 0.0, 0.0
            elif abs(lat) < 1e-9:
                off = (j - 0.5 * (n_del - 1)) * WAIT_LATERAL
                # the middle one of an odd number queues straight behind the station: far
                # enough back to keep the navigator's clearance from a giver there
                back = max(WAIT_BACK, math.sqrt(max(0.0, WAIT_CLEAR ** 2 - off ** 2)))
            else:  # a cell off the side's centre line: queue outward, away from the other cells
                back = WAIT_BACK
                off = math.copysign(1.0, lat) * (0.5 + j) * WAIT_LATERAL * float(np.dot(v, w))
            p = np.array([gx, gy]) - back * u + off * v
            waits[(d, a)] = (float(p[0]), float(p[1]), float(gyaw))
    return TeamLayout(homes=homes, cells=cells, waits=waits)


# ============================================================================ cache
class CacheKeeper:
    """The part cache's bookkeeping (the executor plays the cache, see the module doc).

    Args:
        scene: the team scene (its slots).
        available: part type -> number of parts the cache may give out at the start.
    """

    def __init__(self, scene: TeamScene, available: Mapping[str, int]) -> None:
        self.slots: dict[str, list[CacheSlot]] = {}
        for s in scene.cache.slots:
            self.slots.setdefault(s.type_name, []).append(s)
        self.full: dict[str, bool] = {s.part_name: True for s in scene.cache.slots}
        self.available: dict[str, int] = {t: int(available.get(t, 0)) for t in self.slots}
        self.reserved: dict[str, CacheSlot] = {}  # robot -> slot it is heading to

    def remaining(self, part_type: str) -> int:
        """Parts of ``part_type`` still physically in the cache."""
        return sum(1 for s in self.slots.get(part_type, ()) if self.full[s.part_name])

    def reserve(
        self,
        robot: str,
        part_type: str,
        near: Sequence[float] | None,
        others: Sequence[Sequence[float]] = (),
    ) -> CacheSlot | None:
        """Choose (and hold for ``robot``) a full slot of ``part_type``: away from slots other
        robots are heading to and from where the other robots stand (``others``: their (x, y)
        from their localization fixes [m]), the nearest to ``near`` (x, y) [m] among those."""
        mine = self.reserved.get(robot)
        if mine is not None and mine.type_name == part_type and self.full[mine.part_name]:
            return mine
        taken = {s.part_name for r, s in self.reserved.items() if r != robot}
        free = [s for s in self.slots.get(part_type, ()) if self.full[s.part_name] and s.part_name not in taken]
        if not free:
            self.reserved.pop(robot, None)
            return None
        busy = [s.station for r, s in self.reserved.items() if r != robot] + [tuple(o) for o in others]

        def crowded(s: CacheSlot, r: float = CROWDED) -> bool:
            return any(math.hypot(s.station[0] - o[0], s.station[1] - o[1]) < r for o in busy)

        # away from the others if possible; else at least not where one stands (a robot that
        # failed there would block the station for good)
        pool = [s for s in free if not crowded(s)] or [s for s in free if not crowded(s, 0.9)] or free
        ref = near if near is not None else pool[0].station
        best = min(pool, key=lambda s: (math.hypot(s.station[0] - ref[0], s.station[1] - ref[1]), s.index))
        self.reserved[robot] = best
        return best

    def release(self, robot: str) -> None:
        self.reserved.pop(robot, None)

    def take(
        self,
        robot: str,
        part_type: str,
        near: Sequence[float] | None = None,
        others: Sequence[Sequence[float]] = (),
    ) -> CacheSlot | None:
        """Give out one part (n(λ) - 1): ``robot``'s reserved slot or another (chosen as by
        :meth:`reserve`); ``None`` if the type is out of stock."""
        if self.available.get(part_type, 0) <= 0:
            return None
        slot = self.reserve(robot, part_type, near, others)
        if slot is None:
            return None
        self.available[part_type] -= 1
        return slot

    def picked(self, slot: CacheSlot) -> None:
        """The part of ``slot`` left the cache (the pick got it out)."""
        self.full[slot.part_name] = False


# ============================================================================ executor
@dataclass
class ActivityRecord:
    """One activity interval of one robot (for the activity log)."""

    robot: str
    t0: float
    t1: float | None
    kind: str
    detail: str
    ok: bool | None = None
    reason: str | None = None
    wait: float = 0.0  #: seconds of the interval spent waiting for another robot
    phases: list[tuple[str, float, float, str]] = field(default_factory=list)


@dataclass
class HandoffRecord:
    """One handoff attempt: both sides' beliefs and the ground truth."""

    giver: str
    receiver: str
    part: str
    t0: float
    t1: float | None = None
    giver_ok: bool | None = None
    giver_reason: str | None = None
    receiver_ok: bool | None = None
    receiver_reason: str | None = None
    success: bool | None = None  #: ground truth at the receiver's end
    truth_reason: str | None = None
    attempts: int = 0
    retargets: int = 0
    #: the part was handed over on the floor (a cube, too small for two grippers), not in the air
    on_floor: bool | None = None


@dataclass
class Placement:
    """A part the team believes it placed."""

    part: str
    robot: str
    body: str
    t: float
    error_at_place: tuple[float, float]


@dataclass
class _Running:
    activity: A.Activity
    skill: Skill | None
    record: ActivityRecord
    result: A.Outcome | None = None  #: set when the outcome is known before any skill runs


class TeamExecutor:
    """Runs the agents' activities as skills on the world's robots (see the module doc).

    Args:
        world: the world (its network carries every message; a :data:`CACHE` endpoint is
            registered on it).
        blueprint: the structure.
        team: the roster (robot names = the world's robot names).
        agent_config: the agents' scheduler options.
        params: skill parameters (``grip_force`` is set on every robot).
        role_params: per role (``"assembly"``, ``"delivery"``), skill parameters that replace
            ``params`` for that role's robots (e.g. a slower assembly arm).
        available: per part type, how many parts the cache may give out at the start
            (default: the blueprint's supply, capped by the slots).
    """

    def __init__(
        self,
        world: World,
        blueprint: Blueprint,
        team: A.Team,
        agent_config: A.AgentConfig | None = None,
        params: SkillParams | None = None,
        available: Mapping[str, int] | None = None,
        role_params: Mapping[str, SkillParams] | None = None,
    ) -> None:
        self.world = world
        self.blueprint = blueprint
        self.team = team
        self.params = params or SkillParams()
        #: role -> that role's own skill parameters (only roles with overrides)
        self.role_params: dict[str, SkillParams] = dict(role_params or {})
        self.agent_config = agent_config or A.AgentConfig()
        scene = world.scene
        for name in team.names:
            if name not in world.robot_names:
                raise PlanningError(f"team robot {name!r} is not in the world ({world.robot_names})")
        self.agents: dict[str, A.Agent] = A.make_agents(blueprint, team, self.agent_config)
        self.cost_map: CostMap = arena_cost_map(scene, margin=COST_MAP_MARGIN)
        # the parts are obstacles the planner knows: the cache island and the structure's
        # footprint (the zones only make them expensive; a path through them pushes parts)
        self.cost_map.add_box_obstacle(scene.cache.center, scene.cache.half_extents, inflate=PART_CLEARANCE)
        for part in blueprint:
            size = blueprint.type_of(part.id).size
            yaw = 2.0 * math.atan2(part.pose.quaternion[3], part.pose.quaternion[0])
            self.cost_map.add_box_obstacle(part.pose.position[:2], (0.5 * size[0], 0.5 * size[1]), yaw,
                                           inflate=PART_CLEARANCE)
        self.contexts: dict[str, RobotContext] = {}
        for k, name in enumerate(team.names):
            prio = 10.0 + k if name in team.assembly else float(k)
            role = "assembly" if name in team.assembly else "delivery"
            own = self.role_params.get(role, self.params)
            self.contexts[name] = RobotContext(
                name, ArmIK(), own, self.cost_map, Radio(world.network, name), priority=prio,
            )
            world.set_grip_force(name, own.grip_force)
        any_ctx = self.contexts[team.names[0]]
        self.layout = plan_layout(team, blueprint, any_ctx, scene.robot_geometry.radius)
        if available is None:
            available = {t: min(pt.supply, scene.cache.capacity(t)) for t, pt in blueprint.part_types.items()}
        self.cache = CacheKeeper(scene, available)
        world.network.register(CACHE)
        self.dead: set[str] = set()
        self.running: dict[str, _Running] = {}
        self.activity_log: dict[str, list[ActivityRecord]] = {n: [] for n in team.names}
        self.handoffs: list[HandoffRecord] = []
        self._open_handoff: dict[tuple[str, str], HandoffRecord] = {}  # (receiver, giver)
        self.placements: dict[str, Placement] = {}
        self.placement_attempts: list[dict[str, Any]] = []
        self._fetching: dict[str, CacheSlot] = {}
        self._placing: dict[str, tuple[str, str]] = {}  # robot -> (part id, body label)
        self._started = False
        self._next_status = 0.0
        #: called with (robot, activity record) whenever an activity ends
        self.on_activity_end: Callable[[str, ActivityRecord], None] | None = None

    # ------------------------------------------------------------ public
    @property
    def t(self) -> float:
        return self.world.t

    def alive(self) -> list[str]:
        return [n for n in self.team.names if n not in self.dead]

    def placed_parts(self) -> set[str]:
        return set(self.placements)

    def complete(self) -> bool:
        """Every blueprint part was placed (as the team believes)."""
        return len(self.placements) == len(self.blueprint)

    def start(self) -> None:
        """Deploy: every agent starts (assembly robots head for their homes)."""
        now = self.t
        for name in self.team.names:
            self._apply(name, self.agents[name].start(now), now)
        self._started = True

    def kill(self, robot: str) -> None:
        """``robot`` stops dead: its body freezes, its radio goes silent, its agent stops."""
        if robot in self.dead:
            return
        now = self.t
        self.world.kill(robot)
        self.world.network.set_down(robot)
        self.dead.add(robot)
        run = self.running.pop(robot, None)
        if run is not None:
            run.record.t1 = now
            run.record.ok = False
            run.record.reason = "robot failed"
            run.record.kind = "dead-during:" + run.record.kind
        self.cache.release(robot)

    def set_available(self, part_type: str, count: int) -> None:
        """The cache may now give out ``count`` parts of ``part_type`` (capped by what is
        physically left); announces a change of n(λ) > 0."""
        before = self.cache.available.get(part_type, 0) > 0
        count = max(0, min(int(count), self.cache.remaining(part_type)))
        self.cache.available[part_type] = count
        if before != (count > 0):
            self.world.network.send(CACHE, None, A.SupplyChange(CACHE, part_type, count > 0), self.t)

    def step(self) -> None:
        """One control period: messages, agent ticks, skills, physics.

        Raises:
            PhysicsError: from the world.
        """
        if not self._started:
            self.start()
        now = self.t
        if now >= self._next_status:
            status = tuple((t, self.cache.available.get(t, 0) > 0) for t in self.blueprint.part_types)
            self.world.network.send(CACHE, None, A.SupplyStatus(CACHE, status), now)
            self._next_status = now + self.agent_config.heartbeat_period
        controllers = {n: self._controller(n) for n in self.alive()}
        self.world.tick(controllers)
        self.world.inbox(CACHE)  # nobody writes to the cache; keep its inbox empty

    # ------------------------------------------------------------ per robot, per period
    def _controller(self, name: str) -> Callable[[RobotObservation, Sequence[Envelope]], RobotCommand]:
        def ctrl(obs: RobotObservation, inbox: Sequence[Envelope]) -> RobotCommand:
            return self._robot_step(name, obs, inbox)

        return ctrl

    def _robot_step(self, name: str, obs: RobotObservation, inbox: Sequence[Envelope]) -> RobotCommand:
        agent = self.agents[name]
        now = obs.t
        skill_mail: list[Envelope] = []
        for env in inbox:
            if isinstance(env.msg, AGENT_MESSAGES):
                self._abandoned_take(name, env.msg, now)
                self._apply(name, agent.on_message(env.msg, now), now)
            else:
                skill_mail.append(env)
        if now >= agent.next_wakeup():
            self._apply(name, agent.on_tick(now), now)
        self._partner_dead(name, now)
        run = self.running.get(name)
        if run is None:
            return RobotCommand()
        if run.result is not None:  # decided at start (e.g. out of stock, unreachable target)
            self._finish(name, run, run.result, now)
            return RobotCommand()
        assert run.skill is not None
        try:
            cmd = run.skill.step(obs, skill_mail)
        except PlanningError as exc:  # a skill step that plans outside a Chain
            run.skill.fail(now, f"planning: {exc}")
            cmd = RobotCommand()
        if run.skill.done:
            self._finish(name, run, self._outcome(name, run), now)
        return cmd

    def _partner_dead(self, name: str, now: float) -> None:
        """Stop a handoff whose partner this robot's agent now believes dead (no heartbeats),
        unless the part already changed hands: a receiver that holds nothing stops waiting
        for offers, a giver that still holds its part keeps it (its agent takes it elsewhere)."""
        run = self.running.get(name)
        if run is None or run.skill is None or run.skill.done or not isinstance(run.activity, A.Handoff):
            return
        if run.activity.partner not in self.agents[name].dead:
            return
        held = self.contexts[name].held is not None
        if (run.activity.role == "take" and not held) or (run.activity.role == "give" and held):
            run.skill.fail(now, f"{run.activity.partner} failed (no heartbeats)")

    def _abandoned_take(self, name: str, msg: A.Message, now: float) -> None:
        """An assembly robot still waiting for the giver's first offer hears that giver
        report a *new* arrival: the giver gave the handoff up (its side failed before it
        offered), so the receiver stops waiting (the agents have no abort message; without
        this the receiver would wait out ``offer_wait_timeout``)."""
        if not isinstance(msg, A.Arrived):
            return
        run = self.running.get(name)
        agent = self.agents[name]
        if run is None or not isinstance(run.activity, A.Handoff) or run.activity.role != "take":
            return
        partner = getattr(agent, "partner", None)
        if partner is None or partner[0] != msg.sender or partner[1] == msg.req:
            return
        inner = getattr(run.skill, "inner", run.skill)
        if run.skill is not None and not run.skill.done and getattr(inner, "offer", 1) is None:
            run.skill.fail(now, f"{msg.sender} gave the handoff up (it arrived again with request {msg.req})")

    def _apply(self, name: str, cmds: Sequence[A.Command], now: float) -> None:
        for c in cmds:
            if isinstance(c, A.Send):
                self.world.network.send(name, c.to, c.msg, now)
            elif isinstance(c, A.Start):
                self._begin(name, c.activity, now)

    # ------------------------------------------------------------ activities
    def _fix_xy(self, name: str) -> tuple[float, float] | None:
        f = self.world.localization.latest(name, self.t)
        if f is None:
            return None
        return float(f.base_planar[0]), float(f.base_planar[1])

    def _begin(self, name: str, act: A.Activity, now: float) -> None:
        ctx = self.contexts[name]
        skill: Skill | None = None
        result: A.Outcome | None = None
        detail = ""
        try:
            if isinstance(act, A.Travel):
                kind = f"travel:{act.purpose}"
                skill, detail = self._travel_skill(name, act)
            elif isinstance(act, A.Fetch):
                kind, detail = "fetch", act.part_type
                others = [xy for r in self.team.names if r != name and (xy := self._fix_xy(r)) is not None]
                slot = self.cache.take(name, act.part_type, self._fix_xy(name), others)
                if slot is None and self.cache.available.get(act.part_type, 0) > 0:
                    # in stock, but every part left is promised to another robot: wait a
                    # little before the agent asks again (not a retry every control period)
                    skill = _Wait(CACHE_BUSY_WAIT, "cache busy: every part left is reserved by another robot")
                elif slot is None:
                    result = A.Outcome(False, False, "out of stock")
                else:
                    detail = f"{act.part_type} from {slot.part_name}"
                    skill = self._pick_skill(name, slot)
                    self._fetching[name] = slot
            elif isinstance(act, A.Handoff):
                kind, detail = f"handoff:{act.role}", act.partner
                skill = self._handoff_skill(name, act, now)
            elif isinstance(act, A.Place):
                kind, detail = "place", act.part
                if ctx.held is None:
                    result = A.Outcome(False, False, "holds no part")
                else:
                    pose = self.blueprint.part(act.part).pose
                    body = ctx.held.part_name
                    skill = _approach_then_place(ctx, PlaceAtPose(ctx, pose), self.layout.homes.get(name))
                    self._placing[name] = (act.part, body)
            else:  # pragma: no cover
                raise PlanningError(f"unknown activity {type(act).__name__}")
        except PlanningError as exc:
            kind = locals().get("kind", type(act).__name__.lower())
            result = A.Outcome(False, ctx.held is not None, f"planning: {exc}")
        rec = ActivityRecord(name, now, None, kind, detail)
        self.activity_log[name].append(rec)
        self.running[name] = _Running(act, skill, rec, result)

    def _travel_skill(self, name: str, act: A.Travel) -> tuple[Skill, str]:
        ctx = self.contexts[name]
        agent = self.agents[name]
        if act.purpose == "task_location" and name in self.layout.homes:
            return Navigate(ctx, NavGoal(self.layout.homes[name])), "home"
        if act.purpose == "cache" and isinstance(agent, A.DeliveryAgent):
            others = [xy for r in self.team.names if r != name and (xy := self._fix_xy(r)) is not None]
            slot = None
            if agent.req_type is not None:
                slot = self.cache.reserve(name, agent.req_type, self._fix_xy(name), others)
            if slot is not None:
                return Navigate(ctx, NavGoal(tuple(slot.station))), f"to {slot.part_name}"
            return _Done(), "no part in the cache"  # the fetch will find it out of stock
        if act.purpose == "assembly" and isinstance(agent, A.DeliveryAgent):
            target = agent.target if agent.target in self.layout.cells else self._nearest_home(act.goal)
            return Navigate(ctx, NavGoal(self._wait_pose(name, target))), target
        # anything else: the goal as given, heading kept
        f = self.world.localization.latest(name, self.t)
        yaw = float(f.base_planar[2]) if f is not None else 0.0
        return Navigate(ctx, NavGoal((float(act.goal[0]), float(act.goal[1]), yaw))), act.purpose

    def _wait_pose(self, name: str, target: str) -> BasePose:
        """``name``'s waiting pose at ``target``'s cell or, if a robot ``name`` believes dead
        stands there (at its last fix), another delivery robot's waiting pose at that cell,
        or one behind the giver station of a turned cell (:meth:`_free_cells`), free of dead
        robots: a failed robot freezes where it was, often at a waiting pose or the giver
        station, and a goal inside it is blocked for good."""
        own = self.layout.waits[(name, target)]
        dead = self._dead_xy(name)
        if not dead:
            return own
        candidates = [own] + [self.layout.waits[(d, target)] for d in self.team.delivery if d != name]
        for c in self._free_cells(name, target):
            gx, gy, gyaw = c.giver_station
            candidates.append((gx - WAIT_BACK * math.cos(gyaw), gy - WAIT_BACK * math.sin(gyaw), gyaw))
        return next((pose for pose in candidates if self._clear_of(dead, pose)), own)

    def _nearest_home(self, xy: Sequence[float]) -> str:
        locs = self.agents[self.team.assembly[0]].partition.task_locations
        best = min(
            self.layout.cells,
            key=lambda a: (math.hypot((locs.get(a) or (1e9, 1e9))[0] - xy[0], (locs.get(a) or (1e9, 1e9))[1] - xy[1]), a),
        )
        return best

    def _pick_skill(self, name: str, slot: CacheSlot) -> Skill:
        ctx = self.contexts[name]
        agent = self.agents[name]
        target = getattr(agent, "target", None)
        if target not in self.layout.cells:
            target = sorted(self.layout.cells)[0]
        # the grasp must suit the cell where the part will be presented: a turned one if a
        # failed robot blocks the target's giver station
        free = self._free_cells(name, target)
        cell = free[0] if free else self.layout.cells[target]
        size = self.blueprint.part_types[slot.type_name].size
        if size[0] < 4.0 * ctx.params.handoff_grasp_offset:
            # too short for two grippers side by side (cubes): grasp at the grasp site
            pick = PickFromCache(ctx, slot)
        else:
            p_grasp, flip = giver_grasp_plan(ctx, slot, cell)
            pick = PickFromCache(ctx, slot, p_part_grasp=p_grasp, flip=flip)
        # back straight out of the station before anything turns the base: at the station the
        # base's corners are about 1 cm from the row, so turning there sweeps the parts
        x, y, yaw = slot.station
        back = (x - PICK_BACK_OFF * math.cos(yaw), y - PICK_BACK_OFF * math.sin(yaw), yaw)
        return _then_park(ctx, _RecoverFailedPick(ctx, pick), back, label="back_off")

    def _handoff_skill(self, name: str, act: A.Handoff, now: float) -> Skill:
        ctx = self.contexts[name]
        if act.role == "give":
            giver = self._giver_at_free_cell(name, act.partner)
            park = self._wait_pose(name, act.partner)
            others = [w for d in self.team.delivery if (w := self.layout.waits[(d, act.partner)]) != park]
            skill = _then_park(ctx, giver, park, alternates=others)
            rec = self._open_handoff.get((act.partner, name))
            if rec is None:  # the receiver's record is missing (its start was not seen here)
                rec = HandoffRecord(name, act.partner, ctx.held.part_name if ctx.held else "", now)
                self.handoffs.append(rec)
                self._open_handoff[(act.partner, name)] = rec
            return skill
        giver_ctx = self.contexts.get(act.partner)
        # the part's label only (for the receiver's belief and the record); the receiver learns
        # where the part is from the giver's offers over the network
        label = giver_ctx.held.part_name if giver_ctx is not None and giver_ctx.held is not None else "unknown/"
        rec = HandoffRecord(act.partner, name, label, now)
        self.handoffs.append(rec)
        self._open_handoff[(name, act.partner)] = rec
        receiver = HandoffReceiver(ctx, act.partner, label, act.part_type)
        return _Wrapped(Chain([("take", lambda o: receiver)]), receiver,
                        lambda: _after_grasp_recovery(ctx), released=_holds_after_release)

    def _free_cells(self, name: str, receiver: str) -> list[HandoffCell]:
        """The receiver's cell and the same cell turned by +90 and -90 deg about the
        receiver's home, in that order, without those whose giver station a robot ``name``
        believes dead stands at (at its last fix)."""
        ctx = self.contexts[name]
        cell = self.layout.cells[receiver]
        home = self.layout.homes[receiver]
        heading = _wrap(cell.axis_yaw + math.pi)  # the receiver's heading at its home
        candidates = [cell] + [cell_facing(home[:2], heading + d, ctx) for d in (0.5 * math.pi, -0.5 * math.pi)]
        dead = self._dead_xy(name)
        return [c for c in candidates if self._clear_of(dead, c.giver_station)]

    def _dead_xy(self, name: str) -> list[tuple[float, float]]:
        """Last fixes (x, y) [m] of the robots ``name`` believes dead."""
        return [xy for r in sorted(self.agents[name].dead) if (xy := self._fix_xy(r)) is not None]

    def _clear_of(self, dead: Sequence[tuple[float, float]], pose: Sequence[float]) -> bool:
        """A robot at ``pose`` (x, y, ...) keeps two robot radii plus 0.1 m from every one of
        ``dead`` (x, y) [m]: a goal closer to a frozen robot is blocked for good."""
        clear = 2.0 * self.world.scene.robot_geometry.radius + 0.1
        return all(math.hypot(pose[0] - x, pose[1] - y) >= clear for x, y in dead)

    def _giver_at_free_cell(self, name: str, receiver: str) -> HandoffGiver:
        """The giver skill at the first of :meth:`_free_cells` where the held part can be
        presented. The receiver follows the offers wherever they are.

        Raises:
            PlanningError: no free cell where the held part can be presented.
        """
        ctx = self.contexts[name]
        cells = self._free_cells(name, receiver)
        errors = [] if cells else ["every giver station blocked by a failed robot"]
        for c in cells:
            try:
                return HandoffGiver(ctx, receiver, c)
            except PlanningError as exc:
                errors.append(str(exc))
        raise PlanningError(f"no handoff cell for {receiver}: {'; '.join(errors)}")

    def _outcome(self, name: str, run: _Running) -> A.Outcome:
        skill = run.skill
        assert skill is not None
        ctx = self.contexts[name]
        ok = skill.status == SkillStatus.SUCCEEDED
        act = run.activity
        if isinstance(act, A.Fetch):
            slot = self._fetching.pop(name, None)
            if slot is not None:
                chain = getattr(skill, "chain", None)
                reached = {lab for (lab, *_r) in getattr(chain, "log", ())} | {getattr(chain, "phase", "")}
                if ok or reached & TOUCH_PHASES:
                    self.cache.picked(slot)  # out, or disturbed by a failed grasp: not given out again
                    # the cache cannot give out more than it physically holds: when a
                    # disturbed slot empties it, say so (n(λ) = 0) rather than let the
                    # delivery robots ask again and again
                    self.set_available(slot.type_name, self.cache.available[slot.type_name])
                else:  # failed before the gripper came near the part: it is still in its slot
                    self.cache.available[slot.type_name] += 1
                self.cache.release(name)
            if not ok:
                ctx.held = None  # the next pick opens the gripper first
        return A.Outcome(ok, ctx.held is not None, skill.reason or "")

    def _finish(self, name: str, run: _Running, outcome: A.Outcome, now: float) -> None:
        self.running.pop(name, None)
        rec = run.record
        rec.t1 = now
        rec.ok = outcome.ok
        rec.reason = None if outcome.ok else (outcome.detail or "failed")
        skill = run.skill
        rec.phases = _phase_log(skill)
        rec.wait = _waiting(rec.phases)
        act = run.activity
        if isinstance(act, A.Handoff):
            self._end_handoff(name, act, skill, outcome, now)
        elif isinstance(act, A.Place):
            part, body = self._placing.pop(name, (act.part, ""))
            err = self.world.placement_error(body, self.blueprint.part(part).pose) if body else (math.nan, math.nan)
            self.placement_attempts.append(
                {"part": part, "robot": name, "body": body, "t": now, "ok": outcome.ok,
                 "position_error": err[0], "angle_error": err[1]}
            )
            if outcome.ok and part not in self.placements:
                self.placements[part] = Placement(part, name, body, now, err)
        if self.on_activity_end is not None:
            self.on_activity_end(name, rec)
        self._apply(name, self.agents[name].on_done(act.id, outcome, now), now)

    def _end_handoff(self, name: str, act: A.Handoff, skill: Skill | None, outcome: A.Outcome, now: float) -> None:
        key = (name, act.partner) if act.role == "take" else (act.partner, name)
        rec = self._open_handoff.get(key)
        if rec is None:
            return
        if act.role == "give":
            rec.giver_ok, rec.giver_reason = outcome.ok, (None if outcome.ok else outcome.detail)
        else:
            rec.receiver_ok, rec.receiver_reason = outcome.ok, (None if outcome.ok else outcome.detail)
            rec.t1 = now
            inner = getattr(skill, "inner", skill)
            if isinstance(inner, HandoffReceiver):
                rec.attempts, rec.retargets = inner.attempts, inner.retargets
                rec.on_floor = inner.on_floor
            truth = handoff_outcome(self.world, rec.part, rec.giver, rec.receiver) if rec.part.endswith("/") \
                and rec.part != "unknown/" else None
            rec.success = bool(truth.success) if truth is not None else False
            rec.truth_reason = truth.reason if truth is not None else "no part was offered"
        if rec.giver_ok is not None and rec.receiver_ok is not None:
            self._open_handoff.pop(key, None)

    # ------------------------------------------------------------ metrics
    def busy_time(self, name: str, t_end: float) -> float:
        """Seconds ``name`` spent busy with a task up to ``t_end``: activity time minus the
        time spent inside an activity waiting for another robot. Call :meth:`close_open` first."""
        total = 0.0
        for r in self.activity_log[name]:
            t1 = r.t1 if r.t1 is not None else t_end
            total += max(0.0, min(t1, t_end) - r.t0) - r.wait
        return max(0.0, total)

    def close_open(self, t_end: float) -> None:
        """End the running activities' log intervals at ``t_end`` (the trial ended)."""
        for run in self.running.values():
            rec = run.record
            if rec.t1 is not None:
                continue
            rec.t1 = t_end
            rec.reason = "trial ended"
            rec.phases = _phase_log(run.skill)
            rec.wait = _waiting(rec.phases)
            if getattr(run.skill, "phase", "") in WAIT_PHASES:  # still waiting: since the last step ended
                t_wait = max((e[2] for e in rec.phases), default=rec.t0)
                rec.wait += max(0.0, t_end - t_wait)


#: a fetch that finds every part left reserved by other robots waits this long, then fails [s]
CACHE_BUSY_WAIT = 3.0


class _Wait(Skill):
    """Stands still for ``duration`` [s], then fails with ``reason``."""

    def __init__(self, duration: float, reason: str) -> None:
        super().__init__()
        self.duration = float(duration)
        self.why = reason

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        if not self.done and obs.t - self.t_start >= self.duration:
            self.fail(obs.t, self.why)
        return RobotCommand()


class _Done(Skill):
    """Succeeds at once (nothing to do)."""

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if not self.done:
            self.t_start = obs.t
            self.succeed(obs.t)
        return RobotCommand()


def _approach_then_place(ctx: RobotContext, place: PlaceAtPose, home: BasePose | None) -> Skill:
    """Drive to :data:`PLACE_APPROACH` behind the placement station, facing the structure,
    run ``place`` (which drives straight in and backs out), then return to ``home`` (an idle
    robot parked at the structure would block the others' paths and the cache)."""
    x, y, yaw = place.station
    approach = (x - PLACE_APPROACH * math.cos(yaw), y - PLACE_APPROACH * math.sin(yaw), yaw)
    steps: list[tuple[str, Callable[[RobotObservation], Skill | None]]] = [
        ("approach", lambda o: Navigate(ctx, NavGoal(approach))),
        ("place", lambda o: place),
    ]
    if home is not None:
        steps.append(("home", lambda o: Navigate(ctx, NavGoal(home))))
    chain = Chain(steps)
    return _Wrapped(chain, place, lambda: _after_release_recovery(ctx, place, home))


def _after_release_recovery(ctx: RobotContext, place: PlaceAtPose, home: BasePose | None) -> Chain:
    """When a placement fails after the gripper opened at the target (the part is down; e.g.
    the straight withdrawal is out of reach), raise the open gripper as far straight up as
    the arm reaches, back away, take the carry pose and go home."""
    from youbotsim.skills.arm import carry_pose, translate
    from youbotsim.skills.base import MoveArm

    def rise(o: RobotObservation) -> Skill | None:
        T_from = translate(place.T_tool_target, (0, 0, -ctx.params.place_press))
        return _straight_up(ctx, T_from, place.T_tool_target, (ctx.params.lift_height, 0.06, 0.04, 0.03, 0.02))

    def retreat(o: RobotObservation) -> Skill:
        x, y, yaw = place.station
        d = ctx.params.retreat_distance
        return Navigate(ctx, NavGoal((x - d * math.cos(yaw), y - d * math.sin(yaw), yaw)))

    # back away before folding the arm: a joint move to the carry pose at the station sweeps
    # the open fingers back through the part just placed
    steps: list[tuple[str, Callable[[RobotObservation], Skill | None]]] = [
        ("recover_rise", rise),
        ("recover_retreat", retreat),
        ("recover_carry", lambda o: MoveArm(ctx, [carry_pose(ctx.ik, q_ref=o.q_arm)])),
    ]
    if home is not None:
        steps.append(("home", lambda o: Navigate(ctx, NavGoal(home))))
    return Chain(steps)


class _Wrapped(Skill):
    """A chain presented as one skill; ``phase`` shows the inner skill's phase. If the inner
    placement fails after its gripper opened at the target, ``recovery`` takes over and the
    skill reports the placement done (what the robot itself knows: it let go of the part at
    the target pose)."""

    def __init__(
        self,
        chain: Chain,
        inner: Skill,
        recovery: Callable[[], Chain] | None = None,
        released: Callable[[Skill], bool] | None = None,
    ) -> None:
        super().__init__()
        self.chain = chain
        self.inner = inner
        self.recovery_factory = recovery
        self.recoverable = released or _released
        self.recovering: Chain | None = None
        self.recovered_from: str | None = None
        self.inner_label = next((lab for lab, _f in chain.steps if lab in ("place", "take")), "")

    @property
    def phase(self) -> str:
        if self.recovering is not None:
            return self.recovering.phase
        p = self.chain.phase
        return getattr(self.inner, "phase", p) if p == self.inner_label else p

    def phase_log(self) -> list[tuple[str, float, float, str]]:
        """The steps run so far: this chain's (but the inner skill's own entry), the inner
        skill's and the recovery's, in start order."""
        out = [e for e in self.chain.log if e[0] != self.inner_label]
        out += _phase_log(self.inner)
        if self.recovering is not None:
            out += list(self.recovering.log)
        return sorted(out, key=lambda e: e[1])

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        if self.recovering is not None:
            cmd = self.recovering.step(obs, inbox)
            if not self.done and self.recovering.done:
                if self.recovering.status == SkillStatus.SUCCEEDED:
                    self.succeed(obs.t)
                else:
                    self.fail(obs.t, f"{self.recovered_from}; recovery: {self.recovering.reason}")
            return cmd
        cmd = self.chain.step(obs, inbox)
        if not self.done and self.chain.done:
            if self.chain.status == SkillStatus.SUCCEEDED:
                self.succeed(obs.t)
            elif self.recovery_factory is not None and self.recoverable(self.inner):
                self.recovered_from = self.chain.reason
                self.recovering = self.recovery_factory()
            else:
                self.fail(obs.t, self.chain.reason or "failed")
        return cmd


def _then_park(ctx: RobotContext, skill: Skill, park: BasePose, label: str = "park",
               alternates: Sequence[BasePose] = ()) -> Skill:
    """Run ``skill``, then (whatever its outcome) drive to ``park``: an idle delivery robot
    left at a giver station would block the next one; one leaving a pick station must back
    out before it turns. If ``park`` stays blocked, try ``alternates`` in turn (three givers
    queueing at one cell: one stuck next to the station blocked the others for good)."""
    return _Parked(ctx, skill, park, label, alternates)


class _Parked(Skill):
    """Runs ``inner``, then drives to ``park``; reports ``inner``'s outcome. ``chain`` is the
    inner skill's chain, with a ``park`` step appended to its log."""

    def __init__(self, ctx: RobotContext, inner: Skill, park: BasePose, label: str = "park",
                 alternates: Sequence[BasePose] = ()) -> None:
        super().__init__()
        self.ctx = ctx
        self.inner = inner
        self.park_pose = park
        self.label = label
        self.alternates = list(alternates)
        self.chain = getattr(inner, "chain", None)
        self._park: Navigate | None = None
        self._t_park = 0.0

    @property
    def phase(self) -> str:
        return self.label if self._park is not None else getattr(self.inner, "phase", "")

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        if self._park is None:
            cmd = self.inner.step(obs, inbox)
            if not self.inner.done:
                return cmd
            self._park = Navigate(self.ctx, NavGoal(self.park_pose))
            self._t_park = obs.t
            return cmd
        cmd = self._park.step(obs, inbox)
        if self._park.done and not self.done:
            if self.chain is not None:
                self.chain.log.append((self.label, self._t_park, obs.t, self._park.status.value))
            if self._park.status != SkillStatus.SUCCEEDED and self.alternates:
                self._park = Navigate(self.ctx, NavGoal(self.alternates.pop(0)))
                self._t_park = obs.t
                return cmd
            if self.inner.status == SkillStatus.SUCCEEDED:
                self.succeed(obs.t)
            else:
                self.fail(obs.t, self.inner.reason or "failed")
        return cmd


class _RecoverFailedPick(Skill):
    """Runs a pick; if it fails once the gripper may be down among the parts (from its
    ``descend`` step on, :data:`TOUCH_PHASES`), it opens the gripper, raises the tool straight
    up by ``pregrasp_height`` (from the encoders' tool pose), takes the carry pose, and only
    then reports the pick's failure. Without this the base backs out and drives on with the
    fingers down beside a part and drags it along the floor through the other slots (seen:
    one failed descent swept five beams out of their slots).

    ``chain`` is the pick's chain (its log gets the recovery steps appended)."""

    def __init__(self, ctx: RobotContext, pick: PickFromCache) -> None:
        super().__init__()
        self.ctx = ctx
        self.pick = pick
        self.chain = pick.chain
        self._recovery: Chain | None = None

    @property
    def phase(self) -> str:
        return self._recovery.phase if self._recovery is not None else self.pick.phase

    def _rise(self, o: RobotObservation) -> Skill | None:
        base = self.ctx.base_estimate
        if base is None:
            return None
        T_now = self.ctx.ik.tool_pose(o.q_arm, base)
        return _straight_up(self.ctx, T_now, T_now, (self.ctx.params.pregrasp_height, 0.06, 0.04, 0.02))

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        from youbotsim.skills.arm import carry_pose
        from youbotsim.skills.base import Gripper, MoveArm

        if self.t_start is None:
            self.t_start = obs.t
        if self._recovery is None:
            cmd = self.pick.step(obs, inbox)
            if not self.pick.done or self.done:
                return cmd
            reached = {lab for (lab, *_r) in self.pick.chain.log} | {self.pick.chain.phase}
            if self.pick.status == SkillStatus.SUCCEEDED:
                self.succeed(obs.t)
                return cmd
            if not reached & TOUCH_PHASES:
                self.fail(obs.t, self.pick.reason or "failed")
                return cmd
            self.ctx.held = None
            self._recovery = Chain([
                ("recover_open", lambda o: Gripper(self.ctx, close=False)),
                ("recover_rise", self._rise),
                ("recover_carry", lambda o: MoveArm(self.ctx, [carry_pose(self.ctx.ik, q_ref=o.q_arm)])),
            ])
            return cmd
        cmd = self._recovery.step(obs, inbox)
        if self._recovery.done and not self.done:
            self.chain.log.extend(self._recovery.log)
            reason = self.pick.reason or "failed"
            if self._recovery.status != SkillStatus.SUCCEEDED:
                reason += f"; recovery: {self._recovery.reason}"
            self.fail(obs.t, reason)
        return cmd


def _straight_up(ctx: RobotContext, T_from: np.ndarray, T_ref: np.ndarray, heights: Sequence[float]) -> Skill | None:
    """A vertical tool stroke from ``T_from`` up to the first of ``heights`` [m] above
    ``T_ref`` that the arm reaches, at the approach speed; ``None`` without a base estimate
    or if none is reachable."""
    from youbotsim.skills.arm import translate, vertical_path
    from youbotsim.skills.base import MoveArm

    base = ctx.base_estimate
    if base is None:
        return None
    for h in heights:
        try:
            path = vertical_path(ctx.ik, T_from, translate(T_ref, (0, 0, h)), base, n=2)
        except PlanningError:
            continue
        return MoveArm(ctx, path, ctx.params.approach_speed_scale)
    return None


def _holds_after_release(receiver: Skill) -> bool:
    """The receiver grasped and the giver let go (its steps past ``wait_release`` began)."""
    chain = getattr(receiver, "chain", None)
    return any(lab == "wait_release" and st == "succeeded" for (lab, _t0, _t1, st) in getattr(chain, "log", ()))


def _after_grasp_recovery(ctx: RobotContext) -> Chain:
    """The receiver holds the part but a motion after the grasp failed (e.g. a trajectory to
    the carry pose at a joint limit): take the carry pose kept inside the joint ranges and
    back away."""
    from youbotsim.skills.arm import carry_pose
    from youbotsim.skills.base import MoveArm

    def inside(o: RobotObservation) -> Skill:
        # a joint at (or a hair beyond) its limit makes every planned trajectory "leave the
        # range": servo straight back inside first
        return _ServoTo(np.clip(o.q_arm, ctx.ik.q_min + 0.02, ctx.ik.q_max - 0.02), 1.0)

    def carry(o: RobotObservation) -> Skill:
        held = ctx.held
        q = carry_pose(ctx.ik, held.T_tool_part if held is not None else None, q_ref=o.q_arm)
        q = np.clip(q, ctx.ik.q_min + 0.02, ctx.ik.q_max - 0.02)
        return MoveArm(ctx, [q])

    def retreat(o: RobotObservation) -> Skill | None:
        base = ctx.base_estimate
        if base is None:
            return None
        x, y, yaw = (float(v) for v in base)
        d = ctx.params.retreat_distance
        return Navigate(ctx, NavGoal((x - d * math.cos(yaw), y - d * math.sin(yaw), yaw)), avoid=False)

    return Chain([("recover_inside", inside), ("recover_carry", carry), ("recover_retreat", retreat)])


class _ServoTo(Skill):
    """Hold the arm servo targets at ``q`` [rad] for ``duration`` [s] (no trajectory)."""

    def __init__(self, q: np.ndarray, duration: float) -> None:
        super().__init__()
        self.q = tuple(float(v) for v in q)
        self.duration = float(duration)

    def step(self, obs: RobotObservation, inbox: Sequence[Envelope] = ()) -> RobotCommand:
        if self.t_start is None:
            self.t_start = obs.t
        if not self.done and obs.t - self.t_start >= self.duration:
            self.succeed(obs.t)
        return RobotCommand(arm_q=self.q)


def _released(place: Skill) -> bool:
    """The placement's gripper opened (its ``open`` step succeeded)."""
    chain = getattr(place, "chain", None)
    return any(lab == "open" and st == "succeeded" for (lab, _t0, _t1, st) in getattr(chain, "log", ()))


#: pick steps from which on the gripper may have touched the part in its slot
TOUCH_PHASES = frozenset({"descend", "close", "check_grasp", "lift", "carry"})


def _wrap(a: float) -> float:
    """``a`` [rad] wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _phase_log(skill: Skill | None) -> list[tuple[str, float, float, str]]:
    """The (label, t0, t1, status) steps a skill ran so far."""
    if skill is None:
        return []
    merged = getattr(skill, "phase_log", None)
    if merged is not None:
        return list(merged())
    chain = getattr(skill, "chain", None)
    return list(chain.log) if chain is not None else []


def _waiting(log: Sequence[tuple[str, float, float, str]]) -> float:
    """Seconds of a skill chain's log spent waiting for another robot [s]."""
    return sum(t1 - t0 for (label, t0, t1, _) in log if label in WAIT_PHASES)


#: skill-chain steps that are waiting for another robot, not work
WAIT_PHASES = ("wait_offer",)
