"""Arc length of piecewise paths: the quadrature is split at the break points a path declares.

References are independent of rolljax: scipy's adaptive quadrature of the speed of scipy's B-spline
(closed-form first fundamental forms of the plane and the torus), split at the knots; gradients
against finite differences; derivatives of the arc length against that speed.  Three compiled
programs (lengths, derivatives, a Jacobian) serve all the tests.
"""

import dataclasses
import warnings
from functools import cache

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import quad as _scipy_quad
from scipy.interpolate import BSpline

import rolljax
from rolljax import paths, surfaces

R_MAJOR, R_MINOR = 2.0, 0.7
_rng = np.random.default_rng(5)
CP = jnp.asarray(np.stack([np.linspace(0.2, 1.6, 7), 0.3 + 0.4 * _rng.uniform(size=7)], -1))  # cubic, 4 spans
INNER = (0.25, 0.5, 0.75)  # its interior knots: n = 7 control points, degree 3
KNOTS = np.r_[[0.0] * 4, INNER, [1.0] * 4]
BEZIER_BREAKS = (-3.0, 0.37, 0.5, 2.0)  # declared on a smooth path: inside and outside [0, 1]


def _curves(cp, path=None):
    """The B-spline path of ``cp`` (or ``path``) on the plane z = 0 and on a torus: the same parameter t."""
    path = paths.bspline(cp) if path is None else path
    return (rolljax.curve_on_surface(surfaces.plane(), path),
            rolljax.curve_on_surface(surfaces.torus(R_MAJOR, R_MINOR), path))


def _reference_speeds(cp):
    """Speed of the plane curve and of the torus curve, from scipy's B-spline and the closed-form metrics
    |S_u|^2 = 1, |S_v|^2 = 1 (plane) and (R + r cos v)^2, r^2 (torus), S_u . S_v = 0 on both."""
    spline = BSpline(KNOTS, np.asarray(cp), 3)
    d = spline.derivative()

    def plane(t):
        return float(np.linalg.norm(d(t)))

    def torus(t):
        (_, v), (du, dv) = spline(t), d(t)
        return float(np.hypot((R_MAJOR + R_MINOR * np.cos(v)) * du, R_MINOR * dv))

    return plane, torus


def _reference_length(speed, t0, t1):
    """scipy's adaptive quadrature, split at the knots inside [t0, t1] (where the speed is only C^1)."""
    lo, hi = min(t0, t1), max(t0, t1)
    cuts = [lo, *[k for k in INNER if lo < k < hi], hi]
    total = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "roundoff detected" at 1e-15: it cannot certify more digits
        for a, b in zip(cuts[:-1], cuts[1:]):
            total += _scipy_quad(speed, a, b, epsabs=1e-16, epsrel=1e-15, limit=200)[0]
    return total if t1 >= t0 else -total


INTERVALS = [
    (0.0, 1.0),  # the whole path, every knot inside
    (0.1, 0.8),  # three knots inside
    (0.9, 0.15),  # backwards, t1 < t0
    (0.15, 0.9),  # ... and forwards
    (0.25, 0.75),  # end points on knots
    (0.6, 0.6),  # empty
    (0.3, 0.45),  # no knot inside: the breaks outside [t0, t1] are ignored
    (0.8, 0.95),
    (0.45, 0.3),
]
KNOT_FREE = [i for i, (a, b) in enumerate(INTERVALS) if not any(min(a, b) < k < max(a, b) for k in INNER)]


@jax.jit
def _lengths_program(cp, t0, t1):
    spline = paths.bspline(cp)
    bezier = paths.bezier(cp[:5])
    curves = (*_curves(cp), _curves(cp, lambda t: spline(t))[1],  # a lambda has no breaks
              _curves(cp, bezier)[1], _curves(cp, paths.with_breaks(bezier, BEZIER_BREAKS))[1])
    table = jnp.stack([jax.vmap(lambda a, b, c=c: rolljax.arc_length(c, a, b))(t0, t1) for c in curves])
    torus = curves[1]
    length = rolljax.arc_length(torus, 0.2, 0.8)
    round_trip = jax.vmap(lambda a, s: rolljax.arc_length_inverse(torus, a, s))(
        jnp.array([0.8, 0.2]), jnp.stack([-length, length]))
    return table, round_trip


def _lengths(cp=CP):
    """Arc lengths over INTERVALS, ``(5, len(INTERVALS))``: the B-spline of ``cp`` on the plane, on the torus, on
    the torus declared without breaks, a Bezier path on the torus, and the same with BEZIER_BREAKS; and on the
    torus, arc_length_inverse from 0.8 backwards by the arc length to 0.2 and from 0.2 forwards by the same (the
    answers should be 0.2 and 0.8).  All under jit and vmap, in one program."""
    t0, t1 = (jnp.array(v) for v in zip(*INTERVALS))
    return jax.tree.map(np.asarray, _lengths_program(cp, t0, t1))


