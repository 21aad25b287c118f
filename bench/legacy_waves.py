"""The stroboscopic wave classifier that :func:`analysis.waves.classify` superseded: the
profile h(x, t_k) one snapshot per period. Kept for bench/waves_validation.py, which
shows where the two disagree (bench/results/waves_validation.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.waves import MIN_BINS

#: :func:`wave_order` (the stroboscopic classifier): band power over noise for a wave.
SIGNIFICANCE = 5.0
#: Fewer stroboscopic samples than this cannot tell f/4 from noise.
MIN_SAMPLES = 8


@dataclass(frozen=True)
class WaveOrder:
    """Band powers of h(x, t_k) over the noise level, and the state they imply."""

    order_half: float     # f/2 band power / noise power per bin
    order_quarter: float  # f/4 band power / noise power per bin
    order_static: float   # zero-frequency power / noise (a pattern frozen in the strobe)
    share_half: float     # f/2 band's share of the total fluctuation power
    share_quarter: float  # f/4 band's share
    amplitude: float      # rms of the pattern (cm)
    samples: int
    state: str            # "none", "f/2", "f/4" or "other"


def wave_order(profiles: np.ndarray, min_amplitude: float) -> WaveOrder:
    """Classify the stroboscopic profiles ``profiles[k, x]`` (cm), one row per period.

    Power of h(x, t_k) at ν = 1/2 and 1/4 cycles per period over the median power of the
    other bins (K cut to a multiple of 4); measured over 1000 noise trials of K = 28 its
    99.9th percentile is 3.6 with 8 bins and 1.8 with 40, below :data:`SIGNIFICANCE`.
    Superseded by :func:`analysis.waves.classify`.

    The state is "f/2" or "f/4" for the stronger of the two bands if its order parameter
    reaches :data:`SIGNIFICANCE`, "other" if only the static pattern does, and "none"
    otherwise or when the rms pattern is below ``min_amplitude`` (cm).
    """
    k = (len(profiles) // 4) * 4
    if k < MIN_SAMPLES:
        raise ValueError(f"{len(profiles)} stroboscopic samples; need at least {MIN_SAMPLES}")
    if profiles.shape[1] < MIN_BINS:
        raise ValueError(f"{profiles.shape[1]} x bins; need at least {MIN_BINS}")
    h = profiles[-k:] - profiles[-k:].mean(axis=1, keepdims=True)
    full = (np.abs(np.fft.fft(h, axis=0)) ** 2).sum(axis=1)
    # one-sided spectrum: bin j carries ν = j/K and its mirror K − j; each bin's power is
    # the mean of the two, so that noise gives every bin the same expected power
    power = np.array([0.5 * (full[j] + full[k - j]) if 0 < j < k - j else full[j]
                      for j in range(k // 2 + 1)])
    weight = np.array([2.0 if 0 < j < k - j else 1.0 for j in range(k // 2 + 1)])
    nu = np.arange(k // 2 + 1) / k
    total = float((power * weight).sum())
    amplitude = float(np.sqrt(np.mean(h**2)))
    if total <= 0:
        return WaveOrder(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k, "none")
    width = 1.0 / k + 1e-12
    half = np.abs(nu - 0.5) <= width
    quarter = np.abs(nu - 0.25) <= width
    rest = ~half & ~quarter & (nu > 0)
    noise = float(np.median(power[rest]))
    if noise <= 0:
        noise = float(np.finfo(float).tiny)
    o_half = float(power[half].max() / noise)
    o_quarter = float(power[quarter].max() / noise)
    o_static = float(power[0] / noise)
    if amplitude < min_amplitude:
        state = "none"
    elif max(o_half, o_quarter) >= SIGNIFICANCE:
        state = "f/2" if o_half >= o_quarter else "f/4"
    elif o_static >= SIGNIFICANCE:
        state = "other"
    else:
        state = "none"
    share = power * weight / total
    return WaveOrder(o_half, o_quarter, o_static, float(share[half].sum()),
                     float(share[quarter].sum()), amplitude, k, state)
