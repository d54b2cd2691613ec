"""Every drive's trajectory as the paper's pair of contact curves (rolljax.contact_curves).

Oracles, each independent of the interpolation: the drive's own input (for ``roll_forward`` the
prescribed omega(t) is what eq. (16) must give from the curves' invariants at any time, not only at
the samples); a motion four times finer of the same drive, at its own samples between the coarse
ones (positions, and fourth-order finite differences of them for the rates); for ``roll`` the given
curves; for ``roll_along`` the closed form of eq. (17) with a varying spin, and ``partner_curve``
(exact accelerations) as a second reference.

Cost: every forward motion has the same static ``steps``/``substeps`` (durations and slips are traced),
so one compiled drive per pair of surfaces serves all its motions, and the curves of every motion of
one pair are evaluated by one compiled program (``_curves_at``) at 60 times.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rolljax
from rolljax import examples, paths, surfaces
from rolljax._contact.arclength import speed

PLANE, BALL = surfaces.plane(), surfaces.sphere(1.0)
LEVEL_ELLIPSOID, LEVEL_BALL = surfaces.implicit_ellipsoid(2.0, 1.5, 1.0), surfaces.implicit_sphere(0.7)
START = rolljax.ContactPoint(jnp.zeros(2), jnp.array([1.0, 0.5]), 0.0)
LEVEL_START = rolljax.AmbientContact(jnp.array([0.0, 0.0, 1.0]), jnp.array([0.0, 0.0, -0.7]), jnp.eye(3))  # A's top
STEPS, SUBSTEPS = 40, 4  # every motion below: durations 4, 2, 1 and 0.5 give h = 1/10, 1/20, 1/40, 1/80
# interior times in (0, 1), between the samples of every motion below
TIMES = jnp.linspace(0.0, 1.0, 21)[1:-1] + 0.011
N = TIMES.shape[0]
SLIP = jnp.array([0.2, -0.1, 0.0])


def omega_of(t):
    return jnp.array([0.3 * jnp.sin(t), 1.0, 0.3 * jnp.cos(2.0 * t)])


def _forward(fixed, moving, start, duration, slip=None):
    return rolljax.roll_forward(fixed, moving, start, omega_of, duration, STEPS, substeps=SUBSTEPS,
                                slip=jnp.zeros(3) if slip is None else slip)


def _pair_omega(fixed, moving, t):
    """omega by eq. (16) from the curves at state (t, t), rolled at L's own speed (no slip)."""
    return rolljax.angular_velocity(rolljax.Contact(fixed, moving), jnp.stack([t, t]), speed(fixed, t))


def _curves_at(fixed, moving, trajectory, times):
    """Both contact curves of ``trajectory`` at ``times`` as NumPy arrays (one compiled program per pair)."""
    return jax.tree.map(np.asarray, _curves_at_jit(fixed, moving, trajectory, times))


@functools.partial(jax.jit, static_argnums=(0, 1))
def _curves_at_jit(fixed, moving, trajectory, times):
    """Both contact curves of ``trajectory`` at ``times``: points, time derivatives, normals, speeds and omega."""
    curve_a, curve_b = rolljax.contact_curves(fixed, moving, trajectory)

    def one(t):
        (pa, pb), (va, vb) = jax.jvp(lambda s: (curve_a.point(s), curve_b.point(s)), (t,), (jnp.ones_like(t),))
        return dict(point_fixed=pa, point_moving=pb, rate_fixed=va, rate_moving=vb, normal_fixed=curve_a.normal(t),
                    normal_moving=curve_b.normal(t), speed_fixed=speed(curve_a, t), speed_moving=speed(curve_b, t),
                    omega=_pair_omega(curve_a, curve_b, t))

    return jax.vmap(one)(times)


def _derivative(values, dt):
    """Fourth-order central differences along axis 0, at samples 2 .. n-3."""
    return (values[:-4] - 8 * values[1:-3] + 8 * values[3:-1] - values[4:]) / (12 * dt)


def _max(x):
    return float(np.max(np.abs(x)))


# ----------------------------------------------------------------------------- roll_forward on two charts


@pytest.fixture(scope="module")
def chart_motions():
    """h = 1/10 over [0, 4] and h = 1/20 over [0, 2]: one compiled drive, one compiled evaluation."""
    motions = tuple(_forward(PLANE, BALL, START, duration) for duration in (4.0, 2.0))
    return motions, tuple(_curves_at(PLANE, BALL, m, jnp.concatenate([TIMES, m.time])) for m in motions)


def test_forward_chart_curves_reproduce_the_prescribed_omega_between_samples_at_fourth_order(chart_motions):
    motions, curves = chart_motions
    err_coarse, err_fine = (_max(c["omega"][:N] - jax.vmap(omega_of)(TIMES)) for c in curves)
    assert err_fine < 1e-6  # |omega| about 1; measured 2.1e-7
    assert err_coarse / err_fine > 12.0  # fourth order: 16 per halving of h (measured 42)
    fine, at = motions[1], curves[1]
    np.testing.assert_allclose(at["point_fixed"][N:], fine.point_fixed, atol=1e-14)
    np.testing.assert_allclose(at["point_moving"][N:], fine.point_moving, atol=1e-14)
    # at the samples the curves' normals are the common normal: A's out of A, B's into B (same vector)
    np.testing.assert_allclose(at["normal_fixed"][N:], fine.normal, atol=1e-14)
    np.testing.assert_allclose(at["normal_moving"][N:], jnp.einsum("nji,nj->ni", fine.rotation, fine.normal),
                               atol=1e-12)


