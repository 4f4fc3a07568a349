"""Tests of the physics executor: layout, cache bookkeeping, and a short closed-loop start."""

from __future__ import annotations

import itertools
import math

import pytest
from conftest import blueprint_file

from youbotsim.blueprint import load_blueprint
from youbotsim.executor.cache import CACHE, CacheKeeper
from youbotsim.executor.executor import AGENT_MESSAGES, TeamExecutor
from youbotsim.executor.layout import plan_layout
from youbotsim.motion.ik import ArmIK
from youbotsim.physics.scene import TeamConfig, build_team_scene
from youbotsim.physics.world import World
from youbotsim.skills.base import Radio, RobotContext, arena_cost_map
from youbotsim.skills.params import SkillParams
from youbotsim.team import agents as A


def _team(n_asm: int, n_del: int) -> A.Team:
    names = [f"youbot{i}" for i in range(n_asm + n_del)]
    return A.Team(tuple(names[:n_asm]), tuple(names[n_asm:]), (0.0, -1.5))


@pytest.fixture(scope="module")
def tower():
    return load_blueprint(blueprint_file("tower"))


@pytest.fixture(scope="module")
def tower_scene(tower):
    return build_team_scene(tower, TeamConfig(n_robots=4))


def _ctx(scene) -> RobotContext:
    from youbotsim.physics.network import Network
    import numpy as np

    return RobotContext("youbot0", ArmIK(), SkillParams(), arena_cost_map(scene),
                        Radio(Network(np.random.default_rng(0)), "youbot0"))


@pytest.mark.parametrize("n_asm,n_del", [(1, 1), (1, 3), (2, 2), (2, 3), (3, 2), (3, 3), (4, 3)])
def test_layout_keeps_robots_apart_and_outside_the_build_area(tower, tower_scene, n_asm, n_del):
    team = _team(n_asm, n_del)
    radius = tower_scene.robot_geometry.radius
    lay = plan_layout(team, tower, _ctx(tower_scene), tower_scene.cache.center)
    assert set(lay.homes) == set(team.assembly) == set(lay.cells)
    assert set(lay.waits) == {(d, a) for d in team.delivery for a in team.assembly}
    for a, (x, y, _) in lay.homes.items():
        # a robot at home, and after backing 0.25 m towards the structure, can turn clear of it
        assert max(abs(x), abs(y)) - 0.25 - radius > 0.16 + 0.05, (a, x, y)
        g = lay.cells[a].giver_station
        assert math.hypot(g[0], g[1]) > math.hypot(x, y)  # the giver stands further out
    # homes and giver stations of different cells, and one robot's waiting poses, keep the
    # navigator's clearance (two radii plus its 0.05 m margin) and a little more for fix noise
    clear = 2 * radius + 0.05 + 0.05
    spots = [(a, lay.homes[a][:2]) for a in team.assembly] + [(a, lay.cells[a].giver_station[:2]) for a in team.assembly]
    for (a, p), (b, q) in itertools.combinations(spots, 2):
        if a != b:  # a cell's own receiver and giver stand a handoff apart, by design
            assert math.dist(p, q) >= clear - 1e-9, (p, q)
    for a in team.assembly:
        waits = [lay.waits[(d, a)][:2] for d in team.delivery]
        for p, q in itertools.combinations(waits, 2):
            assert math.dist(p, q) >= clear, (a, p, q)
        for w in waits:  # clear of every home and of every giver station but its own cell's
            for b, h in lay.homes.items():
                assert math.dist(w, h[:2]) >= clear or (b == a and len(team.delivery) == 1)
            for b in team.assembly:
                assert math.dist(w, lay.cells[b].giver_station[:2]) >= clear or (b == a and len(team.delivery) == 1)


