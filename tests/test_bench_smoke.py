"""Every benchmark in smoke mode, through the entry point a user runs (issue 21, item 7).

``bench/run_all --smoke DIR`` runs each script of its list as ``python bench/<name>.py
--smoke --out DIR`` (tiny sizes, the benchmark's own code path), once for this module;
fast_vs_default and reanalyse_profile, which need a finished profile, run through their
``main(argv)`` on a tiny one built here the way the Snakefile builds it. Each test checks
its script's exit status and that its tables have the expected columns and finite numbers,
so a change that breaks a benchmark fails here instead of rotting until the next
measurement. The smoke numbers themselves mean nothing.

The full sizes are checked too, without the engine: every benchmark's configs at its
measured sizes must pass the config's guards (the smoke sizes cannot show that a new guard
refuses a measured run).
"""

from __future__ import annotations

import importlib
import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis import pipeline, sweep
from bench import (
    analysis_ab,
    analysis_speed,
    bifurcation,
    contact_rate,
    convergence,
    cross_engine,
    dt_vs_seeds,
    engine,
    engine_options,
    engine_workload,
    exact_ball,
    fast_vs_default,
    job_overhead,
    landings,
    model_variants,
    multistability,
    profile_time,
    reanalyse_profile,
    savings,
    scaling,
    table_diff,
    timestep,
    tube,
    waves_runs,
    waves_validation,
)
from decks import stages
from granwave import formats
from granwave.config import load_config
from granwave.plan import points, relax_params, vibrate_params
from granwave.runs import pile_dir, run_dir
from granwave.scene import FRONT_PATH
from tests.conftest import ROOT

BENCH = ROOT / "bench"
RESULTS = BENCH / "results"
HAS_LIGGGHTS = shutil.which("liggghts") is not None
#: bench/run_all's steps (its status labels), in order.
RUN_ALL = ("engine", "analysis_speed", "savings", "bifurcation", "timestep", "cross_engine",
           "scaling", "tube", "model_variants", "convergence_simulate", "convergence_analyse",
           "waves_runs")
#: Steps that run LIGGGHTS.
ON_LIGGGHTS = ("engine", "cross_engine")
#: Scripts tested through main(argv) on the tiny profile, not through run_all.
ON_A_PROFILE = ("fast_vs_default", "reanalyse_profile", "profile_time")
#: Scripts that read a finished profile and whose --smoke plants their own input: tested
#: through main(argv).
PLANTED = ("multistability", "waves_validation", "landings", "dt_vs_seeds", "table_diff")
#: Scripts that measure the repository itself (no engine): tested through main(argv).
ON_THE_REPO = ("job_overhead", "exact_ball")
#: Engine benchmarks tested through main(argv), not in bench/run_all.
DIRECT = ("engine_options", "contact_rate", "engine_workload", "analysis_ab")
#: Scripts without a smoke mode: only imported here. slurm_single_node needs root, installs
#: Debian packages and starts the SLURM, munge and MariaDB daemons (about 12 min a run).
NO_SMOKE: tuple[str, ...] = ("slurm_single_node",)
#: Helper modules (no entry point): imported here, used by the scripts above.
HELPERS = ("common", "legacy_waves", "mda_reader")
#: The stems of the measured results the smoke scripts could write.
MEASURED = ("engine", "engine_instructions", "analysis_speed", "savings", "bifurcation",
            "bifurcation_gamma", "timestep", "timestep_front", "cross_engine", "scaling",
            "tube", "convergence", "convergence_runs", "fast_vs_default", "model_variants",
            "model_variants_runs", "job_overhead", "engine_options", "contact_rate",
            "contact_rate_phase", "engine_workload", "engine_workload_runs",
            "engine_workload_dt", "engine_workload_dt_runs", "dt_vs_seeds", "exact_ball",
            "analysis_ab")
#: The tiny profile: one 30-disk pile, Γ = 2 and 3, 6 periods at dt = 2e-6 s.
PROFILE = {
    "accuracy": 0.02, "seeds": [1],
    "systems": {"main": {"W": 2.0, "N": 30, "Gamma": [2.0, 3.0], "f": [10.0]}},
    "relax": {"steps": 100_000}, "vibrate": {"periods": 6},
    "analysis": {"transient": 1, "min_steady_periods": 1, "n_collisions": 3},
    "figures": {"system": "main", "U_t_gammas": [2.0, 3.0], "periods_shown": 6,
                "spacetime_gamma": 3.0, "U_a_gammas": [2.0, 3.0], "c_t_gammas": [2.0, 3.0]},
}


