r"""Loss terms for contact-path design, each a pure, differentiable JAX function returning a scalar.

Combine them into one ``loss(params)`` and minimise it with :func:`rolljax.fit`.
The kinematic terms take the contact's :class:`~rolljax.Kinematics` at a batch of
stations, computed once by :func:`kinematics_at` and shared by all terms (the
frames and their derivatives are the expensive part).  The states are usually
:func:`rolljax.paired_states` (equal arc length on both curves, the no-slip
pairing).  Notation: ``omega_k`` is B's angular velocity (16) at station ``k``,
``(e1, e2, e3)`` the contact frame there.

Example:
    >>> import jax, jax.numpy as jnp, rolljax
    >>> from rolljax import examples, losses
    >>> def loss(p):
    ...     c = examples.viviani_paraboloid(p[0], p[1])
    ...     kin = losses.kinematics_at(c, rolljax.paired_states(c, jnp.array([0.3, 0.2]), jnp.linspace(0, 3, 8)))
    ...     return losses.spin(kin) + 0.1 * losses.omega_tracking(kin, jnp.zeros((8, 3)), part="roll")
    >>> bool(jnp.isfinite(jax.grad(loss)(jnp.array([1.0, 0.5]))).all())
    True
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import jax
import jax.numpy as jnp

from . import _checks
from ._contact.arclength import arc_length
from ._contact.curve_pair import Contact, Kinematics, _check_contact, kinematics_unchecked
from ._deprecation import module_getattr, renamed_keyword, renamed_value
from ._geometry.curve import Curve, as_curve
from ._geometry.so3 import vee
from ._geometry.vector import dot, norm

Array = jax.Array

_PARTS = ("all", "roll", "spin")
_COORDINATES = ("fixed", "contact")


def kinematics_at(contact: Contact, states: Array, sigma: float | Array = 1.0) -> Kinematics:
    """The :class:`~rolljax.Kinematics` at a batch of states, ``(n, 2)``, for rolling speed ``sigma``.

    Every field has a leading axis of length ``n``.  Compute it once per loss and pass it
    to :func:`omega_tracking` and :func:`spin`.

    Args:
        contact: a :class:`~rolljax.Contact`.
        states: ``(n, 2)``, the stations ``[t_fixed, t_moving]``, usually
            :func:`rolljax.paired_states`.
        sigma: scalar, the rolling speed ``ds/dt``.

    Returns:
        A batched :class:`~rolljax.Kinematics`: ``omega`` and ``omega_contact`` are ``(n, 3)``,
        ``rotation`` ``(n, 3, 3)``, each invariant ``(n,)``, and so on.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax import examples, losses
        >>> disk = examples.disk_on_plane(radius=2.0, curvature=0.5)  # both curves by arc length
        >>> kin = losses.kinematics_at(disk, jnp.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), sigma=2.0)
        >>> kin.omega.shape, [round(float(x), 4) + 0.0 for x in kin.omega_contact[1]]  # sigma (0, 1/R, k)
        ((3, 3), [0.0, 1.0, 1.0])
    """
    _check_contact(contact)
    states = _checks.check_array_shape(states, "states", (None, 2))
    _checks.check_real_scalar(sigma, "sigma")
    return jax.vmap(lambda s: kinematics_unchecked(contact, s, sigma))(states)


def _check_kin(kin: Kinematics) -> Kinematics:
    if not isinstance(kin, Kinematics) or jnp.ndim(kin.omega) != 2:
        raise TypeError(
            "`kin` must be a batched rolljax.Kinematics, as returned by losses.kinematics_at(contact, states)."
        )
    return kin


@renamed_keyword("frame", "omega_coordinates", "rolljax.losses.omega_tracking")
def omega_tracking(kin: Kinematics, target: Array, part: str = "all", omega_coordinates: str = "fixed") -> Array:
    r"""Mean squared error of omega against a target, :math:`\frac1n\sum_k |P(\omega_k) - P(\hat\omega_k)|^2`.

    Args:
        kin: the kinematics at ``n`` stations, from :func:`kinematics_at` (its ``sigma``
            scales omega).
        target: ``(n, 3)``, the wanted omega, in the coordinates chosen by ``omega_coordinates``.
        part: ``"all"``; ``"roll"``, the tangential part :math:`\omega_x e_1 + \omega_y e_2`
            (the target is projected on the contact's tangent plane too); or
            ``"spin"``, the normal part :math:`\omega_z e_3`.
        omega_coordinates: ``"fixed"``, omega in A's coordinates; or ``"contact"``, its components
            :math:`(\omega_x, \omega_y, \omega_z)` along the contact frame ``(e1, e2, e3)``
            (eq. 15, ``Kinematics.omega_contact``), as for :func:`rolljax.roll_forward`.

    Returns:
        A scalar, ``0`` when omega matches the target at every station.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax import examples, losses
        >>> states = jnp.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
        >>> kin = losses.kinematics_at(examples.disk_on_plane(radius=1.0, curvature=0.5), states)
        >>> float(losses.omega_tracking(kin, kin.omega))  # omega against itself
        0.0
        >>> [round(float(losses.omega_tracking(kin, jnp.zeros((3, 3)), part=p)), 4) for p in ("roll", "spin")]
        [1.0, 0.25]

        Against a zero target, the disk's roll part :math:`e_2/R` gives :math:`1/R^2` and its
        spin part :math:`k e_3` gives :math:`k^2` (:func:`rolljax.examples.disk_on_plane`).
    """
    if part not in _PARTS:
        raise ValueError(f"`part` must be one of {_PARTS}, got {part!r}.")
    omega_coordinates = renamed_value(omega_coordinates, "darboux", "contact", "omega_coordinates",
                                      "rolljax.losses.omega_tracking")
    if omega_coordinates not in _COORDINATES:
        raise ValueError(f"`omega_coordinates` must be one of {_COORDINATES}, got {omega_coordinates!r}.")
    kin = _check_kin(kin)
    target = _checks.check_array_shape(target, "target", (kin.omega.shape[0], 3))
    if omega_coordinates == "contact":
        mask = {
            "all": jnp.array([1.0, 1.0, 1.0]),
            "roll": jnp.array([1.0, 1.0, 0.0]),
            "spin": jnp.array([0.0, 0.0, 1.0]),
        }[part]
        diff = (kin.omega_contact - target) * mask[None, :]
    else:
        diff = kin.omega - target
        if part != "all":
            n = kin.frame_fixed.e3
            normal = jnp.sum(diff * n, axis=-1, keepdims=True) * n
            diff = normal if part == "spin" else diff - normal
    return jnp.mean(jnp.sum(diff**2, axis=-1))


def spin(kin: Kinematics) -> Array:
    r"""Mean squared spin per unit rolling speed, :math:`\frac1n\sum_k (k_g'-k_g)^2` over the stations.

    Zero exactly for pure rolling (Corollary 1, eq. 17: :math:`k_g = k_g'`).

    Args:
        kin: the kinematics at ``n`` stations, from :func:`kinematics_at` (its ``sigma``
            does not enter).

    Returns:
        A scalar, :math:`\ge 0`.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax import examples, losses
        >>> states = jnp.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
        >>> [round(float(losses.spin(losses.kinematics_at(examples.disk_on_plane(2.0, k), states))), 4) + 0.0
        ...  for k in (0.0, 0.5)]  # a straight path: pure rolling; a circle: kg' - kg = -k
        [0.0, 0.25]
    """
    return jnp.mean(_check_kin(kin).induced.kg ** 2)


def arc_length_mismatch(
    fixed: Curve, moving: Curve, fixed_span: Sequence[float] | Array, moving_span: Sequence[float] | Array
) -> Array:
    r"""Squared difference of the two curves' lengths, :math:`(s_L - s_{L'})^2`.

    ``fixed_span = (t0, t1)`` on ``fixed``, ``moving_span`` on ``moving``: rolling without
    slip covers equal arc lengths on both (``s = s'``).

    Args:
        fixed: the :class:`~rolljax.Curve` L on A.
        moving: the :class:`~rolljax.Curve` L' on B.
        fixed_span: ``(2,)``, ``(t0, t1)``, the parameter interval on ``fixed``.
        moving_span: ``(2,)``, the parameter interval on ``moving``.

    Returns:
        A scalar, differentiable in the spans and the curves' parameters.

    Example:
        >>> import jax
        >>> from rolljax import examples, losses
        >>> disk = examples.disk_on_plane(radius=2.0, curvature=0.5)  # both curves by arc length
        >>> mismatch = jax.jit(losses.arc_length_mismatch)  # jit: one compilation instead of many small ones
        >>> round(float(mismatch(disk.fixed, disk.moving, (0.0, 3.0), (1.0, 2.0))), 4)  # lengths 3 and 1: (3 - 1)^2
        4.0
    """
    for curve, name in ((fixed, "fixed"), (moving, "moving")):
        as_curve(curve, name)
    a = _checks.check_array_shape(fixed_span, "fixed_span", (2,))
    b = _checks.check_array_shape(moving_span, "moving_span", (2,))
    return (arc_length(fixed, a[0], a[1]) - arc_length(moving, b[0], b[1])) ** 2


def orientation_error(rotation: Array, target: Array) -> Array:
    r"""Squared rotation angle between two orientations, :math:`\theta^2` with
    :math:`R_t^\top R = \exp(\theta [a]_\times)`, computed as
    :math:`\theta = \operatorname{atan2}(|\mathrm{vee}(M - M^\top)|/2, (\operatorname{tr} M - 1)/2)`,
    :math:`M = R_t^\top R` (accurate near 0 and near :math:`\pi`; gradient finite at 0).

    Args:
        rotation: ``(3, 3)``, the rotation matrix :math:`R`.
        target: ``(3, 3)``, the target rotation matrix :math:`R_t`.

    Returns:
        A scalar, :math:`\theta^2` with :math:`\theta \in [0, \pi]`.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax import losses
        >>> c, s = jnp.cos(0.3), jnp.sin(0.3)
        >>> Rz = jnp.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # 0.3 rad about z
        >>> [round(float(losses.orientation_error(R, jnp.eye(3))), 4) for R in (Rz, jnp.diag(jnp.array([1.0, -1, -1])))]
        [0.09, 9.8696]
    """
    R = _checks.check_array_shape(rotation, "rotation", (3, 3))
    T = _checks.check_array_shape(target, "target", (3, 3))
    M = T.T @ R
    v = 2.0 * vee(M)  # 2 sin(theta) a
    sq = dot(v, v)
    small = sq == 0
    angle = jnp.arctan2(0.5 * norm(v), 0.5 * (jnp.trace(M) - 1.0))
    # at theta = 0 (v = 0, trace 3) use theta^2 ~ |v|^2 / 4, whose gradient is finite;
    # v also vanishes at theta = pi (trace -1), where atan2 gives pi correctly
    return jnp.where(small & (jnp.trace(M) > 1.0), 0.25 * sq, angle**2)


def position_error(point: Array, target: Array) -> Array:
    """Squared distance ``|point - target|^2`` (any equal shapes).

    Args:
        point: an array, e.g. ``(3,)``, such as B's position.
        target: an array of the same shape.

    Returns:
        A scalar, the sum of the squared differences over all entries.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax import losses
        >>> float(losses.position_error(jnp.array([1.0, 2.0, 2.0]), jnp.zeros(3)))  # 1 + 4 + 4
        9.0
    """
    _checks.check_same_shape(point, "point", target, "target")
    return jnp.sum((jnp.asarray(point) - jnp.asarray(target)) ** 2)


def smoothness(control_points: Array) -> Array:
    r"""Sum of squared second differences of a control polygon, :math:`\sum_i |P_{i+1} - 2P_i + P_{i-1}|^2`.

    ``control_points``: ``(n, d)`` with ``n >= 3``.  Penalises kinks in Bezier and B-spline paths.

    Args:
        control_points: ``(n, d)`` with ``n >= 3``, e.g. the control points of
            :func:`rolljax.paths.bezier` or :func:`rolljax.paths.bspline`.

    Returns:
        A scalar, ``0`` exactly for evenly spaced points on a straight line.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax import losses
        >>> float(losses.smoothness(jnp.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])))  # straight, even
        0.0
        >>> float(losses.smoothness(jnp.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])))  # one kink: |(-1, 1)|^2
        2.0
    """
    P = _checks.as_real_array(control_points, "control_points", "a real array of shape (n, d)")
    if P.ndim != 2 or P.shape[0] < 3:
        raise ValueError(f"`control_points` must have shape (n, d) with n >= 3, got shape {P.shape}.")
    return jnp.sum((P[2:] - 2 * P[1:-1] + P[:-2]) ** 2)


def net_rotation(trajectory, target: Array) -> Array:
    r"""Squared angle between B's net rotation over a motion and a target rotation.

    .. math:: \theta^2,\qquad R_t^\top R(T) R(0)^\top = \exp(\theta [a]_\times),

    with :math:`R(0)` and :math:`R(T)` B's first and last orientation
    (``trajectory.rotation[0]`` and ``[-1]``, ``x_A = R x_B + T``) and :math:`R_t`
    the ``target``, both in A's coordinates; computed by :func:`orientation_error`.
    It measures how B turned, whatever its starting orientation: for a ball rolled
    without spin around a closed loop on a plane, :math:`R(T)R(0)^\top` is a rotation
    about the plane's normal by the area the ball's contact loop encloses on the
    unit sphere (Gauss-Bonnet), the plate-ball problem.

    Args:
        trajectory: anything with a ``rotation`` field of shape ``(n, 3, 3)``:
            a :class:`~rolljax.ForwardTrajectory` (:func:`rolljax.roll_along`,
            :func:`rolljax.roll_forward`) or a :class:`~rolljax.Trajectory`.
        target: ``(3, 3)``, the wanted net rotation :math:`R(T) R(0)^\top`.

    Returns:
        A scalar; differentiable through the motion (``jax.grad`` through
        ``roll_along`` in the design examples).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths, losses
        >>> traj = rolljax.roll_along(surfaces.plane(), paths.line([0.0, 0.0], [1.0, 0.0]), surfaces.sphere(1.0),
        ...                           jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2, duration=0.5, steps=10)
        >>> round(float(losses.net_rotation(traj, jnp.eye(3))), 5)  # rolled 0.5 along x: turned by 0.5 rad
        0.25
    """
    rotation = getattr(trajectory, "rotation", None)
    if rotation is None or jnp.ndim(rotation) != 3 or jnp.shape(rotation)[1:] != (3, 3):
        raise TypeError(
            "`trajectory` must have a `rotation` field of shape (n, 3, 3), such as the rolljax.ForwardTrajectory "
            f"of rolljax.roll_along or the rolljax.Trajectory of rolljax.roll; got {type(trajectory).__name__}."
        )
    return orientation_error(rotation[-1] @ rotation[0].T, target)


# Old names, for one release (CHANGELOG.md): each access warns with a rolljax.DeprecatedNameWarning.  Type
# checkers see them as the new functions, and not the module __getattr__ (which would let any misspelt name pass).
if TYPE_CHECKING:
    length = arc_length
else:
    __getattr__ = module_getattr("rolljax.losses", {"length": ("rolljax.arc_length", lambda: arc_length)})
