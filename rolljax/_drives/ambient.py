r"""The chart-free forward drive: rolling (and sliding) integrated in ambient coordinates.

A chart's contact frame cannot be defined on all of a sphere (every tangent vector field on
it vanishes somewhere), so a state ``(uv_fixed, uv_moving, psi)`` breaks at a pole.  Here
the state is the contact point on A (A's coordinates), the contact point on B (B's
coordinates) and B's rotation :math:`R`; on a chart the points are carried by their
parameters ``uv``, on an :class:`~rolljax.ImplicitSurface` by the points themselves.  The
rates are the contact equations of ``docs/forward.md`` with every quantity in 3-D:

.. math::
    (S_B - S_A)\,v = \omega\times n + S_B\,s,\qquad
    \dot p_A = v,\qquad \dot p_B = R^\top (v - s),\qquad \dot R = [\omega]_\times R,

with :math:`S_A` and :math:`S_B = Q\,S_B^{(B)}Q^\top` the shape operators in any tangent
frame of A (``Q`` = B's tangent frame carried by ``R`` into A's), ``s`` the slip velocity
(zero: rolling without slip) and :math:`T = p_A - R\,p_B`.  After every RK4 step each point
is put back on its surface (Newton steps on ``f``), ``R`` back on SO(3), and ``R`` turned by
the smallest rotation that makes :math:`R\,n_B` equal to :math:`n_A`, so that no error
accumulates off the constraints over any length of roll.  Integrated to a tolerance
(``rtol``/``atol``), every accepted step is put back the same way, and so is every sample.
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._contact.point import (
    AmbientContact,
    ContactPoint,
    RelativeCurvature,
    Surface,
    _as_ambient_contact,
    _chart_message,
    _contact_velocity,
    _frame_rotation,
    _Local,
    _local,
    _relative_q,
    _singular_message,
)
from .._geometry.so3 import hat, rot_z
from .._geometry.surface import coordinate_size, is_implicit, level, project, unit_normal
from .._geometry.vector import cross, dot, norm
from .._integrator.adaptive import control, raise_if_unfinished
from .._integrator.fixed_step import solve
from .._trajectories.types import Motion
from .along_curves import joined, split
from .common import (
    OMEGA_COORDINATES,
    check_steps,
    raise_if_chart_singular,
    regular_samples,
    stage_ok,
    time_function,
)

Array = jax.Array


class _Out(NamedTuple):
    rates: tuple[Array, ...]  # the state's: (x_A, x_B, R) for the forward drive, (x_B, R) along a path
    ga: _Local
    gb: _Local
    omega: Array
    velocity: Array
    slip: Array
    rcond: Array


def ambient_rates(ga: _Local, gb: _Local, rotation: Array, omega: Array, slip: Array) -> _Out:
    """The chart-free rates at one state (module docstring); ``omega`` and ``slip`` in A's coordinates."""
    q = _frame_rotation(ga, gb, rotation)
    rel = _relative_q(ga, gb, q)
    tangent = ga.frame[:, :2]
    slip_frame = tangent.T @ slip
    v = _contact_velocity(rel, ga.frame.T @ omega, slip_frame)
    d_fixed = ga.coords @ v
    d_moving = gb.coords @ (q.T @ (v - slip_frame))
    d_rotation = hat(omega) @ rotation
    return _Out((d_fixed, d_moving, d_rotation), ga, gb, omega, tangent @ v, tangent @ slip_frame, rel.rcond)


def _align(rotation: Array, n_moving: Array, n_fixed: Array) -> Array:
    """Re-orthonormalize ``rotation`` and turn it by the smallest rotation taking ``R n_B`` to ``n_A``.

    Three Newton-Schulz steps ``R <- R (3 I - R^T R) / 2``: each squares the distance from SO(3)
    (about), so a drift of 1e-2 per step is left at rounding and the iteration converges for any
    ``R`` with singular values in ``(0, sqrt 3)``; the aligning rotation is Rodrigues' formula for
    the axis ``m x n``, ``I + [c] + [c]^2 / (1 + m . n)``.
    """
    eye = jnp.eye(3, dtype=rotation.dtype)
    for _ in range(3):
        rotation = 0.5 * rotation @ (3.0 * eye - rotation.T @ rotation)
    m = rotation @ n_moving
    c = cross(m, n_fixed)
    d = dot(m, n_fixed)
    k = hat(c)
    ok = d > -0.5  # a correction of more than 120 degrees is not a drift: leave it for the checks
    turn = eye + k + k @ k / jnp.where(ok, 1.0 + d, 1.0)
    return jnp.where(ok, turn, eye) @ rotation


