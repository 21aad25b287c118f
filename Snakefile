# granwave — the DAG: pack → relax (once per system, seed) → vibrate (every Γ × f)
# → analyse → aggregate → figures, and the exact ball's reference for Fig. 12 beside them
# (it needs only the config). Only wiring lives here; the logic is in granwave/,
# decks/ and analysis/, which the tests call directly.
import contextlib
import sys
import warnings
from pathlib import Path

from snakemake.exceptions import WorkflowError

from granwave.config import ConfigError, layered_config, load_config
from granwave.plan import (
    cores_warning,
    pile_priorities,
    point_index,
    points,
    previous_point,
    relax_params,
    runtime_minutes,
    vibrate_params,
)
from granwave import formats as F
from granwave import runs
from granwave.preflight import check_writable
from granwave.yamlio import config_entries, duplicate_overrides
from decks import stages, stop
from analysis import ball_reference, figure_registry, pipeline, sweep

stop.watch()  # a job step notes SIGTERM and runs on: its stages then start no engine
stop.defer_snakemake_stop()  # Snakemake's SIGTERM handler can deadlock (decks/stop.py)

# `--configfile X` replaces config.yaml instead of being merged into it, so a profile
# never inherits systems it does not name; `--config key=value` overrides are laid on top
# of whichever file is read, their values typed as YAML.
if workflow.is_main_process and (repeated := duplicate_overrides(config_entries(sys.argv))):
    raise ConfigError(repeated)  # Snakemake keeps a repeated --config key's last value
CFG = load_config(layered_config(  # raises ConfigError naming each bad key before any job
    workflow.overwrite_configfiles or ["config.yaml"], dict(workflow.config_settings.config)))
POINTS = points(CFG)
POINT = point_index(POINTS)  # {(system, seed, key): point}: one lookup per job, not a scan
RUN = f"results/{runs.RUN}"  # a point's folder (granwave/runs.py)
PILE = f"results/{runs.PILE}"
SKIPPED = figure_registry.skipped(CFG)  # figures with nothing to show: {stem: why}
FIGURES = figure_registry.figure_files("figures", SKIPPED)
if workflow.is_main_process:  # job processes parse this file again: warn once
    for stem, why in SKIPPED.items():
        print(f"granwave: figure {stem} skipped: {why}", file=sys.stderr)
    try:
        cores = workflow.cores
    except WorkflowError:  # a cluster run without --cores: no local cap to check against
        cores = None
    if (message := cores_warning(CFG, cores)):
        print(message, file=sys.stderr)

wildcard_constraints:
    system=runs.SYSTEM_PATTERN,
    seed=runs.SEED_PATTERN,
    point=runs.POINT_PATTERN,


def logged(path, func, *args):
    """Call ``func(*args)`` with its output and warnings sent to the job's log file."""
    with open(path, "w") as fh, contextlib.redirect_stdout(fh), contextlib.redirect_stderr(fh):
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.showwarning = lambda m, c, f, n, file=None, line=None: print(
                warnings.formatwarning(m, c, f, n, line), file=fh, end="")
            return func(*args)


def run_dir(pt):
    return str(runs.run_dir(Path("results"), pt.system, pt.seed, pt.key))


if workflow.is_main_process:  # before any job: Snakemake's own OSError is a traceback
    check_writable([Path(run_dir(pt)) for pt in POINTS] + [Path("figures")])


def point_of(w):
    return POINT[w.system, int(w.seed), w.point]


def start_state(w):
    """The restart a point starts from: the relaxed pile, or on a continuation branch the
    previous point's final state."""
    prev = previous_point(CFG, point_of(w))
    if prev is None:
        return str(runs.pile_dir(Path("results"), w.system, w.seed) / F.RELAX_DIR / F.RELAX_RESTART)
    return f"{run_dir(prev)}/{F.FINAL}"


# what a scheduler is asked for (profiles/slurm); estimated from the measured engine cost
ENGINE_RESOURCES = {"mem_mb": CFG["resources"]["mem_mb"],
                    "cpus_per_task": CFG["engine"]["mpi_ranks"]}


def relax_minutes(w):
    return runtime_minutes(CFG, w.system, CFG["relax"]["steps"])


def vibrate_minutes(w):
    pt = point_of(w)
    return runtime_minutes(CFG, pt.system, vibrate_params(CFG, pt)["steps"])


