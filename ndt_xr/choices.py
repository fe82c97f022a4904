"""The named choices of ndt-xr: one registry per option, read by the API, the docs and the CLI.

Each tuple (or mapping) below is the only list of the values one option takes.  The
functions that take the option check against it, the documentation cites it, and the
command line refuses anything else with the list in its message.  This module imports
nothing beyond the standard library, so a wrong choice on the command line is refused
before the simulator, the analysis or the plotting modules are imported.

Registries that carry data of their own stay beside it: the bodies
(:data:`ndt_xr.planetary.bodies.BODIES`), the impactor populations
(:data:`ndt_xr.planetary.population.POPULATIONS`), the shaking durations
(:data:`ndt_xr.planetary.shaking.DURATIONS`) and the erasure laws
(:data:`ndt_xr.planetary.retention.LAWS`); their modules are light too.

Examples
--------
>>> from ndt_xr import choices
>>> choices.INTEGRATORS
('compiled', 'bdf', 'radau', 'euler')
>>> choices.ACCURACY_PRESETS["default"].resolution    # mm
0.25
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "ACCURACY_PRESETS",
    "DEFAULT_FIT_METHOD",
    "FIGURES",
    "FIT_METHODS",
    "FLUX_METHODS",
    "INTEGRATORS",
    "MODELS",
    "AccuracySetting",
]


@dataclass(frozen=True)
class AccuracySetting:
    """Numerical setting of one accuracy preset.

    Attributes
    ----------
    resolution : float
        Target node spacing of the solver grid, mm.
    rtol, atol : float
        Local error tolerances of the adaptive integrator (atol in mm).
    """

    resolution: float
    rtol: float
    atol: float


#: Accuracy presets of the simulator (``accuracy=``, ``--accuracy``).  The compiled
#: kernel controls its local error relative to the pile's relief max|h − h0|
#: (docs/numerics.md).  On the canonical scene (docs/benchmarks.md) "default" is within
#: ~1e-4 mm of a converged solution (within 2e-4 mm on every corner of the parameter box
#: of docs/numerics.md too), "fast" within ~1e-3 mm (like the paper's explicit scheme)
#: and "reference" within ~2e-6 mm.
#: ``resolution``/``rtol``/``atol`` given explicitly override the preset.
ACCURACY_PRESETS: dict[str, AccuracySetting] = {
    "fast": AccuracySetting(resolution=0.5, rtol=3e-4, atol=3e-6),
    "default": AccuracySetting(resolution=0.25, rtol=5e-5, atol=5e-7),
    "reference": AccuracySetting(resolution=0.05, rtol=1e-8, atol=1e-10),
}

#: Time integrators of the simulator (``method=``, ``ndt-xr simulate --method``): the
#: compiled Rosenbrock kernel, SciPy's implicit BDF and Radau, and the paper's explicit
#: scheme (:mod:`ndt_xr.physics.solver`).
INTEGRATORS = ("compiled", "bdf", "radau", "euler")

#: Models of the simulator's ladder, cheapest first (``model=``, ``--model``;
#: :mod:`ndt_xr.physics.models`).
MODELS = ("closed-form", "linear", "ndt", "ndt-jam")

#: Fit methods of c (``method=``, ``ndt-xr analyze --method``): "qh", the paper's q/h
#: against the slope; "simulation", the profiles h(r, t) themselves
#: (:mod:`ndt_xr.analysis.fit`).
FIT_METHODS = ("qh", "simulation")

#: The default fit method of :func:`ndt_xr.analyze` and ``ndt-xr analyze``: the
#: simulation fit, the estimator whose intervals meet the coverage targets at every level
#: of the coverage study (docs/inference.md); the paper's q/h is ``method="qh"``, and the
#: paper's figures (:mod:`ndt_xr.presentation.plot`) use it.
DEFAULT_FIT_METHOD = "simulation"

#: Flux estimates (``flux_method=``, ``--flux-method``): "paper", the paper's equation (1),
#: the integral of |Δh|; "net", the absolute value of the integral of Δh, the volume through
#: r by conservation (:mod:`ndt_xr.analysis.kinematics`).
FLUX_METHODS = ("paper", "net")

#: Figure kinds of :func:`ndt_xr.presentation.plot.save` and ``ndt-xr plot --kind``.
FIGURES = ("profiles", "flux", "collapse", "c-vs-vvib", "compare")
