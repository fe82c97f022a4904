"""Crater erasure by impact-induced seismic shaking: the estimate of Tsuji et al. (2018).

The paper's last section estimates the largest crater that the seismic shaking of one
impact erases: the NDT flux through a layer of the crater's depth, sustained for the
shaking time, must move the crater's volume,
:math:`\\bar v_t H D T \\sim D^2 H`, so (Tsuji, Otsuki & Katsuragi 2018)

.. math::

    D_{cra} \\sim \\frac{c\\,V_{seis}}{\\mu^2}\\,\\varphi(|\\nabla H|)\\,T_{seis},
    \\qquad \\varphi(S) \\to S \\ \\text{(linear limit)}.

The shaking comes from the impactor (Richardson, Melosh & Greenberg 2004, 2005):

* seismic energy :math:`E_s = \\eta\\,\\tfrac12 m_i v_i^2`;
* decay time of the seismic energy :math:`\\tau = Q/(2\\pi f)`;
* the wave field diffuses with diffusivity :math:`K_s`, reaching distance :math:`l` after
  :math:`t(l) = l^2/(\\pi^2 K_s)` (so that the energy arriving there is
  :math:`E_s\\exp(-2\\pi f l^2/(\\pi^2 K_s Q))`);
* **global reverberation** when the whole body is filled before the energy decays,
  :math:`t(R) \\le \\tau`: :math:`V_{seis} = \\sqrt{2E_s/M}`;
* **distance attenuation** otherwise, at a distance :math:`l` (default: the diffusion
  length :math:`L_s = \\pi\\sqrt{K_s\\tau}` reached in one decay time):
  :math:`V_{seis} = \\sqrt{2E_s e^{-t(l)/\\tau}/M(l)}` with :math:`M(l)` the mass of the
  hemisphere of radius :math:`l` (at most the body's mass);
* :math:`\\Gamma = 2\\pi f V_{seis}/g`; nothing is fluidised, and nothing erased, when
  :math:`\\Gamma \\le 1`;
* :math:`T_{seis} = \\tau`, shortened to the time at which Γ (velocity amplitude
  ∝ :math:`e^{-t/2\\tau}`) falls to 1 if that comes first.

Defaults are calibrated so that a 4 m impactor on Itokawa gives the paper's
:math:`V_{seis} \\approx 10^{-2}` m/s and :math:`T_{seis} \\approx 10` s and hence
:math:`D_{cra} \\approx 1.4\\times10^{-3}` m; see ``docs/crater.md`` for every constant,
its source and the implied seismic efficiency.

Everything crossing the public boundary is an astropy Quantity (dimensionless numbers may
be plain floats).  :func:`sweep` returns an xarray Dataset of floats with ``units``
attributes; :func:`relax_crater` relaxes a bowl-shaped crater with :func:`ndt_xr.simulate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import astropy.units as u
import numpy as np

from . import law as _law
from . import units as _units
from .bodies import BODIES, DEFAULT_BODY, Body, get_body
from .errors import ParameterError, UnitError

__all__ = [
    "BODIES",
    "DEFAULTS",
    "Body",
    "CraterErasure",
    "CraterRelaxation",
    "crater_sweep",
    "erased_crater",
    "get_body",
    "implied_eta",
    "parse_quantity",
    "relax_crater",
    "sweep",
]

#: Default parameters of the estimator, with their sources (see ``docs/crater.md``).
DEFAULTS: dict[str, Any] = {
    # Relaxation efficiency, Tsuji et al. 2018 (c = 0.068 ± 0.014).
    "c": 0.068,
    # Typical crater slope |∇H| ~ H/D ~ 0.1 (Hirata et al. 2009, via Tsuji et al. 2018).
    "slope": 0.1,
    # Impactor bulk density: a stony body; stony meteorites span ~2.0-3.5 g/cm³
    # (Britt & Consolmagno 2003, Meteorit. Planet. Sci. 38:1161).
    "impactor_density": 3000.0 * u.kg / u.m**3,
    # Seismic frequency: 10-20 Hz (Richardson et al. 2005); 16 Hz chosen in that range.
    "frequency": 16.0 * u.Hz,
    # Seismic quality factor: 1000-2000 (Richardson et al. 2005); lower end chosen, so
    # that Q/(2πf) = 9.95 s matches the paper's T_seis ~ 10 s.
    "quality_factor": 1000.0,
    # Seismic diffusivity K_s = v_p·l_s/3 ~ 1-2e3 m²/s for Itokawa (Richardson et al. 2005).
    "diffusivity": 1.0e3 * u.m**2 / u.s,
    # Seismic efficiency, CALIBRATED: η = 1.4e-6 makes the 4 m Itokawa impact give
    # V_seis = 1.0e-2 m/s (paper).  Literature: 1e-6 - 1e-4 (Richardson et al. 2005);
    # Itokawa-specific 5e-8 - 5e-7 (Jin & Ishiguro 2025).
    "eta": 1.4e-6,
    # Threshold on (|∇H|/μ)² below which the linear small-slope limit is used.
    "tolerance": 0.05,
}

#: Range of v_vib over which the NDT law was validated (Tsuji et al. 2018), m/s.
NDT_VALIDATED_V_VIB = (1.0e-2, 2.0e-1)

_TYPES = {
    "length": (u.m, "4 m"),
    "speed": (u.m / u.s, "5 km/s"),
    "time": (u.s, "10 s"),
    "frequency": (u.Hz, "16 Hz"),
    "mass density": (u.kg / u.m**3, "3000 kg/m3"),
    "diffusivity": (u.m**2 / u.s, "1000 m2/s"),
    "acceleration": (u.m / u.s**2, "1e-4 m/s2"),
    "angle": (u.deg, "35 deg"),
    "dimensionless": (u.dimensionless_unscaled, "0.1"),
}


# --------------------------------------------------------------------------- boundary


def parse_quantity(text: str, physical_type: str, name: str) -> u.Quantity:
    """Parse a string such as ``"400cm"`` into a Quantity of ``physical_type``.

    Parameters
    ----------
    text : str
        Number and unit (``"4m"``, ``"5 km/s"``, ``"35deg"``); for ``"dimensionless"`` a
        bare number.
    physical_type : str
        One of ``length, speed, time, frequency, mass density, diffusivity,
        acceleration, angle, dimensionless``.
    name : str
        Name used in error messages (e.g. ``"--impactor"``).

    Returns
    -------
    astropy.units.Quantity

    Raises
    ------
    UnitError
        If the text is not a quantity, has no unit, or has another physical type.

    Examples
    --------
    >>> float(parse_quantity("400cm", "length", "impactor").to_value("m"))
    4.0
    """
    q = _units.parse_quantity(text, physical_type, name, _TYPES[physical_type][1])
    return _check(q, physical_type, name)


def _check(value: Any, physical_type: str, name: str) -> u.Quantity:
    """Check that ``value`` is a scalar, finite Quantity of ``physical_type``."""
    unit, example = _TYPES[physical_type]
    if not isinstance(value, u.Quantity):
        if physical_type == "dimensionless" and isinstance(value, int | float | np.number):
            value = float(value) * u.dimensionless_unscaled
        elif isinstance(value, str):
            raise ParameterError(
                f"{name}: got the string {value!r}; pass an astropy Quantity of "
                f"{physical_type} (parse text with ndt_xr.crater.parse_quantity)"
            )
        else:
            raise ParameterError(
                f"{name}: got the plain number {value!r}; pass an astropy Quantity of "
                f"{physical_type}, e.g. astropy.units.Quantity({example!r})"
            )
    if not value.unit.is_equivalent(unit):
        kind = "dimensionless" if physical_type == "dimensionless" else f"a {physical_type}"
        raise UnitError(f"{name}: {value} is not {kind} (unit {value.unit}); give e.g. {example!r}")
    if not value.isscalar:
        raise ParameterError(f"{name}: give one value, not an array (use sweep() for many)")
    if not np.isfinite(value.value):
        raise ParameterError(f"{name}: {value} is not finite")
    return value.to(unit)


def _positive(value: Any, physical_type: str, name: str) -> float:
    """Return ``value`` in SI (float), checked for type and > 0."""
    q = _check(value, physical_type, name)
    if q.value <= 0:
        raise ParameterError(f"{name}: {q} must be positive")
    return float(q.si.value) if physical_type not in ("angle", "dimensionless") else float(q.value)


# --------------------------------------------------------------------------- result


@dataclass(frozen=True)
class CraterErasure:
    """Result of :func:`erased_crater`: Quantities plus labels.

    Attributes
    ----------
    erased_crater_diameter : Quantity [m]
        Largest crater erased by one impact (0 m when ``erased`` is False).
    erased : bool
        False when the shaking does not fluidise the surface (Γ ≤ 1); see ``reason``.
    reason : str
        Why nothing is erased ('' when ``erased``).
    v_seis : Quantity [m/s]
        Peak seismic ground velocity.
    t_seis : Quantity [s]
        Shaking duration.
    gamma : Quantity [dimensionless]
        Peak ground acceleration over gravity, 2πf·V_seis/g.
    regime : str
        ``"global-reverberation"`` or ``"distance-attenuation"``.
    model : str
        ``"linear"`` (small-slope limit) or ``"full-ndt"`` (factor 1/(1-(S/μ)²)).
    correction : float
        1/(1-(|∇H|/μ)²) − 1: relative size of the nonlinear correction (neglected for
        ``"linear"``, applied for ``"full-ndt"``).
    eta : float
        Seismic efficiency used.
    impacts_to_erase : float or None
        Impacts of this size needed to erase ``crater_diameter`` (None if not asked or
        nothing is erased).
    assumptions : tuple of str
        What the estimate assumed, in words.
    """

    erased_crater_diameter: u.Quantity
    erased: bool
    reason: str
    v_seis: u.Quantity
    t_seis: u.Quantity
    gamma: u.Quantity
    regime: str
    model: str
    correction: float
    eta: float
    body: str
    impactor_diameter: u.Quantity
    impactor_mass: u.Quantity
    impact_speed: u.Quantity
    impact_energy: u.Quantity
    seismic_energy: u.Quantity
    frequency: u.Quantity
    quality_factor: float
    decay_time: u.Quantity
    fill_time: u.Quantity
    distance: u.Quantity | None
    gravity: u.Quantity
    c: float
    mu: float
    slope: float
    crater_diameter: u.Quantity | None = None
    impacts_to_erase: float | None = None
    assumptions: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-able dict; every quantity as ``{"value", "unit"}``.

        ``erased_crater_diameter`` has value ``None`` when nothing is erased.
        """

        def q(x: u.Quantity | None, unit: str) -> dict[str, Any] | None:
            if x is None:
                return None
            v = float(x.to_value(unit)) if unit != "1" else float(x.to_value(u.one))
            return {"value": v if math.isfinite(v) else None, "unit": unit}

        d_cra = q(self.erased_crater_diameter, "m")
        if not self.erased:
            d_cra["value"] = None
        out: dict[str, Any] = {
            "body": self.body,
            "erased_crater_diameter": d_cra,
            "erased": self.erased,
            "reason": self.reason,
            "v_seis": q(self.v_seis, "m / s"),
            "t_seis": q(self.t_seis, "s"),
            "gamma": q(self.gamma, "1"),
            "regime": self.regime,
            "model": self.model,
            "nonlinear_correction": self.correction,
            "eta": self.eta,
            "impactor_diameter": q(self.impactor_diameter, "m"),
            "impactor_mass": q(self.impactor_mass, "kg"),
            "impact_speed": q(self.impact_speed, "m / s"),
            "impact_energy": q(self.impact_energy, "J"),
            "seismic_energy": q(self.seismic_energy, "J"),
            "frequency": q(self.frequency, "Hz"),
            "quality_factor": self.quality_factor,
            "decay_time": q(self.decay_time, "s"),
            "fill_time": q(self.fill_time, "s"),
            "distance": q(self.distance, "m"),
            "gravity": q(self.gravity, "m / s2"),
            "c": self.c,
            "mu": self.mu,
            "slope": self.slope,
            "assumptions": list(self.assumptions),
        }
        if self.crater_diameter is not None:
            out["crater_diameter"] = q(self.crater_diameter, "m")
            n = self.impacts_to_erase
            out["impacts_to_erase"] = n if n is not None and math.isfinite(n) else None
        return out


