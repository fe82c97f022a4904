"""Rung 1 of the model ladder: linear diffusion about the mean height, in closed form.

``∂h/∂t = K·h̄·∇²h`` with ``K = c·v_vib/μ²`` (Tsuji, Otsuki & Katsuragi 2018, Eq. 4 linearised
about the area-weighted mean height ``h̄``), solved exactly as a Fourier–Bessel series
``h − h0 = Σ a_k J0(λ_k r/r0) exp(−λ_k² K h̄ t / r0²)`` with ``J0(λ_k) = 0``.  Its slowest
mode gives the relaxation time scale :func:`relaxation_time`
``τ = r0²·μ²/(λ_1²·c·v_vib·h̄)``, ``λ_1 ≈ 2.405``.  The ladder and the chooser are in
:mod:`ndt_xr.physics.models`.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from numpy.typing import NDArray
from scipy.special import j0, j1, jn_zeros

from ..data.schema import canonical, disk_radius, edge_height, vibration_velocity
from ..errors import ParameterError
from . import law as _law
from .nodes import pchip
from .output import as_dataset as _as_dataset
from .pde import _per_run
from .preflight import check_like, check_modes
from .solver import SolverResult

__all__ = ["closed_form", "relaxation_time"]

_N_QUAD = 4001


def _bessel_zeros(n: int) -> NDArray[np.float64]:
    return np.asarray(jn_zeros(0, n), dtype=float)


def _params(ds: xr.Dataset, c) -> dict:
    c_run = _per_run(c, ds, "c")
    if not np.all(np.isfinite(c_run)) or np.any(c_run < 0):
        raise ParameterError(f"c = {np.nanmin(c_run):g}: the relaxation efficiency must be "
                             "finite and ≥ 0")
    mu = ds["mu"].values.astype(float)
    return {
        "c": c_run, "mu": mu, "r0": disk_radius(ds).values.astype(float),
        "h0": edge_height(ds).values.astype(float),
        "v_vib": vibration_velocity(ds).values.astype(float),
    }


def _initial_on(ds: xr.Dataset, xi: NDArray, r0: NDArray) -> NDArray:
    """Initial heights of each run at ``xi·r0`` (run, len(xi)), mm (PCHIP in r)."""
    r = ds["r"].values
    h_first = ds["h"].isel(time=0).values.astype(float)
    out = np.empty((h_first.shape[0], xi.size))
    for i in range(h_first.shape[0]):  # set-up only
        ok = np.isfinite(h_first[i]) & (r <= r0[i] * (1 + 1e-12))
        if np.count_nonzero(ok) < 2:
            raise ParameterError("h: the initial profile needs at least two finite samples")
        # beyond the outermost sample the end cubic continues
        out[i] = pchip(r[ok], h_first[i, ok], xi * r0[i], extrapolate=True)
    return out


def _mean_height(h_xi: NDArray, xi: NDArray) -> NDArray:
    """Area-weighted mean height over the disk, mm."""
    return 2.0 * np.trapezoid(h_xi * xi[None, :], xi, axis=1)


def relaxation_time(like: xr.Dataset, c) -> xr.DataArray:
    """Return the closed-form relaxation time ``τ = r0²μ²/(λ_1²·c·v_vib·h̄)`` per run, s.

    ``h̄`` is the area-weighted mean initial height (mm), ``λ_1 ≈ 2.405`` the first zero of J0:
    the e-folding time of the slowest mode of the linearised equation.  An
    order-of-magnitude answer; the relief decays roughly as ``exp(−t/τ)`` late in the run.

    Parameters
    ----------
    like : xarray.Dataset
        A profiles dataset (first time slice = initial profile).
    c : float or array_like
        Relaxation efficiency, scalar or per run.

    Returns
    -------
    xarray.DataArray
        ``relaxation_time(run)`` in s.

    See Also
    --------
    closed_form : The Fourier–Bessel solution this time belongs to.
    simulate : The full nonlinear relaxation.

    Examples
    --------
    >>> import ndt_xr
    >>> tau = relaxation_time(ndt_xr.paper_pile(), 0.068)
    >>> 1 < float(tau[0]) < 10   # s, canonical scene
    True
    """
    check_like(like, c)
    ds = canonical(like)
    p = _params(ds, c)
    xi = np.linspace(0.0, 1.0, _N_QUAD)
    hbar = _mean_height(_initial_on(ds, xi, p["r0"]), xi)
    k = _law.mobility(p["c"], p["v_vib"], p["mu"])
    lam1 = _bessel_zeros(1)[0]
    with np.errstate(divide="ignore"):
        tau = p["r0"] ** 2 / (lam1**2 * k * hbar)
    return xr.DataArray(tau, dims="run", coords={"run": ds["run"].values},
                        name="relaxation_time",
                        attrs={"units": "s", "long_name": "closed-form relaxation time"})


def closed_form(like: xr.Dataset, c, *, n_modes: int = 200) -> xr.Dataset:
    """Rung 1: linear diffusion about the mean height, solved as a Fourier–Bessel series.

    Parameters
    ----------
    like : xarray.Dataset
        A profiles dataset (the template, as for :func:`ndt_xr.simulate`).
    c : float or array_like
        Relaxation efficiency, scalar or per run.
    n_modes : int
        Number of Bessel modes (the series converges fast for continuous profiles).

    Returns
    -------
    xarray.Dataset
        The same schema as :func:`ndt_xr.simulate` (``h``, ``c``, ``volume``,
        ``outflow_volume``, ``regularised_time`` = NaN, provenance attributes) and
        ``relaxation_time(run)`` [s].

    See Also
    --------
    relaxation_time : The slowest mode's e-folding time.
    simulate_model : The ladder this rung belongs to.
    simulate : The full nonlinear equation.

    Examples
    --------
    >>> import ndt_xr
    >>> sim = ndt_xr.closed_form(ndt_xr.paper_pile(t_end=1.0), 0.068)
    >>> sim.h.attrs["units"], sim.relaxation_time.attrs["units"]
    ('mm', 's')
    """
    check_like(like, c)
    ds = canonical(like)
    n_modes = check_modes(n_modes, ds.sizes["run"], ds.sizes["time"], ds.sizes["r"], _N_QUAD)
    p = _params(ds, c)
    _check_initial(ds, p)
    xi = np.linspace(0.0, 1.0, _N_QUAD)
    h_xi = _initial_on(ds, xi, p["r0"])
    u = h_xi - p["h0"][:, None]
    lam = _bessel_zeros(n_modes)
    basis = j0(lam[:, None] * xi[None, :])  # (mode, xi)
    norm = 2.0 / j1(lam) ** 2
    coef = norm[None, :] * np.trapezoid(u[:, None, :] * basis[None] * xi, xi, axis=2)
    hbar = _mean_height(h_xi, xi)
    k = _law.mobility(p["c"], p["v_vib"], p["mu"])
    t = ds["time"].values.astype(float)
    rate = (k * hbar / p["r0"] ** 2)[:, None] * lam[None, :] ** 2  # (run, mode), 1/s
    decay = np.exp(-rate[:, None, :] * (t - t[0])[None, :, None])  # (run, time, mode)
    r = ds["r"].values.astype(float)
    xr_out = r[None, :] / p["r0"][:, None]  # (run, r)
    basis_out = j0(lam[None, :, None] * xr_out[:, None, :])  # (run, mode, r)
    h = p["h0"][:, None, None] + np.einsum("rm,rtm,rmx->rtx", coef, decay, basis_out)
    h = np.where(xr_out[:, None, :] <= 1 + 1e-12, h, np.nan)
    # the first slice is the given initial profile (the truncated series differs from it by
    # its Gibbs error at the axis cusp, ~1e-3 of the relief with 200 modes; later slices
    # converge quickly because high modes decay as exp(-λ_k² K h̄ t / r0²))
    first = ds["h"].isel(time=0).values.astype(float)
    h[:, 0] = np.where(np.isfinite(h[:, 0]), first, np.nan)
    # volume: ∫0^r0 J0(λ r/r0) 2π r dr = 2π r0² J1(λ)/λ
    weights = 2.0 * np.pi * p["r0"][:, None] ** 2 * (j1(lam) / lam)[None, :]
    volume = np.pi * p["r0"][:, None] ** 2 * p["h0"][:, None] + np.einsum(
        "rm,rtm->rt", coef * weights, decay)
    result = SolverResult(h=h, volume=volume, outflow=volume[:, :1] - volume,
                          regularised_time=np.full(h.shape[0], np.nan),
                          stats={"steps": 0, "rejected": 0})
    tau = xr.Variable(("run",), p["r0"] ** 2 / (lam[0] ** 2 * k * hbar),
                      {"units": "s", "long_name": "closed-form relaxation time"})
    return _as_dataset(ds, h, result, p["c"], dict(
        method="fourier-bessel", accuracy="closed-form", resolution=float("nan"), n=n_modes - 1,
        rtol=float("nan"), atol=float("nan"), dt=float("nan"), delta=float("nan"),
        law="linear diffusion about the mean height", modulated=False,
    ), extra_vars={"relaxation_time": tau}, extra_attrs={"simulation_model": "closed-form"})


def _check_initial(ds: xr.Dataset, p: dict) -> None:
    h_first = ds["h"].isel(time=0).values
    inside = ds["r"].values[None, :] <= p["r0"][:, None] * (1 + 1e-12)
    if np.any(np.isnan(h_first) & inside):
        raise ParameterError("h: the initial profile has NaN samples; fill them first, e.g. "
                             "like = ndt_xr.initial_from(measured)")
