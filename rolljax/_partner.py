r"""B's partner path of a rolling motion as a smooth :class:`~rolljax.Curve` with accurate curvature.

:func:`rolljax.roll_along` integrates where the contact goes on B while it follows a
given path on A; it returns samples.  To treat that partner path as a contact curve
L' (build a :class:`~rolljax.Contact` and :func:`rolljax.roll` it, or evaluate its
invariants), it must be a smooth curve whose **second** derivatives are accurate:
the geodesic curvature :math:`k_g'` enters the spin,
:math:`\omega_z = -\sigma (k_g' - k_g)` (eqs. 15, 17).  A cubic Hermite interpolant
of positions and first derivatives has second derivatives in error by
:math:`O(h^2)` between the samples, and jumping at them; here B's path is
interpolated from positions, first **and second** derivatives by a piecewise
quintic Hermite polynomial (:func:`hermite_path`), which is :math:`C^2` and has
second derivatives in error by :math:`O(h^4)`.  :func:`partner_curve` builds it,
:func:`partner_rates` gives the derivatives at the samples.

**The second derivative.**  ``roll_along`` integrates ``y' = f(t, y)`` for the state
``y = (uv_moving, angle)`` (``docs/forward.md``).  Along the motion,

.. math:: y'' = \frac{d}{dt} f(t, y(t)) = \partial_t f + (\partial_y f)\, f,

one Jacobian-vector product of the same right-hand side with the tangent
``(1, f)`` (``jax.jvp``; no Jacobian is formed).  At each sample the interpolant then
matches the position, velocity and acceleration of the exact solution through that
sample, so its geodesic curvature equals A's there, to rounding.

**Accuracy.**  Between the samples, with ``h = duration / steps`` and ``k``
substeps, the second derivatives are in error by :math:`O(h^4)` from the
interpolation plus :math:`O(h^3/k^4)` from the integrator: neighbouring samples
lie on exact solutions that differ by RK4's local error, :math:`O(h^5/k^4)`, and
the interpolant bends by that over :math:`h^2`.  So use ``substeps >= 2`` with
``roll_along`` when building a partner curve.  Measured for a ball of radius 1
rolled once around a circle of radius 1/2 on a plane (``tests/test_pure_rolling.py``),
100 steps of 4 substeps: :math:`\max|k_g' - k_g| = 3.6\times10^{-7}` (5.7e-6 with
every second sample: ratio 16, fourth order), 1e-14 at the samples; the cubic
Hermite interpolant of the same samples and rates is wrong by 1.9e-3 (7.5e-3 with
every second sample: second order).  With 1 substep the error is 6.2e-6 and falls
by only 8.5 per halving of ``h``.  The interpolation is in B's chart, so it loses
accuracy where the chart is distorted, near a sphere's poles (as does
``roll_along`` itself): keep B's path away from them.

Conventions: the partner curve's parameter is the **time** of the motion (so a
:class:`~rolljax.Contact` of A's path ``fixed_path(t)`` and the partner curve has
state ``(t, t)`` throughout, rolled at the speed of A's path); its normal is
``moving_orientation * normalize(S_u x S_v)`` of B, pointing into B.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from . import _checks
from ._curve import Curve, curve_on_surface
from ._forward import ForwardTrajectory, Spin, Surface, _along_problem, _as_rhs

Array = jax.Array


def _quintic_basis(s: Array) -> tuple[Array, ...]:
    r"""The six quintic Hermite polynomials on ``[0, 1]``: weights of
    ``(y0, h y0', h^2 y0'', h^2 y1'', h y1', y1)``.

    Each is 1 in one of the six conditions ``p(0), p'(0), p''(0), p''(1), p'(1), p(1)``
    and 0 in the other five (checked in the tests by reproducing quintics exactly).
    """
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    h5 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5
    return (
        1.0 - h5,
        s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
        0.5 * (s2 - 3.0 * s3 + 3.0 * s4 - s5),
        0.5 * (s3 - 2.0 * s4 + s5),
        -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
        h5,
    )


def _cubic_basis(s: Array) -> tuple[Array, ...]:
    """The four cubic Hermite polynomials: weights of ``(y0, h y0', h y1', y1)``."""
    s2 = s * s
    s3 = s2 * s
    h3 = 3.0 * s2 - 2.0 * s3
    return 1.0 - h3, s - 2.0 * s2 + s3, s3 - s2, h3


def hermite_path(times: Array, values: Array, rates: Array, accelerations: Array | None = None
                 ) -> Callable[[Array], Array]:
    r"""The piecewise Hermite interpolant of samples of a path: quintic with accelerations, else cubic.

    On the interval :math:`[t_i, t_{i+1}]`, with :math:`h = t_{i+1} - t_i` and
    :math:`s = (t - t_i)/h`,

    .. math::
        p(t) = H_0(s) y_i + H_1(s) h y_i' + H_2(s) h^2 y_i'' + H_3(s) h^2 y_{i+1}''
               + H_4(s) h y_{i+1}' + H_5(s) y_{i+1},

    :math:`H_5 = 10s^3 - 15s^4 + 6s^5 = 1 - H_0`, :math:`H_1 = s - 6s^3 + 8s^4 - 3s^5`,
    :math:`H_2 = (s^2 - 3s^3 + 3s^4 - s^5)/2`, :math:`H_3 = (s^3 - 2s^4 + s^5)/2`,
    :math:`H_4 = -4s^3 + 7s^4 - 3s^5`: the path and its first two derivatives take
    the given values at every sample (:math:`C^2`), and for smooth data the error of
    the k-th derivative is :math:`O(h^{6-k})`.  Without ``accelerations`` it is the
    cubic Hermite interpolant (:math:`C^1`, error :math:`O(h^{4-k})`).  Outside
    ``[t_0, t_{n-1}]`` the first or last polynomial piece is extended.

    Args:
        times: ``(n,)``, strictly increasing, ``n >= 2`` (not necessarily uniform).
        values: ``(n, d)``, the samples :math:`y_i`.
        rates: ``(n, d)``, their derivatives :math:`y_i'`.
        accelerations: ``(n, d)``, the second derivatives :math:`y_i''`, or None.

    Returns:
        ``path(t) -> (d,)`` for a scalar ``t``, built from polynomials only
        (jet-safe); differentiable in ``t`` and in the samples.  For ``d = 2`` it is a
        path for :func:`rolljax.curve_on_surface`.

    Raises:
        ValueError: on inconsistent shapes; in eager calls also if ``times`` is not
            strictly increasing.

    Example:
        >>> import jax, jax.numpy as jnp, rolljax
        >>> t = jnp.linspace(0.0, 1.0, 3)
        >>> y = jnp.stack([t**5, t], -1)
        >>> p = rolljax.hermite_path(t, y, jnp.stack([5 * t**4, 1 + 0 * t], -1), jnp.stack([20 * t**3, 0 * t], -1))
        >>> round(float(p(0.3)[0]), 6), round(float(jax.jacfwd(jax.jacfwd(p))(0.3)[0]), 4)  # quintics are exact
        (0.00243, 0.54)
    """
    times = _checks.check_array_shape(times, "times", (None,))
    n = times.shape[0]
    if n < 2:
        raise ValueError(f"`times` must have at least 2 samples, got {n}.")
    values = _checks.check_array_shape(values, "values", (n, None))
    d = values.shape[1]
    rates = _checks.check_array_shape(rates, "rates", (n, d))
    if accelerations is not None:
        accelerations = _checks.check_array_shape(accelerations, "accelerations", (n, d))
    if _checks.is_concrete(times) and not bool(np.all(np.diff(np.asarray(times)) > 0)):
        raise ValueError("`times` must be strictly increasing.")

    def path(t: Array) -> Array:
        t = jnp.asarray(t, times.dtype)
        # the interval index is piecewise constant in t: no derivative flows through it
        i = jnp.clip(jnp.searchsorted(times, t, side="right") - 1, 0, n - 2)
        t0, t1 = times[i], times[i + 1]
        h = t1 - t0
        s = (t - t0) / h
        if accelerations is None:
            b = _cubic_basis(s)
            return b[0] * values[i] + b[1] * h * rates[i] + b[2] * h * rates[i + 1] + b[3] * values[i + 1]
        b = _quintic_basis(s)
        hh = h * h
        return (b[0] * values[i] + b[1] * h * rates[i] + b[2] * hh * accelerations[i]
                + b[3] * hh * accelerations[i + 1] + b[4] * h * rates[i + 1] + b[5] * values[i + 1])

    return path


def _rates(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
           spin_fn: Callable | None, fixed_orientation: int, moving_orientation: int, times: Array, ys: Array,
           spin_value: Array) -> tuple[Array, Array]:
    spin = spin_fn if spin_fn is not None else spin_value
    _, _, _, evaluate = _along_problem(fixed_surface, fixed_path, moving_surface, spin, fixed_orientation,
                                       moving_orientation)

    def rhs(t: Array, y: Array) -> Array:
        return _as_rhs(evaluate(t, y)[0], False)

    def one(t: Array, y: Array) -> tuple[Array, Array]:
        f, df = jax.jvp(rhs, (t, y), (jnp.ones_like(t), rhs(t, y)))
        return f[:2], df[:2]

    return jax.vmap(one)(times, ys)


# One jit for all samples: eagerly, the vmapped jvp would dispatch op by op, which takes longer than
# compiling it.  The callables are static and a numeric spin
# is traced, so calls with the same surfaces, path (and spin function) reuse the compilation;
# under an outer jit it is inlined.
_rates_jit = jax.jit(_rates, static_argnums=(0, 1, 2, 3, 4, 5))


def partner_rates(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
                  trajectory: ForwardTrajectory, *, spin: Spin = 0.0, fixed_orientation: int = 1,
                  moving_orientation: int = -1) -> tuple[Array, Array]:
    r"""First and second time derivatives of B's contact parameters at the samples of a :func:`rolljax.roll_along`.

    With ``f`` the right-hand side that ``roll_along`` integrates for
    ``y = (uv_moving, angle)``: :math:`y' = f(t, y)` and
    :math:`y'' = \partial_t f + (\partial_y f) f`, by one ``jax.jvp`` per sample
    (``jax.vmap`` over the samples).  The arguments are those of the ``roll_along``
    call that produced ``trajectory`` (see :func:`partner_curve`).

    Args:
        fixed_surface, fixed_path, moving_surface: as given to ``roll_along``.
        trajectory: the :class:`~rolljax.ForwardTrajectory` it returned.
        spin, fixed_orientation, moving_orientation: as given to ``roll_along``.

    Returns:
        ``(rates, accelerations)``, each ``(n, 2)`` for the ``n = steps + 1`` samples:
        :math:`d\,uv_B/dt` (equal to ``trajectory.uv_moving_rate``) and
        :math:`d^2 uv_B/dt^2`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths
        >>> plane, ball, line = surfaces.plane(), surfaces.sphere(2.0), paths.line([0.0, 0.0], [1.0, 0.0])
        >>> traj = rolljax.roll_along(plane, line, ball, jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2, 1.0, 4)
        >>> rates, accelerations = rolljax.partner_rates(plane, line, ball, traj)
        >>> [round(float(x), 5) + 0.0 for x in rates[0]], [round(float(x), 5) + 0.0 for x in accelerations[0]]
        ([0.0, 0.5], [0.0, 0.0])
    """
    if not isinstance(trajectory, ForwardTrajectory):
        raise TypeError(
            f"`trajectory` must be the rolljax.ForwardTrajectory returned by rolljax.roll_along, "
            f"got {type(trajectory).__name__}."
        )
    ys = jnp.concatenate([trajectory.uv_moving, trajectory.angle[:, None]], axis=1)
    _along_problem(fixed_surface, fixed_path, moving_surface, spin, fixed_orientation, moving_orientation)  # checks
    spin_fn, spin_value = _checks.split_time_function(spin, "spin", (), ys.dtype)
    return _checks.call_cached(_rates_jit, tuple(range(6)), fixed_surface, fixed_path, moving_surface, spin_fn,
                               fixed_orientation, moving_orientation, trajectory.time, ys, spin_value)


def partner_curve(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
                  trajectory: ForwardTrajectory, *, spin: Spin = 0.0, fixed_orientation: int = 1,
                  moving_orientation: int = -1) -> Curve:
    r"""B's contact path of a :func:`rolljax.roll_along` motion as a smooth curve on B, parameterized by time.

    ``trajectory`` is what ``roll_along(fixed_surface, fixed_path, moving_surface,
    uv_moving0, angle0, duration, steps, spin=spin, ...)`` returned; pass the same
    surfaces, path, spin and orientations here.  The curve is

    .. math:: L'(t) = S_B(p(t)),

    with :math:`p` the piecewise quintic Hermite interpolant (:func:`hermite_path`)
    of the samples ``trajectory.uv_moving``, their rates and their accelerations
    (:func:`partner_rates`), and normal ``moving_orientation * normalize(S_u x S_v)``
    (into B).  Its second derivatives are accurate to :math:`O(h^4)` with
    ``h = duration / steps`` when ``roll_along`` ran with ``substeps >= 2`` (to
    :math:`O(h^3)` with one substep), so with ``spin=0`` its geodesic curvature
    equals that of A's path, :math:`k_g' = k_g` (eq. 17), to that order between the
    samples and to rounding at them (the module notes give measured errors).

    Use it to check a designed motion independently: a
    ``rolljax.Contact(rolljax.curve_on_surface(fixed_surface, fixed_path), partner)``
    has the state ``(t, t)`` when rolled at the speed of A's path, and its spin
    ``omega_z`` (:func:`rolljax.angular_velocity_frame`) is the prescribed ``spin``.

    Args:
        fixed_surface, fixed_path, moving_surface: as given to ``roll_along``.
        trajectory: the :class:`~rolljax.ForwardTrajectory` it returned.
        spin, fixed_orientation, moving_orientation: as given to ``roll_along``.

    Returns:
        A :class:`~rolljax.Curve` on B (B's coordinates) with ``surface`` set to
        ``moving_surface`` and ``path`` to the interpolant, for ``t`` in
        ``[0, duration]``.  Differentiable in the trajectory's samples.

    Raises:
        TypeError: if ``trajectory`` is not a ``ForwardTrajectory``.
        ValueError: in eager calls, if the recomputed rates do not match
            ``trajectory.uv_moving_rate`` (the arguments are not those of the
            ``roll_along`` call), or ``fixed_path(time)`` does not match
            ``trajectory.uv_fixed``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths
        >>> plane, ball, line = surfaces.plane(), surfaces.sphere(1.0), paths.line([0.0, 0.0], [1.0, 0.0])
        >>> traj = rolljax.roll_along(plane, line, ball, jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2, 2.0, 8)
        >>> partner = rolljax.partner_curve(plane, line, ball, traj)
        >>> inv = rolljax.invariants(partner, 0.7)    # the equator of the unit ball: kg' = 0, kn' = 1
        >>> [round(float(x), 4) + 0.0 for x in inv[:3]]
        [1.0, 0.0, 1.0]
    """
    if not isinstance(trajectory, ForwardTrajectory):
        raise TypeError(
            f"`trajectory` must be the rolljax.ForwardTrajectory returned by rolljax.roll_along, "
            f"got {type(trajectory).__name__}."
        )
    _checks.check_callable(fixed_path, "fixed_path")
    concrete = _checks.is_concrete(trajectory)
    eps = 1e3 * _checks.machine_eps(trajectory.time.dtype)  # a few hundred roundings
    if concrete:
        path_values = np.asarray(jax.vmap(fixed_path)(trajectory.time))
        off = float(np.max(np.abs(path_values - np.asarray(trajectory.uv_fixed))))
        if not off <= eps * (1.0 + float(np.max(np.abs(path_values)))):
            raise ValueError(
                f"`fixed_path(trajectory.time)` differs from `trajectory.uv_fixed` by {off:.3g}: pass the path of "
                "the rolljax.roll_along call that returned `trajectory`."
            )
    rates, accelerations = partner_rates(fixed_surface, fixed_path, moving_surface, trajectory, spin=spin,
                                         fixed_orientation=fixed_orientation, moving_orientation=moving_orientation)
    if concrete:
        given = np.asarray(trajectory.uv_moving_rate)
        mismatch = float(np.max(np.abs(np.asarray(rates) - given)))
        if not mismatch <= eps * (1.0 + float(np.max(np.abs(given)))):
            raise ValueError(
                f"the rates recomputed from the arguments differ from `trajectory.uv_moving_rate` by {mismatch:.3g}: "
                "pass the surfaces, path, spin and orientations of the rolljax.roll_along call that returned "
                "`trajectory`."
            )
    path = hermite_path(trajectory.time, trajectory.uv_moving, rates, accelerations)
    return curve_on_surface(moving_surface, path, moving_orientation)
