"""A large eager campaign is analysed in blocks of runs, with the same result.

``analyze`` of eager heights larger than ``EAGER_BLOCK_BYTES`` runs block after block of
runs (the chunked-campaign path, dask's synchronous scheduler), so that the analysis's
temporaries exist for one block at a time (the memory is measured by
``benchmarks/bench_analysis_cost.py``).  Here the limit is lowered so that the bundled
campaign is split: every variable, attribute and warning must be what one block gives.
"""

from __future__ import annotations

import warnings

import pytest
import xarray as xr

import ndt_xr
from ndt_xr.analysis import fit as fit_module


@pytest.fixture(scope="module")
def campaign():
    """20 bundled runs; run 7's frames reversed (a growing pile: the model check warns)."""
    ds = ndt_xr.open_profiles(ndt_xr.example_data("campaign.nc")).load().isel(
        run=slice(0, 20))
    h = ds["h"].values.copy()
    h[7] = h[7, ::-1]
    return ds.assign(h=ds["h"].copy(data=h))


def _analyze(ds, **options):
    """The analysis and the package's own warnings (at the declared minimum versions dask
    adds a FutureWarning of its own to any chunked analysis: not ours to compare)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = ndt_xr.analyze(ds, **options)
    return out, sorted(str(w.message) for w in caught
                       if issubclass(w.category, ndt_xr.NDTWarning))


@pytest.mark.parametrize("options", [{}, {"method": "qh", "qh_bootstrap": 4},
                                     {"details": True}])
def test_blocks_of_runs_give_the_one_block_result(campaign, monkeypatch, options):
    whole, whole_warnings = _analyze(campaign, **options)
    per_run = campaign["h"].nbytes / campaign.sizes["run"]
    monkeypatch.setattr(fit_module, "EAGER_BLOCK_BYTES", int(6.5 * per_run))  # 6 runs
    assert fit_module._eager_block(campaign) == 6
    blocked, blocked_warnings = _analyze(campaign, **options)
    assert all(v.chunks is None for v in blocked.variables.values())  # an eager result
    # per run: identical; reductions over the runs (the condition and overall levels) to
    # their summation order (docs/campaigns.md: a last-bit difference, seen at the declared
    # minimum versions in overall_c_std)
    runs = [name for name, v in whole.variables.items() if "run" in v.dims]
    xr.testing.assert_identical(blocked[runs], whole[runs])
    xr.testing.assert_allclose(blocked, whole, rtol=1e-12, atol=0.0)
    assert blocked.attrs == whole.attrs
    assert {k: v.attrs for k, v in blocked.variables.items()} == {
        k: v.attrs for k, v in whole.variables.items()}
    assert blocked_warnings == whole_warnings
    assert any(w.startswith("run ") and "does not describe" in w for w in whole_warnings)


def test_small_and_lazy_campaigns_are_not_split(campaign):
    assert fit_module._eager_block(campaign) == 0  # 20 runs: 1.3 MB
    assert fit_module._eager_block(campaign.chunk({"run": 5})) == 0  # the user's chunks


def test_the_block_holds_at_least_one_run(campaign, monkeypatch):
    three = campaign.isel(run=slice(0, 3))
    whole = ndt_xr.analyze(three, method="qh", qh_bootstrap=0)
    monkeypatch.setattr(fit_module, "EAGER_BLOCK_BYTES", 1)  # less than one run
    assert fit_module._eager_block(three) == 1
    xr.testing.assert_identical(ndt_xr.analyze(three, method="qh", qh_bootstrap=0), whole)
