"""Any-order derivatives of the forward drives (rolljax.forward_derivatives), checked in float64.

1. Order 2 against the second-order contact kinematics (Sarkar, Kumar and Yun, J. Appl. Mech. 1996;
   Woodruff and Lynch, J. Appl. Mech. 2019), derived in docs/forward.md ("Second-order contact
   kinematics") and implemented here from scratch in numpy: the normals of the level sets with their
   first and second derivatives written by hand (checked against central differences), the contact
   velocity from the first-order equation, the acceleration from the one differentiated once more, as
   a 3x3 linear system.  The ball on a plane also by its elementary closed form (A2 reduced by hand).
2. Orders 3 to 6: Taylor mode against nested forward mode (``method="jacfwd"``) up to the order whose
   compile time stays reasonable, and above it against one forward-mode derivative of the lower-order
   expansion along the motion (``d/de`` of the order-k coefficients about ``t = e`` is coefficient
   ``k + 1``).
3. Order 1 equals the rates ``roll_forward`` integrates (its first sample), and the Taylor polynomial
   predicts its motion.
4. The chart form, the chart-free form on charts and on level sets give the same derivatives; jit,
   vmap, grad; errors.

The cases: a ball on a plane (chart form, omega in contact coordinates), a ball on an ellipsoid
(chart form, with slip), an ellipsoid rolling on a torus (both level sets, with slip), the last also
at a contact where both normals are horizontal (the seam of the level sets' tangent frames).
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import assert_rel, hat
from scipy.spatial.transform import Rotation

import rolljax
from rolljax import surfaces

CLOSED = 1e-10  # against the closed forms
METHODS = 1e-11  # Taylor mode against nested forward mode
EXACT = 1e-13  # the same rates

FIELDS = ("point_fixed", "point_moving", "normal", "rotation", "translation", "omega")


# ----------------------------------------------------------------------------- inputs (module level:
# the same functions in every test, so that each compilation is shared)


def omega_plane(t):
    return jnp.stack([0.3 + 0.5 * t, -1.1 + 0.2 * jnp.sin(2 * t), 0.4 * jnp.cos(t) + 0.1 * t**3])


def omega_ellipsoid(t):
    return jnp.stack([-0.6 + 0.3 * jnp.sin(t), 0.9 - 0.4 * t**2, 0.7 + 0.5 * t])


def slip_ellipsoid(t):  # with a normal part, which does not enter
    return jnp.stack([0.2 - 0.3 * t, 0.1 * jnp.exp(t), 0.05 + t**2])


def omega_torus(t):
    return jnp.stack([0.3 + 0.5 * t, -1.1 + 0.2 * jnp.sin(2 * t), 0.4 * jnp.cos(t)])


def slip_torus(t):
    return jnp.stack([-0.1 + 0.4 * jnp.cos(3 * t), 0.25 * t, 0.3 - 0.1 * t])


# ----------------------------------------------------------------------------- closed forms (numpy)


class Level(NamedTuple):
    """A level set in closed form: ``grad f``, ``hess f`` and ``third(x, u) = D^3 f[u, u]``."""

    grad: Callable
    hess: Callable
    third: Callable


def plane_level(normal=(0.0, 0.0, 1.0)):
    m = np.asarray(normal, float)
    return Level(lambda x: m, lambda x: np.zeros((3, 3)), lambda x, u: np.zeros(3))


def sphere_level(center=(0.0, 0.0, 0.0)):  # f = |x - c|^2 / 2
    c = np.asarray(center, float)
    return Level(lambda x: x - c, lambda x: np.eye(3), lambda x, u: np.zeros(3))


def ellipsoid_level(a, b, c):  # f = (x^2/a^2 + y^2/b^2 + z^2/c^2 - 1) / 2
    d = np.array([a, b, c], float) ** -2
    return Level(lambda x: d * x, lambda x: np.diag(d), lambda x, u: np.zeros(3))


def torus_level(big, small):  # f = q^2 - 4 R^2 (x^2 + y^2), q = |x|^2 + R^2 - r^2
    flat = np.diag([1.0, 1.0, 0.0])

    def grad(x):
        q = x @ x + big**2 - small**2
        return 4 * q * x - 8 * big**2 * flat @ x

    def hess(x):
        q = x @ x + big**2 - small**2
        return 4 * q * np.eye(3) + 8 * np.outer(x, x) - 8 * big**2 * flat

    return Level(grad, hess, lambda x, u: 16 * (x @ u) * u + 8 * (u @ u) * x)


def normal_jet(level, x, o):
    """``n = o grad f / |grad f|``, its Jacobian ``J`` and ``K(u) = D^2 n[u, u]`` (by hand)."""
    g, h = level.grad(x), level.hess(x)
    q = np.linalg.norm(g)
    e = g / q
    jac = o * (np.eye(3) - np.outer(e, e)) @ h / q

    def second(u):
        hu, gam = h @ u, level.third(x, u)
        return o * (gam - e * (e @ gam)) / q + o * (-2 * (e @ hu) * hu - (hu @ hu) * e + 3 * (e @ hu) ** 2 * e) / q**2

    return o * e, jac, second


def tangent_basis(n):
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    return np.stack([t1, np.cross(n, t1)], axis=1)


def second_order(jet_a, jet_b, pa, pb, rotation, omega, domega, slip, dslip):
    """The second-order contact kinematics (docs/forward.md), in ambient coordinates.

    ``jet_a``, ``jet_b``: :func:`normal_jet` of A at ``pa`` (A's coordinates) and of B at ``pb`` (B's);
    ``slip`` the given slip and ``dslip`` its derivative (only the tangential part enters).  Returns the
    value and the first two derivatives of the contact points, the normal, B's pose and omega.
    """
    n, ja, ka = jet_a
    nb, jb, kb = jet_b
    r = rotation
    proj = np.eye(3) - np.outer(n, n)
    basis = tangent_basis(n)
    jb_a = r @ jb @ r.T  # B's normal derivative carried into A
    m = ja - jb_a
    s = proj @ slip
    # first order: N_A' = (R N_B)' with p_A' = v, R p_B' = v - s, v tangent
    v = basis @ np.linalg.solve(basis.T @ m @ basis, basis.T @ (np.cross(omega, n) - jb_a @ s))
    w = v - s
    pb1 = r.T @ w
    dn = ja @ v
    ds = proj @ dslip - (np.outer(dn, n) + np.outer(n, dn)) @ slip  # d/dt (P s_in)
    # second order: N_A'' = (R N_B)'' (E2) with R p_B'' = a - s' - omega x w (B2), n . a = -v . J_A v (N2)
    rhs = (np.cross(domega, n) + np.cross(omega, np.cross(omega, n)) + 2 * np.cross(omega, r @ jb @ pb1)
           + r @ kb(pb1) - ka(v) - jb_a @ (ds + np.cross(omega, w)))
    a = np.linalg.solve(np.vstack([basis.T @ m, n]), np.concatenate([basis.T @ rhs, [-v @ ja @ v]]))
    pb2 = r.T @ (a - ds - np.cross(omega, w))
    r1 = hat(omega) @ r
    r2 = (hat(domega) + hat(omega) @ hat(omega)) @ r
    out = dict(
        point_fixed=(pa, v, a), point_moving=(pb, pb1, pb2), normal=(n, dn, ja @ a + ka(v)),
        rotation=(r, r1, r2),
        translation=(pa - r @ pb, v - r1 @ pb - r @ pb1, a - r2 @ pb - 2 * r1 @ pb1 - r @ pb2),
        omega=(omega, domega),
    )
    # self-checks of the closed form, none of them imposed: the normal part of (E2), B's surface
    # constraint, and the translation from the slip's definition T' = s - omega x R p_B
    n_b2 = r2 @ nb + 2 * r1 @ (jb @ pb1) + r @ (kb(pb1) + jb @ pb2)
    assert_rel(out["normal"][2], n_b2, 1e-12, err_msg="(R N_B)'' = N_A''")
    assert abs(nb @ pb2 + pb1 @ jb @ pb1) <= 1e-12 * max(1.0, np.linalg.norm(pb2))
    t2 = ds - np.cross(domega, r @ pb) - np.cross(omega, r1 @ pb + w)
    assert_rel(out["translation"][2], t2, 1e-12, err_msg="T'' from the slip")
    return out


def ball_on_plane(radius, rotation, omega, domega):
    """The ball on the plane z = 0 without slip, elementary: the contact follows the centre."""
    ez = np.array([0.0, 0.0, 1.0])
    return dict(point_fixed=(radius * np.cross(omega, ez), radius * np.cross(domega, ez)),
                point_moving=(radius * rotation.T @ np.cross(omega, ez),
                              radius * rotation.T @ (np.cross(domega, ez) - np.cross(omega, np.cross(omega, ez)))))


def time_derivatives(fn):
    """An input's value and first derivative at 0 (forward mode on the input alone)."""
    value, rate = jax.jvp(fn, (jnp.zeros(()),), (jnp.ones(()),))
    return np.asarray(value), np.asarray(rate)


