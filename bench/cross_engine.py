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
    .venv/bin/python bench/cross_engine.py --smoke --out DIR   # tiny scenes, 2e-6 s
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.events import collision_intervals  # noqa: E402
from analysis.pipeline import analyse_run  # noqa: E402
from analysis.readers import read_series  # noqa: E402
from bench.common import (  # noqa: E402
    bench_parser,
    output_dir,
    relaxed_pile,
    scene_config,
    vibrate_point,
    write_results,
)
from decks.verification import binary_collision, sliding_disk  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402
from granwave.plan import relax_params  # noqa: E402

ENGINES = ("lammps", "liggghts")
M = float(physics.disk_mass(0.1, 5.0))
E_PW = physics.restitution(1e7, 1e4, M)


@dataclass(frozen=True)
class Sizes:
    """The single disk's doubling scan, run length and transient (s), the main system
    (W, N), its Γ and run length, its relaxation and the timestep (None: the config's
    defaults), and the bisection tolerance of the exact ball's first doubling."""

    scan: tuple[float, ...] = field(
        default_factory=lambda: tuple(np.round(np.arange(3.0, 3.401, 0.05), 3)))
    single_periods: float = 25.0
    single_transient: float = 0.5
    main: tuple[float, int] = (16.0, 800)
    main_gammas: tuple[float, ...] = (2.0, 3.0, 4.0)
    main_periods: float = 10.0
    relax_steps: int | None = None
    timestep: float | None = None
    tol: float = 1e-4

    def top(self, engine: str, **keys: Any) -> dict[str, Any]:
        """Top-level config keys of a scene on ``engine`` (``keys`` added)."""
        return {"engine": {"name": engine}, **keys,
                **({"timestep": self.timestep} if self.timestep else {})}

    def single_cfg(self, engine: str) -> dict[str, Any]:
        """The single disk's validated config on ``engine`` (the mean radius)."""
        return scene_config({"W": 1.0, "N": 1, "Gamma": [4.5, *self.scan], "f": [10.0]},
                            **self.top(engine, particles={"radius_std": 0.0},
                                       relax={"steps": 100_000},
                                       vibrate={"periods": self.single_periods}))

    def main_cfg(self, engine: str) -> dict[str, Any]:
        """The main system's validated config on ``engine``."""
        width, n = self.main
        relax = {"relax": {"steps": self.relax_steps}} if self.relax_steps else {}
        return scene_config({"W": width, "N": n, "Gamma": list(self.main_gammas), "f": [10.0]},
                            **self.top(engine, vibrate={"periods": self.main_periods}, **relax))


#: Seconds: one scan Γ, a 30-disk main system at one Γ, 3 periods each at dt = 2e-6 s.
SMOKE = Sizes(scan=(3.4,), single_periods=3.0, single_transient=0.1, main=(2.0, 30),
              main_gammas=(3.0,),
              main_periods=3.0, relax_steps=100_000, timestep=2e-6, tol=0.2)


def contact_checks(engine: str, root: Path, size: Sizes) -> dict[str, float]:
    """Binary collisions (disk–disk, disk–plate) and the sliding disk on ``engine``."""
    cfg = scene_config({"W": 1.0, "N": 1, "Gamma": [3.0], "f": [10.0]}, **size.top(engine))
    p = relax_params(cfg, "bench", 1)
    pp = binary_collision(p, root / "pp", 0.1, 0.1)
    pw = binary_collision(p, root / "pw", 0.1, None)
    slide = sliding_disk(p, root / "slide", v0=5.0)
    early = slide["t"] < 0.005
    return {"e_pp": pp["e"], "t_pp_over_tc": pp["duration"] / pp["t_c"],
            "e_pw": pw["e"], "t_pw_over_tc": pw["duration"] / pw["t_c"],
            "slide_decel": -np.polyfit(slide["t"][early], slide["vx"][early], 1)[0],
            "slide_final": float(slide["vx"][slide["t"] > 0.02].mean())}


