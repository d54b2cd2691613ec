r"""The forward problem: from B's angular velocity to the contact paths on both surfaces.

The paper goes from two contact curves to B's angular velocity (eq. 16).  Here
the direction is reversed, as in Montana's contact equations (1988): given
B's angular velocity :math:`\omega(t)` relative to A, find where the contact
goes on each surface and where B ends up.  The full derivation is in
``docs/forward.md``; in short:

The contact state, the conventions (which normal points where, the contact frames,
the pose) and the relative curvature are in :mod:`rolljax._contact.point`.

**Rolling.**  With the shape operator :math:`S = -dn`, so that
:math:`k_n(w) = \langle Sw, w\rangle` and :math:`\tau_g(w) = \langle Sw, n\times w\rangle`
(Darboux eq. 1: :math:`de_3/ds = -k_n e_1 - \tau_g e_2`), differentiating
:math:`n_A = R n_B` along the motion gives

.. math:: (S_B - S_A)\,v = \omega\times n,

which is eq. (16)'s tangential part, :math:`\omega_t = \sigma(-\tau_g^* e_1 + k_n^* e_2)`,
solved for the contact velocity :math:`v = \sigma e_1` (``S_B`` carried into A's
frame).  No slip gives B's contact velocity :math:`R^\top v`.  The relative
curvature :math:`S_B - S_A` is singular for a cylinder or cone on a plane (line
contact) or a ball in a cup of its own radius; there :math:`\omega` does not
determine :math:`v`.

**Spin.**  With :math:`\kappa = \langle \dot t_1, t_2\rangle` the turning rate of a
surface's contact frame along the motion (its connection, i.e. the
Christoffel terms, :math:`\kappa = \langle \partial_j S_u, t_2\rangle \dot u^j / |S_u|`),

.. math:: \dot\psi = \omega_z + \kappa_B - \kappa_A,

which along the contact curves is eq. (15)'s :math:`\omega_z = -\sigma k_g^*`.

:func:`roll_forward` integrates ``(uv_fixed, uv_moving, psi)`` for a given
:math:`\omega(t)`; :func:`roll_along` instead prescribes the path on A and the
spin (default 0, pure rolling: eq. 17, :math:`k_g = k_g'`) and returns B's
partner path, which needs no inversion of :math:`S_B - S_A`.  Both share one
right-hand side and one integrator (classical RK4 with fixed steps in
``lax.scan``, as :func:`rolljax.roll`) and return a :class:`ForwardTrajectory`;
they jit, vmap and differentiate in forward and reverse mode.
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple, Union, overload

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._contact.point import (
    AmbientContact,
    ContactPoint,
    RelativeCurvature,
    Surface,
    _as_contact_point,
    _chart_message,
    _check_surfaces,
    _contact_velocity,
    _dot2,
    _Local,
    _local,
    _pose,
    _relative,
    _rot2,
    _singular_message,
)
from .._geometry.surface import Chart, ImplicitSurface, is_implicit
from .._geometry.vector import norm
from .._integrator.adaptive import control, raise_if_unfinished
from .._integrator.fixed_step import solve
from .._trajectories.types import ForwardTrajectory
from .along_curves import joined, split
from .ambient import Motion, roll_along_ambient, roll_ambient
from .common import (
    OMEGA_COORDINATES,
    check_steps,
    raise_if_chart_singular,
    regular_samples,
    stage_ok,
    time_function,
)

Array = jax.Array
Omega = Union[Array, Callable[[Array], Array]]
Spin = Union[float, Array, Callable[[Array], Array]]



# ----------------------------------------------------------------------------- rates of the state


class _Rates(NamedTuple):
    d_uv_fixed: Array  # (2,)
    d_uv_moving: Array  # (2,)
    d_angle: Array  # ()
    omega: Array  # (3,), A's coordinates
    velocity: Array  # (3,), A's coordinates
    rcond: Array  # (), of the relative curvature
    slip: Array  # (3,), A's coordinates


def _transport(ga: _Local, gb: _Local, angle: Array, v_moving: Array, d_uv_fixed: Array,
               spin: Array) -> tuple[Array, Array]:
    """B's parameter rates and the angle rate, from B's contact velocity ``v_moving`` in A's frame.

    B's contact moves with ``R^T (v - s)`` (``s`` the slip; ``v - s`` without slip), whose
    components in B's frame are ``Rz(psi)^T (v - s)``.  Spin: ``psi' = omega_z + kappa_B - kappa_A``.
    """
    d_uv_moving = gb.coords @ (_rot2(angle).T @ v_moving)
    d_angle = spin + _dot2(gb.connection, d_uv_moving) - _dot2(ga.connection, d_uv_fixed)
    return d_uv_moving, d_angle


def _forward_rates(ga: _Local, gb: _Local, angle: Array, omega_frame: Array, slip_frame: Array) -> _Rates:
    """Rates for a given omega and slip, their components along A's contact frame."""
    rel = _relative(ga, gb, angle)
    v = _contact_velocity(rel, omega_frame, slip_frame)
    d_uv_fixed = ga.coords @ v
    d_uv_moving, d_angle = _transport(ga, gb, angle, v - slip_frame, d_uv_fixed, omega_frame[2])
    tangent = ga.frame[:, :2]
    return _Rates(d_uv_fixed, d_uv_moving, d_angle, ga.frame @ omega_frame, tangent @ v, rel.rcond,
                  tangent @ slip_frame)


