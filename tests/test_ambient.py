"""One model on charts and level sets: the geometry kernel, the chart-free drive, sliding, chart poles.

References: the chart and the level set of the same surface must give the same normals,
curvatures, relative curvature and rates (two independent code paths: second derivatives
of a parameterization against the projected Hessian of ``f``); a ball on a plane against
the exact rigid-body solution (centre velocity ``r omega x e_z``, rotation from
``dR/dt = [omega] R`` by scipy's DOP853 at 1e-13); no slip checked from the sampled pose by
8th-order finite differences, independent of the rates that produced it.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import assert_rel, hat, rot_z
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import rolljax
from rolljax import paths, surfaces
from rolljax._contact.point import _frame_rotation, _pose, _relative, _relative_q, _rot2
from rolljax._drives.ambient import along_rates, ambient_rates
from rolljax._drives.forward import _along_rates, _forward_rates
from rolljax._geometry.surface import local_geometry

EXACT = 1e-12
RATES = 1e-10
N = 16  # random points per case

# chart, the same surface as a level set, a uv box away from the chart's singular points
PAIRS = {
    "sphere": (surfaces.sphere(1.3, (0.2, 0.0, -0.1)), surfaces.implicit_sphere(1.3, (0.2, 0.0, -0.1)),
               (0.4, 2.7), (-3.0, 3.0)),
    "ellipsoid": (surfaces.ellipsoid(1.5, 1.0, 0.7), surfaces.implicit_ellipsoid(1.5, 1.0, 0.7), (0.4, 2.7),
                  (-3.0, 3.0)),
    "torus": (surfaces.torus(2.0, 0.7), surfaces.implicit_torus(2.0, 0.7), (-3.0, 3.0), (-3.0, 3.0)),
    "plane": (surfaces.plane((0.1, -0.2, 0.3), (1.0, 0.2, 0.1), (0.3, 1.1, -0.2)),
              surfaces.implicit_plane((0.1, -0.2, 0.3), np.cross((1.0, 0.2, 0.1), (0.3, 1.1, -0.2))),
              (-1.0, 1.0), (-1.0, 1.0)),
    "cylinder": (surfaces.cylinder(0.7), surfaces.implicit_cylinder(0.7), (-3.0, 3.0), (-1.0, 1.0)),
}


def _uvs(rng, box_u, box_v, n=N):
    return jnp.asarray(np.stack([rng.uniform(*box_u, n), rng.uniform(*box_v, n)], -1))


@pytest.mark.parametrize("name", sorted(PAIRS))
def test_chart_and_level_set_agree(name):
    chart, level, box_u, box_v = PAIRS[name]
    uv = _uvs(np.random.default_rng(1), box_u, box_v)

    @jax.jit
    @jax.vmap
    def both(uv):
        x = chart(uv)
        c = rolljax.surface_curvatures(chart, uv, -1)
        i = rolljax.surface_curvatures(level, x, -1)
        return level.f(x), [(c, i, rolljax.surface_normal(chart, uv), rolljax.surface_normal(level, x))]

    f, out = both(uv)
    assert float(jnp.max(jnp.abs(f))) <= EXACT  # the level set is the chart's surface
    for c, i, n_c, n_i in out:
        assert_rel(n_i, n_c, EXACT)
        assert_rel(i.normal, c.normal, EXACT)
        for field in ("k1", "k2", "gaussian", "mean"):
            assert_rel(getattr(i, field), getattr(c, field), EXACT, err_msg=field)
        # principal directions agree up to sign where the curvatures are distinct
        distinct = np.asarray(c.k1 - c.k2) > 1e-6
        cos = np.abs(np.sum(np.asarray(i.d1) * np.asarray(c.d1), -1))
        assert_rel(cos[distinct], np.ones(int(distinct.sum())), 1e-9)


# (A, B, orientations): sphere, ellipsoid, torus as B or A; plane as A
CONTACTS = [
    ("plane", "sphere", 1, -1),
    ("plane", "ellipsoid", 1, -1),
    ("plane", "torus", 1, -1),
    ("torus", "sphere", 1, -1),
    ("sphere", "ellipsoid", 1, -1),
    ("ellipsoid", "torus", -1, -1),  # a torus rolling inside a hollow ellipsoid (A's normal points inward)
]


@pytest.mark.parametrize("fixed,moving,oa,ob", CONTACTS)
def test_relative_curvature_and_rates_agree(fixed, moving, oa, ob):
    """Chart state (uv_A, uv_B, psi) and ambient state (x_A, x_B, R) at the same contact: same everything."""
    ca, la, bua, bva = PAIRS[fixed]
    cb, lb, bub, bvb = PAIRS[moving]
    rng = np.random.default_rng(2)
    uva, uvb = _uvs(rng, bua, bva), _uvs(rng, bub, bvb)
    psi = jnp.asarray(rng.uniform(-3, 3, N))
    omega = jnp.asarray(rng.standard_normal((N, 3)))
    slip = jnp.asarray(rng.standard_normal((N, 3)))

    @jax.jit
    @jax.vmap
    def compare(uva, uvb, psi, omega, slip):
        ga = local_geometry(ca, uva, oa, "A")
        gb = local_geometry(cb, uvb, ob, "B")
        rotation, _ = _pose(ga, gb, psi)
        slip_t = slip - jnp.dot(slip, ga.frame[:, 2]) * ga.frame[:, 2]
        chart = _forward_rates(ga, gb, psi, ga.frame.T @ omega, ga.frame[:, :2].T @ slip_t)
        rel_c = _relative(ga, gb, psi)
        ia = local_geometry(la, ca(uva), oa, "A")
        ib = local_geometry(lb, cb(uvb), ob, "B")
        amb = ambient_rates(ia, ib, rotation, omega, slip)
        rel_i = _relative_q(ia, ib, _frame_rotation(ia, ib, rotation))
        # the public function, under vmap, on either kind of contact
        public_c = rolljax.relative_curvature(ca, cb, rolljax.ContactPoint(uva, uvb, psi), fixed_orientation=oa,
                                              moving_orientation=ob)
        public_i = rolljax.relative_curvature(la, lb, rolljax.AmbientContact(ca(uva), cb(uvb), rotation),
                                              fixed_orientation=oa, moving_orientation=ob)
        # roll_along's rates: a contact velocity on A (from a path's rate) and a spin
        d_uv = slip[:2]
        spin = omega[2]
        along_c = _along_rates(ga, gb, psi, d_uv, spin)
        along_i = along_rates(ia, ib, rotation, ga.jac @ d_uv, spin)
        return dict(
            along_omega=(along_i.omega, along_c.omega),
            along_moving_velocity=(along_i.rates[0], gb.jac @ along_c.d_uv_moving),
            velocity=(amb.velocity, chart.velocity),
            moving_velocity=(amb.rates[1], gb.jac @ chart.d_uv_moving),
            normal=(ia.frame[:, 2], ga.frame[:, 2]),
            q=(_frame_rotation(ga, gb, rotation), _rot2(psi)),
            eig=(jnp.linalg.eigvalsh(rel_i.matrix), jnp.linalg.eigvalsh(rel_c.matrix)),
            rcond=(rel_i.rcond, rel_c.rcond),
            public=(jnp.linalg.eigvalsh(public_i.matrix), jnp.linalg.eigvalsh(public_c.matrix)),
            public_rcond=(public_i.rcond, rel_c.rcond),
            slip=(amb.slip, chart.slip),
        )

    out = compare(uva, uvb, psi, omega, slip)
    for key, (a, c) in out.items():
        assert_rel(a, c, RATES if "velocity" in key or key in ("slip", "along_omega") else EXACT, err_msg=key)


# ----------------------------------------------------------------------------- long rolls without charts

R_BALL = 0.7
# One instance of each body for the whole file: the drives compile once per surface (and options), so
# tests that share them share the compilations.
BALL, GROUND = surfaces.implicit_sphere(R_BALL), surfaces.implicit_plane()
CHART_BALL, CHART_GROUND = surfaces.sphere(R_BALL), surfaces.plane()
STEPS = dict(steps=40, substeps=8)  # the short rolls below: h = duration / 320


def _omega(t):
    """A time-varying angular velocity with spin; |omega| about 2.6, turning in direction."""
    return jnp.stack([1.5 * jnp.cos(0.3 * t), 2.0 + 0.5 * jnp.sin(0.2 * t), 0.7 * jnp.sin(0.5 * t)])


def _omega_np(t):
    return np.array([1.5 * np.cos(0.3 * t), 2.0 + 0.5 * np.sin(0.2 * t), 0.7 * np.sin(0.5 * t)])


def _exact_ball_on_plane(times, rotation0, centre0):
    """Rotation from dR/dt = [omega] R and centre from dc/dt = r omega x e_z, by DOP853 at 1e-13."""

    def rhs(t, y):
        w = _omega_np(t)
        return np.concatenate([(hat(w) @ y[:9].reshape(3, 3)).ravel(), R_BALL * np.cross(w, [0.0, 0.0, 1.0])])

    sol = solve_ivp(rhs, (times[0], times[-1]), np.concatenate([rotation0.ravel(), centre0]), method="DOP853",
                    t_eval=times, rtol=1e-13, atol=1e-13)
    return sol.y[:9].T.reshape(-1, 3, 3), sol.y[9:].T


def test_ball_on_implicit_plane_matches_the_exact_rigid_motion():
    """More than 100 rad of rotation in changing directions, with spin: pose and contact to 1e-9."""
    ball, ground = BALL, GROUND
    rotation0 = jnp.asarray(expm(hat([0.3, -0.2, 0.5])))
    point_moving0 = -R_BALL * rotation0.T @ jnp.array([0.0, 0.0, 1.0])  # B's point touching the plane
    c0 = rolljax.AmbientContact(jnp.array([0.4, -0.3, 0.0]), point_moving0, rotation0)
    duration = 45.0  # the integral of |omega| is about 105 rad
    m = rolljax.roll_forward(ground, ball, c0, _omega, duration=duration, steps=900, substeps=32)
    turned = float(np.sum(np.linalg.norm(np.asarray(m.omega), axis=1)) * duration / 900)
    assert turned >= 100.0, turned
    rot, centre = _exact_ball_on_plane(np.asarray(m.time), np.asarray(rotation0), np.array([0.4, -0.3, R_BALL]))
    assert_rel(m.rotation, rot, 1e-9)
    assert_rel(m.translation, centre, 1e-9)
    e_z = np.array([0.0, 0.0, 1.0])
    assert_rel(m.point_moving, -R_BALL * np.einsum("nji,j->ni", rot, e_z), 1e-9)
    assert_rel(m.point_fixed, centre - R_BALL * e_z, 1e-9)
    assert float(jnp.max(jnp.abs(jax.vmap(ball.f)(m.point_moving)))) <= 1e-12
    assert float(jnp.max(jnp.abs(m.point_fixed[:, 2]))) <= 1e-12
    assert bool(m.regular.all())



def test_rotation_stays_on_so3_with_coarse_steps():
    """After every step R is put back on SO(3) to rounding, even when a coarse RK4 step (|omega| h about 0.7
    rad) leaves it 1e-5 off, as one Newton-Schulz step alone did; the contact stays on both level sets."""
    c0 = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -R_BALL]), jnp.eye(3))
    m = rolljax.roll_forward(GROUND, BALL, c0, lambda t: 3.0 * jnp.array([jnp.cos(0.3 * t), jnp.sin(0.7 * t), 0.5]),
                             duration=10.0, steps=50, substeps=1)
    rot = np.asarray(m.rotation)
    assert np.abs(np.einsum("nji,njk->nik", rot, rot) - np.eye(3)).max() <= 1e-14
    assert np.all(np.linalg.det(rot) > 0.0)
    assert float(jnp.max(jnp.abs(jax.vmap(BALL.f)(m.point_moving)))) <= 1e-12


# 100 full turns about an axis that turns about e_z at ALPHA: omega(t) = Rz(ALPHA t) W0, so that
# R(t) = Rz(ALPHA t) exp(t [W0 - ALPHA e_z]) R0 (differentiate: both sides obey dR/dt = [omega] R), and the
# centre of a ball on the plane z = 0 moves with r omega x e_z, integrated in closed form below.
W0, ALPHA, TURNS = np.array([2.0, 0.5, 0.8]), 0.35, 100
TURNS_DURATION = TURNS * 2 * np.pi / float(np.linalg.norm(W0))
TOL = dict(rtol=1e-12, atol=1e-12, max_steps=80_000)  # Dormand-Prince 5(4): about 38,000 steps on the plane


def _turning_omega(t):
    c, s = jnp.cos(ALPHA * t), jnp.sin(ALPHA * t)
    return jnp.stack([c * W0[0] - s * W0[1], s * W0[0] + c * W0[1], W0[2] + 0.0 * t])


def test_a_hundred_full_turns_on_a_plane_match_the_closed_form():
    """100 turns (628 rad) in a turning direction with spin, to a tolerance: pose and contact to 1e-9 of the
    closed form, and the contact on B is -r R^T e_z."""
    rotation0 = expm(hat([0.3, -0.2, 0.5]))
    centre0 = np.array([0.4, -0.3, R_BALL])
    c0 = rolljax.AmbientContact(jnp.array([0.4, -0.3, 0.0]), jnp.asarray(-R_BALL * rotation0.T[:, 2]),
                                jnp.asarray(rotation0))
    m = rolljax.roll_forward(GROUND, BALL, c0, _turning_omega, duration=TURNS_DURATION, steps=400, **TOL)
    t = np.asarray(m.time)
    turned = float(np.linalg.norm(np.asarray(m.omega), axis=1).mean()) * TURNS_DURATION / (2 * np.pi)
    assert turned >= TURNS - 1e-9, turned
    w = W0 - ALPHA * np.array([0.0, 0.0, 1.0])
    rot = np.stack([rot_z(ALPHA * ti) @ expm(ti * hat(w)) @ rotation0 for ti in t])
    int_wx = (np.sin(ALPHA * t) * W0[0] + (np.cos(ALPHA * t) - 1.0) * W0[1]) / ALPHA
    int_wy = ((1.0 - np.cos(ALPHA * t)) * W0[0] + np.sin(ALPHA * t) * W0[1]) / ALPHA
    centre = centre0 + R_BALL * np.stack([int_wy, -int_wx, 0.0 * t], 1)  # c' = r (w_y, -w_x, 0)
    assert_rel(m.rotation, rot, 1e-9)
    assert_rel(m.translation, centre, 1e-9)
    assert_rel(m.point_moving, -R_BALL * rot[:, 2, :], 1e-9)  # -r R^T e_z
    assert float(jnp.max(jnp.abs(m.point_fixed[:, 2]))) <= 1e-12
    assert float(jnp.max(jnp.abs(jax.vmap(BALL.f)(m.point_moving)))) <= 1e-12

_FD8 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])


def _material_velocity(m, dt):
    """B's material velocity at the contact, d/dt (R) p_B + d/dt T, by 8th-order central differences of the pose."""
    rot, trans = np.asarray(m.rotation), np.asarray(m.translation)
    n = len(rot)
    k = np.arange(4, n - 4)
    d_rot = sum(c * rot[k + j - 4] for j, c in enumerate(_FD8)) / dt
    d_trans = sum(c * trans[k + j - 4] for j, c in enumerate(_FD8)) / dt
    return np.einsum("nij,nj->ni", d_rot, np.asarray(m.point_moving)[k]) + d_trans


