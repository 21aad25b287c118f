"""The narrow tube's pile motion by depth, periodic and walled, beside the exact inelastic
ball (issue 11; classified as issue 17, item 7 asks).

W = 1 (about five mean disks wide), N = 5 × depth for depths of 5, 10 and 20 layers, with
frictional side walls (config.yaml's tube) and with periodic x; Γ from 1.5 to 5 in steps of
0.5; f = 10 Hz; seeds 1, 2 and 3. Each run is TRANSIENT + WINDOW periods; the last WINDOW
are read: the pile's flights (analysis.flight: in flight while the plate force is below
5 % of the weight, hops shorter than 0.2 T not counted), the Poincaré section (the centre
of mass's height above the plate once per period with the plate at its lowest) and, from
them, the motion class of :func:`analysis.flight.pile_motion`: period 1, noisy period 1,
period 2, the 2T orbit or irregular.

The exact ball (granwave.bouncing_ball) for e = e_pw and e = 0 is classified by the same
function from its own flights and Poincaré section over the same window, on a grid of
EXACT_STEP, beside its bifurcations from the exact map: the first period doubling
(bisected to 1e-4; √(4 + π²) at e = 0) and the end of the period-2 orbit, where the short
flight falls below the 0.2 T hop cut and where it vanishes (bisected on the landings per
period to 1e-3).

Cost: the accuracy front (granwave.scene.timestep_for_accuracy, ACCURACY). Writes
results/tube.{csv,json,md,png}; ``--runs DIR`` keeps each run's series (t, p, h) in DIR and
reuses them, so that the tables can be rebuilt without the engine; the options below pick a
subset (written under ``--name``).

    .venv/bin/python bench/tube.py [--runs DIR] [--depths 10] [--gammas 2.5 4.5] ...
    .venv/bin/python bench/tube.py --smoke --out DIR   # depth 2, Γ = 2 and 4, 12 periods
"""

from __future__ import annotations

import json
import math
import resource
import sys
import tempfile
import time
from collections.abc import Sequence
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
from bench.common import bench_parser, output_dir, scene_config, write_results  # noqa: E402
from decks import stages  # noqa: E402
from decks.engine import EngineError  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402
from granwave.plan import Point, relax_params, vibrate_params  # noqa: E402
from granwave.scene import timestep_for_accuracy  # noqa: E402

F = 10.0
T = 1.0 / F
G = 981.0
#: Length scale of the Poincaré heights: g/ω² (cm).
LENGTH = G / (2.0 * math.pi * F) ** 2
DEPTHS = (5, 10, 20)
DISKS_PER_LAYER = 5
WALLS = ("frictional", "periodic")
SEEDS = (1, 2, 3)
GAMMAS = tuple(np.round(np.arange(1.5, 5.0001, 0.5), 2).tolist())
#: Γ step of the exact balls' classification.
EXACT_STEP = 0.05
#: Tolerated relative error of the accuracy front (granwave/data/timestep_front.csv): 0.05
#: gives dt = 8e-6 s (39 steps per mean disk–plate contact); 0.02 (2e-6 s) would cost 4×,
#: beyond this bench's 15 CPU-minutes at 3 depths × 2 walls × 3 seeds × 8 Γ.
ACCURACY = 0.05
#: Periods before the steady window (the first take-off from rest and its transient: 5–19 T,
#: bench/results/convergence.md) and periods of the steady window that are read.
TRANSIENT = 14
WINDOW = 30
#: Settling time (s) of each pile before vibration (the paper's 1e6 steps are 0.5 s).
RELAX_TIME = 0.4
#: The hop share: among the airborne gaps longer than this (periods), those shorter than
#: the hop cut (analysis.flight.MIN_FLIGHT, 0.2 T), which are not counted as flights.
HOP_MIN = 0.02
E_PW = physics.restitution(1e7, 1e4, float(physics.disk_mass(0.1, 5.0)))
#: Where ``--runs`` keeps the cost of each invocation that ran the engine.
ENGINE_LOG = "engine_cost.json"
#: The figure draws landing phases from −PHASE_FROM to 1 − PHASE_FROM (periods).
PHASE_FROM = 0.2
#: Short codes of the classes in the tables and the figure.
CODE = {"period 1": "1", "noisy period 1": "n1", "period 2": "2", "2T orbit": "2T",
        "irregular": "irr", fl.UNDETERMINED: "?"}


