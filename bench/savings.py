"""What modelling only what each scene needs saves, measured.

- the single ball: the exact event-driven model against a single-disk MD run (Γ = 4.5,
  25 periods) that gives the same landing intervals;
- the narrow tube: W = 1 (50 disks) against the main system (800 disks), per period;
- relaxing once per (system, seed): the relaxation's cost against one vibrated point,
  and the saving over the default profile's sweep (12 Γ);
- dumps only at the analysis's cadence: from results/engine.csv (bench/engine.py).
Writes results/savings.{csv,json,md}.

    .venv/bin/python bench/savings.py      # about 3 minutes
    .venv/bin/python bench/savings.py --smoke --out DIR   # tiny piles, seconds
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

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
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402
from granwave.config import load_config  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
E_PW = physics.restitution(1e7, 1e4, float(physics.disk_mass(0.1, 5.0)))


@dataclass(frozen=True)
class Sizes:
    """What the benchmark runs: the single disk's periods, the two piles and how long
    each is relaxed (the config's settling guard needs >= 316096 steps for these piles)
    and shaken."""

    ball_periods: float = 25.0
    tube: tuple[float, int] = (1.0, 50)
    main: tuple[float, int] = (16.0, 800)
    relax_steps: int = 400_000
    periods: float = 0.5


SMOKE = Sizes(ball_periods=2.0, tube=(1.0, 10), main=(2.0, 30), relax_steps=300_000,
              periods=0.05)


def scene_cfgs(size: Sizes) -> dict[str, dict]:
    """The validated configs of the single disk ("one"), the tube and the main pile."""
    cfgs = {"one": scene_config({"W": 1.0, "N": 1, "Gamma": [4.5], "f": [10.0]},
                                particles={"radius_std": 0.0}, relax={"steps": 100_000},
                                vibrate={"periods": size.ball_periods})}
    for name, (width, n) in (("tube", size.tube), ("main", size.main)):
        cfgs[name] = scene_config({"W": width, "N": n, "Gamma": [3.0], "f": [10.0]},
                                  relax={"steps": size.relax_steps},
                                  vibrate={"periods": size.periods})
    return cfgs


def main(argv: Sequence[str] | None = None) -> int:
    """Measure each saving; write ``savings.*``."""
    args = bench_parser(__doc__).parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    rows = []
    start = time.perf_counter()
    bb.landing_intervals(4.5, E_PW, flights=round(size.ball_periods), transient=0)
    exact = time.perf_counter() - start
    cfgs = scene_cfgs(size)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        one = cfgs["one"]
        md = vibrate_point(one, relaxed_pile(one, root / "one"), 4.5, 10.0, root / "one_run")
        rows.append({"saving": "single ball: exact model instead of MD "
                     f"({size.ball_periods:g} periods)",
                     "cheap_s": exact, "costly_s": md["engine_wall_s"]})
        per_period = {}
        for name in ("tube", "main"):
            cfg = cfgs[name]
            start = time.perf_counter()
            restart = relaxed_pile(cfg, root / name)
            relax_s = time.perf_counter() - start
            run = vibrate_point(cfg, restart, 3.0, 10.0, root / f"{name}_run")
            per_period[name] = (run["engine_wall_s"] / size.periods,
                                relax_s / size.relax_steps)
        rows.append({"saving": f"narrow tube W = {size.tube[0]:g} instead of W = "
                     f"{size.main[0]:g}, per period",
                     "cheap_s": per_period["tube"][0], "costly_s": per_period["main"][0]})
    default = load_config(ROOT / "config.yaml")
    relax_steps = default["relax"]["steps"]
    n_main = len(default["systems"]["main"]["Gamma"])
    relax_s = per_period["main"][1] * relax_steps
    point_s = per_period["main"][0] * default["vibrate"]["periods"]
    rows.append({"saving": f"relax once, reused by {n_main} main points (default profile)",
                 "cheap_s": n_main * point_s + relax_s,
                 "costly_s": n_main * (point_s + relax_s)})
    engine = out / "engine.csv"  # bench/engine.py's, beside these results
    if engine.exists():
        e = pd.read_csv(engine).query("scene == 'main' and engine == 'lammps'")
        e = e.set_index("variant")
        rows.append({"saving": "dumps 40 per period instead of every 100 steps (10^5 steps)",
                     "cheap_s": e.loc["deck", "loop_s"],
                     "costly_s": e.loc["deck, dense dumps", "loop_s"]})
    table = pd.DataFrame(rows)
    table["factor"] = table["costly_s"] / table["cheap_s"]
    lines = ["# Modelling only what each scene needs", "",
             "| saving | cheap (s) | costly (s) | factor |", "| --- | --- | --- | --- |"]
    lines += [f"| {r['saving']} | {r['cheap_s']:.3g} | {r['costly_s']:.3g} | "
              f"{r['factor']:.1f}× |" for _, r in table.iterrows()]
    lines += ["", f"Relaxation extrapolated from {size.relax_steps:.0e} measured steps to "
              f"{relax_steps:.0e}; a vibrated point from {size.periods:g} measured period to "
              "the profile's periods."]
    write_results("savings", table, "\n".join(lines), out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
