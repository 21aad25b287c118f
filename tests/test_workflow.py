"""The Snakemake DAG end to end on the quick profile, on the real engine."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis.figure_registry import FIGURES, skipped
from granwave.config import load_config
from granwave.plan import find_point, job_priority, points, runtime_minutes, vibrate_params
from tests.conftest import ROOT

#: Figures of the wave state, which the quick profile's 10 periods cannot determine.
WAVE_FIGURES = {"fig9_wave_amplitude", "fig10_dispersion", "fig11_wave_states"}


def assert_figures_drawn(work, exts=("png",)) -> set[str]:
    """Every figure of the registry is in ``work/figures`` with each of ``exts`` (the wave
    figures of runs too short for a wave state say so, and no more), except those the
    run's config.yaml skips, which are absent; the skipped stems."""
    skip = skipped(load_config(work / "config.yaml"))
    for stem in FIGURES:
        for ext in exts:
            path = work / "figures" / f"{stem}.{ext}"
            if stem in skip:
                assert not path.exists(), stem
            else:
                least = 4_000 if stem in WAVE_FIGURES else 10_000
                assert path.stat().st_size > least, stem
    return set(skip)


def snakemake(workdir, *args, check=True):
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
           "--directory", str(workdir), "--configfile", str(workdir / "config.yaml"),
           "--cores", "2", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{proc.stdout}\n{proc.stderr}")
    return proc


def planned_jobs(workdir) -> dict[str, int]:
    """{rule: count} of a dry run."""
    out = snakemake(workdir, "-n", "--quiet", "rules").stdout
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", out, re.M)
            if m[1] != "total"}


def _quick(tmp_path_factory, engine: str):
    work = tmp_path_factory.mktemp(f"quick_{engine}")
    cfg = yaml.safe_load((ROOT / "config" / "quick.yaml").read_text())
    cfg["engine"] = {"name": engine}
    (work / "config.yaml").write_text(yaml.safe_dump(cfg))
    snakemake(work)
    return work


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    return _quick(tmp_path_factory, "lammps")


@pytest.fixture(scope="module")
def quick_liggghts(tmp_path_factory):
    if shutil.which("liggghts") is None:
        pytest.skip("LIGGGHTS binary not found (apt-get install -y liggghts)")
    return _quick(tmp_path_factory, "liggghts")


def test_quick_profile_on_liggghts(quick_liggghts, quick_run):
    """engine: liggghts runs the same DAG, analysis and figures; the observables agree with
    LAMMPS's statistically (chaotic runs from differently relaxed piles)."""
    lig = pd.read_csv(quick_liggghts / "results" / "aggregate.csv").set_index(["system", "Gamma"])
    lam = pd.read_csv(quick_run / "results" / "aggregate.csv").set_index(["system", "Gamma"])
    # fig15: the quick profile records no contact forces
    assert assert_figures_drawn(quick_liggghts) == {"fig15_contact_rate"}
    summary = (quick_liggghts / "results" / "main" / "seed1" / "G3_f10" / "summary.json")
    assert "LIGGGHTS" in summary.read_text()
    g2_lig, g2_lam = lig.loc[("main", 2.0)], lam.loc[("main", 2.0)]
    # the same impact rhythm (period 1 at Γ = 2) and the same collision velocity to 10 %
    assert g2_lig["collision_period_over_T"] == pytest.approx(1.0, abs=0.05)
    assert g2_lig["collision_velocity"] == pytest.approx(g2_lam["collision_velocity"], rel=0.1)
    # peak U differs between runs by its spread over collisions: within 3 standard errors
    err = 3 * np.hypot(g2_lig["peak_U_err"], g2_lam["peak_U_err"])
    assert abs(g2_lig["peak_U"] - g2_lam["peak_U"]) < err


def test_quick_profile_end_to_end(quick_run):
    table = pd.read_csv(quick_run / "results" / "aggregate.csv")
    assert len(table) == 3
    assert set(table["system"]) == {"main", "tube"}
    run = quick_run / "results" / "main" / "seed1" / "G3_f10"
    for name in ("vibrate.lmp", "params.json", "log.lammps", "series.txt",
                 "dump.lammpstrj.gz", "summary.json", "observables.json", "U_p.csv"):
        assert (run / name).stat().st_size > 0, name
    assert assert_figures_drawn(quick_run, ("png", "pdf")) == {"fig15_contact_rate"}
    # a clean log: pandas 3's one-block-per-column frames once filled it with
    # PerformanceWarnings (figure_registry.draw_all consolidates the table it reads)
    assert "Warning" not in (quick_run / "figures" / "figures.log").read_text()
    corr = pd.read_csv(quick_run / "results" / "correlations.csv")
    assert len(pd.read_csv(quick_run / "results" / "ensemble.csv")) == 3
    assert set(corr["system"]) == {"main"}  # the tube's 2–3 bins give no fields


