"""Analysis cost against simulation cost for one paper-scale run, and the two dump readers.

Times, on one vibrated run (800 disks, 30 periods, 1201 snapshots by default):
the direct gzip-text reader and MDAnalysis's LAMMPSDUMP reader over every frame, and the
whole per-run analysis (analysis.pipeline.analyse_run); compares with the run's own
engine wall time from its summary.json. Writes results/analysis_speed.{csv,json,md}.

    .venv/bin/python bench/analysis_speed.py results/main/seed1/G3_f10   # an existing run
    .venv/bin/python bench/analysis_speed.py                             # runs one (~5 min)
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.pipeline import analyse_run  # noqa: E402
from analysis.readers import iter_frames  # noqa: E402
from bench.common import relaxed_pile, scene_config, vibrate_point, write_results  # noqa: E402
from bench.mda_reader import iter_frames_mdanalysis  # noqa: E402
from granwave.config import load_config  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        if len(sys.argv) > 1:
            run = Path(tmp) / "run"
            shutil.copytree(sys.argv[1], run)
        else:
            cfg = scene_config({"W": 16.0, "N": 800, "Gamma": [3.0], "f": [10.0]})
            run = Path(tmp) / "run"
            vibrate_point(cfg, relaxed_pile(cfg, Path(tmp) / "pile"), 3.0, 10.0, run)
        summary = json.loads((run / "summary.json").read_text())
        dump = run / "dump.lammpstrj.gz"
        frames = sum(1 for _ in iter_frames(dump))
        direct = timed(lambda: sum(1 for _ in iter_frames(dump)))
        mda = timed(lambda: sum(1 for _ in iter_frames_mdanalysis(dump)))
        opts = load_config(ROOT / "config.yaml")["analysis"]
        analysis = timed(lambda: analyse_run(run, opts))
    row = {"atoms": summary["atoms"], "steps": summary["steps"], "frames": frames,
           "dump_bytes": summary["bytes"]["dump.lammpstrj.gz"],
           "simulation_s": summary["engine_wall_s"], "reader_direct_s": direct,
           "reader_mdanalysis_s": mda, "analysis_s": analysis,
           "analysis_over_simulation": analysis / summary["engine_wall_s"],
           "mdanalysis_over_direct": mda / direct}
    lines = ["# Analysis cost, one paper-scale run", "",
             f"- {row['atoms']} disks, {row['steps']:.3g} steps, {frames} snapshots "
             f"({row['dump_bytes'] / 1e6:.0f} MB gzip text)",
             f"- simulation {row['simulation_s']:.0f} s; whole analysis {analysis:.2f} s "
             f"= {100 * row['analysis_over_simulation']:.2f} % of it",
             f"- reading every frame: direct {direct:.2f} s, MDAnalysis {mda:.2f} s "
             f"({row['mdanalysis_over_direct']:.1f}× slower): the direct reader is the default"]
    write_results("analysis_speed", pd.DataFrame([row]), "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
