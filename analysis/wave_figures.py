"""Figures of the wave analysis: a run's space–time images beside its folded spectrum, and
the amplitude against Γ with the onset fit."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis.onset import OnsetFit, amplitude_sigma, squared_sigma  # noqa: E402
from analysis.waves import (  # noqa: E402
    BAND,
    BAND_CENTRES,
    WAVE_FIELDS,
    WaveClassification,
    folded_spectrum,
)

FIELD_LABELS = {"s": "surface s (cm)", "Vx": "V_x (cm/s)", "m": "m (1/cm)", "h": "h (cm)"}
FIELD_COLOURS = {"s": "tab:red", "Vx": "tab:blue", "m": "tab:green", "h": "0.4"}


def spacetime(ax: plt.Axes, values: np.ndarray, t_over_T: np.ndarray, width: float,
               label: str, periods: int) -> None:
    """The last ``periods`` periods of the x-mean-removed field as an x–t image."""
    per = int(round(1.0 / float(np.median(np.diff(t_over_T)))))
    v = values[-periods * per:] - values[-periods * per:].mean(axis=1, keepdims=True)
    t = t_over_T[-periods * per:]
    lim = float(np.nanpercentile(np.abs(v), 99)) or 1.0
    im = ax.imshow(v.T, aspect="auto", origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim,
                   extent=(t[0], t[-1] + 1.0 / per, 0.0, width), interpolation="nearest")
    for k in np.arange(np.ceil(t[0]), t[-1] + 1):
        ax.axvline(k, color="k", lw=0.3, alpha=0.4)
    ax.set_xlabel("t / T")
    ax.set_ylabel("x (cm)")
    ax.set_title(label + " − its x-mean", fontsize=9)
    plt.colorbar(im, ax=ax, fraction=0.05, pad=0.02)


def draw_spectrum(ax: plt.Axes, fields: dict[str, np.ndarray], t_over_T: np.ndarray,
                  result: WaveClassification) -> None:
    """The folded spectrum of every field (power over n, normalised by its off-band
    median) with each field's orders, the f/4, f/2 and static bands shaded."""
    for name in WAVE_FIELDS:
        if name not in fields:
            continue
        sp = folded_spectrum(fields[name], t_over_T)
        total = sp.power.sum(axis=0)
        off = np.ones_like(sp.eps, bool)
        for c in BAND_CENTRES.values():
            off &= np.abs(sp.eps - c) > max(BAND, 1.0 / sp.periods)
        o = result.fields[name]
        ax.semilogy(sp.eps, total / np.median(total[off]), color=FIELD_COLOURS[name],
                    label=f"{name}: line {o.line:.3g} at ε = {o.line_eps:.3f} (n = "
                          f"{o.line_n}), static {o.static:.3g} → {o.state}")
    for c in BAND_CENTRES.values():
        ax.axvspan(c - BAND, c + BAND, color="0.85", zorder=0)
    ax.set_xlim(0, 0.5)
    ax.set_xlabel("ε (cycles per period, folded: f/4 at 1/4, f/2 at 1/2)")
    ax.set_ylabel("Σ_n Q(n, ε) / off-band median")
    ax.legend(fontsize=7, title="orders (band-wide, max over n)", title_fontsize=7)


def run_figure(fields: dict[str, np.ndarray], t_over_T: np.ndarray, width: float,
               result: WaveClassification, title: str, path: Path,
               periods_shown: int = 12) -> None:
    """One run: s and V_x space–time images (last ``periods_shown`` steady periods), the
    folded spectrum of every field (power over n, normalised by its off-band median), and
    Q(n, ε) of the deciding field, with the f/4, f/2 and static bands shaded."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5))
    spacetime(axes[0, 0], fields["s"], t_over_T, width, FIELD_LABELS["s"], periods_shown)
    spacetime(axes[1, 0], fields["Vx"], t_over_T, width, FIELD_LABELS["Vx"], periods_shown)
    draw_spectrum(axes[0, 1], fields, t_over_T, result)
    ax = axes[1, 1]
    name = result.deciding_field or result.amplitude_field
    sp = folded_spectrum(fields[name], t_over_T)
    im = ax.imshow(np.log10(sp.power + 1e-300), aspect="auto", origin="lower",
                   extent=(0, 0.5 + 1.0 / sp.periods, sp.n[0] - 0.5, sp.n[-1] + 0.5),
                   cmap="magma", interpolation="nearest")
    plt.colorbar(im, ax=ax, fraction=0.05, pad=0.02, label="log10 Q")
    ax.set_xlabel("ε (cycles per period)")
    ax.set_ylabel("wavenumber index n (k = 2πn/W)")
    ax.set_title(f"Q(n, ε) of {name}", fontsize=9)
    w, a = result.wavelength, result.amplitude
    fig.suptitle(
        f"{title}: state {result.state}{' (' + result.detail + ')' if result.detail else ''}"
        f", decided by {result.deciding_field or '—'}; {result.band} pattern of "
        f"{result.amplitude_field}: A = {a.amplitude:.3f} ± {a.spread:.3f} cm, "
        f"n = {w.n}, λ = {w.wavelength:.2f} cm [{w.wavelength_min:.2f}, "
        f"{w.wavelength_max:.2f}]; {result.periods} periods", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def onset_figure(gamma: np.ndarray, amplitude: np.ndarray, spread: np.ndarray,
                 fit: OnsetFit | None, title: str, path: Path,
                 blocks: np.ndarray | float | None = None) -> None:
    """A² against Γ with the fitted A² = b + a · max(Γ − Γ_c, 0) and Γ_c ± its error; the
    error bars are σ(A²) of each run's A (spread over ``blocks`` blocks, analysis.onset)."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
    sigma = amplitude_sigma(spread, blocks)
    ax.errorbar(gamma, amplitude**2, yerr=squared_sigma(amplitude, sigma), fmt="o", ms=4,
                capsize=2)
    if fit is not None:
        g = np.linspace(np.min(gamma), np.max(gamma), 400)
        ax.plot(g, fit.background + fit.slope * np.clip(g - fit.gamma_c, 0, None), "k-",
                label=f"Γ_c = {fit.gamma_c:.2f} ± {fit.gamma_c_err:.2f}")
        ax.axvspan(fit.gamma_c - fit.gamma_c_err, fit.gamma_c + fit.gamma_c_err,
                   color="0.85", zorder=0)
        ax.legend(fontsize=8)
    ax.set_xlabel("Γ")
    ax.set_ylabel("A² (cm²)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
