"""Coverage study of the two fits of c at three levels: run, condition and overall.

Run on demand (the suite runs only ``--quick``)::

    python benchmarks/coverage.py                        # 12 campaigns per cell
    python benchmarks/coverage.py --campaigns 4 --out /tmp/look.md   # a smaller look
    python benchmarks/coverage.py --quick --out /tmp/q.md  # one small cell, seconds

Cells: slow, canonical and fast vibration (v_vib = 10, 50, 126 mm/s) × height noise
σ ∈ {0, 0.01, 0.03, 0.1} mm × three kinds of data: ``white`` (Gaussian noise σ on every
sample, the first profile included), ``missing`` (the same plus 10 % of the samples after
the first profile missing, NaN) and ``scatter`` (the same white noise, and each run's own
c drawn as c·(1 + 0.05·z): repeats of one condition genuinely differ by 5 %).  Truths are
``ndt_xr.simulate(..., accuracy="reference")`` of the paper's pile (μ = 0.45, r every
0.5 mm to 40 mm, t every 0.05 s to 5 s, c = 0.068).

Each cell holds ``--campaigns`` campaigns of three conditions of three repeats (the
conditions told apart by their material label, so that they are grouped as three).  Both
methods analyse the whole cell in one ``ndt_xr.analyze`` call each: ``method="qh"``
(bias-corrected parametric bootstrap interval) and the default, the simulation fit.  Coverage of
the 95 % intervals is counted at every level against the level's estimand
(docs/inference.md): a run's own c; the condition's c, the mean c of its repeats'
population (c = 0.068: with ``scatter`` the three repeats' own c scatter around it); the
overall c of a campaign (``ndt_xr.analysis.conditions.overall`` of its runs, 0.068).
Each coverage comes with its Wilson 95 % binomial interval.  The same run times the
q/h analysis and the simulation fit of the bundled 60-run campaign.  Writes
``docs/inference.md``, the figure ``docs/inference.png`` and the numbers
``docs/inference.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

_HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))
from _common import DOCS, machine, wilson, write_generated

# This file is named like the coverage.py package, which numba imports: drop its folder
# from the path so that `import coverage` finds the package, not this script.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

SIGMAS = (0.0, 0.01, 0.03, 0.1)  # mm
#: (name, A [mm], f [Hz]): 10, 50, 126 mm/s
SPEEDS = (("slow", 0.01, 160.0), ("canonical", 0.04, 200.0), ("fast", 0.4, 50.0))
KINDS = ("white", "missing", "scatter")
C_TRUE = 0.068  # the paper's c (Tsuji et al. 2018)
MU = 0.45  # alumina, Table 1 of Tsuji et al. (2018)
SCATTER = 0.05  # relative sd of a repeat's own c in the ``scatter`` cells
MISSING = 0.10  # fraction of samples missing (after the first profile)
CONDITIONS, REPEATS = 3, 3  # per campaign
SEED = 20181128
#: Parametric-bootstrap replicates of the q/h interval (the library's default for q/h,
#: ``ndt_xr.analysis.qhbias.DEFAULT_REPLICATES``; restated here for the text).
QH_BOOTSTRAP = 20
#: Interleaved timing rounds of the campaign (best of), on a machine shared with others.
TIMING_ROUNDS = 5
TARGETS = {"cover": (0.90, 0.98), "time_ratio": 5.0}
LEVELS = ("run", "condition", "overall")
METHODS = (("qh", "q/h (bias-corrected bootstrap)"), ("sim", "simulation fit (the default)"))


def like(amplitude: float, frequency: float, n: int, t_end: float = 5.0):
    """``n`` runs of the paper's pile at one vibration, as a profiles dataset."""
    import xarray as xr

    import ndt_xr

    one = ndt_xr.paper_pile(mu=MU, amplitude=amplitude, frequency=frequency, dr=0.5,
                            t_end=t_end, dt_out=0.05)
    ds = xr.concat([one] * n, dim="run", data_vars="minimal", coords="minimal",
                   compat="override", join="override")
    return ds.assign_coords(run=np.arange(n))


