"""Tests of the agents, driven by hand with messages and activity outcomes (no simulator)."""

from __future__ import annotations

import pytest
from _blueprints import make_blueprint

from youbotsim.team.agents import (
    AgentConfig,
    Arrived,
    AssemblyAgent,
    Demand,
    DeliveryAgent,
    Fetch,
    Handoff,
    HandoffStart,
    Heartbeat,
    Outcome,
    PartPlaced,
    Place,
    Result,
    Send,
    SlotReply,
    SlotRequest,
    Start,
    SupplyChange,
    Team,
    Travel,
)
from youbotsim.errors import ConfigError
from youbotsim.team.delivery import HANDOFF_MISSES


def _bp():
    parts = [("a", "x", (), ()), ("b", "x", ("a",), ()), ("c", "y", (), ()), ("d", "y", (), ())]
    pos = {"a": (0.0, 0.0, 0.0), "b": (0.1, 0.0, 0.0), "c": (5.0, 0.0, 0.0), "d": (5.1, 0.0, 0.0)}
    return make_blueprint(parts, {"x": 1.0, "y": 1.0}, positions=pos)


TEAM = Team(("asm0", "asm1"), ("del0",), (2.5, -3.0))


def _sends(cmds, kind):
    return [c for c in cmds if isinstance(c, Send) and isinstance(c.msg, kind)]


def _starts(cmds, kind):
    return [c.activity for c in cmds if isinstance(c, Start) and isinstance(c.activity, kind)]


def test_assembly_agent_full_cycle():
    bp = _bp()
    a = AssemblyAgent("asm0", bp, TEAM)
    cell = set(a.partition.cells["asm0"])
    assert cell in ({"a", "b"}, {"c", "d"})
    part_type = bp.part(sorted(cell)[0]).type
    out = a.start(0.0)
    (travel,) = _starts(out, Travel)
    assert _sends(out, Demand)[0].msg.masses  # demanding mass broadcast at deployment
    a.on_done(travel.id, Outcome(Result.OK), 1.0)
    # A slot request for a type it can use is granted, one for the other type is not.
    other = "y" if part_type == "x" else "x"
    (rep,) = _sends(a.on_message(SlotRequest("del0", 1, other, False), 1.0), SlotReply)
    assert not rep.msg.granted
    out = a.on_message(SlotRequest("del0", 2, part_type, False), 1.0)
    assert _sends(out, SlotReply)[0].msg.granted
    # Arrival -> handoff -> place the best part of that type -> PartPlaced broadcast.
    out = a.on_message(Arrived("del0", 2), 2.0)
    assert _sends(out, HandoffStart) and (h := _starts(out, Handoff)[0]).role == "take"
    out = a.on_done(h.id, Outcome(Result.OK), 3.0)
    (place,) = _starts(out, Place)
    assert place.part in cell and a.state.is_placeable(place.part)
    out = a.on_done(place.id, Outcome(Result.OK), 4.0)
    assert [s.msg.part for s in _sends(out, PartPlaced)] == [place.part]
    assert a.state.is_placed(place.part)


def test_no_slot_for_an_extinguished_type_and_zero_demand():
    bp = _bp()
    a = AssemblyAgent("asm0", bp, TEAM)
    a.start(0.0)
    t = bp.part(a.partition.cells["asm0"][0]).type
    a.on_message(SupplyChange("cache", t, False), 0.5)
    assert a.advertised()[t] == 0.0 and a.demanding_mass() == 0.0
    (rep,) = _sends(a.on_message(SlotRequest("del0", 1, t, False), 1.0), SlotReply)
    assert not rep.msg.granted
    # A part already in a gripper can still be taken if a target is physically ready.
    (rep,) = _sends(a.on_message(SlotRequest("del0", 2, t, True), 1.0), SlotReply)
    assert rep.msg.granted


