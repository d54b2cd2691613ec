r"""The rolling motion: integrate the contact state and pose B along it.

No slip pairs the two curves by arc length, ``s = s'``, so the contact state
obeys the ODE

.. math:: \frac{d}{dt}\begin{bmatrix}t_A\\t_B\end{bmatrix} =
          \sigma(t)\begin{bmatrix}1/|L_{t}(t_A)|\\1/|L'_{t}(t_B)|\end{bmatrix},

with :math:`\sigma(t) = ds/dt` the rolling speed.  Given the state, B's pose is
fixed by the coincidence of the frames (:func:`rolljax.moving_pose`), so only this
2-D ODE is integrated; B's rotation then satisfies :math:`\dot R = [\omega]_\times R`
with :math:`\omega` of eq. (16) (checked end to end in the tests).

The integrator is the classical fourth-order Runge-Kutta method with fixed steps,
inside ``jax.lax.scan``: ``roll`` jits, vmaps, and differentiates in forward and
reverse mode (``jax.experimental.ode.odeint`` is reverse-mode only).
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple, Union

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._contact.arclength import speed
from .._contact.curve_pair import Contact, _check_contact, kinematics_unchecked
from .._geometry.so3 import hat
from .._geometry.vector import cross, norm
from .._integrator.adaptive import Control, control, raise_if_unfinished
from .._integrator.fixed_step import integrate, solve
from .._trajectories.types import Trajectory
from .common import continuity

Array = jax.Array
Sigma = Union[float, Array, Callable[[Array], Array]]


def sigma_function(sigma: Sigma) -> Callable[[Array], Array]:
    """``sigma`` as a function of time: a callable is returned checked, a number made constant."""
    if callable(sigma):

        def fn(t: Array) -> Array:
            value = jnp.asarray(sigma(t))
            if value.shape != ():
                raise ValueError(f"`sigma(t)` must return a scalar, got shape {value.shape}.")
            return value

        return fn
    value = _checks.as_float_scalar(sigma, "sigma")
    return lambda t: value + jnp.zeros_like(t)


def state_rates(contact: Contact, sigma: Callable[[Array], Array], t: Array, state: Array) -> Array:
    """The right-hand side of the state ODE, ``f(t, state)`` (only first derivatives)."""
    s = sigma(t)
    return jnp.stack([s / speed(contact.fixed, state[0]), s / speed(contact.moving, state[1])])


def integrate_states(contact: Contact, state0: Array, sigma: Callable[[Array], Array], duration: Array,
                     steps: int, substeps: int = 1) -> tuple[Array, Array]:
    """Times ``(steps + 1,)`` and states ``(steps + 1, 2)`` of the state ODE, by the one RK4 integrator."""

    def rates(t: Array, y: Array) -> Array:
        return state_rates(contact, sigma, t, y)

    times, states, _, _ = integrate(rates, lambda k: k, state0, duration, steps, substeps)
    return times, states


@functools.partial(jax.jit, static_argnums=(0, 1, 5, 6, 7))
def _roll(contact: Contact, sigma: Callable | None, state0: Array, sigma_value: Array, duration: Array,
          steps: int, substeps: int, max_steps: int | None = None, tolerances: tuple | None = None) -> Trajectory:
    """The jitted body of :func:`roll`; ``sigma`` is the user's callable (static) or None; ``max_steps``
    (static) and ``tolerances = (rtol, atol)`` (traced) select the tolerance-controlled integrator."""
    sigma_fn = sigma_function(sigma if sigma is not None else sigma_value)

    def rates(t: Array, y: Array) -> Array:
        return state_rates(contact, sigma_fn, t, y)

    times, states, _, _, stats = solve(rates, lambda k: k, state0, duration, steps, substeps,
                                       joined(max_steps, tolerances))
    sigmas = jax.vmap(sigma_fn)(times)
    kin = jax.vmap(lambda s, sg: kinematics_unchecked(contact, s, sg))(states, sigmas)
    fa, fb = kin.frame_fixed, kin.frame_moving
    regular = continuity(fa.e3, jnp.ones(times.shape, bool)) & continuity(fb.e3, jnp.ones(times.shape, bool))
    return Trajectory(times, states, kin.rotation, kin.translation, kin.omega, sigmas, fa.point, fb.point, fa.e3,
                      regular, fa.e1, *stats)


def split(tol: Control | None) -> tuple[int | None, tuple | None]:
    """A checked :class:`rolljax._integrator.adaptive.Control` (or None) as a jitted body's static and traced parts."""
    return (None, None) if tol is None else (tol.max_steps, (tol.rtol, tol.atol))


def joined(max_steps: int | None, tolerances: tuple | None) -> Control | None:
    """The inverse of :func:`split`, inside a jitted body."""
    return None if max_steps is None or tolerances is None else Control(tolerances[0], tolerances[1], max_steps)