@pytest.mark.parametrize("fixed", ["ellipsoid", "torus"])
def test_ball_rolls_on_curved_level_sets_without_slip(fixed):
    """No slip from the sampled pose alone, and both points on their surfaces, along the whole roll."""
    grounds = {"ellipsoid": surfaces.implicit_ellipsoid(1.5, 1.0, 0.7), "torus": surfaces.implicit_torus(2.0, 0.5)}
    ground = grounds[fixed]
    start = {"ellipsoid": jnp.array([0.0, 0.0, 0.7]), "torus": jnp.array([2.5, 0.0, 0.0])}[fixed]
    ball = surfaces.implicit_sphere(0.4)
    n_a = rolljax.surface_normal(ground, start)
    rotation0 = jnp.asarray(expm(hat([0.1, 0.2, 0.3])))
    c0 = rolljax.AmbientContact(start, -0.4 * rotation0.T @ n_a, rotation0)
    steps, duration = 500, 10.0
    m = rolljax.roll_forward(ground, ball, c0, lambda t: 0.6 * _omega(t), duration=duration, steps=steps,
                             substeps=4)
    slip = _material_velocity(m, duration / steps)
    assert float(np.max(np.linalg.norm(slip, axis=1))) <= 1e-9 * float(np.max(m.speed))
    assert float(jnp.max(jnp.abs(jax.vmap(ground.f)(m.point_fixed)))) <= 1e-12
    assert float(jnp.max(jnp.abs(jax.vmap(ball.f)(m.point_moving)))) <= 1e-12
    # the frames coincide: B's normal carried into A is A's normal, and the points coincide
    n_b = jax.vmap(lambda x: rolljax.surface_normal(ball, x, -1))(m.point_moving)
    assert_rel(jnp.einsum("nij,nj->ni", m.rotation, n_b), m.normal, 1e-12)
    assert_rel(jnp.einsum("nij,nj->ni", m.rotation, m.point_moving) + m.translation, m.point_fixed, 1e-12)
    assert float(np.min(m.speed)) > 0.1  # it really rolled
    assert float(np.ptp(np.asarray(m.point_fixed), axis=0).max()) > 0.5



