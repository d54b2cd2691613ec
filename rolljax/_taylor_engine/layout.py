r"""The coefficient history of the loop and the middle sums of all rules at once.

The loop (:func:`.series.ode_series`) keeps, per coefficient :math:`k`, one row of the values that
rules read back: the operands of middle sums and of history rules (:class:`Layout` assigns their
columns).  The middle sums :math:`\sum_{j=1}^{k-1} w_j a_j b_{k-j}` of every rule are one vector,
computed from two arrays of operands (:class:`Pairs`, row :math:`j` holding :math:`w_j a_j` and
:math:`b_j`) in one fused pass at the start of each iteration (:func:`middle_sums`); what the rules
then do is elementwise.
"""

from __future__ import annotations

import functools
import operator
from typing import Callable, NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import lax

from .ops import Array, size
from .plan import Plan


class Layout:
    """Columns of the history buffer and index arrays of the batched middle sums.

    ``columns[r]``: the first column of value ``r`` in a history row; ``order``: the values by column;
    ``width``: the row's length.  ``left``, ``right``, ``weighted``: per entry of the middle-sum vector,
    the columns of its ``a`` and ``b`` and whether it is weighted.  Fills each operation's ``slots``.
    """

    def __init__(self, plan: Plan) -> None:
        self.columns: dict[int, int] = {}
        width = 0
        left, right, weighted = [], [], []
        for op in plan.ops:
            sums = op.rule.sums(op)
            needs = [r for pair in sums for r in pair[:2]] + (op.ins if op.rule.history else [])
            for r in needs:
                if plan.is_series(r) and r not in self.columns:
                    self.columns[r] = width
                    width += size(plan.avals[r])
            for a, b, w in sums:
                if not (plan.is_series(a) and plan.is_series(b)):
                    op.slots.append(None)  # a constant has no coefficients >= 1: the sum is 0
                    continue
                shape = op.out_avals[0].shape
                start = sum(len(x) for x in left)
                left.append(self._indices(plan, a, shape))
                right.append(self._indices(plan, b, shape))
                weighted.append(np.full(size(op.out_avals[0]), w))
                op.slots.append((start, size(op.out_avals[0])))
        self.width = width
        cat = lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.zeros((0,), dt)  # noqa: E731
        self.left, self.right, self.weighted = cat(left, np.int32), cat(right, np.int32), cat(weighted, bool)
        self.order = sorted(self.columns, key=self.columns.__getitem__)

    def _indices(self, plan: Plan, ref: int, shape: tuple) -> np.ndarray:
        aval = plan.avals[ref]
        cols = self.columns[ref] + np.arange(size(aval)).reshape(aval.shape)
        return np.broadcast_to(cols, shape).reshape(-1)  # a rank-0 operand meets an array


class Pairs(NamedTuple):
    """The operands of all middle sums, by coefficient: row ``j`` holds ``w_j a_j`` and ``b_j``."""

    left: Array  # (n1, M)
    right: Array  # (n1, M)


def pairs_init(layout: Layout, row: Array, n1: int) -> Pairs:
    m = layout.left.shape[0]
    pairs = Pairs(jnp.zeros((n1, m), row.dtype), jnp.zeros((n1, m), row.dtype))
    return pairs_write(layout, pairs, row, jnp.zeros((), jnp.int32))


def pairs_write(layout: Layout, pairs: Pairs, row: Array, k: Array) -> Pairs:
    """Store coefficient ``k`` (``row``: the history values of one sweep)."""
    a = jnp.take(row, layout.left)
    a = jnp.where(layout.weighted, k.astype(row.dtype) * a, a)
    left = lax.dynamic_update_index_in_dim(pairs.left, a, k, 0)
    right = lax.dynamic_update_index_in_dim(pairs.right, jnp.take(row, layout.right), k, 0)
    return Pairs(left, right)


def middle_sums(pairs: Pairs, k: Array) -> Array:
    """All ``sum_{j=1}^{k-1} w_j a_j b_{k-j}`` at once, from coefficients ``0 .. k-1``.

    A ``switch`` on ``k`` (never batched) between the sums for each ``k`` written out with static
    rows: one fused pass that reads only the ``2 (k - 1)`` rows it needs, where a loop over the
    terms would re-read and re-write the accumulator for each, and a masked sum would read all rows
    (benchmarks/README.md compares them).  Reverse-differentiable, as a ``switch`` with an
    unbatched index is.
    """
    n1 = pairs.left.shape[0]

    def branch(k: int) -> Callable[[Pairs], Array]:
        def total(pairs: Pairs) -> Array:
            terms = [pairs.left[j] * pairs.right[k - j] for j in range(1, k)]
            return functools.reduce(operator.add, terms) if terms else jnp.zeros_like(pairs.left[0])

        return total

    return lax.switch(k, [branch(k) for k in range(n1)], pairs)
