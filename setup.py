"""Build step: compile the simulator kernel ahead of time, into the package (issue 9).

Everything else about the package is in ``pyproject.toml``.  ``pip install .`` builds a
wheel; this step also compiles the ahead-of-time kernel module of
``ndt_xr/physics/aot.py`` (``numba.pycc``, ~15 s) into the built package, where the
installed package looks for it, so a fresh environment's first single-run simulation
does not pay that compilation (the module's name is a key of the kernel's sources,
numba's and Python's versions and the CPU: a module that does not match is never used).
Without a C compiler, or with ``NDT_XR_NO_AOT=1``, the wheel is built without it, and the
module is compiled on first use instead, as before.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import types
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


def _compile_kernel(physics: Path) -> bool:
    """Run ``aot.build()`` of the built package's ``physics`` folder; return its result.

    ``aot.py`` and the kernel it compiles import nothing else from ndt-xr, so they are
    loaded as a package of their own (``ndt_xr/__init__.py`` needs xarray, which the
    build environment does not have).
    """
    name = "_ndt_xr_build_physics"
    package = types.ModuleType(name)
    package.__path__ = [str(physics)]
    sys.modules[name] = package
    spec = importlib.util.spec_from_file_location(f"{name}.aot", physics / "aot.py")
    aot = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = aot
    spec.loader.exec_module(aot)
    cache = os.environ.pop("NUMBA_CACHE_DIR", None)  # the module goes into the package
    try:
        return aot.build()
    finally:
        if cache is not None:
            os.environ["NUMBA_CACHE_DIR"] = cache


class BuildWithKernel(build_py):
    """``build_py``, then the ahead-of-time kernel (skipped, with a message, if it fails)."""

    def run(self) -> None:
        super().run()
        if os.environ.get("NDT_XR_NO_AOT"):
            return
        physics = Path(self.build_lib) / "ndt_xr" / "physics"
        try:
            built = _compile_kernel(physics)
        except Exception as exc:  # no numba or no compiler: compiled on first use instead
            print(f"ndt-xr: kernel not compiled ahead of time ({type(exc).__name__}: {exc})")
            built = False
        # keep the module only: a failed build leaves a marker that would stop the
        # installed package retrying, and numba's cache of the kernel compiled here names
        # this build's stand-in package, which the installed package cannot import
        for leftover in (physics / "__pycache__").glob("*"):
            if leftover.suffix in (".failed", ".nbi", ".nbc", ".pyc"):
                leftover.unlink()
        print(f"ndt-xr: ahead-of-time kernel {'compiled' if built else 'not compiled'}")


setup(cmdclass={"build_py": BuildWithKernel})
