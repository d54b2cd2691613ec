"""An independent symbolic oracle for the Darboux frame, its invariants and contact kinematics.

Everything here is derived from first principles with sympy, from the definitions
only (nothing is taken from rolljax or from the paper's printed results):

* ``e1 = M'/|M'|``, ``e3 = n/|n|``, ``e2 = e3 x e1``, ``speed = |M'|`` (``' = d/dt``);
* ``kg = e1'.e2/speed``, ``kn = e1'.e3/speed``, ``tau_g = e2'.e3/speed``;
* the angular velocity of B relative to A in two independent ways: the paper's
  combination ``sigma(-tau_g* e1 + kn* e2 - kg* e3)`` with ``k* = k(B) - k(A)``,
  and -- not using that formula at all -- the axial vector of ``dR/dt R^T`` for the
  pose ``R = F_A F_B^T`` that makes the two frames coincide, with the no-slip
  rates ``dt_A/dt = sigma/speed_A``, ``dt_B/dt = sigma/speed_B``;
* the fundamental forms ``I = [[E, F], [F, G]]``, ``II = [[L, M], [M, N]]`` of a
  parametric surface and from them ``K = det II / det I``,
  ``H = (EN - 2FM + GL) / (2 det I)``, ``k1,2 = H +- sqrt(H^2 - K)``.

Surfaces and paths are re-written here from the formulas in the docstrings of
:mod:`rolljax.surfaces` / :mod:`rolljax.paths`, not imported.

Numerical evaluation: each expression set is lambdified once (with common
subexpression elimination) for the mpmath backend and evaluated at 30 significant
digits, then rounded to float64, so the oracle itself carries no float64
cancellation error.
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple, Sequence

import mpmath
import numpy as np
import sympy as sp

t = sp.Symbol("t", real=True)
u, v = sp.symbols("u v", real=True)

DPS = 30


# --------------------------------------------------------------------------- frames


class SymDarboux(NamedTuple):
    """Symbolic Darboux frame and invariants of a framed curve, as functions of ``param``."""

    param: sp.Symbol
    point: sp.Matrix
    e1: sp.Matrix
    e2: sp.Matrix
    e3: sp.Matrix
    speed: sp.Expr
    kg: sp.Expr
    kn: sp.Expr
    tau_g: sp.Expr

    def frame_matrix(self) -> sp.Matrix:
        """Columns e1, e2, e3."""
        return sp.Matrix.hstack(self.e1, self.e2, self.e3)


def _norm(vec: sp.Matrix) -> sp.Expr:
    return sp.sqrt(vec.dot(vec))


def darboux(point: sp.Matrix, normal: sp.Matrix, param: sp.Symbol = t) -> SymDarboux:
    """Darboux frame and invariants of the curve ``point(param)`` with surface normal ``normal(param)``."""
    point = sp.Matrix(point)
    normal = sp.Matrix(normal)
    dp = point.diff(param)
    speed = _norm(dp)
    e1 = dp / speed
    e3 = normal / _norm(normal)
    e2 = e3.cross(e1)
    de1 = e1.diff(param)
    de2 = e2.diff(param)
    kg = de1.dot(e2) / speed
    kn = de1.dot(e3) / speed
    tau_g = de2.dot(e3) / speed
    return SymDarboux(param, point, e1, e2, e3, speed, kg, kn, tau_g)


def axial(w: sp.Matrix) -> sp.Matrix:
    """The vector ``a`` with ``w = [a]_x`` for a skew 3x3 matrix (read off below the diagonal)."""
    return sp.Matrix([w[2, 1], w[0, 2], w[1, 0]])


class SymContact(NamedTuple):
    """Symbolic contact kinematics: omega (A's coordinates) two ways, and its frame components."""

    fixed: SymDarboux
    moving: SymDarboux
    sigma: sp.Symbol
    omega_darboux: sp.Matrix  # sigma(-tau* e1 + kn* e2 - kg* e3)
    omega_pose: sp.Matrix  # axial(dR/dt R^T), R = F_A F_B^T, no-slip rates
    omega_pose_frame: sp.Matrix  # F_A^T omega_pose


def contact(fixed: SymDarboux, moving: SymDarboux) -> SymContact:
    sigma = sp.Symbol("sigma", real=True)
    kg_s = moving.kg - fixed.kg
    kn_s = moving.kn - fixed.kn
    tg_s = moving.tau_g - fixed.tau_g
    omega_darboux = sigma * (-tg_s * fixed.e1 + kn_s * fixed.e2 - kg_s * fixed.e3)
    fa = fixed.frame_matrix()
    fb = moving.frame_matrix()
    rate_a = sigma / fixed.speed
    rate_b = sigma / moving.speed
    rdot = fa.diff(fixed.param) * rate_a * fb.T + fa * (fb.diff(moving.param) * rate_b).T
    rot = fa * fb.T
    omega_pose = axial(rdot * rot.T)
    omega_pose_frame = fa.T * omega_pose
    return SymContact(fixed, moving, sigma, omega_darboux, omega_pose, omega_pose_frame)


# --------------------------------------------------------------------------- surfaces and paths
#
# Written from the docstrings of rolljax.surfaces / rolljax.paths.  ``mod`` is
# ``sympy`` here; the path builders take it so the tests can build the same
# formula with ``jax.numpy`` for paths that rolljax.paths does not provide.


def sphere(r, center=(0, 0, 0)) -> sp.Matrix:
    c = sp.Matrix(center)
    return c + r * sp.Matrix([sp.sin(u) * sp.cos(v), sp.sin(u) * sp.sin(v), sp.cos(u)])


def cylinder(r) -> sp.Matrix:
    return sp.Matrix([r * sp.cos(u), r * sp.sin(u), v])


def torus(big_r, r) -> sp.Matrix:
    rho = big_r + r * sp.cos(v)
    return sp.Matrix([rho * sp.cos(u), rho * sp.sin(u), r * sp.sin(v)])


def ellipsoid(a, b, c) -> sp.Matrix:
    return sp.Matrix([a * sp.sin(u) * sp.cos(v), b * sp.sin(u) * sp.sin(v), c * sp.cos(u)])


def paraboloid(a, b) -> sp.Matrix:
    return sp.Matrix([u, v, (a * u**2 + b * v**2) / 2])


def graph(f: Callable) -> sp.Matrix:
    return sp.Matrix([u, v, f(u, v)])


def plane(origin, a, b) -> sp.Matrix:
    return sp.Matrix(origin) + u * sp.Matrix(a) + v * sp.Matrix(b)


def line_path(p0, d, param=t):
    return (p0[0] + param * d[0], p0[1] + param * d[1])


def circle_path(c, radius, rate=1, phase=0, param=t):
    ang = rate * param + phase
    return (c[0] + radius * sp.cos(ang), c[1] + radius * sp.sin(ang))


def bezier_path(cps, param=t):
    """Bernstein form ``sum_i C(n, i) t^i (1 - t)^(n - i) P_i``."""
    n = len(cps) - 1
    bern = [sp.binomial(n, i) * param**i * (1 - param) ** (n - i) for i in range(n + 1)]
    return (sum(b * p[0] for b, p in zip(bern, cps)), sum(b * p[1] for b, p in zip(bern, cps)))


def surface_normal(surf: sp.Matrix, orientation: int = 1) -> sp.Matrix:
    """``orientation * (S_u x S_v)`` (unnormalized; :func:`darboux` normalizes)."""
    return orientation * surf.diff(u).cross(surf.diff(v))


def curve_on_surface(surf: sp.Matrix, path, orientation: int = 1, param: sp.Symbol = t) -> SymDarboux:
    """The curve ``surf(path(param))`` with the normal ``orientation * S_u x S_v`` along it."""
    sub = {u: path[0], v: path[1]}
    point = surf.subs(sub, simultaneous=True)
    normal = surface_normal(surf, orientation).subs(sub, simultaneous=True)
    return darboux(point, normal, param)


class SymCurvatures(NamedTuple):
    first: sp.Matrix
    second: sp.Matrix
    normal: sp.Matrix
    gaussian: sp.Expr
    mean: sp.Expr
    disc_sq: sp.Expr  # H^2 - K = ((k1 - k2)/2)^2


def fundamental_forms(surf: sp.Matrix, orientation: int = 1) -> SymCurvatures:
    su, sv = surf.diff(u), surf.diff(v)
    n = surface_normal(surf, orientation)
    n = n / _norm(n)
    e, f, g = su.dot(su), su.dot(sv), sv.dot(sv)
    ll, mm, nn = surf.diff(u, 2).dot(n), surf.diff(u, v).dot(n), surf.diff(v, 2).dot(n)
    det1 = e * g - f**2
    gaussian = (ll * nn - mm**2) / det1
    mean = (e * nn - 2 * f * mm + g * ll) / (2 * det1)
    return SymCurvatures(sp.Matrix([[e, f], [f, g]]), sp.Matrix([[ll, mm], [mm, nn]]), n, gaussian, mean,
                         mean**2 - gaussian)


# --------------------------------------------------------------------------- numerics


def _flatten(exprs) -> list[sp.Expr]:
    out = []
    for e in exprs:
        if isinstance(e, sp.MatrixBase):
            out.extend(list(e))
        else:
            out.append(sp.sympify(e))
    return out


class Numeric:
    """``exprs`` (scalars and 3-vectors) lambdified once for mpmath; call with float64 arrays.

    ``f(*arrays)`` broadcasts the arrays against each other and returns a float64
    array of shape ``(n_points, n_flat_outputs)``, the outputs evaluated at
    :data:`DPS` significant digits.
    """

    def __init__(self, args: Sequence[sp.Symbol], exprs):
        self.args = list(args)
        flat = _flatten(exprs)
        self.n_out = len(flat)
        self._fn = sp.lambdify(self.args, flat, modules="mpmath", cse=True)

    def __call__(self, *values) -> np.ndarray:
        arrays = np.broadcast_arrays(*[np.asarray(x, dtype=np.float64) for x in values])
        flat = [a.ravel() for a in arrays]
        n = flat[0].size if flat else 1
        out = np.empty((n, self.n_out))
        with mpmath.workdps(DPS):
            for i in range(n):
                vals = self._fn(*[mpmath.mpf(float(a[i])) for a in flat])
                out[i] = [float(mpmath.re(x)) for x in vals]
        return out


def invariants_numeric(curve: SymDarboux, params: Sequence[sp.Symbol] = ()) -> Numeric:
    """Outputs: ``speed, kg, kn, tau_g, point(3), e1(3), e2(3), e3(3)``; args ``(*params, curve.param)``."""
    return Numeric(list(params) + [curve.param],
                   [curve.speed, curve.kg, curve.kn, curve.tau_g, curve.point, curve.e1, curve.e2, curve.e3])


# --------------------------------------------------------------------------- the paper's contacts


@functools.cache
def viviani_symbolic():
    """Sec. V-B from the problem statement only: the curves (25), (30) and normals (28), (33).

    Returns ``(contact, symbols)`` with symbols ``R, v0, theta, u``.
    """
    big_r = sp.Symbol("R", positive=True)
    v0 = sp.Symbol("v0", real=True)
    th = sp.Symbol("theta", real=True)
    uu = sp.Symbol("u_", real=True)
    fixed = darboux(big_r * sp.Matrix([sp.cos(th), sp.sin(th), 2 * sp.sin(th / 2)]),
                    sp.Matrix([sp.cos(th), sp.sin(th), 0]), th)
    moving = darboux(sp.Matrix([uu, v0, (uu**2 + v0**2) / 2]),
                     sp.Matrix([uu, v0, -1]) / sp.sqrt(uu**2 + v0**2 + 1), uu)
    return contact(fixed, moving), (big_r, v0, th, uu)


@functools.cache
def viviani_numeric():
    """Numeric oracles: ``fixed(R, theta)``, ``moving(v0, u)``, ``omega(R, v0, sigma, theta, u)``.

    ``omega`` outputs: omega_darboux(3), omega_pose(3), omega_pose_frame(3), and the difference
    omega_darboux - omega_pose(3) evaluated at full precision (before rounding to float64).
    """
    con, (big_r, v0, th, uu) = viviani_symbolic()
    fixed = invariants_numeric(con.fixed, [big_r])
    moving = invariants_numeric(con.moving, [v0])
    omega = Numeric([big_r, v0, con.sigma, th, uu], [con.omega_darboux, con.omega_pose, con.omega_pose_frame,
                                                     con.omega_darboux - con.omega_pose])
    return fixed, moving, omega


@functools.cache
def disk_symbolic():
    """Sec. V-A from the problem statement: a circle of curvature k on the plane (normal +z),
    the rim of an upright disk of radius R (normal towards the centre), both by arc length."""
    big_r = sp.Symbol("R", positive=True)
    k = sp.Symbol("k", nonzero=True, real=True)
    s = sp.Symbol("s", real=True)
    s2 = sp.Symbol("s2", real=True)
    fixed = darboux(sp.Matrix([sp.sin(k * s) / k, (1 - sp.cos(k * s)) / k, 0]), sp.Matrix([0, 0, 1]), s)
    line = darboux(sp.Matrix([s, 0, 0]), sp.Matrix([0, 0, 1]), s)
    a = s2 / big_r
    moving = darboux(big_r * sp.Matrix([sp.sin(a), 0, -sp.cos(a)]), sp.Matrix([-sp.sin(a), 0, sp.cos(a)]), s2)
    return contact(fixed, moving), contact(line, moving), (big_r, k, s, s2)
