"""Any-order time derivatives of the rolling motion (issue 3): Taylor mode against references.

Checks, all in float64:

1. Taylor mode against the nested-forward-mode reference (``method="jacfwd"``) on the
   paper's example B and on random contacts from the catalogue.
2. Closed forms: the disk rolling on a circle (every derivative known; with a time-varying
   sigma, expanded by sympy to order 8), and the angular acceleration differentiated by hand
   from (16) with the Darboux equations (1).
3. The Taylor polynomials predict the motion integrated by ``rolljax.roll``, with the error
   shrinking like ``h^(n+1)``.
4. Unsupported primitives give a clear error naming them; the reference still works.
5. ``jit``/``vmap``, argument errors, and the Taylor engine's rules one by one.

The reference compiles slowly (exponential in the order), so each reference is compiled
once, at the highest order a test needs, and its lower orders are compared by slicing.
"""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import assert_rel

import rolljax
from rolljax import examples, paths, surfaces
from rolljax._geometry.so3 import hat
from rolljax._taylor_engine import ode_series as _ode_series

RTOL_METHODS = 1e-9  # Taylor mode against the reference
RTOL_CLOSED = 1e-10  # against closed forms


def sigma_b(t):
    """The rolling speed of the example-B tests."""
    return 1.0 + 0.3 * jnp.sin(t)


STATE_B = jnp.array([0.4, 0.3])


@functools.cache
def contact(name):
    """Example B, or a contact of catalogue surfaces along random paths.

    (The reference's compile time grows quickly with the size of the curves' expressions; a
    sphere on the torus takes ~30 s at order 3, so the tests roll a ball and an ellipsoid, with
    spin, along random lines of a tilted plane, and a ball on a ball; example B has a curved fixed
    body too, and the benchmark checks the sphere on the torus.)
    """
    if name == "B":
        return examples.viviani_paraboloid(1.0, 0.5)
    if name == "sphere_sphere":  # a curved fixed body: a ball of radius 0.5 on a ball of radius 1.5
        rng = np.random.default_rng(3)
        fixed = rolljax.curve_on_surface(surfaces.sphere(1.5), paths.line(rng.uniform(1.0, 1.4, 2),
                                                                           rng.uniform(0.4, 0.9, 2)), 1)
        moving = rolljax.curve_on_surface(surfaces.sphere(0.5), paths.line(rng.uniform(1.0, 1.4, 2),
                                                                            rng.uniform(0.3, 1.0, 2)), -1)
        return rolljax.Contact(fixed, moving)
    rng = np.random.default_rng({"ellipsoid_plane": 1, "sphere_plane": 2}[name])
    plane = surfaces.plane((0.1, -0.2, 0.3), (1.0, 0.2, 0.1), (0.3, 1.1, -0.2))
    body = surfaces.ellipsoid(1.5, 1.0, 0.7) if name == "ellipsoid_plane" else surfaces.sphere(0.6)
    fixed = rolljax.curve_on_surface(plane, paths.line(rng.uniform(-0.5, 0.5, 2), rng.uniform(0.4, 0.9, 2)), 1)
    moving = rolljax.curve_on_surface(body, paths.line(rng.uniform(1.0, 1.4, 2), rng.uniform(0.3, 1.0, 2)), -1)
    return rolljax.Contact(fixed, moving)


def derivatives(name, order, method="taylor"):
    """``motion_derivatives`` on a named contact with ``sigma_b``.

    Eager calls are jitted inside rolljax and cached per (contact, sigma, order, method), so
    every test (and ``point_derivatives``) calling with the same arguments shares one compilation.
    """
    c = contact(name)
    return lambda s: rolljax.motion_derivatives(c, s, sigma_b, order, method)


def assert_orders(actual, reference, orders, rtol, what=""):
    """Compare derivative orders ``orders``, each relative to its largest entry (or, for a
    derivative that vanishes, to 1e-4 of the field's largest entry over all orders)."""
    for field in ("state", "omega", "rotation", "translation"):
        a, r = np.asarray(getattr(actual, field)), np.asarray(getattr(reference, field))
        floor = 1e-4 * float(np.max(np.abs(r[list(orders)])))
        for k in orders:
            scale = max(float(np.max(np.abs(r[k]))), floor, 1e-300)
            assert_rel(a[k], r[k], rtol, atol_scale=scale, err_msg=f"{what} {field} order {k}")


# ---- 1. Taylor mode against the reference ----------------------------------------------------


def test_taylor_matches_reference_example_b():
    reference = derivatives("B", 4, "jacfwd")(STATE_B)  # orders 0..4 in one compilation
    taylor = derivatives("B", 4)(STATE_B)
    assert taylor.omega.shape == (5, 3) and taylor.rotation.shape == (5, 3, 3) and taylor.state.shape == (5, 2)
    assert_orders(taylor, reference, range(5), RTOL_METHODS, "example B")
    # A lower `order` gives the same leading derivatives (orders 0, 1 and 3 are also used below).
    assert_orders(derivatives("B", 1)(STATE_B), taylor, range(2), 1e-13, "order 1 vs 4")


@pytest.mark.parametrize("name", ["ellipsoid_plane", "sphere_plane", "sphere_sphere"])
def test_taylor_matches_reference_catalogue(name):
    state = jnp.array([0.3, 0.2])
    reference = derivatives(name, 3, "jacfwd")(state)
    taylor = derivatives(name, 3)(state)
    assert_orders(taylor, reference, [1, 2, 3], RTOL_METHODS, name)


def test_values_are_the_kinematics():
    d = derivatives("B", 1)(STATE_B)
    kin = rolljax.kinematics(contact("B"), STATE_B, sigma_b(0.0))
    assert_rel(d.omega[0], kin.omega, 1e-13)
    assert_rel(d.rotation[0], kin.rotation, 1e-13)
    assert_rel(d.translation[0], kin.translation, 1e-13)
    assert_rel(d.state[1], kin.rates, 1e-13)
    # Rotation rate and omega agree: dR/dt = [omega]_x R, eq. (16).
    assert_rel(d.rotation[1], hat(d.omega[0]) @ d.rotation[0], 1e-12)


