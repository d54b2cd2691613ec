r"""The Taylor rules: one :class:`Rule` record per kind, registered next to the JAX primitives that use it.

Normalized coefficients throughout: a series is :math:`v_0, v_1, \dots` with :math:`v_k = v^{(k)}(0)/k!`.
Every nonlinear rule computes coefficient :math:`k \ge 1` of its output as (the inputs' coefficients
:math:`k`) times (primal values), plus a *middle sum* over the coefficients :math:`1 .. k-1` only, e.g.

.. math:: (xy)_k = x_0 y_k + x_k y_0 + \sum_{j=1}^{k-1} x_j y_{k-j}, \qquad
          (a/b)_k = \Bigl(a_k - b_k v_0 - \sum_{j=1}^{k-1} b_j v_{k-j}\Bigr) / b_0 .

The middle sums depend on earlier coefficients alone, so the sweep (:mod:`.sweep`) computes all of
them together before the rules run; a rule declares its sums as triples ``(a, b, weighted)``
meaning :math:`\sum_{j=1}^{k-1} w_j a_j b_{k-j}` with :math:`w_j = j` if ``weighted`` (else 1).
The recurrences are the classical ones for arithmetic operations and for ``exp``, ``log``, powers,
``sin`` and ``cos`` (Griewank and Walther, *Evaluating Derivatives*, 2nd ed., SIAM, 2008, ch. 13,
"Taylor and tensor coefficients"; tests/test_taylor.py checks the rules against sympy's derivatives);
a function whose derivative is written with simpler ones, :math:`v' = c(u)\,u'`, gets
:math:`v_k = c_0 u_k + \frac1k \sum_{j=1}^{k-1} j\,u_j c_{k-j}`, the rule of ``exp`` with the series
:math:`c` in place of :math:`v`.

A :class:`Rule` holds everything the engine does with an operation of its kind: its coefficient
rule, the middle sums it needs, whether it reads whole past coefficient series (the history), its
value at :math:`t = 0` (the primal pass), the operand whose reciprocal it uses, and the values it
reads besides its operands (kept when the program is pruned).  ``EMITTERS`` maps a JAX primitive
to the function that turns one of its equations into operations (:meth:`.plan.Plan.emit`), as
``jax.experimental.jet`` keeps ``jet_rules``; primitives are looked up by their names in
``jax.extend.core.primitives`` (or ``jax.lax``), and a name that jax no longer has is listed in
``MISSING`` (tests/test_taylor.py fails then, naming it).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import operator
from typing import Any, Callable, NamedTuple

import jax
import jax.extend.core as jcore
import jax.extend.core.primitives as jax_primitives
import jax.numpy as jnp
import numpy as np
from jax import lax

from .ops import Array, Lit, Op, bind, is_float, is_ref

Sum = tuple[Any, Any, bool]  # (a, b, weighted): sum_{j=1}^{k-1} w_j a_j b_{k-j}


def _no_sums(op: Op) -> list[Sum]:
    return []


def _no_refs(op: Op) -> list[Any]:
    return []


def _bind_all(op: Op, args: list) -> list[Array]:
    return bind(op.prim, op.params, args)


@dataclasses.dataclass(frozen=True, eq=False)
class Rule:
    """Everything the engine does with one kind of operation.

    Attributes:
        name: the kind, for messages.
        coefficient: ``(sweep, op) -> [coefficient k of each output]`` (:class:`.sweep.Sweep`);
            None for an operation whose outputs carry no series (their coefficients from 1 on are 0).
        sums: ``op -> [(a, b, weighted)]``, the middle sums the coefficient rule reads (``sweep.mid``).
        history: whether the rule reads whole past series of its operands (``sweep.past``).
        primal: ``(op, operand values) -> output values``, the primal pass at :math:`t = 0`.
        divides_by: ``op -> operand`` whose primal reciprocal the rule uses (``sweep.inv``), or None.
        reads: ``op -> values`` the rule reads besides its operands (kept when pruning).
    """

    name: str
    coefficient: Callable[[Any, Op], list[Array]] | None
    sums: Callable[[Op], list[Sum]] = _no_sums
    history: bool = False
    primal: Callable[[Op, list], list[Array]] = _bind_all
    divides_by: Callable[[Op], Any] | None = None
    reads: Callable[[Op], list[Any]] = _no_refs


class Eqn(NamedTuple):
    """One equation of a traced jaxpr, with its operands as the plan's references."""

    prim: Any
    params: dict
    ins: list
    in_avals: list
    out_avals: list
    series: list  # per operand: whether it carries a series


