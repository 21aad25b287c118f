"""What sets the peak of U at a landing (issue 20, item 4; docs/model.md, "Peak U and
the collision velocity").

Per steady landing: the peak of U, U at the landing's start, the landing layer's collision
velocity (:func:`analysis.events.collision_velocity`), the plate's impulse over the kick
(from the landing's start to the U peak) and over the whole contact (to take-off), the
surface's rms slope at t_b, and the rms over x of the V_y pattern (the layer landing
unevenly) and of the V_x pattern (the coherent flow) at t_b. Over the landings of a run:
the Pearson r of peak U with each of them and a least-squares fit of peak U on the
standardised predictors, each with a moving-block bootstrap error over consecutive
landings (:func:`block_bootstrap`; neighbouring landings are correlated through the
pattern they share).

Pure numpy; the observable that feeds it is :class:`analysis.observables.Impact`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: Consecutive landings per bootstrap block, and the replicates (fixed seed).
BOOT_BLOCK = 5
BOOT_REPLICATES = 400
BOOT_SEED = 20


def contact_end(p: np.ndarray, peak: int, stop: int, threshold: float) -> int:
    """The first series index after ``peak`` (and before ``stop``) at which the plate
    force is at most ``threshold`` (take-off); ``stop`` if none."""
    below = np.nonzero(p[peak:stop] <= threshold)[0]
    return peak + int(below[0]) if below.size else stop


def impulse(t: np.ndarray, p: np.ndarray, first: int, last: int) -> float:
    """∫ p dt (dyn s) over the series rows ``first`` … ``last`` (trapezoids)."""
    seg = slice(first, last + 1)
    return float(np.trapezoid(p[seg], t[seg])) if last > first else 0.0


def rms_pattern(profile: np.ndarray) -> float:
    """Root mean square over x of a profile less its mean."""
    return float(np.sqrt(np.mean((profile - np.mean(profile)) ** 2)))


def rms_slope(profile: np.ndarray, dx: float) -> float:
    """Root mean square over x of a periodic profile's central-difference slope."""
    d = (np.roll(profile, -1) - np.roll(profile, 1)) / (2.0 * dx)
    return float(np.sqrt(np.mean(d**2)))


def pearson_cols(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Pearson r of ``y`` (n,) with each column of ``x`` (n, k); NaN where constant."""
    yc = y - y.mean()
    xc = x - x.mean(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (yc @ xc) / np.sqrt(np.sum(yc**2) * np.sum(xc**2, axis=0))


def standardised_fit(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of standardised ``y`` on the standardised columns of
    ``x`` (n, k), followed by the fit's R²: k + 1 numbers (NaN if a column is constant
    or n ≤ k + 1)."""
    n, k = x.shape
    sx, sy = x.std(axis=0), y.std()
    if n <= k + 1 or not (np.all(sx > 0) and sy > 0):
        return np.full(k + 1, np.nan)
    z, zy = (x - x.mean(axis=0)) / sx, (y - y.mean()) / sy
    beta, *_ = np.linalg.lstsq(z, zy, rcond=None)
    r2 = 1.0 - np.sum((zy - z @ beta) ** 2) / np.sum(zy**2)
    return np.append(beta, r2)


def block_bootstrap(rows: np.ndarray, statistic: Callable[[np.ndarray], np.ndarray],
                    block: int = BOOT_BLOCK, replicates: int = BOOT_REPLICATES,
                    seed: int = BOOT_SEED) -> np.ndarray:
    """Moving-block bootstrap standard error of ``statistic(rows)``, elementwise.

    Each replicate strings together random runs of ``block`` consecutive rows (circular)
    up to the original length; the error is the replicates' standard deviation (NaN
    replicates left out). NaN with fewer than 2 blocks' worth of rows.
    """
    n = len(rows)
    shape = np.shape(statistic(rows))
    if n < 2 * block:
        return np.full(shape, np.nan)
    rng = np.random.default_rng(seed)
    starts = rng.integers(0, n, size=(replicates, -(-n // block)))
    idx = ((starts[:, :, None] + np.arange(block)) % n).reshape(replicates, -1)[:, :n]
    theta = np.array([statistic(rows[i]) for i in idx])
    finite = np.isfinite(theta)
    count = finite.sum(axis=0)
    mean = np.where(finite, theta, 0.0).sum(axis=0) / np.maximum(count, 1)
    var = np.where(finite, (theta - mean) ** 2, 0.0).sum(axis=0) / np.maximum(count - 1, 1)
    return np.where(count > 1, np.sqrt(var), np.nan)


#: The per-landing quantities whose Pearson r with peak U a run reports.
PREDICTORS = ("collision_velocity", "impulse_kick", "impulse_contact", "slope_s_rms",
              "v_slope", "Vy_spread", "Vx_rms_before", "U_before")
#: The predictors of the standardised fit of peak U.
FIT = ("collision_velocity", "impulse_kick", "slope_s_rms", "Vy_spread", "U_before")


def landing_row(t: np.ndarray, p: np.ndarray, u: np.ndarray, start: int, peak: int,
                u_peak: int, stop: int, threshold: float) -> dict[str, float]:
    """One landing's U and force measures from the series.

    Parameters
    ----------
    t, p, u : numpy.ndarray
        Time (s), plate force (dyn) and U / v0 of the series.
    start, peak, u_peak : int
        The landing's start, force peak and U peak (series rows).
    stop : int
        The next landing's start (the contact ends by then).
    threshold : float
        The plate force (dyn) at or below which the pile is airborne (take-off).

    Returns
    -------
    dict
        ``peak_U`` and ``U_before`` (at the start; / v0), the impulses ∫ p dt over the
        kick (start → U peak) and over the contact (start → take-off) in dyn s, and the
        contact's duration (s).
    """
    end = contact_end(p, peak, stop, threshold)
    return {"peak_U": float(u[u_peak]), "U_before": float(u[start]),
            "impulse_kick": impulse(t, p, start, u_peak),
            "impulse_contact": impulse(t, p, start, end), "contact": float(t[end] - t[start])}


def impact_scalars(y: np.ndarray, x: np.ndarray, names: tuple[str, ...],
                   fit: tuple[str, ...] = FIT) -> dict[str, float]:
    """Pearson r of peak U ``y`` (n,) with each column of ``x`` (n, k; ``names``), and the
    standardised fit of ``y`` on the ``fit`` columns that are finite throughout, each with
    its block bootstrap error (``_err``): ``r_<name>``, ``beta_<name>`` (NaN for a fit
    column left out) and ``r2``."""
    cols = [names.index(n) for n in fit if np.all(np.isfinite(x[:, names.index(n)]))]
    rows = np.column_stack([y, x])

    def stat(m: np.ndarray) -> np.ndarray:
        beta = standardised_fit(m[:, 0], m[:, 1:][:, cols]) if cols else np.array([np.nan])
        return np.concatenate([pearson_cols(m[:, 0], m[:, 1:]), beta])

    value, err = stat(rows), block_bootstrap(rows, stat)
    out: dict[str, float] = {}
    for k, name in enumerate(names):
        out[f"r_{name}"], out[f"r_{name}_err"] = float(value[k]), float(err[k])
    fitted = dict(zip([names[c] for c in cols], range(len(names), len(names) + len(cols)),
                      strict=True))
    for name in fit:
        k = fitted.get(name)
        out[f"beta_{name}"] = float(value[k]) if k is not None else np.nan
        out[f"beta_{name}_err"] = float(err[k]) if k is not None else np.nan
    out["r2"], out["r2_err"] = float(value[-1]), float(err[-1])
    return out
