"""Issue 20, item 2: the seed-by-seed steps of τ between neighbouring Γ (analysis/tau_steps.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.tau_steps import tau_steps

GAMMAS = [2.0, 2.1, 2.2, 2.3]


def planted_line(rng, seeds=(1, 2, 3)) -> pd.DataFrame:
    """τ_decay = 0.1 T up to Γ = 2.1 and 1.0 T from 2.2 (a tenfold jump at 2.1 → 2.2),
    each seed with its own offset (the seeds share a pile along the line) and a 5 %
    scatter; k falls fourfold across the jump, z does not change."""
    rows = []
    for s in seeds:
        offset = rng.normal(0, 0.3)
        for g in GAMMAS:
            tau = (0.1 if g < 2.15 else 1.0) * np.exp(offset + rng.normal(0, 0.05))
            rows.append({"system": "main", "f": 10.0, "Gamma": g, "seed": s,
                         "tau_decay_over_T": tau, "tau_over_T": 2 * tau,
                         "tau_ill_conditioned": float(g == 2.3 and s == 2),
                         "contact_decay_z": 0.4, "contact_decay_k_per_T": 8.0 if g < 2.15 else 2.0,
                         "wave_state": "none" if g < 2.15 else "f/2", "motion_class": "period 1"})
    # shuffled: the steps must pair the seeds by their number, not by row order
    return pd.DataFrame(rows).sample(frac=1, random_state=4).reset_index(drop=True)


def _decay(steps: pd.DataFrame) -> pd.DataFrame:
    return steps[steps["quantity"] == "tau_decay_over_T"].set_index("Gamma_lo")


def test_the_planted_jump_is_found_and_only_there():
    steps = _decay(tau_steps(planted_line(np.random.default_rng(1))))
    assert list(steps.index) == GAMMAS[:-1]
    assert list(steps["jump"]) == [False, True, False]
    jump = steps.loc[2.1]
    # paired by seed, the seeds' offsets cancel: the ratio is 10 within the 5 % scatter
    assert jump["ratio"] == pytest.approx(10.0, rel=0.1)
    assert jump["seeds"] == 3 and jump["same_sign"] == 3 and jump["t"] > 10
    assert jump["dln_sem"] < 0.1
    assert jump["dln_k"] == pytest.approx(np.log(0.25)) and jump["dln_z"] == pytest.approx(0.0)
    # seed by seed, in seed order
    assert (jump["wave_state_lo"], jump["wave_state_hi"]) == ("none, none, none", "f/2, f/2, f/2")
    assert jump["dln_per_Gamma"] == pytest.approx(jump["dln_mean"] / 0.1)
    assert steps.loc[2.0, "ratio"] == pytest.approx(1.0, abs=0.15)


def test_a_seed_stepping_the_other_way_is_not_a_jump():
    table = planted_line(np.random.default_rng(2))
    pick = (table["seed"] == 3) & (table["Gamma"] >= 2.2)
    table.loc[pick, "tau_decay_over_T"] *= 0.01   # seed 3 falls tenfold where 1, 2 rise
    jump = _decay(tau_steps(table)).loc[2.1]
    assert not jump["jump"] and jump["same_sign"] == 2 and jump["min_factor"] < 1


def test_censored_and_single_seed_steps():
    table = planted_line(np.random.default_rng(3))
    table.loc[(table["seed"] == 1) & (table["Gamma"] == 2.2), "tau_decay_over_T"] = np.nan
    jump = _decay(tau_steps(table)).loc[2.1]
    assert jump["seeds"] == 2 and jump["jump"]        # the censored seed is left out
    one = _decay(tau_steps(planted_line(np.random.default_rng(3), seeds=(1,)))).loc[2.1]
    assert one["seeds"] == 1 and not one["jump"] and np.isnan(one["dln_sem"])


def test_ill_conditioned_tau_makes_no_step_and_lines_stay_apart():
    table = planted_line(np.random.default_rng(5))
    other = table.assign(f=20.0, tau_decay_over_T=table["tau_decay_over_T"] * 3)
    steps = tau_steps(pd.concat([table, other]))
    tau = steps[(steps["quantity"] == "tau_over_T") & (steps["f"] == 10.0)]
    assert list(tau["ill_conditioned_runs"]) == [0, 0, 1]
    assert list(tau["seeds"]) == [3, 3, 2]       # seed 2's τ at 2.3 is not a measurement
    decay = steps[(steps["quantity"] == "tau_decay_over_T") & (steps["f"] == 10.0)]
    assert list(decay["seeds"]) == [3, 3, 3] and list(decay["ill_conditioned_runs"]) == [0] * 3
    # every τ at the jump's top end ill-conditioned: no jump in τ, whatever its value
    table.loc[table["Gamma"] == 2.2, "tau_ill_conditioned"] = 1.0
    tau = tau_steps(table).query("quantity == 'tau_over_T'").set_index("Gamma_lo")
    assert tau.loc[2.1, "seeds"] == 0 and not tau.loc[2.1, "jump"]
    # a line is stepped within itself: f = 20 makes no step with f = 10
    assert len(steps) == 2 * 2 * (len(GAMMAS) - 1)
    assert list(_decay(steps[steps["f"] == 20.0])["jump"]) == [False, True, False]


def test_a_fall_is_a_jump_as_a_rise_is():
    table = planted_line(np.random.default_rng(6))
    table["tau_decay_over_T"] = 0.1 / table["tau_decay_over_T"]   # tenfold fall at 2.1 → 2.2
    jump = _decay(tau_steps(table)).loc[2.1]
    assert jump["jump"] and jump["ratio"] == pytest.approx(0.1, rel=0.1) and jump["t"] < -10


def _censor(table: pd.DataFrame, gamma: float, bound: float, seeds=(1, 2, 3)) -> pd.DataFrame:
    """τ at ``gamma`` censored (U_a above 1/2 to the next landing) with lower bound
    ``bound`` in ``seeds``, as the pipeline records it."""
    table = table.assign(tau_censored=False, tau_lower_bound_over_T=0.9)
    pick = (table["Gamma"] == gamma) & table["seed"].isin(seeds)
    table.loc[pick, ["tau_over_T", "tau_censored", "tau_lower_bound_over_T"]] = \
        [np.nan, True, bound]
    return table


def test_a_censored_top_is_a_one_sided_jump():
    """From τ ≈ 0.2 T to censored with bound 0.9 T: every seed rises at least 4.5×."""
    table = planted_line(np.random.default_rng(7))
    table["tau_over_T"] = 0.2 * table["tau_over_T"] / table["tau_over_T"]
    table["tau_ill_conditioned"] = 0.0
    tau = tau_steps(_censor(table, 2.2, 0.9)).query("quantity == 'tau_over_T'")
    step = tau.set_index("Gamma_lo").loc[2.1]
    assert step["seeds"] == 0 and step["censored_hi"] == 3 and np.isnan(step["ratio"])
    assert step["jump"] and step["same_sign"] == 3
    assert step["min_factor"] == pytest.approx(4.5)
    # and from censored back down to 0.2 T at 2.3: at most 0.2/0.9, a fall of 4.5×
    back = tau.set_index("Gamma_lo").loc[2.2]
    assert back["jump"] and back["censored_lo"] == 3 and back["min_factor"] == pytest.approx(4.5)
    # a bound below the value it follows says nothing about the step
    low = tau_steps(_censor(table, 2.2, 0.1)).query("quantity == 'tau_over_T'")
    assert not low.set_index("Gamma_lo").loc[2.1, "jump"]
    # one seed measured low at the top instead: it dissents, the bounds cannot carry it
    mixed = _censor(table, 2.2, 0.9, seeds=(1, 2))
    mixed.loc[(mixed["Gamma"] == 2.2) & (mixed["seed"] == 3), "tau_over_T"] = 0.1
    step = tau_steps(mixed).query("quantity == 'tau_over_T'").set_index("Gamma_lo").loc[2.1]
    assert step["seeds"] == 1 and step["censored_hi"] == 2 and not step["jump"]
    assert step["same_sign"] == 2 and step["min_factor"] < 1


def test_two_runs_of_one_seed_at_a_point_are_refused():
    table = planted_line(np.random.default_rng(8))
    with pytest.raises(ValueError, match="two runs of seed"):
        tau_steps(pd.concat([table, table.iloc[:1]]))


def test_nothing_to_step_gives_the_columns():
    table = planted_line(np.random.default_rng(9))
    empty = tau_steps(table[table["Gamma"] == 2.0])
    assert empty.empty and {"quantity", "Gamma_lo", "ratio", "jump"} <= set(empty.columns)
