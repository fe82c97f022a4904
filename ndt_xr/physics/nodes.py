"""Output radii ↔ solver nodes: the solver grid of a scene and the transfer onto it and back.

When the output radii are the nodes of a uniform grid on ``[0, r0]`` (the usual case) the solver
grid is chosen as a refinement of it, so the output is sampled exactly; otherwise node values
are interpolated monotonically (PCHIP, :func:`pchip`).  Radii beyond r0 get NaN (no pile
there).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["from_nodes", "node_count", "pchip", "to_nodes"]


def pchip(x: NDArray, y: NDArray, xi: NDArray, *, extrapolate: bool = False) -> NDArray:
    """Monotone piecewise-cubic Hermite interpolation (PCHIP) along the last axis of ``y``.

    The package's one shape-preserving interpolation: Fritsch & Butland's slopes (Fritsch
    & Butland 1984, SIAM J. Sci. Stat. Comput. 5:300–304), the interpolant of
    :class:`scipy.interpolate.PchipInterpolator` (tested against it), in NumPy alone: at
    an interior sample the weighted harmonic mean of the neighbouring secants, with
    weights ``2h_k + h_{k-1}`` and ``h_k + 2h_{k-1}`` (zero where the secants change sign
    or one is zero); at an end the one-sided three-point slope, set to zero where its sign
    is not the end secant's and limited to three times that secant where the secants
    change sign; two samples give the straight line.  On the canonical scene's first
    profile (81 samples onto 161 nodes) SciPy's construction and call cost ~0.29 ms, this
    ~0.12 ms (measured side by side, best of 7 × 300 calls, on a loaded 2-core machine).

    Parameters
    ----------
    x : ndarray (n,)
        Strictly increasing sample positions, n ≥ 2.
    y : ndarray (..., n)
        Sample values.
    xi : ndarray (m,)
        Where to evaluate.
    extrapolate : bool
        Continue the end cubics beyond ``x`` (else NaN there).

    Returns
    -------
    ndarray (..., m)
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    xi = np.asarray(xi, dtype=float)
    h = np.diff(x)
    secant = np.diff(y, axis=-1) / h
    slope = np.empty_like(y)
    if x.size == 2:
        slope[...] = secant
    else:
        lo, hi = secant[..., :-1], secant[..., 1:]
        w1, w2 = 2.0 * h[1:] + h[:-1], h[1:] + 2.0 * h[:-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            mean = (w1 + w2) / (w1 / lo + w2 / hi)
        slope[..., 1:-1] = np.where(np.sign(lo) * np.sign(hi) > 0, mean, 0.0)
        # both ends at once: (first, last) secant, its neighbour and their widths
        d0 = np.stack([secant[..., 0], secant[..., -1]], axis=-1)
        d1 = np.stack([secant[..., 1], secant[..., -2]], axis=-1)
        h0, h1 = np.array([h[0], h[-1]]), np.array([h[1], h[-2]])
        d = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
        d = np.where(np.sign(d) != np.sign(d0), 0.0, d)
        limit = (np.sign(d0) != np.sign(d1)) & (np.abs(d) > 3.0 * np.abs(d0))
        ends = np.where(limit, 3.0 * d0, d)
        slope[..., 0], slope[..., -1] = ends[..., 0], ends[..., 1]
    k = np.clip(np.searchsorted(x, xi, side="right") - 1, 0, x.size - 2)
    width = h[k]
    s = (xi - x[k]) / width
    s2 = s * s
    s3 = s2 * s
    b0 = 2.0 * s3 - 3.0 * s2 + 1.0  # the cubic Hermite basis on the interval
    b2 = (s3 - 2.0 * s2 + s) * width
    b3 = (s3 - s2) * width
    out = (b0 * y[..., k] + (1.0 - b0) * y[..., k + 1] + b2 * slope[..., k]
           + b3 * slope[..., k + 1])
    if not extrapolate:
        out[..., (xi < x[0]) | (xi > x[-1])] = np.nan
    return out


def _uniform_intervals(r: NDArray, r0: float) -> int | None:
    """Return M if ``r`` is 0, r0/M, ..., r0 (to rounding), else None."""
    if r.size < 2 or abs(r[0]) > 1e-9 * r0 or abs(r[-1] - r0) > 1e-9 * r0:
        return None
    m = r.size - 1
    if np.max(np.abs(r - np.linspace(0.0, r0, m + 1))) > 1e-9 * r0:
        return None
    return m


def node_count(r_out: NDArray, r0: NDArray, resolution: float) -> int:
    """Number of solver intervals for a target spacing ``resolution`` (mm), ≥ 4."""
    target = math.ceil(float(np.max(r0)) / resolution - 1e-9)
    target = max(target, 4)
    if np.max(np.abs(r0 - r0[0])) <= 1e-8 + 1e-5 * abs(r0[0]):  # np.allclose(r0, r0[0])
        m = _uniform_intervals(r_out, float(r0[0]))
        if m is not None:
            # make output radii solver nodes: no interpolation error at all
            return m * max(1, math.ceil(target / m - 1e-9))
    return target


def to_nodes(h_first: NDArray, r: NDArray, nodes: NDArray, inside: NDArray) -> NDArray:
    """Interpolate initial profiles (run, r) onto solver nodes (run, n+1) monotonically.

    Only each run's samples with ``inside`` (r ≤ its r0) are used; beyond the outermost
    samples the profile is continued as a constant.  Runs sharing their samples' radii and
    nodes (the same r0) are interpolated together, in one PCHIP call.
    """
    if nodes.shape[0] == 1:  # one run (the usual simulation): no grouping needed
        ri = r[inside[0]]
        return pchip(ri, h_first[:1, inside[0]], np.clip(nodes[0], ri[0], ri[-1]))
    out = np.empty(nodes.shape)
    count = inside.sum(axis=1)  # r increases, so ``inside`` is a prefix: its length is a key
    for key in np.unique(count):  # one group per distinct set of samples on the disk
        runs = np.flatnonzero(count == key)
        ri = r[inside[runs[0]]]
        x = np.clip(nodes[runs], ri[0], ri[-1])
        if np.all(x == x[0]):
            out[runs] = pchip(ri, h_first[np.ix_(runs, np.flatnonzero(inside[runs[0]]))], x[0])
        else:
            for i in runs:  # same samples, different nodes
                out[i] = pchip(ri, h_first[i, inside[i]], np.clip(nodes[i], ri[0], ri[-1]))
    return out


def from_nodes(h_nodes: NDArray, nodes: NDArray, r_out: NDArray, r0: NDArray) -> NDArray:
    """Return node values (run, time, n+1) at ``r_out`` (NaN beyond r0), shape (run, time, r)."""
    n_run, n_time, _ = h_nodes.shape
    values = np.unique(r0)
    out = np.full((n_run, n_time, r_out.size), np.nan) if values.size > 1 or np.any(
        r_out > values[0] * (1 + 1e-12)) else np.empty((n_run, n_time, r_out.size))
    for value in values:  # one interpolation per distinct disk radius
        runs = np.flatnonzero(r0 == value) if values.size > 1 else slice(None)
        x = nodes[0] if values.size == 1 else nodes[runs[0]]
        inside = r_out <= value * (1 + 1e-12)
        m = int(np.count_nonzero(inside))  # r increases: the first m radii are on the disk
        exact = np.abs(r_out[:m, None] - x[None, :]) <= 1e-9 * value  # isclose, rtol = 0
        if np.all(exact.any(axis=1)):
            idx = np.argmax(exact, axis=1)
            step = idx[1] - idx[0] if m > 1 else 1
            if m > 1 and idx[0] == 0 and np.all(np.diff(idx) == step):
                picked = h_nodes[runs, :, : idx[-1] + 1 : step]  # a strided view: no gather
            else:
                picked = h_nodes[runs][..., idx]
            out[runs, :, :m] = picked
        else:
            out[runs, :, :m] = pchip(x, h_nodes[runs], r_out[:m])
    return out
