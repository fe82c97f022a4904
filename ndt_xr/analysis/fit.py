"""The fit of the relaxation efficiency c to q/h against the slope (the paper's method).
"""


from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import xarray as xr

from ..choices import DEFAULT_FIT_METHOD
from ..choices import FIT_METHODS as METHODS
from ..data.io import require_runs
from ..data.schema import canonical, mark_canonical
from ..errors import NDTWarning, ParameterError, ProfileSchemaError
from ..physics.law import phi
from ..physics.preflight import check_number
from ..physics.regime import regime_messages, warn_regime
from .conditions import conditions, overall
from .freemu import _fit_free_mu
from .kinematics import DEFAULT_WINDOW, kinematics, kinematics_canonical, with_attrs
from .model_check import GAIN_STEP, misfit_counts, model_check, warn_misfit
from .qhbias import DEFAULT_REPLICATES, check_replicates
from .qhbias import qh_bootstrap as bootstrap
from .robust import QH_INTERVAL, qh_interval
from .simulation_fit import profiles_only, with_simulation_fit

#: What :func:`analyze` returns only with ``details=True``: the intermediate and
#: alternative estimates of c and the model check's diagnostics.  The default output
#: keeps, per level, the estimate, its 95 % interval, its standard error, the misfit
#: flag and the method (attributes); docs/inference.md says what each variable is.
DETAILS = (
    # per run: the classical standard error, the jackknife and the bootstrap's parts
    "c_stderr", "c_paper", "c_stderr_jackknife", "c_ci_low_jackknife", "c_ci_high_jackknife",
    "c_bias_estimate", "c_numerical_bootstrap", "sigma_bootstrap", "n_bootstrap",
    "n_bins", "sum_wvg", "sum_wgg", "sum_wvv",
    # per run, method="simulation": the parts of its standard error, and the q/h fit
    "c_stderr_noise", "c_stderr_initial", "c_numerical", "residual_rms", "n_simulations",
    "c_qh", "c_qh_paper", "c_qh_stderr_robust", "c_qh_ci_low", "c_qh_ci_high", "c_qh_bias_estimate",
    "c_qh_ci_low_jackknife", "c_qh_ci_high_jackknife", "c_qh_stderr_jackknife",
    "c_qh_numerical_bootstrap", "qh_sigma_bootstrap", "qh_n_bootstrap",
    # per run: the model check's diagnostics (model_misfit itself is always there)
    "fit_sigma", "fit_chi", "fit_rho_r", "fit_rho_t", "fit_rel_stderr", "fit_signal",
    "c_check", "fit_n",
    # per condition: other summaries of the repeats
    "c_sem", "c_pooled", "c_pooled_stderr", "c_mean_numerical",
)

#: Explicit merge arguments: xarray's defaults are changing (no FutureWarning, same result).
_MERGE = {"compat": "no_conflicts", "join": "outer"}

#: An eager campaign whose heights exceed this many bytes is analysed in blocks of runs of
#: at most this size (64 runs of the bundled campaign's 65 kB), through the same code as a
#: campaign chunked along ``run`` and computed block after block (dask's synchronous
#: scheduler): the analysis's temporaries, ~25× a run's heights while its solves and fits
#: run, then exist for one block at a time.  Measured on 2,000 such runs (131 MB): peak
#: memory 26.5× the data in one block, 3.0× in blocks of 64 runs (4.8× in blocks of 128),
#: at 1.1× the wall time; the results are identical (the analysis is invariant to chunks).
EAGER_BLOCK_BYTES = 4 * 2**20

# --------------------------------------------------------------------------- fits


def _check_method(method: str, free_h0: bool, s_jam: float | None = None) -> None:
    if method not in METHODS:
        raise ParameterError(f"method: {method!r} is not one of {METHODS}")
    if s_jam is not None and method != "qh":
        raise ParameterError(f"s_jam={s_jam!r} excludes slopes from the q/h fit only; with "
                             f"method={method!r} it would not change c: pass method='qh'",
                             parameter="s_jam")
    if free_h0 and method != "simulation":
        raise ParameterError("free_h0: the edge height can only be fitted with "
                             "method='simulation' (CLI: --method simulation)")


