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

import hashlib
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.fields import FIELD_NAMES  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from bench.common import write_results  # noqa: E402
from decks import stages  # noqa: E402
from granwave.config import load_config  # noqa: E402
from granwave.formats import (  # noqa: E402
    RELAX_DIR,
    RELAX_RESTART,
    RELAX_SUMMARY,
    SUMMARY,
    read_json,
    write_json,
)
from granwave.plan import Point, relax_params, vibrate_params  # noqa: E402
from granwave.runs import pile_dir, run_dir  # noqa: E402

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
    d = pile_dir(OUT, "main", seed)
    restart = d / RELAX_DIR / RELAX_RESTART
    if not (d / RELAX_DIR / RELAX_SUMMARY).exists():
        d.mkdir(parents=True, exist_ok=True)
        p = relax_params(cfg, "main", seed)
        stages.pack(p, d / "pack.data", d / "pack.json")
        stages.relax(p, d / "pack.data", d / "relax")
    return restart


def vibrated(seed: int, gamma: float) -> Path:
    cfg = config()
    pt = Point("main", seed, gamma, 10.0)
    d = run_dir(OUT, pt.system, seed, pt.key)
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


#: The observables whose convergence is judged.
OBSERVABLES = (*(f"r_{n}" for n in FIELD_NAMES), "tau_over_T", "tau_floor_over_T", "peak_U",
               "collision_velocity", "flight_median_over_T",
               # the wave orders grow with the steady periods (line power over noise); the
               # surface pattern's amplitudes and λ do not (30-period cuts are too short
               # for the classifier's 28 steady periods: NaN there)
               "wave_amplitude", "wave_amplitude_half", "wave_amplitude_quarter",
               "wave_wavelength")
#: What is recorded beside them: which part of the run they average.
CONTEXT = ("transient_over_T", "steady_periods", "n_collisions", "n_correlation_collisions",
           "steady_reason", "wave_state", "tau_censored")


#: Observables of each analysed cut, reused while the run and the analysis code are
#: unchanged.
CACHE = Path(tempfile.gettempdir()) / "granwave_convergence"


def analyse_cut(seed: int, gamma: float, periods: int) -> dict:
    """The pipeline's observables of one run cut at ``periods`` (outputs thrown away)."""
    run = run_dir(OUT, "main", seed, Point("main", seed, gamma, 10.0).key)
    cached = CACHE / f"seed{seed}_{run.name}_{periods}.json"
    code = sorted((Path(__file__).resolve().parent.parent / "analysis").glob("*.py"))
    stamp = f"{(run / 'summary.json').stat().st_mtime}:" + hashlib.sha1(
        b"".join(p.read_bytes() for p in [Path(__file__).resolve(), *code])).hexdigest()
    if cached.exists() and read_json(cached).get("stamp") == stamp:
        obs = read_json(cached)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            obs = analyse_run(run, config()["analysis"], until_periods=periods,
                              out_dir=Path(tmp))
        CACHE.mkdir(parents=True, exist_ok=True)
        write_json(cached, {**obs, "stamp": stamp})
    return {"seed": seed, "Gamma": gamma, "periods": periods,
            **{k: obs.get(k, np.nan) for k in (*OBSERVABLES, *CONTEXT)}}


def verdicts(table: pd.DataFrame) -> pd.DataFrame:
    """Per Γ and observable: seed means at 60 and 120 periods (over the seeds analysed at
    both), the seed-to-seed std at 120 and whether |mean(120) − mean(60)| ≤ std(120):
    "yes", "no", or "n/a" with fewer than two seeds analysed at both lengths."""
    rows = []
    for gamma, g in table.groupby("Gamma"):
        for name in OBSERVABLES:
            at = {n: g.loc[g["periods"] == n].set_index("seed")[name].astype(float)
                  for n in CUTS}
            both = at[60].dropna().index.intersection(at[120].dropna().index)
            # the change on the seeds analysed at both lengths (a refused seed would
            # otherwise shift the mean), against the spread over seeds at 120 periods
            m60, m120 = at[60][both].mean(), at[120][both].mean()
            sd = at[120].std(ddof=1)
            seeds = len(both)
            ok = ("n/a" if seeds < 2 or not np.isfinite(sd)
                  else "yes" if abs(m120 - m60) <= sd else "no")
            rows.append({"Gamma": gamma, "observable": name, "mean_30": at[30].mean(),
                         "mean_60": m60, "mean_120": m120, "std_120": sd,
                         "seeds_120": int(at[120].notna().sum()),
                         "change_60_120": m120 - m60, "converged": ok})
    return pd.DataFrame(rows)


