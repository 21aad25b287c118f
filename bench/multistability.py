"""Multistability or the classifier? The wave state of each run over its whole steady part
and over each half (issue 17, item 10).

Reads a finished run of config/multistability.yaml (the main scene at Γ = 5–6.5, f = 10 Hz,
three seeds, 100 periods) and classifies every run's steady snapshots three times: all of
them, the first half and the second half (each ≥ 28 periods, the classifier's least). A
state that differs between seeds while each seed's halves agree is a property of the pile
(multistable, or a long-lived state); halves that differ within one seed say that 60
periods cannot decide it (a state that comes and goes, or a pattern at the threshold)::

    snakemake --cores 2 --configfile config/multistability.yaml   # in a clone: 48 min (README)
    .venv/bin/python bench/multistability.py /path/to/clone/results

``--smoke`` runs the same code on planted fields (seconds).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.waves import MIN_PERIODS, classify  # noqa: E402
from bench.common import bench_parser, output_dir, write_results  # noqa: E402
from granwave.formats import FIELDS, OBSERVABLES, read_json  # noqa: E402
from granwave.runs import parse_point_key  # noqa: E402

#: The config's roughness floor (analysis.wave_min_amplitude's default, cm).
MIN_AMPLITUDE = 0.15
PARTS = ("all", "first half", "second half")


def _state(c) -> str:
    """The state as the figures name it: "other" with its detail."""
    return f"{c.state}/{c.detail}" if c.state == "other" and c.detail else c.state


def classify_parts(run: Path) -> list[dict]:
    """One row per part (all, first half, second half) of the run's steady snapshots."""
    z = np.load(run / FIELDS)
    t = z["t_over_T"]
    steady = t >= float(z["steady_start_over_T"])
    fields = {n: z[n][steady] for n in ("s", "Vx", "m", "h")}
    ts = t[steady]
    x = z["x"]
    width = float(x.size * (x[1] - x[0]))
    per = int(round(1.0 / float(np.median(np.diff(ts)))))
    periods = ts.size // per
    half = periods // 2 * per
    spans = {"all": slice(None), "first half": slice(0, half),
             "second half": slice(ts.size - half, None)}
    obs = read_json(run / OBSERVABLES)
    rows = []
    for part in PARTS:
        sel = spans[part]
        row = {"part": part, "periods": (ts[sel].size // per)}
        if row["periods"] < MIN_PERIODS:
            rows.append({**row, "state": "undetermined"})
            continue
        c = classify({n: v[sel] for n, v in fields.items()}, ts[sel], width, MIN_AMPLITUDE)
        rows.append({**row, "state": _state(c), "band": c.band,
                     "deciding_field": c.deciding_field, "secondary": c.secondary,
                     "amplitude": c.amplitude.amplitude,
                     "amplitude_half": c.amplitude_half.amplitude,
                     "floor_half_level": c.floor_half.level,
                     "amplitude_quarter": c.amplitude_quarter.amplitude,
                     "floor_quarter_level": c.floor_quarter.level,
                     **{f"{n}_line": c.fields[n].line for n in c.fields},
                     **{f"{n}_line_eps": c.fields[n].line_eps for n in c.fields},
                     "threshold": c.threshold})
    for row in rows:
        row.update({"motion_class": obs.get("motion_class", ""),
                    "steady_start_over_T": float(z["steady_start_over_T"]),
                    "tau_decay_over_T": obs.get("tau_decay_over_T", np.nan)})
    return rows


def table(results: Path, system: str = "main") -> pd.DataFrame:
    """Every analysed run of ``system`` under ``results`` (its fields.npz written)."""
    rows = []
    for run in sorted((Path(results) / system).glob(f"seed*/*/{FIELDS}")):
        gamma, f, _ = parse_point_key(run.parent.name)
        seed = int(run.parent.parent.name.removeprefix("seed"))
        for row in classify_parts(run.parent):
            rows.append({"Gamma": gamma, "f": f, "seed": seed, **row})
    if not rows:
        raise SystemExit(f"no analysed run ({FIELDS}) under {Path(results) / system}")
    return pd.DataFrame(rows).sort_values(["Gamma", "seed", "part"], kind="stable")


def verdicts(tab: pd.DataFrame) -> pd.DataFrame:
    """Per Γ: the seeds' states over the whole run and over each half, and what they say.

    Every half in one state: that state (a whole run in another is a phase slip between
    the halves or a line at the threshold). Each seed's halves agreeing, the seeds not:
    multistable, or states that outlive the run. Else the state comes and goes within a
    run: intermittent."""
    out = []
    for gamma, g in tab.groupby("Gamma"):
        whole = g[g["part"] == "all"].set_index("seed")["state"]
        parts = g[g["part"] != "all"]
        halves = parts.groupby("seed")["state"].agg(lambda v: " → ".join(v))
        if parts["state"].nunique() == 1:
            verdict = f"{parts['state'].iloc[0]} in every half"
        elif (parts.groupby("seed")["state"].nunique() == 1).all():
            verdict = "each seed's halves agree, the seeds differ: multistable or long-lived"
        else:
            verdict = "the state changes within a run: intermittent"
        out.append({"Gamma": gamma,
                    "whole runs": ", ".join(f"{k}: {v}" for k, v in whole.items()),
                    "halves (first → second)": ", ".join(f"{k}: {v}" for k, v in halves.items()),
                    "verdict": verdict})
    return pd.DataFrame(out)


def markdown(tab: pd.DataFrame, verdict: pd.DataFrame, source: str) -> str:
    cols = ["Gamma", "seed", "part", "periods", "state", "deciding_field", "secondary",
            "amplitude_half", "floor_half_level", "amplitude_quarter", "floor_quarter_level",
            "s_line", "Vx_line", "m_line", "threshold", "motion_class"]
    cols = [c for c in cols if c in tab]
    return "\n".join([
        "# Γ = 5–6.5 at f = 10 Hz: the wave state by seed and by half of each run", "",
        f"Runs: {source}. Each run's steady part classified whole and in two halves "
        f"(analysis.waves.classify, roughness floor {MIN_AMPLITUDE} cm). Amplitudes in cm "
        "(the surface), with the noise floor level (mean + 3 std of the estimator on the "
        "periods permuted) beside each; line orders against the threshold of the part's "
        "length.", "", verdict.to_markdown(index=False), "",
        tab[cols].to_markdown(index=False, floatfmt=".3g"), ""])


def _planted(root: Path) -> Path:
    """Two planted runs (fields.npz + observables.json) of 72 periods: an f/2 pattern and
    noise, laid out as a results folder (the smoke mode's input)."""
    from granwave.formats import write_json

    rng = np.random.default_rng(0)
    per, nx, width = 20, 16, 16.0
    t = np.arange(72 * per) / per
    x = (np.arange(nx) + 0.5) * width / nx
    for seed, amp in ((1, 0.5), (2, 0.0)):
        run = root / "main" / f"seed{seed}" / "G5_f10"
        run.mkdir(parents=True, exist_ok=True)
        sign = np.where(np.floor(t) % 2 == 0, 1.0, -1.0)
        s = amp * sign[:, None] * np.cos(2 * np.pi * x / width)[None, :] \
            + 0.2 * rng.standard_normal((t.size, nx))
        np.savez(run / FIELDS, t_over_T=t, x=x, s=s, Vx=rng.standard_normal(s.shape),
                 m=50 + rng.standard_normal(s.shape), h=s.copy(),
                 steady_start_over_T=np.float64(4.0))
        write_json(run / OBSERVABLES, {"motion_class": "period 1", "tau_decay_over_T": 0.2})
    return root


def main(argv: list[str] | None = None) -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("results", nargs="?", type=Path,
                        help="the results folder of a config/multistability.yaml run")
    args = parser.parse_args(argv)
    out = output_dir(args)
    results = _planted(out / "planted") if args.smoke else args.results
    if results is None:
        parser.error("give the results folder (or --smoke)")
    tab = table(results)
    verdict = verdicts(tab)
    write_results("multistability", tab, markdown(tab, verdict, str(results)),
                  {"verdicts": verdict.to_dict("records")}, out=out)
    print(verdict.to_string(index=False))


if __name__ == "__main__":
    main()
