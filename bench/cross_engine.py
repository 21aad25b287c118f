"""The same scene on LAMMPS and LIGGGHTS: where they agree, and by how much they differ.

- binary collisions of mean disks (e_pp, e_pw, contact time) against the closed form;
- the sliding test (deceleration against μg, final speed against 2/3 v0);
- the single disk's landing intervals at Γ = 4.5 against the exact ball, and the first
  period doubling on a Γ grid;
- the main system (W = 16, N = 800, 10 periods) at Γ = 2, 3, 4: peak U, collision
  velocity, τ/T and the wave state; plus each engine's steps per second on that deck.
LAMMPS runs in the lab frame (wiggling plate), LIGGGHTS in the plate frame. Writes
results/cross_engine.{csv,json,md} and cross_engine.png.

    .venv/bin/python bench/cross_engine.py     # about 15 minutes on 2 cores
"""

from __future__ import annotations

import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.events import collision_intervals  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from analysis.readers import read_series  # noqa: E402
from bench.common import RESULTS, relaxed_pile, scene_config, vibrate_point, write_results  # noqa: E402
from decks.verification import binary_collision, sliding_disk  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402
from granwave.plan import relax_params  # noqa: E402

ENGINES = ("lammps", "liggghts")
MAIN_GAMMAS = (2.0, 3.0, 4.0)
SCAN = tuple(np.round(np.arange(3.0, 3.401, 0.05), 3))
M = float(physics.disk_mass(0.1, 5.0))
E_PW = physics.restitution(1e7, 1e4, M)


def contact_checks(engine: str, root: Path) -> dict[str, float]:
    cfg = scene_config({"W": 1.0, "N": 1, "Gamma": [3.0], "f": [10.0]},
                       engine={"name": engine})
    p = relax_params(cfg, "bench", 1)
    pp = binary_collision(p, root / "pp", 0.1, 0.1)
    pw = binary_collision(p, root / "pw", 0.1, None)
    slide = sliding_disk(p, root / "slide", v0=5.0)
    early = slide["t"] < 0.005
    return {"e_pp": pp["e"], "t_pp_over_tc": pp["duration"] / pp["t_c"],
            "e_pw": pw["e"], "t_pw_over_tc": pw["duration"] / pw["t_c"],
            "slide_decel": -np.polyfit(slide["t"][early], slide["vx"][early], 1)[0],
            "slide_final": float(slide["vx"][slide["t"] > 0.02].mean())}


def single_disk(engine: str, gamma: float, root: Path) -> dict[str, object]:
    cfg = scene_config({"W": 1.0, "N": 1, "Gamma": [4.5, *SCAN], "f": [10.0]},
                       engine={"name": engine}, particles={"radius_std": 0.0},
                       relax={"steps": 100_000}, vibrate={"periods": 25})
    restart = relaxed_pile(cfg, root / f"one_{engine}")
    run = root / f"one_{engine}_G{gamma:g}"
    vibrate_point(cfg, restart, gamma, 10.0, run)
    s = read_series(run / "series.txt")
    iv = collision_intervals(s["t"], s["p"], M * 981.0, gamma, 0.1, transient=0.5)[-10:]
    return {"engine": engine, "Gamma": gamma, "intervals": iv}


def main_point(engine: str, gamma: float, root: Path) -> dict[str, object]:
    cfg = scene_config({"W": 16.0, "N": 800, "Gamma": list(MAIN_GAMMAS), "f": [10.0]},
                       engine={"name": engine}, vibrate={"periods": 10})
    restart = relaxed_pile(cfg, root / f"main_{engine}")
    run = root / f"main_{engine}_G{gamma:g}"
    summary = vibrate_point(cfg, restart, gamma, 10.0, run)
    obs = analyse_run(run, cfg["analysis"])
    u = pd.read_csv(run / "U_p.csv")
    return {"engine": engine, "Gamma": gamma, "steps_per_s": summary["steps_per_s"],
            **{k: obs[k] for k in ("peak_U", "peak_U_err", "collision_velocity",
                                   "collision_velocity_err", "tau_over_T", "tau_err_over_T",
                                   "wave_state")},
            "U_curve": u[u["t_over_T"] <= 4][["t_over_T", "U"]].to_numpy()}


