"""What LAMMPS's own speed options do to the main scene's vibrate stage (issue 21, items 1-2).

The workload is the default profile's: the main scene (W = 16, N = 800) packed and relaxed
by the project's stages (bench.common.relaxed_pile: decks.stages.pack and relax, 5e5 steps
at dt = 1e-6 s as config.yaml), vibrated at Γ = 3, f = 10 Hz by the project's rendered
vibrate deck (templates/ as they are, through bench.engine.render_vibrate) for
``warm_periods`` periods; every variant then starts from that run's ``final.restart`` (a
whole period: the plate is at rest at y = 0, where the deck's ``wiggle`` starts again) and
runs ``periods`` whole periods of the vibrated steady state, landings and flights alike.
At dt = 1e-6 s (the default profile's) every variant runs; at 2e-6 s (``--dts``) a subset,
from a warm-up of its own at that dt.

Variants, each an edit of the rendered deck (bench.engine's commands / substitute):

- **OPENMP** ``package omp 1`` + ``suffix omp`` before ``read_restart`` (one thread): the
  wheel has ``gran/hooke/history/omp``, ``nve/sphere/omp``, ``gravity/omp``; not
  ``wall/gran/omp`` (checked in ``lmp -h`` and in the log's resolved styles); and
  **OPENMP for the pair only** (``suffix off`` after ``read_restart``: the restart's pair
  style and the neighbour builds threaded, the fixes plain);
- **neighbour lists** at the pile's density: the skin (the deck's 0.2 mean radii, ½×,
  2×), ``neigh_modify every 10`` (check yes), ``neigh_modify binsize`` = the neighbour
  cutoff (2× the default half cutoff);
- **sorting**: ``atom_modify sort 0 0.0`` (off), ``sort 1000`` with bins of the
  neighbour cutoff (2× the default);
- **combined**: every option (not the full OPENMP suffix, which changes the model) that
  was faster in every round, together (measured after the others, alternating with the
  deck), where there are two or more.

Options that are no speed lever for one rank, or invalid with granular styles, run once
over 0.2 T as **checks** (errors, warnings, resolved styles, whether the restart's contact
histories were read back, identity to the deck): ``suffix opt`` (the wheel has no OPT
granular style), ``comm_modify vel no`` (granular pair styles need ghost velocities),
``comm_modify cutoff`` ½× and 2× the neighbour cutoff, ``newton off``, ``neighbor nsq``
and ``multi``; and the OPENMP styles' own numerics, apart from the restart: the deck,
``omp`` and ``omp pair`` from one state without contact histories (a data file of the warm
restart through the relax template, 0 steps: one restart written by the plain styles, one
by the OPENMP styles), and the plain deck without ``disc`` against ``omp``.

Timing: each round runs every variant once (the order reversed every other round, so that
a drift in the machine's load affects all alike); per round, the deck's loop time over the
variant's (> 1: the variant is faster); the table gives the median over rounds and the
range. The 1-minute load average is recorded before every run. Series: every variant's
``fix series`` (U, p, com_y, ... : granwave.formats.SERIES_COLUMNS) is written with
``%.17g`` instead of the deck's ``%.10g`` (in the deck row too: what is compared is then
the engine's doubles); over the first 0.2 T they are compared bit for bit with the deck's;
over the whole window, mean U and mean p against the deck's, within 2 standard errors of
the difference (standard errors from the per-period means). Writes
results/engine_options.{csv,json,md}.

    .venv/bin/python bench/engine_options.py            # about 12 min on one loaded core
    .venv/bin/python bench/engine_options.py --dts 1e-6 --rounds 5
    .venv/bin/python bench/engine_options.py --reanalyse   # the timed runs again, new checks
    .venv/bin/python bench/engine_options.py --report      # the report again, no engine
    .venv/bin/python bench/engine_options.py --smoke --out DIR   # 30 disks, seconds
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import (  # noqa: E402
    bench_parser,
    output_dir,
    relaxed_pile,
    runs_dir,
    scene_config,
    write_results,
)
from bench.engine import (  # noqa: E402
    TO_DATA,
    commands,
    launch,
    render_vibrate,
    run_deck,
    substitute,
)
from decks import stages  # noqa: E402
from decks.engine import engine_command, engine_env, mpi_session  # noqa: E402
from decks.render import render  # noqa: E402
from granwave import engines  # noqa: E402
from granwave.formats import SERIES_COLUMNS  # noqa: E402
from granwave.plan import Point, relax_params, vibrate_params  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
NAME = "engine_options"
GAMMA, F = 3.0, 10.0
#: The first window compared bit for bit (periods): before chaos amplifies rounding.
IDENTICAL_PERIODS = 0.2
#: A variant is "faster" when its speed-up is at least this in the median of both the
#: loop and the CPU time and above 1 in every round (the combination takes those; "slower"
#: likewise): on the loaded development machine the rounds' ratios scatter by about
#: ±10 %, the median of 3 by about half that.
FASTER = 1.05
#: A typical relative difference of the series below this is rounding (the order of a
#: sum), above it a change of the computation.
ROUNDING = 1e-9


@dataclass(frozen=True)
class Sizes:
    """The measurement's sizes; the defaults are the full run's."""

    #: config.yaml's main system
    system: dict[str, float] = field(default_factory=lambda: {"W": 16.0, "N": 800})
    #: config.yaml's relax.steps (at its dt, 1e-6 s: accuracy 0.01)
    relax_steps: int = 500_000
    relax_dt: float = 1e-6
    #: vibrated periods before the restart every variant starts from
    warm_periods: int = 4
    #: periods each variant runs
    periods: int = 2
    rounds: int = 3
    dts: tuple[float, ...] = (1e-6, 2e-6)


SMOKE = Sizes(system={"W": 2.0, "N": 30}, relax_steps=300_000, warm_periods=1, rounds=1)

#: The timed variants at the first dt, and (``SUBSET``) at the others.
TIMED = ("deck", "omp", "omp pair", "skin 0.5x", "skin 2x", "neigh every 10",
         "neigh binsize 2x", "sort off", "sort bin 2x")
SUBSET = ("deck", "omp", "omp pair", "skin 0.5x", "skin 2x")
#: The options combined when each is faster in every round (not "omp": it changes the
#: model, see the checks).
COMBINABLE = ("omp pair", "skin 0.5x", "skin 2x", "neigh every 10", "neigh binsize 2x",
              "sort off", "sort bin 2x")
CHECKS = ("omp", "omp pair", "opt", "comm vel no", "comm cutoff 0.5x", "comm cutoff 2x",
          "newton off", "neighbor nsq", "neighbor multi")


# ---------------------------------------------------------------- configs and decks


def config(dt: float, periods: float, sizes: Sizes = Sizes()) -> dict[str, Any]:
    """The main scene's config at timestep ``dt``, ``periods`` periods a run."""
    return scene_config({**sizes.system, "Gamma": [GAMMA], "f": [F]}, timestep=dt,
                        relax={"steps": sizes.relax_steps}, vibrate={"periods": periods})


def params_at(dt: float, periods: float, sizes: Sizes) -> dict[str, Any]:
    return vibrate_params(config(dt, periods, sizes), Point("bench", 1, GAMMA, F))


