"""Definitions of docs/model.md that the rest of the suite left loose (issue 17, item 11).

Each test plants an input whose right answer follows from the definition (derived in the
comments) and that a plausible slip in the code would get wrong: the t_b snapshot when a
landing starts exactly on one, the flight threshold ε = 0.05 M g, the amplitude's noise
subtraction, the landing threshold (1 + Γ) M g, the f/4 band's centre, r as the mean over
landings, τ over the lags half the segments reach, and the surface's area (a²) weights.
No engine runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import events as ev
from analysis import flight as fl
from analysis.context import _snapshot_index
from analysis.fields import surface_profile
from analysis.pipeline import analyse_run
from analysis.waves import LOCK, WAVE_SIGNIFICANCE, classify, pattern_amplitude
from granwave.formats import SERIES_COLUMNS
from tests.test_pipeline import OPTS, dump_frame, write_planted_run

# ---- 1. t_b: the last snapshot AT or before a landing's start ---------------------------

def test_landing_starting_on_a_snapshot_takes_that_snapshot_as_t_b():
    # snapshots every 500 steps; a landing starting at step 1000 has a snapshot exactly
    # there: "at or before" is that one (index 2), not the one 500 steps earlier (index 1);
    # one starting at 1250 takes 1000 as well, one at 1499 too
    steps = np.arange(0, 3001, 500)
    starts = np.array([1000, 1250, 1499, 0, 3000])
    np.testing.assert_array_equal(_snapshot_index(steps, starts, False), [2, 2, 2, 0, 6])
    # t_a: the first snapshot at or after the U peak, itself when the peak is on one
    peaks = np.array([1000, 1001, 1500, 2999])
    np.testing.assert_array_equal(_snapshot_index(steps, peaks, True), [2, 3, 3, 6])


# ---- 2. the flight threshold ε = 0.05 M g ------------------------------------------------

G, PERIOD = 981.0, 0.1


def _carried(gamma: float, dt: float = 5e-5, periods: int = 6):
    """p(t) of a pile the plate carries throughout: p = M (g + ÿ_plate) = M g (1 + Γ cos ωt)
    (y_plate = A (1 − cos ωt), ÿ_plate = Γ g cos ωt), weight M g = 100 dyn."""
    weight = 100.0
    t = np.arange(0.0, periods * PERIOD, dt)
    return t, weight * (1.0 + gamma * np.cos(2 * np.pi * t / PERIOD)), weight


def test_a_pile_the_plate_never_unloads_below_a_third_of_its_weight_never_flies():
    # Γ = 0.7 < 1: the plate never accelerates downwards faster than g, the pile never
    # leaves it, p ≥ (1 − Γ) M g = 0.3 M g throughout. Airborne means p < 0.05 M g
    # (docs/model.md, Flights): no flight at all. (With a threshold of 0.5 M g the pile
    # would "fly" each period for the 0.25 T where cos ωt < −5/7, longer than the 0.2 T
    # of a hop.)
    t, p, weight = _carried(0.7)
    h = np.full_like(t, 1.0)
    assert len(fl.flights(t, p, h, weight, PERIOD)) == 0
    # force spikes of 3 M g > (1 + Γ) M g at mid-period (a collision inside the carried
    # pile) follow no flight either (p never ≤ 0.05 M g before them): no landings
    u = np.full_like(t, 0.1)
    for k in range(1, 6):
        p = p + 3.0 * weight * np.exp(-(((t - (k + 0.5) * PERIOD) / 5e-4) ** 2))
    assert ev.collisions(t, p, u, weight, 0.7, PERIOD) == []


def test_landing_start_is_the_last_sample_at_most_a_twentieth_of_the_weight():
    # flight (p = 0 exactly) until sample 1000, then the plate's force rises through
    # 0.3, 1, 2, … M g to a 20 M g peak. The start is the last sample before the peak with
    # p ≤ 0.05 M g: sample 1000 (p = 0), not 1001 (p = 0.3 M g, above ε M g)
    dt, weight = 5e-5, 100.0
    t = np.arange(0.0, 0.3, dt)
    p = np.zeros_like(t)
    p[1001:1011] = weight * np.array([0.3, 1, 2, 4, 8, 12, 16, 20, 10, 2])
    u = np.full_like(t, 0.1)
    found = ev.collisions(t, p, u, weight, 3.0, PERIOD)
    assert [(c.start, c.peak) for c in found] == [(1000, 1008)]


# ---- 3. the amplitude's noise subtraction ------------------------------------------------

def test_a_flat_background_in_the_band_is_subtracted_from_a_planted_waves_amplitude():
    # s(x, t) = a cos(2π 4x/W) (−1)^k in period k, a = 0.1 cm (K = 108 periods, P = 40
    # phases, 40 bins), on a broadband background of the same power c² in every frequency
    # bin j = 1 … K/2 of every phase's sequence (random phases: a flat spectrum, white noise
    # without its scatter), antisymmetric in x (B(x + W/2) = −B(x): zero x-mean, and
    # orthogonal to the even mode 4 of the wave, so no cross terms). The noise level is
    # then c² in every off-band bin, and at every phase the f/2 band (bins 49 … 54, weights
    # 2 and 1 at the Nyquist bin) holds the wave's mean square a²/2 plus the background's
    # 11 c²/K². Amplitude = √(2 · mean square less the background's share) = a exactly;
    # left in, the background would make it √(a² + 22 c²/K²) = 0.17 cm.
    periods, per, nx, width, a = 108, 40, 40, 16.0, 0.1
    t = np.arange(periods * per) / per
    x = (np.arange(nx) + 0.5) * width / nx
    sign = np.where(np.floor(t) % 2 == 0, 1.0, -1.0)
    wave = a * sign[:, None] * np.cos(2 * np.pi * 4 * x / width)[None, :]
    c = 0.3 * periods / np.sqrt(periods - 1)  # background rms 0.3 cm per sample
    rng = np.random.default_rng(3)
    spec = np.zeros((periods // 2 + 1, per, nx // 2), complex)
    spec[1:-1] = c * np.exp(2j * np.pi * rng.random((periods // 2 - 1, per, nx // 2)))
    spec[-1] = c * rng.choice([-1.0, 1.0], (per, nx // 2))
    half = np.fft.irfft(spec, n=periods, axis=0).reshape(periods * per, nx // 2)
    background = np.concatenate([half, -half], axis=1)
    assert np.std(background) == pytest.approx(0.3, rel=0.01)
    amp = pattern_amplitude(wave + background, t, "f/2")
    assert amp.amplitude == pytest.approx(a, rel=1e-6)
    assert np.sqrt(a**2 + 22 * c**2 / periods**2) > 1.6 * a  # what the background adds


# ---- 4. the landing threshold (1 + Γ) M g ------------------------------------------------

def test_force_peaks_between_gamma_and_one_plus_gamma_weights_are_no_landings():
    # Γ = 3: carrying the pile the plate exerts at most M (g + Γ g) = 4 M g, so only a
    # peak above 4 M g is an impact. After a flight (p = 0) each period, peaks of 3.2 and
    # 3.9 M g (above Γ M g = 3 M g, below 4 M g) are not landings; 4.2 M g is
    gamma, dt, weight = 3.0, 5e-5, 100.0
    t = np.arange(0.0, 5 * PERIOD, dt)
    heights = [3.2, 3.9, 4.2, 3.5]
    peaks = [0.45 * PERIOD + k * PERIOD for k in range(1, 5)]
    p = np.zeros_like(t)
    for height, tp in zip(heights, peaks, strict=True):
        p += weight * height * np.clip(1 - np.abs(t - tp) / 2e-3, 0, None)  # 4 ms triangle
    u = np.full_like(t, 0.1)
    found = ev.collisions(t, p, u, weight, gamma, PERIOD)
    assert [t[c.peak] for c in found] == pytest.approx([peaks[2]], abs=dt)
    # the landing starts at the foot of its triangle, 2 ms before the peak
    assert t[found[0].start] == pytest.approx(peaks[2] - 2e-3, abs=dt)


# ---- 5. the f/4 band is centred on 1/4 cycle per period --------------------------------

def test_f4_wave_slipping_within_the_lock_keeps_its_band_and_amplitude():
    # a standing wave a cos(2π 4x/W) cos(2π ε k + 0.4) in period k with ε = 1/4 + 2/K
    # (K = 108: ε = 0.2685, a pattern that repeats every 4 periods and slips 7 % of its
    # cycle per period) lies within LOCK = 0.04 of 1/4: an f/4 wave, whose band is the one
    # centred on 1/4 (0.20 … 0.30 cycles per period). The amplitude in that band is the
    # crest height a: (x-rms)² = a²/2, (peak/rms)² over the periods = 2, a = √(2 · 2 · ms).
    # A band centred elsewhere (0.15 … 0.25 for a centre at 0.2) would miss the line.
    periods, per, nx, width, a = 108, 40, 40, 16.0, 0.15
    t = np.arange(periods * per) / per
    x = (np.arange(nx) + 0.5) * width / nx
    eps = 0.25 + 2 / periods
    assert abs(eps - 0.25) < LOCK
    g = np.cos(2 * np.pi * eps * np.floor(t) + 0.4)
    rng = np.random.default_rng(7)
    s = a * g[:, None] * np.cos(2 * np.pi * 4 * x / width)[None, :] \
        + 0.02 * rng.standard_normal((t.size, nx))
    c = classify({"s": s}, t, width, 0.05)
    assert (c.state, c.band) == ("f/4", "f/4")
    assert c.band_eps == 0.25                               # f/4: a quarter cycle per period
    assert c.fields["s"].line_eps == pytest.approx(eps, abs=0.005)
    assert c.fields["s"].quarter > WAVE_SIGNIFICANCE        # the f/4 band holds the line
    assert c.amplitude.amplitude == pytest.approx(a, rel=0.05)
    assert c.amplitude_quarter.amplitude == pytest.approx(a, rel=0.05)


# ---- 8. the surface weighs each disk by its area a² -------------------------------------

def test_surface_quantile_weighs_disks_by_area_not_radius():
    # bin 0: a disk a = 0.3 (top 1.0) under one a = 0.1 (top 2.0): areas 9 : 1, so 0.9 of
    # the area lies at or below 1.0 and the 0.85 quantile is 1.0 (by radius, 3 : 1, only
    # 0.75 would lie there, and it would be 2.0).
    # bin 1: a disk a = 0.2 (top 1.0) under three a = 0.1 (tops 1.5, 1.6, 1.7): cumulative
    # area 4/7, 5/7, 6/7, 1 at tops 1.0, 1.5, 1.6, 1.7 → the 0.85 quantile is 1.6, the
    # 0.7 quantile 1.5 (by radius 0.4, 0.6, 0.8, 1 → 1.7 and 1.6)
    r = np.array([0.3, 0.1, 0.2, 0.1, 0.1, 0.1])
    top = np.array([1.0, 2.0, 1.0, 1.5, 1.6, 1.7])
    x = np.array([0.5, 0.6, 1.5, 1.4, 1.6, 1.3])
    y = top - r
    assert surface_profile(x, y, r, 2.0, 1.0, 0.85) == pytest.approx([1.0, 1.6])
    assert surface_profile(x, y, r, 2.0, 1.0, 0.7) == pytest.approx([1.0, 1.5])


# ---- 1, 6, 7 through analyse_run: a planted run with unequal landings ------------------

TIMESTEP, SPP, SERIES_EVERY, DUMP_EVERY = 1e-5, 10_000, 10, 500  # T = 0.1 s, 20 snapshots
RUN_STEPS, V0, WIDTH, BINS = 70_000, 30.0, 8.0, 16
#: Landing starts (steps), all on snapshots; each force peak 200 steps later, U peak 300.
STARTS = (12_000, 18_000, 33_000, 39_000, 45_000, 60_000, 66_000)
PEAK_AFTER, U_PEAK_AFTER = 200, 300
#: r = Pearson(V_x(t_a), h(t_b)) planted at each of the six steady landings (the last
#: landing has no next one and is not steady): mean 0.25, median 0.65.
R_PLANTED = (0.9, 0.8, 0.7, 0.6, -0.5, -1.0)
#: U/U_peak = 2^(−s/T) after each U peak: its half-life is one period.
HALF_LIFE = PERIOD
K = 2 * np.pi * 2 / WIDTH  # mode 2
XC = (np.arange(BINS) + 0.5) * WIDTH / BINS


def _run_series() -> np.ndarray:
    step = np.arange(0, RUN_STEPS + 1, SERIES_EVERY)
    t = step * TIMESTEP
    weight = BINS * 2 * 1.0 * G  # 32 disks of 1 g
    p = np.zeros_like(t)
    u = np.full_like(t, 0.5)
    for k, s0 in enumerate(STARTS):
        # force: 0 in flight, a triangle from the start (p = 0 there) to 20 M g and back
        p += np.interp(step, [s0, s0 + PEAK_AFTER, s0 + 2 * PEAK_AFTER], [0, 20 * weight, 0],
                       left=0, right=0)
        # U: 2^(−s/T) from the U peak to the next start, then a linear rise back to 1 at
        # the next U peak
        peak = s0 + U_PEAK_AFTER
        end = STARTS[k + 1] if k + 1 < len(STARTS) else RUN_STEPS
        decay = (step >= peak) & (step <= end)
        u[decay] = 2.0 ** (-(step[decay] - peak) * TIMESTEP / HALF_LIFE)
    for s0 in STARTS:
        rise = (step > s0) & (step < s0 + U_PEAK_AFTER)
        u[rise] = np.interp(step[rise], [s0, s0 + U_PEAK_AFTER], [u[step == s0][0], 1.0])
    cols = {"step": step, "t": t, "U": u * V0, "Vy": 0 * t, "p": p, "y_plate": 0 * t,
            "v_plate": 0 * t, "com_x": 0 * t + 4, "com_y": 0 * t + 2, "ke": 0 * t,
            "erot": 0 * t, "plate_overlap": 0 * t}
    return np.column_stack([cols[c] for c in SERIES_COLUMNS])


def _patterns(step: int) -> tuple[np.ndarray, np.ndarray]:
    """(V_x, h − mean) per bin at a snapshot: h = sin Kx at each start (t_b), −sin Kx one
    snapshot earlier, V_x = r sin Kx + √(1 − r²) cos 2Kx at the snapshot after the U peak
    (t_a); sin Kx ⟂ cos 2Kx with equal norms over the bins, so Pearson gives r exactly."""
    other = np.cos(3 * K * XC)
    for s0, r in zip(STARTS, (*R_PLANTED, 1.0), strict=True):
        if step == s0:
            return other, np.sin(K * XC)
        if step == s0 - DUMP_EVERY:
            return other, -np.sin(K * XC)
        if step == s0 + DUMP_EVERY:
            return r * np.sin(K * XC) + np.sqrt(1 - r * r) * np.cos(2 * K * XC), other
    return other, other


def _frame(step: int) -> str:
    vx, h = _patterns(step)
    rows, ident = [], 1
    for b in range(BINS):
        for j in range(2):
            rows.append(f"{ident} 0.1 1.0 {XC[b] + (j - 0.5) * 0.1} {1.0 + 0.1 * h[b]} 0 "
                        f"{vx[b]} 0 0")
            ident += 1
    return dump_frame(step, rows, WIDTH)


@pytest.fixture(scope="module")
def unequal_run(tmp_path_factory) -> tuple[Path, dict]:
    d = tmp_path_factory.mktemp("unequal_landings")
    frames = (_frame(step) for step in range(0, RUN_STEPS + 1, DUMP_EVERY))
    write_planted_run(d, _run_series(), frames, BINS * 2, dump_every=DUMP_EVERY)
    return d, analyse_run(d, OPTS)


def test_planted_run_has_the_planted_landings(unequal_run):
    _, obs = unequal_run
    assert obs["n_landings"] == len(STARTS)
    assert obs["n_collisions"] == len(R_PLANTED) == obs["n_correlation_collisions"]


def test_r_is_the_mean_over_landings_of_the_per_landing_r(unequal_run):
    # per landing r = 0.9, 0.8, 0.7, 0.6, −0.5, −1.0 (t_b the snapshot at the start itself,
    # t_a the first after the U peak): r is their mean 0.25 (their median would be 0.65;
    # t_b one snapshot early, where h = −sin Kx, would give −0.25), r_std their standard
    # deviation (ddof 1)
    _, obs = unequal_run
    assert obs["r_h"] == pytest.approx(np.mean(R_PLANTED))
    assert obs["r_h_std"] == pytest.approx(np.std(R_PLANTED, ddof=1))
    # one snapshot earlier (h = −sin Kx) every r flips
    assert obs["r_h_b1"] == pytest.approx(-np.mean(R_PLANTED))


def test_tau_only_over_the_lags_half_the_segments_reach(unequal_run):
    # segments run from each U peak to the next start: 5700 steps (four of them) or 14700
    # (two), 570 or 1470 series rows. Half of the six (three) reach only the lags below
    # 570 rows (0.57 T), where U_a = 2^(−t/T) > 2^(−0.57) = 0.67 stays above 1/2: τ is
    # censored, with the lower bound 0.57 T. (Over every lag the two long segments would
    # give τ = 1 T.)
    d, obs = unequal_run
    u_a = pd.read_csv(d / "U_a.csv")
    assert set(u_a["n_segments"]) == {6, 2}
    assert u_a["n_segments"].iloc[569] == 6 and u_a["n_segments"].iloc[570] == 2
    np.testing.assert_allclose(u_a["U_a"], 2.0 ** -u_a["t_over_T"], rtol=1e-9)
    assert obs["tau_censored"] is True
    assert np.isnan(obs["tau_over_T"])
    assert obs["tau_lower_bound_over_T"] == pytest.approx(0.57)
