"""The sweep level: the per-run observables gathered into tables (:func:`aggregate`, one
row per run, the correlation table, the mean and spread over seeds: :func:`ensemble`), and
the wave measurements across runs: the onset Γ per frequency and branch, and the dispersion
relation λ / H against f √(H/g).

Onset: :func:`analysis.onset.fit_onset` on the surface pattern's amplitude in a band
(f/2: ``wave_amplitude_half``, f/4: ``wave_amplitude_quarter``, with their spreads over
4-period blocks) against Γ, every run (and seed) a point. The supercritical law holds near
onset only, so the fit takes the Γ up to the one where that band's mean amplitude peaks
(beyond it the pattern saturates or gives way to the next state). Runs in the other wave
state are left out unless they name this band as their secondary: a strong f/2 pattern
leaks power into the f/4 band, whose amplitude would then grow from the f/2 onset on (on
the phase profile's first run this placed the f/4 "onset" at f = 10 Hz at Γ = 1.9,
where every run was f/2). The fit needs a run showing the band (as its state or its
secondary) and goes up to the amplitude peak among those. Each A's error is its spread
over n blocks over √n (``wave_amplitude_blocks``); a flat-layer run without a usable
spread keeps the median error of the fitted runs not showing the band. Beside it, the
state boundary as the Γ grid brackets it: the lowest Γ where most classified runs show
the band, the sampled Γ below it, and their midpoint (± half the gap): model-free, and
the only measure of an f/2 → f/4 change, which is no onset from a flat layer. A fitted
Γ_c is reported only where it lies within 2 errors of that bracket on both sides and at
least 3 fitted runs above it show the band; its error is the largest of the bootstrap's
and the scatter between per-seed fits and between branches whose brackets agree.
Otherwise the row keeps the fit (``fit_gamma_c``) and says why not (:func:`onsets`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.fields import FIELD_NAMES
from analysis.onset import OnsetFit, amplitude_sigma, fit_onset
from analysis.tau_steps import tau_steps
from analysis.waves import BLOCK_PERIODS
from granwave.formats import read_json

#: Band → (amplitude column, spread column) of the aggregate table.
BANDS = {"f/2": ("wave_amplitude_half", "wave_amplitude_half_spread"),
         "f/4": ("wave_amplitude_quarter", "wave_amplitude_quarter_spread")}
#: The lowest box mode n whose λ = W/n the dispersion relation trusts: W/(n ± ½) is then
#: within ±20 %; n = 1, 2 are the box's longest modes (e.g. the kinks of a period-doubled
#: layer), whose λ the box sets.
MIN_RESOLVED_MODE = 3
#: Beside r in the correlation table: r(V_x) at the best t_a delay and at 0.25 T after
#: the source's t_a (the U peak), and the coherence of the V_x pattern (its f/2 line order).
CORRELATION_TIMING = ("r_Vx_delay_best_over_T", "r_Vx_delay_best", "r_delay_quarter_over_T",
                      "r_Vx_delay_quarter", "wave_Vx_order_half")
#: Columns of the onset table.
ONSET_COLUMNS = ("system", "branch", "f", "band", "gamma_c", "gamma_c_err", "bracketed",
                 "points", "gamma_max", "slope", "background", "state_from", "state_below",
                 "state_gamma", "reason", "fit_gamma_c", "fit_gamma_c_err", "error_from",
                 "err_bootstrap", "err_seeds", "err_branches", "state_runs", "chi2_red",
                 "floored")
#: Errors by which a fitted Γ_c may lie outside the grid's bracket of the state boundary
#: [state_below, state_from] and still be reported.
BRACKET_SIGMAS = 2.0
#: Fitted runs showing the band above Γ_c (up to the fit's top Γ) an onset rests on.
MIN_STATE_RUNS = 3


def _branch(table: pd.DataFrame) -> pd.DataFrame:
    return table if "branch" in table else table.assign(branch="independent")


def band_runs(runs: pd.DataFrame, band: str) -> pd.DataFrame:
    """The runs whose ``band`` amplitude measures that band's pattern: all but those in
    the other wave state without ``band`` as their secondary."""
    if "wave_state" not in runs:
        return runs
    other = next(b for b in BANDS if b != band)
    return runs[(runs["wave_state"] != other) | _shows(runs, band)]


def _shows(runs: pd.DataFrame, band: str) -> pd.Series:
    """Per run: in the ``band`` state, or naming it as the secondary."""
    if "wave_state" not in runs:
        return pd.Series(False, index=runs.index)
    secondary = runs["wave_secondary"] if "wave_secondary" in runs else ""
    return (runs["wave_state"] == band) | (secondary == band)


def _classified(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs with a wave state (not undetermined): only they place a boundary."""
    if "wave_state" not in runs:
        return runs.iloc[:0]
    state = runs["wave_state"]
    return runs[state.notna() & (state != "undetermined")]


