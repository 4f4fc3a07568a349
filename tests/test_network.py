"""Tests of the simulated message bus."""

from __future__ import annotations

import numpy as np
import pytest

from youbotsim.errors import ConfigError
from youbotsim.physics.network import BernoulliLoss, ConstantLatency, Network, UniformLatency


def _net(**kw) -> Network:
    n = Network(np.random.default_rng(0), **kw)
    for name in ("a", "b", "c"):
        n.register(name)
    return n


def test_unicast_is_due_after_the_latency():
    n = _net(latency=ConstantLatency(0.5))
    n.send("a", "b", "hi", now=1.0)
    assert n.deliver(1.4) == []
    (env,) = n.deliver(1.5)
    assert (env.sender, env.to, env.msg, env.sent, env.due) == ("a", "b", "hi", 1.0, 1.5)


def test_broadcast_reaches_everyone_but_the_sender_and_topics_only_subscribers():
    n = _net()
    n.send("a", None, "all", now=0.0)
    assert sorted(e.to for e in n.deliver(0.0)) == ["b", "c"]
    n.subscribe("c", "supply")
    n.send("a", None, "only c", now=0.0, topic="supply")
    assert [e.to for e in n.deliver(0.0)] == ["c"]


def test_same_time_messages_keep_send_order():
    n = _net()
    for i in range(5):
        n.send("a", "b", i, now=0.0)
    assert [e.msg for e in n.deliver(0.0)] == list(range(5))


def test_loss_drops_about_p_and_down_endpoints_are_silent():
    n = _net(loss=BernoulliLoss(0.3))
    for _ in range(2000):
        n.send("a", "b", 0, now=0.0)
    got = len(n.deliver(0.0))
    assert 1300 < got < 1500 and n.stats.lost == 2000 - got
    n2 = _net()
    n2.set_down("b")
    n2.send("b", "a", 0, now=0.0)
    n2.send("a", "b", 0, now=0.0)
    assert n2.deliver(1.0) == [] and n2.stats.dropped_down == 1


def test_same_seed_same_traffic():
    def trace(seed):
        n = Network(np.random.default_rng(seed), latency=UniformLatency(0.0, 1.0), loss=BernoulliLoss(0.2))
        for name in "ab":
            n.register(name)
        for i in range(50):
            n.send("a", "b", i, now=0.1 * i)
        return [(e.msg, e.due) for e in n.deliver(100.0)]

    assert trace(4) == trace(4) != trace(5)


def test_bad_arguments_are_config_errors():
    with pytest.raises(ConfigError):
        UniformLatency(1.0, 0.5)
    with pytest.raises(ConfigError):
        BernoulliLoss(1.5)
    n = _net()
    with pytest.raises(ConfigError):
        n.send("a", "zz", 0, now=0.0)
    with pytest.raises(ConfigError):
        n.register("a")
