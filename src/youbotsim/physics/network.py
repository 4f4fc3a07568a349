"""A simulated message bus in simulated time.

Every inter-agent message goes through a :class:`Network`. A message sent at ``now`` is due at
``now + latency`` (drawn from a :class:`LatencyModel`) unless the :class:`LossModel` drops it.
``to=None`` broadcasts to every registered endpoint except the sender, or, with ``topic``, to
the endpoints subscribed to that topic; otherwise the message is unicast. Each recipient of a
broadcast gets its own latency and loss draw. Endpoints marked down (a dead robot's radio)
neither send nor receive.

Randomness only through the explicit ``numpy.random.Generator`` given at construction; messages
due at the same time are delivered in send order, so a seed gives a bit-identical run.
The payload is any object; the bus never inspects it.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from youbotsim.errors import ConfigError


class LatencyModel(Protocol):
    """Draws one message latency [s] (>= 0). A model may also offer ``sample_n(rng, n)``,
    which the network uses for broadcasts (one generator call for all recipients)."""

    def sample(self, rng: np.random.Generator) -> float: ...


class LossModel(Protocol):
    """Decides whether one message is lost."""

    def lost(self, rng: np.random.Generator) -> bool: ...


@dataclass(frozen=True)
class ConstantLatency:
    """Every message takes ``latency`` [s]."""

    latency: float = 0.0

    def __post_init__(self) -> None:
        if not (self.latency >= 0.0):
            raise ConfigError("ConstantLatency", "latency", f"must be >= 0, got {self.latency}")

    def sample(self, rng: np.random.Generator) -> float:
        return self.latency


@dataclass(frozen=True)
class UniformLatency:
    """Latency uniform in [``low``, ``high``] [s]."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (0.0 <= self.low <= self.high):
            raise ConfigError("UniformLatency", "low/high", f"need 0 <= low <= high, got {self.low}, {self.high}")

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def sample_n(self, rng: np.random.Generator, n: int) -> list[float]:
        """``n`` latencies at once (one generator call)."""
        return rng.uniform(self.low, self.high, size=n).tolist()


@dataclass(frozen=True)
class NoLoss:
    """Nothing is lost (draws no random numbers)."""

    def lost(self, rng: np.random.Generator) -> bool:
        return False


@dataclass(frozen=True)
class BernoulliLoss:
    """Each message is lost independently with probability ``p``."""

    p: float

    def __post_init__(self) -> None:
        if not (0.0 <= self.p <= 1.0):
            raise ConfigError("BernoulliLoss", "p", f"must be in [0, 1], got {self.p}")

    def lost(self, rng: np.random.Generator) -> bool:
        return bool(rng.random() < self.p)


@dataclass(frozen=True)
class Envelope:
    """A message in flight or delivered.

    Attributes:
        sender: sending endpoint.
        to: recipient endpoint.
        msg: the payload.
        sent: send time [s].
        due: delivery time [s].
        topic: topic of a topic broadcast, else None.
    """

    sender: str
    to: str
    msg: Any
    sent: float
    due: float
    topic: str | None = None


@dataclass
class NetworkStats:
    sent: int = 0
    delivered: int = 0
    lost: int = 0
    dropped_down: int = 0


class Network:
    """The message bus.

    Args:
        rng: the generator for latency and loss draws.
        latency: latency model (default: none).
        loss: loss model (default: none).
    """

    def __init__(
        self,
        rng: np.random.Generator,
        latency: LatencyModel | None = None,
        loss: LossModel | None = None,
    ) -> None:
        self.rng = rng
        self.latency: LatencyModel = latency if latency is not None else ConstantLatency(0.0)
        self.loss: LossModel = loss if loss is not None else NoLoss()
        self._endpoints: list[str] = []
        self._topics: dict[str, list[str]] = {}
        self._down: set[str] = set()
        self._queue: list[tuple[float, int, Envelope]] = []
        self._seq = 0
        self.stats = NetworkStats()

    # ------------------------------------------------------------ endpoints
    def register(self, name: str, topics: tuple[str, ...] = ()) -> None:
        """Add endpoint ``name``, subscribed to ``topics``."""
        if name in self._endpoints:
            raise ConfigError("network", name, "endpoint registered twice")
        self._endpoints.append(name)
        for t in topics:
            self.subscribe(name, t)

    def subscribe(self, name: str, topic: str) -> None:
        subs = self._topics.setdefault(topic, [])
        if name not in subs:
            subs.append(name)

    def set_down(self, name: str, down: bool = True) -> None:
        """Mark an endpoint down (it neither sends nor receives) or up again."""
        if down:
            self._down.add(name)
        else:
            self._down.discard(name)

    @property
    def endpoints(self) -> tuple[str, ...]:
        return tuple(self._endpoints)

    # ------------------------------------------------------------ traffic
    def send(self, sender: str, to: str | None, msg: Any, now: float, topic: str | None = None) -> None:
        """Send ``msg`` from ``sender`` at ``now`` [s] to ``to``, or broadcast if ``to`` is None."""
        if sender in self._down:
            return
        if to is not None:
            if to not in self._endpoints:
                raise ConfigError("network", to, f"unknown recipient of a message from {sender!r}")
            recipients = [to]
        elif topic is not None:
            recipients = [r for r in self._topics.get(topic, ()) if r != sender]
        else:
            recipients = [r for r in self._endpoints if r != sender]
        many = getattr(self.latency, "sample_n", None)
        lat = many(self.rng, len(recipients)) if many is not None and len(recipients) > 1 else None
        for i, r in enumerate(recipients):
            self.stats.sent += 1
            if self.loss.lost(self.rng):
                self.stats.lost += 1
                continue
            d = lat[i] if lat is not None else self.latency.sample(self.rng)
            due = now + max(0.0, float(d))
            self._seq += 1
            heapq.heappush(self._queue, (due, self._seq, Envelope(sender, r, msg, now, due, topic)))

    def next_time(self) -> float | None:
        """Due time of the earliest message in flight, or None."""
        return self._queue[0][0] if self._queue else None

    def deliver(self, now: float) -> list[Envelope]:
        """Remove and return every message due at or before ``now``, in due order."""
        out: list[Envelope] = []
        while self._queue and self._queue[0][0] <= now:
            _, _, env = heapq.heappop(self._queue)
            if env.to in self._down:
                self.stats.dropped_down += 1
                continue
            self.stats.delivered += 1
            out.append(env)
        return out

    def in_flight(self) -> int:
        return len(self._queue)

