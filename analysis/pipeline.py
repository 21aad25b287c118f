"""Per-run and sweep-level analysis entry points called by the Snakefile."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.readers import read_series
from decks.stages import read_json, write_json


def analyse_run(run_dir: Path, out_json: Path, out_csv: Path, opts: dict[str, Any]) -> None:
    """Observables of one vibrated run: U(t)/(2πAf) and p(t)/W as CSV, scalars as JSON."""
    params = read_json(run_dir / "params.json")
    s = read_series(run_dir / "series.txt")
    v0 = params["peak_plate_speed"]
    u = s["U"] / v0
    pd.DataFrame({
        "t": s["t"], "t_over_T": s["t"] * params["f"], "U": u, "p_per_width": s["p"] / params["W"],
        "y_plate": s["y_plate"], "com_y": s["com_y"],
    }).to_csv(out_csv, index=False)
    write_json(out_json, {
        "system": params["system"], "seed": params["seed"], "Gamma": params["Gamma"],
        "f": params["f"], "U_mean": float(np.mean(u)), "U_max": float(np.max(u)),
    })


def aggregate(obs_files: list[Path], out_csv: Path) -> pd.DataFrame:
    """One row per run: the scalar observables of the whole sweep."""
    table = pd.DataFrame([read_json(p) for p in obs_files])
    table = table.sort_values(["system", "seed", "f", "Gamma"]).reset_index(drop=True)
    table.to_csv(out_csv, index=False)
    return table
