"""The narrow tube as a tube: the pile's flight time against Γ by depth, periodic and walled,
beside the exact inelastic ball (issue 11).

W = 1 (about five mean disks wide), N = 5 × depth for depths of 1, 2, 5, 10 and 20 layers
(a single row of 4 at depth 1),
with periodic x and with frictional side walls; Γ on a grid of 0.1 over 2.5–5.0 and 0.5
outside it (1.5–6); f = 10 Hz. Depths 10 and 20 are repeated with 3 seeds, and at
k_n = k_s = 1e6 (γ_n scaled by 1/√10 so that e_pp and e_pw stay the same; the timestep
scaled by √10, so that a contact keeps its number of steps). The observable is
analysis.flight: flights from the last to the first contact with the plate, in flight
while the plate force is below 5 % of the weight. For each scene: the first period doubling
(alternation of successive flight times above ALTERNATION) and the end of that window,
each bracketed by the grid, with the spread over seeds where there are several.

The exact ball (granwave.bouncing_ball) is drawn for e = e_pw and e = 0 on the same grid;
its first period doublings are bisected to 1e-4.

Cost: the accuracy front (granwave.scene.timestep_for_accuracy, ACCURACY) and a short
steady window (TRANSIENT + WINDOW periods). Writes results/tube.{csv,json,md,png}
(``--smoke``: a few Γ at depths 1 and 10, written as tube_smoke.*, with the projected
wall time of the full bench).

    .venv/bin/python bench/tube.py [--smoke]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis import flight as fl  # noqa: E402
from analysis.frames import series_to_lab  # noqa: E402
from analysis.readers import read_series  # noqa: E402
from bench.common import RESULTS, scene_config, write_results  # noqa: E402
from decks import stages  # noqa: E402
from decks.engine import EngineError  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402
from granwave.plan import Point, relax_params, vibrate_params  # noqa: E402
from granwave.scene import max_gamma_for_overlap, timestep_for_accuracy  # noqa: E402

F = 10.0
T = 1.0 / F
DEPTHS = (1, 2, 5, 10, 20)
DISKS_PER_LAYER = 5
GAMMAS = (1.5, 2.0, *np.round(np.arange(2.5, 5.0001, 0.1), 2).tolist(), 5.5, 6.0)
SMOKE_GAMMAS = (2.5, 2.8, 3.1, 3.3, 3.6, 4.0, 4.5)
SEEDED_DEPTHS = (10, 20)
SEEDS = (1, 2, 3)
SOFT_KN = 1.0e6
#: Tolerated relative error of the accuracy front (granwave/data/timestep_front.csv).
ACCURACY = 0.05
#: Periods before the steady window (the first take-off from rest and its transient) and
#: periods of the steady window whose flights are kept.
TRANSIENT = 6
WINDOW = 14
#: Settling time (s) of each pile before vibration (the paper's 1e6 steps are 0.5 s).
RELAX_TIME = 0.4
#: Alternation of successive flight times (periods) above which a run is period-doubled.
ALTERNATION = 0.05
E_PW = physics.restitution(1e7, 1e4, float(physics.disk_mass(0.1, 5.0)))


@dataclass(frozen=True)
class Scene:
    """One tube: depth (layers), side walls, normal stiffness (dyn/cm) and seed."""

    depth: int
    walls: str
    k_n: float = 1.0e7
    seed: int = 1

    @property
    def name(self) -> str:
        return f"d{self.depth}_{self.walls}_kn{self.k_n:.0e}_s{self.seed}".replace("+", "")

    @property
    def n(self) -> int:
        return disks(self.depth)


def disks(depth: int) -> int:
    """N of a tube ``depth`` layers deep: 5 per layer, but 4 for a single row (five disks of
    mean diameter 0.2 fill W = 1 exactly; seed 1's five sum to 1.044 and one sits on top)."""
    return DISKS_PER_LAYER - 1 if depth == 1 else DISKS_PER_LAYER * depth


def scenes(smoke: bool) -> list[Scene]:
    """Every scene of the bench (or of its smoke subset)."""
    walls = ("periodic", "frictional")
    if smoke:
        return [Scene(d, w) for d in (1, 10) for w in walls]
    out = [Scene(d, w) for d in DEPTHS for w in walls]
    out += [Scene(d, w, seed=s) for d in SEEDED_DEPTHS for w in walls for s in SEEDS[1:]]
    out += [Scene(d, w, k_n=SOFT_KN) for d in SEEDED_DEPTHS for w in walls]
    return out


def timestep(scene: Scene) -> float:
    """The front's timestep for ACCURACY, scaled with the contact time √(m/k_n)."""
    dt, _ = timestep_for_accuracy(ACCURACY)
    return dt * math.sqrt(1.0e7 / scene.k_n)


def scene_gammas(scene: Scene, gammas: tuple[float, ...]) -> tuple[float, ...]:
    """The Γ of the grid a scene can be shaken at: a √10 softer contact sinks √10 deeper,
    so at k_n = 1e6 the impact overlap guard (granwave.scene.max_gamma_for_overlap: 5.94
    at 10 Hz) excludes Γ = 6, where a disk indeed passes through the plate."""
    if scene.k_n == 1.0e7:
        return gammas
    probe = scene_config({"W": 1.0, "N": scene.n, "Gamma": [gammas[0]], "f": [F]},
                         contact=_soft_contact(scene), timestep=timestep(scene))
    limit = max_gamma_for_overlap(probe, F)
    return tuple(g for g in gammas if g <= limit)


def _soft_contact(scene: Scene) -> dict[str, float]:
    soft = math.sqrt(scene.k_n / 1.0e7)
    return {"k_n": scene.k_n, "k_s": scene.k_n, "gamma_n": 1.0e4 * soft}


def config(scene: Scene, gammas: tuple[float, ...]) -> dict[str, Any]:
    """The validated config of one scene (Γ cut by :func:`scene_gammas`)."""
    gammas = scene_gammas(scene, gammas)
    dt = timestep(scene)
    top: dict[str, Any] = {"relax": {"steps": round(RELAX_TIME / dt)},
                           "vibrate": {"periods": TRANSIENT + WINDOW, "dumps_per_period": 1},
                           "seeds": [scene.seed]}  # the flights need the series only
    if scene.k_n == 1.0e7:
        top["accuracy"] = ACCURACY
    else:
        top["timestep"] = dt
        top["contact"] = _soft_contact(scene)
    system = {"W": 1.0, "N": scene.n, "Gamma": list(gammas), "f": [F], "walls": scene.walls}
    return scene_config(system, **top)


def relax(scene: Scene, gammas: tuple[float, ...], root: Path) -> float:
    """Pack and settle one scene's pile; the wall time (s)."""
    start = time.perf_counter()
    cfg = config(scene, gammas)
    work = root / scene.name
    work.mkdir(parents=True, exist_ok=True)
    params = relax_params(cfg, "bench", scene.seed)
    stages.pack(params, work / "pack.data", work / "pack.json")
    stages.relax(params, work / "pack.data", work / "relax")
    return time.perf_counter() - start


def vibrate(scene: Scene, gamma: float, gammas: tuple[float, ...], root: Path) -> dict:
    """Shake one scene at Γ; its steady flights and the run's cost."""
    cfg = config(scene, gammas)
    work = root / scene.name
    params = vibrate_params(cfg, Point("bench", scene.seed, gamma, F))
    run = work / f"G{gamma:g}"
    try:
        summary = stages.vibrate(params, work / "relax" / "relax.restart", run)
    except EngineError as err:  # the guards refused the run: recorded, not averaged
        return {"rows": [], "cost": {**asdict(scene), "Gamma": gamma, "wall_s": math.nan,
                                     "steps": 0, "timestep": params["timestep"],
                                     "alternation": math.nan, "stagger": math.nan,
                                     "flights": 0, "median_flight": math.nan,
                                     "failed": str(err).splitlines()[0].split(": ", 1)[-1]}}
    s = read_series(run / "series.txt")
    h = series_to_lab(s, params)["com_y"] - s["y_plate"]
    radii = np.loadtxt(work / "pack.data", skiprows=11, ndmin=2)[:, 2] / 2
    weight = float(physics.disk_mass(radii, 5.0).sum()) * 981.0
    found = fl.steady(fl.flights(s["t"], s["p"], h, weight, T), TRANSIENT * T)
    rows = [{**asdict(scene), "Gamma": gamma, "model": "MD", "takeoff_phase":
             float(np.mod(to, T) / T), "flight": float(d / T), "rise": float(r)}
            for to, d, r in zip(found.takeoff, found.duration, found.rise, strict=True)]
    cost = {**asdict(scene), "Gamma": gamma, "wall_s": summary["wall_s"],
            "steps": summary["steps"], "timestep": params["timestep"],
            "alternation": fl.alternation(found.duration / T),
            "stagger": fl.stagger(found.duration / T), "flights": len(found),
            "median_flight": float(np.median(found.duration / T)) if len(found) else math.nan,
            "failed": ""}
    return {"rows": rows, "cost": cost}


def exact_rows(gammas: tuple[float, ...]) -> list[dict]:
    """The exact ball's steady flights on the grid, for e = e_pw and e = 0."""
    rows = []
    for e in (E_PW, 0.0):
        for g in gammas:
            ex = fl.exact_flights(g, e, F, 981.0, 24, transient=200)
            rows += [{"model": f"exact e = {e:.3f}", "Gamma": g, "takeoff_phase":
                      float(np.mod(to, T) / T), "flight": float(d / T), "rise": float(r)}
                     for to, d, r in zip(ex.takeoff, ex.duration, ex.rise, strict=True)]
    return rows


def window(alternation: pd.Series) -> tuple[float, float, float, float]:
    """Brackets (lo, hi) of the first period doubling and of the end of that window, from
    the alternation against Γ (index sorted): the last grid Γ on one side of ALTERNATION
    and the first on the other. An edge of the grid leaves that side NaN (doubled already
    at the lowest Γ; still doubled at the highest)."""
    g = alternation.index.to_numpy(float)
    doubled = alternation.to_numpy(float) > ALTERNATION
    first = np.nonzero(doubled)[0]
    if first.size == 0:
        return (g[-1], math.nan, math.nan, math.nan)
    i = int(first[0])
    start = (g[i - 1] if i > 0 else math.nan, g[i])
    after = np.nonzero(~doubled[i:])[0]
    if after.size == 0:
        return (*start, g[-1], math.nan)
    j = i + int(after[0])
    return (*start, g[j - 1], g[j])


def _summarise(brackets: list[tuple[float, float]]) -> tuple[float, float, float, str]:
    """(mean midpoint, grid half-width, seed std, bracket text) of per-seed brackets."""
    mids = np.array([0.5 * (lo + hi) for lo, hi in brackets])
    half = np.array([0.5 * (hi - lo) for lo, hi in brackets])
    los, his = [b[0] for b in brackets], [b[1] for b in brackets]
    if np.isfinite(mids).all():
        text = f"{mids.mean():.3g}"
    elif all(np.isnan(los)) and np.isfinite(his).all():
        text = f"< {max(his):g}"
    elif all(np.isnan(his)) and np.isfinite(los).all():
        text = f"> {min(los):g}"
    else:
        text = "/".join(f"[{lo:g}, {hi:g}]" for lo, hi in brackets)
    spread = float(np.std(mids)) if len(mids) > 1 and np.isfinite(mids).all() else math.nan
    return (float(mids.mean()) if np.isfinite(mids).all() else math.nan,
            float(half.max()) if np.isfinite(half).all() else math.nan, spread, text)


def table(costs: pd.DataFrame, exact: pd.DataFrame) -> pd.DataFrame:
    """Per exact ball and per (depth, walls, k_n): the first doubling and the window end
    (mean over seeds of the grid brackets' midpoints, the grid half-width, the seeds'
    standard deviation), and how far the flights are from the exact ball's (e = e_pw)
    where that is in period 1 (Γ ≤ 3.1): median over Γ of |median MD flight − exact|."""
    ball = exact[exact["model"] == f"exact e = {E_PW:.3f}"].groupby("Gamma")["flight"].median()
    out = []
    groups = [(m, [d.groupby("Gamma")["flight"].agg(lambda v: fl.alternation(v.to_numpy()))])
              for m, d in exact.groupby("model")]
    groups += [(f"depth {depth}, {walls}, k_n {k_n:.0e}",
                [ds.set_index("Gamma")["alternation"].sort_index()
                 for _, ds in d.groupby("seed")], d)
               for (depth, walls, k_n), d in costs.groupby(["depth", "walls", "k_n"])]
    for name, alts, *md in groups:
        w = [window(a) for a in alts]
        start = _summarise([(x[0], x[1]) for x in w])
        end = _summarise([(x[2], x[3]) for x in w])
        dev = math.nan
        if md:
            flights = md[0].groupby("Gamma")["median_flight"].median()
            common = [g for g in flights.index if g <= 3.1 and g in ball.index]
            dev = float(np.median(np.abs(flights[common] - ball[common]))) if common else dev
        out.append({"scene": name, "seeds": len(alts), "doubling": start[0],
                    "doubling_grid": start[1], "doubling_seed_std": start[2],
                    "doubling_text": start[3], "end": end[0], "end_grid": end[1],
                    "end_seed_std": end[2], "end_text": end[3], "ball_deviation": dev})
    return pd.DataFrame(out)


def figure(points: pd.DataFrame, name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    md = points[(points["model"] == "MD") & (points["k_n"] == 1.0e7) & (points["seed"] == 1)]
    depths = sorted(md["depth"].unique())
    fig, axes = plt.subplots(len(depths), 1, figsize=(7, 2.4 * len(depths)), sharex=True,
                             squeeze=False)
    for ax, depth in zip(axes[:, 0], depths, strict=True):
        for model, colour in ((f"exact e = {E_PW:.3f}", "k"), ("exact e = 0.000", "0.6")):
            d = points[points["model"] == model]
            ax.scatter(d["Gamma"], d["flight"], s=3, c=colour, label=model)
        for walls, colour in (("periodic", "tab:blue"), ("frictional", "tab:red")):
            d = md[(md["depth"] == depth) & (md["walls"] == walls)]
            ax.scatter(d["Gamma"], d["flight"], s=10, c=colour, marker="s", alpha=0.6,
                       label=f"MD, {walls}")
        ax.set_ylabel("flight / T")
        ax.set_title(f"depth {int(depth)} (N = {disks(int(depth))}, W = 1)", fontsize=9)
    axes[0, 0].legend(frameon=False, fontsize=7, ncol=2)
    axes[-1, 0].set_xlabel("Γ")
    fig.savefig(RESULTS / f"{name}.png", dpi=130, bbox_inches="tight")
    plt.close(fig)


def projection(costs: pd.DataFrame) -> dict[str, float]:
    """Projected wall time (s, 2 cores) of the full bench from the measured runs:
    seconds per step = a + b N, fitted to the runs (least squares)."""
    ran = costs[costs["steps"] > 0]
    b, a = np.polyfit(ran["N"], ran["wall_s"] / ran["steps"], 1)
    total = 0.0
    for sc in scenes(smoke=False):
        steps = round((TRANSIENT + WINDOW) * T / timestep(sc))
        relax_steps = round(RELAX_TIME / timestep(sc))
        total += (len(GAMMAS) * steps + relax_steps) * (a + b * sc.n)
    return {"per_step_s": float(a), "per_disk_step_s": float(b), "core_s": total,
            "wall_s_2_cores": total / 2.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--smoke", action="store_true", help="a few Γ at depths 1 and 10")
    parser.add_argument("--keep", type=Path, help="keep the runs in this folder")
    args = parser.parse_args()
    gammas = SMOKE_GAMMAS if args.smoke else GAMMAS
    name = "tube_smoke" if args.smoke else "tube"
    todo = scenes(args.smoke)
    start = time.perf_counter()
    exact = pd.DataFrame(exact_rows(gammas))
    exact_s = time.perf_counter() - start
    bisected = {"e_pw": bb.first_period_doubling(E_PW, 3.0, 3.4),
                "e_0": bb.period_doubling_inelastic()}
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        md_start = time.perf_counter()
        with ProcessPoolExecutor(2) as pool:
            relax_s = dict(zip(todo, pool.map(relax, todo, [gammas] * len(todo),
                                              [root] * len(todo)), strict=True))
            jobs = [pool.submit(vibrate, sc, g, gammas, root)
                    for sc in sorted(todo, key=lambda s: -s.n)
                    for g in scene_gammas(sc, gammas)]
            results = [j.result() for j in jobs]
        md_s = time.perf_counter() - md_start
    rows = [r for res in results for r in res["rows"]]
    costs = pd.DataFrame([res["cost"] for res in results])
    costs["N"] = costs["depth"].map(disks)
    points = pd.concat([exact, pd.DataFrame(rows)], ignore_index=True)
    summary = table(costs, exact)
    figure(points, name)
    proj = projection(costs)
    dt = timestep(Scene(1, "periodic"))
    lines = [f"# The narrow tube by depth{' (smoke subset)' if args.smoke else ''}", "",
             f"W = 1, N = {DISKS_PER_LAYER} × depth (4 at depth 1: one row), f = {F:g} Hz; "
             f"accuracy {ACCURACY} "
             f"(dt = {dt:g} s; k_n = 1e6 runs at dt × √10); {TRANSIENT} transient + "
             f"{WINDOW} steady periods per Γ; relax {RELAX_TIME} s. Flights from "
             "analysis.flight (plate force below "
             f"{fl.FRACTION:g} M g); period doubled where the alternation of successive "
             f"flights exceeds {ALTERNATION} T. Exact first doublings (bisection): "
             f"e_pw = {E_PW:.4f}: {bisected['e_pw']:.4f}; e = 0: {bisected['e_0']:.4f}.", "",
             "| scene | seeds | first doubling Γ | ± grid | ± seeds | window end Γ | ± grid "
             "| ± seeds | flight − ball (T), Γ ≤ 3.1 |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in summary.iterrows():
        lines.append(f"| {r['scene']} | {r['seeds']} | {r['doubling_text']} | "
                     f"{r['doubling_grid']:.2g} | {r['doubling_seed_std']:.2g} | "
                     f"{r['end_text']} | {r['end_grid']:.2g} | {r['end_seed_std']:.2g} | "
                     f"{r['ball_deviation']:.3f} |")
    base = costs[(costs["seed"] == 1) & (costs["k_n"] == 1.0e7)]
    alt = base.pivot_table(index="Gamma", columns=["depth", "walls"], values="alternation")
    stag = base.pivot_table(index="Gamma", columns=["depth", "walls"], values="stagger")
    lines += ["", "Alternation of successive flights (median |τ_{k+1} − τ_k|, periods), "
              "seed 1, k_n = 1e7:", "", alt.round(3).to_markdown(), "",
              "Stagger (|mean of even − mean of odd flights|, periods): period 2 that keeps "
              "its parity, not jitter:", "", stag.round(3).to_markdown()]
    failed = costs[costs["failed"] != ""]
    if len(failed):
        lines += ["", "Runs the guards refused (not averaged; the grid stops there):", ""]
        lines += [f"- depth {r['depth']}, {r['walls']}, k_n {r['k_n']:.0e}, seed {r['seed']}, "
                  f"Γ = {r['Gamma']:g}: {r['failed']}" for _, r in failed.iterrows()]
    lines += ["", f"Wall time: exact ball {exact_s:.0f} s; MD {md_s:.0f} s on 2 cores "
              f"({len(results)} runs, relaxations {sum(relax_s.values()):.0f} core-s). "
              f"Cost model {proj['per_step_s']:.3g} s/step + {proj['per_disk_step_s']:.3g} "
              f"s/(disk step): the full bench ({len(scenes(False))} scenes × {len(GAMMAS)} Γ) "
              f"projects to {proj['wall_s_2_cores'] / 60:.0f} min on 2 cores."]
    write_results(name, points, "\n".join(lines),
                  {"exact_s": exact_s, "md_s": md_s, "projection": proj,
                   "bisected": bisected, "costs": costs.to_dict("records"),
                   "table": summary.to_dict("records"), "accuracy": ACCURACY,
                   "timestep": dt, "transient_periods": TRANSIENT,
                   "window_periods": WINDOW})
    print("\n".join(lines))


if __name__ == "__main__":
    main()
