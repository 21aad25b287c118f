"""What each contact-law ingredient does to the paper's observables (issue 19, item 3).

Five variants of the model, each on its own relaxed piles (the relaxation depends on the
contact law): (a) today's default, LAMMPS's rescaled shear history; (b) the source's total
history (``contact.shear_history: total``, the plugin of plugins/totalshear); (c) no
rotation, translation-only disks (``contact.rotation: false``); (d) μ = 0; (e) the
common DEM choice k_s = 2/7 k_n. Per variant and seed (1, 2, 3; the tube seed 1 only, to
fit the budget: see Cost below):

- the main scene (W = 16, N = 800) at f = 10 Hz and Γ = 1.75, 2, 2.25, 2.5, 3, 4: the
  wave state and the f/2 pattern's amplitude (analysis.waves through the per-run
  analysis), the f/2 onset (analysis.sweep.onsets: the grid's bracket and the fit, per
  seed and over the three seeds), the U_a half-life τ and the well-conditioned decay time
  τ_decay at Γ = 2, 3, 4, peak U there, and r(V_x), r(∂x m), r(∂x h), r(∂x V_y) at Γ = 2, 3;
- the narrow tube between frictional side walls (config.yaml's tube: W = 1, five disks a
  layer) at depths 5, 10 and 20 and Γ = 3, 3.4, 3.8, 4.2, 4.6: the pile-motion class
  (analysis.flight.pile_motion through the per-run analysis: the landing phase's lag-1
  correlation and the Poincaré section) and the share of the Γ grid in period 1;
- the engine's cost per point.

Every point runs through the project's stages (decks/stages.py: pack, relax, vibrate, with
granwave/plan.py's parameters) and its analysis (analysis.pipeline.analyse_run), two
processes at a time; the observables are read from each run's observables.json. Runs live
in bench/out/model_variants/<variant>/<system>/seed<seed>/ (``--runs`` elsewhere) and are
reused: a pile with its relax.json, a point with its observables.json (or failed.json,
where the engine's guards refused it) is not run again, so an interrupted study goes on
where it stopped; each point's dump is deleted once analysed (``--keep-dumps`` keeps it,
about 45 MB a main point).

Sizes: the accuracy front's dt = 2e-6 s (``accuracy: 0.02``, as config/phase.yaml and
config/multistability.yaml; within 2 % of the paper's timestep on restitution, the single
disk's flights and the bouncing ball's doubling, while peak U and τ of the chaotic main
scene move beyond their noise floor: bench/results/timestep.md; 3.3× faster), relaxation
250000 steps (0.5 s, the paper's). A main point runs PERIODS = 44 periods, the first
TRANSIENT = 14 the transient (fixed, as bench/tube.py; bench/results/convergence.md
measured 5–19 T; the analysis's "auto" searches the first half and would need 56 periods
to leave the wave classifier its 28 steady ones), so 30 steady periods; a tube point 34
(20 steady: the pile-motion classifier needs 10).

Cost, measured with ``--measure`` (variant (a)'s main pile and tube piles relaxed for
120000 steps and vibrated for 2 periods at Γ = 1.75 and 4, resp. 3.8, each analysed over 1
and 2 periods; CPU seconds, since both cores were busy with two other engine runs): a main
period 2.35 s, a main pile 14.8 s, the three tube depths together 0.82 s a period and
4.2 s a pile, the analysis 0.07 s a main period (0.11 s the tubes) and 0.2 s a point.
The whole study (30 piles, 90 main points, 75 tube points) then projects to 177 CPU-min,
89 min of wall time on 2 free cores: 82 min of it the main scene. That leaves the tube
one seed (seed 1: its classes have no seed spread, so its verdicts compare the classes
themselves, and the period-1 share gets none): its three seeds would make it 102 min
(``--tube-seeds 1 2 3``). Every run prints the projection of what it still has to do.
On the idle machine (2026-12-21) variant (a)'s main points took 143–159 s of engine time
each (3.3–3.6 s a period, 1.4–1.5e4 steps/s), 1.45× the projection: the main scene is
then about 120 min on 2 cores and the study about 130; ``--seeds 1 2`` brings it to about
85 (re-measure with ``--measure`` on an idle machine). The committed results are that
run, ``--seeds 1 2 --tube-seeds 1``: 30 piles, 60 main and 75 tube points, 9081 s of
engine and 912 s of analysis, about 85 min on 2 cores (its last 123 points in 4043 s).

    .venv/bin/python bench/model_variants.py --seeds 1 2 --tube-seeds 1   # as committed, ~85 min
    .venv/bin/python bench/model_variants.py                  # 3 seeds each, ~130 min
    .venv/bin/python bench/model_variants.py --measure        # re-measure the cost (~30 s)
    .venv/bin/python bench/model_variants.py --smoke --out DIR   # ~40 s

Writes results/model_variants.{csv,json,md,png}: the table variant × observable (mean ±
standard deviation over the seeds), with a verdict per variant: "moves" where its mean
lies beyond the seed spread of (a), i.e. differs from (a)'s mean by more than twice (a)'s
seed standard deviation (a categorical observable: where the variant's most common class
is none of (a)'s seeds' classes; the pooled onset: where the two fits differ by more than
twice their combined error).
"""

from __future__ import annotations

import math
import resource
import shutil
import sys
import time
import traceback
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis import flight as fl  # noqa: E402
from analysis import sweep  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from bench.common import (  # noqa: E402
    bench_parser,
    made_with,
    output_dir,
    runs_dir,
    write_results,
)
from decks import stages  # noqa: E402
from decks.engine import EngineError  # noqa: E402
from granwave.config import load_config  # noqa: E402
from granwave.formats import (  # noqa: E402
    DUMP,
    OBSERVABLES,
    PACK_DATA,
    PACK_META,
    PARAMS,
    RELAX_DIR,
    RELAX_RESTART,
    RELAX_SUMMARY,
    SUMMARY,
    read_json,
    write_json,
)
from granwave.plan import Point, relax_params, vibrate_params  # noqa: E402
from granwave.runs import pile_dir, point_key, run_dir  # noqa: E402
from granwave.scene import timestep_for_accuracy  # noqa: E402