def truths(amplitude, frequency, n, rng, accuracy="reference", t_end=5.0):
    """The noise-free truths of one speed: ``same`` (n runs at C_TRUE, one solve) and
    ``scatter`` (n runs, each at its own c), each with the per-run true c."""
    import ndt_xr

    base = like(amplitude, frequency, n, t_end)
    one = ndt_xr.simulate(base.isel(run=[0]), C_TRUE, accuracy=accuracy)
    c_scatter = C_TRUE * (1.0 + SCATTER * rng.standard_normal(n))
    scatter = ndt_xr.simulate(base, c_scatter, accuracy=accuracy)
    same = scatter.copy()
    same["h"] = (same["h"].dims, np.broadcast_to(one["h"].values, same["h"].shape).copy(),
                 dict(one["h"].attrs))
    return {"same": (same, np.full(n, C_TRUE)), "scatter": (scatter, c_scatter)}


def noisy(ref, sigma: float, kind: str, rng, campaigns: int):
    """The cell's data: the truth plus noise (and missing samples), labelled with its
    material so that each campaign holds CONDITIONS conditions of REPEATS repeats."""
    ds = ref[["h", "amplitude", "frequency", "mu", "r0", "h0"]].copy()
    h = ds["h"].values + (rng.normal(0.0, sigma, ds["h"].shape) if sigma else 0.0)
    if kind == "missing":
        gone = rng.random(h.shape) < MISSING
        gone[:, 0] = False  # the first profile is the simulator's start
        h = np.where(gone, np.nan, h)
    ds["h"] = (("run", "time", "r"), h, dict(ref["h"].attrs))
    n = ds.sizes["run"]
    condition = np.arange(n) // REPEATS
    ds["material"] = ("run", np.array([f"m{k}" for k in condition]))
    return ds, condition, condition // CONDITIONS


def fit_cell(data, c_run, condition, campaign, method: str) -> dict:
    """Coverage, bias and rms at the three levels for one method on one cell."""
    import ndt_xr
    from ndt_xr.analysis.conditions import overall

    opts = {"method": "simulation", "qh_bootstrap": 0} if method == "sim" else {"method": "qh"}
    try:
        res = ndt_xr.analyze(data, details=True, **opts)
    except ndt_xr.NDTError as error:  # e.g. no usable sample in some run: say so
        failed = {"n": 0, "covered": 0, "cover": float("nan"), "cover_ci": wilson(0, 0),
                  "failed": int(data.sizes["run"]), "point_inside": float("nan"),
                  "bias_pct": float("nan"), "rms_pct": float("nan"),
                  "half_pct": float("nan"), "error": str(error)[:300]}
        return {level: dict(failed) for level in LEVELS}
    out = {}
    runs = (res["c"].values, res["c_ci_low"].values, res["c_ci_high"].values, c_run)
    # conditions are numbered in order of first appearance, as the runs' labels here
    n_cond = res.sizes["condition"]
    cond_truth = np.full(n_cond, C_TRUE)
    cond_fixed = np.array([c_run[condition == k].mean() for k in range(n_cond)])
    conds = (res["c_mean"].values, res["c_mean_ci_low"].values,
             res["c_mean_ci_high"].values, cond_truth)
    whole = []
    for k in np.unique(campaign):
        sel = np.flatnonzero(campaign == k)
        part = res.isel(run=sel, condition=np.unique(condition[sel]))
        o = overall(part)
        whole.append([float(o[v]) for v in ("overall_c_mean", "overall_c_ci_low",
                                            "overall_c_ci_high")])
    whole = np.array(whole).T
    levels = {"run": runs, "condition": conds,
              "overall": (*whole, np.full(whole.shape[1], C_TRUE))}
    for level, (c, lo, hi, truth) in levels.items():
        ok = np.isfinite(c) & np.isfinite(lo) & np.isfinite(hi)
        hit = int(np.sum(ok & (lo <= truth) & (truth <= hi)))
        n = int(c.size)
        err = c[ok] / truth[ok] - 1.0
        out[level] = {"n": n, "covered": hit, "cover": hit / n if n else float("nan"),
                      "cover_ci": wilson(hit, n), "failed": int(np.sum(~ok)),
                      "point_inside": float(np.mean((lo[ok] <= c[ok]) & (c[ok] <= hi[ok]))),
                      "bias_pct": float(100 * np.mean(err)),
                      "rms_pct": float(100 * np.sqrt(np.mean(err**2))),
                      "half_pct": float(100 * np.median((hi[ok] - lo[ok]) / 2 / truth[ok]))}
    if "c_paper" in res:  # the paper's uncorrected q/h c against the same interval
        paper, (lo, hi) = res["c_paper"].values, (runs[1], runs[2])
        err = paper / c_run - 1.0
        out["run"].update(paper_bias_pct=float(100 * np.nanmean(err)),
                          paper_rms_pct=float(100 * np.sqrt(np.nanmean(err**2))),
                          paper_inside=float(np.mean((lo <= paper) & (paper <= hi))))
    lo, hi = res["c_mean_ci_low"].values, res["c_mean_ci_high"].values
    out["condition"]["cover_repeats_mean"] = float(np.mean((lo <= cond_fixed)
                                                           & (cond_fixed <= hi)))
    return out


