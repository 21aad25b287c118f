"""Validation of the wave classifier, amplitude, wavelength and onset fit (issues 10, 17).

    PYTHONPATH=. .venv/bin/python bench/waves_validation.py [--trials N] [--cal-trials N]
        [--reuse-noise] [run_dir ...] [--fields analysed_dir ...]

1. Calibration of the thresholds (analysis.waves.THRESHOLDS): the largest orders of the
   frozen and AR(1) noise models over --cal-trials trials (2000) at the shortest run of
   each band half-width (K = 28, 40, 60, 80, 100) on 40 and 80 bins.
2. False positives: the largest orders of noise-only fields (every noise model) over
   --trials trials (1000), at K = 28 and 108 periods, 40 samples per period, 40 and 80
   bins, against the thresholds.
3. f/2 and f/4 patterns of equal mean square: their band powers without noise and their
   orders with it (issue 17, item 1); the amplitude pure noise leaves (item 3).
4. Planted patterns: f/2 and f/4 with noise, drifting, phase-slipping, an f/4 whose
   switches follow landings at a phase that drifts through the period; noise; a static
   pattern. Expected state against found, amplitude and λ against planted.
5. Onset fit on synthetic A(Γ) curves: coverage of the stated uncertainty.
6. Runs analysed by analysis.pipeline (--fields: folders with fields.npz): the frozen
   pile's surface noise (s at t = 0, the relaxed pile) and each run's state.
7. Real runs (run folders on the command line, or found under bench/out/waves and the
   convergence runs when --fields is not given): fields from every snapshot after
   TRANSIENT periods, classified, one figure per run, and the surface quantile's effect
   on the amplitude.

--reuse-noise takes parts 1 and 2 from bench/out/waves when they are there (the same
seeds, trials and code). Writes bench/results/waves_validation.{csv,json,md} and
bench/results/waves_*.png.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import lfilter

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.fields import binned_fields  # noqa: E402
from analysis.frames import frame_to_lab  # noqa: E402
from analysis.onset import fit_onset  # noqa: E402
from analysis.readers import DumpError, iter_frames  # noqa: E402
from analysis.wave_figures import onset_figure, run_figure  # noqa: E402
from analysis.waves import (  # noqa: E402
    LOCK,
    THRESHOLDS,
    _band_masks,
    band_weights,
    classify,
    field_order,
    fold_weights,
    folded_spectrum,
    pattern_amplitude,
    static_threshold,
    wave_threshold,
)
from bench.legacy_waves import wave_order  # noqa: E402
from granwave.formats import SUMMARY  # noqa: E402

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
CACHE = HERE / "out" / "waves" / "fields"
P, NX, W = 40, 40, 16.0
TRANSIENT = 10          # periods skipped in the real runs
BIN_WIDTH = 0.4         # the schema's analysis.bin_width
MIN_AMPLITUDE = 0.05    # the schema's analysis.wave_min_amplitude
QUANTILES = (0.75, 0.9, 1.0)
SURFACE_QUANTILE = 0.9


# ---------------------------------------------------------------------------------------
# synthetic fields
# ---------------------------------------------------------------------------------------

def noise(model: str, k: int, rng: np.random.Generator, nx: int = NX) -> np.ndarray:
    """Noise-only field [t, x] of ``k`` periods (unit scale) on ``nx`` bins."""
    n = k * P
    if model == "white":
        return rng.standard_normal((n, nx))
    if model == "frozen":  # fresh each period, constant within it (a pile in flight)
        return np.repeat(rng.standard_normal((k, nx)), P, axis=0)
    if model in ("ar1", "slow"):  # AR(1), correlation time 1 or 10 periods
        a = np.exp(-1.0 / (P * (1 if model == "ar1" else 10)))
        z = rng.standard_normal((n, nx)) * np.sqrt(1 - a * a)
        z[0] = rng.standard_normal(nx)          # stationary from the first sample
        return lfilter([1.0], [1.0, -a], z, axis=0)
    if model == "bursts":  # level modulated by the bounce: large just after each landing
        ph = (np.arange(n) % P) / P
        return rng.standard_normal((n, nx)) * (0.2 + 3 * np.exp(-ph / 0.1))[:, None]
    x = (np.arange(nx) + 0.5) * W / nx
    if model == "static+frozen":
        return noise("frozen", k, rng, nx) + 3.0 * np.cos(2 * np.pi * 3 * x / W)[None, :]
    if model == "harmonic+frozen":  # a T-periodic pattern (flips within each period)
        ph = (np.arange(n) % P) / P
        return noise("frozen", k, rng, nx) + 3.0 * np.outer(np.cos(2 * np.pi * ph),
                                                            np.cos(2 * np.pi * 3 * x / W))
    raise ValueError(model)


NOISE_MODELS = ("white", "frozen", "ar1", "bursts", "slow", "static+frozen", "harmonic+frozen")


#: The calibration of the thresholds: the shortest and the longest run (K a multiple of
#: 4) of every band half-width h = ⌊0.05 K⌋ = 1 … 5 (28–36, 40–56, 60–76, 80–96, 100;
#: analysis.waves.CALIBRATED_PERIODS), both bin counts of the configs (40: the main box,
#: 80: the phase profile's W = 32), the noise models whose largest orders set them.
CAL_PERIODS = (28, 36, 40, 56, 60, 76, 80, 96, 100)
CAL_BINS = (40, 80)
CAL_MODELS = ("frozen", "ar1")
FP_PERIODS = (28, 108)


def _orders(model: str, k: int, nx: int, trials: int, rng: np.random.Generator) -> dict:
    t = np.arange(k * P) / P
    o = [field_order(folded_spectrum(noise(model, k, rng, nx), t)) for _ in range(trials)]
    return {name: np.array([getattr(e, name) for e in o])
            for name in ("line", "static", "half", "quarter", "state")}


def _ceil_half(value: float) -> float:
    return float(np.ceil(2.0 * value) / 2.0)


def calibrate(trials: int, seed: int) -> tuple[list[dict], dict]:
    """Largest orders of the calibration's noise models per (K, bins), and the thresholds
    they give (analysis.waves.THRESHOLDS): 1.1 × the larger 0.999 quantile of CAL_MODELS'
    line (static) orders, rounded up to 0.5, then made non-increasing in K and
    non-decreasing in bins. Each (K, bins, model) has its own generator."""
    rows, table = [], {}
    for k in CAL_PERIODS:
        for nx in CAL_BINS:
            for i, model in enumerate(CAL_MODELS):
                o = _orders(model, k, nx, trials, np.random.default_rng([seed, k, nx, i]))
                rows.append({"periods": k, "bins": nx, "model": model, "trials": trials,
                             "line_median": float(np.median(o["line"])),
                             "line_q999": float(np.quantile(o["line"], 0.999)),
                             "line_max": float(o["line"].max()),
                             "half_max": float(o["half"].max()),
                             "quarter_max": float(o["quarter"].max()),
                             "static_q999": float(np.quantile(o["static"], 0.999)),
                             "static_max": float(o["static"].max())})
                print(rows[-1], flush=True)
            mine = [r for r in rows if (r["periods"], r["bins"]) == (k, nx)]
            table[(k, nx)] = [_ceil_half(1.1 * max(r[q] for r in mine))
                              for q in ("line_q999", "static_q999")]
    for nx in CAL_BINS:
        for a, b in zip(CAL_PERIODS[-2::-1], CAL_PERIODS[:0:-1], strict=True):
            table[(a, nx)] = [max(u, v) for u, v in zip(table[(a, nx)], table[(b, nx)],
                                                         strict=True)]
    for k in CAL_PERIODS:
        table[(k, CAL_BINS[1])] = [max(u, v) for u, v in zip(
            table[(k, CAL_BINS[1])], table[(k, CAL_BINS[0])], strict=True)]
    return rows, {f"{k},{nx}": v for (k, nx), v in table.items()}


def false_positives(trials: int, rng: np.random.Generator) -> list[dict]:
    rows = []
    for k in FP_PERIODS:
        for nx in CAL_BINS:
            wave_thr, static_thr = wave_threshold(k, nx), static_threshold(k, nx)
            for model in NOISE_MODELS:
                o = _orders(model, k, nx, trials, rng)
                wave, static, states = o["line"], o["static"], o["state"]
                rows.append({
                    "periods": k, "bins": nx, "model": model, "trials": trials,
                    "wave_threshold": wave_thr, "static_threshold": static_thr,
                    "wave_q999": float(np.quantile(wave, 0.999)),
                    "wave_max": float(wave.max()),
                    "wave_fp": float((wave >= wave_thr).mean()),
                    "half_max": float(o["half"].max()),
                    "quarter_max": float(o["quarter"].max()),
                    "static_q999": float(np.quantile(static, 0.999)),
                    "static_max": float(static.max()),
                    "static_fp": float((static >= static_thr).mean()),
                    "fp_f2_or_f4": float(np.isin(states, ("f/2", "f/4")).mean()),
                    "fp_other": float((states == "other").mean()),
                })
                print(rows[-1], flush=True)
    return rows


def planted(case: str, k: int, rng: np.random.Generator) -> tuple[dict, np.ndarray, dict]:
    """Fields {s, Vx, m} [t, x] with a planted pattern in s (cm) and V_x, and its truth."""
    n = k * P
    t = np.arange(n) / P
    x = (np.arange(NX) + 0.5) * W / NX
    a, mode = 0.15, 4                        # cm, wavenumber index (λ = 4 cm)
    period = np.floor(t)
    drift = np.zeros(n)
    if case.endswith("drifting"):            # nodes drift by W/200 per period (λ/50)
        drift = 2 * np.pi * mode * (W / 200) * t / W
    if case.endswith("drifting fast"):       # by W/40 per period: a Doppler shift of 0.1
        drift = 2 * np.pi * mode * (W / 40) * t / W
    slips = np.zeros(n)
    if case.endswith("slipping"):            # random slips (one skipped period), every 20 T
        jumps = rng.random(k) < 1 / 20
        slips = np.cumsum(jumps)[period.astype(int)]
    land = period
    if case.startswith("f/4 landing phase"):
        # the pattern switches at the landings, whose phase wanders through the period
        land = period + 0.5 + 0.45 * np.sin(2 * np.pi * period / 50)
    cycle = np.where(t >= land, period, period - 1)
    if case.startswith("f/2"):
        temporal = np.where((cycle + slips) % 2 == 0, 1.0, -1.0)
        truth = "other" if case.endswith("fast") else "f/2"
    elif case.startswith("f/4"):
        temporal = np.cos(np.pi * (cycle + slips) / 2 + 0.4)
        truth = "f/4"
    elif case == "static":
        temporal = np.ones(n)
        truth = "other"
    else:
        temporal = np.zeros(n)
        truth = "none"
    pattern = np.cos(2 * np.pi * mode * x[None, :] / W + drift[:, None])
    s = a * temporal[:, None] * pattern + 0.05 * noise("frozen", k, rng) \
        + 0.03 * rng.standard_normal((n, NX)) + 0.2 * np.sin(2 * np.pi * t)[:, None]
    since = np.where(t >= land, t - land, t - land + 1.0)   # time since the last landing
    vx = 2.0 * temporal[:, None] * pattern * np.exp(-since / 0.2)[:, None] \
        + 1.0 * noise("bursts", k, rng)
    m = 50 + 5 * noise("frozen", k, rng)
    return {"s": s, "Vx": vx, "m": m}, t, {"state": truth, "amplitude": a if truth != "none"
                                          else 0.0, "n": mode if truth != "none" else 0}


PLANTED = ("f/2", "f/2 drifting", "f/2 slipping", "f/2 drifting fast", "f/4", "f/4 drifting",
           "f/4 slipping", "f/4 landing phase drifting", "noise", "static")


def planted_cases(rng: np.random.Generator) -> list[dict]:
    rows = []
    for k in (28, 108):
        for case in PLANTED:
            fields, t, truth = planted(case, k, rng)
            c = classify(fields, t, W, MIN_AMPLITUDE)
            strobe = fields["s"][::P]
            legacy = wave_order(strobe, MIN_AMPLITUDE).state
            rows.append({
                "kind": "planted", "case": case, "periods": k, "expected": truth["state"],
                "state": c.state, "detail": c.detail, "deciding_field": c.deciding_field,
                "agrees": c.state == truth["state"], "legacy_strobe_state": legacy,
                "amplitude": c.amplitude.amplitude, "amplitude_spread": c.amplitude.spread,
                "amplitude_planted": truth["amplitude"], "n": c.wavelength.n,
                "n_planted": truth["n"], "wavelength": c.wavelength.wavelength,
                **{f"{f}_{o}": getattr(c.fields[f], o) for f in c.fields
                   for o in ("half", "quarter", "static", "line", "line_eps")},
                **{f"{f}_state": c.fields[f].state for f in c.fields},
            })
            print({k2: rows[-1][k2] for k2 in ("case", "periods", "expected", "state",
                                               "deciding_field", "amplitude", "n")},
                  flush=True)
    return rows


def onset_synthetic(rng: np.random.Generator, trials: int = 200) -> dict:
    """Coverage of Γ_c ± err on A² = b + a (Γ − Γ_c)₊ with noisy amplitudes."""
    gamma = np.repeat(np.arange(2.0, 7.01, 0.5), 2)
    out = {}
    for gc_true in (3.3, 4.6):
        z = []
        for _ in range(trials):
            a_true = np.sqrt(0.002 + 0.03 * np.clip(gamma - gc_true, 0, None))
            spread = 0.02 + 0.05 * a_true
            amp = np.abs(a_true + spread * rng.standard_normal(gamma.size))
            f = fit_onset(gamma, amp, spread, replicates=200,
                          seed=int(rng.integers(1 << 30)))
            z.append((f.gamma_c - gc_true) / f.gamma_c_err)
        z = np.abs(np.array(z))
        out[str(gc_true)] = {"trials": trials, "within_1_err": float((z <= 1).mean()),
                             "within_2_err": float((z <= 2).mean())}
    return out


def equal_mean_square(rng: np.random.Generator, seeds: int = 6) -> list[dict]:
    """f/2 and f/4 patterns of equal mean square (a = 0.15 cm, √2 a) at n = 4 on the same
    noise (frozen within each period, rms σ, plus white 0.6 σ): their orders, and the ratio
    of the one-sided peak powers the old order used (the mirror bin left out)."""
    rows = []
    x = (np.arange(NX) + 0.5) * W / NX
    shape = np.cos(2 * np.pi * 4 * x / W)[None, :]
    for k in (28, 52, 108):
        t = np.arange(k * P) / P
        c = np.floor(t)
        f2 = 0.15 * np.where(c % 2 == 0, 1.0, -1.0)[:, None] * shape
        f4 = 0.15 * np.sqrt(2) * np.cos(np.pi * c / 2 + 0.4)[:, None] * shape
        q2, q4 = folded_spectrum(f2, t).power[3], folded_spectrum(f4, t).power[3]
        b = band_weights(k)
        rows.append({"periods": k, "sigma": 0.0, "seeds": 1,
                     "one_sided_peak_ratio": float(q4[k // 4] / q2[k // 2]),
                     "band_power_ratio": float((b @ q4)[k // 4] / (b @ q2)[k // 2]),
                     "order_f2": np.nan, "order_f4": np.nan, "order_ratio": np.nan})
        for sigma in (0.05, 0.15, 0.3):
            o2, o4 = [], []
            for _ in range(seeds):
                nz = sigma * noise("frozen", k, rng) + 0.6 * sigma * noise("white", k, rng)
                o2.append(field_order(folded_spectrum(f2 + nz, t)).half)
                o4.append(field_order(folded_spectrum(f4 + nz, t)).quarter)
            rows.append({"periods": k, "sigma": sigma, "seeds": seeds,
                         "one_sided_peak_ratio": np.nan, "band_power_ratio": np.nan,
                         "order_f2": float(np.mean(o2)), "order_f4": float(np.mean(o4)),
                         "order_ratio": float(np.mean(o4) / np.mean(o2))})
    return rows


def noise_amplitudes(rng: np.random.Generator, seeds: int = 20) -> list[dict]:
    """Amplitude left by pure noise (rms 0.3 cm) in each band, against the expected one
    of frozen noise, 0.41 √(c σ_ms) (tests/test_waves.py derives it)."""
    rows = []
    for k in FP_PERIODS:
        t = np.arange(k * P) / P
        _, bands, noise_bins = _band_masks(k)
        w = fold_weights(k)
        for nx in CAL_BINS:
            for model in ("frozen", "white"):
                amps = {b: [] for b in ("f/2", "f/4", "static")}
                for _ in range(seeds):
                    s = 0.3 * noise(model, k, rng, nx)
                    for b in amps:
                        amps[b].append(pattern_amplitude(s, t, b).amplitude)
                for b, a in amps.items():
                    c = 4.0 if b == "f/4" else 2.0
                    e = w[bands[b]].sum() * 0.09 * (1 - 1 / nx) / k
                    sig = e * np.sqrt(2 / ((nx - 1) * w[bands[b]].sum())
                                      + 2 / ((nx - 1) * w[noise_bins].sum()))
                    rows.append({"periods": k, "bins": nx, "model": model, "band": b,
                                 "seeds": seeds, "mean": float(np.mean(a)),
                                 "max": float(np.max(a)),
                                 "expected_mean_frozen": float(0.41 * np.sqrt(c * sig)),
                                 "bound_3sigma_frozen": float(np.sqrt(3 * c * sig)),
                                 "unsubtracted": float(np.sqrt(c * e))})
    return rows


# ---------------------------------------------------------------------------------------
# real runs
# ---------------------------------------------------------------------------------------

def real_fields(run_dir: Path) -> tuple[dict[str, np.ndarray], np.ndarray, dict]:
    """Fields of every snapshot (cached): s at each of QUANTILES, V_x, m, h."""
    params = json.loads((run_dir / "params.json").read_text())
    key = f"{run_dir.parent.name}_{run_dir.name}"
    cache = CACHE / f"{key}.npz"
    dump = run_dir / "dump.lammpstrj.gz"
    complete = dump.exists()
    if not complete:  # a run still going: read the dump written so far, cache nothing
        dump, cache = run_dir / "dump.part.gz", CACHE / f"{key}.partial.npz"
    if complete and cache.exists() and cache.stat().st_mtime > dump.stat().st_mtime:
        z = np.load(cache)
        return {n: z[n] for n in z.files if n != "t_over_T"}, z["t_over_T"], params
    rows: dict[str, list] = {"Vx": [], "m": [], "h": [], **{f"s{q}": [] for q in QUANTILES}}
    steps = []
    try:
        for fr in iter_frames(dump):
            fr = frame_to_lab(fr, params)
            f = binned_fields(fr.x, fr.y, fr.vx, fr.vy, fr.mass, params["W"], BIN_WIDTH)
            for q in QUANTILES:
                rows[f"s{q}"].append(binned_fields(
                    fr.x, fr.y, fr.vx, fr.vy, fr.mass, params["W"], BIN_WIDTH,
                    radius=fr.radius, surface_quantile=q)["s"])
            for n in ("Vx", "m", "h"):
                rows[n].append(f[n])
            steps.append(fr.step)
    except (EOFError, DumpError, OSError, zlib.error) as err:  # a dump being written
        print(f"{run_dir}: read stopped after {len(steps)} frames ({err})", flush=True)
    out = {n: np.array(v) for n, v in rows.items()}
    t = np.array(steps) / params["steps_per_period"]
    CACHE.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(cache, t_over_T=t, **out)
    return out, t, params


def real_runs(dirs: list[Path]) -> list[dict]:
    rows = []
    for d in dirs:
        t0 = time.perf_counter()
        raw, t, params = real_fields(d)
        steady = t >= TRANSIENT
        fields = {"s": raw[f"s{SURFACE_QUANTILE}"][steady], "Vx": raw["Vx"][steady],
                  "m": raw["m"][steady], "h": raw["h"][steady]}
        ts = t[steady]
        c = classify(fields, ts, params["W"], MIN_AMPLITUDE)
        label = f"{d.parent.name} Γ = {params['Gamma']:g}, f = {params['f']:g} Hz"
        png = RESULTS / f"waves_{d.parent.name}_G{params['Gamma']:g}_f{params['f']:g}.png"
        run_figure(fields, ts, params["W"], c, label, png)
        strobe = np.abs(np.mod(ts + 0.5 / P, 1.0)) < 1.0 / P
        legacy_h = wave_order(fields["h"][strobe], MIN_AMPLITUDE)
        legacy_vx = wave_order(fields["Vx"][strobe], 0.0)
        by_q = {}
        for q in QUANTILES:
            cq = classify({**fields, "s": raw[f"s{q}"][steady]}, ts, params["W"],
                          MIN_AMPLITUDE)
            by_q[q] = cq
        row = {
            "kind": "real", "case": str(d), "complete": (d / "summary.json").exists(),
            "Gamma": params["Gamma"], "f": params["f"],
            "seed": params["seed"], "periods": c.periods, "state": c.state,
            "detail": c.detail, "deciding_field": c.deciding_field, "band": c.band,
            "secondary": c.secondary,
            "amplitude": c.amplitude.amplitude, "amplitude_spread": c.amplitude.spread,
            "amplitude_blocks": c.amplitude.blocks,
            "amplitude_half": c.amplitude_half.amplitude,
            "amplitude_half_spread": c.amplitude_half.spread,
            "amplitude_quarter": c.amplitude_quarter.amplitude,
            "amplitude_quarter_spread": c.amplitude_quarter.spread,
            "n": c.wavelength.n, "wavelength": c.wavelength.wavelength,
            "wavelength_min": c.wavelength.wavelength_min,
            "wavelength_max": c.wavelength.wavelength_max,
            "wavelength_centroid": c.wavelength.wavelength_centroid,
            "legacy_strobe_h_state": legacy_h.state,
            "legacy_strobe_Vx_order_quarter": legacy_vx.order_quarter,
            "legacy_strobe_Vx_order_half": legacy_vx.order_half,
            **{f"{f}_{o}": getattr(c.fields[f], o) for f in c.fields
               for o in ("half", "quarter", "static", "line", "line_eps", "line_n",
                         "n_half", "n_quarter")},
            **{f"{f}_state": c.fields[f].state for f in c.fields},
            **{f"s_q{q}_state": by_q[q].state for q in QUANTILES},
            **{f"s_q{q}_amplitude": by_q[q].amplitude.amplitude for q in QUANTILES},
            **{f"s_q{q}_temporal_rms": float(np.std(np.diff(
                raw[f"s{q}"][steady] - raw[f"s{q}"][steady].mean(1, keepdims=True), axis=0)))
               for q in QUANTILES},
            "figure": str(png.relative_to(HERE.parent)),
        }
        rows.append(row)
        print({k: row[k] for k in ("case", "state", "deciding_field", "amplitude",
                                   "amplitude_spread", "n", "wavelength")},
              f"{time.perf_counter() - t0:.0f} s", flush=True)
    return rows


def _npz(d: Path) -> tuple[dict[str, np.ndarray], np.ndarray, float, float]:
    z = np.load(d / "fields.npz")
    x = z["x"]
    return ({n: z[n] for n in ("s", "Vx", "m", "h")}, z["t_over_T"],
            float(z["steady_start_over_T"]), float(x.size * (x[1] - x[0])))


def analysed_runs(dirs: list[Path]) -> list[dict]:
    """Runs analysed by analysis.pipeline (a folder with its fields.npz): every field's
    orders and the state, classified again from the steady snapshots."""
    rows = []
    for d in dirs:
        fields, t, start, width = _npz(d)
        steady = t >= start
        c = classify({n: v[steady] for n, v in fields.items()}, t[steady], width,
                     MIN_AMPLITUDE)
        rows.append({
            "kind": "analysed", "case": d.name, "periods": c.periods,
            "bins": fields["s"].shape[1], "state": c.state, "detail": c.detail,
            "deciding_field": c.deciding_field, "secondary": c.secondary,
            "band": c.band, "amplitude": c.amplitude.amplitude,
            "amplitude_half": c.amplitude_half.amplitude,
            "amplitude_quarter": c.amplitude_quarter.amplitude, "n": c.wavelength.n,
            "wave_threshold": wave_threshold(c.periods, fields["s"].shape[1]),
            **{f"{f}_{o}": getattr(c.fields[f], o) for f in c.fields
               for o in ("half", "quarter", "static", "line", "line_eps")},
            **{f"{f}_state": c.fields[f].state for f in c.fields}})
        print({k: rows[-1][k] for k in ("case", "state", "deciding_field", "amplitude")},
              flush=True)
    return rows


def roughness(dirs: list[Path]) -> list[dict]:
    """The frozen pile's own surface noise, as the static amplitude reads it: √2 × the rms
    over x of s − its x-mean at t = 0 (the relaxed pile, before any vibration), the largest
    single box mode's crest there, and the static-band amplitude over the steady part."""
    rows = []
    for d in dirs:
        fields, t, start, _ = _npz(d)
        s0 = fields["s"][0] - fields["s"][0].mean()
        modes = 2 * np.abs(np.fft.rfft(s0)[1:]) / s0.size
        steady = t >= start
        rows.append({"case": d.name, "t0": float(t[0]), "relaxed_rms": float(s0.std()),
                     "relaxed_amplitude": float(np.sqrt(2) * s0.std()),
                     "relaxed_largest_mode": float(modes.max()),
                     "steady_static_amplitude": pattern_amplitude(
                         fields["s"][steady], t[steady], "static").amplitude})
    return rows


