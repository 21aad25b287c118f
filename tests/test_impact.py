"""Peak U against what could set it (analysis/impact.py, observables.Impact) on planted
landings whose answer is known exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import impact as im
from analysis.observables import Impact
from analysis.pipeline import analyse_run
from granwave import formats
from tests.test_pipeline import BINS as PLANTED_BINS
from tests.test_pipeline import (
    DUMP_EVERY,
    FOOT,
    MASS_BOTTOM,
    MASS_TOP,
    OPTS,
    PEAK,
    PERIODS,
    SPP,
    TIMESTEP,
    U_PEAK,
    V0,
    WIDTH,
    _series,
    dump_frame,
    write_planted_run,
)


def test_impulse_and_contact_of_a_triangle_force():
    t = np.arange(0, 1.0001, 0.01)
    p = np.interp(t, [0, 0.2, 0.4, 0.6, 1.0], [0, 0, 10, 0, 0])
    end = im.contact_end(p, 40, len(t) - 1, 0.0)
    assert end == 60
    assert im.impulse(t, p, 20, end) == pytest.approx(2.0)  # ½ · 0.4 · 10
    assert im.impulse(t, p, 20, 50) == pytest.approx(1.0 + 0.1 * 7.5)


def test_rms_slope_of_a_sine():
    n, width = 64, 8.0
    x = np.arange(n) * width / n
    k = 2 * np.pi / width * 2
    got = im.rms_slope(0.3 * np.sin(k * x), width / n)
    # the central difference of sin(kx) is sin(k dx)/dx cos(kx)
    assert got == pytest.approx(0.3 * np.sin(k * width / n) / (width / n) / np.sqrt(2))


def test_the_standardised_fit_finds_the_planted_cause():
    rng = np.random.default_rng(4)
    x = rng.normal(size=(200, 3)) * [1.0, 5.0, 0.1]
    y = 3.0 * x[:, 2] + 0.0 * x[:, 0]
    beta = im.standardised_fit(y, x)
    assert beta[2] == pytest.approx(1.0) and np.allclose(beta[:2], 0, atol=1e-12)
    assert beta[3] == pytest.approx(1.0)  # R²
    assert np.isnan(im.standardised_fit(y[:3], x[:3])).all()  # n ≤ k + 1


def test_the_block_bootstrap_error_of_a_mean():
    """iid noise: the error of the mean is σ/√n; the same noise held for 10 landings at a
    time: √10 larger, which blocks of 5 see in part (an iid bootstrap would not)."""
    rng = np.random.default_rng(5)
    y = rng.normal(size=400)
    err = im.block_bootstrap(y[:, None], lambda m: m.mean(axis=0))
    assert err[0] == pytest.approx(1 / 20, rel=0.2)
    held = np.repeat(rng.normal(size=40), 10)
    err_held = im.block_bootstrap(held[:, None], lambda m: m.mean(axis=0))
    iid = im.block_bootstrap(held[:, None], lambda m: m.mean(axis=0), block=1)
    assert err_held[0] > 1.5 * iid[0]
    assert np.isnan(im.block_bootstrap(y[:9, None], lambda m: m.mean(axis=0)))


def test_impact_scalars_name_the_planted_cause():
    rng = np.random.default_rng(6)
    x = rng.normal(size=(60, len(im.PREDICTORS)))
    cause = im.PREDICTORS.index("collision_velocity")
    y = 0.2 + 0.25 * x[:, cause]
    got = im.impact_scalars(y, x, im.PREDICTORS)
    assert got["r_collision_velocity"] == pytest.approx(1)
    assert got["beta_collision_velocity"] == pytest.approx(1) and got["r2"] == pytest.approx(1)
    others = [n for n in im.PREDICTORS if n != "collision_velocity"]
    assert max(abs(got[f"r_{n}"]) for n in others) < 0.4
    assert all(got[f"r_{n}_err"] > 0.02 for n in others)
    x[:, im.PREDICTORS.index("slope_s_rms")] = np.nan  # no slope (the narrow tube)
    got = im.impact_scalars(y, x, im.PREDICTORS)
    assert np.isnan(got["beta_slope_s_rms"]) and got["beta_collision_velocity"] == pytest.approx(1)


# ---- end to end: peak U planted to scale with the collision velocity ----

BINS, DISKS = 8, 4
VY_B = -20.0 - 3.0 * np.arange(PERIODS + 1)  # the landing layer's v_y at t_b, per period


def _series_scaled() -> tuple[np.ndarray, np.ndarray]:
    """test_pipeline's series with each period's U scaled so that its peak is 0.1 + 0.2 ×
    the collision velocity / v0; that collision velocity per period."""
    series = _series()
    step = series[:, 0]
    period = (step // SPP).astype(int)
    t_start = (period * SPP + FOOT) * TIMESTEP
    t_b = (period * SPP + 3000) * TIMESTEP
    v_plate = 25.0 * np.sin(2 * np.pi * t_start / (SPP * TIMESTEP))
    v_coll = (v_plate - (VY_B[period] - 981.0 * (t_start - t_b))) / V0
    peak = 0.1 + 0.2 * v_coll
    series[:, 2] *= np.where(step % SPP >= FOOT, peak, 1.0)  # U / peak 1 within each period
    return series, v_coll[(step % SPP) == 0]


def _frame(step: int) -> str:
    vy = VY_B[step // SPP]
    rows = [f"{i + 1} 0.1 1.0 {(i % BINS + 0.5) * WIDTH / BINS} {0.5 + 0.2 * (i // BINS)} 0 "
            f"{0.3 * (-1) ** i} {vy} 0" for i in range(BINS * DISKS)]
    return dump_frame(step, rows)


@pytest.fixture(scope="module")
def planted(tmp_path_factory) -> tuple[Path, dict, np.ndarray]:
    d = tmp_path_factory.mktemp("impact_run")
    series, v_coll = _series_scaled()
    frames = (_frame(s) for s in range(0, PERIODS * SPP + 1, DUMP_EVERY))
    write_planted_run(d, series, frames, BINS * DISKS)
    return d, analyse_run(d, {**OPTS, "bin_width": WIDTH / BINS}, observables=(Impact,)), v_coll


def test_the_observable_end_to_end(planted):
    d, obs, v_coll = planted
    table = pd.read_csv(d / formats.IMPACT)
    assert obs["impact_n_landings"] == len(table) == 6  # landings of periods 1 … 6
    assert np.allclose(table["collision_velocity"], v_coll[1:7])
    assert np.allclose(table["peak_U"], 0.1 + 0.2 * v_coll[1:7])
    assert obs["impact_r_collision_velocity"] == pytest.approx(1)
    weight = 981.0 * PLANTED_BINS * 4 * (MASS_BOTTOM + MASS_TOP) / 2  # _series' force unit
    kick = 20 * weight * ((PEAK - FOOT) / 2 + (U_PEAK - PEAK) * 0.75) * TIMESTEP
    assert np.allclose(table["impulse_kick"], kick / (BINS * DISKS * V0))
    assert np.allclose(table["contact_over_T"], (3700 - FOOT) / SPP)
    assert np.allclose(table["slope_s_rms"], 0.0) and np.allclose(table["Vy_spread"], 0.0)
