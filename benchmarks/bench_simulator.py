"""Benchmark of the simulator, every ratio measured in one run.

Baselines, each timed in the same run as ``ndt_xr.simulate``:

* the paper's explicit scheme (forward Euler, dt = 1e-5 s, dr = 0.5 mm) written as a lean
  NumPy loop — one vectorised update per step, no checks inside the loop;
* what a user would pick instead of ndt-xr: ``scipy.integrate.solve_ivp(method="BDF")`` on
  the same finite-volume grid as the default preset with a banded Jacobian (the analytic
  tridiagonal ``jac`` and the tridiagonal ``jac_sparsity`` pattern; the faster of the two is
  the baseline), its tolerance tuned in the same run until its error meets 2e-4 mm
  (benchmarks/_scipy_bdf.py);
* the library's instrumented ``method="euler"`` (stability checks, progress, bookkeeping).

Targets (every error against a converged solution):

1. ``simulate(like, c)`` on the canonical scene costs ≤ 1.5× the compiled kernel alone
   (medians of 200 warm calls of each, in the same run): the input checked once, the
   output dataset built once;
2. the kernel ≤ 0.3 ms at ≤ 2e-4 mm;
3. 1000 varied runs in one call ≤ 0.2 s warm, every sampled run and every corner of the
   parameter box within 2e-4 mm, and the same call ≤ 1 s as the first call of a new
   process (warm numba cache);
4. ``simulate(like, c)`` end to end ≥ 10,000× faster than the lean explicit loop and ≥ 50×
   faster than SciPy's BDF at equal accuracy (error ≤ 2e-4 mm);
5. ``ndt-xr simulate`` for the canonical scene as a whole process, warm cache, ≤ 1.5 s.

Run on demand (not part of the test suite)::

    python benchmarks/bench_simulator.py            # writes docs/benchmarks.md
    python benchmarks/bench_simulator.py --quick --out quick.md   # a 0.5 s scene, seconds

``--quick`` runs every stage on a 0.5 s scene with few repeats and a small batch, to check
that the script works; its numbers are not the benchmark's.
"""

from __future__ import annotations

import argparse
import itertools
import os
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

# benchmarks/coverage.py shares its name with the coverage package that numba imports: take
# this folder (the script's own, first on the path) off the path before numba is imported,
# and put it back only while the benchmarks' own modules are imported.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

import numba

import ndt_xr
from ndt_xr.physics import kernel, pde, preflight, regime
from ndt_xr.physics.law import mobility
from ndt_xr.physics.nodes import from_nodes, node_count, to_nodes
from ndt_xr.physics.pde import _scene
from ndt_xr.physics.solver import Grid, Problem, solve

sys.path.insert(0, str(_HERE))
import _common
import _scipy_bdf

sys.path.remove(str(_HERE))

S = ndt_xr.CANONICAL_SCENE
C = S["c"]
BOX = {"mu": (0.40, 0.50), "max_slope/mu": (0.5, 0.9), "h0": (0.5, 1.5),
       "amplitude": (0.02, 0.06), "frequency": (100.0, 300.0), "c": (0.04, 0.10)}


def lean_euler(like, c: float, dt: float = 1e-5) -> np.ndarray:
    """The paper's scheme as a lean loop: returns h (time, r) on the output grid (dr 0.5 mm)."""
    h = like["h"].values[0, 0].astype(float).copy()  # nodes 0..N, node N = h0
    r = like["r"].values
    dr = float(r[1] - r[0])
    n = r.size - 1
    v_vib = 2 * np.pi * float(like["amplitude"][0]) * float(like["frequency"][0])
    mu = float(like["mu"][0])
    kr = mobility(c, v_vib, mu) * (np.arange(n) + 0.5) * dr * 0.5  # K·r_f·(1/2 of h_f)
    vol = np.arange(n) * dr**2
    vol[0] = dr**2 / 8.0
    inv_vol = 1.0 / vol
    t_out = like["time"].values
    per_out = round(float(t_out[1] - t_out[0]) / dt)
    out = np.empty((t_out.size, r.size))
    out[0] = h
    flux = np.zeros(n + 1)  # flux[0] = 0: the axis; flux[j+1] = F_{j+1/2}
    for k in range(1, t_out.size):
        for _ in range(per_out):
            s = (h[1:] - h[:-1]) / dr
            flux[1:] = kr * (h[1:] + h[:-1]) * s / (1.0 - (s / mu) ** 2)
            h[:-1] += dt * inv_vol * (flux[1:] - flux[:-1])
        out[k] = h
    return out