def test_quick_profile_observables_are_physical(quick_run):
    t = pd.read_csv(quick_run / "results" / "aggregate.csv").set_index(["system", "Gamma"])
    g2 = t.loc[("main", 2.0)]
    # Γ = 2 is below the first period doubling of an inelastic pile (Γ ≈ 3.7): one impact
    # per period: after the quick profile's 2-period transient 7 landings have a next one
    # to end their U_a segment
    assert g2["n_collisions"] >= 6
    assert g2["collision_period_over_T"] == pytest.approx(1.0, abs=0.05)
    for _, row in t.iterrows():
        # the p(t) peaks coincide with the sharp rises of U(t): typically within T/20; the
        # odd landing of a noisy pile (the 30-disk tube at Γ = 3: up to 0.19 T at dt = 2e-6
        # s; the default's runs: up to 0.28 T) rises later, never by a quarter period
        assert row["rise_lag_median_over_T"] < 0.05
        assert row["rise_lag_max_over_T"] < 0.25
        assert 0 < row["tau_over_T"] < 1
        assert 0 < row["peak_U"] < 2 and row["collision_velocity"] > 0
    assert set(t["wave_state"]) <= {"none", "f/2", "f/4", "other", "undetermined"}
    # nothing left to do
    assert planned_jobs(quick_run) == {}


def test_html_report_holds_the_figures_and_tables(quick_run):
    snakemake(quick_run, "--report", str(quick_run / "report.html"))
    html = (quick_run / "report.html").read_text(errors="replace")
    assert len(html) > 100_000
    for name in ("fig1_U_t.png", "fig8_correlations.png", "aggregate.csv", "correlations.csv"):
        assert name in html, name


def test_adding_a_gamma_schedules_only_the_new_point(quick_run):
    cfg = yaml.safe_load((quick_run / "config.yaml").read_text())
    cfg["systems"]["main"]["Gamma"].append(2.5)
    (quick_run / "config.yaml").write_text(yaml.safe_dump(cfg))
    try:
        jobs = planned_jobs(quick_run)
    finally:
        cfg["systems"]["main"]["Gamma"].remove(2.5)
        (quick_run / "config.yaml").write_text(yaml.safe_dump(cfg))
    # no re-pack or re-relax, one new simulation; the sweep-level tables and figures redo
    assert jobs == {"vibrate": 1, "analyse": 1, "aggregate": 1, "figures": 1, "all": 1}


def test_bad_config_stops_before_any_job_and_keeps_results(quick_run):
    before = sorted(p.relative_to(quick_run) for p in (quick_run / "results").rglob("*"))
    good = (quick_run / "config.yaml").read_text()
    cfg = yaml.safe_load(good)
    cfg["systems"]["main"]["N"] = -100
    (quick_run / "config.yaml").write_text(yaml.safe_dump(cfg))
    try:
        proc = snakemake(quick_run, check=False)
    finally:
        (quick_run / "config.yaml").write_text(good)
    assert proc.returncode != 0
    assert "systems.main.N" in proc.stderr + proc.stdout and "-100" in proc.stderr + proc.stdout
    after = sorted(p.relative_to(quick_run) for p in (quick_run / "results").rglob("*"))
    assert after == before


def test_slurm_profile_gives_every_engine_job_its_resources(tmp_path):
    """A dry run of the default config through profiles/slurm: each relax and vibrate job
    asks for the runtime estimated from config (resources.*), memory and cores."""
    (tmp_path / "config.yaml").write_text((ROOT / "config.yaml").read_text())
    proc = snakemake(tmp_path, "-n", "--profile", str(ROOT / "profiles" / "slurm"))
    cfg = load_config(ROOT / "config.yaml")
    jobs = re.findall(r"^rule (\w+):\n(.*?)(?=^rule |\Z)", proc.stdout, re.M | re.S)
    seen = {"relax": 0, "vibrate": 0}
    priority: dict[tuple[str, str], list[int]] = {}
    for rule, body in jobs:
        if rule not in seen:
            continue
        seen[rule] += 1
        wild = dict(re.findall(r"(\w+)=([^,\s]+)", re.search(r"wildcards: (.*)", body)[1]))
        res = dict(re.findall(r"(\w+)=([^,\s]+)", re.search(r"resources: (.*)", body)[1]))
        found = re.search(r"priority: (\d+)", body)  # a dry run omits priority 0
        rank = int(found[1]) if found else 0
        if rule == "vibrate":
            pt = find_point(cfg, wild["system"], int(wild["seed"]), wild["point"])
            steps = vibrate_params(cfg, pt)["steps"]
            assert rank == job_priority(cfg, pt.system, steps)  # longest first
            priority.setdefault((rule, pt.system), []).append(rank)
        else:
            steps = cfg["relax"]["steps"]
            priority.setdefault((rule, wild["system"]), []).append(rank)
        assert int(res["runtime"]) == runtime_minutes(cfg, wild["system"], steps)
        assert res["mem_mb"] == str(cfg["resources"]["mem_mb"])
        assert res["cpus_per_task"] == str(cfg["engine"]["mpi_ranks"])
        assert res["slurm_partition"] == "your_partition"
    assert seen == {"relax": 2 * len(cfg["seeds"]), "vibrate": len(points(cfg))}
    # a pile is relaxed before any point of any system with cheaper points
    assert min(priority["relax", "main"]) > max(priority["vibrate", "main"])
    assert min(priority["vibrate", "main"]) > max(priority["relax", "tube"])
    # the main points need more than the minimum: 800 disks × 6e6 steps × 8e-8 s × 3
    assert runtime_minutes(cfg, "main", 6_000_000) == 20


