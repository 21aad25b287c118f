"""Config validation: every bad input fails before any job, naming the key and the value."""

from __future__ import annotations

import copy

import pytest

from granwave import physics
from granwave.config import (
    ConfigError,
    load_config,
    point_key,
    points,
    relax_params,
    schema,
    timestep_for_accuracy,
    vibrate_params,
)
from tests.conftest import ROOT, tiny_config


def test_profiles_are_valid():
    for path in [ROOT / "config.yaml", *sorted((ROOT / "config").glob("*.yaml"))]:
        cfg = load_config(path)
        assert cfg["systems"], path


def test_defaults_come_from_the_schema():
    cfg = load_config(tiny_config())
    props = schema()["properties"]
    assert cfg["timestep"] == props["timestep"]["default"] == 5e-7
    assert cfg["contact"]["k_n"] == props["contact"]["properties"]["k_n"]["default"]
    assert cfg["particles"]["radius_cut_sigma"] == 3.0
    assert cfg["seeds"] == [1]


def _with(path: str, value):
    raw = copy.deepcopy(tiny_config())
    node = raw
    *parents, last = path.split(".")
    for key in parents:
        node = node.setdefault(key, {})
    node[last] = value
    return raw


BAD = [
    # (dotted key, bad value, words the message must contain)
    ("particles.radius_meen", 0.1, ["unknown config key", "particles.radius_meen"]),
    ("colour", "red", ["unknown config key", "colour"]),
    ("systems.tiny.NN", 3, ["unknown config key", "systems.tiny.NN"]),
    ("timestep", "fast", ["timestep", "'fast'"]),
    ("systems.tiny.N", 12.5, ["systems.tiny.N", "12.5"]),
    ("timestep", 0, ["timestep", "0"]),
    ("timestep", -1e-7, ["timestep", "-1e-07"]),
    ("systems.tiny.N", 0, ["systems.tiny.N", "0"]),
    ("systems.tiny.N", -5, ["systems.tiny.N", "-5"]),
    ("systems.tiny.W", 0, ["systems.tiny.W", "0"]),
    ("systems.tiny.W", -2.0, ["systems.tiny.W", "-2.0"]),
    ("systems.tiny.Gamma", [3.0, -1.0], ["systems.tiny.Gamma.1", "-1.0"]),
    ("systems.tiny.Gamma", [0], ["systems.tiny.Gamma.0", "0"]),
    ("systems.tiny.f", [0.0], ["systems.tiny.f.0", "0.0"]),
    ("systems.tiny.f", [-10], ["systems.tiny.f.0", "-10"]),
    ("systems.tiny.Gamma", [3.0, 2.0, 3.0], ["systems.tiny.Gamma", "duplicate"]),
    ("systems.tiny.Gamma", [3, 3.0], ["systems.tiny.Gamma", "duplicate"]),
    ("seeds", [1, 1], ["seeds", "duplicate"]),
    ("systems.tiny.Gamma", [3.0, 3.0000001], ["systems.tiny.Gamma", "6 digits"]),
    ("particles.radius_cut_sigma", 5.0, ["particles.radius_cut_sigma", "5.0", "<= 0"]),
    ("systems.tiny.insert_height", 0.5, ["systems.tiny.N", "40", "cannot fit"]),
    ("systems.tiny.W", 0.3, ["systems.tiny.W", "0.3", "narrower"]),
    ("relax.pack_fraction", 0.6, ["relax.pack_fraction", "0.6"]),
    ("timestep", 2e-5, ["timestep", "2e-05", "steps", "min_steps_per_contact"]),
    ("contact.gamma_n", 1e6, ["contact.gamma_n", "overdamped"]),
    ("accuracy", -0.1, ["accuracy", "-0.1"]),
    ("engine.name", "gromacs", ["engine.name", "'gromacs'"]),
    ("engine.mpi_ranks", 0, ["engine.mpi_ranks", "0"]),
    ("engine.frame", "moon", ["engine.frame", "'moon'"]),
    ("figures.system", "nope", ["figures.system", "'nope'"]),
    ("figures.U_t_gammas", [2.5], ["figures.U_t_gammas", "2.5"]),
    ("figures.spacetime_gamma", 7.0, ["figures.spacetime_gamma", "7.0"]),
    ("analysis.bin_width", 0, ["analysis.bin_width", "0"]),
]


