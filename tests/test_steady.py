"""The transient detector (MSER, walked back over cuts made for the noise) on planted
series with a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.steady import Indicator, detect, mser, per_period_mean

PERIOD = 0.1


def _indicator(values: np.ndarray, name: str = "x") -> Indicator:
    return Indicator(name, np.arange(len(values)) * PERIOD, np.asarray(values, float))


def _ramp_into_noise(n: int, ramp: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, 0.1, n)
    x[:ramp] += np.linspace(3.0, 0.0, ramp, endpoint=False)  # 30 noise sigmas above
    return x


@pytest.mark.parametrize("seed", range(5))
def test_ramp_into_stationary_signal_is_cut_at_the_end_of_the_ramp(seed):
    cut = mser(_ramp_into_noise(120, 30, seed))
    # the last ramp samples are within the noise: MSER cuts where the ramp meets it
    assert cut.d is not None and 24 <= cut.d <= 36


@pytest.mark.parametrize("seed", range(5))
def test_stationary_signal_has_no_transient_to_speak_of(seed):
    cut = mser(np.random.default_rng(seed).normal(1.0, 0.1, 120))
    assert cut.d is not None and cut.d < 12  # a few samples of noise at most


def test_signal_that_never_settles_is_refused():
    rng = np.random.default_rng(0)
    drift = np.linspace(0.0, 3.0, 120) + rng.normal(0, 0.1, 120)
    assert mser(drift).d is None
    s = detect([_indicator(drift, "drifting")], 12.0, PERIOD, "auto", 10)
    assert not s.ok and "never settles" in s.reason and "drifting" in s.reason
    assert np.isnan(s.transient) and s.steady_periods == 0


@pytest.mark.parametrize("seed", range(5))
def test_narrowing_noise_about_a_fixed_mean_settles(seed):
    """A jitter that halves half-way through the run (the Γ = 3 seed-2 collision phase)
    drives MSER to its edge although the mean never moves: not a transient."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(0.0, 0.09, 10), rng.normal(0.0, 0.025, 50),
                        rng.normal(0.0, 0.006, 60)])
    cut = mser(x)
    assert cut.d is not None and cut.d <= 15


# An exponential transient of known length (30 noise sigmas, e-folding over 3 samples,
# switched off at 15), then stationary noise of sd 0.1 whose amplitude drops from sample
# ``narrow_at`` on: the Γ = 3 seed-2 and Γ = 4 seed-3 runs, whose noise narrowed after
# ~60 periods, moved their transient from 14 T to 57 T and from 6.35 T to 50 T when
# analysed over 120 instead of 60 periods (issue 17, item 6).
AMPLITUDE, TAU, SIGMA, SWITCH_OFF = 3.0, 3.0, 0.1, 15
#: Where the planted transient falls to half the noise sd (12.3 samples).
PLANTED_END = TAU * np.log(2 * AMPLITUDE / SIGMA)


def _transient_then_narrowing(seed: int, n: int = 120, narrow_at: int = 60,
                              ratio: float = 0.5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    x = rng.normal(0.0, 1.0, n) * np.where(k < narrow_at, SIGMA, SIGMA * ratio)
    x[:SWITCH_OFF] += AMPLITUDE * np.exp(-k[:SWITCH_OFF] / TAU)
    return x


def _transient_at(x: np.ndarray, periods: int) -> float:
    """The run's transient (periods) analysed over its first ``periods`` samples."""
    s = detect([_indicator(x[:periods])], periods * PERIOD, PERIOD, "auto", 10)
    assert s.ok, s.reason
    return s.transient / PERIOD


@pytest.mark.parametrize("ratio", [0.5, 0.25])
@pytest.mark.parametrize("seed", range(5))
def test_transient_does_not_grow_with_the_run_when_the_noise_narrows(seed, ratio):
    """The same run analysed over 60 and over 120 periods, its noise narrowing at 60: the
    transient is a property of the start (before: 14 → 57 T on the real Γ = 3 run)."""
    x = _transient_then_narrowing(seed, ratio=ratio)
    at_60, at_120 = _transient_at(x, 60), _transient_at(x, 120)
    assert abs(at_120 - at_60) <= 3
    assert abs(at_60 - PLANTED_END) <= 5 and abs(at_120 - PLANTED_END) <= 5


@pytest.mark.parametrize("narrow_at, ratio, share", [(60, 0.5, 0.85), (60, 0.25, 0.9),
                                                     (30, 0.25, 0.75)])
def test_transients_at_60_and_120_periods_agree_in_most_runs(narrow_at, ratio, share):
    """Over 100 planted runs (noise halving or quartering at 60, or quartering at 30, so
    within the 60-period analysis too) the two cuts agree within 3 periods in ``share``
    of them or more (measured 92 %, 99 %, 85 %; the bare MSER of before: 17 %, 14 %,
    28 %, and ~92 % where the noise does not narrow), none is refused and the 120-period
    cuts are not later by more than a period in the median."""
    cuts = np.array([[mser(_transient_then_narrowing(seed, narrow_at=narrow_at,
                                                     ratio=ratio)[:n]).d
                      for n in (60, 120)] for seed in range(100)], dtype=float)
    assert not np.isnan(cuts).any()
    assert np.mean(np.abs(cuts[:, 0] - cuts[:, 1]) <= 3) >= share
    assert np.median(cuts[:, 1]) - np.median(cuts[:, 0]) <= 1


@pytest.mark.parametrize("seed", range(5))
def test_a_stretch_off_the_steady_mean_is_not_walked_back(seed):
    """A shelf 3 noise sigmas above the steady mean after a ramp, the noise halving later:
    the walk back over a cut made for the noise stops at the shelf's end."""
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, 0.1, 120)
    x[:10] += np.linspace(3.0, 0.0, 10, endpoint=False)
    x[10:25] += 0.3
    x[60:] *= 0.5
    for n in (60, 120):
        assert 24 <= mser(x[:n]).d <= 28


