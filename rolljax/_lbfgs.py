r"""``fit``'s default optimizer: L-BFGS with a backtracking line search, one call site of the loss.

Why not drive optax's ``lbfgs`` (with ``scale_by_backtracking_linesearch(store_grad=True)``)
through ``optax.value_and_grad_from_state``, as ``fit`` does for a user's optimizer: that step
evaluates the loss at two places of the traced program, at the start (a ``cond`` branch) and
inside the line search, so XLA compiles the loss and its gradient twice, which dominates when the
loss integrates a rolling motion.  Here one ``lax.while_loop`` makes one evaluation of
``jax.value_and_grad(loss)`` per iteration, at the start point and then at the trial points of
each line search, and the loss is compiled once.

The algorithm (Nocedal and Wright, *Numerical Optimization*, Alg. 7.4 and 3.1), on the
parameters flattened to one vector ``x``:

* direction ``d = -H g``, ``H`` the L-BFGS inverse-Hessian approximation from the last 10 pairs
  ``(s, y) = (x_{k+1} - x_k, g_{k+1} - g_k)`` by the two-loop recursion, with initial scaling
  ``gamma = s.y / y.y`` of the newest pair (``min(1, 1/|g|)`` with no pair yet);
* backtracking: the first trial rate is ``min(1.5 * last accepted rate, 1)`` (1 after a failed
  search); a trial is accepted when ``loss(x + rate d) <= loss(x) + 1e-4 rate d.g`` (never on a
  NaN), else the rate is multiplied by 0.8, at most 30 times.

These are optax's ``lbfgs`` (memory 10, ``scale_init_precond``) and
``scale_by_backtracking_linesearch`` rules (``tests/test_design.py`` checks that both give the
same iterates, to rounding, where the safeguards below do not act).  Safeguards, where optax's
pair goes on (and, on the Rosenbrock function from (-1.2, 1), stalls at a loss of 3.75):

* a pair with ``s.y <= 1e-10 |s| |y|`` is not stored (optax stores it: with ``s.y < 0`` its
  ``H`` is indefinite, and the Armijo test alone does not exclude such pairs);
* if ``d`` is not a descent direction, or the 31st trial fails, the memory is cleared and the
  search restarts from ``x`` along the scaled steepest descent (``|d| <= 1``), whose line search
  may reduce the rate 160 times (to 3e-16, where ``x + rate d`` stops changing; a badly scaled
  loss, such as ``1e8 x^2`` from ``x = 1e-5``, needs more than 30 there); if a search from an
  empty memory (a restart, or no pair stored yet) fails, the fit stops, not converged (status
  ``STALLED``).  A failed search is not counted as a step (``x`` is unchanged).  If the failed
  trial's loss is not finite, it is recorded and the fit stops with status ``NON_FINITE``;
* norms are taken without overflow (:func:`norm`), so a gradient beyond ``1.3e154`` still gives
  a unit steepest-descent step (``sqrt(sum g_i^2)`` would be inf, and the step 0), and a trial is
  accepted only along a descent direction (``d.g < 0``).  A loss unbounded below is then followed
  until its value or gradient overflows: that trial is accepted (``-inf`` passes the Armijo test)
  and the fit stops there with status ``NON_FINITE``.

The whole fit is one ``lax.while_loop`` (no Python control flow on traced values), so it runs
under ``jax.jit`` and ``jax.vmap``.  Under ``vmap`` the loop runs until every lane has stopped;
a lane that has stopped keeps its carry (``while_loop`` selects the old carry for lanes whose
condition is false), so its parameters, step count and records are those of its own fit.
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
from jax.flatten_util import ravel_pytree

Array = jax.Array
PyTree = Any

MEMORY = 10  # L-BFGS pairs kept
MAX_BACKTRACKING = 30  # rate reductions per line search
MAX_RESTART_BACKTRACKING = 160  # ... per search from an empty memory (0.8^160 = 3e-16; |d| <= 1 there)
SLOPE_RTOL, DECREASE, INCREASE, MAX_RATE = 1e-4, 0.8, 1.5, 1.0  # optax's backtracking defaults
_CURVATURE = 1e-10  # a pair is kept when s.y > _CURVATURE |s| |y|

# How a fit ended (``FitResult.status``); the first that applies, in this order of precedence:
NON_FINITE = 3  # the loss, its gradient or the gradient's norm is not finite (NaN, inf or an overflow)
CONVERGED = 0  # the gradient's global l2 norm is at most ``tol``
STALLED = 2  # a line search from an empty memory failed (default optimizer only)
MAX_STEPS = 1  # the step budget is spent


def norm(x: Array) -> Array:
    """The l2 norm of ``x`` without overflow: ``m |x / m|``, ``m = max |x_i|`` (``sqrt(sum x_i^2)`` is inf
    once ``|x_i| > 1.3e154`` in float64, and a steepest-descent direction scaled by its inverse is 0)."""
    m = jnp.max(jnp.abs(x))
    scaled = m * jnp.sqrt(jnp.sum(jnp.square(x / jnp.where(m > 0.0, m, 1.0))))
    return jnp.where((m > 0.0) & jnp.isfinite(m), scaled, m)  # 0 for a zero vector; inf and NaN carried over


class _Memory(NamedTuple):
    """The L-BFGS pairs, a ring buffer: row ``(head - 1) % MEMORY`` is the newest."""

    s: Array  # (MEMORY, n)
    y: Array  # (MEMORY, n)
    rho: Array  # (MEMORY,), 1 / s.y; 0 for an empty row
    head: Array
    gamma: Array  # s.y / y.y of the newest pair, 0 with none


def _empty(n: int, dtype: Any) -> _Memory:
    zeros = jnp.zeros((MEMORY, n), dtype)
    return _Memory(zeros, zeros, jnp.zeros(MEMORY, dtype), jnp.array(0), jnp.zeros((), dtype))


def _remember(m: _Memory, s: Array, y: Array) -> _Memory:
    """``m`` with the pair ``(s, y)`` added, if its curvature ``s.y`` is positive enough."""
    sy = s @ y
    keep = sy > _CURVATURE * norm(s) * norm(y)
    safe = jnp.where(keep, sy, 1.0)
    added = _Memory(m.s.at[m.head].set(s), m.y.at[m.head].set(y), m.rho.at[m.head].set(1.0 / safe),
                    (m.head + 1) % MEMORY, sy / jnp.where(keep, y @ y, 1.0))
    return jax.tree.map(lambda a, b: jnp.where(keep, a, b), added, m)


def _steepest(g: Array) -> Array:
    """The first-step direction ``-min(1, 1/|g|) g`` (what :func:`_direction` gives with no pair)."""
    return -jnp.minimum(1.0, 1.0 / norm(g)) * g


def _direction(m: _Memory, g: Array) -> Array:
    """``-H g`` by the two-loop recursion (Nocedal and Wright, Alg. 7.4); empty rows do nothing."""
    newest_first = (m.head - 1 - jnp.arange(MEMORY)) % MEMORY

    def first(q, i):
        alpha = m.rho[i] * (m.s[i] @ q)
        return q - alpha * m.y[i], alpha

    q, alphas = jax.lax.scan(first, g, newest_first)
    scale = jnp.where(m.gamma > 0.0, m.gamma, jnp.minimum(1.0, 1.0 / norm(g)))

    def second(r, i_alpha):
        i, alpha = i_alpha
        beta = m.rho[i] * (m.y[i] @ r)
        return r + (alpha - beta) * m.s[i], None

    r, _ = jax.lax.scan(second, scale * q, (newest_first, alphas), reverse=True)
    return -r


class Outcome(NamedTuple):
    """What one run of a fit's loop returns (arrays; ``fit`` turns them into a ``FitResult``)."""

    params: PyTree  # the last iterate
    losses: Array  # (steps + 1,): losses[k] is the loss after k steps, NaN beyond the last
    steps: Array  # steps made
    grad_norm: Array  # the last gradient's global l2 norm
    status: Array  # CONVERGED, MAX_STEPS, STALLED or NON_FINITE


