r"""Time derivatives of the rolling motion to any order, by Taylor-mode autodiff.

The paper notes that (16) "can be differentiated to any order".  Here that is a
function call: along the rolling motion, with the contact state obeying the
no-slip ODE (``s = s'``, see :mod:`rolljax._drives.along_curves`)

.. math:: \dot y = f(t, y) = \sigma(t)\,\bigl[1/|L_t(y_A)|,\ 1/|L'_t(y_B)|\bigr],

:func:`motion_derivatives` returns the value and the first ``order`` time
derivatives at :math:`t = 0` of the state :math:`y`, of B's angular velocity
:math:`\omega` (16), of its rotation :math:`R = F_A F_B^\top` and of its
translation :math:`T = M_A - R M_B` (so :math:`x_A = R x_B + T`), and
:func:`point_derivatives` those of a point fixed in B (its velocity (12),
acceleration, jerk, ...).  ``sigma`` is a number or a function of time; its
derivatives enter exactly.

**Conventions.**  Every output has a leading axis of length ``order + 1``:
entry ``k`` is :math:`d^k/dt^k` at :math:`t = 0` (entry 0 is the value).  So
``omega[1]`` is the angular acceleration and ``point_derivatives(...)[1]`` the
velocity of the point, :math:`\omega \times (x - M)` by (12) and (14).  All in
A's coordinates, in the dtype of ``state``.  The functions take one state;
batch with ``jax.vmap``.

**Methods.**

* ``"taylor"`` (default): Taylor-mode automatic differentiation by the engine
  :mod:`rolljax._taylor_engine`, which interprets the traced primitives with the
  classical recurrences for products, quotients, powers, ``exp``, ``log``,
  ``sin``/``cos``, ... (Griewank and Walther, *Evaluating Derivatives*, 2nd ed.,
  ch. 13), as ``jax.experimental.jet`` does, but built for compile time.  With
  normalized coefficients :math:`y_k = y^{(k)}(0)/k!`, the state's come from the
  standard recursion :math:`y_{k+1} = [f(t, y(t))]_k/(k + 1)`: coefficient
  ``k`` of :math:`f` involves only :math:`y_0, \dots, y_k`, so each pass fixes one
  more.  From order 3 on, the pass is traced once, as the body of a
  ``jax.lax.fori_loop`` over ``k`` that computes coefficient ``k`` of every
  intermediate value of the state ODE and of the pose together; compile time
  does not depend on ``order`` (``benchmarks/README.md`` measures it, and the
  README's "Compile time on CPU" the effect of XLA's CPU emitters); run time grows
  about linearly with ``order`` for one state, faster for a large batch, where the
  convolutions (quadratic in ``order``) weigh more.  Under ``jax.vmap`` the loop
  runs on chunks of states whose coefficient history fits in cache (about 4 MB;
  :mod:`rolljax._taylor_engine.chunked`), with the same values and derivatives as a
  plain ``vmap``.  There :math:`\omega` is read
  off the rotation, :math:`[\omega]_\times = \dot R R^\top`, which is what (16)
  evaluates (see :mod:`rolljax._contact.curve_pair`).  Up to order 2 the same rules run as
  straight-line code (``k`` static: at ``k = 1`` the sweep is a ``jvp``) and
  :math:`\omega` is expanded from (16) directly: faster at those orders.  The
  tests compare the two paths, and both with the reference.
* ``"jacfwd"``: the reference.  The state's derivatives are Lie derivatives of
  the vector field, :math:`y^{(k)} = (L_F)^{k-1} f` with :math:`F = (1, f)` on
  :math:`(t, y)`, by nested ``jax.jvp``; then nested forward mode in time
  (``jax.jacfwd`` of a scalar variable, written as ``jax.jvp``) of the composed
  function :math:`t \mapsto (\omega, R, T)` of (16), with the state's Taylor
  polynomial (whose derivatives at 0 are exact) in place of the solution.  Its
  cost and compile time grow exponentially with ``order``; use it to check, at
  low orders.

**What Taylor mode supports.**  The elementwise and structural primitives of
``jax.numpy`` (including ``arctan2``, ``arctan``, ``arcsin``, ``tan``, ``cbrt``,
``erf``, ``where``, ``clip``, ``abs``, ``maximum``), nested ``jit``, ``lax.cond``
(every branch is evaluated, the taken one selected) and ``custom_jvp`` /
``custom_vjp`` functions, whose primal implementation is expanded and whose
custom rule is ignored.  ``abs``, ``maximum``,
``minimum`` and ``clip`` follow the side that holds for small :math:`t > 0`,
decided by the first Taylor coefficient in which their arguments differ, so
smooth functions written with them expand correctly at a tie or a zero
(``jnp.hypot``, ``jnp.logaddexp``, ``jax.nn.softplus``; ``sigma = softplus(t)``
ties at ``t = 0``), and a kink gets its one-sided expansion.  A ``where`` (or
``cond``) whose predicate compares differentiated values that are equal at
``t = 0`` may hold at ``t = 0`` alone; where its branches' coefficients differ
they are NaN instead of the taken branch's (so an eager call raises): this is
the case of ``jnp.sinc`` and ``jax.scipy.special.xlogy`` at 0, whose custom
rules exist for that reason; ``method="jacfwd"`` uses those rules.  Loops,
sorting, reductions by ``max``/``min``, linear algebra (``solve``, ``eigh``,
...) and complex values have no rule when they act on differentiated values:
a function on the derivative path that needs one raises
``NotImplementedError`` naming the primitive; pass ``method="jacfwd"`` then.
Literal integer-valued powers (``y ** 2.0``) are expanded as products, finite at
``y = 0``.

**Accuracy.**  High derivatives of the translation are small differences of
large terms (:math:`T^{(k)} = M_A^{(k)} - \sum_j \binom{k}{j} R^{(k-j)} M_B^{(j)}`,
and :math:`R^{(k)}` grows with the spin), so their relative accuracy degrades
with ``order`` faster than that of :math:`\omega` and :math:`R`.
"""

