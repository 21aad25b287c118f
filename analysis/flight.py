"""The pile's flights read from its centre of mass and the plate force (docs/model.md: "the pile's
flight read from its centre of mass relative to the plate").

The pile is in flight while the plate force p(t) is below a small fraction of its weight
M g. A flight is timed from the pile's last contact with the plate (p reaching zero) to its
first one again, linearly interpolated between samples; flights shorter than a fifth of a
period are the rebound hops and chattering that follow a landing, as in
:func:`granwave.bouncing_ball.landings`, and are not counted (the next flight then starts
at the end of the last hop, as the exact map's does). Unlike force peaks, this ignores the
pile's internal collisions: only the plate's contact with the pile counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Plate force, as a fraction of the pile's weight, below which the pile is airborne. It
#: only decides whether the pile flies; the flight is timed from p's zero crossings. In the
#: 28 runs of the smoke bench (bench/results/tube_smoke.md: depths 1 and 10, periodic and
#: walled, 7 Γ from 2.5 to 4.5) fractions 0.01, 0.02 and 0.05 find the same flights in every
#: run, and their mean duration moves by at most 0.005 T from 0.01 to 0.05; at 0.1–0.2 one
#: run gains a flight and the mean moves by up to 0.04 T (contacts that unload slowly, p
#: lingering below 0.2 M g, begin to count as flight). 0.05 is the largest value inside
#: that plateau, the least sensitive to a straggler resting on the plate.
FRACTION = 0.05
#: Plate force (fraction of M g) taken as no contact at all: the flight's ends.
ZERO = 1e-9
#: Flights shorter than this many periods are rebound hops, not flights.
MIN_FLIGHT = 0.2
#: Contact phases carrying less impulse than this fraction of M g T are stragglers.
IMPULSE = 0.1


@dataclass(frozen=True)
class Flights:
    """Per flight: take-off and landing times (s), duration (s), the highest centre of mass
    relative to the plate during the flight (cm) and its rise above the take-off height (cm)."""

    takeoff: np.ndarray
    landing: np.ndarray
    duration: np.ndarray
    apex: np.ndarray
    rise: np.ndarray

    def __len__(self) -> int:
        return int(self.takeoff.size)


def _crossing(t: np.ndarray, p: np.ndarray, i: int, level: float) -> float:
    """Time (s) at which p crosses ``level`` between samples i − 1 and i (linear)."""
    p0, p1 = p[i - 1], p[i]
    if p1 == p0:
        return float(t[i])
    return float(t[i - 1] + (level - p0) / (p1 - p0) * (t[i] - t[i - 1]))


def _contact_ends(
    t: np.ndarray, p: np.ndarray, up: int, down: int, level: float, weight: float,
) -> tuple[float, float]:
    """(take-off, landing) times (s) of the airborne run of samples [up, down).

    Where p reaches zero inside the run (no disk touches the plate), the flight is timed
    from the last contact to the first one: p's crossings of ZERO · M g, so that the
    threshold only decides *whether* the pile flies, not *when* (a resting pile unloads
    linearly: timing at the threshold would make every take-off early by about
    fraction / (Γ sin φ*) rad, 0.0035 T at Γ = 2.5). Otherwise the threshold crossings.
    """
    eps = ZERO * weight
    free = np.nonzero(p[up:down] <= eps)[0]
    if free.size == 0:
        return _crossing(t, p, up, level), _crossing(t, p, down, level)
    first, last = up + int(free[0]), up + int(free[-1])
    t_off = _crossing(t, p, first, eps) if first > 0 else float(t[first])
    return t_off, _crossing(t, p, last + 1, eps)


def flights(
    t: np.ndarray, p: np.ndarray, h: np.ndarray, weight: float, period: float,
    fraction: float = FRACTION, min_flight: float = MIN_FLIGHT, impulse: float = IMPULSE,
) -> Flights:
    """The pile's flights.

    Parameters
    ----------
    t, p : arrays
        Time (s) and total vertical force of the plate on the pile (dyn).
    h : array
        Centre-of-mass height of the pile relative to the plate (cm).
    weight : float
        M g (dyn).
    period : float
        Vibration period T (s).
    fraction : float
        Airborne while p < fraction · M g.
    min_flight : float
        Shortest flight (periods). Shorter airborne gaps (a contact force swinging through
        zero, a rebound hop) belong to the contact around them.
    impulse : float
        A contact phase whose impulse ∫ p dt is below ``impulse`` · M g T is a straggler's
        impact inside a flight, not a landing (0 keeps every contact). Over a cycle the
        plate delivers M g T on average, nearly all of it in the landings.

    Returns
    -------
    Flights
        Only complete flights: one airborne at the first or last sample is dropped.
    """
    t, p, h = (np.asarray(a, dtype=float) for a in (t, p, h))
    level = fraction * weight
    air = p < level
    edges = np.diff(air.astype(np.int8))
    ups = np.nonzero(edges == 1)[0] + 1    # first airborne sample of a run
    downs = np.nonzero(edges == -1)[0] + 1  # first sample back on the plate
    if air[0]:
        downs = downs[1:]  # the run in progress at the start has no take-off
    ups = ups[: downs.size]  # the run in progress at the end has no landing
    # airborne gaps shorter than a flight join the contacts around them
    long = (t[downs] - t[ups]) >= min_flight * period
    ups, downs = ups[long], downs[long]
    if impulse > 0 and ups.size > 1:
        dt = np.gradient(t)
        kick = np.array([np.sum(np.maximum(p[d:u], 0.0) * dt[d:u])
                         for d, u in zip(downs[:-1], ups[1:], strict=True)])
        light = kick < impulse * weight * period
        ups = np.concatenate([ups[:1], ups[1:][~light]])
        downs = np.concatenate([downs[:-1][~light], downs[-1:]])
    out = {k: [] for k in ("takeoff", "landing", "duration", "apex", "rise")}
    for up, down in zip(ups, downs, strict=True):
        t_off, t_land = _contact_ends(t, p, up, down, level, weight)
        h_off = float(np.interp(t_off, t[up - 1:up + 1], h[up - 1:up + 1]))
        apex = float(h[up:down].max())
        out["takeoff"].append(t_off)
        out["landing"].append(t_land)
        out["duration"].append(t_land - t_off)
        out["apex"].append(apex)
        out["rise"].append(apex - h_off)
    return Flights(**{k: np.array(v, dtype=float) for k, v in out.items()})


def steady(found: Flights, start: float) -> Flights:
    """The flights that take off at or after ``start`` (s): the stationary part."""
    keep = found.takeoff >= start
    return Flights(**{k: getattr(found, k)[keep] for k in
                      ("takeoff", "landing", "duration", "apex", "rise")})


def alternation(durations: np.ndarray) -> float:
    """Median |τ_{k+1} − τ_k| of successive flight times (same unit as ``durations``): 0 in
    period 1, the gap between the two branches after a period doubling. The median ignores
    a sporadic disturbed flight (a disk of a single row out of step), which the mean would
    count twice."""
    d = np.asarray(durations, dtype=float)
    return float(np.median(np.abs(np.diff(d)))) if d.size > 1 else float("nan")



def stagger(durations: np.ndarray) -> float:
    """|mean of the even flights − mean of the odd ones|: the gap between the branches of
    a period-2 state that keeps its parity, and only √(2/n) σ for flights that jitter by σ
    without alternating (where :func:`alternation` gives about σ)."""
    d = np.asarray(durations, dtype=float)
    return float(abs(d[0::2].mean() - d[1::2].mean())) if d.size > 1 else float("nan")


def exact_flights(
    gamma: float, e: float, f: float, g: float, flights_wanted: int, transient: int = 200,
    min_flight: float = MIN_FLIGHT,
) -> Flights:
    """The exact inelastic ball's flights (:func:`granwave.bouncing_ball.bounce`) in the
    form of :func:`flights`: times in s from the start of vibration, heights in cm (the ball's
    height above its resting contact). The first ``transient`` flights are skipped.

    A flight starts at the impact (or the end of sticking) before a landing and lasts longer
    than ``min_flight`` periods; the apex is the maximum of the ball's height above the plate,
    w₀ s − s²/2 + Γ (cos(φ₀ + s) − cos φ₀ + s sin φ₀) in units of g/ω², on a fine grid.
    """
    from granwave import bouncing_ball as bb

    w = 2.0 * np.pi * f
    length = g / w**2
    rows = []
    prev = None
    for impact in bb.bounce(gamma, e):
        start = impact.phase - impact.flight
        if impact.flight > min_flight * 2.0 * np.pi:
            w0 = e * prev.speed if prev is not None and abs(start - prev.phase) < 1e-9 else 0.0
            s = np.linspace(0.0, impact.flight, 2001)
            z = w0 * s - 0.5 * s**2 + gamma * (np.cos(start + s) - np.cos(start)
                                               + s * np.sin(start))
            rows.append((start / w, impact.phase / w, impact.flight / w, z.max() * length))
            if len(rows) == transient + flights_wanted:
                break
        prev = impact
    a = np.array(rows[transient:], dtype=float)
    return Flights(takeoff=a[:, 0], landing=a[:, 1], duration=a[:, 2], apex=a[:, 3],
                   rise=a[:, 3])
