"""Campaigns at scale: many runs as one dask-chunked profiles dataset.

A *campaign* is a profiles dataset ``h(run, time, r)`` too large to hold in memory, or
spread over many files.  This module

* opens many profiles files as one dataset chunked along ``run`` (:func:`open_campaign`),
  with ``time`` and ``r`` whole in every chunk and dask chunks aligned with the files'
  disk chunks;
* builds lazy simulated campaigns from a parameter table (:func:`simulate_campaign`) or
  from a chunked ``like`` dataset (:func:`simulate_like`), each dask task simulating a
  whole chunk of runs with the vectorised solver;
* writes lazy datasets to netCDF chunk by chunk, as one file or one file per chunk
  (:func:`write_campaign`), and computes them with a progress display
  (:func:`compute`).

Library code never names a scheduler: it calls ``.compute()``/``.persist()`` and
whatever the user set up runs them — the local threaded scheduler by default, or a
``dask.distributed`` client (``Client(LocalCluster(...))``, ``Client("tcp://...")``,
dask-jobqueue).  Only the *progress display* looks at which one is active, because
:class:`dask.diagnostics.ProgressBar` works with local schedulers only and
:func:`distributed.progress` with a client only.

Per-run parameters (``amplitude``, ``frequency``, ``mu``, ``material``, ``r0``, ``h0``
and other variables over ``run`` alone) are small and are held in memory; ``h`` and
other variables over ``time`` or ``r`` stay lazy.  So building an analysis graph reads
no height at all, and the per-condition grouping (which needs the labels) costs nothing.
"""

from __future__ import annotations

import contextlib
import glob as _glob
import itertools
import math
import os
import re
import sys
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import xarray as xr

from .errors import CoordinateMismatchError, ParameterError, ProfileIOError, ProfileSchemaError
from .io import ENGINE, _encoding, _file_mode, no_gc_during_opens
from .schema import canonical

__all__ = [
    "DEFAULT_CHUNK_MB",
    "DEFAULT_CHUNK_RUNS",
    "PARAMETER_COLUMNS",
    "active_client",
    "compute",
    "open_campaign",
    "parameter_table",
    "progress",
    "resolve_paths",
    "run_chunks",
    "simulate_campaign",
    "simulate_like",
    "write_campaign",
]

#: Target size of one dask chunk of ``h`` when ``chunks="auto"`` [MB].
DEFAULT_CHUNK_MB = 64.0
#: Runs per task of a simulation sweep (vectorised solver batch).
DEFAULT_CHUNK_RUNS = 250

_GLOB_CHARS = re.compile(r"[*?\[]")


# ---------------------------------------------------------------------- opening


def resolve_paths(paths_or_glob: str | os.PathLike | Iterable[str | os.PathLike]) -> list[Path]:
    """Expand a path, a glob, a folder or a list of them into a list of files.

    Globs are expanded and sorted (so ``run_*.nc`` gives a reproducible run order);
    a folder stands for the ``*.nc`` files in it; explicit paths keep their order.

    Parameters
    ----------
    paths_or_glob : str, path-like, or iterable of them
        ``"campaign/*.nc"``, ``["a.nc", "b.nc"]``, ``Path("parts/")``, ...

    Returns
    -------
    list of pathlib.Path

    Raises
    ------
    ProfileIOError
        A glob matches nothing or an explicit file does not exist.
    """
    items = [paths_or_glob] if isinstance(paths_or_glob, str | os.PathLike) else list(paths_or_glob)
    if not items:
        raise ProfileIOError("no files given; give one or more profiles files or a glob")
    out: list[Path] = []
    for item in items:
        text = os.fspath(item)
        if _GLOB_CHARS.search(text) and not Path(text).exists():
            found = sorted(_glob.glob(text))
            if not found:
                raise ProfileIOError(f"{text}: the glob matches no file; check the pattern")
            out.extend(Path(f) for f in found)
        elif Path(text).is_dir():
            found = sorted(Path(text).glob("*.nc"))
            if not found:
                raise ProfileIOError(f"{text}: folder holds no .nc file")
            out.extend(found)
        else:
            if not Path(text).exists():
                raise ProfileIOError(f"{text}: no such file; check the path")
            out.append(Path(text))
    return out


def _scalar(ds: xr.Dataset, name: str) -> float | None:
    if name in ds.variables and ds[name].ndim == 0:
        return float(ds[name].values)
    return None


