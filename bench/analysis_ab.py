"""The per-run analysis job, this checkout against an earlier revision, on finished runs.

Each timing is what a Snakemake analyse job costs: a fresh Python process that imports the
analysis and runs analysis.pipeline.analyse_run on a copy of the run (its outputs removed),
so that import costs count. ``--against REV`` is checked out into a temporary git
worktree, whose code the process imports (its working directory comes first on sys.path).
Rounds alternate the two, the order reversed every other round, so that a drift in the
machine's load moves both alike; the process's CPU time (user + system) is recorded beside
the wall time. Every output file of every run is compared byte for byte between the two:
a speed change must not change a number. Writes results/<name>.{csv,json,md} (default analysis_ab).

    .venv/bin/python bench/analysis_ab.py --against REV --config CONFIG [--name NAME] RUN …
    .venv/bin/python bench/analysis_ab.py --smoke --out DIR    # a 30-disk run, HEAD
"""

from __future__ import annotations

import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.pipeline import RUN_OUTPUTS  # noqa: E402
from bench.analysis_speed import scene_cfg  # noqa: E402
from bench.common import (  # noqa: E402
    bench_parser,
    output_dir,
    relaxed_pile,
    vibrate_point,
    write_results,
)
from granwave.config import layered_config, load_config  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
#: The analysis job, as a fresh process runs it: argv = the analysis options (JSON), the
#: run folder.
JOB = ("import json, sys\nfrom pathlib import Path\n"
       "import analysis\nfrom analysis.pipeline import analyse_run\n"
       "analyse_run(Path(sys.argv[2]), json.loads(sys.argv[1]))\n"
       "print(Path(analysis.__file__).resolve().parent.parent)\n")


def analyse_in(code: Path, opts: str, run: Path, work: Path) -> tuple[float, float, Path]:
    """Analyse a copy of ``run`` in ``work`` with the code of ``code`` in a fresh process:
    (wall s, CPU s of the process, the copy)."""
    copy = work / run.name
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(run, copy, ignore=shutil.ignore_patterns(*RUN_OUTPUTS))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", JOB, opts, str(copy)], cwd=code, check=True,
                          capture_output=True, text=True)
    wall = time.perf_counter() - start
    imported = Path(proc.stdout.strip().splitlines()[-1])
    if imported != code.resolve():
        raise RuntimeError(f"the job in {code} imported the analysis of {imported}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, copy


def differing(a: Path, b: Path) -> list[str]:
    """The analysis outputs whose bytes differ between two analysed copies of a run."""
    return [n for n in RUN_OUTPUTS if (a / n).read_bytes() != (b / n).read_bytes()]


def compare(against: str, opts: dict, runs: list[Path], rounds: int, tmp: Path
            ) -> tuple[pd.DataFrame, dict[str, list[str]]]:
    """Every run analysed ``rounds`` times with each code, alternating: the timings, and per
    run the outputs that differ between the two codes."""
    tree = tmp / "against"
    subprocess.run(["git", "worktree", "add", "--detach", "--quiet", str(tree), against],
                   cwd=ROOT, check=True)
    codes = {"this": ROOT, against: tree}
    opts_json = json.dumps(opts)
    rows, diffs = [], {}
    try:
        for r in range(rounds):
            order = list(codes) if r % 2 == 0 else list(codes)[::-1]
            for run in runs:
                copies = {}
                for label in order:
                    wall, cpu, copies[label] = analyse_in(codes[label], opts_json, run,
                                                          tmp / label)
                    rows.append({"round": r, "run": str(run), "code": label,
                                 "wall_s": wall, "cpu_s": cpu})
                diffs[str(run)] = differing(copies["this"], copies[against])
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT,
                       check=False)
    return pd.DataFrame(rows), diffs


def identical(diffs: dict[str, list[str]]) -> bool:
    """Whether no output of any run differs between the two codes."""
    return all(not d for d in diffs.values())


def summary(table: pd.DataFrame, diffs: dict[str, list[str]], against: str,
            config: Path | str, rounds: int) -> str:
    """The report: per code the median wall and CPU time per run, their ratio per round,
    and the byte comparison."""
    per = table.groupby(["round", "run", "code"])[["wall_s", "cpu_s"]].first().unstack("code")
    lines = [f"# The analysis job: this checkout against {against}", "",
             f"{table['run'].nunique()} runs analysed {rounds} times with each code, "
             f"alternating, each a fresh process (imports included) with {config}'s "
             "analysis options.", "",
             "| code | wall median (s) | CPU median (s) |", "|---|---|---|"]
    for code in ("this", against):
        sel = table[table["code"] == code]
        lines.append(f"| {code} | {sel['wall_s'].median():.2f} | {sel['cpu_s'].median():.2f} |")
    ratio_wall = per["wall_s"][against] / per["wall_s"]["this"]
    ratio_cpu = per["cpu_s"][against] / per["cpu_s"]["this"]
    lines += ["", f"Speed-up ({against} over this, per run and round): wall median "
              f"{ratio_wall.median():.2f} ({ratio_wall.min():.2f}–{ratio_wall.max():.2f}), "
              f"CPU median {ratio_cpu.median():.2f} ({ratio_cpu.min():.2f}–"
              f"{ratio_cpu.max():.2f}).", "",
              "Outputs: " + ("every output of every run byte-identical." if identical(diffs) else
                             "DIFFER: " + json.dumps(diffs))]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = bench_parser(__doc__)
    parser.add_argument("runs", nargs="*", type=Path, help="finished run folders")
    parser.add_argument("--against", default="HEAD", help="the git revision to compare with")
    parser.add_argument("--config", type=Path, default=ROOT / "config.yaml",
                        help="the profile whose analysis options the runs were analysed with")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--name", default="analysis_ab", help="the results' file stem")
    args = parser.parse_args(argv)
    out = output_dir(args)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        runs, rounds = [r.resolve() for r in args.runs], args.rounds
        if args.smoke:
            cfg, rounds = scene_cfg(smoke=True), 1
            runs = [tmp / "runs" / "G3_f10"]
            vibrate_point(cfg, relaxed_pile(cfg, tmp / "pile"), 3.0, 10.0, runs[0])
            opts = cfg["analysis"]
        else:
            opts = load_config(layered_config([str(args.config)], {}))["analysis"]
        if not runs:
            parser.error("give the finished runs to analyse (or --smoke)")
        table, diffs = compare(args.against, opts, runs, rounds, tmp)
    config = "the smoke scene" if args.smoke else args.config
    text = summary(table, diffs, args.against, config, rounds)
    write_results(args.name, table, text, {"against": args.against, "differ": diffs},
                  out=out)
    print(text)
    return 0 if identical(diffs) else 1


if __name__ == "__main__":
    sys.exit(main())