from __future__ import annotations

import functools
import math
import operator
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._contact.curve_pair import Contact, _check_contact, kinematics_unchecked
from .._drives.along_curves import Sigma, sigma_function, state_rates
from .._geometry.so3 import vee
from .._taylor_engine import derivative_series, expand_mask, ode_series, shift_series

Array = jax.Array

METHODS = ("taylor", "jacfwd")


# ----------------------------------------------------------------------------------------------
# The rolling motion
# ----------------------------------------------------------------------------------------------


class MotionDerivatives(NamedTuple):
    """Value and time derivatives at ``t = 0`` along the rolling motion; axis 0 is the order ``k``.

    Attributes:
        state: ``(order + 1, 2)``, :math:`d^k/dt^k` of ``[t_fixed, t_moving]``.
        omega: ``(order + 1, 3)``, of B's angular velocity (16), in A's coordinates.
        rotation: ``(order + 1, 3, 3)``, of B's rotation :math:`R = F_A F_B^\\top`.
        translation: ``(order + 1, 3)``, of :math:`T = M_A - R M_B` (``x_A = R x_B + T``).

    Under ``jax.vmap`` every field gains the batch axes in front.
    """

    state: Array
    omega: Array
    rotation: Array
    translation: Array


def _factorials(n1: int, dtype: Any) -> np.ndarray:
    return np.array([math.factorial(k) for k in range(n1)], dtype=np.dtype(dtype))


def _to_derivatives(coeffs: Array) -> Array:
    n1 = coeffs.shape[0]
    return coeffs * expand_mask(_factorials(n1, coeffs.dtype), coeffs.ndim)


def _pose(contact: Contact, sigma: Callable[[Array], Array]) -> Callable[[Array, Array], tuple]:
    def pose(t: Array, y: Array) -> tuple[Array, Array, Array]:
        kin = kinematics_unchecked(contact, y, sigma(t))
        return kin.omega, kin.rotation, kin.translation

    return pose


def _rates(contact: Contact, sigma: Callable[[Array], Array]) -> Callable[[Array, Array], Array]:
    return lambda t, y: state_rates(contact, sigma, t, y)


def _rates_and_pose(contact: Contact, sigma: Callable[[Array], Array], with_omega: bool) -> Callable:
    """``(t, y) -> (dy/dt, (omega, R, T))`` (or ``(R, T)`` without omega): the state ODE and B's pose,
    sharing the frame computation; the function :func:`ode_series` expands."""

    def fn(t: Array, y: Array) -> tuple[Array, tuple]:
        kin = kinematics_unchecked(contact, y, sigma(t))
        pose = (kin.rotation, kin.translation)
        return kin.rates, ((kin.omega, *pose) if with_omega else pose)

    return fn


# Up to this order the coefficients are computed by straight-line code (``ode_series(unroll=True)``)
# and omega is expanded from (16) directly; above it, by the one-loop engine with omega read off
# the rotation.  The straight-line program runs faster at these orders and compiles as fast; from
# the next order on its compile time grows with the order while the loop's does not
# (benchmarks/README.md).
_UNROLL_MAX_ORDER = 2