def project_deck(params: dict[str, Any], restart: Path) -> str:
    """The rendered vibrate deck, its series written at full precision."""
    deck = render_vibrate(ROOT / "templates", params, restart)
    return substitute(deck, 'format " %.10g"', 'format " %.17g"')


def _first_word(command: str) -> str:
    words = command.split()
    return words[0] if words else ""


def replace_command(deck: str, word: str, new: str) -> str:
    """``deck`` with its one command starting with ``word`` replaced by ``new``."""
    cmds = commands(deck)
    hits = [i for i, c in enumerate(cmds) if _first_word(c) == word]
    if len(hits) != 1:
        raise ValueError(f"deck has {len(hits)} commands {word!r}, not one")
    cmds[hits[0]] = new.rstrip("\n") + "\n"
    return "".join(cmds)


def edit_command(deck: str, word: str, edit: Callable[[str], str]) -> str:
    """``deck`` with its one command starting with ``word`` passed through ``edit``
    (edits of one command compose: "every 10" and "binsize" both on neigh_modify)."""
    cmds = commands(deck)
    hits = [i for i, c in enumerate(cmds) if _first_word(c) == word]
    if len(hits) != 1:
        raise ValueError(f"deck has {len(hits)} commands {word!r}, not one")
    cmds[hits[0]] = edit(cmds[hits[0]].rstrip("\n")) + "\n"
    return "".join(cmds)


def _insert(deck: str, word: str, text: str, offset: int) -> str:
    """``deck`` with ``text`` at ``offset`` from its first command starting with ``word``."""
    cmds = commands(deck)
    hits = [i for i, c in enumerate(cmds) if _first_word(c) == word]
    if not hits:
        raise ValueError(f"deck has no command {word!r}")
    cmds.insert(hits[0] + offset, text.rstrip("\n") + "\n")
    return "".join(cmds)


def insert_after(deck: str, word: str, text: str) -> str:
    """``deck`` with ``text`` after its first command starting with ``word``."""
    return _insert(deck, word, text, 1)


def insert_before(deck: str, word: str, text: str) -> str:
    """``deck`` with ``text`` before its first command starting with ``word``."""
    return _insert(deck, word, text, 0)


@dataclass(frozen=True)
class Geometry:
    """The deck's neighbour settings, as the engine reports them (a zero-step run)."""

    skin: float
    cutoff: float   # master list distance cutoff: pair cutoff + skin
    binsize: float  # neighbour bins (the default: half the cutoff)


#: One edit of a deck: what it does, as a function of the deck and its geometry.
Edit = Callable[[str, Geometry], str]


def _omp_before(deck: str, word: str) -> str:
    """``deck`` with OPENMP on one thread from the command ``word`` on."""
    return insert_before(deck, word, "package         omp 1\nsuffix          omp")


def _omp(deck: str, g: Geometry) -> str:
    return _omp_before(deck, "read_restart")


def _omp_pair(deck: str, g: Geometry) -> str:
    """OPENMP for the restart's pair style (and the neighbour builds) only: ``suffix off``
    after ``read_restart`` keeps the fixes plain (nve/sphere/omp ignores ``disc``)."""
    return insert_after(_omp(deck, g), "read_restart", "suffix          off")


def _skin(factor: float) -> Edit:
    return lambda deck, g: replace_command(deck, "neighbor", f"neighbor        "
                                           f"{factor * g.skin:.6g} bin")


def _after_comm(line: str) -> Edit:
    return lambda deck, g: insert_after(deck, "comm_modify", line)


EDITS: dict[str, Edit] = {
    "omp": _omp,
    "omp pair": _omp_pair,
    "skin 0.5x": _skin(0.5),
    "skin 2x": _skin(2.0),
    "neigh every 10": lambda d, g: edit_command(
        d, "neigh_modify", lambda c: substitute(c, " every 1 ", " every 10 ")),
    "neigh binsize 2x": lambda d, g: edit_command(
        d, "neigh_modify", lambda c: f"{c} binsize {g.cutoff:.6g}"),
    "sort off": _after_comm("atom_modify     sort 0 0.0"),
    "sort bin 2x": lambda d, g: insert_after(
        d, "comm_modify", f"atom_modify     sort 1000 {g.cutoff:.6g}"),
    # checks
    "opt": lambda d, g: insert_before(d, "read_restart", "suffix          opt"),
    "comm vel no": lambda d, g: replace_command(d, "comm_modify", "comm_modify     vel no"),
    "comm cutoff 0.5x": lambda d, g: replace_command(
        d, "comm_modify", f"comm_modify     vel yes cutoff {0.5 * g.cutoff:.6g}"),
    "comm cutoff 2x": lambda d, g: replace_command(
        d, "comm_modify", f"comm_modify     vel yes cutoff {2.0 * g.cutoff:.6g}"),
    # newton pair off, newton bond as the restart has it (on): the bond setting cannot
    # change once the box exists
    "newton off": _after_comm("newton          off on"),
    "neighbor nsq": lambda d, g: replace_command(d, "neighbor", f"neighbor        "
                                                 f"{g.skin:.6g} nsq"),
    "neighbor multi": lambda d, g: replace_command(d, "neighbor", f"neighbor        "
                                                   f"{g.skin:.6g} multi"),
}

#: What each variant is, for the tables.
DESCRIBE = {
    "deck": "the rendered vibrate deck (series at %.17g)",
    "omp": "package omp 1 + suffix omp (one thread)",
    "omp pair": "package omp 1 + suffix omp for read_restart only (the pair style, the "
    "neighbour builds), suffix off after it",
    "opt": "suffix opt",
    "skin 0.5x": "neighbor skin ½× the deck's",
    "skin 2x": "neighbor skin 2× the deck's",
    "neigh every 10": "neigh_modify delay 0 every 10 check yes",
    "neigh binsize 2x": "neigh_modify binsize = neighbour cutoff (default ½ cutoff)",
    "sort off": "atom_modify sort 0 0.0",
    "sort bin 2x": "atom_modify sort 1000 <neighbour cutoff> (default ½ cutoff)",
    "comm vel no": "comm_modify vel no",
    "comm cutoff 0.5x": "comm_modify cutoff ½× neighbour cutoff",
    "comm cutoff 2x": "comm_modify cutoff 2× neighbour cutoff",
    "newton off": "newton off on (pair off, after read_restart)",
    "neighbor nsq": "neighbor <skin> nsq",
    "neighbor multi": "neighbor <skin> multi",
    "deck, history-free start": "the deck from the warm state without contact histories",
    "omp, history-free start": "omp from the same state (reference: the row 'deck, "
    "history-free start')",
    "omp pair, history-free start": "omp pair from the same state (reference: 'deck, "
    "history-free start')",
    "deck without disc, history-free start": "the deck with `fix nve/sphere` without "
    "`disc` (I = 2/5 m a², spheres) from the plain state (reference: 'omp, history-free "
    "start')",
}


def edited(deck: str, names: Sequence[str], geometry: Geometry) -> str:
    for name in names:
        if name != "deck":
            deck = EDITS[name](deck, geometry)
    return deck


