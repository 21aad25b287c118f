"""The sweep-level figures of the wave analysis and the narrow tube: the (Γ, f) phase
diagram, the pattern amplitude against Γ with its onset (both branches of a continuation
sweep), the dispersion relation, one space–time picture per wave state, and the tube's
flight times against the exact inelastic ball."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis import ball_reference, waves  # noqa: E402
from analysis.onset import amplitude_sigma  # noqa: E402
from analysis.sweep import (  # noqa: E402
    BANDS,
    amplitude_blocks,
    band_runs,
    dispersion,
    ensemble,
    onsets,
)
from analysis.wave_figures import draw_spectrum, spacetime  # noqa: E402
from granwave import formats  # noqa: E402
from granwave.runs import table_run_dir  # noqa: E402

STATE_MARKERS = {"none": ("o", "0.6"), "f/2": ("s", "tab:red"), "f/4": ("D", "tab:blue"),
                 "other": ("^", "tab:green"), "incoherent": ("h", "tab:purple"),
                 "static": ("v", "tab:brown"), "undetermined": ("x", "k")}
STATE_LABELS = {"other": "other (unlocked line)", "static": "static pattern (no wave)",
                "incoherent": "band pattern, no locked line"}
#: The floor column of each band's amplitude (analysis.waves.amplitude_floor).
FLOOR_LEVELS = {"f/2": "wave_amplitude_half_floor_level",
                "f/4": "wave_amplitude_quarter_floor_level"}
BRANCH_STYLE = {"independent": ("o", "-"), "up": ("^", "--"), "down": ("v", ":")}


def _why_undetermined(rows: pd.DataFrame) -> str:
    """The distinct reasons the runs' wave states are undetermined."""
    if "wave_reason" not in rows:
        return ""
    reasons = sorted({str(r) for r in rows["wave_reason"].dropna() if str(r)})
    return "; ".join(reasons[:3])


def shown_state(rows: pd.DataFrame) -> pd.Series:
    """The state a figure draws: "other" with detail "static" (a frozen surface, e.g. an
    unfluidised pile, no wave) or "incoherent" (a band pattern above its noise floor
    without a locked line) apart from "other" proper (a line locked to neither band)."""
    state = rows["wave_state"].astype(str)
    if "wave_detail" in rows:
        for detail in ("static", "incoherent"):
            state = state.mask((state == "other") & (rows["wave_detail"] == detail), detail)
    return state


def above_floor(rows: pd.DataFrame, band: str | pd.Series, col: str | None = None
                ) -> pd.Series:
    """Whether each run's amplitude ``col`` (default ``wave_amplitude``) of ``band`` (one
    band, or each run's ``wave_band``) stands out from its noise floor; True where the
    band has no floor (static, an unlocked line) or the table predates floors."""
    col = col or "wave_amplitude"
    bands = band if isinstance(band, pd.Series) else pd.Series(band, index=rows.index)
    out = pd.Series(True, index=rows.index)
    for b, level in FLOOR_LEVELS.items():
        if level in rows:
            sel = bands == b
            out[sel] = ~(rows.loc[sel, col] <= rows.loc[sel, level])
    return out


def _mark(ax: plt.Axes, x: pd.Series, y: pd.Series, state: str, legend: bool = True,
          **kw: Any) -> None:
    """Open markers of ``state`` (a line marker such as ``x`` drawn in its colour), in the
    legend unless ``legend`` is False."""
    marker, colour = STATE_MARKERS[state]
    paint = {"c": colour} if marker in "x+|_" else {"facecolors": "none", "edgecolors": colour}
    label = STATE_LABELS.get(state, state) if legend else "_nolegend_"
    ax.scatter(x, y, marker=marker, label=label, **paint, **kw)


def _system(table: pd.DataFrame, name: str) -> pd.DataFrame:
    rows = table[table["system"] == name]
    return rows if "branch" in rows else rows.assign(branch="independent")