def _along_rates(ga: _Local, gb: _Local, angle: Array, d_uv_fixed: Array, spin: Array) -> _Rates:
    """Rates for a prescribed path on A (its rate ``d_uv_fixed``) and spin."""
    velocity = ga.jac @ d_uv_fixed
    v = ga.frame[:, :2].T @ velocity
    rel = _relative(ga, gb, angle)
    r = rel.matrix @ v  # = omega_t x n, eq. (16)
    omega = ga.frame @ jnp.stack([-r[1], r[0], spin])
    d_uv_moving, d_angle = _transport(ga, gb, angle, v, d_uv_fixed, spin)
    return _Rates(d_uv_fixed, d_uv_moving, d_angle, omega, velocity, rel.rcond, jnp.zeros_like(velocity))


def _as_rhs(rates: _Rates, with_fixed: bool) -> Array:
    parts = [rates.d_uv_fixed] if with_fixed else []
    return jnp.concatenate(parts + [rates.d_uv_moving, rates.d_angle[None]])


def _stage_ok(first: tuple, out: tuple) -> Array:
    return stage_ok(first[1:], out[1:])


def _trajectory(times: Array, ys: Array, ga: _Local, gb: _Local, rates: _Rates, steps_ok: Array | None,
                stats: tuple = ()) -> ForwardTrajectory:
    rotation, translation = jax.vmap(_pose)(ga, gb, ys[:, 4])
    speed = norm(rates.velocity)
    moving = speed > 0
    direction = jnp.where(moving[:, None], rates.velocity / jnp.where(moving, speed, 1.0)[:, None], 0.0)
    return ForwardTrajectory(
        times, ys[:, 0:2], ys[:, 2:4], ys[:, 4], rotation, translation, rates.omega, rates.velocity, speed,
        direction, rates.d_uv_fixed, rates.d_uv_moving, rates.d_angle, rates.rcond, ga.point, gb.point,
        ga.frame[:, :, 2], rates.slip, regular_samples(ga, gb, steps_ok), *stats,
    )


# ----------------------------------------------------------------------------- argument handling


def _first_bad_sample(traj: ForwardTrajectory) -> int | None:
    """Index of the first non-finite sample of a concrete trajectory, or None."""
    fields = (traj.uv_fixed, traj.uv_moving, traj.angle, traj.rotation)  # in NumPy: no program
    bad = ~np.all(np.concatenate([np.isfinite(np.asarray(x)).reshape(len(traj.time), -1) for x in fields], axis=1),
                  axis=1)
    return int(np.argmax(bad)) if bad.any() else None


# ----------------------------------------------------------------------------- public API


@overload
def roll_forward(fixed_surface: Chart, moving_surface: Chart, contact0: ContactPoint,
                 omega: Omega, duration: float | Array, steps: int, *, fixed_orientation: int = 1,
                 moving_orientation: int = -1, omega_coordinates: str = "fixed", substeps: int = 1,
                 slip: Omega | None = None, rtol: float | Array | None = None, atol: float | Array | None = None,
                 max_steps: int | None = None) -> ForwardTrajectory: ...


