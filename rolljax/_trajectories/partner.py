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
quintic Hermite polynomial (:func:`rolljax.paths.hermite`), which is :math:`C^2` and has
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

from .. import _checks
from .._drives.forward import ForwardTrajectory, Spin, Surface, _along_problem, _as_rhs
from .._geometry.curve import Curve, curve_on_surface
from .._geometry.surface import Chart
from ..paths import hermite

Array = jax.Array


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


def partner_curve(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Chart,
                  trajectory: ForwardTrajectory, *, spin: Spin = 0.0, fixed_orientation: int = 1,
                  moving_orientation: int = -1) -> Curve:
    r"""B's contact path of a :func:`rolljax.roll_along` motion as a smooth curve on B, parameterized by time.

    ``trajectory`` is what ``roll_along(fixed_surface, fixed_path, moving_surface,
    uv_moving0, angle0, duration, steps, spin=spin, ...)`` returned; pass the same
    surfaces, path, spin and orientations here.  The curve is

    .. math:: L'(t) = S_B(p(t)),

    with :math:`p` the piecewise quintic Hermite interpolant (:func:`rolljax.paths.hermite`)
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
    ``omega_z`` (:func:`rolljax.angular_velocity_contact`) is the prescribed ``spin``.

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
    path = hermite(trajectory.time, trajectory.uv_moving, rates, accelerations)
    return curve_on_surface(moving_surface, path, moving_orientation)
