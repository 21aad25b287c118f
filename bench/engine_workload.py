"""The engines compared on the profiles' real workload: whole vibrate points (issue 21,
item 5).

bench/engine.py times 1e5 steps from rest (half a period with every contact closed);
past the determinism horizon the cost per step follows the trajectory (contacts closed
in the landing, open in flight), so what a profile costs is only measured on whole
points. Here the main scene (W = 16 cm, N = 800, f = 10 Hz) is vibrated for whole runs
from the relaxed pile (by default 30 periods at the profiles' dt = 2e-6 s: the take-off
from rest, the transient and the steady state, as a profile's point runs them) at
several Γ and seeds, on three decks of the same physics:

- ``lammps lab``: LAMMPS, the plate wiggles (every profile's deck);
- ``lammps plate``: LAMMPS in the plate frame (the plate rests, gravity oscillates);
- ``liggghts plate``: LIGGGHTS in the plate frame (the only frame its walls allow).

Each (engine, seed) relaxes its own pile (the two LAMMPS frames share none: the relax
stage is the same, but each variant's config is its own); the three variants of one
(Γ, seed) are submitted next to each other to a pool of 2 workers, their order rotated,
so every variant meets the same load. Per run: the engine's loop time, the engine
process's CPU time (user + system, from the worker's children), the steps per second,
and the machine's stolen share over the run (/proc/stat; a virtual machine's host can
take CPU away from it). The summary: per variant and Γ the mean and spread over seeds,
the paired ratio to ``lammps lab`` on the same (Γ, seed), and each variant's total.

    .venv/bin/python bench/engine_workload.py        # about 12 minutes on 2 cores
    .venv/bin/python bench/engine_workload.py --timesteps  # dt against dt/2, same points
    .venv/bin/python bench/engine_workload.py --wall-styles  # the plugin's walls, LAMMPS's
    .venv/bin/python bench/engine_workload.py --timestep 5e-7 --periods 2 --gammas 3 \
        --name engine_workload_5e-7   # the engines from rest at the paper's timestep
    .venv/bin/python bench/engine_workload.py --smoke --out DIR   # tiny, seconds
"""

from __future__ import annotations

import hashlib
import re
import resource
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import (  # noqa: E402
    bench_parser,
    output_dir,
    relaxed_pile,
    scene_config,
    vibrate_point,
    write_results,
)
from granwave.formats import SERIES  # noqa: E402

#: (label, engine, frame, timestep factor): the engine comparison.
VARIANTS: tuple[tuple[str, str, str, float], ...] = (
    ("lammps lab", "lammps", "lab", 1.0),
    ("lammps plate", "lammps", "plate", 1.0),
    ("liggghts plate", "liggghts", "plate", 1.0),
)
#: ``--timesteps``: what half the timestep costs on the same points (the same physical
#: run and relaxation lengths, twice the steps).
DT_VARIANTS: tuple[tuple[str, str, str, float], ...] = (
    ("lammps lab", "lammps", "lab", 1.0),
    ("lammps lab, dt/2", "lammps", "lab", 0.5),
)
#: ``--wall-styles``: the plugin's wall (engine.wall_style: plugin, the default) against
#: LAMMPS's own wall/gran granular on the same points (the same numbers to the last bit).
WALL_VARIANTS: tuple[tuple[str, str, str, float], ...] = (
    ("lammps lab", "lammps", "lab", 1.0),
    ("lammps lab, LAMMPS wall", "lammps", "lab", 1.0),
)
#: The engine.wall_style of the variants that do not run the default.
WALL_STYLE = {"lammps lab, LAMMPS wall": "lammps"}
REFERENCE = "lammps lab"


@dataclass(frozen=True)
class Sizes:
    """The main scene (W cm, N disks), its Γ, seeds, run length (periods), timestep (s)
    and relaxation (steps)."""

    scene: tuple[float, int] = (16.0, 800)
    gammas: tuple[float, ...] = (2.0, 3.0, 5.0)
    seeds: tuple[int, ...] = (1, 2)
    periods: float = 30.0
    timestep: float = 2e-6
    relax_steps: int = 250_000


#: Seconds: 30 disks, one Γ, two seeds, 3 periods.
SMOKE = Sizes(scene=(2.0, 30), gammas=(3.0,), seeds=(1, 2), periods=3.0, relax_steps=100_000)


def config(engine: str, frame: str, size: Sizes, factor: float = 1.0,
           wall_style: str | None = None) -> dict[str, Any]:
    """The validated config of one variant (timestep ``factor`` × the sizes'; LAMMPS's
    ``wall_style`` where given)."""
    width, n = size.scene
    walls = {"wall_style": wall_style} if wall_style else {}
    return scene_config({"W": width, "N": n, "Gamma": list(size.gammas), "f": [10.0]},
                        engine={"name": engine, "frame": frame, **walls},
                        timestep=size.timestep * factor,
                        relax={"steps": round(size.relax_steps / factor)},
                        vibrate={"periods": size.periods})


