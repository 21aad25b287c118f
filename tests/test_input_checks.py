"""Input that would change silently, end in a traceback or never finish is refused up
front with a message naming the key, its value and what would work (issue: nothing
silently wrong). The relaxation is measured settled before any point starts from it."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from analysis import figure_registry
from decks import stages
from decks.engine import EngineError
from granwave import preflight
from granwave.checks import MAX_RUN_STEPS
from granwave.config import ConfigError, layered_config, load_config
from granwave.plan import job_priority, pile_priorities, points, relax_params, vibrate_params
from granwave.yamlio import YamlError, config_entries, duplicate_overrides, read_config_file
from tests.conftest import ENGINES, ROOT, tiny_config

SYSTEM = "systems:\n  main: {W: 4.0, N: 100, Gamma: [2.0], f: [10.0]}\n"


def _problems(text: str, tmp_path: Path) -> str:
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(layered_config([path], {}))
    return str(err.value)


# ---- YAML that would change under the user's feet ----

@pytest.mark.parametrize("text, line, key", [
    (SYSTEM + "vibrate: {periods: 40}\nrelax: {steps: 300000}\nvibrate: {dumps_per_period: 20}\n",
     5, "vibrate"),
    ("seeds: [1]\n" + SYSTEM + "seeds: [2]\n", 4, "seeds"),
    (SYSTEM + "  main: {W: 2.0, N: 10, Gamma: [2.0], f: [10.0]}\n", 3, "main"),
    ("systems:\n  main: {W: 4.0, N: 100, Gamma: [2.0], Gamma: [3.0], f: [10.0]}\n", 2, "Gamma"),
])
def test_a_key_given_twice_is_refused_with_both_lines(tmp_path, text, line, key):
    msg = _problems(text, tmp_path)
    assert f"line {line}: the key '{key}' is given again" in msg and "c.yaml" in msg


def test_numbers_read_as_yaml_1_2(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("systems:\n  main: {W: 4.0, N: 0400, Gamma: [2.0], f: [10.0]}\n"
                    "timestep: 1e-6\n")
    cfg = load_config(layered_config([path], {}))
    assert cfg["systems"]["main"]["N"] == 400  # YAML 1.1: octal 256
    assert cfg["timestep"] == 1e-6  # YAML 1.1: the text '1e-6'
    msg = _problems(SYSTEM + "relax: {steps: 5:00:00}\n", tmp_path)  # YAML 1.1: 18000
    assert "'relax.steps' = '5:00:00'" in msg and "base 60" in msg


def test_system_names_on_and_yes_are_text_true_and_numbers_are_refused(tmp_path):
    body = ": {W: 4.0, N: 100, Gamma: [2.0], f: [10.0]}\n"
    path = tmp_path / "c.yaml"
    path.write_text("systems:\n  on" + body + "  yes" + body)
    assert list(load_config(layered_config([path], {}))["systems"]) == ["on", "yes"]
    for name, kind in (("true", "boolean"), ("2024", "number")):
        msg = _problems("systems:\n  " + name + body, tmp_path)
        assert f"was read as a {kind}, not as text" in msg and f"'{name}'" in msg


def test_a_long_system_name_is_refused_before_any_folder(tmp_path):
    msg = _problems("systems:\n  " + "a" * 300 + ": {W: 4.0, N: 100, Gamma: [2.0], f: [10.0]}\n",
                    tmp_path)
    assert "300 characters" in msg and "at most 64" in msg


@pytest.mark.parametrize("content, words", [
    (None, "is a directory"),
    (b"seeds: [1]\nsystems: {m\xe9: 1}\n", "is not UTF-8 text (byte 0xe9"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\xff", "is not UTF-8 text"),
    (b"systems: {a: [1, 2}\n", "line 1: not valid YAML"),
])
def test_unreadable_config_files_name_the_file(tmp_path, content, words):
    path = tmp_path / "c.yaml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    with pytest.raises(YamlError, match=re.escape(words)) as err:
        read_config_file(path)
    assert str(path) in str(err.value)
    with pytest.raises(ConfigError, match=re.escape(words)):
        layered_config([path], {})


def test_repeated_config_overrides_are_found():
    argv = ["--cores", "2", "--config", "seeds=[1]", "accuracy=0.02", "seeds=[2]", "-n"]
    assert config_entries(argv) == ["seeds=[1]", "accuracy=0.02", "seeds=[2]"]
    (msg,) = duplicate_overrides(config_entries(argv))
    assert "'seeds' is given twice" in msg
    (msg,) = duplicate_overrides(["vibrate={periods: 5, periods: 6}"])
    assert "'periods' is given again" in msg
    assert duplicate_overrides(["vibrate={periods: 5}", "seeds=[1, 2]"]) == []


@pytest.mark.parametrize("argv, words", [
    (["--config", "foo"], "has no '='"),
    (["--config", "systems.main.N=50"], "'systems={main: {N: 50}}'"),
    (["--config", "seeds=[1]", "seeds=[2]"], "given twice"),
    (["--configfile", "config"], "is a directory"),
])
def test_the_granwave_command_explains_what_snakemake_would_trace_back(argv, words):
    proc = subprocess.run([sys.executable, "-m", "granwave.cli", "-n", *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and words in proc.stderr and "Traceback" not in proc.stderr


def test_the_granwave_command_runs_snakemake_on_a_good_command_line(tmp_path):
    shutil.copy(ROOT / "config" / "quick.yaml", tmp_path / "config.yaml")
    proc = subprocess.run([sys.executable, "-m", "granwave.cli", "-s", str(ROOT / "Snakefile"),
                           "-n", "--cores", "1", "--config", "seeds=[1, 2]"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "seed2" in proc.stdout + proc.stderr


def test_plain_snakemake_refuses_a_repeated_config_key(tmp_path):
    shutil.copy(ROOT / "config" / "quick.yaml", tmp_path / "config.yaml")
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                           "-n", "--cores", "1", "--config", "seeds=[1]", "seeds=[2]"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "'seeds' is given twice" in proc.stdout + proc.stderr


# ---- values that pass every range but cannot work ----

def _refused(**overrides) -> str:
    with pytest.raises(ConfigError) as err:
        load_config(tiny_config(**overrides))
    return str(err.value)


def test_step_counts_past_the_engines_integers_are_refused():
    assert str(MAX_RUN_STEPS) in _refused(relax={"steps": 3_000_000_000})
    msg = _refused(vibrate={"periods": 2e5}, timestep=1e-6)  # 2e5 x 1e5 steps
    assert "'vibrate.periods'" in msg and "2147483647" in msg


def test_an_accuracy_that_chooses_an_unusable_timestep_is_said_of_accuracy():
    msg = _refused(accuracy=1.5)
    assert "config key 'accuracy' = 1.5 chooses the measured timestep" in msg
    assert "use accuracy <" in msg


def test_radii_that_cannot_be_sampled_are_refused_and_equal_disks_pass():
    msg = _refused(particles={"radius_cut_sigma": 1e-9})
    assert "'particles.radius_cut_sigma' = 1e-09" in msg and ">= 0.0125" in msg
    load_config(tiny_config(particles={"radius_std": 0.0, "radius_cut_sigma": 1e-9}))


def test_bins_narrower_than_a_disk_and_oversized_analyses_are_refused():
    msg = _refused(analysis={"bin_width": 1e-4, "transient": 0, "min_steady_periods": 0.05})
    assert "'analysis.bin_width' = 0.0001" in msg and "at least 0.1 cm" in msg
    wide = tiny_config()
    wide["systems"]["tiny"]["W"] = 1e6
    with pytest.raises(ConfigError, match=r"2500000 bins .* resources.mem_mb = 2000"):
        load_config(wide)
    many = tiny_config(relax={"steps": 10**9})
    many["systems"]["tiny"]["N"] = 10**7
    with pytest.raises(ConfigError, match=r"c\(t\) buffers .* systems.tiny.N = 10000000"):
        load_config(many)


@pytest.mark.parametrize("overrides, words", [
    ({"timestep": 1e-7}, "relax.steps >= "),
    ({"gravity": 9.81}, "not 9.81"),
    ({"relax": {"steps": 300000, "pack_fraction": 1e-4}}, "free fall"),
])
def test_a_relaxation_shorter_than_the_free_fall_is_refused(overrides, words):
    msg = _refused(**overrides)
    assert "config key 'relax.steps'" in msg and words in msg


def test_empty_figure_lists_skip_their_figures():
    cfg = load_config(tiny_config(figures={"system": "tiny", "U_t_gammas": [],
                                           "U_a_gammas": [], "c_t_gammas": [3.0]}))
    skip = figure_registry.skipped(cfg)
    assert {"fig1_U_t", "fig3_U_a"} <= set(skip) and "fig7_c_t" not in skip
    assert "figures.U_t_gammas is empty" in skip["fig1_U_t"]


def test_the_plan_is_indexed_once_and_keeps_the_priorities():
    raw = tiny_config(seeds=[1, 2, 3])
    raw["systems"]["tiny"].update(Gamma=[2.0, 3.0], f=[10.0, 20.0], branches=["up", "down"])
    cfg = load_config(raw)
    pts = points(cfg)
    prio, pile = pile_priorities(cfg, pts)
    for pt in pts:  # the definitions they replace, one scan per job
        assert prio[pt] == job_priority(cfg, pt.system, vibrate_params(cfg, pt)["steps"])
    for seed in cfg["seeds"]:
        assert pile["tiny", seed] == 1 + max(prio[p] for p in pts if p.seed == seed)


# ---- the machine ----

def test_an_unwritable_results_folder_is_named_before_any_job(tmp_path, monkeypatch):
    results = tmp_path / "results"
    results.mkdir()
    monkeypatch.setattr(os, "access", lambda p, mode: Path(p) != results)
    (msg,) = preflight.unwritable_folders([results / "main" / "seed1" / "G2_f10",
                                           results / "main" / "seed2" / "G2_f10"])
    assert f"folder {results} is not writable, so {results}/main/seed1/G2_f10" in msg


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("setpriv") is None,
                    reason="needs root to run the workflow as another user")
def test_snakemake_as_a_user_who_cannot_write_results_gets_one_message():
    with tempfile.TemporaryDirectory() as top:  # pytest's tmp_path is closed to others
        work = Path(top) / "work"
        (work / "results").mkdir(parents=True)
        shutil.copy(ROOT / "config" / "quick.yaml", work / "config.yaml")
        for p in (Path(top), work, work / "results", work / "config.yaml"):
            shutil.chown(p, "nobody")
        (work / "results").chmod(0o555)
        _run_as_nobody(work)


def _run_as_nobody(work: Path) -> None:
    as_nobody = ["setpriv", "--reuid=nobody", "--regid=nogroup", "--clear-groups",
                 sys.executable]
    env = {**os.environ, "HOME": str(work)}
    # the checkout and its venv must be readable by nobody (a clone in a 0700 folder is not)
    probe = subprocess.run([*as_nobody, "-c", "import snakemake, granwave"], cwd=work,
                           capture_output=True, text=True, timeout=120, env=env)
    if probe.returncode != 0:
        pytest.skip(f"this checkout or its environment is not readable by user nobody: "
                    f"{probe.stderr.strip()[-200:]}")
    proc = subprocess.run([*as_nobody, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                           "--cores", "1"], cwd=work, capture_output=True, text=True,
                          timeout=120, env=env)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "folder results is not writable" in out and "OSError" not in out


# ---- the relaxation is measured settled ----

def test_last_thermo_row_and_settledness():
    log = ("Step Time Atoms c_ke c_rot c_vmax\n0 0 40 0 0 0\n"
           "1000 0.1 40 2.5e-4 1e-5 0.03\nLoop time of 1.2 on 1 procs for 1000 steps\n")
    row = stages.last_thermo(log)
    assert row == {"Step": 1000, "Time": 0.1, "Atoms": 40, "ke": 2.5e-4, "rot": 1e-5,
                   "vmax": 0.03}
    assert stages.last_thermo(log.replace("c_", "")) == row  # LIGGGHTS' header
    params = relax_params(load_config(tiny_config()), "tiny", 1)
    assert stages.settledness(row, params)["settled"]
    falling = stages.settledness({**row, "ke": 2000.0, "vmax": 29.0}, params)
    assert not falling["settled"] and falling["vmax_over_sqrt_ga"] > 2


@pytest.mark.parametrize("engine", ENGINES)
def test_a_real_relaxation_that_ends_falling_stops_before_any_point(tmp_path, engine):
    cfg = load_config(tiny_config(engine={"name": engine}))
    params = relax_params(cfg, "tiny", 1)
    params["relax"] = {**params["relax"], "steps": 10000}  # 0.005 s: the disks still fall
    stages.pack(params, tmp_path / "pack.data", tmp_path / "pack.json")
    with pytest.raises(EngineError, match="ended unsettled") as err:
        stages.relax(params, tmp_path / "pack.data", tmp_path / "relax")
    assert "relax.steps = 10000" in str(err.value) and "relax.log" in str(err.value)
    assert not (tmp_path / "relax" / "relax.restart").exists()
    assert not (tmp_path / "relax" / "relax.json").exists()


def test_a_settled_relaxation_records_its_measure(relaxed):
    summary = json.loads((relaxed.parent / "relax.json").read_text())
    assert summary["settled"]["settled"]
    assert summary["settled"]["vmax_over_sqrt_ga"] < 0.5



def test_the_tube_figure_draws_the_ball_of_the_runs_own_law(tmp_path):
    """Fig. 12's exact ball uses the tube runs' contact law, not the default's (flight/T
    against Γ is independent of g; e_pw follows k_n, gamma_n and the disk's mass): the
    reference job takes the law from the tube's own vibrate parameters, and the figure
    draws what the reference holds."""
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    from analysis import ball_reference, sweep_figures
    from granwave import formats

    table = pd.DataFrame({"system": ["tube"], "seed": [1], "Gamma": [3.0], "f": [10.0],
                          "branch": ["independent"]})
    run = tmp_path / "tube" / "seed1" / "G3_f10"
    run.mkdir(parents=True)
    pd.DataFrame({"flight_over_T": [0.5]}).to_csv(run / "flights.csv", index=False)
    systems = {"main": {"W": 16.0, "N": 800, "Gamma": [3.0], "f": [10.0]},
               "tube": {"W": 1.0, "N": 50, "Gamma": [3.0, 3.1], "f": [20.0, 10.0]}}
    labels = {}
    for damping in (1.0e4, 2.0e3):
        cfg = load_config(tiny_config(systems=systems, figures={"system": "main"},
                                      relax={"steps": 400000}, contact={"gamma_n": damping}))
        params, gammas = ball_reference.for_config(cfg)
        assert (params["system"], params["f"], gammas) == ("tube", 10.0, [3.0, 3.1])
        assert params["contact"]["gamma_n"] == damping
        ball_reference.write(params, [3.0], tmp_path / formats.EXACT_BALL)
        fig = sweep_figures.fig_tube(tmp_path, {"tube_system": "tube"}, table)
        labels[damping] = fig.axes[0].lines[0].get_label()
    assert labels[1.0e4] != labels[2.0e3]  # "exact ball, e = …"
    assert "0.080" in labels[1.0e4]


@pytest.mark.parametrize("damage", ["cut", "nan", "columns"])
def test_a_damaged_exact_ball_reference_is_named(tmp_path, damage):
    from analysis import ball_reference

    path = tmp_path / "exact_ball.csv"
    good = "e,Gamma,flight_over_T\n0.08,3.0,0.61\n"
    path.write_text({"cut": "e,Gamma,flight_over_T\n", "nan": good.replace("0.61", "nan"),
                     "columns": good.replace("flight_over_T", "flight")}[damage])
    with pytest.raises(ValueError, match=f"{path}: not an exact-ball reference"):
        ball_reference.read(path)
