"""Two seeds at dt = 2e-6 s against one seed at 1e-6 s: which is the better use of the
default profile's 30 minutes (issue 21, item 4).

Reads two finished profiles of the same scenes and windows that differ only in the
timestep: FINE (dt = 1e-6 s, the former default; 1 seed or more) and COARSE (dt = 2e-6 s,
the default now; at least 2 seeds). Per (system, Γ) and observable, with n_f and n_c
seeds (with one fine seed, its spread is taken to be the coarse seeds'):

- the timestep's bias b = mean_c − mean_f and its standard error
  SE_b = sqrt(s_c²/n_c + s_f²/n_f), bias_t = |b| / SE_b, and its two-sided p-value from
  Student's t with the Welch–Satterthwaite degrees of freedom (with one fine seed, n_c − 1:
  two coarse seeds give 1, whose t has heavy tails: |t| > 12.7 for p < 0.05);
- per observable over every Γ, Fisher's combination of those p-values (the runs at
  different Γ are independent): whether the timestep moves the observable anywhere;
- the one-seed spread σ, pooled over both timesteps (the seeds' scatter is the pile's
  chaos, not the timestep's: their ratio is listed);
- the squared bias, less the part its own noise explains: b̂² = max(0, b² − SE_b²);
- the rms error against the fine timestep's seed mean of what each choice reports:
  one fine seed, E_1 = σ (and no spread to show); two coarse seeds,
  E_2 = sqrt(σ²/2 + b̂²) (with a spread).

Categorical outcomes (the wave state, the pile's motion class) are compared seed by seed.

    .venv/bin/python bench/dt_vs_seeds.py FINE/results COARSE/results
    .venv/bin/python bench/dt_vs_seeds.py --smoke --out DIR   # planted tables, no engine
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import bench_parser, output_dir, write_results  # noqa: E402

#: The paper's steady observables and the wave measures, as aggregate.csv names them.
OBSERVABLES = ("peak_U", "collision_velocity", "tau_over_T", "tau_decay_over_T",
               "flight_median_over_T", "transient_over_T", "r_Vx", "r_dVy", "r_dm", "r_dh",
               "wave_amplitude_half", "wave_amplitude_quarter")
CATEGORICAL = ("wave_state", "motion_class")
KEYS = ["system", "Gamma"]


def read_runs(results: Path) -> pd.DataFrame:
    """A profile's per-run table (results/aggregate.csv), independent points only."""
    table = pd.read_csv(results / "aggregate.csv")
    if "branch" in table:
        table = table[table["branch"] == "independent"]
    return table


def _same_point(runs: pd.DataFrame, key: tuple[str, float]) -> pd.DataFrame:
    """The runs of ``runs`` at the (system, Γ) ``key`` of the other profile."""
    return runs[(runs["system"] == key[0]) & np.isclose(runs["Gamma"], key[1])]


def compare(fine: pd.DataFrame, coarse: pd.DataFrame) -> pd.DataFrame:
    """The bias, spreads and rms errors per (system, Γ, observable)."""
    rows = []
    for key, f in fine.groupby(KEYS):
        c = _same_point(coarse, key)
        for name in OBSERVABLES:
            xf, xc = f[name].dropna().to_numpy(float), c[name].dropna().to_numpy(float)
            if len(xf) < 1 or len(xc) < 2:
                continue
            sc = xc.std(ddof=1)
            # one fine seed has no spread of its own: the coarse seeds' stands in for it
            sf = xf.std(ddof=1) if len(xf) > 1 else sc
            sigma = np.sqrt((sf**2 + sc**2) / 2)
            bias = xc.mean() - xf.mean()
            se = np.sqrt(sf**2 / len(xf) + sc**2 / len(xc))
            dof = welch_dof(sf, len(xf), sc, len(xc))
            b2 = max(0.0, bias**2 - se**2)
            e1, e2 = sigma, np.sqrt(sigma**2 / 2 + b2)
            rows.append({"system": key[0], "Gamma": key[1], "observable": name,
                         "n_fine": len(xf), "n_coarse": len(xc),
                         "fine_mean": xf.mean(), "fine_std": sf,
                         "coarse_mean": xc.mean(), "coarse_std": sc,
                         "spread_ratio": sc / sf if sf > 0 and len(xf) > 1 else np.nan,
                         "bias": bias, "bias_se": se,
                         "bias_t": abs(bias) / se if se > 0 else np.nan, "dof": dof,
                         "p_value": float(2 * stats.t.sf(abs(bias) / se, dof))
                         if se > 0 else np.nan,
                         "sigma": sigma, "E1_one_fine_seed": e1, "E2_two_coarse_seeds": e2,
                         "E2_over_E1": e2 / e1 if e1 > 0 else np.nan})
    return pd.DataFrame(rows)