def _design(kin: xr.Dataset, s_jam: float | None):
    """Return (finite, steep, used) masks of the fit samples (for the free-mu fit)."""
    v, s, mu = kin["velocity"], kin["slope"], kin["mu"]
    finite = np.isfinite(v) & np.isfinite(s)
    steep = finite & (s >= mu)
    jam = (finite & ~steep & (s < s_jam)) if s_jam else xr.zeros_like(finite, dtype=bool)
    return finite, steep, finite & ~steep & ~jam


def _obs_dims(da: xr.DataArray) -> list[str]:
    return [d for d in da.dims if d != "run"]


def _as_kinematics(ds: xr.Dataset, points, window, bins, flux_method="paper") -> xr.Dataset:
    if "velocity" in ds.variables and "slope" in ds.variables:
        return ds
    return kinematics(ds, points, window, bins, flux_method=flux_method)


def fit_c(ds: xr.Dataset, points: Sequence[float] | None = None,
          window: float = DEFAULT_WINDOW, bins=None, *, s_jam: float | None = None,
          weights: xr.DataArray | None = None, free_mu: bool = False,
          flux_method: str = "paper", method: str = "qh", free_h0: bool = False,
          **simulation_options) -> xr.Dataset:
    """Fit the relaxation efficiency c per run (μ fixed at each run's ``mu``).

    ``method="simulation"`` fits the whole profile h(r, t) instead (see
    :func:`ndt_xr.analysis.simulation_fit.fit_simulation`, which takes ``free_mu``, ``free_h0``
    and ``simulation_options``; ``ds`` must then be a profiles dataset).  The default
    ``method="qh"`` is the paper's route described here.

    The NDT law ``v = c·(v_vib/μ²)·S/(1 − (S/μ)²)`` is linear in c, so
    ``c = Σ w·v·g / Σ w·g²`` with ``g = (v_vib/μ²)·φ(S)`` (bare law), vectorised over runs.

    Parameters
    ----------
    ds : xarray.Dataset
        A profiles dataset, or the output of :func:`kinematics`.
    points, window, bins
        As in :func:`kinematics` (ignored for a kinematics dataset).
    s_jam : float, optional
        Jamming slope: points with S < s_jam are left out (and counted).
    weights : xarray.DataArray, optional
        Non-negative weights broadcastable to (run, bin, point); default 1.
    free_mu : bool, default False
        Also fit μ (nonlinear least squares): adds ``c_free``, ``mu_free`` and
        ``covariance_free``.
    flux_method : {"paper", "net"}
        See :func:`flux`.

    Returns
    -------
    xarray.Dataset
        Per run: ``c`` [1], ``c_stderr`` [1] (classical), ``c_stderr_robust``,
        ``c_ci_low``, ``c_ci_high`` (jackknife over time bins, :mod:`ndt_xr.analysis.robust`),
        ``n_bins``, ``n_points``, ``n_excluded_steep``, ``n_excluded_nonfinite``,
        ``n_excluded_jammed``, and the sums ``sum_wvg``, ``sum_wgg``, ``sum_wvv`` used by
        the pooled per-condition fit.

    See Also
    --------
    analyze : The fit with the per-condition and overall summaries.
    kinematics : The samples the fit uses.
    fit_s_jam : The jamming slope, by fitting simulations.

    Examples
    --------
    >>> import ndt_xr
    >>> sim = ndt_xr.simulate(ndt_xr.paper_pile(t_end=2.0), c=0.068)
    >>> fit = ndt_xr.fit_c(sim)
    >>> round(float(fit.c[0]), 3), fit.c.attrs["units"]
    (0.068, '1')
    """
    if not isinstance(ds, xr.Dataset):
        raise ProfileSchemaError(f"fit_c: ds is a {type(ds).__name__}; give a profiles or "
                                 "kinematics xarray.Dataset", parameter="ds")
    require_runs(ds, "fit_c")
    _check_method(method, free_h0)
    if method == "simulation":  # the q/h fit gives the starting values
        c = canonical(profiles_only(ds))
        qh = fit_c(kinematics_canonical(c, points, window, bins, flux_method), s_jam=s_jam)
        return with_simulation_fit(c, qh, free_mu=free_mu, free_h0=free_h0,
                                   **simulation_options)
    kin = _as_kinematics(ds, points, window, bins, flux_method)
    _check_s_jam(s_jam, kin["mu"].values)
    warn_regime(regime_messages(kin))  # RegimeWarning per run outside the regime
    dims = _obs_dims(kin["velocity"])
    inputs = [kin["velocity"], kin["slope"], kin["mu"], kin["v_vib"]]
    core = [dims, dims, [], []]
    if weights is not None:
        inputs.append(xr.broadcast(weights, kin["velocity"])[0])
        core.append(dims)
    c, se, n, n_steep, n_nonfinite, n_jam, svg, sgg, svv = xr.apply_ufunc(
        _fit_kernel, *inputs,
        input_core_dims=core, output_core_dims=[[]] * 9,
        kwargs={"ncore": len(dims), "s_jam": float(s_jam or 0.0)},
        dask="parallelized", output_dtypes=[float, float, int, int, int, int, float, float, float],
    )
    index = xr.DataArray(np.arange(kin.sizes["run"]), dims="run")
    c = xr.apply_ufunc(_refuse_unusable, c, n, n_steep, n_nonfinite, n_jam, index,
                       kwargs={"labels": kin["run"].values}, dask="parallelized",
                       output_dtypes=[float])
    out = xr.Dataset({
        "c": with_attrs(c, "c", "1", "relaxation efficiency c (NDT fit, mu fixed)"),
        "c_stderr": with_attrs(se, "c_stderr", "1", "classical standard error of c "
                               "(independent samples; understates, see c_stderr_robust)"),
        "n_points": with_attrs(n, "n_points", "1",
                               "number of (bin, point) samples used in the fit"),
        "n_excluded_steep": with_attrs(n_steep, "n_excluded_steep", "1",
                                 "samples excluded because slope >= mu"),
        "n_excluded_nonfinite": with_attrs(n_nonfinite,
                                     "n_excluded_nonfinite", "1",
                                     "samples excluded because velocity or slope is not finite"),
        "n_excluded_jammed": with_attrs(n_jam, "n_excluded_jammed", "1",
                                  "samples excluded because slope < jamming slope"),
        "sum_wvg": with_attrs(svg, "sum_wvg", "mm2 s-2", "fit sum of w*v*g"),
        "sum_wgg": with_attrs(sgg, "sum_wgg", "mm2 s-2", "fit sum of w*g*g"),
        "sum_wvv": with_attrs(svv, "sum_wvv", "mm2 s-2", "fit sum of w*v*v"),
    })
    out = out.merge(qh_interval(kin, out["c"], s_jam=s_jam, weights=weights), **_MERGE)
    out["c"].attrs["interval"] = QH_INTERVAL
    out.attrs = {"mu": "fixed at each run's mu", "law": "bare NDT (delta = 0)",
                 "s_jam": float(s_jam or 0.0), "method": "qh", "interval": QH_INTERVAL}
    if free_mu:
        _, _, used = _design(kin, s_jam)
        w = used.astype(float) if weights is None else (weights * used).fillna(0.0)
        out = out.merge(_fit_free_mu(kin, c, w, used, dims), **_MERGE)
    return out


