"""The plate's wall style is chosen by this test: a sliding disk decelerates at μg and
ends rolling at 2/3 of its initial speed (docs/model.md)."""

from __future__ import annotations

import numpy as np
import pytest

from decks.verification import sliding_disk
from granwave.config import load_config
from granwave.plan import relax_params
from tests.conftest import tiny_config

MU_G = 0.2 * 981.0


@pytest.fixture(scope="module")
def params():
    return relax_params(load_config(tiny_config()), "tiny", 1)


def _deceleration(run) -> float:
    sliding = run["t"] < 0.005  # the disk slides for v0 / (3 μ g) = 8.5 ms
    return -np.polyfit(run["t"][sliding], run["vx"][sliding], 1)[0]


def test_plate_friction_is_coulomb(engine_params, tmp_path):
    params = engine_params
    run = sliding_disk(params, tmp_path, v0=5.0)
    # Sliding: constant Coulomb force μ m g; the fit over 10^4 steps has no noise beyond
    # the history spring's first loading (~μg/k_s·m, 1e-4 of the slope), so 1 %.
    assert _deceleration(run) == pytest.approx(MU_G, rel=0.01)
    # Rolling without slip at v0 / (1 + I/(m a²)) = 2/3 v0. With no tangential dashpot the
    # stuck history spring rings (LAMMPS ~0.014 cm/s, LIGGGHTS ~0.015, whose history reset
    # differs): averaged over the last 10 ms, within 0.5 % of 3.33.
    final = run["vx"][run["t"] > 0.02].mean()
    assert final == pytest.approx(5.0 * 2.0 / 3.0, rel=0.005)
    omega_a = run["omega"][run["t"] > 0.02].mean() * params["particles"]["radius_mean"]
    assert abs(omega_a) == pytest.approx(final, rel=0.005)


def test_legacy_wall_style_is_still_wrong(params, tmp_path):
    """Why the deck does not use ``fix wall/gran hooke/history``: in this LAMMPS build its
    Coulomb friction on the plate is far from μg. If this starts failing, the engine was
    fixed and the choice can be revisited."""
    run = sliding_disk(params, tmp_path, v0=5.0, legacy_wall=True)
    assert abs(_deceleration(run) - MU_G) > 0.2 * MU_G
