r"""Minimise a loss over a parameter pytree: one compiled loop, under ``jit`` and ``vmap`` too.

``fit(loss, params)`` runs L-BFGS with a backtracking (Armijo) line search: by
default rolljax's own loop (``rolljax/_lbfgs.py``: optax's algorithm, see
:func:`default_optimizer`, with the loss traced and compiled once instead of twice,
and two safeguards), which converges to float64 precision on the smooth
least-squares problems of contact-path design; or any optax optimizer passed as
``optimizer``, one ``update`` per iteration.  Either way the whole fit is one
``jax.lax.while_loop`` that ends on convergence, on the step budget or on a
non-finite loss or gradient, in one jitted function: ``fit`` works inside
``jax.jit``, and ``jax.vmap`` of it runs a batch of fits (several starts, or
several targets closed over by the loss) as one program.

Convergence: the global l2 norm of the gradient is at most ``tol``.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from . import _checks
from ._lbfgs import (
    CONVERGED,
    DECREASE,
    INCREASE,
    MAX_BACKTRACKING,
    MAX_RATE,
    MAX_STEPS,
    MEMORY,
    NON_FINITE,
    SLOPE_RTOL,
    STALLED,
    Outcome,
    lbfgs_fit,
    stop_status,
)

Array = jax.Array
PyTree = Any


class _FitResultFields(NamedTuple):
    # the fields of :class:`FitResult` (documented there); its constants are in the subclass, as a
    # NamedTuple body may hold fields only (mypy counts anything else as fields)

    params: PyTree
    losses: Array
    steps: int | Array
    converged: bool | Array
    grad_norm: float | Array
    status: int | Array


class FitResult(_FitResultFields):
    """What :func:`fit` returns.

    Eagerly (``params`` and everything ``loss`` closes over are concrete), ``steps`` and ``status``
    are Python ints, ``converged`` a bool and ``grad_norm`` a float, and ``losses`` has
    ``steps + 1`` entries.  Under a transformation (``jit``, ``vmap``) every field is an array:
    ``losses`` has the static length ``fit(..., steps=S)``'s ``S + 1``, NaN after entry ``steps``;
    under ``vmap`` each field has the batch axis first.

    Attributes:
        params: the fitted parameters (same pytree structure as the input).
        losses: the loss after each step: ``losses[0]`` at the start, ``losses[steps]`` at ``params``
            (with ``NON_FINITE``: the value that was not finite, at ``params`` or at the last trial
            of a line search from them).
        steps: the number of optimizer steps taken.
        converged: whether the gradient norm reached ``tol`` (``status == FitResult.CONVERGED``).
        grad_norm: the final gradient's global l2 norm.
        status: how the fit ended: ``FitResult.CONVERGED`` (0), ``MAX_STEPS`` (1: the step
            budget is spent), ``STALLED`` (2: a line search from an empty L-BFGS memory failed;
            default optimizer only) or ``NON_FINITE`` (3: the loss, its gradient or the
            gradient's norm is not finite).  ``NON_FINITE`` is returned only under a
            transformation; eagerly ``fit`` raises ``FloatingPointError`` instead.
    """

    __slots__ = ()

    CONVERGED = CONVERGED
    MAX_STEPS = MAX_STEPS
    STALLED = STALLED
    NON_FINITE = NON_FINITE


def _tree_finite(tree: PyTree) -> Array:
    leaves = jax.tree.leaves(tree)
    return jnp.all(jnp.stack([jnp.all(jnp.isfinite(x)) for x in leaves])) if leaves else jnp.array(True)


def _tree_norm(tree: PyTree) -> Array:
    """The global l2 norm of the leaves, without overflow (as ``rolljax._lbfgs.norm``)."""
    leaves = jax.tree.leaves(tree)
    m = functools.reduce(jnp.maximum, [jnp.max(jnp.abs(x)) for x in leaves])
    scaled = m * jnp.sqrt(sum(jnp.sum(jnp.square(x / jnp.where(m > 0.0, m, 1.0))) for x in leaves))
    return jnp.where((m > 0.0) & jnp.isfinite(m), scaled, m)


def _strongly_typed(tree: PyTree) -> PyTree:
    """``tree`` with strongly typed array leaves: a Python float, or the scalars of
    ``optax.lbfgs().init``, are weakly typed, and what the loop's body returns is not; the
    loop's carry starts with the types the body gives it."""
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.asarray(x).dtype), tree)


