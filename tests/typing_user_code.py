"""User code for the type check of tests/test_typing.py (not a test module, and never run).

It calls rolljax's public API the way README.md and docs/*.md do, and states with
``assert_type`` what a type checker must infer for the key results.  tests/test_typing.py runs
basedpyright on this file and requires no error: a wrong annotation in a public signature (a parameter
that refuses what the README passes, a return type that is not the documented one) fails it.
Everything sits inside functions, so importing the module (pytest's doctest collection does)
runs nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import jax
import jax.numpy as jnp

import rolljax
from rolljax import examples, losses, paths, surfaces

if TYPE_CHECKING:
    from typing_extensions import assert_type  # typing.assert_type from Python 3.11 on


def ten_line_example() -> None:
    jax.config.update("jax_enable_x64", True)
    fixed = rolljax.curve_on_surface(surfaces.torus(2.0, 0.7), paths.line([0.2, 0.3], [0.35, 0.6]))
    moving = rolljax.curve_on_surface(surfaces.sphere(0.4), lambda t: jnp.stack([1.5 + 0.3 * jnp.sin(t), 0.8 * t]),
                                      orientation=-1)
    contact = rolljax.Contact(fixed, moving)
    assert_type(fixed, rolljax.Curve)
    assert_type(contact, rolljax.Contact)

    omega = rolljax.angular_velocity(contact, jnp.array([0.0, 0.0]), 1.0)
    assert_type(omega, jax.Array)
    wx, wy, wz = rolljax.angular_velocity_contact(contact, jnp.array([0.0, 0.0]), 1.0)
    rolling, spinning = rolljax.angular_velocity_parts(contact, jnp.array([0.0, 0.0]), 1.0)
    assert_type(rolling, jax.Array)
    traj = rolljax.roll(contact, jnp.array([0.0, 0.0]), lambda t: 1.0 + 0.3 * jnp.sin(t), duration=3.0, steps=300)
    assert_type(traj, rolljax.Trajectory)
    assert_type(traj.rotation, jax.Array)
    assert_type(traj.quaternion, jax.Array)
    errors = rolljax.rolling_errors(contact, jnp.array([0.0, 0.0]), 1.0, duration=3.0, steps=300)
    assert_type(errors, rolljax.RollingErrors)
    assert float(errors.slip.max()) < 1e-9

    kin = rolljax.kinematics(contact, jnp.array([0.0, 0.0]), 1.0)
    assert_type(kin, rolljax.Kinematics)
    rotation, translation = rolljax.moving_pose(contact, jnp.array([0.0, 0.0]))
    velocity = rolljax.point_velocity(contact, jnp.array([0.0, 0.0]), 1.0, jnp.zeros(3))
    assert_type(velocity, jax.Array)
    frame = rolljax.darboux_frame(fixed, 0.0)
    assert_type(frame, rolljax.Frame)
    inv = rolljax.invariants(fixed, 0.0)
    assert_type(inv, rolljax.Invariants)
    assert_type(rolljax.induced_invariants(contact, jnp.array([0.0, 0.0])), rolljax.InducedInvariants)


def batching() -> None:
    def omega(v0: float | jax.Array, state: jax.Array) -> jax.Array:
        return rolljax.angular_velocity(rolljax.examples.viviani_paraboloid(1.0, v0), state, 1.0)

    states = jnp.stack([jnp.linspace(0.0, 3.0, 1000), jnp.linspace(-1.0, 1.0, 1000)], -1)
    w = jax.jit(jax.vmap(omega, in_axes=(None, 0)))(0.5, states)
    dw_dv0 = jax.jacfwd(omega)(0.5, states[0])
    contact = examples.viviani_paraboloid(1.0, 0.5)
    kin = jax.jit(jax.vmap(lambda s: rolljax.kinematics(contact, s, 1.0)))(states)
    del w, dw_dv0, kin


def higher_order() -> None:
    contact = examples.viviani_paraboloid(1.0, 0.5)
    assert_type(contact, rolljax.Contact)
    d = rolljax.motion_derivatives(contact, jnp.array([0.3, 0.2]), lambda t: 1.0 + 0.3 * jnp.sin(t), order=6)
    assert_type(d, rolljax.MotionDerivatives)
    print(d.omega.shape, d.rotation.shape)
    x = rolljax.point_derivatives(contact, jnp.array([0.3, 0.2]), 1.0, jnp.zeros(3), order=3)
    assert_type(x, jax.Array)
    assert jnp.allclose(x[1], rolljax.point_velocity(contact, jnp.array([0.3, 0.2]), 1.0, jnp.zeros(3)))


def design() -> None:
    s = jnp.linspace(0.0, 3.0, 50)
    start = jnp.array([0.3, 0.2])

    def kinematics(p: jax.Array) -> rolljax.Kinematics:
        contact = examples.viviani_paraboloid(p[0], p[1])
        return losses.kinematics_at(contact, rolljax.paired_states(contact, start, s))

    target = kinematics(jnp.array([1.3, 0.7])).omega
    result = rolljax.fit(lambda p: losses.omega_tracking(kinematics(p), target), jnp.array([1.0, 0.2]))
    assert_type(result, rolljax.FitResult)
    assert_type(result.converged, bool | jax.Array)
    assert result.converged and jnp.allclose(result.params, jnp.array([1.3, 0.7]), rtol=1e-6)


def forward() -> None:
    c0 = rolljax.ContactPoint(uv_fixed=jnp.zeros(2), uv_moving=jnp.array([jnp.pi / 2, 0.0]),
                              angle=jnp.asarray(jnp.pi / 2))
    traj = rolljax.roll_forward(surfaces.plane(), surfaces.sphere(1.0), c0,
                                omega=lambda t: jnp.array([0.0, 1.0, 0.0]), duration=1.0, steps=100)
    assert_type(traj, rolljax.ForwardTrajectory)  # a ContactPoint on two charts gives a ForwardTrajectory
    assert_type(traj.uv_fixed, jax.Array)
    assert_type(traj.point_fixed, jax.Array)  # every drive fills the common fields
    assert_type(traj.normal[-1] @ traj.direction[-1], jax.Array)
    assert_type(traj.steps_accepted, jax.Array | None)  # None from a VectorField's trajectory
    assert_type(rolljax.qpos(traj), jax.Array)  # docs/interop.md: MuJoCo's free-joint coordinates
    assert_type(traj.save("ball.npz"), None)
    pose = traj.rotation, traj.translation, traj.speed, traj.direction, traj.rcond

    along = rolljax.roll_along(surfaces.plane(), paths.circle([0.0, 0.0], 2.0, rate=0.5), surfaces.sphere(1.0),
                               uv_moving0=jnp.array([jnp.pi / 2, 0.0]), angle0=jnp.pi / 2,
                               duration=4 * jnp.pi, steps=800)
    assert_type(along, rolljax.ForwardTrajectory)
    partner = along.uv_moving, along.uv_moving_rate

    del pose, partner
    ball = surfaces.implicit_sphere(0.4)
    assert_type(ball, rolljax.ImplicitSurface)
    assert_type(rolljax.partner_curve(surfaces.plane(), paths.circle([0.0, 0.0], 2.0, rate=0.5), surfaces.sphere(1.0),
                                      along), rolljax.Curve)


def which_trajectory(any_surface: rolljax.ImplicitSurface | Callable[[jax.Array], jax.Array]) -> None:
    """roll_forward and roll_along give a Motion for chart-free starts or level sets, else a ForwardTrajectory."""
    plane, ball, omega = surfaces.plane(), surfaces.sphere(1.0), jnp.array([0.0, 1.0, 0.0])
    c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), jnp.asarray(jnp.pi / 2))
    ambient = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -1.0]), jnp.eye(3))
    level = surfaces.implicit_sphere(1.0)
    assert_type(rolljax.roll_forward(plane, ball, c0, omega, 1.0, 10), rolljax.ForwardTrajectory)
    assert_type(rolljax.roll_forward(plane, ball, ambient, omega, 1.0, 10), rolljax.Motion)
    assert_type(rolljax.roll_forward(plane, level, c0, omega, 1.0, 10), rolljax.Motion)
    assert_type(rolljax.roll_forward(surfaces.implicit_plane(), ball, ambient, omega, 1.0, 10), rolljax.Motion)
    assert_type(rolljax.roll_forward(any_surface, ball, c0, omega, 1.0, 10), rolljax.ForwardTrajectory | rolljax.Motion)
    line = paths.line([0.0, 0.0], [1.0, 0.0])
    assert_type(rolljax.roll_along(plane, line, ball, c0.uv_moving, jnp.pi / 2, 1.0, 10), rolljax.ForwardTrajectory)
    assert_type(rolljax.roll_along(plane, line, level, jnp.zeros(3), jnp.pi / 2, 1.0, 10), rolljax.Motion)
    # an array angle0 may be a rotation (3, 3), which runs the chart-free form
    assert_type(rolljax.roll_along(plane, line, ball, c0.uv_moving, jnp.eye(3), 1.0, 10),
                rolljax.ForwardTrajectory | rolljax.Motion)
    motion = rolljax.roll_forward(plane, ball, ambient, omega, 1.0, 10)
    assert_type(motion.coordinates_moving, jax.Array)
    assert_type(rolljax.qpos(motion), jax.Array)


def files_and_curves() -> None:
    """docs/interop.md: a saved trajectory read back, and a trajectory's contact curves."""
    traj = rolljax.roll(examples.disk_on_plane(1.0, 0.5), jnp.zeros(2), 1.0, 2.0, 20)
    traj.save("disk.npz")
    back = rolljax.load("disk.npz")
    assert_type(back, rolljax.Trajectory | rolljax.ForwardTrajectory | rolljax.Motion)
    assert_type(back.rotation, jax.Array)  # a field every trajectory type has
    assert_type(back.quaternion, jax.Array)
    if isinstance(back, rolljax.Trajectory):
        assert_type(back.state, jax.Array)
    fixed, moving = rolljax.contact_curves(surfaces.plane(), surfaces.sphere(1.0), back)
    assert_type(fixed, rolljax.Curve)
    assert_type(rolljax.invariants(moving, 0.5), rolljax.Invariants)


def vector_fields() -> None:
    """docs/diffrax.md: each drive's state ODE, with the way back to its trajectory type."""
    field = rolljax.roll_vector_field(examples.disk_on_plane(1.0, 0.5), 1.0)
    assert_type(field, rolljax.VectorField[rolljax.Trajectory])
    ts = jnp.linspace(0.0, 1.0, 5)
    traj = field.trajectory(ts, jnp.zeros((5, 2)))
    assert_type(traj, rolljax.Trajectory)
    assert_type(traj.sigma, jax.Array)
    forward = rolljax.roll_forward_vector_field(surfaces.plane(), surfaces.sphere(1.0), jnp.array([0.0, 1.0, 0.0]))
    assert_type(forward, rolljax.VectorField[rolljax.ForwardTrajectory | rolljax.Motion])
    along = rolljax.roll_along_vector_field(surfaces.plane(), paths.line([0.0, 0.0], [1.0, 0.0]), surfaces.sphere(1.0))
    assert_type(along.trajectory, Callable[..., rolljax.ForwardTrajectory | rolljax.Motion])
