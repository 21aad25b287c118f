"""Figures of what a landing does (issue 20, items 3 and 4): the reversal of the flow
(Fig. 13, from each run's reversal.csv and the aggregate table) and what sets peak U
(Fig. 14, from each run's impact.csv and the aggregate table). Registered in
analysis/figure_registry.py; drawn for the figure system (``figures.system``), the
independent runs, lowest seed."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.impact import FIT, PREDICTORS  # noqa: E402
from granwave import formats  # noqa: E402
from granwave.runs import table_run_dir  # noqa: E402

PREDICTOR_LABELS = {"collision_velocity": "collision velocity", "impulse_kick": "impulse (kick)",
                    "impulse_contact": "impulse (contact)", "slope_s_rms": "rms ∂x s",
                    "v_slope": "v_coll × rms ∂x s", "Vy_spread": "rms V_y pattern",
                    "Vx_rms_before": "rms V_x pattern", "U_before": "U before"}


def _runs(table: pd.DataFrame, opts: dict[str, Any], first_f: bool = True) -> pd.DataFrame:
    """The figure system's independent runs (lowest seed; the first f unless not
    ``first_f``), by Γ."""
    rows = table[table["system"] == opts["system"]]
    if "branch" in rows:
        rows = rows[rows["branch"] == "independent"]
    rows = rows[rows["seed"] == rows["seed"].min()]
    if first_f:
        rows = rows[rows["f"] == rows["f"].min()]
    return rows.sort_values(["f", "Gamma"])


def _per_run(results: Path, opts: dict[str, Any], rows: pd.DataFrame,
             name: str) -> list[tuple[float, pd.DataFrame]]:
    """(Γ, the run's table ``name``) for each row whose table has rows."""
    out = []
    for _, row in rows.iterrows():
        path = table_run_dir(results, opts["system"], row) / name
        d = pd.read_csv(path) if path.exists() else pd.DataFrame()
        if len(d):
            out.append((float(row["Gamma"]), d))
    return out


def _having(rows: pd.DataFrame, count: str) -> pd.DataFrame:
    """The rows whose ``count`` column is positive (none without the column)."""
    return rows[rows[count] > 0] if count in rows else rows.iloc[:0]


def _colours(n: int) -> list:
    return [plt.cm.viridis(v) for v in np.linspace(0, 0.9, n)]


def _reversal_groups(ax_h: plt.Axes, ax_s: plt.Axes, runs: list[tuple[float, pd.DataFrame]],
                     ) -> None:
    """Panels (a), (b): the share of disks reversing by height and by ∂x s at t_b."""
    for (gamma, d), colour in zip(runs, _colours(len(runs)), strict=True):
        h = d[(d["kind"] == "height") & (d["n"] >= 20)]
        ax_h.errorbar(h["group"] + 0.5, h["fraction"], h["fraction_err"], color=colour,
                      marker="o", ms=3, capsize=2, label=f"Γ = {gamma:g}")
        ax_h.plot(h["group"] + 0.5, h["fraction_fluct"], color=colour, ls="--", lw=0.8)
        s = d[d["kind"] == "slope_s"]
        ax_s.errorbar(s["centre"], s["fraction"], s["fraction_err"], color=colour, marker="o",
                      ms=3, capsize=2)
        ax_s.plot(s["centre"], s["downhill"], color=colour, ls=":", marker="^", ms=3)
    for ax in (ax_h, ax_s):
        ax.axhline(0.5, color="0.6", lw=0.8)
        ax.set_ylim(0, 1)
    ax_h.set_xlabel("height above the bin's lowest disk at t_b (mean diameters)")
    ax_h.set_ylabel("share of disks whose v_x changes sign")
    ax_h.set_title("(a) by height; dashed: v_x less its bin's mean V_x", fontsize=9)
    ax_h.legend(frameon=False, fontsize=6.5, ncol=3, loc="lower left")
    ax_s.set_xlabel("∂x s of the disk's bin at t_b (sextile medians)")
    ax_s.set_ylabel("share reversing (o) / moving downhill after (▲, dotted)")
    ax_s.set_title("(b) by the surface slope before the landing", fontsize=9)


def _reversal_parts(ax: plt.Axes, rows: pd.DataFrame) -> None:
    """Panel (c): r(V_x) and its alternating (f/2) part, the rest's own r, and the
    landing-to-landing lag-1 r and persistence, against Γ."""
    rows = _having(rows, "rev_n_pattern_landings")
    series = (("rev_r_Vx", "r(V_x(t_a), V_x(t_b))", "o", "-"),
              ("rev_r_Vx_alt", "its alternating (f/2) part", "s", "-"),
              ("rev_r_Vx_r_rest", "r of the rests", "D", "--"),
              ("rev_r_Vx_lag1", "r(V_x(t_b,k+1), V_x(t_b,k))", "v", ":"),
              ("rev_r_Vx_persist", "r(V_x(t_b,k+1), V_x(t_a,k))", "^", ":"))
    for col, label, marker, ls in series:
        if col in rows:
            ax.errorbar(rows["Gamma"], rows[col], rows.get(f"{col}_err"), marker=marker,
                        ls=ls, capsize=2, label=label)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("Γ")
    ax.set_ylabel("r")
    ax.set_title("(c) the reversal split into the f/2 sign change and the rest", fontsize=9)
    ax.legend(frameon=False, fontsize=7)


def _reversal_order(ax: plt.Axes, rows: pd.DataFrame) -> None:
    """Panel (d): r(V_x) and r(∂xV_y) against the V_x f/2 line order, every f of the
    figure system; filled where the f/2 surface amplitude stands above its noise floor."""
    if "wave_Vx_order_half" not in rows or "r_Vx" not in rows:
        return
    rows = rows[np.isfinite(rows["r_Vx"]) & (rows["wave_Vx_order_half"] > 0)]
    floor = rows.get("wave_amplitude_half_floor_level", pd.Series(np.nan, index=rows.index))
    above = rows["wave_amplitude_half"] > floor.fillna(0.0)
    fs = sorted(rows["f"].unique())
    for f, colour in zip(fs, _colours(len(fs)), strict=True):
        for col, marker in (("r_Vx", "o"), ("r_dVy", "^")):
            sel = rows["f"] == f
            for filled in (True, False):
                part = rows[sel & (above == filled)]
                ax.plot(part["wave_Vx_order_half"], part[col], marker, color=colour,
                        mfc=colour if filled else "none",
                        label=(f"f = {f:g} Hz: {'r(V_x)' if col == 'r_Vx' else 'r(∂xV_y)'}"
                               if filled else None))
    for row in rows.itertuples():
        ax.annotate(f"{row.Gamma:g}", (row.wave_Vx_order_half, row.r_Vx), fontsize=6.5,
                    textcoords="offset points", xytext=(4, 3))
    ax.set_xscale("log")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("V_x f/2 line order (power over noise)")
    ax.set_ylabel("r( V_x(t_a), field(t_b) )")
    ax.set_title("(d) against the f/2 pattern's strength, Γ beside r(V_x) (open: the f/2 "
                 "amplitude at its floor)", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(frameon=False, fontsize=7)


def fig_reversal(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 13: the reversal at impact: the share of disks whose v_x changes sign across a
    steady landing by height and by slope, r(V_x) split into its f/2 and other parts, and
    r(V_x), r(∂xV_y) against the f/2 pattern's strength."""
    rows = _runs(table, opts)
    runs = _per_run(results, opts, rows, formats.REVERSAL)
    fig, axes = plt.subplots(2, 2, figsize=(13, 9), layout="constrained")
    _reversal_groups(axes[0, 0], axes[0, 1], runs)
    _reversal_parts(axes[1, 0], rows)
    _reversal_order(axes[1, 1], _runs(table, opts, first_f=False))
    fig.suptitle(f"The reversal at impact, system '{opts['system']}' (steady landings)")
    return fig


def _impact_scatter(ax: plt.Axes, runs: list[tuple[float, pd.DataFrame]],
                    rows: pd.DataFrame) -> None:
    """Panel (a): peak U against the collision velocity, every steady landing; the run
    means as large markers, and their Pearson r across the runs."""
    for (gamma, d), colour in zip(runs, _colours(len(runs)), strict=True):
        ax.plot(d["collision_velocity"], d["peak_U"], ".", color=colour, ms=3, alpha=0.6)
        ax.plot(d["collision_velocity"].mean(), d["peak_U"].mean(), "o", color=colour, ms=8,
                mec="k", label=f"Γ = {gamma:g}")
    cols = ("impact_collision_velocity_mean", "impact_peak_U_mean")
    if len(rows) > 2 and all(c in rows for c in cols):
        r = float(np.corrcoef(rows[cols[0]], rows[cols[1]])[0, 1])
        ax.text(0.03, 0.97, f"run means: r = {r:.2f} over {len(rows)} runs",
                transform=ax.transAxes, va="top", fontsize=8)
    ax.set_xlabel("collision velocity / (2πAf)")
    ax.set_ylabel("peak U / (2πAf)")
    ax.set_title("(a) every steady landing (dots) and the run means", fontsize=9)
    ax.legend(frameon=False, fontsize=7, ncol=2, loc="lower right")


def _impact_matrix(ax: plt.Axes, rows: pd.DataFrame, names: tuple[str, ...], prefix: str,
                   title: str) -> None:
    """Panels (b), (c): one coefficient per Γ (rows) and predictor (columns), written with
    its bootstrap error; with the fit, its R² as the last column."""
    cols = [f"impact_{prefix}{n}" for n in names]
    labels = [PREDICTOR_LABELS[n] for n in names]
    if prefix == "beta_":
        cols, labels = [*cols, "impact_r2"], [*labels, "R² of the fit"]
    values = np.array([rows[c].to_numpy(float) if c in rows else np.full(len(rows), np.nan)
                       for c in cols]).T.reshape(len(rows), len(cols))
    errs = np.array([rows[f"{c}_err"].to_numpy(float) if f"{c}_err" in rows
                     else np.full(len(rows), np.nan) for c in cols]).T.reshape(values.shape)
    ax.imshow(values, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    for (i, j), v in np.ndenumerate(values):
        if np.isfinite(v):
            ax.text(j, i, f"{v:.2f}\n±{errs[i, j]:.2f}", ha="center", va="center", fontsize=6.5)
    ax.set_xticks(range(len(cols)), labels, rotation=35, ha="right", fontsize=8)
    ax.set_yticks(range(len(rows)), [f"Γ = {g:g}" for g in rows["Gamma"]])
    ax.set_title(title, fontsize=9)


def fig_impact(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 14: peak U against the collision velocity per landing, and per Γ its Pearson r
    with each candidate cause and the standardised fit on them (block bootstrap errors)."""
    rows = _runs(table, opts)
    runs = _per_run(results, opts, rows, formats.IMPACT)
    rows = _having(rows, "impact_n_landings")
    fig, axes = plt.subplots(1, 3, figsize=(19, 0.45 * max(len(rows), 6) + 3),
                             layout="constrained", gridspec_kw={"width_ratios": [5, 6, 5]})
    _impact_scatter(axes[0], runs, rows)
    _impact_matrix(axes[1], rows, PREDICTORS, "r_",
                   "(b) Pearson r of peak U with each, over a run's steady landings")
    _impact_matrix(axes[2], rows, FIT, "beta_",
                   "(c) standardised least-squares fit of peak U on them")
    fig.suptitle(f"What sets peak U, system '{opts['system']}' (steady landings)")
    return fig
