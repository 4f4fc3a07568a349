"""Small statistics for the experiments: summaries, intervals and Welch's t-test.

Pure Python + numpy (scipy is not a dependency): Student's t distribution is computed from
the regularized incomplete beta function (continued fraction, Lentz's method), its quantile by
bisection. Accuracy is about 1e-10, far more than a table of ten trials needs.

- :func:`summarize`: n, mean, sample standard deviation, 95 % t-interval of the mean.
- :func:`wilson_interval`: the Wilson score interval of a rate (sound for 0/n and n/n,
  unlike the normal approximation).
- :func:`welch_test`: Welch's unequal-variance t-test of two samples (Table III's
  "no significant difference" claim).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

from youbotsim.errors import ConfigError

#: two-sided 95 % normal quantile
Z95 = 1.959963984540054


# ============================================================================ special functions
def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = tiny if abs(d) < tiny else d
    d = 1.0 / d
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = tiny if abs(d) < tiny else d
        c = 1.0 + aa / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = tiny if abs(d) < tiny else d
        c = 1.0 + aa / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-14:
            break
    return h


def betainc(a: float, b: float, x: float) -> float:
    """Regularized incomplete beta function I_x(a, b) for a, b > 0 and 0 <= x <= 1."""
    if not (a > 0 and b > 0):
        raise ConfigError("betainc", "a, b", f"must be positive, got {a!r}, {b!r}")
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    ln_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    front = math.exp(ln_front)
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_sf_two_sided(t: float, df: float) -> float:
    """P(|T| >= |t|) for Student's t with ``df`` degrees of freedom."""
    if not df > 0:
        raise ConfigError("t distribution", "df", f"must be positive, got {df!r}")
    if math.isnan(t):
        return math.nan
    if math.isinf(t):
        return 0.0
    return betainc(0.5 * df, 0.5, df / (df + t * t))


def t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t with ``df`` degrees of freedom."""
    p = 0.5 * t_sf_two_sided(t, df)
    return 1.0 - p if t > 0 else p


def t_ppf(q: float, df: float) -> float:
    """The ``q`` quantile of Student's t with ``df`` degrees of freedom (0 < q < 1)."""
    if not 0.0 < q < 1.0:
        raise ConfigError("t distribution", "q", f"must be in (0, 1), got {q!r}")
    if q == 0.5:
        return 0.0
    if q < 0.5:
        return -t_ppf(1.0 - q, df)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < q:
        hi *= 2.0
        if hi > 1e12:
            return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_cdf(mid, df) < q:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


# ============================================================================ summaries
@dataclass(frozen=True)
class Summary:
    """Mean of a sample with its spread.

    Attributes:
        n: sample size.
        mean: sample mean (NaN when n = 0).
        std: sample standard deviation, n - 1 in the denominator (NaN when n < 2).
        ci_low, ci_high: the 95 % t-interval of the mean (NaN when n < 2).
    """

    n: int
    mean: float
    std: float
    ci_low: float
    ci_high: float

    @property
    def half_width(self) -> float:
        return 0.5 * (self.ci_high - self.ci_low)


def _clean(values: Iterable[float | None]) -> list[float]:
    out = []
    for v in values:
        if v is None:
            continue
        f = float(v)
        if math.isfinite(f):
            out.append(f)
    return out


def summarize(values: Iterable[float | None], confidence: float = 0.95) -> Summary:
    """n, mean, standard deviation and the ``confidence`` t-interval of the mean.

    ``None`` and non-finite values are left out (a failed trial without a runtime).
    """
    if not 0.0 < confidence < 1.0:
        raise ConfigError("summarize", "confidence", f"must be in (0, 1), got {confidence!r}")
    x = _clean(values)
    n = len(x)
    if n == 0:
        return Summary(0, math.nan, math.nan, math.nan, math.nan)
    mean = math.fsum(x) / n
    if n < 2:
        return Summary(1, mean, math.nan, math.nan, math.nan)
    var = math.fsum((v - mean) ** 2 for v in x) / (n - 1)
    std = math.sqrt(var)
    half = t_ppf(0.5 + 0.5 * confidence, n - 1) * std / math.sqrt(n)
    return Summary(n, mean, std, mean - half, mean + half)


