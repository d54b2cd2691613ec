r"""Minimise a loss over a parameter pytree, in jitted chunks of steps.

``fit(loss, params)`` runs L-BFGS with a backtracking (Armijo) line search: by
default rolljax's own loop (``rolljax/_lbfgs.py``: optax's algorithm, see
:func:`default_optimizer`, with the loss traced and compiled once instead of twice,
and two safeguards), which converges to float64 precision on the smooth
least-squares problems of contact-path design; or any optax optimizer passed as
``optimizer``, whose steps run inside ``jax.lax.scan``.  Either way the steps run
in chunks of ``chunk``; between chunks, Python checks the
loss and gradient for non-finite values (and raises rather than return NaN
parameters), stops on convergence, and calls the optional progress ``callback``.

Convergence: the global l2 norm of the gradient is at most ``tol``.
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from . import _checks
from ._lbfgs import DECREASE, INCREASE, MAX_BACKTRACKING, MAX_RATE, MEMORY, SLOPE_RTOL, lbfgs_chunks

Array = jax.Array
PyTree = Any


class FitResult(NamedTuple):
    """What :func:`fit` returns.

    Attributes:
        params: the fitted parameters (same pytree structure as the input).
        losses: ``(steps + 1,)``, the loss before each step, the last entry after the last step.
        steps: the number of optimizer steps taken.
        converged: whether the gradient norm reached ``tol``.
        grad_norm: the final gradient's global l2 norm.
    """

    params: PyTree
    losses: Array
    steps: int
    converged: bool
    grad_norm: float


def _tree_finite(tree: PyTree) -> Array:
    leaves = jax.tree.leaves(tree)
    return jnp.all(jnp.stack([jnp.all(jnp.isfinite(x)) for x in leaves])) if leaves else jnp.array(True)


def _tree_norm(tree: PyTree) -> Array:
    return jnp.sqrt(sum(jnp.sum(jnp.square(x)) for x in jax.tree.leaves(tree)))


def _strongly_typed(tree: PyTree) -> PyTree:
    """``tree`` with strongly typed array leaves: a Python float, or the scalars of
    ``optax.lbfgs().init``, are weakly typed, what a jitted chunk returns is not, and the
    chunk would compile twice (5-11 s more per fit measured on the design examples)."""
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.asarray(x).dtype), tree)


def default_optimizer() -> optax.GradientTransformationExtraArgs:
    """optax's L-BFGS with a backtracking line search (rate x 0.8, up to 30 times): ``fit``'s algorithm.

    ``fit(loss, params)`` without an optimizer runs this algorithm in its own loop
    (``rolljax/_lbfgs.py``): the same iterates to rounding, but the loss is traced and
    compiled once instead of twice (the torus design fit: 15 s against 25 s to compile),
    and two safeguards (negative-curvature pairs are skipped; a failed search restarts
    from steepest descent) where optax's pair goes on and can stall (on the Rosenbrock
    function from (-1.2, 1), at a loss of 3.75).  Passing this optimizer runs optax's
    implementation.

    Why not optax's default zoom line search: it traces the loss's value and gradient
    at more call sites, and compiling them dominates when the loss integrates a motion.
    Measured on 2 busy cores: the issue-6 recovery fit took 7.8 s with zoom and 5.4 s
    with backtracking (13 and 14 steps, both to 1e-12), and the torus design example
    33 s against 11 s.
    """
    return optax.lbfgs(
        memory_size=MEMORY,
        linesearch=optax.scale_by_backtracking_linesearch(
            max_backtracking_steps=MAX_BACKTRACKING, slope_rtol=SLOPE_RTOL, decrease_factor=DECREASE,
            increase_factor=INCREASE, max_learning_rate=MAX_RATE, store_grad=True,
        ),
    )


def fit(loss: Callable[[PyTree], Array], params: PyTree, optimizer: optax.GradientTransformation | None = None,
        steps: int = 200, tol: float = 1e-10, callback: Callable[[int, float, PyTree], None] | None = None,
        chunk: int = 10) -> FitResult:
    r"""Minimise ``loss(params)``: L-BFGS with a backtracking line search, or an optax optimizer.

    Args:
        loss: ``loss(params) -> ()``, a pure JAX function of the parameter pytree
            (it is jitted and differentiated with ``jax.value_and_grad``).
        params: the starting parameters, a pytree of float arrays.
        optimizer: an optax optimizer; default ``None``: L-BFGS with a backtracking
            line search, the algorithm of :func:`default_optimizer` in rolljax's own loop
            (one compilation of the loss).  Optimizers that use the loss value (line searches)
            get ``value``, ``grad`` and ``value_fn`` passed to ``update``.
        steps: the maximum number of optimizer steps.
        tol: stop when the gradient's global l2 norm is at most ``tol``.
        callback: optional ``callback(step, loss, params)``, called after every
            ``chunk`` steps (for a progress bar or logging) with the steps taken so far,
            the last loss recorded (before the chunk's last step; once the fit stops,
            the final loss) and the current parameters.
        chunk: steps per jitted chunk (static).

    Returns:
        :class:`FitResult` ``(params, losses, steps, converged, grad_norm)``.

    Raises:
        ValueError: if ``loss`` does not return a scalar, or ``params`` contain
            non-finite values.
        FloatingPointError: if the loss or its gradient becomes non-finite during
            the run (the message gives the step).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> res = rolljax.fit(lambda p: jnp.sum((p - jnp.array([1.0, -2.0])) ** 2), jnp.zeros(2))
        >>> [round(float(x), 4) for x in res.params], res.converged
        ([1.0, -2.0], True)
    """
    _checks.check_callable(loss, "loss")
    leaves = jax.tree.leaves(params)
    if not leaves:
        raise ValueError("`params` must contain at least one array.")
    for leaf in leaves:
        if not jnp.issubdtype(jnp.asarray(leaf).dtype, jnp.floating):
            raise TypeError(f"`params` must be floating-point arrays, got dtype {jnp.asarray(leaf).dtype}.")
    params = _strongly_typed(params)
    if not bool(_tree_finite(params)):
        raise ValueError("`params` contain non-finite values (NaN or inf); start from finite parameters.")
    out = jax.eval_shape(loss, params)
    if not hasattr(out, "shape") or out.shape != ():
        raise ValueError(f"`loss` must return a scalar, got {getattr(out, 'shape', type(out).__name__)}.")
    _checks.static_int(steps, "steps")
    _checks.static_int(chunk, "chunk")
    v_dtype = jnp.result_type(out.dtype, float)  # the dtypes of the recorded loss and gradient norm
    g_dtype = jax.eval_shape(_tree_norm, params).dtype
    if optimizer is None:
        run_chunk, carry = lbfgs_chunks(loss, params, tol, chunk, v_dtype, g_dtype)
    else:
        run_chunk, carry = _optax_chunks(loss, params, optimizer, tol, chunk, v_dtype, g_dtype)

    losses: list[float] = []
    taken = 0
    final = gnorm = None
    while final is None:
        # with nothing left to do (remaining = 0) the chunk only evaluates the loss and
        # gradient at the current parameters: the same compiled function, no extra compile
        carry, (vs, gs, finite, stopped) = run_chunk(carry, steps - taken)
        params = carry[0]
        vs, gs, finite, stopped = (np.asarray(x) for x in (vs, gs, finite, stopped))
        active = int(np.argmax(stopped)) if stopped.any() else chunk  # updates applied in this chunk
        if not finite[: active + 1].all():
            k = int(np.argmax(~finite))
            raise FloatingPointError(
                f"fit stopped at step {taken + k}: the loss or its gradient is not finite "
                f"(loss = {float(vs[k])!r}); the parameters before that step were finite."
            )
        losses.extend(float(v) for v in vs[:active])
        taken += active
        if stopped.any():
            final, gnorm = float(vs[active]), float(gs[active])
        if callback is not None:
            callback(taken, float(vs[min(active, chunk - 1)]), params)
    history = jnp.asarray(np.array(losses + [final]))
    return FitResult(params, history, taken, bool(gnorm <= tol), gnorm)


def _optax_chunks(loss, params, optimizer, tol, chunk, v_dtype, g_dtype):
    """A user's optax optimizer: one ``optimizer.update`` per step, in a ``scan`` of ``chunk`` steps.

    Returns ``(run_chunk, carry)``: ``run_chunk(carry, remaining) -> (carry, records)`` with
    ``carry = (params, optimizer state)`` and records ``(losses, gradient norms, finite, stopped)``
    of length ``chunk``, for the steps before which they were taken.
    """
    value_and_grad = optax.value_and_grad_from_state(loss)

    state = _strongly_typed(optimizer.init(params))
    try:  # an optimizer with a line search keeps the last value and gradient in its state
        uses_state = optax.tree.get(state, "value") is not None and optax.tree.get(state, "grad") is not None
    except KeyError:  # found more than once: do not guess which
        uses_state = False
    if not uses_state:
        value_and_grad = jax.value_and_grad(loss)

    def one_step(carry, index):
        p, s, done, remaining = carry

        def step(_):
            v, g = value_and_grad(p, state=s) if uses_state else value_and_grad(p)
            gnorm = _tree_norm(g)
            finite = jnp.isfinite(v) & _tree_finite(g)
            stop = ~finite | (gnorm <= tol) | (index >= remaining)

            def update(_):
                updates, s_new = optimizer.update(g, s, p, value=v, grad=g, value_fn=loss)
                return optax.apply_updates(p, updates), s_new

            # at the stopping step the loss and gradient are reported, no update is made
            p_new, s_new = jax.lax.cond(stop, lambda _: (p, s), update, None)
            return (p_new, s_new, stop, remaining), (v.astype(v_dtype), gnorm.astype(g_dtype), finite, stop)

        def idle(_):  # stopped earlier in this chunk: nothing is evaluated
            nans = jnp.full((), jnp.nan, v_dtype), jnp.full((), jnp.nan, g_dtype)
            return (p, s, done, remaining), (*nans, jnp.array(True), jnp.array(True))

        return jax.lax.cond(done, idle, step, None)

    @jax.jit
    def run_chunk(carry, remaining):
        p, s = carry
        (p, s, _, _), records = jax.lax.scan(one_step, (p, s, jnp.array(False), remaining), jnp.arange(chunk))
        return (p, s), records

    return run_chunk, (params, state)
