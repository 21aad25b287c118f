"""The surface profile, the wave classifier on planted space–time fields, the pattern's
amplitude and wavelength, and the onset fit on synthetic amplitude curves."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from analysis.fields import binned_fields, surface_profile
from analysis.onset import fit_onset
from analysis.readers import iter_frames
from analysis.sweep import dispersion, onsets, state_bracket
from analysis.sweep_figures import fig_phase, shown_state
from analysis.waves import (
    LOCK,
    MIN_PERIODS,
    THRESHOLDS,
    WAVE_SIGNIFICANCE,
    _band_masks,
    _noise_level,
    band_weights,
    classify,
    field_order,
    fold_weights,
    folded_spectrum,
    pattern_amplitude,
    robust_mean,
    static_threshold,
    strobe_cube,
    wave_threshold,
)
from bench.legacy_waves import wave_order

P, NX, W = 40, 40, 16.0  # samples per period, bins, box width (cm): the main system's

# ---- the surface profile ------------------------------------------------------------

def _column(rng, n_bins=8, per_bin=20, width=8.0):
    """A dense layer of equal disks (top at y ≈ 2) in every bin."""
    dx = width / n_bins
    x = (np.repeat(np.arange(n_bins), per_bin) + rng.uniform(0.05, 0.95, n_bins * per_bin)) * dx
    y = np.tile(np.linspace(0.1, 1.9, per_bin), n_bins)
    return x, y, np.full(x.size, 0.1)


def test_surface_ignores_a_disk_thrown_up_where_the_highest_top_follows_it():
    rng = np.random.default_rng(1)
    x, y, r = _column(rng)
    base = surface_profile(x, y, r, 8.0, 1.0, 0.9)
    y2 = y.copy()
    y2[3] = 9.0  # one disk of bin 0 thrown 7 cm above the layer
    s = surface_profile(x, y2, r, 8.0, 1.0, 0.9)
    top = surface_profile(x, y2, r, 8.0, 1.0, 1.0)
    assert abs(s[0] - base[0]) < 0.2          # one layer spacing at most
    assert top[0] == pytest.approx(9.1)       # q = 1: the flying disk's top
    np.testing.assert_allclose(s[1:], base[1:])


def test_surface_is_the_area_quantile_of_the_tops():
    # bin 0: tops 1.1, 2.1, 10.1 of equal area; bin 1: tops 1.1 (area 1) and 3.1 (area 3)
    x = np.array([0.1, 0.2, 0.3, 1.1, 1.2])
    y = np.array([1.0, 2.0, 10.0, 1.0, 2.9])
    r = np.array([0.1, 0.1, 0.1, 0.1, 0.2])
    r2 = np.sqrt(np.array([1, 1, 1, 1, 3.0]) / 1.0) * 0.1
    np.testing.assert_allclose(surface_profile(x, y, r, 2.0, 1.0, 0.6), [2.1, 3.1])
    # with areas 1 : 3 in bin 1, a quarter of the area lies at the lower top
    s = surface_profile(x, y - r + r2, r2, 2.0, 1.0, 0.25)
    assert s[1] == pytest.approx(1.0 + 0.1)


def test_surface_fills_empty_bins_and_binned_fields_adds_it_on_request():
    x = np.array([0.5, 2.5])
    y = np.array([1.0, 3.0])
    r = np.array([0.1, 0.1])
    np.testing.assert_allclose(surface_profile(x, y, r, 4.0, 1.0, 0.9), [1.1, 2.1, 3.1, 2.1])
    f = binned_fields(x, y, 0 * x, 0 * x, np.ones(2), 4.0, 1.0)
    assert "s" not in f and len(f) == 8
    g = binned_fields(x, y, 0 * x, 0 * x, np.ones(2), 4.0, 1.0, radius=r, surface_quantile=0.9)
    np.testing.assert_allclose(g["s"], [1.1, 2.1, 3.1, 2.1])
    with pytest.raises(ValueError):
        surface_profile(x, y, r, 4.0, 1.0, 0.0)


def test_surface_of_a_real_vibrated_pile_lies_between_its_centre_of_mass_and_top(vibrated):
    for fr in iter_frames(vibrated / "dump.lammpstrj.gz"):
        width = fr.box[1] - fr.box[0]
        f = binned_fields(fr.x, fr.y, fr.vx, fr.vy, fr.mass, width, 0.4, radius=fr.radius,
                          surface_quantile=0.9)
        top = surface_profile(fr.x, fr.y, fr.radius, width, 0.4, 1.0)
        assert np.all(f["s"] > f["h"]) and np.all(f["s"] <= top + 1e-12)


# ---- planted space–time fields ------------------------------------------------------

def _fields(temporal, periods=28, seed=0, amp=0.15, mode=4, vx_only=False, drift=0.0,
            landing=None, vx_amp=2.0):
    """{s, Vx, m}[t, x]: a standing wave amp·cos(2π mode x/W)·temporal(cycle) in s (cm) and
    a V_x burst after each landing, on frozen-per-period and white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(periods * P) / P
    x = (np.arange(NX) + 0.5) * W / NX
    period = np.floor(t)
    land = period + (0.0 if landing is None else landing(period))
    cycle = np.where(t >= land, period, period - 1)
    g = temporal(cycle)
    shape = np.cos(2 * np.pi * mode * (x[None, :] - drift * t[:, None]) / W)
    frozen = np.repeat(rng.standard_normal((periods, NX)), P, axis=0)
    s = (0.0 if vx_only else amp) * g[:, None] * shape + 0.05 * frozen \
        + 0.03 * rng.standard_normal(frozen.shape) + 0.2 * np.sin(2 * np.pi * t)[:, None]
    since = np.where(t >= land, t - land, t - land + 1)
    vx = vx_amp * g[:, None] * shape * np.exp(-since / 0.1)[:, None] \
        + rng.standard_normal(frozen.shape) * (0.2 + 3 * np.exp(-since / 0.1))[:, None]
    m = 50 + 5 * np.repeat(rng.standard_normal((periods, NX)), P, axis=0)
    return {"s": s, "Vx": vx, "m": m}, t


