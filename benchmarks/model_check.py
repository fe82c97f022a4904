"""Study of the model check: how often are misfit runs flagged, and white-noise runs not?

Truths as in ``benchmarks/coverage.py`` (the paper's pile, μ = 0.45, r every 0.5 mm, t
every 0.05 s to 5 s, ``accuracy="reference"``) at its three vibrations and c = 0.068.
Per cell, ``--replicates`` runs go through the default analysis (``ndt_xr.analyze``: the
simulation fit, whose own residuals the model check reads) and through
``method="qh"`` (whose runs the check fits on its own,
:func:`ndt_xr.analysis.model_check.model_check`):

* white noise σ = 0, 0.01, 0.03, 0.1 mm (target: flagged in ≤ 5 %);
* a smooth bump on every profile (Gaussian, 0.03 mm high, 3–8 mm wide, at a random
  radius; new on every profile): ``bump`` always upwards (a systematic error: its mean
  over the profiles is not zero), ``wander`` up or down at random (a profiler's baseline
  wander: correlated along r within a profile, zero mean); a 5 % height-gain error, a
  growing pile (the frames reversed), pure noise (a flat bed at h0), each with white
  noise σ = 0.01 mm, and both bumps also at σ = 0.03 mm (target: flagged in ≥ 90 %).

It prints one markdown table (the default analysis's flag rate with its Clopper–Pearson
95 % interval, the q/h analysis's flag rate, the default's median diagnostics, the
median gain sensitivity d ln c / d ln(scale) of the simulation fit's c and of the q/h
c, and how often the 95 % interval of the default analysis (the
simulation fit) and of ``method="qh"`` covers the true c, with Wilson 95 % intervals;
target under ``wander``: ≥ 85 %) and writes it with ``--out``.  Usage::

    nice python benchmarks/model_check.py --replicates 100 --out model_check.md
    python benchmarks/model_check.py --quick    # a smoke test: 3 replicates, one vibration
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

_HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))
from _common import machine, wilson

# The folder holds coverage.py, named like the package numba imports: drop it from the
# path so that `import coverage` finds the package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

VIBRATIONS = ((0.01, 160.0), (0.04, 200.0), (0.4, 50.0))  # as benchmarks/coverage.py
MU = 0.45  # alumina, Table 1 of Tsuji et al. (2018)
C_TRUE = 0.068  # the paper's c
SEED = 20181128
#: (kind, σ [mm]) cells and whether the check should flag them.
CELLS = (("white", 0.0, False), ("white", 0.01, False), ("white", 0.03, False),
         ("white", 0.1, False), ("bump", 0.01, True), ("bump", 0.03, True),
         ("wander", 0.01, True), ("wander", 0.03, True),
         ("gain", 0.01, True), ("growing", 0.01, True), ("pure noise", 0.01, True))
TARGETS = {"flagged_min": 0.90, "white_max": 0.05, "wander_cover_min": 0.85}


def truth(amplitude: float, frequency: float):
    import ndt_xr

    like = ndt_xr.paper_pile(mu=MU, amplitude=amplitude, frequency=frequency, dr=0.5,
                             t_end=5.0, dt_out=0.05)
    return ndt_xr.simulate(like, C_TRUE, accuracy="reference")


def runs(ref, kind: str, sigma: float, n: int, rng):
    """``n`` runs of ``kind`` made from the one-run truth ``ref`` (a profiles dataset)."""
    import xarray as xr

    base = ref[["h", "amplitude", "frequency", "mu", "r0", "h0"]]
    ds = xr.concat([base] * n, dim="run", data_vars="minimal", coords="minimal",
                   compat="override", join="override").assign_coords(run=np.arange(n))
    h = np.array(ds["h"].values)
    r = ds["r"].values
    if kind in ("bump", "wander"):
        width = rng.uniform(3.0, 8.0, h.shape[:2])
        centre = rng.uniform(0.0, r[-1], h.shape[:2])
        sign = rng.choice([-1.0, 1.0], h.shape[:2])[..., None] if kind == "wander" else 1.0
        h += sign * 0.03 * np.exp(-0.5 * ((r - centre[..., None]) / (width[..., None] / 2)) ** 2)
    elif kind == "gain":
        h *= 1.05
    elif kind == "growing":
        h = h[:, ::-1]
    elif kind == "pure noise":
        h = np.full_like(h, float(np.ravel(ref["h0"].values)[0]))
    ds["h"] = (("run", "time", "r"), h + rng.normal(0.0, sigma, h.shape), dict(ref["h"].attrs))
    return ds


def clopper_pearson(k: int, n: int) -> tuple[float, float]:
    from scipy.stats import beta

    lo = 0.0 if k == 0 else float(beta.ppf(0.025, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(0.975, k + 1, n - k))
    return lo, hi


def analysed(ds, **options):
    """``ndt_xr.analyze(ds, details=True, **options)``, its warnings silenced."""
    import ndt_xr

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ndt_xr.NDTWarning)
        return ndt_xr.analyze(ds, details=True, **options)


def covered(out) -> int:
    """How many runs' 95 % interval of an analysis ``out`` holds the true c."""
    return int(((out["c_ci_low"] <= C_TRUE) & (C_TRUE <= out["c_ci_high"])).sum())


