"""The simulation stages of one (system, seed) and one (Γ, f) point: pack, relax, vibrate.

Each stage renders its deck, runs the engine and writes a JSON summary *last*: a run
directory with a summary is complete, one without is not.
"""

from __future__ import annotations

import gzip
import math
import os
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from decks import pack as packing
from decks.engine import (
    EngineError,
    EngineInterrupted,
    EngineRun,
    mark_incomplete,
    run_engine,
)
from decks.plugin import deck_plugin
from decks.render import render
from granwave import engines
from granwave.formats import (
    DUMP,
    FINAL,
    PARAMS,
    RELAX_RESTART,
    RELAX_SUMMARY,
    SERIES,
    SERIES_COLUMNS,
    SUMMARY,
    iter_tables,
    read_json,
    write_dump_frame,
    write_json,
)
from granwave.scene import max_speed, mean_disk_mass

#: Steps between checks of the blow-up guard.
GUARD_EVERY = 1000


def compress(src: Path, dst: Path) -> None:
    """Compress ``src`` into ``dst`` (written under a temporary name), then remove ``src``."""
    tmp = dst.with_name(dst.name + ".tmp")
    with src.open("rb") as fin, gzip.open(tmp, "wb", compresslevel=6) as fout:
        shutil.copyfileobj(fin, fout, 1 << 20)
    tmp.replace(dst)
    src.unlink()


def _relative(path: Path, workdir: Path) -> str:
    """``path`` relative to the run folder ``workdir``, as the deck refers to it: a results
    folder moved or copied with its layout can be rerun by hand (``lmp -in vibrate.lmp``)."""
    return os.path.relpath(Path(path).resolve(), Path(workdir).resolve())


def deck_context(params: dict[str, Any]) -> dict[str, Any]:
    return {
        **params,
        "skin": 0.2 * params["particles"]["radius_mean"],
        "max_speed": max_speed(params),
        "guard_every": GUARD_EVERY,
        "amplitude": params.get("amplitude", 0.0),
        "period": 1.0 / params["f"] if "f" in params else 0.0,
        "moving": "f" in params,
        "frame": params["engine"]["frame"],
        **deck_plugin(params),  # the shear rule, and the plugin it needs (built on demand)
    }


def pack(params: dict[str, Any], data_file: Path, meta_file: Path) -> None:
    """Write the random initial pile of one (system, seed) and its metadata."""
    meta = packing.pack(params, data_file)
    write_json(meta_file, {"params": params, "pack": meta})


def relax(params: dict[str, Any], data_file: Path, workdir: Path) -> dict[str, Any]:
    """Settle the packed disks on the fixed plate and write ``relax.restart``.

    Returns the summary also written to ``workdir/relax.json``.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    engine = params["engine"]["name"]
    rec = engines.engine(engine)
    deck = workdir / rec.deck_file("relax")
    restart = workdir / RELAX_RESTART
    deck.write_text(render(rec.template("relax"), {
        **deck_context(params),
        "data_file": _relative(data_file, workdir),
        "restart_file": restart.name,
    }))
    log = workdir / "relax.log"
    run = run_engine(deck, log, params["N"], [restart], params["engine"]["mpi_ranks"], engine)
    state = settledness(last_thermo(log.read_text(errors="replace")), params)
    if not state["settled"]:
        mark_incomplete([restart])
        raise EngineError(unsettled_message(state, params) + f"\n  engine log: {log}")
    summary = {"params": params, "engine": run.version, "wall_s": run.wall_s,
               "steps_per_s": run.steps_per_s, "steal_share": run.steal_share,
               "atoms": run.atoms, "settled": state}
    write_json(workdir / RELAX_SUMMARY, summary)
    return summary


def last_thermo(text: str) -> dict[str, float]:
    """The last thermo row of an engine log as {column: value} (the relax deck's ``Step
    Time Atoms c_ke c_rot c_vmax``; LIGGGHTS prints the names without ``c_``, and so are
    they returned: Step, Time, Atoms, ke, rot, vmax)."""
    names: list[str] = []
    row: dict[str, float] = {}
    for line in text.splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            names = [w.removeprefix("c_") for w in words]
        elif names and len(words) == len(names):
            try:
                row = dict(zip(names, map(float, words), strict=True))
            except ValueError:
                pass  # a text line of the same length
    return row


def settledness(thermo: dict[str, float], params: dict[str, Any]) -> dict[str, Any]:
    """The relaxed pile's kinetic energy per disk (in <m> g <a>) and largest speed (in
    sqrt(g <a>)) at the relaxation's end, against ``guards.settled_*``."""
    p, g = params["particles"], params["gravity"]
    mass = mean_disk_mass(p)
    energy = thermo.get("ke", float("nan")) / params["N"] / (mass * g * p["radius_mean"])
    speed = thermo.get("vmax", float("nan")) / math.sqrt(g * p["radius_mean"])
    limits = params["guards"]
    return {"t": thermo.get("Time", float("nan")), "ke_per_disk_over_mga": energy,
            "vmax_over_sqrt_ga": speed, "settled": bool(
                energy < limits["settled_energy_fraction"]
                and speed < limits["settled_speed_fraction"])}


