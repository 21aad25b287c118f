"""The reversal at impact (analysis/reversal.py, observables.Reversal) on planted piles and
planted patterns whose answer is known exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import reversal as rv
from analysis.observables import Reversal
from analysis.pipeline import analyse_run
from granwave import formats
from tests.test_pipeline import (
    DUMP_EVERY,
    OPTS,
    PERIODS,
    SPP,
    WIDTH,
    _series,
    dump_frame,
    write_planted_run,
)

D = 0.2  # the planted mean diameter (radius_mean 0.1 in write_planted_run's params)


def _crossing(before: np.ndarray, after: np.ndarray, height: np.ndarray,
              slope: np.ndarray | None = None) -> rv.Crossing:
    slope = np.zeros_like(before) if slope is None else slope
    return rv.Crossing(before, after, before, after, height, slope, slope)


def test_column_heights_are_above_each_bins_lowest_disk():
    x = np.array([0.1, 0.2, 0.3, 1.1, 1.2, 3.9 + 4.0])  # the last wraps into bin 3
    y = np.array([1.0, 1.5, 2.0, 0.5, 0.9, 3.0])
    b, height = rv.column_heights(x, y, 4.0, 4)
    assert list(b) == [0, 0, 0, 1, 1, 3]
    assert np.allclose(height, [0.0, 0.5, 1.0, 0.0, 0.4, 0.0])


def test_a_pile_that_reverses_above_a_height_and_not_below():
    """Every disk at 4 diameters or more reverses, none below: the height groups read 0
    then 1 exactly, with no error (every landing alike), and 'all' the share above."""
    rng = np.random.default_rng(1)
    height = np.repeat(np.arange(8) + 0.7, 20) * D
    crossings = []
    for _ in range(10):
        before = rng.choice([-1.0, 1.0], height.size) * rng.uniform(0.5, 2, height.size)
        after = np.where(height >= 4 * D, -before, before) * 0.7
        crossings.append(_crossing(before, after, height))
    table = pd.DataFrame(rv.disk_rows(crossings, D, slopes=False))
    by_h = table[table["kind"] == "height"].set_index("group")
    assert list(by_h.loc[0:7, "fraction"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert np.allclose(by_h.loc[0:7, "fraction_err"], 0.0)
    assert np.allclose(by_h.loc[0:3, "r_disk"], 1.0) and np.allclose(by_h.loc[4:7, "r_disk"], -1)
    assert np.isnan(by_h.loc[8, "fraction"]) and by_h.loc[8, "n"] == 0  # nobody that high
    every = table[table["kind"] == "all"].iloc[0]
    assert every["fraction"] == 0.5 and every["n"] == 10 * height.size


def test_slope_groups_and_the_downhill_share():
    """Disks move after the landing against the planted slope's sign where |slope| > 0.2
    and with it elsewhere: the outer slope sextiles read downhill 1, the inner 0."""
    rng = np.random.default_rng(2)
    crossings = []
    for _ in range(6):
        slope = rng.uniform(-1, 1, 600)
        before = rng.normal(size=600)
        after = np.where(np.abs(slope) > 0.2, -np.sign(slope), np.sign(slope)) * 1.3
        crossings.append(_crossing(before, after, np.zeros(600), slope))
    table = pd.DataFrame(rv.disk_rows(crossings, D))
    s = table[table["kind"] == "slope_s"]
    assert len(s) == rv.SLOPE_GROUPS and np.allclose(s["n"], 600)  # sextiles
    steep = np.abs(s["centre"]) > 0.4
    assert np.allclose(s.loc[steep, "downhill"], 1.0)
    assert s["centre"].is_monotonic_increasing


def test_the_jackknife_of_a_mean_is_its_standard_error():
    """With one landing per block and as many disks in each, the delete-one jackknife of
    the pooled fraction is the standard error of the landings' fractions."""
    frac = np.array([0.2, 0.5, 0.9, 0.4, 0.6])
    per = np.stack([[frac_k * 100, 100] for frac_k in frac])
    err = rv.jackknife(per, lambda s: s[0] / s[1], blocks=5)
    assert err == pytest.approx(frac.std(ddof=1) / np.sqrt(5))


def test_an_f2_standing_wave_sign_flip_is_all_alternation():
    """V_x(t_b) = (−1)^k P(x), flipped at the landing: r = −1, carried by the alternating
    parts alone (share 1), the rest nothing; from landing to landing lag-1 r = −1 and the
    flow after one landing is the flow before the next (persistence +1)."""
    x = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    pattern = np.cos(2 * x) + 0.3 * np.sin(5 * x)
    k = np.arange(8)
    before = ((-1.0) ** k)[:, None] * pattern
    fields = _fields(before, -before)
    table = rv.pattern_table(fields, 2 * k, 2 * k + 1, per_period=2, dx=0.1)
    got = rv.pattern_scalars(table)
    assert got["r_Vx"] == pytest.approx(-1) and got["r_Vx_alt"] == pytest.approx(-1)
    assert abs(got["r_Vx_rest"]) < 1e-12 and got["Vx_alt_share_b"] == pytest.approx(1)
    assert got["r_Vx_lag1"] == pytest.approx(-1) and got["r_Vx_persist"] == pytest.approx(1)
    assert got["n_pattern_landings"] == 6  # the first and last have one neighbour only


