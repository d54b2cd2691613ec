"""Integration to a tolerance (rtol/atol): the Dormand-Prince 5(4) pair of rolljax._integrator.adaptive in every drive.

References are independent of rolljax's integrators: the pair's order conditions, closed forms (example B's
state by elliptic integrals, a ball on a plane), diffrax's Tsit5 at a tight tolerance and finite differences.
Few programs are compiled: tolerances are traced, so one vmapped program runs a range of them.
"""

from __future__ import annotations

import itertools

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipeinc

import rolljax
from rolljax import examples, surfaces
from rolljax._drives import along_curves as _motion
from rolljax._drives import forward as _forward
from rolljax._integrator import adaptive as _adaptive

DURATION = 3.0
RTOLS = jnp.array([1e-5, 1e-7, 1e-9, 1e-11])


# ----------------------------------------------------------------------------- the tableau


def test_dormand_prince_order_conditions_and_dense_output():
    c = np.array(_adaptive._NODES)
    a = np.zeros((7, 7))
    for i, row in enumerate(_adaptive._A):
        a[i, : len(row)] = row
    b5, b4 = a[6], np.array(_adaptive._B4)
    np.testing.assert_allclose(a.sum(1), c, atol=1e-15)  # row sums are the nodes
    # order conditions: all of order <= 4 for both weights, those of order 5 for b5 (quadrature and tall trees)
    for b in (b5, b4):
        for q in range(1, 5):
            assert abs(b @ c ** (q - 1) - 1 / q) < 1e-14
        assert abs(b @ a @ c - 1 / 6) < 1e-14 and abs(b @ (c * (a @ c)) - 1 / 8) < 1e-14
        assert abs(b @ a @ c**2 - 1 / 12) < 1e-14 and abs(b @ a @ a @ c - 1 / 24) < 1e-14
    assert abs(b5 @ c**4 - 1 / 5) < 1e-14 and abs(b5 @ a @ a @ a @ c - 1 / 120) < 1e-14
    assert abs(b4 @ c**4 - 1 / 5) > 1e-4  # the embedded solution is of order 4 only
    # dense output: y0 at theta = 0, y1 at 1, slope h k1 at 0 and h k7 at 1, on a random stage set
    rng = np.random.default_rng(0)
    y0, h, k = rng.standard_normal(3), 0.3, rng.standard_normal((7, 3))
    y1 = y0 + h * b5 @ k
    dy = y1 - y0
    coefficients = jnp.asarray(np.stack([y0, dy, h * k[0] - dy, dy - h * k[6] - (h * k[0] - dy),
                                         h * np.array(_adaptive._DENSE) @ k]))
    dense = lambda th: _adaptive._dense(coefficients, th)  # noqa: E731
    np.testing.assert_allclose(dense(0.0), y0, atol=1e-15)
    np.testing.assert_allclose(dense(1.0), y1, atol=1e-14)
    np.testing.assert_allclose(jax.jacfwd(dense)(0.0), h * k[0], atol=1e-14)
    np.testing.assert_allclose(jax.jacfwd(dense)(1.0), h * k[6], atol=1e-14)


# ----------------------------------------------------------------------------- example B, closed form


def _speed_integral(t):
    """S(t) = int_0^t sigma with sigma = 1 + 0.3 sin t."""
    return t + 0.3 * (1.0 - np.cos(t))


def _sigma(t):
    return 1.0 + 0.3 * jnp.sin(t)


