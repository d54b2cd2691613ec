r"""The Darboux frame of a curve on a surface and its invariants (Cui and Dai, eq. 1).

For a curve :math:`M(t)` on a surface with unit normal :math:`n(t)`:

* :math:`e_1 = M' / |M'|`, the unit tangent, and :math:`\sigma_t = |M'| = ds/dt`;
* :math:`e_3 = n / |n|`, the unit surface normal (its sign is the curve's choice);
* :math:`e_2 = e_3 \times e_1`, so that :math:`(e_1, e_2, e_3)` is right-handed.

The frame moves by the Darboux equations (1):

.. math::
    \frac{d}{ds}\begin{bmatrix}e_1\\e_2\\e_3\end{bmatrix} =
    \begin{bmatrix}0&k_g&k_n\\-k_g&0&\tau_g\\-k_n&-\tau_g&0\end{bmatrix}
    \begin{bmatrix}e_1\\e_2\\e_3\end{bmatrix},

so :math:`k_g = e_1'\cdot e_2 / |M'|`, :math:`k_n = e_1'\cdot e_3/|M'|` and
:math:`\tau_g = e_2'\cdot e_3/|M'|`, with primes :math:`d/dt`.  All derivatives
are taken by forward-mode autodiff (nested ``jax.jvp``); nothing is hand-coded.
Flipping the normal flips :math:`e_2, e_3`, hence the signs of :math:`k_g` and
:math:`k_n`; :math:`\tau_g` is unchanged.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .curve import Curve, as_curve
from .surface import ImplicitSurface, check_surface, coordinate_size, local_geometry, sym_eig2
from .vector import Vec, ccross, cdot, components, cross, cunit, stack

Array = jax.Array


class Frame(NamedTuple):
    """A Darboux frame: the point and the three unit vectors, each of shape ``(3,)``.

    ``e1`` is the unit tangent, ``e3`` the unit surface normal, ``e2 = e3 x e1``.
    All in the coordinates the curve is written in.  Batched frames (from
    ``jax.vmap``) carry leading batch axes.
    """

    point: Array
    e1: Array
    e2: Array
    e3: Array

    def matrix(self) -> Array:
        """The rotation matrix with columns ``e1, e2, e3``, shape ``(..., 3, 3)``."""
        return jnp.stack([self.e1, self.e2, self.e3], axis=-1)


class Invariants(NamedTuple):
    """The invariants of a framed curve at one parameter value (all scalars).

    Attributes:
        speed: ``ds/dt``, the rate of arc length per unit parameter.
        kg: geodesic curvature, ``(de1/ds) . e2``.
        kn: normal curvature, ``(de1/ds) . e3``.
        tau_g: geodesic torsion, ``(de2/ds) . e3``.
    """

    speed: Array
    kg: Array
    kn: Array
    tau_g: Array


def _unit_normal(curve: Curve, t: Array) -> Vec:
    n = _checks.check_output_shape(curve.normal(t), (3,), "normal")
    eps = _checks.machine_eps(n.dtype)
    e3, _ = cunit(components(n), eps * eps)
    return e3


def frame_components(curve: Curve, t: Array) -> tuple[Vec, Vec, Vec, Vec, tuple[Array, Array, Array, Array]]:
    """The kernel: ``(point, e1, e2, e3, (speed, kg, kn, tau_g))`` with vectors as component tuples.

    Derivatives by forward mode only: ``p'`` and ``p''`` from a nested ``jax.jvp`` of
    ``point``, ``e3'`` from a ``jax.jvp`` of the normalized normal.  Then, since
    ``e1 = p'/|p'|`` is orthogonal to ``e2`` and ``e3``, ``de1/dt . e_i = p'' . e_i / |p'|``
    for ``i = 2, 3``, and ``tau_g = (de2/ds) . e3 = -e2 . de3/ds`` (as ``e2 . e3 = 0``):

        kg = p'' . e2 / |p'|^2,   kn = p'' . e3 / |p'|^2,   tau_g = -e2 . e3' / |p'|.
    """
    one = jnp.ones_like(t)

    def point(s: Array) -> Array:
        return _checks.check_output_shape(curve.point(s), (3,), "point")

    def point_and_velocity(s: Array) -> tuple[Vec, Vec]:
        p, dp = jax.jvp(point, (s,), (one,))
        return components(p), components(dp)

    (p, dp), (_, ddp) = jax.jvp(point_and_velocity, (t,), (one,))
    e3, de3 = jax.jvp(lambda s: _unit_normal(curve, s), (t,), (one,))
    eps = _checks.machine_eps(t.dtype)
    e1, speed_sq = cunit(dp, eps * eps * (1.0 + cdot(p, p)))
    speed = jnp.sqrt(speed_sq)
    e2 = ccross(e3, e1)
    kg = cdot(ddp, e2) / speed_sq
    kn = cdot(ddp, e3) / speed_sq
    tau_g = -cdot(e2, de3) / speed
    return p, e1, e2, e3, (speed, kg, kn, tau_g)


def frame_and_invariants(curve: Curve, t: Array) -> tuple[Frame, Invariants]:
    """Frame and invariants together, sharing the derivative work (no checks).

    This is the kernel behind :func:`darboux_frame` and :func:`invariants`; it
    does not validate values, so it is what batched code should call.
    """
    p, e1, e2, e3, inv = frame_components(curve, t)
    return Frame(stack(p), stack(e1), stack(e2), stack(e3)), Invariants(*inv)


# Public entry points call the kernel through jit (the curve is static, hashed by the
# identity of its callables): an eager call then costs one dispatch instead of ~100
# op-by-op dispatches.  Under
# an outer transformation the inner jit is simply inlined.
_frame_and_invariants_jit = jax.jit(frame_and_invariants, static_argnums=0)


def check_frame_values(curve: Curve, t: Array, frame: Frame, inv: Invariants, name: str = "curve") -> None:
    """Eager value checks (tier 2 of :mod:`rolljax._checks`); no-op under tracing."""
    if not _checks.is_concrete(frame, inv):
        return
    tv = float(np.asarray(t))
    p = np.asarray(frame.point)
    if not np.all(np.isfinite(p)):
        raise ValueError(f"`{name}.point` is not finite at t={tv!r}: {p}.")
    if not np.all(np.isfinite(np.asarray(frame.e3))):
        raise ValueError(
            f"`{name}.normal` is degenerate at t={tv!r}: the surface normal vanishes or is not finite "
            "(a singular point of the surface parameterization, such as the pole of a sphere's "
            "latitude-longitude chart). Reparameterize the surface or avoid the point."
        )
    if not np.all(np.isfinite(np.asarray(frame.e1))):
        raise ValueError(
            f"`{name}` has zero speed at t={tv!r} (|d point/dt| = {float(np.asarray(inv.speed))!r}): "
            "the tangent, and with it the Darboux frame, is undefined there."
        )
    cosine = float(np.abs(np.dot(np.asarray(frame.e1), np.asarray(frame.e3))))
    if cosine > np.sqrt(_checks.machine_eps(p.dtype)) * 100:
        raise ValueError(
            f"`{name}.normal` is not perpendicular to the tangent at t={tv!r} (|e1 . n| = {cosine:.3g}); "
            "it must be the normal of a surface that contains the curve."
        )
    values = np.asarray(jnp.stack([inv.speed, inv.kg, inv.kn, inv.tau_g]))
    if not np.all(np.isfinite(values)):
        raise ValueError(f"the invariants of `{name}` are not finite at t={tv!r}: {values}.")


def darboux_frame(curve: Curve, t: float | Array) -> Frame:
    """The Darboux frame of ``curve`` at parameter ``t`` (Sec. II).

    Args:
        curve: a :class:`~rolljax.Curve`.
        t: scalar parameter (any parameterization).

    Returns:
        :class:`Frame` ``(point, e1, e2, e3)``, each of shape ``(3,)``, in the
        curve's coordinates.  Use ``jax.vmap`` over ``t`` for many points.

    Raises:
        ValueError: on wrong shapes; when called eagerly, also where the speed is
        zero or the normal degenerates (under ``jit``/``vmap`` those points give NaN).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> circle = rolljax.Curve(lambda t: jnp.stack([jnp.cos(t), jnp.sin(t), 0.0 * t]),
        ...                        lambda t: jnp.array([0.0, 0.0, 1.0]))  # unit circle in the plane, normal +z
        >>> f = rolljax.darboux_frame(circle, 0.0)  # at (1, 0, 0): e1 = +y, e2 = e3 x e1 = -x, towards the centre
        >>> [[round(float(x), 4) + 0.0 for x in v] for v in f]
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    t = _checks.as_float_scalar(t, "t")
    frame, inv = _frame_and_invariants_jit(as_curve(curve), t)
    check_frame_values(curve, t, frame, inv)
    return frame


