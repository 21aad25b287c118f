"""Readers of the engine's outputs: the in-engine time series and the per-atom dumps."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from decks.stages import SERIES_COLUMNS


def read_series(path: str | Path) -> dict[str, np.ndarray]:
    """The vibrate deck's time series as {column: array}; see ``SERIES_COLUMNS`` for units.

    ``t`` (s), ``U`` and ``Vy`` (cm/s), ``p`` (dyn), ``y_plate`` (cm), ``v_plate`` (cm/s),
    ``com_x``/``com_y`` (cm), ``ke``/``erot`` (erg), ``plate_overlap`` (cm).
    """
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.shape[1] != len(SERIES_COLUMNS):
        raise ValueError(f"{path}: {data.shape[1]} columns, expected {len(SERIES_COLUMNS)}")
    return {name: data[:, i] for i, name in enumerate(SERIES_COLUMNS)}
