"""Quantities a config implies for its scene: disk sizes and masses, the insertion region,
contact times, the timestep chosen for an accuracy, the frame, speeds and memory.

Pure functions of a validated config (or of its sections); CGS units. The checks that use
them: granwave/checks.py.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from granwave import engines, physics

#: The measured speed-against-error front of the timestep (package data, written by
#: bench/timestep.py).
FRONT_PATH = Path(__file__).with_name("data") / "timestep_front.csv"


#: The impact speed of a disk on the plate is estimated as this many times the plate's
#: peak speed 2πAf: the pile leaves the plate at most at 2πAf upwards and, its flight
#: being close to symmetric, comes back down at about that speed while the plate rises at
#: up to 2πAf to meet it.
IMPACT_SPEED_FACTOR = 2.0


#: The analysis of one run holds about this many copies of its four binned fields
#: (frames × bins float64: the per-frame rows, their stack, the figures' normalised
#: copies); measured 2.35 GB for 401 frames × 40 000 bins.
FIELD_COPIES = 5


def steps_per_period(f: float, timestep: float) -> int:
    """Timesteps in one vibration period 1/f (Hz, s): the step grid every run is cut to."""
    return round(1.0 / (f * timestep))


def run_steps(periods: float, f: float, timestep: float) -> int:
    """Timesteps of a vibrated run of ``periods`` periods at ``f`` (Hz)."""
    return round(periods * steps_per_period(f, timestep))


def mean_disk_area(particles: dict[str, Any]) -> float:
    """<π a²> (cm²) of the untruncated Gaussian: π (mean² + std²); truncation changes it <1%."""
    return math.pi * (particles["radius_mean"] ** 2 + particles["radius_std"] ** 2)


def radius_bounds(particles: dict[str, Any]) -> tuple[float, float]:
    """(smallest, largest) radius (cm) the truncated Gaussian can produce."""
    half = particles["radius_cut_sigma"] * particles["radius_std"]
    return particles["radius_mean"] - half, particles["radius_mean"] + half


def mean_disk_mass(particles: dict[str, Any]) -> float:
    """<m> (g) of a disk: ρ <π a²>."""
    return particles["areal_density"] * mean_disk_area(particles)


def insert_height(cfg: dict[str, Any], system: str) -> float:
    """Height (cm) of the insertion region of ``system``: set, or derived from pack_fraction
    (at least two of the largest diameters, so that a very sparse system still fits)."""
    sysc = cfg["systems"][system]
    if "insert_height" in sysc:
        return float(sysc["insert_height"])
    area = sysc["N"] * mean_disk_area(cfg["particles"])
    return max(area / (sysc["W"] * cfg["relax"]["pack_fraction"]),
               4.0 * radius_bounds(cfg["particles"])[1])


def free_fall_time(cfg: dict[str, Any], system: str) -> float:
    """Time (s) a disk takes to fall from the top of the insertion region to the plate."""
    return math.sqrt(2.0 * insert_height(cfg, system) / cfg["gravity"])


def timestep_for_accuracy(accuracy: float, front: Path = FRONT_PATH) -> tuple[float, float]:
    """(largest measured timestep whose error meets ``accuracy``, that error).

    Raises
    ------
    ValueError
        If no measured timestep is that accurate, or the front has not been measured.
    """
    if not front.exists():
        raise ValueError(f"no measured timestep front at {front}: run bench/timestep.py")
    with front.open() as fh:
        rows = [(float(r["dt"]), float(r["max_rel_err"])) for r in csv.DictReader(fh)]
    ok = [(dt, err) for dt, err in rows if err <= accuracy]
    if not ok:
        best = min(rows, key=lambda r: r[1])
        raise ValueError(f"no measured timestep is that accurate (best: {best[1]:.3g} at "
                         f"dt = {best[0]:g} s)")
    return max(ok)


def engine_frame(engine: dict[str, Any], checkpointed: bool = False) -> str:
    """The resolved frame ("lab" or "plate") of an ``engine`` config section: auto is the
    lab frame where the engine can run it (granwave/engines.py; LAMMPS) and the run is not
    checkpointed, else the plate frame."""
    if engine["frame"] != "auto":
        return engine["frame"]
    lab = "lab" in engines.engine(engine["name"]).frames and not checkpointed
    return "lab" if lab else "plate"


def shortest_contact(cfg: dict[str, Any]) -> float:
    """Duration (s) of the shortest contact of the scene: two of the smallest disks."""
    r_min, _ = radius_bounds(cfg["particles"])
    m = float(physics.disk_mass(r_min, cfg["particles"]["areal_density"]))
    c = cfg["contact"]
    return physics.contact_time(c["k_n"], c["gamma_n"], physics.reduced_mass(m, m))


def plate_contact(cfg: dict[str, Any]) -> float:
    """Duration (s) of a mean disk's contact with the plate (m_e = <m>): 5.2e-4 s with the
    paper's contact law."""
    c = cfg["contact"]
    return physics.contact_time(c["k_n"], c["gamma_n"], mean_disk_mass(cfg["particles"]))