def roll(contact: Contact, state0: Array, sigma: Sigma, duration: float | Array, steps: int,
         substeps: int = 1, *, rtol: float | Array | None = None, atol: float | Array | None = None,
         max_steps: int | None = None) -> Trajectory:
    r"""Roll B on A along the contact curves without slipping.

    Integrates the state ODE ``d state/dt = sigma(t) [1/|L_t|, 1/|L'_t|]`` with
    fixed-step RK4 (``steps * substeps`` steps of ``duration / (steps * substeps)``), or, with
    ``rtol``/``atol``, to a tolerance (the Dormand-Prince 5(4) pair with step-size control and
    dense output, ``docs/error_control.md``), and evaluates B's pose and angular velocity (16) at
    the ``steps + 1`` samples.

    Args:
        contact: a :class:`~rolljax.Contact`.
        state0: ``(2,)``, the contact state at time 0.
        sigma: the rolling speed ``ds/dt``: a number, or a function ``sigma(t) -> ()``
            of time (it may change sign; B then rolls back).
        duration: total time (may be traced; differentiable).
        steps: number of output intervals (a static Python int >= 1).
        substeps: RK4 steps per output interval (static int >= 1); the error of
            the state is O(h^4) with ``h = duration / (steps * substeps)``.  Fixed steps only.
        rtol, atol: relative and absolute tolerances (numbers >= 0, may be traced; one given alone
            sets the other to the same value).  Default None: fixed RK4 steps.  With them the
            steps adapt so that each step's local error stays below ``atol + rtol |y|`` (root mean
            square over the state's components), and ``steps`` only sets the samples.
        max_steps: the bound on the step attempts with ``rtol``/``atol`` (static int, default
            1000); eager calls raise when it is used up, under tracing the samples not reached are
            NaN with ``error_estimate`` inf.  Under ``jax.vmap`` every member runs all of them.

    Returns:
        A :class:`Trajectory`; ``steps_accepted``, ``steps_rejected`` and ``error_estimate`` say
        what the integrator did.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=1.0, curvature=0.0)
        >>> traj = rolljax.roll(disk, [0.0, 0.0], 1.0, duration=2.0, steps=20)
        >>> [round(float(x), 5) for x in traj.translation[-1]]  # the centre rolled 2 along x
        [2.0, 0.0, 1.0]
        >>> circle = rolljax.examples.disk_on_plane(radius=1.0, curvature=0.5)
        >>> fine = rolljax.roll(circle, [0.0, 0.0], 1.0, duration=2.0, steps=4, rtol=1e-10)
        >>> int(fine.steps_accepted[-1]) < 100, bool(fine.error_estimate[-1] < 1e-8)
        (True, True)
    """
    _check_contact(contact)
    state0 = _checks.as_state(state0, "state0")
    _checks.static_int(steps, "steps")
    _checks.static_int(substeps, "substeps")
    _checks.check_real_scalar(duration, "duration")
    sigma_fn, sigma_value = _checks.split_time_function(sigma, "sigma", (), state0.dtype)
    max_steps, tolerances = split(control(rtol, atol, max_steps, state0.dtype))
    traj = _checks.call_cached(_roll, (0, 1, 5, 6, 7), contact, sigma_fn, state0, sigma_value, duration, int(steps),
                               int(substeps), max_steps, tolerances)
    if _checks.is_concrete(traj):
        if max_steps is not None:
            raise_if_unfinished(traj.time, traj.error_estimate, traj.steps_accepted, traj.steps_rejected, max_steps)
        states, times = np.asarray(traj.state), np.asarray(traj.time)
        regular = np.asarray(traj.regular)
        if not regular.all():
            i = int(np.argmax(~regular))
            raise ValueError(
                f"the normal of a contact curve reversed between samples {i - 1} and {i} (t = {float(times[i])!r}, "
                f"state = {states[i]}): the curve crossed a singular point of the chart it was built on (such as "
                "the pole of a sphere's latitude-longitude chart, where S_u x S_v vanishes and flips), or the "
                "motion is too coarsely sampled. Build the curve on a rolljax.ImplicitSurface "
                "(rolljax.curve_on_implicit) or on another chart, or use more steps."
            )
        bad = ~np.all(np.isfinite(states), axis=-1) | ~np.all(
            np.isfinite(np.asarray(traj.rotation)).reshape(len(times), -1), axis=-1
        )
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(
                f"the motion is not finite from sample {i} (t = {float(times[i])!r}, state = "
                f"{np.asarray(states[i])}): a curve reached a point of zero speed or a singular "
                "normal, or sigma(t) is not finite."
            )
    return traj


class RollingErrors(NamedTuple):
    """How far an integrated rigid motion of B departs from rolling without slip.

    Each field has shape ``(steps + 1,)``:

    Attributes:
        time: sample times.
        frame: ``max |R F_B - F_A|`` (entrywise), the frames' disagreement.
        gap: ``|R M_B + T - M_A|``, the distance between the material contact
            point of B and the contact point on A.
        slip: ``|sigma| |e1_A - R e1_B|``, the sliding speed of B at the contact
            when B is held on the contact point.
        rotation, translation: ``(steps + 1, 3, 3)`` and ``(steps + 1, 3)``, the
            integrated pose of B.
        steps_accepted, steps_rejected, error_estimate: ``(steps + 1,)``, what the integrator did,
            as in :class:`Trajectory` (the error estimate is of the whole integrated state:
            contact state, rotation and translation).
    """

    time: Array
    frame: Array
    gap: Array
    slip: Array
    rotation: Array
    translation: Array
    steps_accepted: Array | None = None
    steps_rejected: Array | None = None
    error_estimate: Array | None = None


