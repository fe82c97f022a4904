"""Cost of the default analysis of a campaign against the paper's point estimate alone.

Builds a synthetic campaign of ``--runs`` noisy copies (σ = 0.01 mm) of one simulated
paper pile on the bundled campaign's grid (r every 0.5 mm to 40 mm, t every 0.05 s to
5 s: 65 kB of heights per run, 2,000 runs = 131 MB), in memory, and measures side by
side in one process, each after a warm-up on a few runs:

* ``paper``: the paper's q/h point estimate alone, ``ndt_xr.fit_c(ds)`` (kinematics, the
  closed-form fit and its jackknife interval);
* ``lean``: ``ndt_xr.analyze(ds, method="qh", qh_bootstrap=0)`` (the whole q/h analysis,
  jackknife);
* ``qh``: ``ndt_xr.analyze(ds, method="qh")`` (its bias-corrected bootstrap interval);
* ``default``: ``ndt_xr.analyze(ds)``, the simulation fit;
* ``one solve``: ``ndt_xr.simulate(ds, c)``, one solve of every run at the default
  preset on its measured times: the least that any fit or check of the NDT model against
  the measured h(r, t) needs (the simulation fit makes this solve, on twice the times,
  and its fast companions; the model check reads its residuals).

Reported: best wall time of ``--rounds`` interleaved rounds, its ratio to ``paper``, and,
from one more call of each under :mod:`tracemalloc` (kept out of the timing, which it
would slow), the peak of its allocations plus the data, over the data's size.  Targets
of the project: time ≤ 3× the paper's, memory ≤ 4× the data.  Not a timed unit test; run
it by hand on a quiet machine::

    python benchmarks/bench_analysis_cost.py --runs 2000
    python benchmarks/bench_analysis_cost.py --bundled    # the bundled campaign
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

# this folder holds a script named coverage.py, which numba would import instead of the
# coverage package: keep the folder off the import path (as the other scripts do)
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

TARGETS = {"time": 3.0, "memory": 4.0}


def campaign(runs: int, noise: float = 0.01):
    """``runs`` noisy copies of one simulated paper pile (one solve), in memory."""
    import xarray as xr

    import ndt_xr

    like = ndt_xr.paper_pile(mu=0.45, amplitude=0.04, frequency=200.0, dr=0.5, t_end=5.0,
                             dt_out=0.05)
    one = ndt_xr.simulate(like, 0.068)[["h", "amplitude", "frequency", "mu", "r0", "h0"]]
    ds = xr.concat([one] * runs, dim="run", data_vars="minimal", coords="minimal",
                   compat="override", join="override").assign_coords(run=np.arange(runs))
    h = ds["h"].values + np.random.default_rng(20181128).normal(0.0, noise, ds["h"].shape)
    ds["h"] = (("run", "time", "r"), h, dict(one["h"].attrs))
    return ds


def seconds(fn) -> float:
    """Wall time [s] of ``fn()``, untraced."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def memory(fn, data_bytes: float) -> float:
    """(data + peak of the allocations of ``fn()``) / data, in a separate, traced call
    (:mod:`tracemalloc` slows Python-level allocation, so it is kept out of the timing)."""
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return (data_bytes + peak) / data_bytes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--json", default=None, help="also write the numbers here")
    parser.add_argument("--bundled", action="store_true",
                        help="analyse the bundled campaign (datasets/campaign.nc, in memory) "
                             "instead of --runs synthetic runs")
    args = parser.parse_args(argv)
    import ndt_xr

    if args.bundled:
        ds = ndt_xr.open_profiles(ndt_xr.example_data()).load()
        args.runs = ds.sizes["run"]
    else:
        ds = campaign(args.runs)
    data = float(ds["h"].nbytes)
    tasks = {"paper": lambda d: ndt_xr.fit_c(d),
             "lean": lambda d: ndt_xr.analyze(d, method="qh", qh_bootstrap=0),
             "qh": lambda d: ndt_xr.analyze(d, method="qh"),
             "default": lambda d: ndt_xr.analyze(d),  # the simulation fit
             "one solve": lambda d: ndt_xr.simulate(d, 0.068)}
    best = {k: (np.inf, 0.0) for k in tasks}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)
        for fn in tasks.values():  # warm-up: compiled kernels, caches
            fn(ds.isel(run=[0, 1]))
        for _ in range(args.rounds):  # interleaved: a shared machine's load falls alike
            for name, fn in tasks.items():
                took = seconds(lambda fn=fn: fn(ds))
                best[name] = (min(best[name][0], took), best[name][1])
        for name, fn in tasks.items():
            best[name] = (best[name][0], memory(lambda fn=fn: fn(ds), data))
    out = {"runs": args.runs, "data_mb": data / 1e6, "rounds": args.rounds,
           **{name: {"seconds": s, "time_ratio": s / best["paper"][0], "memory_ratio": m}
              for name, (s, m) in best.items()}}
    for name, v in out.items():
        if isinstance(v, dict):
            print(f"{name:>10}: {v['seconds']:7.2f} s  {v['time_ratio']:5.1f}× the paper's "
                  f"point estimate  memory {v['memory_ratio']:4.2f}× the data")
    print(f"one solve per run, the least a model-based default needs, is "
          f"{out['one solve']['time_ratio']:.1f}× the paper's point estimate")
    print(f"{args.runs} runs, {data / 1e6:.0f} MB of heights; targets: default ≤ "
          f"{TARGETS['time']:g}× the paper's time, ≤ {TARGETS['memory']:g}× the data")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    ok = (out["default"]["time_ratio"] <= TARGETS["time"]
          and out["default"]["memory_ratio"] <= TARGETS["memory"])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