def default_dirs() -> list[Path]:
    """This script's runs and the convergence runs, finished or (≥ 40 periods) running."""
    from bench.convergence import OUT as conv

    dirs = sorted((HERE / "out" / "waves").glob("main/seed*/G*_f*")) + sorted(
        conv.glob("main/seed*/G*_f*"))  # granwave.runs.RUN under each
    return [d for d in dirs if (d / SUMMARY).exists()
            or (d / "dump.part.gz").stat().st_size > 40e6]


def _table(rows: list[dict], cols: list[str] | None = None) -> str:
    frame = pd.DataFrame(rows)
    return (frame[cols] if cols else frame).to_markdown(index=False, floatfmt=".3g")


def markdown(cal: list[dict], proposed: dict, fp: list[dict], equal: list[dict],
             amps: list[dict], planted_rows: list[dict], onset: dict, real: list[dict],
             real_onset: dict, analysed: list[dict], rough: list[dict]) -> str:
    table = [{"periods": k, "bins": b, "wave": v[0], "static": v[1],
              "calibration_gives": proposed.get(f"{k},{b}")}
             for (k, b), v in THRESHOLDS.items()]
    lines = ["# Wave classifier validation (bench/waves_validation.py)", "",
             "Orders: 1 + a band's excess power (both mirror images of a line counted) over "
             "the noise power of one band width; the noise level of wavenumber n the mean "
             "power of its own noise bins, lines among them left out. "
             f"Lock ±{LOCK} cycles per period.", "",
             "## Thresholds (analysis.waves.THRESHOLDS)", "",
             "1.1 × the larger 0.999 quantile of the calibration models' (frozen, ar1) "
             "largest orders, rounded up to 0.5, non-increasing in K, non-decreasing in "
             "bins; a run takes the chord between the calibrated K of its band half-width "
             "h (the nearest below past them) and the calibrated bin count at or above its "
             "own.", "", _table(table), "",
             "### Calibration trials", "", _table(cal), "",
             "## False positives on noise", "",
             "wave_*: the line order (the strongest band-wide line with ε ≥ 2·BAND, any n); "
             "half/quarter_max: the f/2 and f/4 bands' largest orders; *_fp: fraction of "
             "trials at or above the threshold; fp_f2_or_f4, fp_other: fraction classified "
             "so.", "", _table(fp), "",
             "## f/2 and f/4 of equal mean square", "",
             "Without noise: the one-sided peak ratio (what the order used to see) and the "
             "band powers with both mirror images; with noise: mean orders over seeds.", "",
             _table(equal), "",
             "## Amplitude left by pure noise (rms 0.3 cm)", "",
             "expected_mean_frozen = 0.41 √(c σ_ms), bound_3sigma_frozen = √(3 c σ_ms) for "
             "frozen noise; white noise adds the bias of picking the largest of the "
             "period's phases; unsubtracted: the noise's own band amplitude √(c E).", "",
             _table(amps), "",
             "## Planted patterns", ""]
    cols = ["case", "periods", "expected", "state", "deciding_field", "legacy_strobe_state",
            "amplitude", "amplitude_spread", "amplitude_planted", "n", "n_planted",
            "s_line", "s_line_eps", "Vx_line", "Vx_line_eps"]
    lines += [_table(planted_rows, cols), "",
              "## Onset fit on synthetic curves (coverage of Γ_c ± err)", "",
              "```", json.dumps(onset, indent=1), "```", ""]
    if rough:
        lines += ["## The frozen pile's surface noise (roughness floor)", "",
                  "relaxed_*: s at t = 0 (the relaxed pile); steady_static_amplitude: the "
                  "static band's amplitude over the steady part.", "", _table(rough), ""]
    if analysed:
        lines += ["## Analysed runs (fields.npz of analysis.pipeline, steady part)", "",
                  _table(analysed), ""]
    if real:
        cols = ["Gamma", "seed", "complete", "periods", "state", "detail", "deciding_field", "band",
                "secondary", "amplitude", "amplitude_spread", "amplitude_half",
                "amplitude_quarter", "n", "wavelength", "wavelength_min",
                "wavelength_max", "s_half", "s_quarter", "Vx_half", "Vx_quarter", "s_line",
                "s_line_eps", "s_static", "s_state", "Vx_line",
                "Vx_line_eps", "Vx_static", "Vx_state", "m_line", "m_line_eps", "m_state",
                "h_line", "h_line_eps", "h_state",
                "legacy_strobe_h_state", "legacy_strobe_Vx_order_quarter"]
        lines += ["## Real runs (steady part: after the first "
                  f"{TRANSIENT} periods)", "", _table(real, cols), "",
                  "Surface quantile: amplitude and frame-to-frame rms of s", "",
                  _table(real, ["Gamma", "seed"] + [c for c in real[0]
                                                    if c.startswith(("s_q0", "s_q1"))]), "",
                  "Onset fits on the real runs", "", "```",
                  json.dumps(real_onset, indent=1), "```", ""]
    return "\n".join(lines)


