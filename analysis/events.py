"""Pile–plate collisions from the plate force p(t), and what happens at each of them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks


@dataclass(frozen=True)
class Collision:
    """One pile–plate collision. Times in s, indices into the time series."""

    start: int  # last sample before the peak where p is at most the pile's weight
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
    peaks, _ = find_peaks(p, height=(1.0 + gamma) * weight,
                          distance=max(1, int(min_separation * period / dt)))
    return peaks


def collisions(
    t: np.ndarray, p: np.ndarray, u: np.ndarray, weight: float, gamma: float, period: float,
) -> list[Collision]:
    """Each collision's start, force peak and the following peak of U(t).

    The start is the last sample before the force peak at which p ≤ M g: the pile was in
    flight (or merely resting) just before it. The U peak is the maximum of U within a
    quarter period after the force peak, where the sharp rise of U ends.
    """
    dt = float(np.median(np.diff(t)))
    window = max(1, int(0.25 * period / dt))
    out = []
    for k in collision_times(t, p, weight, gamma, period):
        below = np.nonzero(p[:k] <= weight)[0]
        start = int(below[-1]) if below.size else 0
        stop = min(len(u), k + window)
        out.append(Collision(start, int(k), int(k + np.argmax(u[k:stop]))))
    return out


def rise_times(t: np.ndarray, u: np.ndarray, events: list[Collision]) -> np.ndarray:
    """Time (s) of the steepest rise of U(t) between each collision's start and U peak."""
    du = np.gradient(u, t)
    return np.array([t[c.start + int(np.argmax(du[c.start:c.u_peak + 1]))] for c in events])


def collision_velocity(
    t: np.ndarray, com_y: np.ndarray, v_plate: np.ndarray, events: list[Collision],
) -> np.ndarray:
    """Pile–plate approach speed (cm/s) at each collision's start: v_plate − v_com."""
    v_com = np.gradient(com_y, t)
    return np.array([v_plate[c.start] - v_com[c.start] for c in events])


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