def ambient_evaluate(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int, in_fixed: bool,
                     y: tuple[Array, Array, Array], w: Array, s: Array) -> _Out:
    """The chart-free forward drive's outputs at the state ``y = (x_A, x_B, R)`` for omega ``w`` and slip ``s``."""
    ga = _local(fixed_surface, y[0], oa, "fixed_surface")
    gb = _local(moving_surface, y[1], ob, "moving_surface")
    return ambient_rates(ga, gb, y[2], w if in_fixed else ga.frame @ w, s)


def path_on_fixed(fixed_surface: Surface, fixed_path: Callable) -> Callable[[Array], Array]:
    """``fixed_path`` checked and put on A (Newton steps on a level set): the contact on A of ``roll_along``."""
    size = coordinate_size(fixed_surface)

    def on_a(t: Array) -> Array:
        x = _checks.check_output_shape(fixed_path(t), (size,), "fixed_path(t)").astype(t.dtype)
        return project(fixed_surface, x, "fixed_surface")

    return on_a


def along_evaluate(fixed_surface: Surface, on_a: Callable, moving_surface: Surface, oa: int, ob: int, t: Array,
                   y: tuple[Array, Array], spin: Array) -> tuple[_Out, Array]:
    """The chart-free ``roll_along``'s outputs at time ``t`` and state ``y = (x_B, R)`` for the spin ``spin``,
    and the rate of A's contact coordinates ``d on_a / dt``."""
    xa, dxa = jax.jvp(on_a, (t,), (jnp.ones_like(t),))
    ga = _local(fixed_surface, xa, oa, "fixed_surface")
    gb = _local(moving_surface, y[0], ob, "moving_surface")
    return along_rates(ga, gb, y[1], ga.jac @ dxa, spin), dxa


def along_put_back(fixed_surface: Surface, on_a: Callable, moving_surface: Surface, oa: int, ob: int, t: Array,
                   y: tuple[Array, Array]) -> tuple[Array, Array]:
    """``(x_B, R)`` back on B's surface, ``R`` turned so that the normals coincide at A's contact ``on_a(t)``."""
    xb = project(moving_surface, y[0], "moving_surface")
    na = unit_normal(fixed_surface, on_a(t), oa, "fixed_surface")
    nb = unit_normal(moving_surface, xb, ob, "moving_surface")
    return xb, _align(y[1], nb, na)


def _projector(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int) -> Callable:
    def put_back(t: Array, y: tuple[Array, Array, Array]) -> tuple[Array, Array, Array]:
        xa = project(fixed_surface, y[0], "fixed_surface")
        xb = project(moving_surface, y[1], "moving_surface")
        na = unit_normal(fixed_surface, xa, oa, "fixed_surface")
        nb = unit_normal(moving_surface, xb, ob, "moving_surface")
        return xa, xb, _align(y[2], nb, na)

    return put_back


class _Start(NamedTuple):
    """What the eager start checks of a chart-free drive read, computed inside the drive's program."""

    regular_fixed: Array  # () bool, A's chart or level set regular at the start
    regular_moving: Array
    level_fixed: Array  # (), f at A's start point on a level set (0 on a chart)
    level_moving: Array
    normal_fixed: Array  # (3,), A's normal out of A
    normal_moving: Array  # (3,), B's normal into B, in B's coordinates
    rel: RelativeCurvature


def _start_values(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int, c0: AmbientContact) -> _Start:
    """:class:`_Start` at the (unprojected) start ``c0``; traceable, so it runs inside the drive's program."""
    ga = _local(fixed_surface, c0.point_fixed, oa, "fixed_surface")
    gb = _local(moving_surface, c0.point_moving, ob, "moving_surface")

    def f(surface: Surface, x: Array, name: str) -> Array:
        return level(surface, name)(x).astype(x.dtype) if is_implicit(surface) else jnp.zeros((), x.dtype)

    return _Start(ga.regular, gb.regular, f(fixed_surface, c0.point_fixed, "fixed_surface"),
                  f(moving_surface, c0.point_moving, "moving_surface"), ga.frame[:, 2], gb.frame[:, 2],
                  _relative_q(ga, gb, _frame_rotation(ga, gb, c0.rotation)))