def test_a_hundred_full_turns_on_an_ellipsoid_without_slip():
    """The same 100 turns of a ball on a level-set ellipsoid: no slip from the sampled pose alone (1e-9 of the
    contact speed), both points on their surfaces (1e-12) and the normals aligned (1e-12) at every sample."""
    ground, ball = surfaces.implicit_ellipsoid(1.5, 1.0, 0.7), surfaces.implicit_sphere(0.4)
    start = jnp.array([0.0, 0.0, 0.7])
    rotation0 = jnp.asarray(expm(hat([0.1, 0.2, 0.3])))
    c0 = rolljax.AmbientContact(start, -0.4 * rotation0.T @ rolljax.surface_normal(ground, start), rotation0)
    steps = 16_000  # about 0.04 rad of B's rotation per sample, for the 8th-order differences of the pose
    m = rolljax.roll_forward(ground, ball, c0, _turning_omega, duration=TURNS_DURATION, steps=steps, **TOL)
    turned = float(np.linalg.norm(np.asarray(m.omega), axis=1).mean()) * TURNS_DURATION / (2 * np.pi)
    assert turned >= TURNS - 1e-9, turned
    slip = _material_velocity(m, TURNS_DURATION / steps)
    assert float(np.max(np.linalg.norm(slip, axis=1))) <= 1e-9 * float(np.max(m.speed))
    assert float(jnp.max(jnp.abs(jax.vmap(ground.f)(m.point_fixed)))) <= 1e-12
    assert float(jnp.max(jnp.abs(jax.vmap(ball.f)(m.point_moving)))) <= 1e-12
    n_b = jax.vmap(lambda x: rolljax.surface_normal(ball, x, -1))(m.point_moving)
    assert_rel(jnp.einsum("nij,nj->ni", m.rotation, n_b), m.normal, 1e-12)
    assert float(np.ptp(np.asarray(m.point_fixed), axis=0).min()) > 0.5  # it wandered over the ellipsoid

