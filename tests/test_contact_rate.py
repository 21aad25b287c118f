"""Issue 20, item 1: dU/dt = z · j from the per-disk contact forces (analysis/contact_rate.py)
and the opt-in dump columns (vibrate.contact_forces)."""

from __future__ import annotations

import gzip

import numpy as np
import pandas as pd
import pytest

from analysis import contact_rate as cr
from analysis.pipeline import analyse_run
from decks import stages
from granwave.config import ConfigError, load_config
from granwave.formats import CONTACT_COLUMNS, DUMP_COLUMNS, write_dump_frame
from granwave.plan import Point, vibrate_params
from tests.conftest import tiny_config


def planted_frame(rng, n=50):
    mass = rng.uniform(0.05, 0.4, n)
    vx = rng.normal(0, 5, n)
    fx = rng.normal(0, 50, n)
    n_pair = rng.integers(0, 5, n)
    n_plate = (rng.uniform(size=n) < 0.2).astype(int)
    return mass, vx, fx, n_pair, n_plate


def test_frame_rate_planted_exactly():
    mass = np.array([1.0, 2.0, 0.5, 4.0])
    vx = np.array([3.0, -1.0, 2.0, -5.0])
    fx = np.array([-2.0, 4.0, 1.0, -8.0])
    n_pair = np.array([2, 1, 0, 3])
    n_plate = np.array([0, 1, 1, 0])
    z, zp, j, zj = cr.frame_rate(mass, vx, fx, n_pair, n_plate)
    # sign(vx) fx / m = -2, -2, +2, +2 -> dU/dt = 0/4 ... use a lopsided one instead
    assert z == pytest.approx(8 / 4) and zp == pytest.approx(2 / 4)
    assert zj == pytest.approx(0.0)
    fx = np.array([-2.0, 4.0, -1.0, 8.0])   # -2, -2, -2, -2
    z, zp, j, zj = cr.frame_rate(mass, vx, fx, n_pair, n_plate)
    assert zj == pytest.approx(-2.0) and j == pytest.approx(-2.0 / 2.0)
    assert z * j == pytest.approx(zj)
    assert np.isnan(cr.frame_rate(mass, vx, fx, 0 * n_pair, 0 * n_plate)[2])


def test_zj_is_the_derivative_of_U_for_planted_motion():
    """Integrate dv = f/m dt for one small step: (U(t+h) - U(t-h))/2h = z·j exactly
    (for constant forces and no sign change of v_x within the step)."""
    rng = np.random.default_rng(3)
    mass, vx, fx, n_pair, n_plate = planted_frame(rng, 400)
    vx = np.where(np.abs(vx) < 0.5, 0.5 * np.sign(vx) + vx, vx)
    h = 1e-4
    u = [np.mean(np.abs(vx + s * h * fx / mass)) for s in (-1, 1)]
    _, _, _, zj = cr.frame_rate(mass, vx, fx, n_pair, n_plate)
    assert zj == pytest.approx((u[1] - u[0]) / (2 * h), rel=1e-9)


@pytest.mark.parametrize("bug", ["no_sign", "no_mass", "no_plate"])
def test_planted_bugs_are_caught(bug):
    """Realistic mistakes (sign(v_x) dropped, mass not divided, plate contacts not
    counted) change z, j or z·j on the planted frame."""
    rng = np.random.default_rng(1)
    mass, vx, fx, n_pair, n_plate = planted_frame(rng)
    good = cr.frame_rate(mass, vx, fx, n_pair, n_plate)
    if bug == "no_sign":
        bad = cr.frame_rate(mass, np.ones_like(vx), fx, n_pair, n_plate)
    elif bug == "no_mass":
        bad = cr.frame_rate(np.ones_like(mass), vx, fx, n_pair, n_plate)
    else:
        bad = cr.frame_rate(mass, vx, fx, n_pair, 0 * n_plate)
    assert not np.allclose(good, bad, rtol=1e-3)


