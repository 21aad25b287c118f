"""Extra real runs for the wave validation: the main system at Γ = 5.5 and 6.5, f = 10 Hz.

Issue 10 reports a period-4 component of V_x at Γ = 5–6.5. These two runs vibrate the
relaxed pile of bench/convergence.py (seed 1) with that script's configuration, except Γ
and 40 periods, into bench/out/waves/ (ignored by git)::

    nice -n 10 .venv/bin/python bench/waves_runs.py /path/to/seed1/relax/relax.restart
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from decks import stages  # noqa: E402
from granwave.config import load_config  # noqa: E402
from granwave.plan import Point, vibrate_params  # noqa: E402
from granwave.runs import run_dir  # noqa: E402

OUT = Path(__file__).resolve().parent / "out" / "waves"
GAMMAS = (5.5, 6.5)
PERIODS = 40


def config() -> dict:
    """bench/convergence.py's main system, at Γ = 5.5 and 6.5 for 40 periods."""
    return load_config({
        "accuracy": 0.01, "seeds": [1],
        "systems": {"main": {"W": 16.0, "N": 800, "Gamma": list(GAMMAS), "f": [10.0]}},
        "relax": {"steps": 500_000}, "vibrate": {"periods": PERIODS},
        "figures": {"system": "main", "U_t_gammas": [GAMMAS[0]], "U_a_gammas": list(GAMMAS),
                    "c_t_gammas": list(GAMMAS), "spacetime_gamma": GAMMAS[0]},
    })


def main(restart: Path) -> None:
    cfg = config()
    for gamma in GAMMAS:
        pt = Point("main", 1, gamma, 10.0)
        d = run_dir(OUT, pt.system, 1, pt.key)
        if (d / "summary.json").exists():
            continue
        t0 = time.perf_counter()
        stages.vibrate(vibrate_params(cfg, pt), restart, d)
        print(f"Γ {gamma}: {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main(Path(sys.argv[1]))
