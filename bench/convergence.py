"""Convergence of the steady observables with run length and over seeds.

The main system (W = 16, N = 800, f = 10 Hz) at Γ = 2, 3, 4, three seeds, each run for
120 periods at the default profile's timestep (``accuracy: 0.01`` → dt = 1e-6 s). Shorter
runs are the same runs cut at 30 and 60 periods (a run is deterministic, so its first
30 periods *are* the 30-period run). Each cut is analysed with the pipeline's own
``analyse_run``; an observable counts as converged when its change from 60 to 120 periods
is within its seed-to-seed spread at 120 periods.

    .venv/bin/python bench/convergence.py simulate   # about 40 minutes on 2 cores
    .venv/bin/python bench/convergence.py analyse    # a few minutes
    .venv/bin/python bench/convergence.py --smoke --out DIR simulate   # then analyse

Runs live in bench/out/convergence/ (ignored by git; with ``--out DIR``: DIR/out/convergence);
results in bench/results/convergence.{csv,json,md,png} (or DIR).
"""

from __future__ import annotations

import hashlib
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.fields import FIELD_NAMES  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from bench.common import RESULTS, bench_parser, output_dir, runs_dir, write_results  # noqa: E402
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

#: Where the measured runs live.
OUT = runs_dir(RESULTS, "convergence")


@dataclass(frozen=True)
class Sizes:
    """The sweep: Γ, seeds, cuts (periods analysed; the last is the run length, the one
    before it the default profile's length), the main system (W, N), its relaxation,
    the accuracy and analysis options over config.yaml's defaults."""

    gammas: tuple[float, ...] = (2.0, 3.0, 4.0)
    seeds: tuple[int, ...] = (1, 2, 3)
    cuts: tuple[int, ...] = (30, 60, 120)
    system: tuple[float, int] = (16.0, 800)
    relax_steps: int = 500_000
    accuracy: float = 0.01
    analysis: dict[str, Any] = field(default_factory=dict)

    @property
    def periods(self) -> int:
        """The run length."""
        return self.cuts[-1]


#: Seconds: 30 disks at Γ = 3, two seeds (the fewest with a spread), 6 periods at
#: dt = 2e-6 s cut at 2, 4, 6; a fixed 1-period transient (too short to measure one).
SMOKE = Sizes(gammas=(3.0,), seeds=(1, 2), cuts=(2, 4, 6), system=(2.0, 30),
              relax_steps=100_000, accuracy=0.02,
              analysis={"transient": 1, "min_steady_periods": 1, "n_collisions": 3})


def config(size: Sizes | None = None) -> dict:
    """The main system of config.yaml at the default profile's accuracy, ``size``'s
    periods (120 by default)."""
    size = size or Sizes()
    width, n = size.system
    gammas = list(size.gammas)
    return load_config({
        "accuracy": size.accuracy, "seeds": list(size.seeds),
        "systems": {"main": {"W": width, "N": n, "Gamma": gammas, "f": [10.0]}},
        "relax": {"steps": size.relax_steps}, "vibrate": {"periods": size.periods},
        "figures": {"system": "main", "U_t_gammas": gammas[:2], "U_a_gammas": gammas,
                    "c_t_gammas": gammas, "spacetime_gamma": gammas[min(1, len(gammas) - 1)]},
        **({"analysis": size.analysis} if size.analysis else {}),
    })


def relaxed(seed: int, size: Sizes | None = None, runs: Path = OUT) -> Path:
    """Pack and relax seed ``seed``'s pile in ``runs`` (reused if there); the restart."""
    cfg = config(size)
    d = pile_dir(runs, "main", seed)
    restart = d / RELAX_DIR / RELAX_RESTART
    if not (d / RELAX_DIR / RELAX_SUMMARY).exists():
        d.mkdir(parents=True, exist_ok=True)
        p = relax_params(cfg, "main", seed)
        stages.pack(p, d / "pack.data", d / "pack.json")
        stages.relax(p, d / "pack.data", d / "relax")
    return restart


