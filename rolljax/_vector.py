"""Small 3-vector helpers, written elementwise so they are jet-safe and fuse well.

``jax.experimental.jet`` has no rule for functions with a ``custom_jvp``, so the
safe norm here is a ``jnp.where`` ("safe where", as in jaxlie), not a custom rule.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def dot(a: jax.Array, b: jax.Array) -> jax.Array:
    """Dot product over the last axis."""
    return jnp.sum(a * b, axis=-1)


def cross(a: jax.Array, b: jax.Array) -> jax.Array:
    """Cross product of 3-vectors (last axis)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return jnp.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def norm(v: jax.Array) -> jax.Array:
    """Euclidean norm over the last axis, with a finite gradient at zero (value 0)."""
    sq = dot(v, v)
    zero = sq == 0
    return jnp.where(zero, 0.0, jnp.sqrt(jnp.where(zero, 1.0, sq)))


def unit(v: jax.Array, degenerate: jax.Array) -> jax.Array:
    """``v / |v|``, NaN where ``degenerate`` (a boolean), never a NaN gradient elsewhere."""
    n = norm(v)
    safe = jnp.where(degenerate, 1.0, n)
    return jnp.where(degenerate[..., None], jnp.nan, v / safe[..., None])


def skew(w: jax.Array) -> jax.Array:
    """The matrix ``[w]_x`` with ``[w]_x @ v = w x v``."""
    z = jnp.zeros_like(w[..., 0])
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    return jnp.stack(
        [jnp.stack([z, -wz, wy], -1), jnp.stack([wz, z, -wx], -1), jnp.stack([-wy, wx, z], -1)], -2
    )