def example_b_closed_form(radius, state0, times):
    """Example B's state by its arc lengths: Viviani's curve 2 sqrt2 R E(theta/2 | 1/2), the parabola
    (u sqrt(1 + u^2) + asinh u) / 2, each advanced by S(t) and inverted by brentq."""
    arc_a = lambda th: 2 * np.sqrt(2) * radius * ellipeinc(th / 2, 0.5)  # noqa: E731
    arc_b = lambda u: 0.5 * (u * np.sqrt(1 + u * u) + np.arcsinh(u))  # noqa: E731
    out = []
    for t in times:
        s = _speed_integral(t)
        th = brentq(lambda x, s=s: arc_a(x) - arc_a(state0[0]) - s, state0[0], state0[0] + 10, xtol=1e-15,
                    rtol=1e-15)
        u = brentq(lambda x, s=s: arc_b(x) - arc_b(state0[1]) - s, state0[1], state0[1] + 10, xtol=1e-15, rtol=1e-15)
        out.append([th, u])
    return np.array(out)


START = jnp.array([0.3, -0.4])
TOO_TIGHT = 1e-16  # more than max_steps = 300 attempts


@pytest.fixture(scope="module")
def example_b():
    """Example B rolled over the range of tolerances, one vmapped program, and its closed form."""
    contact = examples.viviani_paraboloid(1.2, 0.3)
    run = jax.jit(jax.vmap(lambda r: rolljax.roll(contact, START, _sigma, DURATION, 12, rtol=r, max_steps=300)))
    trajs = run(jnp.append(RTOLS, TOO_TIGHT))
    exact = example_b_closed_form(1.2, np.asarray(START), np.asarray(trajs.time[0]))
    return jax.tree.map(lambda x: x[: len(RTOLS)], trajs), exact, jax.tree.map(lambda x: x[-1], trajs)


def test_error_is_within_a_small_factor_of_the_tolerance(example_b):
    """Over rtol 1e-5 ... 1e-11: the samples' error against the closed form is below 30 times the tolerance scale
    rtol (1 + |y|) (the samples between steps come from the 4th-order interpolant; at the end, a step's end, the
    error is below the estimate), and the reported estimate is within a factor 10 of the error."""
    trajs, exact, _ = example_b
    errors = np.abs(np.asarray(trajs.state) - exact)
    estimates = np.asarray(trajs.error_estimate[:, -1])
    steps = np.asarray(trajs.steps_accepted[:, -1])
    for rtol, err, est in zip(np.asarray(RTOLS), errors, estimates):
        assert np.max(err / (rtol * (1 + np.abs(exact)))) < 30, (rtol, err.max())
        assert err[-1].max() <= est and err.max() / 10 <= est <= 10 * err.max(), (rtol, err.max(), est)
    # tolerance proportionality: 100x tighter costs 100^(1/5) = 2.5x the steps, not more than 4x
    ratios = steps[1:] / steps[:-1]
    assert np.all((ratios > 1.3) & (ratios < 4.0)), steps
    # the pose is rebuilt from the state, so it is as accurate: the translation against the closed-form state's
    pose = jax.vmap(lambda s: rolljax.moving_pose(examples.viviani_paraboloid(1.2, 0.3), s))(jnp.asarray(exact))
    assert np.max(np.abs(np.asarray(trajs.translation[-1]) - np.asarray(pose[1]))) < 1e-9


def test_counts_and_samples(example_b):
    trajs, _, _ = example_b
    acc, rej = np.asarray(trajs.steps_accepted), np.asarray(trajs.steps_rejected)
    assert acc.dtype.kind == "i" and acc[:, 0].tolist() == [0] * len(RTOLS) and np.all(np.diff(acc, axis=1) >= 0)
    assert np.all(rej >= 0) and np.all(np.diff(rej, axis=1) >= 0)
    assert np.all(np.diff(np.asarray(trajs.error_estimate), axis=1) >= 0)
    np.testing.assert_allclose(trajs.time[0], np.linspace(0.0, DURATION, 13), rtol=0, atol=1e-15)
    np.testing.assert_allclose(trajs.state[:, 0], np.broadcast_to(START, (len(RTOLS), 2)), rtol=0, atol=0)


