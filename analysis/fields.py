"""Binned periodic fields of one snapshot and their periodic x-derivatives."""

from __future__ import annotations

import numpy as np

#: The eight fields of the correlation analysis, in the order of docs/model.md.
FIELD_NAMES = ("Vx", "Vy", "m", "h", "dVx", "dVy", "dm", "dh")


def bin_edges(width: float, bin_width: float) -> tuple[int, float]:
    """(number of bins, exact bin width): the nearest whole number of bins across W."""
    n = max(1, int(round(width / bin_width)))
    return n, width / n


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


def binned_fields(
    x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray, mass: np.ndarray,
    width: float, bin_width: float,
) -> dict[str, np.ndarray]:
    """V_x, V_y (cm/s), m (disks per cm), h (cm) on periodic bins, and their x-derivatives.

    V_x, V_y and h are mass-weighted means over the disks whose centres lie in a bin (the
    bin's momentum per mass and centre of mass); m is the number of centres per unit
    length. Empty bins take values interpolated from their neighbours so that the
    derivatives stay defined.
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
    return {name: out[name] for name in FIELD_NAMES}
