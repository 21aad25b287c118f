"""Per-step cost of the project's vibrate decks against the bare engines, on both engines.

One relaxed pile per scene (LAMMPS relaxes it; LIGGGHTS reads the same disks, positions and
velocities from a data file that LAMMPS's ``write_data`` writes from that restart, turned
into a LIGGGHTS restart by a three-line deck; the shear histories of the contacts are not
carried over), vibrated at Γ = 3, f = 10 Hz for ``--steps`` steps (default 10⁵, half a
period at dt = 5e-7) by:

- **bare**: a minimal hand-written deck per engine, only what the physics needs: the pair
  style, the plate (LAMMPS: a granular wall wiggling in the lab frame; LIGGGHTS: a
  primitive wall in the plate frame, gravity g (1 + Γ cos 2πft)), nve/sphere, enforce2d,
  gravity, and U = <|v_x|> printed every 100 steps;
- **deck**: the project's rendered vibrate deck (templates/ as they are now), and the same
  templates at the git revision ``--before`` (the decks before the floor work);
- each of a deck's extras switched off in turn: the series (and the per-atom computes it
  reads), the plate-force store (``contacts`` / ``store_force``), the blow-up guard
  (``fix halt``), the dumps, their compression; and the ``lmp`` wrapper's start-up (the
  PyPI wheel's Python entry point, against the binary it launches).

All variants of an engine run in one process, alternating within each repetition, so that
background load affects them alike; each reports the engine's own loop time, the process
wall time and the process CPU time (user + system, the least load-dependent). The table
gives the minimum over ``--repeats`` repetitions and the spread (max / min − 1). The three
scenes (main W 16 N 800, tube W 1 N 50, single disk) then run bare and deck on both engines
(item 3 of issue 13: which engine is faster where). Optionally ``--callgrind`` counts
instructions per step (valgrind, two run lengths differenced: start-up cancels), a
load-independent cross-check. Writes results/engine.csv, engine.json and engine.md.

    .venv/bin/python bench/engine.py              # about 8 minutes on one idle core
    .venv/bin/python bench/engine.py --callgrind 1000 6000   # instructions: about 1 hour
    .venv/bin/python bench/engine.py --steps 20000 --repeats 1   # a quick look
    .venv/bin/python bench/engine.py --smoke --out DIR   # tiny piles, 10⁴ steps, seconds
"""

from __future__ import annotations

import argparse
import re
import resource
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from io import BytesIO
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
    write_results,
)
from decks import stages  # noqa: E402
from decks.engine import engine_command, engine_env, mpi_session, parse_log  # noqa: E402
from decks.render import render  # noqa: E402
from granwave import engines  # noqa: E402
from granwave.plan import Point, vibrate_params  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
#: The commit whose templates are the decks "before" the floor work (issue 13).
BEFORE = "7b4e827"
GAMMA, F = 3.0, 10.0
#: One scene: (system, relaxation steps, particle overrides).
Scene = tuple[dict[str, float], int, dict[str, float]]
#: Scenes of item 3 (the tube's relaxation was 200000 steps, which the config's settling
#: guard now refuses: at least 316096 for this depth).
SCENES: dict[str, Scene] = {
    "main": ({"W": 16.0, "N": 800}, 400_000, {}),
    "tube": ({"W": 1.0, "N": 50}, 400_000, {}),
    "single": ({"W": 1.0, "N": 1}, 100_000, {"radius_std": 0.0}),
}
#: The smoke run's scenes (the same three, tens of disks), steps and repetitions.
SMOKE_SCENES: dict[str, Scene] = {
    "main": ({"W": 2.0, "N": 30}, 300_000, {}),
    "tube": ({"W": 1.0, "N": 10}, 300_000, {}),
    "single": ({"W": 1.0, "N": 1}, 100_000, {"radius_std": 0.0}),
}
#: Two snapshot intervals at the default timestep (a shorter run is refused: no snapshot).
SMOKE_STEPS, SMOKE_REPEATS = 10_000, 1

#: The end of every bare deck: the timestep, the one observable (U every 100 steps), the run.
_RUN = """\
timestep        {timestep}
variable        absvx atom abs(vx)
compute         U all reduce ave v_absvx
thermo_style    custom step c_U
thermo          100
run             {steps}
"""