def parts(variant: str) -> list[str]:
    """The edits of a (possibly combined, "a + b") variant."""
    return [p.strip() for p in variant.split("+")]


# ---------------------------------------------------------------- engine runs and logs


def lmp_styles() -> dict[str, set[str]]:
    """The wheel's styles from ``lmp -h``: {"pair": {...}, "fix": {...}, ...}."""
    cmd, env = engine_command("lammps", 1), engine_env("lammps")
    with mpi_session(env) as env:
        text = subprocess.run([*cmd, "-h"], capture_output=True, text=True, check=True,
                              env=env).stdout
    out: dict[str, set[str]] = {}
    kind = None
    for line in text.splitlines():
        m = re.match(r"\* (\w+) styles", line, re.I)
        if m:
            kind = m.group(1).lower()
            out[kind] = set()
        elif line.startswith("*"):
            kind = None
        elif kind:
            out[kind].update(line.split())
    return out


def deck_styles(deck: str) -> dict[str, list[str]]:
    """The pair, fix and compute styles a vibrate deck uses (the pair from the restart)."""
    fixes, computes = [], []
    for c in commands(deck):
        w = c.split()
        if len(w) >= 4 and w[0] == "fix":
            fixes.append(w[3])
        elif len(w) >= 4 and w[0] == "compute":
            computes.append(w[3])
    return {"pair": ["gran/hooke/history"], "fix": sorted(set(fixes)),
            "compute": sorted(set(computes))}


def accelerated(deck: str, styles: dict[str, set[str]]) -> list[dict[str, Any]]:
    """Per style of the deck: whether the wheel has its /omp and /opt variant."""
    rows = []
    for kind, names in deck_styles(deck).items():
        have = styles.get(f"{kind}", set())
        for name in names:
            rows.append({"kind": kind, "style": name, "omp": f"{name}/omp" in have,
                         "opt": f"{name}/opt" in have})
    return rows


_NUM = r"([-+0-9.eE]+)"


def neighbour_info(log: str) -> dict[str, Any]:
    """The engine's neighbour settings and counts from a LAMMPS log."""
    def grab(pattern: str) -> float:
        m = re.search(pattern, log)
        return float(m.group(1)) if m else math.nan

    pair = re.search(r"^\s*\(1\) pair (\S+),", log, re.M)
    return {"cutoff": grab(r"master list distance cutoff = " + _NUM),
            "ghost_cutoff": grab(r"ghost atom cutoff = " + _NUM),
            "binsize": grab(r"binsize = " + _NUM),
            "builds": grab(r"Neighbor list builds = (\d+)"),
            "dangerous": grab(r"Dangerous builds = (\d+)"),
            "pair_style": pair.group(1) if pair else "",
            # the contacts' shear histories of the restart were read back (LAMMPS drops
            # the per-atom info of a restart's fix whose style the deck does not create)
            "history_restored": "Unused restart file peratom fix info" not in log}


#: The sections of LAMMPS's loop-time breakdown.
SECTIONS = ("Pair", "Neigh", "Comm", "Output", "Modify", "Other")


def sections(log: str) -> dict[str, float]:
    """Seconds per section of the last run's "MPI task timing breakdown" (Modify: every
    fix, OPENMP's force reduction included; Other: the rest, the integrator's loop)."""
    out = {}
    for name in SECTIONS:
        rows = re.findall(rf"^{name}\s*\|([^\n]*)$", log, re.M)
        if rows:
            cells = [c.strip() for c in rows[-1].split("|")]
            out[name] = float(cells[1]) if cells[1] else math.nan
    return out


def geometry(params: dict[str, Any], restart: Path, work: Path) -> Geometry:
    """The deck's skin, neighbour cutoff and bins, read from a zero-step run."""
    deck = replace_command(project_deck(params, restart), "run", "run             0")
    run_deck(deck, "lammps", "stage", work, runs=False)
    info = neighbour_info((work / "log").read_text(errors="replace"))
    return Geometry(skin=stages.deck_context(params)["skin"], cutoff=info["cutoff"],
                    binsize=info["binsize"])


def timed_run(deck: str, workdir: Path) -> dict[str, Any]:
    """One timed run: run_deck's times, the neighbour counts and the load before."""
    load = os.getloadavg()[0]
    r = run_deck(deck, "lammps", "stage", workdir)
    info = neighbour_info((workdir / "log").read_text(errors="replace"))
    return {**r, "load1": load, "load1_after": os.getloadavg()[0],
            "builds": info["builds"], "dangerous": info["dangerous"],
            "pair_style": info["pair_style"], "history_restored": info["history_restored"]}


def check_run(deck: str, workdir: Path) -> dict[str, Any]:
    """A run that may fail: its status, ERROR and WARNING lines, resolved styles."""
    shutil.rmtree(workdir, ignore_errors=True)
    workdir.mkdir(parents=True)
    deck = insert_before(deck, "thermo_style", "info            fixes out log")
    (workdir / "in.deck").write_text(deck)
    cmd, env = launch("lammps", "stage")
    with mpi_session(env) as env:
        proc = subprocess.run([*cmd, "-in", "in.deck", "-log", "log", "-screen", "none"],
                              cwd=workdir, capture_output=True, text=True, check=False,
                              env=env)
    log = (workdir / "log").read_text(errors="replace") if (workdir / "log").exists() else ""
    errors = [ln.strip() for ln in log.splitlines() if ln.startswith("ERROR")]
    warnings = sorted({ln.strip() for ln in log.splitlines() if ln.startswith("WARNING")})
    fixes = re.findall(r"Fix\[\s*\d+\]:\s+([^,\s]+),\s+style = ([^,\s]+)", log)
    info = neighbour_info(log)
    return {"returncode": proc.returncode, "ok": proc.returncode == 0 and not errors,
            "error": errors[0] if errors else (proc.stderr.strip()[-300:]
                                               if proc.returncode else ""),
            "warnings": " | ".join(warnings), "pair_style": info["pair_style"],
            "ghost_cutoff": info["ghost_cutoff"],
            "history_restored": info["history_restored"] if log else None,
            "fix_styles": ", ".join(f"{i}={s}" for i, s in fixes)}


# ---------------------------------------------------------------- series


def read_series(path: Path) -> np.ndarray:
    table = np.loadtxt(path, ndmin=2)
    if table.shape[1] != len(SERIES_COLUMNS):
        raise ValueError(f"{path}: {table.shape[1]} columns, expected {len(SERIES_COLUMNS)}")
    return table


#: The first part of that window (periods) in which a difference is classed as rounding
#: or not (see :func:`identity`).
EARLY_PERIODS = 0.02

#: The series the identity's largest difference is taken over (U, p, com_y: the issue's;
#: ke and erot: what a change of the rotational model shows first).
MAIN_COLUMNS = ("U", "p", "com_y", "ke", "erot")


