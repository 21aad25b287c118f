"""Load, validate and resolve a granwave configuration.

``load_config`` is called by the Snakefile before any job is scheduled: a bad key or value
raises :class:`ConfigError` naming every offending key and value, so nothing starts and
nothing already computed is touched. The schema (``schema.yaml``) owns every default.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from granwave import physics

SCHEMA_PATH = Path(__file__).with_name("schema.yaml")
#: The measured speed-against-error front of the timestep, written by bench/timestep.py.
FRONT_PATH = Path(__file__).resolve().parent.parent / "bench" / "results" / "timestep_front.csv"

#: Random sequential insertion of disks jams near area fraction 0.547; stay clearly below.
MAX_PACK_FRACTION = 0.45


class ConfigError(ValueError):
    """Invalid configuration; the message lists each offending key and value."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid granwave config:\n  - " + "\n  - ".join(problems))


@cache
def schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a granwave config."""
    return yaml.safe_load(SCHEMA_PATH.read_text())


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "<top level>"


def _describe(error: jsonschema.ValidationError) -> str:
    """One line per schema violation: the dotted key, the value, what was expected."""
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(allowed))
        where = _key(error.absolute_path)
        keys = ", ".join(f"'{_key([*error.absolute_path, k])}'" for k in extra)
        hint = f" (known keys here: {', '.join(allowed)})" if allowed else ""
        return f"unknown config key {keys} under {where}{hint}"
    if error.validator == "required":
        return f"config key '{_key(error.absolute_path)}': {error.message}"
    if error.validator == "uniqueItems":
        return (
            f"config key '{_key(error.absolute_path)}' = {error.instance!r} "
            "has duplicate entries"
        )
    return f"config key '{_key(error.absolute_path)}' = {error.instance!r}: {error.message}"


def _fill_defaults(node: Any, node_schema: dict[str, Any]) -> None:
    """Insert schema defaults into ``node`` in place, depth first."""
    if not isinstance(node, dict):
        return
    for name, sub in node_schema.get("properties", {}).items():
        if name not in node and "default" in sub:
            node[name] = copy.deepcopy(sub["default"])
        if name in node:
            _fill_defaults(node[name], sub)
    extra = node_schema.get("additionalProperties")
    if isinstance(extra, dict):
        for name, value in node.items():
            if name not in node_schema.get("properties", {}):
                _fill_defaults(value, extra)


def point_key(gamma: float, f: float) -> str:
    """Directory name of one (Γ, f) point, e.g. ``G2.5_f10``."""
    return f"G{gamma:.6g}_f{f:.6g}"


def mean_disk_area(particles: dict[str, Any]) -> float:
    """<π a²> (cm²) of the untruncated Gaussian: π (mean² + std²); truncation changes it <1%."""
    return math.pi * (particles["radius_mean"] ** 2 + particles["radius_std"] ** 2)


def radius_bounds(particles: dict[str, Any]) -> tuple[float, float]:
    """(smallest, largest) radius (cm) the truncated Gaussian can produce."""
    half = particles["radius_cut_sigma"] * particles["radius_std"]
    return particles["radius_mean"] - half, particles["radius_mean"] + half


def insert_height(cfg: dict[str, Any], system: str) -> float:
    """Height (cm) of the insertion region of ``system``: set, or derived from pack_fraction
    (at least two of the largest diameters, so that a very sparse system still fits)."""
    sysc = cfg["systems"][system]
    if "insert_height" in sysc:
        return float(sysc["insert_height"])
    area = sysc["N"] * mean_disk_area(cfg["particles"])
    return max(area / (sysc["W"] * cfg["relax"]["pack_fraction"]),
               4.0 * radius_bounds(cfg["particles"])[1])


def timestep_for_accuracy(accuracy: float, front: Path = FRONT_PATH) -> tuple[float, float]:
    """(largest measured timestep whose error meets ``accuracy``, that error).

    Raises
    ------
    ValueError
        If no measured timestep is that accurate, or the front has not been measured.
    """
    import csv

    if not front.exists():
        raise ValueError(f"no measured timestep front at {front}: run bench/timestep.py")
    with front.open() as fh:
        rows = [(float(r["dt"]), float(r["max_rel_err"])) for r in csv.DictReader(fh)]
    ok = [(dt, err) for dt, err in rows if err <= accuracy]
    if not ok:
        best = min(rows, key=lambda r: r[1])
        raise ValueError(f"no measured timestep is that accurate (best: {best[1]:.3g} at "
                         f"dt = {best[0]:g} s)")
    return max(ok)


def engine_frame(engine: dict[str, Any], checkpointed: bool = False) -> str:
    """The resolved frame ("lab" or "plate") of an ``engine`` config section: auto is the
    plate frame for LIGGGHTS and for checkpointed runs, else the lab frame."""
    if engine["frame"] != "auto":
        return engine["frame"]
    return "plate" if engine["name"] == "liggghts" or checkpointed else "lab"


def shortest_contact(cfg: dict[str, Any]) -> float:
    """Duration (s) of the shortest contact of the scene: two of the smallest disks."""
    r_min, _ = radius_bounds(cfg["particles"])
    m = float(physics.disk_mass(r_min, cfg["particles"]["areal_density"]))
    c = cfg["contact"]
    return physics.contact_time(c["k_n"], c["gamma_n"], physics.reduced_mass(m, m))


def _steady_problems(cfg: dict[str, Any]) -> list[str]:
    """A run length that cannot leave ``analysis.min_steady_periods`` steady periods."""
    periods = cfg["vibrate"]["periods"]
    transient, need = cfg["analysis"]["transient"], cfg["analysis"]["min_steady_periods"]
    if transient == "auto":
        if periods < 2 * need:
            return [f"config key 'vibrate.periods' = {periods!r} is too short for "
                    f"analysis.transient = 'auto' with analysis.min_steady_periods = {need!r}: "
                    f"the transient is searched in the first half, so periods must be at least "
                    f"{2 * need:g} (or set a numeric analysis.transient)"]
    elif periods - transient < need:
        return [f"config key 'vibrate.periods' = {periods!r} leaves {periods - transient:g} "
                f"periods after analysis.transient = {transient!r}; at least "
                f"analysis.min_steady_periods = {need!r} are needed, so periods must be at "
                f"least {transient + need:g}"]
    return []


def _semantic_problems(cfg: dict[str, Any]) -> list[str]:
    """Checks a schema cannot express: they need several values at once."""
    problems: list[str] = []
    p = cfg["particles"]
    r_min, r_max = radius_bounds(p)
    if r_min <= 0:
        problems.append(
            f"config key 'particles.radius_cut_sigma' = {p['radius_cut_sigma']!r} allows radius "
            f"{p['radius_mean']} - {p['radius_cut_sigma']}*{p['radius_std']} = {r_min:.4g} <= 0"
        )
        return problems
    try:
        steps = shortest_contact(cfg) / cfg["timestep"]
    except ValueError as err:
        problems.append(f"config key 'contact.gamma_n' = {cfg['contact']['gamma_n']!r}: {err}")
    else:
        need = cfg["guards"]["min_steps_per_contact"]
        if steps < need:
            problems.append(
                f"config key 'timestep' = {cfg['timestep']!r} resolves the shortest contact "
                f"({shortest_contact(cfg):.3g} s, two disks of radius {r_min:.3g}) in "
                f"{steps:.3g} steps < guards.min_steps_per_contact = {need!r}"
            )
    for name, sysc in cfg["systems"].items():
        if sysc["W"] < 4 * r_max:
            problems.append(
                f"config key 'systems.{name}.W' = {sysc['W']!r} is narrower than two of the "
                f"largest disks (4 * r_max = {4 * r_max:.4g} cm)"
            )
        height = insert_height(cfg, name)
        if height <= 2 * r_max:
            problems.append(
                f"config key 'systems.{name}.insert_height' = {height!r} is not taller than the "
                f"largest disk (2 * r_max = {2 * r_max:.4g} cm)"
            )
        fraction = sysc["N"] * mean_disk_area(p) / (sysc["W"] * height)
        if fraction > MAX_PACK_FRACTION:
            problems.append(
                f"config key 'systems.{name}.N' = {sysc['N']!r} cannot fit the insertion region "
                f"{sysc['W']} x {height:.4g} cm (area fraction {fraction:.3f} > "
                f"{MAX_PACK_FRACTION})"
            )
        keys = [point_key(g, f) for g in sysc["Gamma"] for f in sysc["f"]]
        if len(set(keys)) != len(keys):
            problems.append(
                f"config keys 'systems.{name}.Gamma' = {sysc['Gamma']!r} / "
                f"'systems.{name}.f' = {sysc['f']!r} have values equal to 6 digits"
            )
    problems += _steady_problems(cfg)
    eng = cfg["engine"]
    if eng["name"] == "liggghts" and eng["frame"] == "lab":
        problems.append("config key 'engine.frame' = 'lab' is impossible with liggghts: its "
                        "primitive walls cannot move (use plate or auto)")
    if cfg["vibrate"]["checkpoint_periods"] > 0:
        if eng["name"] != "lammps":
            problems.append(f"config key 'vibrate.checkpoint_periods' = "
                            f"{cfg['vibrate']['checkpoint_periods']!r}: checkpoints need the "
                            "lammps engine")
        elif eng["frame"] == "lab":
            problems.append("config key 'engine.frame' = 'lab' cannot be checkpointed: a "
                            "restarted wiggle restarts its phase (use plate or auto)")
    if eng["name"] == "liggghts" and eng["mpi_ranks"] != 1:
        problems.append(f"config key 'engine.mpi_ranks' = {eng['mpi_ranks']!r}: the liggghts "
                        "engine runs on one rank")
    fig = cfg["figures"]
    if fig["system"] not in cfg["systems"]:
        problems.append(
            f"config key 'figures.system' = {fig['system']!r} is not one of the systems "
            f"({', '.join(cfg['systems'])})"
        )
    else:
        swept = cfg["systems"][fig["system"]]["Gamma"]
        for key in ("U_t_gammas", "U_a_gammas", "c_t_gammas", "spacetime_gamma"):
            wanted = fig[key] if isinstance(fig[key], list) else [fig[key]]
            missing = [g for g in wanted if g not in swept]
            if missing:
                problems.append(
                    f"config key 'figures.{key}' = {fig[key]!r}: {missing!r} not in "
                    f"systems.{fig['system']}.Gamma"
                )
    return problems


def load_config(source: dict[str, Any] | str | Path) -> dict[str, Any]:
    """Validate a config (a mapping or a YAML path) and return it with defaults filled.

    Raises
    ------
    ConfigError
        Listing every unknown key, wrong type, out-of-range or inconsistent value.
    """
    if isinstance(source, str | Path):
        raw = yaml.safe_load(Path(source).read_text()) or {}
    else:
        raw = copy.deepcopy(dict(source))
    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(raw), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        raise ConfigError([_describe(e) for e in errors])
    explicit_dt = "timestep" in raw
    _fill_defaults(raw, schema())
    if raw["accuracy"] is not None:
        if explicit_dt:
            raise ConfigError([f"config keys 'timestep' = {raw['timestep']!r} and 'accuracy' = "
                               f"{raw['accuracy']!r}: set one of them, not both"])
        try:
            raw["timestep"], _ = timestep_for_accuracy(raw["accuracy"])
        except ValueError as err:
            raise ConfigError([f"config key 'accuracy' = {raw['accuracy']!r}: {err}"]) from err
    problems = _semantic_problems(raw)
    if problems:
        raise ConfigError(problems)
    return raw


@dataclass(frozen=True)
class Point:
    """One vibrated run: a system, a seed and a (Γ, f) pair."""

    system: str
    seed: int
    gamma: float
    f: float

    @property
    def key(self) -> str:
        return point_key(self.gamma, self.f)


def points(cfg: dict[str, Any]) -> list[Point]:
    """Every (system, seed, Γ, f) the config asks for, in config order."""
    return [
        Point(name, seed, float(g), float(f))
        for name, sysc in cfg["systems"].items()
        for seed in cfg["seeds"]
        for f in sysc["f"]
        for g in sysc["Gamma"]
    ]


def runtime_minutes(cfg: dict[str, Any], system: str, steps: int) -> int:
    """Scheduler runtime (minutes) of an engine job of ``steps`` steps of ``system``."""
    res = cfg["resources"]
    seconds = cfg["systems"][system]["N"] * steps * res["particle_step_seconds"]
    seconds /= cfg["engine"]["mpi_ranks"]
    return max(res["min_runtime_minutes"], math.ceil(res["runtime_factor"] * seconds / 60))


def find_point(cfg: dict[str, Any], system: str, seed: int, key: str) -> Point:
    """The :class:`Point` whose directory name is ``key``."""
    for pt in points(cfg):
        if (pt.system, pt.seed, pt.key) == (system, int(seed), key):
            return pt
    raise KeyError(f"no point {system}/seed{seed}/{key} in the config")


def relax_params(cfg: dict[str, Any], system: str, seed: int) -> dict[str, Any]:
    """Everything that determines the relaxed pile of ``system`` and ``seed`` (not Γ, f)."""
    sysc = cfg["systems"][system]
    r_min, r_max = radius_bounds(cfg["particles"])
    return {
        "system": system,
        "seed": int(seed),
        "W": float(sysc["W"]),
        "N": int(sysc["N"]),
        "insert_height": insert_height(cfg, system),
        "particles": dict(cfg["particles"]),
        "radius_min": r_min,
        "radius_max": r_max,
        "contact": dict(cfg["contact"]),
        "gravity": float(cfg["gravity"]),
        "timestep": float(cfg["timestep"]),
        "accuracy": cfg["accuracy"],
        "relax": dict(cfg["relax"]),
        "engine": {**cfg["engine"], "frame": engine_frame(
            cfg["engine"], cfg["vibrate"]["checkpoint_periods"] > 0)},
        "guards": dict(cfg["guards"]),
    }


def vibrate_params(cfg: dict[str, Any], point: Point) -> dict[str, Any]:
    """Everything that determines one vibrated run, including the derived plate motion."""
    params = relax_params(cfg, point.system, point.seed)
    amplitude = physics.plate_amplitude(point.gamma, point.f, params["gravity"])
    steps_per_period = round(1.0 / (point.f * params["timestep"]))
    vib = cfg["vibrate"]
    params.update(
        {
            "Gamma": point.gamma,
            "f": point.f,
            "amplitude": amplitude,
            "peak_plate_speed": physics.peak_plate_speed(amplitude, point.f),
            "phase_convention": physics.PLATE_PHASE_CONVENTION,
            "steps_per_period": steps_per_period,
            "steps": round(vib["periods"] * steps_per_period),
            "series_every": max(1, round(vib["series_interval"] / params["timestep"])),
            "dump_every": max(1, steps_per_period // vib["dumps_per_period"]),
            "checkpoint_every": round(vib["checkpoint_periods"] * steps_per_period),
            "vibrate": dict(vib),
        }
    )
    return params
