"""The example notebooks run from top to bottom without an error (nbclient, a fresh kernel each),
and what they show is what the package computes."""

from __future__ import annotations

from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))


def _execute(path: Path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(path, as_version=4)
    # the kernel is this interpreter (the test environment), whatever kernels are installed
    from jupyter_client.kernelspec import NATIVE_KERNEL_NAME

    client = nbclient.NotebookClient(nb, timeout=300, kernel_name=NATIVE_KERNEL_NAME,
                                     resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    return nb


def test_there_are_three_notebooks():
    assert {p.name for p in NOTEBOOKS} >= {"flight.ipynb", "campaign.ipynb", "apollo11_record.ipynb"}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path):
    nb = _execute(path)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    if path.stem == "flight":
        # the Result's repr is readable: no raw numpy scalars, the outcome and the events shown
        text = "".join(o.get("data", {}).get("text/plain", "") for o in outputs if "data" in o)
        assert "np.float64" not in text and "landed" in text and "touchdown" in text
        assert any("image/png" in o.get("data", {}) for o in outputs)  # r.plot() drew a figure
    if path.stem == "apollo11_record":
        html = "".join(o.get("data", {}).get("text/html", "") for o in outputs if "data" in o)
        assert "throttle_recovery" in html and "simulated - flown" in html