# ----------------------------------------------------------------------------- the cases


class Case(NamedTuple):
    fixed: Callable
    moving: Callable
    omega: Callable
    slip: Callable | None
    omega_coordinates: str
    level_fixed: Level
    level_moving: Level
    contacts: dict


def _ambient(pa, pb, na, nb, spin):
    """An AmbientContact: B's rotation takes ``nb`` onto ``na``, then turns by ``spin`` about ``na``."""
    align, _ = Rotation.align_vectors(na[None], nb[None])
    rotation = (Rotation.from_rotvec(spin * na) * align).as_matrix()
    return rolljax.AmbientContact(jnp.asarray(pa), jnp.asarray(pb), jnp.asarray(rotation))


def _torus_contact(u, v, pb, spin):
    big, small, axes = 2.0, 0.7, np.array([0.6, 0.45, 0.35])
    pa = np.array([(big + small * np.cos(v)) * np.cos(u), (big + small * np.cos(v)) * np.sin(u), small * np.sin(v)])
    na = np.array([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])
    nb = -(pb / axes**2) / np.linalg.norm(pb / axes**2)  # into B
    return _ambient(pa, pb, na, nb, spin)


CASES = {
    "ball_plane": Case(surfaces.plane(), surfaces.sphere(0.8), omega_plane, None, "contact", plane_level(),
                       sphere_level(), {"a": rolljax.ContactPoint(jnp.array([0.3, -0.2]), jnp.array([1.9, 0.7]),
                                                                   jnp.asarray(0.4))}),
    "ball_ellipsoid": Case(surfaces.ellipsoid(1.5, 1.0, 0.7), surfaces.sphere(0.4), omega_ellipsoid, slip_ellipsoid,
                           "fixed", ellipsoid_level(1.5, 1.0, 0.7), sphere_level(),
                           {"a": rolljax.ContactPoint(jnp.array([1.1, 0.6]), jnp.array([2.2, -0.9]),
                                                      jnp.asarray(-0.8))}),
    "torus_ellipsoid": Case(
        surfaces.implicit_torus(2.0, 0.7), surfaces.implicit_ellipsoid(0.6, 0.45, 0.35), omega_torus, slip_torus,
        "fixed", torus_level(2.0, 0.7), ellipsoid_level(0.6, 0.45, 0.35),
        {"a": _torus_contact(0.3, 0.6, np.array([0.6 * np.sin(2.4) * np.cos(0.5), 0.45 * np.sin(2.4) * np.sin(0.5),
                                                  0.35 * np.cos(2.4)]), 0.7),
         # both normals horizontal: the seam of the normal-built tangent frames
         "seam": _torus_contact(0.3, 0.0, np.array([0.6 * np.cos(2.0), 0.45 * np.sin(2.0), 0.0]), -1.2)},
    ),
}
ORIENTATIONS = (1, -1)