def identity(deck: np.ndarray, other: np.ndarray, window: float,
             scale_from: np.ndarray | None = None) -> dict[str, Any]:
    """Bit identity of two series over t < ``window`` (s): whether, where it ends, the
    columns that differ and the largest difference of :data:`MAIN_COLUMNS` relative to
    each one's largest value in ``scale_from`` (default ``deck``: the whole run)."""
    t = SERIES_COLUMNS.index("t")
    n = int(np.searchsorted(deck[:, t], window, side="left"))
    n = min(n, len(deck), len(other))
    a, b = deck[:n], other[:n]
    same = a == b
    identical = bool(n > 0 and same.all())
    rows = np.flatnonzero(~same.all(axis=1))
    first = float(a[rows[0], t]) if len(rows) else math.nan
    cols = [SERIES_COLUMNS[j] for j in np.flatnonzero(~same.all(axis=0))]
    # the largest difference in MAIN_COLUMNS, relative to the column's largest value over
    # the whole reference run (p is rounding noise in a flight: its scale is a landing's;
    # Vy and com_x hover about 0: relative to what?)
    idx = [SERIES_COLUMNS.index(c) for c in MAIN_COLUMNS]
    ref = deck if scale_from is None else scale_from
    scale = np.maximum(np.abs(ref[:, idx]).max(axis=0), 1e-300)
    per_row = (np.abs(a[:, idx] - b[:, idx]) / scale).max(axis=1)
    rel = float(per_row.max()) if n else math.nan
    # the early difference: a rounding difference grows from the last bit and, once large
    # enough to flip a discrete event (a contact made one step earlier), jumps; a change
    # of the computation shows from the start
    early_rows = a[:, t] < EARLY_PERIODS / F
    early = float(per_row[early_rows].max()) if early_rows.any() else math.nan
    return {"rows_compared": n, "identical": identical, "first_diff_t": first,
            "diff_columns": " ".join(cols), "max_rel_diff": rel, "early_rel_diff": early}



def parting_time(deck: np.ndarray, other: np.ndarray, tol: float = 0.01) -> float:
    """The first time U of ``other`` differs from the deck's by more than ``tol`` of the
    deck's largest U (NaN: never, in the window)."""
    t, u = SERIES_COLUMNS.index("t"), SERIES_COLUMNS.index("U")
    n = min(len(deck), len(other))
    bad = np.flatnonzero(np.abs(deck[:n, u] - other[:n, u]) > tol * np.abs(deck[:n, u]).max())
    return float(deck[bad[0], t]) if len(bad) else math.nan


def window_means(series: np.ndarray, period: float, periods: int) -> dict[str, float]:
    """Mean U and mean p over the run, and their standard errors from per-period means."""
    t = series[:, SERIES_COLUMNS.index("t")]
    out = {}
    for col in ("U", "p"):
        x = series[:, SERIES_COLUMNS.index(col)]
        blocks = [x[(t >= k * period) & (t < (k + 1) * period)] for k in range(periods)]
        means = np.array([b.mean() for b in blocks if len(b)])
        out[f"mean_{col}"] = float(x[t < periods * period].mean())
        out[f"se_{col}"] = (float(means.std(ddof=1) / np.sqrt(len(means)))
                            if len(means) > 1 else math.nan)
    return out


# ---------------------------------------------------------------- the measurement


@dataclass
class Setup:
    """One timestep's decks: the warm restart, the params and the geometry."""

    dt: float
    params: dict[str, Any]
    restart: Path
    geometry: Geometry
    base: str = ""

    def deck(self, variant: str) -> str:
        return edited(self.base, parts(variant), self.geometry)


def setup(dt: float, sizes: Sizes, work: Path) -> Setup:
    """The relaxed pile (shared), warm-up at ``dt``, the geometry of the deck."""
    pile_cfg = config(sizes.relax_dt, sizes.periods, sizes)
    pile = relaxed_pile(pile_cfg, work / "pile")
    tag = f"dt{dt:g}"
    warm_dir = work / f"warm_{tag}"
    warm = warm_dir / "final.restart"
    if not warm.exists():
        t0 = time.perf_counter()
        r = run_deck(project_deck(params_at(dt, sizes.warm_periods, sizes), pile),
                     "lammps", "stage", warm_dir)
        print(f"warm-up {tag}: {sizes.warm_periods} periods, loop {r['loop_s']:.1f} s "
              f"({time.perf_counter() - t0:.1f} s)", flush=True)
    params = params_at(dt, sizes.periods, sizes)
    s = Setup(dt, params, warm, geometry(params, warm, work / f"geometry_{tag}"))
    s.base = project_deck(params, warm)
    for name in TIMED + CHECKS:  # every edit applies (a deck change that breaks one fails)
        s.deck(name)
    return s


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.]+", "_", text).strip("_")


def measure(s: Setup, names: Sequence[str], rounds: int, work: Path,
            label: str = "") -> list[dict[str, Any]]:
    """Every variant of ``names`` once per round (order reversed every other round)."""
    rows = []
    for rnd in range(rounds):
        order = list(names) if rnd % 2 == 0 else list(reversed(names))
        for name in order:
            wd = work / f"dt{s.dt:g}" / f"{label}{slug(name)}_r{rnd}"
            r = timed_run(s.deck(name), wd)
            rows.append({"dt": s.dt, "variant": name, "round": rnd,
                         "phase": label.rstrip("_") or "main", "dir": str(wd), **r})
            print(f"dt {s.dt:g} r{rnd} {name:38s} loop {r['loop_s']:7.2f} s  cpu "
                  f"{r['cpu_s']:7.2f} s  {r['steps'] / r['loop_s']:8.0f} steps/s  "
                  f"load {r['load1']:.2f}", flush=True)
    return rows


def history_free(s: Setup, sizes: Sizes, work: Path) -> Path:
    """The warm state without contact shear histories, as a restart: the relax template
    run for 0 steps on a data file of the warm restart (positions, velocities, spins exact;
    masses recomputed as the relaxation computed them; histories all zero, so that a deck
    that drops them, as ``omp`` does, starts from the same state as one that reads them)."""
    data = work / "warm.data"
    run_deck(TO_DATA.format(restart=s.restart.resolve(), data=data.resolve()), "lammps",
             "stage", work / "to_data", runs=False)
    rparams = relax_params(config(s.dt, sizes.periods, sizes), "bench", 1)
    rparams["relax"] = {**rparams["relax"], "steps": 0}
    deck = render(engines.engine("lammps").template("relax"), {
        **stages.deck_context(rparams), "data_file": str(data.resolve()),
        "restart_file": "zero.restart"})
    run_deck(deck, "lammps", "stage", work / "zero", runs=False)
    return work / "zero" / "zero.restart"


def _check(s: Setup, name: str, deck: str, ref: np.ndarray | None, work: Path,
           scale_from: np.ndarray | None = None) -> tuple[dict[str, Any], np.ndarray | None]:
    """One check run of ``deck`` over 0.2 T, compared with ``ref`` (differences relative
    to ``scale_from``'s largest values); (row, its series)."""
    period = 1.0 / F
    steps = round(IDENTICAL_PERIODS * s.params["steps_per_period"])
    wd = work / f"dt{s.dt:g}" / f"check_{slug(name)}"
    r = check_run(replace_command(deck, "run", f"run             {steps}"), wd)
    path = wd / "series.txt"
    series = read_series(path) if r["ok"] and path.exists() else None
    same: dict[str, Any] = {"identical": None, "first_diff_t": math.nan,
                            "diff_columns": "", "max_rel_diff": math.nan,
                            "early_rel_diff": math.nan}
    if series is not None and ref is not None:
        same = identity(ref, series, IDENTICAL_PERIODS * period, scale_from)
    print(f"check {name:26s} ok {r['ok']!s:5s} identical {same['identical']!s:5s} "
          f"history {r['history_restored']!s:5s} pair {r['pair_style']} {r['error'][:80]}",
          flush=True)
    return {"dt": s.dt, "check": name, "what": DESCRIBE[name], **r, **same}, series


