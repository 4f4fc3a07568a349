"""The typed vocabulary between agents and executors: messages, activities, outcomes, commands.

Agents *decide*; executors *act*. Every agent method returns a list of commands:
:class:`Send` (a message for the network) and :class:`Start` (an activity: :class:`Travel`,
:class:`Fetch`, :class:`Handoff`, :class:`Place`, :class:`Return`). The world carries out each
activity (the abstract simulator with a timer, the physics world with a skill state machine) and
calls ``Agent.on_done`` with its :class:`Outcome`. The world also calls ``Agent.on_message`` for
every delivered message and ``Agent.on_tick`` at ``Agent.next_wakeup``.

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
"""

from __future__ import annotations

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
    """The delivery robot is at the assembly robot's task location with the part."""

    sender: str
    req: int


@dataclass(frozen=True)
class HandoffStart:
    """The assembly robot is ready to take the part of slot ``req``."""

    sender: str
    req: int


@dataclass(frozen=True)
class HandoffEnd:
    """Sent by the assembly robot when its side of the handoff ended."""

    sender: str
    req: int
    ok: bool


Message = Union[
    SupplyStatus, Heartbeat, Demand, Placing, PartPlaced, SupplyChange,
    SlotRequest, SlotReply, SlotCancel, Arrived, HandoffStart, HandoffEnd,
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
    """Start ``activity`` (the agent is busy until the executor reports its outcome)."""

    activity: Activity


Command = Union[Send, Start]


__all__ = [
    "Activity",
    "Arrived",
    "Command",
    "Demand",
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
    "Travel",
]
