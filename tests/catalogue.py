"""Catalogue surfaces with parameter boxes on which they are regular, and random paths.

Used by the identity tests: each case gives a surface and a box ``(lo, hi)`` of
``uv`` well away from singular points, so that random paths inside it are regular.
"""

import jax.numpy as jnp
import numpy as np

from rolljax import paths, surfaces


def _bezier_patch():
    grid = np.stack(np.meshgrid(np.linspace(0, 2, 4), np.linspace(0, 1.5, 3), indexing="ij"), -1)
    rng = np.random.default_rng(7)
    z = 0.3 * rng.standard_normal(grid.shape[:2])
    return surfaces.bezier_patch(jnp.asarray(np.concatenate([grid, z[..., None]], -1)))


def _profile(v):
    return jnp.stack([1.5 + 0.3 * jnp.sin(v), 0.8 * v])


SURFACES = {
    "plane": (lambda: surfaces.plane((0.1, -0.2, 0.3), (1.0, 0.2, 0.1), (0.3, 1.1, -0.2)), (-1.0, 1.0), (-1.0, 1.0)),
    "sphere": (lambda: surfaces.sphere(1.3, (0.2, 0.0, -0.1)), (0.4, 2.7), (-3.0, 3.0)),
    "cylinder": (lambda: surfaces.cylinder(0.7), (-3.0, 3.0), (-1.0, 1.0)),
    "cone": (lambda: surfaces.cone(0.6), (-3.0, 3.0), (0.5, 2.0)),
    "torus": (lambda: surfaces.torus(2.0, 0.7), (-3.0, 3.0), (-3.0, 3.0)),
    "ellipsoid": (lambda: surfaces.ellipsoid(1.5, 1.0, 0.7), (0.4, 2.7), (-3.0, 3.0)),
    "paraboloid": (lambda: surfaces.paraboloid(1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0)),
    "saddle": (lambda: surfaces.paraboloid(0.8, -1.3), (-1.0, 1.0), (-1.0, 1.0)),
    "revolution": (lambda: surfaces.surface_of_revolution(_profile), (-3.0, 3.0), (-1.5, 1.5)),
    "graph": (lambda: surfaces.graph(lambda x, y: 0.3 * jnp.sin(x) * jnp.cos(y) + 0.1 * x**2), (-1.0, 1.0), (-1.0, 1.0)),
    "bezier_patch": (_bezier_patch, (0.1, 0.9), (0.1, 0.9)),
}


def random_path(rng, box_u, box_v, kind=None):
    """A random regular path that stays in the box for t in [0, 1]."""
    lo = np.array([box_u[0], box_v[0]])
    hi = np.array([box_u[1], box_v[1]])
    span = hi - lo
    kind = kind or rng.choice(["line", "circle", "bezier"])
    if kind == "line":
        a = lo + span * rng.uniform(0.2, 0.4, 2)
        b = lo + span * rng.uniform(0.6, 0.8, 2)
        return paths.line(a, b - a)
    if kind == "circle":
        c = lo + span * rng.uniform(0.45, 0.55, 2)
        r = 0.3 * float(np.min(span)) * rng.uniform(0.5, 1.0)
        return paths.circle(c, r, rate=rng.uniform(1.0, 3.0), phase=rng.uniform(0, 6.28))
    pts = lo + span * (0.2 + 0.6 * rng.uniform(size=(4, 2)))
    return paths.bezier(pts)