# --------------------------------------------------------------------------- estimator


def erased_crater(
    impactor: u.Quantity,
    *,
    body: str | Body = DEFAULT_BODY,
    impact_speed: u.Quantity | None = None,
    impactor_density: u.Quantity | None = None,
    slope: float | u.Quantity | None = None,
    c: float | u.Quantity | None = None,
    mu: float | u.Quantity | None = None,
    repose_angle: u.Quantity | None = None,
    v_seis: u.Quantity | None = None,
    t_seis: u.Quantity | None = None,
    crater: u.Quantity | None = None,
    distance: u.Quantity | None = None,
    eta: float | u.Quantity | None = None,
    frequency: u.Quantity | None = None,
    quality_factor: float | u.Quantity | None = None,
    diffusivity: u.Quantity | None = None,
    gravity: u.Quantity | None = None,
    tolerance: float | None = None,
) -> CraterErasure:
    """Estimate the crater diameter erased by the seismic shaking of one impact.

    Parameters
    ----------
    impactor : Quantity [length]
        Impactor diameter.
    body : str or Body, default "itokawa"
        Target body (see :data:`ndt_xr.bodies.BODIES`).
    impact_speed : Quantity [speed], optional
        Default: the body's typical impact speed.
    impactor_density : Quantity [mass density], optional
        Default 3000 kg/m³.
    slope : float, default 0.1
        Crater slope |∇H| (dimensionless).
    c : float, default 0.068
        NDT relaxation efficiency.
    mu : float, optional
        Friction coefficient tan θc; default the body's (tan 35°).  Exclusive with
        ``repose_angle``.
    repose_angle : Quantity [angle], optional
        Angle of repose θc; μ = tan θc.
    v_seis, t_seis : Quantity [speed], Quantity [time], optional
        Give the shaking directly instead of deriving it from the impactor.
    crater : Quantity [length], optional
        A crater diameter; adds ``impacts_to_erase`` = crater / D_cra (erasure assumed to
        accumulate additively: D grows linearly with the total shaking time).
    distance : Quantity [length], optional
        Distance from the impact point, used in the distance-attenuation regime only.
        Default: the seismic diffusion length π·√(K_s·τ).
    eta : float, default 1.4e-6
        Seismic efficiency (calibrated, see module docs).
    frequency : Quantity [frequency], default 16 Hz
        Seismic frequency f.
    quality_factor : float, default 1000
        Seismic quality factor Q.
    diffusivity : Quantity [m²/s], default 1000 m²/s
        Seismic diffusivity K_s.
    gravity : Quantity [acceleration], optional
        Surface gravity; default the body's.
    tolerance : float, default 0.05
        Use the linear limit when (|∇H|/μ)² is below this.

    Returns
    -------
    CraterErasure

    Raises
    ------
    ParameterError
        For plain numbers where a Quantity is needed, non-positive or out-of-range values.
    UnitError
        For a Quantity of the wrong physical type.

    Examples
    --------
    >>> import astropy.units as u
    >>> r = erased_crater(4 * u.m)
    >>> round(float(r.erased_crater_diameter.to_value(u.mm)), 2), r.regime, r.model
    (1.38, 'global-reverberation', 'linear')
    """
    b = get_body(body)
    d_i = _positive(impactor, "length", "impactor")
    v_i = _positive(b.impact_speed if impact_speed is None else impact_speed,
                    "speed", "impact_speed")
    rho_i = _positive(DEFAULTS["impactor_density"] if impactor_density is None
                      else impactor_density, "mass density", "impactor_density")
    s = _positive(DEFAULTS["slope"] if slope is None else slope, "dimensionless", "slope")
    c_ = _positive(DEFAULTS["c"] if c is None else c, "dimensionless", "c")
    eta_ = _positive(DEFAULTS["eta"] if eta is None else eta, "dimensionless", "eta")
    f = _positive(DEFAULTS["frequency"] if frequency is None else frequency,
                  "frequency", "frequency")
    q_ = _positive(DEFAULTS["quality_factor"] if quality_factor is None else quality_factor,
                   "dimensionless", "quality_factor")
    k_s = _positive(DEFAULTS["diffusivity"] if diffusivity is None else diffusivity,
                    "diffusivity", "diffusivity")
    g = _positive(b.gravity if gravity is None else gravity, "acceleration", "gravity")
    tol = _positive(DEFAULTS["tolerance"] if tolerance is None else tolerance,
                    "dimensionless", "tolerance")
    if mu is not None and repose_angle is not None:
        raise ParameterError("give either mu or repose_angle, not both")
    if repose_angle is not None:
        theta = _positive(repose_angle, "angle", "repose_angle")
        if theta >= 90.0:
            raise ParameterError(f"repose_angle: {theta:g} deg must be below 90 deg")
        mu_ = math.tan(math.radians(theta))
    else:
        mu_ = _positive(b.mu if mu is None else mu, "dimensionless", "mu")
    if s >= mu_:
        raise ParameterError(
            f"slope: |∇H| = {s:g} is at or beyond μ = {mu_:.3g} (the angle of repose); the "
            "NDT law diverges there, give a smaller slope"
        )
    if eta_ > 1:
        raise ParameterError(f"eta: {eta_:g} must not exceed 1 (a fraction of the impact energy)")

    mass = float(b.mass.to_value(u.kg))
    radius = float(b.radius.to_value(u.m))
    rho_t = float(b.density.to_value(u.kg / u.m**3))
    if d_i >= 2.0 * radius:
        raise ParameterError(
            f"impactor: {d_i:g} m is not smaller than {b.name} ({2 * radius:g} m across); "
            "that is a collision of bodies, not seismic shaking"
        )

    # Impact and seismic energy (Richardson et al. 2005).
    m_i = rho_i * math.pi / 6.0 * d_i**3
    e_k = 0.5 * m_i * v_i**2
    e_s = eta_ * e_k
    tau = q_ / (2.0 * math.pi * f)  # e-folding time of the seismic energy
    fill = radius**2 / (math.pi**2 * k_s)  # diffusion time across the body
    assumptions = [
        f"seismic energy = η·½·m·v² with η = {eta_:.3g} (Richardson et al. 2005)",
        f"energy decays as exp(-2πft/Q), τ = Q/(2πf) = {tau:.3g} s (f = {f:g} Hz, Q = {q_:g})",
        "crater slope |∇H| ~ H/D and a flowing layer ~ the crater depth (paper's mass balance)",
        "NDT law (lab-validated at v_vib = 10-200 mm/s, Γ of a few) applied to regolith at "
        "asteroid Γ; assumes a dense fluidised flow, not a granular gas",
    ]
    if fill <= tau:
        regime = "global-reverberation"
        dist = None
        v = math.sqrt(2.0 * e_s / mass)
        assumptions.append(
            f"global reverberation: the wave field fills the body (R²/(π²K_s) = {fill:.3g} s "
            f"≤ τ) and V = √(2E_s/M)"
        )
        if distance is not None:
            assumptions.append("distance ignored: the whole body shakes alike")
    else:
        regime = "distance-attenuation"
        if distance is None:
            dist = math.pi * math.sqrt(k_s * tau)
            how = "default: diffusion length π√(K_s·τ)"
        else:
            dist = _positive(distance, "length", "distance")
            how = "given"
        if dist > 2.0 * radius:
            raise ParameterError(
                f"distance: {dist:g} m is beyond the body's diameter ({2 * radius:g} m)"
            )
        t_l = dist**2 / (math.pi**2 * k_s)
        m_l = min(mass, rho_t * 2.0 * math.pi / 3.0 * dist**3)
        v = math.sqrt(2.0 * e_s * math.exp(-t_l / tau) / m_l)
        assumptions.append(
            f"distance attenuation (R²/(π²K_s) = {fill:.3g} s > τ) at l = {dist:.4g} m ({how}): "
            "E(l) = E_s·exp(-2πf·l²/(π²K_s·Q)) shared by the hemisphere of radius l"
        )
    if v_seis is not None:
        v = _positive(v_seis, "speed", "v_seis")
        assumptions.append("V_seis given directly")
    gamma = 2.0 * math.pi * f * v / g
    if t_seis is not None:
        t = _positive(t_seis, "time", "t_seis")
        assumptions.append("T_seis given directly")
    else:
        t = tau
        if gamma > 1.0:
            t_fluid = 2.0 * tau * math.log(gamma)  # amplitude ∝ exp(-t/2τ) reaches Γ = 1
            if t_fluid < tau:
                t = t_fluid
                assumptions.append("T_seis shortened to the time Γ stays above 1")
    v_escape = math.sqrt(2.0 * g * radius)  # = √(2GM/R) for the point-mass gravity
    if v > v_escape:
        assumptions.append(
            f"V_seis = {v:.3g} m/s exceeds the escape speed √(2gR) = {v_escape:.3g} m/s: "
            "regolith would be launched off the body, the estimate is not meaningful"
        )
    if not (NDT_VALIDATED_V_VIB[0] * 0.999 <= v <= NDT_VALIDATED_V_VIB[1]):
        assumptions.append(
            f"V_seis = {v:.3g} m/s is outside the NDT law's tested 10-200 mm/s (extrapolated)"
        )

    x2 = (s / mu_) ** 2
    correction = 1.0 / (1.0 - x2) - 1.0
    model = "linear" if x2 < tol else "full-ndt"
    law_name = "linear" if model == "linear" else "ndt"
    d_cra = float(_law.mobility(c_, v, mu_) * _law.phi(s, mu_, delta=0.0, law=law_name) * t)
    assumptions.append(
        f"{model} NDT: (|∇H|/μ)² = {x2:.3g} {'<' if model == 'linear' else '≥'} tolerance "
        f"{tol:g}; nonlinear correction {correction:.2%}"
        + (" neglected" if model == "linear" else " applied")
    )

    erased = gamma > 1.0
    reason = ""
    if not erased:
        reason = (
            f"Γ = {gamma:.3g} ≤ 1: the shaking does not lift the regolith against gravity, "
            "no fluidisation, nothing is erased"
        )
        d_cra = 0.0

    crater_q = None
    n_impacts = None
    if crater is not None:
        d_target = _positive(crater, "length", "crater")
        crater_q = d_target * u.m
        if erased:
            n_impacts = d_target / d_cra
        assumptions.append(
            "impacts to erase = D_crater / D_cra: erasure accumulates additively (D grows "
            "linearly with the total shaking time of identical impacts)"
        )

    return CraterErasure(
        erased_crater_diameter=d_cra * u.m,
        erased=erased,
        reason=reason,
        v_seis=v * u.m / u.s,
        t_seis=t * u.s,
        gamma=gamma * u.dimensionless_unscaled,
        regime=regime,
        model=model,
        correction=correction,
        eta=eta_,
        body=b.name,
        impactor_diameter=d_i * u.m,
        impactor_mass=m_i * u.kg,
        impact_speed=v_i * u.m / u.s,
        impact_energy=e_k * u.J,
        seismic_energy=e_s * u.J,
        frequency=f * u.Hz,
        quality_factor=q_,
        decay_time=tau * u.s,
        fill_time=fill * u.s,
        distance=None if dist is None else dist * u.m,
        gravity=g * u.m / u.s**2,
        c=c_,
        mu=mu_,
        slope=s,
        crater_diameter=crater_q,
        impacts_to_erase=n_impacts,
        assumptions=tuple(assumptions),
    )