def test_dump_reader_phase_means_and_closure(tmp_path):
    """Planted frames written as the deck writes them: the reader gives each frame's z, j,
    z·j; phase means recover the planted per-phase values; a series whose U has exactly
    the planted derivative closes to rounding, and a mass bug does not."""
    f, dt, n_bins, periods, n = 10.0, 1e-4, 8, 10, 30
    steps_per_frame = int(round(1 / f / n_bins / dt))
    rng = np.random.default_rng(5)
    path = tmp_path / "dump.lammpstrj.gz"
    want = []
    with gzip.open(path, "wt") as out:
        for k in range(periods * n_bins):
            mass, vx, fx, n_pair, n_plate = planted_frame(rng, n)
            b = k % n_bins
            n_pair = np.full(n, b)   # z = b + plate share: depends on the phase only
            table = np.column_stack([np.arange(1, n + 1), np.full(n, 0.1), mass,
                                     rng.uniform(0, 2, n), rng.uniform(0, 1, n), np.zeros(n),
                                     vx, np.zeros(n), np.zeros(n), fx, n_pair, n_plate])
            write_dump_frame(out, k * steps_per_frame, [0, 2, -0.3, 3],
                             DUMP_COLUMNS + CONTACT_COLUMNS, table)
            want.append(cr.frame_rate(mass, vx, fx, n_pair, n_plate))
    rates = cr.read_frame_rates(path)
    want = np.array(want)
    # the dump keeps 8 digits
    np.testing.assert_allclose(rates.z, want[:, 0], rtol=1e-7)
    np.testing.assert_allclose(rates.zj, want[:, 3], rtol=1e-6, atol=1e-6)
    t = rates.step * dt
    table = cr.phase_means(t, {"z": rates.z - rates.z_plate}, f, n_bins)
    np.testing.assert_allclose(table["z"], np.arange(n_bins), atol=1e-12)
    assert table["count"].tolist() == [periods] * n_bins
    # a series (10 rows per frame) whose U has dU/dt = the frames' z·j at the frames
    ts = np.arange(0, t[-1] + 1e-9, dt * steps_per_frame / 10)
    slope = np.interp(ts, t, rates.zj)
    u = np.concatenate([[1.0], 1.0 + np.cumsum(0.5 * (slope[1:] + slope[:-1]) * np.diff(ts))])
    measured = cr.measured_rate(ts, u, t)
    p = np.where(np.mod(ts * f, 1.0) < 0.3, 10.0, 0.0)  # plate force: contact then flight
    flying = cr.flight_mask(ts, p, t, weight=1.0)
    assert flying.sum() == periods * (n_bins - 3)
    period = np.floor(t * f + 1e-9).astype(int)
    good = cr.closure(rates.zj, measured, rates.z, rates.z_plate, flying, period)
    # U sampled between frames is linear: central differences at a frame average the
    # slopes of the two sides; the planted closure's error is that interpolation only
    exact = cr.closure(rates.zj, rates.zj, rates.z, rates.z_plate, flying, period)
    assert exact.rel_err == 0.0 and exact.r == pytest.approx(1.0)
    assert exact.j * exact.z == pytest.approx(exact.zj)
    assert good.rel_err < 0.1 and np.isfinite(good.rel_err_err)
    rel, rel_err = cr.phase_closure(rates.zj, rates.zj, cr.phase_bins(t * f, n_bins),
                                    flying, period)
    assert rel == 0.0 and rel_err == 0.0
    rel, _ = cr.phase_closure(2 * rates.zj, rates.zj, cr.phase_bins(t * f, n_bins),
                              flying, period)
    assert rel == pytest.approx(1.0)
    bad_mass = cr.read_frame_rates(path)  # same frames, mass not divided
    zj_bad = bad_mass.zj * 7.0
    bad = cr.closure(zj_bad, measured, rates.z, rates.z_plate, flying, period)
    assert bad.rel_err > 1.0


def test_dump_without_contact_columns_is_refused(tmp_path):
    path = tmp_path / "dump.lammpstrj.gz"
    with gzip.open(path, "wt") as out:
        write_dump_frame(out, 0, [0, 1, 0, 1], DUMP_COLUMNS, np.ones((2, len(DUMP_COLUMNS))))
    with pytest.raises(Exception, match="contact_forces"):
        cr.read_frame_rates(path)


def test_liggghts_refuses_the_key():
    with pytest.raises(ConfigError, match="vibrate.contact_forces"):
        load_config(tiny_config(engine={"name": "liggghts"},
                                vibrate={"periods": 1.0, "contact_forces": True}))


def test_default_params_do_not_record_the_key():
    cfg = load_config(tiny_config())
    assert "contact_forces" not in vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0))["vibrate"]
    on = load_config(tiny_config(vibrate={"periods": 1.0, "contact_forces": True}))
    assert vibrate_params(on, Point("tiny", 1, 3.0, 10.0))["vibrate"]["contact_forces"]


