r"""A Taylor-mode automatic differentiation engine for ODE solutions and functions of them.

``ode_series(fn, t0, y0, n1)`` returns the normalized Taylor coefficients
``c_k = d^k/dt^k / k!`` at ``t0``, ``k = 0 .. n1 - 1``, of the solution of
``y' = rate(t, y)`` with ``y(t0) = y0`` and of the outputs of ``fn(t, y) -> (rate, outputs)``
along it, in one traced loop whose compile time does not depend on ``n1``.  It is the
engine behind :func:`rolljax.motion_derivatives` (``method="taylor"``); the module
:mod:`rolljax._taylor` documents what it supports and why it is not
``jax.experimental.jet``.
"""

from __future__ import annotations

import collections
import functools
import math
import operator
from typing import Any, Callable, NamedTuple, Sequence

import jax
import jax.extend.core as jcore
import jax.numpy as jnp
import numpy as np
from jax import lax

from ._chunked import chunked

Array = jax.Array

# ----------------------------------------------------------------------------------------------
# Taylor mode: the engine
#
# Normalized coefficients throughout: a series is c_0, c_1, ..., with c_k = f^(k)(0) / k!.
#
# The function fn(t, y) -> (rate, outputs) is traced once to a jaxpr and flattened (nested jit,
# custom_jvp/vjp and cond inlined; composites such as tan, atan2 or integer powers rewritten into
# simpler operations: _Plan).  Then:
#
# 1. A primal pass evaluates every operation at (t0, y0): the coefficients 0.
# 2. One fori_loop over k = 1 .. n fills coefficient k of every value (_Sweep).  Each nonlinear
#    rule reads  out_k = (inputs' coefficients k) x (primal values) + (a "middle" sum over the
#    coefficients 1 .. k-1 only), e.g. for a product  (xy)_k = x_0 y_k + x_k y_0 + sum_j x_j y_{k-j}
#    and for a quotient  v = a / b:  v_k = (a_k - b_k v_0 - sum_j b_j v_{k-j}) / b_0.  The middle
#    sums of all operations depend on earlier coefficients alone, so they are computed together,
#    in one fused pass at the start of the iteration (_Pairs, _middle_sums); what remains is
#    elementwise.  The state's next coefficient, y_{k+1} = rate_k / (k + 1), is known at the end
#    of the iteration: the "one pass per coefficient" recursion, for the state and the pose at once.
# 3. Under vmap, the loop runs on chunks of states whose coefficient history fits in cache
#    (rolljax._chunked): for 10,000 states at order 10 the history is ~0.5 GB, and every
#    iteration streamed it from memory (measured 2x the time of chunks of ~4 MB).
#
# Why not jax.experimental.jet: its rules unroll every product into O(order^2) scalar operations.
# Measured on 2 cores for sphere_on_torus: jet of the kinematics compiles in 4 s at order 1 and
# 131 s at order 5, and jet of the torus curve's normal alone takes 16 s at order 12.  A first
# version of this engine, with one vectorized rule per primitive and one while loop per
# recurrence, compiled to ~350 XLA kernels and 28 while loops (4.4 s); this one, ~3 s at any order.
# ----------------------------------------------------------------------------------------------


class _Lit(NamedTuple):
    """A constant operand: a literal or a value closed over by the traced function."""

    value: Any


class _Op:
    """One flattened operation.  ``ins`` are var ids (int) or :class:`_Lit`; ``outs`` var ids."""

    __slots__ = ("kind", "prim", "params", "ins", "in_avals", "outs", "out_avals", "extra", "slots")

    def __init__(self, kind, prim, params, ins, in_avals, outs, out_avals, extra=None):
        self.kind, self.prim, self.params = kind, prim, params
        self.ins, self.in_avals, self.outs, self.out_avals = list(ins), list(in_avals), list(outs), list(out_avals)
        self.extra = extra
        self.slots: list[Any] = []  # per middle sum: (start, size) in the mids vector, or None


def _is_float(aval: Any) -> bool:
    return jnp.issubdtype(aval.dtype, jnp.inexact)


def _unsupported(name: str) -> NotImplementedError:
    return NotImplementedError(
        f"method='taylor' has no Taylor rule for the JAX primitive `{name}`, which a function on the "
        "derivative path uses (a surface, path, curve or sigma; loops, sorting, max/min reductions and "
        "linear algebra are not supported). Pass method='jacfwd' (nested jax.jacfwd, slower to compile) "
        "or write that function with elementwise operations."
    )


def _bind(prim: Any, params: dict, args: Sequence[Any]) -> list[Any]:
    out = prim.bind(*args, **prim.get_bind_params(params))
    return list(out) if prim.multiple_results else [out]


_LINEAR = frozenset({
    "neg", "add", "sub", "add_any", "slice", "squeeze", "reshape", "broadcast_in_dim", "transpose",
    "reduce_sum", "concatenate", "stack", "split", "pad", "select_n", "gather", "dynamic_slice",
    "dynamic_update_slice", "rev", "copy", "copy_p", "convert_element_type", "cumsum", "reduce_precision",
    "real", "imag", "conj", "complex", "scatter-add", "scatter_add",
})
_COMPARISONS = frozenset({"eq", "ne", "lt", "le", "gt", "ge"})
_ZERO_DERIVATIVE = frozenset({"sign", "floor", "ceil", "round", "stop_gradient"})
_INLINE = {"jit": "jaxpr", "pjit": "jaxpr", "closed_call": "call_jaxpr", "core_call": "call_jaxpr",
           "remat2": "jaxpr", "checkpoint": "jaxpr", "custom_jvp_call": "call_jaxpr",
           "custom_vjp_call": "call_jaxpr"}