@dataclass(frozen=True)
class Smoke:
    """One ``bench/run_all --smoke`` invocation: its folder, output and step statuses."""

    out: Path
    proc: subprocess.CompletedProcess
    status: dict[str, int]

    def ran(self, label: str) -> None:
        """Assert that run_all's step ``label`` exited 0; the failure shows its log."""
        if label in ON_LIGGGHTS and not HAS_LIGGGHTS:
            pytest.skip("LIGGGHTS binary not found (apt-get install -y liggghts)")
        log = self.out / "out" / "logs" / f"{label}.log"
        tail = log.read_text(errors="replace")[-4000:] if log.exists() else self.proc.stderr
        assert self.status.get(label) == 0, f"bench step {label} failed:\n{tail}"

    def table(self, name: str, columns: set[str]) -> pd.DataFrame:
        """:func:`read_table` of this run's folder."""
        return read_table(self.out, name, columns)


def read_table(out: Path, name: str, columns: set[str]) -> pd.DataFrame:
    """``<out>/<name>.csv``, checked to have rows and at least ``columns``, with its .json
    (the same rows, the machine) and .md (a titled summary) beside it."""
    table = pd.read_csv(out / f"{name}.csv")
    assert len(table), name
    assert columns <= set(table.columns), columns - set(table.columns)
    record = json.loads((out / f"{name}.json").read_text())
    assert len(record["rows"]) == len(table) and "machine" in record
    assert (out / f"{name}.md").read_text().startswith("# ")
    return table


def finite(values: object) -> bool:
    """Whether ``values`` (a column, a row's cells, a number) are all finite numbers."""
    arr = np.asarray(values, dtype=float)
    return arr.size > 0 and bool(np.isfinite(arr).all())


def _stamps() -> dict[str, int]:
    """The modification times of the measured results and the timestep front."""
    files = [p for p in RESULTS.iterdir() if p.name.split(".")[0] in MEASURED]
    return {str(p): p.stat().st_mtime_ns for p in [*files, FRONT_PATH]}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory) -> Smoke:
    out = tmp_path_factory.mktemp("bench_smoke")
    before = _stamps()
    proc = subprocess.run([str(BENCH / "run_all"), "--smoke", str(out)], cwd=ROOT,
                          env={**os.environ, "PYTHON": sys.executable}, capture_output=True,
                          text=True, timeout=1200, check=False)
    assert _stamps() == before, "a smoke run wrote into bench/results or the package data"
    lines = (out / "out" / "logs" / "status").read_text().split("\n")
    status = {w[0]: int(w[1]) for w in (line.split() for line in lines) if w}
    return Smoke(out, proc, status)


@pytest.fixture(scope="module")
def profile(tmp_path_factory) -> Path:
    """A tiny finished profile (its folder: config.yaml, results/), built by the stages the
    Snakefile calls, in its order."""
    work = tmp_path_factory.mktemp("tiny_profile")
    (work / "config.yaml").write_text(yaml.safe_dump(PROFILE))
    cfg = load_config(PROFILE)
    results = work / "results"
    pts = points(cfg)
    for system, seed in sorted({(pt.system, pt.seed) for pt in pts}):
        pile = pile_dir(results, system, seed)
        pile.mkdir(parents=True)
        params = relax_params(cfg, system, seed)
        stages.pack(params, pile / formats.PACK_DATA, pile / formats.PACK_META)
        stages.relax(params, pile / formats.PACK_DATA, pile / formats.RELAX_DIR)
    observables = []
    for pt in pts:
        run = run_dir(results, pt.system, pt.seed, pt.key)
        restart = pile_dir(results, pt.system, pt.seed) / formats.RELAX_DIR
        stages.vibrate(vibrate_params(cfg, pt), restart / formats.RELAX_RESTART, run)
        pipeline.analyse_run(run, cfg["analysis"])
        observables.append(run / formats.OBSERVABLES)
    sweep.aggregate(observables, *[results / t for t in reanalyse_profile.TABLES])
    return work