def test_seeds_give_independent_piles_per_point(tmp_path):
    cfg = yaml.safe_load((ROOT / "config" / "quick.yaml").read_text())
    cfg["seeds"] = [1, 2, 3]
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    jobs = planned_jobs(tmp_path)
    # one pile per (system, seed), every point on every pile, one ensemble over them
    assert jobs["pack"] == jobs["relax"] == 2 * 3
    assert jobs["vibrate"] == jobs["analyse"] == 3 * 3
    assert jobs["aggregate"] == 1


def _plain_snakemake(workdir, *args):
    """snakemake started in ``workdir``, reading its config.yaml (no --configfile)."""
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
           "--directory", str(workdir), "--cores", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=workdir)


def _rules(out: str) -> dict[str, int]:
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", out, re.M)
            if m[1] != "total"}


def test_config_overrides_layer_on_config_yaml(tmp_path):
    (tmp_path / "config.yaml").write_text((ROOT / "config" / "quick.yaml").read_text())
    # a scalar: before, config.yaml was dropped and the run ended in KeyError: 'systems'
    proc = _plain_snakemake(tmp_path, "-n", "--quiet", "rules", "--config", "accuracy=0.02")
    assert proc.returncode == 0, proc.stderr
    assert _rules(proc.stdout)["pack"] == 2  # the quick profile's two systems
    # nested values arrive typed as YAML: before, '8' was "not of type 'number'"
    proc = _plain_snakemake(tmp_path, "-n", "--quiet", "rules", "--config",
                            "vibrate={periods: 8}", "seeds=[1,2]")
    assert proc.returncode == 0, proc.stderr
    assert _rules(proc.stdout)["pack"] == 4 and _rules(proc.stdout)["vibrate"] == 6
    proc = _plain_snakemake(tmp_path, "-n", "--config", "vibrate={periods: 0.01}")
    assert proc.returncode != 0
    assert "config key 'vibrate.periods' = 0.01 runs 500 steps" in proc.stdout
    # a config file without systems
    (tmp_path / "empty.yaml").write_text("seeds: [1]\n")
    proc = _plain_snakemake(tmp_path, "-n", "--configfile", str(tmp_path / "empty.yaml"))
    assert proc.returncode != 0 and "KeyError" not in proc.stdout + proc.stderr
    assert "config key 'systems' is missing" in proc.stdout


def test_exponent_numbers_in_a_config_file(tmp_path):
    text = (ROOT / "config" / "quick.yaml").read_text()
    assert "steps: 75000" in text and "accuracy: 0.02" in text
    text = text.replace("steps: 75000", "steps: 7.5e4").replace("accuracy: 0.02",
                                                               "timestep: 2e-6")
    (tmp_path / "config.yaml").write_text(text)
    proc = _plain_snakemake(tmp_path, "-n", "--quiet", "rules")
    assert proc.returncode == 0, proc.stderr


def test_mpi_ranks_above_the_cores_warn_once(tmp_path):
    (tmp_path / "config.yaml").write_text((ROOT / "config" / "quick.yaml").read_text())
    proc = _plain_snakemake(tmp_path, "-n", "--config", "engine={mpi_ranks: 64}")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("engine.mpi_ranks = 64 exceeds the 2 cores") == 1


def test_lint_is_clean(tmp_path):
    (tmp_path / "config.yaml").write_text((ROOT / "config.yaml").read_text())
    proc = _plain_snakemake(tmp_path, "--lint")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Lints for" not in proc.stdout + proc.stderr
    assert "your workflow is in a good condition" in proc.stdout + proc.stderr


def test_snakemake_finds_the_workflow_profile(tmp_path):
    """profiles/default beside the Snakefile is read whatever the working directory (its
    rerun-incomplete is exercised by tests/test_interrupt.py)."""
    (tmp_path / "config.yaml").write_text((ROOT / "config" / "quick.yaml").read_text())
    proc = _plain_snakemake(tmp_path, "-n", "--quiet", "rules")
    assert f"Using workflow specific profile {ROOT / 'profiles' / 'default'}" in proc.stderr
    profile = yaml.safe_load((ROOT / "profiles" / "default" / "config.yaml").read_text())
    assert profile["rerun-incomplete"] is True
