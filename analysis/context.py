"""A run's analysis context, built once: what every observable of :mod:`analysis.observables`
reads.

:func:`build_context` reads and checks the run's files (:mod:`analysis.integrity`), brings
the series and the dump's snapshots to the lab frame (:mod:`analysis.frames`), makes the
one streaming pass over the dump, finds the landings, the steady window and the landings it
keeps, and the t_b / t_a snapshot of each (the choices: :mod:`analysis.pipeline`'s
docstring). The pass keeps the binned fields and the pile's mass of every snapshot and feeds
each frame to the observables' per-frame steps (:data:`FrameStep`), so that nothing reads
the dump twice.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from analysis import events as ev
from analysis import integrity
from analysis import steady as st
from analysis.fields import FIELD_NAMES, bin_edges, binned_fields
from analysis.frames import frame_to_lab, series_to_lab
from analysis.readers import Frame, read_series
from granwave.formats import DUMP, PARAMS, SERIES, SUMMARY

#: A per-frame step: called once per analysed snapshot, in order, with the lab-frame frame
#: and its binned fields (:func:`analysis.fields.binned_fields`: name → (n_bins,) array,
#: cm, g, cm/s; not to be modified).
FrameStep = Callable[[Frame, Mapping[str, np.ndarray]], None]


def is_strobe(step: int, steps_per_period: int, dump_every: int) -> bool:
    """Whether the snapshot at ``step`` is the one nearest a whole period (the strobe).

    Exactly one snapshot per period qualifies even when ``dump_every`` does not divide the
    period; its phase is then off by at most half a snapshot interval.
    """
    phase = step % steps_per_period
    half = dump_every / 2.0
    return phase < half or steps_per_period - phase <= half


@dataclass(frozen=True)
class Snapshots:
    """What the streaming pass keeps of the analysed snapshots.

    Attributes
    ----------
    steps : numpy.ndarray
        (n_frames,) int: the snapshots' timesteps.
    fields : dict of str to numpy.ndarray
        Field name (:data:`analysis.fields.FIELD_NAMES` and the surface ``s``) → (n_frames,
        n_bins) binned field (cm, g, cm/s as :func:`analysis.fields.binned_fields`).
    mass : float
        The pile's mass M (g), from the first snapshot.
    bottom_vy : numpy.ndarray
        (n_frames,) mass-weighted mean v_y (cm/s) of the layer that lands first
        (:func:`analysis.events.bottom_layer_vy`, two mean diameters deep).
    """

    steps: np.ndarray
    fields: dict[str, np.ndarray]
    mass: float
    bottom_vy: np.ndarray


def _stream(run_dir: Path, params: dict[str, Any], opts: dict[str, Any], last_step: float,
            expected: integrity.Expected, frame_steps: Sequence[FrameStep]) -> Snapshots:
    """The binned fields of every snapshot up to ``last_step`` (timesteps), each frame also
    fed to ``frame_steps``, in order.

    Every frame of the dump is checked against ``expected`` as it is read, those after
    ``last_step`` too (:func:`analysis.integrity.checked_frames`): the file is whole or
    refused, whatever part of it is analysed.
    """
    n_bins = bin_edges(params["W"], opts["bin_width"])[0]
    depth = 4.0 * params["particles"]["radius_mean"]  # the landing layer: two mean diameters
    steps, rows, bottom_vy, mass = [], [], [], float("nan")
    checked = integrity.checked_frames(run_dir / DUMP, expected)
    frames = (frame_to_lab(fr, params) for fr in checked)
    for fr in itertools.takewhile(lambda f: f.step <= last_step, frames):  # one in memory
        fields = binned_fields(fr.x, fr.y, fr.vx, fr.vy, fr.mass, params["W"],
                               opts["bin_width"], radius=fr.radius,
                               surface_quantile=opts["surface_quantile"])
        if not steps:
            mass = float(fr.mass.sum())
        steps.append(fr.step)
        rows.append(fields)
        bottom_vy.append(ev.bottom_layer_vy(fr.x, fr.y, fr.vy, fr.mass, params["W"],
                                            opts["bin_width"], depth))
        for step in frame_steps:
            step(fr, fields)
    for _ in checked:  # the frames past last_step: checked, not analysed
        pass
    stacked = {name: np.array([r[name] for r in rows]).reshape(len(rows), n_bins)
               for name in (*FIELD_NAMES, "s")}
    return Snapshots(np.array(steps, int), stacked, mass, np.array(bottom_vy, float))


@dataclass(frozen=True)
class RunContext:
    """Everything the observables read of one run, over its analysed part.

    Attributes
    ----------
    run_dir : pathlib.Path
        The run's folder.
    params : dict
        The run's resolved parameters (``params.json``).
    opts : dict
        The ``analysis`` section of the config.
    series : dict of str to numpy.ndarray
        The time series (:data:`granwave.formats.SERIES_COLUMNS`) in the lab frame, cut at
        ``until_periods``; t in s, lengths in cm, speeds in cm/s, p in dyn.
    u : numpy.ndarray
        U / v0 at each series row (v0 the peak plate speed).
    snapshots : Snapshots
        The analysed snapshots' binned fields.
    weight : float
        The pile's weight M g (dyn).
    found : list of analysis.events.Collision
        Every landing of the analysed part (indices into ``series``).
    steady : analysis.steady.Steady
        The steady window and how it was chosen.
    chosen : list of analysis.events.Collision
        The steady landings: starting in the steady window, with a next landing.
    next_start : list of int
        Series index of the start of the landing after each chosen one.
    idx_b, idx_a : numpy.ndarray
        Per chosen landing, the snapshot index of t_b (the last at or before its start; −1
        if none) and of t_a (the first at or after its U peak; ``len(steps)`` if none).
    """

    run_dir: Path
    params: dict[str, Any]
    opts: dict[str, Any]
    series: dict[str, np.ndarray]
    u: np.ndarray
    snapshots: Snapshots
    weight: float
    found: list[ev.Collision]
    steady: st.Steady
    chosen: list[ev.Collision]
    next_start: list[int]
    idx_b: np.ndarray
    idx_a: np.ndarray

    @property
    def t(self) -> np.ndarray:
        """Time (s) of each series row."""
        return self.series["t"]

    @property
    def period(self) -> float:
        """The plate's period T = 1/f (s)."""
        return 1.0 / self.params["f"]

    @property
    def v0(self) -> float:
        """The peak plate speed v0 = 2πAf (cm/s)."""
        return self.params["peak_plate_speed"]

    @property
    def start_t(self) -> float:
        """Start of the steady window (s); inf where there is none."""
        return self.steady.transient if self.steady.ok else np.inf

    @property
    def steady_step(self) -> float:
        """Start of the steady window in timesteps (inf where there is none)."""
        return self.start_t * self.params["steps_per_period"] / self.period

    @property
    def in_steady(self) -> np.ndarray:
        """Per snapshot: whether it lies in the steady window."""
        return self.snapshots.steps >= self.steady_step

    def collision_velocity(self, landings: np.ndarray) -> np.ndarray:
        """The landing layer's approach speed onto the plate (/ v0) at the start of each of
        the chosen landings ``landings`` (positions in :attr:`chosen`, each with a t_b):
        :func:`analysis.events.collision_velocity` from the layer's v_y at t_b."""
        landings = np.asarray(landings, int)
        starts = np.array([self.chosen[k].start for k in landings], int)
        idx_b = self.idx_b[landings]
        return ev.collision_velocity(
            self.t[starts], self.snapshots.steps[idx_b] * self.params["timestep"],
            self.snapshots.bottom_vy[idx_b], self.series["v_plate"][starts],
            self.params["gravity"]) / self.v0

    @cached_property
    def strobe(self) -> np.ndarray:
        """Per snapshot: steady and the one nearest a whole period (:func:`is_strobe`)."""
        spp, every = self.params["steps_per_period"], self.params["dump_every"]
        near = np.array([is_strobe(int(s), spp, every) for s in self.snapshots.steps], bool)
        return self.in_steady & near