def _option(argv: list[str], name: str, default: int) -> int:
    return int(argv[argv.index(name) + 1]) if name in argv else default


def _cached(path: Path, reuse: bool, compute):
    if reuse and path.exists():  # the same seed, trials and code
        return json.loads(path.read_text())
    out = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out))
    return out


def main(argv: list[str]) -> None:
    """``--trials N`` (false positives, default 1000), ``--cal-trials N`` (calibration,
    2000), ``--reuse-noise`` (both from bench/out/waves when there), ``--fields DIR ...``
    (folders analysed by analysis.pipeline: roughness and states from their fields.npz),
    else run folders (dumps) as before. ``--smoke [--out DIR]``: the same code with a
    handful of trials and no real runs, into DIR or a fresh temporary folder."""
    global RESULTS
    smoke = "--smoke" in argv
    if smoke or "--out" in argv:
        RESULTS = (Path(argv[argv.index("--out") + 1]) if "--out" in argv
                   else Path(tempfile.mkdtemp(prefix="granwave_smoke_")))
        argv = [a for i, a in enumerate(argv) if a not in ("--smoke", "--out")
                and (i == 0 or argv[i - 1] != "--out")]
    RESULTS.mkdir(parents=True, exist_ok=True)
    trials = _option(argv, "--trials", 10 if smoke else 1000)
    cal_trials = _option(argv, "--cal-trials", 10 if smoke else 2000)
    reuse = "--reuse-noise" in argv
    fields_at = argv.index("--fields") + 1 if "--fields" in argv else len(argv)
    analysed_dirs = [Path(a) for a in argv[fields_at:] if not a.startswith("--")]
    dirs = [Path(a) for i, a in enumerate(argv[:fields_at]) if not a.startswith("--")
            and not a.isdigit() and argv[i - 1] not in ("--trials", "--cal-trials")]
    out = RESULTS / "out" if smoke else HERE / "out" / "waves"
    # one generator per part, so that a reused part leaves the others as they were
    cal = _cached(out / f"calibration_{cal_trials}.json", reuse,
                  lambda: dict(zip(("rows", "proposed"), calibrate(cal_trials, 20261213),
                                   strict=True)))
    differ = {k: v for k, v in cal["proposed"].items()
              if tuple(v) != THRESHOLDS[tuple(int(p) for p in k.split(","))]}
    if differ:
        print(f"THRESHOLDS differ from the calibration: {differ}", flush=True)
    fp = _cached(out / f"false_positives_{trials}.json", reuse,
                 lambda: false_positives(trials, np.random.default_rng(20261214)))
    rng = np.random.default_rng(20261215)
    equal = equal_mean_square(rng, seeds=1 if smoke else 6)
    amps = noise_amplitudes(rng, seeds=2 if smoke else 20)
    planted_rows = planted_cases(rng)
    onset = onset_synthetic(rng, trials=10 if smoke else 200)
    print(onset, flush=True)
    analysed = analysed_runs(analysed_dirs)
    rough = roughness(analysed_dirs)
    real = real_runs(dirs or ([] if analysed_dirs or smoke else default_dirs()))
    real_onset = {}
    if real:
        tab = pd.DataFrame(real)
        for band in ("half", "quarter"):
            g = tab["Gamma"].to_numpy()
            amp = tab[f"amplitude_{band}"].to_numpy()
            spr = tab[f"amplitude_{band}_spread"].to_numpy()
            blocks = tab["amplitude_blocks"].to_numpy(float)
            try:  # σ(A) = spread/√blocks, as analysis.sweep.onsets fits
                fit = fit_onset(g, amp, spr, blocks=blocks)
                real_onset[band] = fit.__dict__
            except ValueError as err:
                fit, real_onset[band] = None, str(err)
            onset_figure(g, amp, spr, fit, f"surface {band}-band amplitude, f = 10 Hz",
                         RESULTS / f"waves_onset_{band}.png", blocks)
    pd.DataFrame(planted_rows + real + analysed).to_csv(RESULTS / "waves_validation.csv",
                                                        index=False)
    (RESULTS / "waves_validation.json").write_text(json.dumps({
        "thresholds": {f"{k},{b}": v for (k, b), v in THRESHOLDS.items()},
        "lock": LOCK, "calibration": cal, "false_positives": fp,
        "equal_mean_square": equal, "noise_amplitudes": amps,
        "planted": planted_rows, "onset_synthetic": onset, "roughness": rough,
        "analysed": analysed, "real": real, "real_onset": real_onset},
        indent=1, default=float))
    (RESULTS / "waves_validation.md").write_text(
        markdown(cal["rows"], cal["proposed"], fp, equal, amps, planted_rows, onset, real,
                 real_onset, analysed, rough))


if __name__ == "__main__":
    main(sys.argv[1:])