def test_against_diffrax(example_b):
    """The same pair in diffrax with its PID controller: a similar number of steps for a similar error; and the
    samples against diffrax's Tsit5 at a tight tolerance."""
    trajs, exact, _ = example_b
    contact_rates = lambda t, y, args: jnp.stack([  # noqa: E731 -- the state ODE by hand, speeds (26) and (31)
        _sigma(t) / (1.2 * jnp.sqrt(1 + jnp.cos(y[0] / 2) ** 2)), _sigma(t) / jnp.sqrt(1 + y[1] ** 2)])
    for i in (2,):
        rtol = float(RTOLS[i])
        sol = diffrax.diffeqsolve(diffrax.ODETerm(contact_rates), diffrax.Dopri5(), 0.0, DURATION, None, START,
                                  stepsize_controller=diffrax.PIDController(rtol=rtol, atol=rtol),
                                  saveat=diffrax.SaveAt(t1=True))
        ours = int(trajs.steps_accepted[i, -1])
        theirs = int(sol.stats["num_accepted_steps"])
        assert 0.6 * theirs <= ours <= 1.6 * theirs, (rtol, ours, theirs)
        err_theirs = np.max(np.abs(np.asarray(sol.ys[-1]) - exact[-1]))
        err_ours = np.max(np.abs(np.asarray(trajs.state[i, -1]) - exact[-1]))
        assert err_ours <= 10 * max(err_theirs, rtol / 100), (rtol, err_ours, err_theirs)
    # the samples of the tightest run against diffrax's Tsit5 at rtol 1e-13 (its dense output at the same times)
    tight = diffrax.diffeqsolve(diffrax.ODETerm(contact_rates), diffrax.Tsit5(), 0.0, DURATION, None, START,
                                stepsize_controller=diffrax.PIDController(rtol=1e-13, atol=1e-13),
                                saveat=diffrax.SaveAt(ts=trajs.time[-1]), max_steps=4096)
    assert np.max(np.abs(np.asarray(tight.ys) - exact)) < 1e-11  # the reference itself
    np.testing.assert_allclose(trajs.state[-1], tight.ys, rtol=0, atol=30 * float(RTOLS[-1]) * (1 + 7))


# ----------------------------------------------------------------------------- transformations


def test_batch_of_contacts_with_different_step_counts():
    """vmap over contacts (radius, v0, start): each member takes its own steps, as when run alone under jit."""
    def final(r, v0, s0):
        t = rolljax.roll(examples.viviani_paraboloid(r, v0), s0, _sigma, DURATION, 3, rtol=1e-9, max_steps=200)
        return t.state, t.steps_accepted[-1], t.steps_rejected[-1]

    r = jnp.array([0.5, 1.0, 2.0])
    v0 = jnp.array([0.0, 0.5, 1.0])
    s0 = jnp.array([[0.0, 0.0], [1.0, 2.0], [-0.5, -2.0]])
    batched = jax.jit(jax.vmap(final))(r, v0, s0)
    one = jax.jit(final)
    looped = [one(*args) for args in zip(r, v0, s0)]
    assert len(set(np.asarray(batched[1]).tolist())) > 1  # different step counts
    for k, (state, acc, rej) in enumerate(looped):
        np.testing.assert_allclose(batched[0][k], state, rtol=0, atol=1e-14)
        assert int(batched[1][k]) == int(acc) and int(batched[2][k]) == int(rej)
        exact = example_b_closed_form(float(r[k]), np.asarray(s0[k]), [0.0, 1.0, 2.0, DURATION])
        assert np.max(np.abs(np.asarray(state) - exact)) < 1e-7  # dense output: 4th order, ~10x the step's


def _decay(a, rtol, max_steps, calls=None):
    """y' = -a y, y(0) = 1 on [0, 3], 4 samples, through the integrator itself; ``calls`` collects how many
    states each evaluation of the right-hand side saw."""
    def evaluate(t, y):
        if calls is not None:
            jax.debug.callback(lambda v: calls.append(np.size(v)), y)
        return -a * y

    tolerance = _adaptive.control(rtol, None, max_steps, jnp.float64)
    _, states, _, _, stats = _adaptive.integrate_adaptive(evaluate, lambda k: k, jnp.ones(1), DURATION, 4, tolerance)
    return states[:, 0], stats