def implied_eta(
    v_seis: u.Quantity = 1.0e-2 * u.m / u.s,
    impactor: u.Quantity = 4.0 * u.m,
    body: str | Body = DEFAULT_BODY,
    impact_speed: u.Quantity | None = None,
    impactor_density: u.Quantity | None = None,
) -> float:
    """Return the seismic efficiency η that gives ``v_seis`` by global reverberation.

    η = ½·M·V² / (½·m_i·v_i²).  With the defaults (the paper's 4 m impactor on Itokawa,
    V_seis = 1e-2 m/s, 5 km/s, 3000 kg/m³) this is ≈ 1.4e-6.

    Examples
    --------
    >>> round(implied_eta() * 1e6, 2)
    1.4
    """
    b = get_body(body)
    v = _positive(v_seis, "speed", "v_seis")
    d_i = _positive(impactor, "length", "impactor")
    v_i = _positive(b.impact_speed if impact_speed is None else impact_speed,
                    "speed", "impact_speed")
    rho_i = _positive(DEFAULTS["impactor_density"] if impactor_density is None
                      else impactor_density, "mass density", "impactor_density")
    m_i = rho_i * math.pi / 6.0 * d_i**3
    return float(b.mass.to_value(u.kg) * v**2 / (m_i * v_i**2))


