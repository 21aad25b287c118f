"""Per-run and sweep-level analysis entry points called by the Snakefile.

:func:`analyse_run` builds the run's context once (:func:`analysis.context.build_context`:
the series, the one streaming pass over the dump, the landings, the steady window and the
t_b / t_a snapshots), concludes every observable of :data:`analysis.observables.OBSERVABLES`
in order, writes each table it returns with its file's writer (:data:`WRITERS`) and their
scalars into observables.json, last. :data:`RUN_OUTPUTS` is derived from the observables'
files. The sweep level (:func:`aggregate`, :func:`ensemble`) is :mod:`analysis.sweep`'s.

Adding an observable: a subclass of :class:`analysis.observables.Observable` (its files,
an optional per-frame step, its conclusion) and its class in
:data:`analysis.observables.OBSERVABLES`; its files then join :data:`RUN_OUTPUTS`, hence
the Snakefile's outputs.

Choices (documented once, here):

- Landings come from p(t) (:func:`analysis.events.collisions`): force peaks above
  (1 + Γ) M g that follow a flight (p ≤ ε M g, :data:`analysis.events.FLIGHT_FRACTION`);
  the start is the last flight sample before the peak.
- The steady part: ``analysis.transient`` periods from the config, or ("auto") the latest
  MSER truncation point (:mod:`analysis.steady`) of four indicators: the mean U per period
  (``U_mean``), U at each landing's start (``U_before``), each force peak's phase in the
  period (``phase``) and the per-period mean of the rms of the V_x(x) pattern (``wave``).
  Every observable below uses the collisions starting and the snapshots taken after it;
  a run with no steady part (too short, never settling) gets NaN and ``steady_reason``.
- t_b, "just before" a collision: the last snapshot at or before its start. t_a, "just
  after": the first snapshot at or after the peak of U(t) that follows it (the source's
  choice, and the r of the tables). The r table is also computed with t_a one and two
  snapshots later and t_b one and two earlier (``r_table.csv``; ``r_<field>_a1`` … ``_b2``
  in observables.json), and r against t_a delayed by 0 … 0.3 T (``r_delay.csv``; the
  slower V_x response: ``r_<field>_delay_quarter`` at 0.25 T).
- U_a(t): each segment runs from a U peak to the next landing's start (lengths vary; the
  table says how many segments reach each lag). τ is the source's half-life of U_a over the
  lags that at least half of the segments reach; where U_a stays above 1/2 there, τ is
  censored (NaN, ``tau_censored``, ``tau_lower_bound_over_T`` that span). τ is flagged
  ``tau_ill_conditioned`` where U_a crosses 1/2 too flatly to place the crossing within
  5 % (U_a's floor sits near 1/2), with a jackknife error over 5 blocks of landings.
  ``tau_floor`` is the half-life of (U_a − floor)/(1 − floor), floor = U just before the
  next impact, per segment then averaged; ``tau_decay_over_T`` is the well-conditioned
  decay time, ln 2 over the rate fitted to that above-floor decay (docs/model.md).
- The collision velocity is the landing layer's (the disks within two mean diameters of
  the lowest disk of their x bin) mean v_y at the snapshot before the start, carried to
  the start by free fall, relative to the plate.
- c(t) = <v_x,i(t0) v_x,i(t0 + t)> over disks and steady origins t0, in two forms: ``c``
  (the source's particle average) and ``c_fluct`` (single-particle memory: each disk's v_x
  less the mean V_x of its bin). Origins: every steady snapshot (``autocorrelation_origins:
  all``) or the strobe snapshots only (``strobe``); c_t.csv holds both.
- Waves (:func:`analysis.waves.classify`): the spectra of the surface s (``analysis.
  surface_quantile``), V_x, m and h over every steady snapshot, folded onto one cycle per
  period; the state, the field that decided it, the surface pattern's amplitude (cm) with
  its spread over 4-period blocks, and n, λ = W/n with the box's range. Fewer than
  :data:`analysis.waves.MIN_PERIODS` steady periods or :data:`analysis.waves.MIN_BINS` bins:
  "undetermined" with ``wave_reason``. ``layer_depth`` H is the mean surface of the first
  snapshot (the relaxed pile, t = 0).
- Flights (:mod:`analysis.flight`): airborne while p < 5 % of M g, from the zero crossing
  of p at take-off to that at landing; the centre of mass relative to the plate gives the
  apex. Steady flights only (take-off after the transient); ``flights.csv``.
- The strobe samples the steady snapshot nearest each whole period (plate lowest); its h
  profiles are kept in fields.npz.
- The decay's decomposition dU/dt = z·j (:mod:`analysis.contact_rate`), only where the
  run recorded its contact forces (``vibrate.contact_forces``): over the steady flights
  and the steady decays (U peak to the next landing's start), from every snapshot of
  those windows; scalars ``contact_*``, none for other runs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.context import FrameStep, build_context
from analysis.observables import OBSERVABLES, Observable, Result, Table, declared_files
from granwave.formats import OBSERVABLES as OBSERVABLES_JSON
from granwave.formats import write_json

__all__ = ["RUN_OUTPUTS", "WRITERS", "analyse_run", "run_outputs"]


def _write_csv(path: Path, table: pd.DataFrame) -> None:
    table.to_csv(path, index=False)


def _write_npz(path: Path, arrays: dict[str, Any]) -> None:
    np.savez_compressed(path, **arrays)


#: File suffix → writer of a table of that kind (:data:`analysis.observables.Table`).
WRITERS: dict[str, Callable[[Path, Table], None]] = {
    ".csv": _write_csv, ".npz": _write_npz, ".json": write_json}


def run_outputs(observables: Sequence[type[Observable]] = OBSERVABLES) -> tuple[str, ...]:
    """The files :func:`analyse_run` writes with ``observables``: observables.json and
    each observable's declared files, in registry order."""
    files = declared_files(observables)
    if OBSERVABLES_JSON in files:
        raise ValueError(f"{OBSERVABLES_JSON} is analyse_run's own file, not an observable's")
    unknown = sorted({Path(n).suffix for n in files} - set(WRITERS))
    if unknown:
        raise ValueError(f"no writer for the file suffixes {unknown}")
    return (OBSERVABLES_JSON, *files)


