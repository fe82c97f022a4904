"""The simulator at the extremes of its parameters: each test asserts physics, not survival.

The numbers quoted in docs/accuracy.md (regularisation effect, front speed, long-time
steps) are the ones asserted here.
"""

from __future__ import annotations

import numpy as np
import pytest

import ndt_xr
from ndt_xr.physics import law as ndt_law

MU = 0.45
C = 0.068


def _max_slope(sim) -> np.ndarray:
    """Maximum |∂h/∂r| on the output grid per output time (run 0)."""
    h = sim["h"].isel(run=0).values
    r = sim["r"].values
    return np.nanmax(np.abs(np.diff(h, axis=1)) / np.diff(r), axis=1)


def _balance(sim) -> float:
    v0 = sim["volume"].isel(time=0)
    return float(np.max(np.abs(((sim["volume"] + sim["outflow_volume"] - v0) / v0).values)))


def _profiles(h_init: np.ndarray, r: np.ndarray, t: np.ndarray, **params):
    h = np.full((1, t.size, r.size), np.nan)
    h[0, 0] = h_init
    kw = dict(amplitude=0.04, frequency=200.0, mu=MU, h0=float(h_init[-1]), r0=float(r[-1]))
    kw.update(params)
    return ndt_xr.make_profiles(h, r, t, **kw)


# --------------------------------------------------------------------------- steep slopes

#: Measured effect of halving δ (0.01 → 0.005), max |Δh| over all times and radii, mm
#: (docs/accuracy.md).  Cone at 1.2μ: 0.028 mm (0.13 % of its 21.6 mm relief);
#: paper pile at μ: 8e-6 mm.
REGULARISATION_EFFECT_MM = {"cone 1.2 mu": 0.05, "pile at mu": 1e-4}

STEEP = {
    "cone 1.2 mu": lambda: ndt_xr.cone(1.2 * MU),
    "pile at mu": lambda: ndt_xr.paper_pile(max_slope=MU),
}


@pytest.mark.parametrize("name", list(STEEP))
def test_steep_initial_slopes_relax_physically(name):
    with pytest.warns(ndt_xr.RegimeWarning, match="initial slope"):
        like = STEEP[name]()
    sim = ndt_xr.simulate(like, C)
    h = sim["h"].values
    assert np.all(np.isfinite(h))
    assert float(np.min(h)) >= 0.0
    assert _balance(sim) <= 1e-8
    slopes = _max_slope(sim)
    assert slopes[0] >= 0.99 * MU
    # the steepest slope only decreases, and drops below μ at once
    assert np.all(np.diff(slopes) <= 1e-9)
    assert slopes[1] < MU
    # the regularised branch was active, and only briefly
    reg = float(sim["regularised_time"].isel(run=0))
    assert 0.0 < reg < 0.1
    # halving δ changes the profile by less than the documented amount
    half = ndt_xr.simulate(like, C, delta=ndt_law.DEFAULT_DELTA / 2)
    change = float(np.nanmax(np.abs(half["h"].values - h)))
    assert change < REGULARISATION_EFFECT_MM[name]
    assert half.attrs["simulation_regularisation_delta"] == ndt_law.DEFAULT_DELTA / 2


def test_regularisation_effect_shrinks_with_delta():
    with pytest.warns(ndt_xr.RegimeWarning, match="initial slope"):
        like = ndt_xr.cone(1.2 * MU)
    runs = [ndt_xr.simulate(like, C, delta=d)["h"].values for d in (0.01, 0.005, 0.0025)]
    first = np.nanmax(np.abs(runs[1] - runs[0]))
    second = np.nanmax(np.abs(runs[2] - runs[1]))
    assert second < 0.5 * first  # converges as δ → 0 (measured ratio ≈ 0.32)


# ----------------------------------------------------------------- thin layers and fronts

