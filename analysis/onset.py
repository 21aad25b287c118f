"""Onset Γ of a wave state from its amplitude against Γ at one frequency.

Law: a supercritical (forward) bifurcation, whose amplitude grows as A ∝ (Γ − Γ_c)^½ just
above onset, so that A² is linear in Γ there. The measured A² also holds a background b
below onset: the noise left in the band after the noise subtraction and the layer's
finite-size fluctuations, whose powers add to the pattern's. The model is

    A²(Γ) = b + a · max(Γ − Γ_c, 0),    a ≥ 0,

fitted by least squares on A², weighted by 1/σ(A²)² when the amplitudes' errors are given.
For a fixed Γ_c the model is linear in (b, a), so Γ_c is found by scanning it over a fine
grid between the smallest and largest Γ and keeping the least squares: no starting guess,
and the kink cannot trap a gradient search. Only points with Γ ≤ ``gamma_max`` enter (the
law holds near onset; far above it the amplitude saturates). An onset with fewer than two
points on either side (``bracketed`` false) is a bound, not a measurement.

Errors. A run's A is measured over its whole steady window; its spread s is the standard
deviation of the same amplitude over n blocks of 4 periods (``analysis.waves``). A² is the
mean of the blocks' A_i², so the standard error of A is that of a mean over n blocks,
σ(A) = s/√n (the blocks taken as independent), not s, which is the scatter of one block.
A measured Â = A + ε with ε ~ N(0, σ²) has var(Â²) = 4A²σ² + 2σ⁴ (the second term is
the variance of ε², and dominates where A ≲ σ: a flat layer), so
σ(A²) = √(4A²σ² + 2σ⁴). A point without a usable σ(A) (σ = 0: every block's pattern was
clipped to zero by the noise subtraction, a flat layer; NaN: a single block) is kept with
the floor σ(A) = ``floor`` (by default the median of the points' positive σ(A)): its
A² is known no better than the noise of the other runs lets one know it, and dropping it
would drop exactly the flat-layer points that fix b. Where the weighted residuals scatter
more than the errors allow (χ²/(N − 3) > 1: blocks correlated over more than 4 periods,
or the law only approximate), every σ is enlarged by √(χ²/(N − 3)) (the Birge ratio)
before the bootstrap, so that the error covers the scatter the data show. The uncertainty
of Γ_c is the standard deviation of bootstrap refits: each replicate draws every point's A
from a normal around the fitted curve's √A² with that point's (enlarged) σ(A), or, with
no errors given, adds resampled residuals to the fitted A².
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
    gamma_c_err: float   # bootstrap standard deviation of Γ_c (NaN with no replicates)
    slope: float         # a (amplitude units² per unit Γ)
    background: float    # b (amplitude units²)
    points: int          # points fitted
    replicates: int      # bootstrap replicates
    residual_rms: float  # rms of the A² residuals (amplitude units²)
    bracketed: bool      # at least two points at Γ below Γ_c and two above
    chi2_red: float = np.nan  # χ²/(N − 3) of the weighted fit (NaN unweighted)
    floored: int = 0     # points whose σ(A) is the floor (flat layer, no usable spread)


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


def amplitude_sigma(spread: np.ndarray, blocks: np.ndarray | float | None) -> np.ndarray:
    """Standard error σ(A) of a run's amplitude from its spread over ``blocks`` blocks:
    s/√n (module docstring); s itself where the block count is unknown."""
    spread = np.asarray(spread, float)
    if blocks is None:
        return spread
    n = np.broadcast_to(np.asarray(blocks, float), spread.shape)
    return np.where(np.isfinite(n) & (n >= 1), spread / np.sqrt(np.where(n >= 1, n, 1.0)),
                    spread)


def squared_sigma(amplitude: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """σ(A²) of a measured A with standard error σ: √(4A²σ² + 2σ⁴)."""
    return np.sqrt(4.0 * amplitude**2 * sigma**2 + 2.0 * sigma**4)


def _floored_sigma(spread: np.ndarray, keep: np.ndarray,
                   blocks: np.ndarray | float | None,
                   floor: float | None) -> tuple[np.ndarray | None, int]:
    """σ(A) of the kept runs (:func:`amplitude_sigma`), those without a positive finite
    one set to ``floor`` (by default the median of the others'), and how many were; None
    (an unweighted fit) where no run has one."""
    b_keep = blocks
    if blocks is not None and np.ndim(blocks):
        b_keep = np.asarray(blocks, float)[keep]
    sigma = amplitude_sigma(np.asarray(spread, float)[keep], b_keep)
    usable = np.isfinite(sigma) & (sigma > 0)
    if floor is None or not (np.isfinite(floor) and floor > 0):
        floor = float(np.median(sigma[usable])) if usable.any() else np.nan
    if not np.isfinite(floor):  # no point has an error: unweighted
        return None, 0
    return np.where(usable, sigma, floor), int((~usable).sum())


def _bootstrap(gamma: np.ndarray, y: np.ndarray, w: np.ndarray, model: np.ndarray,
               sigma: np.ndarray | None, chi2_red: float, replicates: int,
               seed: int) -> list[float]:
    """Γ_c of ``replicates`` refits: parametric where σ(A) is known (the fitted curve,
    each A drawn with its σ scaled up by √χ²_red where that exceeds 1), else the fitted
    curve plus residuals drawn with replacement."""
    rng = np.random.default_rng(seed)
    boot = []
    for _ in range(replicates):
        if sigma is not None:
            scale = np.sqrt(max(chi2_red, 1.0))
            a_r = np.sqrt(np.clip(model, 0.0, None)) + scale * sigma * rng.standard_normal(
                y.size)
            y_r = a_r**2
        else:
            y_r = model + rng.choice(y - model, size=y.size, replace=True)
        boot.append(_fit(gamma, y_r, w)[0])
    return boot


def fit_onset(
    gamma: np.ndarray, amplitude: np.ndarray, spread: np.ndarray | None = None,
    gamma_max: float = np.inf, replicates: int = 400, seed: int = 0,
    blocks: np.ndarray | float | None = None, floor: float | None = None,
) -> OnsetFit:
    """Onset Γ_c of A²(Γ) = b + a · max(Γ − Γ_c, 0) (module docstring).

    Parameters
    ----------
    gamma, amplitude
        Γ and the pattern amplitude A (any length unit, e.g. cm) of each run.
    spread
        Each A's spread over its blocks (same unit), or None for an unweighted residual
        bootstrap. With ``blocks`` the standard error of A is spread/√blocks; without,
        ``spread`` is taken as that standard error.
    gamma_max
        Only runs with Γ ≤ this are fitted (near onset).
    replicates
        Bootstrap replicates; 0 fits Γ_c only (``gamma_c_err`` NaN).
    blocks
        Blocks behind each spread (a number or one per run).
    floor
        σ(A) of the points without a positive finite one (a flat layer); by default the
        median of the others' positive σ(A).
    """
    gamma = np.asarray(gamma, float)
    amplitude = np.asarray(amplitude, float)
    keep = np.isfinite(gamma) & np.isfinite(amplitude) & (gamma <= gamma_max)
    gamma, amplitude = gamma[keep], amplitude[keep]
    if gamma.size < 4 or np.unique(gamma).size < 3:
        raise ValueError(f"{gamma.size} usable points; need at least 4 at 3 Γ")
    y = amplitude**2
    sigma, floored = (_floored_sigma(spread, keep, blocks, floor) if spread is not None
                      else (None, 0))
    w = 1.0 / squared_sigma(amplitude, sigma) ** 2 if sigma is not None else np.ones_like(y)
    gc, b, a = _fit(gamma, y, w)
    model = b + a * np.clip(gamma - gc, 0.0, None)
    chi2_red = (float((w * (y - model) ** 2).sum() / (y.size - 3)) if sigma is not None
                else np.nan)
    boot = _bootstrap(gamma, y, w, model, sigma, chi2_red, replicates, seed)
    bracketed = bool((gamma < gc).sum() >= 2 and (gamma > gc).sum() >= 2)
    err = float(np.std(boot, ddof=1)) if replicates > 1 else np.nan
    return OnsetFit(float(gc), err, a, b, int(gamma.size), replicates,
                    float(np.sqrt(np.mean((y - model) ** 2))), bracketed, chi2_red, floored)