@functools.cache
def derivatives(case, contact, order, method="taylor"):
    c = CASES[case]
    d = rolljax.forward_derivatives(c.fixed, c.moving, c.contacts[contact], c.omega, order, slip=c.slip,
                                    omega_coordinates=c.omega_coordinates, method=method)
    return jax.tree_util.tree_map(np.asarray, d)


# ----------------------------------------------------------------------------- 1. order 2: closed forms


def test_normal_jets_by_hand_match_finite_differences():
    """The hand-written J and D^2 n of the test's closed form, against central differences."""
    rng = np.random.default_rng(0)
    levels = ((ellipsoid_level(1.5, 1.0, 0.7), np.array([0.9, -0.5, 0.3])),
              (torus_level(2.0, 0.7), np.array([1.8, 0.9, 0.4])), (sphere_level((0.1, 0, 0)), rng.normal(size=3)))
    for level, x in levels:
        n, jac, second = normal_jet(level, x, -1)
        u = rng.normal(size=3)
        h = 1e-3
        nf = lambda y, level=level: normal_jet(level, y, -1)[0]  # noqa: E731
        d1 = (8 * (nf(x + h * u) - nf(x - h * u)) - (nf(x + 2 * h * u) - nf(x - 2 * h * u))) / (12 * h)
        d2 = (-(nf(x + 2 * h * u) + nf(x - 2 * h * u)) + 16 * (nf(x + h * u) + nf(x - h * u)) - 30 * n) / (12 * h * h)
        assert_rel(jac @ u, d1, 1e-9)
        assert_rel(second(u), d2, 1e-8)


