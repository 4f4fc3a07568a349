"""The decentralized team on the physics: the agents of :mod:`youbotsim.team.agents` driving skills.

The agents (Algorithm 1, the slot and handoff protocols, failure detection, Algorithms 2 and 3)
are the very ones the abstract simulator runs; here an activity is not a timer but a skill state
machine (:mod:`youbotsim.skills`, composed in :mod:`youbotsim.executor.actions`) on that robot's
body, stepped every control period by the :class:`~youbotsim.physics.world.World`:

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
``Travel`` to return a part         :class:`Navigate` towards a free cache slot of its type
``Return``                          :class:`~youbotsim.skills.place.PlaceAtPose` at that
                                    slot's rest pose (a real placement); the cache counts the
                                    part again and announces it like any supply change
``Abort`` (command)                 the running skill fails now, unless the part already
                                    changed hands (a receiver holding it, a giver without it,
                                    a placement whose gripper opened)
==================================  ===========================================================

Every outcome is a :class:`~youbotsim.team.protocol.Result` decided from what the robot
senses: the failed skill's :attr:`~youbotsim.skills.base.Skill.result`, set where the failure
was sensed (the fingers' gap, encoders, fixes, a missing message) and passed on by every
wrapper; the cache's answers (out of stock, busy, full) come as messages.

Every message, the agents' and the skills', goes through ``world.network``; the agents share no
mutable state (each has its own scheduler state, each robot its own
:class:`~youbotsim.skills.base.RobotContext`). An agent learns the outcome of an activity from
its own skill (what the robot believes: encoders, its fixes), never from ground truth; the
executor records ground truth beside it for the metrics (handoff outcomes, placement errors).
Where the robots work is :mod:`youbotsim.executor.layout`; the executor plays the part cache
(:mod:`youbotsim.executor.cache`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from youbotsim.blueprint import Blueprint
from youbotsim.errors import PlanningError
from youbotsim.executor import actions
from youbotsim.executor.actions import TOUCH_PHASES
from youbotsim.executor.cache import CACHE, CacheKeeper
from youbotsim.team.cache import CacheClient, CacheEndpoint
from youbotsim.team.protocol import (
    CACHE_MESSAGES,
    CachePicked,
    CacheReply,
    CacheReserve,
    CacheReturned,
    CacheTake,
)
from youbotsim.executor.claims import CLAIM_MESSAGES, ClaimBook, StationGate, claim_clearance
from youbotsim.executor.layout import WAIT_BACK, BasePose, layout_of
from youbotsim.executor.records import (
    WAIT_PHASES,
    ActivityRecord,
    HandoffRecord,
    Placement,
    phase_log_of,
    waiting_time,
)
from youbotsim.motion.ik import ArmIK
from youbotsim.motion.navigation import CostMap, NavGoal, NavigatorParams
from youbotsim.motion.planar import angle_distance, backed_off
from youbotsim.physics.network import Envelope
from youbotsim.physics.scene import CacheSlot, TeamScene
from youbotsim.physics.world import RobotCommand, RobotObservation, World
from youbotsim.skills.base import Navigate, Radio, RobotContext, Skill, SkillStatus, arena_cost_map
from youbotsim.skills.handoff import HandoffCell, HandoffGiver, HandoffReceiver, handoff_outcome
from youbotsim.skills.handoff_messages import UNKNOWN_PART
from youbotsim.skills.params import SkillParams
from youbotsim.skills.place import PlaceAtPose
from youbotsim.site.plan import SitePlan, plan_site
from youbotsim.site.reach import PART_CLEARANCE, ReachRobot, group_clearance, placement_candidates
from youbotsim.team import agents as A

#: free floor the navigation cost map adds around everything the scene and the site plan
#: use (build areas, cache, start poses, homes, cells, waiting poses) [m]
COST_MAP_MARGIN = 1.5
#: placement candidates of one rank whose headings differ by less than this are alternatives
#: of one attempt (the part either way round, stations side by side) [rad]
GROUP_ANGLE = 0.6
#: a placement whose every candidate failed is given up after standing still this long [s]
#: (the agent then tries again, with the candidates a new placement has not made stale)
GIVE_UP_WAIT = 5.0

#: agent message types (everything else on the network is for the skills)
AGENT_MESSAGES = A.AGENT_MESSAGES

#: what an activity does with the cache's answer: its skill, or its outcome decided at once
_Then = Callable[[CacheReply], "tuple[Skill | None, A.Outcome | None]"]


@dataclass
class _Running:
    activity: A.Activity
    skill: Skill | None
    record: ActivityRecord
    result: A.Outcome | None = None  #: set when the outcome is known before any skill runs
    aborted: A.Result | None = None  #: the agent's Abort, honoured
    #: (cache request, what to do with its answer): the activity waits for the cache
    ask: tuple[int, _Then] | None = None



def team_cost_map(scene: TeamScene, blueprint: Blueprint, margin: float = COST_MAP_MARGIN,
                  points: Sequence[tuple[float, float]] = ()) -> CostMap:
    """The map the team navigates on: :func:`arena_cost_map` (free floor ``margin`` [m] around
    the scene and ``points``) plus keep-outs of :data:`PART_CLEARANCE` around the cache island
    and the structure's parts (the zones only make them expensive; a path through them pushes
    parts)."""
    cm = arena_cost_map(scene, margin=margin, points=points)
    cm.add_box_obstacle(scene.cache.center, scene.cache.half_extents, inflate=PART_CLEARANCE)
    for part in blueprint:
        size = blueprint.type_of(part.id).size
        yaw = 2.0 * math.atan2(part.pose.quaternion[3], part.pose.quaternion[0])
        cm.add_box_obstacle(part.pose.position[:2], (0.5 * size[0], 0.5 * size[1]), yaw, inflate=PART_CLEARANCE)
    return cm


#: the command of a robot that does nothing this period (base stopped, arm and gripper held)
_STILL = RobotCommand()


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
        site: the site plan (default: planned here around the scene's cache and start poses).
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
        site: SitePlan | None = None,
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
        if site is None:
            geo = scene.robot_geometry
            robot = ReachRobot(ArmIK(), self.role_params.get("assembly", self.params), geo.half_extents, geo.radius)
            site = plan_site(blueprint, team.assembly, team.delivery, robot, cache_center=scene.cache.center,
                             start_poses=scene.start_poses)
        #: where everything is (homes, cells, waiting poses; placement candidates)
        self.site = site
        self.cost_map: CostMap = team_cost_map(scene, blueprint, points=site.points())
        self.contexts: dict[str, RobotContext] = {}
        for k, name in enumerate(team.names):
            prio = 10.0 + k if name in team.assembly else float(k)
            role = "assembly" if name in team.assembly else "delivery"
            own = self.role_params.get(role, self.params)
            self.contexts[name] = RobotContext(
                name, ArmIK(), own, self.cost_map, Radio(world.network, name), priority=prio,
            )
            world.set_grip_force(name, own.grip_force)
        self.layout = layout_of(site)
        #: assembly robot -> what it knows of the others' station claims (from its inbox);
        #: only with several assembly robots (:mod:`youbotsim.executor.claims`)
        clear = claim_clearance(self.cost_map.robot_radius, NavigatorParams().planner.robot_margin)
        self.claim_books: dict[str, ClaimBook] = (
            {a: ClaimBook(a, clear) for a in team.assembly} if len(team.assembly) > 1 else {})
        #: (robot, part) -> stations of the placement candidates that failed, and why (a
        #: goal that failed is not tried again until a new placement changes the structure)
        self.failed_candidates: dict[tuple[str, str], list[tuple[tuple[BasePose, ...], str]]] = {}
        #: part -> why the last attempt to place it was given up
        self.gave_up: dict[str, str] = {}
        #: delivery robot -> its drive out of the cache's way while it has no activity
        #: (:meth:`_clear_cache`), with its record
        self._aside: dict[str, tuple[Skill, ActivityRecord]] = {}
        if available is None:
            available = {t: min(pt.supply, scene.cache.capacity(t)) for t, pt in blueprint.part_types.items()}
        #: the cache's slots (what the cache knows of them; no robot reads it)
        self.slots = CacheKeeper(scene, one_at_a_time=self.agent_config.cache_one_at_a_time)
        self._scene_parts = frozenset(scene.part_names)  #: the scene's part bodies (for the record)
        #: the cache, an endpoint on the network: the robots reach it by messages only
        self.cache = CacheEndpoint(available, self.slots, status_period=self.agent_config.heartbeat_period,
                                   failure_timeout=self.agent_config.failure_timeout)
        world.network.register(CACHE)
        #: each robot's side of its dialog with the cache
        self.clients: dict[str, CacheClient] = {n: CacheClient(n) for n in team.names}
        #: the cache's slots as every robot knows them from the start (geometry, not contents)
        self._slot_at: dict[str, CacheSlot] = {s.part_name: s for s in scene.cache.slots}
        self.dead: set[str] = set()
        self.running: dict[str, _Running] = {}
        self.activity_log: dict[str, list[ActivityRecord]] = {n: [] for n in team.names}
        self.handoffs: list[HandoffRecord] = []
        self._open_handoff: dict[tuple[str, str], HandoffRecord] = {}  # (receiver, giver)
        self.placements: dict[str, Placement] = {}
        self.placement_attempts: list[dict[str, Any]] = []
        self._fetching: dict[str, tuple[CacheSlot, str]] = {}  # robot -> (slot, label the cache gave)
        self._obs: dict[str, RobotObservation] = {}  # robot -> its latest observation
        self._returning: dict[str, tuple[CacheSlot, str]] = {}  # robot -> (slot, part label)
        self._last_partner: dict[str, str] = {}  # delivery robot -> assembly robot of its last Travel
        self._placing: dict[str, tuple[str, str]] = {}  # robot -> (part id, body label)
        self._started = False
        #: called with (robot, activity record) whenever an activity ends
        self.on_activity_end: Callable[[str, ActivityRecord], None] | None = None

    # ------------------------------------------------------------ public
    @property
    def t(self) -> float:
        """The world's simulated time [s]."""
        return self.world.t

    def alive(self) -> list[str]:
        """The team's robots that have not failed, in roster order."""
        return [n for n in self.team.names if n not in self.dead]

    def placed_parts(self) -> set[str]:
        """The blueprint parts the team believes it placed."""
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
        # the cache frees the slot it held once the robot's heartbeats stop (CacheEndpoint.tick)

    def set_available(self, part_type: str, count: int) -> None:
        """The cache is restocked by hand: it may now give out ``count`` parts of
        ``part_type`` (capped by what is physically left) and announces a change of
        n(λ) > 0. ``count`` 0 is an outage: a part put back meanwhile is not given out until
        the supply returns."""
        self._cache_send(self.cache.set_available(part_type, count))

    def _cache_send(self, sends: Sequence[A.Send]) -> None:
        for c in sends:
            self.world.network.send(CACHE, c.to, c.msg, self.t)

    def step(self) -> None:
        """One control period: messages, agent ticks, skills, physics.

        Raises:
            PhysicsError: from the world.
        """
        if not self._started:
            self.start()
        now = self.t
        for env in self.world.inbox(CACHE):
            self._cache_send(self.cache.receive(env.sender, env.msg, now))
        if now >= self.cache.next_wakeup():
            self._cache_send(self.cache.tick(now))
        # World.tick for the robots alive, except that a robot with nothing to do this period
        # (:meth:`_idle`) is not observed and holds still: what its step would have returned
        world = self.world
        commands: dict[str, RobotCommand] = {}
        for name in self.alive():
            if world.is_dead(name):
                continue
            inbox = world.inbox(name)
            if not inbox and self._idle(name, now):
                commands[name] = _STILL
            else:
                commands[name] = self._robot_step(name, world.observe(name), inbox)
        world.step(commands)
        world.record_collisions()

    def _idle(self, name: str, now: float) -> bool:
        """Whether ``name``'s step at ``now`` [s], given an empty inbox, would only return
        :data:`_STILL`: no timer of its agent or its cache dialog is due, and it runs no
        activity or one that still waits for the cache's answer. Its observation is then not
        needed (an agent reads its own observation only within its own step)."""
        if now >= self.clients[name].next_wakeup() or now >= self.agents[name].next_wakeup():
            return False
        run = self.running.get(name)
        if run is None:
            return name not in self._aside
        return run.ask is not None and not self.clients[name].has_answer(run.ask[0])

    # ------------------------------------------------------------ per robot, per period
    def _controller(self, name: str) -> Callable[[RobotObservation, Sequence[Envelope]], RobotCommand]:
        def ctrl(obs: RobotObservation, inbox: Sequence[Envelope]) -> RobotCommand:
            return self._robot_step(name, obs, inbox)

        return ctrl

    def _robot_step(self, name: str, obs: RobotObservation, inbox: Sequence[Envelope]) -> RobotCommand:
        """One control period of robot ``name``: its mail, its agent's and cache dialog's
        timers, and a step of the activity it runs; the command for its motors."""
        agent = self.agents[name]
        self._obs[name] = obs
        now = obs.t
        skill_mail: list[Envelope] = []
        client = self.clients[name]
        book = self.claim_books.get(name)
        for env in inbox:
            if isinstance(env.msg, CLAIM_MESSAGES):
                if book is not None:
                    book.receive(env.msg, now)
            elif isinstance(env.msg, AGENT_MESSAGES):
                self._apply(name, agent.on_message(env.msg, now), now)
            elif isinstance(env.msg, CACHE_MESSAGES):
                client.receive(env.msg)
            else:
                skill_mail.append(env)
        if now >= client.next_wakeup():
            self._apply(name, client.due(now), now)
        if now >= agent.next_wakeup():
            self._apply(name, agent.on_tick(now), now)
        run = self.running.get(name)
        if run is None and name in self._aside:
            return self._step_aside(name, obs, skill_mail)
        if run is None or not self._resume(name, run):
            return RobotCommand()
        if run.result is not None:  # decided at start (e.g. out of stock, unreachable target)
            self._finish(name, run, run.result, now)
            return RobotCommand()
        assert run.skill is not None
        try:
            cmd = run.skill.step(obs, skill_mail)
        except PlanningError as exc:  # a skill step that plans outside a Chain
            run.skill.fail(now, f"planning: {exc}", A.Result.NO_PATH)
            cmd = RobotCommand()
        if run.skill.done:
            self._finish(name, run, self._outcome(name, run), now)
        return cmd

    def _resume(self, name: str, run: _Running) -> bool:
        """An activity waiting for the cache's answer goes on once it came: False while it
        has not."""
        if run.ask is None:
            return True
        req, then = run.ask
        answer = self.clients[name].answer(req)
        if answer is None:
            return False
        run.ask = None
        try:
            run.skill, run.result = then(answer)
        except PlanningError as exc:
            run.result = A.Outcome(A.Result.NO_PATH, self.contexts[name].held is not None, f"planning: {exc}")
        return True

    def _ask(self, name: str, make: Callable[[str, int], Any], then: _Then) -> tuple[int, _Then]:
        """Send the cache a request (``make(sender, req)``) from ``name``'s radio; the
        activity waits for the answer (:meth:`_resume`)."""
        req, send = self.clients[name].request(make, self.t)
        self._apply(name, [send], self.t)
        return req, then

    def _tell(self, name: str, make: Callable[[str, int], Any]) -> None:
        """Send the cache a report (``make(sender, req)``), re-sent until acknowledged."""
        _req, send = self.clients[name].request(make, self.t, report=True)
        self._apply(name, [send], self.t)

    def _abort(self, name: str, cmd: A.Abort, now: float) -> None:
        """Honour the agent's :class:`~youbotsim.team.protocol.Abort` of its running activity
        while the part has not changed hands (see the module doc)."""
        run = self.running.get(name)
        if run is None or run.activity.id != cmd.activity_id or run.skill is None or run.skill.done:
            return
        act = run.activity
        held = self.contexts[name].held is not None
        if isinstance(act, A.Handoff):
            if (act.role == "take") == held:
                return  # the part already changed hands
        elif isinstance(act, A.Place):
            inner = getattr(run.skill, "inner", run.skill)
            if actions.gripper_opened(inner):
                return  # the part is down
        else:
            return
        run.aborted = cmd.result
        run.skill.fail(now, f"aborted by the agent: {cmd.result.value}", cmd.result)

    def _apply(self, name: str, cmds: Sequence[A.Command], now: float) -> None:
        for c in cmds:
            if isinstance(c, A.Send):
                self.world.network.send(name, c.to, c.msg, now)
            elif isinstance(c, A.Start):
                self._begin(name, c.activity, now)
            elif isinstance(c, A.Abort):
                self._abort(name, c, now)

    # ------------------------------------------------------------ starting an activity
    def _begin(self, name: str, act: A.Activity, now: float) -> None:
        """Log ``act`` and start its skill; a :class:`PlanningError` while building the skill
        becomes the activity's outcome (reported at the next control period)."""
        rec = ActivityRecord(name, now, None, type(act).__name__.lower(), "")
        skill: Skill | None = None
        result: A.Outcome | None = None
        ask: tuple[int, _Then] | None = None
        try:
            started = self._start(name, act, rec, now)
            if isinstance(started[0], int):
                ask = started  # type: ignore[assignment]
            else:
                skill, result = started  # type: ignore[assignment]
        except PlanningError as exc:
            result = A.Outcome(A.Result.NO_PATH, self.contexts[name].held is not None, f"planning: {exc}")
        self.activity_log[name].append(rec)
        self._end_aside(name, now)
        self.running[name] = _Running(act, skill, rec, result, ask=ask)

    def _start(self, name: str, act: A.Activity, rec: ActivityRecord,
               now: float) -> tuple[Skill | None, A.Outcome | None] | tuple[int, _Then]:
        """The skill for ``act`` or, if it is decided at once, its outcome, or (a request to
        the cache, what to do with its answer); sets ``rec``'s kind and detail."""
        if isinstance(act, A.Travel):
            rec.kind = f"travel:{act.purpose}"
            if act.purpose in ("cache", "return") and act.part_type is not None:
                return self._travel_to_cache(name, act, rec)
            skill, rec.detail = self._travel_skill(name, act)
            return skill, None
        if isinstance(act, A.Fetch):
            rec.kind, rec.detail = "fetch", act.part_type
            return self._start_fetch(name, act, rec)
        if isinstance(act, A.Handoff):
            rec.kind, rec.detail = f"handoff:{act.role}", act.partner
            if act.role == "give":
                return self._give_skill(name, act, now), None
            return self._take_skill(name, act, now), None
        if isinstance(act, A.Place):
            rec.kind, rec.detail = "place", act.part
            return self._start_place(name, act, now)
        if isinstance(act, A.Return):
            rec.kind, rec.detail = "return", act.part_type
            return self._start_return(name, act, rec)
        raise PlanningError(f"unknown activity {type(act).__name__}")  # pragma: no cover

    def _travel_to_cache(self, name: str, act: A.Travel, rec: ActivityRecord) -> tuple[int, _Then]:
        """Ask the cache to hold a slot (a full one to fetch from, an empty one to put a part
        back into), then drive to it; without one, the fetch (return) will find out."""
        ctx = self.contexts[name]
        empty = act.purpose == "return"
        t = str(act.part_type)
        near, others = self._fix_xy(name), tuple(self._others_xy(name))

        def then(answer: CacheReply) -> tuple[Skill | None, A.Outcome | None]:
            if answer.result is not A.Result.OK:
                rec.detail = "no free slot" if empty else "no part in the cache"
                return actions.SucceedAtOnce(), None
            slot = self._slot_at[answer.slot]
            rec.detail = f"to {slot.part_name}"
            goal = backed_off(slot.station, actions.PLACE_APPROACH) if empty else tuple(slot.station)
            return Navigate(ctx, NavGoal(goal)), None

        return self._ask(name, lambda s, r: CacheReserve(s, r, t, empty, near, others), then)

    def _travel_skill(self, name: str, act: A.Travel) -> tuple[Skill, str]:
        """The navigation for ``act`` and the activity's detail."""
        ctx = self.contexts[name]
        if act.purpose == "task_location" and name in self.layout.homes:
            return Navigate(ctx, NavGoal(self.layout.homes[name])), "home"
        if act.purpose == "assembly" and act.partner is not None:
            target = act.partner if act.partner in self.layout.cells else self._nearest_home(name, act.goal)
            self._last_partner[name] = target
            return actions.NavigateFirst(ctx, self._wait_poses(name, target)), target
        # anything else: the goal as given, heading kept
        obs = self._obs.get(name)
        f = obs.fix if obs is not None else None
        yaw = float(f.base_planar[2]) if f is not None else 0.0
        return Navigate(ctx, NavGoal((float(act.goal[0]), float(act.goal[1]), yaw))), act.purpose

    def _start_fetch(self, name: str, act: A.Fetch, rec: ActivityRecord) -> tuple[int, _Then]:
        """Ask the cache for a part of ``act.part_type``, then pick it from the slot it names."""
        near, others = self._fix_xy(name), tuple(self._others_xy(name))

        def then(answer: CacheReply) -> tuple[Skill | None, A.Outcome | None]:
            if answer.result is A.Result.CACHE_BUSY:
                aside = self._aside_poses(name) if self._among_cache_stations(name) else ()
                return actions.cache_busy(self.contexts[name], aside), None
            if answer.result is not A.Result.OK:
                return None, A.Outcome(answer.result, False, answer.result.value.replace("_", " "))
            slot = self._slot_at[answer.slot]
            rec.detail = f"{act.part_type} from {slot.part_name}"
            skill = self._pick_skill(name, slot)
            self._fetching[name] = (slot, answer.label)
            return skill, None

        return self._ask(name, lambda s, r: CacheTake(s, r, act.part_type, near, others), then)

    def _pick_skill(self, name: str, slot: CacheSlot) -> Skill:
        """The pick of ``slot``, with a grasp that suits the cell where the part will be
        presented: a turned one if a failed robot blocks the giver station of the assembly
        robot this robot last headed for (any cell's grasp suits a part fetched first)."""
        target = self._partner_cell(name)
        free = self._free_cells(name, target)
        cell = free[0] if free else self.layout.cells[target]
        size = self.blueprint.part_types[slot.type_name].size
        return actions.pick_skill(self.contexts[name], slot, cell, size, aside=self._aside_poses(name))

    def _aside_poses(self, name: str) -> list[BasePose]:
        """Where delivery robot ``name`` gets out of the way of the cache's stations when it
        cannot get at its own (:meth:`_wait_poses` at the cell of the assembly robot it last
        headed for): the site plan keeps waiting poses clear of the cache."""
        return self._wait_poses(name, self._partner_cell(name))

    def _partner_cell(self, name: str) -> str:
        """The assembly robot whose cell delivery robot ``name`` last headed for (the first
        cell's before its first such travel)."""
        target = self._last_partner.get(name)
        return target if target in self.layout.cells else sorted(self.layout.cells)[0]

    def _among_cache_stations(self, name: str) -> bool:
        """Whether ``name`` (at its latest fix) stands where it keeps a cache station blocked
        (:meth:`CacheKeeper.blocked`)."""
        xy = self._fix_xy(name)
        return xy is not None and any(self.slots.blocked(s, (xy,)) for s in self.world.scene.cache.slots)

    def _give_skill(self, name: str, act: A.Handoff, now: float) -> Skill:
        """Hand the held part to ``act.partner`` at a free cell, then park at a waiting pose."""
        ctx = self.contexts[name]
        giver = self._giver_at_free_cell(name, act.partner)
        skill = actions.give_skill(ctx, giver, lambda: self._park_poses(name, act.partner))
        rec = self._open_handoff.get((act.partner, name))
        if rec is None:  # the receiver's record is missing (its start was not seen here)
            rec = HandoffRecord(name, act.partner, ctx.held.part_name if ctx.held else "", now)
            self.handoffs.append(rec)
            self._open_handoff[(act.partner, name)] = rec
        return skill

    def _take_skill(self, name: str, act: A.Handoff, now: float) -> Skill:
        """Take a part from ``act.partner``; opens the handoff's record."""
        # the part's label (for the receiver's belief and the record) came in the giver's
        # Arrived; where the part is, the receiver learns from the giver's offers
        label = act.part or UNKNOWN_PART  # the receiver learns it from the giver's offers
        rec = HandoffRecord(act.partner, name, label, now)
        self.handoffs.append(rec)
        self._open_handoff[(name, act.partner)] = rec
        return actions.receive_skill(self.contexts[name], act.partner, label, act.part_type)

    def _start_place(self, name: str, act: A.Place, now: float) -> tuple[Skill | None, A.Outcome | None]:
        """Place the held part at the blueprint pose of ``act.part``, then go home (claiming
        the stations first when several assembly robots share the site)."""
        ctx = self.contexts[name]
        if ctx.held is None:
            return None, A.Outcome(A.Result.NO_PART, False, "holds no part")
        pose = self.blueprint.part(act.part).pose
        body = ctx.held.part_name
        failed = self.failed_candidates.setdefault((name, act.part), [])
        groups, resolve = self._candidate_groups(name, act.part, failed)
        if not groups:
            why = (f"every placement candidate of {act.part} failed: {failed[-1][1]}" if failed else
                   f"no placement candidate of {act.part} for the held grasp is clear of the placed parts and "
                   f"the other robots")
            self.gave_up[act.part] = why
            # every candidate was tried and failed (blocked), or none is clear (no path)
            res = A.Result.BLOCKED if failed else A.Result.NO_PATH
            return actions.WaitThenFail(GIVE_UP_WAIT, f"gave up: {why}", res), None
        self.gave_up.pop(act.part, None)
        book = self.claim_books.get(name)
        gate = StationGate(ctx, book, now, act.part) if book is not None else None
        skill = actions.CandidatePlacement(ctx, pose, groups, self.layout.homes.get(name), failed, gate, resolve=resolve)
        self._placing[name] = (act.part, body)
        return skill, None

    def _start_return(self, name: str, act: A.Return, rec: ActivityRecord
                      ) -> tuple[Skill | None, A.Outcome | None] | tuple[int, _Then]:
        """Put the held part down in an empty cache slot of its type (the cache names it): a
        placement at the slot's rest pose, facing the slot as a pick would."""
        ctx = self.contexts[name]
        if ctx.held is None:
            return None, A.Outcome(A.Result.NO_PART, False, "holds no part")
        near, others = self._fix_xy(name), tuple(self._others_xy(name))

        def then(answer: CacheReply) -> tuple[Skill | None, A.Outcome | None]:
            if answer.result is not A.Result.OK or ctx.held is None:
                return None, A.Outcome(A.Result.CACHE_FULL, ctx.held is not None, "no free slot")
            slot = self._slot_at[answer.slot]
            rec.detail = f"{ctx.held.part_name} into {slot.part_name}"
            place = PlaceAtPose(ctx, slot.T_world_part, approach_yaw=float(slot.station[2]))
            self._returning[name] = (slot, ctx.held.part_name)
            return actions.approach_then_place(ctx, place, None), None

        return self._ask(name, lambda s, r: CacheReserve(s, r, act.part_type, True, near, others), then)

    def _candidate_groups(self, name: str, part: str, failed: Sequence[tuple[tuple[BasePose, ...], str]]
                          ) -> tuple[list[list[Any]], Callable[[Any], Any]]:
        """``name``'s placement candidates for ``part`` with the grasp it holds, as groups of
        equal rank (the plans of one group differ only in the way round of the part), best
        first, without those that failed (:attr:`failed_candidates`); the stations keep clear
        of the other assembly robots' homes and of robots ``name`` believes dead. What is
        placed and who is dead are ``name``'s own beliefs (its agent's state, built from the
        messages it received), not the executor's ground truth.

        Also the function that tells how a group clears the placed parts in 3D
        (:func:`~youbotsim.site.reach.group_clearance`), which the placement calls on a group
        only when it is about to try it (a sweep costs milliseconds; most placements take
        their first group): against the parts placed and, with other assembly robots at work,
        those ready to be placed, which one of them may set down while this one drives in."""
        ctx = self.contexts[name]
        assert ctx.held is not None
        agent = self.agents[name]
        keep = [h[:2] for a, h in self.layout.homes.items() if a != name and a not in agent.dead]
        keep += self._dead_xy(name)
        placed = {p for p in agent.state.ids if agent.state.is_placed(p)}
        grasp = np.array(ctx.held.T_tool_part, dtype=float)
        cands = placement_candidates(self.blueprint, part, self.site.robot, placed,
                                     T_tool_part=grasp, keep_clear=keep,
                                     geometry=self.site.geometry, sweep=False)
        bad = {st for stations, _ in failed for st in stations}
        groups: list[Any] = []
        last: tuple[Any, ...] | None = None
        for c in cands:
            if tuple(round(float(v), 6) for v in c.station) in bad:
                continue
            # straight-in candidates of one rank on one side of the part (the part either way
            # round: the skill picks the one needing the least wrist rotation) are one group;
            # a sideways one stands alone
            key = (c.cost, c.plan.high) if c.approach is None else (c.cost, c.plan.high, c.approach)
            same_side = bool(groups) and angle_distance(groups[-1][0][0].approach_yaw, c.plan.approach_yaw) < GROUP_ANGLE
            if key != last or not same_side:
                groups.append(([], c.approach, c.retreat, None, False))
                last = key
            groups[-1][0].append(c.plan)
        # another assembly robot may place a part while this one places: what is ready (every
        # predecessor placed) may stand by the time this arm passes
        others = [a for a in self.team.assembly if a != name and a not in agent.dead]
        ready = {p for p in agent.state.ids if p != part and agent.state.is_ready(p)} if others else set()
        frozen = frozenset(placed | ready)

        def resolve(group: Any) -> Any:
            return group_clearance(self.blueprint, part, self.site.robot, group[0], grasp, group[1], group[2],
                                   frozen, self.site.geometry)

        return groups, resolve

    # ------------------------------------------------------------ where to go
    def _fix_xy(self, name: str, of: str | None = None) -> tuple[float, float] | None:
        """(x, y) [m] of robot ``of`` (default ``name`` itself) from ``name``'s latest
        observation: its own fix, or the other robots' fixes it received (never the world's)."""
        obs = self._obs.get(name)
        if obs is None:
            return None
        f = obs.fix if of is None or of == name else obs.others.get(of)
        if f is None:
            return None
        return float(f.base.position[0]), float(f.base.position[1])

    def _others_xy(self, name: str) -> list[tuple[float, float]]:
        """The latest fixes (x, y) [m] of the other robots that ``name`` received."""
        return [xy for r in self.team.names if r != name and (xy := self._fix_xy(name, r)) is not None]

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
            candidates.append(backed_off(c.giver_station, WAIT_BACK))
        return next((pose for pose in candidates if self._clear_of(dead, pose)), own)

    def _wait_poses(self, name: str, target: str) -> list[BasePose]:
        """Where ``name`` may wait at ``target``'s cell, in the order to try: its waiting pose
        (:meth:`_wait_pose`), then the other delivery robots' there; those another robot
        stands at now (at the fixes ``name`` has) last. A waiting pose whose navigation
        failed is not tried again in that travel."""
        own = self._wait_pose(name, target)
        poses = [own] + [w for d in self.team.delivery if (w := self.layout.waits[(d, target)]) != own]
        taken = self._others_xy(name)
        return sorted(poses, key=lambda p: not self._clear_of(taken, p))

    def _park_poses(self, name: str, target: str) -> list[BasePose]:
        """Where giver ``name`` parks when its handoff with ``target`` ends, in the order to
        try: :meth:`_wait_poses` at ``target``'s cell, then its own waiting poses at the
        other cells (nearest first, none beside a robot it believes dead). A giver that
        reached none of the first would stand where it stopped, in the way of the next giver
        at the cell: two robots each waiting where the other's goals lie (the navigator's
        known limit) stayed so for good (found with a dead assembly robot, whose cell's
        givers then all queue at the other cell)."""
        poses = self._wait_poses(name, target)
        here = self._fix_xy(name)
        dead = self._dead_xy(name)
        others = [w for a in sorted(self.layout.cells) if a != target
                  and (w := self.layout.waits[(name, a)]) not in poses and self._clear_of(dead, w)]
        if here is not None:
            others.sort(key=lambda w: math.hypot(w[0] - here[0], w[1] - here[1]))
        return poses + others

    def _nearest_home(self, name: str, xy: Sequence[float]) -> str:
        """The assembly robot whose cells' centroid (in ``name``'s own partition) is nearest to
        ``xy`` (x, y) [m]."""
        locs = self.agents[name].partition.task_locations
        best = min(
            self.layout.cells,
            key=lambda a: (math.hypot((locs.get(a) or (1e9, 1e9))[0] - xy[0], (locs.get(a) or (1e9, 1e9))[1] - xy[1]), a),
        )
        return best

    def _free_cells(self, name: str, receiver: str) -> list[HandoffCell]:
        """The receiver's cell and the same cell turned by +90 and -90 deg about the
        receiver's home (:meth:`TeamLayout.turned_cells`), without those whose giver station
        a robot ``name`` believes dead stands at (at its last fix)."""
        candidates = self.layout.turned_cells(receiver, self.contexts[name])
        dead = self._dead_xy(name)
        return [c for c in candidates if self._clear_of(dead, c.giver_station)]

    def _dead_xy(self, name: str) -> list[tuple[float, float]]:
        """Last fixes (x, y) [m] of the robots ``name`` believes dead."""
        return [xy for r in sorted(self.agents[name].dead) if (xy := self._fix_xy(name, r)) is not None]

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

    # ------------------------------------------------------------ ending an activity
    def _outcome(self, name: str, run: _Running) -> A.Outcome:
        """What the robot believes of its finished skill."""
        skill = run.skill
        assert skill is not None
        ctx = self.contexts[name]
        ok = skill.status == SkillStatus.SUCCEEDED
        label = ""
        if isinstance(run.activity, A.Fetch):
            label = self._end_fetch(name, skill, ok)
            if not ok:
                ctx.held = None  # the next pick opens the gripper first
        elif isinstance(run.activity, A.Return):
            self._end_return(name, ok)
        result = A.Result.OK if ok else (run.aborted or skill.result or A.Result.FAILED)
        return A.Outcome(result, ctx.held is not None, skill.reason or "", label)

    def _end_return(self, name: str, ok: bool) -> None:
        """Tell the cache that ``name`` put a part back into its slot (or failed to)."""
        slot, label = self._returning.pop(name, (None, ""))
        if slot is None:
            return
        t = slot.type_name
        self._tell(name, lambda s, r: CacheReturned(s, r, t, slot.part_name, label, ok))

    def _end_fetch(self, name: str, skill: Skill, ok: bool) -> str:
        """Tell the cache how ``name``'s pick ended; the label of the part picked (the cache
        named the part lying in the slot, also one put back) or ``""``."""
        slot, label = self._fetching.pop(name, (None, ""))
        if slot is None:
            return ""
        ctx = self.contexts[name]
        if ok and label and ctx.held is not None and ctx.held.part_name != label:
            ctx.held = dataclasses.replace(ctx.held, part_name=label)
        chain = skill.chain
        reached = set() if chain is None else {lab for (lab, *_r) in chain.log} | {chain.phase}
        # out, or disturbed by a failed grasp (the slot is not given out again); else the part
        # is still in its slot (the gripper never came near it)
        out = ok or bool(reached & TOUCH_PHASES)
        self._tell(name, lambda s, r: CachePicked(s, r, slot.part_name, out))
        return label if ok else ""

    def _finish(self, name: str, run: _Running, outcome: A.Outcome, now: float) -> None:
        self.running.pop(name, None)
        rec = run.record
        rec.t1 = now
        rec.ok = outcome.ok
        rec.reason = None if outcome.ok else (outcome.detail or "failed")
        skill = run.skill
        rec.phases = phase_log_of(skill)
        rec.wait = waiting_time(rec.phases)
        act = run.activity
        if isinstance(act, A.Handoff):
            self._end_handoff(name, act, skill, outcome, now)
        elif isinstance(act, A.Place):
            self._end_place(name, act, outcome, now)
        if self.on_activity_end is not None:
            self.on_activity_end(name, rec)
        self._apply(name, self.agents[name].on_done(act.id, outcome, now), now)
        if isinstance(act, A.Fetch) and outcome.ok and name not in self.running:
            self._clear_cache(name, now)

    # ------------------------------------------------------------ out of the cache's way
    def _clear_cache(self, name: str, now: float) -> None:
        """After a fetch its agent follows with no activity (no cell is ready for the part
        yet, or it waits for a slot's answer): while other delivery robots (alive, as far as
        ``name`` knows) may need the cache, a robot standing where it keeps a cache station
        blocked (:meth:`_among_cache_stations`, at its latest fix) drives with its part to the
        waiting poses (:meth:`_aside_poses`) instead of keeping the others from the parts
        beside it until its agent sends it on. Any activity its agent starts ends the drive
        (:meth:`_end_aside`); it is logged as ``travel:aside``."""
        dead = self.agents[name].dead
        others = [d for d in self.team.delivery if d != name and d not in dead]
        if not others or not self._among_cache_stations(name):
            return
        poses = self._aside_poses(name)
        if not poses:
            return
        rec = ActivityRecord(name, now, None, "travel:aside", "out of the cache's way")
        self.activity_log[name].append(rec)
        self._aside[name] = (actions.NavigateFirst(self.contexts[name], poses), rec)

    def aside_of(self, name: str) -> ActivityRecord | None:
        """The record of ``name``'s drive out of the cache's way, while it drives (read only)."""
        aside = self._aside.get(name)
        return aside[1] if aside is not None else None

    def _step_aside(self, name: str, obs: RobotObservation, inbox: Sequence[Envelope]) -> RobotCommand:
        skill, _rec = self._aside[name]
        cmd = skill.step(obs, inbox)
        if skill.done:
            self._end_aside(name, obs.t)
        return cmd

    def _end_aside(self, name: str, now: float) -> None:
        """End ``name``'s drive out of the cache's way (done, or an activity starts)."""
        aside = self._aside.pop(name, None)
        if aside is None:
            return
        skill, rec = aside
        rec.t1 = now
        failed = skill.status == SkillStatus.FAILED  # (still running: ended by the activity)
        rec.ok = not failed
        rec.reason = (skill.reason or "failed") if failed else None
        rec.phases = phase_log_of(skill)

    def _end_place(self, name: str, act: A.Place, outcome: A.Outcome, now: float) -> None:
        """Record the placement attempt with its ground-truth error."""
        part, body = self._placing.pop(name, (act.part, ""))
        # the robot's own label of what it held: ground truth only for a part of the scene
        known = bool(body) and body in self._scene_parts
        err = self.world.placement_error(body, self.blueprint.part(part).pose) if known else (math.nan, math.nan)
        self.placement_attempts.append(
            {"part": part, "robot": name, "body": body, "t": now, "ok": outcome.ok,
             "position_error": err[0], "angle_error": err[1]}
        )
        if outcome.ok and part not in self.placements:
            self.placements[part] = Placement(part, name, body, now, err)
            self.failed_candidates.clear()  # the structure changed: every station may be tried again
            self.gave_up.clear()
        elif not outcome.ok and outcome.holding and outcome.result is not A.Result.OCCUPIED \
                and part not in self.placements:
            # every candidate failed with the part still in hand: the agent gives it up until
            # the structure changes; the record (and the watchdog) keep why
            self.gave_up[part] = outcome.detail or outcome.result.value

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
                if rec.part == UNKNOWN_PART:  # named in an offer after the take began
                    rec.part = inner.part_name
            truth = handoff_outcome(self.world, rec.part, rec.giver, rec.receiver) if rec.part.endswith("/") \
                and rec.part != UNKNOWN_PART else None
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
        """End the running activities' log intervals at ``t_end`` (the trial ended), drives out
        of the cache's way included."""
        for name in list(self._aside):
            rec = self._aside[name][1]
            self._end_aside(name, t_end)
            if rec.reason is None:  # still driving: as an activity still running
                rec.ok, rec.reason = None, "trial ended"
        for run in self.running.values():
            rec = run.record
            if rec.t1 is not None:
                continue
            rec.t1 = t_end
            rec.reason = "trial ended"
            rec.phases = phase_log_of(run.skill)
            rec.wait = waiting_time(rec.phases)
            if run.skill is not None and run.skill.phase in WAIT_PHASES:  # still waiting: since the last step ended
                t_wait = max((e[2] for e in rec.phases), default=rec.t0)
                rec.wait += max(0.0, t_end - t_wait)
