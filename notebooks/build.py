"""Build the notebooks from their sources and execute them in place (outputs are committed).

    python notebooks/build.py            # all notebooks
    python notebooks/build.py 01         # those whose name starts with 01

The source of each notebook is ``notebooks/NN_name.py`` in jupytext's percent format (``# %%``
starts a code cell, ``# %% [markdown]`` a markdown cell whose lines are ``# ``-commented): the file
that is edited, linted and reviewed. This script reads it with jupytext, executes it with nbclient
in a fresh kernel whose working directory is ``notebooks/`` (figures go to ``notebooks/figures/``),
and writes ``NN_name.ipynb`` with its outputs. ``tests/test_notebooks.py`` checks that the cells of
every committed ``.ipynb`` equal those of its source, and executes the notebooks.

Each notebook uses only rolljax's public API.
"""

import pathlib
import sys

import jupytext
import nbformat
from nbclient import NotebookClient

HERE = pathlib.Path(__file__).resolve().parent
KERNELSPEC = {"name": "python3", "display_name": "Python 3", "language": "python"}


def sources(prefix: str = "") -> list[pathlib.Path]:
    """The notebook sources ``NN_name.py`` whose name starts with ``prefix``, in order."""
    return [p for p in sorted(HERE.glob("[0-9][0-9]_*.py")) if p.name.startswith(prefix)]


def notebook(source: pathlib.Path) -> nbformat.NotebookNode:
    """The unexecuted notebook of a source: its cells, no cell metadata, stable cell ids."""
    nb = jupytext.read(source)
    nb.metadata = nbformat.NotebookNode(kernelspec=KERNELSPEC)
    for i, cell in enumerate(nb.cells):
        cell.metadata = nbformat.NotebookNode()
        cell.id = f"cell-{i:02d}"
    return nb


def build(source: pathlib.Path) -> pathlib.Path:
    nb = notebook(source)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(HERE)}}).execute()
    path = source.with_suffix(".ipynb")
    nbformat.write(nb, path)
    return path


if __name__ == "__main__":
    for source in sources(sys.argv[1] if len(sys.argv) > 1 else ""):
        print("wrote", build(source))