# ---------------------------------------------------------------- coverage


def _scripts() -> set[str]:
    """The bench modules a user runs (those with a ``__main__`` block)."""
    return {p.stem for p in BENCH.glob("*.py") if '__name__ == "__main__"' in p.read_text()}


def test_every_benchmark_script_has_a_smoke_test():
    """A new bench script without a smoke test (or a renamed one) fails here."""
    tested = {label.split("_simulate")[0].split("_analyse")[0] for label in RUN_ALL}
    assert _scripts() == (tested | set(ON_A_PROFILE) | set(PLANTED) | set(ON_THE_REPO)
                          | set(DIRECT) | set(NO_SMOKE))
    assert {p.stem for p in BENCH.glob("*.py")} == _scripts() | set(HELPERS) | {"__init__"}


@pytest.mark.parametrize("name", sorted({*HELPERS, *NO_SMOKE}))
def test_helper_and_unsmoked_modules_import(name):
    importlib.import_module(f"bench.{name}")


def test_run_all_ran_its_whole_list(smoke):
    """Every step of run_all's list ran (each one's own test checks its outputs)."""
    assert tuple(smoke.status) == RUN_ALL, smoke.proc.stdout[-2000:]
    assert smoke.proc.returncode == (0 if all(v == 0 for v in smoke.status.values()) else 1)


def test_full_sizes_are_valid_configs():
    """Each benchmark's configs at its measured sizes pass the config's guards (no
    engine): a guard added later that refuses a measured run fails here, not after an
    hour of benchmark."""
    analysis_speed.scene_cfg()
    savings.scene_cfgs(savings.Sizes())
    bif = bifurcation.Sizes()
    for _, system, periods in bif.scenes:
        bifurcation.scene_cfg(bif, system, periods)
    ts = timestep.Sizes()
    for dt in ts.dts:
        timestep.collision_config(dt)
        timestep.single_config(dt, ts)
        timestep.main_config(dt, ts)
    ce = cross_engine.Sizes()
    sc = scaling.Sizes()
    for name in cross_engine.ENGINES:
        ce.single_cfg(name)
        ce.main_cfg(name)
        for spec in engine.SCENES.values():
            engine.scene_params(spec, name, 100_000)
    for width, n in sc.sizes:
        for ranks in (1, 2):
            scaling.cfg_for(width, n, sc, ranks)
    for depth in tube.DEPTHS:
        for walls in tube.WALLS:
            tube.config(tube.Scene(depth, walls), tube.GAMMAS, tube.Sizes())
    convergence.config()
    waves_runs.config()
    eo = engine_options.Sizes()
    for dt in (*eo.dts, eo.relax_dt):
        for periods in (eo.periods, eo.warm_periods):
            engine_options.config(dt, periods, eo)
    for label, *_ in (*engine_workload.VARIANTS, *engine_workload.DT_VARIANTS,
                      *engine_workload.WALL_VARIANTS):
        engine_workload._config(label, engine_workload.Sizes())
    mv = model_variants.Sizes()
    for code in mv.variants:
        for system in mv.systems():
            model_variants.config(code, system, mv)


# ---------------------------------------------------------------- run_all's steps


@pytest.mark.slow
def test_engine_smoke(smoke):
    smoke.ran("engine")
    t = smoke.table("engine", {"scene", "engine", "variant", "steps", "loop_s", "wall_s",
                               "cpu_s", "steps_per_s", "loop_over_bare", "wall_over_bare",
                               "cpu_over_bare"})
    assert set(t["scene"]) == {"main", "tube", "single"}
    assert set(t["engine"]) == {"lammps", "liggghts"}
    assert {"bare", "deck", "deck before", "deck − series", "deck, lmp wrapper"} <= set(
        t["variant"])
    assert finite(t[["steps", "loop_s", "wall_s", "cpu_s", "steps_per_s", "loop_over_bare"]])
    agreement = json.loads((smoke.out / "engine.json").read_text())["series_agreement"]
    assert finite(list(agreement.values()))