EMITTERS: dict[Any, Callable[[Any, Eqn], list[Any]]] = {}
MISSING: list[str] = []  # names the engine looks up that this jax does not have


def primitive(name: str) -> Any:
    """The JAX primitive ``jax.extend.core.primitives.<name>`` (or ``jax.lax.<name>``), None if neither exists."""
    return getattr(jax_primitives, name, None) or getattr(lax, name, None)


def primitives(*names: str) -> list[Any]:
    """The primitives with these attribute names (``"mul_p"``, ...) that exist; the others go to ``MISSING``."""
    MISSING.extend(name for name in names if primitive(name) is None)
    return [primitive(name) for name in names if primitive(name) is not None]


def register(*names: str) -> Callable:
    """Decorator: the emitter of the primitives with these attribute names."""

    def decorate(emitter: Callable) -> Callable:
        EMITTERS.update((prim, emitter) for prim in primitives(*names))
        return emitter

    return decorate


def unsupported(name: str) -> NotImplementedError:
    return NotImplementedError(
        f"method='taylor' has no Taylor rule for the JAX primitive `{name}`, which a function on the "
        "derivative path uses (a surface, path, curve or sigma; loops, sorting, max/min reductions and "
        "linear algebra are not supported). Pass method='jacfwd' (nested jax.jacfwd, slower to compile) "
        "or write that function with elementwise operations."
    )


def _add(plan: Any, rule: Rule, e: Eqn, extra: Any = None) -> list[Any]:
    """One operation of kind ``rule`` for the equation ``e``; its outputs' references."""
    return plan.add(rule, e.prim, e.params, e.ins, e.in_avals, e.out_avals, extra=extra)


# ---- values without a series ------------------------------------------------------------------

CONSTANT = Rule("constant", None)

# Compared pairs of series values make a select switch exactly at t = 0 if they tie there (SELECT).
COMPARISONS = frozenset(primitives("eq_p", "ne_p", "lt_p", "le_p", "gt_p", "ge_p"))


@register("sign_p", "floor_p", "ceil_p", "round_p", "stop_gradient_p")
def _emit_locally_constant(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, CONSTANT, e)


# ---- linear operations: the primitive applied to the coefficients ---------------------------


def _linear(sw: Any, op: Op) -> list[Array]:
    args = [sw.cur[r] if sw.plan.is_series(r) else (jnp.zeros(a.shape, a.dtype) if is_float(a) else sw.p(r))
            for r, a in zip(op.ins, op.in_avals)]
    return bind(op.prim, op.params, args)


LINEAR = Rule("linear", _linear)


@register("neg_p", "add_p", "sub_p", "add_jaxvals_p", "slice_p", "squeeze_p", "reshape_p", "broadcast_in_dim_p",
          "transpose_p", "reduce_sum_p", "concatenate_p", "stack_p", "split_p", "pad_p", "gather_p", "dynamic_slice_p",
          "dynamic_update_slice_p", "rev_p", "copy_p", "convert_element_type_p", "cumsum_p", "reduce_precision_p",
          "real_p", "imag_p", "conj_p", "complex_p", "scatter_add_p")
def _emit_linear(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, LINEAR, e)