def test_pile_thinning_to_nothing_has_a_finite_speed_front():
    r = np.linspace(0.0, 40.0, 81)
    t = np.linspace(0.0, 3.0, 31)
    radius, height = 20.0, 3.0
    like = _profiles(np.clip(height * (1 - (r / radius) ** 2), 0.0, None), r, t, h0=0.0)
    for law_name in ("ndt", "linear"):
        sim = ndt_xr.simulate(like, C, law=law_name)
        h = sim["h"].isel(run=0).values
        assert np.all(np.isfinite(h))
        assert float(h.min()) >= 0.0  # no negative heights
        # no oscillations: the monotone profile stays monotone
        assert np.all(np.diff(h, axis=1) <= 1e-9)
        front = np.array([r[np.flatnonzero(row > 1e-6)[-1]] for row in h])
        assert np.all(np.diff(front) >= 0)  # the front only advances ...
        assert front[-1] < 35.0  # ... and stays far from the edge: finite speed
        # its speed is bounded by the transport speed K·φ(S) of the initial steepest slope
        k = ndt_law.mobility(C, 0.04 * 2 * np.pi * 200.0, MU)
        v_max = float(k * ndt_law.phi(2 * height / radius, MU))
        dt = np.diff(t)
        assert np.all(np.diff(front) <= v_max * dt + 2 * (r[1] - r[0]))
        assert _balance(sim) <= 1e-8


@pytest.mark.parametrize("h0", [1e-3, 1e-6, 0.0])
def test_vanishing_outflow_layer(h0):
    sim = ndt_xr.simulate(ndt_xr.paper_pile(h0=h0, height=10.0), C)
    h = sim["h"].isel(run=0).values
    assert np.all(np.isfinite(h))
    assert float(h.min()) >= 0.0
    assert np.all(np.diff(h, axis=1) <= 1e-9)  # monotone in r at all times
    np.testing.assert_allclose(h[:, -1], h0)  # the edge holds h0
    assert _balance(sim) <= 1e-8
    assert np.all(np.diff(h[:, 0]) < 0)  # the centre keeps going down


# ------------------------------------------------------------------ fine grids, long times

def test_very_fine_grid():
    like = ndt_xr.paper_pile(t_end=2.0)
    fine = ndt_xr.simulate(like, C, resolution=0.02)
    assert fine.attrs["simulation_nodes"] == 2001
    assert fine.attrs["simulation_steps"] < 1000  # implicit steps do not follow dr²
    ref = ndt_xr.simulate(like, C, accuracy="reference")
    assert float(np.nanmax(np.abs(fine["h"].values - ref["h"].values))) < 2e-4
    assert _balance(fine) <= 1e-8


def test_long_relaxation_to_flat_state():
    like = ndt_xr.paper_pile()
    t = np.concatenate([[0.0], np.logspace(-2, 4, 61)])
    long = _profiles(like["h"].isel(run=0, time=0).values, like["r"].values, t, h0=1.0)
    sim = ndt_xr.simulate(long, C)
    np.testing.assert_allclose(sim["h"].isel(run=0, time=-1).values, 1.0, atol=1e-9)
    assert sim.attrs["simulation_steps"] < 1000  # cost stays reasonable over 1e4 s
    # steps grow by orders of magnitude as the pile flattens
    assert sim.attrs["simulation_max_step_s"] > 100.0
    assert sim.attrs["simulation_min_step_s"] < 1e-2  # (measured 1.4e-3 s)
    assert _balance(sim) <= 1e-8
    relief = np.nanmax(sim["h"].isel(run=0).values, axis=1) - 1.0
    # the relief decays monotonically, to within atol once it has decayed to that level: the
    # local error is controlled relative to the relief (atol + rtol·max|h − h0|), so steps of
    # hours on a flat layer wobble by far less than atol (measured 1.3e-8 mm against 5e-7 mm;
    # with the error relative to h, 4.5e-7 mm against atol 2e-7 mm at the former preset)
    preset = ndt_xr.ACCURACY_PRESETS["default"]
    assert np.all(np.diff(relief) <= preset.atol)