@dataclass(frozen=True)
class Sizes:
    """The grid and lengths of one invocation: the default depths, seeds and Γ (the
    command line picks others), the periods before and in the steady window, the
    settling time, the exact balls' Γ step, and the bisections' tolerances (first
    doubling, end of the period-2 orbit) and landings per 2T-orbit test."""

    depths: tuple[int, ...] = DEPTHS
    seeds: tuple[int, ...] = SEEDS
    gammas: tuple[float, ...] = GAMMAS
    transient: int = TRANSIENT
    window: int = WINDOW
    relax_time: float = RELAX_TIME
    exact_step: float = EXACT_STEP
    tol: float = 1e-4
    orbit_tol: float = 1e-3
    orbit_landings: int = 400


#: Seconds: one 10-disk depth, one seed, Γ = 2 and 4, the classifier's fewest periods
#: (analysis.flight.MIN_PERIODS) after a 2-period transient, coarse bisections.
SMOKE = Sizes(depths=(2,), seeds=(1,), gammas=(2.0, 4.0), transient=2, window=fl.MIN_PERIODS,
              exact_step=1.0, tol=0.2, orbit_tol=0.4, orbit_landings=100)


@dataclass(frozen=True)
class Scene:
    """One tube: depth (layers), side walls and seed."""

    depth: int
    walls: str
    seed: int = 1

    @property
    def name(self) -> str:
        return f"d{self.depth}_{self.walls}_s{self.seed}"

    @property
    def n(self) -> int:
        return DISKS_PER_LAYER * self.depth


def timestep() -> float:
    """The front's timestep for ACCURACY."""
    return timestep_for_accuracy(ACCURACY)[0]


def config(scene: Scene, gammas: tuple[float, ...], size: Sizes) -> dict[str, Any]:
    """The validated config of one scene."""
    top: dict[str, Any] = {"relax": {"steps": round(size.relax_time / timestep())},
                           "vibrate": {"periods": size.transient + size.window,
                                       "dumps_per_period": 1},
                           "seeds": [scene.seed], "accuracy": ACCURACY}
    system = {"W": 1.0, "N": scene.n, "Gamma": list(gammas), "f": [F], "walls": scene.walls}
    return scene_config(system, **top)


def _cached(runs: Path, scene: Scene, gamma: float) -> Path:
    return runs / scene.name / f"G{gamma:g}.npz"


def relax(scene: Scene, gammas: tuple[float, ...], root: Path, size: Sizes) -> float:
    """Pack and settle one scene's pile; the wall time (s)."""
    start = time.perf_counter()
    cfg = config(scene, gammas, size)
    work = root / scene.name
    work.mkdir(parents=True, exist_ok=True)
    params = relax_params(cfg, "bench", scene.seed)
    stages.pack(params, work / "pack.data", work / "pack.json")
    stages.relax(params, work / "pack.data", work / "relax")
    return time.perf_counter() - start


def vibrate(scene: Scene, gamma: float, gammas: tuple[float, ...], root: Path,
            runs: Path, size: Sizes) -> None:
    """Shake one scene at Γ; keep its series (t, p, h = centre of mass − plate) and cost
    in ``runs`` (a refused run keeps its reason)."""
    cfg = config(scene, gammas, size)
    work = root / scene.name
    params = vibrate_params(cfg, Point("bench", scene.seed, gamma, F))
    run = work / f"G{gamma:g}"
    out = _cached(runs, scene, gamma)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        summary = stages.vibrate(params, work / "relax" / "relax.restart", run)
    except EngineError as err:  # the guards refused the run: recorded, not classified
        np.savez(out, failed=str(err).splitlines()[0].split(": ", 1)[-1])
        return
    s = read_series(run / "series.txt")
    h = series_to_lab(s, params)["com_y"] - s["y_plate"]
    radii = np.loadtxt(work / "pack.data", skiprows=11, ndmin=2)[:, 2] / 2
    weight = float(physics.disk_mass(radii, 5.0).sum()) * G
    np.savez_compressed(out, t=s["t"], p=s["p"].astype(np.float32), h=h.astype(np.float32),
                        weight=weight, wall_s=summary["wall_s"], steps=summary["steps"],
                        timestep=params["timestep"], failed="")
    for name in ("dump.lammpstrj.gz", "series.txt", "final.restart"):
        (run / name).unlink(missing_ok=True)


