"""Statistics of the observables: correlation, aligned decay and its half-life, c(t)."""

from __future__ import annotations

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
        now, newest = self.buffer[-1], len(self.rows) - 1
        for lag, past in enumerate(reversed(self.buffer)):
            self.rows[newest - lag][lag] = float(np.mean(past * now))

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
