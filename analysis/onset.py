"""Onset Γ of a wave state from its amplitude against Γ at one frequency.

Law: a supercritical (forward) bifurcation, whose amplitude grows as A ∝ (Γ − Γ_c)^½ just
above onset, so that A² is linear in Γ there. The measured A² also holds a background b
below onset: the noise left in the band after the noise subtraction and the layer's
finite-size fluctuations, whose powers add to the pattern's. The model is

    A²(Γ) = b + a · max(Γ − Γ_c, 0),    a ≥ 0,

fitted by least squares on A² (weighted by 1/σ(A²)² when the amplitudes' spreads are
given, σ(A²) = 2Aσ(A)). For a fixed Γ_c the model is linear in (b, a), so Γ_c is found by
scanning it over a fine grid between the smallest and largest Γ and keeping the least
squares: no starting guess, and the kink cannot trap a gradient search. Only points with
Γ ≤ ``gamma_max`` enter (the law holds near onset; far above it the amplitude saturates).
An onset at the edge of the sampled Γ (``bracketed`` false) is a bound, not a measurement.
The uncertainty of Γ_c is the standard deviation of bootstrap refits: each replicate
draws every point's A from a normal around the fitted curve's √A² with the point's spread
(when given), or adds resampled residuals to the fitted A² (otherwise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Points of the Γ_c scan between the smallest and largest Γ.
SCAN_POINTS = 2001


@dataclass(frozen=True)
class OnsetFit:
    """Fitted onset of A² = b + a · max(Γ − Γ_c, 0)."""

    gamma_c: float       # onset Γ
    gamma_c_err: float   # bootstrap standard deviation of Γ_c
    slope: float         # a (amplitude units² per unit Γ)
    background: float    # b (amplitude units²)
    points: int          # points fitted
    replicates: int      # bootstrap replicates
    residual_rms: float  # rms of the A² residuals (amplitude units²)
    bracketed: bool      # at least two points at Γ below Γ_c and two above


def _fit(gamma: np.ndarray, y: np.ndarray, w: np.ndarray) -> tuple[float, float, float]:
    """Least-squares (Γ_c, b, a) by the Γ_c scan, with a ≥ 0 (else the best flat line).

    For every Γ_c of the grid at once: the weighted normal equations of (b, a).
    """
    grid = np.linspace(gamma.min(), gamma.max(), SCAN_POINTS)
    ramp = np.clip(gamma[None, :] - grid[:, None], 0.0, None)        # [grid, point]
    sw, sy = w.sum(), (w * y).sum()
    sr, srr, sry = ramp @ w, (ramp**2) @ w, ramp @ (w * y)
    det = sw * srr - sr**2
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(det > 0, (sw * sry - sr * sy) / det, 0.0)
        b = np.where(det > 0, (srr * sy - sr * sry) / det, sy / sw)
    flat = a <= 0
    a = np.where(flat, 0.0, a)
    b = np.where(flat, sy / sw, b)
    res = (w[None, :] * (y[None, :] - b[:, None] - a[:, None] * ramp) ** 2).sum(axis=1)
    i = int(res.argmin())
    return float(grid[i]), float(b[i]), float(a[i])


def fit_onset(
    gamma: np.ndarray, amplitude: np.ndarray, spread: np.ndarray | None = None,
    gamma_max: float = np.inf, replicates: int = 400, seed: int = 0,
) -> OnsetFit:
    """Onset Γ_c of A²(Γ) = b + a · max(Γ − Γ_c, 0) (module docstring).

    Parameters
    ----------
    gamma, amplitude
        Γ and the pattern amplitude A (any length unit, e.g. cm) of each run.
    spread
        Standard deviation of each A (same unit), or None for unweighted residual
        bootstrap.
    gamma_max
        Only runs with Γ ≤ this are fitted (near onset).
    """
    gamma = np.asarray(gamma, float)
    amplitude = np.asarray(amplitude, float)
    keep = np.isfinite(gamma) & np.isfinite(amplitude) & (gamma <= gamma_max)
    if spread is not None:
        spread = np.asarray(spread, float)
        keep &= np.isfinite(spread) & (spread > 0)
    gamma, amplitude = gamma[keep], amplitude[keep]
    if gamma.size < 4 or np.unique(gamma).size < 3:
        raise ValueError(f"{gamma.size} usable points; need at least 4 at 3 Γ")
    y = amplitude**2
    if spread is not None:
        spread = spread[keep]
        sigma_y = np.sqrt((2 * amplitude * spread) ** 2 + spread**4)  # A² of A ± σ
        w = 1.0 / sigma_y**2
    else:
        w = np.ones_like(y)
    gc, b, a = _fit(gamma, y, w)
    model = b + a * np.clip(gamma - gc, 0.0, None)
    rng = np.random.default_rng(seed)
    boot = []
    for _ in range(replicates):
        if spread is not None:  # parametric: the fitted curve, each A drawn with its spread
            a_r = np.sqrt(np.clip(model, 0.0, None)) + spread * rng.standard_normal(y.size)
            y_r = a_r**2
        else:
            y_r = model + rng.choice(y - model, size=y.size, replace=True)
        boot.append(_fit(gamma, y_r, w)[0])
    bracketed = bool((gamma < gc).sum() >= 2 and (gamma > gc).sum() >= 2)
    return OnsetFit(float(gc), float(np.std(boot, ddof=1)), a, b, int(gamma.size),
                    replicates, float(np.sqrt(np.mean((y - model) ** 2))), bracketed)
