"""What every robot is told (:class:`Team`, :class:`AgentConfig`) and the base :class:`Agent`.

An agent is one robot's decision maker (Algorithm 1, Section II; Bolger et al. [5]). It owns its
scheduler state (an :class:`~youbotsim.scheduling.ordering.OrderingState` and a
:class:`~youbotsim.scheduling.partition.Partition`) and shares no mutable state with any other
agent: it learns about the world only from messages (:mod:`youbotsim.team.protocol`) and from
the outcomes of its own activities.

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
from typing import Iterable

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.scheduling.ordering import OrderingState
from youbotsim.scheduling.partition import Partition, partition
from youbotsim.team.protocol import (
    Abort,
    Activity,
    Command,
    Handoff,
    Heartbeat,
    Message,
    Outcome,
    PartPlaced,
    Result,
    Send,
    Start,
    SupplyChange,
    SupplyStatus,
)

#: the delivery protocols (:attr:`AgentConfig.delivery`)
DELIVERY_MODES = ("on_demand", "fetch_first")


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
        """Every robot, assembly robots first."""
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
            a target that becomes ready once the parts being placed right now are placed;
            the assembly robot takes it when the target is ready. False: a delivery robot
            fetches only for a target that is placeable now.
        delivery: ``on_demand``: a delivery robot asks the neediest assembly robot for a
            slot first and fetches for it; ``fetch_first``: the paper's protocol (Section
            VI-E): it fetches a part of a type some cell still needs, then listens and asks
            the assembly robot with the highest demanding mass for that type. Either way a
            delivery robot holding a part no cell can take for ``hold_timeout`` puts it back
            into the cache.
        cache_one_at_a_time: the cache hands a slot to one robot at a time (held from the
            reservation to the end of the pick), as one source location would: the others
            wait (``wait_cache``) for their turn. Off by default; a side run of issue #12
            point 4 (the paper's robots "relied on consistent part source location").
    """

    supply_aware: bool = True
    priority: str = "direct"
    heartbeat_period: float = 1.0
    failure_timeout: float = 10.0
    request_timeout: float = 2.0
    hold_timeout: float = 10.0
    lookahead: bool = False
    delivery: str = "on_demand"
    cache_one_at_a_time: bool = False

    def __post_init__(self) -> None:
        from youbotsim.scheduling.ordering import resolve_priority

        try:
            resolve_priority(self.priority)
        except ConfigError as exc:
            raise ConfigError("AgentConfig", "priority", f"{self.priority!r}: {exc.message}") from None
        if self.delivery not in DELIVERY_MODES:
            raise ConfigError("AgentConfig", "delivery", f"must be one of {', '.join(DELIVERY_MODES)}, got {self.delivery!r}")
        for k in ("heartbeat_period", "failure_timeout", "request_timeout", "hold_timeout"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError("AgentConfig", k, f"must be a positive finite number, got {v}")
        if self.failure_timeout <= self.heartbeat_period:
            raise ConfigError("AgentConfig", "failure_timeout", "must exceed heartbeat_period")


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

    # ------------------------------------------------------------ helpers
    def _new_id(self) -> int:
        self._next_id += 1
        return self._next_id

    def _start(self, act: Activity) -> Start:
        self.activity = act
        return Start(act)

    def alive_assembly(self) -> list[str]:
        """The assembly robots not (yet) declared dead."""
        return [a for a in self.team.assembly if a not in self.dead]

    def next_wakeup(self) -> float:
        """The time at which :meth:`on_tick` must next be called."""
        return self._next_beat

    def _heartbeat(self) -> Heartbeat:
        return Heartbeat(self.name, self.role, tuple(self.known))

    # ------------------------------------------------------------ entry points
    def start(self, now: float) -> list[Command]:
        """Called once at deployment."""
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
        """A delivered message; ``now`` [world time unit]. Hearing a peer keeps it alive."""
        sender = getattr(msg, "sender", None)
        revived: list[Command] = []
        if sender in self._last_seen:
            self._last_seen[sender] = now
            if sender in self.dead:
                revived = self._on_peer_back(sender, now)
        if revived:
            return revived + self._dispatch(msg, now)
        return self._dispatch(msg, now)

    def _dispatch(self, msg: Message, now: float) -> list[Command]:
        if isinstance(msg, Heartbeat):
            # ``placed`` only grows (append-only per robot): merge the new tail.
            k = self._merged.get(msg.sender, 0)
            if len(msg.placed) <= k:
                return []
            self._merged[msg.sender] = len(msg.placed)
            return self._merge_placed(msg.placed[k:], now)
        if isinstance(msg, PartPlaced):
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
        """The executor's report that activity ``activity_id`` ended with ``outcome``."""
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
        return self._after_state_change(now) if changed else []

    def _on_peers_dead(self, peers: list[str], now: float) -> list[Command]:
        self.dead.update(peers)
        out: list[Command] = []
        act = self.activity
        if isinstance(act, Handoff) and act.partner in peers:
            # the partner fell silent: stop waiting for it (the executor keeps a part that
            # already changed hands)
            out.append(Abort(act.id, Result.PARTNER_LOST))
        if any(p in self.team.assembly for p in peers):
            self._repartition()
        return out + self._after_state_change(now)

    def _on_peer_back(self, peer: str, now: float) -> list[Command]:
        """A peer thought dead is heard again (its heartbeats were only lost): take it back."""
        self.dead.discard(peer)
        if peer in self.team.assembly:
            self._repartition()
        return self._after_state_change(now)

    def _repartition(self) -> None:
        dead_asm = sorted(p for p in self.dead if p in self.team.assembly)
        if len(dead_asm) == len(self.team.assembly):
            # every assembly robot fell silent (dead, or its heartbeats lost): nobody to take
            # the cells over; they stay as they were, and one heard again takes its cell back
            # (_on_peer_back). The executor ends a trial whose assembly robots all failed.
            return
        self.partition = self.base_partition.without(dead_asm) if dead_asm else self.base_partition
        self.state.set_cells(self.partition.cell_of())


__all__ = ["Agent", "AgentConfig", "Team"]
