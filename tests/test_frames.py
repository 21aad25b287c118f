"""The lab frame (wiggling plate) and the plate frame (oscillating gravity) are the same
physics: LAMMPS runs in both agree once the analysis adds the plate back."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.frames import frame_to_lab, series_to_lab
from analysis.readers import iter_frames, read_series
from decks import stages
from granwave.config import load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import tiny_config


def _both_frames(cfg_raw, relaxed_restart, tmp_path, gamma):
    out = {}
    for frame in ("lab", "plate"):
        raw = {**cfg_raw, "engine": {"frame": frame}}
        cfg = load_config(raw)
        params = vibrate_params(cfg, Point("tiny", 1, gamma, 10.0))
        run = tmp_path / frame
        restart = relaxed_restart(cfg) if callable(relaxed_restart) else relaxed_restart
        stages.vibrate(params, restart, run)
        out[frame] = (params, run)
    return out


def test_single_disk_agrees_in_both_frames(tmp_path):
    raw = tiny_config()
    raw["systems"]["tiny"].update(N=1, W=1.0)
    raw["particles"] = {"radius_std": 0.0}
    raw["vibrate"] = {"periods": 5.0}
    raw["relax"] = {"steps": 100000}

    def relax(cfg):
        d = tmp_path / "pile"
        if not (d / "relax" / "relax.restart").exists():
            d.mkdir(exist_ok=True)
            params = relax_params(cfg, "tiny", 1)
            stages.pack(params, d / "pack.data", d / "pack.json")
            stages.relax(params, d / "pack.data", d / "relax")
        return d / "relax" / "relax.restart"

    runs = _both_frames(raw, relax, tmp_path, 3.0)
    lab = series_to_lab(read_series(runs["lab"][1] / "series.txt"), runs["lab"][0])
    plate = series_to_lab(read_series(runs["plate"][1] / "series.txt"), runs["plate"][0])
    # five periods of flights and landings: the trajectories coincide to 1e-4 cm
    # (the two integrate the same equations with O(dt²) differences at each impact)
    np.testing.assert_allclose(plate["com_y"], lab["com_y"], atol=1e-4)
    # during a 5e-4 s impact v_y changes at ~2e5 cm/s²: a contact that starts a step or two
    # apart in the two frames shifts the sampled speed by up to ~0.5 cm/s, 1 % of its peak
    np.testing.assert_allclose(plate["Vy"], lab["Vy"], atol=0.01 * np.abs(lab["Vy"]).max())
    np.testing.assert_allclose(plate["p"], lab["p"], atol=0.02 * lab["p"].max())


def test_pile_agrees_in_both_frames_before_chaos(tiny_cfg, relaxed, tmp_path):
    raw = tiny_config()
    runs = _both_frames(raw, relaxed, tmp_path, 3.0)
    lab_p, plate_p = runs["lab"][0], runs["plate"][0]
    lab = series_to_lab(read_series(runs["lab"][1] / "series.txt"), lab_p)
    plate = series_to_lab(read_series(runs["plate"][1] / "series.txt"), plate_p)
    # while the plate carries the pile (first quarter period) nothing is chaotic yet
    early = lab["t"] < 0.025
    np.testing.assert_allclose(plate["com_y"][early], lab["com_y"][early], atol=1e-5)
    np.testing.assert_allclose(plate["p"][early], lab["p"][early],
                               rtol=1e-3, atol=1e-3 * lab["p"].max())
    # snapshots too, through the one lab-frame transform
    a = [frame_to_lab(f, lab_p) for f in iter_frames(runs["lab"][1] / "dump.lammpstrj.gz")]
    b = [frame_to_lab(f, plate_p) for f in iter_frames(runs["plate"][1] / "dump.lammpstrj.gz")]
    for fa, fb in zip(a[:8], b[:8], strict=True):
        np.testing.assert_allclose(fb.y, fa.y, atol=1e-5)
        np.testing.assert_allclose(fb.vy, fa.vy, atol=1e-3)
    # over the whole period (chaotic after the landing) the mean horizontal speed agrees
    # statistically: the same to 30 % (U fluctuates by more than that between collisions)
    assert plate["U"].mean() == pytest.approx(lab["U"].mean(), rel=0.3)
