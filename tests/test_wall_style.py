"""engine.wall_style: the plugin's wall (plugins/totalshear, ``history rescaled``) against
LAMMPS's own ``wall/gran granular hooke ... linear_history ... mass_velocity``.

The plugin's wall is the default because it is faster for the same numbers; these tests
hold it to "the same numbers": a walled pile relaxed and vibrated with each style, with
every disk-plate and disk-wall contact the run has, writes the same series and dumps to
the last bit. Also: the default leaves the runs' recorded parameters as they were, and
the total rule cannot ask for LAMMPS's own wall.
"""

from __future__ import annotations

import gzip

import numpy as np
import pytest

from decks import stages
from granwave import formats as F
from granwave.config import ConfigError, load_config
from granwave.plan import Point, relax_params, vibrate_params
from tests.conftest import tiny_config

WALLED = {"tiny": {"W": 2.0, "N": 40, "Gamma": [3.0], "f": [10.0], "walls": "frictional"}}


def _run(tmp_path, wall_style: str, frame: str) -> tuple[bytes, bytes, np.ndarray]:
    cfg = load_config(tiny_config(systems=WALLED, engine={"frame": frame,
                                                          "wall_style": wall_style}))
    d = tmp_path / wall_style
    d.mkdir()
    params = relax_params(cfg, "tiny", 1)
    stages.pack(params, d / F.PACK_DATA, d / F.PACK_META)
    stages.relax(params, d / F.PACK_DATA, d / "relax")
    run = d / "run"
    stages.vibrate(vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0)),
                   d / "relax" / F.RELAX_RESTART, run)
    deck = (run / "vibrate.lmp").read_text()
    assert ("wall/gran/total" in deck) == (wall_style == "plugin")
    series = (run / F.SERIES).read_bytes()
    with gzip.open(run / F.DUMP) as fh:
        dump = fh.read()
    return series, dump, np.loadtxt(run / F.SERIES, comments="#")


@pytest.mark.parametrize("frame", ["lab", "plate"])
def test_the_plugin_walls_give_lammps_numbers_to_the_last_bit(tmp_path, frame):
    plugin_series, plugin_dump, table = _run(tmp_path, "plugin", frame)
    lammps_series, lammps_dump, _ = _run(tmp_path, "lammps", frame)
    # the run has contacts to compare: the pile presses on the plate and leaves it
    p = table[:, F.SERIES_COLUMNS.index("p")]
    assert p.max() > 0 and (p == 0).any()
    assert plugin_series == lammps_series
    assert plugin_dump == lammps_dump


def test_the_default_wall_style_is_not_recorded():
    """Runs of the default keep the parameters (and Snakemake's params trigger) they had
    before the key existed; the other style is recorded."""
    default = relax_params(load_config(tiny_config()), "tiny", 1)
    assert "wall_style" not in default["engine"]
    other = relax_params(load_config(tiny_config(engine={"wall_style": "lammps"})), "tiny", 1)
    assert other["engine"]["wall_style"] == "lammps"


def test_the_total_rule_needs_the_plugin_wall():
    raw = tiny_config(engine={"wall_style": "lammps"}, contact={"shear_history": "total"})
    with pytest.raises(ConfigError, match=r"engine.wall_style' = 'lammps'.*use plugin"):
        load_config(raw)