def test_a_batch_runs_the_attempts_of_its_slowest_member():
    """Under vmap the step loop stops when the batch's last member does, not after max_steps (1000) attempts:
    each member evaluates the rates 2 times for the starting step, 6 times per attempt of the slowest member and
    once per sample. And vmap of grad (its cond's predicates are residuals of the forward pass): the closed form
    y(T) = exp(-a T), dy/da = -T exp(-a T)."""
    a = jnp.array([0.5, 2.0, 8.0])
    calls = []
    states, stats = jax.jit(jax.vmap(lambda a: _decay(a, 1e-6, _adaptive.MAX_STEPS, calls)))(a)
    jax.block_until_ready(states)
    attempts = np.asarray(stats.accepted[:, -1] + stats.rejected[:, -1])
    assert len(set(attempts.tolist())) == 3 and attempts.max() < 50, attempts
    assert sum(calls) == len(a) * (2 + 6 * attempts.max() + 5), (sum(calls), attempts)
    np.testing.assert_allclose(states, np.exp(-np.outer(a, np.linspace(0.0, DURATION, 5))), rtol=0, atol=1e-6)
    final = lambda a: _decay(a, 1e-10, _adaptive.MAX_STEPS)[0][-1]  # noqa: E731
    value, slope = jax.jit(jax.vmap(jax.value_and_grad(final)))(a)
    np.testing.assert_allclose(value, np.exp(-DURATION * np.asarray(a)), rtol=1e-8, atol=1e-11)
    np.testing.assert_allclose(slope, -DURATION * np.exp(-DURATION * np.asarray(a)), rtol=1e-7, atol=1e-10)


def test_grad_and_jacfwd_agree_with_each_other_and_with_finite_differences():
    """d(final state)/d(radius, duration) of example B at rtol 1e-12; the exact derivative in the duration is
    the state's rate sigma(T) / speed, which needs no finite difference."""
    def final(p):
        traj = rolljax.roll(examples.viviani_paraboloid(p[0], 0.3), START, _sigma, p[1], 2, rtol=1e-12,
                            max_steps=300)
        return traj.state[-1]

    p = jnp.array([1.2, DURATION])
    jac_rev = jax.jit(jax.jacrev(final))(p)
    jac_fwd = jax.jit(jax.jacfwd(final))(p)
    np.testing.assert_allclose(jac_rev, jac_fwd, rtol=1e-11, atol=1e-13)
    f = jax.jit(final)
    h = 1e-4
    for k in range(2):
        e = jnp.zeros(2).at[k].set(h)
        fd = (f(p + e) - f(p - e)) / (2 * h)
        np.testing.assert_allclose(jac_fwd[:, k], fd, rtol=1e-6, atol=1e-8)
    th, u = np.asarray(f(p))
    rate = float(_sigma(DURATION)) * np.array([1 / (1.2 * np.sqrt(1 + np.cos(th / 2) ** 2)), 1 / np.sqrt(1 + u * u)])
    np.testing.assert_allclose(jac_fwd[:, 1], rate, rtol=1e-10)


# ----------------------------------------------------------------------------- the other drives

R_BALL = 0.5
AXIS = np.array([0.48, 0.64, 0.6])  # a unit vector: rolling about (0.48, 0.64) and spinning about e_z


def _omega(t):
    return (1.0 + 0.5 * jnp.sin(2 * t)) * jnp.asarray(AXIS)


