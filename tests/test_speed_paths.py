"""The fast paths of issue 13 give the numbers of the paths they replace.

The PCHIP transfer's shape, the NumPy regime and disk-radius shortcuts against the
xarray arithmetic of :mod:`ndt_xr.data.schema` (on canonical and non-canonical units).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ndt_xr
from ndt_xr.data.schema import disk_radius, peak_acceleration, vibration_velocity
from ndt_xr.physics import preflight, regime
from ndt_xr.physics.nodes import pchip


@pytest.mark.parametrize("y, xi, want", [
    ([0.0, 2.0], [0.0, 0.5, 1.0], [0.0, 1.0, 2.0]),  # two points: the straight line
    ([1.0, 1.0, 1.0], [0.25, 1.5], [1.0, 1.0]),  # constant data stay constant
    ([0.0, 1.0, 0.0], [1.0], [1.0]),  # an extremum is kept (zero derivative there)
    ([0.0, 1.0, 2.0], [-0.1, 2.1], [np.nan, np.nan]),  # no extrapolation
])
def test_pchip_table(y, xi, want):
    x = np.arange(len(y), dtype=float)
    np.testing.assert_allclose(pchip(x, np.array(y), np.array(xi)), want, rtol=0, atol=1e-15)


def test_pchip_keeps_monotone_data_monotone():
    x = np.array([0.0, 0.1, 0.5, 3.0, 3.2, 10.0])
    y = np.array([5.0, 4.9, 4.0, 4.0, 1.0, 0.0])
    out = pchip(x, y, np.linspace(0.0, 10.0, 2001))
    assert np.all(np.diff(out) <= 1e-15)


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 12), st.integers(0, 2**32 - 1), st.booleans())
def test_pchip_is_scipys_interpolant(n, seed, extrapolate):
    """The package's PCHIP gives SciPy's PchipInterpolator's values: uneven samples,
    flat stretches, sign changes, a batch of rows, points outside the samples."""
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.uniform(0.05, 2.0, n))
    y = rng.normal(0.0, 1.0, (3, n))
    y[1] = np.round(y[1])  # repeated values: zero secants
    y[2] = np.sort(y[2])[::-1]  # monotone
    xi = np.concatenate([rng.uniform(x[0] - 1.0, x[-1] + 1.0, 50), x])
    want = PchipInterpolator(x, y, axis=-1, extrapolate=extrapolate)(xi)
    got = pchip(x, y, xi, extrapolate=extrapolate)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def _scenes():
    base = ndt_xr.paper_pile(amplitude=[0.001, 0.04, 0.2, 2.0], frequency=[50, 200, 300, 120],
                             t_end=0.2)
    in_cm = base.assign(amplitude=(base.amplitude / 10).assign_attrs(units="cm"))
    in_khz = base.assign(frequency=(base.frequency / 1000).assign_attrs(units="kHz"))
    table = base[["amplitude", "frequency"]]
    return [base, in_cm, in_khz, table, ndt_xr.paper_pile(t_end=0.2)]


@pytest.mark.parametrize("k", range(5))
def test_regime_messages_fast_path_equals_the_xarray_path(k):
    """The NumPy shortcut (A in mm, f in Hz) gives the values and messages of schema's."""
    ds = _scenes()[k]
    v, g = vibration_velocity(ds).values, peak_acceleration(ds).values
    fast = regime._v_gamma_in_mm_hz(ds)
    if fast is not None:
        np.testing.assert_array_equal(fast[0], v)
        np.testing.assert_array_equal(fast[1], g)
    assert regime.regime_messages(ds) == regime.regime_messages_for(v, g, ds["run"].values)
    assert (fast is None) == (k in (1, 2))  # other units take the xarray path


@pytest.mark.parametrize("units, factor", [("mm", 1.0), ("cm", 0.1), ("m", 1e-3)])
@pytest.mark.parametrize("with_r0", [True, False])
def test_largest_disk_radius_equals_disk_radius(units, factor, with_r0):
    ds = ndt_xr.paper_pile(h0=[0.5, 1.0], t_end=0.2)
    if with_r0:
        ds = ds.assign(r0=("run", [30.0 * factor, 40.0 * factor], {"units": units}))
    else:
        ds = ds.drop_vars("r0").assign_coords(r=(ds.r * factor).assign_attrs(units=units))
    want = float(np.nanmax(disk_radius(ds).values))
    assert preflight._largest_disk_radius(ds) == pytest.approx(want, rel=1e-15)


def test_simulate_warns_as_before_outside_the_regime():
    like = ndt_xr.paper_pile(amplitude=0.004, frequency=50, t_end=0.2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ndt_xr.simulate(like, 0.068)
    messages = [str(w.message) for w in caught if issubclass(w.category, ndt_xr.RegimeWarning)]
    assert messages == regime.regime_messages_for(vibration_velocity(like).values,
                                                  peak_acceleration(like).values, [0])
    assert len(messages) == 2 and all(w.filename == __file__ for w in caught)


def test_to_nodes_of_one_run_equals_the_grouped_path():
    """The single-run shortcut of to_nodes gives the numbers of the grouped path."""
    from ndt_xr.physics.nodes import node_count, to_nodes
    from ndt_xr.physics.pde import _scene
    from ndt_xr.physics.solver import Grid

    like = ndt_xr.paper_pile(h0=[0.5, 1.0, 1.5], dr=0.7, t_end=0.2)  # radii not on the nodes
    sc = _scene(like, 0.068, 0.0, "ndt", 0.01)
    grid = Grid(r0=sc.r0, n=node_count(sc.r_out, sc.r0, 0.25))
    both = to_nodes(sc.h_first, sc.r_out, grid.nodes, sc.inside)
    for i in range(3):
        one = to_nodes(sc.h_first[i:i + 1], sc.r_out, grid.nodes[i:i + 1], sc.inside[i:i + 1])
        np.testing.assert_array_equal(one, both[i:i + 1])
