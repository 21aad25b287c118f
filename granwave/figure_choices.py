"""The figures' choices a config leaves out, filled from its sweep: the figure system, the
narrow tube, and the swept Γ nearest each of the schema's (the paper's) values."""

from __future__ import annotations

from typing import Any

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


def resolve_figures(cfg: dict[str, Any], explicit: set[str]) -> None:
    """Fill the figure choices the user left out from the sweep: the first system, and the
    swept Γ nearest each of the schema's (the paper's) values."""
    fig = cfg["figures"]
    if fig["system"] is None:
        fig["system"] = next(iter(cfg["systems"]))
    if fig["system"] not in cfg["systems"]:
        return  # reported by granwave.checks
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
