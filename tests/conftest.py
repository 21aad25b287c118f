"""Shared fixtures: small, valid configurations and tiny real-engine runs."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from decks import stages
from granwave.config import load_config
from granwave.plan import Point, relax_params, vibrate_params

ROOT = Path(__file__).resolve().parent.parent

#: Both engines; LIGGGHTS is skipped only where its binary is truly absent.
ENGINES = [
    "lammps",
    pytest.param("liggghts", marks=pytest.mark.skipif(
        shutil.which("liggghts") is None,
        reason="LIGGGHTS binary not found (apt-get install -y liggghts)")),
]


def tiny_config(**overrides) -> dict:
    """A valid raw config for a 40-disk pile; keyword arguments replace top-level keys."""
    raw = {
        "systems": {"tiny": {"W": 2.0, "N": 40, "Gamma": [3.0], "f": [10.0]}},
        "relax": {"steps": 300000},
        "vibrate": {"periods": 1.0},
        # engine tests run a fraction of a period: no steady part is asked for
        "analysis": {"transient": 0, "min_steady_periods": 0.05},
        "figures": {"system": "tiny", "U_t_gammas": [3.0], "U_a_gammas": [3.0],
                    "c_t_gammas": [3.0], "spacetime_gamma": 3.0},
    }
    raw.update(overrides)
    return raw


@pytest.fixture(scope="session")
def tiny_cfg() -> dict:
    return load_config(tiny_config())


@pytest.fixture(scope="session")
def relaxed(tiny_cfg, tmp_path_factory) -> Path:
    """A real relaxed 40-disk pile (LAMMPS): the restart file."""
    d = tmp_path_factory.mktemp("relaxed")
    params = relax_params(tiny_cfg, "tiny", 1)
    stages.pack(params, d / "pack.data", d / "pack.json")
    stages.relax(params, d / "pack.data", d / "relax")
    return d / "relax" / "relax.restart"


@pytest.fixture(scope="session")
def vibrated(tiny_cfg, relaxed, tmp_path_factory) -> Path:
    """One real vibrated period of the tiny pile at Γ = 3, f = 10: the run directory."""
    d = tmp_path_factory.mktemp("vibrated")
    stages.vibrate(vibrate_params(tiny_cfg, Point("tiny", 1, 3.0, 10.0)), relaxed, d)
    return d


@pytest.fixture(params=ENGINES)
def engine_params(request) -> dict:
    """Relax-level parameters of the tiny config for each engine."""
    return relax_params(load_config(tiny_config(engine={"name": request.param})), "tiny", 1)