def checks(s: Setup, ref: np.ndarray, sizes: Sizes, work: Path) -> list[dict[str, Any]]:
    """The checks of :data:`CHECKS` over the first 0.2 T against the deck's run
    (``ref``), and OPENMP against the deck from a start without contact histories."""
    rows = [_check(s, name, s.deck(name), ref, work)[0] for name in ("deck", *CHECKS)]
    zero = history_free(s, sizes, work / f"dt{s.dt:g}" / "history_free")
    plain_deck = project_deck(s.params, zero)
    plain, plain_series = _check(s, "deck, history-free start", plain_deck, None, work)
    omp, omp_series = _check(s, "omp, history-free start",
                             EDITS["omp"](plain_deck, s.geometry), plain_series, work, ref)
    pair, _ = _check(s, "omp pair, history-free start",
                     EDITS["omp pair"](plain_deck, s.geometry), plain_series, work, ref)
    sphere, _ = _check(s, "deck without disc, history-free start",
                       substitute(plain_deck, "nve/sphere disc", "nve/sphere"), omp_series,
                       work, ref)
    return [*rows, plain, omp, pair, sphere]


def combined(table: pd.DataFrame) -> str | None:
    """Every option of :data:`COMBINABLE` faster in every round at the first dt (None:
    fewer than two)."""
    first = table[table["dt"] == table["dt"].min()].set_index("variant")
    good = [n for n in COMBINABLE if n in first.index
            and first.loc[n, "speedup"] >= FASTER and first.loc[n, "speedup_min"] > 1.0]
    # one skin and one sort at most: the faster of each
    for group in ("skin", "sort"):
        alike = [n for n in good if n.startswith(group)]
        if len(alike) > 1:
            best = max(alike, key=lambda n: first.loc[n, "speedup"])
            good = [n for n in good if not n.startswith(group) or n == best]
    return " + ".join(good) if len(good) > 1 else None


def summarise(runs: pd.DataFrame, sizes: Sizes) -> pd.DataFrame:
    """One row per (dt, phase, variant): times, speed-up over the same round's deck,
    series agreement with the deck."""
    period = 1.0 / F
    rows = []
    for (dt, phase), sub in runs.groupby(["dt", "phase"], sort=False):
        deck_runs = sub[sub["variant"] == "deck"].set_index("round")
        ref = read_series(Path(deck_runs.iloc[0]["dir"]) / "series.txt")
        ref_means = window_means(ref, period, sizes.periods)
        for variant, v in sub.groupby("variant", sort=False):
            v = v.set_index("round")
            speed = deck_runs["loop_s"] / v["loop_s"]
            cpu_speed = deck_runs["cpu_s"] / v["cpu_s"]
            series = [read_series(Path(d) / "series.txt") for d in v["dir"]]
            split = pd.DataFrame([sections((Path(d) / "log").read_text(errors="replace"))
                                  for d in v["dir"]], index=v.index)
            same = identity(ref, series[0], IDENTICAL_PERIODS * period)
            means = window_means(series[0], period, sizes.periods)
            row = {
                "dt": dt, "phase": phase, "variant": variant,
                "what": " + ".join(DESCRIBE[p] for p in parts(variant)),
                "rounds": len(v), "steps": int(v["steps"].iloc[0]),
                "loop_s": float(v["loop_s"].median()),
                "loop_spread": float((v["loop_s"].max() - v["loop_s"].min())
                                     / v["loop_s"].median()),
                "steps_per_s": float((v["steps"] / v["loop_s"]).median()),
                "cpu_s": float(v["cpu_s"].median()),
                "speedup": float(speed.median()), "speedup_min": float(speed.min()),
                "speedup_max": float(speed.max()),
                "cpu_speedup": float(cpu_speed.median()),
                "cpu_speedup_min": float(cpu_speed.min()),
                "cpu_speedup_max": float(cpu_speed.max()),
                **{f"{k.lower()}_s": float(split[k].median()) for k in SECTIONS},
                **{f"{k.lower()}_share": float((split[k] / v["loop_s"]).median())
                   for k in SECTIONS},
                "builds": float(v["builds"].median()),
                "dangerous": float(v["dangerous"].max()),
                "pair_style": v["pair_style"].iloc[0],
                "history_restored": bool(v["history_restored"].all()),
                "load1_median": float(v["load1"].median()),
                "reproducible": all(np.array_equal(series[0], s) for s in series[1:]),
                **{f"{k}_0p2T": val for k, val in same.items()},
                "parting_t": parting_time(ref, series[0]),
                **means,
            }
            for col in ("U", "p"):
                diff = means[f"mean_{col}"] - ref_means[f"mean_{col}"]
                sigma = math.hypot(means[f"se_{col}"], ref_means[f"se_{col}"])
                row[f"d_mean_{col}_rel"] = diff / ref_means[f"mean_{col}"]
                row[f"d_mean_{col}_sigma"] = diff / sigma if sigma > 0 else (
                    0.0 if diff == 0 else math.inf)
            row["means_agree"] = bool(same["identical"] or (
                abs(row["d_mean_U_sigma"]) <= 2 and abs(row["d_mean_p_sigma"]) <= 2))
            rows.append(row)
    return pd.DataFrame(rows)


# ---------------------------------------------------------------- the report


def _agreement(r: pd.Series) -> str:
    if r["identical_0p2T"]:
        return "bit-identical"
    first = r["first_diff_t_0p2T"] / (1.0 / F)
    return (f"from {first:.4f} T ({r['diff_columns_0p2T']}); {r['early_rel_diff_0p2T']:.0e}"
            f" by {EARLY_PERIODS:g} T, {r['max_rel_diff_0p2T']:.0e} by 0.2 T")


def _names(rows: pd.DataFrame, fmt: Callable[[pd.Series], str]) -> str:
    return ", ".join(fmt(r) for _, r in rows.iterrows()) or "none"


def _speed(r: pd.Series) -> str:
    return (f"`{r['variant']}` ×{r['speedup']:.3f} ({r['speedup_min']:.3f}–"
            f"{r['speedup_max']:.3f}; CPU ×{r['cpu_speedup']:.3f})")


def verdicts(table: pd.DataFrame) -> pd.Series:
    """Per row: "faster" (by :data:`FASTER` in the median of both the loop and the CPU
    time, and in every round), "slower" (likewise), else "within the noise"."""
    fast = ((table["speedup"] >= FASTER) & (table["cpu_speedup"] >= FASTER)
            & (table["speedup_min"] > 1.0) & (table["cpu_speedup_min"] > 1.0))
    slow = ((table["speedup"] <= 1 / FASTER) & (table["cpu_speedup"] <= 1 / FASTER)
            & (table["speedup_max"] < 1.0) & (table["cpu_speedup_max"] < 1.0))
    return pd.Series(np.where(fast, "faster", np.where(slow, "slower", "within the noise")),
                     index=table.index)


