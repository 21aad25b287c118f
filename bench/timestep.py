"""Speed against error of the MD timestep, from the paper's 5e-7 s up to and past the
stability limit.

For each timestep dt it measures, against the same measurement at dt = 5e-7 s:
- e_pp and e_pw of head-on collisions of mean-size disks (and against the closed form),
- the single disk's flights on the plate at Γ = 4.5 (period 2: long and short flight) and
  the Γ of its first period doubling on a grid (MD scan, 25 periods a point),
- peak U, τ/T and the wave state of a reduced main system (W = 8, N = 400, same depth as
  the paper's, 12 periods) at Γ = 2, 3, 4,
and the wall time per simulated period. Runs that fail (blow-up guard, lost atoms, disks
through the plate) are recorded as unstable. Writes results/timestep.csv (all numbers),
granwave/data/timestep_front.csv (dt, wall time, max relative error: the package data
that ``accuracy`` in the config reads), results/timestep_front.png and results/timestep.md.

    .venv/bin/python bench/timestep.py               # about 10 minutes on one core
    .venv/bin/python bench/timestep.py --reanalyse   # the front again from timestep.csv
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.events import collision_intervals  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from analysis.readers import read_series  # noqa: E402
from bench.common import RESULTS, relaxed_pile, scene_config, vibrate_point, write_results  # noqa: E402
from decks.engine import EngineError  # noqa: E402
from decks.verification import binary_collision  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402
from granwave.plan import relax_params  # noqa: E402
from granwave.scene import FRONT_PATH  # noqa: E402

DTS = [5e-7, 1e-6, 2e-6, 4e-6, 8e-6, 1.6e-5, 3.2e-5, 6.4e-5]
MAIN_GAMMAS = [2.0, 3.0, 4.0]
SCAN_GAMMAS = list(np.round(np.arange(3.0, 3.401, 0.025), 3))
#: Guards loosened so that the sweep can go past the config's own limit.
LOOSE = {"min_steps_per_contact": 0.5}


def collisions(dt: float, work: Path) -> dict[str, float]:
    cfg = scene_config({"W": 1.0, "N": 1, "Gamma": [3.0], "f": [10.0]}, timestep=dt,
                       guards=LOOSE)
    params = relax_params(cfg, "bench", 1)
    pp = binary_collision(params, work / "pp", 0.1, 0.1)["e"]
    pw = binary_collision(params, work / "pw", 0.1, None)["e"]
    return {"e_pp": pp, "e_pw": pw}


def single_disk(dt: float, work: Path) -> dict[str, float]:
    cfg = scene_config({"W": 1.0, "N": 1, "Gamma": [4.5, *SCAN_GAMMAS], "f": [10.0]},
                       timestep=dt, guards=LOOSE, particles={"radius_std": 0.0},
                       relax={"steps": max(1, round(0.05 / dt))}, vibrate={"periods": 25})
    restart = relaxed_pile(cfg, work)
    weight = float(physics.disk_mass(0.1, 5.0)) * 981.0
    out = {}

    def intervals(gamma: float) -> np.ndarray:
        run = work / f"G{gamma}"
        vibrate_point(cfg, restart, gamma, 10.0, run)
        s = read_series(run / "series.txt")
        return collision_intervals(s["t"], s["p"], weight, gamma, 0.1, transient=0.5)

    iv = intervals(4.5)[-10:]
    out["long_flight"] = float(iv.max()) if iv.size else float("nan")
    doubled = [g for g in SCAN_GAMMAS if bb.alternation(intervals(g)[-10:]) > 1e-2]
    out["doubling_gamma"] = float(min(doubled)) if doubled else float("nan")
    return out


def main_config(dt: float) -> dict:
    return scene_config({"W": 8.0, "N": 400, "Gamma": MAIN_GAMMAS, "f": [10.0]}, timestep=dt,
                        guards=LOOSE, vibrate={"periods": 12})


def main_system(dt: float, work: Path, restart: Path) -> dict[str, float]:
    """The reduced main system, vibrated from one pile relaxed at the paper's timestep."""
    cfg = main_config(dt)
    out: dict[str, float] = {}
    wall = []
    for gamma in MAIN_GAMMAS:
        run = work / f"G{gamma}"
        summary = vibrate_point(cfg, restart, gamma, 10.0, run)
        wall.append(summary["engine_wall_s"] / 12)
        obs = analyse_run(run, cfg["analysis"])
        out[f"peak_U_G{gamma:g}"] = obs["peak_U"]
        out[f"peak_U_err_G{gamma:g}"] = obs["peak_U_err"]
        out[f"tau_G{gamma:g}"] = obs["tau_over_T"]
        out[f"tau_err_G{gamma:g}"] = obs["tau_err_over_T"]
        out[f"wave_G{gamma:g}"] = obs["wave_state"]
    out["wall_per_period_s"] = float(np.mean(wall))
    return out


def measure(dt: float, root: Path, restart: Path) -> dict[str, object]:
    row: dict[str, object] = {"dt": dt, "steps_per_mean_contact": physics.contact_time(
        1e7, 1e4, float(physics.disk_mass(0.1, 5.0)) / 2) / dt}
    parts = (("collisions", collisions), ("single", single_disk),
             ("main", lambda dt, work: main_system(dt, work, restart)))
    for name, part in parts:
        start = time.perf_counter()
        try:
            row.update(part(dt, root / f"{name}_{dt:g}"))
            row[f"{name}_ok"] = True
        except EngineError as err:
            row[f"{name}_ok"] = False
            row[f"{name}_error"] = str(err).splitlines()[0][:200]
        row[f"{name}_s"] = time.perf_counter() - start
        print(f"dt={dt:g} {name}: {row.get(name + '_error', 'ok')} "
              f"({row[name + '_s']:.0f} s)", flush=True)
    return row