@pytest.mark.parametrize("narrowing", [False, True])
@pytest.mark.parametrize("seed", range(5))
def test_a_mean_that_keeps_approaching_is_refused(seed, narrowing):
    """An exponential approach too slow to settle within the run (time constant 60 of 120
    samples, 30 noise sigmas), with or without its noise halving at 60: never settles —
    walking back over the narrowing does not rescue a tail that still drifts."""
    rng = np.random.default_rng(seed)
    k = np.arange(120)
    noise = rng.normal(0.0, 1.0, 120) * np.where((k >= 60) & narrowing, 0.05, 0.1)
    x = 3.0 * (1.0 - np.exp(-k / 60.0)) + noise
    assert mser(x).d is None
    s = detect([_indicator(x, "approach")], 12.0, PERIOD, "auto", 10)
    assert not s.ok and "never settles" in s.reason and "approach" in s.reason


def test_transient_is_the_latest_indicator():
    early = _ramp_into_noise(120, 10, 1)
    late = _ramp_into_noise(120, 40, 2)
    s = detect([_indicator(early, "early"), _indicator(late, "late")], 12.0, PERIOD, "auto", 10)
    assert s.ok
    assert s.per_indicator["early"] == pytest.approx(1.0, abs=0.35)
    assert s.per_indicator["late"] == pytest.approx(4.0, abs=0.35)
    assert s.transient == s.per_indicator["late"]
    assert s.steady_periods == pytest.approx(120 - s.transient / PERIOD)


def test_too_short_runs_give_no_steady_window():
    x = _ramp_into_noise(15, 5, 3)  # 15 periods, below 2 × 10
    s = detect([_indicator(x)], 1.5, PERIOD, "auto", 10)
    assert not s.ok and s.reason.startswith("too short") and np.isnan(s.transient)
    # a configured transient leaving 5 of 10 required periods: too short as well
    s = detect([], 1.2, PERIOD, 7, 10)
    assert not s.ok and "too short" in s.reason
    # a configured transient leaving enough: used as given, no detection
    s = detect([_indicator(x)], 12.0, PERIOD, 2, 10)
    assert s.ok and s.method == "config" and s.transient == pytest.approx(0.2)


def test_per_period_mean_drops_the_incomplete_period():
    t = np.arange(0, 0.35, 0.01)
    ind = per_period_mean("u", t, np.floor(t / PERIOD + 1e-9), PERIOD)
    np.testing.assert_allclose(ind.values, [0, 1, 2])
    np.testing.assert_allclose(ind.t, [0, 0.1, 0.2])


def test_config_rejects_runs_too_short_for_a_steady_part():
    from granwave.config import ConfigError, load_config
    from tests.conftest import tiny_config

    with pytest.raises(ConfigError, match=r"'vibrate.periods' = 15 .* at least 20"):
        load_config(tiny_config(vibrate={"periods": 15}, analysis={}))
    with pytest.raises(ConfigError, match=r"'vibrate.periods' = 12 leaves 4 .* at least 13"):
        load_config(tiny_config(vibrate={"periods": 12},
                                analysis={"transient": 8, "min_steady_periods": 5}))
    assert load_config(tiny_config(vibrate={"periods": 20}, analysis={}))["analysis"][
        "transient"] == "auto"
    load_config(tiny_config(vibrate={"periods": 13},
                            analysis={"transient": 8, "min_steady_periods": 5}))
    with pytest.raises(ConfigError):
        load_config(tiny_config(analysis={"transient": "later"}))


def test_an_empty_indicator_is_not_judged():
    x = _ramp_into_noise(120, 30, 0)
    s = detect([_indicator(x, "u"), _indicator(np.array([]), "landings")], 12.0, PERIOD,
               "auto", 10)
    assert s.ok and np.isnan(s.per_indicator["landings"])
    assert s.transient == s.per_indicator["u"]
