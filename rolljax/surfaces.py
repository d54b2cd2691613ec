r"""A catalogue of parametric surfaces, ``surface(uv) -> (3,)`` with ``uv`` of shape ``(2,)``.

Each factory returns a plain function of ``uv``; the shape parameters are
captured by closure, so ``jax.grad`` with respect to them works when the
surface is built inside the differentiated function.  Every surface here is
written with jet-safe primitives only (``sin``, ``cos``, ``sqrt``, products),
so Taylor-mode derivatives go through.

Each docstring gives the parameter domain and the direction of
:math:`S_u \times S_v`, which is the normal :func:`rolljax.curve_on_surface` uses
for ``orientation=+1``.  For a contact, the fixed body A needs its normal out of
A and the moving body B its normal into B: pick ``orientation`` accordingly
(for a solid ball B, ``orientation=-1`` on :func:`sphere`).

Radii and scale factors given as Python numbers are checked to be positive;
traced values are not checked.

The ``implicit_*`` factories give the same surfaces (sphere, ellipsoid, torus, plane,
cylinder) as level sets :math:`f(x) = 0`, :class:`rolljax.ImplicitSurface`, with no chart and
so no singular points: use them for a body whose contact may go anywhere on it (a ball).
"""

from __future__ import annotations

from typing import Callable, Sequence

import jax
import jax.numpy as jnp

from . import _checks
from ._geometry.bezier import bezier_point
from ._geometry.surface import ImplicitSurface
from ._geometry.vector import dot

Array = jax.Array
Surface = Callable[[Array], Array]


def _uv(uv: Array) -> tuple[Array, Array]:
    uv = _checks.check_array_shape(uv, "uv", (2,))
    return uv[0], uv[1]


def _vec3(value: Sequence[float] | Array, name: str) -> Array:
    return _checks.check_array_shape(value, name, (3,))


def plane(origin: Sequence[float] | Array = (0.0, 0.0, 0.0), u_axis: Sequence[float] | Array = (1.0, 0.0, 0.0),
          v_axis: Sequence[float] | Array = (0.0, 1.0, 0.0)) -> Surface:
    r"""The plane :math:`S(u, v) = o + u\,a + v\,b`.

    Domain: all of :math:`\mathbb{R}^2`.  Normal :math:`S_u \times S_v = a \times b`
    (``+z`` for the defaults).  ``a`` and ``b`` need not be orthogonal or unit.

    Args:
        origin: ``(3,)``, the point :math:`o` at ``uv = (0, 0)``.
        u_axis: ``(3,)``, the vector :math:`a = S_u`.
        v_axis: ``(3,)``, the vector :math:`b = S_v`.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s = rolljax.surfaces.plane(origin=(0.0, 0.0, 1.0), u_axis=(2.0, 0.0, 0.0))
        >>> [float(x) for x in s(jnp.array([1.0, 3.0]))]  # o + 1 a + 3 b
        [2.0, 3.0, 1.0]
        >>> [float(x) + 0.0 for x in rolljax.surface_normal(s, jnp.array([1.0, 3.0]))]  # along a x b
        [0.0, 0.0, 1.0]
    """
    o, a, b = _vec3(origin, "origin"), _vec3(u_axis, "u_axis"), _vec3(v_axis, "v_axis")

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        return o + u * a + v * b

    return surface


def sphere(radius: float | Array = 1.0, center: Sequence[float] | Array = (0.0, 0.0, 0.0)) -> Surface:
    r"""Sphere :math:`S(u, v) = c + r(\sin u\cos v, \sin u\sin v, \cos u)`.

    ``u`` is the colatitude in :math:`(0, \pi)`, ``v`` the longitude.  Normal
    :math:`S_u \times S_v = r^2 \sin u \cdot` outward radial: **outward** for
    ``0 < u < pi``.  The poles ``u = 0, pi`` are singular points of the chart.

    Args:
        radius: scalar, the radius :math:`r > 0`.
        center: ``(3,)``, the center :math:`c`.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s = rolljax.surfaces.sphere(2.0, center=(0.0, 0.0, 1.0))
        >>> [round(float(x), 4) + 0.0 for x in s(jnp.array([jnp.pi / 2, 0.0]))]  # c + r (1, 0, 0)
        [2.0, 0.0, 1.0]
        >>> round(float(rolljax.surface_curvatures(s, jnp.array([1.0, 0.5])).gaussian), 4)  # 1 / r^2
        0.25
    """
    _checks.check_positive(radius, "radius")
    c = _vec3(center, "center")

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        return c + radius * jnp.stack([jnp.sin(u) * jnp.cos(v), jnp.sin(u) * jnp.sin(v), jnp.cos(u)])

    return surface


