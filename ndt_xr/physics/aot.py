"""The kernel compiled ahead of time: a single run without numba's start-up (issue 13).

A process that simulates once pays numba's start-up before the cached kernel runs: the
import of numba (~0.3 s) and, on the first call, its compiler's registries and SciPy's
BLAS check (~0.5 s), measured; the run itself takes ~1 ms.  For such processes (the
command line) :func:`build` compiles the same kernel, :func:`ndt_xr.physics.kernel.
_integrate_run` looped over runs, ahead of time with ``numba.pycc`` into a small extension
module, and :func:`load` imports it without numba (~1 ms).  Same LLVM, same code, the host
CPU as target, like the JIT: the results are bit-identical (tests/test_aot.py).

The module is named after a key made of the kernel's source, numba's and Python's versions
and the CPU, and kept where numba keeps its cache (``NUMBA_CACHE_DIR``, else ``__pycache__``
next to the kernel when writable, else ``~/.cache/ndt-xr``); so a changed kernel, numba or
machine makes a new one and an old one is never used.  Building needs a C compiler and
takes ~10-20 s of CPU; like the JIT compilation it is done once, on the first single-run
simulation in a fresh environment (announced on stderr on a terminal; ``NDT_XR_NO_AOT=1``
turns the module off), or by ``python -m ndt_xr.physics.aot``; ``pip install`` compiles it
into the package already (``setup.py``), where it is found even when the package's folder
is read-only.  Without the module the JIT
kernel runs, as before.  A build that fails (no C compiler) leaves a marker, so it is not
retried for that key.  Batches (several runs) keep the JIT kernel: its ``prange`` uses
every core.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import os
import platform
import sys
import sysconfig
import tempfile
import threading
import warnings
from collections.abc import Callable
from pathlib import Path

__all__ = ["ENV_OFF", "build", "load", "module_path"]

ENV_OFF = "NDT_XR_NO_AOT"
_HERE = Path(__file__).resolve().parent
_SOURCES = ("kernel.py", "kernel_codes.py", "aot.py")
#: The exported function's signature: that of kernel.integrate_batch (C-contiguous arrays).
_SIGNATURE = ("void(f8[:,::1], f8[::1], f8[::1], f8[::1], f8[:,::1], i8, f8[::1], f8[::1], "
              "f8[::1], i8, f8, f8, i8, f8[:,:,::1], f8[:,::1], f8[:,::1], i8[::1], f8[::1])")
_LOADED: dict[str, Callable | None] = {}
_BUILD_LOCK = threading.Lock()


def _cpu() -> str:
    """The CPU model and features (Linux), else what ``platform`` knows."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return f"{platform.machine()} {platform.processor()}"
    keep = [line for line in text.splitlines()[:40]
            if line.startswith(("model name", "flags", "Features", "CPU part"))]
    return "\n".join(keep) or platform.machine()


@functools.lru_cache(maxsize=1)
def _key() -> str:
    """``<environment>_<source>`` (once per process, ~5 ms): numba's version, Python and the
    CPU; then the kernel's sources."""
    from importlib.metadata import version

    env = hashlib.sha256()
    for part in (version("numba"), sys.version, platform.machine(), _cpu()):
        env.update(part.encode())
    source = hashlib.sha256()
    for name in _SOURCES:
        source.update((_HERE / name).read_bytes())
    return f"{env.hexdigest()[:10]}_{source.hexdigest()[:10]}"


def _folder() -> Path:
    """``NUMBA_CACHE_DIR``, else ``__pycache__`` next to the kernel when it can be written
    there, else the user's cache folder (numba's own order)."""
    cache = os.environ.get("NUMBA_CACHE_DIR")
    if cache:
        return Path(cache) / "ndt_xr_aot"
    local = _HERE / "__pycache__"
    if os.access(local if local.is_dir() else _HERE, os.W_OK):
        return local
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ndt-xr"


def module_path() -> Path:
    """Where the module for this kernel, numba, Python and CPU is (or would be) kept."""
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    return _folder() / f"ndt_xr_kernel_{_key()}{suffix}"


