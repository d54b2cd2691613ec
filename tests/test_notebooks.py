"""Every notebook executes without error, and the figures it writes are non-empty PNGs."""

import pathlib
import re

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((pathlib.Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    (tmp_path / "figures").mkdir()
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    sources = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    written = re.findall(r"savefig\(\"(figures/[^\"]+)\"", sources) + re.findall(r"\"(figures/[^\"]+\.(?:gif|mp4))\"", sources)
    assert written, "a notebook should save its figures"
    for name in written:
        f = tmp_path / name
        assert f.exists() and f.stat().st_size > 5_000, name
    # the committed copy has its outputs (it renders where the repository is browsed)
    assert all(c.get("outputs") is not None for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")
    assert any(c.get("outputs") for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")


def test_notebooks_exist():
    assert any(p.stem.startswith("01_paper_examples") for p in NOTEBOOKS)
