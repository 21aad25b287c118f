"""The onset table (issue 17, item 4): the amplitude's standard error from its blocks,
flat-layer points kept, a Γ_c reported only where the grid's bracket and the runs in the
state support it, and an error that covers the scatter between seeds and branches.
Planted aggregate tables, no simulation."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.onset import amplitude_sigma, fit_onset, squared_sigma
from analysis.sweep import BRACKET_SIGMAS, MIN_STATE_RUNS, onsets

GRID = np.arange(1.0, 4.01, 0.25)


def _sweep(gamma_c: float, seed: int, state_from: float | None = None,
           branch: str = "independent", blocks: int = 12, background: float = 0.02,
           slope: float = 0.5, gamma: np.ndarray = GRID, run_seed: int = 1) -> pd.DataFrame:
    """One sweep's aggregate rows: A² = b + a max(Γ − Γ_c, 0), each A drawn with its
    standard error spread/√blocks; f/2 from ``state_from`` (default: the first Γ above
    Γ_c), a flat ("other") layer below; the f/4 band quiet."""
    rng = np.random.default_rng(seed)
    true = np.sqrt(background**2 + slope * np.clip(gamma - gamma_c, 0.0, None))
    spread = 0.01 + 0.1 * true                 # over one 4-period block
    amp = np.abs(true + spread / np.sqrt(blocks) * rng.standard_normal(gamma.size))
    if state_from is None:
        state_from = gamma[gamma > gamma_c].min()
    return pd.DataFrame({
        "system": "s", "branch": branch, "seed": run_seed, "f": 10.0, "Gamma": gamma,
        "wave_state": np.where(gamma >= state_from, "f/2", "other"),
        "wave_secondary": "", "wave_amplitude_blocks": blocks,
        "wave_amplitude_half": amp, "wave_amplitude_half_spread": spread,
        "wave_amplitude_quarter": 0.01, "wave_amplitude_quarter_spread": 0.005})


def _row(table: pd.DataFrame, band: str = "f/2", branch: str = "independent") -> pd.Series:
    o = onsets(table)
    return o[(o["band"] == band) & (o["branch"] == branch)].iloc[0]


# ---- (1) the standard error of A and of A² ---------------------------------------------

def test_amplitude_error_is_the_blocks_standard_error_and_var_a2_has_2_sigma4():
    assert amplitude_sigma(np.array([0.3, 0.3]), np.array([9, np.nan])) == \
        pytest.approx([0.1, 0.3])  # unknown block count: the spread itself
    rng = np.random.default_rng(0)
    for a, s in ((0.0, 0.1), (0.05, 0.1), (1.0, 0.1)):
        draws = (a + s * rng.standard_normal(400_000)) ** 2
        # var((A + ε)²) = 4A²σ² + 2σ⁴: at A = 0 the whole of it is 2σ⁴
        assert squared_sigma(np.array(a), np.array(s)) == pytest.approx(draws.std(), rel=0.01)


def test_blocks_shrink_the_error_of_a_well_fitting_sweep():
    t = _sweep(2.3, seed=4)
    with_blocks = _row(t)
    without = _row(t.drop(columns="wave_amplitude_blocks"))  # spread taken as σ(A)
    assert with_blocks["err_bootstrap"] < 0.6 * without["err_bootstrap"]


# ---- (2) flat-layer points ---------------------------------------------------------------

def test_flat_layer_points_are_kept_with_the_noise_floor():
    t = _sweep(2.3, seed=1)
    flat = t["Gamma"] <= 1.5
    t.loc[flat, "wave_amplitude_half"] = 0.0          # every block clipped to zero
    t.loc[flat & (t["Gamma"] < 1.25), "wave_amplitude_half_spread"] = np.nan
    t.loc[flat & (t["Gamma"] >= 1.25), "wave_amplitude_half_spread"] = 0.0
    row = _row(t)
    assert row["points"] == len(t) and row["floored"] == flat.sum()
    assert row["reason"] == "" and abs(row["gamma_c"] - 2.3) < 3 * row["gamma_c_err"]
    # the floor: the median σ(A) of the fitted runs not in the state, here Γ 1.75 … 2.25
    quiet = t[(t["wave_state"] != "f/2") & ~flat]
    floor = np.median(quiet["wave_amplitude_half_spread"] / np.sqrt(12))
    direct = fit_onset(t["Gamma"], t["wave_amplitude_half"], t["wave_amplitude_half_spread"],
                       blocks=12, floor=floor, replicates=0)
    assert direct.gamma_c == row["fit_gamma_c"] and direct.floored == flat.sum()


# ---- (3) the bracket on both sides -------------------------------------------------------

def test_onset_far_above_the_bracket_is_refused_naming_both_numbers():
    """The phase profile's 20 Hz case: the grid shows f/2 from Γ = 1.75, the amplitude's
    kink sits at 2.75, many errors above it."""
    row = _row(_sweep(2.75, seed=2, state_from=1.75))
    assert np.isnan(row["gamma_c"]) and np.isnan(row["gamma_c_err"]) and not row["bracketed"]
    assert row["fit_gamma_c"] == pytest.approx(2.75, abs=0.1)
    assert (row["fit_gamma_c"] - row["state_from"]) / row["fit_gamma_c_err"] >= 11
    assert "above Γ = 1.75" in row["reason"] and f"Γ_c = {row['fit_gamma_c']:.3f}" in \
        row["reason"] and "[1.5, 1.75]" in row["reason"]
    assert row["state_runs"] >= MIN_STATE_RUNS  # refused for the bracket alone


def test_onset_far_below_the_bracket_is_refused():
    row = _row(_sweep(1.6, seed=3, state_from=3.0))
    assert np.isnan(row["gamma_c"])
    assert "below Γ = 2.75" in row["reason"] and "not this state's onset" in row["reason"]


def test_an_onset_within_its_errors_of_the_bracket_is_kept():
    """Γ_c = 2.27 with the grid's f/2 from 2.25: fitted just outside the bracket
    [2, 2.25] but within BRACKET_SIGMAS errors of it."""
    row = _row(_sweep(2.27, seed=1, state_from=2.25, blocks=1))
    assert row["reason"] == "" and row["gamma_c"] > row["state_from"]
    assert row["gamma_c"] - BRACKET_SIGMAS * row["gamma_c_err"] <= row["state_from"]


# ---- (4) enough runs in the state --------------------------------------------------------

#: The default profile's main system at 10 Hz (docs/default_profile_dt1e-6/aggregate.csv):
#: Γ, state, secondary, f/2 A and spread, f/4 A and spread, blocks.
DEFAULT_10HZ = [
    (1.5, "other", "", 0.0155, 0.0080, 0.0419, 0.0092, 14),
    (2.0, "f/2", "", 0.3962, 0.0221, 0.1276, 0.0536, 10),
    (2.5, "f/2", "", 0.9807, 0.2316, 0.2607, 0.1144, 11),
    (3.0, "f/2", "", 1.3005, 0.2286, 0.4578, 0.1036, 11),
    (3.5, "f/2", "f/4", 0.9727, 0.1049, 0.9472, 0.2378, 12),
    (4.0, "none", "", 0.8176, 0.1751, 0.8537, 0.2164, 13),
    (4.5, "other", "", 0.0293, 0.0080, 0.0736, 0.0099, 11),   # a 2 T landing state
    (5.0, "f/4", "f/2", 0.8231, 0.3712, 0.9953, 0.2088, 11),
    (5.5, "f/2", "", 1.1848, 0.7488, 0.9885, 0.5839, 13),
    (6.0, "none", "", 1.0904, 0.3365, 1.0739, 0.5202, 13),
    (6.5, "f/4", "", 1.1341, 0.3968, 1.5509, 0.4903, 13),
    (7.0, "other", "", 0.8883, 0.4758, 1.5031, 0.9077, 13),
]


def test_the_one_point_f4_onset_of_the_default_profile_is_refused():
    """Its Γ_c ≈ 4.5 is set by the one quiet run at Γ = 4.5; above it only two fitted
    runs are f/4, and the grid has f/4 (as the Γ = 3.5 run's secondary) from 3.5."""
    t = pd.DataFrame(DEFAULT_10HZ, columns=[
        "Gamma", "wave_state", "wave_secondary", "wave_amplitude_half",
        "wave_amplitude_half_spread", "wave_amplitude_quarter",
        "wave_amplitude_quarter_spread", "wave_amplitude_blocks"]).assign(
            system="main", branch="independent", seed=1, f=10.0)
    row = _row(t, "f/4")
    assert np.isnan(row["gamma_c"]) and row["fit_gamma_c"] == pytest.approx(4.5, abs=0.05)
    assert row["state_runs"] == 2
    assert f"2 fitted run(s) show f/4 above the fitted Γ_c = {row['fit_gamma_c']:.3f}" in \
        row["reason"] and f"needs {MIN_STATE_RUNS}" in row["reason"]
    assert "above Γ = 3.5" in row["reason"]  # and outside the grid's bracket [3, 3.5]
    # the f/2 onset of the same runs stands (one flat run below it: a bound)
    f2 = _row(t, "f/2")
    assert f2["state_below"] <= f2["gamma_c"] <= f2["state_from"] and not f2["bracketed"]


def test_a_state_seen_at_too_few_gammas_gives_no_onset():
    t = _sweep(3.4, seed=6)          # f/2 at Γ 3.5, 3.75, 4: the fit's top two above Γ_c
    t = t[t["Gamma"] <= 3.75]
    row = _row(t)
    assert np.isnan(row["gamma_c"]) and row["state_runs"] == 2
    assert "an onset needs 3" in row["reason"] and "bracket" not in row["reason"]


# ---- a clean sweep -----------------------------------------------------------------------

def test_clean_f2_onset_recovered_within_its_error():
    z = []
    for seed in range(12):
        row = _row(_sweep(2.3, seed=seed))
        assert row["reason"] == "" and row["bracketed"] and row["error_from"] == "bootstrap"
        assert (row["state_below"], row["state_from"]) == (2.25, 2.5)
        z.append(abs(row["gamma_c"] - 2.3) / row["gamma_c_err"])
    assert np.mean(np.array(z) <= 2.0) >= 0.75 and max(z) < 4.0


# ---- (5) scatter between branches and seeds ----------------------------------------------

def test_branch_scatter_enlarges_the_error():
    """Three branches with the grid's bracket [1.625, 1.75] on each (no hysteresis the grid
    sees) but kinks at 1.64, 1.69, 1.74: each branch's bootstrap error is far below their
    scatter, which becomes every branch's error."""
    gamma = np.arange(1.25, 2.51, 0.125)
    t = pd.concat([_sweep(gc, seed=i, state_from=1.75, branch=b, gamma=gamma, slope=1.5)
                   for i, (b, gc) in enumerate((("up", 1.74), ("down", 1.64),
                                                ("independent", 1.69)))])
    o = onsets(t)
    o = o[o["band"] == "f/2"].set_index("branch")
    scatter = np.std(o["fit_gamma_c"], ddof=1)
    assert scatter > 3 * o["err_bootstrap"].max()
    for branch, row in o.iterrows():
        assert row["error_from"] == "branches" and row["reason"] == "", branch
        assert row["gamma_c_err"] == pytest.approx(scatter) == row["err_branches"]
    # each branch's Γ_c within two of these errors of the others' mean
    assert (np.abs(o["gamma_c"] - o["gamma_c"].mean()) < 2 * scatter).all()
    # where the grid brackets a branch elsewhere (hysteresis it sees), it is not pooled
    t.loc[(t["branch"] == "up") & (t["Gamma"] == 1.75), "wave_state"] = "other"
    o = onsets(t)
    o = o[o["band"] == "f/2"].set_index("branch")
    assert np.isnan(o.loc["up", "err_branches"]) and o.loc["up", "error_from"] == "bootstrap"
    assert o.loc["down", "err_branches"] == pytest.approx(
        np.std(o.loc[["down", "independent"], "fit_gamma_c"], ddof=1))


def test_seed_scatter_enters_the_error():
    gamma = np.arange(1.25, 2.51, 0.125)
    t = pd.concat([_sweep(gc, seed=s, state_from=1.75, gamma=gamma, slope=1.5, run_seed=s)
                   for s, gc in ((1, 1.64), (2, 1.74))])
    row = _row(t)
    each = [_row(t[t["seed"] == s])["fit_gamma_c"] for s in (1, 2)]
    assert row["err_seeds"] == pytest.approx(np.std(each, ddof=1))
    assert row["gamma_c_err"] == max(row["err_bootstrap"], row["err_seeds"])
    assert row["error_from"] == ("seeds" if row["err_seeds"] > row["err_bootstrap"]
                                 else "bootstrap")
    assert row["gamma_c_err"] >= np.std(each, ddof=1)
