"""The transient detector (MSER) on planted series with a known answer."""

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