@pytest.mark.slow
def test_analysis_speed_smoke(smoke):
    smoke.ran("analysis_speed")
    t = smoke.table("analysis_speed", {"atoms", "steps", "frames", "dump_bytes",
                                       "simulation_s", "reader_direct_s",
                                       "reader_mdanalysis_s", "analysis_s"})
    assert finite(t.to_numpy()) and t["frames"].iloc[0] > 1


@pytest.mark.slow
def test_savings_smoke(smoke):
    smoke.ran("savings")
    t = smoke.table("savings", {"saving", "cheap_s", "costly_s", "factor"})
    # the dump saving comes from engine.csv, written beside it by the engine step
    assert len(t) == 4 and finite(t[["cheap_s", "costly_s", "factor"]])


@pytest.mark.slow
def test_bifurcation_smoke(smoke):
    smoke.ran("bifurcation")
    t = smoke.table("bifurcation", {"model", "Gamma", "interval"})
    assert {"exact ball", "single disk", "narrow tube"} <= set(t["model"])
    assert finite(t["interval"])
    first = pd.read_csv(smoke.out / "bifurcation_gamma.csv")
    assert {"model", "first_doubling_Gamma", "reference", "resolution"} <= set(first.columns)
    assert finite(first.loc[first["model"].str.startswith("exact"), "first_doubling_Gamma"])
    assert (smoke.out / "bifurcation.png").stat().st_size > 10_000


@pytest.mark.slow
def test_timestep_smoke_and_reanalyse(smoke, tmp_path):
    smoke.ran("timestep")
    t = smoke.table("timestep", {"dt", "e_pp", "e_pw", "long_flight", "doubling_gamma",
                                 "wall_per_period_s", "max_rel_err", "stable",
                                 "main_within_noise"})
    assert t["stable"].all() and finite(t[["dt", "e_pp", "e_pw", "wall_per_period_s",
                                           "max_rel_err"]])
    front = pd.read_csv(smoke.out / "timestep_front.csv")
    assert {"dt", "wall_per_period_s", "max_rel_err", "speedup"} <= set(front.columns)
    # --reanalyse rebuilds the same front from the measured columns alone
    shutil.copy(smoke.out / "timestep.csv", tmp_path / "timestep.csv")
    assert timestep.main(["--smoke", "--out", str(tmp_path), "--reanalyse"]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "timestep_front.csv"), front)


@pytest.mark.slow
def test_cross_engine_smoke(smoke):
    smoke.ran("cross_engine")
    t = smoke.table("cross_engine", {"quantity", "engine", "value", "reference"})
    assert set(t["engine"]) == {"lammps", "liggghts"}
    contact = t[t["quantity"].isin(["e_pp", "e_pw", "sliding deceleration (cm/s²)"])]
    assert len(contact) == 6 and finite(contact[["value", "reference"]])


@pytest.mark.slow
def test_scaling_smoke(smoke):
    smoke.ran("scaling")
    t = smoke.table("scaling", {"N", "ranks", "steps", "engine_wall_s", "particle_step_s",
                                "steps_per_s"})
    assert set(t["ranks"]) == {1, 2} and finite(t.to_numpy())
    record = json.loads((smoke.out / "scaling.json").read_text())
    assert finite([record["fan_out"], *(p["hours"] for p in record["projections"])])


@pytest.mark.slow
def test_tube_smoke(smoke):
    smoke.ran("tube")
    t = smoke.table("tube", {"depth", "walls", "seed", "N", "Gamma", "failed", "class",
                             "wall_s", "steps", "lag1", "landings_per_period"})
    assert set(t["walls"]) == {"frictional", "periodic"}
    assert (t["class"] != "failed").all() and finite(t[["wall_s", "steps"]])
    record = json.loads((smoke.out / "tube.json").read_text())
    assert finite([v for b in record["bifurcations"].values() for v in b.values()])


