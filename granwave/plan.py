"""The sweep plan: every point a config asks for, where each starts, what determines its
runs (the parameters written to params.json) and what a scheduler is told about them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from granwave import physics
from granwave.runs import INDEPENDENT, point_key
from granwave.scene import (
    engine_frame,
    insert_height,
    radius_bounds,
    run_steps,
    steps_per_period,
)
from granwave.schema import default


@dataclass(frozen=True)
class Point:
    """One vibrated run: a system, a seed, a (Γ, f) pair and the branch it belongs to."""

    system: str
    seed: int
    gamma: float
    f: float
    branch: str = INDEPENDENT

    @property
    def key(self) -> str:
        """Directory name: ``G2.5_f10``, or ``G2.5_f10_up`` on a continuation branch."""
        return point_key(self.gamma, self.f, self.branch)


def points(cfg: dict[str, Any]) -> list[Point]:
    """Every (system, seed, Γ, f, branch) the config asks for, in config order."""
    return [
        Point(name, seed, float(g), float(f), branch)
        for name, sysc in cfg["systems"].items()
        for seed in cfg["seeds"]
        for branch in sysc["branches"]
        for f in sysc["f"]
        for g in sysc["Gamma"]
    ]


def previous_point(cfg: dict[str, Any], point: Point) -> Point | None:
    """The point whose final state ``point`` starts from; None: the relaxed pile.

    up: the next lower Γ (the lowest starts from the relaxed pile); down: the next higher
    Γ, and the highest starts from the up branch's final state at that Γ.
    """
    if point.branch == INDEPENDENT:
        return None
    gammas = sorted(float(g) for g in cfg["systems"][point.system]["Gamma"])
    i = gammas.index(point.gamma)
    if point.branch == "up":
        return None if i == 0 else Point(point.system, point.seed, gammas[i - 1], point.f, "up")
    if i == len(gammas) - 1:
        return Point(point.system, point.seed, point.gamma, point.f, "up")
    return Point(point.system, point.seed, gammas[i + 1], point.f, "down")


def find_point(cfg: dict[str, Any], system: str, seed: int, key: str) -> Point:
    """The :class:`Point` whose directory name is ``key``."""
    for pt in points(cfg):
        if (pt.system, pt.seed, pt.key) == (system, int(seed), key):
            return pt
    raise KeyError(f"no point {system}/seed{seed}/{key} in the config")


def point_index(pts: list[Point]) -> dict[tuple[str, int, str], Point]:
    """{(system, seed, directory name): point} of ``pts``, for a lookup per job."""
    return {(pt.system, pt.seed, pt.key): pt for pt in pts}


#: Keys added after runs existed, by section: a run records each only where it is not the
#: default, so that runs of the defaults keep the parameters, and Snakemake's params
#: trigger, that they had before the keys existed.
RECORDED_IF_CHANGED = {
    "contact": ("shear_history", "rotation"),
    "vibrate": ("contact_forces",),
    "engine": ("wall_style",),  # the plugin's walls give LAMMPS's own numbers
}


def recorded(section: str, values: dict[str, Any]) -> dict[str, Any]:
    """Config ``section``'s ``values`` as a run records them: the keys of
    :data:`RECORDED_IF_CHANGED` only where they are not the schema's default."""
    late = RECORDED_IF_CHANGED.get(section, ())
    return {k: v for k, v in values.items() if k not in late or v != default(section, k)}


def relax_params(cfg: dict[str, Any], system: str, seed: int) -> dict[str, Any]:
    """Everything that determines the relaxed pile of ``system`` and ``seed`` (not Γ, f)."""
    sysc = cfg["systems"][system]
    r_min, r_max = radius_bounds(cfg["particles"])
    return {
        "system": system,
        "seed": int(seed),
        "W": float(sysc["W"]),
        "N": int(sysc["N"]),
        "walls": sysc["walls"],
        "insert_height": insert_height(cfg, system),
        "particles": dict(cfg["particles"]),
        "radius_min": r_min,
        "radius_max": r_max,
        "contact": recorded("contact", cfg["contact"]),
        "gravity": float(cfg["gravity"]),
        "timestep": float(cfg["timestep"]),
        "accuracy": cfg["accuracy"],
        "relax": dict(cfg["relax"]),
        "engine": {**recorded("engine", cfg["engine"]), "frame": engine_frame(
            cfg["engine"], cfg["vibrate"]["checkpoint_periods"] > 0)},
        "guards": dict(cfg["guards"]),
    }


