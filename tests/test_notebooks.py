"""Every notebook runs top to bottom in small mode (AFCJAX_SMALL=1), so none can rot."""
from pathlib import Path

import pytest

NB = Path(__file__).resolve().parent.parent / "notebooks"


@pytest.mark.parametrize("name", sorted(p.name for p in NB.glob("*.ipynb")))
def test_notebook_executes(name, tmp_path, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    monkeypatch.setenv("AFCJAX_SMALL", "1")
    monkeypatch.setenv("AFCJAX_NB_OUT", str(tmp_path))
    nb = nbformat.read(NB / name, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(NB)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
