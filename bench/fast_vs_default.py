"""The fast profile against the default profile, in units of the default's seed spread.

The reference is the default profile itself over three seeds: the convergence benchmark's
runs (bench/convergence.py: the default config's dt = 1e-6 s, relaxation and main system,
seeds 1–3) analysed over their first 60 periods, the default profile's length. Seed 1 is
the default profile's own run. For each Γ the fast profile runs and each observable:

- ``dev_max``: the largest |fast − default mean| over the fast profile's seeds, over the
  default's seed std σ (a fast run "within the seed spread" is within about 2σ);
- ``bias_t``: |fast mean − default mean| over its standard error (the two seed spreads
  over √n): a systematic shift of the fast profile, as opposed to its larger noise;
- ``same_window``: the same, for the default's runs cut to the fast profile's window
  (its periods and fixed transient), which separates the effect of the timestep and the
  relaxation (what remains) from that of the shorter window;
- ``fast_std`` / ``std``: the fast profile's own seed spread over the default's.

Input: the fast profile's results/aggregate.csv, run with the seeds to compare, e.g.

    snakemake --cores 2 --configfile config/fast.yaml --config 'seeds=[1,2,3]'
    .venv/bin/python bench/fast_vs_default.py FAST/results/aggregate.csv \\
        [FAST_WALL_S DEFAULT_WALL_S]

The same-window columns need the convergence runs in bench/out/convergence (run
bench/convergence.py first). Writes bench/results/fast_vs_default.{csv,json,md}. With
``--out DIR`` the convergence table and runs are read from DIR (where ``convergence.py
--out DIR`` wrote them) and the results written there; ``--smoke`` compares with
convergence.py's smoke runs (their middle cut) and needs ``--fast-config``, the config of
the small profile whose aggregate.csv is given::

    .venv/bin/python bench/fast_vs_default.py --smoke --out DIR \
        --fast-config PROFILE/config.yaml PROFILE/results/aggregate.csv
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.pipeline import analyse_run  # noqa: E402
from bench import convergence  # noqa: E402
from bench.common import bench_parser, output_dir, runs_dir, write_results  # noqa: E402
from granwave.config import load_config  # noqa: E402
from granwave.plan import Point  # noqa: E402
from granwave.runs import run_dir  # noqa: E402

OBSERVABLES = ("peak_U", "collision_velocity", "tau_over_T", "tau_floor_over_T", "r_Vx",
               "r_dVy", "r_dm", "r_dh", "wave_amplitude", "flight_median_over_T")
#: The default profile's run length, at which the seed spread is taken (the convergence
#: runs' middle cut).
PERIODS = convergence.Sizes().cuts[-2]
ROOT = Path(__file__).resolve().parent.parent


def same_window(fast_cfg: dict, gammas: list[float], seeds: list[int],
                runs: Path = convergence.OUT) -> pd.DataFrame:
    """The default's runs (dt = 1e-6 s; in ``runs``) analysed over the fast profile's
    window: its periods, with its analysis options (the fixed transient)."""
    rows = []
    for seed in seeds:
        for gamma in gammas:
            run = run_dir(runs, "main", seed, Point("main", seed, gamma, 10.0).key)
            if not (run / "summary.json").exists():
                continue
            out = run_dir(runs.parent / "fast_window", "main", seed, run.name)
            obs = analyse_run(run, fast_cfg["analysis"], fast_cfg["vibrate"]["periods"], out)
            # a run too short for the wave classifier has no wave_amplitude: NaN
            rows.append({"seed": seed, "Gamma": gamma,
                         **{k: obs.get(k, np.nan) for k in OBSERVABLES}})
    return pd.DataFrame(rows)


def _t(a: pd.Series, b: pd.Series) -> float:
    """|mean(a) − mean(b)| over the standard error of that difference."""
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    return float(abs(a.mean() - b.mean()) / se) if se > 0 else np.nan


def compare(fast: pd.DataFrame, default: pd.DataFrame,
            window: pd.DataFrame) -> pd.DataFrame:
    """One row per (Γ, observable) of the main system that both profiles ran."""
    rows = []
    # an observable no run of the profile had (see same_window) is NaN
    fast = fast.reindex(columns=[*fast.columns, *(n for n in OBSERVABLES if n not in fast)])
    for gamma in sorted(set(fast["Gamma"]) & set(default["Gamma"])):
        f, d = fast[fast["Gamma"] == gamma], default[default["Gamma"] == gamma]
        w = window[window["Gamma"] == gamma] if len(window) else window
        for name in OBSERVABLES:
            fv, dv = f[name].dropna(), d[name].dropna()
            sigma = float(dv.std(ddof=1))
            row = {"Gamma": gamma, "observable": name, "default_mean": dv.mean(),
                   "std": sigma, "fast_mean": fv.mean(), "fast_std": fv.std(ddof=1),
                   "n_fast": len(fv),
                   "dev_max": float((fv - dv.mean()).abs().max() / sigma) if sigma > 0
                   else np.nan,
                   "bias_t": _t(fv, dv) if len(fv) > 1 else np.nan}
            if len(w):
                wv = w[name].dropna()
                row["same_window_mean"] = wv.mean()
                row["same_window_bias_t"] = _t(fv, wv) if len(fv) > 1 else np.nan
            rows.append(row)
    return pd.DataFrame(rows)


def main(argv: Sequence[str] | None = None) -> int:
    """Compare the fast profile's aggregate with the default's seeds; write
    ``fast_vs_default.*``."""
    parser = bench_parser(__doc__)
    parser.add_argument("aggregate", type=Path, help="the fast profile's aggregate.csv")
    parser.add_argument("walls", type=float, nargs="*", metavar="WALL_S",
                        help="FAST_WALL_S DEFAULT_WALL_S: the profiles' wall times")
    parser.add_argument("--fast-config", type=Path, default=ROOT / "config" / "fast.yaml",
                        help="the fast profile's config (default config/fast.yaml)")
    args = parser.parse_args(argv)
    if args.smoke and args.out is None:
        raise SystemExit("fast_vs_default --smoke needs --out: the convergence smoke's folder")
    out = output_dir(args)
    periods = convergence.SMOKE.cuts[-2] if args.smoke else PERIODS
    fast = pd.read_csv(args.aggregate)
    fast = fast[fast["system"] == "main"]
    walls = args.walls[:2]
    runs = pd.read_csv(out / "convergence_runs.csv")
    default = runs[runs["periods"] == periods]
    fast_cfg = load_config(args.fast_config)
    window = same_window(fast_cfg, sorted(set(fast["Gamma"])), sorted(set(default["seed"])),
                         runs_dir(out, "convergence"))
    table = compare(fast, default, window)
    worst = table.loc[table["dev_max"].idxmax()]
    within = float((table["dev_max"] <= 2).mean())
    lines = [
        "# The fast profile against the default", "",
        f"Main system, f = 10 Hz. Default: dt = 1e-6 s, {periods} periods, seeds "
        f"{sorted(set(default['seed']))} (bench/results/convergence_runs.csv). Fast "
        f"({args.fast_config.name}): dt = {fast_cfg['timestep']:g} s, "
        f"{fast_cfg['vibrate']['periods']:g} periods, transient fixed at "
        f"{fast_cfg['analysis']['transient']} periods, seeds {sorted(set(fast['seed']))}. "
        "σ = the default's seed std; dev_max = the largest |fast run − default mean| / σ; "
        "bias_t = |fast mean − default mean| over its standard error; same_window: the "
        "default's runs cut to the fast profile's window (module docstring).", "",
        table.round(4).to_markdown(index=False), "",
        f"Largest single-run deviation: {worst['dev_max']:.2f} σ ({worst['observable']} "
        f"at Γ = {worst['Gamma']:g}); {100 * within:.0f} % of the (Γ, observable) pairs "
        "have every fast run within 2 σ of the default mean.",
        f"Largest bias: {table['bias_t'].max():.2f} standard errors against the default; "
        f"{table.get('same_window_bias_t', pd.Series(np.nan)).max():.2f} against the "
        "default cut to the fast window.",
        "Fast seed spread over the default's (median over pairs): "
        f"{float((table['fast_std'] / table['std']).median()):.2f}.",
        "Wave states (fast runs): " + ", ".join(
            f"Γ = {g:g}: {'/'.join(fast.loc[fast['Gamma'] == g, 'wave_state'])}"
            for g in sorted(set(fast["Gamma"]))) + "."]
    if walls:
        lines.append(f"Wall time on 2 cores, fresh clones: fast {walls[0]:.0f} s, "
                     f"default {walls[1]:.0f} s.")
    write_results("fast_vs_default", table, "\n".join(lines),
                  {"worst": worst.to_dict(), "within_2_sigma": within, "wall_s": walls},
                  out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