def vibrated(seed: int, gamma: float, size: Sizes | None = None, runs: Path = OUT) -> Path:
    """Vibrate seed ``seed``'s pile at Γ in ``runs`` (reused if there); the run folder."""
    cfg = config(size)
    pt = Point("main", seed, gamma, 10.0)
    d = run_dir(runs, pt.system, seed, pt.key)
    if not (d / "summary.json").exists():
        t0 = time.perf_counter()
        stages.vibrate(vibrate_params(cfg, pt), relaxed(seed, size, runs), d)
        print(f"seed {seed} Γ {gamma}: {time.perf_counter() - t0:.0f} s", flush=True)
    return d


def simulate(size: Sizes | None = None, runs: Path = OUT, workers: int = 2) -> None:
    """Every seed's pile, then every (seed, Γ) run, ``workers`` at a time."""
    size = size or Sizes()
    with ProcessPoolExecutor(workers) as pool:
        list(pool.map(relaxed, size.seeds, [size] * len(size.seeds),
                      [runs] * len(size.seeds)))
        jobs = [(s, g) for g in size.gammas for s in size.seeds]
        list(pool.map(vibrated, *zip(*jobs, strict=True), [size] * len(jobs),
                      [runs] * len(jobs)))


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


def analyse_cut(seed: int, gamma: float, periods: int, size: Sizes | None = None,
                runs: Path = OUT) -> dict:
    """The pipeline's observables of one run cut at ``periods`` (outputs thrown away)."""
    run = run_dir(runs, "main", seed, Point("main", seed, gamma, 10.0).key)
    # the measured runs' cache outlives bench/out; any other runs keep theirs beside them
    cache = CACHE if runs == OUT else runs.parent / "convergence_cache"
    cached = cache / f"seed{seed}_{run.name}_{periods}.json"
    code = sorted((Path(__file__).resolve().parent.parent / "analysis").glob("*.py"))
    stamp = f"{(run / 'summary.json').stat().st_mtime}:" + hashlib.sha1(
        b"".join(p.read_bytes() for p in [Path(__file__).resolve(), *code])).hexdigest()
    if cached.exists() and read_json(cached).get("stamp") == stamp:
        obs = read_json(cached)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            obs = analyse_run(run, config(size)["analysis"], until_periods=periods,
                              out_dir=Path(tmp))
        cache.mkdir(parents=True, exist_ok=True)
        write_json(cached, {**obs, "stamp": stamp})
    return {"seed": seed, "Gamma": gamma, "periods": periods,
            **{k: obs.get(k, np.nan) for k in (*OBSERVABLES, *CONTEXT)}}


def verdicts(table: pd.DataFrame, cuts: Sequence[int] = Sizes().cuts) -> pd.DataFrame:
    """Per Γ and observable: seed means at the last two cuts (60 and 120 periods; over the
    seeds analysed at both), the seed-to-seed std at the last and whether
    |mean(120) − mean(60)| ≤ std(120): "yes", "no", or "n/a" with fewer than two seeds
    analysed at both lengths."""
    first, mid, last = cuts
    rows = []
    for gamma, g in table.groupby("Gamma"):
        for name in OBSERVABLES:
            at = {n: g.loc[g["periods"] == n].set_index("seed")[name].astype(float)
                  for n in cuts}
            both = at[mid].dropna().index.intersection(at[last].dropna().index)
            # the change on the seeds analysed at both lengths (a refused seed would
            # otherwise shift the mean), against the spread over seeds at 120 periods
            m_mid, m_last = at[mid][both].mean(), at[last][both].mean()
            sd = at[last].std(ddof=1)
            seeds = len(both)
            ok = ("n/a" if seeds < 2 or not np.isfinite(sd)
                  else "yes" if abs(m_last - m_mid) <= sd else "no")
            rows.append({"Gamma": gamma, "observable": name, f"mean_{first}": at[first].mean(),
                         f"mean_{mid}": m_mid, f"mean_{last}": m_last, f"std_{last}": sd,
                         f"seeds_{last}": int(at[last].notna().sum()),
                         f"change_{mid}_{last}": m_last - m_mid, "converged": ok})
    return pd.DataFrame(rows)


