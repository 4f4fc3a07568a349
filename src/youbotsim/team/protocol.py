"""The typed vocabulary between agents and executors: messages, activities, outcomes, commands.

Agents *decide*; executors *act*. Every agent method returns a list of commands:
:class:`Send` (a message for the network), :class:`Start` (an activity: :class:`Travel`,
:class:`Fetch`, :class:`Handoff`, :class:`Place`, :class:`Return`) and :class:`Abort` (stop the
running activity early). An activity carries every datum an executor needs (the type to fetch or
put back, the assembly robot to wait at, the slot request and the part's label of a handoff),
so an executor never reads an agent's state. Both executors (the abstract simulator with
timers, the physics world with skill state machines) carry out every activity and call
``Agent.on_done`` with its :class:`Outcome`, whose :class:`Result` is decided from what the
robot itself sensed; agents branch on the result only, ``Outcome.detail`` is for logs. The
world also calls ``Agent.on_message`` for every delivered message and ``Agent.on_tick`` at
``Agent.next_wakeup``.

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
   location and reports :class:`Arrived` with the part's label. With ``delivery=fetch_first``
   (the paper's Section VI-E) it fetches first and asks for a slot with the part in hand. A
   part no cell can take goes back into the cache (:class:`Return`). A giver whose handoff
   fails before the part changed hands says so (:class:`HandoffAbort`, repeated until the
   assembly robot's :class:`HandoffEnd` of the slot is heard).
4. The assembly robot serves arrivals first come, first served when it is idle: it sends
   :class:`HandoffStart`, both run their :class:`Handoff` activity, and the assembly robot then
   places the highest-score part of the delivered type in its cell (:class:`Place`) and
   broadcasts :class:`PartPlaced`.

The cache is an endpoint on the network too (:data:`CACHE`, :mod:`youbotsim.team.cache`), in
both executors. A robot's body (not its agent: these are not agent messages) carries out the
activities that need it by messages: a ``Travel`` to the cache asks it to hold a slot
(:class:`CacheReserve`, with where the robot and the robots it saw stand), a ``Fetch`` takes
a part (:class:`CacheTake`, n(λ) - 1) and reports how the pick ended (:class:`CachePicked`), a
``Return`` asks for an empty slot and reports the part put back (:class:`CacheReturned`,
n(λ) + 1). Each request is answered by a :class:`CacheReply` (its :class:`Result`: ok, out of
stock, busy, full; the slot and the label of the part in it) and re-sent until answered. The
cache announces every change of n(λ) > 0 by :class:`SupplyChange`, whatever caused it (a take,
a part put back, a restock by hand), and repeats :class:`SupplyStatus` every heartbeat period;
it frees the slot held by a robot whose heartbeats have stopped.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Union

# ============================================================================ messages


@dataclass(frozen=True)
class Heartbeat:
    """Periodic liveness beacon, listing every part the sender knows placed (gossip: a
    PartPlaced lost on its way, even from a robot that has died since, still spreads)."""

    sender: str
    role: str
    placed: tuple[str, ...] = ()
    slot: tuple[str, int] | None = None  #: a delivery robot's current (assembly robot, req)
    holding: str | None = None  #: the type of the part in a delivery robot's gripper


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
class PartPlaced:
    """``part`` is in place, broadcast by the assembly robot that placed it."""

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
    """The assembly robot's answer to :class:`SlotRequest` ``req`` (also a late refusal)."""

    sender: str
    req: int
    granted: bool


@dataclass(frozen=True)
class SlotCancel:
    """The delivery robot gives up its slot ``req``."""

    sender: str
    req: int


@dataclass(frozen=True)
class Arrived:
    """The delivery robot is at the assembly robot's task location with the part ``part``
    (the label of the part in its gripper, e.g. ``beam_03/``; how the receiver names it)."""

    sender: str
    req: int
    part: str = ""


@dataclass(frozen=True)
class HandoffStart:
    """The assembly robot is ready to take the part of slot ``req``."""

    sender: str
    req: int


@dataclass(frozen=True)
class HandoffAbort:
    """The delivery robot gave up the handoff of slot ``req`` before its part changed hands.

    Said again (``repeat``) every ``request_timeout`` until the assembly robot's
    :class:`HandoffEnd` of ``req`` is heard, which it sends when its side ends (and repeats
    for a repeated abort of a handoff it has ended: its first one was lost).
    """

    sender: str
    req: int
    repeat: bool = False


