"""The reversal of the horizontal flow at a landing, disk by disk and as an f/2 pattern
(issue 20, item 3; docs/model.md, "The reversal at impact").

Per disk: across each steady landing (t_b → t_a, the snapshots of the field
correlations) whether its v_x changes sign, grouped by its height above the lowest disk of
its x bin at t_b (in mean diameters) and by the surface slope ∂x s (or ∂x h) of its bin at
t_b. Each landing contributes sums (:func:`landing_sums`); fractions and pooled
correlations are functions of the sums over landings (:func:`summarise`), so the error is
a delete-one-block jackknife over consecutive landings (:func:`jackknife`).

As a pattern: the f/2 standing wave flips its sign once a period, so its part of a field
at a landing is the part that alternates from landing to landing,
A_k = (F_k − (F_{k−1} + F_{k+1}) / 2) / 2 (:func:`alternating`: exact for (−1)^k, zero for
a constant; white noise keeps :data:`ALT_SHARE_WHITE` of its variance). r(V_x(t_a), F(t_b))
splits exactly into the alternating parts' covariance, the cross terms and the rest's
(:func:`r_parts`); a reversal that is the wave's sign change lives in the first, one that
is not shows in the rest's own correlation ``r_rest``.

Pure numpy; the observable that feeds it is :class:`analysis.observables.Reversal`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from analysis.fields import periodic_derivative
from analysis.stats import pearson

#: The per-landing sums, in order (last axis of :func:`landing_sums`): disks, reversed,
#: reversed relative to the bin mean, moving downhill after, and the five sums of the
#: pooled Pearson r of v_x after against before.
SUMS = ("n", "rev", "rev_fluct", "downhill", "sa", "sb", "sab", "saa", "sbb")
#: Share of white noise's variance that :func:`alternating` keeps (3/8: weights ½, −¼, −¼).
ALT_SHARE_WHITE = 3.0 / 8.0


def column_heights(x: np.ndarray, y: np.ndarray, width: float, n_bins: int,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Each disk's periodic x bin and its height (cm) above the lowest disk centre of
    that bin.

    Parameters
    ----------
    x, y : numpy.ndarray
        Disk centres (cm).
    width : float
        The periodic box width W (cm).
    n_bins : int
        Bins across W.
    """
    b = np.floor(np.mod(x, width) / (width / n_bins)).astype(int) % n_bins
    lowest = np.full(n_bins, np.inf)
    np.minimum.at(lowest, b, y)
    return b, y - lowest[b]


