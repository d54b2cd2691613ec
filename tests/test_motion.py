"""End to end: roll B along the contact and check that nothing slips.

The independent reference integrates the rigid-body kinematics of B from its
starting pose with scipy's DOP853 (rtol 1e-13): ``dR/dt = [omega]_x R`` with
omega of eq. (16), and ``dT/dt = omega x (T - M_A)`` (the velocity field of a
body rotating about the contact point, eq. (14)), together with the state ODE.
If (16) were wrong, the integrated pose would leave the contact.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import rolljax
from rolljax import examples
from rolljax._contact.curve_pair import kinematics_unchecked

SIGMA = lambda t: 1.0 + 0.3 * jnp.sin(t)  # noqa: E731

CASES = {
    "viviani_paraboloid": (lambda: examples.viviani_paraboloid(1.0, 0.5), [0.3, 0.2]),
    "sphere_on_torus": (lambda: examples.sphere_on_torus(), [0.0, 0.0]),
}


def _integrate_rigid_body(contact, state0, sigma, omega_fn, times):
    """Integrate (state, R, T) with omega_fn(state, sigma) -> omega; returns arrays at ``times``."""
    R0, T0 = (np.asarray(x) for x in rolljax.moving_pose(contact, state0))

    @jax.jit
    def rhs_jax(y, sg):
        s, R, T = y[:2], y[2:11].reshape(3, 3), y[11:]
        w = omega_fn(s, sg)
        pa = rolljax.darboux_frame(contact.fixed, s[0]).point
        dR = rolljax._geometry.so3.hat(w) @ R  # the spatial angular velocity: dR/dt = [omega]_x R
        return jnp.concatenate([rolljax.contact_rates(contact, s, sg), dR.ravel(), jnp.cross(w, T - pa)])

    def rhs(t, y):
        return np.asarray(rhs_jax(jnp.asarray(y), float(sigma(t))))

    y0 = np.concatenate([np.asarray(state0, float), R0.ravel(), T0])
    sol = solve_ivp(rhs, (times[0], times[-1]), y0, method="DOP853", t_eval=times, rtol=1e-13, atol=1e-13)
    assert sol.success
    y = sol.y.T
    return y[:, :2], y[:, 2:11].reshape(-1, 3, 3), y[:, 11:]


@pytest.mark.parametrize("name", sorted(CASES))
def test_roll_matches_integrated_rigid_body(name):
    make, state0 = CASES[name]
    contact = make()
    traj = rolljax.roll(contact, state0, SIGMA, 3.0, 150, substeps=8)
    times = np.asarray(traj.time)
    states, R, T = _integrate_rigid_body(
        contact, state0, SIGMA, lambda s, sg: rolljax.angular_velocity(contact, s, sg), times
    )
    np.testing.assert_allclose(traj.state, states, atol=1e-9)
    kin = jax.jit(jax.vmap(lambda s: kinematics_unchecked(contact, s, 1.0)))(jnp.asarray(states))
    FA, FB = np.asarray(kin.frame_fixed.matrix()), np.asarray(kin.frame_moving.matrix())
    # The integrated rotation keeps the frames coincident ...
    assert np.max(np.abs(R @ FB - FA)) < 1e-9
    # ... and the material contact point of B on the contact point of A.
    contact_b_in_a = np.einsum("nij,nj->ni", R, np.asarray(kin.frame_moving.point)) + T
    assert np.max(np.abs(contact_b_in_a - np.asarray(kin.frame_fixed.point))) < 1e-9
    # roll's pose (from the state) is the integrated one.
    assert np.max(np.abs(np.asarray(traj.rotation) - R)) < 1e-9
    assert np.max(np.abs(np.asarray(traj.translation) - T)) < 1e-9


@pytest.mark.parametrize("name", sorted(CASES))
def test_no_slip_and_omega_by_autodiff_of_the_pose(name):
    """Along the motion, d/dt of B's pose (autodiff) gives zero velocity at the material
    contact point and the angular velocity of eq. (16); eq. (12) gives every point's velocity."""
    make, state0 = CASES[name]
    contact = make()
    traj = rolljax.roll(contact, state0, SIGMA, 3.0, 60)

    def check(state, sigma, x):
        kin = kinematics_unchecked(contact, state, sigma)
        (R, T), (dR, dT) = jax.jvp(lambda s: rolljax.moving_pose(contact, s), (state,), (kin.rates,))
        xb = kin.frame_moving.point
        slip = dR @ xb + dT  # velocity of the material point of B at the contact
        W = dR @ R.T
        v_autodiff = dR @ x + dT
        return slip, W, rolljax.angular_velocity(contact, state, sigma), rolljax.point_velocity(contact, state, sigma, x), v_autodiff

    xs = jnp.asarray(np.random.default_rng(0).standard_normal((len(traj.time), 3)))
    slip, W, omega, v12, v_ad = jax.jit(jax.vmap(check))(traj.state, traj.sigma, xs)
    assert float(jnp.max(jnp.abs(slip))) < 1e-12
    np.testing.assert_allclose(W, -jnp.swapaxes(W, -1, -2), atol=1e-12)
    np.testing.assert_allclose(jnp.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1), omega, atol=1e-12)
    np.testing.assert_allclose(v12, v_ad, atol=1e-12)
    np.testing.assert_allclose(traj.omega, omega, atol=1e-14)


