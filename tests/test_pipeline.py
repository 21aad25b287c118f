"""analyse_run on a planted run directory (params.json, series.txt, dump in the engine's
formats) whose observables are known exactly."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.pipeline import analyse_run
from decks.stages import SERIES_COLUMNS

PERIOD, TIMESTEP, SPP = 0.1, 1e-5, 10_000
SERIES_EVERY, DUMP_EVERY, PERIODS = 10, 1000, 8
WIDTH, BINS, G = 8.0, 16, 981.0
V0 = 30.0  # peak plate speed (cm/s)
PEAK, U_PEAK, FOOT = 3500, 3600, 3300  # steps within each period: force peak, U peak, foot
TAU0 = 0.01  # planted decay time of U (s)
K = 2 * np.pi / WIDTH * 2
XC = (np.arange(BINS) + 0.5) * WIDTH / BINS
MASS_BOTTOM, MASS_TOP = 2.0, 1.0  # unequal: the landing layer is the heavier one
VY_BOTTOM, VY_TOP = -40.0, 120.0  # the top layer is thrown up, the bottom one lands

#: V_x(x) and h(x) − mean planted at each snapshot phase (steps within the period): t_b is
#: the snapshot at 3000 (before the foot at 3300), t_a the one at 4000 (after the U peak).
PATTERNS = {
    1000: (np.cos(2 * K * XC), np.sin(K * XC + np.pi / 3)),   # t_b − 2: r_h = 0.5
    2000: (np.cos(2 * K * XC), -np.sin(K * XC)),             # t_b − 1: r_h = −1
    3000: (np.cos(K * XC), np.sin(K * XC)),                  # t_b
    4000: (np.sin(K * XC), -np.cos(K * XC)),                 # t_a: r_h = +1, swapped −1
    5000: (np.sin(K * XC + 2 * np.pi / 3), np.cos(3 * K * XC)),  # t_a + 1: r_h = −0.5
    6000: (-np.sin(K * XC), np.cos(3 * K * XC)),             # t_a + 2: r_h = −1
}
OTHER = (np.cos(2 * K * XC), np.cos(3 * K * XC))


def _series() -> np.ndarray:
    step = np.arange(0, PERIODS * SPP + 1, SERIES_EVERY)
    t = step * TIMESTEP
    phase = step % SPP
    weight = G * BINS * 4 * (MASS_BOTTOM + MASS_TOP) / 2  # 2 + 2 disks per bin
    # force: zero in flight, a linear rise from the foot to 20 M g at the peak, then back
    p = np.interp(phase, [0, FOOT, PEAK, 3700, SPP], [0, 0, 20 * weight, 0, 0])
    p[step < SPP] = np.where(step[step < SPP] < 500, weight, 0.0)  # resting, then no landing
    p[(step >= 300) & (step <= 320)] = 6 * weight  # the plate pushing the pile at rest
    # U: floor 0.2 v0, a steep rise at 3550, the peak v0 at 3600, exp decay to the next foot
    since = (phase - U_PEAK) * TIMESTEP
    floor = 0.2
    u = np.where(phase >= U_PEAK, floor + (1 - floor) * np.exp(-since / TAU0),
                 floor + (1 - floor) * np.exp(-(since + PERIOD) / TAU0))
    rise = (phase >= 3500) & (phase < U_PEAK)
    u[rise] = np.interp(phase[rise], [3500, 3540, 3560, U_PEAK], [0.21, 0.3, 0.9, 1.0])
    v_plate = 25.0 * np.sin(2 * np.pi * t / PERIOD)
    cols = {"step": step, "t": t, "U": u * V0, "Vy": 0 * t, "p": p, "y_plate": 0 * t,
            "v_plate": v_plate, "com_x": 0 * t + 4, "com_y": 0 * t + 2, "ke": 0 * t,
            "erot": 0 * t, "plate_overlap": 0 * t}
    return np.column_stack([cols[c] for c in SERIES_COLUMNS])


def _frame(step: int, patterns: dict[int, tuple[np.ndarray, np.ndarray]]) -> str:
    vx, h = patterns.get(step % SPP, OTHER)
    rows, ident = [], 1
    for b in range(BINS):
        for layer, (mass, vy, y0) in enumerate(((MASS_BOTTOM, VY_BOTTOM, 1.0),
                                                (MASS_TOP, VY_TOP, 3.0))):
            for j in range(2):
                x = XC[b] + (j - 0.5) * 0.1
                # the top layer's V_x pattern is the bottom's: fields are mass-weighted,
                # plain means of these differ by the mass ratio only where vx differs
                v = vx[b] * (1.0 if layer == 0 else 0.5)
                rows.append(f"{ident} 0.1 {mass} {x} {y0 + 0.1 * h[b]} 0 {v} {vy} 0")
                ident += 1
    return dump_frame(step, rows)


def dump_frame(step: int, rows: list[str], width: float = WIDTH) -> str:
    """One frame of a planted dump: its header and ``rows`` ("id radius mass x y z vx vy
    vz", cm, g, cm/s) in a box ``width`` cm wide."""
    head = ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(len(rows)),
            "ITEM: BOX BOUNDS pp fm pp", f"0 {width}", "-0.3 10", "-0.5 0.5",
            "ITEM: ATOMS id radius mass x y z vx vy vz"]
    return "\n".join(head + rows) + "\n"


