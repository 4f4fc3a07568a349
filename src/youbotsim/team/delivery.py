"""The delivery robot's agent: fetches parts from the cache for the neediest assembly robot.

Two protocols (:attr:`~youbotsim.team.agent.AgentConfig.delivery`): ``on_demand`` asks the
assembly robot with the highest advertised demanding mass for a slot, then fetches a part for
it; ``fetch_first`` (the paper's, Section VI-E) fetches a part of a type some cell still needs,
then listens and asks the assembly robot with the highest demanding mass for that type. A
delivery robot whose part no cell can take puts it back into the cache (:class:`Return`) after
``hold_timeout`` if nothing of its type is left to place or another type is in demand: so a
surplus part never blocks a robot for good. A part that :data:`HANDOFF_MISSES` handoffs in a
row to live receivers left in its gripper goes back into the cache too: the receivers found it
nowhere near where the giver believes it is (it slid or tilted in the fingers, e.g. pulled from
the gripper of a receiver that died closing on it), and the pick from the cache grasps it
afresh.
"""

from __future__ import annotations

import math

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.team.agent import Agent, AgentConfig, Team
from youbotsim.team.protocol import (
    Activity,
    Arrived,
    Command,
    Demand,
    Fetch,
    Handoff,
    HandoffAbort,
    HandoffEnd,
    HandoffStart,
    Heartbeat,
    Message,
    Outcome,
    Result,
    Return,
    Send,
    SlotCancel,
    Start,
    SlotReply,
    SlotRequest,
    Travel,
)


#: handoffs in a row that a live receiver failed to take from this robot (offered for
#: ``handoff_timeout`` without a grasp report) before it puts the part back into the cache
#: (its grasp of the part is then taken as spoiled)
HANDOFF_MISSES = 2