def _conclusion(table: pd.DataFrame, checks: pd.DataFrame) -> list[str]:
    """What is worth making the default, what changes the numbers (from the tables)."""
    table = table.assign(verdict=verdicts(table))
    deck = table[(table["variant"] == "deck") & (table["phase"] == "main")].iloc[0]
    lines = []
    model = {"omp"} if _omp_changes_model(checks) else set()
    for dt, sub in table.groupby("dt", sort=False):
        sub = sub[sub["variant"] != "deck"]
        lines.append(
            f"- dt = {dt:g} s: faster (loop and CPU, median ≥ {FASTER - 1:.0%} and every "
            f"round): {_names(sub[sub['verdict'] == 'faster'], _speed)}. Slower: "
            f"{_names(sub[sub['verdict'] == 'slower'], _speed)}. Within the noise: "
            f"{_names(sub[sub['verdict'] == 'within the noise'], _speed)}.")
    first = table[table["dt"] == table["dt"].min()]
    worth = first[(first["verdict"] == "faster") & first["means_agree"].astype(bool)
                  & ~first["variant"].isin(model)]
    rows = first[first["phase"] == "main"].set_index("variant")

    def share(variant: str) -> str:
        if variant not in rows.index:
            return ""
        r = rows.loc[variant]
        return (f" (`{variant}`: builds {deck['builds']:.0f} → {r['builds']:.0f}, "
                f"neighbour share {deck['neigh_share']:.1%} → {r['neigh_share']:.1%}, pair "
                f"share {deck['pair_share']:.1%} → {r['pair_share']:.1%})")

    omp_cost = ""
    if "omp pair" in rows.index:
        r = rows.loc["omp pair"]
        omp_cost = (f": `omp pair`'s pair loop {r['pair_s']:.2f} s against the deck's "
                    f"{deck['pair_s']:.2f} s, its fixes (Modify, where OPENMP's per-step "
                    f"force reduction is counted) {r['modify_s']:.2f} s against "
                    f"{deck['modify_s']:.2f} s, medians over rounds")
    intro = ("- Worth making the default: " + _names(worth, _speed) + "." if len(worth)
             else "- **None of the options is worth making the default.**")
    lines.append(
        f"{intro} In the deck's own loop (dt = {deck['dt']:g} s) the pair style takes "
        f"{deck['pair_share']:.0%}, the fixes (Modify: the plate wall/gran, nve/sphere, "
        f"gravity, enforce2d, the guard, the series) {deck['modify_share']:.0%}, output "
        f"{deck['output_share']:.0%}, the neighbour builds {deck['neigh_share']:.1%} and "
        f"communication {deck['comm_share']:.1%}: no skin, bin, check interval, sort or "
        f"comm setting can save more than those {deck['neigh_share'] + deck['comm_share']:.1%}"
        f"; a larger skin trades builds for a longer pair loop{share('skin 2x')}, a smaller "
        f"one the reverse{share('skin 0.5x')}. The OPENMP styles on one thread are slower "
        f"than the plain ones{omp_cost}.")
    others = first[first["variant"] != "deck"]
    same = others[others["identical_0p2T"].astype(bool)]
    rounding = others[~others["identical_0p2T"].astype(bool)
                      & (others["early_rel_diff_0p2T"] < ROUNDING)]
    beyond = others[~others["identical_0p2T"].astype(bool)
                    & ~(others["early_rel_diff_0p2T"] < ROUNDING)]

    def diff(r: pd.Series) -> str:
        return (f"`{r['variant']}` ({r['early_rel_diff_0p2T']:.0e} by {EARLY_PERIODS:g} T, "
                f"{r['max_rel_diff_0p2T']:.0e} by 0.2 T)")

    lines.append(
        f"- Numbers over the first 0.2 T at dt = {first['dt'].iloc[0]:g} s: bit-identical to "
        f"the deck: {_names(same, lambda r: f'`{r.variant}`')}; rounding-level differences "
        f"(relative difference < {ROUNDING:.0e} over the first {EARLY_PERIODS:g} T: sums in "
        "another order, growing by chaos; U parts "
        f"by 1 % after {np.nanmedian(rounding['parting_t']) / (1 / F):.2f} T in the median)"
        f": {_names(rounding, diff)}; beyond rounding: {_names(beyond, diff)}. Mean U and "
        "p over the whole window outside 2σ of the deck's: "
        + _names(table[~table["means_agree"].astype(bool)], lambda r: f"`{r['variant']}`")
        + f" (a weak test: the deck's per-period means give standard errors of "
        f"{deck['se_U'] / deck['mean_U']:.0%} of its mean U and "
        f"{deck['se_p'] / deck['mean_p']:.0%} of its mean p over the window, so only the "
        "0.2 T comparison separates a change of the model)"
        + "; dangerous neighbour builds: "
        + _names(table[table["dangerous"] > 0],
                 lambda r: f"`{r['variant']}` ({int(r['dangerous'])})") + ".")
    return lines


def _is(value: Any, flag: bool) -> bool:
    """``value`` is the boolean ``flag`` (not None or NaN: a run that did not get there)."""
    return isinstance(value, bool | np.bool_) and bool(value) is flag


def _check_row(checks: pd.DataFrame, name: str) -> pd.Series | None:
    c = checks.set_index("check")
    return c.loc[name] if name in c.index else None


def _omp_changes_model(checks: pd.DataFrame) -> bool:
    """Whether ``omp`` is the plain deck without ``disc`` (to rounding) and not the deck:
    from one history-free state, its typical (median) difference from the plain deck
    without ``disc`` is rounding (below :data:`ROUNDING`) and from the deck not."""
    omp = _check_row(checks, "omp, history-free start")
    sphere = _check_row(checks, "deck without disc, history-free start")
    if omp is None or sphere is None or not (omp["ok"] and sphere["ok"]):
        return False
    return bool(_is(sphere["identical"], True) or (
        sphere["early_rel_diff"] < ROUNDING and omp["early_rel_diff"] > 1e3 * ROUNDING))