def study(campaigns: int, sigmas=SIGMAS, speeds=SPEEDS, kinds=KINDS,
          accuracy="reference", t_end=5.0) -> list[dict]:
    rng = np.random.default_rng(SEED)
    n = campaigns * CONDITIONS * REPEATS
    rows = []
    for name, amplitude, frequency in speeds:
        t0 = time.perf_counter()
        refs = truths(amplitude, frequency, n, rng, accuracy, t_end)
        print(f"truths {name}: {time.perf_counter() - t0:.0f} s", flush=True)
        for kind in kinds:
            ref, c_run = refs["scatter" if kind == "scatter" else "same"]
            for sigma in sigmas:
                t0 = time.perf_counter()
                data, condition, campaign = noisy(ref, sigma, kind, rng, campaigns)
                row = {"speed": name, "v_vib_mm_s": float(amplitude * 2 * np.pi * frequency),
                       "sigma_mm": sigma, "kind": kind, "campaigns": campaigns}
                for tag, _ in METHODS:
                    row[tag] = fit_cell(data, c_run, condition, campaign, tag)
                rows.append(row)
                print(json.dumps(row), f"{time.perf_counter() - t0:.0f} s", flush=True)
    return rows


def _best(fns: dict, repeats: int) -> dict:
    """Best wall time of each callable over ``repeats`` rounds, interleaved so that the
    load of a shared machine falls on all of them alike."""
    best = dict.fromkeys(fns, np.inf)
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