def kernel_args(like, c):
    """The arrays the kernel takes for ``simulate(like, c)`` at the default preset."""
    sc = _scene(like, c, 0.0, "ndt", ndt_xr.physics.law.DEFAULT_DELTA)
    n = node_count(sc.r_out, sc.r0, ndt_xr.ACCURACY_PRESETS["default"].resolution)
    grid = Grid(sc.r0, n)
    h = to_nodes(sc.h_first, sc.r_out, grid.nodes, sc.inside)[:, :-1].copy()
    problem = Problem(grid, mobility(sc.c, sc.v_vib, sc.mu), sc.mu, sc.h0)
    p = ndt_xr.ACCURACY_PRESETS["default"]
    r = h.shape[0]
    return (h, sc.h0.copy(), grid.dr[:, 0].copy(), problem.mobility.copy(),
            sc.mu.copy(), np.zeros(r), ndt_xr.physics.law.DEFAULT_DELTA, np.int64(0),
            sc.t_out.copy(),
            np.array([sc.t_out[0], sc.t_out[-1]]), np.ones(2), np.int64(0), p.rtol, p.atol,
            np.int64(10**6), np.empty((r, sc.t_out.size, n + 1)), np.empty((r, sc.t_out.size)),
            np.zeros((r, 6)), np.zeros(r, dtype=np.int64), np.zeros(r))


def batch_scene(n: int, seed: int = 2018, t_end: float = 5.0):
    """The 64 corners of the parameter box, then ``n − 64`` uniform draws inside it."""
    corners = np.array(list(itertools.product(*BOX.values())))
    rng = np.random.default_rng(seed)
    lo, hi = np.array([b[0] for b in BOX.values()]), np.array([b[1] for b in BOX.values()])
    draws = lo + (hi - lo) * rng.random((n - len(corners), len(BOX)))
    p = np.vstack([corners, draws])
    mu, ms, h0, a, f, c = p.T
    like = ndt_xr.paper_pile(max_slope=ms * mu, mu=mu, h0=h0, amplitude=a, frequency=f,
                             t_end=t_end)
    return like, c, len(corners)


def one_thread(fn, *args):
    """Call ``fn`` on one numba thread, as ``simulate`` does for a single run."""
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        return fn(*args)
    finally:
        numba.set_num_threads(threads)


def cpu(fn, repeat: int = 10) -> float:
    """Best CPU time (all threads of this process) of ``fn`` over ``repeat`` calls, s."""
    best = np.inf
    for _ in range(repeat):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return float(best)


