"""The run's file formats: the vibrate deck's time series and its per-atom text dumps.

Written by the engine (templates/vibrate.lmp.j2, templates/liggghts/vibrate.lig.j2), read
by the analysis (analysis/readers.py) and cut back by a resumed run (decks/stages.py):
the layout of each file is stated once, here.
"""

from __future__ import annotations

import gzip
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np

#: Columns of the vibrate deck's time series file, in order (see templates/vibrate.lmp.j2):
#: step, t (s), U and Vy (cm/s), p (dyn), y_plate (cm), v_plate (cm/s), com_x and com_y
#: (cm), ke and erot (erg), plate_overlap (deepest plate overlap / that disk's radius).
SERIES_COLUMNS = (
    "step", "t", "U", "Vy", "p", "y_plate", "v_plate", "com_x", "com_y", "ke", "erot",
    "plate_overlap",
)

#: Per-atom columns the vibrate deck dumps (templates/vibrate.lmp.j2), in order.
DUMP_COLUMNS = ("id", "radius", "mass", "x", "y", "z", "vx", "vy", "vz")


class DumpError(ValueError):
    """A dump that cannot be read as the vibrate deck writes it."""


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


def write_dump_frame(out: IO[str], step: int, box: list[float], names: tuple[str, ...],
                     table: np.ndarray) -> None:
    """Write one frame as the vibrate deck's dump does (``boundary p fm p``, %.8g floats),
    so that :func:`iter_tables` reads back the same step, box, names and table."""
    out.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(table)}\n"
              f"ITEM: BOX BOUNDS pp fm pp\n{box[0]:.16e} {box[1]:.16e}\n"
              f"{box[2]:.16e} {box[3]:.16e}\n-5e-01 5e-01\n"
              f"ITEM: ATOMS {' '.join(names)}\n")
    np.savetxt(out, table, fmt=["%d", *["%.8g"] * (len(names) - 1)])
