"""ndt-xr: vibration-driven relaxation of granular piles on xarray.

The Nonlinear Diffusion Transport (NDT) model of Tsuji, Otsuki & Katsuragi,
Phys. Rev. Lett. 120, 128001 (2018), as a library: a profiles data model
``h(run, time, r)``, netCDF I/O, a simulator whose output has the same schema, the
``ds.ndt`` analysis accessor, and an asteroid crater-erasure estimator.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

from . import accessor as _accessor  # noqa: F401  (registers ds.ndt)
from .analysis import analyze, fit_c, flux, kinematics, slope, velocity
from .campaign import open_campaign, simulate_campaign, simulate_like, write_campaign
from .compare import compare
from .crater import CraterErasure, crater_sweep, erased_crater, relax_crater
from .errors import (
    CoordinateMismatchError,
    NDTError,
    ParameterError,
    ProfileIOError,
    ProfileSchemaError,
    SolverError,
    StabilityError,
    UnitError,
)
from .io import open_profiles, save_profiles
from .models import (
    MODELS,
    choose_model,
    closed_form,
    fit_s_jam,
    relaxation_time,
    simulate_model,
    validated_range_warnings,
)
from .scenes import CANONICAL_SCENE, cone, initial_from, paper_pile
from .schema import (
    canonical,
    disk_radius,
    edge_height,
    make_profiles,
    peak_acceleration,
    validate,
    vibration_velocity,
)
from .simulate import ACCURACY_PRESETS, simulate

try:
    __version__ = _version("ndt-xr")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = [
    "ACCURACY_PRESETS",
    "CANONICAL_SCENE",
    "MODELS",
    "CoordinateMismatchError",
    "CraterErasure",
    "NDTError",
    "ParameterError",
    "ProfileIOError",
    "ProfileSchemaError",
    "SolverError",
    "StabilityError",
    "UnitError",
    "__version__",
    "analyze",
    "canonical",
    "choose_model",
    "closed_form",
    "compare",
    "cone",
    "crater_sweep",
    "disk_radius",
    "edge_height",
    "erased_crater",
    "fit_c",
    "fit_s_jam",
    "flux",
    "initial_from",
    "kinematics",
    "make_profiles",
    "open_campaign",
    "open_profiles",
    "paper_pile",
    "peak_acceleration",
    "relax_crater",
    "relaxation_time",
    "save_profiles",
    "simulate",
    "simulate_campaign",
    "simulate_like",
    "simulate_model",
    "slope",
    "validate",
    "validated_range_warnings",
    "velocity",
    "vibration_velocity",
    "write_campaign",
]
