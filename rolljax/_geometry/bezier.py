"""Bernstein polynomials and Bezier evaluation, shared by Bezier paths and patches.

The basis is evaluated term by term, ``C(n, i) t^i (1 - t)^(n - i)``, with a
Python loop over the *degree* (static and small), never over points: it uses
only multiplications and integer powers, so it is jet-safe and differentiable in
the control points.
"""

from __future__ import annotations

from math import comb

import jax
import jax.numpy as jnp

Array = jax.Array


def bernstein(degree: int, t: Array) -> Array:
    """The ``degree + 1`` Bernstein basis polynomials at scalar ``t``, shape ``(degree + 1,)``."""
    s = 1.0 - t
    return jnp.stack([comb(degree, i) * t**i * s ** (degree - i) for i in range(degree + 1)])


def bezier_point(control: Array, t: Array) -> Array:
    """The Bezier curve with control points ``control[i]`` (axis 0) at scalar ``t``.

    ``control`` has shape ``(n + 1, ...)``; the result has shape ``control.shape[1:]``.
    """
    basis = bernstein(control.shape[0] - 1, t).astype(control.dtype)
    return jnp.tensordot(basis, control, axes=1)
