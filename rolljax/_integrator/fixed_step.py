r"""The one fixed-step integrator behind every drive: classical RK4 in ``lax.scan``.

A drive supplies ``evaluate(t, y)``, a pytree of everything wanted at a point (its rates,
its geometry), ``rhs(out)``, the state's derivative read from that pytree (same structure
as ``y``), and optionally ``project(t, y)``, applied after every step to put the state back on
its constraint set (contact points onto their surfaces, the rotation onto SO(3)).  The state
``y`` is any pytree of arrays.

Sampling.  The four stages run in a ``fori_loop``, so ``evaluate`` is traced once; the
samples are the first stages, kept with a ``where``, and a last scan iteration with step 0
samples the end point.  ``evaluate`` is rematerialised (``jax.checkpoint``) in reverse mode
instead of saving its residuals, at the cost of one more forward pass.

The method is jitted, vmapped and differentiated in forward and reverse mode; the error of
the state is O(h^4) with ``h = duration / (steps * substeps)``.
"""

from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

Array = jax.Array
PyTree = Any

_tree = jax.tree_util


def integrate(evaluate: Callable[[Array, PyTree], PyTree], rhs: Callable[[PyTree], PyTree], y0: PyTree,
              duration: Array, steps: int, substeps: int, project: Callable[[Array, PyTree], PyTree] | None = None,
              stage_ok: Callable[[PyTree, PyTree], Array] | None = None) -> tuple[Array, PyTree, PyTree, Array]:
    """Integrate ``dy/dt = rhs(evaluate(t, y))`` from ``y0`` over ``[0, duration]``.

    Returns ``(times (n,), states, outs, ok (n,))`` with ``n = steps + 1``: ``states`` is ``y``
    stacked along a new leading axis, ``outs`` the pytree ``evaluate(times[i], states[i])`` stacked
    the same way, and ``ok[i]`` whether ``stage_ok(first, out)`` held for every stage ``out`` of the
    RK4 steps from sample ``i`` to ``i + 1`` (``first`` the output at the first stage of the same
    step; all True without ``stage_ok``).  A drive uses it to see what happens between samples, such as a chart's normal
    reversing at a stage that steps over a pole.
    """
    evaluate = jax.checkpoint(evaluate)  # reverse mode: recompute the stages instead of storing them
    leaves = _tree.tree_leaves(y0)
    dtype = jnp.result_type(*leaves)
    h = jnp.asarray(duration, dtype) / (steps * substeps)
    node = jnp.array([0.0, 0.5, 0.5, 1.0], dtype)
    weight = jnp.array([1.0, 2.0, 2.0, 1.0], dtype) / 6.0
    blank = _tree.tree_map(lambda s: jnp.zeros(s.shape, s.dtype), jax.eval_shape(evaluate, h, y0))
    zeros = _tree.tree_map(jnp.zeros_like, y0)

    def axpy(a: Array, x: PyTree, y: PyTree) -> PyTree:
        return _tree.tree_map(lambda u, v: v + a * u, x, y)

    def keep_first(index: Array, kept: PyTree, new: PyTree) -> PyTree:
        return _tree.tree_map(lambda old, x: jnp.where(index == 0, x, old), kept, new)

    def check(first: PyTree, out: PyTree) -> Array:
        return jnp.ones((), bool) if stage_ok is None else jnp.asarray(stage_ok(first, out), bool)

    def rk4(t: Array, y: PyTree, h: Array, ok: Array) -> tuple[PyTree, PyTree, Array]:
        def stage(i: Array, carry: tuple) -> tuple:
            k, acc, first, ok = carry
            out = evaluate(t + node[i] * h, axpy(node[i] * h, k, y))
            k = rhs(out)
            first = keep_first(i, first, out)  # this step's first stage, against which the others are checked
            return k, axpy(weight[i], k, acc), first, ok & check(first, out)

        _, acc, first, ok = jax.lax.fori_loop(0, 4, stage, (zeros, zeros, blank, ok))
        y_next = axpy(h, acc, y)
        return (y_next if project is None else project(t + h, y_next)), first, ok

    def step(y: PyTree, i: Array) -> tuple[PyTree, tuple[PyTree, PyTree, Array]]:
        t = i * (h * substeps)
        hi = jnp.where(i < steps, h, jnp.zeros_like(h))  # the extra last iteration only samples

        def sub(j: Array, carry: tuple) -> tuple:
            yy, kept, ok = carry
            yy, out, ok = rk4(t + j * hi, yy, hi, ok)
            return yy, keep_first(j, kept, out), ok

        y_next, kept, ok = jax.lax.fori_loop(0, substeps, sub, (y, blank, jnp.ones((), bool)))
        return y_next, (y, kept, ok)

    times = jnp.arange(steps + 1, dtype=dtype) * (h * substeps)
    _, (ys, outs, ok) = jax.lax.scan(step, y0, jnp.arange(steps + 1, dtype=dtype))
    return times, ys, outs, ok


def solve(evaluate: Callable[[Array, PyTree], PyTree], rhs: Callable[[PyTree], PyTree], y0: PyTree,
          duration: Array, steps: int, substeps: int, control: Any = None,
          project: Callable[[Array, PyTree], PyTree] | None = None,
          stage_ok: Callable[[PyTree, PyTree], Array] | None = None) -> tuple[Array, PyTree, PyTree, Array, Any]:
    """Every drive's entry point: :func:`integrate` (fixed steps) or, with a ``control``
    (:class:`rolljax._integrator.adaptive.Control`), the tolerance-controlled pair of
    :mod:`rolljax._integrator.adaptive`.

    Returns ``(times, states, outs, ok, stats)``, the first four as :func:`integrate` and
    ``stats`` a :class:`rolljax._integrator.adaptive.Stats` per sample; for fixed steps it counts
    ``i * substeps`` accepted steps, no rejected ones and a zero error estimate (RK4 makes none).
    """
    from .adaptive import Stats, integrate_adaptive

    if control is not None:
        return integrate_adaptive(evaluate, rhs, y0, duration, steps, control, project=project, stage_ok=stage_ok)
    times, ys, outs, ok = integrate(evaluate, rhs, y0, duration, steps, substeps, project=project, stage_ok=stage_ok)
    count = jnp.arange(steps + 1, dtype=jnp.int32) * substeps
    return times, ys, outs, ok, Stats(count, jnp.zeros_like(count), jnp.zeros_like(times))
