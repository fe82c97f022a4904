"""The model check: runs the NDT model does not describe are flagged, white noise is not;
the small default output of ``analyze`` and its ``details`` option; the CLI's warning line.

Each failure class of the study (``benchmarks/model_check.py``) on one small run: a
smooth per-profile bump, a 5 % height-gain error, a growing pile (frames reversed) and
pure noise on a flat bed.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

import ndt_xr
from ndt_xr.analysis import model_check as mc
from ndt_xr.analysis.fit import DETAILS
from ndt_xr.data.schema import canonical
from ndt_xr_cli.main import app

C_TRUE = 0.068


@pytest.fixture(scope="module")
def truth():
    like = ndt_xr.paper_pile(mu=0.45, amplitude=0.04, frequency=200.0, dr=0.5, t_end=2.0,
                             dt_out=0.05)
    return ndt_xr.simulate(like, C_TRUE)


def _run(truth, kind: str, sigma: float = 0.01, seed: int = 0):
    """One run of the given kind plus white noise ``sigma`` [mm] (canonical dataset)."""
    rng = np.random.default_rng(seed)
    h = np.array(truth["h"].values)
    r = truth["r"].values
    if kind == "bump":  # a smooth error 3-8 mm wide, 0.03 mm high, new on every profile
        for j in range(h.shape[1]):
            width, centre = rng.uniform(3.0, 8.0), rng.uniform(0.0, r[-1])
            h[0, j] += 0.03 * np.exp(-0.5 * ((r - centre) / (width / 2)) ** 2)
    elif kind == "gain":
        h = 1.05 * h
    elif kind == "growing":
        h = h[:, ::-1]
    elif kind == "flat":
        h = np.full_like(h, float(np.ravel(truth["h0"].values)[0]))
    ds = truth.copy()
    ds["h"] = truth["h"].copy(data=h + rng.normal(0.0, sigma, h.shape))
    return canonical(ds)


def _check(ds):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)
        c_qh = ndt_xr.fit_c(ds)["c"]
    return mc.model_check(ds, c_qh)


@pytest.mark.parametrize("seed", [1, 2])
def test_white_noise_is_not_flagged(truth, seed):
    out = _check(_run(truth, "white", sigma=0.03, seed=seed))
    assert not bool(out["model_misfit"][0])
    # the residuals are the noise: about σ, uncorrelated, σ read off the data
    assert abs(float(out["fit_chi"][0]) - 1.0) < 0.1
    assert abs(float(out["fit_rho_r"][0])) < 0.05 and abs(float(out["fit_rho_t"][0])) < 0.05
    assert float(out["fit_sigma"][0]) == pytest.approx(0.03, rel=0.1)
    # the check's own one-solve fit recovers c
    assert float(out["c_check"][0]) == pytest.approx(C_TRUE, rel=0.02)


def test_noise_free_run_is_not_flagged(truth):
    out = _check(canonical(truth))
    assert not bool(out["model_misfit"][0])


@pytest.mark.parametrize("kind", ["bump", "gain", "growing", "flat"])
def test_each_failure_class_is_flagged(truth, kind):
    out = _check(_run(truth, kind))
    assert bool(out["model_misfit"][0]), {k: float(out[k][0]) for k in mc.STATS}


def test_bump_is_seen_as_correlation_along_r(truth):
    out = _check(_run(truth, "bump"))
    assert float(out["fit_rho_r"][0]) > 0.2  # white noise: ~0 (test above)


def test_gain_sensitivity_matches_a_refit(truth):
    """d ln c / d ln(scale) predicts the c of the 5 % gain-error run to first order."""
    white = _check(_run(truth, "white", sigma=0.0))
    gain = _check(_run(truth, "gain", sigma=0.0))
    slope = float(white["c_gain_sensitivity"][0])
    assert slope < -0.5  # a taller pile relaxes faster: the fit lowers c
    predicted = float(white["c_check"][0]) * (1.0 + 0.05 * slope)
    assert float(gain["c_check"][0]) == pytest.approx(predicted, rel=0.02)


def _default(ds):
    """The default analysis (the simulation fit, its model check from the same fit)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)
        return ndt_xr.analyze(ds, details=True)


@pytest.mark.parametrize("kind", ["bump", "gain", "growing", "flat"])
def test_default_analysis_flags_each_failure_class(truth, kind):
    """Regression: the default analysis checked its runs by a second, separate fit that
    started from the simulation fit's c; where that fit had failed (pure noise on a flat
    bed: no relaxation to fit) the run was left unchecked and not flagged.  The check
    now reads the simulation fit's own residuals, and a failed fit flags the run."""
    out = _default(_run(truth, kind))
    assert bool(out["model_misfit"][0]), {k: float(out[k][0]) for k in mc.STATS}