def _read_header(path: Path) -> tuple[xr.Dataset, Any]:
    """Return a light dataset of ``path`` (small variables read, big ones as lazy zeros).

    The file is read with :mod:`netCDF4` directly and closed at once, outside xarray's
    file cache (a header check needs no cached handle); string variables (labels) are
    not read here.  Returns the dataset and the disk chunk sizes of ``h``.
    """
    import dask.array as da
    import netCDF4

    if not path.exists():
        raise ProfileIOError(f"{path}: no such file; check the path")
    try:
        nc = netCDF4.Dataset(path, mode="r")
    except OSError as exc:
        raise ProfileIOError(
            f"{path}: not a readable netCDF file ({type(exc).__name__}); give a netCDF "
            "profiles file (see 'ndt-xr import' for profiler exports)") from exc
    try:
        variables: dict[str, Any] = {}
        for name, var in nc.variables.items():
            attrs = {k: var.getncattr(k) for k in var.ncattrs() if not k.startswith("_")}
            big = ("time" in var.dimensions or "r" in var.dimensions) and var.ndim > 1
            if big:
                data = da.zeros(var.shape, dtype=var.dtype, chunks=var.shape)
            elif var.dtype is str or np.dtype(var.dtype).kind in "SUO":
                # labels are checked on the combined dataset: reading variable-length
                # strings through a second handle of a file that is open elsewhere
                # crashed netCDF4 1.7.5 (segmentation fault on a later open).  Character
                # arrays (how save_profiles stores labels) drop their string-length dim.
                dims = var.dimensions
                if np.dtype(var.dtype).kind == "S" and len(dims) >= 1 and dims[-1] not in (
                        "run", "time", "r"):
                    dims = dims[:-1]
                shape = tuple(nc.dimensions[d].size for d in dims)
                data = (np.arange(shape[0]) if len(shape) == 1 else
                        np.zeros(shape, dtype=int)).astype(str)
                variables[name] = xr.Variable(dims, data, attrs)
                continue
            else:
                data = var[...]
                data = np.ma.filled(data, np.nan) if np.ma.isMaskedArray(data) and \
                    data.dtype.kind == "f" else np.asarray(data)
            variables[name] = xr.Variable(var.dimensions, data, attrs)
        chunking = nc.variables["h"].chunking() if "h" in nc.variables else None
        coords = {k: v for k, v in variables.items() if v.dims == (k,)}
        data_vars = {k: v for k, v in variables.items() if k not in coords}
        ds = xr.Dataset(data_vars, coords=coords)
        if "h" in ds.variables:
            ds["h"].encoding["dims"] = ds["h"].dims
        return ds, chunking
    finally:
        nc.close()


def _file_summary(path: Path) -> dict[str, Any]:
    """Validate one file (headers and small variables only) and return what must agree."""
    ds, chunking = _read_header(path)
    try:
        c = canonical(ds)
    except ProfileSchemaError as exc:
        raise type(exc)(f"{path}: {exc}") from None
    order = ds["h"].dims
    run_disk = int(chunking[order.index("run")]) if isinstance(chunking, list) else 1
    return {
        "path": path,
        "time": np.asarray(c["time"].values, dtype=float),
        "r": np.asarray(c["r"].values, dtype=float),
        "run": np.asarray(c["run"].values),
        "n_run": int(c.sizes["run"]),
        "itemsize": int(np.dtype(ds["h"].dtype).itemsize),
        "run_disk_chunk": max(1, run_disk),
        "r0": _scalar(c, "r0"),
        "h0": _scalar(c, "h0"),
    }


def _describe(values: np.ndarray, unit: str) -> str:
    return f"{values.size} values in [{values[0]:g}, {values[-1]:g}] {unit}"


def _check_shared(summaries: list[dict[str, Any]]) -> None:
    """Raise CoordinateMismatchError naming the first file whose time or r differs."""
    ref = summaries[0]
    seen: dict[Any, Path] = {}
    for s in summaries:
        for dim, unit in (("time", "s"), ("r", "mm")):
            a, b = ref[dim], s[dim]
            same = a.shape == b.shape and np.allclose(a, b, rtol=1e-9, atol=1e-12)
            if not same:
                detail = _describe(b, unit) + f", while {ref['path']} has " + _describe(a, unit)
                if a.shape == b.shape:
                    i = int(np.argmax(~np.isclose(a, b, rtol=1e-9, atol=1e-12)))
                    detail += f" (first difference at index {i}: {b[i]:g} vs {a[i]:g} {unit})"
                raise CoordinateMismatchError(
                    f"{s['path']}: its {dim} does not match the campaign's: {detail}; every "
                    f"file of a campaign must share time and r (resample it, or simulate on "
                    f"the shared coordinates)"
                )
        if s["run"].dtype.kind not in "SUO":
            for label in s["run"].tolist():
                if label in seen:
                    raise _duplicate(s["path"], label, seen[label])
                seen[label] = s["path"]


def _duplicate(path: Path, label: Any, other: Path) -> CoordinateMismatchError:
    return CoordinateMismatchError(
        f"{path}: run label {label!r} is also in {other}; run labels must be unique "
        "across the campaign (rename the runs of one file)")


def _check_labels(runs: np.ndarray, summaries: list[dict[str, Any]]) -> None:
    """Name the file of the first repeated run label of the combined dataset."""
    owner = np.repeat(np.arange(len(summaries)), [s["n_run"] for s in summaries])
    seen: dict[Any, int] = {}
    for label, k in zip(runs.tolist(), owner.tolist(), strict=True):
        if label in seen:
            raise _duplicate(summaries[k]["path"], label, summaries[seen[label]]["path"])
        seen[label] = k