def cell(ref, kind: str, sigma: float, n: int, rng) -> dict:
    from ndt_xr.data.schema import canonical

    n = 1 if sigma == 0 else n
    ds = canonical(runs(ref, kind, sigma, n, rng))
    default = analysed(ds)  # the simulation fit and its model check, from the same fit
    qh = analysed(ds, method="qh")  # the q/h c, checked by the check's own NDT fit
    k = int(default["model_misfit"].values.sum())
    med = {name: float(np.nanmedian(default[name].values)) for name in
           ("fit_chi", "fit_rho_r", "fit_rho_t", "fit_signal", "c_gain_sensitivity")}
    return {"kind": kind, "sigma_mm": sigma, "n": n, "flagged": k,
            "flagged_qh": int(qh["model_misfit"].values.sum()),
            "interval": clopper_pearson(k, n), "c_qh_median": float(np.median(qh["c_paper"])),
            "qh_gain_sensitivity": float(np.nanmedian(qh["c_gain_sensitivity"].values)),
            "covered_sim": covered(default), "covered_qh": covered(qh), **med}


def table(rows: list[dict], command: str) -> str:
    lines = [f"Generated by `{command}` (`benchmarks/model_check.py`).", "",
             f"Machine: {machine()}", "",
             "| run kind | σ [mm] | v_vib [mm/s] | runs | flagged | 95 % interval "
             "| flagged: q/h | χ | ρ_r | ρ_t | signal | d ln c/d ln s (simulation fit) "
             "| d ln c/d ln s (q/h) | q/h c | covered: default (sim) | covered: q/h |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        target_ok = (r["flagged"] / r["n"] >= TARGETS["flagged_min"] if r["expect"]
                     else r["flagged"] / r["n"] <= TARGETS["white_max"])
        lo, hi = r["interval"]
        cover = []
        for key in ("covered_sim", "covered_qh"):
            a, b = wilson(r[key], r["n"])
            miss = (key == "covered_sim" and r["kind"] == "wander"
                    and b < TARGETS["wander_cover_min"])
            cover.append(f"{100 * r[key] / r['n']:.0f} % ({100 * a:.0f}–{100 * b:.0f})"
                         + (" ✗" if miss else ""))
        lines.append(
            f"| {r['kind']} | {r['sigma_mm']:g} | {r['v_vib_mm_s']:.0f} | {r['n']} "
            f"| {100 * r['flagged'] / r['n']:.0f} %{'' if target_ok else ' ✗'} "
            f"| {100 * lo:.0f}–{100 * hi:.0f} % | {100 * r['flagged_qh'] / r['n']:.0f} % "
            f"| {r['fit_chi']:.2f} | {r['fit_rho_r']:.2f} "
            f"| {r['fit_rho_t']:.2f} | {r['fit_signal']:.3g} | {r['c_gain_sensitivity']:+.2f} "
            f"| {r['qh_gain_sensitivity']:+.2f} | {r['c_qh_median']:.3g} | {cover[0]} "
            f"| {cover[1]} |")
    lines += ["", "✗: misses the target (misfit kinds flagged in ≥ 90 %, white noise in "
              "≤ 5 %; under `wander` the default interval covers ≥ 85 %: ✗ when its "
              "Wilson interval lies below); σ = 0 rows are one deterministic run."]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=100)
    parser.add_argument("--quick", action="store_true",
                        help="3 replicates at one vibration (a smoke test).")
    parser.add_argument("--out", default=None, help="Also write the table to this file.")
    args = parser.parse_args()
    n = 3 if args.quick else args.replicates
    vibrations = VIBRATIONS[1:2] if args.quick else VIBRATIONS
    command = "python benchmarks/model_check.py" + (
        " --quick" if args.quick else f" --replicates {n}")
    rng = np.random.default_rng(SEED)
    rows = []
    for amplitude, frequency in vibrations:
        ref = truth(amplitude, frequency)
        for kind, sigma, expect in CELLS:
            t0 = time.perf_counter()
            row = cell(ref, kind, sigma, n, rng)
            row.update(expect=expect, v_vib_mm_s=amplitude * 2 * np.pi * frequency)
            rows.append(row)
            print(row, f"{time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    text = table(rows, command)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
