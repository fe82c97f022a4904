"""Model checks: does the NDT model describe a run's h(r, t) at all?

An interval for c is only meaningful if the model fits.  Each run is checked by the
residuals of its best NDT fit, standardised by a noise level read off the data itself:

1. **Noise level.**  σ̂ [mm] from the second differences along r of the measured heights
   (after the first time, radii up to r0): a robust MAD, ``1.4826·MAD/√6`` (white noise
   of variance σ² gives second differences of variance 6σ²; the pile's smooth curvature
   and a smooth per-profile error cancel in them, a few kinks do not move a median).  It
   is combined in quadrature with :data:`NOISE_FLOOR`, so that noise-free runs are judged
   against the simulator's numerical error, not against zero.
2. **Best fit.**  Under the simulation fit, that fit itself: its residuals and Jacobian
   (:func:`ndt_xr.analysis.simulation_fit.fit_block` calls :func:`fit_statistics`).
   Otherwise (:func:`check_block`, for the q/h c) one solve per run from its measured
   first profile at 1.5× its reported c, rescaled in time and fitted by Gauss–Newton
   (the machinery of the simulation fit, :mod:`ndt_xr.analysis.time_rescaling`,
   without its interval companions); on request the same fit on the heights times
   (1 + :data:`GAIN_STEP`) gives the gain sensitivity.
3. **Diagnostics** (:func:`fit_statistics`).  ``fit_chi``: RMS of the residuals over σ̂
   (≈ 1 for white noise); ``fit_rho_r`` / ``fit_rho_t``: lag-1 correlation of the
   residuals along r and along t (≈ 0 for white noise); ``fit_rel_stderr``: the relative
   standard error of c from the fit's Jacobian and ``fit_signal``: the fitted change
   over σ̂ (large, small: the data do not show the relaxation the model needs).
4. **Flag.**  ``model_misfit`` is true when χ² − 1 exceeds :data:`CHI2_EXCESS_MAX`, or
   the correlated part of the residual variance along r or along t (ρ·χ²) exceeds
   :data:`CORRELATED_MAX` (and 5/√n), or the relaxation is not identified (relative
   standard error above :data:`REL_STDERR_MAX`, or a fitted change below
   :data:`SIGNAL_MIN` × the noise), or the fit fails.  The limits were set from a study
   of white-noise and misfit runs (``benchmarks/model_check.py``, docs/inference.md); a
   :class:`~ndt_xr.errors.ModelMisfitWarning` names the flagged runs.

A gain (height scale) error is only partly visible this way: scaling h scales the
slopes, which the nonlinear law turns into a different relaxation that a different c
largely absorbs.  So each run also reports ``c_gain_sensitivity``, d ln c / d ln(scale)
of its reported c (a 1 % gain error moves c by about that many per cent).
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from ..data.heights import default_edge_height
from ..data.schema import disk_radius
from ..errors import ModelMisfitWarning
from . import time_rescaling
from .kinematics import with_attrs
from .sampling import _fill_along_r

#: Noise floor [mm] added in quadrature to σ̂, so that the numerical error of the check's
#: own fit is not read as a misfit: about 6× the largest RMS residual of the check on
#: noise-free simulated paper piles (3.5e-4 mm with profiles every 0.1 s; project
#: choice, well below the ~0.01 mm noise of a laser profiler).
NOISE_FLOOR = 2e-3
#: Relative height step of the gain sensitivity (a forward difference).
GAIN_STEP = 0.01
#: Flag limits (project choice, from ``benchmarks/model_check.py``): excess standardised
#: residual variance χ² − 1, correlated part ρ·χ² of it along r or t, and the largest
#: relative standard error of c for the relaxation to count as identified.
CHI2_EXCESS_MAX = 0.15
CORRELATED_MAX = 0.06
#: ... but at least this many standard errors (1/√n for n white-noise residuals) of a
#: lag-1 correlation, so that short runs are not flagged by chance.
CORRELATED_Z = 5.0
REL_STDERR_MAX = 0.5
#: Smallest RMS change of the fitted profile over the noise level for a detectable
#: relaxation (project choice, from the same study).
SIGNAL_MIN = 3.0
#: 1.4826·MAD is the standard deviation of a Gaussian.
MAD_TO_SD = 1.4826

#: Statistics per run of :func:`check_block`, in order.
STATS = ("fit_sigma", "fit_chi", "fit_rho_r", "fit_rho_t", "fit_rel_stderr", "fit_signal",
         "c_check", "c_gain_sensitivity", "fit_n")

_ATTRS = {
    "fit_sigma": ("mm", "noise level of h from the data itself (robust MAD of second "
                  "differences along r)"),
    "fit_chi": ("1", "RMS of the residuals of the best NDT fit over the noise level "
                "(about 1 when the model describes the data)"),
    "fit_rho_r": ("1", "lag-1 correlation of the NDT fit's residuals along r (about 0 "
                  "for white noise)"),
    "fit_rho_t": ("1", "lag-1 correlation of the NDT fit's residuals along t (about 0 "
                  "for white noise)"),
    "fit_rel_stderr": ("1", "relative standard error of c of the model check's fit "
                       "(large: no detectable relaxation)"),
    "fit_signal": ("1", "RMS change of the fitted NDT profile since the first time over "
                   "the noise level (small: no detectable relaxation)"),
    "c_check": ("1", "c of the NDT fit of h(r, t) whose residuals the model check reads "
                "(the simulation fit's, or under the q/h method the check's own)"),
    "fit_n": ("1", "number of (time, r) residuals of the model check"),
    "c_gain_sensitivity": ("1", "d ln c / d ln(height scale) of the reported c: a 1 % "
                           "gain error of the heights moves c by this many per cent"),
}


def noise_level(h: np.ndarray, r: np.ndarray, r0) -> np.ndarray:
    """Robust white-noise level [mm] of each run's heights from the data alone.

    ``1.4826·MAD/√6`` of the second differences along r after the first time, radii up
    to the run's ``r0`` [mm]; NaN with fewer than 10 finite differences.

    Parameters
    ----------
    h : ndarray (run, time, r)
        Heights [mm]; NaN marks missing samples.
    r : ndarray (r,)
        Radii [mm].
    r0 : float or ndarray (run,)
        Disk radius [mm] of each run.

    Returns
    -------
    ndarray (run,)
        σ̂ [mm].
    """
    h = np.asarray(h, dtype=float)
    n = h.shape[0]
    r0 = np.broadcast_to(np.asarray(r0, dtype=float), (n,))
    out = np.full(n, np.nan)
    d2_all = h[:, 1:, 2:] - 2.0 * h[:, 1:, 1:-1] + h[:, 1:, :-2]
    for value in np.unique(r0[np.isfinite(r0)]):
        sel = np.flatnonzero(r0 == value)
        d2 = d2_all[sel][:, :, r[2:] <= value * (1 + 1e-12)].reshape(sel.size, -1)
        complete = np.isfinite(d2).all(axis=1)
        # the complete runs in one batch; a run with missing samples on its own differences
        groups = [(sel[complete], d2[complete])] + [
            (sel[k:k + 1], d2[k][None, np.isfinite(d2[k])]) for k in np.flatnonzero(~complete)]
        for i, x in groups:
            if x.shape[0] == 0 or x.shape[1] < 10:
                continue
            mad = np.median(np.abs(x - np.median(x, axis=1, keepdims=True)), axis=1)
            out[i] = MAD_TO_SD * mad / np.sqrt(6.0)
    return out


def _lag1(res: np.ndarray, mask: np.ndarray, axis: int) -> np.ndarray:
    """Lag-1 correlation per run of residuals (run, time, r) along ``axis`` (1: time,
    2: r) over the pairs of samples both inside ``mask``."""
    a = np.moveaxis(res, axis, 1)
    m = np.moveaxis(mask, axis, 1)
    both = m[:, 1:] & m[:, :-1]
    x, y = np.where(both, a[:, 1:], 0.0), np.where(both, a[:, :-1], 0.0)
    sums = (1, 2)
    den = np.sqrt(np.sum(x * x, axis=sums) * np.sum(y * y, axis=sums))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, np.sum(x * y, axis=sums) / den, np.nan)


def fit_statistics(h, first, mask, res, jac_alpha, alpha, sigma, c_check,
                   gain_sensitivity) -> np.ndarray:
    """Model-check statistics (run, len(STATS)) of runs from their best NDT fit (numpy).

    The one computation of the diagnostics, whichever fit supplies the residuals: the
    check's own (:func:`check_block`) or the simulation fit's
    (:func:`ndt_xr.analysis.simulation_fit.fit_block`).

    Parameters
    ----------
    h : ndarray (run, time, r)
        Measured heights [mm]; NaN marks missing samples.
    first : ndarray (run, r)
        The fitted model's initial profile [mm] (the measured first profile, filled).
    mask : ndarray of bool (run, time, r)
        The samples of the misfit.
    res, jac_alpha : ndarray (run, time, r)
        Residuals h − model [mm] and the model's derivative in α = c/c_sim [mm] at the fit
        (both zero outside ``mask``).
    alpha : ndarray (run,)
        The fitted α.
    sigma : ndarray (run,)
        Noise level of the data [mm] (:func:`noise_level`).
    c_check : ndarray (run,)
        c of the fit (NaN where it failed).
    gain_sensitivity : ndarray (run,)
        d ln c / d ln(height scale) of the reported c.

    Returns
    -------
    ndarray (run, 9)
        In the order of :data:`STATS`.
    """
    n = h.shape[0]
    out = np.full((n, len(STATS)), np.nan)
    out[:, 0] = sigma
    noise = np.hypot(sigma, NOISE_FLOOR)
    count = mask.sum(axis=(1, 2))
    sums = (1, 2)
    res = np.where(mask, res, 0.0)
    out[:, 1] = np.sqrt(np.sum(res**2, axis=sums) / count) / noise
    out[:, 2] = _lag1(res, mask, 2)
    out[:, 3] = _lag1(res, mask, 1)
    info = np.sum(np.where(mask, jac_alpha, 0.0) ** 2, axis=sums)
    with np.errstate(invalid="ignore", divide="ignore"):
        out[:, 4] = np.where(info > 0, noise / (alpha * np.sqrt(info)), np.inf)
    change = np.where(mask, h - res - first[:, None, :], 0.0)
    out[:, 5] = np.sqrt(np.sum(change**2, axis=sums) / count) / noise
    out[:, 6] = c_check
    out[:, 7] = gain_sensitivity
    out[:, 8] = count
    return out


def check_block(h, mu, amplitude, frequency, r0, c_fit, h0=None, *, time, r,
                accuracy: str = "default", gain: bool = True) -> np.ndarray:
    """Model-check statistics (run, len(STATS)) of a block of runs (numpy).

    Parameters
    ----------
    h : ndarray (run, time, r)
        Measured heights [mm]; NaN marks missing samples.
    mu, amplitude, frequency, r0, c_fit : ndarray (run,)
        Friction coefficient, amplitude [mm], frequency [Hz], disk radius [mm] and the
        reported c of each run.
    h0 : ndarray (run,), optional
        Edge height [mm]; default the schema's, from each run's first profile.
    time, r : ndarray
        Sample times [s] and radii [mm].
    accuracy : str
        Simulator preset of the check's solves.
    gain : bool
        Also fit the heights times (1 + :data:`GAIN_STEP`) for ``c_gain_sensitivity``
        (False: the caller has its own; the column is then NaN).

    Returns
    -------
    ndarray (run, 9)
        In the order of :data:`STATS`; NaN where a run cannot be checked (no usable
        first profile, a reported c that is not positive and finite).
    """
    h = np.asarray(h, dtype=float)
    n = h.shape[0]
    out = np.full((n, len(STATS)), np.nan)
    par = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in
           (("mu", mu), ("amplitude", amplitude), ("frequency", frequency), ("r0", r0),
            ("c", c_fit))}
    r = np.asarray(r, dtype=float)
    par["h0"] = (default_edge_height(h[:, 0], r, par["r0"]) if h0 is None else
                 np.broadcast_to(np.asarray(h0, dtype=float), (n,)).copy())
    t = np.asarray(time, dtype=float) - float(time[0])
    td = time_rescaling.dense_times(t)
    sigma = noise_level(h, r, par["r0"])
    out[:, 0] = sigma
    copies = 2 if gain else 1  # the data, and the data with a gain error, in one batch
    for value in np.unique(par["r0"][np.isfinite(par["r0"])]):
        sel = np.flatnonzero(par["r0"] == value)
        mask = np.isfinite(h[sel]) & (r <= value * (1 + 1e-12))[None, None, :]
        mask[:, 0] = False
        first = _fill_along_r(h[sel, 0], r)
        ok = (np.isfinite(first).all(axis=1) & (mask.sum(axis=(1, 2)) > 3)
              & np.isfinite(par["c"][sel]) & (par["c"][sel] > 0)
              & (np.nanmax(h[sel, 0], axis=1, initial=-np.inf) >= par["h0"][sel]))
        idx, m = sel[ok], mask[ok]
        if not idx.size:
            continue
        scale = np.repeat([1.0, 1.0 + GAIN_STEP][:copies], idx.size)[:, None]
        first = np.maximum(first[ok], 0.0)
        h_obs = np.concatenate([h[idx]] * copies) * scale[:, :, None]
        h_init = np.concatenate([first] * copies) * scale
        params = {k: np.tile(par[k][idx], copies) for k in ("mu", "amplitude", "frequency")}
        params.update(h0=np.tile(par["h0"][idx], copies) * scale[:, 0], r=r, r0=float(value))
        masks = np.tile(m, (copies, 1, 1))
        state = time_rescaling.outer(np.where(masks, h_obs, 0.0), t, td, masks, h_init,
                                     params, np.tile(par["c"][idx], copies), (), accuracy)
        k = idx.size
        c_check = np.where(state["at_bound"], np.nan, state["c"])
        sensitivity = ((c_check[k:] / c_check[:k] - 1.0) / GAIN_STEP if gain
                       else np.full(k, np.nan))
        out[idx] = fit_statistics(h[idx], first, m, state["res"][:k], state["jac"][:k, 0],
                                  state["alpha"][:k], sigma[idx], c_check[:k], sensitivity)
    return out


def flags(chi, rho_r, rho_t, rel_stderr, signal, n, c_check):
    """The misfit flag from the diagnostics (arrays of one shape; ``n`` the number of
    residuals, ``c_check`` NaN where the check's fit failed, which flags the run).  A run
    that could not be checked (``chi`` NaN: too few samples, no usable first profile or
    reported c) is not flagged; its diagnostics are NaN."""
    chi2 = np.asarray(chi) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        limit = np.maximum(CORRELATED_MAX, CORRELATED_Z / np.sqrt(np.asarray(n, float)))
        good = ((chi2 - 1.0 <= CHI2_EXCESS_MAX) & (np.asarray(rho_r) * chi2 <= limit)
                & (np.asarray(rho_t) * chi2 <= limit)
                & (np.asarray(rel_stderr) <= REL_STDERR_MAX)
                & (np.asarray(signal) >= SIGNAL_MIN) & np.isfinite(c_check))
    return np.isfinite(chi) & ~good


def model_check(c: xr.Dataset, c_fit: xr.DataArray, *, accuracy: str = "default",
                gain_sensitivity_of: xr.DataArray | None = None) -> xr.Dataset:
    """Return the model-check diagnostics and the misfit flag of every run.

    Parameters
    ----------
    c : xarray.Dataset
        Canonical profiles (eager or dask-chunked along ``run``).
    c_fit : xarray.DataArray
        The reported c per run (the check's fit starts there).
    accuracy : str, default "default"
        Simulator preset of the check's solves.
    gain_sensitivity_of : xarray.DataArray, optional
        d ln c / d ln(scale) of the reported c if the method has its own (the q/h fit
        recomputed on scaled heights); default the check's NDT fit's.

    Returns
    -------
    xarray.Dataset
        Per run: ``model_misfit`` (bool), ``fit_chi``, ``fit_rho_r``, ``fit_rho_t``,
        ``fit_sigma`` [mm], ``fit_rel_stderr``, ``c_check``, ``c_gain_sensitivity``.
    """
    h = c["h"]
    if h.chunks is not None:
        h = h.chunk({"time": -1, "r": -1})
    inputs = [h, c["mu"], c["amplitude"], c["frequency"], disk_radius(c), c_fit]
    if "h0" in c.variables:  # else each block takes the default from its first profiles
        inputs.append(c["h0"])
    stats = xr.apply_ufunc(
        check_block, *inputs, input_core_dims=[["time", "r"]] + [[]] * (len(inputs) - 1),
        output_core_dims=[["stat"]], dask="parallelized", output_dtypes=[float],
        kwargs=dict(time=c["time"].values.astype(float), r=c["r"].values.astype(float),
                    accuracy=accuracy, gain=gain_sensitivity_of is None),
        dask_gufunc_kwargs={"output_sizes": {"stat": len(STATS)}})
    out = xr.Dataset({name: stats.isel(stat=k, drop=True) for k, name in enumerate(STATS)})
    if gain_sensitivity_of is not None:
        out["c_gain_sensitivity"] = gain_sensitivity_of
    return diagnostics(out)


def diagnostics(stats: xr.Dataset) -> xr.Dataset:
    """Return the model check's variables (:data:`STATS`, with units and long names) and
    the flag ``model_misfit`` from a Dataset holding :data:`STATS` per run (the check's
    own, :func:`model_check`, or the simulation fit's; lazy on dask input)."""
    out = xr.Dataset({name: with_attrs(stats[name], name, *_ATTRS[name]) for name in STATS})
    flag = xr.apply_ufunc(flags, out["fit_chi"], out["fit_rho_r"], out["fit_rho_t"],
                          out["fit_rel_stderr"], out["fit_signal"], out["fit_n"],
                          out["c_check"], dask="parallelized",
                          output_dtypes=[bool])
    out["model_misfit"] = with_attrs(
        flag, "model_misfit", "1",
        "true where the NDT model does not describe the run's h(r, t) (model check: "
        "residuals above or correlated beyond white noise, or no detectable relaxation); "
        "its c and interval are then not to be trusted")
    return out


def misfit_counts(result: xr.Dataset) -> xr.Dataset:
    """Flagged runs per condition (``n_misfit``) and overall (``overall_n_misfit``) of an
    analysis with ``model_misfit`` and ``condition_of_run`` (lazy on dask input)."""
    which = result["condition_of_run"] == xr.DataArray(
        np.arange(result.sizes["condition"]), dims="condition")
    flagged = result["model_misfit"].astype(int)
    return xr.Dataset({
        "n_misfit": with_attrs((which * flagged).sum("run"), "n_misfit", "1",
                               "runs of the condition flagged by the model check "
                               "(model_misfit)"),
        "overall_n_misfit": with_attrs(flagged.sum("run"), "overall_n_misfit", "1",
                                       "runs flagged by the model check (model_misfit)")})


def misfit_messages(result: xr.Dataset) -> list[str]:
    """One message per flagged run of an eager analysis (empty without ``model_misfit``)."""
    if "model_misfit" not in result.variables or result["model_misfit"].chunks is not None:
        return []
    bad = np.flatnonzero(np.asarray(result["model_misfit"].values))
    out = []
    for k in bad:
        def val(name, k=k):
            return float(result[name].values[k]) if name in result.variables else np.nan
        out.append(
            f"run {result['run'].values[k]}: the NDT model does not describe its h(r, t) "
            f"(residuals {val('fit_chi'):.2f}× the noise level {val('fit_sigma'):.3g} mm, "
            f"lag-1 correlation {val('fit_rho_r'):.2f} along r, {val('fit_rho_t'):.2f} "
            f"along t; relative standard error of c {val('fit_rel_stderr'):.2g}): its c "
            "and interval are not to be trusted; check the height calibration, baseline "
            "and time order of the profiles")
    return out


def warn_misfit(result: xr.Dataset) -> list[str]:
    """Issue a :class:`~ndt_xr.errors.ModelMisfitWarning` per flagged run; return them."""
    messages = misfit_messages(result)
    for message in messages:
        warnings.warn(message, ModelMisfitWarning, stacklevel=3)
    return messages
