"""τ's conditioning, its block error and the fitted decay time τ_decay beside it, on planted
U segments (issue 17, item 5; docs/model.md, U_a)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from analysis.observables import TAU_ILL_CONDITIONED_FRACTION, Decay
from analysis.stats import block_jackknife, crossing_condition, decay_fit, decay_half_life

PERIOD = 0.1
DT = PERIOD / 1000   # a U sample every T/1000
LENGTH = 1500        # segments of 1.5 T, from a U peak to the next landing's start
HALF = 0.1           # the planted half-life (periods)


def _lags() -> np.ndarray:
    return np.arange(LENGTH) * DT


def _exponentials(n: int, rng: np.random.Generator, spread: float = 0.1,
                  noise: float = 0.005) -> list[np.ndarray]:
    """n segments exp(−ln 2 t / τ_i), τ_i = HALF T (1 + spread ξ), plus white noise."""
    out = []
    for _ in range(n):
        tau_i = HALF * PERIOD * (1 + spread * rng.standard_normal())
        seg = np.exp(-np.log(2) * _lags() / tau_i) + noise * rng.standard_normal(LENGTH)
        seg[0] = 1.0
        out.append(seg)
    return out


def _plateaus(n: int, rng: np.random.Generator, level: float = 0.497,
              spread: float = 0.03, noise: float = 0.005) -> list[np.ndarray]:
    """n segments falling fast (half-life HALF T) onto a plateau p_i near 1/2:
    U = p_i + (1 − p_i) exp(−ln 2 t / HALF T), the p_i scattered by ``spread`` about a
    mean of exactly ``level``, plus white noise."""
    p = spread * rng.standard_normal(n)
    p = p - p.mean() + level
    out = []
    for p_i in p:
        seg = p_i + (1 - p_i) * np.exp(-np.log(2) * _lags() / (HALF * PERIOD))
        seg = seg + noise * rng.standard_normal(LENGTH)
        seg[0] = 1.0
        out.append(seg)
    return out


def _decay(segments: list[np.ndarray]) -> dict:
    """Decay's scalars over the segments laid end to end (each one landing)."""
    u = np.concatenate([*segments, [1.0]])
    starts = np.cumsum([0] + [s.size for s in segments])
    ctx = SimpleNamespace(t=np.arange(u.size) * DT, period=PERIOD, u=u,
                          chosen=[SimpleNamespace(u_peak=int(a)) for a in starts[:-1]],
                          next_start=[int(b) for b in starts[1:]])
    return Decay().conclude(ctx).scalars


def test_crossing_error_of_a_line_is_sigma_over_slope():
    lags = np.arange(200) * 0.01
    curve = 0.9 - 0.4 * lags                   # crosses 1/2 at 1.0 with slope −0.4
    sem = np.full(lags.size, 0.02)
    slope, err, unresolved = crossing_condition(lags, curve, sem, 1.0, 0.1)
    assert slope == pytest.approx(-0.4)
    assert err == pytest.approx(0.02 / 0.4, rel=0.05)  # the band is ±σ/|slope| wide
    assert not unresolved
    # levelling off at 1/2 within σ up to the last lag: unresolved
    flat = np.maximum(curve, 0.49)
    assert crossing_condition(lags, flat, sem, 1.0, 0.1)[2]


def test_block_jackknife_of_a_mean_is_the_block_standard_error():
    rng = np.random.default_rng(1)
    rows = rng.standard_normal((50, 3))
    blocks = rows[:, 0].reshape(5, 10).mean(axis=1)
    err = block_jackknife(rows, lambda s: float(s[:, 0].mean()), 5)
    assert err == pytest.approx(blocks.std(ddof=1) / np.sqrt(5))
    assert np.isnan(block_jackknife(rows[:1], lambda s: float(s[:, 0].mean()), 5))