def timed_cpu(fn, repeat: int = 1) -> tuple[object, float, float]:
    """(result of the last call, best wall time, best CPU time of this process) of ``fn``, s."""
    out, best_wall, best_cpu = None, np.inf, np.inf
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        best_wall = min(best_wall, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return out, float(best_wall), float(best_cpu)


def median_times(fn, repeat: int = 200) -> tuple[float, float]:
    """Median wall time and median CPU time (this thread) of ``fn`` over ``repeat`` calls, s."""
    wall, busy = [], []
    for _ in range(repeat):
        c0, t0 = time.thread_time(), time.perf_counter()
        fn()
        wall.append(time.perf_counter() - t0)
        busy.append(time.thread_time() - c0)
    return float(np.median(wall)), float(np.median(busy))


_FIRST_BATCH = """
import sys, time, warnings
warnings.simplefilter("ignore")  # the batch's corners are outside the validated regime
sys.path.insert(0, {here!r})
import bench_simulator
import ndt_xr
like, c, _ = bench_simulator.batch_scene({runs})
t0 = time.perf_counter()
ndt_xr.simulate(like, c)
print(time.perf_counter() - t0)
"""


def first_batch_call(runs: int) -> float:
    """Wall time of the batch's first ``simulate`` call in a new process (warm cache), s."""
    out = subprocess.run([sys.executable, "-c", _FIRST_BATCH.format(here=str(_HERE), runs=runs)],
                         check=True, capture_output=True, text=True).stdout.split()
    return float(out[-1])


def cli_wall(tmp: Path, repeat: int = 3) -> float:
    """Best wall time of ``ndt-xr simulate`` (canonical scene) as a whole process, s."""
    exe = Path(sys.executable).with_name("ndt-xr")
    best, best_cpu = np.inf, np.inf
    for i in range(repeat + 1):  # the first run warms the cache and the file system
        out = tmp / f"sim{i}.nc"
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([str(exe), "simulate", "--out", str(out), "--quiet"], check=True,
                       stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if i:
            best = min(best, wall)
            best_cpu = min(best_cpu, r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
    return float(best), float(best_cpu)


_STAGES = """
import sys, time, tempfile, pathlib
c0 = time.process_time(); w0 = time.perf_counter()
import ndt_xr
c1 = time.process_time()
like = ndt_xr.paper_pile()
c2 = time.process_time()
sim = ndt_xr.simulate(like, 0.068)
c3 = time.process_time()
ndt_xr.simulate(like, 0.068)
c4 = time.process_time()
with tempfile.TemporaryDirectory() as tmp:
    ndt_xr.save_profiles(sim, pathlib.Path(tmp) / "s.nc")
c5 = time.process_time()
heavy = [m for m in ("numba", "scipy", "dask.array", "distributed") if m in sys.modules]
print(c1 - c0, c2 - c1, c3 - c2, c4 - c3, c5 - c4, time.perf_counter() - w0,
      ",".join(heavy) or "none")
"""


def process_stages() -> str:
    """CPU seconds of the stages of a fresh process (imports, scene, first run, write)."""
    out = subprocess.run([sys.executable, "-c", _STAGES], check=True, capture_output=True,
                         text=True).stdout.split()
    imp, scene, first, second, save, wall = (float(x) for x in out[:6])
    return (f"In a fresh process (CPU seconds, warm cache): `import ndt_xr` {imp:.2f} "
            f"(numpy, xarray, pandas), the first `paper_pile()` {scene:.2f}, the first "
            f"`simulate` {first:.3f} (loading the kernel from numba's cache), a second "
            f"`simulate` {second:.3f}, `save_profiles` {save:.3f}; {wall:.2f} s wall in all.  "
            f"Of numba, SciPy, dask.array and dask.distributed it imported: {out[6]}.")


#: The error every compared setting must meet, mm.
TARGET_MM = 2e-4
#: SciPy BDF's relative tolerances, loosest first (atol = rtol/100 mm, as the presets).
BDF_LADDER = (1e-3, 3e-4, 1e-4, 5e-5, 3e-5, 2e-5, 1e-5, 5e-6, 3e-6, 2e-6, 1e-6, 5e-7, 2e-7,
              1e-7)


def scipy_bdf(like, ref, repeat: int) -> dict:
    """SciPy's BDF at the accuracy of the target: the loosest ladder tolerance within 2e-4 mm.

    On the default preset's grid (halved, up to twice, if no tolerance meets the target),
    then both banded Jacobians timed at that tolerance (best of ``repeat``).
    """
    resolution = ndt_xr.ACCURACY_PRESETS["default"].resolution
    tried = []
    chosen = None
    for _ in range(3):
        for rtol in BDF_LADDER:
            res = _scipy_bdf.bdf_solve(like, C, resolution=resolution, rtol=rtol,
                                       atol=rtol / 100)
            err = _scipy_bdf.max_error(res.h, ref)
            tried.append((resolution, rtol, err))
            if err <= TARGET_MM:
                chosen = rtol
                break
        if chosen is not None:
            break
        resolution /= 2
    if chosen is None:
        raise RuntimeError(f"SciPy BDF met {TARGET_MM:g} mm at no setting tried: {tried}")
    timings = {}
    for jac in _scipy_bdf.JACOBIANS:
        last, wall, cpu_s = timed_cpu(lambda jac=jac: _scipy_bdf.bdf_solve(
            like, C, resolution=resolution, rtol=chosen, atol=chosen / 100, jacobian=jac),
            repeat=repeat)
        timings[jac] = dict(wall=wall, cpu=cpu_s, error=_scipy_bdf.max_error(last.h, ref),
                            nfev=last.nfev, njev=last.njev, nlu=last.nlu, nodes=last.nodes)
    best = min(timings, key=lambda jac: timings[jac]["wall"])
    return dict(resolution=resolution, rtol=chosen, atol=chosen / 100, tried=tried,
                timings=timings, best=best, wall=timings[best]["wall"],
                cpu=timings[best]["cpu"], error=timings[best]["error"])


def main() -> None:  # size: one benchmark, measured and written in order
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=None, help="runs of the batch (1000)")
    parser.add_argument("--sampled", type=int, default=None,
                        help="random runs of the batch checked (16)")
    parser.add_argument("--quick", action="store_true",
                        help="check that the script works: a 0.5 s scene, few repeats, a "
                        "64-run batch, no method='euler' and no fresh processes; not the "
                        "benchmark's numbers")
    parser.add_argument("--out", type=Path, default=_common.DOCS / "benchmarks.md")
    args = parser.parse_args()
    quick = args.quick
    n_runs = args.runs or (64 if quick else 1000)
    n_sampled = args.sampled if args.sampled is not None else (0 if quick else 16)
    if n_runs < 64 + n_sampled:
        parser.error(f"--runs {n_runs}: the batch needs the 64 corners of the box and the "
                     f"{n_sampled} sampled runs; give --runs ≥ {64 + n_sampled}")
    t_end = 0.5 if quick else 5.0
    batch_ref = (0.05, 1e-8) if quick else (0.025, 1e-9)  # (dr mm, rtol) of its references
    rep = dict(single=5, kernel=5, estimate=2, cpu=2, batch=1, cli=0, bdf=1) if quick else \
        dict(single=200, kernel=50, estimate=20, cpu=10, batch=3, cli=3, bdf=5)
    machine = _common.machine()
    load0 = os.getloadavg()
    like = ndt_xr.paper_pile(t_end=t_end)
    ndt_xr.simulate(like, C)  # compile or load the kernel before any timing

    ref, t_ref = _common.timed(lambda: _common.converged(like, C))
    print(f"converged reference: {t_ref:.1f} s", flush=True)
    default, t_default = _common.timed(lambda: ndt_xr.simulate(like, C), repeat=rep["single"])
    e_default = _common.max_error(default, ref)
    print(f"default: {t_default * 1e3:.2f} ms, error {e_default:.2e} mm", flush=True)
    fast, t_fast = _common.timed(lambda: ndt_xr.simulate(like, C, accuracy="fast"),
                                 repeat=rep["single"])
    e_fast = _common.max_error(fast, ref)
    est, t_est = _common.timed(lambda: ndt_xr.simulate(like, C, error_estimate=True),
                               repeat=rep["estimate"])
    kargs = kernel_args(like, C)
    _, t_kernel = _common.timed(lambda: one_thread(kernel.integrate_batch, *kargs),
                                repeat=rep["kernel"])
    cpu_kernel = cpu(lambda: one_thread(kernel.integrate_batch, *kargs), repeat=rep["cpu"])
    cpu_default = cpu(lambda: ndt_xr.simulate(like, C), repeat=rep["cpu"])
    print(f"kernel alone: {t_kernel * 1e3:.3f} ms ({int(kargs[17][0, 0])} steps)", flush=True)
    # end to end against the kernel: medians of 200 warm calls each, back to back
    med_kernel, med_cpu_kernel = median_times(lambda: one_thread(kernel.integrate_batch, *kargs),
                                              repeat=rep["single"])
    med_default, med_cpu_default = median_times(lambda: ndt_xr.simulate(like, C),
                                                repeat=rep["single"])
    over = med_default / med_kernel
    print(f"end to end / kernel (medians of 200): {med_default * 1e3:.3f} / "
          f"{med_kernel * 1e3:.3f} ms = {over:.2f} (CPU {med_cpu_default / med_cpu_kernel:.2f})",
          flush=True)

    bdf = scipy_bdf(like, ref, rep["bdf"])
    t_bdf = bdf["wall"]
    for jac, t in bdf["timings"].items():
        print(f"SciPy BDF ({jac} Jacobian, dr {bdf['resolution']:g} mm, rtol "
              f"{bdf['rtol']:.0e}): {t['wall']:.3f} s, error {t['error']:.2e} mm", flush=True)

    h_lean, t_lean, cpu_lean = timed_cpu(lambda: lean_euler(like, C))
    e_lean = float(np.nanmax(np.abs(h_lean[1:] - ref["h"].values[0, 1:])))
    print(f"lean explicit loop: {t_lean:.2f} s, error {e_lean:.2e} mm", flush=True)
    if quick:
        t_paper, e_paper = float("nan"), float("nan")
    else:
        paper, t_paper = _common.timed(lambda: ndt_xr.simulate(like, C, method="euler"))
        e_paper = _common.max_error(paper, ref)
        print(f"method='euler': {t_paper:.2f} s, error {e_paper:.2e} mm", flush=True)

    # the box's corners include Γ < 1 and Γ > 10 (the regime warnings say so, per run)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.RegimeWarning)
        batch_like, batch_c, n_corner = batch_scene(n_runs, t_end=t_end)
        batch, t_batch = _common.timed(lambda: ndt_xr.simulate(batch_like, batch_c),
                                       repeat=rep["batch"])
        cpu_batch = cpu(lambda: ndt_xr.simulate(batch_like, batch_c), repeat=rep["batch"])
        t_first = float("nan") if quick else first_batch_call(n_runs)
        print(f"{n_runs} runs in one call: {t_batch:.3f} s warm, {t_first:.3f} s as the first "
              "call of a new process", flush=True)
        v0 = batch["volume"].isel(time=0)
        balance = float(np.max(np.abs(((batch["volume"] + batch["outflow_volume"] - v0)
                                       / v0).values)))
        rng = np.random.default_rng(7)
        corners = np.arange(0, n_corner, 8 if quick else 1)  # quick: 8 of the 64
        n_checked = corners.size
        sample = np.concatenate([corners, n_corner + rng.choice(
            n_runs - n_corner, n_sampled, replace=False)]).astype(int)
        sub_ref = ndt_xr.simulate(batch_like.isel(run=sample), batch_c[sample],
                                  resolution=batch_ref[0], rtol=batch_ref[1],
                                  atol=batch_ref[1] / 100)
        d = np.abs(batch["h"].values[sample, 1:] - sub_ref["h"].values[:, 1:])
    e_runs = np.nanmax(d.reshape(d.shape[0], -1), axis=1)
    e_corner = float(e_runs[:n_checked].max())
    e_sampled = float(e_runs[n_checked:].max()) if n_sampled else float("nan")
    e_batch = float(e_runs.max())
    worst = batch_like.isel(run=int(sample[np.argmax(e_runs)]))
    steps = batch.attrs["simulation_steps"]

    if quick:  # fresh processes cost seconds each on a shared machine
        t_cli, cpu_cli = float("nan"), float("nan")
        stages = "Not measured (`--quick`)."
    else:
        with tempfile.TemporaryDirectory() as tmp:
            t_cli, cpu_cli = cli_wall(Path(tmp), repeat=rep["cli"])
        stages = process_stages()
        print(f"ndt-xr simulate (whole process): {t_cli:.2f} s ({cpu_cli:.2f} s CPU)",
              flush=True)
    overhead = overhead_table(like, rep["single"])
    load1 = os.getloadavg()

    verdict = {True: "met", False: "NOT met", None: "not measured (`--quick`)"}
    checks = [
        (f"end to end ≤ 1.5× the kernel alone (medians of 200 warm calls): "
         f"{med_default * 1e3:.3f} ms against {med_kernel * 1e3:.3f} ms, {over:.2f}× "
         f"(CPU time: {med_cpu_default / med_cpu_kernel:.2f}×)", over <= 1.5),
        (f"the kernel alone ≤ 0.3 ms at ≤ 2e-4 mm: {t_kernel * 1e3:.3f} ms, error "
         f"{e_default:.2e} mm", t_kernel <= 3e-4 and e_default <= TARGET_MM),
        (f"{n_runs} varied runs in one call ≤ 0.2 s with every checked run and corner "
         f"within 2e-4 mm: {t_batch:.3f} s; worst of {n_checked} corners {e_corner:.2e} mm"
         + (f", worst of {n_sampled} sampled runs {e_sampled:.2e} mm" if n_sampled else ""),
         t_batch <= 0.2 and e_batch <= TARGET_MM),
        (f"the same call ≤ 1 s as the first call of a new process (warm cache): "
         f"{t_first:.3f} s", None if quick else t_first <= 1.0),
        (f"`simulate(like, c)` end to end within 2e-4 mm and ≥ 10,000× faster than the lean "
         f"explicit loop: error {e_default:.2e} mm, {t_lean / t_default:,.0f}×",
         e_default <= TARGET_MM and t_lean / t_default >= 10_000),
        (f"`simulate(like, c)` end to end ≥ 50× faster than SciPy's BDF at equal accuracy "
         f"(BDF error {bdf['error']:.2e} mm, ndt-xr {e_default:.2e} mm): "
         f"{t_bdf / t_default:,.0f}×",
         e_default <= TARGET_MM and t_bdf / t_default >= 50),
        (f"`ndt-xr simulate` (canonical scene, whole process, warm cache) ≤ 1.5 s: "
         f"{t_cli:.2f} s wall, {cpu_cli:.2f} s CPU", None if quick else t_cli <= 1.5),
    ]
    target_lines = "\n".join(f"* {text} — **{verdict[ok]}**." for text, ok in checks)
    ratio_lines = (
        f"Ratios (this run): `simulate(like, c)` end to end is {t_lean / t_default:,.0f}× "
        f"the lean explicit loop and {t_bdf / t_default:,.0f}× SciPy's BDF; the compiled "
        f"kernel alone is {t_lean / t_kernel:,.0f}× the lean loop and "
        f"{t_bdf / t_kernel:,.0f}× SciPy's BDF.  In CPU time (what a busy machine "
        f"changes least): {cpu_lean / cpu_default:,.0f}× and "
        f"{bdf['cpu'] / cpu_default:,.0f}× end to end, {cpu_lean / cpu_kernel:,.0f}× and "
        f"{bdf['cpu'] / cpu_kernel:,.0f}× for the kernel (lean loop {cpu_lean:.2f} s, SciPy "
        f"{bdf['cpu'] * 1e3:.1f} ms of CPU).  The explicit loop is timed once and the short "
        "calls as the best of many, so on a loaded machine the wall-time ratios flatter "
        "ndt-xr; the CPU-time ratios do not.")
    timings = bdf["timings"]
    rows = [
        (f'`simulate(like, c)`, `accuracy="default"` (compiled, dr 0.25 mm, rtol '
         f'{ndt_xr.ACCURACY_PRESETS["default"].rtol:g})',
         t_default, e_default),
        ('`accuracy="fast"` (dr 0.5 mm, rtol 3e-4)', t_fast, e_fast),
        (f"default + `error_estimate=True` (estimate "
         f"{est.attrs['simulation_error_estimate_mm']:.2e} mm)", t_est, e_default),
        ("compiled kernel alone (one thread; default preset)", t_kernel, e_default),
        *((f"SciPy `solve_ivp(method=\"BDF\")`, {_JAC_NAMES[jac]}, dr {bdf['resolution']:g} mm, "
           f"rtol {bdf['rtol']:.0e}, atol {bdf['atol']:.0e} mm"
           f"{' (the baseline: the faster)' if jac == bdf['best'] else ''}",
           timings[jac]["wall"], timings[jac]["error"]) for jac in timings),
        ("lean explicit loop (paper's scheme, dr 0.5 mm, dt 1e-5 s): the baseline", t_lean,
         e_lean),
        ('`method="euler"` (the paper\'s scheme, instrumented)', t_paper, e_paper),
        (f"{n_runs} varied runs in one call, default", t_batch, e_batch),
        ("the same, first call of a new process (warm cache)", t_first, e_batch),
        ("`ndt-xr simulate` whole process (warm cache)", t_cli, float("nan")),
    ]

    def cell(x: float, spec: str) -> str:
        return "—" if not np.isfinite(x) else format(x, spec)

    table = "\n".join(
        f"| {name} | {cell(t, '.3g')} | {cell(e, '.2e')} | {cell(t_lean / t, ',.3g')}× | "
        f"{cell(t_bdf / t, ',.3g')}× |" for name, t, e in rows if not (quick and np.isnan(t)))
    ladder = ", ".join(f"{rtol:.0e}: {err:.1e}" for res, rtol, err in bdf["tried"])
    scene = (f"Quick check (`--quick`): the canonical scene cut to {t_end:g} s, few repeats, "
             f"a {n_runs}-run batch, no `method=\"euler\"` and no fresh processes; the "
             "numbers show that the script "
             "works, they are not the benchmark's.\n\n" if quick else "")
    text = f"""# Simulator benchmark

Generated by `python benchmarks/bench_simulator.py`; every ratio below is measured in the
same run.

{scene}Machine: {machine}.  Load average (1, 5, 15 min) at the start {load0[0]:.1f}, {load0[1]:.1f},
{load0[2]:.1f} and at the end {load1[0]:.1f}, {load1[1]:.1f}, {load1[2]:.1f}: the two cores
may be shared with other jobs (the load says how busy they were), so wall times scatter
(by 2–3× on the explicit loops between runs) and the ratios carry that noise.

Canonical scene (`ndt_xr.CANONICAL_SCENE`): paper pile h − h0 ∝ r0^1.6 − r^1.6, r0 = 40 mm,
h0 = 1 mm, μ = 0.45, A = 0.04 mm, f = 200 Hz, c = 0.068, maximum slope 0.9μ, outputs every
0.1 s to {t_end:g} s on r = 0, 0.5, …, 40 mm.  Error = max |Δh| over output times after t = 0
and all output radii against a converged solution (dr = 0.0125 mm, rtol 1e-10;
{t_ref:.1f} s).  Wall times: best of {rep['single']} (default, fast: the first ~100 calls of a
process run slower while caches warm), {rep['kernel']} (kernel), {rep['estimate']}
(estimate), {rep['bdf']} (SciPy), {rep['batch']} (the batch), {rep['cli']} (the CLI), 1
(explicit loops, the batch's first call in a new process); the end-to-end/kernel
ratio of the targets compares medians of 200 warm calls of each.

| setting | wall time [s] | error [mm] | lean loop's time / this | SciPy BDF's time / this |
|---|---|---|---|---|
{table}

{ratio_lines}

Targets:

{target_lines}

## The SciPy baseline

What a user would write instead of ndt-xr (`benchmarks/_scipy_bdf.py`): the method of lines
on the finite-volume grid of `ndt_xr.physics.discretisation` at the default preset's
spacing (dr {bdf['resolution']:g} mm, {timings[bdf['best']]['nodes']} unknowns), the law
called from `ndt_xr.physics.law`, the initial profile put on the nodes as ndt-xr puts it,
and `scipy.integrate.solve_ivp(method="BDF", t_eval=...)` with a banded Jacobian: the
analytic tridiagonal `jac` (a sparse matrix; {timings['analytic']['njev']} Jacobians,
{timings['analytic']['nlu']} LU factorisations, {timings['analytic']['nfev']} right-hand
sides) or the tridiagonal `jac_sparsity` pattern (SciPy's grouped finite differences).
Same grid and same law as the default, so the two differ only in the time integrator.
Its tolerance is tuned in this run to equal accuracy: the loosest rtol of the ladder
(atol = rtol/100 mm) whose error is ≤ 2e-4 mm (rtol: error in mm — {ladder}).

CPU time (best of {rep['cpu']}, all threads of the process; unaffected by waiting for a
core): the canonical `simulate(like, c)` {cpu_default * 1e3:.2f} ms, the kernel alone
{cpu_kernel * 1e3:.2f} ms, the {n_runs}-run batch {cpu_batch:.2f} s (best of
{rep['batch']}).  With the machine this loaded, wall time exceeds CPU time whenever other
jobs hold the cores.

The batch: the 64 corners of μ 0.40–0.50, maximum slope 0.5–0.9μ, h0 0.5–1.5 mm,
A 0.02–0.06 mm, f 100–300 Hz, c 0.04–0.10, then {n_runs - n_corner} uniform draws inside
that box; {n_checked} corners and {n_sampled} random draws are checked against their own
converged solutions (dr {batch_ref[0]:g} mm, rtol {batch_ref[1]:.0e}).  Worst run:
μ = {float(worst.mu):.3g}, h0 = {float(worst.h0):.3g} mm, A = {float(worst.amplitude):.3g} mm,
f = {float(worst.frequency):.3g} Hz.  Volume balance of the batch {balance:.1e} (relative);
the stiffest run took {steps} steps (each run has its own step control).

## Where the time goes (canonical scene, default preset)

{overhead}

What is left around the kernel: the input's checks, made once at the public entry (the
dataset and `c`; the regime check; a canonical `like` is trusted by a cheap identity check,
not validated again; the memory estimate; the parameters and the initial profile in
`_scene`, NumPy only), the PCHIP transfer of the initial profile onto the solver nodes
(the package's NumPy `pchip`, one call per distinct disk radius; SciPy's
`PchipInterpolator`, which it replaced, took ~0.3 ms), packing the kernel's arrays, and
the output `Dataset`: built once by the public constructor
(`xr.Dataset(data_vars, coords=xr.Coordinates(..., indexes=...))` with the input's own
indexes, no `assign_coords`/`update` chain) and registered as canonical without a second
validation.  The `Dataset` constructor alone (~0.4 ms, the table's largest stage) is
what keeps the end-to-end time above the kernel's.  For a 1000-run batch the same stages
cost ~0.03 s against ~0.3 s in the kernel (measured).

## The whole process

{stages}  The command adds typer, reading nothing and writing one netCDF file.  Single
runs and batches share one kernel, compiled by numba once per environment and loaded from
its on-disk cache (``njit(cache=True)``) by later processes.
"""
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)


_JAC_NAMES = {"analytic": "analytic tridiagonal `jac`",
              "sparsity": "tridiagonal `jac_sparsity`"}


def overhead_table(like, repeat: int = 200) -> str:
    """Best-of-``repeat`` wall time of each stage of ``simulate`` around the kernel, as a table."""
    def best(fn):
        return _common.timed(fn, repeat=repeat)[1]

    p = ndt_xr.ACCURACY_PRESETS["default"]
    total = best(lambda: ndt_xr.simulate(like, C))
    sc = pde._scene(like, C, 0.0, "ndt", 0.01)
    n = node_count(sc.r_out, sc.r0, p.resolution)
    grid = Grid(sc.r0, n)
    h0n = to_nodes(sc.h_first, sc.r_out, grid.nodes, sc.inside)
    prob = Problem(grid, mobility(sc.c, sc.v_vib, sc.mu), sc.mu, sc.h0)
    res = solve(prob, h0n[:, :-1], sc.t_out, rtol=p.rtol, atol=p.atol)
    h = from_nodes(res.h, grid.nodes, sc.r_out, sc.r0)
    setting = dict(method="compiled", accuracy="default", resolution=p.resolution, n=n,
                   rtol=p.rtol, atol=p.atol, dt=1e-5, delta=0.01, law="ndt", modulated=False)
    kargs = kernel_args(like, C)
    stages = [
        ("regime warnings, preflight and memory estimate", best(lambda: (
            regime.warn_regime(like), preflight.check_like(like, C),
            preflight.check_simulation(like, method="compiled", dt=1e-5,
                                       resolution=p.resolution)))),
        ("validation and per-run parameters (`_scene`)",
         best(lambda: pde._scene(like, C, 0.0, "ndt", 0.01))),
        ("initial profile onto the solver nodes (PCHIP)",
         best(lambda: to_nodes(sc.h_first, sc.r_out, grid.nodes, sc.inside))),
        ("compiled kernel (the one `simulate` runs)", best(
            lambda: one_thread(kernel.integrate_batch, *kargs))),
        ("kernel wrapper (packing, modulation, volume) incl. the kernel",
         best(lambda: solve(prob, h0n[:, :-1], sc.t_out, rtol=p.rtol, atol=p.atol))),
        ("solver nodes onto the output radii", best(
            lambda: from_nodes(res.h, grid.nodes, sc.r_out, sc.r0))),
        ("building the output Dataset", best(
            lambda: pde._as_dataset(like, h, res, sc.c, setting))),
    ]
    lines = [f"| stage | wall time [ms], best of {repeat} |", "|---|---|"]
    lines += [f"| {name} | {t * 1e3:.3f} |" for name, t in stages]
    lines.append(f"| **`simulate(like, c)` end to end** | **{total * 1e3:.3f}** |")
    kernel_t = stages[3][1]
    parts = sum(t for i, (_, t) in enumerate(stages) if i != 3)  # the wrapper has the kernel
    lines.append("")
    lines.append(f"Python around the kernel, from the stages: {(parts - kernel_t) * 1e3:.2f} ms "
                 f"(the stages sum to {parts * 1e3:.2f} ms; the end-to-end best adds "
                 f"{max(total - parts, 0) * 1e3:.2f} ms of call overhead and noise).")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
