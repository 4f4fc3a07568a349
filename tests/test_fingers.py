"""The fingers' room (site/fingers.py): parts whose closed fingers would strike a neighbour, and
parts side by side with no room for the second to be lowered."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import blueprint_file

from youbotsim.blueprint import load_blueprint
from youbotsim.errors import BlueprintError
from youbotsim.site.fingers import FINGER_DEPTH, SIDE_GAP_MIN, finger_problems, side_problems
from youbotsim.site.reach import ReachRobot
from youbotsim.trial.deploy import check_deployable

HEAD = """name: t
part_types:
  blue_cube: {model: cube_blue.xml, size: [0.04, 0.04, 0.04], tau: 20.0, supply: 4, grip_width: 0.04}
parts:
"""


def _bp(tmp_path: Path, parts: str):
    f = tmp_path / "bp.yaml"
    f.write_text(HEAD + parts)
    return load_blueprint(f), str(f)


def test_cubes_touching_across_the_fingers_block_each_other(tmp_path: Path) -> None:
    bp, f = _bp(tmp_path, "  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n"
                          "  - {id: b, type: blue_cube, position: [0, 0.04, 0.02]}\n")
    probs = finger_problems(bp)
    assert {(p.part, p.blocker, p.mutual) for p in probs} == {("a", "b", True), ("b", "a", True)}
    with pytest.raises(BlueprintError) as e:
        check_deployable(bp, f, ReachRobot.default())
    assert e.value.field == "position" and "fingers would strike" in str(e.value) and f in str(e.value)


def test_cubes_touching_along_the_fingers_are_fine(tmp_path: Path) -> None:
    bp, _ = _bp(tmp_path, "  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n"
                          "  - {id: b, type: blue_cube, position: [0.04, 0, 0.02]}\n"
                          "  - {id: c, type: blue_cube, position: [0, 0, 0.06], depends_on: [a]}\n")
    assert finger_problems(bp) == []  # side by side along x, and stacked (side_problems refuses a, b)


@pytest.mark.parametrize("gap, blocked", [(FINGER_DEPTH + 0.002, False), (FINGER_DEPTH - 0.003, True)])
def test_the_gap_the_fingers_need(tmp_path: Path, gap: float, blocked: bool) -> None:
    bp, _ = _bp(tmp_path, "  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n"
                          f"  - {{id: b, type: blue_cube, position: [0, {0.04 + gap}, 0.02]}}\n")
    assert bool(finger_problems(bp)) == blocked


def test_a_neighbour_that_must_come_after_is_no_problem(tmp_path: Path) -> None:
    # b overhangs a's finger side from above (on c); a's fingers reach b, b's do not reach a
    parts = ("  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n"
             "  - {id: c, type: blue_cube, position: [0, 0.065, 0.02]}\n"
             "  - {id: b, type: blue_cube, position: [0, 0.05, 0.06], depends_on: [c]}\n")
    bp, _ = _bp(tmp_path, parts)
    probs = finger_problems(bp)
    assert [(p.part, p.blocker, p.mutual) for p in probs] == [("a", "b", False)]
    assert "reach_first of b" in probs[0].reason
    bp2, _ = _bp(tmp_path, parts.replace("depends_on: [c]", "depends_on: [c], reach_first: [a]"))
    assert finger_problems(bp2) == []


@pytest.mark.parametrize("name", ["square", "tower", "stairs"])
def test_the_shipped_blueprints_have_room(name: str) -> None:
    assert finger_problems(load_blueprint(blueprint_file(name))) == []
    assert side_problems(load_blueprint(blueprint_file(name))) == []


def test_parts_touching_side_by_side_are_refused(tmp_path: Path) -> None:
    # the pyramid of generate --seed 12304 --gap 0 toppled at 1 + 3 seed 2 this way (module doc)
    bp, f = _bp(tmp_path, "  - {id: a, type: blue_cube, position: [0, 0, 0.02], yaw: 0.651}\n"
                          "  - {id: b, type: blue_cube, position: [0.03182, 0.024239, 0.02], yaw: 0.651}\n")
    [prob] = side_problems(bp)
    assert (prob.part, prob.neighbour) == ("a", "b") and abs(prob.gap) < 1e-5
    with pytest.raises(BlueprintError) as e:
        check_deployable(bp, f, ReachRobot.default())
    assert (e.value.part, e.value.field) == ("a", "position")
    assert "side by side" in str(e.value) and "leave a gap of 1 mm" in str(e.value)


@pytest.mark.parametrize("gap, blocked", [(0.0, True), (0.0005, True), (SIDE_GAP_MIN, False), (0.002, False)])
def test_the_gap_a_part_needs_to_be_lowered(tmp_path: Path, gap: float, blocked: bool) -> None:
    bp, _ = _bp(tmp_path, "  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n"
                          f"  - {{id: b, type: blue_cube, position: [{0.04 + gap}, 0, 0.02]}}\n")
    assert bool(side_problems(bp)) == blocked


def test_stacked_or_at_other_heights_is_not_side_by_side(tmp_path: Path) -> None:
    # b on a, 10 mm over towards c; b's footprint touches c's, but c stands a level lower
    bp, _ = _bp(tmp_path, "  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n"
                          "  - {id: b, type: blue_cube, position: [0.01, 0, 0.06], depends_on: [a]}\n"
                          "  - {id: c, type: blue_cube, position: [0.05, 0, 0.02]}\n")
    assert side_problems(bp) == []


def test_the_finger_slab_is_the_robot_models() -> None:
    """site/fingers.py restates the fingers' collision boxes of models/youbot/youbot.xml."""
    import mujoco

    from youbotsim.physics import robot as R
    from youbotsim.site import fingers as F

    m = R.load_robot_spec().compile()

    def geom(name: str):
        g = m.geom(name)
        return g.pos.copy(), g.size.copy()

    pad_pos, pad_size = geom("finger_pad_l")
    box_pos, box_size = geom("finger_l_collision")
    assert int(m.geom("finger_pad_l").type[0]) == int(mujoco.mjtGeom.mjGEOM_BOX)
    assert 2 * pad_size[1] + 2 * box_size[1] == pytest.approx(F.FINGER_DEPTH)
    assert pad_size[0] == pytest.approx(F.FINGER_HALF_WIDTH) and box_size[0] == pytest.approx(F.FINGER_HALF_WIDTH)
    pinch = pad_pos[2]  # the pads' centre is the tool point
    assert box_pos[2] + box_size[2] - pinch == pytest.approx(F.FINGERTIP_BELOW)
    assert pinch - (box_pos[2] - box_size[2]) == pytest.approx(F.FINGER_ROOT_ABOVE)


@pytest.mark.slow
def test_a_touching_pyramid_run_past_the_check_topples(monkeypatch) -> None:
    """What the refusal spares a trial (~18 s): the cubes touching, 1 + 3, seed 2 (module doc)."""
    import youbotsim.trial.deploy as deploy
    from youbotsim.generate.generate import generate
    import youbotsim.generate.shapes as shapes
    from youbotsim.trial.runner import TrialConfig, run_trial

    monkeypatch.setattr(shapes, "SIDE_GAP_MIN", 0.0)  # the generator refuses such a gap too
    bp = generate("pyramid", 12304, {"gap": 0.0, "base": 4}).blueprint
    assert side_problems(bp)
    monkeypatch.setattr(deploy, "side_problems", lambda *a, **k: [])
    rec = run_trial(TrialConfig(bp, 1, 3, seed=2, max_time=2500.0))
    assert not rec["success"] and not rec["structure_standing"]
    assert sum(not p["standing"] for p in rec["parts"]) >= 3