def test_layout_is_deterministic(tower, tower_scene):
    team = _team(2, 2)
    ctx = _ctx(tower_scene)
    r = tower_scene.robot_geometry.radius
    lay = plan_layout(team, tower, ctx, tower_scene.cache.center)
    again = plan_layout(team, tower, ctx, tower_scene.cache.center)
    assert lay.homes == again.homes and lay.waits == again.waits
    # two assembly robots: one west, one east of the build area (the flanks of the cache lane)
    xs = sorted(h[0] for h in lay.homes.values())
    assert xs[0] < -r - 0.16 and xs[1] > r + 0.16
    # three: west, east and one on the side away from the cache (south)
    lay3 = plan_layout(_team(3, 2), tower, ctx, tower_scene.cache.center)
    ys = sorted(h[1] for h in lay3.homes.values())
    assert ys[-1] > r + 0.16 and all(abs(y) < 0.2 for y in ys[:2])


def test_turned_cells_turn_about_the_receivers_home(tower, tower_scene):
    lay = plan_layout(_team(2, 2), tower, _ctx(tower_scene), tower_scene.cache.center)
    for a, home in lay.homes.items():
        cells = lay.turned_cells(a, _ctx(tower_scene))
        assert cells[0] is lay.cells[a] and len(cells) == 3
        for c in cells:  # the receiver stays at home and turns by 0, +90, -90 deg
            assert math.dist(c.receiver_station[:2], home[:2]) < 1e-9
        turns = [(c.axis_yaw - cells[0].axis_yaw) % (2 * math.pi) for c in cells[1:]]
        assert turns == pytest.approx([0.5 * math.pi, 1.5 * math.pi])


def test_old_module_keeps_the_names():
    from youbotsim.executor import team

    for name in ("TeamExecutor", "WAIT_PHASES", "AGENT_MESSAGES", "CACHE", "CacheKeeper",
                 "layout_of", "TeamLayout", "ActivityRecord", "HandoffRecord", "Placement"):
        assert hasattr(team, name), name


def test_the_cache_gives_out_parts_and_spreads_robots_by_messages_only(tower_scene):
    """The cache endpoint answers every request by a message: slots held away from each
    other, a take counted once even if re-sent, out of stock at n(λ) = 0, a supply change
    announced when n(λ) > 0 changes."""
    from youbotsim.team.cache import CacheEndpoint
    from youbotsim.team.protocol import CachePicked, CacheReply, CacheReserve, CacheTake

    keeper = CacheKeeper(tower_scene)
    cache = CacheEndpoint({"beam": 3}, keeper)

    def ask(robot, msg):
        out = cache.receive(robot, msg, 0.0)
        replies = [s.msg for s in out if s.to == robot and isinstance(s.msg, CacheReply)]
        assert len(replies) == 1 and replies[0].req == msg.req
        return replies[0], [s.msg for s in out if s.to is None]

    a, _ = ask("d0", CacheReserve("d0", 1, "beam"))
    slot_a = keeper.slot(a.slot)
    b, _ = ask("d1", CacheReserve("d1", 1, "beam", near=slot_a.station[:2]))
    assert a.result is A.Result.OK and b.result is A.Result.OK and a.slot != b.slot
    assert math.dist(slot_a.station[:2], keeper.slot(b.slot).station[:2]) >= 0.9  # not side by side
    assert ask("d0", CacheReserve("d0", 2, "beam"))[0].slot == a.slot  # a reservation holds
    take = CacheTake("d0", 3, "beam")
    t, _ = ask("d0", take)
    assert t.slot == a.slot and t.label == a.slot and cache.available["beam"] == 2
    assert ask("d0", take)[0] == t and cache.available["beam"] == 2  # a re-sent take counts once
    ask("d0", CachePicked("d0", 4, a.slot, True))
    assert keeper.remaining("beam") == tower_scene.cache.capacity("beam") - 1
    ask("d1", CacheTake("d1", 2, "beam"))
    last, news = ask("d0", CacheTake("d0", 5, "beam"))
    assert last.result is A.Result.OK and cache.available["beam"] == 0
    assert news == [A.SupplyChange("cache", "beam", False)]
    assert ask("d0", CacheTake("d0", 6, "beam"))[0].result is A.Result.OUT_OF_STOCK


