"""Helpers shared by the benchmarks: configs for reduced scenes and result writing."""

from __future__ import annotations

import json
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pandas as pd

from decks import stages
from granwave.config import load_config
from granwave.formats import PACK_DATA, PACK_META, RELAX_DIR, RELAX_RESTART
from granwave.plan import Point, relax_params, vibrate_params

RESULTS = Path(__file__).resolve().parent / "results"


#: The benchmarks' runs are short (a fraction of a period to 25 periods), too short for
#: the transient detector's first-half search: runs of at least 4 periods skip a fixed 2
#: (the first take-off from rest), shorter ones none, and any steady remainder is
#: accepted, unless a bench says otherwise.
BENCH_MIN_STEADY = 0.01


def _bench_analysis(periods: float) -> dict[str, float]:
    return {"transient": 2 if periods >= 4 else 0, "min_steady_periods": BENCH_MIN_STEADY}


def scene_config(system: dict[str, Any], **top: Any) -> dict[str, Any]:
    """A validated config with one system ``bench`` and the paper's physics."""
    gammas = system["Gamma"]
    raw = {"systems": {"bench": system},
           "figures": {"system": "bench", "U_t_gammas": gammas[:1], "U_a_gammas": gammas[:1],
                       "c_t_gammas": gammas[:1], "spacetime_gamma": gammas[0]},
           "analysis": _bench_analysis(top.get("vibrate", {}).get("periods", 30))}
    raw.update(top)
    return load_config(raw)


def relaxed_pile(cfg: dict[str, Any], workdir: Path) -> Path:
    """Pack and relax the ``bench`` system (reused if already there); the restart path."""
    restart = workdir / RELAX_DIR / RELAX_RESTART
    if not restart.exists():
        workdir.mkdir(parents=True, exist_ok=True)
        params = relax_params(cfg, "bench", 1)
        stages.pack(params, workdir / PACK_DATA, workdir / PACK_META)
        stages.relax(params, workdir / PACK_DATA, workdir / RELAX_DIR)
    return restart


def vibrate_point(cfg: dict[str, Any], restart: Path, gamma: float, f: float,
                  workdir: Path) -> dict[str, Any]:
    """Vibrate the relaxed ``bench`` pile at (Γ, f); the run summary."""
    return stages.vibrate(vibrate_params(cfg, Point("bench", 1, gamma, f)), restart, workdir)


def machine() -> dict[str, Any]:
    """Where a benchmark ran: recorded beside its numbers."""
    lscpu = subprocess.run(["nproc"], capture_output=True, text=True, check=False).stdout
    return {"python": sys.version.split()[0], "platform": platform.platform(),
            "cores": lscpu.strip(), "date": time.strftime("%Y-%m-%d %H:%M:%S")}


def write_results(name: str, table: pd.DataFrame, summary: str,
                  extra: dict[str, Any] | None = None) -> None:
    """``results/<name>.csv``, ``<name>.json`` (machine + extra) and ``<name>.md``."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    table.to_csv(RESULTS / f"{name}.csv", index=False)
    (RESULTS / f"{name}.json").write_text(json.dumps(
        {"machine": machine(), **(extra or {}), "rows": table.to_dict("records")},
        indent=2, default=float) + "\n")
    (RESULTS / f"{name}.md").write_text(summary.rstrip() + "\n")