# --------------------------------------------------------------------------- sweep


def sweep(impactor_diameters: u.Quantity, **kwargs: Any):
    """Evaluate :func:`erased_crater` over impactor diameters.

    Parameters
    ----------
    impactor_diameters : Quantity [length], 1-D
        Impactor diameters.
    **kwargs
        Passed to :func:`erased_crater` (``body``, ``slope``, ...).

    Returns
    -------
    xarray.Dataset
        Dim ``impactor_diameter`` (m); variables ``erased_crater_diameter`` (m, 0 where
        nothing is erased), ``v_seis`` (m/s), ``t_seis`` (s), ``gamma`` (1), ``erased``,
        ``regime``, ``model`` and, with ``crater=``, ``impacts_to_erase``.  Floats with a
        ``units`` attribute (Quantities do not survive xarray).

    Examples
    --------
    >>> import astropy.units as u
    >>> ds = sweep([1, 4, 16] * u.m)
    >>> ds.erased_crater_diameter.attrs["units"]
    'm'
    """
    import xarray as xr

    if not isinstance(impactor_diameters, u.Quantity):
        raise ParameterError(
            "impactor_diameters: pass an astropy Quantity array of lengths, e.g. [1, 4] * u.m"
        )
    if not impactor_diameters.unit.is_equivalent(u.m):
        raise UnitError(f"impactor_diameters: unit {impactor_diameters.unit} is not a length")
    d = np.atleast_1d(impactor_diameters.to_value(u.m)).astype(float)
    if d.ndim != 1 or d.size == 0:
        raise ParameterError("impactor_diameters: give a non-empty 1-D array")
    results = [erased_crater(x * u.m, **kwargs) for x in d]
    first = results[0]

    def col(name: str, unit: str) -> np.ndarray:
        return np.array([getattr(r, name).to_value(unit) for r in results], dtype=float)

    data = {
        "erased_crater_diameter": (col("erased_crater_diameter", "m"), "m",
                                   "largest crater erased by one impact"),
        "v_seis": (col("v_seis", "m/s"), "m/s", "peak seismic ground velocity"),
        "t_seis": (col("t_seis", "s"), "s", "shaking duration"),
        "gamma": (col("gamma", ""), "1", "peak ground acceleration over gravity"),
        "seismic_energy": (col("seismic_energy", "J"), "J", "seismic energy"),
    }
    ds = xr.Dataset(
        {k: ("impactor_diameter", v, {"units": unit, "long_name": ln})
         for k, (v, unit, ln) in data.items()},
        coords={"impactor_diameter": ("impactor_diameter", d,
                                      {"units": "m", "long_name": "impactor diameter"})},
    )
    ds["erased"] = ("impactor_diameter", np.array([r.erased for r in results]),
                    {"long_name": "shaking fluidises the surface (Gamma > 1)"})
    ds["regime"] = ("impactor_diameter", np.array([r.regime for r in results]))
    ds["model"] = ("impactor_diameter", np.array([r.model for r in results]))
    if first.crater_diameter is not None:
        n = np.array([np.nan if r.impacts_to_erase is None else r.impacts_to_erase
                      for r in results], dtype=float)
        ds["impacts_to_erase"] = ("impactor_diameter", n,
                                  {"units": "1", "long_name": "impacts needed to erase crater"})
        ds.attrs["crater_diameter_m"] = float(first.crater_diameter.to_value(u.m))
    ds.attrs.update({
        "body": first.body,
        "c": first.c,
        "mu": first.mu,
        "slope": first.slope,
        "eta": first.eta,
        "source": "ndt_xr.crater.sweep (Tsuji, Otsuki & Katsuragi 2018 estimate)",
    })
    return ds


