"""Make the bundled synthetic campaign ``datasets/campaign.nc`` (fixed seed).

Four materials of Tsuji et al. (2018), Table 1 (μ = tan θc = 0.45, 0.45, 0.46, 0.65),
five vibration conditions (A, f) each with 2 ≤ Γ ≤ 10 and v_vib within 10–200 mm/s,
three repeats: 60 runs.  Each run starts from the paper's pile h − h0 ∝ r0^1.6 − r^1.6
(r0 = 40 mm, h0 = 1 mm, edge slope 0.9 μ) and is relaxed by the project's own
simulator (``ndt_xr.simulate``) with c drawn per run from N(0.068, 0.014).  The
profiles are then "measured": r every 0.5 mm, time every 0.05 s to 5 s, Gaussian
height noise σ = 0.02 mm, and a few dropouts (isolated NaN samples and one missing
profile).  The true c of each run is kept in the variable ``c_true``.

Run:  python datasets/make_campaign.py [--out datasets/campaign.nc]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import ndt_xr

SEED = 20180323
MATERIALS = (  # name, mu = tan(theta_c) (Table 1)
    ("alumina 0.5 mm", 0.45),
    ("alumina 1.0 mm", 0.45),
    ("zirconia 0.5 mm", 0.46),
    ("rough sand 1.0 mm", 0.65),
)
CONDITIONS = (  # amplitude [mm], frequency [Hz]
    (0.40, 50.0),    # v_vib 126 mm/s, Gamma 4.0
    (0.10, 100.0),   # v_vib  63 mm/s, Gamma 4.0
    (0.04, 200.0),   # v_vib  50 mm/s, Gamma 6.4 (the paper's main condition)
    (0.01, 300.0),   # v_vib  19 mm/s, Gamma 3.6
    (0.005, 500.0),  # v_vib  16 mm/s, Gamma 5.0
)
REPEATS = 3
C_MEAN, C_STD = 0.068, 0.014
NOISE_MM = 0.02


def make(seed: int = SEED):
    """Return the synthetic campaign as a profiles dataset."""
    rng = np.random.default_rng(seed)
    rows = [(m, mu, a, f, k) for m, mu in MATERIALS for a, f in CONDITIONS
            for k in range(1, REPEATS + 1)]
    material = [r[0] for r in rows]
    mu = np.array([r[1] for r in rows])
    amplitude = np.array([r[2] for r in rows])
    frequency = np.array([r[3] for r in rows])
    labels = [f"M{1 + [m for m, _ in MATERIALS].index(r[0])}-A{r[2]:g}mm-f{r[3]:g}Hz-{r[4]}"
              for r in rows]
    like = ndt_xr.paper_pile(mu=mu, amplitude=amplitude, frequency=frequency, material=material,
                             run=labels, dr=0.5, t_end=5.0, dt_out=0.05)
    c_true = np.clip(rng.normal(C_MEAN, C_STD, len(rows)), 0.02, None)
    sim = ndt_xr.simulate(like, c_true)
    h = sim["h"].values.copy()
    h += rng.normal(0.0, NOISE_MM, h.shape)
    drop = rng.random(h.shape) < 5e-4  # isolated dropouts
    h[drop] = np.nan
    h[rng.integers(len(rows)), rng.integers(1, h.shape[1]), :] = np.nan  # one lost profile
    ds = sim[["h", "amplitude", "frequency", "mu", "r0", "h0"]].copy()
    ds["h"] = (("run", "time", "r"), h, dict(sim["h"].attrs))
    ds["material"] = ("run", np.asarray(material))
    ds["c_true"] = ("run", c_true, {"units": "1", "long_name": "relaxation efficiency c "
                                    "used to simulate the run (truth)"})
    ds.attrs = {
        "title": "ndt-xr synthetic campaign (NOT measured data)",
        "source": "datasets/make_campaign.py: ndt_xr.simulate on ndt_xr.paper_pile, "
                  f"seed {seed}, c ~ N({C_MEAN}, {C_STD}), height noise {NOISE_MM} mm",
        "references": "Tsuji, Otsuki & Katsuragi, Phys. Rev. Lett. 120, 128001 (2018)",
    }
    return ds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).with_name("campaign.nc")))
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args()
    path = ndt_xr.save_profiles(make(args.seed), args.out, overwrite=True)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
