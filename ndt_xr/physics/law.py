"""The NDT transport law, in one place.

The depth-averaged transport velocity of a vibro-fluidised granular layer is
(Tsuji, Otsuki & Katsuragi 2018, Eq. 4)

.. math::

    v = K\\,\\varphi(S), \\qquad K = \\frac{c\\,v_{vib}}{\\mu^2}, \\qquad
    \\varphi(S) = \\frac{S}{1 - (S/\\mu)^2},

with :math:`S = \\partial h/\\partial r` the (signed) surface slope, :math:`\\mu = \\tan\\theta_c`,
:math:`v_{vib} = A\\,2\\pi f` and :math:`c` the relaxation efficiency.  Material moves
down-slope: the radial velocity is :math:`-v` and the radial flux :math:`-h\\,v`.

:math:`\\varphi` diverges at :math:`|S| = \\mu`, exactly where a pile at the angle of repose
starts.  :func:`phi` therefore continues the law beyond :math:`S^* = (1-\\delta)\\mu` by its
tangent line (a C¹, monotone, finite extension); ``delta = 0`` gives the bare law, which
has no finite value at :math:`|S| \\ge \\mu`: there :func:`phi` returns ``±inf`` (the sign of
S) and :func:`phi_prime` ``+inf``, never the wrong-signed finite values the formula
S/(1 − (S/μ)²) would give beyond μ.

The law is written once, as scalar functions of plain float arithmetic compiled by numba
(:func:`bare_phi`, :func:`constants`, :func:`transport`, :func:`phi_scalar`,
:func:`phi_dmu_scalar`).  The simulator kernel (:mod:`ndt_xr.physics.kernel`) calls
:func:`transport` for every face; the array entry points :func:`phi`, :func:`phi_prime`,
:func:`phi_dmu` and :func:`velocity` are NumPy ufuncs compiled from the same scalar functions,
and the NumPy discretisation, the q/h and free-μ fits, the plots and the crater estimator
call those.  A change of the law is one edit here.  (numba's on-disk cache of a compiled
function is keyed on its own source file: after editing this module, clear the
``__pycache__`` of ``ndt_xr/physics`` or ``NUMBA_CACHE_DIR`` so the kernel is rebuilt.)

The array entry points broadcast ``mu`` (and the optional jamming slope) against
``slope``.  Slopes and ``mu`` are dimensionless; ``K`` carries the units of ``v_vib``
(mm/s in the library's internal units).
"""

from __future__ import annotations

import math
import threading

import numpy as np
from numba import njit, vectorize
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, SolverError
from .kernel_codes import LAW_CODES, LAW_JAM, LAW_LINEAR, LAW_NDT

__all__ = [
    "DEFAULT_DELTA",
    "LAWS",
    "bare_phi",
    "check_below_mu",
    "constants",
    "mobility",
    "phi",
    "phi_dmu",
    "phi_prime",
    "phi_scalar",
    "regularised_fraction",
    "transport",
    "velocity",
]

#: Default regularisation width δ: the law is exact for |S| ≤ 0.99 μ.  At that slope
#: φ'(S*) ≈ 5·10³, so the extension is already far steeper than anything an
#: experiment resolves; ``ndt_xr.simulate`` records δ in its provenance attributes.
DEFAULT_DELTA = 0.01

#: Transport laws the solver knows: the full NDT law, its small-slope (linear, Fickian
#: in S) limit, and NDT with a jamming threshold (no transport below ``s_jam``).
LAWS = tuple(LAW_CODES)


def mobility(c: ArrayLike, v_vib: ArrayLike, mu: ArrayLike) -> NDArray[np.float64]:
    """Return the law's prefactor ``K = c·v_vib/μ²``.

    Parameters
    ----------
    c : array_like
        Relaxation efficiency (dimensionless).
    v_vib : array_like
        Vibration velocity ``A·2πf`` (any speed unit; ``K`` has the same unit).
    mu : array_like
        Friction coefficient ``tan θc`` (dimensionless, > 0).

    Returns
    -------
    numpy.ndarray
        ``K`` in the unit of ``v_vib``.

    Examples
    --------
    >>> round(float(mobility(0.068, 50.27, 0.45)), 3)
    16.881
    """
    c = np.asarray(c, dtype=float)
    return c * np.asarray(v_vib, dtype=float) / np.asarray(mu, dtype=float) ** 2


# ---------------------------------------------------------------------------------------
# The law as scalar functions: plain float arithmetic, compiled by numba and called by the
# simulator kernel (ndt_xr.physics.kernel), by the array entry points below and through
# them by every other caller.
# ---------------------------------------------------------------------------------------


