"""SO(3) (rolljax._geometry.so3): group axioms, exp/log, quaternions, the nearest rotation, derivatives.

In the manner of jaxlie's group-axiom tests: identities that hold for every rotation, on seeded
random rotations and on the inputs that break formulas (the angle 0, the Taylor threshold, near pi,
half turns about each axis).  The references are independent of the code under test: numpy's cross
product, ``scipy.linalg.expm``, scipy's ``Rotation`` (quaternions ``(x, y, z, w)``), numpy's SVD,
power series and closed-form derivatives.
"""

import functools

import jax
import jax.numpy as jnp
import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from jax.experimental import jet
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from rolljax._geometry import so3 as _so3

# Compiled once per input shape: eager evaluation compiles every primitive separately, which dominates
# the run time.  Eager calls are tested once, in test_batch_shapes_jit_and_vmap.
hat, vee, exp, log, rot_z, orthonormalize, from_quaternion, to_quaternion, quaternion_continuous = (
    jax.jit(getattr(_so3, name)) for name in ("hat", "vee", "exp", "log", "rot_z", "orthonormalize", "from_quaternion",
                                              "to_quaternion", "quaternion_continuous"))

# Two Newton steps: orthonormalize's derivatives compile in a tenth of the default six's time, and its
# branches (the NaN for det <= 0) and transformation rules are the same.
orthonormalize2 = functools.partial(_so3.orthonormalize, iterations=2)

EPS = np.finfo(np.float64).eps
ROUNDING = 16 * EPS  # identities up to a few roundings of O(1) numbers (measured up to 9 eps)
SMALL = 1e-5  # sqrt(epsilon(float64)): below it exp's and log's Taylor branches are used
# Angles that break formulas: 0, around the Taylor threshold, towards pi (all < pi).
ANGLES = np.array([0.0, 1e-12, 1e-9, 1e-6, 0.999 * SMALL, SMALL, 1.001 * SMALL, 1e-3, 0.5, 1.0, 2.0, 3.0,
                   np.pi - 1e-3, np.pi - 1e-6, np.pi - 1e-9, np.pi - 1e-12])
HALF_TURN_AXES = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], np.ones(3) / np.sqrt(3), [0.6, -0.8, 0]])


def _hat_np(w):
    """The matrix with columns w x e_j: [w]_x by numpy's cross product."""
    return np.cross(np.asarray(w, float), np.eye(3)).T


def _axes(n, seed):
    v = np.random.default_rng(seed).standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _rotvecs(n, seed, max_angle=np.pi):
    """Random axes times random angles in [0, max_angle), plus every angle of ANGLES on a random axis."""
    angles = np.concatenate([np.random.default_rng(seed + 1).uniform(0, max_angle, n), ANGLES])
    return _axes(len(angles), seed) * angles[:, None]


def _rotations(n, seed):
    return Rotation.random(n, random_state=seed).as_matrix()


def _hamilton(p, q):
    """The quaternion product p q, (w, x, y, z), from its definition."""
    pw, pv, qw, qv = p[..., 0], p[..., 1:], q[..., 0], q[..., 1:]
    w = pw * qw - np.sum(pv * qv, -1)
    v = pw[..., None] * qv + qw[..., None] * pv + np.cross(pv, qv)
    return np.concatenate([w[..., None], v], -1)


def _assert_rotation(R, tol=ROUNDING):
    R = np.asarray(R)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape), rtol=0, atol=tol)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, rtol=0, atol=tol)


# ------------------------------------------------------------------------------------------ hat, vee