def invariants(curve: Curve, t: float | Array) -> Invariants:
    """The speed ``ds/dt`` and the invariants ``kg, kn, tau_g`` at ``t`` (eq. 1).

    Args:
        curve: a :class:`~rolljax.Curve`.
        t: scalar parameter (any parameterization).

    Returns:
        :class:`Invariants` ``(speed, kg, kn, tau_g)``, scalars.  ``kg``, ``kn``
        and ``tau_g`` are per unit arc length and do not depend on the
        parameterization, the coordinates, or (for ``tau_g``) the normal's sign.

    Example:
        >>> import rolljax
        >>> from rolljax import surfaces, paths
        >>> helix = rolljax.curve_on_surface(surfaces.cylinder(1.0), paths.line([0.0, 0.0], [1.0, 1.0]))
        >>> inv = rolljax.invariants(helix, 0.0)   # 45-degree helix on the unit cylinder
        >>> [round(float(x), 5) for x in inv]      # kn = -cos^2(45deg) = -1/2, tau_g = +1/2
        [1.41421, 0.0, -0.5, 0.5]
    """
    t = _checks.as_float_scalar(t, "t")
    frame, inv = _frame_and_invariants_jit(as_curve(curve), t)
    check_frame_values(curve, t, frame, inv)
    return inv


