"""The assembly robot's agent: grants delivery slots, takes parts and places them in its cell."""

from __future__ import annotations

import math

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.team.agent import Agent, AgentConfig, Team
from youbotsim.team.protocol import (
    Abort,
    Activity,
    Arrived,
    Command,
    Demand,
    Handoff,
    HandoffAbort,
    HandoffEnd,
    HandoffStart,
    Heartbeat,
    Message,
    Outcome,
    PartPlaced,
    Place,
    Result,
    Return,
    Send,
    SlotCancel,
    SlotReply,
    SlotRequest,
    Travel,
)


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
        self.labels: dict[tuple[str, int], str] = {}  # (delivery, req) -> its part's label
        self._aborting: int | None = None  # the activity an Abort was sent for
        #: part -> how many parts this robot knew placed when its placement was given up
        #: (every candidate failed): not tried, nor asked for, until the structure changes
        self.given_up: dict[str, int] = {}

    # ------------------------------------------------------------ public views
    def task_location(self) -> tuple[float, float] | None:
        """Where this robot stands to build its cell, (x, y) [m] (None: no cell)."""
        return self.partition.task_locations.get(self.name)

    def demanding_mass(self) -> float:
        """Raw demanding mass of this robot's cell, all types (eq. (2), for logging)."""
        return self.state.cell_demanding_mass(self.name)

    def available_work(self) -> float:
        """Σ τ of the placeable parts of this robot's cell (for logging)."""
        return self.state.available_work(self.name)

    def advertised(self) -> dict[str, float]:
        """Demanding mass per type, net of the parts already promised to granted slots and of
        the parts given up (:attr:`given_up`)."""
        out: dict[str, float] = {}
        stuck = self._stuck()
        for t in self.blueprint.part_types:
            k = self._reserved(t)
            if k == 0 and not stuck:
                out[t] = self.state.demanding_mass(self.name, t)
                continue
            parts = [p for p in self.state.placeable_in(self.name, t) if p not in stuck]
            out[t] = math.fsum(self.state.score(p) for p in parts[k:])
        return out

    def _stuck(self) -> set[str]:
        """The parts given up while the structure is as it was then (:attr:`given_up`)."""
        n = len(self.known)
        return {p for p, k in self.given_up.items() if k == n and not self.state.is_placed(p)}

    # ------------------------------------------------------------ internals

    def _reserved(self, part_type: str) -> int:
        k = sum(1 for t, _ in self.slots.values() if t == part_type)
        if self.held_type == part_type:
            k += 1
        return k

    def _free_slots(self, part_type: str, holding: bool, ahead: bool = False) -> int:
        stuck = self._stuck()
        if holding:
            n = len([p for p in self.state.ready_in(self.name, part_type) if p not in stuck])
        else:
            n = len([p for p in self.state.placeable_in(self.name, part_type) if p not in stuck]) \
                if self.state.available(part_type) else 0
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
            out.append(self._start(Travel(self._new_id(), self.team.cache_xy, "return", part_type=self.held_type)))
        return out

    def _after_state_change(self, now: float) -> list[Command]:
        out: list[Command] = []
        act = self.activity
        if isinstance(act, Place) and self.state.is_placed(act.part) and self._aborting != act.id:
            # another robot reports the target placed: this placement would find it taken
            self._aborting = act.id
            out.append(Abort(act.id, Result.OCCUPIED))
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
        if isinstance(msg, HandoffAbort):
            act = self.activity
            if (msg.sender, msg.req) == self.partner and isinstance(act, Handoff):
                return [Abort(act.id, Result.PARTNER_LOST)]
            done = self._finished.get(msg.sender)
            if msg.repeat and done is not None and done[0] == msg.req:  # our HandoffEnd was lost
                return [Send(msg.sender, HandoffEnd(self.name, msg.req, done[1]))]
            return []
        if isinstance(msg, Arrived):
            key = (msg.sender, msg.req)
            if key == self.partner:  # our HandoffStart was lost: say it again
                return [Send(msg.sender, HandoffStart(self.name, msg.req))]
            done = self._finished.get(msg.sender)
            if done is not None and done[0] == msg.req:  # our HandoffEnd was lost
                return [Send(msg.sender, HandoffEnd(self.name, msg.req, done[1]))]
            if key not in self.slots:
                return [Send(msg.sender, SlotReply(self.name, msg.req, False))]
            if msg.part:  # (a repeated Arrived names it too: the first may have been lost)
                self.labels[key] = msg.part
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
        label = self.labels.pop(key, "")
        return [
            Send(key[0], HandoffStart(self.name, key[1])),
            self._start(Handoff(self._new_id(), key[0], part_type, "take", key[1], label)),
        ]

    def _place_next(self, now: float) -> list[Command]:
        t = self.held_type
        assert t is not None
        stuck = self._stuck()
        target = self.state.best_in(self.name, t, exclude=stuck)
        if target is None:
            ready = [p for p in self.state.ready_in(self.name, t) if p not in stuck]
            target = ready[0] if ready else None
        if target is None:
            # Hold the part until a target becomes ready (e.g. after a reassignment); give it
            # back to the cache after hold_timeout (see on_tick).
            if self._hold_since is None:
                self._hold_since = now
            return []
        self._hold_since = None
        self.placing = target
        return [self._start(Place(self._new_id(), target))]

    def _done(self, act: Activity, outcome: Outcome, now: float) -> list[Command]:
        out: list[Command] = []
        if isinstance(act, Travel) and act.purpose == "return" and self.held_type is not None:
            return [self._start(Return(self._new_id(), self.held_type))]
        if isinstance(act, Travel) and act.purpose == "return":  # nothing to put back any more
            loc = self.task_location() or self.team.cache_xy
            return [self._start(Travel(self._new_id(), loc, "task_location"))]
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
                if outcome.result is Result.OCCUPIED and not self.state.is_placed(part):
                    # The robot saw the part already in place (another robot placed it).
                    self.state.place(part)
                    self.known.append(part)
                elif outcome.result is not Result.OCCUPIED:
                    # every candidate failed: not again until the structure changes (a retry
                    # now would meet the very same goals)
                    self.given_up[part] = len(self.known)
                out.extend(self._place_next(now))
        out.extend(self._after_state_change(now))
        return out


__all__ = ["AssemblyAgent"]
