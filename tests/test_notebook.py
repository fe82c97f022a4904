"""The campaigns notebook (docs/campaigns.ipynb) executes without errors."""

from __future__ import annotations

from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
NOTEBOOK = DOCS / "campaigns.ipynb"
CAMPAIGN = DOCS.parent / "datasets" / "campaign.nc"


@pytest.mark.skipif(not CAMPAIGN.exists(), reason="bundled campaign datasets/campaign.nc missing")
def test_campaigns_notebook_executes():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(DOCS)}})
    client.execute()  # raises CellExecutionError naming the failing cell
    errors = [out for cell in nb.cells if cell.cell_type == "code"
              for out in cell.get("outputs", []) if out.get("output_type") == "error"]
    assert not errors
    shown = [out for cell in nb.cells if cell.cell_type == "code"
             for out in cell.get("outputs", []) if "image/png" in out.get("data", {})]
    assert len(shown) >= 3  # collapse, c vs v_vib, measured vs simulated