class SurfaceCurvatures(NamedTuple):
    """Principal curvatures and directions of a surface at a point.

    Attributes:
        k1, k2: principal curvatures, ``k1 >= k2``, for the normal ``normal``;
            the normal curvature in direction ``w`` is ``II(w, w) / I(w, w)``.
        d1, d2: unit principal directions in 3-D, ``(3,)`` each, with
            ``(d1, d2, normal)`` right-handed.  At an umbilic point (sphere, plane)
            every direction is principal; then ``d1`` is along ``S_u``.
        gaussian: ``K = k1 k2 = det(II) / det(I)``.
        mean: ``H = (k1 + k2) / 2``.
        normal: the unit normal ``orientation * normalize(S_u x S_v)``.
    """

    k1: Array
    k2: Array
    d1: Array
    d2: Array
    gaussian: Array
    mean: Array
    normal: Array


def surface_curvatures(surface: Callable[[Array], Array] | ImplicitSurface, uv: Array,
                       orientation: int = 1) -> SurfaceCurvatures:
    r"""Principal, Gaussian and mean curvature, from the shape operator of :mod:`rolljax._geometry.surface`.

    The shape operator :math:`S = -dn` is written in an orthonormal tangent frame
    :math:`(t_1, t_2)`: on a chart :math:`t_1 = S_u/|S_u|`, :math:`t_2 = n \times t_1`, where it is
    :math:`I^{-1} II` with :math:`I = \begin{bmatrix}E&F\\F&G\end{bmatrix}`,
    :math:`II = \begin{bmatrix}L&M\\M&N\end{bmatrix}` (:math:`L = S_{uu}\cdot n`, etc.); on a
    level set :math:`f = 0` it is the projected Hessian :math:`-t_i^\top \nabla^2 f\, t_j / |\nabla f|`
    (times the orientation).  The symmetric 2x2 matrix is diagonalized in closed form (no
    ``eigh``, so this is jet-safe).  Euler's formula then reads
    :math:`k_n = k_1\cos^2\varphi + k_2\sin^2\varphi` and
    :math:`\tau_g = (k_2 - k_1)\sin\varphi\cos\varphi`, with :math:`\varphi` the
    angle from ``d1`` to the curve's tangent.

    Args:
        surface: a chart ``surface(uv) -> (3,)`` or a :class:`~rolljax.ImplicitSurface`.
        uv: parameter point, shape ``(2,)``; for an implicit surface the point ``(3,)`` (on it).
        orientation: ``+1`` or ``-1``, the sign of the normal.

    Returns:
        :class:`SurfaceCurvatures`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> c = rolljax.surface_curvatures(rolljax.surfaces.cylinder(2.0), jnp.array([0.3, 1.0]))
        >>> round(float(c.k1), 5), round(float(c.k2), 5)  # outward normal: the circle bends away from it
        (0.0, -0.5)
    """
    check_surface(surface, "surface")
    orientation = _checks.check_orientation(orientation)
    x = _checks.check_array_shape(uv, "uv", (coordinate_size(surface),))
    g = local_geometry(surface, x, orientation, "surface")
    k2, k1, phi = sym_eig2(g.shape)
    t1, t2, n = g.frame[:, 0], g.frame[:, 1], g.frame[:, 2]
    d1 = jnp.cos(phi) * t1 + jnp.sin(phi) * t2
    d2 = cross(n, d1)
    (a, b), (_, c) = g.shape
    return SurfaceCurvatures(k1, k2, d1, d2, a * c - b * b, 0.5 * (a + c), n)
