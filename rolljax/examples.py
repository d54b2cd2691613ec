r"""The paper's two contacts (Sec. V), a generic spin-rolling contact, and their closed forms.

* :func:`disk_on_plane`: Sec. V-A, an upright disk rolling on a plane curve of
  constant curvature.
* :func:`viviani_paraboloid`: Sec. V-B, the paraboloid of revolution
  :math:`z = (x^2 + y^2)/2` rolling on a cylinder of radius ``R`` along Viviani's
  curve (the cylinder cut by a sphere of radius ``2R``).
* :func:`sphere_on_torus`: a ball rolling with spin on a torus.

The ``*_closed_form`` functions give the paper's hand-derived formulas, both as
corrected here and as printed where the paper is wrong (the errata).  They are
for display and comparison; the library itself never uses them.

Errata (each checked by the test suite against an independent sympy derivation
and against the no-slip motion):

* (20) and (24): the spin term is :math:`+\sigma k e_3`, not :math:`-\sigma k e_3`,
  so :math:`\omega = \sigma(e_2/R + k e_3)`.
* (22): the disk rolls about :math:`e_2` (the disk's axle, :math:`-\sin\theta\,i + \cos\theta\,j`),
  not about :math:`e_1`, and the spin is :math:`+\dot\theta k`.
* (26): :math:`ds/d\theta = R\sqrt{1 + \cos^2(\theta/2)}`, not :math:`R\sqrt{1+\cos^2\theta}`.
* Sec. V-B: the curve (30) is a meridian of the paraboloid only for ``v0 = 0``;
  for ``v0 != 0`` it is a parabola in the plane ``y = v0`` (hence its nonzero
  geodesic curvature and torsion in (34)).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from . import _checks, paths, surfaces
from ._contact import Contact
from ._curve import Curve, curve_on_surface

Array = jax.Array


def disk_on_plane(radius: float | Array = 1.0, curvature: float | Array = 0.0) -> Contact:
    r"""Sec. V-A: an upright disk of radius ``R`` rolling on a plane curve of curvature ``k``.

    * A, the plane ``z = 0`` (body below it), normal ``+z`` (out of A).  L is the
      circle of curvature ``k`` through the origin, heading ``+x`` and turning
      left for ``k > 0`` (a straight line for ``k = 0``), by arc length:
      :math:`L(s) = (\sin ks / k, (1 - \cos ks)/k, 0)`.
    * B, the disk, centre at B's origin, in B's ``xz``-plane.  L' is its rim by
      arc length, :math:`L'(s) = R(\sin(s/R), 0, -\cos(s/R))`, normal towards the
      centre (into B).  At ``state = 0`` the pose is the identity plus ``R`` up.

    Invariants: L has ``kg = k``, ``kn = tau_g = 0``; L' has ``kn' = 1/R``,
    ``kg' = tau_g' = 0`` (eqs. 18-19).  So :math:`\omega = \sigma(e_2/R + k e_3)`.

    Args:
        radius: scalar, the disk's radius ``R > 0``.
        curvature: scalar, the curvature ``k`` of L (``0``: a straight line).

    Returns:
        A :class:`~rolljax.Contact`.  Both curves are by arc length, so the states
        ``[s, s]`` are the no-slip pairing from ``[0, 0]``.

    Example:
        >>> import rolljax
        >>> kin = rolljax.kinematics(rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5), [1.0, 1.0], 2.0)
        >>> [round(float(x), 4) + 0.0 for x in kin.invariants_moving]  # speed, kg', kn' = 1/R, tau_g'
        [1.0, 0.0, 0.5, 0.0]
        >>> [round(float(x), 4) + 0.0 for x in kin.omega_frame]  # sigma (0, 1/R, k) along (e1, e2, e3)
        [0.0, 1.0, 1.0]
    """
    _checks.check_positive(radius, "radius")

    def plane_point(s: Array) -> Array:
        small = jnp.abs(curvature) < 1e-8
        k = jnp.where(small, 1.0, curvature)
        x = jnp.where(small, s, jnp.sin(k * s) / k)
        y = jnp.where(small, 0.5 * curvature * s**2, (1.0 - jnp.cos(k * s)) / k)
        return jnp.stack([x, y, jnp.zeros_like(s)])

    def up(s: Array) -> Array:
        return jnp.stack([jnp.zeros_like(s), jnp.zeros_like(s), jnp.ones_like(s)])

    def rim(s: Array) -> Array:
        a = s / radius
        return radius * jnp.stack([jnp.sin(a), jnp.zeros_like(a), -jnp.cos(a)])

    def rim_normal(s: Array) -> Array:
        a = s / radius
        return jnp.stack([-jnp.sin(a), jnp.zeros_like(a), jnp.cos(a)])

    return Contact(fixed=Curve(plane_point, up), moving=Curve(rim, rim_normal))


class DiskClosedForm(NamedTuple):
    """Sec. V-A closed forms at arc length ``s`` (A's coordinates)."""

    e1: Array
    e2: Array
    e3: Array
    omega: Array  # corrected: sigma (e2 / R + k e3)
    omega_printed: Array  # (20) as printed: sigma (e2 / R - k e3)
    center_velocity: Array  # (21): sigma e1


def disk_on_plane_closed_form(radius: float, curvature: float, s: Array, sigma: Array = 1.0) -> DiskClosedForm:
    """Closed forms of Sec. V-A at arc length ``s``: the frame, omega (corrected and as printed in (20)).

    Args:
        radius: scalar, the disk's radius ``R``.
        curvature: scalar, the curvature ``k`` of L.
        s: scalar arc length (or an array, see Returns).
        sigma: scalar rolling speed ``ds/dt``.

    Returns:
        A :class:`DiskClosedForm`; each field is a vector of shape ``(3,)`` in A's
        coordinates (``(3,) + s.shape``, components first, for an array ``s``).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> cf = rolljax.examples.disk_on_plane_closed_form(2.0, 0.5, 1.0, sigma=1.5)
        >>> disk = rolljax.examples.disk_on_plane(2.0, 0.5)
        >>> bool(jnp.allclose(cf.omega, rolljax.angular_velocity(disk, [1.0, 1.0], 1.5), atol=1e-5))
        True
        >>> [round(float(x), 4) + 0.0 for x in cf.omega - cf.omega_printed]  # the erratum in (20): 2 sigma k e3
        [0.0, 0.0, 1.5]
    """
    th = curvature * s
    e1 = jnp.stack([jnp.cos(th), jnp.sin(th), 0.0 * th])
    e2 = jnp.stack([-jnp.sin(th), jnp.cos(th), 0.0 * th])
    e3 = jnp.stack([0.0 * th, 0.0 * th, 1.0 + 0.0 * th])
    omega = sigma * (e2 / radius + curvature * e3)
    printed = sigma * (e2 / radius - curvature * e3)
    return DiskClosedForm(e1, e2, e3, omega, printed, sigma * e1)


def viviani_paraboloid(radius: float | Array = 1.0, v0: float | Array = 0.0) -> Contact:
    r"""Sec. V-B: the paraboloid :math:`z = (x^2+y^2)/2` (B) rolling on a cylinder of radius ``R`` (A).

    * A: L is Viviani's curve (25), :math:`L(\theta) = R(\cos\theta, \sin\theta, 2\sin(\theta/2))`,
      with the outward cylinder normal (28), :math:`(\cos\theta, \sin\theta, 0)`.
    * B: L' is the parabola (30), :math:`L'(u) = (u, v_0, (u^2 + v_0^2)/2)`, with the
      paper's normal (33), :math:`(u, v_0, -1)/\sqrt{u^2 + v_0^2 + 1}`.  (For
      ``v0 != 0`` this is not a meridian; the paper calls it one.)

    The state is ``(theta, u)``; neither parameter is arc length.  Note that with
    the paper's normal (33), B is the region *below* the paraboloid, and in the
    pose where the frames coincide the two bodies may overlap away from the
    contact point: the example is a kinematic one.

    Args:
        radius: scalar, the cylinder's radius ``R > 0``.
        v0: scalar, the offset :math:`v_0` of the parabola L' (``0``: a meridian).

    Returns:
        A :class:`~rolljax.Contact`, with state ``(theta, u)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> kin = rolljax.kinematics(rolljax.examples.viviani_paraboloid(radius=1.5, v0=0.0), [jnp.pi, 0.0])
        >>> round(float(kin.invariants_fixed.speed), 4)  # ds/dtheta = R sqrt(1 + cos^2(theta/2)) = R at theta = pi
        1.5
        >>> [round(float(x), 4) + 0.0 for x in kin.invariants_moving]  # the vertex, normal -z: kn' = -1
        [1.0, 0.0, -1.0, 0.0]
    """
    _checks.check_positive(radius, "radius")

    def viviani(theta: Array) -> Array:
        return radius * jnp.stack([jnp.cos(theta), jnp.sin(theta), 2.0 * jnp.sin(0.5 * theta)])

    def cylinder_normal(theta: Array) -> Array:
        return jnp.stack([jnp.cos(theta), jnp.sin(theta), jnp.zeros_like(theta)])

    def parabola(u: Array) -> Array:
        return jnp.stack([u, v0 + jnp.zeros_like(u), 0.5 * (u**2 + v0**2)])

    def paraboloid_normal(u: Array) -> Array:
        return jnp.stack([u, v0 + jnp.zeros_like(u), -jnp.ones_like(u)]) / jnp.sqrt(u**2 + v0**2 + 1.0)

    return Contact(fixed=Curve(viviani, cylinder_normal), moving=Curve(parabola, paraboloid_normal))


class VivianiClosedForm(NamedTuple):
    """Sec. V-B closed forms at ``(theta, u)``; ``*_printed`` are the paper's misprints."""

    speed_fixed: Array  # ds/dtheta = R sqrt(1 + cos^2(theta/2))
    speed_fixed_printed: Array  # (26) as printed: R sqrt(1 + cos^2 theta)
    speed_moving: Array  # (31): sqrt(u^2 + 1)
    kg: Array  # (29)
    kn: Array
    tau_g: Array
    kg_moving: Array  # (34)
    kn_moving: Array
    tau_g_moving: Array
    omega_frame: Array  # (35): components along (e1, e2, e3), per unit sigma


def viviani_paraboloid_closed_form(radius: float, v0: float, theta: Array, u: Array) -> VivianiClosedForm:
    """The paper's closed forms (26), (29), (31), (34), (35) for :func:`viviani_paraboloid`.

    Args:
        radius: scalar, the cylinder's radius ``R``.
        v0: scalar, the parabola's offset :math:`v_0`.
        theta: the parameter of L (scalar or array).
        u: the parameter of L' (scalar or array, broadcast with ``theta``).

    Returns:
        A :class:`VivianiClosedForm`.  The fields of L have the shape of ``theta``, those
        of L' the shape of ``u``; ``omega_frame`` is ``(3,)`` plus their broadcast shape
        (components first).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import examples
        >>> kin = rolljax.kinematics(examples.viviani_paraboloid(1.5, 0.3), [1.0, 0.5])  # at (theta, u) = (1, 0.5)
        >>> cf = examples.viviani_paraboloid_closed_form(1.5, 0.3, 1.0, 0.5)
        >>> bool(jnp.allclose(kin.omega_frame, cf.omega_frame, atol=1e-5))  # (35)
        True
        >>> round(float(kin.invariants_fixed.speed), 4), round(float(cf.speed_fixed), 4)  # (26), corrected
        (1.9957, 1.9957)
    """
    R = radius
    c = jnp.cos(0.5 * theta)
    q = 1.0 + c**2
    w = u**2 + v0**2 + 1.0
    kg = -jnp.sin(0.5 * theta) / (2 * R * q**1.5)
    kn = -1.0 / (R * q)
    tg = c / (R * q)
    kgb = -v0 / ((u**2 + 1) ** 1.5 * jnp.sqrt(w))
    knb = -1.0 / ((u**2 + 1) * jnp.sqrt(w))
    tgb = -u * v0 / ((u**2 + 1) * w)
    omega = jnp.stack([-(tgb - tg), knb - kn, -(kgb - kg)])
    return VivianiClosedForm(
        R * jnp.sqrt(q), R * jnp.sqrt(1 + jnp.cos(theta) ** 2), jnp.sqrt(u**2 + 1), kg, kn, tg, kgb, knb, tgb, omega
    )


def sphere_on_torus(major_radius: float = 2.0, minor_radius: float = 0.7, radius: float = 0.4) -> Contact:
    r"""A ball of radius ``radius`` rolling, with spin, on the outside of a torus.

    * A: the torus :func:`rolljax.surfaces.torus` (normal outward, out of A),
      along the path :math:`(u, v) = (0.2 + 0.35 t, 0.3 + 0.6 t)` (a toroidal
      spiral, neither geodesic nor a line of curvature).
    * B: the ball :func:`rolljax.surfaces.sphere` with the inward normal (into B),
      along the path :math:`(u, v) = (\pi/2 + 0.3\sin t, 0.8 t)` in colatitude and
      longitude (a wavy curve; its geodesic curvature differs from L's, so B spins).

    Both curves are parameterized by ``t`` (not arc length); the state is
    ``(t_fixed, t_moving)``.

    Args:
        major_radius: scalar, the torus's major radius (centre to tube axis).
        minor_radius: scalar, the torus's tube radius.
        radius: scalar, the ball's radius.

    Returns:
        A :class:`~rolljax.Contact`.

    Example:
        >>> import rolljax
        >>> c = rolljax.examples.sphere_on_torus(radius=0.4)
        >>> inv = rolljax.invariants(c.moving, 0.7)  # on a ball with the inward normal: kn' = 1/radius, tau_g' = 0
        >>> round(float(inv.kn), 4), round(float(inv.tau_g), 4) + 0.0
        (2.5, 0.0)
    """
    torus = surfaces.torus(major_radius, minor_radius)
    ball = surfaces.sphere(radius)
    on_torus = curve_on_surface(torus, paths.line([0.2, 0.3], [0.35, 0.6]), orientation=1)

    def wavy(t: Array) -> Array:
        return jnp.stack([0.5 * jnp.pi + 0.3 * jnp.sin(t), 0.8 * t])

    on_ball = curve_on_surface(ball, wavy, orientation=-1)
    return Contact(fixed=on_torus, moving=on_ball)