def classify_run(scene: Scene, gamma: float, runs: Path,
                 size: Sizes) -> tuple[dict, list[dict]]:
    """One kept run's motion (a row of the run table) and its steady landings."""
    data = np.load(_cached(runs, scene, gamma))
    row: dict[str, Any] = {**asdict(scene), "N": scene.n, "Gamma": gamma,
                           "failed": str(data["failed"])}
    if row["failed"]:
        return {**row, "class": "failed", "wall_s": math.nan, "steps": 0}, []
    t, p, h = data["t"], data["p"].astype(float), data["h"].astype(float)
    weight = float(data["weight"])
    start = size.transient * T
    found = fl.steady(fl.flights(t, p, h, weight, T), start)
    every = fl.steady(fl.flights(t, p, h, weight, T, min_flight=HOP_MIN), start)
    main = fl.main_landings(t, p, weight, gamma, T)
    main = main[main >= start]
    motion = fl.pile_motion(main / T, fl.poincare(t, h, T, start), LENGTH)
    row.update({**motion.as_dict(""), "wall_s": float(data["wall_s"]),
                "steps": int(data["steps"]), "timestep": float(data["timestep"]),
                "alternation": fl.alternation(found.duration / T),
                "median_flight": (float(np.median(found.duration / T)) if len(found)
                                  else math.nan),
                "hop_share": (float(np.mean(every.duration < fl.MIN_FLIGHT * T)) if len(every)
                              else math.nan)})
    landings = [{**asdict(scene), "Gamma": gamma, "model": "MD",
                 "landing_phase": float(np.mod(x / T, 1.0))} for x in main]
    return row, landings


def exact_gammas(lo: float, hi: float, step: float = EXACT_STEP) -> np.ndarray:
    """The exact balls' Γ grid from ``lo`` to ``hi``."""
    return np.round(np.arange(lo, hi + 1e-9, step), 3)


def exact_model(e: float) -> str:
    return f"exact e = {e:.3f}"


def exact_runs(gammas: np.ndarray, size: Sizes) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The exact balls (e = e_pw and 0) over the same window: per Γ the class (as
    :func:`classify_run`) and the steady landings."""
    rows, landings = [], []
    for e in (E_PW, 0.0):
        for g in gammas:
            found, z = fl.exact_motion(float(g), e, F, G, size.transient, size.window)
            motion = fl.pile_motion(found.landing / T, z, LENGTH)
            rows.append({"model": exact_model(e), "Gamma": float(g), **motion.as_dict("")})
            landings += [{"model": exact_model(e), "Gamma": float(g),
                          "landing_phase": float(np.mod(x / T, 1.0)), "flight": float(d / T)}
                         for x, d in zip(found.landing, found.duration, strict=True)]
    return pd.DataFrame(rows), pd.DataFrame(landings)


def class_starts(classes: pd.Series) -> list[tuple[float, str]]:
    """(Γ, class) where each run of equal classes along Γ starts (``classes`` indexed by
    Γ, sorted)."""
    out, prev = [], None
    for g, c in classes.sort_index().items():
        if c != prev:
            out.append((float(g), str(c)))
        prev = c
    return out


def two_t_orbit(e: float, min_flight: float, lo: float = 4.4, hi: float = 4.8,
                tol: float = 1e-3, n: int = 400) -> float:
    """Γ in [lo, hi] where the exact ball starts landing once every two periods (median
    landing interval of the last n/2 of ``n`` landings above 1.5 T), flights shorter than
    ``min_flight`` periods not counted: the end of the period-2 orbit, by bisection."""
    def two_t(g: float) -> bool:
        landings = bb.landings(g, e, n, min_flight=min_flight * 2 * math.pi)
        return float(np.median(np.diff(landings[n // 2:]))) / (2 * math.pi) > 1.5

    if two_t(lo) or not two_t(hi):
        raise ValueError(f"[{lo}, {hi}] does not bracket the 2T orbit at e = {e}")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if two_t(mid) else (mid, hi)
    return 0.5 * (lo + hi)


def bifurcations(size: Sizes) -> dict[str, dict[str, float]]:
    """The exact map's first period doubling and end of the period-2 orbit, per e."""
    def orbit(e: float, min_flight: float) -> float:
        return two_t_orbit(e, min_flight, tol=size.orbit_tol, n=size.orbit_landings)

    return {
        exact_model(E_PW): {"period 2": bb.first_period_doubling(E_PW, 3.0, 3.4,
                                                                 tol=size.tol),
                            "2T orbit": orbit(E_PW, fl.MIN_FLIGHT),
                            "2T orbit (no hop cut)": orbit(E_PW, 0.1)},
        exact_model(0.0): {"period 2": bb.period_doubling_inelastic(),
                           "2T orbit": orbit(0.0, fl.MIN_FLIGHT),
                           "2T orbit (no hop cut)": orbit(0.0, 0.1)},
    }


