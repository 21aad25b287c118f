"""Small verification scenes on the real engines: binary collisions and the sliding disk.

Both run the ``disks`` deck of the configured engine (templates/disks.lmp.j2,
templates/liggghts/disks.lig.j2), which records every disk at every ``every`` steps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from decks.engine import run_engine
from decks.plugin import deck_plugin
from decks.render import render
from granwave import engines, physics

#: Columns of the verification dump, in order.
COLUMNS = ("id", "radius", "mass", "x", "y", "vx", "vy", "omegaz")


def run_disks(
    params: dict[str, Any], workdir: Path, disks: list[dict[str, float]], *, wall: bool,
    gravity: float, steps: int, every: int = 1, box: tuple[float, float] = (1.0, 1.0),
    legacy_wall: bool = False, context: dict[str, Any] | None = None,
) -> dict[str, np.ndarray]:
    """Run the verification deck on ``disks`` (dicts of x, y, radius, vx, vy); ``context``
    overrides deck variables last (e.g. moving side walls: walls, moving, frame, amplitude,
    period).

    Returns ``t`` (s, shape (frames,)) and each of :data:`COLUMNS` with shape
    (frames, disks).
    """
    from granwave.formats import iter_tables

    workdir.mkdir(parents=True, exist_ok=True)
    engine = params["engine"]["name"]
    rec = engines.engine(engine)
    deck = workdir / rec.deck_file("disks")
    out = workdir / "disks.dump"
    deck.write_text(render(rec.template("disks"), {
        **params, **deck_plugin(params), "gravity": gravity, "moving": False, "wall": wall,
        "disks": disks, "legacy_wall": legacy_wall, "W": box[0], "H": box[1],
        "skin": 0.2 * min(d["radius"] for d in disks), "every": every, "steps": steps,
        "out_file": out.name, **(context or {}),
    }))
    run_engine(deck, workdir / "disks.log", len(disks), [out], 1, engine)
    steps_seen, tables = [], []
    for step, _, names, table in iter_tables(out):
        if names != COLUMNS:
            raise ValueError(f"{out}: columns {names}, expected {COLUMNS}")
        steps_seen.append(step)
        tables.append(table)
    data = np.array(tables)
    result = {name: data[:, :, i] for i, name in enumerate(COLUMNS)}
    result["t"] = (np.array(steps_seen) - steps_seen[0]) * params["timestep"]
    return result


def sliding_disk(
    params: dict[str, Any], workdir: Path, v0: float = 5.0, duration: float = 0.03,
    legacy_wall: bool = False,
) -> dict[str, np.ndarray]:
    """One disk of mean radius sliding at ``v0`` (cm/s) on the fixed plate, without spin.

    It starts at its equilibrium overlap m g / k_n so that no normal bounce disturbs the
    friction. Returns the arrays ``t`` (s), ``vx`` (cm/s), ``omega`` (rad/s), ``y`` (cm).
    """
    radius = params["particles"]["radius_mean"]
    mass = float(physics.disk_mass(radius, params["particles"]["areal_density"]))
    y0 = radius - mass * params["gravity"] / params["contact"]["k_n"]
    disk = {"x": 4 * radius, "y": y0, "radius": radius, "vx": v0, "vy": 0.0}
    r = run_disks(params, workdir, [disk], wall=True, gravity=params["gravity"],
                  steps=round(duration / params["timestep"]), every=10,
                  box=(8 * radius, 1.0), legacy_wall=legacy_wall)
    return {"t": r["t"], "vx": r["vx"][:, 0], "omega": r["omegaz"][:, 0], "y": r["y"][:, 0]}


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
        ``e`` (normal restitution), ``duration`` (s, steps in contact × dt), ``t_c`` (the
        closed-form contact time), and for the disk–disk case the total momentum and
        angular momentum before and after, ``P0``, ``P1`` (g cm/s, 2-vectors) and ``L0``,
        ``L1`` (g cm²/s, about the origin, spin I ω with I = m a²/2 included).
    """
    wall = r2 is None
    gap = 0.05 * r1  # start just apart: contact within a few hundred steps
    density = params["particles"]["areal_density"]
    m_e = float(physics.disk_mass(r1, density))
    if wall:
        disks = [{"x": 0.5, "y": r1 + gap, "radius": r1, "vx": 0.0, "vy": -v_rel}]
        box = (1.0, 1.0)
    else:
        disks = [{"x": 1.0, "y": 0.5, "radius": r1, "vx": 0.5 * v_rel, "vy": 0.0},
                 {"x": 1.0 + np.sqrt((r1 + r2) ** 2 - b**2) + gap, "y": 0.5 + b, "radius": r2,
                  "vx": -0.5 * v_rel, "vy": 0.0}]
        box = (4.0, 2.0)
        m_e = physics.reduced_mass(m_e, float(physics.disk_mass(r2, density)))
    t_c = physics.contact_time(params["contact"]["k_n"], params["contact"]["gamma_n"], m_e)
    steps = round((3.0 * t_c + 2.0 * gap / v_rel) / params["timestep"])
    r = run_disks(params, workdir, disks, wall=wall, gravity=0.0, steps=steps, box=box)
    rad, mass, x, y, vx, vy, w = (r[k] for k in ("radius", "mass", "x", "y", "vx", "vy",
                                                 "omegaz"))
    dt = params["timestep"]
    if wall:
        touching = y[:, 0] - rad[:, 0] < 0.0
        return {"e": float(-vy[-1, 0] / vy[0, 0]), "duration": float(touching.sum() * dt),
                "t_c": t_c}
    touching = np.hypot(x[:, 1] - x[:, 0], y[:, 1] - y[:, 0]) < rad[:, 0] + rad[:, 1]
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
