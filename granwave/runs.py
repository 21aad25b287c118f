"""A run's identity: the name of a (Γ, f) point's folder, its parsing, and where a pile's
and a point's files are. The files inside: granwave/formats.py.

Layout (relative to the results folder)::

    <system>/seed<seed>/                pack.data, pack.json, relax/ (the pile)
    <system>/seed<seed>/<point key>/    a vibrated run: G<Γ>_f<f>[_up|_down]
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

#: How a point of a sweep starts (systems.<name>.branches): from the relaxed pile, or
#: from the final state of the previous point of a continuation chain in Γ.
INDEPENDENT = "independent"
#: The continuation branches (systems.<name>.branches), as they end a point's key.
CHAINED = ("up", "down")

#: What a system name, a seed and a point key look like (the Snakefile's wildcards).
SYSTEM_PATTERN = r"[A-Za-z][A-Za-z0-9_-]*"
SEED_PATTERN = r"\d+"
POINT_PATTERN = r"G[^_/]+_f[^_/]+(_up|_down)?"

#: The folders of a pile and of a point, as Snakemake patterns (relative to the results).
PILE = "{system}/seed{seed}"
RUN = "{system}/seed{seed}/{point}"


def point_key(gamma: float, f: float, branch: str = INDEPENDENT) -> str:
    """Directory name of one (Γ, f) point: ``G2.5_f10``, or ``G2.5_f10_up`` on a
    continuation branch."""
    base = f"G{gamma:.6g}_f{f:.6g}"
    return base if branch == INDEPENDENT else f"{base}_{branch}"


def parse_point_key(key: str) -> tuple[float, float, str]:
    """(Γ, f, branch) of a point key; inverse of :func:`point_key` to 6 digits.

    Raises
    ------
    ValueError
        If ``key`` is not a point key.
    """
    match = re.fullmatch(r"G([^_/]+)_f([^_/]+?)(?:_(up|down))?", key)
    if not match:
        raise ValueError(f"{key!r} is not a point key (G<Γ>_f<f>[_up|_down])")
    return float(match[1]), float(match[2]), match[3] or INDEPENDENT


def pile_dir(results: Path, system: str, seed: int) -> Path:
    """The folder of the pile of ``system`` and ``seed`` under ``results``."""
    return Path(results) / PILE.format(system=system, seed=int(seed))


def run_dir(results: Path, system: str, seed: int, key: str) -> Path:
    """The folder of the point ``key`` of ``system`` and ``seed`` under ``results``."""
    return Path(results) / RUN.format(system=system, seed=int(seed), point=key)


def table_run_dir(results: Path, system: str, row: Mapping[str, Any]) -> Path:
    """The folder of a table row's run (an aggregate-table row: its seed, Gamma, f and, if
    present and not NaN, branch)."""
    branch = row.get("branch", INDEPENDENT)
    if not isinstance(branch, str) and math.isnan(branch):
        branch = INDEPENDENT
    key = point_key(float(row["Gamma"]), float(row["f"]), branch)
    return run_dir(results, system, int(row["seed"]), key)
