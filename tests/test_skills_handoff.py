"""Robot-to-robot handoff (youbotsim.skills.handoff) on the physics, outcomes from ground truth.

Each trial (:func:`youbotsim.skills.scenario.run_handoff`) is a full seeded run with localization
noise and latency and network latency on: the giver picks a beam from the cache and hands it
over; success means the receiver's fingers hold the beam off the floor. About 1.5 s of wall
time per trial. The default run does 3 nominal trials and 3 of each degraded setting; the
``slow`` tests do the issue's 20.

Cube trials (stairs blueprint) hand a 40 mm cube over on the floor: the giver sets it down at
the cell centre, the receiver picks it up (about 1.3 s of wall time each).
"""

from __future__ import annotations

import math
from collections import Counter
from functools import lru_cache

import numpy as np
import pytest

from youbotsim.errors import PlanningError
from youbotsim.skills.arm import grasp_tool_pose, inv
from youbotsim.skills.base import HeldPart
from youbotsim.skills.handoff import (
    PALM_LENGTH,
    HandoffGiver,
    HandoffGrasped,
    HandoffOffer,
    cell_facing,
    handoff_on_floor,
    offer_difference,
)
from youbotsim.skills.params import SkillParams, apply_overrides
from youbotsim.skills.pick import PickedPart
from youbotsim.skills.scenario import HandoffResult, run_handoff

#: the degraded settings of issue #4 §6. The weak grip is the receiver's (the paper's second
#: failure: the assembly robot's loose grip); it holds at 0.1 N and drops the beam below 0.08 N.
WEAK_GRIP = {"receiver.grip_force": "0.05"}  #: [N] per pad, down from 10
LONG_LATENCY = {"network.latency_s": "2.0", "network.jitter_s": "0.5"}  #: [s], up from 0.02 + 0.02


#: the cube of the stairs blueprint
CUBE = ("stairs", "blue_cube")


@lru_cache(maxsize=None)
def _trial(seed: int, overrides: tuple[tuple[str, str], ...] = (),
           part: tuple[str, str] = ("square", "beam")) -> HandoffResult:
    both = {k: v for k, v in overrides if not k.startswith("receiver.")}
    own = {k[len("receiver."):]: v for k, v in overrides if k.startswith("receiver.")}
    params, world = apply_overrides(both)
    receiver, _ = apply_overrides(own, skills=params)
    return run_handoff(seed, params, world, receiver_params=receiver, blueprint=part[0], part_type=part[1])


def _rate(seeds: range, overrides: dict[str, str] | None = None,
          part: tuple[str, str] = ("square", "beam")) -> tuple[float, list[HandoffResult]]:
    key = tuple(sorted((overrides or {}).items()))
    results = [_trial(s, key, part) for s in seeds]
    return sum(r.success for r in results) / len(results), results


def _report(label: str, rate: float, results: list[HandoffResult]) -> None:
    sim = sum(r.sim_time for r in results)
    wall = sum(r.wall_time for r in results)
    reasons = sorted({r.reason for r in results if r.reason})
    print(f"\n{label}: {rate * 100:.0f} % of {len(results)} succeed; {sim / wall:.0f}x real time"
          + (f"; failures: {reasons}" if reasons else ""))


def test_nominal_handoffs_succeed() -> None:
    rate, results = _rate(range(3))
    _report("nominal (3)", rate, results)
    assert rate == 1.0, [r.reason for r in results]
    for r in results:
        assert r.collisions == []
        assert r.pose_error < 0.005 and r.yaw_error < math.radians(3.0)
        assert 3.0 < r.handoff_duration < 30.0
        assert r.offers > 0 and r.attempts >= 1
        assert not r.on_floor


def test_cube_is_handed_over_on_the_floor() -> None:
    rate, results = _rate(range(3), part=CUBE)
    _report("cube on the floor (3)", rate, results)
    assert rate == 1.0, [r.reason for r in results]
    for r in results:
        assert r.on_floor and r.part_name.startswith("blue_cube_")
        assert r.collisions == []
        assert r.pose_error < 0.005 and r.yaw_error < math.radians(3.0)
        assert 3.0 < r.handoff_duration < 30.0
        assert r.offers > 0 and r.attempts >= 1


