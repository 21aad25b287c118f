"""Validation of the wave classifier, amplitude, wavelength and onset fit (issue 10).

    PYTHONPATH=. .venv/bin/python bench/waves_validation.py [--trials N] [--reuse-noise]
        [run_dir ...]

1. False positives: the largest orders of noise-only fields (several noise models) over
   many trials, at K = 28 and 108 periods, 40 samples per period, 40 bins.
2. Planted patterns: f/2 and f/4 with noise, drifting, phase-slipping, an f/4 whose
   switches follow landings at a phase that drifts through the period; noise; a static
   pattern. Expected state against found, amplitude and λ against planted.
3. Onset fit on synthetic A(Γ) curves: coverage of the stated uncertainty.
4. Real runs (given on the command line, or found under bench/out/waves and the
   convergence runs): fields from every snapshot after TRANSIENT periods, classified,
   one figure per run, and the surface quantile's effect on the amplitude.

Writes bench/results/waves_validation.{csv,json,md} and bench/results/waves_*.png.
"""

from __future__ import annotations

import json
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.fields import binned_fields  # noqa: E402
from analysis.frames import frame_to_lab  # noqa: E402
from analysis.onset import fit_onset  # noqa: E402
from analysis.readers import DumpError, iter_frames  # noqa: E402
from analysis.wave_figures import onset_figure, run_figure  # noqa: E402
from analysis.waves import (  # noqa: E402
    LOCK,
    STATIC_SIGNIFICANCE,
    WAVE_SIGNIFICANCE,
    classify,
    field_order,
    folded_spectrum,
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

def noise(model: str, k: int, rng: np.random.Generator) -> np.ndarray:
    """Noise-only field [t, x] of ``k`` periods (unit scale)."""
    n = k * P
    if model == "white":
        return rng.standard_normal((n, NX))
    if model == "frozen":  # fresh each period, constant within it (a pile in flight)
        return np.repeat(rng.standard_normal((k, NX)), P, axis=0)
    if model in ("ar1", "slow"):  # AR(1), correlation time 1 or 10 periods
        a = np.exp(-1.0 / (P * (1 if model == "ar1" else 10)))
        z = rng.standard_normal((n, NX)) * np.sqrt(1 - a * a)
        out = np.empty_like(z)
        out[0] = rng.standard_normal(NX)
        for i in range(1, n):
            out[i] = a * out[i - 1] + z[i]
        return out
    if model == "bursts":  # level modulated by the bounce: large just after each landing
        ph = (np.arange(n) % P) / P
        return rng.standard_normal((n, NX)) * (0.2 + 3 * np.exp(-ph / 0.1))[:, None]
    x = (np.arange(NX) + 0.5) * W / NX
    if model == "static+frozen":
        return noise("frozen", k, rng) + 3.0 * np.cos(2 * np.pi * 3 * x / W)[None, :]
    if model == "harmonic+frozen":  # a T-periodic pattern (flips within each period)
        ph = (np.arange(n) % P) / P
        return noise("frozen", k, rng) + 3.0 * np.outer(np.cos(2 * np.pi * ph),
                                                        np.cos(2 * np.pi * 3 * x / W))
    raise ValueError(model)


NOISE_MODELS = ("white", "frozen", "ar1", "bursts", "slow", "static+frozen", "harmonic+frozen")


def false_positives(trials: int, rng: np.random.Generator) -> list[dict]:
    rows = []
    for k in (28, 108):
        t = np.arange(k * P) / P
        for model in NOISE_MODELS:
            o = [field_order(folded_spectrum(noise(model, k, rng), t)) for _ in range(trials)]
            wave = np.array([e.line for e in o])
            static = np.array([e.static for e in o])
            states = np.array([e.state for e in o])
            rows.append({
                "periods": k, "model": model, "trials": trials,
                "wave_q999": float(np.quantile(wave, 0.999)), "wave_max": float(wave.max()),
                "wave_fp": float((wave >= WAVE_SIGNIFICANCE).mean()),
                "static_q999": float(np.quantile(static, 0.999)),
                "static_max": float(static.max()),
                "static_fp": float((static >= STATIC_SIGNIFICANCE).mean()),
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


def default_dirs() -> list[Path]:
    """This script's runs and the convergence runs, finished or (≥ 40 periods) running."""
    from bench.convergence import OUT as conv

    dirs = sorted((HERE / "out" / "waves").glob("main/seed*/G*_f*")) + sorted(
        conv.glob("main/seed*/G*_f*"))  # granwave.runs.RUN under each
    return [d for d in dirs if (d / SUMMARY).exists()
            or (d / "dump.part.gz").stat().st_size > 40e6]


def markdown(fp: list[dict], planted_rows: list[dict], onset: dict, real: list[dict],
             real_onset: dict) -> str:
    lines = ["# Wave classifier validation (bench/waves_validation.py)", "",
             f"Thresholds: wave {WAVE_SIGNIFICANCE}, static {STATIC_SIGNIFICANCE}, "
             f"lock ±{LOCK} cycles per period.", "", "## False positives on noise", "",
             "wave_*: the line order (the strongest band-wide line with ε ≥ 2·BAND, any n); "
             "fp_*: fraction of trials classified f/2 or f/4, and other.", "",
             pd.DataFrame(fp).to_markdown(index=False, floatfmt=".3g"), "",
             "## Planted patterns", ""]
    cols = ["case", "periods", "expected", "state", "deciding_field", "legacy_strobe_state",
            "amplitude", "amplitude_spread", "amplitude_planted", "n", "n_planted",
            "s_line", "s_line_eps", "Vx_line", "Vx_line_eps"]
    lines += [pd.DataFrame(planted_rows)[cols].to_markdown(index=False, floatfmt=".3g"), "",
              "## Onset fit on synthetic curves (coverage of Γ_c ± err)", "",
              "```", json.dumps(onset, indent=1), "```", ""]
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
                  f"{TRANSIENT} periods)", "",
                  pd.DataFrame(real)[cols].to_markdown(index=False, floatfmt=".3g"), "",
                  "Surface quantile: amplitude and frame-to-frame rms of s", "",
                  pd.DataFrame(real)[["Gamma", "seed"] + [c for c in real[0]
                                                          if c.startswith(("s_q0", "s_q1"))]
                                     ].to_markdown(index=False, floatfmt=".3g"), "",
                  "Onset fits on the real runs", "", "```",
                  json.dumps(real_onset, indent=1), "```", ""]
    return "\n".join(lines)


def main(argv: list[str]) -> None:
    rng = np.random.default_rng(20261213)
    RESULTS.mkdir(parents=True, exist_ok=True)
    trials = int(argv[argv.index("--trials") + 1]) if "--trials" in argv else 1000
    dirs = [Path(a) for a in argv if not a.startswith("--") and not a.isdigit()]
    if "--reuse-noise" not in argv:
        rng = np.random.default_rng(20261213)
    noise_cache = HERE / "out" / "waves" / f"false_positives_{trials}.json"
    if "--reuse-noise" in argv and noise_cache.exists():  # the same seed, trials and code
        fp = json.loads(noise_cache.read_text())
    else:
        fp = false_positives(trials, rng)
        noise_cache.parent.mkdir(parents=True, exist_ok=True)
        noise_cache.write_text(json.dumps(fp))
    planted_rows = planted_cases(rng)
    onset = onset_synthetic(rng)
    print(onset, flush=True)
    real = real_runs(dirs or default_dirs())
    real_onset = {}
    if real:
        tab = pd.DataFrame(real)
        for band in ("half", "quarter"):
            g = tab["Gamma"].to_numpy()
            amp = tab[f"amplitude_{band}"].to_numpy()
            spr = tab[f"amplitude_{band}_spread"].to_numpy()
            try:
                fit = fit_onset(g, amp, spr)
                real_onset[band] = fit.__dict__
            except ValueError as err:
                fit, real_onset[band] = None, str(err)
            onset_figure(g, amp, spr, fit, f"surface {band}-band amplitude, f = 10 Hz",
                         RESULTS / f"waves_onset_{band}.png")
    pd.DataFrame(planted_rows + real).to_csv(RESULTS / "waves_validation.csv", index=False)
    (RESULTS / "waves_validation.json").write_text(json.dumps({
        "thresholds": {"wave": WAVE_SIGNIFICANCE, "static": STATIC_SIGNIFICANCE,
                       "lock": LOCK},
        "false_positives": fp, "planted": planted_rows, "onset_synthetic": onset,
        "real": real, "real_onset": real_onset}, indent=1, default=float))
    (RESULTS / "waves_validation.md").write_text(
        markdown(fp, planted_rows, onset, real, real_onset))


if __name__ == "__main__":
    main(sys.argv[1:])
