"""What a finished profile's run cost: engine time per stage and system, with the host's
share of the CPU, and the wall time and fan-out from Snakemake's log.

Reads every relax.json and summary.json under RESULTS (the run records the stages write
last; a run without one is not counted) and, with ``--log``, the Snakemake log of one run
of the workflow: its jobs' first start and last finish give the wall time, and only the
engine runs that log's jobs wrote are counted (a resumed or partly rerun profile has
others under RESULTS). A run in sittings (stopped, then resumed with
``--rerun-incomplete``) gives one ``--log`` per sitting: the wall time is the sum of their
spans, and the runs any of them wrote are counted. The fan-out is the engine's core time
(wall time × MPI ranks) over cores × wall time: the share of the cores the engines kept
busy. The steal share of a group is its runs' shares weighted by their engine time (runs
from before steal_share was recorded are left out of it, and counted). A run resumed from
a checkpoint records only its last engine invocation, so its engine time is a part; such
runs are counted.

    .venv/bin/python bench/profile_time.py RESULTS [--log .snakemake/log/X.snakemake.log ...]
        [--cores 2] [--name profile_time] [--out DIR]
    .venv/bin/python bench/profile_time.py --smoke --out DIR RESULTS   # any finished profile
Writes <out>/<name>.{csv,json,md} (default bench/results/profile_time.*).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import bench_parser, output_dir, parse_log, write_results  # noqa: E402
from granwave.formats import (  # noqa: E402
    PARAMS,
    RELAX_DIR,
    RELAX_SUMMARY,
    SUMMARY,
    read_json,
)

_COLUMNS = ["stage", "system", "seed", "point", "path", "engine_s", "ranks", "steps_per_s",
            "steal_share", "resumed"]


def _record(stage: str, path: Path, rec: dict, params: dict) -> dict:
    return {"stage": stage, "system": path.parents[2].name, "seed": path.parents[1].name,
            "point": path.parent.name, "path": path,
            "engine_s": rec["wall_s" if stage == "relax" else "engine_wall_s"],
            "ranks": int(params["engine"]["mpi_ranks"]), "steps_per_s": rec["steps_per_s"],
            "steal_share": rec.get("steal_share"),
            "resumed": rec.get("resumed_from_step") is not None}


def run_records(results: Path) -> pd.DataFrame:
    """One row per finished engine run under ``results``: stage, system, seed, point, the
    record's path, engine_s (s), MPI ranks, steps_per_s, steal_share (NaN where not
    recorded) and whether it was resumed from a checkpoint."""
    rows = []
    for path in sorted(results.glob(f"*/seed*/{RELAX_DIR}/{RELAX_SUMMARY}")):
        rec = read_json(path)
        rows.append(_record("relax", path, rec, rec["params"]))
    for path in sorted(results.glob(f"*/seed*/*/{SUMMARY}")):
        rows.append(_record("vibrate", path, read_json(path), read_json(path.parent / PARAMS)))
    return pd.DataFrame(rows, columns=_COLUMNS).astype({"steal_share": float})


def logged_outputs(text: str) -> set[str]:
    """The output files a Snakemake log's jobs were scheduled to write (as the log names
    them, relative to the workflow's directory)."""
    return {p.strip() for line in re.findall(r"^\s*output: (.*)$", text, re.M)
            for p in line.split(",")}


def _weighted_steal(g: pd.DataFrame) -> float:
    known = g.dropna(subset=["steal_share"])
    weight = known["engine_s"].sum()
    return float((known["steal_share"] * known["engine_s"]).sum() / weight) if weight else np.nan


