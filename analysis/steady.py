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

**Walking back a cut made for the noise.** MSER drops a sample whose squared deviation
from the tail's mean exceeds about twice the tail's variance, so where the *noise*
narrows later in the run it also drops the settled but noisier stretch before — and the
longer the run, the more narrow samples the tail holds and the later the cut: analysed
over 120 instead of 60 periods, the same runs moved their transient from 14 T to 57 T
(Γ = 3, seed 2) and from 6.35 T to 50 T (Γ = 4, seed 3), MSER's minimum just inside the
edge. The cut d is therefore checked against the series' start alone: d_before, MSER's
cut of x[0..d) (the run as if it had ended at d, searched over its first half as the
run's own), replaces d while it is a genuine minimum (not at the edge of its search) and
the stretch [d_before, d) has the mean of the tail x[d:] (|z| < :data:`SAME_MEAN_Z`).
The stretch's variance of the mean is its own noise — half its mean squared successive
difference (von Neumann), which neither what is left of a transient nor a step in its
mean raises — times the tail's ratio of batch-means to successive-difference variance
(serial correlation); the tail's is by batch means about its linear trend, so a tail that
still drifts does not pass for the steady mean. A stretch whose *mean* differs (a slow
approach, an overshoot) stays cut. Measured on 300 planted series (an exponential
transient 30 noise sigmas high decaying over 3 samples, then noise halving or quartering
at sample 60, or quartering at 30), analysed over their first 60 and all 120 samples:
the two cuts agree within 3 samples in 90 %, 97 % and 77 % of seeds (the bare MSER: 14 %,
10 %, 26 %; it agrees with itself in 92 % where the noise does not narrow); planted drifts
are refused exactly where the bare MSER refused them.

A minimum still at the edge is checked for what a transient is, a drifting mean: from
MSER's cut of the first half alone, the earliest d whose tail passes Geweke's (1992)
test — the mean of the tail's first tenth against that of its last half, |z| <
:data:`GEWEKE_Z` with batch-means variances — is taken; a series with no such d (a mean
still drifting at half the run) never settles. (Searched from 0, as before, the first
tenth of a tail straddling the transient passed on the variance the transient gave it:
planted series then got a transient of 0.) A drift whose minimum lands just inside the
edge is still taken as a late transient, as before (2 to 6 in 20 planted drifts analysed
over 60 samples, which the 120-sample analysis refuses); MSER's own scatter remains — on series
whose noise does not narrow, the cut of a 3-sample e-folding transient spreads over
6–24 samples.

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
#: z from which a stretch MSER cut differs in mean from what it kept (a clear difference:
#: a walk back is refused only for a mean that is not the steady one).
SAME_MEAN_Z = 3.0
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


def _mser_argmin(y: np.ndarray, top: int) -> int:
    """The d in [0, top] that minimises MSER(d) of ``y``."""
    n = y.size
    # suffix sums give every tail's mean and sum of squares in O(n)
    s1 = np.cumsum(y[::-1])[::-1][: top + 1]
    s2 = np.cumsum((y * y)[::-1])[::-1][: top + 1]
    m = (n - np.arange(n))[: top + 1]  # samples left after dropping d
    return int(np.argmin((s2 - s1**2 / m) / m**2))


def _at_edge(d: int, top: int) -> bool:
    return d >= top - max(1, int(EDGE * top)) + 1


@dataclass(frozen=True)
class Truncation:
    """MSER's answer for one series: samples to drop, or None where it never settles."""

    d: int | None
    n: int


def _successive_variance(x: np.ndarray) -> float:
    """Half the mean squared successive difference of ``x`` (von Neumann 1941): its noise
    variance for white noise, hardly raised by a trend or a step in its mean."""
    return float(np.mean(np.diff(x) ** 2) / 2)


def _same_mean(cut: np.ndarray, kept: np.ndarray) -> bool:
    """Whether the mean of the stretch ``cut`` agrees with that of the tail ``kept``:
    |difference| < :data:`SAME_MEAN_Z` of its standard error. The tail's variance of the
    mean is by batch means of its deviations from its linear trend (a tail that still
    drifts does not widen it); the stretch's is its own successive-difference variance
    over its length, times the tail's ratio of the two (serial correlation) — the
    stretch's own batch means or variance would count what is left of a transient, or a
    step in its mean, as noise."""
    if cut.size < 2:
        return True
    k = np.arange(kept.size)
    v_kept = _var_of_mean(kept - np.polyval(np.polyfit(k, kept, 1), k))
    s2_kept = _successive_variance(kept)
    correlation = kept.size * v_kept / s2_kept if s2_kept > 0 else 1.0
    se = np.sqrt(_successive_variance(cut) / cut.size * correlation + v_kept)
    return bool(se == 0 or abs(cut.mean() - kept.mean()) < SAME_MEAN_Z * se)


def mser(x: np.ndarray) -> Truncation:
    """MSER truncation point of ``x`` (White 1997) searched over its first half, walked
    back to the truncation point of what precedes it while the stretch between has the
    mean of what is kept; at the half-way edge, the earliest d from the first half's own
    truncation point whose tail passes Geweke's test; ``d`` None if there is none (never
    settles) or the series is too short (module docstring)."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = x.size
    if n < 2 * MIN_TAIL:
        return Truncation(None, n)
    half = n // 2
    d = _mser_argmin(x, half)
    while d >= 2 * MIN_TAIL:
        # the cut the run would get had it ended at d (searched over its first half, as
        # the run's own) and the stretch [d_before, d) it would keep: walk back to it
        # while that is a genuine minimum, not at the edge of its search, and the stretch
        # holds the steady mean
        d_before = _mser_argmin(x[:d], d // 2)
        if _at_edge(d_before, d // 2) or not _same_mean(x[d_before:d], x[d:]):
            break
        d = d_before
    if not _at_edge(d, half):
        return Truncation(d, n)
    # at the edge: a drifting mean, or only the end of a slow approach? (module docstring)
    first = x[:half]
    start = _mser_argmin(first, first.size // 2) if half >= 2 * MIN_TAIL else 0
    passing = (k for k in range(start, half + 1) if abs(geweke_z(x[k:])) < GEWEKE_Z)
    return Truncation(next(passing, None), n)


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