def agreement(classes: pd.Series) -> str:
    """The seeds' classes as "code" (all agree) or "code n/m, code n/m" (most first)."""
    counts = classes.map(lambda c: CODE.get(c, c)).value_counts()
    if len(counts) == 1:
        return f"{counts.index[0]} ({counts.iloc[0]}/{len(classes)})"
    return ", ".join(f"{k} {v}/{len(classes)}" for k, v in counts.items())


def class_table(runs: pd.DataFrame, exact: pd.DataFrame, walls: str) -> pd.DataFrame:
    """Γ × (exact balls, depths): the class code, with the seeds' agreement."""
    d = runs[runs["walls"] == walls]
    out = pd.DataFrame(index=sorted(d["Gamma"].unique()))
    out.index.name = "Γ"
    for model, ex in exact.groupby("model", sort=False):
        ex = ex.set_index("Gamma")["class"]
        out[model] = [CODE[ex[g]] if g in ex.index else "" for g in out.index]
    for depth, dd in d.groupby("depth"):
        col = dd.groupby("Gamma")["class"].agg(agreement)
        out[f"depth {depth}"] = [col.get(g, "") for g in out.index]
    return out


def scalar_table(runs: pd.DataFrame, walls: str, value: str) -> pd.DataFrame:
    """Γ × depth: mean ± standard deviation over seeds of ``value``."""
    d = runs[(runs["walls"] == walls) & (runs["class"] != "failed")]
    agg = d.groupby(["Gamma", "depth"])[value].agg(["mean", "std"])
    text = agg.apply(lambda r: f"{r['mean']:.2f} ± {r['std']:.2f}"
                     if np.isfinite(r["std"]) else f"{r['mean']:.2f}", axis=1)
    out = text.unstack("depth")
    out.columns = [f"depth {c}" for c in out.columns]
    out.index.name = "Γ"
    return out


DOUBLED = ("period 2", "2T orbit")


def first_doubled(runs: pd.DataFrame) -> pd.DataFrame:
    """Per walls and depth: the lowest Γ from which a majority of the seeds is doubled
    (period 2 or the 2T orbit) at every larger Γ, and the lowest Γ where any seed is."""
    rows = []
    for (walls, depth), d in runs[runs["class"] != "failed"].groupby(["walls", "depth"]):
        share = d.groupby("Gamma")["class"].agg(lambda c: float(np.mean(c.isin(DOUBLED))))
        stays = [g for g in share.index if (share[share.index >= g] > 0.5).all()]
        rows.append({"walls": walls, "depth": depth,
                     "doubled from (majority, at every larger Γ)":
                         min(stays) if stays else math.nan,
                     "first doubled (any seed)": (float(share[share > 0].index.min())
                                                  if (share > 0).any() else math.nan)})
    return pd.DataFrame(rows)


