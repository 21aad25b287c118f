"""Analysis cost against simulation cost for one paper-scale run, and the two dump readers.

Times, on one vibrated run (800 disks, 30 periods, 1201 snapshots by default):
the direct gzip-text reader and MDAnalysis's LAMMPSDUMP reader over every frame, and the
whole per-run analysis (analysis.pipeline.analyse_run); compares with the run's own
engine wall time from its summary.json. Writes results/analysis_speed.{csv,json,md}.

    .venv/bin/python bench/analysis_speed.py results/main/seed1/G3_f10   # an existing run
    .venv/bin/python bench/analysis_speed.py                             # runs one (~5 min)
    .venv/bin/python bench/analysis_speed.py --smoke --out DIR   # 30 disks, 2 periods
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.pipeline import analyse_run  # noqa: E402
from analysis.readers import iter_frames  # noqa: E402
from bench.common import (  # noqa: E402
    bench_parser,
    output_dir,
    relaxed_pile,
    scene_config,
    vibrate_point,
    write_results,
)
from bench.mda_reader import iter_frames_mdanalysis  # noqa: E402
from granwave.config import load_config  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
#: The run made when none is given: (system, top-level config keys); the smoke run's is
#: tiny (a pile of 30 disks shaken for 2 periods).
SCENE = ({"W": 16.0, "N": 800}, {})
SMOKE_SCENE = ({"W": 2.0, "N": 30}, {"relax": {"steps": 300_000}, "vibrate": {"periods": 2}})


def scene_cfg(smoke: bool = False) -> dict:
    """The validated config of the run made when none is given."""
    system, top = SMOKE_SCENE if smoke else SCENE
    return scene_config({**system, "Gamma": [3.0], "f": [10.0]}, **top)


def timed(fn: Callable[[], object]) -> float:
    """Wall seconds of ``fn()``."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main(argv: Sequence[str] | None = None) -> int:
    """Time the readers and the analysis on one run; write ``analysis_speed.*``."""
    parser = bench_parser(__doc__)
    parser.add_argument("run", nargs="?", type=Path, help="an existing run (default: run one)")
    args = parser.parse_args(argv)
    out = output_dir(args)
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        if args.run is not None:
            shutil.copytree(args.run, run)
        else:
            cfg = scene_cfg(args.smoke)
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
    write_results("analysis_speed", pd.DataFrame([row]), "\n".join(lines), out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