def figure(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 4, figsize=(14, 11), sharex=True)
    for ax, name in zip(axes.flat, OBSERVABLES, strict=False):
        for (gamma, seed), g in table.groupby(["Gamma", "seed"]):
            colour = {2.0: "tab:blue", 3.0: "tab:orange", 4.0: "tab:green"}.get(gamma, "k")
            ax.plot(g["periods"], g[name], "o-", color=colour, alpha=0.7, lw=0.8,
                    label=f"Γ = {gamma:g}" if seed == SEEDS[0] else None)
        ax.set_title(name, fontsize=9)
        ax.set_xscale("log")
        ax.minorticks_off()
        ax.set_xticks(CUTS, [str(c) for c in CUTS])
    axes.flat[0].legend(frameon=False, fontsize=8)
    for ax in axes.flat[len(OBSERVABLES):]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("periods analysed")
    fig.suptitle("Steady observables against run length, 3 seeds (lines) per Γ")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def analyse() -> None:
    """Analyse every finished run at each cut; write bench/results/convergence.*."""
    jobs = [(s, g, n) for g in GAMMAS for s in SEEDS for n in CUTS
            if (run_dir(OUT, "main", s, Point("main", s, g, 10.0).key) / SUMMARY).exists()]
    table = pd.DataFrame([analyse_cut(*job) for job in jobs])
    verdict = verdicts(table)
    from bench.common import RESULTS

    RESULTS.mkdir(parents=True, exist_ok=True)
    figure(table, RESULTS / "convergence.png")
    runs = table[["Gamma", "seed", "periods", "transient_over_T", "steady_periods",
                  "n_collisions", "n_correlation_collisions", "steady_reason"]]
    judged = verdict[verdict["converged"] != "n/a"]
    overall = judged.groupby("observable", sort=False)["converged"].agg(
        lambda v: "yes" if (v == "yes").all() else "no")
    gammas = ", ".join(f"{g:g}" for g in sorted(judged["Gamma"].unique()))
    lines = [
        "# Convergence of the steady observables", "",
        f"Main system (W = 16, N = 800, f = 10 Hz), dt = 1e-6 s, seeds {list(SEEDS)}; each run "
        f"analysed over its first {', '.join(map(str, CUTS))} periods by analyse_run "
        "(transient auto, measured per cut). Converged: |mean(120) − mean(60)| ≤ the "
        "seed-to-seed std at 120 periods.", "",
        "## Transient and steady landings per run and cut", "",
        runs.to_markdown(index=False, floatfmt=".3g"), "",
        "## Verdict per observable and Γ", "",
        verdict.to_markdown(index=False, floatfmt=".3g"), "",
        f"## Converged at every Γ with at least two seeds (Γ = {gammas})", "",
        *(f"- {name}: {ok}" for name, ok in overall.items()),
    ]
    table.to_csv(RESULTS / "convergence_runs.csv", index=False)
    write_results("convergence", verdict, "\n".join(lines),
                  {"runs": table.to_dict("records"), "cuts": list(CUTS)})


if __name__ == "__main__":
    if sys.argv[1:] == ["simulate"]:
        simulate()
    elif sys.argv[1:] == ["analyse"]:
        analyse()
    else:
        raise SystemExit("usage: convergence.py simulate | analyse")
