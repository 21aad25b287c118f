"""The pile's flights from the plate force and its centre of mass (analysis.flight), on
made-up series and on a real single disk against the exact inelastic ball."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import flight as fl
from analysis.readers import read_series
from bench.common import scene_config
from decks import stages
from granwave import physics
from granwave.plan import Point, relax_params, vibrate_params

T = 0.1
WEIGHT = 100.0


def _series(contacts: list[tuple[float, float]], dt: float = 1e-4, end: float = 1.0):
    """p(t): the weight on the plate inside each (start, stop) contact, zero outside, with
    linear unloading over 5 samples at each stop; h(t) a parabola in each gap."""
    t = np.arange(0.0, end, dt)
    p = np.zeros_like(t)
    h = np.zeros_like(t)
    for a, b in contacts:
        on = (t >= a) & (t < b)
        p[on] = WEIGHT
        ramp = (t >= b - 5 * dt) & (t < b)
        p[ramp] = WEIGHT * (b - t[ramp]) / (5 * dt)
    for (_, b), (a, _) in zip(contacts[:-1], contacts[1:], strict=True):
        gap = (t >= b) & (t < a)
        h[gap] = (t[gap] - b) * (a - t[gap])
    return t, p, h


def test_flights_are_timed_from_contact_to_contact():
    contacts = [(0.0, 0.1), (0.183, 0.25), (0.33, 0.35), (0.36, 0.45), (0.6, 1.0)]
    t, p, h = _series(contacts)
    found = fl.flights(t, p, h, WEIGHT, T)
    # the 0.01 s gap between 0.35 and 0.36 is a hop (< 0.2 T): not a flight, and the next
    # flight starts at the end of the hop's contact
    assert len(found) == 3
    # timed to within one sample (1e-4 s) from the last contact to the first
    assert found.takeoff == pytest.approx([0.1, 0.25, 0.45], abs=1e-4)
    assert found.landing == pytest.approx([0.183, 0.33, 0.6], abs=1e-4)
    assert found.duration == pytest.approx([0.083, 0.08, 0.15], abs=1e-4)
    # the apex of (t − b)(a − t) is ((a − b)/2)², reached on the sample grid
    assert found.rise == pytest.approx(np.array([0.083, 0.08, 0.15]) ** 2 / 4, rel=1e-2)


def test_flights_cut_at_the_ends_and_merge_stragglers():
    t, p, h = _series([(0.2, 0.3), (0.5, 0.502), (0.7, 0.8)])
    # airborne at the start and at the end: those two runs are incomplete
    # a 2 ms contact inside a flight is one disk's impact, not a landing: its impulse is
    # 0.02 M g T
    assert len(fl.flights(t, p, h, WEIGHT, T, impulse=0.0)) == 2
    merged = fl.flights(t, p, h, WEIGHT, T)
    assert len(merged) == 1
    assert merged.duration == pytest.approx([0.4], abs=1e-4)


def test_alternation():
    assert fl.alternation(np.array([0.8, 0.8, 0.8])) == 0.0
    assert fl.alternation(np.array([1.2, 0.5, 1.2, 0.5])) == pytest.approx(0.7)
    # one disturbed flight in period 1 does not make it period 2
    assert fl.alternation(np.array([0.8, 0.8, 0.8, 0.6, 0.8, 0.8, 0.8])) == 0.0
    assert fl.stagger(np.array([1.2, 0.5, 1.2, 0.5, 1.2])) == pytest.approx(0.7)
    jitter = 0.8 + 0.1 * np.random.default_rng(1).standard_normal(400)
    assert fl.alternation(jitter) > 0.05 and fl.stagger(jitter) < 0.02


E_PW = physics.restitution(1e7, 1e4, float(physics.disk_mass(0.1, 5.0)))


@pytest.fixture(scope="module")
def single_disk(tmp_path_factory):
    """A real mean-size disk (radius_std 0) at the paper's timestep, 10 periods at Γ = 2.5
    (period 1) and 4.5 (period 2): the flights after 4 periods."""
    cfg = scene_config({"W": 1.0, "N": 1, "Gamma": [2.5, 4.5], "f": [10.0]},
                       particles={"radius_std": 0.0}, relax={"steps": 200_000},
                       vibrate={"periods": 10},
                       analysis={"transient": 4, "min_steady_periods": 5})
    work = tmp_path_factory.mktemp("single")
    params = relax_params(cfg, "bench", 1)
    stages.pack(params, work / "pack.data", work / "pack.json")
    stages.relax(params, work / "pack.data", work / "relax")
    weight = float(physics.disk_mass(0.1, 5.0)) * 981.0
    out = {}
    for gamma in (2.5, 4.5):
        run = work / f"G{gamma}"
        stages.vibrate(vibrate_params(cfg, Point("bench", 1, gamma, 10.0)),
                       work / "relax" / "relax.restart", run)
        s = read_series(run / "series.txt")
        found = fl.flights(s["t"], s["p"], s["com_y"] - s["y_plate"], weight, T)
        out[gamma] = fl.steady(found, 4 * T)
    return out


def _phase(times: np.ndarray) -> np.ndarray:
    return np.mod(times, T) / T


def test_single_disk_period_one_is_the_exact_map(single_disk):
    """Γ = 2.5: the ball sticks after each landing and leaves where the plate's downward
    acceleration reaches g. The MD disk's take-off phase, flight and rise match the exact
    map to 1e-3 T (measured 3e-4 T: the soft landing, 0.5 ms long, begins before the rigid
    ball would touch) and 1e-3 of the rise."""
    md = single_disk[2.5]
    exact = fl.exact_flights(2.5, E_PW, 10.0, 981.0, 4)
    assert len(md) == 5  # one flight per period (the one in progress at the end is cut)
    assert md.duration / T == pytest.approx(exact.duration[0] / T, abs=1e-3)
    assert _phase(md.takeoff) == pytest.approx(_phase(exact.takeoff[:1])[0], abs=1e-3)
    assert md.rise == pytest.approx(exact.rise[0], rel=1e-3)
    assert fl.alternation(md.duration / T) < 1e-3


def test_single_disk_period_two_is_the_exact_map(single_disk):
    """Γ = 4.5, period 2: a long flight from sticking, then a short one from the landing's
    rebound. The long one matches to 1e-3 T. The short one starts from the rebound of a
    0.5 ms soft impact during which the plate accelerates downward at 4 g, changing the
    7 cm/s rebound speed by ~2 cm/s: the rigid map cannot have that, and the short flight
    is 0.009 T shorter in MD (measured; tolerance 0.015 T = three contact times)."""
    md = single_disk[4.5]
    exact = fl.exact_flights(4.5, E_PW, 10.0, 981.0, 4)
    long_md, short_md = md.duration[md.duration > T], md.duration[md.duration < T]
    long_x, short_x = exact.duration.max(), exact.duration.min()
    assert len(long_md) == 3 and len(short_md) == 2  # alternating, one pair per 2 T
    assert np.all(np.diff(md.duration > T))
    assert long_md / T == pytest.approx(long_x / T, abs=1e-3)
    assert short_md / T == pytest.approx(short_x / T, abs=0.015)
    assert fl.alternation(md.duration / T) == pytest.approx(
        fl.alternation(exact.duration / T), abs=0.015)
    assert md.rise[md.duration > T] == pytest.approx(exact.rise.max(), rel=1e-3)


# --- the pile's motion (analysis.flight.pile_motion) -------------------------------------

LENGTH = 981.0 / (2 * np.pi * 10.0) ** 2  # g/ω² at 10 Hz (cm)


def _noisy_period_one(lam: float, sigma: float, rng, n: int = 30):
    """A period-1 landing map with noise: the phase's deviation follows
    y_{k+1} = λ y_k + σ ξ (λ < 0: the relaxation of a stable orbit whose multiplier is
    negative); the Poincaré height follows the landing's timing, with its own jitter."""
    y = np.zeros(n)
    for k in range(1, n):
        y[k] = lam * y[k - 1] + sigma * rng.standard_normal()
    heights = (5.0 + 40.0 * y + 0.2 * rng.standard_normal(n)) * LENGTH
    return np.arange(n) + 0.2 + y, heights


