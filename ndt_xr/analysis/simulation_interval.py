"""Uncertainty of the simulation fit: HAC over time, the first profile's noise, numerics.

* **Correlated residuals.**  The per-time scores ``s_i = Σ_r J_ir·Δh_ir`` enter a
  Newey–West sandwich (Bartlett weights, lag ⌊4·(n/100)^(2/9)⌋, Newey & West 1994)
  around (JᵀJ)⁻¹, with the small-sample factor n/(n − p).  The residuals' part along
  the first-profile mode responses is removed first (:func:`without_modes`): the mode
  term below carries it.
* **The first profile.**  Every prediction starts from the measured first profile, so
  its error is shared by all later times and no residual-based estimate sees it.  Its
  low-wavenumber part (the part the relaxation does not smooth away) is propagated
  linearly: companion solves from the profile plus ``MODE_AMPLITUDE_MM`` × each of
  ``INITIAL_MODES`` smooth modes b_k give the responses G_k and the shifts
  δθ_k = (JᵀJ)⁻¹JᵀG_k.  The first profile's error is taken to be like any later
  profile's: its covariance in the mode basis, Σ_a, is that of the whole residual
  profiles e_t of the later times, a_t = Bᵀe_t (:func:`profile_covariance`), and the term
  is Σ_kl δθ_k (Σ_a)_kl δθ_lᵀ.  This is the expectation of resampling a whole residual
  profile as the first profile's error, linearised: a smooth error on every profile (a
  profiler's baseline wander) enters at its real size and spatial correlation, and white
  noise of variance σ² gives Σ_a = σ²·I, the white-noise term σ²·Σ_k δθ_k δθ_kᵀ.
* **A gain error.**  One more companion, from the first profile and h0 times
  1 + ``GAIN_STEP``, gives the linearised refit of the heights times 1 + ``GAIN_STEP``
  and so ``c_gain_sensitivity`` = d ln c / d ln(height scale), which the model check
  reports (:mod:`ndt_xr.analysis.model_check`).
* **Numerics.**  A refit on the unperturbed companion (the ``"fast"`` preset) gives
  c_fast; ``NUMERICAL_FRACTION``·|c − c_fast| bounds the numerical error of c, except
  where the noise is so small that the numerics matter: there a finer companion does
  (:func:`refined_bound`, ``REFINE_FACTOR``).

The 95 % interval: half width = Student t(0.975, n_times − p) × stderr, in quadrature
with the numerical bound.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..physics.pde import ACCURACY_PRESETS, ERROR_SAFETY
from .model_check import GAIN_STEP
from .robust import t_quantile_975
from .time_rescaling import (
    DENSE_FACTOR,
    Spline,
    _normal_solve,
    dense_times,
    fit_linearised,
    mode_responses,
    solve_batch,
)

#: Smooth perturbation modes of the initial profile propagated into the interval, their
#: amplitude [mm], and the accuracy preset of those companion solves.
INITIAL_MODES = 3
MODE_AMPLITUDE_MM = 0.05
COMPANION_ACCURACY = "fast"
#: The numerical bound |c_default − c_fast| / 2: with the fast setting's error at least
#: three times the default's (half the nodes, second order; tolerances ×100), the
#: default's error is at most half the difference (cf. ``pde.ERROR_SAFETY``).
NUMERICAL_FRACTION = 0.5
#: That holds on most runs, not all (errors of the same sign: on a noise-free slow run
#: the fast error was half the default's, and the time interpolation adds an error the
#: fast companion shares).  The error of c scales with the preset's relative tolerance:
#: on the coverage study's noise-free cells it was at most 1.2·rtol·c (6e-5·c at the
#: default preset, rtol 5e-5 with the error relative to the relief; 2.5·rtol·c = 5e-5·c
#: at the former rtol 2e-5 relative to h).  Where the statistical half width is below
#: ``REFINE_FACTOR``·rtol·c (2e-4·c, as before the preset changed), the numerics may be
#: a third of it or more, and a finer companion bounds them instead
#: (:func:`refined_bound`); elsewhere (noisy data) the coarse bound stays.
REFINE_FACTOR = 4.0


def cosine_modes(r: NDArray, r0: float, m: int) -> NDArray:
    """Return ``m`` smooth modes (m, r), orthonormal over the samples inside the disk.

    ``cos((k − ½)·π·r/r0)``, k = 1..m: flat at the axis and zero at the edge, where the
    solver holds h = h0; the low-wavenumber part of white noise, which the relaxation
    does not smooth away quickly.
    """
    inside = r < r0 * (1 - 1e-12)
    basis = np.zeros((r.size, m))
    k = np.arange(1, m + 1)
    basis[inside] = np.cos((k[None, :] - 0.5) * np.pi * r[inside, None] / r0)
    q, _ = np.linalg.qr(basis[inside])
    out = np.zeros((m, r.size))
    out[:, inside] = q.T
    return out


def profile_covariance(res: NDArray, mask: NDArray, basis: NDArray,
                       dof_factor: NDArray) -> NDArray:
    """Covariance (run, mode, mode) of whole residual profiles in the mode basis [mm²].

    ``res`` (run, time, r) are the residuals, ``mask`` where samples exist, ``basis``
    (mode, r) orthonormal over the samples inside the disk (:func:`cosine_modes`).  The
    profiles after the first (the first is the initial condition: its residual is zero)
    are projected, a_t = Bᵀe_t, with missing samples as zeros and the projection scaled
    by (samples inside)/(samples seen) at that time; the result is the mean of a_t a_tᵀ
    over the times seen, times ``dof_factor`` (run,): the residuals' lost degrees of
    freedom, n/(n − p).  Uncentred: a mean error pattern shared by the profiles counts.
    """
    later = mask.copy()
    later[:, 0] = False
    inside = basis.any(axis=0)
    seen = later[:, :, inside].sum(axis=2)
    scale = np.where(seen > 0, inside.sum() / np.maximum(seen, 1), 0.0)
    a = np.einsum("ntr,mr->ntm", np.where(later, res, 0.0), basis) * scale[..., None]
    times = np.maximum((seen > 0).sum(axis=1), 1)
    return np.einsum("ntm,ntl->nml", a, a) * (dof_factor / times)[:, None, None]


def newey_west(scores: NDArray, lag: int) -> NDArray:
    """HAC "meat" Σ_l w_l Σ_i (s_i s_{i+l}ᵀ + s_{i+l} s_iᵀ), Bartlett weights 1 − l/(L+1).

    ``scores`` (run, param, time) → (run, param, param).
    """
    meat = np.einsum("npt,nqt->npq", scores, scores)
    for lag_k in range(1, lag + 1):
        cross = np.einsum("npt,nqt->npq", scores[..., lag_k:], scores[..., :-lag_k])
        meat = meat + (1.0 - lag_k / (lag + 1.0)) * (cross + np.swapaxes(cross, 1, 2))
    return meat


def default_lag(n_time: int) -> int:
    """Newey & West (1994)'s rule of thumb for the Bartlett bandwidth, ⌊4·(n/100)^(2/9)⌋."""
    return int(np.floor(4.0 * (max(n_time, 1) / 100.0) ** (2.0 / 9.0)))