def test_delivery_agent_serves_the_highest_demanding_mass():
    bp = _bp()
    d2 = DeliveryAgent("del0", bp, TEAM)
    assert not _sends(d2.start(0.0), SlotRequest)  # no demand heard yet: nothing to do
    out = d2.on_message(Demand("asm1", (("x", 1.0), ("y", 5.0))), 0.1)
    (req,) = _sends(out, SlotRequest)
    assert req.to == "asm1" and req.msg.part_type == "y"
    # While a request is out, further demand news do not start a second one.
    assert not _sends(d2.on_message(Demand("asm0", (("x", 9.0),)), 0.2), SlotRequest)
    out = d2.on_message(SlotReply("asm1", req.msg.req, True), 0.3)
    (travel,) = _starts(out, Travel)
    assert travel.goal == TEAM.cache_xy
    (fetch,) = _starts(d2.on_done(travel.id, Outcome(Result.OK), 1.0), Fetch)
    (travel2,) = _starts(d2.on_done(fetch.id, Outcome(Result.OK), 1.5), Travel)
    assert travel2.goal == d2.partition.task_locations["asm1"]
    (arr,) = _sends(d2.on_done(travel2.id, Outcome(Result.OK), 2.0), Arrived)
    (give,) = _starts(d2.on_message(HandoffStart("asm1", req.msg.req), 2.1), Handoff)
    assert give.role == "give"
    d2.on_done(give.id, Outcome(Result.OK), 2.6)
    assert d2.holding is None and d2.deliveries == 1


def test_failed_fetch_from_an_empty_cache_cancels_the_slot():
    bp = _bp()
    d = DeliveryAgent("del0", bp, TEAM)
    d.start(0.0)
    (req,) = _sends(d.on_message(Demand("asm0", (("x", 2.0),)), 0.1), SlotRequest)
    (travel,) = _starts(d.on_message(SlotReply("asm0", req.msg.req, True), 0.2), Travel)
    (fetch,) = _starts(d.on_done(travel.id, Outcome(Result.OK), 1.0), Fetch)
    out = d.on_done(fetch.id, Outcome(Result.OUT_OF_STOCK, False), 1.1)
    assert any(type(c.msg).__name__ == "SlotCancel" for c in _sends(out, object))
    assert d.holding is None


def test_dead_assembly_robot_cell_is_taken_over():
    bp = _bp()
    cfg = AgentConfig(heartbeat_period=1.0, failure_timeout=3.0)
    a = AssemblyAgent("asm0", bp, TEAM, cfg)
    a.start(0.0)
    mine = set(a.partition.cells["asm0"])
    for t in (1.0, 2.0, 3.0):
        a.on_message(Heartbeat("del0", "delivery"), t)  # del0 alive, asm1 silent
        a.on_tick(t)
    assert "asm1" not in a.dead
    a.on_message(Heartbeat("del0", "delivery"), 4.0)
    a.on_tick(4.0)
    assert a.dead == {"asm1"}
    assert set(a.partition.cells["asm0"]) == set(bp.ids) > mine
    assert a.state.cell("c") == "asm0"


def test_heartbeats_repair_a_lost_part_placed_message():
    bp = _bp()
    a = AssemblyAgent("asm0", bp, TEAM)
    a.start(0.0)
    a.on_message(Heartbeat("asm1", "assembly", ("c",)), 1.0)
    assert a.state.is_placed("c")
    a.on_message(PartPlaced("asm1", "c"), 1.1)  # a duplicate is harmless
    assert a.state.n_placed == 1


def test_roles_are_checked():
    bp = _bp()
    with pytest.raises(ConfigError):
        AssemblyAgent("del0", bp, TEAM)
    with pytest.raises(ConfigError):
        DeliveryAgent("nobody", bp, TEAM)
    with pytest.raises(ConfigError):
        Team(("a",), (), (0.0, 0.0))