def _c_values(kin: xr.Dataset, s_jam: float | None) -> np.ndarray:
    """The q/h c per run of an eager kinematics dataset, as :func:`fit_c` computes it but
    without its interval, warnings or refusal: NaN where a run has no usable sample (for
    the bootstrap replicates of :mod:`ndt_xr.analysis.qhbias`)."""
    v = kin["velocity"].transpose("run", ...)
    s = kin["slope"].transpose(*v.dims)
    return _fit_kernel(v.values, s.values, kin["mu"].values, kin["v_vib"].values,
                       ncore=v.ndim - 1, s_jam=float(s_jam or 0.0))[0]


def _check_s_jam(s_jam, mu) -> None:
    """Refuse a jamming slope that is negative, NaN or ≥ some run's μ (nothing to fit)."""
    if s_jam is None:
        return
    value = check_number(s_jam, "s_jam") if isinstance(s_jam, str | bytes | list | tuple | dict) \
        or not hasattr(s_jam, "__float__") else float(s_jam)
    low = float(np.min(mu)) if np.size(mu) else np.inf
    if not 0.0 <= value < low:
        raise ParameterError(
            f"s_jam = {value:g}: the jamming slope must satisfy 0 <= s_jam < mu (smallest "
            f"mu here {low:.3g}); slopes below s_jam are left out of the fit, so s_jam >= mu "
            "leaves nothing to fit")