def test_cube_on_the_floor_survives_a_long_network_latency() -> None:
    # the giver has long let go: pulling up without its release report is no tug
    r = _trial(0, tuple(sorted(LONG_LATENCY.items())), CUBE)
    assert r.success, r.reason
    assert r.lifted_without_release


def test_a_cube_giver_that_gives_up_leaves_the_cube_on_the_floor() -> None:
    # the giver's patience ends before the receiver's grasp report: it backs away, but the
    # cube is on the floor where it said, so the receiver still gets it
    r = _trial(0, (("handoff_timeout", "0.5"),), CUBE)
    assert "no grasp report" in (r.giver_reason or "")
    assert r.success, r.reason


def _ctx():
    from youbotsim.motion.ik import ArmIK
    from youbotsim.physics.network import Network
    from youbotsim.skills.base import Radio, RobotContext
    from youbotsim.motion.navigation import CostMap

    return RobotContext("youbot1", ArmIK(), SkillParams(), CostMap((-3, 3), (-3, 3)),
                        Radio(Network(np.random.default_rng(0)), "youbot1"))


def test_receiver_reports_the_mode_of_the_offers() -> None:
    from youbotsim.skills.handoff import HandoffReceiver

    r = HandoffReceiver(_ctx(), "youbot1", "blue_cube_00/", "blue_cube")
    assert r.on_floor is None
    r.offer = HandoffOffer("youbot1", 1, 0.0, np.eye(4), (0.0, 0.0, 0.0), on_floor=True)
    assert r.on_floor is True


def test_floor_rule_from_the_held_grasp() -> None:
    p = SkillParams()
    beam = inv(grasp_tool_pose(np.eye(4), (-p.handoff_grasp_offset, 0.0, 0.008), False))
    cube = inv(grasp_tool_pose(np.eye(4), (0.0, 0.0, 0.0), True))
    assert not handoff_on_floor(beam, p)
    assert handoff_on_floor(cube, p)
    # two palms side by side need 2 |g| >= palm + margin
    g = 0.5 * (PALM_LENGTH + p.handoff_palm_margin)
    assert not handoff_on_floor(inv(grasp_tool_pose(np.eye(4), (g + 1e-6, 0.0, 0.008), False)), p)
    assert handoff_on_floor(inv(grasp_tool_pose(np.eye(4), (g - 1e-4, 0.0, 0.008), False)), p)


def test_floor_giver_needs_the_parts_resting_height() -> None:
    ctx = _ctx()
    cell = cell_facing((0.0, 0.0), math.pi / 2, ctx)
    T_tool_part = inv(grasp_tool_pose(np.eye(4), (0.0, 0.0, 0.0), False))
    ctx.held = HeldPart("blue_cube_00/", "blue_cube", T_tool_part)  # not from a pick
    with pytest.raises(PlanningError, match="resting height"):
        HandoffGiver(ctx, "youbot0", cell)
    ctx.held = PickedPart("blue_cube_00/", "blue_cube", T_tool_part, rest_height=0.02)
    giver = HandoffGiver(ctx, "youbot0", cell)
    assert giver.on_floor
    assert giver.p_part_grasp_receiver == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    # no offer before the part is down
    assert giver.phase == "carry_pose"