NAME = "model_variants"
F = 10.0
K_N = 1.0e7


@dataclass(frozen=True)
class Variant:
    """One model: its code (a–e), its label and its ``contact`` keys over the defaults."""

    code: str
    label: str
    contact: tuple[tuple[str, Any], ...] = ()


VARIANTS = (
    Variant("a", "rescaled history (default)"),
    Variant("b", "total history", (("shear_history", "total"),)),
    Variant("c", "no rotation", (("rotation", False),)),
    Variant("d", "μ = 0", (("mu", 0.0),)),
    Variant("e", "k_s = 2/7 k_n", (("k_s", 2.0 / 7.0 * K_N),)),
)
REFERENCE = "a"
#: The accuracy front's tolerance: dt = 2e-6 s.
ACCURACY = 0.02
#: Periods a main point runs, the fixed transient before its steady part (both scenes),
#: and the periods of a tube point (the pile-motion classifier needs 10 steady ones:
#: analysis.flight.MIN_PERIODS).
PERIODS = 44
TRANSIENT = 14
TUBE_PERIODS = 34
#: The wave classifier's fewest steady periods (analysis.waves.MIN_PERIODS).
WAVE_PERIODS = 28
RELAX_STEPS = 250_000
MAIN = (16.0, 800)
MAIN_GAMMAS = (1.75, 2.0, 2.25, 2.5, 3.0, 4.0)
TAU_GAMMAS = (2.0, 3.0, 4.0)
R_GAMMAS = (2.0, 3.0)
#: The fields whose r the table reports (observables.json's r_<field>).
R_FIELDS = ("Vx", "dm", "dh", "dVy")
R_LABELS = {"Vx": "V_x", "dm": "∂x m", "dh": "∂x h", "dVy": "∂x V_y"}
TUBE_WIDTH = 1.0
DISKS_PER_LAYER = 5
TUBE_DEPTHS = (5, 10, 20)
TUBE_GAMMAS = (3.0, 3.4, 3.8, 4.2, 4.6)
SEEDS = (1, 2, 3)
#: The tube's seeds: one, to fit the study into 90 min on 2 cores (all three would add
#: about 13 min); ``--tube-seeds 1 2 3`` runs them.
TUBE_SEEDS = (1,)
#: The tube's motion classes that count as period 1.
PERIOD_ONE = ("period 1", "noisy period 1")
CODE = {"period 1": "1", "noisy period 1": "n1", "period 2": "2", "2T orbit": "2T",
        "irregular": "irr", "undetermined": "?", "failed": "fail"}
#: The verdict's threshold: (a)'s seed standard deviations.
SPREAD_SIGMAS = 2.0

#: CPU seconds measured by ``--measure`` on the development machine (2 cores, both busy
#: with other engine runs; 2026-12-21): per vibrated period at dt = 2e-6 s and per relaxed
#: pile of RELAX_STEPS, for the main scene and for the three tube depths together, and the
#: analysis per point and per period. See the module docstring.
MEASURED = {"main_relax_s": 14.8, "main_period_s": 2.35, "main_analysis_fixed_s": 0.18,
            "main_analysis_period_s": 0.072, "tube_relax_s": 4.2, "tube_period_s": 0.82,
            "tube_analysis_fixed_s": 0.11, "tube_analysis_period_s": 0.107}


@dataclass(frozen=True)
class Sizes:
    """One invocation's grid and lengths."""

    variants: tuple[str, ...] = tuple(v.code for v in VARIANTS)
    seeds: tuple[int, ...] = SEEDS
    tube_seeds: tuple[int, ...] = TUBE_SEEDS
    main: tuple[float, int] = MAIN
    main_gammas: tuple[float, ...] = MAIN_GAMMAS
    tau_gammas: tuple[float, ...] = TAU_GAMMAS
    r_gammas: tuple[float, ...] = R_GAMMAS
    tube_depths: tuple[int, ...] = TUBE_DEPTHS
    tube_gammas: tuple[float, ...] = TUBE_GAMMAS
    periods: float = PERIODS
    tube_periods: float = TUBE_PERIODS
    transient: float = TRANSIENT
    relax_steps: int = RELAX_STEPS
    analysis: tuple[tuple[str, Any], ...] = ()

    def systems(self) -> list[str]:
        return ["main", *(f"tube{d}" for d in self.tube_depths)]

    def periods_of(self, system: str) -> float:
        return self.periods if system == "main" else self.tube_periods


#: Seconds: every variant (each switch's deck), two seeds (a spread), 30 disks at Γ = 2
#: and 3, a 10-disk tube at Γ = 3.8 (one seed), 2 periods after 1 of transient (too short
#: for the wave and motion classifiers: their states are undetermined), relaxation 0.16 s.
SMOKE = Sizes(seeds=(1, 2), tube_seeds=(1,), main=(2.0, 30), main_gammas=(2.0, 3.0),
              tau_gammas=(2.0, 3.0), r_gammas=(2.0, 3.0), tube_depths=(2,),
              tube_gammas=(3.8,), periods=3, tube_periods=3, transient=1,
              relax_steps=80_000,
              analysis=(("min_steady_periods", 1), ("n_collisions", 2)))


def variant(code: str) -> Variant:
    return next(v for v in VARIANTS if v.code == code)


