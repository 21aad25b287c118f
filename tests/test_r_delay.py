"""The t_a delay scan of the field correlations (r_delay.csv), the landing phase of c(t)
and the figures that draw them, on a planted run whose V_x responds a known delay after
the U peak."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from analysis import figures
from analysis.pipeline import analyse_run
from granwave.formats import C_T, R_DELAY, R_TABLE
from tests.test_pipeline import DUMP_EVERY, OPTS, PATTERNS, PEAK, PERIODS, SPP, XC, K, plant_run

#: t_b is the snapshot at 3000 (V_x = cos Kx); t_a the one at 4000, the first after the U
#: peak at 3600. V_x there is −cos(Kx + θ_k) k snapshots later: r(V_x) = −cos θ_k, largest
#: in size at k = 2 (0.2 T), and r(V_x(t_a + k), h(t_b) = sin Kx) = sin θ_k.
THETA = {4000: np.pi / 3, 5000: np.pi / 6, 6000: 0.0, 7000: np.pi / 4}
DELAYED = {**PATTERNS, 3000: (np.cos(K * XC), np.sin(K * XC)),
           **{step: (-np.cos(K * XC + th), np.cos(3 * K * XC)) for step, th in THETA.items()}}


@pytest.fixture(scope="module")
def delayed(tmp_path_factory):
    run = plant_run(tmp_path_factory.mktemp("delayed_run"), DELAYED)
    return run, analyse_run(run, OPTS)


def test_the_scan_finds_the_planted_delay(delayed):
    run, obs = delayed
    scan = pd.read_csv(run / R_DELAY)
    vx = scan[scan["field"] == "Vx"].set_index("delay_snapshots")
    # 0 … 0.3 T in snapshot steps (10 snapshots per period here)
    assert list(vx.index) == [0, 1, 2, 3]
    assert np.allclose(vx["delay_over_T"], np.arange(4) * DUMP_EVERY / SPP)
    expect = [-np.cos(THETA[4000 + 1000 * k]) for k in range(4)]
    assert np.allclose(vx["r"], expect)
    assert set(scan["n_collisions"]) == {PERIODS - 2}
    h = scan[scan["field"] == "h"].set_index("delay_snapshots")["r"]
    assert np.allclose(h, [np.sin(THETA[4000 + 1000 * k]) for k in range(4)])
    assert obs["r_Vx_delay_best_over_T"] == pytest.approx(0.2)
    assert obs["r_Vx_delay_best"] == pytest.approx(-1.0)
    # 0.25 T lies halfway between snapshots 2 and 3: the later one is taken
    assert obs["r_delay_quarter_over_T"] == pytest.approx(0.3)
    assert obs["r_Vx_delay_quarter"] == pytest.approx(-np.cos(np.pi / 4))


def test_delay_zero_is_the_tables_r_and_marked_the_source(delayed):
    run, obs = delayed
    scan = pd.read_csv(run / R_DELAY)
    table = pd.read_csv(run / R_TABLE)
    source = scan[scan["source"]]
    assert set(source["delay_snapshots"]) == {0} and len(source) == 8
    base = table[(table["t_a_later"] == 0) & (table["t_b_earlier"] == 0)]
    for col in ("r", "r_std", "n_collisions"):
        assert np.allclose(source[col], base[col], equal_nan=True)
    assert obs["r_Vx"] == pytest.approx(-0.5)
    # the delays of one and two snapshots are the r table's a1, a2
    for k, suffix in ((1, "a1"), (2, "a2")):
        row = scan[(scan["field"] == "Vx") & (scan["delay_snapshots"] == k)]
        assert float(row["r"].iloc[0]) == pytest.approx(obs[f"r_Vx_{suffix}"])


def test_no_correlations_gives_a_nan_scan(delayed, tmp_path):
    run, _ = delayed
    obs = analyse_run(run, {**OPTS, "correlation_max_gamma": 2.0}, out_dir=tmp_path)
    scan = pd.read_csv(tmp_path / R_DELAY)
    assert scan["r"].isna().all() and set(scan["n_collisions"]) == {0}
    assert np.isnan(obs["r_Vx_delay_best_over_T"]) and np.isnan(obs["r_Vx_delay_best"])
    assert np.isnan(obs["r_h_delay_quarter"])


def test_landing_phase_and_both_origins_in_c_t(delayed, tmp_path):
    run, obs = delayed
    # force peaks at 3500 steps in every period
    assert obs["c_landing_phase_over_T"] == pytest.approx(PEAK / SPP)
    assert obs["c_landing_phase_spread_over_T"] == pytest.approx(0.0, abs=1e-6)
    strobe = analyse_run(run, {**OPTS, "autocorrelation_origins": "strobe"}, out_dir=tmp_path)
    c_all, c_strobe = pd.read_csv(run / C_T), pd.read_csv(tmp_path / C_T)
    assert strobe["c_origins"] == "strobe"
    assert np.allclose(c_strobe["c"], c_strobe["c_strobe"])
    assert np.allclose(c_strobe["c_all"], c_all["c"])  # the all-origins c kept
    assert np.allclose(c_strobe["c_all_norm"], c_all["c_norm"])


def test_figures_draw_the_scan_and_the_strobe_c(delayed, tmp_path):
    run, _ = delayed
    results = tmp_path / "results"
    out = results / "main" / "seed1" / "G3_f10"
    obs = analyse_run(run, OPTS, out_dir=out)
    table = pd.DataFrame([json.loads((out / "observables.json").read_text())])
    assert table["Gamma"].iloc[0] == obs["Gamma"]
    opts = {"system": "main", "c_t_gammas": [3.0]}
    fig = figures.fig_c_t(results, opts, table)
    ax = fig.axes[0]
    dotted = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    # the landings' phase after each strobe origin, within the 1 T of lags
    assert [round(ln.get_xdata()[0], 6) for ln in dotted] == [PEAK / SPP]
    fig = figures.fig_correlations(results, opts, table)
    scan_line = fig.axes[1].get_lines()[0]
    assert np.allclose(scan_line.get_ydata(), [-np.cos(THETA[4000 + 1000 * k])
                                               for k in range(4)])
