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
that ``accuracy`` in the config reads; only a run into bench/results writes it, any other
``--out`` gets its own timestep_front.csv), results/timestep_front.png and
results/timestep.md.

    .venv/bin/python bench/timestep.py               # about 10 minutes on one core
    .venv/bin/python bench/timestep.py --reanalyse   # the front again from timestep.csv
    .venv/bin/python bench/timestep.py --smoke --out DIR   # 2 timesteps, tiny scenes
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.events import collision_intervals  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from analysis.readers import read_series  # noqa: E402
from bench.common import (  # noqa: E402
    RESULTS,
    bench_parser,
    output_dir,
    relaxed_pile,
    scene_config,
    vibrate_point,
    write_results,
)
from decks.engine import EngineError  # noqa: E402
from decks.verification import binary_collision  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402
from granwave.plan import relax_params  # noqa: E402
from granwave.scene import FRONT_PATH, steps_per_period  # noqa: E402

#: Guards loosened so that the sweep can go past the config's own limit.
LOOSE = {"min_steps_per_contact": 0.5}
#: Snapshots per period where the period's steps allow (the config's default).
DUMPS_PER_PERIOD = 40
F = 10.0


@dataclass(frozen=True)
class Sizes:
    """The timesteps (the first is the reference), the single disk's scan and run length,
    and the reduced main system (W, N), its Γ, run length and relaxation (None: the
    config's default)."""

    dts: tuple[float, ...] = (5e-7, 1e-6, 2e-6, 4e-6, 8e-6, 1.6e-5, 3.2e-5, 6.4e-5)
    scan_gammas: tuple[float, ...] = field(
        default_factory=lambda: tuple(np.round(np.arange(3.0, 3.401, 0.025), 3)))
    single_periods: float = 25.0
    main: tuple[float, int] = (8.0, 400)
    main_gammas: tuple[float, ...] = (2.0, 3.0, 4.0)
    main_periods: float = 12.0
    main_relax_steps: int | None = None


#: Seconds: two timesteps, one scan Γ, a 30-disk main system at one Γ, 3 periods each.
SMOKE = Sizes(dts=(2e-6, 8e-6), scan_gammas=(3.4,), single_periods=3.0, main=(2.0, 30),
              main_gammas=(3.0,), main_periods=3.0, main_relax_steps=100_000)


def dumps_per_period(dt: float) -> int:
    """The most snapshots per period, up to :data:`DUMPS_PER_PERIOD`, that divide the
    period's steps at ``dt`` (the config refuses snapshots that drift through the period:
    12500 steps at 8e-6 s take 25, 1563 at 6.4e-5 s only 3)."""
    steps = steps_per_period(F, dt)
    return max(k for k in range(1, DUMPS_PER_PERIOD + 1) if steps % k == 0)


def collision_config(dt: float) -> dict:
    """The binary collisions' config at ``dt``."""
    return scene_config({"W": 1.0, "N": 1, "Gamma": [3.0], "f": [F]}, timestep=dt,
                        guards=LOOSE, vibrate={"dumps_per_period": dumps_per_period(dt)})


def collisions(dt: float, work: Path, size: Sizes) -> dict[str, float]:
    """e_pp and e_pw of head-on collisions of mean disks at ``dt``."""
    cfg = collision_config(dt)
    params = relax_params(cfg, "bench", 1)
    pp = binary_collision(params, work / "pp", 0.1, 0.1)["e"]
    pw = binary_collision(params, work / "pw", 0.1, None)["e"]
    return {"e_pp": pp, "e_pw": pw}


def single_config(dt: float, size: Sizes) -> dict:
    """The single disk's config at ``dt`` (the mean radius, settled for 0.05 s)."""
    return scene_config({"W": 1.0, "N": 1, "Gamma": [4.5, *size.scan_gammas], "f": [F]},
                        timestep=dt, guards=LOOSE, particles={"radius_std": 0.0},
                        relax={"steps": max(1, round(0.05 / dt))},
                        vibrate={"periods": size.single_periods,
                                 "dumps_per_period": dumps_per_period(dt)})


def single_disk(dt: float, work: Path, size: Sizes) -> dict[str, float]:
    """The single disk's long flight at Γ = 4.5 and its first doubling on the scan."""
    cfg = single_config(dt, size)
    restart = relaxed_pile(cfg, work)
    weight = float(physics.disk_mass(0.1, 5.0)) * 981.0
    out = {}

    def intervals(gamma: float) -> np.ndarray:
        run = work / f"G{gamma}"
        vibrate_point(cfg, restart, gamma, F, run)
        s = read_series(run / "series.txt")
        return collision_intervals(s["t"], s["p"], weight, gamma, 0.1, transient=0.5)

    iv = intervals(4.5)[-10:]
    out["long_flight"] = float(iv.max()) if iv.size else float("nan")
    doubled = [g for g in size.scan_gammas if bb.alternation(intervals(g)[-10:]) > 1e-2]
    out["doubling_gamma"] = float(min(doubled)) if doubled else float("nan")
    return out


