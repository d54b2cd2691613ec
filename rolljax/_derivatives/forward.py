r"""Time derivatives of the forward drives to any order: B driven by :math:`\omega(t)` and a slip.

:func:`forward_derivatives` is to :func:`rolljax.roll_forward` what
:func:`rolljax.motion_derivatives` is to :func:`rolljax.roll`: along the motion from
``contact0`` at :math:`t = 0` under a given angular velocity :math:`\omega(t)` and, where set,
a slip velocity :math:`s(t)`, it returns the value and the first ``order`` time derivatives at
:math:`t = 0` of the drive's state, of the contact point on each body, of the common normal, of
B's rotation and translation, and of :math:`\omega` in A's coordinates.
:func:`forward_point_derivatives` gives those of a point fixed in B.  The rates are the
contact equations of ``docs/forward.md`` (the same functions :func:`rolljax.roll_forward`
integrates):

.. math::
    (S_B - S_A)\,v = \omega\times n + S_B\,s,\qquad
    \dot p_A = v,\qquad R\,\dot p_B = v - s,\qquad \dot R = [\omega]_\times R,

in the chart form with the state ``(uv_fixed, uv_moving, psi)`` and
:math:`\dot\psi = \omega_z + \kappa_B - \kappa_A`, in the chart-free form with the state
``(coordinates_fixed, coordinates_moving, R)``.  Their derivatives are the higher-order contact
kinematics: at order 2 the contact accelerations of Sarkar, Kumar and Yun (1996) and Woodruff
and Lynch (2019), derived in ``docs/forward.md`` ("Second-order contact kinematics").

**Why a function of its own.**  :func:`rolljax.motion_derivatives` takes a
:class:`~rolljax.Contact` of two curves, a state ``[t_A, t_B]`` and a speed; a forward drive
takes two surfaces, a contact, :math:`\omega(t)` and a slip, the arguments of
:func:`rolljax.roll_forward`, in its order.  A dispatch on the first argument's type would
give one name two unrelated signatures, whose positional arguments mean different things, and
a chart surface (a plain callable) cannot be told apart from other callables by type alone.
So each drive has its derivative function with its integrator's signature, and the results
share the convention: a leading axis of length ``order + 1``, entry ``k`` the ``k``-th
derivative.

**Methods.**  ``"taylor"`` (default): the state is flattened to one array and
:func:`rolljax._taylor_engine.ode_series` expands the solution of the state ODE and the outputs
together, one Taylor coefficient per pass of a single ``fori_loop`` (straight-line code up to
order 2), as for :func:`rolljax.motion_derivatives`: compile time does not depend on
``order``.  ``"jacfwd"``: the reference, nested forward mode (``jax.jvp`` in time, as
``jax.jacfwd`` of a scalar) of the rates along the Taylor polynomial of the state known so far,
one order at a time, then of the outputs along the state's full polynomial; its cost and
compile time grow exponentially with ``order``.
"""

from __future__ import annotations

import functools
import operator
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._contact.point import (
    AmbientContact,
    ContactPoint,
    Surface,
    _as_contact_point,
    _check_surfaces,
    _pose,
)
from .._drives.ambient import _align, _as_start, _raise_at_start, _start_values, ambient_rates
from .._drives.common import OMEGA_COORDINATES, time_function
from .._drives.forward import Omega, _as_rhs, _forward_rates
from .._drives.forward import _raise_at_start as _raise_at_chart_start
from .._drives.forward import _start as _chart_start
from .._geometry.surface import is_implicit, local_geometry, project, unit_normal
from .._taylor_engine import ode_series
from .along_curves import _UNROLL_MAX_ORDER, _all_derivatives, _check_order, _stack, _to_derivatives

Array = jax.Array

METHODS = ("taylor", "jacfwd")


