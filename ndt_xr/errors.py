"""The project's exception hierarchy.

Every error that ndt-xr raises on purpose derives from :class:`NDTError`, so a
caller (the CLI among them) can catch one class and print a one-line message.
Each subclass also derives from the built-in exception a Python user would
expect (``ValueError``, ``OSError``), so ``except ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "CoordinateMismatchError",
    "NDTError",
    "ParameterError",
    "ProfileIOError",
    "ProfileSchemaError",
    "SolverError",
    "StabilityError",
    "UnitError",
]


class NDTError(Exception):
    """Base class of all errors raised deliberately by ndt-xr."""


class ProfileSchemaError(NDTError, ValueError):
    """A dataset does not follow the profiles schema.

    The message names the variable, what is wrong and how to fix it.
    """


class UnitError(ProfileSchemaError):
    """A ``units`` attribute is missing, unparsable or of the wrong physical type."""


class CoordinateMismatchError(NDTError, ValueError):
    """Two datasets that must share coordinates (``run``, ``time``, ``r``) do not."""


class ProfileIOError(NDTError, OSError):
    """A profiles file cannot be read or written (missing, not netCDF, exists already)."""


class ParameterError(NDTError, ValueError):
    """A physical or numerical parameter is out of its valid range."""


class SolverError(NDTError, RuntimeError):
    """The time integration could not reach the requested accuracy."""


class StabilityError(SolverError):
    """An explicit scheme's time step exceeds its stability bound."""
