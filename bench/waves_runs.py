"""Extra real runs for the wave validation: the main system at Γ = 5.5 and 6.5, f = 10 Hz.

Issue 10 reports a period-4 component of V_x at Γ = 5–6.5. These two runs vibrate the
relaxed pile of bench/convergence.py (seed 1) with that script's configuration, except Γ
and 40 periods, into bench/out/waves/ (ignored by git; with ``--out DIR``:
DIR/out/waves)::

    nice -n 10 .venv/bin/python bench/waves_runs.py \
        bench/out/convergence/main/seed1/relax/relax.restart
    .venv/bin/python bench/waves_runs.py --smoke --out DIR \
        DIR/out/convergence/main/seed1/relax/relax.restart

With ``--smoke`` the pile is bench/convergence.py's smoke pile (``convergence.py --smoke
--out DIR simulate``) and the runs are 2 periods.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench import convergence  # noqa: E402
from bench.common import bench_parser, output_dir, runs_dir  # noqa: E402
from decks import stages  # noqa: E402
from granwave.plan import Point, vibrate_params  # noqa: E402
from granwave.runs import run_dir  # noqa: E402

GAMMAS = (5.5, 6.5)
PERIODS = 40
SMOKE_PERIODS = 2


def config(smoke: bool = False) -> dict:
    """bench/convergence.py's main system (its smoke one with ``smoke``), at Γ = 5.5 and
    6.5 for 40 periods (smoke: 2)."""
    base = convergence.SMOKE if smoke else convergence.Sizes()
    periods = SMOKE_PERIODS if smoke else PERIODS
    # one cut: the run length; the pile's system, relaxation and accuracy stay
    return convergence.config(dataclasses.replace(base, gammas=GAMMAS, cuts=(periods,)))


def main(argv: Sequence[str] | None = None) -> int:
    """Vibrate the given relaxed pile at each Γ (runs already there are kept)."""
    parser = bench_parser(__doc__)
    parser.add_argument("restart", type=Path, help="bench/convergence.py's seed-1 relax.restart")
    args = parser.parse_args(argv)
    out = runs_dir(output_dir(args), "waves")
    cfg = config(args.smoke)
    for gamma in GAMMAS:
        pt = Point("main", 1, gamma, 10.0)
        d = run_dir(out, pt.system, 1, pt.key)
        if (d / "summary.json").exists():
            continue
        t0 = time.perf_counter()
        stages.vibrate(vibrate_params(cfg, pt), args.restart, d)
        print(f"Γ {gamma}: {time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