@njit(cache=True)
def bare_phi(x: float, mu: float) -> tuple[float, float]:
    """Return (φ, φ′) of the bare law at ``x`` (dimensionless): x/(1 − u²), (1 + u²)/(1 − u²)².

    ``u = x/μ``; finite (and wrong-signed) beyond ``|x| = μ``: callers continue the law
    before that (:func:`transport`) or refuse it (:func:`phi_scalar` with ``delta = 0``).
    Evaluated through ``q = 1/(1 − u²) = μ²/((μ − x)(μ + x))`` as ``φ = x·q`` and
    ``φ′ = q(2q − 1)`` (``(1 + u²)q² = q² + (q − 1)q``): one division (the kernel evaluates
    this for every face three times a step), exact at ``x = 0``, and the difference
    ``μ − x`` is exact near the singularity, where ``1 − u²`` loses digits to the rounding
    of ``u²`` (relative error 6e-9 at ``x = μ(1 − 1e-8)`` before; 7e-16 now).
    """
    q = (mu * mu) / ((mu - x) * (mu + x))
    return x * q, q * (2.0 * q - 1.0)


@njit(cache=True)
def constants(mu: float, delta: float, law: int, s_jam: float) -> tuple[float, float,
                                                                         float, float]:
    """Return the law's constants (S*, φ(S*), φ′(S*), φ(S_j)) for :func:`transport`.

    ``S* = (1 − δ)μ``; ``S* = inf`` (no continuation) for ``delta ≤ 0`` or the linear law.
    ``φ(S_j)`` is 0 unless ``law`` is :data:`~ndt_xr.physics.kernel_codes.LAW_JAM`.
    """
    if delta > 0.0 and law != LAW_LINEAR:
        s_star = (1.0 - delta) * mu
        u2 = (s_star / mu) ** 2
        phi_star = s_star / (1.0 - u2)
        dphi_star = (1.0 + u2) / (1.0 - u2) ** 2
    else:
        s_star, phi_star, dphi_star = math.inf, 0.0, 0.0
    phi_jam = 0.0
    if law == LAW_JAM:
        phi_jam = transport(s_jam, mu, s_star, phi_star, dphi_star, LAW_NDT, 0.0, 0.0)[0]
    return s_star, phi_star, dphi_star, phi_jam


@njit(cache=True, inline="always")
def transport(s: float, mu: float, s_star: float, phi_star: float, dphi_star: float, law: int,
              s_jam: float, phi_jam: float) -> tuple[float, float]:
    """Return (φ(S), φ′(S)) of the regularised law, from the constants of :func:`constants`.

    Beyond ``S*`` the law continues along its tangent (C¹, monotone); with ``S* = inf``
    it is the bare formula everywhere (the kernel then relies on
    :func:`check_below_mu`).  ``law`` is a :data:`~ndt_xr.physics.kernel_codes.LAW_CODES`
    value.  The simulator kernel calls this for every face of every step.
    """
    if law == LAW_LINEAR:
        return s, 1.0
    x = abs(s)
    if x > s_star:  # tangent continuation beyond S* = (1 − δ)μ (s_star = inf for δ = 0)
        val = phi_star + dphi_star * (x - s_star)
        der = dphi_star
    else:
        val, der = bare_phi(x, mu)
    if law == LAW_JAM:
        if x > s_jam:
            val = max(val - phi_jam, 0.0)
        else:
            val = 0.0
            der = 0.0
    return math.copysign(val, s), der


@njit(cache=True)
def phi_scalar(s: float, mu: float, delta: float, law: int, s_jam: float) -> tuple[float,
                                                                                    float]:
    """Return (φ(S), φ′(S)) for one slope: the public law of :func:`phi` and :func:`phi_prime`.

    Same as :func:`transport` with the constants of :func:`constants`, except that the
    bare law (``delta ≤ 0``) has no finite value at ``|S| ≥ μ``: ``(±inf, +inf)`` there;
    NaN slopes give NaN (φ′ = 1 for the linear law).
    """
    if math.isnan(s):
        return s, (1.0 if law == LAW_LINEAR else s)
    s_star, phi_star, dphi_star, phi_jam = constants(mu, delta, law, s_jam)
    if law != LAW_LINEAR and delta <= 0.0 and not abs(s) < mu:
        return math.copysign(math.inf, s), math.inf
    return transport(s, mu, s_star, phi_star, dphi_star, law, s_jam, phi_jam)


