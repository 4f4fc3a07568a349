"""The protocol's contract: every activity kind and every outcome through both executors.

Both the abstract simulator and the physics executor must carry out every activity of
:mod:`youbotsim.team.protocol` (none answered "unknown activity"), honour an ``Abort`` the same
way (only while the part has not changed hands) and report a typed
:class:`~youbotsim.team.protocol.Result`; the agents must take every result of every activity
without raising.
"""

from __future__ import annotations

import math
import typing

import pytest
from conftest import blueprint_file

from youbotsim.blueprint import load_blueprint
from youbotsim.executor.executor import TeamExecutor
from youbotsim.physics.scene import TeamConfig, build_team_scene
from youbotsim.physics.world import World
from youbotsim.sim.abstract import AbstractSim
from youbotsim.team import agents as A

ACTIVITY_KINDS = typing.get_args(A.Activity)


def _examples(bp) -> list[A.Activity]:
    """One instance of every activity kind (their data as an agent would fill it)."""
    t = bp.parts[0].type
    out = [
        A.Travel(101, (0.0, -1.0), "task_location"),
        A.Travel(102, (0.0, -1.0), "cache", part_type=t),
        A.Travel(103, (0.0, -1.0), "assembly", partner="asm0"),
        A.Travel(104, (0.0, -1.0), "return", part_type=t),
        A.Fetch(105, t),
        A.Handoff(106, "asm0", t, "give", 1, "beam_00/"),
        A.Handoff(107, "del0", t, "take", 1, "beam_00/"),
        A.Place(108, bp.parts[0].id),
        A.Return(109, t),
    ]
    assert {type(a) for a in out} == set(ACTIVITY_KINDS)  # a new kind must be added here
    return out


def test_every_activity_kind_has_an_example_and_travel_purposes_are_checked():
    bp = load_blueprint(blueprint_file("square"))
    _examples(bp)
    with pytest.raises(ValueError):
        A.Travel(1, (0.0, 0.0), "somewhere")
    with pytest.raises(TypeError):
        A.Outcome(True)  # type: ignore[arg-type]


def test_the_abstract_simulator_carries_out_every_activity():
    bp = load_blueprint(blueprint_file("square"))
    sim = AbstractSim(bp, 1, 1, 0)
    sim.team = A.Team(("asm0",), ("del0",), sim.team.cache_xy)
    for act in _examples(bp):
        name = "del0" if isinstance(act, (A.Fetch, A.Return)) or (isinstance(act, A.Handoff) and act.role == "give") else "asm0"
        sim._begin(name, act, 0.0)
        assert sim._running[name][1] is act
        for _ in range(2):  # a fetch waits for the cache's answer: the request there, the answer back
            for env in sim.net.deliver(math.inf):
                sim._deliver(env, 0.0)
        done = [e for e in sim._events if e[2] == "done" and e[3][1] == act.id]
        assert done and isinstance(done[-1][3][2], A.Result)
        sim._running.pop(name)


def test_the_abstract_simulator_honours_abort_until_the_part_changes_hands():
    bp = load_blueprint(blueprint_file("square"))
    sim = AbstractSim(bp, 1, 1, 0)
    take = A.Handoff(7, "del0", "beam", "take", 3)
    sim._begin("asm0", take, 0.0)
    sim._abort("asm0", A.Abort(7, A.Result.PARTNER_LOST), 0.1)
    ends = [e for e in sim._events if e[2] == "done" and e[3][1] == 7]
    assert any(e[3][2] is A.Result.PARTNER_LOST and e[3][3] is False for e in ends)
    # the part changed hands already: the giver's abort is ignored
    sim._running.clear()
    sim._handed[("del0", "asm0", 4)] = True
    give = A.Handoff(8, "asm0", "beam", "give", 4)
    sim._begin("del0", give, 0.0)
    n = len(sim._events)
    sim._abort("del0", A.Abort(8, A.Result.PARTNER_LOST), 0.1)
    assert len(sim._events) == n


