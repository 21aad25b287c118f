"""A finished run's files against what its parameters say they hold, checked as they are read.

The analysis refuses a run whose files are incomplete, damaged or hold impossible values
(:class:`granwave.formats.RunFileError`, naming the file, the frame's step or the row, what
was found and what was expected, and how to recompute the run) instead of analysing
whatever is there. What is expected comes from ``params.json`` (the resolved parameters)
and, where present, ``summary.json`` (written by :func:`decks.stages.vibrate` last):

- the series (``series.txt``): one row every ``series_every`` steps from step 0 to the
  run's last step ``steps`` (``summary.json``'s ``series_rows`` of them), finite numbers,
  mean speeds within the speed bound below and non-negative kinetic energies;
- the dump (``dump.lammpstrj.gz``): one frame every ``dump_every`` steps from step 0 to
  ``steps`` (a resumed checkpointed run writes the same, :func:`decks.stages.
  _truncate_outputs`), each with the ``N`` atoms of the first frame; finite numbers; speeds
  within :data:`SPEED_FACTOR` × the engine's blow-up guard (:func:`granwave.scene.max_speed`:
  the guard halts LAMMPS above it, checked every ``GUARD_EVERY`` steps); positions in the
  frame's box, give or take a largest radius (atoms leave the box by up to half the
  neighbour skin between reneighbourings, and the shrink-wrapped top follows them then); the
  box ``W`` wide; radii within ``radius_min`` … ``radius_max`` and masses ρ π a².

Each check is per frame while the analysis streams the dump (no second pass) and on the
series once it is read; a check whose parameter a run's ``params.json`` lacks is skipped.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from analysis.readers import Frame, check_columns, frame_from_table
from granwave.formats import DUMP_COLUMNS, SERIES_COLUMNS, RunFileError, iter_tables, read_json
from granwave.scene import max_speed

#: Speeds beyond this many times the blow-up guard's limit are impossible in a finished run.
SPEED_FACTOR = 2.0
#: Relative tolerance of values written with 8 significant digits (%.8g) or to 16 (box).
ROUNDING = 1e-6
#: Relative tolerance of a mass against ρ π a² from the 8-digit radius and mass.
MASS_TOLERANCE = 1e-5

_COL = {name: i for i, name in enumerate(DUMP_COLUMNS)}


def read_run_json(path: Path) -> dict[str, Any]:
    """A run's ``params.json`` or ``summary.json``; one that is not JSON raises
    :class:`RunFileError`."""
    try:
        return read_json(path)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise RunFileError(path, f"damaged: not valid JSON ({err})") from err


@dataclass(frozen=True)
class Expected:
    """What a run's files must hold; ``None`` where the parameters do not say."""

    atoms: int | None            # params N
    steps: int | None            # params steps: the last step of both files
    dump_every: int | None
    series_every: int | None
    series_rows: int | None      # summary.json's count
    width: float | None          # params W
    speed: float | None          # cm/s: SPEED_FACTOR × max_speed(params)
    guard_speed: float | None    # cm/s: max_speed(params)
    radius: tuple[float, float] | None  # radius_min, radius_max
    areal_density: float | None
    margin: float                # cm a position may lie outside the frame's box

    @classmethod
    def of(cls, params: dict[str, Any], summary: dict[str, Any] | None = None) -> Expected:
        particles = params.get("particles", {})
        try:
            guard = max_speed(params)
        except (KeyError, TypeError):
            guard = None
        bounds = ((params["radius_min"], params["radius_max"])
                  if "radius_min" in params and "radius_max" in params else None)
        margin = params.get("radius_max", 2.0 * particles.get("radius_mean", 0.0))
        return cls(atoms=params.get("N"), steps=params.get("steps"),
                   dump_every=params.get("dump_every"),
                   series_every=params.get("series_every"),
                   series_rows=(summary or {}).get("series_rows"), width=params.get("W"),
                   speed=SPEED_FACTOR * guard if guard is not None else None,
                   guard_speed=guard, radius=bounds,
                   areal_density=particles.get("areal_density"), margin=float(margin))

    def frames(self) -> int | None:
        """Frames a complete dump holds: steps 0, dump_every, … up to ``steps``."""
        if self.steps is None or not self.dump_every:
            return None
        return self.steps // self.dump_every + 1

    def speed_rule(self) -> str:
        return (f"{self.speed:.4g} cm/s, {SPEED_FACTOR:g} x the blow-up guard's "
                f"{self.guard_speed:.4g} cm/s from params.json")


