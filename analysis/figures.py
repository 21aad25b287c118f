"""The paper's figures, drawn from the per-run files and the aggregate table.

Which Γ values feed which figure is config (``figures:`` in config.yaml, filled from the
sweep where left out: granwave.figure_choices), not code. Which figures exist, which a
config skips and how they are drawn: analysis/figure_registry.py.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.fields import FIELD_NAMES  # noqa: E402
from analysis.sweep import ensemble  # noqa: E402
from granwave import formats  # noqa: E402
from granwave.runs import table_run_dir  # noqa: E402

FIELD_LABELS = {"Vx": "V_x", "Vy": "V_y", "m": "m", "h": "h",
                "dVx": "∂xV_x", "dVy": "∂xV_y", "dm": "∂xm", "dh": "∂xh"}


def _independent(table: pd.DataFrame) -> pd.DataFrame:
    """The runs started from the relaxed pile (not those of a continuation branch)."""
    return table[table["branch"] == "independent"] if "branch" in table else table


def _run(results: Path, opts: dict[str, Any], table: pd.DataFrame, gamma: float) -> Path:
    """Run directory of ``gamma`` in the figure system (lowest seed, first f)."""
    rows = _independent(table)
    rows = rows[(rows["system"] == opts["system"]) & np.isclose(rows["Gamma"], gamma)]
    return table_run_dir(results, opts["system"], rows.sort_values(["seed", "f"]).iloc[0])


def _by_gamma(table: pd.DataFrame, opts: dict[str, Any]) -> pd.DataFrame:
    """The figure system's rows at its first frequency, averaged over seeds. With several
    seeds the error bars are the standard error over seeds; with one, the run's own."""
    rows = _independent(table)
    rows = rows[rows["system"] == opts["system"]]
    rows = rows[rows["f"] == rows["f"].min()]
    mean = rows.groupby("Gamma").mean(numeric_only=True).reset_index()
    if rows["seed"].nunique() > 1:
        spread = ensemble(rows).set_index("Gamma")
        for col, err in (("peak_U", "peak_U_err"), ("tau_over_T", "tau_err_over_T"),
                         ("collision_velocity", "collision_velocity_err")):
            mean[err] = mean["Gamma"].map(spread[f"{col}_sem"])
    return mean


def _transient(run: Path) -> tuple[float, str]:
    """The run's transient (periods; NaN if it has no steady part) and why not."""
    obs = json.loads((run / formats.OBSERVABLES).read_text())
    return float(obs["transient_over_T"]), obs.get("steady_reason", "")


def fig_u_t(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 1: U(t)/(2πAf) over the first periods for the chosen Γ (offset), with p(t);
    each run's transient is shaded up to its end (dashed line)."""
    fig, (ax_u, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5),
                                     gridspec_kw={"height_ratios": [2, 1]})
    offset = 0.0
    for gamma in opts["U_t_gammas"]:
        run = _run(results, opts, table, gamma)
        d = pd.read_csv(run / formats.U_P)
        d = d[d["t_over_T"] <= opts["periods_shown"]]
        transient, reason = _transient(run)
        note = f"transient {transient:.1f} T" if np.isfinite(transient) else reason[:30]
        (line,) = ax_u.plot(d["t_over_T"], d["U"] + offset, lw=0.8,
                            label=f"Γ = {gamma:g}" + (f" (+{offset:.2f})" if offset else "")
                            + f": {note}")
        ax_p.plot(d["t_over_T"], d["p_per_width"], lw=0.6, color=line.get_color(),
                  label=f"Γ = {gamma:g}")
        if np.isfinite(transient):
            for ax in (ax_u, ax_p):
                ax.axvline(transient, color=line.get_color(), ls="--", lw=1)
            ax_u.axvspan(0, min(transient, opts["periods_shown"]), ymin=0, ymax=1,
                         color=line.get_color(), alpha=0.06)
        offset += 1.2 * float(d["U"].max())
    ax_u.set_ylabel("U / (2πAf)")
    ax_u.legend(frameon=False, fontsize=8)
    ax_p.set_ylabel("p(t) / W  (dyn/cm)")
    ax_p.set_xlabel("t / T")
    ax_p.legend(frameon=False)
    ax_u.set_title(f"Mean horizontal speed and plate force, system '{opts['system']}' "
                   "(shaded: transient)")
    return fig


