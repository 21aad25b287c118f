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
        "skin": 0.2 * radius, "moving": False, "legacy_wall": legacy_wall,
        "every": 10, "steps": round(duration / params["timestep"]), "out_file": out.name,
    }))
    run_lammps(deck, workdir / "sliding.log", 1, [out])
    t, vx, omega, y = np.loadtxt(out, unpack=True)
    return {"t": t, "vx": vx, "omega": omega, "y": y}


def binary_collision(
    params: dict[str, Any], workdir: Path, r1: float, r2: float | None, v_rel: float = 20.0,
    b: float = 0.0,
) -> dict[str, Any]:
    """One collision without gravity: disk 1 (radius ``r1``) hits disk 2 (``r2``) moving
    along +x, or falls onto the fixed plate when ``r2`` is None.

    Parameters
    ----------
    v_rel : float
        Approach speed (cm/s).
    b : float
        Impact parameter (cm) of a disk–disk collision.

    Returns
    -------
    dict
        ``e`` (normal restitution), ``duration`` (s, steps in contact × dt), and for the
        disk–disk case the total momentum and angular momentum before and after,
        ``P0``, ``P1`` (g cm/s, 2-vectors) and ``L0``, ``L1`` (g cm²/s, about the origin,
        spin I ω with I = m a²/2 included).
    """
    from analysis.readers import iter_tables  # the analysis owns dump parsing

    workdir.mkdir(parents=True, exist_ok=True)
    wall = r2 is None
    gap = 0.05 * r1  # start just apart: contact within a few hundred steps
    if wall:
        disks = [{"x": 0.5, "y": r1 + gap, "radius": r1, "vx": 0.0, "vy": -v_rel}]
        width, height = 1.0, 1.0
    else:
        disks = [{"x": 1.0, "y": 0.5, "radius": r1, "vx": 0.5 * v_rel, "vy": 0.0},
                 {"x": 1.0 + np.sqrt((r1 + r2) ** 2 - b**2) + gap, "y": 0.5 + b, "radius": r2,
                  "vx": -0.5 * v_rel, "vy": 0.0}]
        width, height = 4.0, 2.0
    m_e = float(physics.disk_mass(r1, params["particles"]["areal_density"]))
    if not wall:
        m_e = physics.reduced_mass(
            m_e, float(physics.disk_mass(r2, params["particles"]["areal_density"])))
    t_c = physics.contact_time(params["contact"]["k_n"], params["contact"]["gamma_n"], m_e)
    steps = round((3.0 * t_c + 2.0 * gap / v_rel) / params["timestep"])
    deck, out = workdir / "collision.lmp", workdir / "collision.dump"
    deck.write_text(render("collision.lmp.j2", {
        **params, "gravity": 0.0, "moving": False, "wall": wall, "disks": disks,
        "W": width, "H": height, "skin": 0.2 * r1, "every": 1, "steps": steps,
        "out_file": out.name,
    }))
    run_lammps(deck, workdir / "collision.log", len(disks), [out])
    frames = [table for _, _, _, table in iter_tables(out)]
    data = np.array(frames)  # (frames, disks, [id radius mass x y vx vy omegaz])
    rad, mass, x, y, vx, vy, w = (data[:, :, k] for k in range(1, 8))
    dt = params["timestep"]
    if wall:
        touching = y[:, 0] - rad[:, 0] < 0.0
        e = -vy[-1, 0] / vy[0, 0]
        return {"e": float(e), "duration": float(touching.sum() * dt), "t_c": t_c}
    dist = np.hypot(x[:, 1] - x[:, 0], y[:, 1] - y[:, 0])
    touching = dist < rad[:, 0] + rad[:, 1]
    k = int(np.argmax(touching))  # first step in contact: the normal of the impact
    n = np.array([x[k, 1] - x[k, 0], y[k, 1] - y[k, 0]])
    n /= np.linalg.norm(n)

    def vn(i):
        return (vx[i, 1] - vx[i, 0]) * n[0] + (vy[i, 1] - vy[i, 0]) * n[1]

    def momenta(i):
        p = np.array([np.sum(mass[i] * vx[i]), np.sum(mass[i] * vy[i])])
        spin = 0.5 * mass[i] * rad[i] ** 2 * w[i]
        return p, float(np.sum(mass[i] * (x[i] * vy[i] - y[i] * vx[i]) + spin))

    p0, l0 = momenta(0)
    p1, l1 = momenta(-1)
    return {"e": float(-vn(-1) / vn(0)), "duration": float(touching.sum() * dt), "t_c": t_c,
            "P0": p0, "P1": p1, "L0": l0, "L1": l1}
