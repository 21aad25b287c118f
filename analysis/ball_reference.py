"""Fig. 12's reference: the exact inelastic ball's steady flights against Γ.

The ball (granwave/bouncing_ball.py through :func:`analysis.flight.exact_flights`) needs only
the tube system's contact law, its disks and its Γ range, all of which the config states,
so the workflow computes it in a job of its own (the Snakefile's ``exact_ball`` rule) beside
the engine runs instead of in the figures job at the end, which it used to hold for about a
minute. The flight time in periods depends on Γ and e alone (not on f or g).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis import flight as fl
from granwave import physics
from granwave.plan import points, vibrate_params

#: Steady flights drawn per Γ, and the Γ step of the grid.
FLIGHTS_PER_GAMMA = 16
GAMMA_STEP = 0.02
#: The reference's columns: restitution, Γ and one steady flight's duration in periods.
COLUMNS = ("e", "Gamma", "flight_over_T")


def gamma_grid(gammas: list[float], step: float = GAMMA_STEP) -> np.ndarray:
    """Γ from 0.2 below the lowest swept Γ (at least 1.2, where the ball first leaves the
    plate at Γ > 1) to 0.2 above the highest, in steps of ``step``."""
    lo, hi = min(gammas), max(gammas)
    return np.round(np.arange(max(1.2, lo - 0.2), hi + 0.21, step), 3)


def plate_restitution(params: dict[str, Any]) -> float:
    """e_pw of a mean disk on the plate under the run parameters' contact law."""
    p, c = params["particles"], params["contact"]
    mass = float(physics.disk_mass(p["radius_mean"], p["areal_density"]))
    return physics.restitution(c["k_n"], c["gamma_n"], mass)


def flights(params: dict[str, Any], gammas: list[float], step: float = GAMMA_STEP
            ) -> pd.DataFrame:
    """The exact ball's steady flights (:data:`COLUMNS`) over :func:`gamma_grid` of
    ``gammas`` and ``step``, for e = e_pw (:func:`plate_restitution` of ``params``, a
    vibrate point's parameters) and for the completely inelastic ball e = 0."""
    f, g = float(params["f"]), float(params["gravity"])
    parts = []
    for e in (plate_restitution(params), 0.0):
        for gamma in gamma_grid(gammas, step):
            d = fl.exact_flights(float(gamma), e, f, g, FLIGHTS_PER_GAMMA).duration * f
            parts.append(pd.DataFrame({"e": e, "Gamma": gamma, "flight_over_T": d}))
    return pd.concat(parts, ignore_index=True)[list(COLUMNS)]


def for_config(cfg: dict[str, Any]) -> tuple[dict[str, Any], list[float]]:
    """What :func:`flights` needs for the config's ``figures.tube_system``: the parameters
    of its first point at its lowest f (the contact law, the disks and g are the same at
    every point) and its swept Γ."""
    name = cfg["figures"]["tube_system"]
    f0 = min(cfg["systems"][name]["f"])
    first = next(pt for pt in points(cfg) if pt.system == name and pt.f == f0)
    return vibrate_params(cfg, first), list(cfg["systems"][name]["Gamma"])


def write(params: dict[str, Any], gammas: list[float], path: Path) -> None:
    """Write :func:`flights` to ``path`` (CSV; pandas writes each float to the last bit)."""
    flights(params, gammas).to_csv(path, index=False)


def read(path: Path) -> pd.DataFrame:
    """The reference :func:`write` wrote, checked for its columns and finite values."""
    table = pd.read_csv(path)
    if (any(c not in table for c in COLUMNS) or not len(table)
            or not np.isfinite(table[list(COLUMNS)].to_numpy(float)).all()):
        raise ValueError(f"{path}: not an exact-ball reference (columns "
                         f"{', '.join(COLUMNS)}, finite, at least one row); remove it and "
                         f"run snakemake again")
    return table
