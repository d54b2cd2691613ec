"""Identities of the Darboux frame on every catalogue surface, at random points of random paths.

Each test is a mathematical fact independent of the implementation: frame
orthonormality, the Darboux equations (1), kg^2 + kn^2 = Frenet curvature^2,
Euler's formula, invariance under reparameterization and rigid motion, and
the effect of flipping the normal.

To keep compile time bounded, each surface gets one jitted function of the path's
control points (a random cubic Bezier path in a regular box of the chart) and of
a random rigid motion; hypothesis then draws those arrays without recompiling.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
from catalogue import SURFACES
from helpers import assert_rel
from hypothesis import given
from hypothesis import strategies as st

import rolljax
from rolljax import paths

NAMES = sorted(SURFACES)
TS = jnp.linspace(0.05, 0.95, 9)
A, B = 0.8, 0.15  # reparameterization phi(t) = 0.1 + A t + B t^3
PHI = (0.1, A, B)


def _cubic(coef, t):
    """a0 + a1 t + a3 t^3 for coef = (a0, a1, a3)."""
    return coef[0] + coef[1] * t + coef[2] * t**3


def _phi(t):
    return _cubic(PHI, t)


@functools.cache
def _everything(name):
    make = SURFACES[name][0]

    @jax.jit
    def run(control, Q, b):
        surface = make()
        path = paths.bezier(control)
        one = lambda c, ts: jax.vmap(lambda t: rolljax._geometry.frame.frame_and_invariants(c, t))(ts)  # noqa: E731
        curve = rolljax.curve_on_surface(surface, path)

        # The base curve and its variants are one family, the path through t -> g(t) = a0 + a1 t + a3 t^3
        # on the surface moved by x -> Q x + b, evaluated at times ts: one traced program for all five
        # (compile time), each variant its own data.
        def variant(q, shift, coef, ts):
            moved = lambda uv: q @ surface(uv) + shift  # noqa: E731
            return one(rolljax.curve_on_surface(moved, lambda t: path(_cubic(coef, t))), ts)

        eye, zero, same = jnp.eye(3), jnp.zeros(3), jnp.array([0.0, 1.0, 0.0])
        table = {  # name: (Q, b, (a0, a1, a3), ts)
            "base": (eye, zero, same, TS),
            "base_phi": (eye, zero, same, jax.vmap(_phi)(TS)),
            "reparam": (eye, zero, jnp.array(PHI), TS),  # path(phi(t)) at TS
            "reverse": (eye, zero, jnp.array([1.0, -1.0, 0.0]), 1.0 - TS),  # path(1 - t) at 1 - TS
            "moved": (Q, b, same, TS),
        }
        stacked = [jnp.stack(column) for column in zip(*table.values())]
        family = jax.vmap(variant)(*stacked)
        out = {key: jax.tree.map(lambda x, i=i: x[i], family) for i, key in enumerate(table)}
        out["dframe"] = jax.vmap(jax.jacfwd(lambda t: rolljax._geometry.frame.frame_and_invariants(curve, t)[0]))(TS)
        out["d1"] = jax.vmap(jax.jacfwd(curve.point))(TS)
        out["d2"] = jax.vmap(jax.jacfwd(jax.jacfwd(curve.point)))(TS)
        out["curv"] = jax.vmap(lambda t: rolljax.surface_curvatures(surface, path(t)))(TS)
        out["flip"] = one(rolljax.curve_on_surface(surface, path, orientation=-1), TS)
        return out

    return run


def _rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _sample(name, seed):
    _, bu, bv = SURFACES[name]
    rng = np.random.default_rng(seed)
    lo, hi = np.array([bu[0], bv[0]]), np.array([bu[1], bv[1]])
    control = lo + (hi - lo) * (0.1 + 0.8 * rng.uniform(size=(4, 2)))
    Q, b = _rotation(rng), rng.standard_normal(3)
    return _everything(name)(jnp.asarray(control), jnp.asarray(Q), jnp.asarray(b)), Q, b


cases = given(name=st.sampled_from(NAMES), seed=st.integers(0, 10**6))


@cases
def test_frame_orthonormal_right_handed(name, seed):
    out, _, _ = _sample(name, seed)
    frame, _ = out["base"]
    F = np.asarray(frame.matrix())
    np.testing.assert_allclose(np.einsum("nji,njk->nik", F, F), np.broadcast_to(np.eye(3), F.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(F), 1.0, atol=1e-13)
    d1 = np.asarray(out["d1"])
    assert_rel(frame.e1, d1 / np.linalg.norm(d1, axis=-1, keepdims=True), 1e-13)


@cases
def test_darboux_equations(name, seed):
    """d/dt (M, e1, e2, e3) = speed (e1, C (e1, e2, e3)) with C of eq. (1), derivatives by autodiff."""
    out, _, _ = _sample(name, seed)
    frame, inv = out["base"]
    dframe = out["dframe"]
    s, kg, kn, tg = (np.asarray(x)[:, None] for x in inv)
    e1, e2, e3 = frame.e1, frame.e2, frame.e3
    scale = max(1.0, float(np.max(np.abs(s * np.stack([kg, kn, tg])))))
    assert_rel(dframe.point, s * e1, 1e-12, scale)
    assert_rel(dframe.e1, s * (kg * e2 + kn * e3), 1e-11, scale)
    assert_rel(dframe.e2, s * (-kg * e1 + tg * e3), 1e-11, scale)
    assert_rel(dframe.e3, s * (-kn * e1 - tg * e2), 1e-11, scale)


@cases
def test_frenet_curvature(name, seed):
    """kg^2 + kn^2 = kappa^2 with kappa = |p' x p''| / |p'|^3 from the point alone."""
    out, _, _ = _sample(name, seed)
    _, inv = out["base"]
    d1, d2 = np.asarray(out["d1"]), np.asarray(out["d2"])
    kappa = np.linalg.norm(np.cross(d1, d2), axis=-1) / np.linalg.norm(d1, axis=-1) ** 3
    assert_rel(np.asarray(inv.kg) ** 2 + np.asarray(inv.kn) ** 2, kappa**2, 1e-10)


@cases
def test_euler_formula(name, seed):
    """kn = k1 cos^2 phi + k2 sin^2 phi and tau_g = (k2 - k1) sin phi cos phi."""
    out, _, _ = _sample(name, seed)
    frame, inv = out["base"]
    curv = out["curv"]
    np.testing.assert_allclose(curv.normal, frame.e3, atol=1e-12)
    c = np.sum(np.asarray(frame.e1) * np.asarray(curv.d1), -1)
    s = np.sum(np.asarray(frame.e1) * np.asarray(curv.d2), -1)
    np.testing.assert_allclose(c**2 + s**2, 1.0, atol=1e-12)
    k1, k2 = np.asarray(curv.k1), np.asarray(curv.k2)
    assert np.all(k1 >= k2)
    assert_rel(inv.kn, k1 * c**2 + k2 * s**2, 1e-11)
    assert_rel(inv.tau_g, (k2 - k1) * s * c, 1e-11)
    assert_rel(curv.gaussian, k1 * k2, 1e-11)
    assert_rel(curv.mean, 0.5 * (k1 + k2), 1e-11)


@cases
def test_reparameterization_invariance(name, seed):
    """t -> phi(t) increasing: invariants unchanged, speed scales by phi'; reversal flips e1, e2 and kg."""
    out, _, _ = _sample(name, seed)
    f0, i0 = out["base_phi"]
    f1, i1 = out["reparam"]
    assert_rel(i1.speed, np.asarray(i0.speed) * (A + 3 * B * np.asarray(TS) ** 2), 1e-12)
    for k in ("kg", "kn", "tau_g"):
        assert_rel(getattr(i1, k), getattr(i0, k), 1e-11)
    assert_rel(f1.e1, f0.e1, 1e-12)
    f0, i0 = out["base"]
    f2, i2 = out["reverse"]
    assert_rel(i2.kg, -np.asarray(i0.kg), 1e-11)
    assert_rel(i2.kn, i0.kn, 1e-11)
    assert_rel(i2.tau_g, i0.tau_g, 1e-11)
    assert_rel(f2.e1, -np.asarray(f0.e1), 1e-12)
    assert_rel(f2.e2, -np.asarray(f0.e2), 1e-12)
    assert_rel(f2.e3, f0.e3, 1e-12)