def _config(label: str, size: Sizes) -> dict[str, Any]:
    """The config of the variant ``label``."""
    engine, frame, factor = next((e, fr, k) for lab, e, fr, k in
                                 (*VARIANTS, *DT_VARIANTS, *WALL_VARIANTS) if lab == label)
    return config(engine, frame, size, factor, WALL_STYLE.get(label))


def relax(label: str, seed: int, root: Path, size: Sizes) -> Path:
    """Pack and relax the pile of one variant and seed; the restart."""
    return relaxed_pile(_config(label, size), root / _folder(label) / f"seed{seed}", seed)


def _folder(label: str) -> str:
    return re.sub(r"\W+", "_", label)


def _cpu_children() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def vibrate(label: str, gamma: float, seed: int, restart: Path, root: Path,
            size: Sizes) -> dict[str, Any]:
    """One whole vibrate point of one variant; its timings."""
    cfg = _config(label, size)
    work = root / _folder(label) / f"seed{seed}" / f"G{gamma:g}"
    cpu0, t0 = _cpu_children(), time.perf_counter()
    summary = vibrate_point(cfg, restart, gamma, 10.0, work, seed)
    wall = time.perf_counter() - t0
    stolen = summary["steal_share"]  # the engine run's, as every run records it
    loop = summary["steps"] / summary["steps_per_s"]
    series = hashlib.sha256((work / SERIES).read_bytes()).hexdigest()
    return {"variant": label, "Gamma": gamma, "seed": seed, "steps": summary["steps"],
            "series_sha256": series,
            "loop_s": loop, "wall_s": wall, "cpu_s": _cpu_children() - cpu0,
            "steps_per_s": summary["steps_per_s"],
            "steal_share": stolen if stolen is not None else 0.0}


def paired(runs: pd.DataFrame) -> pd.DataFrame:
    """Each run's loop and CPU time over the reference variant's on the same (Γ, seed)."""
    ref = runs.loc[runs["variant"] == REFERENCE, ["Gamma", "seed", "loop_s", "cpu_s"]]
    out = runs.merge(ref, on=["Gamma", "seed"], how="left", suffixes=("", "_ref"))
    out["loop_ratio"] = out["loop_s"] / out["loop_s_ref"]
    out["cpu_ratio"] = out["cpu_s"] / out["cpu_s_ref"]
    return out.drop(columns=["loop_s_ref", "cpu_s_ref"])


def _row(label: str, gamma: float | str, g: pd.DataFrame, ref: pd.DataFrame) -> dict[str, Any]:
    """One summary row: the runs ``g`` of a variant beside the reference's ``ref`` on the
    same (Γ, seed)."""
    return {"variant": label, "Gamma": gamma, "runs": len(g),
            "loop_s_total": g["loop_s"].sum(), "loop_s_mean": g["loop_s"].mean(),
            "loop_s_std": g["loop_s"].std(ddof=1) if len(g) > 1 else np.nan,
            "cpu_s_total": g["cpu_s"].sum(),
            "steps_per_s": g["steps"].sum() / g["loop_s"].sum(),
            "loop_ratio": g["loop_s"].sum() / ref["loop_s"].sum(),
            "cpu_ratio": g["cpu_s"].sum() / ref["cpu_s"].sum(),
            "loop_ratio_min": g["loop_ratio"].min(), "loop_ratio_max": g["loop_ratio"].max(),
            "cpu_ratio_min": g["cpu_ratio"].min(), "cpu_ratio_max": g["cpu_ratio"].max()}


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    """Per variant and Γ, and per variant over all ('all'), of the :func:`paired` runs: the
    loop time (total, mean and spread over seeds), the steps per second and the ratios to
    the reference on the same (Γ, seed): of the totals, and the per-run range."""
    ref = runs[runs["variant"] == REFERENCE]
    rows = []
    for label in runs["variant"].unique():
        mine = runs[runs["variant"] == label]
        for gamma, g in mine.groupby("Gamma"):
            rows.append(_row(label, gamma, g, ref[ref["Gamma"] == gamma]))
        rows.append(_row(label, "all", mine, ref))
    return pd.DataFrame(rows)


def _same_series(runs: pd.DataFrame) -> str:
    """The wall styles' sentence: how many (Γ, seed) gave byte-identical series."""
    same = runs.groupby(["Gamma", "seed"])["series_sha256"].nunique() == 1
    return (f"LAMMPS lab with the plugin's walls (engine.wall_style: plugin, `lammps lab`) "
            f"and with LAMMPS's own wall/gran granular, each from its own relaxed pile: "
            f"the series of {same.sum()} of {len(same)} (Γ, seed) byte-identical, relaxation "
            f"and vibration; ")


