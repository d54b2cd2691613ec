r"""Arc length along a curve and its inverse, differentiable in the curve's parameters.

.. math:: s(t_0, t_1) = \int_{t_0}^{t_1} |\dot M(t)|\,dt

by composite Gauss-Legendre quadrature (``panels`` equal panels of ``nodes``
points each, so ``panels * nodes`` evaluations of the speed): for an analytic
curve the error decays geometrically with ``nodes``; the default (16 panels of 8
nodes) gives 1e-14 relative on the paper's example B.  The inverse, the parameter
reached after arc length ``s``, is Newton's method on that quadrature,
``t <- t - (s(t_0, t) - s) / |\dot M(t)|``, for a fixed number of iterations, so
both functions are pure, jit, vmap and differentiate (through the iterations, which
have converged) with respect to ``t``, ``s`` and any parameter the curve closes over.

Piecewise paths.  At a parameter where the curve is only finitely smooth (a knot
of :func:`rolljax.paths.bspline`) a panel that straddles it converges slowly, and
the derivative of the quadrature in its upper limit is no longer the speed that
:func:`arc_length_inverse` differentiates with.  A curve whose ``curve.path``
(set by :func:`~rolljax.curve_on_surface`) has a ``breaks`` attribute, a tuple of
Python floats ``b_i`` in the path's parameter, is therefore integrated between its
breaks: those between ``t_0`` and ``t_1`` become extra panel edges.  In the fraction
``u = (t - t_0)/(t_1 - t_0)`` the edges are the sorted union of the ``panels + 1``
uniform edges ``k / panels`` and ``(b_i - t_0)/(t_1 - t_0)`` clipped to ``[0, 1]``, a
static number of edges whatever ``t_0, t_1`` are: a break outside the interval
gives a panel of zero width, which adds exactly zero.  With ``nodes`` points on each
panel that is ``(panels + len(breaks)) * nodes`` evaluations of the speed, every panel
inside one smooth piece and no wider than a uniform one, so the error is that of a
smooth curve.  No branch depends on the traced ``t_0, t_1``; the value and its
derivatives in ``t_0``, ``t_1`` and the curve's parameters come from the same sum,
and its derivative in ``t_1`` is the speed at ``t_1`` to the accuracy of the
quadrature.  A curve without breaks gets the uniform rule.

Use them to pair two curves at equal arc length while their shapes change
(the no-slip condition ``s = s'`` of Sec. III).
"""

from __future__ import annotations

import numbers
from functools import cache

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._geometry.curve import Curve, as_curve
from .._geometry.vector import norm
from .curve_pair import as_contact

Array = jax.Array


