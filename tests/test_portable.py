"""A results folder moved elsewhere can be rerun by hand: decks name files relative to
their run folder, and load the plugin from this checkout's build (real engine)."""

from __future__ import annotations

import shutil

import numpy as np

from analysis.readers import read_series
from decks import stages
from decks.engine import run_engine
from decks.plugin import build_plugin
from granwave.plan import Point, vibrate_params


def test_a_copied_run_folder_reruns_its_decks_there(tiny_cfg, relaxed, tmp_path):
    seed_dir = relaxed.parent.parent  # pack.data, relax/ and, beside them, the run
    params = vibrate_params(tiny_cfg, Point("tiny", 1, 3.0, 10.0))
    run = seed_dir / "G3_f10_portable"
    stages.vibrate(params, relaxed, run)
    decks = {"relax": (seed_dir / "relax" / "relax.lmp").read_text(),
             "vibrate": (run / "vibrate.lmp").read_text()}
    assert 'read_data       "../pack.data"' in decks["relax"]
    assert 'read_restart    "../relax/relax.restart"' in decks["vibrate"]
    for text in decks.values():
        # the one absolute path is the plugin's, a build product of this checkout (as the
        # engine binary is): the decks load it from there wherever the folder goes
        loads = [ln for ln in text.splitlines() if ln.startswith("plugin load")]
        assert loads == [f'plugin load     "{build_plugin()}"']
        rest = "\n".join(ln for ln in text.splitlines() if ln not in loads)
        assert str(seed_dir) not in rest and '"/' not in rest

    moved = tmp_path / "elsewhere" / "seed1"
    shutil.copytree(seed_dir, moved)
    shutil.rmtree(run)  # nothing may still point at the original folder
    (moved / "G3_f10_portable" / "series.txt").rename(tmp_path / "series.txt")
    # the vibrated run, by hand from inside its folder: the same trajectory
    deck = moved / "G3_f10_portable" / "vibrate.lmp"
    out = [deck.parent / "series.part", deck.parent / "dump.part.gz"]
    run_engine(deck, deck.parent / "rerun.log", params["N"], out)
    again = read_series(out[0])
    first = read_series(tmp_path / "series.txt")
    for name in ("t", "com_y", "U", "p"):
        np.testing.assert_array_equal(again[name], first[name], err_msg=name)
    # the relaxation too (it reads ../pack.data)
    relax_deck = moved / "relax" / "relax.lmp"
    (moved / "relax" / "relax.restart").unlink()
    run_engine(relax_deck, relax_deck.parent / "rerun.log", params["N"],
               [moved / "relax" / "relax.restart"])
    assert (moved / "relax" / "relax.restart").stat().st_size > 0