def _motion_taylor(contact: Contact, state: Array, sigma: Callable, order: int) -> MotionDerivatives:
    t0 = jnp.zeros((), state.dtype)
    if order <= _UNROLL_MAX_ORDER:
        y, (omega, rotation, translation) = ode_series(_rates_and_pose(contact, sigma, True), t0, state, order + 1,
                                                       unroll=True)
        return MotionDerivatives(*(_to_derivatives(c) for c in (y, omega, rotation, translation)))
    # omega^(k) comes from R^(k+1) (below), so the pose is expanded to one order more.
    n1 = order + 2
    y, (rotation, translation) = ode_series(_rates_and_pose(contact, sigma, False), t0, state, n1)
    # [omega]_x = dR/dt R^T: the definition of B's angular velocity, which (16) evaluates
    # (see rolljax._contact.curve_pair); a smaller traced function than (16), whose invariants need second
    # derivatives of the surfaces (faster, benchmarks/README.md).  The tests compare both.
    r = rotation[: order + 1]
    omega = vee(jnp.einsum("jab,jkcb->kac", derivative_series(rotation)[: order + 1], shift_series(r)))
    return MotionDerivatives(*(_to_derivatives(c) for c in (y[: order + 1], omega, r, translation[: order + 1])))


def _all_derivatives(fn: Callable[[Array], Any], order: int) -> Callable[[Array], list]:
    """``t -> [fn(t), fn'(t), ..., fn^(order)(t)]`` by nested forward mode (scalar ``t``).

    Each level is ``jax.jacfwd`` of the one below in ``t``; as ``t`` is a scalar that is a
    ``jax.jvp`` with unit tangent, written so: the same computation without jacfwd's vmap over a
    one-element basis, which compiles slower (benchmarks/README.md).
    Only the top level is differentiated again; the lower ones ride along as auxiliary outputs.
    """
    if order == 0:
        return lambda t: [fn(t)]
    lower = _all_derivatives(fn, order - 1)

    def derivatives(t: Array) -> list:
        split = lambda d: (d[-1], d)  # noqa: E731
        _, top, below = jax.jvp(lambda s: split(lower(s)), (t,), (jnp.ones_like(t),), has_aux=True)
        return below + [top]

    return derivatives


def _stack(levels: list) -> Any:
    return jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *levels)


def _motion_jacfwd(contact: Contact, state: Array, sigma: Callable, order: int) -> MotionDerivatives:
    dtype = state.dtype
    rates = _rates(contact, sigma)

    def field(z: Array) -> Array:  # the autonomous field F = (1, f) on z = (t, y)
        return jnp.concatenate([jnp.ones((1,), dtype), rates(z[0], z[1:])])

    lie = [lambda z: rates(z[0], z[1:])]  # y^(k) = (L_F)^(k-1) f
    for _ in range(order - 1):
        lie.append(lambda z, g=lie[-1]: jax.jvp(g, (z,), (field(z),))[1])
    z0 = jnp.concatenate([jnp.zeros((1,), dtype), state])
    ys = [state] + [g(z0) for g in lie[:order]]
    fact = _factorials(order + 1, dtype)

    def polynomial(t: Array) -> Array:  # the state's Taylor polynomial: exact derivatives at 0
        return functools.reduce(operator.add, [ys[k] * (t**k / fact[k]) for k in range(order + 1)])

    pose = _pose(contact, sigma)
    levels = _all_derivatives(lambda t: pose(t, polynomial(t)), order)(jnp.zeros((), dtype))
    omega, rotation, translation = _stack(levels)
    return MotionDerivatives(jnp.stack(ys), omega, rotation, translation)


_METHOD_FUNCTIONS = {"taylor": _motion_taylor, "jacfwd": _motion_jacfwd}


# Jitted with the contact, a callable sigma, the order and the method static (as rolljax.roll
# does): an eager call then compiles once per (contact, sigma, order, method) and is cached,
# instead of dispatching the primal pass op by op.  Under an outer jit or vmap it is inlined.
@functools.partial(jax.jit, static_argnums=(0, 1, 4, 5))
def _derivatives(contact: Contact, sigma: Callable | None, state: Array, sigma_value: Array, order: int,
                 method: str) -> MotionDerivatives:
    sigma_fn = sigma_function(sigma if sigma is not None else sigma_value)
    return _METHOD_FUNCTIONS[method](contact, state, sigma_fn, order)


def _check_order(order: Any) -> int:
    return _checks.static_int(order, "order", minimum=0)


def _check_method(method: Any) -> str:
    if method not in METHODS:
        raise ValueError(f"`method` must be one of {', '.join(map(repr, METHODS))}, got {method!r}.")
    return method