BARE = {
    "lammps": """\
read_restart    "{restart}"
comm_modify     vel yes
neighbor        {skin} bin
neigh_modify    delay 0 every 1 check yes
reset_timestep  0
fix             gravity all gravity {gravity} vector 0 -1 0
fix             plate all wall/gran granular hooke {k_n} {gamma_n} &
                tangential linear_history {k_s} 0.0 {mu} &
                damping mass_velocity yplane 0.0 NULL wiggle y {amplitude} {period}
fix             move all nve/sphere disc
fix             flat all enforce2d
""" + _RUN,
    "liggghts": """\
newton          off
read_restart    "{restart}"
communicate     single vel yes
fix             kn all property/global kn peratomtypepair 1 {k_n}
fix             kt all property/global kt peratomtypepair 1 {k_s}
fix             gn all property/global gamman peratomtypepair 1 {gamma_n}
fix             gt all property/global gammat peratomtypepair 1 0.0
fix             mu all property/global coefficientFriction peratomtypepair 1 {mu}
pair_style      gran model hooke/stiffness tangential history
pair_coeff      * *
neighbor        {skin} bin
neigh_modify    delay 0
variable        geff equal {gravity}*(1.0+{Gamma}*cos(2.0*PI*{f}*step*{timestep}))
fix             gravity all gravity v_geff vector 0 -1 0
fix             plate all wall/gran model hooke/stiffness tangential history &
                primitive type 1 yplane 0.0
fix             move all nve/sphere
fix             flat all enforce2d
""" + _RUN,
}

#: LAMMPS deck writing the relaxed pile as a data file (positions, radii, masses, velocities).
TO_DATA = 'read_restart "{restart}"\nwrite_data "{data}" nocoeff nofix\n'
#: LIGGGHTS deck turning that data file into a LIGGGHTS restart (2-D: density per area).
TO_LIGGGHTS = """\
units           cgs
dimension       2
atom_style      granular
atom_modify     map array
boundary        p fm p
newton          off
communicate     single vel yes
read_data       "{data}"
set             group all density {density}
write_restart   "{restart}"
"""


# ---------------------------------------------------------------- decks and their variants


def commands(deck: str) -> list[str]:
    """The deck's commands, each with its ``&`` continuation lines joined back on."""
    out: list[str] = []
    pending = ""
    for line in deck.splitlines(keepends=True):
        pending += line
        if not line.rstrip().endswith("&"):
            out.append(pending)
            pending = ""
    return out + ([pending] if pending else [])


def _key(command: str) -> str:
    return " ".join(command.replace("&\n", " ").split()[:2])


def without(deck: str, *keys: str) -> str:
    """``deck`` less the commands whose first two words are one of ``keys`` ("fix series")."""
    kept = [c for c in commands(deck) if _key(c) not in keys]
    missing = set(keys) - {_key(c) for c in commands(deck)}
    if missing:
        raise ValueError(f"deck has no command {sorted(missing)}")
    return "".join(kept)


def substitute(deck: str, old: str, new: str) -> str:
    if old not in deck:
        raise ValueError(f"deck has no {old!r}")
    return deck.replace(old, new)


def has_revision(rev: str) -> bool:
    """Whether this clone has the git revision ``rev`` (a shallow clone may not)."""
    return subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", f"{rev}^{{commit}}"],
                          capture_output=True, check=False).returncode == 0


def _templates_at(rev: str, dest: Path) -> Path:
    """The ``templates/`` folder at git revision ``rev``, extracted into ``dest``."""
    if not has_revision(rev):
        raise SystemExit(f"git revision {rev} is not in this clone (a shallow clone?): "
                         "fetch the history or pass --before REV")
    tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "templates"],
                         check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(tar)) as t:
        t.extractall(dest, filter="data")
    return dest / "templates"


def render_vibrate(templates: Path, params: dict[str, Any], restart: Path) -> str:
    """The vibrate deck of ``params`` as the stage renders it, from ``templates``."""
    rec = engines.engine(params["engine"]["name"])
    return render(rec.template("vibrate"), {
        **stages.deck_context(params),
        "restart_file": str(restart.resolve()),
        "series_file": "series.txt",
        "dump_file": "dump.lammpstrj.gz" if rec.gzip_dump else "dump.lammpstrj",
        "final_file": "final.restart",
        "thermo_every": params["steps_per_period"],
        "resume": 0,
    }, folder=templates)


