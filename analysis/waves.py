"""Wave state, amplitude and wavelength from the fields a wave lives in.

:func:`classify` reads every snapshot of the steady part of a run and several fields (the
surface s, V_x, m, h). The older stroboscopic classifier (the centre-of-mass profile h one
snapshot per period), which bench/waves_validation.py compares against, is in
bench/legacy_waves.py.

The phase-folded spectrum (:func:`folded_spectrum`)
---------------------------------------------------
A field F(x, t) sampled P times per period over K whole periods is cut into the P
stroboscopic sequences F(x, φ + kT), one per phase φ of the period. Each sequence, its
x-mean removed (the pile's bounce), is Fourier transformed over the K periods (Hann
window) and over x, and the powers are summed over the P phases: Q(n, ε), n the
wavenumber index (k = 2πn/W) and ε = j/K ∈ [0, 1/2] cycles per period, folded. Summing
|strobe spectrum|² over the phases is exactly the spectrum of the whole series folded
onto one cycle per period (the cross terms between the aliases m + ε cancel in the
sum over φ), so Q(ε = 1/2) holds the power at f/2, 3f/2, 5f/2 … (every 2T-periodic part
that is not T-periodic) and Q(1/4) the power at f/4, 3f/4, 5f/4 … whatever the phase of
the landings: no strobe phase is chosen. ε = 0 holds everything T-periodic (a static or
harmonic pattern).

Order parameters
----------------
Powers are compared band-wide, in a band of ±h = ⌊BAND·K⌋ bins (±:data:`BAND` cycles per
period, at least one bin) around each ε. The one-sided spectrum (ε ∈ [0, 1/2]) keeps an
interior line in one bin of its two, +ε and its mirror −ε, while a line at ε = 0 or 1/2
is its own mirror: counted one-sided, an f/4 pattern held half the power of an f/2 one of
the same mean square and scored half its order. A band therefore counts every bin with
its two-sided multiplicity w_j (2 inside, 1 at ε = 0 and 1/2; :func:`band_weights`), so
that it sums a line's whole power wherever it lies, and a band's order is

    order = 1 + (Σ_band w_j Q(n, j) − N_n Σ_band w_j) / ((2h + 1) N_n),

1 plus the band's excess power over the noise power of one band width (2h + 1 two-sided
bins). A pattern of a given mean square has the same order in every band (the f/2 and
f/4 bands, the static band at ε = 0, or an unlocked line between), and noise has order 1
on average everywhere. N_n, the noise level of wavenumber n, is the expected power of a
noise bin: the mean of row n's bins outside the f/2, f/4 and static bands, less any bin
above :data:`NOISE_CLIP` × a first level and its ε-neighbours (a line among them); not the
median, which for powers of few degrees of freedom lies below the mean (ln 2 of it for one
complex value), and not a pool over neighbouring n, which misstates the real fields'
level where it falls steeply with n. A drifting or phase-slipping pattern spreads over
the band, whose width lets a pattern keep its phase for about 1/(2·BAND) = 10 periods.
Per field:

- ``half``, ``quarter``, ``static``: the band's order centred on ε = 1/2, 1/4, 0, the
  largest over n;
- ``line``: the strongest band with ε ≥ 2·BAND (slower changes than one cycle per 10
  periods count as static) whose order is the largest within ±h of it (the static band's
  tail and noise red in time fall off monotonically, and a fluctuation on their slope is
  no line), over every n but n = bins/2 (a two-bin alternation);
  ``line_eps`` its frequency (the centroid of the noise-subtracted power in the window)
  and ``line_n`` its wavenumber index.

The largest order noise reaches over a run is not independent of the run: it falls as K
widens the bands and shortens a single row's noise estimate's scatter, and rises with the
number of wavenumbers searched (bins/2). The thresholds, :func:`wave_threshold` and
:func:`static_threshold`, are therefore calibrated per (K, bins) (:data:`THRESHOLDS`,
bench/waves_validation.py: 2000 trials per noise model at the shortest K of each h and
on 40 and 80 bins, P = 40): above 1.1 × the 0.999 quantile of the largest orders of noise
fresh each period and frozen within it (a pile in flight: the P phases then add no
independent samples) and of noise red over one period (AR(1)). The validation's md file
gives the false-positive rates of every noise model (also white noise, noise red over ten
periods, noise modulated by the bounce, noise on a strong static or T-periodic pattern).

State
-----
Each field is classified alone. If its line order reaches :func:`wave_threshold`, the
line's frequency decides: within :data:`LOCK` of 1/2 "f/2", of 1/4 "f/4", else "other"
with detail "unlocked" (a pattern locked to neither, e.g. one repeating every ~3 periods;
a pattern whose nodes slide by more than LOCK·λ per period is Doppler-shifted out of lock
too). Else "other"/"static" if the static order reaches :func:`static_threshold` (a
frozen or slowly wandering pattern); else "none". The run's state is that of the field
with the strongest f/2 or f/4 line (the deciding field); without one, "other" if a field
says so, else "none"; ``secondary`` names the other locked band where some field's order
there also reaches the threshold (f/2 and f/4 together). A run left "none" so far is
"other"/"incoherent" in the f/2 or f/4 band where that band's pattern stands out from its
noise floor (:func:`amplitude_floor`: above the floor's mean + FLOOR_SIGMAS standard
deviations) in at least two fields and the ``amplitude_field`` pattern there reaches
``min_amplitude`` (the band standing out in more fields, then further above its floor;
the other, if it stands out too, is ``secondary``; the deciding field is the one furthest
above its floor): power in the band spread over wavenumbers or over periods (phase kinks,
a pattern that comes and goes), neither noise nor a wave locked in one mode. An "other" run whose
``amplitude_field`` pattern (the surface, cm) is below ``min_amplitude`` is "none": a
frozen roughness of the grain scale is not a pattern. A locked f/2 or f/4 line needs no
such floor: noise does not reach the order threshold there, and at high f (plate
amplitude A < a grain) a V_x wave visible in its space-time image moves the surface by
less than half a radius (phase profile, f = 31.25 Hz, Γ = 2: 0.04 cm). The result lists
each field's orders and state, so that a second field's agreement can be checked.

Amplitude and wavelength
------------------------
The pattern of a band is the field band-passed in ε (no window). Its mean square over x
and over the periods, less the noise's expected in-band mean square at the same phase
(the band's Σ w_j times the mean power of a noise bin at that phase, over x and the noise
bins, lines clipped: :func:`robust_mean`), is taken at the phase of the period where it is
largest (picked on a running mean over ±:data:`PHASE_SMOOTH` of the period). Noise alone
leaves the fluctuation of that difference: for noise frozen within each period (rms σ,
n_x bins) the band's mean square E = Σ w_j σ²(1 − 1/n_x)/K scatters by
E √(2/dof_band + 2/dof_noise), dof = (n_x − 1) Σ w_j over the band and the noise bins, and
the amplitude left has the mean 0.41 √(c σ_E) (c = 2, 4 for f/2, f/4), e.g. 0.02 cm
(f/2) and 0.04 cm (f/4) for σ = 0.3 cm at K = 28; noise independent between the phases
adds the bias of picking the largest of them. The amplitude a is that of the standing
wave a·cos(kx)·g_k whose strobe sequence g_k is the band's own: (−1)^k for f/2
(a = √2 rms), cos(πk/2 + θ) for f/4 and an unlocked line (a = 2 rms), 1 for static
(a = √2 rms); i.e. the crest height at the antinode, at the pattern's strongest phase of
the period (the factor :data:`BAND_SHAPE`, (peak/rms)² of g_k, which turns a mean square
into a crest height; it does not enter the orders).
Its spread is the standard deviation of the same quantity over blocks of 4 periods.
The subtraction removes the noise's mean, not the bias of picking the strongest phase nor
that of noise far from Gaussian; where the noise is large (the surface of a pile in long
flights, Γ ≳ 6 at 10 Hz) these leave an amplitude of the order of a centimetre on no
pattern at all. Each f/2 and f/4 amplitude therefore carries its noise floor, the same
estimator applied to the run with its periods permuted (:func:`amplitude_floor`). The
dominant wavenumber index n* is quantised by the periodic box: λ = W/n*, and a box-free
λ lies in [W/(n* + ½), W/(n* − ½)] (the resolution). ``wavelength_centroid`` is W over
the power-weighted mean of n* − 1, n*, n* + 1 (a pattern between two box modes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

#: Fewer x bins than this let noise pass for a wave (see the module docstring).
MIN_BINS = 8


# ---------------------------------------------------------------------------------------
# The classifier over every snapshot of the steady part and several fields
# ---------------------------------------------------------------------------------------

#: Half-width (cycles per period) of the f/2, f/4 and static bands of the folded spectrum.
BAND = 0.05
#: A line within this many cycles per period of 1/4 or 1/2 is locked to f/4 or f/2 (a
#: pattern that slips a quarter of its cycle every 8 periods still is).
LOCK = 0.04
#: Neighbouring wavenumbers either side whose median sets each one's clip level.
NOISE_POOL = 2
#: A pooled noise bin above this many times the pool's median is a line, left out of the
#: noise level with its ε-neighbours (pure noise: one bin in 10⁶ of a 2-complex-dof power,
#: one in 10³ of a 1-complex-dof power, which leaves the mean 0.8 % low).
NOISE_CLIP = 10.0
#: Fewer whole periods than this: the thresholds below are measured down to K = 28.
MIN_PERIODS = 28
#: The shortest and the longest run (K a multiple of 4) of each band half-width
#: h = ⌊BAND·K⌋ = 1 … 5, and the bin counts (the main box's 40, the phase profile's 80), at
#: which the thresholds are calibrated.
CALIBRATED_PERIODS = (28, 36, 40, 56, 60, 76, 80, 96, 100)
CALIBRATED_BINS = (40, 80)
#: (line, static) order that makes a wave, a frozen pattern, per calibrated (K, bins):
#: 1.1 × the 0.999 quantile, over 2000 trials, of the largest line (static) order of
#: noise fresh each period and frozen within it, and of noise red over one period (AR(1)),
#: whichever is larger, rounded up to 0.5; then made non-increasing in K and
#: non-decreasing in bins (bench/waves_validation.py, bench/results/waves_validation.md).
THRESHOLDS = {
    (28, 40): (22.0, 24.0), (28, 80): (30.5, 25.5),
    (36, 40): (18.5, 24.0), (36, 80): (20.0, 24.0),
    (40, 40): (14.5, 18.0), (40, 80): (16.0, 18.0),
    (56, 40): (14.0, 15.5), (56, 80): (16.0, 17.0),
    (60, 40): (9.5, 13.0), (60, 80): (11.0, 13.5),
    (76, 40): (9.5, 13.0), (76, 80): (9.5, 13.0),
    (80, 40): (8.5, 12.0), (80, 80): (9.5, 12.0),
    (96, 40): (8.0, 12.0), (96, 80): (8.5, 12.0),
    (100, 40): (7.0, 9.5), (100, 80): (7.5, 11.0),
}
#: The thresholds of the shortest run on 40 bins (the largest of the main box).
WAVE_SIGNIFICANCE = THRESHOLDS[(MIN_PERIODS, 40)][0]
STATIC_SIGNIFICANCE = THRESHOLDS[(MIN_PERIODS, 40)][1]
#: Half-width (fraction of the period) of the running mean that picks the amplitude's phase.
PHASE_SMOOTH = 0.05
#: Periods per block of the amplitude's spread.
BLOCK_PERIODS = 4
#: Permutations of the periods that measure an amplitude's noise floor
#: (:func:`amplitude_floor`), their generator's seed, and how many of their standard
#: deviations above their mean an amplitude must lie to stand out from that floor.
FLOOR_SHUFFLES = 16
FLOOR_SEED = 20261221
FLOOR_SIGMAS = 3.0
#: Fields :func:`classify` reads when present, surface first (its amplitude is in cm).
WAVE_FIELDS = ("s", "Vx", "m", "h")
#: Centre (cycles per period) of each band.
BAND_CENTRES = {"f/2": 0.5, "f/4": 0.25, "static": 0.0}
#: (peak / rms)² over the periods of a band's stroboscopic sequence at one phase: ±a
#: alternating (f/2) and constant (static) have 1, a cos(πk/2 + θ) (f/4) and an unlocked
#: line 2.
BAND_SHAPE = {"f/2": 1.0, "static": 1.0, "f/4": 2.0, "line": 2.0}


def _threshold(periods: int, bins: int, which: int) -> float:
    """THRESHOLDS[·][which] for ``periods`` and ``bins``. In K: linear between the
    calibrated K of the same band half-width at and around ``periods`` (the largest order
    of noise falls with K, convexly, so the chord lies above it), the nearest one below
    where ``periods`` lies past them, K = 100's beyond h = 5 (K ≥ 120). In bins: the
    calibrated bin count at or above ``bins``; beyond 80 bins, not calibrated, raised by
    the table's largest 40 → 80 ratio per doubling."""
    same = [k for k in CALIBRATED_PERIODS if half_width(k) == half_width(periods)] \
        or [CALIBRATED_PERIODS[-1]]
    k0 = max([k for k in same if k <= periods] or same[:1])
    k1 = min([k for k in same if k >= periods] or [k0])

    def at(b: int) -> float:
        v0, v1 = THRESHOLDS[(k0, b)][which], THRESHOLDS[(k1, b)][which]
        return v0 if k1 == k0 else v0 + (v1 - v0) * (periods - k0) / (k1 - k0)

    lo, hi = (at(b) for b in CALIBRATED_BINS)
    if bins <= CALIBRATED_BINS[0]:
        return lo
    if bins <= CALIBRATED_BINS[1]:
        return hi
    ratio = max(THRESHOLDS[(k, CALIBRATED_BINS[1])][which]
                / THRESHOLDS[(k, CALIBRATED_BINS[0])][which] for k in CALIBRATED_PERIODS)
    return hi * ratio ** np.log2(bins / CALIBRATED_BINS[1])