# ------------------------------------------------------------------------------- scaling

@pytest.mark.parametrize("v_vib", [1e-3, 1e-1, 10.0, 1e4])
@pytest.mark.parametrize("c", [1e-4, 1.0])
# the equation's scaling holds far outside the regime the law was validated in; the
# RegimeWarnings those runs issue are tested in test_trust.py
@pytest.mark.filterwarnings("ignore::ndt_xr.RegimeWarning")
def test_time_scales_as_one_over_c_vvib(v_vib, c):
    """Same profile at fixed t·c·v_vib, from 1e-3 to 1e4 mm/s and c from 1e-4 to 1."""
    frequency = 200.0
    base_v = 0.04 * 2 * np.pi * frequency
    base = ndt_xr.paper_pile(t_end=2.0, dt_out=0.25)
    ref = ndt_xr.simulate(base, C)
    scale = (C * base_v) / (c * v_vib)  # time stretch
    t = base["time"].values * scale
    like = _profiles(base["h"].isel(run=0, time=0).values, base["r"].values, t,
                     amplitude=v_vib / (2 * np.pi * frequency), frequency=frequency, h0=1.0)
    sim = ndt_xr.simulate(like, c)
    diff = np.nanmax(np.abs(sim["h"].values - ref["h"].values))
    assert diff < 1e-6
    np.testing.assert_allclose(sim["outflow_volume"].values, ref["outflow_volume"].values,
                               rtol=1e-6, atol=1e-6)


def test_validated_range_warnings():
    assert ndt_xr.validated_range_warnings(ndt_xr.paper_pile()) == []
    slow = ndt_xr.paper_pile(amplitude=1e-3, frequency=200.0)  # 1.3 mm/s, Γ = 0.16
    messages = ndt_xr.validated_range_warnings(slow)
    assert len(messages) == 2
    assert "v_vib" in messages[0] and "10-200 mm/s" in messages[0]
    assert "Gamma" in messages[1]
    fast = ndt_xr.paper_pile(amplitude=0.2, frequency=100.0)  # 126 mm/s, Γ = 8.0: inside
    assert ndt_xr.validated_range_warnings(fast) == []


# ------------------------------------------------------------------------ bad parameters

def test_negative_c():
    with pytest.raises(ndt_xr.ParameterError, match=r"c = -0\.1"):
        ndt_xr.simulate(ndt_xr.paper_pile(), -0.1)


@pytest.mark.parametrize("mu", [0.0, -0.45])
def test_non_positive_mu(mu):
    r = np.linspace(0.0, 40.0, 81)
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ndt_xr.ProfileSchemaError, match="mu"):
        ndt_xr.simulate(_profiles(1.0 + 0.1 * (40.0 - r), r, t, mu=mu), C)


def test_negative_h0():
    r = np.linspace(0.0, 40.0, 81)
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ndt_xr.ProfileSchemaError, match="h0"):
        ndt_xr.simulate(_profiles(1.0 + 0.1 * (40.0 - r), r, t, h0=-1.0), C)


def test_h0_above_the_pile():
    r = np.linspace(0.0, 40.0, 81)
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ndt_xr.ParameterError, match="h0 = 20 mm lies above the initial pile"):
        ndt_xr.simulate(_profiles(1.0 + 0.1 * (40.0 - r), r, t, h0=20.0), C)


def test_nan_initial_heights():
    like = ndt_xr.paper_pile()
    h = like["h"].values.copy()
    h[0, 0, 10] = np.nan
    like["h"] = (like["h"].dims, h, like["h"].attrs)
    with pytest.raises(ndt_xr.ParameterError, match="initial_from"):
        ndt_xr.simulate(like, C)


def test_bad_tolerance():
    with pytest.raises(ndt_xr.ParameterError, match="tolerance"):
        ndt_xr.simulate(ndt_xr.paper_pile(), C, tolerance=-1.0)
