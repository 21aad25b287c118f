"""Per-run and sweep-level analysis entry points called by the Snakefile.

Choices (documented once, here):

- Collisions come from p(t) (:func:`analysis.events.collisions`); the first
  ``skip_collisions`` are ignored (the first landing follows rest).
- t_b, "just before" a collision: the last snapshot at or before the collision's start
  (the last sample where p ≤ M g). t_a, "just after": the first snapshot at or after the
  peak of U(t) that follows it, i.e. once the impact has set the disks moving sideways.
- U_a(t) is averaged over the median time between collisions after each U peak (one
  period in period-1 bouncing, two after the period doubling), so that no segment runs
  into the next impact; τ is its half-life and its uncertainty the standard error of the
  per-collision half-lives. Where U_a stays above 1/2 over that window (a pile whose
  horizontal flow outlives the flight), τ is censored: NaN, with ``tau_censored`` true
  and ``tau_lower_bound_over_T`` the window.
- c(t) and the stroboscopic profiles skip the first ``transient_periods``. The strobe
  samples the snapshot nearest each whole period, where the plate is at its lowest.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis import events as ev
from analysis.fields import FIELD_NAMES, bin_edges, binned_fields
from analysis.frames import frame_to_lab, series_to_lab
from analysis.readers import iter_frames, read_series
from analysis.stats import VelocityAutocorrelation, aligned_decay, half_life, pearson
from analysis.waves import MIN_BINS as MIN_WAVE_BINS
from analysis.waves import MIN_SAMPLES, wave_order
from decks.stages import read_json, write_json

#: Fewer bins than this make the field correlations meaningless (the narrow tube has
#: 2–3): they are then NaN; the wave state needs waves.MIN_BINS, else "undetermined".
MIN_BINS = 4

#: Files :func:`analyse_run` writes into a run directory.
RUN_OUTPUTS = ("observables.json", "U_p.csv", "U_a.csv", "c_t.csv", "fields.npz")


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


def _snapshot_targets(steps: np.ndarray, dump_every: int, chosen: list[ev.Collision]):
    """Dump steps of t_b (at or before the start) and t_a (at or after the U peak)."""
    before = [int(steps[c.start]) // dump_every * dump_every for c in chosen]
    after = [-(-int(steps[c.u_peak]) // dump_every) * dump_every for c in chosen]
    return before, after


def analyse_run(run_dir: Path, opts: dict[str, Any]) -> dict[str, Any]:
    """Every per-run observable of docs/model.md, written into ``run_dir`` (:data:`RUN_OUTPUTS`).

    Velocities are divided by the peak plate speed v0 = 2πAf, times by the period T where
    the file says ``_over_T``. Returns the scalar observables (also ``observables.json``).
    """
    run_dir = Path(run_dir)
    params = read_json(run_dir / "params.json")
    s = series_to_lab(read_series(run_dir / "series.txt"), params)
    t, gamma, f, width = s["t"], params["Gamma"], params["f"], params["W"]
    period, v0 = 1.0 / f, params["peak_plate_speed"]
    dt_series = float(np.median(np.diff(t)))
    u = s["U"] / v0

    frames = (frame_to_lab(fr, params) for fr in iter_frames(run_dir / "dump.lammpstrj.gz"))
    first = next(frames)
    weight = float(first.mass.sum()) * params["gravity"]

    # ---- collisions, their U peaks and the pile–plate collision velocity ----
    found = ev.collisions(t, s["p"], u, weight, gamma, period)[opts["skip_collisions"]:]
    peak_u = np.array([u[c.u_peak] for c in found])
    v_coll = ev.collision_velocity(t, s["com_y"], s["v_plate"], found) / v0
    peaks_t = t[[c.peak for c in found]]
    lag = np.abs(ev.rise_times(t, u, found) - peaks_t) if found else np.array([])

    # ---- U_a(t) and τ ----
    window = float(np.median(np.diff(peaks_t))) if len(found) > 1 else period
    length = int(round(window / dt_series))
    u_a, segments = aligned_decay(u, np.array([c.u_peak for c in found], int), length)
    t_a = np.arange(length) * dt_series
    tau = half_life(t_a, u_a)
    tau_each = np.array([half_life(t_a, seg) for seg in segments])
    _, tau_err = _mean_err(tau_each) if np.isfinite(tau) else (tau, tau)
    pd.DataFrame({
        "t_over_T": t_a / period, "U_a": u_a,
        "U_a_std": segments.std(axis=0) if len(segments) else np.nan,
    }).to_csv(run_dir / "U_a.csv", index=False)

    # ---- one streaming pass over the snapshots: fields, strobe, c(t) ----
    n_bins, dx = bin_edges(width, opts["bin_width"])
    dump_every, spp = params["dump_every"], params["steps_per_period"]
    spatial = n_bins >= MIN_BINS
    chosen = (found[: opts["n_collisions"]]
              if spatial and gamma <= opts["correlation_max_gamma"] else [])
    before, after = _snapshot_targets(s["step"], dump_every, chosen)
    wanted = set(before) | set(after)
    transient_step = opts["transient_periods"] * spp
    acf = VelocityAutocorrelation(int(round(opts["autocorrelation_periods"] * spp / dump_every)))
    snap_fields: dict[int, dict[str, np.ndarray]] = {}
    steps, vx_xt, strobe = [], [], []
    for fr in itertools.chain([first], frames):  # streamed: one frame in memory
        fields = binned_fields(fr.x, fr.y, fr.vx, fr.vy, fr.mass, width, opts["bin_width"])
        steps.append(fr.step)
        vx_xt.append(fields["Vx"] / v0)
        if fr.step in wanted:
            snap_fields[fr.step] = fields
        if fr.step >= transient_step:
            acf.add(fr.vx / v0)
            if is_strobe(fr.step, spp, dump_every):
                strobe.append(fields["h"])
    np.savez_compressed(
        run_dir / "fields.npz", t_over_T=np.array(steps) / spp,
        x=(np.arange(n_bins) + 0.5) * dx, Vx=np.array(vx_xt),
        strobe_h=np.array(strobe).reshape(len(strobe), n_bins),
    )

    # ---- correlation of V_x(t_a) with each field at t_b ----
    r = {name: [] for name in FIELD_NAMES}
    for b, a in zip(before, after, strict=True):
        if b in snap_fields and a in snap_fields:
            for name in FIELD_NAMES:
                r[name].append(pearson(snap_fields[a]["Vx"], snap_fields[b][name]))

    # ---- c(t) ----
    c = acf.result()
    lags = np.arange(c.size) * dump_every * params["timestep"]
    pd.DataFrame({"t_over_T": lags / period, "c": c,
                  "c_norm": c / c[0] if c.size and c[0] > 0 else np.nan}
                 ).to_csv(run_dir / "c_t.csv", index=False)

    # ---- waves ----
    if n_bins >= MIN_WAVE_BINS and len(strobe) >= MIN_SAMPLES:
        waves = wave_order(np.array(strobe), opts["wave_min_amplitude"])
        wave = {"wave_state": waves.state, "wave_order_half": waves.order_half,
                "wave_order_quarter": waves.order_quarter,
                "wave_order_static": waves.order_static,
                "wave_share_half": waves.share_half, "wave_share_quarter": waves.share_quarter,
                "wave_amplitude": waves.amplitude, "wave_samples": waves.samples}
    else:
        wave = {"wave_state": "undetermined", "wave_samples": len(strobe)}

    pd.DataFrame({
        "t": t, "t_over_T": t / period, "U": u, "p_per_width": s["p"] / width,
        "y_plate": s["y_plate"], "com_y": s["com_y"],
    }).to_csv(run_dir / "U_p.csv", index=False)

    obs: dict[str, Any] = {
        "system": params["system"], "seed": params["seed"], "Gamma": gamma, "f": f,
        "n_collisions": len(found),
        "collision_period_over_T": window / period if len(found) > 1 else float("nan"),
        "U_mean": float(u.mean()),
        "rise_lag_max_over_T": float(lag.max() / period) if lag.size else float("nan"),
        "rise_lag_median_over_T": float(np.median(lag) / period) if lag.size else float("nan"),
        "tau_over_T": tau / period, "tau_err_over_T": tau_err / period, "tau": tau,
        "tau_censored": bool(np.isnan(tau)), "tau_lower_bound_over_T": window / period,
        "n_correlation_collisions": len(r["Vx"]),
        **wave,
    }
    obs["peak_U"], obs["peak_U_err"] = _mean_err(peak_u)
    obs["collision_velocity"], obs["collision_velocity_err"] = _mean_err(v_coll)
    for name in FIELD_NAMES:
        vals = np.array(r[name])
        obs[f"r_{name}"] = float(vals.mean()) if vals.size else float("nan")
        obs[f"r_{name}_std"] = float(vals.std(ddof=1)) if vals.size > 1 else float("nan")
    write_json(run_dir / "observables.json", obs)
    return obs


#: Per-run scalars whose mean and spread over seeds the ensemble table reports.
ENSEMBLE_COLUMNS = ("tau_over_T", "peak_U", "collision_velocity", "wave_order_half",
                    "wave_order_quarter", *(f"r_{n}" for n in FIELD_NAMES))


def ensemble(table: pd.DataFrame) -> pd.DataFrame:
    """Mean, standard deviation and standard error over seeds of each (system, f, Γ)."""
    cols = [c for c in ENSEMBLE_COLUMNS if c in table]
    groups = table.groupby(["system", "f", "Gamma"])
    out = groups[cols].agg(["mean", "std", "count"])
    out.columns = [f"{c}_{stat}" for c, stat in out.columns]
    for c in cols:
        out[f"{c}_sem"] = out[f"{c}_std"] / np.sqrt(out[f"{c}_count"])
    out["seeds"] = groups["seed"].nunique()
    out["wave_states"] = groups["wave_state"].agg(lambda s: "/".join(sorted(set(s))))
    return out.reset_index()


def aggregate(obs_files: list[Path], out_csv: Path, corr_csv: Path,
              ensemble_csv: Path) -> pd.DataFrame:
    """One row per run (``out_csv``), the Γ × field correlation table (``corr_csv``) and
    the mean and spread over seeds (``ensemble_csv``)."""
    table = pd.DataFrame([read_json(p) for p in obs_files])
    table = table.sort_values(["system", "seed", "f", "Gamma"]).reset_index(drop=True)
    table.to_csv(out_csv, index=False)
    cols = [f"r_{n}" for n in FIELD_NAMES] + [f"r_{n}_std" for n in FIELD_NAMES]
    corr = table.loc[table["n_correlation_collisions"] > 0,
                     ["system", "seed", "f", "Gamma", "n_correlation_collisions", *cols]]
    corr.to_csv(corr_csv, index=False)
    ensemble(table).to_csv(ensemble_csv, index=False)
    return table
