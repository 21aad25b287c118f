"""Continuation sweeps (systems.<name>.branches: up, down): each Γ starts from the previous
point's final state, a chain in the DAG; the default independent points start from the
relaxed pile."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from analysis.readers import iter_frames
from decks import stages
from granwave.config import ConfigError, load_config
from granwave.plan import points, previous_point, vibrate_params
from tests.conftest import ROOT, tiny_config


def chain_config(**vibrate) -> dict:
    raw = tiny_config(vibrate={"periods": 1, **vibrate})
    raw["systems"]["tiny"].update(Gamma=[2.0, 3.0, 4.0],
                                  branches=["independent", "up", "down"])
    return raw


def test_chain_order():
    cfg = load_config(chain_config())
    by_key = {p.key: p for p in points(cfg)}
    assert sorted(by_key) == sorted(f"G{g}_f10{b}" for g in (2, 3, 4)
                                    for b in ("", "_up", "_down"))
    start = {k: (prev.key if (prev := previous_point(cfg, p)) else None)
             for k, p in by_key.items()}
    assert start == {
        "G2_f10": None, "G3_f10": None, "G4_f10": None,
        "G2_f10_up": None, "G3_f10_up": "G2_f10_up", "G4_f10_up": "G3_f10_up",
        "G4_f10_down": "G4_f10_up", "G3_f10_down": "G4_f10_down",
        "G2_f10_down": "G3_f10_down",
    }
    assert vibrate_params(cfg, by_key["G3_f10_down"])["starts_from"] == "G4_f10_down"
    assert vibrate_params(cfg, by_key["G2_f10_up"])["starts_from"] == "relaxed pile"


@pytest.mark.parametrize("bad, needle", [
    ({"branches": ["down"]}, "down starts from the up branch"),
])
def test_chain_needs_up(bad, needle):
    raw = chain_config()
    raw["systems"]["tiny"].update(bad)
    with pytest.raises(ConfigError, match=needle):
        load_config(raw)


def test_chain_needs_whole_periods():
    with pytest.raises(ConfigError, match=r"vibrate.periods' = 1.5 must be a whole number"):
        load_config(chain_config(periods=1.5))


def test_chain_in_the_dag(tmp_path):
    """A dry run wires each chained vibrate job to its predecessor's final state."""
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(chain_config()))
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "--directory",
           str(tmp_path), "--configfile", str(tmp_path / "config.yaml"), "--cores", "1",
           "--dag"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    label = {m[1]: (m[2], m[3]) for m in re.finditer(
        r'(\d+)\[label = "(\w+)[^"]*?point: ([^"\\]+)', out)}
    vib = {point: node for node, (rule, point) in label.items() if rule == "vibrate"}
    edges = set(re.findall(r"(\d+) -> (\d+)", out))
    chained = {(label[a][1], label[b][1]) for a, b in edges
               if a in label and b in label and label[a][0] == label[b][0] == "vibrate"}
    assert chained == {("G2_f10_up", "G3_f10_up"), ("G3_f10_up", "G4_f10_up"),
                       ("G4_f10_up", "G4_f10_down"), ("G4_f10_down", "G3_f10_down"),
                       ("G3_f10_down", "G2_f10_down")}
    assert len(vib) == 9


@pytest.mark.slow
def test_next_point_starts_from_the_final_state(relaxed, tmp_path):
    """The second point of a chain starts where the first ended (real engine)."""
    cfg = load_config(chain_config())
    by_key = {p.key: p for p in points(cfg)}
    first, second = tmp_path / "G2_f10_up", tmp_path / "G3_f10_up"
    stages.vibrate(vibrate_params(cfg, by_key["G2_f10_up"]), relaxed, first)
    stages.vibrate(vibrate_params(cfg, by_key["G3_f10_up"]), first / "final.restart", second)
    end = list(iter_frames(first / "dump.lammpstrj.gz"))[-1]
    start = next(iter_frames(second / "dump.lammpstrj.gz"))
    assert end.step == vibrate_params(cfg, by_key["G2_f10_up"])["steps"] and start.step == 0
    for name in ("x", "y", "vx", "vy"):
        np.testing.assert_allclose(getattr(start, name), getattr(end, name), atol=1e-6)