@pytest.mark.parametrize("case, contact", [("ball_plane", "a"), ("ball_ellipsoid", "a"), ("torus_ellipsoid", "a"),
                                           ("torus_ellipsoid", "seam")])
def test_order_2_matches_second_order_contact_kinematics(case, contact):
    c = CASES[case]
    d = derivatives(case, contact, 2)
    pa, pb, rotation = d.point_fixed[0], d.point_moving[0], d.rotation[0]
    jet_a = normal_jet(c.level_fixed, pa, ORIENTATIONS[0])
    jet_b = normal_jet(c.level_moving, pb, ORIENTATIONS[1])
    # the state at t = 0: both points on their surfaces, R a rotation taking B's normal onto A's
    assert_rel(rotation.T @ rotation, np.eye(3), EXACT)
    assert_rel(rotation @ jet_b[0], jet_a[0], 1e-12)
    assert_rel(d.normal[0], jet_a[0], 1e-12)
    omega, domega = time_derivatives(c.omega)
    # (omega in contact coordinates on the plane: its contact frame S_u/|S_u|, n x S_u/|S_u|, n is e_x, e_y, e_z)
    slip, dslip = time_derivatives(c.slip) if c.slip is not None else (np.zeros(3), np.zeros(3))
    expected = second_order(jet_a, jet_b, pa, pb, rotation, omega, domega, slip, dslip)
    scale = max(1.0, float(np.max(np.abs(expected["point_fixed"][2]))))
    for field in FIELDS:
        got = getattr(d, field)
        for k, value in enumerate(expected[field]):
            assert_rel(got[k], value, CLOSED, atol_scale=scale, err_msg=f"{field}[{k}]")
    if case == "ball_plane":  # the elementary closed form
        simple = ball_on_plane(0.8, rotation, omega, domega)
        for field, values in simple.items():
            for k, value in enumerate(values, start=1):
                assert_rel(getattr(d, field)[k], value, CLOSED, err_msg=f"{field}[{k}], elementary")
        assert_rel(d.translation[2], 0.8 * np.cross(domega, [0.0, 0.0, 1.0]), CLOSED)  # the centre's acceleration


def test_point_fixed_in_b():
    """x'' = R'' x_B + T'' of the closed form; entry 1 is omega x (x - p_A) + s."""
    c = CASES["ball_ellipsoid"]
    x_b = np.array([0.1, -0.3, 0.2])
    x = np.asarray(rolljax.forward_point_derivatives(c.fixed, c.moving, c.contacts["a"], c.omega, x_b, 2,
                                                     slip=c.slip))
    d = derivatives("ball_ellipsoid", "a", 2)
    jet_a = normal_jet(c.level_fixed, d.point_fixed[0], 1)
    jet_b = normal_jet(c.level_moving, d.point_moving[0], -1)
    omega, domega = time_derivatives(c.omega)
    slip, dslip = time_derivatives(c.slip)
    e = second_order(jet_a, jet_b, d.point_fixed[0], d.point_moving[0], d.rotation[0], omega, domega, slip, dslip)
    for k in range(3):
        assert_rel(x[k], e["rotation"][k] @ x_b + e["translation"][k], CLOSED)
    n = jet_a[0]
    slip_t = slip - (slip @ n) * n
    assert_rel(x[1], np.cross(omega, x[0] - d.point_fixed[0]) + slip_t, CLOSED)


# ----------------------------------------------------------------------------- 2. orders 3 to 6

# nested forward mode compiles in time exponential in the order (measured under load: 25-100 s at
# order 3 or 4): up to these orders it is the reference, above them the shift identity below
REFERENCE_ORDER = {"ball_plane": 3, "ball_ellipsoid": 3, "torus_ellipsoid": 4}


def _assert_series(got, expected, rtol, orders, what):
    for field in FIELDS + ("state",):
        a, b = getattr(got, field), getattr(expected, field)
        for k in orders:
            scale = max(1.0, float(np.max(np.abs(b[k]))))
            assert_rel(a[k], b[k], rtol, atol_scale=scale, err_msg=f"{what}: {field}[{k}]")