def welch_dof(sf: float, nf: int, sc: float, nc: int) -> float:
    """The Welch–Satterthwaite degrees of freedom of the difference of two means; with one
    fine seed (its spread borrowed from the coarse seeds) those of the coarse spread."""
    if nf < 2:
        return float(nc - 1)
    a, b = sf**2 / nf, sc**2 / nc
    if a + b == 0:
        return float(nf + nc - 2)
    return float((a + b) ** 2 / (a**2 / (nf - 1) + b**2 / (nc - 1)))


def combined(table: pd.DataFrame) -> pd.DataFrame:
    """Per observable, Fisher's combination of its p-values over Γ and systems."""
    rows = []
    for name, g in table.groupby("observable", sort=False):
        p = g["p_value"].dropna().clip(lower=1e-300)
        chi2 = float(-2 * np.log(p).sum())
        rows.append({"observable": name, "pairs": len(p), "fisher_chi2": chi2,
                     "fisher_p": float(stats.chi2.sf(chi2, 2 * len(p))),
                     "median_E2_over_E1": g["E2_over_E1"].median()})
    return pd.DataFrame(rows)


def states(fine: pd.DataFrame, coarse: pd.DataFrame) -> pd.DataFrame:
    """Per (system, Γ) the categorical outcomes of every seed at both timesteps."""
    rows = []
    for key, f in fine.groupby(KEYS):
        c = _same_point(coarse, key)
        row = {"system": key[0], "Gamma": key[1]}
        for name in CATEGORICAL:
            if name not in f or name not in c:
                continue
            row[f"{name}_fine"] = "/".join(f.sort_values("seed")[name].astype(str))
            row[f"{name}_coarse"] = "/".join(c.sort_values("seed")[name].astype(str))
            row[f"{name}_same_set"] = set(f[name].astype(str)) == set(c[name].astype(str))
        rows.append(row)
    return pd.DataFrame(rows)