T0 = jnp.array([0.1, 0.25, 0.9, 0.5])  # limits for d/dt0 and d/dt1
T1 = jnp.array([0.5, 0.75, 0.2, 0.5])  # end points on knots, backwards, empty
T_AT = jnp.array([0.25, 0.4])  # starts of arc_length_inverse at s = 0: at a knot and between knots


@cache
def _derivatives():
    """On the torus: the vmapped grads of arc_length in (t0, t1) at (T0, T1), of arc_length_inverse at s = 0 in
    (t0, s) at T_AT, and of arc_length from 0.1 to 0.8 in the control points: all by reverse mode."""

    @jax.jit
    def derivatives(cp, t0, t1, t_at):
        torus = _curves(cp)[1]
        d_dt = jax.vmap(jax.grad(lambda a, b: rolljax.arc_length(torus, a, b), argnums=(0, 1)))(t0, t1)
        inverse = jax.grad(lambda a, s: rolljax.arc_length_inverse(torus, a, s), argnums=(0, 1))
        d_dcp = jax.grad(lambda c: rolljax.arc_length(_curves(c)[1], 0.1, 0.8))(cp)
        return d_dt, jax.vmap(lambda a: jnp.stack(inverse(a, 0.0)))(t_at), d_dcp

    return jax.tree.map(np.asarray, derivatives(CP, T0, T1, T_AT))


S = jnp.array([-0.35, -0.1, 0.2, 0.4])  # from state (0.5, 0.55): both ways across knots


def _states(cp):
    """paired_states of a torus curve and a plane curve (B-splines of ``cp`` and of ``cp`` reversed and scaled),
    flattened: every state depends on ``cp``."""
    torus = _curves(cp)[1]
    plane = _curves(cp[::-1] * 1.3)[0]
    return rolljax.paired_states(rolljax.Contact(torus, plane), jnp.array([0.5, 0.55]), S).reshape(-1)


# one program: the forward-mode Jacobian, and the value (for the finite differences) as its aux output
_jacobian_and_value = jax.jit(jax.jacfwd(lambda cp: (lambda y: (y, y))(_states(cp)), has_aux=True))


def test_bspline_declares_its_interior_knots():
    assert paths.bspline(CP).breaks == INNER
    assert paths.bspline(CP, degree=2).breaks == pytest.approx((0.2, 0.4, 0.6, 0.8), abs=0)  # n - k = 5 spans
    assert paths.bspline(CP[:4]).breaks == ()  # one span: a cubic Bezier, smooth
    # the knots are where the cubic is only C^2: its third derivative jumps there, and not between them
    d3 = jax.jit(jax.vmap(jax.jacfwd(jax.jacfwd(jax.jacfwd(paths.bspline(CP))))))
    eps = 1e-9
    jumps = np.abs(np.asarray(d3(jnp.array([*INNER, 0.3]) + eps) - d3(jnp.array([*INNER, 0.3]) - eps))).max(axis=1)
    assert np.all(jumps[:3] > 1e-3) and jumps[3] < 1e-6, jumps


def test_arc_length_against_scipy_split_at_the_knots():
    ours = _lengths()[0]
    for speed, row in zip(_reference_speeds(CP), ours[:2]):
        ref = np.array([_reference_length(speed, a, b) for a, b in INTERVALS])
        np.testing.assert_allclose(row, ref, rtol=1e-13, atol=0)
    assert ours[0, INTERVALS.index((0.6, 0.6))] == 0.0 and ours[1, INTERVALS.index((0.6, 0.6))] == 0.0
    # t1 < t0: the negative of the forward length
    assert ours[1, INTERVALS.index((0.9, 0.15))] == pytest.approx(-ours[1, INTERVALS.index((0.15, 0.9))], rel=1e-15)


def test_breaks_outside_the_interval_are_ignored_and_breaks_of_a_smooth_path_change_nothing():
    ours = _lengths()[0]
    split, unsplit = ours[1], ours[2]
    # with no knot inside [t0, t1], the breaks drop out: the smooth rule's value
    np.testing.assert_allclose(split[KNOT_FREE], unsplit[KNOT_FREE], rtol=1e-15, atol=0)
    # ... and with knots inside, they matter: the unsplit rule is off by far more than the split one's 1e-13
    ref = _reference_length(_reference_speeds(CP)[1], 0.1, 0.8)
    assert abs(unsplit[INTERVALS.index((0.1, 0.8))] / ref - 1) > 1e-11
    # a smooth (Bezier) path: breaks inside and outside [t0, t1] move the converged quadrature by rounding only
    np.testing.assert_allclose(ours[4], ours[3], rtol=1e-14, atol=0)


