"""Skill parameters (youbotsim.skills.params): defaults, ``--set`` parsing and validation."""

from __future__ import annotations

import pytest

from youbotsim.errors import ConfigError
from youbotsim.skills.params import SkillParams, apply_overrides, describe, parse_set_pairs
from youbotsim.physics.world import WorldConfig


def test_defaults_are_valid_and_every_parameter_is_documented() -> None:
    p = SkillParams()
    names = [n for n, _, _ in describe()]
    assert "grip_force" in names and "handoff_position_tolerance" in names
    for name, default, doc in describe():
        assert doc, f"{name} has no documentation"
        assert getattr(p, name) == default


def test_overrides_reach_skills_localization_and_network() -> None:
    pairs = parse_set_pairs(["grip_force=0.5", "handoff_retries=2",
                             "localization.latency_s=0.3", "network.latency_s=1.5"])
    p, w = apply_overrides(pairs)
    assert p.grip_force == 0.5 and p.handoff_retries == 2
    assert w.localization.latency_s == 0.3 and w.network.latency_s == 1.5
    assert WorldConfig().network.latency_s != 1.5  # defaults untouched


@pytest.mark.parametrize(
    "pair, key",
    [
        ("nonsense=1", "nonsense"),
        ("grip_force=abc", "grip_force"),
        ("grip_force=-2", "grip_force"),
        ("grip_force=nan", "grip_force"),
        ("handoff_retries=1.5", "handoff_retries"),
        ("handoff_palm_margin=-0.01", "handoff_palm_margin"),
        ("network.latency_s=-1", "network.latency_s"),
        ("localization.bogus=1", "localization.bogus"),
    ],
)
def test_bad_pairs_name_the_key(pair: str, key: str) -> None:
    with pytest.raises(ConfigError) as err:
        apply_overrides(parse_set_pairs([pair]))
    assert err.value.key == key
    assert key in str(err.value) and "\n" not in str(err.value)


def test_pair_without_equals_sign_is_rejected() -> None:
    with pytest.raises(ConfigError, match="name=value"):
        parse_set_pairs(["grip_force"])


def test_constructor_validates_ranges() -> None:
    with pytest.raises(ConfigError, match="approach_speed_scale"):
        SkillParams(approach_speed_scale=1.5)