def ball_closed_form(times, start):
    """A ball of radius r on a plane, omega = a(t) n about a fixed axis n: with A = int a = t + (1 - cos 2t) / 4,
    the contact moves with r omega x e_z, so it is at start + r A n x e_z, and B's rotation is exp(A [n]) R0."""
    t = np.asarray(times)
    angle = t + (1 - np.cos(2 * t)) / 4
    contact = np.asarray(start) + R_BALL * angle[:, None] * np.cross(AXIS, [0.0, 0.0, 1.0])
    n = np.array([[0.0, -AXIS[2], AXIS[1]], [AXIS[2], 0.0, -AXIS[0]], [-AXIS[1], AXIS[0], 0.0]])
    rotation = np.eye(3) + np.sin(angle)[:, None, None] * n + (1 - np.cos(angle))[:, None, None] * (n @ n)
    return contact, rotation  # Rodrigues' formula


def test_ball_on_a_plane_chart_and_chart_free():
    """roll_forward to rtol 1e-9 on two charts and on level sets: the contact path and the rotation against their
    closed forms; every sample of the chart-free drive back on its surfaces (the projection)."""
    c0 = rolljax.ContactPoint(jnp.array([0.2, -0.1]), jnp.array([0.5 * np.pi, 0.0]), 0.5 * np.pi)
    chart = rolljax.roll_forward(surfaces.plane(), surfaces.sphere(R_BALL), c0, _omega, DURATION, 8, rtol=1e-9)
    a0 = rolljax.AmbientContact(jnp.array([0.2, -0.1, 0.0]), jnp.array([0.0, 0.0, -R_BALL]), jnp.eye(3))
    level = rolljax.roll_forward(surfaces.implicit_plane(), surfaces.implicit_sphere(R_BALL), a0, _omega, DURATION,
                                 8, rtol=1e-9)
    contact, rotation = ball_closed_form(level.time, [0.2, -0.1, 0.0])
    for m in (chart, level):
        assert np.max(np.abs(np.asarray(m.point_fixed) - contact)) < 1e-8
        assert np.max(np.abs(np.asarray(m.rotation) - rotation @ np.asarray(m.rotation[0]))) < 1e-8
        assert 10 < int(m.steps_accepted[-1]) < 200 and np.all(np.asarray(m.regular))
        assert 0 < float(m.error_estimate[-1]) < 1e-6
    np.testing.assert_allclose(level.point_moving[:, 2] ** 2 + jnp.sum(level.point_moving[:, :2] ** 2, 1),
                               R_BALL**2, rtol=1e-14)
    np.testing.assert_allclose(level.point_fixed[:, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(jnp.einsum("nji,njk->nik", level.rotation, level.rotation),
                               np.broadcast_to(np.eye(3), (9, 3, 3)), atol=1e-14)


def test_roll_along_and_rolling_errors():
    """roll_along to a tolerance: pure rolling of a ball along a line (omega = e_y / r, the partner path a great
    circle at unit speed); rolling_errors: the slip of the integrated rigid motion stays at the tolerance."""
    line, plane, ball = rolljax.paths.line([0.0, 0.0], [1.0, 0.0]), surfaces.plane(), surfaces.sphere(R_BALL)
    traj = rolljax.roll_along(plane, line, ball, jnp.array([0.5 * np.pi, 0.0]), 0.5 * np.pi, DURATION, 6, rtol=1e-10)
    np.testing.assert_allclose(traj.omega, np.broadcast_to([0.0, 1 / R_BALL, 0.0], (7, 3)), atol=1e-12)
    np.testing.assert_allclose(traj.translation[:, 0], traj.time, atol=1e-9)
    assert int(traj.steps_accepted[-1]) >= 1
    disk = examples.disk_on_plane(radius=2.0, curvature=0.5)
    err = rolljax.rolling_errors(disk, [0.0, 0.0], _sigma, DURATION, 6, rtol=1e-10)
    assert float(err.slip.max()) < 1e-8 and float(err.gap.max()) < 1e-8 and float(err.frame.max()) < 1e-8
    assert float(err.error_estimate[-1]) > 0 and int(err.steps_accepted[-1]) > 5
    # a new tolerance is a new value, not a new program (tests/test_compile_once.py covers roll and roll_forward)
    sizes = _forward._roll_along._cache_size(), _motion._rolling_errors._cache_size()
    rolljax.roll_along(plane, line, ball, jnp.array([0.5 * np.pi, 0.0]), 0.5 * np.pi, DURATION, 6, rtol=1e-9)
    looser = rolljax.rolling_errors(disk, [0.0, 0.0], _sigma, DURATION, 6, rtol=1e-7)
    assert (_forward._roll_along._cache_size(), _motion._rolling_errors._cache_size()) == sizes
    assert int(looser.steps_accepted[-1]) < int(err.steps_accepted[-1])


def test_a_chart_pole_is_flagged_as_with_fixed_steps():
    """stage_ok semantics: a ball whose chart contact rolls over the pole is irregular from there on."""
    c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([0.5, 0.0]), 0.5 * np.pi)
    run = jax.jit(lambda w: rolljax.roll_forward(surfaces.plane(), surfaces.sphere(1.0), c0, w, 1.0, 10, rtol=1e-8))
    traj = run(jnp.array([1.0, 0.0, 0.0]))
    regular = np.asarray(traj.regular)
    assert regular[0] and not regular[-1] and np.all(np.diff(regular.astype(int)) <= 0)
    with pytest.raises(ValueError, match="`moving_surface` is singular"):  # what an eager call raises, first
        _forward._raise_if_unfinished(traj, _adaptive.MAX_STEPS, (surfaces.plane(), surfaces.sphere(1.0)), (1, -1))


def test_fixed_steps_report_their_steps():
    traj = rolljax.roll(examples.disk_on_plane(1.0, 0.5), [0.0, 0.0], 1.0, 1.0, 4, substeps=3)
    assert np.asarray(traj.steps_accepted).tolist() == [0, 3, 6, 9, 12]
    assert np.asarray(traj.steps_rejected).tolist() == [0] * 5 and np.all(np.asarray(traj.error_estimate) == 0)


def test_max_steps_exhausted(example_b):
    """Eager calls raise naming max_steps; under jit (and vmap) the samples not reached are NaN, their estimate
    inf (the fixture's rtol = 1e-16 runs out of its 300 attempts)."""
    disk = examples.disk_on_plane(1.0, 0.5)
    with pytest.raises(ValueError, match="max_steps=3"):
        rolljax.roll(disk, [0.0, 0.0], _sigma, DURATION, 6, rtol=1e-12, max_steps=3)
    traj = example_b[2]
    reached = np.isfinite(np.asarray(traj.error_estimate))
    assert reached[0] and not reached[-1]
    assert np.all(np.isnan(np.asarray(traj.state)[~reached])) and np.all(np.isfinite(np.asarray(traj.state)[reached]))
    assert int(traj.steps_accepted[-1]) + int(traj.steps_rejected[-1]) <= 300


@pytest.mark.parametrize("rtol, atol, max_steps, match", [
    (-1.0, None, None, "`rtol` must be a finite number >= 0"),
    (None, float("nan"), None, "`atol` must be a finite number >= 0"),
    (0.0, 0.0, None, "must not both be 0"),
    ("tight", None, None, "`rtol` must be a real number"),
    (None, None, 10, "`max_steps` must come with `rtol` or `atol`"),
    (1e-6, None, 0, "`max_steps` must be a Python int >= 1"),
])
def test_tolerance_arguments(rtol, atol, max_steps, match):
    with pytest.raises((TypeError, ValueError), match=match):
        _adaptive.control(rtol, atol, max_steps, jnp.float64)


def test_one_tolerance_sets_the_other():
    for given, expected in itertools.product(("rtol", "atol"), [1e-7]):
        tol = _adaptive.control(**{"rtol": None, "atol": None, given: expected}, max_steps=None, dtype=jnp.float64)
        assert float(tol.rtol) == float(tol.atol) == expected and tol.max_steps == _adaptive.MAX_STEPS
