"""Load, validate and resolve a granwave configuration.

``load_config`` is called by the Snakefile before any job is scheduled: a bad key or value
raises :class:`ConfigError` naming every offending key and value, and what would be
valid, so nothing starts and nothing already computed is touched. The schema
(``schema.yaml``) owns every default; the checks that need several values at once (the
contacts, the period, the impacts, the bins, the figures) are here, with the minimums they
use and why. ``layered_config`` builds the raw config of a Snakemake call (config file
plus ``--config`` overrides). The model behind the checks: docs/model.md.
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
from granwave.yamlio import YamlError, load_yaml, read_config_file

SCHEMA_PATH = Path(__file__).with_name("schema.yaml")
#: The measured speed-against-error front of the timestep, written by bench/timestep.py.
FRONT_PATH = Path(__file__).resolve().parent.parent / "bench" / "results" / "timestep_front.csv"

#: Random sequential insertion of disks jams near area fraction 0.547; stay clearly below.
MAX_PACK_FRACTION = 0.45
#: A vibration period must last at least this many mean disk–plate contacts: the pile's
#: impacts are short events of the drive (the bouncing-ball picture the analysis relies
#: on), so the plate's phase may advance by at most 2π/10 during one contact. With the
#: paper's contact law (5.2e-4 s) this allows f up to 190 Hz.
MIN_CONTACTS_PER_PERIOD = 10
#: The in-engine series must sample a mean disk–plate contact at least this often, so that
#: p(t) resolves each impact's force peak (the default 5e-5 s gives 10 samples).
MIN_SERIES_PER_CONTACT = 4
#: The impact speed of a disk on the plate is estimated as this many times the plate's
#: peak speed 2πAf: the pile leaves the plate at most at 2πAf upwards and, its flight
#: being close to symmetric, comes back down at about that speed while the plate rises at
#: up to 2πAf to meet it.
IMPACT_SPEED_FACTOR = 2.0


class ConfigError(ValueError):
    """Invalid configuration; the message lists each offending key and value."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid granwave config:\n  - " + "\n  - ".join(problems))

    def __reduce__(self):  # raised in a worker process: keep the list of problems
        return (ConfigError, (self.problems,))