# ---- 2. Closed forms ---------------------------------------------------------------------------


def _rz(a, m):
    """d^m/da^m of the rotation about z by a."""
    c, s = np.cos(a + m * np.pi / 2), np.sin(a + m * np.pi / 2)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0 if m == 0 else 0.0]])


def _ry(a, m):
    """d^m/da^m of [[cos a, 0, sin a], [0, 1, 0], [-sin a, 0, cos a]]."""
    c, s = np.cos(a + m * np.pi / 2), np.sin(a + m * np.pi / 2)
    return np.array([[c, 0.0, s], [0.0, 1.0 if m == 0 else 0.0, 0.0], [-s, 0.0, c]])


def test_disk_on_circle_closed_form_to_order_10():
    r"""Disk of radius R on a circle of curvature k, constant sigma (Sec. V-A, corrected).

    With theta = k s_A and a = s_B / R (both curves are by arc length, s = s0 + sigma t):
    F_A = Rz(theta), F_B^T = Ry(a), so R = Rz(theta) Ry(a); the disk's centre, B's origin, is
    T = L(s_A) + R e_z; omega = sigma (e2(theta) / R + k e_z).  Each factor's m-th derivative is
    a rotation by m pi / 2 of its argument, times (sigma k)^m or (sigma / R)^m; Leibniz does R.
    """
    radius, k, sigma, order = 2.0, 0.5, 1.3, 10
    s_a, s_b = 0.7, -0.4
    d = rolljax.motion_derivatives(examples.disk_on_plane(radius, k), jnp.array([s_a, s_b]), sigma, order)
    theta, a = k * s_a, s_b / radius
    wz, wy = sigma * k, sigma / radius  # rates of theta and a
    for m in range(order + 1):
        e2 = np.array([-np.sin(theta + m * np.pi / 2), np.cos(theta + m * np.pi / 2), 0.0])
        omega = sigma * (e2 / radius + k * np.array([0.0, 0.0, 1.0])) if m == 0 else sigma / radius * wz**m * e2
        rotation = sum(math.comb(m, j) * wz**j * wy ** (m - j) * _rz(theta, j) @ _ry(a, m - j) for j in range(m + 1))
        if m == 0:
            translation = np.array([np.sin(theta) / k, (1 - np.cos(theta)) / k, radius])
        else:
            translation = sigma**m * k ** (m - 1) * np.array(
                [np.sin(theta + m * np.pi / 2), -np.cos(theta + m * np.pi / 2), 0.0])
        state = np.array([s_a, s_b]) if m == 0 else (np.array([sigma, sigma]) if m == 1 else np.zeros(2))
        for name, actual, expected in [("omega", d.omega[m], omega), ("rotation", d.rotation[m], rotation),
                                       ("translation", d.translation[m], translation), ("state", d.state[m], state)]:
            scale = max(float(np.max(np.abs(expected))), 1e-3 * wz**m)
            assert_rel(actual, expected, RTOL_CLOSED, atol_scale=scale, err_msg=f"{name} order {m}")


def test_disk_on_circle_with_varying_speed_against_sympy_to_order_8():
    r"""The disk on a circle again, now with sigma(t) = 1 + 0.3 sin t: every field is a composition
    through S(t) = t + 0.3 (1 - cos t) (both curves by arc length, s = s0 + S), expanded by sympy.

    theta = k s_A, a = s_B / R;  R = Rz(theta) Ry(a);  T = (sin theta / k, (1 - cos theta) / k, R);
    omega = sigma(t) ((-sin theta, cos theta, 0) / R + k e_z)  (as in the constant-speed test).
    """
    import sympy as sp

    radius, k, order = 2.0, 0.5, 8
    s_a, s_b = 0.7, -0.4
    d = rolljax.motion_derivatives(examples.disk_on_plane(radius, k), jnp.array([s_a, s_b]), sigma_b, order)
    t = sp.Symbol("t")
    R_, k_ = sp.nsimplify(radius), sp.nsimplify(k)
    sigma = 1 + sp.Rational(3, 10) * sp.sin(t)
    big_s = sp.integrate(sigma, (t, 0, t))
    theta, a = k_ * (sp.nsimplify(s_a) + big_s), (sp.nsimplify(s_b) + big_s) / R_
    rz = sp.Matrix([[sp.cos(theta), -sp.sin(theta), 0], [sp.sin(theta), sp.cos(theta), 0], [0, 0, 1]])
    ry = sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])
    fields = {
        "state": [sp.nsimplify(s_a) + big_s, sp.nsimplify(s_b) + big_s],
        "omega": list(sigma * (sp.Matrix([-sp.sin(theta), sp.cos(theta), 0]) / R_ + sp.Matrix([0, 0, k_]))),
        "rotation": list(rz * ry),
        "translation": [sp.sin(theta) / k_, (1 - sp.cos(theta)) / k_, R_],
    }
    for name, exprs in fields.items():
        actual = np.asarray(getattr(d, name)).reshape(order + 1, -1)
        for i, expr in enumerate(exprs):
            series = sp.series(expr, t, 0, order + 1).removeO()
            expected = np.array([float(series.coeff(t, m)) * math.factorial(m) for m in range(order + 1)])
            assert_rel(actual[:, i], expected, RTOL_CLOSED, atol_scale=1.0, err_msg=f"{name}[{i}]")


