"""Why U decays between impacts (issue 20, item 1): dU/dt = z · j, contacts per disk
times the mean horizontal deceleration one contact gives, and its closure.

Runs the points of config/contacts.yaml (the main scene, W = 16, N = 800, f = 10 Hz,
Γ = 2, 3, 4, 4.5, seed 1, dt = 2e-6 s, 34 periods, the first 14 transient; every snapshot
with the per-disk fx and contact counts, ``vibrate.contact_forces``) through
decks/stages, two at a time, into ``bench/out/contact_rate/`` (kept: a run whose
params.json matches is reused), and measures with :mod:`analysis.contact_rate`: per
snapshot z (contacts per disk, the plate's included), j (cm/s²) and z·j; their means per
phase bin over the steady periods; the closure of z·j against dU/dt from the series U(t)
(central differences at its 5e-5 s cadence) over the flight (p ≤ 0.05 M g) with
block-jackknife errors over 5 blocks of periods; beside each run the observables of
analysis/pipeline.py (wave state, τ, τ_decay). Writes::

    bench/results/contact_rate.{csv,json,md,png}    per Γ: flight means of z, j, z·j,
                                                     the closure; the phase curves (json,
                                                     contact_rate_phase.csv, the figure)

    .venv/bin/python bench/contact_rate.py [--config config/contacts.yaml] [--periods P]

``--smoke`` runs a 40-disk pile for one period at two Γ (seconds).
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis import contact_rate as cr  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from bench.common import (  # noqa: E402
    bench_parser,
    made_with,
    output_dir,
    runs_dir,
    write_results,
)
from decks import stages  # noqa: E402
from granwave.config import load_config, read_config_file  # noqa: E402
from granwave.formats import (  # noqa: E402
    PACK_DATA,
    PACK_META,
    PARAMS,
    RELAX_DIR,
    RELAX_RESTART,
    RELAX_SUMMARY,
    SUMMARY,
    read_json,
)
from granwave.plan import Point, relax_params, vibrate_params  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PROFILE = ROOT / "config" / "contacts.yaml"
#: Observables of the run's own analysis kept beside the decomposition.
FROM_RUN = ("wave_state", "tau_over_T", "tau_decay_over_T", "tau_floor_over_T", "peak_U")


#: The default profile's wave states of the main runs at f = 10 Hz (seed 1, 60 periods, dt = 1e-6 s;
#: README): a 34-period run keeps too few steady periods for the classifier's own call.
DEFAULT_STATES = {1.5: "none", 2.0: "f/2", 2.5: "f/2", 3.0: "f/2", 3.5: "f/2", 4.0: "f/4",
                  4.5: "none"}


def smoke_raw() -> dict[str, Any]:
    return {"systems": {"main": {"W": 2.0, "N": 40, "Gamma": [2.0, 3.0], "f": [10.0]}},
            "relax": {"steps": 300000},
            "vibrate": {"periods": 1.0, "contact_forces": True},
            "analysis": {"transient": 0, "min_steady_periods": 0.05},
            "figures": {"system": "main", "U_t_gammas": [3.0], "U_a_gammas": [3.0],
                        "c_t_gammas": [3.0], "spacetime_gamma": 3.0}}


def relax_pile(cfg: dict[str, Any], system: str, seed: int, work: Path) -> Path:
    """Pack and relax one pile (reused where its params match); the restart."""
    params = relax_params(cfg, system, seed)
    pile = work / f"{system}_seed{seed}"
    restart = pile / RELAX_DIR / RELAX_RESTART
    meta = pile / PACK_META
    if restart.exists() and made_with(meta, params):
        return restart
    pile.mkdir(parents=True, exist_ok=True)
    stages.pack(params, pile / PACK_DATA, meta)
    stages.relax(params, pile / PACK_DATA, pile / RELAX_DIR)
    return restart


def vibrate(cfg: dict[str, Any], point: Point, restart: Path, work: Path
            ) -> tuple[Path, float]:
    """Vibrate one point (reused where params.json and summary.json say it is this run);
    the run folder and the engine's wall time (s)."""
    params = vibrate_params(cfg, point)
    run = work / f"{point.system}_seed{point.seed}" / f"G{point.gamma:g}_f{point.f:g}"
    if (run / SUMMARY).exists() and made_with(run / PARAMS, params):
        return run, float(read_json(run / SUMMARY).get("wall_s", float("nan")))
    start = time.perf_counter()
    stages.vibrate(params, restart, run)
    return run, time.perf_counter() - start