def test_vmap_and_grad_through_the_curves(chart_motions):
    """The curves are differentiable in the samples: grad and a vmapped central difference agree."""
    traj = chart_motions[0][1]
    bump = jnp.sin(3.0 * traj.time)[:, None] * jnp.array([[0.3, -0.2]])
    h = 1e-5

    @jax.jit
    def kg_values_and_grad(traj):
        def kg_mid(eps):
            moved = traj._replace(uv_moving=traj.uv_moving + eps * bump)
            return rolljax.invariants(rolljax.contact_curves(PLANE, BALL, moved)[1], 0.43).kg

        # one batch (vmap) gives the value and the central difference; grad differentiates one
        return jax.vmap(kg_mid)(jnp.array([-h, 0.0, h])), jax.value_and_grad(kg_mid)(0.0)

    values, (value, grad) = kg_values_and_grad(traj)
    np.testing.assert_allclose(values[1], value, rtol=1e-12)
    np.testing.assert_allclose(grad, (values[2] - values[0]) / (2 * h), rtol=1e-6, atol=1e-9)
    assert abs(float(grad)) > 1e-3  # the derivative is not trivially zero


# ----------------------------------------------------------------------------- the chart-free drive


@pytest.fixture(scope="module")
def level_motions():
    """A ball on an ellipsoid (level sets both), from A's top: rolling (h = 1/20), sliding (h = 1/20) and sliding
    four times finer over [0, 1/2]; one compiled drive (slip and duration traced) and one compiled evaluation."""
    rolling = _forward(LEVEL_ELLIPSOID, LEVEL_BALL, LEVEL_START, 2.0)
    sliding = _forward(LEVEL_ELLIPSOID, LEVEL_BALL, LEVEL_START, 2.0, SLIP)
    finer = _forward(LEVEL_ELLIPSOID, LEVEL_BALL, LEVEL_START, 0.5, SLIP)
    curves = (_curves_at(LEVEL_ELLIPSOID, LEVEL_BALL, rolling, jnp.concatenate([TIMES, rolling.time])),
              _curves_at(LEVEL_ELLIPSOID, LEVEL_BALL, sliding, jnp.concatenate([TIMES, finer.time])))
    return (rolling, sliding, finer), curves


def test_chart_free_curves_stay_on_the_level_sets_and_give_a_rolling_pair(level_motions):
    """On a curved A the curves stay on both level sets, their speeds agree (no slip) and eq. (16) gives the
    prescribed omega between the samples."""
    (rolling, _, _), (at, _) = level_motions
    np.testing.assert_allclose(at["omega"][:N], jax.vmap(omega_of)(TIMES), atol=5e-5)
    np.testing.assert_allclose(at["speed_fixed"], at["speed_moving"], rtol=1e-5)
    assert _max(jax.vmap(LEVEL_ELLIPSOID.f)(at["point_fixed"])) <= 1e-12  # on A ...
    assert _max(np.sum(at["point_moving"] ** 2, axis=1) - 0.49) <= 1e-12  # ... and on B, between samples too
    np.testing.assert_allclose(at["point_moving"][N:], rolling.point_moving, atol=1e-12)
    assert _max(at["point_fixed"][:, 0]) > 1.0  # the contact went well down A's side


def test_sliding_curves_follow_both_contacts_between_samples(level_motions):
    """With slip the curves follow both contacts: against a motion four times finer, at its own samples between the
    coarse ones; the rates against fourth-order differences of the finer motion's points (not the slip convention)."""
    (_, _, finer), (_, at) = level_motions
    k = np.arange(2, STEPS - 1)
    k = k[k % 4 != 0]  # the finer samples between the coarse ones, inside the difference stencil
    dt = float(finer.time[1] - finer.time[0])
    np.testing.assert_allclose(at["point_fixed"][N + k], finer.point_fixed[k], atol=1e-7)
    np.testing.assert_allclose(at["point_moving"][N + k], finer.point_moving[k], atol=1e-7)
    np.testing.assert_allclose(at["rate_fixed"][N + k], _derivative(finer.point_fixed, dt)[k - 2], atol=1e-6)
    np.testing.assert_allclose(at["rate_moving"][N + k], _derivative(finer.point_moving, dt)[k - 2], atol=1e-6)
    rolling_rate = jnp.einsum("nji,nj->ni", finer.rotation[k], finer.velocity[k])  # B's rate were there no slip
    assert float(jnp.min(jnp.linalg.norm(at["rate_moving"][N + k] - rolling_rate, axis=1))) > 0.1  # they do slide