# ----------------------------------------------------------------------------- sliding


def _ball_start(r=R_BALL):
    rotation0 = jnp.asarray(expm(hat([0.3, -0.2, 0.5])))
    return rolljax.AmbientContact(jnp.array([0.4, -0.3, 0.0]), -r * rotation0.T @ jnp.array([0.0, 0.0, 1.0]),
                                  rotation0)


def test_roll_along_on_a_level_set_ball_matches_the_chart_ball():
    """Pure rolling around a circle on the plane (Johnson's ball): chart form and chart-free form, same motion."""
    path = paths.circle([0.0, 0.0], 2.0, rate=0.5)
    uv0 = jnp.array([np.pi / 2, 0.0])
    chart = rolljax.roll_along(CHART_GROUND, path, CHART_BALL, uv0, np.pi / 2, duration=4.0, steps=40, substeps=16)
    rotation0, _ = rolljax.contact_pose(CHART_GROUND, CHART_BALL, rolljax.ContactPoint(path(0.0), uv0, np.pi / 2))
    level = rolljax.roll_along(CHART_GROUND, path, BALL, CHART_BALL(uv0), rotation0, duration=4.0, steps=40,
                               substeps=16)
    assert isinstance(level, rolljax.Motion) and bool(level.regular.all())
    for field in ("rotation", "translation", "omega", "point_fixed", "point_moving", "normal"):
        assert_rel(getattr(level, field), getattr(chart, field), 1e-9, err_msg=field)
    assert float(jnp.max(jnp.abs(jax.vmap(BALL.f)(level.point_moving)))) <= 1e-12
    # no spin: omega is tangent to the plane
    assert float(jnp.max(jnp.abs(level.omega[:, 2]))) <= 1e-12