def _f2(c):
    return np.where(c % 2 == 0, 1.0, -1.0)


def _f4(c):
    return np.cos(np.pi * c / 2 + 0.4)


@pytest.mark.parametrize("periods", [28, 108])
def test_planted_f2_wave_is_f2_with_its_amplitude_and_wavelength(periods):
    c = classify(*_fields(_f2, periods), W, 0.05)
    assert (c.state, c.deciding_field) == ("f/2", "s")
    assert c.fields["Vx"].state == "f/2"             # a second field tells the same
    assert c.amplitude.amplitude == pytest.approx(0.15, rel=0.1)
    assert c.amplitude.spread < 0.03
    assert (c.wavelength.n, c.wavelength.wavelength) == (4, 4.0)
    assert c.wavelength.wavelength_min < 4.0 < c.wavelength.wavelength_max


def test_planted_f4_wave_is_f4_with_its_amplitude():
    c = classify(*_fields(_f4), W, 0.05)
    assert (c.state, c.deciding_field) == ("f/4", "s")
    assert abs(c.fields["s"].line_eps - 0.25) < LOCK
    assert c.amplitude.amplitude == pytest.approx(0.15, rel=0.1)


def test_f4_whose_landings_wander_through_the_period_is_f4_whatever_the_strobe_phase():
    # the pattern switches at landings whose phase wanders over 0.05 … 0.95 of the period,
    # so that no fixed strobe phase sees one pattern per cycle; every phase together does
    fields, t = _fields(_f4, 108, landing=lambda p: 0.5 + 0.45 * np.sin(2 * np.pi * p / 50))
    c = classify(fields, t, W, 0.05)
    assert c.state == "f/4"
    assert c.amplitude.amplitude == pytest.approx(0.15, rel=0.15)


def test_pattern_seen_only_just_after_landings_at_mid_period_is_found():
    # only V_x carries it, in a burst right after landings at phase 0.5: one snapshot per
    # period at phase 0 sees none of it
    fields, t = _fields(_f4, 28, vx_only=True, landing=lambda p: 0.5 + 0 * p, vx_amp=5.0)
    strobe = wave_order(fields["Vx"][::P], 0.0)
    assert max(strobe.order_half, strobe.order_quarter) < 5.0
    c = classify(fields, t, W, 0.0, amplitude_field="s")
    assert (c.state, c.deciding_field) == ("f/4", "Vx")
    assert c.fields["s"].state == "none" and c.fields["Vx"].line > WAVE_SIGNIFICANCE


def test_slowly_drifting_and_phase_slipping_waves_keep_their_state():
    drift = classify(*_fields(_f2, 108, drift=W / 200), W, 0.05)
    jumps = np.cumsum(np.random.default_rng(4).random(108) < 1 / 20)
    slip = classify(*_fields(lambda c: _f4(c + jumps[np.clip(c, 0, 107).astype(int)]), 108),
                    W, 0.05)
    assert (drift.state, slip.state) == ("f/2", "f/4")


