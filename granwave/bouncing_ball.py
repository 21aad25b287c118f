"""The inelastic bouncing ball on a sinusoidal plate, solved exactly (event-driven, no MD).

The reference for the single-disk and narrow-tube checks (docs/model.md; Mehta & Luck). The
plate follows the project's phase convention y_p = A (1 − cos φ), φ = 2πft. Lengths are in
units of g/ω², velocities of g/ω and time of 1/ω (ω = 2πf), so the plate is
y_p = Γ (1 − cos φ) and the ball falls as −s²/2.

Between impacts the ball flies ballistically; the next impact is the first root of the
ball's height above the plate, bracketed on a grid and polished with Brent's method to
machine precision. An impact reverses the relative velocity times e. When the rebound
speed drops below ``STICK_SPEED`` (the end of a chattering sequence, whose total duration
is finite for e < 1) and the plate pushes up harder than gravity pulls down, the ball
rides with the plate until the plate's downward acceleration reaches g (Γ cos φ = −1),
then takes off.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

#: Rebound speed (units g/ω) below which a chattering ball is taken to have stuck.
STICK_SPEED = 1e-9
#: Longest flight searched for an impact (radians of plate phase).
MAX_FLIGHT = 40 * math.pi
#: Grid points of one scan window for the next impact (:func:`_next_impact`), and of its
#: first piece.
SCAN_POINTS = 4096
FIRST_SCAN = 32


@dataclass(frozen=True)
class Impact:
    """One impact: plate phase φ (rad), the flight before it (rad) and the arrival speed
    relative to the plate (units g/ω, positive)."""

    phase: float
    flight: float
    speed: float


def _series(s):
    """sin(s) − s by its Taylor series, for |s| < 0.1."""
    s2 = s * s
    return -s * s2 / 6.0 * (1.0 - s2 / 20.0 * (1.0 - s2 / 42.0 * (1.0 - s2 / 72.0)))


def _sin_minus_x(s: np.ndarray) -> np.ndarray:
    """sin(s) − s without cancellation for small s (series below 0.1), elementwise. Each
    form is evaluated only where it is used (the scans' windows lie nearly all beyond
    0.1): the same numbers, several times faster than evaluating both everywhere."""
    out = np.sin(s) - s
    small = np.abs(s) < 0.1
    if small.any():
        out[small] = _series(s[small])
    return out


def _gap(s, phi0: float, w0: float, gamma: float):
    """Height of the ball above the plate a time s after leaving it at φ0 with relative
    speed w0 (dimensionless units), written without cancellation for small s: the
    chattering flights are as short as 1e-9 rad. A scalar s (the root search's calls)
    is evaluated with math, the same operations without numpy's per-call cost."""
    if isinstance(s, float) or np.ndim(s) == 0:  # brentq's floats skip np.ndim's asarray
        s = float(s)
        half, sin_minus_s = math.sin(0.5 * s), (_series(s) if abs(s) < 0.1
                                                 else math.sin(s) - s)
    else:
        s = np.asarray(s, float)
        half, sin_minus_s = np.sin(0.5 * s), _sin_minus_x(s)
    return (w0 * s - 0.5 * s * s - 2.0 * gamma * math.cos(phi0) * half ** 2
            - gamma * math.sin(phi0) * sin_minus_s)


def _rel_speed(s: float, phi0: float, w0: float, gamma: float) -> float:
    """d/ds of :func:`_gap`: the ball's speed relative to the plate."""
    return w0 - s - 2.0 * gamma * math.cos(phi0 + 0.5 * s) * math.sin(0.5 * s)


def _next_impact(phi0: float, w0: float, gamma: float) -> float:
    """Flight time until the ball, leaving the plate at φ0 with relative speed w0 ≥ 0,
    touches it again.

    The gap is scanned on the grid s = start + k h, k = 0 … SCAN_POINTS − 1, window after
    window, for its first negative value; within a window the grid is evaluated in pieces
    of FIRST_SCAN, 2 FIRST_SCAN, … points, which stops at the first piece with a negative
    value. The grid's points are the same floats either way, so the root is to the last
    bit that of one whole-window scan, at a fraction of its cost for the chattering
    flights, whose impact lies a few grid steps from take-off."""
    curvature = 1.0 + gamma * math.cos(phi0)  # −z''(0): > 0 means the plate catches up
    estimate = 2.0 * w0 / curvature if curvature > 0 else math.inf
    h = min(0.01, 0.25 * estimate) if w0 > 0 else 0.01
    start = h
    while start < MAX_FLIGHT:
        k0, n = 0, FIRST_SCAN
        while k0 < SCAN_POINTS:
            s = start + h * np.arange(k0, k0 + n)
            neg = np.nonzero(_gap(s, phi0, w0, gamma) < 0)[0]
            if neg.size:
                k = k0 + int(neg[0])
                if k == 0 and start == h:
                    raise RuntimeError(f"impact closer than {h:g} rad to take-off at φ = {phi0}")
                lo = start + h * (k - 1) if k > 0 else start - h
                return brentq(_gap, lo, s[neg[0]], args=(phi0, w0, gamma), xtol=1e-15,
                              rtol=1e-15, maxiter=200)
            k0, n = k0 + n, min(2 * n, SCAN_POINTS - k0 - n)
        start = start + h * (SCAN_POINTS - 1) + h
        h = 0.01
    raise RuntimeError(f"no impact within {MAX_FLIGHT:g} rad (Γ = {gamma})")


def takeoff_phase(phi: float, gamma: float) -> float:
    """First phase ≥ φ at which the plate's acceleration falls to −g while decreasing."""
    if gamma <= 1.0:
        raise ValueError(f"Γ = {gamma} ≤ 1: the ball never leaves the plate")
    base = math.acos(-1.0 / gamma)  # in (π/2, π): acceleration decreasing through −g
    k = math.ceil((phi - base) / (2 * math.pi))
    return base + 2 * math.pi * k


def bounce(gamma: float, e: float, phi_start: float = 0.0) -> Iterator[Impact]:
    """Impacts of a ball starting at rest on the plate, in order, without end.

    Chattering micro-impacts are included (with tiny flights); see :func:`landings`.
    """
    phi, w = takeoff_phase(phi_start, gamma), 0.0
    while True:
        if w < STICK_SPEED and 1.0 + gamma * math.cos(phi) >= 0:
            phi, w = takeoff_phase(phi, gamma), 0.0  # stuck: ride to the next take-off
        s = _next_impact(phi, w, gamma)
        phi_hit = phi + s
        w_in = _rel_speed(s, phi, w, gamma)  # negative on arrival
        yield Impact(phi_hit, s, -w_in)
        phi, w = phi_hit, -e * w_in
        if e == 0.0 and 1.0 + gamma * math.cos(phi) < 0:
            w = 0.0  # completely inelastic: leaves at once where the plate outruns g


def landings(gamma: float, e: float, n: int, min_flight: float = 0.4 * math.pi,
             max_impacts: int = 1_000_000) -> np.ndarray:
    """Phases (rad) of the first ``n`` landings: impacts that end a flight longer than
    ``min_flight`` (a fifth of a period), so the rebound hops and the chattering that
    follow a landing are not counted. The MD analysis likewise counts force peaks at
    least a fifth of a period apart (analysis.events.collision_intervals).

    Raises
    ------
    RuntimeError
        If ``max_impacts`` impacts bring fewer than ``n`` landings.
    """
    out = np.empty(n)
    found = 0
    for count, impact in enumerate(bounce(gamma, e)):
        if impact.flight > min_flight:
            out[found] = impact.phase
            found += 1
            if found == n:
                return out
        if count >= max_impacts:
            break
    raise RuntimeError(f"only {found} of {n} landings in {max_impacts} impacts (Γ = {gamma})")


def landing_intervals(
    gamma: float, e: float, flights: int = 300, transient: int = 500,
) -> np.ndarray:
    """Times between successive landings, in periods, after a transient: the
    bifurcation-diagram ordinate (one value for period 1, two alternating for period 2)."""
    return np.diff(landings(gamma, e, transient + flights + 1)[transient:]) / (2 * math.pi)


def period_doubling_inelastic() -> float:
    """Exact first period doubling of the completely inelastic ball (e = 0): √(4 + π²).

    The period-1 orbit leaves the plate at φ* with the plate's speed Γ sin φ* and lands one
    period later, so Γ sin φ* = π. Launching at φ + dφ changes the flight by Γ cos φ* dφ,
    so the orbit's multiplier is 1 + Γ cos φ* = 1 − √(Γ² − π²), which is −1 at Γ² = 4 + π².
    """
    return math.sqrt(4.0 + math.pi**2)


def alternation(intervals: np.ndarray) -> float:
    """Mean |Δ_{k+1} − Δ_k| of successive intervals (periods): 0 for period 1."""
    return float(np.mean(np.abs(np.diff(intervals)))) if intervals.size > 1 else float("nan")


def first_period_doubling(
    e: float, lo: float, hi: float, tol: float = 1e-4, threshold: float = 1e-3,
) -> float:
    """Γ of the first period doubling in [lo, hi], by bisection on :func:`alternation`.

    ``lo`` must be period 1 and ``hi`` period 2 (alternation above ``threshold``).
    """
    a_lo = alternation(landing_intervals(lo, e))
    a_hi = alternation(landing_intervals(hi, e))
    if not (a_lo < threshold < a_hi):
        raise ValueError(f"[{lo}, {hi}] does not bracket a period doubling: "
                         f"alternation {a_lo:.3g} at {lo}, {a_hi:.3g} at {hi}")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if alternation(landing_intervals(mid, e)) > threshold:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)
