"""Real LAMMPS runs of a tiny pile: outputs exist, are physical and fail loudly."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from analysis.readers import read_series
from decks import stages
from decks.engine import EngineError, cpu_jiffies, steal_share
from granwave import physics
from granwave.config import load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import ENGINES, tiny_config


def _thermo(log: Path) -> np.ndarray:
    """Rows (step, time, atoms, KE, rotational KE, max speed) of a deck's thermo output."""
    text = log.read_text()
    block = text[text.index("   Step"):text.index("Loop time")].splitlines()[1:]
    return np.array([ln.split() for ln in block], dtype=float)


def test_relaxation_loses_energy_and_comes_to_rest(relaxed):
    rows = _thermo(relaxed.parent / "relax.log")
    ke = rows[:, 3] + rows[:, 4]
    peak = int(np.argmax(ke))  # the end of the free fall
    # after the fall, dissipation wins: medians over four successive windows decrease
    # (single rows may rise: small avalanches as the pile settles)
    blocks = np.array_split(ke[peak:], 4)
    medians = [float(np.median(b)) for b in blocks]
    assert all(a > b for a, b in zip(medians, medians[1:], strict=False)), medians
    assert ke[-1] < 1e-6 * ke[peak]
    # docs/model.md: the relaxed pile's typical speed is ~1e-2 cm/s (or less)
    mass = 40 * float(physics.disk_mass(0.1, 5.0)) * (1 + 0.2**2)
    assert np.sqrt(2 * ke[-1] / mass) < 1e-2
    assert rows[-1, 5] < 0.1  # and no disk is still moving fast


def test_vibrated_run_outputs(vibrated):
    summary = json.loads((vibrated / "summary.json").read_text())
    params = json.loads((vibrated / "params.json").read_text())
    assert summary["complete"] and summary["atoms"] == 40
    assert summary["engine"].startswith("LAMMPS (22 Jul 2025")
    # the host's share of the CPU over the engine run, beside its wall time (Linux)
    assert 0.0 <= summary["steal_share"] < 1.0
    s = read_series(vibrated / "series.txt")
    assert s["t"][0] == 0.0
    assert s["t"][-1] == pytest.approx(0.1)
    # the plate follows the recorded phase convention A (1 - cos 2πft)
    expected = physics.plate_position(s["t"], params["amplitude"], 10.0)
    np.testing.assert_allclose(s["y_plate"], expected, atol=1e-12)
    # no disk sinks into the plate by more than a few per cent of its radius
    assert 0 < s["plate_overlap"].max() < 0.05
    # while the plate accelerates upward (first quarter period), it carries the pile:
    # the pile's centre of mass rises with the plate to within the contact compression
    early = s["t"] < 0.02
    rise = s["com_y"][early] - s["com_y"][0]
    np.testing.assert_allclose(rise, s["y_plate"][early], atol=2e-3)
    # at t = 0 the pile rests on the plate: p = M g (radii drawn with <a²> = μ² + σ²)
    mass = 40 * float(physics.disk_mass(0.1, 5.0)) * (1 + 0.2**2)
    assert s["p"][0] == pytest.approx(mass * 981.0, rel=0.05)
    # while carried, the plate pushes M (g + a_plate): compare means over the window, which
    # averages out the pile's internal elastic ringing (10 % covers radius sampling and it)
    a_plate = params["amplitude"] * (2 * np.pi * 10.0) ** 2 * np.cos(2 * np.pi * 10.0 * s["t"])
    assert s["p"][early].mean() == pytest.approx(mass * (981.0 + a_plate[early]).mean(),
                                                 rel=0.1)

def test_disk_on_plate_rides_with_it(vibrated):
    """A disk touching the plate early in the period sits at y_plate + a (phase check)."""
    import gzip

    text = gzip.open(vibrated / "dump.lammpstrj.gz", "rt").read().split("ITEM: TIMESTEP\n")
    frame = text[2].splitlines()  # step 5000: t = T/40, plate accelerating upward
    step = int(frame[0])
    n = int(frame[2])
    atoms = np.array([ln.split() for ln in frame[8:8 + n]], dtype=float)  # id r m x y z ...
    params = json.loads((vibrated / "params.json").read_text())
    t = step * params["timestep"]
    bottom = (atoms[:, 4] - atoms[:, 1]).min()
    assert bottom == pytest.approx(float(physics.plate_position(t, params["amplitude"], 10.0)),
                                   abs=2e-3)