def test_clean_exponential_both_measures_agree_with_the_planted_rate():
    obs = _decay(_exponentials(40, np.random.default_rng(2)))
    for key in ("tau_over_T", "tau_decay_over_T"):
        assert obs[key] == pytest.approx(HALF, rel=0.03)
    assert obs["tau_over_T"] == pytest.approx(obs["tau_decay_over_T"], rel=0.03)
    assert not obs["tau_ill_conditioned"] and not obs["tau_crossing_unresolved"]
    # the slope of an exponential at its half-life: ln 2 / (2 τ)
    assert obs["tau_crossing_slope_per_T"] == pytest.approx(-np.log(2) / (2 * HALF), rel=0.1)
    assert obs["tau_crossing_err_over_T"] < TAU_ILL_CONDITIONED_FRACTION * obs["tau_over_T"]
    assert 0 < obs["tau_block_err_over_T"] < 0.03 * HALF
    assert 0 < obs["tau_decay_err_over_T"] < 0.03 * HALF
    # within 3 block errors of the plant
    assert abs(obs["tau_over_T"] - HALF) < 3 * obs["tau_block_err_over_T"] + 1e-3
    assert abs(obs["tau_decay_over_T"] - HALF) < 3 * obs["tau_decay_err_over_T"] + 1e-3


def test_noiseless_identical_segments_exact_and_well_conditioned():
    seg = np.exp(-np.log(2) * _lags() / (HALF * PERIOD))
    obs = _decay([seg] * 12)
    assert obs["tau_over_T"] == pytest.approx(HALF, rel=1e-4)
    assert obs["tau_decay_over_T"] == pytest.approx(HALF, rel=1e-3)
    assert obs["tau_block_err_over_T"] == pytest.approx(0, abs=1e-12)
    assert obs["tau_crossing_err_over_T"] == pytest.approx(0, abs=1e-12)
    assert not obs["tau_ill_conditioned"]


def test_plateau_at_one_half_is_flagged_with_a_large_error():
    obs = _decay(_plateaus(40, np.random.default_rng(3)))
    tau = obs["tau_over_T"]
    assert np.isfinite(tau) and not obs["tau_censored"]     # it does cross, barely
    assert obs["tau_ill_conditioned"]
    assert obs["tau_crossing_unresolved"]                  # never leaves its band below 1/2
    assert abs(obs["tau_crossing_slope_per_T"]) < 0.1      # flat where it crosses
    assert obs["tau_crossing_err_over_T"] > TAU_ILL_CONDITIONED_FRACTION * tau
    assert obs["tau_block_err_over_T"] > 0.1 * tau
    # the decay above the floor is the planted one, and well determined
    assert obs["tau_decay_over_T"] == pytest.approx(HALF, rel=0.05)
    assert obs["tau_decay_err_over_T"] < 0.05 * HALF
    # the same curve clearly above 1/2 is censored instead, never flagged
    high = _decay(_plateaus(40, np.random.default_rng(3), level=0.55))
    assert high["tau_censored"] and not high["tau_ill_conditioned"]
    assert np.isnan(high["tau_block_err_over_T"])
    assert high["tau_decay_over_T"] == pytest.approx(HALF, rel=0.05)


def test_block_errors_shrink_with_more_segments():
    # a 5-block jackknife error is itself uncertain (4 degrees of freedom): mean of 4 runs
    rng = np.random.default_rng(4)
    runs = {n: [_decay(_exponentials(n, rng)) for _ in range(4)] for n in (20, 80, 320)}
    for key in ("tau_block_err_over_T", "tau_decay_err_over_T"):
        e = [np.mean([obs[key] for obs in runs[n]]) for n in (20, 80, 320)]
        assert e[0] > e[1] > e[2] > 0
        assert 2 < e[0] / e[2] < 8        # √16 = 4 for independent landings


def test_helpers_on_the_segments_directly():
    segs = np.array(_exponentials(30, np.random.default_rng(5)))
    tau, span = decay_half_life(segs, DT)
    assert tau / PERIOD == pytest.approx(HALF, rel=0.03)
    assert span == pytest.approx(LENGTH * DT)
    assert decay_fit(segs, DT, 0.25, 3.0) / PERIOD == pytest.approx(HALF, rel=0.03)
    assert np.isnan(decay_fit(segs[:, :2], DT, 0.25, 3.0))  # too few lags to fit