@overload
def roll_forward(fixed_surface: Surface, moving_surface: Surface, contact0: AmbientContact,
                 omega: Omega, duration: float | Array, steps: int, *, fixed_orientation: int = 1,
                 moving_orientation: int = -1, omega_coordinates: str = "fixed", substeps: int = 1,
                 slip: Omega | None = None, rtol: float | Array | None = None, atol: float | Array | None = None,
                 max_steps: int | None = None) -> Motion: ...


@overload
def roll_forward(fixed_surface: ImplicitSurface, moving_surface: Surface, contact0: ContactPoint | AmbientContact,
                 omega: Omega, duration: float | Array, steps: int, *, fixed_orientation: int = 1,
                 moving_orientation: int = -1, omega_coordinates: str = "fixed", substeps: int = 1,
                 slip: Omega | None = None, rtol: float | Array | None = None, atol: float | Array | None = None,
                 max_steps: int | None = None) -> Motion: ...


@overload
def roll_forward(fixed_surface: Surface, moving_surface: ImplicitSurface, contact0: ContactPoint | AmbientContact,
                 omega: Omega, duration: float | Array, steps: int, *, fixed_orientation: int = 1,
                 moving_orientation: int = -1, omega_coordinates: str = "fixed", substeps: int = 1,
                 slip: Omega | None = None, rtol: float | Array | None = None, atol: float | Array | None = None,
                 max_steps: int | None = None) -> Motion: ...


@overload
def roll_forward(fixed_surface: Surface, moving_surface: Surface, contact0: ContactPoint | AmbientContact,
                 omega: Omega, duration: float | Array, steps: int, *, fixed_orientation: int = 1,
                 moving_orientation: int = -1, omega_coordinates: str = "fixed", substeps: int = 1,
                 slip: Omega | None = None, rtol: float | Array | None = None, atol: float | Array | None = None,
                 max_steps: int | None = None) -> ForwardTrajectory | Motion: ...


