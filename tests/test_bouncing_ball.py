"""The exact inelastic bouncing ball, and single-disk MD on the real engine against it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.events import collision_intervals
from analysis.readers import read_series
from bench.exact_ball import whole_window_impact
from decks import stages
from granwave import bouncing_ball as bb
from granwave import physics
from granwave.config import load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import ENGINES

E_PW = physics.restitution(1e7, 1e4, float(physics.disk_mass(0.1, 5.0)))


def test_completely_inelastic_orbit_is_exact():
    # Between √(1+π²) and √(4+π²) the e = 0 ball leaves at once on landing and flies one
    # period: it lands where Γ sin φ* = π (second quadrant). Machine precision expected.
    gamma = 3.5
    phases = bb.landings(gamma, 0.0, 60)[30:]
    expected = math.pi - math.asin(math.pi / gamma)
    np.testing.assert_allclose(np.mod(phases, 2 * math.pi), expected, atol=1e-9)


def test_sticking_ball_leaves_when_the_plate_pulls_away_faster_than_g():
    gamma = 2.0
    impacts = bb.bounce(gamma, 0.0)
    first = next(impacts)
    takeoff = math.acos(-1.0 / gamma)
    # flight from take-off at rest relative to the plate: check the landing is a root
    s = first.phase - takeoff
    assert first.flight == pytest.approx(s, abs=1e-12)
    assert abs(bb._gap(s, takeoff, 0.0, gamma)) < 1e-12


@pytest.mark.parametrize("phi0, w0, gamma", [
    (2.3, 0.0, 2.0),        # from rest: a flight of about 4 rad, several pieces deep
    (0.5, 1e-4, 3.0),       # a chattering hop: h = 1.4e-5 rad, the root in the first piece
    (0.5, 0.05, 3.0),       # a short rebound: h below 0.01
    (2.0, 1e-4, 3.0),       # a slow take-off the plate does not catch: about 6 rad
    (2.6, 6.0, 5.0),        # a long flight: the root in the window's last pieces
    (2.9, 25.0, 5.0),       # longer than one window of 4096 steps of 0.01 rad
])
def test_impact_search_in_pieces_is_the_whole_window_search(phi0, w0, gamma):
    got, want = bb._next_impact(phi0, w0, gamma), whole_window_impact(phi0, w0, gamma)
    assert got == want  # the same grid points, so the same bracket and root, to the bit


def test_impact_search_pieces_cover_the_grid_once(monkeypatch):
    # the pieces of a 52-rad search (two windows) are the grid start + k h, every k once
    # and in order, so no grid point is skipped or scanned twice
    seen = []
    gap = bb._gap

    def recording(s, *args):
        if np.ndim(s):
            seen.append(np.array(s))
        return gap(s, *args)

    monkeypatch.setattr(bb, "_gap", recording)
    bb._next_impact(2.9, 25.0, 5.0)
    first = 0.01 + 0.01 * np.arange(bb.SCAN_POINTS)
    scanned = np.concatenate(seen)
    second = first[-1] + 0.01 + 0.01 * np.arange(scanned.size - bb.SCAN_POINTS)
    assert scanned.tobytes() == np.concatenate([first, second]).tobytes()


def test_bounce_in_pieces_is_the_whole_window_bounce(monkeypatch):
    # 1500 impacts of a chaotic ball (Γ = 3.3, e_pw: about 280 landings and their
    # chattering): a single bit of difference in one impact would grow into the phases
    import itertools

    def phases():
        return [i.phase for i in itertools.islice(bb.bounce(3.3, E_PW), 1500)]

    got = phases()
    monkeypatch.setattr(bb, "_next_impact", whole_window_impact)
    assert got == phases()


def test_first_period_doubling_of_the_inelastic_ball():
    # exact: √(4 + π²) = 3.72419; the bisection sees period 2 only once the alternation
    # has grown past 1e-3 within 500 transient flights, and critical slowing down near
    # the bifurcation biases it low: measured 3.7214, so 0.005.
    found = bb.first_period_doubling(0.0, 3.6, 3.9)
    assert found == pytest.approx(bb.period_doubling_inelastic(), abs=0.005)


def test_period_doubling_at_the_plate_restitution():
    # e_pw = 0.080 (docs/model.md): period 1 at Γ = 3, period 2 (long/short flights) at 4.5
    assert bb.alternation(bb.landing_intervals(3.0, E_PW)) < 1e-6
    iv = bb.landing_intervals(4.5, E_PW)
    assert bb.alternation(iv) > 0.9
    assert iv[::2].std() < 1e-6 and iv[1::2].std() < 1e-6


@pytest.fixture(scope="module", params=ENGINES)
def single_disk(request, tmp_path_factory):
    """A single mean-size disk on the plate (MD, each engine), vibrated at Γ = 2.5 and 4.5
    for 25 periods."""
    raw = {"systems": {"one": {"W": 1.0, "N": 1, "Gamma": [2.5, 4.5], "f": [10.0]}},
           "engine": {"name": request.param},
           "particles": {"radius_std": 0.0}, "relax": {"steps": 100000},
           "vibrate": {"periods": 25},
           "figures": {"system": "one", "U_t_gammas": [2.5], "U_a_gammas": [2.5],
                       "c_t_gammas": [2.5], "spacetime_gamma": 2.5}}
    cfg = load_config(raw)
    d = tmp_path_factory.mktemp("single")
    rp = relax_params(cfg, "one", 1)
    stages.pack(rp, d / "pack.data", d / "pack.json")
    stages.relax(rp, d / "pack.data", d / "relax")
    out = {}
    for gamma in (2.5, 4.5):
        run = d / f"G{gamma}"
        stages.vibrate(vibrate_params(cfg, Point("one", 1, gamma, 10.0)),
                       d / "relax" / "relax.restart", run)
        s = read_series(run / "series.txt")
        weight = float(physics.disk_mass(0.1, 5.0)) * 981.0
        out[gamma] = collision_intervals(s["t"], s["p"], weight, gamma, 0.1, transient=1.0)
    return out


def test_single_disk_md_agrees_with_the_exact_ball(single_disk):
    # period 1 at Γ = 2.5: one landing per period
    np.testing.assert_allclose(single_disk[2.5], 1.0, atol=2e-3)
    # period 2 at Γ = 4.5: alternating flights. MD contacts last t_c = 5e-4 s = 0.005 T per
    # impact where the exact ball's are instantaneous, which shifts each flight by about
    # that much: measured 0.006 T, so 0.01 T.
    md = single_disk[4.5][-10:]
    exact = bb.landing_intervals(4.5, E_PW)[-10:]
    order = 0 if (md[0] < 1) == (exact[0] < 1) else 1
    np.testing.assert_allclose(md[order:], exact[: len(md) - order], atol=0.01)