@cache
def schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a granwave config."""
    return yaml.safe_load(SCHEMA_PATH.read_text())


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "<top level>"


#: What the top level of a config must name, with an example.
NO_SYSTEMS = ("config key 'systems' is missing: a config names at least one system, e.g. "
              "systems: {main: {W: 16.0, N: 800, Gamma: [2.0, 3.0], f: [10.0]}}")


def _describe(error: jsonschema.ValidationError, texts: dict[tuple, str] | None = None) -> str:
    """One line per schema violation: the dotted key, the value, what was expected.

    ``texts``: the original text of values read as numbers (see :func:`_coerce_numbers`).
    """
    where = tuple(error.absolute_path)
    if texts and where in texts:
        return (f"config key '{_key(where)}' = {texts[where]!r} (read as the number "
                f"{error.instance!r}): {error.message}")
    if error.validator == "required" and not where and "'systems'" in error.message:
        return NO_SYSTEMS
    if "propertyNames" in error.schema_path:
        name = str(error.instance)
        shown = name if len(name) <= 40 else f"{name[:37]}... ({len(name)} characters)"
        return (f"system name {shown!r} under '{_key(where)}' cannot name a folder "
                "(results/<name>/): it must start with a letter, hold only letters, digits, "
                "_ and -, and be at most 64 characters long")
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
    hint = ""
    if (error.validator == "type" and isinstance(error.instance, str)
            and _wants(error.schema) & {"number", "integer"}):
        hint = (" (write a plain decimal number: YAML 1.2 reads forms such as 5:00:00 "
                "as text, not as base 60)")
    return (f"config key '{_key(error.absolute_path)}' = {error.instance!r}: "
            f"{error.message}{hint}")


def yaml_value(text: str) -> Any:
    """``text`` typed as a YAML 1.2 value (number, bool, null, list, mapping or string).

    Raises
    ------
    ConfigError
        If ``text`` is a mapping that repeats a key.
    """
    try:
        return load_yaml(text)
    except YamlError as err:
        if "is given again" in str(err):
            raise ConfigError([str(err)]) from None
        return text


def _wants(node_schema: dict[str, Any]) -> set[str]:
    kind = node_schema.get("type", [])
    return {kind} if isinstance(kind, str) else set(kind)


def _coerce_numbers(node: Any, node_schema: dict[str, Any], path: tuple,
                    texts: dict[tuple, str]) -> Any:
    """``node`` with numbers written as text (``"1e-6"``: YAML 1.1 reads ``1e-6`` and
    ``1e6`` as strings) turned into numbers where the schema wants one; an integral value
    (also one written as a float, 1.0e+6) becomes an int where the schema wants an
    integer. ``texts`` records the original text of each converted value (by path) for
    the error messages."""
    wants = _wants(node_schema)
    if (isinstance(node, float) and "integer" in wants and "number" not in wants
            and node.is_integer()):
        return int(node)  # 1.0e+6 where a count is wanted: the decks need an integer
    if isinstance(node, str) and wants & {"number", "integer"}:
        try:
            value = float(node.strip().replace("_", ""))
        except ValueError:
            return node
        texts[path] = node
        if "integer" in wants and value.is_integer():
            return int(value)
        return value
    if isinstance(node, dict):
        props = node_schema.get("properties", {})
        extra = node_schema.get("additionalProperties")
        out = {}
        for key, value in node.items():
            sub = props.get(key, extra if isinstance(extra, dict) else {})
            out[key] = _coerce_numbers(value, sub, (*path, key), texts)
        return out
    if isinstance(node, list) and isinstance(node_schema.get("items"), dict):
        return [_coerce_numbers(v, node_schema["items"], (*path, i), texts)
                for i, v in enumerate(node)]
    return node


def _non_finite(node: Any, path: tuple = ()) -> list[tuple]:
    """Paths of every NaN or infinite number in ``node`` (YAML .nan, .inf)."""
    if isinstance(node, float) and not math.isfinite(node):
        return [path]
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _non_finite(v, (*path, k))]
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _non_finite(v, (*path, i))]
    return []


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
    problems += _branch_problems(cfg)
    problems += _period_problems(cfg)
    problems += _impact_problems(cfg)
    problems += _limit_problems(cfg)
    problems += _relax_problems(cfg)
    width = cfg["analysis"]["bin_width"]
    for name, sysc in cfg["systems"].items():
        if width > sysc["W"]:
            problems.append(
                f"config key 'analysis.bin_width' = {width!r} is wider than the box of system "
                f"'{name}' (W = {sysc['W']!r} cm): its fields would be one bin; use a bin "
                f"width of at most W (the default {_default('analysis', 'bin_width')} cm is "
                "two mean diameters)"
            )
    fig = cfg["figures"]
    if fig["tube_system"] is not None and fig["tube_system"] not in cfg["systems"]:
        problems.append(f"config key 'figures.tube_system' = {fig['tube_system']!r} is not one "
                        f"of the systems ({', '.join(cfg['systems'])})")
    if fig["system"] not in cfg["systems"]:
        problems.append(
            f"config key 'figures.system' = {fig['system']!r} is not one of the systems "
            f"({', '.join(cfg['systems'])})"
        )
    else:
        swept = cfg["systems"][fig["system"]]["Gamma"]
        for key in FIGURE_GAMMAS:
            wanted = fig[key] if isinstance(fig[key], list) else [fig[key]]
            missing = [g for g in wanted if g not in swept]
            if missing:
                problems.append(
                    f"config key 'figures.{key}' = {fig[key]!r}: {missing!r} not in "
                    f"systems.{fig['system']}.Gamma = {swept!r} (leave the key out to use "
                    "the nearest swept Γ)"
                )
    return problems


def _branch_problems(cfg: dict[str, Any]) -> list[str]:
    """A continuation chain needs whole periods (the plate is back at rest, y = v = 0,
    where the next point's motion starts) and a down branch needs the up branch."""
    problems = []
    periods = cfg["vibrate"]["periods"]
    for name, sysc in cfg["systems"].items():
        chained = [b for b in sysc["branches"] if b != INDEPENDENT]
        if "down" in chained and "up" not in chained:
            problems.append(f"config key 'systems.{name}.branches' = {sysc['branches']!r}: "
                            "down starts from the up branch's final state; add up")
        if chained and float(periods) != round(periods):
            problems.append(f"config key 'vibrate.periods' = {periods!r} must be a whole "
                            f"number for the continuation branches of system '{name}' "
                            "(each point must end with the plate at rest, where the next starts)")
    return problems


def _default(*path: str) -> Any:
    node = schema()
    for key in path:
        node = node["properties"][key]
    return node["default"]


def mean_disk_mass(particles: dict[str, Any]) -> float:
    """<m> (g) of a disk: ρ <π a²>."""
    return particles["areal_density"] * mean_disk_area(particles)


def plate_contact(cfg: dict[str, Any]) -> float:
    """Duration (s) of a mean disk's contact with the plate (m_e = <m>): 5.2e-4 s with the
    paper's contact law."""
    c = cfg["contact"]
    return physics.contact_time(c["k_n"], c["gamma_n"], mean_disk_mass(cfg["particles"]))


def _period_problems(cfg: dict[str, Any]) -> list[str]:
    """Each vibration period resolved by the contacts, the series and the dumps."""
    try:
        contact = plate_contact(cfg)
    except ValueError:
        return []  # an overdamped contact is reported with contact.gamma_n
    problems: list[str] = []
    dt, vib = cfg["timestep"], cfg["vibrate"]
    need = MIN_CONTACTS_PER_PERIOD * contact
    for name, sysc in cfg["systems"].items():
        too_fast = [f for f in sysc["f"] if 1.0 / f < need]
        if too_fast:
            problems.append(
                f"config key 'systems.{name}.f' = {sysc['f']!r}: {too_fast!r} Hz give periods "
                f"of {1.0 / max(too_fast):.3g} s ({round(1.0 / (max(too_fast) * dt))} steps), "
                f"shorter than {MIN_CONTACTS_PER_PERIOD} mean disk–plate contacts "
                f"({MIN_CONTACTS_PER_PERIOD} x {contact:.3g} s): the plate would move during "
                f"an impact; use f <= {1.0 / need:.4g} Hz"
            )
    uneven = sorted({f for sysc in cfg["systems"].values() for f in sysc["f"]
                     if round(1.0 / (f * dt)) % vib["dumps_per_period"]})
    if uneven:
        problems.append(
            f"config key 'vibrate.dumps_per_period' = {vib['dumps_per_period']!r} does not "
            f"divide the steps of a period at f = {uneven!r} Hz (timestep {dt:g} s: "
            f"{[round(1.0 / (f * dt)) for f in uneven]} steps): the snapshots would drift "
            "through the period, and the wave analysis folds them onto one; choose an f "
            "whose period is a multiple of dumps_per_period steps"
        )
    f_max = max(f for sysc in cfg["systems"].values() for f in sysc["f"])
    steps = round(1.0 / (f_max * dt))
    if vib["dumps_per_period"] > steps:
        problems.append(
            f"config key 'vibrate.dumps_per_period' = {vib['dumps_per_period']!r} exceeds the "
            f"{steps} steps of a period at f = {f_max:g} Hz and timestep = {dt:g} s: at most "
            "one snapshot per step"
        )
    if vib["series_interval"] > contact / MIN_SERIES_PER_CONTACT:
        problems.append(
            f"config key 'vibrate.series_interval' = {vib['series_interval']!r} s samples a "
            f"mean disk–plate contact ({contact:.3g} s) fewer than {MIN_SERIES_PER_CONTACT} "
            f"times: p(t) would miss impacts; use at most {contact / MIN_SERIES_PER_CONTACT:.3g}"
            " s"
        )
    for f in sorted({f for sysc in cfg["systems"].values() for f in sysc["f"]}):
        spp = round(1.0 / (f * dt))
        steps, every = round(vib["periods"] * spp), max(1, spp // vib["dumps_per_period"])
        if steps < every:
            problems.append(
                f"config key 'vibrate.periods' = {vib['periods']!r} runs {steps} steps at "
                f"f = {f:g} Hz, less than one snapshot interval ({every} steps, "
                f"vibrate.dumps_per_period = {vib['dumps_per_period']}): the analysis would "
                "see no vibrated snapshot"
            )
            break
    return problems


def max_gamma_for_overlap(cfg: dict[str, Any], f: float) -> float:
    """Largest Γ at ``f`` (Hz) whose estimated impact overlap stays within the guard.

    A mean disk (mass <m>, radius <a>) hitting the plate at speed v sinks in by about
    v sqrt(<m>/k_n) (an undamped spring; damping only shortens it), with v at most
    :data:`IMPACT_SPEED_FACTOR` × 2πAf = factor × Γ g / (2πf). The guard
    ``guards.max_overlap_fraction`` bounds the overlap in radii.
    """
    p = cfg["particles"]
    squeeze = math.sqrt(mean_disk_mass(p) / cfg["contact"]["k_n"])  # s
    v_max = cfg["guards"]["max_overlap_fraction"] * p["radius_mean"] / squeeze
    return v_max / IMPACT_SPEED_FACTOR * 2.0 * math.pi * f / cfg["gravity"]


def _impact_problems(cfg: dict[str, Any]) -> list[str]:
    """Γ values whose impacts would press a disk through the plate (the overlap guard)."""
    problems: list[str] = []
    p, guard = cfg["particles"], cfg["guards"]["max_overlap_fraction"]
    squeeze = math.sqrt(mean_disk_mass(p) / cfg["contact"]["k_n"])
    for name, sysc in cfg["systems"].items():
        for f in sysc["f"]:
            limit = max_gamma_for_overlap(cfg, f)
            bad = [g for g in sysc["Gamma"] if g > limit]
            if not bad:
                continue
            g = max(bad)
            v0 = physics.peak_plate_speed(physics.plate_amplitude(g, f, cfg["gravity"]), f)
            depth = IMPACT_SPEED_FACTOR * v0 * squeeze
            problems.append(
                f"config key 'systems.{name}.Gamma' = {sysc['Gamma']!r}: at Γ = {g:g}, "
                f"f = {f:g} Hz the plate's peak speed 2πAf is {v0:.3g} cm/s and a mean disk "
                f"landing at up to {IMPACT_SPEED_FACTOR:g}x that sinks about "
                f"{depth:.3g} cm = {depth / p['radius_mean']:.3g} radii into the plate "
                f"(v sqrt(m/k_n)) > guards.max_overlap_fraction = {guard:g}: use Γ <= "
                f"{limit:.3g} at this f (or raise guards.max_overlap_fraction)"
            )
    return problems


#: LAMMPS counts the steps of one ``run`` (and every interval) in a signed 32-bit int.
MAX_RUN_STEPS = 2**31 - 1
#: The relaxation must last at least this many free-fall times from the top of the
#: insertion region, sqrt(2 h / g): the disks first fall, then bounce and settle (the
#: default pile needs about 2.5: its rms speed stays below 1e-2 cm/s from 0.25 s on).
MIN_RELAX_FALL_TIMES = 1.5
#: Rejection sampling of the truncated Gaussian radii keeps erf(cut/√2) of its draws;
#: below this fraction the pack job would spin (cut 1e-9 keeps 1 draw in 10⁹).
MIN_RADIUS_ACCEPTANCE = 0.01
#: A field bin narrower than this many mean radii holds less than one disk per layer:
#: its V_x, m and h are single disks' or empty, and the bins multiply the memory.
MIN_BIN_RADII = 1.0
#: The analysis of one run holds about this many copies of its four binned fields
#: (frames × bins float64: the per-frame rows, their stack, the figures' normalised
#: copies); measured 2.35 GB for 401 frames × 40 000 bins.
FIELD_COPIES = 5


def analysis_memory_mb(cfg: dict[str, Any], system: str) -> tuple[float, float]:
    """Estimated peak memory (MB) of analysing one run of ``system``: (its binned fields
    over every snapshot, the c(t) buffers of ``analysis.autocorrelation_periods``, which
    hold that many periods of every disk's v_x, twice, and a row per snapshot)."""
    sysc, vib, opts = cfg["systems"][system], cfg["vibrate"], cfg["analysis"]
    frames = vib["periods"] * vib["dumps_per_period"] + 1
    bins = max(1, math.floor(sysc["W"] / opts["bin_width"]))
    lag = opts["autocorrelation_periods"] * vib["dumps_per_period"] + 1
    fields = 8.0 * FIELD_COPIES * 4 * frames * bins / 1e6
    return fields, 8.0 * 2 * lag * (2 * sysc["N"] + frames) / 1e6


def _limit_problems(cfg: dict[str, Any]) -> list[str]:
    """Values that pass every range but cannot work: step counts past the engine's
    integers, radii that cannot be sampled, bins narrower than a disk, an analysis
    larger than a job's memory."""
    problems: list[str] = []
    for key in ("steps", "thermo_every"):
        if cfg["relax"][key] > MAX_RUN_STEPS:
            problems.append(f"config key 'relax.{key}' = {cfg['relax'][key]!r} exceeds the "
                            f"engine's largest step count {MAX_RUN_STEPS} (2^31 - 1)")
    for f in sorted({f for sysc in cfg["systems"].values() for f in sysc["f"]}):
        steps = round(cfg["vibrate"]["periods"] * round(1.0 / (f * cfg["timestep"])))
        if steps > MAX_RUN_STEPS:
            problems.append(
                f"config key 'vibrate.periods' = {cfg['vibrate']['periods']!r} runs {steps} "
                f"steps at f = {f:g} Hz and timestep {cfg['timestep']:g} s, more than the "
                f"engine's largest step count {MAX_RUN_STEPS} (2^31 - 1): use fewer periods "
                "or a larger timestep")
    p = cfg["particles"]
    accept = math.erf(p["radius_cut_sigma"] / math.sqrt(2.0))
    if p["radius_std"] > 0 and accept < MIN_RADIUS_ACCEPTANCE:
        cut = math.sqrt(2.0) * _erfinv(MIN_RADIUS_ACCEPTANCE)
        problems.append(
            f"config key 'particles.radius_cut_sigma' = {p['radius_cut_sigma']!r} keeps "
            f"{accept:.3g} of the Gaussian's draws (erf(cut/√2)): the packing would redraw "
            f"nearly every radius; use radius_cut_sigma >= {cut:.3g}, or radius_std: 0 for "
            "disks of one size")
    width, floor = cfg["analysis"]["bin_width"], MIN_BIN_RADII * p["radius_mean"]
    if width < floor:
        problems.append(
            f"config key 'analysis.bin_width' = {width!r} cm is narrower than "
            f"{MIN_BIN_RADII:g} mean disk radius ({floor:g} cm): a bin would hold less than "
            "one disk per layer, so its fields are single disks or empty; use at least "
            f"{floor:g} cm (the default {_default('analysis', 'bin_width')} cm is two mean "
            "diameters)")
        return problems  # the memory estimate below would only repeat it
    limit = cfg["resources"]["mem_mb"]
    for name, sysc in cfg["systems"].items():
        fields, buffers = analysis_memory_mb(cfg, name)
        if fields + buffers <= limit:
            continue
        frames = cfg["vibrate"]["periods"] * cfg["vibrate"]["dumps_per_period"] + 1
        cause = (f"{math.floor(sysc['W'] / width)} bins of analysis.bin_width = {width!r} "
                 f"across systems.{name}.W = {sysc['W']!r} x {frames:g} snapshots of 4 fields"
                 if fields >= buffers else
                 f"c(t) buffers of analysis.autocorrelation_periods = "
                 f"{cfg['analysis']['autocorrelation_periods']!r} periods of every disk's "
                 f"v_x, systems.{name}.N = {sysc['N']!r}")
        problems.append(
            f"system '{name}': analysing one run would need about {fields + buffers:.0f} MB "
            f"({cause}), more than resources.mem_mb = {limit}; change those keys (or fewer "
            "vibrate.periods or dumps_per_period), or raise resources.mem_mb")
    return problems


def _erfinv(y: float) -> float:
    """Inverse of math.erf on (0, 1), by bisection (only the bound of a message)."""
    lo, hi = 0.0, 10.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.erf(mid) < y else (lo, mid)
    return 0.5 * (lo + hi)


def free_fall_time(cfg: dict[str, Any], system: str) -> float:
    """Time (s) a disk takes to fall from the top of the insertion region to the plate."""
    return math.sqrt(2.0 * insert_height(cfg, system) / cfg["gravity"])


def _relax_problems(cfg: dict[str, Any]) -> list[str]:
    """A relaxation too short for the disks to reach the plate and settle."""
    problems: list[str] = []
    duration = cfg["relax"]["steps"] * cfg["timestep"]
    for name in cfg["systems"]:
        fall = free_fall_time(cfg, name)
        if duration >= MIN_RELAX_FALL_TIMES * fall:
            continue
        need = math.ceil(MIN_RELAX_FALL_TIMES * fall / cfg["timestep"])
        hint = (" (gravity is in cm/s²: 981 on Earth, not 9.81)" if cfg["gravity"] < 100
                else "")
        problems.append(
            f"config key 'relax.steps' = {cfg['relax']['steps']!r} at timestep = "
            f"{cfg['timestep']:g} s settles system '{name}' for {duration:.3g} s, shorter "
            f"than {MIN_RELAX_FALL_TIMES:g} x its free fall from the insertion height "
            f"({insert_height(cfg, name):.3g} cm: sqrt(2h/g) = {fall:.3g} s with gravity = "
            f"{cfg['gravity']:g}){hint}: the vibration would start from falling disks; use "
            f"relax.steps >= {need} (or a lower insert_height, a larger relax.pack_fraction)")
    return problems


#: The figure keys that name Γ values of the figure system.
FIGURE_GAMMAS = ("U_t_gammas", "U_a_gammas", "c_t_gammas", "spacetime_gamma")


def nearest(wanted: list[float], available: list[float]) -> list[float]:
    """The value of ``available`` nearest each of ``wanted`` (the lower one on a tie),
    without repeats, in the order of ``wanted``."""
    out: list[float] = []
    for w in wanted:
        best = min(sorted(available), key=lambda a: abs(a - w))
        if best not in out:
            out.append(best)
    return out


def _resolve_figures(cfg: dict[str, Any], explicit: set[str]) -> None:
    """Fill the figure choices the user left out from the sweep: the first system, and the
    swept Γ nearest each of the schema's (the paper's) values."""
    fig = cfg["figures"]
    if fig["system"] is None:
        fig["system"] = next(iter(cfg["systems"]))
    if fig["system"] not in cfg["systems"]:
        return  # reported by _semantic_problems
    others = [n for n in cfg["systems"] if n != fig["system"]]
    if fig["tube_system"] is None and others:
        fig["tube_system"] = min(others, key=lambda n: cfg["systems"][n]["W"])
    swept = cfg["systems"][fig["system"]]["Gamma"]
    for key in FIGURE_GAMMAS:
        if key in explicit:
            continue
        if isinstance(fig[key], list):
            fig[key] = nearest(fig[key], swept)
        else:
            fig[key] = nearest([fig[key]], swept)[0]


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


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` laid on ``base``: mappings merge key by key, anything else replaces."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _typed(value: Any) -> Any:
    """A ``--config`` value with its text leaves typed as YAML (Snakemake leaves nested
    values as text: ``vibrate={periods: 5}`` arrives as {'periods': '5'})."""
    if isinstance(value, str):
        return yaml_value(value)
    if isinstance(value, dict):
        return {k: _typed(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_typed(v) for v in value]
    return value


def layered_config(files: list[str | Path], overrides: dict[str, Any] | None) -> dict[str, Any]:
    """The raw config of a Snakemake call: ``files`` (``--configfile``, else config.yaml)
    merged in order, then the ``--config`` overrides on top, their values typed as YAML.

    Raises
    ------
    ConfigError
        If the result names no systems.
    """
    raw: dict[str, Any] = {}
    for path in files:
        try:
            loaded = read_config_file(path) or {}
        except YamlError as err:
            raise ConfigError([str(err)]) from None
        if not isinstance(loaded, dict):
            raise ConfigError([f"{path}: a config is a mapping of keys to values"])
        raw = _merge(raw, loaded)
    raw = _merge(raw, _typed(dict(overrides or {})))
    if "systems" not in raw:
        names = ", ".join(str(p) for p in files) or "no config file"
        raise ConfigError([f"{NO_SYSTEMS} (read: {names}"
                           f"{' and --config ' + ', '.join(overrides) if overrides else ''})"])
    return raw


def _key_problems(node: Any, path: tuple = ()) -> list[str]:
    """Keys that are not text (YAML reads ``true`` as a boolean, ``2024`` as a number):
    a system name or a key must be a string."""
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _key_problems(v, (*path, i))]
    if not isinstance(node, dict):
        return []
    problems = []
    for key, value in node.items():
        if not isinstance(key, str):
            kind = {"bool": "boolean", "int": "number", "float": "number"}.get(
                type(key).__name__, type(key).__name__)
            problems.append(
                f"config key {key!r} under {_key(path)} was read as a {kind}, not as text "
                f"(a system name and every key must be text): quote it, e.g. "
                f"'{str(key).lower() if isinstance(key, bool) else key}':")
        problems += _key_problems(value, (*path, str(key)))
    return problems


def _get(node: Any, path: tuple) -> Any:
    for key in path:
        node = node[key]
    return node


def load_config(source: dict[str, Any] | str | Path) -> dict[str, Any]:
    """Validate a config (a mapping or a YAML path) and return it with defaults filled.

    Raises
    ------
    ConfigError
        Listing every unknown key, wrong type, out-of-range or inconsistent value.
    """
    if isinstance(source, str | Path):
        try:
            raw = read_config_file(source) or {}
        except YamlError as err:
            raise ConfigError([str(err)]) from None
    else:
        raw = copy.deepcopy(dict(source))
    if not isinstance(raw, dict):
        raise ConfigError([f"a config is a mapping of keys to values, not {raw!r}"])
    problems = _key_problems(raw)
    if problems:
        raise ConfigError(problems)
    texts: dict[tuple, str] = {}
    raw = _coerce_numbers(raw, schema(), (), texts)
    bad_numbers = _non_finite(raw)
    problems = [f"config key '{_key(p)}' = {texts.get(p, _get(raw, p))!r} is not a finite "
                "number (.nan, .inf): every number must be finite" for p in bad_numbers]
    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(raw), key=lambda e: list(map(str, e.absolute_path)))
    problems += [_describe(e, texts) for e in errors
                 if tuple(e.absolute_path) not in bad_numbers]
    if problems:
        raise ConfigError(problems)
    explicit_dt = "timestep" in raw
    explicit_figures = set(raw.get("figures", {}))
    _fill_defaults(raw, schema())
    _resolve_figures(raw, explicit_figures)
    if raw["accuracy"] is not None:
        if explicit_dt:
            raise ConfigError([f"config keys 'timestep' = {raw['timestep']!r} and 'accuracy' = "
                               f"{raw['accuracy']!r}: set one of them, not both"])
        try:
            raw["timestep"], _ = timestep_for_accuracy(raw["accuracy"])
        except ValueError as err:
            raise ConfigError([f"config key 'accuracy' = {raw['accuracy']!r}: {err}"]) from err
    problems = _semantic_problems(raw)
    if raw["accuracy"] is not None:
        problems = [_via_accuracy(raw, p) if "timestep" in p else p for p in problems]
    if problems:
        raise ConfigError(problems)
    return raw


def _via_accuracy(cfg: dict[str, Any], problem: str, front: Path = FRONT_PATH) -> str:
    """A problem with the timestep that ``accuracy`` chose, said of ``accuracy`` with the
    accuracies whose timestep resolves the shortest contact."""
    import csv

    with front.open() as fh:
        rows = sorted((float(r["max_rel_err"]), float(r["dt"])) for r in csv.DictReader(fh))
    need = cfg["guards"]["min_steps_per_contact"]
    unusable = [err for err, dt in rows if shortest_contact(cfg) / dt < need]
    valid = ""
    if problem.startswith("config key 'timestep'") and unusable:
        valid = (f"; use accuracy < {min(unusable):.3g} (larger accuracies choose a timestep "
                 "that does not resolve the contacts)")
    return (f"config key 'accuracy' = {cfg['accuracy']!r} chooses the measured timestep "
            f"{cfg['timestep']:g} s (bench/results/timestep_front.csv), and then: "
            f"{problem}{valid}")


#: How a point of a sweep starts (systems.<name>.branches): from the relaxed pile, or
#: from the final state of the previous point of a continuation chain in Γ.
INDEPENDENT = "independent"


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
        base = point_key(self.gamma, self.f)
        return base if self.branch == INDEPENDENT else f"{base}_{self.branch}"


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


def find_point(cfg: dict[str, Any], system: str, seed: int, key: str) -> Point:
    """The :class:`Point` whose directory name is ``key``."""
    for pt in points(cfg):
        if (pt.system, pt.seed, pt.key) == (system, int(seed), key):
            return pt
    raise KeyError(f"no point {system}/seed{seed}/{key} in the config")


def point_index(pts: list[Point]) -> dict[tuple[str, int, str], Point]:
    """{(system, seed, directory name): point} of ``pts``, for a lookup per job."""
    return {(pt.system, pt.seed, pt.key): pt for pt in pts}


def pile_priorities(cfg: dict[str, Any], pts: list[Point]
                    ) -> tuple[dict[Point, int], dict[tuple[str, int], int]]:
    """(each point's :func:`job_priority`, each (system, seed) pile's: one more than its
    longest point, so that a pile is made before any point runs). One pass over ``pts``."""
    steps = {f: round(cfg["vibrate"]["periods"] * round(1.0 / (f * cfg["timestep"])))
             for f in {pt.f for pt in pts}}
    point = {pt: job_priority(cfg, pt.system, steps[pt.f]) for pt in pts}
    pile: dict[tuple[str, int], int] = {}
    for pt, prio in point.items():
        pile[pt.system, pt.seed] = max(pile.get((pt.system, pt.seed), 0), prio)
    return point, {k: 1 + v for k, v in pile.items()}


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
            "branch": point.branch,
            "starts_from": (prev.key if (prev := previous_point(cfg, point)) else "relaxed pile"),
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