def _refuse_unusable(c, n, n_steep, n_nonfinite, n_jam, index, *, labels):
    """Return ``c``; raise for runs with no usable fit sample, naming them and why.

    Runs inside dask tasks too, so a lazily opened campaign raises when computed.
    """
    bad = np.asarray(n) == 0
    if not bad.any():
        return c
    reasons = []
    for k in np.flatnonzero(bad):
        why = ("no finite velocity and slope at the analysis points (h is NaN there)"
               if n_steep[k] == 0 and n_jam[k] == 0 else
               f"{n_steep[k]} sample(s) at slope >= mu, {n_jam[k]} below s_jam, "
               f"{n_nonfinite[k]} non-finite")
        reasons.append(f"run {labels[index[k]]}: {why}")
    raise ProfileSchemaError(
        f"h: no usable sample to fit c for {len(reasons)} run(s) ({'; '.join(reasons[:5])}"
        f"{'; ...' if len(reasons) > 5 else ''}); drop those runs with "
        "ds.drop_sel(run=[...]) or choose points/bins where h is measured")


def _fit_kernel(v, s, mu, vv, w=None, *, ncore: int, s_jam: float):
    """Closed-form fit of c per run.  v, s (w): (..., *obs); mu, vv: (...)."""
    lead = v.shape[: v.ndim - ncore]
    v = v.reshape(*lead, -1)
    s = s.reshape(*lead, -1)
    mu_b, vv_b = mu[..., None], vv[..., None]
    finite = np.isfinite(v) & np.isfinite(s)
    steep = finite & (s >= mu_b)
    jam = finite & ~steep & (s < s_jam) if s_jam > 0 else np.zeros_like(finite)
    used = finite & ~steep & ~jam
    if w is None:
        ww = used.astype(float)
    else:
        w = w.reshape(*lead, -1)
        ww = np.where(used & np.isfinite(w), w, 0.0)
    g = np.where(used, vv_b / mu_b**2 * phi(np.where(used, s, 0.0), mu_b, delta=0.0), 0.0)
    vz = np.where(used, v, 0.0)
    svg = np.sum(ww * vz * g, -1)
    sgg = np.sum(ww * g * g, -1)
    svv = np.sum(ww * vz * vz, -1)
    n = used.sum(-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = svg / sgg
        ssr = np.sum(ww * (vz - c[..., None] * g) ** 2, -1)
        se = np.sqrt(ssr / ((n - 1) * sgg))
    c = np.where(n >= 1, c, np.nan)
    se = np.where(n >= 2, se, np.nan)
    return (c, se, n, steep.sum(-1), (~finite).sum(-1), jam.sum(-1), svg, sgg, svv)


def by_condition(ds: xr.Dataset, points: Sequence[float] | None = None,
                 window: float = DEFAULT_WINDOW, bins=None, *,
                 s_jam: float | None = None, flux_method: str = "paper") -> xr.Dataset:
    """Return the per-condition summary of c (see :func:`ndt_xr.analysis.conditions.conditions`).

    ``ds`` is a profiles dataset, a kinematics dataset or a :func:`fit_c` result merged
    with run parameters.
    """
    if "sum_wvg" in ds.variables and "c" in ds.variables:
        return conditions(ds)
    kin = _as_kinematics(ds, points, window, bins, flux_method)
    return conditions(kin.merge(fit_c(kin, s_jam=s_jam), **_MERGE))


def analyze(ds: xr.Dataset, points: Sequence[float] | None = None,
            window: float = DEFAULT_WINDOW, bins=None, *, s_jam: float | None = None,
            free_mu: bool = False, flux_method: str = "paper",
            method: str = DEFAULT_FIT_METHOD, free_h0: bool = False,
            qh_bootstrap: int | None = None,
            details: bool = False, **simulation_options) -> xr.Dataset:
    """Return the whole analysis of a profiles dataset as one Dataset.

    With ``method="simulation"`` the per-run ``c`` (and everything derived from it) is
    the simulation fit, and the q/h fit is kept as ``c_qh``, ``c_qh_stderr_robust``,
    ``c_qh_ci_low``, ``c_qh_ci_high`` (it also gives the starting values).

    Contents: the kinematics (``q``, ``slope``, ``height``, ``velocity``; dims
    (run, bin, point)), the per-run fit (:func:`fit_c`), run parameters (``v_vib``,
    ``gamma``, ``mu``, ...), ``n_samples`` (finite h samples per run), the
    per-condition summary (:func:`ndt_xr.analysis.conditions.conditions`, dim ``condition``) and
    the overall ``c_mean``, ``c_std``, ``n_runs``.  Lazy on dask input.

    Parameters
    ----------
    ds : xarray.Dataset
        A profiles dataset (eager or dask-chunked along ``run``).
    points, window, bins
        Analysis points r′ [mm], slope window [mm] and time bins [s], as in
        :func:`kinematics`.
    s_jam, free_mu, flux_method
        As in :func:`fit_c`.
    method : {"simulation", "qh"}, default "simulation"
        The fit of c (:data:`ndt_xr.choices.DEFAULT_FIT_METHOD`): ``"simulation"``, least
        squares of the simulated h(r, t) against the data, whose intervals meet the
        coverage targets at every level of the study (docs/inference.md); ``"qh"``, the
        paper's q/h against the slope (what the paper's figures use).
    qh_bootstrap : int, optional
        Default: 20 (:data:`~ndt_xr.analysis.qhbias.DEFAULT_REPLICATES`) with
        ``method="qh"``, 0 with ``method="simulation"`` (there the q/h fit only starts the
        simulation fit and is kept among the details).
        Replicates B of the q/h interval: the bias-corrected parametric bootstrap of
        :mod:`ndt_xr.analysis.qhbias` (two solves and B + 2 q/h analyses per run; ``c``
        is then the bias-corrected centre of that interval, the paper's uncorrected c
        kept as ``c_paper``; adds ``c_bias_estimate``, keeps the jackknife as
        ``c_ci_low_jackknife``, ...; with ``method="simulation"`` all as ``c_qh_*``).
        Its 95 % coverage is measured per cell in the coverage study
        (docs/inference.md).  0: the
        delete-one-bin jackknife alone (about a tenth of the cost), which covers the noise
        but not the method's bias.
    details : bool, default False
        Also return the intermediate and alternative estimates of c (:data:`DETAILS`:
        the classical and jackknife standard errors, the bootstrap's bias estimate, the
        simulation fit's parts, the q/h fit under ``method="simulation"``, the model
        check's diagnostics, the pooled and SEM summaries of a condition).  By default
        each level carries only what to quote (docs/inference.md, "What to quote").

    Returns
    -------
    xarray.Dataset
        ``q`` [mm²/s], ``slope`` [1], ``height`` [mm], ``velocity`` [mm/s] (run, bin,
        point); per run ``c``, its 95 % interval ``c_ci_low``/``c_ci_high`` and standard
        error ``c_stderr_robust`` [1] (method and interval in the attributes of ``c``),
        ``model_misfit`` (the model check's flag; a
        :class:`~ndt_xr.errors.ModelMisfitWarning` names flagged runs of an eager
        analysis), ``c_gain_sensitivity`` (d ln c / d ln(height scale)); ``v_vib``
        [mm/s], ``gamma`` [1]; per condition ``c_mean`` (the mean of its repeats' c) with
        its 95 % interval ``c_mean_ci_low``/``c_mean_ci_high``, ``c_mean_stderr``,
        ``c_std`` [1], ``n_misfit`` (flagged runs); ``overall_c_mean`` (the mean over
        conditions) with its 95 % interval ``overall_c_ci_low``/``overall_c_ci_high``,
        ``overall_c_stderr``, ``overall_c_std`` [1], ``overall_n_misfit``
        (docs/inference.md defines the three levels' estimands).  With ``details=True``
        also :data:`DETAILS`.

    See Also
    --------
    fit_c : The per-run fit alone.
    kinematics : Flux, slope, height and velocity alone.
    xarray.Dataset.ndt.analyze : The same as ``ds.ndt.analyze()``.

    Examples
    --------
    >>> import ndt_xr
    >>> sim = ndt_xr.simulate(ndt_xr.paper_pile(t_end=2.0), c=0.068)
    >>> res = ndt_xr.analyze(sim)
    >>> round(float(res.c[0]), 3), res.q.attrs["units"]        # the c it was simulated with
    (0.068, 'mm2 s-1')
    >>> bool(res.model_misfit[0])                                 # the model describes it
    False
    """
    c = canonical(ds)
    require_runs(c, "analyze")
    _check_method(method, free_h0, s_jam)
    if qh_bootstrap is None:
        qh_bootstrap = DEFAULT_REPLICATES if method == "qh" else 0
    qh_bootstrap = check_replicates(qh_bootstrap, c)
    block = _eager_block(c)
    if block:  # a large eager campaign: one block of runs at a time (EAGER_BLOCK_BYTES)
        # the blocks hold c's validated values: registered, not validated a second time
        out = analyze(mark_canonical(c.chunk({"run": block})), points, window, bins, s_jam=s_jam,
                      free_mu=free_mu, flux_method=flux_method, method=method,
                      free_h0=free_h0, qh_bootstrap=qh_bootstrap, details=True,
                      **simulation_options).compute(scheduler="synchronous")
        warn_misfit(out)
        return out if details else without_details(out)
    kin = kinematics_canonical(c, points, window, bins, flux_method)
    fit = fit_c(kin, s_jam=s_jam, free_mu=free_mu and method == "qh")
    if qh_bootstrap:
        fit = bootstrap(c, fit, qh_bootstrap, _c_values, points=points, window=window,
                        bins=bins, flux_method=flux_method, s_jam=s_jam)
    if method == "simulation":  # the model check comes with it, from the same fit
        fit = with_simulation_fit(c, fit, free_mu=free_mu, free_h0=free_h0,
                                  **simulation_options)
    else:  # the q/h c's own response to a gain error: the q/h fit of the scaled heights
        scaled = c.copy()
        scaled["h"] = c["h"] * (1.0 + GAIN_STEP)
        with warnings.catch_warnings():  # the data's own runs have warned already
            warnings.simplefilter("ignore", NDTWarning)
            c_scaled = fit_c(kinematics_canonical(scaled, points, window, bins, flux_method),
                             s_jam=s_jam)["c"]
        # the same estimator on both sides: the paper's q/h c (before the bootstrap's
        # bias correction, which moves c by a factor, not its response to a scale)
        c_same = fit["c_paper"] if "c_paper" in fit else fit["c"]
        check = model_check(c, fit["c"],
                            gain_sensitivity_of=(c_scaled / c_same - 1.0) / GAIN_STEP)
        fit = fit.merge(check, **_MERGE)
    out = kin.merge(fit, **_MERGE)
    out["n_samples"] = with_attrs(c["h"].count(("time", "r")), "n_samples", "1",
                            "number of finite height samples of the run")
    out = out.merge(conditions(out), **_MERGE)
    out = out.merge(overall(out), **_MERGE)
    out = out.merge(misfit_counts(out), **_MERGE)
    out.attrs = {**kin.attrs, **fit.attrs, "title": "ndt-xr analysis",
                 "source_schema": c.attrs.get("ndt_xr_schema", "")}
    out["c"].attrs["method"] = out.attrs.get("method", method)
    warn_misfit(out)  # eager results only; a lazy one carries the flag
    return out if details else without_details(out)


def _eager_block(c: xr.Dataset) -> int:
    """Runs per block for an eager campaign larger than :data:`EAGER_BLOCK_BYTES`, else 0."""
    h = c["h"]
    if h.chunks is not None or h.nbytes <= EAGER_BLOCK_BYTES:
        return 0
    per_run = h.nbytes / c.sizes["run"]
    return max(1, int(EAGER_BLOCK_BYTES // per_run))


def without_details(result: xr.Dataset) -> xr.Dataset:
    """Return an :func:`analyze` result without its :data:`DETAILS` variables."""
    return result.drop_vars([name for name in DETAILS if name in result.variables])