_SQRT_PI = math.sqrt(math.pi)
_POWERS = {"sqrt": 0.5, "rsqrt": -0.5, "cbrt": 1.0 / 3.0}
# d/du of functions expanded as v' = c(u) u'
_DERIVATIVES: dict[str, Callable[[Array], Array]] = {
    "expm1": jnp.exp,
    "log1p": lambda x: 1.0 / (1.0 + x),
    "atan": lambda x: 1.0 / (1.0 + x * x),
    "asin": lambda x: 1.0 / jnp.sqrt(1.0 - x * x),
    "acos": lambda x: -1.0 / jnp.sqrt(1.0 - x * x),
    "asinh": lambda x: 1.0 / jnp.sqrt(x * x + 1.0),
    "acosh": lambda x: 1.0 / jnp.sqrt(x * x - 1.0),
    "atanh": lambda x: 1.0 / (1.0 - x * x),
    "erf": lambda x: (2.0 / _SQRT_PI) * jnp.exp(-x * x),
    "erfc": lambda x: (-2.0 / _SQRT_PI) * jnp.exp(-x * x),
    # even derivatives written with exp(-|x|): no overflow for large |x| (the value is the primitive's)
    "tanh": lambda x: (lambda e: 4.0 * e / ((1.0 + e) * (1.0 + e)))(jnp.exp(-2.0 * jnp.abs(x))),
    "logistic": lambda x: (lambda e: e / ((1.0 + e) * (1.0 + e)))(jnp.exp(-jnp.abs(x))),
}


def _integer_power(x: Array, m: int) -> Array:
    result, base, e = None, x, abs(m)
    while e:  # binary powering: products only (m is static)
        if e & 1:
            result = base if result is None else result * base
        e >>= 1
        if e:
            base = base * base
    return 1.0 / result if m < 0 else result


def _integer_exponent(value: Any) -> int | None:
    """``m`` if ``value`` holds one integer ``m`` with ``|m| <= 64`` (in every entry), else None."""
    v = np.asarray(value)
    if v.size == 0 or not np.issubdtype(v.dtype, np.number) or np.iscomplexobj(v):
        return None
    first = v.reshape(-1)[0]
    if not np.all(v == first) or not np.isfinite(first) or float(first) != round(float(first)) or abs(first) > 64:
        return None
    return int(round(float(first)))


_COMPOSITES: dict[str, Callable[..., Array]] = {
    "square": lambda x: x * x,
    "tan": lambda x: jnp.sin(x) / jnp.cos(x),
    "exp2": lambda x: jnp.exp(x * math.log(2.0)),
}


