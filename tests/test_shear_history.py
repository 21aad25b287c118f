"""contact.shear_history: the source's total-shear rule (the plugin's gran/hooke/total and
wall/gran/total) against closed forms, against LAMMPS's own styles where the two rules
agree, and through the workflow's decks (docs/model.md, issue 19).

The kinematic scenes prescribe the motion (fix move): a disk held at a fixed overlap δ is
slid along its contact by s(t) and back, so the shear displacement is known at every step
and the force has a closed form: F_n = k_n δ and, with the cap F_c = μ F_n,
total:    F_t = -sign(s) min(k_s |s|, F_c), s the whole slide since the contact began;
rescaled: h_n = clip(h_{n-1} + Δs_n, ±F_c / k_s), F_t = -k_s h_n (LAMMPS's rule).
"""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from decks import plugin, stages
from decks.engine import run_engine
from decks.verification import binary_collision, run_disks, sliding_disk
from granwave import physics
from granwave.config import ConfigError, load_config
from granwave.formats import iter_tables
from granwave.plan import Point, relax_params, vibrate_params
from tests import test_walls
from tests.conftest import tiny_config

K, GAMMA, MU = 1.0e7, 1.0e4, 0.2
RADIUS, DELTA = 0.1, 0.002          # both disks' radius, the held overlap (cm)
F_CAP = MU * K * DELTA              # 4000 dyn
S_CAP = F_CAP / K                   # 4e-4 cm: the displacement at the cap
DT, SPEED = 1.0e-6, 2.0             # s, cm/s: 2e-6 cm of slide per step
N_OUT = 600                         # steps out to s_max = 3 s_cap, then back to -s_max


@pytest.fixture(scope="module")
def so() -> str:
    """The plugin as the workflow builds it (into the ignored build/ folder)."""
    return str(plugin.build_plugin())


def slide(n: np.ndarray, n_out: int = N_OUT) -> np.ndarray:
    """The prescribed slide s at step n (cm): out at SPEED until n_out, then back."""
    return SPEED * DT * np.where(n > n_out, 2 * n_out - n, n)


def closed_form(n: np.ndarray, rule: str, n_out: int = N_OUT) -> np.ndarray:
    """F_t at steps n (along the forward slide) for ``rule``; no update at the setup step."""
    s = slide(n, n_out)
    if rule == "total":
        return -np.sign(s) * np.minimum(K * np.abs(s), F_CAP)
    h, out = 0.0, []
    for step, ds in zip(n, np.diff(s, prepend=0.0), strict=True):
        h = 0.0 if step == 0 else float(np.clip(h + ds, -S_CAP, S_CAP))
        out.append(-K * h)
    return np.array(out)


STYLES = {  # (pair style, plate fix): the plugin's two rules, and LAMMPS's own styles
    "total": ("gran/hooke/total {k} {k} {g} 0.0 {mu} 0",
              "wall/gran/total {k} {g} {k} {mu} yplane 0.0 NULL"),
    "plugin-rescaled": ("gran/hooke/total {k} {k} {g} 0.0 {mu} 0 history rescaled",
                        "wall/gran/total {k} {g} {k} {mu} yplane 0.0 NULL history rescaled"),
    "lammps": ("gran/hooke/history {k} {k} {g} 0.0 {mu} 0",
               "wall/gran granular hooke {k} {g} tangential linear_history {k} 0.0 {mu} "
               "damping mass_velocity yplane 0.0 NULL"),
}


