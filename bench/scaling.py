"""Scaling: cost per particle-step against N, MPI ranks, and fan-out of independent points.

- N = 800, 3200, 12800 disks (W = 16, 64, 256 at the paper's depth), vibrated at Γ = 3
  for 2·10⁴ steps on 1 and 2 MPI ranks: engine seconds per particle-step;
- two independent 800-disk points one after the other and both at once (2 cores): the
  fan-out efficiency;
- from these, the projected wall time of a dense phase diagram (40 Γ × 5 f × 3 seeds,
  30 periods each at f = 10 Hz) on this machine and on M cluster nodes.
Writes results/scaling.{csv,json,md} and scaling.png.

    .venv/bin/python bench/scaling.py       # about 15 minutes
    .venv/bin/python bench/scaling.py --smoke --out DIR   # 40 and 10 disks, 10⁴ steps
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import (  # noqa: E402
    bench_parser,
    output_dir,
    relaxed_pile,
    scene_config,
    vibrate_point,
    write_results,
)

#: The default timestep's steps per period at f = 10 Hz (the runs' lengths are in steps).
STEPS_PER_PERIOD = 200_000


@dataclass(frozen=True)
class Sizes:
    """The piles (W, N; the first is the reference of the projections and the fan-out),
    the steps each is shaken for, and their relaxation (the config's settling guard needs
    >= 316096 steps at these depths)."""

    sizes: tuple[tuple[float, int], ...] = ((16.0, 800), (64.0, 3200), (256.0, 12800))
    steps: int = 20_000
    relax_steps: int = 400_000


#: Seconds: 40 and 10 disks, 10⁴ steps (two snapshot intervals).
SMOKE = Sizes(sizes=((2.0, 40), (1.0, 10)), steps=10_000, relax_steps=300_000)


def cfg_for(width: float, n: int, size: Sizes, ranks: int = 1) -> dict[str, Any]:
    """The validated config of the pile (W, N) shaken for ``size.steps`` on ``ranks``."""
    return scene_config({"W": width, "N": n, "Gamma": [3.0], "f": [10.0]},
                        relax={"steps": size.relax_steps}, engine={"mpi_ranks": ranks},
                        vibrate={"periods": size.steps / STEPS_PER_PERIOD})


def one_point(width: float, n: int, ranks: int, root: Path, tag: str, size: Sizes) -> float:
    """Shake the relaxed pile (W, N) on ``ranks``; the engine's wall time (s)."""
    cfg = cfg_for(width, n, size, ranks)
    s = vibrate_point(cfg, relaxed_pile(cfg_for(width, n, size), root / f"pile{n}"), 3.0,
                      10.0, root / f"run{n}_{ranks}_{tag}")
    return s["engine_wall_s"]


def main(argv: Sequence[str] | None = None) -> int:
    """Cost against N and ranks, the fan-out, the projections; write ``scaling.*``."""
    args = bench_parser(__doc__).parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    ref_w, ref_n = size.sizes[0]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for width, n in size.sizes:
            relaxed_pile(cfg_for(width, n, size), root / f"pile{n}")
            for ranks in (1, 2):
                wall = one_point(width, n, ranks, root, "solo", size)
                rows.append({"N": n, "ranks": ranks, "steps": size.steps,
                             "engine_wall_s": wall,
                             "particle_step_s": wall * ranks / (n * size.steps),
                             "steps_per_s": size.steps / wall})
                print(rows[-1], flush=True)
        start = time.perf_counter()
        for k in range(2):
            one_point(ref_w, ref_n, 1, root, f"seq{k}", size)
        sequential = time.perf_counter() - start
        start = time.perf_counter()
        with ProcessPoolExecutor(2) as pool:
            list(pool.map(one_point, [ref_w] * 2, [ref_n] * 2, [1] * 2, [root] * 2,
                          ["par0", "par1"], [size] * 2))
        parallel = time.perf_counter() - start
    table = pd.DataFrame(rows)
    fan_out = sequential / parallel  # speed-up of two points at once, out of 2
    cost = float(table.query(f"N == {ref_n} and ranks == 1")["particle_step_s"].iloc[0])
    points = 40 * 5 * 3
    steps = 30 * 200_000
    serial_s = points * 800 * steps * cost
    projections = [{"where": "this machine (2 cores, fan-out)",
                    "hours": serial_s / fan_out / 3600}]
    point_s = 800 * steps * cost
    projections += [{"where": f"cluster, {m} node{'s' if m > 1 else ''} × 32 cores", "hours":
                     math.ceil(points / (32 * m)) * point_s * 1.1 / 3600} for m in (1, 4, 16)]
    lines = ["# Scaling", "",
             "| N | ranks | steps/s | s per particle-step |", "| --- | --- | --- | --- |"]
    lines += [f"| {int(r['N'])} | {int(r['ranks'])} | {r['steps_per_s']:.0f} | "
              f"{r['particle_step_s']:.3g} |" for _, r in table.iterrows()]
    lines += ["", f"Two independent {ref_n}-disk points: {sequential:.1f} s one after the other, "
              f"{parallel:.1f} s at once: fan-out speed-up {fan_out:.2f} of 2.", "",
              f"Projected dense phase diagram ({points} points × {steps:.0e} steps × 800 "
              f"disks = {serial_s / 3600:.0f} core-hours at {cost:.3g} s per particle-step):",
              "", "| where | wall time (h) |", "| --- | --- |"]
    lines += [f"| {p['where']} | {p['hours']:.1f} |" for p in projections]
    lines += ["", "Cluster rows: whole points per core (ceil(points / cores) in a row), 10 % "
              "scheduling overhead. 2 ranks at 800 disks gain nothing in a 2·10⁴-step run "
              "(MPI start-up); bench/engine.py measures 1.56× over 10⁵ steps."]
    figure(table, out)
    write_results("scaling", table, "\n".join(lines),
                  {"sequential_s": sequential, "parallel_s": parallel, "fan_out": fan_out,
                   "projections": projections}, out=out)
    print("\n".join(lines))
    return 0


def figure(table: pd.DataFrame, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for ranks, d in table.groupby("ranks"):
        ax.loglog(d["N"], d["particle_step_s"] * 1e9, "o-", label=f"{ranks} rank(s)")
    ax.set_xlabel("disks N")
    ax.set_ylabel("core-ns per particle-step")
    sizes = sorted(table["N"].unique())
    ax.set_xticks(np.array(sizes), [str(n) for n in sizes])
    ax.legend(frameon=False)
    ax.set_title("Engine cost per particle-step")
    fig.savefig(out / "scaling.png", dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