# A select whose predicate compares series values (jnp.where(x == 0, ...), x > 1, ...) takes the
# branch chosen at t = 0.  If the compared values tie at t = 0, that branch may hold at t = 0
# alone, and where the branches' coefficients differ its expansion is then wrong (jnp.sinc(0)
# expands its constant branch): those coefficients are NaN, so that an eager call raises.  (A
# value compared with itself, the NaN test x != x, is no tie; nor is a tie whose branches agree.)
# ``op.extra``: the compared pairs ``(a, b, aval)`` the predicate depends on (Plan.ties).
def _select(sw: Any, op: Op) -> list[Array]:
    (value,) = _linear(sw, op)
    o = op.out_avals[0]
    tie = jnp.zeros((), bool)
    for a, b, aval in op.extra:
        if a is not b:
            equal = sw.p(a, aval) == sw.p(b, aval)
            # elementwise when the comparison has the select's shape (jnp.where(x == 0, ...) on an
            # array); otherwise (a predicate reshaped or reduced on the way) any element's tie
            tie = tie | (equal if tuple(aval.shape) == tuple(o.shape) else jnp.any(equal))
    branches = [sw.c(r, o) for r in op.ins[1:]]
    differ = functools.reduce(operator.or_, [x != branches[0] for x in branches[1:]], jnp.zeros(o.shape, bool))
    return [jnp.where(tie & differ, jnp.full(o.shape, jnp.nan, o.dtype), value)]


SELECT = Rule("select", _select, reads=lambda op: [r for a, b, _ in op.extra for r in (a, b) if is_ref(r)])


@register("select_n_p")
def _emit_select(plan: Any, e: Eqn) -> list[Any]:
    if is_ref(e.ins[0]) and e.ins[0] in plan.ties:
        return _add(plan, SELECT, e, plan.ties[e.ins[0]])
    return _add(plan, LINEAR, e)


# ---- products and quotients ------------------------------------------------------------------


def _scale(sw: Any, op: Op) -> list[Array]:  # one factor (or the divisor) has no series
    return bind(op.prim, op.params, [sw.cur[r] if sw.plan.is_series(r) else sw.p(r) for r in op.ins])


SCALE = Rule("scale", _scale)


def _mul(sw: Any, op: Op) -> list[Array]:
    x, y, o = op.ins[0], op.ins[1], op.out_avals[0]
    return [sw.p(x, o) * sw.c(y, o) + sw.c(x, o) * sw.p(y, o) + sw.mid(op, 0)]


MUL = Rule("mul", _mul, sums=lambda op: [(op.ins[0], op.ins[1], False)])


def shift_rows(r: Array, k: Array) -> Array:
    """``out[j] = r[k - j]`` for ``j <= k``, else 0 (rows on axis 0, ``k`` traced)."""
    padded = lax.concatenate([lax.rev(r, (0,)), jnp.zeros(r.shape, r.dtype)], 0)
    return lax.dynamic_slice(padded, (r.shape[0] - 1 - k,) + (0,) * (r.ndim - 1), r.shape)


def _dot(sw: Any, op: Op) -> list[Array]:
    # a contraction mixes entries, so its middle sum is the primitive on whole past series
    (x, y), o = op.ins, op.out_avals[0]
    contract = lambda a, b: bind(op.prim, op.params, [a, b])[0]  # noqa: E731
    n1 = sw.n1
    terms = jax.vmap(contract)(sw.past(x), shift_rows(sw.past(y), sw.k))
    j = np.arange(n1).reshape((n1,) + (1,) * len(o.shape))
    inside = (j >= 1) & (j <= sw.k - 1)
    middle = jnp.sum(jnp.where(inside, terms, jnp.zeros((), terms.dtype)), axis=0)
    return [contract(sw.p(x), sw.cur[y]) + contract(sw.cur[x], sw.p(y)) + middle]


DOT = Rule("dot", _dot, history=True)


@register("mul_p")
def _emit_mul(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, MUL if all(e.series) else SCALE, e)


@register("dot_general_p")
def _emit_dot(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, DOT if all(e.series) else SCALE, e)


def _div(sw: Any, op: Op) -> list[Array]:
    (a, b), o = op.ins, op.out_avals[0]
    v0 = sw.primal[op.outs[0]]
    return [(sw.c(a, o) - sw.c(b, o) * v0 - sw.mid(op, 0)) * sw.inv(b, o)]