def unsettled_message(state: dict[str, Any], params: dict[str, Any]) -> str:
    """What an unsettled relaxation measured, and the keys that lengthen it."""
    guards, steps, dt = params["guards"], params["relax"]["steps"], params["timestep"]
    return (f"relaxation of system '{params['system']}' (seed {params['seed']}) ended "
            f"unsettled at t = {state['t']:.3g} s: kinetic energy per disk "
            f"{state['ke_per_disk_over_mga']:.3g} <m> g <a> (settled below "
            f"guards.settled_energy_fraction = {guards['settled_energy_fraction']:g}), fastest "
            f"disk {state['vmax_over_sqrt_ga']:.3g} sqrt(g <a>) (below "
            f"guards.settled_speed_fraction = {guards['settled_speed_fraction']:g}); no point "
            f"is vibrated from it. Raise relax.steps = {steps} (at timestep = {dt:g} s it "
            f"settles {steps * dt:.3g} s), or check timestep, gravity (cm/s²), the system's "
            "insert_height and relax.pack_fraction")


def check_series(series: np.ndarray, params: dict[str, Any], log: Path) -> None:
    """Fail loudly on non-finite numbers or a disk sunk into the plate by more than
    ``guards.max_overlap_fraction`` of its radius (on its way through it)."""
    if series.ndim != 2 or series.shape[1] != len(SERIES_COLUMNS) or len(series) == 0:
        raise EngineError(f"time series has shape {series.shape}\n  engine log: {log}")
    bad = ~np.isfinite(series)
    if bad.any():
        row = int(np.argwhere(bad)[0, 0])
        raise EngineError(
            f"non-finite value in the time series at step {series[row, 0]:g}\n"
            f"  engine log: {log}"
        )
    ke = series[:, SERIES_COLUMNS.index("ke")]
    mass = params["N"] * mean_disk_mass(params["particles"])
    rms = np.sqrt(2.0 * ke.max() / mass)
    if rms > max_speed(params):
        raise EngineError(
            f"kinetic-energy blow-up: rms speed {rms:.3g} cm/s > {max_speed(params):.3g} cm/s "
            f"at step {series[int(ke.argmax()), 0]:g}\n  engine log: {log}"
        )
    overlap = series[:, SERIES_COLUMNS.index("plate_overlap")]
    limit = params["guards"]["max_overlap_fraction"]
    if overlap.max() > limit:
        row = int(overlap.argmax())
        raise EngineError(
            f"a disk overlaps the plate by {overlap[row]:.3g} of its radius (limit {limit:g}) "
            f"at step {series[row, 0]:g}: the timestep is too large or the disk is passing "
            f"through the plate\n  engine log: {log}"
        )


def _checkpoint(workdir: Path, params: dict[str, Any]) -> tuple[int, Path] | None:
    """The newest checkpoint left by an interrupted run of these same ``params``."""
    meta = workdir / "checkpoint.json"
    if not meta.exists() or read_json(meta) != params:
        return None
    found = sorted((int(p.suffix[1:]), p) for p in workdir.glob("checkpoint.[0-9]*"))
    return found[-1] if found else None


def _truncate_outputs(series: Path, dump: Path, step: int) -> None:
    """Drop the partial outputs' rows and frames from ``step`` on (the resumed run writes
    them again), so that every step appears once."""
    kept = [ln for ln in series.read_text().splitlines(keepends=True)
            if ln.startswith("#") or int(ln.split()[0]) < step]
    series.write_text("".join(kept))
    tmp = dump.with_name(dump.name + ".tmp")
    with gzip.open(tmp, "wt", compresslevel=6) as out:
        for frame_step, box, names, table in iter_tables(dump):
            if frame_step >= step:
                break
            write_dump_frame(out, frame_step, box, names, table)
    tmp.replace(dump)


def _resume_or_clear(workdir: Path, params: dict[str, Any], series_part: Path,
                     dump_part: Path) -> tuple[int, Path] | None:
    """The checkpoint a killed run resumes from, ``(step, restart file)``, with its partial
    outputs cut back to that step and its log kept aside; or None, with every checkpoint
    and partial output of an earlier try removed (and, with checkpoints on, the parameters
    they will be written under recorded)."""
    resume = _checkpoint(workdir, params) if params.get("checkpoint_every") else None
    if resume and series_part.exists() and dump_part.exists():
        _truncate_outputs(series_part, dump_part, resume[0])
        log_prev = workdir / "log.lammps"
        if log_prev.exists():
            log_prev.replace(workdir / f"log.lammps.before{resume[0]}")
        return resume
    for old in workdir.glob("checkpoint.*"):
        old.unlink()
    for old in (series_part, dump_part):
        old.unlink(missing_ok=True)
    if params.get("checkpoint_every"):
        write_json(workdir / "checkpoint.json", params)
    return None


