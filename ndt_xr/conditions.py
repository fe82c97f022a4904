"""Grouping repeats into experimental conditions and summarising c.

A *condition* is one (material, amplitude, frequency) triple; the paper repeats each
three times.  Per condition this module gives the mean, standard deviation
(ddof = 1), standard error and count of the per-run c, and a *pooled* fit of c over all
(bin, point) samples of the condition's runs.  The grouping is a one-hot matrix
(run × condition) built from the small per-run labels, so the reductions are plain
xarray dot products that stay lazy on dask input (no Python loop over runs).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

__all__ = ["condition_index", "conditions", "overall"]


def _set(da: xr.DataArray, name: str, units: str | None, long_name: str) -> xr.DataArray:
    da = da.rename(name)
    da.attrs = {"long_name": long_name} if units is None else {"units": units,
                                                               "long_name": long_name}
    return da


def condition_index(ds: xr.Dataset) -> tuple[np.ndarray, pd.DataFrame]:
    """Return the condition number of every run and the table of conditions.

    Runs share a condition when material, amplitude and frequency agree (numbers to
    nine significant digits).  Conditions are numbered in order of first appearance.

    Parameters
    ----------
    ds : xarray.Dataset
        Any dataset with ``amplitude`` [mm] and ``frequency`` [Hz] (and optionally
        ``material``) over ``run``; only these small variables are read.

    Returns
    -------
    index : numpy.ndarray of int, shape (n_run,)
    table : pandas.DataFrame
        One row per condition: material, amplitude, frequency, and the index of its
        first run.
    """
    amp = np.asarray(ds["amplitude"].values, dtype=float)
    freq = np.asarray(ds["frequency"].values, dtype=float)
    if "material" in ds.variables:
        mat = np.asarray(ds["material"].values).astype(str)
    else:
        mat = np.full(amp.shape, "", dtype=object)
    frame = pd.DataFrame({
        "material": mat,
        "amplitude": [float(f"{a:.9g}") for a in amp],
        "frequency": [float(f"{f:.9g}") for f in freq],
    })
    keys = pd.MultiIndex.from_frame(frame)
    index, _ = pd.factorize(keys, sort=False)
    first = pd.Series(np.arange(index.size)).groupby(index).first().to_numpy()
    table = frame.iloc[first].reset_index(drop=True)
    table["first_run"] = first
    return np.asarray(index), table


def conditions(fit: xr.Dataset) -> xr.Dataset:
    """Summarise per-run c by condition (repeats grouped by material, A, f).

    Parameters
    ----------
    fit : xarray.Dataset
        Per-run ``c`` and the fit sums ``sum_wvg``, ``sum_wgg``, ``sum_wvv``,
        ``n_points`` (from :func:`ndt_xr.analysis.fit_c`) plus ``amplitude``,
        ``frequency`` (and ``material``, ``mu``, ``v_vib``, ``gamma``) over ``run``.

    Returns
    -------
    xarray.Dataset
        Dim ``condition`` with coordinates ``condition_material``,
        ``condition_amplitude`` [mm], ``condition_frequency`` [Hz] and variables
        ``c_mean``, ``c_std``, ``c_sem``, ``n_runs``, ``c_pooled``, ``c_pooled_stderr``,
        ``condition_mu``, ``condition_v_vib`` [mm/s], ``condition_gamma``; and
        ``condition`` (run) mapping each run to its condition.
    """
    index, table = condition_index(fit)
    ncond = len(table)
    onehot = np.zeros((index.size, ncond))
    onehot[np.arange(index.size), index] = 1.0
    m = xr.DataArray(onehot, dims=("run", "condition"),
                     coords={"run": fit["run"].values, "condition": np.arange(ncond)})
    c = fit["c"]
    ok = c.notnull()
    n = xr.dot(ok.astype(float), m, dim="run")
    mean = xr.dot(c.fillna(0.0), m, dim="run") / n
    mean_of_run = xr.dot(m, mean.fillna(0.0), dim="condition")
    dev2 = ((c - mean_of_run) ** 2).fillna(0.0)
    std = np.sqrt(xr.dot(dev2, m, dim="run") / (n - 1))
    sem = std / np.sqrt(n)
    svg = xr.dot(fit["sum_wvg"], m, dim="run")
    sgg = xr.dot(fit["sum_wgg"], m, dim="run")
    svv = xr.dot(fit["sum_wvv"], m, dim="run")
    npts = xr.dot(fit["n_points"].astype(float), m, dim="run")
    pooled = svg / sgg
    ssr = np.maximum(svv - 2 * pooled * svg + pooled**2 * sgg, 0.0)
    pooled_se = np.sqrt(ssr / ((npts - 1) * sgg))
    first = table["first_run"].to_numpy()
    coords = {
        "condition": ("condition", np.arange(ncond), {"long_name": "condition number"}),
        "condition_material": ("condition", table["material"].to_numpy().astype(str),
                               {"long_name": "granular material of the condition"}),
        "condition_amplitude": ("condition", table["amplitude"].to_numpy(float),
                                {"units": "mm", "long_name": "vibration amplitude A"}),
        "condition_frequency": ("condition", table["frequency"].to_numpy(float),
                                {"units": "Hz", "long_name": "vibration frequency f"}),
    }
    out = xr.Dataset({
        "c_mean": _set(mean.where(n >= 1), "c_mean", "1", "mean of c over repeats"),
        "c_std": _set(std.where(n >= 2), "c_std", "1",
                      "standard deviation of c over repeats (ddof=1)"),
        "c_sem": _set(sem.where(n >= 2), "c_sem", "1", "standard error of the mean of c"),
        "n_runs": _set(n.astype(int), "n_runs", "1", "number of runs with a finite c"),
        "c_pooled": _set(pooled.where(npts >= 1), "c_pooled", "1",
                         "c fitted to all samples of the condition's runs"),
        "c_pooled_stderr": _set(pooled_se.where(npts >= 2), "c_pooled_stderr", "1",
                                "standard error of the pooled c"),
    })
    out = out.drop_vars("condition").assign_coords(coords)
    for name, units, long_name in (
        ("mu", "1", "friction coefficient mu of the condition"),
        ("v_vib", "mm s-1", "vibration velocity A*2*pi*f of the condition"),
        ("gamma", "1", "peak plate acceleration over gravity of the condition"),
    ):
        if name in fit.variables:
            values = np.asarray(fit[name].values, dtype=float)[first]
            out[f"condition_{name}"] = xr.DataArray(
                values, dims="condition", attrs={"units": units, "long_name": long_name})
    out["condition_of_run"] = xr.DataArray(
        index, dims="run", coords={"run": fit["run"].values},
        attrs={"long_name": "condition number of the run"})
    return out


def overall(fit: xr.Dataset) -> xr.Dataset:
    """Return the campaign summary: ``overall_c_mean``, ``overall_c_std`` (ddof=1)
    and ``overall_n_runs`` over all runs with a finite c."""
    c = fit["c"]
    return xr.Dataset({
        "overall_c_mean": _set(c.mean("run"), "overall_c_mean", "1", "mean of c over all runs"),
        "overall_c_std": _set(c.std("run", ddof=1), "overall_c_std", "1",
                              "standard deviation of c over all runs (ddof=1)"),
        "overall_n_runs": _set(c.count("run"), "overall_n_runs", "1",
                               "number of runs with a finite c"),
    })