DIV = Rule("div", _div, sums=lambda op: [(op.ins[1], op.outs[0], False)], divides_by=lambda op: op.ins[1])


@register("div_p")
def _emit_div(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, DIV if e.series[1] else SCALE, e)


def _rem(sw: Any, op: Op) -> list[Array]:
    (x, y), o = op.ins, op.out_avals[0]
    xp, yp = sw.p(x, o), sw.p(y, o)
    quotient = jnp.round((xp - lax.rem(xp, yp)) / yp)  # locally constant
    return [sw.c(x, o) - quotient * sw.c(y, o)]


REM = Rule("rem", _rem)


@register("rem_p")
def _emit_rem(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, REM, e)


# ---- exp, log, powers, sin and cos ------------------------------------------------------------


def _exp(sw: Any, op: Op) -> list[Array]:
    o = op.out_avals[0]
    return [sw.c(op.ins[0], o) * sw.primal[op.outs[0]] + sw.mid(op, 0) * sw.inv_k(o)]


EXP = Rule("exp", _exp, sums=lambda op: [(op.ins[0], op.outs[0], True)])


def _log(sw: Any, op: Op) -> list[Array]:
    o = op.out_avals[0]
    return [(sw.c(op.ins[0], o) - sw.mid(op, 0) * sw.inv_k(o)) * sw.inv(op.ins[0], o)]


LOG = Rule("log", _log, sums=lambda op: [(op.outs[0], op.ins[0], True)], divides_by=lambda op: op.ins[0])


@register("exp_p")
def _emit_exp(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, EXP, e)


@register("log_p")
def _emit_log(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, LOG, e)


# u ** p for a constant p (op.extra: a Lit, or a value without a series):
# v_k = (p u_k v_0 + (p + 1)/k sum_j j u_j v_{k-j} - sum_j u_j v_{k-j}) / u_0
def _pow(sw: Any, op: Op) -> list[Array]:
    o, u = op.out_avals[0], op.ins[0]
    p, inv_k = sw.p(op.extra, o), sw.inv_k(o)
    v0 = sw.primal[op.outs[0]]
    return [(p * sw.c(u, o) * v0 + ((p + 1.0) * sw.mid(op, 0) * inv_k - sw.mid(op, 1))) * sw.inv(u, o)]


POW = Rule("pow", _pow, sums=lambda op: [(op.ins[0], op.outs[0], True), (op.ins[0], op.outs[0], False)],
           divides_by=lambda op: op.ins[0], reads=lambda op: [op.extra] if is_ref(op.extra) else [])


def integer_power(x: Array, m: int) -> Array:
    """``x ** m`` by binary powering: products only (``m`` is static), finite at ``x = 0`` for ``m > 0``."""
    if m == 0:  # y ** 0.0, a pow_p with a literal 0 exponent: 1, at y = 0 too
        return jnp.ones_like(x)
    result, base, e = None, x, abs(m)
    while e:
        if e & 1:
            result = base if result is None else result * base
        e >>= 1
        if e:
            base = base * base
    assert result is not None  # m != 0: the loop ran
    return 1.0 / result if m < 0 else result


def integer_exponent(value: Any) -> int | None:
    """``m`` if ``value`` holds one integer ``m`` with ``|m| <= 64`` (in every entry), else None."""
    v = np.asarray(value)
    if v.size == 0 or not np.issubdtype(v.dtype, np.number) or np.iscomplexobj(v):
        return None
    first = v.reshape(-1)[0]
    if not np.all(v == first) or not np.isfinite(first) or float(first) != round(float(first)) or abs(first) > 64:
        return None
    return int(round(float(first)))


@register("pow_p")
def _emit_pow(plan: Any, e: Eqn) -> list[Any]:
    if isinstance(e.ins[1], Lit):
        m = integer_exponent(e.ins[1].value)
        if m is not None:  # y ** 2.0: products, finite at y = 0 (the general rule divides by y)
            return plan.inline_fn(lambda x: integer_power(x, m), e.ins[:1], e.in_avals[:1])
    if not e.series[1]:
        return _add(plan, POW, e, e.ins[1])
    return plan.inline_fn(lambda a, b: jnp.exp(b * jnp.log(a)), e.ins, e.in_avals)