def test_the_cache_never_names_a_slot_whose_station_a_robot_stands_at(tower_scene):
    """A station inside another robot's disk is an unreachable navigation goal: the keeper
    hands out no such slot, not even the one it held for the asking robot, and answers busy
    (not out of stock) while every full slot is blocked."""
    from youbotsim.team.cache import CacheEndpoint
    from youbotsim.team.protocol import CacheReply, CacheReserve, CacheTake

    keeper = CacheKeeper(tower_scene)
    cache = CacheEndpoint({"beam": tower_scene.cache.capacity("beam")}, keeper)
    stations = [s.station[:2] for s in keeper.slots["beam"]]

    def ask(robot, msg):
        return next(s.msg for s in cache.receive(robot, msg, 0.0) if isinstance(s.msg, CacheReply))

    held = keeper.slot(ask("d0", CacheReserve("d0", 1, "beam")).slot)
    blocker = held.station[:2]  # another robot now stands at that station
    again = ask("d0", CacheReserve("d0", 2, "beam", others=(blocker,)))
    assert again.result is A.Result.OK and again.slot != held.part_name
    assert math.dist(keeper.slot(again.slot).station[:2], blocker) >= keeper.blocked_within
    # robots standing at every station: nothing to hand out, but the parts are there
    busy = ask("d0", CacheTake("d0", 3, "beam", others=tuple(stations)))
    assert busy.result is A.Result.CACHE_BUSY
    assert ask("d0", CacheReserve("d0", 4, "beam", others=tuple(stations))).result is A.Result.CACHE_BUSY


def _arriving_navigate(goals: list) -> type:
    """A stand-in for ``Navigate`` that records where the robot is sent (in ``goals``) and
    arrives at once."""
    from youbotsim.physics.world import RobotCommand
    from youbotsim.skills.base import Skill

    class FakeNavigate(Skill):
        def __init__(self, ctx, goal):
            super().__init__()
            goals.append(tuple(goal.base_pose))

        def step(self, obs, inbox=()):
            self.begin(obs.t)
            self.succeed(obs.t)
            return RobotCommand()

    return FakeNavigate


def test_a_pick_kept_off_its_station_steps_aside_and_one_that_got_there_backs_off(monkeypatch):
    """After a pick whose drive to the station failed, the robot drives to the aside pose
    (out of the cache's stations), not 0.3 m behind the station it never reached; a pick
    that failed at the station backs straight out as before."""
    from types import SimpleNamespace

    from youbotsim.executor import actions
    from youbotsim.physics.world import RobotCommand
    from youbotsim.skills.base import Chain, Skill, SkillStatus

    goals: list = []
    FakeNavigate = _arriving_navigate(goals)

    class FailedPick(Skill):
        def __init__(self, log):
            super().__init__()
            self.chain = Chain([])
            self.chain.log.extend(log)

        def step(self, obs, inbox=()):
            self.begin(obs.t)
            self.fail(obs.t, "navigation goal lies in an obstacle (blocked by d1)")
            return RobotCommand()

    monkeypatch.setattr(actions, "Navigate", FakeNavigate)
    back, aside = (0.0, 0.0, 0.0), [(5.0, 5.0, 0.0), (6.0, 5.0, 0.0)]
    cases = ((FailedPick([("open", 0, 1, "succeeded"), ("navigate", 1, 31, "failed")]), aside[0], "step_aside"),
             (FailedPick([("navigate", 1, 9, "succeeded"), ("localize", 9, 10, "failed")]), back, "back_off"))
    for inner, want, label in cases:
        goals.clear()
        p = actions.Parked(None, inner, back, label="back_off",  # type: ignore[arg-type]
                           failed_park=lambda s: () if actions.reached_station(s) else aside)
        for t in (0.0, 0.02, 0.04):
            p.step(SimpleNamespace(t=t))
        assert goals == [want] and p.status is SkillStatus.FAILED and p.reason.startswith("navigation goal")
        assert inner.chain.log[-1][0] == label