def figure(table: pd.DataFrame, path: Path, cuts: Sequence[int] = Sizes().cuts) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 4, figsize=(14, 11), sharex=True)
    for ax, name in zip(axes.flat, OBSERVABLES, strict=False):
        for (gamma, seed), g in table.groupby(["Gamma", "seed"]):
            colour = {2.0: "tab:blue", 3.0: "tab:orange", 4.0: "tab:green"}.get(gamma, "k")
            ax.plot(g["periods"], g[name], "o-", color=colour, alpha=0.7, lw=0.8,
                    label=f"Γ = {gamma:g}" if seed == table["seed"].min() else None)
        ax.set_title(name, fontsize=9)
        ax.set_xscale("log")
        ax.minorticks_off()
        ax.set_xticks(cuts, [str(c) for c in cuts])
    axes.flat[0].legend(frameon=False, fontsize=8)
    for ax in axes.flat[len(OBSERVABLES):]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("periods analysed")
    fig.suptitle("Steady observables against run length, 3 seeds (lines) per Γ")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def analyse(size: Sizes | None = None, runs: Path = OUT, out: Path = RESULTS) -> None:
    """Analyse every finished run at each cut; write ``out``/convergence.*."""
    size = size or Sizes()
    cuts, seeds = size.cuts, size.seeds
    jobs = [(s, g, n) for g in size.gammas for s in seeds for n in cuts
            if (run_dir(runs, "main", s, Point("main", s, g, 10.0).key) / SUMMARY).exists()]
    table = pd.DataFrame([analyse_cut(*job, size, runs) for job in jobs])
    verdict = verdicts(table, cuts)
    out.mkdir(parents=True, exist_ok=True)
    figure(table, out / "convergence.png", cuts)
    per_run = table[["Gamma", "seed", "periods", "transient_over_T", "steady_periods",
                     "n_collisions", "n_correlation_collisions", "steady_reason"]]
    judged = verdict[verdict["converged"] != "n/a"]
    overall = judged.groupby("observable", sort=False)["converged"].agg(
        lambda v: "yes" if (v == "yes").all() else "no")
    gammas = ", ".join(f"{g:g}" for g in sorted(judged["Gamma"].unique()))
    cfg = config(size)
    mid, last = cuts[-2:]
    lines = [
        "# Convergence of the steady observables", "",
        f"Main system (W = {size.system[0]:g}, N = {size.system[1]}, f = 10 Hz), dt = "
        f"{cfg['timestep']:g} s, seeds {list(seeds)}; each run "
        f"analysed over its first {', '.join(map(str, cuts))} periods by analyse_run "
        f"(transient {cfg['analysis']['transient']}, measured per cut). Converged: "
        f"|mean({last}) − mean({mid})| ≤ the seed-to-seed std at {last} periods.", "",
        "## Transient and steady landings per run and cut", "",
        per_run.to_markdown(index=False, floatfmt=".3g"), "",
        "## Verdict per observable and Γ", "",
        verdict.to_markdown(index=False, floatfmt=".3g"), "",
        f"## Converged at every Γ with at least two seeds (Γ = {gammas})", "",
        *(f"- {name}: {ok}" for name, ok in overall.items()),
    ]
    table.to_csv(out / "convergence_runs.csv", index=False)
    write_results("convergence", verdict, "\n".join(lines),
                  {"runs": table.to_dict("records"), "cuts": list(cuts)}, out=out)


def main(argv: Sequence[str] | None = None) -> int:
    """``simulate`` (the runs) or ``analyse`` (the tables from the finished runs)."""
    parser = bench_parser(__doc__)
    parser.add_argument("step", choices=("simulate", "analyse"))
    args = parser.parse_args(argv)
    if args.smoke and args.out is None:
        raise SystemExit("convergence --smoke needs --out: analyse reads what simulate ran")
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    runs = runs_dir(out, "convergence")
    if args.step == "simulate":
        simulate(size, runs)
    else:
        analyse(size, runs, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
