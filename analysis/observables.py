"""The per-run observables, each in one place, and their ordered registry :data:`OBSERVABLES`.

An observable is a subclass of :class:`Observable` (after MDAnalysis's ``AnalysisBase``:
``_prepare`` / ``_single_frame`` / ``_conclude``): it names the files it writes
(``files``, names from :mod:`granwave.formats`), may ask for a per-frame step during the
one streaming pass over the dump (:meth:`Observable.prepare`), and concludes from the run's
:class:`analysis.context.RunContext` with a :class:`Result`: its tables, file name → table,
and its scalars for observables.json. :func:`analysis.pipeline.analyse_run` makes a fresh
instance of each registered class per run, writes every table with its file's writer and
the scalars of all of them, in registry order, into observables.json;
:data:`analysis.pipeline.RUN_OUTPUTS` is derived from the declared files
(:func:`declared_files`).

Adding an observable: a subclass here (or anywhere) and its class in :data:`OBSERVABLES`
(or ``OBSERVABLES + (MyObservable,)`` passed to ``analyse_run(..., observables=...)``).
What each one measures, and why so: :mod:`analysis.pipeline`'s docstring.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from analysis import contact_rate as cr
from analysis import events as ev
from analysis import flight as fl
from analysis import impact as im
from analysis import reversal as rv
from analysis import waves
from analysis.context import FrameStep, RunContext
from analysis.fields import FIELD_NAMES, bin_edges, periodic_derivative
from analysis.readers import Frame
from analysis.stats import (
    VelocityAutocorrelation,
    above_floor,
    aligned_decay,
    block_jackknife,
    crossing_condition,
    decay_curve,
    decay_fit,
    decay_half_life,
    half_life,
    pearson,
)
from granwave.formats import C_T, FIELDS, FLIGHTS, IMPACT, R_DELAY, R_TABLE, REVERSAL, U_A, U_P

#: Fewer bins than this make the field correlations meaningless (the narrow tube has
#: 2–3): they are then NaN; the wave state needs waves.MIN_BINS, else "undetermined".
MIN_BINS = 4

#: Snapshot shifts of the r sensitivity table: (t_a later by, t_b earlier by).
R_SHIFTS = ((0, 0), (1, 0), (2, 0), (0, 1), (0, 2))
#: The t_a delay scan (``r_delay.csv``): t_a later than the source's (the first snapshot at
#: or after the U peak, delay 0) by 0, 1, 2, … snapshots, up to this many periods.
R_DELAY_MAX_OVER_T = 0.3
#: The delay (periods; the nearest snapshot) of the scan's scalars ``r_<field>_delay_quarter``.
R_DELAY_QUARTER_OVER_T = 0.25

#: A table as an observable returns it: a DataFrame (``.csv``), a mapping of names to
#: arrays (``.npz``) or a JSON-able mapping (``.json``).
Table = pd.DataFrame | Mapping[str, Any]


@dataclass(frozen=True)
class Result:
    """What one observable concludes with.

    Attributes
    ----------
    tables : dict of str to Table
        File name (one of the observable's ``files``) → its table.
    scalars : dict
        Entries of observables.json (units in their names: ``_over_T``, or v0, cm, s).
    """

    tables: dict[str, Table] = field(default_factory=dict)
    scalars: dict[str, Any] = field(default_factory=dict)


class Observable:
    """One per-run observable; a fresh instance per run.

    Subclasses set :attr:`files` and override :meth:`conclude`, and :meth:`prepare` where
    they need a per-frame step.
    """

    #: The files :meth:`conclude` returns tables for (names from granwave.formats).
    files: ClassVar[tuple[str, ...]] = ()

    def prepare(self, params: dict[str, Any], opts: dict[str, Any]) -> FrameStep | None:
        """Before the streaming pass: the per-frame step to feed (default: none).

        Parameters
        ----------
        params : dict
            The run's resolved parameters (``params.json``).
        opts : dict
            The ``analysis`` section of the config.
        """
        return None

    def conclude(self, ctx: RunContext) -> Result:
        """The observable's tables and scalars over the run's analysed part."""
        raise NotImplementedError


def declared_files(observables: Sequence[type[Observable]]) -> tuple[str, ...]:
    """The files ``observables`` write, in registry order; a file declared twice raises
    ValueError."""
    names = tuple(name for obs in observables for name in obs.files)
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"files declared by more than one observable: {twice}")
    return names


def _mean_err(values: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of the finite entries (NaN if none)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan")
    err = float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else float("nan")
    return float(v.mean()), err


class RunSummary(Observable):
    """The run's identity, its analysed span, the landings and the steady window; U(t) and
    p(t) (``U_p.csv``: U / v0, p per width in dyn/cm, heights in cm)."""

    files = (U_P,)

    def conclude(self, ctx: RunContext) -> Result:
        p, s, t = ctx.params, ctx.series, ctx.t
        table = pd.DataFrame({"t": t, "t_over_T": t / ctx.period, "U": ctx.u,
                              "p_per_width": s["p"] / p["W"], "y_plate": s["y_plate"],
                              "com_y": s["com_y"]})
        scalars = {
            "system": p["system"], "seed": p["seed"], "Gamma": p["Gamma"], "f": p["f"],
            "branch": p.get("branch", "independent"), "gravity": p["gravity"],
            "analysed_periods": float(t[-1] / ctx.period), "n_landings": len(ctx.found),
            **ctx.steady.summary(),
        }
        return Result({U_P: table}, scalars)


class Collisions(Observable):
    """Peak U, the collision velocity (/ v0), the rise lags and the collision period of the
    steady landings."""

    def conclude(self, ctx: RunContext) -> Result:
        t, u, steady, period = ctx.t, ctx.u, ctx.chosen, ctx.period
        v_coll = ctx.collision_velocity(np.nonzero(ctx.idx_b >= 0)[0])
        peaks_t = t[[c.peak for c in steady]]
        lag = np.abs(ev.rise_times(t, u, steady) - peaks_t) if steady else np.array([])
        obs: dict[str, Any] = {
            "n_collisions": len(steady),
            "collision_period_over_T": (float(np.median(np.diff(peaks_t)) / period)
                                        if len(steady) > 1 else float("nan")),
            "rise_lag_max_over_T": float(lag.max() / period) if lag.size else float("nan"),
            "rise_lag_median_over_T": (float(np.median(lag) / period) if lag.size
                                       else float("nan")),
            "n_collision_velocity": int(v_coll.size),
        }
        obs["peak_U"], obs["peak_U_err"] = _mean_err(np.array([u[c.u_peak] for c in steady]))
        obs["collision_velocity"], obs["collision_velocity_err"] = _mean_err(v_coll)
        return Result({}, obs)


#: τ's conditioning (docs/model.md, U_a): U_a's slope at the crossing is the least-squares
#: slope over the lags within this many periods of τ (at most τ/2).
TAU_SLOPE_WINDOW_OVER_T = 0.05
#: τ is ill-conditioned where its crossing error δτ exceeds this fraction of τ, or where
#: U_a never leaves its error band below 1/2 within the lags half the segments reach.
TAU_ILL_CONDITIONED_FRACTION = 0.05
#: Blocks of consecutive steady landings for the jackknife errors of τ and τ_decay.
TAU_BLOCKS = 5
#: τ_decay's fit runs from the U peak while the mean decay above the floor is at least
#: this (two half-lives of an exponential) and this many times its standard error.
TAU_DECAY_LEVEL = 0.25
TAU_DECAY_SNR = 3.0


def _tau_or_bound(segments: np.ndarray, dt: float) -> float:
    """The half-life of the segments' aligned mean, or where it is censored the span it
    stays above 1/2 over (a lower bound; the jackknife's replicates)."""
    tau, span = decay_half_life(segments, dt)
    return tau if np.isfinite(tau) else span


class Decay(Observable):
    """U_a(t) from each steady U peak to the next landing's start (``U_a.csv``); τ with its
    conditioning and block error, τ_floor and τ_decay (s and periods)."""

    files = (U_A,)

    def conclude(self, ctx: RunContext) -> Result:
        t, period = ctx.t, ctx.period
        dt = float(np.median(np.diff(t)))
        starts = np.array([c.u_peak for c in ctx.chosen], int)
        u_a, count, segs = aligned_decay(ctx.u, starts, np.array(ctx.next_start, int))
        lags = np.arange(u_a.size) * dt
        floor = above_floor(segs)
        with np.errstate(invalid="ignore"):
            u_floor = np.nanmean(floor, axis=0) if len(segs) else np.array([])
        reach = lags[count >= max(1, len(segs) / 2)] if len(segs) else np.array([])
        span = float(reach[-1] + dt) if reach.size else float("nan")
        tau = half_life(reach, u_a[: reach.size]) if reach.size else float("nan")
        tau_floor = half_life(reach, u_floor[: reach.size]) if reach.size else float("nan")
        each = np.array([half_life(lags, seg) for seg in segs])
        each_floor = np.array([half_life(lags, seg) for seg in floor])
        table = pd.DataFrame({"t_over_T": lags / period, "U_a": u_a,
                              "U_a_std": np.nanstd(segs, axis=0) if len(segs) else np.nan,
                              "U_a_floor": u_floor, "n_segments": count})
        obs = {"tau_over_T": tau / period, "tau": tau,
               "tau_err_over_T": _mean_err(each)[1] / period if np.isfinite(tau) else np.nan,
               "tau_censored": bool(np.isnan(tau) and len(segs) > 0),
               "tau_lower_bound_over_T": span / period,
               "tau_floor_over_T": tau_floor / period,
               "tau_floor_err_over_T": _mean_err(each_floor)[1] / period,
               "n_decay_segments": len(segs)}
        return Result({U_A: table}, {**obs, **self._conditioning(segs, dt, tau, period)})

    @staticmethod
    def _conditioning(segs: np.ndarray, dt: float, tau: float,
                      period: float) -> dict[str, Any]:
        """τ's crossing slope and error and its flag, its block jackknife error, and
        τ_decay with its own (docs/model.md)."""
        curve, sem = decay_curve(segs)
        window = min(TAU_SLOPE_WINDOW_OVER_T * period, tau / 2) if np.isfinite(tau) else 0.0
        slope, err, unresolved = crossing_condition(np.arange(curve.size) * dt, curve, sem,
                                                    tau, window)
        tau_decay = decay_fit(segs, dt, TAU_DECAY_LEVEL, TAU_DECAY_SNR)
        ill = np.isfinite(tau) and (unresolved or err > TAU_ILL_CONDITIONED_FRACTION * tau)
        return {
            "tau_crossing_slope_per_T": slope * period,
            "tau_crossing_err_over_T": err / period,
            "tau_crossing_unresolved": bool(unresolved),
            "tau_ill_conditioned": bool(ill),
            "tau_block_err_over_T": (
                block_jackknife(segs, lambda s: _tau_or_bound(s, dt), TAU_BLOCKS) / period
                if np.isfinite(tau) else np.nan),
            "tau_decay_over_T": tau_decay / period,
            "tau_decay_err_over_T": (
                block_jackknife(segs, lambda s: decay_fit(s, dt, TAU_DECAY_LEVEL,
                                                          TAU_DECAY_SNR), TAU_BLOCKS) / period
                if np.isfinite(tau_decay) else np.nan),
        }


class Correlations(Observable):
    """r(V_x(t_a), field(t_b)) per field and per (t_a, t_b) shift (``r_table.csv``): the
    mean over the landings where both snapshots exist, their spread and how many they are;
    and per field and t_a delay after the source's t_a, 0 to :data:`R_DELAY_MAX_OVER_T` in
    snapshot steps (``r_delay.csv``, delay 0, the source's choice and the r of the tables,
    marked ``source``), with the delay maximising |r(V_x)| and r at
    :data:`R_DELAY_QUARTER_OVER_T` as scalars.

    Only where the box has :data:`MIN_BINS` bins, Γ ≤ ``analysis.correlation_max_gamma``
    and at least ``analysis.n_collisions`` steady landings; NaN otherwise.
    """

    files = (R_TABLE, R_DELAY)

    def conclude(self, ctx: RunContext) -> Result:
        opts = ctx.opts
        spatial = bin_edges(ctx.params["W"], opts["bin_width"])[0] >= MIN_BINS
        corr_ok = spatial and ctx.params["Gamma"] <= opts["correlation_max_gamma"]
        n = len(ctx.chosen) if corr_ok and len(ctx.chosen) >= opts["n_collisions"] else 0
        table = self._table(ctx.snapshots.fields, ctx.idx_b[:n], ctx.idx_a[:n])
        obs: dict[str, Any] = {}
        for row in table.itertuples():
            suffix = {(0, 0): "", (1, 0): "_a1", (2, 0): "_a2", (0, 1): "_b1", (0, 2): "_b2"}[
                (row.t_a_later, row.t_b_earlier)]
            obs[f"r_{row.field}{suffix}"] = row.r
            if not suffix:
                obs[f"r_{row.field}_std"] = row.r_std
        base = table[(table["t_a_later"] == 0) & (table["t_b_earlier"] == 0)]
        obs["n_correlation_collisions"] = int(base["n_collisions"].iloc[0]) if len(base) else 0
        delay, delay_obs = self._delay_scan(ctx.snapshots.fields, ctx.idx_b[:n],
                                            ctx.idx_a[:n], ctx.params["dump_every"],
                                            ctx.params["steps_per_period"])
        return Result({R_TABLE: table, R_DELAY: delay}, {**obs, **delay_obs})

    @classmethod
    def _delay_scan(cls, fields: Mapping[str, np.ndarray], idx_b: np.ndarray,
                    idx_a: np.ndarray, every: int, spp: int,
                    ) -> tuple[pd.DataFrame, dict[str, Any]]:
        """The r table over the t_a delays (``r_delay.csv``) and its scalars.

        A snapshot every ``every`` of the ``spp`` steps of a period: delay k snapshots is
        k every / spp periods after the source's t_a, k = 0 … the last within
        :data:`R_DELAY_MAX_OVER_T`. The best delay is the one of largest |r(V_x)|.
        """
        snap_over_T = every / spp
        steps = np.arange(int(np.floor(R_DELAY_MAX_OVER_T / snap_over_T + 1e-9)) + 1)
        scan = cls._table(fields, idx_b, idx_a, tuple((int(k), 0) for k in steps))
        scan = scan.rename(columns={"t_a_later": "delay_snapshots"}).drop(
            columns="t_b_earlier")
        scan.insert(2, "delay_over_T", scan["delay_snapshots"] * every / spp)
        scan["source"] = scan["delay_snapshots"] == 0
        vx = scan[scan["field"] == "Vx"].set_index("delay_snapshots")["r"]
        finite = vx[np.isfinite(vx)]
        best = int(finite.abs().idxmax()) if len(finite) else -1
        quarter = int(min(np.floor(R_DELAY_QUARTER_OVER_T / snap_over_T + 0.5), steps[-1]))
        at_quarter = scan[scan["delay_snapshots"] == quarter].set_index("field")["r"]
        obs: dict[str, Any] = {
            "r_Vx_delay_best_over_T": best * every / spp if best >= 0 else np.nan,
            "r_Vx_delay_best": float(vx[best]) if best >= 0 else np.nan,
            "r_delay_quarter_over_T": quarter * every / spp,
            **{f"r_{name}_delay_quarter": float(at_quarter[name]) for name in FIELD_NAMES}}
        return scan, obs

    @staticmethod
    def _table(fields: Mapping[str, np.ndarray], idx_b: np.ndarray, idx_a: np.ndarray,
               shifts: Sequence[tuple[int, int]] = R_SHIFTS) -> pd.DataFrame:
        """One row per (field, shift) of ``shifts``: (t_a later by, t_b earlier by)
        snapshots (default :data:`R_SHIFTS`)."""
        rows = []
        n = len(fields["Vx"])
        for shift_a, shift_b in shifts:
            a, b = idx_a + shift_a, idx_b - shift_b
            ok = (a < n) & (b >= 0)
            for name in FIELD_NAMES:
                r = np.array([pearson(fields["Vx"][i], fields[name][j])
                              for i, j in zip(a[ok], b[ok], strict=True)])
                rows.append({"field": name, "t_a_later": shift_a, "t_b_earlier": shift_b,
                             "r": float(r.mean()) if r.size else np.nan,
                             "r_std": float(r.std(ddof=1)) if r.size > 1 else np.nan,
                             "n_collisions": int(r.size)})
        return pd.DataFrame(rows)


class Autocorrelation(Observable):
    """c(t) and the single-particle c_fluct(t) (/ v0²) over steady origins, all and strobe
    (``c_t.csv``; where ``c`` is the strobe's, the all-origins one as ``c_all``); per frame,
    the disks' v_x / v0 with and without their bin's V_x. The steady landings' phase in the
    period (their force peaks; circular mean and spread), where the strobe-origin c(t)
    changes sharply."""

    files = (C_T,)

    def prepare(self, params: dict[str, Any], opts: dict[str, Any]) -> FrameStep:
        self._width, self._v0 = params["W"], params["peak_plate_speed"]
        self._n_bins, self._dx = bin_edges(params["W"], opts["bin_width"])
        lag = int(round(opts["autocorrelation_periods"] * params["steps_per_period"]
                        / params["dump_every"]))
        self._acf, self._acf_fluct = VelocityAutocorrelation(lag), VelocityAutocorrelation(lag)
        return self._frame

    def _frame(self, fr: Frame, fields: Mapping[str, np.ndarray]) -> None:
        b = np.floor(np.mod(fr.x, self._width) / self._dx).astype(int) % self._n_bins
        self._acf.add(fr.vx / self._v0)
        self._acf_fluct.add((fr.vx - fields["Vx"][b]) / self._v0)

    def conclude(self, ctx: RunContext) -> Result:
        p = ctx.params
        out: dict[str, np.ndarray] = {}
        for label, mask in (("", ctx.in_steady), ("_strobe", ctx.strobe)):
            for name, acf in (("c", self._acf), ("c_fluct", self._acf_fluct)):
                c, count = acf.result(mask)
                out[f"{name}{label}"] = c
                out[f"{name}{label}_norm"] = c / c[0] if c.size and c[0] > 0 else c * np.nan
                out[f"n_origins{label}"] = count
        lags = np.arange(self._acf.max_lag + 1) * p["dump_every"] * p["timestep"] * p["f"]
        table = pd.DataFrame({"t_over_T": lags, **out})
        origins = ctx.opts["autocorrelation_origins"]
        chosen = "" if origins == "all" else "_strobe"
        if chosen:  # the all-origins c would be overwritten
            table["c_all"], table["c_all_norm"] = table["c"], table["c_norm"]
        table["c"], table["c_norm"] = table[f"c{chosen}"], table[f"c{chosen}_norm"]
        obs = {"c_origins": origins, "c0": float(table["c"].iloc[0]),
               "c_fluct0": float(table[f"c_fluct{chosen}"].iloc[0]),
               "c_n_origins": int(table[f"n_origins{chosen}"].iloc[0]),
               **self._landing_phase(ctx)}
        return Result({C_T: table}, obs)

    @staticmethod
    def _landing_phase(ctx: RunContext) -> dict[str, float]:
        """Circular mean and spread (√(−2 ln R), periods) of the steady landings' force-peak
        phase t/T mod 1; the strobe origins lie at phase 0."""
        z = np.exp(2j * np.pi * ctx.t[[c.peak for c in ctx.chosen]] / ctx.period)
        if not z.size:
            return {"c_landing_phase_over_T": np.nan, "c_landing_phase_spread_over_T": np.nan}
        mean = np.mean(z)
        return {"c_landing_phase_over_T": float(np.angle(mean) / (2 * np.pi) % 1.0),
                "c_landing_phase_spread_over_T":
                    float(np.sqrt(-2 * np.log(min(abs(mean), 1.0))) / (2 * np.pi))}


class Waves(Observable):
    """The wave state from every steady snapshot of s, V_x, m and h
    (:func:`analysis.waves.classify`), or "undetermined" with the reason; the layer depth
    H (cm), the relaxed pile's mean surface."""

    def conclude(self, ctx: RunContext) -> Result:
        p, snaps, steady = ctx.params, ctx.snapshots, ctx.in_steady
        spp, every = p["steps_per_period"], p["dump_every"]
        obs: dict[str, Any] = {"layer_depth": float(np.mean(snaps.fields["s"][0]))}
        n_bins = snaps.fields["s"].shape[1]
        periods = int(np.sum(steady) * every // spp)
        why = ""
        if n_bins < waves.MIN_BINS:
            why = f"{n_bins} x bins < {waves.MIN_BINS}"
        elif spp % every:
            why = f"{every} steps between snapshots do not divide a period of {spp}"
        elif periods < waves.MIN_PERIODS:
            why = f"{periods} steady periods < {waves.MIN_PERIODS}"
        if why:
            return Result({}, {**obs, "wave_state": "undetermined", "wave_reason": why})
        fields = {n: snaps.fields[n][steady] for n in waves.WAVE_FIELDS}
        wc = waves.classify(fields, snaps.steps[steady] / spp, p["W"],
                            ctx.opts["wave_min_amplitude"])
        return Result({}, {**obs, **wc.as_dict(), "wave_reason": ""})


class Flights(Observable):
    """The pile's steady flights from the plate force and its centre of mass relative to
    the plate (:mod:`analysis.flight`; ``flights.csv``, times in periods, heights in cm),
    and their summary."""

    files = (FLIGHTS,)

    def conclude(self, ctx: RunContext) -> Result:
        s, period = ctx.series, ctx.period
        found = fl.steady(fl.flights(s["t"], s["p"], s["com_y"] - s["y_plate"], ctx.weight,
                                     period), ctx.start_t)
        tau = found.duration / period
        table = pd.DataFrame({"takeoff_over_T": found.takeoff / period,
                              "landing_over_T": found.landing / period, "flight_over_T": tau,
                              "apex": found.apex, "rise": found.rise})
        return Result({FLIGHTS: table}, {
            "n_flights": len(found),
            "flight_median_over_T": float(np.median(tau)) if tau.size else np.nan,
            "flight_alternation_over_T": fl.alternation(tau),
            "flight_stagger_over_T": fl.stagger(tau)})


class PileMotion(Observable):
    """The pile's motion over the steady part (:func:`analysis.flight.pile_motion`): period
    1, noisy period 1, period 2, the 2T orbit or irregular, from the phase of its main
    landings (:func:`analysis.flight.main_landings`) and their lag-1 correlation, and from
    the Poincaré section of its centre of mass relative to the plate (once a period, the
    plate at its lowest; heights in cm, scale g/ω²). Scalars ``motion_*``: the class, the
    lag-1 correlation, the Poincaré clusters (2 alternating, 1, 0 scatter) and the rest of
    :class:`analysis.flight.Motion`."""

    def conclude(self, ctx: RunContext) -> Result:
        s, period, p = ctx.series, ctx.period, ctx.params
        landings, heights = np.array([]), np.array([])
        if np.isfinite(ctx.start_t):
            landings = fl.main_landings(ctx.t, s["p"], ctx.weight, p["Gamma"], period)
            landings = landings[landings >= ctx.start_t]
            heights = fl.poincare(ctx.t, s["com_y"] - s["y_plate"], period, ctx.start_t)
        length = p["gravity"] / (2.0 * np.pi * p["f"]) ** 2
        return Result({}, fl.pile_motion(landings / period, heights, length).as_dict())


class Fields(Observable):
    """Every snapshot's binned V_x (/ v0 and cm/s), s, m and h, and the strobe's h
    profiles of the steady part (``fields.npz``); how many snapshots are steady and
    strobe."""

    files = (FIELDS,)

    def conclude(self, ctx: RunContext) -> Result:
        p, snaps = ctx.params, ctx.snapshots
        spp, f = p["steps_per_period"], snaps.fields
        strobe = f["h"][ctx.strobe]
        arrays = {"t_over_T": snaps.steps / spp,
                  "x": (np.arange(strobe.shape[1]) + 0.5) * p["W"] / strobe.shape[1],
                  "Vx": f["Vx"] / ctx.v0, "s": f["s"], "m": f["m"], "h": f["h"],
                  "Vx_cm_s": f["Vx"], "strobe_h": strobe,
                  "steady_start_over_T": ctx.steady_step / spp}
        return Result({FIELDS: arrays}, {"n_strobe": len(strobe),
                                         "n_steady_snapshots": int(np.sum(ctx.in_steady))})


def _landing_pairs(ctx: RunContext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The steady landings with both a t_b and a t_a snapshot: their positions among
    ``ctx.chosen`` and their t_b, t_a snapshot indices; none where fewer than
    ``analysis.n_collisions``."""
    ok = (ctx.idx_b >= 0) & (ctx.idx_a < len(ctx.snapshots.steps))
    keep = np.nonzero(ok)[0] if ok.sum() >= ctx.opts["n_collisions"] else np.array([], int)
    return keep, ctx.idx_b[keep], ctx.idx_a[keep]


class Reversal(Observable):
    """The reversal at impact (:mod:`analysis.reversal`): per disk across each steady
    landing (t_b → t_a), the fraction whose v_x changes sign, by height in the pile and by
    the slope at t_b (``reversal.csv``); and r(V_x) and r(∂xV_y) split into the part that
    alternates from landing to landing (the f/2 standing wave's sign change) and the rest
    (scalars ``rev_*``). Per frame, each disk's v_x (cm/s), x bin and height above its
    bin's lowest disk (cm)."""

    files = (REVERSAL,)

    def prepare(self, params: dict[str, Any], opts: dict[str, Any]) -> FrameStep:
        self._width = params["W"]
        self._n_bins, self._dx = bin_edges(params["W"], opts["bin_width"])
        self._diameter = 2.0 * params["particles"]["radius_mean"]
        self._frames: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        return self._frame

    def _frame(self, fr: Frame, fields: Mapping[str, np.ndarray]) -> None:
        b, height = rv.column_heights(fr.x, fr.y, self._width, self._n_bins)
        self._frames.append((fr.vx.astype(np.float32), b.astype(np.int32),
                             height.astype(np.float32)))  # float32: 2401 frames in memory

    def _crossing(self, ctx: RunContext, b: int, a: int) -> rv.Crossing:
        f = ctx.snapshots.fields
        (vb, bins_b, height), (va, bins_a, _) = self._frames[b], self._frames[a]
        return rv.Crossing(vb, va, vb - f["Vx"][b][bins_b], va - f["Vx"][a][bins_a], height,
                           periodic_derivative(f["s"][b], self._dx)[bins_b],
                           f["dh"][b][bins_b])

    def conclude(self, ctx: RunContext) -> Result:
        _, idx_b, idx_a = _landing_pairs(ctx)
        spatial = self._n_bins >= MIN_BINS
        crossings = [self._crossing(ctx, b, a) for b, a in zip(idx_b, idx_a, strict=True)]
        table = pd.DataFrame(rv.disk_rows(crossings, self._diameter, spatial),
                             columns=REVERSAL_COLUMNS)
        every = table[table["kind"] == "all"]
        obs: dict[str, Any] = {"rev_n_landings": len(crossings)}
        for name in ("fraction", "fraction_fluct", "downhill", "r_disk"):
            for suffix in ("", "_err"):
                obs[f"rev_{name}{suffix}"] = (float(every[name + suffix].iloc[0])
                                              if len(every) else np.nan)
        pattern = (rv.pattern_table(ctx.snapshots.fields, idx_b, idx_a,
                                    ctx.params["steps_per_period"] / ctx.params["dump_every"],
                                    self._dx)
                   if spatial else np.full((0, len(rv.PATTERN)), np.nan))
        obs.update({f"rev_{k}": v for k, v in rv.pattern_scalars(pattern).items()})
        return Result({REVERSAL: table}, obs)


#: Columns of ``reversal.csv`` (:func:`analysis.reversal.disk_rows`).
REVERSAL_COLUMNS = ("kind", "group", "lo", "hi", "centre", "n", "n_landings", "fraction",
                    "fraction_err", "fraction_fluct", "fraction_fluct_err", "downhill",
                    "downhill_err", "r_disk", "r_disk_err")


class Impact(Observable):
    """Peak U against what could set it (:mod:`analysis.impact`), per steady landing
    (``impact.csv``; velocities / v0, impulses / (M v0), times / T, slopes
    dimensionless): the collision velocity, the plate's impulse over the kick and the
    contact, the surface's rms slope, the rms of the V_y and V_x patterns at t_b and U
    before; scalars ``impact_*``: r of peak U with each and the standardised fit, with
    block bootstrap errors."""

    files = (IMPACT,)

    def prepare(self, params: dict[str, Any], opts: dict[str, Any]) -> None:
        self._n_bins, self._dx = bin_edges(params["W"], opts["bin_width"])

    def _table(self, ctx: RunContext, keep: np.ndarray, idx_b: np.ndarray) -> pd.DataFrame:
        t, p, period, v0 = ctx.t, ctx.series["p"], ctx.period, ctx.v0
        chosen = [ctx.chosen[k] for k in keep]
        stops = [ctx.next_start[k] for k in keep]
        rows = pd.DataFrame([im.landing_row(t, p, ctx.u, c.start, c.peak, c.u_peak, stop,
                                            ev.FLIGHT_FRACTION * ctx.weight)
                             for c, stop in zip(chosen, stops, strict=True)],
                            columns=["peak_U", "U_before", "impulse_kick", "impulse_contact",
                                     "contact"])
        table = pd.DataFrame({
            "t_over_T": t[[c.peak for c in chosen]] / period,
            "peak_U": rows["peak_U"], "U_before": rows["U_before"],
            "collision_velocity": ctx.collision_velocity(keep),
            "impulse_kick": rows["impulse_kick"] / (ctx.snapshots.mass * v0),
            "impulse_contact": rows["impulse_contact"] / (ctx.snapshots.mass * v0),
            "contact_over_T": rows["contact"] / period, **self._before(ctx, idx_b)})
        table["v_slope"] = table["collision_velocity"] * table["slope_s_rms"]
        return table

    def _before(self, ctx: RunContext, idx_b: np.ndarray) -> dict[str, list[float]]:
        """At each landing's t_b: the rms slopes of s and h and the rms of the V_y and V_x
        patterns (/ v0); NaN with fewer than :data:`MIN_BINS` bins."""
        f, v0, n = ctx.snapshots.fields, ctx.v0, len(idx_b)
        if self._n_bins < MIN_BINS:
            return dict.fromkeys(("slope_s_rms", "slope_h_rms", "Vy_spread", "Vx_rms_before"),
                                 [np.nan] * n)
        return {"slope_s_rms": [im.rms_slope(f["s"][b], self._dx) for b in idx_b],
                "slope_h_rms": [im.rms_slope(f["h"][b], self._dx) for b in idx_b],
                "Vy_spread": [im.rms_pattern(f["Vy"][b]) / v0 for b in idx_b],
                "Vx_rms_before": [im.rms_pattern(f["Vx"][b]) / v0 for b in idx_b]}

    def conclude(self, ctx: RunContext) -> Result:
        keep, idx_b, _ = _landing_pairs(ctx)
        table = self._table(ctx, keep, idx_b)
        x = table[list(im.PREDICTORS)].to_numpy(float)
        scalars = (im.impact_scalars(table["peak_U"].to_numpy(float), x, im.PREDICTORS)
                   if len(table) else {})
        obs: dict[str, Any] = {"impact_n_landings": len(table)}
        for name in ("peak_U", *im.PREDICTORS):
            obs[f"impact_{name}_mean"] = float(table[name].mean()) if len(table) else np.nan
        for name in im.PREDICTORS:
            for suffix in ("", "_err"):
                obs[f"impact_r_{name}{suffix}"] = scalars.get(f"r_{name}{suffix}", np.nan)
        for name in (*(f"beta_{n}" for n in im.FIT), "r2"):
            for suffix in ("", "_err"):
                obs[f"impact_{name}{suffix}"] = scalars.get(f"{name}{suffix}", np.nan)
        return Result({IMPACT: table}, obs)


class ContactRate(Observable):
    """Why U decays between impacts, dU/dt = z·j (:mod:`analysis.contact_rate`), where the
    run recorded its per-disk contact forces (``vibrate.contact_forces``; otherwise it
    adds nothing). Over two windows of the steady part, the flights (p ≤ 5 % of M g) and
    the decays (each steady landing's U peak to the next landing's start, the segments
    U_a averages): scalars ``contact_<window>_*``, the contacts per disk ``z`` (and the
    plate's, ``z_plate``), the mean horizontal acceleration per contact along the disk's
    motion ``j_over_g``, the share of U one contact removes ``k_per_T`` = −j/U and the
    relative decay rate ``rate_per_T`` = −<z·j>/<U> = z k, and the closure against the
    series' dU/dt (``closure``: rms difference over rms dU/dt; ``bias``: mean difference
    over it); errors (``_err``) are a delete-one-block jackknife over 5 blocks of
    consecutive periods."""

    def prepare(self, params: dict[str, Any], opts: dict[str, Any]) -> FrameStep | None:
        self._rows: list[tuple[float, ...]] = []
        if not params.get("vibrate", {}).get("contact_forces"):
            return None

        def step(frame: Frame, _fields: Mapping[str, np.ndarray]) -> None:
            c = frame.contacts
            if c is None:
                raise ValueError(f"snapshot {frame.step}: a run with vibrate.contact_forces "
                                 "whose dump has no contact columns")
            self._rows.append((frame.step, *cr.frame_rate(
                frame.mass, frame.vx, c["fx"], c["c_contacts"], c["v_plate_contact"])))
        return step

    def conclude(self, ctx: RunContext) -> Result:
        if not self._rows:
            return Result()
        step, z, z_plate, _j, zj = np.array(self._rows, dtype=float).T
        t = step * ctx.params["timestep"]
        keep = t >= ctx.start_t - 1e-12
        t, z, z_plate, zj = t[keep], z[keep], z_plate[keep], zj[keep]
        measured = cr.measured_rate(ctx.t, ctx.series["U"], t)
        u = np.interp(t, ctx.t, ctx.series["U"])
        period = np.floor(t / ctx.period + 1e-9).astype(int)
        decaying = np.zeros(t.size, dtype=bool)
        for c, stop in zip(ctx.chosen, ctx.next_start, strict=True):
            decaying |= (t >= ctx.t[c.u_peak]) & (t <= ctx.t[stop])
        windows = {"flight": cr.flight_mask(ctx.t, ctx.series["p"], t, ctx.weight),
                   "decay": decaying}
        g, obs = ctx.params["gravity"], {}
        for name, sel in windows.items():
            w = cr.closure(zj, measured, z, z_plate, sel, period)
            u_mean = float(np.mean(u[sel])) if sel.any() else np.nan
            rate, k = cr.decay_factors(w, u_mean, ctx.period)
            obs.update({f"contact_{name}_frames": w.n_frames, f"contact_{name}_z": w.z,
                        f"contact_{name}_z_err": w.z_err,
                        f"contact_{name}_z_plate": w.z_plate,
                        f"contact_{name}_j_over_g": w.j / g,
                        f"contact_{name}_j_err_over_g": w.j_err / g,
                        f"contact_{name}_k_per_T": k, f"contact_{name}_rate_per_T": rate,
                        f"contact_{name}_closure": w.rel_err,
                        f"contact_{name}_closure_err": w.rel_err_err,
                        f"contact_{name}_bias": w.bias})
        return Result({}, obs)


#: The per-run observables, in the order their scalars enter observables.json.
OBSERVABLES: tuple[type[Observable], ...] = (
    RunSummary, Collisions, Decay, Correlations, Autocorrelation, Waves, Flights, PileMotion,
    Fields, Reversal, Impact, ContactRate)