def _deck(so: str, law: str, scene: str, *, n_out: int, steps: int, restart: str = "",
          write: str = "", periodic_pair: bool = True) -> str:
    """A prescribed-motion deck. ``scene`` "pair": disk 1 circles disk 2 at the distance
    2 a - δ (the contact normal turns, the overlap stays); "wall": disk 1 slides along the
    plate at the height a - δ. ``restart``: continue from that file instead of building."""
    pair, wall = (s.format(k=K, g=GAMMA, mu=MU) for s in STYLES[law])
    R = 2 * RADIUS - DELTA
    lines = [f'plugin load "{so}"'] if law != "lammps" else []
    if restart:
        lines += [f'read_restart "{restart}"', "comm_modify vel yes"]
    else:
        # the pair straddles the periodic boundary: each disk sees the other's image
        x2 = 0.1 if periodic_pair else 1.0
        lines += ["units cgs", "dimension 2", "atom_style sphere", "atom_modify map array",
                  "boundary p f p", "processors * 1 1", "comm_modify vel yes",
                  "region box block 0 2 0 2 -0.5 0.5", "create_box 1 box"]
        if scene == "pair":
            lines += [f"create_atoms 1 single {(x2 - R) % 2.0!r} 0.5 0.0",
                      f"create_atoms 1 single {x2!r} 0.5 0.0"]
        else:
            lines += [f"create_atoms 1 single 1.0 {RADIUS - DELTA!r} 0.0"]
        lines += [f"set atom * diameter {2 * RADIUS!r}", "set group all density/disc 5.0"]
        lines += [f"pair_style {pair}" if scene == "pair" else "pair_style none"]
        lines += ["pair_coeff * *"] if scene == "pair" else []
    # a fresh fix move (not the restart's own, which would restore its start positions)
    move = "move2" if restart else "move"
    lines += ["neighbor 0.02 bin", "neigh_modify delay 0 every 1 check yes",
              "thermo_style custom step atoms",
              "group moving id 1", "variable zero equal 0.0",
              f"variable s equal {SPEED * DT!r}*(step-2*(step>{n_out})*(step-{n_out}))",
              f"variable sg equal 1-2*(step>{n_out})"]
    if scene == "pair":
        # disk 1 starts left of disk 2 (normal -x) and turns about it clockwise, so that
        # its forward tangent starts along +y; positions relative to where the fix starts
        theta0 = f"v_s0/{R!r}" if restart else "0.0"
        lines += [f"variable s0 equal {float(slide(np.array([n_out]), n_out)[0])!r}" if restart
                  else "variable s0 equal 0.0",
                  f"variable dx equal -{R!r}*cos(v_s/{R!r})+{R!r}*cos({theta0})",
                  f"variable dy equal {R!r}*sin(v_s/{R!r})-{R!r}*sin({theta0})",
                  f"variable vx equal v_sg*{SPEED!r}*sin(v_s/{R!r})",
                  f"variable vy equal v_sg*{SPEED!r}*cos(v_s/{R!r})",
                  f"fix {move} moving move variable v_dx v_dy NULL v_vx v_vy NULL"]
    else:
        s0 = float(slide(np.array([n_out]), n_out)[0]) if restart else 0.0
        lines += [f"variable s0 equal {s0!r}", "variable dx equal v_s-v_s0",
                  f"variable vx equal v_sg*{SPEED!r}",
                  f"fix plate all {wall}",
                  f"fix {move} moving move variable v_dx v_zero NULL v_vx v_zero NULL"]
    lines += [f"timestep {DT!r}", "dump d all custom 1 forces.dump id x y fx fy",
              "dump_modify d sort id format float %.17g", f"run {steps}"]
    lines += [f"write_restart {write}"] if write else []
    return "\n".join(lines) + "\n"


def run_scene(so: str, workdir: Path, law: str, scene: str, *, n_out: int = N_OUT,
              ranks: int = 1, split: bool = False, periodic_pair: bool = True) -> dict:
    """Run a prescribed-motion scene; returns per step n, F_n, F_t of disk 1 (the force
    along its forward slide) and, for the pair, F2 (disk 2's force, 2-vectors). ``split``:
    stop at the reversal, write a restart and go on from it in a second engine run."""
    workdir.mkdir(parents=True, exist_ok=True)
    parts = [(n_out, "half.restart", ""), (2 * n_out, "", "half.restart")] if split else \
        [(3 * n_out, "", "")]
    frames: dict[int, np.ndarray] = {}
    for k, (steps, write, restart) in enumerate(parts):
        deck = workdir / f"scene{k}.lmp"
        deck.write_text(_deck(so, law, scene, n_out=n_out, steps=steps, restart=restart,
                              write=write, periodic_pair=periodic_pair))
        dump = workdir / "forces.dump"
        run_engine(deck, workdir / f"scene{k}.log", 2 if scene == "pair" else 1, [dump], ranks)
        for step, _, _, table in iter_tables(dump):
            frames[step] = table
    n = np.array(sorted(frames))
    t = np.array([frames[s] for s in n])  # (steps, atoms, [id x y fx fy])
    f1 = t[:, 0, 3:5]
    if scene == "wall":
        return {"n": n, "F_n": f1[:, 1], "F_t": f1[:, 0]}
    d = t[:, 0, 1:3] - t[:, 1, 1:3]
    d[:, 0] -= 2.0 * np.round(d[:, 0] / 2.0)  # the periodic image across x = 0
    normal = d / np.linalg.norm(d, axis=1)[:, None]
    forward = np.stack([normal[:, 1], -normal[:, 0]], axis=1)  # n = (-cos, sin), t = (sin, cos)
    return {"n": n, "F_n": np.sum(f1 * normal, axis=1), "F_t": np.sum(f1 * forward, axis=1),
            "F1": f1, "F2": t[:, 1, 3:5]}


