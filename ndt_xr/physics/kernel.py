"""The compiled simulator kernel: finite volumes, exact Jacobian, Rodas3 steps (numba).

The same conservative finite-volume discretisation as :mod:`ndt_xr.physics.discretisation`
(nodes ``r_j = j·Δr``, arithmetic face mean of the heights, face slope
``S = (h_{j+1} − h_j)/Δr``, volumes ``Δr²/8`` on the axis and ``j·Δr²`` elsewhere), written as
loops that numba compiles, and an adaptive Rosenbrock integrator stepping in compiled code:
Rodas3 (Sandu, Verwer, Blom, Spee, Carmichael & Potra 1997, Atmos. Environ. 31:20,
3459–3472), four stages, third order with an embedded second-order solution, stiffly
accurate and L-stable (γ = 1/2), three evaluations of f and four tridiagonal solves per step:

* each run has its own step-size control (a stiff run does not slow the others); the local
  error is the last stage K4, in the max norm against ``atol + rtol·R`` with ``R`` the
  relief ``max_j |h_j − h0|`` at either end of the step (a tolerance relative to the pile,
  not to the layer it rests on: a thin relief on a thick layer keeps its relative accuracy),
  the next step ``0.8·err^(−1/3)`` times the last (0.2× to 5×); the first step is
  ``0.01·R/‖f‖`` in that norm (after Hairer, Nørsett & Wanner 1993, *Solving ODEs I*,
  §II.4);
* ``W = I − γ·Δt·J`` is tridiagonal and factorised once per step (Thomas algorithm, the
  factors prepared so that each solve is one multiply-add per node and pass; a zero or
  non-finite pivot rejects the step); ``J`` takes φ and φ′ from the evaluation of f at the
  same state, and is kept after a rejected step (the state has not changed);
* output between steps comes from the cubic Hermite interpolant through ``y`` and ``f(y)``
  at both ends of the step (f at the new state is the next step's first stage, so it costs
  nothing); a step with an output time inside it is accepted only if a quarter of its
  trapezoidal defect ``|y_new − y − Δt·(f0 + f1)/2|`` (the cubic minus the quadratic
  through ``y, f0, y_new`` at mid-step, a bound of the interpolation error that also flags
  stiff components decaying within the step) is within the tolerance;
* the outflow ``q' = −2π·F_{N−1/2}`` is integrated as one more component through the same
  stages; ``2π·Σ V_j h_j + q`` is a linear invariant of the augmented system (its gradient
  annihilates both f and J), which every Rosenbrock stage and the interpolant preserve, so
  volume balance holds to round-off;
* the modulation ``g(t)`` of the shaking enters as samples ``(t_g, g)`` interpolated
  linearly (``∂f/∂t = g′(t)·f(h)/g`` exactly for that interpolant, since ``f`` is linear in
  ``g``).

The law is :func:`ndt_xr.physics.law.transport` (with the constants of
:func:`ndt_xr.physics.law.constants`), the package's one implementation of it.

The batch is one call: :func:`integrate_batch` runs ``prange`` over runs; a single run is a
batch of one (on one thread).  Every argument is float64 or int64 so that a single signature
is compiled, and cached on disk by numba (``cache=True``).

Status codes per run: 0 done, 1 step limit, 2 step-size underflow, 3 non-finite solution.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .kernel_codes import (  # noqa: F401  (re-exported: the kernel's codes)
    LAW_CODES,
    LAW_JAM,
    LAW_LINEAR,
    LAW_NDT,
    NON_FINITE,
    OK,
    STATS,
    TOO_MANY_STEPS,
    UNDERFLOW,
)
from .law import constants, transport

_TWO_PI = 2.0 * math.pi
#: LLVM's fast-math flags that keep NaN and inf semantics (the kernel tests for both):
#: fused multiply-add, reciprocals, and the sign of zero; not for the law (:func:`_rhs`).
_FAST = {"contract", "arcp", "nsz"}


@njit(cache=True)
def _geometry(n, dr, rf, inv_vol):
    """Face radii ``r_{j+1/2}`` (mm) and inverse control volumes per radian (1/mm²)."""
    for j in range(n):
        rf[j] = (j + 0.5) * dr
        inv_vol[j] = 8.0 / (dr * dr) if j == 0 else 1.0 / (j * dr * dr)


@njit(cache=True)  # no fast-math: the law evaluates exactly as law.phi does
def _rhs(y, h_edge, inv_dr, rf, inv_vol, par, law, out, p_out, dp_out):
    """Unit-mobility right-hand side f(h)/(K·g) into ``out``; return the edge flux F_{N−1/2}.

    ``par`` = (mu, s_star, phi_star, dphi_star, s_jam, phi_jam).  φ and φ′ per face go to
    ``p_out`` and ``dp_out``, for :func:`_jacobian_from` at the same ``y`` (the next step's
    Jacobian then skips the law).
    """
    n = y.size
    f_prev = 0.0
    flux = 0.0
    for j in range(n):
        hl = y[j]
        hr = y[j + 1] if j + 1 < n else h_edge
        s = (hr - hl) * inv_dr
        hf = 0.5 * (max(hl, 0.0) + max(hr, 0.0))
        p, dp = transport(s, par[0], par[1], par[2], par[3], law, par[4], par[5])
        p_out[j] = p
        dp_out[j] = dp
        flux = rf[j] * hf * p
        out[j] = (flux - f_prev) * inv_vol[j]
        f_prev = flux
    return flux


@njit(cache=True, fastmath=_FAST)
def _jacobian_from(y, h_edge, inv_dr, rf, inv_vol, s_star, p_face, dp_face, lower, diag,
                   upper):
    """Unit-mobility tridiagonal Jacobian from φ and φ′ per face kept by :func:`_rhs` at
    the same ``y``; return (∂F_{N−1/2}/∂h_{N−1}, regularised?).

    ``lower[j] = ∂f_{j+1}/∂h_j``, ``upper[j] = ∂f_j/∂h_{j+1}`` (last entries unused).
    """
    n = y.size
    b_prev = 0.0
    a = 0.0
    steep = False
    for j in range(n):
        hl = y[j]
        hr = y[j + 1] if j + 1 < n else h_edge
        s = (hr - hl) * inv_dr
        if abs(s) > s_star:
            steep = True
        hf = 0.5 * (max(hl, 0.0) + max(hr, 0.0))
        p, dp = p_face[j], dp_face[j]
        kr = rf[j]
        diff = hf * dp * inv_dr
        a = kr * ((0.5 * p if hl > 0.0 else 0.0) - diff)  # ∂F_{j+1/2}/∂h_j
        b = kr * ((0.5 * p if hr > 0.0 else 0.0) + diff)  # ∂F_{j+1/2}/∂h_{j+1}
        diag[j] = (a - b_prev) * inv_vol[j]
        if j + 1 < n:
            upper[j] = b * inv_vol[j]
            lower[j] = -a * inv_vol[j + 1]
        b_prev = b
    return a, steep


@njit(cache=True, fastmath=_FAST)
def _factor(lower, diag, upper, gamma, scale, cp, ps, m):
    """Thomas factorisation of ``I − γJ``; False on a zero or non-finite pivot.

    With the pivots ``d_j``: ``ps_j = scale/d_j``, ``m_j = −γ·lower_{j−1}/d_j`` and
    ``cp_j = −γ·upper_j/d_j``, so that :func:`_solve` needs one multiply-add per node and
    pass (``scale`` is folded into the right-hand side).
    """
    n = diag.size
    prev_c = 0.0
    for j in range(n):
        sub = -gamma * lower[j - 1] if j > 0 else 0.0
        den = 1.0 - gamma * diag[j] - sub * prev_c
        if den == 0.0 or not math.isfinite(den):
            return False
        piv = 1.0 / den
        ps[j] = scale * piv
        m[j] = sub * piv
        prev_c = (-gamma * upper[j]) * piv if j + 1 < n else 0.0
        cp[j] = prev_c
    return True


@njit(cache=True, fastmath=_FAST)
def _solve(cp, ps, m, rhs, x):
    """Solve ``(I − γJ)·x = scale·rhs`` with the factors of :func:`_factor`; return x[n−1]."""
    n = rhs.size
    prev = 0.0
    for j in range(n):
        prev = rhs[j] * ps[j] - m[j] * prev
        x[j] = prev
    for j in range(n - 2, -1, -1):
        x[j] -= cp[j] * x[j + 1]
    return x[n - 1]


@njit(cache=True)
def _modulation(t, g_t, g_v):
    """Return (g(t), g′(t)) of the piecewise-linear samples (constant outside them)."""
    m = g_t.size
    if t <= g_t[0]:
        return g_v[0], 0.0
    if t >= g_t[m - 1]:
        return g_v[m - 1], 0.0
    k = np.searchsorted(g_t, t, side="right") - 1
    slope = (g_v[k + 1] - g_v[k]) / (g_t[k + 1] - g_t[k])
    return g_v[k] + slope * (t - g_t[k]), slope


# Rodas3 (Sandu et al. 1997, Atmos. Environ. 31:20): 4 stages, order 3 with an
# embedded order-2 solution, stiffly accurate and L-stable, γ = 1/2.  Stage i solves
# (I/(γΔt) − J)·K_i = f(t + α_iΔt, y + Σ a_ij K_j) + Σ (c_ij/Δt)·K_j + γ_iΔt·∂f/∂t with
# a31 = a41 = 2, a43 = 1 (a2j = 0, α = 0, 0, 1, 1), c21 = 4, c31 = 1, c32 = −1, c41 = 1,
# c42 = −1, c43 = −8/3, γ_i = 1/2, 3/2, 0, 0; y_new = y + 2K1 + K3 + K4, error K4.
_GAMMA = 0.5
_C21, _C31, _C32, _C41, _C42, _C43 = 4.0, 1.0, -1.0, 1.0, -1.0, -8.0 / 3.0
_G1, _G2 = 0.5, 1.5
_GROW = 5.0  # largest growth of the step after an accepted step

# rows of the per-run work array
_YS, _YNEW, _U0, _U, _K1, _K2, _K3, _K4, _RHS, _LOW, _DIAG, _UP, _CP, _PS, _M, _RF, \
    _IVOL, _P, _DP, _PNEW, _DPNEW, _UOLD = range(22)
_ROWS = 22
_ACCEPT, _TOO_LARGE, _INVALID = 0, 1, 2


@njit(cache=True, fastmath=_FAST)
def _attempt(y, t, step, kmob, g0, gd0, e0, a_edge, h_edge, inv_dr, par, law, g_t, g_v,
             modulated, rtol, atol, w):
    """Try one Rodas3 step from ``(t, y)`` with the Jacobian already in ``w``.

    Returns ``(verdict, error norm, error scale atol + rtol·R [mm] with R the relief at
    either end of the step, Δq of the outflow over the step, g and g′ at the step's end)``;
    the new state is left in ``w[_YNEW]``.
    """
    n = y.size
    cp, ps, m = w[_CP], w[_PS], w[_M]
    ys, u, rhs = w[_YS], w[_U], w[_RHS]
    k1, k2, k3, k4 = w[_K1], w[_K2], w[_K3], w[_K4]
    y_new, rf, inv_vol, u0 = w[_YNEW], w[_RF], w[_IVOL], w[_U0]
    kg = kmob * g0  # mobility at t; J = kg·J1, f = kg·u
    hg = _GAMMA * step  # γΔt
    gam = hg * kg  # W = I − γΔt·J = I − gam·J1
    if not _factor(w[_LOW], w[_DIAG], w[_UP], gam, hg, cp, ps, m):
        return _INVALID, math.inf, atol, 0.0, 0.0, 0.0
    ft = kmob * gd0  # ∂f/∂t = K·g′·u
    inv = 1.0 / step
    c_edge = -_TWO_PI * gam * a_edge  # q-row of the augmented W⁻¹: K^q += c_edge·K[n−1]
    qf0 = -_TWO_PI * e0  # q′ per unit mobility at y
    # stage 1: f(y) + γ1Δt·∂f/∂t
    for j in range(n):
        rhs[j] = (kg + _G1 * step * ft) * u0[j]
    kq1 = hg * (kg + _G1 * step * ft) * qf0 + c_edge * _solve(cp, ps, m, rhs, k1)
    # stage 2: the same state (a2j = 0, α2 = 0)
    for j in range(n):
        rhs[j] = (kg + _G2 * step * ft) * u0[j] + _C21 * inv * k1[j]
    kq2 = hg * ((kg + _G2 * step * ft) * qf0 + _C21 * inv * kq1) \
        + c_edge * _solve(cp, ps, m, rhs, k2)
    # stages 3 and 4 at t + Δt
    g1, gd1 = _modulation(t + step, g_t, g_v) if modulated else (1.0, 0.0)
    kf = kmob * g1
    for j in range(n):
        ys[j] = y[j] + 2.0 * k1[j]
    e = _rhs(ys, h_edge, inv_dr, rf, inv_vol, par, law, u, w[_PNEW], w[_DPNEW])
    for j in range(n):
        rhs[j] = kf * u[j] + inv * (_C31 * k1[j] + _C32 * k2[j])
    kq3 = hg * (-_TWO_PI * kf * e + inv * (_C31 * kq1 + _C32 * kq2)) \
        + c_edge * _solve(cp, ps, m, rhs, k3)
    for j in range(n):
        ys[j] += k3[j]
    e = _rhs(ys, h_edge, inv_dr, rf, inv_vol, par, law, u, w[_PNEW], w[_DPNEW])
    for j in range(n):
        rhs[j] = kf * u[j] + inv * (_C41 * k1[j] + _C42 * k2[j] + _C43 * k3[j])
    kq4 = hg * (-_TWO_PI * kf * e + inv * (_C41 * kq1 + _C42 * kq2 + _C43 * kq3)) \
        + c_edge * _solve(cp, ps, m, rhs, k4)
    err = 0.0
    relief = 0.0
    verdict = _ACCEPT
    for j in range(n):
        y_new[j] = ys[j] + k4[j]
        err = max(err, abs(k4[j]))
        relief = max(relief, abs(y[j] - h_edge), abs(y_new[j] - h_edge))
        if not math.isfinite(y_new[j]) or y_new[j] < -atol:
            verdict = _INVALID  # non-finite, or a height below −atol: halve the step
    err_scale = atol + rtol * relief
    norm = err / err_scale
    if not math.isfinite(norm):
        verdict = _INVALID
    if verdict == _ACCEPT and norm > 1.0:
        verdict = _TOO_LARGE
    return verdict, norm, err_scale, 2.0 * kq1 + kq3 + kq4, g1, gd1


@njit(cache=True, fastmath=_FAST)
def _dense(out_h, out_q, k_out, t_out, t, t_new, step, y, q, fq0, q_new, fq1, f0, f1, w):
    """Write the cubic Hermite interpolant of the step at every output time in ``(t, t_new]``.

    ``f0``/``f1`` scale the unit-mobility rows ``w[_UOLD]``/``w[_U0]`` into f at both ends;
    ``fq0``/``fq1`` are q′ there.  Return the next output index.
    """
    y_new, u_old, u_new = w[_YNEW], w[_UOLD], w[_U0]
    while k_out < t_out.size and t_out[k_out] <= t_new:
        s = (t_out[k_out] - t) / step
        s2 = s * s
        s3 = s2 * s
        b0 = 2.0 * s3 - 3.0 * s2 + 1.0
        b1 = 1.0 - b0
        d0 = step * (s3 - 2.0 * s2 + s)
        d1 = step * (s3 - s2)
        a0, a1 = d0 * f0, d1 * f1
        for j in range(y.size):
            out_h[k_out, j] = b0 * y[j] + b1 * y_new[j] + a0 * u_old[j] + a1 * u_new[j]
        out_q[k_out] = b0 * q + b1 * q_new + d0 * fq0 + d1 * fq1
        k_out += 1
    return k_out


@njit(cache=True, fastmath=_FAST)
def _integrate_run(y0, h_edge, dr, kmob, mu, s_jam, delta, law, t_out, g_t, g_v, modulated,
                   rtol, atol, max_steps, out_h, out_q, stats):
    """Integrate one run; write heights/outflow at ``t_out``; return (status, regularised time).

    ``stats`` receives steps, rejected steps, f and J evaluations, the smallest and largest
    accepted step (s).
    """
    n, nt = y0.size, t_out.size
    y = y0.copy()
    par = np.empty(6)
    par[0], par[4] = mu, s_jam
    par[1], par[2], par[3], par[5] = constants(mu, delta, law, s_jam)
    w = np.empty((_ROWS, n))
    _geometry(n, dr, w[_RF], w[_IVOL])
    inv_dr = 1.0 / dr
    out_h[0, :n] = y
    out_q[0] = 0.0
    t, t_end, q, reg = t_out[0], t_out[nt - 1], 0.0, 0.0
    stats[:] = 0.0
    stats[4] = math.inf
    g0, gd0 = _modulation(t, g_t, g_v) if modulated else (1.0, 0.0)
    e0 = _rhs(y, h_edge, inv_dr, w[_RF], w[_IVOL], par, law, w[_U0], w[_P], w[_DP])
    stats[2] += 1
    # first step: 0.01·R/‖f‖, the time in which the relief would change by 1 % (after
    # Hairer, Nørsett & Wanner 1993, II.4, with the relief for ‖y‖)
    fmax, relief = 0.0, 0.0
    for j in range(n):
        fmax = max(fmax, abs(kmob * g0 * w[_U0, j]))
        relief = max(relief, abs(y[j] - h_edge))
    sc = atol + rtol * relief
    step = min(max(0.01 * max(relief / sc, 1.0) / (fmax / sc) if fmax > 0 else t_end - t,
                   1e-12), t_end - t)
    k_out = 1
    a_edge, steep = 0.0, False
    fresh = False  # whether the Jacobian in w is that of the current y
    while k_out < nt:
        last = step >= (t_end - t) * (1.0 - 1e-12)
        if last:
            step = t_end - t
        if not fresh:  # after a rejected step y is unchanged, and so is its Jacobian
            a_edge, steep = _jacobian_from(y, h_edge, inv_dr, w[_RF], w[_IVOL], par[1],
                                           w[_P], w[_DP], w[_LOW], w[_DIAG], w[_UP])
            stats[3] += 1
            fresh = True
        verdict, norm, err_scale, dq, g1, gd1 = _attempt(
            y, t, step, kmob, g0, gd0, e0, a_edge, h_edge, inv_dr, par, law, g_t, g_v,
            modulated, rtol, atol, w)
        stats[2] += 2
        if verdict == _ACCEPT:
            t_new = t_end if last else t + step
            w[_UOLD, :] = w[_U0]
            # f at the new state: the next step's first stage, its Jacobian's φ and φ′, and
            # the interpolant's end slope
            e1 = _rhs(w[_YNEW], h_edge, inv_dr, w[_RF], w[_IVOL], par, law, w[_U0], w[_P],
                      w[_DP])
            stats[2] += 1
            if k_out < nt and t_out[k_out] < t_new:
                # an output inside the step: the interpolant must be as good as the step.
                # Its error is bounded by a quarter of the trapezoidal defect
                # |y_new − y − Δt(f0 + f1)/2| (the cubic minus the quadratic through y, f0,
                # y_new at the midpoint), which also flags stiff components that decay
                # within the step, where no cubic can follow them.
                f0, f1 = kmob * g0, kmob * g1
                defect = 0.0
                for j in range(n):
                    defect = max(defect, abs(w[_YNEW, j] - y[j] - 0.5 * step * (
                        f0 * w[_UOLD, j] + f1 * w[_U0, j])))
                dnorm = 0.25 * defect / err_scale  # the step's own error scale
                if dnorm > 1.0:
                    w[_U0, :] = w[_UOLD]  # y stays: so do its f and its Jacobian
                    stats[1] += 1
                    step *= max(0.2, 0.8 * dnorm ** (-1.0 / 3.0))
                    continue
            q_new = q + dq
            k_out = _dense(out_h, out_q, k_out, t_out, t, t_new, step, y, q,
                           -_TWO_PI * kmob * g0 * e0, q_new, -_TWO_PI * kmob * g1 * e1,
                           kmob * g0, kmob * g1, w)
            reg += step if steep else 0.0
            q = q_new
            t = t_new
            y[:] = w[_YNEW]
            fresh = False
            e0, g0, gd0 = e1, g1, gd1
            stats[0] += 1
            stats[4], stats[5] = min(stats[4], step), max(stats[5], step)
            if stats[0] > max_steps and k_out < nt:
                return TOO_MANY_STEPS, reg
            step *= _GROW if norm == 0.0 else min(_GROW, max(0.2, 0.8 * norm ** (-1.0 / 3.0)))
        else:
            stats[1] += 1
            step *= 0.5 if verdict == _INVALID else max(0.2, 0.8 * norm ** (-1.0 / 3.0))
            if step < 1e-14 * max(1.0, abs(t)):
                return (UNDERFLOW if norm < math.inf else NON_FINITE), reg
    for k in range(nt):
        for j in range(n):
            if not math.isfinite(out_h[k, j]):
                return NON_FINITE, reg
    return OK, reg


@njit(cache=True, parallel=True)
def integrate_batch(h_init, h_edge, dr, kmob, mu, s_jam, delta, law, t_out, g_t, g_v,
                    modulated, rtol, atol, max_steps, out_h, out_q, stats, status, reg_time):
    """Integrate every run of a batch (``prange`` over runs), each with its own steps.

    Parameters
    ----------
    h_init : float64 (run, n)
        Initial heights at the unknown nodes, mm.
    h_edge, dr, kmob : float64 (run,)
        Edge height h0 (mm), node spacing (mm), mobility K = c·v_vib/μ² (mm/s).
    mu, s_jam : float64 (run,)
        Friction coefficient μ and jamming slope S_j per run (S_j used by the jamming law).
    delta : float64
        Regularisation width δ of the law (:func:`ndt_xr.physics.law.constants`).
    law : int64
        :data:`LAW_CODES` value.
    t_out : float64 (time,)
        Output times, s (``t_out[0]`` is the initial time).
    g_t, g_v : float64 (m,)
        Modulation samples (times in s, factors ≥ 0); used when ``modulated`` is 1.
    rtol, atol : float64
        Local error tolerances (atol in mm).
    max_steps : int64
        Limit on accepted steps per run.
    out_h : float64 (run, time, n), out_q : float64 (run, time), stats : float64 (run, 6),
    status : int64 (run,), reg_time : float64 (run,)
        Outputs, written in place.
    """
    for i in prange(h_init.shape[0]):
        st, reg = _integrate_run(h_init[i], h_edge[i], dr[i], kmob[i], mu[i], s_jam[i], delta,
                                 law, t_out, g_t, g_v, modulated, rtol, atol, max_steps,
                                 out_h[i], out_q[i], stats[i])
        status[i] = st
        reg_time[i] = reg
