"""Tests of youbotsim.experiments.stats: t distribution, summaries, Wilson and Welch against known values."""

from __future__ import annotations

import math

import pytest

from youbotsim.experiments import stats
from youbotsim.errors import ConfigError


@pytest.mark.parametrize("q, df, expected", [
    (0.975, 1, 12.706204736), (0.975, 2, 4.302652730), (0.975, 9, 2.262157163),
    (0.975, 30, 2.042272456), (0.95, 5, 2.015048373), (0.995, 7, 3.499483297),
])
def test_t_quantiles_match_tables(q: float, df: int, expected: float) -> None:
    assert stats.t_ppf(q, df) == pytest.approx(expected, rel=1e-7)
    assert stats.t_ppf(1 - q, df) == pytest.approx(-expected, rel=1e-7)


def test_t_cdf_properties() -> None:
    assert stats.t_cdf(0.0, 4) == pytest.approx(0.5)
    for t in (0.3, 1.7, 4.0):
        assert stats.t_cdf(t, 6) + stats.t_cdf(-t, 6) == pytest.approx(1.0)
    # df = 1 is the Cauchy distribution
    assert stats.t_cdf(1.0, 1) == pytest.approx(0.75)
    # large df approaches the normal
    assert stats.t_cdf(1.959963984540054, 1e6) == pytest.approx(0.975, abs=1e-5)
    assert stats.betainc(2.0, 3.0, 0.4) == pytest.approx(0.5248, abs=1e-12)


def test_summarize() -> None:
    s = stats.summarize([1.0, 2.0, 3.0, 4.0, None, float("nan")])
    assert s.n == 4 and s.mean == pytest.approx(2.5)
    assert s.std == pytest.approx(math.sqrt(5 / 3))
    half = stats.t_ppf(0.975, 3) * s.std / 2.0
    assert (s.ci_low, s.ci_high) == pytest.approx((2.5 - half, 2.5 + half))
    one = stats.summarize([7.0])
    assert one.mean == 7.0 and math.isnan(one.std) and math.isnan(one.ci_low)
    assert stats.summarize([]).n == 0
    with pytest.raises(ConfigError):
        stats.summarize([1, 2], confidence=1.5)


def test_wilson_interval() -> None:
    r = stats.wilson_interval(112, 114)
    assert r.rate == pytest.approx(112 / 114)
    assert (r.ci_low, r.ci_high) == pytest.approx((0.93833, 0.99517), abs=5e-5)
    zero = stats.wilson_interval(0, 10)
    assert zero.ci_low == 0.0 and zero.ci_high == pytest.approx(0.27753, abs=5e-5)
    full = stats.wilson_interval(10, 10)
    assert full.ci_high == 1.0 and full.ci_low == pytest.approx(0.72247, abs=5e-5)
    assert math.isnan(stats.wilson_interval(0, 0).rate)
    with pytest.raises(ConfigError):
        stats.wilson_interval(3, 2)


def test_welch_test_matches_the_textbook_example() -> None:
    # Welch's t-test, the first example on Wikipedia: t = -2.46, df = 25.0, p = 0.021
    a = [27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4]
    b = [27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4]
    w = stats.welch_test(a, b)
    assert w.t == pytest.approx(-2.46, abs=0.005)
    assert w.df == pytest.approx(24.99, abs=0.01)
    assert w.p == pytest.approx(0.021, abs=0.0005)
    assert w.significant()
    assert w.ci_low < w.diff < w.ci_high < 0


def test_welch_test_paper_table3_runtime() -> None:
    control = [stats.parse_mss(t) for t in ("8:44", "8:56", "8:35")]
    outage = [stats.parse_mss(t) for t in ("8:18", "8:55", "9:28")]
    w = stats.welch_test(outage, control)
    assert not w.significant()  # the paper's claim holds for its own runtimes
    assert w.diff == pytest.approx((498 + 535 + 568) / 3 - (524 + 536 + 515) / 3)


def test_welch_edge_cases() -> None:
    with pytest.raises(ConfigError):
        stats.welch_test([1.0], [1.0, 2.0])
    same = stats.welch_test([1.0, 1.0], [1.0, 1.0])
    assert same.p == 1.0


def test_pearson_and_mss() -> None:
    assert stats.pearson_r([1, 2, 3], [2, 4, 6]) == pytest.approx(1.0)
    assert math.isnan(stats.pearson_r([1, 1], [1, 2]))
    assert stats.parse_mss("6:11") == 371.0
    assert stats.format_mss(371.4) == "6:11"
    assert stats.format_mss(float("nan")) == "-"
    with pytest.raises(ConfigError):
        stats.parse_mss("six")
