"""The run's files: their names, the vibrate deck's time series and per-atom text dumps,
and the JSON records.

Written by the engine (templates/vibrate.lmp.j2, templates/liggghts/vibrate.lig.j2) and the
stages (decks/stages.py), read by the analysis (analysis/readers.py) and the figures, cut
back by a resumed run (decks/stages.py): each file's name and layout is stated once, here.
Where a run's folder is: granwave/runs.py.
"""

from __future__ import annotations

import gzip
import json
import warnings
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

# ---- the files of a pile (results/<system>/seed<seed>/) and of a vibrated run ----
PACK_DATA, PACK_META = "pack.data", "pack.json"
RELAX_DIR, RELAX_RESTART, RELAX_SUMMARY = "relax", "relax.restart", "relax.json"
#: The vibrate stage's products; SUMMARY is written last, the run's mark of completion.
PARAMS, SERIES, DUMP, FINAL, SUMMARY = (
    "params.json", "series.txt", "dump.lammpstrj.gz", "final.restart", "summary.json")
#: The per-run analysis's outputs (analysis/pipeline.py writes them, the figures read them).
OBSERVABLES, U_P, U_A, C_T, FIELDS, R_TABLE, FLIGHTS = (
    "observables.json", "U_p.csv", "U_a.csv", "c_t.csv", "fields.npz", "r_table.csv",
    "flights.csv")
R_DELAY = "r_delay.csv"  # r against the delay of t_a after the U peak (analysis/observables.py)
#: Per disk across each steady landing, by height and slope (analysis/reversal.py), and per
#: steady landing, peak U against what could set it (analysis/impact.py).
REVERSAL, IMPACT = "reversal.csv", "impact.csv"
#: Fig. 12's exact-ball reference (results/; analysis/ball_reference.py writes and reads it).
EXACT_BALL = "exact_ball.csv"

# ---- the sweep's tables (results/), written by analysis.sweep.aggregate ----
AGGREGATE = "aggregate.csv"  # one row per run
#: Every sweep table by the aggregate rule's output name, in the order
#: :func:`analysis.sweep.aggregate` takes their paths (the Snakefile and
#: bench/reanalyse_profile.py both read this list).
SWEEP_TABLES = {
    "table": AGGREGATE, "corr": "correlations.csv", "ensemble": "ensemble.csv",
    "onset": "onset.csv", "dispersion": "dispersion.csv", "steps": "tau_steps.csv",
}


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write ``payload`` as indented JSON (atomically: a reader never sees half a file)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n")
    tmp.replace(path)


def read_json(path: Path) -> dict[str, Any]:
    """The JSON record at ``path``."""
    return json.loads(Path(path).read_text())


#: Columns of the vibrate deck's time series file, in order (see templates/vibrate.lmp.j2):
#: step, t (s), U and Vy (cm/s), p (dyn), y_plate (cm), v_plate (cm/s), com_x and com_y
#: (cm), ke and erot (erg), plate_overlap (deepest plate overlap / that disk's radius).
SERIES_COLUMNS = (
    "step", "t", "U", "Vy", "p", "y_plate", "v_plate", "com_x", "com_y", "ke", "erot",
    "plate_overlap",
)

#: Per-atom columns the vibrate deck dumps (templates/vibrate.lmp.j2), in order.
DUMP_COLUMNS = ("id", "radius", "mass", "x", "y", "z", "vx", "vy", "vz")
#: The columns ``vibrate.contact_forces: true`` adds after :data:`DUMP_COLUMNS`: the
#: disk's horizontal force (dyn), its disk-disk contacts and its plate contact (0 or 1).
CONTACT_COLUMNS = ("fx", "c_contacts", "v_plate_contact")


def recompute_hint(path: str | Path) -> str:
    """How to recompute a damaged output of a run: the run folder is the file's folder."""
    folder = Path(path).parent
    return (f"to recompute it, remove the run folder (rm -r {folder}) and run snakemake "
            f"again")


class RunFileError(ValueError):
    """A run's output file that is damaged or incomplete, or holds impossible values.

    The message names the file, says what was found where (frame step, row) against what
    was expected, and how to recompute the run (:func:`recompute_hint`).
    """

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path, self.problem = Path(path), problem
        super().__init__(f"{path}: {problem}; {recompute_hint(path)}")

    def __reduce__(self):  # picklable with the two-argument constructor
        return type(self), (self.path, self.problem)


class DumpError(RunFileError):
    """A dump that cannot be read as the vibrate deck writes it."""


#: Bytes asked of the (decompressed) dump per read.
_CHUNK = 1 << 16
_GZIP_CUT = "the gzip stream stops before its end-of-stream marker"


