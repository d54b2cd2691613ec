# %% [markdown]
# # 02 · Darboux frames on the surface catalogue
#
# A curve on a surface carries the Darboux frame: e1 the unit tangent (red), e3 the unit surface
# normal (blue), e2 = e3 × e1 (green). rolljax computes it, and the invariants kg, kn, τg, by
# forward-mode autodiff of the curve and the normal; nothing is derived by hand. Every surface of
# `rolljax.surfaces` is a plain JAX function `surface(uv) -> (3,)`, every path `path(t) -> (2,)`.

# %%
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

jax.config.update("jax_enable_x64", True)
import rolljax  # noqa: E402 (after the x64 switch)
from rolljax import paths, plot, surfaces  # noqa: E402

np.set_printoptions(precision=3, suppress=True)

# %%
catalogue = {
    "sphere": (surfaces.sphere(1.0), (0.3, 2.8), (0, 2 * np.pi), paths.circle([1.5, 1.0], 0.6, rate=2 * np.pi)),
    "cylinder": (surfaces.cylinder(1.0), (0, 2 * np.pi), (-1, 1), paths.line([0.0, -0.8], [2.5, 1.0])),
    "cone": (surfaces.cone(0.5), (0, 2 * np.pi), (0.2, 2.0), paths.line([0.0, 0.4], [3.0, 0.9])),
    "torus": (surfaces.torus(2.0, 0.7), (0, 2 * np.pi), (0, 2 * np.pi), paths.line([0.0, 0.0], [2.0, 3.0])),
    "ellipsoid": (surfaces.ellipsoid(1.5, 1.0, 0.7), (0.3, 2.8), (0, 2 * np.pi), paths.line([0.5, 0.0], [1.5, 2.5])),
    "saddle": (surfaces.paraboloid(0.8, -1.3), (-1, 1), (-1, 1), paths.circle([0.0, 0.0], 0.7, rate=2 * np.pi)),
    "revolution": (surfaces.surface_of_revolution(lambda v: jnp.stack([1.2 + 0.4 * jnp.sin(2 * v), v])),
                   (0, 2 * np.pi), (-1.5, 1.5), paths.line([0.0, -1.2], [2.0, 2.4])),
    "graph": (surfaces.graph(lambda x, y: 0.4 * jnp.sin(2 * x) * jnp.cos(2 * y)), (-1, 1), (-1, 1),
              paths.bezier(jnp.array([[-0.9, -0.8], [-0.2, 1.2], [0.4, -1.0], [0.9, 0.7]]))),
    "bezier patch": (surfaces.bezier_patch(jnp.array([[[0, 0, 0], [0, 1, 0.5], [0, 2, 0]],
                                                      [[1, 0, 0.6], [1, 1, -0.6], [1, 2, 0.6]],
                                                      [[2, 0, 0], [2, 1, 0.5], [2, 2, 0]]], float)),
                     (0, 1), (0, 1), paths.line([0.1, 0.1], [0.8, 0.8])),
}
fig = plt.figure(figsize=(13, 12))
for k, (name, (surf, ur, vr, path)) in enumerate(catalogue.items()):
    ax = fig.add_subplot(3, 3, k + 1, projection="3d")
    plot.surface_patch(ax, surf, ur, vr, n=30, color="tab:gray", alpha=0.25)
    curve = rolljax.curve_on_surface(surf, path)
    plot.curve_with_frames(ax, curve, jnp.linspace(0, 1, 100), n_frames=5, scale=0.35, color="k")
    plot.set_equal_aspect(ax)
    ax.set_title(name)
fig.suptitle("Darboux frames: e1 red (tangent), e2 green, e3 blue (normal S_u x S_v)")
fig.tight_layout()
fig.savefig("figures/02_catalogue_frames.png", dpi=80)

# %% [markdown]
# ## kg, kn and τg against arc length
#
# A toroidal spiral on the torus (R = 2, r = 0.7), outward normal. Arc length by
# `rolljax.arc_length` (Gauss-Legendre quadrature of |dM/dt|).