def rolling_errors(contact: Contact, state0: Array, sigma: Sigma, duration: float | Array, steps: int,
                   omega: Callable[[Array, Array], Array] | None = None, substeps: int = 4, *,
                   rtol: float | Array | None = None, atol: float | Array | None = None,
                   max_steps: int | None = None) -> RollingErrors:
    r"""Integrate B as a rigid body driven by ``omega`` and measure slip and frame errors.

    Starting from the pose :func:`rolljax.moving_pose` at ``state0``, integrates
    (RK4, or to a tolerance, like :func:`roll`) the contact state together with B's pose:

    .. math:: \dot R = [\omega]_\times R,\qquad \dot T = \omega \times (T - M_A),

    the second being the velocity of B's origin when B turns about the contact
    point (eq. 14).  For the true angular velocity (16) the errors stay at the
    integrator's accuracy; a wrong formula (such as the paper's printed (20))
    shows up as growing frame error and slip.

    Args:
        contact, state0, sigma, duration, steps, substeps, rtol, atol, max_steps: as for :func:`roll`.
        omega: ``omega(state, sigma) -> (3,)`` in A's coordinates; default
            :func:`rolljax.angular_velocity` (eq. 16).

    Returns:
        :class:`RollingErrors`.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> err = rolljax.rolling_errors(disk, [0.0, 0.0], 1.0, duration=2.0, steps=10)  # omega of eq. (16)
        >>> bool(err.slip.max() < 1e-4), bool(err.gap.max() < 1e-4), bool(err.frame.max() < 1e-4)
        (True, True, True)
    """
    _check_contact(contact)
    state0 = _checks.as_state(state0, "state0")
    _checks.static_int(steps, "steps")
    _checks.static_int(substeps, "substeps")
    _checks.check_real_scalar(duration, "duration")
    sigma_fn, sigma_value = _checks.split_time_function(sigma, "sigma", (), state0.dtype)
    if omega is not None:
        _checks.check_callable(omega, "omega")
    max_steps, tolerances = split(control(rtol, atol, max_steps, state0.dtype))
    errors = _checks.call_cached(_rolling_errors, (0, 1, 2, 5, 6, 8), contact, omega, sigma_fn, state0, sigma_value,
                                 int(steps), int(substeps), jnp.asarray(duration, state0.dtype), max_steps,
                                 tolerances)
    if max_steps is not None:
        raise_if_unfinished(errors.time, errors.error_estimate, errors.steps_accepted, errors.steps_rejected,
                            max_steps)
    return errors


# Compiled once per (contact, omega and sigma functions, steps): a repeated call with a new start,
# duration or constant speed reuses it.
@functools.partial(jax.jit, static_argnums=(0, 1, 2, 5, 6, 8))
def _rolling_errors(contact: Contact, omega: Callable | None, sigma: Callable | None, state0: Array,
                    sigma_value: Array, steps: int, substeps: int, duration: Array, max_steps: int | None = None,
                    tolerances: tuple | None = None) -> RollingErrors:
    sigma_fn = sigma_function(sigma if sigma is not None else sigma_value)
    if omega is None:
        omega = lambda s, g: kinematics_unchecked(contact, s, g).omega  # noqa: E731
    kin0 = kinematics_unchecked(contact, state0, sigma_fn(jnp.zeros((), state0.dtype)))

    def rates(t: Array, y: tuple[Array, Array, Array]) -> tuple[Array, Array, Array]:
        s, rotation, translation = y
        g = sigma_fn(t)
        w = omega(s, g)
        pa = kinematics_unchecked(contact, s, g).frame_fixed.point
        return state_rates(contact, sigma_fn, t, s), hat(w) @ rotation, cross(w, translation - pa)

    y0 = (state0, kin0.rotation, kin0.translation)
    times, ys, _, _, stats = solve(rates, lambda k: k, y0, duration, steps, substeps, joined(max_steps, tolerances))

    def errors(t: Array, s: Array, rotation: Array, translation: Array) -> tuple[Array, Array, Array]:
        kin = kinematics_unchecked(contact, s, sigma_fn(t))
        fa, fb = kin.frame_fixed.matrix(), kin.frame_moving.matrix()
        frame = jnp.max(jnp.abs(rotation @ fb - fa))
        gap = norm(rotation @ kin.frame_moving.point + translation - kin.frame_fixed.point)
        slip = jnp.abs(sigma_fn(t)) * norm(kin.frame_fixed.e1 - rotation @ kin.frame_moving.e1)
        return frame, gap, slip

    frame, gap, slip = jax.vmap(errors)(times, *ys)
    return RollingErrors(times, frame, gap, slip, ys[1], ys[2], *stats)