def test_a_robot_left_idle_after_its_fetch_drives_out_of_the_caches_way(monkeypatch):
    """After a fetch its agent follows with no activity, a delivery robot that keeps a cache
    station blocked while another delivery robot may need the cache drives to the waiting
    poses (``travel:aside``): it is stepped, not skipped as idle, and the first activity its
    agent starts ends the drive (logged as ended, not failed). Alone (the other one dead, or a
    team of one delivery robot), or off the stations, it stays."""
    bp = load_blueprint(blueprint_file("stairs"))
    scene = build_team_scene(bp, TeamConfig(n_robots=3))
    world = World(scene, seed=1)
    ex = TeamExecutor(world, bp, A.Team(("youbot0",), ("youbot1", "youbot2"), tuple(scene.cache.center)))
    among = {"youbot1": True}
    monkeypatch.setattr(ex, "_among_cache_stations", lambda name: among.get(name, False))
    ex._clear_cache("youbot1", 10.0)  # noqa: SLF001
    skill, rec = ex._aside["youbot1"]  # noqa: SLF001
    assert rec.kind == "travel:aside" and ex.activity_log["youbot1"][-1] is rec
    assert skill.goals == ex._aside_poses("youbot1")  # noqa: SLF001
    assert not ex._idle("youbot1", 10.0)  # noqa: SLF001
    ex._end_aside("youbot1", 10.5)  # noqa: SLF001  (what starting an activity does)
    assert "youbot1" not in ex._aside and rec.t1 == 10.5 and rec.ok and rec.reason is None  # noqa: SLF001
    among["youbot1"] = False
    ex._clear_cache("youbot1", 11.0)  # noqa: SLF001
    assert "youbot1" not in ex._aside  # noqa: SLF001
    among["youbot1"] = True
    ex.agents["youbot1"].dead.add("youbot2")
    ex._clear_cache("youbot1", 12.0)  # noqa: SLF001
    assert "youbot1" not in ex._aside  # noqa: SLF001


def test_a_giver_parks_at_a_free_waiting_pose_first(monkeypatch):
    """After its handoff a giver asks for its parking poses when it parks, and those another
    robot stands at then come last (waiting to drive into one would block until the
    navigation gives up)."""
    from types import SimpleNamespace

    from youbotsim.executor import actions
    from youbotsim.physics.world import RobotCommand
    from youbotsim.skills.base import Skill, SkillStatus

    goals: list = []
    FakeNavigate = _arriving_navigate(goals)

    class Given(Skill):
        def step(self, obs, inbox=()):
            self.begin(obs.t)
            self.succeed(obs.t)
            return RobotCommand()

    monkeypatch.setattr(actions, "Navigate", FakeNavigate)
    asked = []
    poses = [(3.0, 1.0, 0.0), (3.0, -1.0, 0.0)]
    skill = actions.give_skill(None, Given(), lambda: asked.append(1) or poses)  # type: ignore[arg-type]
    assert not asked
    for t in (0.0, 0.02, 0.04):
        skill.step(SimpleNamespace(t=t))
    assert asked == [1] and goals == [poses[0]] and skill.status is SkillStatus.SUCCEEDED

    bp = load_blueprint(blueprint_file("stairs"))
    scene = build_team_scene(bp, TeamConfig(n_robots=4))
    ex = TeamExecutor(World(scene, seed=1), bp, A.Team(("youbot0",), ("youbot1", "youbot2", "youbot3"),
                                                       tuple(scene.cache.center)))
    own = ex.layout.waits[("youbot1", "youbot0")]
    assert ex._wait_poses("youbot1", "youbot0")[0] == own  # noqa: SLF001
    monkeypatch.setattr(ex, "_others_xy", lambda name: [own[:2]])
    order = ex._wait_poses("youbot1", "youbot0")  # noqa: SLF001
    assert order[-1] == own and len(order) == 3


def test_agent_messages_are_told_apart_from_skill_messages():
    from youbotsim.skills.handoff import HandoffGrasped, HandoffOffer, HandoffReleased

    for cls in (HandoffOffer, HandoffGrasped, HandoffReleased):
        assert not issubclass(cls, AGENT_MESSAGES)
    assert isinstance(A.Heartbeat("x", "assembly"), AGENT_MESSAGES)


