"""Run an engine on a rendered deck and fail loudly when the run is not sound."""

from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import importlib.util
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from decks import stop
from granwave import engines
from granwave.engines import Engine


class EngineError(RuntimeError):
    """The engine failed, blew up, lost atoms or wrote non-finite numbers; names the log."""


class EngineInterrupted(RuntimeError):
    """The engine was stopped by a signal (Ctrl-C, a scheduler's kill): the run did not
    fail, it was cut short. Its partial outputs are marked incomplete; rerunning the
    workflow (``snakemake``) runs it again, from its last checkpoint if it has one."""


def signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def cpu_jiffies() -> list[int] | None:
    """The machine's CPU time so far, in jiffies: user, nice, system, idle, iowait, irq,
    softirq, steal (/proc/stat's ``cpu`` line); None where there is no /proc/stat."""
    try:
        with open("/proc/stat") as fh:
            return [int(v) for v in fh.readline().split()[1:9]]
    except (OSError, ValueError):
        return None


def steal_share(before: list[int] | None, after: list[int] | None) -> float | None:
    """The share of the machine's CPU time the host took (steal) between two
    :func:`cpu_jiffies` readings; None where either is missing or no time passed. A wall
    time measured on a virtual machine means little without it."""
    if before is None or after is None:
        return None
    spent = [b - a for a, b in zip(before, after, strict=True)]
    return spent[7] / sum(spent) if sum(spent) > 0 else None


@dataclass(frozen=True)
class EngineRun:
    """What one finished engine run reports (``steal_share``: see :func:`steal_share`)."""

    version: str
    wall_s: float
    steps: int
    atoms: int
    loop_s: float
    steal_share: float | None = None

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.loop_s if self.loop_s > 0 else float("nan")


def _tool(name: str, install: str = "") -> str:
    """An executable from this interpreter's environment (the venv of the lammps wheel),
    else on PATH; ``install`` says how to get it when it is missing."""
    local = Path(sys.executable).parent / name
    found = str(local) if local.exists() else shutil.which(name)
    if not found:
        hint = f" ({install})" if install else ""
        raise EngineError(f"'{name}' not found beside {sys.executable} or on PATH{hint}")
    return found


@functools.cache
def _wheel_binary(package: str, executable: str) -> tuple[str, str] | None:
    """The PyPI ``package``'s own ``executable`` and its MPICH library folder, or None.

    The lammps wheel's ``bin/lmp`` is a Python entry point that only puts that folder on
    ``LD_LIBRARY_PATH`` and starts the binary: 0.03–0.04 s per start (bench/engine.py).
    """
    spec = importlib.util.find_spec(package)
    try:
        mpi = next(p for p in importlib.metadata.files("mpich") or () if "libmpi.so" in str(p))
    except (importlib.metadata.PackageNotFoundError, StopIteration):
        return None
    exe = Path(spec.submodule_search_locations[0]) / executable if spec else None
    return (str(exe), str(Path(mpi.locate()).parent.resolve())) if exe and exe.exists() else None


def _wheel(rec: Engine) -> tuple[str, str] | None:
    return _wheel_binary(rec.wheel, rec.executable) if rec.wheel else None


def engine_command(engine: str, ranks: int) -> list[str]:
    """The command line that starts ``engine`` (granwave/engines.py): a wheel's own binary
    (lammps), else the executable beside this interpreter or on PATH (Debian's liggghts);
    under ``mpirun`` for several ranks."""
    rec = engines.engine(engine)
    wheel = _wheel(rec)
    exe = [wheel[0] if wheel else _tool(rec.executable, rec.install)]
    return exe if ranks == 1 else [_tool("mpirun"), "-np", str(ranks), *exe]


def engine_env(engine: str) -> dict[str, str]:
    """The environment ``engine`` runs in: its record's variables (for liggghts, Open MPI
    as a singleton, about 0.3 s less per start), and a wheel's MPICH on
    ``LD_LIBRARY_PATH``."""
    rec = engines.engine(engine)
    env = {**os.environ, **rec.env}
    if wheel := _wheel(rec):
        env["LD_LIBRARY_PATH"] = os.pathsep.join(
            p for p in (env.get("LD_LIBRARY_PATH"), wheel[1]) if p)
    return env


@contextlib.contextmanager
def mpi_session(env: dict[str, str]) -> Iterator[dict[str, str]]:
    """``env`` with Open MPI's session files in a temporary folder of one engine run's own:
    isolated singletons all name theirs /tmp/ompi.<host>.<uid>/jf.0, and one that ends
    removes that folder under another starting beside it (MPI_Init fails; MPICH ignores
    the variable). Every engine start goes through this, the benchmarks' too."""
    with tempfile.TemporaryDirectory(prefix="granwave-mpi-") as mpi:
        yield {**env, "OMPI_MCA_orte_tmpdir_base": mpi}


_LOOP = re.compile(r"^Loop time of (\S+) on \d+ procs for (\d+) steps with (\d+) atoms", re.M)


def parse_log(text: str) -> tuple[str, list[str], list[tuple[float, int, int]]]:
    """(version, ERROR lines, [(loop seconds, steps, atoms) per run]) from a LAMMPS log."""
    first = text.splitlines()[0] if text else ""
    version = first.strip() if first.startswith(("LAMMPS", "LIGGGHTS")) else "unknown"
    errors = [ln for ln in text.splitlines() if ln.startswith("ERROR")]
    loops = [(float(t), int(s), int(n)) for t, s, n in _LOOP.findall(text)]
    return version, errors, loops