def figure(mains: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(MAIN_GAMMAS), 1, sharex=True, figsize=(7, 7))
    for ax, gamma in zip(axes, MAIN_GAMMAS, strict=True):
        for m in mains:
            if m["Gamma"] == gamma:
                ax.plot(m["U_curve"][:, 0], m["U_curve"][:, 1], lw=0.8, label=m["engine"])
        ax.set_ylabel(f"U/(2πAf), Γ={gamma:g}")
        ax.legend(frameon=False, fontsize=8)
    axes[-1].set_xlabel("t / T")
    axes[0].set_title("Main system on both engines (800 disks)")
    fig.savefig(RESULTS / "cross_engine.png", dpi=150, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        contacts = {e: contact_checks(e, root / e) for e in ENGINES}
        for e in ENGINES:  # relax each engine's piles once, before the fan-out
            relaxed_pile(scene_config({"W": 16.0, "N": 800, "Gamma": list(MAIN_GAMMAS),
                                       "f": [10.0]}, engine={"name": e}), root / f"main_{e}")
        with ProcessPoolExecutor(2) as pool:
            ones = [pool.submit(single_disk, e, g, root) for e in ENGINES for g in (4.5, *SCAN)]
            mains = [pool.submit(main_point, e, g, root) for e in ENGINES for g in MAIN_GAMMAS]
            ones = [f.result() for f in ones]
            mains = [f.result() for f in mains]
    exact = bb.landing_intervals(4.5, E_PW)[-10:]
    for e in ENGINES:
        c = contacts[e]
        rows += [
            {"quantity": "e_pp", "engine": e, "value": c["e_pp"],
             "reference": physics.restitution(1e7, 1e4, M / 2)},
            {"quantity": "e_pw", "engine": e, "value": c["e_pw"], "reference": E_PW},
            {"quantity": "disk-disk contact time / t_c", "engine": e,
             "value": c["t_pp_over_tc"], "reference": 1.0},
            {"quantity": "sliding deceleration (cm/s²)", "engine": e,
             "value": c["slide_decel"], "reference": 0.2 * 981.0},
            {"quantity": "rolling speed (cm/s)", "engine": e, "value": c["slide_final"],
             "reference": 5.0 * 2 / 3},
        ]
        mine = [o for o in ones if o["engine"] == e]
        g45 = next(o for o in mine if o["Gamma"] == 4.5)["intervals"]
        rows.append({"quantity": "single disk long flight at Γ=4.5 (T)", "engine": e,
                     "value": float(g45.max()), "reference": float(exact.max())})
        doubled = [o["Gamma"] for o in mine
                   if o["Gamma"] in SCAN and bb.alternation(o["intervals"]) > 1e-2]
        rows.append({"quantity": "single disk first doubling Γ (grid 0.05)", "engine": e,
                     "value": min(doubled) if doubled else float("nan"),
                     "reference": bb.first_period_doubling(E_PW, 3.0, 3.4)})
        for m in (m for m in mains if m["engine"] == e):
            g = m["Gamma"]
            errors = {"peak_U": "peak_U_err", "collision_velocity": "collision_velocity_err",
                      "tau_over_T": "tau_err_over_T"}
            rows += [{"quantity": f"{q} at Γ={g:g}", "engine": e, "value": m[q],
                      "error": m[err]} for q, err in errors.items()]
            rows.append({"quantity": f"wave state at Γ={g:g}", "engine": e,
                         "value": m["wave_state"]})
            rows.append({"quantity": f"steps/s, 800 disks, Γ={g:g}", "engine": e,
                         "value": m["steps_per_s"]})
    table = pd.DataFrame(rows)
    figure(mains)
    wide = table.pivot_table(index="quantity", columns="engine", values="value",
                             aggfunc="first", sort=False)
    ref = table.groupby("quantity", sort=False)["reference"].first()
    lines = ["# LAMMPS against LIGGGHTS, the same scene", "",
             "| quantity | LAMMPS | LIGGGHTS | reference |", "| --- | --- | --- | --- |"]
    for q, r in wide.iterrows():
        def fmt(v):
            return f"{v:.4g}" if isinstance(v, float | int | np.floating) else str(v)
        lines.append(f"| {q} | {fmt(r['lammps'])} | {fmt(r['liggghts'])} | "
                     f"{fmt(ref.get(q, float('nan')))} |")
    write_results("cross_engine", table, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
