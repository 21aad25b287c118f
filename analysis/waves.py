"""Wave order parameter from the stroboscopic surface profile h(x, t_k), one per period."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A wave state needs at least this share of the profile's fluctuation power at its
#: frequency: a majority, so that at most one state can qualify. Pure noise spreads its
#: power evenly over the K ≥ 8 sampled frequencies (share ≈ 1/K ≲ 0.13 each).
WAVE_SHARE_THRESHOLD = 0.5
#: Fewer stroboscopic samples than this cannot tell f/4 from noise.
MIN_SAMPLES = 8


@dataclass(frozen=True)
class WaveOrder:
    """Spectral shares of h(x, t_k) − <h>_x and the state they imply."""

    share_half: float     # power at f/2 (pattern flips every period)
    share_quarter: float  # power at f/4 (pattern repeats every 4 periods)
    share_static: float   # power at zero frequency (a pattern frozen in the strobe)
    amplitude: float      # rms of the profile's fluctuation (cm)
    samples: int
    state: str            # "none", "f/2", "f/4" or "other"


def wave_order(profiles: np.ndarray, min_amplitude: float) -> WaveOrder:
    """Classify the stroboscopic profiles ``profiles[k, x]`` (cm), one row per period.

    Each row's mean over x (the pile's bounce) is removed. The temporal power spectrum of
    the remaining pattern over the K rows (K cut to a multiple of 4, so that f/2 and f/4
    are exact bins) is summed over x; the share at each frequency of interest is its part
    of the total. The state is "f/2" or "f/4" if that share exceeds
    :data:`WAVE_SHARE_THRESHOLD`, "other" if another single frequency (the static pattern
    included) does, and "none" otherwise or when the rms pattern is below
    ``min_amplitude`` (cm).
    """
    k = (len(profiles) // 4) * 4
    if k < MIN_SAMPLES:
        raise ValueError(f"{len(profiles)} stroboscopic samples; need at least {MIN_SAMPLES}")
    h = profiles[-k:] - profiles[-k:].mean(axis=1, keepdims=True)
    power = (np.abs(np.fft.fft(h, axis=0)) ** 2).sum(axis=1)
    total = power.sum()
    amplitude = float(np.sqrt(np.mean(h**2)))
    if total <= 0:
        return WaveOrder(0.0, 0.0, 0.0, 0.0, k, "none")
    half = power[k // 2] / total
    quarter = (power[k // 4] + power[3 * k // 4]) / total
    static = power[0] / total
    # pair each frequency with its mirror to get one share per physical frequency
    shares = np.array([power[j] + (power[k - j] if 0 < j < k - j else 0.0)
                       for j in range(k // 2 + 1)]) / total
    if amplitude < min_amplitude:
        state = "none"
    elif half > WAVE_SHARE_THRESHOLD:
        state = "f/2"
    elif quarter > WAVE_SHARE_THRESHOLD:
        state = "f/4"
    elif shares.max() > WAVE_SHARE_THRESHOLD:
        state = "other"
    else:
        state = "none"
    return WaveOrder(float(half), float(quarter), float(static), amplitude, k, state)
