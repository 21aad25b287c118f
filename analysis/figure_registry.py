"""The figure registry: every figure's stem and drawing function, the figures a config
leaves with nothing to show, and drawing them all (the Snakefile's figures rule).

A new figure is a function ``(results, opts, table) -> Figure`` in analysis/figures.py
(one run or Γ at a time) or analysis/sweep_figures.py (across the sweep), plus one line
in :data:`FIGURES`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from analysis.fields import bin_edges
from analysis.observables import MIN_BINS

if TYPE_CHECKING:
    import matplotlib.pyplot as plt
    import pandas as pd

#: Figure stem → its drawing function, as "module:function" (each stem is written as PDF
#: and PNG). Named, not imported: the Snakefile reads the stems and :func:`skipped` in
#: every job process it starts, and the drawing modules import matplotlib (3 s a process);
#: only :func:`draw_all` imports them (:func:`drawer`).
FIGURES: dict[str, str] = {
    "fig1_U_t": "analysis.figures:fig_u_t",
    "fig2_Vx_spacetime": "analysis.figures:fig_spacetime",
    "fig3_U_a": "analysis.figures:fig_u_a",
    "fig4_peak_U_collision_velocity": "analysis.figures:fig_peaks",
    "fig5_tau": "analysis.figures:fig_tau",
    "fig6_phase_diagram": "analysis.sweep_figures:fig_phase",
    "fig7_c_t": "analysis.figures:fig_c_t",
    "fig8_correlations": "analysis.figures:fig_correlations",
    "fig9_wave_amplitude": "analysis.sweep_figures:fig_amplitude",
    "fig10_dispersion": "analysis.sweep_figures:fig_dispersion",
    "fig11_wave_states": "analysis.sweep_figures:fig_wave_states",
    "fig12_tube_flights": "analysis.sweep_figures:fig_tube",
    "fig13_reversal": "analysis.landing_figures:fig_reversal",
    "fig14_peak_U_impact": "analysis.landing_figures:fig_impact",
    "fig15_contact_rate": "analysis.sweep_figures:fig_contact_rate",
}


def drawer(stem: str) -> Callable[[Path, dict[str, Any], pd.DataFrame], plt.Figure]:
    """The drawing function ``(results, opts, table) -> Figure`` of figure ``stem``."""
    module, name = FIGURES[stem].split(":")
    return getattr(importlib.import_module(module), name)


def skipped(cfg: dict[str, Any]) -> dict[str, str]:
    """The figures a config leaves with nothing to show, and why: {stem: reason}.

    The correlation table needs a Γ of the figure system at most
    ``analysis.correlation_max_gamma`` and at least ``observables.MIN_BINS`` x bins.
    """
    opts, analysis = cfg["figures"], cfg["analysis"]
    sysc = cfg["systems"][opts["system"]]
    n_bins, _ = bin_edges(sysc["W"], analysis["bin_width"])
    out = {}
    if n_bins < MIN_BINS:
        out["fig8_correlations"] = (f"system '{opts['system']}' has {n_bins} bins of "
                                    f"analysis.bin_width across W = {sysc['W']:g} cm; field "
                                    f"correlations need {MIN_BINS}")
    elif min(sysc["Gamma"]) > analysis["correlation_max_gamma"]:
        out["fig8_correlations"] = (f"no Γ of system '{opts['system']}' is at most "
                                    f"analysis.correlation_max_gamma = "
                                    f"{analysis['correlation_max_gamma']:g}")
    if not cfg["vibrate"].get("contact_forces"):
        out["fig15_contact_rate"] = ("vibrate.contact_forces is off: no per-disk contact "
                                     "data for dU/dt = z·j")
    if opts.get("tube_system") is None:
        out["fig12_tube_flights"] = "no narrow-tube system (figures.tube_system)"
    for stem, key in (("fig1_U_t", "U_t_gammas"), ("fig3_U_a", "U_a_gammas"),
                      ("fig7_c_t", "c_t_gammas")):
        if not opts[key]:
            out[stem] = f"figures.{key} is empty (list a swept Γ, or leave the key out)"
    return out


def figure_files(folder: str, skip: dict[str, str] | None = None) -> list[str]:
    """Every file the figures rule writes (the figures of ``skip`` left out)."""
    return [f"{folder}/{stem}.{ext}" for stem in FIGURES if stem not in (skip or {})
            for ext in ("pdf", "png")]


def _save(fig: plt.Figure, folder: Path, stem: str) -> None:
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    for ext in ("pdf", "png"):
        fig.savefig(folder / f"{stem}.{ext}", dpi=150, bbox_inches="tight")
    plt.close(fig)


def draw_all(table_csv: Path, results: Path, out: Path, opts: dict[str, Any],
             skip: dict[str, str] | None = None) -> None:
    """Draw every figure of :data:`FIGURES` into ``out``, except those of ``skip``."""
    import pandas as pd

    # copy(): pandas 3 reads a CSV into one block per column, and each column the figures
    # add to such a frame draws a PerformanceWarning ("highly fragmented") into the log
    table = pd.read_csv(table_csv).copy()
    for stem in FIGURES:
        if stem not in (skip or {}):
            _save(drawer(stem)(results, opts, table), out, stem)
