"""Every caller of the NDT law computes the law of ndt_xr.physics.law (issue 21).

The law is written once, as scalar numba functions; the simulator kernel, the NumPy
discretisation (explicit and SciPy methods), the free-μ fit and the crater estimate must
all give its numbers.  Each is compared at 1,000 random points, with and without the
regularisation δ and for the three laws, against :func:`ndt_xr.physics.law.phi` and
``phi_prime``, which are themselves checked against the paper's formula written out here.
"""

from __future__ import annotations

import subprocess
import sys
from fractions import Fraction

import astropy.units as u
import numpy as np
import pytest

import ndt_xr
from ndt_xr.analysis.freemu import _lm_kernel
from ndt_xr.physics import kernel, law
from ndt_xr.physics.discretisation import _Discretisation
from ndt_xr.physics.solver import Grid, Problem

N = 1000
LAWS = ["ndt", "linear", "ndt-jam"]
DELTAS = [0.01, 0.05, 0.0]


def _points(seed: int, mu_lo=0.3, mu_hi=0.6, reach=1.3):
    rng = np.random.default_rng(seed)
    mu = rng.uniform(mu_lo, mu_hi, N)
    return rng.uniform(-reach, reach, N) * mu, mu, rng.uniform(0.0, 0.5, N) * mu


def _paper(s, mu, delta, name, s_jam):
    """Eq. 4 of Tsuji et al. (2018) and its tangent continuation, written out directly."""
    x = np.abs(s)
    if name == "linear":
        return s, np.ones_like(s)
    bare = lambda y: y / (1.0 - (y / mu) ** 2)  # noqa: E731
    bare_d = lambda y: (1.0 + (y / mu) ** 2) / (1.0 - (y / mu) ** 2) ** 2  # noqa: E731
    if delta > 0:
        star = (1.0 - delta) * mu
        val = np.where(x > star, bare(star) + bare_d(star) * (x - star), bare(x))
        der = np.where(x > star, bare_d(star), bare_d(x))
    else:
        with np.errstate(divide="ignore"):
            val = np.where(x < mu, bare(x), np.inf)
            der = np.where(x < mu, bare_d(x), np.inf)
    if name == "ndt-jam":
        val = np.where(x > s_jam, np.maximum(val - bare(s_jam), 0.0), 0.0)
        der = np.where(x > s_jam, der, 0.0)
    return np.copysign(val, s), der


@pytest.mark.parametrize("name", LAWS)
@pytest.mark.parametrize("delta", DELTAS)
def test_the_law_is_the_papers(name, delta):
    s, mu, s_jam = _points(1)
    want_phi, want_der = _paper(s, mu, delta, name, s_jam)
    np.testing.assert_allclose(law.phi(s, mu, delta, name, s_jam), want_phi, rtol=1e-12)
    np.testing.assert_allclose(law.phi_prime(s, mu, delta, name, s_jam), want_der, rtol=1e-12)
    k = law.mobility(0.068, 50.0, mu)
    np.testing.assert_allclose(law.velocity(s, 0.068, 50.0, mu, delta, name, s_jam),
                               k * want_phi, rtol=1e-12)


def test_the_scalar_law_and_the_array_law_agree():
    s, mu, s_jam = _points(2)
    for name, code in law.LAW_CODES.items():
        for delta in DELTAS:
            pairs = np.array([law.phi_scalar(a, m, delta, code, j)
                              for a, m, j in zip(s, mu, s_jam, strict=True)])
            np.testing.assert_array_equal(pairs[:, 0], law.phi(s, mu, delta, name, s_jam))
            np.testing.assert_array_equal(pairs[:, 1], law.phi_prime(s, mu, delta, name, s_jam))


def test_the_law_keeps_full_precision_next_to_its_singularity():
    """φ and φ′ to a few ulps of exact rational arithmetic, up to S = μ(1 − 1e-9).

    The bare law diverges at |S| = μ, and a naive ``1 − (S/μ)²`` loses digits to the
    rounding of ``(S/μ)²`` there (relative error 6e-9 at μ(1 − 1e-8) with the former
    formula); the kernel meets such slopes with δ ≤ 1e-8 or at the continuation's knot.
    """
    rng = np.random.default_rng(11)
    mu = rng.uniform(0.3, 0.7, 200)
    x = np.concatenate([mu[:100] * (1.0 - 10.0 ** rng.uniform(-9, -1, 100)),
                        mu[100:] * 10.0 ** rng.uniform(-9, 0, 100), [0.0]])
    mu = np.append(mu, 0.45)
    got_phi, got_der = law.phi(x, mu, 0.0), law.phi_prime(x, mu, 0.0)
    for xi, mi, p, d in zip(x, mu, got_phi, got_der, strict=True):
        xe, me = Fraction(float(xi)), Fraction(float(mi))
        q = me * me / (me * me - xe * xe)
        want_p, want_d = xe * q, q * q * (1 + xe * xe / (me * me))
        assert abs(Fraction(float(d)) / want_d - 1) < 4e-15
        if xi > 0:
            assert abs(Fraction(float(p)) / want_p - 1) < 4e-15
        else:
            assert p == 0.0 and d == 1.0


def test_the_mu_derivative_is_that_of_the_law():
    s, mu, _ = _points(3, reach=0.95)
    eps = 1e-7 * mu
    numeric = (law.phi(s, mu + eps, 0.0) - law.phi(s, mu - eps, 0.0)) / (2 * eps)
    np.testing.assert_allclose(law.phi_dmu(s, mu), numeric, rtol=1e-5, atol=1e-9)