def roll_forward(fixed_surface: Surface, moving_surface: Surface, contact0: ContactPoint | AmbientContact,
                 omega: Omega, duration: float | Array, steps: int, *, fixed_orientation: int = 1,
                 moving_orientation: int = -1, omega_coordinates: str = "fixed", substeps: int = 1,
                 slip: Omega | None = None, rtol: float | Array | None = None, atol: float | Array | None = None,
                 max_steps: int | None = None) -> ForwardTrajectory | Motion:
    r"""Roll B on A under a given angular velocity :math:`\omega(t)`, without slip or with a given slip.

    With a :class:`ContactPoint` (two charts), integrates the contact equations for the state
    ``(uv_fixed, uv_moving, psi)`` (derivation in ``docs/forward.md``):

    .. math::
        v = (S_B - S_A)^{-1}(\omega\times n + S_B\,s),\qquad
        J_A\,\dot{uv}_A = v,\qquad J_B\,\dot{uv}_B = R^\top (v - s),\qquad
        \dot\psi = \omega_z + \kappa_B - \kappa_A,

    with ``s`` the slip velocity (zero by default: rolling without slip, Montana's equations;
    otherwise his general case of rolling and sliding).  With an :class:`AmbientContact`, or when
    either body is an :class:`~rolljax.ImplicitSurface`, the same equations are integrated in
    ambient coordinates, with no chart frame and no angle, and a :class:`~rolljax.Motion` is
    returned.

    with :math:`S` the shape operators in A's contact frame (eq. 16 solved for
    the rolling velocity :math:`v = \sigma e_1`), :math:`J = [S_u, S_v]`, and
    :math:`\kappa` the turning rate of each surface's reference direction
    :math:`S_u/|S_u|` (its connection).  B's pose is rebuilt from the state at
    each sample (:func:`contact_pose`), so contact points, normals and frames
    coincide exactly; only the integration error of the state remains, O(h^4)
    for RK4 with ``h = duration / (steps * substeps)``, or held to ``rtol``/``atol`` by the
    adaptive Dormand-Prince 5(4) pair (``docs/error_control.md``).

    Args:
        fixed_surface: A, ``surface(uv) -> (3,)`` in A's coordinates; any regular
            parameterization (non-orthogonal charts and planes included).
        moving_surface: B, ``surface(uv) -> (3,)`` in B's coordinates.
        contact0: the :class:`ContactPoint` at time 0.
        omega: B's angular velocity relative to A, a function ``omega(t) -> (3,)``
            of time or a constant ``(3,)`` array.  Its meaning is set by
            ``omega_coordinates``.  Parameters enter by closure.
        duration: total time (may be traced; differentiable).
        steps: number of output intervals (static int >= 1).
        fixed_orientation: ``+1`` or ``-1``: A's normal is this sign times
            ``normalize(S_u x S_v)``; it must point **out of A**.
        moving_orientation: the same for B; the normal must point **into B**
            (``-1``, the default, for the outward charts of :mod:`rolljax.surfaces`).
        omega_coordinates: ``"fixed"`` (default): ``omega(t)`` is a vector in A's
            coordinates (as returned by :func:`rolljax.angular_velocity`).
            ``"contact"``: its components ``(omega_1, omega_2, omega_z)`` along
            A's contact frame at the current contact, ``S_u/|S_u|``,
            ``n x S_u/|S_u|``, ``n`` (two tangential, one spin).
        substeps: RK4 steps per output interval (static int >= 1).
        slip: the slip velocity: B's material point at the contact relative to A, tangent to A,
            in A's coordinates (``omega_coordinates`` does not apply to it); a function
            ``slip(t) -> (3,)`` or a constant ``(3,)``.  Only its tangential part enters (a normal
            part would separate the bodies).  Default ``None``: no slip.
        rtol, atol, max_steps: integrate to a tolerance instead of with fixed steps (default None:
            fixed RK4 steps); as for :func:`rolljax.roll`.  ``steps`` then only sets the samples.

    Returns:
        A :class:`ForwardTrajectory` (two charts and a :class:`ContactPoint`), or a
        :class:`~rolljax.Motion` (the chart-free form).  ``jax.vmap`` over ``contact0`` (or over
        parameters of ``omega``) for a batch.  The integrator is compiled once
        per (surfaces, ``omega`` function, options) and reused by later eager
        calls with a new start, duration or constant ``omega``; under your own
        ``jax.jit`` everything is traced.

    Raises:
        ValueError: on wrong shapes or options.  In eager calls also when a
            chart is singular at the start, when :math:`S_B - S_A` is singular
            at the start (``rcond <= 1e-10`` in float64, see
            :class:`RelativeCurvature`: a cylinder or cone on a plane, a ball in a
            cup of its own radius), and when the motion becomes non-finite later
            (the message says why).  Under ``jit``/``vmap``/``grad`` no error can
            be raised: from the first RK4 stage at a singular relative curvature
            on, the state is NaN (by a safe ``where``, so the gradients of other
            batch members stay finite).  ``ForwardTrajectory.rcond`` and
            :func:`relative_curvature` tell it apart.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2)
        >>> traj = rolljax.roll_forward(surfaces.plane(), surfaces.sphere(1.0), c0,
        ...                             jnp.array([0.0, 1.0, 0.0]), duration=1.0, steps=10)
        >>> [round(float(x), 5) + 0.0 for x in traj.uv_fixed[-1]]  # rolling about +y moves the ball along +x
        [1.0, 0.0]
    """
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    if omega_coordinates not in OMEGA_COORDINATES:
        raise ValueError(f"`omega_coordinates` must be one of {OMEGA_COORDINATES}, got {omega_coordinates!r}.")
    _checks.check_real_scalar(duration, "duration")
    if isinstance(contact0, AmbientContact) or is_implicit(fixed_surface) or is_implicit(moving_surface):
        return roll_ambient(fixed_surface, moving_surface, contact0, omega, duration, steps,
                            fixed_orientation=oa, moving_orientation=ob, omega_coordinates=omega_coordinates,
                            substeps=substeps, slip=slip, rtol=rtol, atol=atol, max_steps=max_steps)
    check_steps(steps, substeps)
    c0 = _as_contact_point(contact0)
    dtype = c0.angle.dtype
    max_steps, tolerances = split(control(rtol, atol, max_steps, dtype))
    omega_fn, omega_value = _checks.split_time_function(omega, "omega", (3,), dtype)
    slip_fn, slip_value = _checks.split_time_function(np.zeros(3) if slip is None else slip, "slip", (3,), dtype)
    # one program: the start's checks are computed with the motion and raised here (eager calls only)
    traj, start = _checks.call_cached(_roll_forward, tuple(range(9)) + (13,), fixed_surface, moving_surface, omega_fn,
                                      slip_fn, oa, ob, omega_coordinates == "fixed", int(steps), int(substeps), c0,
                                      jnp.asarray(duration, dtype), omega_value, slip_value, max_steps, tolerances)
    _raise_at_start(start, c0.uv_fixed, c0.uv_moving, forward=True)
    _raise_if_unfinished(traj, max_steps, (fixed_surface, moving_surface), (oa, ob))
    _raise_if_not_finite(traj, True, (fixed_surface, moving_surface), (oa, ob))
    return traj


