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
Powers are compared band-wide: the mean of Q(n, ·) over a window of ±:data:`BAND` cycles
per period (at least one bin) around each ε, over the noise level of n, the median of
Q(n', ε) over the bins outside the f/2, f/4 and static bands (|ε − ε_c| ≤ BAND for
ε_c = 1/2, 1/4, 0) and over n' = n − 2 … n + 2 (:data:`NOISE_POOL`, so that a short run's
few off-band bins do not make the level itself noisy). A drifting or phase-slipping
pattern spreads over the window, whose width lets a pattern keep its phase for about
1/(2·BAND) = 10 periods. Noise gives every ε the same expected power, so orders of noise
stay near 1. Per field:

- ``half``, ``quarter``, ``static``: the window's order centred on ε = 1/2, 1/4, 0, the
  largest over n;
- ``line``: the strongest window that is a local maximum in ε with ε ≥ 2·BAND (slower
  changes than one cycle per 10 periods count as static; the static band's tail falls off
  monotonically and is no line), over every n; ``line_eps`` its frequency (the centroid of
  the noise-subtracted power in the window) and ``line_n`` its wavenumber index.

The thresholds :data:`WAVE_SIGNIFICANCE` and :data:`STATIC_SIGNIFICANCE` come from
measured false-positive rates (bench/waves_validation.py, 2000 trials per noise model,
40 bins, K = 28 and 108 periods, P = 40): white noise; noise fresh each period and frozen
within it (a pile in flight: the worst case, since the P phases then add no independent
samples); noise red in time (AR(1), correlation time one and ten periods); noise whose
level is modulated by the bounce (bursts after each landing); noise on top of a strong
static pattern and of a T-periodic one. The validation's md file gives the rates.

State
-----
Each field is classified alone. If its line order reaches :data:`WAVE_SIGNIFICANCE`, the
line's frequency decides: within :data:`LOCK` of 1/2 "f/2", of 1/4 "f/4", else "other"
with detail "unlocked" (a pattern locked to neither, e.g. one repeating every ~3 periods;
a pattern whose nodes slide by more than LOCK·λ per period is Doppler-shifted out of lock
too). Else "other"/"static" if the static order reaches :data:`STATIC_SIGNIFICANCE` (a
frozen or slowly wandering pattern); else "none". The run's state is that of the field
with the strongest f/2 or f/4 line (the deciding field); without one, "other" if a field
says so, else "none"; ``secondary`` names the other locked band where some field's order
there also reaches the threshold (f/2 and f/4 together). An "other" run whose
``amplitude_field`` pattern (the surface, cm) is below ``min_amplitude`` is "none": a
frozen roughness of the grain scale is not a pattern. A locked f/2 or f/4 line needs no
such floor: noise never reaches the order threshold there, and at high f (plate
amplitude A < a grain) a V_x wave visible in its space-time image moves the surface by
less than half a radius (phase profile, f = 31.25 Hz, Γ = 2: 0.04 cm). The result lists
each field's orders and state, so that a second field's agreement can be checked.