def test_fast_drift_shifts_the_line_off_f2_and_is_other():
    # nodes sliding W/40 per period Doppler-shift the mode-4 line by 0.1 cycle per period
    c = classify(*_fields(_f2, 108, drift=W / 40), W, 0.05)
    assert (c.state, c.detail) == ("other", "unlocked")
    assert c.band_eps == pytest.approx(0.4, abs=0.02)


@pytest.mark.parametrize("seed", range(6))
def test_noise_is_none(seed):
    c = classify(*_fields(lambda c: 0 * c, 28, seed=seed), W, 0.05)
    assert c.state == "none"
    assert all(o.state == "none" for o in c.fields.values())


def test_frozen_pattern_is_other_static_and_grain_scale_roughness_is_none():
    c = classify(*_fields(lambda c: 1.0 + 0 * c), W, 0.05)
    assert (c.state, c.detail, c.band) == ("other", "static", "static")
    assert c.amplitude.amplitude == pytest.approx(0.15, rel=0.1)
    rough = classify(*_fields(lambda c: 1.0 + 0 * c, amp=0.02), W, 0.05)
    assert rough.state == "none"


def test_locked_wave_below_the_roughness_floor_is_still_a_wave():
    """A V_x f/2 wave that moves the surface by 0.02 cm (< wave_min_amplitude): f/2, with
    its small amplitude reported (the phase profile's f = 31.25 Hz, Γ = 2)."""
    c = classify(*_fields(_f2, 28, amp=0.02), W, 0.05)
    assert (c.state, c.deciding_field) == ("f/2", "Vx")
    assert c.amplitude.amplitude < 0.05


@pytest.mark.parametrize("bins", [40, 80])
def test_noise_orders_stay_below_the_threshold_over_trials(bins):
    # a noise model of the calibration: fresh each period, frozen within it, on the main
    # box's 40 bins and the phase profile's 80 (the threshold is calibrated for each)
    rng = np.random.default_rng(11)
    t = np.arange(MIN_PERIODS * P) / P
    orders = [field_order(folded_spectrum(
        np.repeat(rng.standard_normal((MIN_PERIODS, bins)), P, axis=0), t)).line
        for _ in range(100)]
    assert 1.0 < np.median(orders) and max(orders) < wave_threshold(MIN_PERIODS, bins)


def test_thresholds_fall_with_the_periods_and_rise_with_the_bins():
    """The order of noise is not independent of the run: its largest value over a run
    falls as K widens the bands (h = ⌊0.05 K⌋ bins either side) and lengthens each row's
    noise estimate, and rises with the number of wavenumbers searched (bins/2), so the
    thresholds are calibrated per (K, bins): linear in K between the calibrated K of the
    same h, each bin count taking the calibrated one at or above it."""
    for thr in (wave_threshold, static_threshold):
        for bins in (8, 40, 60, 80, 160):
            ks = [thr(k, bins) for k in range(20, 404, 4)]
            assert ks == sorted(ks, reverse=True)
        for k in (28, 40, 52, 108):
            row = [thr(k, b) for b in (8, 40, 41, 80, 81, 160)]
            assert row == sorted(row) and row[-1] > row[3]
    for (k, bins), (wave, static) in THRESHOLDS.items():
        assert (wave_threshold(k, bins), static_threshold(k, bins)) == (wave, static)
        assert wave_threshold(k + 2, bins) <= wave and wave_threshold(k, bins - 1) <= wave
    assert wave_threshold(MIN_PERIODS, NX) == WAVE_SIGNIFICANCE
    # between two calibrated K of one h: on the chord; past them: the one below
    mid = 0.5 * (THRESHOLDS[(40, 40)][0] + THRESHOLDS[(56, 40)][0])
    assert wave_threshold(48, 40) == pytest.approx(mid)
    assert wave_threshold(39, 40) == THRESHOLDS[(36, 40)][0]
    assert wave_threshold(400, 40) == THRESHOLDS[(100, 40)][0]


# ---- one order for every band (issue 17, item 1) ----------------------------------------

def _equal_ms(periods, sigma, seed):
    """s fields [t, x] of an f/2 pattern a (−1)^k cos(2π 4x/W) and an f/4 pattern
    √2 a cos(πk/2 + 0.4) cos(2π 4x/W) of equal mean square (a = 0.15 cm), on the same noise
    (frozen within each period, rms sigma, plus white 0.6 sigma)."""
    rng = np.random.default_rng(seed)
    t = np.arange(periods * P) / P
    x = (np.arange(NX) + 0.5) * W / NX
    k = np.floor(t)
    shape = np.cos(2 * np.pi * 4 * x / W)[None, :]
    noise = sigma * np.repeat(rng.standard_normal((periods, NX)), P, axis=0) \
        + 0.6 * sigma * rng.standard_normal((t.size, NX))
    f2 = 0.15 * np.where(k % 2 == 0, 1.0, -1.0)[:, None] * shape + noise
    f4 = 0.15 * np.sqrt(2) * np.cos(np.pi * k / 2 + 0.4)[:, None] * shape + noise
    return f2, f4, t