_ROOTS = {"sqrt_p": 0.5, "rsqrt_p": -0.5, "cbrt_p": 1.0 / 3.0}
_EXPONENT_OF = {primitive(name): p for name, p in _ROOTS.items()}


@register(*_ROOTS)
def _emit_root(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, POW, e, Lit(_EXPONENT_OF[e.prim]))


@register("integer_pow_p")
def _emit_integer_pow(plan: Any, e: Eqn) -> list[Any]:
    m = e.params["y"]
    if m == 0:
        return _add(plan, CONSTANT, e)
    return plan.inline_fn(lambda x: integer_power(x, m), e.ins, e.in_avals)


# sin and cos (sinh and cosh) of one argument are one recurrence: outputs (sin u, cos u),
# s_k = c_0 u_k + 1/k sum_j j u_j c_{k-j},  c_k = -+(s_0 u_k + 1/k sum_j j u_j s_{k-j})
def _sincos(sign: float) -> Callable[[Any, Op], list[Array]]:
    def coefficient(sw: Any, op: Op) -> list[Array]:
        o, u = op.out_avals[0], op.ins[0]
        s0, c0 = sw.primal[op.outs[0]], sw.primal[op.outs[1]]
        uk, inv_k = sw.c(u, o), sw.inv_k(o)
        return [uk * c0 + sw.mid(op, 0) * inv_k, sign * (uk * s0 + sw.mid(op, 1) * inv_k)]

    return coefficient


def _sincos_sums(op: Op) -> list[Sum]:
    return [(op.ins[0], op.outs[1], True), (op.ins[0], op.outs[0], True)]


SINCOS = Rule("sincos", _sincos(-1.0), sums=_sincos_sums,
              primal=lambda op, args: [jnp.sin(args[0]), jnp.cos(args[0])])
SINHCOSH = Rule("sinhcosh", _sincos(1.0), sums=_sincos_sums,
                primal=lambda op, args: [jnp.sinh(args[0]), jnp.cosh(args[0])])


_TRIGONOMETRIC = {"sin_p": (SINCOS, 0), "cos_p": (SINCOS, 1), "sinh_p": (SINHCOSH, 0), "cosh_p": (SINHCOSH, 1)}
_OUTPUT_OF = {primitive(name): ro for name, ro in _TRIGONOMETRIC.items()}


@register(*_TRIGONOMETRIC)
def _emit_sincos(plan: Any, e: Eqn) -> list[Any]:
    rule, output = _OUTPUT_OF[e.prim]
    key = (rule, e.ins[0])
    if key not in plan.memo:  # the jvp of sin(x) needs cos(x): one recurrence for both
        plan.memo[key] = plan.add(rule, e.prim, e.params, e.ins, e.in_avals, e.out_avals * 2)
    return [plan.memo[key][output]]


# ---- functions expanded through their derivative: v' = c(u) u' ---------------------------------


def _deriv(sw: Any, op: Op) -> list[Array]:  # operands (u, c)
    o = op.out_avals[0]
    return [sw.c(op.ins[0], o) * sw.p(op.ins[1], o) + sw.mid(op, 0) * sw.inv_k(o)]


DERIV = Rule("deriv", _deriv, sums=lambda op: [(op.ins[0], op.ins[1], True)],
             primal=lambda op, args: bind(op.prim, op.params, args[:1]))

