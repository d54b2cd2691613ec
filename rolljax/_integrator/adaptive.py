r"""Integration to a tolerance: the Dormand-Prince 5(4) pair with step-size control and dense output.

The same contract as :func:`rolljax._integrator.fixed_step.integrate` (a drive's ``evaluate(t, y)``,
``rhs(out)``, ``project(t, y)`` and ``stage_ok(first, out)``), with the step size chosen to keep
the local error below a tolerance instead of fixed.

**Method.**  The explicit Runge-Kutta pair of Dormand and Prince (1980), seven stages, the last
evaluated at the new state so that it is the first stage of the next step (FSAL).  The
fifth-order solution is propagated; the difference from the embedded fourth-order one estimates
the local error.  Time is normalised, :math:`\tau = t / T \in [0, 1]` with ``T = duration``, and
``dy/d tau = T f(T tau, y)`` is integrated, so a traced (or negative) duration enters only through
the vector field and the steps in :math:`\tau` need no derivative.

**Control** (Hairer, Norsett & Wanner, *Solving ODEs I*, II.4 and the code DOPRI5).  The error of
a step is the root mean square over the state's components of
:math:`e_i / (\mathrm{atol} + \mathrm{rtol}\max(|y_i|, |y^{new}_i|))`; a step is accepted when it is
at most 1.  The next step is :math:`h\,\min(10, \max(0.2, 0.9\,err^{-0.17}\,err_{old}^{0.04}))` (a PI
controller; no growth right after a rejection, a shrink by at most 0.2 on one), and the first is
Hairer's starting step (an explicit Euler probe, two evaluations of the rates).  A step one of
whose stages fails the drive's ``stage_ok`` (a chart's normal turned over since the step's first
stage: a pole, or a step so long that the contact frame turned by more than a right angle) is
retried with a quarter of the step, down to ``1e-3`` of the interval, and then accepted with the
flag (``ok`` False), so a flag marks a chart singularity and not a long step.  The step sequence
is chosen on values with no derivative (``lax.stop_gradient``): forward and reverse mode
differentiate the numerical solution on that sequence, so the two agree to rounding.

**Dense output.**  Samples at ``duration * i / steps`` come from the pair's fourth-order continuous
extension (Hairer's coefficients), written by the accepted step that covers them, ``(tau, tau + h]``;
a drive with a ``project`` has every sample put back on its constraint set, and every accepted step
(its last stage is evaluated at the projected state, which keeps the FSAL property).

**Bounded.**  At most ``max_steps`` attempts (accepted or rejected), in a ``lax.scan`` over chunks of
about ``sqrt(max_steps)`` attempts, itself a ``lax.scan``; each chunk and each attempt in it is a
``lax.cond`` skipped once the end is reached, so the solver jits, vmaps and differentiates in forward
and reverse mode, and costs the attempts it makes, not ``max_steps``.  Under ``jax.vmap`` the predicate
of those ``cond`` is whether any member of the batch still runs (a ``custom_vmap`` rule reduces it over
the batch), so they stay branches: a batch costs the attempts of its slowest member, and a member that
has finished keeps its values (a select) while the others run.  Samples not reached within
``max_steps``, or after the step size fell below ``10 eps`` of the interval (non-finite or very stiff
rates), are NaN and their ``error`` is ``inf``.
"""

from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks

Array = jax.Array
PyTree = Any

_tree = jax.tree_util

#: The default bound on the attempted steps of a tolerance-controlled integration.
MAX_STEPS = 1000

# Dormand-Prince 5(4): nodes, the rows of the stage matrix (the last row is the fifth-order
# solution, FSAL), the fourth-order weights and the dense-output coefficients of Hairer's DOPRI5.
_NODES = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
_B4 = (5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40)
_DENSE = (-12715105075 / 11282082432, 0.0, 87487479700 / 32700410799, -10690763975 / 1880347072,
          701980252875 / 199316789632, -1453857185 / 822651844, 69997945 / 29380423)
_SAFETY, _GROW, _SHRINK, _BETA = 0.9, 10.0, 0.2, 0.04
_EXPONENT = 1 / 5 - 0.75 * _BETA
_RETRY_BELOW = 1e-3