class _Plan:
    """The flattened operations of one traced function, and which values carry a series."""

    def __init__(self) -> None:
        self.ops: list[_Op] = []
        self.avals: dict[int, Any] = {}
        self.series: set[int] = set()
        self.sincos: dict[tuple, list[int]] = {}
        # Values (booleans, indices) that depend on a comparison of series values: the compared
        # pairs ``(a, b, aval)``.  A select on such a value switches exactly at t = 0 if a pair
        # ties there (see _Sweep._select).
        self.ties: dict[int, list[tuple[Any, Any, Any]]] = {}

    def new(self, aval: Any, series: bool) -> int:
        i = len(self.avals)
        self.avals[i] = aval
        if series:
            self.series.add(i)
        return i

    def is_series(self, ref: Any) -> bool:
        return not isinstance(ref, _Lit) and ref in self.series

    def add(self, kind, prim, params, ins, in_avals, out_avals, series=True, extra=None) -> list[int]:
        outs = [self.new(a, series and _is_float(a)) for a in out_avals]
        self.ops.append(_Op(kind, prim, params, ins, in_avals, outs, out_avals, extra))
        if kind == "const":  # a value computed from compared series values inherits their pairs
            inherited = [pair for r in ins if not isinstance(r, _Lit) for pair in self.ties.get(r, [])]
            if prim.name in _COMPARISONS and any(self.is_series(r) for r in ins):
                inherited.append((ins[0], ins[1], max(in_avals, key=lambda a: len(a.shape))))
            key = lambda r: r if isinstance(r, int) else id(r)  # noqa: E731
            unique = list({(key(a), key(b)): (a, b, aval) for a, b, aval in inherited}.values())
            if unique:  # (each comparison once: a boolean graph that re-joins would double them)
                self.ties.update((o, unique) for o in outs)
        return outs

    def inline(self, jaxpr: Any, consts: Sequence[Any], ins: Sequence[Any]) -> list[Any]:
        env: dict[Any, Any] = {}
        env.update((v, _Lit(c)) for v, c in zip(jaxpr.constvars, consts))
        env.update(zip(jaxpr.invars, ins))

        def read(v: Any) -> Any:
            return _Lit(v.val) if isinstance(v, jcore.Literal) else env[v]

        for eqn in jaxpr.eqns:
            outs = self.emit(eqn.primitive, eqn.params, [read(v) for v in eqn.invars],
                             [v.aval for v in eqn.invars], [v.aval for v in eqn.outvars])
            for v, r in zip(eqn.outvars, outs):
                if not isinstance(v, jcore.DropVar):
                    env[v] = r
        return [read(v) for v in jaxpr.outvars]

    def inline_fn(self, fn: Callable, ins: Sequence[Any], in_avals: Sequence[Any]) -> list[Any]:
        closed = jax.make_jaxpr(fn)(*[jax.ShapeDtypeStruct(a.shape, a.dtype) for a in in_avals])
        return self.inline(closed.jaxpr, closed.consts, ins)

    def emit(self, prim: Any, params: dict, ins: list, in_avals: list, out_avals: list) -> list[Any]:
        name = prim.name
        series = [self.is_series(r) for r in ins]
        if any(series) and any(jnp.issubdtype(a.dtype, jnp.complexfloating) for a in [*in_avals, *out_avals]):
            raise NotImplementedError(
                f"method='taylor' does not expand complex values (the JAX primitive `{name}` makes or takes one on "
                "the derivative path). Write the function with real arithmetic, or pass method='jacfwd'."
            )
        if not any(series) or not any(_is_float(a) for a in out_avals) or name in _ZERO_DERIVATIVE:
            return self.add("const", prim, params, ins, in_avals, out_avals, series=False)
        if name in _INLINE:
            sub = params[_INLINE[name]]
            if isinstance(sub, jcore.ClosedJaxpr):
                return self.inline(sub.jaxpr, sub.consts, ins)
            return self.inline(sub, (), ins)
        if name == "cond":  # every branch, then the taken one selected (the index has no series)
            outs = [self.inline(b.jaxpr, b.consts, ins[1:]) for b in params["branches"]]
            return [self.inline_fn(lambda i, *xs: lax.select_n(i, *xs), [ins[0], *values],
                                   [in_avals[0]] + [a] * len(values))[0]
                    for a, values in zip(out_avals, zip(*outs))]
        if name == "select_n" and not isinstance(ins[0], _Lit) and ins[0] in self.ties:
            return self.add("select", prim, params, ins, in_avals, out_avals, extra=self.ties[ins[0]])
        if name in _LINEAR:
            return self.add("linear", prim, params, ins, in_avals, out_avals)
        if name in ("mul", "dot_general"):
            kind = ("mul" if name == "mul" else "dot") if all(series) else "scale"
            return self.add(kind, prim, params, ins, in_avals, out_avals)
        if name == "div":
            return self.add("div" if series[1] else "scale", prim, params, ins, in_avals, out_avals)
        if name in ("exp", "log", "abs", "max", "min", "clamp", "rem"):
            kind = {"max": "maxmin", "min": "maxmin"}.get(name, name)
            return self.add(kind, prim, params, ins, in_avals, out_avals)
        if name in ("sin", "cos", "sinh", "cosh"):
            hyperbolic = name in ("sinh", "cosh")
            key = (hyperbolic, ins[0])
            if key not in self.sincos:  # the jvp of sin(x) needs cos(x): one recurrence for both
                self.sincos[key] = self.add("sincos", prim, params, ins, in_avals, out_avals * 2,
                                            extra=hyperbolic)
            return [self.sincos[key][name in ("cos", "cosh")]]
        if name == "pow" and isinstance(ins[1], _Lit):
            m = _integer_exponent(ins[1].value)
            if m is not None:  # y ** 2.0: products, finite at y = 0 (the general rule divides by y)
                return self.inline_fn(lambda x: _integer_power(x, m), ins[:1], in_avals[:1])
        if name in _POWERS or (name == "pow" and not series[1]):
            p = _Lit(_POWERS[name]) if name in _POWERS else ins[1]
            return self.add("pow", prim, params, ins, in_avals, out_avals, extra=p)
        if name == "pow":
            return self.inline_fn(lambda a, b: jnp.exp(b * jnp.log(a)), ins, in_avals)
        if name == "integer_pow":
            m = params["y"]
            if m == 0:
                return self.add("const", prim, params, ins, in_avals, out_avals, series=False)
            return self.inline_fn(lambda x: _integer_power(x, m), ins, in_avals)
        if name in _COMPOSITES:
            return self.inline_fn(_COMPOSITES[name], ins, in_avals)
        if name in _DERIVATIVES:
            (c,) = self.inline_fn(_DERIVATIVES[name], ins, in_avals)
            return self.add("deriv", prim, params, [ins[0], c], [in_avals[0], out_avals[0]], out_avals)
        if name == "atan2":
            def quotients(y, x):
                q = x * x + y * y
                return x / q, y / q

            c1, c2 = self.inline_fn(quotients, ins, in_avals)
            return self.add("atan2", prim, params, [*ins, c1, c2], [*in_avals, out_avals[0], out_avals[0]],
                            out_avals)
        raise _unsupported(name)

    def prune(self, needed: Sequence[Any]) -> None:
        live = {r for r in needed if not isinstance(r, _Lit)}
        kept = []
        for op in reversed(self.ops):
            if any(o in live for o in op.outs):
                kept.append(op)
                live.update(r for r in op.ins if not isinstance(r, _Lit))
                if op.kind == "pow" and not isinstance(op.extra, _Lit):
                    live.add(op.extra)
                if op.kind == "select":
                    live.update(r for a, b, _ in op.extra for r in (a, b) if not isinstance(r, _Lit))
        self.ops = kept[::-1]


