"""A damaged or incomplete run is refused, with the file, what was found and what was
expected, and how to recompute it; the undamaged run analyses as before.

Each case damages a copy of the session's one real vibrated run (tests/conftest.py
``vibrated``: 40 disks, one period, 41 frames, 2001 series rows).
"""

from __future__ import annotations

import gzip
import pickle
import re
import shutil
from pathlib import Path

import pytest

from analysis.pipeline import RUN_OUTPUTS, analyse_run
from decks import stages
from granwave.formats import DumpError, RunFileError, iter_tables, read_json

DUMP, SERIES = "dump.lammpstrj.gz", "series.txt"
FRAME = "ITEM: TIMESTEP\n"


@pytest.fixture(scope="module")
def reference(vibrated, tiny_cfg, tmp_path_factory) -> dict:
    """The undamaged run's observables, analysed once into a folder of their own."""
    return analyse_run(vibrated, tiny_cfg["analysis"], out_dir=tmp_path_factory.mktemp("ref"))


@pytest.fixture
def run(vibrated, tmp_path) -> Path:
    """A copy of the real run (its files only, no analysis outputs) to damage."""
    d = tmp_path / "G3_f10"
    shutil.copytree(vibrated, d, ignore=shutil.ignore_patterns(*RUN_OUTPUTS))
    return d


def _frames(run: Path) -> list[str]:
    """The dump's frames as text, each starting with 'ITEM: TIMESTEP'."""
    text = gzip.open(run / DUMP, "rt").read()
    return [FRAME + f for f in text.split(FRAME)[1:]]


def _write_frames(run: Path, frames: list[str]) -> None:
    (run / DUMP).write_bytes(gzip.compress("".join(frames).encode()))


def _edit_atom(run: Path, frame: int, atom: int, column: str, value: str) -> None:
    """Set one number of one atom line in one frame."""
    frames = _frames(run)
    lines = frames[frame].splitlines(keepends=True)
    names = lines[8].split()[2:]
    fields = lines[9 + atom].split()
    fields[names.index(column)] = value
    lines[9 + atom] = " ".join(fields) + "\n"
    frames[frame] = "".join(lines)
    _write_frames(run, frames)


def _refused(run: Path, opts: dict, name: str, *patterns: str) -> str:
    """analyse_run raises RunFileError naming the file, each pattern and the way to
    recompute; nothing is written."""
    with pytest.raises(RunFileError) as caught:
        analyse_run(run, opts)
    msg = str(caught.value)
    assert msg.startswith(str(run / name)), msg
    for pattern in patterns:
        assert re.search(pattern, msg), f"{pattern!r} not in {msg!r}"
    assert f"remove the run folder (rm -r {run})" in msg and "run snakemake again" in msg, msg
    assert not (run / "observables.json").exists()
    return msg


def test_the_undamaged_copy_analyses_to_the_same_numbers(run, tiny_cfg, reference):
    obs = analyse_run(run, tiny_cfg["analysis"])
    assert obs.keys() == reference.keys()
    for key, value in reference.items():
        assert obs[key] == value or (value != value and obs[key] != obs[key]), key
    # a prefix is analysed on purpose; the whole files are still checked, and pass
    cut = analyse_run(run, tiny_cfg["analysis"], until_periods=0.5)
    assert cut["analysed_periods"] == pytest.approx(0.5)


def test_dump_cut_cleanly_to_half_its_frames(run, tiny_cfg):
    frames = _frames(run)
    assert len(frames) == 41
    _write_frames(run, frames[:21])
    _refused(run, tiny_cfg["analysis"], DUMP, r"incomplete: 21 frames, from step 0 to step "
             r"100000, expected 41 frames, to step 200000", r"dump_every = 5000")
    # the analysed prefix lies within what is left: the file is refused all the same
    with pytest.raises(RunFileError, match="21 frames"):
        analyse_run(run, tiny_cfg["analysis"], until_periods=0.25)