def _angular_acceleration_by_hand(c, state, sigma, dsigma):
    r"""d omega / dt from (16), the Darboux equations (1) and the chain rule.

    omega = sigma w, w = -tau* e1 + kn* e2 - kg* e3 (the common frame = A's Darboux frame).
    d/dt = sigma d/ds along the motion, and by (1) with A's invariants
    de1/ds = kg e2 + kn e3,  de2/ds = -kg e1 + tau_g e3,  de3/ds = -kn e1 - tau_g e2, so

        d omega/dt = sigma' w + sigma^2 [ w' + (kg* kn - kn* kg) e1 + (kg* tau_g - tau* kg) e2
                                              + (kn* tau_g - tau* kn) e3 ],

    with w' = -(tau*)' e1 + (kn*)' e2 - (kg*)' e3 and (k*)' = dk_B/ds - dk_A/ds, each the
    derivative in the curve's parameter (of a scalar invariant, by autodiff) over the curve's speed.
    """
    def invariant(curve, name, t):
        return getattr(rolljax.invariants(curve, t), name)

    def per_arc_length(curve, name, t):  # d/dt of a scalar: forward mode compiles faster than grad
        return jax.jacfwd(lambda u: invariant(curve, name, u))(t) / rolljax.invariants(curve, t).speed

    ta, tb = state
    ia, ib = rolljax.invariants(c.fixed, ta), rolljax.invariants(c.moving, tb)
    frame = rolljax.darboux_frame(c.fixed, ta)
    kg_s, kn_s, tau_s = ib.kg - ia.kg, ib.kn - ia.kn, ib.tau_g - ia.tau_g
    d_kg, d_kn, d_tau = (per_arc_length(c.moving, n, tb) - per_arc_length(c.fixed, n, ta)
                         for n in ("kg", "kn", "tau_g"))
    w = -tau_s * frame.e1 + kn_s * frame.e2 - kg_s * frame.e3
    dw = (-d_tau + kg_s * ia.kn - kn_s * ia.kg) * frame.e1 + (d_kn + kg_s * ia.tau_g - tau_s * ia.kg) * frame.e2 + (
        -d_kg + kn_s * ia.tau_g - tau_s * ia.kn) * frame.e3
    return dsigma * w + sigma**2 * dw


def test_angular_acceleration_by_hand_example_b():
    hand = jax.jit(lambda s: _angular_acceleration_by_hand(contact("B"), s, sigma_b(0.0), 0.3))  # sigma' = 0.3 cos 0
    alpha = hand(STATE_B)
    for method, order in (("taylor", 1), ("jacfwd", 4)):
        d = derivatives("B", order, method)(STATE_B)
        assert_rel(d.omega[1], alpha, RTOL_CLOSED, atol_scale=float(np.max(np.abs(alpha))), err_msg=method)


# ---- 3. The Taylor polynomials predict the motion ---------------------------------------------


@functools.cache
def _rolled(h):
    return rolljax.roll(contact("B"), STATE_B, sigma_b, h, steps=1, substeps=64)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_taylor_polynomials_predict_roll(n):
    point = jnp.array([0.3, -0.2, 0.5])
    d = derivatives("B", 3)(STATE_B)
    x = rolljax.point_derivatives(contact("B"), STATE_B, sigma_b, point, 3)
    assert_rel(x, jnp.einsum("kij,j->ki", d.rotation, point) + d.translation, 1e-13)
    hs = np.array([0.02, 0.04, 0.08, 0.16])
    errors_r, errors_x = [], []
    for h in hs:
        weights = np.array([h**k / math.factorial(k) for k in range(n + 1)])
        traj = _rolled(float(h))
        rotation = np.einsum("k,kij->ij", weights, np.asarray(d.rotation[: n + 1]))
        position = np.einsum("k,ki->i", weights, np.asarray(x[: n + 1]))
        errors_r.append(np.max(np.abs(rotation - np.asarray(traj.rotation[-1]))))
        errors_x.append(np.max(np.abs(position - np.asarray(traj.rotation[-1] @ point + traj.translation[-1]))))
    for errors, what in ((errors_r, "rotation"), (errors_x, "point")):
        slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
        assert abs(slope - (n + 1)) < 0.3, f"{what}: error ~ h^{slope:.2f}, expected h^{n + 1} ({errors})"


# ---- 4. Unsupported primitives ---------------------------------------------------------------


def _user_contact(height):
    fixed = rolljax.curve_on_surface(surfaces.graph(height), paths.line([0.1, -0.2], [0.8, 0.5]), 1)
    moving = rolljax.curve_on_surface(surfaces.sphere(0.6), paths.line([1.2, 0.1], [0.3, 1.0]), -1)
    return rolljax.Contact(fixed, moving)


def test_arctan_surface():
    c = _user_contact(lambda x, y: 0.4 * jnp.arctan(x) + 0.2 * y**2)
    state = jnp.array([0.2, 0.1])
    # jax.experimental.jet has no rule for atan, and is not a method (benchmarks/bench_taylor.py compares it).
    with pytest.raises(ValueError, match="`method` must be one of 'taylor', 'jacfwd', got 'jet'"):
        rolljax.motion_derivatives(c, state, 1.2, 2, method="jet")
    # Taylor mode has one (tested to order 6 below), and agrees with the reference, which also works.
    taylor = rolljax.motion_derivatives(c, state, 1.2, 1)
    reference = rolljax.motion_derivatives(c, state, 1.2, 1, method="jacfwd")
    assert_orders(taylor, reference, [0, 1], RTOL_METHODS, "arctan surface")


def test_primitive_without_taylor_rule():
    c = _user_contact(lambda x, y: 0.2 * jnp.max(jnp.stack([x * x, 0.5 * x + y])))
    with pytest.raises(NotImplementedError, match=r"`reduce_max`.*method='jacfwd'"):
        rolljax.motion_derivatives(c, jnp.array([0.2, 0.1]), 1.0, 2)
    with pytest.raises(NotImplementedError, match=r"`reduce_max`"):
        jax.jit(lambda s: rolljax.motion_derivatives(c, s, 1.0, 2))(jnp.array([0.2, 0.1]))
    d = rolljax.motion_derivatives(c, jnp.array([0.2, 0.1]), 1.0, 1, method="jacfwd")
    assert np.all(np.isfinite(np.asarray(d.omega)))