def steps_at_cap_after_reversal(run: dict, n_out: int = N_OUT) -> int:
    """How many steps after the reversal the force is still at the cap."""
    after = run["n"] > n_out
    at_cap = np.abs(np.abs(run["F_t"][after]) - F_CAP) < 1e-6 * F_CAP
    return int(np.argmin(at_cap)) if not at_cap.all() else int(at_cap.size)


@pytest.mark.parametrize("scene", ["pair", "wall"])
def test_sliding_and_reversed_contact_follows_each_rule(so, tmp_path, scene):
    """(a) Pressed at δ, slid to 3 s_cap and back: the total rule's force stays at the cap
    until s is back below s_cap (400 steps after the reversal, here), LAMMPS's rescaled
    one leaves it at the first step back; both follow their closed form at every step
    (measured: within 4e-4 dyn of 4000 for the pair, whose stored displacement shrinks by
    1e-7 as the turning normal is projected out, and 1e-11 dyn on the plate)."""
    runs = {law: run_scene(so, tmp_path / law, law, scene) for law in ("total", "lammps")}
    for law, rule in (("total", "total"), ("lammps", "rescaled")):
        r = runs[law]
        np.testing.assert_allclose(r["F_n"], K * DELTA, rtol=1e-9)
        np.testing.assert_allclose(r["F_t"], closed_form(r["n"], rule), rtol=0,
                                   atol=1e-6 * F_CAP)
    # back from s_max = 3 s_cap to s_cap at 2e-6 cm per step: 400 steps at the cap
    expected = round((3 * S_CAP - S_CAP) / (SPEED * DT))
    assert abs(steps_at_cap_after_reversal(runs["total"]) - expected) <= 1
    assert steps_at_cap_after_reversal(runs["lammps"]) == 0
    # both end at the opposite cap: the rescaled rule 2 s_cap after the reversal, the total
    # one only once s itself is past -s_cap
    end = runs["total"]["F_t"][-1], runs["lammps"]["F_t"][-1]
    assert end == pytest.approx((F_CAP, F_CAP), rel=1e-6)


def test_total_displacement_survives_a_restart_and_two_ranks(so, tmp_path):
    """The workflow relaxes, writes a restart and vibrates from it: the records (pair and
    plate) must come back whole, so the force stays at the cap after the restart; on two
    ranks each owner of a contact straddling a rank boundary keeps its own record."""
    for scene in ("pair", "wall"):
        r = run_scene(so, tmp_path / f"split_{scene}", "total", scene, split=True)
        np.testing.assert_allclose(r["F_t"], closed_form(r["n"], "total"), atol=1e-6 * F_CAP)
    r = run_scene(so, tmp_path / "ranks2", "total", "pair", ranks=2)
    np.testing.assert_allclose(r["F_t"], closed_form(r["n"], "total"), atol=1e-6 * F_CAP)
    np.testing.assert_allclose(r["F2"], -r["F1"], atol=1e-9 * F_CAP)  # action and reaction


@pytest.mark.parametrize("scene", ["pair", "wall"])
def test_only_the_coulomb_step_differs_from_lammps(so, tmp_path, scene):
    """(b) A contact that never slides (out to 0.8 s_cap and back) gives LAMMPS's numbers
    to the last bit; sliding, the plugin's rescaled variant does too: the two styles
    differ in the Coulomb step only."""
    def same(law: str, n_out: int) -> float:
        runs = [run_scene(so, tmp_path / f"{name}{n_out}", name, scene, n_out=n_out,
                          periodic_pair=False) for name in (law, "lammps")]
        assert np.array_equal(runs[0]["F_t"], runs[1]["F_t"])
        assert np.array_equal(runs[0]["F_n"], runs[1]["F_n"])
        return float(np.abs(runs[0]["F_t"]).max())

    assert same("total", 160) == pytest.approx(0.8 * F_CAP)  # below the cap throughout
    assert same("plugin-rescaled", N_OUT) == pytest.approx(F_CAP)  # at the cap


def _params(rule: str, **contact) -> dict:
    return relax_params(load_config(tiny_config(contact={"shear_history": rule, **contact})),
                        "tiny", 1)


