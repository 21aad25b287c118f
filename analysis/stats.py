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
    u: np.ndarray, peaks: np.ndarray, length: int,
) -> tuple[np.ndarray, np.ndarray]:
    """U_a: U(t) segments starting at each peak, each divided by its peak value.

    Returns (mean over segments, the segments themselves, shape (n_peaks, length)); a
    segment that runs past the end of ``u`` is dropped.
    """
    segs = np.array([u[k:k + length] / u[k] for k in peaks if k + length <= len(u)])
    if segs.size == 0:
        return np.full(length, np.nan), np.empty((0, length))
    return segs.mean(axis=0), segs


class VelocityAutocorrelation:
    """Streaming c(τ) = <v_x,i(t0) v_x,i(t0 + τ)>, averaged over disks and time origins.

    Feed frames in order with :meth:`add`; memory holds ``max_lag + 1`` frames of v_x,
    never the whole trajectory.
    """

    def __init__(self, max_lag: int):
        self.max_lag = max_lag
        self.buffer: list[np.ndarray] = []
        self.total = np.zeros(max_lag + 1)
        self.count = np.zeros(max_lag + 1)

    def add(self, vx: np.ndarray) -> None:
        self.buffer.append(np.asarray(vx, float))
        if len(self.buffer) > self.max_lag + 1:
            self.buffer.pop(0)
        now = self.buffer[-1]
        for lag, past in enumerate(reversed(self.buffer)):
            self.total[lag] += float(np.mean(past * now))
            self.count[lag] += 1

    def result(self) -> np.ndarray:
        """c(lag) for lag = 0 … max_lag frames (NaN where no pair was seen)."""
        with np.errstate(invalid="ignore"):
            return self.total / self.count
