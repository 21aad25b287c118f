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
