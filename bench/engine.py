"""Engine throughput and where the time goes, for the paper's 800-disk pile.

Measures, on one relaxed pile vibrated at Γ = 3 for half a period (10⁵ steps):
- steps per second on 1 core and on 2 MPI ranks, with the production outputs (series every
  100 steps, dumps 40 per period), without any outputs, and with dense dumps (every 100
  steps: what per-atom output at the series cadence would cost);
- the engine's own timing breakdown (Pair, Neigh, Comm, Output, Modify, Other);
- the pipeline's overhead: a stage's wall time against the engine's, and the whole
  Snakemake DAG on the quick profile against the sum of its engine runs (1 core).
Writes results/engine.csv, engine.json and engine.md.

    .venv/bin/python bench/engine.py        # about 3 minutes; uses both cores for MPI
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import relaxed_pile, scene_config, vibrate_point, write_results  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
STEPS = 100_000


def breakdown(log: Path) -> dict[str, float]:
    """Percentages of the last run's 'MPI task timing breakdown' in a LAMMPS log."""
    text = log.read_text()
    block = text[text.rindex("MPI task timing breakdown"):]
    out = {}
    for name in ("Pair", "Neigh", "Comm", "Output", "Modify", "Other"):
        m = re.search(rf"^{name}\s*\|.*\|\s*([\d.]+)\s*$", block, re.M)
        out[f"pct_{name}"] = float(m.group(1)) if m else float("nan")
    return out


def throughput(work: Path) -> list[dict]:
    periods = STEPS / 200_000
    base = {"W": 16.0, "N": 800, "Gamma": [3.0], "f": [10.0]}
    variants = {
        "production": {},
        "no outputs": {"series_interval": 1.0, "dumps_per_period": 1},
        "dense dumps": {"dumps_per_period": 2000},
    }
    cfg0 = scene_config(base, relax={"steps": 400_000})
    restart = relaxed_pile(cfg0, work / "pile")
    rows = []
    for ranks in (1, 2):
        for name, vib in variants.items():
            if ranks == 2 and name == "dense dumps":
                continue
            cfg = scene_config(base, relax={"steps": 400_000}, engine={"mpi_ranks": ranks},
                               vibrate={"periods": periods, **vib})
            run = work / f"{name.replace(' ', '_')}_{ranks}"
            s = vibrate_point(cfg, restart, 3.0, 10.0, run)
            rows.append({"variant": name, "ranks": ranks, "steps": s["steps"],
                         "steps_per_s": s["steps_per_s"], "engine_wall_s": s["engine_wall_s"],
                         "stage_wall_s": s["wall_s"],
                         "bytes_written": sum(s["bytes"].values()),
                         **breakdown(run / "log.lammps")})
            print(rows[-1], flush=True)
    return rows


def dag_overhead(work: Path) -> dict[str, float]:
    """Quick profile through Snakemake on 1 core against the sum of its engine runs."""
    work.mkdir(parents=True, exist_ok=True)
    (work / "config.yaml").write_text((ROOT / "config" / "quick.yaml").read_text())
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                    "--directory", str(work), "--configfile", str(work / "config.yaml"),
                    "--cores", "1", "--quiet"], check=True, capture_output=True)
    total = time.perf_counter() - start
    engine = 0.0
    for f in work.glob("results/*/seed*/relax/relax.json"):
        engine += json.loads(f.read_text())["wall_s"]
    for f in work.glob("results/*/seed*/G*/summary.json"):
        engine += json.loads(f.read_text())["engine_wall_s"]
    return {"dag_wall_s": total, "engine_wall_s_sum": engine,
            "overhead_fraction": (total - engine) / total}


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        rows = throughput(Path(tmp))
        dag = dag_overhead(Path(tmp) / "dag")
    table = pd.DataFrame(rows)
    one = table[(table["ranks"] == 1)].set_index("variant")
    two = table[(table["ranks"] == 2)].set_index("variant")
    prod = one.loc["production"]
    lines = [
        "# Engine throughput, 800 disks (Γ = 3, 10⁵ steps)", "",
        "| variant | ranks | steps/s | Pair % | Neigh % | Comm % | Output % | Modify % |"
        " bytes written |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for _, r in table.iterrows():
        lines.append(f"| {r['variant']} | {r['ranks']} | {r['steps_per_s']:.0f} | "
                     f"{r['pct_Pair']:.1f} | {r['pct_Neigh']:.1f} | {r['pct_Comm']:.1f} | "
                     f"{r['pct_Output']:.1f} | {r['pct_Modify']:.1f} | "
                     f"{r['bytes_written']:.3g} |")
    bare = one.loc["no outputs", "steps_per_s"]
    dense = one.loc["dense dumps"]
    lines += [
        "",
        f"- production outputs cost {100 * (1 - prod['steps_per_s'] / bare):.1f} % of the "
        "bare engine's speed; dense dumps (every 100 steps) would cost "
        f"{100 * (1 - dense['steps_per_s'] / bare):.1f} % and write "
        f"{dense['bytes_written'] / prod['bytes_written']:.0f}× the bytes.",
        f"- 2 MPI ranks: {two.loc['production', 'steps_per_s'] / prod['steps_per_s']:.2f}× the "
        "1-rank speed on the 2-core machine.",
        f"- a stage's own overhead (render, checks, summary) over its engine run: "
        f"{prod['stage_wall_s'] - prod['engine_wall_s']:.2f} s.",
        f"- the quick profile's DAG on 1 core took {dag['dag_wall_s']:.1f} s, of which the "
        f"engine {dag['engine_wall_s_sum']:.1f} s: Snakemake + analysis + figures "
        f"overhead {100 * dag['overhead_fraction']:.0f} %.",
    ]
    write_results("engine", table, "\n".join(lines), {"dag": dag})
    print("\n".join(lines))


if __name__ == "__main__":
    main()
