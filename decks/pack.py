"""Initial data: truncated-Gaussian radii and random non-overlapping disks above the plate."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from decks import stop
from decks.engine import EngineInterrupted, signal_name, stopping_signal


class PackInterrupted(EngineInterrupted):
    """The pack was stopped by a signal (Ctrl-C, a scheduler's SIGTERM): it wrote no data
    file; rerunning the workflow packs again (the same pile: it is seeded)."""


def truncated_gaussian_radii(
    n: int, mean: float, std: float, cut_sigma: float, rng: np.random.Generator
) -> tuple[np.ndarray, int]:
    """Draw ``n`` radii (cm) from N(mean, std²) restricted to mean ± cut_sigma·std.

    Values outside the cut are redrawn (rejection), so the result is the truncated
    Gaussian exactly. Returns the radii and how many draws were rejected.
    """
    lo, hi = mean - cut_sigma * std, mean + cut_sigma * std
    if lo <= 0:
        raise ValueError(f"truncation mean - cut*std = {lo:g} allows radii <= 0")
    radii = np.empty(0)
    rejected = 0
    while radii.size < n:
        draw = rng.normal(mean, std, size=n - radii.size)
        ok = (draw >= lo) & (draw <= hi)
        rejected += int((~ok).sum())
        radii = np.concatenate([radii, draw[ok]])
    return radii[:n], rejected


def random_positions(
    radii: np.ndarray,
    width: float,
    height: float,
    rng: np.random.Generator,
    max_tries: int = 20000,
    periodic: bool = True,
) -> np.ndarray:
    """Random sequential insertion of disks in [0, W) × [a_i, H − a_i], periodic in x, or
    with ``periodic=False`` in [a_i, W − a_i] × [a_i, H − a_i] (inside side walls at x = 0
    and x = W).

    Disks are placed largest first; each is tried at uniform random positions until it
    overlaps no placed disk (minimum-image distance in x when periodic).

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        Centres (cm), in the order of ``radii``.

    Raises
    ------
    RuntimeError
        If a disk finds no free spot in ``max_tries`` attempts (region too full).
    """
    order = np.argsort(-radii, kind="stable")
    xy = np.full((radii.size, 2), np.nan)
    placed = np.zeros(radii.size, dtype=bool)
    for i in order:
        a = radii[i]
        px, py, pr = xy[placed, 0], xy[placed, 1], radii[placed]
        for _ in range(max_tries):
            x = rng.uniform(0.0, width) if periodic else rng.uniform(a, width - a)
            y = rng.uniform(a, height - a)
            dx = np.abs(px - x)
            if periodic:
                dx = np.minimum(dx, width - dx)
            if np.all(dx**2 + (py - y) ** 2 >= (pr + a) ** 2):
                break
        else:
            raise RuntimeError(
                f"could not insert disk {int(placed.sum()) + 1} of {radii.size} "
                f"(radius {a:.4g} cm) into {width} x {height} cm"
            )
        xy[i] = x, y
        placed[i] = True
    return xy


def write_data_file(
    path: Path, radii: np.ndarray, xy: np.ndarray, width: float, ylo: float, yhi: float,
    density: float, title: str,
) -> None:
    """Write a LAMMPS ``atom_style sphere`` data file (one atom type, z = 0).

    The deck resets masses with ``set density/disc`` (areal density), so the density column
    here is informational.
    """
    lines = [
        f"# {title}",
        "",
        f"{radii.size} atoms",
        "1 atom types",
        "",
        f"0.0 {width:.17g} xlo xhi",
        f"{ylo:.17g} {yhi:.17g} ylo yhi",
        "-0.5 0.5 zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    lines += [
        f"{i + 1} 1 {2.0 * a:.17g} {density:.17g} {x:.17g} {y:.17g} 0.0"
        for i, (a, (x, y)) in enumerate(zip(radii, xy, strict=True))
    ]
    path.write_text("\n".join(lines) + "\n")


def _pack(params: dict[str, Any], data_path: Path) -> dict[str, Any]:
    """Make the pile and write its data file (in this process): what ``pack`` runs."""
    p = params["particles"]
    rng = np.random.default_rng(params["seed"])
    radii, rejected = truncated_gaussian_radii(
        params["N"], p["radius_mean"], p["radius_std"], p["radius_cut_sigma"], rng
    )
    height = params["insert_height"]
    xy = random_positions(radii, params["W"], height, rng,
                          periodic=params["walls"] == "periodic")
    write_data_file(
        data_path, radii, xy, params["W"], -2.0 * params["radius_max"], height,
        p["areal_density"],
        f"granwave pack: system {params['system']}, seed {params['seed']}, N {params['N']}",
    )
    return {
        "N": int(radii.size),
        "radius_mean_drawn": float(radii.mean()),
        "radius_std_drawn": float(radii.std()),
        "radius_min_drawn": float(radii.min()),
        "radius_max_drawn": float(radii.max()),
        "radius_cut": [params["radius_min"], params["radius_max"]],
        "radius_cut_sigma": p["radius_cut_sigma"],
        "rejected_draws": rejected,
        "insert_height": height,
    }


#: the exceptions of the packing itself, passed back from the child by name
_ERRORS = {"ValueError": ValueError, "RuntimeError": RuntimeError}
_ERROR_STATUS = 3


def _child() -> None:
    """``pack``'s child process: parameters on stdin, the data file named by argv[1],
    the metadata (or the packing's error) on stdout as JSON."""
    params = json.load(sys.stdin)
    try:
        meta = _pack(params, Path(sys.argv[1]))
    except tuple(_ERRORS.values()) as err:
        json.dump({"error": type(err).__name__, "message": str(err)}, sys.stdout)
        sys.exit(_ERROR_STATUS)
    json.dump(meta, sys.stdout)


def pack(params: dict[str, Any], data_path: Path) -> dict[str, Any]:
    """Make the initial pile of one (system, seed) and write it as a LAMMPS data file.

    Returns the pack's metadata (radius statistics and truncation) for the run record.

    The pile is made in a child process in this one's process group, as an engine runs,
    and written under ``<data>.part``, renamed once complete. A signal to the group (a
    scheduler's SIGTERM, Ctrl-C) stops it at once and leaves no data file: inside a
    Snakemake job, whose own process only takes note of SIGTERM and finishes what it runs,
    a pack would otherwise outlive the stopped workflow and write its output afterwards.

    Raises
    ------
    PackInterrupted
        When the child was ended by a signal (or this process got Ctrl-C).
    ValueError, RuntimeError
        The packing's own errors (a truncation allowing radii <= 0, a region too full).
    """
    data_path = Path(data_path)
    part = data_path.with_name(data_path.name + ".part")
    data_path.unlink(missing_ok=True)
    part.unlink(missing_ok=True)
    root = str(Path(__file__).resolve().parent.parent)
    code = f"import sys; sys.path.insert(0, {root!r}); from decks.pack import _child; _child()"

    def interrupted(how: str) -> PackInterrupted:
        part.unlink(missing_ok=True)
        return PackInterrupted(f"pack of {data_path} interrupted ({how}): not a failure; run "
                               f"the workflow again to redo it")

    if number := stop.requested():  # a job step that took note of a stop starts no pack
        raise interrupted(f"stopped by {signal_name(number)} before the pack started")
    try:
        proc = subprocess.run([sys.executable, "-c", code, str(part)], input=json.dumps(params),
                              capture_output=True, text=True, check=False)
    except KeyboardInterrupt:  # subprocess.run has already stopped the child
        raise interrupted("Ctrl-C") from None
    rc = proc.returncode
    if number := stopping_signal(rc, None) or stop.requested():
        raise interrupted(f"stopped by {signal_name(number)}")
    if rc == _ERROR_STATUS:
        err = json.loads(proc.stdout)
        part.unlink(missing_ok=True)
        raise _ERRORS[err["error"]](err["message"])
    if rc != 0:
        part.unlink(missing_ok=True)
        raise RuntimeError(f"pack of {data_path}: its child process exited with status {rc}:\n"
                           f"{proc.stderr[-2000:]}")
    sys.stderr.write(proc.stderr)  # the packing's warnings, into the job's log
    part.replace(data_path)
    return json.loads(proc.stdout)
