"""The documentation site (docs/conf.py, Sphinx with MyST, autodoc and napoleon) is complete and builds.

docs/api.md must document every public name: each name of ``rolljax``'s namespace (functions, classes,
warnings; modules aside) and each function or class defined in ``rolljax.surfaces``, ``paths``, ``losses``,
``examples`` and ``plot``, with one autodoc directive inside an ``{eval-rst}`` block.  When a name is
missing (or gone), the failure prints the exact lines to add (or remove).  Every page docs/*.md is in the
site through the glob of docs/index.md's first toctree, and every notebook notebooks/NN_name.ipynb through
the link docs/notebooks -> ../notebooks and the glob of its "Notebooks" toctree; the notebooks are shown
with their committed outputs, never executed by the build.  The build itself runs as README.md says, with
warnings as errors, into a temporary directory.
"""

import importlib
import inspect
import io
import pathlib
import re
import warnings

import pytest
from docutils import nodes

import rolljax

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
API = DOCS / "api.md"
MODULES = ("rolljax.surfaces", "rolljax.paths", "rolljax.losses", "rolljax.examples", "rolljax.plot")
# a Markdown table that was not parsed: a paragraph of |-rows whose second line is |---| (smartquotes: |—|)
MARKDOWN_TABLE = re.compile(r"\s*\|.*\|\s*\n\s*\|\s*[-:\u2013\u2014]")
DIRECTIVE = re.compile(r"^\.\. (autofunction|autoclass|autoexception|automodule):: (\S+)", re.MULTILINE)


def public_names() -> dict[str, object]:
    """Every public name the API reference must document, fully qualified, with its object."""
    names = {}
    for name, obj in vars(rolljax).items():
        if not name.startswith("_") and not inspect.ismodule(obj):
            names[f"rolljax.{name}"] = obj
    for module_name in MODULES:
        for name, obj in vars(importlib.import_module(module_name)).items():
            if name.startswith("_") or not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if obj.__module__ == module_name:  # defined there, not imported from elsewhere
                names[f"{module_name}.{name}"] = obj
    return names


def directive_for(name: str, obj: object) -> str:
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return f".. autoexception:: {name}"
    if inspect.isclass(obj):
        return f".. autoclass:: {name}\n   :members:\n   :inherited-members: tuple"
    return f".. autofunction:: {name}"


def where_to_add(name: str) -> str:
    module = name.rsplit(".", 1)[0]
    if module == "rolljax":
        sections = re.findall(r"^## ([^`\n]+)$", API.read_text(), re.MULTILINE)
        return "in the ```{eval-rst} block of the section of docs/api.md that fits (" + ", ".join(sections) + ")"
    return f"in the ```{{eval-rst}} block of the section ## `{module}` of docs/api.md"


def documented() -> list[tuple[str, str]]:
    text = API.read_text()
    blocks = re.findall(r"^```\{eval-rst\}\n(.*?)^```$", text, re.MULTILINE | re.DOTALL)
    return [m for block in blocks for m in DIRECTIVE.findall(block)]


def test_api_reference_names_every_public_name():
    names = public_names()
    assert len(names) > 100, sorted(names)
    listed = {name for kind, name in documented() if kind != "automodule"}
    missing = [name for name in names if name not in listed]
    assert not missing, "docs/api.md does not document these public names; add\n\n" + "\n\n".join(
        f"{directive_for(name, names[name])}\n\n    {where_to_add(name)}" for name in missing)


def test_api_reference_names_nothing_that_is_gone():
    names = public_names()
    stale = [f".. {kind}:: {name}" for kind, name in documented()
             if name not in (MODULES if kind == "automodule" else names)]
    assert not stale, "docs/api.md documents names that rolljax no longer has (renamed or removed); remove\n" + (
        "\n".join(stale))
    counts = {}
    for _, name in documented():
        counts[name] = counts.get(name, 0) + 1
    assert not [n for n, c in counts.items() if c > 1], "documented twice in docs/api.md"
    assert {name for kind, name in documented() if kind == "automodule"} == set(MODULES)