def campaign_timing(path: Path) -> dict:
    """Time the analyses of the bundled campaign (best of several, same run) and check
    the agreement of the two methods and the truth's coverage on it."""
    import ndt_xr

    ds = ndt_xr.open_profiles(path).load()
    ndt_xr.analyze(ds.isel(run=[0, 1]), method="simulation")  # warm-up
    times = _best({"qh_s": lambda: ndt_xr.analyze(ds, method="qh"),
                   "sim_s": lambda: ndt_xr.analyze(ds, method="simulation",
                                                   qh_bootstrap=QH_BOOTSTRAP)}, TIMING_ROUNDS)
    times.update(_best({  # without the q/h bootstrap: the jackknife interval alone
        "qh_lean_s": lambda: ndt_xr.analyze(ds, method="qh", qh_bootstrap=0),
        "sim_lean_s": lambda: ndt_xr.analyze(ds)},  # the default: no q/h bootstrap
        TIMING_ROUNDS))
    assert QH_BOOTSTRAP == int(ndt_xr.analyze(ds.isel(run=[0]), method="qh",
                                              details=True)["n_bootstrap"][0])
    # with the q/h bootstrap, so that both q/h intervals (bootstrap and jackknife) are there
    sim = ndt_xr.analyze(ds, method="simulation", qh_bootstrap=QH_BOOTSTRAP, details=True)
    ct = ds["c_true"].values
    half_sim = sim["c_ci_high"].values - sim["c"].values
    jk = (sim["c_qh_ci_high_jackknife"].values - sim["c_qh_ci_low_jackknife"].values) / 2
    boot = (sim["c_qh_ci_high"].values - sim["c_qh_ci_low"].values) / 2
    agree = np.abs(sim["c"].values - sim["c_qh"].values) <= np.hypot(half_sim, jk)
    # the bias-corrected q/h interval is centred on c_qh (the paper's is c_qh_paper)
    centre = sim["c_qh"].values
    agree_boot = np.abs(sim["c"].values - centre) <= np.hypot(half_sim, boot)
    within = {tag: float(np.mean((sim[lo].values <= ct) & (ct <= sim[hi].values)))
              for tag, lo, hi in (("sim", "c_ci_low", "c_ci_high"),
                                  ("qh", "c_qh_ci_low_jackknife", "c_qh_ci_high_jackknife"),
                                  ("qhb", "c_qh_ci_low", "c_qh_ci_high"))}
    return {"runs": int(ds.sizes["run"]), **times, "ratio": times["sim_s"] / times["qh_s"],
            "ratio_lean": times["sim_lean_s"] / times["qh_lean_s"],
            "runs_agreeing": float(np.mean(agree)),
            "runs_agreeing_boot": float(np.mean(agree_boot)),
            "sim_truth_in_interval": within["sim"], "qh_truth_in_interval": within["qh"],
            "qhb_truth_in_interval": within["qhb"]}


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(LEVELS), 1, figsize=(13, 10), sharex=True,
                             constrained_layout=True)
    labels = [f"{r['speed']} σ={r['sigma_mm']:g} {r['kind']}" for r in rows]
    x = np.arange(len(rows))
    for ax, level in zip(axes, LEVELS, strict=True):
        for j, (tag, name) in enumerate(METHODS):
            cov = np.array([100 * r[tag][level]["cover"] for r in rows])
            ci = np.array([[100 * v for v in r[tag][level]["cover_ci"]] for r in rows])
            err = np.maximum([cov - ci[:, 0], ci[:, 1] - cov], 0.0)
            ax.errorbar(x + 0.15 * (2 * j - 1), cov, yerr=err,
                        fmt="os"[j], ms=4, capsize=2, label=name)
        lo, hi = TARGETS["cover"]
        ax.axhspan(100 * lo, 100 * hi, color="C2", alpha=0.15, label="target")
        ax.set_ylabel(f"{level}: coverage [%]")
        ax.set_ylim(-3, 103)
        ax.legend(fontsize=7, loc="lower left")
    axes[-1].set_xticks(x, labels, fontsize=6, rotation=90)
    fig.savefig(path, dpi=110)
    plt.close(fig)