def test_real_engine_closure(relaxed, tmp_path):
    """The tiny pile vibrated with the key on: the dump has the columns, z > 0 while the
    plate pushes, and z·j follows the series' dU/dt (finite, within 20 % rms); the
    per-run analysis reports the same flight decomposition (observable ContactRate)."""
    cfg = load_config(tiny_config(vibrate={"periods": 3.0, "contact_forces": True}))
    stages.vibrate(vibrate_params(cfg, Point("tiny", 1, 3.0, 10.0)), relaxed, tmp_path)
    obs = analyse_run(tmp_path, cfg["analysis"], out_dir=tmp_path / "analysis")
    res = cr.run_contact_rate(tmp_path, 0.0)
    contact = ~res.in_flight
    assert contact.any() and np.all(res.rates.z[contact] > 0)
    assert res.rates.z_plate[contact].max() > 0
    # the first period (from rest: one landing); later landings of the 40-disk pile are
    # sharper than the series' central difference resolves frame by frame
    everything = cr.closure(res.rates.zj, res.measured, res.rates.z, res.rates.z_plate,
                            res.period == 0, res.period)
    assert np.isfinite(everything.rel_err) and everything.rel_err < 0.2
    assert everything.r > 0.95
    assert np.isfinite(res.flight.rel_err)
    # the pipeline's observable: the same frames (transient 0), the same flight numbers
    g = cfg["gravity"]
    for name, value in (("z", res.flight.z), ("z_err", res.flight.z_err),
                        ("j_over_g", res.flight.j / g), ("closure", res.flight.rel_err),
                        ("bias", res.flight.bias)):
        assert obs[f"contact_flight_{name}"] == pytest.approx(value, rel=1e-9, abs=1e-12), name
    assert obs["contact_flight_frames"] == res.flight.n_frames
    u = float(np.mean(res.u[res.in_flight]))
    assert obs["contact_flight_rate_per_T"] == pytest.approx(
        -res.flight.zj / u * res.period_s, rel=1e-9)
    assert obs["contact_flight_rate_per_T"] == pytest.approx(
        obs["contact_flight_z"] * obs["contact_flight_k_per_T"], rel=1e-9)  # rate = z k
    assert obs["contact_decay_frames"] > 0 and np.isfinite(obs["contact_decay_rate_per_T"])


def test_runs_without_the_key_get_no_contact_scalars(vibrated):
    obs = analyse_run(vibrated, load_config(tiny_config())["analysis"],
                      out_dir=vibrated.parent / "no_contacts")
    assert not [k for k in obs if k.startswith("contact_")]


def _planted_sweep() -> pd.DataFrame:
    """Two seeds at three Γ with planted ContactRate scalars (rate = z k by construction)."""
    rows = []
    for seed, shift in ((1, -0.05), (2, 0.05)):
        for gamma, z, k in ((2.0, 0.6, 4.0), (3.0, 0.35, 2.4), (4.5, 0.7, 8.0)):
            row = {"system": "main", "branch": "independent", "f": 10.0, "seed": seed,
                   "Gamma": gamma, "wave_state": "f/2" if gamma < 4 else "none",
                   "tau_decay_over_T": 1 / (z * k), "tau_decay_err_over_T": 0.01}
            for window, scale in (("decay", 1.0), ("flight", 0.5)):
                zw, kw = scale * (z + shift), k
                row.update({f"contact_{window}_z": zw, f"contact_{window}_z_err": 0.01,
                            f"contact_{window}_k_per_T": kw,
                            f"contact_{window}_rate_per_T": zw * kw,
                            f"contact_{window}_closure": 0.1})
            rows.append(row)
    return pd.DataFrame(rows)


def test_fig15_draws_the_seed_means_and_their_standard_errors(tmp_path):
    """Fig. 15 on a planted 2-seed sweep: the decay curve of each panel is the seed mean,
    its error bar the standard error over seeds (here |shift| = 0.05 in z: 0.05 · √2 / √2);
    a config without vibrate.contact_forces skips the figure and says why."""
    from analysis.figure_registry import skipped
    from analysis.sweep_figures import fig_contact_rate

    table = _planted_sweep()
    fig = fig_contact_rate(tmp_path, {"system": "main"}, table)
    z_ax = fig.axes[1]
    decay = z_ax.containers[0]  # the first errorbar drawn: over the decays
    line, _caps, (bars,) = decay
    np.testing.assert_allclose(np.asarray(line.get_ydata(), float), [0.6, 0.35, 0.7])
    half_heights = [abs(seg[1, 1] - seg[0, 1]) / 2 for seg in bars.get_segments()]
    np.testing.assert_allclose(half_heights, [0.05] * 3)  # std 0.0707 / √2
    rate_line = fig.axes[3].containers[0][0]
    np.testing.assert_allclose(np.asarray(rate_line.get_ydata(), float),
                               [0.6 * 4.0, 0.35 * 2.4, 0.7 * 8.0])
    assert "vibrate.contact_forces is off" in skipped(load_config(tiny_config()))[
        "fig15_contact_rate"]
    on = load_config(tiny_config(vibrate={"contact_forces": True}))
    assert "fig15_contact_rate" not in skipped(on)
