"""The checks a schema cannot express: each needs several values of a config at once.

:func:`problems` runs every section's check on a config with its defaults filled and
returns one message per problem (the key, its value, what would be valid); an empty list
is a config that can run. The minimums used, and why, are the constants below; the model
behind them: docs/model.md.
"""

from __future__ import annotations

import math
from statistics import NormalDist
from typing import Any

from granwave import physics
from granwave.engines import ENGINES, engine
from granwave.figure_choices import FIGURE_GAMMAS
from granwave.runs import INDEPENDENT, point_key
from granwave.scene import (
    IMPACT_SPEED_FACTOR,
    analysis_memory_mb,
    analysis_shape,
    free_fall_time,
    insert_height,
    max_gamma_for_overlap,
    mean_disk_area,
    mean_disk_mass,
    plate_contact,
    radius_bounds,
    run_steps,
    shortest_contact,
    steps_per_period,
)
from granwave.schema import default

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


def problems(cfg: dict[str, Any]) -> list[str]:
    """Every section's problems with ``cfg`` (defaults filled), in :data:`SECTIONS` order;
    with radii that can be ≤ 0 only that one, since every other check needs the radii."""
    return _particle_problems(cfg) or [p for check in SECTIONS for p in check(cfg)]


def _particle_problems(cfg: dict[str, Any]) -> list[str]:
    """A truncation of the radius distribution that allows radii ≤ 0."""
    p = cfg["particles"]
    r_min, _ = radius_bounds(p)
    if r_min > 0:
        return []
    return [f"config key 'particles.radius_cut_sigma' = {p['radius_cut_sigma']!r} allows radius "
            f"{p['radius_mean']} - {p['radius_cut_sigma']}*{p['radius_std']} = {r_min:.4g} <= 0"]


def _timestep_problems(cfg: dict[str, Any]) -> list[str]:
    """A timestep that does not resolve the shortest contact (or an overdamped contact)."""
    r_min, _ = radius_bounds(cfg["particles"])
    try:
        steps = shortest_contact(cfg) / cfg["timestep"]
    except ValueError as err:
        return [f"config key 'contact.gamma_n' = {cfg['contact']['gamma_n']!r}: {err}"]
    need = cfg["guards"]["min_steps_per_contact"]
    if steps >= need:
        return []
    return [f"config key 'timestep' = {cfg['timestep']!r} resolves the shortest contact "
            f"({shortest_contact(cfg):.3g} s, two disks of radius {r_min:.3g}) in "
            f"{steps:.3g} steps < guards.min_steps_per_contact = {need!r}"]


def _system_problems(cfg: dict[str, Any]) -> list[str]:
    """A box, an insertion region or a sweep that a system cannot have."""
    problems: list[str] = []
    p = cfg["particles"]
    _, r_max = radius_bounds(p)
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
    return problems


def _engine_problems(cfg: dict[str, Any]) -> list[str]:
    """What the chosen engine cannot do (granwave/engines.py): a frame, checkpoints, a
    shear-history rule, ranks."""
    problems: list[str] = []
    eng, rec = cfg["engine"], engine(cfg["engine"]["name"])
    if eng["frame"] != "auto" and eng["frame"] not in rec.frames:
        problems.append(f"config key 'engine.frame' = {eng['frame']!r} is impossible with "
                        f"{rec.name}: {rec.frames_why} (use {' or '.join(rec.frames)} or auto)")
    if cfg["vibrate"]["checkpoint_periods"] > 0:
        if not rec.checkpoints:
            able = " or ".join(n for n, e in ENGINES.items() if e.checkpoints)
            problems.append(f"config key 'vibrate.checkpoint_periods' = "
                            f"{cfg['vibrate']['checkpoint_periods']!r}: checkpoints need the "
                            f"{able} engine")
        elif eng["frame"] == "lab":
            problems.append("config key 'engine.frame' = 'lab' cannot be checkpointed: a "
                            "restarted wiggle restarts its phase (use plate or auto)")
    if cfg["vibrate"]["contact_forces"] and not rec.contact_forces:
        able = " or ".join(n for n, e in ENGINES.items() if e.contact_forces)
        problems.append(f"config key 'vibrate.contact_forces' = true is impossible with "
                        f"{rec.name}: {rec.contact_forces_why} (use false with {rec.name}, "
                        f"or engine.name: {able})")
    rule = cfg["contact"]["shear_history"]
    if rule not in rec.shear_histories:
        able = " or ".join(n for n, e in ENGINES.items() if rule in e.shear_histories)
        problems.append(f"config key 'contact.shear_history' = {rule!r} is impossible with "
                        f"{rec.name}: {rec.shear_histories_why} (use "
                        f"{' or '.join(map(repr, rec.shear_histories))} with {rec.name}, or "
                        f"engine.name: {able})")
    if rule == "total" and eng["wall_style"] == "lammps" and rec.name == "lammps":
        problems.append("config key 'engine.wall_style' = 'lammps' cannot run "
                        "contact.shear_history: total (LAMMPS's own wall rescales the shear "
                        "displacement; use plugin, the default)")
    if rec.max_ranks is not None and eng["mpi_ranks"] > rec.max_ranks:
        ranks = "one rank" if rec.max_ranks == 1 else f"at most {rec.max_ranks} ranks"
        problems.append(f"config key 'engine.mpi_ranks' = {eng['mpi_ranks']!r}: the "
                        f"{rec.name} engine runs on {ranks}")
    return problems


