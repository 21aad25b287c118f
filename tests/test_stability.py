"""Hard cases on the real engine: each runs to a physical result or fails loudly."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.readers import iter_frames, read_series
from decks import stages
from decks.engine import EngineError
from granwave.config import ConfigError, load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import tiny_config


def _run(tmp_path, gamma=3.0, periods=1.0, system=None, **top):
    raw = tiny_config(**top)
    raw["vibrate"] = {"periods": periods}
    if system:
        raw["systems"]["tiny"].update(system)
    raw["systems"]["tiny"]["Gamma"] = [gamma]
    raw["figures"].update(U_t_gammas=[gamma], U_a_gammas=[gamma], c_t_gammas=[gamma],
                          spacetime_gamma=gamma)
    cfg = load_config(raw)
    params = relax_params(cfg, "tiny", 1)
    stages.pack(params, tmp_path / "pack.data", tmp_path / "pack.json")
    stages.relax(params, tmp_path / "pack.data", tmp_path / "relax")
    run = tmp_path / "run"
    stages.vibrate(vibrate_params(cfg, Point("tiny", 1, gamma, 10.0)),
                   tmp_path / "relax" / "relax.restart", run)
    return run


def test_strong_driving_throws_disks_high_and_loses_none(tmp_path):
    run = _run(tmp_path, gamma=10.0)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["complete"] and summary["atoms"] == 40
    # Γ = 10 at 10 Hz: v0 = 156 cm/s throws the pile ~v0²/2g ≈ 12 cm up; the top of the
    # box follows (shrink-wrapped), so nothing is lost however high a disk flies
    top = max(float(fr.y.max()) for fr in iter_frames(run / "dump.lammpstrj.gz"))
    first_box_top = next(iter_frames(run / "dump.lammpstrj.gz")).box[3]
    assert top > 5.0 > first_box_top
    s = read_series(run / "series.txt")
    assert np.isfinite(s["ke"]).all() and s["plate_overlap"].max() < 0.75


def test_widest_radius_spread_with_its_smallest_disks(tmp_path):
    # std 0.03 cut at 3σ: radii down to 0.01 cm, whose contacts last 2.8e-5 s (56 steps)
    run = _run(tmp_path, particles={"radius_std": 0.03, "radius_cut_sigma": 3.0})
    assert json.loads((run / "summary.json").read_text())["complete"]
    radii = next(iter_frames(run / "dump.lammpstrj.gz")).radius
    assert radii.min() < 0.05


def test_spread_beyond_the_timestep_is_refused_before_any_run():
    with pytest.raises(ConfigError, match="shortest contact"):
        load_config(tiny_config(particles={"radius_std": 0.03, "radius_cut_sigma": 3.3}))


def test_deep_pile(tmp_path):
    run = _run(tmp_path, system={"N": 160}, relax={"steps": 400000})
    s = read_series(run / "series.txt")
    assert json.loads((run / "summary.json").read_text())["atoms"] == 160
    assert s["plate_overlap"].max() < 0.75


def test_very_narrow_box(tmp_path):
    # the narrowest the config allows: two of the largest disks side by side
    run = _run(tmp_path, system={"W": 0.64, "N": 10})
    assert json.loads((run / "summary.json").read_text())["atoms"] == 10


def test_timestep_past_the_stability_limit_fails_loudly(tmp_path):
    # 1e-4 s is ~1 step per shortest contact: Verlet is unstable (ω dt > 2)
    with pytest.raises(EngineError, match="engine log") as err:
        _run(tmp_path, timestep=1e-4, guards={"min_steps_per_contact": 0.1})
    assert "relax" in str(err.value) or "vibrate" in str(err.value)
    assert not (tmp_path / "run" / "summary.json").exists()