@pytest.mark.parametrize("kind", ["white", "bump"])
def test_default_analysis_diagnostics_match_the_separate_check(truth, kind):
    """The simulation fit's residuals give the diagnostics the check's own fit gives
    (the two fits differ by the solver's error only)."""
    ds = _run(truth, kind, sigma=0.03 if kind == "white" else 0.01)
    out = _default(ds)
    alone = mc.model_check(ds, out["c"])
    for name in ("fit_sigma", "fit_chi", "fit_rel_stderr", "fit_signal", "c_check"):
        assert float(out[name][0]) == pytest.approx(float(alone[name][0]), rel=1e-3), name
    for name in ("fit_rho_r", "fit_rho_t"):
        assert float(out[name][0]) == pytest.approx(float(alone[name][0]), abs=1e-3), name
    assert bool(out["model_misfit"][0]) == bool(alone["model_misfit"][0]) == (kind == "bump")


def test_default_gain_sensitivity_matches_a_refit(truth):
    """The default analysis's d ln c / d ln(scale) (a linearised refit from one companion
    solve) predicts the c it reports for the 5 % gain-error run to first order."""
    white = _default(_run(truth, "white", sigma=0.0))
    gain = _default(_run(truth, "gain", sigma=0.0))
    slope = float(white["c_gain_sensitivity"][0])
    assert slope < -0.5
    predicted = float(white["c"][0]) * (1.0 + 0.05 * slope)
    assert float(gain["c"][0]) == pytest.approx(predicted, rel=0.02)
    # and the check's own forward difference (a separate pair of fits) agrees
    alone = _check(_run(truth, "white", sigma=0.0))
    assert slope == pytest.approx(float(alone["c_gain_sensitivity"][0]), rel=0.05)


def test_qh_gain_sensitivity_is_that_of_the_qh_fit(truth):
    """Regression: with the bootstrap, the q/h gain sensitivity divided the paper q/h c of
    the scaled heights by the bias-corrected c of the data, so it carried the bias
    correction over 1 % (+31 instead of about −4 on slow noisy runs).  It is the q/h
    fit's own response to a scale, with or without the bootstrap."""
    ds = _run(truth, "white", sigma=0.03, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)
        boot = ndt_xr.analyze(ds, method="qh", qh_bootstrap=4, details=True)
        lean = ndt_xr.analyze(ds, method="qh", qh_bootstrap=0)
    assert float(boot["c"][0]) != float(boot["c_paper"][0])  # the bootstrap moved c
    np.testing.assert_allclose(boot["c_gain_sensitivity"], lean["c_gain_sensitivity"],
                               rtol=1e-9)
    assert -6.0 < float(lean["c_gain_sensitivity"][0]) < -1.0  # −d ln φ / d ln S


def test_noise_level_per_run_whatever_the_batch():
    """σ̂ of a run is the same alone or in a block with complete, gappy and other-r0
    runs, and reads a white noise's σ off a smooth pile."""
    rng = np.random.default_rng(7)
    r = np.linspace(0.0, 40.0, 81)
    t = np.arange(30)
    pile = np.maximum(0.0, 9.0 - 0.4 * r)[None, :] * np.exp(-0.01 * t)[:, None]
    h = pile[None] + rng.normal(0.0, [[[0.01]], [[0.03]], [[0.02]], [[0.05]]], (4, 30, 81))
    h[2, rng.random((30, 81)) < 0.1] = np.nan  # 10 % missing
    h[3, 1:, :] = np.nan  # too few differences: NaN
    r0 = np.array([40.0, 40.0, 40.0, 30.0])
    got = mc.noise_level(h, r, r0)
    alone = [mc.noise_level(h[i:i + 1], r, r0[i])[0] for i in range(4)]
    np.testing.assert_array_equal(got, alone)
    np.testing.assert_allclose(got[:3], [0.01, 0.03, 0.02], rtol=0.1)
    assert np.isnan(got[3])