def _guard_side_channels(ex) -> list[tuple[str, str, str]]:
    """Make ``ex`` record (robot, what, key) whenever a robot's control step reads another
    robot's agent or context, or the world's localization (instead of its observation)."""
    leaks: list[tuple[str, str, str]] = []
    current: list[str | None] = [None]

    class Guard(dict):
        def __init__(self, what, d):
            super().__init__(d)
            self.what = what

        def __getitem__(self, k):
            if current[0] is not None and k != current[0]:
                leaks.append((current[0], self.what, k))
            return super().__getitem__(k)

        def get(self, k, default=None):
            if current[0] is not None and k != current[0]:
                leaks.append((current[0], self.what, k))
            return super().get(k, default)

    class Localization:
        def __init__(self, inner):
            self.inner = inner

        def __getattr__(self, attr):
            if current[0] is not None:
                leaks.append((current[0], "world.localization", attr))
            return getattr(self.inner, attr)

    ex.agents = Guard("agents", ex.agents)
    ex.contexts = Guard("contexts", ex.contexts)
    step = ex._robot_step

    def guarded(name, obs, inbox):
        current[0] = name
        loc = ex.world.localization
        ex.world.localization = Localization(loc)
        try:
            return step(name, obs, inbox)
        finally:
            ex.world.localization = loc
            current[0] = None

    ex._robot_step = guarded
    return leaks


def test_executor_deploys_over_the_network_only():
    """Ten simulated seconds of the square 1+1: the assembly robot drives home, the delivery
    robot heads for the cache, and everything the agents said went over the world's network."""
    bp = load_blueprint(blueprint_file("square"))
    scene = build_team_scene(bp, TeamConfig(n_robots=2))
    world = World(scene, seed=3)
    team = A.Team(("youbot0",), ("youbot1",), tuple(scene.cache.center))
    ex = TeamExecutor(world, bp, team)
    assert CACHE in world.network.endpoints
    # the agents share no mutable state
    s0, s1 = ex.agents["youbot0"].state, ex.agents["youbot1"].state
    assert s0 is not s1 and ex.contexts["youbot0"] is not ex.contexts["youbot1"]
    # a robot's controller reads only its own agent and context, and no fixes from the world
    leaks = _guard_side_channels(ex)
    while world.t < 10.0:
        ex.step()
    assert not leaks, sorted(set(leaks))[:5]
    log0 = ex.activity_log["youbot0"]
    assert log0[0].kind == "travel:task_location" and log0[0].ok is True
    home = ex.layout.homes["youbot0"]
    assert math.dist(world.truth_base_pose("youbot0")[:2], home[:2]) < 0.02
    kinds = [r.kind for r in ex.activity_log["youbot1"]]
    assert kinds[0] == "travel:cache"
    assert world.network.stats.sent > 20  # heartbeats, demands, slot protocol, cache status
    assert ex.busy_time("youbot0", world.t) <= world.t


@pytest.mark.parametrize("n_asm,n_del", [(1, 3), (3, 3), (2, 4)])
def test_delivery_robots_start_clear_of_the_layout_and_the_cache(tower, tower_scene, n_asm, n_del):
    # a delivery robot with nothing to do yet stays where it started: not in anyone's way
    from youbotsim.trial.deploy import deploy, scene_config

    team = _team(n_asm, n_del)
    site = deploy(tower, "tower.yaml", team.assembly, team.delivery, SkillParams())
    trial_scene = build_team_scene(tower, scene_config(site, team.names, None))
    radius = tower_scene.robot_geometry.radius
    lay = plan_layout(team, tower, _ctx(tower_scene), trial_scene.cache.center)
    assert lay.homes == {a: (h[0], h[1], pytest.approx(h[2])) for a, h in site.homes.items()}
    clear = 2 * radius + 0.05 + 0.05
    spots = [h[:2] for h in lay.homes.values()] + [c.giver_station[:2] for c in lay.cells.values()]
    spots += [w[:2] for w in lay.waits.values()] + [s.station[:2] for s in trial_scene.cache.slots]
    for p in trial_scene.start_poses[n_asm:]:
        assert all(math.dist(p[:2], q) >= clear for q in spots), p