#: Files :func:`analyse_run` writes into a run directory (read by the Snakefile).
RUN_OUTPUTS = run_outputs(OBSERVABLES)


def _merge(observables: Sequence[Observable], results: Sequence[Result],
           ) -> tuple[dict[str, Table], dict[str, Any]]:
    """All tables (file name → table) and scalars of ``results``; a table for a file its
    observable does not declare, a declared file without one, or a scalar two observables
    return, raises ValueError."""
    tables: dict[str, Table] = {}
    scalars: dict[str, Any] = {}
    for obs, res in zip(observables, results, strict=True):
        name = type(obs).__name__
        if set(res.tables) != set(obs.files):
            raise ValueError(f"{name} returned tables for {sorted(res.tables)}, "
                             f"declares {sorted(obs.files)}")
        twice = sorted(set(res.scalars) & set(scalars))
        if twice:
            raise ValueError(f"{name} returns scalars another observable returned: {twice}")
        tables.update(res.tables)
        scalars.update(res.scalars)
    return tables, scalars


def analyse_run(run_dir: Path, opts: dict[str, Any], until_periods: float | None = None,
                out_dir: Path | None = None,
                observables: Sequence[type[Observable]] = OBSERVABLES) -> dict[str, Any]:
    """Every per-run observable of docs/model.md, over the run's steady part, written into
    ``out_dir``.

    Parameters
    ----------
    run_dir : pathlib.Path
        The run's folder.
    opts : dict
        The ``analysis`` section of the config.
    until_periods : float, optional
        Analyse only the first that many periods (the run cut short).
    out_dir : pathlib.Path, optional
        Where the files go (default ``run_dir``): :func:`run_outputs` of ``observables``
        (:data:`RUN_OUTPUTS` by default).
    observables : sequence of Observable subclasses, optional
        What to measure, in order (default :data:`analysis.observables.OBSERVABLES`).

    Returns
    -------
    dict
        The scalar observables (also observables.json, written last). Velocities are
        divided by the peak plate speed v0 = 2πAf, times by the period T where the name
        says ``_over_T``.

    Raises
    ------
    granwave.formats.RunFileError
        A run file that is damaged, incomplete or holds impossible values.
    """
    run_outputs(observables)  # a registry that cannot be written fails before the pass
    out_dir = Path(out_dir) if out_dir is not None else Path(run_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    active = [make() for make in observables]

    def frame_steps(params: dict[str, Any]) -> list[FrameStep]:
        steps = (obs.prepare(params, opts) for obs in active)
        return [step for step in steps if step is not None]

    ctx = build_context(run_dir, opts, until_periods, frame_steps)
    tables, scalars = _merge(active, [obs.conclude(ctx) for obs in active])
    for name, table in tables.items():
        WRITERS[Path(name).suffix](out_dir / name, table)
    write_json(out_dir / OBSERVABLES_JSON, scalars)
    return scalars