def _start(ga: _Local, gb: _Local, angle: Array) -> tuple[Array, Array, RelativeCurvature]:
    """Inside the drive's program: what :func:`_raise_at_start` checks at the start."""
    return ga.regular, gb.regular, _relative(ga, gb, angle)


def _raise_at_start(start: tuple, uv_fixed: Array, uv_moving: Array, forward: bool) -> None:
    """Eager: raise at a singular chart at the start, and for ``roll_forward`` at a singular relative curvature.

    ``start`` is :func:`_start`'s output from the drive's program, read with NumPy (no further program).
    """
    if not _checks.is_concrete(start):
        return
    regular_a, regular_b, rel = start
    for ok, name, uv in ((regular_a, "fixed_surface", uv_fixed), (regular_b, "moving_surface", uv_moving)):
        if not bool(ok):
            raise ValueError(_chart_message(name, uv))
    if forward and float(rel.rcond) <= _checks.epsilon(rel.rcond.dtype):  # as _is_singular, in NumPy
        raise ValueError(_singular_message(rel, "at the initial contact"))


def _raise_if_unfinished(traj: ForwardTrajectory, max_steps: int | None, surfaces: tuple,
                         orientations: tuple[int, int]) -> None:
    """Eager, with a tolerance: a chart that became singular first (the usual cause), then an unfinished run."""
    if max_steps is not None and _checks.is_concrete(traj):
        _raise_if_chart_singular(traj, surfaces, orientations)
        raise_if_unfinished(traj.time, traj.error_estimate, traj.steps_accepted, traj.steps_rejected, max_steps)


def forward_evaluate(fixed_surface: Surface, moving_surface: Surface, oa: int, ob: int, in_fixed: bool,
                     uv_fixed: Array, uv_moving: Array, angle: Array, w: Array, s: Array
                     ) -> tuple[_Rates, _Local, _Local]:
    """The chart drive's rates and geometries at one state, for omega ``w`` and slip ``s`` (A's coordinates)."""
    ga = _local(fixed_surface, uv_fixed, oa, "fixed_surface")
    gb = _local(moving_surface, uv_moving, ob, "moving_surface")
    return _forward_rates(ga, gb, angle, ga.frame.T @ w if in_fixed else w, ga.frame[:, :2].T @ s), ga, gb


# One jit for the whole motion, so that eager calls do not dispatch op by op; once per (surfaces,
# omega and slip functions, orientations, steps), so that new starts, durations or constants reuse it.
@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5, 6, 7, 8, 13))
def _roll_forward(fixed_surface: Surface, moving_surface: Surface, omega_fn: Callable | None,
                  slip_fn: Callable | None, oa: int, ob: int, in_fixed: bool, steps: int, substeps: int,
                  c0: ContactPoint, duration: Array, omega_value: Array, slip_value: Array,
                  max_steps: int | None = None, tolerances: tuple | None = None) -> tuple[ForwardTrajectory, tuple]:
    y0 = jnp.concatenate([c0.uv_fixed, c0.uv_moving, c0.angle[None]])
    omega = time_function(omega_fn if omega_fn is not None else omega_value, "omega", (3,))
    slip = time_function(slip_fn if slip_fn is not None else slip_value, "slip", (3,))

    def evaluate(t: Array, y: Array) -> tuple[_Rates, _Local, _Local]:
        return forward_evaluate(fixed_surface, moving_surface, oa, ob, in_fixed, y[0:2], y[2:4], y[4], omega(t),
                                slip(t))

    times, ys, (rates, ga, gb), ok, stats = solve(evaluate, lambda out: _as_rhs(out[0], True), y0, duration,
                                                  steps, substeps, joined(max_steps, tolerances), stage_ok=_stage_ok)
    _, ga0, gb0 = evaluate(jnp.zeros((), y0.dtype), y0)
    return _trajectory(times, ys, ga, gb, rates, ok, stats), _start(ga0, gb0, c0.angle)


