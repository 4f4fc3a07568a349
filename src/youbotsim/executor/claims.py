"""Station claims: assembly robots that work on one structure keep out of each other's
placement stations, by messages.

Around a small structure the placement stations of different parts lie within a robot's
width of each other; two robots that drive to such stations at once block each other's goal
(``navigation goal ... lies in an obstacle (blocked by youbotN)``), and one waiting at its
approach pose can block the other's retreat for good. So before an assembly robot drives to a
placement candidate it *claims* the candidate's drive points (approach pose, stations, retreat
pose), and it keeps off every point another robot claims:

- A claim is a broadcast :class:`StationClaim`: the points, the time the robot first asked to
  place this part (``stamp``: first come, first served) and whether it is *active* (the robot
  is on its way in or placing) or *pending* (it waits for the points). It is repeated every
  :data:`CLAIM_REFRESH` while held and lapses :data:`CLAIM_TTL` after the last copy heard (a
  dead robot's claim lapses by itself; the robot's body is kept clear of by the executor).
  A :class:`StationRelease` ends it at once.
- Two claims *conflict* when a point of one comes within :func:`claim_clearance` of a point of
  the other (the navigator's own test of one robot's goal against another's disk, plus
  :data:`CLAIM_EXTRA` for the fixes' noise).
- A robot takes the best of its candidates that conflicts with no other robot's active claim
  and no pending claim with an earlier ``(stamp, name)``; it announces it pending, waits
  :data:`CLAIM_SETTLE` (for the claims already on the way to it), checks again and goes
  (active). If every candidate conflicts it waits at home with a pending claim on its best
  one, so a later robot cannot overtake it. An active claim is released when the robot has
  backed off its station and heads home.
- A waiting robot that stands where a claim it must keep off has a drive point (its home lies
  near another robot's approach pose, say) steps forward, away from the structure, until it
  clears those points (:meth:`ClaimBook.in_the_way`): a robot standing still blocks the other
  robot's goal whatever the order of their claims.

No cycle of waiting can form: an active robot waits for no claim, and a pending robot waits
only for active claims or for pending ones older than its own. Every robot learns the claims
from its own inbox (:class:`ClaimBook`); nothing is shared but messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from youbotsim.skills.base import RobotContext

#: a held claim is broadcast again this often [s]
CLAIM_REFRESH = 0.5
#: a claim lapses this long after its last copy was heard [s]
CLAIM_TTL = 2.5
#: a robot waits this long after announcing a pending claim before it goes [s] (the claims
#: already on the way reach it: far more than the network's latency)
CLAIM_SETTLE = 0.6
#: two claims conflict closer than the navigator's blocking distance plus this [m]
CLAIM_EXTRA = 0.03

Point = tuple[float, float]


@dataclass(frozen=True)
class StationClaim:
    """``sender`` wants (``active`` False) or uses (``active`` True) the drive ``points``
    (x, y) [m] of a placement; ``stamp`` [s] orders the pending claims (first come, first
    served); ``seq`` numbers the sender's claims."""

    sender: str
    seq: int
    stamp: float
    points: tuple[Point, ...]
    active: bool
    part: str = ""


@dataclass(frozen=True)
class StationRelease:
    """``sender`` is done with its claim ``seq``."""

    sender: str
    seq: int


CLAIM_MESSAGES = (StationClaim, StationRelease)


def claim_clearance(robot_radius: float, robot_margin: float) -> float:
    """Least distance between points of two robots' claims [m]."""
    return 2.0 * robot_radius + robot_margin + CLAIM_EXTRA


