"""Argument validation and dtype-aware tolerances.

Errors come in three tiers:

1. Wrong types or shapes raise ``TypeError``/``ValueError`` at trace time, with a
   sentence that names the argument, what was expected and what was received.
   These work identically under ``jax.jit``, because shapes are static.
2. Wrong *values* (a curve with zero speed, a degenerate surface normal, a
   negative radius) can only be seen when the values are concrete.  When a
   public function is called eagerly (outside ``jit``/``vmap``/``grad``) it
   checks them and raises ``ValueError``.  Under a transformation rolljax raises
   nothing (it has no run-time error, unlike diffrax's ``throw=True``, which
   raises from inside a jitted call): the affected outputs are NaN by
   construction (never a garbage number), computed with the "safe where" so that
   no NaN leaks into the values or gradients of other points, and the drives'
   trajectories say ``regular = False`` from the first singular sample on.
3. Bare ``assert`` only for internal invariants.
"""

from __future__ import annotations

from typing import Any, Callable

import jax
import jax.core  # jax.core.Tracer (jax's namespace does not export the submodule to type checkers)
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


def describe(value: Any) -> str:
    """``value`` for an error message: its type and a short repr, such as ``str ('fast')``."""
    return "None" if value is None else f"{type(value).__name__} ({value!r:.60})"


def check_callable(fn: Any, name: str) -> None:
    if not callable(fn):
        raise TypeError(f"`{name}` must be callable, got {describe(fn)}.")


def _holds_non_numbers(value: Any) -> bool:
    """A string, bytes, None or a mapping, or a (nested) list or tuple with one in it."""
    if isinstance(value, (str, bytes, dict)) or value is None:
        return True
    return isinstance(value, (list, tuple)) and any(_holds_non_numbers(v) for v in value)


def as_real_array(value: Any, name: str, expected: str = "a real array", kinds: str = "iuf") -> jax.Array:
    """``value`` as an array whose dtype kind is in ``kinds`` (ints and floats by default).

    Anything else (a string, None, a dict, a list of strings, a bool or complex array) raises a
    ``TypeError`` that names ``name`` and says what was ``expected``.  Works on tracers.
    """
    try:
        if _holds_non_numbers(value):  # refused before jnp.asarray, which warns on some of them
            raise TypeError
        arr = jnp.asarray(value)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be {expected}, got {describe(value)}.") from None
    if arr.dtype.kind not in kinds:
        got = describe(value) if is_concrete(value) and arr.size <= 8 else "an array"
        raise TypeError(f"`{name}` must be {expected}, got {got} of dtype {arr.dtype}.")
    return arr


def as_float_scalar(value: Any, name: str) -> jax.Array:
    """``value`` as a floating scalar array; raises if it is not a real scalar."""
    arr = as_real_array(value, name, "a real number")
    if arr.shape != ():
        raise ValueError(
            f"`{name}` must be a scalar, got an array of shape {arr.shape}; "
            "to evaluate at several values use jax.vmap."
        )
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        arr = arr.astype(jnp.result_type(float))
    return arr


def check_real_scalar(value: Any, name: str) -> None:
    """Raise unless ``value`` is a real scalar (a number or a 0-d int or float array, traced or not)."""
    as_float_scalar(value, name)


def check_same_shape(a: Any, a_name: str, b: Any, b_name: str) -> None:
    """Raise unless ``a`` and ``b`` are real arrays of one shape; the message names both."""
    sa, sb = as_real_array(a, a_name).shape, as_real_array(b, b_name).shape
    if sa != sb:
        raise ValueError(f"`{a_name}` and `{b_name}` must have the same shape, got shapes {sa} and {sb}.")


def as_state(state: Any, name: str = "state") -> jax.Array:
    """A contact state ``[t_fixed, t_moving]`` of shape ``(2,)``."""
    arr = as_real_array(state, name, "an array of shape (2,) (the curve parameters [t_fixed, t_moving])")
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
    try:
        arr = jnp.asarray(value)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must return a floating-point array of shape {shape}, "
                        f"got {describe(value)}.") from None
    if arr.shape != shape:
        raise ValueError(f"`{name}` must return an array of shape {shape}, got shape {arr.shape}.")
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        raise TypeError(f"`{name}` must return a floating-point array, got dtype {arr.dtype}.")
    return arr


def check_array_shape(value: Any, name: str, shape: tuple[int | None, ...]) -> jax.Array:
    """Check an array argument's shape; ``None`` in ``shape`` matches any length."""
    want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
    arr = as_real_array(value, name, f"a real array of shape {want}")
    ok = arr.ndim == len(shape) and all(s is None or s == a for s, a in zip(shape, arr.shape))
    if not ok:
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
        impl = jitted.__wrapped__  # pyright: ignore[reportFunctionMemberAccess]  # jax.jit sets it (functools.wraps)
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
    expected = "a function of time or " + ("a real number" if shape == () else f"an array of shape {shape}")
    arr = as_real_array(value, name, expected)
    if shape == ():
        return None, as_float_scalar(arr, name).astype(dtype)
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
        as_real_array(value, name, "a positive number")  # the type check
        arr = np.asarray(value)  # not of jnp.asarray's result: inside a jit trace that is a tracer
        if arr.shape != ():
            raise ValueError(f"`{name}` must be a scalar, got shape {arr.shape}.")
        if not np.isfinite(arr) or not arr > 0:
            raise ValueError(f"`{name}` must be a positive number, got {arr.item()!r}.")


def check_orientation(orientation: Any, name: str = "orientation") -> int:
    """``orientation`` as the Python int ``+1`` or ``-1`` (static); bools and anything else raise naming ``name``."""
    ok = (not isinstance(orientation, (bool, np.bool_, str)) and is_concrete(orientation)
          and np.ndim(orientation) == 0 and orientation in (1, -1))
    if not ok:
        raise ValueError(f"`{name}` must be +1 or -1, got {orientation!r}.")
    return int(orientation)


def static_float(value: Any, name: str, minimum: float | None = None) -> float:
    """``value`` as a finite Python float ``>= minimum`` (a static option, such as a tolerance).

    Bools, strings, arrays that are not scalars and traced values raise naming ``name``.
    """
    expected = "a finite Python number" + ("" if minimum is None else f" >= {minimum}") + " (it is static)"
    if isinstance(value, (bool, np.bool_)) or not is_concrete(value):
        raise TypeError(f"`{name}` must be {expected}, got {describe(value)}.")
    as_real_array(value, name, expected)  # the type check
    arr = np.asarray(value)  # not of jnp.asarray's result: inside a jit trace that is a tracer
    if arr.shape != ():
        raise ValueError(f"`{name}` must be {expected}, got an array of shape {arr.shape}.")
    number = float(arr)
    if not np.isfinite(number) or (minimum is not None and number < minimum):
        raise ValueError(f"`{name}` must be {expected}, got {number!r}.")
    return number


def as_tuple(value: Any, name: str, expected: str) -> tuple:
    """``tuple(value)``; a value that is not iterable raises naming ``name`` and what was ``expected``."""
    try:
        return tuple(value)
    except TypeError:
        raise TypeError(f"`{name}` must be {expected}, got {describe(value)}.") from None


def check_optimizer(optimizer: Any, name: str = "optimizer") -> None:
    """None, or an optax ``GradientTransformation``: an object with callable ``init`` and ``update``."""
    if optimizer is not None and not all(callable(getattr(optimizer, a, None)) for a in ("init", "update")):
        raise TypeError(
            f"`{name}` must be an optax.GradientTransformation (with init and update, such as optax.adam(1e-2)) "
            f"or None, got {describe(optimizer)}."
        )
