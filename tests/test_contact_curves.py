"""Every drive's trajectory as the paper's pair of contact curves (rolljax.contact_curves).

Oracles: the drive's own input. For ``roll_forward`` the prescribed omega(t) is what eq. (16) must
give from the curves' invariants at any time, not only at the samples; for ``roll`` the curves are
the given ones, so omega is exact; for ``roll_along`` with zero spin the partner has the path's
geodesic curvature (eq. 17), and ``partner_curve`` (exact accelerations) is a second reference.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rolljax
from rolljax import examples, paths, surfaces
from rolljax._contact.arclength import speed

PLANE, BALL = surfaces.plane(), surfaces.sphere(1.0)
LEVEL_PLANE, LEVEL_BALL = surfaces.implicit_plane(), surfaces.implicit_sphere(0.7)
LEVEL_ELLIPSOID = surfaces.implicit_ellipsoid(2.0, 1.5, 1.0)
START = rolljax.ContactPoint(jnp.zeros(2), jnp.array([1.0, 0.5]), 0.0)
DURATION = 2.0
# interior times, between the samples of every step count used below
TIMES = jnp.linspace(0.0, DURATION, 43)[1:-1] + 0.013


def omega_of(t):
    return jnp.array([0.3 * jnp.sin(t), 1.0, 0.3 * jnp.cos(2.0 * t)])


def _pair_omega(fixed, moving, t):
    """omega by eq. (16) from the curves at state (t, t), rolled at L's own speed (no slip)."""
    return rolljax.angular_velocity(rolljax.Contact(fixed, moving), jnp.stack([t, t]), speed(fixed, t))


@jax.jit
def _chart_errors(steps_traj_a, steps_traj_b):
    """Max |omega(t) - prescribed| at the interior times for two trajectories (one program)."""
    out = []
    for traj in (steps_traj_a, steps_traj_b):
        fixed, moving = rolljax.contact_curves(PLANE, BALL, traj)
        om = jax.vmap(lambda t, f=fixed, m=moving: _pair_omega(f, m, t))(TIMES)
        out.append(jnp.max(jnp.abs(om - jax.vmap(omega_of)(TIMES))))
    return jnp.stack(out)


@pytest.fixture(scope="module")
def chart_motions():
    return tuple(rolljax.roll_forward(PLANE, BALL, START, omega_of, DURATION, steps, substeps=4) for steps in (20, 40))


def test_forward_chart_curves_reproduce_the_prescribed_omega_between_samples_at_fourth_order(chart_motions):
    coarse, fine = chart_motions
    err_coarse, err_fine = np.asarray(_chart_errors(coarse, fine))
    assert err_fine < 1e-4  # |omega| about 1; 40 steps of 4 substeps
    assert err_coarse / err_fine > 12.0  # fourth order: 16 per halving of h
    fixed, moving = rolljax.contact_curves(PLANE, BALL, fine)
    np.testing.assert_allclose(jax.vmap(fixed.point)(fine.time), fine.point_fixed, atol=1e-14)
    np.testing.assert_allclose(jax.vmap(moving.point)(fine.time), fine.point_moving, atol=1e-14)
    # at the samples the curves' normals are the common normal: A's out of A, B's into B (same vector)
    np.testing.assert_allclose(jax.vmap(fixed.normal)(fine.time), fine.normal, atol=1e-14)
    np.testing.assert_allclose(jax.vmap(moving.normal)(fine.time),
                               jnp.einsum("nji,nj->ni", fine.rotation, fine.normal), atol=1e-12)


@pytest.fixture(scope="module")
def level_motion():
    start = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -0.7]), jnp.eye(3))
    return rolljax.roll_forward(LEVEL_PLANE, LEVEL_BALL, start, omega_of, DURATION, 40, substeps=4)


def test_chart_free_curves_stay_on_the_level_sets_and_reproduce_omega(level_motion):
    fixed, moving = rolljax.contact_curves(LEVEL_PLANE, LEVEL_BALL, level_motion)

    @jax.jit
    def check(times):
        om = jax.vmap(lambda t: _pair_omega(fixed, moving, t))(times)
        on_a = jax.vmap(lambda t: fixed.point(t)[2])(times)
        on_b = jax.vmap(lambda t: jnp.sum(moving.point(t) ** 2) - 0.49)(times)
        return jnp.max(jnp.abs(om - jax.vmap(omega_of)(times))), jnp.max(jnp.abs(on_a)), jnp.max(jnp.abs(on_b))

    err, off_a, off_b = (float(x) for x in check(TIMES))
    assert err < 2e-5
    assert off_a <= 1e-12 and off_b <= 1e-12
    np.testing.assert_allclose(jax.vmap(moving.point)(level_motion.time), level_motion.point_moving, atol=1e-12)


