"""Initial data and deck rendering (no engine)."""

from __future__ import annotations

import numpy as np
import pytest

from decks import pack as packing
from decks.render import render
from decks.stages import deck_context
from granwave.config import load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import tiny_config


def test_truncated_gaussian_stays_inside_cut():
    rng = np.random.default_rng(7)
    r, rejected = packing.truncated_gaussian_radii(20000, 0.1, 0.02, 2.0, rng)
    assert r.min() >= 0.06 and r.max() <= 0.14
    # ~4.55 % of a Gaussian lies beyond ±2σ: the rejection count says the cut really acts
    assert rejected / (r.size + rejected) == pytest.approx(0.0455, abs=0.005)
    # mean of a symmetric truncation is unchanged; std shrinks to 0.880σ at ±2σ
    assert r.mean() == pytest.approx(0.1, abs=5e-4)
    assert r.std() == pytest.approx(0.880 * 0.02, rel=0.02)


def test_truncation_allowing_nonpositive_radius_is_refused():
    with pytest.raises(ValueError, match="<= 0"):
        packing.truncated_gaussian_radii(10, 0.1, 0.02, 5.0, np.random.default_rng(1))


def test_pack_is_non_overlapping_periodic_and_seeded(tmp_path):
    params = relax_params(load_config(tiny_config()), "tiny", 1)
    packing.pack(params, tmp_path / "a.data")
    packing.pack(params, tmp_path / "b.data")
    assert (tmp_path / "a.data").read_bytes() == (tmp_path / "b.data").read_bytes()
    rows = np.loadtxt(tmp_path / "a.data", skiprows=11)
    assert rows.shape == (40, 7)
    radius, x, y = rows[:, 2] / 2, rows[:, 4], rows[:, 5]
    dx = np.abs(x[:, None] - x[None, :])
    dx = np.minimum(dx, params["W"] - dx)
    dist = np.hypot(dx, y[:, None] - y[None, :])
    np.fill_diagonal(dist, np.inf)
    assert np.all(dist >= radius[:, None] + radius[None, :])
    assert np.all(y - radius >= 0) and np.all(y + radius <= params["insert_height"])
    assert np.all((x >= 0) & (x < params["W"]))


def test_overfull_region_fails_clearly():
    rng = np.random.default_rng(1)
    with pytest.raises(RuntimeError, match="could not insert"):
        packing.random_positions(np.full(30, 0.1), 1.0, 0.5, rng, max_tries=200)


def test_vibrate_deck_renders_the_physics():
    cfg = load_config(tiny_config())
    params = vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))
    deck = render("vibrate.lmp.j2", {**deck_context(params), "restart_file": "r",
                                     "series_file": "s", "dump_file": "d", "thermo_every": 10,
                                     "resume": 0, "final_file": "f"})
    assert "{{" not in deck and "{%" not in deck
    assert f"wiggle y {params['amplitude']} 0.1" in deck
    # LAMMPS's wall law, computed by the plugin's wall (engine.wall_style: plugin)
    assert "fix             plate all wall/gran/total 10000000.0 10000.0 10000000.0 0.2" in deck
    assert "history rescaled" in deck and deck.index("plugin load") < deck.index("read_restart")
    assert "fix             flat" not in deck  # enforce2d: a no-op here (_integrate.lmp.j2)
    assert "fix             move all nve/sphere disc" in deck
    assert "reset_timestep  0" in deck
    assert deck.rstrip().endswith("write_restart   f")  # the continuation chain's state
    relax = render("relax.lmp.j2", {**deck_context(relax_params(cfg, "tiny", 1)),
                                    "data_file": "p", "restart_file": "r"})
    assert "pair_style      gran/hooke/history 10000000.0 10000000.0 10000.0 0.0 0.2 0" in relax
    assert "boundary        p fm p" in relax
    assert "wiggle" not in relax
