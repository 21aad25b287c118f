"""Frictional side walls: the plate's contact law on vertical planes at x = 0 and x = W,
moving with the plate (docs/model.md, "the narrow tube with frictional side walls")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from decks import pack as packing
from decks import stages
from decks.render import render
from decks.stages import deck_context
from decks.verification import run_disks
from granwave import engines
from granwave.config import load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import ENGINES, tiny_config

MU = 0.2
RADIUS = 0.1
V_N = 10.0  # cm/s towards the wall


def _impact(params, workdir, side: str, vt: float, moving_wall: float = 0.0):
    """One mean disk without gravity hitting the wall at x = 0 (``side`` lo) or x = 1 (hi)
    at V_N with tangential (vertical) speed ``vt``. With ``moving_wall`` (cm/s) the walls
    wiggle vertically in the lab frame with that peak speed, and the disk arrives a quarter
    period in, when the wall moves up at nearly that speed. Every step is recorded."""
    gap = 0.005
    ctx = {"walls": "frictional"}
    arrival = gap / V_N
    if moving_wall:
        period = 0.01  # the 0.5 ms contact spans 0.3 rad of the wiggle around its peak speed
        ctx.update(moving=True, frame="lab", amplitude=moving_wall * period / (2 * math.pi),
                   period=period)
        arrival = period / 4 - 2.5e-4
    x0 = RADIUS + V_N * arrival
    disk = {"x": x0 if side == "lo" else 1.0 - x0, "y": 0.5, "radius": RADIUS,
            "vx": -V_N if side == "lo" else V_N, "vy": vt}
    steps = round((arrival + 3 * 5e-4) / params["timestep"])
    r = run_disks(params, workdir, [disk], wall=False, gravity=0.0, steps=steps, every=1,
                  box=(1.0, 1.0), context=ctx)
    x, vx, vy, w = (r[k][:, 0] for k in ("x", "vx", "vy", "omegaz"))
    gap_now = x - RADIUS if side == "lo" else 1.0 - RADIUS - x
    return {"touch": gap_now < 0, "vx": vx, "vy": vy, "omega": w}


def _coulomb_ratio(run) -> np.ndarray:
    """|Δv_t| / |Δv_n| of each recorded step inside the contact: μ while the disk slides."""
    i = np.nonzero(run["touch"])[0]
    dvx, dvy = np.diff(run["vx"])[i[0]:i[-1]], np.diff(run["vy"])[i[0]:i[-1]]
    return np.abs(dvy) / np.abs(dvx)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("side", ["lo", "hi"])
def test_wall_friction_is_coulomb(engine, side, tmp_path):
    """A disk hitting a resting wall with vertical speed 30 cm/s slides throughout the
    contact (its contact point would need 3 μ (1 + e) V_N = 6.5 cm/s to stop): the wall's
    friction decelerates it at μ times the normal deceleration, step by step, and spins it."""
    params = relax_params(load_config(tiny_config(engine={"name": engine})), "tiny", 1)
    run = _impact(params, tmp_path, side, vt=30.0)
    assert run["touch"].sum() > 500  # the 0.5 ms contact, resolved in ~1000 steps
    ratio = _coulomb_ratio(run)
    # sliding: F_t = μ |F_n| exactly; only the first ~2 % of the contact (the history
    # spring loading up to the Coulomb cap) and the step where F_n changes sign differ
    on_cap = np.abs(ratio - MU) < 1e-6 * MU
    assert on_cap.mean() > 0.95
    assert np.median(ratio) == pytest.approx(MU, rel=1e-9)
    # it loses vertical speed (friction opposes the slip), never gains it
    assert np.all(np.diff(run["vy"]) <= 1e-12)
    dvy = run["vy"][-1] - run["vy"][0]
    assert dvy < -0.1 * MU * V_N
    # the same friction torque spins it: I Δω = a m Δv_t with I = m a²/2, so a Δω = 2 |Δv_t|
    # (LAMMPS to 1e-9; LIGGGHTS 0.2 % less: its lever arm is shortened by the overlap)
    spin = abs(run["omega"][-1]) * RADIUS
    assert spin == pytest.approx(2.0 * abs(dvy), rel=5e-3)
    # normal restitution of the wall is the plate's (e_pw = 0.080 analytic)
    assert abs(run["vx"][-1] / run["vx"][0]) == pytest.approx(0.080, abs=0.002)


def test_moving_wall_drags_the_disk(tmp_path):
    """LAMMPS lab frame: the walls wiggle with the plate (wiggle y on an xplane keeps the
    plane in place and gives it the plate's velocity). A disk arriving without vertical
    speed is dragged up at the Coulomb rate; resting walls leave it without any."""
    params = relax_params(load_config(tiny_config()), "tiny", 1)
    dragged = _impact(params, tmp_path / "lab", "lo", vt=0.0, moving_wall=50.0)
    ratio = _coulomb_ratio(dragged)
    assert (np.abs(ratio - MU) < 1e-6 * MU).mean() > 0.95
    assert np.all(np.diff(dragged["vy"]) >= -1e-12)
    assert dragged["vy"][-1] > 0.2 * MU * V_N
    resting = _impact(params, tmp_path / "rest", "lo", vt=0.0)
    assert np.all(resting["vy"] == 0.0)


def _commands(deck: str) -> str:
    """The deck without its comment lines."""
    return "\n".join(ln for ln in deck.splitlines() if not ln.lstrip().startswith("#"))


def _decks(engine: str, frame: str, walls: str,
           wall_style: str = "plugin") -> tuple[str, str]:
    system = {"W": 1.0, "N": 10, "Gamma": [3.0], "f": [10.0], "walls": walls}
    cfg = load_config(tiny_config(systems={"tiny": system}, engine={
        "name": engine, "frame": frame, **({"wall_style": wall_style}
                                            if engine == "lammps" else {})}))
    params = vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))
    rec = engines.engine(engine)
    relax = render(rec.template("relax"), {**deck_context(relax_params(cfg, "tiny", 1)),
                                    "data_file": "p", "restart_file": "r"})
    vibrate = render(rec.template("vibrate"), {**deck_context(params), "restart_file": "r",
                                        "series_file": "s", "dump_file": "d",
                                        "thermo_every": 10, "resume": 0, "final_file": "f"})
    return _commands(relax), _commands(vibrate)


@pytest.mark.parametrize("frame", ["lab", "plate"])
@pytest.mark.parametrize("wall_style", ["plugin", "lammps"])
def test_lammps_decks_render_walls(frame, wall_style):
    relax, vibrate = _decks("lammps", frame, "frictional", wall_style)
    for deck in (relax, vibrate):
        assert "{{" not in deck and "{%" not in deck
        if wall_style == "lammps":
            assert deck.count("fix             walls all wall/gran granular hooke "
                              "10000000.0 10000.0") == 1
            assert "damping mass_velocity xplane 0.0 1.0" in deck
            assert "plugin load" not in deck
        else:  # the plugin's wall in LAMMPS's rule, the plugin loaded before the restart
            assert deck.count("fix             walls all wall/gran/total 10000000.0 "
                              "10000.0 10000000.0 0.2 &\n                xplane 0.0 1.0") == 1
            assert deck.count("history rescaled") == 2  # the plate's and the walls'
            assert deck.index("plugin load") < deck.index("wall/gran/total")
    assert "boundary        f fm p" in relax  # the vibrate deck's boundary is the restart's
    assert "wiggle" not in relax
    amplitude = 3.0 * 981.0 / (4 * math.pi**2 * 100.0)
    walls = vibrate[vibrate.index("fix             walls"):]
    walls = walls[:walls.index("\n\n")] if "\n\n" in walls else walls
    if frame == "lab":  # the plate and the walls wiggle alike
        assert f"wiggle y {amplitude} 0.1" in walls
        assert vibrate.count(f"wiggle y {amplitude} 0.1") == 2
    else:
        assert "wiggle" not in vibrate and "v_geff" in vibrate
    periodic, _ = _decks("lammps", frame, "periodic")
    assert "boundary        p fm p" in periodic and "xplane" not in periodic


def test_liggghts_decks_render_walls():
    relax, vibrate = _decks("liggghts", "plate", "frictional")
    for deck in (relax, vibrate):
        assert "{{" not in deck and "{%" not in deck
        assert "primitive type 1 xplane 0.0" in deck and "primitive type 1 xplane 1.0" in deck
    assert "boundary        f fm p" in relax
    periodic, _ = _decks("liggghts", "plate", "periodic")
    assert "boundary        p fm p" in periodic and "xplane" not in periodic


def test_pack_inside_walls(tmp_path):
    system = {"W": 1.0, "N": 25, "Gamma": [3.0], "f": [10.0], "walls": "frictional"}
    params = relax_params(load_config(tiny_config(systems={"tiny": system})), "tiny", 1)
    packing.pack(params, tmp_path / "a.data")
    rows = np.loadtxt(tmp_path / "a.data", skiprows=11)
    radius, x, y = rows[:, 2] / 2, rows[:, 4], rows[:, 5]
    assert np.all(x - radius >= 0) and np.all(x + radius <= 1.0)
    dist = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    np.fill_diagonal(dist, np.inf)
    assert np.all(dist >= radius[:, None] + radius[None, :])


@pytest.mark.parametrize("engine", ENGINES)
def test_walled_pile_relaxes_and_vibrates(engine, tmp_path):
    """A real 10-disk pile packed, settled and shaken between the walls: no disk is lost
    (x is fixed, so one that passed a wall would be), and every disk stays inside."""
    system = {"W": 1.0, "N": 10, "Gamma": [3.0], "f": [10.0], "walls": "frictional"}
    cfg = load_config(tiny_config(systems={"tiny": system}, engine={"name": engine},
                                  relax={"steps": 150000}, vibrate={"periods": 0.5}))
    params = relax_params(cfg, "tiny", 1)
    stages.pack(params, tmp_path / "pack.data", tmp_path / "pack.json")
    stages.relax(params, tmp_path / "pack.data", tmp_path / "relax")
    run = tmp_path / "vib"
    stages.vibrate(vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0)),
                   tmp_path / "relax" / "relax.restart", run)
    from analysis.readers import iter_tables

    for _, _, names, table in iter_tables(run / "dump.lammpstrj.gz"):
        x, r = table[:, names.index("x")], table[:, names.index("radius")]
        assert np.all(x - r > -0.05 * r) and np.all(x + r < 1.0 + 0.05 * r)
