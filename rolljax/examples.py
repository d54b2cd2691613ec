r"""The paper's two contacts (Sec. V), a generic spin-rolling contact, and their closed forms.

* :func:`disk_on_plane`: Sec. V-A, an upright disk rolling on a plane curve of
  constant curvature.
* :func:`viviani_paraboloid`: Sec. V-B, the paraboloid of revolution
  :math:`z = (x^2 + y^2)/2` rolling on a cylinder of radius ``R`` along Viviani's
  curve (the cylinder cut by a sphere of radius ``2R``).
* :func:`sphere_on_torus`: a ball rolling with spin on a torus.
* :func:`paper_examples`: Section V recomputed, autodiff beside the closed forms and
  the rolled motions' errors (what ``rolljax paper`` prints).
* :func:`plate_ball`: the plate-ball problem, reorienting a ball by rolling it without
  spin around a closed loop on a plane (what ``rolljax design`` fits).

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

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from . import _checks, losses, paths, surfaces
from ._contact.arclength import _gauss_legendre
from ._contact.arclength import speed as _speed
from ._contact.curve_pair import Contact, Kinematics, kinematics_unchecked
from ._deprecation import warn_renamed
from ._drives.along_curves import RollingErrors, roll, rolling_errors
from ._drives.forward import roll_along
from ._geometry import so3 as _so3
from ._geometry.bezier import bernstein
from ._geometry.curve import Curve, curve_on_surface, surface_normal
from ._trajectories.partner import partner_curve
from ._trajectories.types import Trajectory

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
        >>> [round(float(x), 4) + 0.0 for x in kin.omega_contact]  # sigma (0, 1/R, k) along (e1, e2, e3)
        [0.0, 1.0, 1.0]
    """
    _checks.check_positive(radius, "radius")
    _checks.check_real_scalar(curvature, "curvature")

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


def disk_on_plane_closed_form(radius: float | Array, curvature: float | Array, s: Array,
                              sigma: float | Array = 1.0) -> DiskClosedForm:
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
    _checks.check_positive(radius, "radius")
    for value, name in ((curvature, "curvature"), (sigma, "sigma")):
        _checks.check_real_scalar(value, name)
    _checks.as_real_array(s, "s", "a real number or array")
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
    _checks.check_real_scalar(v0, "v0")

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
    omega_contact: Array  # (35): components along the contact frame (e1, e2, e3), per unit sigma

    @property
    def omega_frame(self) -> Array:
        """The old name of ``omega_contact`` (a :class:`~rolljax.DeprecatedNameWarning`)."""
        warn_renamed("rolljax.examples.VivianiClosedForm.omega_frame",
                     "rolljax.examples.VivianiClosedForm.omega_contact")
        return self.omega_contact


def viviani_paraboloid_closed_form(radius: float | Array, v0: float | Array, theta: Array,
                                   u: Array) -> VivianiClosedForm:
    """The paper's closed forms (26), (29), (31), (34), (35) for :func:`viviani_paraboloid`.

    Args:
        radius: scalar, the cylinder's radius ``R``.
        v0: scalar, the parabola's offset :math:`v_0`.
        theta: the parameter of L (scalar or array).
        u: the parameter of L' (scalar or array, broadcast with ``theta``).

    Returns:
        A :class:`VivianiClosedForm`.  The fields of L have the shape of ``theta``, those
        of L' the shape of ``u``; ``omega_contact`` is ``(3,)`` plus their broadcast shape
        (components first).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import examples
        >>> kin = rolljax.kinematics(examples.viviani_paraboloid(1.5, 0.3), [1.0, 0.5])  # at (theta, u) = (1, 0.5)
        >>> cf = examples.viviani_paraboloid_closed_form(1.5, 0.3, 1.0, 0.5)
        >>> bool(jnp.allclose(kin.omega_contact, cf.omega_contact, atol=1e-5))  # (35)
        True
        >>> round(float(kin.invariants_fixed.speed), 4), round(float(cf.speed_fixed), 4)  # (26), corrected
        (1.9957, 1.9957)
    """
    _checks.check_positive(radius, "radius")
    _checks.check_real_scalar(v0, "v0")
    for value, name in ((theta, "theta"), (u, "u")):
        _checks.as_real_array(value, name, "a real number or array")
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


# ----------------------------------------------------------------------------- Section V recomputed