def stop_status(finite: Array, converged: Array, stalled: Array) -> Array:
    """The status code of a stop, by the precedence of the codes above."""
    return jnp.where(~finite, NON_FINITE, jnp.where(converged, CONVERGED, jnp.where(stalled, STALLED, MAX_STEPS)))


class _Search(NamedTuple):
    """The loop's carry; one iteration per evaluation of the loss.  Vectors are flat, ``(n,)``."""

    x: Array  # the current iterate
    value: Array  # loss(x), once known
    grad: Array  # its gradient
    memory: _Memory
    direction: Array  # the search direction at x
    slope: Array  # direction . grad, negative
    restarted: Array  # the search runs from an empty memory (cleared, or no pair stored yet)
    rate: Array  # the trial rate along the direction
    last_rate: Array  # the rate accepted last
    trial: Array  # rate reductions made in this search
    arriving: Array  # the next evaluation is at x itself (the start of the fit), not along d
    steps: Array  # steps made
    done: Array
    losses: Array  # (budget + 1,): the loss after each step
    grad_norm: Array  # |grad| at the last arrival
    status: Array  # how the fit ended, once done


def lbfgs_fit(loss: Callable[[PyTree], Array], tol: float, budget: int, v_dtype: Any, g_dtype: Any,
              report: Callable | None = None) -> Callable[[PyTree], Outcome]:
    """The default algorithm for :func:`rolljax.fit` as a pure function ``run(params) -> Outcome``.

    ``run`` flattens the parameter pytree to one vector ``x`` (``ravel_pytree``).  The loop stops
    when the loss or gradient is not finite, the gradient norm is at most ``tol``, ``budget`` steps
    are made, or a line search from an empty memory fails.  ``report(stepped, stopped, steps, value,
    params)``, if given, is called (traced) at every arrival at an iterate: ``stepped`` when a step
    was just made, ``stopped`` when the fit stops there, both False in the iterations a lane of a
    ``vmap`` runs after it has stopped.
    """
    def run(params: PyTree) -> Outcome:
        x0, unravel = ravel_pytree(params)
        n, dtype = x0.shape[0], x0.dtype
        zero_v, one_v = jnp.zeros((), v_dtype), jnp.ones((), v_dtype)

        def value_and_grad(x: Array) -> tuple[Array, Array]:
            v, g = jax.value_and_grad(loss)(unravel(x))
            return jnp.asarray(v, v_dtype), ravel_pytree(g)[0].astype(dtype)

        def direction(memory: _Memory, g: Array, clear: Array) -> tuple[Array, Array, _Memory, Array]:
            """``(d, slope, memory, restarted)`` at a gradient ``g``; the memory is cleared if ``clear``
            or if its direction is not one of descent."""
            memory = jax.tree.map(lambda e, m: jnp.where(clear, e, m), _empty(n, dtype), memory)
            d = _direction(memory, g)
            again = ~clear & ~(d @ g < 0.0)  # not a descent direction (or NaN): clear and restart
            memory = jax.tree.map(lambda e, m: jnp.where(again, e, m), _empty(n, dtype), memory)
            d = jnp.where(again, _steepest(g), d)
            empty = ~jnp.any(memory.rho > 0.0)  # a search from no pairs is a restart too
            return d, jnp.asarray(d @ g, v_dtype), memory, clear | again | empty

        def body(c: _Search) -> _Search:
            x = jnp.where(c.arriving, c.x, c.x + c.rate.astype(dtype) * c.direction)
            return advance(c, x, *value_and_grad(x))

        def advance(c: _Search, x: Array, vx: Array, gx: Array) -> _Search:
            """The state after the evaluation ``(vx, gx)`` at ``x``: an arrival (at the start, after an
            accepted trial, or back at ``c.x`` after a failed search) or a reduced rate."""
            # False on NaN; a step needs a descent direction (slope < 0: a zero direction is no step)
            decrease = ~c.arriving & (c.slope < 0.0) & (vx - c.value - c.rate * SLOPE_RTOL * c.slope <= 0.0)
            most = jnp.where(c.restarted, MAX_RESTART_BACKTRACKING, MAX_BACKTRACKING)
            failed = ~c.arriving & ~decrease & (c.trial >= most)
            arrive = c.arriving | decrease | failed  # at a new iterate, or back at x after a failed search
            bad = failed & ~jnp.isfinite(vx)  # recorded as not finite: the fit stops
            stay = failed & ~bad  # back at x, with its value and gradient
            x_new = jnp.where(decrease, x, c.x)
            v_new = jnp.where(stay, c.value, vx)
            g_new = jnp.where(stay, c.grad, gx)
            steps = c.steps + jnp.where(decrease, 1, 0)  # a failed search is not a step (x is unchanged)
            # on arrival the loss after `steps` steps is recorded, and the fit stops or searches again
            gnorm = norm(g_new).astype(g_dtype)
            finite = jnp.isfinite(v_new) & jnp.all(jnp.isfinite(g_new)) & jnp.isfinite(gnorm)  # |g| can overflow
            converged, stalled = gnorm <= tol, stay & c.restarted
            stop = ~finite | converged | (steps >= budget) | stalled
            done = arrive & stop
            losses = c.losses.at[steps].set(jnp.where(arrive, v_new, c.losses[steps]))  # steps <= budget
            if report is not None:
                report(~c.done & decrease, ~c.done & done, steps, v_new, unravel(x_new))
            last_rate = jnp.where(decrease, c.rate, jnp.where(stay, one_v, c.last_rate))
            # a step made: its pair goes into the memory now
            memory = jax.lax.cond(decrease, lambda m: _remember(m, x - c.x, gx - c.grad), lambda m: m, c.memory)

            def search(_):
                d, slope, new_memory, restarted = direction(memory, g_new, stay)
                return d, slope, new_memory, restarted, jnp.minimum(INCREASE * last_rate, MAX_RATE).astype(v_dtype)

            def backtrack(_):
                return c.direction, c.slope, memory, c.restarted, (DECREASE * c.rate).astype(v_dtype)

            d, slope, memory, restarted, rate = jax.lax.cond(arrive & ~done, search, backtrack, None)
            return _Search(
                x=x_new, value=jnp.where(arrive, v_new, c.value), grad=jnp.where(arrive, g_new, c.grad),
                memory=memory, direction=d, slope=slope, restarted=restarted, rate=rate, last_rate=last_rate,
                trial=jnp.where(arrive, 0, c.trial + 1), arriving=jnp.array(False), steps=steps, done=done,
                losses=losses, grad_norm=jnp.where(arrive, gnorm, c.grad_norm),
                status=jnp.where(done, stop_status(finite, converged, stalled), c.status),
            )

        start = _Search(
            x=x0, value=zero_v, grad=jnp.zeros_like(x0), memory=_empty(n, dtype), direction=jnp.zeros_like(x0),
            slope=zero_v, restarted=jnp.array(False), rate=zero_v, last_rate=one_v, trial=jnp.array(0),
            arriving=jnp.array(True), steps=jnp.array(0), done=jnp.array(False),
            losses=jnp.full((budget + 1,), jnp.nan, v_dtype), grad_norm=jnp.full((), jnp.nan, g_dtype),
            status=jnp.array(MAX_STEPS),
        )
        end = jax.lax.while_loop(lambda c: ~c.done, body, start)
        return Outcome(unravel(end.x), end.losses, end.steps, end.grad_norm, end.status)

    return run