def check_series(path: Path, series: dict[str, np.ndarray], exp: Expected) -> None:
    """Refuse a series (as :func:`analysis.readers.read_series` returns it) that is not
    the whole run's (rows, steps) or holds non-finite or impossible numbers."""
    data = np.column_stack([series[c] for c in SERIES_COLUMNS])
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        raise RunFileError(path, f"row {row + 1} (step {data[row, 0]:.0f}) has "
                                 f"{SERIES_COLUMNS[col]} = {data[row, col]}, expected a "
                                 f"finite number")
    step = series["step"]
    n = len(step)
    if exp.steps is not None and exp.series_every:
        want = np.arange(0, exp.steps + 1, exp.series_every)
        m = min(n, want.size)
        off = np.flatnonzero(step[:m] != want[:m])
        if off.size:
            k = int(off[0])
            raise RunFileError(path, f"row {k + 1} is at step {step[k]:.0f}, expected step "
                                     f"{want[k]} (one row every series_every = "
                                     f"{exp.series_every} steps from step 0, params.json)")
        if n != want.size:
            what = "incomplete" if n < want.size else "extra rows"
            raise RunFileError(path, f"{what}: {n} rows, from step 0 to step "
                                     f"{step[-1]:.0f}, expected {want.size} rows, to the "
                                     f"run's last step {exp.steps} (params.json steps / "
                                     f"series_every + 1)")
    else:
        back = np.flatnonzero(np.diff(step) <= 0)
        if back.size:
            k = int(back[0]) + 1
            raise RunFileError(path, f"row {k + 1} is at step {step[k]:.0f}, after step "
                                     f"{step[k - 1]:.0f}: expected increasing steps")
    if exp.series_rows is not None and n != exp.series_rows:
        raise RunFileError(path, f"{n} rows, expected {exp.series_rows} (summary.json "
                                 f"series_rows)")
    if exp.speed is not None:
        for name in ("U", "Vy"):
            k = int(np.argmax(np.abs(series[name])))
            if abs(series[name][k]) > exp.speed:
                raise RunFileError(path, f"row {k + 1} (step {step[k]:.0f}) has {name} = "
                                         f"{series[name][k]:.4g} cm/s, expected at most "
                                         f"{exp.speed_rule()}")
    for name in ("ke", "erot"):
        k = int(np.argmin(series[name]))
        if series[name][k] < 0:
            raise RunFileError(path, f"row {k + 1} (step {step[k]:.0f}) has {name} = "
                                     f"{series[name][k]:.4g} erg, expected >= 0")


def _atom(table: np.ndarray, row: int) -> str:
    return f"atom id {table[row, _COL['id']]:.0f}"


def _check_grid(path: Path, at: str, k: int, step: int, exp: Expected) -> None:
    """Frame ``k`` (0-based) on the run's dump grid and within its steps."""
    if exp.dump_every:
        want = k * exp.dump_every
        if step != want:
            raise RunFileError(path, f"frame {k + 1} is at step {step}, expected step "
                                     f"{want} (one frame every dump_every = "
                                     f"{exp.dump_every} steps from step 0, params.json)")
    if exp.steps is not None and step > exp.steps:
        raise RunFileError(path, f"{at} is past the run's last step {exp.steps} "
                                 f"(params.json steps)")


def _check_finite(path: Path, at: str, box: list[float], table: np.ndarray) -> None:
    """Every bound of the box and every number of the table finite."""
    if not np.isfinite(box).all():
        raise RunFileError(path, f"{at} has the box {box}, expected finite bounds")
    bad = ~np.isfinite(table)
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        who = _atom(table, row) if col else f"atom in row {row + 1}"
        raise RunFileError(path, f"{at}: {who} has {DUMP_COLUMNS[col]} = {table[row, col]}, "
                                 f"expected a finite number")


def _check_ids(path: Path, at: str, table: np.ndarray, ids: np.ndarray | None) -> np.ndarray:
    """The frame's sorted atom ids: each once in the first frame (``ids`` None), the first
    frame's in every later one."""
    order = table[:, _COL["id"]]  # the deck dumps sorted by id: then no sort is needed
    if ids is None or not np.array_equal(order, ids):
        order = np.sort(order)
    if ids is None:
        if np.any(np.diff(order) == 0):
            dup = order[1:][np.diff(order) == 0]
            raise RunFileError(path, f"{at} repeats atom id {dup[0]:.0f}, expected each "
                                     f"atom once")
    elif not np.array_equal(order, ids):
        missing = np.setdiff1d(ids, order)
        extra = np.setdiff1d(order, ids)
        found = []
        if missing.size:
            found.append(f"lacks atom ids {missing[:5].astype(int).tolist()}")
        if extra.size:
            found.append(f"has atom ids {extra[:5].astype(int).tolist()} not in the first")
        if not found:
            found.append("repeats an atom id")
        raise RunFileError(path, f"{at} {' and '.join(found)}, expected the first frame's "
                                 f"{len(ids)} atoms")
    return order


