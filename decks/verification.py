"""Small verification scenes run on the real engine: the sliding disk."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from decks.engine import run_lammps
from decks.render import render
from granwave import physics


def sliding_disk(
    params: dict[str, Any], workdir: Path, v0: float = 5.0, duration: float = 0.03,
    legacy_wall: bool = False,
) -> dict[str, np.ndarray]:
    """Run one disk of mean radius sliding at ``v0`` (cm/s) on the fixed plate.

    It starts at its equilibrium overlap m g / k_n so that no normal bounce disturbs the
    friction. Returns the arrays ``t`` (s), ``vx`` (cm/s), ``omega`` (rad/s), ``y`` (cm).
    """
    workdir.mkdir(parents=True, exist_ok=True)
    radius = params["particles"]["radius_mean"]
    mass = float(physics.disk_mass(radius, params["particles"]["areal_density"]))
    y0 = radius - mass * params["gravity"] / params["contact"]["k_n"]
    deck = workdir / "sliding.lmp"
    out = workdir / "sliding.txt"
    deck.write_text(render("sliding.lmp.j2", {
        **params, "W": 8 * radius, "radius": radius, "y0": y0, "v0": v0,
        "skin": 0.2 * radius, "amplitude": 0.0, "legacy_wall": legacy_wall,
        "every": 10, "steps": round(duration / params["timestep"]), "out_file": out.name,
    }))
    run_lammps(deck, workdir / "sliding.log", 1, [out])
    t, vx, omega, y = np.loadtxt(out, unpack=True)
    return {"t": t, "vx": vx, "omega": omega, "y": y}