def report(runs: pd.DataFrame, table: pd.DataFrame, size: Sizes) -> str:
    """The markdown summary."""
    width, n = size.scene
    every = table[table["Gamma"] == "all"].set_index("variant")
    walls = bool(set(WALL_STYLE) & set(runs["variant"]))  # the --wall-styles comparison
    lines = [
        ("# The plugin's walls against LAMMPS's own on whole vibrate points "
         "(bench/engine_workload.py --wall-styles)" if walls
         else "# The engines on whole vibrate points (bench/engine_workload.py)"), "",
        f"Main scene W = {width:g} cm, N = {n}, f = 10 Hz; dt = {size.timestep:g} s, "
        f"{size.periods:g} periods per point from the relaxed pile (its own per engine "
        f"and seed, {size.relax_steps} relaxation steps); Γ = "
        f"{', '.join(f'{g:g}' for g in size.gammas)}; seeds "
        f"{', '.join(map(str, size.seeds))}. "
        + ("LAMMPS lab at the timestep and at half of it (twice the steps, the same "
           "physical run and relaxation), " if "lammps lab, dt/2" in set(runs["variant"])
           else _same_series(runs) if walls
           else "Three decks of the same physics, ")
        + "2 workers, the variants of one (Γ, seed) side by side in rotated order. Loop: "
        "the engine's loop time; ratio: the total loop time over `lammps lab`'s on the "
        "same (Γ, seed) (< 1: faster), with the per-run range; CPU: the engine process's "
        "user + system time.", "",
        f"Stolen share of the machine's CPU over the runs (the host's other guests): "
        f"median {runs['steal_share'].median():.1%} "
        f"({runs['steal_share'].min():.1%}–{runs['steal_share'].max():.1%}).", "",
        "| variant | Γ | runs | loop total (s) | loop per run (s) | seed spread (s) | "
        "steps/s | loop ratio (range) | CPU ratio (range) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in table.itertuples():
        gamma = r.Gamma if isinstance(r.Gamma, str) else f"{r.Gamma:g}"
        lines.append(
            f"| {r.variant} | {gamma} | {r.runs} | {r.loop_s_total:.1f} | "
            f"{r.loop_s_mean:.1f} | {r.loop_s_std:.1f} | {r.steps_per_s:.3g} | "
            f"{r.loop_ratio:.3f} ({r.loop_ratio_min:.3f}–{r.loop_ratio_max:.3f}) | "
            f"{r.cpu_ratio:.3f} ({r.cpu_ratio_min:.3f}–{r.cpu_ratio_max:.3f}) |")
    fastest = every["loop_s_total"].idxmin()
    lines += ["", f"Fastest over the whole workload: **{fastest}** "
              f"({every.loc[fastest, 'loop_ratio']:.3f} of `lammps lab`'s loop time)."]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Relax, run every variant's points, write ``engine_workload.*``."""
    parser = bench_parser(__doc__)
    parser.add_argument("--timesteps", action="store_true",
                        help="instead of the engines: LAMMPS lab at the timestep and at half "
                        "of it (engine_workload_dt.*)")
    parser.add_argument("--wall-styles", action="store_true",
                        help="instead of the engines: LAMMPS lab with the plugin's walls and "
                        "with LAMMPS's own (wall_style.*)")
    parser.add_argument("--timestep", type=float, help="another timestep (s)")
    parser.add_argument("--periods", type=float, help="another run length (periods)")
    parser.add_argument("--gammas", type=float, nargs="+", help="other Γ")
    parser.add_argument("--name", help="another stem for the results (default "
                        "engine_workload, or engine_workload_dt with --timesteps)")
    args = parser.parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    changes = {"timestep": args.timestep, "periods": args.periods,
               "gammas": tuple(args.gammas) if args.gammas else None,
               # the same relaxation time (s) at another timestep
               "relax_steps": round(size.relax_steps * size.timestep / args.timestep)
               if args.timestep else None}
    size = replace(size, **{k: v for k, v in changes.items() if v is not None})
    variants, name = ((DT_VARIANTS, "engine_workload_dt") if args.timesteps else
                      (WALL_VARIANTS, "wall_style") if args.wall_styles else
                      (VARIANTS, "engine_workload"))
    labels, name = [v[0] for v in variants], args.name or name
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        with ProcessPoolExecutor(2) as pool:
            piles = {(lab, s): pool.submit(relax, lab, s, root, size)
                     for lab in labels for s in size.seeds}
            piles = {k: f.result() for k, f in piles.items()}
            jobs, k = [], 0
            for gamma in size.gammas:
                for seed in size.seeds:
                    for lab in labels[k % len(labels):] + labels[:k % len(labels)]:
                        jobs.append(pool.submit(vibrate, lab, gamma, seed, piles[lab, seed],
                                                root, size))
                    k += 1
            runs = paired(pd.DataFrame([j.result() for j in jobs]))
    table = summarise(runs)
    write_results(name, table, report(runs, table, size),
                  extra={"runs": runs.to_dict("records"), "sizes": size.__dict__}, out=out)
    runs.to_csv(out / f"{name}_runs.csv", index=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