def test_jax_experimental_jet_agrees_on_the_disk():
    """``jax.experimental.jet``, an independent Taylor mode, on the same recursion at order 1: the state's
    first coefficient is the rate, then one jet of the pose along ``(t, y(t))`` gives the pose's."""
    from jax.experimental import jet

    from rolljax._derivatives.along_curves import _pose, _rates
    from rolljax._drives.along_curves import sigma_function

    c, state = examples.disk_on_plane(2.0, 0.5), jnp.array([0.3, 0.1])
    sigma = lambda t: 1.0 + 0.2 * t  # noqa: E731

    @jax.jit
    def by_jet(state):  # one compiled program (eagerly, jet dispatches each rule op by op)
        t0 = jnp.zeros(())
        rate = _rates(c, sigma_function(sigma))(t0, state)
        primal, series = jet.jet(_pose(c, sigma_function(sigma)), (t0, state), ([jnp.ones(())], [rate]))
        return rolljax.MotionDerivatives(jnp.stack([state, rate]),
                                         *(jnp.stack([p, s[0]]) for p, s in zip(primal, series)))

    taylor = rolljax.motion_derivatives(c, state, sigma, 1)
    assert_orders(taylor, by_jet(state), [0, 1], RTOL_METHODS, "jet")
    with pytest.raises(ValueError, match="`method` must be one of 'taylor', 'jacfwd', got 'jet'"):
        rolljax.motion_derivatives(c, state, lambda t: 1.0 + jnp.sinc(t), 1, method="jet")


# ---- 5. Transformations, errors, engine --------------------------------------------------------


def test_vmap_and_jit_over_states():
    states = jnp.array([[0.4, 0.3], [0.1, -0.2], [0.9, 0.6]])
    batched = jax.jit(jax.vmap(lambda s: rolljax.motion_derivatives(contact("B"), s, sigma_b, 3)))(states)
    assert batched.omega.shape == (3, 4, 3) and batched.rotation.shape == (3, 4, 3, 3)
    for i in range(len(states)):
        single = derivatives("B", 3)(states[i])
        for field in rolljax.MotionDerivatives._fields:
            assert_rel(getattr(batched, field)[i], getattr(single, field), 1e-12, atol_scale=1.0, err_msg=field)


def test_a_batch_larger_than_a_chunk(monkeypatch):
    """Under vmap the loop engine runs chunks of states (rolljax._taylor_engine.chunked): with the chunk
    made 16 states, 37 states run as 3 chunks (the last padded); the values are the per-state ones, and a
    batch over a contact parameter matches a closed form."""
    from rolljax._taylor_engine import series

    monkeypatch.setattr(series, "CHUNK_BYTES", 1)  # the smallest chunk, 16 states
    assert series.chunk_size(10**6) == 16
    sigma = lambda t: sigma_b(t)  # noqa: E731  (a fresh function: traced with the small chunk)
    states = jnp.asarray(np.random.default_rng(5).uniform(-0.8, 0.8, (37, 2)))
    c = contact("sphere_plane")  # built outside the jit below (the cache must not hold tracers)
    md = lambda s: rolljax.motion_derivatives(c, s, sigma, 3)  # noqa: E731
    batched = jax.jit(jax.vmap(md))
    assert "length=3" in str(jax.make_jaxpr(batched)(states))  # three chunks of 16
    out = batched(states)
    for i in (0, 15, 16, 31, 32, 36):  # both ends of each chunk
        single = md(states[i])
        for field in rolljax.MotionDerivatives._fields:
            assert_rel(getattr(out, field)[i], getattr(single, field), 1e-12, atol_scale=1.0, err_msg=field)
    # A batch over a contact parameter (closed over by the engine's traced function, 20 radii in
    # two chunks): the disk on a circle, whose omega^(m) = sigma/R (sigma k)^m e2(theta + m pi/2)
    # for m >= 1 (test_disk_on_circle_closed_form_to_order_10).
    k, speed, s_a = 0.5, 1.3, 0.7
    radii = jnp.linspace(0.5, 3.0, 20)
    by_radius = jax.jit(jax.vmap(lambda r: rolljax.motion_derivatives(
        examples.disk_on_plane(r, k), jnp.array([s_a, 0.2]), speed, 3).omega))
    assert "length=2" in str(jax.make_jaxpr(by_radius)(radii))  # two chunks of 16
    omega = by_radius(radii)
    for m in (1, 2, 3):
        phase = k * s_a + m * np.pi / 2
        e2 = np.stack([-np.sin(phase), np.cos(phase), 0.0])
        expected = (speed / np.asarray(radii))[:, None] * (speed * k) ** m * e2[None]
        assert_rel(omega[:, m], expected, 1e-10, atol_scale=float(np.max(np.abs(expected))), err_msg=f"order {m}")
    # (Reverse mode goes through the chunked function's custom_jvp rule, a jvp of the engine:
    # test_grad_and_jacfwd_over_the_state_match_finite_differences takes the same path unbatched,
    # and tests/test_chunked.py differentiates through the chunks.)


def _primitives(jaxpr):
    """Every primitive in a jaxpr, nested calls and branches included."""
    found = set()
    for eqn in jaxpr.eqns:
        found.add(eqn.primitive)
        for value in eqn.params.values():
            for sub in value if isinstance(value, (tuple, list)) else [value]:
                if isinstance(sub, (jax.extend.core.Jaxpr, jax.extend.core.ClosedJaxpr)):
                    found |= _primitives(getattr(sub, "jaxpr", sub))
    return found


