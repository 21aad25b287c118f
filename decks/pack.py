"""Initial data: truncated-Gaussian radii and random non-overlapping disks above the plate."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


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


def pack(params: dict[str, Any], data_path: Path) -> dict[str, Any]:
    """Make the initial pile of one (system, seed) and write it as a LAMMPS data file.

    Returns the pack's metadata (radius statistics and truncation) for the run record.
    """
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