#: Deterministic observables: their error against the reference is the front's error.
DETERMINISTIC = ("e_pp", "e_pw", "long_flight", "doubling_gamma")


def relative_errors(table: pd.DataFrame) -> pd.DataFrame:
    """Errors against the dt = 5e-7 s row.

    The front's ``max_rel_err`` is the largest error of the deterministic observables
    (restitution, the single disk's flight and period doubling). The main system is
    chaotic: its peak U and τ differ between any two runs by their spread over
    collisions, so they are checked against that noise floor instead
    (``main_within_noise``: every error at most twice the reference's relative standard
    error over collisions).
    """
    ref = table.iloc[0]
    m = float(physics.disk_mass(0.1, 5.0))
    exact = {"e_pp": physics.restitution(1e7, 1e4, m / 2), "e_pw": physics.restitution(
        1e7, 1e4, m)}
    err = pd.DataFrame({"dt": table["dt"]})
    for key, value in exact.items():
        err[f"err_{key}_exact"] = (table[key] - value).abs() / value
    for key in DETERMINISTIC:
        err[f"err_{key}"] = (table[key] - ref[key]).abs() / abs(ref[key])
    within = pd.Series(True, index=table.index)
    for g in MAIN_GAMMAS:
        for q, e in (("peak_U", "peak_U_err"), ("tau", "tau_err")):
            key = f"{q}_G{g:g}"
            err[f"err_{key}"] = (table[key] - ref[key]).abs() / abs(ref[key])
            err[f"noise_{key}"] = ref[f"{e}_G{g:g}"] / abs(ref[key])
            ok = (err[f"err_{key}"] <= 2 * err[f"noise_{key}"]) | err[f"noise_{key}"].isna()
            within &= ok | table[key].isna() & np.isnan(ref[key])
    err["main_within_noise"] = within
    stable = table[["collisions_ok", "single_ok", "main_ok"]].all(axis=1)
    err["max_rel_err"] = err[[f"err_{k}" for k in DETERMINISTIC]].max(axis=1)
    err.loc[~stable, "max_rel_err"] = math.inf
    err["stable"] = stable
    return err


def figure(front: pd.DataFrame) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = front[np.isfinite(front["max_rel_err"]) & (front["max_rel_err"] > 0)]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.loglog(ok["wall_per_period_s"], ok["max_rel_err"], "o-")
    for _, r in ok.iterrows():
        ax.annotate(f"dt={r['dt']:g}", (r["wall_per_period_s"], r["max_rel_err"]),
                    fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_xlabel("wall time per simulated period, 400 disks, 1 core (s)")
    ax.set_ylabel("largest relative error vs dt = 5e-7 s")
    ax.set_title("Speed against error of the timestep")
    fig.savefig(RESULTS / "timestep_front.png", dpi=150, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    if "--reanalyse" in sys.argv:  # rebuild the front from the measured raw columns
        saved = pd.read_csv(RESULTS / "timestep.csv")
        table = saved[[c for c in saved.columns
                       if not c.startswith(("err_", "noise_")) and c not in (
                           "max_rel_err", "stable", "main_within_noise", "waves_match")]]
    else:
        with tempfile.TemporaryDirectory() as tmp:
            restart = relaxed_pile(main_config(DTS[0]), Path(tmp) / "pile")
            table = pd.DataFrame([measure(dt, Path(tmp), restart) for dt in DTS])
    err = relative_errors(table)
    full = table.merge(err, on="dt")
    front = full[["dt", "steps_per_mean_contact", "wall_per_period_s", "stable",
                  "main_within_noise", "max_rel_err", "err_e_pw_exact"]].copy()
    front["speedup"] = front["wall_per_period_s"].iloc[0] / front["wall_per_period_s"]
    front.to_csv(FRONT_PATH, index=False)  # package data: what accuracy: resolves against
    figure(front)
    lines = ["# Timestep: speed against error", "",
             "max rel. error: the largest relative error of e_pp, e_pw, the single disk's",
             "long flight (Γ = 4.5) and its first period-doubling Γ (grid 0.025) against the",
             "same measurement at dt = 5e-7 s (the paper's). The main system (400 disks,",
             "12 periods, Γ = 2, 3, 4) is chaotic: its peak U and τ are checked against",
             "their noise floor instead (within noise: every error ≤ 2 × the reference's",
             "relative standard error over collisions). Wall time: 400 disks, one core.", "",
             "| dt (s) | steps / mean contact | wall / period (s) | speed-up | max rel. error |"
             " e_pw error vs closed form | main within noise | stable |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in front.iterrows():
        lines.append(f"| {r['dt']:g} | {r['steps_per_mean_contact']:.0f} | "
                     f"{r['wall_per_period_s']:.2f} | {r['speedup']:.1f} | "
                     f"{r['max_rel_err']:.3g} | {r['err_e_pw_exact']:.3g} | "
                     f"{r['main_within_noise']} | {r['stable']} |")
    write_results("timestep", full, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