def test_jit_vmap_grad_give_the_speed():
    (d0, d1), at_zero, _ = _derivatives()
    speed = _reference_speeds(CP)[1]
    # d/dt1 = speed(t1), d/dt0 = -speed(t0); at a knot the cubic's speed is C^1, so either side's value
    np.testing.assert_allclose(d1, [speed(float(t)) for t in T1], rtol=1e-13)
    np.testing.assert_allclose(d0, [-speed(float(t)) for t in T0], rtol=1e-13)
    # arc_length_inverse at s = 0: d/dt0 = 1, d/ds = 1 / speed(t0)
    for row, t in zip(at_zero, np.asarray(T_AT)):
        np.testing.assert_allclose(row, [1.0, 1.0 / speed(float(t))], rtol=1e-13)


def test_reverse_mode_gradient_of_the_length_wrt_control_points():
    grad = _derivatives()[2]
    row = INTERVALS.index((0.1, 0.8))
    h = 1e-3  # the fourth-order central stencil on the jitted lengths: truncation ~h^4, rounding ~eps / h

    def f(x):
        return _lengths(x)[0][1, row]

    for v in np.random.default_rng(1).standard_normal((2, *CP.shape)):
        v = jnp.asarray(v / np.linalg.norm(v))
        fd = (8 * (f(CP + h * v) - f(CP - h * v)) - (f(CP + 2 * h * v) - f(CP - 2 * h * v))) / (12 * h)
        exact = float(jnp.sum(grad * v))
        assert abs(fd - exact) < 1e-9 * np.max(np.abs(grad)), (fd, exact)


def test_inverse_backwards_and_forwards_through_the_knots():
    round_trip = _lengths()[1]
    np.testing.assert_allclose(round_trip, [0.2, 0.8], rtol=0, atol=1e-14)


def test_gradient_wrt_control_points_matches_finite_differences():
    """The value (quadrature split at the knots) and the gradient (implicit differentiation with the exact
    speed) describe the same function: finite differences agree to their own accuracy, along three random
    directions in the 14 control-point coordinates."""
    J, value = _jacobian_and_value(CP)
    J = np.asarray(J).reshape(value.shape[0], -1)

    def f(x):
        return np.asarray(_jacobian_and_value(x)[1])

    for v in np.random.default_rng(1).standard_normal((3, *CP.shape)):
        v = jnp.asarray(v / np.linalg.norm(v))
        exact = J @ np.asarray(v).reshape(-1)
        h = 1e-6  # central difference: rounding ~3e-10 of max |J v|
        fd = (f(CP + h * v) - f(CP - h * v)) / (2 * h)
        assert np.max(np.abs(fd - exact)) < 1e-9 * np.max(np.abs(exact)), (h, np.max(np.abs(fd - exact)))
        h = 1e-4  # the fourth-order central stencil: truncation ~h^4, rounding ~eps / h
        fd = (8 * (f(CP + h * v) - f(CP - h * v)) - (f(CP + 2 * h * v) - f(CP - 2 * h * v))) / (12 * h)
        assert np.max(np.abs(fd - exact)) < 1e-10 * np.max(np.abs(exact)), (h, np.max(np.abs(fd - exact)))


def test_piecewise_paths_are_static_arguments_and_breaks_are_checked():
    path = paths.bspline(CP)
    assert hash(path) == hash(path) and path != paths.bspline(CP)  # keyed by identity, like a closure
    assert isinstance(hash(_curves(CP, path)[1]), int)  # so a curve holding it is a valid static argument
    with pytest.raises(dataclasses.FrozenInstanceError):
        path.breaks = (0.5,)
    np.testing.assert_allclose(jax.jit(lambda p, t: p(t), static_argnums=0)(path, 0.3), path(0.3), rtol=1e-15)
    again = paths.with_breaks(path, (0.5, 0.1))  # merged with the knots, sorted, without duplicates
    assert again.breaks == (0.1, 0.25, 0.5, 0.75)
    np.testing.assert_array_equal(again(0.3), path(0.3))
    with pytest.raises(TypeError, match=r"`breaks` must be Python numbers \(static\)"):
        jax.jit(lambda b: paths.with_breaks(path, (b,))(0.3))(0.5)
    with pytest.raises(ValueError, match=r"`breaks` must be finite, got \(0.5, inf\)"):
        paths.with_breaks(path, (0.5, float("inf")))
    with pytest.raises(TypeError, match=r"`path` must be callable"):
        paths.with_breaks(None, (0.5,))

    def bad(t):
        return path(t)

    bad.breaks = jnp.array([0.5])  # an array attribute, not a sequence of Python numbers
    with pytest.raises(TypeError, match=r"`curve.path.breaks` must be a sequence of Python numbers"):
        rolljax.arc_length(_curves(CP, bad)[0], 0.0, 1.0)