def bare_deck(params: dict[str, Any], restart: Path) -> str:
    ctx = stages.deck_context(params)
    return BARE[params["engine"]["name"]].format(
        restart=restart.resolve(), steps=params["steps"], **params["contact"],
        **{k: ctx[k] for k in ("skin", "gravity", "amplitude", "period", "timestep",
                               "Gamma", "f")})


def variants(engine: str, params: dict[str, Any], restart: Path,
             templates: dict[str, Path], mpi: bool = False) -> dict[str, tuple[str, str]]:
    """Name -> (deck text, how the engine is started: see :func:`launch`) for one engine."""
    out = {"bare": (bare_deck(params, restart), "stage")}
    for label, tdir in templates.items():
        deck = render_vibrate(tdir, params, restart)
        name = "deck" if label == "now" else f"deck {label}"
        # the decks before started as the stages started them then
        then = "stage" if label == "now" else ("wrapper" if engine == "lammps"
                                                else "mpi default")
        out[name] = (deck, then)
        out[f"{name} − series"] = (without(deck, "fix series"), "stage")
        out[f"{name} − dumps"] = (without(deck, "dump snap", "dump_modify snap"), "stage")
        if engine == "lammps":
            out[f"{name} − guard"] = (without(deck, "fix guard"), "stage")
            if "custom/gz" in deck:
                plain = substitute(deck, "custom/gz", "custom")
                out[f"{name}, dumps uncompressed"] = (
                    substitute(plain, "dump.lammpstrj.gz", "dump.lammpstrj"), "stage")
        # the wall's per-atom force store that fed p (the decks before the floor work)
        store, bare = ((" contacts\n", "\n") if engine == "lammps"
                       else (" store_force yes", ""))
        if store in deck:
            out[f"{name} − series − plate force"] = (
                substitute(without(deck, "fix series", "compute p"), store, bare), "stage")
    if engine == "lammps":
        out["deck, lmp wrapper"] = (out["deck"][0], "wrapper")
        if mpi:
            out["deck, 2 MPI ranks"] = (out["deck"][0], "2 ranks")
        every = f"custom/gz {params['dump_every']} "
        out["deck, dense dumps"] = (substitute(out["deck"][0], every, "custom/gz 100 "),
                                    "stage")
    else:
        out["deck, Open MPI default start"] = (out["deck"][0], "mpi default")
    return out


# ---------------------------------------------------------------- running and timing


def launch(engine: str, how: str) -> tuple[list[str], dict[str, str]]:
    """Command and environment of one engine start. ``how``: "stage" (as the stages start
    it: decks.engine), "2 ranks" (LAMMPS under mpirun), "wrapper" (LAMMPS through the
    wheel's Python entry point ``lmp``) or "mpi default" (LIGGGHTS under Open MPI's default
    singleton start, with ``orted``)."""
    cmd, env = engine_command(engine, 2 if how == "2 ranks" else 1), engine_env(engine)
    if how == "wrapper":
        cmd = [str(Path(sys.executable).parent / "lmp")]
    elif how == "mpi default":
        env = {k: v for k, v in env.items() if not k.startswith("OMPI_MCA_")}
    return cmd + (["-nocite"] if engine == "lammps" else []), env


