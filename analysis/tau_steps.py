"""Steps of the decay time between neighbouring Γ of a sweep, measured seed by seed.

The source reports that "a small step in Γ can change τ tenfold". Whether a step between
two neighbouring points of a grid is such a jump or the seed scatter of two plateau values
is a question for the seeds: each seed's points share its relaxed pile, so the step is
taken seed by seed, d_s = ln q(Γ_hi, s) − ln q(Γ_lo, s), and a step is a **jump** when
every seed steps the same way by more than a factor (1.5 by default). Beside it the table
says what changes across the step: the wave states and motion classes at both ends and,
for runs with ``vibrate.contact_forces``, the mean log steps of the contacts per disk z
and of the share of U one contact removes, k (observable ``ContactRate``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: The decay measures a step is taken of (per-run columns of the aggregate table, in T).
STEP_QUANTITIES = ("tau_decay_over_T", "tau_over_T")

#: Per-run columns whose log step is reported beside each step, where present.
COMPANIONS = {"z": "contact_decay_z", "k": "contact_decay_k_per_T"}

_LINE = ["system", "branch", "f"]


def _states(rows: pd.DataFrame, column: str) -> str:
    """The distinct values of ``column`` over a point's seeds, joined by '/'."""
    if column not in rows:
        return ""
    return "/".join(sorted({str(v) for v in rows[column].dropna()}))


def _log_steps(lo: pd.DataFrame, hi: pd.DataFrame, column: str) -> pd.Series:
    """ln hi − ln lo per seed present at both points with a finite positive value."""
    a = lo.set_index("seed")[column].astype(float)
    b = hi.set_index("seed")[column].astype(float)
    d = np.log(b.where(b > 0)) - np.log(a.where(a > 0))
    return d[np.isfinite(d)]


def _step_row(lo: pd.DataFrame, hi: pd.DataFrame, quantity: str, factor: float) -> dict:
    d = _log_steps(lo, hi, quantity)
    n = len(d)
    mean = float(d.mean()) if n else np.nan
    sem = float(d.std(ddof=1) / np.sqrt(n)) if n >= 2 else np.nan
    sign = np.sign(mean) if n else 0.0
    row = {
        "seeds": n,
        "ratio": float(np.exp(mean)) if n else np.nan,
        "dln_mean": mean,
        "dln_sem": sem,
        "t": mean / sem if n >= 2 and sem > 0 else np.nan,
        "same_sign": int((np.sign(d) == sign).sum()) if n else 0,
        # the smallest step of any seed in the mean's direction, as a factor
        "min_factor": float(np.exp((sign * d).min())) if n else np.nan,
    }
    row["jump"] = bool(n >= 2 and row["min_factor"] > factor)
    if "tau_ill_conditioned" in lo and quantity == "tau_over_T":
        flags = pd.concat([lo["tau_ill_conditioned"], hi["tau_ill_conditioned"]])
        row["ill_conditioned_runs"] = int(flags.fillna(0).astype(bool).sum())
    for name, column in COMPANIONS.items():
        if column in lo and column in hi:
            dc = _log_steps(lo, hi, column)
            row[f"dln_{name}"] = float(dc.mean()) if len(dc) else np.nan
    for column in ("wave_state", "motion_class"):
        row[f"{column}_lo"] = _states(lo, column)
        row[f"{column}_hi"] = _states(hi, column)
    return row


def tau_steps(table: pd.DataFrame, quantities: tuple[str, ...] = STEP_QUANTITIES,
              factor: float = 1.5) -> pd.DataFrame:
    """The step of each decay measure between neighbouring Γ of each (system, branch, f).

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run (the aggregate table): ``system``, ``f``, ``Gamma``, ``seed``, the
        ``quantities`` (in T) and optionally ``branch``, ``wave_state``, ``motion_class``,
        ``tau_ill_conditioned`` and the :data:`COMPANIONS`.
    quantities : tuple of str
        The per-run columns to step.
    factor : float
        A step is a jump when every seed (at least two) steps the same way by more than
        this factor.

    Returns
    -------
    pandas.DataFrame
        One row per quantity, line and neighbouring pair (``Gamma_lo``, ``Gamma_hi``):
        ``seeds`` (paired at both ends), ``ratio`` = exp of the mean log step,
        ``dln_mean`` ± ``dln_sem`` (standard error over seeds), ``t``, ``same_sign``
        (seeds stepping the mean's way), ``min_factor`` (the smallest such step),
        ``jump``, the ends' wave states and motion classes, ``dln_z`` and ``dln_k`` where
        the runs have them, and for τ the number of ill-conditioned runs at the ends.
    """
    if "branch" not in table:
        table = table.assign(branch="independent")
    rows = []
    for quantity in quantities:
        if quantity not in table:
            continue
        for line, runs in table.groupby(_LINE, sort=True):
            points = sorted(runs["Gamma"].unique())
            for g_lo, g_hi in zip(points[:-1], points[1:], strict=True):
                lo = runs[runs["Gamma"] == g_lo]
                hi = runs[runs["Gamma"] == g_hi]
                rows.append({"quantity": quantity, **dict(zip(_LINE, line, strict=True)),
                             "Gamma_lo": g_lo, "Gamma_hi": g_hi,
                             **_step_row(lo, hi, quantity, factor)})
    return pd.DataFrame(rows)