def _raise_at_start(fixed_surface: Surface, moving_surface: Surface, c0: AmbientContact, start: _Start,
                    forward: bool) -> None:
    """Eager checks of an :class:`AmbientContact` start (tier 2), in NumPy on :func:`_start_values`' output:
    regular charts or level sets, the points on their surfaces, a rotation that makes the normals
    coincide, and (``forward``) an invertible relative curvature.  The messages name the argument."""
    if not _checks.is_concrete(c0, start):
        return
    points = (np.asarray(c0.point_fixed), np.asarray(c0.point_moving))
    for surface, ok, x, name in ((fixed_surface, start.regular_fixed, points[0], "fixed_surface"),
                                 (moving_surface, start.regular_moving, points[1], "moving_surface")):
        if not bool(ok):
            if is_implicit(surface):
                raise ValueError(f"`{name}` is degenerate at x = {x}: grad f vanishes, so the normal is undefined "
                                 "there.")
            raise ValueError(_chart_message(name, x))
    r = np.asarray(c0.rotation)
    tol = 100.0 * float(np.sqrt(_checks.machine_eps(r.dtype)))
    for surface, value, x, name in ((fixed_surface, start.level_fixed, points[0], "point_fixed"),
                                    (moving_surface, start.level_moving, points[1], "point_moving")):
        if is_implicit(surface) and not abs(float(value)) <= tol:
            raise ValueError(f"`contact0.{name}` = {x} is not on its surface: f = {float(value):.3g} "
                             f"(expected |f| <= {tol:.1g}).")
    off = float(np.max(np.abs(r.T @ r - np.eye(3))))
    if not off <= tol or not np.linalg.det(r) > 0:
        raise ValueError(f"`contact0.rotation` must be a rotation matrix (R^T R = I, det R = +1); "
                         f"max |R^T R - I| = {off:.3g}, det = {float(np.linalg.det(r)):.3g}.")
    n_a, n_b = np.asarray(start.normal_fixed), r @ np.asarray(start.normal_moving)
    mismatch = float(np.linalg.norm(n_b - n_a))
    if not mismatch <= tol:
        raise ValueError(
            f"`contact0.rotation` does not make the normals coincide: |R n_B - n_A| = {mismatch:.3g} "
            f"(n_A = {n_a}, out of A; R n_B = {n_b}, B's normal into B carried into A). Check the orientations and "
            "the rotation."
        )
    if forward and float(start.rel.rcond) <= _checks.epsilon(r.dtype):  # as _is_singular, in NumPy
        raise ValueError(_singular_message(start.rel, "at the initial contact"))


def _as_start(fixed_surface: Surface, moving_surface: Surface, contact0: ContactPoint | AmbientContact,
              oa: int, ob: int) -> AmbientContact:
    """``contact0`` as the start of a chart-free drive, its shapes checked (a two-chart
    :class:`~rolljax.ContactPoint` is turned into an :class:`~rolljax.AmbientContact` by its pose)."""
    from .._contact.point import ContactPoint, contact_pose

    if isinstance(contact0, ContactPoint):
        rotation, _ = contact_pose(fixed_surface, moving_surface, contact0, fixed_orientation=oa,
                                   moving_orientation=ob)
        contact0 = AmbientContact(contact0.uv_fixed, contact0.uv_moving, rotation)
    return _as_ambient_contact(contact0, fixed_surface, moving_surface)


