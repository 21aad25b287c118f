"""A vibrated run killed mid-way resumes from its last checkpoint (real engine, real kill)."""

from __future__ import annotations

import gzip
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from analysis.readers import iter_frames, read_series
from decks import stages
from granwave.config import ConfigError, load_config
from granwave.plan import Point, vibrate_params
from tests.conftest import ROOT, tiny_config

RUNNER = """
import json, sys
from pathlib import Path
from decks import stages
params = json.loads(Path(sys.argv[1]).read_text())
stages.vibrate(params, Path(sys.argv[2]), Path(sys.argv[3]))
"""


def _params(periods=4.0):
    cfg = load_config(tiny_config(vibrate={"periods": periods, "checkpoint_periods": 0.5}))
    return vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))


def test_checkpointing_config():
    params = _params()
    assert params["checkpoint_every"] == 100_000
    assert params["engine"]["frame"] == "plate"  # auto: a restarted wiggle restarts its phase
    with pytest.raises(ConfigError, match="cannot be checkpointed"):
        load_config(tiny_config(vibrate={"checkpoint_periods": 1}, engine={"frame": "lab"}))
    with pytest.raises(ConfigError, match="checkpoints need the lammps engine"):
        load_config(tiny_config(vibrate={"checkpoint_periods": 1},
                                engine={"name": "liggghts"}))


def test_killed_run_resumes_from_its_last_checkpoint(relaxed, tmp_path):
    params = _params()
    run = tmp_path / "run"
    (tmp_path / "params.json").write_text(json.dumps(params))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", RUNNER, str(tmp_path / "params.json"),
                             str(relaxed), str(run)], env=env, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not any(
            int(p.suffix[1:]) >= 300_000 for p in run.glob("checkpoint.[0-9]*")):
        assert proc.poll() is None, "the run ended before it could be killed"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the stage and its engine, mid-run
    proc.wait()
    # nothing looks complete
    for name in ("series.txt", "dump.lammpstrj.gz", "summary.json"):
        assert not (run / name).exists(), name
    last = max(int(p.suffix[1:]) for p in run.glob("checkpoint.[0-9]*"))
    assert (run / "series.part").exists()

    summary = stages.vibrate(params, relaxed, run)  # what --rerun-incomplete does
    assert summary["complete"] and summary["resumed_from_step"] == last
    assert summary["steps"] == params["steps"] - last
    assert "resumed from a checkpoint" in (run / "vibrate.lmp").read_text()
    assert not list(run.glob("checkpoint.*[0-9]"))  # cleaned up once complete

    s = read_series(run / "series.txt")
    every = params["series_every"]
    np.testing.assert_array_equal(s["step"], np.arange(0, params["steps"] + 1, every))
    frames = [f.step for f in iter_frames(run / "dump.lammpstrj.gz")]
    assert frames == list(range(0, params["steps"] + 1, params["dump_every"]))

    # the same run without interruption, twice: the engine is deterministic on one rank,
    # so the rerun agrees with it row by row up to a horizon (here: the whole run)
    ref, rerun = tmp_path / "ref", tmp_path / "rerun"
    stages.vibrate(params, relaxed, ref)
    stages.vibrate(params, relaxed, rerun)
    r, r2 = read_series(ref / "series.txt"), read_series(rerun / "series.txt")
    columns = ("t", "y_plate", "com_y", "U")
    differs = np.zeros(len(r["t"]), bool)
    for name in columns:
        differs |= r[name] != r2[name]
    horizon = int(np.argmax(differs)) if differs.any() else len(r["t"])
    start = int(np.searchsorted(s["step"], last))
    # the resumed run continues the same trajectory: equal before the checkpoint, and
    # after it to the series' 10 digits for half a period (measured here: bitwise for
    # 1.1 periods, until the restart's rebuilt neighbour lists change the summation order
    # and chaos amplifies it), within the rerun's horizon. A restarted plate-frame gravity
    # phase (a π shift at 1.5 periods) moves com_y by 7e-6 cm in the first row after it.
    window = int(0.5 * params["steps_per_period"] / every)
    end = start + window
    assert horizon >= end, f"the uninterrupted run's own rerun differs from row {horizon}"
    for name in columns:
        np.testing.assert_array_equal(s[name][:start], r[name][:start], err_msg=name)
        np.testing.assert_allclose(s[name][start:end], r[name][start:end], rtol=1e-8,
                                   atol=1e-12, err_msg=f"{name} after the checkpoint")
    # beyond, the trajectories part (chaos) but keep the same statistics
    assert s["U"][end:].mean() == pytest.approx(r["U"][end:].mean(), rel=0.3)
    with gzip.open(run / "dump.lammpstrj.gz", "rt") as fh:
        assert fh.read().count("ITEM: TIMESTEP") == len(frames)


def test_ctrl_c_after_the_engine_leaves_nothing_looking_complete(relaxed, tmp_path,
                                                                 monkeypatch):
    """A Ctrl-C in the moment between the engine's end and the summary is an interruption."""
    cfg = load_config(tiny_config(vibrate={"periods": 1.0}))
    params = vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))

    def ctrl_c(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(stages, "check_series", ctrl_c)
    with pytest.raises(stages.EngineInterrupted, match="interrupted") as caught:
        stages.vibrate(params, relaxed, tmp_path)
    assert "engine log: " in str(caught.value)
    for name in ("series.txt", "dump.lammpstrj.gz", "final.restart", "summary.json"):
        assert not (tmp_path / name).exists(), name
    assert (tmp_path / "series.part.incomplete").exists()