def test_chart_free_motion_on_charts_gives_uv_curves():
    """The chart-free drive on two charts: uv rates through the charts' Jacobians, omega between samples."""
    start = rolljax.AmbientContact(START.uv_fixed, START.uv_moving, rolljax.contact_pose(PLANE, BALL, START)[0])
    motion = _forward(PLANE, BALL, start, 1.0)
    assert isinstance(motion, rolljax.Motion) and motion.coordinates_moving.shape[-1] == 2
    at = _curves_at(PLANE, BALL, motion, jnp.concatenate([TIMES, motion.time]))
    np.testing.assert_allclose(at["omega"][:N], jax.vmap(omega_of)(TIMES), atol=1e-5)
    np.testing.assert_allclose(at["point_moving"][N:], motion.point_moving, atol=1e-14)


# ----------------------------------------------------------------------------- roll and roll_along


@pytest.fixture(scope="module")
def rolled():
    """A ball on a torus (invariants that vary), h = 1/20 over [0, 2] and four times finer over [0, 1/2]."""
    contact = examples.sphere_on_torus()
    sigma = lambda t: 1.0 + 0.3 * t  # noqa: E731
    coarse, finer = (rolljax.roll(contact, jnp.array([0.0, 0.0]), sigma, duration, STEPS) for duration in (2.0, 0.5))
    return contact, coarse, finer


def test_roll_trajectory_curves_are_the_given_curves_in_time(rolled):
    """At the samples omega is exact; between them it is the given curves' at the interpolated state, so
    it agrees with a roll four times finer at its own samples."""
    contact, coarse, finer = rolled
    at = _curves_at(contact.fixed, contact.moving, coarse, jnp.concatenate([coarse.time, finer.time]))
    m = coarse.time.shape[0]
    np.testing.assert_allclose(at["omega"][:m], coarse.omega, atol=1e-13)
    between = np.arange(STEPS + 1) % 4 != 0  # the finer roll's samples that are not the coarse one's
    om, reference = at["omega"][m:][between], np.asarray(finer.omega)[between]
    assert _max(reference - reference[:1]) > 0.1  # omega does vary
    np.testing.assert_allclose(om, reference, atol=5e-6)


def _spin(t):
    return 0.5 * jnp.sin(2.0 * t)


def test_roll_along_partner_has_the_geodesic_curvature_of_eq_17():
    """Around a circle of radius 1 at unit speed (kg = 1) with spin w_z(t): kg' = kg - w_z / sigma (eqs. 15, 17),
    from the three-sample accelerations; partner_curve (exact accelerations) agrees."""
    circle = paths.circle([0.0, 0.0], 1.0, rate=1.0)
    ball = surfaces.sphere(2.0)
    traj = rolljax.roll_along(PLANE, circle, ball, jnp.array([jnp.pi / 2, 0.3]), 0.4, 1.0, STEPS, substeps=SUBSTEPS,
                              spin=_spin)
    _, moving = rolljax.contact_curves(PLANE, ball, traj)
    reference = rolljax.partner_curve(PLANE, circle, ball, traj, spin=_spin)

    @jax.jit
    def kg(times):
        return (jax.vmap(lambda t: rolljax.invariants(moving, t).kg)(times),
                jax.vmap(lambda t: rolljax.invariants(reference, t).kg)(times))

    ours, theirs = kg(TIMES)
    expected = 1.0 - jax.vmap(_spin)(TIMES)
    assert _max(expected - 1.0) > 0.3  # the spin changes kg' by that much
    np.testing.assert_allclose(ours, expected, atol=1e-6)
    np.testing.assert_allclose(theirs, expected, atol=1e-6)


# ----------------------------------------------------------------------------- arguments


def test_bad_arguments_name_themselves(level_motions, rolled):
    motion = level_motions[0][0]
    with pytest.raises(TypeError, match="`trajectory`"):
        rolljax.contact_curves(PLANE, BALL, (1, 2))
    with pytest.raises(ValueError, match="`trajectory` must be one motion"):
        batch = jax.tree_util.tree_map(lambda x: jnp.stack([x, x]), motion)
        rolljax.contact_curves(LEVEL_ELLIPSOID, LEVEL_BALL, batch)
    short = jax.tree_util.tree_map(lambda x: x[:2], motion)
    with pytest.raises(ValueError, match="at least 3 samples"):
        rolljax.contact_curves(LEVEL_ELLIPSOID, LEVEL_BALL, short)
    with pytest.raises(TypeError, match="`fixed`"):
        rolljax.contact_curves(3.0, LEVEL_BALL, motion)
    with pytest.raises(ValueError, match="fixed_orientation"):
        rolljax.contact_curves(LEVEL_ELLIPSOID, LEVEL_BALL, motion, fixed_orientation=2)
    contact, coarse, _ = rolled  # a roll's curves carry their normals: an orientation there is a mistake
    for name in ("fixed_orientation", "moving_orientation"):
        with pytest.raises(ValueError, match=f"`{name}` must be left at its default for a rolljax.Trajectory"):
            rolljax.contact_curves(contact.fixed, contact.moving, coarse, **{name: -1 if name[0] == "f" else 1})
