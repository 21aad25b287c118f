"""Readers of the engine's outputs: the in-engine time series and the per-atom dumps.

Dumps are streamed frame by frame: memory holds one frame, never the whole trajectory.
The dump reader is a direct parser of the gzip text dump; MDAnalysis's ``LAMMPSDUMP``
reader gives the same arrays (bench/mda_reader.py, compared in tests/test_readers.py) and
is 3.4× slower (bench/results/analysis_speed.md).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwave.formats import (
    CONTACT_COLUMNS,
    DUMP_COLUMNS,
    SERIES_COLUMNS,
    DumpError,
    RunFileError,
    iter_tables,
)

__all__ = ["DUMP_COLUMNS", "SERIES_COLUMNS", "DumpError", "Frame", "RunFileError",
           "frame_from_table", "iter_frames", "iter_tables",
           "read_series"]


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
    #: fx (dyn), c_contacts, v_plate_contact (``CONTACT_COLUMNS``) of a run with
    #: ``vibrate.contact_forces``; None otherwise
    contacts: dict[str, np.ndarray] | None = None

    @property
    def width(self) -> float:
        return self.box[1] - self.box[0]


def _series_damage(path: str | Path) -> str:
    """Where and how a series that ``np.loadtxt`` refused is damaged (the error path only)."""
    with open(path, "rb") as fh:
        row = 0
        for number, line in enumerate(fh, start=1):
            if line.startswith(b"#") or not line.strip():
                continue
            row += 1
            fields = line.split()
            try:
                [float(v) for v in fields]
            except ValueError:
                return f"line {number} (row {row}) is not numbers: {line[:60]!r}"
            if len(fields) != len(SERIES_COLUMNS):
                cut = "" if line.endswith(b"\n") else ", with no newline: the file is cut"
                return (f"line {number} (row {row}) has {len(fields)} numbers, expected "
                        f"{len(SERIES_COLUMNS)} ({' '.join(SERIES_COLUMNS)}){cut}")
    return "unreadable"


def read_series(path: str | Path) -> dict[str, np.ndarray]:
    """The vibrate deck's time series as {column: array}; see ``SERIES_COLUMNS`` for units.

    ``t`` (s), ``U`` and ``Vy`` (cm/s), ``p`` (dyn), ``y_plate`` (cm), ``v_plate`` (cm/s),
    ``com_x``/``com_y`` (cm), ``ke``/``erot`` (erg), ``plate_overlap`` (deepest overlap with
    the plate as a fraction of that disk's radius). A file that is not such a table (a row
    of other length, a last line cut: no newline at the end) raises :class:`RunFileError`.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data": refused below
            data = np.loadtxt(path, comments="#", ndmin=2)
    except ValueError as err:
        raise RunFileError(path, f"damaged: {_series_damage(path)}") from err
    if data.size == 0:
        raise RunFileError(path, "damaged: no rows")
    if data.shape[1] != len(SERIES_COLUMNS):
        raise RunFileError(path, f"damaged: {data.shape[1]} columns, expected "
                                 f"{len(SERIES_COLUMNS)} ({' '.join(SERIES_COLUMNS)})")
    with open(path, "rb") as fh:
        fh.seek(-1, 2)
        if fh.read(1) != b"\n":
            raise RunFileError(path, f"damaged: its last line (row {len(data)}, step "
                                     f"{data[-1, 0]:.0f}) has no newline: the file is cut")
    return {name: data[:, i] for i, name in enumerate(SERIES_COLUMNS)}


def frame_from_table(step: int, box: list[float], table: np.ndarray) -> Frame:
    """The :class:`Frame` of one dump table (columns ``DUMP_COLUMNS``, and
    ``CONTACT_COLUMNS`` after them where the table has them), atoms sorted by id."""
    table = table[np.argsort(table[:, 0], kind="stable")]
    col = {name: table[:, i] for i, name in enumerate(DUMP_COLUMNS)}
    contacts = None
    if table.shape[1] == len(DUMP_COLUMNS) + len(CONTACT_COLUMNS):
        contacts = {name: table[:, len(DUMP_COLUMNS) + i]
                    for i, name in enumerate(CONTACT_COLUMNS)}
    return Frame(step, (box[0], box[1], box[2], box[3]), col["radius"], col["mass"],
                 col["x"], col["y"], col["vx"], col["vy"], contacts)


def check_columns(path: str | Path, names: tuple[str, ...]) -> None:
    """Refuse a dump whose columns are not the vibrate deck's (``DUMP_COLUMNS``, with
    ``CONTACT_COLUMNS`` after them where ``vibrate.contact_forces`` is on)."""
    if names not in (DUMP_COLUMNS, DUMP_COLUMNS + CONTACT_COLUMNS):
        raise DumpError(path, f"dump columns {' '.join(names)}, expected "
                              f"{' '.join(DUMP_COLUMNS)} (and {' '.join(CONTACT_COLUMNS)} "
                              "after them with vibrate.contact_forces)")


def iter_frames(path: str | Path, complete: bool = False) -> Iterator[Frame]:
    """Stream the frames of a dump written by the vibrate deck (see :func:`iter_tables`;
    ``complete``: a finished run's dump, where a cut last frame is an error)."""
    for step, box, names, table in iter_tables(path, complete):
        check_columns(path, names)
        yield frame_from_table(step, box, table)