def _vibrate_summary(params: dict[str, Any], run: EngineRun, resumed_from: int | None,
                     series: np.ndarray, finals: dict[str, Path],
                     wall_s: float) -> dict[str, Any]:
    """summary.json of a finished vibrate run: the point, the engine's record (``run``,
    :func:`run_engine`'s), the published series' size and largest plate overlap (cm)."""
    return {
        "system": params["system"], "seed": params["seed"],
        "Gamma": params["Gamma"], "f": params["f"], "amplitude": params["amplitude"],
        "branch": params["branch"], "starts_from": params["starts_from"],
        "phase_convention": params["phase_convention"],
        "frame": params["engine"]["frame"],
        "engine": run.version, "atoms": run.atoms, "steps": run.steps,
        "resumed_from_step": resumed_from,
        "steps_per_s": run.steps_per_s, "engine_wall_s": run.wall_s,
        "steal_share": run.steal_share,  # of the machine, over the engine run
        "wall_s": wall_s,
        "series_rows": int(len(series)),
        "max_plate_overlap": float(series[:, SERIES_COLUMNS.index("plate_overlap")].max()),
        "bytes": {p.name: p.stat().st_size for p in (finals["series"], finals["dump"])},
        "complete": True,
    }


def vibrate(params: dict[str, Any], restart: Path, workdir: Path) -> dict[str, Any]:
    """Vibrate the relaxed pile at one (Γ, f) and write series, dumps and summary.

    Files in ``workdir``: ``vibrate.lmp`` (the deck), ``params.json`` (resolved parameters),
    ``log.lammps``, ``series.txt``, ``dump.lammpstrj.gz``, ``final.restart`` (the final
    state, where a continuation branch's next point starts) and, last, ``summary.json``.
    While the engine runs, series and dumps are written under ``*.part`` names and only
    renamed once the run has succeeded, so a killed run never leaves them looking
    complete. With ``vibrate.checkpoint_periods`` the engine also writes restarts; a run
    killed and started again resumes from the newest one.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / SUMMARY).unlink(missing_ok=True)
    write_json(workdir / PARAMS, params)
    engine = params["engine"]["name"]
    rec = engines.engine(engine)
    series_part, final_part = workdir / "series.part", workdir / "final.restart.part"
    # an engine that writes plain text dumps has them compressed once the run has succeeded
    dump_part = workdir / rec.dump_part
    # what the engine writes, and the names it gets once the run has succeeded
    parts = {"series": series_part, "dump": dump_part, "final": final_part}
    finals = {"series": workdir / SERIES, "dump": workdir / DUMP, "final": workdir / FINAL}
    resume = _resume_or_clear(workdir, params, series_part, dump_part)
    if resume:
        restart = resume[1]
    deck = workdir / rec.deck_file("vibrate")
    deck.write_text(render(rec.template("vibrate"), {
        **deck_context(params),
        "restart_file": _relative(restart, workdir),
        "series_file": series_part.name,
        "dump_file": dump_part.name,
        "final_file": final_part.name,
        "thermo_every": params["steps_per_period"],
        "resume": resume[0] if resume else 0,
    }))
    log = workdir / "log.lammps"
    for final in finals.values():
        final.unlink(missing_ok=True)
    start = time.perf_counter()
    run = run_engine(deck, log, params["N"], list(parts.values()),
                     params["engine"]["mpi_ranks"], engine, keep=resume is not None,
                     resumable=bool(params.get("checkpoint_every")))
    try:
        series = _publish(parts, finals, params, log, engine)
        summary = _vibrate_summary(params, run, resume[0] if resume else None, series,
                                   finals, time.perf_counter() - start)
        write_json(workdir / SUMMARY, summary)  # last: the run's mark of completion
    except KeyboardInterrupt:  # Ctrl-C after the engine ended, before the summary was out
        mark_incomplete([*finals.values(), *parts.values(), workdir / SUMMARY])
        raise EngineInterrupted(f"vibrate run in {workdir} interrupted (Ctrl-C while its "
                                f"outputs were being finished): not a failure; run the "
                                f"workflow again to redo it\n  engine log: {log}") from None
    return summary


def _publish(parts: dict[str, Path], finals: dict[str, Path], params: dict[str, Any],
             log: Path, engine: str) -> np.ndarray:
    """Check a finished run's series and give its partial outputs (``parts``) their final
    names (``finals``), both keyed series, dump, final.

    Returns the series table. A series that fails the checks (NaN, lost disks, a plate
    overlap past the guard) raises ``EngineError`` and leaves the parts ``*.incomplete``.
    """
    series = np.loadtxt(parts["series"], comments="#", ndmin=2)
    try:
        check_series(series, params, log)
    except EngineError:
        mark_incomplete(list(parts.values()))
        raise
    if engines.engine(engine).gzip_dump:
        parts["dump"].replace(finals["dump"])
    else:
        compress(parts["dump"], finals["dump"])
    parts["series"].replace(finals["series"])
    parts["final"].replace(finals["final"])
    # the engine restarts and their checkpoint.json
    for done in finals["series"].parent.glob("checkpoint.*"):
        done.unlink()
    return series
