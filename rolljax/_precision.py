"""Float64 that cannot be missed: one warning per process when JAX runs in float32.

JAX computes in float32 unless ``jax_enable_x64`` is set, and rolljax follows the dtype of its
inputs (it never sets global configuration).  Rolling motions integrated in float32 keep about
six digits: the README's example slips by about 4e-6 instead of 1e-12, and long rolls drift
further (docs/batching.md).  So the first call of a public function with x64 off warns, once per
process, with the line that turns float64 on.  Users who chose float32 silence it with the
standard warnings filter::

    warnings.filterwarnings("ignore", category=rolljax.Float32Warning)
"""

from __future__ import annotations

import functools
import warnings
from typing import Any, Callable, TypeVar

import jax

F = TypeVar("F", bound=Callable[..., Any])

_warned = False


class Float32Warning(UserWarning):
    """JAX is running in float32 (``jax_enable_x64`` is off); rolljax's accuracy figures are float64."""


_MESSAGE = (
    "JAX is running in float32 (jax_enable_x64 is off), so rolljax computes in float32: about six digits, "
    "and integrated motions drift (the README example slips by ~4e-6 instead of ~1e-12). For float64, put "
    'jax.config.update("jax_enable_x64", True) at the start of your program, before any computation. '
    'If float32 is what you want: warnings.filterwarnings("ignore", category=rolljax.Float32Warning).'
)


def warn_if_float32() -> None:
    """Warn once per process if x64 is off."""
    global _warned
    if not _warned and not jax.config.jax_enable_x64:  # pyright: ignore[reportAttributeAccessIssue]  # set at run time
        _warned = True
        warnings.warn(_MESSAGE, Float32Warning, stacklevel=3)


def checks_precision(fn: F) -> F:
    """``fn`` with :func:`warn_if_float32` on each call (same name, docstring and signature)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        warn_if_float32()
        return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