def _traced_samples():
    """(what a user writes, a function of x using it, the primitive jax traces it to, by its attribute name)."""
    custom_jvp = jax.custom_jvp(jnp.sin)
    custom_jvp.defjvp(lambda primals, tangents: (jnp.sin(primals[0]), jnp.cos(primals[0]) * tangents[0]))
    custom_vjp = jax.custom_vjp(jnp.sin)
    custom_vjp.defvjp(lambda x: (jnp.sin(x), x), lambda x, g: (jnp.cos(x) * g,))
    return [
        ("jax.jit", lambda x: jax.jit(jnp.sin)(x), "jit_p"),
        ("jax.checkpoint", lambda x: jax.checkpoint(jnp.sin)(x), "remat_p"),
        ("jax.custom_jvp", custom_jvp, "custom_jvp_call_p"),
        ("jax.custom_vjp", custom_vjp, "custom_vjp_call_p"),
        ("lax.cond", lambda x: jax.lax.cond(x > 0, jnp.sin, jnp.cos, x), "cond_p"),
        ("jnp.where", lambda x: jnp.where(x > 0, x, -x), "select_n_p"),
        ("jnp.stack", lambda x: jnp.stack([x, x]), "stack_p"),
        ("jnp.split", lambda x: jnp.split(jnp.ones(2) * x, 2)[0], "split_p"),
        ("x ** 3", lambda x: x**3, "integer_pow_p"),
        ("x ** 2.5", lambda x: x**2.5, "pow_p"),
        ("jnp.square", jnp.square, "square_p"),
        ("jnp.tan", jnp.tan, "tan_p"),
        ("jnp.exp2", jnp.exp2, "exp2_p"),
        ("jax.nn.sigmoid", jax.nn.sigmoid, "logistic_p"),
        ("jnp.arctan2", lambda x: jnp.arctan2(x, 2.0), "atan2_p"),
        ("x.at[i].add", lambda x: jnp.zeros(2).at[0].add(x), "scatter_add_p"),
        ("a sum of cotangents in jax.grad", jax.grad(lambda x: x * jnp.sin(x)), "add_jaxvals_p"),
    ]


def test_jax_has_every_primitive_the_engine_matches():
    """The engine's rules are registered per JAX primitive, looked up by name in jax.extend.core.primitives
    (or jax.lax): a name this jax does not have is named here (pyproject.toml pins the jax versions tested)."""
    from rolljax._taylor_engine import rules

    assert not rules.MISSING, (
        f"jax {jax.__version__} has no primitive {', '.join(rules.MISSING)} in jax.extend.core.primitives or "
        "jax.lax; the Taylor engine registers rules for these names (rolljax/_taylor_engine/rules.py): register "
        "the primitives under jax's new names")
    # (closed_call_p, registered too, comes from jax's own jaxpr rewrites; no user function below traces to it.)
    for what, fn, name in _traced_samples():
        prim = rules.primitive(name)
        traced = _primitives(jax.make_jaxpr(fn)(1.0).jaxpr)
        assert prim in traced, (
            f"jax {jax.__version__} traces {what} to {sorted(p.name for p in traced)}, not to the primitive "
            f"`{prim.name}` (jax.extend.core.primitives.{name}) that the Taylor engine matches for it "
            "(rolljax/_taylor_engine/rules.py): register the primitive jax uses now")
        assert prim in rules.EMITTERS, f"the Taylor engine has no rule for `{prim.name}` ({what})"


def test_unrolled_and_loop_sweeps_agree_on_the_torus():
    """The two ways of running the recursion (straight-line code, one fori_loop) on a generic contact."""
    from rolljax._derivatives.along_curves import _rates_and_pose
    from rolljax._drives.along_curves import sigma_function

    state = jnp.array([0.3, -0.2])
    for with_omega in (False, True):  # the loop's function and the one the unrolled path runs
        fn = _rates_and_pose(examples.sphere_on_torus(), sigma_function(sigma_b), with_omega)
        for n1 in (1, 2, 4):
            loop = _ode_series(fn, jnp.asarray(0.0), state, n1)
            unrolled = _ode_series(fn, jnp.asarray(0.0), state, n1, unroll=True)
            for a, b in zip(jax.tree.leaves(loop), jax.tree.leaves(unrolled)):
                assert a.shape[0] == n1
                assert_rel(b, a, 1e-12, atol_scale=1.0, err_msg=f"n1 = {n1}, omega {with_omega}")


def test_low_order_path_matches_the_loop():
    """Up to order 2 omega is expanded from (16) by unrolled code; from order 3 on it is read off
    R' R^T by the loop: the two agree on the orders they share (the identity [omega]_x = R' R^T)."""
    from rolljax._derivatives import along_curves as _taylor

    c, state = examples.sphere_on_torus(), jnp.array([0.2, 0.1])
    assert _taylor._UNROLL_MAX_ORDER == 2
    calls = []
    original = _taylor.ode_series

    def recording(fn, t0, y0, n1, unroll=False):
        calls.append((n1, unroll))
        return original(fn, t0, y0, n1, unroll)

    _taylor.ode_series = recording
    try:  # fresh functions of time, so that both orders are traced here
        low = rolljax.motion_derivatives(c, state, lambda t: sigma_b(t), 2)
        high = rolljax.motion_derivatives(c, state, lambda t: sigma_b(t), 3)
    finally:
        _taylor.ode_series = original
    assert calls == [(3, True), (5, False)]  # order 2: unrolled, n1 = order + 1; order 3: the loop
    for field in rolljax.MotionDerivatives._fields:
        assert_rel(getattr(low, field), getattr(high, field)[:3], 1e-11, atol_scale=1.0, err_msg=field)


def test_grad_and_jacfwd_over_the_state_match_finite_differences():
    # Order 3 runs the loop engine (a fori_loop with a cond inside, which must stay reverse-
    # differentiable); the unrolled low orders are straight-line code.
    order = 3
    c = contact("sphere_plane")  # the fields depend on both state components
    f = lambda s: rolljax.motion_derivatives(c, s, sigma_b, order).translation[order, 0]  # noqa: E731
    g_rev, g_fwd = jax.grad(f)(STATE_B), jax.jacfwd(f)(STATE_B)
    h = 1e-5
    fd = np.array([(f(STATE_B + h * e) - f(STATE_B - h * e)) / (2 * h) for e in np.eye(2)])
    assert_rel(g_rev, fd, 1e-7, atol_scale=1.0)
    assert_rel(g_fwd, g_rev, 1e-12, atol_scale=1.0)