def _noisy_period_two(a: float, sigma: float, rng, n: int = 30, slip: int | None = None):
    """A period-2 landing map with noise: branches ±a about the mean phase, jitter σ; the
    alternation loses a step at landing ``slip`` (the parity changes mid-window)."""
    sign = (-1.0) ** np.arange(n)
    if slip is not None:
        sign[slip:] *= -1
    y = a * sign + sigma * rng.standard_normal(n)
    heights = (5.0 + 40.0 * y + 0.2 * rng.standard_normal(n)) * LENGTH
    return np.arange(n) + 0.2 + y, heights


def _kinds(make, windows: int = 200) -> dict[str, float]:
    kinds = [fl.pile_motion(*make(np.random.default_rng(i)), LENGTH).kind
             for i in range(windows)]
    return {k: kinds.count(k) / windows for k in set(kinds)}


def test_a_noisy_period_one_is_not_period_two():
    """λ = −0.3, inside the −0.1 to −0.35 of the tube's noisy period 1 (issue 17), with a
    jitter of 0.03 T: over 200 windows of 30 landings at most 5 % are called period 2 (2 %
    measured), the rest noisy period 1 or, where the draw is tight, period 1, but for the
    windows whose lag-1 correlation falls to −0.5 without clusters (the lag-1 correlation
    of 30 values scatters by ±0.17), which are irregular (5.5 %)."""
    share = _kinds(lambda rng: _noisy_period_one(-0.3, 0.03, rng))
    assert share.get("period 2", 0) <= 0.05
    assert share.get("noisy period 1", 0) + share.get("period 1", 0) >= 0.85
    # uncorrelated jitter of 0.05 T: never period 2
    assert _kinds(lambda rng: _noisy_period_one(0.0, 0.05, rng)).get("period 2", 0) <= 0.01
    # no jitter to speak of: period 1
    assert _kinds(lambda rng: _noisy_period_one(-0.3, 0.002, rng)) == {"period 1": 1.0}


