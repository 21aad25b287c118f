"""Binned periodic fields of one snapshot, their periodic x-derivatives and the surface.

The surface profile s(x) is the top of the pile per x bin: the height below which a
fraction ``quantile`` of the bin's disk area lies, with each disk's area placed at its top
(y + a). A disk thrown up carries about 1/20 of a bin's area in the main system (about 20
disks per 0.4 cm bin), so ``quantile = 0.9`` ignores up to two flying disks per bin where
the highest top (``quantile = 1``) follows every one of them; the centre of mass h moves
with them too, by their share of the bin's mass. The quantile is a configuration value
(the caller passes it); bench/waves_validation.py measures how s depends on it.
"""

from __future__ import annotations

import numpy as np

from granwave.scene import bin_edges  # the one bin count (config checks and fields)

#: The eight fields of the correlation analysis, in the order of docs/model.md.
FIELD_NAMES = ("Vx", "Vy", "m", "h", "dVx", "dVy", "dm", "dh")


def periodic_derivative(values: np.ndarray, dx: float) -> np.ndarray:
    """Central difference d/dx on a periodic grid (last axis), second-order in dx."""
    return (np.roll(values, -1, axis=-1) - np.roll(values, 1, axis=-1)) / (2.0 * dx)


def fill_periodic(values: np.ndarray) -> np.ndarray:
    """Replace NaN (empty bins) by periodic linear interpolation between filled bins."""
    good = np.isfinite(values)
    if good.all() or not good.any():
        return values
    n = values.size
    idx = np.arange(n)
    xg = idx[good]
    xp = np.concatenate([xg - n, xg, xg + n])
    fp = np.tile(values[good], 3)
    return np.interp(idx, xp, fp)


def surface_profile(
    x: np.ndarray, y: np.ndarray, radius: np.ndarray, width: float, bin_width: float,
    quantile: float,
) -> np.ndarray:
    """The surface s (cm) per periodic x bin: the height below which ``quantile`` of the
    bin's disk area lies, each disk's area counted at its top y + a.

    Disks are binned by centre, like the other fields. Within a bin the tops are sorted and
    s is the first top at which the cumulative area reaches ``quantile`` of the bin's area
    (so ``quantile = 1`` is the highest top). Empty bins are interpolated from their
    neighbours (:func:`fill_periodic`).
    """
    if not 0.0 < quantile <= 1.0:
        raise ValueError(f"quantile {quantile} must lie in (0, 1]")
    n, dx = bin_edges(width, bin_width)
    b = np.floor(np.mod(x, width) / dx).astype(int) % n
    top = y + radius
    area = radius**2
    order = np.lexsort((top, b))
    b_s, top_s, cum = b[order], top[order], np.cumsum(area[order])
    total = np.bincount(b, weights=area, minlength=n)
    before = np.concatenate([[0.0], np.cumsum(total)[:-1]])
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = (cum - before[b_s]) / total[b_s]
    # b + frac increases along the sorted disks; the first entry of bin j reaching the
    # quantile is where j + quantile would be inserted (a rounding margin keeps q = 1)
    idx = np.searchsorted(b_s + frac, np.arange(n) + quantile - 1e-12)
    out = np.full(n, np.nan)
    filled = total > 0
    out[filled] = top_s[np.minimum(idx[filled], top_s.size - 1)]
    return fill_periodic(out)


def binned_fields(
    x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray, mass: np.ndarray,
    width: float, bin_width: float, radius: np.ndarray | None = None,
    surface_quantile: float | None = None,
) -> dict[str, np.ndarray]:
    """V_x, V_y (cm/s), m (disks per cm), h (cm) on periodic bins, and their x-derivatives.

    V_x, V_y and h are mass-weighted means over the disks whose centres lie in a bin (the
    bin's momentum per mass and centre of mass); m is the number of centres per unit
    length. Empty bins take values interpolated from their neighbours so that the
    derivatives stay defined. Given ``radius`` (cm) and ``surface_quantile``, the result
    also holds the surface profile ``"s"`` (cm, :func:`surface_profile`).
    """
    n, dx = bin_edges(width, bin_width)
    b = np.floor(np.mod(x, width) / dx).astype(int) % n
    msum = np.bincount(b, weights=mass, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {
            "Vx": np.bincount(b, weights=mass * vx, minlength=n) / msum,
            "Vy": np.bincount(b, weights=mass * vy, minlength=n) / msum,
            "h": np.bincount(b, weights=mass * y, minlength=n) / msum,
        }
    out = {k: fill_periodic(v) for k, v in out.items()}
    out["m"] = np.bincount(b, minlength=n) / dx
    for name in ("Vx", "Vy", "m", "h"):
        out["d" + name] = periodic_derivative(out[name], dx)
    result = {name: out[name] for name in FIELD_NAMES}
    if radius is not None:
        if surface_quantile is None:
            raise ValueError("the surface profile needs surface_quantile")
        result["s"] = surface_profile(x, y, radius, width, bin_width, surface_quantile)
    return result
