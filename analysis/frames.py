"""The one place where plate-frame runs are brought back to the lab frame.

A plate-frame run (``engine.frame: plate``) keeps the plate at rest at y = 0 and puts its
acceleration into gravity. Horizontal quantities and forces are the same in both frames;
heights and vertical velocities differ by the plate's position and velocity, which are
added back here (granwave.physics owns the plate's motion).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from analysis.readers import Frame
from granwave import physics


def _in_plate_frame(params: dict[str, Any]) -> bool:
    return params["engine"]["frame"] == "plate"


def series_to_lab(series: dict[str, np.ndarray], params: dict[str, Any]) -> dict[str, np.ndarray]:
    """The time series with ``com_y`` (cm) and ``Vy`` (cm/s) in the lab frame."""
    if not _in_plate_frame(params):
        return series
    out = dict(series)
    out["com_y"] = series["com_y"] + series["y_plate"]
    out["Vy"] = series["Vy"] + series["v_plate"]
    return out


def frame_to_lab(frame: Frame, params: dict[str, Any]) -> Frame:
    """A snapshot with heights and vertical velocities in the lab frame."""
    if not _in_plate_frame(params):
        return frame
    t = frame.step * params["timestep"]
    return dataclasses.replace(
        frame,
        y=frame.y + float(physics.plate_position(t, params["amplitude"], params["f"])),
        vy=frame.vy + float(physics.plate_velocity(t, params["amplitude"], params["f"])),
    )