@pytest.mark.parametrize(("key", "value", "words"), BAD, ids=[f"{k}={v}" for k, v, _ in BAD])
def test_bad_input_names_key_and_value(key, value, words):
    with pytest.raises(ConfigError) as err:
        load_config(_with(key, value))
    message = str(err.value)
    for word in words:
        assert word in message, message


def test_missing_required_key():
    raw = tiny_config()
    del raw["systems"]["tiny"]["f"]
    with pytest.raises(ConfigError, match="systems.tiny.*'f' is a required property"):
        load_config(raw)


def test_all_problems_reported_at_once():
    raw = _with("timestep", -1.0)
    raw["systems"]["tiny"]["N"] = -3
    with pytest.raises(ConfigError) as err:
        load_config(raw)
    assert len(err.value.problems) == 2


def test_points_and_params():
    raw = _with("systems.tiny.Gamma", [2.0, 3.5])
    raw["figures"].update(U_t_gammas=[2.0], U_a_gammas=[2.0], c_t_gammas=[2.0],
                          spacetime_gamma=3.5)
    cfg = load_config(raw)
    pts = points(cfg)
    assert [p.key for p in pts] == ["G2_f10", "G3.5_f10"]
    vp = vibrate_params(cfg, pts[1])
    assert vp["amplitude"] == pytest.approx(physics.plate_amplitude(3.5, 10.0, 981.0))
    assert vp["steps_per_period"] == 200000
    assert vp["dump_every"] == 5000
    # the relaxed pile does not depend on the sweep: adding a Γ cannot re-relax
    assert relax_params(cfg, "tiny", 1) == relax_params(load_config(tiny_config()), "tiny", 1)
    assert point_key(2.0, 10.0) == "G2_f10"


def test_gamma_to_amplitude_definition():
    # Γ = 4π² A f² / g, the standard definition (SPEC.md)
    a = physics.plate_amplitude(3.0, 10.0, 981.0)
    assert 4 * 3.141592653589793**2 * a * 100.0 / 981.0 == pytest.approx(3.0, rel=1e-14)


def test_timestep_and_accuracy_are_exclusive():
    with pytest.raises(ConfigError, match="set one of them"):
        load_config(_with("accuracy", 0.05) | {"timestep": 5e-7})


def test_accuracy_resolves_to_the_largest_timestep_that_meets_it(tmp_path):
    front = tmp_path / "front.csv"
    front.write_text("dt,max_rel_err\n5e-07,0.0\n1e-06,0.004\n2e-06,0.02\n4e-06,0.09\n")
    assert timestep_for_accuracy(0.05, front) == (2e-6, 0.02)
    assert timestep_for_accuracy(0.005, front) == (1e-6, 0.004)
    with pytest.raises(ValueError, match="that accurate"):
        timestep_for_accuracy(-1.0, front)


def test_liggghts_needs_the_plate_frame_and_one_rank():
    with pytest.raises(ConfigError, match="'engine.frame' = 'lab' is impossible"):
        load_config(_with("engine", {"name": "liggghts", "frame": "lab"}))
    with pytest.raises(ConfigError, match="engine.mpi_ranks"):
        load_config(_with("engine", {"name": "liggghts", "mpi_ranks": 2}))
    cfg = load_config(_with("engine", {"name": "liggghts"}))
    assert relax_params(cfg, "tiny", 1)["engine"]["frame"] == "plate"
    assert relax_params(load_config(tiny_config()), "tiny", 1)["engine"]["frame"] == "lab"


def test_accuracy_setting_uses_the_committed_front():
    # bench/results/timestep_front.csv: 2 % is met up to dt = 2e-6 (3.3× the paper's speed)
    cfg = load_config(_with("accuracy", 0.02))
    assert cfg["timestep"] == 2e-6
    assert relax_params(cfg, "tiny", 1)["accuracy"] == 0.02