def roll_ambient(fixed_surface: Surface, moving_surface: Surface, contact0: ContactPoint | AmbientContact, omega,
                 duration, steps: int, *, fixed_orientation: int = 1, moving_orientation: int = -1,
                 omega_coordinates: str = "fixed", substeps: int = 1, slip=None, rtol=None, atol=None,
                 max_steps: int | None = None) -> Motion:
    r"""Roll (and slide) B on A under a given :math:`\omega(t)`, in ambient coordinates (no chart frame).

    The drive behind :func:`rolljax.roll_forward` for an :class:`~rolljax.AmbientContact` or an
    :class:`~rolljax.ImplicitSurface`; see the module docstring for the equations.  Arguments as
    for :func:`rolljax.roll_forward`, except that ``contact0`` is an
    :class:`~rolljax.AmbientContact` (a :class:`~rolljax.ContactPoint` of two charts is turned
    into one by :func:`rolljax.contact_pose`), and ``omega_coordinates="contact"`` means the
    tangent frame of :class:`~rolljax.RelativeCurvature` (on a level set one built from the
    normal alone, so use ``"fixed"`` there unless only the spin component matters).  ``rtol``,
    ``atol`` and ``max_steps`` integrate to a tolerance, as for :func:`rolljax.roll`.

    Returns:
        A :class:`Motion`.

    Raises:
        ValueError: as :func:`rolljax.roll_forward`; also when ``contact0``'s points are not on their
            surfaces or its rotation does not make the normals coincide (eager calls).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> ball, ground = surfaces.implicit_sphere(0.5), surfaces.implicit_plane()
        >>> c0 = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -0.5]), jnp.eye(3))
        >>> m = rolljax.roll_forward(ground, ball, c0, jnp.array([0.0, 2.0, 0.0]), duration=1.0, steps=20)
        >>> [round(float(x), 4) + 0.0 for x in m.translation[-1]]  # centre velocity r omega x e_z = (1, 0, 0)
        [1.0, 0.0, 0.5]
    """
    from .._contact.point import _check_surfaces

    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    if omega_coordinates not in OMEGA_COORDINATES:
        raise ValueError(f"`omega_coordinates` must be one of {OMEGA_COORDINATES}, got {omega_coordinates!r}.")
    check_steps(steps, substeps)
    # omega and slip first: a bad one fails before the start check compiles anything
    dtype = jnp.result_type(float)
    omega_fn, omega_value = _checks.split_time_function(omega, "omega", (3,), dtype)
    slip_fn, slip_value = _checks.split_time_function(jnp.zeros(3) if slip is None else slip, "slip", (3,), dtype)
    max_steps, tolerances = split(control(rtol, atol, max_steps, dtype))
    c0 = _as_start(fixed_surface, moving_surface, contact0, oa, ob)
    dtype = c0.rotation.dtype
    omega_value, slip_value = omega_value.astype(dtype), slip_value.astype(dtype)
    # one program: the start's checks are computed with the motion and raised here (eager calls only)
    motion, start = _checks.call_cached(_roll_ambient, tuple(range(8)), fixed_surface, moving_surface, omega_fn,
                                        slip_fn, oa, ob, omega_coordinates == "fixed",
                                        (int(steps), int(substeps), max_steps), c0, jnp.asarray(duration, dtype),
                                        omega_value, slip_value, tolerances)
    _raise_at_start(fixed_surface, moving_surface, c0, start, forward=True)
    _raise_if_unfinished(motion, max_steps, (fixed_surface, moving_surface), (oa, ob))
    _raise_if_bad(motion, (fixed_surface, moving_surface), (oa, ob))
    return motion


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5, 6, 7))
def _roll_ambient(fixed_surface: Surface, moving_surface: Surface, omega_fn: Callable | None,
                  slip_fn: Callable | None, oa: int, ob: int, in_fixed: bool, steps: tuple,
                  c0: AmbientContact, duration: Array, omega_value: Array, slip_value: Array,
                  tolerances: tuple | None = None) -> tuple[Motion, _Start]:
    omega = time_function(omega_fn if omega_fn is not None else omega_value, "omega", (3,))
    slip = time_function(slip_fn if slip_fn is not None else slip_value, "slip", (3,))
    put_back = _projector(fixed_surface, moving_surface, oa, ob)

    def evaluate(t: Array, y: tuple[Array, Array, Array]) -> _Out:
        return ambient_evaluate(fixed_surface, moving_surface, oa, ob, in_fixed, y, omega(t), slip(t))

    y0 = put_back(jnp.zeros((), duration.dtype), (c0.point_fixed, c0.point_moving, c0.rotation))
    times, (xa, xb, rotation), out, ok, stats = solve(evaluate, lambda o: o.rates, y0, duration, steps[0], steps[1],
                                                      _tolerance(steps, tolerances), project=put_back,
                                                      stage_ok=_stage_ok)
    return _motion(times, rotation, out, ok, xa, xb, stats), _start_values(fixed_surface, moving_surface, oa, ob, c0)


def _stage_ok(a: _Out, b: _Out) -> Array:
    return stage_ok((a.ga, a.gb), (b.ga, b.gb))


def _tolerance(steps: tuple, tolerances: tuple | None):
    """The jitted bodies' ``(steps, substeps, max_steps)`` and ``(rtol, atol)`` as the integrator's control."""
    return joined(steps[2] if len(steps) > 2 else None, tolerances)