NOTES = """## How the simulation fit works

* **One solve per run.**  With μ and h0 fixed, c and v_vib enter the NDT equation only
  through K = c·v_vib/μ², so h(r, t; c) = S(r, (c/c_sim)·t) for a solve S at a trial c_sim.
  Each run is solved once (all runs of a chunk batched in one `simulate` call) at
  c_sim = 1.5 × the q/h estimate on a time grid twice as dense as the measurements, S is
  interpolated in time (cubic Hermite), and c follows from Gauss–Newton on α = c/c_sim
  with ∂h/∂α = t·∂S/∂t (the interpolation and the normal equations are one compiled
  pass over the samples, `ndt_xr/analysis/time_rescaling.py`).  If the optimum reaches the
  end of the solved range the run is solved again at twice the trial c.  `free_mu` /
  `free_h0` add one companion solve per free parameter (μ moved at fixed K), iterated up
  to four times.
* **The noisy first profile.**  The simulator starts from the measured first profile, so
  its error is shared by every later time.  It does not bias c measurably (see
  the table) but it is often the largest part of the uncertainty: ignoring it
  (`initial_modes=0`) the interval covers only {ablation} in the cell {ablation_cell}.
  In a prototype, smoothing the first profile (a GCV smoothing spline) left the
  spread of c unchanged: the low-wavenumber part of the noise, which the relaxation does
  not erase, survives any smoother.  It is therefore propagated: three companion solves
  from the profile plus 0.05 mm × each of the three smoothest modes cos((k − ½)πr/r0)
  give the response of c to those modes (`c_stderr_initial`).  The first profile's
  error is taken to be like any later profile's: its covariance in those modes is that
  of the whole residual profiles of the later times
  (`ndt_xr.analysis.simulation_interval.profile_covariance`), the expectation of
  resampling a whole residual profile as the first profile's error, linearised.  White
  noise of variance σ² gives σ² on each mode, as the former term (the residual variance)
  did; an error correlated along r (a profiler's baseline wander) enters at its real size
  and shape, so the interval still covers under it (the model-check study, below: 93–96 %
  of the runs; 45–87 % with the former white-noise term on runs of the same kind).  The
  pattern those modes leave in the residuals is removed before the HAC step, which would
  otherwise count it a second time.
* **Correlated residuals.**  Newey–West (Bartlett, lag ⌊4(n/100)^(2/9)⌋ = 4 here) over the
  measured times of the per-time scores (`c_stderr_noise`).
* **Numerics.**  A refit on the unperturbed "fast" companion gives c_fast; |c − c_fast|/2
  bounds the numerical error (`c_numerical`) and joins the interval in quadrature.  That
  bound assumes the fast error is at least three times the default's, which failed on a
  noise-free slow run (same-sign errors; the cubic Hermite interpolation in time adds
  ~3e-6·c that both share).  So where the statistical half width is below 4 × the
  preset's rtol × c (2e-4·c: noise-free data), a finer companion (half the node spacing, a tenth
  of the tolerances, twice the dense times, as the simulator's own error estimate) gives
  c_fine and the bound is 2·|c − c_fine|: one more solve on such runs only.
* **Cost.**  One default solve, one fast companion and three mode companions (the
  companions on the measured times only): 5 solves per run (`n_simulations`; 6 on
  noise-free runs), plus one per free parameter and iteration.

## The q/h intervals

The q/h interval (`analyze(ds, method="qh")`, CLI `ndt-xr analyze --method qh`;
`qh_bootstrap=20`) is
bias-aware (`ndt_xr/analysis/qhbias.py`): one solve of every run at its q/h c from its
measured first profile, on its measured radii and times, is the pseudo-truth; σ̂ comes
from second differences along r of the data minus the pseudo-truth; B = 20 copies with
white noise σ̂ go through the same q/h pipeline.  The bias estimate b̂ = mean − c
(`c_bias_estimate`, the "q/h bias est." column) and the spread s give the
bias-corrected interval c − b̂ ± t(B − 1)·s·√(1 + 1/B), in quadrature with half the q/h
difference of a default and a fast noise-free pseudo-truth (its numerical bound; on the
σ = 0 rows it is the whole interval).  The reported `c` is the bias-corrected c − b̂,
the centre of its own interval; the paper's c is kept as `c_paper`.  Each run's
replicate noise is drawn from a generator seeded by that run's own first profile, so
its interval depends on its data only: not on its label, its position, the other runs,
the files or the dask chunks (tests/test_invariance.py checks this with the other
results).  The noise model is white noise on the heights; a measurement with correlated
noise is not described by it.

`qh_bootstrap=0` (CLI `--qh-bootstrap 0`) gives the delete-one-time-bin jackknife alone
(bins are the blocks: the points of a bin share its two edge profiles, neighbouring bins
one profile; a Newey–West sandwich over the ~8 bins came out 20–50 % too small), at about
a tenth of the cost.  It describes the noise only: the q/h method's own bias (on
noise-free runs, the σ = 0 rows, from the finite bins and slope window; on slow noisy
runs, the upward bias of Eq. 1's |Δh|) is not in it, and it overstates the noise of slow
runs, which is where its coverage misses the target ("jk cover").  With the bootstrap it
is kept as `c_ci_low_jackknife` / `c_ci_high_jackknife`, about the paper's c (`c_paper`).
"""


