"""Framed curves: a curve together with the unit normal of the surface it lies on.

A :class:`Curve` is the input to everything else in rolljax.  Its two callables
take a scalar parameter ``t`` (any parameterization, not necessarily arc length)
and return 3-vectors:

* ``point(t) -> (3,)``: the curve;
* ``normal(t) -> (3,)``: the unit normal of the surface at ``point(t)``.

The normal fixes the Darboux frame of the curve (``e3`` is the normal, ``e1`` the
unit tangent, ``e2 = e3 x e1``) and hence the signs of the geodesic and normal
curvature.  In a :class:`~rolljax.Contact` the fixed body A's normal must point
*out of* A and the moving body B's normal *into* B (Cui and Dai, Sec. III).

Curves are immutable pytrees with no array leaves: the callables are static, so
a curve can be passed straight to a ``jax.jit``-compiled function (it is hashed
by the identity of its callables) and is never mapped over by ``jax.vmap``.
Shape parameters (a radius, control points) enter by closure; to differentiate
with respect to them, build the curve inside the function you differentiate.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import jax
import jax.numpy as jnp

from .. import _checks
from .surface import ImplicitSurface, check_surface, is_implicit, local_geometry
from .vector import ccross, cdot, components, cunit, norm, stack, unit

Array = jax.Array


@dataclasses.dataclass(frozen=True)
class Curve:
    """A curve ``point(t)`` on a surface with unit normal ``normal(t)``.

    Args:
        point: ``point(t) -> (3,)``, the curve, for a scalar parameter ``t``.
        normal: ``normal(t) -> (3,)``, the unit normal of the surface the curve
            lies on, at ``point(t)``.  It must be perpendicular to the tangent;
            it is renormalized, so its length need only be nonzero.
        surface: optional, the parametric surface ``surface(uv) -> (3,)`` the
            curve was built from (set by :func:`curve_on_surface`).
        path: optional, the path ``path(t) -> (2,)`` in the surface's parameter
            domain (set by :func:`curve_on_surface`).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> circle = rolljax.Curve(
        ...     point=lambda t: jnp.stack([jnp.cos(t), jnp.sin(t), 0.0 * t]),
        ...     normal=lambda t: jnp.array([0.0, 0.0, 1.0]))
        >>> round(float(rolljax.invariants(circle, 0.3).kg), 5)  # unit circle, normal +z
        1.0
    """

    point: Callable[[Array], Array]
    normal: Callable[[Array], Array]
    surface: Callable[[Array], Array] | None = None
    path: Callable[[Array], Array] | None = None

    def __post_init__(self) -> None:
        _checks.check_callable(self.point, "point")
        _checks.check_callable(self.normal, "normal")


jax.tree_util.register_dataclass(Curve, data_fields=[], meta_fields=["point", "normal", "surface", "path"])


def as_curve(curve: Any, name: str = "curve") -> Curve:
    """``curve`` if it is a :class:`Curve`; a ``TypeError`` naming ``name`` otherwise."""
    if not isinstance(curve, Curve):
        raise TypeError(
            f"`{name}` must be a rolljax.Curve, got {type(curve).__name__}; build one with "
            "rolljax.Curve(point, normal), rolljax.curve_on_surface or rolljax.curve_on_implicit."
        )
    return curve


def _surface_point(surface: Callable, uv: Array, name: str = "surface") -> Array:
    return _checks.check_output_shape(surface(uv), (3,), name)


def surface_normal(surface: Callable | ImplicitSurface, uv: Array, orientation: int = 1) -> Array:
    """``orientation * normalize(S_u x S_v)`` at ``uv``; NaN where the parameterization is singular.

    For a :class:`~rolljax.ImplicitSurface` ``uv`` is the point ``(3,)`` and the normal is
    ``orientation * grad f / |grad f|`` (NaN where ``grad f`` vanishes).

    Singular means ``|S_u x S_v| <= eps |S_u| |S_v|`` (machine epsilon of the
    dtype): a vanishing partial derivative, as at the pole of a sphere's
    latitude-longitude chart, or parallel partials.

    Args:
        surface: a chart ``surface(uv) -> (3,)`` or a :class:`~rolljax.ImplicitSurface`.
        uv: parameter point, shape ``(2,)``; for an implicit surface the point, ``(3,)``.
        orientation: ``+1`` or ``-1``, the sign of the normal.

    Returns:
        ``(3,)``, the unit normal (NaN at a singular point).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> sphere, uv = rolljax.surfaces.sphere(1.0), jnp.array([0.7, 0.3])
        >>> n = rolljax.surface_normal(sphere, uv)  # the unit sphere's outward normal is the point itself
        >>> bool(jnp.allclose(n, sphere(uv), atol=1e-6)), bool(jnp.allclose(rolljax.surface_normal(sphere, uv, -1), -n))
        (True, True)
    """
    check_surface(surface, "surface")
    orientation = _checks.check_orientation(orientation)
    if is_implicit(surface):
        x = _checks.check_array_shape(uv, "uv", (3,))
        return local_geometry(surface, x, orientation, "surface").frame[:, 2]
    uv = _checks.check_array_shape(uv, "uv", (2,))

    def point(x: Array) -> Array:
        return _surface_point(surface, x)

    # Two JVPs rather than jacfwd: same work, and the partials stay as components.
    su = components(jax.jvp(point, (uv,), (jnp.array([1.0, 0.0], uv.dtype),))[1])
    sv = components(jax.jvp(point, (uv,), (jnp.array([0.0, 1.0], uv.dtype),))[1])
    n = ccross(su, sv)
    eps = _checks.machine_eps(uv.dtype)
    unit_n, _ = cunit(n, (eps * eps) * cdot(su, su) * cdot(sv, sv))
    return orientation * stack(unit_n)


def curve_on_surface(surface: Callable[[Array], Array], path: Callable[[Array], Array], orientation: int = 1) -> Curve:
    """The curve ``surface(path(t))`` with normal ``orientation * normalize(S_u x S_v)``.

    Args:
        surface: ``surface(uv) -> (3,)`` with ``uv`` of shape ``(2,)``; any
            regular parameterization (orthogonal or not).  The catalogue in
            :mod:`rolljax.surfaces` documents which way ``S_u x S_v`` points.
        path: ``path(t) -> (2,)``, a path in the parameter domain (see
            :mod:`rolljax.paths`).
        orientation: ``+1`` or ``-1``; flips the normal, and with it ``e2``, the
            signs of ``kg`` and ``kn`` (``tau_g`` is unchanged).

    Returns:
        A :class:`Curve`.  At a singular point of the parameterization the normal
        is NaN (and eager calls of the frame functions raise ``ValueError``).

    Example:
        >>> import rolljax
        >>> from rolljax import surfaces, paths
        >>> equator = rolljax.curve_on_surface(
        ...     surfaces.sphere(2.0), paths.line([1.5707963267948966, 0.0], [0.0, 1.0]), orientation=-1)
        >>> round(float(rolljax.invariants(equator, 0.1).kn), 5)  # inward normal: kn = 1/r
        0.5
    """
    _checks.check_callable(surface, "surface")
    _checks.check_callable(path, "path")
    orientation = _checks.check_orientation(orientation)

    def uv_of(t: Array) -> Array:
        return _checks.check_output_shape(path(t), (2,), "path")

    def point(t: Array) -> Array:
        return _surface_point(surface, uv_of(t))

    def normal(t: Array) -> Array:
        return surface_normal(surface, uv_of(t), orientation)

    return Curve(point=point, normal=normal, surface=surface, path=path)


def curve_on_implicit(f: Callable[[Array], Any], point: Callable[[Array], Array]) -> Curve:
    """A curve ``point(t)`` on the implicit surface ``f(x) = 0``, normal ``grad f / |grad f|``.

    Args:
        f: ``f(x) -> ()`` for ``x`` of shape ``(3,)``.  The normal points towards
            increasing ``f`` (negate ``f`` to flip it).
        point: ``point(t) -> (3,)``, a curve that lies on ``f = 0`` (not checked).

    Returns:
        A :class:`Curve`; the normal is NaN where ``grad f`` vanishes.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> ball = lambda x: 1.0 - jnp.sum(x**2)          # grad points inwards
        >>> eq = lambda t: jnp.stack([jnp.cos(t), jnp.sin(t), 0.0 * t])
        >>> round(float(rolljax.invariants(rolljax.curve_on_implicit(ball, eq), 0.0).kn), 5)
        1.0
    """
    _checks.check_callable(f, "f")
    _checks.check_callable(point, "point")

    def scalar_f(x: Array) -> Array:
        value = jnp.asarray(f(x))
        if value.shape != ():
            raise ValueError(f"`f` must return a scalar, got shape {value.shape}.")
        return value

    def normal(t: Array) -> Array:
        x = _checks.check_output_shape(point(t), (3,), "point")
        g = jax.jacfwd(scalar_f)(x)  # forward mode: jet-safe and fuses with the rest
        degenerate = norm(g) <= jnp.finfo(g.dtype).tiny
        return unit(g, degenerate)

    return Curve(point=point, normal=normal)