def _gradient(state: dict, free: tuple[str, ...]) -> NDArray:
    """dc/dθ for θ = (α, free...): c = α·K_sim·μ²/v_vib, μ moved at fixed K."""
    c, alpha = state["c"], state["alpha"]
    cols = [c / alpha]
    for name in free:
        cols.append(2.0 * c / state["mu"] if name == "mu" else np.zeros_like(c))
    return np.stack(cols, axis=1)


def _initial_term(state, h_obs, h_init, params, free, t, td, mask, modes, inv):
    """Responses of the fit to the first profile's smooth modes and to a gain error, and
    the fast refit.

    Companion solves (``COMPANION_ACCURACY``) from the first profile, from it plus
    ``MODE_AMPLITUDE_MM`` × each smooth mode (:func:`cosine_modes`), and from it and h0
    times 1 + ``GAIN_STEP`` give the responses G_k of the model (linear in time: enough
    for a variance), the shifts δθ_k = (JᵀJ)⁻¹JᵀG_k and the linearised refit of the
    heights times 1 + ``GAIN_STEP``, δθ_gain = (JᵀJ)⁻¹Jᵀ(ε·h − G_gain) (Jᵀ of the
    residuals is zero at the fit).  The refit on the unperturbed fast solve gives c_fast.
    Returns (δθ (run, mode, p), G (run, mode, time, r) zero outside ``mask``, α_fast,
    dθ_fast, δθ_gain (run, p), number of companion solves).
    """
    n = h_init.shape[0]
    basis = (cosine_modes(params["r"], params["r0"], modes) if modes
             else np.zeros((0, params["r"].size)))
    scaled = 1.0 + GAIN_STEP
    inits = ([h_init] + [h_init + MODE_AMPLITUDE_MM * b[None, :] for b in basis]
             + [scaled * h_init])
    k = len(inits)
    h0 = np.concatenate([np.tile(state["h0_solved"], k - 1), scaled * state["h0_solved"]])
    batch = dict(c=np.tile(state["c_sim"], k), mu=np.tile(state["mu_solved"], k), h0=h0,
                 amplitude=np.tile(params["amplitude"], k),
                 frequency=np.tile(params["frequency"], k), r0=params["r0"])
    # the companions only need the measured times (their responses are interpolated
    # linearly, and c_fast only bounds the numerics), unless free parameters' columns,
    # which live on the dense knots, join the refit
    knots = td if free else t
    solved = solve_batch(np.concatenate(inits), params["r"], knots, batch,
                         COMPANION_ACCURACY)
    fast = Spline(knots, solved[:n])
    # from the default optimum, two Gauss–Newton steps reach the fast one (they differ
    # by the numerical error only)
    alpha_f, dtheta_f, _, _ = fit_linearised(fast, state["diffs"], h_obs, t, mask,
                                             state["alpha"], iterations=2)
    x = np.ascontiguousarray(state["alpha"][:, None] * t[None, :])
    mask = np.ascontiguousarray(mask)
    g = mode_responses(knots, np.ascontiguousarray(solved), n, MODE_AMPLITUDE_MM, x, mask)
    g, g_gain = g[:, :-1], g[:, -1] * MODE_AMPLITUDE_MM
    jac = state["jac"]
    shift = np.einsum("npq,nmq->nmp", inv, np.einsum("nptr,nmtr->nmp", jac, g))
    data = np.where(mask, h_obs, 0.0)
    gain = np.einsum("npq,nq->np", inv,
                     np.einsum("nptr,ntr->np", jac, GAIN_STEP * data - g_gain))
    return shift, g, alpha_f, dtheta_f, gain, k