def test_hat_is_the_cross_product_and_vee_its_inverse():
    rng = np.random.default_rng(0)
    w, v, m = rng.standard_normal((3, 1, 2, 3)), rng.standard_normal((3, 1, 2, 3)), rng.standard_normal((3, 1, 2, 3, 3))
    W = np.asarray(hat(w))
    assert W.shape == (3, 1, 2, 3, 3)
    np.testing.assert_array_equal(W[1, 0, 1], _hat_np(w[1, 0, 1]))
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", W, v), np.cross(w, v), rtol=0, atol=ROUNDING)
    np.testing.assert_array_equal(W, -np.swapaxes(W, -1, -2))
    np.testing.assert_array_equal(vee(W), w)
    # vee reads the skew part only: vee(m) = vee((m - m^T) / 2), and vee of a symmetric matrix is 0
    skew = 0.5 * (m - np.swapaxes(m, -1, -2))
    np.testing.assert_allclose(vee(m), vee(skew), rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(np.asarray(hat(vee(m))), skew, rtol=0, atol=ROUNDING)
    np.testing.assert_array_equal(vee(m + np.swapaxes(m, -1, -2)), np.zeros((3, 1, 2, 3)))


# ------------------------------------------------------------------------------------------ group axioms


def test_identity():
    np.testing.assert_array_equal(exp(jnp.zeros(3)), np.eye(3))
    np.testing.assert_array_equal(log(jnp.eye(3)), np.zeros(3))
    np.testing.assert_array_equal(from_quaternion(jnp.array([1.0, 0, 0, 0])), np.eye(3))
    np.testing.assert_array_equal(to_quaternion(jnp.eye(3)), [1.0, 0, 0, 0])
    np.testing.assert_array_equal(rot_z(0.0), np.eye(3))
    np.testing.assert_array_equal(orthonormalize(jnp.eye(3)), np.eye(3))
    # a full turn about any axis is the identity
    np.testing.assert_allclose(exp(2 * np.pi * _axes(20, 1)), np.broadcast_to(np.eye(3), (20, 3, 3)), rtol=0,
                               atol=ROUNDING)


def test_inverse():
    """exp(-w) = exp(w)^T = exp(w)^-1; log(R^T) = -log(R) below pi; the conjugate quaternion is R^T."""
    w = _rotvecs(50, 2, max_angle=3 * np.pi)
    R = np.asarray(exp(w))
    np.testing.assert_allclose(exp(-w), np.swapaxes(R, -1, -2), rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), rtol=0, atol=ROUNDING)
    below = _rotvecs(50, 3)
    Rb = exp(below)
    np.testing.assert_allclose(log(jnp.swapaxes(Rb, -1, -2)), -np.asarray(log(Rb)), rtol=0, atol=ROUNDING)
    q = np.random.default_rng(4).standard_normal((50, 4))
    np.testing.assert_allclose(from_quaternion(q * [1, -1, -1, -1]),
                               np.swapaxes(np.asarray(from_quaternion(q)), -1, -2), rtol=0, atol=ROUNDING)


def test_closure():
    """Every output is a rotation (R^T R = I, det R = 1), and so are products of rotations."""
    rng = np.random.default_rng(5)
    a, b = _rotvecs(40, 6, max_angle=10.0), _rotvecs(40, 7, max_angle=10.0)  # exp takes any angle
    Ra, Rb = exp(a), exp(b)
    _assert_rotation(Ra)
    _assert_rotation(Ra @ Rb)
    _assert_rotation(Rb @ Ra)
    _assert_rotation(from_quaternion(3.0 * rng.standard_normal((40, 4))))  # any nonzero quaternion
    _assert_rotation(rot_z(rng.uniform(-10, 10, 40)))
    _assert_rotation(orthonormalize(_rotations(40, 8) + 0.1 * rng.standard_normal((40, 3, 3))))
    q = to_quaternion(_rotations(40, 9))
    np.testing.assert_allclose(jnp.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=ROUNDING)