def plant_run(d: Path, patterns: dict[int, tuple[np.ndarray, np.ndarray]] | None = None,
              ) -> Path:
    """Write the planted run (params.json, series.txt, the dump) into the folder ``d``;
    ``patterns`` (default :data:`PATTERNS`): V_x and h − mean per phase in the period."""
    patterns = PATTERNS if patterns is None else patterns
    frames = (_frame(step, patterns) for step in range(0, PERIODS * SPP + 1, DUMP_EVERY))
    return write_planted_run(d, _series(), frames, BINS * 4)


def write_planted_run(d: Path, series: np.ndarray, frames, atoms: int,
                      dump_every: int = DUMP_EVERY) -> Path:
    """Write a planted run into the folder ``d``: params.json (the planted scene: Γ = 3,
    T = 0.1 s, W = 8 cm, lab frame), series.txt (``series``, rows of SERIES_COLUMNS) and
    the dump (``frames``, each frame's text)."""
    params = {"Gamma": 3.0, "f": 1 / PERIOD, "W": WIDTH, "N": atoms, "system": "main",
              "seed": 1, "peak_plate_speed": V0, "dump_every": dump_every,
              "steps_per_period": SPP, "timestep": TIMESTEP, "gravity": G,
              "engine": {"frame": "lab"}, "particles": {"radius_mean": 0.1}}
    (d / "params.json").write_text(json.dumps(params))
    np.savetxt(d / "series.txt", series, header=" ".join(SERIES_COLUMNS))
    with gzip.open(d / "dump.lammpstrj.gz", "wt") as fh:
        fh.writelines(frames)
    return d


@pytest.fixture(scope="module")
def planted(tmp_path_factory) -> Path:
    return plant_run(tmp_path_factory.mktemp("planted_run"))


OPTS = {"bin_width": WIDTH / BINS, "transient": 1, "min_steady_periods": 3, "n_collisions": 3,
        "correlation_max_gamma": 4.0, "autocorrelation_periods": 1,
        "autocorrelation_origins": "all", "wave_min_amplitude": 0.05,
        "surface_quantile": 0.9}


@pytest.fixture(scope="module")
def obs(planted):
    return analyse_run(planted, OPTS)


def test_landings_skip_the_push_at_rest_and_start_at_the_foot(obs, planted):
    # force peaks at 3500 + k SPP from k = 1 on and the push at rest (step 300), which had
    # no flight before it and is not a landing
    assert obs["n_landings"] == PERIODS - 1
    # steady: start ≥ 1 T and a next landing to end the U_a segment → 6 of them
    assert obs["n_collisions"] == PERIODS - 2
    assert obs["transient_over_T"] == 1 and obs["steady_reason"] == ""


