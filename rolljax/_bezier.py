"""Bernstein polynomials and Bezier evaluation, shared by Bezier paths and patches.

Evaluated by de Casteljau's algorithm (a Python loop over the *degree*, which is
static and small, never over points): stable, jet-safe (only multiply and add),
and differentiable in the control points.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

Array = jax.Array


def de_casteljau(control: Array, t: Array) -> Array:
    """The Bezier curve with control points ``control[i]`` (axis 0) at scalar ``t``.

    ``control`` has shape ``(n + 1, ...)``; the result has shape ``control.shape[1:]``.
    """
    pts = control
    while pts.shape[0] > 1:
        pts = (1.0 - t) * pts[:-1] + t * pts[1:]
    return pts[0]
