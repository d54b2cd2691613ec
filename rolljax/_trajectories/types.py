"""The three trajectory types, one per kind of drive state, with the fields every drive shares.

Every type carries ``time``, ``rotation``, ``translation``, ``omega``, ``point_fixed``, ``point_moving``,
``normal``, ``speed``, ``direction``, ``regular`` and the integrator's ``steps_accepted``,
``steps_rejected`` and ``error_estimate``, each with a leading axis of samples, plus its drive's own
state: :class:`Trajectory` (``roll``: the curve parameters ``[t_fixed, t_moving]`` and ``sigma``),
:class:`ForwardTrajectory` (``roll_forward`` / ``roll_along`` on charts: ``uv`` on both charts and the
frame angle) and :class:`Motion` (the chart-free drives: the contact coordinates in ambient form).

Each is a NamedTuple of its fields (so positional construction, unpacking and pytrees work as for any
tuple) with the methods of :class:`~rolljax._trajectories.methods.TrajectoryMethods`: ``quaternion``,
B's orientation as continuous unit quaternions ``(n, 4)``, ``(w, x, y, z)``; ``save(path)``, to
``.npz`` (every field, read back by :func:`rolljax.load`) or ``.csv``.  :func:`rolljax.qpos` gives
MuJoCo's free-joint coordinates and :func:`rolljax.contact_curves` the contact curves on A and B.

Conventions (all drives): ``x_A = rotation @ x_B + translation``; ``omega`` is B's spatial angular
velocity in A's coordinates, ``R(t + dt) = exp(dt [omega]) R(t)``; the common normal points out of A
and into B.
"""

from __future__ import annotations

from typing import NamedTuple, cast

import jax

from .methods import TrajectoryMethods

Array = jax.Array

# The default of the fields every drive fills (so they are typed ``Array``): None, which only the short
# positional constructors leave in place.  The integrator's fields are ``Array | None``: the trajectories of
# :class:`~rolljax.VectorField` (solved by another integrator) leave them None.
_FILLED_BY_EVERY_DRIVE = cast(Array, None)


class _TrajectoryFields(NamedTuple):
    # the fields of :class:`Trajectory` (documented there)

    time: Array
    state: Array
    rotation: Array
    translation: Array
    omega: Array
    sigma: Array
    # the fields every drive's trajectory has; defaults keep the six-field constructor working
    point_fixed: Array = _FILLED_BY_EVERY_DRIVE
    point_moving: Array = _FILLED_BY_EVERY_DRIVE
    normal: Array = _FILLED_BY_EVERY_DRIVE
    regular: Array = _FILLED_BY_EVERY_DRIVE
    direction: Array = _FILLED_BY_EVERY_DRIVE
    # what the integrator did (every drive)
    steps_accepted: Array | None = None
    steps_rejected: Array | None = None
    error_estimate: Array | None = None


