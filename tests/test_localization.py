"""Tests of youbotsim.physics.localization: capture rate, latency, noise statistics, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from youbotsim.blueprint import Pose
from youbotsim.errors import ConfigError
from youbotsim.physics.localization import (
    Fix,
    Localization,
    LocalizationConfig,
    MarkerTruth,
    extrapolate_planar,
    quat_from_rotvec,
    quat_multiply,
    rotation_angle_between,
)

DT = 0.002  # physics step [s]


def _truth(t: float) -> dict[str, MarkerTruth]:
    """Two robots moving along x at 0.5 m/s and 0.2 m/s, yawing slowly."""
    out = {}
    for k, (name, speed) in enumerate((("r0", 0.5), ("r1", 0.2))):
        yaw = 0.1 * t + k
        q = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        out[name] = MarkerTruth(
            Pose((speed * t, float(k), 0.1), q), Pose((speed * t + 0.4, float(k), 0.35), q)
        )
    return out


def _run(cfg: LocalizationConfig, seed: int, t_end: float = 10.0) -> tuple[Localization, list]:
    loc = Localization(["r0", "r1"], cfg, np.random.default_rng(seed))
    seen = []
    for n in range(int(round(t_end / DT))):
        t = n * DT
        if loc.due(t):
            loc.sample(t, _truth(t))
        seen.append((t, loc.latest("r0", t)))
    return loc, seen


def test_rate_and_latency() -> None:
    cfg = LocalizationConfig(rate_hz=10.0, latency_s=0.05, latency_jitter_s=0.0)
    loc, seen = _run(cfg, seed=1)
    assert loc.n_captures == 100  # 10 s at 10 Hz
    stamps = sorted({f.stamp for _, f in seen if f is not None})
    np.testing.assert_allclose(np.diff(stamps), 0.1, atol=DT / 2)
    for t, fix in seen:
        if t < 0.05 - 1e-9:
            assert fix is None  # the first fix is not delivered before its latency
        else:
            assert fix is not None
            assert fix.arrival == pytest.approx(fix.stamp + 0.05)
            assert fix.arrival <= t + 1e-12
            assert 0.05 - 1e-9 <= fix.age(t) <= 0.15 + 1e-9
    # A fix describes the past: at delivery it is 50 ms old, i.e. 25 mm behind at 0.5 m/s.
    t, fix = seen[-1]
    assert fix.base.position[0] < 0.5 * t - 0.02


def test_jitter_is_nonnegative_and_latest_is_newest_capture() -> None:
    cfg = LocalizationConfig(latency_s=0.02, latency_jitter_s=0.2, position_noise_m=0.0,
                             orientation_noise_rad=0.0)
    loc, seen = _run(cfg, seed=2)
    last_stamp = -1.0
    for t, fix in seen:
        if fix is None:
            continue
        assert fix.arrival - fix.stamp >= 0.02 - 1e-12
        assert fix.stamp >= last_stamp  # never goes back to an older capture
        last_stamp = fix.stamp


def test_noise_statistics() -> None:
    cfg = LocalizationConfig(rate_hz=50.0, latency_s=0.0, latency_jitter_s=0.0,
                             position_noise_m=0.001, orientation_noise_rad=0.002)
    loc = Localization(["r0", "r1"], cfg, np.random.default_rng(3))
    errs_p, errs_r = [], []
    for n in range(2000):
        t = n * 0.02
        truth = _truth(t)
        loc.sample(t, truth)
        fix = loc.latest("r0", t)
        assert fix is not None and fix.stamp == pytest.approx(t)
        errs_p.append(np.subtract(fix.base.position, truth["r0"].base.position))
        errs_r.append(rotation_angle_between(fix.arm.quaternion, truth["r0"].arm.quaternion))
        assert abs(np.linalg.norm(fix.base.quaternion) - 1.0) < 1e-12
    e = np.array(errs_p)
    np.testing.assert_allclose(np.mean(e, axis=0), 0.0, atol=1e-4)
    np.testing.assert_allclose(np.std(e, axis=0), 0.001, rtol=0.08)
    # angle of a 3-D Gaussian rotation vector with sigma s: RMS = sqrt(3) s
    assert math.sqrt(np.mean(np.square(errs_r))) == pytest.approx(math.sqrt(3) * 0.002, rel=0.08)


def test_determinism_and_seed_dependence() -> None:
    cfg = LocalizationConfig(dropout_probability=0.1)
    _, a = _run(cfg, seed=7, t_end=3.0)
    _, b = _run(cfg, seed=7, t_end=3.0)
    _, c = _run(cfg, seed=8, t_end=3.0)
    assert [f for _, f in a] == [f for _, f in b]
    assert [f for _, f in a] != [f for _, f in c]


def test_noise_is_drawn_in_the_documented_order() -> None:
    """Per robot and capture: base position, base rotation, arm position, arm rotation
    (3 standard normals each), then the latency jitter; robots in construction order."""
    cfg = LocalizationConfig(latency_s=0.0, latency_jitter_s=0.01, position_noise_m=0.001)
    loc = Localization(["r0", "r1"], cfg, np.random.default_rng(11))
    truth = _truth(0.0)
    loc.sample(0.0, truth)
    ref = np.random.default_rng(11)
    for name in ("r0", "r1"):
        z = ref.normal(0.0, 1.0, 12)
        jitter = ref.exponential(0.01)
        fix = loc._channels[name].pending[0]  # noqa: SLF001 - before delivery
        np.testing.assert_allclose(
            np.subtract(fix.base.position, truth[name].base.position), z[0:3] * 0.001, atol=1e-15)
        np.testing.assert_allclose(
            np.subtract(fix.arm.position, truth[name].arm.position), z[6:9] * 0.001, atol=1e-15)
        assert fix.arrival == pytest.approx(jitter)


def test_dropout_loses_fixes() -> None:
    loc, seen = _run(LocalizationConfig(dropout_probability=0.5), seed=4)
    delivered = {f.stamp for _, f in seen if f is not None}
    assert 25 <= len(delivered) <= 75  # of 100 captures


def test_missed_instants_are_skipped_not_burst() -> None:
    loc = Localization(["r0"], LocalizationConfig(latency_s=0.0, latency_jitter_s=0.0),
                       np.random.default_rng(0))
    truth = {"r0": _truth(0.0)["r0"]}
    assert loc.sample(0.0, truth)
    assert not loc.sample(0.05, truth)
    assert loc.sample(0.55, truth)  # 0.1 ... 0.5 were missed
    assert not loc.sample(0.55, truth)
    assert loc.next_capture_time() == pytest.approx(0.6)


def test_bad_input() -> None:
    with pytest.raises(ConfigError, match="rate_hz"):
        LocalizationConfig(rate_hz=0.0)
    with pytest.raises(ConfigError, match="dropout"):
        LocalizationConfig(dropout_probability=1.0)
    with pytest.raises(ConfigError, match="rng"):
        Localization(["r0"], LocalizationConfig(), 42)  # type: ignore[arg-type]
    loc = Localization(["r0"], LocalizationConfig(), np.random.default_rng(0))
    with pytest.raises(ConfigError, match="r9"):
        loc.latest("r9", 0.0)
    with pytest.raises(ConfigError, match="r0"):
        loc.sample(0.0, {})


def test_extrapolate_planar() -> None:
    cmds = [(0.0, (1.0, 0.0, 0.0)), (1.0, (0.0, 2.0, 0.5))]
    p = extrapolate_planar((0.0, 0.0, 0.0), 0.5, 2.0, cmds)
    np.testing.assert_allclose(p, [0.5, 2.0, 0.5])
    np.testing.assert_allclose(extrapolate_planar((1.0, 1.0, 0.0), 2.0, 1.0, cmds), [1, 1, 0])


def test_fix_helpers() -> None:
    q = (math.cos(0.3), 0.0, 0.0, math.sin(0.3))
    fix = Fix("r0", 1.0, 1.05, Pose((1.0, 2.0, 0.1), q), Pose((1.5, 2.5, 0.3), q))
    np.testing.assert_allclose(fix.base_planar, [1.0, 2.0, 0.6])
    np.testing.assert_allclose(fix.arm_xy, [1.5, 2.5])
    assert fix.age(1.2) == pytest.approx(0.2)


def test_next_arrival_is_the_earliest_pending_fix() -> None:
    """``next_arrival`` is when the earliest fix still pending arrives (inf when none is):
    before it, ``latest_all`` returns the fixes it returned last (the world skips the
    lookup then)."""
    cfg = LocalizationConfig(latency_s=0.03, latency_jitter_s=0.02)
    loc = Localization(["r0", "r1"], cfg, np.random.default_rng(5))
    assert loc.next_arrival() == math.inf
    seen: dict[str, Fix] = {}
    t = 0.0
    for _ in range(600):
        if loc.due(t):
            loc.sample(t, _truth(t))
        pending = [f.arrival for c in loc._channels.values() for f in c.pending]  # noqa: SLF001
        assert loc.next_arrival() == min(pending, default=math.inf)
        before = loc.next_arrival()
        now = loc.latest_all(t)
        if t < before:  # nothing could arrive since the last call
            assert now == seen
        seen = now
        t = round(t + DT, 9)
    assert seen  # fixes did arrive


def _reference_fixes(cfg: LocalizationConfig, rng: np.random.Generator, t: float,
                     truth: dict[str, MarkerTruth]) -> list[Fix]:
    """One capture as the documented numpy forms compute it (the order of the draws: per
    robot 12 normals, then the jitter's exponential, then the dropout's uniform)."""
    def noisy(pose: Pose, z: np.ndarray) -> Pose:
        position = np.asarray(pose.position) + z[0:3] * cfg.position_noise_m
        q = quat_multiply(quat_from_rotvec(z[3:6] * cfg.orientation_noise_rad), pose.quaternion)
        q = q / np.linalg.norm(q)
        if q[0] < 0.0:
            q = -q
        return Pose(tuple(position.tolist()), tuple(q.tolist()))

    out = []
    for name, m in truth.items():
        z = rng.normal(0.0, 1.0, 12)
        base, arm = noisy(m.base, z[0:6]), noisy(m.arm, z[6:12])
        delay = cfg.latency_s
        if cfg.latency_jitter_s > 0.0:
            delay += float(rng.exponential(cfg.latency_jitter_s))
        if not (cfg.dropout_probability > 0.0 and rng.random() < cfg.dropout_probability):
            out.append(Fix(name, t, t + delay, base, arm))
    return out


def _bits(fix: Fix) -> tuple:
    """A fix with every float as its hex text: equal exactly when equal bit for bit."""
    def h(v: tuple[float, ...]) -> tuple[str, ...]:
        return tuple(float(x).hex() for x in v)
    return (fix.robot, h((fix.stamp, fix.arrival)), h(fix.base.position), h(fix.base.quaternion),
            h(fix.arm.position), h(fix.arm.quaternion))


def test_captures_are_the_documented_numpy_forms_bit_for_bit() -> None:
    """``sample`` (and the world's ``sample_markers``) compute the noise on floats: on random
    configurations and poses they give the fixes of the numpy forms, bit for bit, from the
    same stream (and leave the stream where the forms leave it)."""
    gen = np.random.default_rng(123)
    for case in range(40):
        cfg = LocalizationConfig(
            latency_s=float(gen.choice([0.0, 0.05])),
            latency_jitter_s=float(gen.choice([0.0, 0.01, 0.3])),
            position_noise_m=float(gen.choice([0.0, 0.001, 0.05])),
            orientation_noise_rad=float(gen.choice([0.0, 1e-14, 0.001, 0.5])),
            dropout_probability=float(gen.choice([0.0, 0.3])),
        )
        names = [f"r{k}" for k in range(int(gen.integers(1, 5)))]
        loc = Localization(names, cfg, np.random.default_rng(case))
        fast = Localization(names, cfg, np.random.default_rng(case))
        ref = np.random.default_rng(case)
        for n in range(5):
            t = 0.1 * n
            truth = {}
            for name in names:
                q = gen.normal(size=(2, 4))
                q /= np.linalg.norm(q, axis=1, keepdims=True)
                p = gen.uniform(-3.0, 3.0, size=(2, 3))
                truth[name] = MarkerTruth(Pose(tuple(p[0].tolist()), tuple(q[0].tolist())),
                                          Pose(tuple(p[1].tolist()), tuple(q[1].tolist())))
            assert loc.sample(t, truth)
            assert fast.sample_markers(t, [(m.base.position, m.base.quaternion, m.arm.position,
                                            m.arm.quaternion) for m in truth.values()])
            want = [_bits(f) for f in _reference_fixes(cfg, ref, t, truth)]
            for lo in (loc, fast):
                got = [_bits(f) for name in names for f in lo._channels[name].pending]  # noqa: SLF001
                assert got == want, cfg
                for c in lo._channels.values():  # noqa: SLF001
                    c.pending.clear()
        assert loc._rng.random() == fast._rng.random() == ref.random()  # noqa: SLF001
