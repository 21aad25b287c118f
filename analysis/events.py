"""Pile–plate collisions from the plate force p(t), and what happens at each of them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The plate force below which the pile counts as in flight, as a fraction of its weight
#: M g. Measured on the 800-disk runs of bench/convergence.py (Γ = 2, seed 2, 120 periods;
#: Γ = 3, seed 1, first 46): between the last contact of one landing and the first of the
#: next, p = 0 exactly in 97.2 % (Γ = 2) and 93.2 % (Γ = 3) of the series samples and
#: p ≤ 0.05 M g in 99.3 % and 97.3 % (the rest: single disks bouncing on the plate, up to
#: 2–4 M g for a sample). Any ε from 0.01 to 0.1 puts the start on the same sample as the
#: last p = 0 (median over 119 and 45 landings); ε = 1 (the old p ≤ M g) lands a median
#: 14 (Γ = 2) and 33 (Γ = 3) samples, up to 0.11 T, up the rising edge. 0.05 M g, the
#: weight of 40 of the 800 disks, tolerates a few disks left on the plate.
FLIGHT_FRACTION = 0.05


@dataclass(frozen=True)
class Collision:
    """One pile–plate landing. Indices into the time series."""

    start: int  # last sample before the force peak with p ≤ ε M g: the pile still in flight
    peak: int   # maximum of p(t)
    u_peak: int  # maximum of U(t) in the quarter period after the peak


def collision_times(
    t: np.ndarray, p: np.ndarray, weight: float, gamma: float, period: float,
    min_separation: float = 0.5,
) -> np.ndarray:
    """Indices of the peaks of p(t) that are pile–plate collisions.

    A collision is a maximum of p higher than (1 + Γ) M g, the largest force the plate can
    exert while merely carrying the pile (M (g + a) with |a| ≤ Γ g), and at least
    ``min_separation`` periods after the previous one (by default half a period: one
    impact per period at most; a second, weaker bounce within it is not a new collision).

    Parameters
    ----------
    t, p : arrays
        Time (s) and total vertical force of the plate on the pile (dyn).
    weight : float
        M g (dyn).
    gamma : float
        Dimensionless peak plate acceleration Γ.
    period : float
        Vibration period T (s).
    """
    dt = float(np.median(np.diff(t)))
    return find_peaks(p, (1.0 + gamma) * weight, max(1, int(min_separation * period / dt)))


def find_peaks(x: np.ndarray, height: float, distance: int) -> np.ndarray:
    """Indices of the local maxima of ``x`` at least ``height`` high and at least
    ``distance`` samples apart, the highest first: scipy.signal.find_peaks(x, height=,
    distance=), step for step (tests/test_events.py checks the two agree). scipy.signal
    costs about 2 s of CPU to import, in every analysis job's process.

    A maximum is a run of equal values with a lower neighbour on each side (not at either
    end of ``x``), at the run's middle sample (rounded down). Going through the maxima by
    height, from the highest (ties in np.argsort's order, as scipy's), each one still kept
    removes every other within ``distance`` samples of it.
    """
    x = np.ascontiguousarray(x, dtype=float)
    starts = np.concatenate(([0], np.flatnonzero(x[1:] != x[:-1]) + 1))
    ends = np.concatenate((starts[1:] - 1, [x.size - 1]))
    inner = (starts > 0) & (ends < x.size - 1)
    starts, ends = starts[inner], ends[inner]
    maxima = (x[starts - 1] < x[starts]) & (x[ends + 1] < x[ends])
    peaks = (starts[maxima] + ends[maxima]) // 2
    peaks = peaks[x[peaks] >= height]
    keep = np.ones(peaks.size, dtype=bool)
    at = peaks.tolist()
    for j in np.argsort(x[peaks])[::-1].tolist():
        if not keep[j]:
            continue
        k = j - 1
        while k >= 0 and at[j] - at[k] < distance:
            keep[k] = False
            k -= 1
        k = j + 1
        while k < len(at) and at[k] - at[j] < distance:
            keep[k] = False
            k += 1
    return peaks[keep]


def collisions(
    t: np.ndarray, p: np.ndarray, u: np.ndarray, weight: float, gamma: float, period: float,
    flight_fraction: float = FLIGHT_FRACTION,
) -> list[Collision]:
    """The landings among the collisions of :func:`collision_times`: start, peak, U peak.

    The start is where the force first rises from flight: the last sample before the force
    peak (and after the previous one) with p ≤ ``flight_fraction`` · M g. A force peak with
    no such sample since the previous peak had no flight before it and is not a landing
    (the plate starting to push the resting pile at t ≈ 0.03 T). The U peak is the maximum
    of U within a quarter period after the force peak, where the sharp rise of U ends.
    """
    dt = float(np.median(np.diff(t)))
    window = max(1, int(0.25 * period / dt))
    out = []
    previous = 0
    for k in collision_times(t, p, weight, gamma, period):
        flight = np.nonzero(p[previous:k] <= flight_fraction * weight)[0]
        if flight.size:
            start = previous + int(flight[-1])
            stop = min(len(u), k + window)
            out.append(Collision(start, int(k), int(k + np.argmax(u[k:stop]))))
        previous = int(k)
    return out


def rise_times(t: np.ndarray, u: np.ndarray, events: list[Collision]) -> np.ndarray:
    """Time (s) of the steepest rise of U(t) between each collision's start and U peak."""
    du = np.gradient(u, t)
    return np.array([t[c.start + int(np.argmax(du[c.start:c.u_peak + 1]))] for c in events])


def bottom_layer_vy(
    x: np.ndarray, y: np.ndarray, vy: np.ndarray, mass: np.ndarray, width: float,
    bin_width: float, depth: float,
) -> float:
    """Mass-weighted mean v_y (cm/s) of the layer that lands first: the disks less than
    ``depth`` (cm) above the lowest disk of their x bin (``bin_width`` cm)."""
    n = max(1, int(round(width / bin_width)))
    b = np.floor(np.mod(x, width) / (width / n)).astype(int) % n
    lowest = np.full(n, np.inf)
    np.minimum.at(lowest, b, y)
    sel = y - lowest[b] < depth
    return float(np.sum(mass[sel] * vy[sel]) / np.sum(mass[sel]))


def collision_velocity(
    t_start: np.ndarray, t_snap: np.ndarray, vy_snap: np.ndarray, v_plate: np.ndarray,
    gravity: float,
) -> np.ndarray:
    """Approach speed (cm/s) of the landing layer onto the plate at each collision start.

    The layer's mean v_y at the snapshot before the start (``t_snap``, ``vy_snap``) is
    carried to the start by free fall (the layer is in flight in between), and taken
    relative to the plate's velocity there: v_plate(t_start) − v_y(t_start) > 0.
    """
    v_land = np.asarray(vy_snap) - gravity * (np.asarray(t_start) - np.asarray(t_snap))
    return np.asarray(v_plate) - v_land


def collision_intervals(
    t: np.ndarray, p: np.ndarray, weight: float, gamma: float, period: float,
    transient: float = 0.0, min_separation: float = 0.4,
) -> np.ndarray:
    """Times between successive collisions (periods) after ``transient`` (s): the MD
    counterpart of :func:`granwave.bouncing_ball.landing_intervals`.

    Collisions are force peaks above (1 + Γ) M g at least ``min_separation`` periods
    apart: short enough to keep the 0.49 T flights of the period-2 state, long enough to
    merge the secondary peaks that a pile's internal collisions add to each landing.
    """
    times = t[collision_times(t, p, weight, gamma, period, min_separation)]
    return np.diff(times[times >= transient]) / period
