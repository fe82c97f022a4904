"""Shared helpers of the benchmarks: machine description, timing, the error measure."""

from __future__ import annotations

import datetime as _dt
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

DOCS = Path(__file__).resolve().parent.parent / "docs"


def machine() -> str:
    """One markdown line describing the machine and the software versions."""
    import scipy
    import xarray

    import ndt_xr

    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count()
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return (f"{stamp}; {cpu}; nproc = {usable}; Python {platform.python_version()}, "
            f"NumPy {np.__version__}, SciPy {scipy.__version__}, xarray {xarray.__version__}, "
            f"ndt-xr {ndt_xr.__version__}")


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score 95 % interval of a binomial proportion k/n (Wilson 1927)."""
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def timed(fn: Callable[[], object], repeat: int = 1) -> tuple[object, float]:
    """Return (result of the last call, best wall time over ``repeat`` calls in s)."""
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, float(best)


def max_error(sim, ref) -> float:
    """Max |Δh| over output times after the first and all output radii, mm."""
    return float(np.nanmax(np.abs(sim["h"].values[:, 1:] - ref["h"].values[:, 1:])))


def converged(like, c):
    """The converged reference of the benchmarks: dr = 0.0125 mm, rtol 1e-10, atol 1e-12."""
    import ndt_xr

    return ndt_xr.simulate(like, c, resolution=0.0125, rtol=1e-10, atol=1e-12)


#: The line of a generated page after which the page is written by hand (kept when the
#: page is regenerated).
HAND_WRITTEN = "<!-- written by hand below this line: kept when the page is regenerated -->"


def write_generated(path: Path, text: str) -> None:
    """Write the generated ``text`` to ``path``, keeping its hand-written part (if any).

    The hand-written part is everything from the :data:`HAND_WRITTEN` line on.
    """
    kept = ""
    if path.exists():
        old = path.read_text()
        if HAND_WRITTEN in old:
            kept = old[old.index(HAND_WRITTEN):]
    path.write_text(text.rstrip("\n") + "\n\n" + kept if kept else text)