class ForwardDerivatives(NamedTuple):
    """Value and time derivatives at ``t = 0`` along a forward drive; axis 0 is the order ``k``.

    Entry ``k`` of every field is :math:`d^k/dt^k` at ``t = 0`` (entry 0 the value), all in the
    dtype of ``contact0``; under ``jax.vmap`` every field gains the batch axes in front.

    Attributes:
        state: ``(order + 1, m)``, the drive's state, flattened.  Chart form (a
            :class:`~rolljax.ContactPoint`): ``[uv_fixed (2), uv_moving (2), angle]``, ``m = 5``.
            Chart-free form: ``[coordinates_fixed, coordinates_moving, rotation row by row (9)]``, the
            coordinates being ``uv`` (2) on a chart and the point (3) on an
            :class:`~rolljax.ImplicitSurface`.
        point_fixed: ``(order + 1, 3)``, the contact point on A, in A's coordinates: ``point_fixed[1]``
            is the contact velocity ``v``, ``point_fixed[2]`` its acceleration.
        point_moving: ``(order + 1, 3)``, the contact point on B, in B's coordinates.
        normal: ``(order + 1, 3)``, the common unit normal (out of A, into B), in A's coordinates.
        rotation: ``(order + 1, 3, 3)``, B's orientation, ``x_A = rotation @ x_B + translation``.
        translation: ``(order + 1, 3)``.
        omega: ``(order + 1, 3)``, B's angular velocity relative to A, in A's coordinates
            (``d rotation/dt = [omega]_x rotation``): the input's derivatives, carried into A's
            coordinates along the motion when it is given in contact coordinates.
    """

    state: Array
    point_fixed: Array
    point_moving: Array
    normal: Array
    rotation: Array
    translation: Array
    omega: Array


# ----------------------------------------------------------------------------- the drives' rates


class _Drive(NamedTuple):
    fn: Callable[[Array, Array], tuple[Array, tuple]]  # (t, y) -> (dy/dt, outputs)
    y0: Array


def _chart_drive(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int, omega: Callable,
                 slip: Callable, in_fixed: bool, c0: ContactPoint) -> _Drive:
    """The chart form: the rates of :func:`rolljax.roll_forward` for ``y = [uv_A, uv_B, psi]``."""

    def fn(t: Array, y: Array) -> tuple[Array, tuple]:
        ga = local_geometry(fixed_surface, y[0:2], oa, "fixed_surface")
        gb = local_geometry(moving_surface, y[2:4], ob, "moving_surface")
        w = omega(t)
        slip_frame = ga.frame[:, :2].T @ slip(t)
        rates = _forward_rates(ga, gb, y[4], ga.frame.T @ w if in_fixed else w, slip_frame)
        rotation, translation = _pose(ga, gb, y[4])
        return _as_rhs(rates, True), (ga.point, gb.point, ga.frame[:, 2], rotation, translation, rates.omega)

    return _Drive(fn, jnp.concatenate([c0.uv_fixed, c0.uv_moving, c0.angle[None]]))


def _ambient_drive(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int, omega: Callable,
                   slip: Callable, in_fixed: bool, c0: AmbientContact) -> _Drive:
    """The chart-free form: the rates of :func:`rolljax.roll_forward` for ``y = [x_A, x_B, R]``.

    The start is put on its constraints first, as the integrator does (the points on their level
    sets, ``R`` on SO(3) and aligned with the normals).
    """
    # the correction the integrator applies after every step
    xa0 = project(fixed_surface, c0.point_fixed, "fixed_surface")
    xb0 = project(moving_surface, c0.point_moving, "moving_surface")
    r0 = _align(c0.rotation, unit_normal(moving_surface, xb0, ob, "moving_surface"),
                unit_normal(fixed_surface, xa0, oa, "fixed_surface"))
    ka, kb = xa0.shape[0], xb0.shape[0]

    def fn(t: Array, y: Array) -> tuple[Array, tuple]:
        xa, xb, rotation = y[:ka], y[ka:ka + kb], y[ka + kb:].reshape(3, 3)
        ga = local_geometry(fixed_surface, xa, oa, "fixed_surface")
        gb = local_geometry(moving_surface, xb, ob, "moving_surface")
        w = omega(t)
        out = ambient_rates(ga, gb, rotation, w if in_fixed else ga.frame @ w, slip(t))
        rate = jnp.concatenate([out.rates[0], out.rates[1], out.rates[2].reshape(9)])  # R' = [omega]_x R
        translation = ga.point - rotation @ gb.point
        return rate, (ga.point, gb.point, ga.frame[:, 2], rotation, translation, out.omega)

    return _Drive(fn, jnp.concatenate([xa0, xb0, r0.reshape(9)]))


# ----------------------------------------------------------------------------- the two methods


def _taylor(drive: _Drive, order: int) -> tuple[Array, tuple]:
    t0 = jnp.zeros((), drive.y0.dtype)
    y, outputs = ode_series(drive.fn, t0, drive.y0, order + 1, unroll=order <= _UNROLL_MAX_ORDER)
    return _to_derivatives(y), tuple(_to_derivatives(c) for c in outputs)


