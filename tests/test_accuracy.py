"""The accuracy knob keeps its promise: the reported error estimate bounds the true error.

Scenes are those of the work–precision study (benchmarks/work_precision.py): the canonical
scene (maximum slope 0.9μ) and the steep ones (0.99μ, 1.2μ).  The true error is the maximum
|Δh| over output times after t = 0 and output radii against a converged solution.
"""

from __future__ import annotations

import contextlib
import functools

import numpy as np
import pytest

import ndt_xr
from ndt_xr.physics.pde import TOLERANCE_LADDER

MU = 0.45
C = 0.068
SCENES = (0.9, 0.99, 1.2)  # initial maximum slope / μ


@functools.cache
def _scene(ratio: float, t_end: float = 5.0):
    steep = pytest.warns(ndt_xr.RegimeWarning, match="initial slope") if ratio >= 1 \
        else contextlib.nullcontext()  # a scene past mu says so
    with steep:
        return ndt_xr.paper_pile(max_slope=ratio * MU, t_end=t_end, dt_out=min(0.1, t_end))


@functools.cache
def _converged(ratio: float, t_end: float = 5.0):
    return ndt_xr.simulate(_scene(ratio, t_end), C, resolution=0.025, rtol=1e-9, atol=1e-11)


def _error(sim, ref) -> float:
    return float(np.nanmax(np.abs(sim["h"].values[:, 1:] - ref["h"].values[:, 1:])))


@pytest.mark.parametrize("ratio", SCENES)
@pytest.mark.parametrize("accuracy", ["fast", "default"])
def test_estimate_bounds_error_compiled(ratio, accuracy):
    sim = ndt_xr.simulate(_scene(ratio), C, accuracy=accuracy, error_estimate=True)
    est = sim.attrs["simulation_error_estimate_mm"]
    err = _error(sim, _converged(ratio))
    assert err <= est
    assert est <= 5 * err  # and it is not uselessly loose
    assert float(sim["error_estimate"].max()) == est
    assert sim["error_estimate"].attrs["units"] == "mm"


@pytest.mark.parametrize("ratio", SCENES)
@pytest.mark.parametrize("method", ["bdf", "radau"])
def test_estimate_bounds_error_scipy(ratio, method):
    sim = ndt_xr.simulate(_scene(ratio), C, accuracy="fast", method=method, error_estimate=True)
    assert _error(sim, _converged(ratio)) <= sim.attrs["simulation_error_estimate_mm"]


def test_estimate_bounds_error_paper_scheme():
    like = _scene(0.9, 0.2)
    sim = ndt_xr.simulate(like, C, method="euler", error_estimate=True)
    assert _error(sim, _converged(0.9, 0.2)) <= sim.attrs["simulation_error_estimate_mm"]


@pytest.mark.parametrize("ratio", SCENES)
@pytest.mark.parametrize("tolerance", [1e-2, 1e-3, 2e-4])
def test_tolerance_is_met(ratio, tolerance):
    sim = ndt_xr.simulate(_scene(ratio), C, tolerance=tolerance)
    assert sim.attrs["simulation_error_estimate_mm"] <= tolerance
    assert sim.attrs["simulation_tolerance_mm"] == tolerance
    assert _error(sim, _converged(ratio)) <= tolerance


def test_tolerance_picks_the_cheapest_rung():
    loose = ndt_xr.simulate(_scene(0.9), C, tolerance=1e-2)
    tight = ndt_xr.simulate(_scene(0.9), C, tolerance=2e-4)
    assert loose.attrs["simulation_resolution_mm"] == TOLERANCE_LADDER[0].resolution
    assert tight.attrs["simulation_resolution_mm"] < loose.attrs["simulation_resolution_mm"]


def test_unreachable_tolerance_is_a_clear_error():
    like = ndt_xr.paper_pile(t_end=0.2)
    with pytest.raises(ndt_xr.ParameterError, match="loosen the tolerance"):
        ndt_xr.simulate(like, C, tolerance=1e-12)


def test_default_preset_meets_the_foundation_target():
    """The default is within 2e-4 mm on the canonical scene (issue 2)."""
    sim = ndt_xr.simulate(_scene(0.9), C)
    assert _error(sim, _converged(0.9)) < 2e-4


def test_estimate_bounds_error_on_a_vanishing_layer():
    """A pile thinning to nothing (h0 = 0): the front converges at ~first order only, and the
    estimate switches to its larger safety factor to stay a bound."""
    r = np.linspace(0.0, 40.0, 81)
    t = np.linspace(0.0, 1.0, 11)
    h = np.full((1, t.size, r.size), np.nan)
    h[0, 0] = np.clip(3.0 * (1 - (r / 20.0) ** 2), 0.0, None)
    like = ndt_xr.make_profiles(h, r, t, amplitude=0.04, frequency=200.0, mu=MU, h0=0.0,
                                r0=40.0)
    # reference error (vs dr = 0.03125 mm): 3.5e-5 mm, covered by the margin below
    ref = ndt_xr.simulate(like, C, resolution=0.0625, rtol=1e-8, atol=1e-10)
    for accuracy in ("fast", "default"):
        sim = ndt_xr.simulate(like, C, accuracy=accuracy, error_estimate=True)
        assert _error(sim, ref) + 1e-4 <= sim.attrs["simulation_error_estimate_mm"]
        assert "4 x" in sim.attrs["simulation_error_estimate"]


def _corners():
    """The 64 corners of the batch's parameter box (issue 13)."""
    import itertools

    box = ((0.40, 0.50), (0.5, 0.9), (0.5, 1.5), (0.02, 0.06), (100.0, 300.0), (0.04, 0.10))
    mu, ms, h0, a, f, c = np.array(list(itertools.product(*box))).T
    return ndt_xr.paper_pile(max_slope=ms * mu, mu=mu, h0=h0, amplitude=a, frequency=f), c


# the box of issue 13 reaches Γ < 1 and Γ > 10 at its corners: the numerics are under test
@pytest.mark.filterwarnings("ignore::ndt_xr.errors.RegimeWarning")
def test_default_preset_meets_2e4_on_every_corner_of_the_parameter_box():
    """μ 0.40–0.50, max slope 0.5–0.9μ, h0 0.5–1.5 mm, A 0.02–0.06 mm, f 100–300 Hz,
    c 0.04–0.10: the default is within 2e-4 mm of a converged solution at every corner
    (measured worst 1.3e-4 mm with the Rodas3 kernel at rtol 5e-5, the error relative to the
    relief; 8.1e-5 mm at rtol 2e-5 relative to h; 9.3e-5 mm with the former second-order
    integrator at rtol 1e-5).  The reference (dr 0.05 mm, rtol 1e-9) is itself within
    ~5e-6 mm."""
    like, c = _corners()
    sim = ndt_xr.simulate(like, c)
    ref = ndt_xr.simulate(like, c, resolution=0.05, rtol=1e-9, atol=1e-11)
    d = np.abs(sim["h"].values[:, 1:] - ref["h"].values[:, 1:])
    per_run = np.nanmax(d.reshape(d.shape[0], -1), axis=1)
    assert per_run.max() < 2e-4, like.isel(run=int(per_run.argmax()))