def report(table: pd.DataFrame, cats: pd.DataFrame, fine: Path, coarse: Path) -> str:
    """The markdown summary."""
    wins = (table["E2_over_E1"] < 1).mean()
    big = table[table["p_value"] < 0.05]
    fisher = combined(table).set_index("observable")
    lines = [
        "# Two seeds at dt = 2e-6 s against the finer dt = 1e-6 s (bench/dt_vs_seeds.py)", "",
        f"Fine: `{fine}`; coarse: `{coarse}`; independent points, the same scenes, windows "
        "and analysis. Per observable: the timestep's bias b = coarse mean − fine mean in "
        "standard errors (bias_t) with its p-value (Student's t, Welch–Satterthwaite "
        "degrees of freedom), the one-seed spread σ pooled over both timesteps, and the rms "
        "error against the fine seed mean of one fine seed (E1 = σ) and of two coarse "
        "seeds' mean (E2 = sqrt(σ²/2 + max(0, b² − SE²))); E2/E1 < 1: two coarse seeds are "
        "the better use of the time, 1/√2 = 0.71 the best they can do. With one fine seed "
        "its spread is the coarse seeds' and the t has n_c − 1 degrees of freedom. Per "
        "observable, Fisher's combination of the p-values over every Γ tests whether the "
        "timestep moves it anywhere.", "",
        f"Over {len(table)} (Γ, observable) pairs: p < 0.05 in {len(big)} "
        f"({len(big) / max(len(table), 1):.0%}; 5 % expected from noise alone); E2 < E1 in "
        f"{wins:.0%}, median E2/E1 {table['E2_over_E1'].median():.2f}.", "",
        "## Per observable", "",
        "| observable | pairs | p < 0.05 | median bias_t | Fisher p (all Γ) | median E2/E1 |",
        "| --- | --- | --- | --- | --- | --- |"]
    for name, g in table.groupby("observable", sort=False):
        lines.append(f"| {name} | {len(g)} | {(g['p_value'] < 0.05).sum()} | "
                     f"{g['bias_t'].median():.2f} | {fisher.loc[name, 'fisher_p']:.3g} | "
                     f"{g['E2_over_E1'].median():.2f} |")
    if len(big):
        lines += ["", "## Pairs with p < 0.05", "",
                  "| system | Γ | observable | fine mean ± std | coarse mean ± std | bias_t | "
                  "p |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in big.itertuples():
            lines.append(f"| {r.system} | {r.Gamma:g} | {r.observable} | "
                         f"{r.fine_mean:.4g} ± {r.fine_std:.2g} | "
                         f"{r.coarse_mean:.4g} ± {r.coarse_std:.2g} | {r.bias_t:.1f} | "
                         f"{r.p_value:.2g} |")
    lines += ["", "## Wave state and motion class, seed by seed (fine | coarse)", "",
              "| system | Γ | wave state | motion class |", "| --- | --- | --- | --- |"]
    for r in cats.to_dict("records"):
        lines.append(f"| {r['system']} | {r['Gamma']:g} | "
                     f"{r.get('wave_state_fine', '')} \\| {r.get('wave_state_coarse', '')} | "
                     f"{r.get('motion_class_fine', '')} \\| "
                     f"{r.get('motion_class_coarse', '')} |")
    return "\n".join(lines)


def planted(seed: int = 0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Two tiny per-run tables for the smoke mode (8 seeds each): the coarse timestep
    biases peak_U by 5 σ and leaves everything else unbiased."""
    rng = np.random.default_rng(seed)
    runs = []
    for dt, shift in (("fine", 0.0), ("coarse", 5.0)):
        for s in range(1, 9):
            row = {"system": "main", "Gamma": 3.0, "seed": s, "branch": "independent",
                   "wave_state": "f/2", "motion_class": "period 1"}
            for name in OBSERVABLES:
                row[name] = 1.0 + 0.01 * rng.standard_normal()
            row["peak_U"] += 0.01 * shift
            runs.append((dt, row))
    frames = {dt: pd.DataFrame([r for d, r in runs if d == dt]) for dt in ("fine", "coarse")}
    return frames["fine"], frames["coarse"]


def main(argv: Sequence[str] | None = None) -> int:
    """Compare the two profiles; write ``dt_vs_seeds.*``."""
    parser = bench_parser(__doc__)
    parser.add_argument("fine", type=Path, nargs="?", help="the dt = 1e-6 s profile's results/")
    parser.add_argument("coarse", type=Path, nargs="?",
                        help="the dt = 2e-6 s profile's results/")
    args = parser.parse_args(argv)
    out = output_dir(args)
    if args.smoke:
        fine, coarse = planted()
        names = (Path("planted fine"), Path("planted coarse"))
    else:
        if args.fine is None or args.coarse is None:
            parser.error("FINE and COARSE results folders are needed (or --smoke)")
        fine, coarse = read_runs(args.fine), read_runs(args.coarse)
        names = (args.fine, args.coarse)
    table, cats = compare(fine, coarse), states(fine, coarse)
    write_results("dt_vs_seeds", table, report(table, cats, *names),
                  extra={"states": cats.to_dict("records"),
                         "fisher": combined(table).to_dict("records")}, out=out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
