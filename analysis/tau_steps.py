"""Steps of the decay time between neighbouring Γ of a sweep, measured seed by seed.

The source reports that "a small step in Γ can change τ tenfold". Whether a step between
two neighbouring points of a grid is such a jump or the seed scatter of two plateau values
is a question for the seeds. A seed's points start from one relaxed pile (or, on a
continuation branch, from each other), so the step is taken seed by seed,
d_s = ln q(Γ_hi, s) − ln q(Γ_lo, s), and a step is a **jump** when every seed (at least
two) steps the same way by more than a factor (1.5 by default).

What is not a measurement does not make a step: an ill-conditioned half-life τ (U_a
flat at 1/2; it records where the floor sits, docs/model.md) is left out, and a censored
τ (U_a above 1/2 up to the next landing) is only a lower bound, so its step is one-sided:
from a value to a censored point the seed rises by at least the bound's factor. Bounds
count towards a jump where they point its way; the mean, its error and t are over the
seeds measured at both ends.

Beside each step the table says what changes across it: each seed's wave state and
motion class at both ends and, for runs with ``vibrate.contact_forces``, the mean log
steps of the contacts per disk z and of the share of U one contact removes, k
(observable ``ContactRate``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: The decay measures a step is taken of (per-run columns of the aggregate table, in T).
STEP_QUANTITIES = ("tau_decay_over_T", "tau_over_T")

#: Per-run columns whose log step is reported beside each step, where present.
COMPANIONS = {"z": "contact_decay_z", "k": "contact_decay_k_per_T"}

_LINE = ["system", "branch", "f"]
_COLUMNS = ["quantity", *_LINE, "Gamma_lo", "Gamma_hi", "seeds", "ratio", "dln_mean",
            "dln_sem", "t", "dln_per_Gamma", "censored_lo", "censored_hi",
            "ill_conditioned_runs", "same_sign", "min_factor", "jump", "dln_z", "dln_k",
            "wave_state_lo", "wave_state_hi", "motion_class_lo", "motion_class_hi"]


def _by_seed(rows: pd.DataFrame, quantity: str) -> tuple[pd.Series, pd.Series, int]:
    """A point's value of ``quantity`` per seed (NaN where none), its lower bound per seed
    where τ is censored (else NaN), and how many runs were left out as ill-conditioned."""
    rows = rows.set_index("seed")
    value = rows[quantity].astype(float).where(lambda v: v > 0)
    bound = pd.Series(np.nan, index=rows.index)
    left_out = 0
    if quantity == "tau_over_T":
        if "tau_ill_conditioned" in rows:
            ill = rows["tau_ill_conditioned"].fillna(False).astype(bool)
            value, left_out = value.where(~ill), int(ill.sum())
        if "tau_censored" in rows and "tau_lower_bound_over_T" in rows:
            censored = rows["tau_censored"].fillna(False).astype(bool)
            bound = rows["tau_lower_bound_over_T"].astype(float).where(censored)
    value = value.where(np.isfinite(value))
    return value, bound, left_out


def _ln_step(a: pd.Series, b: pd.Series) -> pd.Series:
    """ln b − ln a, seed by seed (aligned on the seed index); NaN where either is missing
    or not positive."""
    return np.log(b.where(b > 0)) - np.log(a.where(a > 0))


def _intervals(lo: pd.DataFrame, hi: pd.DataFrame, quantity: str):
    """Per seed at both points, the interval [d_min, d_max] of its log step (a point
    interval where both ends are measured; one-sided where one end is censored), the
    measured steps alone, and the counts of censored and ill-conditioned runs."""
    v_lo, b_lo, ill_lo = _by_seed(lo, quantity)
    v_hi, b_hi, ill_hi = _by_seed(hi, quantity)
    seeds = v_lo.index.intersection(v_hi.index)
    v_lo, b_lo, v_hi, b_hi = (s.reindex(seeds) for s in (v_lo, b_lo, v_hi, b_hi))
    measured = _ln_step(v_lo, v_hi)
    d_min = measured.fillna(_ln_step(v_lo, b_hi))   # censored top: at least this
    d_max = measured.fillna(_ln_step(b_lo, v_hi))   # censored bottom: at most this
    # a one-sided step is open on its other side
    d_max = d_max.where(d_min.isna() | d_max.notna(), np.inf)
    d_min = d_min.where(d_max.isna() | d_min.notna(), -np.inf)
    keep = d_min.notna() & d_max.notna()
    counts = (int(b_lo.notna().sum()), int(b_hi.notna().sum()), ill_lo + ill_hi)
    return d_min[keep], d_max[keep], measured.dropna(), counts


def _per_seed(rows: pd.DataFrame, column: str) -> str:
    """``column`` at a point, seed by seed in seed order, joined by ', '."""
    if column not in rows:
        return ""
    return ", ".join(str(v) for v in rows.sort_values("seed")[column])


def _step_row(lo: pd.DataFrame, hi: pd.DataFrame, quantity: str, factor: float) -> dict:
    d_min, d_max, d, (cens_lo, cens_hi, ill) = _intervals(lo, hi, quantity)
    n = len(d)
    mean = float(d.mean()) if n else np.nan
    sem = float(d.std(ddof=1) / np.sqrt(n)) if n >= 2 else np.nan
    up, down = int((d_min > 0).sum()), int((d_max < 0).sum())
    sign = 1.0 if up >= down else -1.0
    # each seed's step projected on that way, its conservative end (a bound counts only
    # where it points that way)
    toward = d_min if sign > 0 else -d_max
    row = {
        "seeds": n, "ratio": float(np.exp(mean)), "dln_mean": mean, "dln_sem": sem,
        # t has seeds − 1 degrees of freedom (1 with two seeds)
        "t": mean / sem if n >= 2 and sem > 0 else np.nan,
        "dln_per_Gamma": mean / (hi["Gamma"].iloc[0] - lo["Gamma"].iloc[0]),
        "censored_lo": cens_lo, "censored_hi": cens_hi, "ill_conditioned_runs": ill,
        "same_sign": max(up, down) if len(toward) else 0,
        "min_factor": float(np.exp(toward.min())) if len(toward) else np.nan,
    }
    row["jump"] = bool(len(toward) >= 2 and row["min_factor"] > factor)
    for name, column in COMPANIONS.items():
        if column in lo and column in hi:
            dc = _ln_step(lo.set_index("seed")[column].astype(float),
                          hi.set_index("seed")[column].astype(float)).dropna()
            row[f"dln_{name}"] = float(dc.mean()) if len(dc) else np.nan
    for column in ("wave_state", "motion_class"):
        row[f"{column}_lo"], row[f"{column}_hi"] = _per_seed(lo, column), _per_seed(hi, column)
    return row


def tau_steps(table: pd.DataFrame, quantities: tuple[str, ...] = STEP_QUANTITIES,
              factor: float = 1.5) -> pd.DataFrame:
    """The step of each decay measure between neighbouring Γ of each (system, branch, f).

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run (the aggregate table): ``system``, ``f``, ``Gamma``, ``seed``, the
        ``quantities`` (in T) and optionally ``branch``, ``wave_state``, ``motion_class``,
        ``tau_ill_conditioned``, ``tau_censored``, ``tau_lower_bound_over_T`` and the
        :data:`COMPANIONS`.
    quantities : tuple of str
        The per-run columns to step.
    factor : float
        A step is a jump when every seed (at least two) steps the same way by more than
        this factor.

    Returns
    -------
    pandas.DataFrame
        One row per quantity, line and neighbouring pair (``Gamma_lo``, ``Gamma_hi``):
        ``seeds`` measured at both ends, ``ratio`` = exp of their mean log step,
        ``dln_mean`` ± ``dln_sem`` (standard error over those seeds), ``t`` (seeds − 1
        degrees of freedom), ``dln_per_Gamma``, the censored runs at each end and the
        ill-conditioned runs left out (τ only), ``same_sign`` (seeds, bounds included,
        stepping the majority's way), ``min_factor`` (the smallest of those seeds' steps
        that way, a bound's conservative end; 0 where a seed's bound points the other
        way, < 1 where a seed steps the other way), ``jump``, each seed's wave state and
        motion class at both ends, and ``dln_z``, ``dln_k`` where the runs have them.

    Raises
    ------
    ValueError
        When a point has two runs of one seed (the steps pair the runs by seed).
    """
    table = table.assign(branch=table["branch"].fillna("independent")
                         if "branch" in table else "independent")
    repeated = table.duplicated([*_LINE, "Gamma", "seed"])
    if repeated.any():
        first = table[repeated].iloc[0]
        raise ValueError(f"tau_steps: two runs of seed {first['seed']} at Γ = "
                         f"{first['Gamma']}, f = {first['f']} of {first['system']}: "
                         "the steps pair one run per seed and point")
    rows = []
    for quantity in quantities:
        if quantity not in table:
            continue
        for line, runs in table.groupby(_LINE, sort=True):
            points = sorted(runs["Gamma"].unique())
            for g_lo, g_hi in zip(points[:-1], points[1:], strict=True):
                lo, hi = runs[runs["Gamma"] == g_lo], runs[runs["Gamma"] == g_hi]
                rows.append({"quantity": quantity, **dict(zip(_LINE, line, strict=True)),
                             "Gamma_lo": g_lo, "Gamma_hi": g_hi,
                             **_step_row(lo, hi, quantity, factor)})
    return pd.DataFrame(rows).reindex(columns=_COLUMNS)