class DeliveryAgent(Agent):
    """A delivery robot: fetches parts from the cache for the neediest assembly robot."""

    role = "delivery"

    def __init__(self, name: str, blueprint: Blueprint, team: Team, config: AgentConfig | None = None) -> None:
        super().__init__(name, blueprint, team, config)
        if name not in team.delivery:
            raise ConfigError("agent", name, "is not a delivery robot")
        self.demand: dict[str, dict[str, float]] = {a: {} for a in team.assembly}
        self.ahead: dict[str, dict[str, int]] = {a: {} for a in team.assembly}
        self.denied: set[tuple[str, str]] = set()
        #: idle | requesting | to_cache | to_robot | waiting | handoff | returning
        self.phase = "idle"
        self.holding: str | None = None
        self.held_part = ""  #: the label of the part in the gripper (from the fetch)
        self.target: str | None = None
        self.req = 0
        self.req_type: str | None = None
        self._req_deadline = math.inf
        self._hold_since: float | None = None  # idle with a part no cell can take since
        self.peers_holding: dict[str, str | None] = {}  # delivery robot -> type it holds
        #: (assembly robot, req) of a handoff given up whose HandoffEnd has not been heard
        #: -> (when to say the HandoffAbort again, when it was last said)
        self._aborts: dict[tuple[str, int], tuple[float, float]] = {}
        self._ended: dict[str, int] = {}  # assembly robot -> the latest req of its HandoffEnds heard
        self.deliveries = 0
        self.returned = 0
        #: failed handoffs in a row of the part in the gripper to a live receiver
        self.misses = 0

    def next_wakeup(self) -> float:
        hold = math.inf
        if self._hold_since is not None and self.phase == "idle" and self.activity is None:
            hold = self._hold_since + self.config.hold_timeout
        req = self._req_deadline if self.phase in ("requesting", "waiting") else math.inf
        if self._aborts:  # (asked several times a period: no generator while none is pending)
            return min(self._next_beat, req, hold, min(t for t, _sent in self._aborts.values()))
        return min(self._next_beat, req, hold)

    def _start(self, act: Activity) -> Start:
        self._hold_since = None  # busy again: the hold timer starts anew when idle
        return super()._start(act)

    def _heartbeat(self) -> Heartbeat:
        slot = (self.target, self.req) if self.target is not None and self.phase != "idle" else None
        return Heartbeat(self.name, self.role, tuple(self.known), slot, self.holding)

    def start(self, now: float) -> list[Command]:
        out = super().start(now)
        out.extend(self._decide(now))
        return out

    def on_tick(self, now: float) -> list[Command]:
        out = super().on_tick(now)
        for key, (t, sent) in self._aborts.items():
            if now < t:
                continue
            # no HandoffEnd since the abort: it (or the HandoffEnd) was lost; said again to a
            # robot heard since (not into the silence of one that may have died)
            if self._last_seen.get(key[0], -math.inf) > sent:
                self._aborts[key] = (now + self.config.request_timeout, now)
                out.append(Send(key[0], HandoffAbort(self.name, key[1], repeat=True)))
            else:
                self._aborts[key] = (now + self.config.heartbeat_period, sent)
        if (self.phase == "idle" and self.activity is None and self.holding is not None
                and self._hold_since is not None and now >= self._hold_since + self.config.hold_timeout):
            self._hold_since = None
            if self._surplus():
                self.phase = "returning"
                out.append(self._start(Travel(self._new_id(), self.team.cache_xy, "return", part_type=self.holding)))
            else:
                self._hold_since = now  # still needed later: look again after hold_timeout
            return out
        if self.phase == "requesting" and now >= self._req_deadline:
            if self.target is not None and self.req_type is not None:
                self.denied.add((self.target, self.req_type))
                out.append(Send(self.target, SlotCancel(self.name, self.req)))
            self.phase = "idle"
            self._req_deadline = math.inf
            out.extend(self._decide(now))
        elif self.phase == "waiting" and now >= self._req_deadline and self.target is not None:
            # No HandoffStart yet: repeat Arrived (harmless if it was not lost), with the
            # part's label (the first one may have been lost)
            self._req_deadline = now + self.config.request_timeout
            out.append(Send(self.target, Arrived(self.name, self.req, self.held_part)))
        return out

    def on_message(self, msg: Message, now: float) -> list[Command]:
        if isinstance(msg, Heartbeat) and msg.role == "delivery":
            self.peers_holding[msg.sender] = msg.holding
        return super().on_message(msg, now)

    def _after_state_change(self, now: float) -> list[Command]:
        self.denied.clear()
        return self._decide(now) if self.phase == "idle" else []

    def _unplaced(self, part_type: str) -> int:
        """Parts of ``part_type`` this robot does not know placed."""
        return sum(1 for p in self.blueprint.parts if p.type == part_type and not self.state.is_placed(p.id))

    def _held_by_peers(self, part_type: str) -> int:
        """Parts of ``part_type`` in the grippers of the other (live) delivery robots."""
        return sum(1 for d, t in self.peers_holding.items() if t == part_type and d not in self.dead)

    def _surplus(self) -> bool:
        """The part in the gripper is better back in the cache: nothing of its type is left to
        place, or another type in stock is in demand (this robot could fetch that instead)."""
        t = self.holding
        if t is None:
            return False
        if self._unplaced(t) == 0:
            return True
        return any(m > 0.0 and u != t and self.state.available(u)
                   for a in self.alive_assembly() for u, m in self.demand.get(a, {}).items())

    def _on_peers_dead(self, peers: list[str], now: float) -> list[Command]:
        for p in peers:
            self.demand.pop(p, None)
            self.ahead.pop(p, None)
        self._aborts = {k: t for k, t in self._aborts.items() if k[0] not in peers}
        out = super()._on_peers_dead(peers, now)
        if self.target in peers and self.phase in ("requesting", "waiting"):
            self.phase = "idle"
            self._req_deadline = math.inf
            self.target = None
            out.extend(self._decide(now))
        return out

    # ------------------------------------------------------------ decisions
    def _choose(self) -> tuple[str, str, bool] | None:
        """The (assembly robot, type, ahead) to serve next, or None: the highest demanding
        mass; without any, and with ``lookahead``, the most parts coming up."""
        best: tuple[float, str, str] | None = None
        for a in self.alive_assembly():
            masses = self.demand.get(a, {})
            if self.holding is not None:
                types = [self.holding]
            else:
                types = [t for t in sorted(masses) if self.state.available(t)]
            for t in types:
                if (a, t) in self.denied:
                    continue
                m = masses.get(t, 0.0)
                if self.holding is not None:
                    # A part in hand goes to any robot with a ready target of its type.
                    if not self.state.ready_in(a, t):
                        continue
                elif m <= 0.0:
                    continue
                key = (-m, a, t)
                if best is None or key < best:
                    best = key
        if best is None and self.holding is None and self.config.lookahead:
            for a in self.alive_assembly():
                for t, n in sorted(self.ahead.get(a, {}).items()):
                    if n <= 0 or (a, t) in self.denied or not self.state.available(t):
                        continue
                    key = (-float(n), a, t)
                    if best is None or key < best:
                        best = key
            return None if best is None else (best[1], best[2], True)
        return None if best is None else (best[1], best[2], False)

    def _fetch_type(self) -> str | None:
        """``fetch_first``: the type to fetch without a slot: the one in the highest demand,
        else the type in stock with the most parts left to place that no other delivery
        robot holds (None: none)."""
        best: tuple[float, int, str] | None = None
        for t in sorted(self.blueprint.part_types):
            if not self.state.available(t):
                continue
            left = self._unplaced(t) - self._held_by_peers(t)
            if left <= 0:
                continue
            m = max((self.demand.get(a, {}).get(t, 0.0) for a in self.alive_assembly()), default=0.0)
            key = (-m, -left, t)
            if best is None or key < best:
                best = key
        return None if best is None else best[2]

    def _decide(self, now: float) -> list[Command]:
        if self.phase != "idle" or self.activity is not None:
            return []
        pick = self._choose()
        if pick is None:
            if self.holding is not None:
                if self._hold_since is None:
                    self._hold_since = now
                return []
            if self.config.delivery == "fetch_first":
                t = self._fetch_type()
                if t is not None:
                    self.target, self.req_type = None, t
                    self.phase = "to_cache"
                    return [self._start(Travel(self._new_id(), self.team.cache_xy, "cache", part_type=t))]
            return []
        self._hold_since = None
        a, t, ahead = pick
        if self.holding is None and self.config.delivery == "fetch_first":
            # fetch first, then ask the neediest robot for the type in hand
            self.target, self.req_type = None, t
            self.phase = "to_cache"
            return [self._start(Travel(self._new_id(), self.team.cache_xy, "cache", part_type=t))]
        self.req += 1
        self.target, self.req_type = a, t
        self.phase = "requesting"
        self._req_deadline = now + self.config.request_timeout
        return [Send(a, SlotRequest(self.name, self.req, t, self.holding is not None, ahead))]

    def _to_target(self) -> list[Command]:
        assert self.target is not None
        loc = self.partition.task_locations.get(self.target) or self.team.cache_xy
        self.phase = "to_robot"
        return [self._start(Travel(self._new_id(), loc, "assembly", partner=self.target))]

    def _handle(self, msg: Message, now: float) -> list[Command]:
        if isinstance(msg, Demand):
            self.demand[msg.sender] = dict(msg.masses)
            self.ahead[msg.sender] = dict(msg.ahead)
            self.denied = {d for d in self.denied if d[0] != msg.sender}
            return self._decide(now)
        if isinstance(msg, SlotReply) and msg.sender == self.target and msg.req == self.req:
            if self.phase == "requesting":
                self._req_deadline = math.inf
                if msg.granted:
                    if self.holding is not None:
                        return self._to_target()
                    self.phase = "to_cache"
                    return [self._start(Travel(self._new_id(), self.team.cache_xy, "cache", part_type=self.req_type))]
                self.denied.add((msg.sender, self.req_type or ""))
                self.phase = "idle"
                return self._decide(now)
            if not msg.granted and self.phase in ("to_robot", "waiting"):
                # The assembly robot no longer has a slot for us (e.g. cells were reassigned).
                self.denied.add((msg.sender, self.req_type or ""))
                if self.phase == "waiting":
                    self.phase = "idle"
                    self._req_deadline = math.inf
                    return self._decide(now)
            return []
        if isinstance(msg, (HandoffEnd, HandoffStart)):
            # the assembly robot's side of every handoff up to this one has ended
            self._ended[msg.sender] = max(msg.req if isinstance(msg, HandoffEnd) else msg.req - 1,
                                          self._ended.get(msg.sender, 0))
            self._aborts = {k: t for k, t in self._aborts.items()
                            if k[0] != msg.sender or k[1] > self._ended[msg.sender]}
        if isinstance(msg, HandoffEnd) and msg.sender == self.target and msg.req == self.req:
            if self.phase == "waiting" and msg.ok:
                # We never saw HandoffStart but the assembly robot has the part.
                self._req_deadline = math.inf
                self.holding, self.held_part = None, ""
                self.deliveries += 1
                self.phase = "idle"
                return self._decide(now)
            return []
        if isinstance(msg, HandoffStart) and msg.sender == self.target and msg.req == self.req:
            if self.phase == "waiting" and self.holding is not None:
                self._req_deadline = math.inf
                self.phase = "handoff"
                return [self._start(Handoff(self._new_id(), msg.sender, self.holding, "give", msg.req, self.held_part))]
        return []

    def _done(self, act: Activity, outcome: Outcome, now: float) -> list[Command]:
        if isinstance(act, Travel) and act.purpose == "return":
            if self.holding is None:
                self.phase = "idle"
                return self._decide(now)
            return [self._start(Return(self._new_id(), self.holding))]
        if isinstance(act, Return):
            self.phase = "idle"
            if outcome.ok or outcome.holding is False:
                self.holding, self.held_part = None, ""
                self.returned += 1
                self.misses = 0
            else:
                self._hold_since = now  # still holding it: try again after hold_timeout
            return self._decide(now)
        if isinstance(act, Travel) and act.purpose == "cache":
            return self._at_cache(now)
        if isinstance(act, Fetch):
            return self._fetched(act, outcome, now)
        if isinstance(act, Travel) and act.purpose == "assembly":
            if self.target in self.dead or (self.target, self.req_type) in self.denied:
                self.phase = "idle"
                return self._decide(now)
            self.phase = "waiting"
            self._req_deadline = now + self.config.request_timeout
            return [Send(self.target, Arrived(self.name, self.req, self.held_part))]
        if isinstance(act, Handoff):
            holding = outcome.holding if outcome.holding is not None else not outcome.ok
            out: list[Command] = []
            if outcome.ok or not holding:
                if outcome.ok:
                    self.deliveries += 1
                self.holding, self.held_part = None, ""
                self.misses = 0
            elif act.partner not in self.dead:
                if outcome.result is Result.TIMEOUT:
                    # offered for handoff_timeout without a grasp report (not a drive that
                    # failed on the way: that says nothing of the grasp)
                    self.misses += 1
                # the part never changed hands: tell the receiver to stop waiting for it,
                # again until its HandoffEnd of the slot is heard (unless it already was)
                out.append(Send(act.partner, HandoffAbort(self.name, act.req)))
                if self._ended.get(act.partner, 0) < act.req:
                    self._aborts[(act.partner, act.req)] = (now + self.config.request_timeout, now)
            if holding and self.misses >= HANDOFF_MISSES:
                # receivers keep missing it: the grasp is spoiled, the cache's pick renews it
                self.misses = 0
                self.phase = "returning"
                return out + [self._start(Travel(self._new_id(), self.team.cache_xy, "return", part_type=self.holding))]
            self.phase = "idle"
            return out + self._decide(now)
        return []

    def _at_cache(self, now: float) -> list[Command]:
        """At the cache: fetch the slot's type (or, without a slot, the chosen type)."""
        t = self.req_type
        lost = self.target is not None and self.target in self.dead
        if t is None or not self.state.available(t) or lost:
            self.phase = "idle"
            out: list[Command] = []
            if self.target is not None and self.target not in self.dead:
                out.append(Send(self.target, SlotCancel(self.name, self.req)))
            self.target = None
            return out + self._decide(now)
        return [self._start(Fetch(self._new_id(), t))]

    def _fetched(self, act: Fetch, outcome: Outcome, now: float) -> list[Command]:
        if outcome.ok:
            self.holding, self.held_part = act.part_type, outcome.part
            self.misses = 0
            if self.target is None or self.target in self.dead:
                self.phase = "idle"
                self.target = None
                return self._decide(now)
            return self._to_target()
        self.phase = "idle"
        out = [Send(self.target, SlotCancel(self.name, self.req))] if self.target is not None and self.target not in self.dead else []
        self.target = None
        return out + self._decide(now)


__all__ = ["DeliveryAgent"]