@pytest.mark.parametrize("role", ["assembly", "delivery"])
@pytest.mark.parametrize("result", list(A.Result))
def test_the_agents_take_every_result_of_every_activity(role, result):
    bp = load_blueprint(blueprint_file("square"))
    team = A.Team(("asm0",), ("del0",), (0.0, -2.0))
    for act in _examples(bp):
        for holding in (None, True, False):
            agent = A.make_agents(bp, team)["asm0" if role == "assembly" else "del0"]
            agent.start(0.0)
            if role == "delivery":
                agent.holding = bp.parts[0].type if isinstance(act, (A.Handoff, A.Return)) else None
            else:
                agent.held_type = bp.parts[0].type if isinstance(act, (A.Place, A.Return)) else None
            agent.activity = act
            cmds = agent.on_done(act.id, A.Outcome(result, holding, "contract"), 1.0)
            assert all(isinstance(c, (A.Send, A.Start, A.Abort)) for c in cmds)


def _obs(t):
    import numpy as np
    from youbotsim.physics.world import RobotObservation

    return RobotObservation("r", t, np.zeros(5), np.zeros(5), 0.0, None)


def _run(skill, t_end=2.0):
    t = 0.0
    while not skill.done and t < t_end:
        skill.step(_obs(t))
        t += 0.1
    return skill


def test_a_skill_fails_with_the_result_it_sensed_and_every_wrapper_passes_it_on():
    """Results are set where the failure is sensed (no reason text is parsed): a chain step
    that finds the fingers closed on nothing (SensedFailure), a wait without the partner's
    message; a chain, a recovery wrapper and a chain of two report their inner skill's result."""
    from youbotsim.executor.actions import ChainWithRecovery, WaitThenFail, cache_busy
    from youbotsim.skills.base import Chain, SensedFailure

    def missed(o):
        raise SensedFailure("grasp missed: the fingers closed to 1.0 mm", A.Result.SLIP)

    assert _run(Chain([("check_grasp", missed)])).result is A.Result.SLIP
    waits = WaitThenFail(0.2, "no grasp report", A.Result.TIMEOUT)
    wrapped = _run(ChainWithRecovery(Chain([("take", lambda o: waits)]), waits))
    assert wrapped.result is A.Result.TIMEOUT and "no grasp report" in wrapped.reason
    seq = _run(Chain([("carry", lambda o: WaitThenFail(0.0, "arm did not reach", A.Result.BLOCKED)),
                      ("wait", lambda o: cache_busy())]))
    assert seq.result is A.Result.BLOCKED
    assert _run(cache_busy(), 5.0).result is A.Result.CACHE_BUSY

    def unreachable(o):
        from youbotsim.errors import PlanningError
        raise PlanningError("out of reach")

    assert _run(Chain([("approach", unreachable)])).result is A.Result.NO_PATH


@pytest.fixture(scope="module")
def square_executor():
    bp = load_blueprint(blueprint_file("square"))
    scene = build_team_scene(bp, TeamConfig(n_robots=2))
    world = World(scene, seed=3)
    team = A.Team(("youbot0",), ("youbot1",), tuple(scene.cache.center))
    return bp, world, TeamExecutor(world, bp, team)


def test_the_physics_executor_carries_out_every_activity(square_executor):
    """Every activity kind becomes a skill or an outcome decided at once (a typed Result),
    never an "unknown activity"."""
    bp, world, ex = square_executor
    names = {"asm0": "youbot0", "del0": "youbot1"}
    for act in _examples(bp):
        if isinstance(act, A.Handoff):
            act = A.Handoff(act.id, names[act.partner], act.part_type, act.role, act.req, act.part)
        elif isinstance(act, A.Travel) and act.partner is not None:
            act = A.Travel(act.id, act.goal, act.purpose, act.part_type, names[act.partner])
        robot = "youbot1" if isinstance(act, (A.Fetch, A.Return, A.Travel)) or getattr(act, "role", "") == "give" else "youbot0"
        ex._begin(robot, act, world.t)
        run = ex.running.pop(robot)
        if run.ask is not None:  # it waits for the cache: carry its request there, the answer back
            _carry_cache_messages(ex, robot)
            assert ex._resume(robot, run) and run.ask is None
        assert run.skill is not None or run.result is not None, act
        if run.result is not None:
            assert isinstance(run.result.result, A.Result)
            assert "unknown activity" not in run.result.detail
        ex._fetching.pop(robot, None)
        ex._returning.pop(robot, None)
        ex.slots.release(robot)