@pytest.mark.parametrize("order", [-1, 2.0, True, "3"])
def test_bad_order(order):
    with pytest.raises(ValueError, match="`order` must be a Python int >= 0"):
        rolljax.motion_derivatives(contact("B"), STATE_B, 1.0, order)


def test_bad_arguments():
    with pytest.raises(ValueError, match="`method` must be one of 'taylor', 'jacfwd', got 'jvp'"):
        rolljax.motion_derivatives(contact("B"), STATE_B, 1.0, 2, method="jvp")
    with pytest.raises(ValueError, match=r"`state` must have shape \(2,\)"):
        rolljax.motion_derivatives(contact("B"), jnp.zeros(3), 1.0, 2)
    with pytest.raises(ValueError, match=r"`point` must have shape \(3,\)"):
        rolljax.point_derivatives(contact("B"), STATE_B, 1.0, jnp.zeros(2), 2)
    with pytest.raises(ValueError, match="`sigma` must be a scalar"):
        rolljax.motion_derivatives(contact("B"), STATE_B, jnp.ones(2), 2)
    with pytest.raises(TypeError, match="`contact` must be a rolljax.Contact"):
        rolljax.motion_derivatives("B", STATE_B, 1.0, 2)
    with pytest.raises(ValueError, match="`order` must be"):  # static, so also under jit
        jax.jit(lambda s: rolljax.motion_derivatives(contact("B"), s, 1.0, -2))(STATE_B)


def test_order_zero_and_order_twenty():
    d0 = rolljax.motion_derivatives(examples.disk_on_plane(2.0, 0.5), jnp.array([0.3, 0.1]), 1.5, 0)
    assert d0.omega.shape == (1, 3) and d0.state.shape == (1, 2)
    assert_rel(d0.omega[0], rolljax.angular_velocity(examples.disk_on_plane(2.0, 0.5), [0.3, 0.1], 1.5), 1e-14)
    d20 = rolljax.motion_derivatives(contact("B"), STATE_B, sigma_b, 20)
    assert d20.omega.shape == (21, 3) and np.all(np.isfinite(np.asarray(d20.omega)))
    assert_orders(d20, derivatives("B", 4)(STATE_B), range(5), 1e-12, "order 20 vs order 4")


def _elementary():
    """Pairs (jnp function, the same function in sympy on the branch taken at x = 0.7)."""
    import sympy as sp

    return [
        (lambda x: jnp.sin(x) * jnp.cos(2 * x) / (1 + x**2), lambda x: sp.sin(x) * sp.cos(2 * x) / (1 + x**2)),
        (lambda x: jnp.sqrt(1 + x * x) * jnp.arctan(x), lambda x: sp.sqrt(1 + x * x) * sp.atan(x)),
        (lambda x: jnp.exp(-x) * jnp.log(2 + x), lambda x: sp.exp(-x) * sp.log(2 + x)),
        (lambda x: x**-2 + x**3 + x**0.7, lambda x: x**-2 + x**3 + x ** sp.Rational(7, 10)),
        (lambda x: jnp.tan(x) + jnp.cbrt(x), lambda x: sp.tan(x) + sp.cbrt(x)),
        (lambda x: jnp.arctan2(x, 1.5 - x), lambda x: sp.atan2(x, sp.Rational(3, 2) - x)),
        (lambda x: jnp.tanh(x) + jax.nn.sigmoid(x), lambda x: sp.tanh(x) + 1 / (1 + sp.exp(-x))),
        (lambda x: jnp.abs(x - 1.0), lambda x: 1 - x),
        (lambda x: jnp.arcsin(x / 3) + jnp.arccos(x / 4), lambda x: sp.asin(x / 3) + sp.acos(x / 4)),
        (lambda x: x ** jnp.cos(x), lambda x: x ** sp.cos(x)),
        (jnp.sinc, lambda x: sp.sin(sp.pi * x) / (sp.pi * x)),  # a custom_jvp
        (lambda x: jnp.logaddexp(x, 0.3), lambda x: sp.log(sp.exp(x) + sp.exp(sp.Rational(3, 10)))),  # custom_jvp
        (lambda x: jnp.clip(x, 0, 2) * x, lambda x: x * x),
        (jax.scipy.special.erf, sp.erf),
        (lambda x: jnp.log1p(x) + jnp.expm1(x), lambda x: sp.log(1 + x) + sp.exp(x) - 1),
        (lambda x: jnp.arccosh(x + 2) + jnp.arcsinh(x) + jnp.arctanh(x / 2),
         lambda x: sp.acosh(x + 2) + sp.asinh(x) + sp.atanh(x / 2)),
        (lambda x: jnp.sinh(x) * jnp.cosh(x), lambda x: sp.sinh(x) * sp.cosh(x)),
        (lambda x: jax.lax.cond(x > 0, jnp.sin, jnp.cos, x), sp.sin),
        (lambda x: jnp.maximum(x, 0.2) * jnp.minimum(x, 3.0), lambda x: x * x),
        (lambda x: jnp.where(x > 1, x, x**2), lambda x: x**2),
        (lambda x: jnp.hypot(x, 2.0), lambda x: sp.sqrt(x * x + 4)),
        (lambda x: jnp.linalg.norm(jnp.stack([x, x * x, 1.0 + 0.0 * x])), lambda x: sp.sqrt(x**2 + x**4 + 1)),
        (lambda x: jnp.dot(jnp.stack([x, jnp.sin(x)]), jnp.stack([jnp.cos(x), x * x])),
         lambda x: x * sp.cos(x) + sp.sin(x) * x**2),
        (lambda x: jnp.exp2(x) * x, lambda x: 2**x * x),
    ]


UNROLL = pytest.mark.parametrize("unroll", [False, True], ids=["loop", "unrolled"])