def _bin_problems(cfg: dict[str, Any]) -> list[str]:
    """A field bin wider than a system's box."""
    width = cfg["analysis"]["bin_width"]
    return [f"config key 'analysis.bin_width' = {width!r} is wider than the box of system "
            f"'{name}' (W = {sysc['W']!r} cm): its fields would be one bin; use a bin "
            f"width of at most W (the default {default('analysis', 'bin_width')} cm is "
            "two mean diameters)"
            for name, sysc in cfg["systems"].items() if width > sysc["W"]]


def _figure_problems(cfg: dict[str, Any]) -> list[str]:
    """Figure choices that name a system or a Γ the config does not have."""
    problems: list[str] = []
    fig = cfg["figures"]
    if fig["tube_system"] is not None and fig["tube_system"] not in cfg["systems"]:
        problems.append(f"config key 'figures.tube_system' = {fig['tube_system']!r} is not one "
                        f"of the systems ({', '.join(cfg['systems'])})")
    if fig["system"] not in cfg["systems"]:
        problems.append(
            f"config key 'figures.system' = {fig['system']!r} is not one of the systems "
            f"({', '.join(cfg['systems'])})"
        )
        return problems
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
                f"of {1.0 / max(too_fast):.3g} s ({steps_per_period(max(too_fast), dt)} steps), "
                f"shorter than {MIN_CONTACTS_PER_PERIOD} mean disk–plate contacts "
                f"({MIN_CONTACTS_PER_PERIOD} x {contact:.3g} s): the plate would move during "
                f"an impact; use f <= {1.0 / need:.4g} Hz"
            )
    uneven = sorted({f for sysc in cfg["systems"].values() for f in sysc["f"]
                     if steps_per_period(f, dt) % vib["dumps_per_period"]})
    if uneven:
        problems.append(
            f"config key 'vibrate.dumps_per_period' = {vib['dumps_per_period']!r} does not "
            f"divide the steps of a period at f = {uneven!r} Hz (timestep {dt:g} s: "
            f"{[steps_per_period(f, dt) for f in uneven]} steps): the snapshots would drift "
            "through the period, and the wave analysis folds them onto one; choose an f "
            "whose period is a multiple of dumps_per_period steps"
        )
    f_max = max(f for sysc in cfg["systems"].values() for f in sysc["f"])
    steps = steps_per_period(f_max, dt)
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
        spp = steps_per_period(f, dt)
        steps, every = run_steps(vib["periods"], f, dt), max(1, spp // vib["dumps_per_period"])
        if steps < every:
            problems.append(
                f"config key 'vibrate.periods' = {vib['periods']!r} runs {steps} steps at "
                f"f = {f:g} Hz, less than one snapshot interval ({every} steps, "
                f"vibrate.dumps_per_period = {vib['dumps_per_period']}): the analysis would "
                "see no vibrated snapshot"
            )
            break
    return problems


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
        steps = run_steps(cfg["vibrate"]["periods"], f, cfg["timestep"])
        if steps > MAX_RUN_STEPS:
            problems.append(
                f"config key 'vibrate.periods' = {cfg['vibrate']['periods']!r} runs {steps} "
                f"steps at f = {f:g} Hz and timestep {cfg['timestep']:g} s, more than the "
                f"engine's largest step count {MAX_RUN_STEPS} (2^31 - 1): use fewer periods "
                "or a larger timestep")
    p = cfg["particles"]
    accept = math.erf(p["radius_cut_sigma"] / math.sqrt(2.0))
    if p["radius_std"] > 0 and accept < MIN_RADIUS_ACCEPTANCE:
        cut = NormalDist().inv_cdf((1.0 + MIN_RADIUS_ACCEPTANCE) / 2.0)  # √2 erf⁻¹(p)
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
            f"{floor:g} cm (the default {default('analysis', 'bin_width')} cm is two mean "
            "diameters)")
        return problems  # the memory estimate below would only repeat it
    limit = cfg["resources"]["mem_mb"]
    for name, sysc in cfg["systems"].items():
        fields, buffers = analysis_memory_mb(cfg, name)
        if fields + buffers <= limit:
            continue
        frames, bins, _ = analysis_shape(cfg, name)
        cause = (f"{bins} bins of analysis.bin_width = {width!r} "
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


#: Every section's check after the radii's, in the order their messages are listed.
SECTIONS = (_timestep_problems, _system_problems, _steady_problems, _engine_problems,
            _branch_problems, _period_problems, _impact_problems, _limit_problems,
            _relax_problems, _bin_problems, _figure_problems)
