"""Readers of the engine's outputs: the in-engine time series and the per-atom dumps.

Dumps are streamed frame by frame: memory holds one frame, never the whole trajectory.
Two dump readers give identical arrays (tests/test_readers.py): a direct parser of the
gzip text dump (the default, faster: bench/readers.py) and MDAnalysis's ``LAMMPSDUMP``.
"""

from __future__ import annotations

import gzip
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from decks.stages import SERIES_COLUMNS

#: Per-atom columns the vibrate deck dumps (templates/vibrate.lmp.j2), in order.
DUMP_COLUMNS = ("id", "radius", "mass", "x", "y", "z", "vx", "vy", "vz")


class DumpError(ValueError):
    """A dump that cannot be read as the vibrate deck writes it."""


@dataclass(frozen=True)
class Frame:
    """One per-atom snapshot, atoms sorted by id. Lengths in cm, velocities in cm/s."""

    step: int
    box: tuple[float, float, float, float]  # xlo, xhi, ylo, yhi
    radius: np.ndarray
    mass: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray

    @property
    def width(self) -> float:
        return self.box[1] - self.box[0]


def read_series(path: str | Path) -> dict[str, np.ndarray]:
    """The vibrate deck's time series as {column: array}; see ``SERIES_COLUMNS`` for units.

    ``t`` (s), ``U`` and ``Vy`` (cm/s), ``p`` (dyn), ``y_plate`` (cm), ``v_plate`` (cm/s),
    ``com_x``/``com_y`` (cm), ``ke``/``erot`` (erg), ``plate_overlap`` (deepest overlap with
    the plate as a fraction of that disk's radius).
    """
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.shape[1] != len(SERIES_COLUMNS):
        raise ValueError(f"{path}: {data.shape[1]} columns, expected {len(SERIES_COLUMNS)}")
    return {name: data[:, i] for i, name in enumerate(SERIES_COLUMNS)}


def _frame(step: int, box: list[float], table: np.ndarray) -> Frame:
    table = table[np.argsort(table[:, 0], kind="stable")]
    col = {name: table[:, i] for i, name in enumerate(DUMP_COLUMNS)}
    return Frame(step, (box[0], box[1], box[2], box[3]), col["radius"], col["mass"],
                 col["x"], col["y"], col["vx"], col["vy"])


def iter_tables(path: str | Path) -> Iterator[tuple[int, list[float], tuple[str, ...], np.ndarray]]:
    """Stream (step, [xlo, xhi, ylo, yhi], column names, table) from a LAMMPS text dump.

    Plain or gzip. A truncated last frame (a killed run) is dropped with a warning; a
    malformed frame anywhere else raises :class:`DumpError`.
    """
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rb") as fh:
        while True:
            head = [fh.readline() for _ in range(9)]
            if not head[0]:
                return
            try:
                if head[0].strip() != b"ITEM: TIMESTEP":
                    raise DumpError(f"{path}: expected 'ITEM: TIMESTEP', got {head[0][:40]!r}")
                step = int(head[1])
                n = int(head[3])
                box = [float(v) for ln in head[5:7] for v in ln.split()[:2]]
                names = tuple(head[8].decode().split()[2:])
                block = b"".join(fh.readline() for _ in range(n))
                table = np.array(block.split(), dtype=float)
                if table.size != n * len(names):
                    raise DumpError(f"{path}: frame at step {step} is truncated")
            except (ValueError, IndexError, EOFError, gzip.BadGzipFile) as err:
                if fh.peek(1):
                    raise DumpError(f"{path}: malformed frame: {err}") from err
                warnings.warn(f"{path}: dropped a truncated last frame ({err})", stacklevel=2)
                return
            yield step, box, names, table.reshape(n, len(names))


def iter_frames(path: str | Path) -> Iterator[Frame]:
    """Stream the frames of a dump written by the vibrate deck (see :func:`iter_tables`)."""
    for step, box, names, table in iter_tables(path):
        if names != DUMP_COLUMNS:
            raise DumpError(f"{path}: dump columns {names}, expected {DUMP_COLUMNS}")
        yield _frame(step, box, table)


def iter_frames_mdanalysis(path: str | Path) -> Iterator[Frame]:
    """The same frames through MDAnalysis's ``LAMMPSDUMP`` reader (no unit conversion).

    MDAnalysis shifts positions so that the box starts at the origin and drops the box's
    lower bounds; they are fixed in this scene (x periodic from 0, y fixed below the plate),
    so they are read once from the first header and added back. MDAnalysis stores single
    precision: the arrays equal :func:`iter_frames`'s to float32 rounding.
    """
    import MDAnalysis as mda

    first = next(iter_frames(path), None)
    if first is None:
        return
    xlo, _, ylo, _ = first.box

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "atom types set to 1", "no dt": both harmless
        u = mda.Universe(str(path), format="LAMMPSDUMP", topology_format="LAMMPSDUMP",
                         additional_columns=["radius", "mass"], convert_units=False)
        order = np.argsort(u.atoms.ids, kind="stable")
        for ts in u.trajectory:
            pos, vel = ts.positions.astype(float), ts.velocities.astype(float)
            lx, ly = float(ts.dimensions[0]), float(ts.dimensions[1])
            yield Frame(int(ts.data["step"]), (xlo, xlo + lx, ylo, ylo + ly),
                        np.asarray(ts.data["radius"], float)[order],
                        np.asarray(ts.data["mass"], float)[order],
                        pos[order, 0] + xlo, pos[order, 1] + ylo,
                        vel[order, 0], vel[order, 1])