def without_modes(res: NDArray, jac: NDArray, g: NDArray, shift: NDArray) -> NDArray:
    """Residuals less their least-squares part along the mode responses.

    The realised noise of the first profile leaves a pattern Σ_k a_k·G_k in the
    residuals of every later time (persistent on slow runs).  The HAC sandwich would
    count it as correlated noise, on top of the mode term that already carries it; so
    it is removed first, along G_k orthogonalised against the Jacobian (the residuals
    of the fit augmented by the mode amplitudes).  ``g`` (run, mode, time, r), ``shift``
    = δθ (run, mode, p).
    """
    gp = g - np.einsum("nmp,nptr->nmtr", shift, jac)
    gram = np.einsum("nmtr,nltr->nml", gp, gp)
    ridge = 1e-12 * np.trace(gram, axis1=1, axis2=2)[:, None, None] + 1e-300
    coef = np.linalg.solve(gram + ridge * np.eye(gram.shape[1]),
                           np.einsum("nmtr,ntr->nm", gp, res)[..., None])[..., 0]
    return res - np.einsum("nm,nmtr->ntr", coef, gp)


def refined_bound(state, sel, h_obs, h_init, params, free, t, td, mask) -> NDArray:
    """``ERROR_SAFETY``·|c − c_fine| for the runs ``sel``, from a finer companion solve.

    The fine companion follows the simulator's own error estimate (``simulate(...,
    error_estimate=True)``): half the node spacing and a tenth of the tolerances of the
    main solves' preset, and twice the dense output times (the cubic Hermite
    interpolation in time, third order here, is then ~8× more accurate: on a noise-free
    fast run it was the largest error, 3e-6·c); its error is at most a third of theirs,
    so ``ERROR_SAFETY`` (= 2, :data:`ndt_xr.physics.pde.ERROR_SAFETY`) × the difference
    bounds their error.
    """
    preset = ACCURACY_PRESETS[state["accuracy"]]
    batch = dict(c=state["c_sim"][sel], mu=state["mu_solved"][sel],
                 h0=state["h0_solved"][sel], amplitude=params["amplitude"][sel],
                 frequency=params["frequency"][sel], r0=params["r0"])
    fine = dense_times(t, 2 * DENSE_FACTOR)
    solved = solve_batch(h_init[sel], params["r"], fine, batch, state["accuracy"],
                         resolution=preset.resolution / 2, rtol=preset.rtol / 10,
                         atol=preset.atol / 10)
    at = np.broadcast_to(fine, (sel.size, fine.size))
    diffs = [Spline(fine, Spline(td, d.values[sel])(at)[0]) for d in state["diffs"]]
    alpha, dtheta, _, _ = fit_linearised(Spline(fine, solved), diffs, h_obs[sel], t,
                                         mask[sel], state["alpha"][sel], iterations=2)
    sub = {k: state[k][sel] for k in ("c_sim", "mu_solved", "v_vib")}
    c_main = _c_of(sub, state["alpha"][sel], state["dtheta"][sel], free)
    return ERROR_SAFETY * np.abs(c_main - _c_of(sub, alpha, dtheta, free))