def test_r_table_values_and_their_shifts(obs, planted):
    assert obs["n_correlation_collisions"] == PERIODS - 2
    assert obs["r_h"] == pytest.approx(1.0)      # V_x(t_a) against h(t_b)
    assert obs["r_Vx"] == pytest.approx(0.0, abs=1e-9)
    assert obs["r_h_b1"] == pytest.approx(-1.0)  # t_b one snapshot earlier
    assert obs["r_h_b2"] == pytest.approx(0.5)
    assert obs["r_h_a1"] == pytest.approx(-0.5)  # t_a one snapshot later
    assert obs["r_h_a2"] == pytest.approx(-1.0)
    assert obs["r_dh"] == pytest.approx(0.0, abs=1e-9)  # ∂x sin ⟂ sin
    table = pd.read_csv(planted / "r_table.csv")
    assert set(table["n_collisions"]) == {PERIODS - 2}


def test_collision_velocity_is_the_landing_layers(obs):
    # layer's v_y at the snapshot 3000, free fall to the foot at 3300, against the plate
    t_start = (SPP + FOOT) * TIMESTEP
    v_land = VY_BOTTOM - G * (FOOT - 3000) * TIMESTEP
    v_plate = 25.0 * np.sin(2 * np.pi * t_start / PERIOD)
    assert obs["collision_velocity"] == pytest.approx((v_plate - v_land) / V0, rel=1e-6)


def test_decay_times_of_the_planted_exponential(obs, planted):
    # U/U_peak = 0.2 + 0.8 exp(−t/τ0): falls to 1/2 at τ0 ln(8/3)
    assert obs["tau"] == pytest.approx(TAU0 * np.log(8 / 3), rel=2e-3)
    # above the floor U_end (just before the next foot), the half-life is about τ0 ln 2
    span = (SPP + FOOT - U_PEAK) * TIMESTEP
    end = np.exp(-span / TAU0)
    expect = -TAU0 * np.log(0.5 + 0.5 * end)
    assert obs["tau_floor_over_T"] * PERIOD == pytest.approx(expect, rel=2e-3)
    u_a = pd.read_csv(planted / "U_a.csv")
    # segments run from the U peak to the next landing's start, all the same length here
    assert len(u_a) == (SPP + FOOT - U_PEAK) // SERIES_EVERY
    assert set(u_a["n_segments"]) == {PERIODS - 2}


def test_rise_lag_is_the_planted_one(obs):
    # steepest rise of U at 3550, force peak at 3500
    assert obs["rise_lag_median_over_T"] == pytest.approx(50 / SPP, abs=SERIES_EVERY / SPP)


def test_too_short_run_gives_nan_and_a_reason(planted, tmp_path):
    obs = analyse_run(planted, {**OPTS, "transient": "auto", "min_steady_periods": 5},
                      out_dir=tmp_path)  # 8 periods < 2 × 5
    assert obs["steady_reason"].startswith("too short")
    assert np.isnan(obs["peak_U"]) and np.isnan(obs["r_h"]) and obs["n_collisions"] == 0
    cut = analyse_run(planted, OPTS, until_periods=3.5, out_dir=tmp_path)
    assert cut["analysed_periods"] == pytest.approx(3.5)
    assert cut["steady_reason"].startswith("too short")


def test_autocorrelation_with_and_without_the_bin_means(obs, planted):
    # bottom disks (mass 2) carry v, top ones (mass 1) v/2 in every bin: the bin's mass-
    # weighted V_x is 5v/6, so the disks keep v/6 and −v/3; every planted pattern has
    # mean square 1/2 over the bins
    assert obs["c0"] == pytest.approx(0.5 * (1 + 0.25) / 2 / V0**2)
    assert obs["c_fluct0"] == pytest.approx(0.5 * (1 / 36 + 1 / 9) / 2 / V0**2)
    c = pd.read_csv(planted / "c_t.csv")
    # origins: every steady snapshot (7 periods × 10) and the strobe ones (one per period)
    assert c["n_origins"].iloc[0] == 71 and c["n_origins_strobe"].iloc[0] == 8