def system_spec(system: str, size: Sizes) -> dict[str, Any]:
    """The config's ``systems`` entry of ``system`` (main or tube<depth>)."""
    if system == "main":
        width, n = size.main
        return {"W": width, "N": n, "Gamma": list(size.main_gammas), "f": [F]}
    depth = int(system.removeprefix("tube"))
    return {"W": TUBE_WIDTH, "N": DISKS_PER_LAYER * depth, "Gamma": list(size.tube_gammas),
            "f": [F], "walls": "frictional"}


def config(code: str, system: str, size: Sizes) -> dict[str, Any]:
    """The validated config of one variant's ``system``: the paper's physics with the
    variant's contact keys, the study's timestep, lengths and analysis options."""
    spec = system_spec(system, size)
    gammas = spec["Gamma"]
    seeds = size.seeds if system == "main" else size.tube_seeds
    least = WAVE_PERIODS if system == "main" else fl.MIN_PERIODS
    analysis = {"transient": size.transient, "min_steady_periods": least,
                **dict(size.analysis)}
    return load_config({
        "accuracy": ACCURACY, "seeds": list(seeds), "systems": {system: spec},
        "contact": dict(variant(code).contact), "relax": {"steps": size.relax_steps},
        "vibrate": {"periods": size.periods_of(system)}, "analysis": analysis,
        "figures": {"system": system, "U_t_gammas": gammas[:1], "U_a_gammas": gammas[:1],
                    "c_t_gammas": gammas[:1], "spacetime_gamma": gammas[0]},
    })


@dataclass(frozen=True)
class Pile:
    """One relaxed pile: variant, system, seed."""

    code: str
    system: str
    seed: int

    def folder(self, runs: Path) -> Path:
        return pile_dir(runs / self.code, self.system, self.seed)


@dataclass(frozen=True)
class Job:
    """One vibrated point of a pile."""

    pile: Pile
    gamma: float

    def folder(self, runs: Path) -> Path:
        p = self.pile
        return run_dir(runs / p.code, p.system, p.seed, point_key(self.gamma, F))


def plan(size: Sizes) -> tuple[list[Pile], list[Job]]:
    """Every pile and point of the study, the costliest first."""
    piles, jobs = [], []
    for code in size.variants:
        for system in size.systems():
            seeds = size.seeds if system == "main" else size.tube_seeds
            gammas = size.main_gammas if system == "main" else size.tube_gammas
            for seed in seeds:
                pile = Pile(code, system, seed)
                piles.append(pile)
                jobs += [Job(pile, g) for g in gammas]

    def n(system: str) -> int:
        return system_spec(system, size)["N"]

    return (sorted(piles, key=lambda p: -n(p.system)),
            sorted(jobs, key=lambda j: -n(j.pile.system)))


FAILED = "failed.json"


def pile_params(pile: Pile, size: Sizes) -> dict[str, Any]:
    return relax_params(config(pile.code, pile.system, size), pile.system, pile.seed)


def point_params(job: Job, size: Sizes) -> dict[str, Any]:
    p = job.pile
    return vibrate_params(config(p.code, p.system, size), Point(p.system, p.seed, job.gamma, F))


def pile_done(pile: Pile, size: Sizes, runs: Path) -> bool:
    """Relaxed (or failed) with this study's parameters."""
    d, params = pile.folder(runs), pile_params(pile, size)
    return made_with(d / RELAX_DIR / RELAX_SUMMARY, params) or made_with(d / FAILED, params)


def done(job: Job, size: Sizes, runs: Path) -> bool:
    """Analysed (or failed) with this study's parameters."""
    d, params = job.folder(runs), point_params(job, size)
    return (((d / OBSERVABLES).exists() and made_with(d / PARAMS, params))
            or made_with(d / FAILED, params))


def relax(pile: Pile, size: Sizes, runs: Path) -> float:
    """Pack and relax one pile (kept if relaxed with these parameters before); its wall
    seconds. A pile that fails (an unsettled relaxation) keeps the reason in failed.json."""
    if pile_done(pile, size, runs):
        return 0.0
    start = time.perf_counter()
    d = pile.folder(runs)
    d.mkdir(parents=True, exist_ok=True)
    (d / FAILED).unlink(missing_ok=True)
    params = pile_params(pile, size)
    try:
        stages.pack(params, d / PACK_DATA, d / PACK_META)
        stages.relax(params, d / PACK_DATA, d / RELAX_DIR)
    except EngineError as err:
        write_json(d / FAILED, {"stage": "relax", "reason": str(err), "params": params})
    return time.perf_counter() - start


def vibrate(job: Job, size: Sizes, runs: Path, keep_dumps: bool = False) -> float:
    """Vibrate and analyse one point (kept if analysed or failed with these parameters
    before); its wall seconds. A point the engine's guards refuse, or whose pile failed,
    keeps the reason in failed.json."""
    if done(job, size, runs):
        return 0.0
    start = time.perf_counter()
    d, pile = job.folder(runs), job.pile.folder(runs)
    cfg = config(job.pile.code, job.pile.system, size)
    params = point_params(job, size)
    d.mkdir(parents=True, exist_ok=True)
    for name in (OBSERVABLES, FAILED):
        (d / name).unlink(missing_ok=True)
    if (pile / FAILED).exists():
        write_json(d / FAILED, {"stage": "relax", "reason": read_json(pile / FAILED)["reason"],
                                "params": params})
        return 0.0
    try:
        if not ((d / SUMMARY).exists() and made_with(d / PARAMS, params)):
            stages.vibrate(params, pile / RELAX_DIR / RELAX_RESTART, d)
        t0 = time.perf_counter()
        analyse_run(d, cfg["analysis"])
        write_json(d / "analysis_time.json", {"analysis_s": time.perf_counter() - t0})
    except EngineError as err:
        write_json(d / FAILED, {"stage": "vibrate", "reason": str(err), "params": params})
    if not keep_dumps and (d / OBSERVABLES).exists():
        for name in (DUMP, "final.restart"):
            (d / name).unlink(missing_ok=True)
    return time.perf_counter() - start


