"""Sphinx configuration of rolljax's documentation site.

Build (README.md, "Documentation"): ``pip install -e ".[docs]" && sphinx-build -W -b html docs docs/_build/html``.
The pages are the Markdown files of docs/ (MyST), README.md as the front page (docs/index.md), the API
reference docs/api.md (autodoc of the Google-style docstrings, through napoleon) and the notebooks
notebooks/NN_name.ipynb (MyST-NB, through the link docs/notebooks -> ../notebooks), rendered with the
outputs they were committed with: the build executes no notebook (``python notebooks/build.py`` does).
"""

import os
import pathlib
import sys

from sphinx import addnodes
from sphinx.transforms import SphinxTransform

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # document the source tree beside this file, not some installed copy

import rolljax  # noqa: E402

project = "rolljax"
author = "rolljax developers"
copyright = "rolljax developers, MIT license"
release = version = rolljax.__version__

extensions = [
    "myst_nb",  # MyST-NB: MyST-Parser's Markdown, and the notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
]

source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
# make_figure.py and the figures are not pages (no .md/.ipynb suffix); _build is the output
exclude_patterns = ["_build", "**/.ipynb_checkpoints"]

# MyST-NB: show each notebook's committed outputs, never run a kernel at build time
nb_execution_mode = "off"
nb_merge_streams = True  # consecutive prints of a cell in one output block
nb_render_markdown_format = "myst"  # Markdown outputs (06's benchmark tables) with MyST's tables, not CommonMark

# MyST: $...$ and $$...$$ maths, and heading anchors so that [text](page.md#a-heading) links resolve
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3

# autodoc: members in source order, signatures with their annotations, defaults as written
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False

# MathJax 4 breaks a displayed formula wider than the page at its operators (roll_forward's system of
# equations), where it would otherwise run past the right edge into a horizontal scroll bar
mathjax4_config = {"output": {"displayOverflow": "linebreak"}}

html_theme = "furo"
html_title = f"rolljax {release}"


def _skip_tuple_fields(app, what, name, obj, skip, options):
    """NamedTuple fields are described by each class's ``Attributes:`` section: not again as members.  A
    deprecated alias (a docstring that starts "The old name") is listed in CHANGELOG.md, not in the API."""
    if type(obj).__name__ == "_tuplegetter":
        return True
    doc = getattr(obj.fget if isinstance(obj, property) else obj, "__doc__", None) or ""
    if doc.startswith("The old name"):
        return True
    return None


class _RepositoryFileLinks(SphinxTransform):
    """Markdown links to files of the repository, as README.md (the front page) and the pages write them.

    A link to the source of a page of the site (``notebooks/01_paper_examples.ipynb`` from README.md, which
    MyST reads relative to docs/, where that path is a page only through the link docs/notebooks) becomes a
    link to that page. A link to any other file of the repository (benchmarks/README.md, CHANGELOG.md,
    LICENSE) becomes a download: Sphinx copies the file into the site (``_downloads/``), so the link works
    wherever the site is served. A link to a file that does not exist is left to MyST, which reports it
    (an error under ``-W``).
    """

    default_priority = 870  # before the doctree-read event (880), where Sphinx collects the downloads

    def apply(self, **kwargs):
        pages = {self.env.doc2path(doc).resolve(): doc for doc in self.env.found_docs}
        here = pathlib.Path(self.env.doc2path(self.env.docname)).parent
        for node in list(self.document.findall(addnodes.pending_xref)):
            if node.get("reftype") != "myst":
                continue
            file = self._repository_file(node)
            if file is None:
                continue
            if file in pages:  # a page after all: MyST resolves it (and checks its #anchor)
                node["refdomain"], node["reftarget"] = "doc", pages[file]
                continue
            download = addnodes.download_reference(
                "", "", refdomain=None, reftype="myst", refdoc=self.env.docname, refexplicit=True,
                reftarget=os.path.relpath(file, here), classes=["xref", "download", "myst"])
            download += node.children
            node.replace_self(download)

    def _repository_file(self, node):
        if node.get("refdomain") == "doc":  # a path that looked like a page: docname = the path without suffix
            if node["reftarget"] in self.env.found_docs:
                return None
            stem = pathlib.Path(self.env.srcdir, node["reftarget"])
            found = [stem.with_name(stem.name + s) for s in source_suffix if stem.with_name(stem.name + s).is_file()]
            file = found[0] if found else None
        elif node.get("refdomain") is None:  # a relative path, from the Markdown file the link is written in
            path = node["reftarget"].split("#", 1)[0]
            file = pathlib.Path(node.source or self.env.doc2path(self.env.docname)).parent / path if path else None
        else:
            return None
        if file is None or not file.is_file() or ROOT not in file.resolve().parents:
            return None
        return file.resolve()


def setup(app):
    app.connect("autodoc-skip-member", _skip_tuple_fields)
    app.add_transform(_RepositoryFileLinks)