class DiskExample(NamedTuple):
    r"""Sec. V-A recomputed by :func:`paper_examples`: omega at stations, and B rolled two ways.

    Attributes:
        s: ``(n,)``, the stations' arc length (state ``[s, s]``, ``sigma = 1``).
        omega: ``(n, 3)``, omega by autodiff, eq. (16), along the contact frame ``(e1, e2, e3)``.
        omega_closed_form: ``(n, 3)``, the corrected :math:`\sigma(e_2/R + k e_3)`, along the
            closed-form frame.
        omega_printed: ``(n, 3)``, (20) as printed, :math:`\sigma(e_2/R - k e_3)`, likewise.
        rolling: :class:`~rolljax.RollingErrors` of B driven by eq. (16).
        rolling_printed: :class:`~rolljax.RollingErrors` of B driven by the printed (20).
    """

    s: Array
    omega: Array
    omega_closed_form: Array
    omega_printed: Array
    rolling: RollingErrors
    rolling_printed: RollingErrors


class VivianiExample(NamedTuple):
    """Sec. V-B recomputed by :func:`paper_examples`: a roll, and autodiff beside (26)-(35) along it.

    Attributes:
        time: ``(n,)``, the stations' times, evenly spaced samples of ``trajectory``.
        state: ``(n, 2)``, the contact state ``(theta, u)`` there.
        kinematics: the :class:`~rolljax.Kinematics` there by autodiff, per unit ``sigma``
            (each field with a leading axis ``n``).
        closed_form: the :class:`VivianiClosedForm` there (each field ``(n,)``,
            ``omega_contact`` ``(n, 3)``).
        trajectory: the :class:`~rolljax.Trajectory` of the whole roll (eq. 16).
        rolling: :class:`~rolljax.RollingErrors` of B integrated as a rigid body with eq. (16).
    """

    time: Array
    state: Array
    kinematics: Kinematics
    closed_form: VivianiClosedForm
    trajectory: Trajectory
    rolling: RollingErrors


def _relative(a: Array | np.ndarray, b: Array | np.ndarray) -> float:
    """The largest ``|a - b| / max(|b|, 1)``: relative for large ``b``, absolute near 0 (NumPy: no program)."""
    a_np, b_np = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a_np - b_np) / np.maximum(np.abs(b_np), 1.0)))


class PaperExamples(NamedTuple):
    """Both examples of Sec. V, from :func:`paper_examples`."""

    disk: DiskExample
    viviani: VivianiExample

    def summary(self) -> dict[str, float]:
        """The largest difference of each autodiff quantity from its closed form, and of each motion from rolling.

        Differences are ``|a - b| / max(|b|, 1)`` over all stations and components (relative
        for large values, absolute near 0); the motions' are the largest slip and frame error
        (:class:`~rolljax.RollingErrors`).  Keys: ``"A omega vs corrected"``, ``"A omega vs
        printed (20)"``, ``"A slip (16)"``, ``"A slip (20)"``, ``"B speed"``, ``"B speed vs printed
        (26)"``, ``"B invariants L"``, ``"B invariants L'"``, ``"B omega"``, ``"B slip (16)"``,
        ``"B frame (16)"``.
        """
        a, b = self.disk, self.viviani
        kin, cf = b.kinematics, b.closed_form
        fixed, moving = kin.invariants_fixed, kin.invariants_moving
        numbers = {
            "A omega vs corrected": _relative(a.omega, a.omega_closed_form),
            "A omega vs printed (20)": _relative(a.omega, a.omega_printed),
            "A slip (16)": np.max(a.rolling.slip),
            "A slip (20)": np.max(a.rolling_printed.slip),
            "B speed": _relative(fixed.speed, cf.speed_fixed),
            "B speed vs printed (26)": _relative(fixed.speed, cf.speed_fixed_printed),
            "B invariants L": _relative(np.stack([fixed.kg, fixed.kn, fixed.tau_g]),
                                        np.stack([cf.kg, cf.kn, cf.tau_g])),
            "B invariants L'": _relative(np.stack([moving.kg, moving.kn, moving.tau_g]),
                                         np.stack([cf.kg_moving, cf.kn_moving, cf.tau_g_moving])),
            "B omega": _relative(kin.omega_contact, cf.omega_contact),
            "B slip (16)": np.max(b.rolling.slip),
            "B frame (16)": np.max(b.rolling.frame),
        }
        return {key: float(value) for key, value in numbers.items()}


def _viviani_sigma(t: Array) -> Array:
    """The rolling speed of :func:`paper_examples`'s Sec. V-B roll."""
    return 1.0 + 0.3 * jnp.sin(t)