def test_chart_free_ball_on_an_ellipsoid_gives_a_rolling_pair():
    """On a curved A the curves' speeds agree (no slip) and eq. (16) gives the prescribed omega."""
    x0 = jnp.array([0.0, 0.0, 1.0])  # the ellipsoid's top, normal +z; the ball sits on it
    start = rolljax.AmbientContact(x0, jnp.array([0.0, 0.0, -0.7]), jnp.eye(3))
    motion = rolljax.roll_forward(LEVEL_ELLIPSOID, LEVEL_BALL, start, omega_of, 1.0, 40, substeps=4)
    fixed, moving = rolljax.contact_curves(LEVEL_ELLIPSOID, LEVEL_BALL, motion)
    times = jnp.linspace(0.0, 1.0, 21)[1:-1] + 0.011

    @jax.jit
    def evaluate(times):
        speeds = jax.vmap(lambda t: jnp.stack([speed(fixed, t), speed(moving, t)]))(times)
        return speeds, jax.vmap(lambda t: _pair_omega(fixed, moving, t))(times)

    speeds, om = evaluate(times)
    np.testing.assert_allclose(speeds[:, 0], speeds[:, 1], rtol=1e-5)
    np.testing.assert_allclose(om, jax.vmap(omega_of)(times), atol=5e-5)


def test_roll_trajectory_curves_are_the_given_curves_in_time():
    """At the samples omega is exact; between them it is the given curves' at the interpolated state, so
    it agrees with a roll four times finer at its own samples (a ball on a torus: invariants that vary)."""
    contact = examples.sphere_on_torus()
    sigma = lambda t: 1.0 + 0.3 * t  # noqa: E731
    traj = rolljax.roll(contact, jnp.array([0.0, 0.0]), sigma, DURATION, 40)
    finer = rolljax.roll(contact, jnp.array([0.0, 0.0]), sigma, DURATION, 160)
    fixed, moving = rolljax.contact_curves(contact.fixed, contact.moving, traj)

    @jax.jit
    def omega(times, sigmas):
        return jax.vmap(lambda t, s: rolljax.angular_velocity(rolljax.Contact(fixed, moving), jnp.stack([t, t]), s))(
            times, sigmas)

    np.testing.assert_allclose(omega(traj.time, traj.sigma), traj.omega, atol=1e-13)
    between = slice(1, None, 4)  # the finer roll's samples that are not the coarse one's
    om = omega(finer.time[between], finer.sigma[between])
    assert float(jnp.max(jnp.abs(finer.omega[between] - finer.omega[between][:1]))) > 0.1  # omega does vary
    np.testing.assert_allclose(om, finer.omega[between], atol=5e-6)  # measured 9.6e-7 with |omega| up to 3


def test_roll_along_partner_matches_partner_curve():
    """Around a circle of radius 1 with zero spin the partner's geodesic curvature is the circle's, 1 (eq. 17)."""
    circle = paths.circle([0.0, 0.0], 1.0, rate=1.0)
    ball = surfaces.sphere(2.0)
    traj = rolljax.roll_along(PLANE, circle, ball, jnp.array([jnp.pi / 2, 0.3]), 0.4, 1.0, 40, substeps=4)
    _, moving = rolljax.contact_curves(PLANE, ball, traj)
    reference = rolljax.partner_curve(PLANE, circle, ball, traj)

    @jax.jit
    def kg(times):
        return (jax.vmap(lambda t: rolljax.invariants(moving, t).kg)(times),
                jax.vmap(lambda t: rolljax.invariants(reference, t).kg)(times))

    times = jnp.linspace(0.0, 1.0, 17)[1:-1] + 0.007
    ours, theirs = kg(times)
    np.testing.assert_allclose(np.abs(ours), 1.0, atol=1e-6)
    np.testing.assert_allclose(ours, theirs, atol=1e-6)