def fig_phase(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """The (Γ, f) phase diagram of the independent runs: state by marker, the surface
    pattern's amplitude (cm) by colour, τ/T (censored: > its bound) beside each point."""
    rows = _system(table, opts["system"])
    rows = rows[rows["branch"] == "independent"]
    fig, ax = plt.subplots(figsize=(8, 0.9 * rows["f"].nunique() + 3.2))
    amp = rows.get("wave_amplitude", pd.Series(np.nan, index=rows.index))
    if "wave_band" in rows:  # an amplitude at its noise floor is no pattern's: no colour
        amp = amp.where(above_floor(rows, rows["wave_band"].astype(str)))
    vmax = float(np.nanmax(amp)) if np.isfinite(amp).any() else 1.0
    sc = None
    shown = shown_state(rows)
    for state, (marker, _) in STATE_MARKERS.items():
        sel = rows[shown == state]
        if len(sel):
            _mark(ax, sel["Gamma"], sel["f"], state, s=90, linewidths=1.6)
            a = amp.loc[sel.index]
            ok = np.isfinite(a) & (state != "undetermined")
            if ok.any():
                sc = ax.scatter(sel["Gamma"][ok], sel["f"][ok], c=a[ok], cmap="viridis",
                                vmin=0, vmax=vmax, s=28, marker=marker, zorder=3)
    for _, r in rows.iterrows():
        text = (f"{r['tau_over_T']:.2f}" if np.isfinite(r["tau_over_T"])
                else (f">{r['tau_lower_bound_over_T']:.1f}"
                      if np.isfinite(r["tau_lower_bound_over_T"]) else "–"))
        ax.annotate(text, (r["Gamma"], r["f"]), fontsize=6.5, xytext=(0, 8),
                    textcoords="offset points", ha="center")
    if sc is not None:
        fig.colorbar(sc, ax=ax, label="surface pattern amplitude (cm)")
    ax.set_xlabel("Γ")
    ax.set_ylabel("f (Hz)")
    ax.set_title(f"Wave state (marker), amplitude (colour) and τ/T (numbers), "
                 f"system '{opts['system']}'", fontsize=10)
    ax.legend(frameon=False, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.11),
              fontsize=8)
    return fig


