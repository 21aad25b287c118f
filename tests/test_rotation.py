"""contact.rotation: false, translation-only disks (fix nve instead of nve/sphere; the
spins stay zero, the contacts' shear forces act on translation only), on both engines and
through the workflow's stages; the default's decks and parameters are those of before the
key (bench/model_variants.py's variant c)."""

from __future__ import annotations

import numpy as np
import pytest

from decks import stages
from decks.render import render
from decks.verification import sliding_disk
from granwave import engines
from granwave.config import ConfigError, load_config
from granwave.formats import SERIES_COLUMNS
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import ENGINES, tiny_config

V0, MU_G = 5.0, 0.2 * 981.0


def _params(engine: str, **contact) -> dict:
    cfg = load_config(tiny_config(contact=contact, engine={"name": engine}))
    return relax_params(cfg, "tiny", 1)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_disk_that_cannot_spin_slides_to_a_stop(engine, tmp_path):
    """A disk slid on the plate at v0: with rotation it decelerates at μg and ends rolling
    at 2/3 v0 (tests/test_friction.py); without, it decelerates at μg over the whole
    slide, stops at t = v0 / (μg) = 25.5 ms and stays stopped, its spin zero throughout."""
    spins = sliding_disk(_params(engine), tmp_path / "spins", v0=V0, duration=0.04)
    assert spins["vx"][spins["t"] > 0.03].mean() == pytest.approx(2 / 3 * V0, rel=0.005)

    run = sliding_disk(_params(engine, rotation=False), tmp_path / "flat", v0=V0,
                       duration=0.04)
    t, vx = run["t"], run["vx"]
    t_stop = V0 / MU_G
    assert np.all(run["omega"] == 0.0)
    sliding = t < 0.9 * t_stop  # one Coulomb force all the way, not a third of the time
    assert -np.polyfit(t[sliding], vx[sliding], 1)[0] == pytest.approx(MU_G, rel=0.01)
    np.testing.assert_allclose(vx[sliding], V0 - MU_G * t[sliding], atol=0.002 * V0)
    assert t[np.argmax(vx < 0.01 * V0)] == pytest.approx(t_stop, rel=0.01)
    # stopped: the stuck shear spring rings (no tangential dashpot) about rest by
    # μ g / ω_s ≈ 0.025 cm/s (measured 0.0246 on both engines), < 1 % of v0
    after = vx[t > 1.05 * t_stop]
    assert np.abs(after).max() < 0.01 * V0
    assert abs(after.mean()) < 1e-3 * V0


@pytest.mark.parametrize("engine", ENGINES)
def test_the_default_keeps_its_decks_and_parameters(engine):
    """rotation: true is the default and is not recorded: the parameters, and hence every
    rendered deck and Snakemake's params trigger, are those of a config without the key;
    false records the key and integrates with fix nve."""
    default, explicit = _params(engine), _params(engine, rotation=True)
    assert "rotation" not in default["contact"] and explicit == default
    off = _params(engine, rotation=False)
    assert off["contact"]["rotation"] is False
    rec = engines.engine(engine)
    deck = {name: render(rec.template("relax"), {
        **stages.deck_context(p), "data_file": "../pack.data", "restart_file": "r.restart"})
        for name, p in (("default", default), ("off", off))}
    assert "fix             move all nve/sphere" in deck["default"]
    assert "nve/sphere" not in deck["off"]
    assert "fix             move all nve\n" in deck["off"]
    # nothing else differs: the same contacts, plate, walls and guards
    changed = set(deck["default"].splitlines()) ^ set(deck["off"].splitlines())
    assert all("integration" in ln or "nve" in ln or ln.startswith("# ") for ln in changed)


def test_rotation_must_be_a_boolean():
    with pytest.raises(ConfigError) as err:
        load_config(tiny_config(contact={"rotation": "no"}))
    assert "rotation" in str(err.value)


def test_the_stages_run_without_rotation(tmp_path):
    """Relax and vibrate (a fifth of a period at Γ = 3, lab frame, frictional side walls):
    no disk ever spins, the run records the key."""
    raw = tiny_config(contact={"rotation": False}, vibrate={"periods": 0.2},
                      timestep=2e-6, relax={"steps": 60000}, engine={"frame": "lab"})
    raw["systems"]["tiny"]["walls"] = "frictional"
    cfg = load_config(raw)
    params = relax_params(cfg, "tiny", 1)
    stages.pack(params, tmp_path / "pack.data", tmp_path / "pack.json")
    stages.relax(params, tmp_path / "pack.data", tmp_path / "relax")
    vp = vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))
    summary = stages.vibrate(vp, tmp_path / "relax" / "relax.restart", tmp_path / "run")
    assert summary["complete"]
    series = np.loadtxt(tmp_path / "run" / "series.txt", ndmin=2)
    assert series[:, SERIES_COLUMNS.index("ke")].max() > 0
    assert np.all(series[:, SERIES_COLUMNS.index("erot")] == 0.0)
    assert "fix             move all nve\n" in (tmp_path / "run" / "vibrate.lmp").read_text()
    assert vp["contact"]["rotation"] is False
