"""What a landing does, measured on finished profiles (issue 20, items 3 and 4): the
reversal of the flow at impact and what sets peak U.

Runs the observables :class:`analysis.observables.Reversal` and
:class:`analysis.observables.Impact` on every finished run of each results folder given
(``<results>/<system>/seed<s>/G<Γ>_f<f>/``, never writing there), beside the run's own
observables.json where it has the wave classifier's f/2 floor (else the whole analysis
again), into ``bench/out/landings/<label>/`` (the per-run tables), and writes::

    bench/results/reversal.{csv,json,md,png}   per run: the disks' reversal share, r(V_x)
                                                and r(∂xV_y) split into the f/2 part and
                                                the rest, against the f/2 pattern
    bench/results/impact.{csv,json,md,png}     per run: r of peak U with each candidate
                                                cause, the standardised fit, run means

    .venv/bin/python bench/landings.py /work/wt_def/results [/work/wt_phase/results] \\
        --label default [--label phase --config config.yaml --config config/phase.yaml] \\
        [--aggregate docs/phase_profile/aggregate.csv] [--reuse]

``--smoke`` runs the same code on two planted runs (seconds).
"""

from __future__ import annotations

import gzip
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis import landing_figures as lf  # noqa: E402
from analysis.impact import block_bootstrap, pearson_cols  # noqa: E402
from analysis.observables import Impact, Reversal, RunSummary  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from bench.common import OUT, bench_parser, output_dir, write_results  # noqa: E402
from granwave import formats  # noqa: E402
from granwave.config import load_config  # noqa: E402
from granwave.formats import SERIES_COLUMNS  # noqa: E402

#: The scalars taken from a run's own observables.json (the wave classifier's and the
#: correlation table's); their presence (the f/2 floor) says it is recent enough.
FROM_RUN = ("wave_state", "wave_Vx_order_half", "wave_amplitude_half",
            "wave_amplitude_half_floor_level", "r_Vx", "r_dVy", "r_Vx_std", "r_dVy_std",
            "n_correlation_collisions", "motion_class", "peak_U", "peak_U_err",
            "collision_velocity", "collision_velocity_err", "transient_over_T")
#: What :func:`measure` keeps beside a run's tables (for ``--reuse``).
MEASURED = "landings_measured.json"
IDENTITY = ("profile", "system", "seed", "Gamma", "f", "branch")
REVERSAL_COLS = (*IDENTITY, "wave_state", "wave_Vx_order_half", "wave_amplitude_half",
                 "wave_amplitude_half_floor_level", "r_Vx", "r_dVy", "rev_n_landings",
                 "rev_fraction", "rev_fraction_err", "rev_fraction_fluct", "rev_downhill",
                 "rev_r_disk", "rev_n_pattern_landings", "rev_r_Vx", "rev_r_Vx_alt",
                 "rev_r_Vx_alt_err", "rev_r_Vx_rest", "rev_r_Vx_r_rest", "rev_r_Vx_r_rest_err",
                 "rev_Vx_alt_share_b", "rev_r_Vx_lag1", "rev_r_Vx_persist", "rev_r_dVy",
                 "rev_r_dVy_alt", "rev_r_dVy_r_rest", "rev_dVy_alt_share_b", "rev_r_dVy_dh_alt",
                 "rev_r_Vy_h_alt", "wall_s")


def run_dirs(results: Path) -> list[Path]:
    """The finished runs of a results folder (those with summary.json), sorted."""
    return sorted(p.parent for p in results.glob("*/seed*/G*_f*/" + formats.SUMMARY))


