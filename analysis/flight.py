"""The pile's flights read from its centre of mass and the plate force (docs/model.md: "the pile's
flight read from its centre of mass relative to the plate").

The pile is in flight while the plate force p(t) is below a small fraction of its weight
M g. A flight is timed from the pile's last contact with the plate (p reaching zero) to its
first one again, linearly interpolated between samples; flights shorter than a fifth of a
period are the rebound hops and chattering that follow a landing, as in
:func:`granwave.bouncing_ball.landings`, and are not counted (the next flight then starts
at the end of the last hop, as the exact map's does). Unlike force peaks, this ignores the
pile's internal collisions: only the plate's contact with the pile counts.

The pile's motion (:func:`pile_motion`) is classified from its main landings (the plate
force's peaks, :func:`main_landings`) and a Poincaré section of its centre of mass
(:func:`poincare`), not from the alternation of flight times, which a jittering period 1
shows too: period 1, noisy period 1, period 2, the 2T orbit or irregular. The exact ball
(:func:`exact_motion`) is read the same way, as the check of the thresholds.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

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


# --- the pile's motion: period 1, noisy period 1, period 2, the 2 T orbit or irregular ---

#: Plate phase (t/T mod 1) of the Poincaré section: the plate at its lowest (y_p = 0).
POINCARE_PHASE = 0.0
#: The classes of :func:`pile_motion`, and ``undetermined`` where the window is too short.
MOTIONS = ("period 1", "noisy period 1", "period 2", "2T orbit", "irregular")
UNDETERMINED = "undetermined"
#: Lag-1 correlation of the landing phase at or below which successive landings alternate:
#: a period-2 component (a noisy period 1 has −0.1 to −0.35, issue 17).
ALTERNATING = -0.5
#: Smallest median jump between successive landings' phases (periods) that is a period
#: doubling: the exact e_pw ball's sticking alternation at Γ = 2.64–2.74 (landing once
#: from rest and once from the rebound: at most 0.022 T, at Γ = 2.678) lies below; its flip
#: at Γ = 3.1822 passes it at 3.197.
MIN_GAP = 0.03
#: Landings per period below which the pile lands about once every two periods: the exact
#: balls land once a period in period 1 and 2 and ½ in the 2T orbit; the tube bench's
#: period-2 piles 0.84–1.0 times (a short flight now and then within the 0.4 T landing
#: separation), its 2T orbits 0.50–0.73 (a rebound hop now and then beyond it).
RATE_SPLIT = 0.8
#: Two alternating clusters (of landing phases, or of Poincaré heights): the median jump
#: over two periods at most this fraction of the median jump over one, for the heights
#: that at least MIN_HEIGHT_GAP (units g/ω²). For Gaussian jitter σ about branches ±a the
#: ratio is ≈ 0.5 σ / a; for a noisy period 1 with lag-1 correlation λ it is √(1 + λ),
#: 0.81 at λ = −0.35. Over 30 landings, a noisy period 1 with λ = −0.35 passes both this
#: and ALTERNATING in 3 % of windows (11 % with ALTERNATING alone), a period 2 with a = 1.7σ
#: in 98 % (tests/test_flight.py).
CLUSTER_RATIO = 0.5
MIN_HEIGHT_GAP = 0.1
#: Poincaré heights whose robust spread (1.4826 × median absolute deviation) exceeds this
#: (units g/ω², 0.25 cm at 10 Hz: a disk diameter) and do not form two clusters scatter.
SCATTER_HEIGHT = 1.0
#: Landing-phase robust spread (periods) below which the motion is period 1, not noisy
#: period 1 (the exact e_pw ball's sticking alternation spreads 0.016 T at most); without
#: flights, the Poincaré heights' spread (units g/ω²) below which it is.
TIGHT_PHASE = 0.02
TIGHT_HEIGHT = 0.1
#: Landing-phase robust spread (periods) above which a motion landing once a period is
#: irregular unless it alternates in two resolved clusters.
IRREGULAR_PHASE = 0.1
#: Main landings (:func:`main_landings`) are force peaks at least this many periods apart
#: (as analysis.events.collision_intervals: short enough to keep the period-2 state's
#: 0.49 T flights, long enough to merge the secondary peaks of a pile's internal collisions
#: and the 0.23 T rebound hops of the 2T orbit).
LANDING_SEPARATION = 0.4
#: Fewest periods of the Poincaré section, and fewest landings, for a class.
MIN_PERIODS = 10
MIN_LANDINGS = 5


@dataclass(frozen=True)
class Motion:
    """The pile's motion over a steady window (:func:`pile_motion`).

    Attributes
    ----------
    kind : str
        One of :data:`MOTIONS`, or :data:`UNDETERMINED`.
    lag1 : float
        Lag-1 autocorrelation of the landing phase (NaN where it does not vary).
    clusters : int
        Poincaré clusters: 2 (alternating), 1, or 0 (scatter).
    landings_per_period : float
    phase_spread_over_T, phase_gap_over_T, phase_gap2_over_T : float
        Landing phase (periods): robust spread (1.4826 × median absolute deviation about
        the median, the phase taken about its circular mean), median jump between
        successive landings and between alternate ones.
    height_spread_cm, height_gap_cm, height_gap2_cm : float
        Poincaré heights (cm): robust spread, median jump over one period and over two.
    n_landings, n_periods : int
    """

    kind: str
    lag1: float
    clusters: int
    landings_per_period: float
    phase_spread_over_T: float
    phase_gap_over_T: float
    phase_gap2_over_T: float
    height_spread_cm: float
    height_gap_cm: float
    height_gap2_cm: float
    n_landings: int
    n_periods: int

    def as_dict(self, prefix: str = "motion_") -> dict[str, Any]:
        """The fields as ``{prefix + name: value}`` (``kind`` as ``{prefix}class``)."""
        out = {f"{prefix}{k}": v for k, v in asdict(self).items()}
        out[f"{prefix}class"] = out.pop(f"{prefix}kind")
        return out


def poincare(t: np.ndarray, h: np.ndarray, period: float, start: float,
             stop: float | None = None, phase: float = POINCARE_PHASE) -> np.ndarray:
    """The Poincaré section: h interpolated at t_k = (k + phase) T for every whole k with
    start ≤ t_k ≤ stop (default: the last sample)."""
    t, h = np.asarray(t, float), np.asarray(h, float)
    stop = float(t[-1]) if stop is None else stop
    k = np.arange(np.ceil(start / period - phase - 1e-9),
                  np.floor(stop / period - phase + 1e-9) + 1)
    return np.interp((k + phase) * period, t, h)


def _jump(x: np.ndarray, lag: int) -> float:
    """Median |x_{k+lag} − x_k| (NaN if too short)."""
    return float(np.median(np.abs(x[lag:] - x[:-lag]))) if x.size > lag else float("nan")


def _robust_spread(x: np.ndarray) -> float:
    """1.4826 × the median absolute deviation from the median (σ for Gaussian values)."""
    return float(1.4826 * np.median(np.abs(x - np.median(x)))) if x.size else float("nan")


def lag1(x: np.ndarray) -> float:
    """Lag-1 autocorrelation Σ d_k d_{k+1} / Σ d_k², d = x − mean; NaN for fewer than 3
    values or values that do not vary (by more than 1e-12)."""
    x = np.asarray(x, float)
    d = x - x.mean() if x.size else x
    var = float(np.sum(d * d))
    if x.size < 3 or var <= 1e-24 * x.size:
        return float("nan")
    return float(np.sum(d[1:] * d[:-1]) / var)


def landing_phase(landings: np.ndarray) -> np.ndarray:
    """Landing phases t/T mod 1 as deviations (periods, in [−½, ½)) from their circular
    mean, so that a cluster straddling the period's start stays one."""
    phase = np.mod(np.asarray(landings, float), 1.0)
    if not phase.size:
        return phase
    centre = np.angle(np.mean(np.exp(2j * np.pi * phase))) / (2 * np.pi)
    return np.mod(phase - centre + 0.5, 1.0) - 0.5