def _pairs(op: _Op) -> list[tuple[Any, Any, bool]]:
    """The middle sums a rule needs: ``sum_{j=1}^{k-1} w_j a_j b_{k-j}`` with ``w_j = j`` if weighted."""
    ins, outs = op.ins, op.outs
    return {
        "mul": lambda: [(ins[0], ins[1], False)],
        "div": lambda: [(ins[1], outs[0], False)],
        "exp": lambda: [(ins[0], outs[0], True)],
        "log": lambda: [(outs[0], ins[0], True)],
        "sincos": lambda: [(ins[0], outs[1], True), (ins[0], outs[0], True)],
        "pow": lambda: [(ins[0], outs[0], True), (ins[0], outs[0], False)],
        "deriv": lambda: [(ins[0], ins[1], True)],
        "atan2": lambda: [(ins[0], ins[2], True), (ins[1], ins[3], True)],
    }.get(op.kind, lambda: [])()


def _size(aval: Any) -> int:
    return int(np.prod(aval.shape, dtype=np.int64))


class _Layout:
    """Columns of the history buffer and index arrays of the batched middle sums."""

    def __init__(self, plan: _Plan) -> None:
        self.columns: dict[int, int] = {}
        width = 0
        left, right, weighted = [], [], []
        for op in plan.ops:
            if op.kind in ("const", "linear", "scale"):
                continue
            history = op.kind in ("dot", "abs", "maxmin", "clamp")  # rules that read past coefficients
            needs = [r for pair in _pairs(op) for r in pair[:2]] + (op.ins if history else [])
            for r in needs:
                if plan.is_series(r) and r not in self.columns:
                    self.columns[r] = width
                    width += _size(plan.avals[r])
            for a, b, w in _pairs(op):
                if not (plan.is_series(a) and plan.is_series(b)):
                    op.slots.append(None)  # a constant has no coefficients >= 1: the sum is 0
                    continue
                shape = op.out_avals[0].shape
                start = sum(len(x) for x in left)
                left.append(self._indices(plan, a, shape))
                right.append(self._indices(plan, b, shape))
                weighted.append(np.full(_size(op.out_avals[0]), w))
                op.slots.append((start, _size(op.out_avals[0])))
        self.width = width
        cat = lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.zeros((0,), dt)  # noqa: E731
        self.left, self.right, self.weighted = cat(left, np.int32), cat(right, np.int32), cat(weighted, bool)
        self.order = sorted(self.columns, key=self.columns.get)

    def _indices(self, plan: _Plan, ref: int, shape: tuple) -> np.ndarray:
        aval = plan.avals[ref]
        cols = self.columns[ref] + np.arange(_size(aval)).reshape(aval.shape)
        return np.broadcast_to(cols, shape).reshape(-1)  # a rank-0 operand meets an array


def _shift_rows(r: Array, k: Array) -> Array:
    """``out[j] = r[k - j]`` for ``j <= k``, else 0 (rows on axis 0, ``k`` traced)."""
    padded = lax.concatenate([lax.rev(r, (0,)), jnp.zeros(r.shape, r.dtype)], 0)
    return lax.dynamic_slice(padded, (r.shape[0] - 1 - k,) + (0,) * (r.ndim - 1), r.shape)


class _Pairs(NamedTuple):
    """The operands of all middle sums, by coefficient: row ``j`` holds ``w_j a_j`` and ``b_j``."""

    left: Array  # (n1, M)
    right: Array  # (n1, M)


def _pairs_init(layout: _Layout, row: Array, n1: int) -> _Pairs:
    m = layout.left.shape[0]
    pairs = _Pairs(jnp.zeros((n1, m), row.dtype), jnp.zeros((n1, m), row.dtype))
    return _pairs_write(layout, pairs, row, jnp.zeros((), jnp.int32))


def _pairs_write(layout: _Layout, pairs: _Pairs, row: Array, k: Array) -> _Pairs:
    """Store coefficient ``k`` (``row``: the history values of one sweep)."""
    a = jnp.take(row, layout.left)
    a = jnp.where(layout.weighted, k.astype(row.dtype) * a, a)
    left = lax.dynamic_update_index_in_dim(pairs.left, a, k, 0)
    right = lax.dynamic_update_index_in_dim(pairs.right, jnp.take(row, layout.right), k, 0)
    return _Pairs(left, right)


def _middle_sums(pairs: _Pairs, k: Array) -> Array:
    """All ``sum_{j=1}^{k-1} w_j a_j b_{k-j}`` at once, from coefficients ``0 .. k-1``.

    A ``switch`` on ``k`` (never batched) between the sums for each ``k`` written out with
    static rows: one fused pass that reads the ``2 (k - 1)`` rows it needs.  (A loop over the
    terms, which re-reads and re-writes the accumulator for each, measured ~13% slower overall at
    order 10 for 10,000 states; a masked sum over all rows reads them all, and was slower still.)
    Reverse-differentiable, as a ``switch`` with an unbatched index is.
    """
    n1 = pairs.left.shape[0]

    def branch(k: int) -> Callable[[_Pairs], Array]:
        def total(pairs: _Pairs) -> Array:
            terms = [pairs.left[j] * pairs.right[k - j] for j in range(1, k)]
            return functools.reduce(operator.add, terms) if terms else jnp.zeros_like(pairs.left[0])

        return total

    return lax.switch(k, [branch(k) for k in range(n1)], pairs)