_MPIRUN_SIGNAL = re.compile(r"EXIT STRING: .*\(signal (\d+)\)")


def stopping_signal(returncode: int, mpirun_output: Path | None) -> int | None:
    """The signal that ended the engine, or None when it exited by itself.

    A single engine process ends by the signal (a negative status), or exits with 128 + its
    number. MPICH's ``mpirun`` (several ranks) exits with the signal's own number, 2 or 15,
    and says "EXIT STRING: ... (signal N)" in the engine's terminal output.
    """
    if returncode < 0:
        return -returncode
    if returncode in (128 + signal.SIGINT, 128 + signal.SIGTERM):
        return returncode - 128
    if mpirun_output is not None and returncode in (signal.SIGINT, signal.SIGTERM):
        try:
            said = _MPIRUN_SIGNAL.search(mpirun_output.read_text(errors="replace"))
        except OSError:
            said = None
        if said and int(said.group(1)) == returncode:
            return returncode
    return None


def mark_incomplete(products: list[Path]) -> None:
    """Rename partial outputs to ``*.incomplete`` so that none of them looks finished."""
    for path in products:
        if path.exists():
            path.replace(path.with_name(path.name + ".incomplete"))


def _wait(proc: subprocess.Popen, poll_s: float = 0.1) -> None:
    """Wait for the engine. A stop signal this process caught (decks/stop.py) is passed on
    to it: one sent to the process group has reached the engine already, one sent to this
    process alone (or caught as the engine started) has not. On Ctrl-C, stop the engine
    (it got SIGINT too) and wait for it, as ``subprocess.run`` does."""
    passed_on = False
    try:
        while True:
            try:
                proc.wait(timeout=poll_s)
                return
            except subprocess.TimeoutExpired:
                if not passed_on and (number := stop.requested()):
                    proc.send_signal(number)
                    passed_on = True
    except BaseException:
        proc.kill()
        proc.wait()
        raise


def run_engine(
    deck: Path, log: Path, expected_atoms: int, products: list[Path], ranks: int = 1,
    engine: str = "lammps", keep: bool = False, resumable: bool = False,
) -> EngineRun:
    """Run ``engine`` on ``deck`` in the deck's directory, writing the engine log to ``log``.

    The engine's terminal output goes to ``<log>.stdout``, never to the terminal.

    Raises
    ------
    EngineError
        On a non-zero exit, an ERROR line (blow-up guard, lost atoms, bad input), a run that
        did not finish, or a final atom count other than ``expected_atoms``. ``products``
        are then renamed to ``*.incomplete``. They are removed before the run unless
        ``keep`` (a resumed run appends to them).
    EngineInterrupted
        When the engine was ended by a signal, or this process got Ctrl-C while it ran
        (the engine, in the same process group, gets it too). ``products`` are renamed to
        ``*.incomplete``, unless ``resumable``: the caller wrote them under partial names
        and resumes them from a checkpoint.
    """
    workdir = deck.parent
    log = log.resolve()
    stdout = log.with_name(log.name + ".stdout")
    for path in products:
        if not keep:  # a resumed run appends to its products
            path.unlink(missing_ok=True)
        path.with_name(path.name + ".incomplete").unlink(missing_ok=True)
    cmd = [*engine_command(engine, ranks), "-in", deck.name, "-log", str(log), "-screen", "none",
           *engines.engine(engine).extra_args]
    start, jiffies = time.perf_counter(), cpu_jiffies()
    def interrupted(how: str) -> EngineInterrupted:
        if not resumable:
            mark_incomplete(products)
        return EngineInterrupted(f"{engine} run of {deck} interrupted ({how}): not a failure; "
                                 f"run the workflow again to redo it\n  engine log: {log}")

    if number := stop.requested():  # a job step that took note of a stop starts no engine
        raise interrupted(f"stopped by {signal_name(number)} before the engine started")
    try:
        with stdout.open("w") as out, mpi_session(engine_env(engine)) as env:
            proc = subprocess.Popen(cmd, cwd=workdir, stdout=out, stderr=subprocess.STDOUT,
                                    env=env)
            _wait(proc)
    except KeyboardInterrupt:  # _wait has already stopped the engine
        raise interrupted("Ctrl-C") from None
    wall, stolen = time.perf_counter() - start, steal_share(jiffies, cpu_jiffies())
    under_mpirun = Path(cmd[0]).name == "mpirun"
    if number := stopping_signal(proc.returncode, stdout if under_mpirun else None):
        raise interrupted(f"stopped by {signal_name(number)}")
    if number := stop.requested():  # the step was stopped as the engine ended: no run
        raise interrupted(f"stopped by {signal_name(number)} as the engine ended")
    text = log.read_text(errors="replace") if log.exists() else ""
    version, errors, loops = parse_log(text)
    problem = None
    if errors:
        problem = errors[0]
    elif proc.returncode != 0:
        problem = f"engine exited with status {proc.returncode} (see also {stdout})"
    elif not loops:
        problem = "engine log has no completed run"
    elif loops[-1][2] != expected_atoms:
        problem = f"run ended with {loops[-1][2]} atoms, expected {expected_atoms}"
    if problem:
        mark_incomplete(products)
        raise EngineError(f"{engine} run of {deck} failed: {problem}\n  engine log: {log}")
    missing = [str(p) for p in products if not p.exists()]
    if missing:
        raise EngineError(f"{engine} run of {deck} wrote no {missing}\n  engine log: {log}")
    loop_s = sum(t for t, _, _ in loops)
    return EngineRun(version, wall, sum(s for _, s, _ in loops), loops[-1][2], loop_s, stolen)