def value_groups(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Bin of each value among the inner ``edges`` (len(edges) + 1 bins, open at both
    ends)."""
    return np.searchsorted(edges, values, side="right")


def landing_sums(v_before: np.ndarray, v_after: np.ndarray, fluct_before: np.ndarray,
                 fluct_after: np.ndarray, slope: np.ndarray, groups: np.ndarray,
                 n_groups: int) -> np.ndarray:
    """One landing's sums per group (:data:`SUMS`), shape (n_groups, len(SUMS)).

    Parameters
    ----------
    v_before, v_after : numpy.ndarray
        Each disk's v_x at t_b and t_a (any unit).
    fluct_before, fluct_after : numpy.ndarray
        The same less the mean V_x of the disk's bin at that snapshot.
    slope : numpy.ndarray
        The surface slope at the disk's bin at t_b (dimensionless): a disk moves
        downhill after the landing where v_after · slope < 0.
    groups : numpy.ndarray
        Each disk's group, 0 … n_groups − 1.
    """
    columns = (np.ones_like(v_before), v_before * v_after < 0,
               fluct_before * fluct_after < 0, v_after * slope < 0,
               v_after, v_before, v_after * v_before, v_after**2, v_before**2)
    return np.stack([np.bincount(groups, weights=np.asarray(c, float), minlength=n_groups)
                     for c in columns], axis=-1)


def summarise(sums: np.ndarray) -> dict[str, np.ndarray]:
    """Fractions and the pooled r from sums over landings (last axis :data:`SUMS`).

    Returns
    -------
    dict of str to numpy.ndarray
        ``fraction`` (of disks whose v_x changes sign), ``fraction_fluct`` (the same for
        v_x less the bin's mean V_x), ``downhill`` (of disks moving against the slope's
        sign after the landing) and ``r_disk`` (Pearson r of v_x after against before,
        pooled over disks and landings); NaN where a group is empty.
    """
    s = {name: sums[..., k] for k, name in enumerate(SUMS)}
    n = s["n"]
    with np.errstate(invalid="ignore", divide="ignore"):
        cov = s["sab"] - s["sa"] * s["sb"] / n
        var = (s["saa"] - s["sa"] ** 2 / n) * (s["sbb"] - s["sb"] ** 2 / n)
        return {"fraction": s["rev"] / n, "fraction_fluct": s["rev_fluct"] / n,
                "downhill": s["downhill"] / n, "r_disk": cov / np.sqrt(var)}


def jackknife(per_landing: np.ndarray, statistic: Callable[[np.ndarray], np.ndarray],
              blocks: int) -> np.ndarray:
    """Delete-one-block jackknife standard error of ``statistic(per_landing.sum(0))``
    over ``blocks`` blocks of consecutive landings (rows; fewer rows: one each);
    σ² = (K − 1)/K Σ (θ_k − mean θ)², elementwise. NaN with fewer than two landings."""
    total = per_landing.sum(axis=0)
    n = len(per_landing)
    if n < 2:
        return np.full(np.shape(statistic(total)), np.nan)
    k = min(blocks, n)
    edges = np.linspace(0, n, k + 1).round().astype(int)
    theta = np.array([statistic(total - per_landing[edges[j]:edges[j + 1]].sum(axis=0))
                      for j in range(k)])
    return np.sqrt((k - 1) / k * np.sum((theta - theta.mean(axis=0)) ** 2, axis=0))


def alternating(value: np.ndarray, previous: np.ndarray, following: np.ndarray,
                ) -> np.ndarray:
    """The part of a landing's pattern that flips sign from landing to landing:
    (F_k − (F_{k−1} + F_{k+1}) / 2) / 2, the f/2 standing wave's part (exact for a pattern
    ∝ (−1)^k, zero for one that stays)."""
    return (value - (previous + following) / 2.0) / 2.0


def r_parts(after: np.ndarray, before: np.ndarray, after_alt: np.ndarray,
            before_alt: np.ndarray) -> dict[str, float]:
    """r(after, before) over x split into its alternating, cross and rest parts.

    With after = A_a + R_a and before = A_b + R_b (x means removed; A the alternating
    parts, R the rest), r = [cov(A_a, A_b) + cov(A_a, R_b) + cov(R_a, A_b) + cov(R_a, R_b)]
    / (σ_a σ_b): ``alt``, ``cross`` and ``rest`` are those terms (they sum to ``r``);
    ``r_rest`` is the rests' own Pearson r; ``share_after``/``share_before`` the
    alternating parts' share of each field's variance. NaN where a field is constant.
    """
    def centred(v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, float)
        return v - v.mean()

    a, b, aa, ba = centred(after), centred(before), centred(after_alt), centred(before_alt)
    ra, rb = a - aa, b - ba
    norm = np.sqrt(np.sum(a * a) * np.sum(b * b))
    if not norm > 0:
        return dict.fromkeys(("r", "alt", "cross", "rest", "r_rest", "share_after",
                              "share_before"), float("nan"))
    rest_norm = np.sqrt(np.sum(ra * ra) * np.sum(rb * rb))
    return {"r": float(np.sum(a * b) / norm), "alt": float(np.sum(aa * ba) / norm),
            "cross": float((np.sum(aa * rb) + np.sum(ra * ba)) / norm),
            "rest": float(np.sum(ra * rb) / norm),
            "r_rest": float(np.sum(ra * rb) / rest_norm) if rest_norm > 0 else float("nan"),
            "share_after": float(np.sum(aa * aa) / np.sum(a * a)),
            "share_before": float(np.sum(ba * ba) / np.sum(b * b))}


def neighbours(idx_b: np.ndarray, per_period: float, tolerance: float = 0.25) -> np.ndarray:
    """Per landing: whether the landings before and after it lie one period away (t_b
    snapshots ``per_period`` apart within ``tolerance`` of a period), so that the
    alternation from landing to landing is the pattern's from period to period."""
    idx_b = np.asarray(idx_b, float)
    ok = np.zeros(idx_b.size, bool)
    if idx_b.size >= 3:
        gap = np.diff(idx_b) / per_period
        one = np.abs(gap - 1.0) <= tolerance
        ok[1:-1] = one[:-1] & one[1:]
    return ok