def _guarded(fn, *args) -> str:
    """Run ``fn(*args)`` in a worker; an unexpected error comes back as its traceback
    (the other points go on)."""
    try:
        fn(*args)
        return ""
    except Exception:  # noqa: BLE001 - reported per point, the study goes on
        return traceback.format_exc()


def projection(piles: list[Pile], jobs: list[Job], size: Sizes,
               cost: dict[str, float] = MEASURED) -> dict[str, float]:
    """The projected CPU and wall seconds (2 cores) of ``piles`` and ``jobs`` from the
    measured per-period and per-pile costs (the main scene's for N = 800, the tube's for
    its three depths together; other sizes scaled by N)."""
    tube_n = sum(DISKS_PER_LAYER * d for d in TUBE_DEPTHS)

    def share(system: str) -> float:  # of the measured scene's cost, by N
        return system_spec(system, size)["N"] / (MAIN[1] if system == "main" else tube_n)

    scale = size.relax_steps / RELAX_STEPS
    cpu = 0.0
    for p in piles:
        kind = "main" if p.system == "main" else "tube"
        cpu += cost[f"{kind}_relax_s"] * share(p.system) * scale
    for j in jobs:
        kind = "main" if j.pile.system == "main" else "tube"
        cpu += ((cost[f"{kind}_period_s"] + cost[f"{kind}_analysis_period_s"])
                * size.periods_of(j.pile.system)
                + cost[f"{kind}_analysis_fixed_s"]) * share(j.pile.system)
    return {"cpu_s": cpu, "wall_s": cpu / 2.0, "piles": len(piles), "points": len(jobs)}


