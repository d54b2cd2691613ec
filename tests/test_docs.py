"""The API reference stays complete: every public function documents its arguments, returns and an example,
and the README names it."""

import inspect
import pathlib

import pytest

import rolljax
from rolljax import examples, losses, paths, surfaces

README = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text()


def _public_functions():
    found = []
    for module, prefix in ((rolljax, "rolljax."), (surfaces, "surfaces."), (paths, "paths."), (losses, "losses."),
                           (examples, "examples.")):
        for name, obj in vars(module).items():
            if name.startswith("_") or not inspect.isfunction(obj):
                continue
            if module is not rolljax and obj.__module__ != module.__name__:
                continue  # imported helpers
            found.append((prefix + name, obj))
    return found


FUNCTIONS = _public_functions()


def test_public_namespace_is_what_the_package_defines():
    # nothing leaks from the standard library into rolljax's namespace
    for name, obj in vars(rolljax).items():
        if name.startswith("_") or inspect.ismodule(obj):
            continue
        assert getattr(obj, "__module__", "").startswith("rolljax"), name
    assert len(FUNCTIONS) > 40


@pytest.mark.parametrize("name, fn", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_docstring_has_args_returns_and_example(name, fn):
    doc = inspect.getdoc(fn) or ""
    params = [p for p in inspect.signature(fn).parameters.values() if p.kind is not p.VAR_KEYWORD]
    if params:
        assert "Args:" in doc, f"{name}: no Args section"
        for p in params:
            assert p.name in doc.split("Args:", 1)[1], f"{name}: argument `{p.name}` is not documented"
    assert "Returns:" in doc, f"{name}: no Returns section"
    assert ">>>" in doc, f"{name}: no example"


@pytest.mark.parametrize("name", [n for n, _ in FUNCTIONS if n.startswith("rolljax.")])
def test_readme_names_every_top_level_function(name):
    assert f"`{name}" in README, f"{name} is not in the README's API table"