def test_sliding_and_spinning_in_place():
    ball, ground = BALL, GROUND
    c0 = _ball_start()
    v = jnp.array([0.5, -0.2, 0.0])
    m = rolljax.roll_forward(ground, ball, c0, jnp.zeros(3), duration=2.0, slip=v, **STEPS)
    centre0 = np.array([0.4, -0.3, R_BALL])
    assert_rel(m.translation, centre0 + np.asarray(m.time)[:, None] * np.asarray(v), EXACT)  # B translates by v t
    assert_rel(m.point_moving, np.broadcast_to(c0.point_moving, m.point_moving.shape), EXACT)  # same point of B
    assert_rel(m.slip, np.broadcast_to(v, m.slip.shape), EXACT)
    # spinning in place: omega along the normal, no slip: both contact points stay
    m = rolljax.roll_forward(ground, ball, c0, jnp.array([0.0, 0.0, 1.7]), duration=2.0, slip=jnp.zeros(3), **STEPS)
    assert_rel(m.point_fixed, np.broadcast_to(c0.point_fixed, m.point_fixed.shape), EXACT)
    assert_rel(m.point_moving, np.broadcast_to(c0.point_moving, m.point_moving.shape), EXACT)
    assert_rel(m.rotation[-1], expm(hat([0.0, 0.0, 3.4])) @ np.asarray(c0.rotation), 1e-9)