_SQRT_PI = math.sqrt(math.pi)
# c(u) = dv/du, written with the primitives above
_DERIVATIVES: dict[str, Callable[[Array], Array]] = {
    "expm1_p": jnp.exp,
    "log1p_p": lambda x: 1.0 / (1.0 + x),
    "atan_p": lambda x: 1.0 / (1.0 + x * x),
    "asin_p": lambda x: 1.0 / jnp.sqrt(1.0 - x * x),
    "acos_p": lambda x: -1.0 / jnp.sqrt(1.0 - x * x),
    "asinh_p": lambda x: 1.0 / jnp.sqrt(x * x + 1.0),
    "acosh_p": lambda x: 1.0 / jnp.sqrt(x * x - 1.0),
    "atanh_p": lambda x: 1.0 / (1.0 - x * x),
    "erf_p": lambda x: (2.0 / _SQRT_PI) * jnp.exp(-x * x),
    "erfc_p": lambda x: (-2.0 / _SQRT_PI) * jnp.exp(-x * x),
    # even derivatives written with exp(-|x|): no overflow for large |x| (the value is the primitive's)
    "tanh_p": lambda x: (lambda e: 4.0 * e / ((1.0 + e) * (1.0 + e)))(jnp.exp(-2.0 * jnp.abs(x))),
    "logistic_p": lambda x: (lambda e: e / ((1.0 + e) * (1.0 + e)))(jnp.exp(-jnp.abs(x))),
}
_DERIVATIVE_OF = {primitive(name): c for name, c in _DERIVATIVES.items()}


@register(*_DERIVATIVES)
def _emit_deriv(plan: Any, e: Eqn) -> list[Any]:
    (c,) = plan.inline_fn(_DERIVATIVE_OF[e.prim], e.ins, e.in_avals)
    return plan.add(DERIV, e.prim, e.params, [e.ins[0], c], [e.in_avals[0], e.out_avals[0]], e.out_avals)


# atan2(y, x): v' = c1 y' - c2 x' with c1 = x / (x^2 + y^2), c2 = y / (x^2 + y^2); operands (y, x, c1, c2)
def _atan2(sw: Any, op: Op) -> list[Array]:
    (y, x, c1, c2), o = op.ins, op.out_avals[0]
    return [sw.c(y, o) * sw.p(c1, o) - sw.c(x, o) * sw.p(c2, o) + (sw.mid(op, 0) - sw.mid(op, 1)) * sw.inv_k(o)]


ATAN2 = Rule("atan2", _atan2, sums=lambda op: [(op.ins[0], op.ins[2], True), (op.ins[1], op.ins[3], True)],
             primal=lambda op, args: bind(op.prim, op.params, args[:2]))


@register("atan2_p")
def _emit_atan2(plan: Any, e: Eqn) -> list[Any]:
    def quotients(y, x):
        q = x * x + y * y
        return x / q, y / q

    c1, c2 = plan.inline_fn(quotients, e.ins, e.in_avals)
    return plan.add(ATAN2, e.prim, e.params, [*e.ins, c1, c2], [*e.in_avals, e.out_avals[0], e.out_avals[0]],
                    e.out_avals)


# ---- abs, max, min, clamp: the branch that holds for small t > 0 --------------------------------
# Decided by the sign of the first nonzero coefficient of the argument (of the difference, for
# max/min/clamp), not only by the value at 0.  So at a tie or a zero, smooth functions written with
# them (hypot, logaddexp, softplus) expand correctly, and kinks get their one-sided (t -> 0+) expansion.


def _series_so_far(sw: Any, ref: Any, aval: Any) -> Array:
    """``(n1 + 1, *shape)``: the known coefficients ``0 .. k - 1`` (zero rows after), then ``k``."""
    n1 = sw.n1
    if sw.plan.is_series(ref):
        r = sw.past(ref)
        r = r.reshape((n1,) + (1,) * (len(aval.shape) - (r.ndim - 1)) + r.shape[1:])  # a scalar bound
        rows = jnp.broadcast_to(r, (n1,) + tuple(aval.shape)).astype(aval.dtype)
    else:
        rows = jnp.concatenate([sw.p(ref, aval)[None], jnp.zeros((n1 - 1,) + tuple(aval.shape), aval.dtype)])
    return jnp.concatenate([rows, sw.c(ref, aval)[None]])