@njit(cache=True)
def phi_dmu_scalar(s: float, mu: float) -> float:
    """Return ∂φ/∂μ of the bare law, −2S³/(μ³(1 − u²)²) with u = S/μ (for the free-μ fit)."""
    u2 = (s / mu) * (s / mu)
    inv = 1.0 / (1.0 - u2)
    return -2.0 * s * u2 / mu * inv * inv


# The array entry points: NumPy ufuncs compiled from the scalar law (broadcasting in C, a
# few µs per call on a solver grid).  Compiled on first use (the inputs are cast to float64
# first, so one loop each) and loaded from numba's cache by later processes.


@vectorize(cache=True)
def _phi_ufunc(s, mu, delta, law, s_jam):  # pragma: no cover - compiled
    return phi_scalar(s, mu, delta, law, s_jam)[0]


@vectorize(cache=True)
def _phi_prime_ufunc(s, mu, delta, law, s_jam):  # pragma: no cover - compiled
    return phi_scalar(s, mu, delta, law, s_jam)[1]


@vectorize(cache=True)
def _phi_dmu_ufunc(s, mu):  # pragma: no cover - compiled
    return phi_dmu_scalar(s, mu)


def _floats(*values: ArrayLike) -> list[NDArray[np.float64]]:
    return [np.asarray(v, dtype=np.float64) for v in values]


#: The first call of a ufunc compiles (or loads) its one loop; two threads doing that at once
#: make numba warn ("Compilation requested for previously compiled argument types"), which
#: is an error under ``-W error`` (dask's threads call the law concurrently): the first call
#: of each ufunc is serialised.
_FIRST_CALL = threading.Lock()


def _call(ufunc, *args):
    if ufunc.types:  # compiled: NumPy ufuncs are thread-safe
        return ufunc(*args)
    with _FIRST_CALL:
        return ufunc(*args)


def _code(law: str) -> int:
    if law not in LAW_CODES:
        raise ValueError(f"law must be one of {LAWS}, got {law!r}")
    return LAW_CODES[law]


