"""Station claims between assembly robots (youbotsim.executor.claims) and the agent giving a
placement up until the structure changes."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from youbotsim.executor.claims import (
    CLAIM_SETTLE,
    CLAIM_TTL,
    ClaimBook,
    StationClaim,
    StationGate,
    StationRelease,
)


class _Bus:
    """Broadcasts every message to every book at once (no latency, no loss)."""

    def __init__(self) -> None:
        self.books: dict[str, ClaimBook] = {}
        self.sent: list[Any] = []

    def radio(self, name: str) -> Any:
        bus = self

        class R:
            def send(self, to: str | None, msg: Any, now: float, topic: str | None = None) -> None:
                bus.sent.append(msg)
                for n, b in bus.books.items():
                    if n != name:
                        b.receive(msg, now)

        return R()

    def gate(self, name: str, stamp: float) -> StationGate:
        book = self.books.setdefault(name, ClaimBook(name, 0.9))
        return StationGate(SimpleNamespace(name=name, radio=self.radio(name)), book, stamp, "p")  # type: ignore[arg-type]


A_PTS = np.array([[0.0, 0.0], [0.0, -0.2]])
NEAR = np.array([[0.5, 0.0]])  # within 0.9 m of A_PTS
FAR = np.array([[3.0, 0.0]])


def test_an_active_claim_keeps_others_off_its_points_until_released() -> None:
    bus = _Bus()
    a, b = bus.gate("youbot0", 5.0), bus.gate("youbot1", 1.0)
    a.want(A_PTS, 0.0)
    a.activate(0.0)
    # active beats pending, even an older one
    who = b.book.blocker(NEAR, b.stamp, 0.1)
    assert who is not None and who.sender == "youbot0" and who.active
    assert b.book.blocker(FAR, b.stamp, 0.1) is None
    a.release(1.0)
    assert b.book.blocker(NEAR, b.stamp, 1.1) is None
    # a late copy of the released claim does not bring it back
    b.book.receive(StationClaim("youbot0", 1, 5.0, ((0.0, 0.0),), True), 1.2)
    assert b.book.blocker(NEAR, b.stamp, 1.2) is None


def test_pending_claims_are_first_come_first_served() -> None:
    bus = _Bus()
    early, late = bus.gate("youbot2", 1.0), bus.gate("youbot1", 2.0)
    early.want(A_PTS, 0.0)
    late.want(NEAR, 0.0)
    assert late.book.blocker(NEAR, late.stamp, 0.1).sender == "youbot2"  # type: ignore[union-attr]
    assert early.book.blocker(A_PTS, early.stamp, 0.1) is None  # the later one does not block it
    assert early.settled(CLAIM_SETTLE) and not early.settled(0.5 * CLAIM_SETTLE)
    # equal stamps: the smaller name first
    x, y = bus.gate("youbot3", 7.0), bus.gate("youbot4", 7.0)
    x.want(FAR, 0.0)
    y.want(FAR, 0.0)
    assert y.book.blocker(FAR, 7.0, 0.1).sender == "youbot3"  # type: ignore[union-attr]
    assert x.book.blocker(FAR, 7.0, 0.1) is None


def test_a_claim_lapses_unless_repeated() -> None:
    bus = _Bus()
    a, b = bus.gate("youbot0", 0.0), bus.gate("youbot1", 1.0)
    a.want(A_PTS, 0.0)
    a.activate(0.0)
    t = 0.0
    while t < 3 * CLAIM_TTL:  # held: repeated, never lapses
        t += 0.1
        a.tick(t)
        assert b.book.blocker(NEAR, 1.0, t) is not None
    # a silent robot's claim (it died) lapses
    assert b.book.blocker(NEAR, 1.0, t + CLAIM_TTL + 0.2) is None
    # a release is one message; the robot's next claim has a new number
    seq = a.seq
    a.release(t)
    a.want(FAR, t)
    assert a.seq > seq and isinstance(bus.sent[-2], StationRelease)


def test_given_up_placement_waits_for_the_structure_to_change() -> None:
    """Every candidate failed: the agent does not start the same placement again (nor ask
    for the part) until another part is placed."""
    from youbotsim.blueprint import load_blueprint
    from youbotsim.assets import find_blueprint
    from youbotsim.team import agents as A

    bp = load_blueprint(find_blueprint("square"))
    team = A.Team(("youbot0",), ("youbot1",), (0.0, -2.0))
    agent = A.AssemblyAgent("youbot0", bp, team)
    agent.start(0.0)
    agent.activity = None
    agent.at_location = True
    t = bp.parts[0].type
    agent.held_type = t
    cmds = agent._place_next(1.0)
    place = next(c.activity for c in cmds if isinstance(c, A.Start))
    target = place.part
    out = agent.on_done(place.id, A.Outcome(A.Result.NO_PATH, True, "every placement candidate failed"), 2.0)
    again = [c.activity for c in out if isinstance(c, A.Start) and isinstance(c.activity, A.Place)]
    assert all(a.part != target for a in again)
    assert target in agent._stuck()
    # another robot reports a part placed: the structure changed, the part is tried again
    other = next(p.id for p in bp.parts if p.id != target and not agent.state.is_placed(p.id))
    agent.activity = None
    agent._merge_placed((other,), 3.0)
    assert target not in agent._stuck()


def test_a_waiting_robot_learns_when_it_stands_in_a_claim_it_must_respect() -> None:
    """A robot standing within the clearance of an active claim's points (or an older
    pending one's) is in the way and must move; a younger pending claim does not move it."""
    bus = _Bus()
    a, b = bus.gate("youbot0", 5.0), bus.gate("youbot1", 2.0)
    a.want(A_PTS, 0.0)
    assert b.book.in_the_way(NEAR[0], b.stamp, 0.1) == []  # a is pending and younger than b
    a.activate(0.2)
    ways = b.book.in_the_way(NEAR[0], b.stamp, 0.3)
    assert len(ways) == 1 and np.allclose(ways[0], A_PTS)
    assert b.book.in_the_way(FAR[0], b.stamp, 0.3) == []
    assert b.book.in_the_way(NEAR[0], b.stamp, 0.3 + CLAIM_TTL + 0.1) == []  # lapsed