def _raise_if_not_finite(traj: ForwardTrajectory, forward: bool, surfaces: tuple, orientations: tuple[int, int]
                         ) -> None:
    """Eager value checks of a concrete trajectory (tier 2 of :mod:`rolljax._checks`); no-op under tracing.

    A chart that became singular (``traj.regular`` False) is reported first, since it is the
    usual cause of what follows it.
    """
    if not _checks.is_concrete(traj):
        return
    _raise_if_chart_singular(traj, surfaces, orientations)
    i = _first_bad_sample(traj)
    if i is None:
        return
    where = f"the motion is not finite from sample {i} (t = {float(traj.time[i])!r})"
    if i == 0:
        raise ValueError(f"{where}: the initial contact or the input at t = 0 is not finite.")
    last = (f"t = {float(traj.time[i - 1])!r}, uv_fixed = {np.asarray(traj.uv_fixed[i - 1])}, "
            f"uv_moving = {np.asarray(traj.uv_moving[i - 1])}")
    if forward:
        raise ValueError(
            f"{where}; at the last finite sample ({last}) the relative curvature has rcond = "
            f"{float(traj.rcond[i - 1]):.3g}. Between the two the motion reached a singular relative curvature "
            "(where the contact becomes a line or a patch), a singular point of a chart (such as a sphere's "
            "pole), or omega(t) is not finite. Check the motion, or use more steps to locate it."
        )
    raise ValueError(
        f"{where}; the last finite sample is {last}. Between the two the motion reached a singular point of "
        "a chart (such as a sphere's pole), or fixed_path(t) or spin(t) is not finite."
    )


def _raise_if_chart_singular(traj: ForwardTrajectory, surfaces: tuple, orientations: tuple[int, int]) -> None:
    raise_if_chart_singular(traj.time, traj.regular, traj.normal, traj.rotation, traj.uv_fixed, traj.uv_moving,
                            surfaces, orientations)


def _along_problem(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
                   spin: Spin, fixed_orientation: int, moving_orientation: int
                   ) -> tuple[int, int, Callable[[Array], Array], Callable]:
    """The checked orientations, path and right-hand side of :func:`roll_along`.

    Returns ``(fixed_orientation, moving_orientation, path, evaluate)``: ``path(t)``
    is ``fixed_path`` with its output checked, and ``evaluate(t, y)`` gives
    ``(rates, A's local geometry, B's local geometry)`` at time ``t`` and state
    ``y = (uv_moving, angle)``.  Shared with :func:`rolljax.partner_curve`, which
    differentiates the same right-hand side along the motion.
    """
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    for surface, name in ((fixed_surface, "fixed_surface"), (moving_surface, "moving_surface")):
        if is_implicit(surface):
            raise TypeError(
                f"`{name}` is a rolljax.ImplicitSurface, but partner_rates and partner_curve work on the chart form "
                "of roll_along (B's partner path in B's parameters): give both bodies as charts."
            )
    _checks.check_callable(fixed_path, "fixed_path")
    spin_fn = time_function(spin, "spin", ())

    def path(t: Array) -> Array:
        return _checks.check_output_shape(fixed_path(t), (2,), "fixed_path(t)").astype(t.dtype)

    def evaluate(t: Array, y: Array) -> tuple[_Rates, _Local, _Local]:
        uv_a, d_uv_a = jax.jvp(path, (t,), (jnp.ones_like(t),))
        ga = _local(fixed_surface, uv_a, oa, "fixed_surface")
        gb = _local(moving_surface, y[0:2], ob, "moving_surface")
        return _along_rates(ga, gb, y[2], d_uv_a, spin_fn(t)), ga, gb

    return oa, ob, path, evaluate


@overload
def roll_along(fixed_surface: Chart, fixed_path: Callable[[Array], Array], moving_surface: Chart,
               uv_moving0: Array, angle0: float, duration: float | Array, steps: int, *, spin: Spin = 0.0,
               fixed_orientation: int = 1, moving_orientation: int = -1, substeps: int = 1,
               rtol: float | Array | None = None, atol: float | Array | None = None,
               max_steps: int | None = None) -> ForwardTrajectory: ...