def test_a_free_contact_that_never_slides_moves_as_with_lammps(tmp_path):
    """(b) A pyramid of three disks settling on the plate under gravity, μ = 50 so that no
    contact slides (each starts unloaded and at rest): the trajectories (positions,
    velocities, spins) are LAMMPS's."""
    top = 0.1 + math.sqrt(0.2**2 - 0.11**2) + 1e-4
    disks = [{"x": 0.39, "y": 0.1, "radius": 0.1, "vx": 0.0, "vy": 0.0},
             {"x": 0.61, "y": 0.1, "radius": 0.1, "vx": 0.0, "vy": 0.0},
             {"x": 0.5, "y": top, "radius": 0.1, "vx": 0.0, "vy": 0.0}]

    def pair(mu: float) -> list[dict]:
        return [run_disks(_params(rule, mu=mu), tmp_path / f"{rule}{mu}", disks, wall=True,
                          gravity=981.0, steps=60000, every=100)
                for rule in ("total", "rescaled")]

    runs = pair(50.0)
    for key in ("x", "y", "vx", "vy", "omegaz"):
        assert np.array_equal(runs[0][key], runs[1][key]), key
    assert np.abs(runs[0]["omegaz"]).max() > 1.0  # the shear springs did act (1.27 rad/s)
    # the control: at μ = 0.2 the base slides apart, and the two rules part (0.8 rad/s)
    runs = pair(0.2)
    assert np.abs(runs[0]["omegaz"] - runs[1]["omegaz"]).max() > 0.1


@pytest.mark.parametrize("moving", [0.0, 20.0], ids=["resting", "wiggling"])
@pytest.mark.parametrize("side", ["lo", "hi"])
def test_side_walls_agree_with_lammps_while_the_slip_keeps_its_direction(tmp_path, side,
                                                                        moving):
    """The side walls (xplane, and in the lab frame "wiggle y": they stay, with the plate's
    velocity): a disk striking them at 30 cm/s along the wall slides one way through the
    whole contact, where both rules give μ|F_n|, so it leaves as with LAMMPS's wall/gran
    (measured: equal to 1e-14)."""
    runs = [test_walls._impact(_params(rule), tmp_path / rule, side, vt=30.0,
                               moving_wall=moving) for rule in ("total", "rescaled")]
    assert runs[0]["touch"].sum() > 500
    for key in ("vx", "vy", "omega"):
        np.testing.assert_allclose(runs[0][key], runs[1][key], rtol=0, atol=1e-12)
    assert np.median(test_walls._coulomb_ratio(runs[0])) == pytest.approx(MU, rel=1e-9)


@pytest.mark.parametrize("radius", [0.1, 0.14])
def test_restitution_holds_with_total(tmp_path, radius):
    """(c) Head-on and plate restitution: the normal law is the same, e = exp(-γ t_c/2)
    within the first step's dashpot impulse (as tests/test_collisions.py)."""
    params = _params("total")
    for r2 in (radius, None):
        res = binary_collision(params, tmp_path / str(r2), radius, r2)
        m = float(physics.disk_mass(radius, 5.0))
        e = physics.restitution(K, GAMMA, physics.reduced_mass(m, None if r2 is None else m))
        assert res["e"] == pytest.approx(e, abs=0.5 * GAMMA * params["timestep"])
    oblique = binary_collision(params, tmp_path / "oblique", 0.08, 0.12, v_rel=20.0, b=0.1)
    np.testing.assert_allclose(oblique["P1"], oblique["P0"], atol=1e-12)
    assert oblique["L1"] == pytest.approx(oblique["L0"], rel=1e-3)