def paper_examples(disk_radius: float | Array = 1.0, curvature: float | Array = 0.5,
                   cylinder_radius: float | Array = 1.0, v0: float | Array = 0.5, duration: float | Array = 3.0,
                   steps: int = 300, substeps: int = 4, disk_stations: int = 4,
                   viviani_stations: int = 6) -> PaperExamples:
    r"""Section V of Cui and Dai (2010) recomputed: autodiff beside the paper's closed forms, and the motions.

    * V-A, :func:`disk_on_plane` (radius ``disk_radius``, curvature ``curvature``, ``sigma = 1``):
      omega of eq. (16) at ``disk_stations`` arc lengths in ``[0, duration]``, beside the
      corrected :math:`\sigma(e_2/R + k e_3)` and the printed (20), :math:`\sigma(e_2/R - k e_3)`
      (from :func:`disk_on_plane_closed_form`); and B integrated as a rigid body
      (:func:`rolljax.rolling_errors`) with each of the two, from state ``[0, 0]``.  The
      printed spin sign makes the disk slip.
    * V-B, :func:`viviani_paraboloid` (``cylinder_radius``, ``v0``): the contact rolled by
      :func:`rolljax.roll` from state ``(theta, u) = (0.3, 0.2)`` at :math:`\sigma = 1 + 0.3\sin t`, and at
      ``viviani_stations`` evenly spaced samples of it the invariants, ``ds/dtheta`` and
      omega by autodiff beside (26), (29), (34), (35) (from
      :func:`viviani_paraboloid_closed_form`); and B integrated as a rigid body with eq. (16).

    Both motions use ``steps`` output intervals of ``substeps`` RK4 steps over ``duration``.

    Args:
        disk_radius, curvature: scalars, V-A's ``R > 0`` and ``k``.
        cylinder_radius, v0: scalars, V-B's ``R > 0`` and :math:`v_0`.
        duration: the time of each motion (V-A: also the largest station's arc length).
        steps, substeps: static ints >= 1.
        disk_stations, viviani_stations: static ints >= 1, the numbers of stations.

    Returns:
        A :class:`PaperExamples` ``(disk, viviani)`` of a :class:`DiskExample` and a
        :class:`VivianiExample`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> ex = rolljax.examples.paper_examples(duration=1.0, steps=10, substeps=1, disk_stations=2)
        >>> [round(float(x), 6) + 0.0 for x in ex.disk.omega[1]]  # at s = 1: (0, 1/R, k) along (e1, e2, e3), (16)
        [0.0, 1.0, 0.5]
        >>> [round(float(x), 6) + 0.0 for x in ex.disk.omega_printed[1]]  # (20) as printed: the spin sign is wrong
        [0.0, 1.0, -0.5]
        >>> float(jnp.max(ex.disk.rolling_printed.slip)) > 0.1  # and the disk slips
        True
        >>> bool(jnp.allclose(ex.viviani.kinematics.omega_contact, ex.viviani.closed_form.omega_contact))  # (35)
        True
    """
    for value, name in ((steps, "steps"), (substeps, "substeps"), (disk_stations, "disk_stations"),
                        (viviani_stations, "viviani_stations")):
        _checks.static_int(value, name)
    for value, name in ((disk_radius, "disk_radius"), (cylinder_radius, "cylinder_radius")):
        _checks.check_positive(value, name)
    for value, name in ((curvature, "curvature"), (v0, "v0"), (duration, "duration")):
        _checks.check_real_scalar(value, name)
    disk = disk_on_plane(disk_radius, curvature)
    s = jnp.linspace(0.0, duration, disk_stations)
    omega = jax.vmap(lambda si: kinematics_unchecked(disk, jnp.stack([si, si]), 1.0).omega_contact)(s)
    cf = disk_on_plane_closed_form(disk_radius, curvature, s, 1.0)
    frame = jnp.stack([cf.e1, cf.e2, cf.e3])  # (3 vectors, 3 components, n)

    def printed(state: Array, sigma: Array) -> Array:
        return disk_on_plane_closed_form(disk_radius, curvature, state[0], sigma).omega_printed

    zero = jnp.zeros(2)
    disk_example = DiskExample(
        s, omega, jnp.einsum("ijn,jn->ni", frame, cf.omega), jnp.einsum("ijn,jn->ni", frame, cf.omega_printed),
        rolling_errors(disk, zero, 1.0, duration, steps, substeps=substeps),
        rolling_errors(disk, zero, 1.0, duration, steps, omega=printed, substeps=substeps),
    )
    viviani = viviani_paraboloid(cylinder_radius, v0)
    start = jnp.array([0.3, 0.2])
    traj = roll(viviani, start, _viviani_sigma, duration, steps, substeps=substeps)
    idx = np.linspace(0, steps, viviani_stations).round().astype(int)
    states = traj.state[idx]
    kin = jax.vmap(lambda st: kinematics_unchecked(viviani, st, 1.0))(states)
    vcf = jax.vmap(lambda st: viviani_paraboloid_closed_form(cylinder_radius, v0, st[0], st[1]))(states)
    errors = rolling_errors(viviani, start, _viviani_sigma, duration, steps, substeps=substeps)
    return PaperExamples(disk_example, VivianiExample(traj.time[idx], states, kin, vcf, traj, errors))