@pytest.mark.parametrize("opening, still_held", [(0.0131, True), (0.0004, False)])
def test_a_giver_that_gave_up_reads_its_fingers_after_backing_away(opening: float, still_held: bool) -> None:
    """A giver that gave up (no grasp report) and backed away still holds the part only if
    its finger encoders say something is between the fingers; otherwise its failure says the
    part is gone and its context holds nothing (the delivery agent then knows)."""
    from youbotsim.physics.world import RobotObservation
    from youbotsim.executor.actions import SucceedAtOnce
    from youbotsim.team.protocol import Result

    ctx = _ctx()
    p = ctx.params
    cell = cell_facing((0.0, 0.0), math.pi / 2, ctx)
    T_tool_part = inv(grasp_tool_pose(np.eye(4), (-p.handoff_grasp_offset, 0.0, 0.008), False))
    ctx.held = PickedPart("beam_00/", "beam", T_tool_part, rest_height=0.02)
    giver = HandoffGiver(ctx, "youbot0", cell)
    assert not giver.on_floor
    giver._gave_up, giver._gave_up_result = "offer: no grasp report from youbot0 within 4 s", Result.TIMEOUT
    giver._fallback = SucceedAtOnce()  # the retreat, done
    obs = RobotObservation("youbot1", 30.0, np.zeros(5), np.zeros(5), opening, None)
    giver.step(obs, [])
    assert giver.done and giver.result is Result.TIMEOUT
    assert (ctx.held is not None) is still_held
    assert ("is no longer held" in (giver.reason or "")) is not still_held
    assert "no grasp report" in (giver.reason or "")


def test_weak_grip_fails_more_often() -> None:
    nominal, _ = _rate(range(3))
    weak, results = _rate(range(3), WEAK_GRIP)
    _report(f"receiver grip force {WEAK_GRIP['receiver.grip_force']} N (3)", weak, results)
    assert weak < nominal
    assert all(r.reason and "fell" in r.reason for r in results if not r.success)


def test_long_network_latency_fails_more_often() -> None:
    nominal, _ = _rate(range(3))
    slow, results = _rate(range(3), LONG_LATENCY)
    _report(f"network latency {LONG_LATENCY['network.latency_s']} s (3)", slow, results)
    assert slow < nominal
    # the receiver pulled away before the release report came: a physical tug decided it
    assert any(r.lifted_without_release for r in results)


def test_giver_that_gives_up_leaves_a_stale_location() -> None:
    # the giver waits only 4 s for the grasp report, then backs away with the part: the
    # receiver descends on a location that is no longer true and closes on nothing
    r = _trial(0, (("handoff_timeout", "4"),))
    print(f"\ngiver patience 4 s: {r.reason}")
    assert not r.success
    assert "grasp missed" in (r.receiver_reason or "")
    assert "no grasp report" in (r.giver_reason or "")


def test_same_seed_same_handoff() -> None:
    a = _trial(1)
    b = run_handoff(1)
    assert (a.success, a.sim_time, a.pose_error, a.offers) == (b.success, b.sim_time, b.pose_error, b.offers)


def test_offer_difference() -> None:
    T = np.eye(4)
    a = HandoffOffer("g", 1, 0.0, T, (0.035, 0.0, 0.008))
    T2 = T.copy()
    T2[:3, 3] = (0.003, 0.004, 0.0)
    b = HandoffOffer("g", 2, 0.1, T2, (0.035, 0.0, 0.008))
    dp, dyaw = offer_difference(a, b)
    assert dp == pytest.approx(0.005) and dyaw == pytest.approx(0.0)


class _ScriptedMail:
    """Counts the messages sent, per type, and loses the first ``n`` of type ``kind``: a
    scripted loss instead of the network's random one (installed on the world's network
    after the first control period, before any message of the scenario is sent)."""

    def __init__(self, kind: type | None = None, n: int = 0) -> None:
        self.kind, self.n = kind, n
        self.sent: Counter[str] = Counter()
        self.lost: list[tuple[float, object]] = []
        self._installed = False

    def __call__(self, world) -> None:
        if self._installed:
            return
        self._installed = True
        net = world.network
        send = net.send

        def scripted(sender, to, msg, now, topic=None):
            self.sent[type(msg).__name__] += 1
            if self.kind is not None and isinstance(msg, self.kind) and len(self.lost) < self.n:
                self.lost.append((now, msg))
                return
            send(sender, to, msg, now, topic=topic)

        net.send = scripted


def _scripted_trial(mail: _ScriptedMail, part: tuple[str, str] = ("square", "beam")) -> HandoffResult:
    return run_handoff(0, on_tick=mail, blueprint=part[0], part_type=part[1])


