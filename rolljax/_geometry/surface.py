r"""The geometry of one surface: a chart or a level set, one kernel for both.

A surface is either

* a **chart** ``surface(uv) -> (3,)``, a plain callable of ``uv`` of shape ``(2,)``, with
  unit normal ``orientation * normalize(S_u x S_v)``; its contact coordinates are ``uv``; or
* an :class:`ImplicitSurface` ``f``, the level set :math:`f(x) = 0` of a smooth
  :math:`f: \mathbb{R}^3 \to \mathbb{R}`, with unit normal
  ``orientation * grad f / |grad f|``; its contact coordinates are the point ``x`` itself.

:func:`local_geometry` gives, at contact coordinates on either kind, the point, the unit
normal ``n``, a tangent frame ``(t1, t2, n)`` (right-handed), the shape operator
:math:`S = -dn` in that frame (so that the normal curvature of a unit tangent ``w`` is
:math:`k_n(w) = \langle S w, w\rangle` and its geodesic torsion
:math:`\tau_g(w) = \langle S w, n\times w\rangle`, the Darboux equations (1) of Cui and Dai),
the map from frame components of a tangent vector to rates of the coordinates, and the
turning rate of ``t1`` about ``n`` along the motion (the connection).

**Charts.**  ``t1 = S_u/|S_u|``, ``t2 = n x t1``; with :math:`E, F, G` and :math:`L, M, N` the
first and second fundamental forms,
:math:`t_2 = x S_u + y S_v`, :math:`(x, y) = (t_2\cdot S_v)(-F, E)/(EG - F^2)`, and the shape
operator is :math:`[[L/E, (xL + yM)/\sqrt E], [\cdot, x^2L + 2xyM + y^2N]]`; ``t1`` turns about
``n`` at :math:`(S_{uu}\cdot t_2\,\dot u + S_{uv}\cdot t_2\,\dot v)/\sqrt E`.  A chart is
*singular* where :math:`|S_u\times S_v| \le \epsilon |S_u||S_v|` (a pole of a sphere's
latitude-longitude chart): no chart of a sphere avoids such a point, since every tangent
vector field on it vanishes somewhere (the hairy ball theorem).

**Level sets.**  With :math:`g = \nabla f` and :math:`H = \nabla^2 f`,
:math:`n = o\,g/|g|`, :math:`dn = o\,(I - nn^\top)H/|g|`, so in any orthonormal tangent
frame :math:`S_{ij} = -o\,t_i^\top H t_j/|g|` (the projected Hessian over :math:`|g|`).  The
tangent frame is built from the normal alone, by the branchless construction of Duff et al.
("Building an orthonormal basis, revisited", JCGT 6(1), 2017), which is defined for every
unit normal; nothing in rolljax's rates depends on which tangent frame is used.

Every result is pure JAX, forward-mode only (so it composes with the Taylor engine), and
batched with ``jax.vmap``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, Callable, NamedTuple, Union

import jax
import jax.numpy as jnp

from .. import _checks
from .vector import cross, dot, norm, unit

if TYPE_CHECKING:
    from typing_extensions import TypeIs  # typing.TypeIs from Python 3.13 on

Array = jax.Array
Chart = Callable[[Array], Array]


@dataclasses.dataclass(frozen=True)
class ImplicitSurface:
    r"""The surface :math:`f(x) = 0` of a smooth function :math:`f: \mathbb{R}^3 \to \mathbb{R}`.

    Its unit normal is ``orientation * grad f / |grad f|`` (``orientation`` is given where the
    surface is used, as for charts), so with the default ``+1`` it points towards increasing
    ``f``: outward for a signed distance that is negative inside.  ``f`` may be a signed distance,
    a polynomial or a small neural network; it needs two derivatives (by forward-mode autodiff),
    and ``grad f`` must not vanish on the surface.  Parameters enter by closure.  The catalogue in
    :mod:`rolljax.surfaces` has level-set versions of its sphere, ellipsoid, torus, plane and
    cylinder.

    Args:
        f: ``f(x) -> ()`` for ``x`` of shape ``(3,)``, in the body's coordinates.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> ball = rolljax.ImplicitSurface(lambda x: jnp.sum(x**2) - 4.0)  # radius 2, f < 0 inside
        >>> [round(float(v), 4) + 0.0 for v in rolljax.surface_normal(ball, jnp.array([0.0, 2.0, 0.0]))]
        [0.0, 1.0, 0.0]
    """

    f: Callable[[Array], Array]

    def __post_init__(self) -> None:
        _checks.check_callable(self.f, "f")


jax.tree_util.register_dataclass(ImplicitSurface, data_fields=[], meta_fields=["f"])

Surface = Union[Chart, ImplicitSurface]


class LocalGeometry(NamedTuple):
    """First- and second-order geometry of a surface at one contact point (see the module docstring).

    ``k`` is the number of contact coordinates: 2 (``uv``) on a chart, 3 (the point) on a level set.

    Attributes:
        point: ``(3,)``, the point, in the body's coordinates.
        jac: ``(3, k)``, d point / d coordinates (``[S_u, S_v]``; the identity on a level set).
        frame: ``(3, 3)``, columns ``t1, t2, n``.
        coords: ``(k, 2)``, column ``i`` = the coordinate rates of the unit tangent ``t_i``.
        shape: ``(2, 2)``, the shape operator ``S = -dn`` in ``(t1, t2)``, symmetric.
        connection: ``(k,)``, the turning rate of ``t1`` about ``n`` is ``connection . d coordinates/dt``.
        regular: ``()`` bool, False where the chart's ``S_u x S_v`` or the level set's ``grad f`` vanishes.
        conditioning: ``()``, ``sigma_min / sigma_max`` of ``[S_u, S_v]`` (1 for an orthonormal chart,
            0 at a pole); 1 on a regular level set.
    """

    point: Array
    jac: Array
    frame: Array
    coords: Array
    shape: Array
    connection: Array
    regular: Array
    conditioning: Array


def is_implicit(surface: Any) -> TypeIs[ImplicitSurface]:
    return isinstance(surface, ImplicitSurface)


def check_surface(surface: Any, name: str) -> None:
    """A chart (a callable) or an :class:`ImplicitSurface`; raise naming ``name`` otherwise."""
    if not (is_implicit(surface) or callable(surface)):
        raise TypeError(
            f"`{name}` must be callable (a chart `surface(uv) -> (3,)`) or a rolljax.ImplicitSurface, "
            f"got {type(surface).__name__} ({surface!r:.60})."
        )


def coordinate_size(surface: Surface) -> int:
    """2 for a chart (``uv``), 3 for a level set (the point)."""
    return 3 if is_implicit(surface) else 2


def level(surface: ImplicitSurface, name: str) -> Callable[[Array], Array]:
    """``surface.f`` with its output checked to be a floating scalar."""

    def f(x: Array) -> Array:
        return _checks.check_output_shape(surface.f(x), (), f"{name}.f")

    return f


def local_geometry(surface: Surface, x: Array, orientation: int, name: str) -> LocalGeometry:
    """The :class:`LocalGeometry` of ``surface`` at contact coordinates ``x`` (``uv`` or a point)."""
    if is_implicit(surface):
        return _implicit(level(surface, name), x, orientation)
    return _chart(surface, x, orientation, name)


def _chart(surface: Chart, uv: Array, orientation: int, name: str) -> LocalGeometry:
    # Written with 3-vector dot products only (no small matmuls), which XLA compiles faster.
    def point(x: Array) -> Array:
        return _checks.check_output_shape(surface(x), (3,), name)

    eu = jnp.array([1.0, 0.0], uv.dtype)
    ev = jnp.array([0.0, 1.0], uv.dtype)

    def partial(direction: Array) -> Callable[[Array], tuple[Array, Array]]:
        return lambda x: jax.jvp(point, (x,), (direction,))

    (p, su), (_, suu) = jax.jvp(partial(eu), (uv,), (eu,))
    (_, sv), (_, svv) = jax.jvp(partial(ev), (uv,), (ev,))
    _, (_, suv) = jax.jvp(partial(eu), (uv,), (ev,))
    cr = cross(su, sv)
    # same criterion as rolljax.surface_normal: |S_u x S_v| <= eps |S_u| |S_v|
    singular = norm(cr) <= _checks.machine_eps(cr.dtype) * norm(su) * norm(sv)
    n = orientation * unit(cr, singular)
    t1 = unit(su, singular)
    t2 = cross(n, t1)
    root_e = jnp.where(singular, 1.0, norm(su))
    e, f, g = dot(su, su), dot(su, sv), dot(sv, sv)
    det = e * g - f * f
    scale = dot(sv, t2) / jnp.where(singular, 1.0, det)
    x, y = -f * scale, e * scale
    ll, mm, nn = dot(suu, n), dot(suv, n), dot(svv, n)
    a = ll / (root_e * root_e)
    b = (x * ll + y * mm) / root_e
    c = x * x * ll + 2.0 * x * y * mm + y * y * nn
    shape = jnp.stack([jnp.stack([a, b]), jnp.stack([b, c])])
    coords = jnp.stack([jnp.stack([1.0 / root_e, x]), jnp.stack([jnp.zeros_like(x), y])])
    connection = jnp.stack([dot(suu, t2), dot(suv, t2)]) / root_e
    frame = jnp.stack([t1, t2, n], axis=-1)
    # sigma_min / sigma_max of [S_u, S_v] = sqrt(det I) / lambda_max(I)
    big = 0.5 * (e + g) + jnp.sqrt((0.5 * (e - g)) ** 2 + f * f)
    conditioning = jnp.where(singular, 0.0, jnp.sqrt(jnp.where(singular, 1.0, det)) / jnp.where(singular, 1.0, big))
    return LocalGeometry(p, jnp.stack([su, sv], axis=-1), frame, coords, shape, connection, ~singular, conditioning)


def tangent_frame(n: Array) -> tuple[Array, Array]:
    """Unit tangents ``(t1, t2)`` with ``(t1, t2, n)`` right-handed, for any unit ``n`` (Duff et al. 2017)."""
    nx, ny, nz = n[0], n[1], n[2]
    sign = jnp.where(nz >= 0, 1.0, -1.0).astype(n.dtype)
    a = -1.0 / (sign + nz)
    b = nx * ny * a
    t1 = jnp.stack([1.0 + sign * nx * nx * a, sign * b, -sign * nx])
    return t1, cross(n, t1)


def _implicit(f: Callable[[Array], Array], x: Array, orientation: int) -> LocalGeometry:
    grad = jax.jacfwd(f)  # forward mode: composes with the Taylor engine
    g, hess = grad(x), jax.jacfwd(grad)(x)
    size = norm(g)
    singular = size <= jnp.finfo(g.dtype).tiny
    safe = jnp.where(singular, 1.0, size)
    n = orientation * unit(g, singular)

    t1, t2 = tangent_frame(n)
    frame = jnp.stack([t1, t2, n], axis=-1)
    tangent = frame[:, :2]
    shape = -orientation * (tangent.T @ hess @ tangent) / safe
    shape = 0.5 * (shape + shape.T)
    # connection: d t1 = (d t1 / d n) dn, with dn = o (I - n n^T) H / |g|; kappa = t2 . d t1
    dn = orientation * (hess - jnp.outer(n, n @ hess)) / safe
    dt1_dn = jax.jacfwd(lambda m: tangent_frame(m)[0])(n)
    connection = (t2 @ dt1_dn) @ dn
    one = jnp.where(singular, 0.0, 1.0).astype(x.dtype)
    return LocalGeometry(x, jnp.eye(3, dtype=x.dtype), frame, tangent, shape, connection, ~singular, one)


def unit_normal(surface: Surface, x: Array, orientation: int, name: str) -> Array:
    """The unit normal alone (first derivatives only): ``o normalize(S_u x S_v)`` or ``o grad f / |grad f|``."""
    if is_implicit(surface):
        g = jax.jacfwd(level(surface, name))(x)
        return orientation * unit(g, norm(g) <= jnp.finfo(g.dtype).tiny)

    def point(y: Array) -> Array:
        return _checks.check_output_shape(surface(y), (3,), name)

    su = jax.jvp(point, (x,), (jnp.array([1.0, 0.0], x.dtype),))[1]
    sv = jax.jvp(point, (x,), (jnp.array([0.0, 1.0], x.dtype),))[1]
    cr = cross(su, sv)
    return orientation * unit(cr, norm(cr) <= _checks.machine_eps(cr.dtype) * norm(su) * norm(sv))


def project(surface: Surface, x: Array, name: str, iterations: int = 3) -> Array:
    r"""Put contact coordinates back on the surface: Newton steps :math:`x \leftarrow x - f\,g/|g|^2`.

    The identity for a chart (its points are on the surface by construction).  Each step squares
    the distance from the level set (quadratic convergence), so from the integrator's
    per-step drift three steps reach rounding.
    """
    if not is_implicit(surface):
        return x
    f = level(surface, name)

    def step(_: int, y: Array) -> Array:
        value, g = jax.value_and_grad(f)(y)
        sq = dot(g, g)
        ok = sq > 0
        return y - jnp.where(ok, value / jnp.where(ok, sq, 1.0), 0.0) * g

    return jax.lax.fori_loop(0, iterations, step, x)


def sym_eig2(m: Array) -> tuple[Array, Array, Array]:
    """Eigenvalues ``lo <= hi`` of a symmetric 2x2 matrix and the angle ``phi`` of ``hi``'s eigenvector.

    Closed form with safe square roots and a safe ``arctan2`` at the double eigenvalue (an
    umbilic), where ``phi = 0``: finite values and gradients everywhere.
    """
    a, b, c = m[0, 0], 0.5 * (m[0, 1] + m[1, 0]), m[1, 1]
    mean = 0.5 * (a + c)
    half = 0.5 * (a - c)
    sq = half * half + b * b
    tol = (_checks.machine_eps(m.dtype) * (jnp.abs(a) + jnp.abs(c) + 1.0)) ** 2
    umbilic = sq <= tol
    d = jnp.where(umbilic, 0.0, jnp.sqrt(jnp.where(umbilic, 1.0, sq)))
    phi = 0.5 * jnp.arctan2(jnp.where(umbilic, 0.0, 2.0 * b), jnp.where(umbilic, 1.0, a - c))
    return mean - d, mean + d, phi