def cylinder(radius: float | Array = 1.0) -> Surface:
    r"""Circular cylinder :math:`S(u, v) = (r\cos u, r\sin u, v)` about the z-axis.

    Domain: ``u`` the angle (any), ``v`` the height (any).  Normal
    :math:`S_u \times S_v = r(\cos u, \sin u, 0)`: **outward**.

    Args:
        radius: scalar, the radius :math:`r > 0`.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s, uv = rolljax.surfaces.cylinder(2.0), jnp.array([jnp.pi / 2, 3.0])
        >>> [round(float(x), 4) + 0.0 for x in s(uv)], [round(float(x), 4) + 0.0 for x in rolljax.surface_normal(s, uv)]
        ([0.0, 2.0, 3.0], [0.0, 1.0, 0.0])
        >>> round(float(rolljax.surface_curvatures(s, uv).gaussian), 4) + 0.0  # developable
        0.0
    """
    _checks.check_positive(radius, "radius")

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        return jnp.stack([radius * jnp.cos(u), radius * jnp.sin(u), v])

    return surface


def cone(half_angle: float | Array = 0.5) -> Surface:
    r"""Circular cone with apex at the origin, axis ``+z``:
    :math:`S(u, v) = v(\sin\alpha\cos u, \sin\alpha\sin u, \cos\alpha)`.

    Domain: ``u`` the angle, ``v > 0`` the distance from the apex (``v = 0`` is
    the singular apex), ``0 < alpha < pi/2`` the half-angle.  Normal
    :math:`S_u\times S_v = v\sin\alpha(\cos\alpha\cos u, \cos\alpha\sin u, -\sin\alpha)`:
    **outward** (away from the axis) for ``v > 0``.

    Args:
        half_angle: scalar, the half-angle :math:`\alpha` in radians, ``0 < alpha < pi/2``.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s, uv = rolljax.surfaces.cone(jnp.pi / 6), jnp.array([0.0, 2.0])
        >>> [round(float(x), 4) + 0.0 for x in rolljax.surface_normal(s, uv)]  # (cos a, 0, -sin a)
        [0.866, 0.0, -0.5]
        >>> round(float(rolljax.surface_curvatures(s, uv).gaussian), 4) + 0.0  # developable
        0.0
    """
    _checks.check_positive(half_angle, "half_angle")

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        s, c = jnp.sin(half_angle), jnp.cos(half_angle)
        return v * jnp.stack([s * jnp.cos(u), s * jnp.sin(u), c * jnp.ones_like(u)])

    return surface


def torus(major_radius: float | Array = 2.0, minor_radius: float | Array = 0.5) -> Surface:
    r"""Torus :math:`S(u, v) = ((R + r\cos v)\cos u, (R + r\cos v)\sin u, r\sin v)`.

    ``u`` goes around the z-axis, ``v`` around the tube (``v = 0`` on the outer
    equator); both angles, any value.  Normal
    :math:`S_u\times S_v = r(R + r\cos v)(\cos v\cos u, \cos v\sin u, \sin v)`:
    **outward** (away from the tube's core circle) when ``R > r``.

    Args:
        major_radius: scalar, :math:`R > 0`, the radius of the tube's core circle.
        minor_radius: scalar, :math:`r > 0`, the radius of the tube.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s = rolljax.surfaces.torus(2.0, 0.5)
        >>> [round(float(x), 4) + 0.0 for x in rolljax.surface_normal(s, jnp.array([0.0, 0.0]))]  # outward
        [1.0, 0.0, 0.0]
        >>> round(float(rolljax.surface_curvatures(s, jnp.array([0.7, 0.0])).gaussian), 4)  # 1 / (r (R + r))
        0.8
    """
    _checks.check_positive(major_radius, "major_radius")
    _checks.check_positive(minor_radius, "minor_radius")

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        rho = major_radius + minor_radius * jnp.cos(v)
        return jnp.stack([rho * jnp.cos(u), rho * jnp.sin(u), minor_radius * jnp.sin(v)])

    return surface