def measure(cfg: dict[str, Any], point: Point, run: Path, transient: float
            ) -> tuple[dict[str, Any], pd.DataFrame]:
    """One run's row (flight means, closure, the run's own observables) and phase table."""
    res = cr.run_contact_rate(run, transient)
    scale = res.period_s / res.v0  # a rate in cm/s² -> v0 per period
    g = cfg["gravity"]
    fl = res.flight
    whole = cr.closure(res.rates.zj, res.measured, res.rates.z, res.rates.z_plate,
                       np.ones_like(res.in_flight), res.period)
    contact = cr.closure(res.rates.zj, res.measured, res.rates.z, res.rates.z_plate,
                         ~res.in_flight, res.period)
    n_bins = len(res.phase_table["phase"])
    bins = cr.phase_bins(res.phase, n_bins)
    phase_rel, phase_rel_err = cr.phase_closure(res.rates.zj, res.measured, bins,
                                                res.in_flight, res.period)
    u_flight, u_decay = (float(np.mean(res.u[w])) for w in (res.in_flight, res.in_decay))
    rate_flight, k_flight = cr.decay_factors(fl, u_flight, res.period_s)
    rate_decay, k_decay = cr.decay_factors(res.decay, u_decay, res.period_s)
    row: dict[str, Any] = {
        "Gamma": point.gamma, "f": point.f, "seed": point.seed,
        "steady_periods": int(np.floor(res.t.max() / res.period_s - transient + 1e-9)),
        "flight_share": float(np.mean(res.in_flight)), "flight_frames": fl.n_frames,
        "z_flight": fl.z, "z_flight_err": fl.z_err, "z_plate_flight": fl.z_plate,
        "j_flight_over_g": fl.j / g, "j_flight_err_over_g": fl.j_err / g,
        "zj_flight_v0_per_T": fl.zj * scale, "zj_flight_err_v0_per_T": fl.zj_err * scale,
        "dUdt_flight_v0_per_T": fl.measured * scale,
        "dUdt_flight_err_v0_per_T": fl.measured_err * scale,
        "U_flight_over_v0": u_flight / res.v0, "U_flight_cm_s": u_flight,
        # the relative decay rate over the flight, -mean(z j) / mean(U), and the share of U
        # one contact takes, -j/U, both per T (so rate = z k)
        "decay_rate_flight_per_T": rate_flight, "k_flight_per_T": k_flight,
        # from each landing's U peak to the next landing's start: U's decay (as U_a's)
        "decay_share": float(np.mean(res.in_decay)), "z_decay": res.decay.z,
        "z_decay_err": res.decay.z_err, "z_plate_decay": res.decay.z_plate,
        "j_decay_over_g": res.decay.j / g, "j_decay_err_over_g": res.decay.j_err / g,
        "U_decay_cm_s": u_decay,
        "decay_rate_decay_per_T": rate_decay, "k_decay_per_T": k_decay,
        "closure_decay_rel_err": res.decay.rel_err,
        "closure_decay_rel_err_err": res.decay.rel_err_err,
        "closure_decay_bias": res.decay.bias,
        "closure_rel_err": fl.rel_err, "closure_rel_err_err": fl.rel_err_err,
        "closure_bias": fl.bias, "closure_r": fl.r,
        "closure_phase_rel_err": phase_rel, "closure_phase_rel_err_err": phase_rel_err,
        "closure_rel_err_period": whole.rel_err, "closure_r_period": whole.r,
        "z_contact": contact.z, "j_contact_over_g": contact.j / g,
        "zj_contact_v0_per_T": contact.zj * scale,
    }
    try:
        obs = analyse_run(run, cfg["analysis"], cfg["vibrate"]["periods"],
                          run / "analysis")
        row.update({k: obs.get(k) for k in FROM_RUN})
    except Exception as err:  # the decomposition stands without the run's analysis
        row.update({k: None for k in FROM_RUN})
        print(f"{run}: analysis failed: {err}", flush=True)
    tab = res.phase_table
    phase = pd.DataFrame({"Gamma": point.gamma, "phase": tab["phase"], "frames": tab["count"],
                          "z": tab["z"], "z_sem": tab["z_sem"], "z_plate": tab["z_plate"],
                          "j_over_g": tab["j"] / g, "zj_v0_per_T": tab["zj"] * scale,
                          "zj_sem_v0_per_T": tab["zj_sem"] * scale,
                          "dUdt_v0_per_T": tab["measured"] * scale,
                          "dUdt_sem_v0_per_T": tab["measured_sem"] * scale})
    phase["flight_share"] = [float(np.mean(res.in_flight[bins == b])) if np.any(bins == b)
                             else np.nan for b in range(n_bins)]
    return row, phase