def _raise_if_unfinished(motion: Motion, max_steps: int | None, surfaces: tuple, orientations: tuple[int, int]
                         ) -> None:
    """Eager, with a tolerance: a chart that became singular first (the usual cause), then an unfinished run."""
    if max_steps is not None and _checks.is_concrete(motion):
        raise_if_chart_singular(motion.time, motion.regular, motion.normal, motion.rotation, motion.coordinates_fixed,
                                motion.coordinates_moving, surfaces, orientations)
        raise_if_unfinished(motion.time, motion.error_estimate, motion.steps_accepted, motion.steps_rejected,
                            max_steps)


def _raise_if_bad(motion: Motion, surfaces: tuple, orientations: tuple[int, int]) -> None:
    """Eager value checks of a concrete motion (tier 2 of :mod:`rolljax._checks`); no-op under tracing."""
    if not _checks.is_concrete(motion):
        return
    raise_if_chart_singular(motion.time, motion.regular, motion.normal, motion.rotation, motion.coordinates_fixed,
                            motion.coordinates_moving, surfaces, orientations)
    fields = (motion.rotation, motion.coordinates_fixed, motion.coordinates_moving)  # in NumPy: no program
    bad = ~np.all(np.concatenate([np.isfinite(np.asarray(x)).reshape(len(motion.time), -1) for x in fields], axis=1),
                  axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        if i == 0:
            raise ValueError("the motion is not finite at t = 0: the initial contact or the input is not finite.")
        raise ValueError(
            f"the motion is not finite from sample {i} (t = {float(motion.time[i])!r}); at the last finite sample "
            f"the relative curvature has rcond = {float(motion.rcond[i - 1]):.3g}. Between the two the motion reached "
            "a singular relative curvature (a line or patch contact), a point where grad f vanishes, or omega(t) "
            "or slip(t) is not finite. Check the motion, or use more steps to locate it."
        )


# ----------------------------------------------------------------------------- a path on A with a spin


def along_rates(ga: _Local, gb: _Local, rotation: Array, velocity: Array, spin: Array) -> _Out:
    r"""The chart-free rates of B for a prescribed contact velocity on A (A's coordinates) and spin.

    Eq. (16) read through (V): :math:`\omega = n\times\big((S_B - S_A)\,v\big) + \omega_z n`; nothing is
    inverted, so a singular relative curvature (a line contact) is allowed.  B's contact moves with
    :math:`R^\top v` and :math:`\dot R = [\omega]_\times R`.  ``rates`` are B's two, ``(d x_B, d R)`` (A's point is
    given).
    """
    q = _frame_rotation(ga, gb, rotation)
    rel = _relative_q(ga, gb, q)
    tangent = ga.frame[:, :2]
    v = tangent.T @ velocity
    r = rel.matrix @ v  # = omega_t x n
    omega = ga.frame @ jnp.stack([-r[1], r[0], spin])
    d_moving = gb.coords @ (q.T @ v)
    rates = (d_moving, hat(omega) @ rotation)
    return _Out(rates, ga, gb, omega, tangent @ v, jnp.zeros_like(velocity), rel.rcond)


def roll_along_ambient(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
                       point_moving0: Array, rotation0: float | Array, duration, steps: int, *,
                       spin: float | Array | Callable[[Array], Array] = 0.0,
                       fixed_orientation: int = 1, moving_orientation: int = -1, substeps: int = 1,
                       rtol=None, atol=None, max_steps: int | None = None) -> Motion:
    """The chart-free form of :func:`rolljax.roll_along` (which calls it when a body is a level set).

    ``fixed_path(t)`` gives A's contact coordinates (``uv`` on a chart, a point on a level set, put
    back on it); B's state is its contact point and rotation, as in :func:`rolljax.roll_forward`'s
    chart-free form.  ``rtol``, ``atol`` and ``max_steps`` integrate to a tolerance, as for
    :func:`rolljax.roll`.
    """
    from .._contact.point import _check_surfaces
    from .common import time_function as _tf

    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    _checks.check_callable(fixed_path, "fixed_path")
    check_steps(steps, substeps)
    max_steps, tolerances = split(control(rtol, atol, max_steps, jnp.result_type(float)))
    xb0 = _checks.check_array_shape(point_moving0, "uv_moving0", (coordinate_size(moving_surface),))
    from_angle = np.shape(rotation0) == ()  # an angle from the kernel's tangent frames, else B's rotation
    r0 = _checks.as_float_scalar(rotation0, "angle0") if from_angle else _checks.check_array_shape(
        rotation0, "angle0", (3, 3))
    dtype = jnp.result_type(xb0, r0)
    spin_fn, spin_value = _checks.split_time_function(spin, "spin", (), dtype)
    _tf(spin_fn if spin_fn is not None else spin_value, "spin", ())
    # one program: the start (B's rotation from an angle, the start's checks) is computed with the motion
    motion, start, c0 = _checks.call_cached(_roll_along_ambient, tuple(range(8)), fixed_surface, fixed_path,
                                            moving_surface, spin_fn, oa, ob, (int(steps), int(substeps), max_steps),
                                            from_angle, xb0.astype(dtype), r0.astype(dtype),
                                            jnp.asarray(duration, dtype), spin_value, tolerances)
    _raise_at_start(fixed_surface, moving_surface, c0, start, forward=False)
    _raise_if_unfinished(motion, max_steps, (fixed_surface, moving_surface), (oa, ob))
    _raise_if_bad(motion, (fixed_surface, moving_surface), (oa, ob))
    return motion


def _pose_from_angle(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int, xa: Array, xb: Array,
                     angle: Array) -> Array:
    ga = _local(fixed_surface, project(fixed_surface, xa, "fixed_surface"), oa, "fixed_surface")
    gb = _local(moving_surface, project(moving_surface, xb, "moving_surface"), ob, "moving_surface")
    return ga.frame @ rot_z(angle) @ gb.frame.T


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5, 6, 7))
def _roll_along_ambient(fixed_surface: Surface, fixed_path: Callable, moving_surface: Surface,
                        spin_fn: Callable | None, oa: int, ob: int, steps: tuple, from_angle: bool, xb0: Array,
                        r0: Array, duration: Array, spin_value: Array, tolerances: tuple | None = None
                        ) -> tuple[Motion, _Start, AmbientContact]:
    """The chart-free ``roll_along``'s motion, its start's checks and its start (``r0`` an angle if ``from_angle``)."""
    spin = time_function(spin_fn if spin_fn is not None else spin_value, "spin", ())
    on_a = path_on_fixed(fixed_surface, fixed_path)
    size = coordinate_size(fixed_surface)
    xa0 = _checks.check_output_shape(fixed_path(jnp.zeros((), duration.dtype)), (size,), "fixed_path(t)")
    xa0 = xa0.astype(duration.dtype)
    if from_angle:
        r0 = _pose_from_angle(fixed_surface, moving_surface, oa, ob, xa0, xb0, r0)
    c0 = AmbientContact(xa0, xb0, r0)

    def evaluate(t: Array, y: tuple[Array, Array]) -> _Out:
        return along_evaluate(fixed_surface, on_a, moving_surface, oa, ob, t, y, spin(t))[0]

    def put_back(t: Array, y: tuple[Array, Array]) -> tuple[Array, Array]:
        return along_put_back(fixed_surface, on_a, moving_surface, oa, ob, t, y)

    y0 = put_back(jnp.zeros((), duration.dtype), (xb0, r0))
    times, (xb, rotation), out, ok, stats = solve(evaluate, lambda o: o.rates, y0, duration, steps[0], steps[1],
                                                  _tolerance(steps, tolerances), project=put_back,
                                                  stage_ok=_stage_ok)
    xa = jax.vmap(on_a)(times)
    start = _start_values(fixed_surface, moving_surface, oa, ob, c0)
    return _motion(times, rotation, out, ok, xa, xb, stats), start, c0


def _motion(times: Array, rotation: Array, out: _Out, ok: Array | None, xa: Array, xb: Array,
            stats: tuple = ()) -> Motion:
    ga, gb = out.ga, out.gb
    speed = norm(out.velocity)
    moving = speed > 0
    direction = jnp.where(moving[:, None], out.velocity / jnp.where(moving, speed, 1.0)[:, None], 0.0)
    translation = ga.point - jnp.einsum("nij,nj->ni", rotation, gb.point)
    return Motion(times, rotation, translation, out.omega, ga.point, gb.point, ga.frame[:, :, 2], out.velocity,
                  speed, direction, out.slip, out.rcond, regular_samples(ga, gb, ok), xa, xb, *stats)