@cases
def test_rigid_motion_invariance(name, seed):
    """Moving the surface rigidly rotates the frame and leaves speed, kg, kn, tau_g unchanged."""
    out, Q, b = _sample(name, seed)
    f0, i0 = out["base"]
    f1, i1 = out["moved"]
    for k in range(4):
        assert_rel(i1[k], i0[k], 1e-11)
    for k in ("e1", "e2", "e3"):
        assert_rel(getattr(f1, k), np.asarray(getattr(f0, k)) @ Q.T, 1e-12)
    assert_rel(f1.point, np.asarray(f0.point) @ Q.T + b, 1e-12)


@cases
def test_orientation_flip(name, seed):
    """orientation=-1: e3 -> -e3, e2 -> -e2, kg -> -kg, kn -> -kn, tau_g unchanged."""
    out, _, _ = _sample(name, seed)
    f0, i0 = out["base"]
    f1, i1 = out["flip"]
    assert_rel(f1.e1, f0.e1, 1e-13)
    assert_rel(f1.e2, -np.asarray(f0.e2), 1e-13)
    assert_rel(f1.e3, -np.asarray(f0.e3), 1e-13)
    assert_rel(i1.kg, -np.asarray(i0.kg), 1e-12)
    assert_rel(i1.kn, -np.asarray(i0.kn), 1e-12)
    assert_rel(i1.tau_g, i0.tau_g, 1e-12)


def test_curve_on_implicit_matches_parametric():
    """The ellipsoid as f(x) = 0 and as a chart give the same invariants (normals chosen alike)."""
    a, b, c = 1.5, 1.0, 0.7
    chart = SURFACES["ellipsoid"][0]
    curve = rolljax.curve_on_surface(chart(), lambda t: jnp.stack([0.8 + 0.5 * t, 0.3 + 2.0 * t]))
    implicit = rolljax.curve_on_implicit(lambda x: (x[0] / a) ** 2 + (x[1] / b) ** 2 + (x[2] / c) ** 2 - 1, curve.point)
    run = jax.jit(jax.vmap(lambda cv, t: rolljax._geometry.frame.frame_and_invariants(cv, t)[1], in_axes=(None, 0)))
    i0, i1 = run(curve, TS), run(implicit, TS)
    for k in range(4):
        assert_rel(i1[k], i0[k], 1e-11)