def test_zero_slip_reproduces_rolling():
    plane, sphere = CHART_GROUND, CHART_BALL
    c0 = rolljax.ContactPoint(jnp.array([0.1, 0.2]), jnp.array([1.2, 0.3]), 0.4)
    w = jnp.array([0.3, 1.1, -0.4])
    a = rolljax.roll_forward(plane, sphere, c0, w, duration=1.0, **STEPS)
    b = rolljax.roll_forward(plane, sphere, c0, w, duration=1.0, slip=jnp.zeros(3), **STEPS)
    c = rolljax.roll_forward(plane, sphere, c0, w, duration=1.0, slip=lambda t: jnp.zeros(3), **STEPS)
    for field in a._fields:
        assert_rel(getattr(b, field), getattr(a, field), 1e-14, err_msg=field)
        assert_rel(getattr(c, field), getattr(a, field), 1e-14, err_msg=field)


def test_skidding_ball_matches_its_closed_form():
    """Constant omega and slip on a plane: T = T0 + t (s + r omega x e_z), R = exp(t [omega]) R0, p_B = -r R^T e_z."""
    ball, ground = BALL, GROUND
    c0 = _ball_start()
    w, s = np.array([0.8, -1.1, 0.6]), np.array([0.3, 0.25, 0.0])
    m = rolljax.roll_forward(ground, ball, c0, jnp.asarray(w), duration=2.0, slip=jnp.asarray(s), **STEPS)
    t = np.asarray(m.time)
    e_z = np.array([0.0, 0.0, 1.0])
    centre = np.array([0.4, -0.3, R_BALL]) + t[:, None] * (s + R_BALL * np.cross(w, e_z))
    rot = np.stack([expm(ti * hat(w)) @ np.asarray(c0.rotation) for ti in t])
    assert_rel(m.translation, centre, 1e-9)
    assert_rel(m.rotation, rot, 1e-9)
    assert_rel(m.point_moving, -R_BALL * np.einsum("nji,j->ni", rot, e_z), 1e-9)
    # the same skid with the chart ball (its contact stays away from the chart's poles)
    plane, sphere = CHART_GROUND, CHART_BALL
    uv0 = jnp.array([np.arccos(float(c0.point_moving[2]) / R_BALL), np.arctan2(float(c0.point_moving[1]),
                                                                                float(c0.point_moving[0]))])
    angle0 = rolljax.contact_angle(plane, sphere, c0.point_fixed[:2], uv0, c0.rotation)
    chart = rolljax.roll_forward(plane, sphere, rolljax.ContactPoint(c0.point_fixed[:2], uv0, angle0), jnp.asarray(w),
                                 duration=2.0, slip=jnp.asarray(s), **STEPS)
    assert_rel(chart.translation, centre, 1e-9)
    assert_rel(chart.rotation, rot, 1e-9)
    assert_rel(chart.slip, np.broadcast_to(s, chart.slip.shape), EXACT)


