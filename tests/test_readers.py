"""The two dump readers agree, and a damaged dump is never read as garbage."""

from __future__ import annotations

import gzip

import numpy as np
import pytest

from analysis.readers import DumpError, iter_frames
from bench.mda_reader import iter_frames_mdanalysis


def test_direct_and_mdanalysis_readers_give_the_same_arrays(vibrated):
    path = vibrated / "dump.lammpstrj.gz"
    ours = list(iter_frames(path))
    theirs = list(iter_frames_mdanalysis(path))
    assert len(ours) == len(theirs) == 41  # one period at 40 dumps per period, plus t = 0
    for a, b in zip(ours, theirs, strict=True):
        assert a.step == b.step
        assert a.box[:3] == pytest.approx(b.box[:3], abs=1e-6)
        for name in ("radius", "mass", "x", "y", "vx", "vy"):
            # MDAnalysis keeps float32: agreement to single-precision rounding
            np.testing.assert_allclose(getattr(a, name), getattr(b, name),
                                       rtol=3e-7, atol=1e-6, err_msg=name)


def test_truncated_last_frame_is_dropped_with_a_warning(vibrated, tmp_path):
    raw = gzip.open(vibrated / "dump.lammpstrj.gz", "rb").read()
    cut = tmp_path / "cut.lammpstrj.gz"
    cut.write_bytes(gzip.compress(raw[: len(raw) - 1500]))  # kill the run mid-frame
    with pytest.warns(UserWarning, match="truncated last frame"):
        frames = list(iter_frames(cut))
    assert len(frames) == 40
    assert frames[-1].x.size == 40


def test_damaged_frame_in_the_middle_raises(vibrated, tmp_path):
    text = gzip.open(vibrated / "dump.lammpstrj.gz", "rt").read()
    frames = text.split("ITEM: TIMESTEP\n")
    lines = frames[3].splitlines(keepends=True)
    frames[3] = "".join(lines[:-3])  # three atoms missing in frame 3 of 41
    bad = tmp_path / "bad.lammpstrj.gz"
    bad.write_bytes(gzip.compress("ITEM: TIMESTEP\n".join(frames).encode()))
    with pytest.raises(DumpError):
        list(iter_frames(bad))


def test_a_dump_with_other_columns_is_refused_by_name(vibrated, tmp_path):
    """Another deck's column set (here vx and vy swapped) is refused, naming the columns
    expected with and without vibrate.contact_forces; never read with columns mixed up."""
    text = gzip.open(vibrated / "dump.lammpstrj.gz", "rt").read()
    text = text.replace("ITEM: ATOMS id radius mass x y z vx vy vz",
                        "ITEM: ATOMS id radius mass x y z vy vx vz")
    bad = tmp_path / "swapped.lammpstrj.gz"
    bad.write_bytes(gzip.compress(text.encode()))
    with pytest.raises(DumpError, match=r"vy vx vz, expected .* vx vy vz \(and fx c_contacts"):
        list(iter_frames(bad))