@pytest.mark.slow
def test_convergence_smoke(smoke):
    smoke.ran("convergence_simulate")
    smoke.ran("convergence_analyse")
    first, mid, last = convergence.SMOKE.cuts
    t = smoke.table("convergence", {"Gamma", "observable", f"mean_{first}", f"mean_{mid}",
                                    f"mean_{last}", f"std_{last}", f"change_{mid}_{last}",
                                    "converged"})
    assert set(t["observable"]) == set(convergence.OBSERVABLES)
    assert set(t["converged"].fillna("n/a")) <= {"yes", "no", "n/a"}  # read_csv: n/a is NaN
    core = t[t["observable"].isin(["peak_U", "collision_velocity"])]
    assert finite(core[[f"mean_{last}", f"std_{last}"]])
    runs = pd.read_csv(smoke.out / "convergence_runs.csv")
    size = convergence.SMOKE
    assert len(runs) == len(size.seeds) * len(size.gammas) * len(size.cuts)


@pytest.mark.slow
def test_model_variants_smoke(smoke):
    smoke.ran("model_variants")
    t = smoke.table("model_variants", {"observable", "variant", "label", "n", "seeds", "mean",
                                       "std", "text", "delta_over_ref_std", "verdict"})
    assert set(t["variant"]) == {"a", "b", "c", "d", "e"}
    assert finite(t[t["observable"].str.startswith(("τ/T", "peak U", "engine s"))]["mean"])
    runs = pd.read_csv(smoke.out / "model_variants_runs.csv")
    assert runs["failed"].isna().all()
    assert (smoke.out / "model_variants.png").stat().st_size > 10_000


@pytest.mark.slow
def test_waves_runs_smoke(smoke):
    smoke.ran("waves_runs")
    for gamma in waves_runs.GAMMAS:
        run = smoke.out / "out" / "waves" / "main" / "seed1" / f"G{gamma:g}_f10"
        summary = json.loads((run / formats.SUMMARY).read_text())
        assert summary["steps"] > 0 and finite(summary["engine_wall_s"])
        assert (run / formats.SERIES).stat().st_size > 0


# ---------------------------------------------------------------- on the tiny profile


@pytest.mark.slow
def test_fast_vs_default_smoke(smoke, profile):
    """The tiny profile as "fast", the convergence smoke's seeds as the default."""
    smoke.ran("convergence_analyse")
    argv = ["--smoke", "--out", str(smoke.out), "--fast-config", str(profile / "config.yaml"),
            str(profile / "results" / "aggregate.csv")]
    assert fast_vs_default.main(argv) == 0
    t = smoke.table("fast_vs_default", {"Gamma", "observable", "default_mean", "std",
                                        "fast_mean", "dev_max", "bias_t", "same_window_mean"})
    assert set(t["observable"]) == set(fast_vs_default.OBSERVABLES)
    core = t[t["observable"].isin(["peak_U", "collision_velocity"])]
    assert finite(core[["default_mean", "std", "fast_mean", "dev_max", "same_window_mean"]])


@pytest.mark.slow
def test_reanalyse_profile_smoke(profile, tmp_path, capsys):
    """Analysing the profile again with this tree's code reproduces every file."""
    assert reanalyse_profile.main([str(profile / "results"), str(tmp_path / "again")]) == 0
    printed = capsys.readouterr().out
    assert printed.count(": identical") == len(reanalyse_profile.TABLES), printed


def _planted_snakemake_log(results: Path, records: list[Path], span_s: int) -> str:
    """A Snakemake log whose jobs wrote ``records``, the first starting at 23:00:00 and
    the last finishing ``span_s`` later."""
    lines = ["Building DAG of jobs..."]
    for job, record in enumerate(records, 1):
        rule = "relax" if record.name == formats.RELAX_SUMMARY else "vibrate"
        lines += ["[Mon Dec 21 23:00:00 2026]", f"localrule {rule}:",
                  f"    output: {record.parent.relative_to(results.parent)}/x, "
                  f"{record.relative_to(results.parent)}", f"    jobid: {job}"]
    lines += [f"[Mon Dec 21 23:{span_s // 60:02d}:{span_s % 60:02d} 2026]",
              f"Finished jobid: {len(records)} (Rule: vibrate)"]
    return "\n".join(lines) + "\n"


