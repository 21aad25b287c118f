"""Ctrl-C during a vibrate job, then the plain rerun (real Snakemake, real engine).

Snakemake is started in its own process group, with SIGINT at its default however pytest
was started, and sent SIGINT there, as a terminal's Ctrl-C does. The one system is not
called ``main`` and there is no ``figures:`` block: the figure choices come from the sweep.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from tests.conftest import ROOT
from tests.test_workflow import assert_figures_drawn

CONFIG = {
    "accuracy": 0.02,  # dt = 2e-6 s
    "systems": {"strip": {"W": 2.0, "N": 40, "Gamma": [2.0, 2.5, 3.0], "f": [10.0]}},
    "relax": {"steps": 100000},
    "vibrate": {"periods": 4},
    "analysis": {"transient": 1, "min_steady_periods": 2},
}


def _snakemake(work):
    return [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "--cores", "2"]


def as_from_a_terminal() -> None:
    """``preexec_fn`` for a workflow a test stops by a signal: its own process group (the
    one a terminal's Ctrl-C reaches) and SIGINT and SIGTERM at their defaults.

    Ignored signals stay ignored across ``exec``, and a pytest started with SIGINT ignored
    (``nohup … &``, ``cmd &`` in a non-interactive shell, some CI runners) would pass that
    on: Snakemake would not see the Ctrl-C and would finish the workflow. Python's
    ``restore_signals`` resets only SIGPIPE, SIGXFZ and SIGXFSZ.
    """
    os.setsid()
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, signal.SIG_DFL)


def ignores(pid: int, number: int) -> bool:
    """Whether process ``pid`` ignores signal ``number`` (its SigIgn mask in /proc)."""
    status = Path(f"/proc/{pid}/status").read_text()
    mask = int(next(ln.split()[1] for ln in status.splitlines() if ln.startswith("SigIgn:")), 16)
    return bool(mask >> (number - 1) & 1)


def _state(work) -> dict[str, tuple[str, int]]:
    """{path: (sha256, mtime_ns)} of every file under results/."""
    return {str(p.relative_to(work)): (hashlib.sha256(p.read_bytes()).hexdigest(),
                                       p.stat().st_mtime_ns)
            for p in sorted((work / "results").rglob("*")) if p.is_file()}


def _incomplete(work) -> set[str]:
    """The outputs Snakemake itself marked incomplete (its .snakemake/incomplete/)."""
    marks = work / ".snakemake" / "incomplete"
    return {base64.b64decode(p.name).decode() for p in marks.iterdir()} if marks.exists() else set()


def _early(series_part) -> bool:
    """Whether the engine writing ``series_part`` is still in the first half of its run.

    The series is flushed every row, so its length is the engine's progress: a Ctrl-C sent
    now reaches the engine mid-run, not the job's last milliseconds of renaming.
    """
    try:
        params = json.loads((series_part.parent / "params.json").read_text())
        rows = sum(1 for ln in series_part.read_text().splitlines() if ln and ln[0] != "#")
    except (OSError, ValueError):
        return False
    return rows * params["series_every"] < params["steps"] / 2


def test_ctrl_c_then_plain_rerun_continues(tmp_path):
    work = tmp_path
    (work / "config.yaml").write_text(yaml.safe_dump(CONFIG))
    runs = work / "results" / "strip" / "seed1"
    log = (work / "first.log").open("w")
    proc = subprocess.Popen(_snakemake(work), cwd=work, stdout=log, stderr=subprocess.STDOUT,
                            preexec_fn=as_from_a_terminal)
    assert not ignores(proc.pid, signal.SIGINT)
    deadline = time.time() + 240
    # wait for one finished vibrated point and another one still running
    while time.time() < deadline:
        assert proc.poll() is None, (work / "first.log").read_text()
        marked = _incomplete(work)
        done = [p for p in runs.glob("G*/summary.json")
                if str(p.relative_to(work)) not in marked]  # snakemake has recorded it
        running = [p for p in runs.glob("G*/series.part")
                   if not (p.parent / "summary.json").exists() and _early(p)]
        if done and running:
            break
        time.sleep(0.02)
    else:
        raise AssertionError("no moment with a finished and a running vibrate job")
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=120) != 0
    log.close()
    first = (work / "first.log").read_text()
    interrupted = running[0].parent
    assert "interrupted" in first, first
    print("".join(ln for ln in first.splitlines(keepends=True) if "interrupted" in ln))
    assert "failed: engine exited with status" not in first, first

    # nothing half-written looks complete
    for name in ("series.txt", "dump.lammpstrj.gz", "summary.json"):
        assert not (interrupted / name).exists(), name
    before = _state(work)
    marked = _incomplete(work)
    assert marked, "snakemake marked no output incomplete"

    # the plain rerun: no --rerun-incomplete needed (profiles/default)
    proc = subprocess.run(_snakemake(work), cwd=work, capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    after = _state(work)
    # the finished jobs' files; the interrupted jobs' outputs are those snakemake marked,
    # their logs, and everything in the interrupted run folder (deck, params, partials)
    rerun_dirs = {os.path.dirname(p) for p in marked}
    untouched = {p: v for p, v in before.items()
                 if p not in marked and not p.startswith(str(interrupted.relative_to(work)))
                 and not (p.endswith(".log") and os.path.dirname(p) in rerun_dirs)}
    assert any(p.endswith("summary.json") for p in untouched), (sorted(marked), sorted(before))
    assert any(p.endswith("relax.restart") for p in untouched)
    for path, value in untouched.items():
        assert after.get(path) == value, f"{path} was rewritten ({sorted(marked)})"
    # the interrupted point ran again from scratch and completed
    assert (interrupted / "summary.json").exists()
    assert not list(interrupted.glob("*.incomplete")) and not list(interrupted.glob("*.part*"))
    # end to end: every figure from a system not called main, without a figures block
    # (but the tube's, which a config of one system skips, and the contact rate's, which a
    # run without vibrate.contact_forces skips; and the wave figures say that 4-period runs
    # leave no wave state)
    assert assert_figures_drawn(work) == {"fig12_tube_flights", "fig15_contact_rate"}
    assert not _incomplete(work)