@overload
def roll_along(fixed_surface: ImplicitSurface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
               uv_moving0: Array, angle0: float | Array, duration: float | Array, steps: int, *, spin: Spin = 0.0,
               fixed_orientation: int = 1, moving_orientation: int = -1, substeps: int = 1,
               rtol: float | Array | None = None, atol: float | Array | None = None,
               max_steps: int | None = None) -> Motion: ...


@overload
def roll_along(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: ImplicitSurface,
               uv_moving0: Array, angle0: float | Array, duration: float | Array, steps: int, *, spin: Spin = 0.0,
               fixed_orientation: int = 1, moving_orientation: int = -1, substeps: int = 1,
               rtol: float | Array | None = None, atol: float | Array | None = None,
               max_steps: int | None = None) -> Motion: ...


@overload
def roll_along(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
               uv_moving0: Array, angle0: float | Array, duration: float | Array, steps: int, *, spin: Spin = 0.0,
               fixed_orientation: int = 1, moving_orientation: int = -1, substeps: int = 1,
               rtol: float | Array | None = None, atol: float | Array | None = None,
               max_steps: int | None = None) -> ForwardTrajectory | Motion: ...


def roll_along(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
               uv_moving0: Array, angle0: float | Array, duration: float | Array, steps: int, *, spin: Spin = 0.0,
               fixed_orientation: int = 1, moving_orientation: int = -1, substeps: int = 1,
               rtol: float | Array | None = None, atol: float | Array | None = None,
               max_steps: int | None = None) -> ForwardTrajectory | Motion:
    r"""Roll B along a given path on A with a prescribed spin; B's partner path follows.

    The contact moves on A along ``fixed_path(t)`` (``t`` is time).  No slip
    makes B's contact move with :math:`R^\top v`, and the spin
    :math:`\omega_z(t)` = ``spin`` fixes how the two paths turn relative to each
    other, :math:`\dot\psi = \omega_z + \kappa_B - \kappa_A`.  The default
    ``spin=0`` is pure rolling: B's partner path is the curve with the same
    geodesic curvature as A's, :math:`k_g' = k_g` (eq. 17, Corollary 1).  The
    tangential part of omega follows from eq. (16),
    :math:`\omega_t = n\times\big((S_B - S_A)v\big)`, so, unlike
    :func:`roll_forward`, nothing is inverted and a singular relative curvature
    (a cylinder on a plane) is allowed.  Same integrator and state as
    :func:`roll_forward`, with ``uv_fixed`` taken from the path instead of
    integrated.

    With a :class:`~rolljax.ImplicitSurface` for either body, or a rotation for ``angle0``, the
    chart-free form runs instead (state: B's contact point and rotation; see
    :func:`rolljax.roll_forward`) and returns a :class:`~rolljax.Motion`.

    Args:
        fixed_surface: A, ``surface(uv) -> (3,)`` or an :class:`~rolljax.ImplicitSurface`, normal out of A
            (``fixed_orientation``).
        fixed_path: ``path(t) -> (2,)``, the contact's parameters on A at time ``t``
            (see :mod:`rolljax.paths`); on an implicit A, ``path(t) -> (3,)``, points put back on
            ``f = 0``.  The motion starts at ``fixed_path(0)``.  Its speed is the rolling speed;
            reparameterize it to change the speed.
        moving_surface: B, ``surface(uv) -> (3,)`` or an :class:`~rolljax.ImplicitSurface`, normal into B
            (``moving_orientation``).
        uv_moving0: ``(2,)``, B's contact parameters at time 0 (on an implicit B, the point ``(3,)``).
        angle0: ``()``, the relative angle at time 0 (see :class:`ContactPoint`; on a level set it is
            taken from rolljax's tangent frame there, built from the normal alone), or B's rotation
            ``(3, 3)`` at time 0 (chart-free form).
        duration: total time (may be traced; differentiable).
        steps: number of output intervals (static int >= 1).
        spin: :math:`\omega_z`, the spin rate about the common normal: a number or
            a function ``spin(t) -> ()``.
        fixed_orientation, moving_orientation: as in :func:`roll_forward`.
        substeps: RK4 steps per output interval (static int >= 1).
        rtol, atol, max_steps: integrate to a tolerance instead of with fixed steps (default None:
            fixed RK4 steps); as for :func:`rolljax.roll`.

    Returns:
        A :class:`ForwardTrajectory` (two charts and an angle): ``uv_moving`` is B's partner path (its rates
        ``uv_moving_rate`` give a cubic Hermite interpolant; :func:`rolljax.partner_curve`
        makes it a smooth curve whose curvature is accurate too), ``uv_fixed`` the given
        path sampled, ``omega`` the angular velocity the motion needs; or a
        :class:`~rolljax.Motion` (the chart-free form).

    Raises:
        ValueError: on wrong shapes; in eager calls also at a singular chart or
            when the motion becomes non-finite.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths
        >>> traj = rolljax.roll_along(surfaces.plane(), paths.line([0.0, 0.0], [1.0, 0.0]), surfaces.sphere(1.0),
        ...                           jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2, duration=1.0, steps=10)
        >>> [round(float(x), 5) + 0.0 for x in traj.omega[-1]]  # pure rolling along +x: omega = +y / r
        [0.0, 1.0, 0.0]
    """
    _checks.check_real_scalar(duration, "duration")
    if is_implicit(fixed_surface) or is_implicit(moving_surface) or np.shape(angle0) == (3, 3):
        return roll_along_ambient(fixed_surface, fixed_path, moving_surface, uv_moving0, angle0, duration, steps,
                                  spin=spin, fixed_orientation=fixed_orientation,
                                  moving_orientation=moving_orientation, substeps=substeps, rtol=rtol, atol=atol,
                                  max_steps=max_steps)
    oa, ob, path, evaluate = _along_problem(fixed_surface, fixed_path, moving_surface, spin, fixed_orientation,
                                            moving_orientation)
    check_steps(steps, substeps)
    uv_b0 = _checks.check_array_shape(uv_moving0, "uv_moving0", (2,))
    angle0 = _checks.as_float_scalar(angle0, "angle0")
    dtype = jnp.result_type(uv_b0, angle0)

    max_steps, tolerances = split(control(rtol, atol, max_steps, dtype))
    spin_fn, spin_value = _checks.split_time_function(spin, "spin", (), dtype)
    traj, start = _checks.call_cached(_roll_along, tuple(range(8)) + (12,), fixed_surface, fixed_path, moving_surface,
                                      spin_fn, oa, ob, int(steps), int(substeps), uv_b0, angle0,
                                      jnp.asarray(duration, dtype), spin_value, max_steps, tolerances)
    if _checks.is_concrete(start):
        _raise_at_start(start, np.asarray(traj.uv_fixed)[0], uv_b0, forward=False)
    _raise_if_unfinished(traj, max_steps, (fixed_surface, moving_surface), (oa, ob))
    _raise_if_not_finite(traj, False, (fixed_surface, moving_surface), (oa, ob))
    return traj