ESTIMANDS = "\n".join([
    "## Estimands: what each level reports", "",
    "| level | estimand | point estimate | 95 % interval | method (attrs) |",
    "|---|---|---|---|---|",
    "| run | the run's own c: the c of the NDT law that describes that run's h(r, t) "
    "| `c` | `c_ci_low`, `c_ci_high` | `c.attrs[\"interval\"]`; the dataset's `method` |",
    "| condition | the condition's c: the mean c of a repeat of that (material, A, f); "
    "the repeats may differ from each other | `c_mean`: the mean of its repeats' `c` "
    "| `c_mean_ci_low`, `c_mean_ci_high` | `c_mean.attrs[\"interval\"]` |",
    "| overall | the campaign's c: the mean of the condition c over its conditions, each "
    "weighted equally | `overall_c_mean` | `overall_c_ci_low`, `overall_c_ci_high` "
    "| `overall_c_mean.attrs[\"interval\"]` |", "", ""]) + """\
Every interval contains its own point estimate: each is centred on it.

* **Run.**  By default (`method="simulation"`, `ndt_xr.choices.DEFAULT_FIT_METHOD`) `c`
  is the simulation fit: the c whose simulated h(r, t) matches the run's profiles best (no
  known bias), with the HAC + initial-profile interval.  It is the default because its
  intervals meet the coverage targets in every cell and at every level of the study
  below, and its rms error is about a tenth of the q/h method's.  With `method="qh"`
  (the paper's method, what the paper's figures use), `c` is the paper's Eq. 1 estimate
  corrected for
  the method's own bias, `c = c_paper − c_bias_estimate`, the bias estimated by the
  parametric bootstrap (`ndt_xr/analysis/qhbias.py`); `c_paper` keeps the uncorrected
  value (it and its jackknife interval `c_ci_*_jackknife` are what `qh_bootstrap=0`
  reports as `c`, the paper's figures' number).  Before, `c` was the uncorrected value
  while its interval was the bias-corrected one, so on slow and noise-free runs the
  reported c lay outside its own interval; the study shows the bias estimate tracks the
  bias (the rms error of the corrected c is the smaller), so the corrected value is
  reported and the interval is left as calibrated.
* **Condition.**  The standard error of the mean of n repeats is √V with
  V = max(s², mean se²)/n: s the repeats' scatter (ddof = 1), se each run's statistical
  standard error (`c_stderr_robust`).  The half width is hypot(q·√V, mean e), e each
  run's numerical bound (`c_numerical` or `c_numerical_bootstrap`, shared by the
  repeats, so not divided by √n; `c_mean_numerical`).  q = t(0.975, n − 1) where the
  repeats scatter more than their standard errors explain (s² > mean se²): the variance
  is then estimated from n values, n − 1 dof (4.30 for three), as for any mean of n
  numbers; q = 1.96 where they do not: the variance is the within-run one, which each
  run's interval has estimated from many samples, and the scatter only checks that there
  is nothing more.  For three repeats with normal errors this covers 92.7–96.8 % for any
  ratio of between-repeat to within-run scatter (a Monte Carlo over τ/se = 0 … 5; the
  dip is at τ ≈ 2 se); with τ = 0 the interval is 0.58× one run's width in the 63 % of
  conditions where s² ≤ se², as the mean of three should be.  The previous rule used
  t(0.975, 2) = 4.30 on the floor too, and was ~2.2× too wide (1.3× one run's width:
  coverage 100 %).  t(n − 1)·s/√n alone is exact but on average 1.9× the width the
  known variance gives.  A condition of one run keeps that run's interval.
* **Overall.**  The same rule one level up: the conditions are the repeats, their
  `c_mean_stderr` and `c_mean_numerical` the inputs.  Where conditions genuinely differ
  in c, the interval is that of the mean over a population of conditions (the
  between-condition scatter is then most of it); `overall_c_std` stays the plain spread
  of c over all runs.

"""


def _cell(r: dict) -> str:
    return f"{r['speed']}, σ = {r['sigma_mm']:g} mm, {r['kind']}"


def _missed(v: dict, r: dict, level: str) -> bool:
    """Whether a coverage misses its target beyond its binomial noise: its Wilson
    interval lies wholly outside the target band.  Noise-free runs (σ = 0: every level
    without scatter, the run level with it) only have to cover (≥ the band's low end):
    100 % there says the interval carries the method's and the solver's error."""
    lo, hi = TARGETS["cover"]
    if not v["n"]:
        return True
    if r["sigma_mm"] == 0 and (r["kind"] != "scatter" or level == "run"):
        return v["cover"] < lo
    return v["cover_ci"][1] < lo or v["cover_ci"][0] > hi