class _Sweep:
    """Coefficient ``k >= 1`` of every value, given the primal values and the middle sums."""

    def __init__(self, plan: _Plan, layout: _Layout, primal: dict, reciprocal: dict, history: Array | None,
                 mids: Array | None, k: Array, known: dict | None = None, n1: int | None = None):
        self.plan, self.layout, self.primal, self.history, self.mids = plan, layout, primal, history, mids
        self.reciprocal = reciprocal
        self.k = k
        self.n1 = history.shape[0] if history is not None else n1
        dtype = history.dtype if history is not None else next(iter(primal.values())).dtype
        self.inv_k = 1.0 / jnp.asarray(k).astype(dtype)
        self.cur: dict[int, Array] = {}
        # The unrolled sweep (static k): ``known[r]`` is the list of coefficients 0 .. k-1 of r.
        self.known = known

    def _mid_unrolled(self, op: _Op, i: int) -> Array:
        a, b, weighted = _pairs(op)[i]
        aval, k = op.out_avals[0], self.k
        if not (self.plan.is_series(a) and self.plan.is_series(b)) or k < 2:
            return jnp.zeros(aval.shape, aval.dtype)
        terms = [(float(j) if weighted else 1.0) * _to(self.known[a][j], aval) * _to(self.known[b][k - j], aval)
                 for j in range(1, k)]
        return functools.reduce(operator.add, terms)

    def p(self, ref: Any, aval: Any = None) -> Array:  # primal value, broadcast to `aval`
        x = ref.value if isinstance(ref, _Lit) else self.primal[ref]
        return x if aval is None else _to(x, aval)

    def c(self, ref: Any, aval: Any) -> Array:  # coefficient k, 0 for a constant
        if self.plan.is_series(ref):
            return _to(self.cur[ref], aval)
        return jnp.zeros(aval.shape, aval.dtype)

    def mid(self, op: _Op, i: int) -> Array:
        if self.known is not None:  # the unrolled sweep: k is static, the sum is written out
            return self._mid_unrolled(op, i)
        slot, aval = op.slots[i], op.out_avals[0]
        if slot is None:
            return jnp.zeros(aval.shape, aval.dtype)
        return lax.slice_in_dim(self.mids, slot[0], slot[0] + slot[1]).reshape(aval.shape).astype(aval.dtype)

    def run(self, op: _Op) -> list[Array]:
        return getattr(self, "_" + op.kind)(op)

    def _linear(self, op):
        args = [self.cur[r] if self.plan.is_series(r) else (jnp.zeros(a.shape, a.dtype) if _is_float(a) else self.p(r))
                for r, a in zip(op.ins, op.in_avals)]
        return _bind(op.prim, op.params, args)

    def _scale(self, op):
        return _bind(op.prim, op.params, [self.cur[r] if self.plan.is_series(r) else self.p(r) for r in op.ins])

    def _mul(self, op):
        x, y, o = op.ins[0], op.ins[1], op.out_avals[0]
        return [self.p(x, o) * self.c(y, o) + self.c(x, o) * self.p(y, o) + self.mid(op, 0)]

    def _dot(self, op):
        (x, y), o = op.ins, op.out_avals[0]
        bind = lambda a, b: _bind(op.prim, op.params, [a, b])[0]  # noqa: E731
        n1 = self.n1
        past = self.past
        terms = jax.vmap(bind)(past(x), _shift_rows(past(y), self.k))
        j = np.arange(n1).reshape((n1,) + (1,) * len(o.shape))
        inside = (j >= 1) & (j <= self.k - 1)
        middle = jnp.sum(jnp.where(inside, terms, jnp.zeros((), terms.dtype)), axis=0)
        return [bind(self.p(x), self.cur[y]) + bind(self.cur[x], self.p(y)) + middle]

    def _div(self, op):
        (a, b), o = op.ins, op.out_avals[0]
        v0 = self.primal[op.outs[0]]
        return [(self.c(a, o) - self.c(b, o) * v0 - self.mid(op, 0)) * self.inv(b, o)]

    def _exp(self, op):
        o = op.out_avals[0]
        return [self.c(op.ins[0], o) * self.primal[op.outs[0]] + self.mid(op, 0) * self._inv_k(o)]

    def _log(self, op):
        o = op.out_avals[0]
        return [(self.c(op.ins[0], o) - self.mid(op, 0) * self._inv_k(o)) * self.inv(op.ins[0], o)]

    def _sincos(self, op):
        o, u = op.out_avals[0], op.ins[0]
        s0, c0 = self.primal[op.outs[0]], self.primal[op.outs[1]]
        uk, inv_k = self.c(u, o), self._inv_k(o)
        sign = 1.0 if op.extra else -1.0
        return [uk * c0 + self.mid(op, 0) * inv_k, sign * (uk * s0 + self.mid(op, 1) * inv_k)]

    def _pow(self, op):
        o, u = op.out_avals[0], op.ins[0]
        p, inv_k = self.p(op.extra, o), self._inv_k(o)
        v0 = self.primal[op.outs[0]]
        return [(p * self.c(u, o) * v0 + ((p + 1.0) * self.mid(op, 0) * inv_k - self.mid(op, 1))) * self.inv(u, o)]

    def _deriv(self, op):
        o = op.out_avals[0]
        return [self.c(op.ins[0], o) * self.p(op.ins[1], o) + self.mid(op, 0) * self._inv_k(o)]

    def _atan2(self, op):
        (y, x, c1, c2), o = op.ins, op.out_avals[0]
        return [self.c(y, o) * self.p(c1, o) - self.c(x, o) * self.p(c2, o)
                + (self.mid(op, 0) - self.mid(op, 1)) * self._inv_k(o)]

    # abs, max, min and clamp follow the branch that holds for small t > 0: decided by the sign of the
    # first nonzero coefficient of the argument (of the difference, for max/min/clamp), not only by
    # the value at 0.  So at a tie or a zero, smooth functions written with them (hypot, logaddexp,
    # softplus) expand correctly, and kinks get their one-sided (t -> 0+) expansion.

    def past(self, r: int) -> Array:
        """Coefficients ``0 .. n1 - 1`` of a history value; rows ``k`` and later are still 0."""
        if self.known is not None:
            rows = self.known[r]
            aval = self.plan.avals[r]
            zeros = [jnp.zeros(aval.shape, aval.dtype)] * (self.n1 - len(rows))
            return jnp.stack([jnp.asarray(x, aval.dtype) for x in rows] + zeros)
        n1, start = self.history.shape[0], self.layout.columns[r]
        cols = lax.slice_in_dim(self.history, start, start + _size(self.plan.avals[r]), axis=1)
        return cols.reshape((n1,) + self.plan.avals[r].shape)

    def _series_so_far(self, ref: Any, aval: Any) -> Array:
        """``(n1 + 1, *shape)``: the known coefficients ``0 .. k - 1`` (zero rows after), then ``k``."""
        n1 = self.n1
        if self.plan.is_series(ref):
            r = self.past(ref)
            r = r.reshape((n1,) + (1,) * (len(aval.shape) - (r.ndim - 1)) + r.shape[1:])  # a scalar bound
            rows = jnp.broadcast_to(r, (n1,) + tuple(aval.shape)).astype(aval.dtype)
        else:
            rows = jnp.concatenate([self.p(ref, aval)[None], jnp.zeros((n1 - 1,) + tuple(aval.shape), aval.dtype)])
        return jnp.concatenate([rows, self.c(ref, aval)[None]])

    @staticmethod
    def _leading_sign(series: Array) -> Array:
        """Sign of the first nonzero row (0 where all rows are 0)."""
        first = jnp.argmax(series != 0, axis=0)
        return jnp.sign(jnp.take_along_axis(series, first[None], axis=0)[0])

    def _side(self, a: Any, b: Any, aval: Any) -> Array:  # sign of a - b for small t > 0
        return self._leading_sign(self._series_so_far(a, aval) - self._series_so_far(b, aval))

    def _abs(self, op):
        o, u = op.out_avals[0], op.ins[0]
        return [self._leading_sign(self._series_so_far(u, o)) * self.c(u, o)]

    def _maxmin(self, op):
        (x, y), o = op.ins, op.out_avals[0]
        side = self._side(x, y, o)
        first = side >= 0 if op.prim.name == "max" else side <= 0
        return [jnp.where(first, self.c(x, o), self.c(y, o))]

    def _clamp(self, op):
        (lo, x, hi), o = op.ins, op.out_avals[0]
        inner = jnp.where(self._side(x, hi, o) > 0, self.c(hi, o), self.c(x, o))
        return [jnp.where(self._side(x, lo, o) < 0, self.c(lo, o), inner)]

    # A select whose predicate compares series values (jnp.where(x == 0, ...), x > 1, ...) takes the
    # branch chosen at t = 0.  If the compared values tie at t = 0, that branch may hold at t = 0
    # alone, and where the branches' coefficients differ its expansion is then wrong (jnp.sinc(0)
    # expands its constant branch): those coefficients are NaN, so that an eager call raises.  (A
    # value compared with itself, the NaN test x != x, is no tie; nor is a tie whose branches agree.)
    def _select(self, op):
        (value,) = self._linear(op)
        o = op.out_avals[0]
        tie = jnp.zeros((), bool)
        for a, b, aval in op.extra:
            if a is not b:
                equal = self.p(a, aval) == self.p(b, aval)
                # elementwise when the comparison has the select's shape (jnp.where(x == 0, ...) on an
                # array); otherwise (a predicate reshaped or reduced on the way) any element's tie
                tie = tie | (equal if tuple(aval.shape) == tuple(o.shape) else jnp.any(equal))
        branches = [self.c(r, o) for r in op.ins[1:]]
        differ = functools.reduce(operator.or_, [x != branches[0] for x in branches[1:]], jnp.zeros(o.shape, bool))
        return [jnp.where(tie & differ, jnp.full(o.shape, jnp.nan, o.dtype), value)]

    def _rem(self, op):
        (x, y), o = op.ins, op.out_avals[0]
        xp, yp = self.p(x, o), self.p(y, o)
        quotient = jnp.round((xp - lax.rem(xp, yp)) / yp)  # locally constant
        return [self.c(x, o) - quotient * self.c(y, o)]

    def _inv_k(self, aval):
        return _to(self.inv_k, aval)

    def inv(self, ref, aval):  # 1 / primal, computed once outside the loop: divides break fusion
        return _to(self.reciprocal[ref], aval)