def _jacfwd(drive: _Drive, order: int) -> tuple[Array, tuple]:
    r"""Nested forward mode along the state's Taylor polynomial.

    With :math:`p_k(t) = \sum_{j \le k} y^{(j)}(0)\,t^j/j!`, the solution and :math:`p_k` agree to
    order ``k``, so :math:`y^{(k+1)}(0) = d^k/dt^k\, f(t, p_k(t))` at 0, by ``k`` nested ``jax.jvp`` in
    the scalar ``t``; then the outputs along :math:`p_n` likewise.  (The Lie derivatives of the vector
    field by nested ``jvp`` in ``(t, y)`` compute the same, with a program that grows faster with the
    order, as each level also differentiates the field it is taken along.)
    """
    y0 = drive.y0
    dtype = y0.dtype
    fact = np.array([float(np.prod(np.arange(1, k + 1))) for k in range(order + 1)], dtype=np.dtype(dtype))

    def polynomial(coefficients: tuple) -> Callable[[Array], Array]:
        return lambda t: functools.reduce(operator.add, [c * (t**j / fact[j]) for j, c in enumerate(coefficients)])

    t0 = jnp.zeros((), dtype)
    ys = [y0]
    for k in range(order):
        along = polynomial(tuple(ys))
        ys.append(_all_derivatives(lambda t, p=along: drive.fn(t, p(t))[0], k)(t0)[-1])
    along = polynomial(tuple(ys))
    levels = _all_derivatives(lambda t: drive.fn(t, along(t))[1], order)(t0)
    return jnp.stack(ys), _stack(levels)


# Jitted with the surfaces, the omega and slip functions, the orientations, the form, the order and
# the method static: an eager call compiles once per such set and is cached; new starts and
# constant omegas or slips are traced.  Under an outer jit or vmap it is inlined.
@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5, 6, 7, 8, 9))
def _derivatives(fixed_surface: Surface, moving_surface: Surface, omega_fn: Callable | None,
                 slip_fn: Callable | None, oa: int, ob: int, in_fixed: bool, chart_form: bool, order: int,
                 method: str, c0: ContactPoint | AmbientContact, omega_value: Array,
                 slip_value: Array) -> tuple[ForwardDerivatives, tuple]:
    """The derivatives, and what the eager start checks read (computed here: one program per first call)."""
    omega = time_function(omega_fn if omega_fn is not None else omega_value, "omega", (3,))
    slip = time_function(slip_fn if slip_fn is not None else slip_value, "slip", (3,))
    if isinstance(c0, ContactPoint):  # exactly when chart_form
        drive = _chart_drive(fixed_surface, moving_surface, oa, ob, omega, slip, in_fixed, c0)
        ga = local_geometry(fixed_surface, c0.uv_fixed, oa, "fixed_surface")
        gb = local_geometry(moving_surface, c0.uv_moving, ob, "moving_surface")
        start = _chart_start(ga, gb, c0.angle)
    else:
        drive = _ambient_drive(fixed_surface, moving_surface, oa, ob, omega, slip, in_fixed, c0)
        start = _start_values(fixed_surface, moving_surface, oa, ob, c0)
    state, outputs = (_taylor if method == "taylor" else _jacfwd)(drive, order)
    return ForwardDerivatives(state, *outputs), start


def _check_method(method: Any) -> str:
    if method not in METHODS:
        raise ValueError(f"`method` must be one of {', '.join(map(repr, METHODS))}, got {method!r}.")
    return method


# ----------------------------------------------------------------------------- public API