def _misses(rows: list[dict], timing: dict | None) -> list[str]:
    out = []
    for r in rows:
        for tag, name in METHODS:
            for level in LEVELS:
                v = r[tag][level]
                if not v["n"]:
                    out.append(f"{name}, {level}: the analysis failed ({_cell(r)}): "
                               f"{v.get('error', '')}")
                    continue
                if _missed(v, r, level):
                    ci = v["cover_ci"]
                    out.append(f"{name}, {level}: coverage {100 * v['cover']:.0f} % "
                               f"[{100 * ci[0]:.0f}, {100 * ci[1]:.0f}] ({_cell(r)})")
                if v["point_inside"] < 1.0:
                    out.append(f"{name}, {level}: the point estimate lies outside its "
                               f"interval in {100 * (1 - v['point_inside']):.0f} % "
                               f"({_cell(r)})")
    if timing and timing["ratio"] > TARGETS["time_ratio"]:
        out.append(f"campaign wall time {timing['ratio']:.1f}× the q/h analysis "
                   f"(target ≤ {TARGETS['time_ratio']:g}×)")
    return out


def _cover(v: dict, r: dict, level: str) -> str:
    ci = v["cover_ci"]
    if not v["n"]:
        return "failed ✗"
    mark = " ✗" if _missed(v, r, level) else ""
    return f"{100 * v['cover']:.0f} [{100 * ci[0]:.0f}, {100 * ci[1]:.0f}]{mark}"