# ----------------------------------------------------------------------------- the plate-ball problem


class PlateBallCheck(NamedTuple):
    """What :attr:`PlateBall.check` measures on a motion rebuilt from a loop (floats, NumPy arrays).

    Attributes:
        orientation_error: rad, the angle between B's net rotation :math:`R(1)R(0)^\\top`
            and the target :math:`R_z(\\text{turn})` (:func:`rolljax.losses.net_rotation`).
        net_angle: rad, the angle of the net rotation (its logarithm's norm), in ``[0, pi]``.
        net_axis: ``(3,)``, its unit axis, turning counterclockwise about it (zeros for no rotation).
        max_spin_ratio: the largest :math:`|\\omega\\cdot e_3| / |\\omega|` along the roll.
        closure_error_plane, closure_error_ball: the distance between the first and last
            contact point on the plane, and between the first and last material contact
            point of the ball (in its own coordinates).
        pairing_error: the largest :math:`|\\text{state} - (t, t)|`: both curves are rolled
            at the plane path's speed, so no slip keeps their parameters equal.
        area: the area the ball's contact loop encloses on the ball (Green's theorem);
            the ball turns by ``area / radius**2``.
        plane_points, ball_points: ``(n, 3)``, the contact points on the plane and on the
            ball (in the ball's coordinates) along the roll.
        contact: the :class:`~rolljax.Contact` rolled: the plane loop and the ball's
            partner curve, both parameterized by time in ``[0, 1]``.
    """

    orientation_error: float
    net_angle: float
    net_axis: np.ndarray
    max_spin_ratio: float
    closure_error_plane: float
    closure_error_ball: float
    pairing_error: float
    area: float
    plane_points: np.ndarray
    ball_points: np.ndarray
    contact: Contact


class PlateBall(NamedTuple):
    """The plate-ball problem from :func:`plate_ball`.

    Attributes:
        loss: ``loss(interior) -> ()``, the squared angle (rad^2) between the ball's net
            rotation and the target, for the loop's free control points ``interior``,
            ``(degree - 1, 2)``; pure, for :func:`rolljax.fit` (jit, grad, vmap).
        start: ``(degree - 1, 2)``, the initial guess: the Bezier fit of a circle whose area
            gives the turn.
        check: ``check(interior) -> PlateBallCheck``, an independent check of a loop
            (eager: it compiles its own pieces and returns floats, not for use under ``jit``).
        loop: ``loop(interior) -> path``, the closed plane path ``path(t) -> (2,)``, ``t`` in ``[0, 1]``.
        target: ``(3, 3)``, the wanted net rotation :math:`R_z(\\text{turn})`.
        turn, radius: as given to :func:`plate_ball`.
    """

    loss: Callable[[Array], Array]
    start: Array
    check: Callable[[Array], PlateBallCheck]
    loop: Callable[[Array], Callable[[Array], Array]]
    target: Array
    turn: float | Array
    radius: float | Array


def _enclosed_area(path: Callable[[Array], Array], times: Array, radius: float | Array, nodes: int = 8) -> float:
    r"""The area a closed path ``path(t) = (u, v)`` in :func:`rolljax.surfaces.sphere`'s chart encloses.

    Green's theorem, :math:`r^2\iint \sin u\,du\,dv = \pm r^2\oint \cos u\,dv`, for a loop that
    does not go round a pole; Gauss-Legendre with ``nodes`` points on each interval of ``times``.
    """
    x, w = _gauss_legendre(nodes)
    lo, hi = times[:-1, None], times[1:, None]
    ts = (0.5 * (lo + hi) + 0.5 * (hi - lo) * x[None]).reshape(-1)
    ws = (0.5 * (hi - lo) * w[None]).reshape(-1)

    def integrand(t: Array) -> Array:
        uv, duv = jax.jvp(path, (t,), (jnp.ones_like(t),))
        return jnp.cos(uv[0]) * duv[1]

    return float(radius**2 * jnp.abs(jnp.sum(ws * jax.jit(jax.vmap(integrand))(ts))))