def single_disk(engine: str, gamma: float, root: Path, size: Sizes) -> dict[str, object]:
    """The single disk on ``engine`` at Γ: its last 10 landing intervals."""
    cfg = size.single_cfg(engine)
    restart = relaxed_pile(cfg, root / f"one_{engine}")
    run = root / f"one_{engine}_G{gamma:g}"
    vibrate_point(cfg, restart, gamma, 10.0, run)
    s = read_series(run / "series.txt")
    iv = collision_intervals(s["t"], s["p"], M * 981.0, gamma, 0.1,
                             transient=size.single_transient)[-10:]
    return {"engine": engine, "Gamma": gamma, "intervals": iv}


def main_point(engine: str, gamma: float, root: Path, size: Sizes) -> dict[str, object]:
    """The main system on ``engine`` at Γ: its observables and steps per second."""
    cfg = size.main_cfg(engine)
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


def figure(mains: list[dict], gammas: Sequence[float], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(gammas), 1, sharex=True, figsize=(7, 7), squeeze=False)
    for ax, gamma in zip(axes[:, 0], gammas, strict=True):
        for m in mains:
            if m["Gamma"] == gamma:
                ax.plot(m["U_curve"][:, 0], m["U_curve"][:, 1], lw=0.8, label=m["engine"])
        ax.set_ylabel(f"U/(2πAf), Γ={gamma:g}")
        ax.legend(frameon=False, fontsize=8)
    axes[-1, 0].set_xlabel("t / T")
    axes[0, 0].set_title("Main system on both engines")
    fig.savefig(out / "cross_engine.png", dpi=150, bbox_inches="tight")
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """Every comparison on both engines; write ``cross_engine.*``."""
    args = bench_parser(__doc__).parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        contacts = {e: contact_checks(e, root / e, size) for e in ENGINES}
        for e in ENGINES:  # relax each engine's piles once, before the fan-out: two
            # workers relaxing the same folder on demand race (the second one's pack
            # finds the first one's pack.data.part gone)
            relaxed_pile(size.single_cfg(e), root / f"one_{e}")
            relaxed_pile(size.main_cfg(e), root / f"main_{e}")
        with ProcessPoolExecutor(2) as pool:
            ones = [pool.submit(single_disk, e, g, root, size)
                    for e in ENGINES for g in (4.5, *size.scan)]
            mains = [pool.submit(main_point, e, g, root, size)
                     for e in ENGINES for g in size.main_gammas]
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
                     "value": float(g45.max()) if g45.size else np.nan,
                     "reference": float(exact.max())})
        doubled = [o["Gamma"] for o in mine
                   if o["Gamma"] in size.scan and bb.alternation(o["intervals"]) > 1e-2]
        rows.append({"quantity": "single disk first doubling Γ (grid 0.05)", "engine": e,
                     "value": min(doubled) if doubled else float("nan"),
                     "reference": bb.first_period_doubling(E_PW, 3.0, 3.4, tol=size.tol)})
        for m in (m for m in mains if m["engine"] == e):
            g = m["Gamma"]
            errors = {"peak_U": "peak_U_err", "collision_velocity": "collision_velocity_err",
                      "tau_over_T": "tau_err_over_T"}
            rows += [{"quantity": f"{q} at Γ={g:g}", "engine": e, "value": m[q],
                      "error": m[err]} for q, err in errors.items()]
            rows.append({"quantity": f"wave state at Γ={g:g}", "engine": e,
                         "value": m["wave_state"]})
            rows.append({"quantity": f"steps/s, {size.main[1]} disks, Γ={g:g}", "engine": e,
                         "value": m["steps_per_s"]})
    table = pd.DataFrame(rows)
    figure(mains, size.main_gammas, out)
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
    write_results("cross_engine", table, "\n".join(lines), out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
