"""The simulation fit of c (method="simulation") and the honest intervals of both methods.

Fast cells only: coarse grids (r every 1 mm, time every 0.1 s to 3 s); the coverage
study itself is ``benchmarks/coverage.py`` (docs/inference.md).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
from _cli_runner import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

import ndt_xr
from ndt_xr.analysis import robust, simulation_interval
from ndt_xr_cli.main import app

SIGMA = 0.02  # mm, as the bundled campaign


def _scene(c, mu=0.45, amplitude=(0.04, 0.1, 0.4), frequency=(200.0, 100.0, 50.0),
           sigma=SIGMA, seed=3, label_mu=None):
    """Runs made by the simulator (default accuracy) plus white noise, all samples."""
    n = len(amplitude)
    like = ndt_xr.paper_pile(mu=mu, amplitude=list(amplitude), frequency=list(frequency),
                             dr=1.0, t_end=3.0, dt_out=0.1, run=[f"r{i}" for i in range(n)])
    sim = ndt_xr.simulate(like, c)
    ds = sim[["h", "amplitude", "frequency", "mu", "r0", "h0"]].copy()
    rng = np.random.default_rng(seed)
    ds["h"] = ds["h"] + rng.normal(0.0, sigma, ds["h"].shape)
    ds["h"].attrs = {"units": "mm"}
    if label_mu is not None:
        ds["mu"] = xr.full_like(ds["mu"], label_mu)
    return ds


@pytest.fixture(scope="module")
def scene():
    c = np.array([0.05, 0.068, 0.09])
    return c, _scene(c)


@pytest.fixture(scope="module")
def sim_fit(scene):
    return ndt_xr.fit_c(scene[1], method="simulation")


def test_simulation_fit_recovers_known_c_within_its_interval(scene, sim_fit):
    c_true, _ = scene
    lo, hi = sim_fit["c_ci_low"].values, sim_fit["c_ci_high"].values
    assert np.all((lo <= c_true) & (c_true <= hi)), (lo, sim_fit["c"].values, hi)
    # the interval is informative: well under 1 % of c on these runs
    assert np.all((hi - lo) / c_true < 0.01)
    np.testing.assert_allclose(sim_fit["residual_rms"].values, SIGMA, rtol=0.1)
    # one main solve, the fast companion, its initial-profile modes and the gain companion
    assert np.all(sim_fit["n_simulations"].values == 3 + simulation_interval.INITIAL_MODES)
    # the robust stderr is the HAC part and the first profile's noise in quadrature
    np.testing.assert_allclose(sim_fit["c_stderr_robust"].values, np.hypot(
        sim_fit["c_stderr_noise"].values, sim_fit["c_stderr_initial"].values), rtol=1e-9)
    assert np.all(sim_fit["c_stderr_initial"].values > 0)


def test_free_mu_detects_a_wrong_mu():
    c_true = np.array([0.068, 0.068])
    ds = _scene(c_true, amplitude=(0.04, 0.4), frequency=(200.0, 50.0), label_mu=0.50)
    fixed = ndt_xr.fit_c(ds, method="simulation", initial_modes=0)
    free = ndt_xr.fit_c(ds, method="simulation", free_mu=True, initial_modes=1)
    mu, se = free["mu_fit"].values, free["mu_stderr"].values
    assert np.all(np.abs(mu - 0.45) <= 4 * se), (mu, se)
    assert np.all(np.abs(mu - 0.50) > 20 * se)  # the labelled mu is rejected
    assert np.all(free["residual_rms"].values < 0.7 * fixed["residual_rms"].values)
    assert np.all(np.abs(free["c"].values / c_true - 1) < 0.02)
    assert free["mu_fit"].attrs["units"] == "1"


def test_free_h0_recovers_the_edge_height():
    ds = _scene(np.array([0.068]), amplitude=(0.1,), frequency=(100.0,))
    ds["h0"] = xr.full_like(ds["h0"], 1.1)  # labelled 0.1 mm too high
    free = ndt_xr.fit_c(ds, method="simulation", free_h0=True, initial_modes=0)
    assert abs(float(free["h0_fit"][0]) - 1.0) < 5 * float(free["h0_stderr"][0]) + 1e-3
    assert free["h0_fit"].attrs["units"] == "mm"


def test_lazy_equals_eager(scene, sim_fit):
    lazy = ndt_xr.fit_c(scene[1].chunk({"run": 2}), method="simulation")
    assert lazy["c"].chunks is not None  # nothing computed yet
    lazy = lazy.compute()
    # the compiled solver adapts its step per run: chunking changes nothing but the
    # rounding of the per-block sums
    for name in sim_fit.data_vars:
        np.testing.assert_allclose(lazy[name].values, sim_fit[name].values, rtol=1e-12, atol=1e-14,
                                   err_msg=name)


def test_methods_agree_on_the_bundled_campaign_subset():
    """One condition of the bundled campaign (three repeats, v_vib = 126 mm/s)."""
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "datasets" / "campaign.nc"
    ds = ndt_xr.open_profiles(path).isel(run=[0, 1, 2])
    res = ndt_xr.analyze(ds, method="simulation", details=True)  # c_qh: a detail
    c, q = res["c"].values, res["c_qh"].values
    assert np.all(np.abs(c / q - 1) < 0.02)  # within the q/h method's known bias
    half = res["c_ci_high"].values - c
    half_q = res["c_qh_ci_high"].values - q
    assert abs(c.mean() - q.mean()) <= np.hypot(half.mean(), half_q.mean())
    truth = ds["c_true"].values
    assert np.all((res["c_ci_low"].values <= truth) & (truth <= res["c_ci_high"].values))
    assert int(res["n_runs"][0]) == 3
    assert res["c_mean_ci_low"][0] <= res["c_mean"][0] <= res["c_mean_ci_high"][0]


def test_every_new_variable_has_units_and_names_its_interval(scene, sim_fit):
    qh = ndt_xr.fit_c(scene[1])
    for fit in (qh, sim_fit):
        for name, var in fit.data_vars.items():
            assert "units" in var.attrs and "long_name" in var.attrs, name
        assert "interval" in fit["c"].attrs and "interval" in fit["c_ci_low"].attrs
        assert fit["c_ci_low"].attrs["interval"] == fit.attrs["interval"]
    assert "jackknife" in qh["c"].attrs["interval"]
    assert "initial-profile" in sim_fit["c"].attrs["interval"]
    cond = ndt_xr.analyze(scene[1], free_mu=True, details=True)
    for name in ("c_pooled", "overall_c_mean", "c_free", "c_qh"):  # every c says its interval
        if name in cond:
            assert "interval" in cond[name].attrs, name
    for name in ("c_mean_stderr", "c_mean_ci_low", "c_mean_ci_high"):
        assert cond[name].attrs["units"] == "1"
        assert "repeats" in cond[name].attrs["interval"] or "n-1" in cond[name].attrs[
            "interval"]


@pytest.mark.parametrize("kwargs, match", [
    ({"method": "bogus"}, "method"),
    ({"free_h0": True}, "free_h0"),
    ({"method": "simulation", "initial_modes": -1}, "initial_modes"),
    ({"method": "simulation", "accuracy": "perfect"}, "accuracy"),
])
def test_bad_options_raise_parameter_error(scene, kwargs, match):
    with pytest.raises(ndt_xr.ParameterError, match=match):
        ndt_xr.fit_c(scene[1].isel(run=[0]), **kwargs)


def test_simulation_method_refuses_a_kinematics_dataset(scene):
    kin = ndt_xr.kinematics(scene[1].isel(run=[0]))
    with pytest.raises(ndt_xr.ParameterError, match="profiles dataset"):
        ndt_xr.fit_c(kin, method="simulation")


@settings(max_examples=3, deadline=None, derandomize=True)
@given(factor=st.floats(0.3, 3.0))
def test_time_rescaling_identity(factor):
    """h(r, t; k·c) = h(r, k·t; c): the identity the one-solve fit rests on."""
    like = ndt_xr.paper_pile(dr=2.0, t_end=1.0, dt_out=0.25)
    fast = ndt_xr.simulate(like, 0.068 * factor, accuracy="fast")
    slow_like = like.assign_coords(time=("time", like["time"].values * factor,
                                         {"units": "s"}))
    slow = ndt_xr.simulate(slow_like, 0.068, accuracy="fast")
    np.testing.assert_allclose(fast["h"].values, slow["h"].values, atol=3e-3)


@pytest.mark.parametrize("scores, lag, meat", [
    ([[1.0, 2.0, 3.0]], 0, 14.0),              # lag 0: sum of squares
    ([[1.0, 2.0, 3.0]], 1, 14.0 + 0.5 * 2 * 8),  # + 2·½·(1·2 + 2·3)
    ([[1.0, -1.0, 1.0, -1.0]], 1, 4.0 - 3.0),  # alternating: negative autocovariance
])
def test_newey_west_table(scores, lag, meat):
    s = np.asarray(scores)[None]  # (run, param, time)
    assert simulation_interval.newey_west(s, lag)[0, 0, 0] == pytest.approx(meat)


def test_combine_repeats_table():
    c = np.array([1.0, 2.0, 3.0, 5.0, 5.0, np.nan])
    se = np.array([0.1, 0.1, 0.1, 10.0, 10.0, 1.0])
    index = np.array([0, 0, 0, 1, 1, 1])
    stderr, half, n = robust.combine_repeats(c, se, index, 2)
    assert n.tolist() == [3.0, 2.0]
    # condition 0: spread dominates (sd 1 → 1/√3); condition 1: within-run dominates
    assert stderr[0] == pytest.approx(1.0 / np.sqrt(3.0))
    assert stderr[1] == pytest.approx(np.sqrt(100.0 / 2.0))
    from scipy.stats import t

    assert half[0] == pytest.approx(t.ppf(0.975, 2) * stderr[0])


def test_cli_method_simulation_json(scene, tmp_path):
    path = tmp_path / "runs.nc"
    ndt_xr.save_profiles(scene[1].isel(run=[2]), path)
    res = CliRunner().invoke(app, ["analyze", str(path), "--method", "simulation", "--json",
                                   "--details"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    run = doc["runs"][0]
    assert run["c_ci_low"] <= run["c"] <= run["c_ci_high"]
    assert run["n_simulations"] == 3 + simulation_interval.INITIAL_MODES and "c_qh" in run
    assert doc["analysis"]["method"] == "simulation"
    assert "c_mean_ci_low" in doc["conditions"][0]
    bad = CliRunner().invoke(app, ["analyze", str(path), "--method", "qh", "--free-h0"])
    assert bad.exit_code == 2 and bad.output.startswith("error: --free-h0")


def test_negative_first_profile_sample_is_clipped_not_refused(scene):
    """Regression: noise that pushes a first-profile sample below 0 made the simulator
    refuse the whole batch (negative heights); the fit clips it to 0."""
    ds = scene[1].isel(run=[2]).copy(deep=True)
    h = ds["h"].values
    h[0, 0, -3] = -0.01
    ds["h"] = (("run", "time", "r"), h, {"units": "mm"})
    fit = ndt_xr.fit_c(ds, method="simulation", initial_modes=0)
    assert np.isfinite(float(fit["c"][0]))


@settings(max_examples=25, deadline=None)
@given(v=st.lists(st.floats(0.1, 10.0), min_size=8, max_size=8),
       s=st.lists(st.floats(0.02, 0.4), min_size=8, max_size=8))
def test_qh_jackknife_equals_brute_force_refits(v, s):
    """The q/h interval's jackknife from per-bin sums equals refitting without each bin."""
    from ndt_xr.physics.law import phi

    v = np.asarray(v).reshape(1, 4, 2)
    s = np.asarray(s).reshape(1, 4, 2)
    mu, vv = np.array([0.45]), np.array([50.0])
    g = vv[0] / mu[0] ** 2 * phi(s, mu[0], delta=0.0)
    c = np.array([np.sum(v * g) / np.sum(g * g)])
    se, nbin = robust._qh_kernel(v, s, mu, vv, c, s_jam=0.0)
    minus = np.array([np.sum(np.delete(v * g, b, 1)) / np.sum(np.delete(g * g, b, 1))
                      for b in range(4)])
    expected = np.sqrt(3 / 4 * np.sum((minus - minus.mean()) ** 2))
    assert int(nbin[0]) == 4
    assert se[0] == pytest.approx(expected, rel=1e-9)


def test_accessor_delegates_the_simulation_method(scene):
    ds = scene[1].isel(run=[2])
    via_accessor = ds.ndt.fit_c(method="simulation", initial_modes=0)
    direct = ndt_xr.fit_c(ds, method="simulation", initial_modes=0)
    np.testing.assert_array_equal(via_accessor["c"].values, direct["c"].values)
    assert ds.ndt.analyze(method="simulation", initial_modes=0).attrs["method"] == "simulation"