class Control(NamedTuple):
    """A checked tolerance: ``rtol`` and ``atol`` (traced scalars) and ``max_steps`` (static int)."""

    rtol: Array
    atol: Array
    max_steps: int


class Stats(NamedTuple):
    """Per sample ``(n,)``: the steps that reached it, accepted and rejected, and the error estimate."""

    accepted: Array
    rejected: Array
    error: Array


def control(rtol: Any, atol: Any, max_steps: Any, dtype: Any) -> Control | None:
    """The drives' ``rtol``/``atol``/``max_steps`` checked; None (fixed steps) when neither tolerance is given.

    A tolerance given alone sets the other to the same value.  Each is a real scalar ``>= 0``
    (traced values are allowed: a new tolerance does not recompile), not both zero;
    ``max_steps`` a Python int ``>= 1`` and only with a tolerance.
    """
    if rtol is None and atol is None:
        if max_steps is not None:
            raise ValueError(f"`max_steps` must come with `rtol` or `atol` (it bounds the steps of a tolerance-"
                             f"controlled integration; fixed steps take `steps` and `substeps`), got {max_steps!r}.")
        return None
    values = []
    for value, name in ((rtol, "rtol"), (atol, "atol")):
        if value is None:
            values.append(None)
            continue
        arr = _checks.as_float_scalar(value, name)
        if _checks.is_concrete(value):
            number = float(np.asarray(value))
            if not np.isfinite(number) or number < 0:
                raise ValueError(f"`{name}` must be a finite number >= 0, got {number!r}.")
        values.append(arr.astype(dtype))
    r, a = values
    r = a if r is None else r
    a = r if a is None else a
    if _checks.is_concrete(r, a) and float(r) == 0 and float(a) == 0:
        raise ValueError("`rtol` and `atol` must not both be 0.")
    steps = MAX_STEPS if max_steps is None else _checks.static_int(max_steps, "max_steps")
    return Control(r, a, steps)


class _Flat:
    """A pytree state as one vector (the stages' linear algebra), and back."""

    def __init__(self, y0: PyTree) -> None:
        leaves, self.treedef = _tree.tree_flatten(y0)
        self.shapes = [leaf.shape for leaf in leaves]
        self.sizes = [int(np.prod(s)) for s in self.shapes]
        self.dtype = jnp.result_type(*leaves)

    def ravel(self, tree: PyTree) -> Array:
        return jnp.concatenate([jnp.ravel(leaf).astype(self.dtype) for leaf in _tree.tree_leaves(tree)])

    def unravel(self, flat: Array) -> PyTree:
        parts = jnp.split(flat, np.cumsum(self.sizes)[:-1])
        return _tree.tree_unflatten(self.treedef, [p.reshape(s) for p, s in zip(parts, self.shapes)])


@jax.custom_batching.custom_vmap
def _any_member(flag: Array) -> Array:
    """``flag`` (a bool); under ``jax.vmap``, whether it holds for any member of the batch, unbatched.

    The predicate of the step loop's ``lax.cond``: unbatched, the ``cond`` stays a branch under ``vmap``
    (instead of becoming a select that runs both sides), so a batch stops when its last member does.
    """
    return flag


@_any_member.def_vmap
def _any_member_batched(axis_size: int, in_batched: list[bool], flag: Array) -> tuple[Array, bool]:
    return (jnp.any(flag, axis=0) if in_batched[0] else flag), False


def _rms(x: Array) -> Array:
    return jnp.sqrt(jnp.mean(x * x))


def _dense(coefficients: Array, theta: Array) -> Array:
    """Hairer's continuous extension from its five vectors ``(5, d)`` at ``theta`` in [0, 1]."""
    r1, r2, r3, r4, r5 = coefficients
    return r1 + theta * (r2 + (1 - theta) * (r3 + theta * (r4 + (1 - theta) * r5)))


