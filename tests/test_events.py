"""The analysis's own peak finder and running maximum against the scipy functions they
replace (scipy.signal.find_peaks, scipy.ndimage.maximum_filter1d)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import find_peaks as scipy_find_peaks

from analysis.events import find_peaks


def _plate_force(rng: np.random.Generator, periods: int = 30, per_period: int = 400
                 ) -> np.ndarray:
    """A p(t) like the series': a landing spike each period, noise, flat zero flights."""
    phase = np.arange(periods * per_period) / per_period % 1.0
    p = np.where(phase < 0.35, 3.0 + np.exp(-((phase - 0.05) / 0.02) ** 2) * 40.0, 0.0)
    return np.maximum(p + rng.normal(scale=1.5, size=p.size) * (phase < 0.35), 0.0)


@pytest.mark.parametrize("seed", range(6))
def test_find_peaks_is_scipys(seed):
    rng = np.random.default_rng(seed)
    series = [
        _plate_force(rng),
        np.round(rng.normal(size=5000), 1),           # plateaus and equal heights: ties
        rng.integers(0, 4, size=3000).astype(float),  # long plateaus, many ties
        np.repeat(rng.normal(size=400), rng.integers(1, 5, size=400)),  # runs at the ends
    ]
    for x in series:
        for height in (-np.inf, 0.5, float(np.median(x)), 20.0):
            for distance in (1, 2, 7, 200):
                want, _ = scipy_find_peaks(x, height=height, distance=distance)
                assert np.array_equal(find_peaks(x, height, distance), want), (height, distance)


def test_find_peaks_edges():
    assert find_peaks(np.array([]), 0.0, 1).size == 0
    assert find_peaks(np.array([1.0, 2.0]), 0.0, 1).size == 0  # a maximum at an end is none
    assert find_peaks(np.array([0.0, 2.0, 2.0, 2.0, 2.0, 0.0]), 0.0, 1).tolist() == [2]
    assert find_peaks(np.array([0.0, 2.0, 2.0, 3.0]), 0.0, 1).size == 0  # a shoulder


@pytest.mark.parametrize("width", [1, 2, 3, 17, 64])
@pytest.mark.parametrize("h", [0, 1, 4, 40])
def test_running_max_is_scipys_mirrored_maximum_filter(width, h):
    # analysis.waves.running_max replaces scipy.ndimage.maximum_filter1d(mode="mirror")
    # in the wave classifier: the same maxima, also where the window is wider than a row
    from scipy.ndimage import maximum_filter1d

    from analysis.waves import running_max

    a = np.round(np.random.default_rng(width * 100 + h).normal(size=(3, width)), 1)
    want = maximum_filter1d(a, size=2 * h + 1, axis=1, mode="mirror")
    assert np.array_equal(running_max(a, h), want)
