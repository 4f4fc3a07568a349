"""The part cache as an endpoint on the network (:class:`CacheEndpoint`) and a robot's side of
its dialog (:class:`CacheClient`), the same in both executors.

The cache is a team member like the robots: everything it knows of them reaches it as
messages (:data:`~youbotsim.team.protocol.CACHE_REQUESTS`: slot reservations with where the
asking robot and the robots it saw stand, takes, the ends of picks and put-backs; heartbeats
tell it who is alive) and everything it tells them leaves it as messages
(:class:`~youbotsim.team.protocol.CacheReply`, :class:`~youbotsim.team.protocol.SupplyChange`
whenever n(λ) > 0 changes, a periodic :class:`~youbotsim.team.protocol.SupplyStatus`). A part
put back changes the count by the very same messages as any other supply change. The
executors only carry the messages and restock the cache by hand (:meth:`CacheEndpoint.set_available`).

Requests are re-sent until answered (a message may be lost); the cache answers a repeated
request with its first answer, so a take is never counted twice.

The physical cache's slots (which hold a part, which are held for whom) are a
:class:`SlotBook` (:class:`youbotsim.executor.cache.CacheKeeper`); the abstract world's cache
has none: it only counts.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Protocol, Sequence

from youbotsim.team.protocol import (
    CACHE,
    CACHE_REQUESTS,
    CachePicked,
    CacheRelease,
    CacheReply,
    CacheReserve,
    CacheReturned,
    CacheTake,
    Result,
    Send,
    SupplyChange,
    SupplyStatus,
)

#: a robot re-sends an unanswered request to the cache after this long [world time unit]
RESEND = 1.0
#: answers the cache keeps per robot to repeat for a re-sent request
_KEEP = 16


class SlotBook(Protocol):
    """The physical slots of a cache (see :class:`youbotsim.executor.cache.CacheKeeper`)."""

    def remaining(self, part_type: str) -> int: ...

    def reserve(self, robot: str, part_type: str, near: Sequence[float] | None,
                others: Sequence[Sequence[float]] = ()) -> Any: ...

    def reserve_free(self, robot: str, part_type: str, near: Sequence[float] | None,
                     others: Sequence[Sequence[float]] = ()) -> Any: ...

    def release(self, robot: str) -> None: ...

    def holders(self) -> Sequence[str]: ...

    def slot(self, name: str) -> Any: ...

    def picked(self, slot: Any) -> None: ...

    def returned(self, slot: Any, label: str) -> None: ...

    def contents(self, slot: Any) -> str: ...


class CacheEndpoint:
    """The part cache on the network (see the module doc).

    Args:
        available: part type -> parts it may give out at the start (n(λ)).
        slots: the physical slots (``None``: a cache that only counts, with no cap).
        status_period: period of its :class:`SupplyStatus` [world time unit].
        failure_timeout: a robot silent this long loses the slot it holds.
        name: its network endpoint.
    """

    def __init__(self, available: Mapping[str, int], slots: SlotBook | None = None, *,
                 status_period: float = 1.0, failure_timeout: float = 10.0, name: str = CACHE) -> None:
        self.name = name
        self.slots = slots
        self.available: dict[str, int] = {t: max(0, int(n)) for t, n in available.items()}
        if slots is not None:
            self.available = {t: min(n, slots.remaining(t)) for t, n in self.available.items()}
        #: part type -> in an outage (a part put back meanwhile is not given out)
        self.withheld: dict[str, bool] = {}
        #: part type -> parts held back in an outage by a cache without slots (with slots,
        #: what is physically there is the slots' count)
        self._held: dict[str, int] = {}
        self.status_period = float(status_period)
        self.failure_timeout = float(failure_timeout)
        self._next_status = 0.0
        self._last_seen: dict[str, float] = {}
        self._answered: dict[str, dict[int, CacheReply]] = {}
        self._labels = 0
        #: (robot, message) of every request handled, in order (for tests and logs)
        self.log: list[tuple[str, Any]] = []

    # ------------------------------------------------------------ the world's side
    def remaining(self, part_type: str) -> int:
        """Parts of ``part_type`` physically in the cache (the count without slots)."""
        if self.slots is not None:
            return self.slots.remaining(part_type)
        return self.available.get(part_type, 0) + self._held.get(part_type, 0)

    def set_available(self, part_type: str, count: int) -> list[Send]:
        """Restocked by hand: it may now give out ``count`` parts (capped by what is
        physically there); ``count`` 0 is an outage."""
        self.withheld[part_type] = int(count) <= 0
        if self.slots is None:  # the parts held back stay in the count of what is there
            self._held[part_type] = self.remaining(part_type) if int(count) <= 0 else 0
        return self._set(part_type, int(count))

    def next_wakeup(self) -> float:
        """When :meth:`tick` must next run."""
        return self._next_status

    def tick(self, now: float) -> list[Send]:
        """The periodic status, and the slots of robots fallen silent released."""
        out: list[Send] = []
        if now >= self._next_status:
            status = tuple((t, n > 0) for t, n in self.available.items())
            out.append(Send(None, SupplyStatus(self.name, status)))
            self._next_status = now + self.status_period
        if self.slots is not None:
            for r in list(self.slots.holders()):
                if now - self._last_seen.get(r, now) > self.failure_timeout:
                    self.slots.release(r)
        return out

    # ------------------------------------------------------------ messages
    def receive(self, sender: str, msg: Any, now: float) -> list[Send]:
        """A message delivered to the cache; what it sends in answer."""
        self._last_seen[sender] = now
        if not isinstance(msg, CACHE_REQUESTS):
            return []  # heartbeats (they tell it who is alive), broadcasts for the robots
        req = msg.req
        seen = self._answered.setdefault(sender, {})
        if req in seen:
            return [Send(sender, seen[req])]  # a re-sent request: the same answer
        out: list[Send] = []
        self.log.append((sender, msg))
        if isinstance(msg, CacheReserve):
            reply = self._reserve(sender, msg)
        elif isinstance(msg, CacheTake):
            reply = self._take(sender, msg, out)
        elif isinstance(msg, CachePicked):
            reply = self._picked(sender, msg, out)
        elif isinstance(msg, CacheReturned):
            reply = self._returned(sender, msg, out)
        elif isinstance(msg, CacheRelease):
            if self.slots is not None:
                self.slots.release(sender)
            reply = CacheReply(self.name, req, Result.OK)
        else:  # pragma: no cover - a new request type must be handled here
            raise TypeError(f"unhandled cache request {type(msg).__name__}")
        seen[req] = reply
        if len(seen) > _KEEP:
            del seen[min(seen)]
        return out + [Send(sender, reply)]

    def _reserve(self, robot: str, msg: CacheReserve) -> CacheReply:
        if self.slots is None:
            return CacheReply(self.name, msg.req, Result.OK)
        if msg.empty:
            slot = self.slots.reserve_free(robot, msg.part_type, msg.near, msg.others)
            if slot is None:
                return CacheReply(self.name, msg.req, Result.CACHE_FULL)
        else:
            slot = self.slots.reserve(robot, msg.part_type, msg.near, msg.others)
            if slot is None:  # in stock, but every part held for others or blocked by a robot
                busy = self.available.get(msg.part_type, 0) > 0
                return CacheReply(self.name, msg.req, Result.CACHE_BUSY if busy else Result.OUT_OF_STOCK)
        return CacheReply(self.name, msg.req, Result.OK, slot.part_name, self.slots.contents(slot))

    def _take(self, robot: str, msg: CacheTake, out: list[Send]) -> CacheReply:
        t = msg.part_type
        if self.available.get(t, 0) <= 0:
            return CacheReply(self.name, msg.req, Result.OUT_OF_STOCK)
        if self.slots is None:
            self._labels += 1
            name, label = "", f"{t}_{self._labels:03d}/"
        else:
            slot = self.slots.reserve(robot, t, msg.near, msg.others)
            if slot is None:
                return CacheReply(self.name, msg.req, Result.CACHE_BUSY)
            name, label = slot.part_name, self.slots.contents(slot)
        out.extend(self._set(t, self.available[t] - 1))
        return CacheReply(self.name, msg.req, Result.OK, name, label)

    def _picked(self, robot: str, msg: CachePicked, out: list[Send]) -> CacheReply:
        if self.slots is not None and msg.slot:
            slot = self.slots.slot(msg.slot)
            t = slot.type_name
            self.slots.release(robot)
            if msg.out:
                self.slots.picked(slot)  # out, or disturbed by a failed grasp: not given out again
                out.extend(self._set(t, self.available.get(t, 0)))  # capped by what is left
            elif not self.withheld.get(t, False):
                out.extend(self._set(t, self.available.get(t, 0) + 1))  # still in its slot
        return CacheReply(self.name, msg.req, Result.OK)

    def _returned(self, robot: str, msg: CacheReturned, out: list[Send]) -> CacheReply:
        t = msg.part_type
        if self.slots is not None:
            self.slots.release(robot)
            if not msg.ok or not msg.slot:
                return CacheReply(self.name, msg.req, Result.OK)
            self.slots.returned(self.slots.slot(msg.slot), msg.label)
        elif not msg.ok:
            return CacheReply(self.name, msg.req, Result.OK)
        if not self.withheld.get(t, False):
            out.extend(self._set(t, self.available.get(t, 0) + 1))
        elif self.slots is None:
            self._held[t] = self._held.get(t, 0) + 1
        return CacheReply(self.name, msg.req, Result.OK)

    def _set(self, part_type: str, count: int) -> list[Send]:
        """n(λ) := ``count`` (capped by what is physically there if the cache has slots);
        a :class:`SupplyChange` if n(λ) > 0 changed."""
        before = self.available.get(part_type, 0) > 0
        count = max(0, count)
        if self.slots is not None:
            count = min(count, self.slots.remaining(part_type))
        self.available[part_type] = count
        if before != (count > 0):
            return [Send(None, SupplyChange(self.name, part_type, count > 0))]
        return []


class CacheClient:
    """One robot's side of the dialog with the cache: requests numbered, re-sent every
    ``resend`` until answered, answers kept until collected.

    Args:
        name: the robot.
        resend: re-send period [world time unit].
        cache: the cache's endpoint.
    """

    def __init__(self, name: str, resend: float = RESEND, cache: str = CACHE) -> None:
        self.name = name
        self.cache = cache
        self.resend = float(resend)
        self._req = 0
        self._pending: dict[int, tuple[Any, float]] = {}  # req -> (message, next send)
        self._reports: set[int] = set()  # pending requests whose answer is only an acknowledgement
        self._answers: dict[int, CacheReply] = {}

    def request(self, make: Callable[[str, int], Any], now: float, report: bool = False) -> tuple[int, Send]:
        """Number a new request (``make(sender, req)`` builds it); the send to do now.
        ``report``: its answer is an acknowledgement, not kept for :meth:`answer`."""
        self._req += 1
        msg = make(self.name, self._req)
        self._pending[self._req] = (msg, now + self.resend)
        if report:
            self._reports.add(self._req)
        return self._req, Send(self.cache, msg)

    def receive(self, msg: Any) -> bool:
        """Take ``msg`` if it is the cache's answer to a pending request."""
        if not isinstance(msg, CacheReply) or msg.req not in self._pending:
            return False
        del self._pending[msg.req]
        if msg.req in self._reports:
            self._reports.discard(msg.req)
        else:
            self._answers[msg.req] = msg
        return True

    def answer(self, req: int) -> CacheReply | None:
        """The answer to ``req`` if it came (collected: it is forgotten)."""
        return self._answers.pop(req, None)

    def has_answer(self, req: int) -> bool:
        """Whether the answer to ``req`` came (without collecting it)."""
        return req in self._answers

    def forget(self, req: int) -> None:
        """Stop waiting for ``req`` (the activity it served ended)."""
        self._answers.pop(req, None)

    def due(self, now: float) -> list[Send]:
        """The re-sends due at ``now``."""
        out: list[Send] = []
        for req, (msg, t) in list(self._pending.items()):
            if now >= t:
                self._pending[req] = (msg, now + self.resend)
                out.append(Send(self.cache, msg))
        return out

    def next_wakeup(self) -> float:
        """When the next re-send is due (inf: none pending)."""
        if not self._pending:
            return math.inf
        return min(t for _m, t in self._pending.values())


__all__ = ["CacheClient", "CacheEndpoint", "RESEND", "SlotBook"]
