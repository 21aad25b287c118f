"""Where a run becomes stationary: the MSER truncation rule on per-period indicators.

Each indicator is a series the transient shows in (the mean U per period, U just before
each collision, the collision phase, the rms of the V_x(x) pattern per period). For one
series x[0..n), MSER (White 1997) chooses the truncation d that minimises the squared
standard error of the mean of what is left,

    MSER(d) = Σ_{k ≥ d} (x_k − mean(x[d:]))² / (n − d)²,

i.e. it drops an initial stretch as long as dropping it lowers the uncertainty of the
steady mean more than losing its samples raises it. d is searched over the first half of
the series only; a minimum at the half-way edge (the last :data:`EDGE` of the search)
means the statistic still falls there: the series never settles within the run. The
whole-series minimum is not used: the real indicators wander slowly (the wave amplitude
on a ~10-period scale) and a quiet last stretch then wins — measured on the 800-disk
Γ = 2 run (78 periods), the global minimum of U per period and of the wave rms lay at
52 periods, the first-half minima at 15 and 19, where the picture shows them settle.

MSER also falls where only the *noise* shrinks: a collision phase whose jitter narrows from
0.02 T to 0.01 T half-way through a run, about a mean that does not move (measured: the
800-disk Γ = 3 seed-2 run, block means within ±0.01 T after its 10th landing), gives a
statistic still falling at half the run. A minimum at the edge is therefore checked for
what a transient is, a drifting mean: the earliest d of the first half whose tail passes
Geweke's (1992) test — the mean of the tail's first tenth against that of its last half,
|z| < :data:`GEWEKE_Z` with batch-means variances — is taken; a series with no such d
(a mean still drifting at half the run) never settles. MSER's minimum can also land just
inside the edge on such series (9 of 200 planted ones whose noise narrows fourfold at half
the run): the transient is then overestimated, never refused.

The run's transient is the latest of its indicators' truncation points; with a number
given in the config the detector is skipped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Fewer samples than this are not searched (the variance of a handful is noise).
MIN_TAIL = 5
#: A minimum in the last twentieth of the search range (at least one sample) counts as
#: being at its edge.
EDGE = 0.05


#: Geweke's z above which a tail's mean still drifts (two standard errors).
GEWEKE_Z = 2.0
#: Batches of the batch-means variance of a mean (serial correlation inflates it).
BATCHES = 5


def _var_of_mean(x: np.ndarray) -> float:
    """Variance of the mean of ``x`` from :data:`BATCHES` non-overlapping batch means
    (the plain var/n where there are too few samples for batches)."""
    if x.size < 2 * BATCHES:
        return float(x.var(ddof=1) / x.size) if x.size > 1 else float("inf")
    b = x.size // BATCHES
    means = x[: b * BATCHES].reshape(BATCHES, b).mean(axis=1)
    return float(means.var(ddof=1) / BATCHES)


def geweke_z(x: np.ndarray, first: float = 0.1, last: float = 0.5) -> float:
    """Geweke's z: (mean of the first ``first`` of ``x`` − mean of its last ``last``) over
    their combined standard error."""
    n = x.size
    a, b = x[: max(2, int(first * n))], x[n - max(2, int(last * n)):]
    se = np.sqrt(_var_of_mean(a) + _var_of_mean(b))
    return float((a.mean() - b.mean()) / se) if se > 0 else 0.0


@dataclass(frozen=True)
class Truncation:
    """MSER's answer for one series: samples to drop, or None where it never settles."""

    d: int | None
    n: int