def seed_table(runs: pd.DataFrame, walls: str, value: str, fmt: str = "{:g}") -> pd.DataFrame:
    """Γ × depth: each seed's ``value``, "seed 1/seed 2/seed 3"."""
    d = runs[(runs["walls"] == walls) & (runs["class"] != "failed")].sort_values("seed")
    text = d.groupby(["Gamma", "depth"])[value].agg(
        lambda v: "/".join(fmt.format(x) for x in v))
    out = text.unstack("depth")
    out.columns = [f"depth {c}" for c in out.columns]
    out.index.name = "Γ"
    return out


def figure(runs: pd.DataFrame, landings: pd.DataFrame, exact: pd.DataFrame,
           exact_landings: pd.DataFrame, name: str, out: Path) -> None:
    """Per walls (columns) and depth (rows): every steady main landing's phase against Γ
    (seeds side by side) over the exact balls' (e = e_pw black, e = 0 grey), the seeds'
    classes above; the bottom row the lag-1 correlation of the landing phase."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def shown(phase: pd.Series) -> pd.Series:  # phases from −0.2 to 0.8
        return phase.where(phase < 1.0 - PHASE_FROM, phase - 1.0)

    depths = sorted(runs["depth"].unique())
    walls = [w for w in WALLS if w in set(runs["walls"])]
    fig, axes = plt.subplots(len(depths) + 1, len(walls), figsize=(6.4 * len(walls),
                             2.7 * (len(depths) + 1)), sharex=True, squeeze=False)
    colours = {1: "tab:blue", 2: "tab:orange", 3: "tab:green"}
    offset = {1: -0.1, 2: 0.0, 3: 0.1}
    for j, wall in enumerate(walls):
        for i, depth in enumerate(depths):
            ax = axes[i, j]
            for model, colour in ((exact_model(E_PW), "k"), (exact_model(0.0), "0.6")):
                d = exact_landings[exact_landings["model"] == model]
                ax.scatter(d["Gamma"], shown(d["landing_phase"]), s=2, c=colour, lw=0,
                           label=model, zorder=1)
            here = runs[(runs["walls"] == wall) & (runs["depth"] == depth)]
            for seed, colour in colours.items():
                d = landings[(landings["walls"] == wall) & (landings["depth"] == depth)
                             & (landings["seed"] == seed)]
                ax.scatter(d["Gamma"] + offset[seed], shown(d["landing_phase"]), s=7,
                           c=colour, marker="s", alpha=0.5, lw=0, label=f"MD seed {seed}",
                           zorder=2)
            for g, d in here.groupby("Gamma"):
                codes = "/".join(CODE.get(c, c) for c in d.sort_values("seed")["class"])
                ax.text(g, 1.03, codes, fontsize=6.5, ha="center",
                        transform=ax.get_xaxis_transform())
            ax.set_ylim(-PHASE_FROM, 1.0 - PHASE_FROM)
            ax.set_ylabel("landing phase t/T")
            ax.set_title(f"{wall}, depth {depth} (N = {DISKS_PER_LAYER * depth}); classes of "
                         "seeds 1/2/3", fontsize=9, pad=14)
        ax = axes[-1, j]
        for depth, marker in zip(depths, "os^", strict=False):
            d = runs[(runs["walls"] == wall) & (runs["depth"] == depth)]
            ax.scatter(d["Gamma"] + d["seed"].map(offset), d["lag1"], s=14, marker=marker,
                       label=f"depth {depth}")
        ax.axhline(fl.ALTERNATING, color="k", lw=0.8, ls="--")
        ax.set_ylim(-1.05, 1.05)
        ax.set_ylabel("lag-1 corr. of landing phase")
        ax.set_xlabel("Γ")
        ax.legend(frameon=False, fontsize=7, ncol=3)
    axes[0, 0].legend(frameon=False, fontsize=6, ncol=2, loc="upper left")
    fig.tight_layout()
    fig.savefig(out / f"{name}.png", dpi=130, bbox_inches="tight")
    plt.close(fig)


def run_engine(todo: list[Scene], gammas: tuple[float, ...], runs: Path,
               size: Sizes) -> dict[str, float]:
    """Relax and shake every scene whose runs ``runs`` lacks; wall and CPU time (s)."""
    missing = [(sc, g) for sc in todo for g in gammas if not _cached(runs, sc, g).exists()]
    scenes_needed = sorted({sc for sc, _ in missing}, key=lambda s: -s.n)
    start = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(2) as pool:
        root = Path(tmp)
        list(pool.map(relax, scenes_needed, [gammas] * len(scenes_needed),
                      [root] * len(scenes_needed), [size] * len(scenes_needed)))
        jobs = [pool.submit(vibrate, sc, g, gammas, root, runs, size)
                for sc, g in sorted(missing, key=lambda x: -x[0].n)]
        for job in jobs:
            job.result()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cost = {"runs": len(missing), "wall_s": time.perf_counter() - start,
            "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)}
    if missing:  # every invocation that ran the engine, kept beside the runs
        log = runs / ENGINE_LOG
        past = json.loads(log.read_text()) if log.exists() else []
        log.write_text(json.dumps(past + [cost], indent=1) + "\n")
    return cost


def engine_cost(runs: Path) -> dict[str, float]:
    """The engine's cost summed over the invocations that made the kept runs."""
    log = runs / ENGINE_LOG
    past = json.loads(log.read_text()) if log.exists() else []
    return {k: float(sum(c[k] for c in past)) for k in ("runs", "wall_s", "cpu_s")}


