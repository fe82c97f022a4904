"""Issue 11, second round: the compiled fit loops, the q/h bias-aware interval, the
numerical bound of the simulation fit on noise-free runs and the first-profile residual
pattern.  Fast cells only (coarse grids); the coverage study is benchmarks/coverage.py.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

import ndt_xr
from ndt_xr.analysis import simulation_interval, time_rescaling
from ndt_xr.analysis.simulation_fit import fit_simulation
from ndt_xr.data.schema import canonical
from ndt_xr.errors import ParameterError

pytestmark = pytest.mark.filterwarnings("ignore::ndt_xr.errors.RegimeWarning")


def _hermite_numpy(knots, values, x):
    """The numpy cubic Hermite interpolation the compiled loop replaced (reference)."""
    slopes = np.gradient(values, knots, axis=1)
    k = np.clip(np.searchsorted(knots, x, side="right") - 1, 0, knots.size - 2)
    width = (knots[k + 1] - knots[k])[..., None]
    s = (x - knots[k])[..., None] / width
    runs = np.arange(x.shape[0])[:, None]
    y0, y1 = values[runs, k], values[runs, k + 1]
    m0, m1 = slopes[runs, k] * width, slopes[runs, k + 1] * width
    a2, a3 = 3.0 * (y1 - y0) - 2.0 * m0 - m1, 2.0 * (y0 - y1) + m0 + m1
    return (y0 + s * m0 + s**2 * a2 + s**3 * a3,
            (m0 + 2.0 * s * a2 + 3.0 * s**2 * a3) / width)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_knot=st.integers(3, 12), n_free=st.integers(0, 2))
def test_compiled_loops_equal_numpy(seed, n_knot, n_free):
    """Hermite value/derivative, knot slopes and the fused normal equations equal the
    numpy formulas on random non-uniform knots, with and without free parameters."""
    rng = np.random.default_rng(seed)
    knots = np.cumsum(rng.uniform(0.1, 1.0, n_knot)) - 0.1
    values = rng.normal(size=(3, n_knot, 4))
    t = np.sort(rng.uniform(0.0, knots[-1], 5))
    alpha = rng.uniform(0.3, 1.0, 3)
    x = alpha[:, None] * t[None, :]
    base = time_rescaling.Spline(knots, values)
    np.testing.assert_allclose(base.slopes, np.gradient(values, knots, axis=1), atol=1e-12)
    for got, want in zip(base(x), _hermite_numpy(knots, values, x), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    diffs = [time_rescaling.Spline(knots, rng.normal(size=values.shape)) for _ in range(n_free)]
    dtheta = rng.normal(size=(3, n_free))
    h_obs = rng.normal(size=(3, t.size, 4))
    mask = rng.uniform(size=h_obs.shape) < 0.8
    stack = np.stack([base.values] + [d.values for d in diffs])
    slopes = np.stack([base.slopes] + [d.slopes for d in diffs])
    jac = np.empty((3, 1 + n_free, t.size, 4))
    res = np.empty(h_obs.shape)
    jtj, jtr = time_rescaling.gauss_newton(knots, stack, slopes, h_obs, mask, t, alpha, dtheta,
                                      True, jac, res)
    value, deriv = _hermite_numpy(knots, values, x)
    cols = [deriv * t[None, :, None]]
    for k, d in enumerate(diffs):
        dv = _hermite_numpy(knots, d.values, x)[0]
        cols.append(dv)
        value = value + dtheta[:, k, None, None] * dv
    want_jac = np.where(mask[:, None], np.stack(cols, axis=1), 0.0)
    want_res = np.where(mask, h_obs - value, 0.0)
    np.testing.assert_allclose(jac, want_jac, atol=1e-10)
    np.testing.assert_allclose(res, want_res, atol=1e-10)
    np.testing.assert_allclose(jtj, np.einsum("nptr,nqtr->npq", want_jac, want_jac),
                               atol=1e-9)
    np.testing.assert_allclose(jtr, np.einsum("nptr,ntr->np", want_jac, want_res), atol=1e-9)


def test_solver_input_is_what_canonical_would_make():
    """solve_batch marks its like-dataset canonical to skip a second validation: it must
    be exactly what canonical() returns for it."""
    r = np.linspace(0.0, 40.0, 9)
    params = dict(amplitude=np.array([0.04, 0.4]), frequency=np.array([200.0, 50.0]),
                  mu=np.array([0.45, 0.45]), h0=np.array([1.0, 1.0]), r0=40.0)
    h = np.stack([10.0 - 0.2 * r, 9.0 - 0.2 * r])
    like = time_rescaling.like_dataset(h, r, np.linspace(0.0, 1.0, 5), params)
    xr.testing.assert_identical(canonical(like.copy(deep=True)), like)


def _noise_free(amplitude, frequency, c, accuracy="reference"):
    like = ndt_xr.paper_pile(mu=0.45, amplitude=amplitude, frequency=frequency, dr=1.0,
                             t_end=3.0, dt_out=0.1)
    return ndt_xr.simulate(like, c, accuracy=accuracy)[["h", "amplitude", "frequency",
                                                       "mu", "r0", "h0"]]


@pytest.fixture(scope="module")
def slow_exact():
    """A noise-free slow run (v_vib ≈ 10 mm/s, c = 0.09), made at reference accuracy."""
    return 0.09, _noise_free(0.01, 160.0, 0.09)


def test_noise_free_simulation_interval_covers_the_truth(slow_exact):
    """Regression (docs/inference.md, σ = 0, v_vib = 10, c = 0.09): |c − c_fast|/2 was
    smaller than the default solve's error (same-sign errors), so the interval missed
    the truth.  On noise-free data a finer companion now bounds the numerics."""
    c_true, ds = slow_exact
    fit = fit_simulation(ds)
    lo, hi = float(fit["c_ci_low"][0]), float(fit["c_ci_high"][0])
    assert lo <= c_true <= hi, (lo, float(fit["c"][0]), hi)
    # main, fast, modes, gain companions + the fine companion
    assert int(fit["n_simulations"][0]) == 4 + simulation_interval.INITIAL_MODES
    assert (hi - lo) / c_true < 1e-3  # still a tight interval


def test_noisy_runs_keep_the_coarse_numerical_bound():
    """The finer companion is for noise-free data only: on noisy runs the numerics are
    negligible next to the noise and no extra solve is made."""
    ds = _noise_free([0.04, 0.4], [200.0, 50.0], 0.068, accuracy="default")
    ds["h"] = ds["h"] + np.random.default_rng(5).normal(0.0, 0.02, ds["h"].shape)
    fit = fit_simulation(ds)
    assert np.all(fit["n_simulations"].values == 3 + simulation_interval.INITIAL_MODES)


def test_qh_bootstrap_interval_covers_the_noise_free_truth(slow_exact):
    """Regression (q/h coverage 0 % on noise-free data): the jackknife interval misses
    the truth by the method's own bias (finite bins and window); the bootstrap interval,
    the default since the coverage study, carries that bias and covers it.  The reported
    c is the bias-corrected centre of that interval (regression: the paper's c, reported
    before, lay outside it); the paper's is kept as c_paper."""
    c_true, ds = slow_exact
    plain = ndt_xr.analyze(ds, method="qh", qh_bootstrap=0)
    boot = ndt_xr.analyze(ds, method="qh", details=True)  # q/h's default: 20 replicates
    assert float(boot["c_paper"][0]) == float(plain["c"][0])
    np.testing.assert_allclose(boot["c"].values,
                               boot["c_paper"].values - boot["c_bias_estimate"].values)
    assert boot["c_ci_low"][0] <= boot["c"][0] <= boot["c_ci_high"][0]
    assert not boot["c_ci_low"][0] <= boot["c_paper"][0] <= boot["c_ci_high"][0]
    assert abs(float(boot["c"][0]) - c_true) < abs(float(plain["c"][0]) - c_true)
    bias = float(plain["c"][0]) - c_true
    assert bias < 0  # the method reads low on noise-free runs ...
    assert not plain["c_ci_low"][0] <= c_true <= plain["c_ci_high"][0]  # ... beyond its jackknife
    assert boot["c_ci_low"][0] <= c_true <= boot["c_ci_high"][0]
    np.testing.assert_allclose(float(boot["c_bias_estimate"][0]), bias, rtol=0.05)
    for name in ("c_ci_low_jackknife", "c_ci_high_jackknife", "c_stderr_jackknife"):
        np.testing.assert_array_equal(boot[name].values, plain[name.replace(
            "_jackknife", "").replace("stderr", "stderr_robust")].values)
    assert "bootstrap" in boot["c_ci_low"].attrs["interval"]
    assert int(boot["n_bootstrap"][0]) == 20
    assert "jackknife" in plain["c_ci_low"].attrs["interval"]
    for name in ("c_bias_estimate", "sigma_bootstrap", "c_numerical_bootstrap"):
        assert boot[name].attrs["units"] in ("1", "mm")


