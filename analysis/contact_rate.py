"""Why U decays between impacts: the contact rate times the momentum change per contact
(issue 20, item 1). Pure numpy; CGS units throughout.

U(t) = (1/N) Σ_i |v_x,i| and no body force is horizontal, so exactly

    dU/dt = (1/N) Σ_i sign(v_x,i) f_x,i / m_i            (cm/s²)

with f_x,i (dyn) the sum over disk i's contacts, the plate's friction included. Writing
n_i for disk i's contacts (disk–disk overlaps plus its plate contact, 0 or 1),

    dU/dt = z · j,   z = (1/N) Σ_i n_i,   j = Σ_i sign(v_x,i) f_x,i/m_i / Σ_i n_i,

z (contacts per disk, dimensionless; the contact rate per disk) and j (cm/s²: the mean
horizontal acceleration along its own motion that one contact gives a disk, an impulse
per unit mass per unit time; negative when contacts brake). The snapshots of a run with
``vibrate.contact_forces: true`` carry fx, c_contacts and v_plate_contact
(granwave.formats.CONTACT_COLUMNS); :func:`frame_rates` reduces one snapshot,
:func:`phase_means` bins the frames by the phase of the period, and :func:`closure`
compares z·j with dU/dt measured from the in-engine series U(t) (its own cadence,
:func:`measured_rate`) over the flight: the frames where the plate force p is below
``FLIGHT_FRACTION`` M g (analysis/events.py).

Two averages over many frames are kept apart: the mean z over the frames, and the
*contact-weighted* mean j = Σ_frames z·j / Σ_frames z, so that mean(z) · j equals the
mean of z·j exactly (the plain mean of the frames' j would not; a frame without
contacts has no j and contributes nothing to either).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.events import FLIGHT_FRACTION, collisions
from granwave.formats import CONTACT_COLUMNS, DUMP_COLUMNS, DumpError, iter_tables

#: Blocks of consecutive steady periods for the block errors.
N_BLOCKS = 5


@dataclass(frozen=True)
class FrameRates:
    """Per frame: ``step``; ``z`` (contacts per disk), ``z_plate`` (plate contacts per
    disk), ``j`` (cm/s², NaN where a frame has no contacts), ``zj`` = z·j = dU/dt from the
    forces (cm/s²)."""

    step: np.ndarray
    z: np.ndarray
    z_plate: np.ndarray
    j: np.ndarray
    zj: np.ndarray


def frame_rate(mass: np.ndarray, vx: np.ndarray, fx: np.ndarray, n_pair: np.ndarray,
               n_plate: np.ndarray) -> tuple[float, float, float, float]:
    """One snapshot's (z, z_plate, j, z·j).

    Parameters
    ----------
    mass : g; vx : cm/s; fx : dyn (the disk's whole horizontal force); n_pair : the disk's
        disk–disk contacts; n_plate : 1 where it touches the plate, else 0.

    z = Σ n / N, z_plate = Σ n_plate / N, z·j = (1/N) Σ sign(v_x) f_x/m (cm/s²: dU/dt at
    the snapshot), j = z·j / z (cm/s²; NaN where no disk touches anything).
    """
    n = np.asarray(n_pair, dtype=float) + np.asarray(n_plate, dtype=float)
    accel = np.sign(vx) * np.asarray(fx, dtype=float) / np.asarray(mass, dtype=float)
    count = len(n)
    z = float(n.sum()) / count
    zj = float(accel.sum()) / count
    j = zj / z if z > 0 else float("nan")
    return z, float(np.sum(n_plate)) / count, j, zj


def _contact_tables(path: str | Path) -> Iterator[tuple[int, np.ndarray, dict[str, int]]]:
    for step, _box, names, table in iter_tables(path, complete=False):
        if names != DUMP_COLUMNS + CONTACT_COLUMNS:
            raise DumpError(path, f"dump columns {' '.join(names)}: no per-disk contact "
                                  f"columns ({' '.join(CONTACT_COLUMNS)}); run with "
                                  f"vibrate.contact_forces: true")
        yield step, table, {name: i for i, name in enumerate(names)}


def read_frame_rates(path: str | Path) -> FrameRates:
    """:func:`frame_rate` of every frame of a contact-force dump (``dump.lammpstrj.gz``
    of a run with ``vibrate.contact_forces: true``), streamed frame by frame."""
    rows = []
    for step, table, col in _contact_tables(path):
        rows.append((step, *frame_rate(table[:, col["mass"]], table[:, col["vx"]],
                                       table[:, col["fx"]], table[:, col["c_contacts"]],
                                       table[:, col["v_plate_contact"]])))
    arr = np.array(rows, dtype=float).reshape(-1, 5)
    return FrameRates(arr[:, 0].astype(int), arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4])


def measured_rate(t_series: np.ndarray, u_series: np.ndarray, t_frames: np.ndarray
                  ) -> np.ndarray:
    """dU/dt (cm/s²) at the frames' times, from the series U(t) (cm/s) at its own cadence:
    second-order central differences (``np.gradient``), read at each frame's time by
    linear interpolation (exact at a frame that falls on a series row, as the deck's
    do: dump_every is a multiple of series_every)."""
    return np.interp(t_frames, t_series, np.gradient(u_series, t_series))


def flight_mask(t_series: np.ndarray, p_series: np.ndarray, t_frames: np.ndarray,
                weight: float, flight_fraction: float = FLIGHT_FRACTION) -> np.ndarray:
    """The frames in flight: the series' plate force p (dyn) at the series row nearest each
    frame's time is at most ``flight_fraction`` · M g (``weight``, dyn)."""
    k = np.clip(np.searchsorted(t_series, t_frames), 0, len(t_series) - 1)
    prev = np.clip(k - 1, 0, len(t_series) - 1)
    k = np.where(np.abs(t_series[prev] - t_frames) < np.abs(t_series[k] - t_frames), prev, k)
    return p_series[k] <= flight_fraction * weight


def phase_means(t_frames: np.ndarray, values: dict[str, np.ndarray], f: float,
                n_bins: int, weights: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Means over periods per phase bin: ``phase`` (bin centres, in periods) and, for each
    name, its mean per bin and ``<name>_sem`` (standard error over the frames in the bin,
    NaN with fewer than 2). ``values`` should hold steady frames only. A name listed with
    ``weights`` (e.g. j weighted by z) is the weighted mean Σ w x / Σ w.

    Parameters
    ----------
    t_frames : s; f : Hz; n_bins : bins of the period (the dumps per period puts one frame
        of every period in each bin).
    """
    phase = np.mod(np.asarray(t_frames) * f, 1.0)
    # a frame at phase k/n_bins lands in bin k, whatever its rounding
    idx = np.mod(np.floor(phase * n_bins + 1e-6).astype(int), n_bins)
    out: dict[str, np.ndarray] = {"phase": (np.arange(n_bins) + 0.5) / n_bins,
                                  "count": np.bincount(idx, minlength=n_bins).astype(float)}
    for name, x in values.items():
        x = np.asarray(x, dtype=float)
        w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=float)
        ok = np.isfinite(x) & np.isfinite(w)
        mean = np.full(n_bins, np.nan)
        sem = np.full(n_bins, np.nan)
        for b in range(n_bins):
            sel = ok & (idx == b)
            if sel.any() and w[sel].sum() > 0:
                mean[b] = np.sum(w[sel] * x[sel]) / np.sum(w[sel])
            if sel.sum() >= 2:
                sem[b] = np.std(x[sel], ddof=1) / np.sqrt(sel.sum())
        out[name] = mean
        out[name + "_sem"] = sem
    return out


def _blocks(period_index: np.ndarray, n_blocks: int) -> list[np.ndarray]:
    periods = np.unique(period_index)
    return [np.isin(period_index, chunk) for chunk in np.array_split(periods, n_blocks)
            if chunk.size]


def jackknife(stat, period_index: np.ndarray, n_blocks: int = N_BLOCKS) -> float:
    """Delete-one-block jackknife error of ``stat(mask)`` over ``n_blocks`` blocks of
    consecutive periods (``period_index`` per frame); NaN with fewer than 2 blocks."""
    blocks = _blocks(period_index, n_blocks)
    if len(blocks) < 2:
        return float("nan")
    reps = np.array([stat(~b) for b in blocks], dtype=float)
    n = len(reps)
    return float(np.sqrt((n - 1) / n * np.sum((reps - reps.mean()) ** 2)))


@dataclass(frozen=True)
class Closure:
    """The closure over the flight frames of the steady periods.

    ``n_frames``; ``rms_measured`` (cm/s², rms of the series' dU/dt); ``rms_diff`` (rms
    of z·j − measured); ``rel_err`` = rms_diff / rms_measured and its block-jackknife
    error ``rel_err_err``; ``bias`` = mean(z·j − measured)/rms_measured; ``r`` the Pearson
    r of the two; flight means ``z``, ``z_plate``, ``j`` (contact-weighted, cm/s²),
    ``zj`` and ``measured`` (cm/s²) with their block errors ``*_err``.
    """

    n_frames: int
    rms_measured: float
    rms_diff: float
    rel_err: float
    rel_err_err: float
    bias: float
    r: float
    z: float
    z_err: float
    z_plate: float
    j: float
    j_err: float
    zj: float
    zj_err: float
    measured: float
    measured_err: float


def closure(zj: np.ndarray, measured: np.ndarray, z: np.ndarray, z_plate: np.ndarray,
            in_flight: np.ndarray, period_index: np.ndarray, n_blocks: int = N_BLOCKS
            ) -> Closure:
    """z·j against the measured dU/dt (both cm/s²) over the frames ``in_flight`` (bool per
    frame, steady frames only), with errors from :func:`jackknife` over blocks of
    consecutive periods (``period_index`` per frame)."""
    sel = np.asarray(in_flight, dtype=bool) & np.isfinite(zj) & np.isfinite(measured)
    zj, measured, z, z_plate = (np.asarray(a, dtype=float)[sel]
                                for a in (zj, measured, z, z_plate))
    per = np.asarray(period_index)[sel]
    nan = float("nan")
    if zj.size < 2:
        return Closure(int(zj.size), *([nan] * 15))

    def rel(m: np.ndarray) -> float:
        return float(np.sqrt(np.mean((zj[m] - measured[m]) ** 2) / np.mean(measured[m] ** 2)))

    def mean_of(x: np.ndarray):
        return lambda m: float(np.mean(x[m]))

    def j_of(m: np.ndarray) -> float:
        return float(np.sum(zj[m]) / np.sum(z[m])) if np.sum(z[m]) > 0 else nan

    everything = np.ones(zj.size, dtype=bool)
    rms_m = float(np.sqrt(np.mean(measured ** 2)))
    return Closure(
        n_frames=int(zj.size), rms_measured=rms_m,
        rms_diff=float(np.sqrt(np.mean((zj - measured) ** 2))),
        rel_err=rel(everything), rel_err_err=jackknife(rel, per, n_blocks),
        bias=float(np.mean(zj - measured)) / rms_m if rms_m > 0 else nan,
        r=float(np.corrcoef(zj, measured)[0, 1]) if np.std(zj) > 0 and np.std(measured) > 0
        else nan,
        z=float(np.mean(z)), z_err=jackknife(mean_of(z), per, n_blocks),
        z_plate=float(np.mean(z_plate)),
        j=j_of(everything), j_err=jackknife(j_of, per, n_blocks),
        zj=float(np.mean(zj)), zj_err=jackknife(mean_of(zj), per, n_blocks),
        measured=float(np.mean(measured)), measured_err=jackknife(mean_of(measured), per,
                                                                  n_blocks))


def decay_factors(window: Closure, u_mean: float, period_s: float) -> tuple[float, float]:
    """The relative decay rate −<z·j>/<U> and the share of U one contact removes,
    k = −j/<U>, both per period (so that rate = z k), over a window's frames: its
    :class:`Closure` and the mean U (cm/s) over the same frames; ``period_s`` in s."""
    return -window.zj / u_mean * period_s, -window.j / u_mean * period_s


@dataclass(frozen=True)
class RunContactRate:
    """:func:`run_contact_rate`'s result: the steady frames' ``t`` (s), ``phase`` (in
    periods), ``period`` (index), ``in_flight``, their :class:`FrameRates` (``rates``) and
    ``measured`` dU/dt (cm/s²), ``u`` (the series' U at the frames, cm/s);
    ``phase_table`` (:func:`phase_means` of z, z_plate, zj, measured and the z-weighted
    j); ``flight`` (:class:`Closure`); ``v0`` (cm/s) and
    ``period_s`` (s) to normalise (a rate × T / v0 is in v0 per period)."""

    t: np.ndarray
    phase: np.ndarray
    period: np.ndarray
    in_flight: np.ndarray
    rates: FrameRates
    measured: np.ndarray
    u: np.ndarray
    phase_table: dict[str, np.ndarray]
    flight: Closure
    in_decay: np.ndarray
    decay: Closure
    v0: float
    period_s: float


def run_contact_rate(run: str | Path, transient_periods: float, n_bins: int | None = None,
                     n_blocks: int = N_BLOCKS) -> RunContactRate:
    """The decomposition and closure of one finished run folder (``params.json``,
    ``series.txt``, ``dump.lammpstrj.gz`` with the contact columns) over its periods from
    ``transient_periods`` on; ``n_bins`` phase bins (default: the dumps per period)."""
    from analysis.readers import read_series
    from granwave.formats import DUMP, PARAMS, SERIES, read_json

    run = Path(run)
    params = read_json(run / PARAMS)
    series = read_series(run / SERIES)
    rates = read_frame_rates(run / DUMP)
    first = next(iter_tables(run / DUMP))
    mass = first[3][:, DUMP_COLUMNS.index("mass")].sum()
    f, dt = params["f"], params["timestep"]
    n_bins = n_bins or params["vibrate"]["dumps_per_period"]
    t = rates.step * dt
    keep = t * f >= transient_periods - 1e-9
    measured = measured_rate(series["t"], series["U"], t)
    flying = flight_mask(series["t"], series["p"], t, mass * params["gravity"])
    sub = FrameRates(*(getattr(rates, k)[keep] for k in ("step", "z", "z_plate", "j", "zj")))
    tk, period = t[keep], np.floor(t[keep] * f + 1e-9).astype(int)
    table = phase_means(tk, {"z": sub.z, "z_plate": sub.z_plate, "zj": sub.zj,
                             "measured": measured[keep]}, f, n_bins)
    table.update({k: v for k, v in phase_means(tk, {"j": sub.j}, f, n_bins,
                                               weights=sub.z).items() if k != "count"})
    weight = mass * params["gravity"]
    events = collisions(series["t"], series["p"], series["U"], weight, params["Gamma"],
                        1.0 / f)
    decaying = np.zeros(len(t), dtype=bool)
    for a, b in zip(events[:-1], events[1:], strict=True):
        decaying |= (t >= series["t"][a.u_peak]) & (t <= series["t"][b.start])
    return RunContactRate(
        t=tk, phase=np.mod(tk * f, 1.0), period=period, in_flight=flying[keep], rates=sub,
        measured=measured[keep], u=np.interp(tk, series["t"], series["U"]),
        phase_table=table,
        flight=closure(sub.zj, measured[keep], sub.z, sub.z_plate, flying[keep], period,
                       n_blocks),
        in_decay=decaying[keep],
        decay=closure(sub.zj, measured[keep], sub.z, sub.z_plate, decaying[keep], period,
                      n_blocks),
        v0=params["peak_plate_speed"], period_s=1.0 / f)


def phase_bins(phase: np.ndarray, n_bins: int) -> np.ndarray:
    """The phase bin (0 … n_bins − 1) of each frame's phase (in periods), as
    :func:`phase_means` bins them."""
    return np.mod(np.floor(np.asarray(phase) * n_bins + 1e-6).astype(int), n_bins)


def phase_closure(zj: np.ndarray, measured: np.ndarray, bins: np.ndarray,
                  in_flight: np.ndarray, period_index: np.ndarray, n_blocks: int = N_BLOCKS
                  ) -> tuple[float, float]:
    """The closure of the phase-resolved means: over the flight frames, the mean z·j and
    the mean measured dU/dt (cm/s²) of each phase bin (``bins`` per frame); returns
    (rms over the bins of their difference / rms of the measured bin means, its
    block-jackknife error over blocks of consecutive periods). Where a single frame's
    z·j (an instant) and the series' central difference (a mean over ±1 series row)
    differ by the contacts' change within a row, the means over periods show whether
    the decomposition is biased at any phase."""
    ok = np.asarray(in_flight, dtype=bool) & np.isfinite(zj) & np.isfinite(measured)

    def rel(mask: np.ndarray) -> float:
        sel = ok & mask
        used = np.unique(bins[sel])
        if used.size == 0:
            return float("nan")
        a = np.array([np.mean(zj[sel & (bins == b)]) for b in used])
        m = np.array([np.mean(measured[sel & (bins == b)]) for b in used])
        return float(np.sqrt(np.mean((a - m) ** 2) / np.mean(m ** 2)))

    everything = np.ones(len(zj), dtype=bool)
    return rel(everything), jackknife(rel, np.asarray(period_index), n_blocks)