def _to(x: Any, aval: Any) -> Array:
    x = jnp.asarray(x, aval.dtype)
    return x if x.shape == tuple(aval.shape) else lax.broadcast_in_dim(x, aval.shape, ())


def _primal_pass(plan: _Plan, env: dict) -> dict:
    for op in plan.ops:
        args = [r.value if isinstance(r, _Lit) else env[r] for r in op.ins]
        if op.kind == "sincos":
            u = args[0]
            outs = [jnp.sinh(u), jnp.cosh(u)] if op.extra else [jnp.sin(u), jnp.cos(u)]
        elif op.kind in ("deriv", "atan2"):
            outs = _bind(op.prim, op.params, args[: len(args) - (1 if op.kind == "deriv" else 2)])
        else:
            outs = _bind(op.prim, op.params, args)
        env.update(zip(op.outs, outs))
    return env


def _reciprocals(plan: _Plan, primal: dict) -> dict:
    """``1 / x_0`` of the values the rules divide by (a denominator, a logarithm's or a power's base)."""
    refs = {op.ins[1] if op.kind == "div" else op.ins[0] for op in plan.ops if op.kind in ("div", "log", "pow")}
    return {r: 1.0 / (r.value if isinstance(r, _Lit) else primal[r]) for r in refs}


def ode_series(fn: Callable, t0: Array, y0: Array, n1: int, unroll: bool = False) -> tuple[Array, Any]:
    """Normalized Taylor coefficients about ``t0`` of the solution of ``y' = rate(t, y)``, ``y(t0) = y0``,
    and of ``aux(t, y(t))``, where ``fn(t, y) = (rate, aux)``; all with a leading axis of ``n1``.

    ``rate`` must have the shape of ``y0``; ``aux`` is any pytree of floating arrays.  With
    ``unroll=True`` the coefficients are computed by straight-line code instead of one
    ``fori_loop``: faster to run for small ``n1``, but compile time grows like ``n1**2``.
    """
    avals = [jax.ShapeDtypeStruct(jnp.shape(x), jnp.result_type(x)) for x in (t0, y0)]
    closed, out_shape = jax.make_jaxpr(fn, return_shape=True)(*avals)
    plan = _Plan()
    t_id, y_id = plan.new(closed.in_avals[0], True), plan.new(closed.in_avals[1], True)
    outs = plan.inline(closed.jaxpr, closed.consts, [t_id, y_id])
    plan.prune(outs)
    layout = _Layout(plan)
    leaves = jax.tree_util.tree_leaves(out_shape)
    dtype = y0.dtype
    sizes = [int(np.prod(s.shape, dtype=np.int64)) for s in leaves]
    starts = layout.width + np.concatenate([[0], np.cumsum(sizes)]).astype(int)

    def row(values: dict, outputs: list) -> Array:
        # One row of the buffer: the values that middle sums need, then the outputs.
        pieces = [jnp.ravel(values[r]) for r in layout.order] + [jnp.ravel(x) for x in outputs]
        pieces = [x.astype(dtype) for x in pieces]
        return jnp.concatenate(pieces)

    # how many rules read each value (shared values are materialized, see the barriers below)
    fanout = collections.Counter(r for op in plan.ops if op.kind != "const" for r in op.ins if plan.is_series(r))

    def run(t0: Array, y0: Array) -> list[Array]:
        primal = _primal_pass(plan, {t_id: t0, y_id: y0})
        first = [jnp.asarray(r.value if isinstance(r, _Lit) else primal[r], s.dtype) for r, s in zip(outs, leaves)]
        reciprocal = _reciprocals(plan, primal)
        if unroll:
            return _unrolled(plan, layout, primal, reciprocal, fanout, (t_id, y_id), outs, leaves,
                             first[0].astype(dtype), n1)
        row0 = row(primal, first)
        buffer = _lift(row0, n1, dtype)
        pairs = _pairs_init(layout, row0, n1)

        def step(k: Array, carry: tuple[Array, _Pairs, Array]) -> tuple[Array, _Pairs, Array]:
            buffer, pairs, y_k = carry
            sweep = _Sweep(plan, layout, primal, reciprocal, buffer, _middle_sums(pairs, k), k)
            sweep.cur[t_id] = (k == 1).astype(t0.dtype)
            sweep.cur[y_id] = y_k
            for op in plan.ops:
                if op.kind != "const":
                    values = sweep.run(op)
                    if _shared(op, fanout):
                        # XLA's CPU fusion recomputes cheap shared values in every consumer; barriers
                        # on them measured 30% less compile and run time for sphere_on_torus.
                        values = lax.optimization_barrier(values)
                    sweep.cur.update(zip(op.outs, values))
            current = row(sweep.cur, [sweep.cur[r] if plan.is_series(r) else jnp.zeros(s.shape, s.dtype)
                                      for r, s in zip(outs, leaves)])
            rate_k = lax.slice_in_dim(current, int(starts[0]), int(starts[1])).reshape(y0.shape)
            buffer = lax.dynamic_update_index_in_dim(buffer, current, k, 0)
            return buffer, _pairs_write(layout, pairs, current, k), rate_k / (k + 1).astype(dtype)

        if n1 > 1:
            buffer, _, _ = lax.fori_loop(1, n1, step, (buffer, pairs, first[0].astype(dtype)))
        return [lax.slice_in_dim(buffer, int(a), int(b), axis=1).reshape((n1,) + s.shape).astype(s.dtype)
                for a, b, s in zip(starts[:-1], starts[1:], leaves)]

    if unroll:
        return _finish(run(t0, y0), y0, n1, out_shape)
    # Under vmap, the loop runs over chunks of states whose history fits in cache (see _chunked).
    per_state = np.dtype(dtype).itemsize * n1 * (2 * layout.left.shape[0] + int(starts[-1]))
    return _finish(chunked(run, _chunk_size(per_state))(t0, y0), y0, n1, out_shape)