def test_a_part_nobody_needs_any_more_goes_back_to_the_cache():
    from youbotsim.team.agents import Return

    bp = _bp()
    cfg = AgentConfig(hold_timeout=3.0)
    a = AssemblyAgent("asm0", bp, TEAM, cfg)
    (travel,) = _starts(a.start(0.0), Travel)
    a.on_done(travel.id, Outcome(Result.OK), 1.0)
    cell = sorted(a.partition.cells["asm0"])
    t = bp.part(cell[0]).type
    root = [p for p in cell if a.state.is_placeable(p)][0]
    a.on_message(SlotRequest("del0", 1, t, False), 1.0)
    (h,) = _starts(a.on_message(Arrived("del0", 1), 1.0), Handoff)
    # Before the handoff ends, other robots (inconsistent views after a failure) place every
    # part of that type in the cell.
    for p in cell:
        if bp.part(p).type == t:
            a.on_message(PartPlaced("asm1", p), 1.5)
    assert not _starts(a.on_done(h.id, Outcome(Result.OK), 2.0), Place)
    assert a.held_type == t and a.state.is_placed(root)
    assert not _starts(a.on_tick(4.0), Travel)  # not yet: hold_timeout is 3
    (back,) = _starts(a.on_tick(5.0), Travel)
    assert back.goal == TEAM.cache_xy
    (ret,) = _starts(a.on_done(back.id, Outcome(Result.OK), 6.0), Return)
    (home,) = _starts(a.on_done(ret.id, Outcome(Result.OK), 6.5), Travel)
    assert a.held_type is None and home.goal == a.task_location()


def test_a_delivery_robot_that_hears_no_assembly_robot_keeps_the_cells():
    """Every assembly robot silent (dead, or its heartbeats lost to the network): nobody can
    take the cells over, so they stay as they were (no error), and a robot heard again is
    taken back."""
    bp = _bp()
    cfg = AgentConfig(heartbeat_period=1.0, failure_timeout=3.0)
    d = DeliveryAgent("del0", bp, TEAM, cfg)
    d.start(0.0)
    before = {r: set(ps) for r, ps in d.partition.cells.items()}
    for t in (1.0, 2.0, 3.0, 4.0, 5.0):
        d.on_tick(t)
    assert d.dead == {"asm0", "asm1"}
    assert {r: set(ps) for r, ps in d.partition.cells.items()} == before
    d.on_message(Heartbeat("asm1", "assembly"), 6.0)
    assert d.dead == {"asm0"}
    assert set(d.partition.cells["asm1"]) == set(bp.ids)


def _giver_in_handoff(d, now=0.0):
    """Drive delivery robot ``d`` up to its give with asm1 (slot granted, part fetched,
    arrived, HandoffStart heard); its give activity and the request number."""
    d.start(now)
    (req,) = _sends(d.on_message(Demand("asm1", (("y", 5.0),)), now + 0.1), SlotRequest)
    (travel,) = _starts(d.on_message(SlotReply("asm1", req.msg.req, True), now + 0.2), Travel)
    (fetch,) = _starts(d.on_done(travel.id, Outcome(Result.OK), now + 1.0), Fetch)
    (travel2,) = _starts(d.on_done(fetch.id, Outcome(Result.OK, part="c/"), now + 1.5), Travel)
    d.on_done(travel2.id, Outcome(Result.OK), now + 2.0)
    (give,) = _starts(d.on_message(HandoffStart("asm1", req.msg.req), now + 2.1), Handoff)
    return give, req.msg.req


def test_a_given_up_handoff_is_aborted_again_until_the_end_is_heard():
    """A give that fails with the part still in hand says HandoffAbort once, then again every
    request_timeout (``repeat``) while the assembly robot is heard, until its HandoffEnd of
    the slot comes."""
    from youbotsim.team.agents import HandoffAbort, HandoffEnd

    d = DeliveryAgent("del0", _bp(), TEAM, AgentConfig(request_timeout=2.0))
    give, req = _giver_in_handoff(d)
    out = d.on_done(give.id, Outcome(Result.TIMEOUT, True), 10.0)
    (first,) = _sends(out, HandoffAbort)
    assert first.to == "asm1" and first.msg.req == req and not first.msg.repeat
    assert d.next_wakeup() <= 12.0
    d.on_message(Heartbeat("asm1", "assembly"), 11.0)  # alive, and the abort not answered
    assert not _sends(d.on_tick(11.9), HandoffAbort)  # not yet: request_timeout is 2
    (again,) = _sends(d.on_tick(12.0), HandoffAbort)
    assert again.to == "asm1" and again.msg == HandoffAbort("del0", req, repeat=True)
    d.on_message(Heartbeat("asm1", "assembly"), 13.0)
    (again,) = _sends(d.on_tick(14.0), HandoffAbort)
    d.on_message(HandoffEnd("asm1", req, False), 14.5)  # heard: no more
    d.on_message(Heartbeat("asm1", "assembly"), 15.0)
    assert not _sends(d.on_tick(16.0), HandoffAbort) and not _sends(d.on_tick(18.0), HandoffAbort)