class Trajectory(_TrajectoryFields, TrajectoryMethods):
    """A sampled rolling motion; every field has a leading axis of ``steps + 1`` samples.

    Attributes:
        time: ``(n,)``, from 0 to ``duration``, the start included.
        state: ``(n, 2)``, the contact state ``[t_fixed, t_moving]``.
        rotation: ``(n, 3, 3)``, B's orientation (``x_A = rotation @ x_B + translation``).
        translation: ``(n, 3)``.
        omega: ``(n, 3)``, B's angular velocity in A's coordinates, eq. (16).
        sigma: ``(n,)``, the rolling speed ``ds/dt`` at each sample.
        point_fixed: ``(n, 3)``, the contact point on A (on L), in A's coordinates.
        point_moving: ``(n, 3)``, the contact point on B (on L'), in B's coordinates.
        normal: ``(n, 3)``, the common unit normal ``e3`` (out of A, into B), in A's coordinates.
        regular: ``(n,)`` bool, False from the first sample at which either curve's normal
            vanished or reversed between two samples (a curve built on a chart that stepped
            over a pole, where the normal of ``S_u x S_v`` flips); eager calls raise there.
        direction: ``(n, 3)``, the rolling direction ``e1`` (the unit tangent of L, in A's
            coordinates), so that the contact point on A moves with velocity ``sigma * direction``.
        steps_accepted: ``(n,)`` int, the integrator's accepted steps to reach each sample (the
            step that covers it included; ``i * substeps`` for fixed steps).
        steps_rejected: ``(n,)`` int, its rejected step attempts so far (0 for fixed steps).
        error_estimate: ``(n,)``, with ``rtol``/``atol``: the sum of the local error estimates
            ``max |y5 - y4|`` of the accepted steps so far, in the state's units (an estimate, in
            practice an upper bound, of the state's error; ``inf`` from a sample the integration did
            not reach); 0 for fixed steps, for which RK4 makes no estimate.  These three are None in
            the trajectory of a :class:`~rolljax.VectorField` (solved by another integrator).

    ``speed`` is ``sigma`` under the name the other trajectory types use.

    Methods: ``quaternion`` and ``save(path)`` (:class:`~rolljax._trajectories.methods.TrajectoryMethods`);
    :func:`rolljax.qpos` and :func:`rolljax.contact_curves` take any trajectory.
    """

    __slots__ = ()

    @property
    def speed(self) -> Array:
        """``(n,)``, the rolling speed ``sigma = ds/dt`` (the ``speed`` of the other trajectory types)."""
        return self.sigma


class _ForwardTrajectoryFields(NamedTuple):
    # the fields of :class:`ForwardTrajectory` (documented there)

    time: Array
    uv_fixed: Array
    uv_moving: Array
    angle: Array
    rotation: Array
    translation: Array
    omega: Array
    velocity: Array
    speed: Array
    direction: Array
    uv_fixed_rate: Array
    uv_moving_rate: Array
    angle_rate: Array
    rcond: Array
    # the fields every drive's trajectory has; defaults keep the fourteen-field constructor working
    point_fixed: Array = _FILLED_BY_EVERY_DRIVE
    point_moving: Array = _FILLED_BY_EVERY_DRIVE
    normal: Array = _FILLED_BY_EVERY_DRIVE
    slip: Array = _FILLED_BY_EVERY_DRIVE
    regular: Array = _FILLED_BY_EVERY_DRIVE
    # what the integrator did (every drive)
    steps_accepted: Array | None = None
    steps_rejected: Array | None = None
    error_estimate: Array | None = None


class ForwardTrajectory(_ForwardTrajectoryFields, TrajectoryMethods):
    """A sampled rolling motion; every field has a leading axis of ``steps + 1`` samples.

    Attributes:
        time: ``(n,)``, from 0 to ``duration``.
        uv_fixed: ``(n, 2)``, the contact path on A (parameters).
        uv_moving: ``(n, 2)``, the contact path on B (parameters).
        angle: ``(n,)``, the relative angle ``psi`` (continuous, not wrapped).
        rotation: ``(n, 3, 3)``, B's orientation, ``x_A = rotation @ x_B + translation``.
        translation: ``(n, 3)``.
        omega: ``(n, 3)``, B's angular velocity relative to A, in A's coordinates.
        velocity: ``(n, 3)``, the contact point's velocity on A, in A's coordinates
            (``rotation.T @ velocity`` is its velocity on B, in B's coordinates).
        speed: ``(n,)``, the rolling speed ``sigma = |velocity| = ds/dt >= 0``.
        direction: ``(n, 3)``, the rolling direction ``e1 = velocity / speed`` (A's
            coordinates); the zero vector where the contact is at rest.
        uv_fixed_rate, uv_moving_rate: ``(n, 2)``, ``d uv / dt`` on A and on B
            (with the samples they give a cubic Hermite interpolant of the paths).
        angle_rate: ``(n,)``, ``d psi / dt``.
        rcond: ``(n,)``, how far the relative curvature ``S_B - S_A`` is from
            singular (see :class:`RelativeCurvature`); :func:`roll_forward` needs
            it above 1e-10 (float64).
        point_fixed: ``(n, 3)``, the contact point on A, in A's coordinates.
        point_moving: ``(n, 3)``, the contact point on B, in B's coordinates.
        normal: ``(n, 3)``, the common unit normal (out of A, into B), in A's coordinates.
        slip: ``(n, 3)``, the slip velocity (B's material point at the contact relative to A,
            A's coordinates); zero for rolling without slip.
        regular: ``(n,)`` bool, False from the first sample at which a chart became singular:
            its Jacobian ``[S_u, S_v]`` lost rank (``sigma_min / sigma_max <= sqrt(eps)``, a
            contact at a pole) or its normal reversed, between two samples or at an RK4 stage of
            the steps in between (a motion that stepped over a pole, or stalled short of it); eager
            calls raise there instead.
        steps_accepted, steps_rejected, error_estimate: ``(n,)``, what the integrator did to reach
            each sample, as in :class:`~rolljax.Trajectory` (the error estimate is of the integrated
            state, ``(uv_fixed, uv_moving, angle)``, or ``(uv_moving, angle)`` for :func:`roll_along`).

    Methods: ``quaternion`` and ``save(path)`` (:class:`~rolljax._trajectories.methods.TrajectoryMethods`);
    :func:`rolljax.qpos` and :func:`rolljax.contact_curves` take any trajectory.
    """

    __slots__ = ()