def vibrate_params(cfg: dict[str, Any], point: Point) -> dict[str, Any]:
    """Everything that determines one vibrated run, including the derived plate motion."""
    params = relax_params(cfg, point.system, point.seed)
    amplitude = physics.plate_amplitude(point.gamma, point.f, params["gravity"])
    spp = steps_per_period(point.f, params["timestep"])
    vib = cfg["vibrate"]
    params.update(
        {
            "Gamma": point.gamma,
            "f": point.f,
            "branch": point.branch,
            "starts_from": (prev.key if (prev := previous_point(cfg, point)) else "relaxed pile"),
            "amplitude": amplitude,
            "peak_plate_speed": physics.peak_plate_speed(amplitude, point.f),
            "phase_convention": physics.PLATE_PHASE_CONVENTION,
            "steps_per_period": spp,
            "steps": run_steps(vib["periods"], point.f, params["timestep"]),
            "series_every": max(1, round(vib["series_interval"] / params["timestep"])),
            "dump_every": max(1, spp // vib["dumps_per_period"]),
            "checkpoint_every": round(vib["checkpoint_periods"] * spp),
            "vibrate": recorded("vibrate", vib),
        }
    )
    return params


def runtime_minutes(cfg: dict[str, Any], system: str, steps: int) -> int:
    """Scheduler runtime (minutes) of an engine job of ``steps`` steps of ``system``."""
    res = cfg["resources"]
    seconds = cfg["systems"][system]["N"] * steps * res["particle_step_seconds"]
    seconds /= cfg["engine"]["mpi_ranks"]
    return max(res["min_runtime_minutes"], math.ceil(res["runtime_factor"] * seconds / 60))


def job_priority(cfg: dict[str, Any], system: str, steps: int) -> int:
    """Scheduling priority of an engine job of ``steps`` steps of ``system``: its cost in
    millions of particle-steps. Longest jobs first: on a few cores, a long job started
    last would set the wall time alone."""
    return int(cfg["systems"][system]["N"] * steps // 1_000_000)


def pile_priorities(cfg: dict[str, Any], pts: list[Point]
                    ) -> tuple[dict[Point, int], dict[tuple[str, int], int]]:
    """(each point's :func:`job_priority`, each (system, seed) pile's: one more than its
    longest point, so that a pile is made before any point runs). One pass over ``pts``."""
    steps = {f: run_steps(cfg["vibrate"]["periods"], f, cfg["timestep"])
             for f in {pt.f for pt in pts}}
    point = {pt: job_priority(cfg, pt.system, steps[pt.f]) for pt in pts}
    pile: dict[tuple[str, int], int] = {}
    for pt, prio in point.items():
        pile[pt.system, pt.seed] = max(pile.get((pt.system, pt.seed), 0), prio)
    return point, {k: 1 + v for k, v in pile.items()}


def cores_warning(cfg: dict[str, Any], cores: int | None) -> str | None:
    """A warning when an engine job asks for more MPI ranks than Snakemake has cores
    (each such job then waits for cores it cannot get, or oversubscribes them)."""
    ranks = cfg["engine"]["mpi_ranks"]
    if cores is None or ranks <= cores:
        return None
    return (f"granwave: engine.mpi_ranks = {ranks} exceeds the {cores} cores Snakemake was "
            f"given (--cores {cores}): each engine job is scaled down to {cores} threads by "
            f"Snakemake while mpirun still starts {ranks} ranks; set engine.mpi_ranks <= "
            f"{cores} or give more cores")