def test_a_noisy_period_two_is_period_two():
    """Branches ±0.05 T with a jitter of 0.03 T (lag-1 correlation ≈ −0.7): period 2 in at
    least 95 % of the windows, and where the parity slips mid-window too."""
    assert _kinds(lambda rng: _noisy_period_two(0.05, 0.03, rng)).get("period 2", 0) >= 0.95
    slipped = _kinds(lambda rng: _noisy_period_two(0.05, 0.03, rng, slip=13))
    assert slipped.get("period 2", 0) >= 0.9
    # an alternation below MIN_GAP is not a doubling (the e_pw ball's sticking alternation)
    assert _kinds(lambda rng: _noisy_period_two(0.005, 0.0005, rng)) == {"period 1": 1.0}


def test_the_2T_orbit_irregular_and_a_pile_that_does_not_fly():
    rng = np.random.default_rng(5)
    n = 30
    # one landing every two periods at one phase; the height alternates period by period
    two_t = fl.pile_motion(np.arange(0, n, 2) + 0.6 + 0.01 * rng.standard_normal(n // 2),
                           (1.0 + 15.0 * (np.arange(n) % 2)) * LENGTH, LENGTH)
    assert two_t.kind == "2T orbit" and two_t.clusters == 2
    assert two_t.landings_per_period == pytest.approx(0.5, abs=0.01)
    # landings at any phase, heights anywhere
    scatter = fl.pile_motion(np.arange(n) + rng.uniform(0, 1, n),
                             rng.uniform(0, 20, n) * LENGTH, LENGTH)
    assert scatter.kind == "irregular" and scatter.clusters == 0
    # a pile that never flies: its section decides
    flat = np.full(n, 2.0)
    assert fl.pile_motion(np.array([]), flat, LENGTH).kind == "period 1"
    assert fl.pile_motion(np.array([]), flat + 0.5 * LENGTH * (np.arange(n) % 2),
                          LENGTH).kind == "period 2"
    # too short a window
    assert fl.pile_motion(np.arange(5.0), flat[:5], LENGTH).kind == fl.UNDETERMINED
    exact = fl.pile_motion(np.arange(n) + 0.3, flat, LENGTH)
    assert exact.kind == "period 1" and np.isnan(exact.lag1) and exact.clusters == 1
    assert exact.as_dict()["motion_class"] == "period 1"


def test_landing_phase_wraps_and_lag1():
    # a cluster straddling the start of the period stays one cluster
    assert fl.landing_phase(np.array([3.98, 5.02, 6.99, 8.01])) == pytest.approx(
        [-0.02, 0.02, -0.01, 0.01], abs=1e-9)
    assert fl.lag1(np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])) == pytest.approx(-5 / 6)
    assert np.isnan(fl.lag1(np.array([0.3, 0.3, 0.3, 0.3])))


