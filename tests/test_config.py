"""Config validation: every bad input fails before any job, naming the key and the value."""

from __future__ import annotations

import copy

import pytest
import yaml

from analysis.figure_registry import figure_files, skipped
from granwave import physics
from granwave.config import NO_SYSTEMS, ConfigError, layered_config, load_config
from granwave.figure_choices import nearest
from granwave.plan import cores_warning, points, relax_params, vibrate_params
from granwave.runs import point_key
from granwave.scene import timestep_for_accuracy
from granwave.schema import schema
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
    # non-finite numbers (YAML .nan / .inf pass jsonschema's number checks)
    ("systems.tiny.Gamma", [float("nan")], ["systems.tiny.Gamma.0", "nan", "not a finite"]),
    ("systems.tiny.Gamma", [float("inf")], ["systems.tiny.Gamma.0", "inf", "not a finite"]),
    ("contact.k_n", float("inf"), ["contact.k_n", "inf", "not a finite"]),
    ("guards.max_speed_factor", float("nan"), ["guards.max_speed_factor", "not a finite"]),
    # a period the contacts, the series or the dumps do not resolve
    ("systems.tiny.f", [100000], ["systems.tiny.f", "100000", "20 steps",
                                  "10 mean disk–plate contacts", "f <= 191.6 Hz"]),
    ("systems.tiny.f", [10.0, 400.0], ["systems.tiny.f", "[400.0] Hz", "f <= 191.6 Hz"]),
    ("vibrate.dumps_per_period", 300000, ["vibrate.dumps_per_period", "300000",
                                          "200000 steps of a period"]),
    ("vibrate.series_interval", 0.001, ["vibrate.series_interval", "0.001",
                                        "fewer than 4 times", "at most 0.000131 s"]),
    ("vibrate.periods", 0.001, ["vibrate.periods", "0.001", "runs 200 steps", "5000 steps",
                                "no vibrated snapshot"]),
    # a bin wider than the box
    ("analysis.bin_width", 100, ["analysis.bin_width", "100", "wider than the box",
                                 "'tiny' (W = 2.0 cm)"]),
    # impacts that would press disks through the plate
    ("systems.tiny.Gamma", [3.0, 1000], ["systems.tiny.Gamma", "Γ = 1000", "1.56e+04 cm/s",
                                         "39.9 radii", "guards.max_overlap_fraction = 0.75",
                                         "Γ <= 18.8"]),
    # numbers written as text that are still bad keep their text
    ("timestep", "-1e-6", ["timestep", "'-1e-6'", "-1e-06", "less than or equal"]),
    ("relax.steps", "1.25e1", ["relax.steps", "'1.25e1'", "12.5", "not of type 'integer'"]),
    ("systems", None, ["systems", "None"]),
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
    # Γ = 4π² A f² / g, the standard definition (docs/model.md)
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
    # granwave/data/timestep_front.csv: 2 % is met up to dt = 2e-6 (3.3× the paper's speed)
    cfg = load_config(_with("accuracy", 0.02))
    assert cfg["timestep"] == 2e-6
    assert relax_params(cfg, "tiny", 1)["accuracy"] == 0.02


def test_a_config_without_systems_is_told_what_to_write():
    raw = tiny_config()
    del raw["systems"]
    with pytest.raises(ConfigError) as err:
        load_config(raw)
    assert err.value.problems == [NO_SYSTEMS]
    assert "systems: {main: {W:" in NO_SYSTEMS


@pytest.mark.parametrize("spelling", ["1e-6", "1.0e-6", "1E-6"])
def test_numbers_in_exponent_form_are_numbers(tmp_path, spelling):
    """YAML 1.1 (PyYAML) reads 1e-6 and 1e6 as text; the schema wants numbers there."""
    path = tmp_path / "c.yaml"
    raw = tiny_config(relax={"steps": 300000}, vibrate={"periods": 1.0})
    text = yaml.safe_dump(raw) + f"timestep: {spelling}\n"
    path.write_text(text.replace("steps: 300000", "steps: 3e5"))
    read = yaml.safe_load(path.read_text())
    assert isinstance(read["relax"]["steps"], str)  # what PyYAML (YAML 1.1) makes of 3e5
    cfg = load_config(path)
    assert cfg["timestep"] == 1e-6 and isinstance(cfg["timestep"], float)
    assert cfg["relax"]["steps"] == 300000 and isinstance(cfg["relax"]["steps"], int)
    assert load_config(tiny_config(relax={"steps": "1e6"}))["relax"]["steps"] == 1_000_000
    for steps in ("1.0e+6", 1.0e6):
        steps = load_config(tiny_config(relax={"steps": steps}))["relax"]["steps"]
        assert steps == 1_000_000 and isinstance(steps, int)  # the decks need an integer


