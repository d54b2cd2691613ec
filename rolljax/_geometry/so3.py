r"""Rotations of 3-space, SO(3), as 3x3 matrices: hat/vee, exp/log, quaternions, projection.

Conventions, used throughout rolljax:

- **Active rotations.** A rotation matrix :math:`R` turns vectors; the pose of a body B in the
  frame of A is :math:`x_A = R\,x_B + T` (``rolljax.contact_pose``, ``Trajectory.rotation``).
- **Rotation vectors.** :math:`w = \theta a` (unit axis :math:`a`, angle :math:`\theta`, turning
  counter-clockwise about :math:`a`) stands for :math:`R = \exp([w]_\times)`, where
  :math:`[w]_\times = \mathrm{hat}(w)` is the skew matrix with :math:`[w]_\times v = w \times v`.
- **Angular velocity** is the *spatial* rate: :math:`\dot R = [\omega]_\times R`, i.e.
  :math:`\omega = \mathrm{vee}(\dot R R^\top)`, in A's coordinates (eq. 16 of Cui and Dai).
  The body rate would be :math:`\mathrm{vee}(R^\top \dot R) = R^\top \omega`.
- **Quaternions** are ``(w, x, y, z)``, scalar first: the order of MuJoCo and of jaxlie's
  ``wxyz`` (scipy's ``Rotation.as_quat`` is ``(x, y, z, w)``).  A unit quaternion
  :math:`q = (\cos\frac\theta2, \sin\frac\theta2\,a)` is the rotation :math:`\exp(\theta[a]_\times)`
  (Hamilton's product, :math:`q_1 q_2` = first :math:`q_2`, then :math:`q_1`); :math:`q` and
  :math:`-q` are the same rotation, :func:`to_quaternion` returns the one with :math:`w \ge 0`.

Every function takes any number of leading batch axes (``...``), works under ``jit``, ``vmap``,
``grad`` and ``jacfwd``, and uses no ``custom_jvp``, so that ``jax.experimental.jet`` can
expand it too.  Removable singularities (the angle 0 in :func:`exp` and :func:`log`) are
handled with the "safe where" (as in jaxlie's ``_so3.py``): a Taylor branch below the
tolerance :func:`rolljax._checks.epsilon`, and a harmless value fed to the branch that
would divide by zero, so that values *and* derivatives are finite and exact there.

References:
    J. Sola, J. Deray, D. Atchuthan, "A micro Lie theory for state estimation in robotics",
    arXiv:1812.01537, 2018 (the exponential map of SO(3), Rodrigues' formula and its inverse).
    S. W. Shepperd, "Quaternion from rotation matrix", J. Guidance and Control 1(3), 223-224, 1978.
    N. J. Higham, "Computing the polar decomposition, with applications",
    SIAM J. Sci. Stat. Comput. 7(4), 1160-1174, 1986 (the Newton iteration of :func:`orthonormalize`).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from .._checks import epsilon, static_int
from .vector import cross, dot, norm

Array = jax.Array


def _float_array(value: Any, name: str, tail: tuple[int, ...]) -> Array:
    """``value`` as a floating array whose trailing axes are ``tail``; raise naming ``name`` otherwise."""
    arr = jnp.asarray(value)
    if arr.ndim < len(tail) or arr.shape[-len(tail):] != tail:
        want = "(..., " + ", ".join(str(n) for n in tail) + ")"
        raise ValueError(f"`{name}` must have shape {want}, got shape {arr.shape}.")
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        arr = arr.astype(jnp.result_type(float))
    return arr


def _identity(like: Array) -> Array:
    """The identity broadcast to the shape ``(..., 3, 3)`` and dtype of ``like`` (no implicit rank promotion)."""
    return jnp.broadcast_to(jnp.eye(3, dtype=like.dtype), like.shape)


def hat(w: Array) -> Array:
    r"""The skew matrix :math:`[w]_\times` with :math:`[w]_\times v = w \times v`.

    Args:
        w: ``(..., 3)``, vectors.

    Returns:
        ``(..., 3, 3)``, :math:`[[0, -w_z, w_y], [w_z, 0, -w_x], [-w_y, w_x, 0]]`.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> (_so3.hat(jnp.array([1.0, 2.0, 3.0])) @ jnp.array([0.0, 0.0, 1.0])).tolist()  # (1, 2, 3) x e_z
        [2.0, -1.0, 0.0]
    """
    w = _float_array(w, "w", (3,))
    z = jnp.zeros_like(w[..., 0])
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    return jnp.stack(
        [jnp.stack([z, -wz, wy], -1), jnp.stack([wz, z, -wx], -1), jnp.stack([-wy, wx, z], -1)], -2
    )


def vee(m: Array) -> Array:
    r"""The axial vector of the skew part of ``m``: :math:`\mathrm{vee}(m) = \mathrm{hat}^{-1}((m - m^\top)/2)`.

    ``vee(hat(w)) == w``; the symmetric part of ``m`` is ignored.  For a rotation
    :math:`\exp(\theta [a]_\times)` it is :math:`\sin\theta\,a`.

    Args:
        m: ``(..., 3, 3)``, matrices.

    Returns:
        ``(..., 3)``, :math:`\frac12 (m_{21} - m_{12}, m_{02} - m_{20}, m_{10} - m_{01})`.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> _so3.vee(_so3.hat(jnp.array([1.0, 2.0, 3.0])) + jnp.eye(3)).tolist()
        [1.0, 2.0, 3.0]
    """
    m = _float_array(m, "m", (3, 3))
    return 0.5 * jnp.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], -1)


def exp(w: Array) -> Array:
    r"""The rotation :math:`\exp([w]_\times)` of a rotation vector :math:`w = \theta a`: Rodrigues' formula.

    .. math:: R = I + \frac{\sin\theta}{\theta}[w]_\times + \frac{1 - \cos\theta}{\theta^2}[w]_\times^2,

    with :math:`(1 - \cos\theta)/\theta^2 = \frac12 (\sin\frac\theta2 / \frac\theta2)^2` (no cancellation
    at small angles).  Below :math:`\theta^2 <` ``epsilon(dtype)`` both coefficients are their Taylor
    series to :math:`\theta^4` (exact to rounding there), so ``exp`` is smooth at :math:`w = 0`:
    ``jax.jacfwd(exp)(0)[..., i] = hat(e_i)``.  Any angle is accepted (:math:`\theta > \pi` too).

    Args:
        w: ``(..., 3)``, rotation vectors (radians).

    Returns:
        ``(..., 3, 3)``, rotation matrices.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> R = _so3.exp(jnp.array([0.0, 0.0, jnp.pi / 2]))  # a quarter turn about z: x -> y
        >>> [round(float(x), 6) + 0.0 for x in R @ jnp.array([1.0, 0.0, 0.0])]
        [0.0, 1.0, 0.0]
    """
    w = _float_array(w, "w", (3,))
    theta_sq = dot(w, w)
    small = theta_sq < epsilon(w.dtype)
    theta = jnp.sqrt(jnp.where(small, 1.0, theta_sq))  # safe where: 1 is a harmless angle
    half = 0.5 * theta
    a = jnp.where(small, 1.0 - theta_sq / 6.0 + theta_sq**2 / 120.0, jnp.sin(theta) / theta)
    b = jnp.where(small, 0.5 - theta_sq / 24.0 + theta_sq**2 / 720.0, 0.5 * (jnp.sin(half) / half) ** 2)
    k = hat(w)
    return _identity(k) + a[..., None, None] * k + b[..., None, None] * (k @ k)


def log(rotation: Array) -> Array:
    r"""The rotation vector :math:`w = \theta a` with :math:`\exp([w]_\times) = R`, angle :math:`\theta \in [0, \pi]`.

    The angle is :math:`\theta = \operatorname{atan2}(\sin\theta, (\operatorname{tr} R - 1)/2)` with
    :math:`s = \mathrm{vee}(R) = \sin\theta\,a`, accurate to rounding over the whole range.  The axis and
    :math:`\sin\theta` come from the branch that is well conditioned:

    - :math:`\cos\theta \ge 0`: :math:`\sin\theta = |s|` and :math:`w = (\theta / \sin\theta)\, s`, with the
      Taylor series
      :math:`\theta/\sin\theta = 1 + \sin^2\theta/6 + 3\sin^4\theta/40` below
      :math:`\sin^2\theta <` ``epsilon(dtype)`` (so ``log`` is smooth at the identity, where
      its derivative is ``vee``);
    - :math:`\cos\theta < 0` (towards :math:`\pi`, where :math:`s \to 0` carries no axis): from the
      symmetric part, :math:`(R + R^\top)/2 - \cos\theta\, I = (1 - \cos\theta)\, a a^\top`, whose
      largest diagonal entry picks a column :math:`\propto a`; the sign of :math:`a` makes
      :math:`\sin\theta = a \cdot s \ge 0`, and :math:`w = \theta a`.

    At :math:`\theta = \pi` exactly, :math:`w` and :math:`-w` are the same rotation; which one is
    returned depends on rounding.  ``exp(log(R)) == R`` for every rotation, and
    ``log(exp(w)) == w`` for :math:`|w| < \pi`.

    Args:
        rotation: ``(..., 3, 3)``, rotation matrices.

    Returns:
        ``(..., 3)``, rotation vectors of norm :math:`\theta \in [0, \pi]`.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> [round(float(x), 6) + 0.0 for x in _so3.log(_so3.exp(jnp.array([0.3, -0.2, 0.1])))]
        [0.3, -0.2, 0.1]
        >>> [round(float(x), 6) + 0.0 for x in _so3.log(jnp.diag(jnp.array([-1.0, 1.0, -1.0])))]  # half turn
        [0.0, 3.141593, 0.0]
    """
    r = _float_array(rotation, "rotation", (3, 3))
    eps = epsilon(r.dtype)
    s = vee(r)
    sin_sq = dot(s, s)
    cos = 0.5 * (r[..., 0, 0] + r[..., 1, 1] + r[..., 2, 2] - 1.0)

    # cos >= 0: w = theta / sin(theta) s.
    theta = jnp.arctan2(norm(s), cos)
    small = sin_sq < eps
    sin = jnp.sqrt(jnp.where(small, 1.0, sin_sq))
    factor = jnp.where(small, 1.0 + sin_sq / 6.0 + 0.075 * sin_sq**2, theta / sin)
    near_zero = factor[..., None] * s

    # cos < 0: the axis from the column of (1 - cos) a a^T with the largest diagonal entry.
    far = cos < 0.0
    sym = 0.5 * (r + jnp.swapaxes(r, -1, -2)) - cos[..., None, None] * _identity(r)
    d0, d1, d2 = sym[..., 0, 0], sym[..., 1, 1], sym[..., 2, 2]
    pick0 = (d0 >= d1) & (d0 >= d2)
    pick1 = ~pick0 & (d1 >= d2)
    column = jnp.where(pick0[..., None], sym[..., :, 0], jnp.where(pick1[..., None], sym[..., :, 1], sym[..., :, 2]))
    largest = jnp.where(pick0, d0, jnp.where(pick1, d1, d2))  # (1 - cos) a_i^2 >= (1 - cos) / 3 >= 1/3
    scale = jnp.where(far, (1.0 - cos) * largest, 1.0)  # safe where: the branch is used only when far
    axis = column / jnp.sqrt(jnp.where(scale > 0.0, scale, 1.0))[..., None]  # = sign(a_i) a
    axis = jnp.where((dot(axis, s) < 0.0)[..., None], -axis, axis)
    # sin(theta) = a . s rather than |s|: near pi the direction of s is rounding noise, and so
    # would be the derivative of |s|; a . s has the derivative a . ds.
    theta_far = jnp.arctan2(dot(axis, s), cos)
    return jnp.where(far[..., None], theta_far[..., None] * axis, near_zero)


def rot_z(angle: float | Array) -> Array:
    r"""The rotation by ``angle`` about the z axis, :math:`\exp(\text{angle}\,[e_z]_\times)`.

    Args:
        angle: ``(...)``, angles (radians).

    Returns:
        ``(..., 3, 3)``, :math:`[[\cos, -\sin, 0], [\sin, \cos, 0], [0, 0, 1]]`.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> R = _so3.rot_z(jnp.array([0.0, jnp.pi / 2]))  # a batch of two
        >>> R.shape, [round(float(x), 6) + 0.0 for x in R[1] @ jnp.array([1.0, 0.0, 0.0])]
        ((2, 3, 3), [0.0, 1.0, 0.0])
    """
    angle = jnp.asarray(angle)
    if not jnp.issubdtype(angle.dtype, jnp.floating):
        angle = angle.astype(jnp.result_type(float))
    c, s = jnp.cos(angle), jnp.sin(angle)
    z, o = jnp.zeros_like(c), jnp.ones_like(c)
    return jnp.stack([jnp.stack([c, -s, z], -1), jnp.stack([s, c, z], -1), jnp.stack([z, z, o], -1)], -2)


def _inverse_transpose(m: Array) -> tuple[Array, Array]:
    """``(m^{-T}, det m)`` of 3x3 matrices: the cofactor matrix (rows ``m_1 x m_2``, ...) over the determinant."""
    r0, r1, r2 = m[..., 0, :], m[..., 1, :], m[..., 2, :]
    cof = jnp.stack([cross(r1, r2), cross(r2, r0), cross(r0, r1)], -2)
    det = dot(r0, cof[..., 0, :])
    return cof / det[..., None, None], det


def orthonormalize(matrix: Array, iterations: int = 6) -> Array:
    r"""The nearest rotation to ``matrix`` in the Frobenius norm: the orthogonal polar factor :math:`U V^\top`.

    Computed by the scaled Newton iteration for the polar decomposition (Higham 1986, with his
    Frobenius-norm scaling), from :math:`X = m`:

    .. math:: X \leftarrow \tfrac12 (\gamma X + \gamma^{-1} X^{-\top}), \quad
              \gamma = (\|X^{-1}\|_F / \|X\|_F)^{1/2},

    with the 3x3 inverse written out (cofactors), so it is smooth, branch-free and batched.  The
    singular vectors stay fixed and the singular values converge to 1 quadratically (:math:`\gamma = 1`
    at convergence).  Measured against numpy's SVD polar factor on 2000 random matrices
    :math:`R + s N(0, 1)` in float64: 3 steps reach rounding (5e-15) for :math:`s = 0.01`, 4 for
    :math:`s = 0.1` (condition numbers up to 2), and the default 6 for :math:`s = 1` and 3 (condition
    numbers up to 2e4); the result is orthogonal to 4e-16.  The result is the nearest rotation only for
    :math:`\det m > 0`; it is NaN where :math:`\det m \le 0` (the iteration would converge to a
    reflection, or not at all).

    Args:
        matrix: ``(..., 3, 3)``, matrices with positive determinant, such as a rotation with rounding errors.
        iterations: a Python int >= 1, the number of Newton steps (static).

    Returns:
        ``(..., 3, 3)``, rotation matrices.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> R = _so3.orthonormalize(jnp.diag(jnp.array([1.1, 0.9, 1.0])) @ _so3.rot_z(0.5))
        >>> round(float(jnp.abs(R - _so3.rot_z(0.5)).max()), 6)
        0.0
    """
    m = _float_array(matrix, "matrix", (3, 3))
    iterations = static_int(iterations, "iterations")
    _, det = _inverse_transpose(m)
    bad = ~(det > 0.0)  # also NaN
    x = jnp.where(bad[..., None, None], _identity(m), m)  # safe where
    for _ in range(iterations):
        inv_t = _inverse_transpose(x)[0]
        gamma = jnp.sqrt(jnp.sqrt(jnp.sum(inv_t**2, axis=(-2, -1)) / jnp.sum(x**2, axis=(-2, -1))))
        x = 0.5 * (gamma[..., None, None] * x + inv_t / gamma[..., None, None])
    return jnp.where(bad[..., None, None], jnp.nan, x)


def from_quaternion(quaternion: Array) -> Array:
    r"""The rotation matrix of a quaternion :math:`q = (w, x, y, z)`.

    .. math:: R = I + 2 w [v]_\times + 2 [v]_\times^2, \quad v = (x, y, z),

    for unit :math:`q`; a non-unit :math:`q` is divided by its norm first (the factor
    :math:`2 / |q|^2`), so any nonzero multiple of :math:`q` gives the same rotation, and
    :math:`q = 0` gives NaN.

    Args:
        quaternion: ``(..., 4)``, quaternions ``(w, x, y, z)``, scalar first.

    Returns:
        ``(..., 3, 3)``, rotation matrices.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> R = _so3.from_quaternion(jnp.array([jnp.cos(0.25), 0.0, 0.0, jnp.sin(0.25)]))  # 0.5 rad about z
        >>> round(float(jnp.abs(R - _so3.rot_z(0.5)).max()), 6)
        0.0
    """
    q = _float_array(quaternion, "quaternion", (4,))
    sq = jnp.sum(q * q, axis=-1)
    zero = sq == 0.0
    two = jnp.where(zero, jnp.nan, 2.0 / jnp.where(zero, 1.0, sq))
    v = hat(q[..., 1:])
    return _identity(v) + two[..., None, None] * (q[..., 0, None, None] * v + v @ v)


def to_quaternion(rotation: Array) -> Array:
    r"""The unit quaternion :math:`(w, x, y, z)` of a rotation matrix, with :math:`w \ge 0`.

    Shepperd's method (1978): of :math:`4w^2 = 1 + \operatorname{tr} R`,
    :math:`4x^2 = 1 + 2R_{00} - \operatorname{tr} R`, ... the largest (at least 1 for a rotation)
    gives one component by a square root and the others from the off-diagonal sums and differences
    (:math:`4wx = R_{21} - R_{12}`, :math:`4xy = R_{01} + R_{10}`, ...) divided by it, so no
    division is by a small number.  The choice is a ``where``, not a branch.  The sign is then
    set so that :math:`w \ge 0`; at :math:`w = 0` (half turns) it is that of the largest component.

    Args:
        rotation: ``(..., 3, 3)``, rotation matrices.

    Returns:
        ``(..., 4)``, unit quaternions ``(w, x, y, z)`` with ``w >= 0``.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> [round(float(x), 4) + 0.0 for x in _so3.to_quaternion(_so3.rot_z(1.0))]  # (cos 0.5, 0, 0, sin 0.5)
        [0.8776, 0.0, 0.0, 0.4794]
        >>> _so3.to_quaternion(jnp.diag(jnp.array([-1.0, 1.0, -1.0]))).tolist()  # a half turn about y
        [0.0, 0.0, 1.0, 0.0]
    """
    r = _float_array(rotation, "rotation", (3, 3))
    r00, r01, r02 = r[..., 0, 0], r[..., 0, 1], r[..., 0, 2]
    r10, r11, r12 = r[..., 1, 0], r[..., 1, 1], r[..., 1, 2]
    r20, r21, r22 = r[..., 2, 0], r[..., 2, 1], r[..., 2, 2]
    # The rows of 4 q q^T, whose diagonal is (4w^2, 4x^2, 4y^2, 4z^2).
    t = (1.0 + r00 + r11 + r22, 1.0 + r00 - r11 - r22, 1.0 - r00 + r11 - r22, 1.0 - r00 - r11 + r22)
    wx, wy, wz = r21 - r12, r02 - r20, r10 - r01
    xy, xz, yz = r01 + r10, r02 + r20, r12 + r21
    rows = (
        jnp.stack([t[0], wx, wy, wz], -1),
        jnp.stack([wx, t[1], xy, xz], -1),
        jnp.stack([wy, xy, t[2], yz], -1),
        jnp.stack([wz, xz, yz, t[3]], -1),
    )
    first = t[0] >= t[1]
    t01, row01 = jnp.where(first, t[0], t[1]), jnp.where(first[..., None], rows[0], rows[1])
    third = t[2] >= t[3]
    t23, row23 = jnp.where(third, t[2], t[3]), jnp.where(third[..., None], rows[2], rows[3])
    low = t01 >= t23
    largest, row = jnp.where(low, t01, t23), jnp.where(low[..., None], row01, row23)
    q = row / (2.0 * jnp.sqrt(jnp.where(largest > 0.0, largest, 1.0)))[..., None]  # = sign(q_i) q
    return jnp.where((q[..., :1] < 0.0), -q, q)


def quaternion_continuous(quaternions: Array) -> Array:
    r"""Flip signs along a sequence of quaternions so that consecutive ones have :math:`q_{k-1} \cdot q_k \ge 0`.

    :math:`q` and :math:`-q` are the same rotation; a sequence from :func:`to_quaternion` (with
    :math:`w \ge 0`) jumps where :math:`w` crosses 0.  With :math:`d_k = \operatorname{sign}(q_{k-1}
    \cdot q_k)` (:math:`+1` at 0), the result is :math:`q_k \prod_{j \le k} d_j`; the first
    quaternion is unchanged.  The signs are constants of the data, so derivatives pass through
    as :math:`\pm` the input's.

    Args:
        quaternions: ``(..., n, 4)``, sequences of quaternions ``(w, x, y, z)`` along axis ``-2``.

    Returns:
        ``(..., n, 4)``, the same rotations, each ``+-`` its input.

    Example:
        >>> import jax.numpy as jnp
        >>> from rolljax._geometry import so3 as _so3
        >>> qs = jnp.array([[1.0, 0.0, 0.0, 0.0], [-0.5, 0.5, 0.5, 0.5], [0.0, 0.0, 0.0, -1.0]])
        >>> _so3.quaternion_continuous(qs).tolist()  # the second flips, the third keeps its sign
        [[1.0, 0.0, 0.0, 0.0], [0.5, -0.5, -0.5, -0.5], [0.0, 0.0, 0.0, -1.0]]
    """
    q = _float_array(quaternions, "quaternions", (4,))
    if q.ndim < 2:
        raise ValueError(f"`quaternions` must have shape (..., n, 4), got shape {q.shape}.")
    flip = jnp.sum(q[..., 1:, :] * q[..., :-1, :], axis=-1) < 0.0
    # the number of flips so far, counted in floats: jet has no series for integer arrays
    flips = jnp.cumsum(jnp.where(flip, 1.0, 0.0), axis=-1)
    odd = jnp.concatenate([jnp.zeros_like(flips[..., :1]), flips], axis=-1) % 2 == 1
    return jnp.where(odd[..., None], -q, q)
