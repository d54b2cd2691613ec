r"""Paths in a surface's parameter plane, ``path(t) -> (2,)`` for a scalar ``t``: lines,
circles, Bezier and B-spline paths (with :func:`with_ends` to keep end points fixed), and
the Hermite interpolant of samples (:func:`hermite`).

Combine with a surface through :func:`rolljax.curve_on_surface`.  The parameter
``t`` need not be arc length.  All paths are jet-safe and differentiable in
their parameters (captured by closure).

Break points.  A path that is only finitely smooth at some parameters (a
B-spline at its interior knots) says so with a ``breaks`` attribute: a tuple of
Python floats in its own parameter ``t``, sorted and distinct.  It is still called
as ``path(t) -> (2,)``.  :func:`rolljax.arc_length` (and with it
:func:`rolljax.arc_length_inverse` and :func:`rolljax.paired_states`) integrates such
a path between its breaks, so that no quadrature panel straddles one.
:func:`bspline` declares its knots; :func:`with_breaks` declares the breaks of any
path.  Lines, circles and Bezier paths are analytic and have none.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from . import _checks
from ._geometry.bezier import bezier_point

Array = jax.Array
Path = Callable[[Array], Array]


@dataclasses.dataclass(frozen=True, eq=False)
class _PiecewisePath:
    """``fn`` with its break points: immutable, and hashed and compared by identity like a closure (rolljax
    keys its compiled programs on the path), so a cached compilation never meets changed breaks."""

    fn: Path
    breaks: tuple[float, ...]

    def __call__(self, t: Array) -> Array:
        return self.fn(t)


def with_breaks(path: Path, breaks: Sequence[float]) -> Path:
    r"""``path`` with the break points ``breaks`` declared: where it is not smooth, in its parameter ``t``.

    :func:`rolljax.arc_length` then places quadrature panel edges at the breaks that lie
    between its limits.  Breaks ``path`` already declares are kept (the union is taken).

    Args:
        path: ``path(t) -> (2,)``, smooth (analytic) between the breaks.
        breaks: Python numbers (static, not traced), in any order.

    Returns:
        ``path(t) -> (2,)``, the same function, with a ``breaks`` attribute: the sorted,
        distinct break points as a tuple of floats.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import paths, surfaces
        >>> kink = paths.with_breaks(lambda t: jnp.stack([t, 2 * jnp.maximum(t - 0.3, 0.0)]), (0.3,))  # a corner
        >>> kink.breaks, [round(float(x), 4) for x in kink(0.5)]
        ((0.3,), [0.5, 0.4])
        >>> curve = rolljax.curve_on_surface(surfaces.plane(), kink)
        >>> round(float(rolljax.arc_length(curve, 0.0, 1.0)), 5)  # two straight pieces: 0.3 + 0.7 sqrt(5)
        1.86525
    """
    _checks.check_callable(path, "path")
    items = _checks.as_tuple(breaks, "breaks", "a sequence of Python numbers (static)")
    if not all(isinstance(b, numbers.Real) for b in items):
        raise TypeError(
            f"`breaks` must be Python numbers (static), got {[type(b).__name__ for b in items]}; "
            "break points fix the quadrature's panels, so they cannot be traced."
        )
    values = tuple(float(b) for b in items)
    if not all(map(math.isfinite, values)):
        raise ValueError(f"`breaks` must be finite, got {values}.")
    values = set(values) | {float(b) for b in getattr(path, "breaks", ())}
    return _PiecewisePath(path.fn if isinstance(path, _PiecewisePath) else path, tuple(sorted(values)))


def line(start: Sequence[float] | Array, direction: Sequence[float] | Array) -> Path:
    r"""The straight line :math:`p(t) = p_0 + t\,d` in the parameter plane.

    Args:
        start: ``(2,)``, the point at ``t = 0``.
        direction: ``(2,)``, the velocity :math:`dp/dt` (must be nonzero).

    Returns:
        ``path(t) -> (2,)``, for a scalar ``t``.

    Example:
        >>> import rolljax
        >>> p = rolljax.paths.line((1.0, 2.0), (3.0, -1.0))
        >>> [float(x) for x in p(2.0)]  # p0 + 2 d
        [7.0, 0.0]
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

    Returns:
        ``path(t) -> (2,)``, for a scalar ``t``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> p = rolljax.paths.circle((1.0, 0.0), 2.0, rate=2.0)
        >>> round(float(jnp.linalg.norm(p(0.3) - jnp.array([1.0, 0.0]))), 4)  # the radius
        2.0
        >>> [round(float(x), 4) + 0.0 for x in p(jnp.pi / 4)]  # angle 2 t = pi / 2: c + (0, r)
        [1.0, 2.0]
    """
    c = _checks.check_array_shape(center, "center", (2,))
    _checks.check_positive(radius, "radius")
    for value, name in ((rate, "rate"), (phase, "phase")):
        _checks.check_real_scalar(value, name)

    def path(t: Array) -> Array:
        angle = rate * t + phase
        return c + radius * jnp.stack([jnp.cos(angle), jnp.sin(angle)])

    return path


def bezier(control_points: Array) -> Path:
    r"""The Bezier path :math:`p(t) = \sum_i B_i^n(t) P_i`, ``t`` in ``[0, 1]``.

    Args:
        control_points: shape ``(n + 1, 2)``, ``n >= 1``.  The path starts at the
            first and ends at the last control point.  Differentiable in them.

    Returns:
        ``path(t) -> (2,)``, for a scalar ``t``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> p = rolljax.paths.bezier(jnp.array([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]]))
        >>> [float(x) for x in p(0.0)], [float(x) for x in p(1.0)]  # first and last control points
        ([0.0, 0.0], [2.0, 0.0])
        >>> [float(x) for x in p(0.5)]  # (P0 + 2 P1 + P2) / 4
        [1.0, 1.0]
    """
    cp = _checks.as_real_array(control_points, "control_points", "a real array of shape (n + 1, 2)")
    if cp.ndim != 2 or cp.shape[1] != 2 or cp.shape[0] < 2:
        raise ValueError(f"`control_points` must have shape (n + 1, 2) with n >= 1, got shape {cp.shape}.")

    def path(t: Array) -> Array:
        return bezier_point(cp, t)

    return path


def with_ends(start: Sequence[float] | Array, interior: Array, end: Sequence[float] | Array) -> Array:
    """Control points ``[start, *interior, end]``: fit the interior, keep the end points fixed.

    Args:
        start, end: ``(2,)``.
        interior: ``(m, 2)``, ``m >= 0``.

    Returns:
        ``(m + 2, 2)``, for :func:`bezier` or :func:`bspline`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> rolljax.paths.with_ends((0.0, 0.0), jnp.array([[1.0, 1.0]]), (2.0, 0.0)).tolist()
        [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]
    """
    a = _checks.check_array_shape(start, "start", (2,))
    b = _checks.check_array_shape(end, "end", (2,))
    mid = _checks.check_array_shape(interior, "interior", (None, 2))
    return jnp.concatenate([a[None], mid, b[None]], axis=0)


def bspline(control_points: Array, degree: int = 3) -> Path:
    r"""The clamped uniform B-spline path of ``degree`` through ``control_points``, ``t`` in ``[0, 1]``.

    Knots ``[0]*(k+1) + uniform interior + [1]*(k+1)`` for ``n`` control points and degree
    ``k``: the path starts at the first and ends at the last control point, is
    ``C^(k-1)``, and moving one control point changes it only on ``k + 1`` spans.
    The basis is evaluated by the Cox-de Boor recursion over all basis functions at
    once (no dynamic indexing; jet-safe), differentiable in the control points.

    On each span the path is a polynomial; at an interior knot its ``k``-th derivative
    jumps (in general).  The path declares them as its ``breaks`` (see :func:`with_breaks`), so
    :func:`rolljax.arc_length`, :func:`rolljax.arc_length_inverse` and
    :func:`rolljax.paired_states` integrate span by span: the arc length is as accurate
    as for a smooth path, and its derivatives (with respect to the limits and the
    control points) are those of the value.

    Args:
        control_points: ``(n, 2)`` with ``n >= degree + 1``.
        degree: the polynomial degree ``k >= 1`` (static).

    Returns:
        ``path(t) -> (2,)``, for a scalar ``t``, with ``path.breaks``: the ``n - k - 1``
        interior knots ``i / (n - k)``, Python floats (``()`` for ``n = k + 1``, a Bezier path).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> p = rolljax.paths.bspline(jnp.array([[0.0, 0.0], [1.0, 2.0], [3.0, 2.0], [4.0, 0.0]]))  # the cubic Bezier
        >>> [round(float(x), 4) for x in p(0.5)]  # (P0 + 3 P1 + 3 P2 + P3) / 8
        [2.0, 1.5]
        >>> [float(x) for x in p(1.0)]  # clamped: ends at the last control point
        [4.0, 0.0]
        >>> rolljax.paths.bspline(jnp.zeros((6, 2)), degree=2).breaks  # 6 points, degree 2: 4 spans
        (0.25, 0.5, 0.75)
    """
    cp = _checks.as_real_array(control_points, "control_points", "a real array of shape (n, 2)")
    degree = _checks.static_int(degree, "degree")
    if cp.ndim != 2 or cp.shape[1] != 2 or cp.shape[0] < degree + 1:
        raise ValueError(
            f"`control_points` must have shape (n, 2) with n >= degree + 1 = {degree + 1}, got shape {cp.shape}."
        )
    n = cp.shape[0]
    inner = [i / (n - degree) for i in range(1, n - degree)]
    knots = [0.0] * (degree + 1) + inner + [1.0] * (degree + 1)
    last = n - 1  # the last non-empty span [knots[last], knots[last + 1]] is closed at t = 1

    def path(t: Array) -> Array:
        basis = []
        for i in range(len(knots) - 1):
            lo, hi = knots[i], knots[i + 1]
            inside = (t >= lo) & ((t < hi) | ((i == last) & (t <= hi))) if hi > lo else jnp.zeros((), bool)
            basis.append(jnp.where(inside, 1.0, 0.0).astype(cp.dtype))
        for p in range(1, degree + 1):
            nxt = []
            for i in range(len(knots) - 1 - p):
                term = 0.0
                if knots[i + p] > knots[i]:
                    term = term + (t - knots[i]) / (knots[i + p] - knots[i]) * basis[i]
                if knots[i + p + 1] > knots[i + 1]:
                    term = term + (knots[i + p + 1] - t) / (knots[i + p + 1] - knots[i + 1]) * basis[i + 1]
                nxt.append(term + jnp.zeros_like(t))
            basis = nxt
        return jnp.tensordot(jnp.stack(basis), cp, axes=1)

    return with_breaks(path, inner)


def _quintic_basis(s: Array) -> tuple[Array, ...]:
    r"""The six quintic Hermite polynomials on ``[0, 1]``: weights of
    ``(y0, h y0', h^2 y0'', h^2 y1'', h y1', y1)``.

    Each is 1 in one of the six conditions ``p(0), p'(0), p''(0), p''(1), p'(1), p(1)``
    and 0 in the other five (checked in the tests by reproducing quintics exactly).
    """
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    h5 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5
    return (
        1.0 - h5,
        s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
        0.5 * (s2 - 3.0 * s3 + 3.0 * s4 - s5),
        0.5 * (s3 - 2.0 * s4 + s5),
        -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
        h5,
    )


def _cubic_basis(s: Array) -> tuple[Array, ...]:
    """The four cubic Hermite polynomials: weights of ``(y0, h y0', h y1', y1)``."""
    s2 = s * s
    s3 = s2 * s
    h3 = 3.0 * s2 - 2.0 * s3
    return 1.0 - h3, s - 2.0 * s2 + s3, s3 - s2, h3


def hermite(times: Array, values: Array, rates: Array, accelerations: Array | None = None) -> Path:
    r"""The piecewise Hermite interpolant of samples of a path: quintic with accelerations, else cubic.

    On the interval :math:`[t_i, t_{i+1}]`, with :math:`h = t_{i+1} - t_i` and
    :math:`s = (t - t_i)/h`,

    .. math::
        p(t) = H_0(s) y_i + H_1(s) h y_i' + H_2(s) h^2 y_i'' + H_3(s) h^2 y_{i+1}''
               + H_4(s) h y_{i+1}' + H_5(s) y_{i+1},

    :math:`H_5 = 10s^3 - 15s^4 + 6s^5 = 1 - H_0`, :math:`H_1 = s - 6s^3 + 8s^4 - 3s^5`,
    :math:`H_2 = (s^2 - 3s^3 + 3s^4 - s^5)/2`, :math:`H_3 = (s^3 - 2s^4 + s^5)/2`,
    :math:`H_4 = -4s^3 + 7s^4 - 3s^5`: the path and its first two derivatives take
    the given values at every sample (:math:`C^2`), and for smooth data the error of
    the k-th derivative is :math:`O(h^{6-k})`.  Without ``accelerations`` it is the
    cubic Hermite interpolant (:math:`C^1`, error :math:`O(h^{4-k})`).  Outside
    ``[t_0, t_{n-1}]`` the first or last polynomial piece is extended.

    Args:
        times: ``(n,)``, strictly increasing, ``n >= 2`` (not necessarily uniform).
        values: ``(n, d)``, the samples :math:`y_i`.
        rates: ``(n, d)``, their derivatives :math:`y_i'`.
        accelerations: ``(n, d)``, the second derivatives :math:`y_i''`, or None.

    Returns:
        ``path(t) -> (d,)`` for a scalar ``t``, built from polynomials only
        (jet-safe); differentiable in ``t`` and in the samples.  For ``d = 2`` it is a
        path for :func:`rolljax.curve_on_surface` (:func:`rolljax.partner_curve` builds one).

    Raises:
        ValueError: on inconsistent shapes; in eager calls also if ``times`` is not
            strictly increasing.

    Example:
        >>> import jax, jax.numpy as jnp, rolljax
        >>> t = jnp.linspace(0.0, 1.0, 3)
        >>> y = jnp.stack([t**5, t], -1)
        >>> p = rolljax.paths.hermite(t, y, jnp.stack([5 * t**4, 1 + 0 * t], -1), jnp.stack([20 * t**3, 0 * t], -1))
        >>> round(float(p(0.3)[0]), 6), round(float(jax.jacfwd(jax.jacfwd(p))(0.3)[0]), 4)  # quintics are exact
        (0.00243, 0.54)
    """
    times = _checks.check_array_shape(times, "times", (None,))
    n = times.shape[0]
    if n < 2:
        raise ValueError(f"`times` must have at least 2 samples, got {n}.")
    values = _checks.check_array_shape(values, "values", (n, None))
    d = values.shape[1]
    rates = _checks.check_array_shape(rates, "rates", (n, d))
    if accelerations is not None:
        accelerations = _checks.check_array_shape(accelerations, "accelerations", (n, d))
    if _checks.is_concrete(times) and not bool(np.all(np.diff(np.asarray(times)) > 0)):
        raise ValueError("`times` must be strictly increasing.")

    def path(t: Array) -> Array:
        t = jnp.asarray(t, times.dtype)
        # the interval index is piecewise constant in t: no derivative flows through it
        i = jnp.clip(jnp.searchsorted(times, t, side="right") - 1, 0, n - 2)
        t0, t1 = times[i], times[i + 1]
        h = t1 - t0
        s = (t - t0) / h
        if accelerations is None:
            b = _cubic_basis(s)
            return b[0] * values[i] + b[1] * h * rates[i] + b[2] * h * rates[i + 1] + b[3] * values[i + 1]
        b = _quintic_basis(s)
        hh = h * h
        return (b[0] * values[i] + b[1] * h * rates[i] + b[2] * hh * accelerations[i]
                + b[3] * hh * accelerations[i + 1] + b[4] * h * rates[i + 1] + b[5] * values[i + 1])

    return path