def test_figures_default_to_the_sweep():
    raw = tiny_config()
    del raw["figures"]
    raw["systems"] = {"strip": {"W": 2.0, "N": 40, "Gamma": [2.0, 3.0], "f": [10.0]}}
    fig = load_config(raw)["figures"]
    # the first system; the swept Γ nearest the paper's 2, 3 / 3 / 2, 3, 4
    assert fig["system"] == "strip"
    assert fig["U_t_gammas"] == [2.0, 3.0] and fig["spacetime_gamma"] == 3.0
    assert fig["U_a_gammas"] == [2.0, 3.0] and fig["c_t_gammas"] == [2.0, 3.0]
    raw["systems"]["strip"]["Gamma"] = [2.6, 5.0]
    fig = load_config(raw)["figures"]
    assert fig["U_t_gammas"] == [2.6] and fig["spacetime_gamma"] == 2.6
    assert fig["U_a_gammas"] == [2.6, 5.0]
    # what the user writes is kept, and checked against the sweep
    raw["figures"] = {"U_a_gammas": [5.0]}
    assert load_config(raw)["figures"]["U_a_gammas"] == [5.0]
    raw["figures"] = {"spacetime_gamma": 3.0}
    with pytest.raises(ConfigError, match=r"figures.spacetime_gamma.*leave the key out"):
        load_config(raw)
    assert nearest([2.0, 3.0, 4.0], [3.0]) == [3.0]
    assert nearest([2.5], [2.0, 3.0]) == [2.0]  # a tie takes the lower


def test_a_figure_with_nothing_to_show_is_skipped():
    raw = tiny_config(systems={"tube": {"W": 1.0, "N": 30, "Gamma": [3.0], "f": [10.0]}})
    del raw["figures"]
    cfg = load_config(raw)
    skip = skipped(cfg)
    assert sorted(skip) == ["fig12_tube_flights", "fig15_contact_rate", "fig8_correlations"]
    assert "2 bins" in skip["fig8_correlations"]
    assert "vibrate.contact_forces is off" in skip["fig15_contact_rate"]
    assert "no narrow-tube system" in skip["fig12_tube_flights"]  # only one system
    files = figure_files("figures", skip)
    assert "figures/fig8_correlations.png" not in files and "figures/fig1_U_t.png" in files
    raw["systems"] = {"wide": {"W": 4.0, "N": 80, "Gamma": [5.0, 6.0], "f": [10.0]}}
    skip = skipped(load_config(raw))
    assert "correlation_max_gamma = 4" in skip["fig8_correlations"]
    assert set(skipped(load_config(tiny_config()))) == {"fig12_tube_flights",
                                                         "fig15_contact_rate"}


def test_mpi_ranks_above_the_cores_warn_with_both_numbers():
    cfg = load_config(tiny_config(engine={"mpi_ranks": 64}))
    message = cores_warning(cfg, 2)
    assert "engine.mpi_ranks = 64" in message and "the 2 cores" in message
    assert cores_warning(cfg, 64) is None
    assert cores_warning(load_config(tiny_config()), 1) is None


def test_config_overrides_layer_on_the_config_file(tmp_path):
    base = tmp_path / "config.yaml"
    base.write_text(yaml.safe_dump(tiny_config()))
    # Snakemake's own parsing: scalars typed, nested values left as text
    raw = layered_config([base], {"accuracy": 0.02, "vibrate": {"periods": "5"},
                                  "seeds": ["1", "2"], "engine": "{name: lammps}"})
    cfg = load_config(raw)
    assert cfg["accuracy"] == 0.02 and cfg["timestep"] == 2e-6
    assert cfg["vibrate"]["periods"] == 5 and cfg["seeds"] == [1, 2]
    written = tiny_config()["systems"]["tiny"]  # the file's systems are kept
    assert {k: cfg["systems"]["tiny"][k] for k in written} == written
    assert cfg["relax"]["steps"] == 300000
    assert layered_config([base], {"timestep": "1e-6"})["timestep"] == 1e-6
    assert layered_config([base], {"accuracy": "null"})["accuracy"] is None
    empty = tmp_path / "nosystems.yaml"
    empty.write_text("seeds: [1]\n")
    with pytest.raises(ConfigError, match=r"'systems' is missing.*read: .*nosystems.yaml and "
                                          r"--config accuracy"):
        layered_config([empty], {"accuracy": 0.02})


@pytest.mark.parametrize("text", [".nan", ".inf", "-.inf", ".NaN"])
def test_yaml_non_finite_numbers_are_rejected(tmp_path, text):
    path = tmp_path / "c.yaml"
    raw = tiny_config()
    raw["systems"]["tiny"]["Gamma"] = "GAMMA"
    path.write_text(yaml.safe_dump(raw).replace("GAMMA", f"[{text}]"))
    with pytest.raises(ConfigError, match=r"'systems.tiny.Gamma.0' = -?(nan|inf) is not a "
                                          r"finite number"):
        load_config(path)


def test_snapshots_must_divide_the_period():
    """At dt = 2e-6 s a 15 Hz period is 33333 steps: 40 snapshots per period would drift
    through it (the phase profile's first run left f = 15 and 30 Hz undetermined)."""
    raw = tiny_config(accuracy=0.02)
    raw["systems"]["tiny"]["f"] = [10.0, 15.0]
    with pytest.raises(ConfigError, match=r"does not divide the steps of a period at "
                                          r"f = \[15.0\] Hz .*\[33333\] steps"):
        load_config(raw)
    raw["systems"]["tiny"]["f"] = [10.0, 12.5, 20.0]
    load_config(raw)
