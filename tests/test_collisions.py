"""Binary collisions on the real engine against the linear spring–dashpot's closed form."""

from __future__ import annotations

import numpy as np
import pytest

from decks.verification import binary_collision
from granwave import physics


@pytest.mark.parametrize("radius", [0.06, 0.1, 0.14])
@pytest.mark.parametrize("wall", [False, True], ids=["disk-disk", "disk-plate"])
def test_head_on_restitution_and_duration(engine_params, tmp_path, radius, wall):
    params = engine_params
    res = binary_collision(params, tmp_path, radius, None if wall else radius)
    m = float(physics.disk_mass(radius, 5.0))
    m_e = physics.reduced_mass(m, None if wall else m)
    e = physics.restitution(1e7, 1e4, m_e)
    # The dashpot force jumps from 0 to γ m_e v when contact starts between two steps; the
    # first step's impulse is off by at most half a step of it: |Δe| ≤ γ dt / 2 = 2.5e-3.
    assert res["e"] == pytest.approx(e, abs=0.5 * 1e4 * params["timestep"])
    # Contact duration is counted in whole steps (±2), and the exit is ill-conditioned when
    # e → 0: the disk leaves at e·v, so a small position error delays it (0.34 % measured
    # at e = 0.003): ±2 steps + 0.5 %.
    t_c = physics.contact_time(1e7, 1e4, m_e)
    assert res["duration"] == pytest.approx(t_c, abs=2 * params["timestep"] + 0.005 * t_c)


def test_spec_restitution_values_at_mean_size():
    m = float(physics.disk_mass(0.1, 5.0))
    # the paper quotes three digits (0.211 for 0.2116: truncated, not rounded)
    assert physics.restitution(1e7, 1e4, m / 2) == pytest.approx(0.211, abs=1e-3)
    assert physics.restitution(1e7, 1e4, m) == pytest.approx(0.080, abs=1e-3)


def test_oblique_collision_conserves_momentum_and_angular_momentum(engine_params, tmp_path):
    res = binary_collision(engine_params, tmp_path, 0.08, 0.12, v_rel=20.0, b=0.1)
    assert res["duration"] > 0  # they did touch, with friction (μ = 0.2) acting
    # pair forces are equal and opposite: momentum to rounding
    np.testing.assert_allclose(res["P1"], res["P0"], atol=1e-12)
    # LAMMPS applies the tangential torque with each disk's radius rather than its distance
    # to the contact point, which differ by the overlap (δ/a ~ 1e-3): L to 1e-3
    assert res["L1"] == pytest.approx(res["L0"], rel=1e-3)
