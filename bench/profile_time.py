"""What a finished profile's run cost: engine time per stage and system, with the host's
share of the CPU, and the wall time and fan-out from Snakemake's log.

Reads every relax.json and summary.json under RESULTS (the run records the stages write
last; a run without one is not counted) and, with ``--log``, the Snakemake log of the run
(its first and last time stamps give the wall time). The fan-out is the engine time over
cores × wall time: what share of the cores the engines kept busy. The steal share of a
group is its runs' shares weighted by their engine time (runs from before steal_share
was recorded are left out of it, and counted).

    .venv/bin/python bench/profile_time.py RESULTS [--log .snakemake/log/X.snakemake.log]
        [--cores 2] [--name profile_time] [--out DIR]
    .venv/bin/python bench/profile_time.py --smoke --out DIR RESULTS   # any finished profile
Writes <out>/<name>.{csv,json,md} (default bench/results/profile_time.*).
"""

from __future__ import annotations

import re
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import bench_parser, output_dir, write_results  # noqa: E402
from granwave.formats import RELAX_DIR, RELAX_SUMMARY, SUMMARY, read_json  # noqa: E402

#: Snakemake's log stamps each job as ``[Mon Dec 21 23:03:05 2026]``.
_STAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]$", re.M)


def run_records(results: Path) -> pd.DataFrame:
    """One row per finished engine run under ``results``: stage, system, seed, point,
    engine_s (s), steps, steps_per_s, steal_share (NaN where not recorded)."""
    rows = []
    for path in sorted(results.glob(f"*/seed*/{RELAX_DIR}/{RELAX_SUMMARY}")):
        rec = read_json(path)
        rows.append({"stage": "relax", "system": path.parents[2].name,
                     "seed": path.parents[1].name, "point": RELAX_DIR,
                     "engine_s": rec["wall_s"], "steps_per_s": rec["steps_per_s"],
                     "steal_share": rec.get("steal_share")})
    for path in sorted(results.glob(f"*/seed*/*/{SUMMARY}")):
        rec = read_json(path)
        rows.append({"stage": "vibrate", "system": path.parents[2].name,
                     "seed": path.parents[1].name, "point": path.parent.name,
                     "engine_s": rec["engine_wall_s"], "steps_per_s": rec["steps_per_s"],
                     "steal_share": rec.get("steal_share")})
    table = pd.DataFrame(rows, columns=["stage", "system", "seed", "point", "engine_s",
                                        "steps_per_s", "steal_share"])
    return table.astype({"steal_share": float})


def _weighted_steal(g: pd.DataFrame) -> float:
    known = g.dropna(subset=["steal_share"])
    weight = known["engine_s"].sum()
    return float((known["steal_share"] * known["engine_s"]).sum() / weight) if weight else np.nan


def cost_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (stage, system) and in all: runs, engine time (s), its median and range per run,
    the median steps per second, and the steal share weighted by engine time."""
    def row(g: pd.DataFrame, stage: str, system: str) -> dict:
        return {"stage": stage, "system": system, "runs": len(g),
                "engine_s": g["engine_s"].sum(), "engine_s_median": g["engine_s"].median(),
                "engine_s_min": g["engine_s"].min(), "engine_s_max": g["engine_s"].max(),
                "steps_per_s_median": g["steps_per_s"].median(),
                "steal_share": _weighted_steal(g),
                "runs_without_steal": int(g["steal_share"].isna().sum())}
    rows = [row(g, stage, system) for (stage, system), g in runs.groupby(["stage", "system"])]
    rows.append(row(runs, "all", "all"))
    return pd.DataFrame(rows)


def log_span(log: Path) -> float:
    """Seconds from the first to the last time stamp of a Snakemake log."""
    stamps = [time.mktime(time.strptime(s, "%a %b %d %H:%M:%S %Y"))
              for s in _STAMP.findall(log.read_text(errors="replace"))]
    if len(stamps) < 2:
        raise ValueError(f"{log}: fewer than two Snakemake time stamps; not a run's log")
    return max(stamps) - min(stamps)


def summarise(results: Path, log: Path | None, cores: int) -> tuple[pd.DataFrame, str, dict]:
    """The cost table, its Markdown summary and the run-level numbers."""
    runs = run_records(results)
    if runs.empty:
        raise SystemExit(f"{results}: no relax.json or summary.json under it; "
                         "not a finished profile's results/ folder")
    table = cost_table(runs)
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
    if log is not None:
        span = log_span(log)
        extra |= {"wall_s": span, "fan_out": total["engine_s"] / (cores * span)}
        lines += [f"Snakemake's log {log.name}: {span:.0f} s ({span / 60:.1f} min) from its "
                  f"first to its last time stamp; the engines kept "
                  f"{extra['fan_out']:.0%} of {cores} cores busy over it.", ""]
    lines += [table.to_markdown(index=False, floatfmt=".4g"), ""]
    return table, "\n".join(lines), extra


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: RESULTS [--log LOG] [--cores N] [--name NAME]."""
    parser = bench_parser(__doc__)
    parser.add_argument("results", type=Path, help="a finished profile's results/ folder")
    parser.add_argument("--log", type=Path, help="that run's Snakemake log")
    parser.add_argument("--cores", type=int, default=2, help="the --cores it ran with")
    parser.add_argument("--name", default="profile_time", help="the result files' stem")
    args = parser.parse_args(argv)
    table, summary, extra = summarise(args.results, args.log, args.cores)
    write_results(args.name, table, summary, extra, output_dir(args))
    print(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
