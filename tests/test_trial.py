"""Tests of one trial: parsing, configuration, and end-to-end physics trials.

The end-to-end trials are long physics runs. Measured on this machine: the square 1+1 about
10-15 s wall (about 310 s simulated); the square with an outage about 15 s; the tower 2+2 about
60 s CPU (about 820 s simulated) and its variants alike, two per test for determinism: those
are marked slow.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import blueprint_file

from youbotsim.errors import ConfigError
from youbotsim.scheduling.supply import SupplyEvent, SupplyTrigger
from youbotsim.trial.record import comparable
from youbotsim.trial.runner import (
    Failure,
    TrialConfig,
    parse_failure,
    parse_supply,
    resolve_parameters,
    role_params,
    run_trial,
)

SQUARE = str(blueprint_file("square"))
TOWER = str(blueprint_file("tower"))
STAIRS = str(blueprint_file("stairs"))


# ------------------------------------------------------------------ parsing and config
def test_parse_supply_events():
    rules = parse_supply("red_cube:out_after_first_placed,return+180")
    assert rules == [SupplyEvent(0.0, "red_cube", 0, SupplyTrigger.FIRST_PLACED),
                     SupplyEvent(180.0, "red_cube", None, SupplyTrigger.AFTER_OUT)]
    assert rules == [SupplyEvent.after_first_placed("red_cube"), SupplyEvent.after_out(180.0, "red_cube")]
    assert parse_supply("beam:out@10,2@30.5,return@60") == [
        SupplyEvent(10.0, "beam", 0), SupplyEvent(30.5, "beam", 2), SupplyEvent(60.0, "beam", None),
    ]
    assert [r.describe() for r in rules] == ["red_cube:out_after_first_placed", "red_cube:return+180"]
    assert [r.describe() for r in parse_supply("beam:out@10,2@30.5,3+5")] == ["beam:out@10", "beam:2@30.5", "beam:3+5"]


@pytest.mark.parametrize("kwargs", [dict(time=-1.0), dict(time=float("nan")), dict(count=-1), dict(count=1.5),
                                    dict(part_type=""), dict(trigger="soon")])
def test_supply_events_check_their_fields(kwargs):
    args = dict(time=1.0, part_type="beam", count=0, trigger="time") | kwargs
    with pytest.raises(ConfigError) as err:
        SupplyEvent(**args)
    assert err.value.key == next(iter(kwargs))


@pytest.mark.parametrize("text", ["red_cube", "red_cube:", ":out@1", "beam:out@-1", "beam:soon", "beam:out@x"])
def test_parse_supply_rejects_bad_syntax(text):
    with pytest.raises(ConfigError):
        parse_supply(text)


def test_parse_supply_checks_the_type_against_the_blueprint():
    from youbotsim.blueprint import load_blueprint

    with pytest.raises(ConfigError, match="not a part type"):
        parse_supply("red_cube:out@1", load_blueprint(SQUARE))


def test_parse_failure():
    assert parse_failure("youbot3@120") == Failure("youbot3", 120.0)
    assert parse_failure("2@1.5", ("youbot0", "youbot1", "youbot2")) == Failure("youbot2", 1.5)
    assert Failure("youbot3", 120.0).describe() == "youbot3@120"
    with pytest.raises(ConfigError):
        Failure("youbot3", -1.0)
    for bad in ("youbot3", "youbot3@", "@4", "youbot1@-2", "youbot1@nan"):
        with pytest.raises(ConfigError):
            parse_failure(bad)
    with pytest.raises(ConfigError, match="not a robot"):
        parse_failure("youbot9@1", ("youbot0", "youbot1"))


def test_config_validation_and_overrides():
    with pytest.raises(ConfigError):
        TrialConfig(SQUARE, n_assembly=0)
    with pytest.raises(ConfigError):
        TrialConfig(SQUARE, max_time=-1.0)
    cfg = TrialConfig(SQUARE, overrides=(("grip_force", "3"), ("network.latency_s", "0.1"),
                                         ("agent.failure_timeout", "8"), ("trial.stall_timeout", "50")))
    skills, world, agent, trial = resolve_parameters(cfg)
    assert skills.grip_force == 3.0 and world.network.latency_s == 0.1
    assert agent.failure_timeout == 8.0 and trial.stall_timeout == 50.0
    for bad in (("nope", "1"), ("agent.nope", "1"), ("trial.seed", "3"), ("grip_force", "x")):
        with pytest.raises(ConfigError):
            resolve_parameters(TrialConfig(SQUARE, overrides=(bad,)))


def test_role_overrides_reach_only_that_roles_robots():
    from youbotsim.physics.scene import TeamConfig, build_team_scene
    from youbotsim.executor.team import TeamExecutor
    from youbotsim.physics.world import World
    from youbotsim.team import agents as A
    from youbotsim.blueprint import load_blueprint

    cfg = TrialConfig(SQUARE, 1, 2, overrides=(("arm_speed_scale", "0.6"), ("assembly.arm_speed_scale", "0.3"),
                                               ("delivery.grip_force", "4")))
    skills, *_ = resolve_parameters(cfg)
    roles = role_params(cfg, skills)
    assert skills.arm_speed_scale == 0.6
    assert roles["assembly"].arm_speed_scale == 0.3 and roles["assembly"].grip_force == skills.grip_force
    assert roles["delivery"].arm_speed_scale == 0.6 and roles["delivery"].grip_force == 4.0
    bp = load_blueprint(SQUARE)
    world = World(build_team_scene(bp, TeamConfig(n_robots=3)), seed=0)
    ex = TeamExecutor(world, bp, A.Team(("youbot0",), ("youbot1", "youbot2"), (0.0, -1.5)), params=skills,
                      role_params=roles)
    assert ex.contexts["youbot0"].params.arm_speed_scale == 0.3
    assert [ex.contexts[n].params.grip_force for n in ("youbot1", "youbot2")] == [4.0, 4.0]
    for bad, key in ((("assembly.nope", "1"), "assembly.nope"), (("delivery.grip_force", "x"), "delivery.grip_force"),
                     (("assembly.network.latency_s", "1"), "assembly.network.latency_s")):
        with pytest.raises(ConfigError) as err:
            resolve_parameters(TrialConfig(SQUARE, overrides=(bad,)))
        assert err.value.key == key


# ------------------------------------------------------------------ end to end (physics)
def _check_complete(rec, n_parts):
    assert rec["success"], rec["failure"]
    assert rec["failure"] is None and rec["structure_standing"]
    assert len(rec["parts"]) == n_parts
    for p in rec["parts"]:
        assert p["placed_at"] is not None and p["standing"]
        assert p["position_error_m"] <= 0.02 and p["angle_error_rad"] <= 0.1745
    assert rec["runtime_s"] == max(p["placed_at"] for p in rec["parts"])
    for r in rec["robots"]:
        assert 0.0 < r["utilization"] <= 1.0
    h = rec["handoffs"]
    assert h["successes"] >= n_parts and h["attempts"] >= h["successes"]


def _check_stopped_dead(rec, robot, t):
    """``robot`` stopped at ``t`` [s] and started nothing after it."""
    dead = next(r for r in rec["robots"] if r["name"] == robot)
    assert dead["failed_at"] == pytest.approx(t, abs=0.05)
    assert all(a["t0"] <= t + 0.05 for a in rec["activity_log"][robot])


def test_square_one_plus_one_completes(tmp_path):
    rec = run_trial(TrialConfig(SQUARE, 1, 1, seed=0), tmp_path)
    _check_complete(rec, 4)
    assert (tmp_path / "record.json").exists()
    roles = {r["name"]: r["role"] for r in rec["robots"]}
    assert roles == {"youbot0": "assembly", "youbot1": "delivery"}
    # every placement by the assembly robot, every part a different cache part
    assert {p["placed_by"] for p in rec["parts"]} == {"youbot0"}
    assert len({p["body"] for p in rec["parts"]}) == 4
    kinds = {a["kind"] for a in rec["activity_log"]["youbot1"]}
    assert {"travel:cache", "fetch", "travel:assembly", "handoff:give"} <= kinds


def test_square_supply_outage_waits_and_resumes():
    """Algorithms 2 and 3 on the physics: beams run out after the first placement and return
    60 s later; nobody fetches in between, and the square still completes."""
    rules = tuple(parse_supply("beam:out_after_first_placed,return+60"))
    rec = run_trial(TrialConfig(SQUARE, 1, 1, seed=0, supply=rules))
    _check_complete(rec, 4)
    (out, back) = rec["supply_log"]
    assert out["available"] == 0 and back["available"] >= 1  # what is still in the cache
    assert back["t"] == pytest.approx(out["t"] + 60.0, abs=0.05)
    fetches = [a["t0"] for a in rec["activity_log"]["youbot1"] if a["kind"] == "fetch"]
    assert not [t for t in fetches if out["t"] + 3.0 < t < back["t"]]  # (3 s: messages in flight)
    # a part fetched before the outage may still be placed during it, the rest come after
    assert sorted(p["placed_at"] for p in rec["parts"])[2] > back["t"]


def test_same_seed_same_record():
    cfg = TrialConfig(SQUARE, 1, 1, seed=5, max_time=90.0)
    a, b = run_trial(cfg), run_trial(cfg)
    assert comparable(a) == comparable(b)
    assert a["failure"].startswith("time limit")  # a short run: a recorded failure, not a hang


def test_stall_watchdog_ends_a_trial_without_supply(monkeypatch):
    # no beams in stock at all: refused up front (nothing could be placed) ...
    cfg = TrialConfig(SQUARE, 1, 1, seed=0, supply=(SupplyEvent.at(0.0, "beam", 0),), stall_timeout=20.0)
    with pytest.raises(ConfigError, match="from the start for good"):
        run_trial(cfg)
    # ... and past that check, the watchdog ends it as a failure: the watchdog's own test
    import youbotsim.trial.loop as loop

    monkeypatch.setattr(loop, "check_supply", lambda *a, **k: None)
    rec = run_trial(cfg)  # the beams out for good while the cache holds them: ends at once
    assert not rec["success"] and "beam out of stock for good since 0 s" in rec["failure"], rec["failure"]
    assert "cannot be completed" in rec["failure"] and rec["runtime_s"] < 1.0
    monkeypatch.setattr(loop.Trial, "_locked_in_cache", lambda self: None)
    trial = loop.Trial(cfg)  # the stall watchdog itself
    rec = trial.run().to_dict()
    assert not rec["success"] and rec["failure"].startswith("stalled")
    # 20 s plus the drives the square's site allows for, and no longer
    assert trial.stall_window == pytest.approx(20.0 + trial.drive_allowance)
    assert trial.stall_window < rec["runtime_s"] < trial.stall_window + 1.0


def _cubes_blueprint(tmp_path: Path, positions: list[tuple[float, float]]) -> str:
    """A blueprint file of single blue cubes on the floor at ``positions`` (x, y) [m]."""
    lines = ["name: far-cubes", "part_types:", "  blue_cube:", "    model: cube_blue.xml",
             "    size: [0.04, 0.04, 0.04]", "    tau: 20.0", f"    supply: {len(positions)}",
             "    grip_width: 0.04", "parts:"]
    lines += [f"  - {{id: c{i}, type: blue_cube, position: [{x}, {y}, 0.02]}}" for i, (x, y) in enumerate(positions)]
    path = tmp_path / "far.yaml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_the_stall_watchdog_allows_for_the_drives_across_the_site(tmp_path: Path):
    # Two cubes 269 m apart: the one cache lies between them, ~190 m from each. Before the
    # watchdog allowed for the drives, this 1 + 1 trial was called stalled at t = 300 s while
    # its delivery robot was still on its way to the assembly robot with the first cube.
    import youbotsim.trial.loop as loop

    far = loop.Trial(TrialConfig(_cubes_blueprint(tmp_path, [(-95.0, -95.0), (95.0, 95.0)]), 1, 1, seed=0))
    (x0, y0), (x1, y1) = far.executor.site.extent()
    diagonal = ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5
    assert diagonal > 269.0
    speed = far.parameters.skills.base_speed
    # a delivery robot's round trip to the cache and the assembly robot's drive to the other
    # structure and back home come one after the other: four drives across the site, and more
    # for detours
    assert far.drive_allowance > 4.0 * diagonal / speed
    assert far.stall_window == pytest.approx(300.0 + far.drive_allowance)
    # slower robots take longer: the allowance follows the slowest role's speed cap
    slow = loop.Trial(TrialConfig(far.blueprint_file, 1, 1, seed=0, overrides=(("delivery.base_speed", 0.25),)))
    assert slow.drive_allowance == pytest.approx(2.0 * far.drive_allowance)
    # a compact site keeps the watchdog near its stall_timeout
    square = loop.Trial(TrialConfig(SQUARE, 1, 1, seed=0))
    assert 0.0 < square.drive_allowance < 0.05 * far.drive_allowance


@pytest.mark.slow
def test_two_cubes_far_apart_are_built_not_called_stalled(tmp_path: Path):
    # ~30 s CPU: 1631 s simulated, most of it driving; the first cube counts as placed at 1572 s
    rec = run_trial(TrialConfig(_cubes_blueprint(tmp_path, [(-95.0, -95.0), (95.0, 95.0)]), 1, 1, seed=0,
                                max_time=4000.0))
    assert rec["success"], rec["failure"]
    gaps = sorted(p["placed_at"] for p in rec["parts"])
    assert gaps[0] > 300.0 or gaps[1] - gaps[0] > 300.0  # longer than the old fixed watchdog


def test_a_type_out_for_good_while_the_structure_needs_it_ends_the_trial_at_once():
    # beams out for good at 10 s, no return: three of the square's beams are locked in the
    # cache (the fourth was on its way out), so the trial ends then with why, instead of
    # stalling 300 s (an outage with a return to come waits: the supply outage test above)
    rec = run_trial(TrialConfig(SQUARE, 1, 1, seed=0, supply=tuple(parse_supply("beam:out@10"))))
    assert not rec["success"] and rec["runtime_s"] == pytest.approx(10.0, abs=0.05)
    assert rec["failure"].startswith("beam out of stock for good since 10 s (no return to come), with 3 of its parts "
                                     "left in the cache and 0 spare: the structure cannot be completed"), rec["failure"]




@pytest.mark.slow
def test_tower_two_plus_two_completes():
    # seed 1 (seeds 1 and 2 complete at the default parameters; seed 0 places all 12 but one
    # beam lands 3.2 cm off, so the structure is judged not standing: a physics outcome, and
    # why Table II's success rate is measured over 8 trials rather than asserted here)
    _check_complete(run_trial(TrialConfig(TOWER, 2, 2, seed=1)), 12)


@pytest.mark.slow
def test_tower_completes_when_a_delivery_robot_fails():
    # seed 1: youbot3 dies at 150 s holding a beam; the cache's two spare beams make up for it
    rec = run_trial(TrialConfig(TOWER, 2, 2, seed=1, failures=(("youbot3", 150.0),)))
    _check_complete(rec, 12)
    _check_stopped_dead(rec, "youbot3", 150.0)


@pytest.mark.slow
def test_stairs_red_outage_places_blues_first_and_completes_after_resupply():
    # the cubes are handed over on the floor (a 40 mm cube has room for one gripper)
    rules = tuple(parse_supply("red_cube:out_after_first_placed,return+150"))
    rec = run_trial(TrialConfig(STAIRS, 1, 1, seed=0, supply=rules))
    _check_complete(rec, 6)
    placed = {p["id"]: p["placed_at"] for p in rec["parts"]}
    types = {p["id"]: p["type"] for p in rec["parts"]}
    reds = sorted(t for p, t in placed.items() if types[p] == "red_cube")
    blues = [t for p, t in placed.items() if types[p] == "blue_cube"]
    assert max(blues) < reds[1]  # every blue before the remaining reds
    t_return = next(e["t"] for e in rec["supply_log"] if e["rule"].endswith("return+150"))
    assert reds[1] > t_return
    assert all(h["on_floor"] for h in rec["handoffs"]["list"])


@pytest.mark.slow
def test_tower_three_plus_two_completes():
    _check_complete(run_trial(TrialConfig(TOWER, 3, 2, seed=0)), 12)


# The tower without its top layer (10 beams): a quicker team check than the full tower (layer 5
# needs the place skill's high-layer approach); everything else about the team is the same.
@pytest.fixture(scope="module")
def tower5(tmp_path_factory) -> str:
    import yaml

    d = yaml.safe_load(Path(TOWER).read_text())
    d["name"] = "tower5"
    d["parts"] = [p for p in d["parts"] if not p["id"].startswith("l5_")]
    d["part_types"]["beam"]["supply"] = len(d["parts"]) + 2  # two spares, as the tower's cache
    for p in d["parts"]:
        p["type"] = "beam"
    path = tmp_path_factory.mktemp("bp") / "tower5.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return str(path)


@pytest.mark.slow
def test_five_layer_tower_two_plus_two_completes(tower5):
    _check_complete(run_trial(TrialConfig(tower5, 2, 2, seed=0)), 10)


@pytest.mark.slow
def test_five_layer_tower_completes_when_a_delivery_robot_fails(tower5):
    # seed 1: youbot3 freezes at the east giver station: the handoffs move to the cell turned
    # by 90 deg and the other delivery robot waits behind that cell's giver station
    rec = run_trial(TrialConfig(tower5, 2, 2, seed=1, failures=(("youbot3", 150.0),)))
    _check_complete(rec, 10)
    _check_stopped_dead(rec, "youbot3", 150.0)


@pytest.mark.slow
def test_five_layer_tower_three_plus_two_completes(tower5):
    _check_complete(run_trial(TrialConfig(tower5, 3, 2, seed=0)), 10)


@pytest.mark.slow
def test_tower_record_is_deterministic():
    cfg = TrialConfig(TOWER, 2, 2, seed=2, max_time=300.0)
    assert comparable(run_trial(cfg)) == comparable(run_trial(cfg))


@pytest.mark.slow
def test_tower_one_plus_three_with_the_calibration_completes(repo_root):
    # three givers queue at one cell; one whose waiting pose is blocked tries the others
    # (seed 8000 stalled at 5 of 12 before); the calibration's per-role speeds end to end
    from youbotsim.experiments.runner import load_calibration

    cal = load_calibration(repo_root / "experiments" / "calibration.yaml", "on_demand")
    rec = run_trial(TrialConfig(TOWER, 1, 3, seed=8000, overrides=cal))
    _check_complete(rec, 12)
    assert rec["parameters"]["overrides"]["delivery.base_speed"] == dict(cal)["delivery.base_speed"]
    assert rec["parameters"]["role_skills"]["delivery"]["base_speed"] == float(dict(cal)["delivery.base_speed"])
    assert rec["parameters"]["role_skills"]["assembly"]["arm_speed_scale"] == float(dict(cal)["assembly.arm_speed_scale"])


@pytest.mark.slow
def test_a_lossy_network_ends_in_a_record_not_a_crash():
    # 20 % of the messages lost: the giver's word of which part it brings can be lost, and
    # the receiver then learns the part's name from the giver's offers (each carries it);
    # before, it placed a part it called "unknown/" and the record's ground truth raised
    rec = run_trial(TrialConfig(SQUARE, 1, 1, seed=0, overrides=(("network.loss", 0.2),)))
    assert rec["messages"]["lost"] > 0
    _check_complete(rec, 4)
    assert rec["handoffs"]["successes"] == rec["handoffs"]["attempts"] == 4
    assert all(h["part"].startswith("beam_") for h in rec["handoffs"]["list"])


@pytest.mark.slow
def test_30_percent_loss_still_builds_the_square():
    # the session-7 probe's stall: the receiver's one grasp report lost, it pulled on the
    # beam after release_timeout while the giver still held it, the beam fell and the giver
    # offered it on for good (0 of 4 placed). The receiver now reports again while the
    # giver's offers keep coming, and waits for the release from its latest report.
    rec = run_trial(TrialConfig(SQUARE, 1, 1, seed=0, overrides=(("network.loss", 0.3),)))
    assert rec["messages"]["lost"] > 0.25 * rec["messages"]["sent"]
    _check_complete(rec, 4)
    assert rec["handoffs"]["successes"] == rec["handoffs"]["attempts"] == 4


@pytest.mark.slow
def test_three_delivery_robots_keep_out_of_each_others_way():
    # stairs 1 + 3 with the sweeps' protocol and speeds (fetch_first, sweep team seed 977's
    # trial): a delivery robot that fetched a cube no cell was ready for stood idle at the
    # cache for minutes, blocking the slots beside it (the others asked the cache every 3 s),
    # and a giver parked into a waiting pose another robot waited at (blocked 60 s, twice),
    # which kept the next giver from its station: 915.5 s, against 606.3 s with one
    # delivery robot. Now the idle one drives to the waiting poses and the giver parks at a
    # free one first: the assembly robot never waits 20 s for a part after its first one.
    speeds = (("agent.delivery", "fetch_first"), ("arm_speed_scale", "0.5"), ("assembly.arm_speed_scale", "0.11"),
              ("assembly.approach_speed_scale", "0.1"), ("delivery.arm_speed_scale", "1.0"),
              ("delivery.approach_speed_scale", "0.6"), ("delivery.base_speed", "0.8"))
    rec = run_trial(TrialConfig(STAIRS, 1, 3, seed=2977, overrides=speeds))
    _check_complete(rec, 6)
    acts = rec["activity_log"]["youbot0"]
    first = next(i for i, a in enumerate(acts) if a["kind"] == "handoff:take")
    gaps = [b["t0"] - a["t1"] for a, b in zip(acts[first:], acts[first + 1:])]
    assert max(gaps) < 20.0, gaps
    parks = [t1 - t0 for r in ("youbot1", "youbot2", "youbot3") for a in rec["activity_log"][r]
             for (lab, t0, t1, _st) in a["phases"] if lab == "park"]
    assert parks and max(parks) < 30.0, parks
    assert rec["runtime_s"] < 700.0


def test_a_structure_out_of_a_tight_tolerance_says_by_how_much():
    """The square built with trial.position_tolerance 0.5 mm: its parts stand 1-3 mm off, and the
    failure says how far and what the tolerances are (it said only 'out of tolerance', which a
    new user read as parts fallen over)."""
    rec = run_trial(TrialConfig(SQUARE, 1, 1, seed=0, overrides=(("trial.position_tolerance", "0.0005"),)))
    assert rec["failure"].startswith("structure not standing: ") and "out of tolerance (largest " in rec["failure"]
    assert "from their blueprint poses; trial.position_tolerance 0.5 mm, trial.angle_tolerance 10 deg)" in rec["failure"]
    assert all(p["placed_at"] is not None for p in rec["parts"])  # built, just not within 0.5 mm


def test_the_watchdog_ends_a_trial_whose_parts_are_left_in_dead_grippers(monkeypatch):
    """A dead robot's fingers holding a part (and no live robot's) leave too few parts of its
    type: the trial ends LOST_FOR after it was first seen, naming the type and the part (a
    4-layer cabin without spares, 2 + 2, a delivery robot dead with a beam: the others stood
    idle 400 s until the stall watchdog); a part a live robot also touches is not lost, and
    spares enough keep it going."""
    from types import SimpleNamespace

    from _blueprints import make_blueprint

    from youbotsim.trial import loop

    bp = make_blueprint([("a", "beam", (), ()), ("b", "beam", (), ())], {"beam": 1.0})
    fingers = {"r0": set(), "r1": {"beam_01/"}, "r2": set()}
    slots = [SimpleNamespace(part_name=f"beam_0{k}/", type_name="beam") for k in range(2)]
    trial = object.__new__(loop.Trial)
    trial.blueprint, trial._type_counts = bp, bp.type_counts()
    trial.executor = SimpleNamespace(team=SimpleNamespace(names=("r0", "r1", "r2")), dead={"r1"},
                                     placements={}, slots=SimpleNamespace(slots={"beam": slots}))
    trial.world = SimpleNamespace(parts_touching_fingers=lambda r: set(fingers[r]))
    trial.scene = SimpleNamespace(cache=SimpleNamespace(slot_of=lambda n: next(s for s in slots if s.part_name == n)))
    trial._t_lost_check, trial._lost_since = -float("inf"), None
    monkeypatch.setattr(loop.Trial, "_progress", lambda self: "0 of 2 placed")
    assert trial._lost_with_the_dead(100.0) is None  # first seen  # noqa: SLF001
    assert trial._lost_with_the_dead(100.5) is None  # not looked at again yet  # noqa: SLF001
    why = trial._lost_with_the_dead(100.0 + loop.LOST_FOR)  # noqa: SLF001
    assert why is not None and why.startswith("beam: 2 part(s) left to place, 1 not placed") and "beam_01/ held by r1" in why
    fingers["r0"] = {"beam_01/"}  # a live receiver closed on it too: not lost
    trial._t_lost_check, trial._lost_since = -float("inf"), None
    assert trial._lost_with_the_dead(200.0) is None and trial._lost_with_the_dead(300.0) is None  # noqa: SLF001
    fingers["r0"] = set()
    slots.append(SimpleNamespace(part_name="beam_02/", type_name="beam"))  # a spare
    assert trial._lost_with_the_dead(400.0) is None and trial._lost_with_the_dead(500.0) is None  # noqa: SLF001
