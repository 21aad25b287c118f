"""SIGTERM stops the workflow without leaving an engine or a pack running (real Snakemake,
real engine).

A scheduler stopping a job (SLURM's scancel or time limit) signals the whole job step: the
test sends SIGTERM to Snakemake's process group. ``kill PID`` signals Snakemake alone, which
Snakemake takes as "finish the running jobs, start no new one, exit with an error". Either
way, once Snakemake has exited no engine, ``mpirun`` or pack is left running, and no output
of a stopped job looks complete.
"""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
import yaml

from decks import pack as packing
from decks.engine import EngineInterrupted, run_engine
from granwave.config import load_config
from granwave.plan import relax_params
from tests.test_interrupt import CONFIG, _early, _incomplete, _snakemake, as_from_a_terminal

ENGINES = {"lmp", "liggghts", "mpirun", "mpiexec", "hydra_pmi_proxy"}
PACK_CHILD = "from decks.pack import _child"


def _processes(work: Path) -> list[tuple[int, list[str]]]:
    """(pid, argv) of every live process working under ``work`` or naming it (not this one)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cwd = os.readlink(entry / "cwd")
            argv = (entry / "cmdline").read_bytes().decode(errors="replace").split("\0")[:-1]
        except OSError:  # gone, or a zombie
            continue
        if argv and (cwd == str(work) or cwd.startswith(f"{work}/") or str(work) in " ".join(argv)):
            found.append((int(entry.name), argv))
    return found


def _engines_and_packs(work: Path, within: float = 0.5) -> list[tuple[int, list[str]]]:
    """The engines and packs left under ``work`` after up to ``within`` seconds: a signalled
    engine exits within milliseconds, but on a loaded machine its exit can trail
    Snakemake's (a run that went on instead would last seconds and write its final files,
    which the tests check too)."""
    deadline = time.time() + within
    while True:
        left = [(pid, argv) for pid, argv in _processes(work)
                if Path(argv[0]).name in ENGINES or PACK_CHILD in " ".join(argv)]
        if not left or time.time() > deadline:
            return left
        time.sleep(0.02)


def _all_gone(work: Path, within: float = 10.0) -> list[tuple[int, list[str]]]:
    """Wait up to ``within`` seconds for every process under ``work`` to end; those left."""
    deadline = time.time() + within
    while (left := _processes(work)) and time.time() < deadline:
        time.sleep(0.05)
    return left


def _start(work: Path, config: dict, *targets: str) -> subprocess.Popen:
    (work / "config.yaml").write_text(yaml.safe_dump(config))
    with (work / "first.log").open("w") as log:
        return subprocess.Popen([*_snakemake(work), *targets], cwd=work, stdout=log,
                                stderr=subprocess.STDOUT, preexec_fn=as_from_a_terminal)


def _wait_for(proc: subprocess.Popen, work: Path, found, what: str, within: float = 180.0):
    deadline = time.time() + within
    while time.time() < deadline:
        assert proc.poll() is None, (work / "first.log").read_text()
        if result := found():
            return result
        time.sleep(0.02)
    proc.kill()
    raise AssertionError(f"no {what} within {within} s")


def _engine_early(proc, work) -> Path:
    """The run folder of a vibrate job whose engine is in the first half of its run."""
    runs = work / "results" / "strip" / "seed1"
    return _wait_for(proc, work, lambda: next(
        (p.parent for p in runs.glob("G*/series.part")
         if not (p.parent / "summary.json").exists() and _early(p)), None), "running engine")


#: a pile that takes seconds to pack
BIG = {"accuracy": 0.02, "systems": {"big": {"W": 100.0, "N": 6000, "Gamma": [2.0], "f": [10.0]}}}
FINAL = ("series.txt", "dump.lammpstrj.gz", "final.restart", "summary.json")


@pytest.mark.parametrize("ranks", [1, 2])
def test_sigterm_to_the_job_step_stops_the_engines_at_once(tmp_path, ranks):
    work = tmp_path
    proc = _start(work, {**CONFIG, "engine": {"mpi_ranks": ranks}})
    _engine_early(proc, work)
    os.killpg(proc.pid, signal.SIGTERM)  # as a scheduler stops a job: the whole step
    assert proc.wait(timeout=60) != 0
    assert not _engines_and_packs(work), "an engine outlived the stopped workflow"
    assert not _all_gone(work), "a job process outlived the stopped workflow"
    first = (work / "first.log").read_text()
    assert "interrupted (stopped by SIGTERM)" in first, first
    assert "failed: engine exited with status" not in first, first  # mpirun's status 15 too
    # no stopped run looks complete: no final names, the partial outputs *.incomplete
    for run in (work / "results" / "strip" / "seed1").glob("G*"):
        assert not [name for name in FINAL if (run / name).exists()], run
        assert not [p for p in run.glob("*.part*") if p.suffix != ".incomplete"], run
    assert not _incomplete(work)  # Snakemake took the failed jobs' outputs off its books
    # the plain rerun would redo the stopped points (a dry run says so)
    dry = subprocess.run([*_snakemake(work), "--dry-run"], cwd=work, capture_output=True,
                         text=True, check=False)
    assert dry.returncode == 0, dry.stdout + dry.stderr
    assert "rule vibrate:" in dry.stdout and "rule pack:" not in dry.stdout, dry.stdout


def test_sigterm_to_snakemake_alone_finishes_the_running_jobs(tmp_path):
    work = tmp_path
    proc = _start(work, CONFIG)
    running = _engine_early(proc, work)
    os.kill(proc.pid, signal.SIGTERM)  # `kill PID`: Snakemake's graceful stop
    assert proc.wait(timeout=120) != 0
    assert not _engines_and_packs(work), "an engine outlived the stopped workflow"
    assert not _all_gone(work, within=2.0), "a job process outlived the stopped workflow"
    first = (work / "first.log").read_text()
    assert "Will exit after finishing currently running jobs" in first, first
    # the running jobs finished and were recorded; none started after the signal
    assert (running / "summary.json").exists()
    marked = _incomplete(work)
    for run in (work / "results" / "strip" / "seed1").glob("G*"):
        if (run / "log.lammps").exists():  # it had started
            assert all((run / name).exists() for name in FINAL), run
            assert not {str((run / name).relative_to(work)) for name in FINAL} & marked, run
        assert not (run / "observables.json").exists(), "a job started after SIGTERM"


def test_sigterm_during_a_pack_leaves_neither_a_pack_nor_its_data(tmp_path):
    work = tmp_path
    proc = _start(work, BIG, "results/big/seed1/pack.data")
    _wait_for(proc, work, lambda: [pid for pid, argv in _processes(work)
                                   if PACK_CHILD in " ".join(argv)], "pack", within=60)
    time.sleep(0.3)
    os.killpg(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=60) != 0
    assert not _engines_and_packs(work), "the pack outlived the stopped workflow"
    assert not _all_gone(work), "a job process outlived the stopped workflow"
    seed = work / "results" / "big" / "seed1"
    assert not [p.name for p in seed.glob("pack.*") if p.name != "pack.log"]
    first = (work / "first.log").read_text()
    assert "interrupted (stopped by SIGTERM)" in first, first


# ---- the engine and the pack on their own: a signal to their process alone ------------

LJ_DECK = """\
units lj
atom_style atomic
lattice fcc 0.8442
region box block 0 4 0 4 0 4
create_box 1 box
create_atoms 1 box
mass 1 1.0
velocity all create 1.0 87287
pair_style lj/cut 2.5
pair_coeff 1 1 1.0 1.0 2.5
fix 1 all nve
dump d all atom 100 out.dump
run 1000000000
"""


def _in_thread(func, *args):
    box = {}

    def target():
        try:
            box["result"] = func(*args)
        except BaseException as err:  # noqa: BLE001 - handed to the test
            box["error"] = err

    thread = threading.Thread(target=target)
    thread.start()
    return thread, box


@pytest.mark.parametrize(("ranks", "number"), [(1, signal.SIGTERM), (2, signal.SIGTERM),
                                               (2, signal.SIGINT)])
def test_engine_stopped_by_a_signal_is_interrupted_not_failed(tmp_path, ranks, number):
    """MPICH's mpirun exits with the signal's number (15, 2), not 128 + it."""
    deck = tmp_path / "lj.lmp"
    deck.write_text(LJ_DECK)
    out = tmp_path / "out.dump"
    thread, box = _in_thread(run_engine, deck, tmp_path / "log.lammps", 256, [out], ranks)
    first = "mpirun" if ranks > 1 else "lmp"
    deadline = time.time() + 60
    while not (out.exists() and (pids := [pid for pid, argv in _processes(tmp_path)
                                          if Path(argv[0]).name == first])):
        assert time.time() < deadline and thread.is_alive(), box
        time.sleep(0.02)
    os.kill(pids[0], number)  # the engine's own process alone
    thread.join(timeout=60)
    assert isinstance(box.get("error"), EngineInterrupted), box
    assert f"stopped by {signal.Signals(number).name}" in str(box["error"])
    assert not out.exists() and (tmp_path / "out.dump.incomplete").exists()
    assert not _all_gone(tmp_path, within=5.0)


def test_pack_stopped_by_a_signal_leaves_no_data(tmp_path):
    params = relax_params(load_config(BIG), "big", 1)  # about 4 s of packing
    data = tmp_path / "pack.data"
    thread, box = _in_thread(packing.pack, params, data)
    deadline = time.time() + 30
    while not (pids := [pid for pid, argv in _processes(tmp_path)
                        if PACK_CHILD in " ".join(argv)]):
        assert time.time() < deadline and thread.is_alive(), box
        time.sleep(0.01)
    time.sleep(0.2)
    os.kill(pids[0], signal.SIGTERM)
    thread.join(timeout=30)
    assert isinstance(box.get("error"), packing.PackInterrupted), box
    assert "stopped by SIGTERM" in str(box["error"])
    assert not list(tmp_path.iterdir())
    # the packing's own errors come back as they are
    with pytest.raises(RuntimeError, match="could not insert"):
        packing.pack({**params, "insert_height": 1.0}, data)
    assert not list(tmp_path.iterdir())