def main_landings(t: np.ndarray, p: np.ndarray, weight: float, gamma: float, period: float,
                  min_separation: float = LANDING_SEPARATION,
                  fraction: float = FRACTION) -> np.ndarray:
    """Times (s) of the pile's main landings: maxima of the plate force above (1 + Γ) M g
    (:func:`analysis.events.collision_times`) at least ``min_separation`` periods apart,
    with a flight (p ≤ ``fraction`` · M g) since the previous one. Unlike a flight's
    landing (the first contact), the force peak is not moved by a straggler or by the side
    walls' friction, which loads p before the pile reaches the plate."""
    from analysis.events import collision_times

    t, p = np.asarray(t, float), np.asarray(p, float)
    out, previous = [], 0
    for k in collision_times(t, p, weight, gamma, period, min_separation):
        if np.any(p[previous:k] <= fraction * weight):
            out.append(float(t[k]))
        previous = int(k)
    return np.array(out, dtype=float)


def pile_motion(landings: np.ndarray, heights: np.ndarray, length: float) -> Motion:
    """Classify the pile's motion from its landings and its Poincaré section.

    Parameters
    ----------
    landings : array
        Times of the steady main landings, in order (periods): :func:`main_landings` of
        a pile, the landings of the flights longer than MIN_FLIGHT of the exact ball.
    heights : array
        The Poincaré section (:func:`poincare`), one height per period (cm).
    length : float
        Length scale of the heights (cm): g/ω².

    Rules (thresholds: the module's constants; docs/model.md, "Pile motion"):

    - fewer than MIN_PERIODS periods: undetermined;
    - Poincaré clusters: 2 where the heights alternate (lag-1 correlation ≤ ALTERNATING,
      median two-period jump ≤ CLUSTER_RATIO of the one-period jump, which is ≥
      MIN_HEIGHT_GAP), else 1 where their robust spread is below SCATTER_HEIGHT, else 0
      (scatter);
    - fewer than MIN_LANDINGS landings (a pile that does not fly): period 2 with two
      clusters, period 1 where the heights spread less than TIGHT_HEIGHT, noisy period 1
      with one cluster, irregular with scatter;
    - landing less than RATE_SPLIT times a period: the 2T orbit with two clusters, else
      irregular;
    - landing about once a period: period 2 where the landing phase alternates (lag-1
      correlation ≤ ALTERNATING and median jump ≥ MIN_GAP) in two resolved clusters (its
      median two-landing jump ≤ CLUSTER_RATIO of the one-landing jump, or two Poincaré
      clusters); irregular where it alternates without resolved clusters (a period-2
      component the window cannot tell from scatter) or its robust spread exceeds
      IRREGULAR_PHASE; else period 1 where the spread is below TIGHT_PHASE and the
      Poincaré heights do not scatter, noisy period 1 otherwise.
    """
    landings = np.asarray(landings, float)
    z = np.asarray(heights, float) / length
    y = landing_phase(landings)
    rate = (float((landings.size - 1) / (landings[-1] - landings[0])) if landings.size > 1
            else 0.0)
    y_gap, y_gap2, z_gap, z_gap2 = _jump(y, 1), _jump(y, 2), _jump(z, 1), _jump(z, 2)
    spread, z_spread = _robust_spread(y), _robust_spread(z)
    rho = lag1(y)
    if z_gap >= MIN_HEIGHT_GAP and z_gap2 <= CLUSTER_RATIO * z_gap and lag1(z) <= ALTERNATING:
        clusters = 2
    else:
        clusters = 1 if z_spread < SCATTER_HEIGHT else 0
    # the landing phase alternates; in two resolved clusters of landings or of heights
    alternating = bool(np.isfinite(rho) and rho <= ALTERNATING and y_gap >= MIN_GAP)
    resolved = y_gap2 <= CLUSTER_RATIO * y_gap or clusters == 2
    if z.size < MIN_PERIODS:
        kind = UNDETERMINED
    elif landings.size < MIN_LANDINGS:
        kind = {2: "period 2", 0: "irregular"}.get(
            clusters, "period 1" if z_spread < TIGHT_HEIGHT else "noisy period 1")
    elif rate < RATE_SPLIT:
        kind = "2T orbit" if clusters == 2 else "irregular"
    elif alternating and resolved:
        kind = "period 2"
    elif alternating or spread > IRREGULAR_PHASE:
        kind = "irregular"
    else:
        tight = spread < TIGHT_PHASE and clusters != 0
        kind = "period 1" if tight else "noisy period 1"
    return Motion(kind, rho, clusters, rate, spread, y_gap, y_gap2, z_spread * length,
                  z_gap * length, z_gap2 * length, int(landings.size), int(z.size))