def _runs_per_chunk(chunks, summaries: list[dict[str, Any]]) -> int:
    """Return runs per dask chunk, a multiple of the files' disk chunk along run."""
    ref = summaries[0]
    disk = max(s["run_disk_chunk"] for s in summaries)
    if chunks is None or (isinstance(chunks, str) and chunks == "auto"):
        per_run = ref["time"].size * ref["r"].size * ref["itemsize"]
        n = max(1, int(DEFAULT_CHUNK_MB * 2**20 // per_run))
    elif isinstance(chunks, Mapping):
        value = chunks.get("run", "auto")
        if value in (None, "auto"):
            return _runs_per_chunk("auto", summaries)
        n = -1 if int(value) == -1 else int(value)
        if n == -1:
            return max(s["n_run"] for s in summaries)
    elif isinstance(chunks, int | np.integer):
        n = int(chunks)
    else:
        raise ParameterError(
            f"chunks={chunks!r}: give runs per chunk (int), 'auto' or a dict like {{'run': 64}}"
        )
    if n < 1:
        raise ParameterError(f"chunks: need at least 1 run per chunk, got {n}")
    return int(math.ceil(n / disk) * disk)


def open_campaign(
    paths_or_glob: str | os.PathLike | Iterable[str | os.PathLike],
    chunks: int | str | Mapping[str, Any] | None = "auto",
) -> xr.Dataset:
    """Open many profiles files as one dask-chunked, canonical profiles dataset.

    The files are concatenated along ``run`` in the order given (globs sorted) with
    :func:`xarray.open_mfdataset` (``combine="nested"``, ``data_vars="minimal"``,
    ``coords="minimal"``, ``compat="override"``, ``join="exact"``, ``engine="netcdf4"``).
    Each file is first validated on its own, and the files must share ``time`` and ``r``
    (after conversion to s and mm; any units of the right kind are accepted per file).

    Parameters
    ----------
    paths_or_glob : str, path-like or iterable of them
        Files, globs (``"runs/*.nc"``) or folders of ``.nc`` files.  One file is fine.
    chunks : int, "auto", dict or None, default "auto"
        Runs per dask chunk (``int`` or ``{"run": n}``; ``-1`` for one chunk per file).
        ``"auto"``/``None`` aim at ~64 MB of ``h`` per chunk.  ``time`` and ``r`` are
        always whole in a chunk (the analysis needs them so), and the run chunk is
        rounded up to a multiple of the files' disk chunk along ``run`` (one run for files
        written by :func:`ndt_xr.save_profiles`), so no disk chunk is read twice.  Chunks
        do not span files.

    Returns
    -------
    xarray.Dataset
        Canonical profiles (mm, s, Hz): ``h`` and other variables over ``time``/``r``
        lazy (dask), per-run parameters in memory.  Files stay open until
        ``ds.close()``.

    Raises
    ------
    ProfileIOError
        A file is missing or not netCDF, or a glob matches nothing.
    ProfileSchemaError
        A file is not a valid profiles dataset (the message starts with its path).
    CoordinateMismatchError
        A file's ``time`` or ``r`` differs from the first file's, or a run label repeats
        (the message names the file).

    Examples
    --------
    >>> ds = open_campaign("campaign/*.nc", chunks=64)      # doctest: +SKIP
    >>> ds.ndt.analyze().c.compute()                        # doctest: +SKIP
    """
    paths = resolve_paths(paths_or_glob)
    with no_gc_during_opens():
        return _open_campaign(paths, chunks)


def _open_campaign(paths: list[Path], chunks) -> xr.Dataset:
    summaries = [_file_summary(p) for p in paths]
    _check_shared(summaries)
    ref = summaries[0]
    n = _runs_per_chunk(chunks, summaries)
    broadcast = {
        name for name in ("r0", "h0")
        if len({s[name] for s in summaries}) > 1
    }
    time_ref = ref["time"]
    r_ref = ref["r"]

    def preprocess(ds: xr.Dataset) -> xr.Dataset:
        # units per file → internal (lazy, no value checks: each file passed them above);
        # coordinates equal to the first file's (checked to 1e-9), so join="exact" holds
        # even after unit conversion.
        ds = _to_internal_units(ds)
        ds = ds.assign_coords(time=("time", time_ref, ds["time"].attrs),
                              r=("r", r_ref, ds["r"].attrs))
        for name in broadcast:
            if name in ds.variables and ds[name].ndim == 0:
                ds[name] = ds[name].broadcast_like(ds["run"]).copy()
        return ds

    try:
        ds = xr.open_mfdataset(
            [str(p) for p in paths],
            combine="nested",
            concat_dim="run",
            data_vars="minimal",
            coords="minimal",
            compat="override",
            join="exact",
            engine=ENGINE,
            chunks={"run": n, "time": -1, "r": -1},
            decode_times=False,
            decode_timedelta=False,
            preprocess=preprocess,
            combine_attrs="override",
        )
    except (OSError, RuntimeError) as exc:
        raise ProfileIOError(f"{paths[0]}...: cannot open the campaign ({exc})") from exc
    except ValueError as exc:  # a mismatch our checks did not foresee
        raise CoordinateMismatchError(f"cannot combine the files along run: {exc}") from exc
    closer = ds._close  # canonical() and assign() return datasets without it
    try:
        _check_labels(np.asarray(ds["run"].values), summaries)
        small = [name for name, var in ds.data_vars.items()
                 if "time" not in var.dims and "r" not in var.dims]
        if small:  # per-run parameters into memory, in one pass over the files
            import dask

            loaded = dask.compute(*[ds[name].variable for name in small])
            ds = ds.assign(dict(zip(small, loaded, strict=True)))
        ds = canonical(ds)
    except Exception:
        closer()
        raise
    ds.attrs["campaign_files"] = len(paths)
    ds.set_close(closer)
    return ds


def _to_internal_units(ds: xr.Dataset) -> xr.Dataset:
    """Convert the schema variables of one (validated) file to mm, s, Hz, lazily."""
    from .schema import SCHEMA
    from .units import INTERNAL_UNITS, conversion_factor

    out = ds.copy()
    for field in SCHEMA.values():
        if field.physical_type is None or field.name not in out.data_vars:
            continue
        var = out[field.name]
        unit = var.attrs.get("units", var.encoding.get("units"))
        factor = 1.0 if unit is None else conversion_factor(str(unit), field.physical_type,
                                                             field.name)
        if factor != 1.0:
            attrs = {**var.attrs, "units": INTERNAL_UNITS[field.physical_type]}
            out[field.name] = (var.astype(float) * factor).assign_attrs(attrs)
    if "h" in out.data_vars:
        out["h"] = out["h"].transpose("run", "time", "r")
    return out


def run_chunks(ds: xr.Dataset) -> tuple[int, ...]:
    """Return the sizes of ``h``'s chunks along ``run`` (one chunk if not dask)."""
    chunks = ds["h"].chunks
    if chunks is None:
        return (int(ds.sizes["run"]),)
    return tuple(int(c) for c in chunks[ds["h"].dims.index("run")])


# --------------------------------------------------------------------- progress


def active_client() -> Any | None:
    """Return the active ``dask.distributed`` client, or ``None``.

    Used only to choose how progress is displayed; computations never name a scheduler.
    """
    if "distributed" not in sys.modules:
        return None
    try:
        from distributed import get_client

        return get_client()
    except (ImportError, ValueError):
        return None


@contextlib.contextmanager
def progress(enabled: bool = True, out: TextIO | None = None) -> Iterator[None]:
    """Show a :class:`dask.diagnostics.ProgressBar` for local computations in the block.

    With a distributed client the local bar would stay empty; use :func:`compute`
    (which switches to :func:`distributed.progress`) instead.

    Parameters
    ----------
    enabled : bool, default True
        ``False`` makes this a no-op (handy for a ``--progress`` flag).
    out : file-like, optional
        Stream of the bar (default ``sys.stderr``, so JSON on stdout stays clean).
    """
    if not enabled or active_client() is not None:
        yield
        return
    from dask.diagnostics import ProgressBar

    with ProgressBar(out=out or sys.stderr):
        yield


def compute(obj: Any, *, progress: bool = False, out: TextIO | None = None) -> Any:
    """Compute a lazy xarray object or dask collection on the active scheduler.

    Parameters
    ----------
    obj : xarray.Dataset, xarray.DataArray or dask collection
        Anything with ``.compute()``; xarray objects that hold no dask arrays are
        returned loaded.
    progress : bool, default False
        Show progress: :class:`dask.diagnostics.ProgressBar` with the local schedulers,
        :func:`distributed.progress` when a distributed client is active.
    out : file-like, optional
        Stream for the progress display (default ``sys.stderr``).

    Returns
    -------
    The computed object (numpy-backed for xarray input).
    """
    stream = out or sys.stderr
    if not progress:
        return obj.compute()
    client = active_client()
    if client is None:
        from dask.diagnostics import ProgressBar

        with ProgressBar(out=stream):
            return obj.compute()
    from distributed import progress as dprogress

    persisted = obj.persist()
    with contextlib.redirect_stdout(stream):
        dprogress(persisted)
    return persisted.compute()


# ---------------------------------------------------------------------- writing


def _tmp_beside(path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def _prepare_for_disk(ds: xr.Dataset) -> tuple[xr.Dataset, dict]:
    out = canonical(ds) if "h" in ds.variables else ds
    out = out.copy()
    for name in out.variables:
        out[name].encoding = {}
    return out, _encoding(out)


def write_campaign(
    ds: xr.Dataset,
    path: str | os.PathLike,
    *,
    per_chunk: bool = False,
    overwrite: bool = False,
    progress: bool = False,
) -> Path | list[Path]:
    """Write a (lazy) dataset to netCDF chunk by chunk, never materialising it.

    ``h`` goes to disk compressed, one run per disk chunk (as
    :func:`ndt_xr.save_profiles` writes it), so :func:`open_campaign` reads it back with
    aligned chunks.  Writes are atomic: temporary files beside the destination are
    renamed only once everything has been written.

    Parameters
    ----------
    ds : xarray.Dataset
        A profiles dataset or an analysis result, eager or dask-chunked along ``run``.
    path : str or path-like
        Destination file; with ``per_chunk=True`` a folder (created if missing) that
        receives ``part-00000.nc``, ``part-00001.nc``, ... one per run chunk.
    per_chunk : bool, default False
        One file per dask chunk along ``run`` instead of one file.
    overwrite : bool, default False
        Replace existing files.
    progress : bool, default False
        Show progress (see :func:`compute`).

    Returns
    -------
    pathlib.Path or list of pathlib.Path
        The written file(s).

    Raises
    ------
    ProfileIOError
        The destination exists (without ``overwrite``) or its folder is missing.
    """
    path = Path(path)
    data, encoding = _prepare_for_disk(ds)
    if per_chunk:
        path.mkdir(parents=True, exist_ok=True)
        sizes = run_chunks(data) if "h" in data.variables else (int(data.sizes["run"]),)
        bounds = np.concatenate([[0], np.cumsum(sizes)])
        targets = [path / f"part-{i:05d}.nc" for i in range(len(sizes))]
        parts = [data.isel(run=slice(int(a), int(b))) for a, b in itertools.pairwise(bounds)]
    else:
        targets, parts = [path], [data]
    for target in targets:
        if target.exists() and not overwrite:
            raise ProfileIOError(f"{target}: exists already; pass overwrite=True "
                                 "(CLI: --overwrite)")
        if not target.parent.is_dir():
            raise ProfileIOError(f"{target}: folder {target.parent} does not exist; create it")
    tmps = [_tmp_beside(t) for t in targets]
    try:
        delayed = [part.to_netcdf(tmp, engine=ENGINE, encoding=encoding, format="NETCDF4",
                                  compute=False)
                   for part, tmp in zip(parts, tmps, strict=True)]
        import dask

        compute(dask.delayed(list)(delayed), progress=progress)
        for tmp, target in zip(tmps, targets, strict=True):
            os.chmod(tmp, _file_mode(target))  # mkstemp makes 0600 files
            os.replace(tmp, target)
    except BaseException:
        for tmp in tmps:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise
    return targets if per_chunk else targets[0]


# ------------------------------------------------------------------ simulation

#: Columns of a sweep's parameter table: name → (physical type, required, meaning).
PARAMETER_COLUMNS: dict[str, tuple[str | None, bool, str]] = {
    "amplitude": ("length", True, "vibration amplitude A [mm]"),
    "frequency": ("frequency", True, "vibration frequency f [Hz]"),
    "mu": ("dimensionless", True, "friction coefficient tan(theta_c)"),
    "c": ("dimensionless", False, "relaxation efficiency (or the c= keyword)"),
    "h0": ("length", False, "outflow layer at the disk edge [mm] (default 1)"),
    "max_slope": ("dimensionless", False, "maximum initial slope (default 0.9 mu)"),
    "height": ("length", False, "initial centre height [mm] (instead of max_slope)"),
    "material": (None, False, "material name"),
    "run": (None, False, "run label (default 0..n-1)"),
}
_SCENE_KEYS = {"r0": "length", "dr": "length", "t_end": "time", "dt_out": "time",
               "p": "dimensionless"}
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:[\[(]\s*(.*?)\s*[\])])?\s*$")


def _column_factor(name: str, unit: str | None, physical_type: str | None) -> float:
    if physical_type is None or unit is None:
        return 1.0
    from .units import conversion_factor

    return conversion_factor(unit, physical_type, name)


def parameter_table(parameters: Any) -> dict[str, np.ndarray]:
    """Return a sweep's parameter table as plain per-run arrays in mm, s, Hz.

    Parameters
    ----------
    parameters : xarray.Dataset, pandas.DataFrame or mapping of column → values
        One row per run.  Columns (see :data:`PARAMETER_COLUMNS`): ``amplitude``,
        ``frequency``, ``mu`` (required), ``c``, ``h0``, ``max_slope`` or ``height``,
        ``material``, ``run``; and scene constants ``r0``, ``dr``, ``t_end``,
        ``dt_out``, ``p`` (one value for all runs).  Units: a Dataset's ``units``
        attributes, or a header such as ``amplitude [um]``; plain columns are in mm,
        s, Hz.

    Returns
    -------
    dict of str → numpy.ndarray
        Canonical names, values in internal units, every array of length n_run.

    Raises
    ------
    ParameterError
        Unknown or missing columns, bad values (the message names the column).
    """
    columns: dict[str, tuple[np.ndarray, str | None]] = {}
    if isinstance(parameters, xr.Dataset):
        if "run" in parameters.dims:
            columns["run"] = (np.asarray(parameters["run"].values), None)
        for name, var in parameters.data_vars.items():
            if var.ndim > 1 or (var.ndim == 1 and var.dims != ("run",)):
                raise ParameterError(f"parameters: {name} has dims {var.dims}; give "
                                     "variables over 'run' (or scalars)")
            columns[str(name)] = (np.asarray(var.values), var.attrs.get("units"))
    else:
        try:
            items = parameters.items()
        except AttributeError:
            raise ParameterError("parameters: give an xarray.Dataset over 'run', a pandas "
                                 "DataFrame or a dict of columns") from None
        for key, values in items:
            m = _HEADER.match(str(key))
            if not m:
                raise ParameterError(f"parameters: cannot read the column header {key!r}; "
                                     "write it as 'name' or 'name [unit]'")
            columns[m.group(1)] = (np.asarray(values), m.group(2) or None)
    known = set(PARAMETER_COLUMNS) | set(_SCENE_KEYS)
    unknown = sorted(set(columns) - known)
    if unknown:
        raise ParameterError(f"parameters: unknown column(s) {', '.join(unknown)}; known: "
                             f"{', '.join(sorted(known))}")
    missing = [k for k, (_, req, _) in PARAMETER_COLUMNS.items() if req and k not in columns]
    if missing:
        raise ParameterError(f"parameters: missing column(s) {', '.join(missing)}")
    n = None
    out: dict[str, np.ndarray] = {}
    for name, (values, unit) in columns.items():
        kind = PARAMETER_COLUMNS[name][0] if name in PARAMETER_COLUMNS else _SCENE_KEYS[name]
        values = np.atleast_1d(values)
        if values.ndim != 1:
            raise ParameterError(f"parameters: {name} must be one value per run")
        if n is None or values.size > 1:
            if n is not None and values.size != n and n > 1:
                raise ParameterError(f"parameters: {name} has {values.size} rows, others {n}")
            n = max(n or 0, values.size)
        if kind is None:
            out[name] = values
            continue
        try:
            arr = values.astype(float) * _column_factor(name, unit, kind)
        except (TypeError, ValueError):
            raise ParameterError(f"parameters: {name} holds non-numbers") from None
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"parameters: {name} has NaN or inf; give a finite value "
                                 "for every run")
        out[name] = arr
    n = int(n or 0)
    if n == 0:
        raise ParameterError("parameters: the table has no rows")
    for name in list(out):
        if out[name].size == 1 and n > 1:
            out[name] = np.repeat(out[name], n)
    for name in ("amplitude", "frequency", "mu", "max_slope", "height", "r0", "dr",
                 "t_end", "dt_out", "p"):
        if name in out and np.any(out[name] <= 0):
            raise ParameterError(f"parameters: {name} must be positive (got {out[name].min():g})")
    for name in ("c", "h0"):
        if name in out and np.any(out[name] < 0):
            raise ParameterError(f"parameters: {name} must be ≥ 0 (got {out[name].min():g})")
    if "max_slope" in out and "height" in out:
        raise ParameterError("parameters: give max_slope or height, not both")
    if "height" in out and np.any(out["height"] <= out.get("h0", np.ones(n))):
        raise ParameterError("parameters: height must exceed h0 for every run")
    if "run" in out and len(np.unique(out["run"])) != n:
        raise ParameterError("parameters: run labels are not unique")
    for name in _SCENE_KEYS:
        if name in out and not np.allclose(out[name], out[name][0]):
            raise ParameterError(f"parameters: {name} must be the same for every run (the "
                                 "campaign shares one time and r grid)")
    return out


def _simulate_block(like: xr.Dataset, c: np.ndarray, options: dict) -> tuple[np.ndarray, ...]:
    """Simulate one chunk of runs; return (h, outflow_volume, volume, regularised_time)."""
    from .simulate import simulate

    sim = simulate(like, c=c, **options)
    return (np.asarray(sim["h"].values), np.asarray(sim["outflow_volume"].values),
            np.asarray(sim["volume"].values), np.asarray(sim["regularised_time"].values))


def _pile_block(columns: dict[str, np.ndarray], scene: dict, options: dict):
    """Build the paper's pile for one chunk of the table and simulate it."""
    from .scenes import paper_pile

    shape = {"max_slope": columns["max_slope"]} if "max_slope" in columns else (
        {"height": columns["height"]} if "height" in columns else {})
    like = paper_pile(amplitude=columns["amplitude"], frequency=columns["frequency"],
                      mu=columns["mu"], h0=columns.get("h0", 1.0), **shape, **scene)
    return _simulate_block(like, columns["c"], options)


def _like_block(first: np.ndarray, meta: xr.Dataset, c: np.ndarray, options: dict):
    """Rebuild a chunk of ``like`` from its first time slice and simulate it."""
    h = np.full((first.shape[0], meta.sizes["time"], first.shape[-1]), np.nan)
    h[:, 0] = first
    like = meta.assign(h=(("run", "time", "r"), h, {"units": "mm"}))
    return _simulate_block(like, c, options)


def _assemble(blocks: list, sizes: Sequence[int], nt: int, nr: int) -> dict[str, Any]:
    """Turn per-chunk delayed tuples into dask arrays concatenated along run."""
    import dask.array as da

    parts: dict[str, list] = {"h": [], "outflow_volume": [], "volume": [],
                              "regularised_time": []}
    for block, n in zip(blocks, sizes, strict=True):
        parts["h"].append(da.from_delayed(block[0], (n, nt, nr), dtype=float))
        parts["outflow_volume"].append(da.from_delayed(block[1], (n, nt), dtype=float))
        parts["volume"].append(da.from_delayed(block[2], (n, nt), dtype=float))
        parts["regularised_time"].append(da.from_delayed(block[3], (n,), dtype=float))
    return {k: da.concatenate(v, axis=0) for k, v in parts.items()}


def _simulated_dataset(base: xr.Dataset, arrays: dict, c: np.ndarray, options: dict,
                       attrs: dict) -> xr.Dataset:
    from . import __version__

    out = base.copy()
    out["h"] = (("run", "time", "r"), arrays["h"], {"units": "mm"})
    out["c"] = ("run", c, {"units": "1", "long_name": "relaxation efficiency c"})
    out["outflow_volume"] = (("run", "time"), arrays["outflow_volume"], {
        "units": "mm3", "long_name": "volume that left over the disk edge since the first time"})
    out["volume"] = (("run", "time"), arrays["volume"], {
        "units": "mm3", "long_name": "pile volume above the plate (solver grid)"})
    out["regularised_time"] = ("run", arrays["regularised_time"], {
        "units": "s",
        "long_name": "time during which some slope exceeded (1 - delta) mu (regularised law)"})
    out.attrs = {
        **attrs,
        "source": f"ndt_xr.campaign (ndt-xr {__version__}), chunk by chunk with "
                  "ndt_xr.simulate",
        "references": "Tsuji, Otsuki & Katsuragi, Phys. Rev. Lett. 120, 128001 (2018)",
        "Conventions": "CF-1.10",
        "simulation_method": str(options.get("method", "rosenbrock")),
        "simulation_accuracy": str(options.get("accuracy", "default")),
        "simulation_law": str(options.get("law", "ndt")),
        "ndt_xr_version": __version__,
    }
    return canonical(out)


def _chunk_sizes(n: int, chunk_runs: int) -> list[int]:
    if int(chunk_runs) < 1:
        raise ParameterError(f"chunk_runs must be ≥ 1, got {chunk_runs}")
    k = int(chunk_runs)
    return [min(k, n - i) for i in range(0, n, k)]


def simulate_campaign(
    parameters: Any,
    *,
    c: float | None = None,
    chunk_runs: int = DEFAULT_CHUNK_RUNS,
    r0: float = 40.0,
    dr: float = 0.5,
    t_end: float = 5.0,
    dt_out: float = 0.1,
    p: float = 1.6,
    **simulate_options: Any,
) -> xr.Dataset:
    """Return a lazy simulated campaign of the paper's pile, one run per table row.

    Every dask task builds the initial piles of ``chunk_runs`` runs
    (:func:`ndt_xr.paper_pile`) and relaxes them together with the vectorised solver
    (:func:`ndt_xr.simulate`); nothing runs until the result is computed or written
    (:func:`write_campaign`), and memory holds a few chunks at a time.

    Parameters
    ----------
    parameters : xarray.Dataset, pandas.DataFrame or mapping
        The parameter table (see :func:`parameter_table`): ``amplitude`` [mm],
        ``frequency`` [Hz], ``mu``, and optionally ``c``, ``h0`` [mm], ``max_slope`` or
        ``height`` [mm], ``material``, ``run``; scene constants may be columns too.
    c : float, optional
        Relaxation efficiency for every run without a ``c`` column (default 0.068).
    chunk_runs : int, default 250
        Runs per task (and per dask chunk along ``run``).
    r0, dr : float
        Disk radius and output radius spacing [mm] (a table column overrides).
    t_end, dt_out : float
        Last output time and output interval [s] (a table column overrides).
    p : float
        Pile shape exponent (1.6 in the paper).
    **simulate_options
        Passed to :func:`ndt_xr.simulate` (``accuracy``, ``method``, ``delta``,
        ``law``, ...).

    Returns
    -------
    xarray.Dataset
        Canonical profiles with lazy ``h`` (run, time, r) [mm], ``outflow_volume`` and
        ``volume`` (run, time) [mm³], ``regularised_time`` (run) [s]; parameters and
        ``c`` in memory.

    Raises
    ------
    ParameterError
        A bad table or option (raised here, before any task runs).
    """
    import dask

    from .scenes import paper_pile

    table = parameter_table(parameters)
    n = table["amplitude"].size
    if "c" not in table:
        table["c"] = np.full(n, 0.068 if c is None else float(c))
        if not (np.isfinite(table["c"][0]) and table["c"][0] >= 0):
            raise ParameterError(f"c = {c}: the relaxation efficiency must be finite and ≥ 0")
    scene = {"r0": r0, "dr": dr, "t_end": t_end, "dt_out": dt_out, "p": p}
    for key in _SCENE_KEYS:
        if key in table:
            scene[key] = float(table.pop(key)[0])
    labels = table.pop("run", np.arange(n))
    material = table.pop("material", None)
    # one tiny pile checks the scene and gives the coordinates (and catches bad options)
    proto = paper_pile(**scene)
    _bad = set(simulate_options) - {"accuracy", "method", "resolution", "rtol", "atol",
                                    "dt", "delta", "law", "s_jam", "modulation"}
    if _bad:
        raise ParameterError(f"simulate_campaign: unknown option(s) {', '.join(sorted(_bad))}")
    sizes = _chunk_sizes(n, chunk_runs)
    token = dask.base.tokenize(table, scene, simulate_options, sizes)
    blocks = []
    start = 0
    for i, k in enumerate(sizes):
        cols = {name: values[start:start + k] for name, values in table.items()}
        blocks.append(dask.delayed(_pile_block, pure=True, nout=4)(
            cols, scene, simulate_options, dask_key_name=f"ndt-sweep-{token}-{i}"))
        start += k
    arrays = _assemble(blocks, sizes, proto.sizes["time"], proto.sizes["r"])
    base = xr.Dataset(
        {"amplitude": ("run", table["amplitude"], {"units": "mm"}),
         "frequency": ("run", table["frequency"], {"units": "Hz"}),
         "mu": ("run", table["mu"], {"units": "1"}),
         "h0": ("run", table.get("h0", np.ones(n)), {"units": "mm"}),
         "r0": ((), float(scene["r0"]), {"units": "mm"})},
        coords={"run": ("run", np.asarray(labels)), "time": proto["time"], "r": proto["r"]},
    )
    if material is not None:
        base["material"] = ("run", np.asarray(material).astype(str))
    attrs = {"title": "NDT relaxation sweep simulated by ndt-xr",
             "scene": "paper_pile", "scene_p": float(scene["p"]),
             "sweep_chunk_runs": int(chunk_runs)}
    return _simulated_dataset(base, arrays, table["c"], simulate_options, attrs)


def simulate_like(like: xr.Dataset, c: Any, *, chunk_runs: int | None = None,
                  **simulate_options: Any) -> xr.Dataset:
    """Lazy :func:`ndt_xr.simulate` of a (chunked) ``like`` dataset, chunk by chunk.

    The output has the same coordinates and run chunks as ``like`` (or ``chunk_runs``
    runs per chunk); each task simulates one chunk of runs with the vectorised solver
    and reads only the first time slice of its chunk.

    Parameters
    ----------
    like : xarray.Dataset
        A profiles dataset, eager or dask-chunked along ``run``; its first time slice is
        the initial profile of every run (no NaN; see :func:`ndt_xr.initial_from`).
    c : float, array_like or xarray.DataArray over run
        Relaxation efficiency.
    chunk_runs : int, optional
        Runs per task; default ``like``'s chunks along run (one chunk if eager).
    **simulate_options
        Passed to :func:`ndt_xr.simulate`.

    Returns
    -------
    xarray.Dataset
        As :func:`ndt_xr.simulate`, with lazy ``h``, ``outflow_volume``, ``volume`` and
        ``regularised_time``.
    """
    import dask

    from .simulate import _per_run

    ds = canonical(like)
    n = int(ds.sizes["run"])
    c_run = _per_run(c, ds, "c")
    if not np.all(np.isfinite(c_run)) or np.any(c_run < 0):
        raise ParameterError("c: the relaxation efficiency must be finite and ≥ 0")
    sizes = _chunk_sizes(n, chunk_runs) if chunk_runs else list(run_chunks(ds))
    keep = [v for v in ds.data_vars if v != "h" and "time" not in ds[v].dims
            and "r" not in ds[v].dims and v in ("amplitude", "frequency", "mu", "material",
                                                 "r0", "h0")]
    meta_all = ds[keep].load()
    first = ds["h"].isel(time=0).data
    blocks = []
    start = 0
    token = dask.base.tokenize(ds["h"].isel(time=0).variable, meta_all, c_run, simulate_options)
    for i, k in enumerate(sizes):
        sl = slice(start, start + k)
        meta = meta_all.isel(run=sl) if "run" in meta_all.dims else meta_all
        meta = meta.assign_coords(run=ds["run"].values[sl], time=ds["time"], r=ds["r"])
        blocks.append(dask.delayed(_like_block, pure=True, nout=4)(
            first[sl], meta, c_run[sl], simulate_options,
            dask_key_name=f"ndt-simulate-like-{token}-{i}"))
        start += k
    arrays = _assemble(blocks, sizes, ds.sizes["time"], ds.sizes["r"])
    base = meta_all.assign_coords(run=ds["run"], time=ds["time"], r=ds["r"])
    attrs = {"title": "NDT relaxation simulated by ndt-xr (chunk by chunk)"}
    return _simulated_dataset(base, arrays, c_run, simulate_options, attrs)