def main(argv: Sequence[str] | None = None) -> int:
    """Classify the tubes and the exact balls; write ``<name>.*``."""
    parser = bench_parser(__doc__)
    parser.add_argument("--runs", type=Path, help="keep (and reuse) the runs' series here")
    parser.add_argument("--depths", type=int, nargs="+", help=f"default {DEPTHS}")
    parser.add_argument("--walls", nargs="+", default=list(WALLS), choices=WALLS)
    parser.add_argument("--seeds", type=int, nargs="+", help=f"default {SEEDS}")
    parser.add_argument("--gammas", type=float, nargs="+", help="default 1.5 to 5 by 0.5")
    parser.add_argument("--name", default="tube", help="results/<name>.*")
    args = parser.parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    gammas = tuple(args.gammas or size.gammas)
    todo = [Scene(d, w, s) for d in (args.depths or size.depths) for w in args.walls
            for s in (args.seeds or size.seeds)]
    seeds = sorted({sc.seed for sc in todo})
    start = time.perf_counter()
    grid = exact_gammas(min(gammas), max(gammas), size.exact_step)
    exact, exact_landings = exact_runs(grid, size)
    known = bifurcations(size)
    exact_s = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        runs = args.runs or Path(tmp)
        cost = run_engine(todo, gammas, runs, size)
        total = engine_cost(runs) if args.runs else cost
        classified = [classify_run(sc, g, runs, size) for sc in todo for g in gammas]
    table = pd.DataFrame([r for r, _ in classified])
    landings = pd.DataFrame([x for _, ls in classified for x in ls])
    figure(table, landings, exact, exact_landings, args.name, out)
    on_grid = exact[np.isclose(exact["Gamma"].to_numpy()[:, None], np.array(gammas)).any(1)]
    lines = ["# The narrow tube's pile motion by depth",
             "", f"W = 1, N = {DISKS_PER_LAYER} × depth, f = {F:g} Hz, walls "
             f"{' and '.join(args.walls)}, seeds {', '.join(map(str, seeds))}; accuracy "
             f"{ACCURACY} (dt = {timestep():g} s); {size.transient} transient + "
             f"{size.window} steady periods per Γ; relax {size.relax_time} s. Classes "
             "(analysis.flight.pile_motion): "
             "1 period 1, n1 noisy period 1, 2 period 2, 2T the 2T orbit, irr irregular; "
             "\"2 (3/3)\": all three seeds agree.", "",
             "## The exact ball: classes against its bifurcations", "",
             f"The same classifier on the exact ball's flights and Poincaré section over the "
             f"same window, Γ step {size.exact_step:g}; the bifurcations from the exact map "
             "(the period-2 orbit's end: where its short flight falls below the 0.2 T hop "
             "cut, and where it vanishes).", "",
             "| ball | class starts (Γ: class) | first period doubling | 2T orbit from "
             "(hop cut) | period-2 orbit ends |", "| --- | --- | --- | --- | --- |"]
    for model, ex in exact.groupby("model", sort=False):
        starts = ", ".join(f"{g:g}: {CODE[c]}"
                           for g, c in class_starts(ex.set_index("Gamma")["class"]))
        k = known[model]
        lines.append(f"| {model} | {starts} | {k['period 2']:.4f} | {k['2T orbit']:.3f} | "
                     f"{k['2T orbit (no hop cut)']:.3f} |")
    # NaN where the grid has no doubled Γ (a subset below the doubling: --gammas 2 2.5)
    exact_from = {e: min(on_grid[(on_grid["model"] == exact_model(e))
                                 & on_grid["class"].isin(DOUBLED)]["Gamma"], default=math.nan)
                  for e in (E_PW, 0.0)}
    lines += ["", "## Where the tube doubles", "",
              "Lowest Γ of the grid with period 2 or the 2T orbit (the exact balls: from "
              f"{exact_from[E_PW]:g} at e = e_pw and {exact_from[0.0]:g} at e = 0 on this "
              "grid):", "", first_doubled(table).to_markdown(index=False)]
    for wall in args.walls:
        ct = class_table(table, on_grid, wall)
        title = "Frictional side walls" if wall == "frictional" else "Periodic x"
        lines += ["", f"## {title}: class by Γ and depth", "",
                  ct.to_markdown(), "", "Lag-1 correlation of the landing phase (mean ± sd "
                  "over seeds; NaN where the phase does not vary):", "",
                  scalar_table(table, wall, "lag1").to_markdown(), "",
                  "Poincaré clusters (2 alternating, 1, 0 scatter), seeds 1/2/3:", "",
                  seed_table(table, wall, "clusters", "{:d}").to_markdown(), "",
                  "Main landings per period, seeds 1/2/3:", "",
                  seed_table(table, wall, "landings_per_period", "{:.2f}").to_markdown(), "",
                  "Hop share (airborne gaps of 0.02–0.2 T among all longer than 0.02 T; "
                  "mean ± sd over seeds):", "",
                  scalar_table(table, wall, "hop_share").to_markdown()]
    failed = table[table["failed"] != ""]
    if len(failed):
        lines += ["", "Runs the guards refused (not classified):", ""]
        lines += [f"- depth {r['depth']}, {r['walls']}, seed {r['seed']}, Γ = {r['Gamma']:g}: "
                  f"{r['failed']}" for _, r in failed.iterrows()]
    engine_s = float(table["wall_s"].sum())
    lines += ["", f"Cost: exact balls {exact_s:.0f} s; the engine made the "
              f"{int((table['class'] != 'failed').sum())} runs in {total['wall_s']:.0f} s "
              f"wall on 2 workers ({total['runs']:.0f} runs in this and earlier invocations "
              f"on the kept series), {total['cpu_s']:.0f} CPU-s (engine and workers; the "
              f"runs' own wall times sum to {engine_s:.0f} s on a shared machine)."]
    write_results(args.name, table, "\n".join(lines),
                  {"exact_s": exact_s, "engine_s": engine_s, "invocation": cost,
                   "engine_total": total,
                   "bifurcations": known, "exact": exact.to_dict("records"),
                   "accuracy": ACCURACY, "timestep": timestep(),
                   "transient_periods": size.transient, "window_periods": size.window,
                   "thresholds": {k: getattr(fl, k) for k in (
                       "ALTERNATING", "MIN_GAP", "RATE_SPLIT", "CLUSTER_RATIO",
                       "MIN_HEIGHT_GAP", "SCATTER_HEIGHT", "TIGHT_PHASE", "TIGHT_HEIGHT",
                       "IRREGULAR_PHASE", "MIN_PERIODS", "MIN_LANDINGS", "POINCARE_PHASE",
                       "MIN_FLIGHT")}}, out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