def figure(phase: pd.DataFrame, path: Path) -> None:
    gammas = sorted(phase["Gamma"].unique())
    fig, axes = plt.subplots(3, len(gammas), figsize=(3.6 * len(gammas), 8.5), sharex=True,
                             squeeze=False)
    for c, gamma in enumerate(gammas):
        p = phase[phase["Gamma"] == gamma]
        flight = p["flight_share"].to_numpy() > 0.5
        for ax in axes[:, c]:
            for x, fl in zip(p["phase"], flight, strict=True):
                if fl:
                    ax.axvspan(x - 0.5 / len(p), x + 0.5 / len(p), color="0.92", lw=0)
        axes[0, c].plot(p["phase"], p["z"], "k.-", label="z (all)")
        axes[0, c].plot(p["phase"], p["z_plate"], "b.-", label="plate")
        axes[1, c].plot(p["phase"], p["j_over_g"], "r.-")
        axes[2, c].plot(p["phase"], p["dUdt_v0_per_T"], "k-", lw=2, label="dU/dt (series)")
        axes[2, c].plot(p["phase"], p["zj_v0_per_T"], "r.--", label="z·j (forces)")
        axes[0, c].set_title(f"Γ = {gamma:g}")
        axes[2, c].set_xlabel("phase t/T (grey: flight)")
    axes[0, 0].set_ylabel("contacts per disk z")
    axes[1, 0].set_ylabel("j / g (per contact)")
    axes[2, 0].set_ylabel("dU/dt (v0 per T)")
    axes[0, 0].legend(fontsize=7)
    axes[2, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def answer(table: pd.DataFrame) -> str:
    return "\n".join(["Over the flight (p ≤ 0.05 M g):", _answer(table, "flight"), "",
                      "From each U peak to the next landing's start (U's decay):",
                      _answer(table, "decay")])


def _answer(table: pd.DataFrame, window: str) -> str:
    """Which factor, z or j, carries the change of the flight's decay rate between the
    wave runs (f/2) and the others, from the numbers."""
    state = table["state"].astype(str)
    waves, others = table[state == "f/2"], table[state != "f/2"]
    if waves.empty or others.empty:
        waves, others = table.iloc[:1], table.iloc[-1:]
    lines = []
    for _, o in others.iterrows():
        for _, w in waves.iterrows():
            rz = o[f"z_{window}"] / w[f"z_{window}"]
            rk = o[f"k_{window}_per_T"] / w[f"k_{window}_per_T"]
            rj = o[f"j_{window}_over_g"] / w[f"j_{window}_over_g"]
            rl = (o[f"decay_rate_{window}_per_T"]
                  / w[f"decay_rate_{window}_per_T"])
            ru = o[f"U_{window}_cm_s"] / w[f"U_{window}_cm_s"]
            lines.append(f"- Γ = {o['Gamma']:g} ({o['state']}) against Γ = "
                         f"{w['Gamma']:g} ({w['state']}): relative decay rate −z·j/U × "
                         f"{rl:.2f} = z × {rz:.2f} times −j/U × {rk:.2f} (j × {rj:.2f}, U × "
                         f"{ru:.2f}, both in CGS) → "
                         f"{'z' if abs(np.log(abs(rz))) > abs(np.log(abs(rk))) else '−j/U'}"
                         f" changes more")
    return "\n".join(lines)


def profile_name(args) -> str:
    """The profile as the results name it: relative to the repository where inside it."""
    path = Path(args.config).resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser(__doc__)
    parser.add_argument("--config", type=Path, default=PROFILE)
    parser.add_argument("--periods", type=float, help="override vibrate.periods (reduced)")
    parser.add_argument("--gammas", type=float, nargs="+", help="only these Γ")
    args = parser.parse_args(argv)
    out = output_dir(args)
    if args.smoke:
        raw = smoke_raw()
    else:
        raw = read_config_file(args.config)
        if args.periods:
            raw["vibrate"]["periods"] = args.periods
    if args.gammas:
        raw["systems"]["main"]["Gamma"] = args.gammas
    cfg = load_config(raw)
    transient = float(cfg["analysis"]["transient"])
    work = runs_dir(out, "contact_rate")
    system, sysc = "main", cfg["systems"]["main"]
    seed = cfg["seeds"][0]
    t0 = time.perf_counter()
    restart = relax_pile(cfg, system, seed, work)
    relax_s = time.perf_counter() - t0
    summary_file = restart.parent / RELAX_SUMMARY
    if summary_file.exists():  # the relaxation's own time, also where it was reused
        relax_s = float(read_json(summary_file).get("wall_s", relax_s))
    points = [Point(system, seed, g, f) for f in sysc["f"] for g in sysc["Gamma"]]

    def one(pt: Point) -> tuple[dict[str, Any], pd.DataFrame]:
        run, wall = vibrate(cfg, pt, restart, work)
        row, phase = measure(cfg, pt, run, transient)
        row["engine_wall_s"] = wall
        print(f"Γ = {pt.gamma:g}: {wall:.0f} s engine; closure {row['closure_rel_err']:.3f}",
              flush=True)
        return row, phase

    with ThreadPoolExecutor(max_workers=2) as pool:
        done = list(pool.map(one, points))
    table = pd.DataFrame([r for r, _ in done])
    # the run's own wave state where its classifier decided, else the default profile's
    table["state_default_profile"] = [DEFAULT_STATES.get(float(g), "") for g in table["Gamma"]]
    table["state"] = [s if s in ("f/2", "f/4", "other", "none") else d for s, d in
                      zip(table["wave_state"].astype(str), table["state_default_profile"],
                          strict=True)]
    phase = pd.concat([p for _, p in done], ignore_index=True)
    phase.to_csv(out / "contact_rate_phase.csv", index=False)
    figure(phase, out / "contact_rate.png")
    cols = ["Gamma", "wave_state", "state", "steady_periods", "flight_share", "z_flight",
            "z_flight_err", "z_plate_flight", "j_flight_over_g", "j_flight_err_over_g",
            "zj_flight_v0_per_T", "dUdt_flight_v0_per_T", "U_flight_over_v0",
            "decay_rate_flight_per_T", "k_flight_per_T", "closure_rel_err",
            "closure_rel_err_err", "closure_r", "closure_bias", "closure_phase_rel_err",
            "closure_phase_rel_err_err", "closure_rel_err_period", "z_contact",
            "j_contact_over_g", "decay_share", "z_decay", "z_decay_err", "z_plate_decay",
            "j_decay_over_g", "j_decay_err_over_g", "decay_rate_decay_per_T",
            "k_decay_per_T", "closure_decay_rel_err", "closure_decay_rel_err_err",
            "closure_decay_bias", "tau_decay_over_T", "engine_wall_s"]
    summary = "\n".join([
        "# dU/dt = z · j: contact rate × deceleration per contact (issue 20, item 1)",
        "",
        f"Profile {profile_name(args) if not args.smoke else 'smoke'}: {sysc['N']} disks, W = "
        f"{sysc['W']:g} cm, f = {sysc['f']}, dt = {cfg['timestep']:g} s, "
        f"{cfg['vibrate']['periods']:g} periods, steady from {transient:g} T. Relax "
        f"{relax_s:.0f} s; engine wall per point in the table (two at a time). z: contacts "
        "per disk (disk–disk + plate); j: mean sign(v_x) f_x/m per contact, in g; rates "
        "in v0 per T (U is in v0); decay_rate = −z·j/U over the flight (means over its frames), "
        "per T, = z k with k = −j/U the share of U one contact removes per T; flight: "
        "p ≤ 0.05 M g. closure_rel_err: rms(z·j − "
        "dU/dt)/rms(dU/dt) over the flight frames of the steady periods (± jackknife over "
        "5 blocks of periods); _period: over all steady frames.",
        "",
        table[[c for c in cols if c in table]].to_markdown(index=False, floatfmt=".4g"),
        "",
        "## Which factor changes",
        answer(table) if len(table) > 1 else "(one point)",
    ])
    write_results("contact_rate", table, summary,
                  extra={"profile": profile_name(args), "smoke": args.smoke,
                         "relax_s": relax_s, "phase": phase.to_dict("records")}, out=out)
    print(summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