def test_qh_bootstrap_sees_the_noise_rectification_of_slow_runs():
    """On a slow noisy run Eq. 1's |Δh| makes c read high; the bootstrap estimates that
    bias from the data (σ̂ from second differences, independent of the fitted c)."""
    ds = _noise_free(0.01, 160.0, 0.05, accuracy="default")
    ds["h"] = ds["h"] + np.random.default_rng(2).normal(0.0, 0.04, ds["h"].shape)
    res = ndt_xr.analyze(ds, method="simulation", qh_bootstrap=8, details=True)
    np.testing.assert_allclose(float(res["qh_sigma_bootstrap"][0]), 0.04, rtol=0.15)
    assert float(res["c_qh_bias_estimate"][0]) > 0.02 * 0.05  # > +2 % of c
    assert float(res["c_qh_ci_low"][0]) <= 0.05 <= float(res["c_qh_ci_high"][0])


@pytest.mark.parametrize("value", [1, -2, 2.5])
def test_qh_bootstrap_refuses_bad_counts(value):
    ds = ndt_xr.simulate(ndt_xr.paper_pile(t_end=1.0, dr=2.0), 0.068)
    with pytest.raises(ParameterError, match="qh_bootstrap"):
        ndt_xr.analyze(ds, qh_bootstrap=value)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_without_modes_removes_exactly_the_mode_pattern(seed):
    """Residuals plus a pattern along the mode responses (orthogonalised against the
    Jacobian) come back as the residuals; residuals orthogonal to both stay as they are."""
    rng = np.random.default_rng(seed)
    n, p, m, nt, nr = 2, 1, 3, 6, 5
    jac = rng.normal(size=(n, p, nt, nr))
    g = rng.normal(size=(n, m, nt, nr))
    inv = np.linalg.inv(np.einsum("nptr,nqtr->npq", jac, jac))
    shift = np.einsum("npq,nmq->nmp", inv, np.einsum("nptr,nmtr->nmp", jac, g))
    gp = g - np.einsum("nmp,nptr->nmtr", shift, jac)
    basis = np.concatenate([jac, gp], axis=1).reshape(n, p + m, -1)
    noise = rng.normal(size=(n, nt * nr))
    for i in range(n):  # the part of the noise orthogonal to J and G
        q, _ = np.linalg.qr(basis[i].T)
        noise[i] -= q @ (q.T @ noise[i])
    noise = noise.reshape(n, nt, nr)
    np.testing.assert_allclose(simulation_interval.without_modes(noise, jac, g, shift), noise,
                               atol=1e-10)
    pattern = np.einsum("nm,nmtr->ntr", rng.normal(size=(n, m)), gp)
    np.testing.assert_allclose(simulation_interval.without_modes(noise + pattern, jac, g, shift),
                               noise, atol=1e-8)