def min_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Least distance between a point of ``a`` and one of ``b`` (n x 2 each) [m]."""
    if not len(a) or not len(b):
        return math.inf
    return float(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)))


class ClaimBook:
    """What one robot knows of the other robots' claims (from its own inbox).

    Args:
        name: the robot.
        clearance: :func:`claim_clearance` [m].
    """

    def __init__(self, name: str, clearance: float) -> None:
        self.name = name
        self.clearance = float(clearance)
        self._claims: dict[str, tuple[StationClaim, np.ndarray, float]] = {}
        self._released: dict[str, int] = {}
        self._seq = 0

    def new_seq(self) -> int:
        """A number for this robot's next claim (increasing)."""
        self._seq += 1
        return self._seq

    def receive(self, msg: object, now: float) -> None:
        """Take in a claim message heard at ``now`` [s] (the robot's own are ignored)."""
        if isinstance(msg, StationClaim) and msg.sender != self.name:
            if msg.seq <= self._released.get(msg.sender, -1):
                return  # a copy of a claim already released, arriving late
            cur = self._claims.get(msg.sender)
            if cur is None or msg.seq >= cur[0].seq:
                self._claims[msg.sender] = (msg, np.asarray(msg.points, dtype=float).reshape(-1, 2), float(now))
        elif isinstance(msg, StationRelease) and msg.sender != self.name:
            self._released[msg.sender] = max(msg.seq, self._released.get(msg.sender, -1))
            cur = self._claims.get(msg.sender)
            if cur is not None and cur[0].seq <= msg.seq:
                del self._claims[msg.sender]

    def live(self, now: float) -> list[StationClaim]:
        """The other robots' claims heard within :data:`CLAIM_TTL`."""
        return [c for c, _p, t in self._claims.values() if now - t <= CLAIM_TTL]

    def blocker(self, points: np.ndarray, stamp: float, now: float) -> StationClaim | None:
        """The first live claim that keeps this robot off ``points`` (n x 2): an active one
        that conflicts, or a pending one that conflicts and came first."""
        mine = (float(stamp), self.name)
        for c, p, t in sorted(self._claims.values(), key=lambda e: (not e[0].active, e[0].stamp, e[0].sender)):
            if now - t > CLAIM_TTL:
                continue
            if not c.active and (c.stamp, c.sender) > mine:
                continue
            if min_distance(points, p) < self.clearance:
                return c
        return None


    def in_the_way(self, xy: Sequence[float], stamp: float, now: float) -> list[np.ndarray]:
        """The points (n x 2 each) of the live claims this robot must keep off (active ones,
        and pending ones with an earlier ``(stamp, name)`` than ``stamp``) that a robot
        standing at ``xy`` (x, y) [m] blocks: it would have to move for them."""
        mine = (float(stamp), self.name)
        here = np.asarray(xy, dtype=float).reshape(1, 2)
        out = []
        for c, p, t in self._claims.values():
            if now - t > CLAIM_TTL or (not c.active and (c.stamp, c.sender) > mine):
                continue
            if min_distance(here, p) < self.clearance:
                out.append(p)
        return out


class StationGate:
    """One robot's side of the claims for one placement (see the module doc).

    Args:
        ctx: the robot's context (its radio).
        book: the robot's :class:`ClaimBook`.
        stamp: when the robot first asked to place the part [s].
        part: the part (for the record of the claim).
    """

    def __init__(self, ctx: RobotContext, book: ClaimBook, stamp: float, part: str) -> None:
        self.ctx = ctx
        self.book = book
        self.stamp = float(stamp)
        self.part = part
        self.seq = 0
        self.points: np.ndarray | None = None
        self.active = False
        self._t_points = math.nan
        self._t_sent = -math.inf

    def want(self, points: Sequence[Sequence[float]], now: float) -> None:
        """Hold a pending claim on ``points`` (announced now if they changed)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.points is None or self.points.shape != pts.shape or not np.allclose(self.points, pts):
            if self.points is None:
                self.seq = self.book.new_seq()
            self.points = pts
            self._t_points = now
            self.active = False
            self._send(now)

    def settled(self, now: float) -> bool:
        """The pending claim has been out for :data:`CLAIM_SETTLE`."""
        return self.points is not None and now - self._t_points >= CLAIM_SETTLE

    def activate(self, now: float) -> None:
        """The robot goes: the claim is active from now on."""
        self.active = True
        self._send(now)

    def tick(self, now: float) -> None:
        """Repeat the claim every :data:`CLAIM_REFRESH` while it is held."""
        if self.points is not None and now - self._t_sent >= CLAIM_REFRESH:
            self._send(now)

    def release(self, now: float) -> None:
        """End the claim held (if any); a later :meth:`want` makes a new one."""
        if self.points is None:
            return
        self.ctx.radio.send(None, StationRelease(self.ctx.name, self.seq), now)
        self.points = None
        self.active = False

    def _send(self, now: float) -> None:
        assert self.points is not None
        pts = tuple((round(float(x), 4), round(float(y), 4)) for x, y in self.points)
        self.ctx.radio.send(None, StationClaim(self.ctx.name, self.seq, self.stamp, pts, self.active, self.part), now)
        self._t_sent = now


__all__ = [
    "CLAIM_EXTRA", "CLAIM_MESSAGES", "CLAIM_REFRESH", "CLAIM_SETTLE", "CLAIM_TTL", "ClaimBook",
    "StationClaim", "StationGate", "StationRelease", "claim_clearance", "min_distance",
]
