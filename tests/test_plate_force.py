"""The series' plate force p (the force balance sum f_y + M g_eff, reduced on output steps)
is the plate's own force on the pile, as the wall's per-atom force store reports it."""

from __future__ import annotations

import numpy as np
import pytest

from decks import stages
from decks.engine import run_engine
from decks.render import render
from granwave import engines
from granwave.config import load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import ENGINES, tiny_config

#: Per engine: the wall keyword that stores its per-atom force, and that store's f_y.
STORE = {"lammps": (" contacts", "f_plate[3]"),
         "liggghts": (" store_force yes", "f_force_plate[2]")}


@pytest.mark.parametrize("frame", ["lab", "plate"])
@pytest.mark.parametrize("engine", ENGINES)
def test_series_p_is_the_walls_force(tmp_path, engine, frame):
    if engine == "liggghts" and frame == "lab":
        pytest.skip("LIGGGHTS runs in the plate frame only")
    # LAMMPS's own wall, whose per-atom store the plugin's wall lacks (the two give the
    # same numbers: tests/test_wall_style.py)
    walls = {"wall_style": "lammps"} if engine == "lammps" else {}
    cfg = load_config(tiny_config(engine={"name": engine, "frame": frame, **walls},
                                  relax={"steps": 200_000}, vibrate={"periods": 0.5}))
    pile = relax_params(cfg, "tiny", 1)
    stages.pack(pile, tmp_path / "pack.data", tmp_path / "pack.json")
    stages.relax(pile, tmp_path / "pack.data", tmp_path / "relax")
    params = vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))
    deck = render(engines.engine(engine).template("vibrate"), {
        **stages.deck_context(params),
        "restart_file": str(tmp_path / "relax" / "relax.restart"), "series_file": "series.txt",
        "dump_file": "dump.lammpstrj" + (".gz" if engine == "lammps" else ""),
        "thermo_every": params["steps_per_period"], "resume": 0, "final_file": "final.restart"})
    # the same run with the wall's force store switched on, p written beside it
    keyword, store = STORE[engine]
    lines = deck.splitlines()
    plate = next(i for i, ln in enumerate(lines) if ln.startswith("fix             plate"))
    end = next(i for i in range(plate, len(lines)) if not lines[i].rstrip().endswith("&"))
    lines[end] += keyword
    run = lines.index(next(ln for ln in lines if ln.startswith("run ")))
    every = params["series_every"]
    lines[run:run] = [f"compute         wall all reduce sum {store}",
                      f"fix             both all ave/time {every} 1 {every} v_p c_wall "
                      "file both.txt"]
    (tmp_path / "both.deck").write_text("\n".join(lines) + "\n")
    run_engine(tmp_path / "both.deck", tmp_path / "log", params["N"], [], 1, engine)
    step, p, wall = np.loadtxt(tmp_path / "both.txt", unpack=True)
    weight = float(wall[0])
    assert weight > 0 and wall.max() > 2 * weight  # the pile rests, then is struck hard
    assert (wall == 0).any()  # and flies
    np.testing.assert_allclose(p, wall, rtol=0, atol=1e-6 * weight)