@dataclass(frozen=True)
class HandoffEnd:
    """Sent by the assembly robot when its side of the handoff ended."""

    sender: str
    req: int
    ok: bool


# ============================================================================ the cache's messages
#: network endpoint of the part cache (both executors register it)
CACHE = "cache"


@dataclass(frozen=True)
class CacheReserve:
    """A robot asks the cache to hold a slot of ``part_type`` for it: a full one to pick from
    (``empty=False``) or an empty one to put a part back into (``empty=True``).

    ``near``: the sender's own (x, y) from its latest fix [m]; ``others``: the (x, y) of the
    other robots from the fixes it received (what the cache knows of where robots stand).
    """

    sender: str
    req: int
    part_type: str
    empty: bool = False
    near: tuple[float, float] | None = None
    others: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class CacheTake:
    """A robot at the cache takes one part of ``part_type`` (n(λ) - 1): the slot it holds,
    or another (``near`` / ``others`` as for :class:`CacheReserve`)."""

    sender: str
    req: int
    part_type: str
    near: tuple[float, float] | None = None
    others: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class CachePicked:
    """The pick from ``slot`` ended: ``out`` if the part left the slot or the gripper came
    down among the parts (the slot is not given out again); otherwise the part is still
    there and counts again."""

    sender: str
    req: int
    slot: str
    out: bool


@dataclass(frozen=True)
class CacheReturned:
    """The robot put the part ``label`` down in ``slot`` (``ok``) or failed to."""

    sender: str
    req: int
    part_type: str
    slot: str
    label: str
    ok: bool


@dataclass(frozen=True)
class CacheRelease:
    """The robot no longer holds a slot."""

    sender: str
    req: int


@dataclass(frozen=True)
class CacheReply:
    """The cache's answer to request ``req`` of the robot it is sent to (every request gets
    one; a report's is an acknowledgement with ``OK``).

    Attributes:
        result: ``OK``; ``OUT_OF_STOCK`` (n(λ) = 0), ``CACHE_BUSY`` (every part left is
            held for another robot), ``CACHE_FULL`` (no empty slot to put a part back into).
        slot: the slot's name (``""``: the cache has no slots, the abstract world).
        label: the label of the part in the slot (a taken part's; it may be one put back).
    """

    sender: str
    req: int
    result: "Result"
    slot: str = ""
    label: str = ""


CacheRequest = Union[CacheReserve, CacheTake, CachePicked, CacheReturned, CacheRelease]
#: what a robot sends the cache (each answered by a :class:`CacheReply`)
CACHE_REQUESTS: tuple[type, ...] = (CacheReserve, CacheTake, CachePicked, CacheReturned, CacheRelease)
#: every message between the robots and the cache (a robot's body speaks them, not its agent)
CACHE_MESSAGES: tuple[type, ...] = CACHE_REQUESTS + (CacheReply,)

Message = Union[
    SupplyStatus, Heartbeat, Demand, PartPlaced, SupplyChange,
    SlotRequest, SlotReply, SlotCancel, Arrived, HandoffStart, HandoffAbort, HandoffEnd,
]

#: every message type of the agents (anything else on the network is for the skills)
AGENT_MESSAGES: tuple[type, ...] = (
    SupplyStatus, Heartbeat, Demand, PartPlaced, SupplyChange,
    SlotRequest, SlotReply, SlotCancel, Arrived, HandoffStart, HandoffAbort, HandoffEnd,
)

# ============================================================================ activities


#: what a :class:`Travel` is for (the physics executor picks the exact pose from it)
TRAVEL_PURPOSES = ("task_location", "cache", "assembly", "return")


@dataclass(frozen=True)
class Travel:
    """Drive the base to ``goal`` (x, y) in the build-area frame [m].

    Attributes:
        purpose: one of :data:`TRAVEL_PURPOSES`: ``task_location`` (an assembly robot's
            own), ``cache`` (to fetch ``part_type``), ``assembly`` (to wait at assembly
            robot ``partner`` with the part), ``return`` (to the cache, to put back
            ``part_type``).
        part_type: the type to fetch or put back (``cache``, ``return``).
        partner: the assembly robot to wait at (``assembly``).
    """

    id: int
    goal: tuple[float, float]
    purpose: str = "task_location"
    part_type: str | None = None
    partner: str | None = None

    def __post_init__(self) -> None:
        if self.purpose not in TRAVEL_PURPOSES:
            raise ValueError(f"Travel purpose {self.purpose!r} is not one of {TRAVEL_PURPOSES}")