def fig_spacetime(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 2: V_x(x, t)/(2πAf) as a space–time image; the transient's end dashed."""
    gamma = opts["spacetime_gamma"]
    run = _run(results, opts, table, gamma)
    d = np.load(run / formats.FIELDS)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    lim = float(np.nanpercentile(np.abs(d["Vx"]), 99)) or 1.0
    dx = float(d["x"][1] - d["x"][0]) if d["x"].size > 1 else 1.0
    width = float(d["x"][-1] + dx / 2)
    im = ax.imshow(d["Vx"], origin="lower", aspect="auto", cmap="RdBu_r", vmin=-lim, vmax=lim,
                   extent=[0, width, d["t_over_T"][0], d["t_over_T"][-1]])
    fig.colorbar(im, ax=ax, label="V_x / (2πAf)")
    transient, reason = _transient(run)
    if np.isfinite(transient):
        ax.axhline(transient, color="k", ls="--", lw=1.2)
        ax.text(0.02 * width, transient, f" end of transient ({transient:.1f} T)",
                va="bottom", fontsize=8)
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("t / T")
    ax.set_title(f"Horizontal velocity field, Γ = {gamma:g}"
                 + ("" if np.isfinite(transient) else f" ({reason[:40]})"))
    return fig


def fig_u_a(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 3: U_a(t), aligned and peak-normalised over the steady landings, with the
    half-life τ marked; dashed: the decay above the pre-impact floor and its τ_floor."""
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for gamma in opts["U_a_gammas"]:
        run = _run(results, opts, table, gamma)
        d = pd.read_csv(run / formats.U_A)
        obs = json.loads((run / formats.OBSERVABLES).read_text())
        tau, tau_f = obs["tau_over_T"], obs["tau_floor_over_T"]
        text = (f"τ/T = {tau:.3f}" if np.isfinite(tau)
                else f"τ/T > {obs['tau_lower_bound_over_T']:.2f}")
        text += f", τ_floor/T = {tau_f:.3f}, {obs['n_decay_segments']} landings"
        # lags that at least half of the segments reach
        d = d[d["n_segments"] >= d["n_segments"].max() / 2] if len(d) else d
        (line,) = ax.plot(d["t_over_T"], d["U_a"], label=f"Γ = {gamma:g}: {text}")
        ax.plot(d["t_over_T"], d["U_a_floor"], ls="--", lw=0.8, color=line.get_color())
        if np.isfinite(tau):
            ax.plot([tau], [0.5], "o", color=line.get_color())
        if np.isfinite(tau_f):
            ax.plot([tau_f], [0.5], "s", mfc="none", color=line.get_color())
    ax.axhline(0.5, color="0.7", lw=0.8, ls="--")
    ax.set_xlabel("t / T after the U peak")
    ax.set_ylabel("U_a  (dashed: (U_a − floor)/(1 − floor))")
    ax.set_title("Aligned decay of U after each steady landing (τ: half-life)")
    ax.legend(frameon=False, fontsize=7)
    return fig


def fig_peaks(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Peak of U per collision and the pile–plate collision velocity vs Γ."""
    d = _by_gamma(table, opts)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.errorbar(d["Gamma"], d["peak_U"], d["peak_U_err"], marker="o", capsize=3,
                label="peak U / (2πAf)")
    ax.errorbar(d["Gamma"], d["collision_velocity"], d["collision_velocity_err"], marker="s",
                capsize=3, label="collision velocity / (2πAf)")
    ax.set_xlabel("Γ")
    ax.set_ylabel("velocity / (2πAf)")
    ax.set_title("Peak horizontal speed and pile–plate collision velocity")
    ax.legend(frameon=False)
    return fig


def _tau_errors(table: pd.DataFrame, opts: dict[str, Any], d: pd.DataFrame
                ) -> tuple[pd.Series, pd.Series, str]:
    """Error bars of τ/T and τ_decay/T on :func:`_by_gamma`'s rows ``d``: the standard
    error over seeds where there are several, else each run's block jackknife error."""
    rows = _independent(table)
    rows = rows[rows["system"] == opts["system"]]
    rows = rows[rows["f"] == rows["f"].min()]
    nan = pd.Series(np.nan, index=d.index)
    if rows["seed"].nunique() > 1:
        spread = ensemble(rows).set_index("Gamma")
        errs = [d["Gamma"].map(spread[f"{c}_sem"]) if f"{c}_sem" in spread else nan
                for c in ("tau_over_T", "tau_decay_over_T")]
        return errs[0], errs[1], f"standard error over {rows['seed'].nunique()} seeds"
    return (d.get("tau_block_err_over_T", nan), d.get("tau_decay_err_over_T", nan),
            "5-block jackknife of the run's landings")


def fig_tau(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 5: the source's half-life τ/T of U_a vs Γ (circles; hollow where it is
    ill-conditioned: U_a crosses 1/2 too flat for its noise to place the crossing, in any
    seed), censored points (U_a above 1/2 until the next collision) as lower bounds at the
    window length, and beside it τ_decay/T, the half-life of the exponential rate fitted to
    the decay above the floor (squares); docs/model.md, U_a."""
    d = _by_gamma(table, opts)
    err_tau, err_decay, how = _tau_errors(table, opts, d)
    ill = d.get("tau_ill_conditioned", pd.Series(0.0, index=d.index)).astype(float) > 0
    fig, ax = plt.subplots(figsize=(7.5, 5.5), layout="constrained")
    tau_c, decay_c = "tab:blue", "tab:green"
    ax.plot(d["Gamma"], d["tau_over_T"], color=tau_c, lw=0.8)
    for rows, face, label in ((~ill, tau_c, "τ/T: half-life of U_a (the source's)"),
                              (ill, "none", "τ/T ill-conditioned (U_a flat at 1/2)")):
        if rows.any() and np.isfinite(d.loc[rows, "tau_over_T"]).any():
            ax.errorbar(d.loc[rows, "Gamma"], d.loc[rows, "tau_over_T"], err_tau[rows],
                        ls="none", marker="o", mfc=face, mec=tau_c, ecolor=tau_c, capsize=3,
                        label=label)
    if "tau_decay_over_T" in d:
        ax.errorbar(d["Gamma"], d["tau_decay_over_T"], err_decay, marker="s", ms=5, lw=0.8,
                    color=decay_c, capsize=3,
                    label="τ_decay/T = ln 2/(λT): exponential fit above the floor")
    cens = d[~np.isfinite(d["tau_over_T"])]
    if len(cens):
        ax.scatter(cens["Gamma"], cens["tau_lower_bound_over_T"], marker="^",
                   facecolors="none", edgecolors="tab:red", label="τ/T > (censored)")
    ax.legend(frameon=False, fontsize=8, title=f"error bars: {how}", title_fontsize=8,
              loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    ax.set_xlabel("Γ")
    ax.set_ylabel("τ / T")
    ax.set_ylim(bottom=0)
    ax.set_title("Decay of the horizontal speed after a collision")
    return fig


def _c_all(d: pd.DataFrame, origins: str, name: str) -> pd.Series:
    """The all-origins ``name`` (``c`` or ``c_fluct``) / its value at 0 from c_t.csv."""
    if name == "c":
        return d["c_norm"] if origins == "all" else d["c_all_norm"]
    return d["c_fluct_norm"]


def fig_c_t(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Fig. 7: c(t)/c(0) with time origins at one phase per period (the strobe, plate
    lowest; solid), as the source describes it, and over every steady snapshot (dashed);
    left the source's particle average, right the single-particle memory with each bin's
    mean V_x removed. Dotted: the steady landings' mean phase after each origin (the
    collisions)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharex=True)
    for gamma in opts["c_t_gammas"]:
        run = _run(results, opts, table, gamma)
        d = pd.read_csv(run / formats.C_T)
        obs = json.loads((run / formats.OBSERVABLES).read_text())
        origins = obs.get("c_origins", "all")
        n_strobe, n_all = int(d["n_origins_strobe"].iloc[0]), int(d["n_origins"].iloc[0])
        phase = obs.get("c_landing_phase_over_T", np.nan)
        color = None
        for ax, name in zip(axes, ("c", "c_fluct"), strict=True):
            (line,) = ax.plot(d["t_over_T"], d[f"{name}_strobe_norm"], color=color, lw=1.2,
                              label=f"Γ = {gamma:g}: {n_strobe} strobe origins"
                              + (f", landings at {phase:.2f} T" if np.isfinite(phase) else ""))
            color = line.get_color()
            ax.plot(d["t_over_T"], _c_all(d, origins, name), ls="--", lw=0.8, color=color,
                    label=f"Γ = {gamma:g}: {n_all} origins, every phase")
            if np.isfinite(phase):
                for k in range(int(np.ceil(float(d["t_over_T"].iloc[-1]))) + 1):
                    if phase + k <= float(d["t_over_T"].iloc[-1]):
                        ax.axvline(phase + k, color=color, ls=":", lw=0.8)
    for ax in axes:
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set_xlabel("t / T  (strobe origins at the plate's lowest point)")
    axes[0].set_ylabel("c(t) / c(0)")
    axes[1].set_ylabel("c_fluct(t) / c_fluct(0)")
    axes[0].set_title("<v_x(0) v_x(t)>: origins once per period (solid), every phase (dashed)",
                      fontsize=9)
    axes[1].set_title("the same with each bin's mean V_x removed", fontsize=9)
    axes[0].legend(frameon=False, fontsize=7)
    return fig


def _r_delay(results: Path, opts: dict[str, Any], table: pd.DataFrame,
             gamma: float) -> pd.DataFrame:
    """r(V_x(t_a + delay), V_x(t_b)) per delay at ``gamma`` (figure system, first f): the
    mean over the independent seeds' r_delay.csv."""
    rows = _independent(table)
    rows = rows[(rows["system"] == opts["system"]) & (rows["f"] == rows["f"].min())
                & np.isclose(rows["Gamma"], gamma)]
    scans = [pd.read_csv(table_run_dir(results, opts["system"], row) / formats.R_DELAY)
             for _, row in rows.iterrows()]
    vx = pd.concat(scans)
    vx = vx[vx["field"] == "Vx"]
    return vx.groupby("delay_over_T", as_index=False)["r"].mean()


def fig_correlations(results: Path, opts: dict[str, Any], table: pd.DataFrame) -> plt.Figure:
    """Pearson r between V_x just after a collision and each field just before it (left);
    r(V_x) against the delay of t_a after the U peak, the source's t_a (delay 0, the
    table's) marked (middle); r(V_x) at delay 0 and 0.25 T against the V_x pattern's f/2
    line order (right)."""
    d = _by_gamma(table, opts)
    d = d[d["n_correlation_collisions"] > 0]
    values = d[[f"r_{n}" for n in FIELD_NAMES]].to_numpy()
    fig, (ax, ax_d, ax_o) = plt.subplots(
        1, 3, figsize=(17, 0.6 * max(len(d), 2) + 2.5), gridspec_kw={"width_ratios": [7, 4, 4]},
        layout="constrained")
    im = ax.imshow(values, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    for (i, j), v in np.ndenumerate(values):
        ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(FIELD_NAMES)), [FIELD_LABELS[n] for n in FIELD_NAMES])
    ax.set_yticks(range(len(d)), [f"Γ = {g:g}" for g in d["Gamma"]])
    fig.colorbar(im, ax=ax, label="r( V_x(t_a), field(t_b) )")
    ax.set_title("Correlation of V_x after a collision with the fields before it\n"
                 "(t_a: the first snapshot at or after the U peak)", fontsize=9)
    for gamma in d["Gamma"]:
        scan = _r_delay(results, opts, table, gamma)
        (line,) = ax_d.plot(scan["delay_over_T"], scan["r"], marker=".", label=f"Γ = {gamma:g}")
        ax_d.plot(scan["delay_over_T"].iloc[:1], scan["r"].iloc[:1], "o", ms=8,
                  color=line.get_color())
    ax_d.axvline(0, color="0.5", lw=0.8)
    ax_d.axvline(0.25, color="0.5", lw=0.8, ls=":")
    ax_d.axhline(0, color="0.7", lw=0.8)
    ax_d.set_xlabel("t_a delay after the U peak / T  (large dot: the source's t_a)")
    ax_d.set_ylabel("r( V_x(t_a + delay), V_x(t_b) )")
    ax_d.set_title("r(V_x) against the timing of t_a", fontsize=9)
    ax_d.legend(frameon=False, fontsize=7)
    order = d["wave_Vx_order_half"] if "wave_Vx_order_half" in d else pd.Series(
        np.nan, index=d.index)
    ax_o.plot(order, d["r_Vx"], "o", label="t_a at the U peak (the source's; the table's)")
    ax_o.plot(order, d["r_Vx_delay_quarter"], "s", mfc="none",
              label="t_a 0.25 T after the U peak")
    for o, r, g in zip(order, d["r_Vx"], d["Gamma"], strict=True):
        if np.isfinite(o) and np.isfinite(r):
            ax_o.annotate(f"Γ = {g:g}", (o, r), textcoords="offset points", xytext=(4, 4),
                          fontsize=7)
    shown = order[np.isfinite(order) & (order > 0)]
    if len(shown):
        ax_o.set_xscale("log")
        ax_o.set_xlim(float(shown.min()) / 1.5, float(shown.max()) * 1.5)
        ax_o.xaxis.set_major_locator(mticker.LogLocator(subs=(1, 2, 5)))
        ax_o.xaxis.set_major_formatter(mticker.FormatStrFormatter("%g"))
        ax_o.xaxis.set_minor_formatter(mticker.NullFormatter())
    ax_o.axhline(0, color="0.7", lw=0.8)
    ax_o.set_xlabel("V_x f/2 line order (power over noise)")
    ax_o.set_ylabel("r( V_x(t_a), V_x(t_b) )")
    ax_o.set_title("r(V_x) against the coherence of the f/2 flow", fontsize=9)
    ax_o.legend(frameon=False, fontsize=7)
    return fig