def test_same_seed_same_numbers(tiny_cfg, relaxed, vibrated, tmp_path):
    stages.vibrate(vibrate_params(tiny_cfg, Point("tiny", 1, 3.0, 10.0)), relaxed, tmp_path)
    assert (tmp_path / "series.txt").read_bytes() == (vibrated / "series.txt").read_bytes()


def test_blow_up_fails_loudly_and_leaves_nothing_complete(relaxed, tmp_path):
    cfg = load_config(tiny_config(guards={"max_speed_factor": 1.01}))
    params = vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))
    # the guard trips as soon as any disk exceeds 1.01 × the speed scale: force it by
    # shaking at Γ = 3 with a guard set below the speed the plate itself reaches
    params["guards"]["max_speed_factor"] = 0.05
    with pytest.raises(EngineError, match="engine log: .*log.lammps") as err:
        stages.vibrate(params, relaxed, tmp_path)
    assert "Fix halt" in str(err.value) or "halt" in str(err.value).lower()
    assert not (tmp_path / "summary.json").exists()
    assert not (tmp_path / "series.txt").exists()
    assert (tmp_path / "series.part.incomplete").exists()


def test_bad_restart_fails_loudly(tiny_cfg, tmp_path):
    bogus = tmp_path / "missing.restart"
    with pytest.raises(EngineError, match="engine log"):
        stages.vibrate(vibrate_params(tiny_cfg, Point("tiny", 1, 3.0, 10.0)), bogus,
                       tmp_path / "run")
    assert not (tmp_path / "run" / "summary.json").exists()


def test_sunk_disk_and_blow_up_are_detected(tiny_cfg):
    params = vibrate_params(tiny_cfg, Point("tiny", 1, 3.0, 10.0))
    series = np.zeros((3, len(stages.SERIES_COLUMNS)))
    series[1, stages.SERIES_COLUMNS.index("ke")] = 1e12
    with pytest.raises(EngineError, match="kinetic-energy blow-up"):
        stages.check_series(series, params, "log")
    series[1, stages.SERIES_COLUMNS.index("ke")] = 1.0
    series[1, stages.SERIES_COLUMNS.index("plate_overlap")] = 0.8
    with pytest.raises(EngineError, match="overlaps the plate"):
        stages.check_series(series, params, "log")
    series[1, stages.SERIES_COLUMNS.index("plate_overlap")] = 0.0
    series[1, 3] = np.nan
    with pytest.raises(EngineError, match="non-finite"):
        stages.check_series(series, params, "log")


@pytest.mark.parametrize("engine", ENGINES)
def test_paths_with_spaces(tmp_path, engine):
    cfg = load_config(tiny_config(engine={"name": engine}, relax={"steps": 200000},
                                  vibrate={"periods": 0.1}))
    d = tmp_path / "my runs" / "pile one"
    d.mkdir(parents=True)
    params = relax_params(cfg, "tiny", 1)
    stages.pack(params, d / "pack.data", d / "pack.json")
    stages.relax(params, d / "pack.data", d / "relax")
    run = tmp_path / "my runs" / "G 3"
    stages.vibrate(vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0)),
                   d / "relax" / "relax.restart", run)
    assert json.loads((run / "summary.json").read_text())["complete"]


def test_steal_share_from_two_readings():
    before = [100, 0, 20, 500, 0, 0, 0, 30]
    after = [160, 0, 30, 600, 0, 0, 0, 70]   # 40 of 210 jiffies stolen
    assert steal_share(before, after) == pytest.approx(40 / 210)
    assert steal_share(None, after) is None and steal_share(before, before) is None
    now = cpu_jiffies()
    assert now is not None and len(now) == 8   # the test machines run Linux