@dataclass(frozen=True)
class Fetch:
    """Pick one part of ``part_type`` from the cache (the robot is at the cache)."""

    id: int
    part_type: str


@dataclass(frozen=True)
class Handoff:
    """Hand a part over (``role="give"``, delivery) or take it (``role="take"``, assembly).

    Attributes:
        req: the slot request the handoff serves.
        part: the label of the part (the giver's own; the receiver's from
            :class:`Arrived`, ``""`` if it did not say).
    """

    id: int
    partner: str
    part_type: str
    role: str
    req: int = 0
    part: str = ""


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


class Result(enum.Enum):
    """How an activity ended, as the robot itself sensed it (encoders, the fingers' gap, its
    localization fixes, messages), never from ground truth."""

    OK = "ok"
    SLIP = "slip"  #: the fingers closed on nothing or the part slid out (the fingers' gap)
    DROP = "drop"  #: the part left the gripper on the way (the fingers' gap)
    BLOCKED = "blocked"  #: the base or the arm did not get where it was sent (fixes, encoders)
    OCCUPIED = "occupied"  #: the target is taken: another robot placed the part (its message)
    TIMEOUT = "timeout"  #: waited too long for the partner's next message
    PARTNER_LOST = "partner_lost"  #: the partner fell silent (no heartbeats) or gave up
    NO_PATH = "no_path"  #: no motion plan reaches the goal (decided before moving)
    OUT_OF_STOCK = "out_of_stock"  #: the cache has no part of the type (its messages)
    CACHE_BUSY = "cache_busy"  #: every part left is promised to another robot
    CACHE_FULL = "cache_full"  #: no free slot of the type to put a part back into
    NO_PART = "no_part"  #: the activity needs a part in the gripper and there is none
    UNSUPPORTED = "unsupported"  #: a predecessor of the part is missing (abstract world only)
    FAILED = "failed"  #: any other failure of a skill


@dataclass(frozen=True)
class Outcome:
    """Result of an activity as the robot sensed it.

    Attributes:
        result: how it ended (:class:`Result`); agents branch on this only.
        holding: for Handoff/Fetch/Place/Return, whether the robot still holds a part
            afterwards (None: the default for the outcome, i.e. holding iff a give/place failed).
        detail: free text for logs (never read for a decision).
    """

    result: Result
    holding: bool | None = None
    detail: str = ""
    part: str = ""  #: label of the part now in the gripper (after a Fetch), for the messages

    def __post_init__(self) -> None:
        if not isinstance(self.result, Result):
            raise TypeError(f"Outcome.result must be a Result, got {self.result!r}")

    @property
    def ok(self) -> bool:
        """The activity achieved its goal."""
        return self.result is Result.OK


# ============================================================================ commands


@dataclass(frozen=True)
class Send:
    """Send ``msg``: unicast to ``to``, or broadcast if ``to`` is None."""

    to: str | None
    msg: Any


@dataclass(frozen=True)
class Start:
    """Start ``activity`` (the agent is busy until the executor reports its outcome)."""

    activity: Activity


@dataclass(frozen=True)
class Abort:
    """Stop activity ``activity_id`` early with ``result`` (e.g. the partner of a handoff
    fell silent). The executor honours it only while the part has not changed hands (a
    receiver that holds nothing, a giver that still holds its part) and reports the outcome
    through ``Agent.on_done`` as usual; otherwise the activity runs on."""

    activity_id: int
    result: "Result"


Command = Union[Send, Start, Abort]


__all__ = [
    "AGENT_MESSAGES",
    "CACHE",
    "CACHE_MESSAGES",
    "CACHE_REQUESTS",
    "CachePicked",
    "CacheRelease",
    "CacheReply",
    "CacheRequest",
    "CacheReserve",
    "CacheReturned",
    "CacheTake",
    "Abort",
    "Activity",
    "Arrived",
    "Command",
    "Demand",
    "Fetch",
    "Handoff",
    "HandoffAbort",
    "HandoffEnd",
    "HandoffStart",
    "Heartbeat",
    "Message",
    "Outcome",
    "PartPlaced",
    "Place",
    "Result",
    "Return",
    "Send",
    "SlotCancel",
    "SlotReply",
    "SlotRequest",
    "Start",
    "SupplyChange",
    "SupplyStatus",
    "TRAVEL_PURPOSES",
    "Travel",
]