def _findings(checks: pd.DataFrame) -> list[str]:
    """What the checks show about OPENMP and the invalid options, in sentences."""
    out = []
    omp, pair = _check_row(checks, "omp"), _check_row(checks, "omp pair")
    if omp is not None and _is(omp["history_restored"], False):
        out.append(
            "- `suffix omp` drops the contact shear histories of a restart written by the "
            "plain styles (log: 'Unused restart file peratom fix info: fix style: "
            "NEIGH_HISTORY': the OPENMP pair's history fix is NEIGH_HISTORY/omp, created "
            "under the suffix): every vibrate point started from the project's piles or "
            "continuation restarts would start with its contacts unloaded tangentially."
            + (" `omp pair` (suffix off after read_restart) reads them back: its history fix "
               "is created at the run, after `suffix off`." if pair is not None
               and _is(pair["history_restored"], True) else ""))
    hf_omp = _check_row(checks, "omp, history-free start")
    hf_pair = _check_row(checks, "omp pair, history-free start")
    hf_sphere = _check_row(checks, "deck without disc, history-free start")
    if _omp_changes_model(checks):
        out.append(
            "- `fix nve/sphere/omp` ignores `disc`: from one history-free state `omp` "
            f"differs from the deck from the first rows (relative difference "
            f"{hf_omp['early_rel_diff']:.0e} by {EARLY_PERIODS:g} T, "
            f"{hf_omp['max_rel_diff']:.0e} by 0.2 T), but from the plain deck with "
            "`fix nve/sphere` without `disc` only at rounding level "
            + ("(bit-identical)" if _is(hf_sphere["identical"], True) else
               f"({hf_sphere['early_rel_diff']:.0e} by {EARLY_PERIODS:g} T; "
               f"{hf_sphere['max_rel_diff']:.0e} by 0.2 T, as rounding grows and flips a "
               "contact)")
            + ": it integrates the spins with the sphere's I = 2/5 m a², not the disc's "
            "1/2 m a² (src/OPENMP/fix_nve_sphere_omp.cpp: `#define INERTIA 0.4`). "
            "`suffix omp` changes the model; only `omp pair` keeps it.")
    if hf_pair is not None and hf_pair["ok"]:
        out.append(
            "- The OPENMP pair style and neighbour builds (one thread) from the same "
            "history-free state: "
            + ("bit-identical to the plain ones." if _is(hf_pair["identical"], True) else
               f"rounding-level differences from {hf_pair['first_diff_t'] / (1 / F):.4f} T "
               f"(the forces summed in another order): {hf_pair['early_rel_diff']:.0e} by "
               f"{EARLY_PERIODS:g} T, {hf_pair['max_rel_diff']:.0e} by 0.2 T."))
    bad = checks[~checks["ok"].astype(bool)]
    if len(bad):
        out.append("- Invalid: " + "; ".join(f"`{r['what']}` ({r['error']})"
                                            for _, r in bad.iterrows()) + ".")
    ignored = checks[checks["warnings"].str.contains("Communication cutoff adjusted",
                                                     na=False)]
    if len(ignored):
        out.append("- Ignored: " + ", ".join(f"`{w}`" for w in ignored["what"])
                   + " (LAMMPS raises the ghost cutoff back to the neighbour cutoff; "
                   "bit-identical).")
    opt = _check_row(checks, "opt")
    if opt is not None and opt["ok"] and "/opt" not in f"{opt['pair_style']} {opt['fix_styles']}":
        out.append("- `suffix opt` resolves to the plain styles (no OPT variant of any style "
                   "the deck uses): " + ("bit-identical, " if _is(opt["identical"], True)
                                         else "")
                   + "nothing to gain.")
    return out


