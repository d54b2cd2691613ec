"""The flattened program the engine expands: operations on numbered values.

:mod:`.plan` turns a traced function into a list of :class:`Op`.  An operand is a value id (an
``int``) or a :class:`Lit`, a constant.  Every operation carries the :class:`~.rules.Rule` of its
kind, the record of everything the engine does with it.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

Array = jax.Array


class Lit(NamedTuple):
    """A constant operand: a literal or a value closed over by the traced function."""

    value: Any


class Op:
    """One flattened operation: ``rule`` (its kind), the JAX primitive and its parameters, the operands.

    ``ins`` are value ids or :class:`Lit`; ``outs`` value ids; ``extra`` is what the kind needs
    besides its operands (a power's exponent, a select's tied comparisons); ``slots`` is filled by
    :class:`~.layout.Layout`: per middle sum of the rule, its ``(start, size)`` in the vector of
    all middle sums, or None when the sum is 0.
    """

    __slots__ = ("rule", "prim", "params", "ins", "in_avals", "outs", "out_avals", "extra", "slots")

    def __init__(self, rule, prim, params, ins, in_avals, outs, out_avals, extra: Any = None):
        self.rule, self.prim, self.params = rule, prim, params
        self.ins, self.in_avals, self.outs, self.out_avals = list(ins), list(in_avals), list(outs), list(out_avals)
        self.extra = extra
        self.slots: list[Any] = []


def is_float(aval: Any) -> bool:
    return jnp.issubdtype(aval.dtype, jnp.inexact)


def is_ref(ref: Any) -> bool:
    """Whether an operand is a value id (not a constant)."""
    return not isinstance(ref, Lit)


def bind(prim: Any, params: dict, args: Sequence[Any]) -> list[Any]:
    """The primitive applied to ``args``: its outputs as a list."""
    out = prim.bind(*args, **prim.get_bind_params(params))
    return list(out) if prim.multiple_results else [out]


def size(aval: Any) -> int:
    return int(np.prod(aval.shape, dtype=np.int64))


def broadcast(x: Any, aval: Any) -> Array:
    """``x`` in the dtype of ``aval``, a scalar broadcast to its shape."""
    x = jnp.asarray(x, aval.dtype)
    return x if x.shape == tuple(aval.shape) else lax.broadcast_in_dim(x, aval.shape, ())
