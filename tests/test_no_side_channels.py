"""No side channels: one robot's controller, run against fakes of the others and of the cache
that speak only the messages, does its job with nothing but its observation and its inbox.

The delivery robot ``youbot1`` of the square's 1 + 1 runs its real controller (its agent, its
skills, the executor's plumbing for it). The assembly robot ``youbot0`` is a script that
stands still and speaks the protocol (heartbeats, demand, a slot, a late refusal, the gossip of
every part placed); the cache is a script that answers the cache's messages with the slot it
chose. The executor's other robots' agents and contexts, the real cache and its slots are
replaced by objects that raise if touched, and the world is visible to the controller only
through an allowlist (its clock, the static scene, the network it sends on). The robot must
fetch on demand, bring the part to ``youbot0``'s cell and say so with the part's label, then
return the surplus part into the slot the fake cache names: physically (the beam rests in the
slot), as the test checks from ground truth.
"""

from __future__ import annotations

from conftest import blueprint_file

from youbotsim.blueprint import load_blueprint
from youbotsim.executor.executor import TeamExecutor
from youbotsim.physics.scene import TeamConfig, build_team_scene
from youbotsim.physics.world import World
from youbotsim.team import agents as A
from youbotsim.team.protocol import (
    CACHE,
    CachePicked,
    CacheReply,
    CacheReserve,
    CacheReturned,
    CacheTake,
)

#: what the robot's controller may read of the world (the clock, the static scene, the
#: network it sends its messages on)
WORLD_ALLOWED = frozenset({"t", "scene", "network"})


class Forbidden:
    """Stands in for state the robot must not read: any use raises."""

    def __init__(self, what: str) -> None:
        object.__setattr__(self, "_what", what)

    def __getattr__(self, attr: str):
        raise AssertionError(f"side channel: the robot's controller used {self._what}.{attr}")

    def __getitem__(self, key):
        raise AssertionError(f"side channel: the robot's controller used {self._what}[{key!r}]")

    def __setattr__(self, attr, value):
        raise AssertionError(f"side channel: the robot's controller set {self._what}.{attr}")


class OnlyFor(dict):
    """A per-robot table with ``robot``'s entry only: any other key raises."""

    def __init__(self, what: str, robot: str, value) -> None:
        super().__init__({robot: value})
        self.what, self.robot = what, robot

    def __missing__(self, key):
        raise AssertionError(f"side channel: {self.robot}'s controller read {self.what}[{key!r}]")

    def get(self, key, default=None):
        if key != self.robot:
            raise AssertionError(f"side channel: {self.robot}'s controller read {self.what}[{key!r}]")
        return super().get(key, default)


class WorldView:
    """The world as the controller may see it (:data:`WORLD_ALLOWED`); reads of anything
    else are recorded (and fail the test)."""

    def __init__(self, world: World, leaks: list[str]) -> None:
        self._world, self._leaks = world, leaks

    def __getattr__(self, attr: str):
        if attr not in WORLD_ALLOWED:
            self._leaks.append(attr)
        return getattr(self._world, attr)


class FakeAssembly:
    """``youbot0`` as its messages: heartbeats, a demand for beams, a slot granted to the
    first request; on ``Arrived`` a late refusal and the gossip that every part is placed
    (the delivery robot is then left with a part nobody needs)."""

    def __init__(self, name: str, bp) -> None:
        self.name, self.bp = name, bp
        self.placed: tuple[str, ...] = ()
        self.arrived: list[A.Arrived] = []
        self.requests: list[A.SlotRequest] = []
        self.next_beat = 0.0

    def tick(self, now: float) -> list[A.Send]:
        if now < self.next_beat:
            return []
        self.next_beat = now + 1.0
        mass = 0.0 if self.placed else 1.0
        return [A.Send(None, A.Heartbeat(self.name, "assembly", self.placed)),
                A.Send(None, A.Demand(self.name, (("beam", mass),)))]

    def on_message(self, msg, now: float) -> list[A.Send]:
        if isinstance(msg, A.SlotRequest):
            self.requests.append(msg)
            return [A.Send(msg.sender, A.SlotReply(self.name, msg.req, len(self.requests) == 1))]
        if isinstance(msg, A.Arrived) and not self.arrived:
            self.arrived.append(msg)
            self.placed = tuple(p.id for p in self.bp.parts)
            return [A.Send(None, A.Heartbeat(self.name, "assembly", self.placed)),
                    A.Send(msg.sender, A.SlotReply(self.name, msg.req, False))]
        return []


