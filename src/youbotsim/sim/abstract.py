"""A discrete-event simulator of the team without physics (the paper's Section IV simulator).

It runs the unchanged agents of :mod:`youbotsim.team.agents`: activities are timers (travel from
distance and speed, fetch, return and handoff from fixed durations, placement from the part's τ
and the approach distance), messages go through a :class:`~youbotsim.physics.network.Network`.
The cache is an endpoint on the network (:class:`~youbotsim.team.cache.CacheEndpoint`, the
physics executor's without slots): a fetch asks it for a part and waits for its answer, a
part put back reaches it as a message and counts again; it announces every change of
n(λ) > 0 and repeats the whole status once per heartbeat period. The world keeps the ground truth the agents never see: robot positions, the cache counts, the
placed parts. Every activity and every :class:`~youbotsim.team.protocol.Abort` of the protocol
is carried out here as in the physics executor (``tests/test_protocol_contract.py``). The
outcomes are what the abstract robot senses: a placement ends ``OCCUPIED`` when the robot finds
the pose taken on arrival (its camera-less physics twin learns it from a :class:`PartPlaced`
message, through an ``Abort`` of its agent), ``UNSUPPORTED`` when a predecessor is missing
(a violation: recorded, never placed).
It checks every placement against the blueprint's full G_p and G_r and records a violation
instead of placing the part if any predecessor is missing.

Time is in the blueprint's unit of τ (abstract time steps for the airplane, seconds for the
youBot blueprints). Randomness: one ``numpy.random.Generator`` from the seed, used for the
random deployment of the robots, the duration jitter and the network. One seed, one result.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from youbotsim.team.agents import (
    Abort,
    Activity,
    Agent,
    AgentConfig,
    AssemblyAgent,
    Fetch,
    Handoff,
    Outcome,
    Place,
    Result,
    Return,
    Send,
    Start,
    Team,
    Travel,
    make_agents,
)
from youbotsim.blueprint import Blueprint
from youbotsim.team.cache import CacheClient, CacheEndpoint
from youbotsim.team.protocol import CACHE, CACHE_MESSAGES, CacheReply, CacheReturned, CacheTake
from youbotsim.errors import ConfigError
from youbotsim.physics.network import LatencyModel, LossModel, Network, UniformLatency
from youbotsim.scheduling.supply import SupplyEvent, SupplyTrigger

@dataclass(frozen=True)
class Timing:
    """Durations of the abstract world (unit: the blueprint's unit of τ).

    Attributes:
        speed: base speed of every robot [m / time unit].
        fetch: picking a part at the cache.
        handoff: one robot-to-robot handoff.
        tau_scale: placement duration = tau_scale · τ_part + approach travel.
        jitter: σ of the multiplicative log-normal noise on every duration (0: none).
    """

    speed: float = 1.0
    fetch: float = 0.5
    handoff: float = 0.5
    tau_scale: float = 1.0
    jitter: float = 0.1

    def __post_init__(self) -> None:
        for k in ("speed", "tau_scale"):
            if not getattr(self, k) > 0:
                raise ConfigError("Timing", k, f"must be > 0, got {getattr(self, k)}")
        for k in ("fetch", "handoff", "jitter"):
            if not getattr(self, k) >= 0:
                raise ConfigError("Timing", k, f"must be >= 0, got {getattr(self, k)}")


@dataclass
class SimResult:
    """Outcome of one run.

    Attributes:
        completed: every part was placed.
        completion_time: time of the last placement (or the time the run stopped).
        placements: (time, part id, robot) in placement order.
        violations: placements refused because a G_p/G_r predecessor was missing. (A Place of
            a part another robot already placed is refused as ``occupied``, not a violation:
            the robot only drives there and back.)
        samples: (time, total demanding mass of the alive assembly robots).
        work_samples: (time, total available work Σ τ of their placeable parts).
        conflicts: (time, part, robot) of placements that found the part already placed by
            another robot (transiently inconsistent cells after a failure).
        busy: per robot, total time spent in activities.
        activity_log: per robot, (start, end, kind, detail) intervals.
        messages: network counters.
    """

    completed: bool
    completion_time: float
    placements: list[tuple[float, str, str]]
    violations: list[tuple[float, str, str]]
    samples: list[tuple[float, float]]
    busy: dict[str, float]
    activity_log: dict[str, list[tuple[float, float, str, str]]]
    messages: dict[str, int] = field(default_factory=dict)
    work_samples: list[tuple[float, float]] = field(default_factory=list)
    conflicts: list[tuple[float, str, str]] = field(default_factory=list)

    def utilization(self) -> dict[str, float]:
        """Share of the run each robot was busy with a task rather than waiting [0..1]."""
        t = self.completion_time
        return {r: (b / t if t > 0 else 0.0) for r, b in self.busy.items()}


class AbstractSim:
    """The discrete-event world.

    Args:
        blueprint: the structure.
        n_assembly: number of assembly robots (names ``asm0`` ...).
        n_delivery: number of delivery robots (names ``del0`` ...).
        seed: seed of the run's generator.
        config: agents' scheduler options.
        timing: durations.
        supply_events: cache count changes: timed events (:meth:`SupplyEvent.at`) with a
            count (at ``time`` the cache holds ``count`` parts of the type; 0: extinguished),
            and the triggered ones of :mod:`youbotsim.scheduling.supply` as in a physics
            trial: ``out_after_first_placed`` (when the first part of the type is placed) and
            ``return+S`` (S after the type ran out, the parts held back come back).
        failures: robot name -> time at which it stops dead.
        cache_xy: cache location [m] (default: 1 m beyond the structure's -y edge, centred in x).
        latency: network latency model (default uniform 0.01 ... 0.05).
        loss: network loss model (default none).
        sample_dt: period of the demanding-mass log.
        t_max: the run stops unfinished at this time.
        stall_timeout: the run also stops unfinished when nothing was placed for this long
            and no supply event is pending (e.g. parts were lost with a dead robot and the
            cache has none left).
    """

    def __init__(
        self,
        blueprint: Blueprint,
        n_assembly: int,
        n_delivery: int,
        seed: int = 0,
        *,
        config: AgentConfig | None = None,
        timing: Timing | None = None,
        supply_events: Sequence[SupplyEvent] = (),
        failures: Mapping[str, float] | None = None,
        cache_xy: tuple[float, float] | None = None,
        latency: LatencyModel | None = None,
        loss: LossModel | None = None,
        sample_dt: float = 1.0,
        t_max: float = 1e5,
        stall_timeout: float = 500.0,
    ) -> None:
        if n_assembly < 1 or n_delivery < 1:
            raise ConfigError("AbstractSim", "team", f"needs >= 1 robot of each role, got {n_assembly}+{n_delivery}")
        self.blueprint = blueprint
        self.timing = timing or Timing()
        self.rng = np.random.default_rng(seed)
        xs = [p.pose.position for p in blueprint.parts]
        self._lo = (min(p[0] for p in xs), min(p[1] for p in xs))
        self._hi = (max(p[0] for p in xs), max(p[1] for p in xs))
        if cache_xy is None:
            cache_xy = (0.5 * (self._lo[0] + self._hi[0]), self._lo[1] - 1.0)
        self.team = Team(
            tuple(f"asm{i}" for i in range(n_assembly)),
            tuple(f"del{i}" for i in range(n_delivery)),
            (float(cache_xy[0]), float(cache_xy[1])),
        )
        self.agents: dict[str, Agent] = make_agents(blueprint, self.team, config)
        self.net = Network(
            np.random.default_rng(self.rng.integers(2**63)),
            latency if latency is not None else UniformLatency(0.01, 0.05),
            loss,
        )
        for name in self.team.names:
            self.net.register(name)
        self.net.register(CACHE)
        cfg = config or AgentConfig()
        #: the cache (its counts are the ground truth of the parts in it)
        self.cache_endpoint = CacheEndpoint({t: pt.supply for t, pt in blueprint.part_types.items()},
                                            status_period=cfg.heartbeat_period,
                                            failure_timeout=cfg.failure_timeout)
        #: each robot's side of its dialog with the cache
        self.clients: dict[str, CacheClient] = {n: CacheClient(n) for n in self.team.names}
        self._cache_wait: dict[str, tuple[int, int]] = {}  # robot -> (cache request, its Fetch's id)
        self._poll_at: dict[str, float] = {}
        for ev in supply_events:
            if ev.part_type not in blueprint.part_types:
                raise ConfigError("supply", ev.part_type, "is not a part type of the blueprint")
            if ev.trigger is SupplyTrigger.AT_TIME and ev.count is None:
                raise ConfigError("supply", ev.describe(), "a timed event needs a count here (N@T); "
                                  "'return' is relative to an outage (return+S)")
        self.supply_events = sorted((e for e in supply_events if e.trigger is SupplyTrigger.AT_TIME), key=lambda e: e.time)
        #: the triggered events (``FIRST_PLACED``, ``AFTER_OUT``) not fired yet, in the order given
        self._triggered: list[SupplyEvent] = [e for e in supply_events if e.trigger is not SupplyTrigger.AT_TIME]
        #: the supply changes as applied: (time, rule, parts available)
        self.supply_log: list[tuple[float, str, int]] = []
        self.failures = dict(failures or {})
        for r in self.failures:
            if r not in self.agents:
                raise ConfigError("failures", r, f"is not a robot (robots: {', '.join(self.team.names)})")
        self.sample_dt = sample_dt
        self.t_max = t_max
        self.stall_timeout = stall_timeout
        # Random deployment: assembly robots anywhere on the site, delivery robots near the cache.
        self.pos: dict[str, tuple[float, float]] = {}
        for a in self.team.assembly:
            self.pos[a] = (
                float(self.rng.uniform(self._lo[0] - 0.5, self._hi[0] + 0.5)),
                float(self.rng.uniform(self._lo[1] - 0.5, self._hi[1] + 0.5)),
            )
        for d in self.team.delivery:
            self.pos[d] = (
                float(cache_xy[0] + self.rng.uniform(-1.0, 1.0)),
                float(cache_xy[1] + self.rng.uniform(-0.5, 0.5)),
            )
        self.dead: set[str] = set()
        self.placed: set[str] = set()
        self._events: list[tuple[float, int, str, tuple]] = []
        self._seq = 0
        self._tick_at: dict[str, float] = {}
        self._running: dict[str, tuple[float, Activity]] = {}
        #: (giver, receiver, req) -> whether the part changed hands (the take ended well) or one
        #: side gave the handoff up (False) while the other still ran
        self._handed: dict[tuple[str, str, int], bool] = {}
        self.result = SimResult(False, 0.0, [], [], [], {n: 0.0 for n in self.team.names}, {n: [] for n in self.team.names})

    # ------------------------------------------------------------ event queue
    def _push(self, t: float, kind: str, payload: tuple) -> None:
        self._seq += 1
        heapq.heappush(self._events, (t, self._seq, kind, payload))

    def _jit(self, d: float) -> float:
        s = self.timing.jitter
        if s <= 0 or d <= 0:
            return d
        return d * float(math.exp(self.rng.normal(0.0, s)))

    # ------------------------------------------------------------ commands
    def _apply(self, name: str, cmds: Sequence[object], now: float) -> None:
        for c in cmds:
            if isinstance(c, Send):
                self.net.send(name, c.to, c.msg, now)
            elif isinstance(c, Start):
                self._begin(name, c.activity, now)
            elif isinstance(c, Abort):
                self._abort(name, c, now)
        self._schedule_tick(name)

    def _abort(self, name: str, cmd: Abort, now: float) -> None:
        """End the running activity now if it is ``cmd``'s and the part did not change hands:
        a handoff (atomic at its end here) or a placement (the part is set down at its end)."""
        run = self._running.get(name)
        if run is None or run[1].id != cmd.activity_id:
            return
        act = run[1]
        if isinstance(act, Handoff):
            pair = (name, act.partner, act.req) if act.role == "give" else (act.partner, name, act.req)
            if self._handed.get(pair):
                return  # the part already changed hands: the activity runs on
            self._handed[pair] = False
            holding = act.role == "give"
        elif isinstance(act, Place):
            holding = True
        else:
            return
        kind = f"handoff:{act.role}" if isinstance(act, Handoff) else "place"
        self._push(now, "done", (name, act.id, cmd.result, holding, kind, "aborted: " + cmd.result.value))

    def _schedule_tick(self, name: str) -> None:
        if name in self.dead:
            return
        t = self.agents[name].next_wakeup()
        if math.isfinite(t) and t != self._tick_at.get(name):
            self._tick_at[name] = t
            self._push(t, "tick", (name, t))

    def _begin(self, name: str, act: Activity, now: float) -> None:
        tm = self.timing
        res = Result.OK
        holding: bool | None = None
        detail = ""
        if isinstance(act, Travel):
            p = self.pos[name]
            dur = self._jit(math.hypot(act.goal[0] - p[0], act.goal[1] - p[1]) / tm.speed)
            kind = f"travel:{act.purpose}"
        elif isinstance(act, Fetch):
            # ask the cache for a part; the pick starts when its answer comes (_cache_answer)
            p = self.pos[name]
            req, send = self.clients[name].request(
                lambda s, r: CacheTake(s, r, act.part_type, (float(p[0]), float(p[1]))), now)
            self._running[name] = (now, act)
            self._cache_wait[name] = (req, act.id)
            self._send(name, [send], now)
            return
        elif isinstance(act, Handoff):
            kind = f"handoff:{act.role}"
            dur = tm.handoff
        elif isinstance(act, Return):
            kind = "return"  # the part is set down at the end; then the cache is told
            dur, holding = self._jit(tm.fetch), False
        elif isinstance(act, Place):
            kind = "place"
            part = self.blueprint.part(act.part)
            missing = [u for u in tuple(part.depends_on) + tuple(part.reach_first) if u not in self.placed]
            p = self.pos[name]
            d = math.hypot(part.pose.position[0] - p[0], part.pose.position[1] - p[1])
            if act.part in self.placed:
                # Another robot placed it: the robot drives there, sees it and comes back.
                res, holding, dur = Result.OCCUPIED, True, 2.0 * d / tm.speed + 0.01
            elif missing:
                self.result.violations.append((now, act.part, name))
                res, holding, dur = Result.UNSUPPORTED, True, 2.0 * d / tm.speed + 0.01
            else:
                dur = self._jit(tm.tau_scale * self.blueprint.type_of(act.part).tau + 2.0 * d / tm.speed)
        else:  # pragma: no cover - new activity types must be handled here
            raise ConfigError("AbstractSim", type(act).__name__, "unknown activity")
        self._running[name] = (now, act)
        self._push(now + dur, "done", (name, act.id, res, holding, kind, detail))

    # ------------------------------------------------------------ the cache
    @property
    def cache(self) -> dict[str, int]:
        """Parts per type in the cache (n(λ), the cache's own count)."""
        return self.cache_endpoint.available

    def _send(self, name: str, sends: Sequence[Send], now: float) -> None:
        """``name``'s sends to the cache; its re-sends scheduled."""
        for c in sends:
            self.net.send(name, c.to, c.msg, now)
        t = self.clients[name].next_wakeup()
        if math.isfinite(t) and t != self._poll_at.get(name):
            self._poll_at[name] = t
            self._push(t, "cache_poll", (name, t))

    def _cache_sends(self, sends: Sequence[Send], now: float) -> None:
        for c in sends:
            self.net.send(CACHE, c.to, c.msg, now)

    def _cache_answer(self, name: str, msg: object, now: float) -> None:
        """A message of the cache reached robot ``name``: the answer its fetch waits for
        starts the pick (or ends the fetch at once: out of stock)."""
        client = self.clients[name]
        if not client.receive(msg) or not isinstance(msg, CacheReply):
            return
        client.answer(msg.req)
        wait = self._cache_wait.get(name)
        run = self._running.get(name)
        if wait is None or wait[0] != msg.req or run is None or run[1].id != wait[1]:
            return
        del self._cache_wait[name]
        if msg.result is Result.OK:
            dur = self._jit(self.timing.fetch)
            self._push(now + dur, "done", (name, wait[1], Result.OK, None, "fetch", msg.label))
        else:
            self._push(now + 0.1 * self.timing.fetch, "done", (name, wait[1], msg.result, False, "fetch", ""))

    def _deliver(self, env: object, now: float) -> None:
        """One delivered message: to the cache, or to a live robot (its agent, or its body
        for the cache's answers)."""
        to, msg = env.to, env.msg  # type: ignore[attr-defined]
        if to == CACHE:
            self._cache_sends(self.cache_endpoint.receive(env.sender, msg, now), now)  # type: ignore[attr-defined]
        elif to in self.agents and to not in self.dead:
            if isinstance(msg, CACHE_MESSAGES):
                self._cache_answer(to, msg, now)
            else:
                self._apply(to, self.agents[to].on_message(msg, now), now)

    def _supply_change(self, ev: SupplyEvent, now: float) -> None:
        """Apply one supply event at ``now`` through the cache endpoint, as a physics trial's
        schedule does: ``count`` 0 is an outage (the parts stay in the cache, held back),
        ``None`` gives back every part in it; a type that runs out schedules its ``AFTER_OUT``
        events."""
        t = ev.part_type
        count = self.cache_endpoint.remaining(t) if ev.count is None else ev.count
        self._cache_sends(self.cache_endpoint.set_available(t, count), now)
        self.supply_log.append((now, ev.describe(), self.cache[t]))
        if count == 0:
            for e in list(self._triggered):
                if e.trigger is SupplyTrigger.AFTER_OUT and e.part_type == t:
                    self._triggered.remove(e)
                    self._push(now + e.time, "supply", (e,))

    def _fire_first_placed(self, part: str, now: float) -> int:
        """Apply the ``FIRST_PLACED`` events of ``part``'s type; returns how many fired."""
        t = self.blueprint.part(part).type
        due = [e for e in self._triggered if e.trigger is SupplyTrigger.FIRST_PLACED and e.part_type == t]
        for e in due:
            self._triggered.remove(e)
            self._supply_change(e, now)
        return len(due)

    # ------------------------------------------------------------ main loop
    def run(self) -> SimResult:
        """Run until every part is placed or ``t_max``."""
        for ev in self.supply_events:
            self._push(ev.time, "supply", (ev,))
        for r, t in sorted(self.failures.items()):
            self._push(t, "fail", (r,))
        self._push(0.0, "sample", ())
        self._push(0.0, "cache", ())
        for name in self.team.names:
            self._apply(name, self.agents[name].start(0.0), 0.0)
        n = len(self.blueprint)
        now = 0.0
        progress = 0.0
        pending_supply = len(self.supply_events) + len(self._triggered)
        while True:
            t_net = self.net.next_time()
            t_ev = self._events[0][0] if self._events else math.inf
            if t_net is None and not math.isfinite(t_ev):
                break
            if t_net is not None and t_net <= t_ev:
                now = t_net
                if now > self.t_max:
                    break
                for env in self.net.deliver(now):
                    self._deliver(env, now)
                continue
            now, _, kind, payload = heapq.heappop(self._events)
            if now > self.t_max:
                break
            if not pending_supply and now - progress > self.stall_timeout:
                break
            if kind == "done":
                before = len(self.placed)
                self._on_done(now, *payload)
                if len(self.placed) == n:
                    self.result.completed = True
                    break
                if len(self.placed) != before:
                    progress = now
                    pending_supply -= self._fire_first_placed(self.result.placements[-1][1], now)
            elif kind == "tick":
                name, t = payload
                if name not in self.dead and self._tick_at.get(name) == t:
                    self._tick_at.pop(name, None)
                    self._apply(name, self.agents[name].on_tick(now), now)
            elif kind == "supply":
                self._supply_change(payload[0], now)
                pending_supply -= 1
                progress = now
            elif kind == "cache":
                self._cache_sends(self.cache_endpoint.tick(now), now)
                self._push(self.cache_endpoint.next_wakeup(), "cache", ())
            elif kind == "cache_poll":
                name, t = payload
                if name not in self.dead and self._poll_at.get(name) == t:
                    self._poll_at.pop(name, None)
                    self._send(name, self.clients[name].due(now), now)
            elif kind == "fail":
                self._kill(payload[0], now)
            elif kind == "sample":
                self._sample(now)
                self._push(now + self.sample_dt, "sample", ())
        self.result.completion_time = now
        self._sample(now)
        st = self.net.stats
        self.result.messages = {"sent": st.sent, "delivered": st.delivered, "lost": st.lost}
        return self.result

    def _sample(self, now: float) -> None:
        alive = [a for a in self.agents.values() if isinstance(a, AssemblyAgent) and a.name not in self.dead]
        total = math.fsum(a.demanding_mass() for a in alive)
        work = math.fsum(a.available_work() for a in alive)
        if self.result.samples and self.result.samples[-1][0] == now:
            self.result.samples[-1] = (now, total)
            self.result.work_samples[-1] = (now, work)
        else:
            self.result.samples.append((now, total))
            self.result.work_samples.append((now, work))

    def _kill(self, name: str, now: float) -> None:
        self.dead.add(name)
        self.net.set_down(name)
        if name in self._running:
            t0, act = self._running.pop(name)
            self._log(name, t0, now, "dead-during:" + type(act).__name__)

    def _log(self, name: str, t0: float, t1: float, kind: str, detail: str = "") -> None:
        self.result.busy[name] += t1 - t0
        self.result.activity_log[name].append((t0, t1, kind, detail))

    def _on_done(
        self, now: float, name: str, act_id: int, res: Result, holding: bool | None, kind: str, what: str
    ) -> None:
        run = self._running.get(name)
        if name in self.dead or run is None or run[1].id != act_id:
            return  # dead, or the activity was aborted earlier
        t0, act = self._running.pop(name)
        detail, part = what, ""
        if isinstance(act, Travel):
            self.pos[name] = act.goal
        elif isinstance(act, Handoff):
            res, holding = self._end_handoff(name, act, res, holding)
            detail = act.partner
        elif isinstance(act, Place):
            if res is Result.OK and act.part in self.placed:
                # Two robots with different views of the cells went for the same part; the
                # second one finds it in place and keeps its own part.
                res, holding = Result.OCCUPIED, True
                self.result.conflicts.append((now, act.part, name))
            detail = act.part + ("" if res is Result.OK else f" ({res.value})")
            if res is Result.OK:
                self.placed.add(act.part)
                self.result.placements.append((now, act.part, name))
        elif isinstance(act, Fetch):
            part, detail = what, act.part_type
        elif isinstance(act, Return) and res is Result.OK:
            # the part is down in the cache: the cache counts it once it hears of it
            _req, send = self.clients[name].request(
                lambda s, r: CacheReturned(s, r, act.part_type, "", "", True), now, report=True)
            self._send(name, [send], now)
        ok = res is Result.OK
        self._log(name, t0, now, kind if ok else kind + ":failed", detail)
        outcome = Outcome(res, holding, what, part)
        self._apply(name, self.agents[name].on_done(act_id, outcome, now), now)

    def _end_handoff(self, name: str, act: Handoff, res: Result, holding: bool | None) -> tuple[Result, bool | None]:
        """A handoff side ended: the part changes hands when the receiver's side ends, if the
        giver is alive and neither side gave up."""
        if res is not Result.OK:
            return res, holding  # aborted
        pair = (name, act.partner, act.req) if act.role == "give" else (act.partner, name, act.req)
        state = self._handed.pop(pair, None)
        if act.partner in self.dead or state is False:
            return Result.PARTNER_LOST, act.role == "give"
        if act.role == "take":
            self._handed[pair] = True  # the giver's side, if still running, ends well
        return Result.OK, act.role == "take"


def run_sim(
    blueprint: Blueprint,
    n_assembly: int,
    n_delivery: int,
    seed: int = 0,
    **kwargs: object,
) -> SimResult:
    """Build an :class:`AbstractSim` and run it (keyword arguments as for the class)."""
    return AbstractSim(blueprint, n_assembly, n_delivery, seed, **kwargs).run()  # type: ignore[arg-type]