def cost_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (stage, system) and in all: runs, engine time (s), its median and range per run,
    the median steps per second, and the steal share weighted by engine time."""
    def row(g: pd.DataFrame, stage: str, system: str) -> dict:
        return {"stage": stage, "system": system, "runs": len(g),
                "runs_resumed": int(g["resumed"].sum()),
                "engine_s": g["engine_s"].sum(), "engine_s_median": g["engine_s"].median(),
                "engine_s_min": g["engine_s"].min(), "engine_s_max": g["engine_s"].max(),
                "steps_per_s_median": g["steps_per_s"].median(),
                "steal_share": _weighted_steal(g),
                "runs_without_steal": int(g["steal_share"].isna().sum())}
    rows = [row(g, stage, system) for (stage, system), g in runs.groupby(["stage", "system"])]
    rows.append(row(runs, "all", "all"))
    return pd.DataFrame(rows)


def log_span(text: str, log: Path) -> float:
    """Seconds from the first job's start to the last job's finish in a Snakemake log."""
    jobs = parse_log(text) if "jobid:" in text else pd.DataFrame()
    if "end" not in jobs or jobs["end"].isna().all():
        raise SystemExit(f"{log}: no finished Snakemake job in it; not the log of a run")
    span = (jobs["end"].max() - jobs["start"].min()).total_seconds()
    if not span > 0:
        raise SystemExit(f"{log}: its jobs span {span} s; not the log of a run")
    return span


def summarise(results: Path, logs: Sequence[Path], cores: int
              ) -> tuple[pd.DataFrame, str, dict]:
    """The cost table, its Markdown summary and the run-level numbers; ``logs`` are the
    Snakemake logs of the run's sittings (none: every run record, and no wall time)."""
    if len(set(logs)) < len(logs):
        raise SystemExit(f"--log: {', '.join(map(str, logs))} names a log twice; give each "
                         f"sitting's log once")
    runs = run_records(results)
    texts = {log: log.read_text(errors="replace") for log in logs}
    if logs:
        ran = set().union(*map(logged_outputs, texts.values()))
        runs = runs[[str(p.relative_to(results.parent)) in ran for p in runs["path"]]]
    if runs.empty:
        raise SystemExit(f"{results}: no relax.json or summary.json under it"
                         + (f" that a job of {', '.join(map(str, logs))} wrote" if logs else "")
                         + "; not a finished profile's results/ folder")
    table = cost_table(runs.drop(columns="path"))
    total = table.iloc[-1]
    extra = {"results": str(results), "cores": cores, "engine_s": float(total["engine_s"]),
             "steal_share": float(total["steal_share"])}
    stolen = ("no record of the CPU stolen (runs from before steal_share)"
              if np.isnan(total["steal_share"]) else
              f"{total['steal_share']:.1%} of the CPU stolen over them (engine-time weighted; "
              f"{int(total['runs_without_steal'])} runs without a record)")
    lines = [f"# What the profile in {results} cost", "",
             f"{int(total['runs'])} engine runs, {total['engine_s']:.0f} s of engine time, "
             f"{stolen}.", ""]
    if logs:
        spans = [log_span(text, log) for log, text in texts.items()]
        span = sum(spans)
        core_s = float((runs["engine_s"] * runs["ranks"]).sum())
        extra |= {"wall_s": span, "fan_out": core_s / (cores * span)}
        if len(logs) > 1:
            extra["sitting_wall_s"] = spans
        busy = f"the engines kept {extra['fan_out']:.0%} of {cores} cores busy over it."
        if len(logs) == 1:
            lines += [f"Snakemake's log {logs[0].name}: {span:.0f} s ({span / 60:.1f} min) from "
                      f"its first job's start to its last job's finish; {busy}", ""]
        else:
            each = "; ".join(f"{log.name}: {s:.0f} s" for log, s in zip(logs, spans, strict=True))
            lines += [f"Snakemake's logs, one per sitting, from each one's first job's start to "
                      f"its last job's finish: {each}; {span:.0f} s ({span / 60:.1f} min) in "
                      f"all; {busy}", ""]
    lines += [table.to_markdown(index=False, floatfmt=".4g"), ""]
    return table, "\n".join(lines), extra


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: RESULTS [--log LOG ...] [--cores N] [--name NAME]."""
    parser = bench_parser(__doc__)
    parser.add_argument("results", type=Path, help="a finished profile's results/ folder")
    parser.add_argument("--log", type=Path, action="append", default=[],
                        help="that run's Snakemake log; once per sitting of a resumed run")
    parser.add_argument("--cores", type=int, default=2, help="the --cores it ran with")
    parser.add_argument("--name", default="profile_time", help="the result files' stem")
    args = parser.parse_args(argv)
    table, summary, extra = summarise(args.results, args.log, args.cores)
    write_results(args.name, table, summary, extra, output_dir(args))
    print(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