def plate_ball(turn: float | Array = 0.5 * np.pi, radius: float | Array = 1.0, steps: int = 100, degree: int = 7, *,
               ball_colatitude: float | Array = 1.3, check_steps: int = 400) -> PlateBall:
    r"""The plate-ball problem: a closed loop on a plane that turns a ball rolled around it without spin.

    A ball of radius :math:`r` rolls on the plane :math:`z = 0` without slipping and without
    spinning (:math:`\omega\cdot e_z = 0`).  Its contact point follows a closed loop
    :math:`p(t)` from the origin back to it, :math:`t \in [0, 1]`: a Bezier path of ``degree``
    whose end control points are at the origin and whose ``degree - 1`` interior ones are free.
    No slip moves the centre with the contact, :math:`\dot c = \dot p`, and makes the contact
    point of the ball at rest, :math:`\dot c + \omega\times(-r e_z) = 0`, so
    :math:`\omega = e_z\times\dot p / r`: the motion is fixed by the loop.

    The ball comes back to the origin, but turned: its net rotation :math:`R(1)R(0)^\top` is not
    the identity.  Without spin the ball's contact path :math:`L'` has the geodesic curvature of
    the plane's, :math:`k_g' = k_g` (eq. 17, Corollary 1), so the two tangent planes' frames are
    carried along by parallel transport, each on its own surface.  On the flat plane that returns
    a vector to itself; on the ball it returns it rotated by the integral of the Gauss curvature
    :math:`1/r^2` over the region :math:`L'` encloses (Gauss-Bonnet).  When :math:`L'` closes as
    well, the net rotation is therefore about the vertical by the angle

    .. math:: \theta = A / r^2,

    with :math:`A` the area enclosed on the ball; a clockwise loop on the plane turns the ball
    counterclockwise about :math:`+z`.  The design asks for :math:`R(1)R(0)^\top = R_z(\text{turn})`,
    and its loss is :math:`\theta^2` of :func:`rolljax.losses.net_rotation` against that target,
    through :func:`rolljax.roll_along` with spin 0 (B's path is constructed, never fitted) and
    ``steps`` RK4 steps.  For a small loop :math:`L'` is nearly congruent to the plane's loop, so
    the start is the least-squares Bezier fit (64 samples) of the circle of area
    :math:`|\text{turn}|\,r^2` through the origin, heading :math:`+x`, clockwise for a positive
    ``turn`` (for 90 degrees it is off by 0.84 rad).

    The check rolls the loop by other means: B's path from ``roll_along`` (``check_steps`` steps
    of 2 RK4 substeps) is made a smooth curve (:func:`rolljax.partner_curve`), the contact of the
    two curves is rolled by :func:`rolljax.roll` (``4 check_steps`` steps) at the plane path's
    speed, and along it the spin, closure, net rotation and the area enclosed on the ball are
    measured.  The area comes from Green's theorem in the sphere's chart
    :math:`(u, v)` (colatitude, longitude, :func:`rolljax.surfaces.sphere`), where
    :math:`dA = r^2\sin u\,du\,dv`:

    .. math:: A = r^2 \iint \sin u\,du\,dv = r^2\Big|\oint \cos u\,dv\Big|,

    for a loop that does not go round a pole of the chart.  The ball starts touching at
    :math:`(u, v) = (\text{ball\_colatitude}, 0)` with the plane's :math:`+x` along its parallel
    (angle :math:`\pi/2`); the loop does not depend on it, the check's accuracy does (its path
    should keep away from the chart's poles).

    Args:
        turn: the wanted turn about :math:`+z`, rad, nonzero.
        radius: the ball's radius :math:`r > 0`.
        steps: RK4 steps of ``roll_along`` inside the loss (static int >= 1).
        degree: the loop's Bezier degree (static int >= 3); ``degree - 1`` free control points.
        ball_colatitude: the colatitude at which the ball first touches.
        check_steps: ``roll_along`` steps of the check's partner curve (static int >= 1).

    Returns:
        A :class:`PlateBall` ``(loss, start, check, loop, target, turn, radius)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> problem = rolljax.examples.plate_ball(turn=jnp.pi / 2)
        >>> problem.start.shape  # degree 7: the interior control points of the loop
        (6, 2)
        >>> round(float(jnp.sqrt(problem.loss(problem.start))), 2)  # the circle of area pi/2: off by 0.84 rad
        0.84
        >>> half = rolljax.examples.plate_ball(turn=jnp.pi / 2, radius=0.5)  # the same problem, half the size
        >>> bool(jnp.allclose(half.start, 0.5 * problem.start)), round(float(jnp.sqrt(half.loss(half.start))), 2)
        (True, 0.84)
    """
    _checks.check_positive(radius, "radius")
    steps = _checks.static_int(steps, "steps")
    degree = _checks.static_int(degree, "degree", minimum=3)
    check_steps = _checks.static_int(check_steps, "check_steps")
    for value, name in ((turn, "turn"), (ball_colatitude, "ball_colatitude")):
        _checks.check_real_scalar(value, name)
    if _checks.is_concrete(turn) and (np.shape(turn) != () or not np.isfinite(turn) or turn == 0):
        raise ValueError(f"`turn` must be a nonzero finite scalar (rad), got {turn!r}.")
    plane, ball = surfaces.plane(), surfaces.sphere(radius)
    uv0, angle0 = jnp.stack([jnp.asarray(ball_colatitude, float), 0.0]), 0.5 * jnp.pi
    target = _so3.rot_z(turn)

    def loop(interior: Array) -> Callable[[Array], Array]:
        interior = _checks.check_array_shape(interior, "interior", (degree - 1, 2))
        zero = jnp.zeros(2, interior.dtype)
        return paths.bezier(paths.with_ends(zero, interior, zero))

    def loss(interior: Array) -> Array:
        traj = roll_along(plane, loop(interior), ball, uv0, angle0, 1.0, steps)
        return losses.net_rotation(traj, target)

    def check(interior: Array) -> PlateBallCheck:
        path = loop(interior)
        along = roll_along(plane, path, ball, uv0, angle0, 1.0, check_steps, substeps=2)
        partner = partner_curve(plane, path, ball, along)
        assert partner.path is not None  # partner_curve sets it: the interpolant of B's path
        fixed = curve_on_surface(plane, path)
        contact = Contact(fixed, partner)
        traj = roll(contact, jnp.zeros(2), lambda t: _speed(fixed, t), 1.0, 4 * check_steps)

        @jax.jit
        def sample(states: Array) -> tuple[Array, Array, Array]:  # contact points on A and B, A's normal
            return (jax.vmap(fixed.point)(states[:, 0]), jax.vmap(partner.point)(states[:, 1]),
                    jax.vmap(lambda t: surface_normal(plane, path(t)))(states[:, 0]))

        pa, pb, e3 = (np.asarray(x) for x in sample(traj.state))
        w = np.asarray(traj.omega)  # eq. (16) along the roll; its spin is omega . e3 (eq. 15)
        net = np.asarray(_so3.log(traj.rotation[-1] @ traj.rotation[0].T))  # angle * axis, angle in [0, pi]
        angle = float(np.linalg.norm(net))
        return PlateBallCheck(
            orientation_error=float(np.sqrt(losses.net_rotation(traj, target))),
            net_angle=angle,
            net_axis=net / angle if angle > 0 else np.zeros(3),
            max_spin_ratio=float(np.max(np.abs(np.sum(w * e3, axis=1)) / np.linalg.norm(w, axis=1))),
            closure_error_plane=float(np.linalg.norm(pa[-1] - pa[0])),
            closure_error_ball=float(np.linalg.norm(pb[-1] - pb[0])),
            pairing_error=float(np.max(np.abs(np.asarray(traj.state) - np.asarray(traj.time)[:, None]))),
            area=_enclosed_area(partner.path, along.time, radius),
            plane_points=pa,
            ball_points=pb,
            contact=contact,
        )

    t = jnp.linspace(0.0, 1.0, 64)
    rho = radius * jnp.sqrt(jnp.abs(turn) / jnp.pi)
    circle = jnp.stack([rho * jnp.sin(2 * jnp.pi * t), jnp.sign(turn) * rho * (jnp.cos(2 * jnp.pi * t) - 1.0)], -1)
    basis = jax.vmap(lambda ti: bernstein(degree, ti))(t)
    start = jnp.linalg.lstsq(basis[:, 1:-1], circle)[0]  # the fixed ends are at the origin
    return PlateBall(loss, start, check, loop, target, turn, radius)