@pytest.mark.slow
@pytest.mark.parametrize("case, contact", [("ball_plane", "a"), ("ball_ellipsoid", "a"), ("torus_ellipsoid", "a"),
                                           ("torus_ellipsoid", "seam")])
def test_taylor_matches_nested_forward_mode(case, contact):
    top = REFERENCE_ORDER[case]
    reference = derivatives(case, contact, top, "jacfwd")
    _assert_series(derivatives(case, contact, 6), reference, METHODS, range(top + 1), "order 6")
    _assert_series(derivatives(case, contact, 2), reference, METHODS, range(3), "order 2 (unrolled)")


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_orders_up_to_6_by_forward_mode_along_the_motion(case):
    """Coefficient k + 1 about t = 0 is d/de of coefficient k about t = e (forward mode through the expansion).

    The expansion about ``t = e`` starts from the state at ``e`` to first order, ``y(0) + e y'(0)``
    (enough for one derivative at ``e = 0``), with the inputs shifted by ``e``.  With the orders up to
    :data:`REFERENCE_ORDER` checked against nested forward mode, this checks the next ones in turn.
    """
    c = CASES[case]
    d6 = derivatives(case, "a", 6)
    y0, y1 = jnp.asarray(d6.state[0]), jnp.asarray(d6.state[1])

    def about(e):
        y = y0 + e * y1
        if isinstance(c.contacts["a"], rolljax.ContactPoint):
            start = rolljax.ContactPoint(y[0:2], y[2:4], y[4])
        else:
            start = rolljax.AmbientContact(y[0:3], y[3:6], y[6:15].reshape(3, 3))
        slip = None if c.slip is None else (lambda t: c.slip(t + e))
        return rolljax.forward_derivatives(c.fixed, c.moving, start, lambda t: c.omega(t + e), 5, slip=slip,
                                           omega_coordinates=c.omega_coordinates)

    _, tangent = jax.jvp(about, (jnp.zeros(()),), (jnp.ones(()),))
    shifted = type(d6)(*(np.concatenate([np.asarray(x)[:1] * np.nan, np.asarray(x)]) for x in tangent))
    _assert_series(d6, shifted, 1e-10, range(1, 7), "d/de")


# ----------------------------------------------------------------------------- 3. against roll_forward


@pytest.mark.parametrize("case", sorted(CASES))
def test_order_1_is_what_roll_forward_integrates(case):
    c = CASES[case]
    d = derivatives(case, "a", 2)
    h, steps = 0.02, 4
    traj = rolljax.roll_forward(c.fixed, c.moving, c.contacts["a"], c.omega, h, steps, slip=c.slip,
                                omega_coordinates=c.omega_coordinates)
    for field in ("point_fixed", "point_moving", "normal", "rotation", "translation", "omega"):
        assert_rel(getattr(d, field)[0], getattr(traj, field)[0], EXACT, err_msg=field)
    assert_rel(d.point_fixed[1], traj.velocity[0], EXACT)
    assert_rel(d.rotation[1], np.cross(traj.omega[0], np.asarray(traj.rotation[0]).T).T, EXACT)
    assert_rel(d.point_moving[1], np.asarray(traj.rotation[0]).T @ (traj.velocity[0] - traj.slip[0]), EXACT)
    if isinstance(traj, rolljax.ForwardTrajectory):
        rates = np.concatenate([traj.uv_fixed_rate[0], traj.uv_moving_rate[0], traj.angle_rate[0][None]])
        assert_rel(d.state[1], rates, EXACT)
        state = np.concatenate([traj.uv_fixed, traj.uv_moving, traj.angle[:, None]], axis=1)
    else:
        state = np.concatenate([traj.coordinates_fixed, traj.coordinates_moving,
                                np.asarray(traj.rotation).reshape(-1, 9)], axis=1)
        assert_rel(d.state[0], state[0], EXACT)
    # the order-6 polynomial predicts the integrated motion (RK4 error at h / steps: ~1e-12)
    d6 = derivatives(case, "a", 6)
    taylor = sum(d6.state[k] * h**k / np.prod(np.arange(1, k + 1)) for k in range(7))
    assert_rel(taylor, state[-1], 1e-10)


# ----------------------------------------------------------------------------- 4. forms and transformations