def test_profile_time_smoke(profile, tmp_path):
    """It counts the engine runs the log's jobs wrote, sums their engine time from the run
    records, and reads the wall time and fan-out from the log's job times."""
    results = tmp_path / "results"
    shutil.copytree(profile / "results", results)
    vibrated = sorted(results.glob("*/seed*/*/summary.json"))
    relaxed = sorted(results.glob("*/seed*/relax/relax.json"))
    cfg = load_config(PROFILE)
    assert len(vibrated) == len(points(cfg)) and len(relaxed) >= 1
    # one run from an earlier invocation: on disk, not in this log
    earlier, logged = vibrated[0], [*relaxed, *vibrated[1:]]
    log = tmp_path / "run.snakemake.log"
    log.write_text(_planted_snakemake_log(results, logged, 600))
    # and one run from before steal_share was recorded
    old = formats.read_json(vibrated[1])
    del old["steal_share"]
    formats.write_json(vibrated[1], old)
    argv = ["--smoke", "--out", str(tmp_path), "--log", str(log), str(results)]
    assert profile_time.main(argv) == 0
    t = read_table(tmp_path, "profile_time", {"stage", "system", "runs", "engine_s",
                                             "steal_share", "runs_without_steal"})
    total = t[t["stage"] == "all"].iloc[0]
    assert total["runs"] == len(logged) and total["runs_without_steal"] == 1
    engine = {p: formats.read_json(p)["engine_wall_s"] for p in vibrated[1:]}
    engine |= {p: formats.read_json(p)["wall_s"] for p in relaxed}
    assert total["engine_s"] == pytest.approx(sum(engine.values()))
    assert earlier not in engine and 0 <= total["steal_share"] < 1
    extra = json.loads((tmp_path / "profile_time.json").read_text())
    assert extra["wall_s"] == 600
    assert extra["fan_out"] == pytest.approx(total["engine_s"] / (2 * 600))  # one rank each
    # a run in two sittings: the runs either log wrote, and the sum of the two spans
    first, second = tmp_path / "sitting1.log", tmp_path / "sitting2.log"
    first.write_text(_planted_snakemake_log(results, logged[:1], 600))
    second.write_text(_planted_snakemake_log(results, logged[1:], 300))
    assert profile_time.main(["--smoke", "--out", str(tmp_path), "--name", "sittings",
                              "--log", str(first), "--log", str(second), str(results)]) == 0
    extra = json.loads((tmp_path / "sittings.json").read_text())
    assert extra["wall_s"] == 900 and extra["sitting_wall_s"] == [600, 300]
    assert extra["engine_s"] == pytest.approx(total["engine_s"])
    with pytest.raises(SystemExit, match="names a log twice"):
        profile_time.main(["--out", str(tmp_path), "--log", str(first), "--log", str(first),
                           str(results)])
    # a log without a finished job is refused, naming it
    (tmp_path / "empty.log").write_text("Building DAG of jobs...\n")
    with pytest.raises(SystemExit, match="empty.log"):
        profile_time.main(["--out", str(tmp_path), "--log", str(tmp_path / "empty.log"),
                           str(results)])


# ---------------------------------------------------------------- on planted input


def test_multistability_smoke(tmp_path):
    """Its --smoke classifies two planted runs (an f/2 pattern and noise)."""
    assert multistability.main(["--smoke", "--out", str(tmp_path)]) in (None, 0)
    t = read_table(tmp_path, "multistability", {"Gamma", "seed", "part", "periods", "state"})
    assert set(t["part"]) == set(multistability.PARTS) and set(t["seed"]) == {1, 2}
    assert finite(t["periods"])


def test_table_diff_smoke(tmp_path):
    """Its planted tables (rows in another order) differ in three values: a label, a
    relative 1e-3 and one ulp, each found in its own column and sized."""
    assert table_diff.main(["--smoke", "--out", str(tmp_path)]) == 1
    t = read_table(tmp_path, "table_diff", {"column", "values", "differ", "max_ulps"})
    t = t.set_index("column")
    assert t["differ"].to_dict() == {"Gamma": 0, "seed": 0, "amplitude": 1, "state": 1,
                                     "line": 1}
    assert t.loc["line", "max_ulps"] == 1 and t.loc["amplitude", "max_rel"] == pytest.approx(
        1e-3, rel=1e-3)


def test_table_diff_refuses_unlike_tables():
    a, _ = table_diff._planted()
    with pytest.raises(ValueError, match="columns differ"):
        table_diff.compare(a, a.drop(columns="state"))
    with pytest.raises(ValueError, match="one table only"):
        table_diff.compare(a, a.iloc[:2], key=("Gamma",))
    assert table_diff.compare(a, a.copy())["differ"].sum() == 0