@pytest.mark.parametrize("part", [("square", "beam"), CUBE], ids=["beam_in_the_air", "cube_on_the_floor"])
def test_a_lost_grasp_report_is_said_again_and_the_handoff_completes(part: tuple[str, str]) -> None:
    """The receiver's first HandoffGrasped is lost: the giver's offers keep coming, sent
    after the report should have reached it, so the receiver reports again; the giver lets
    go on that copy and its release report comes, so the receiver never pulls against a
    closed gripper (in the air that tug made the part fall, issue of session 7)."""
    mail = _ScriptedMail(HandoffGrasped, n=1)
    r = _scripted_trial(mail, part)
    assert len(mail.lost) == 1
    assert mail.sent["HandoffGrasped"] == 2, mail.sent
    assert mail.sent["HandoffReleased"] == 1
    assert r.success, r.reason
    assert not r.lifted_without_release
    p = SkillParams()
    assert r.handoff_duration < _trial(0, (), part).handoff_duration + p.release_timeout


@pytest.mark.parametrize("part", [("square", "beam"), CUBE], ids=["beam_in_the_air", "cube_on_the_floor"])
def test_no_lost_message_no_repeated_report(part: tuple[str, str]) -> None:
    """Nothing lost: one grasp report, and the trial is the very one without the counting
    (no extra message, so the same latency draws)."""
    mail = _ScriptedMail()
    r = _scripted_trial(mail, part)
    nominal = _trial(0, (), part)
    assert r.success and mail.sent["HandoffGrasped"] == 1 and mail.sent["HandoffReleased"] == 1
    assert mail.sent["HandoffOffer"] == r.offers > 0
    assert (r.sim_time, r.handoff_duration, r.pose_error, r.offers, r.attempts) == \
        (nominal.sim_time, nominal.handoff_duration, nominal.pose_error, nominal.offers, nominal.attempts)


def test_an_offer_sent_too_late_after_the_report_shows_it_unheard() -> None:
    from youbotsim.skills.handoff import HandoffReceiver
    from youbotsim.skills.handoff_receiver import REPORT_DELAY_FACTOR

    r = HandoffReceiver(_ctx(), "youbot1", "beam_00/", "beam")
    assert not r.report_unheard(100.0)  # nothing reported yet
    r.t_reported, r.delay_seen = 10.0, 0.05
    grace = REPORT_DELAY_FACTOR * 0.05 + SkillParams().handoff_offer_period
    assert not r.report_unheard(10.0 + grace)  # the report may still have been on its way
    assert r.report_unheard(10.0 + grace + 0.02)
    r.released = True  # the giver's release came: whatever offers are late, it heard
    assert not r.report_unheard(20.0)


@pytest.mark.slow
def test_at_least_19_of_20_nominal_handoffs_succeed() -> None:
    rate, results = _rate(range(20))
    _report("nominal (20)", rate, results)
    errs = [r.pose_error for r in results if r.success]
    durs = [r.handoff_duration for r in results if r.success]
    print(f"  grip pose error {np.mean(errs) * 1e3:.1f} mm mean, {np.max(errs) * 1e3:.1f} mm max; "
          f"duration {np.mean(durs):.1f} s mean")
    assert rate >= 19 / 20


@pytest.mark.slow
def test_at_least_19_of_20_cube_floor_handoffs_succeed() -> None:
    rate, results = _rate(range(20), part=CUBE)
    _report("cube on the floor (20)", rate, results)
    errs = [r.pose_error for r in results if r.success]
    print(f"  grip pose error {np.mean(errs) * 1e3:.1f} mm mean, {np.max(errs) * 1e3:.1f} mm max")
    assert all(r.on_floor for r in results)
    assert rate >= 19 / 20


@pytest.mark.slow
@pytest.mark.parametrize("label, overrides", [("weak grip", WEAK_GRIP), ("long latency", LONG_LATENCY)])
def test_degraded_settings_fail_more_over_20(label: str, overrides: dict[str, str]) -> None:
    nominal, _ = _rate(range(20))
    degraded, results = _rate(range(20), overrides)
    _report(f"{label} (20)", degraded, results)
    assert degraded < nominal
