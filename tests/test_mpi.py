"""MPI inside a job: LAMMPS on 2 ranks (the wheel's MPICH) agrees with 1 rank."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.readers import read_series
from decks import stages
from granwave.config import load_config
from granwave.plan import Point, vibrate_params
from tests.conftest import tiny_config


def test_two_ranks_agree_with_one(relaxed, vibrated, tmp_path):
    cfg = load_config(tiny_config(engine={"mpi_ranks": 2}))
    stages.vibrate(vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0)), relaxed, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] and summary["atoms"] == 40
    assert "on 2 procs" in (tmp_path / "log.lammps").read_text()
    one = read_series(vibrated / "series.txt")
    two = read_series(tmp_path / "series.txt")
    # while the plate carries the pile the two start from the same state and differ only
    # by the order of floating-point sums across ranks; the dense pile amplifies that
    # (measured 2.5e-6 cm by T/4), so 1e-5 cm, 1e-4 of a radius
    early = one["t"] < 0.025
    np.testing.assert_allclose(two["com_y"][early], one["com_y"][early], atol=1e-5)
    # contact forces are k_n × overlap: 2.5e-6 cm of difference is ~25 dyn a contact,
    # 0.4 % of p measured, so 1 %
    np.testing.assert_allclose(two["p"][early], one["p"][early], rtol=1e-2)
    # over the period (chaotic after the landing) the mean horizontal speed agrees
    # statistically: to 30 %, less than U's own variation between collisions
    assert two["U"].mean() == pytest.approx(one["U"].mean(), rel=0.3)