def ellipsoid(a: float | Array = 1.0, b: float | Array = 1.0, c: float | Array = 1.0) -> Surface:
    r"""Ellipsoid :math:`S(u, v) = (a\sin u\cos v, b\sin u\sin v, c\cos u)`, semi-axes ``a, b, c``.

    ``u`` in :math:`(0, \pi)`, ``v`` any; the poles ``u = 0, pi`` are singular.
    Normal :math:`S_u\times S_v`: **outward** for ``0 < u < pi``.

    Args:
        a, b, c: scalars, the semi-axes along ``x``, ``y``, ``z``, all positive.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> c = rolljax.surface_curvatures(rolljax.surfaces.ellipsoid(3.0, 2.0, 1.0), jnp.array([jnp.pi / 2, 0.0]))
        >>> [round(float(x), 4) + 0.0 for x in c.normal], round(float(c.gaussian), 4)  # at (a, 0, 0): a^2/(b c)^2
        ([1.0, 0.0, 0.0], 2.25)
    """
    for value, name in ((a, "a"), (b, "b"), (c, "c")):
        _checks.check_positive(value, name)

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        return jnp.stack([a * jnp.sin(u) * jnp.cos(v), b * jnp.sin(u) * jnp.sin(v), c * jnp.cos(u)])

    return surface


def paraboloid(a: float | Array = 1.0, b: float | Array = 1.0) -> Surface:
    r"""The graph :math:`z = (a u^2 + b v^2)/2`, :math:`S(u, v) = (u, v, (a u^2 + b v^2)/2)`.

    Domain: all of :math:`\mathbb{R}^2`.  ``a = b`` gives the paraboloid of
    revolution of the paper's Sec. V-B, ``a b < 0`` a saddle.  Normal
    :math:`S_u\times S_v = (-a u, -b v, 1)`: **upward** (``+z`` side; for
    ``a, b > 0`` that is towards the inside of the bowl).  The curvatures at the
    origin are ``a`` and ``b`` for this normal.

    Args:
        a, b: scalars, the curvatures at the vertex along ``u`` and ``v`` (any sign).

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> c = rolljax.surface_curvatures(rolljax.surfaces.paraboloid(1.0, 3.0), jnp.array([0.0, 0.0]))
        >>> [round(float(x), 4) + 0.0 for x in c.normal], round(float(c.k1), 4), round(float(c.k2), 4)  # k1 >= k2
        ([0.0, 0.0, 1.0], 3.0, 1.0)
    """

    for value, name in ((a, "a"), (b, "b")):
        _checks.check_real_scalar(value, name)

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        return jnp.stack([u, v, 0.5 * (a * u**2 + b * v**2)])

    return surface


def surface_of_revolution(profile: Callable[[Array], Array]) -> Surface:
    r"""Revolve a profile about the z-axis: :math:`S(u, v) = (r(v)\cos u, r(v)\sin u, z(v))`.

    ``u`` is the angle, ``v`` the profile parameter.  Normal
    :math:`S_u\times S_v = r(z'\cos u, z'\sin u, -r')`: **outward** (away from
    the axis) where ``z`` increases with ``v``.

    Args:
        profile: ``profile(v) -> (2,)``, the meridian ``(r(v), z(v))`` with
            ``r > 0``, for a scalar ``v``.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s = rolljax.surfaces.surface_of_revolution(lambda v: jnp.stack([jnp.sin(v), -jnp.cos(v)]))  # unit sphere
        >>> [round(float(x), 4) + 0.0 for x in rolljax.surface_normal(s, jnp.array([0.0, jnp.pi / 2]))]  # outward
        [1.0, 0.0, 0.0]
        >>> round(float(rolljax.surface_curvatures(s, jnp.array([0.3, 1.0])).gaussian), 4)
        1.0
    """
    _checks.check_callable(profile, "profile")

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        rz = _checks.check_output_shape(profile(v), (2,), "profile")
        return jnp.stack([rz[0] * jnp.cos(u), rz[0] * jnp.sin(u), rz[1]])

    return surface


def graph(f: Callable[[Array, Array], Array]) -> Surface:
    r"""The graph :math:`z = f(x, y)`: :math:`S(u, v) = (u, v, f(u, v))`.

    Domain: where ``f`` is defined.  Normal :math:`S_u\times S_v = (-f_x, -f_y, 1)`:
    **upward**.

    Args:
        f: ``f(x, y) -> ()``, for scalar ``x, y``.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s = rolljax.surfaces.graph(lambda x, y: x * y)
        >>> [round(float(x), 4) + 0.0 for x in rolljax.surface_normal(s, jnp.array([1.0, 0.0]))]  # (-y, -x, 1) / |.|
        [0.0, -0.7071, 0.7071]
        >>> round(float(rolljax.surface_curvatures(s, jnp.array([0.0, 0.0])).gaussian), 4)  # f_xx f_yy - f_xy^2
        -1.0
    """
    _checks.check_callable(f, "f")

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        z = jnp.asarray(f(u, v))
        if z.shape != ():
            raise ValueError(f"`f` must return a scalar, got shape {z.shape}.")
        return jnp.stack([u, v, z])

    return surface