# %%
torus = surfaces.torus(2.0, 0.7)
spiral = rolljax.curve_on_surface(torus, paths.line([0.0, 0.0], [1.0, 4.0]))
ts = jnp.linspace(0.0, 2 * np.pi, 400)
inv = jax.jit(jax.vmap(lambda t: rolljax.invariants(spiral, t)))(ts)
s = jax.jit(jax.vmap(lambda t: rolljax.arc_length(spiral, 0.0, t)))(ts)
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.plot(s, inv.kg, "tab:red", label="kg (geodesic curvature)")
ax.plot(s, inv.kn, "tab:green", label="kn (normal curvature)")
ax.plot(s, inv.tau_g, "tab:blue", label="τg (geodesic torsion)")
ax.set(xlabel="arc length s", ylabel="1 / length", title="Invariants along a toroidal spiral (u = t, v = 4t)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig("figures/02_spiral_invariants.png", dpi=100)


# %% [markdown]
# ## The identities, checked on screen
#
# For every curve above: the frame is orthonormal and right-handed; the Frenet curvature
# κ = |M' × M''| / |M'|³ equals √(kg² + kn²); Euler's formula kn = k1 cos²φ + k2 sin²φ and
# τg = (k2 − k1) sin φ cos φ hold with the principal curvatures and directions of
# `rolljax.surface_curvatures` (φ the angle from d1 to e1); and the Darboux equations (1),
# d e_i/ds = C e, hold for the frame's derivative taken by autodiff.

# %%
def identity_errors(surf, path, t):
    # the largest violation of each identity at the parameters t (jitted: one program per surface)
    curve = rolljax.curve_on_surface(surf, path)
    frame = jax.vmap(lambda x: rolljax.darboux_frame(curve, x))(t)
    inv = jax.vmap(lambda x: rolljax.invariants(curve, x))(t)
    F = frame.matrix()
    ortho = jnp.max(jnp.abs(jnp.einsum("nji,njk->nik", F, F) - jnp.eye(3)))
    d1 = jax.vmap(jax.jacfwd(curve.point))(t)
    d2 = jax.vmap(jax.jacfwd(jax.jacfwd(curve.point)))(t)
    kappa = jnp.linalg.norm(jnp.cross(d1, d2), axis=-1) / jnp.linalg.norm(d1, axis=-1) ** 3
    frenet = jnp.max(jnp.abs(jnp.hypot(inv.kg, inv.kn) - kappa))
    curv = jax.vmap(lambda x: rolljax.surface_curvatures(surf, path(x)))(t)
    c, sn = jnp.sum(frame.e1 * curv.d1, -1), jnp.sum(frame.e1 * curv.d2, -1)
    euler = jnp.max(jnp.abs(inv.kn - (curv.k1 * c**2 + curv.k2 * sn**2)))
    torsion = jnp.max(jnp.abs(inv.tau_g - (curv.k2 - curv.k1) * sn * c))
    dF = jax.vmap(jax.jacfwd(lambda x: rolljax.darboux_frame(curve, x)))(t)
    sp = inv.speed[:, None]
    darboux = jnp.max(jnp.abs(dF.e1 - sp * (inv.kg[:, None] * frame.e2 + inv.kn[:, None] * frame.e3)))
    return ortho, frenet, euler, torsion, darboux

t = jnp.linspace(0.05, 0.95, 50)
rows = []
for name, (surf, _, _, path) in catalogue.items():
    errors = jax.jit(identity_errors, static_argnums=(0, 1))(surf, path, t)
    rows.append((name, *map(float, errors)))
print(f"{'surface':14s} {'orthonorm.':>11s} {'Frenet':>11s} {'Euler kn':>11s} {'Euler τg':>11s} {'Darboux e1':>11s}")
for r in rows:
    print(f"{r[0]:14s} " + " ".join(f"{x:11.1e}" for x in r[1:]))