def default_optimizer() -> optax.GradientTransformationExtraArgs:
    """optax's L-BFGS with a backtracking line search (rate x 0.8, up to 30 times): ``fit``'s algorithm.

    ``fit(loss, params)`` without an optimizer runs this algorithm in its own loop
    (``rolljax/_lbfgs.py``): the same iterates to rounding, but the loss is traced and
    compiled once instead of twice (benchmarks/README.md), and two safeguards
    (negative-curvature pairs are skipped; a failed search restarts from steepest descent)
    where optax's pair goes on and can stall (on the Rosenbrock function from (-1.2, 1), at a
    loss of 3.75).  Passing this optimizer runs optax's implementation.

    Why not optax's default zoom line search: it traces the loss's value and gradient
    at more call sites, and compiling them dominates when the loss integrates a motion.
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

    The fit is one jitted ``jax.lax.while_loop`` (no Python control flow on traced values), so
    ``fit`` works inside ``jax.jit`` and ``jax.vmap``: ``jax.vmap(lambda p0: fit(loss, p0).params)(starts)``
    runs one fit per start (multi-start design) as one program, each lane giving what its eager
    fit gives, to rounding (a lane that has stopped is frozen while the others go on).  Not differentiable
    (reverse mode through ``while_loop`` is not defined).

    Args:
        loss: ``loss(params) -> ()``, a pure JAX function of the parameter pytree
            (it is jitted and differentiated with ``jax.value_and_grad``).
        params: the starting parameters, a pytree of float arrays (concrete or traced).
        optimizer: an optax optimizer; default ``None``: L-BFGS with a backtracking
            line search, the algorithm of :func:`default_optimizer` in rolljax's own loop
            (one compilation of the loss).  Optimizers that use the loss value (line searches)
            get ``value``, ``grad`` and ``value_fn`` passed to ``update``.
        steps: the maximum number of optimizer steps (static).
        tol: stop when the gradient's global l2 norm is at most ``tol``.
        callback: optional ``callback(step, loss, params)``, called from inside the compiled loop
            through ``jax.debug.callback`` after every ``chunk``-th step and when the fit stops,
            with the steps taken so far, the loss at the current parameters and those parameters
            (arrays).  It runs under ``jit`` too; under ``vmap`` it is called once per lane still
            running (with that lane's values), in no particular order across lanes.
        chunk: the callback's period in steps (static; it does not change the computation).

    Returns:
        :class:`FitResult` ``(params, losses, steps, converged, grad_norm, status)``: Python
        numbers eagerly, arrays under a transformation (see :class:`FitResult`).

    Raises:
        ValueError: if ``loss`` does not return a scalar, or concrete ``params`` contain
            non-finite values.
        FloatingPointError: eagerly, if the loss, its gradient or the gradient's norm becomes
            non-finite during the run (the message gives the step).  Under a transformation
            nothing can be raised: the fit stops there with ``status == FitResult.NON_FINITE``
            and ``converged`` False; ``losses[steps]`` is the offending loss value.

    Example:
        >>> import jax, jax.numpy as jnp, rolljax
        >>> loss = lambda p: jnp.sum((p - jnp.array([1.0, -2.0])) ** 2)
        >>> res = rolljax.fit(loss, jnp.zeros(2))
        >>> [round(float(x), 4) for x in res.params], res.converged
        ([1.0, -2.0], True)
        >>> batch = jax.vmap(lambda p0: rolljax.fit(loss, p0))(jnp.array([[0.0, 0.0], [3.0, 1.0]]))
        >>> batch.params.shape, [bool(c) for c in batch.converged]
        ((2, 2), [True, True])
    """
    _checks.check_callable(loss, "loss")
    leaves = jax.tree.leaves(params)
    if not leaves:
        raise ValueError("`params` must contain at least one array.")
    for leaf in leaves:
        leaf = _checks.as_real_array(leaf, "params", "a pytree of floating-point arrays")
        if not jnp.issubdtype(jnp.asarray(leaf).dtype, jnp.floating):
            raise TypeError(f"`params` must be floating-point arrays, got dtype {jnp.asarray(leaf).dtype}.")
    if callback is not None:
        _checks.check_callable(callback, "callback")
    params = _strongly_typed(params)
    if _checks.is_concrete(params) and not bool(_tree_finite(params)):
        raise ValueError("`params` contain non-finite values (NaN or inf); start from finite parameters.")
    shapes = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype), params)
    out = jax.eval_shape(loss, shapes)
    if not hasattr(out, "shape") or out.shape != ():
        raise ValueError(f"`loss` must return a scalar, got {getattr(out, 'shape', type(out).__name__)}.")
    steps = _checks.static_int(steps, "steps")
    chunk = _checks.static_int(chunk, "chunk")
    tol = _checks.static_float(tol, "tol", minimum=0.0)
    _checks.check_optimizer(optimizer)
    v_dtype = jnp.result_type(out.dtype, float)  # the dtypes of the recorded loss and gradient norm
    g_dtype = jax.eval_shape(_tree_norm, shapes).dtype
    outcome = _checks.call_cached(_run, tuple(range(8)), loss, optimizer, float(tol), steps, jnp.dtype(v_dtype),
                                  jnp.dtype(g_dtype), callback, chunk, params)
    if not _checks.is_concrete(outcome):  # under jit or vmap (of params, or of what loss closes over)
        return FitResult(outcome.params, outcome.losses, outcome.steps, outcome.status == CONVERGED,
                         outcome.grad_norm, outcome.status)
    if callback is not None:
        jax.effects_barrier()  # every callback has run when fit returns
    taken, status = int(outcome.steps), int(outcome.status)
    losses = np.asarray(outcome.losses)
    gnorm = float(outcome.grad_norm)
    if status == NON_FINITE:
        where = "the starting parameters" if taken == 0 else "the parameters before that step"
        raise FloatingPointError(
            f"fit stopped at step {taken}: the loss or its gradient is not finite "
            f"(loss = {float(losses[taken])!r}, gradient norm = {gnorm!r}); {where} were finite."
        )
    # device_put: jnp.asarray would compile a small program for each new length
    return FitResult(outcome.params, jax.device_put(losses[: taken + 1]), taken, status == CONVERGED, gnorm, status)