@pytest.mark.parametrize("periods", [28, 108])
def test_f2_and_f4_patterns_of_equal_mean_square_have_equal_orders(periods):
    """The one-sided spectrum keeps an interior line (ε = 1/4) in one bin of its two (+ε
    and its mirror −ε) and the Nyquist line (ε = 1/2) whole: counted one-sided, an f/4
    pattern holds half the power of an f/2 one of the same mean square, and scored half
    its order (0.50 without noise, 1/1.9 with). Both mirror images counted (band_weights),
    the band powers agree without noise and the orders with it."""
    f2, f4, t = _equal_ms(periods, 0.0, 0)
    b = band_weights(periods)
    p2 = (folded_spectrum(f2, t).power @ b.T)[3, periods // 2]     # n = 4, ε = 1/2
    p4 = (folded_spectrum(f4, t).power @ b.T)[3, periods // 4]     # n = 4, ε = 1/4
    assert p4 / p2 == pytest.approx(1.0, rel=0.1)
    one_sided = folded_spectrum(f4, t).power[3, periods // 4 - 1: periods // 4 + 2].sum() \
        / folded_spectrum(f2, t).power[3, [periods // 2 - 1, periods // 2, periods // 2 - 1]].sum()
    assert one_sided == pytest.approx(0.5, rel=0.05)               # the old bias
    for sigma in (0.05, 0.15):                                      # orders ~600 and ~70
        half, quarter = [], []
        for seed in range(6):
            f2, f4, t = _equal_ms(periods, sigma, seed)
            o2, o4 = field_order(folded_spectrum(f2, t)), field_order(folded_spectrum(f4, t))
            assert (o2.state, o4.state) == ("f/2", "f/4")
            half.append(o2.half)
            quarter.append(o4.quarter)
        assert np.mean(quarter) == pytest.approx(np.mean(half), rel=0.1)


def test_stronger_f4_beside_a_weaker_f2_decides_f4_with_f2_secondary():
    # an f/4 pattern of 1.5 times the mean square of an f/2 one in the same mode: with the
    # f/4 line scored at half its power (0.75 of the f/2 order) it would lose to the f/2
    fields, t = _fields(_f2, 108)
    x = (np.arange(NX) + 0.5) * W / NX
    g = np.sqrt(2 * 1.5) * 0.15 * np.cos(np.pi * np.floor(t) / 2 + 0.4)
    fields = {"s": fields["s"] + g[:, None] * np.cos(2 * np.pi * 4 * x / W)[None, :]}
    c = classify(fields, t, W, 0.05)
    assert (c.state, c.secondary) == ("f/4", "f/2")
    assert c.fields["s"].quarter / c.fields["s"].half == pytest.approx(1.5, rel=0.1)


# ---- the noise level is the mean noise power (issue 17, item 3) --------------------------

def test_noise_level_is_the_mean_of_the_noise_bins_not_their_median():
    rng = np.random.default_rng(5)
    noise_bins = np.ones(60, bool)
    noise_bins[25:36] = False
    power = rng.exponential(2.0, (400, 60))           # one complex value per bin: mean 2
    assert np.median(power[:, noise_bins]) == pytest.approx(2.0 * np.log(2), rel=0.03)
    assert robust_mean(power, noise_bins) == pytest.approx(2.0, rel=0.03)
    line = power.copy()
    line[7, 10:13] = [500.0, 2000.0, 500.0]           # a strong line among the noise bins
    assert robust_mean(line, noise_bins) == pytest.approx(robust_mean(power, noise_bins),
                                                          rel=0.01)


def test_noise_level_follows_a_level_that_falls_steeply_with_n():
    # the real fields' noise falls 5–20 times from n = 1 to 4: a level halving per n, of
    # which a mean over n − 2 … n + 2 would be 1.55 times too high inside the range and
    # the median over them (the old level) 0.25 at n = 1. Each row's own level is unbiased
    # (mean over 30 draws of noise bins of 4 degrees of freedom, one of 18 % scatter each)
    rng = np.random.default_rng(6)
    periods, bins = 108, 40
    _, _, noise_bins = _band_masks(periods)
    truth = 1e3 * 0.5 ** np.arange(1, bins // 2 + 1)
    truth[-1] *= 0.5                                  # n = bins/2: one coefficient, not ±n
    ratio = np.mean([_noise_level(truth[:, None] * rng.gamma(
        2.0, 0.5, (bins // 2, periods // 2 + 1)), noise_bins, bins) / truth
        for _ in range(30)], axis=0)
    np.testing.assert_allclose(ratio, 1.0, rtol=0.08)
    assert np.mean(truth[:5]) / truth[2] == pytest.approx(1.55, rel=0.01)


@pytest.mark.parametrize("periods", [28, 108])
def test_pure_noise_leaves_an_amplitude_near_zero(periods):
    """Noise alone (rms 0.3 cm, fresh each period, frozen within it): subtracting the
    noise's expected in-band mean square E leaves its fluctuation. Over the band's
    dof = (n_x − 1) Σ_band w_j degrees of freedom (the noise level's own, from the noise
    bins, added) the band's mean square scatters by σ = E √(2/dof_band + 2/dof_noise); the
    amplitude √(c · max(δ, 0)) of a fluctuation δ (c = 2 × (peak/rms)²: 2 for f/2 and
    static, 4 for f/4) has the mean 0.41 √(c σ) and lies below √(3 c σ) at 3 σ. The median
    as the noise level left 0.07 cm (f/2) and 0.12–0.135 cm (f/4): far above both."""
    t = np.arange(periods * P) / P
    eps, bands, noise_bins = _band_masks(periods)
    w = fold_weights(periods)
    var = 0.3**2 * (1 - 1 / NX)                       # the x-mean removed
    for band, c in (("f/2", 2.0), ("f/4", 4.0), ("static", 2.0)):
        e = w[bands[band]].sum() * var / periods
        sigma = e * np.sqrt(2 / ((NX - 1) * w[bands[band]].sum())
                            + 2 / ((NX - 1) * w[noise_bins].sum()))
        amps = []
        for seed in range(8):
            rng = np.random.default_rng(100 + seed)
            s = 0.3 * np.repeat(rng.standard_normal((periods, NX)), P, axis=0)
            amps.append(pattern_amplitude(s, t, band).amplitude)
        assert np.mean(amps) < np.sqrt(c * sigma), (band, amps)     # 2.4 × the mean
        assert max(amps) < np.sqrt(3 * c * sigma), (band, amps)


def _kinked(temporal, periods=56, seed=0, amp=0.4, hold=4, modes=7, in_h=True):
    """{s, Vx, m, h}: a surface pattern with the time dependence ``temporal(cycle)`` whose
    wavenumber steps through 1 … ``modes`` every ``hold`` periods at a random phase (a
    pattern that keeps no mode, e.g. one broken by kinks), on noise frozen per period; h
    carries half of it (``in_h``) on its own noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(periods * P) / P
    x = (np.arange(NX) + 0.5) * W / NX
    cycle = np.floor(t).astype(int)
    block = cycle // hold
    n = 1 + np.arange(periods // hold + 1) % modes
    phase = rng.uniform(0.0, 2 * np.pi, n.size)
    shape = np.cos(2 * np.pi * n[block][:, None] * x[None, :] / W + phase[block][:, None])
    pattern = amp * temporal(cycle)[:, None] * shape
    s = pattern + 0.3 * np.repeat(rng.standard_normal((periods, NX)), P, axis=0)
    h = 0.5 * pattern * in_h + 0.15 * np.repeat(rng.standard_normal((periods, NX)), P, axis=0)
    return {"s": s, "Vx": rng.standard_normal(s.shape), "h": h,
            "m": 50 + 5 * np.repeat(rng.standard_normal((periods, NX)), P, axis=0)}, t


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("band, temporal, hold, modes, amp",
                         [("f/2", _f2, 4, 7, 0.4), ("f/4", _f4, 6, 9, 0.5)])
def test_band_pattern_without_a_locked_line_is_incoherent_not_none(band, temporal, hold,
                                                                   modes, amp, seed):
    """Issue 17 item 2: a pattern above its noise floor whose power is spread over seven
    or nine wavenumbers, each kept for two or one and a half cycles of its band (no line
    reaches the threshold), was "none"; it is "other"/"incoherent" in its band."""
    c = classify(*_kinked(temporal, seed=seed, amp=amp, hold=hold, modes=modes), W, 0.15)
    assert max(o.line for o in c.fields.values()) < c.threshold
    assert (c.state, c.detail, c.band) == ("other", "incoherent", band)
    assert c.deciding_field in ("s", "h")
    floor = c.floor_half if band == "f/2" else c.floor_quarter
    assert c.amplitude.amplitude > max(floor.level, 4 * floor.mean)
    # the same surface pattern with no second field to confirm it (as a burst of thrown
    # grains moves the surface quantile alone) is no pattern
    alone = classify(*_kinked(temporal, seed=seed, amp=amp, hold=hold, modes=modes,
                              in_h=False), W, 0.15)
    assert alone.state == "none"
    assert shown_state(pd.DataFrame({"wave_state": [c.state], "wave_detail": [c.detail]})
                       ).iloc[0] == "incoherent"


@pytest.mark.parametrize("seed", range(3))
def test_noise_strong_in_part_of_the_period_reads_an_amplitude_at_its_floor(seed):
    """Surface noise of 1.2 cm rms in a fifth of the period (the loose surface of a pile in
    a long flight) and 0.1 cm elsewhere, fresh at every snapshot: the amplitude estimator
    reads several millimetres of no pattern (its pick of the noisiest phase), the
    period-permuted floor reads the same, and the run stays "none" (default Γ = 6.5: s
    0.88 and 1.02 cm in the f/2 and f/4 bands, floor levels 1.06 and 1.62 cm)."""
    rng = np.random.default_rng(200 + seed)
    periods = 56
    t = np.arange(periods * P) / P
    phase = np.mod(t, 1.0)
    sigma = 0.1 + 1.1 * (np.abs(phase - 0.6) < 0.1)
    s = sigma[:, None] * rng.standard_normal((t.size, NX))
    fields = {"s": s, "Vx": rng.standard_normal(s.shape), "m": 50 + rng.standard_normal(s.shape)}
    c = classify(fields, t, W, 0.15)
    assert c.state == "none"
    for amp, floor in ((c.amplitude_half, c.floor_half), (c.amplitude_quarter, c.floor_quarter)):
        assert amp.amplitude <= floor.level
        assert 0.05 < floor.mean < 3 * max(amp.amplitude, 0.05)
    again = classify(fields, t, W, 0.15)
    assert (again.floor_half, again.floor_quarter) == (c.floor_half, c.floor_quarter)


def test_a_locked_wave_stands_above_a_floor_that_does_not_grow_with_it():
    """The floor is measured on the out-of-band content: a locked f/2 wave four times
    stronger leaves both bands' floors as they were (a permutation of the whole run would
    spread the wave's own power into them: 0.1 of its amplitude in the f/2 band and 1.8 in
    the f/4 band at amp = 0.6)."""
    weak, strong = (classify(*_fields(_f2, 28, amp=a), W, 0.05) for a in (0.15, 0.6))
    for c in (weak, strong):
        assert c.state == "f/2" and c.amplitude.amplitude > 3 * c.floor_half.level
    for band in ("floor_half", "floor_quarter"):
        a, b = getattr(weak, band), getattr(strong, band)
        assert b.mean == pytest.approx(a.mean, rel=0.3), band
    assert strong.floor_quarter.level < 0.2


def test_strobe_cube_needs_uniform_snapshots_and_enough_periods():
    t = np.arange(40 * P) / P
    cube, per = strobe_cube(np.zeros((t.size, NX)), t)
    assert per == P and cube.shape == (40, P, NX)
    with pytest.raises(ValueError):
        strobe_cube(np.zeros((t.size, NX)), t ** 1.01)
    with pytest.raises(ValueError):
        strobe_cube(np.zeros((20 * P, NX)), t[: 20 * P])
    with pytest.raises(ValueError):
        classify({"s": np.zeros((t.size, 4))}, t, W, 0.05)


# ---- onset --------------------------------------------------------------------------

def _curve(gamma_c, seed, background=0.002, slope=0.03):
    rng = np.random.default_rng(seed)
    gamma = np.repeat(np.arange(2.0, 7.01, 0.5), 2)
    true = np.sqrt(background + slope * np.clip(gamma - gamma_c, 0, None))
    spread = 0.02 + 0.05 * true
    return gamma, np.abs(true + spread * rng.standard_normal(gamma.size)), spread


@pytest.mark.parametrize("gamma_c", [3.3, 4.6])
def test_onset_recovered_within_its_uncertainty(gamma_c):
    z, dev = [], []
    for seed in range(16):
        fit = fit_onset(*_curve(gamma_c, seed), replicates=100, seed=seed)
        assert 0.0 < fit.gamma_c_err < 0.6 and fit.bracketed
        assert fit.slope == pytest.approx(0.03, rel=0.5)
        z.append(abs(fit.gamma_c - gamma_c) / fit.gamma_c_err)
        dev.append(fit.gamma_c - gamma_c)
    # unbiased, and the stated error fair: most fits within 2 errors (60 seeds measured
    # 88 % and 93 % within 2, 73 % and 48 % within 1, at Γ_c = 3.3 and 4.6)
    assert abs(np.mean(dev)) < 0.1 and np.sqrt(np.mean(np.square(dev))) < 0.3
    assert np.mean(np.array(z) <= 2.0) >= 0.75 and np.max(z) < 4.0


def test_onset_without_spreads_uses_residual_bootstrap():
    gamma, amp, _ = _curve(4.0, 3)
    fit = fit_onset(gamma, amp, replicates=100)
    assert abs(fit.gamma_c - 4.0) < 3 * fit.gamma_c_err


def test_onset_below_the_sampled_range_is_not_bracketed():
    gamma, amp, spread = _curve(1.0, 5)
    assert not fit_onset(gamma, amp, spread, replicates=50).bracketed


def test_f4_onset_ignores_the_f2_runs_whose_pattern_leaks_into_the_f4_band():
    """An f/2 region (Γ 2–4) whose quarter-band amplitude grows with the f/2 pattern, then
    f/4 from Γ_c = 4.6: the f/4 onset is fitted on the f/4 runs and those below them."""
    gamma, quarter, spread = _curve(4.6, 2)
    state = np.where(gamma < 2.25, "none", np.where(gamma < 4.6, "f/2", "f/4"))
    leak = np.where(state == "f/2", 0.3 * (gamma - 2.0), 0.0)  # grows from the f/2 onset
    table = pd.DataFrame({
        "system": "s", "branch": "independent", "f": 10.0, "Gamma": gamma,
        "wave_state": state, "wave_secondary": "",
        "wave_amplitude_quarter": np.hypot(quarter, leak),
        "wave_amplitude_quarter_spread": spread,
        "wave_amplitude_half": 0.1, "wave_amplitude_half_spread": 0.02})
    fit = onsets(table).set_index("band").loc["f/4"]
    assert abs(fit["gamma_c"] - 4.6) < max(3 * fit["gamma_c_err"], 0.3), fit.to_dict()
    # the grid's bracket of the state boundary: f/4 from Γ = 5, not at 4.5
    assert (fit["state_from"], fit["state_below"], fit["state_gamma"]) == (5.0, 4.5, 4.75)
    # were the f/2 runs counted, the leak would pull the onset down into their region
    table["wave_state"] = np.where(state == "none", "none", "f/4")
    assert onsets(table).set_index("band").loc["f/4", "fit_gamma_c"] < 4.0
    table["wave_state"] = "none"
    assert "no run in the f/4 state" in onsets(table).set_index("band").loc["f/4", "reason"]
    # f/4 only at the top, the band's amplitude growing from far below: no onset claimed
    table["wave_state"] = np.where(gamma >= 6.5, "f/4", "none")
    table["wave_amplitude_quarter"] = 0.05 + 0.1 * (gamma - 2.0)
    late = onsets(table).set_index("band").loc["f/4"]
    assert "not this state's onset" in late["reason"] and not late["bracketed"]


def test_onset_needs_points_at_three_gammas():
    with pytest.raises(ValueError):
        fit_onset(np.array([2.0, 2.0, 3.0, 3.0]), np.ones(4), np.ones(4))


def test_pattern_that_reverses_within_each_period_is_found():
    # V_x flows one way just after the landing and back later in the period, the flow
    # pattern repeating every 4 periods: its mean over each period is zero
    fields, t = _fields(lambda c: 0 * c, 28)
    phase = np.mod(t, 1.0)
    x = (np.arange(NX) + 0.5) * W / NX
    g = np.cos(np.pi * np.floor(t) / 2 + 0.4) * np.sin(2 * np.pi * phase)
    fields["Vx"] = fields["Vx"] + 2.0 * g[:, None] * np.cos(2 * np.pi * 3 * x / W)[None, :]
    c = classify(fields, t, W, 0.0)
    assert (c.state, c.deciding_field) == ("f/4", "Vx")


def test_slowly_growing_frozen_pattern_does_not_leak_into_the_wave_bands():
    # a 3 cm frozen heap growing linearly over the run: its power sits at ε ≈ 0 and must
    # not spill into the f/4 and f/2 bands
    fields, t = _fields(lambda c: 0 * c, 28)
    x = (np.arange(NX) + 0.5) * W / NX
    fields["s"] = fields["s"] + 3.0 * (t / t[-1])[:, None] * np.cos(2 * np.pi * x / W)[None, :]
    c = classify(fields, t, W, 0.05)
    assert (c.state, c.detail) == ("other", "static")
    assert c.fields["s"].quarter < 5.0 and c.fields["s"].half < 5.0


def test_f2_and_f4_together_name_the_weaker_as_secondary():
    fields, t = _fields(_f2, 108)
    x = (np.arange(NX) + 0.5) * W / NX
    g = np.cos(np.pi * np.floor(t) / 2 + 0.4)
    fields["Vx"] = fields["Vx"] + 1.0 * g[:, None] * np.cos(2 * np.pi * x / W)[None, :]
    c = classify(fields, t, W, 0.05)
    assert (c.state, c.secondary) == ("f/2", "f/4")
    assert classify(*_fields(_f2, 108), W, 0.05).secondary == ""


def test_phase_diagram_draws_a_frozen_surface_apart_from_other_and_marks_undetermined():
    """The figure's state: "other"/"static" is a static pattern (no wave), "other"/
    "unlocked" stays other; undetermined points get a visible marker."""
    rows = pd.DataFrame({
        "system": "wide", "branch": "independent", "f": 10.0, "Gamma": [1.5, 2.0, 3.0, 4.0],
        "wave_state": ["other", "other", "f/2", "undetermined"],
        "wave_detail": ["static", "unlocked", "", ""],
        "wave_amplitude": [0.1, 0.3, 1.0, np.nan], "tau_over_T": 0.2,
        "tau_lower_bound_over_T": np.nan})
    assert list(shown_state(rows)) == ["static", "other", "f/2", "undetermined"]
    fig = fig_phase(Path("."), {"system": "wide"}, rows)
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert {"static pattern (no wave)", "other (unlocked line)", "f/2",
            "undetermined"} <= set(labels)
    drawn = [c for c in fig.axes[0].collections if c.get_label() == "undetermined"]
    assert drawn and drawn[0].get_facecolor().size  # a line marker drawn in its colour
    plt.close(fig)


def test_dispersion_keeps_wave_runs_and_flags_the_box_modes():
    table = pd.DataFrame({
        "system": "w", "branch": "independent", "seed": 1, "f": [10.0, 10.0, 20.0],
        "Gamma": [3.0, 6.0, 3.0], "wave_state": ["f/2", "f/2", "other"],
        "layer_depth": 1.0, "wave_wavelength": [8.0, 32.0, 4.0],
        "wave_wavelength_min": [7.1, 21.3, 3.8], "wave_wavelength_max": [9.1, 64.0, 4.3],
        "wave_n": [4, 1, 8]})
    d = dispersion(table, 981.0)
    assert list(d["Gamma"]) == [3.0, 6.0]  # "other" has no dispersion
    assert list(d["resolved"]) == [True, False]
    assert d["f_H"].iloc[0] == pytest.approx(10.0 * np.sqrt(1.0 / 981.0))


def test_onset_table_edge_cases_undetermined_runs_and_missing_amplitudes():
    base = {"system": "s", "branch": "independent", "f": 10.0, "wave_secondary": np.nan,
            "wave_amplitude_half_spread": 0.01, "wave_amplitude_quarter_spread": 0.01}
    # an undetermined Γ places no boundary: f/4 lies between 2 and 4
    t = pd.DataFrame({**base, "Gamma": [2.0, 3.0, 4.0],
                      "wave_state": ["none", "undetermined", "f/4"],
                      "wave_amplitude_half": 0.02, "wave_amplitude_quarter": [0.02, 0.1, 0.5]})
    assert state_bracket(t, "f/4") == (4.0, 2.0, 3.0)
    # every run f/2: the f/4 row says so, not "undetermined"
    t = pd.DataFrame({**base, "Gamma": [2.0, 3.0, 4.0, 5.0], "wave_state": "f/2",
                      "wave_amplitude_half": [0.1, 0.5, 0.8, 1.0],
                      "wave_amplitude_quarter": 0.3})
    assert onsets(t).set_index("band").loc["f/4", "reason"] == "no run in the f/4 state"
    # the runs in the state have no amplitude in its band: a reason, no crash
    t["wave_state"] = ["none", "none", "f/4", "f/4"]
    t["wave_amplitude_quarter"] = [0.02, 0.03, np.nan, np.nan]
    assert onsets(t).set_index("band").loc["f/4", "reason"] == \
        "no f/4 amplitude among the runs in the f/4 state"