def phi(
    slope: ArrayLike,
    mu: ArrayLike,
    delta: float = DEFAULT_DELTA,
    law: str = "ndt",
    s_jam: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """Return the dimensionless law φ(S), odd in ``slope``.

    Parameters
    ----------
    slope : array_like
        Signed surface slope ``S = ∂h/∂r`` (dimensionless).
    mu : array_like
        Friction coefficient ``tan θc`` (> 0), broadcast against ``slope``.
    delta : float, default 0.01
        Regularisation width: for ``|S| > (1-δ)μ`` the law continues along its tangent.
        ``0`` keeps the bare, singular law: ``±inf`` (sign of S) wherever ``|S| ≥ μ``.
    law : {"ndt", "linear", "ndt-jam"}
        ``"ndt"``: S/(1-(S/μ)²); ``"linear"``: the small-slope limit φ = S;
        ``"ndt-jam"``: sign(S)·max(φ(|S|) - φ(S_j), 0), no transport below ``s_jam``.
    s_jam : array_like, default 0
        Jamming slope S_j (only for ``law="ndt-jam"``), ``0 ≤ S_j < (1-δ)μ``.

    Returns
    -------
    numpy.ndarray
        φ(S), dimensionless, same sign as ``slope``; with ``delta = 0``, ``±inf`` at
        ``|S| ≥ μ`` (also for ``"ndt-jam"``) and NaN where ``slope`` is NaN.

    Examples
    --------
    >>> float(phi(0.0, 0.45))
    0.0
    >>> round(float(phi(0.225, 0.45)), 4)   # S = μ/2: S / (1 - 1/4)
    0.3
    >>> bool(np.isfinite(phi(0.6, 0.45)))   # beyond μ the extension stays finite
    True
    >>> float(phi(-0.6, 0.45, delta=0.0))   # the bare law has no finite value beyond μ
    -inf
    """
    return _call(_phi_ufunc, *_floats(slope, mu), float(delta), _code(law), *_floats(s_jam))


def phi_prime(
    slope: ArrayLike,
    mu: ArrayLike,
    delta: float = DEFAULT_DELTA,
    law: str = "ndt",
    s_jam: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """Return dφ/dS (even in ``slope``, ≥ 0).  Parameters as in :func:`phi`.

    With ``delta = 0`` (the bare law) the derivative is ``+inf`` wherever ``|S| ≥ μ``.

    Examples
    --------
    >>> float(phi_prime(0.0, 0.45))
    1.0
    >>> round(float(phi_prime(0.9 * 0.45, 0.45)), 1)   # 50: why explicit schemes struggle
    50.1
    >>> float(phi_prime(0.6, 0.45, delta=0.0))
    inf
    """
    return _call(_phi_prime_ufunc, *_floats(slope, mu), float(delta), _code(law),
                 *_floats(s_jam))


def phi_dmu(slope: ArrayLike, mu: ArrayLike) -> NDArray[np.float64]:
    """Return ∂φ/∂μ of the bare law, −2S³/(μ³(1 − (S/μ)²)²) (dimensionless), element-wise.

    For fits in which μ is free (:mod:`ndt_xr.analysis.freemu`); valid for ``|S| < μ``.

    Examples
    --------
    >>> round(float(phi_dmu(0.225, 0.45)), 4)   # S = μ/2: −2·(1/8)/(9/16)
    -0.4444
    """
    return _call(_phi_dmu_ufunc, *_floats(slope, mu))


def velocity(
    slope: ArrayLike,
    c: ArrayLike,
    v_vib: ArrayLike,
    mu: ArrayLike,
    delta: float = DEFAULT_DELTA,
    law: str = "ndt",
    s_jam: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """Return the depth-averaged transport speed ``K·φ(S)`` (unit of ``v_vib``).

    This is the quantity the paper compares with ``q/h`` (its Fig. 3b).

    Examples
    --------
    >>> v = velocity(0.2, c=0.068, v_vib=50.27, mu=0.45)   # mm/s
    >>> round(float(v), 3)
    4.207
    """
    return mobility(c, v_vib, mu) * phi(slope, mu, delta=delta, law=law, s_jam=s_jam)


def regularised_fraction(slope: ArrayLike, mu: ArrayLike, delta: float = DEFAULT_DELTA) -> float:
    """Return the fraction of ``slope`` values on the regularised branch ``|S| > (1-δ)μ``."""
    s = np.abs(np.asarray(slope, dtype=float))
    if s.size == 0 or delta <= 0:
        return 0.0
    return float(np.mean(s > (1.0 - delta) * np.asarray(mu, dtype=float)))


def check_below_mu(h: NDArray, nodes: NDArray, mu: NDArray, *, labels, times: NDArray,
                   initial: bool) -> None:
    """Refuse profiles with a face slope ``|S| ≥ μ`` for the bare law (``delta = 0``).

    The bare law is infinite at ``|S| ≥ μ``: a solver cannot integrate through it and
    must not return numbers as if it had.

    Parameters
    ----------
    h : ndarray, shape (run, time, node)
        Heights at the solver nodes (mm), the edge node included.
    nodes : ndarray, shape (run, node)
        Node radii (mm).
    mu : ndarray, shape (run,)
        Friction coefficient per run.
    labels : array_like, shape (run,)
        Run labels, for the message.
    times : ndarray, shape (time,)
        Times of the slices of ``h`` (s).
    initial : bool
        ``h`` is the initial profile (ParameterError) rather than the solution
        (SolverError).

    Raises
    ------
    ParameterError
        ``initial`` and some initial slope is at or beyond μ.
    SolverError
        Not ``initial`` and the solution reached μ during the run.
    """
    slope = np.abs(np.diff(h, axis=-1)) / np.diff(nodes, axis=-1)[:, None, :]
    steep = ~(slope < np.asarray(mu, dtype=float)[:, None, None])  # NaN counts as steep
    if not steep.any():
        return
    i, k, j = (int(x[0]) for x in np.nonzero(steep))
    where = 0.5 * (nodes[i, j] + nodes[i, j + 1])
    label, value = np.asarray(labels)[i], slope[i, k, j]
    if initial:
        what = (f"run {label}: the initial profile has a slope |dh/dr| = {value:.3g} >= "
                f"mu = {mu[i]:.3g} at r = {where:.4g} mm (t = {times[k]:g} s)")
    elif np.isfinite(value):
        what = (f"run {label}: the slope reached |dh/dr| = {value:.3g} >= mu = {mu[i]:.3g} "
                f"during the run, at r = {where:.4g} mm by t = {times[k]:g} s")
    else:
        what = (f"run {label}: the solution became non-finite during the run, at r = "
                f"{where:.4g} mm by t = {times[k]:g} s")
    fix = ("; the bare law (delta = 0) is infinite there: use delta > 0 (default "
           f"{DEFAULT_DELTA:g}), which continues the law linearly beyond (1 - delta) mu")
    raise (ParameterError if initial else SolverError)(what + fix)