def test_landings_smoke(tmp_path):
    """Its --smoke measures the reversal and peak U on two planted runs whose V_x pattern
    flips at each landing and alternates from period to period, and draws both figures."""
    landings.main(["--smoke", "--out", str(tmp_path)])
    rev = read_table(tmp_path, "reversal", {"Gamma", "rev_fraction", "rev_r_Vx_alt"})
    assert np.allclose(rev["rev_r_Vx_alt"], -1) and np.allclose(rev["rev_r_Vx_lag1"], -1)
    imp = read_table(tmp_path, "impact", {"Gamma", "impact_r_collision_velocity"})
    assert finite(imp["impact_collision_velocity_mean"]) and finite(rev["rev_fraction"])
    assert (tmp_path / "reversal.png").stat().st_size > 10_000
    assert (tmp_path / "impact.png").stat().st_size > 10_000


@pytest.mark.slow
def test_engine_options_smoke(tmp_path):
    """Its --smoke (30 disks, one round) times every variant against the deck, runs the
    checks and writes the report; --report rebuilds it without the engine."""
    assert engine_options.main(["--smoke", "--out", str(tmp_path)]) == 0
    t = read_table(tmp_path, "engine_options", {"dt", "variant", "steps_per_s", "speedup",
                   "cpu_speedup", "identical_0p2T", "means_agree", "pair_share"})
    assert set(engine_options.TIMED) <= set(t["variant"])
    assert finite(t[["steps_per_s", "speedup", "cpu_speedup", "pair_share"]])
    checks = {c["check"]: c for c in
              json.loads((tmp_path / "engine_options.json").read_text())["checks"]}
    assert not checks["comm vel no"]["ok"]
    assert checks["omp"]["pair_style"] == "gran/hooke/history/omp"
    assert checks["omp"]["history_restored"] is False
    assert engine_options.main(["--smoke", "--out", str(tmp_path), "--report"]) == 0


@pytest.mark.slow
def test_contact_rate_smoke(tmp_path):
    """Its --smoke (40 disks, one period, Γ = 2 and 3, vibrate.contact_forces on) measures
    z, j and the closure and writes the tables and the figure."""
    assert contact_rate.main(["--smoke", "--out", str(tmp_path)]) == 0
    t = read_table(tmp_path, "contact_rate", {"Gamma", "z_contact", "closure_rel_err_period"})
    assert set(t["Gamma"]) == {2.0, 3.0}
    assert (t["z_contact"] > 0).all() and finite(t["closure_rel_err_period"])
    assert (tmp_path / "contact_rate_phase.csv").stat().st_size > 0
    assert (tmp_path / "contact_rate.png").stat().st_size > 10_000


@pytest.mark.slow
def test_engine_workload_smoke(tmp_path):
    """Its --smoke (30 disks, 3 periods, 2 seeds) runs every variant on each (Γ, seed) and
    writes the paired ratios; the reference's ratio is 1 by construction."""
    assert engine_workload.main(["--smoke", "--out", str(tmp_path)]) == 0
    t = read_table(tmp_path, "engine_workload", {"variant", "Gamma", "loop_s_total",
                                                 "loop_ratio", "cpu_ratio", "steps_per_s"})
    assert set(t["variant"]) == {v[0] for v in engine_workload.VARIANTS}
    assert finite(t[["loop_s_total", "loop_ratio", "cpu_ratio", "steps_per_s"]])
    ref = t[t["variant"] == engine_workload.REFERENCE]
    assert np.allclose(ref[["loop_ratio", "cpu_ratio"]], 1.0)
    runs = pd.read_csv(tmp_path / "engine_workload_runs.csv")
    assert len(runs) == 3 * 2 and (runs["steal_share"].between(0, 1)).all()
    assert engine_workload.main(["--smoke", "--out", str(tmp_path), "--timesteps"]) == 0
    dt = pd.read_csv(tmp_path / "engine_workload_dt_runs.csv")
    half = dt[dt["variant"] == "lammps lab, dt/2"]
    ref = dt[dt["variant"] == engine_workload.REFERENCE]
    assert len(half) == len(ref) == 2
    assert (half["steps"].to_numpy() == 2 * ref["steps"].to_numpy()).all()
    # the two wall styles on the same (Γ, seed): the same series to the last bit
    assert engine_workload.main(["--smoke", "--out", str(tmp_path), "--wall-styles"]) == 0
    walls = pd.read_csv(tmp_path / "wall_style_runs.csv")
    assert set(walls["variant"]) == {v[0] for v in engine_workload.WALL_VARIANTS}
    assert (walls.groupby(["Gamma", "seed"])["series_sha256"].nunique() == 1).all()
    assert "the series of 2 of 2 (Γ, seed) byte-identical" in (
        tmp_path / "wall_style.md").read_text()


