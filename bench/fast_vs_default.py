"""The fast profile against the default profile, in units of the default's seed spread.

For the main system at the Γ both profiles run, each observable's |fast − default| over
the standard deviation over seeds of the same observable on 60-period runs (the default
profile's length: bench/results/convergence_runs.csv, 3 seeds, cut at 60 periods).
Inputs are the two profiles' results/aggregate.csv, each from a fresh-clone run:

    .venv/bin/python bench/fast_vs_default.py FAST/results/aggregate.csv \\
        DEFAULT/results/aggregate.csv [FAST_WALL_S DEFAULT_WALL_S]

Writes bench/results/fast_vs_default.{csv,json,md}.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import RESULTS, write_results  # noqa: E402

OBSERVABLES = ("peak_U", "collision_velocity", "tau_over_T", "tau_floor_over_T", "r_Vx",
               "r_dVy", "r_dm", "r_dh", "wave_amplitude", "flight_median_over_T")
#: The default profile's run length, at which the seed spread is taken.
PERIODS = 60


def compare(fast: pd.DataFrame, default: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (Γ, observable) of the main system that both profiles ran."""
    fast = fast[fast["system"] == "main"].set_index("Gamma")
    default = default[default["system"] == "main"].set_index("Gamma")
    runs = runs[runs["periods"] == PERIODS]
    rows = []
    for gamma in sorted(set(fast.index) & set(default.index) & set(runs["Gamma"])):
        for name in OBSERVABLES:
            spread = float(runs.loc[runs["Gamma"] == gamma, name].std(ddof=1))
            f, d = float(fast.loc[gamma, name]), float(default.loc[gamma, name])
            rows.append({"Gamma": gamma, "observable": name, "fast": f, "default": d,
                         "seed_std": spread,
                         "deviation_in_seed_std": abs(f - d) / spread if spread > 0 else np.nan})
    return pd.DataFrame(rows)


def main() -> None:
    fast, default = (pd.read_csv(p) for p in sys.argv[1:3])
    walls = [float(w) for w in sys.argv[3:5]]
    table = compare(fast, default, pd.read_csv(RESULTS / "convergence_runs.csv"))
    worst = table.loc[table["deviation_in_seed_std"].idxmax()]
    states = {g: (f, d) for g, f, d in zip(
        fast.loc[fast["system"] == "main", "Gamma"], fast.loc[fast["system"] == "main",
                                                           "wave_state"],
        default.set_index(["system", "Gamma"]).loc["main"].reindex(
            fast.loc[fast["system"] == "main", "Gamma"])["wave_state"], strict=True)}
    lines = ["# The fast profile against the default", "",
             "|fast − default| over the default's seed-to-seed spread (std over 3 seeds of "
             f"{PERIODS}-period runs, bench/results/convergence_runs.csv), main system.", "",
             table.round(4).to_markdown(index=False), "",
             f"Largest deviation: {worst['deviation_in_seed_std']:.2f} seed std "
             f"({worst['observable']} at Γ = {worst['Gamma']:g}).",
             "Wave states (fast, default): " + ", ".join(
                 f"Γ = {g:g}: {f} / {d}" for g, (f, d) in states.items()) + "."]
    if walls:
        lines.append(f"Wall time on 2 cores, fresh clones: fast {walls[0]:.0f} s, "
                     f"default {walls[1]:.0f} s.")
    write_results("fast_vs_default", table, "\n".join(lines),
                  {"worst": worst.to_dict(), "wall_s": walls})
    print("\n".join(lines))


if __name__ == "__main__":
    main()