def run_deck(deck: str, engine: str, how: str, workdir: Path,
             runs: bool = True) -> dict[str, float]:
    """Run one deck; loop, wall and CPU seconds (and steps) of the engine process.

    ``runs``: the deck has a ``run`` command (the pile converters have none).
    """
    if workdir.exists():
        shutil.rmtree(workdir)
    workdir.mkdir(parents=True)
    (workdir / "in.deck").write_text(deck)
    cmd, env = launch(engine, how)
    cmd += ["-in", "in.deck", "-log", "log", "-screen", "none"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    with mpi_session(env) as env:
        proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, check=False,
                              env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    text = (workdir / "log").read_text(errors="replace") if (workdir / "log").exists() else ""
    _, errors, loops = parse_log(text)
    if proc.returncode or errors or (runs and not loops):
        raise RuntimeError(f"{engine} failed in {workdir}: {errors or proc.stderr[-2000:]}")
    out = {"loop_s": sum(t for t, _, _ in loops), "steps": sum(s for _, s, _ in loops),
           "wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime)
           + (after.ru_stime - before.ru_stime)}
    dump = workdir / "dump.lammpstrj"
    if dump.exists():  # LIGGGHTS: the stage compresses the plain dump after the run
        start = time.perf_counter()
        stages.compress(dump, workdir / "dump.lammpstrj.gz")
        out["post_s"] = time.perf_counter() - start
    return out


def piles(root: Path, scene: str, spec: Scene) -> dict[str, Path]:
    """The relaxed pile of ``scene`` (``spec``): the LAMMPS restart, its data file, a
    LIGGGHTS restart."""
    system, relax_steps, particles = spec
    cfg = scene_config({**system, "Gamma": [GAMMA], "f": [F]}, relax={"steps": relax_steps},
                       particles=particles)
    restart = relaxed_pile(cfg, root / scene)
    data, lig = root / scene / "pile.data", root / scene / "pile.lig.restart"
    if not lig.exists():
        run_deck(TO_DATA.format(restart=restart.resolve(), data=data.resolve()), "lammps",
                 "stage", root / scene / "to_data", runs=False)
        run_deck(TO_LIGGGHTS.format(data=data.resolve(), restart=lig.resolve(),
                                    density=cfg["particles"]["areal_density"]),
                 "liggghts", "stage", root / scene / "to_liggghts", runs=False)
    return {"lammps": restart, "liggghts": lig}


def scene_params(spec: Scene, engine: str, steps: int) -> dict[str, Any]:
    """Vibrate parameters of the scene ``spec`` on ``engine`` for ``steps`` steps."""
    system, relax_steps, particles = spec
    periods = steps * 5e-7 * F  # steps at the default timestep
    cfg = scene_config({**system, "Gamma": [GAMMA], "f": [F]}, relax={"steps": relax_steps},
                       particles=particles, engine={"name": engine},
                       vibrate={"periods": periods})
    params = vibrate_params(cfg, Point("bench", 1, GAMMA, F))
    assert params["steps"] == steps, params["steps"]
    return params


def all_jobs(work: Path, steps: int, templates: dict[str, Path],
             scenes: Mapping[str, Scene] = SCENES, mpi: bool = False,
             ) -> dict[tuple[str, str, str], tuple[str, str]]:
    """(scene, engine, variant) -> (deck, how it starts): every variant on the main
    scene, bare and deck on the others."""
    jobs = {}
    for scene, spec in scenes.items():
        pile = piles(work / "piles", scene, spec)
        for engine in ("lammps", "liggghts"):
            params = scene_params(spec, engine, steps)
            if scene == "main":
                chosen = variants(engine, params, pile[engine], templates, mpi)
            else:
                chosen = {"bare": (bare_deck(params, pile[engine]), "stage"),
                          "deck": (render_vibrate(templates["now"], params, pile[engine]),
                                   "stage")}
            jobs.update({(scene, engine, name): v for name, v in chosen.items()})
    return jobs


def measure(jobs: dict[tuple[str, str, str], tuple[str, str]], repeats: int,
            work: Path) -> pd.DataFrame:
    """Every job once per repetition, in a fixed alternating order; one row per run."""
    rows = []
    for rep in range(repeats):
        for (scene, engine, variant), (deck, how) in jobs.items():
            slug = re.sub(r"[^A-Za-z0-9]+", "_", f"{scene}_{engine}_{variant}")
            r = run_deck(deck, engine, how, work / slug)
            rows.append({"scene": scene, "engine": engine, "variant": variant, "rep": rep,
                         **r})
            print(f"{rep} {scene:6s} {engine:8s} {variant:40s} loop {r['loop_s']:7.3f} s  "
                  f"wall {r['wall_s']:7.3f} s  cpu {r['cpu_s']:7.3f} s", flush=True)
    return pd.DataFrame(rows)


def instructions(deck: str, engine: str, workdir: Path) -> int:
    """Instructions the engine executes on ``deck`` (valgrind's callgrind)."""
    shutil.rmtree(workdir, ignore_errors=True)
    workdir.mkdir(parents=True)
    (workdir / "in.deck").write_text(deck)
    cmd, env = launch(engine, "stage")
    cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=cg.out", *cmd,
           "-in", "in.deck", "-log", "log", "-screen", "none"]
    with mpi_session(env) as env:
        proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, check=True,
                              env=env)
    return int(re.search(r"Collected : (\d+)", proc.stderr).group(1))