# longest engine jobs first; a run's analysis right after it; a pile before its points
PRIORITY, PILE_PRIORITY = pile_priorities(CFG, POINTS)


def vibrate_priority(w):
    return PRIORITY[point_of(w)]


def pile_priority(w):
    return PILE_PRIORITY[w.system, int(w.seed)]


report: "report/workflow.rst"


rule all:
    input:
        [f"results/{table}" for table in F.SWEEP_TABLES.values()],
        FIGURES,


rule pack:
    output:
        data=f"{PILE}/{F.PACK_DATA}",
        meta=f"{PILE}/{F.PACK_META}",
    log:
        f"{PILE}/pack.log",
    params:
        p=lambda w: relax_params(CFG, w.system, int(w.seed)),
    priority: pile_priority
    run:
        logged(log[0], stages.pack, params.p, Path(output.data), Path(output.meta))


rule relax:
    input:
        f"{PILE}/{F.PACK_DATA}",
    output:
        restart=f"{PILE}/{F.RELAX_DIR}/{F.RELAX_RESTART}",
        summary=f"{PILE}/{F.RELAX_DIR}/{F.RELAX_SUMMARY}",
    log:
        f"{PILE}/{F.RELAX_DIR}/relax.log",
    params:
        p=lambda w: relax_params(CFG, w.system, int(w.seed)),
    threads: CFG["engine"]["mpi_ranks"]
    priority: pile_priority
    resources:
        runtime=relax_minutes,
        **ENGINE_RESOURCES,
    run:
        stages.relax(params.p, Path(input[0]), Path(output.restart).parent)


rule vibrate:
    input:
        start_state,
    output:
        series=f"{RUN}/{F.SERIES}",
        final=f"{RUN}/{F.FINAL}",
        dump=f"{RUN}/{F.DUMP}",
        params=f"{RUN}/{F.PARAMS}",
        summary=f"{RUN}/{F.SUMMARY}",
    log:
        f"{RUN}/log.lammps",
    params:
        p=lambda w: vibrate_params(CFG, point_of(w)),
    threads: CFG["engine"]["mpi_ranks"]
    priority: vibrate_priority
    resources:
        runtime=vibrate_minutes,
        **ENGINE_RESOURCES,
    run:
        stages.vibrate(params.p, Path(input[0]), Path(output.summary).parent)


rule analyse:
    input:
        rules.vibrate.output,
    output:
        [f"{RUN}/{name}" for name in pipeline.RUN_OUTPUTS],
    log:
        f"{RUN}/analyse.log",
    params:
        opts=CFG["analysis"],
    priority: vibrate_priority
    run:
        logged(log[0], pipeline.analyse_run, Path(output[0]).parent, params.opts)


rule aggregate:
    input:
        [f"{run_dir(pt)}/{F.OBSERVABLES}" for pt in POINTS],
    output:
        **{name: report(f"results/{table}", category="Tables")
           for name, table in F.SWEEP_TABLES.items()},
    log:
        "results/aggregate.log",
    run:
        logged(log[0], sweep.aggregate, [Path(p) for p in input], *map(Path, output))


# Fig. 12's exact ball needs only the config: a job of its own at the lowest priority, so
# that it fills a core the engine jobs leave idle instead of holding up the figures job
rule exact_ball:
    output:
        f"results/{F.EXACT_BALL}",
    log:
        "results/exact_ball.log",
    params:
        reference=lambda w: ball_reference.for_config(CFG),
    priority: -1
    run:
        logged(log[0], ball_reference.write, *params.reference, Path(output[0]))


rule figures:
    input:
        table=f"results/{F.AGGREGATE}",
        runs=[f"{run_dir(pt)}/{name}" for pt in POINTS for name in pipeline.RUN_OUTPUTS],
        ball=[] if "fig12_tube_flights" in SKIPPED else [f"results/{F.EXACT_BALL}"],
    output:
        [report(p, category="Figures") for p in FIGURES],
    log:
        "figures/figures.log",
    params:
        fig={**CFG["figures"], "analysis": CFG["analysis"]},
    run:
        logged(log[0], figure_registry.draw_all, Path(input.table), Path("results"), Path("figures"),
               params.fig, SKIPPED)
