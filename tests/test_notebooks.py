"""Every notebook is in sync with its jupytext source, executes without error, and writes non-empty figures."""

import pathlib
import re

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

HERE = pathlib.Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(HERE.glob("*.ipynb"))
SOURCES = sorted(HERE.glob("[0-9][0-9]_*.py"))


def _cells(nb):
    return [(c.cell_type, c.source) for c in nb.cells]


def test_every_source_has_its_notebook():
    assert SOURCES, "the notebooks' sources notebooks/NN_name.py are missing"
    assert [p.stem for p in SOURCES] == [p.stem for p in NOTEBOOKS]


@pytest.mark.parametrize("source", SOURCES, ids=[p.stem for p in SOURCES])
def test_notebook_matches_its_source(source):
    """The committed .ipynb has the code and markdown cells of its .py (rebuild: python notebooks/build.py)."""
    expected = _cells(jupytext.read(source))
    committed = _cells(nbformat.read(source.with_suffix(".ipynb"), as_version=4))
    assert {kind for kind, _ in expected} == {"markdown", "code"}, f"{source.name}: no `# %%` / `# %% [markdown]` cells"
    for i, (want, got) in enumerate(zip(expected, committed)):
        assert got == want, f"{source.name}: cell {i} of the .ipynb differs from its source; run notebooks/build.py"
    assert len(committed) == len(expected), f"{source.name}: {len(committed)} cells, its source has {len(expected)}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    (tmp_path / "figures").mkdir()
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    sources = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    written = (re.findall(r"savefig\(\"(figures/[^\"]+)\"", sources)
               + re.findall(r"\"(figures/[^\"]+\.(?:gif|mp4))\"", sources))
    assert written, "a notebook should save its figures"
    for name in written:
        f = tmp_path / name
        assert f.exists() and f.stat().st_size > 5_000, name
    # the committed copy has its outputs (it renders where the repository is browsed)
    assert all(c.get("outputs") is not None for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")
    assert any(c.get("outputs") for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")


def test_notebooks_exist():
    assert any(p.stem.startswith("01_paper_examples") for p in NOTEBOOKS)