def _kernel_phi(s, mu, delta, name, s_jam, dr=0.1):
    """φ and φ′ as the kernel's right-hand side evaluates them on faces of slopes ``s``."""
    full = np.concatenate([[0.0], np.cumsum(s * dr)])
    y, h_edge = np.ascontiguousarray(full[:-1]), float(full[-1])
    n = y.size
    rf, inv_vol = np.empty(n), np.empty(n)
    kernel._geometry(n, dr, rf, inv_vol)
    code = law.LAW_CODES[name]
    par = np.array([mu, 0.0, 0.0, 0.0, s_jam, 0.0])
    par[1], par[2], par[3], par[5] = law.constants(mu, delta, code, s_jam)
    f, p, dp = np.empty(n), np.empty(n), np.empty(n)
    kernel._rhs(y, h_edge, 1.0 / dr, rf, inv_vol, par, code, f, p, dp)
    return (full[1:] - full[:-1]) * (1.0 / dr), p, dp  # the kernel's own face slopes


@pytest.mark.parametrize("name", LAWS)
@pytest.mark.parametrize("delta", DELTAS)
def test_the_kernel_evaluates_the_law(name, delta):
    rng = np.random.default_rng(4)
    for mu, s_jam in zip(rng.uniform(0.3, 0.6, 10), rng.uniform(0.0, 0.25, 10), strict=True):
        # the bare law (δ = 0) is refused beyond μ before and after the kernel runs
        # (law.check_below_mu): there the kernel is only asked below μ
        reach = 1.3 if delta > 0 else 0.999
        s = rng.uniform(-reach, reach, N // 10) * mu
        slopes, p, dp = _kernel_phi(s, mu, delta, name, s_jam)
        # the same scalar law, compiled into the kernel and into the ufuncs: equal to
        # round-off (LLVM may order a multiply-add of the continuation differently in the
        # two compilations; seen: 1 ulp at 10 % of the points beyond mu, in a fresh cache)
        np.testing.assert_allclose(p, law.phi(slopes, mu, delta, name, s_jam),
                                   rtol=4 * np.finfo(float).eps, atol=0)
        np.testing.assert_allclose(dp, law.phi_prime(slopes, mu, delta, name, s_jam),
                                   rtol=4 * np.finfo(float).eps, atol=0)


@pytest.mark.parametrize("name", LAWS)
@pytest.mark.parametrize("delta", DELTAS)
def test_the_numpy_discretisation_evaluates_the_law(name, delta):
    rng = np.random.default_rng(5)
    mu = rng.uniform(0.3, 0.6, 10)
    s_jam = rng.uniform(0.0, 0.25, 10)
    slopes = rng.uniform(-1.3, 1.3, (10, N // 10)) * mu[:, None]
    dr = 0.1
    full = 1.0 + np.concatenate([np.zeros((10, 1)), np.cumsum(slopes * dr, axis=1)], axis=1)
    grid = Grid(np.full(10, dr * (N // 10)), N // 10)
    k = law.mobility(0.068, 50.0, mu)
    problem = Problem(grid, k, mu, full[:, -1], delta=delta, law=name, s_jam=s_jam)
    disc = _Discretisation(problem)
    flux, slope, hf = disc.face_flux(full[:, :-1], 1.0)
    want = disc.rf * hf * k[:, None] * law.phi(slope, mu[:, None], delta, name,
                                                 s_jam[:, None])
    np.testing.assert_array_equal(flux, want)
    np.testing.assert_allclose(slope, slopes, rtol=1e-9, atol=1e-12)


def test_the_free_mu_fit_fits_the_law():
    """Velocities made with the law give back its c and μ (no other law could)."""
    rng = np.random.default_rng(6)
    mu, c, vv = 0.47, 0.068, 50.27
    s = rng.uniform(0.01, 0.9, N) * mu
    v = law.velocity(s, c, vv, mu, delta=0.0)
    c_fit, mu_fit, _ = _lm_kernel(v[None], s[None], np.ones((1, N)), np.array([vv]),
                                  np.array([0.05]), np.array([0.45]))
    assert abs(c_fit[0] - c) < 1e-9 * c
    assert abs(mu_fit[0] - mu) < 1e-9 * mu


def test_the_crater_estimate_uses_the_law():
    rng = np.random.default_rng(7)
    for _ in range(N):
        mu = float(rng.uniform(0.5, 0.9))
        slope = float(rng.uniform(0.01, 0.99) * mu)
        r = ndt_xr.erased_crater(4 * u.m, slope=slope, mu=mu, warn=False)
        name = "linear" if r.model == "linear" else "ndt"
        d = (law.mobility(r.c, r.v_seis.to_value(u.m / u.s), mu)
             * law.phi(slope, mu, delta=0.0, law=name) * r.t_seis.to_value(u.s))
        assert r.erased_crater_diameter.to_value(u.m) == pytest.approx(float(d), rel=1e-12)
        bare = law.phi(slope, mu, delta=0.0)
        assert r.correction == pytest.approx(float(bare) / slope - 1.0, rel=1e-12, abs=1e-15)


_THREADS = """
import threading, numpy as np
from ndt_xr.physics import law
gate = threading.Barrier(8)
def first_call():
    gate.wait()
    law.phi(np.full(10, 0.1), 0.45), law.phi_prime(np.full(10, 0.1), 0.45)
threads = [threading.Thread(target=first_call) for _ in range(8)]
for t in threads: t.start()
for t in threads: t.join()
"""


@pytest.mark.parametrize("attempt", range(3))
def test_first_calls_from_many_threads_warn_nothing(attempt):
    """dask's threads may make the first call of the law's ufuncs at once (regression: numba
    warned "Compilation requested for previously compiled argument types", an error under
    ``-W error``)."""
    out = subprocess.run([sys.executable, "-W", "error", "-c", _THREADS], capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0 and "Warning" not in out.stderr, out.stderr[-2000:]
