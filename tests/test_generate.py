"""The blueprint generator: every kind validates, one seed gives one file, G_p is the support
geometry, G_r follows the reach rule (which gives the shipped stairs none and 5 mm-apart columns four edges), every part
has a free placement station, and the CLI writes files ``youbotsim validate`` accepts."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from youbotsim.blueprint import Pose, load_blueprint, parse_blueprint, support_relations
from youbotsim.cli.main import main
from youbotsim.errors import ConfigError
from youbotsim.generate import KINDS, generate, site_gap, to_yaml
from youbotsim.generate.reach import default_reach_model, palm_edges, reach_first
from youbotsim.site import check_reach

from conftest import blueprint_file


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(KINDS), seed=st.integers(0, 2**31 - 1))
def test_every_generated_blueprint_validates(kind: str, seed: int) -> None:
    gen = generate(kind, seed)
    text = to_yaml(gen)
    bp = parse_blueprint(text, f"{kind}-{seed}.yaml")  # validates fully, geometry included
    assert len(bp) == len(gen.blueprint) > 0
    rests_on, on_ground = support_relations(bp)
    for p in bp.parts:
        assert sorted(p.depends_on) == sorted(rests_on.get(p.id, [])), p.id
        assert p.depends_on or p.id in on_ground
    assert bp.gr_edges() == gen.blueprint.gr_edges()
    assert check_reach(bp) == []
    for t, n in bp.type_counts().items():
        assert bp.part_types[t].supply == n + 1


@pytest.mark.parametrize("kind", ["cabin", "stairs", "row"])
def test_one_seed_one_file(kind: str) -> None:
    a, b = to_yaml(generate(kind, 11)), to_yaml(generate(kind, 11))
    assert a == b
    assert to_yaml(generate(kind, 12)) != a


def test_reach_rule_on_the_shipped_stairs_and_on_close_columns() -> None:
    shipped = load_blueprint(blueprint_file("stairs"))
    bare = dataclasses.replace(shipped, parts=tuple(dataclasses.replace(p, reach_first=()) for p in shipped.parts))
    derived = palm_edges(bare)
    assert reach_first(bare) == derived  # the stations add nothing to the shipped stairs
    assert {v: sorted(us) for v, us in derived.items()} == {p.id: sorted(p.reach_first) for p in shipped if p.reach_first}
    assert derived == {}  # columns 20 mm apart: the palm (5 mm beyond a cube's faces) keeps 15 mm
    # the same stairs with columns 5 mm apart: (c, k) before (c +- 1, k + 1), four edges
    close = dataclasses.replace(bare, parts=tuple(
        dataclasses.replace(p, pose=Pose.from_yaw((0.75 * p.pose.position[0], 0.0, p.pose.position[2]), 0.0))
        for p in bare.parts))
    assert palm_edges(close) == {"s2_top": ["s1_top", "s3_base0"], "s3_base1": ["s2_base"], "s3_top": ["s2_top"]}


def test_log_cabins_need_no_reach_edges_but_stacked_walls_do() -> None:
    assert generate("cabin", 0, {"layers": 6}).blueprint.gr_edges() == []
    wall = generate("wall", 0, {"length": 3, "height": 2, "bond": "stacked", "depth": 1, "gap": 0.008}).blueprint
    # a cube beside a higher one must go first: (c, 0) before (c +- 1, 1)
    assert ("k0_c0" in {u.split("_", 1)[1] for u, _ in wall.gr_edges()})
    for u, v in wall.gr_edges():
        assert wall.part(u).pose.position[2] < wall.part(v).pose.position[2]


def test_turn_and_offset_are_applied() -> None:
    base = generate("cabin", 5, {"layers": 2, "yaw": 0.0, "offset": (0.0, 0.0)}).blueprint
    moved = generate("cabin", 5, {"layers": 2, "yaw": math.pi / 6, "offset": (1.5, 1.0)}).blueprint
    for p, q in zip(base.parts, moved.parts):
        x, y, z = p.pose.position
        c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
        assert q.pose.position == pytest.approx((c * x - s * y + 1.5, s * x + c * y + 1.0, z), abs=1e-6)


def test_site_structures_stay_apart() -> None:
    gen = generate("site", 4, {"structures": 3})
    gap = site_gap(default_reach_model())
    for i, a in enumerate(gen.structures):
        for b in gen.structures[i + 1:]:
            assert math.dist(a.offset, b.offset) > gap
    assert len({p.id.split("_", 1)[0] for p in gen.blueprint.parts}) == 3


def test_bad_options_are_refused() -> None:
    with pytest.raises(ConfigError, match="layers"):
        generate("cabin", 0, {"layers": 0})
    with pytest.raises(ConfigError, match="unknown kind"):
        generate("tower", 0)


@pytest.mark.parametrize("kind", ["wall", "row", "pyramid", "stairs"])
@pytest.mark.parametrize("gap", [0.0, 0.0005, -0.001])
def test_a_gap_that_the_run_would_refuse_is_refused_by_the_generator(kind: str, gap: float) -> None:
    """Parts side by side closer than SIDE_GAP_MIN are refused at run time (fingers.side_problems),
    so the generator does not write such a file; at SIDE_GAP_MIN it writes one that passes."""
    from youbotsim.site.fingers import SIDE_GAP_MIN, side_problems

    with pytest.raises(ConfigError, match="--gap"):
        generate(kind, 0, {"gap": gap})
    assert not side_problems(generate(kind, 0, {"gap": SIDE_GAP_MIN}).blueprint)


def test_cli_writes_a_valid_file(tmp_path, capsys) -> None:
    out = tmp_path / "p.yaml"
    assert main(["generate", "pyramid", "--seed", "3", "--base", "4", "--depth", "2", "--yaw", "0.3",
                 "--offset", "1,-0.5", "--out", str(out)]) == 0
    assert main(["validate", str(out)]) == 0
    assert "20 parts" in capsys.readouterr().out
    assert main(["generate", "stairs", "--seed", "3", "--steps", "9", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--steps" in err[0]


def test_running_bond_walls_leave_out_cubes_that_would_topple() -> None:
    """A full course on a shifted one would have its end cubes on half a cube, their centres
    over the gap: the generator leaves them out, and ``validate --physical`` refuses such a
    part in a blueprint written by hand."""
    from youbotsim.blueprint import check_physical
    from youbotsim.blueprint.stability import unstable_parts

    for seed in range(4):
        bp = generate("wall", seed, {"length": 5, "height": 3, "bond": "running", "depth": 1}).blueprint
        assert unstable_parts(bp) == []
        assert len(bp) == 5 + 4 + 3
        check_physical(bp)


@pytest.mark.parametrize("name", ["x: [1", "a # b", "- dash", "'quoted'", 'say "hi"', "true", "12", "@at"])
def test_a_name_yaml_would_misread_is_written_quoted(tmp_path, capsys, name: str) -> None:
    out = tmp_path / "n.yaml"
    assert main(["generate", "cabin", "--seed", "0", "--name", name, "--out", str(out)]) == 0
    assert load_blueprint(out).name == name
    assert f"blueprint {name!r}" in capsys.readouterr().out


def test_a_shipped_style_name_stays_plain() -> None:
    assert "\nname: cabin-3\n" in to_yaml(generate("cabin", 3))


@pytest.mark.parametrize("name", ["a\nb", "tab\there", "", "   ", "x" * 201])
def test_a_name_that_cannot_be_a_blueprint_name_is_refused_up_front(tmp_path, capsys, name: str) -> None:
    out = tmp_path / "n.yaml"
    assert main(["generate", "cabin", "--seed", "0", "--name", name, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--name" in err[0], err
    assert not out.exists() and list(tmp_path.iterdir()) == []
    with pytest.raises(ConfigError, match="--name"):
        generate("cabin", 0, name=name)


@pytest.mark.parametrize("seed", [-1, 2**32, 1.5, True])
def test_generate_refuses_a_seed_out_of_bounds(seed) -> None:
    with pytest.raises(ConfigError, match="--seed"):
        generate("cabin", seed)


@pytest.mark.parametrize("offset", [(math.nan, 0.0), (0.0, math.inf), (1.0,), "ab"])
def test_generate_refuses_an_offset_that_is_not_two_finite_numbers(offset) -> None:
    with pytest.raises(ConfigError, match="--offset"):
        generate("cabin", 0, {"offset": offset})


@pytest.mark.parametrize("flag", ["--offset", "--offset="])
def test_a_negative_offset_is_taken_with_or_without_equals(tmp_path, flag: str) -> None:
    out = tmp_path / "s.yaml"
    argv = [flag + "-2,1.5"] if flag.endswith("=") else [flag, "-2,1.5"]
    assert main(["generate", "stairs", "--seed", "0", *argv, "--out", str(out)]) == 0
    assert "(-2.000, 1.500) m" in load_blueprint(out).description


@pytest.mark.parametrize("kind, options, flag", [
    ("cabin", {"steps": 3}, "--steps"),
    ("stairs", {"single_top": True}, "--single-top"),
    ("row", {"height": 3}, "--height"),
    ("wall", {"layers": 3}, "--layers"),
    ("site", {"yaw": 1.0}, "--yaw"),
])
def test_an_option_the_kind_does_not_take_is_refused(kind: str, options: dict, flag: str) -> None:
    with pytest.raises(ConfigError, match=f"{flag}: does not apply to {kind}"):
        generate(kind, 3, options)


def test_legs_ask_for_the_legs_variant_and_are_range_checked() -> None:
    gen = generate("mixed", 3, {"legs": 2})
    assert gen.structures[0].shape.params == {"variant": "legs", "layers": gen.structures[0].shape.params["layers"],
                                              "legs": 2}
    with pytest.raises(ConfigError, match="--legs"):
        generate("mixed", 3, {"legs": -2})
    with pytest.raises(ConfigError, match="not to finials"):
        generate("mixed", 3, {"legs": 2, "variant": "finials"})


def test_offset_and_spares_are_refused_naming_their_flag() -> None:
    with pytest.raises(ConfigError, match="--offset: must lie within"):
        generate("cabin", 1, {"offset": (1e9, 0.0)})
    with pytest.raises(ConfigError, match="--spares: must be from 0 to"):
        generate("cabin", 1, {"spares": 10_000_000})


def test_a_shape_too_tall_for_the_arm_is_refused_naming_the_flags_that_shaped_it(capsys, tmp_path) -> None:
    """A cabin of 7 layers always failed with 'generate: generate: 'l6_a': cannot be placed',
    naming no flag (a new user's probe): the refusal names --layers 7, the part and its height."""
    assert main(["generate", "cabin", "--seed", "1", "--layers", "7", "--out", str(tmp_path / "c.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "generate: error: --layers 7: part 'l6_a' (top at z = 0.280 m) cannot be placed" in err[0], err
    assert "generate: generate" not in err[0] and not (tmp_path / "c.yaml").exists()
