"""What a Snakemake job costs before its work starts: the Snakefile's imports, per process.

Snakemake runs each ``run:`` job of a local workflow in a process of its own that parses
the Snakefile again, so every pack, relax, vibrate, analyse, aggregate and figures job
pays the Snakefile's imports once more (the main process once). Measured here, in one run
and alternating, in fresh processes:

- ``lazy``: the Snakefile's imports as they are (the drawing modules, scipy.signal and
  scipy.ndimage imported only where they are used);
- ``eager``: the same plus what the Snakefile pulled in before that change (matplotlib
  with the three figure modules, scipy.signal, scipy.ndimage, scipy.special).

The difference times the number of jobs of each profile (from a dry run) is the CPU time
the change saves per profile. Writes results/job_overhead.{csv,json,md}.

    .venv/bin/python bench/job_overhead.py                 # ~1 min
    .venv/bin/python bench/job_overhead.py --smoke --out DIR   # one repeat, one profile
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import bench_parser, output_dir, write_results  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
#: The Snakefile's own import lines (its header).
SNAKEFILE_IMPORTS = (
    "from granwave.config import ConfigError, layered_config, load_config\n"
    "from granwave import plan, formats, runs, preflight, yamlio\n"
    "from decks import stages\n"
    "from analysis import figure_registry, pipeline, sweep\n")
#: What the Snakefile imported on top before the drawing modules and scipy went lazy.
EAGER_EXTRA = ("import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot\n"
               "from analysis import figures, sweep_figures, landing_figures\n"
               "import scipy.signal, scipy.ndimage, scipy.special\n")
VARIANTS = {"lazy": SNAKEFILE_IMPORTS, "eager": SNAKEFILE_IMPORTS + EAGER_EXTRA}
#: Profiles whose job counts the saving is projected onto (config file, label).
PROFILES = (("config.yaml", "default"), ("config/phase.yaml", "phase"),
            ("config/hysteresis.yaml", "hysteresis"), ("config/fast.yaml", "fast"))


def import_seconds(code: str) -> float:
    """Wall time (s) of a fresh Python process running ``code`` in the repository."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
    return time.perf_counter() - start


def job_count(configfile: str) -> int:
    """The number of jobs a dry run of ``configfile`` plans from scratch (rule ``all``
    excluded: it runs in the main process)."""
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-n", "--quiet",
         "rules", "--cores", "2", "--configfile", str(ROOT / configfile), "--forceall",
         "--directory", str(ROOT)], capture_output=True, text=True, check=True, cwd=ROOT)
    counts = {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", proc.stdout, re.M)}
    return sum(n for rule, n in counts.items() if rule not in ("total", "all"))


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser(__doc__)
    parser.add_argument("--repeats", type=int, default=8)
    args = parser.parse_args(argv)
    out = output_dir(args)
    repeats = 1 if args.smoke else args.repeats
    profiles = PROFILES[-1:] if args.smoke else PROFILES
    import_seconds(SNAKEFILE_IMPORTS)  # warm the page cache and the .pyc files
    times: dict[str, list[float]] = {name: [] for name in VARIANTS}
    for _ in range(repeats):  # alternating: a noisy machine moves both alike
        for name, code in VARIANTS.items():
            times[name].append(import_seconds(code))
    rows = [{"variant": name, "repeats": repeats, "median_s": float(np.median(t)),
             "min_s": float(np.min(t)), "max_s": float(np.max(t))}
            for name, t in times.items()]
    saved = rows[1]["median_s"] - rows[0]["median_s"]
    projected = []
    for configfile, label in profiles:
        jobs = job_count(configfile)
        projected.append({"profile": label, "jobs": jobs, "processes": jobs + 1,
                          "saved_cpu_s": saved * (jobs + 1)})
    table = pd.DataFrame(rows)
    lines = ["# Job overhead: the Snakefile's imports per process", "",
             f"Fresh processes, {repeats} alternating repeats each (median, min–max):", "",
             "| imports | median (s) | min–max (s) |", "|---|---|---|"]
    lines += [f"| {r['variant']} | {r['median_s']:.2f} | {r['min_s']:.2f}–{r['max_s']:.2f} |"
              for r in rows]
    lines += ["", f"Saved per process: {saved:.2f} s. Every job parses the Snakefile again:",
              "", "| profile | jobs | CPU saved (s) |", "|---|---|---|"]
    lines += [f"| {p['profile']} | {p['jobs']} | {p['saved_cpu_s']:.0f} |" for p in projected]
    write_results("job_overhead", table, "\n".join(lines),
                  {"saved_per_process_s": saved, "profiles": projected}, out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