@UNROLL
def test_taylor_rules_against_sympy(unroll):
    import sympy as sp

    order, x0 = 6, 0.7
    pairs = _elementary()
    # y' = 1 makes y = x0 + t, so the auxiliary outputs' coefficients are f^(k)(x0) / k!.
    series = jax.jit(lambda y0: _ode_series(lambda t, y: (jnp.ones_like(y), [f(y) for f, _ in pairs]),
                                            jnp.zeros_like(y0), y0, order + 1, unroll)[1])
    coefficients = series(jnp.asarray(x0))
    x = sp.Symbol("x")
    for i, (_, g) in enumerate(pairs):
        expr = g(x)
        expected = [float(sp.diff(expr, x, k).subs(x, sp.Rational(7, 10)).evalf(30)) / math.factorial(k)
                    for k in range(order + 1)]
        assert_rel(coefficients[i], np.array(expected), 1e-12, atol_scale=1.0, err_msg=f"function {i}: {expr}")


@UNROLL
def test_taylor_ode_recursion(unroll):
    # y' = -y^2, y(0) = 1: y = 1 / (1 + t);  y' = cos(t) y: y = exp(sin t).
    y, _ = _ode_series(lambda t, y: (-(y**2), y), jnp.asarray(0.0), jnp.asarray(1.0), 12, unroll)
    assert_rel(y, (-1.0) ** np.arange(12), 1e-14)
    y, _ = _ode_series(lambda t, y: (jnp.cos(t) * y, y), jnp.asarray(0.0), jnp.asarray(1.0), 6, unroll)
    assert_rel(np.asarray(y) * np.array([1, 1, 2, 6, 24, 120]), [1, 1, 1, 0, -3, -8], 1e-13, atol_scale=1.0)


def _at_ties_and_zeros():
    """(start y0, jnp function, sympy function equal to it for y slightly above y0)."""
    import sympy as sp

    return [
        (1.0, lambda y: jnp.hypot(y, 1.0), lambda y: sp.sqrt(y * y + 1)),  # max/min at a tie inside
        (1.0, lambda y: jnp.maximum(y, 1.0) + 2 * jnp.minimum(y, 1.0), lambda y: y + 2),
        (0.3, lambda y: jnp.logaddexp(y, 0.3), lambda y: sp.log(sp.exp(y) + sp.exp(sp.Rational(3, 10)))),
        (0.0, jax.nn.softplus, lambda y: sp.log(1 + sp.exp(y))),  # abs(0) inside
        (0.0, lambda y: jnp.abs(y) + jnp.abs(-2 * y), lambda y: 3 * y),
        (1.0, lambda y: jnp.clip(y, 0.0, 1.0), lambda y: sp.Integer(1)),
        (0.0, lambda y: jnp.clip(y, 0.0, 1.0), lambda y: y),
        (0.0, lambda y: y**2.0 + y**3.0, lambda y: y**2 + y**3),  # the general power rule divides by y
        (0.0, lambda y: y**0.0 * (1.0 + y), lambda y: 1 + y),  # a literal exponent 0: y ** 0 = 1, at y = 0 too
        (0.0, lambda y: jnp.tanh(y) + jax.nn.sigmoid(y), lambda y: sp.tanh(y) + 1 / (1 + sp.exp(-y))),
        (400.0, lambda y: jnp.tanh(y) + jax.nn.sigmoid(-2 * y), lambda y: sp.tanh(y) + 1 / (1 + sp.exp(2 * y))),
    ]


@UNROLL
def test_taylor_rules_at_ties_and_zeros(unroll):
    """At a tie of max/min, a zero of abs or a clip bound, the rules follow the side that holds for
    small t > 0 (decided by the first coefficient that differs), so smooth functions written with them
    (hypot, logaddexp, softplus) expand correctly.  Along y = y0 + t + t^2/4 (a rate depending on t)."""
    import sympy as sp

    order = 6
    cases = _at_ties_and_zeros()
    y0 = jnp.array([c[0] for c in cases])
    fn = lambda t, y: (jnp.ones_like(y) + 0.5 * t, [f(y[i]) for i, (_, f, _) in enumerate(cases)])  # noqa: E731
    _, coefficients = _ode_series(fn, jnp.asarray(0.0), y0, order + 1, unroll)
    t = sp.Symbol("t")
    for i, (start, _, g) in enumerate(cases):
        expr = sp.series(g(sp.nsimplify(start) + t + t**2 / 4), t, 0, order + 1).removeO()
        expected = [float(expr.coeff(t, k)) for k in range(order + 1)]
        assert_rel(coefficients[i], np.array(expected), 1e-12, atol_scale=1.0, err_msg=f"case {i}: {g(t)}")


@UNROLL
def test_a_where_that_switches_exactly_at_t0_gives_nan_derivatives(unroll):
    """A select whose compared values tie at t = 0 (but not after) holds at t = 0 alone: where its
    branches' coefficients differ the expansion would be wrong (jnp.sinc(0) expands its constant
    branch), so those are NaN; branches with equal coefficients pass (a norm that is 0 for all t),
    and so does a value compared with itself.  Only the values at t = 0 are compared: a predicate
    such as 0 * y == 0 also counts as a tie."""
    from rolljax._geometry.vector import norm

    def fn(t, y):
        a, b = y[0], y[1]  # a = t, b = 0.5 + t
        return jnp.ones_like(y), [
            jnp.sinc(a),  # tie of a == 0: NaN from coefficient 1 on
            jnp.sinc(b),  # no tie: the true series
            jnp.where(b > 0.5, 2.0 * b - 0.5, b * b + 0.25),  # a kink at the tie (slopes 2, 1): NaN
            jnp.where(b >= 0.5, 1.0, 0.0),  # constant branches: coefficients 0, fine
            jnp.where(b > 0.5, b * b, b * b),  # equal branches: fine
            norm(jnp.stack([0.0 * a, 0.0 * b, 0.0 * a])),  # zero for all t: no tie, 0
        ]

    _, (sinc_a, sinc_b, kink, step, same, zero) = _ode_series(fn, jnp.asarray(0.0), jnp.array([0.0, 0.5]), 4,
                                                               unroll)
    assert float(sinc_a[0]) == 1.0 and bool(jnp.all(jnp.isnan(sinc_a[1:])))
    d1, d2 = jax.grad(jnp.sinc)(0.5), jax.grad(jax.grad(jnp.sinc))(0.5)
    assert_rel(sinc_b[:3], [jnp.sinc(0.5), d1, d2 / 2], 1e-12, atol_scale=1.0)
    assert float(kink[0]) == 0.5 and bool(jnp.all(jnp.isnan(kink[1:3]))) and float(kink[3]) == 0.0  # sides agree
    assert_rel(step, [1.0, 0.0, 0.0, 0.0], 0.0)
    assert_rel(same, [0.25, 1.0, 1.0, 0.0], 1e-15)
    assert_rel(zero, [0.0] * 4, 0.0)


