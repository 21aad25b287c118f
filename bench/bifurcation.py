"""Bifurcation diagrams: the exact inelastic ball, a single MD disk and the narrow tube.

The ordinate is the time between successive pile–plate collisions (periods) after a
transient: one value in period 1, two alternating values after the period doubling.
- exact ball (granwave.bouncing_ball) with e = e_pw of a mean disk, Γ = 1.5 … 7;
  its first period doubling by bisection, and the e = 0 check against √(4 + π²);
- one mean-size disk in MD, Γ = 2 … 6;
- the narrow tube (W = 1, N = 50: about 5 disks wide, 10 deep), Γ = 2 … 6, from p(t).
Writes results/bifurcation.csv (all points), bifurcation_gamma.csv (the table of first
period-doubling Γ) and bifurcation.png, bifurcation.md.

    .venv/bin/python bench/bifurcation.py     # about 10 minutes on 2 cores
    .venv/bin/python bench/bifurcation.py --smoke --out DIR   # 3 + 2 Γ, seconds
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.events import collision_intervals  # noqa: E402
from analysis.readers import read_series  # noqa: E402
from bench.common import (  # noqa: E402
    bench_parser,
    output_dir,
    relaxed_pile,
    scene_config,
    vibrate_point,
    write_results,
)
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402

E_PW = physics.restitution(1e7, 1e4, float(physics.disk_mass(0.1, 5.0)))
SHOWN = 16  # intervals kept per Γ
#: Alternation (periods) above which a Γ counts as period-doubled, per model: the single
#: disk is as clean as the exact ball; the tube's landings jitter by up to 0.2 T even in
#: period 1 (measured alternation 0.03–0.19 at Γ = 1.5–3), so it needs 0.3.
ALTERNATION = {"single disk": 0.01, "narrow tube": 0.3}


@dataclass(frozen=True)
class Sizes:
    """The grids and lengths of one invocation: the exact diagram's Γ, flights and
    transient (flights), the bisection tolerance of its first doubling, the MD Γ grid,
    the relaxation, per MD scene (name, system, periods), and the timestep (None: the
    config's default)."""

    exact_gammas: tuple[float, ...] = tuple(np.round(np.arange(1.5, 7.0001, 0.02), 3))
    flights: int = 200
    transient: int = 300
    tol: float = 1e-4
    md_gammas: tuple[float, ...] = tuple(np.round(np.arange(2.0, 6.0001, 0.25), 3))
    relax_steps: int = 400_000
    scenes: tuple[tuple[str, dict, float], ...] = (
        ("single disk", {"W": 1.0, "N": 1}, 25.0), ("narrow tube", {"W": 1.0, "N": 50}, 20.0))
    timestep: float | None = None

    @property
    def md_step(self) -> float:
        """The MD grid's resolution."""
        return float(np.diff(self.md_gammas).min())


#: Seconds: three exact Γ, MD at Γ = 2 and 4 (a 10-disk tube) for 4 periods at dt = 2e-6.
SMOKE = Sizes(exact_gammas=(2.0, 3.5, 5.0), flights=20, transient=40, tol=0.2,
              md_gammas=(2.0, 4.0), relax_steps=100_000, timestep=2e-6,
              scenes=(("single disk", {"W": 1.0, "N": 1}, 4.0),
                      ("narrow tube", {"W": 1.0, "N": 10}, 4.0)))


def exact_rows(size: Sizes) -> list[dict]:
    """The exact ball's last :data:`SHOWN` landing intervals at each Γ of ``size``."""
    rows = []
    for g in size.exact_gammas:
        iv = bb.landing_intervals(float(g), E_PW, flights=size.flights,
                                  transient=size.transient)[-SHOWN:]
        rows += [{"model": "exact ball", "Gamma": g, "interval": v} for v in iv]
    return rows


def _folder(root: Path, name: str) -> Path:
    """A scene's working folder (no spaces: engine input files split on them)."""
    return root / name.replace(" ", "_")


def scene_cfg(size: Sizes, system: dict, periods: float) -> dict:
    """The validated config of one MD scene (a single disk has the mean radius)."""
    return scene_config({**system, "Gamma": list(size.md_gammas), "f": [10.0]},
                        particles={"radius_std": 0.0} if system["N"] == 1 else {},
                        relax={"steps": size.relax_steps}, vibrate={"periods": periods},
                        **({"timestep": size.timestep} if size.timestep else {}))


def md_scene(name: str, system: dict, gamma: float, periods: float, root: Path,
             size: Sizes) -> list[dict]:
    """One MD scene shaken at Γ: its last :data:`SHOWN` collision intervals."""
    cfg = scene_cfg(size, system, periods)
    work = _folder(root, name)
    restart = relaxed_pile(cfg, work)
    run = work / f"G{gamma:g}"
    vibrate_point(cfg, restart, gamma, 10.0, run)
    s = read_series(run / "series.txt")
    diameters = np.loadtxt(work / "pack.data", skiprows=11, ndmin=2)[:, 2]
    weight = float(physics.disk_mass(diameters / 2, 5.0).sum()) * 981.0
    iv = collision_intervals(s["t"], s["p"], weight, gamma, 0.1, transient=0.2 * periods * 0.1)
    return [{"model": name, "Gamma": gamma, "interval": v} for v in iv[-SHOWN:]]


def alternations(rows: pd.DataFrame) -> pd.Series:
    """Mean |Δ_{k+1} − Δ_k| (periods) of each Γ's collision intervals."""
    return rows.groupby("Gamma")["interval"].agg(lambda v: bb.alternation(v.to_numpy()))


def first_doubling(rows: pd.DataFrame, threshold: float) -> float:
    alt = alternations(rows)
    doubled = alt[alt > threshold]
    return float(doubled.index.min()) if len(doubled) else float("nan")


def figure(points: pd.DataFrame, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    style = {"exact ball": ("k", ".", 2), "single disk": ("tab:red", "o", 14),
             "narrow tube": ("tab:blue", "s", 14)}
    for model, (colour, marker, size) in style.items():
        d = points[points["model"] == model]
        ax.scatter(d["Gamma"], d["interval"], s=size, c=colour, marker=marker, label=model,
                   alpha=0.8 if model == "exact ball" else 0.6)
    ax.set_xlabel("Γ")
    ax.set_ylabel("time between collisions / T")
    ax.set_title(f"Bifurcation diagram (e_pw = {E_PW:.3f})")
    ax.legend(frameon=False)
    fig.savefig(out / "bifurcation.png", dpi=150, bbox_inches="tight")
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """The three diagrams and their first doublings; write ``bifurcation*``."""
    args = bench_parser(__doc__).parse_args(argv)
    out = output_dir(args)
    size = SMOKE if args.smoke else Sizes()
    start = time.perf_counter()
    rows = exact_rows(size)
    exact_s = time.perf_counter() - start
    gamma_exact = bb.first_period_doubling(E_PW, 3.0, 3.4, tol=size.tol)
    gamma_inelastic = bb.first_period_doubling(0.0, 3.6, 3.9, tol=size.tol)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for name, system, periods in size.scenes:  # relax once per scene, serially
            relaxed_pile(scene_cfg(size, system, periods), _folder(root, name))
        md_start = time.perf_counter()
        with ProcessPoolExecutor(2) as pool:
            jobs = [pool.submit(md_scene, name, system, g, periods, root, size)
                    for name, system, periods in size.scenes for g in size.md_gammas]
            for job in jobs:
                rows += job.result()
        md_s = time.perf_counter() - md_start
    points = pd.DataFrame(rows)
    table = pd.DataFrame([
        {"model": "exact ball, e = 0", "first_doubling_Gamma": gamma_inelastic,
         "reference": bb.period_doubling_inelastic(), "resolution": size.tol},
        {"model": f"exact ball, e = {E_PW:.4f}", "first_doubling_Gamma": gamma_exact,
         "reference": float("nan"), "resolution": size.tol},
        *({"model": m, "first_doubling_Gamma": first_doubling(points[points["model"] == m],
                                                                ALTERNATION[m]),
           "reference": gamma_exact, "resolution": size.md_step}
          for m in ("single disk", "narrow tube")),
    ])
    alt = pd.DataFrame({m: alternations(points[points["model"] == m])
                        for m in ("single disk", "narrow tube")})
    table.to_csv(out / "bifurcation_gamma.csv", index=False)
    figure(points, out)
    lines = ["# Bifurcation: first period doubling", "",
             "| model | first doubling Γ | reference | grid |", "| --- | --- | --- | --- |"]
    for _, r in table.iterrows():
        lines.append(f"| {r['model']} | {r['first_doubling_Gamma']:.4g} | "
                     f"{r['reference']:.4g} | {r['resolution']:g} |")
    lines += ["", "Alternation of the collision intervals (periods) against Γ:", "",
              "| Γ | single disk | narrow tube |", "| --- | --- | --- |"]
    lines += [f"| {g:g} | {r['single disk']:.3f} | {r['narrow tube']:.3f} |"
              for g, r in alt.iterrows()]
    lines += ["", f"Exact diagram ({len(size.exact_gammas)} Γ values): {exact_s:.0f} s; MD "
              f"(2 × {len(size.md_gammas)} runs on 2 cores): {md_s:.0f} s."]
    write_results("bifurcation", points, "\n".join(lines),
                  {"exact_s": exact_s, "md_s": md_s, "table": table.to_dict("records")},
                  out=out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