def fig_amplitude(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """The surface pattern's f/2 and f/4 amplitudes against Γ, one panel per band, a curve
    per f and branch (up/down: a continuation sweep), with the fitted onsets Γ_c ± error
    and the grid's state boundaries; runs in the other wave state are left out (as in the
    fit)."""
    rows = _system(table, opts["system"])
    fits = onsets(rows)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    colours = dict(zip(sorted(rows["f"].unique()), plt.cm.viridis(np.linspace(0, 0.9, 8)),
                       strict=False))
    for ax, (band, (col, err)) in zip(axes, BANDS.items(), strict=True):
        if col not in rows:
            continue
        for (f, branch), g in rows.groupby(["f", "branch"]):
            # as fitted: not the runs in the other wave state, whose pattern leaks here
            runs = band_runs(g, band)
            # the standard error of each run's A, spread/√blocks (analysis.onset), as fitted
            m = pd.DataFrame({"Gamma": runs["Gamma"], col: runs[col], "sigma": amplitude_sigma(
                runs[err].to_numpy(float), amplitude_blocks(runs))})
            m = m.groupby("Gamma")[[col, "sigma"]].mean().reset_index()
            marker, ls = BRANCH_STYLE.get(branch, ("o", "-"))
            fit = fits[(fits["f"] == f) & (fits["branch"] == branch) & (fits["band"] == band)]
            label = f"f = {f:g} Hz" + ("" if branch == "independent" else f", {branch}")
            if len(fit) and np.isfinite(fit["gamma_c"].iloc[0]) \
                    and "not this state's onset" not in fit["reason"].iloc[0]:
                gc, ge = fit["gamma_c"].iloc[0], fit["gamma_c_err"].iloc[0]
                label += f": Γ_c = {gc:.2f} ± {ge:.2f}" + ("" if fit["bracketed"].iloc[0]
                                                            else " (bound)")
                ax.axvline(gc, color=colours[f], ls=ls, lw=0.7)
            if len(fit) and np.isfinite(fit["state_gamma"].iloc[0]):
                half = (fit["state_from"].iloc[0] - fit["state_below"].iloc[0]) / 2
                label += f"; state from {fit['state_gamma'].iloc[0]:.2f} ± {half:.2f}"
            ax.errorbar(m["Gamma"], m[col], m["sigma"], marker=marker, ls=ls, capsize=2, ms=4,
                        color=colours[f], mfc="none", label=label)
            # filled: the runs whose amplitude stands out from its noise floor (dotted)
            if FLOOR_LEVELS[band] in runs:
                fl = runs.assign(up=above_floor(runs, band, col)).groupby("Gamma").agg(
                    level=(FLOOR_LEVELS[band], "mean"), up=("up", "all"), a=(col, "mean"))
                ax.plot(fl.index, fl["level"], ls=":", lw=0.8, color=colours[f])
                up = fl[fl["up"]]
                ax.plot(up.index, up["a"], ls="none", marker=marker, ms=4, color=colours[f])
        if not np.isfinite(rows[col]).any():
            ax.text(0.5, 0.5, f"no wave amplitude:\n{_why_undetermined(rows)}", ha="center",
                    va="center", transform=ax.transAxes, fontsize=8)
        ax.set_xlabel("Γ")
        ax.set_ylabel(f"{band} surface pattern amplitude (cm)")
        ax.set_title(f"{band} band (onset: A² = b + a max(Γ − Γ_c, 0))\ndotted: the "
                     "noise floor's level; open: at or below it", fontsize=9)
        ax.legend(frameon=False, fontsize=7)
    return fig


def fig_dispersion(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """λ / H against f √(H/g) for every run in a wave state (bars: the box's λ range
    W/(n ± ½)); H the relaxed pile's mean surface. Patterns in the box's two longest modes
    are drawn open: their λ is the box's, not the dispersion relation's."""
    rows = _system(table, opts["system"])
    g = float(rows["gravity"].iloc[0]) if "gravity" in rows and len(rows) else 981.0
    d = dispersion(rows, g)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for state, (marker, colour) in STATE_MARKERS.items():
        for resolved in (True, False):
            sel = d[(d["wave_state"] == state) & (d["resolved"] == resolved)]
            if not len(sel):
                continue
            ax.errorbar(sel["f_H"], sel["lambda_over_H"],
                        [sel["lambda_over_H"] - sel["lambda_min_over_H"],
                         sel["lambda_max_over_H"] - sel["lambda_over_H"]],
                        fmt=marker, color=colour, capsize=2, ms=5,
                        mfc=colour if resolved else "none", alpha=1.0 if resolved else 0.5,
                        label=state if resolved else f"{state}, n ≤ 2 (λ set by the box)")
    ax.set_yscale("log")
    if not len(d):
        ax.text(0.5, 0.5, f"no run in a wave state\n{_why_undetermined(rows)}", ha="center",
                va="center", transform=ax.transAxes, fontsize=8)
    ax.set_xlabel("f √(H/g)")
    ax.set_ylabel("λ / H")
    ax.set_title("Dispersion of the surface waves", fontsize=10)
    if ax.get_legend_handles_labels()[0]:  # none without a run in a wave state
        ax.legend(frameon=False, fontsize=8)
    return fig


def _steady_fields(run: Path) -> tuple[dict[str, np.ndarray], np.ndarray]:
    d = np.load(run / formats.FIELDS)
    keep = d["t_over_T"] >= float(d["steady_start_over_T"])
    fields = {"s": d["s"][keep], "Vx": d["Vx_cm_s"][keep], "m": d["m"][keep],
              "h": d["h"][keep]}
    return fields, d["t_over_T"][keep]


def _clearest(runs: pd.DataFrame) -> pd.Series:
    """The run whose deciding field has the strongest line (a wave state), else the one
    with the largest surface pattern."""
    def order(r: pd.Series) -> float:
        col = f"wave_{r.get('wave_deciding_field', '')}_order_line"
        return float(r[col]) if r.get("wave_state") in ("f/2", "f/4") and col in r \
            and np.isfinite(r[col]) else -np.inf
    scores = runs.apply(order, axis=1)
    if np.isfinite(scores).any():
        return runs.loc[scores.idxmax()]
    return runs.sort_values("wave_amplitude").iloc[-1]


def fig_wave_states(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """One row per wave state found in the figure system: the clearest run of that state
    (:func:`_clearest`), its s and V_x space–time images (last 12 steady periods) and the
    folded spectrum of every field that the classifier decided from."""

    rows = _system(table, opts["system"])
    rows = rows[rows["branch"] == "independent"]
    shown = shown_state(rows)
    states = [s for s in ("f/2", "f/4", "other", "incoherent", "static", "none")
              if (shown == s).any()]
    fig, axes = plt.subplots(max(1, len(states)), 3, figsize=(15, 3.6 * max(1, len(states))),
                             squeeze=False)
    for ax_row, state in zip(axes, states, strict=False):
        r = _clearest(rows[shown == state])
        run = table_run_dir(results, opts["system"], r)
        fields, t = _steady_fields(run)
        width = _width(run)
        result = waves.classify(fields, t, width, opts["analysis"]["wave_min_amplitude"])
        spacetime(ax_row[0], fields["s"], t, width, "surface s (cm)", 12)
        spacetime(ax_row[1], fields["Vx"], t, width, "V_x (cm/s)", 12)
        draw_spectrum(ax_row[2], fields, t, result)
        decided = r.get("wave_deciding_field", "")
        decided = decided if isinstance(decided, str) and decided else "no field"
        ax_row[0].set_title(f"Γ = {r['Gamma']:g}, f = {r['f']:g} Hz: "
                            f"{STATE_LABELS.get(state, state)} "
                            f"(decided by {decided}); surface s − its x-mean", fontsize=8)
    if not states:
        axes[0, 0].text(0.5, 0.5, f"no classified run\n{_why_undetermined(rows)}",
                        ha="center", va="center", transform=axes[0, 0].transAxes, fontsize=8)
    fig.tight_layout()
    return fig


def _params(run: Path) -> dict[str, Any]:
    import json

    return json.loads((run / formats.PARAMS).read_text())


def _width(run: Path) -> float:
    return float(_params(run)["W"])


def fig_tube(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """The narrow tube's steady flight times (from its centre of mass and the plate force,
    analysis.flight) against Γ, beside the exact inelastic ball for e = e_pw and e = 0
    (results/exact_ball.csv, analysis.ball_reference: the tube's own contact law)."""
    name = opts["tube_system"]
    rows = _system(table, name)
    rows = rows[rows["branch"] == "independent"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    f0 = float(rows["f"].min()) if len(rows) else 10.0
    exact = ball_reference.read(results / formats.EXACT_BALL)
    for e, colour in zip(exact["e"].unique(), ("0.45", "0.75"), strict=False):
        ball = exact[exact["e"] == e]
        ax.plot(ball["Gamma"], ball["flight_over_T"], ".", ms=1.5, color=colour,
                label=f"exact ball, e = {e:.3f}")
    for _, r in rows[rows["f"] == f0].iterrows():
        flights = pd.read_csv(table_run_dir(results, name, r) / formats.FLIGHTS)
        ax.plot(np.full(len(flights), r["Gamma"]), flights["flight_over_T"], "o", ms=3,
                color="tab:red", alpha=0.5)
    ax.plot([], [], "o", color="tab:red", ms=3, label=f"tube '{name}' (MD, steady flights)")
    ax.set_xlabel("Γ")
    ax.set_ylabel("flight time / T")
    ax.set_title("Narrow tube: flights of the pile's centre of mass vs the exact ball",
                 fontsize=10)
    ax.legend(frameon=False, fontsize=8)
    return fig


#: Fig. 15's panels: (column stem of ContactRate, y label); each drawn for the decays
#: (U peak to the next landing) and the flights.
CONTACT_PANELS = (("z", "contacts per disk z"),
                  ("k_per_T", "share of U one contact removes, k (per T)"),
                  ("rate_per_T", "relative decay rate z k (per T)"))


def _seed_mean(spread: pd.DataFrame, rows: pd.DataFrame, col: str,
               err: str | None = None) -> pd.DataFrame:
    """Per Γ the seed mean of ``col`` and its error, from ``spread`` (:func:`ensemble` of
    ``rows``, indexed by Γ): the standard error over seeds where there are several, else
    the run's own error column ``err`` (default ``<col>_err``; NaN if it has none)."""
    err = err or f"{col}_err"
    own = (spread.index.map(rows.groupby("Gamma")[err].mean()) if err in rows
           else np.nan)
    return pd.DataFrame({"Gamma": spread.index, "mean": spread[f"{col}_mean"].to_numpy(),
                         "err": np.where(spread[f"{col}_count"] > 1, spread[f"{col}_sem"],
                                         own)})


def _mark_states(ax: plt.Axes, m: pd.DataFrame, state: pd.Series, legend: bool) -> None:
    """The points of :func:`_seed_mean`'s ``m``, marker by each Γ's wave ``state``."""
    for s in state.unique():
        sel = m["Gamma"].map(state) == s
        _mark(ax, m.loc[sel, "Gamma"], m.loc[sel, "mean"], s, legend, s=22, zorder=3)


def fig_contact_rate(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 15: why U decays between impacts, against Γ (issue 20; runs with
    ``vibrate.contact_forces``). dU/dt = z·j: τ_decay/T beside the contacts per disk z,
    the share of U one contact removes per unit time k = −j/U and the rate z k, over the
    decays (filled, marker by wave state) and the flights (line). The figure system's
    independent runs at its first f; errors: the standard error over seeds, or with one
    seed the run's block jackknife."""
    rows = _system(table, opts["system"])
    rows = rows[(rows["branch"] == "independent") & (rows["f"] == rows["f"].min())]
    spread = ensemble(rows).set_index("Gamma")
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    state = shown_state(rows).groupby(rows["Gamma"]).agg(lambda s: s.mode().iloc[0])
    tau = _seed_mean(spread, rows, "tau_decay_over_T", "tau_decay_err_over_T")
    axes[0, 0].errorbar(tau["Gamma"], tau["mean"], tau["err"], color="0.3", lw=0.8, capsize=2)
    _mark_states(axes[0, 0], tau, state, legend=True)
    axes[0, 0].set_ylabel("τ_decay / T")
    axes[0, 0].legend(frameon=False, fontsize=7, title="wave state", title_fontsize=7,
                      loc="upper left")
    for ax, (stem, label) in zip(axes.flat[1:], CONTACT_PANELS, strict=True):
        for window, style in (("decay", "-"), ("flight", ":")):
            col = f"contact_{window}_{stem}"
            if col not in rows or not np.isfinite(rows[col]).any():
                continue
            m = _seed_mean(spread, rows, col)
            ax.errorbar(m["Gamma"], m["mean"], m["err"], ls=style, color="0.3", lw=0.8,
                        capsize=2, label=f"over the {window}s")
            if window == "decay":
                _mark_states(ax, m, state, legend=False)
        ax.set_ylabel(label)
        ax.legend(frameon=False, fontsize=7)
    if not any(c.startswith("contact_decay_") for c in rows):
        axes[0, 1].text(0.5, 0.5, "no contact data:\nvibrate.contact_forces is off",
                        ha="center", va="center", transform=axes[0, 1].transAxes)
    closure = rows.get("contact_flight_closure", pd.Series(dtype=float)).median()
    seeds = rows["seed"].nunique()
    fig.suptitle(f"dU/dt = z·j over the steady decays ({seeds} seed{'s' * (seeds > 1)}); "
                 f"flight closure |z·j − dU/dt| / rms dU/dt: median {closure:.2f}",
                 fontsize=9)
    for ax in axes[1]:
        ax.set_xlabel("Γ")
    return fig
