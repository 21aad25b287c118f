"""The vibrate deck's dumps read through MDAnalysis's ``LAMMPSDUMP`` reader: the cross-check
of analysis/readers.py's own parser (tests/test_readers.py) and its speed reference
(bench/analysis_speed.py)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from analysis.readers import Frame, iter_frames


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