class FakeCache:
    """The cache as its messages: beams in stock; it hands out the slot ``slot`` for the pick
    and names it again, empty, for the part put back."""

    def __init__(self, slot: str) -> None:
        self.slot = slot
        self.got: list[object] = []
        self.next_status = 0.0
        self.stock = True

    def tick(self, now: float) -> list[A.Send]:
        if now < self.next_status:
            return []
        self.next_status = now + 1.0
        return [A.Send(None, A.SupplyStatus(CACHE, (("beam", self.stock),)))]

    def on_message(self, msg, now: float) -> list[A.Send]:
        self.got.append(msg)
        if isinstance(msg, (CacheReserve, CacheTake)):
            return [A.Send(msg.sender, CacheReply(CACHE, msg.req, A.Result.OK, self.slot, self.slot))]
        if isinstance(msg, (CachePicked, CacheReturned)):
            return [A.Send(msg.sender, CacheReply(CACHE, msg.req, A.Result.OK))]
        return []


def _isolated_delivery_robot():
    """The square's executor with ``youbot1``'s controller only, the rest replaced."""
    bp = load_blueprint(blueprint_file("square"))
    scene = build_team_scene(bp, TeamConfig(n_robots=2))
    world = World(scene, seed=3)
    team = A.Team(("youbot0",), ("youbot1",), tuple(scene.cache.center))
    ex = TeamExecutor(world, bp, team)
    me = "youbot1"
    agent = ex.agents[me]
    ex.agents = OnlyFor("agents", me, agent)
    ex.contexts = OnlyFor("contexts", me, ex.contexts[me])
    ex.clients = OnlyFor("clients", me, ex.clients[me])
    ex.cache = Forbidden("the cache endpoint")
    ex.slots = Forbidden("the cache's slots")
    leaks: list[str] = []
    ex.world = WorldView(world, leaks)
    return bp, scene, world, ex, agent, leaks


def test_a_delivery_robot_does_its_job_from_its_observation_and_inbox_alone():
    bp, scene, world, ex, agent, leaks = _isolated_delivery_robot()
    me = "youbot1"
    slot = min(scene.cache.slots, key=lambda s: s.index).part_name
    asm, cache = FakeAssembly("youbot0", bp), FakeCache(slot)
    net = world.network
    for c in agent.start(world.t):
        ex._apply(me, [c], world.t)
    controller = ex._controller(me)
    log = ex.activity_log[me]
    while world.t < 200.0 and not any(r.kind == "return" and r.t1 is not None for r in log):
        now = world.t
        for env in world.inbox(CACHE):
            for c in cache.on_message(env.msg, now):
                net.send(CACHE, c.to, c.msg, now)
        for env in world.inbox("youbot0"):
            for c in asm.on_message(env.msg, now):
                net.send("youbot0", c.to, c.msg, now)
        for c in cache.tick(now) + asm.tick(now):
            net.send(CACHE if c.msg.sender == CACHE else "youbot0", c.to, c.msg, now)
        world.tick({me: controller})  # youbot0's body has no controller: it stands still
    assert not leaks, sorted(set(leaks))
    kinds = [(r.kind, r.ok) for r in log]
    # on demand: the slot first, then to the cache, the pick, to youbot0's cell
    assert asm.requests and asm.requests[0].part_type == "beam" and not asm.requests[0].holding
    assert kinds[:3] == [("travel:cache", True), ("fetch", True), ("travel:assembly", True)], kinds
    assert asm.arrived and asm.arrived[0].part == slot  # the label the cache gave, over the network
    # the part nobody needs goes back into the slot the cache names, as a real placement
    assert ("travel:return", True) in kinds and kinds[-1] == ("return", True), kinds
    assert any(isinstance(m, CacheTake) for m in cache.got)
    assert any(isinstance(m, CachePicked) and m.out for m in cache.got)
    t_told = world.t + 1.0
    while world.t < t_told and not any(isinstance(m, CacheReturned) for m in cache.got):
        world.tick({me: controller})
        for env in world.inbox(CACHE):
            for c in cache.on_message(env.msg, world.t):
                net.send(CACHE, c.to, c.msg, world.t)
    back = [m for m in cache.got if isinstance(m, CacheReturned)]
    assert back and back[0].ok and back[0].slot == slot and back[0].label == slot
    rest = next(s for s in scene.cache.slots if s.part_name == slot).T_world_part
    pos_err, ang_err = world.placement_error(slot, rest)
    assert pos_err < 0.02 and ang_err < 0.1, (pos_err, ang_err)
    assert agent.holding is None and agent.returned == 1
