"""The observable registry: adding an observable is one class plus one line, and the
pipeline's outputs are derived from what the observables declare."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from analysis.observables import OBSERVABLES, Observable, Result
from analysis.pipeline import RUN_OUTPUTS, analyse_run, run_outputs
from granwave import formats
from tests.test_pipeline import BINS, OPTS, plant_run


class SteadyFrames(Observable):
    """A tiny observable with a per-frame step: each steady snapshot's step and number of
    disks (``steady_frames.csv``), how many there are and the mean U / v0 over the steady
    window."""

    files = ("steady_frames.csv",)

    def prepare(self, params, opts):
        self.rows = []
        return lambda fr, fields: self.rows.append((fr.step, fr.x.size))

    def conclude(self, ctx):
        table = pd.DataFrame(self.rows, columns=["step", "disks"])[ctx.in_steady]
        return Result({"steady_frames.csv": table},
                      {"n_steady_frames": len(table),
                       "steady_U_mean": float(ctx.u[ctx.t >= ctx.start_t].mean())})


WITH_IT = OBSERVABLES + (SteadyFrames,)  # the one line that registers it


@pytest.fixture(scope="module")
def planted(tmp_path_factory) -> Path:
    return plant_run(tmp_path_factory.mktemp("planted_run"))


@pytest.fixture(scope="module")
def plain(planted, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("plain")
    analyse_run(planted, OPTS, out_dir=out)
    return out


def test_run_outputs_are_the_declared_files():
    assert RUN_OUTPUTS == run_outputs(OBSERVABLES)
    assert set(RUN_OUTPUTS) == {formats.OBSERVABLES, formats.U_P, formats.U_A, formats.C_T,
                                formats.FIELDS, formats.R_TABLE, formats.R_DELAY,
                                formats.FLIGHTS, formats.REVERSAL, formats.IMPACT}
    assert RUN_OUTPUTS[0] == formats.OBSERVABLES  # the Snakefile's output[0]
    assert run_outputs(WITH_IT) == (*RUN_OUTPUTS, "steady_frames.csv")


def test_analyse_run_writes_exactly_run_outputs(plain):
    assert sorted(p.name for p in plain.iterdir()) == sorted(RUN_OUTPUTS)


def test_an_added_observable_writes_its_file_and_scalars(planted, plain, tmp_path):
    obs = analyse_run(planted, OPTS, out_dir=tmp_path, observables=WITH_IT)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(run_outputs(WITH_IT))
    # its per-frame step saw every analysed snapshot: 71 steady ones from 1 T on
    table = pd.read_csv(tmp_path / "steady_frames.csv")
    assert len(table) == obs["n_steady_frames"] == obs["n_steady_snapshots"] == 71
    assert set(table["disks"]) == {BINS * 4} and table["step"].iloc[0] == 10_000
    u_p = pd.read_csv(tmp_path / formats.U_P)
    steady = u_p["t_over_T"] >= obs["transient_over_T"]
    assert obs["steady_U_mean"] == pytest.approx(u_p.loc[steady, "U"].mean(), rel=1e-9)
    written = json.loads((tmp_path / formats.OBSERVABLES).read_text())
    assert {"n_steady_frames", "steady_U_mean"} <= set(written)
    # and the others' files are untouched by it
    assert {k: v for k, v in written.items() if k not in ("n_steady_frames",
                                                          "steady_U_mean")} == json.loads(
        (plain / formats.OBSERVABLES).read_text())
    for name in RUN_OUTPUTS[1:]:
        assert (tmp_path / name).read_bytes() == (plain / name).read_bytes(), name


class Clash(Observable):
    def conclude(self, ctx):
        return Result({}, {"n_collisions": -1})


class Undeclared(Observable):
    def conclude(self, ctx):
        return Result({"extra.csv": pd.DataFrame({"a": [1]})}, {})


def test_registry_errors(planted, tmp_path):
    with pytest.raises(ValueError, match="more than one observable"):
        run_outputs(OBSERVABLES + (next(o for o in OBSERVABLES[::-1] if o.files),))
    with pytest.raises(ValueError, match="own file"):
        run_outputs((type("J", (Observable,), {"files": (formats.OBSERVABLES,)}),))
    with pytest.raises(ValueError, match="no writer"):
        run_outputs((type("X", (Observable,), {"files": ("a.xlsx",)}),))
    with pytest.raises(ValueError, match="another observable returned"):
        analyse_run(planted, OPTS, out_dir=tmp_path, observables=OBSERVABLES + (Clash,))
    with pytest.raises(ValueError, match="declares"):
        analyse_run(planted, OPTS, out_dir=tmp_path, observables=(Undeclared,))
