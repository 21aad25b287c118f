"""The paper's figures, drawn from the per-run CSVs and the aggregate table."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from granwave.config import point_key  # noqa: E402

#: Figure stems; each is written as PDF and PNG.
STEMS = ("fig1_U_t",)


def figure_files(folder: str) -> list[str]:
    """Every file the figures rule writes."""
    return [f"{folder}/{stem}.{ext}" for stem in STEMS for ext in ("pdf", "png")]


def _save(fig: plt.Figure, folder: Path, stem: str) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for ext in ("pdf", "png"):
        fig.savefig(folder / f"{stem}.{ext}", dpi=150, bbox_inches="tight")
    plt.close(fig)


def fig_u_t(results: Path, out: Path, opts: dict[str, Any], table: pd.DataFrame) -> None:
    """Fig. 1: U(t)/(2πAf) over the first periods for the chosen Γ (offset), with p(t)."""
    fig, (ax_u, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5),
                                     gridspec_kw={"height_ratios": [2, 1]})
    rows = table[table["system"] == opts["system"]]
    seed = int(rows["seed"].min())
    offset = 0.0
    for gamma in opts["U_t_gammas"]:
        f = float(rows.loc[rows["Gamma"] == gamma, "f"].iloc[0])
        run = results / opts["system"] / f"seed{seed}" / point_key(gamma, f)
        d = pd.read_csv(run / "U_p.csv")
        d = d[d["t_over_T"] <= opts["periods_shown"]]
        ax_u.plot(d["t_over_T"], d["U"] + offset, lw=0.8,
                  label=f"Γ = {gamma:g}" + (f" (+{offset:.2f})" if offset else ""))
        ax_p.plot(d["t_over_T"], d["p_per_width"], lw=0.6, label=f"Γ = {gamma:g}")
        offset += 1.2 * float(d["U"].max())
    ax_u.set_ylabel("U / (2πAf)")
    ax_u.legend(frameon=False)
    ax_p.set_ylabel("p(t) / W  (dyn/cm)")
    ax_p.set_xlabel("t / T")
    ax_u.set_title(f"Mean horizontal speed and plate force, system '{opts['system']}'")
    _save(fig, out, "fig1_U_t")


def draw_all(table_csv: Path, results: Path, out: Path, opts: dict[str, Any]) -> None:
    """Draw every figure of :data:`STEMS` into ``out``."""
    table = pd.read_csv(table_csv)
    fig_u_t(results, out, opts, table)
