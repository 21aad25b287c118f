"""Fig. 12's exact-ball reference: the impact search in pieces against one whole-window scan.

granwave.bouncing_ball._next_impact scans the ball's gap on the grid start + k h for its first
negative value, 4096 points a window. ``pieces`` (the code as it is) evaluates each window in
pieces of 32, 64, … points and stops at the first piece with a negative value; ``whole``
(:func:`whole_window_impact`, the search before that change, kept here as the reference)
evaluates all 4096 points every time. The grid's points are the same floats, so the two
must give the same reference to the last bit; the chattering flights of e = e_pw, whose
impact lies a few grid steps from take-off, are where the pieces save.

Times :func:`analysis.ball_reference.flights` of a profile's tube (its Γ grid, e = e_pw and
e = 0: what the Snakefile's exact_ball job computes) both ways, alternating over rounds
in one run, and checks the two tables are byte-identical. Writes
results/exact_ball.{csv,json,md}.

    .venv/bin/python bench/exact_ball.py                      # config/fast.yaml, ~6 min
    .venv/bin/python bench/exact_ball.py --config config.yaml --rounds 3
    .venv/bin/python bench/exact_ball.py --smoke --out DIR    # Γ in steps of 1, seconds
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis import ball_reference  # noqa: E402
from bench.common import bench_parser, output_dir, write_results  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave.config import layered_config, load_config  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = ("whole", "pieces")


def whole_window_impact(phi0: float, w0: float, gamma: float) -> float:
    """The impact search as one SCAN_POINTS-point scan per window (the form before the
    windows were evaluated in pieces): the reference the pieces must reproduce bit for bit.
    The same arguments and result as :func:`granwave.bouncing_ball._next_impact`."""
    curvature = 1.0 + gamma * math.cos(phi0)
    estimate = 2.0 * w0 / curvature if curvature > 0 else math.inf
    h = min(0.01, 0.25 * estimate) if w0 > 0 else 0.01
    start = h
    while start < bb.MAX_FLIGHT:
        s = start + h * np.arange(bb.SCAN_POINTS)
        neg = np.nonzero(bb._gap(s, phi0, w0, gamma) < 0)[0]
        if neg.size:
            k = int(neg[0])
            if k == 0 and start == h:
                raise RuntimeError(f"impact closer than {h:g} rad to take-off at φ = {phi0}")
            lo = s[k - 1] if k > 0 else start - h
            return brentq(bb._gap, lo, s[k], args=(phi0, w0, gamma), xtol=1e-15,
                          rtol=1e-15, maxiter=200)
        start, h = s[-1] + h, 0.01
    raise RuntimeError(f"no impact within {bb.MAX_FLIGHT:g} rad (Γ = {gamma})")


def reference(variant: str, params: dict, gammas: list[float], step: float
              ) -> tuple[pd.DataFrame, float]:
    """:func:`analysis.ball_reference.flights` with the ``variant``'s impact search, and
    its wall time (s)."""
    search = bb._next_impact
    if variant == "whole":
        bb._next_impact = whole_window_impact
    try:
        start = time.perf_counter()
        table = ball_reference.flights(params, gammas, step)
        return table, time.perf_counter() - start
    finally:
        bb._next_impact = search


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser(__doc__)
    parser.add_argument("--config", default="config/fast.yaml",
                        help="the profile whose tube's reference is timed")
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args(argv)
    out = output_dir(args)
    cfg = load_config(layered_config([str(ROOT / args.config)], {}))
    params, gammas = ball_reference.for_config(cfg)
    step = 1.0 if args.smoke else ball_reference.GAMMA_STEP
    rounds = 1 if args.smoke else args.rounds
    rows, tables = [], {}
    for r in range(rounds):  # alternating, the order reversed every other round
        for variant in (VARIANTS if r % 2 == 0 else VARIANTS[::-1]):
            tables[variant], seconds = reference(variant, params, gammas, step)
            rows.append({"round": r, "variant": variant, "seconds": seconds,
                         "flights": len(tables[variant])})
    runs = pd.DataFrame(rows)
    identical = tables["whole"].to_csv() == tables["pieces"].to_csv()
    per_round = runs.pivot(index="round", columns="variant", values="seconds")
    ratio = per_round["whole"] / per_round["pieces"]
    grid = ball_reference.gamma_grid(gammas, step)
    lines = [
        "# Fig. 12's exact-ball reference: the impact search in pieces", "",
        f"The reference of `{args.config}`'s tube system (analysis.ball_reference.flights: "
        f"Γ = {grid.min():g} … {grid.max():g} in steps of {step:g}, "
        f"{grid.size} values, e = e_pw and e = 0, {ball_reference.FLIGHTS_PER_GAMMA} steady "
        f"flights each after 200 transient ones), {rounds} alternating rounds in one run.",
        "", "| variant | median (s) | min–max (s) |", "|---|---|---|"]
    for v in VARIANTS:
        t = runs.loc[runs["variant"] == v, "seconds"]
        lines.append(f"| {v} | {t.median():.1f} | {t.min():.1f}–{t.max():.1f} |")
    lines += ["", f"Speed-up, whole over pieces per round: median {ratio.median():.2f} "
              f"({ratio.min():.2f}–{ratio.max():.2f}). The two references "
              f"{'are byte-identical' if identical else 'DIFFER'} ({len(tables['pieces'])} "
              "flights)."]
    write_results("exact_ball", runs, "\n".join(lines),
                  {"config": args.config, "identical": bool(identical),
                   "speedup_median": float(ratio.median())}, out=out)
    print("\n".join(lines))
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
