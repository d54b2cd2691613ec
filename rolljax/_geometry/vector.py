"""Small 3-vector helpers, written elementwise so they are jet-safe and fuse well.

``jax.experimental.jet`` has no rule for functions with a ``custom_jvp``, so the
safe norm here is a ``jnp.where`` ("safe where", as in jaxlie), not a custom rule.
"""

from __future__ import annotations

from typing import Sequence

import jax
import jax.numpy as jnp


def _three(*arrays: jax.Array) -> None:
    # Trace-time check: a[..., 2] of a 2-vector would silently wrap around to a[..., 0].
    for x in arrays:
        if jnp.shape(x)[-1:] != (3,):
            raise ValueError(f"expected 3-vectors on the last axis, got shape {jnp.shape(x)}")


def dot(a: jax.Array, b: jax.Array) -> jax.Array:
    """Dot product of 3-vectors (last axis), by components.

    Written out instead of ``jnp.sum(a * b, -1)``: under ``vmap`` a reduction over a
    length-3 axis is a separate ``reduce`` that XLA's CPU backend does not fuse with
    the elementwise work around it, while component slices of a stacked vector fold away.
    """
    _three(a, b)
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def cross(a: jax.Array, b: jax.Array) -> jax.Array:
    """Cross product of 3-vectors (last axis)."""
    _three(a, b)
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


# --- 3-vectors as tuples of components --------------------------------------------
# The hot kernels (frame, invariants, omega) keep every 3-vector as a tuple of three
# arrays of the batch's shape and stack only their outputs.  Under ``vmap`` this
# compiles to a handful of loop fusions, where the same mathematics on (3,)-arrays compiles
# to several times as many and runs slower (counts and run times in benchmarks/README.md).
# The user's own functions still return (3,) arrays; their component slices fold into the
# stack that built them.

Vec = tuple


def components(v: jax.Array) -> Vec:
    """``(v[..., 0], v[..., 1], v[..., 2])``."""
    return v[..., 0], v[..., 1], v[..., 2]


def stack(c: Sequence[jax.Array]) -> jax.Array:
    """Inverse of :func:`components`: a ``(..., 3)`` array."""
    return jnp.stack(c, axis=-1)


def cdot(a: Vec, b: Vec) -> jax.Array:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def ccross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def cscale(a: Vec, s: jax.Array) -> Vec:
    return (a[0] * s, a[1] * s, a[2] * s)


def cunit(a: Vec, degenerate_below: float | jax.Array) -> tuple[Vec, jax.Array]:
    """``(a / |a|, |a|^2)``; NaN where ``|a|^2 <= degenerate_below`` (safe where, no NaN gradient)."""
    sq = cdot(a, a)
    bad = sq <= degenerate_below
    inv = jnp.where(bad, jnp.nan, 1.0 / jnp.sqrt(jnp.where(bad, 1.0, sq)))
    return cscale(a, inv), sq
