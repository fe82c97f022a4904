"""Regression tests of issue 9 ("trustworthy numbers"): each defect found, table-driven.

Every test here failed before its fix: unit conversion in ``open_campaign``, the bare
law beyond μ, ``simulate(delta=0)``, the regime warnings and the refusals of invalid
values (API and, where the CLI exposes them, ``typer.testing.CliRunner``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import warnings
from pathlib import Path

import astropy.units as u
import numpy as np
import pytest
import xarray as xr
from _cli_runner import CliRunner

import ndt_xr
from ndt_xr.errors import ParameterError, ProfileSchemaError, RegimeWarning, SolverError
from ndt_xr.physics import law, limits, pde, regime
from ndt_xr_cli.main import app

runner = CliRunner()
EXPORT = Path(__file__).resolve().parents[1] / "datasets" / "example_export"
MU = 0.45
PROFILE_VARS = ["h", "amplitude", "frequency", "mu", "material", "r0", "h0"]


@pytest.fixture(scope="module")
def measured():
    """A small simulated campaign (3 runs, 9 radii, 6 times) standing in for data."""
    like = ndt_xr.paper_pile(amplitude=[0.04, 0.04, 0.1], frequency=[200.0, 200.0, 100.0],
                             mu=[0.45, 0.45, 0.6], material=["a", "a", "b"],
                             run=["x", "y", "z"], dr=5.0, t_end=0.5, dt_out=0.1)
    sim = ndt_xr.simulate(like, [0.06, 0.07, 0.08], accuracy="fast")
    return sim[PROFILE_VARS].load()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("trust")


def _cli(*args):
    res = runner.invoke(app, [str(a) for a in args])
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    return res, lines


def _assert_cli_refuses(*args, contains: str):
    res, lines = _cli(*args)
    assert res.exit_code == 2, (args, res.output)
    assert len(lines) == 1 and lines[0].startswith("error: "), (args, res.stderr)
    assert contains in lines[0], lines[0]
    assert "Traceback" not in res.output


# ------------------------------------------------------------ 1. units in open_campaign

def _restored(ds: xr.Dataset, units: dict[str, tuple[str, float]], order=("r", "run", "time"),
              per_run_r0: bool = False) -> xr.Dataset:
    """Store ``ds`` (canonical) with each variable in the given unit (name: (unit, factor))."""
    out = ds.copy()
    if per_run_r0:
        out["r0"] = ("run", np.full(ds.sizes["run"], float(ds["r0"])), {"units": "mm"})
    for name, (unit, factor) in units.items():
        var = out[name]
        values = var.values * factor  # value in `unit` = value in mm/s/Hz × factor
        if name in ("r", "time"):
            out = out.assign_coords({name: (name, values, {"units": unit})})
        else:
            out[name] = (var.dims, values, {"units": unit})
    out["h"] = out["h"].transpose(*order)
    return out


UNIT_CASES = {  # the invariance properties draw every combination; these are the issue's
    "r in m, time in ms": {"r": ("m", 1e-3), "time": ("ms", 1e3)},
    "everything": {"r": ("cm", 0.1), "time": ("ms", 1e3), "frequency": ("kHz", 1e-3),
                   "amplitude": ("um", 1e3), "h": ("um", 1e3), "r0": ("m", 1e-3),
                   "h0": ("cm", 0.1)},
}


@pytest.mark.parametrize("case", list(UNIT_CASES))
def test_open_campaign_converts_each_variable_once(measured, folder, case):
    per_run = case == "everything"
    stored = _restored(measured, UNIT_CASES[case], per_run_r0=per_run)
    path = folder / f"units-{case.replace(' ', '_').replace('/', '')}.nc"
    stored.to_netcdf(path, engine="netcdf4")
    for opened in (ndt_xr.open_profiles(path), ndt_xr.open_campaign([path], chunks=1)):
        with opened:
            for name in ("r", "time", "amplitude", "frequency", "h", "r0", "h0"):
                expect = np.broadcast_to(measured[name].values, opened[name].shape)
                np.testing.assert_allclose(opened[name].values, expect, rtol=1e-12,
                                           err_msg=f"{case}: {name}")
                assert opened[name].attrs["units"] == measured[name].attrs["units"]


def test_open_campaign_files_in_different_units(measured, folder):
    a = _restored(measured.isel(run=[0]), {"r": ("m", 1e-3), "time": ("ms", 1e3)})
    b = _restored(measured.isel(run=[1, 2]), {"r": ("cm", 0.1), "time": ("min", 1 / 60)},
                  order=("time", "r", "run"))
    paths = [folder / "mixed-a.nc", folder / "mixed-b.nc"]
    a.to_netcdf(paths[0], engine="netcdf4")
    b.to_netcdf(paths[1], engine="netcdf4")
    with ndt_xr.open_campaign(paths) as ds:
        np.testing.assert_allclose(ds["r"].values, measured["r"].values, rtol=1e-12)
        np.testing.assert_allclose(ds["time"].values, measured["time"].values, rtol=1e-12)
        np.testing.assert_allclose(ds["h"].values, measured["h"].values, rtol=1e-12)


# ------------------------------------------------------------ 2. the bare law beyond mu

@pytest.mark.parametrize("ratio", [1.0, 1.0001, 1.2, 2.0, 10.0])
def test_bare_law_is_infinite_beyond_mu(ratio):
    s = ratio * MU
    assert law.phi(s, MU, delta=0.0) == math.inf
    assert law.phi(-s, MU, delta=0.0) == -math.inf
    assert law.phi_prime(s, MU, delta=0.0) == math.inf
    assert law.phi_prime(-s, MU, delta=0.0) == math.inf
    assert law.phi(s, MU, delta=0.0, law="ndt-jam", s_jam=0.1) == math.inf


def test_bare_law_monotone_and_positive_slope():
    s = np.linspace(0.0, 3 * MU, 2001)
    value = law.phi(s, MU, delta=0.0)
    assert np.all(np.diff(value[np.isfinite(value)]) > 0)
    assert np.all(np.isinf(value[s >= MU])) and np.all(np.isfinite(value[s < MU]))
    assert np.all(law.phi_prime(s, MU, delta=0.0) >= 1.0)
    assert np.isnan(law.phi(np.nan, MU, delta=0.0))
    assert np.isnan(law.phi_prime(np.nan, MU, delta=0.0))
    # the regularised law is untouched: finite and C1 at the joint
    assert np.all(np.isfinite(law.phi(s, MU)))


# ------------------------------------------------------------ 3. simulate with delta = 0

@pytest.mark.parametrize("method", ["compiled", "bdf", "euler"])
def test_delta_zero_refuses_an_initial_slope_beyond_mu(method):
    with pytest.warns(ndt_xr.RegimeWarning, match="initial slope 0.54 is 1.2 mu"):
        like = ndt_xr.cone(1.2 * MU, t_end=0.2, dt_out=0.1, dr=2.0, run=["steep"])
    with pytest.raises(ParameterError) as info:
        ndt_xr.simulate(like, 0.068, delta=0, method=method)
    message = str(info.value)
    for part in ("run steep", "0.54", "mu = 0.45", "r = ", "t = 0 s", "use delta > 0"):
        assert part in message, message
    # the regularised law runs the same scene
    ndt_xr.simulate(like, 0.068, accuracy="fast")


def test_delta_zero_refuses_a_slope_reached_during_the_run(monkeypatch):
    """The solution is checked at every output time (here a solver that steepens it)."""
    real = pde.solve

    def steepening(problem, h, t_out, **kw):
        result = real(problem, h, t_out, **kw)
        bad = result.h.copy()
        bad[0, -1, 3] += 10.0  # a jump far above mu at the last output time
        return dataclasses.replace(result, h=bad)

    monkeypatch.setattr(pde, "solve", steepening)
    like = ndt_xr.paper_pile(t_end=0.2, dt_out=0.1, dr=2.0, run=["p"])
    with pytest.raises(SolverError, match=r"run p: the slope reached .* by t = 0\.2 s.*"
                                          r"use delta > 0"):
        ndt_xr.simulate(like, 0.068, delta=0, accuracy="fast")


def _edge_pile() -> xr.Dataset:
    """A 20 mm plateau ending in a straight drop of slope 0.44 (< mu = 0.45) onto the thin
    outflow layer h0 = 0.02 mm at r0 = 40 mm (a softplus corner, so the solver's nodes
    start below mu too)."""
    r = np.linspace(0.0, 40.0, 81)
    t = np.linspace(0.0, 0.05, 6)
    x, d = 40.0 - r, (20.0 - 0.02) / 0.44  # distance from the edge; length of the drop
    start = np.clip(0.02 + 0.44 * (x - np.log1p(np.exp(x - d))), 0.02, None)
    h = np.full((1, t.size, r.size), np.nan)
    h[0, 0] = start
    return ndt_xr.make_profiles(h, r, t, amplitude=0.1, frequency=100.0, mu=MU, h0=0.02,
                                r0=40.0, run=["edge"])


def _max_slope(sim: xr.Dataset) -> np.ndarray:
    h = sim["h"].values[0]
    return (np.abs(np.diff(h, axis=-1)) / np.diff(sim["r"].values)).max(axis=-1)


def test_delta_zero_refuses_a_slope_reaching_mu_with_the_real_solver():
    """The real solver, no patch: a slope that starts below mu and rises during the run.

    Physics: all the plateau's outflow must leave through the thin layer at r0, so the
    slope of the last cells rises.  With the regularised law (linear beyond 0.99 mu) it
    passes mu: 0.440 -> 0.466 by t = 0.01 s.  The bare law keeps it *below* mu at the
    default tolerance (0.440 -> 0.449 < 0.45, measured): the flux h·v with v ~ 1/(mu - S)
    diverges as S -> mu, so the edge drains before S reaches mu.  (At an interior
    maximum of a slope S = -dh/dr > 0, dS/dt = K h phi'(S) S_rr - K phi(S) (S + h/r) / r
    < 0, so it cannot grow either: a sketch, not a proof, and we found no profile whose
    bare-law solution reaches mu at the default tolerance.)  What does reach mu is the
    integrator stepping past it: at the loosest tolerance allowed (rtol = 0.1)
    Rosenbrock jumps past mu near the edge by the first output (measured |dh/dr| = 0.465
    at r = 38.88 mm), and the guard must name the run, where, when and the fix rather
    than return those numbers.
    """
    like = _edge_pile()
    regularised = _max_slope(ndt_xr.simulate(like, 0.068))
    assert regularised[0] < 0.441 and regularised.max() >= MU, regularised
    bare = _max_slope(ndt_xr.simulate(like, 0.068, delta=0))
    assert bare[0] < 0.441 and 0.447 < bare.max() < MU, bare  # rises, saturates below mu
    with pytest.raises(SolverError) as info:
        ndt_xr.simulate(like, 0.068, delta=0, rtol=0.1)
    message = str(info.value)
    for part in ("run edge: the slope reached |dh/dr| = ", ">= mu = 0.45 during the run",
                 "mm by t = 0.01 s", "use delta > 0"):
        assert part in message, message
    where = float(re.search(r"at r = ([0-9.]+) mm", message).group(1))
    assert 38.0 <= where <= 40.0, message  # where the edge's slope rises


def test_delta_zero_integration_failure_is_explained():
    """BDF fails inside scipy on the singular law: the error says why, never a number."""
    like = ndt_xr.cone(0.95 * MU, t_end=0.2, dt_out=0.1, dr=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # scipy's own, before it fails
        with pytest.raises(SolverError, match="delta > 0"):
            ndt_xr.simulate(like, 0.068, delta=0, method="bdf")


# ------------------------------------------------------------ 4. regime warnings

def _strict():
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.simplefilter("error", RegimeWarning)
    return ctx


@pytest.mark.parametrize("amplitude, frequency, expect", [
    (0.004, 200.0, "no fluidised layer"),     # Gamma = 0.64 (the case)
    (0.012, 200.0, "onset of fluidisation"),  # Gamma = 1.9
    (0.1, 200.0, "outside the paper's validated range 2-10"),  # Gamma = 16
    (0.5, 200.0, "granular-gas"),  # Gamma = 80
])
def test_simulate_and_analyze_warn_outside_the_regime(measured, folder, amplitude, frequency,
                                                      expect):
    like = ndt_xr.paper_pile(amplitude=amplitude, frequency=frequency, t_end=0.2, dt_out=0.1,
                             dr=5.0)
    # every RegimeWarning is recorded (a run may also have v_vib outside 10-200 mm/s);
    # one of them names the regime
    with pytest.warns(RegimeWarning) as record:
        ndt_xr.simulate(like, 0.068, accuracy="fast")
    assert any(re.search(expect, str(w.message)) for w in record), [str(w.message) for w in record]
    assert all(Path(w.filename) == Path(__file__) for w in record)  # points at the caller
    data = measured.assign(amplitude=("run", np.full(3, amplitude), {"units": "mm"}),
                           frequency=("run", np.full(3, frequency), {"units": "Hz"}))
    with pytest.warns(RegimeWarning) as record:
        data.ndt.analyze()
    assert any(re.search(expect, str(w.message)) for w in record), [str(w.message) for w in record]
    assert all(Path(w.filename) == Path(__file__) for w in record)
    if amplitude == 0.004:  # the case, also lazily
        path = folder / f"regime-{amplitude}.nc"
        ndt_xr.save_profiles(data, path, overwrite=True)
        with ndt_xr.open_campaign(path) as lazy, pytest.warns(RegimeWarning) as record:
            ndt_xr.fit_c(lazy)
        assert any(re.search(expect, str(w.message)) for w in record)


def test_no_warning_inside_the_regime(measured):
    ctx = _strict()
    try:
        ndt_xr.simulate(ndt_xr.paper_pile(t_end=0.2, dt_out=0.1, dr=5.0), 0.068,
                        accuracy="fast")
        measured.ndt.analyze()
    finally:
        ctx.__exit__(None, None, None)


def test_regime_messages_as_strings():
    assert regime.regime_messages(ndt_xr.paper_pile()) == []
    slow = ndt_xr.paper_pile(amplitude=0.004, frequency=200.0)
    assert regime.regime_messages(slow) == ndt_xr.validated_range_warnings(slow)
    rows = regime.regime_messages_for([50.0, 5.0e4], [6.0, 6400.0], ["3", "4"], prefix="row")
    assert len(rows) == 2 and rows[0].startswith("row 4: v_vib") and "granular-gas" in rows[1]
    assert regime.regime_messages_for([np.nan], [np.nan]) == []


# ------------------------------------------------------------ 5. refusals (API)

def _negative(ds):
    return ds.assign(h=ds["h"] * -1.0)


def _huge(ds):
    return ds.assign(h=ds["h"] * 1e300)


@pytest.mark.parametrize("change, match", [(_negative, "h: has negative heights"),
                                           (_huge, r"h: has heights above 1e\+12 mm")])
def test_bad_heights_refused(measured, folder, change, match):
    bad = change(measured)
    with pytest.raises(ProfileSchemaError, match=match):
        ndt_xr.validate(bad)
    with pytest.raises(ProfileSchemaError, match=match):
        bad.ndt.analyze()
    path = folder / f"bad-{change.__name__}.nc"
    bad.to_netcdf(path, engine="netcdf4")
    with pytest.raises(ProfileSchemaError, match=match):
        ndt_xr.open_profiles(path)
    with ndt_xr.open_campaign(path, chunks=1) as lazy, pytest.raises(ProfileSchemaError,
                                                                     match=match):
        lazy.ndt.analyze()["c"].compute()  # checked chunk by chunk as it is read
    _assert_cli_refuses("analyze", path, contains=match.replace("\\", ""))


def test_noise_around_the_plate_passes_but_an_offset_does_not(measured):
    peak = float(measured["h"].max())  # ~11 mm
    ndt_xr.validate(measured.assign(h=measured["h"].where(measured["h"] > 2.0, -0.5)))
    ndt_xr.validate(measured.assign(h=measured["h"] * 0.0))  # a bare plate is a valid run
    with pytest.raises(ProfileSchemaError, match="negative heights"):
        ndt_xr.validate(measured.assign(h=measured["h"] - 0.2 * peak))


def test_heights_in_other_units_are_checked_in_mm(measured):
    stored = _restored(measured, {"h": ("um", 1e3)})  # 11 mm = 11000 um: fine
    ndt_xr.validate(stored)
    stored["h"] = stored["h"] * 1e9  # 1.1e13 um = 1.1e10 mm: still below 1e12 mm
    ndt_xr.validate(stored)


@pytest.mark.parametrize("dt", [-1.0, 0.0, "-20 ms", math.nan, math.inf])
def test_import_refuses_a_step_that_is_not_positive(dt):
    with pytest.raises(ParameterError, match=r"dt = .*must be positive and finite"):
        ndt_xr.import_profiles(EXPORT / "run_a", dt=dt)


def test_import_cli_refuses_negative_dt(tmp_path):
    out = tmp_path / "x.nc"
    _assert_cli_refuses("import", EXPORT / "run_a", "--dt", "-1s", "--out", out,
                        contains="--dt: '-1s' must be positive")
    assert not out.exists()


@pytest.mark.parametrize("options, match", [
    ({"atol": 1e3}, r"atol = 1000 mm is too loose .* 0 < atol <= 0\.111 mm"),
    ({"atol": math.inf}, "atol = inf mm is too loose"),
    ({"atol": math.nan}, "atol = nan mm"),
    ({"rtol": 1.0}, r"rtol = 1 is too loose .* 0 < rtol <= 0\.1"),
    ({"rtol": math.inf}, "rtol = inf"),
    ({"rtol": -1e-3}, "rtol = -0.001"),
])
def test_simulate_refuses_tolerances_that_let_heights_go_negative(options, match):
    with pytest.raises(ParameterError, match=match):
        ndt_xr.simulate(ndt_xr.paper_pile(t_end=0.5), 0.068, **options)


def test_loosest_allowed_tolerances_keep_heights_positive():
    like = ndt_xr.paper_pile(t_end=0.5)
    sim = ndt_xr.simulate(like, 0.068, rtol=limits.RTOL_MAX, atol=0.1)
    assert float(sim["h"].min()) >= 0.0


@pytest.mark.parametrize("s_jam", [-1.0, math.nan, 0.45, 5.0])
def test_fit_refuses_bad_jamming_slopes(measured, s_jam):
    with pytest.raises(ParameterError, match=r"s_jam = .*0 <= s_jam < mu"):
        ndt_xr.fit_c(measured, s_jam=s_jam)
    with pytest.raises(ParameterError, match="s_jam"):
        measured.ndt.analyze(s_jam=s_jam)


@pytest.mark.parametrize("value", ["-1", "nan", "5"])
def test_analyze_cli_refuses_bad_jamming_slopes(measured, folder, value):
    path = folder / "good.nc"
    if not path.exists():
        ndt_xr.save_profiles(measured, path)
    _assert_cli_refuses("analyze", path, "--s-jam", value, contains="--s-jam")


@pytest.mark.parametrize("chunks", [0, -3, {"run": 0}])
def test_open_refuses_empty_chunks(measured, folder, chunks):
    path = folder / "chunks.nc"
    if not path.exists():
        ndt_xr.save_profiles(measured, path)
    with pytest.raises(ParameterError, match=r"chunks = .*at least 1 run per chunk"):
        ndt_xr.open_profiles(path, chunks=chunks)
    with pytest.raises(ParameterError, match=r"chunks = .*at least 1 run per chunk"):
        ndt_xr.open_campaign(path, chunks=chunks)
    if chunks == 0:
        _assert_cli_refuses("analyze", path, "--chunks", "0", contains="--chunks: 0")


@pytest.mark.parametrize("build, match", [
    (lambda: ndt_xr.paper_pile(dr=100.0), r"dr = 100 mm leaves 0\.4 radius intervals"),
    (lambda: ndt_xr.cone(0.3, dr=6.0), r"give dr <= r0/8 = 5 mm"),
    (lambda: ndt_xr.paper_pile(t_end=1.0, dt_out=10.0), "dt_out = 10 s is longer than t_end"),
    (lambda: ndt_xr.paper_pile(t_end=math.inf), "t_end = inf s"),
    (lambda: ndt_xr.simulate_campaign({"amplitude": [0.04], "frequency": [200.0],
                                       "mu": [0.45], "dr": [1000.0]}), "dr = 1000 mm"),
])
def test_scenes_refuse_grids_that_cannot_show_the_pile(build, match):
    with pytest.raises(ParameterError, match=match):
        build()


def test_simulate_cli_refuses_coarse_grids(tmp_path):
    out = tmp_path / "s.nc"
    _assert_cli_refuses("simulate", "--dr", "100mm", "--out", out, contains="--dr 100 mm")
    _assert_cli_refuses("simulate", "--t-end", "1s", "--dt-out", "10s", "--out", out,
                        contains="--dt-out 10s")
    assert not out.exists()


@pytest.mark.parametrize("body", ["itokawa", "moon", "ryugu"])
def test_negative_distance_refused_on_every_body(body):
    with pytest.raises(ParameterError, match="distance"):
        ndt_xr.erased_crater(4 * u.m, body=body, distance=-5 * u.m)


def test_crater_cli_refuses_negative_distance_on_itokawa():
    _assert_cli_refuses("crater", "--impactor", "4m", "--distance", "-5m", contains="distance")


def _with_empty_run(measured):
    h = measured["h"].values.copy()
    h[1] = np.nan
    return measured.assign(h=(measured["h"].dims, h, measured["h"].attrs))


@pytest.mark.parametrize("opener", ["open_campaign", "open_profiles"])
def test_lazy_all_nan_run_raises_naming_it(measured, folder, opener):
    path = folder / "allnan.nc"
    if not path.exists():
        _with_empty_run(measured).to_netcdf(path, engine="netcdf4")
    ds = getattr(ndt_xr, opener)(path, chunks=1)
    with ds:
        result = ds.ndt.analyze()  # lazy: nothing read yet
        with pytest.raises(ProfileSchemaError, match=r"h: is all NaN for run\(s\) y;"):
            result["c"].compute()
        with pytest.raises(ProfileSchemaError, match=r"h: is all NaN for run\(s\) y;"):
            ndt_xr.fit_c(ds).compute()


def test_lazy_fit_names_runs_without_data_at_the_points(measured, folder):
    """h measured only beyond the analysis points: the fit says which run and why."""
    h = measured["h"].values.copy()
    h[1, :, 1:] = np.nan  # run y: only r = 0 is measured
    path = folder / "sparse.nc"
    measured.assign(h=(measured["h"].dims, h, measured["h"].attrs)).to_netcdf(path)
    with ndt_xr.open_campaign(path, chunks=1) as ds, pytest.raises(
            ProfileSchemaError, match=r"run y: no finite velocity and slope"):
        ds.ndt.analyze()["c"].compute()


def test_all_samples_excluded_says_why(measured):
    steep = measured.assign(mu=("run", [0.01, 0.45, 0.6], {"units": "1"}))
    with pytest.raises(ProfileSchemaError, match=r"run x: \d+ sample\(s\) at slope >= mu"):
        ndt_xr.fit_c(steep)


def test_analyze_json_still_fine(measured, folder):
    path = folder / "json.nc"
    ndt_xr.save_profiles(measured, path, overwrite=True)
    res, _ = _cli("analyze", path, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert [r["run"] for r in doc["runs"]] == ["x", "y", "z"]


def test_sweeps_warn_once_when_built_naming_the_table_rows():
    table = {"amplitude": [0.004, 0.04], "frequency": [200.0, 200.0], "mu": [0.45, 0.45],
             "run": ["slow", "paper"]}
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        sim = ndt_xr.simulate_campaign(table, dr=5.0, t_end=0.2, dt_out=0.1, chunk_runs=1,
                                       accuracy="fast")
        built = [str(w.message) for w in record if w.category is RegimeWarning]
        sim["h"].compute()  # the tasks do not warn again (with chunk-local labels)
        after = [str(w.message) for w in record if w.category is RegimeWarning]
    assert len(built) == 2 and all(m.startswith("run slow: ") for m in built)
    assert after == built
