r"""Two surfaces in point contact: the contact state, B's pose, and the relative curvature.

The geometry shared by the forward problem (:mod:`rolljax._forward`) and by the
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
velocity, :math:`(S_B - S_A)\,v = \omega\times n` (see :mod:`rolljax._forward`); it is
singular for a line or patch contact (a cylinder or cone on a plane, a ball in a
cup of its own radius).
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from . import _checks
from ._vector import cross, dot, norm, unit

Array = jax.Array
Surface = Callable[[Array], Array]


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


# ----------------------------------------------------------------------------- local geometry


class _Local(NamedTuple):
    """First- and second-order geometry of a surface at one parameter point."""

    point: Array  # (3,)
    jac: Array  # (3, 2), [S_u, S_v]
    frame: Array  # (3, 3), columns t1, t2, n
    coords: Array  # (2, 2), column i = uv-coordinates of t_i
    shape: Array  # (2, 2), shape operator in (t1, t2): kn(w) = <S w, w>
    connection: Array  # (2,), turning rate of t1 about n = connection . d uv/dt
    regular: Array  # bool, False where S_u x S_v degenerates


def _local(surface: Surface, uv: Array, orientation: int, name: str) -> _Local:
    r"""The contact frame, shape operator and connection of ``surface`` at ``uv``.

    With :math:`E, F, G` the first and :math:`L, M, N` the second fundamental form,
    :math:`t_1 = S_u/\sqrt E` and :math:`t_2 = n \times t_1 = x S_u + y S_v`, where
    :math:`(x, y) = (t_2\cdot S_v)(-F, E)/(EG - F^2)`.  In the basis :math:`(t_1, t_2)`
    the shape operator is :math:`[[L/E, (xL + yM)/\sqrt E], [\cdot, x^2L + 2xyM + y^2N]]`
    and :math:`t_1` turns about :math:`n` at the rate
    :math:`(S_{uu}\cdot t_2\,\dot u + S_{uv}\cdot t_2\,\dot v)/\sqrt E`.  Written with
    3-vector dot products only (no small matmuls): it compiles about twice as fast.
    """

    def point(x: Array) -> Array:
        return _checks.check_output_shape(surface(x), (3,), name)

    eu = jnp.array([1.0, 0.0], uv.dtype)
    ev = jnp.array([0.0, 1.0], uv.dtype)

    def partial(direction: Array) -> Callable[[Array], tuple[Array, Array]]:
        return lambda x: jax.jvp(point, (x,), (direction,))

    (p, su), (_, suu) = jax.jvp(partial(eu), (uv,), (eu,))
    (_, sv), (_, svv) = jax.jvp(partial(ev), (uv,), (ev,))
    _, (_, suv) = jax.jvp(partial(eu), (uv,), (ev,))
    cr = cross(su, sv)
    # same criterion as rolljax.surface_normal: |S_u x S_v| <= eps |S_u| |S_v|
    singular = norm(cr) <= _checks.machine_eps(cr.dtype) * norm(su) * norm(sv)
    n = orientation * unit(cr, singular)
    t1 = unit(su, singular)
    t2 = cross(n, t1)
    root_e = jnp.where(singular, 1.0, norm(su))
    e, f, g = dot(su, su), dot(su, sv), dot(sv, sv)
    scale = dot(sv, t2) / jnp.where(singular, 1.0, e * g - f * f)
    x, y = -f * scale, e * scale
    ll, mm, nn = dot(suu, n), dot(suv, n), dot(svv, n)
    a = ll / (root_e * root_e)
    b = (x * ll + y * mm) / root_e
    c = x * x * ll + 2.0 * x * y * mm + y * y * nn
    shape = jnp.stack([jnp.stack([a, b]), jnp.stack([b, c])])
    coords = jnp.stack([jnp.stack([1.0 / root_e, x]), jnp.stack([jnp.zeros_like(x), y])])
    connection = jnp.stack([dot(suu, t2), dot(suv, t2)]) / root_e
    frame = jnp.stack([t1, t2, n], axis=-1)
    return _Local(p, jnp.stack([su, sv], axis=-1), frame, coords, shape, connection, ~singular)


def _rot2(angle: Array) -> Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    return jnp.stack([jnp.stack([c, -s]), jnp.stack([s, c])])


def _pose(ga: _Local, gb: _Local, angle: Array) -> tuple[Array, Array]:
    c, s = jnp.cos(angle), jnp.sin(angle)
    z, o = jnp.zeros_like(c), jnp.ones_like(c)
    rz = jnp.stack([jnp.stack([c, -s, z]), jnp.stack([s, c, z]), jnp.stack([z, z, o])])
    rotation = ga.frame @ rz @ gb.frame.T
    return rotation, ga.point - rotation @ gb.point


def _dot2(a: Array, b: Array) -> Array:
    """Dot product of 2-vectors (``rolljax._vector.dot`` is for 3-vectors only)."""
    return a[0] * b[0] + a[1] * b[1]


def _sym_eigs(m: Array) -> tuple[Array, Array]:
    """Eigenvalues (mean - d, mean + d) of a symmetric 2x2 matrix, with a safe square root."""
    mean = 0.5 * (m[0, 0] + m[1, 1])
    sq = (0.5 * (m[0, 0] - m[1, 1])) ** 2 + (0.5 * (m[0, 1] + m[1, 0])) ** 2
    zero = sq == 0
    d = jnp.where(zero, 0.0, jnp.sqrt(jnp.where(zero, 1.0, sq)))
    return mean - d, mean + d


def _relative(ga: _Local, gb: _Local, angle: Array) -> RelativeCurvature:
    q = _rot2(angle)
    moving = q @ gb.shape @ q.T
    k = moving - ga.shape
    lo, hi = _sym_eigs(k)
    smallest = jnp.minimum(jnp.abs(lo), jnp.abs(hi))
    scale = sum(jnp.maximum(jnp.abs(a), jnp.abs(b)) for a, b in (_sym_eigs(ga.shape), _sym_eigs(moving)))
    rcond = jnp.where(scale > 0, smallest / jnp.where(scale > 0, scale, 1.0), 0.0)
    return RelativeCurvature(k, ga.shape, moving, rcond)


def _is_singular(rel: RelativeCurvature) -> Array:
    return rel.rcond <= _checks.epsilon(rel.rcond.dtype)


def _check_surfaces(fixed_surface: Surface, moving_surface: Surface, fixed_orientation: int,
                    moving_orientation: int) -> tuple[int, int]:
    _checks.check_callable(fixed_surface, "fixed_surface")
    _checks.check_callable(moving_surface, "moving_surface")
    orientations = []
    for value, name in ((fixed_orientation, "fixed_orientation"), (moving_orientation, "moving_orientation")):
        if isinstance(value, bool) or value not in (1, -1):
            raise ValueError(f"`{name}` must be +1 or -1, got {value!r}.")
        orientations.append(int(value))
    return orientations[0], orientations[1]


def _as_contact_point(contact: ContactPoint, name: str = "contact0") -> ContactPoint:
    if not isinstance(contact, tuple) or len(contact) != 3:
        raise TypeError(
            f"`{name}` must be a rolljax.ContactPoint(uv_fixed, uv_moving, angle), got {type(contact).__name__}."
        )
    uv_a = _checks.check_array_shape(contact[0], f"{name}.uv_fixed", (2,))
    uv_b = _checks.check_array_shape(contact[1], f"{name}.uv_moving", (2,))
    angle = _checks.as_float_scalar(contact[2], f"{name}.angle")
    dtype = jnp.result_type(uv_a, uv_b, angle)
    return ContactPoint(uv_a.astype(dtype), uv_b.astype(dtype), angle.astype(dtype))


def _chart_message(name: str, uv: Array) -> str:
    return (
        f"`{name}` is singular at uv = {np.asarray(uv)}: S_u x S_v vanishes (a singular point of the "
        "parameterization, such as the pole of a sphere's latitude-longitude chart), so its normal and "
        "contact frame are undefined. Reparameterize the surface or move the contact."
    )


def _singular_message(rel: RelativeCurvature, where: str) -> str:
    lo, hi = (float(x) for x in _sym_eigs(np.asarray(rel.matrix)))
    fa = [float(x) for x in _sym_eigs(np.asarray(rel.fixed))]
    fb = [float(x) for x in _sym_eigs(np.asarray(rel.moving))]
    return (
        f"the relative curvature S_B - S_A is singular {where} (eigenvalues {lo:.3g} and {hi:.3g}; "
        f"principal curvatures of A {fa[0]:.3g}, {fa[1]:.3g} and of B {fb[0]:.3g}, {fb[1]:.3g}; "
        f"rcond = {float(rel.rcond):.3g}), so the angular velocity does not determine the rolling: "
        "the contact is a line (a cylinder or cone on a plane) or a patch (a ball in a cup of the same "
        "radius). Prescribe the path on A with rolljax.roll_along instead."
    )


def _geometry(fixed_surface: Surface, moving_surface: Surface, contact: ContactPoint, fixed_orientation: int,
              moving_orientation: int) -> tuple[ContactPoint, _Local, _Local]:
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    c = _as_contact_point(contact, "contact")
    ga = _local(fixed_surface, c.uv_fixed, oa, "fixed_surface")
    gb = _local(moving_surface, c.uv_moving, ob, "moving_surface")
    if _checks.is_concrete(ga.regular, gb.regular):
        for g, uv, name in ((ga, c.uv_fixed, "fixed_surface"), (gb, c.uv_moving, "moving_surface")):
            if not bool(g.regular):
                raise ValueError(_chart_message(name, uv))
    return c, ga, gb


def relative_curvature(fixed_surface: Surface, moving_surface: Surface, contact: ContactPoint, *,
                       fixed_orientation: int = 1, moving_orientation: int = -1) -> RelativeCurvature:
    r"""The relative curvature form :math:`S_B - S_A` at a contact, in A's contact frame.

    In the direction of a unit tangent :math:`e_1` it gives the induced normal
    curvature and geodesic torsion of eq. (11):
    :math:`\langle (S_B - S_A)e_1, e_1\rangle = k_n^*` and
    :math:`\langle (S_B - S_A)e_1, e_2\rangle = \tau_g^*`.  :func:`roll_forward`
    needs it invertible; ``rcond`` measures how far it is from singular and
    can be checked under ``jit``.

    Args:
        fixed_surface, moving_surface: ``surface(uv) -> (3,)``.
        contact: a :class:`ContactPoint`.
        fixed_orientation, moving_orientation: the normals' signs (see :func:`roll_forward`).

    Returns:
        :class:`RelativeCurvature`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> c = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), 0.3)
        >>> rel = rolljax.relative_curvature(surfaces.plane(), surfaces.sphere(2.0), c)  # S_A = 0, S_B = I / r
        >>> [[round(float(x), 4) + 0.0 for x in row] for row in rel.matrix], round(float(rel.rcond), 4)
        ([[0.5, 0.0], [0.0, 0.5]], 1.0)
    """
    c, ga, gb = _geometry(fixed_surface, moving_surface, contact, fixed_orientation, moving_orientation)
    return _relative(ga, gb, c.angle)


def contact_pose(fixed_surface: Surface, moving_surface: Surface, contact: ContactPoint, *,
                 fixed_orientation: int = 1, moving_orientation: int = -1) -> tuple[Array, Array]:
    r"""B's pose at a contact: ``x_A = rotation @ x_B + translation``.

    :math:`R = F_A R_z(\psi) F_B^\top` and :math:`T = S_A(uv_A) - R\,S_B(uv_B)`, with
    :math:`F` the contact frame (columns :math:`S_u/|S_u|`, :math:`n\times S_u/|S_u|`,
    :math:`n`).  The contact points and normals coincide, and B's reference
    direction is A's turned by :math:`\psi` about the normal.

    Args:
        fixed_surface, moving_surface: ``surface(uv) -> (3,)``, A in A's and B in B's coordinates.
        contact: a :class:`ContactPoint`.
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
    c, ga, gb = _geometry(fixed_surface, moving_surface, contact, fixed_orientation, moving_orientation)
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
    contact = ContactPoint(uv_fixed, uv_moving, jnp.zeros((), rotation.dtype))
    _, ga, gb = _geometry(fixed_surface, moving_surface, contact, fixed_orientation, moving_orientation)
    w = rotation @ gb.frame[:, 0]
    return jnp.arctan2(dot(w, ga.frame[:, 1]), dot(w, ga.frame[:, 0]))