@cache
def _gauss_legendre(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(nodes)
    return x, w


def speed(curve: Curve, t: Array) -> Array:
    """``|d point / dt|`` at ``t`` (one forward-mode pass)."""
    _, dp = jax.jvp(lambda s: _checks.check_output_shape(curve.point(s), (3,), "point"), (t,), (jnp.ones_like(t),))
    return norm(dp)


def _check_quadrature(panels: int, nodes: int) -> None:
    _checks.static_int(panels, "panels")
    _checks.static_int(nodes, "nodes")


def _breaks(curve: Curve) -> tuple[float, ...]:
    """The sorted, distinct break points ``curve.path.breaks`` (``()`` for a path without them)."""
    breaks = getattr(curve.path, "breaks", None) if curve.path is not None else None
    if breaks is None:
        return ()
    try:
        items = tuple(breaks)
    except TypeError:
        items = None
    if items is None or not all(isinstance(b, numbers.Real) for b in items):
        raise TypeError(
            "`curve.path.breaks` must be a sequence of Python numbers (static parameters where the path is "
            f"not smooth), got {type(breaks).__name__} ({breaks!r:.60})."
        )
    values = tuple(sorted({float(b) for b in items}))
    if not all(np.isfinite(values)):
        raise ValueError(f"`curve.path.breaks` must be finite, got {values}.")
    return values


def _length(curve: Curve, t0: Array, t1: Array, panels: int, nodes: int) -> Array:
    x, w = _gauss_legendre(nodes)
    dtype = jnp.result_type(t0, t1)
    breaks = _breaks(curve)
    if not breaks:
        edges = jnp.linspace(0.0, 1.0, panels + 1, dtype=dtype)
        mid = 0.5 * (edges[1:] + edges[:-1])
        half = 0.5 / panels
        frac = (mid[:, None] + half * jnp.asarray(x, dtype)[None, :]).reshape(-1)  # in (0, 1)
        ts = t0 + (t1 - t0) * frac
        speeds = jax.vmap(lambda t: speed(curve, t))(ts)
        weights = jnp.tile(jnp.asarray(w, dtype), panels) * half
        return (t1 - t0) * jnp.sum(weights * speeds)
    # Panel edges in the fraction u = (t - t0) / (t1 - t0): the uniform ones and the breaks between t0 and t1.
    # A break outside, or on an end, becomes the constant u = 0 or 1 (zero tangent: with jnp.clip's
    # half-and-half tangent at a tie, a break at t1 sorted after the uniform edge 1 would move the end of the
    # integral and halve d/dt1).  Sorting in u orders the edges from t0 towards t1 for either sign of
    # t1 - t0.  At t1 = t0 every break is at u = 0 (the "safe where": no NaN in the unselected branch's
    # derivative), so d/dt1 is still the speed at t0.
    d = t1 - t0
    empty = d == 0
    u_breaks = (jnp.asarray(breaks, dtype) - t0) / jnp.where(empty, 1.0, d)
    u_breaks = jnp.where(empty | (u_breaks <= 0), 0.0, jnp.where(u_breaks >= 1, 1.0, u_breaks))
    edges = jnp.sort(jnp.concatenate([jnp.linspace(0.0, 1.0, panels + 1, dtype=dtype), u_breaks]))
    mid = 0.5 * (edges[1:] + edges[:-1])
    half = 0.5 * (edges[1:] - edges[:-1])
    frac = (mid[:, None] + half[:, None] * jnp.asarray(x, dtype)[None, :]).reshape(-1)
    speeds = jax.vmap(lambda t: speed(curve, t))(t0 + d * frac).reshape(half.shape[0], nodes)
    return d * jnp.sum(half[:, None] * jnp.asarray(w, dtype)[None, :] * speeds)


def arc_length(curve: Curve, t0: Array, t1: Array, panels: int = 16, nodes: int = 8) -> Array:
    r"""The arc length :math:`\int_{t_0}^{t_1}|\dot M|\,dt` of ``curve`` (negative if ``t1 < t0``).

    Composite Gauss-Legendre quadrature of the speed: ``panels`` equal panels of ``nodes``
    points between ``t0`` and ``t1``, each further split at the break points of
    ``curve.path`` that lie between them (``curve.path.breaks``, as declared by
    :func:`rolljax.paths.bspline` and :func:`rolljax.paths.with_breaks`), so no panel
    straddles a point where the curve is not smooth; ``(panels + len(breaks)) * nodes``
    evaluations of the speed.

    Args:
        curve: a :class:`~rolljax.Curve` (``curve.point`` is integrated; ``curve.path``,
            if set, is read only for its ``breaks``).
        t0, t1: scalar parameters.
        panels, nodes: the composite Gauss-Legendre rule (static ints).

    Returns:
        A scalar.  Differentiable in ``t0``, ``t1`` and the curve's parameters
        (``d/dt1`` is the speed at ``t1``, also at a break).

    Raises:
        TypeError: if ``curve.path.breaks`` is not a sequence of Python numbers.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> circle = rolljax.Curve(lambda t: jnp.stack([2 * jnp.cos(t), 2 * jnp.sin(t), 0 * t]),
        ...                        lambda t: jnp.array([0.0, 0.0, 1.0]))
        >>> round(float(rolljax.arc_length(circle, 0.0, jnp.pi)), 5)   # half a circle of radius 2
        6.28319
        >>> polyline = rolljax.paths.bspline(jnp.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0]]), degree=1)
        >>> polyline.breaks  # its corners, at t = 1/3 and 2/3
        (0.3333333333333333, 0.6666666666666666)
        >>> plane_curve = rolljax.curve_on_surface(rolljax.surfaces.plane(), polyline)
        >>> round(float(rolljax.arc_length(plane_curve, 0.0, 1.0)), 5)  # sides 1, 2, 1; panels split at the corners
        4.0
    """
    as_curve(curve)
    _check_quadrature(panels, nodes)
    t0 = _checks.as_float_scalar(t0, "t0")
    t1 = _checks.as_float_scalar(t1, "t1")
    return _length(curve, t0, t1, panels, nodes)


def arc_length_inverse(curve: Curve, t0: Array, s: Array, iterations: int = 8, panels: int = 16,
                       nodes: int = 8) -> Array:
    r"""The parameter ``t`` with :func:`arc_length` ``(curve, t0, t) = s``.

    Newton's method from ``t0 + s / |\dot M(t_0)|``, ``iterations`` steps (static),
    each a quadrature of :func:`arc_length` (``(panels + len(breaks)) * nodes`` speed
    evaluations, split at the break points of ``curve.path``).  The curve must have
    nonzero speed between ``t0`` and the answer.

    Args:
        curve: a :class:`~rolljax.Curve`.
        t0: scalar start parameter.
        s: scalar arc length (negative goes backwards).
        iterations: Newton steps (quadratic convergence; 8 reaches float64
            precision from the linear first guess on smooth curves and B-splines).
        panels, nodes: the quadrature of each step, as in :func:`arc_length` (static ints).

    Returns:
        A scalar ``t``.  Differentiable in ``t0``, ``s`` and the curve's parameters;
        first derivatives are exact (implicit differentiation of ``s(t0, t) = s``,
        with the exact speed: they agree with finite differences of the value because
        the quadrature's derivative in its upper limit is that speed, which needs the
        panels split at the breaks of a piecewise path), higher ones are not.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> circle = rolljax.Curve(lambda t: jnp.stack([2 * jnp.cos(t), 2 * jnp.sin(t), 0 * t]),
        ...                        lambda t: jnp.array([0.0, 0.0, 1.0]))
        >>> round(float(rolljax.arc_length_inverse(circle, 0.0, jnp.pi)), 4)  # radius 2: t = s / 2 = pi / 2
        1.5708
    """
    as_curve(curve)
    _check_quadrature(panels, nodes)
    _checks.static_int(iterations, "iterations")
    t0 = _checks.as_float_scalar(t0, "t0")
    s = _checks.as_float_scalar(s, "s")
    _breaks(curve)  # checked here, outside the compiled function
    return _checks.call_cached(_inverse_jit, (0, 3, 4, 5), curve, t0, s, int(iterations), int(panels), int(nodes))


def _inverse(curve: Curve, t0: Array, s: Array, iterations: int, panels: int, nodes: int) -> Array:
    t = t0 + s / speed(curve, t0)

    def newton(_, t):
        return t - (_length(curve, t0, t, panels, nodes) - s) / speed(curve, t)

    t_star = jax.lax.stop_gradient(jax.lax.fori_loop(0, int(iterations), newton, t))
    # One more Newton step from the converged t*, differentiated: its derivative is
    # -(d_theta L d theta + d_t0 L dt0 - ds) / speed(t*), the implicit-function theorem,
    # exact to first order (the residual L(t*) - s vanishes).  Autodiff through all the
    # iterations gives the same numbers but traces 8 quadratures per derivative, which
    # multiplies the compile time of a fit's loss.
    return t_star - (_length(curve, t0, t_star, panels, nodes) - s) / jax.lax.stop_gradient(speed(curve, t_star))


# Jitted with the curve static: an eager call compiles its Newton loop once per curve and options (a
# fresh loop body per call would compile anew); under an outer transformation it is inlined.
_inverse_jit = jax.jit(_inverse, static_argnums=(0, 3, 4, 5))


def paired_states(contact, state0: Array, s: Array, iterations: int = 8, panels: int = 16, nodes: int = 8) -> Array:
    r"""Contact states at arc lengths ``s`` from ``state0`` on **both** curves (the pairing ``s = s'``).

    ``state[k] = [t_A(s_k), t_B(s_k)]`` with ``arc_length(L, t_A0, t_A) = arc_length(L', t_B0, t_B) = s_k``:
    the states that rolling without slip visits, independent of the rolling speed.

    Args:
        contact: a :class:`~rolljax.Contact`.
        state0: ``(2,)``, the starting state.
        s: ``(n,)`` arc lengths (or a scalar, giving ``(2,)``).
        iterations, panels, nodes: Newton steps and quadrature of :func:`arc_length_inverse` (static ints);
            each curve's quadrature is split at the break points of its path, as in :func:`arc_length`
            (B-spline paths: at their knots).

    Returns:
        ``(n, 2)`` (or ``(2,)``).  Differentiable in ``state0``, ``s`` and the
        curves' parameters (as control points of B-spline paths), so the pairing follows
        the shapes while they are fitted; the first derivatives are those of the values.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths
        >>> line = rolljax.curve_on_surface(surfaces.plane(), paths.line([0.0, 0.0], [1.0, 0.0]))  # ds/dt = 1
        >>> equator = rolljax.curve_on_surface(surfaces.sphere(2.0), paths.line([jnp.pi / 2, 0.0], [0.0, 1.0]), -1)
        >>> state = rolljax.paired_states(rolljax.Contact(line, equator), [0.0, 0.0], jnp.pi)  # s = pi on both
        >>> [round(float(x), 4) for x in state]  # the equator has ds'/dt = 2: t' = s / 2
        [3.1416, 1.5708]
    """
    from .._checks import as_state

    as_contact(contact)
    state0 = as_state(state0, "state0")
    s = _checks.as_real_array(s, "s", "a real number or an array of shape (n,)").astype(state0.dtype)
    if s.ndim > 1:
        raise ValueError(f"`s` must be a scalar or have shape (n,), got shape {s.shape}.")
    _checks.static_int(iterations, "iterations")
    _check_quadrature(panels, nodes)
    return _checks.call_cached(_paired_jit, (0, 3, 4, 5), contact, state0, s, int(iterations), int(panels), int(nodes))


def _paired(contact, state0: Array, s: Array, iterations: int, panels: int, nodes: int) -> Array:
    def one(sk: Array) -> Array:
        return jnp.stack([
            arc_length_inverse(contact.fixed, state0[0], sk, iterations, panels, nodes),
            arc_length_inverse(contact.moving, state0[1], sk, iterations, panels, nodes),
        ])

    return one(s) if s.ndim == 0 else jax.vmap(one)(s)


_paired_jit = jax.jit(_paired, static_argnums=(0, 3, 4, 5))