def _shared(op: _Op, fanout: collections.Counter) -> bool:
    """Whether an operation's outputs are read by more than one rule (then materialized)."""
    return any(fanout[o] > 1 for o in op.outs)


# Under vmap the loop runs on chunks of about this many bytes of history (pairs and buffer).
_CHUNK_BYTES = 4 << 20


def _chunk_size(per_state: int) -> int:
    return int(np.clip(_CHUNK_BYTES // max(per_state, 1), 16, 512))


def _unrolled(plan: _Plan, layout: _Layout, primal: dict, reciprocal: dict, fanout: collections.Counter,
              inputs: tuple[int, int], outs: list, leaves: list, y_1: Array, n1: int) -> list[Array]:
    """The recursion of :func:`ode_series` written out for a static ``k`` (``unroll=True``).

    The same rules, with the middle sums as explicit sums over the known coefficients (no
    history buffer, gathers or loop): at ``k = 1`` the sweep is a ``jvp``, and XLA fuses the whole
    as straight-line code.  Faster for a few coefficients; its size grows like ``n1**2``.
    """
    t_id, y_id = inputs
    known = {r: [primal[r]] for r in plan.series if r in primal}
    y_k = y_1
    for k in range(1, n1):
        sweep = _Sweep(plan, layout, primal, reciprocal, None, None, k, known=known, n1=n1)
        sweep.cur[t_id] = jnp.asarray(1.0 if k == 1 else 0.0, plan.avals[t_id].dtype)
        sweep.cur[y_id] = y_k
        for op in plan.ops:
            if op.kind != "const":
                values = sweep.run(op)
                if k > 1 and _shared(op, fanout):
                    # As in the loop: without, XLA recomputes shared values in each consumer
                    # (measured 5x slower at n1 = 3 for a batch of sphere_on_torus states).
                    values = lax.optimization_barrier(values)
                sweep.cur.update(zip(op.outs, values))
        for r, value in sweep.cur.items():
            known[r].append(value)
        rate = outs[0]
        y_k = (sweep.cur[rate] if plan.is_series(rate) else jnp.zeros_like(y_k)) / (k + 1)
    return [jnp.stack([jnp.asarray(x, s.dtype) for x in known[r]]) if plan.is_series(r)
            else _lift(r.value if isinstance(r, _Lit) else primal[r], n1, s.dtype)
            for r, s in zip(outs, leaves)]


def _finish(results: list[Array], y0: Array, n1: int, out_shape: Any) -> tuple[Array, Any]:
    dtype = y0.dtype
    rate = results[0]
    k = np.arange(1, n1).reshape((n1 - 1,) + (1,) * y0.ndim)
    y = lax.concatenate([y0[None], rate[:-1] / jnp.asarray(k, dtype)], 0)  # y_{k+1} = rate_k / (k + 1)
    return y, jax.tree_util.tree_unflatten(jax.tree_util.tree_structure(out_shape), results)[1]


# ---- series helpers for the post-processing (omega from the rotation) ------------------------


def expand_mask(mask: np.ndarray, ndim: int) -> np.ndarray:
    return mask.reshape(mask.shape + (1,) * (ndim - mask.ndim))


def _lift(x: Any, n1: int, dtype: Any) -> Array:
    """The coefficient array of a constant: ``x`` then zeros."""
    x = jnp.asarray(x, dtype)
    if n1 == 1:
        return x[None]
    return lax.concatenate([x[None], jnp.zeros((n1 - 1,) + x.shape, dtype)], 0)


def shift_series(w: Array) -> Array:
    """``S[j, k] = w[k - j]`` for ``k >= j``, else 0; shape ``(n1, n1, *shape)``.

    Built by reshaping ``n1`` copies of ``[w, 0, ..., 0]`` (length ``m = 2 n1 - 1``) into rows
    of length ``m - 1``: row ``j`` then starts ``j`` places earlier, i.e. ``j`` zeros and then ``w``.
    """
    n1, rest = w.shape[0], w.shape[1:]
    if n1 == 1:
        return w[None]
    m = 2 * n1 - 1
    padded = lax.concatenate([w, jnp.zeros((n1 - 1,) + rest, w.dtype)], 0)
    tiled = lax.broadcast_in_dim(padded, (n1, m) + rest, tuple(range(1, w.ndim + 1)))
    flat = lax.slice_in_dim(lax.reshape(tiled, (n1 * m,) + rest), 0, n1 * (m - 1), axis=0)
    return lax.slice_in_dim(lax.reshape(flat, (n1, m - 1) + rest), 0, n1, axis=1)


def derivative_series(u: Array) -> Array:
    """Coefficients of ``du/dt`` (the last one, unknown at this order, is 0)."""
    n1 = u.shape[0]
    k = jnp.asarray(np.arange(1, n1).reshape((n1 - 1,) + (1,) * (u.ndim - 1)), u.dtype)
    return lax.concatenate([u[1:] * k, jnp.zeros((1,) + u.shape[1:], u.dtype)], 0)