def wave_threshold(periods: int, bins: int) -> float:
    """Line order that makes a wave in a field of ``periods`` whole periods on ``bins`` x
    bins (:data:`THRESHOLDS`)."""
    return _threshold(periods, bins, 0)


def static_threshold(periods: int, bins: int) -> float:
    """Static-band order that makes a frozen pattern (:data:`THRESHOLDS`)."""
    return _threshold(periods, bins, 1)


def strobe_cube(values: np.ndarray, t_over_T: np.ndarray) -> tuple[np.ndarray, int]:
    """Reshape a field ``values[t, x]`` sampled uniformly into ``[period, phase, x]``.

    The last whole number of periods is kept, cut to a multiple of 4 so that ε = 1/4 and
    1/2 are exact bins. Returns the cube and the samples per period P.
    """
    values = np.asarray(values, float)
    step = np.diff(np.asarray(t_over_T, float))
    if step.size == 0:
        raise ValueError("need more than one snapshot")
    per = int(round(1.0 / float(np.median(step))))
    if per < 1 or not np.allclose(step, 1.0 / per, rtol=1e-3, atol=1e-9):
        raise ValueError("snapshots must be uniform with a whole number per period")
    k = (values.shape[0] // per) // 4 * 4
    if k < MIN_PERIODS:
        raise ValueError(f"{values.shape[0] / per:.1f} periods; need at least {MIN_PERIODS}")
    cube = values[values.shape[0] - k * per:].reshape(k, per, values.shape[1])
    return cube, per


def _pattern(cube: np.ndarray) -> np.ndarray:
    """The cube with each snapshot's x-mean removed (the pile's bounce)."""
    return cube - cube.mean(axis=2, keepdims=True)


def running_max(a: np.ndarray, h: int) -> np.ndarray:
    """The maximum of each row of ``a`` over the columns within ``h`` of each column (the
    window cut at the row's ends). scipy.ndimage.maximum_filter1d(a, 2h + 1, axis=1,
    mode="mirror"), which this replaces, gives exactly the same: the mirrored values at an
    end are values of the window's own side (tests/test_events.py), and a maximum has no
    rounding. Without scipy.ndimage's import in every analysis job."""
    padded = np.pad(np.asarray(a, dtype=float), ((0, 0), (h, h)), mode="edge")
    return sliding_window_view(padded, 2 * h + 1, axis=1).max(axis=-1)


def half_width(k: int) -> int:
    """Half-width in bins of every band and window: ⌊BAND·K⌋, at least one bin."""
    return max(1, int(np.floor(BAND * k + 1e-9)))


def fold_weights(k: int) -> np.ndarray:
    """Two-sided multiplicity of each one-sided bin ε = j/K, j = 0 … K/2: 2 for an interior
    bin (it stands for +ε and its mirror −ε), 1 for ε = 0 and the Nyquist bin ε = 1/2
    (their own mirrors). Σ_j w_j |X_j|² is Parseval's sum over the whole spectrum."""
    w = np.full(k // 2 + 1, 2.0)
    w[0] = 1.0
    if k % 2 == 0:
        w[-1] = 1.0
    return w


def band_weights(k: int) -> np.ndarray:
    """``[c, j]``: w_j where the one-sided bin j lies in the two-sided band centred on c,
    i.e. ±j within half_width(k) bins of ±c (mod K), else 0. Row c sums a line's whole
    power (both mirror images) wherever c lies: Σ_j B[c, j] Q_j is the band's share of
    Parseval's sum, and Σ_j B[c, j] the number of two-sided bins it spans (2h + 1 at
    ε = 0 and 1/2, where a band is its own mirror, 2(2h + 1) between)."""
    h = half_width(k)
    j = np.arange(k // 2 + 1)
    c = j[:, None]
    d = np.minimum(np.abs(j[None, :] - c), np.minimum(j[None, :] + c, k - j[None, :] - c))
    return np.where(d <= h, fold_weights(k)[None, :], 0.0)


def _band_masks(k: int, extra: float | None = None
                ) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """ε = j/K for j = 0 … K/2, the mask of each band (the bins within half_width(k) of
    its centre) and that of the noise bins (outside every band); with ``extra`` (cycles
    per period) also a band ``"line"`` there, excluded from the noise bins too."""
    eps = np.arange(k // 2 + 1) / k
    width = half_width(k) / k + 1e-9
    bands = {name: np.abs(eps - c) <= width for name, c in BAND_CENTRES.items()}
    if extra is not None:
        bands["line"] = np.abs(eps - extra) <= width
    noise = ~np.logical_or.reduce(list(bands.values()))
    return eps, bands, noise


@dataclass(frozen=True)
class FoldedSpectrum:
    """Q(n, ε): power summed over the phases of the period, per wavenumber index n."""

    power: np.ndarray  # [n, j], n = 1 … n_x/2 (rows), ε = j/K (columns)
    eps: np.ndarray    # cycles per period, 0 … 1/2
    n: np.ndarray      # wavenumber index, k = 2πn/W
    periods: int
    samples_per_period: int
    bins: int          # x bins of the field


def folded_spectrum(values: np.ndarray, t_over_T: np.ndarray) -> FoldedSpectrum:
    """The phase-folded space–time power spectrum of one field (module docstring)."""
    cube, per = strobe_cube(values, t_over_T)
    k, _, nx = cube.shape
    g = _pattern(cube)
    window = np.hanning(k + 2)[1:-1]
    spec = np.fft.rfft(g * window[:, None, None], axis=0)   # [ε, φ, x]
    spec = np.fft.fft(spec, axis=2)                          # [ε, φ, kx]
    p = (np.abs(spec) ** 2).sum(axis=1)                      # [ε, kx]
    half = nx // 2
    n = np.arange(1, half + 1)
    q = p[:, n] + np.where(n < nx - n, p[:, (nx - n) % nx], 0.0)  # ±n combined
    return FoldedSpectrum(q.T, np.arange(k // 2 + 1) / k, n, k, per, nx)


def robust_mean(values: np.ndarray, noise_bins: np.ndarray, level: float | None = None
                ) -> float:
    """Mean of ``values[..., j]`` over the noise bins j, less any bin above
    :data:`NOISE_CLIP` × ``level`` (default: the median of those bins) and its two
    ε-neighbours (a line's Hann main lobe): the expectation of a noise bin's power, not
    the median, which for powers of few degrees of freedom lies below the mean (ln 2 = 0.69
    of it for one complex value, 0.84 for two), and not pulled up by a line that falls
    among the noise bins."""
    pool = values[..., noise_bins]
    cut = NOISE_CLIP * (float(np.median(pool)) if level is None else level)
    above = values > cut
    high = above.copy()
    high[..., 1:] |= above[..., :-1]
    high[..., :-1] |= above[..., 1:]
    keep = noise_bins & ~high
    mean = float(values[keep].mean()) if keep.any() else float(np.median(pool) / np.log(2))
    return mean if mean > 0 else float(np.finfo(float).tiny)


def _robust_means_by_phase(power: np.ndarray, noise_bins: np.ndarray) -> np.ndarray:
    """:func:`robust_mean` of ``power[:, φ, :].T`` for every phase φ at once (``power`` is
    ``[ε, φ, x]``): the mean over x and the noise bins, less the bins above NOISE_CLIP ×
    their median at that phase and their ε-neighbours."""
    median = np.median(power[noise_bins], axis=(0, 2))                     # [φ]
    cut = NOISE_CLIP * median
    above = power > cut[None, :, None]
    high = above.copy()
    high[1:] |= above[:-1]
    high[:-1] |= above[1:]
    keep = noise_bins[:, None, None] & ~high
    count = keep.sum(axis=(0, 2))
    total = np.where(keep, power, 0.0).sum(axis=(0, 2))
    mean = np.where(count > 0, total / np.maximum(count, 1), median / np.log(2))
    return np.where(mean > 0, mean, np.finfo(float).tiny)


def _smooth_in_n(levels: np.ndarray, extra: int = 0) -> np.ndarray:
    """Each row's level replaced by the least-squares line through the logarithms of the
    2·NOISE_POOL + 1 rows around it (n − NOISE_POOL … n + NOISE_POOL, shifted inwards at
    the ends of the range), taken at n; ``extra`` rows more, the last line extended."""
    logs = np.log(np.maximum(levels, np.finfo(float).tiny))
    rows = logs.size
    span = min(2 * NOISE_POOL + 1, rows)
    out = np.empty(rows + extra)
    for i in range(rows + extra):
        lo = min(max(i - NOISE_POOL, 0), rows - span)
        x = np.arange(lo, lo + span) - i
        y = logs[lo: lo + span]
        dx = x - x.mean()
        slope = float((dx * (y - y.mean())).sum() / (dx * dx).sum()) if span > 1 else 0.0
        out[i] = np.exp(y.mean() - slope * x.mean())
    return out


def _paired(n: np.ndarray, bins: int) -> np.ndarray:
    """Rows whose wavenumber n has a mirror −n ≠ n in x (all but n = bins/2)."""
    return n < bins - n


def _noise_level(q: np.ndarray, noise_bins: np.ndarray, bins: int) -> np.ndarray:
    """Noise level per wavenumber n (rows of Q, n = 1 … bins/2): the mean power of row
    n's own noise bins, less the bins above NOISE_CLIP × a first level and their
    ε-neighbours (:func:`robust_mean`). The first level, which only sets that cut, is the
    rows' median smoothed over n ± NOISE_POOL by a line through the logarithms
    (:func:`_smooth_in_n`), so that a short run's few noise bins per row cannot put the cut
    below the noise itself. The level is not pooled over n: the real fields' noise falls
    5–20 times from n = 1 to 4, and any pool over neighbouring rows misstates it there
    (a mean over n ± 2 by 0.6–1.5 times, the old median by down to 0.1 at n = 1); the
    noisier estimate of a short run's single row is paid for in the calibrated thresholds.
    The row n = bins/2, its own mirror in x (one Fourier coefficient where the others have
    two, ±n), is left out of the first level and cut at half of it, extended."""
    n = np.arange(1, q.shape[0] + 1)
    pair = _paired(n, bins)
    extra = int((~pair).sum())
    first = _smooth_in_n(np.median(q[pair][:, noise_bins], axis=1), extra)
    first[pair.size - extra:] *= 0.5
    level = np.array([robust_mean(q[i:i + 1], noise_bins, first[i]) for i in range(n.size)])
    return np.maximum(level, np.finfo(float).tiny)


@dataclass(frozen=True)
class FieldOrder:
    """The order parameters of one field and the state it implies alone."""

    half: float       # f/2 band: mean power over the noise level, largest over n
    quarter: float    # f/4 band
    static: float     # static (T-periodic) band
    line: float       # strongest band-wide line with ε ≥ 2·BAND, over the noise level
    line_eps: float   # its frequency (cycles per period, folded): power centroid
    line_n: int       # its wavenumber index
    n_half: int       # wavenumber index where the f/2 order is reached
    n_quarter: int
    state: str        # "none", "f/2", "f/4" or "other"
    detail: str       # "static" or "unlocked" for "other", else ""


def band_orders(spectrum: FoldedSpectrum) -> tuple[np.ndarray, np.ndarray]:
    """``order[n, c]`` for a band centred on every bin c, and the noise level per n.

    order = 1 + (Σ_j B[c, j] Q(n, j) − N_n Σ_j B[c, j]) / ((2h + 1) N_n), B =
    :func:`band_weights`, N_n the noise level per bin (:func:`_noise_level`): 1 plus the
    band's excess power, both mirror images of a line counted, over the noise power of one
    band width (2h + 1 two-sided bins). A pattern of a given mean square has the same order
    in every band (ε = 1/2 and 0, where a line is its own mirror, or between); noise has
    order 1 on average everywhere."""
    k = spectrum.periods
    _, _, noise_bins = _band_masks(k)
    q = spectrum.power
    noise = _noise_level(q, noise_bins, spectrum.bins)
    b = band_weights(k)
    ref = 2 * half_width(k) + 1
    excess = q @ b.T - noise[:, None] * b.sum(axis=1)[None, :]
    return 1.0 + excess / (ref * noise[:, None]), noise


def field_order(spectrum: FoldedSpectrum) -> FieldOrder:
    """Order parameters and state of one field from its folded spectrum."""
    k = spectrum.periods
    eps = spectrum.eps
    q = spectrum.power
    order, noise = band_orders(spectrum)                         # [n, ε]
    # n = bins/2 (a two-bin alternation, its own mirror in x) is no wave's wavenumber
    order = np.where(_paired(spectrum.n, spectrum.bins)[:, None], order, 0.0)
    at = {name: int(np.argmin(np.abs(eps - c))) for name, c in BAND_CENTRES.items()}
    i_half, i_quarter = int(order[:, at["f/2"]].argmax()), int(order[:, at["f/4"]].argmax())
    o_half, o_quarter = float(order[i_half, at["f/2"]]), float(order[i_quarter, at["f/4"]])
    o_static = float(order[:, at["static"]].max())
    # the strongest line away from the static band, and where it sits: the largest order
    # within its own band (±h; the order is even about ε = 0 and 1/2), so that neither the
    # tail of the static band nor noise red in time, which fall off monotonically, nor a
    # fluctuation on their slope passes for a line
    h = half_width(k)
    local = running_max(order, h)
    peaks = np.where((order >= local) & (eps >= 2 * BAND)[None, :], order, 0.0)
    i, j = np.unravel_index(int(peaks.argmax()), peaks.shape)
    i, j = int(i), int(j)
    o_line = float(peaks[i, j])
    # its frequency: the centroid of the noise-subtracted power over the window
    near = np.arange(max(j - h, 0), min(j + h, eps.size - 1) + 1)
    excess = np.clip(q[i, near] - noise[i], 0.0, None)
    line_eps = float((eps[near] * excess).sum() / excess.sum()) if excess.sum() > 0 \
        else float(eps[j])
    bins = spectrum.bins
    detail = ""
    if o_line >= wave_threshold(k, bins):
        if abs(line_eps - 0.5) <= LOCK:
            state = "f/2"
        elif abs(line_eps - 0.25) <= LOCK:
            state = "f/4"
        else:
            state, detail = "other", "unlocked"
    elif o_static >= static_threshold(k, bins):
        state, detail = "other", "static"
    else:
        state = "none"
    return FieldOrder(o_half, o_quarter, o_static, o_line, line_eps, int(spectrum.n[i]),
                      int(spectrum.n[i_half]), int(spectrum.n[i_quarter]), state, detail)


@dataclass(frozen=True)
class PatternAmplitude:
    """Amplitude of one band's pattern of one field (the field's units)."""

    amplitude: float   # √2 × noise-subtracted rms at the strongest phase
    spread: float      # standard deviation over blocks of BLOCK_PERIODS periods
    blocks: int
    phase_over_T: float  # phase of the period where the pattern is strongest


def band_pattern(values: np.ndarray, t_over_T: np.ndarray, band: str) -> np.ndarray:
    """The field's pattern band-passed to ``band`` ("f/2", "f/4", "static"), as a cube
    ``[period, phase, x]`` (see :func:`strobe_cube`), unwindowed."""
    cube, _ = strobe_cube(values, t_over_T)
    g = _pattern(cube)
    _, bands, _ = _band_masks(g.shape[0])
    spec = np.fft.rfft(g, axis=0)
    spec[~bands[band]] = 0.0
    return np.fft.irfft(spec, n=g.shape[0], axis=0)


def pattern_amplitude(values: np.ndarray, t_over_T: np.ndarray, band: str,
                      line_eps: float | None = None) -> PatternAmplitude:
    """Amplitude of ``band``'s pattern and its spread over blocks (module docstring).

    ``band`` is "f/2", "f/4", "static", or "line" for a band centred on ``line_eps``
    (cycles per period, an unlocked line)."""
    cube, _ = strobe_cube(values, t_over_T)
    return _cube_amplitude(_pattern(cube), band, line_eps)


def _cube_amplitude(g: np.ndarray, band: str, line_eps: float | None = None
                    ) -> PatternAmplitude:
    """:func:`pattern_amplitude` of a pattern cube ``g[period, phase, x]``."""
    k, per = g.shape[0], g.shape[1]
    _, bands, noise_bins = _band_masks(k, line_eps if band == "line" else None)
    spec = np.fft.rfft(g, axis=0)
    power = np.abs(spec) ** 2                               # [ε, φ, x]
    # Parseval: mean over periods of b² = Σ_j w_j |G_j|² / K²; the noise's expected share
    # of it at each phase: the band's Σ w_j times the mean power of a noise bin there
    # (over x and the noise bins, lines left out: robust_mean)
    per_bin = _robust_means_by_phase(power, noise_bins)
    noise_ms = fold_weights(k)[bands[band]].sum() * per_bin / k**2   # [φ]
    spec[~bands[band]] = 0.0
    b = np.fft.irfft(spec, n=k, axis=0)
    ms_phase = (b**2).mean(axis=(0, 2)) - noise_ms          # [φ], noise subtracted
    # the phase is picked on a circular running mean over PHASE_SMOOTH of the period, so
    # that the largest of P noisy estimates does not bias the amplitude up
    span = max(1, int(round(PHASE_SMOOTH * per)))
    kernel = np.ones(2 * span + 1) / (2 * span + 1)
    smooth = np.convolve(np.concatenate([ms_phase[-span:], ms_phase, ms_phase[:span]]),
                         kernel, mode="valid")
    best = int(smooth.argmax())
    factor = 2.0 * BAND_SHAPE.get(band, 2.0)  # (√2 of the x-rms)² × (peak / rms in t)²
    amp = float(np.sqrt(factor * max(smooth[best], 0.0)))
    nb = k // BLOCK_PERIODS
    near = (best + np.arange(-span, span + 1)) % per
    blocks = (b[: nb * BLOCK_PERIODS][:, near] ** 2).reshape(nb, -1).mean(axis=1)
    each = np.sqrt(factor * np.clip(blocks - noise_ms[near].mean(), 0.0, None))
    spread = float(each.std(ddof=1)) if nb > 1 else float("nan")
    return PatternAmplitude(amp, spread, nb, best / per)


@dataclass(frozen=True)
class AmplitudeFloor:
    """What :func:`pattern_amplitude` reads on the run's own periods put out of order."""

    mean: float        # mean amplitude over the shuffles (the field's units)
    std: float         # its standard deviation over the shuffles
    shuffles: int

    @property
    def level(self) -> float:
        """The amplitude a pattern must exceed to stand out: mean + FLOOR_SIGMAS × std."""
        return self.mean + FLOOR_SIGMAS * self.std


def _out_of_band(g: np.ndarray) -> np.ndarray:
    """The pattern cube ``g[period, phase, x]`` without its f/2, f/4 and static bands (in
    ε over the periods), scaled so that its power per ε-bin is that of the noise bins it
    keeps (Parseval: × √(K / Σ_noise w_j)): the run's noise, whatever patterns it holds."""
    k = g.shape[0]
    _, _, noise_bins = _band_masks(k)
    spec = np.fft.rfft(g, axis=0)
    spec[~noise_bins] = 0.0
    scale = np.sqrt(fold_weights(k).sum() / fold_weights(k)[noise_bins].sum())
    return scale * np.fft.irfft(spec, n=k, axis=0)


def amplitude_floor(values: np.ndarray, t_over_T: np.ndarray, band: str,
                    shuffles: int = FLOOR_SHUFFLES, seed: int = FLOOR_SEED) -> AmplitudeFloor:
    """The noise floor of ``band``'s amplitude ("f/2", "f/4"), measured on the run itself.

    The run's out-of-band content (:func:`_out_of_band`: the f/2, f/4 and static bands
    removed, so that no pattern of the run enters its own or another band's floor) has its
    periods permuted (every phase and x of a period kept together), and
    :func:`pattern_amplitude` is applied as to the run: a permutation leaves each period's
    spatial pattern and the phase dependence of the noise as they are and spreads what
    coherence between periods is left over all ε. What the estimator still reads is its
    own bias on this run's noise: the picked phase's positive excursion, noise far from
    Gaussian or strongly modulated over the period (the surface of a pile in a long
    flight). The permutations come from a fixed seed, so the same run gives the same
    floor. Static patterns have no floor here."""
    if band not in ("f/2", "f/4"):
        raise ValueError(f"band {band!r}: the floor is measured for 'f/2' and 'f/4'")
    cube, _ = strobe_cube(values, t_over_T)
    noise = _out_of_band(_pattern(cube))
    rng = np.random.default_rng(seed)
    amps = np.array([_cube_amplitude(noise[rng.permutation(noise.shape[0])], band).amplitude
                     for _ in range(shuffles)])
    return AmplitudeFloor(float(amps.mean()), float(amps.std(ddof=1)), shuffles)


@dataclass(frozen=True)
class Wavelength:
    """Dominant wavenumber of a band's pattern, quantised by the periodic box."""

    n: int                  # dominant wavenumber index, k = 2πn/W
    wavenumber: float       # 2πn/W (1/cm)
    wavelength: float       # W/n (cm)
    wavelength_min: float   # W/(n + ½): the box-free λ lies in [min, max]
    wavelength_max: float   # W/(n − ½)
    wavelength_centroid: float  # W / (power-weighted mean of n − 1, n, n + 1)


def wavelength(spectrum: FoldedSpectrum, band: str, width: float,
               line_eps: float | None = None) -> Wavelength:
    """Dominant n of ``band`` (largest noise-subtracted band power) and λ (cm); ``band``
    and ``line_eps`` as in :func:`pattern_amplitude`."""
    k = spectrum.periods
    _, bands, noise_bins = _band_masks(k, line_eps if band == "line" else None)
    q = spectrum.power
    w = np.where(bands[band], fold_weights(k), 0.0)    # both mirror images (Parseval)
    excess = q @ w - w.sum() * _noise_level(q, noise_bins, spectrum.bins)
    i = int(excess.argmax())
    n = int(spectrum.n[i])
    near = slice(max(i - 1, 0), min(i + 2, len(excess)))
    w = np.clip(excess[near], 0.0, None)
    n_bar = float((spectrum.n[near] * w).sum() / w.sum()) if w.sum() > 0 else float(n)
    return Wavelength(n, 2 * np.pi * n / width, width / n, width / (n + 0.5),
                      width / (n - 0.5), width / n_bar)


@dataclass(frozen=True)
class WaveClassification:
    """A run's wave state from several fields, with the surface pattern's size."""

    state: str                      # "none", "f/2", "f/4" or "other"
    detail: str                     # "static"/"unlocked"/"incoherent" for "other"
    deciding_field: str             # the field whose order decided ("" for "none")
    fields: dict[str, FieldOrder]   # every field's orders and own state
    band: str                       # band of the amplitude and λ: f/2, f/4, static, line
    band_eps: float                 # its centre (cycles per period, folded)
    amplitude_field: str            # field the amplitude is measured on
    amplitude: PatternAmplitude     # the band's pattern of amplitude_field
    amplitude_half: PatternAmplitude
    amplitude_quarter: PatternAmplitude
    wavelength: Wavelength          # of the band, on the deciding (else amplitude) field
    periods: int
    samples_per_period: int
    secondary: str = ""             # the other locked band where a field's order there
                                    # also reaches wave_threshold (a mixed pattern)
    threshold: float = float("nan")         # wave_threshold(periods, bins) of the run
    static_threshold: float = float("nan")  # static_threshold(periods, bins)
    floor_half: AmplitudeFloor | None = None     # amplitude_floor of amplitude_half
    floor_quarter: AmplitudeFloor | None = None  # and of amplitude_quarter

    def as_dict(self, prefix: str = "wave_") -> dict[str, float | int | str]:
        """Flat scalars for observables.json (keys start with ``prefix``)."""
        out: dict[str, float | int | str] = {
            "state": self.state, "detail": self.detail, "deciding_field": self.deciding_field,
            "band": self.band, "band_eps": self.band_eps,
            "amplitude_field": self.amplitude_field,
            "amplitude": self.amplitude.amplitude, "amplitude_spread": self.amplitude.spread,
            "amplitude_blocks": self.amplitude.blocks,
            "amplitude_half": self.amplitude_half.amplitude,
            "amplitude_half_spread": self.amplitude_half.spread,
            "amplitude_quarter": self.amplitude_quarter.amplitude,
            "amplitude_quarter_spread": self.amplitude_quarter.spread,
            "n": self.wavelength.n, "wavenumber": self.wavelength.wavenumber,
            "wavelength": self.wavelength.wavelength,
            "wavelength_min": self.wavelength.wavelength_min,
            "wavelength_max": self.wavelength.wavelength_max,
            "wavelength_centroid": self.wavelength.wavelength_centroid,
            "periods": self.periods, "samples_per_period": self.samples_per_period,
            "secondary": self.secondary, "threshold": self.threshold,
            "static_threshold": self.static_threshold,
        }
        for key, fl in (("half", self.floor_half), ("quarter", self.floor_quarter)):
            if fl is not None:
                out[f"amplitude_{key}_floor"] = fl.mean
                out[f"amplitude_{key}_floor_std"] = fl.std
                out[f"amplitude_{key}_floor_level"] = fl.level
        for name, o in self.fields.items():
            out.update({f"{name}_order_half": o.half, f"{name}_order_quarter": o.quarter,
                        f"{name}_order_static": o.static, f"{name}_order_line": o.line,
                        f"{name}_line_eps": o.line_eps,
                        f"{name}_state": o.state})
        return {prefix + key: value for key, value in out.items()}


def _standing_bands(fields: dict[str, np.ndarray], t_over_T: np.ndarray, names: list[str],
                    amplitude_field: str, amp: dict[str, PatternAmplitude],
                    floor: dict[str, AmplitudeFloor], min_amplitude: float
                    ) -> dict[str, tuple[int, float, dict[str, float]]]:
    """The f/2 and f/4 bands whose pattern stands out from its noise floor in at least two
    fields (a second field's agreement: a burst of thrown grains moves the surface
    quantile alone) while the surface's pattern there reaches ``min_amplitude``; per band
    (fields standing out, their largest amplitude over floor level, field → that ratio)."""
    out = {}
    for b in ("f/2", "f/4"):
        if amp[b].amplitude < min_amplitude:
            continue
        ratio = {amplitude_field: amp[b].amplitude / floor[b].level}
        for n in names:
            if n != amplitude_field:
                a = pattern_amplitude(fields[n], t_over_T, b).amplitude
                ratio[n] = a / amplitude_floor(fields[n], t_over_T, b).level
        above = {n: r for n, r in ratio.items() if r > 1.0}
        if len(above) >= 2:
            out[b] = (len(above), max(above.values()), above)
    return out


def classify(
    fields: dict[str, np.ndarray], t_over_T: np.ndarray, width: float, min_amplitude: float,
    amplitude_field: str = "s",
) -> WaveClassification:
    """The wave state of a run from its fields over the steady part (module docstring).

    Parameters
    ----------
    fields
        name → ``values[t, x]`` on the periodic x bins, every snapshot of the steady part
        (uniform, a whole number per period). Those of :data:`WAVE_FIELDS` present are
        used; ``amplitude_field`` (cm) must be one of them.
    t_over_T
        Snapshot times over the period, shape ``(n_t,)``.
    width
        Box width W (cm), for λ.
    min_amplitude
        Smallest amplitude (cm) of ``amplitude_field``'s pattern called "other" (a static
        or unlocked pattern); a locked f/2 or f/4 line is a wave at any amplitude.
    """
    names = [n for n in WAVE_FIELDS if n in fields]
    if amplitude_field not in names:
        raise ValueError(f"amplitude field {amplitude_field!r} not among {names}")
    nx = fields[amplitude_field].shape[1]
    if nx < MIN_BINS:
        raise ValueError(f"{nx} x bins; need at least {MIN_BINS}")
    spectra = {n: folded_spectrum(fields[n], t_over_T) for n in names}
    orders = {n: field_order(sp) for n, sp in spectra.items()}
    waves = {n: o for n, o in orders.items() if o.state in ("f/2", "f/4")}
    if waves:
        deciding = max(waves, key=lambda n: waves[n].line)
        state, detail = waves[deciding].state, ""
    else:
        others = [n for n, o in orders.items() if o.state == "other"]
        deciding = (max(others, key=lambda n: max(orders[n].line, orders[n].static))
                    if others else "")
        state = "other" if others else "none"
        detail = orders[deciding].detail if others else ""
    surface = fields[amplitude_field]
    amp = {b: pattern_amplitude(surface, t_over_T, b) for b in ("f/2", "f/4")}
    floor = {b: amplitude_floor(surface, t_over_T, b) for b in ("f/2", "f/4")}
    secondary = ""
    line_eps = None
    standing = _standing_bands(fields, t_over_T, names, amplitude_field, amp, floor,
                               min_amplitude) if state == "none" else {}
    if standing:
        # the band that stands out in more fields (then further above its floor)
        band = max(standing, key=lambda b: standing[b][:2])
        state, detail = "other", "incoherent"
        deciding = max(standing[band][2], key=standing[band][2].get)
        secondary = next((b for b in standing if b != band), "")
    elif state in ("f/2", "f/4"):
        band = state
    elif state == "other" and detail == "static":
        band = "static"
    elif state == "other":
        band, line_eps = "line", orders[deciding].line_eps
    else:
        band = max(("f/2", "f/4"), key=lambda b: amp[b].amplitude)
    main = amp[band] if band in amp else pattern_amplitude(surface, t_over_T, band, line_eps)
    if state == "other" and main.amplitude < min_amplitude:  # grain-scale roughness
        state, detail = "none", ""
    spectrum = spectra[deciding if deciding else amplitude_field]
    other_band = {"f/2": "quarter", "f/4": "half"}.get(state)
    threshold = wave_threshold(spectrum.periods, nx)
    if other_band and any(getattr(o, other_band) >= threshold for o in orders.values()):
        secondary = "f/4" if state == "f/2" else "f/2"
    return WaveClassification(
        state, detail, deciding if state != "none" else "", orders, band,
        float(BAND_CENTRES.get(band, line_eps if line_eps is not None else np.nan)),
        amplitude_field, main, amp["f/2"], amp["f/4"],
        wavelength(spectrum, band, width, line_eps),
        spectrum.periods, spectrum.samples_per_period, secondary, threshold,
        static_threshold(spectrum.periods, nx), floor["f/2"], floor["f/4"])
