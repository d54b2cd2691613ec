r"""Two surfaces in point contact: the contact state, B's pose, and the relative curvature.

The geometry shared by the forward problem (:mod:`rolljax._drives.forward`) and by the
public helpers :func:`relative_curvature`, :func:`contact_pose` and
:func:`contact_angle`; the derivation is in ``docs/forward.md``.

**Conventions.**  A is fixed, ``fixed_surface(uv) -> (3,)`` in A's coordinates,
normal ``fixed_orientation * normalize(S_u x S_v)`` pointing **out of A**.  B
moves, ``moving_surface(uv) -> (3,)`` in B's coordinates, normal
``moving_orientation * normalize(S_u x S_v)`` pointing **into B** (the defaults
``+1`` and ``-1`` fit the outward charts of :mod:`rolljax.surfaces`, e.g. a
plane or torus as A and a ball as B).  The pose is ``x_A = R x_B + T``.  Each
surface carries its *contact frame*, the Darboux frame of its ``u``-line:
:math:`t_1 = S_u/|S_u|`, :math:`t_2 = n\times t_1`, :math:`n`.  The relative
angle :math:`\psi` is the angle from A's :math:`t_1` to B's :math:`t_1` (carried
into A by ``R``), positive about the common normal:
:math:`R\,t_1^B = \cos\psi\,t_1^A + \sin\psi\,t_2^A`.  The state
``(uv_fixed, uv_moving, psi)`` fixes the pose,
:math:`R = F_A R_z(\psi) F_B^\top`, :math:`T = S_A - R S_B` (:math:`F` = columns
:math:`t_1, t_2, n`), so the frames coincide at the contact by construction.

**Relative curvature.**  With the shape operator :math:`S = -dn` of each surface in
its contact frame, :math:`S_B - S_A` (``S_B`` carried into A's frame by the angle
:math:`\psi`) is what turns the contact velocity into B's tangential angular
velocity, :math:`(S_B - S_A)\,v = \omega\times n` (see :mod:`rolljax._drives.forward`); it is
singular for a line or patch contact (a cylinder or cone on a plane, a ball in a
cup of its own radius).
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._deprecation import renamed_keyword
from .._geometry.so3 import rot_z
from .._geometry.surface import (
    LocalGeometry,
    Surface,
    check_surface,
    coordinate_size,
    is_implicit,
    local_geometry,
    sym_eig2,
)
from .._geometry.vector import dot

Array = jax.Array
_Local = LocalGeometry
_local = local_geometry


def _eigs(m: Array) -> tuple[Array, Array]:
    lo, hi, _ = sym_eig2(m)
    return lo, hi


class ContactPoint(NamedTuple):
    """A contact between the two surfaces: the parameters on each and the relative angle.

    Attributes:
        uv_fixed: ``(2,)``, the contact's parameters on A.
        uv_moving: ``(2,)``, the contact's parameters on B.
        angle: ``()``, the angle ``psi`` from A's reference direction
            ``S_u / |S_u|`` to B's (carried into A), positive about the common
            normal.  :func:`contact_angle` computes it from a rotation.

    Batched contact points (leading axes on every field) are mapped with ``jax.vmap``.
    """

    uv_fixed: Array
    uv_moving: Array
    angle: Array


class RelativeCurvature(NamedTuple):
    """The relative curvature form at a contact, in A's contact frame ``(t1, t2)``.

    Attributes:
        matrix: ``(2, 2)``, ``S_B - S_A``, symmetric.
        fixed: ``(2, 2)``, A's shape operator ``S_A``.
        moving: ``(2, 2)``, B's shape operator, carried into A's frame by the angle.
        rcond: ``()``, ``min |eig(S_B - S_A)| / (|S_A| + |S_B|)`` (spectral norms),
            in ``[0, 1]``; the rolling is undetermined when it is at most
            ``rolljax``'s epsilon (1e-10 in float64, 1e-5 in float32).
    """

    matrix: Array
    fixed: Array
    moving: Array
    rcond: Array


def _rot2(angle: Array) -> Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    return jnp.stack([jnp.stack([c, -s]), jnp.stack([s, c])])


def _pose(ga: _Local, gb: _Local, angle: Array) -> tuple[Array, Array]:
    rotation = ga.frame @ rot_z(angle) @ gb.frame.T
    return rotation, ga.point - rotation @ gb.point


def _dot2(a: Array, b: Array) -> Array:
    """Dot product of 2-vectors (``rolljax._geometry.vector.dot`` is for 3-vectors only)."""
    return a[0] * b[0] + a[1] * b[1]


class AmbientContact(NamedTuple):
    """A contact given by a point on each body and B's orientation, with no angle and no chart frame.

    The start of a chart-free roll (:func:`rolljax.roll_forward` integrates these three in
    ambient coordinates, so a ball can roll through any point).  B's translation follows,
    ``T = p_A - R p_B``.  The normals must coincide, ``R n_B(p_B) = n_A(p_A)``.

    Attributes:
        point_fixed: the contact on A, in A's coordinates: ``(3,)`` on an
            :class:`~rolljax.ImplicitSurface`; on a chart, its parameters ``uv`` ``(2,)``.
        point_moving: the contact on B, in B's coordinates; ``(3,)`` or ``uv`` ``(2,)`` likewise.
        rotation: ``(3, 3)``, B's orientation, ``x_A = rotation @ x_B + translation``.
    """

    point_fixed: Array
    point_moving: Array
    rotation: Array


def _frame_rotation(ga: _Local, gb: _Local, rotation: Array) -> Array:
    """``Q`` (2, 2): B's tangent frame carried into A's, ``R [t1_B t2_B] = [t1_A t2_A] Q``."""
    return ga.frame[:, :2].T @ rotation @ gb.frame[:, :2]


def _relative_q(ga: _Local, gb: _Local, q: Array) -> RelativeCurvature:
    moving = q @ gb.shape @ q.T
    k = moving - ga.shape
    lo, hi = _eigs(k)
    smallest = jnp.minimum(jnp.abs(lo), jnp.abs(hi))
    scale = sum(jnp.maximum(jnp.abs(a), jnp.abs(b)) for a, b in (_eigs(ga.shape), _eigs(moving)))
    rcond = jnp.where(scale > 0, smallest / jnp.where(scale > 0, scale, 1.0), 0.0)
    return RelativeCurvature(k, ga.shape, moving, rcond)


def _relative(ga: _Local, gb: _Local, angle: Array) -> RelativeCurvature:
    return _relative_q(ga, gb, _rot2(angle))


def _contact_velocity(rel: RelativeCurvature, omega_frame: Array, slip_frame: Array) -> Array:
    r"""The contact's velocity on A in A's tangent frame, from omega and the slip (docs/forward.md, (V)).

    :math:`(S_B - S_A)\,v = \omega\times n + S_B\,s`, with ``omega_frame`` omega's components along
    ``(t1, t2, n)`` (so :math:`\omega\times n = (\omega_2, -\omega_1)`) and ``slip_frame`` the slip's
    tangential components.  NaN (by a safe ``where``) where the relative curvature is singular.
    """
    singular = _is_singular(rel)
    (a, b), (_, c) = rel.matrix
    r = jnp.stack([omega_frame[1], -omega_frame[0]]) + rel.moving @ slip_frame
    det = jnp.where(singular, 1.0, a * c - b * b)
    v = jnp.stack([c * r[0] - b * r[1], a * r[1] - b * r[0]]) / det
    return jnp.where(singular, jnp.nan, v)  # safe where: no NaN reaches other lanes' gradients


def _is_singular(rel: RelativeCurvature) -> Array:
    return rel.rcond <= _checks.epsilon(rel.rcond.dtype)


def _check_surfaces(fixed_surface: Surface, moving_surface: Surface, fixed_orientation: int,
                    moving_orientation: int) -> tuple[int, int]:
    check_surface(fixed_surface, "fixed_surface")
    check_surface(moving_surface, "moving_surface")
    orientations = []
    for value, name in ((fixed_orientation, "fixed_orientation"), (moving_orientation, "moving_orientation")):
        if isinstance(value, bool) or value not in (1, -1):
            raise ValueError(f"`{name}` must be +1 or -1, got {value!r}.")
        orientations.append(int(value))
    return orientations[0], orientations[1]


def _check_charts(fixed_surface: Surface, moving_surface: Surface, name: str) -> None:
    for surface, which in ((fixed_surface, "fixed_surface"), (moving_surface, "moving_surface")):
        if is_implicit(surface):
            raise TypeError(
                f"`{name}` is a rolljax.ContactPoint, whose angle is measured from a chart's S_u, but `{which}` is "
                "a rolljax.ImplicitSurface: give the contact as rolljax.AmbientContact(point_fixed, point_moving, "
                "rotation) instead."
            )


def _as_contact_point(contact: Any, name: str = "contact0") -> ContactPoint:
    if isinstance(contact, AmbientContact) or not isinstance(contact, tuple) or len(contact) != 3:
        raise TypeError(
            f"`{name}` must be a rolljax.ContactPoint(uv_fixed, uv_moving, angle), got {type(contact).__name__}."
        )
    uv_a = _checks.check_array_shape(contact[0], f"{name}.uv_fixed", (2,))
    uv_b = _checks.check_array_shape(contact[1], f"{name}.uv_moving", (2,))
    angle = _checks.as_float_scalar(contact[2], f"{name}.angle")
    dtype = jnp.result_type(uv_a, uv_b, angle)
    return ContactPoint(uv_a.astype(dtype), uv_b.astype(dtype), angle.astype(dtype))


def _as_ambient_contact(contact: Any, fixed_surface: Surface, moving_surface: Surface,
                        name: str = "contact0") -> AmbientContact:
    if not isinstance(contact, AmbientContact):
        raise TypeError(
            f"`{name}` must be a rolljax.AmbientContact(point_fixed, point_moving, rotation), "
            f"got {type(contact).__name__}."
        )
    a = _checks.check_array_shape(contact.point_fixed, f"{name}.point_fixed", (coordinate_size(fixed_surface),))
    b = _checks.check_array_shape(contact.point_moving, f"{name}.point_moving", (coordinate_size(moving_surface),))
    r = _checks.check_array_shape(contact.rotation, f"{name}.rotation", (3, 3))
    dtype = jnp.result_type(a, b, r)
    return AmbientContact(a.astype(dtype), b.astype(dtype), r.astype(dtype))


def _chart_message(name: str, uv: Array | np.ndarray, where: str = "") -> str:
    return (
        f"`{name}` is singular at uv = {np.asarray(uv)}{where}: S_u x S_v vanishes (a singular point of the "
        "parameterization, such as the pole of a sphere's latitude-longitude chart), so its normal and "
        "contact frame are undefined. Move the contact, use another chart, or give the body as a "
        "rolljax.ImplicitSurface (rolljax.surfaces.implicit_sphere, ...), which has no such points."
    )


def _singular_message(rel: RelativeCurvature, where: str) -> str:
    lo, hi = (float(x) for x in _eigs(jnp.asarray(rel.matrix)))
    fa = [float(x) for x in _eigs(jnp.asarray(rel.fixed))]
    fb = [float(x) for x in _eigs(jnp.asarray(rel.moving))]
    return (
        f"the relative curvature S_B - S_A is singular {where} (eigenvalues {lo:.3g} and {hi:.3g}; "
        f"principal curvatures of A {fa[0]:.3g}, {fa[1]:.3g} and of B {fb[0]:.3g}, {fb[1]:.3g}; "
        f"rcond = {float(rel.rcond):.3g}), so the angular velocity does not determine the rolling: "
        "the contact is a line (a cylinder or cone on a plane) or a patch (a ball in a cup of the same "
        "radius). Prescribe the path on A with rolljax.roll_along instead."
    )


def _check_regular(surface: Surface, g: _Local, x: Array, name: str) -> None:
    if _checks.is_concrete(g.regular) and not bool(g.regular):
        if is_implicit(surface):
            raise ValueError(f"`{name}` is degenerate at x = {np.asarray(x)}: grad f vanishes, so the normal is "
                             "undefined there.")
        raise ValueError(_chart_message(name, x))


def _geometry(fixed_surface: Surface, moving_surface: Surface, contact_point: ContactPoint, fixed_orientation: int,
              moving_orientation: int, name: str = "contact_point") -> tuple[ContactPoint, _Local, _Local]:
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    _check_charts(fixed_surface, moving_surface, name)
    c = _as_contact_point(contact_point, name)
    ga = _local(fixed_surface, c.uv_fixed, oa, "fixed_surface")
    gb = _local(moving_surface, c.uv_moving, ob, "moving_surface")
    _check_regular(fixed_surface, ga, c.uv_fixed, "fixed_surface")
    _check_regular(moving_surface, gb, c.uv_moving, "moving_surface")
    return c, ga, gb


def _ambient_geometry(fixed_surface: Surface, moving_surface: Surface, contact_point: AmbientContact, oa: int,
                      ob: int, name: str = "contact_point") -> tuple[AmbientContact, _Local, _Local]:
    c = _as_ambient_contact(contact_point, fixed_surface, moving_surface, name)
    ga = _local(fixed_surface, c.point_fixed, oa, "fixed_surface")
    gb = _local(moving_surface, c.point_moving, ob, "moving_surface")
    _check_regular(fixed_surface, ga, c.point_fixed, "fixed_surface")
    _check_regular(moving_surface, gb, c.point_moving, "moving_surface")
    return c, ga, gb


@renamed_keyword("contact", "contact_point", "rolljax.relative_curvature")
def relative_curvature(fixed_surface: Surface, moving_surface: Surface, contact_point: ContactPoint | AmbientContact,
                       *, fixed_orientation: int = 1, moving_orientation: int = -1) -> RelativeCurvature:
    r"""The relative curvature form :math:`S_B - S_A` at a contact, in A's contact frame.

    In the direction of a unit tangent :math:`e_1` it gives the induced normal
    curvature and geodesic torsion of eq. (11):
    :math:`\langle (S_B - S_A)e_1, e_1\rangle = k_n^*` and
    :math:`\langle (S_B - S_A)e_1, e_2\rangle = \tau_g^*`.  :func:`roll_forward`
    needs it invertible; ``rcond`` measures how far it is from singular and
    can be checked under ``jit``.

    Args:
        fixed_surface, moving_surface: charts ``surface(uv) -> (3,)`` or :class:`~rolljax.ImplicitSurface`.
        contact_point: where the surfaces touch: a :class:`ContactPoint` (charts), or an
            :class:`AmbientContact` (either kind).
        fixed_orientation, moving_orientation: the normals' signs (see :func:`roll_forward`).

    Returns:
        :class:`RelativeCurvature`, in A's tangent frame (for a chart ``S_u/|S_u|``, ``n x S_u/|S_u|``;
        for a level set, a tangent frame built from the normal alone); its eigenvalues and ``rcond`` do
        not depend on that choice.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> c = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), 0.3)
        >>> rel = rolljax.relative_curvature(surfaces.plane(), surfaces.sphere(2.0), c)  # S_A = 0, S_B = I / r
        >>> [[round(float(x), 4) + 0.0 for x in row] for row in rel.matrix], round(float(rel.rcond), 4)
        ([[0.5, 0.0], [0.0, 0.5]], 1.0)
    """
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    if isinstance(contact_point, AmbientContact):
        c = _as_ambient_contact(contact_point, fixed_surface, moving_surface, "contact_point")
        xa, xb = c.point_fixed, c.point_moving
    else:
        _check_charts(fixed_surface, moving_surface, "contact_point")
        c = _as_contact_point(contact_point, "contact_point")
        xa, xb = c.uv_fixed, c.uv_moving
    rel, ga, gb = _checks.call_cached(_relative_jit, (0, 1, 2, 3), fixed_surface, moving_surface, oa, ob, c)
    _check_regular(fixed_surface, ga, xa, "fixed_surface")
    _check_regular(moving_surface, gb, xb, "moving_surface")
    return rel


# One dispatch for an eager call instead of op-by-op evaluation of the second derivatives.
@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3))
def _relative_jit(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int,
                  contact_point: ContactPoint | AmbientContact) -> tuple[RelativeCurvature, _Local, _Local]:
    c = contact_point
    if isinstance(c, AmbientContact):
        ga = _local(fixed_surface, c.point_fixed, oa, "fixed_surface")
        gb = _local(moving_surface, c.point_moving, ob, "moving_surface")
        q = _frame_rotation(ga, gb, c.rotation)
    else:
        ga = _local(fixed_surface, c.uv_fixed, oa, "fixed_surface")
        gb = _local(moving_surface, c.uv_moving, ob, "moving_surface")
        q = _rot2(c.angle)
    return _relative_q(ga, gb, q), ga, gb


@renamed_keyword("contact", "contact_point", "rolljax.contact_pose")
def contact_pose(fixed_surface: Surface, moving_surface: Surface, contact_point: ContactPoint | AmbientContact, *,
                 fixed_orientation: int = 1, moving_orientation: int = -1) -> tuple[Array, Array]:
    r"""B's pose at a contact: ``x_A = rotation @ x_B + translation``.

    :math:`R = F_A R_z(\psi) F_B^\top` and :math:`T = S_A(uv_A) - R\,S_B(uv_B)`, with
    :math:`F` the contact frame (columns :math:`S_u/|S_u|`, :math:`n\times S_u/|S_u|`,
    :math:`n`).  The contact points and normals coincide, and B's reference
    direction is A's turned by :math:`\psi` about the normal.

    Args:
        fixed_surface, moving_surface: charts ``surface(uv) -> (3,)`` or :class:`~rolljax.ImplicitSurface`,
            A in A's and B in B's coordinates.
        contact_point: where the surfaces touch: a :class:`ContactPoint` (charts), or an
            :class:`AmbientContact` (either kind; its rotation is returned as given and the
            translation is ``p_A - R p_B``).
        fixed_orientation, moving_orientation: the normals' signs (see :func:`roll_forward`).

    Returns:
        ``(rotation (3, 3), translation (3,))``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> c = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), 0.3)  # B's point (1, 0, 0)
        >>> rotation, translation = rolljax.contact_pose(surfaces.plane(), surfaces.sphere(1.0), c)
        >>> [round(float(x), 4) + 0.0 for x in translation]  # the ball's centre sits 1 above the contact, any angle
        [0.0, 0.0, 1.0]
    """
    if isinstance(contact_point, AmbientContact):
        oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
        c, ga, gb = _ambient_geometry(fixed_surface, moving_surface, contact_point, oa, ob)
        return c.rotation, ga.point - c.rotation @ gb.point
    c, ga, gb = _geometry(fixed_surface, moving_surface, contact_point, fixed_orientation, moving_orientation)
    return _pose(ga, gb, c.angle)


def contact_angle(fixed_surface: Surface, moving_surface: Surface, uv_fixed: Array, uv_moving: Array,
                  rotation: Array, *, fixed_orientation: int = 1, moving_orientation: int = -1) -> Array:
    r"""The relative angle :math:`\psi` of a pose: the inverse of :func:`contact_pose` in the angle.

    :math:`\psi = \operatorname{atan2}(\langle R t_1^B, t_2^A\rangle, \langle R t_1^B, t_1^A\rangle)`,
    in :math:`(-\pi, \pi]`.  Use it to start :func:`roll_forward` from the pose
    of a :class:`rolljax.Contact` (:func:`rolljax.moving_pose`).  The rotation
    should map B's normal onto A's (not checked; otherwise this is the angle
    of the projection).

    Args:
        fixed_surface, moving_surface: ``surface(uv) -> (3,)``, A in A's and B in B's coordinates.
        uv_fixed: ``(2,)``, the contact's parameters on A.
        uv_moving: ``(2,)``, the contact's parameters on B.
        rotation: ``(3, 3)``, B's orientation, ``x_A = rotation @ x_B + translation``.
        fixed_orientation, moving_orientation: the normals' signs (see :func:`roll_forward`).

    Returns:
        ``()``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> R = jnp.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])  # x -> -z, y -> x, z -> -y
        >>> # at B's point (1, 0, 0): normal -x -> +z (A's), reference direction S_u/|S_u| = -z -> +y = A's t2
        >>> round(float(rolljax.contact_angle(surfaces.plane(), surfaces.sphere(1.0), jnp.zeros(2),
        ...                                   jnp.array([jnp.pi / 2, 0.0]), R)), 4)  # psi = pi / 2
        1.5708
    """
    rotation = _checks.check_array_shape(rotation, "rotation", (3, 3))
    uv_fixed = _checks.check_array_shape(uv_fixed, "uv_fixed", (coordinate_size(fixed_surface),))
    uv_moving = _checks.check_array_shape(uv_moving, "uv_moving", (coordinate_size(moving_surface),))
    point = ContactPoint(uv_fixed, uv_moving, jnp.zeros((), rotation.dtype))
    _, ga, gb = _geometry(fixed_surface, moving_surface, point, fixed_orientation, moving_orientation)
    w = rotation @ gb.frame[:, 0]
    return jnp.arctan2(dot(w, ga.frame[:, 1]), dot(w, ga.frame[:, 0]))