def test_example_a_printed_spin_sign_slips():
    """Sec. V-A: omega = sigma(e2/R + k e3) keeps the disk on its path; the printed (20),
    with -k e3, does not: integrating it turns the disk the wrong way, the frames part and
    the rim slips on the plane."""
    R_, k = 1.0, 0.5
    contact = examples.disk_on_plane(R_, k)
    times = np.linspace(0.0, 3.0, 31)
    sigma = lambda t: 1.0  # noqa: E731

    def printed(s, sg):
        kin = kinematics_unchecked(contact, s, sg)
        f = kin.frame_fixed
        return sg * (f.e2 / R_ - k * f.e3)

    for omega_fn, ok in ((lambda s, sg: rolljax.angular_velocity(contact, s, sg), True), (printed, False)):
        states, R, T = _integrate_rigid_body(contact, [0.0, 0.0], sigma, omega_fn, times)
        kin = jax.vmap(lambda s: kinematics_unchecked(contact, s, 1.0))(jnp.asarray(states))
        FA, FB = np.asarray(kin.frame_fixed.matrix()), np.asarray(kin.frame_moving.matrix())
        frame_error = np.max(np.abs(R @ FB - FA))
        # slip: with B held on the contact point, the rim moves at sigma (e1_A - R e1_B)
        slip = np.max(np.linalg.norm(FA[..., 0] - np.einsum("nij,nj->ni", R, FB[..., 0]), axis=-1))
        if ok:
            assert frame_error < 1e-10 and slip < 1e-10
        else:
            assert frame_error > 0.5 and slip > 0.5
    # and the closed form matches the library
    cf = examples.disk_on_plane_closed_form(R_, k, jnp.asarray(states[:, 0]), 1.0)
    w = jax.vmap(lambda s: rolljax.angular_velocity(contact, s, 1.0))(jnp.asarray(states))
    np.testing.assert_allclose(w, cf.omega.T, atol=1e-12)
    assert np.max(np.abs(np.asarray(w) - np.asarray(cf.omega_printed.T))) > 0.4


def test_roll_convergence_order_and_sigma_sign():
    """RK4: halving the step divides the state error by ~16; negative sigma rolls back."""
    contact = examples.viviani_paraboloid(1.0, 0.5)
    ref = rolljax.roll(contact, [0.3, 0.2], SIGMA, 3.0, 10, substeps=400).state[-1]
    errs = [float(jnp.max(jnp.abs(rolljax.roll(contact, [0.3, 0.2], SIGMA, 3.0, n).state[-1] - ref))) for n in (20, 40, 80)]
    slopes = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((slopes > 3.7) & (slopes < 4.3)), slopes
    there = rolljax.roll(contact, [0.3, 0.2], 1.0, 2.0, 200)
    back = rolljax.roll(contact, there.state[-1], -1.0, 2.0, 200)
    np.testing.assert_allclose(back.state[-1], [0.3, 0.2], atol=1e-10)
    np.testing.assert_allclose(back.rotation[-1], there.rotation[0], atol=1e-10)


def test_trajectory_fields():
    contact = examples.disk_on_plane(1.0, 0.0)
    traj = rolljax.roll(contact, [0.0, 0.0], 2.0, 1.5, 30)
    assert traj.time.shape == (31,) and traj.state.shape == (31, 2)
    assert traj.rotation.shape == (31, 3, 3) and traj.translation.shape == (31, 3) and traj.omega.shape == (31, 3)
    np.testing.assert_allclose(traj.time[jnp.array([0, -1])], [0.0, 1.5])
    # straight line: the centre moves at sigma along x, height R
    np.testing.assert_allclose(traj.translation, np.stack([2.0 * traj.time, 0 * traj.time, 1 + 0 * traj.time], -1), atol=1e-12)
    np.testing.assert_allclose(traj.omega, np.broadcast_to([0.0, 2.0, 0.0], (31, 3)), atol=1e-12)
