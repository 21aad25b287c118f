"""Helpers shared by the benchmarks: configs for reduced scenes, result writing and the
smoke mode (``--smoke``: tiny sizes, seconds, results in a temporary folder; what
tests/test_bench_smoke.py runs so that a change which breaks a benchmark fails the suite)."""

from __future__ import annotations

import argparse
import json
import platform
import re
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path
from typing import Any

import pandas as pd

from decks import stages
from granwave.config import load_config
from granwave.formats import PACK_DATA, PACK_META, RELAX_DIR, RELAX_RESTART, read_json
from granwave.plan import Point, relax_params, vibrate_params

RESULTS = Path(__file__).resolve().parent / "results"
#: Where the benchmarks that keep their runs keep them (ignored by git).
OUT = Path(__file__).resolve().parent / "out"


#: The benchmarks' runs are short (a fraction of a period to 25 periods), too short for
#: the transient detector's first-half search: runs of at least 4 periods skip a fixed 2
#: (the first take-off from rest), shorter ones none, and any steady remainder is
#: accepted, unless a bench says otherwise.
BENCH_MIN_STEADY = 0.01


def _bench_analysis(periods: float) -> dict[str, float]:
    return {"transient": 2 if periods >= 4 else 0, "min_steady_periods": BENCH_MIN_STEADY}


def scene_config(system: dict[str, Any], **top: Any) -> dict[str, Any]:
    """A validated config with one system ``bench`` and the paper's physics."""
    gammas = system["Gamma"]
    raw = {"systems": {"bench": system},
           "figures": {"system": "bench", "U_t_gammas": gammas[:1], "U_a_gammas": gammas[:1],
                       "c_t_gammas": gammas[:1], "spacetime_gamma": gammas[0]},
           "analysis": _bench_analysis(top.get("vibrate", {}).get("periods", 30))}
    raw.update(top)
    return load_config(raw)


def relaxed_pile(cfg: dict[str, Any], workdir: Path, seed: int = 1) -> Path:
    """Pack and relax the ``bench`` system's pile of ``seed`` (reused if already there);
    the restart path."""
    restart = workdir / RELAX_DIR / RELAX_RESTART
    if not restart.exists():
        workdir.mkdir(parents=True, exist_ok=True)
        params = relax_params(cfg, "bench", seed)
        stages.pack(params, workdir / PACK_DATA, workdir / PACK_META)
        stages.relax(params, workdir / PACK_DATA, workdir / RELAX_DIR)
    return restart


def vibrate_point(cfg: dict[str, Any], restart: Path, gamma: float, f: float,
                  workdir: Path, seed: int = 1) -> dict[str, Any]:
    """Vibrate the relaxed ``bench`` pile of ``seed`` at (Γ, f); the run summary."""
    return stages.vibrate(vibrate_params(cfg, Point("bench", seed, gamma, f)), restart,
                          workdir)


def made_with(path: Path, params: dict[str, Any]) -> bool:
    """Whether the record at ``path`` (a params.json, or a record with a ``params`` entry)
    exists and was made with ``params``: a run of other sizes or another contact law in the
    same folder is not reused."""
    if not path.exists():
        return False
    stored = read_json(path)
    stored = stored.get("params", stored)
    return stored == json.loads(json.dumps(params))


def machine() -> dict[str, Any]:
    """Where a benchmark ran: recorded beside its numbers."""
    lscpu = subprocess.run(["nproc"], capture_output=True, text=True, check=False).stdout
    return {"python": sys.version.split()[0], "platform": platform.platform(),
            "cores": lscpu.strip(), "date": time.strftime("%Y-%m-%d %H:%M:%S")}


def write_results(name: str, table: pd.DataFrame, summary: str,
                  extra: dict[str, Any] | None = None, out: Path = RESULTS) -> None:
    """``<out>/<name>.csv``, ``<name>.json`` (machine + extra) and ``<name>.md``."""
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / f"{name}.csv", index=False)
    (out / f"{name}.json").write_text(json.dumps(
        {"machine": machine(), **(extra or {}), "rows": table.to_dict("records")},
        indent=2, default=float) + "\n")
    (out / f"{name}.md").write_text(summary.rstrip() + "\n")


def bench_parser(doc: str | None) -> argparse.ArgumentParser:
    """An argument parser with the options every benchmark takes: ``--smoke`` and ``--out``.

    Parameters
    ----------
    doc
        The benchmark's module docstring; its first line is the description.
    """
    parser = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    parser.add_argument("--smoke", action="store_true",
                        help="tiny sizes (seconds) through the same code: checks that the "
                        "benchmark runs, its numbers mean nothing; results go to --out or a "
                        "fresh temporary folder, never bench/results")
    parser.add_argument("--out", type=Path,
                        help="write the results here instead of bench/results")
    return parser


def output_dir(args: argparse.Namespace) -> Path:
    """Where a benchmark invoked with ``args`` writes its results (created).

    ``--out`` if given, else a fresh temporary folder for ``--smoke`` (a smoke run must
    never overwrite measured results), else bench/results.
    """
    if args.out is not None:
        out = Path(args.out)
    elif args.smoke:
        out = Path(tempfile.mkdtemp(prefix="granwave_smoke_"))
        print(f"smoke results in {out}", flush=True)
    else:
        out = RESULTS
    out.mkdir(parents=True, exist_ok=True)
    return out


def runs_dir(out: Path, name: str) -> Path:
    """Where a benchmark that keeps its runs keeps them: bench/out/<name> beside the
    measured results, ``<out>/out/<name>`` beside any other results folder (a smoke run's
    runs stay in its own folder)."""
    return OUT / name if Path(out).resolve() == RESULTS.resolve() else Path(out) / "out" / name


#: Snakemake stamps each job in its log as ``[Mon Dec 21 23:03:05 2026]``.
STAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]$")


def parse_log(text: str) -> pd.DataFrame:
    """Per Snakemake job: rule, start (scheduled/submitted) and finish time, SLURM id."""
    jobs: dict[int, dict] = {}
    ts = rule = None
    for line in text.splitlines():
        s = line.strip()
        if m := STAMP.match(s):
            ts = datetime.strptime(m.group(1), "%a %b %d %H:%M:%S %Y")
        elif m := re.match(r"^(local)?rule (\w+):$", s):
            rule = m.group(2)
        elif (m := re.match(r"^jobid: (\d+)$", s)) and rule:
            jobs.setdefault(int(m.group(1)), {"jobid": int(m.group(1)), "rule": rule,
                                              "start": ts})
            rule = None
        elif m := re.match(r"^Finished jobid: (\d+)", s):
            jobs.setdefault(int(m.group(1)), {"jobid": int(m.group(1))})["end"] = ts
        elif m := re.match(r"^Job (\d+) has been submitted with SLURM jobid (\d+)", s):
            jobs[int(m.group(1))]["slurm_jobid"] = m.group(2)
    df = pd.DataFrame(jobs.values())
    return df[df["rule"] != "all"].reset_index(drop=True)
