r"""Two bodies in rolling contact along two curves: eqs. (11)-(17) of Cui and Dai.

Body A is fixed; its contact curve L is ``contact.fixed``, with the normal
pointing **out of A**.  Body B moves; its contact curve L' is ``contact.moving``,
written in B's own coordinates, with the normal pointing **into B**.  With these
conventions the two Darboux frames coincide at the contact point (Fig. 2).

The contact state is ``state = [t_fixed, t_moving]``, the parameters of the two
curves at the contact.  No slip means both curves are traversed at the same
rate of arc length, :math:`\sigma = ds/dt = ds'/dt` (``s = s'``).

Derivation of (16), as checked in the tests: the pose of B is
:math:`R = F_A F_B^\top` (:math:`F` = the matrix with columns :math:`e_1, e_2, e_3`).
By (1), :math:`dF/ds = F C^\top` with :math:`C` the Darboux matrix, so
:math:`\dot R R^\top = \sigma F_A (C_B - C_A) F_A^\top`, a skew matrix whose axial
vector is :math:`\omega = \sigma(-\tau_g^* e_1 + k_n^* e_2 - k_g^* e_3)`, eq. (16),
with the induced invariants :math:`k^* = k(B) - k(A)` of eq. (11).  The spin
(the :math:`e_3` part) vanishes iff :math:`k_g = k_g'` (eq. 17, Corollary 1).
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from .. import _checks
from .._deprecation import warn_renamed
from .._geometry.curve import Curve, as_curve
from .._geometry.frame import Frame, Invariants, check_frame_values, frame_components
from .._geometry.vector import stack

Array = jax.Array


@dataclasses.dataclass(frozen=True)
class Contact:
    """Body A (fixed) with contact curve L, body B (moving) with contact curve L'.

    Args:
        fixed: the :class:`~rolljax.Curve` L on A, in A's coordinates, with its
            normal pointing **out of A**.
        moving: the :class:`~rolljax.Curve` L' on B, in B's coordinates, with its
            normal pointing **into B**.

    The contact state is ``jnp.array([t_fixed, t_moving])``.  A contact is a
    pytree with no array leaves (its callables are static), so it can be passed
    to jitted functions and is not mapped over by ``jax.vmap``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths
        >>> line = rolljax.curve_on_surface(surfaces.plane(), paths.line([0.0, 0.0], [1.0, 0.0]))  # normal +z
        >>> equator = rolljax.curve_on_surface(surfaces.sphere(2.0), paths.line([jnp.pi / 2, 0.0], [0.0, 1.0]), -1)
        >>> ball = rolljax.Contact(fixed=line, moving=equator)  # a ball of radius 2 rolling along x
        >>> [round(float(x), 4) + 0.0 for x in rolljax.angular_velocity(ball, [0.0, 0.0])]  # kn* e2 = +y / 2
        [0.0, 0.5, 0.0]
    """

    fixed: Curve
    moving: Curve

    def __post_init__(self) -> None:
        for name in ("fixed", "moving"):
            as_curve(getattr(self, name), name)


jax.tree_util.register_dataclass(Contact, data_fields=["fixed", "moving"], meta_fields=[])


class InducedInvariants(NamedTuple):
    """The induced invariants of eq. (11): each is B's value minus A's."""

    kg: Array
    kn: Array
    tau_g: Array


class Kinematics(NamedTuple):
    """Everything about a contact at one state, computed once (see :func:`kinematics`).

    Attributes:
        frame_fixed, frame_moving: the Darboux frames of L (in A's coordinates)
            and of L' (in B's coordinates).
        invariants_fixed, invariants_moving: their :class:`~rolljax.Invariants`.
        induced: the :class:`InducedInvariants`, eq. (11).
        omega: B's angular velocity relative to A in A's coordinates, ``(3,)``, eq. (16).
        omega_contact: its components ``(omega_x, omega_y, omega_z)`` along the contact
            frame ``(e1, e2, e3)``, the common Darboux frame, eq. (15).
        rotation, translation: B's pose, ``x_A = rotation @ x_B + translation``.
        rates: ``d state / dt``, shape ``(2,)``.
    """

    frame_fixed: Frame
    frame_moving: Frame
    invariants_fixed: Invariants
    invariants_moving: Invariants
    induced: InducedInvariants
    omega: Array
    omega_contact: Array
    rotation: Array
    translation: Array
    rates: Array

    @property
    def omega_frame(self) -> Array:
        """The old name of :attr:`omega_contact` (a :class:`~rolljax.DeprecatedNameWarning`)."""
        warn_renamed("rolljax.Kinematics.omega_frame", "rolljax.Kinematics.omega_contact")
        return self.omega_contact


def as_contact(contact: Any, name: str = "contact") -> Contact:
    """``contact`` if it is a :class:`Contact`; a ``TypeError`` naming ``name`` otherwise."""
    if not isinstance(contact, Contact):
        raise TypeError(f"`{name}` must be a rolljax.Contact, got {_checks.describe(contact)}.")
    return contact


def _check_contact(contact: Contact) -> None:
    as_contact(contact)


def _as_sigma(sigma: float | Array) -> Array:
    return _checks.as_float_scalar(sigma, "sigma")


def kinematics_unchecked(contact: Contact, state: Array, sigma: float | Array) -> Kinematics:
    """:func:`kinematics` without argument or value checks: the batched kernel.

    Vectors stay as component tuples until the outputs are stacked, so that under
    ``vmap`` the whole computation compiles to a few loop fusions (see ``_vector``).
    """
    pa, a1, a2, a3, ia = frame_components(contact.fixed, state[0])
    pb, b1, b2, b3, ib = frame_components(contact.moving, state[1])
    induced = InducedInvariants(ib[1] - ia[1], ib[2] - ia[2], ib[3] - ia[3])  # eq. (11)
    wx, wy, wz = -sigma * induced.tau_g, sigma * induced.kn, -sigma * induced.kg  # eq. (15)
    omega = tuple(wx * a1[i] + wy * a2[i] + wz * a3[i] for i in range(3))  # eq. (16)
    # R = F_A F_B^T, i.e. R_ij = sum_k (e_k^A)_i (e_k^B)_j ;  T = M_A - R M_B
    rotation = [[a1[i] * b1[j] + a2[i] * b2[j] + a3[i] * b3[j] for j in range(3)] for i in range(3)]
    translation = tuple(pa[i] - sum(rotation[i][j] * pb[j] for j in range(3)) for i in range(3))
    rates = jnp.stack([sigma / ia[0], sigma / ib[0]], axis=-1)
    return Kinematics(
        Frame(stack(pa), stack(a1), stack(a2), stack(a3)),
        Frame(stack(pb), stack(b1), stack(b2), stack(b3)),
        Invariants(*ia),
        Invariants(*ib),
        induced,
        stack(omega),
        jnp.stack([wx, wy, wz], axis=-1),
        jnp.stack([stack(row) for row in rotation], axis=-2),
        stack(translation),
        rates,
    )


_kinematics_jit = jax.jit(kinematics_unchecked, static_argnums=0)  # see _frame._frame_and_invariants_jit


def kinematics(contact: Contact, state: Array, sigma: float | Array = 1.0) -> Kinematics:
    """Frames, invariants, omega, pose and rates at one contact state, in one pass.

    When several of :func:`angular_velocity`, :func:`moving_pose`,
    :func:`contact_rates`, :func:`induced_invariants` are needed, call this
    once: the frames and their derivatives are computed a single time.

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``, ``[t_fixed, t_moving]``.
        sigma: scalar, the rolling speed ``ds/dt`` (arc length per unit time).

    Returns:
        :class:`Kinematics`.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> kin = rolljax.kinematics(disk, [0.0, 0.0], 2.0)  # both curves by arc length, rolled at sigma = 2
        >>> [[round(float(x), 4) + 0.0 for x in v] for v in (kin.omega_contact, kin.translation, kin.rates)]
        [[0.0, 1.0, 1.0], [0.0, 0.0, 2.0], [2.0, 2.0]]
    """
    _check_contact(contact)
    state = _checks.as_state(state)
    sigma = _as_sigma(sigma)
    kin = _kinematics_jit(contact, state, sigma)
    check_frame_values(contact.fixed, state[0], kin.frame_fixed, kin.invariants_fixed, "contact.fixed")
    check_frame_values(contact.moving, state[1], kin.frame_moving, kin.invariants_moving, "contact.moving")
    return kin


def induced_invariants(contact: Contact, state: Array) -> InducedInvariants:
    """The induced invariants of eq. (11): ``k* = k(B) - k(A)`` for ``kg``, ``kn``, ``tau_g``.

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``, ``[t_fixed, t_moving]``.

    Returns:
        :class:`InducedInvariants` ``(kg, kn, tau_g)``, scalars.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> k = rolljax.induced_invariants(disk, [0.0, 0.0])  # A: kg = 0.5; B (rim, normal inward): kn' = 1/2
        >>> [round(float(x), 4) + 0.0 for x in k]  # (0 - 0.5, 1/2 - 0, 0 - 0)
        [-0.5, 0.5, 0.0]
    """
    return kinematics(contact, state, 1.0).induced


def angular_velocity(contact: Contact, state: Array, sigma: float | Array = 1.0) -> Array:
    r"""B's angular velocity relative to A, in A's coordinates, eq. (16).

    .. math:: \omega = \sigma(-\tau_g^* e_1 + k_n^* e_2 - k_g^* e_3)

    with ``e_i`` the common Darboux frame at the contact and ``k*`` the induced
    invariants (11).  Its components along the contact frame ``(e1, e2, e3)`` are
    :func:`angular_velocity_contact`; its roll (tangential) and spin (normal)
    parts are :func:`angular_velocity_parts`.

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``, ``[t_fixed, t_moving]``.
        sigma: scalar rolling speed ``ds/dt``.

    Returns:
        ``(3,)``.  ``jax.vmap`` over ``state`` (and ``sigma``) for a batch.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> [float(x) for x in rolljax.angular_velocity(disk, [0.0, 0.0], 1.0)]  # e2/R + k e3
        [0.0, 0.5, 0.5]
    """
    return kinematics(contact, state, sigma).omega


def angular_velocity_contact(contact: Contact, state: Array, sigma: float | Array = 1.0) -> Array:
    """Omega in the contact frame: ``(omega_x, omega_y, omega_z) = sigma (-tau_g*, kn*, -kg*)``, eq. (15).

    They are the coordinates of :func:`angular_velocity` along the contact frame,
    the common Darboux frame of the two curves: ``e1`` (the rolling direction),
    ``e2`` and ``e3`` (the common normal, so ``omega_z`` is the spin rate).

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``, ``[t_fixed, t_moving]``.
        sigma: scalar rolling speed ``ds/dt``.

    Returns:
        ``(3,)``, ``(omega_x, omega_y, omega_z)``.  ``jax.vmap`` over ``state`` (and ``sigma``) for a batch.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> w = rolljax.angular_velocity_contact(disk, [1.0, 1.0], 1.0)  # omega = e2/R + k e3 at every state
        >>> [round(float(x), 4) + 0.0 for x in w]
        [0.0, 0.5, 0.5]
    """
    return kinematics(contact, state, sigma).omega_contact


def angular_velocity_parts(contact: Contact, state: Array, sigma: float | Array = 1.0) -> tuple[Array, Array]:
    """Omega's two parts ``(roll, spin)``: the tangential ``omega_x e1 + omega_y e2`` and the normal
    ``omega_z e3``, both ``(3,)`` in A's coordinates, ``roll + spin = omega`` (eqs. 15, 16).

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``, ``[t_fixed, t_moving]``.
        sigma: scalar rolling speed ``ds/dt``.

    Returns:
        ``(roll (3,), spin (3,))``, in A's coordinates.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> roll, spin = rolljax.angular_velocity_parts(disk, [0.0, 0.0], 1.0)  # e2 = +y (the axle), e3 = +z
        >>> [round(float(x), 4) + 0.0 for x in roll], [round(float(x), 4) + 0.0 for x in spin]  # e2/R, k e3
        ([0.0, 0.5, 0.0], [0.0, 0.0, 0.5])
    """
    kin = kinematics(contact, state, sigma)
    w = kin.omega_contact
    fa = kin.frame_fixed
    return w[0] * fa.e1 + w[1] * fa.e2, w[2] * fa.e3


def moving_pose(contact: Contact, state: Array) -> tuple[Array, Array]:
    """The pose of B that makes the two frames coincide at the contact.

    ``x_A = rotation @ x_B + translation`` maps B's coordinates to A's, with
    ``rotation = F_A F_B^T`` (``F`` has columns ``e1, e2, e3``) and
    ``translation = M_A - rotation @ M_B``.

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``, ``[t_fixed, t_moving]``.

    Returns:
        ``(rotation (3, 3), translation (3,))``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> rotation, translation = rolljax.moving_pose(disk, [0.0, 0.0])  # upright disk, centre 2 above the origin
        >>> bool(jnp.allclose(rotation, jnp.eye(3))), [round(float(x), 4) + 0.0 for x in translation]
        (True, [0.0, 0.0, 2.0])
        >>> [round(float(x), 4) + 0.0 for x in rotation @ jnp.array([0.0, 0.0, -2.0]) + translation]  # M_B -> M_A
        [0.0, 0.0, 0.0]
    """
    kin = kinematics(contact, state, 1.0)
    return kin.rotation, kin.translation


def point_velocity(contact: Contact, state: Array, sigma: float | Array, point: Array) -> Array:
    r"""Velocity in A's coordinates of a point fixed in B, eq. (12).

    With :math:`(u_1, u_2, u_3)` the coordinates of the point relative to the
    contact point along the common frame,

    .. math::
        v = \sigma(u_2 k_g^* + u_3 k_n^*) e_1 + \sigma(u_3\tau_g^* - u_1 k_g^*) e_2
            - \sigma(u_1 k_n^* + u_2 \tau_g^*) e_3 = \omega \times (x - M).

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``.
        sigma: scalar rolling speed.
        point: ``(3,)``, the point in **B's** coordinates.

    Returns:
        ``(3,)``, in A's coordinates.  The material contact point has zero
        velocity (no slip).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> v = lambda x: [round(float(c), 4) + 0.0 for c in rolljax.point_velocity(disk, [0.0, 0.0], 1.0, x)]
        >>> v(jnp.array([0.0, 0.0, -2.0]))  # the rim point touching the plane at state 0 (B's coordinates)
        [0.0, 0.0, 0.0]
        >>> v(jnp.zeros(3))  # the centre moves at sigma e1, eq. (21)
        [1.0, 0.0, 0.0]
    """
    point = _checks.check_array_shape(point, "point", (3,))
    kin = kinematics(contact, state, sigma)
    fa = kin.frame_fixed
    r = kin.rotation @ point + kin.translation - fa.point
    u1, u2, u3 = (jnp.sum(r * e) for e in (fa.e1, fa.e2, fa.e3))
    g, n, t = kin.induced
    sigma = _as_sigma(sigma)
    return sigma * ((u2 * g + u3 * n) * fa.e1 + (u3 * t - u1 * g) * fa.e2 - (u1 * n + u2 * t) * fa.e3)


def contact_rates(contact: Contact, state: Array, sigma: float | Array = 1.0) -> Array:
    """``d state / dt = [sigma / |L_t|, sigma / |L'_t|]`` from the no-slip pairing ``s = s'``.

    Each curve parameter advances at ``sigma`` divided by its curve's speed
    ``ds/dt``.

    Args:
        contact: a :class:`Contact`.
        state: ``(2,)``, ``[t_fixed, t_moving]``.
        sigma: scalar rolling speed ``ds/dt``.

    Returns:
        ``(2,)``, ``d state / dt``.  ``jax.vmap`` over ``state`` (and ``sigma``) for a batch.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths
        >>> line = rolljax.curve_on_surface(surfaces.plane(), paths.line([0.0, 0.0], [1.0, 0.0]))  # speed 1
        >>> equator = rolljax.curve_on_surface(surfaces.sphere(2.0), paths.line([jnp.pi / 2, 0.0], [0.0, 1.0]), -1)
        >>> [round(float(x), 4) for x in rolljax.contact_rates(rolljax.Contact(line, equator), [0.0, 0.0], 3.0)]
        [3.0, 1.5]
    """
    return kinematics(contact, state, sigma).rates