def forward_derivatives(fixed_surface: Surface, moving_surface: Surface, contact0: ContactPoint | AmbientContact,
                        omega: Omega, order: int, *, slip: Omega | None = None, fixed_orientation: int = 1,
                        moving_orientation: int = -1, omega_coordinates: str = "fixed",
                        method: str = "taylor") -> ForwardDerivatives:
    r"""Value and first ``order`` time derivatives at ``t = 0`` of a forward drive (B driven by omega).

    Along the motion of :func:`rolljax.roll_forward` from ``contact0`` (same arguments, same
    equations, derived in ``docs/forward.md``): the contact velocity solves
    :math:`(S_B - S_A)\,v = \omega\times n + S_B\,s`, B's contact moves with
    :math:`R^\top(v - s)`, :math:`\dot R = [\omega]_\times R` and :math:`T = p_A - R\,p_B`.
    Entry 1 of ``point_fixed`` is :math:`v`; entry 2 the contact acceleration, the solution of
    the second-order contact equations (Woodruff and Lynch 2019; ``docs/forward.md``)

    .. math::
        (S_B - S_A)\,a_t = P(\dot\omega\times n) + \omega_n\omega_t - 2\omega_n\,n\times S_B w
        + \omega_n S_B(n\times w) + S_B P\dot s + (\nabla_v S_A)v - (\nabla_w S_B)w,

    with :math:`w = v - s`, :math:`P` the projection on the tangent plane and
    :math:`a\cdot n = \langle S_A v, v\rangle`; and so on to any order.  A chart form
    (:class:`~rolljax.ContactPoint`, two charts) and the chart-free form
    (:class:`~rolljax.AmbientContact`, or an :class:`~rolljax.ImplicitSurface` body) are
    chosen as by :func:`rolljax.roll_forward`.

    Args:
        fixed_surface: A, a chart ``surface(uv) -> (3,)`` or an :class:`~rolljax.ImplicitSurface`,
            in A's coordinates; normal out of A (``fixed_orientation``).
        moving_surface: B, in B's coordinates; normal into B (``moving_orientation``).
        contact0: the contact at ``t = 0``: a :class:`~rolljax.ContactPoint` (two charts) or an
            :class:`~rolljax.AmbientContact` (either kind; its points are projected on their level
            sets and its rotation aligned with the normals first, as :func:`rolljax.roll_forward`
            does).
        omega: B's angular velocity relative to A, ``omega(t) -> (3,)`` or a constant ``(3,)``; its
            derivatives at 0 enter exactly.  Read as set by ``omega_coordinates``.
        order: the highest derivative, a static Python int ``>= 0``.
        slip: the slip velocity of B's material point at the contact relative to A (A's
            coordinates; only its tangential part enters), ``slip(t) -> (3,)`` or a constant;
            ``None`` (default): rolling without slip.
        fixed_orientation, moving_orientation: the normals' signs, as for :func:`rolljax.roll_forward`.
        omega_coordinates: ``"fixed"`` (default: A's coordinates) or ``"contact"`` (components along
            A's contact frame at the current contact, as for :func:`rolljax.roll_forward`).
        method: ``"taylor"`` (default; Taylor mode, compile time independent of ``order``) or
            ``"jacfwd"`` (nested forward mode, the reference; exponential in ``order``).

    Returns:
        :class:`ForwardDerivatives` ``(state, point_fixed, point_moving, normal, rotation,
        translation, omega)``, each with a leading axis of length ``order + 1``.  ``jax.jit``,
        ``jax.vmap`` (over ``contact0`` or parameters of ``omega``), ``jax.grad`` and
        ``jax.jacfwd`` apply; compiled once per (surfaces, ``omega``/``slip`` functions,
        orientations, ``order``, ``method``).

    Raises:
        ValueError: on wrong shapes or options; in eager calls also when the relative curvature
            is singular at the start, when ``contact0`` is off its surfaces or its rotation does not
            make the normals coincide, and when the result is not finite.
        TypeError: when ``contact0`` is a :class:`~rolljax.ContactPoint` and a body is an
            :class:`~rolljax.ImplicitSurface`.
        NotImplementedError: when a function on the derivative path uses a primitive Taylor mode
            has no rule for (the message names it; ``method="jacfwd"`` then).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2)
        >>> omega = lambda t: jnp.array([0.0, 1.0 + t, 0.0])     # spun up about +y
        >>> d = rolljax.forward_derivatives(surfaces.plane(), surfaces.sphere(1.0), c0, omega, order=2)
        >>> [round(float(x), 6) + 0.0 for x in d.point_fixed[1]]  # v = r omega x n
        [1.0, 0.0, 0.0]
        >>> [round(float(x), 6) + 0.0 for x in d.point_fixed[2]]  # a = r omega' x n
        [1.0, 0.0, 0.0]
    """
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    if omega_coordinates not in OMEGA_COORDINATES:
        raise ValueError(f"`omega_coordinates` must be one of {OMEGA_COORDINATES}, got {omega_coordinates!r}.")
    order = _check_order(order)
    method = _check_method(method)
    chart_form = not (isinstance(contact0, AmbientContact) or is_implicit(fixed_surface)
                      or is_implicit(moving_surface))
    if chart_form:
        c0 = _as_contact_point(contact0)
        dtype = c0.angle.dtype
    else:
        c0 = _as_start(fixed_surface, moving_surface, contact0, oa, ob)  # shapes; values below
        dtype = c0.rotation.dtype
    omega_fn, omega_value = _checks.split_time_function(omega, "omega", (3,), dtype)
    slip_fn, slip_value = _checks.split_time_function(np.zeros(3) if slip is None else slip, "slip", (3,), dtype)
    result, start = _checks.call_cached(_derivatives, tuple(range(10)), fixed_surface, moving_surface, omega_fn,
                                        slip_fn, oa, ob, omega_coordinates == "fixed", chart_form, order, method, c0,
                                        omega_value, slip_value)
    # the start's checks, computed in the same program, raised from NumPy (eager calls only)
    if isinstance(c0, ContactPoint):
        _raise_at_chart_start(start, c0.uv_fixed, c0.uv_moving, forward=True)
    else:
        _raise_at_start(fixed_surface, moving_surface, c0, start, forward=True)
    if _checks.is_concrete(result) and not all(np.all(np.isfinite(np.asarray(x))) for x in result):
        raise ValueError(
            "the derivatives of the forward drive at `contact0` are not finite: omega(t) or slip(t) is not finite or "
            f"not differentiable to order {order} at t = 0, or a surface is not differentiable "
            f"{order + 2} times there (the rates need its second derivatives)."
        )
    return result