def _c_of(state: dict, alpha: NDArray, dtheta: NDArray, free: tuple[str, ...]) -> NDArray:
    """c of a solution (α, dθ) of the last solve."""
    mu = state["mu_solved"]
    if "mu" in free:
        mu = mu + dtheta[:, free.index("mu")]
    k_sim = state["c_sim"] * state["v_vib"] / state["mu_solved"] ** 2
    return alpha * k_sim * mu**2 / state["v_vib"]


def uncertainty(state, h_obs, h_init, params, free, t, td, mask, modes, lag):
    """Per-run standard errors and the 95 % interval of c (see :func:`fit_block`)."""
    jac, res = state["jac"], state["res"]
    p = jac.shape[1]
    n_used = mask.sum(axis=(1, 2))
    n_times = mask.any(axis=2).sum(axis=1)
    _, inv = _normal_solve(jac, res)
    grad = _gradient(state, free)
    out = {"n_simulations": np.full(n_used.shape, state["n_sim"])}
    clean, n_par = res, p
    shift, g, alpha_f, dtheta_f, gain, k = _initial_term(state, h_obs, h_init, params, free,
                                                         t, td, mask, modes, inv)
    out["n_simulations"] += k
    with np.errstate(invalid="ignore", divide="ignore"):
        out["c_gain_sensitivity"] = (np.einsum("np,np->n", grad, gain)
                                     / (state["c"] * GAIN_STEP))
    if modes > 0:
        clean, n_par = without_modes(res, jac, g, shift), p + modes
    with np.errstate(invalid="ignore", divide="ignore"):
        sig2_raw = np.sum(res**2, axis=(1, 2)) / (n_used - p)
        small = (n_times / np.maximum(n_times - p, 1))[:, None, None]
    scores = np.einsum("nptr,ntr->npt", jac, clean)
    cov = inv @ newey_west(scores, lag) @ inv * small
    out["c_stderr"] = np.sqrt(np.einsum("np,npq,nq->n", grad, sig2_raw[:, None, None] * inv,
                                        grad))
    out["c_stderr_noise"] = np.sqrt(np.einsum("np,npq,nq->n", grad, cov, grad))
    out["c_stderr_initial"] = np.full(n_used.shape, np.nan)
    out["c_numerical"] = np.zeros(n_used.shape)
    if modes > 0:
        # the first profile's error, distributed like the later profiles' (whole profiles)
        sigma_a = profile_covariance(clean, mask, cosine_modes(params["r"], params["r0"],
                                                               modes),
                                     n_used / np.maximum(n_used - n_par, 1))
        cov_ic = np.einsum("nkp,nkl,nlq->npq", shift, sigma_a, shift)
        cov = cov + cov_ic
        out["c_stderr_initial"] = np.sqrt(np.einsum("np,npq,nq->n", grad, cov_ic, grad))
        c_last = _c_of(state, state["alpha"], state["dtheta"], free)
        out["c_numerical"] = NUMERICAL_FRACTION * np.abs(
            c_last - _c_of(state, alpha_f, dtheta_f, free))
    se = np.sqrt(np.einsum("np,npq,nq->n", grad, cov, grad))
    out["c_stderr_robust"] = se
    stat = t_quantile_975(np.maximum(n_times - p, 1)) * se
    # where the numerics are not negligible next to the noise (noise-free data), the
    # coarse bound is replaced by one from a finer solve
    scale = REFINE_FACTOR * ACCURACY_PRESETS[state["accuracy"]].rtol * np.abs(state["c"])
    refine = np.flatnonzero((modes > 0) & (stat < scale))
    if refine.size:
        out["c_numerical"][refine] = refined_bound(state, refine, h_obs, h_init, params,
                                                   free, t, td, mask)
        out["n_simulations"][refine] += 1
    # the numerical bound joins the statistical half width in quadrature (independent)
    half = np.hypot(stat, out["c_numerical"])
    out["c_ci_low"], out["c_ci_high"] = state["c"] - half, state["c"] + half
    for j, name in enumerate(free):
        out[f"{name}_stderr"] = np.sqrt(cov[:, 1 + j, 1 + j])
    with np.errstate(invalid="ignore", divide="ignore"):
        out["residual_rms"] = np.sqrt(np.sum(res**2, axis=(1, 2)) / n_used)
    out["n_points"] = n_used
    return out