def max_gamma_for_overlap(cfg: dict[str, Any], f: float) -> float:
    """Largest Γ at ``f`` (Hz) whose estimated impact overlap stays within the guard.

    A mean disk (mass <m>, radius <a>) hitting the plate at speed v sinks in by about
    v sqrt(<m>/k_n) (an undamped spring; damping only shortens it), with v at most
    :data:`IMPACT_SPEED_FACTOR` × 2πAf = factor × Γ g / (2πf). The guard
    ``guards.max_overlap_fraction`` bounds the overlap in radii.
    """
    p = cfg["particles"]
    squeeze = math.sqrt(mean_disk_mass(p) / cfg["contact"]["k_n"])  # s
    v_max = cfg["guards"]["max_overlap_fraction"] * p["radius_mean"] / squeeze
    return v_max / IMPACT_SPEED_FACTOR * 2.0 * math.pi * f / cfg["gravity"]


def bin_edges(width: float, bin_width: float) -> tuple[int, float]:
    """(number of bins, exact bin width): the nearest whole number of bins across W."""
    n = max(1, int(round(width / bin_width)))
    return n, width / n


def analysis_shape(cfg: dict[str, Any], system: str) -> tuple[int, int, int]:
    """(snapshots, x bins, c(t) lags in snapshots) of analysing one run of ``system``."""
    vib, opts = cfg["vibrate"], cfg["analysis"]
    frames = round(vib["periods"] * vib["dumps_per_period"]) + 1
    bins, _ = bin_edges(cfg["systems"][system]["W"], opts["bin_width"])
    lag = round(opts["autocorrelation_periods"] * vib["dumps_per_period"]) + 1
    return frames, bins, lag


def analysis_memory_mb(cfg: dict[str, Any], system: str) -> tuple[float, float]:
    """Estimated peak memory (MB) of analysing one run of ``system``: (its binned fields
    over every snapshot, the c(t) buffers of ``analysis.autocorrelation_periods``, which
    hold that many periods of every disk's v_x, twice, and a row per snapshot)."""
    frames, bins, lag = analysis_shape(cfg, system)
    fields = 8.0 * FIELD_COPIES * 4 * frames * bins / 1e6
    return fields, 8.0 * 2 * lag * (2 * cfg["systems"][system]["N"] + frames) / 1e6


def max_speed(params: dict[str, Any]) -> float:
    """Speed (cm/s) above which the guard halts the engine: a factor times the speed scale
    (the free-fall speed from the insertion height, or the peak plate speed if larger)."""
    fall = math.sqrt(2.0 * params["gravity"] * params["insert_height"])
    scale = max(fall, params.get("peak_plate_speed", 0.0))
    return params["guards"]["max_speed_factor"] * scale
