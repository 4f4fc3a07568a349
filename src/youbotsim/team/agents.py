"""Assembly and delivery agents (Algorithm 1, Section II; Bolger et al. [5]).

An agent is one robot's decision maker. It owns its scheduler state (an
:class:`~youbotsim.scheduling.ordering.OrderingState` and a :class:`~youbotsim.scheduling.partition.Partition`) and
shares no mutable state with any other agent: it learns about the world only from messages
(part placed, demanding-mass broadcasts, supply changes, heartbeats, the handoff protocol) and
from the outcomes of its own activities.

Agents *decide*; executors *act*. Every agent method returns a list of commands:
:class:`Send` (a message for the network) and :class:`Start` (an activity: :class:`Travel`,
:class:`Fetch`, :class:`Handoff`, :class:`Place`). The world carries out each activity (the
abstract simulator with a timer, the physics world with a skill state machine) and calls
:meth:`Agent.on_done` with its :class:`Outcome`. The world also calls :meth:`Agent.on_message`
for every delivered message and :meth:`Agent.on_tick` at :meth:`Agent.next_wakeup`.

Protocol (times in the world's unit, seconds in the physics world):

1. Each assembly robot travels to its task location and broadcasts its demanding mass per part
   type (:class:`Demand`, net of the deliveries it has already granted) whenever it changes and
   with every :class:`Heartbeat`.
2. An idle delivery robot picks the (assembly robot, type) with the highest advertised demanding
   mass among the types in supply and asks for a slot (:class:`SlotRequest`). The assembly
   robot grants it only if it has a placeable part of that type in its cell not yet promised
   to another delivery (:class:`SlotReply`).
3. With a slot, the delivery robot travels to the cache, fetches a part (a fetch from an empty
   cache fails and cancels the slot, :class:`SlotCancel`), travels to the assembly robot's task
   location and reports :class:`Arrived`.
4. The assembly robot serves arrivals first come, first served when it is idle: it sends
   :class:`HandoffStart`, both run their :class:`Handoff` activity, and the assembly robot then
   places the highest-score part of the delivered type in its cell (:class:`Place`) and
   broadcasts :class:`PartPlaced`.

Failures: a robot that stops dead stops sending heartbeats. After ``failure_timeout`` of silence
the others treat it as dead: the cell of a dead assembly robot is split among the survivors
(:meth:`Partition.without`); the slots of a dead delivery robot are released; a delivery robot
holding a part for a dead assembly robot takes it to another one. Heartbeats carry every part
the sender knows placed (in the order it learnt them, so a receiver merges only the new tail),
so a lost :class:`PartPlaced` is repaired by gossip even if its sender has died since. A peer
heard again after being declared dead is taken back (its cell returns to it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Union

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.scheduling.ordering import OrderingState
from youbotsim.scheduling.partition import Partition, partition

# ============================================================================ messages


@dataclass(frozen=True)
class Heartbeat:
    """Periodic liveness beacon, listing every part the sender knows placed (gossip: a
    PartPlaced lost on its way, even from a robot that has died since, still spreads)."""

    sender: str
    role: str
    placed: tuple[str, ...] = ()
    slot: tuple[str, int] | None = None  #: a delivery robot's current (assembly robot, req)
    placing: str | None = None  #: the part an assembly robot is placing right now


@dataclass(frozen=True)
class SupplyStatus:
    """The cache's periodic summary of n(λ) > 0 for every type (repairs lost SupplyChanges)."""

    sender: str
    available: tuple[tuple[str, bool], ...]


@dataclass(frozen=True)
class Demand:
    """Advertised demanding mass per part type of an assembly robot (net of granted slots)."""

    sender: str
    masses: tuple[tuple[str, float], ...]
    #: per type, how many more parts of the cell become ready once the parts being placed
    #: right now are placed, net of granted slots (``AgentConfig.lookahead``)
    ahead: tuple[tuple[str, int], ...] = ()


@dataclass(frozen=True)
class Placing:
    """An assembly robot started placing ``part`` (``None``: it stopped, placed or not)."""

    sender: str
    part: str | None