@dataclass(frozen=True)
class Rate:
    """A success rate with its Wilson score interval.

    Attributes:
        successes, trials: counts.
        rate: successes / trials (NaN when trials = 0).
        ci_low, ci_high: the Wilson interval (95 % unless asked otherwise).
    """

    successes: int
    trials: int
    rate: float
    ci_low: float
    ci_high: float


def wilson_interval(successes: int, trials: int, z: float = Z95) -> Rate:
    """The Wilson score interval of ``successes`` out of ``trials``."""
    if trials < 0 or successes < 0 or successes > trials:
        raise ConfigError("wilson_interval", "successes", f"need 0 <= successes <= trials, got {successes}/{trials}")
    if trials == 0:
        return Rate(0, 0, math.nan, math.nan, math.nan)
    p = successes / trials
    z2 = z * z
    denom = 1.0 + z2 / trials
    centre = (p + z2 / (2 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z2 / (4 * trials * trials)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == trials else min(1.0, centre + half)
    return Rate(successes, trials, p, lo, hi)


@dataclass(frozen=True)
class WelchResult:
    """Welch's t-test of two samples.

    Attributes:
        t: the statistic (mean of a minus mean of b over the combined standard error).
        df: Welch-Satterthwaite degrees of freedom.
        p: two-sided p-value.
        diff: mean of a minus mean of b.
        ci_low, ci_high: 95 % interval of the difference.
    """

    t: float
    df: float
    p: float
    diff: float
    ci_low: float
    ci_high: float

    def significant(self, alpha: float = 0.05) -> bool:
        return bool(self.p < alpha)


def welch_test(a: Sequence[float | None], b: Sequence[float | None]) -> WelchResult:
    """Welch's unequal-variance two-sample t-test (two-sided).

    Raises:
        ConfigError: a sample with fewer than 2 values.
    """
    x, y = _clean(a), _clean(b)
    if len(x) < 2 or len(y) < 2:
        raise ConfigError("welch_test", "samples", f"need at least 2 values in each, got {len(x)} and {len(y)}")
    sx, sy = summarize(x), summarize(y)
    vx, vy = sx.std ** 2 / sx.n, sy.std ** 2 / sy.n
    se2 = vx + vy
    diff = sx.mean - sy.mean
    if se2 == 0.0:
        p = 1.0 if diff == 0.0 else 0.0
        t = 0.0 if diff == 0.0 else math.copysign(math.inf, diff)
        return WelchResult(t, float(sx.n + sy.n - 2), p, diff, diff, diff)
    se = math.sqrt(se2)
    t = diff / se
    df = se2 ** 2 / (vx ** 2 / (sx.n - 1) + vy ** 2 / (sy.n - 1))
    half = t_ppf(0.975, df) * se
    return WelchResult(t, df, t_sf_two_sided(t, df), diff, diff - half, diff + half)


def pearson_r(a: Sequence[float], b: Sequence[float]) -> float:
    """Pearson's correlation coefficient (NaN if either sample is constant or too short)."""
    if len(a) != len(b):
        raise ConfigError("pearson_r", "samples", f"need equal lengths, got {len(a)} and {len(b)}")
    if len(a) < 2:
        return math.nan
    ma, mb = math.fsum(a) / len(a), math.fsum(b) / len(b)
    sab = math.fsum((x - ma) * (y - mb) for x, y in zip(a, b))
    saa = math.fsum((x - ma) ** 2 for x in a)
    sbb = math.fsum((y - mb) ** 2 for y in b)
    if saa == 0 or sbb == 0:
        return math.nan
    return sab / math.sqrt(saa * sbb)


def parse_mss(text: str) -> float:
    """``"M:SS"`` (the paper's runtimes) -> seconds."""
    m, sep, s = str(text).partition(":")
    try:
        if not sep:
            return float(text)
        return 60.0 * int(m) + float(s)
    except ValueError:
        raise ConfigError("paper results", "runtime", f"expected M:SS, got {text!r}") from None


def format_mss(seconds: float) -> str:
    """seconds -> ``"M:SS"`` (``"-"`` for NaN)."""
    if seconds is None or not math.isfinite(seconds):
        return "-"
    total = int(round(seconds))
    return f"{total // 60}:{total % 60:02d}"