# ----------------------------------------------------------------------------- chart poles


def _through_the_pole():
    """A chart ball on a plane, touching at colatitude 0.5, rolled towards its chart's pole u = 0."""
    plane, sphere = CHART_GROUND, CHART_BALL
    c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([0.5, 0.0]), jnp.pi / 2)
    return plane, sphere, c0


def test_chart_pole_raises_eagerly_and_is_flagged_under_jit():
    plane, sphere, c0 = _through_the_pole()
    w = jnp.array([1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"`moving_surface` is singular at uv = .*reached at sample \d+.*pole.*"
                                         r"ImplicitSurface"):
        rolljax.roll_forward(plane, sphere, c0, w, duration=R_BALL, steps=20)
    traj = jax.jit(lambda c: rolljax.roll_forward(plane, sphere, c, w, duration=R_BALL, steps=20))(c0)
    regular = np.asarray(traj.regular)
    first = int(np.argmax(~regular))
    assert 0 < first < 20 and not regular[first:].any() and regular[:first].all()
    u = np.asarray(traj.uv_moving[:, 0])
    assert np.min(np.abs(u[: first + 1])) < 0.05  # the contact reached the pole's neighbourhood there
    # the same roll on the level-set ball goes through without a flag, and rolls the centre by r * angle
    rot0, _ = rolljax.contact_pose(plane, sphere, c0)
    m = rolljax.roll_forward(GROUND, BALL, rolljax.AmbientContact(jnp.zeros(3), sphere(c0.uv_moving), rot0), w,
                             duration=1.0, slip=jnp.zeros(3), **STEPS)
    assert bool(m.regular.all())
    assert_rel(m.translation[-1], np.array([0.0, -R_BALL, R_BALL]), 1e-9)  # r omega x e_z = -r y


def test_level_sets_are_regular_however_far_the_normal_turns_between_samples():
    """A level set has no pole: a normal turning by more than 90 degrees between two samples (a long step
    on a curved A) is no singularity, and an eager call does not raise."""
    ground = surfaces.implicit_ellipsoid(1.5, 1.0, 0.7)
    ball = surfaces.implicit_sphere(0.4)
    start = jnp.array([0.0, 0.0, 0.7])
    c0 = rolljax.AmbientContact(start, jnp.array([0.0, 0.0, -0.4]), jnp.eye(3))
    # two samples 3 time units apart with 64 substeps each: the contact goes over the ellipsoid's side
    m = rolljax.roll_forward(ground, ball, c0, jnp.array([0.0, 1.5, 0.0]), duration=6.0, steps=2, substeps=64)
    turned = np.einsum("ni,ni->n", np.asarray(m.normal[1:]), np.asarray(m.normal[:-1]))
    assert turned.min() < 0.0  # the normal did turn by more than 90 degrees between two samples
    assert bool(m.regular.all())
    assert float(jnp.max(jnp.abs(jax.vmap(ground.f)(m.point_fixed)))) <= 1e-12


def test_outer_jit_with_a_constant_start():
    """A start closed over by an outer jit is a constant, but its geometry is traced there: no eager check."""
    c0 = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -R_BALL]), jnp.eye(3))
    run = jax.jit(lambda w: rolljax.roll_forward(GROUND, BALL, c0, w, duration=1.0, **STEPS).translation[-1])
    eager = rolljax.roll_forward(GROUND, BALL, c0, jnp.array([0.0, 1.0, 0.0]), duration=1.0, **STEPS).translation[-1]
    np.testing.assert_allclose(run(jnp.array([0.0, 1.0, 0.0])), eager, rtol=1e-14)
    assert_rel(eager, np.array([R_BALL, 0.0, R_BALL]), 1e-9)  # r omega x e_z, omega = e_y: +x
