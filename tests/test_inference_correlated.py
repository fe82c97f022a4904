"""The simulation fit's interval under an error correlated along r (baseline wander).

A smooth error on every profile (a Gaussian bump 0.03 mm high, 3–8 mm wide, up or down at
random, new on every profile) also sits on the first profile, from which every prediction
starts.  The interval's first-profile term takes that error to be like the later
profiles' (their whole residual profiles, in the smooth-mode basis): it covered the truth
in 45–87 % of such runs (100 per cell, three vibrations, σ = 0.01 and 0.03 mm) when the
term assumed white noise of the residual variance, and in 93–96 % since
(docs/inference.md, the model-check study).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ndt_xr
from ndt_xr.analysis.simulation_interval import cosine_modes, profile_covariance
from ndt_xr.data.schema import canonical

C_TRUE = 0.068


def _wander(truth, runs: int, sigma: float, seed: int):
    """``runs`` copies of ``truth`` with baseline wander and white noise ``sigma`` [mm]."""
    rng = np.random.default_rng(seed)
    h = np.repeat(truth["h"].values, runs, axis=0)
    r = truth["r"].values
    width = rng.uniform(3.0, 8.0, h.shape[:2])
    centre = rng.uniform(0.0, r[-1], h.shape[:2])
    sign = rng.choice([-1.0, 1.0], h.shape[:2])
    h = h + sign[..., None] * 0.03 * np.exp(
        -0.5 * ((r - centre[..., None]) / (width[..., None] / 2)) ** 2)
    h = h + rng.normal(0.0, sigma, h.shape)
    ds = truth.isel(run=np.zeros(runs, dtype=int)).assign_coords(run=np.arange(runs))
    ds["h"] = (("run", "time", "r"), h, dict(truth["h"].attrs))
    return canonical(ds[["h", "amplitude", "frequency", "mu", "r0", "h0"]])


@pytest.fixture(scope="module")
def slow_truth():
    # the slow vibration of the study (v_vib = 10 mm/s), where the white-noise term
    # covered least (45 %)
    like = ndt_xr.paper_pile(mu=0.45, amplitude=0.01, frequency=160.0, dr=0.5, t_end=5.0,
                             dt_out=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.RegimeWarning)  # Γ = 1.03, as in the study
        return ndt_xr.simulate(like, C_TRUE)


def test_the_default_interval_covers_under_baseline_wander(slow_truth):
    ds = _wander(slow_truth, 40, 0.01, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)  # the model check flags them
        out = ndt_xr.analyze(ds)
    inside = (out["c_ci_low"] <= C_TRUE) & (C_TRUE <= out["c_ci_high"])
    # 40 of 40 measured (17 of 40 with the white-noise term): at least 34 of 40 (85 %)
    assert int(inside.sum()) >= 34, out[["c", "c_ci_low", "c_ci_high"]]
    # and the interval is not made wide where it need not be: its half width stays within
    # 3× the runs' own scatter of c (measured 2.0×)
    half = float(np.median(out["c_ci_high"] - out["c"]))
    assert half < 3 * 1.96 * float(out["c"].std())


def _basis(n_r: int = 41, modes: int = 3):
    r = np.linspace(0.0, 40.0, n_r)
    return cosine_modes(r, 40.0, modes)


@settings(max_examples=25, deadline=None)
@given(sigma=st.floats(0.001, 1.0), seed=st.integers(0, 2**31 - 1))
def test_profile_covariance_of_white_noise_is_sigma_squared(sigma, seed):
    """White residuals of variance σ² give Σ_a ≈ σ²·I in an orthonormal mode basis."""
    basis = _basis()
    rng = np.random.default_rng(seed)
    res = rng.normal(0.0, sigma, (1, 2001, basis.shape[1]))
    res[..., ~basis.any(axis=0)] = 0.0
    mask = np.ones(res.shape, dtype=bool)
    got = profile_covariance(res, mask, basis, np.ones(1))[0]
    # 2000 profiles: the sampling error of each entry is ~σ²·√(2/2000) ≈ 0.03σ²
    np.testing.assert_allclose(got, sigma**2 * np.eye(3), atol=0.15 * sigma**2)


@settings(max_examples=25, deadline=None)
@given(amplitude=st.floats(-1.0, 1.0), missing=st.floats(0.0, 0.5),
       seed=st.integers(0, 2**31 - 1))
def test_profile_covariance_sees_a_pattern_shared_by_the_profiles(amplitude, missing, seed):
    """The same smooth error on every profile (a mode times a) counts at its full size,
    also with samples missing (their projection rescaled), and the first profile (the
    initial condition, residual zero) does not dilute it."""
    basis = _basis()
    rng = np.random.default_rng(seed)
    res = np.broadcast_to(amplitude * basis[1], (1, 50, basis.shape[1])).copy()
    res[:, 0] = 0.0
    mask = rng.random(res.shape) >= missing
    mask[:, :, 0] = True  # at least one sample seen per profile
    res[~mask] = 0.0
    got = profile_covariance(res, mask, basis, np.ones(1))[0]
    assert got[1, 1] == pytest.approx(amplitude**2, rel=0.6 if missing else 1e-12, abs=1e-15)
    if not missing:
        np.testing.assert_allclose(got[[0, 2]], 0.0, atol=1e-12 * max(amplitude**2, 1e-300))