#: The crater sweep under an unambiguous name (``ndt_xr.crater_sweep`` at package level;
#: ``ndt-xr sweep`` is a different thing: a table of simulations).
crater_sweep = sweep


# --------------------------------------------------------------------------- simulation

#: Rim height over crater depth of fresh simple craters: 0.036 D / 0.196 D ≈ 0.18
#: (Pike 1977, lunar simple craters), applied here to the chosen depth.
RIM_TO_DEPTH = 0.036 / 0.196


@dataclass(frozen=True)
class CraterRelaxation:
    """Result of :func:`relax_crater`.

    Attributes
    ----------
    estimate : CraterErasure
        The order-of-magnitude estimate the simulation is compared with.
    crater_diameter, crater_depth : Quantity [m]
    depth_erased_fraction : float
        1 − (final depth / initial depth), depth measured from the pre-impact surface
        down to the floor at r = 0.
    estimated_fraction : float
        min(1, D_cra / D): the estimate's prediction under additive erasure.
    volume_balance : float
        max over time of |V(t) + outflow(t) − V(0)| / V(0) (0 for exact conservation).
    shaking : str
        ``"constant"`` (V_seis for T_seis) or ``"decay"`` (V_seis·e^{-t/2τ} while Γ > 1).
    profiles : xarray.Dataset or None
        The simulator's output (mm, s), None when nothing was simulated (Γ ≤ 1).
    """

    estimate: CraterErasure
    crater_diameter: u.Quantity
    crater_depth: u.Quantity
    depth_erased_fraction: float
    estimated_fraction: float
    volume_balance: float
    shaking: str
    duration: u.Quantity
    profiles: Any = None
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-able summary (quantities as ``{"value", "unit"}``)."""
        return {
            "crater_diameter": {"value": float(self.crater_diameter.to_value(u.m)), "unit": "m"},
            "crater_depth": {"value": float(self.crater_depth.to_value(u.m)), "unit": "m"},
            "depth_erased_fraction": self.depth_erased_fraction,
            "estimated_fraction": self.estimated_fraction,
            "volume_balance": self.volume_balance,
            "shaking": self.shaking,
            "duration": {"value": float(self.duration.to_value(u.s)), "unit": "s"},
            "notes": list(self.notes),
        }


def crater_profile(r_mm: np.ndarray, diameter_mm: float, depth_mm: float,
                   rim_mm: float, base_mm: float) -> np.ndarray:
    """Return the layer thickness h(r) (mm) of a bowl-shaped crater with a raised rim.

    Inside the rim radius R = D/2 a paraboloid from the floor (depth H below the pre-impact
    surface) to the rim crest (height ``rim`` above it); outside, a rim/ejecta blanket
    decaying as (R/r)³ (McGetchin et al. 1973 ejecta-thickness law).  ``base`` is the
    thickness of the layer below the floor, so h ≥ ``base`` > 0 everywhere.

    Parameters
    ----------
    r_mm : ndarray
        Radii (mm).
    diameter_mm, depth_mm, rim_mm, base_mm : float
        Rim-crest diameter D, depth H, rim height, layer below the floor (mm).

    Returns
    -------
    ndarray
        h(r) in mm.
    """
    r = np.asarray(r_mm, dtype=float)
    big_r = 0.5 * diameter_mm
    x = r / big_r
    inside = (depth_mm + rim_mm) * x**2 - depth_mm
    with np.errstate(divide="ignore"):
        outside = rim_mm * np.where(x > 0, 1.0 / np.maximum(x, 1e-300) ** 3, 0.0)
    z = np.where(x <= 1.0, inside, outside)
    return base_mm + depth_mm + z


def relax_crater(
    estimate: CraterErasure,
    crater_diameter: u.Quantity | None = None,
    *,
    depth_ratio: float | None = None,
    rim_ratio: float = RIM_TO_DEPTH,
    base_depth: u.Quantity | None = None,
    shaking: str | Callable[[np.ndarray], np.ndarray] = "constant",
    duration: u.Quantity | None = None,
    n_r: int = 121,
    n_times: int = 11,
    domain: float = 4.0,
    accuracy: str = "default",
) -> CraterRelaxation:
    """Relax an axisymmetric crater under the estimate's shaking with :func:`ndt_xr.simulate`.

    Parameters
    ----------
    estimate : CraterErasure
        From :func:`erased_crater`; supplies c, μ, V_seis, T_seis, f, τ and Γ.
    crater_diameter : Quantity [length], optional
        Rim-crest diameter D; default the estimate's erased diameter D_cra.
    depth_ratio : float, optional
        H/D; default the estimate's slope |∇H| (the paper's |∇H| ~ H/D).
    rim_ratio : float, default 0.18
        Rim height over depth (Pike 1977).
    base_depth : Quantity [length], optional
        Thickness of the mobile layer below the crater floor; default the crater depth H
        (the paper's mass balance lets a layer ~H flow).
    shaking : {"constant", "decay"} or callable
        ``"constant"``: v_vib = V_seis for T_seis (the estimate's assumption);
        ``"decay"``: v_vib = V_seis·exp(-t/2τ) while Γ(t) > 1, up to 8τ;
        a callable ``g(t_seconds) -> array ≥ 0``: v_vib = V_seis·g(t) (any time history).
    duration : Quantity [time], optional
        Simulated time; default T_seis (constant, callable) or min(2τ·ln Γ, 8τ) (decay).
    n_r, n_times : int
        Radial nodes on [0, ``domain``·D/2] and output times.
    domain : float, default 4
        Outer radius in crater radii; there h is held at its initial value.
    accuracy : str
        Passed to :func:`ndt_xr.simulate`.

    Returns
    -------
    CraterRelaxation

    Raises
    ------
    ParameterError
        For invalid geometry or ``shaking``.
    """
    if not isinstance(estimate, CraterErasure):
        raise ParameterError("estimate: pass the result of erased_crater(...)")
    if not callable(shaking) and shaking not in ("constant", "decay"):
        raise ParameterError(
            f"shaking: {shaking!r} must be 'constant', 'decay' or a callable g(t)")
    label = "custom" if callable(shaking) else shaking
    t_sim = None if duration is None else _positive(duration, "time", "duration")
    if crater_diameter is None:
        if not estimate.erased:
            diameter = 1.0  # nominal 1 m crater; nothing moves anyway
        else:
            diameter = float(estimate.erased_crater_diameter.to_value(u.m))
    else:
        diameter = _positive(crater_diameter, "length", "crater_diameter")
    ratio = estimate.slope if depth_ratio is None else _positive(depth_ratio, "dimensionless",
                                                                 "depth_ratio")
    if ratio >= 0.5:
        raise ParameterError(f"depth_ratio: {ratio:g} must be below 0.5 (a bowl)")
    rim = float(rim_ratio)
    if not (0 <= rim < 1):
        raise ParameterError(f"rim_ratio: {rim:g} must be in [0, 1)")
    if n_r < 21 or n_times < 2:
        raise ParameterError("n_r must be ≥ 21 and n_times ≥ 2")
    depth = ratio * diameter
    base = depth if base_depth is None else _positive(base_depth, "length", "base_depth")
    notes = [
        f"bowl (paraboloid) of D = {diameter:.4g} m, H = {depth:.4g} m, rim {rim:.2f}·H, "
        f"ejecta ∝ (R/r)³, mobile layer {base:.4g} m below the floor",
    ]
    est_fraction = 0.0 if not estimate.erased else min(
        1.0, float(estimate.erased_crater_diameter.to_value(u.m)) / diameter)
    tau = float(estimate.decay_time.to_value(u.s))
    t_seis = float(estimate.t_seis.to_value(u.s))
    gamma0 = float(estimate.gamma.to_value(u.one))
    if not estimate.erased:
        return CraterRelaxation(
            estimate=estimate, crater_diameter=diameter * u.m, crater_depth=depth * u.m,
            depth_erased_fraction=0.0, estimated_fraction=0.0, volume_balance=0.0,
            shaking=label, duration=0.0 * u.s, profiles=None,
            notes=(*notes, f"not simulated: {estimate.reason}"),
        )

    from .schema import make_profiles
    from .simulate import simulate

    if callable(shaking):
        t_end = t_seis
        modulation = shaking
        notes.append("v_vib(t) = V_seis·g(t) with the given g")
    elif shaking == "constant":
        t_end = t_seis
        modulation = None
    else:
        t_gamma1 = 2.0 * tau * math.log(gamma0)
        t_end = min(t_gamma1, 8.0 * tau)

        def modulation(t: np.ndarray) -> np.ndarray:
            t = np.asarray(t, dtype=float)
            g = np.exp(-t / (2.0 * tau))
            return np.where(gamma0 * g > 1.0, g, 0.0)

        notes.append(f"v_vib(t) = V_seis·exp(-t/2τ), τ = {tau:.3g} s, while Γ(t) > 1")

    d_mm = diameter * 1e3
    r0 = domain * 0.5 * d_mm
    r = np.linspace(0.0, r0, n_r)
    h_init = crater_profile(r, d_mm, depth * 1e3, rim * depth * 1e3, base * 1e3)
    if t_sim is not None:
        t_end = t_sim
    time = np.linspace(0.0, t_end, n_times)
    h = np.full((1, n_times, n_r), np.nan)
    h[0, 0] = h_init
    f = float(estimate.frequency.to_value(u.Hz))
    v_mm = float(estimate.v_seis.to_value(u.mm / u.s))
    like = make_profiles(
        h, r, time,
        amplitude=v_mm / (2.0 * math.pi * f), frequency=f, mu=estimate.mu,
        r0=r0, h0=float(h_init[-1]),
        attrs={"title": "crater relaxation scene (ndt_xr.crater.relax_crater)"},
    )
    # solver nodes = output radii: the default 0.25 mm spacing would mean ~1e5 nodes for a
    # metre-sized crater, while the profile is smooth on the crater's own scale.
    out = simulate(like, estimate.c, modulation=modulation, accuracy=accuracy,
                   resolution=r0 / (n_r - 1))
    h_out = np.asarray(out["h"].isel(run=0).values, dtype=float)
    surface = base * 1e3 + depth * 1e3  # pre-impact surface level (mm)
    depth_end = surface - h_out[-1, 0]
    fraction = 1.0 - depth_end / (depth * 1e3)
    vol = np.asarray(out["volume"].isel(run=0).values, dtype=float)
    outflow = np.asarray(out["outflow_volume"].isel(run=0).values, dtype=float)
    balance = float(np.max(np.abs(vol + outflow - vol[0])) / vol[0])
    return CraterRelaxation(
        estimate=estimate,
        crater_diameter=diameter * u.m,
        crater_depth=depth * u.m,
        depth_erased_fraction=float(fraction),
        estimated_fraction=est_fraction,
        volume_balance=balance,
        shaking=label,
        duration=t_end * u.s,
        profiles=out,
        notes=tuple(notes),
    )

