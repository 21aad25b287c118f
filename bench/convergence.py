"""Convergence of the steady observables with run length and over seeds.

The main system (W = 16, N = 800, f = 10 Hz) at Γ = 2, 3, 4, three seeds, each run for
120 periods at the default profile's timestep (``accuracy: 0.01`` → dt = 1e-6 s). Shorter
runs are the same runs cut at 30 and 60 periods (a run is deterministic, so its first
30 periods *are* the 30-period run). Each cut is analysed with the pipeline's own
``analyse_run``; an observable counts as converged when its change from 60 to 120 periods
is within its seed-to-seed spread at 120 periods.

    .venv/bin/python bench/convergence.py simulate   # about 40 minutes on 2 cores
    .venv/bin/python bench/convergence.py analyse    # a few minutes

Runs live in bench/out/convergence/ (ignored by git); results in
bench/results/convergence.{csv,json,md,png}.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from decks import stages  # noqa: E402
from granwave.config import Point, load_config, relax_params, vibrate_params  # noqa: E402

OUT = Path(__file__).resolve().parent / "out" / "convergence"
GAMMAS = (2.0, 3.0, 4.0)
SEEDS = (1, 2, 3)
PERIODS = 120
CUTS = (30, 60, 120)


def config() -> dict:
    """The main system of config.yaml at the default profile's accuracy, 120 periods."""
    return load_config({
        "accuracy": 0.01, "seeds": list(SEEDS),
        "systems": {"main": {"W": 16.0, "N": 800, "Gamma": list(GAMMAS), "f": [10.0]}},
        "relax": {"steps": 500_000}, "vibrate": {"periods": PERIODS},
        "figures": {"system": "main", "U_t_gammas": [2.0, 3.0], "U_a_gammas": list(GAMMAS),
                    "c_t_gammas": list(GAMMAS), "spacetime_gamma": 3.0},
    })


def relaxed(seed: int) -> Path:
    cfg = config()
    d = OUT / f"seed{seed}"
    restart = d / "relax" / "relax.restart"
    if not (d / "relax" / "relax.json").exists():
        d.mkdir(parents=True, exist_ok=True)
        p = relax_params(cfg, "main", seed)
        stages.pack(p, d / "pack.data", d / "pack.json")
        stages.relax(p, d / "pack.data", d / "relax")
    return restart


def vibrated(seed: int, gamma: float) -> Path:
    cfg = config()
    pt = Point("main", seed, gamma, 10.0)
    d = OUT / f"seed{seed}" / pt.key
    if not (d / "summary.json").exists():
        t0 = time.perf_counter()
        stages.vibrate(vibrate_params(cfg, pt), relaxed(seed), d)
        print(f"seed {seed} Γ {gamma}: {time.perf_counter() - t0:.0f} s", flush=True)
    return d


def simulate(workers: int = 2) -> None:
    with ProcessPoolExecutor(workers) as pool:
        list(pool.map(relaxed, SEEDS))
        jobs = [(s, g) for g in GAMMAS for s in SEEDS]
        list(pool.map(vibrated, *zip(*jobs, strict=True)))


if __name__ == "__main__":
    if sys.argv[1:] == ["simulate"]:
        simulate()
    else:
        raise SystemExit("usage: convergence.py simulate | analyse")
