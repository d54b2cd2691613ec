r"""Any drive's motion as the paper's pair of contact curves: smooth curves on A and on B, parameterized by time.

The paper's direction (:func:`rolljax.roll`, :func:`rolljax.kinematics`) starts from two contact
curves L on A and L' on B; the forward drives (:func:`rolljax.roll_forward`,
:func:`rolljax.roll_along`, both forms) end with samples of where the contact went.
:func:`contact_curves` closes the loop: from the samples of a trajectory it builds L and L' as
:class:`~rolljax.Curve` objects parameterized by the time of the motion, so that
``Contact(L, L')`` at state ``(t, t)`` rolled at the trajectory's speed reproduces the motion (eq. 16
from the curves' invariants gives the trajectory's omega) and every quantity of the paper
(invariants, induced invariants, derivatives of any order) can be evaluated along any motion.

**Interpolation.**  The invariants of L need its second derivatives (the geodesic curvature
:math:`k_g = \ddot{x} \cdot e_2 / \sigma^2` enters the spin, eq. 17), so the contact coordinates
``y`` (``uv`` on a chart, the point on a level set) are interpolated by the piecewise quintic Hermite
polynomial of :func:`rolljax.paths.hermite` through the samples, their rates and their accelerations
(:math:`C^2`).  The trajectories carry positions and rates; the acceleration at sample ``i`` is the
second derivative of the quintic through the positions and rates of three neighbouring samples
(step ``h``):

.. math::
    \ddot y_i = \frac{2(y_{i-1} - 2 y_i + y_{i+1})}{h^2} - \frac{\dot y_{i+1} - \dot y_{i-1}}{2h},
    \qquad
    \ddot y_0 = \frac{-\tfrac{23}{2} y_0 + 8 y_1 + \tfrac72 y_2}{h^2} - \frac{6\dot y_0 + 8\dot y_1
    + \dot y_2}{h},

(and the mirror image at the last sample), exact for quintics, so in error by :math:`O(h^4)` for
smooth data.  The samples themselves carry the integrator's error; neighbouring samples differ from
one exact solution by RK4's local error :math:`O(h^5/k^4)` (``k`` substeps), which this formula turns
into :math:`O(h^3/k^4)` in the acceleration: use ``substeps >= 2`` where curvatures matter.  On a
level set the interpolated point is put back on the surface by Newton steps
(:func:`rolljax._geometry.surface.project`), a smooth map, so the curve stays :math:`C^2` and on the surface.

Rates per trajectory type: a :class:`~rolljax.ForwardTrajectory` carries ``uv_fixed_rate`` and
``uv_moving_rate``; a :class:`~rolljax.Motion` carries A's contact velocity ``velocity`` and
``slip``, and B's contact moves with ``rotation^T (velocity - slip)`` (docs/forward.md); on a chart
these become ``uv`` rates through the chart's Jacobian (least squares, exact for tangent vectors).  A
:class:`~rolljax.Trajectory` of :func:`rolljax.roll` was made from two curves already: its contact
curves are those curves composed with the interpolated state, ``L(t_A(t))`` and ``L'(t_B(t))``, with
state rates ``sigma / |L'|``; their invariants are exact at every ``t`` (invariants do not depend on
the parameterization) and only the time at which a point is reached is interpolated.

For a :func:`rolljax.roll_along` motion, :func:`rolljax.partner_curve` builds the same curve on B
from exact accelerations (one Jacobian-vector product of the drive's rates per sample, so it needs
the drive's arguments); :func:`contact_curves` needs only the trajectory, and its accelerations are
the three-sample formula's.

Conventions: the curves' normals are the drive's: A's out of A (``fixed_orientation``), B's into B
(``moving_orientation``); L is in A's coordinates, L' in B's.  With slip the curves still describe
where the contact went, but their speeds differ (B's is ``|velocity - slip|``), so they are not a
rolling pair at state ``(t, t)``.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._contact.arclength import speed
from .._geometry.curve import Curve, as_curve, curve_on_surface
from .._geometry.surface import check_surface, is_implicit, local_geometry, project
from ..paths import hermite
from .types import ForwardTrajectory, Motion, Trajectory

Array = jax.Array


def sample_accelerations(times: Array, values: Array, rates: Array) -> Array:
    """Second derivatives ``(n, d)`` at uniform samples from positions and rates (the module's formula).

    ``n >= 3``; exact for quintics.
    """
    h = times[1] - times[0]
    inner = 2.0 * (values[:-2] - 2.0 * values[1:-1] + values[2:]) / h**2 - (rates[2:] - rates[:-2]) / (2.0 * h)
    first = (-11.5 * values[0] + 8.0 * values[1] + 3.5 * values[2]) / h**2 - (
        6.0 * rates[0] + 8.0 * rates[1] + rates[2]) / h
    last = (3.5 * values[-3] + 8.0 * values[-2] - 11.5 * values[-1]) / h**2 + (
        rates[-3] + 8.0 * rates[-2] + 6.0 * rates[-1]) / h
    return jnp.concatenate([first[None], inner, last[None]], axis=0)


def _path(times: Array, values: Array, rates: Array):
    return hermite(times, values, rates, sample_accelerations(times, values, rates))


def _on_surface(surface: Any, times: Array, values: Array, rates: Array, orientation: int, name: str) -> Curve:
    """The contact curve on one surface from samples of its contact coordinates and their rates."""
    path = _path(times, values, rates)
    if not is_implicit(surface):
        return curve_on_surface(surface, path, orientation)
    def point(t: Array) -> Array:
        return project(surface, path(t), name)

    def normal(t: Array) -> Array:
        return local_geometry(surface, point(t), orientation, name).frame[:, 2]

    return Curve(point=point, normal=normal)


def _chart_rates(surface: Any, uv: Array, velocity: Array, name: str) -> Array:
    """``uv`` rates ``(n, 2)`` of tangent velocities ``(n, 3)`` on a chart: least squares through ``[S_u, S_v]``."""

    def one(x: Array, v: Array) -> Array:
        jac = local_geometry(surface, x, 1, name).jac
        return jnp.linalg.solve(jac.T @ jac, jac.T @ v)

    return jax.vmap(one)(uv, velocity)


def _check_samples(times: Array) -> None:
    if times.ndim != 1:
        raise ValueError(
            f"`trajectory` must be one motion (fields with a leading sample axis), got `time` of shape {times.shape}: "
            "build the curves of a batch under jax.vmap."
        )
    if times.shape[0] < 3:
        raise ValueError(f"`trajectory` must have at least 3 samples (steps >= 2), got {times.shape[0]}.")
    if _checks.is_concrete(times):
        t = np.asarray(times)
        d = np.diff(t)
        if not (np.all(d > 0) and np.max(np.abs(d - d[0])) <= 1e3 * np.finfo(t.dtype).eps * max(1.0, abs(t[-1]))):
            raise ValueError("`trajectory.time` must be uniform and increasing, as every drive samples it.")


def contact_curves(fixed: Any, moving: Any, trajectory: Trajectory | ForwardTrajectory | Motion, *,
                   fixed_orientation: int = 1, moving_orientation: int = -1) -> tuple[Curve, Curve]:
    r"""The contact curves L on A and L' on B of a sampled motion, as curves parameterized by time.

    Args:
        fixed: what the drive was given for A: its surface (a chart or an
            :class:`~rolljax.ImplicitSurface`) for a :class:`~rolljax.ForwardTrajectory` or a
            :class:`~rolljax.Motion`; the contact curve L (a :class:`~rolljax.Curve`, i.e.
            ``contact.fixed``) for a :class:`~rolljax.Trajectory` of :func:`rolljax.roll`.
        moving: the same for B.
        trajectory: the trajectory, one motion (no batch axes; use ``jax.vmap`` for a batch), with
            uniform samples and at least 3 of them.
        fixed_orientation, moving_orientation: the drive's orientations (``+1`` / ``-1`` by
            default: A's normal out of A, B's into B); for a ``Trajectory``, whose curves carry
            their normals, they must be left at their defaults.

    Returns:
        ``(L, L')``: :class:`~rolljax.Curve` objects on A (A's coordinates) and on B (B's), defined
        for ``t`` in ``[0, duration]`` (extended polynomially outside), with
        ``L(time[i]) = point_fixed[i]`` and ``L'(time[i]) = point_moving[i]`` and the trajectory's
        rates at the samples.  ``rolljax.Contact(L, L')`` at state ``(t, t)`` and rolling speed
        ``trajectory.speed`` gives the trajectory's omega (eq. 16) to the interpolation's accuracy
        (the module notes).  Differentiable in the trajectory's samples.  The accelerations at
        the samples come from the three-sample formula (the module notes); for a
        :func:`rolljax.roll_along` motion, :func:`rolljax.partner_curve` builds B's curve from
        exact ones instead (it needs the drive's arguments).

    ``fixed`` and ``moving`` are not called ``fixed_surface``/``moving_surface``, as in the drives,
    because for a ``Trajectory`` they are the contact curves.

    Raises:
        TypeError: if ``trajectory`` is not one of the three trajectory types, or ``fixed`` /
            ``moving`` is not a surface (a curve, for a ``Trajectory``).
        ValueError: on a batched trajectory, fewer than 3 samples, (eagerly) non-uniform times, or an
            orientation other than the default with a ``Trajectory``.

    Example:
        >>> import jax, jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> plane, ball = surfaces.plane(), surfaces.sphere(1.0)
        >>> start = rolljax.ContactPoint(jnp.zeros(2), jnp.array([1.0, 0.5]), 0.0)
        >>> traj = rolljax.roll_forward(plane, ball, start, jnp.array([0.0, 1.0, 0.3]), 1.0, 20)
        >>> fixed, moving = rolljax.contact_curves(plane, ball, traj)
        >>> omega = rolljax.angular_velocity(rolljax.Contact(fixed, moving), jnp.array([0.5, 0.5]), traj.speed[10])
        >>> bool(jnp.allclose(omega, traj.omega[10], atol=1e-6))
        True
    """
    if not isinstance(trajectory, (Trajectory, ForwardTrajectory, Motion)):
        raise TypeError(
            "`trajectory` must be a rolljax.Trajectory, ForwardTrajectory or Motion (what roll, roll_forward and "
            f"roll_along return), got {type(trajectory).__name__}."
        )
    times = jnp.asarray(trajectory.time)
    _check_samples(times)
    if isinstance(trajectory, Trajectory):
        for value, default, name in ((fixed_orientation, 1, "fixed_orientation"),
                                     (moving_orientation, -1, "moving_orientation")):
            if _checks.check_orientation(value, name) != default:
                raise ValueError(f"`{name}` must be left at its default for a rolljax.Trajectory (its curves carry "
                                 f"their normals), got {value!r}.")
        return _curves_of_curves(fixed, moving, trajectory)
    check_surface(fixed, "fixed")
    check_surface(moving, "moving")
    fixed_orientation = _checks.check_orientation(fixed_orientation, "fixed_orientation")
    moving_orientation = _checks.check_orientation(moving_orientation, "moving_orientation")
    if isinstance(trajectory, ForwardTrajectory):
        ya, ra = trajectory.uv_fixed, trajectory.uv_fixed_rate
        yb, rb = trajectory.uv_moving, trajectory.uv_moving_rate
    else:
        ya, yb = trajectory.coordinates_fixed, trajectory.coordinates_moving
        va = trajectory.velocity
        vb = jnp.einsum("nji,nj->ni", trajectory.rotation, va - trajectory.slip)
        ra = va if is_implicit(fixed) else _chart_rates(fixed, ya, va, "fixed")
        rb = vb if is_implicit(moving) else _chart_rates(moving, yb, vb, "moving")
    return (_on_surface(fixed, times, ya, ra, fixed_orientation, "fixed"),
            _on_surface(moving, times, yb, rb, moving_orientation, "moving"))


def _curves_of_curves(fixed: Any, moving: Any, trajectory: Trajectory) -> tuple[Curve, Curve]:
    """``L(t_A(t))`` and ``L'(t_B(t))`` for a trajectory of :func:`rolljax.roll`."""
    fixed = as_curve(fixed, "fixed")
    moving = as_curve(moving, "moving")
    state, sigma = trajectory.state, trajectory.sigma
    rates = jnp.stack([sigma / jax.vmap(lambda t: speed(fixed, t))(state[:, 0]),
                       sigma / jax.vmap(lambda t: speed(moving, t))(state[:, 1])], axis=1)
    path = _path(trajectory.time, state, rates)

    def along(curve: Curve, i: int) -> Curve:
        return Curve(point=lambda t: curve.point(path(t)[i]), normal=lambda t: curve.normal(path(t)[i]))

    return along(fixed, 0), along(moving, 1)