def test_poincare_section_and_main_landings():
    t = np.arange(0.0, 1.0, 1e-4)
    h = np.sin(2 * np.pi * t / T)
    z = fl.poincare(t, h, T, start=0.25, phase=0.25)
    assert z.size == 7 and z == pytest.approx(np.ones(7), abs=1e-6)  # t = 0.325 … 0.925
    # landings: a force peak after a flight; a second peak 0.2 T later (the pile's own
    # collisions, or a hop) is part of it; a peak without a flight before it is not one
    p = np.zeros_like(t)
    for at, height in ((0.115, 10.0), (0.135, 6.0), (0.215, 9.0), (0.32, 7.0)):
        p += height * WEIGHT * np.exp(-0.5 * ((t - at) / 2e-3) ** 2)
    p[(t > 0.12) & (t < 0.24)] += 2.0 * WEIGHT  # resting on the plate: no flight before 0.215
    found = fl.main_landings(t, p, WEIGHT, 3.0, T)
    assert found == pytest.approx([0.115, 0.32], abs=2e-4)


#: The exact balls' bifurcations (bench/results/tube.md, granwave.bouncing_ball): the first
#: period doubling (bisected to 1e-4; √(4 + π²) at e = 0) and where the period-2 orbit's
#: short flight falls below the 0.2 T hop cut, the start of the 2T orbit (4.596 at both e;
#: the orbit itself ends at 4.603).
KNOWN = {E_PW: (3.1822, 4.596), 0.0: (float(np.sqrt(4 + np.pi**2)), 4.596)}


@pytest.mark.parametrize("e", [E_PW, 0.0])
def test_the_exact_balls_change_class_at_their_bifurcations(e):
    """The classifier on the exact ball's own flights and Poincaré section, over the
    window the tube bench reads (14 + 30 periods), on a Γ grid of 0.05: period 1 up to
    the first period doubling (the e_pw ball's sticking alternation at 2.64–2.74
    included), period 2 from the first grid point past it, the 2T orbit from the first
    past the end of the period-2 orbit."""
    step = 0.05
    grid = np.round(np.arange(2.5, 5.0001, step), 2)
    kinds = {}
    for gamma in grid:
        found, heights = fl.exact_motion(float(gamma), e, 10.0, 981.0, 14, 30)
        kinds[float(gamma)] = fl.pile_motion(found.landing / T, heights, LENGTH).kind
    doubling, two_t = KNOWN[e]
    assert all(k == "period 1" for g, k in kinds.items() if g < doubling)
    first_p2 = min(g for g, k in kinds.items() if k == "period 2")
    first_2t = min(g for g, k in kinds.items() if k == "2T orbit")
    assert doubling < first_p2 <= doubling + step
    assert two_t < first_2t <= two_t + step
    assert all(k == "2T orbit" for g, k in kinds.items() if g >= first_2t)
    if e == 0.0:  # the completely inelastic ball goes straight from period 2 to the 2T orbit
        assert all(k == "period 2" for g, k in kinds.items() if first_p2 <= g < first_2t)


def test_the_2T_orbit_starts_where_the_short_flight_drops_below_the_hop_cut():
    """The exact map itself: at Γ = 4.59 the period-2 orbit's short flight lasts 0.245 T,
    at 4.60 0.157 T (below the 0.2 T cut), at 4.61 the orbit is gone (one 1.5 T flight)."""
    from granwave import bouncing_ball as bb

    for gamma, short in ((4.59, True), (4.60, False)):
        gaps = np.diff(bb.landings(gamma, 0.0, 260)[200:]) / (2 * np.pi)
        assert (gaps.min() < 1.0) == short
    impacts = [i.flight / (2 * np.pi)
               for _, i in zip(range(3000), bb.bounce(4.61, 0.0), strict=False)]
    assert min(f for f in impacts[-100:] if f > 0.01) == pytest.approx(1.5, abs=0.01)


def test_the_pile_motion_observable_reports_its_scalars(tmp_path):
    """analyse_run writes the motion_* scalars of analysis.observables.PileMotion; the
    planted run's 8 periods are too short a window for a class (MIN_PERIODS)."""
    from analysis.pipeline import analyse_run
    from tests.test_pipeline import OPTS, plant_run

    (tmp_path / "run").mkdir()
    obs = analyse_run(plant_run(tmp_path / "run"), OPTS, out_dir=tmp_path / "out")
    motion = {k: v for k, v in obs.items() if k.startswith("motion_")}
    assert set(motion) == {f"motion_{k}" for k in fl.Motion.__dataclass_fields__
                           if k != "kind"} | {"motion_class"}
    assert motion["motion_class"] == fl.UNDETERMINED and motion["motion_n_periods"] == 8
    # one landing a period, all at the planted force peak's phase
    assert motion["motion_landings_per_period"] == pytest.approx(1.0)
    assert motion["motion_phase_spread_over_T"] == pytest.approx(0.0, abs=1e-9)