#: Height groups of the disk table: one mean diameter each, the last open above.
HEIGHT_GROUPS = 12
#: Slope groups of the disk table: equal shares of the disk–landing pairs (sextiles).
SLOPE_GROUPS = 6
#: Blocks of consecutive landings for the jackknife errors.
BLOCKS = 5


@dataclass(frozen=True)
class Crossing:
    """One landing's disks, in atom order: v_x at t_b and t_a (cm/s), the same less
    their bin's mean V_x, the height above the lowest disk of their bin at t_b (cm), and
    the surface slopes ∂x s and ∂x h of their bin at t_b."""

    before: np.ndarray
    after: np.ndarray
    fluct_before: np.ndarray
    fluct_after: np.ndarray
    height: np.ndarray
    slope_s: np.ndarray
    slope_h: np.ndarray


def _group_rows(crossings: Sequence[Crossing], kind: str, values: list[np.ndarray],
                edges: np.ndarray, slope: str) -> list[dict[str, Any]]:
    """The table rows of one grouping: ``values`` per landing (the kind's unit) cut at the
    inner ``edges``; downhill judged against the crossing's ``slope`` attribute."""
    n_groups = len(edges) + 1
    groups = [value_groups(v, edges) for v in values]
    per = np.stack([landing_sums(c.before, c.after, c.fluct_before, c.fluct_after,
                                 getattr(c, slope), g, n_groups)
                    for c, g in zip(crossings, groups, strict=True)])
    names = ("fraction", "fraction_fluct", "downhill", "r_disk")

    def stat(s: np.ndarray) -> np.ndarray:
        out = summarise(s)
        return np.stack([out[k] for k in names])

    value, err = stat(per.sum(axis=0)), jackknife(per, stat, BLOCKS)
    pooled, pooled_g = np.concatenate(values), np.concatenate(groups)
    lo, hi = np.concatenate([[-np.inf], edges]), np.concatenate([edges, [np.inf]])
    rows = []
    for g in range(n_groups):
        inside = pooled[pooled_g == g]
        row = {"kind": kind, "group": g, "lo": lo[g], "hi": hi[g],
               "centre": float(np.median(inside)) if inside.size else np.nan,
               "n": int(per[:, g, 0].sum()), "n_landings": len(crossings)}
        for k, name in enumerate(names):
            row[name], row[f"{name}_err"] = float(value[k, g]), float(err[k, g])
        rows.append(row)
    return rows


def disk_rows(crossings: Sequence[Crossing], diameter: float,
              slopes: bool = True) -> list[dict[str, Any]]:
    """The disk table: every disk (``all``), by height (mean ``diameter`` units, groups of
    :data:`HEIGHT_GROUPS`) and, with ``slopes``, by ∂x s and ∂x h at t_b (sextiles of the
    pooled disk–landing pairs; ``centre`` the group's median); without, the downhill share
    is NaN. Empty without landings."""
    if not crossings:
        return []
    rows = _group_rows(crossings, "all", [np.zeros(c.before.size) for c in crossings],
                       np.array([]), "slope_s")
    rows += _group_rows(crossings, "height", [c.height / diameter for c in crossings],
                        np.arange(1.0, HEIGHT_GROUPS), "slope_s")
    if not slopes:  # no slope to move down: the downhill share means nothing
        return [{**r, "downhill": np.nan, "downhill_err": np.nan} for r in rows]
    q = np.arange(1, SLOPE_GROUPS) / SLOPE_GROUPS
    for kind in ("slope_s", "slope_h"):
        values = [getattr(c, kind) for c in crossings]
        rows += _group_rows(crossings, kind, values, np.quantile(np.concatenate(values), q),
                            kind)
    return rows


