"""Statistics of the observables: correlation, aligned decay and its half-life, c(t)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def pearson(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation r of two equally long samples (NaN if either is constant)."""
    a = np.asarray(a, float) - np.mean(a)
    b = np.asarray(b, float) - np.mean(b)
    denom = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / denom) if denom > 0 else float("nan")


def half_life(t: np.ndarray, y: np.ndarray) -> float:
    """First time at which ``y`` (normalised to 1 at t[0]) falls to 1/2, linearly
    interpolated between samples; NaN if it never does."""
    below = np.nonzero(y <= 0.5)[0]
    if below.size == 0:
        return float("nan")
    k = int(below[0])
    if k == 0:
        return float(t[0])
    t0, t1, y0, y1 = t[k - 1], t[k], y[k - 1], y[k]
    return float(t0 + (y0 - 0.5) * (t1 - t0) / (y0 - y1))


def aligned_decay(
    u: np.ndarray, starts: np.ndarray, stops: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """U_a: the segments u[start:stop] (one per collision, of varying length), each
    divided by its first value (the U peak), averaged lag by lag.

    Returns (mean over the segments that reach each lag, how many do, the segments padded
    with NaN to the longest, shape (n_segments, longest)).
    """
    length = max((int(b - a) for a, b in zip(starts, stops, strict=True)), default=0)
    segs = np.full((len(starts), length), np.nan)
    for row, (a, b) in enumerate(zip(starts, stops, strict=True)):
        segs[row, : b - a] = u[a:b] / u[a]
    count = np.isfinite(segs).sum(axis=0)
    with np.errstate(invalid="ignore"):
        mean = np.nansum(segs, axis=0) / count
    return mean, count, segs


def above_floor(segments: np.ndarray) -> np.ndarray:
    """Each aligned segment as (U_a − floor)/(1 − floor), the floor being its last value
    (U just before the next impact): 1 at the U peak, 0 at the next collision's start."""
    out = np.full_like(segments, np.nan)
    for row, seg in enumerate(segments):
        good = seg[np.isfinite(seg)]
        if good.size > 1 and good[0] != good[-1]:
            out[row, : good.size] = (good - good[-1]) / (good[0] - good[-1])
    return out


def decay_curve(segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The aligned mean of ``segments`` (:func:`aligned_decay`'s padded rows) and its
    standard error (standard deviation over the segments / √count), over the lags that at
    least half of the segments reach (empty arrays without segments)."""
    segments = np.asarray(segments, float)
    if segments.size == 0:
        return np.array([]), np.array([])
    count = np.isfinite(segments).sum(axis=0)
    reach = int(np.count_nonzero(count >= max(1, len(segments) / 2)))
    segments, count = segments[:, :reach], count[:reach]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.nansum(segments, axis=0) / count
        sem = np.nanstd(segments, axis=0) / np.sqrt(count)
    return mean, sem


def crossing_condition(lags: np.ndarray, curve: np.ndarray, sem: np.ndarray, tau: float,
                       window: float) -> tuple[float, float, bool]:
    """How well ``curve`` (falling through 1/2 at ``tau``) places its crossing.

    Returns (slope, δτ, open): the least-squares slope of ``curve`` over the lags within
    ``window`` of ``tau``; δτ, the larger of σ/|slope| (σ = ``sem`` at ``tau``) and half
    the width of the stretch of lags around the crossing on which |curve − 1/2| ≤ sem;
    and whether that stretch runs to the last lag (the curve never leaves its error band
    below 1/2: the crossing is not resolved). NaN, NaN, False where ``tau`` is NaN.
    """
    lags, curve, sem = (np.asarray(a, float) for a in (lags, curve, sem))
    if not np.isfinite(tau) or curve.size < 2:
        return float("nan"), float("nan"), False
    near = np.abs(lags - tau) <= window
    if np.count_nonzero(near) < 2:  # the two samples around the crossing
        k = min(max(int(np.searchsorted(lags, tau)), 1), lags.size - 1)
        near = np.zeros(lags.size, bool)
        near[k - 1: k + 1] = True
    slope = float(np.polyfit(lags[near], curve[near], 1)[0])
    sigma = float(np.interp(tau, lags, sem))
    linear = sigma / abs(slope) if slope != 0 else float("inf")
    inside = np.abs(curve - 0.5) <= sem
    k = int(np.nonzero(curve <= 0.5)[0][0])  # the first sample at or below 1/2
    seeds = [j for j in (k, k - 1) if j >= 0 and inside[j]]
    if not seeds:  # steps through the band between two samples
        return slope, linear, False
    lo = hi = seeds[0]
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    while hi < curve.size - 1 and inside[hi + 1]:
        hi += 1
    return slope, max(linear, float(lags[hi] - lags[lo]) / 2), hi == curve.size - 1


def decay_half_life(segments: np.ndarray, dt: float) -> tuple[float, float]:
    """(τ, span): the half-life of the aligned mean of ``segments`` over the lags at least
    half of them reach (:func:`decay_curve`; lags k·dt), and that span (NaN, NaN without
    segments); τ is NaN where the mean stays above 1/2 over the span (censored)."""
    mean, _ = decay_curve(segments)
    if mean.size == 0:
        return float("nan"), float("nan")
    return half_life(np.arange(mean.size) * dt, mean), float(mean.size * dt)


def decay_fit(segments: np.ndarray, dt: float, level: float, snr: float) -> float:
    """The decay's half-life from a fitted exponential rate: ln 2 / λ, λ the least-squares
    rate of ln U_f through the origin (U_f = 1 at the peak), U_f the aligned mean of the
    segments above their floor (:func:`above_floor`) over the lags at least half of them
    reach, fitted from the peak up to the first lag where U_f falls below ``level`` or
    below ``snr`` times its standard error. NaN with fewer than three lags or no decay."""
    mean, sem = decay_curve(above_floor(np.asarray(segments, float)))
    if mean.size == 0:
        return float("nan")
    with np.errstate(invalid="ignore"):
        stop = np.nonzero(~((mean >= level) & (mean >= snr * sem)))[0]
    k = int(stop[0]) if stop.size else mean.size
    if k < 3:
        return float("nan")
    lags, y = np.arange(k) * dt, np.log(mean[:k])
    rate = -float(np.sum(lags * y) / np.sum(lags * lags))
    return float(np.log(2) / rate) if rate > 0 else float("nan")


def block_jackknife(segments: np.ndarray, statistic: Callable[[np.ndarray], float],
                    blocks: int) -> float:
    """Delete-one-block jackknife standard error of ``statistic(segments)``: the
    segments (rows, in time order) cut into ``blocks`` blocks of consecutive rows (as
    equal as can be; fewer blocks than rows: one row each), the statistic recomputed
    without each block, σ² = (K − 1)/K Σ (θ_k − mean θ)². NaN with fewer than two rows or
    where a replicate is NaN."""
    segments = np.asarray(segments, float)
    n = len(segments)
    if n < 2:
        return float("nan")
    k = min(blocks, n)
    edges = np.linspace(0, n, k + 1).round().astype(int)
    theta = np.array([statistic(np.delete(segments, np.s_[edges[j]:edges[j + 1]], axis=0))
                      for j in range(k)], float)
    if not np.isfinite(theta).all():
        return float("nan")
    return float(np.sqrt((k - 1) / k * np.sum((theta - theta.mean()) ** 2)))


class VelocityAutocorrelation:
    """Streaming c(τ) = <v_x,i(t0) v_x,i(t0 + τ)>, kept per time origin t0.

    Feed frames in order with :meth:`add`; memory holds ``max_lag + 1`` frames of v_x and
    one row of max_lag + 1 particle averages per origin, never the whole trajectory, so
    that the origins can be chosen afterwards (the steady ones, one phase per period).
    """

    def __init__(self, max_lag: int):
        self.max_lag = max_lag
        self.buffer: list[np.ndarray] = []
        self.rows: list[np.ndarray] = []  # rows[origin][lag] = <v(origin) v(origin + lag)>

    def add(self, vx: np.ndarray) -> None:
        self.buffer.append(np.asarray(vx, float))
        if len(self.buffer) > self.max_lag + 1:
            self.buffer.pop(0)
        self.rows.append(np.full(self.max_lag + 1, np.nan))
        newest = len(self.rows) - 1
        # every lag in one product: row lag is the frame lag frames back. Each row's mean
        # is the same pairwise sum as np.mean of that row alone, to the last bit
        means = (np.array(self.buffer[::-1]) * self.buffer[-1]).mean(axis=1)
        for lag, value in enumerate(means.tolist()):
            self.rows[newest - lag][lag] = value

    def result(self, origins: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(c(lag), number of origins averaged at each lag) for lag = 0 … max_lag frames,
        over the origins where the boolean mask ``origins`` (one per frame added) is true;
        NaN where no pair was seen."""
        table = np.array(self.rows).reshape(len(self.rows), self.max_lag + 1)
        if origins is not None:
            table = table[np.asarray(origins, bool)]
        count = np.isfinite(table).sum(axis=0)
        with np.errstate(invalid="ignore"):
            return np.nansum(table, axis=0) / count, count
