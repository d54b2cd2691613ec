"""A traced program kept between processes, for the console commands (``jax.export``).

JAX's persistent compilation cache keeps XLA's compilations, not the tracing and lowering that
come before them; for ``rolljax paper`` those take as long as the rest of a cached run together.
:func:`cached_call` keeps the lowered program itself, a :class:`jax.export.Exported` (pickled
without its function for differentiation: ``Exported.serialize`` needs the flatbuffers package,
which rolljax does not require), in a file whose name is a hash of everything the program depends
on: rolljax's source files, the versions of jax and jaxlib, the backend, float64, ``XLA_FLAGS``
and the caller's options.  A later process with the same hash reads the file and runs the program
without tracing it (its XLA compilation is then a hit of the persistent cache); a missing or
unreadable file means tracing as usual, and writing the file again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import pathlib
import pickle
import tempfile
from typing import Any, Callable

import jax
from jax import export


def program_key(*options: Any) -> str:
    """A hash of rolljax's source, jax's and jaxlib's versions, the backend, float64, ``XLA_FLAGS``, ``options``."""
    import jaxlib.version

    digest = hashlib.sha256()
    package = pathlib.Path(__file__).resolve().parent
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    x64 = jax.config.jax_enable_x64  # pyright: ignore[reportAttributeAccessIssue]  # a run-time option
    for part in (jax.__version__, jaxlib.version.__version__, jax.default_backend(), x64,
                 os.environ.get("XLA_FLAGS", ""), *options):
        digest.update(repr(part).encode() + b"\0")
    return digest.hexdigest()[:32]


def cached_call(fn: Callable[[], Any], directory: str | None, name: str, *options: Any) -> Any:
    """``jax.jit(fn)()`` for a function of no arguments; with a ``directory``, its traced program kept there.

    ``name`` and ``options`` (anything with a stable ``repr`` that changes what ``fn`` computes)
    enter the file's key with :func:`program_key`.
    """
    if directory is None:
        return jax.jit(fn)()
    path = os.path.join(directory, f"{name}-{program_key(name, *options)}.jax_exported")
    try:
        with open(path, "rb") as fh:
            exported = pickle.load(fh)
    except Exception:  # missing, unreadable or from another version: trace instead
        exported = export.export(jax.jit(fn))()
        # the Exported itself, pickled: jax's own serialize() needs the flatbuffers package, not a dependency
        _write(path, pickle.dumps(dataclasses.replace(exported, _get_vjp=None)))
    return exported.call()


def _write(path: str, data: bytes) -> None:
    """``data`` to ``path`` whole or not at all (a process may read it meanwhile); nothing on a read-only cache."""
    directory = os.path.dirname(path)
    try:
        os.makedirs(directory, exist_ok=True)
        fd, temporary = tempfile.mkstemp(dir=directory, suffix=".tmp")
    except OSError:
        return
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(temporary, path)
    except OSError:
        os.unlink(temporary)