# Compiled once per (loss, optimizer, options): a repeated eager fit from new starting values reuses it.
# As with jax.jit, the loss is assumed pure (one that reads a global you later change keeps the
# compiled value).
@functools.partial(jax.jit, static_argnums=tuple(range(8)))
def _run(loss: Callable, optimizer: optax.GradientTransformation | None, tol: float, steps: int, v_dtype: Any,
         g_dtype: Any, callback: Callable | None, chunk: int, params: PyTree) -> Outcome:
    report = None if callback is None else _reporter(callback, chunk)
    if optimizer is None:
        return lbfgs_fit(loss, tol, steps, v_dtype, g_dtype, report)(params)
    return _optax_fit(loss, optimizer, tol, steps, v_dtype, g_dtype, report)(params)


def _reporter(callback: Callable[[int, float, PyTree], None], chunk: int) -> Callable:
    """The loops' ``report(stepped, stopped, steps, value, params)`` hook: ``callback`` through
    ``jax.debug.callback`` after every ``chunk``-th step and at the stop.  Whether to call is decided in
    a ``cond`` and again on the host: under ``vmap`` the ``cond`` runs both branches for every lane."""

    def host(call, step, value, params):
        if bool(call):
            callback(int(step), float(value), params)

    def report(stepped, stopped, step, value, params):
        call = (stepped & (step % chunk == 0)) | stopped
        jax.lax.cond(call, lambda: jax.debug.callback(host, call, step, value, params), lambda: None)

    return report


def _optax_fit(loss, optimizer, tol, budget, v_dtype, g_dtype, report) -> Callable[[PyTree], Outcome]:
    """A user's optax optimizer as a pure function ``run(params) -> Outcome``: a ``while_loop`` with one
    ``optimizer.update`` per iteration.  Iteration ``k`` evaluates the loss and gradient at the
    parameters after ``k`` steps, records them, and stops there (no update) or makes step ``k + 1``.
    """
    value_and_grad = optax.value_and_grad_from_state(loss)

    def run(params: PyTree) -> Outcome:
        state = _strongly_typed(optimizer.init(params))
        try:  # an optimizer with a line search keeps the last value and gradient in its state
            uses_state = optax.tree.get(state, "value") is not None and optax.tree.get(state, "grad") is not None
        except KeyError:  # found more than once: do not guess which
            uses_state = False

        def body(c):
            p, s, k, was_done, losses, _, _ = c
            v, g = value_and_grad(p, state=s) if uses_state else jax.value_and_grad(loss)(p)
            v = jnp.asarray(v, v_dtype)
            gnorm = _tree_norm(g).astype(g_dtype)
            finite = jnp.isfinite(v) & _tree_finite(g) & jnp.isfinite(gnorm)
            converged = gnorm <= tol
            stop = ~finite | converged | (k >= budget)
            if report is not None:
                report(~was_done & (k > 0), ~was_done & stop, k, v, p)

            def update(_):
                updates, s_new = optimizer.update(g, s, p, value=v, grad=g, value_fn=loss)
                return _strongly_typed(optax.apply_updates(p, updates)), s_new

            # at the stopping iteration the loss and gradient are recorded, no update is made
            p_new, s_new = jax.lax.cond(stop, lambda _: (p, s), update, None)
            status = stop_status(finite, converged, jnp.array(False))
            return p_new, s_new, jnp.where(stop, k, k + 1), stop, losses.at[k].set(v), gnorm, status

        start = (params, state, jnp.array(0), jnp.array(False), jnp.full((budget + 1,), jnp.nan, v_dtype),
                 jnp.full((), jnp.nan, g_dtype), jnp.array(MAX_STEPS))
        p, _, k, _, losses, gnorm, status = jax.lax.while_loop(lambda c: ~c[3], body, start)
        return Outcome(p, losses, k, gnorm, status)

    return run
