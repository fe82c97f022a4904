"""``method="simulation"``: fit c by the whole profile h(r, t) the model predicts.

Per run, least squares between the measured h(r, t) and the NDT simulator started from
the run's measured first profile, on the measured radii and times (missing samples and
the first time left out of the misfit; radii beyond r0 too).  With μ and h0 fixed, one
solve per run gives the model for every c by rescaling time (see
:mod:`ndt_xr.analysis.time_rescaling`); μ and h0 may be freed (finite-difference columns from
companion solves).

**Interval.**  ``c_stderr_robust`` combines (i) a Newey–West HAC sandwich over the
measured times (Bartlett kernel, lag ⌊4·(n/100)^(2/9)⌋) of the per-time scores
JᵀΔh, for residuals correlated in time, and (ii) the propagated noise of the measured
first profile, which starts every prediction: the response of the fit to the
``INITIAL_MODES`` smoothest modes of the profile, scaled by the covariance in those
modes of the whole residual profiles of the later times (the first profile's error taken
to be like theirs, white or correlated along r).  The
95 % interval's half width is Student's t quantile × stderr in quadrature with the
numerical bound |c − c_fast|/2 (on noise-free runs 2·|c − c_fine| from a finer solve,
:func:`ndt_xr.analysis.simulation_interval.refined_bound`).
``c_stderr`` is the classical (independent-residuals) standard error, for comparison.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..data.schema import canonical, disk_radius, edge_height
from ..errors import ParameterError
from ..physics.pde import ACCURACY_PRESETS
from . import model_check, simulation_interval, time_rescaling
from .kinematics import with_attrs
from .sampling import _fill_along_r

SIM_INTERVAL = ("95 % interval: Student t x sqrt(HAC (Newey-West over time) + initial-profile "
                "noise), in quadrature with the numerical bound (|c - c_fast|/2; on "
                "noise-free runs 2|c - c_fine|)")

_ATTRS = {
    "c": ("1", "relaxation efficiency c (simulation fit of h(r, t))"),
    "c_stderr": ("1", "classical standard error of c (independent residuals; understates)"),
    "c_stderr_robust": ("1", "standard error of c: HAC over time plus initial-profile noise"),
    "c_stderr_noise": ("1", "HAC (Newey-West over time) part of the standard error of c"),
    "c_stderr_initial": ("1", "part of the standard error of c from the first profile's noise"),
    "c_numerical": ("1", "bound of the numerical error of c: |c - c_fast|/2, or 2|c - c_fine| "
                    "where the noise is too small for that to be negligible"),
    "c_ci_low": ("1", "lower end of the " + SIM_INTERVAL),
    "c_ci_high": ("1", "upper end of the " + SIM_INTERVAL),
    "residual_rms": ("mm", "RMS of h_measured - h_simulated over the fitted samples"),
    "n_points": ("1", "number of (time, r) samples in the misfit"),
    "n_simulations": ("1", "number of simulator solves of the run (companions included)"),
    "mu_fit": ("1", "friction coefficient mu (fitted with free_mu, else the run's mu)"),
    "mu_stderr": ("1", "standard error of the fitted mu (HAC plus initial-profile noise)"),
    "h0_fit": ("mm", "edge height h0 (fitted with free_h0, else the run's h0)"),
    "h0_stderr": ("mm", "standard error of the fitted h0 (HAC plus initial-profile noise)"),
}


#: Names of the per-run outputs of :func:`fit_block`, in order: the fit's, then the
#: model check's statistics from the same fit (:data:`ndt_xr.analysis.model_check.STATS`).
FIT_OUTPUTS = ("c", "c_stderr", "c_stderr_robust", "c_stderr_noise", "c_stderr_initial",
               "c_numerical", "c_ci_low", "c_ci_high", "residual_rms", "n_points",
               "n_simulations", "mu_fit", "mu_stderr", "h0_fit", "h0_stderr")
OUTPUTS = FIT_OUTPUTS + model_check.STATS




def fit_block(h, time, r, mu, amplitude, frequency, h0, r0, c_start, *,
              free: tuple[str, ...] = (), accuracy: str = "default",
              modes: int = simulation_interval.INITIAL_MODES,
              lag: int | None = None) -> tuple[np.ndarray, ...]:
    """Fit c (and the ``free`` parameters of "mu", "h0") for a block of runs.

    Parameters
    ----------
    h : ndarray (run, time, r)
        Measured heights [mm]; NaN marks missing samples.
    time, r : ndarray
        Sample times [s] and radii [mm].
    mu, amplitude, frequency, h0 : ndarray (run,)
        Friction coefficient, amplitude [mm], frequency [Hz], edge height [mm].
    r0 : float or ndarray (run,)
        Disk radius [mm] (runs are solved in one batch per distinct value).
    c_start : ndarray (run,)
        Starting values of c (NaN: the paper's 0.068).

    Returns
    -------
    tuple of ndarray (run,)
        In the order of :data:`OUTPUTS`; NaN for runs that cannot be fitted (a first
        profile without finite samples, fewer samples than parameters).
    """
    h = np.asarray(h, dtype=float)
    n = h.shape[0]
    r0_run = np.broadcast_to(np.asarray(r0, dtype=float), (n,))
    if n and np.unique(r0_run).size > 1:  # one solve batch per disk radius
        parts = [np.asarray(x, float) for x in (mu, amplitude, frequency, h0, c_start)]
        outs = [np.empty(n, dtype=int if k in ("n_points", "n_simulations") else float)
                for k in OUTPUTS]
        for value in np.unique(r0_run):
            sel = r0_run == value
            got = fit_block(h[sel], time, r, *(x[sel] for x in parts[:4]), value,
                            parts[4][sel], free=free, accuracy=accuracy, modes=modes, lag=lag)
            for o, g in zip(outs, got, strict=True):
                o[sel] = g
        return tuple(outs)
    r0 = float(r0_run[0]) if n else 0.0
    result = {name: np.full(n, np.nan) for name in OUTPUTS}
    result["n_points"] = np.zeros(n, dtype=int)
    result["n_simulations"] = np.zeros(n, dtype=int)
    result["mu_fit"], result["h0_fit"] = np.asarray(mu, float).copy(), np.asarray(h0, float).copy()
    mask = np.isfinite(h) & (r <= r0 * (1 + 1e-12))[None, None, :]
    mask[:, 0] = False
    first = h[:, 0]
    h_init = _fill_along_r(first, r)
    h_init = np.where(np.isfinite(h_init), np.maximum(h_init, 0.0), h_init)  # noise below 0
    ok = (np.isfinite(h_init).all(axis=1) & (mask.sum(axis=(1, 2)) > 3 + len(free))
          & (np.nanmax(first, axis=1, initial=-np.inf) >= h0))
    if ok.any():
        sel = {k: np.asarray(v, float)[ok] for k, v in
               (("mu", mu), ("amplitude", amplitude), ("frequency", frequency), ("h0", h0))}
        params = dict(sel, r=np.asarray(r, float), r0=float(r0))
        t = np.asarray(time, float) - float(time[0])
        td = time_rescaling.dense_times(t)
        c0 = np.asarray(c_start, float)[ok]
        c0 = np.where(np.isfinite(c0) & (c0 > 0), c0, time_rescaling.C_PAPER)
        state = time_rescaling.outer(h[ok], t, td, mask[ok], h_init[ok], params, c0, free, accuracy)
        lag_used = simulation_interval.default_lag(t.size - 1) if lag is None else int(lag)
        unc = simulation_interval.uncertainty(state, h[ok], h_init[ok], params, free, t, td,
                                              mask[ok], modes, lag_used)
        unc["c"] = np.where(state["at_bound"], np.nan, state["c"])
        unc["mu_fit"], unc["h0_fit"] = state["mu"], state["h0"]
        # the model check of the same fit: its residuals against the data's noise level
        sigma = model_check.noise_level(h[ok], r, r0)
        stats = model_check.fit_statistics(h[ok], h_init[ok], mask[ok], state["res"],
                                           state["jac"][:, 0], state["alpha"], sigma,
                                           unc["c"], unc.pop("c_gain_sensitivity"))
        unc.update(zip(model_check.STATS, stats.T, strict=True))
        for name, value in unc.items():
            result[name][ok] = value
    return tuple(result[name] for name in OUTPUTS)


def _kernel(h, mu, amplitude, frequency, h0, r0, c_start, *, time, r, **kwargs):
    lead = h.shape[:-2]
    flat = [np.reshape(x, (-1,)) for x in (mu, amplitude, frequency, h0, r0, c_start)]
    outs = fit_block(h.reshape(-1, *h.shape[-2:]), time, r, *flat, **kwargs)
    return tuple(o.reshape(lead) for o in outs)


def fit_simulation(ds: xr.Dataset, *, free_mu: bool = False, free_h0: bool = False,
                   c_start: xr.DataArray | None = None, accuracy: str = "default",
                   initial_modes: int = simulation_interval.INITIAL_MODES,
                   hac_lag: int | None = None) -> xr.Dataset:
    """Fit c per run by least squares of the simulated against the measured h(r, t).

    Parameters
    ----------
    ds : xarray.Dataset
        A profiles dataset (eager or dask-chunked along ``run``).
    free_mu, free_h0 : bool
        Also fit μ and/or the edge height h0 [mm].
    c_start : xarray.DataArray, optional
        Starting c per run (e.g. the q/h fit); default the paper's 0.068.
    accuracy : {"fast", "default", "reference"}
        Simulator preset of the main solves.
    initial_modes : int
        Smooth modes of the first profile whose noise is propagated into the interval
        (0: treat the first profile as exact; the interval then undercovers on noisy data).
    hac_lag : int, optional
        Newey–West lag over time; default ⌊4·(n/100)^(2/9)⌋.

    Returns
    -------
    xarray.Dataset
        Per run (see ``long_name`` of each): ``c``, ``c_stderr``, ``c_stderr_robust``,
        ``c_stderr_noise``, ``c_stderr_initial``, ``c_numerical``, ``c_ci_low``,
        ``c_ci_high``, ``residual_rms`` [mm], ``n_points``, ``n_simulations``, and with a
        free parameter ``mu_fit``/``mu_stderr`` and/or ``h0_fit``/``h0_stderr`` [mm];
        the model check of the same fit (:func:`ndt_xr.analysis.model_check.diagnostics`:
        ``model_misfit``, ``fit_chi``, ..., ``c_gain_sensitivity``, its linearised
        refit of the heights times 1 + ``GAIN_STEP`` from one more companion solve).
    """
    if accuracy not in ACCURACY_PRESETS:
        raise ParameterError(f"accuracy: {accuracy!r} is not one of {tuple(ACCURACY_PRESETS)}")
    if int(initial_modes) < 0:
        raise ParameterError(f"initial_modes: {initial_modes} must be ≥ 0")
    c = canonical(ds)
    h = c["h"]
    if h.chunks is not None:
        h = h.chunk({"time": -1, "r": -1})
    start = (xr.full_like(c["mu"], np.nan, dtype=float) if c_start is None
             else xr.DataArray(c_start).broadcast_like(c["mu"]))
    free = tuple(n for n, on in (("mu", free_mu), ("h0", free_h0)) if on)
    kwargs = dict(time=c["time"].values.astype(float), r=c["r"].values.astype(float),
                  free=free, accuracy=accuracy, modes=int(initial_modes), lag=hac_lag)
    outs = xr.apply_ufunc(
        _kernel, h, c["mu"], c["amplitude"], c["frequency"], edge_height(c), disk_radius(c),
        start, input_core_dims=[["time", "r"]] + [[]] * 6,
        output_core_dims=[[]] * len(OUTPUTS), kwargs=kwargs, dask="parallelized",
        output_dtypes=[int if k in ("n_points", "n_simulations") else float
                       for k in OUTPUTS])
    keep = [k for k in FIT_OUTPUTS
            if not (k.startswith("mu_") and not free_mu) and not (k.startswith("h0_")
                                                                   and not free_h0)]
    named = dict(zip(OUTPUTS, outs, strict=True))
    out = xr.Dataset({k: with_attrs(named[k], k, *_ATTRS[k]) for k in keep})
    out = out.merge(model_check.diagnostics(xr.Dataset({k: named[k]
                                                        for k in model_check.STATS})))
    for k in ("c", "c_stderr_robust", "c_ci_low", "c_ci_high"):
        out[k].attrs["interval"] = SIM_INTERVAL
    out.attrs = {"method": "simulation", "mu": "free" if free_mu else "fixed at each run's mu",
                 "h0": "free" if free_h0 else "fixed at each run's h0",
                 "simulation_accuracy": accuracy, "initial_modes": int(initial_modes),
                 "interval": SIM_INTERVAL,
                 "hac_lag": "default floor(4 (n/100)^(2/9))" if hac_lag is None else int(hac_lag)}
    return out


def with_simulation_fit(c: xr.Dataset, qh: xr.Dataset, **options) -> xr.Dataset:
    """Return the simulation fit of canonical ``c`` started from the q/h fit ``qh``, with
    the q/h c and its interval kept as ``c_qh``, ``c_qh_stderr_robust``, ``c_qh_ci_*``."""
    sim = fit_simulation(c, c_start=qh["c"], **options)
    boot = ("c_paper", "c_bias_estimate", "c_ci_low_jackknife",  # qh_bootstrap
            "c_ci_high_jackknife", "c_stderr_jackknife", "c_numerical_bootstrap",
            "sigma_bootstrap", "n_bootstrap")
    for name in ("c", "c_stderr_robust", "c_ci_low", "c_ci_high",
                 *(b for b in boot if b in qh)):
        new = name.replace("c", "c_qh", 1) if name.startswith("c") else "qh_" + name
        sim[new] = qh[name].rename(new)
        sim[new].attrs = {**qh[name].attrs,
                          "long_name": "q/h method: " + qh[name].attrs["long_name"]}
    return sim


def profiles_only(ds: xr.Dataset) -> xr.Dataset:
    """Return ``ds`` if it holds profiles ``h``; a kinematics dataset raises ParameterError."""
    if "h" not in ds.variables:
        raise ParameterError("method='simulation' needs a profiles dataset (with h), "
                             "not a kinematics dataset; pass the profiles")
    return ds