def _leading_sign(series: Array) -> Array:
    """Sign of the first nonzero row (0 where all rows are 0)."""
    first = jnp.argmax(series != 0, axis=0)
    return jnp.sign(jnp.take_along_axis(series, first[None], axis=0)[0])


def _side(sw: Any, a: Any, b: Any, aval: Any) -> Array:  # sign of a - b for small t > 0
    return _leading_sign(_series_so_far(sw, a, aval) - _series_so_far(sw, b, aval))


def _abs(sw: Any, op: Op) -> list[Array]:
    o, u = op.out_avals[0], op.ins[0]
    return [_leading_sign(_series_so_far(sw, u, o)) * sw.c(u, o)]


def _maxmin(maximum: bool) -> Callable[[Any, Op], list[Array]]:
    def coefficient(sw: Any, op: Op) -> list[Array]:
        (x, y), o = op.ins, op.out_avals[0]
        side = _side(sw, x, y, o)
        first = side >= 0 if maximum else side <= 0
        return [jnp.where(first, sw.c(x, o), sw.c(y, o))]

    return coefficient


def _clamp(sw: Any, op: Op) -> list[Array]:
    (lo, x, hi), o = op.ins, op.out_avals[0]
    inner = jnp.where(_side(sw, x, hi, o) > 0, sw.c(hi, o), sw.c(x, o))
    return [jnp.where(_side(sw, x, lo, o) < 0, sw.c(lo, o), inner)]


ABS = Rule("abs", _abs, history=True)
MAX = Rule("max", _maxmin(True), history=True)
MIN = Rule("min", _maxmin(False), history=True)
CLAMP = Rule("clamp", _clamp, history=True)


@register("abs_p")
def _emit_abs(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, ABS, e)


@register("max_p")
def _emit_max(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, MAX, e)


@register("min_p")
def _emit_min(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, MIN, e)


@register("clamp_p")
def _emit_clamp(plan: Any, e: Eqn) -> list[Any]:
    return _add(plan, CLAMP, e)


# ---- rewritten into the operations above -------------------------------------------------------

_COMPOSITES: dict[str, Callable[..., Array]] = {
    "square_p": lambda x: x * x,
    "tan_p": lambda x: jnp.sin(x) / jnp.cos(x),
    "exp2_p": lambda x: jnp.exp(x * math.log(2.0)),
}
_COMPOSITE_OF = {primitive(name): f for name, f in _COMPOSITES.items()}


@register(*_COMPOSITES)
def _emit_composite(plan: Any, e: Eqn) -> list[Any]:
    return plan.inline_fn(_COMPOSITE_OF[e.prim], e.ins, e.in_avals)


# Calls are inlined: nested jit, checkpoint, and custom_jvp / custom_vjp functions, whose primal
# implementation is expanded (their custom rules are ignored).  The parameter holding the callee:
_CALLS = {"jit_p": "jaxpr", "closed_call_p": "call_jaxpr", "remat_p": "jaxpr", "custom_jvp_call_p": "call_jaxpr",
          "custom_vjp_call_p": "call_jaxpr"}
_CALLEE = {primitive(name): param for name, param in _CALLS.items()}


@register(*_CALLS)
def _emit_call(plan: Any, e: Eqn) -> list[Any]:
    sub = e.params[_CALLEE[e.prim]]
    if isinstance(sub, jcore.ClosedJaxpr):
        return plan.inline(sub.jaxpr, sub.consts, e.ins)
    return plan.inline(sub, (), e.ins)


@register("cond_p")
def _emit_cond(plan: Any, e: Eqn) -> list[Any]:  # every branch, then the taken one selected (the index has no series)
    outs = [plan.inline(b.jaxpr, b.consts, e.ins[1:]) for b in e.params["branches"]]
    return [plan.inline_fn(lambda i, *xs: lax.select_n(i, *xs), [e.ins[0], *values],
                           [e.in_avals[0]] + [a] * len(values))[0]
            for a, values in zip(e.out_avals, zip(*outs))]


def expanded(op: Op) -> bool:
    """Whether the sweep computes coefficients of the operation's outputs."""
    return op.rule.coefficient is not None