def callgrind(work: Path, steps: tuple[int, int], templates: dict[str, Path],
              names: list[str] | None = None, scenes: Mapping[str, Scene] | None = None,
              ) -> pd.DataFrame:
    """Instructions per step from two run lengths' difference (start-up, reading the pile,
    cancels), for the variants ``names`` (default: all started as the stages start them)
    of ``scenes``; two at a time (counts do not depend on load)."""
    scenes = scenes if scenes is not None else {"main": SCENES["main"]}
    short, long = (all_jobs(work, n, templates, scenes) for n in steps)
    keys = [k for k, (_, how) in short.items()
            if how == "stage" and (names is None or k[2] in names)]

    def count(key: tuple[str, str, str]) -> dict[str, Any]:
        slug = re.sub(r"[^A-Za-z0-9]+", "_", "_".join(key))
        counts = [instructions(jobs[key][0], key[1], work / "cg" / f"{slug}_{n}")
                  for jobs, n in ((short, steps[0]), (long, steps[1]))]
        row = {"scene": key[0], "engine": key[1], "variant": key[2],
               "instructions_per_step": (counts[1] - counts[0]) / (steps[1] - steps[0])}
        print(row, flush=True)
        return row

    with ThreadPoolExecutor(2) as pool:
        table = pd.DataFrame(list(pool.map(count, keys)))
    return table


def merge_instructions(new: pd.DataFrame, out: Path) -> pd.DataFrame:
    """``new`` counts over those of ``out``/engine_instructions.csv (other scenes, variants
    or run lengths kept), each row's ratio to its scene's and engine's bare deck."""
    old = out / "engine_instructions.csv"
    keys = ["scene", "engine", "variant"]
    table = new
    if old.exists():
        prev = pd.read_csv(old)
        prev = prev[~prev.set_index(keys).index.isin(new.set_index(keys).index)]
        table = pd.concat([prev, new], ignore_index=True)
    table = table.drop(columns="over_bare", errors="ignore")
    order = {"bare": 0, "deck before": 1, "deck": 2}
    rank = table["variant"].map(lambda v: next(r for k, r in order.items() if v.startswith(k)))
    table = (table.assign(_s=table["scene"].map(list(SCENES).index), _v=rank)
             .sort_values(["_s", "engine", "_v"], kind="stable")
             .drop(columns=["_s", "_v"]).reset_index(drop=True))
    bare = table[table["variant"] == "bare"].set_index(["scene", "engine"])
    ref = bare["instructions_per_step"].reindex(pd.MultiIndex.from_frame(table[["scene",
                                                                              "engine"]]))
    table["over_bare"] = table["instructions_per_step"].to_numpy() / ref.to_numpy()
    return table


# ---------------------------------------------------------------- the report


def series_agreement(work: Path) -> dict[str, float]:
    """Per engine, the largest difference between the series of ``deck`` and ``deck before``
    (last repetition, main scene) in any column, relative to that column's largest value:
    the floor work changed how the outputs are computed, not what they are."""
    out = {}
    for engine in ("lammps", "liggghts"):
        now, before = (np.loadtxt(work / f"main_{engine}_{v}" / "series.txt", ndmin=2)
                       for v in ("deck", "deck_before"))
        scale = np.maximum(np.abs(before).max(axis=0), 1e-300)
        out[engine] = float((np.abs(now - before).max(axis=0) / scale).max())
    return out


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    g = runs.groupby(["scene", "engine", "variant"], sort=False)
    table = g.agg(steps=("steps", "first"), loop_s=("loop_s", "min"),
                  loop_max=("loop_s", "max"), wall_s=("wall_s", "min"),
                  wall_max=("wall_s", "max"), cpu_s=("cpu_s", "min"),
                  cpu_max=("cpu_s", "max")).reset_index()
    if "post_s" in runs:
        table["post_s"] = g["post_s"].min().to_numpy()
    for col in ("loop", "wall", "cpu"):
        table[f"{col}_spread"] = table[f"{col}_max"] / table[f"{col}_s"] - 1.0
        table = table.drop(columns=f"{col}_max")
    table["steps_per_s"] = table["steps"] / table["loop_s"]
    table["ranks"] = table["variant"].map({"deck, 2 MPI ranks": 2}).fillna(1).astype(int)
    bare = table[table["variant"] == "bare"].set_index(["scene", "engine"])
    for col in ("loop_s", "wall_s", "cpu_s"):
        ref = bare[col].reindex(pd.MultiIndex.from_frame(table[["scene", "engine"]]))
        table[f"{col.split('_')[0]}_over_bare"] = table[col].to_numpy() / ref.to_numpy()
    return table