def _read_series(run_dir: Path, params: dict[str, Any], expected: integrity.Expected,
                 until_periods: float | None) -> dict[str, np.ndarray]:
    """The checked series in the lab frame, the rows after ``until_periods`` periods cut."""
    series = read_series(run_dir / SERIES)
    integrity.check_series(run_dir / SERIES, series, expected)  # the whole file
    s = series_to_lab(series, params)
    if until_periods is not None:
        s = {k: v[s["step"] <= until_periods * params["steps_per_period"]]
             for k, v in s.items()}
    return s


def _indicators(t: np.ndarray, u: np.ndarray, found: list[ev.Collision], snaps: Snapshots,
                params: dict[str, Any]) -> list[st.Indicator]:
    """The transient detector's series (:mod:`analysis.pipeline`'s docstring)."""
    period = 1.0 / params["f"]
    t_snap = snaps.steps * params["timestep"]
    vx = snaps.fields["Vx"] / params["peak_plate_speed"]
    rms = np.sqrt(np.mean((vx - vx.mean(axis=1, keepdims=True)) ** 2, axis=1))
    peaks = t[[c.peak for c in found]]
    z = np.exp(2j * np.pi * peaks / period)
    ref = np.mean(z[len(z) // 2:]) if len(z) else 1.0
    return [
        st.per_period_mean("U_mean", t, u, period),
        st.Indicator("U_before", t[[c.start for c in found]], u[[c.start for c in found]]),
        st.Indicator("phase", peaks, np.angle(z * np.conj(ref)) / (2 * np.pi)),
        st.per_period_mean("wave", t_snap, rms, period),
    ]


def _snapshot_index(steps: np.ndarray, at: np.ndarray, after: bool) -> np.ndarray:
    """Index of the last snapshot at or before ``at`` (steps), or the first at or after."""
    if after:
        return np.searchsorted(steps, at, side="left")
    return np.searchsorted(steps, at, side="right") - 1


def build_context(run_dir: Path, opts: dict[str, Any], until_periods: float | None = None,
                  prepare: Callable[[dict[str, Any]], Sequence[FrameStep]] = lambda p: (),
                  ) -> RunContext:
    """The run's context, with the one streaming pass over its dump.

    Parameters
    ----------
    run_dir : pathlib.Path
        The run's folder (``params.json``, ``series.txt``, the dump; ``summary.json`` where
        the run finished).
    opts : dict
        The ``analysis`` section of the config.
    until_periods : float, optional
        Analyse only the first that many periods (the run cut short).
    prepare : callable, optional
        Given the run's parameters before the pass, the per-frame steps to feed it.

    Returns
    -------
    RunContext

    Raises
    ------
    granwave.formats.RunFileError
        A run file that is damaged, incomplete or holds impossible values.
    """
    run_dir = Path(run_dir)
    params = integrity.read_run_json(run_dir / PARAMS)
    summary = run_dir / SUMMARY
    expected = integrity.Expected.of(
        params, integrity.read_run_json(summary) if summary.exists() else None)
    period = 1.0 / params["f"]
    s = _read_series(run_dir, params, expected, until_periods)
    t, u = s["t"], s["U"] / params["peak_plate_speed"]
    snaps = _stream(run_dir, params, opts, s["step"][-1], expected, prepare(params))
    weight = snaps.mass * params["gravity"]  # M g (dyn)
    found = ev.collisions(t, s["p"], u, weight, params["Gamma"], period)
    steady = st.detect(_indicators(t, u, found, snaps, params), float(t[-1]), period,
                       opts["transient"], opts["min_steady_periods"])
    start_t = steady.transient if steady.ok else np.inf
    keep = [k for k, c in enumerate(found) if t[c.start] >= start_t and k + 1 < len(found)]
    chosen = [found[k] for k in keep]
    idx_b = _snapshot_index(snaps.steps, s["step"][[c.start for c in chosen]].astype(int), False)
    idx_a = _snapshot_index(snaps.steps, s["step"][[c.u_peak for c in chosen]].astype(int), True)
    return RunContext(run_dir, params, opts, s, u, snaps, weight, found, steady, chosen,
                      [found[k + 1].start for k in keep], idx_b, idx_a)