@dataclass(frozen=True)
class PartPlaced:
    sender: str
    part: str


@dataclass(frozen=True)
class SupplyChange:
    """n(λ) became 0 (``available=False``) or positive, sent by the cache."""

    sender: str
    part_type: str
    available: bool


@dataclass(frozen=True)
class SlotRequest:
    """A delivery robot asks an assembly robot to take a part of ``part_type``.

    ``holding``: the part is already in the gripper (its type may meanwhile have run out).
    ``ahead``: for a part that becomes ready once the parts being placed are placed
    (``AgentConfig.lookahead``).
    """

    sender: str
    req: int
    part_type: str
    holding: bool
    ahead: bool = False


@dataclass(frozen=True)
class SlotReply:
    sender: str
    req: int
    granted: bool


@dataclass(frozen=True)
class SlotCancel:
    sender: str
    req: int


@dataclass(frozen=True)
class Arrived:
    """The delivery robot is at the assembly robot's task location with the part."""

    sender: str
    req: int


@dataclass(frozen=True)
class HandoffStart:
    sender: str
    req: int


@dataclass(frozen=True)
class HandoffEnd:
    """Sent by the assembly robot when its side of the handoff ended."""

    sender: str
    req: int
    ok: bool


Message = Union[
    SupplyStatus,
    Heartbeat, Demand, Placing, PartPlaced, SupplyChange, SlotRequest, SlotReply, SlotCancel, Arrived, HandoffStart, HandoffEnd
]

# ============================================================================ activities


@dataclass(frozen=True)
class Travel:
    """Drive the base to ``goal`` (x, y) in the build-area frame [m]."""

    id: int
    goal: tuple[float, float]
    purpose: str = ""


@dataclass(frozen=True)
class Fetch:
    """Pick one part of ``part_type`` from the cache (the robot is at the cache)."""

    id: int
    part_type: str


@dataclass(frozen=True)
class Handoff:
    """Hand a part over (``role="give"``, delivery) or take it (``role="take"``, assembly)."""

    id: int
    partner: str
    part_type: str
    role: str


@dataclass(frozen=True)
class Place:
    """Place the part in the gripper at the target pose of ``part`` (approach included)."""

    id: int
    part: str


@dataclass(frozen=True)
class Return:
    """Put the part in the gripper back into the cache (the robot is at the cache)."""

    id: int
    part_type: str


Activity = Union[Travel, Fetch, Handoff, Place, Return]


@dataclass(frozen=True)
class Outcome:
    """Result of an activity as the executor saw it.

    Attributes:
        ok: the activity achieved its goal.
        holding: for Handoff/Fetch/Place, whether the robot still holds a part afterwards
            (None: the default for the outcome, i.e. holding iff a give/place failed).
        detail: free text for logs.
    """

    ok: bool
    holding: bool | None = None
    detail: str = ""


# ============================================================================ commands


@dataclass(frozen=True)
class Send:
    """Send ``msg``: unicast to ``to``, or broadcast if ``to`` is None."""

    to: str | None
    msg: Any


@dataclass(frozen=True)
class Start:
    activity: Activity


Command = Union[Send, Start]

# ============================================================================ config