def before_after(main: pd.DataFrame) -> list[str]:
    """One line per engine: the deck's cost over the bare deck before and after."""
    out = []
    for engine, sub in main.groupby("engine", sort=False):
        r = sub.set_index("variant")
        if {"deck", "deck before"} <= set(r.index):
            out.append(f"- {engine}: deck / bare before → after: loop "
                       f"{r.loc['deck before', 'loop_over_bare']:.3f} → "
                       f"{r.loc['deck', 'loop_over_bare']:.3f}, wall "
                       f"{r.loc['deck before', 'wall_over_bare']:.3f} → "
                       f"{r.loc['deck', 'wall_over_bare']:.3f}, CPU "
                       f"{r.loc['deck before', 'cpu_over_bare']:.3f} → "
                       f"{r.loc['deck', 'cpu_over_bare']:.3f}")
    return [*out, ""] if out else []


def markdown(table: pd.DataFrame, steps: int, repeats: int, before: str,
             agreement: dict[str, float], out: Path) -> str:
    main = table[table["scene"] == "main"]
    lines = [
        f"# Per-step cost at the bare-engine floor, 800 disks (Γ = 3, {steps:.0e} steps)", "",
        f"Minimum of {repeats} alternating repetitions in one process (spread: max / min − 1)"
        "; loop: the engine's own loop time; wall and CPU: the engine process (the LAMMPS "
        "binary itself, as decks.engine starts it, except the `lmp wrapper` row; LIGGGHTS "
        "as an isolated Open MPI singleton, except the `Open MPI default start` row; "
        "`deck before` itself starts as the stages started it then: LAMMPS through the "
        "wrapper, LIGGGHTS with Open MPI's default start). "
        "Ratios are to the same engine's bare deck. `deck` is templates/ now, "
        f"`deck before` templates/ at {before}.", "",
        *before_after(main),
        "| engine | variant | loop (s) | spread | steps/s | loop / bare | wall (s) |"
        " wall / bare | CPU (s) | CPU / bare |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for _, r in main.iterrows():
        lines.append(
            f"| {r['engine']} | {r['variant']} | {r['loop_s']:.3f} | "
            f"{100 * r['loop_spread']:.1f} % | {r['steps_per_s']:.3g} | "
            f"{r['loop_over_bare']:.3f} | {r['wall_s']:.3f} | {r['wall_over_bare']:.3f} | "
            f"{r['cpu_s']:.3f} | {r['cpu_over_bare']:.3f} |")
    post = main.dropna(subset=["post_s"]) if "post_s" in main else main.iloc[:0]
    if len(post):
        lines += ["", "LIGGGHTS writes plain-text dumps; the stage gzips them after the run: "
                  f"{post['post_s'].min():.3f} s for {steps:.0e} steps (not in the wall "
                  "times above)."]
    lines += ["", "The series of `deck` and `deck before` (same pile, same steps) differ by at "
              "most "
              + ", ".join(f"{v:.1g} ({e})" for e, v in agreement.items())
              + " of each column's largest value."]
    cg = out / "engine_instructions.md"
    if cg.exists():  # bench/engine.py --callgrind
        lines += ["", "## Instructions per step", "",
                  *cg.read_text().splitlines()[2:]]
    scenes = table[table["variant"].isin(["bare", "deck"])]
    lines += ["", "## Which engine is faster, per scene", "",
              f"Γ = 3, {steps:.0e} steps; steps/s from the loop time, wall: the whole engine "
              "process (start-up, reading the pile, the run).", "",
              "| scene | variant | LAMMPS steps/s | LIGGGHTS steps/s | LIGGGHTS / LAMMPS |"
              " LAMMPS wall (s) | LIGGGHTS wall (s) |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for (scene, variant), sub in scenes.groupby(["scene", "variant"], sort=False):
        s, w = (sub.set_index("engine")[c] for c in ("steps_per_s", "wall_s"))
        lines.append(f"| {scene} | {variant} | {s['lammps']:.4g} | {s['liggghts']:.4g} | "
                     f"{s['liggghts'] / s['lammps']:.2f} | {w['lammps']:.3f} | "
                     f"{w['liggghts']:.3f} |")
    return "\n".join(lines)


def instructions_markdown(cg: pd.DataFrame, args: argparse.Namespace) -> str:
    n1, n2 = args.callgrind
    lines = ["# Instructions per step (Γ = 3; callgrind)", "",
             f"Runs of {n1} and {n2} steps differenced (start-up and reading the pile "
             "cancel); independent of the machine's load. Those steps are the pile's "
             "costliest (it still rests on the plate: every contact closed), so fixed-cost "
             "extras weigh less here than over the timed half period, whose second half "
             "is a flight. `deck` is templates/ now, "
             f"`deck before` templates/ at {args.before}.", "",
             "| scene | engine | variant | instructions / step | / bare |",
             "| --- | --- | --- | --- | --- |"]
    lines += [f"| {r['scene']} | {r['engine']} | {r['variant']} | "
              f"{r['instructions_per_step']:.4g} | {r['over_bare']:.3f} |"
              for _, r in cg.iterrows()]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Time every variant (or count instructions); write ``engine.*``."""
    ap = bench_parser(__doc__)
    ap.add_argument("--steps", type=int, help="steps per run (default 100000; smoke 10000)")
    ap.add_argument("--repeats", type=int, help="alternating repetitions (default 3; smoke 1)")
    ap.add_argument("--before", default=BEFORE, help="git revision of the 'before' templates")
    ap.add_argument("--callgrind", type=int, nargs=2, metavar=("N1", "N2"),
                    help="count instructions per step instead (runs of N1 and N2 steps); "
                    "writes results/engine_instructions.*")
    ap.add_argument("--mpi", action="store_true",
                    help="also the LAMMPS deck on 2 MPI ranks (both cores: an idle machine only)")
    ap.add_argument("--variants", nargs="+", help="with --callgrind: only these variants")
    ap.add_argument("--scenes", nargs="+", default=["main"], choices=list(SCENES),
                    help="with --callgrind: these scenes (results merged into the file's)")
    ap.add_argument("--work", type=Path, help="keep piles and runs here (default: a tmp dir)")
    args = ap.parse_args(argv)
    out = output_dir(args)
    spec = SMOKE_SCENES if args.smoke else SCENES
    args.steps = args.steps or (SMOKE_STEPS if args.smoke else 100_000)
    args.repeats = args.repeats or (SMOKE_REPEATS if args.smoke else 3)
    if args.smoke and not has_revision(args.before):
        # a shallow clone: the smoke run checks the code path, any templates will do
        print(f"smoke: revision {args.before} not in this clone; 'before' is HEAD", flush=True)
        args.before = "HEAD"
    with tempfile.TemporaryDirectory() as tmp:
        work = args.work or Path(tmp)
        templates = {"now": ROOT / "templates",
                     "before": _templates_at(args.before, work / "before")}
        if args.callgrind:
            cg = merge_instructions(callgrind(work, tuple(args.callgrind), templates,
                                              args.variants,
                                              {k: spec[k] for k in args.scenes}), out)
            write_results("engine_instructions", cg, instructions_markdown(cg, args),
                          {"steps": args.callgrind, "before": args.before}, out=out)
            print(instructions_markdown(cg, args))
            return 0
        runs = measure(all_jobs(work, args.steps, templates, spec, mpi=args.mpi),
                       args.repeats, work / "runs")
        agreement = series_agreement(work / "runs")
    table = summarise(runs)
    md = markdown(table, args.steps, args.repeats, args.before, agreement, out)
    write_results("engine", table, md, {"steps": args.steps, "repeats": args.repeats,
                                        "before": args.before, "series_agreement": agreement,
                                        "runs": runs.to_dict("records")}, out=out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
