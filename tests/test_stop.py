"""A process that caught a stop signal starts no engine and stops the one it runs
(decks/stop.py), and Snakemake's SIGTERM handler cannot deadlock.

Each case runs in a fresh interpreter: the wakeup fd and the signal handlers are the
process's, and a deadlock must not take a pytest worker with it.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

from tests.conftest import ROOT
from tests.test_sigterm import LJ_DECK as LONG_DECK  # an LJ run of 1e9 steps

#: a job step's state: SIGTERM caught and only noted (Snakemake's handler), the record on
NOTED = """
import os, signal, sys, time
sys.path.insert(0, {root!r})
from pathlib import Path
from decks import stop
from decks.engine import EngineInterrupted, run_engine
signal.signal(signal.SIGTERM, lambda *args: None)
stop.watch()
"""


def _python(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, check=False)


def test_a_caught_sigterm_is_recorded_whoever_handles_it():
    out = _python(NOTED.format(root=str(ROOT)) + """
signal.signal(signal.SIGUSR1, lambda *args: None)
assert stop.requested() is None
os.kill(os.getpid(), signal.SIGUSR1)  # caught, and not a stop
time.sleep(0.05)
assert stop.requested() is None
os.kill(os.getpid(), signal.SIGTERM)
time.sleep(0.05)
print(stop.requested(), stop.requested())
""")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["15", "15"]  # SIGTERM, and it stays recorded


def test_no_record_without_watch():
    out = _python(f"""
import os, signal, sys, time
sys.path.insert(0, {str(ROOT)!r})
from decks import stop
signal.signal(signal.SIGTERM, lambda *args: None)
os.kill(os.getpid(), signal.SIGTERM)
time.sleep(0.05)
print(stop.requested())
""")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["None"]


def test_an_engine_is_not_started_after_a_noted_sigterm(tmp_path):
    (tmp_path / "lj.lmp").write_text(LONG_DECK)
    out = _python(NOTED.format(root=str(ROOT)) + f"""
os.kill(os.getpid(), signal.SIGTERM)
time.sleep(0.05)
work = Path({str(tmp_path)!r})
try:
    run_engine(work / "lj.lmp", work / "log.lammps", 256, [work / "out.dump"])
except EngineInterrupted as err:
    print(err)
""")
    assert out.returncode == 0, out.stderr
    assert "stopped by SIGTERM before the engine started" in out.stdout, out.stdout
    assert not (tmp_path / "log.lammps").exists()  # it never ran


def test_a_sigterm_to_the_job_alone_stops_its_engine(tmp_path):
    """A signal to the job's process alone (not its group) is passed on to the engine."""
    (tmp_path / "lj.lmp").write_text(LONG_DECK)
    out = _python(NOTED.format(root=str(ROOT)) + f"""
import threading
work = Path({str(tmp_path)!r})
def later():
    while not (work / "out.dump").exists():
        time.sleep(0.02)
    os.kill(os.getpid(), signal.SIGTERM)
threading.Thread(target=later, daemon=True).start()
start = time.time()
try:
    run_engine(work / "lj.lmp", work / "log.lammps", 256, [work / "out.dump"])
except EngineInterrupted as err:
    print(err)
print("took", time.time() - start)
""", timeout=120)
    assert out.returncode == 0, out.stderr
    assert "interrupted (stopped by SIGTERM)" in out.stdout, out.stdout
    assert float(out.stdout.split("took")[-1]) < 30  # the run itself would last hours
    assert not (tmp_path / "out.dump").exists() and (tmp_path / "out.dump.incomplete").exists()


def test_snakemake_sigterm_handler_does_not_deadlock_on_its_own_lock():
    """SIGTERM while the main thread holds the scheduler's lock: with Snakemake's own
    handler the process hangs; deferred, the flag is set once the lock is let go."""
    code = f"""
import os, signal, sys, threading, time
sys.path.insert(0, {str(ROOT)!r})
from decks import stop
from snakemake.scheduling.job_scheduler import JobScheduler
if sys.argv[1] == "deferred":
    stop.defer_snakemake_stop()
class Scheduler:  # the state exit_gracefully touches
    _lock = threading.Lock()
    _open_jobs = threading.Semaphore(0)
    _user_kill = None
    exit_gracefully = JobScheduler.exit_gracefully
sched = Scheduler()
signal.signal(signal.SIGTERM, sched.exit_gracefully)
with sched._lock:  # as while selecting jobs
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(0.2)
assert sched._open_jobs.acquire(timeout=5)
print(sched._user_kill)
"""
    deferred = subprocess.run([sys.executable, "-c", code, "deferred"], capture_output=True,
                              text=True, timeout=60, check=False)
    assert deferred.returncode == 0, deferred.stderr
    assert deferred.stdout.split() == ["graceful"]
    try:  # the bug this works around: if Snakemake fixes it, the deferral can go
        subprocess.run([sys.executable, "-c", code, "own"], capture_output=True, timeout=5,
                       check=False)
        hangs = False
    except subprocess.TimeoutExpired:
        hangs = True
    assert hangs, "Snakemake's own SIGTERM handler no longer deadlocks: drop the deferral"


def test_a_pack_is_not_started_after_a_noted_sigterm(tmp_path):
    out = _python(NOTED.format(root=str(ROOT)) + f"""
from decks import pack as packing
from granwave.config import load_config
from granwave.plan import relax_params
from tests.conftest import tiny_config
os.kill(os.getpid(), signal.SIGTERM)
time.sleep(0.05)
params = relax_params(load_config(tiny_config()), "tiny", 1)
try:
    packing.pack(params, Path({str(tmp_path)!r}) / "pack.data")
except packing.PackInterrupted as err:
    print(err)
""")
    assert out.returncode == 0, out.stderr
    assert "stopped by SIGTERM before the pack started" in out.stdout, out.stdout
    assert not list(tmp_path.iterdir())