def test_gzip_cut_in_its_bytes(run, tiny_cfg):
    raw = (run / DUMP).read_bytes()
    (run / DUMP).write_bytes(raw[: len(raw) // 2])
    _refused(run, tiny_cfg["analysis"], DUMP, r"damaged: the file ends inside",
             r"gzip stream stops before its end-of-stream marker", r"\d+ whole frames")


def test_garbage_after_the_gzip_stream(run, tiny_cfg):
    with (run / DUMP).open("ab") as fh:
        fh.write(b"garbage after the end of the stream\n")
    _refused(run, tiny_cfg["analysis"], DUMP, r"damaged: its gzip data cannot be "
             r"decompressed", r"bytes after the end of the stream")


def test_dump_cut_inside_its_last_frame(run, tiny_cfg):
    text = "".join(_frames(run))
    _write_frames(run, [text[:-1500]])  # a clean gzip stream, the text cut mid-frame
    _refused(run, tiny_cfg["analysis"], DUMP, r"ends inside the frame at step 200000",
             r"40 whole frames")


def test_series_cut_to_half_its_rows(run, tiny_cfg):
    lines = (run / SERIES).read_text().splitlines(keepends=True)
    (run / SERIES).write_text("".join(lines[:2 + 1000]))  # two comment lines, 1000 rows
    _refused(run, tiny_cfg["analysis"], SERIES, r"incomplete: 1000 rows, from step 0 to "
             r"step 99900, expected 2001 rows, to the run's last step 200000")


def test_series_cut_inside_a_line(run, tiny_cfg):
    text = (run / SERIES).read_text()
    (run / SERIES).write_text(text[: len(text) // 2])
    _refused(run, tiny_cfg["analysis"], SERIES, r"damaged: line \d+ \(row \d+\) has "
             r"\d+ numbers, expected 12", "no newline: the file is cut")


def test_series_cut_inside_its_last_number(run, tiny_cfg):
    text = (run / SERIES).read_text()
    (run / SERIES).write_text(text[:-3])  # still 12 numbers, the last one shortened
    _refused(run, tiny_cfg["analysis"], SERIES, r"last line \(row 2001, step 200000\) has "
             r"no newline")


def test_series_with_an_extra_row(run, tiny_cfg):
    lines = (run / SERIES).read_text().splitlines(keepends=True)
    (run / SERIES).write_text("".join([*lines[:500], lines[499], *lines[500:]]))
    _refused(run, tiny_cfg["analysis"], SERIES, r"row 499 is at step 49700, expected step "
             r"49800 \(one row every series_every = 100 steps")
    (run / SERIES).write_text("".join([*lines, lines[-1].replace("200000 ", "200100 ", 1)]))
    _refused(run, tiny_cfg["analysis"], SERIES, r"extra rows: 2002 rows, from step 0 to "
             r"step 200100, expected 2001 rows")


def test_series_with_a_nan(run, tiny_cfg):
    lines = (run / SERIES).read_text().splitlines(keepends=True)
    fields = lines[2 + 700].split()
    fields[2] = "nan"  # U
    lines[2 + 700] = " ".join(fields) + "\n"
    (run / SERIES).write_text("".join(lines))
    _refused(run, tiny_cfg["analysis"], SERIES, r"row 701 \(step 70000\) has U = nan, "
             r"expected a finite number")


def test_series_rows_against_the_summary(run, tiny_cfg):
    summary = read_json(run / "summary.json")
    (run / "summary.json").write_text(
        (run / "summary.json").read_text().replace(f'"series_rows": {summary["series_rows"]}',
                                                   '"series_rows": 2002'))
    _refused(run, tiny_cfg["analysis"], SERIES, r"2001 rows, expected 2002 \(summary.json "
             r"series_rows\)")


#: One atom of one frame given an impossible value: (frame, atom row, column, value, what
#: the refusal must say).
ATOM_EDITS = {
    "x = nan": (20, 6, "x", "nan", (r"the frame at step 100000: atom id 7 has x = nan, "
                                     r"expected a finite number",)),
    "impossible speed": (20, 6, "vx", "1e30", (
        r"the frame at step 100000: atom id 7 moves at 1e\+30 cm/s",
        r"expected at most 2615 cm/s, 2 x the blow-up guard's 1307 cm/s")),
    "outside the box": (20, 6, "y", "-50", (r"the frame at step 100000: atom id 7 has "
                                            r"y = -50 cm, outside the frame's box \(-0.32 to",)),
    "impossible radius": (3, 0, "radius", "0.5", (
        r"the frame at step 15000: atom id 1 has radius 0.5 cm, expected within "
        r"radius_min = 0.04 ... radius_max = 0.16 cm",)),
    "inconsistent mass": (3, 0, "mass", "0.3", (r"atom id 1 has mass 0.3 g, expected "
                                                r"areal_density x pi radius\^2 = 0.1795\d* g",)),
}


@pytest.mark.parametrize("case", ATOM_EDITS)
def test_an_atom_with_an_impossible_value(run, tiny_cfg, case):
    frame, row, column, value, said = ATOM_EDITS[case]
    _edit_atom(run, frame, row, column, value)
    _refused(run, tiny_cfg["analysis"], DUMP, *said)


def test_an_atom_missing_from_a_frame(run, tiny_cfg):
    frames = _frames(run)
    lines = frames[10].splitlines(keepends=True)
    lines[3] = "39\n"
    frames[10] = "".join(lines[:9 + 4] + lines[9 + 5:])  # atom id 5 gone
    _write_frames(run, frames)
    _refused(run, tiny_cfg["analysis"], DUMP, r"the frame at step 50000 has 39 atoms, "
             r"expected N = 40")


def test_an_atom_line_missing_in_the_middle(run, tiny_cfg):
    frames = _frames(run)
    lines = frames[10].splitlines(keepends=True)
    frames[10] = "".join(lines[:9 + 4] + lines[9 + 5:])  # the header still says 40
    _write_frames(run, frames)
    _refused(run, tiny_cfg["analysis"], DUMP, r"damaged: malformed frame 11 \(after the "
             r"frame at step 45000\)")


def test_an_extra_atom_row(run, tiny_cfg):
    frames = _frames(run)
    lines = frames[10].splitlines(keepends=True)
    lines[3] = "41\n"
    lines.append(lines[-1].replace(lines[-1].split()[0], "41", 1))
    frames[10] = "".join(lines)
    _write_frames(run, frames)
    _refused(run, tiny_cfg["analysis"], DUMP, r"the frame at step 50000 has 41 atoms, "
             r"expected N = 40")


def test_a_frame_off_the_step_grid(run, tiny_cfg):
    frames = _frames(run)
    frames[5], frames[6] = frames[6], frames[5]
    _write_frames(run, frames)
    _refused(run, tiny_cfg["analysis"], DUMP, r"frame 6 is at step 30000, expected step "
             r"25000 \(one frame every dump_every = 5000 steps")


def test_damaged_params_json(run, tiny_cfg):
    text = (run / "params.json").read_text()
    (run / "params.json").write_text(text[: len(text) // 2])
    _refused(run, tiny_cfg["analysis"], "params.json", r"damaged: not valid JSON")


def test_a_resumed_run_still_cuts_back_its_partial_dump(run, tmp_path):
    """decks.stages._truncate_outputs reads a killed run's partial dump: there a gzip stream
    cut short ends it with a warning (the analysis refuses the same file, above)."""
    raw = (run / DUMP).read_bytes()
    series, part = tmp_path / "series.part", tmp_path / "dump.part.gz"
    shutil.copy(run / SERIES, series)
    part.write_bytes(raw[: len(raw) // 2])
    with pytest.warns(UserWarning, match="dropped a truncated last frame"):
        stages._truncate_outputs(series, part, 150_000)
    kept = [step for step, *_ in iter_tables(part, complete=True)]  # whole again
    assert 0 < len(kept) < 30 and kept == list(range(0, 5000 * len(kept), 5000))
    (run / DUMP).write_bytes(raw[: len(raw) // 2])
    with pytest.raises(DumpError, match="end-of-stream marker"):
        list(iter_tables(run / DUMP, complete=True))


def test_the_error_pickles():
    err = RunFileError(Path("results/x/seed1/G3_f10/series.txt"), "damaged: no rows")
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == str(err) and isinstance(again, ValueError)


@pytest.mark.parametrize("chunk", [1, 7, 97, 1 << 16])
def test_dump_frames_read_the_same_from_any_read_size(tmp_path, monkeypatch, chunk):
    # the reader splits lines out of reads of any size (a frame, a line and the header
    # all cross read boundaries when the reads are small); a frame with no atoms, too
    import io

    import numpy as np

    from granwave import formats

    rng = np.random.default_rng(4)
    written = []
    text = io.StringIO()
    for k, n in enumerate((5, 0, 12, 3)):
        table = np.column_stack([np.arange(1, n + 1), rng.normal(size=(n, 8))])
        formats.write_dump_frame(text, 100 * k, [0.0, 2.0, -0.3, 3.0], formats.DUMP_COLUMNS,
                                 table)
        written.append((100 * k, np.array([float(f"{v:.8g}") for v in table[:, 1:].ravel()])))
    path = tmp_path / "dump.lammpstrj.gz"
    with gzip.open(path, "wt") as fh:
        fh.write(text.getvalue())
    monkeypatch.setattr(formats, "_CHUNK", chunk)
    read = list(iter_tables(path, complete=True))
    assert [step for step, *_ in read] == [step for step, _ in written]
    for (_, box, names, table), (_, values) in zip(read, written, strict=True):
        assert box == [0.0, 2.0, -0.3, 3.0] and names == formats.DUMP_COLUMNS
        assert table[:, 1:].ravel().tobytes() == values.tobytes()