def markdown(rows: list[dict], timing: dict | None, command: str, campaigns: int) -> str:
    lo, hi = TARGETS["cover"]
    n_run = campaigns * CONDITIONS * REPEATS
    lines = [
        "# Inference: the estimands of c and the coverage of their intervals", "",
        "Generated by `" + command + "` (`benchmarks/coverage.py`; do not edit by hand).", "",
        f"Machine: {machine()}", "",
        ESTIMANDS,
        "## Coverage", "",
        f"Each cell: {campaigns} campaigns of {CONDITIONS} conditions of {REPEATS} repeats "
        f"({n_run} runs, {campaigns * CONDITIONS} conditions, {campaigns} overall values) of "
        "the paper's pile (μ = 0.45, r every 0.5 mm, t every 0.05 s to 5 s, c = 0.068; "
        "truths by `accuracy=\"reference\"`) with Gaussian noise σ on every sample, "
        "the first profile included; `missing`: also 10 % of the later samples missing; "
        "`scatter`: each run's own c drawn as 0.068·(1 + 0.05·z).  Coverage [%] of the "
        "95 % interval of each level's estimand, with its Wilson 95 % binomial interval "
        f"in brackets; ✗ marks a coverage whose binomial interval lies wholly outside the "
        f"target {lo:.0%}–{hi:.0%} (noise-free runs: below {lo:.0%}).  "
        "q/h: "
        f"`analyze(ds, method=\"qh\")` (bias-corrected bootstrap, B = {QH_BOOTSTRAP}); "
        "sim: the default `analyze(ds)`, the simulation fit.  σ = 0 cells without "
        "scatter hold identical (white) or "
        "nearly identical (missing) runs: their coverage is close to 0 or 100 % by "
        "construction and says whether the interval carries the method's and the "
        "solver's error.  Bias and rms [%] are of the reported point estimate.", "",
        "| speed | σ [mm] | data | q/h run | q/h condition | q/h overall | q/h bias [%] "
        "| q/h rms [%] | sim run | sim condition | sim overall | sim bias [%] "
        "| sim rms [%] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        q, m = r["qh"], r["sim"]
        lines.append(
            f"| {r['speed']} | {r['sigma_mm']:g} | {r['kind']} "
            + "".join(f"| {_cover(q[lev], r, lev)} " for lev in LEVELS)
            + f"| {q['run']['bias_pct']:+.2f} | {q['run']['rms_pct']:.2f} "
            + "".join(f"| {_cover(m[lev], r, lev)} " for lev in LEVELS)
            + f"| {m['run']['bias_pct']:+.3f} | {m['run']['rms_pct']:.3f} |")
    paper = [r for r in rows if "paper_inside" in r["qh"]["run"]]
    if paper:
        inside = [100 * r["qh"]["run"]["paper_inside"] for r in paper]
        better = sum(r["qh"]["run"]["rms_pct"] <= r["qh"]["run"]["paper_rms_pct"]
                     for r in paper)
        worst = max(paper, key=lambda r: r["qh"]["run"]["paper_rms_pct"])
        lines += ["", "The paper's uncorrected q/h c (`c_paper`) lies inside the q/h "
                  f"run interval in {min(inside):.0f}–{max(inside):.0f} % of the runs of a "
                  f"cell (median {np.median(inside):.0f} %); the reported, bias-corrected "
                  f"c has the smaller rms error in {better} of {len(paper)} cells (largest "
                  f"paper rms {worst['qh']['run']['paper_rms_pct']:.2f} % against "
                  f"{worst['qh']['run']['rms_pct']:.2f} % corrected, {_cell(worst)})."]
    lines += ["", "![coverage per cell and level](inference.png)", ""]
    if timing:
        lines += [
            "## The bundled campaign", "",
            f"`datasets/campaign.nc` ({timing['runs']} runs), timed in the same run after "
            f"a warm-up, best of {TIMING_ROUNDS} interleaved rounds: q/h with its "
            f"bootstrap interval {timing['qh_s']:.3f} s, `method=\"simulation\"` with the "
            f"same bootstrap of its q/h starting values "
            f"{timing['sim_s']:.3f} s ({timing['ratio']:.1f}×).  Without the q/h "
            f"bootstrap (`qh_bootstrap=0`; the simulation fit's default): q/h "
            f"{timing['qh_lean_s']:.3f} s, simulation "
            f"{timing['sim_lean_s']:.3f} s.  The true c lies in the simulation fit's "
            f"interval for {100 * timing['sim_truth_in_interval']:.0f} %, in the "
            f"q/h bootstrap interval for {100 * timing['qhb_truth_in_interval']:.0f} % and in the "
            f"jackknife one for {100 * timing['qh_truth_in_interval']:.0f} % of the runs.",
            ""]
    lines += [NOTES, "## Targets not met", ""]
    misses = _misses(rows, timing)
    for _, name in METHODS:
        missed = [m for m in misses if m.startswith(name + ",") and "interval in" not in m]
        lines.append(f"{name}: {len(missed)} of {len(rows) * len(LEVELS)} (cell, level) "
                     f"coverages miss {lo:.0%}–{hi:.0%} beyond their binomial interval.")
    lines.append("")
    lines += [f"* {m}" for m in misses] if misses else ["None."]
    lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaigns", type=int, default=12,
                        help="campaigns per cell (each 3 conditions × 3 repeats)")
    parser.add_argument("--quick", action="store_true",
                        help="one small cell (canonical, σ = 0.01 mm, white; 2 campaigns, "
                             "2 s runs, default-accuracy truth), no campaign timing: the "
                             "suite's smoke test")
    parser.add_argument("--out", default=str(DOCS / "inference.md"))
    parser.add_argument("--render", action="store_true",
                        help="Only redraw the table and figure from the --out .json file.")
    parser.add_argument("--campaign", default=str(Path(__file__).resolve().parent.parent
                                                  / "datasets" / "campaign.nc"))
    args = parser.parse_args()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    command = "python benchmarks/coverage.py" + (
        " --quick" if args.quick else
        f" --campaigns {args.campaigns}" if args.campaigns != 12 else "")
    if args.render:
        saved = json.loads(out.with_suffix(".json").read_text())
        write_generated(out, markdown(saved["cells"], saved["campaign"], command,
                                      saved["cells"][0]["campaigns"]))
        figure(saved["cells"], out.with_suffix(".png"))
        return
    if args.quick:
        rows = study(2, sigmas=(0.01,), speeds=SPEEDS[1:2], kinds=("white",),
                     accuracy="default", t_end=2.0)
        timing = None
    else:
        rows = study(args.campaigns)
        timing = campaign_timing(Path(args.campaign))
        print(json.dumps(timing), flush=True)
    campaigns = 2 if args.quick else args.campaigns
    out.with_suffix(".json").write_text(json.dumps({"cells": rows, "campaign": timing},
                                                   indent=1))
    write_generated(out, markdown(rows, timing, command, campaigns))
    figure(rows, out.with_suffix(".png"))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