def test_a_robot_with_nothing_to_do_is_skipped_exactly():
    """A robot with no mail, no timer due and no activity (or one waiting for the cache) is
    neither observed nor stepped (:meth:`TeamExecutor._idle`): the same states bit for bit
    and the same activity log as when every robot is stepped every period."""
    bp = load_blueprint(blueprint_file("square"))

    def run(skip: bool):
        scene = build_team_scene(bp, TeamConfig(n_robots=2))
        world = World(scene, seed=1)
        ex = TeamExecutor(world, bp, A.Team(("youbot0",), ("youbot1",), tuple(scene.cache.center)))
        idle = ex._idle  # noqa: SLF001
        skipped = [0]

        def counted(name, now):
            out = idle(name, now)
            skipped[0] += out
            return out and skip

        ex._idle = counted  # noqa: SLF001
        while world.t < 12.0:
            ex.step()
        log = {n: [(r.kind, r.t0, r.t1, r.ok) for r in recs] for n, recs in ex.activity_log.items()}
        return world.data.qpos.tobytes(), world.data.qvel.tobytes(), log, skipped[0]

    a, b = run(skip=True), run(skip=False)
    assert a[3] > 50  # robots did wait (and were skipped) in these 12 s
    assert a[:3] == b[:3]


def test_waiting_for_a_busy_cache_is_waiting_not_work():
    """A fetch told 'busy' stands still for CACHE_BUSY_WAIT as the step ``wait_cache``, which
    utilization counts as waiting, and fails with CACHE_BUSY (the agent asks again)."""
    from types import SimpleNamespace

    from youbotsim.executor import actions
    from youbotsim.executor.records import waiting_time
    from youbotsim.skills.base import SkillStatus

    skill = actions.cache_busy()
    t = 0.0
    while not skill.done:
        skill.step(SimpleNamespace(t=t))
        t += 0.02
    assert skill.status is SkillStatus.FAILED and skill.result is A.Result.CACHE_BUSY
    assert [e[0] for e in skill.phase_log()] == ["wait_cache"]
    assert waiting_time(skill.phase_log()) == pytest.approx(actions.CACHE_BUSY_WAIT, abs=0.03)


def test_a_one_at_a_time_cache_serves_one_robot_until_its_pick_ends(tower_scene):
    """``agent.cache_one_at_a_time`` (a side-run option): while one robot holds a slot, every
    other robot is told the cache is busy; once the holder's pick ended, the next one gets a
    slot. Off (the default), two robots hold slots at once."""
    from youbotsim.team.cache import CacheEndpoint
    from youbotsim.team.protocol import CachePicked, CacheReply, CacheReserve, CacheTake
    from youbotsim.trial.config import TrialConfig, resolve_parameters

    assert A.AgentConfig().cache_one_at_a_time is False
    cfg = TrialConfig(blueprint_file("tower"), overrides=(("agent.cache_one_at_a_time", "true"),))
    assert resolve_parameters(cfg)[2].cache_one_at_a_time is True
    keeper = CacheKeeper(tower_scene, one_at_a_time=True)
    cache = CacheEndpoint({"beam": 4}, keeper)

    def ask(robot, msg):
        return next(s.msg for s in cache.receive(robot, msg, 0.0) if isinstance(s.msg, CacheReply))

    a = ask("d0", CacheReserve("d0", 1, "beam"))
    assert a.result is A.Result.OK
    assert ask("d1", CacheReserve("d1", 1, "beam")).result is A.Result.CACHE_BUSY
    assert ask("d0", CacheReserve("d0", 2, "beam")).slot == a.slot  # the holder keeps its slot
    t = ask("d0", CacheTake("d0", 3, "beam"))
    assert t.slot == a.slot
    assert ask("d1", CacheTake("d1", 2, "beam")).result is A.Result.CACHE_BUSY
    ask("d0", CachePicked("d0", 4, a.slot, True))
    assert ask("d1", CacheTake("d1", 3, "beam")).result is A.Result.OK
    free = CacheEndpoint({"beam": 4}, CacheKeeper(tower_scene))
    replies = [next(s.msg for s in free.receive(r, CacheReserve(r, 1, "beam"), 0.0) if isinstance(s.msg, CacheReply))
               for r in ("d0", "d1")]
    assert all(r.result is A.Result.OK for r in replies)