def test_cli_qh_bootstrap_json(tmp_path):
    """--qh-bootstrap: the JSON carries the bias estimate, both q/h intervals and says
    which interval each is; too few replicates is a one-line error, exit 2."""
    import json

    from _cli_runner import CliRunner

    from ndt_xr_cli.main import app

    ds = _noise_free(0.4, 50.0, 0.068, accuracy="default")
    ds["h"] = ds["h"] + np.random.default_rng(4).normal(0.0, 0.02, ds["h"].shape)
    path = tmp_path / "runs.nc"
    ndt_xr.save_profiles(ds, path)
    res = CliRunner().invoke(app, ["analyze", str(path), "--method", "simulation",
                                   "--qh-bootstrap", "4", "--json", "--details"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    run = doc["runs"][0]
    for key in ("c_qh_bias_estimate", "c_qh_ci_low_jackknife", "c_qh_ci_high_jackknife",
                "c_qh_ci_low", "c_qh_ci_high"):
        assert np.isfinite(run[key]), key
    assert "bootstrap" in doc["analysis"]["qh_interval"]
    bad = CliRunner().invoke(app, ["analyze", str(path), "--qh-bootstrap", "1"])
    assert bad.exit_code == 2 and bad.output.startswith("error: --qh-bootstrap")
    assert len(bad.output.strip().splitlines()) == 1


BOOT_VARS = ("c_ci_low", "c_ci_high", "c_bias_estimate", "c_stderr_robust",
             "sigma_bootstrap", "c_numerical_bootstrap")


@pytest.fixture(scope="module")
def noisy_three():
    """Three noisy runs (two vibrations) without an h0 variable (h0 from the profile)."""
    ds = _noise_free([0.04, 0.1, 0.04], [200.0, 100.0, 150.0], 0.068, accuracy="fast")
    ds = ds.assign_coords(run=["a", "b", "c"]).drop_vars("h0")
    ds["h"] = ds["h"] + np.random.default_rng(11).normal(0.0, 0.02, ds["h"].shape)
    return ds


# what is tested is the interval's independence of the other runs; the model check's
# verdict on these short noisy runs (two flagged, one not) is tested in test_model_check
@pytest.mark.filterwarnings("ignore::ndt_xr.errors.ModelMisfitWarning")
def test_bootstrap_interval_of_a_run_depends_on_that_run_only(noisy_three):
    """The bootstrap noise is seeded from each run's own first profile: the interval of a
    run is the same analysed alone, among others in another order, or lazily in chunks
    (regression: one generator for the whole batch tied a run's interval to its position
    and to the other runs)."""
    ds = noisy_three
    whole = ndt_xr.analyze(ds, method="qh", details=True)
    alone = ndt_xr.analyze(ds.isel(run=[1]), method="qh", details=True)
    shuffled = ndt_xr.analyze(ds.isel(run=[2, 0, 1]), method="qh", details=True)
    lazy = ds.chunk({"run": 1}).ndt.analyze(method="qh", details=True)
    assert lazy["c_ci_low"].chunks is not None  # still lazy: the bootstrap is per block
    lazy = lazy.compute()
    for name in BOOT_VARS:
        ref = whole[name]
        np.testing.assert_allclose(alone[name].values, ref.sel(run=["b"]).values, rtol=1e-12)
        np.testing.assert_allclose(shuffled[name].sel(run=ref["run"]).values, ref.values,
                                   rtol=1e-12)
        np.testing.assert_allclose(lazy[name].values, ref.values, rtol=1e-12)
    # the interval is bias-corrected and centred on the reported (corrected) c
    centre = whole["c_paper"] - whole["c_bias_estimate"]
    np.testing.assert_allclose(whole["c"].values, centre.values)
    assert np.all((whole["c_ci_low"] < whole["c"]) & (whole["c"] < whole["c_ci_high"]))


def test_cli_default_interval_is_the_bootstrap(tmp_path, noisy_three):
    """`ndt-xr analyze --method qh --json` carries the bootstrap interval and says so;
    `--qh-bootstrap 0` gives the jackknife.  With no option the fit is the simulation's."""
    import json

    from _cli_runner import CliRunner

    from ndt_xr_cli.main import app

    path = tmp_path / "runs.nc"
    ndt_xr.save_profiles(noisy_three, path)
    docs = {}
    for extra in ([], ["--qh-bootstrap", "0"]):
        res = CliRunner().invoke(app, ["analyze", str(path), "--json", "--details",
                                       "--method", "qh", *extra])
        assert res.exit_code == 0, res.output
        docs[bool(extra)] = json.loads(res.stdout)
    assert "bootstrap" in docs[False]["analysis"]["interval"]
    assert "jackknife" in docs[True]["analysis"]["interval"]
    for run in docs[False]["runs"]:
        assert np.isfinite(run["c_bias_estimate"]) and run["c_ci_low"] < run["c_ci_high"]
    assert "c_bias_estimate" not in docs[True]["runs"][0]
    plain = CliRunner().invoke(app, ["analyze", str(path), "--json"])
    assert plain.exit_code == 0, plain.output
    assert json.loads(plain.stdout)["analysis"]["method"] == "simulation"