def mser(x: np.ndarray) -> Truncation:
    """MSER truncation point of ``x`` (White 1997) searched over its first half; at the
    half-way edge, the earliest d whose tail passes Geweke's test; ``d`` None if there is
    none (never settles) or the series is too short."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = x.size
    if n < 2 * MIN_TAIL:
        return Truncation(None, n)
    # suffix sums give every tail's mean and sum of squares in O(n)
    s1 = np.cumsum(x[::-1])[::-1]
    s2 = np.cumsum((x * x)[::-1])[::-1]
    half = n // 2
    m = (n - np.arange(n))[: half + 1]  # samples left after dropping d
    stat = (s2[: half + 1] - s1[: half + 1] ** 2 / m) / m**2
    d = int(np.argmin(stat))
    if d < half - max(1, int(EDGE * half)) + 1:
        return Truncation(d, n)
    # at the edge: a drifting mean, or only a narrowing noise? (module docstring)
    drifting = (abs(geweke_z(x[k:])) >= GEWEKE_Z for k in range(half + 1))
    return Truncation(next((k for k, bad in enumerate(drifting) if not bad), None), n)


@dataclass(frozen=True)
class Indicator:
    """One indicator series: sample values and the times (s) they belong to."""

    name: str
    t: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class Steady:
    """The run's steady window and how it was chosen. Times in s."""

    transient: float          # start of the steady window (s); NaN if there is none
    end: float                # end of the analysed data (s)
    period: float
    method: str               # "auto" (MSER) or "config"
    reason: str               # "" when steady, else why there is no steady window
    per_indicator: dict[str, float] = field(default_factory=dict)  # transient (s) of each

    @property
    def ok(self) -> bool:
        return not self.reason

    @property
    def steady_periods(self) -> float:
        return (self.end - self.transient) / self.period if self.ok else 0.0

    def summary(self) -> dict[str, object]:
        """The entries of observables.json that say which part of the run was used."""
        out: dict[str, object] = {
            "transient_method": self.method,
            "transient_over_T": self.transient / self.period,
            "transient_s": self.transient,
            "steady_start_over_T": self.transient / self.period,
            "steady_end_over_T": self.end / self.period,
            "steady_periods": self.steady_periods,
            "steady_reason": self.reason,
        }
        for name, value in self.per_indicator.items():
            out[f"transient_{name}_over_T"] = value / self.period
        return out


def per_period_mean(name: str, t: np.ndarray, y: np.ndarray, period: float) -> Indicator:
    """Mean of ``y`` over each whole period [kT, (k+1)T) of ``t`` (incomplete last one dropped);
    each mean is dated at the start of its period."""
    k = np.floor(t / period + 1e-9).astype(int)
    n = int(np.floor(t[-1] / period + 1e-9)) if len(t) else 0
    keep = (k >= 0) & (k < n)
    sums = np.bincount(k[keep], weights=y[keep], minlength=n)
    counts = np.bincount(k[keep], minlength=n)
    with np.errstate(invalid="ignore"):
        return Indicator(name, np.arange(n) * period, sums / counts)


def detect(indicators: list[Indicator], end: float, period: float, transient: str | float,
           min_steady_periods: float) -> Steady:
    """The steady window from ``indicators`` (``transient`` "auto") or the configured number
    of periods; no window (NaN, with a reason) if fewer than ``min_steady_periods`` remain
    or an indicator never settles."""
    periods = end / period
    if transient != "auto":
        start = float(transient) * period
        left = (end - start) / period
        reason = (f"too short: {left:.3g} steady periods after the configured transient of "
                  f"{float(transient):g} < min_steady_periods = {min_steady_periods:g}"
                  if left < min_steady_periods else "")
        return Steady(start if not reason else float("nan"), end, period, "config", reason)
    if periods < 2 * min_steady_periods:
        return Steady(float("nan"), end, period, "auto",
                      f"too short: {periods:.3g} periods < 2 × min_steady_periods = "
                      f"{2 * min_steady_periods:g} (MSER searches the first half only)")
    each: dict[str, float] = {}
    unsettled = []
    for ind in indicators:
        good = np.isfinite(ind.values)
        if not good.any():  # e.g. no landings below Γ = 1: nothing to judge by
            each[ind.name] = float("nan")
            continue
        cut = mser(ind.values[good])
        if cut.d is None:
            unsettled.append(ind.name)
            each[ind.name] = float("nan")
        else:
            each[ind.name] = float(ind.t[good][cut.d]) if cut.d > 0 else 0.0
    if unsettled:
        return Steady(float("nan"), end, period, "auto",
                      f"never settles: {', '.join(unsettled)} (MSER statistic still falling "
                      "at half the run)", each)
    judged = [v for v in each.values() if np.isfinite(v)]
    start = max(judged, default=0.0)
    left = (end - start) / period
    if left < min_steady_periods:
        return Steady(float("nan"), end, period, "auto",
                      f"too short: {left:.3g} steady periods after the detected transient of "
                      f"{start / period:.3g} < min_steady_periods = {min_steady_periods:g}",
                      each)
    return Steady(start, end, period, "auto", "", each)