# Jitted once per (surfaces, path, spin function, orientations, steps): repeated eager calls with
# new starts, durations or numeric spins reuse the compilation.
@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5, 6, 7, 12))
def _roll_along(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
                spin_fn: Callable | None, oa: int, ob: int, steps: int, substeps: int, uv_moving0: Array,
                angle0: Array, duration: Array, spin_value: Array, max_steps: int | None = None,
                tolerances: tuple | None = None) -> tuple[ForwardTrajectory, tuple]:
    y0 = jnp.concatenate([uv_moving0.astype(duration.dtype), angle0.astype(duration.dtype)[None]])
    spin = spin_fn if spin_fn is not None else spin_value
    _, _, path, evaluate = _along_problem(fixed_surface, fixed_path, moving_surface, spin, oa, ob)
    times, ys, (rates, ga, gb), ok, stats = solve(evaluate, lambda out: _as_rhs(out[0], False), y0, duration,
                                                  steps, substeps, joined(max_steps, tolerances), stage_ok=_stage_ok)
    full = jnp.concatenate([jax.vmap(path)(times), ys], axis=1)
    _, ga0, gb0 = evaluate(jnp.zeros((), y0.dtype), y0)
    return _trajectory(times, full, ga, gb, rates, ok, stats), _start(ga0, gb0, y0[2])