def bezier_patch(control_points: Array) -> Surface:
    r"""Tensor-product Bezier patch :math:`S(u, v) = \sum_{ij} B_i^n(u) B_j^m(v) P_{ij}`.

    Domain: :math:`[0, 1]^2` (the polynomial extends beyond it).  Normal
    :math:`S_u\times S_v`: for a patch whose control net runs ``+x`` along ``i``
    and ``+y`` along ``j``, that is ``+z``.  Differentiable in the control points.

    Args:
        control_points: shape ``(n + 1, m + 1, 3)``, degrees ``n, m >= 1``.

    Returns:
        ``surface(uv) -> (3,)``, for ``uv`` of shape ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> s = rolljax.surfaces.bezier_patch(jnp.array([[[0.0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]]))  # z = x y
        >>> [float(x) for x in s(jnp.array([1.0, 1.0]))]  # the corner (1, 1) is the last control point
        [1.0, 1.0, 1.0]
        >>> [round(float(x), 4) + 0.0 for x in rolljax.surface_normal(s, jnp.array([0.0, 0.0]))]  # +x, +y net: +z
        [0.0, 0.0, 1.0]
    """
    cp = _checks.as_real_array(control_points, "control_points", "a real array of shape (n + 1, m + 1, 3)")
    if cp.ndim != 3 or cp.shape[-1] != 3 or cp.shape[0] < 2 or cp.shape[1] < 2:
        raise ValueError(
            "`control_points` must have shape (n + 1, m + 1, 3) with n, m >= 1, " f"got shape {cp.shape}."
        )

    def surface(uv: Array) -> Array:
        u, v = _uv(uv)
        return bezier_point(bezier_point(cp, u), v)

    return surface


# ----------------------------------------------------------------------------- level sets


def implicit_plane(origin: Sequence[float] | Array = (0.0, 0.0, 0.0),
                   normal: Sequence[float] | Array = (0.0, 0.0, 1.0)) -> ImplicitSurface:
    r"""The plane through ``origin`` with normal ``normal``, as the level set :math:`\hat n\cdot(x - o) = 0`.

    The gradient is :math:`\hat n = n/|n|`: the normal points along ``normal`` for
    ``orientation=+1`` (``+z`` by default, as :func:`plane`'s ``S_u x S_v``).

    Args:
        origin: ``(3,)``, a point of the plane.
        normal: ``(3,)``, a normal vector (any length > 0).

    Returns:
        A :class:`rolljax.ImplicitSurface`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> ground = rolljax.surfaces.implicit_plane(origin=(0.0, 0.0, 1.0))
        >>> float(ground.f(jnp.array([3.0, -2.0, 1.5])))  # the signed height above the plane
        0.5
    """
    o, n = _vec3(origin, "origin"), _vec3(normal, "normal")
    if _checks.is_concrete(n) and not float(jnp.linalg.norm(n)) > 0:
        raise ValueError(f"`normal` must be a nonzero vector, got {n}.")
    unit_n = n / jnp.linalg.norm(n)

    def f(x: Array) -> Array:
        return dot(unit_n, x - o)

    return ImplicitSurface(f)


def implicit_sphere(radius: float | Array = 1.0, center: Sequence[float] | Array = (0.0, 0.0, 0.0)
                    ) -> ImplicitSurface:
    r"""The sphere :math:`(|x - c|^2 - r^2)/(2r) = 0`: no poles, unlike the chart :func:`sphere`.

    The function is the signed distance to first order (negative inside) and its gradient is
    :math:`(x - c)/r`: the normal is **outward** for ``orientation=+1`` (use ``-1`` for a ball B).

    Args:
        radius: scalar, :math:`r > 0`.
        center: ``(3,)``, the centre :math:`c`.

    Returns:
        A :class:`rolljax.ImplicitSurface`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> c = rolljax.surface_curvatures(rolljax.surfaces.implicit_sphere(2.0), jnp.array([0.0, 0.0, 2.0]))
        >>> round(float(c.k1), 6), round(float(c.k2), 6)  # outward normal, also at the chart's pole
        (-0.5, -0.5)
    """
    _checks.check_positive(radius, "radius")
    c = _vec3(center, "center")

    def f(x: Array) -> Array:
        d = x - c
        return (dot(d, d) - radius * radius) / (2.0 * radius)

    return ImplicitSurface(f)


