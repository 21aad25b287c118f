"""Analyse a finished profile's runs again with this tree's code and compare every output.

Usage::

    .venv/bin/python bench/reanalyse_profile.py RESULTS OUT

RESULTS is a profile's ``results/`` folder (with its ``config.yaml`` beside it), OUT a
fresh folder. Each run is analysed into OUT with the config's ``analysis`` section, the
sweep tables are rebuilt in the Snakefile's order, and each per-run file and table is
compared byte for byte with the profile's own. This is how a change that must not move a
number (a restructuring) is shown not to (issue 16: 20 runs, 140 files, 5 tables
identical). Its size is its input's: tests/test_bench_smoke.py runs it on a tiny profile.
"""

from __future__ import annotations

import argparse
import filecmp
import sys
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis import pipeline  # noqa: E402
from analysis.sweep import aggregate  # noqa: E402
from granwave.config import layered_config, load_config  # noqa: E402
from granwave.formats import SWEEP_TABLES  # noqa: E402
from granwave.plan import points  # noqa: E402
from granwave.runs import run_dir  # noqa: E402

TABLES = tuple(SWEEP_TABLES.values())  # in the order sweep.aggregate takes them


def reanalyse(before: Path, after: Path) -> int:
    """Analyse the profile ``before`` (its results/) into ``after`` and compare; 0 if every
    per-run file is identical (the tables are reported)."""
    cfg = load_config(layered_config([before.parent / "config.yaml"], {}))
    observables, same, differ = [], 0, []
    for pt in points(cfg):  # the order of the aggregate rule's inputs
        run = run_dir(before, pt.system, pt.seed, pt.key)
        out = run_dir(after, pt.system, pt.seed, pt.key)
        pipeline.analyse_run(run, cfg["analysis"], out_dir=out)
        observables.append(out / "observables.json")
        for name in pipeline.RUN_OUTPUTS:
            if (run / name).exists() and filecmp.cmp(run / name, out / name, shallow=False):
                same += 1
            else:
                differ.append(str(out / name))
    aggregate(observables, *[after / t for t in TABLES])
    for t in TABLES:
        if not (before / t).exists():  # a profile run before the table existed
            print(f"{t}: new (not in {before})")
            continue
        same_table = filecmp.cmp(before / t, after / t, shallow=False)
        print(f"{t}: {'identical' if same_table else 'DIFFERENT'}")
    print(f"{len(observables)} runs: {same} per-run files identical, {len(differ)} not: "
          f"{differ[:5]}")
    return 0 if not differ else 1


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: RESULTS OUT."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").strip().splitlines()[0])
    parser.add_argument("results", type=Path, help="a finished profile's results/ folder")
    parser.add_argument("out", type=Path, help="a fresh folder for the new analysis")
    args = parser.parse_args(argv)
    return reanalyse(args.results, args.out)


if __name__ == "__main__":
    sys.exit(main())