def test_plate_sliding_with_total(tmp_path):
    """(c) A disk slid on the plate at v0 decelerates at μg under both rules. Under the
    total rule it never settles into rolling at 2/3 v0: by then the spring holds the
    whole slip, S = v0 t_s / 2 with t_s = v0 / (3 μ g), far beyond μ|F_n| / k_s, so the
    force stays at the cap and the disk slips back until S is undone; v(t) is a triangle
    wave between v0/3 and v0, slope ±μg, period 4 t_s, whose mean is the 2/3 v0 of the
    rescaled rule."""
    v0, mu_g = 5.0, MU * 981.0
    run = sliding_disk(_params("total"), tmp_path, v0=v0, duration=0.08)
    t, vx = run["t"], run["vx"]
    t_s = v0 / (3 * mu_g)
    sliding = t < 0.005
    assert -np.polyfit(t[sliding], vx[sliding], 1)[0] == pytest.approx(mu_g, rel=0.01)
    phase = np.mod(t, 4 * t_s)
    triangle = np.where(phase < 2 * t_s, v0 - mu_g * phase, v0 / 3 + mu_g * (phase - 2 * t_s))
    # the spring flips sign within μ|F_n| / (k_s v) ~ 1e-6 s at each turn (measured: within
    # 6e-4 cm/s of the triangle; two periods' mean 3.33332, extremes 1.666666 and 4.99998)
    np.testing.assert_allclose(vx, triangle, atol=0.002 * v0)
    whole = t < 2 * (4 * t_s)
    assert vx[whole].mean() == pytest.approx(2 / 3 * v0, rel=1e-3)
    assert vx[t > t_s].min() == pytest.approx(v0 / 3, rel=1e-3)
    assert vx[t > 3 * t_s].max() == pytest.approx(v0, rel=1e-3)


def test_workflow_stages_run_total_through_the_restart(tmp_path):
    """The relax and vibrate stages with shear_history total, between frictional side
    walls in the lab frame (the plate wiggles, the walls carry its velocity): the decks
    load the plugin, the vibrated run restores the contact records, the plate's and the
    walls' from the relaxed pile's restart, and finishes."""
    raw = tiny_config(contact={"shear_history": "total"}, vibrate={"periods": 0.2},
                      engine={"frame": "lab"})
    raw["systems"]["tiny"]["walls"] = "frictional"
    cfg = load_config(raw)
    params = relax_params(cfg, "tiny", 1)
    stages.pack(params, tmp_path / "pack.data", tmp_path / "pack.json")
    stages.relax(params, tmp_path / "pack.data", tmp_path / "relax")
    relax_deck = (tmp_path / "relax" / "relax.lmp").read_text()
    assert "plugin load" in relax_deck and "pair_style      gran/hooke/total" in relax_deck
    summary = stages.vibrate(vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0)),
                             tmp_path / "relax" / "relax.restart", tmp_path / "run")
    assert summary["complete"]
    log = (tmp_path / "run" / "log.lammps").read_text()
    assert "Loading plugin: gran/hooke/history keeping the total" in log
    restored = [ln for ln in log.splitlines() if ln.strip().startswith("fix style:")]
    assert any("GRANWAVE/CONTACT/HISTORY" in ln for ln in restored), restored
    assert sum("wall/gran/total" in ln for ln in restored) == 2, restored  # plate, walls
    assert "wall/gran/total" in (tmp_path / "run" / "vibrate.lmp").read_text()


def test_total_with_liggghts_is_refused_before_any_run():
    with pytest.raises(ConfigError) as err:
        load_config(tiny_config(contact={"shear_history": "total"}, engine={"name": "liggghts"}))
    msg = str(err.value)
    assert "'contact.shear_history' = 'total'" in msg and "liggghts" in msg
    assert "'rescaled'" in msg and "engine.name: lammps" in msg and "plugin" in msg


def test_the_plugin_builds_from_a_clean_tree_and_rebuilds_on_a_change(tmp_path, monkeypatch):
    """(d) From a copy of its sources into an empty folder (what a clean clone does), on
    2 cores; the second call reuses it; a changed source rebuilds it."""
    sources = tmp_path / "src"
    shutil.copytree(plugin.SOURCES, sources)
    monkeypatch.setattr(plugin, "SOURCES", sources)
    start = time.perf_counter()
    so = plugin.build_plugin(tmp_path / "build")
    took = time.perf_counter() - start
    assert so.is_file() and took < 120, took
    built = so.stat().st_mtime_ns
    assert plugin.build_plugin(tmp_path / "build") == so and so.stat().st_mtime_ns == built
    key = plugin.build_key()
    (sources / "plugin.cpp").write_text((sources / "plugin.cpp").read_text() + "// changed\n")
    assert plugin.build_key() != key
    assert plugin.build_plugin(tmp_path / "build").stat().st_mtime_ns != built


def test_a_missing_build_tool_is_named(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # neither cmake nor a compiler on it
    monkeypatch.delenv("CXX", raising=False)
    with pytest.raises(plugin.PluginBuildError) as err:
        plugin.build_plugin(tmp_path / "build")
    msg = str(err.value)
    assert "cmake (not found" in msg and "C++ compiler (not found" in msg
    assert plugin.INSTALL in msg