def load() -> Callable | None:
    """The ahead-of-time kernel (``integrate_batch``'s arguments, runs in a loop), or None."""
    if os.environ.get(ENV_OFF):
        return None
    try:
        path = module_path()
    except OSError:  # pragma: no cover - unreadable sources: no ahead-of-time kernel
        return None
    shipped = _shipped(path.name)
    if not path.is_file() and shipped.is_file():
        path = shipped
    key = str(path)
    if key not in _LOADED:
        _LOADED[key] = _import(path)
    return _LOADED[key]


def _shipped(name: str) -> Path:
    """Where the installation compiled the module (setup.py): next to the kernel."""
    return _HERE / "__pycache__" / name


def _import(path: Path) -> Callable | None:
    if not path.is_file():
        return None
    name = path.name.split(".")[0]
    try:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module.integrate_serial
    except (ImportError, OSError, AttributeError):  # a damaged file: the JIT kernel runs
        return None


def _failed_marker(path: Path) -> Path:
    return path.with_name(path.name.split(".")[0] + ".failed")


def build(*, announce: bool = False) -> bool:
    """Compile the module if it is missing (once per key); return whether it is in place.

    Parameters
    ----------
    announce : bool
        Say so on stderr (when it is a terminal) before compiling.
    """
    with _BUILD_LOCK:  # one build per process at a time (dask threads may all ask)
        return _build(announce)


def _build(announce: bool) -> bool:
    path = module_path()
    if path.is_file() or load() is not None:  # (or the one the installation compiled)
        return load() is not None
    if _failed_marker(path).exists() or os.environ.get(ENV_OFF):
        return False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=path.parent, prefix=".ndt_xr_aot_") as tmp:
            if announce and sys.stderr is not None and sys.stderr.isatty():
                print("ndt-xr: compiling the simulator kernel for fast start-up (once, "
                      "~15 s)...", file=sys.stderr, flush=True)
            built = _compile(Path(tmp), path.name.split(".")[0])
            os.replace(built, path)  # atomic: a concurrent process sees all or nothing
        _remove_stale(path)
    except Exception as exc:  # no compiler, read-only folder, ...: keep the JIT kernel
        try:
            _failed_marker(path).write_text(f"{type(exc).__name__}: {exc}\n")
        except OSError:
            pass
        return False
    _LOADED.pop(str(path), None)
    return load() is not None


def _remove_stale(path: Path) -> None:
    """Remove the modules of earlier kernel sources built for this same environment (other
    environments sharing the folder keep theirs: no rebuilding in turns)."""
    env = path.name.split(".")[0].rsplit("_", 1)[0]  # ndt_xr_kernel_<environment>
    suffix = path.name[path.name.index("."):]
    for old in path.parent.glob(f"{env}_*{suffix}"):
        if old != path:
            with contextlib.suppress(OSError):
                old.unlink()


def _compile(folder: Path, name: str) -> Path:
    with warnings.catch_warnings():  # numba.pycc is "pending deprecation" (numba 0.57+)
        warnings.simplefilter("ignore")
        return _compile_quietly(folder, name)


def _compile_quietly(folder: Path, name: str) -> Path:
    import numba
    from numba.pycc import CC  # needs setuptools (a dependency for that reason)

    from . import kernel

    @numba.njit
    def integrate_serial(h_init, h_edge, dr, kmob, par, law, t_out, g_t, g_v, modulated,
                         rtol, atol, max_steps, out_h, out_q, stats, status, reg_time):
        for i in range(h_init.shape[0]):
            st, reg = kernel._integrate_run(
                h_init[i], h_edge[i], dr[i], kmob[i], par[i], law, t_out, g_t, g_v,
                modulated, rtol, atol, max_steps, out_h[i], out_q[i], stats[i])
            status[i] = st
            reg_time[i] = reg

    cc = CC(name)
    cc.output_dir = str(folder)
    cc.target_cpu = "host"  # as the JIT: same instructions, same numbers
    cc.verbose = False
    cc.export("integrate_serial", _SIGNATURE)(integrate_serial)
    cc.compile()
    (built,) = [p for p in folder.iterdir() if p.name.startswith(name + ".")]
    return built


if __name__ == "__main__":  # python -m ndt_xr.physics.aot
    ok = build(announce=True)
    print(f"{module_path()}: {'ready' if ok else 'not built (the JIT kernel is used)'}")
    sys.exit(0 if ok else 1)