def exact_motion(
    gamma: float, e: float, f: float, g: float, transient: int, periods: int,
    phase: float = POINCARE_PHASE, min_flight: float = MIN_FLIGHT,
) -> tuple[Flights, np.ndarray]:
    """The exact inelastic ball (:func:`granwave.bouncing_ball.bounce`) over the window of
    ``periods`` periods after ``transient`` ones, as the MD pile's is read: its flights
    longer than ``min_flight`` periods that take off and land inside the window (times in s
    from the start of vibration, heights in cm above its resting contact, as
    :func:`exact_flights`), and its Poincaré section (cm; :func:`poincare`)."""
    from granwave import bouncing_ball as bb

    w = 2.0 * np.pi * f
    length = g / w**2
    start, end = 2 * np.pi * transient, 2 * np.pi * (transient + periods)
    segs = []  # (take-off phase, relative take-off speed, impact phase)
    prev = None
    for impact in bb.bounce(gamma, e):
        off = impact.phase - impact.flight
        w0 = e * prev.speed if prev is not None and abs(off - prev.phase) < 1e-9 else 0.0
        segs.append((off, w0, impact.phase))
        prev = impact
        if impact.phase > end + 4 * np.pi:
            break
    seg = np.array(segs)
    k = np.arange(np.ceil(transient - phase - 1e-9), np.floor(transient + periods - phase
                                                              + 1e-9) + 1)
    at = 2 * np.pi * (k + phase)
    z = np.zeros(at.size)
    for j, i in enumerate(np.searchsorted(seg[:, 2], at)):
        off, w0, _ = seg[i]
        if off <= at[j]:
            z[j] = max(float(bb._gap(np.array(at[j] - off), off, w0, gamma)), 0.0)
    rows = []
    for off, w0, hit in seg:
        if hit - off > min_flight * 2 * np.pi and off >= start and hit <= end:
            s = np.linspace(0.0, hit - off, 2001)
            rows.append((off / w, hit / w, (hit - off) / w,
                         float(bb._gap(s, off, w0, gamma).max()) * length))
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return (Flights(takeoff=a[:, 0], landing=a[:, 1], duration=a[:, 2], apex=a[:, 3],
                    rise=a[:, 3]), z * length)