def implicit_ellipsoid(a: float | Array = 1.0, b: float | Array = 1.0, c: float | Array = 1.0) -> ImplicitSurface:
    r"""The ellipsoid :math:`((x/a)^2 + (y/b)^2 + (z/c)^2 - 1)/2 = 0`, semi-axes ``a, b, c``; no poles.

    Gradient :math:`(x/a^2, y/b^2, z/c^2)`: **outward** for ``orientation=+1``, as :func:`ellipsoid`.

    Args:
        a, b, c: scalars, the semi-axes along ``x``, ``y``, ``z``, all positive.

    Returns:
        A :class:`rolljax.ImplicitSurface`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> c = rolljax.surface_curvatures(rolljax.surfaces.implicit_ellipsoid(2.0, 1.0, 1.0), jnp.array([2.0, 0, 0]))
        >>> round(float(c.k1), 6)  # at the tip of the long axis: -a / b^2 (outward normal)
        -2.0
    """
    for value, name in ((a, "a"), (b, "b"), (c, "c")):
        _checks.check_positive(value, name)

    def f(x: Array) -> Array:
        return 0.5 * ((x[0] / a) ** 2 + (x[1] / b) ** 2 + (x[2] / c) ** 2 - 1.0)

    return ImplicitSurface(f)


def implicit_torus(major_radius: float | Array = 2.0, minor_radius: float | Array = 0.5) -> ImplicitSurface:
    r"""The torus about the z-axis as the quartic :math:`(|x|^2 + R^2 - r^2)^2 - 4R^2(x^2 + y^2) = 0`.

    The same surface as :func:`torus` (for ``R > r``), as a polynomial with no square root, so
    smooth everywhere.  It is negative inside the tube: the normal is **outward** (away from the
    tube's core circle) for ``orientation=+1``, as :func:`torus`'s ``S_u x S_v``.  The function is
    scaled by :math:`1/(8R^2r)`, so that its gradient on the surface has length :math:`\rho/R` (with
    :math:`\rho` the distance from the axis), between :math:`1 - r/R` and :math:`1 + r/R`.

    Args:
        major_radius: scalar, :math:`R > 0`, the radius of the tube's core circle.
        minor_radius: scalar, :math:`r > 0`, the radius of the tube.

    Returns:
        A :class:`rolljax.ImplicitSurface`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> c = rolljax.surface_curvatures(rolljax.surfaces.implicit_torus(2.0, 0.5), jnp.array([2.5, 0.0, 0.0]))
        >>> round(float(c.k1), 6), round(float(c.k2), 6)  # outer equator: -1/(R + r) and -1/r
        (-0.4, -2.0)
    """
    _checks.check_positive(major_radius, "major_radius")
    _checks.check_positive(minor_radius, "minor_radius")
    big, small = major_radius, minor_radius

    def f(x: Array) -> Array:
        q = dot(x, x) + big * big - small * small
        return (q * q - 4.0 * big * big * (x[0] * x[0] + x[1] * x[1])) / (8.0 * big * big * small)

    return ImplicitSurface(f)


def implicit_cylinder(radius: float | Array = 1.0) -> ImplicitSurface:
    r"""The circular cylinder about the z-axis, :math:`(x^2 + y^2 - r^2)/(2r) = 0`.

    Gradient :math:`(x, y, 0)/r`: **outward** for ``orientation=+1``, as :func:`cylinder`.

    Args:
        radius: scalar, :math:`r > 0`.

    Returns:
        A :class:`rolljax.ImplicitSurface`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> c = rolljax.surface_curvatures(rolljax.surfaces.implicit_cylinder(2.0), jnp.array([0.0, 2.0, 5.0]))
        >>> round(float(c.k1), 6) + 0.0, round(float(c.k2), 6)
        (0.0, -0.5)
    """
    _checks.check_positive(radius, "radius")

    def f(x: Array) -> Array:
        return (x[0] * x[0] + x[1] * x[1] - radius * radius) / (2.0 * radius)

    return ImplicitSurface(f)