def state_bracket(runs: pd.DataFrame, band: str) -> tuple[float, float, float]:
    """(lowest Γ where most classified runs show ``band``, the largest Γ below it where
    most do not, their midpoint): the state boundary as the grid places it, NaN where it
    does not. Undetermined runs place nothing."""
    runs = _classified(runs)
    shown = _shows(runs, band).groupby(runs["Gamma"]).mean()
    inside = shown.index[shown > 0.5]
    if not len(inside):
        return np.nan, np.nan, np.nan
    first = float(inside.min())
    below = shown.index[shown.index < first]
    if not len(below):
        return first, np.nan, np.nan
    return first, float(below.max()), 0.5 * (first + float(below.max()))


def amplitude_blocks(runs: pd.DataFrame) -> np.ndarray | None:
    """Blocks behind each run's amplitude spread (all bands share the run's window):
    ``wave_amplitude_blocks``, else the steady periods over BLOCK_PERIODS, else unknown."""
    if "wave_amplitude_blocks" in runs:
        return runs["wave_amplitude_blocks"].to_numpy(float)
    if "wave_periods" in runs:
        return (runs["wave_periods"].to_numpy(float) // BLOCK_PERIODS).astype(float)
    return None


def _onset_fit(g: pd.DataFrame, band: str, peak: float, replicates: int = 400) -> OnsetFit:
    """:func:`fit_onset` of ``band`` on the runs ``g`` up to Γ = ``peak``, σ(A) =
    spread/√blocks; a flat-layer run without a usable spread gets the median σ(A) of the
    fitted runs not showing the band (the noise of a layer without the pattern), else
    fit_onset's own floor."""
    col, err = BANDS[band]
    near = g[g["Gamma"] <= peak]
    sigma = amplitude_sigma(near[err].to_numpy(float), amplitude_blocks(near))
    quiet = sigma[~_shows(near, band).to_numpy(bool) & np.isfinite(sigma) & (sigma > 0)]
    floor = float(np.median(quiet)) if quiet.size else None
    return fit_onset(g["Gamma"], g[col], g[err], gamma_max=peak, replicates=replicates,
                     blocks=amplitude_blocks(g), floor=floor)


def _seed_scatter(g: pd.DataFrame, band: str, peak: float) -> float:
    """Standard deviation of Γ_c between per-seed fits (NaN with fewer than two)."""
    if "seed" not in g or g["seed"].nunique() < 2:
        return np.nan
    each = []
    for _, s in g.groupby("seed"):
        try:
            each.append(_onset_fit(s, band, peak, replicates=0).gamma_c)
        except ValueError:
            continue
    return float(np.std(each, ddof=1)) if len(each) >= 2 else np.nan


def _band_fit(runs: pd.DataFrame, system: str, branch: str, f: float,
              band: str) -> dict[str, Any]:
    """One branch's onset fit of ``band``: ``{"row": the onset row so far, "fit": the
    :func:`_onset_fit` or None}``, with the reason in the row where there is no fit."""
    col = BANDS[band][0]
    first, below, mid = state_bracket(runs, band)
    row = {"system": system, "branch": branch, "f": f, "band": band,
           "gamma_c": np.nan, "gamma_c_err": np.nan, "bracketed": False,
           "points": 0, "gamma_max": np.nan, "slope": np.nan,
           "background": np.nan, "state_from": first, "state_below": below,
           "state_gamma": mid, "reason": "", "fit_gamma_c": np.nan,
           "fit_gamma_c_err": np.nan, "error_from": "", "err_bootstrap": np.nan,
           "err_seeds": np.nan, "err_branches": np.nan, "state_runs": 0,
           "chi2_red": np.nan, "floored": 0}
    entry: dict[str, Any] = {"row": row, "fit": None}
    if col not in runs or not np.isfinite(runs[col]).any():
        row["reason"] = "no wave amplitudes (runs undetermined)"
        return entry
    g = band_runs(runs, band)
    shows = _shows(g, band)
    peaks = g[shows].groupby("Gamma")[col].mean().dropna()
    if not len(peaks):
        row["reason"] = (f"no {band} amplitude among the runs in the {band} state"
                         if shows.any() else f"no run in the {band} state")
        return entry
    peak = float(peaks.idxmax())
    row["gamma_max"] = peak
    try:
        fit = _onset_fit(g, band, peak)
    except ValueError as exc:
        row["reason"] = str(exc)
        return entry
    entry["fit"] = fit
    above = (g["Gamma"] > fit.gamma_c) & (g["Gamma"] <= peak) & shows
    row.update({"fit_gamma_c": fit.gamma_c, "fit_gamma_c_err": fit.gamma_c_err,
                "err_bootstrap": fit.gamma_c_err,
                "err_seeds": _seed_scatter(g, band, peak), "points": fit.points,
                "slope": fit.slope, "background": fit.background,
                "state_runs": int(above.sum()), "chi2_red": fit.chi2_red,
                "floored": fit.floored})
    return entry


def _branch_scatter(entries: list[dict[str, Any]]) -> None:
    """Set ``err_branches`` of every fitted row to the scatter of the fits of the branches
    whose grid brackets agree (same system, f, band and bracket; two or more)."""
    groups: dict[tuple, list[dict]] = {}
    for e in entries:
        r = e["row"]
        if e["fit"] is not None:
            key = (r["system"], r["f"], r["band"], r["state_from"], r["state_below"])
            groups.setdefault(tuple(None if isinstance(k, float) and np.isnan(k) else k
                                    for k in key), []).append(r)
    for rows in groups.values():
        if len(rows) >= 2:
            spread = float(np.std([r["fit_gamma_c"] for r in rows], ddof=1))
            for r in rows:
                r["err_branches"] = spread


def _decide(row: dict[str, Any], fit: OnsetFit) -> None:
    """Take the largest of the row's three errors and report Γ_c, or say why not."""
    errors = {"bootstrap": row["err_bootstrap"], "seeds": row["err_seeds"],
              "branches": row["err_branches"]}
    source = max((k for k in errors if np.isfinite(errors[k])),
                 key=lambda k: errors[k], default="")
    err = errors[source] if source else np.nan
    row["fit_gamma_c_err"], row["error_from"] = err, source
    reasons = _onset_refusals(row, fit.gamma_c, err)
    if reasons:
        row["reason"] = "; ".join(reasons)
    else:
        row.update({"gamma_c": fit.gamma_c, "gamma_c_err": err,
                    "bracketed": fit.bracketed,
                    "reason": "" if fit.bracketed else
                    "onset at the edge of the sampled Γ: a bound"})


def onsets(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (system, branch, f, band): the fitted Γ_c ± its error, or NaN with the
    reason where the sweep cannot place it; and the state boundary as the Γ grid
    brackets it (:func:`state_bracket`).

    The error is the largest of the bootstrap's, the scatter between per-seed fits and
    that between the branches of the same (system, f, band) whose grid brackets agree (the
    grid sees no hysteresis there, so their fits measure one onset); ``error_from`` names
    it. Γ_c is reported only where it lies within :data:`BRACKET_SIGMAS` errors of the
    grid's bracket [``state_below``, ``state_from``] and at least :data:`MIN_STATE_RUNS`
    fitted runs above it show the band; else ``fit_gamma_c`` keeps the fit and ``reason``
    says why not, naming the numbers."""
    entries = [_band_fit(runs, system, branch, f, band)
               for (system, branch, f), runs in _branch(table).groupby(["system", "branch", "f"])
               for band in BANDS]
    _branch_scatter(entries)
    for e in entries:
        if e["fit"] is not None:
            _decide(e["row"], e["fit"])
    return pd.DataFrame([e["row"] for e in entries], columns=list(ONSET_COLUMNS))


def _onset_refusals(row: dict, gc: float, err: float) -> list[str]:
    """Why a fitted Γ_c ± err is no onset of ``row``'s band: outside the grid's bracket
    by more than BRACKET_SIGMAS errors on either side, or too few runs in the state
    above it (empty: it is one)."""
    band, first, below = row["band"], row["state_from"], row["state_below"]
    fitted = f"fitted Γ_c = {gc:.3f} ± {err:.3f}"
    bracket = f"the grid's bracket [{below:g}, {first:g}]"
    why = []
    if not np.isfinite(first):
        why.append(f"{fitted}, but at no Γ do most runs show {band}: no bracket to check")
    if np.isfinite(below) and gc + BRACKET_SIGMAS * err < below:
        why.append(f"{fitted} lies {(below - gc) / err:.1f}σ below Γ = {below:g}, where "
                   f"most runs are not {band} yet ({bracket}): a growing background, not "
                   "this state's onset")
    if np.isfinite(first) and gc - BRACKET_SIGMAS * err > first:
        why.append(f"{fitted} lies {(gc - first) / err:.1f}σ above Γ = {first:g}, where "
                   f"most runs are {band} already ({bracket}): not this state's onset")
    if row["state_runs"] < MIN_STATE_RUNS:
        why.append(f"{row['state_runs']} fitted run(s) show {band} above the {fitted} "
                   f"(up to Γ = {row['gamma_max']:g}); an onset needs {MIN_STATE_RUNS}")
    return why


def dispersion(table: pd.DataFrame, gravity: float) -> pd.DataFrame:
    """λ / H against the dimensionless frequency f √(H/g) of every run in a wave state
    (f/2 or f/4), H the layer depth (the relaxed pile's mean surface), with λ's range and
    whether the box resolves it (``resolved``: n ≥ :data:`MIN_RESOLVED_MODE`)."""
    t = _branch(table)
    if "wave_wavelength" not in t:
        return pd.DataFrame(columns=["system", "branch", "seed", "f", "Gamma", "wave_state",
                                     "H", "f_H", "lambda_over_H", "lambda_min_over_H",
                                     "lambda_max_over_H", "n", "resolved"])
    w = t[t["wave_state"].isin(["f/2", "f/4"])].copy()
    w["H"] = w["layer_depth"]
    w["f_H"] = w["f"] * np.sqrt(w["H"] / gravity)
    for out, col in (("lambda_over_H", "wave_wavelength"),
                     ("lambda_min_over_H", "wave_wavelength_min"),
                     ("lambda_max_over_H", "wave_wavelength_max")):
        w[out] = w[col] / w["H"]
    w["n"] = w["wave_n"] if "wave_n" in w else np.nan
    # unknown n (an older table): not flagged as a box mode
    w["resolved"] = ~(w["n"] < MIN_RESOLVED_MODE)
    return w[["system", "branch", "seed", "f", "Gamma", "wave_state", "H", "f_H",
              "lambda_over_H", "lambda_min_over_H", "lambda_max_over_H", "n", "resolved"]]


#: Per-run scalars whose mean and spread over seeds the ensemble table reports (the mean
#: of ``tau_ill_conditioned``: the fraction of seeds whose τ is flagged).
ENSEMBLE_COLUMNS = ("tau_over_T", "tau_decay_over_T", "tau_ill_conditioned",
                    "tau_floor_over_T", "peak_U", "collision_velocity",
                    "wave_amplitude", "wave_amplitude_half", "wave_amplitude_quarter",
                    "wave_wavelength", "transient_over_T", *(f"r_{n}" for n in FIELD_NAMES),
                    # runs with vibrate.contact_forces only (observable ContactRate)
                    *(f"contact_{w}_{q}" for w in ("decay", "flight")
                      for q in ("z", "k_per_T", "rate_per_T")))


def ensemble(table: pd.DataFrame) -> pd.DataFrame:
    """Mean, standard deviation and standard error over seeds of each (system, f, Γ)."""
    cols = [c for c in ENSEMBLE_COLUMNS if c in table]
    if "branch" not in table:
        table = table.assign(branch="independent")
    groups = table.groupby(["system", "branch", "f", "Gamma"])
    out = groups[cols].agg(["mean", "std", "count"])
    out.columns = [f"{c}_{stat}" for c, stat in out.columns]
    for c in cols:
        out[f"{c}_sem"] = out[f"{c}_std"] / np.sqrt(out[f"{c}_count"])
    out["seeds"] = groups["seed"].nunique()
    out["wave_states"] = groups["wave_state"].agg(lambda s: "/".join(sorted(set(s))))
    return out.reset_index()


def aggregate(obs_files: list[Path], out_csv: Path, corr_csv: Path,
              ensemble_csv: Path, onset_csv: Path | None = None,
              dispersion_csv: Path | None = None,
              steps_csv: Path | None = None) -> pd.DataFrame:
    """One row per run (``out_csv``, with the r sensitivity columns ``r_<field>_a1`` …),
    the Γ × field correlation table (``corr_csv``, with :data:`CORRELATION_TIMING` beside
    it), the mean and spread over seeds
    (``ensemble_csv``), and the wave onsets (:func:`onsets`) and dispersion
    (:func:`dispersion`), and the seed-by-seed steps of τ between neighbouring Γ
    (:func:`analysis.tau_steps.tau_steps`).

    Parameters
    ----------
    obs_files : list of pathlib.Path
        The runs' observables.json (:func:`analysis.pipeline.analyse_run`).
    out_csv, corr_csv, ensemble_csv : pathlib.Path
        Where the three tables go.
    onset_csv, dispersion_csv, steps_csv : pathlib.Path, optional
        Where the onset, dispersion and τ-step tables go; not written if omitted.

    Returns
    -------
    pandas.DataFrame
        The per-run table (``out_csv``'s rows).
    """
    table = pd.DataFrame([read_json(p) for p in obs_files])
    table = table.sort_values(["system", "branch", "seed", "f", "Gamma"]).reset_index(drop=True)
    table.to_csv(out_csv, index=False)
    cols = [f"r_{n}" for n in FIELD_NAMES] + [f"r_{n}_std" for n in FIELD_NAMES]
    cols += [c for c in CORRELATION_TIMING if c in table]
    corr = table.loc[table["n_correlation_collisions"] > 0,
                     ["system", "branch", "seed", "f", "Gamma", "transient_over_T",
                      "n_correlation_collisions", *cols]]
    corr.to_csv(corr_csv, index=False)
    ensemble(table).to_csv(ensemble_csv, index=False)
    if onset_csv is not None:
        onsets(table).to_csv(onset_csv, index=False)
    if dispersion_csv is not None:
        dispersion(table, float(table["gravity"].iloc[0])).to_csv(dispersion_csv, index=False)
    if steps_csv is not None:
        tau_steps(table).to_csv(steps_csv, index=False)
    return table