def test_a_reversal_without_a_standing_wave_lives_in_the_rest():
    """Patterns independent from landing to landing, each flipped at its landing: r = −1
    but the rest's own r is −1 too and the alternating part takes only about its white-
    noise share of 3/8; the lag-1 r is about 0."""
    rng = np.random.default_rng(3)
    before = rng.normal(size=(400, 40))
    table = rv.pattern_table(_fields(before, -before), 2 * np.arange(400),
                             2 * np.arange(400) + 1, per_period=2, dx=0.1)
    got = rv.pattern_scalars(table)
    assert got["r_Vx"] == pytest.approx(-1) and got["r_Vx_r_rest"] == pytest.approx(-1)
    assert got["r_Vx_alt"] == pytest.approx(-rv.ALT_SHARE_WHITE, abs=0.03)
    assert got["Vx_alt_share_b"] == pytest.approx(rv.ALT_SHARE_WHITE, abs=0.03)
    assert abs(got["r_Vx_lag1"]) < 0.05 and got["r_Vx_err"] < 1e-9


def test_dVy_of_a_standing_wave_is_its_vertical_motion():
    """h alternates as (−1)^k η(x) and V_y(t_b) ∝ η: r(V_y, h_alt) = 1 and ∂xV_y follows
    ∂x h_alt; V_x after the landing is −∂xV_y: r(∂xV_y) = −1, all alternating."""
    x = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    eta = np.sin(x) + 0.5 * np.cos(3 * x)
    k = np.arange(6)
    sign = ((-1.0) ** k)[:, None]
    fields = _fields(np.zeros((6, 40)) + 0.1 * np.cos(x), -sign * _derivative(eta)[None, :],
                     vy=sign * eta, h=2 + sign * eta)
    got = rv.pattern_scalars(rv.pattern_table(fields, 2 * k, 2 * k + 1, 2, 2 * np.pi / 40))
    assert got["r_Vy_h_alt"] == pytest.approx(1) and got["r_dVy_dh_alt"] == pytest.approx(1)
    assert got["r_dVy"] == pytest.approx(-1, abs=1e-3)
    assert got["dVy_alt_share_b"] == pytest.approx(1)


def test_neighbours_need_a_period_each_side():
    assert list(rv.neighbours(np.array([0, 40, 80, 160, 200, 240]), 40)) == [
        False, True, False, False, True, False]


def _derivative(v: np.ndarray) -> np.ndarray:
    return (np.roll(v, -1, axis=-1) - np.roll(v, 1, axis=-1)) / (2 * 2 * np.pi / 40)


def _fields(before: np.ndarray, after: np.ndarray, vy: np.ndarray | None = None,
            h: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Snapshots alternating t_b (even), t_a (odd) of each landing: V_x ``before`` and
    ``after``; V_y and h the same at both."""
    n, bins = before.shape
    vx = np.empty((2 * n, bins))
    vx[0::2], vx[1::2] = before, after
    vy = np.zeros((n, bins)) if vy is None else vy
    h = np.ones((n, bins)) if h is None else h
    vy2, h2 = np.repeat(vy, 2, axis=0), np.repeat(h, 2, axis=0)
    return {"Vx": vx, "Vy": vy2, "dVy": _derivative(vy2), "h": h2}


# ---- end to end: a planted run through analyse_run ----

BINS = 8
#: Per bin 8 disks stacked 1.1 diameters apart; their own v_x deviations ±2 (sum 0 per
#: bin). At the landing the bin pattern flips (an f/2 standing wave) and the disks from
#: the 5th up (height ≥ 4.4 diameters) reverse their deviations: they, and only they, reverse.
DEV = np.array([2.0, -2.0] * 4)


def _frame(step: int) -> str:
    period, phase = divmod(step, SPP)
    wave = (-1.0) ** period * np.cos(2 * np.pi * (np.arange(BINS) + 0.5) / BINS)
    flip = phase >= 4000  # t_b at 3000, t_a at 4000 (test_pipeline's series)
    rows, ident = [], 1
    for b in range(BINS):
        for j in range(8):
            v = (-wave[b] if flip else wave[b]) + (-DEV[j] if flip and j >= 4 else DEV[j])
            x = (b + 0.5) * WIDTH / BINS + 0.01 * j
            rows.append(f"{ident} 0.1 1.0 {x} {0.5 + 1.1 * D * j} 0 {v} -10 0")
            ident += 1
    return dump_frame(step, rows)


@pytest.fixture(scope="module")
def planted(tmp_path_factory) -> tuple[Path, dict]:
    d = tmp_path_factory.mktemp("reversal_run")
    frames = (_frame(s) for s in range(0, PERIODS * SPP + 1, DUMP_EVERY))
    write_planted_run(d, _series(), frames, BINS * 8)
    opts = {**OPTS, "bin_width": WIDTH / BINS}
    return d, analyse_run(d, opts, observables=(Reversal,))


def test_the_observable_end_to_end(planted):
    d, obs = planted
    table = pd.read_csv(d / formats.REVERSAL)
    by_h = table[table["kind"] == "height"].set_index("group")
    assert list(by_h.loc[0:7, "fraction"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert list(by_h.loc[0:7, "fraction_fluct"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert obs["rev_fraction"] == 0.5 and obs["rev_n_landings"] == 6
    assert obs["rev_r_Vx"] == pytest.approx(-1) and obs["rev_r_Vx_alt"] == pytest.approx(-1)
    assert obs["rev_r_Vx_lag1"] == pytest.approx(-1)
    assert obs["rev_n_pattern_landings"] == 4
    assert set(table["kind"]) == {"all", "height", "slope_s", "slope_h"}