def _check_motion(path: Path, at: str, box: list[float], table: np.ndarray,
                  exp: Expected) -> None:
    """The box as wide as W, no disk faster than the run's bound, every disk in the box."""
    if exp.width is not None and abs((box[1] - box[0]) - exp.width) > ROUNDING * exp.width:
        raise RunFileError(path, f"{at} has a box {box[1] - box[0]:.8g} cm wide (x from "
                                 f"{box[0]:.8g} to {box[1]:.8g}), expected W = {exp.width:g} "
                                 f"(params.json)")
    v = table[:, _COL["vx"]:_COL["vz"] + 1]
    squared = np.einsum("ij,ij->i", v, v)
    if exp.speed is not None and squared.max() > exp.speed ** 2:
        speed = np.sqrt(squared)
        row = int(speed.argmax())
        raise RunFileError(path, f"{at}: {_atom(table, row)} moves at {speed[row]:.4g} cm/s "
                                 f"(vx = {v[row, 0]:.4g}, vy = {v[row, 1]:.4g}), expected at "
                                 f"most {exp.speed_rule()}")
    for name, lo, hi in (("x", box[0], box[1]), ("y", box[2], box[3])):
        pos = table[:, _COL[name]]
        if pos.min() < lo - exp.margin or pos.max() > hi + exp.margin:
            row = int(np.flatnonzero((pos < lo - exp.margin) | (pos > hi + exp.margin))[0])
            raise RunFileError(path, f"{at}: {_atom(table, row)} has {name} = "
                                     f"{pos[row]:.8g} cm, outside the frame's box ({lo:.8g} "
                                     f"to {hi:.8g} cm, give or take {exp.margin:.4g} cm)")


def _check_disks(path: Path, at: str, table: np.ndarray, exp: Expected) -> None:
    """Every radius within the run's range and every mass the disk's areal density's."""
    radius, mass = table[:, _COL["radius"]], table[:, _COL["mass"]]
    r_min, r_max = exp.radius if exp.radius is not None else (0.0, np.inf)
    lo, hi = max(r_min * (1 - ROUNDING), np.nextafter(0.0, 1.0)), r_max * (1 + ROUNDING)
    if radius.min() < lo or radius.max() > hi:
        row = int(np.flatnonzero((radius < lo) | (radius > hi))[0])
        rule = (f"within radius_min = {r_min:.6g} ... radius_max = {r_max:.6g} cm "
                f"(params.json)"
                if exp.radius is not None else "a positive radius")
        raise RunFileError(path, f"{at}: {_atom(table, row)} has radius {radius[row]:.8g} cm, "
                                 f"expected {rule}")
    if exp.areal_density is not None:
        want = exp.areal_density * np.pi * radius ** 2
        if not np.abs(mass / want - 1.0).max() <= MASS_TOLERANCE:
            row = int(np.flatnonzero(~(np.abs(mass / want - 1.0) <= MASS_TOLERANCE))[0])
            raise RunFileError(path, f"{at}: {_atom(table, row)} has mass {mass[row]:.8g} g, "
                                     f"expected areal_density x pi radius^2 = "
                                     f"{want[row]:.8g} g (areal_density = "
                                     f"{exp.areal_density:g} g/cm^2, params.json)")
    elif not mass.min() > 0:
        row = int(np.flatnonzero(~(mass > 0))[0])
        raise RunFileError(path, f"{at}: {_atom(table, row)} has mass {mass[row]:.8g} g, "
                                 f"expected a positive mass")


def check_frame(path: Path, k: int, step: int, box: list[float], table: np.ndarray,
                ids: np.ndarray | None, exp: Expected) -> np.ndarray:
    """Refuse frame ``k`` (0-based) of a dump if it is off the step grid, has other atoms
    than the first frame's (``ids``, None for the first) or holds non-finite or impossible
    numbers. Returns the frame's sorted atom ids."""
    at = f"the frame at step {step}"
    _check_grid(path, at, k, step, exp)
    if exp.atoms is not None and len(table) != exp.atoms:
        raise RunFileError(path, f"{at} has {len(table)} atoms, expected N = {exp.atoms} "
                                 f"(params.json)")
    _check_finite(path, at, box, table)
    order = _check_ids(path, at, table, ids)
    _check_motion(path, at, box, table, exp)
    _check_disks(path, at, table, exp)
    return order


def checked_frames(path: Path, exp: Expected) -> Iterator[Frame]:
    """The frames of a finished run's dump (:func:`analysis.readers.iter_frames`), each
    checked (:func:`check_frame`) as it is read; once the dump ends, its frame count. A
    dump cut anywhere (mid-frame, mid-stream) is an error here, not a dropped frame."""
    k, ids, last = 0, None, None
    for step, box, names, table in iter_tables(path, complete=True):
        check_columns(path, names)
        ids = check_frame(path, k, step, box, table, ids, exp)
        yield frame_from_table(step, box, table)
        k, last = k + 1, step
    want = exp.frames()
    if k == 0:
        raise RunFileError(path, "incomplete: no frames" +
                           (f", expected {want}" if want is not None else ""))
    if want is not None and k != want:
        last_want = (want - 1) * exp.dump_every
        raise RunFileError(path, f"incomplete: {k} frames, from step 0 to step {last}, "
                                 f"expected {want} frames, to step {last_want} (one every "
                                 f"dump_every = {exp.dump_every} steps up to the run's last "
                                 f"step {exp.steps}, params.json)")