def test_associativity_and_the_quaternion_homomorphism():
    """Composition in rotation-vector coordinates, c(a, b) = log(exp(a) exp(b)), is associative (through
    exp, as c is defined up to the sign of a half turn), and quaternion products are matrix products."""
    a, b, c = (_rotvecs(30, seed) for seed in (10, 11, 12))
    compose = lambda x, y: log(exp(x) @ exp(y))  # noqa: E731
    left, right = exp(compose(compose(a, b), c)), exp(compose(a, compose(b, c)))
    product = exp(a) @ exp(b) @ exp(c)
    np.testing.assert_allclose(left, product, rtol=0, atol=4 * ROUNDING)
    np.testing.assert_allclose(right, product, rtol=0, atol=4 * ROUNDING)
    rng = np.random.default_rng(13)
    p, q, r = (rng.standard_normal((30, 4)) for _ in range(3))
    p, q, r = (x / np.linalg.norm(x, axis=1, keepdims=True) for x in (p, q, r))
    np.testing.assert_allclose(from_quaternion(_hamilton(p, q)),
                               from_quaternion(p) @ from_quaternion(q), rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(from_quaternion(_hamilton(_hamilton(p, q), r)),
                               from_quaternion(p) @ from_quaternion(q) @ from_quaternion(r),
                               rtol=0, atol=ROUNDING)


# ------------------------------------------------------------------------------------------ exp


def test_exp_matches_scipy():
    """Against mpmath's expm of [w]_x to 40 digits, scipy.linalg.expm (up to pi: its own error grows to
    1e-13 at 10 rad) and scipy's Rotation, at every angle of ANGLES and up to 10 rad."""
    w = _rotvecs(100, 14, max_angle=10.0)
    R = np.asarray(exp(w))
    mpmath.mp.dps = 40
    exact = np.stack([np.array(mpmath.expm(mpmath.matrix(_hat_np(x).tolist())).tolist(), dtype=float) for x in w[::3]])
    np.testing.assert_allclose(R[::3], exact, rtol=0, atol=ROUNDING)  # measured 5 eps
    below = np.linalg.norm(w, axis=1) <= np.pi
    np.testing.assert_allclose(R[below], np.stack([expm(_hat_np(x)) for x in w[below]]), rtol=0,
                               atol=2 * ROUNDING)  # measured 12 eps, expm's error
    np.testing.assert_allclose(R, Rotation.from_rotvec(w).as_matrix(), rtol=0, atol=ROUNDING)  # measured 2 eps


def test_exp_at_small_angles_is_its_power_series():
    """Below and above the Taylor threshold: exp(w) = sum_k [w]_x^k / k!, the off-diagonal entries (of size
    |w|) to relative rounding, the diagonal (1 - O(|w|^2)) to absolute rounding."""
    thetas = np.array([0.0, 1e-12, 1e-9, 1e-7, 0.5 * SMALL, 0.999 * SMALL, SMALL, 1.001 * SMALL, 2 * SMALL, 1e-4, 1e-3])
    w = (thetas[:, None, None] * _axes(5, 15)).reshape(-1, 3)
    R = np.asarray(exp(w))
    off = ~np.eye(3, dtype=bool)
    for x, r in zip(w, R, strict=True):
        K, term, series = _hat_np(x), np.eye(3), np.eye(3)
        for k in range(1, 8):
            term = term @ K / k
            series = series + term
        theta = np.linalg.norm(x)
        assert np.all(np.abs(r - series)[off] <= 2 * EPS * theta), (theta, np.abs(r - series).max())
        assert np.all(np.abs(np.diag(r - series)) <= EPS), theta


def test_rot_z():
    angles = np.random.default_rng(16).uniform(-7, 7, (3, 1, 2))
    R = np.asarray(rot_z(angles))
    assert R.shape == (3, 1, 2, 3, 3)
    flat = angles.reshape(-1)
    want = Rotation.from_euler("z", flat[:, None]).as_matrix()
    np.testing.assert_allclose(R.reshape(-1, 3, 3), want, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(R.reshape(-1, 3, 3), exp(flat[:, None] * np.array([0.0, 0, 1])), rtol=0,
                               atol=ROUNDING)


# ------------------------------------------------------------------------------------------ log


def test_log_inverts_exp_below_pi():
    """log(exp(w)) = w for |w| < pi, to relative rounding at every angle of ANGLES (0, 1e-12, the Taylor
    threshold, pi - 1e-12, ...) and at random ones."""
    w = _rotvecs(300, 17)
    err = np.abs(np.asarray(log(exp(w))) - w).max(axis=1)
    theta = np.linalg.norm(w, axis=1)
    assert np.all(err <= 4 * EPS * theta), float((err / np.maximum(theta, 1e-300)).max())  # measured 1.6 eps


@given(st.tuples(*(st.floats(-1.0, 1.0) for _ in range(3))), st.floats(0.0, np.pi - 1e-6))
def test_log_inverts_exp_property(direction, angle):
    d = np.asarray(direction)
    if np.linalg.norm(d) < 1e-3:
        d = np.array([1.0, 0.0, 0.0])
    w = angle * d / np.linalg.norm(d)
    np.testing.assert_allclose(log(exp(w)), w, rtol=0, atol=4 * EPS * max(angle, 1e-300))


def test_log_matches_scipy_and_exp_inverts_it():
    """On random rotations: log(R) = scipy's as_rotvec (angle in [0, pi]) and exp(log(R)) = R."""
    R = _rotations(300, 18)
    w = np.asarray(log(R))
    np.testing.assert_allclose(w, Rotation.from_matrix(R).as_rotvec(), rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(exp(w), R, rtol=0, atol=ROUNDING)
    assert np.all(np.linalg.norm(w, axis=1) <= np.pi)


def test_log_near_and_at_pi():
    """R = exp((pi - delta) a) from scipy: log gives (pi - delta) a for delta down to 1e-12 (the axis from
    the symmetric part, its sign from vee(R)); at delta = 0, +-pi a, and exp(log(R)) = R.  Axes where
    each diagonal entry of a a^T is the largest, and random axes."""
    axes = np.concatenate([HALF_TURN_AXES, _axes(20, 19)])
    for delta in (1e-2, 1e-3, 1e-6, 1e-9, 1e-12, 0.0):
        w = (np.pi - delta) * axes
        R = Rotation.from_rotvec(w).as_matrix()
        got = np.asarray(log(R))
        np.testing.assert_allclose(np.linalg.norm(got, axis=1), np.pi - delta, rtol=0, atol=ROUNDING)
        np.testing.assert_allclose(exp(got), R, rtol=0, atol=ROUNDING)
        if delta > 0:
            np.testing.assert_allclose(got, w, rtol=0, atol=ROUNDING, err_msg=f"delta={delta}")
        else:
            sign = np.sign(np.sum(got * w, axis=1, keepdims=True))
            np.testing.assert_allclose(got, sign * w, rtol=0, atol=ROUNDING)
    # exact half turns, as diagonal matrices
    for d in ([1.0, -1, -1], [-1.0, 1, -1], [-1.0, -1, 1]):
        got = np.asarray(log(np.diag(d)))
        np.testing.assert_allclose(np.abs(got), np.pi * (np.array(d) > 0), rtol=0, atol=ROUNDING)


# ------------------------------------------------------------------------------------------ quaternions


def test_quaternions_match_scipy():
    """from_quaternion(q) = scipy's from_quat(x, y, z, w) (both normalise q); to_quaternion(R) = scipy's
    canonical as_quat (w >= 0), reordered."""
    rng = np.random.default_rng(20)
    q = 2.0 * rng.standard_normal((200, 4))
    np.testing.assert_allclose(from_quaternion(q), Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix(), rtol=0,
                               atol=ROUNDING)
    R = np.concatenate([_rotations(200, 21), Rotation.from_rotvec(_rotvecs(50, 22)).as_matrix()])
    want = Rotation.from_matrix(R).as_quat(canonical=True)[:, [3, 0, 1, 2]]
    got = np.asarray(to_quaternion(R))
    np.testing.assert_allclose(got, want, rtol=0, atol=ROUNDING)


def test_quaternion_round_trips_in_all_four_shepperd_cases():
    """Rotations where w, x, y or z is the largest component (near the identity; half turns about x, y, z),
    and random ones: to_quaternion(from_quaternion(q)) = q / |q| with the sign that makes w >= 0,
    from_quaternion(to_quaternion(R)) = R, and the quaternion of exp(theta a) is (cos theta/2, sin theta/2 a)."""
    rng = np.random.default_rng(23)
    cases = [np.array([1.0, 0, 0, 0]), np.array([1e-9, 1, 0, 0]), np.array([0.1, -0.3, 1, 0.2]),
             np.array([0.2, 0.1, -0.3, -1])]
    q = np.concatenate([np.stack(cases), np.stack(cases) + 0.05 * rng.standard_normal((4, 4)),
                        rng.standard_normal((100, 4))])
    unit = q / np.linalg.norm(q, axis=1, keepdims=True) * np.sign(q[:, :1])
    back = np.asarray(to_quaternion(from_quaternion(q)))
    np.testing.assert_allclose(back, unit, rtol=0, atol=ROUNDING)
    assert np.all(back[:, 0] >= 0)
    assert set(np.argmax(np.abs(unit), axis=1)) == {0, 1, 2, 3}  # every branch was taken
    R = _rotations(100, 24)
    np.testing.assert_allclose(from_quaternion(to_quaternion(R)), R, rtol=0, atol=ROUNDING)
    w = _rotvecs(50, 25)
    theta = np.linalg.norm(w, axis=1, keepdims=True)
    half = np.concatenate([np.cos(theta / 2), np.sinc(theta / (2 * np.pi)) * w / 2], axis=1)  # sin(t/2) a
    np.testing.assert_allclose(from_quaternion(half), exp(w), rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(to_quaternion(exp(w)), half, rtol=0, atol=ROUNDING)


def test_quaternion_continuous():
    """to_quaternion along exp(t a), t in [0, 4 pi], jumps where w crosses 0; quaternion_continuous undoes
    it, giving (cos t/2, sin t/2 a).  Random sign flips of a smooth path are undone too; batched; jit."""
    a = _axes(1, 26)[0]
    t = np.linspace(0.0, 4 * np.pi, 201)
    smooth = np.concatenate([np.cos(t / 2)[:, None], np.sin(t / 2)[:, None] * a], axis=1)
    jumpy = np.asarray(to_quaternion(exp(t[:, None] * a)))
    assert np.sum(np.sum(jumpy[1:] * jumpy[:-1], axis=1) < 0) == 2  # two jumps, at t = pi and 3 pi
    np.testing.assert_allclose(quaternion_continuous(jumpy), smooth, rtol=0, atol=ROUNDING)
    flips = np.random.default_rng(27).choice([-1.0, 1.0], size=(2, 201, 1))
    flips[:, 0] = 1.0
    paths = np.stack([smooth, smooth[::-1]])
    got = np.asarray(jax.jit(quaternion_continuous)(flips * paths))
    np.testing.assert_array_equal(got, paths)
    assert np.all(np.sum(got[:, 1:] * got[:, :-1], axis=-1) >= 0)
    np.testing.assert_array_equal(quaternion_continuous(paths[0]), paths[0])  # already continuous
    v = np.random.default_rng(28).standard_normal(jumpy.shape)  # derivatives: +- the input's, sign by sign
    _, dq = jax.jit(lambda q, v: jax.jvp(_so3.quaternion_continuous, (q,), (v,)))(jumpy, v)
    np.testing.assert_array_equal(dq, np.sign(np.sum(smooth * jumpy, axis=1, keepdims=True)) * v)
    with pytest.raises(ValueError, match=r"`quaternions` must have shape \(\.\.\., n, 4\), got shape \(4,\)"):
        quaternion_continuous(jnp.ones(4))


# ------------------------------------------------------------------------------------------ orthonormalize


def test_orthonormalize_is_the_nearest_rotation():
    """Against the polar factor U V^T of numpy's SVD, for perturbations from 1e-8 to 1 (the default 6
    steps); a rotation is a fixed point; NaN where det <= 0, without NaN in the other lanes' gradients."""
    rng = np.random.default_rng(28)
    for scale in (1e-8, 1e-2, 0.1, 1.0):
        M = _rotations(300, 29) + scale * rng.standard_normal((300, 3, 3))
        M = np.where(np.linalg.det(M)[:, None, None] > 0, M, -M)  # det(-M) = -det(M)
        U, _, Vt = np.linalg.svd(M)
        got = np.asarray(orthonormalize(M))
        np.testing.assert_allclose(got, U @ Vt, rtol=0, atol=4e-14, err_msg=f"scale {scale}")  # measured 8e-15
        _assert_rotation(got)
    R = _rotations(300, 30)
    np.testing.assert_allclose(orthonormalize(R), R, rtol=0, atol=ROUNDING)
    bad = jnp.stack([jnp.diag(jnp.array([1.0, 1.0, -1.0])), jnp.zeros((3, 3)), jnp.asarray(R[0])])
    out, g = orthonormalize(bad), jax.jit(jax.grad(lambda m: jnp.sum(orthonormalize2(m)[2])))(bad)
    assert np.all(np.isnan(out[:2])) and np.all(np.isfinite(out[2]))
    assert np.all(np.isfinite(g)) and np.all(g[:2] == 0)
    near = R[:20] + 1e-2 * rng.standard_normal((20, 3, 3))  # from within 1%, 3 steps reach rounding
    np.testing.assert_allclose(jax.jit(_so3.orthonormalize, static_argnums=1)(near, 3), orthonormalize(near), rtol=0,
                               atol=ROUNDING)
    with pytest.raises(ValueError, match=r"`iterations` must be a Python int >= 1"):
        _so3.orthonormalize(R, 0)


def test_orthonormalize_derivative():
    """At a rotation R the polar factor's derivative along E is R (R^T E - E^T R) / 2; elsewhere the
    forward derivative matches central differences."""
    rng = np.random.default_rng(31)
    jvp = jax.jit(jax.vmap(lambda m, e: jax.jvp(_so3.orthonormalize, (m,), (e,))[1]))
    R, E = _rotations(20, 32), rng.standard_normal((20, 3, 3))
    RtE = np.swapaxes(R, -1, -2) @ E
    np.testing.assert_allclose(jvp(R, E), R @ (RtE - np.swapaxes(RtE, -1, -2)) / 2, rtol=0, atol=1e-13)
    M, h = R + 0.2 * rng.standard_normal((20, 3, 3)), 1e-5
    M = np.where(np.linalg.det(M)[:, None, None] > 0, M, -M)
    fd = (orthonormalize(M + h * E) - orthonormalize(M - h * E)) / (2 * h)
    np.testing.assert_allclose(jvp(M, E), fd, rtol=0, atol=1e-8)


# ------------------------------------------------------------------------------------------ derivatives


def test_exp_derivatives_at_zero():
    """jacfwd(exp)(0)[:, :, i] = hat(e_i) (forward and reverse), and the Hessian is that of the series
    I + W + W^2/2: d^2 R / dw_i dw_j = (E_i E_j + E_j E_i) / 2."""
    E = np.stack([_hat_np(e) for e in np.eye(3)])
    zero = jnp.zeros(3)
    fwd, rev, hess = jax.jit(lambda w: (jax.jacfwd(_so3.exp)(w), jax.jacrev(_so3.exp)(w),
                                        jax.jacfwd(jax.jacrev(_so3.exp))(w)))(zero)
    for jac in (fwd, rev):
        np.testing.assert_array_equal(np.moveaxis(np.asarray(jac), -1, 0), E)
    hess = np.moveaxis(np.asarray(hess), (-2, -1), (0, 1))
    np.testing.assert_allclose(hess, (np.einsum("iab,jbc->ijac", E, E) + np.einsum("jab,ibc->ijac", E, E)) / 2,
                               rtol=0, atol=ROUNDING)


def test_exp_rate_is_the_spatial_angular_velocity():
    """d/dt exp(t w) R0 = [w]_x exp(t w) R0 (dR/dt = [omega]_x R with omega = w), at t = 0, in the Taylor
    branch and beyond pi."""
    R0 = _rotations(1, 34)[0]
    rate = jax.jit(jax.vmap(jax.vmap(lambda t, w: jax.jacfwd(lambda s: _so3.exp(s * w) @ R0)(t), (0, None)), (None, 0)))
    w, t = _rotvecs(6, 35), np.array([0.0, 1e-7, 0.3, 2.5])
    want = np.einsum("wab,wtbc,cd->wtad", np.stack([_hat_np(x) for x in w]), exp(t[None, :, None] * w[:, None]), R0)
    np.testing.assert_allclose(rate(t, w), want, rtol=0, atol=ROUNDING)


def test_log_derivative_at_the_identity_is_vee():
    """d log(I)[E] = the axial vector of E's skew part: hat(v) -> v, symmetric -> 0."""
    J = np.asarray(jax.jit(jax.jacfwd(_so3.log))(jnp.eye(3)))
    rng = np.random.default_rng(36)
    v, S = rng.standard_normal(3), rng.standard_normal((3, 3))
    np.testing.assert_allclose(np.einsum("kij,ij->k", J, _hat_np(v)), v, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(np.einsum("kij,ij->k", J, S + S.T), 0.0, rtol=0, atol=ROUNDING)


def test_log_exp_jacobian_is_the_identity():
    """d/dw log(exp(w)) = I for |w| < pi, at every angle of ANGLES (forward and reverse), and the
    derivative of exp against central differences."""
    w, v, h = _rotvecs(5, 37), _axes(21, 38), 1e-6
    identity = lambda x: _so3.log(_so3.exp(x))  # noqa: E731
    fwd, rev, d = jax.jit(jax.vmap(lambda w, v: (jax.jacfwd(identity)(w), jax.jacrev(identity)(w),
                                                 jax.jvp(_so3.exp, (w,), (v,))[1])))(w, v)
    for jac in (fwd, rev):
        err = np.abs(np.asarray(jac) - np.eye(3)).max(axis=(1, 2))
        assert np.all(err <= ROUNDING), (np.linalg.norm(w, axis=1)[err > ROUNDING], err.max())  # measured 2 eps
    np.testing.assert_allclose(d, (exp(w + h * v) - exp(w - h * v)) / (2 * h), rtol=0, atol=1e-9)


def test_gradients_are_finite_at_singular_inputs():
    """No NaN from the safe-where branches: 0, the Taylor threshold, exact half turns."""
    a = _axes(1, 39)[0]
    w = np.stack([0.0 * a, 1e-9 * a, SMALL * a, np.pi * a, np.pi * np.array([0.0, 0, 1])])
    R = exp(w)
    q = to_quaternion(R)
    fns = {"exp": (_so3.exp, w), "log": (_so3.log, R), "to_quaternion": (_so3.to_quaternion, R),
           "orthonormalize": (orthonormalize2, R), "from_quaternion": (_so3.from_quaternion, q)}
    for name, (fn, x) in fns.items():
        fwd, rev = jax.jit(jax.vmap(lambda x, fn=fn: (jax.jacfwd(fn)(x), jax.jacrev(fn)(x))))(x)
        assert np.all(np.isfinite(fwd)) and np.all(np.isfinite(rev)), name


def test_forward_and_reverse_derivatives_agree():
    rng = np.random.default_rng(40)
    w, R, q, M = _rotvecs(3, 41)[0], _rotations(1, 42)[0], rng.standard_normal(4), rng.standard_normal((3, 3))
    M = M if np.linalg.det(M) > 0 else -M
    for fn, x in ((_so3.exp, w), (_so3.log, R), (_so3.to_quaternion, R), (_so3.from_quaternion, q),
                  (orthonormalize2, M), (_so3.rot_z, 0.7)):
        fwd, rev = jax.jit(lambda x, fn=fn: (jax.jacfwd(fn)(x), jax.jacrev(fn)(x)))(x)
        np.testing.assert_allclose(fwd, rev, rtol=0, atol=1e-13)


def test_taylor_mode_jet_agrees_with_nested_forward_mode():
    """jax.experimental.jet (no custom_jvp anywhere) against nested jvp, to order 3, along t -> x + t v,
    in each branch: exp at 0 and at 1; log near the identity, at 1 rad, near pi; to_quaternion;
    orthonormalize; the quaternion functions and rot_z."""
    rng = np.random.default_rng(43)

    def nested(fn, x, v, order):
        g = lambda t: fn(x + t * v)  # noqa: E731
        out = []
        for _ in range(order):
            g = (lambda f: lambda t: jax.jvp(f, (t,), (jnp.ones_like(t),))[1])(g)
            out.append(g(0.0))
        return out

    def both(fn, x, v):
        # jet's series are derivatives: the line x(t) = x + v t is the series (v, 0, 0)
        _, series = jet.jet(fn, (x,), ((v, jnp.zeros_like(v), jnp.zeros_like(v)),))
        return series, nested(fn, x, v, 3)

    R_near_pi = Rotation.from_rotvec((np.pi - 1e-3) * _axes(1, 44)[0]).as_matrix()
    R_random = _rotations(1, 46)[0]
    cases = {"exp": (_so3.exp, [np.zeros(3), _axes(1, 45)[0]]),
             "log": (_so3.log, [np.eye(3), R_random, R_near_pi]),
             "to_quaternion": (_so3.to_quaternion, [R_random, R_near_pi]),
             "orthonormalize": (orthonormalize2, [R_near_pi + 0.1]),
             "from_quaternion": (_so3.from_quaternion, [rng.standard_normal(4)]),
             "quaternion_continuous": (_so3.quaternion_continuous, [np.array([[1.0, 0, 0, 0], [-0.6, 0, 0.8, 0]])]),
             "rot_z": (_so3.rot_z, [np.array(0.7)])}
    for name, (fn, xs) in cases.items():
        x = np.stack(xs)
        v = rng.standard_normal(x.shape)
        series, reference = jax.jit(jax.vmap(functools.partial(both, fn)))(x, v)
        for k, (got, want) in enumerate(zip(series, reference, strict=True)):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * max(1.0, float(np.abs(want).max())),
                                       err_msg=f"{name} order {k + 1}")


# ------------------------------------------------------------------------------------------ transformations


BATCH_CASES = {
    "hat": (3,),
    "vee": (3, 3),
    "exp": (3,),
    "log": "rotation",
    "rot_z": (),
    "orthonormalize2": (3, 3),
    "from_quaternion": (4,),
    "to_quaternion": "rotation",
}


@pytest.mark.parametrize("name", sorted(BATCH_CASES))
def test_batch_shapes_jit_and_vmap(name):
    """Leading axes (), (1,), (3, 1, 2): the same numbers as single inputs one by one, eager and jitted."""
    fn, core = orthonormalize2 if name == "orthonormalize2" else getattr(_so3, name), BATCH_CASES[name]
    rotations, core = core == "rotation", (3, 3) if core == "rotation" else core
    rng = np.random.default_rng(47)
    single = jax.jit(fn)
    for batch in ((), (1,), (3, 1, 2)):
        if rotations:
            x = _rotations(int(np.prod(batch)), 48).reshape(batch + core)
        else:
            x = rng.standard_normal(batch + core) + (np.eye(3) if core == (3, 3) else 0.0)  # det > 0 here
        got = np.asarray(single(x))
        assert got.shape[: len(batch)] == batch
        flat = x.reshape((-1,) + core)
        looped = np.stack([np.asarray(single(xi)) for xi in flat]).reshape(got.shape)
        np.testing.assert_allclose(got, looped, rtol=0, atol=ROUNDING)
        np.testing.assert_allclose(jax.jit(jax.vmap(fn))(flat).reshape(got.shape), got, rtol=0, atol=ROUNDING)
        if batch == (3, 1, 2):
            np.testing.assert_allclose(fn(x), got, rtol=0, atol=ROUNDING)  # eager


def test_vmap_of_grad_and_grad_of_vmap():
    """The squared angle between exp(w) and a target, |log(T^T exp(w))|^2: per-sample gradients by vmap of
    grad equal the gradient of the summed batch, and match central differences."""
    w, T = _rotvecs(8, 48, max_angle=2.0)[:8], _rotations(8, 49)
    loss = lambda w, T: jnp.sum(_so3.log(T.T @ _so3.exp(w)) ** 2)  # noqa: E731
    per = jax.jit(jax.vmap(jax.grad(loss)))(w, T)
    total = jax.jit(jax.grad(lambda w: jnp.sum(jax.vmap(loss)(w, T))))(w)
    np.testing.assert_allclose(per, total, rtol=0, atol=1e-13)
    v, h = _axes(8, 50), 1e-6
    losses = jax.jit(jax.vmap(loss))
    fd = (losses(w + h * v, T) - losses(w - h * v, T)) / (2 * h)
    np.testing.assert_allclose(np.sum(np.asarray(per) * v, axis=1), fd, rtol=1e-7, atol=1e-8)


def test_float32_stays_float32():
    """float32 inputs give float32 outputs (the Taylor thresholds follow the dtype), accurate to float32."""
    w = jnp.asarray(_rotvecs(50, 51, max_angle=3.0)[:50], jnp.float32)  # float32(pi - 1e-12) > pi
    R = exp(w)
    assert R.dtype == jnp.float32 and log(R).dtype == jnp.float32 and to_quaternion(R).dtype == jnp.float32
    np.testing.assert_allclose(R, Rotation.from_rotvec(np.asarray(w, float)).as_matrix(), rtol=0, atol=1e-6)  # 2e-7
    np.testing.assert_allclose(log(R), w, rtol=0, atol=1e-6)  # measured 2.4e-7
    d = jax.jit(jax.jacfwd(_so3.exp))(jnp.zeros(3, jnp.float32))
    assert d.dtype == jnp.float32 and np.all(np.isfinite(d))


@pytest.mark.parametrize("fn, name, bad, want", [
    (_so3.hat, "w", jnp.ones(2), r"\(\.\.\., 3\), got shape \(2,\)"),
    (_so3.exp, "w", jnp.ones((3, 2)), r"\(\.\.\., 3\), got shape \(3, 2\)"),
    (_so3.vee, "m", jnp.ones(3), r"\(\.\.\., 3, 3\), got shape \(3,\)"),
    (_so3.log, "rotation", jnp.ones((2, 3)), r"\(\.\.\., 3, 3\), got shape \(2, 3\)"),
    (_so3.to_quaternion, "rotation", jnp.ones((4, 4)), r"\(\.\.\., 3, 3\), got shape \(4, 4\)"),
    (_so3.from_quaternion, "quaternion", jnp.ones(3), r"\(\.\.\., 4\), got shape \(3,\)"),
    (_so3.orthonormalize, "matrix", jnp.ones(9), r"\(\.\.\., 3, 3\), got shape \(9,\)"),
])
def test_errors_name_the_argument(fn, name, bad, want):
    for f in (fn, jax.jit(fn)):
        with pytest.raises(ValueError, match=f"`{name}` must have shape " + want):
            f(bad)