#: Per-landing pattern measures (:func:`pattern_table`), the columns' order.
PATTERN = ("r_Vx", "r_Vx_alt", "r_Vx_cross", "r_Vx_rest", "r_Vx_r_rest", "Vx_alt_share_a",
           "Vx_alt_share_b", "r_dVy", "r_dVy_alt", "r_dVy_cross", "r_dVy_rest",
           "r_dVy_r_rest", "dVy_alt_share_b", "r_dVy_dh_alt", "r_Vy_h_alt", "r_Vx_lag1",
           "r_Vx_persist")


def pattern_table(fields: Mapping[str, np.ndarray], idx_b: np.ndarray, idx_a: np.ndarray,
                  per_period: float, dx: float) -> np.ndarray:
    """Per landing (rows, in order) the :data:`PATTERN` measures; NaN where a landing's
    neighbours are not one period away (:func:`neighbours`; the last two columns need
    only the next one).

    Parameters
    ----------
    fields : mapping of str to numpy.ndarray
        ``Vx``, ``Vy``, ``dVy`` and ``h``, each (n_frames, n_bins) (cm/s, cm).
    idx_b, idx_a : numpy.ndarray
        Each landing's t_b and t_a snapshot (consecutive landings of the run).
    per_period : float
        Snapshots per period.
    dx : float
        Bin width (cm).
    """
    vx, vy, dvy, h = (fields[k] for k in ("Vx", "Vy", "dVy", "h"))
    out = np.full((len(idx_b), len(PATTERN)), np.nan)
    both = neighbours(idx_b, per_period)
    for j in np.nonzero(both)[0]:
        b, a = idx_b[j - 1:j + 2], idx_a[j - 1:j + 2]
        vx_a, vx_b = alternating(*vx[a[[1, 0, 2]]]), alternating(*vx[b[[1, 0, 2]]])
        pv = r_parts(vx[a[1]], vx[b[1]], vx_a, vx_b)
        pd_ = r_parts(vx[a[1]], dvy[b[1]], vx_a, alternating(*dvy[b[[1, 0, 2]]]))
        h_alt = alternating(*h[b[[1, 0, 2]]])
        out[j, :15] = [pv["r"], pv["alt"], pv["cross"], pv["rest"], pv["r_rest"],
                       pv["share_after"], pv["share_before"], pd_["r"], pd_["alt"],
                       pd_["cross"], pd_["rest"], pd_["r_rest"], pd_["share_before"],
                       pearson(dvy[b[1]], periodic_derivative(h_alt, dx)),
                       pearson(vy[b[1]], h_alt)]
    gap = np.abs(np.diff(np.asarray(idx_b, float)) / per_period - 1.0) <= 0.25
    for j in np.nonzero(gap)[0]:
        out[j, 15:] = [pearson(vx[idx_b[j + 1]], vx[idx_b[j]]),
                       pearson(vx[idx_b[j + 1]], vx[idx_a[j]])]
    return out


def pattern_scalars(table: np.ndarray) -> dict[str, float]:
    """Each :data:`PATTERN` measure's mean over the landings where it is defined and its
    block jackknife error (``_err``), and how many landings the alternation used."""
    out: dict[str, float] = {}
    for k, name in enumerate(PATTERN):
        col = table[:, k]
        col = col[np.isfinite(col)]
        out[name] = float(col.mean()) if col.size else np.nan
        out[f"{name}_err"] = _mean_jackknife(col)
    out["n_pattern_landings"] = int(np.sum(np.isfinite(table[:, 1]))) if len(table) else 0
    return out


def _mean_jackknife(values: np.ndarray) -> float:
    """Block jackknife error of the mean of ``values`` (rows in time order)."""
    if values.size < 2:
        return float("nan")
    rows = np.stack([values, np.ones_like(values)], axis=1)
    return float(jackknife(rows, lambda s: s[0] / s[1], BLOCKS))
