"""Each estimator against synthetic data with a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import events as ev
from analysis.fields import binned_fields, fill_periodic, periodic_derivative
from analysis.stats import (
    VelocityAutocorrelation,
    above_floor,
    aligned_decay,
    half_life,
    pearson,
)
from bench.legacy_waves import SIGNIFICANCE, wave_order


def test_periodic_derivative_of_sine_is_cosine():
    n, width = 64, 16.0
    dx = width / n
    x = (np.arange(n) + 0.5) * dx
    k = 2 * np.pi / width * 3
    d = periodic_derivative(np.sin(k * x), dx)
    # central difference: d = k cos(kx) · sin(k dx)/(k dx); error (k dx)²/6 ≈ 1.4 %
    np.testing.assert_allclose(d, k * np.cos(k * x) * np.sin(k * dx) / (k * dx), atol=1e-12)
    assert np.max(np.abs(d - k * np.cos(k * x))) < (k * dx) ** 2 / 6 * k * 1.01


def test_fill_periodic_interpolates_across_the_seam():
    v = np.array([np.nan, 1.0, 2.0, np.nan, np.nan, 5.0, np.nan])
    out = fill_periodic(v)
    # index 6 and 0 lie between 5.0 (index 5) and 1.0 (index 8 ≡ 1): steps of −4/3
    np.testing.assert_allclose(out, [7 / 3, 1, 2, 3, 4, 5, 11 / 3])


def test_binned_fields_recover_planted_profiles():
    rng = np.random.default_rng(3)
    width, n = 8.0, 200_000
    x = rng.uniform(0, width, n)
    y = 1.0 + 0.3 * np.sin(2 * np.pi * x / width) + rng.normal(0, 0.01, n)
    vx = np.cos(2 * np.pi * x / width)
    mass = np.full(n, 0.1)
    f = binned_fields(x, y, vx, 0 * vx, mass, width, 0.5)
    xc = (np.arange(16) + 0.5) * 0.5
    # bin averages of sin/cos are smaller by sinc(dx/W) = 0.9936; noise ~1e-3
    np.testing.assert_allclose(f["h"], 1 + 0.3 * 0.9936 * np.sin(2 * np.pi * xc / width),
                               atol=3e-3)
    np.testing.assert_allclose(f["Vx"], 0.9936 * np.cos(2 * np.pi * xc / width), atol=3e-3)
    assert f["m"].mean() == pytest.approx(n / width)
    assert f["dh"].argmax() in (15, 0)  # steepest rise of h at x ≈ 0


def test_pearson_of_planted_linear_relation():
    rng = np.random.default_rng(1)
    a = rng.normal(size=20000)
    noise = rng.normal(size=20000)
    b = 2 * a + noise  # r = 2 / sqrt(5)
    assert pearson(a, b) == pytest.approx(2 / np.sqrt(5), abs=0.01)
    assert pearson(a, -3 * a + 1) == pytest.approx(-1.0)
    assert np.isnan(pearson(a, np.ones_like(a)))


def test_half_life_of_planted_exponential():
    t = np.linspace(0, 1, 2001)
    tau = 0.137
    assert half_life(t, np.exp(-np.log(2) * t / tau)) == pytest.approx(tau, abs=1e-6)
    assert np.isnan(half_life(t, np.ones_like(t)))


def test_aligned_decay_normalises_and_counts_variable_segments():
    t = np.arange(1000) * 1e-3
    u = np.zeros_like(t)
    peaks, stops = [100, 400, 700], [350, 700, 900]  # cut at each next start: 250, 300, 200
    for k, amp in zip(peaks, [1.0, 3.0, 0.5], strict=True):
        u[k:k + 300] = amp * np.exp(-(t[k:k + 300] - t[k]) / 0.05)
    mean, count, segs = aligned_decay(u, np.array(peaks), np.array(stops))
    assert segs.shape == (3, 300)
    np.testing.assert_array_equal(count[[0, 199, 200, 249, 250, 299]], [3, 3, 2, 2, 1, 1])
    np.testing.assert_allclose(mean, np.exp(-t[:300] / 0.05), rtol=1e-12)
    assert half_life(t[:300], mean) == pytest.approx(0.05 * np.log(2), abs=1e-4)


def test_decay_above_the_floor_runs_from_one_to_zero():
    seg = np.array([[1.0, 0.8, 0.6, 0.5, np.nan], [1.0, 0.9, 0.7, 0.6, 0.4]])
    out = above_floor(seg)
    np.testing.assert_allclose(out[0, :4], [1.0, 0.6, 0.2, 0.0])
    np.testing.assert_allclose(out[1], [1.0, 5 / 6, 0.5, 1 / 3, 0.0])


def test_velocity_autocorrelation_of_planted_oscillation():
    acf = VelocityAutocorrelation(max_lag=10)
    rng = np.random.default_rng(0)
    phases = rng.uniform(0, 2 * np.pi, 5000)
    w = 2 * np.pi / 20  # period of 20 frames
    for k in range(200):
        acf.add(np.cos(w * k + phases) * (3.0 if k < 50 else 1.0))
    # <cos(φ) cos(φ + wτ)> over random φ = cos(wτ) / 2, from the origins after the first 50
    steady = np.arange(200) >= 50
    c, count = acf.result(steady)
    np.testing.assert_allclose(c, 0.5 * np.cos(w * np.arange(11)), atol=0.02)
    np.testing.assert_array_equal(count, 150 - np.arange(11))
    assert len(acf.buffer) == 11  # memory bounded by the lag, not by the frames
    # one origin per 20 frames (one phase of the oscillation)
    c_phase, n_phase = acf.result(steady & (np.arange(200) % 20 == 0))
    assert n_phase[0] == 7  # frames 60, 80, …, 180
    np.testing.assert_allclose(c_phase, 0.5 * np.cos(w * np.arange(11)), atol=0.03)


@pytest.mark.parametrize("n_disks", [50, 800, 1601])
def test_velocity_autocorrelation_is_each_pair_mean_to_the_bit(n_disks):
    # every entry is np.mean(v(t0) v(t0 + lag)) of its two frames, exactly (the tables
    # are compared byte for byte across changes): odd and even disk counts, a lag window
    # longer than the frames fed at the start
    rng = np.random.default_rng(n_disks)
    frames = [rng.normal(size=n_disks) * rng.uniform(0.1, 3.0) for _ in range(60)]
    acf = VelocityAutocorrelation(max_lag=25)
    for v in frames:
        acf.add(v)
    for origin in (0, 10, 40):
        for lag in (0, 1, 7, 19):
            assert acf.rows[origin][lag] == float(np.mean(frames[origin] * frames[origin + lag]))
    assert np.isnan(acf.rows[50][15])  # frame 65 never came


def test_fields_are_mass_weighted():
    # two disks per bin, masses 3 and 1, v_x +1 and −1: V_x = 0.5 (a plain mean gives 0)
    x = np.array([0.1, 0.2, 1.1, 1.2])
    mass = np.array([3.0, 1.0, 3.0, 1.0])
    f = binned_fields(x, np.array([1.0, 2.0, 1.0, 2.0]), np.array([1.0, -1, 1, -1]),
                      np.array([2.0, 6, 2, 6]), mass, 2.0, 1.0)
    np.testing.assert_allclose(f["Vx"], [0.5, 0.5])
    np.testing.assert_allclose(f["Vy"], [3.0, 3.0])
    np.testing.assert_allclose(f["h"], [1.25, 1.25])
    np.testing.assert_allclose(f["m"], [2.0, 2.0])  # number, not mass, per length


def _profiles(pattern, periods=28, n=40, noise=0.0, seed=0):
    """Strobe profiles: a bouncing mean height plus pattern(k, x) plus white noise."""
    rng = np.random.default_rng(seed)
    x = np.arange(n) / n
    rows = [1.0 + 0.2 * k % 0.3 + pattern(k, x) for k in range(periods)]
    return np.array(rows) + rng.normal(0, noise, (periods, n))


def _mode(x):
    return np.cos(2 * np.pi * 2 * x)


def test_wave_that_flips_every_period_is_f2():
    # noise of the same rms as the wave (the paper-scale runs have about that much)
    w = wave_order(_profiles(lambda k, x: 0.3 * (-1) ** k * _mode(x), noise=0.2), 0.05)
    assert w.state == "f/2" and w.order_half > 2 * SIGNIFICANCE


def test_drifting_f2_wave_is_still_f2():
    # the standing wave's nodes wander by 1/80 of the box per period
    def drifting(k, x):
        return 0.3 * (-1) ** k * np.cos(2 * np.pi * 2 * (x - k / 80))
    w = wave_order(_profiles(drifting, noise=0.2), 0.05)
    assert w.state == "f/2"


def test_wave_that_repeats_every_four_periods_is_f4():
    w = wave_order(_profiles(lambda k, x: 0.3 * np.cos(np.pi * k / 2 + 0.4) * _mode(x),
                             noise=0.2), 0.05)
    assert w.state == "f/4" and w.order_quarter > 2 * SIGNIFICANCE


@pytest.mark.parametrize("seed", range(20))
def test_noise_is_none(seed):
    w = wave_order(_profiles(lambda k, x: 0.0 * x, noise=0.3, seed=seed), 0.05)
    assert w.state == "none"
    assert w.order_half < SIGNIFICANCE and w.order_quarter < SIGNIFICANCE


def test_noise_on_the_fewest_bins_is_none():
    for seed in range(200):
        w = wave_order(_profiles(lambda k, x: 0.0 * x, n=8, noise=0.3, seed=seed), 0.05)
        assert w.state == "none", seed
    with pytest.raises(ValueError, match="x bins"):
        wave_order(_profiles(lambda k, x: 0.0 * x, n=4), 0.05)


def test_frozen_pattern_is_other_and_tiny_wave_is_none():
    assert wave_order(_profiles(lambda k, x: 0.3 * _mode(x), noise=0.05), 0.05).state == "other"
    assert wave_order(_profiles(lambda k, x: 0.01 * (-1) ** k * _mode(x)), 0.05).state == "none"


def _planted_force(gamma=3.0, weight=100.0):
    """p(t), U(t) with 9 landing slots a period apart: a linear force rise from a foot
    2 ms before each peak, a secondary peak (a pile's internal collision, 6 M g) 0.1 T
    after it, slot 4 replaced by a carrying bump of 2.5 M g (between M g and (1 + Γ) M g),
    a flight force of 0.02 M g (a few disks left on the plate), and U rising steepest
    3 ms after each force peak."""
    period, dt = 0.1, 5e-5
    t = np.arange(0, 1.0, dt)
    p = np.full_like(t, 0.02 * weight)
    u = np.full_like(t, 0.05)
    slots = [0.137 + period * k for k in range(9)]
    impacts = [ti for k, ti in enumerate(slots) if k != 4]
    for ti in impacts:
        rise = (t >= ti - 2e-3) & (t <= ti)
        p[rise] = 20 * weight * (t[rise] - (ti - 2e-3)) / 2e-3
        fall = (t > ti) & (t < ti + 1e-3)
        p[fall] = 20 * weight * (1 - (t[fall] - ti) / 1e-3)
        p += 6 * weight * np.exp(-(((t - ti - 0.01) / 3e-4) ** 2))
        u += np.where(t >= ti + 3e-3, np.exp(-(t - ti - 3e-3) / 0.01), 0) * (t < ti + 0.08)
    p += 2.5 * weight * np.exp(-(((t - slots[4]) / 2e-3) ** 2))
    return t, p, u, weight, gamma, period, np.array(impacts)


def test_collisions_from_planted_impacts():
    t, p, u, weight, gamma, period, impacts = _planted_force()
    dt = t[1] - t[0]
    found = ev.collisions(t, p, u, weight, gamma, period)
    # threshold (1 + Γ) M g: the 2.5 M g bump is no collision; minimum separation: the
    # secondary peaks 0.1 T after each landing are not new ones
    np.testing.assert_allclose(t[[c.peak for c in found]], impacts, atol=dt)
    # the start is the last flight sample at the foot of the rise (p ≤ 0.05 M g), not the
    # sample before the peak nor one up the rising edge (p ≤ M g is 2 samples later)
    np.testing.assert_allclose(t[[c.start for c in found]], impacts - 2e-3, atol=dt / 2)
    # the steepest rise of U is 3 ms after the force peak, not at it
    np.testing.assert_allclose(ev.rise_times(t, u, found), impacts + 3e-3, atol=2 * dt)


def test_force_peak_without_flight_is_no_landing():
    t, p, u, weight, gamma, period, impacts = _planted_force()
    p[t < 0.137 + 0.5 * period] = weight  # resting on the plate until after the first peak
    p += 6 * weight * np.exp(-(((t - 0.003) / 3e-4) ** 2))  # the plate pushing the pile
    found = ev.collisions(t, p, u, weight, gamma, period)
    assert len(found) == len(impacts) - 1
    assert t[found[0].peak] == pytest.approx(impacts[1], abs=t[1] - t[0])


def test_landing_layer_and_its_free_fall():
    x = np.array([0.1, 0.2, 0.3, 1.1, 1.2])
    y = np.array([0.5, 0.6, 3.0, 0.2, 0.3])  # bin 0: two low disks and one thrown up
    vy = np.array([-10.0, -20.0, 300.0, -30.0, -40.0])
    mass = np.array([1.0, 3.0, 1.0, 1.0, 1.0])
    v = ev.bottom_layer_vy(x, y, vy, mass, 2.0, 1.0, 0.4)
    assert v == pytest.approx((-10 - 60 - 30 - 40) / 6)  # mass-weighted, the top one out
    v_coll = ev.collision_velocity(np.array([0.105]), np.array([0.1]), np.array([v]),
                                   np.array([5.0]), 981.0)
    assert v_coll[0] == pytest.approx(5.0 - (v - 981.0 * 0.005))


def test_ensemble_over_seeds():
    import pandas as pd

    from analysis.sweep import ensemble

    rows = [{"system": "main", "f": 10.0, "Gamma": 3.0, "seed": s, "tau_over_T": tau,
             "peak_U": 0.3, "wave_state": state}
            for s, tau, state in ((1, 0.2, "f/2"), (2, 0.3, "f/2"), (3, 0.4, "none"))]
    e = ensemble(pd.DataFrame(rows)).iloc[0]
    assert e["seeds"] == 3
    assert e["tau_over_T_mean"] == pytest.approx(0.3)
    assert e["tau_over_T_std"] == pytest.approx(0.1)
    assert e["tau_over_T_sem"] == pytest.approx(0.1 / np.sqrt(3))
    assert e["peak_U_std"] == pytest.approx(0.0)
    assert e["wave_states"] == "f/2/none"


@pytest.mark.parametrize(("spp", "every"), [(200_000, 5000), (12_500, 312), (1000, 7)])
def test_strobe_takes_one_snapshot_per_period(spp, every):
    from analysis.context import is_strobe

    steps = np.arange(0, 30 * spp, every)
    chosen = steps[[is_strobe(int(s), spp, every) for s in steps]]
    assert len(chosen) == 30 or (len(chosen) == 29 and chosen[-1] > 28 * spp)
    off = np.minimum(chosen % spp, spp - chosen % spp)
    assert off.max() <= every / 2