def test_every_docs_page_is_in_the_site():
    index = (DOCS / "index.md").read_text()
    toctrees = re.findall(r"^```\{toctree\}\n(.*?)^```$", index, re.MULTILINE | re.DOTALL)
    assert toctrees, "docs/index.md has no toctree"
    lines = toctrees[0].splitlines()
    assert ":glob:" in lines and "*" in lines, "docs/index.md's toctree must take every docs/*.md by its glob `*`"
    notebooks = [t.splitlines() for t in toctrees if ":caption: Notebooks" in t.splitlines()]
    assert notebooks and ":glob:" in notebooks[0] and "notebooks/*" in notebooks[0], (
        "docs/index.md needs a toctree with `:caption: Notebooks` taking every notebook by its glob `notebooks/*`")
    link = DOCS / "notebooks"
    assert link.is_symlink() and link.resolve() == ROOT / "notebooks", "docs/notebooks must link to ../notebooks"
    for page in DOCS.glob("*.md"):
        first = page.read_text().lstrip().splitlines()[0]
        assert page.name == "index.md" or first.startswith("# "), f"{page.name}: a page starts with its `# title`"


def test_build_command_is_documented():
    readme = (ROOT / "README.md").read_text()
    assert 'python -m pip install -e ".[docs]" && sphinx-build -W -b html docs docs/_build/html' in readme
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    for package in ("sphinx", "myst-parser", "myst-nb", "furo"):  # what docs/conf.py loads
        assert any(req.startswith(package) for req in extras["docs"]), f"the docs extra lacks {package}"
    for package in ("sphinx", "myst-parser", "myst-nb"):  # what the build below needs
        assert any(req.startswith(package) for req in extras["test"]), f"the test extra lacks {package}"
    assert "docs/_build/" in (ROOT / ".gitignore").read_text().splitlines()


def test_site_builds_without_warnings(tmp_path):
    """Sphinx reads every page and resolves every reference, as ``sphinx-build -W`` does, in this process.

    The ``dummy`` builder runs everything but the HTML writer (reading, autodoc, the cross-reference
    resolution where broken links are reported), and rolljax is already imported here: about 8 s of CPU,
    where the documented HTML build in a fresh process takes about 14 s.
    """
    try:
        from sphinx.application import Sphinx
        from sphinx.util.docutils import docutils_namespace, patch_docutils
    except ImportError:
        pytest.fail('Sphinx is not installed: pip install -e ".[test]" (or ".[docs]") installs it')
    log = io.StringIO()
    with patch_docutils(DOCS), docutils_namespace(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Python warnings of Sphinx's own dependencies are not the site's
        app = Sphinx(DOCS, DOCS, tmp_path / "out", tmp_path / "doctrees", "dummy", status=None, warning=log,
                     freshenv=True)
        app.build()
    problems = re.sub(r"\x1b\[[0-9;]*m", "", log.getvalue())  # without the terminal's colours
    assert not problems, f"sphinx-build -W would fail:\n{problems}"
    assert {page.stem for page in DOCS.glob("*.md")} <= set(app.env.all_docs), "a page of docs/ was not read"
    notebooks = {f"notebooks/{nb.stem}" for nb in (ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")}
    assert len(notebooks) >= 6 and notebooks <= set(app.env.all_docs), "a notebook was not read"
    assert app.config.nb_execution_mode == "off", "the build must show the committed outputs, not run the notebooks"
    tables = {doc: len(list(app.env.get_doctree(doc).findall(nodes.table))) for doc in sorted(notebooks)}
    left_as_text = [(doc, paragraph.astext()[:60]) for doc in sorted(notebooks)
                    for paragraph in app.env.get_doctree(doc).findall(nodes.paragraph)
                    if MARKDOWN_TABLE.match(paragraph.astext())]
    assert not left_as_text, f"Markdown tables of notebook outputs shown as text, not tables: {left_as_text}"
    assert tables["notebooks/06_batching"] > 0, tables  # its benchmark tables, a Markdown output
    objects = app.env.get_domain("py").objects
    not_rendered = [name for name in public_names() if name not in objects]
    assert not not_rendered, f"autodoc rendered no entry for {not_rendered}"
    deprecated = [name for name in objects if name.endswith(".omega_frame")]
    assert not deprecated, f"the API reference shows deprecated aliases (CHANGELOG.md lists them): {deprecated}"
    assert "rolljax.Kinematics.omega_contact" in objects  # the members themselves are rendered