class _MotionFields(NamedTuple):
    # the fields of :class:`Motion` (documented there)

    time: Array
    rotation: Array
    translation: Array
    omega: Array
    point_fixed: Array
    point_moving: Array
    normal: Array
    velocity: Array
    speed: Array
    direction: Array
    slip: Array
    rcond: Array
    regular: Array
    coordinates_fixed: Array
    coordinates_moving: Array
    # what the integrator did; defaults keep the fifteen-field constructor working
    steps_accepted: Array | None = None
    steps_rejected: Array | None = None
    error_estimate: Array | None = None


class Motion(_MotionFields, TrajectoryMethods):
    """A sampled motion of B on A; every field has a leading axis of ``steps + 1`` samples.

    The fields every drive has in common, plus the state of the chart-free drive.

    Attributes:
        time: ``(n,)``, from 0 to ``duration``.
        rotation: ``(n, 3, 3)``, B's orientation, ``x_A = rotation @ x_B + translation``.
        translation: ``(n, 3)``.
        omega: ``(n, 3)``, B's angular velocity relative to A, in A's coordinates (the spatial
            rate: ``d rotation/dt = [omega]_x rotation``).
        point_fixed: ``(n, 3)``, the contact point on A, in A's coordinates.
        point_moving: ``(n, 3)``, the contact point on B, in B's coordinates.
        normal: ``(n, 3)``, the common unit normal (out of A, into B), in A's coordinates.
        velocity: ``(n, 3)``, the contact point's velocity on A, in A's coordinates.
        speed: ``(n,)``, ``|velocity|``, the rolling speed ``sigma``.
        direction: ``(n, 3)``, ``velocity / speed`` (zero where the contact is at rest).
        slip: ``(n, 3)``, the slip velocity (tangential part), A's coordinates.
        rcond: ``(n,)``, how far the relative curvature is from singular
            (:class:`~rolljax.RelativeCurvature`).
        regular: ``(n,)`` bool, False from the first sample at which a chart became singular
            (always True on implicit surfaces whose gradient does not vanish).
        coordinates_fixed: ``(n, k)``, the state's contact coordinates on A (``uv`` on a chart,
            the point on an implicit surface).
        coordinates_moving: ``(n, k)``, the same on B.
        steps_accepted, steps_rejected, error_estimate: ``(n,)``, what the integrator did to reach
            each sample, as in :class:`~rolljax.Trajectory` (the error estimate is of the state
            before each step's projection: the contact coordinates and, entrywise, the rotation).

    Methods: ``quaternion`` and ``save(path)`` (:class:`~rolljax._trajectories.methods.TrajectoryMethods`);
    :func:`rolljax.qpos` and :func:`rolljax.contact_curves` take any trajectory.
    """

    __slots__ = ()