def markdown(table: pd.DataFrame, check_rows: pd.DataFrame, accel: list[dict[str, Any]],
             sizes: Sizes, loads: dict[str, float], machine_note: str,
             engine_s: float) -> str:
    period = 1.0 / F
    lines = [
        "# LAMMPS speed options on the main scene's vibrate stage (800 disks, Γ = 3, "
        "f = 10 Hz)", "",
        f"Measured: the project's rendered vibrate deck and its edits (bench/engine_options.py"
        f"), each from the same restart taken after {sizes.warm_periods} periods of "
        f"vibration of a pile relaxed by the project's stages (W = {sizes.system['W']:g}, "
        f"N = {sizes.system['N']}, {sizes.relax_steps} relaxation steps at dt = "
        f"{sizes.relax_dt:g} s), {sizes.periods} whole periods each: the vibrated steady "
        "state with its landings and flights. One engine at a time, one rank. "
        f"{sizes.rounds} rounds; each round runs every variant once, the order reversed "
        "every other round. Speed-up: the same round's deck loop time over the variant's "
        "(> 1: faster), median over rounds and range; steps/s from the engine's loop time, "
        "median over rounds; CPU speed-up from the process CPU time (user + system, "
        "start-up included), less sensitive to the load than the loop time.", "",
        f"Machine: {machine_note}. Load: the 1-minute load average before each run was "
        f"{loads['median']:.2f} in the median ({loads['min']:.2f}–{loads['max']:.2f}) on "
        "2 cores busy with other work (a Snakemake profile at nice 0, a study at nice 19): "
        "absolute steps/s are the loaded machine's, the ratios what this measures; the "
        "rounds' ratios scatter by about ±10 % (the deck's own loop spread is in its row), "
        f"so only a median beyond {FASTER - 1:.0%} in both the loop and the CPU time, in "
        "the same direction in every round, counts as faster or slower. "
        f"Engine time of the timed runs: {engine_s / 60:.1f} min.", "",
        "Series: every run writes the deck's series (granwave.formats.SERIES_COLUMNS) at "
        "%.17g (the deck itself at %.10g), so 'bit-identical' compares the engine's doubles "
        f"over the first {IDENTICAL_PERIODS:g} T ({IDENTICAL_PERIODS * period * 1e3:.0f} ms)"
        f"; otherwise: from when, in which columns, and the largest difference of "
        f"{', '.join(MAIN_COLUMNS)} (each relative to its largest value in the deck's run) "
        f"by {EARLY_PERIODS:g} T (below {ROUNDING:.0e}: rounding, sums in another order) "
        "and by 0.2 T (rounding grown by chaos, or a change of the model). 'Parts at': "
        "the first time U differs by more than 1 % of its largest value; mean U and mean p "
        f"over the {sizes.periods} periods against the deck's, in standard errors of the "
        "difference (each from the per-period means: few periods, a rough error).", "",
        "| dt (s) | variant | steps/s | loop spread | speed-up (range) | CPU speed-up "
        "(range) | builds | dangerous | histories read | first 0.2 T | parts at | "
        "ΔU/U (σ) | Δp/p (σ) | agree |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- "
        "| --- |",
    ]
    for _, r in table.iterrows():
        part = (f"{r['parting_t'] / period:.2f} T" if np.isfinite(r["parting_t"])
                else "—")
        lines.append(
            f"| {r['dt']:g} | {r['variant']}"
            f"{'' if r['phase'] == 'main' else f' ({r.phase} rounds)'} | "
            f"{r['steps_per_s']:.4g} | "
            f"{100 * r['loop_spread']:.1f} % | {r['speedup']:.3f} ({r['speedup_min']:.3f}–"
            f"{r['speedup_max']:.3f}) | {r['cpu_speedup']:.3f} ({r['cpu_speedup_min']:.3f}–"
            f"{r['cpu_speedup_max']:.3f}) | {r['builds']:.0f} | {r['dangerous']:.0f} | "
            f"{'yes' if r['history_restored'] else 'NO'} | {_agreement(r)} | {part} | "
            f"{100 * r['d_mean_U_rel']:+.2f} % "
            f"({r['d_mean_U_sigma']:+.1f}) | {100 * r['d_mean_p_rel']:+.2f} % "
            f"({r['d_mean_p_sigma']:+.1f}) | {'yes' if r['means_agree'] else 'NO'} |")
    lines += ["", "Variants: " + "; ".join(
        f"`{n}`: {DESCRIBE[n]}" for n in TIMED) + ". Every run's pair style (the log's "
        "neighbour list): " + ", ".join(sorted({f'{v} → {p}' for v, p in table[
            ["variant", "pair_style"]].itertuples(index=False)})) + ".", ""]
    lines += ["## Where the loop time goes", "",
              "LAMMPS's timing breakdown of each run (median over rounds): seconds and share "
              "of the loop. Shares within one run are ratios, as robust to the load as the "
              "CPU time.", "",
              "| dt (s) | variant | " + " | ".join(f"{k} s (share)" for k in SECTIONS) + " |",
              "| --- | --- | " + " | ".join("---" for _ in SECTIONS) + " |"]
    for _, r in table.iterrows():
        lines.append(f"| {r['dt']:g} | {r['variant']} | " + " | ".join(
            f"{r[f'{k.lower()}_s']:.3g} ({r[f'{k.lower()}_share']:.1%})" for k in SECTIONS)
            + " |")
    lines += ["", "## Checks (one run of 0.2 T each, dt = "
              f"{check_rows['dt'].iloc[0]:g} s)", "",
              "| check | what | runs | error | warnings | pair style | fix styles | "
              "ghost cutoff | histories read | first 0.2 T |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in check_rows.iterrows():
        same = ("bit-identical" if _is(r["identical"], True) else
                "—" if r["identical"] is None else
                f"from {r['first_diff_t'] / period:.4f} T ({r['diff_columns']}); "
                f"{r['early_rel_diff']:.0e} by {EARLY_PERIODS:g} T, {r['max_rel_diff']:.0e} "
                "by 0.2 T")
        hist = {True: "yes", False: "NO"}.get(r["history_restored"], "—")
        lines.append(f"| {r['check']} | {r['what']} | {'yes' if r['ok'] else 'NO'} | "
                     f"{r['error'] or '—'} | {r['warnings'] or '—'} | "
                     f"{r['pair_style'] or '—'} | {r['fix_styles'] or '—'} | "
                     f"{r['ghost_cutoff']:.4g} | {hist} | {same} |")
    lines += ["", "Accelerated styles in the wheel (`lmp -h`) for the styles the deck uses: "
              + "; ".join(f"{a['kind']} {a['style']}: "
                          + ("/omp" if a["omp"] else "no /omp")
                          + (", /opt" if a["opt"] else ", no /opt") for a in accel) + ".",
              "", "## Conclusion", "", *_findings(check_rows),
              *_conclusion(table, check_rows)]
    return "\n".join(lines)


def _machine_note() -> str:
    cpu = next((ln.split(":", 1)[1].strip() for ln in
                Path("/proc/cpuinfo").read_text().splitlines()
                if ln.startswith("model name")), "unknown CPU")
    return f"{cpu}, {os.cpu_count()} cores"


def report(out: Path) -> int:
    """The tables and the report again from ``out``/engine_options.json (no engine)."""
    record = json.loads((out / f"{NAME}.json").read_text())
    sizes = replace(Sizes(), **{k: tuple(v) if k == "dts" else v
                                for k, v in record["sizes"].items()})
    runs, checks_ = record["runs"], pd.DataFrame(record["checks"])
    table = summarise(pd.DataFrame(runs), sizes)
    md = markdown(table, checks_, record["accelerated_styles"], sizes, record["load1"],
                  record.get("machine_note", _machine_note()), record["timed_engine_s"])
    write_results(NAME, table, md, {k: v for k, v in record.items()
                                    if k not in ("machine", "rows")}, out=out)
    print(md)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Measure the options; write ``engine_options.*``."""
    ap = bench_parser(__doc__)
    ap.add_argument("--rounds", type=int, help="interleaved rounds (default 3; smoke 1)")
    ap.add_argument("--dts", type=float, nargs="+",
                    help="timesteps (s); the first runs every variant, the others "
                    f"{', '.join(SUBSET)} (default 1e-6 2e-6)")
    ap.add_argument("--no-combined", action="store_true",
                    help="skip the combination of the faster options")
    ap.add_argument("--reanalyse", action="store_true",
                    help="keep the timed runs of <out>/engine_options.json (their folders "
                    "must still be there): summarise them again and rerun only the checks")
    ap.add_argument("--report", action="store_true",
                    help="no engine: the tables and the report again from "
                    "<out>/engine_options.json and its runs' folders")
    ap.add_argument("--work", type=Path, help="piles and runs (default: bench/out/"
                    f"{NAME}, or <out>/out/{NAME} beside other results)")
    args = ap.parse_args(argv)
    out = output_dir(args)
    sizes = SMOKE if args.smoke else Sizes()
    sizes = replace(sizes, **({"rounds": args.rounds} if args.rounds else {}),
                    **({"dts": tuple(args.dts)} if args.dts else {}))
    work = args.work or runs_dir(out, NAME)
    work.mkdir(parents=True, exist_ok=True)

    if args.report:
        return report(out)
    styles = lmp_styles()
    combo = None
    if args.reanalyse:
        record = json.loads((out / f"{NAME}.json").read_text())
        runs: list[dict[str, Any]] = record["runs"]
        combo = record.get("combined")
        sizes = replace(sizes, **{k: tuple(v) if k == "dts" else v
                                  for k, v in record["sizes"].items()})
        setups = {dt: setup(dt, sizes, work) for dt in sizes.dts[:1]}
    else:
        runs = []
        setups = {dt: setup(dt, sizes, work) for dt in sizes.dts}
        for i, dt in enumerate(sizes.dts):
            runs += measure(setups[dt], TIMED if i == 0 else SUBSET, sizes.rounds,
                            work / "runs")
        combo = None if args.no_combined else combined(summarise(pd.DataFrame(runs), sizes))
        if combo:
            runs += measure(setups[sizes.dts[0]], ["deck", combo], sizes.rounds,
                            work / "runs", "combined_")
    table = summarise(pd.DataFrame(runs), sizes)
    first = setups[sizes.dts[0]]
    ref = read_series(Path(next(r["dir"] for r in runs if r["variant"] == "deck"
                                and r["dt"] == first.dt)) / "series.txt")
    check_rows = pd.DataFrame(checks(first, ref, sizes, work / "checks"))
    engine_s = float(sum(r["wall_s"] for r in runs))
    accel = accelerated(first.base, styles)
    loads = pd.DataFrame(runs)["load1"]
    load_stats = {"median": float(loads.median()), "min": float(loads.min()),
                  "max": float(loads.max())}
    md = markdown(table, check_rows, accel, sizes, load_stats, _machine_note(), engine_s)
    write_results(NAME, table, md, {
        "sizes": {**sizes.__dict__, "dts": list(sizes.dts)}, "gamma": GAMMA, "f": F,
        "combined": combo, "load1": load_stats, "timed_engine_s": engine_s,
        "machine_note": _machine_note(),
        "geometry": {f"{dt:g}": s.geometry.__dict__ for dt, s in setups.items()},
        "accelerated_styles": accel, "checks": check_rows.to_dict("records"),
        "runs": runs}, out=out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
