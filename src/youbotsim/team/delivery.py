"""The delivery robot's agent: fetches parts from the cache for the neediest assembly robot."""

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
    HandoffEnd,
    HandoffStart,
    Heartbeat,
    Message,
    Outcome,
    Send,
    SlotCancel,
    SlotReply,
    SlotRequest,
    Travel,
)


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


__all__ = ["DeliveryAgent"]