def measure(run: Path, opts: dict[str, Any], out: Path, reuse: bool = False,
            ) -> dict[str, Any]:
    """The run's scalars: Reversal's and Impact's (their tables into ``out``), with
    :data:`FROM_RUN` from its own observables.json, or the whole analysis where that
    lacks them; ``wall_s`` the analysis's wall time. With ``reuse``, a measurement
    already in ``out`` (:data:`MEASURED`) is read back instead."""
    if reuse and (out / MEASURED).exists():
        return formats.read_json(out / MEASURED)
    own = run / formats.OBSERVABLES
    known = formats.read_json(own) if own.exists() else {}
    full = not all(k in known for k in FROM_RUN)
    start = time.perf_counter()
    obs = (analyse_run(run, opts, out_dir=out) if full else
           analyse_run(run, opts, out_dir=out, observables=(RunSummary, Reversal, Impact)))
    wall = time.perf_counter() - start
    result = {**{k: known[k] for k in FROM_RUN if not full}, **obs, "wall_s": wall,
              "full_analysis": full}
    formats.write_json(out / MEASURED, result)
    return result


def _bootstrap_r(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Pearson r over runs and its bootstrap error (runs resampled one at a time)."""
    ok = np.isfinite(x) & np.isfinite(y)
    rows = np.column_stack([y[ok], x[ok]])
    if len(rows) < 3:
        return float("nan"), float("nan")
    r = float(pearson_cols(rows[:, 0], rows[:, 1:])[0])
    err = block_bootstrap(rows, lambda m: pearson_cols(m[:, 0], m[:, 1:]), block=1)
    return r, float(err[0])


def reversal_summary(tab: pd.DataFrame) -> dict[str, Any]:
    """Across runs, per profile and system: r(V_x) against the f/2 order (log) and the f/2 part's
    share of r(V_x), with the wave on (a locked f/2 state whose amplitude stands above its
    floor) and off."""
    out: dict[str, Any] = {}
    for (profile, system), g in tab.groupby(["profile", "system"]):
        g = g[np.isfinite(g["r_Vx"])]
        if not len(g):
            continue
        on = (g["wave_state"] == "f/2") & (g["wave_amplitude_half"]
                                          > g["wave_amplitude_half_floor_level"].fillna(0))
        r, err = _bootstrap_r(np.log10(g["wave_Vx_order_half"].to_numpy(float)),
                              g["r_Vx"].to_numpy(float))
        rd, errd = _bootstrap_r(np.log10(g["wave_Vx_order_half"].to_numpy(float)),
                                g["r_dVy"].to_numpy(float))
        r_on, err_on = _bootstrap_r(np.log10(g.loc[on, "wave_Vx_order_half"].to_numpy(float)),
                                    g.loc[on, "r_Vx"].to_numpy(float))
        out[f"{profile} {system}"] = {
            "runs": len(g), "runs_f2": int(on.sum()),
            "r_of_r_Vx_with_log_order": r, "r_of_r_Vx_with_log_order_err": err,
            "r_of_r_Vx_with_log_order_f2_only": r_on,
            "r_of_r_Vx_with_log_order_f2_only_err": err_on,
            "r_of_r_dVy_with_log_order": rd, "r_of_r_dVy_with_log_order_err": errd,
            **{f"{name}_{label}": float(g.loc[sel, col].mean())
               for label, sel in (("f2", on), ("no_f2", ~on))
               for name, col in (("r_Vx", "r_Vx"), ("alt", "rev_r_Vx_alt"),
                                 ("r_rest", "rev_r_Vx_r_rest"), ("r_dVy", "r_dVy"),
                                 ("dVy_alt", "rev_r_dVy_alt"),
                                 ("fraction", "rev_fraction"),
                                 ("fraction_fluct", "rev_fraction_fluct"))}}
    return out


def impact_summary(tab: pd.DataFrame, landings: pd.DataFrame) -> dict[str, Any]:
    """Across runs, per profile and system: r of the run means of peak U with the
    collision velocity, the kick impulse, the rms slope and the V_y pattern (bootstrap over
    runs), and pooled over every steady landing of every run."""
    out: dict[str, Any] = {}
    for (profile, system), g in tab.groupby(["profile", "system"]):
        pool = landings[(landings["profile"] == profile) & (landings["system"] == system)]
        entry: dict[str, Any] = {"runs": len(g), "landings": len(pool)}
        for name in ("collision_velocity", "impulse_kick", "slope_s_rms", "Vy_spread"):
            entry[f"means_r_{name}"], entry[f"means_r_{name}_err"] = _bootstrap_r(
                g[f"impact_{name}_mean"].to_numpy(float), g["impact_peak_U_mean"].to_numpy(float))
            entry[f"pooled_r_{name}"] = float(pearson_cols(
                pool["peak_U"].to_numpy(float), pool[[name]].to_numpy(float))[0])
        ratio = g["impact_peak_U_mean"] / g["impact_collision_velocity_mean"]
        keys = [f"{r.system} G{r.Gamma:g} f{r.f:g} seed{r.seed}" for r in g.itertuples()]
        entry["peak_U_over_collision_velocity"] = dict(zip(keys, ratio, strict=True))
        out[f"{profile} {system}"] = entry
    return out


def _landings(out: Path, tab: pd.DataFrame) -> pd.DataFrame:
    """Every steady landing's impact.csv row, with its run's identity."""
    frames = []
    for _, row in tab.iterrows():
        path = Path(row["out_dir"]) / formats.IMPACT
        d = pd.read_csv(path) if path.exists() else pd.DataFrame()
        if len(d):
            frames.append(d.assign(**{k: row[k] for k in IDENTITY}))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        columns=[*IDENTITY, "peak_U", "collision_velocity", "impulse_kick", "slope_s_rms",
                 "Vy_spread"])


def _figures(tab: pd.DataFrame, out: Path, layouts: dict[str, Path],
             system: str = "main") -> None:
    """Figs. 13 and 14 of the first profile (its main system), as the registry draws
    them, into ``out``/reversal.png and impact.png."""
    profile = tab["profile"].iloc[0]
    rows = tab[tab["profile"] == profile]
    system = system if system in set(rows["system"]) else rows["system"].iloc[0]
    opts = {"system": system}
    for name, draw in (("reversal", lf.fig_reversal), ("impact", lf.fig_impact)):
        fig = draw(layouts[profile], opts, rows)
        fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
        plt.close(fig)


def _md_table(tab: pd.DataFrame, cols: list[str]) -> str:
    cols = [c for c in cols if c in tab]
    return tab[cols].to_markdown(index=False, floatfmt=".3g")


def markdown(kind: str, tab: pd.DataFrame, summary: dict[str, Any], sources: str) -> str:
    """The summary page of ``kind`` (reversal or impact)."""
    if kind == "reversal":
        title = "# The reversal at impact (issue 20, item 3)"
        cols = ["profile", "system", "Gamma", "f", "wave_state", "wave_Vx_order_half",
                "r_Vx", "rev_r_Vx_alt", "rev_r_Vx_r_rest", "rev_r_Vx_lag1",
                "rev_r_Vx_persist", "rev_fraction", "rev_fraction_fluct", "rev_downhill",
                "r_dVy", "rev_r_dVy_alt", "rev_dVy_alt_share_b", "rev_r_Vy_h_alt",
                "rev_n_landings"]
        what = ("Per run: the share of disks whose v_x changes sign across a steady "
                "landing (t_b → t_a), all of it and of v_x less its bin's mean; r(V_x) "
                "(the run's own) and its part carried by the pattern alternating from "
                "landing to landing (the f/2 sign change), the rests' own r; lag-1 r of "
                "V_x(t_b) over landings and the flow's persistence over a flight; r(∂xV_y) "
                "and its f/2 part, ∂xV_y's f/2 share and r(V_y(t_b), h's f/2 part).")
    else:
        title = "# What sets peak U (issue 20, item 4)"
        cols = ["profile", "system", "Gamma", "f", "impact_n_landings",
                "impact_peak_U_mean", "impact_collision_velocity_mean",
                "impact_r_collision_velocity", "impact_r_collision_velocity_err",
                "impact_r_impulse_kick", "impact_r_impulse_kick_err", "impact_r_slope_s_rms",
                "impact_r_slope_s_rms_err", "impact_r_Vy_spread", "impact_r_U_before",
                "impact_r2", "impact_r2_err"]
        what = ("Per run: Pearson r over its steady landings of peak U with the collision "
                "velocity, the plate's impulse from the landing's start to the U peak, the "
                "surface's rms slope at t_b, the V_y pattern's rms at t_b and U before "
                "(moving-block bootstrap errors, blocks of 5 landings), and R² of the "
                "standardised fit of peak U on them.")
    return "\n".join([title, "", f"Runs: {sources}. {what}", "",
                      _md_table(tab, cols), "", "Across runs:", "", "```",
                      json.dumps(summary, indent=1, default=float), "```", ""])


def _planted(root: Path) -> Path:
    """Two planted runs (Γ = 2, 3; 12 periods, 8 bins × 6 disks) laid out as a results
    folder: a landing each period, a V_x pattern that flips at each landing and
    alternates from period to period (the smoke mode's input)."""
    spp, every, dump_every, periods = 2000, 20, 200, 12
    dt, width, bins = 5e-5, 8.0, 8
    for gamma in (2.0, 3.0):
        run = root / "main" / "seed1" / f"G{gamma:g}_f10"
        run.mkdir(parents=True, exist_ok=True)
        step = np.arange(0, periods * spp + 1, every)
        phase = step % spp
        weight = 981.0 * bins * 6
        p = np.interp(phase, [0, 600, 700, 800, spp], [0, 0, 20 * weight, 0, 0])
        p[step < spp] = 0.0
        u = 0.1 + 0.5 * np.exp(-np.clip(phase - 720, 0, None) * dt / 0.01) * (phase >= 700)
        cols = {"step": step, "t": step * dt, "U": u * 30.0, "p": p,
                "v_plate": 25 * np.sin(2 * np.pi * phase / spp)}
        np.savetxt(run / formats.SERIES,
                   np.column_stack([cols.get(c, 0 * step) for c in SERIES_COLUMNS]))
        with gzip.open(run / formats.DUMP, "wt") as fh:
            for s in range(0, periods * spp + 1, dump_every):
                k, ph = divmod(s, spp)
                wave = (-1.0) ** (k + (ph >= 800)) * np.cos(2 * np.pi * np.arange(bins) / bins)
                rows = [f"{6 * b + j + 1} 0.1 1.0 {(b + 0.5) * width / bins} {0.5 + 0.2 * j} 0 "
                        f"{wave[b] + (0.5 if j % 2 else -0.5)} {-10 - k} 0"
                        for b in range(bins) for j in range(6)]
                fh.write(f"ITEM: TIMESTEP\n{s}\nITEM: NUMBER OF ATOMS\n{len(rows)}\n"
                         f"ITEM: BOX BOUNDS pp fm pp\n0 {width}\n-0.3 10\n-0.5 0.5\n"
                         "ITEM: ATOMS id radius mass x y z vx vy vz\n" + "\n".join(rows) + "\n")
        params = {"Gamma": gamma, "f": 10.0, "W": width, "N": bins * 6, "system": "main",
                  "seed": 1, "peak_plate_speed": 30.0, "dump_every": dump_every,
                  "steps_per_period": spp, "timestep": dt, "gravity": 981.0,
                  "engine": {"frame": "lab"}, "particles": {"radius_mean": 0.1}}
        formats.write_json(run / formats.PARAMS, params)
        formats.write_json(run / formats.SUMMARY, {"planted": True})
    return root


def _measure_all(folders: list[Path], labels: list[str], configs: list[Path], work: Path,
                 smoke: bool, reuse: bool) -> tuple[list[dict[str, Any]], dict[str, Path]]:
    """Every finished run of each folder measured (:func:`measure`): the rows, and where
    each profile's per-run tables went."""
    rows, layouts = [], {}
    for results, label, config in zip(folders, labels, configs, strict=True):
        opts = load_config(yaml.safe_load(Path(config).read_text()))["analysis"]
        if smoke:
            opts = {**opts, "transient": 1, "min_steady_periods": 3, "n_collisions": 3}
        layouts[label] = work / label
        for run in run_dirs(Path(results)):
            dest = work / label / run.relative_to(results)
            obs = measure(run, opts, dest, reuse)
            rows.append({"profile": label, "out_dir": str(dest), **obs})
            print(f"{label} {run.relative_to(results)}: {obs['wall_s']:.1f} s", flush=True)
    return rows, layouts


def _from_aggregates(paths: list[Path]) -> list[dict[str, Any]]:
    """Rows of committed aggregate tables (profiles whose runs are not here): the
    reversal summary's r(V_x) against the f/2 order only; labelled '<folder> aggregate'."""
    rows = []
    for path in paths:
        label = f"{Path(path).parent.name} aggregate"
        rows += [{**r, "profile": label, "out_dir": ""}
                 for r in pd.read_csv(path).to_dict("records")]
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("results", nargs="*", type=Path, help="finished results folders")
    parser.add_argument("--label", action="append", default=[],
                        help="a name per results folder (default: profile0, profile1, ...)")
    parser.add_argument("--config", action="append", type=Path, default=[],
                        help="the config per results folder (default: config.yaml)")
    parser.add_argument("--aggregate", action="append", type=Path, default=[],
                        help="a committed aggregate.csv whose runs are not here (e.g. "
                        "docs/phase_profile/aggregate.csv): r(V_x) against the f/2 order")
    parser.add_argument("--reuse", action="store_true",
                        help="read back runs already measured into bench/out/landings")
    args = parser.parse_args(argv)
    out = output_dir(args)
    root = Path(__file__).resolve().parent.parent
    if args.smoke:
        args.results, args.label = [_planted(out / "planted")], ["planted"]
    if not args.results:
        parser.error("give a results folder (or --smoke)")
    labels = args.label + [f"profile{k}" for k in range(len(args.label), len(args.results))]
    configs = args.config + [root / "config.yaml"] * (len(args.results) - len(args.config))
    rows, layouts = _measure_all(args.results, labels, configs,
                                 (out / "runs") if args.smoke else OUT / "landings", args.smoke,
                                 args.reuse)
    measured = pd.DataFrame(rows)
    tab = pd.DataFrame(rows + _from_aggregates(args.aggregate))
    tab = tab.sort_values(["profile", "system", "f", "Gamma", "seed"]).reset_index(drop=True)
    tab["branch"] = tab["branch"].fillna("independent") if "branch" in tab else "independent"
    for col in (*FROM_RUN, *REVERSAL_COLS):
        if col not in tab:
            tab[col] = np.nan
    measured = tab[tab["profile"].isin(set(measured["profile"]))]
    landings = _landings(out, measured)
    sources = ", ".join([f"{lab}: {res}" for lab, res in zip(labels, args.results, strict=True)]
                        + [f"{p.parent.name} aggregate: {p}" for p in args.aggregate])
    rev_sum, imp_sum = reversal_summary(tab), impact_summary(measured, landings)
    imp_cols = [c for c in measured if c.startswith("impact_")]
    write_results("reversal", tab[list(REVERSAL_COLS)],
                  markdown("reversal", tab, rev_sum, sources), {"summary": rev_sum}, out=out)
    write_results("impact", measured[[*IDENTITY, *FROM_RUN[-5:], *imp_cols, "wall_s"]],
                  markdown("impact", measured, imp_sum, sources), {"summary": imp_sum},
                  out=out)
    _figures(measured, out, layouts)


if __name__ == "__main__":
    main()
