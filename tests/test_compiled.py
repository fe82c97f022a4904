"""The compiled kernel (method="compiled", the default) against the NumPy/SciPy paths."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from _rosenbrock_oracle import solve_rosenbrock
from test_solver import canonical_problem

import ndt_xr
from ndt_xr.errors import SolverError
from ndt_xr.physics import kernel
from ndt_xr.physics.discretisation import _Discretisation
from ndt_xr.physics.law import constants
from ndt_xr.physics.solver import Problem, solve


def _kernel_rhs_and_jacobian(problem: Problem, h: np.ndarray):
    """The kernel's f and tridiagonal J for run 0, at unit modulation."""
    n = h.shape[1]
    dr = float(problem.grid.dr[0, 0])
    rf, inv_vol = np.empty(n), np.empty(n)
    kernel._geometry(n, dr, rf, inv_vol)
    law = kernel.LAW_CODES[problem.law]
    mu, s_jam = float(problem.mu[0]), float(np.broadcast_to(problem.s_jam, (1,))[0])
    s_star, phi_star, dphi_star, phi_jam = constants(mu, problem.delta, law, s_jam)
    par = np.array([mu, s_star, phi_star, dphi_star, s_jam, phi_jam])
    k = float(problem.mobility[0])
    y = np.ascontiguousarray(h[0])
    f, p, dp = np.empty(n), np.empty(n), np.empty(n)
    edge = kernel._rhs(y, float(problem.h_edge[0]), 1.0 / dr, rf, inv_vol, par, law, f, p, dp)
    lower, diag, upper = np.empty(n), np.empty(n), np.empty(n)
    a_edge, steep = kernel._jacobian_from(y, float(problem.h_edge[0]), 1.0 / dr, rf, inv_vol,
                                          par[1], p, dp, lower, diag, upper)
    return k * f, k * edge, k * lower, k * diag, k * upper, k * a_edge, steep