@dataclass(frozen=True)
class Team:
    """What every robot is told at deployment.

    Attributes:
        assembly: assembly robot names.
        delivery: delivery robot names.
        cache_xy: where delivery robots fetch parts, (x, y) [m].
    """

    assembly: tuple[str, ...]
    delivery: tuple[str, ...]
    cache_xy: tuple[float, float]

    def __post_init__(self) -> None:
        names = list(self.assembly) + list(self.delivery)
        if not self.assembly or not self.delivery:
            raise ConfigError("team", None, "needs at least one assembly and one delivery robot")
        if len(set(names)) != len(names):
            raise ConfigError("team", None, f"robot names are not unique: {names}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.assembly) + tuple(self.delivery)


@dataclass(frozen=True)
class AgentConfig:
    """Scheduler options shared by the team.

    Attributes:
        supply_aware: run Algorithms 2 and 3 (False: the paper's original algorithm).
        priority: f of eq. (2), see :mod:`youbotsim.scheduling.ordering`.
        heartbeat_period: time between heartbeats [world time unit].
        failure_timeout: silence after which a peer is considered dead [world time unit].
        request_timeout: a slot request without reply is given up after this long.
        hold_timeout: an assembly robot holding a part for which its cell has no target any
            more (another robot placed it) returns the part to the cache after this long.
        lookahead: a delivery robot that sees no positive demanding mass may fetch a part for
            a target that becomes ready once the parts being placed right now are placed
            (the paper's delivery robots fetch first and then listen for the demanding mass,
            Section VI-D); the assembly robot takes it when the target is ready. False: a
            delivery robot fetches only for a target that is placeable now.
    """

    supply_aware: bool = True
    priority: str = "direct"
    heartbeat_period: float = 1.0
    failure_timeout: float = 10.0
    request_timeout: float = 2.0
    hold_timeout: float = 10.0
    lookahead: bool = False

    def __post_init__(self) -> None:
        for k in ("heartbeat_period", "failure_timeout", "request_timeout", "hold_timeout"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError("AgentConfig", k, f"must be a positive finite number, got {v}")
        if self.failure_timeout <= self.heartbeat_period:
            raise ConfigError("AgentConfig", "failure_timeout", "must exceed heartbeat_period")


# ============================================================================ agents


class Agent:
    """Common part of both roles: scheduler state, heartbeats and failure detection."""

    role = "agent"

    def __init__(self, name: str, blueprint: Blueprint, team: Team, config: AgentConfig | None = None) -> None:
        if name not in team.names:
            raise ConfigError("agent", name, "is not in the team")
        self.name = name
        self.team = team
        self.config = config or AgentConfig()
        self.blueprint = blueprint
        self.base_partition: Partition = partition(blueprint, team.assembly)
        self.partition: Partition = self.base_partition
        self.state = OrderingState(
            blueprint,
            supply_aware=self.config.supply_aware,
            priority=self.config.priority,
            cell_of=self.partition.cell_of(),
        )
        self.dead: set[str] = set()
        self._last_seen: dict[str, float] = {}
        self._merged: dict[str, int] = {}  # per peer: length of its ``known`` list merged
        self.known: list[str] = []  # every part this robot knows placed, in the order it learnt it
        self._next_beat = 0.0
        self._next_id = 0
        self.activity: Activity | None = None
        self.started = False
        #: robot -> the part it is placing right now (from Placing messages and heartbeats)
        self.in_placement: dict[str, str] = {}

    # ------------------------------------------------------------ helpers
    def _new_id(self) -> int:
        self._next_id += 1
        return self._next_id

    def _start(self, act: Activity) -> Start:
        self.activity = act
        return Start(act)

    @property
    def busy(self) -> bool:
        """An activity is running."""
        return self.activity is not None

    def alive_assembly(self) -> list[str]:
        return [a for a in self.team.assembly if a not in self.dead]

    def next_wakeup(self) -> float:
        """The time at which :meth:`on_tick` must next be called."""
        return self._next_beat

    def _heartbeat(self) -> Heartbeat:
        return Heartbeat(self.name, self.role, tuple(self.known))

    # ------------------------------------------------------------ entry points
    def start(self, now: float) -> list[Command]:
        """Called once at deployment."""
        self.started = True
        for peer in self.team.names:
            if peer != self.name:
                self._last_seen[peer] = now
        self._next_beat = now
        return self.on_tick(now)

    def on_tick(self, now: float) -> list[Command]:
        """Heartbeat and failure detection; subclasses add their timeouts."""
        out: list[Command] = []
        if now >= self._next_beat:
            out.append(Send(None, self._heartbeat()))
            self._next_beat = now + self.config.heartbeat_period
        newly = [p for p, t in self._last_seen.items() if p not in self.dead and now - t > self.config.failure_timeout]
        if newly:
            out.extend(self._on_peers_dead(sorted(newly), now))
        return out

    def on_message(self, msg: Message, now: float) -> list[Command]:
        sender = getattr(msg, "sender", None)
        revived: list[Command] = []
        if sender in self._last_seen:
            self._last_seen[sender] = now
            if sender in self.dead:
                revived = self._on_peer_back(sender, now)
        if revived:
            return revived + self._dispatch(msg, now)
        return self._dispatch(msg, now)

    def _set_placing(self, robot: str, part: str | None) -> bool:
        """Note what ``robot`` is placing; whether that changed anything."""
        if part is not None and self.state.is_placed(part):
            part = None
        if self.in_placement.get(robot) == part:
            return False
        if part is None:
            self.in_placement.pop(robot, None)
        else:
            self.in_placement[robot] = part
        return True

    def _dispatch(self, msg: Message, now: float) -> list[Command]:
        if isinstance(msg, Heartbeat):
            changed = msg.role == "assembly" and self._set_placing(msg.sender, msg.placing)
            # ``placed`` only grows (append-only per robot): merge the new tail.
            k = self._merged.get(msg.sender, 0)
            if len(msg.placed) <= k:
                return self._after_state_change(now) if changed else []
            self._merged[msg.sender] = len(msg.placed)
            return self._merge_placed(msg.placed[k:], now)
        if isinstance(msg, Placing):
            return self._after_state_change(now) if self._set_placing(msg.sender, msg.part) else []
        if isinstance(msg, PartPlaced):
            if self.in_placement.get(msg.sender) == msg.part:
                self.in_placement.pop(msg.sender, None)
            return self._merge_placed((msg.part,), now)
        if isinstance(msg, SupplyChange):
            if self.state.available(msg.part_type) == msg.available:
                return []
            self.state.set_available(msg.part_type, msg.available)
            return self._after_state_change(now)
        if isinstance(msg, SupplyStatus):
            changed = [(t, a) for t, a in msg.available if self.state.available(t) != a]
            for t, a in changed:
                self.state.set_available(t, a)
            return self._after_state_change(now) if changed else []
        return self._handle(msg, now)

    def on_done(self, activity_id: int, outcome: Outcome, now: float) -> list[Command]:
        act = self.activity
        if act is None or act.id != activity_id:
            return []  # a stale report
        self.activity = None
        return self._done(act, outcome, now)

    # ------------------------------------------------------------ hooks
    def _handle(self, msg: Message, now: float) -> list[Command]:
        return []

    def _done(self, act: Activity, outcome: Outcome, now: float) -> list[Command]:
        return []

    def _after_state_change(self, now: float) -> list[Command]:
        return []

    def _merge_placed(self, parts: Iterable[str], now: float) -> list[Command]:
        changed = False
        for p in parts:
            if not self.state.is_placed(p):
                self.state.place(p)
                self.known.append(p)
                changed = True
        if changed:
            for r in [r for r, q in self.in_placement.items() if self.state.is_placed(q)]:
                del self.in_placement[r]
        return self._after_state_change(now) if changed else []

    def _on_peers_dead(self, peers: list[str], now: float) -> list[Command]:
        self.dead.update(peers)
        for p in peers:
            self.in_placement.pop(p, None)
        if any(p in self.team.assembly for p in peers):
            self._repartition()
        return self._after_state_change(now)

    def _on_peer_back(self, peer: str, now: float) -> list[Command]:
        """A peer thought dead is heard again (its heartbeats were only lost): take it back."""
        self.dead.discard(peer)
        if peer in self.team.assembly:
            self._repartition()
        return self._after_state_change(now)

    def _repartition(self) -> None:
        dead_asm = sorted(p for p in self.dead if p in self.team.assembly)
        self.partition = self.base_partition.without(dead_asm) if dead_asm else self.base_partition
        self.state.set_cells(self.partition.cell_of())


class AssemblyAgent(Agent):
    """An assembly robot: grants delivery slots, takes parts and places them in its cell."""

    role = "assembly"

    def __init__(self, name: str, blueprint: Blueprint, team: Team, config: AgentConfig | None = None) -> None:
        super().__init__(name, blueprint, team, config)
        if name not in team.assembly:
            raise ConfigError("agent", name, "is not an assembly robot")
        self.at_location = False
        self.slots: dict[tuple[str, int], tuple[str, bool]] = {}  # (delivery, req) -> (type, holding)
        self.queue: list[tuple[str, int]] = []  # arrived deliveries, FIFO
        self.partner: tuple[str, int] | None = None  # handoff in progress
        self.held_type: str | None = None
        self.placing: str | None = None
        self.placed_by_me: list[str] = []
        self._last_demand: tuple[tuple[tuple[str, float], ...], tuple[tuple[str, int], ...]] | None = None
        self._finished: dict[str, tuple[int, bool]] = {}  # delivery -> last (req, ok) handed off
        self._hold_since: float | None = None  # holding a part without a target since
        self.ahead_slots: set[tuple[str, int]] = set()  # granted for parts not ready yet

    # ------------------------------------------------------------ public views
    def task_location(self) -> tuple[float, float] | None:
        return self.partition.task_locations.get(self.name)

    def demanding_mass(self) -> float:
        """Raw demanding mass of this robot's cell, all types (eq. (2), for logging)."""
        return self.state.cell_demanding_mass(self.name)

    def available_work(self) -> float:
        """Σ τ of the placeable parts of this robot's cell (for logging)."""
        return self.state.available_work(self.name)

    def advertised(self) -> dict[str, float]:
        """Demanding mass per type, net of the parts already promised to granted slots."""
        out: dict[str, float] = {}
        for t in self.blueprint.part_types:
            k = self._reserved(t)
            if k == 0:
                out[t] = self.state.demanding_mass(self.name, t)
                continue
            parts = self.state.placeable_in(self.name, t)
            out[t] = math.fsum(self.state.score(p) for p in parts[k:])
        return out

    # ------------------------------------------------------------ internals

    def _reserved(self, part_type: str) -> int:
        k = sum(1 for t, _ in self.slots.values() if t == part_type)
        if self.held_type == part_type:
            k += 1
        return k

    def _free_slots(self, part_type: str, holding: bool, ahead: bool = False) -> int:
        if holding:
            n = len(self.state.ready_in(self.name, part_type))
        else:
            n = len(self.state.placeable_in(self.name, part_type)) if self.state.available(part_type) else 0
        if ahead:
            n += len(self._next_up(part_type))
        return n - self._reserved(part_type)

    def _next_up(self, part_type: str) -> list[str]:
        """Parts of the cell that become ready once the parts being placed are placed."""
        if not self.config.lookahead or self.placing is None:
            return []
        return self.state.next_up(self.name, part_type, {self.placing})

    def advertised_ahead(self) -> dict[str, int]:
        """Per type, slots this robot would grant for parts not ready yet (lookahead)."""
        out: dict[str, int] = {}
        for t in self.blueprint.part_types:
            n = len(self._next_up(t))
            if n:
                k = min(n, self._free_slots(t, False, ahead=True))
                if k > 0:
                    out[t] = k
        return out

    def _demand_msgs(self, force: bool = False) -> list[Command]:
        adv = tuple(sorted(self.advertised().items()))
        ahead = tuple(sorted(self.advertised_ahead().items()))
        if (adv, ahead) == self._last_demand and not force:
            return []
        self._last_demand = (adv, ahead)
        return [Send(None, Demand(self.name, adv, ahead))]

    def _heartbeat(self) -> Heartbeat:
        return Heartbeat(self.name, self.role, tuple(self.known), placing=self.placing)

    def start(self, now: float) -> list[Command]:
        out = super().start(now)
        loc = self.task_location()
        if loc is None:
            self.at_location = True
        else:
            out.append(self._start(Travel(self._new_id(), loc, "task_location")))
        out.extend(self._demand_msgs(force=True))
        return out

    def on_tick(self, now: float) -> list[Command]:
        beat = now >= self._next_beat
        out = super().on_tick(now)
        if beat:
            out.extend(self._demand_msgs(force=True))
        if (
            self._hold_since is not None
            and self.activity is None
            and now - self._hold_since >= self.config.hold_timeout
        ):
            # Nothing in the cell needs the part any more: take it back to the cache.
            self._hold_since = None
            self.at_location = False
            out.append(self._start(Travel(self._new_id(), self.team.cache_xy, "return")))
        return out

    def _after_state_change(self, now: float) -> list[Command]:
        out: list[Command] = []
        if self.held_type is not None and self.placing is None and self.activity is None:
            out.extend(self._place_next(now))
        out.extend(self._demand_msgs())
        out.extend(self._serve())
        return out

    def _on_peers_dead(self, peers: list[str], now: float) -> list[Command]:
        for key in [k for k in self.slots if k[0] in peers]:
            del self.slots[key]
            self.ahead_slots.discard(key)
        self.queue = [k for k in self.queue if k[0] not in peers]
        return super()._on_peers_dead(peers, now)

    def on_message(self, msg: Message, now: float) -> list[Command]:
        if isinstance(msg, Heartbeat) and msg.role == "delivery":
            # A delivery robot names its current slot: any other slot of it was cancelled
            # (the SlotCancel may have been lost).
            stale = [k for k in self.slots if k[0] == msg.sender and (self.name, k[1]) != msg.slot and k != self.partner]
            for k in stale:
                del self.slots[k]
                if k in self.queue:
                    self.queue.remove(k)
            out = super().on_message(msg, now)
            return out + (self._demand_msgs() if stale else [])
        return super().on_message(msg, now)

    def _handle(self, msg: Message, now: float) -> list[Command]:
        if isinstance(msg, SlotRequest):
            key = (msg.sender, msg.req)
            ahead = msg.ahead and not msg.holding
            ok = self._free_slots(msg.part_type, msg.holding, ahead=ahead) > 0
            if ok:
                self.slots[key] = (msg.part_type, msg.holding)
                if ahead:
                    self.ahead_slots.add(key)
            out: list[Command] = [Send(msg.sender, SlotReply(self.name, msg.req, ok))]
            out.extend(self._demand_msgs())
            return out
        if isinstance(msg, SlotCancel):
            key = (msg.sender, msg.req)
            self.slots.pop(key, None)
            self.ahead_slots.discard(key)
            if key in self.queue:
                self.queue.remove(key)
            return self._demand_msgs()
        if isinstance(msg, Arrived):
            key = (msg.sender, msg.req)
            if key == self.partner:  # our HandoffStart was lost: say it again
                return [Send(msg.sender, HandoffStart(self.name, msg.req))]
            done = self._finished.get(msg.sender)
            if done is not None and done[0] == msg.req:  # our HandoffEnd was lost
                return [Send(msg.sender, HandoffEnd(self.name, msg.req, done[1]))]
            if key not in self.slots:
                return [Send(msg.sender, SlotReply(self.name, msg.req, False))]
            if key not in self.queue:
                self.queue.append(key)
            return self._serve()
        return []

    def _serve(self) -> list[Command]:
        """Start the next handoff if idle at the task location."""
        if self.activity is not None or not self.at_location or self.held_type is not None or not self.queue:
            return []
        # first come, first served; a part fetched ahead waits until its target is ready
        key = next((k for k in self.queue
                    if k not in self.ahead_slots or self.state.ready_in(self.name, self.slots[k][0])), None)
        if key is None:
            return []
        self.queue.remove(key)
        self.ahead_slots.discard(key)
        part_type, _ = self.slots[key]
        self.partner = key
        return [
            Send(key[0], HandoffStart(self.name, key[1])),
            self._start(Handoff(self._new_id(), key[0], part_type, "take")),
        ]

    def _place_next(self, now: float) -> list[Command]:
        t = self.held_type
        assert t is not None
        target = self.state.best_in(self.name, t)
        if target is None:
            ready = self.state.ready_in(self.name, t)
            target = ready[0] if ready else None
        if target is None:
            # Hold the part until a target becomes ready (e.g. after a reassignment); give it
            # back to the cache after hold_timeout (see on_tick).
            if self._hold_since is None:
                self._hold_since = now
            return []
        self._hold_since = None
        self.placing = target
        return [Send(None, Placing(self.name, target)), self._start(Place(self._new_id(), target))]

    def _done(self, act: Activity, outcome: Outcome, now: float) -> list[Command]:
        out: list[Command] = []
        if isinstance(act, Travel) and act.purpose == "return":
            assert self.held_type is not None
            return [self._start(Return(self._new_id(), self.held_type))]
        if isinstance(act, Return):
            if outcome.ok or outcome.holding is False:
                self.held_type = None
            else:
                self._hold_since = now  # still holding it: try again after hold_timeout
            loc = self.task_location() or self.team.cache_xy
            return [self._start(Travel(self._new_id(), loc, "task_location"))] + self._demand_msgs()
        if isinstance(act, Travel):
            self.at_location = True
        elif isinstance(act, Handoff):
            key = self.partner
            self.partner = None
            if key is not None:
                part_type, _ = self.slots.pop(key, (act.part_type, False))
                self._finished[key[0]] = (key[1], outcome.ok)
                out.append(Send(key[0], HandoffEnd(self.name, key[1], outcome.ok)))
            if outcome.ok:
                self.held_type = act.part_type
                out.extend(self._place_next(now))
        elif isinstance(act, Place):
            part = act.part
            self.placing = None
            out.append(Send(None, Placing(self.name, None)))
            holding = outcome.holding if outcome.holding is not None else False
            if outcome.ok:
                self.held_type = None
                self.placed_by_me.append(part)
                if not self.state.is_placed(part):
                    self.state.place(part)
                    self.known.append(part)
                out.append(Send(None, PartPlaced(self.name, part)))
            elif not holding:
                self.held_type = None  # the part was lost
            else:
                if outcome.detail == "occupied" and not self.state.is_placed(part):
                    # The robot saw the part already in place (another robot placed it).
                    self.state.place(part)
                    self.known.append(part)
                out.extend(self._place_next(now))
        out.extend(self._after_state_change(now))
        return out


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
        self.phase = "idle"  # idle | requesting | to_cache | to_robot | waiting | handoff
        self.holding: str | None = None
        self.target: str | None = None
        self.req = 0
        self.req_type: str | None = None
        self._req_deadline = math.inf
        self.deliveries = 0

    def next_wakeup(self) -> float:
        return min(self._next_beat, self._req_deadline)

    def _heartbeat(self) -> Heartbeat:
        slot = (self.target, self.req) if self.target is not None and self.phase != "idle" else None
        return Heartbeat(self.name, self.role, tuple(self.known), slot)

    def start(self, now: float) -> list[Command]:
        out = super().start(now)
        out.extend(self._decide(now))
        return out

    def on_tick(self, now: float) -> list[Command]:
        out = super().on_tick(now)
        if self.phase == "requesting" and now >= self._req_deadline:
            if self.target is not None and self.req_type is not None:
                self.denied.add((self.target, self.req_type))
                out.append(Send(self.target, SlotCancel(self.name, self.req)))
            self.phase = "idle"
            self._req_deadline = math.inf
            out.extend(self._decide(now))
        elif self.phase == "waiting" and now >= self._req_deadline and self.target is not None:
            # No HandoffStart yet: repeat Arrived (harmless if it was not lost).
            self._req_deadline = now + self.config.request_timeout
            out.append(Send(self.target, Arrived(self.name, self.req)))
        return out

    def _after_state_change(self, now: float) -> list[Command]:
        self.denied.clear()
        return self._decide(now) if self.phase == "idle" else []

    def _on_peers_dead(self, peers: list[str], now: float) -> list[Command]:
        for p in peers:
            self.demand.pop(p, None)
            self.ahead.pop(p, None)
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

    def _decide(self, now: float) -> list[Command]:
        if self.phase != "idle" or self.activity is not None:
            return []
        pick = self._choose()
        if pick is None:
            return []
        a, t, ahead = pick
        self.req += 1
        self.target, self.req_type = a, t
        self.phase = "requesting"
        self._req_deadline = now + self.config.request_timeout
        return [Send(a, SlotRequest(self.name, self.req, t, self.holding is not None, ahead))]

    def _to_target(self) -> list[Command]:
        assert self.target is not None
        loc = self.partition.task_locations.get(self.target) or self.team.cache_xy
        self.phase = "to_robot"
        return [self._start(Travel(self._new_id(), loc, "assembly"))]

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
                    return [self._start(Travel(self._new_id(), self.team.cache_xy, "cache"))]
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
        if isinstance(msg, HandoffEnd) and msg.sender == self.target and msg.req == self.req:
            if self.phase == "waiting" and msg.ok:
                # We never saw HandoffStart but the assembly robot has the part.
                self._req_deadline = math.inf
                self.holding = None
                self.deliveries += 1
                self.phase = "idle"
                return self._decide(now)
            return []
        if isinstance(msg, HandoffStart) and msg.sender == self.target and msg.req == self.req:
            if self.phase == "waiting" and self.holding is not None:
                self._req_deadline = math.inf
                self.phase = "handoff"
                return [self._start(Handoff(self._new_id(), msg.sender, self.holding, "give"))]
        return []

    def _done(self, act: Activity, outcome: Outcome, now: float) -> list[Command]:
        if isinstance(act, Travel) and act.purpose == "cache":
            t = self.req_type
            if t is None or not self.state.available(t) or self.target in self.dead:
                self.phase = "idle"
                out: list[Command] = []
                if self.target is not None and self.target not in self.dead:
                    out.append(Send(self.target, SlotCancel(self.name, self.req)))
                return out + self._decide(now)
            return [self._start(Fetch(self._new_id(), t))]
        if isinstance(act, Fetch):
            if outcome.ok:
                self.holding = act.part_type
                if self.target in self.dead:
                    self.phase = "idle"
                    return self._decide(now)
                return self._to_target()
            self.phase = "idle"
            out = [Send(self.target, SlotCancel(self.name, self.req))] if self.target not in self.dead else []
            return out + self._decide(now)
        if isinstance(act, Travel) and act.purpose == "assembly":
            if self.target in self.dead or (self.target, self.req_type) in self.denied:
                self.phase = "idle"
                return self._decide(now)
            self.phase = "waiting"
            self._req_deadline = now + self.config.request_timeout
            return [Send(self.target, Arrived(self.name, self.req))]
        if isinstance(act, Handoff):
            holding = outcome.holding if outcome.holding is not None else not outcome.ok
            if outcome.ok or not holding:
                if outcome.ok:
                    self.deliveries += 1
                self.holding = None
            self.phase = "idle"
            return self._decide(now)
        return []


def make_agents(blueprint: Blueprint, team: Team, config: AgentConfig | None = None) -> dict[str, Agent]:
    """One agent per robot of ``team``, assembly robots first."""
    agents: dict[str, Agent] = {}
    for a in team.assembly:
        agents[a] = AssemblyAgent(a, blueprint, team, config)
    for d in team.delivery:
        agents[d] = DeliveryAgent(d, blueprint, team, config)
    return agents


__all__ = [
    "Activity",
    "Agent",
    "AgentConfig",
    "Arrived",
    "AssemblyAgent",
    "Command",
    "Demand",
    "DeliveryAgent",
    "Fetch",
    "Handoff",
    "HandoffEnd",
    "HandoffStart",
    "Heartbeat",
    "Message",
    "Outcome",
    "PartPlaced",
    "Place",
    "Placing",
    "Return",
    "Send",
    "SlotCancel",
    "SlotReply",
    "SlotRequest",
    "Start",
    "SupplyChange",
    "SupplyStatus",
    "Team",
    "Travel",
    "make_agents",
]
