"""Argument validation and dtype-aware tolerances.

Errors come in three tiers (as in diffrax):

1. Wrong types or shapes raise ``TypeError``/``ValueError`` at trace time, with a
   sentence that names the argument, what was expected and what was received.
   These work identically under ``jax.jit``, because shapes are static.
2. Wrong *values* (a curve with zero speed, a degenerate surface normal, a
   negative radius) can only be seen when the values are concrete.  When a
   public function is called eagerly (outside ``jit``/``vmap``/``grad``) it
   checks them and raises ``ValueError``.  Under a transformation the values
   are abstract: the affected outputs are then NaN by construction (never a
   garbage number), computed with the "safe where" so that no NaN leaks into
   gradients of other points.
3. Bare ``assert`` only for internal invariants.
"""

from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np


def epsilon(dtype: Any) -> float:
    """Tolerance for "numerically zero" relative quantities, keyed on dtype.

    Same values as jaxlie's ``get_epsilon``: 1e-5 for float32 and lower, 1e-10
    for float64.
    """
    return 1e-10 if jnp.dtype(dtype) == jnp.float64 else 1e-5


def machine_eps(dtype: Any) -> float:
    """Machine epsilon of a floating dtype."""
    return float(jnp.finfo(dtype).eps)


def is_concrete(*values: Any) -> bool:
    """True when no leaf of ``values`` is a JAX tracer (i.e. eager evaluation)."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(values))


def check_callable(fn: Any, name: str) -> None:
    if not callable(fn):
        raise TypeError(f"`{name}` must be callable, got {type(fn).__name__} ({fn!r:.60}).")


def as_float_scalar(value: Any, name: str) -> jax.Array:
    """``value`` as a floating scalar array; raises if it is not a scalar."""
    arr = jnp.asarray(value)
    if arr.shape != ():
        raise ValueError(
            f"`{name}` must be a scalar, got an array of shape {arr.shape}; "
            "to evaluate at several values use jax.vmap."
        )
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        arr = arr.astype(jnp.result_type(float))
    return arr


def as_state(state: Any, name: str = "state") -> jax.Array:
    """A contact state ``[t_fixed, t_moving]`` of shape ``(2,)``."""
    arr = jnp.asarray(state)
    if arr.shape != (2,):
        raise ValueError(
            f"`{name}` must have shape (2,) (the curve parameters [t_fixed, t_moving]), "
            f"got shape {arr.shape}; to evaluate several states use jax.vmap."
        )
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        arr = arr.astype(jnp.result_type(float))
    return arr


def check_output_shape(value: Any, shape: tuple[int, ...], name: str) -> jax.Array:
    """Check the output of a user callable has ``shape``; ``name`` says which one."""
    arr = jnp.asarray(value)
    if arr.shape != shape:
        raise ValueError(f"`{name}` must return an array of shape {shape}, got shape {arr.shape}.")
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        raise TypeError(f"`{name}` must return a floating-point array, got dtype {arr.dtype}.")
    return arr


def check_array_shape(value: Any, name: str, shape: tuple[int | None, ...]) -> jax.Array:
    """Check an array argument's shape; ``None`` in ``shape`` matches any length."""
    arr = jnp.asarray(value)
    ok = arr.ndim == len(shape) and all(s is None or s == a for s, a in zip(shape, arr.shape))
    if not ok:
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise ValueError(f"`{name}` must have shape {want}, got shape {arr.shape}.")
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        arr = arr.astype(jnp.result_type(float))
    return arr


def call_cached(jitted: Callable, static_argnums: tuple[int, ...], *args: Any) -> Any:
    """``jitted(*args)``: a module-level ``jax.jit`` with ``static_argnums`` static.

    rolljax jits its drivers once per set of static arguments (the contact or surfaces, a path,
    ``sigma(t)``/``omega(t)``/``spin(t)`` functions, steps, ...), so later eager calls with new
    starts or constants reuse the compilation.  A static argument that cannot key that cache
    (an unhashable object, such as a mutable callable dataclass) is instead closed over by a
    fresh ``jax.jit`` of the undecorated function: compiled for this call and not kept, so a
    changed object is never served an old compilation.
    """
    try:
        hash(tuple(args[i] for i in static_argnums))
    except TypeError:
        impl = jitted.__wrapped__
        traced = [a for i, a in enumerate(args) if i not in static_argnums]

        def run(*values: Any) -> Any:
            it = iter(values)
            return impl(*[args[i] if i in static_argnums else next(it) for i in range(len(args))])

        return jax.jit(run)(*traced)
    return jitted(*args)


def split_time_function(value: Any, name: str, shape: tuple[int, ...], dtype: Any) -> tuple[Callable | None, jax.Array]:
    """``(fn, constant)`` for the jitted drivers (``sigma``, ``omega``, ``spin``): a function of time
    is returned as ``fn``, a static argument (``constant`` is then a zero placeholder); a constant
    is checked for ``shape`` and returned as ``constant``, traced, so a new value does not recompile.
    """
    if callable(value):
        return value, jnp.zeros(shape, dtype)
    if shape == ():
        return None, as_float_scalar(value, name).astype(dtype)
    arr = jnp.asarray(value)
    if arr.shape != shape:
        raise ValueError(f"`{name}` must be a function of time or an array of shape {shape}, got shape {arr.shape}.")
    return None, arr.astype(dtype)


def static_int(value: Any, name: str, minimum: int = 1) -> int:
    """``value`` as a Python int ``>= minimum``; raise naming ``name`` otherwise (bools are refused).

    For the static arguments (numbers of steps, orders, degrees): they fix array shapes or loop
    lengths, so they cannot be traced or fractional.
    """
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)) or value < minimum:
        raise ValueError(f"`{name}` must be a Python int >= {minimum} (it is static), got {value!r}.")
    return int(value)


def check_positive(value: Any, name: str) -> None:
    """Raise if a concrete ``value`` is not strictly positive (traced values pass)."""
    if is_concrete(value):
        arr = np.asarray(value)
        if arr.shape != ():
            raise ValueError(f"`{name}` must be a scalar, got shape {arr.shape}.")
        if not np.isfinite(arr) or not arr > 0:
            raise ValueError(f"`{name}` must be a positive number, got {arr.item()!r}.")


def as_curve(curve: Any, name: str = "curve") -> Any:
    from ._curve import Curve  # local import: _curve imports this module

    if not isinstance(curve, Curve):
        raise TypeError(
            f"`{name}` must be a rolljax.Curve, got {type(curve).__name__}; build one with "
            "rolljax.Curve(point, normal), rolljax.curve_on_surface or rolljax.curve_on_implicit."
        )
    return curve


def check_orientation(orientation: Any) -> int:
    if orientation not in (1, -1):
        raise ValueError(f"`orientation` must be +1 or -1, got {orientation!r}.")
    return int(orientation)