class _Lines:
    """A dump's lines, ``n`` at a time, from large reads (``read1``): one C-level split
    per frame instead of a Python call per line. What a read stops short at is what the
    file holds: the data decompressed before a cut gzip stream stops are kept, those after
    it lost, as with line-by-line reading."""

    def __init__(self, fh: IO[bytes], path: str | Path):
        self._fh, self._path, self._rest = fh, path, b""

    def read(self, n: int) -> tuple[bytes, str]:
        """Up to ``n`` lines as one bytes object (newlines kept), and why the file ended on
        the way: "" (it did not), "end" (before the first), or why the text stops short:
        after a whole line, inside one (no newline), or (gzip) where the stream stops
        before its end-of-stream marker (a killed engine, a cut copy; the lines it cut are
        lost). Compressed data that cannot be decompressed (bytes after the stream, a bad
        CRC, a corrupt block) raises :class:`DumpError`."""
        buf, cut = self._rest, ""
        try:
            while buf.count(b"\n") < n:
                chunk = self._fh.read1(_CHUNK)
                if not chunk:
                    break
                buf += chunk
        except EOFError:
            cut = _GZIP_CUT
        except (gzip.BadGzipFile, zlib.error) as err:
            raise DumpError(self._path, f"damaged: its gzip data cannot be decompressed "
                                        f"({err}): bytes after the end of the stream, or "
                                        f"corrupt ones") from err
        parts = buf.split(b"\n", n)
        if len(parts) > n:  # n whole lines, the rest kept for the next read
            self._rest = parts[n]
            return buf[:len(buf) - len(parts[n])], ""
        self._rest = b""
        whole = len(parts) - 1
        if cut:  # the partial line after the last newline is where the stream stops
            return buf[:len(buf) - len(parts[-1])], cut
        if parts[-1]:
            return buf, "its last line is cut"
        return buf, "the text stops mid-frame" if whole else "end"


def _after(step: int | None) -> str:
    return f" (after the frame at step {step})" if step is not None else ""


def iter_tables(path: str | Path, complete: bool = False,
                ) -> Iterator[tuple[int, list[float], tuple[str, ...], np.ndarray]]:
    """Stream (step, [xlo, xhi, ylo, yhi], column names, table) from a LAMMPS text dump.

    Plain or gzip. A dump that ends inside a frame, or (gzip) without its end-of-stream
    marker, is what a killed engine leaves: by default (a resumed run cutting back its
    partial dump, :func:`decks.stages._truncate_outputs`) that last frame is dropped with a
    warning; with ``complete`` (a finished run's dump, read by the analysis) it is damage
    and raises :class:`DumpError`. A malformed frame anywhere else, or gzip data that
    cannot be decompressed, raises :class:`DumpError` either way.
    """
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rb") as fh:
        lines = _Lines(fh, path)
        frames, last = 0, None
        while True:
            text, ended = lines.read(9)
            if ended == "end":
                return  # after a whole frame
            head = text.split(b"\n")
            step = None
            try:
                if head[0].strip() != b"ITEM: TIMESTEP":
                    raise DumpError(path, f"damaged: frame {frames + 1}{_after(last)} starts "
                                          f"with {head[0][:40]!r}, expected 'ITEM: "
                                          f"TIMESTEP'")
                step = int(head[1])
                n = int(head[3])
                box = [float(v) for ln in head[5:7] for v in ln.split()[:2]]
                names = tuple(head[8].decode().split()[2:])
                block, ended = lines.read(n)
                table = np.array(block.split(), dtype=float)
                if table.size != n * len(names):
                    raise DumpError(path, f"damaged: the frame at step {step} has "
                                          f"{table.size} numbers, expected {n} atoms x "
                                          f"{len(names)} columns = {n * len(names)}")
            except (ValueError, IndexError) as err:
                if not ended:
                    if isinstance(err, DumpError):
                        raise
                    raise DumpError(path, f"damaged: malformed frame {frames + 1}"
                                          f"{_after(last)}: {err}") from err
            if ended:
                why = "the text stops mid-frame" if ended == "end" else ended
                where = (f"the frame at step {step}" if step is not None else
                         f"frame {frames + 1}{_after(last)}")
                problem = (f"damaged: the file ends inside {where}: {why}; {frames} whole "
                           f"frames before it")
                if complete:
                    raise DumpError(path, problem)
                warnings.warn(f"{path}: dropped a truncated last frame ({problem})",
                              stacklevel=2)
                return
            frames, last = frames + 1, step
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