@pytest.mark.parametrize("law", ["ndt", "linear", "ndt-jam"])
@pytest.mark.parametrize("max_slope", [0.3, 0.9 * 0.45, 1.2 * 0.45])
@pytest.mark.parametrize("delta", [0.01, 0.0])
def test_kernel_discretisation_equals_the_numpy_one(law, max_slope, delta):
    """Same f, same Jacobian (itself checked against finite differences in test_solver)."""
    if delta == 0.0 and max_slope > 0.45:
        pytest.skip("the bare law is singular beyond mu")
    problem, h = canonical_problem(24, max_slope=max_slope)
    problem = Problem(problem.grid, problem.mobility, problem.mu, problem.h_edge, law=law,
                      s_jam=0.05, delta=delta)
    h = h + 0.01 * np.random.default_rng(5).standard_normal(h.shape)
    disc = _Discretisation(problem)
    f_np, e_np = disc.rhs(h, 1.0)
    lo_np, d_np, up_np, a_np = disc.jacobian(h, 1.0)
    f, e, lo, d, up, a, steep = _kernel_rhs_and_jacobian(problem, h)
    np.testing.assert_allclose(f, f_np[0], rtol=1e-12, atol=1e-12 * np.abs(f_np).max())
    np.testing.assert_allclose(e, e_np[0], rtol=1e-12)
    np.testing.assert_allclose(d, d_np[0], rtol=1e-12, atol=1e-12 * np.abs(d_np).max())
    np.testing.assert_allclose(lo[:-1], lo_np[0, :-1], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(up[:-1], up_np[0, :-1], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(a, a_np[0], rtol=1e-12)
    assert steep == bool(disc.regularised(h)[0])


@pytest.mark.parametrize("other", ["bdf", "radau"])
def test_compiled_agrees_with_the_scipy_paths_at_the_default_preset(other):
    """The default preset against SciPy's BDF/Radau run tight (rtol 1e-7) on the same grid:
    the default's time error on this scene (measured 7.5e-5 mm at rtol 5e-5, the error
    controlled relative to the relief) is within 1.2e-4 mm; with the grid's error it stays
    within 2e-4 mm of converged solutions (test_accuracy.py)."""
    like = ndt_xr.paper_pile(t_end=2.0, dt_out=0.25)
    a = ndt_xr.simulate(like, 0.068)
    b = ndt_xr.simulate(like, 0.068, method=other, rtol=1e-7, atol=1e-9)
    assert a.attrs["simulation_method"] == "compiled"
    # both solve the same semi-discrete system, the SciPy path far tighter
    assert float(abs(a.h - b.h).max()) < 1.2e-4
    np.testing.assert_allclose(a.outflow_volume, b.outflow_volume, rtol=2e-3, atol=1e-3)


@pytest.mark.parametrize("rtol, bound", [(3e-4, 2e-3), (1e-5, 1e-4)])
def test_compiled_equals_the_numpy_rosenbrock_oracle_at_the_presets(rtol, bound):
    """An independent integrator of the same system (the Rosenbrock (2,3) pair in NumPy:
    shared steps, LAPACK, landing on outputs) agrees within the tolerances' reach."""
    problem, h = canonical_problem(80)
    t_out = np.linspace(0.0, 2.0, 9)
    a = solve(problem, h, t_out, method="compiled", rtol=rtol, atol=rtol * 1e-2)
    b = solve_rosenbrock(problem, h, t_out, rtol=rtol, atol=rtol * 1e-2)
    assert np.abs(a.h - b.h).max() < bound
    np.testing.assert_allclose(a.outflow, b.outflow, rtol=2e-3, atol=1e-3)


def test_compiled_tight_equals_numpy_tight():
    problem, h = canonical_problem(80)
    t_out = np.linspace(0.0, 2.0, 5)
    a = solve(problem, h, t_out, method="compiled", rtol=1e-9, atol=1e-11)
    b = solve_rosenbrock(problem, h, t_out, rtol=1e-9, atol=1e-11)
    assert np.abs(a.h - b.h).max() < 1e-7


def test_batch_runs_have_their_own_steps_and_equal_single_runs():
    """Each run of a batch has its own step control: a stiff neighbour changes nothing."""
    problem, h = canonical_problem(40, n_run=3)
    k = problem.mobility * np.array([0.1, 1.0, 10.0])
    batch_problem = Problem(problem.grid, k, problem.mu, problem.h_edge)
    t_out = np.linspace(0.0, 1.0, 6)
    batch = solve(batch_problem, h, t_out, rtol=1e-6, atol=1e-8)
    steps = batch.stats["steps_per_run"]
    assert steps[0] < steps[2]  # the slow run needs fewer steps than the fast one
    for i in range(3):
        single = Problem(type(problem.grid)(problem.grid.r0[i:i + 1], 40), k[i:i + 1],
                         problem.mu[i:i + 1], problem.h_edge[i:i + 1])
        one = solve(single, h[i:i + 1], t_out, rtol=1e-6, atol=1e-8)
        np.testing.assert_array_equal(batch.h[i], one.h[0])
        assert one.stats["steps"] == steps[i]


def test_regularised_time_matches_the_numpy_path():
    problem, h = canonical_problem(80, max_slope=1.2 * 0.45)
    t_out = np.linspace(0.0, 0.5, 6)
    a = solve(problem, h, t_out, rtol=1e-5, atol=1e-7)
    b = solve_rosenbrock(problem, h, t_out, rtol=1e-5, atol=1e-7)
    assert a.regularised_time[0] > 0
    # both count whole steps that start on the regularised branch
    assert 0.5 < a.regularised_time[0] / b.regularised_time[0] < 2.0
    calm = solve(*canonical_problem(80, max_slope=0.5 * 0.45), t_out, rtol=1e-5, atol=1e-7)
    assert calm.regularised_time[0] == 0.0


def test_modulation_is_sampled_and_matches_the_callable_path():
    def g(t):
        return 1.0 + 0.5 * np.sin(2 * np.pi * t / 0.4)

    # the kernel samples g (8192 intervals); SciPy's Radau calls it
    problem, h = canonical_problem(80)
    problem = dataclasses.replace(problem, modulation=g)
    t_out = np.linspace(0.0, 1.0, 11)
    tight = solve(problem, h, t_out, method="radau", rtol=1e-10, atol=1e-12)
    a = solve(problem, h, t_out, rtol=1e-5, atol=1e-7)
    assert np.abs(a.h - tight.h).max() < 1e-4  # measured 3.3e-5 mm
    # converged, the sampled and the called modulation agree (measured 7e-8 mm)
    a_tight = solve(problem, h, t_out, rtol=1e-10, atol=1e-12)
    assert np.abs(a_tight.h - tight.h).max() < 1e-6
    sim = ndt_xr.simulate(ndt_xr.paper_pile(t_end=1.0, dt_out=0.1), 0.068, modulation=g)
    assert sim.attrs["simulation_modulated"] == 1
    total = sim.volume + sim.outflow_volume
    np.testing.assert_allclose(total, total.isel(time=0).broadcast_like(total), rtol=1e-12)


@pytest.mark.parametrize("bad", [-1.0, np.nan])
def test_bad_modulation_is_refused_by_name(bad):
    like = ndt_xr.paper_pile(t_end=0.2)
    with pytest.raises(SolverError, match="modulation"):
        ndt_xr.simulate(like, 0.068, modulation=lambda t: np.where(t > 0.1, bad, 1.0))


def test_step_limit_is_a_solver_error():
    problem, h = canonical_problem(40)
    with pytest.raises(SolverError, match="more than 3 steps"):
        solve(problem, h, np.linspace(0.0, 1.0, 3), rtol=1e-6, atol=1e-8, max_steps=3)


def test_progress_reports_completion():
    seen = []
    ndt_xr.simulate(ndt_xr.paper_pile(t_end=0.2), 0.068, progress=seen.append)
    assert seen[-1] == 1.0


def test_one_compiled_signature():
    """Every call casts to the same dtypes: one signature, compiled (or loaded) once."""
    ndt_xr.simulate(ndt_xr.paper_pile(t_end=0.2), 0.068)
    ndt_xr.simulate(ndt_xr.cone(0.3, t_end=0.2), np.array([0.05]), law="ndt-jam", s_jam=0.1)
    ndt_xr.simulate(ndt_xr.paper_pile(t_end=0.2), 0.068, modulation=lambda t: 1 + 0 * t)
    assert len(kernel.integrate_batch.signatures) == 1