def test_gain_sensitivity_with_free_mu_is_the_scaling_symmetry(truth):
    """With μ free, h → λh, μ → λμ, c → λc leaves the NDT model invariant (the slopes
    and μ scale alike, v = (c·v_vib/μ²)·S/(1 − (S/μ)²) is unchanged): so a gain error
    moves the fitted c by exactly its own size, d ln c / d ln(scale) = 1."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)
        out = ndt_xr.analyze(_run(truth, "white", sigma=0.01), free_mu=True)
    assert float(out["c_gain_sensitivity"][0]) == pytest.approx(1.0, rel=0.05)


def test_flags_from_diagnostics():
    chi = np.array([1.0, 1.5, 1.0, 1.0, 1.0, np.nan])
    rho = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    rel = np.array([1e-3, 1e-3, 1e-3, 2.0, 1e-3, 1e-3])
    signal = np.array([50.0, 50.0, 50.0, 50.0, 1.0, 50.0])
    got = mc.flags(chi, rho, np.zeros(6), rel, signal, np.full(6, 10_000), np.full(6, 0.07))
    np.testing.assert_array_equal(got, [False, True, True, True, True, False])  # NaN: unchecked
    failed = mc.flags(np.ones(1), np.zeros(1), np.zeros(1), np.full(1, 1e-3), np.full(1, 50.0),
                      np.full(1, 10_000), np.full(1, np.nan))  # the check's fit failed
    assert failed[0]
    # a short run needs a stronger correlation: 5 standard errors of a lag-1 correlation
    few = mc.flags(np.ones(2), np.array([0.08, 0.2]), np.zeros(2), np.full(2, 1e-3),
                   np.full(2, 50.0), np.full(2, 1_000), np.full(2, 0.07))
    np.testing.assert_array_equal(few, [False, True])


def test_analyze_warns_and_flags(truth):
    bad = _run(truth, "growing")
    with pytest.warns(ndt_xr.ModelMisfitWarning, match="does not describe"):
        res = ndt_xr.analyze(bad, qh_bootstrap=0)
    assert bool(res["model_misfit"][0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ndt_xr.ModelMisfitWarning)
        good = ndt_xr.analyze(_run(truth, "white"), qh_bootstrap=0)
    assert not bool(good["model_misfit"][0])


def _about_c(res, dim):
    return sorted(k for k, v in res.data_vars.items() if v.dims == dim
                  and (k in ("c", "model_misfit") or k.startswith(("c_", "overall_c"))))


def test_default_output_is_small_and_details_bring_the_rest(truth):
    ds = _run(truth, "white")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)
        slim = ndt_xr.analyze(ds, method="qh", qh_bootstrap=4)
        full = ndt_xr.analyze(ds, method="qh", qh_bootstrap=4, details=True)
        default = ndt_xr.analyze(ds)  # the simulation fit
    per_run = _about_c(slim, ("run",))
    assert per_run == ["c", "c_ci_high", "c_ci_low", "c_gain_sensitivity",
                       "c_stderr_robust", "model_misfit"]
    assert len(_about_c(slim, ("condition",))) <= 8
    assert slim["c"].attrs["method"] == "qh" and "interval" in slim["c"].attrs
    assert _about_c(default, ("run",)) == per_run  # the same small output by default
    assert len(_about_c(default, ("condition",))) <= 8
    assert default["c"].attrs["method"] == "simulation" and not set(DETAILS) & set(default)
    assert not set(DETAILS) & set(slim.variables)
    # the option brings the rest back, the shared variables unchanged
    for name in ("c_stderr", "c_bias_estimate", "c_ci_low_jackknife", "fit_chi", "c_sem",
                 "c_pooled", "sum_wvg"):
        assert name in full, name
    for name in slim.data_vars:
        np.testing.assert_array_equal(slim[name].values, full[name].values)


def test_cli_warning_line_and_details(truth, tmp_path):
    runner = CliRunner()
    path = tmp_path / "growing.nc"
    ndt_xr.save_profiles(_run(truth, "growing")[["h", "amplitude", "frequency", "mu",
                                                 "r0", "h0"]], path)
    res = runner.invoke(app, ["analyze", str(path), "--qh-bootstrap", "0", "--json"])
    assert res.exit_code == 0, res.output
    lines = [x for x in res.stderr.splitlines() if x.startswith("warning: ")]
    assert sum("NDT model does not describe" in x for x in lines) == 1
    assert '"model_misfit": true' in res.stdout and '"fit_chi"' not in res.stdout
    res = runner.invoke(app, ["analyze", str(path), "--qh-bootstrap", "0", "--json",
                              "--details"])
    assert res.exit_code == 0, res.output
    assert '"fit_chi"' in res.stdout and '"c_stderr"' in res.stdout
    table = runner.invoke(app, ["analyze", str(path), "--qh-bootstrap", "0"])
    assert "model check: 1 of 1 runs not described" in table.stdout
    doc = json.loads(res.stdout)
    assert doc["overall"]["n_misfit"] == 1 and doc["conditions"][0]["n_misfit"] == 1