@pytest.mark.slow
def test_chart_form_chart_free_form_and_level_sets_agree():
    """The ball on the ellipsoid as a ContactPoint, as an AmbientContact on the charts, and as level sets."""
    c = CASES["ball_ellipsoid"]
    chart = derivatives("ball_ellipsoid", "a", 6)
    start = rolljax.AmbientContact(c.contacts["a"].uv_fixed, c.contacts["a"].uv_moving, chart.rotation[0])
    on_charts = rolljax.forward_derivatives(c.fixed, c.moving, start, c.omega, 6, slip=c.slip)
    level = rolljax.AmbientContact(chart.point_fixed[0], chart.point_moving[0], chart.rotation[0])
    on_levels = rolljax.forward_derivatives(surfaces.implicit_ellipsoid(1.5, 1.0, 0.7), surfaces.implicit_sphere(0.4),
                                            level, c.omega, 6, slip=c.slip)
    for other, what in ((on_charts, "ambient on charts"), (on_levels, "level sets")):
        for field in FIELDS:
            a, b = np.asarray(getattr(other, field)), getattr(chart, field)
            assert_rel(a, b, 1e-10, atol_scale=max(1.0, float(np.max(np.abs(b)))), err_msg=f"{what}: {field}")
    assert_rel(on_charts.state[:, :4], chart.state[:, :4], 1e-10, atol_scale=10.0)


def test_jit_vmap_grad():
    c = CASES["ball_ellipsoid"]
    c0 = c.contacts["a"]
    batch = jax.tree_util.tree_map(lambda x: jnp.stack([x, x + 0.05, x - 0.1]), c0)

    def acceleration(contact, w):
        d = rolljax.forward_derivatives(c.fixed, c.moving, contact, w, 2, slip=c.slip)
        return d.point_fixed[2]

    w0 = jnp.array([-0.6, 0.9, 0.7])
    batched = jax.jit(jax.vmap(acceleration, in_axes=(0, None)))(batch, w0)
    for i in range(3):
        one = acceleration(jax.tree_util.tree_map(lambda x, i=i: x[i], batch), w0)  # eager: the cached compilation
        assert_rel(batched[i], one, EXACT)
    # gradient in a constant omega, against central differences of eager calls
    loss = lambda w: jnp.sum(acceleration(c0, w) ** 2)  # noqa: E731
    grad = jax.grad(loss)(w0)
    h = 1e-5
    fd = np.array([(loss(w0 + h * e) - loss(w0 - h * e)) / (2 * h) for e in jnp.eye(3)])
    assert_rel(grad, fd, 1e-7)
    # (forward mode through the expansion: test_orders_up_to_6_by_forward_mode_along_the_motion)


def test_errors():
    c = CASES["ball_plane"]
    c0 = c.contacts["a"]
    with pytest.raises(ValueError, match="`method` must be one of"):
        rolljax.forward_derivatives(c.fixed, c.moving, c0, c.omega, 2, method="jet")
    with pytest.raises(ValueError, match="`order` must be a Python int >= 0"):
        rolljax.forward_derivatives(c.fixed, c.moving, c0, c.omega, 1.5)
    with pytest.raises(ValueError, match="`omega` must be a function of time or an array of shape"):
        rolljax.forward_derivatives(c.fixed, c.moving, c0, jnp.zeros(2), 2)
    with pytest.raises(ValueError, match="`omega_coordinates` must be one of"):
        rolljax.forward_derivatives(c.fixed, c.moving, c0, c.omega, 2, omega_coordinates="body")
    with pytest.raises(ValueError, match="`point` must have shape"):
        rolljax.forward_point_derivatives(c.fixed, c.moving, c0, c.omega, jnp.zeros(2), 2)
    with pytest.raises(TypeError, match="ImplicitSurface"):
        rolljax.forward_derivatives(surfaces.implicit_plane(), c.moving, c0, c.omega, 2)
    # a cylinder lying on a plane: line contact, the velocity is not determined
    line = rolljax.ContactPoint(jnp.zeros(2), jnp.array([0.0, 0.0]), jnp.asarray(0.0))
    with pytest.raises(ValueError, match="relative curvature S_B - S_A is singular"):
        rolljax.forward_derivatives(surfaces.plane(), surfaces.cylinder(0.5), line, c.omega, 2)
    # a start whose normals do not coincide
    bad = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -0.5]), jnp.asarray(Rotation.from_rotvec(
        [0.3, 0.0, 0.0]).as_matrix()))
    with pytest.raises(ValueError, match="does not make the normals coincide"):
        rolljax.forward_derivatives(surfaces.implicit_plane(), surfaces.implicit_sphere(0.5), bad, c.omega, 2)