def main_config(dt: float, size: Sizes) -> dict:
    """The reduced main system's config at ``dt``."""
    width, n = size.main
    relax = {"relax": {"steps": size.main_relax_steps}} if size.main_relax_steps else {}
    return scene_config({"W": width, "N": n, "Gamma": list(size.main_gammas), "f": [F]},
                        timestep=dt,
                        guards=LOOSE, vibrate={"periods": size.main_periods,
                                               "dumps_per_period": dumps_per_period(dt)},
                        **relax)


def main_system(dt: float, work: Path, restart: Path, size: Sizes) -> dict[str, float]:
    """The reduced main system, vibrated from one pile relaxed at the reference timestep."""
    cfg = main_config(dt, size)
    out: dict[str, float] = {}
    wall = []
    for gamma in size.main_gammas:
        run = work / f"G{gamma}"
        summary = vibrate_point(cfg, restart, gamma, F, run)
        wall.append(summary["engine_wall_s"] / size.main_periods)
        obs = analyse_run(run, cfg["analysis"])
        out[f"peak_U_G{gamma:g}"] = obs["peak_U"]
        out[f"peak_U_err_G{gamma:g}"] = obs["peak_U_err"]
        out[f"tau_G{gamma:g}"] = obs["tau_over_T"]
        out[f"tau_err_G{gamma:g}"] = obs["tau_err_over_T"]
        out[f"wave_G{gamma:g}"] = obs["wave_state"]
    out["wall_per_period_s"] = float(np.mean(wall))
    return out


def measure(dt: float, root: Path, restart: Path, size: Sizes) -> dict[str, object]:
    """Every measurement at ``dt``; a part the engine refuses is recorded as unstable."""
    row: dict[str, object] = {"dt": dt, "steps_per_mean_contact": physics.contact_time(
        1e7, 1e4, float(physics.disk_mass(0.1, 5.0)) / 2) / dt}
    parts: tuple[tuple[str, Callable[[float, Path, Sizes], dict[str, float]]], ...] = (
        ("collisions", collisions), ("single", single_disk),
        ("main", lambda dt, work, size: main_system(dt, work, restart, size)))
    for name, part in parts:
        start = time.perf_counter()
        try:
            row.update(part(dt, root / f"{name}_{dt:g}", size))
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


def relative_errors(table: pd.DataFrame, gammas: Sequence[float]) -> pd.DataFrame:
    """Errors against the first row (the reference timestep); ``gammas``: the main
    system's.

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
    for g in gammas:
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


def figure(front: pd.DataFrame, out: Path) -> None:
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
    fig.savefig(out / "timestep_front.png", dpi=150, bbox_inches="tight")
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """Measure every timestep (or rebuild from timestep.csv); write the front and
    ``timestep.*``."""
    parser = bench_parser(__doc__)
    parser.add_argument("--reanalyse", action="store_true",
                        help="rebuild the front from the measured columns of timestep.csv")
    args = parser.parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    if args.reanalyse:  # rebuild the front from the measured raw columns
        saved = pd.read_csv(out / "timestep.csv")
        table = saved[[c for c in saved.columns
                       if not c.startswith(("err_", "noise_")) and c not in (
                           "max_rel_err", "stable", "main_within_noise", "waves_match")]]
    else:
        with tempfile.TemporaryDirectory() as tmp:
            restart = relaxed_pile(main_config(size.dts[0], size), Path(tmp) / "pile")
            table = pd.DataFrame([measure(dt, Path(tmp), restart, size) for dt in size.dts])
    err = relative_errors(table, size.main_gammas)
    full = table.merge(err, on="dt")
    front = full[["dt", "steps_per_mean_contact", "wall_per_period_s", "stable",
                  "main_within_noise", "max_rel_err", "err_e_pw_exact"]].copy()
    front["speedup"] = front["wall_per_period_s"].iloc[0] / front["wall_per_period_s"]
    # package data (what accuracy: resolves against) only from a run into bench/results
    measured = out.resolve() == RESULTS.resolve()
    front.to_csv(FRONT_PATH if measured else out / "timestep_front.csv", index=False)
    figure(front, out)
    lines = ["# Timestep: speed against error", "",
             "max rel. error: the largest relative error of e_pp, e_pw, the single disk's",
             "long flight (Γ = 4.5) and its first period-doubling Γ (grid "
             f"{float(np.diff(size.scan_gammas).min(initial=np.inf)):g}) against the",
             f"same measurement at dt = {size.dts[0]:g} s (the paper's). The main system "
             f"({size.main[1]} disks,",
             f"{size.main_periods:g} periods, Γ = 2, 3, 4) is chaotic: its peak U and τ are "
             "checked against",
             "their noise floor instead (within noise: every error ≤ 2 × the reference's",
             f"relative standard error over collisions). Wall time: {size.main[1]} disks, "
             "one core.", "",
             "| dt (s) | steps / mean contact | wall / period (s) | speed-up | max rel. error |"
             " e_pw error vs closed form | main within noise | stable |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in front.iterrows():
        lines.append(f"| {r['dt']:g} | {r['steps_per_mean_contact']:.0f} | "
                     f"{r['wall_per_period_s']:.2f} | {r['speedup']:.1f} | "
                     f"{r['max_rel_err']:.3g} | {r['err_e_pw_exact']:.3g} | "
                     f"{r['main_within_noise']} | {r['stable']} |")
    write_results("timestep", full, "\n".join(lines), out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