def _carry_cache_messages(ex, robot):
    """Deliver the messages in flight at once: the cache's requests to the cache, its
    answers to ``robot``'s side of the dialog (no physics step)."""
    for env in ex.world.network.deliver(math.inf):
        if env.to == "cache":
            for c in ex.cache.receive(env.sender, env.msg, ex.t):
                if c.to == robot:
                    ex.clients[robot].receive(c.msg)


def test_the_physics_executor_honours_abort_until_the_part_changes_hands(square_executor):
    """A receiver holding nothing stops at an Abort and reports its result; one that holds the
    part (it changed hands) runs on."""
    _bp, world, ex = square_executor
    take = A.Handoff(201, "youbot1", "beam", "take", 5, "beam_00/")
    ex._begin("youbot0", take, world.t)
    run = ex.running["youbot0"]
    ex._abort("youbot0", A.Abort(999, A.Result.PARTNER_LOST), world.t)  # not its activity
    assert run.aborted is None and not run.skill.done
    ex._abort("youbot0", A.Abort(201, A.Result.PARTNER_LOST), world.t)
    assert run.aborted is A.Result.PARTNER_LOST and run.skill.done
    out = ex._outcome("youbot0", run)
    assert out.result is A.Result.PARTNER_LOST and out.holding is False
    ex.running.pop("youbot0")
    ex._begin("youbot0", A.Handoff(202, "youbot1", "beam", "take", 6, "beam_00/"), world.t)
    run = ex.running.pop("youbot0")
    ctx = ex.contexts["youbot0"]
    ctx.held = object()  # the part is in this robot's gripper now
    try:
        ex.running["youbot0"] = run
        ex._abort("youbot0", A.Abort(202, A.Result.PARTNER_LOST), world.t)
        assert run.aborted is None and not run.skill.done
    finally:
        ctx.held = None
        ex.running.pop("youbot0", None)


def test_a_delivery_robot_puts_a_part_back_into_a_free_cache_slot():
    """Return on the physics: after a fetch the delivery robot drives to the emptied slot and
    places the beam there (a real placement with the place skill); the part rests in the slot
    and the cache counts it again."""
    bp = load_blueprint(blueprint_file("square"))
    scene = build_team_scene(bp, TeamConfig(n_robots=2))
    world = World(scene, seed=3)
    team = A.Team(("youbot0",), ("youbot1",), tuple(scene.cache.center))
    ex = TeamExecutor(world, bp, team)
    log = ex.activity_log["youbot1"]
    while world.t < 120 and not any(r.kind == "fetch" and r.ok for r in log):
        ex.step()
    label = ex.contexts["youbot1"].held.part_name
    before = ex.cache.available["beam"]
    agent = ex.agents["youbot1"]  # from here on the test drives this robot's activities
    agent.on_tick = lambda now: []
    agent._decide = lambda now: []
    agent.activity = None
    ex.running.pop("youbot1", None)
    ex.slots.release("youbot1")
    for act in (A.Travel(900, team.cache_xy, "return", part_type="beam"), A.Return(901, "beam")):
        ex._begin("youbot1", act, world.t)
        while "youbot1" in ex.running and world.t < 300:
            ex.step()
        assert log[-1].ok, (log[-1].kind, log[-1].reason)
    assert ex.contexts["youbot1"].held is None
    t_told = world.t + 1.0  # the cache counts the part once the robot's message reaches it
    while world.t < t_told and ex.cache.available["beam"] == before:
        ex.step()
    assert ex.cache.available["beam"] == before + 1
    assert any(r == "youbot1" and type(m).__name__ == "CacheReturned" and m.ok for r, m in ex.cache.log)
    slot = next(s for s in scene.cache.slots if s.part_name == label)
    assert ex.slots.full[slot.part_name]
    pos_err, ang_err = world.placement_error(label, slot.T_world_part)
    assert pos_err < 0.02 and ang_err < 0.1, (pos_err, ang_err)
