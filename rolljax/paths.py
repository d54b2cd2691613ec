r"""Paths in a surface's parameter plane, ``path(t) -> (2,)`` for a scalar ``t``.

Combine with a surface through :func:`rolljax.curve_on_surface`.  The parameter
``t`` need not be arc length.  All paths are jet-safe and differentiable in
their parameters (captured by closure).
"""

from __future__ import annotations

from typing import Callable, Sequence

import jax
import jax.numpy as jnp

from . import _checks
from ._bezier import bezier_point

Array = jax.Array
Path = Callable[[Array], Array]


def line(start: Sequence[float] | Array, direction: Sequence[float] | Array) -> Path:
    r"""The straight line :math:`p(t) = p_0 + t\,d` in the parameter plane.

    Args:
        start: ``(2,)``, the point at ``t = 0``.
        direction: ``(2,)``, the velocity :math:`dp/dt` (must be nonzero).
    """
    p0 = _checks.check_array_shape(start, "start", (2,))
    d = _checks.check_array_shape(direction, "direction", (2,))
    if _checks.is_concrete(d) and not bool(jnp.any(d != 0)):
        raise ValueError("`direction` must be nonzero: a path with zero speed has no tangent.")

    def path(t: Array) -> Array:
        return p0 + t * d

    return path


def circle(center: Sequence[float] | Array, radius: float | Array, rate: float | Array = 1.0,
           phase: float | Array = 0.0) -> Path:
    r"""The circle :math:`p(t) = c + r(\cos(\omega t + \phi), \sin(\omega t + \phi))`.

    Args:
        center: ``(2,)``.
        radius: ``r > 0``.
        rate: angular rate :math:`\omega` (``t`` is the angle for the default 1).
        phase: :math:`\phi`, the angle at ``t = 0``.
    """
    c = _checks.check_array_shape(center, "center", (2,))
    _checks.check_positive(radius, "radius")

    def path(t: Array) -> Array:
        angle = rate * t + phase
        return c + radius * jnp.stack([jnp.cos(angle), jnp.sin(angle)])

    return path


def bezier(control_points: Array) -> Path:
    r"""The Bezier path :math:`p(t) = \sum_i B_i^n(t) P_i`, ``t`` in ``[0, 1]``.

    Args:
        control_points: shape ``(n + 1, 2)``, ``n >= 1``.  The path starts at the
            first and ends at the last control point.  Differentiable in them.
    """
    cp = jnp.asarray(control_points)
    if cp.ndim != 2 or cp.shape[1] != 2 or cp.shape[0] < 2:
        raise ValueError(f"`control_points` must have shape (n + 1, 2) with n >= 1, got shape {cp.shape}.")

    def path(t: Array) -> Array:
        return bezier_point(cp, t)

    return path