def test_no_abort_is_repeated_into_silence():
    """An assembly robot not heard since the abort (it may have died) gets no copy; it is
    declared dead after failure_timeout and the abort is dropped."""
    from youbotsim.team.agents import HandoffAbort

    d = DeliveryAgent("del0", _bp(), TEAM, AgentConfig(request_timeout=2.0, failure_timeout=10.0))
    give, _req = _giver_in_handoff(d)
    d.on_done(give.id, Outcome(Result.TIMEOUT, True), 10.0)
    assert not _sends(d.on_tick(12.0), HandoffAbort)  # asm1 last heard at 2.1
    d.on_tick(13.0)  # dead from 12.1 on
    assert "asm1" in d.dead
    d.on_message(Heartbeat("asm1", "assembly"), 13.5)  # heard again: back, but the abort is gone
    assert "asm1" not in d.dead and not _sends(d.on_tick(16.0), HandoffAbort)


def test_an_abort_after_the_end_was_heard_is_said_once():
    """No message lost: the receiver's HandoffEnd came before the give failed, so the abort
    goes out once and is not repeated (no extra message)."""
    from youbotsim.team.agents import HandoffAbort, HandoffEnd

    d = DeliveryAgent("del0", _bp(), TEAM, AgentConfig(request_timeout=2.0))
    give, req = _giver_in_handoff(d)
    d.on_message(HandoffEnd("asm1", req, False), 5.0)  # the receiver's side failed first
    assert len(_sends(d.on_done(give.id, Outcome(Result.TIMEOUT, True), 10.0), HandoffAbort)) == 1
    assert all(not _sends(d.on_tick(t), HandoffAbort) for t in (12.0, 14.0, 20.0))


def test_the_assembly_robot_answers_a_repeated_abort_with_its_end():
    """A repeated HandoffAbort of a handoff the assembly robot has ended (its HandoffEnd was
    lost) gets that HandoffEnd again; the first copy of an abort of an ended handoff gets
    nothing (it crossed the HandoffEnd on the way); one of a running handoff aborts it."""
    from youbotsim.team.agents import Abort, HandoffAbort, HandoffEnd

    bp = _bp()
    a = AssemblyAgent("asm0", bp, TEAM)
    (travel,) = _starts(a.start(0.0), Travel)
    a.on_done(travel.id, Outcome(Result.OK), 1.0)
    t = bp.part(sorted(a.partition.cells["asm0"])[0]).type
    a.on_message(SlotRequest("del0", 1, t, True), 1.0)
    (take,) = _starts(a.on_message(Arrived("del0", 1, "b_07/"), 1.1), Handoff)
    assert take.part == "b_07/"
    out = a.on_message(HandoffAbort("del0", 1), 2.0)
    assert [c.activity_id for c in out if isinstance(c, Abort)] == [take.id]
    (end,) = _sends(a.on_done(take.id, Outcome(Result.PARTNER_LOST), 2.0), HandoffEnd)
    assert end.msg == HandoffEnd("asm0", 1, False)
    assert not _sends(a.on_message(HandoffAbort("del0", 1), 2.5), HandoffEnd)
    (again,) = _sends(a.on_message(HandoffAbort("del0", 1, repeat=True), 4.0), HandoffEnd)
    assert again.to == "del0" and again.msg == end.msg