@pytest.mark.slow
def test_a_cabin_for_one_assembly_and_four_delivery_robots_is_built(tmp_path):
    """Cabin-12001 turned 1.3 rad at (25, -30) with cache_side east, 1 + 4, seed 8, end to end
    (~25 s): stalled at 3 of 12 before the giver chose its waiting pose at park time (sent to
    three taken ones, 60 s blocked each, it kept the next giver from its station)."""
    from youbotsim.generate import generate, to_yaml
    from youbotsim.trial.runner import TrialConfig, run_trial

    gen = generate("cabin", 12001, {"yaw": 1.3, "offset": (25.0, -30.0)})
    path = tmp_path / "cabin.yaml"
    path.write_text(to_yaml(gen) + "site:\n  cache_side: east\n")
    rec = run_trial(TrialConfig(str(path), 1, 4, seed=8, max_time=2500.0))
    assert rec["success"], rec["failure"]


def test_a_drive_out_of_the_caches_way_still_running_at_the_end_is_closed_as_activities_are(monkeypatch):
    """The trial's end closes a drive out of the cache's way still under way as it closes a
    running activity: t1 the end, reason 'trial ended' (the record had t1 null)."""
    bp = load_blueprint(blueprint_file("stairs"))
    scene = build_team_scene(bp, TeamConfig(n_robots=3))
    ex = TeamExecutor(World(scene, seed=1), bp, A.Team(("youbot0",), ("youbot1", "youbot2"), tuple(scene.cache.center)))
    monkeypatch.setattr(ex, "_among_cache_stations", lambda name: name == "youbot1")
    ex._clear_cache("youbot1", 10.0)  # noqa: SLF001
    rec = ex.aside_of("youbot1")
    assert rec is not None and rec.t1 is None
    ex.close_open(42.0)
    assert ex.aside_of("youbot1") is None
    assert (rec.t1, rec.ok, rec.reason) == (42.0, None, "trial ended")


def test_a_giver_that_reaches_no_waiting_pose_at_the_cell_parks_at_another_cell(monkeypatch):
    """After its handoff a giver tries the receiver's cell's waiting poses first, then its
    own waiting poses at the other cells, nearest first, none beside a robot it believes
    dead (cabin turned by 2.0 rad, 2 + 2, youbot1 dead at 200 s: a giver that stood where it
    stopped after both waits failed kept the other giver from the cell for good)."""
    bp = load_blueprint(blueprint_file("square"))
    scene = build_team_scene(bp, TeamConfig(n_robots=5))
    team = A.Team(("youbot0", "youbot1", "youbot2"), ("youbot3", "youbot4"), tuple(scene.cache.center))
    ex = TeamExecutor(World(scene, seed=1), bp, team)
    here = ex.layout.homes["youbot0"][:2]
    monkeypatch.setattr(ex, "_fix_xy", lambda name, of=None: here)
    monkeypatch.setattr(ex, "_dead_xy", lambda name: [])
    at_cell = ex._wait_poses("youbot3", "youbot0")  # noqa: SLF001
    poses = ex._park_poses("youbot3", "youbot0")  # noqa: SLF001
    others = [ex.layout.waits[("youbot3", a)] for a in ("youbot1", "youbot2")]
    assert poses[:len(at_cell)] == at_cell and sorted(poses[len(at_cell):]) == sorted(others)
    far = poses[len(at_cell):]
    assert math.dist(far[0][:2], here) <= math.dist(far[1][:2], here)
    monkeypatch.setattr(ex, "_dead_xy", lambda name: [far[0][:2]])
    assert ex._park_poses("youbot3", "youbot0") == at_cell + [far[1]]  # noqa: SLF001