Amplitude and wavelength
------------------------
The pattern of a band is the field band-passed in ε (no window). Its mean square over x
and over the periods is taken at the phase of the period where it is largest (picked on a
running mean over ±:data:`PHASE_SMOOTH` of the period), less the noise's expected in-band
mean square. The amplitude a is that of the standing wave a·cos(kx)·g_k whose strobe
sequence g_k is the band's own: (−1)^k for f/2 (a = √2 rms), cos(πk/2 + θ) for f/4 and an
unlocked line (a = 2 rms), 1 for static (a = √2 rms); i.e. the crest height at the
antinode, at the pattern's strongest phase of the period.
Its spread is the standard deviation of the same quantity over blocks of 4 periods. The
dominant wavenumber index n* is quantised by the periodic box: λ = W/n*, and a box-free
λ lies in [W/(n* + ½), W/(n* − ½)] (the resolution). ``wavelength_centroid`` is W over
the power-weighted mean of n* − 1, n*, n* + 1 (a pattern between two box modes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Fewer x bins than this let noise pass for a wave (see the module docstring).
MIN_BINS = 8


# ---------------------------------------------------------------------------------------
# The classifier over every snapshot of the steady part and several fields
# ---------------------------------------------------------------------------------------

#: Half-width (cycles per period) of the f/2, f/4 and static bands of the folded spectrum.
BAND = 0.05
#: Line order (band-wide, largest over n) that makes a wave: above every one of 2000 trials
#: of the worst noise model (fresh each period, frozen within it), whose largest line order
#: was 13.7 at K = 28 periods and 4.8 at K = 108 (bench/results/waves_validation.md).
WAVE_SIGNIFICANCE = 15.0
#: Static-band order that makes a frozen (T-periodic) pattern (the same noise: 10.7 at
#: K = 28; noise red over one period reaches 27, in 2.6 % of trials above this).
STATIC_SIGNIFICANCE = 15.0
#: A line within this many cycles per period of 1/4 or 1/2 is locked to f/4 or f/2 (a
#: pattern that slips a quarter of its cycle every 8 periods still is).
LOCK = 0.04
#: Neighbouring wavenumbers either side pooled into each one's noise level.
NOISE_POOL = 2
#: Fewer whole periods than this: the thresholds above are measured down to K = 28.
MIN_PERIODS = 28
#: Half-width (fraction of the period) of the running mean that picks the amplitude's phase.
PHASE_SMOOTH = 0.05
#: Periods per block of the amplitude's spread.
BLOCK_PERIODS = 4
#: Fields :func:`classify` reads when present, surface first (its amplitude is in cm).
WAVE_FIELDS = ("s", "Vx", "m", "h")
#: Centre (cycles per period) of each band.
BAND_CENTRES = {"f/2": 0.5, "f/4": 0.25, "static": 0.0}
#: (peak / rms)² over the periods of a band's stroboscopic sequence at one phase: ±a
#: alternating (f/2) and constant (static) have 1, a cos(πk/2 + θ) (f/4) and an unlocked
#: line 2.
BAND_SHAPE = {"f/2": 1.0, "static": 1.0, "f/4": 2.0, "line": 2.0}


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


def _band_masks(k: int, extra: float | None = None
                ) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """ε = j/K for j = 0 … K/2, the mask of each band and that of the noise bins; with
    ``extra`` (cycles per period) also a band ``"line"`` there, not excluded from the
    noise bins."""
    eps = np.arange(k // 2 + 1) / k
    width = max(BAND, 1.0 / k) + 1e-12
    bands = {name: np.abs(eps - c) <= width for name, c in BAND_CENTRES.items()}
    if extra is not None:
        noise = ~np.logical_or.reduce(list(bands.values()))
        bands["line"] = np.abs(eps - extra) <= width
        return eps, bands, noise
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
    return FoldedSpectrum(q.T, np.arange(k // 2 + 1) / k, n, k, per)


def _noise_level(off_band: np.ndarray) -> np.ndarray:
    """Noise level per wavenumber: the median of the off-band powers of n − NOISE_POOL …
    n + NOISE_POOL (rows of ``off_band``), pooled so that a short run's few off-band bins
    do not make the level itself noisy."""
    rows = off_band.shape[0]
    out = np.array([np.median(off_band[max(i - NOISE_POOL, 0): i + NOISE_POOL + 1])
                    for i in range(rows)])
    return np.where(out > 0, out, np.finfo(float).tiny)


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


def _windowed(q: np.ndarray, k: int) -> np.ndarray:
    """Mean of Q over a band's width around every ε bin. The folded spectrum is even
    about ε = 0 and ε = 1/2, so reflecting it at both ends is exact."""
    half = max(1, int(round(BAND * k)))
    padded = np.concatenate([q[:, half:0:-1], q, q[:, -2:-half - 2:-1]], axis=1)
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    return np.apply_along_axis(np.convolve, 1, padded, kernel, mode="valid")


def field_order(spectrum: FoldedSpectrum) -> FieldOrder:
    """Order parameters and state of one field from its folded spectrum."""
    k = spectrum.periods
    eps, _, noise_bins = _band_masks(k)
    q = spectrum.power
    noise = _noise_level(q[:, noise_bins])
    order = _windowed(q, k) / noise[:, None]                   # [n, ε]
    at = {name: int(np.argmin(np.abs(eps - c))) for name, c in BAND_CENTRES.items()}
    i_half, i_quarter = int(order[:, at["f/2"]].argmax()), int(order[:, at["f/4"]].argmax())
    o_half, o_quarter = float(order[i_half, at["f/2"]]), float(order[i_quarter, at["f/4"]])
    o_static = float(order[:, at["static"]].max())
    # the strongest line away from the static band, and where it sits: a local maximum in
    # ε (the tail of the static band or its window leakage falls off monotonically)
    left = np.concatenate([order[:, 1:2], order[:, :-1]], axis=1)
    right = np.concatenate([order[:, 1:], order[:, -2:-1]], axis=1)
    peaks = np.where((order >= left) & (order >= right) & (eps >= 2 * BAND)[None, :],
                     order, 0.0)
    i, j = np.unravel_index(int(peaks.argmax()), peaks.shape)
    i, j = int(i), int(j)
    o_line = float(peaks[i, j])
    # its frequency: the centroid of the noise-subtracted power over the window
    h = max(1, int(round(BAND * k)))
    near = np.arange(max(j - h, 0), min(j + h, eps.size - 1) + 1)
    excess = np.clip(q[i, near] - noise[i], 0.0, None)
    line_eps = float((eps[near] * excess).sum() / excess.sum()) if excess.sum() > 0 \
        else float(eps[j])
    detail = ""
    if o_line >= WAVE_SIGNIFICANCE:
        if abs(line_eps - 0.5) <= LOCK:
            state = "f/2"
        elif abs(line_eps - 0.25) <= LOCK:
            state = "f/4"
        else:
            state, detail = "other", "unlocked"
    elif o_static >= STATIC_SIGNIFICANCE:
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
    cube, per = strobe_cube(values, t_over_T)
    g = _pattern(cube)
    k = g.shape[0]
    _, bands, noise_bins = _band_masks(k, line_eps if band == "line" else None)
    spec = np.fft.rfft(g, axis=0)
    power = np.abs(spec) ** 2                               # [ε, φ, x]
    weight = np.where((np.arange(k // 2 + 1) > 0) & (np.arange(k // 2 + 1) < k - np.arange(
        k // 2 + 1)), 2.0, 1.0)
    # Parseval: mean over periods of b² = Σ_j w_j |G_j|² / K²; noise expected per bin
    noise_per_bin = np.median(power[noise_bins], axis=0)    # [φ, x]
    noise_ms = float((weight[bands[band]].sum() * noise_per_bin).mean() / k**2)
    spec[~bands[band]] = 0.0
    b = np.fft.irfft(spec, n=k, axis=0)
    ms_phase = (b**2).mean(axis=(0, 2))                     # [φ]
    # the phase is picked on a circular running mean over PHASE_SMOOTH of the period, so
    # that the largest of P noisy estimates does not bias the amplitude up
    span = max(1, int(round(PHASE_SMOOTH * per)))
    kernel = np.ones(2 * span + 1) / (2 * span + 1)
    smooth = np.convolve(np.concatenate([ms_phase[-span:], ms_phase, ms_phase[:span]]),
                         kernel, mode="valid")
    best = int(smooth.argmax())
    factor = 2.0 * BAND_SHAPE.get(band, 2.0)  # (√2 of the x-rms)² × (peak / rms in t)²
    amp = float(np.sqrt(factor * max(smooth[best] - noise_ms, 0.0)))
    nb = k // BLOCK_PERIODS
    near = (best + np.arange(-span, span + 1)) % per
    blocks = (b[: nb * BLOCK_PERIODS][:, near] ** 2).reshape(nb, -1).mean(axis=1)
    each = np.sqrt(factor * np.clip(blocks - noise_ms, 0.0, None))
    spread = float(each.std(ddof=1)) if nb > 1 else float("nan")
    return PatternAmplitude(amp, spread, nb, best / per)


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
    _, bands, noise_bins = _band_masks(spectrum.periods, line_eps if band == "line" else None)
    q = spectrum.power
    excess = q[:, bands[band]].sum(axis=1) - bands[band].sum() * _noise_level(
        q[:, noise_bins])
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
    detail: str                     # "static"/"unlocked" for "other", else ""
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
                                    # also reaches WAVE_SIGNIFICANCE (a mixed pattern)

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
            "secondary": self.secondary,
        }
        for name, o in self.fields.items():
            out.update({f"{name}_order_half": o.half, f"{name}_order_quarter": o.quarter,
                        f"{name}_order_static": o.static, f"{name}_order_line": o.line,
                        f"{name}_line_eps": o.line_eps,
                        f"{name}_state": o.state})
        return {prefix + key: value for key, value in out.items()}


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
    amp = {b: pattern_amplitude(fields[amplitude_field], t_over_T, b) for b in ("f/2", "f/4")}
    line_eps = None
    if state in ("f/2", "f/4"):
        band = state
    elif state == "other" and detail == "static":
        band = "static"
    elif state == "other":
        band, line_eps = "line", orders[deciding].line_eps
    else:
        band = max(("f/2", "f/4"), key=lambda b: amp[b].amplitude)
    main = amp[band] if band in amp else pattern_amplitude(
        fields[amplitude_field], t_over_T, band, line_eps)
    if state == "other" and main.amplitude < min_amplitude:  # grain-scale roughness
        state, detail = "none", ""
    spectrum = spectra[deciding if deciding else amplitude_field]
    other_band = {"f/2": "quarter", "f/4": "half"}.get(state)
    secondary = ("f/4" if state == "f/2" else "f/2") if other_band and any(
        getattr(o, other_band) >= WAVE_SIGNIFICANCE for o in orders.values()) else ""
    return WaveClassification(
        state, detail, deciding if state != "none" else "", orders, band,
        float(BAND_CENTRES.get(band, line_eps if line_eps is not None else np.nan)),
        amplitude_field, main, amp["f/2"], amp["f/4"],
        wavelength(spectrum, band, width, line_eps),
        spectrum.periods, spectrum.samples_per_period, secondary)