def integrate_adaptive(evaluate: Callable[[Array, PyTree], PyTree], rhs: Callable[[PyTree], PyTree], y0: PyTree,
                       duration: Array, steps: int, tolerance: Control,
                       project: Callable[[Array, PyTree], PyTree] | None = None,
                       stage_ok: Callable[[PyTree, PyTree], Array] | None = None
                       ) -> tuple[Array, PyTree, PyTree, Array, Stats]:
    """Integrate ``dy/dt = rhs(evaluate(t, y))`` from ``y0`` over ``[0, duration]`` to ``tolerance``.

    Returns ``(times, states, outs, ok, stats)``: the first four as
    :func:`rolljax._integrator.fixed_step.integrate` (``n = steps + 1`` samples at ``duration * i / steps``;
    ``ok[i]`` whether every stage of the steps that reach sample ``i + 1`` passed ``stage_ok``),
    and :class:`Stats`, per sample: the accepted and rejected steps taken to reach it (the step
    that covers it included; 0 at the start) and the sum of the local error estimates
    ``max_i |y5_i - y4_i|`` of the accepted steps so far, in the state's units (``inf`` where the
    sample was not reached).
    """
    evaluate = jax.checkpoint(evaluate)  # reverse mode: recompute the stages instead of storing them
    flat = _Flat(y0)
    dtype = flat.dtype
    span = jnp.asarray(duration, dtype)
    rtol, atol, max_steps = tolerance.rtol.astype(dtype), tolerance.atol.astype(dtype), tolerance.max_steps
    nodes = jnp.asarray(_NODES, dtype)
    a = np.zeros((7, 7))
    for i, row in enumerate(_A):
        a[i, : len(row)] = row
    stage_matrix = jnp.asarray(a, dtype)
    b5 = jnp.asarray(_A[6] + (0.0,), dtype)
    error_weights = b5 - jnp.asarray(_B4, dtype)
    dense_weights = jnp.asarray(_DENSE, dtype)
    eps = _checks.machine_eps(dtype)
    x0 = flat.ravel(y0)
    d = x0.shape[0]

    def rates(tau: Array, x: PyTree) -> tuple[PyTree, Array]:
        out = evaluate(span * tau, x)
        return out, span * flat.ravel(rhs(out))

    def check(first: PyTree, out: PyTree) -> Array:
        return jnp.ones((), bool) if stage_ok is None else jnp.asarray(stage_ok(first, out), bool)

    def put_back(tau: Array, x: Array) -> Array:
        return flat.ravel(project(span * tau, flat.unravel(x))) if project is not None else x

    # Hairer's starting step: the rates at y0 and at an explicit Euler probe, in one traced loop
    scale0 = jax.lax.stop_gradient(atol + rtol * jnp.abs(x0))
    blank = _tree.tree_map(lambda s: jnp.zeros(s.shape, s.dtype), jax.eval_shape(lambda: rates(nodes[0], y0)[0]))

    def probe(i: Array, carry: tuple) -> tuple:
        k0, out0, h0, _ = carry
        tau = jnp.where(i == 0, 0.0, h0).astype(dtype)
        out, k = rates(tau, flat.unravel(x0 + tau * k0))
        d0, d1 = _rms(x0 / scale0), _rms(jax.lax.stop_gradient(k) / scale0)
        guess = jnp.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / jnp.where(d1 > 0, d1, 1.0))
        guess = jnp.minimum(guess, 1.0).astype(dtype)
        first = i == 0
        keep = lambda new, old: _tree.tree_map(lambda u, v: jnp.where(first, u, v), new, old)  # noqa: E731
        return keep(k, k0), keep(out, out0), jnp.where(first, guess, h0), k

    k0, out0, h0, k_probe = jax.lax.fori_loop(0, 2, probe, (jnp.zeros_like(x0), blank, jnp.zeros((), dtype),
                                                            jnp.zeros_like(x0)))
    d1 = _rms(jax.lax.stop_gradient(k0) / scale0)
    d2 = _rms(jax.lax.stop_gradient(k_probe - k0) / scale0) / h0
    big = jnp.maximum(d1, d2)
    h1 = jnp.where(big <= 1e-15, jnp.maximum(1e-6, h0 * 1e-3), (0.01 / jnp.where(big > 0, big, 1.0)) ** 0.2)
    h_start = jax.lax.stop_gradient(jnp.minimum(jnp.minimum(100 * h0, h1), 1.0))

    taus = jnp.arange(steps + 1, dtype=dtype) / steps
    samples = taus[1:]

    def attempt(carry: tuple) -> tuple:
        tau, x, h, k1, first, err_old, rejected_last, n_acc, n_rej, err_sum, ok_all, stalled, dense = carry
        h = jnp.where(tau + 1.01 * h >= 1.0, 1.0 - tau, h)  # the last step ends at the end
        last = h >= 1.0 - tau

        def stage(i: Array, inner: tuple) -> tuple:
            ks, _, x_stage, ok = inner
            x_i = x + h * (stage_matrix[i] @ ks)
            if project is not None:  # the last stage is the new state: put it back first
                x_i = jax.lax.cond(i == 6, lambda z: put_back(tau + h, z), lambda z: z, x_i)
            out, k = rates(tau + nodes[i] * h, flat.unravel(x_i))
            return ks.at[i].set(k), out, x_i, ok & check(first, out)

        ks = jnp.zeros((7, d), dtype).at[0].set(k1)
        ks, out7, x_new, ok = jax.lax.fori_loop(1, 7, stage, (ks, first, x, jnp.ones((), bool)))
        local = h * (error_weights @ ks)
        x5 = x + h * (b5 @ ks)
        scale = atol + rtol * jnp.maximum(jnp.abs(x), jnp.abs(x5))
        err = jax.lax.stop_gradient(_rms(local / scale))
        finite = jnp.isfinite(err)
        # a stage that failed stage_ok (a chart's normal turned over, a pole) is retried with a quarter of the
        # step down to 1e-3 of the interval, then accepted and flagged; after a flag, only the error decides
        retry = ~ok & ok_all & (h > _RETRY_BELOW)
        accept = finite & (err <= 1.0) & ~retry
        # the PI controller (Hairer's DOPRI5), as a factor on h
        base = jnp.where(finite, err, 1.0) ** _EXPONENT
        grow = base / err_old**_BETA / _SAFETY
        factor_ok = 1.0 / jnp.clip(grow, 1.0 / _GROW, 1.0 / _SHRINK)
        factor_ok = jnp.where(rejected_last, jnp.minimum(factor_ok, 1.0), factor_ok)
        factor_bad = jnp.where(finite, 1.0 / jnp.minimum(1.0 / _SHRINK, base / _SAFETY), _SHRINK)
        factor_bad = jnp.where(retry, jnp.minimum(factor_bad, 0.25), factor_bad)
        h_next = jax.lax.stop_gradient(h * jnp.where(accept, factor_ok, factor_bad))
        tau_new = jnp.where(accept, jnp.where(last, 1.0, tau + h), tau).astype(dtype)
        pick = lambda new, old: _tree.tree_map(lambda u, v: jnp.where(accept, u, v), new, old)  # noqa: E731
        x_next, k_next, first_next = pick((x_new, ks[6], out7), (x, k1, first))
        n_acc = n_acc + accept
        n_rej = n_rej + ~accept
        err_sum = err_sum + jnp.where(accept, jnp.max(jnp.abs(local)), 0.0)
        ok_all = ok_all & jnp.where(accept, ok, True)
        stalled = stalled | (~accept & (h_next < 10 * eps))
        # dense output: the samples in (tau, tau + h] of an accepted step, from its continuous extension
        covered = accept & (samples > tau) & (samples <= tau_new)
        dx = x_new - x
        coefficients = jnp.stack([x, dx, h * k1 - dx, dx - h * ks[6] - (h * k1 - dx), h * (dense_weights @ ks)])
        theta = jnp.where(covered, (samples - tau) / jnp.where(h > 0, h, 1.0), 0.0)
        values = jax.vmap(_dense, (None, 0))(coefficients, theta), n_acc, n_rej, err_sum, ok_all
        dense = _tree.tree_map(lambda new, old: jnp.where(covered.reshape(covered.shape + (1,) * (old.ndim - 1)),
                                                          new, old), values, dense)
        err_old = jnp.where(accept, jnp.maximum(err, 1e-4), err_old)
        return (tau_new, x_next, h_next, k_next, first_next, err_old, ~accept, n_acc, n_rej, err_sum, ok_all, stalled,
                dense)

    def running(carry: tuple) -> Array:
        tau, *_, n_acc, n_rej, _, _, stalled, _ = carry
        return (tau < 1.0) & ~stalled & (n_acc + n_rej < max_steps)

    def one(carry: tuple, _: None) -> tuple[tuple, None]:
        live = running(carry)

        def run(c: tuple) -> tuple:  # under vmap, a member that has finished keeps its carry
            return _tree.tree_map(lambda u, v: jnp.where(live, u, v), attempt(c), c)

        return jax.lax.cond(_any_member(live), run, lambda c: c, carry), None

    def chunk(carry: tuple, _: None) -> tuple[tuple, None]:
        return jax.lax.cond(_any_member(running(carry)), lambda c: jax.lax.scan(one, c, None, size)[0],
                            lambda c: c, carry), None

    # the attempts in chunks of about sqrt(max_steps): a chunk, and an attempt in it, runs while any member does
    size = max(1, math.isqrt(max_steps - 1) + 1)
    chunks = -(-max_steps // size)
    zero_int = jnp.zeros((), jnp.int32)
    n = steps
    dense0 = (jnp.full((n, d), jnp.nan, dtype), jnp.zeros((n,), jnp.int32), jnp.zeros((n,), jnp.int32),
              jnp.full((n,), jnp.inf, dtype), jnp.ones((n,), bool))
    carry0 = (jnp.zeros((), dtype), x0, h_start, k0, out0, jnp.asarray(1e-4, dtype), jnp.zeros((), bool), zero_int,
              zero_int, jnp.zeros((), dtype), jnp.ones((), bool), jnp.zeros((), bool), dense0)
    final, _ = jax.lax.scan(chunk, carry0, None, chunks)
    xs, accs, rejs, errs, oks = final[-1]
    reached = jnp.isfinite(errs)

    if project is not None:
        xs = jax.vmap(put_back)(samples, xs)
    xs = jnp.concatenate([x0[None], xs])
    times = span * taus
    states = jax.vmap(flat.unravel)(xs)
    outs = jax.vmap(evaluate)(times, states)
    start = jnp.ones((1,), bool)
    ok = jnp.concatenate([oks, start])
    total_acc, total_rej = final[7], final[8]
    accepted = jnp.concatenate([zero_int[None], jnp.where(reached, accs, total_acc)])
    rejected = jnp.concatenate([zero_int[None], jnp.where(reached, rejs, total_rej)])
    error = jnp.concatenate([jnp.zeros((1,), dtype), errs])
    return times, states, outs, ok, Stats(accepted, rejected, error)


def raise_if_unfinished(time: Array, error: Array | np.ndarray | None, accepted: Array | None, rejected: Array | None,
                        max_steps: int) -> None:
    """Eager: raise when a tolerance-controlled integration stopped before its end (``error`` inf)."""
    if error is None or not _checks.is_concrete(error):
        return
    error = np.asarray(error)
    if np.all(np.isfinite(error)):
        return
    i = int(np.argmax(~np.isfinite(error)))
    attempts = int(np.asarray(accepted)[-1]) + int(np.asarray(rejected)[-1])
    where = f"the integration to the tolerance stopped before sample {i} (t = {float(np.asarray(time)[i])!r})"
    if attempts >= max_steps:
        raise ValueError(f"{where}: it used all max_steps={max_steps} attempts ({int(np.asarray(accepted)[-1])} "
                         "accepted). Raise `max_steps`, or loosen `rtol`/`atol`.")
    raise ValueError(f"{where}: the step size fell below 10 eps of the interval, after {attempts} attempts. The "
                     "rates are not finite there (a singular relative curvature, a chart's pole, a non-finite "
                     "input), or the problem is too stiff for an explicit method at this tolerance.")