def run_all(size: Sizes, runs: Path, keep_dumps: bool) -> dict[str, Any]:
    """Relax every missing pile, then vibrate and analyse every missing point, two at a
    time; wall and CPU seconds of this invocation, and the errors per point."""
    piles, jobs = plan(size)
    piles = [p for p in piles if not pile_done(p, size, runs)]
    jobs = [j for j in jobs if not done(j, size, runs)]
    todo = projection(piles, jobs, size)
    print(f"{len(piles)} piles and {len(jobs)} points to run: projected "
          f"{todo['wall_s'] / 60:.1f} min on 2 free cores ({todo['cpu_s'] / 60:.1f} CPU-min; "
          "the study's measured sizes, others scaled by N; "
          f"measured costs {MEASURED})", flush=True)
    start = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    errors: dict[str, str] = {}
    with ProcessPoolExecutor(2) as pool:
        futures = {str(p.folder(runs)): pool.submit(_guarded, relax, p, size, runs)
                   for p in piles}
        for name, fut in futures.items():
            if err := fut.result():
                errors[name] = err
        futures = {str(j.folder(runs)): pool.submit(_guarded, vibrate, j, size, runs,
                                                    keep_dumps) for j in jobs}
        for k, (name, fut) in enumerate(futures.items(), 1):
            if err := fut.result():
                errors[name] = err
            if k % 10 == 0 or k == len(futures):
                print(f"  {k}/{len(futures)} points, {time.perf_counter() - start:.0f} s",
                      flush=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    for name, err in errors.items():
        print(f"error in {name}:\n{err}", file=sys.stderr)
    return {"piles": len(piles), "points": len(jobs), "wall_s": time.perf_counter() - start,
            "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
            "projected_wall_s": todo["wall_s"], "errors": errors}


# ---------------------------------------------------------------- the runs' table


def runs_table(size: Sizes, runs: Path) -> pd.DataFrame:
    """One row per point: the variant, system, depth, seed, Γ, its observables.json, its
    engine and analysis seconds; a failed point its stage and reason."""
    _, jobs = plan(size)
    rows = []
    for j in jobs:
        d = j.folder(runs)
        p = j.pile
        row: dict[str, Any] = {"variant": p.code, "label": variant(p.code).label,
                               "system": p.system, "seed": p.seed, "Gamma": j.gamma, "f": F,
                               "depth": (np.nan if p.system == "main"
                                         else int(p.system.removeprefix("tube"))),
                               "failed": ""}
        if not done(j, size, runs):
            row["failed"] = "not run"
        elif (d / FAILED).exists():
            fail = read_json(d / FAILED)
            row["failed"] = f"{fail['stage']}: {fail['reason'].splitlines()[0]}"
        else:
            row.update(read_json(d / OBSERVABLES))
            summary = read_json(d / SUMMARY)
            row["engine_s"] = summary["engine_wall_s"]
            row["point_s"] = summary["wall_s"]
            if (d / "analysis_time.json").exists():
                row["analysis_s"] = read_json(d / "analysis_time.json")["analysis_s"]
        rows.append(row)
    table = pd.DataFrame(rows)
    for col in ("wave_state", "motion_class"):
        if col in table:
            table[col] = table[col].where(table["failed"] == "", "failed")
    return table


@dataclass(frozen=True)
class Observable:
    """One row of the study's table: a name, how to get each seed's value from the runs
    table, and whether it is a class (a string) or a number."""

    name: str
    system: str
    column: str
    gamma: float | None = None
    categorical: bool = False


def observables(size: Sizes) -> list[Observable]:
    """The table's rows, in order."""
    out = []
    for g in size.main_gammas:
        out.append(Observable(f"wave state, Γ = {g:g}", "main", "wave_state", g, True))
    for g in size.main_gammas:
        out.append(Observable(f"f/2 amplitude (cm), Γ = {g:g}", "main",
                              "wave_amplitude_half", g))
    out += [Observable("f/2 onset: grid bracket midpoint", "main", "onset_state_gamma"),
            Observable("f/2 onset: fitted Γ_c", "main", "onset_fit_gamma_c")]
    for g in size.tau_gammas:
        out.append(Observable(f"τ/T (U_a half-life), Γ = {g:g}", "main", "tau_over_T", g))
    for g in size.tau_gammas:
        out.append(Observable(f"τ_decay/T, Γ = {g:g}", "main", "tau_decay_over_T", g))
    for g in size.tau_gammas:
        out.append(Observable(f"peak U, Γ = {g:g}", "main", "peak_U", g))
    for g in size.r_gammas:
        for f in R_FIELDS:
            out.append(Observable(f"r({R_LABELS[f]}), Γ = {g:g}", "main", f"r_{f}", g))
    for d in size.tube_depths:
        for g in size.tube_gammas:
            out.append(Observable(f"tube depth {d}: class, Γ = {g:g}", f"tube{d}",
                                  "motion_class", g, True))
    for d in size.tube_depths:
        out.append(Observable(f"tube depth {d}: period-1 share of Γ {min(size.tube_gammas):g}"
                              f"–{max(size.tube_gammas):g}", f"tube{d}", "period_one_share"))
    out += [Observable("engine s per main point", "main", "engine_s"),
            Observable("engine s per tube point (all depths)", "tube", "engine_s")]
    return out


def seed_onsets(main: pd.DataFrame) -> pd.DataFrame:
    """Per variant and seed: the f/2 onset of analysis.sweep.onsets on that seed's Γ
    sweep (the grid's bracket midpoint and the fit)."""
    rows = []
    for (code, seed), g in main.groupby(["variant", "seed"]):
        onset = f2_onset(g)
        rows.append({"variant": code, "seed": seed,
                     "onset_state_gamma": onset.get("state_gamma", np.nan),
                     "onset_fit_gamma_c": onset.get("fit_gamma_c", np.nan)})
    return pd.DataFrame(rows, columns=["variant", "seed", "onset_state_gamma",
                                       "onset_fit_gamma_c"])


def f2_onset(runs: pd.DataFrame) -> dict[str, Any]:
    """analysis.sweep.onsets' f/2 row of ``runs`` (one system, f, branch), or {} where
    the runs carry no wave measurement."""
    runs = runs[runs["failed"] == ""]
    if not len(runs) or "wave_state" not in runs:
        return {}
    table = sweep.onsets(runs)
    row = table[table["band"] == "f/2"]
    return row.iloc[0].to_dict() if len(row) else {}


def period_one_share(classes: pd.Series) -> float:
    """The share of the classified points (not undetermined, not failed) in period 1 or
    noisy period 1; NaN where none is classified."""
    known = classes[~classes.isin(["undetermined", "failed"]) & classes.notna()]
    return float(np.mean(known.isin(PERIOD_ONE))) if len(known) else np.nan


def seed_values(table: pd.DataFrame, obs: Observable, onsets: pd.DataFrame,
                size: Sizes) -> pd.DataFrame:
    """Per variant and seed, the observable's value (``value``)."""
    ok = table[table["failed"] == ""]
    if obs.column.startswith("onset_"):
        return onsets.rename(columns={obs.column: "value"})[["variant", "seed", "value"]]
    if obs.column == "period_one_share":
        d = ok[ok["system"] == obs.system]
        share = d.groupby(["variant", "seed"])["motion_class"].agg(period_one_share)
        return share.rename("value").reset_index()
    if obs.system == "tube":
        d = ok[ok["system"] != "main"]
        mean = d.groupby(["variant", "seed", "Gamma"])[obs.column].sum()  # the depths
        return mean.groupby(["variant", "seed"]).mean().rename("value").reset_index()
    d = table if obs.categorical else ok
    d = d[d["system"] == obs.system]
    if obs.gamma is not None:
        d = d[np.isclose(d["Gamma"], obs.gamma)]
    if obs.column not in d:
        return pd.DataFrame(columns=["variant", "seed", "value"])
    if obs.gamma is None:  # a mean over the grid (the cost)
        return d.groupby(["variant", "seed"])[obs.column].mean().rename("value").reset_index()
    return d[["variant", "seed", obs.column]].rename(columns={obs.column: "value"})


def _number(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return np.nan


def _same(x: Any, y: Any) -> bool:
    """Equal numbers, or both NaN."""
    x, y = _number(x), _number(y)
    return x == y or (math.isnan(x) and math.isnan(y))


def verdict_numeric(ref: np.ndarray, vals: np.ndarray) -> tuple[str, float]:
    """("moves ↑" / "moves ↓" / "within spread" / "n/a", Δ over (a)'s seed std)."""
    ref, vals = ref[np.isfinite(ref)], vals[np.isfinite(vals)]
    if ref.size < 2 or vals.size < 1:
        return "n/a", np.nan
    delta, spread = vals.mean() - ref.mean(), ref.std(ddof=1)
    ratio = delta / spread if spread > 0 else (np.inf * np.sign(delta) if delta else 0.0)
    if abs(delta) > SPREAD_SIGMAS * spread:
        return ("moves ↑" if delta > 0 else "moves ↓"), float(ratio)
    return "within spread", float(ratio)


def verdict_class(ref: list[str], vals: list[str]) -> str:
    """"moves" where the variant's most common class is none of (a)'s seeds' classes."""
    if not ref or not vals:
        return "n/a"
    mode = pd.Series(vals).value_counts().index[0]
    return "within spread" if mode in set(ref) else "moves"


def study_table(table: pd.DataFrame, size: Sizes) -> pd.DataFrame:
    """One row per (observable, variant): the seeds' values, mean ± std (a class: the
    seeds' classes), n, the verdict against (a) and Δ / (a)'s seed std."""
    main = table[table["system"] == "main"]
    onsets = seed_onsets(main)
    rows = []
    for obs in observables(size):
        vals = seed_values(table, obs, onsets, size)
        ref = vals[vals["variant"] == REFERENCE].sort_values("seed")["value"].tolist()
        for code in size.variants:
            v = vals[vals["variant"] == code].sort_values("seed")["value"].tolist()
            row: dict[str, Any] = {"observable": obs.name, "variant": code,
                                   "label": variant(code).label, "n": len(v)}
            if obs.categorical:
                codes = [CODE.get(str(x), str(x)) for x in v]
                row.update({"seeds": "/".join(codes), "mean": np.nan, "std": np.nan,
                            "text": "/".join(codes), "delta_over_ref_std": np.nan})
                row["verdict"] = ("reference" if code == REFERENCE
                                  else verdict_class([str(x) for x in ref], [str(x) for x in v]))
            else:
                x = np.array([_number(u) for u in v], float)
                fin = x[np.isfinite(x)]
                mean = float(fin.mean()) if fin.size else np.nan
                std = float(fin.std(ddof=1)) if fin.size > 1 else np.nan
                row.update({"seeds": "/".join(f"{u:.3g}" for u in x), "mean": mean,
                            "std": std, "n": int(fin.size),
                            "text": (f"{mean:.3g} ± {std:.2g}" if np.isfinite(std)
                                     else f"{mean:.3g}")})
                if code == REFERENCE:
                    row.update({"verdict": "reference", "delta_over_ref_std": 0.0})
                else:
                    verdict, ratio = verdict_numeric(
                        np.array([_number(u) for u in ref], float), x)
                    row.update({"verdict": verdict, "delta_over_ref_std": ratio})
            rows.append(row)
    return pd.DataFrame(rows)


def pooled_onsets(table: pd.DataFrame, size: Sizes) -> pd.DataFrame:
    """Per variant: analysis.sweep.onsets' f/2 row over all its seeds, and whether its
    fit differs from (a)'s by more than twice their combined error."""
    main = table[table["system"] == "main"]
    rows = []
    for code in size.variants:
        o = f2_onset(main[main["variant"] == code])
        rows.append({"variant": code, "label": variant(code).label,
                     **{k: o.get(k, np.nan) for k in (
                         "gamma_c", "gamma_c_err", "fit_gamma_c", "fit_gamma_c_err",
                         "state_below", "state_from", "state_gamma", "points")},
                     "reason": o.get("reason", "no wave measurement")})
    out = pd.DataFrame(rows)
    ref = out[out["variant"] == REFERENCE]
    verdicts = []
    for _, r in out.iterrows():
        if r["variant"] == REFERENCE:
            verdicts.append("reference")
            continue
        if not len(ref):
            verdicts.append("n/a")
            continue
        a = ref.iloc[0]
        err = math.hypot(_number(a["fit_gamma_c_err"]), _number(r["fit_gamma_c_err"]))
        delta = _number(r["fit_gamma_c"]) - _number(a["fit_gamma_c"])
        bracket = not all(_same(r[k], a[k]) for k in ("state_from", "state_below"))
        if not np.isfinite(delta) or not np.isfinite(err):
            verdicts.append("bracket moves" if bracket else "n/a")
        else:
            fit = "fit moves" if abs(delta) > 2 * err else "fit within error"
            verdicts.append(f"{fit}, bracket {'moves' if bracket else 'same'}")
    out["verdict"] = verdicts
    return out


def markdown(study: pd.DataFrame, pooled: pd.DataFrame, table: pd.DataFrame, size: Sizes,
             cost: dict[str, Any], total: dict[str, float]) -> str:
    """The results page: the variant × observable table and the pooled onsets."""
    dt = timestep_for_accuracy(ACCURACY)[0]
    pivot = study.pivot(index="observable", columns="variant", values="text")
    order = list(dict.fromkeys(study["observable"]))
    pivot = pivot.loc[order]
    moved = study[study["verdict"].str.startswith("moves")]
    pivot["moved by (beyond (a)'s seed spread)"] = [
        ", ".join(moved[moved["observable"] == o]["variant"]) for o in order]
    pivot.columns = [f"({c}) {variant(c).label}" if c in size.variants else c
                     for c in pivot.columns]
    failed = table[table["failed"] != ""]
    names = "; ".join(f"({v.code}) {v.label}" for v in VARIANTS if v.code in size.variants)
    lines = [
        "# What each model ingredient does to the paper's observables", "",
        f"Variants: {names}. "
        f"Seeds {', '.join(map(str, size.seeds))} (tube: "
        f"{', '.join(map(str, size.tube_seeds))}); each variant relaxes its own piles. Main "
        f"scene W = {size.main[0]:g}, N = {size.main[1]}, f = {F:g} Hz; tube W = "
        f"{TUBE_WIDTH:g} with frictional side walls, {DISKS_PER_LAYER} disks a layer, depths "
        f"{', '.join(map(str, size.tube_depths))}. Accuracy {ACCURACY} (dt = {dt:g} s), "
        f"{size.periods:g} periods a main point and {size.tube_periods:g} a tube point, the "
        f"first {size.transient:g} the transient; "
        f"relaxation {size.relax_steps} steps.", "",
        "Mean ± standard deviation over the seeds; classes as the seeds' classes "
        "(waves: none, f/2, f/4, other; tube: 1 period 1, n1 noisy period 1, 2 period 2, "
        "2T the 2T orbit, irr irregular). The last column names the variants whose mean "
        f"lies beyond (a)'s seed spread (more than {SPREAD_SIGMAS:g} standard deviations "
        "of (a)'s seeds from (a)'s mean; a class: the variant's most common class is none "
        "of (a)'s seeds').", "",
        pivot.to_markdown(), "",
        "## The f/2 onset over all seeds (analysis.sweep.onsets)", "",
        pooled.to_markdown(index=False, floatfmt=".3g"), "",
        f"Cost: this invocation ran {cost['piles']} piles and {cost['points']} points in "
        f"{cost['wall_s']:.0f} s wall ({cost['cpu_s']:.0f} CPU-s, 2 workers); the kept "
        f"points' engine time sums to {total['engine_s']:.0f} s and their analysis to "
        f"{total['analysis_s']:.0f} s.",
    ]
    if len(failed):
        lines += ["", "Points without observables:", ""]
        lines += [f"- ({r['variant']}) {r['system']} seed {r['seed']} Γ = {r['Gamma']:g}: "
                  f"{r['failed']}" for _, r in failed.iterrows()]
    return "\n".join(lines)


def figure(table: pd.DataFrame, study: pd.DataFrame, size: Sizes, out: Path) -> None:
    """Four panels: the f/2 amplitude against Γ, τ and τ_decay against Γ, the four r at
    Γ = 2 and 3 (mean ± seed std per variant), and the tube's classes per variant, depth
    and Γ (the seeds' share in period 1 as the colour, their classes written in)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = table[(table["failed"] == "") & (table["system"] == "main")]
    colours = dict(zip(size.variants, plt.rcParams["axes.prop_cycle"].by_key()["color"],
                       strict=False))
    shift = {c: 0.015 * (i - (len(size.variants) - 1) / 2)  # Γ offsets of the variants
             for i, c in enumerate(size.variants)}
    fig, axes = plt.subplots(2, 2, figsize=(13, 9))

    def line(ax, col: str, gammas, style="-", label=True):
        for code in size.variants:
            d = ok[(ok["variant"] == code) & ok["Gamma"].isin(gammas)]
            if col not in d or not len(d):
                continue
            g = d.groupby("Gamma")[col].agg(["mean", "std"])
            ax.errorbar(g.index + shift[code], g["mean"], g["std"],
                        color=colours[code], ls=style, marker="o", ms=3, capsize=2,
                        label=f"({code}) {variant(code).label}" if label else None)

    ax = axes[0, 0]
    line(ax, "wave_amplitude_half", size.main_gammas)
    ax.set_xlabel("Γ")
    ax.set_ylabel("f/2 surface amplitude (cm)")
    ax.set_title("f/2 pattern, f = 10 Hz (mean ± seed std)")
    ax = axes[0, 1]
    line(ax, "tau_over_T", size.tau_gammas)
    line(ax, "tau_decay_over_T", size.tau_gammas, style="--", label=False)
    ax.set_xlabel("Γ")
    ax.set_ylabel("τ/T (solid), τ_decay/T (dashed)")
    ax.set_title("decay of U after a landing")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(frameon=False, fontsize=8)
    ax = axes[1, 0]
    groups = [(g, f) for g in size.r_gammas for f in R_FIELDS]
    width = 0.8 / len(size.variants)
    for i, code in enumerate(size.variants):
        means, stds = [], []
        for g, f in groups:
            d = ok[(ok["variant"] == code) & np.isclose(ok["Gamma"], g)]
            col = f"r_{f}"
            vals = d[col].astype(float) if col in d else pd.Series(dtype=float)
            means.append(vals.mean())
            stds.append(vals.std())
        ax.bar(np.arange(len(groups)) + (i - (len(size.variants) - 1) / 2) * width, means,
               width, yerr=stds, color=colours[code], capsize=2)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels([f"r({R_LABELS[f]})\nΓ = {g:g}" for g, f in groups], fontsize=8)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_ylim(-1.05, 1.05)
    ax.set_title("field correlations with V_x after a landing")
    ax = axes[1, 1]
    tube = table[table["system"] != "main"]
    rows = [(c, d) for c in size.variants for d in size.tube_depths]
    share = np.full((len(rows), len(size.tube_gammas)), np.nan)
    for i, (code, depth) in enumerate(rows):
        for j, g in enumerate(size.tube_gammas):
            d = tube[(tube["variant"] == code) & (tube["depth"] == depth)
                     & np.isclose(tube["Gamma"], g)].sort_values("seed")
            if not len(d):
                continue
            classes = d["motion_class"].fillna("undetermined").astype(str)
            share[i, j] = period_one_share(classes)
            ax.text(j, i, "/".join(CODE.get(c, c) for c in classes), ha="center",
                    va="center", fontsize=6.5)
    im = ax.imshow(share, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(len(size.tube_gammas)))
    ax.set_xticklabels([f"{g:g}" for g in size.tube_gammas])
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([f"({c}) depth {d}" for c, d in rows], fontsize=7)
    ax.set_xlabel("Γ")
    ax.set_title("narrow tube: the seeds' motion classes", fontsize=10)
    fig.colorbar(im, ax=ax, label="period-1 share of the classified seeds (white: none)")
    fig.tight_layout()
    fig.savefig(out / f"{NAME}.png", dpi=120, bbox_inches="tight")
    plt.close(fig)


# ---------------------------------------------------------------- measuring the cost


def measure(root: Path, periods: float = 2.0) -> dict[str, float]:
    """CPU seconds (this process's engine children) of variant (a)'s main pile and tube
    piles, relaxed for the fewest steps the config allows (scaled to RELAX_STEPS), and of
    ``periods`` vibrated periods of the main pile at Γ = 1.75 and 4 and of the tubes at
    Γ = 3.8 (scaled to one period), each analysed (its time taken as that of a point)."""
    size = Sizes(relax_steps=120_000, periods=periods, tube_periods=periods, transient=0,
                 analysis=(("min_steady_periods", 0.5),))
    loose = {"settled_energy_fraction": 1e9, "settled_speed_fraction": 1e9}
    cost: dict[str, float] = {}

    def cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    for kind, systems, gammas in (("main", ["main"], (1.75, 4.0)),
                                  ("tube", [f"tube{d}" for d in TUBE_DEPTHS], (3.8,))):
        relax_cpu = period_cpu = analysis_fixed = analysis_period = 0.0
        for system in systems:
            cfg = config(REFERENCE, system, size)
            cfg["guards"].update(loose)
            d = pile_dir(root, system, 1)
            d.mkdir(parents=True, exist_ok=True)
            params = relax_params(cfg, system, 1)
            stages.pack(params, d / PACK_DATA, d / PACK_META)
            t0 = cpu()
            stages.relax(params, d / PACK_DATA, d / RELAX_DIR)
            relax_cpu += (cpu() - t0) * RELAX_STEPS / size.relax_steps
            for g in gammas:
                run = run_dir(root, system, 1, point_key(g, F))
                t0 = cpu()
                stages.vibrate(vibrate_params(cfg, Point(system, 1, g, F)),
                               d / RELAX_DIR / RELAX_RESTART, run)
                period_cpu += (cpu() - t0) / periods / len(gammas)
                # the analysis: a fixed part and one per period, from the run analysed
                # over its first period and over all of it
                took = []
                for until in (1.0, periods):
                    t0 = time.process_time()
                    analyse_run(run, cfg["analysis"], until_periods=until,
                                out_dir=run / f"until{until:g}")
                    took.append(time.process_time() - t0)
                per_period = max(0.0, (took[1] - took[0]) / (periods - 1.0))
                analysis_period += per_period / len(gammas)
                analysis_fixed += max(0.0, took[0] - per_period) / len(gammas)
        cost[f"{kind}_relax_s"] = relax_cpu
        cost[f"{kind}_period_s"] = period_cpu
        cost[f"{kind}_analysis_fixed_s"] = analysis_fixed
        cost[f"{kind}_analysis_period_s"] = analysis_period
    return cost


def main(argv: Sequence[str] | None = None) -> int:
    parser = bench_parser(__doc__)
    parser.add_argument("--runs", type=Path,
                        help="keep (and reuse) the runs here (default bench/out/"
                        f"{NAME}, or <out>/out/{NAME})")
    parser.add_argument("--variants", nargs="+", choices=[v.code for v in VARIANTS],
                        help="a subset of the variants (default all; (a) is the reference)")
    parser.add_argument("--seeds", type=int, nargs="+",
                        help=f"the main scene's seeds (default {' '.join(map(str, SEEDS))}); "
                        "a later run with more seeds reuses the finished ones")
    parser.add_argument("--tube-seeds", type=int, nargs="+",
                        help=f"the tube's seeds (default {' '.join(map(str, SEEDS))}): "
                        "the first cut where time is short")
    parser.add_argument("--keep-dumps", action="store_true",
                        help="keep each point's dump once analysed (~45 MB a main point)")
    parser.add_argument("--measure", action="store_true",
                        help="measure the cost per period and pile at the study's timestep "
                        "(a short relaxation, 2 periods) and print the projected total")
    args = parser.parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    if args.variants:
        size = replace(size, variants=tuple(dict.fromkeys([REFERENCE, *args.variants])))
    if args.seeds:
        size = replace(size, seeds=tuple(args.seeds))
    if args.tube_seeds:
        size = replace(size, tube_seeds=tuple(args.tube_seeds))
    if args.measure:
        root = Path(args.runs or out / "measure")
        shutil.rmtree(root, ignore_errors=True)
        cost = measure(root)
        piles, jobs = plan(Sizes())
        total = projection(piles, jobs, Sizes(), cost)
        print(f"measured CPU seconds: {cost}")
        print(f"the full study: {total['piles']} piles, {total['points']} points, "
              f"{total['cpu_s'] / 60:.0f} CPU-min, {total['wall_s'] / 60:.0f} min on 2 cores")
        return 0
    runs = args.runs or runs_dir(out, NAME)
    if size.periods - size.transient < WAVE_PERIODS and not args.smoke:
        raise SystemExit(f"{size.periods} periods less {size.transient} of transient leave "
                         f"fewer than the wave classifier's {WAVE_PERIODS}")
    cost = run_all(size, runs, args.keep_dumps)
    table = runs_table(size, runs)
    study = study_table(table, size)
    pooled = pooled_onsets(table, size)
    ok = table[table["failed"] == ""]
    total = {"engine_s": float(ok["engine_s"].sum()) if "engine_s" in ok else 0.0,
             "analysis_s": (float(ok["analysis_s"].sum()) if "analysis_s" in ok else 0.0)}
    figure(table, study, size, out)
    summary = markdown(study, pooled, table, size, cost, total)
    keep = [c for c in table.columns if not c.startswith(("r_", "transient_"))
            or c in [f"r_{f}" for f in R_FIELDS]]
    write_results(NAME, study, summary, {
        "variants": {v.code: {"label": v.label, "contact": dict(v.contact)}
                     for v in VARIANTS if v.code in size.variants},
        "sizes": {k: getattr(size, k) for k in size.__dataclass_fields__},
        "timestep": timestep_for_accuracy(ACCURACY)[0], "accuracy": ACCURACY,
        "spread_sigmas": SPREAD_SIGMAS, "invocation": {k: v for k, v in cost.items()
                                                       if k != "errors"},
        "errors": cost["errors"], "engine_total": total, "measured_cost": MEASURED,
        "onsets": pooled.to_dict("records"),
        "runs": table[keep].to_dict("records")}, out=out)
    table[keep].to_csv(out / f"{NAME}_runs.csv", index=False)
    print(summary)
    return 1 if cost["errors"] else 0


if __name__ == "__main__":
    sys.exit(main())