def test_dt_vs_seeds_finds_a_planted_timestep_bias(tmp_path):
    """Its --smoke plants a 5 σ bias of peak U at the coarse timestep and none elsewhere:
    peak U is flagged and two coarse seeds lose to one fine seed there, and only there."""
    assert dt_vs_seeds.main(["--smoke", "--out", str(tmp_path)]) == 0
    t = read_table(tmp_path, "dt_vs_seeds", {"observable", "bias_t", "E2_over_E1"})
    peak = t.set_index("observable").loc["peak_U"]
    assert peak["bias_t"] > 2 and peak["E2_over_E1"] > 1.5 and peak["p_value"] < 1e-3
    others = t[t["observable"] != "peak_U"]
    assert (others["E2_over_E1"] < 1.5).all()
    assert "peak_U" in (tmp_path / "dt_vs_seeds.md").read_text().split("p < 0.05")[-1]
    fisher = {r["observable"]: r["fisher_p"] for r in
              json.loads((tmp_path / "dt_vs_seeds.json").read_text())["fisher"]}
    assert fisher["peak_U"] < 1e-3 and fisher["r_Vx"] > 1e-3


def test_job_overhead_smoke(tmp_path):
    """Its --smoke times the Snakefile's imports in fresh processes and counts a profile's
    jobs from a dry run."""
    assert job_overhead.main(["--smoke", "--out", str(tmp_path)]) == 0
    t = read_table(tmp_path, "job_overhead", {"variant", "repeats", "median_s"})
    assert set(t["variant"]) == set(job_overhead.VARIANTS) and finite(t["median_s"])
    record = json.loads((tmp_path / "job_overhead.json").read_text())
    assert record["profiles"][0]["jobs"] > 0


def test_analysis_ab_smoke(tmp_path):
    """A run analysed by this checkout and by HEAD's worktree, each in its own process."""
    assert analysis_ab.main(["--smoke", "--out", str(tmp_path)]) == 0
    t = read_table(tmp_path, "analysis_ab", {"round", "run", "code", "wall_s", "cpu_s"})
    assert set(t["code"]) == {"this", "HEAD"} and finite(t[["wall_s", "cpu_s"]])
    assert json.loads((tmp_path / "analysis_ab.json").read_text())["differ"] == {
        t["run"].iloc[0]: []}


def test_exact_ball_smoke(tmp_path):
    """Both impact searches run and give the same reference (the bench exits 1 if not)."""
    assert exact_ball.main(["--smoke", "--out", str(tmp_path)]) == 0
    t = read_table(tmp_path, "exact_ball", {"round", "variant", "seconds", "flights"})
    assert set(t["variant"]) == set(exact_ball.VARIANTS) and finite(t["seconds"])
    assert t["flights"].nunique() == 1 and t["flights"].iloc[0] > 0
    assert json.loads((tmp_path / "exact_ball.json").read_text())["identical"] is True


def test_waves_validation_smoke(tmp_path):
    """Its --smoke calibrates and checks on a handful of noise trials and classifies its
    planted cases, every one as expected."""
    waves_validation.main(["--smoke", "--out", str(tmp_path)])
    t = pd.read_csv(tmp_path / "waves_validation.csv")
    planted = t[t["kind"] == "planted"]
    assert len(planted) >= 10 and (planted["state"] == planted["expected"]).all()
    assert finite(planted["amplitude"])
    assert (tmp_path / "waves_validation.md").read_text().startswith("# ")