def motion_derivatives(contact: Contact, state: Array, sigma: Sigma, order: int,
                       method: str = "taylor") -> MotionDerivatives:
    r"""Value and first ``order`` time derivatives at ``t = 0`` of the state, omega and B's pose.

    Along the rolling motion from ``state`` at ``t = 0`` (the state ODE of
    :func:`rolljax.roll`, from the no-slip pairing ``s = s'``), returns

    * ``state[k]`` :math:`= y^{(k)}(0)` for :math:`\dot y = \sigma(t)[1/|L_t|, 1/|L'_t|]`;
    * ``omega[k]`` :math:`= \omega^{(k)}(0)`, :math:`\omega = \sigma(-\tau_g^* e_1 + k_n^* e_2 - k_g^* e_3)`
      (eqs. 11, 16): ``omega[1]`` is the angular acceleration, the derivative of
      (16) with the Darboux equations (1) and :math:`\dot\sigma`;
    * ``rotation[k]``, ``translation[k]``: of :math:`R = F_A F_B^\top` and
      :math:`T = M_A - R M_B`; ``rotation[1] = [omega[0]]_x rotation[0]``.

    Args:
        contact: a :class:`~rolljax.Contact`.
        state: ``(2,)``, the contact state ``[t_fixed, t_moving]`` at ``t = 0``.
        sigma: the rolling speed ``ds/dt``: a number, or a function ``sigma(t) -> ()``
            of time (its derivatives at 0 enter exactly).
        order: the highest derivative, a static Python int ``>= 0``.
        method: ``"taylor"`` (default; compile time independent of ``order``,
            orders 20 and beyond) or ``"jacfwd"`` (nested ``jax.jacfwd``, the
            reference; exponential in ``order``).  See the module docstring.

    Returns:
        :class:`MotionDerivatives` ``(state, omega, rotation, translation)``, each
        with a leading axis of length ``order + 1``.  ``jax.jit`` and ``jax.vmap``
        (over ``state``) apply; ``contact`` and callable ``sigma`` are static.

    Raises:
        ValueError: on a wrong ``order``, ``method`` or shape; when called eagerly,
            also when the result is not finite (a singular point of a curve).
        NotImplementedError: when a function on the derivative path uses a
            primitive the method has no rule for (the message names it).

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> d = rolljax.motion_derivatives(disk, [0.0, 0.0], 1.0, order=2)
        >>> [float(x) for x in d.omega[0]]   # sigma (e2 / R + k e3)
        [0.0, 0.5, 0.5]
        >>> [float(x) for x in d.omega[1]]   # e2 turns at sigma k: d e2/dt = -sigma k e1
        [-0.25, 0.0, 0.0]
    """
    _check_contact(contact)
    state = _checks.as_state(state)
    order = _check_order(order)
    method = _check_method(method)
    sigma_fn, sigma_value = _checks.split_time_function(sigma, "sigma", (), state.dtype)
    result = _checks.call_cached(_derivatives, (0, 1, 4, 5), contact, sigma_fn, state, sigma_value, order, method)
    if _checks.is_concrete(result):
        leaves = [np.asarray(x) for x in result]
        if not all(np.all(np.isfinite(x)) for x in leaves):
            raise ValueError(
                f"the derivatives of the motion at state {np.asarray(state)} are not finite: a curve has "
                "zero speed or a singular normal there, sigma(t) is not finite, or a function on the "
                f"derivative path is not differentiable to order {order} at that point (or, with method='taylor', "
                "switches branch there, as jnp.sinc at 0 does: method='jacfwd' uses its custom rule)."
            )
    return result


def point_derivatives(contact: Contact, state: Array, sigma: Sigma, point: Array, order: int,
                      method: str = "taylor") -> Array:
    r"""Value and first ``order`` time derivatives of a point fixed in B, in A's coordinates.

    The point is :math:`x_A(t) = R(t)\,x_B + T(t)`, so
    :math:`x_A^{(k)} = R^{(k)} x_B + T^{(k)}` with the derivatives of
    :func:`motion_derivatives`.  Entry 1 is the velocity (12),
    :math:`\omega \times (x_A - M)`; entry 2 the acceleration, and so on.

    Args:
        contact: a :class:`~rolljax.Contact`.
        state: ``(2,)``, the contact state at ``t = 0``.
        sigma: the rolling speed, a number or a function of time.
        point: ``(3,)``, the point in **B's** coordinates.
        order: the highest derivative, a static Python int ``>= 0``.
        method: as for :func:`motion_derivatives`.

    Returns:
        ``(order + 1, 3)``.

    Example:
        >>> import rolljax
        >>> disk = rolljax.examples.disk_on_plane(radius=2.0, curvature=0.5)
        >>> x = rolljax.point_derivatives(disk, [0.0, 0.0], 1.0, [0.0, 0.0, 0.0], order=2)
        >>> [float(v) for v in x[1]], [float(v) for v in x[2]]   # the centre: sigma e1, sigma^2 k e2
        ([1.0, 0.0, 0.0], [0.0, 0.5, 0.0])
    """
    point = _checks.check_array_shape(point, "point", (3,))
    d = motion_derivatives(contact, state, sigma, order, method)
    return jnp.einsum("kij,j->ki", d.rotation, point.astype(d.rotation.dtype)) + d.translation