def forward_point_derivatives(fixed_surface: Surface, moving_surface: Surface,
                              contact0: ContactPoint | AmbientContact, omega: Omega, point: Array, order: int, *,
                              slip: Omega | None = None, fixed_orientation: int = 1, moving_orientation: int = -1,
                              omega_coordinates: str = "fixed", method: str = "taylor") -> Array:
    r"""Value and first ``order`` time derivatives of a point fixed in B under a forward drive, in A's coordinates.

    The point is :math:`x_A(t) = R(t)\,x_B + T(t)`, so :math:`x_A^{(k)} = R^{(k)}x_B + T^{(k)}` with
    the derivatives of :func:`forward_derivatives` (whose arguments these are, with ``point``
    before ``order`` as in :func:`rolljax.point_derivatives`).  Entry 1 is the velocity
    :math:`\omega\times(x_A - p_A) + s` (B's material velocity at the contact is the slip), entry 2
    the acceleration, and so on.

    Args:
        fixed_surface: A, a chart or an :class:`~rolljax.ImplicitSurface`.
        moving_surface: B, a chart or an :class:`~rolljax.ImplicitSurface`.
        contact0: a :class:`~rolljax.ContactPoint` or an :class:`~rolljax.AmbientContact`.
        omega: B's angular velocity, ``omega(t) -> (3,)`` or a constant.
        point: ``(3,)``, the point in **B's** coordinates.
        order: the highest derivative, a static Python int ``>= 0``.
        slip: the slip velocity, as for :func:`forward_derivatives` (default ``None``: no slip).
        fixed_orientation, moving_orientation: the normals' signs.
        omega_coordinates: ``"fixed"`` or ``"contact"``, as for :func:`forward_derivatives`.
        method: ``"taylor"`` or ``"jacfwd"``.

    Returns:
        ``(order + 1, 3)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2)
        >>> x = rolljax.forward_point_derivatives(surfaces.plane(), surfaces.sphere(1.0), c0,
        ...                                       jnp.array([0.0, 2.0, 0.0]), jnp.zeros(3), order=2)
        >>> [round(float(v), 6) + 0.0 for v in x[0]], [round(float(v), 6) + 0.0 for v in x[1]]  # centre, r omega x e_z
        ([0.0, 0.0, 1.0], [2.0, 0.0, 0.0])
    """
    point = _checks.check_array_shape(point, "point", (3,))
    d = forward_derivatives(fixed_surface, moving_surface, contact0, omega, order, slip=slip,
                            fixed_orientation=fixed_orientation, moving_orientation=moving_orientation,
                            omega_coordinates=omega_coordinates, method=method)
    return jnp.einsum("kij,j->ki", d.rotation, point.astype(d.rotation.dtype)) + d.translation