def test_sliding_curves_follow_both_contacts_between_samples():
    """With slip the curves follow both contacts: against a motion four times finer, at its own samples."""
    slip = jnp.array([0.2, -0.1, 0.0])
    start = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -0.7]), jnp.eye(3))
    coarse, finer = (rolljax.roll_forward(LEVEL_PLANE, LEVEL_BALL, start, omega_of, 1.0, steps, substeps=2, slip=slip)
                     for steps in (20, 80))
    fixed, moving = rolljax.contact_curves(LEVEL_PLANE, LEVEL_BALL, coarse)
    between = slice(1, None, 4)
    t = finer.time[between]
    points, rates = jax.jit(jax.vmap(lambda t: jax.jvp(lambda s: jnp.stack([fixed.point(s), moving.point(s)]),
                                                       (t,), (jnp.ones_like(t),))))(t)
    np.testing.assert_allclose(points[:, 0], finer.point_fixed[between], atol=1e-7)
    np.testing.assert_allclose(points[:, 1], finer.point_moving[between], atol=1e-7)
    np.testing.assert_allclose(rates[:, 0], finer.velocity[between], atol=1e-6)
    moving_rate = jnp.einsum("nji,nj->ni", finer.rotation[between], finer.velocity[between] - finer.slip[between])
    np.testing.assert_allclose(rates[:, 1], moving_rate, atol=1e-6)
    assert float(jnp.min(jnp.linalg.norm(rates[:, 0] - rates[:, 1], axis=1))) > 0.05  # they do slide


def test_chart_free_motion_on_charts_gives_uv_curves():
    """The chart-free drive on two charts: uv rates through the charts' Jacobians, omega between samples."""
    start = rolljax.AmbientContact(START.uv_fixed, START.uv_moving, rolljax.contact_pose(PLANE, BALL, START)[0])
    motion = rolljax.roll_forward(PLANE, BALL, start, omega_of, 1.0, 40, substeps=4)
    assert isinstance(motion, rolljax.Motion) and motion.coordinates_moving.shape[-1] == 2
    fixed, moving = rolljax.contact_curves(PLANE, BALL, motion)
    times = jnp.linspace(0.0, 1.0, 21)[1:-1] + 0.011
    om = jax.jit(jax.vmap(lambda t: _pair_omega(fixed, moving, t)))(times)
    np.testing.assert_allclose(om, jax.vmap(omega_of)(times), atol=1e-5)


def test_vmap_and_grad_through_the_curves(chart_motions):
    """The curves are differentiable in the samples: grad and a vmapped central difference agree."""
    traj = chart_motions[1]
    bump = jnp.sin(3.0 * traj.time)[:, None] * jnp.array([[0.3, -0.2]])

    def kg_mid(eps):
        moved = traj._replace(uv_moving=traj.uv_moving + eps * bump)
        return rolljax.invariants(rolljax.contact_curves(PLANE, BALL, moved)[1], 0.43).kg

    h = 1e-5
    # one batch (vmap) gives the value and the central difference; grad differentiates one
    values = jax.jit(jax.vmap(kg_mid))(jnp.array([-h, 0.0, h]))
    value, grad = jax.jit(jax.value_and_grad(kg_mid))(0.0)
    np.testing.assert_allclose(values[1], value, rtol=1e-12)
    np.testing.assert_allclose(grad, (values[2] - values[0]) / (2 * h), rtol=1e-6, atol=1e-9)
    assert abs(float(grad)) > 1e-3  # the derivative is not trivially zero


def test_bad_arguments_name_themselves(level_motion):
    with pytest.raises(TypeError, match="`trajectory`"):
        rolljax.contact_curves(PLANE, BALL, (1, 2))
    with pytest.raises(ValueError, match="`trajectory` must be one motion"):
        batch = jax.tree_util.tree_map(lambda x: jnp.stack([x, x]), level_motion)
        rolljax.contact_curves(LEVEL_PLANE, LEVEL_BALL, batch)
    short = jax.tree_util.tree_map(lambda x: x[:2], level_motion)
    with pytest.raises(ValueError, match="at least 3 samples"):
        rolljax.contact_curves(LEVEL_PLANE, LEVEL_BALL, short)
    with pytest.raises(TypeError, match="`fixed`"):
        rolljax.contact_curves(3.0, LEVEL_BALL, level_motion)
    with pytest.raises(ValueError, match="fixed_orientation"):
        rolljax.contact_curves(LEVEL_PLANE, LEVEL_BALL, level_motion, fixed_orientation=2)
