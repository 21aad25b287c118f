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
"""

from __future__ import annotations

import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.events import collision_intervals  # noqa: E402
from analysis.readers import read_series  # noqa: E402
from bench.common import RESULTS, relaxed_pile, scene_config, vibrate_point, write_results  # noqa: E402
from granwave import bouncing_ball as bb  # noqa: E402
from granwave import physics  # noqa: E402

E_PW = physics.restitution(1e7, 1e4, float(physics.disk_mass(0.1, 5.0)))
EXACT_GAMMAS = np.round(np.arange(1.5, 7.0001, 0.02), 3)
MD_GAMMAS = list(np.round(np.arange(2.0, 6.0001, 0.25), 3))
SHOWN = 16  # intervals kept per Γ
#: Alternation (periods) above which a Γ counts as period-doubled, per model: the single
#: disk is as clean as the exact ball; the tube's landings jitter by up to 0.2 T even in
#: period 1 (measured alternation 0.03–0.19 at Γ = 1.5–3), so it needs 0.3.
ALTERNATION = {"single disk": 0.01, "narrow tube": 0.3}


def exact_rows() -> list[dict]:
    rows = []
    for g in EXACT_GAMMAS:
        iv = bb.landing_intervals(float(g), E_PW, flights=200, transient=300)[-SHOWN:]
        rows += [{"model": "exact ball", "Gamma": g, "interval": v} for v in iv]
    return rows


def _folder(root: Path, name: str) -> Path:
    """A scene's working folder (no spaces: engine input files split on them)."""
    return root / name.replace(" ", "_")


def md_scene(name: str, system: dict, gamma: float, periods: float, root: Path) -> list[dict]:
    cfg = scene_config({**system, "Gamma": MD_GAMMAS, "f": [10.0]},
                       particles={"radius_std": 0.0} if system["N"] == 1 else {},
                       relax={"steps": 400_000}, vibrate={"periods": periods})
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


def figure(points: pd.DataFrame) -> None:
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
    fig.savefig(RESULTS / "bifurcation.png", dpi=150, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    start = time.perf_counter()
    rows = exact_rows()
    exact_s = time.perf_counter() - start
    gamma_exact = bb.first_period_doubling(E_PW, 3.0, 3.4)
    gamma_inelastic = bb.first_period_doubling(0.0, 3.6, 3.9)
    scenes = [("single disk", {"W": 1.0, "N": 1}, 25.0), ("narrow tube", {"W": 1.0, "N": 50},
                                                          20.0)]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for name, system, _ in scenes:  # relax once per scene, serially
            relaxed_pile(scene_config({**system, "Gamma": MD_GAMMAS, "f": [10.0]},
                                      particles={"radius_std": 0.0} if system["N"] == 1 else {},
                                      relax={"steps": 400_000}), _folder(root, name))
        md_start = time.perf_counter()
        with ProcessPoolExecutor(2) as pool:
            jobs = [pool.submit(md_scene, name, system, g, periods, root)
                    for name, system, periods in scenes for g in MD_GAMMAS]
            for job in jobs:
                rows += job.result()
        md_s = time.perf_counter() - md_start
    points = pd.DataFrame(rows)
    table = pd.DataFrame([
        {"model": "exact ball, e = 0", "first_doubling_Gamma": gamma_inelastic,
         "reference": bb.period_doubling_inelastic(), "resolution": 1e-4},
        {"model": f"exact ball, e = {E_PW:.4f}", "first_doubling_Gamma": gamma_exact,
         "reference": float("nan"), "resolution": 1e-4},
        *({"model": m, "first_doubling_Gamma": first_doubling(points[points["model"] == m],
                                                                ALTERNATION[m]),
           "reference": gamma_exact, "resolution": 0.25}
          for m in ("single disk", "narrow tube")),
    ])
    alt = pd.DataFrame({m: alternations(points[points["model"] == m])
                        for m in ("single disk", "narrow tube")})
    table.to_csv(RESULTS / "bifurcation_gamma.csv", index=False)
    figure(points)
    lines = ["# Bifurcation: first period doubling", "",
             "| model | first doubling Γ | reference | grid |", "| --- | --- | --- | --- |"]
    for _, r in table.iterrows():
        lines.append(f"| {r['model']} | {r['first_doubling_Gamma']:.4g} | "
                     f"{r['reference']:.4g} | {r['resolution']:g} |")
    lines += ["", "Alternation of the collision intervals (periods) against Γ:", "",
              "| Γ | single disk | narrow tube |", "| --- | --- | --- |"]
    lines += [f"| {g:g} | {r['single disk']:.3f} | {r['narrow tube']:.3f} |"
              for g, r in alt.iterrows()]
    lines += ["", f"Exact diagram ({len(EXACT_GAMMAS)} Γ values): {exact_s:.0f} s; MD "
              f"(2 × {len(MD_GAMMAS)} runs on 2 cores): {md_s:.0f} s."]
    write_results("bifurcation", points, "\n".join(lines),
                  {"exact_s": exact_s, "md_s": md_s, "table": table.to_dict("records")})
    print("\n".join(lines))


if __name__ == "__main__":
    main()