def test_a_tie_in_one_element_leaves_the_others_alone():
    """The tie check is elementwise for an elementwise where: jnp.sinc of a vector ties at 0 in one
    component only, and the other component keeps its true series."""

    def fn(t, y):
        return jnp.ones_like(y), [jnp.sinc(y), jnp.where(y > 0.0, y, 0.5 * y)]

    for unroll in (False, True):
        _, (sinc, kink) = _ode_series(fn, jnp.asarray(0.0), jnp.array([0.0, 0.5]), 3, unroll)
        assert bool(jnp.all(jnp.isnan(sinc[1:, 0]))) and bool(jnp.all(jnp.isnan(kink[1:2, 0])))
        d1, d2 = jax.grad(jnp.sinc)(0.5), jax.grad(jax.grad(jnp.sinc))(0.5)
        assert_rel(sinc[:, 1], [jnp.sinc(0.5), d1, d2 / 2], 1e-12, atol_scale=1.0)
        assert_rel(kink[:, 1], [0.5, 1.0, 0.0], 1e-15)


def test_a_mutable_sigma_object_is_never_served_an_old_compilation():
    import dataclasses

    @dataclasses.dataclass  # eq=True: unhashable, so it cannot key a compilation cache
    class Speed:
        a: float

        def __call__(self, t):
            return self.a + 0.0 * t

    disk, sigma = examples.disk_on_plane(2.0, 0.5), Speed(1.0)
    first = rolljax.motion_derivatives(disk, jnp.array([0.3, 0.1]), sigma, 1)
    sigma.a = 3.0
    second = rolljax.motion_derivatives(disk, jnp.array([0.3, 0.1]), sigma, 1)
    assert_rel(first.state[1], [1.0, 1.0], 1e-15)
    assert_rel(second.state[1], [3.0, 3.0], 1e-15)
    traj = rolljax.roll(disk, [0.0, 0.0], sigma, 1.0, 4)
    assert_rel(traj.state[-1], [3.0, 3.0], 1e-12)


def test_sinc_at_the_start_raises_and_jacfwd_works():
    disk = examples.disk_on_plane(2.0, 0.5)
    sigma = lambda t: 1.0 + 0.5 * jnp.sinc(t)  # noqa: E731  (a custom_jvp whose primal switches at 0)
    with pytest.raises(ValueError, match="not finite"):
        rolljax.motion_derivatives(disk, jnp.array([0.3, 0.1]), sigma, 3)
    d = rolljax.motion_derivatives(disk, jnp.array([0.3, 0.1]), sigma, 3, method="jacfwd")
    # unit-speed curves: the third derivative of t_fixed is sigma''(0) = 0.5 sinc''(0) = -pi^2 / 6
    assert abs(float(d.state[3, 0]) + math.pi**2 / 6) < 1e-10


def test_rolling_speed_with_a_tie_at_t0():
    # softplus is logaddexp(t, 0): a tie of its max and a zero of its abs exactly at t = 0.
    disk = examples.disk_on_plane(2.0, 0.5)
    state = jnp.array([0.3, 0.1])
    sigma = lambda t: 0.5 + jax.nn.softplus(t)  # noqa: E731
    taylor = rolljax.motion_derivatives(disk, state, sigma, 2)
    reference = rolljax.motion_derivatives(disk, state, sigma, 2, method="jacfwd")
    assert_orders(taylor, reference, range(3), RTOL_METHODS, "softplus sigma")
    # unit-speed curves: t_fixed'' = sigma'(0) = softplus'(0) = 1/2 (the engine gave 0 before ties were handled)
    assert abs(float(taylor.state[2, 0]) - 0.5) < 1e-12


def test_complex_values_raise():
    c = rolljax.Curve(lambda t: jnp.stack([jnp.real(jnp.exp(1j * t)), jnp.imag(jnp.exp(1j * t)), 0.0 * t]),
                      lambda t: jnp.array([0.0, 0.0, 1.0]) + 0.0 * t)
    contact_c = rolljax.Contact(c, examples.disk_on_plane(1.0, 1.0).moving)
    with pytest.raises(NotImplementedError, match="complex values"):
        rolljax.motion_derivatives(contact_c, jnp.array([0.1, 0.1]), 1.0, 2)


def test_point_derivatives_are_velocity_and_acceleration():
    """Velocity by eq. (12) and acceleration as the time derivative of eq. (12) along the motion
    (a jvp in the state, with the contact rates, and in sigma), for a point off B's contact curve."""
    c, x = contact("B"), jnp.array([0.3, -0.2, 0.5])
    d = rolljax.point_derivatives(c, STATE_B, sigma_b, x, 2)
    g0, dg0 = jax.jvp(sigma_b, (jnp.asarray(0.0),), (jnp.asarray(1.0),))
    assert_rel(d[1], rolljax.point_velocity(c, STATE_B, g0, x), 1e-12)
    rates = rolljax.contact_rates(c, STATE_B, g0)
    _, accel = jax.jvp(lambda s, g: rolljax.point_velocity(c, s, g, x), (STATE_B, g0), (rates, dg0))
    assert_rel(d[2], accel, 1e-11)