def test_a_repeated_arrival_names_the_part():
    """The first Arrived lost: the repeat (after request_timeout without HandoffStart) carries
    the part's label, and the assembly robot's take gets it."""
    d = DeliveryAgent("del0", _bp(), TEAM, AgentConfig(request_timeout=2.0))
    d.start(0.0)
    (req,) = _sends(d.on_message(Demand("asm1", (("y", 5.0),)), 0.1), SlotRequest)
    (travel,) = _starts(d.on_message(SlotReply("asm1", req.msg.req, True), 0.2), Travel)
    (fetch,) = _starts(d.on_done(travel.id, Outcome(Result.OK), 1.0), Fetch)
    (travel2,) = _starts(d.on_done(fetch.id, Outcome(Result.OK, part="c_03/"), 1.5), Travel)
    (first,) = _sends(d.on_done(travel2.id, Outcome(Result.OK), 2.0), Arrived)
    (again,) = _sends(d.on_tick(4.0), Arrived)
    assert again.msg == first.msg == Arrived("del0", req.msg.req, "c_03/")


def test_a_part_receivers_keep_missing_goes_back_to_the_cache():
    """A give failed with the part still in hand, HANDOFF_MISSES times in a row to a live
    receiver, sends the giver to put the part back into the cache (its grasp is spoiled: found
    on the physics, a beam pulled 34 deg askew from a receiver that died closing on it was
    offered ten times); a failure to a dead partner does not count, and a success resets."""
    from youbotsim.team.agents import Return

    d = DeliveryAgent("del0", _bp(), TEAM, AgentConfig(request_timeout=2.0))
    give, req = _giver_in_handoff(d)
    now = 10.0
    for k in range(1, HANDOFF_MISSES):
        out = d.on_done(give.id, Outcome(Result.TIMEOUT, True), now)
        assert not _starts(out, Travel) and d.misses == k and d.holding == "y"
        (req_msg,) = _sends(out, SlotRequest)  # it offers the part again
        req = req_msg.msg.req
        (travel,) = _starts(d.on_message(SlotReply("asm1", req, True), now + 0.3), Travel)
        d.on_done(travel.id, Outcome(Result.OK), now + 1.0)
        (give,) = _starts(d.on_message(HandoffStart("asm1", req), now + 1.1), Handoff)
        now += 10.0
    (back,) = _starts(d.on_done(give.id, Outcome(Result.TIMEOUT, True), now), Travel)
    assert back.purpose == "return" and back.goal == TEAM.cache_xy and d.phase == "returning"
    (ret,) = _starts(d.on_done(back.id, Outcome(Result.OK), now + 5.0), Return)
    d.on_done(ret.id, Outcome(Result.OK, False), now + 6.0)
    assert d.holding is None and d.returned == 1 and d.misses == 0


def test_a_give_failed_on_the_way_or_because_the_receiver_died_is_no_miss():
    """A drive to the giver station that failed, or the partner declared dead: the give's
    failure says nothing of the grasp."""
    d = DeliveryAgent("del0", _bp(), TEAM, AgentConfig(request_timeout=2.0))
    give, _req = _giver_in_handoff(d)
    for k in range(HANDOFF_MISSES + 1):
        out = d.on_done(give.id, Outcome(Result.BLOCKED, True), 10.0 * k + 5.0)
        assert not _starts(out, Travel) and d.misses == 0
        (req_msg,) = _sends(out, SlotRequest)
        (travel,) = _starts(d.on_message(SlotReply("asm1", req_msg.msg.req, True), 10.0 * k + 5.1), Travel)
        d.on_done(travel.id, Outcome(Result.OK), 10.0 * k + 6.0)
        (give,) = _starts(d.on_message(HandoffStart("asm1", req_msg.msg.req), 10.0 * k + 6.1), Handoff)
    d = DeliveryAgent("del0", _bp(), TEAM, AgentConfig(failure_timeout=3.0))
    give, _req = _giver_in_handoff(d)
    for t in (3.0, 4.0, 5.0, 6.0):
        d.on_tick(t)
    assert "asm1" in d.dead
    d.on_done(give.id, Outcome(Result.PARTNER_LOST, True), 6.5)
    assert d.misses == 0 and d.holding == "y"
