"""Per-run and sweep-level analysis entry points called by the Snakefile.

Choices (documented once, here):

- Landings come from p(t) (:func:`analysis.events.collisions`): force peaks above
  (1 + Γ) M g that follow a flight (p ≤ ε M g, :data:`analysis.events.FLIGHT_FRACTION`);
  the start is the last flight sample before the peak.
- The steady part: ``analysis.transient`` periods from the config, or ("auto") the latest
  MSER truncation point (:mod:`analysis.steady`) of four indicators: the mean U per period
  (``U_mean``), U at each landing's start (``U_before``), each force peak's phase in the
  period (``phase``) and the per-period mean of the rms of the V_x(x) pattern (``wave``).
  Every observable below uses the collisions starting and the snapshots taken after it;
  a run with no steady part (too short, never settling) gets NaN and ``steady_reason``.
- t_b, "just before" a collision: the last snapshot at or before its start. t_a, "just
  after": the first snapshot at or after the peak of U(t) that follows it. The r table is
  also computed with t_a one and two snapshots later and t_b one and two earlier
  (``r_table.csv``; ``r_<field>_a1`` … ``_b2`` in observables.json).
- U_a(t): each segment runs from a U peak to the next landing's start (lengths vary; the
  table says how many segments reach each lag). τ is the source's half-life of U_a over the
  lags that at least half of the segments reach; where U_a stays above 1/2 there, τ is
  censored (NaN, ``tau_censored``, ``tau_lower_bound_over_T`` that span). ``tau_floor`` is
  the half-life of (U_a − floor)/(1 − floor), floor = U just before the next impact, per
  segment then averaged: it exists for every run with two steady landings.
- The collision velocity is the landing layer's (the disks within two mean diameters of
  the lowest disk of their x bin) mean v_y at the snapshot before the start, carried to
  the start by free fall, relative to the plate.
- c(t) = <v_x,i(t0) v_x,i(t0 + t)> over disks and steady origins t0, in two forms: ``c``
  (the source's particle average) and ``c_fluct`` (single-particle memory: each disk's v_x
  less the mean V_x of its bin). Origins: every steady snapshot (``autocorrelation_origins:
  all``) or the strobe snapshots only (``strobe``); c_t.csv holds both.
- Waves (:func:`analysis.waves.classify`): the spectra of the surface s (``analysis.
  surface_quantile``), V_x, m and h over every steady snapshot, folded onto one cycle per
  period; the state, the field that decided it, the surface pattern's amplitude (cm) with
  its spread over 4-period blocks, and n, λ = W/n with the box's range. Fewer than
  :data:`analysis.waves.MIN_PERIODS` steady periods or :data:`analysis.waves.MIN_BINS` bins:
  "undetermined" with ``wave_reason``. ``layer_depth`` H is the mean surface of the first
  snapshot (the relaxed pile, t = 0).
- Flights (:mod:`analysis.flight`): airborne while p < 5 % of M g, from the zero crossing
  of p at take-off to that at landing; the centre of mass relative to the plate gives the
  apex. Steady flights only (take-off after the transient); ``flights.csv``.
- The strobe samples the steady snapshot nearest each whole period (plate lowest); its h
  profiles are kept in fields.npz.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis import events as ev
from analysis import flight as fl
from analysis import integrity, sweep, waves
from analysis import steady as st
from analysis.fields import FIELD_NAMES, bin_edges, binned_fields
from analysis.frames import frame_to_lab, series_to_lab
from analysis.readers import read_series
from analysis.stats import VelocityAutocorrelation, above_floor, aligned_decay, half_life, pearson
from granwave.formats import read_json, write_json

#: Fewer bins than this make the field correlations meaningless (the narrow tube has
#: 2–3): they are then NaN; the wave state needs waves.MIN_BINS, else "undetermined".
MIN_BINS = 4

#: Files :func:`analyse_run` writes into a run directory.
RUN_OUTPUTS = ("observables.json", "U_p.csv", "U_a.csv", "c_t.csv", "fields.npz",
               "r_table.csv", "flights.csv")

#: Snapshot shifts of the r sensitivity table: (t_a later by, t_b earlier by).
R_SHIFTS = ((0, 0), (1, 0), (2, 0), (0, 1), (0, 2))


def _mean_err(values: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of the finite entries (NaN if none)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan")
    err = float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else float("nan")
    return float(v.mean()), err


def is_strobe(step: int, steps_per_period: int, dump_every: int) -> bool:
    """Whether the snapshot at ``step`` is the one nearest a whole period (the strobe).

    Exactly one snapshot per period qualifies even when ``dump_every`` does not divide the
    period; its phase is then off by at most half a snapshot interval.
    """
    phase = step % steps_per_period
    half = dump_every / 2.0
    return phase < half or steps_per_period - phase <= half


@dataclass
class Snapshots:
    """What one streaming pass over the dump keeps: binned fields and per-frame scalars."""

    steps: np.ndarray                 # (n_frames,)
    fields: dict[str, np.ndarray]     # name → (n_frames, n_bins)
    bottom_vy: np.ndarray             # landing layer's mean v_y (cm/s) per frame
    acf: VelocityAutocorrelation      # v_x / v0
    acf_fluct: VelocityAutocorrelation  # (v_x − V_x of the disk's bin) / v0
    mass: float                       # the pile's mass M (g), from the first snapshot


def _stream(run_dir: Path, params: dict[str, Any], opts: dict[str, Any],
            last_step: float, expected: integrity.Expected) -> Snapshots:
    """Fields, landing-layer v_y and c(t) rows of every snapshot up to ``last_step``.

    Every frame of the dump is checked against ``expected`` as it is read, those after
    ``last_step`` too (:func:`analysis.integrity.checked_frames`): the file is whole or
    refused, whatever part of it is analysed.
    """
    width, v0 = params["W"], params["peak_plate_speed"]
    n_bins, dx = bin_edges(width, opts["bin_width"])
    depth = 4.0 * params["particles"]["radius_mean"]  # two mean diameters
    lag = int(round(opts["autocorrelation_periods"] * params["steps_per_period"]
                    / params["dump_every"]))
    acf, acf_fluct = VelocityAutocorrelation(lag), VelocityAutocorrelation(lag)
    steps, rows, bottom, mass = [], [], [], float("nan")
    checked = integrity.checked_frames(run_dir / "dump.lammpstrj.gz", expected)
    frames = (frame_to_lab(fr, params) for fr in checked)
    for fr in itertools.takewhile(lambda f: f.step <= last_step, frames):  # one in memory
        fields = binned_fields(fr.x, fr.y, fr.vx, fr.vy, fr.mass, width, opts["bin_width"],
                               radius=fr.radius, surface_quantile=opts["surface_quantile"])
        if not steps:
            mass = float(fr.mass.sum())
        steps.append(fr.step)
        rows.append(fields)
        bottom.append(ev.bottom_layer_vy(fr.x, fr.y, fr.vy, fr.mass, width,
                                         opts["bin_width"], depth))
        b = np.floor(np.mod(fr.x, width) / dx).astype(int) % n_bins
        acf.add(fr.vx / v0)
        acf_fluct.add((fr.vx - fields["Vx"][b]) / v0)
    for _ in checked:  # the frames past last_step: checked, not analysed
        pass
    stacked = {name: np.array([r[name] for r in rows]).reshape(len(rows), n_bins)
               for name in (*FIELD_NAMES, "s")}
    return Snapshots(np.array(steps, int), stacked, np.array(bottom), acf, acf_fluct, mass)


def _indicators(t: np.ndarray, u: np.ndarray, found: list[ev.Collision], snaps: Snapshots,
                params: dict[str, Any]) -> list[st.Indicator]:
    """The transient detector's series (see the module docstring)."""
    period = 1.0 / params["f"]
    t_snap = snaps.steps * params["timestep"]
    vx = snaps.fields["Vx"] / params["peak_plate_speed"]
    rms = np.sqrt(np.mean((vx - vx.mean(axis=1, keepdims=True)) ** 2, axis=1))
    peaks = t[[c.peak for c in found]]
    z = np.exp(2j * np.pi * peaks / period)
    ref = np.mean(z[len(z) // 2:]) if len(z) else 1.0
    return [
        st.per_period_mean("U_mean", t, u, period),
        st.Indicator("U_before", t[[c.start for c in found]], u[[c.start for c in found]]),
        st.Indicator("phase", peaks, np.angle(z * np.conj(ref)) / (2 * np.pi)),
        st.per_period_mean("wave", t_snap, rms, period),
    ]


def _decay(t: np.ndarray, u: np.ndarray, steady: list[ev.Collision], next_start: list[int],
           period: float) -> tuple[pd.DataFrame, dict[str, Any]]:
    """U_a(t) from each steady U peak to the next landing's start; τ and τ_floor."""
    dt = float(np.median(np.diff(t)))
    starts = np.array([c.u_peak for c in steady], int)
    u_a, count, segs = aligned_decay(u, starts, np.array(next_start, int))
    lags = np.arange(u_a.size) * dt
    floor = above_floor(segs)
    with np.errstate(invalid="ignore"):
        u_floor = np.nanmean(floor, axis=0) if len(segs) else np.array([])
    reach = lags[count >= max(1, len(segs) / 2)] if len(segs) else np.array([])
    span = float(reach[-1] + dt) if reach.size else float("nan")
    tau = half_life(reach, u_a[: reach.size]) if reach.size else float("nan")
    tau_floor = half_life(reach, u_floor[: reach.size]) if reach.size else float("nan")
    each = np.array([half_life(lags, seg) for seg in segs])
    each_floor = np.array([half_life(lags, seg) for seg in floor])
    table = pd.DataFrame({"t_over_T": lags / period, "U_a": u_a,
                          "U_a_std": np.nanstd(segs, axis=0) if len(segs) else np.nan,
                          "U_a_floor": u_floor, "n_segments": count})
    obs = {"tau_over_T": tau / period, "tau": tau,
           "tau_err_over_T": _mean_err(each)[1] / period if np.isfinite(tau) else np.nan,
           "tau_censored": bool(np.isnan(tau) and len(segs) > 0),
           "tau_lower_bound_over_T": span / period,
           "tau_floor_over_T": tau_floor / period,
           "tau_floor_err_over_T": _mean_err(each_floor)[1] / period,
           "n_decay_segments": len(segs)}
    return table, obs


def _snapshot_index(steps: np.ndarray, at: np.ndarray, after: bool) -> np.ndarray:
    """Index of the last snapshot at or before ``at`` (steps), or the first at or after."""
    if after:
        return np.searchsorted(steps, at, side="left")
    return np.searchsorted(steps, at, side="right") - 1


def _correlations(snaps: Snapshots, idx_b: np.ndarray, idx_a: np.ndarray,
                  ) -> tuple[pd.DataFrame, dict[str, Any]]:
    """r(V_x(t_a), field(t_b)) per field and per (t_a, t_b) shift; the mean over the
    collisions where both snapshots exist, their spread and how many they are."""
    rows = []
    n = len(snaps.steps)
    for shift_a, shift_b in R_SHIFTS:
        a, b = idx_a + shift_a, idx_b - shift_b
        ok = (a < n) & (b >= 0)
        for name in FIELD_NAMES:
            r = np.array([pearson(snaps.fields["Vx"][i], snaps.fields[name][j])
                          for i, j in zip(a[ok], b[ok], strict=True)])
            rows.append({"field": name, "t_a_later": shift_a, "t_b_earlier": shift_b,
                         "r": float(r.mean()) if r.size else np.nan,
                         "r_std": float(r.std(ddof=1)) if r.size > 1 else np.nan,
                         "n_collisions": int(r.size)})
    table = pd.DataFrame(rows)
    obs: dict[str, Any] = {}
    for row in table.itertuples():
        suffix = {(0, 0): "", (1, 0): "_a1", (2, 0): "_a2", (0, 1): "_b1", (0, 2): "_b2"}[
            (row.t_a_later, row.t_b_earlier)]
        obs[f"r_{row.field}{suffix}"] = row.r
        if not suffix:
            obs[f"r_{row.field}_std"] = row.r_std
    base = table[(table["t_a_later"] == 0) & (table["t_b_earlier"] == 0)]
    obs["n_correlation_collisions"] = int(base["n_collisions"].iloc[0]) if len(base) else 0
    return table, obs


def _autocorrelation(snaps: Snapshots, steady_from: float, params: dict[str, Any],
                     origins: str) -> tuple[pd.DataFrame, dict[str, Any]]:
    """c(t) and the single-particle c_fluct(t) over steady origins, all and strobe."""
    spp, every = params["steps_per_period"], params["dump_every"]
    in_steady = snaps.steps >= steady_from
    strobe = in_steady & np.array([is_strobe(int(s), spp, every) for s in snaps.steps], bool)
    out: dict[str, np.ndarray] = {}
    for label, mask in (("", in_steady), ("_strobe", strobe)):
        for name, acf in (("c", snaps.acf), ("c_fluct", snaps.acf_fluct)):
            c, count = acf.result(mask)
            out[f"{name}{label}"] = c
            out[f"{name}{label}_norm"] = c / c[0] if c.size and c[0] > 0 else c * np.nan
            out[f"n_origins{label}"] = count
    lags = np.arange(snaps.acf.max_lag + 1) * every * params["timestep"] * params["f"]
    table = pd.DataFrame({"t_over_T": lags, **out})
    chosen = "" if origins == "all" else "_strobe"
    table["c"], table["c_norm"] = table[f"c{chosen}"], table[f"c{chosen}_norm"]
    obs = {"c_origins": origins, "c0": float(table["c"].iloc[0]),
           "c_fluct0": float(table[f"c_fluct{chosen}"].iloc[0]),
           "c_n_origins": int(table[f"n_origins{chosen}"].iloc[0])}
    return table, obs


def _waves(snaps: Snapshots, steady_from: float, params: dict[str, Any],
           opts: dict[str, Any]) -> tuple[np.ndarray, dict[str, Any]]:
    """The wave state from every steady snapshot of s, V_x, m and h (:func:`waves.classify`),
    and the stroboscopic h profiles of the steady part (for fields.npz)."""
    spp, every = params["steps_per_period"], params["dump_every"]
    steady = snaps.steps >= steady_from
    pick = [k for k, s in enumerate(snaps.steps) if steady[k] and is_strobe(int(s), spp, every)]
    strobe = snaps.fields["h"][pick]
    obs: dict[str, Any] = {"layer_depth": float(np.mean(snaps.fields["s"][0]))}
    n_bins = snaps.fields["s"].shape[1]
    periods = int(np.sum(steady) * every // spp)
    why = ""
    if n_bins < waves.MIN_BINS:
        why = f"{n_bins} x bins < {waves.MIN_BINS}"
    elif spp % every:
        why = f"{every} steps between snapshots do not divide a period of {spp}"
    elif periods < waves.MIN_PERIODS:
        why = f"{periods} steady periods < {waves.MIN_PERIODS}"
    if why:
        return strobe, {**obs, "wave_state": "undetermined", "wave_reason": why}
    fields = {n: snaps.fields[n][steady] for n in waves.WAVE_FIELDS}
    wc = waves.classify(fields, snaps.steps[steady] / spp, params["W"],
                        opts["wave_min_amplitude"])
    return strobe, {**obs, **wc.as_dict(), "wave_reason": ""}


def _flights(s: dict[str, np.ndarray], weight: float, period: float,
             steady_from: float) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The pile's steady flights from the plate force and its centre of mass relative to
    the plate (:mod:`analysis.flight`), and their summary."""
    found = fl.steady(fl.flights(s["t"], s["p"], s["com_y"] - s["y_plate"], weight, period),
                      steady_from)
    tau = found.duration / period
    table = pd.DataFrame({"takeoff_over_T": found.takeoff / period,
                          "landing_over_T": found.landing / period, "flight_over_T": tau,
                          "apex": found.apex, "rise": found.rise})
    return table, {"n_flights": len(found),
                   "flight_median_over_T": float(np.median(tau)) if tau.size else np.nan,
                   "flight_alternation_over_T": fl.alternation(tau),
                   "flight_stagger_over_T": fl.stagger(tau)}


def _collision_obs(t: np.ndarray, u: np.ndarray, s: dict[str, np.ndarray],
                   steady: list[ev.Collision], snaps: Snapshots, idx_b: np.ndarray,
                   params: dict[str, Any]) -> dict[str, Any]:
    """Peak U, collision velocity, rise lags and collision period of the steady landings."""
    period, v0 = 1.0 / params["f"], params["peak_plate_speed"]
    ok = idx_b >= 0
    starts = np.array([c.start for c in steady], int)[ok]
    v_coll = ev.collision_velocity(t[starts], snaps.steps[idx_b[ok]] * params["timestep"],
                                   snaps.bottom_vy[idx_b[ok]], s["v_plate"][starts],
                                   params["gravity"]) / v0
    peaks_t = t[[c.peak for c in steady]]
    lag = np.abs(ev.rise_times(t, u, steady) - peaks_t) if steady else np.array([])
    obs: dict[str, Any] = {
        "n_collisions": len(steady),
        "collision_period_over_T": (float(np.median(np.diff(peaks_t)) / period)
                                    if len(steady) > 1 else float("nan")),
        "rise_lag_max_over_T": float(lag.max() / period) if lag.size else float("nan"),
        "rise_lag_median_over_T": float(np.median(lag) / period) if lag.size else float("nan"),
        "n_collision_velocity": int(v_coll.size),
    }
    obs["peak_U"], obs["peak_U_err"] = _mean_err(np.array([u[c.u_peak] for c in steady]))
    obs["collision_velocity"], obs["collision_velocity_err"] = _mean_err(v_coll)
    return obs


def analyse_run(run_dir: Path, opts: dict[str, Any], until_periods: float | None = None,
                out_dir: Path | None = None) -> dict[str, Any]:
    """Every per-run observable of docs/model.md, over the run's steady part, written into
    ``out_dir`` (default ``run_dir``; :data:`RUN_OUTPUTS`).

    ``until_periods`` analyses only the first that many periods (the run cut short).
    Velocities are divided by the peak plate speed v0 = 2πAf, times by the period T where
    the file says ``_over_T``. Returns the scalar observables (also ``observables.json``).
    """
    run_dir = Path(run_dir)
    out_dir = Path(out_dir) if out_dir is not None else run_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    params = integrity.read_run_json(run_dir / "params.json")
    summary = run_dir / "summary.json"
    expected = integrity.Expected.of(
        params, integrity.read_run_json(summary) if summary.exists() else None)
    period, spp, gamma = 1.0 / params["f"], params["steps_per_period"], params["Gamma"]
    series = read_series(run_dir / "series.txt")
    integrity.check_series(run_dir / "series.txt", series, expected)  # the whole file
    s = series_to_lab(series, params)
    if until_periods is not None:
        s = {k: v[s["step"] <= until_periods * spp] for k, v in s.items()}
    t, u = s["t"], s["U"] / params["peak_plate_speed"]
    snaps = _stream(run_dir, params, opts, s["step"][-1], expected)
    weight = snaps.mass * params["gravity"]  # M g (dyn)
    found = ev.collisions(t, s["p"], u, weight, gamma, period)

    steady = st.detect(_indicators(t, u, found, snaps, params), float(t[-1]), period,
                       opts["transient"], opts["min_steady_periods"])
    start_t = steady.transient if steady.ok else np.inf
    keep = [k for k, c in enumerate(found) if t[c.start] >= start_t and k + 1 < len(found)]
    chosen = [found[k] for k in keep]
    next_start = [found[k + 1].start for k in keep]
    idx_b = _snapshot_index(snaps.steps, s["step"][[c.start for c in chosen]].astype(int), False)
    idx_a = _snapshot_index(snaps.steps, s["step"][[c.u_peak for c in chosen]].astype(int), True)
    spatial = bin_edges(params["W"], opts["bin_width"])[0] >= MIN_BINS
    corr_ok = spatial and gamma <= opts["correlation_max_gamma"]
    n_corr = len(chosen) if corr_ok and len(chosen) >= opts["n_collisions"] else 0
    r_table, r_obs = _correlations(snaps, idx_b[:n_corr], idx_a[:n_corr])
    u_a, decay = _decay(t, u, chosen, next_start, period)
    steady_step = start_t * spp / period
    c_t, c_obs = _autocorrelation(snaps, steady_step, params, opts["autocorrelation_origins"])
    strobe, wave = _waves(snaps, steady_step, params, opts)
    flights, flight_obs = _flights(s, weight, period, start_t)

    u_a.to_csv(out_dir / "U_a.csv", index=False)
    r_table.to_csv(out_dir / "r_table.csv", index=False)
    flights.to_csv(out_dir / "flights.csv", index=False)
    c_t.to_csv(out_dir / "c_t.csv", index=False)
    np.savez_compressed(out_dir / "fields.npz", t_over_T=snaps.steps / spp,
                        x=(np.arange(strobe.shape[1]) + 0.5) * params["W"] / strobe.shape[1],
                        Vx=snaps.fields["Vx"] / params["peak_plate_speed"], s=snaps.fields["s"],
                        m=snaps.fields["m"], h=snaps.fields["h"], Vx_cm_s=snaps.fields["Vx"],
                        strobe_h=strobe, steady_start_over_T=steady_step / spp)
    pd.DataFrame({"t": t, "t_over_T": t / period, "U": u, "p_per_width": s["p"] / params["W"],
                  "y_plate": s["y_plate"], "com_y": s["com_y"]}
                 ).to_csv(out_dir / "U_p.csv", index=False)
    obs: dict[str, Any] = {
        "system": params["system"], "seed": params["seed"], "Gamma": gamma, "f": params["f"],
        "branch": params.get("branch", "independent"), "gravity": params["gravity"],
        "analysed_periods": float(t[-1] / period), "n_landings": len(found),
        **steady.summary(), **_collision_obs(t, u, s, chosen, snaps, idx_b, params),
        **decay, **r_obs, **c_obs, **wave, **flight_obs, "n_strobe": len(strobe),
        "n_steady_snapshots": int(np.sum(snaps.steps >= steady_step)),
    }
    write_json(out_dir / "observables.json", obs)
    return obs


#: Per-run scalars whose mean and spread over seeds the ensemble table reports.
ENSEMBLE_COLUMNS = ("tau_over_T", "tau_floor_over_T", "peak_U", "collision_velocity",
                    "wave_amplitude", "wave_amplitude_half", "wave_amplitude_quarter",
                    "wave_wavelength", "transient_over_T", *(f"r_{n}" for n in FIELD_NAMES))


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
              dispersion_csv: Path | None = None) -> pd.DataFrame:
    """One row per run (``out_csv``, with the r sensitivity columns ``r_<field>_a1`` …),
    the Γ × field correlation table (``corr_csv``), the mean and spread over seeds
    (``ensemble_csv``), and the wave onsets and dispersion (:mod:`analysis.sweep`)."""
    table = pd.DataFrame([read_json(p) for p in obs_files])
    table = table.sort_values(["system", "branch", "seed", "f", "Gamma"]).reset_index(drop=True)
    table.to_csv(out_csv, index=False)
    cols = [f"r_{n}" for n in FIELD_NAMES] + [f"r_{n}_std" for n in FIELD_NAMES]
    corr = table.loc[table["n_correlation_collisions"] > 0,
                     ["system", "branch", "seed", "f", "Gamma", "transient_over_T",
                      "n_correlation_collisions", *cols]]
    corr.to_csv(corr_csv, index=False)
    ensemble(table).to_csv(ensemble_csv, index=False)
    if onset_csv is not None:
        sweep.onsets(table).to_csv(onset_csv, index=False)
    if dispersion_csv is not None:
        sweep.dispersion(table, float(table["gravity"].iloc[0])).to_csv(dispersion_csv,
                                                                        index=False)
    return table
