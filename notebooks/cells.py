"""The source of each notebook, as (kind, text) cells; built and executed by build.py."""

NB01 = [
    ("md", r"""
# 01 · The paper's examples, reproduced (Cui and Dai 2010, Section V)

Body A is fixed, body B rolls on it without slipping. The contact curves are L on A
(normal **out of** A) and L' on B (normal **into** B); their Darboux frames coincide at the
contact, and both are traversed at the same rate of arc length σ = ds/dt. Then B's angular
velocity is eq. (16),

$$\omega = \sigma\,(-\tau_g^*\,e_1 + k_n^*\,e_2 - k_g^*\,e_3),\qquad k^* = k(B) - k(A)\ \text{(eq. 11)}.$$

rolljax computes the frames and invariants by forward-mode autodiff. This notebook puts them
next to the paper's closed forms, shows where the paper is wrong, and shows what the printed
formulas would do to the motion: make B slip.
"""),
    ("code", r"""
import jax, jax.numpy as jnp, numpy as np
import matplotlib.pyplot as plt
jax.config.update("jax_enable_x64", True)   # the notebook's choice; rolljax itself never sets it
import rolljax
from rolljax import examples, plot, surfaces
np.set_printoptions(precision=6, suppress=True)
"""),
    ("md", r"""
## V-A. A disk rolling upright on a plane curve

A is the plane (normal +z), L a circle of curvature k; B is a disk of radius R, L' its rim with
the normal towards the centre. The Darboux equations (18) and (19) give kg = k for L and
kn' = 1/R for L', everything else zero, so (16) reads

$$\omega = \sigma\,(e_2/R + k\,e_3).$$

The paper prints (20) as σ(e2/R − k e3): the spin has the wrong sign.
"""),
    ("code", r"""
R, k = 1.0, 0.5
disk = examples.disk_on_plane(R, k)
s = jnp.linspace(0.0, 3.0, 4)
states = jnp.stack([s, s], -1)               # arc length on both curves: s = s'
w = jax.vmap(lambda x: rolljax.angular_velocity_frame(disk, x, 1.0))(states)
print("omega along (e1, e2, e3) from autodiff, eq. (16):\n", w)
print("corrected closed form (0, 1/R, +k):", [0.0, 1 / R, k])
print("printed (20)          (0, 1/R, -k):", [0.0, 1 / R, -k], " <- ERRATUM")
"""),
    ("md", r"""
Which sign is right is settled by the motion. `rolljax.rolling_errors` integrates B as a rigid
body from its starting pose, with $\dot R = [\omega]_\times R$ and the velocity field of a body
turning about the contact point, and measures how far the frames part and how fast B slides
at the contact. With eq. (16) the errors stay at the integrator's accuracy; with the printed
(20) the disk turns the wrong way and slides.
"""),
    ("code", r"""
def printed_20(state, sigma):
    f = rolljax.darboux_frame(disk.fixed, state[0])
    return sigma * (f.e2 / R - k * f.e3)

good = rolljax.rolling_errors(disk, [0.0, 0.0], 1.0, duration=6.0, steps=300)
bad = rolljax.rolling_errors(disk, [0.0, 0.0], 1.0, duration=6.0, steps=300, omega=printed_20)
print(f"eq. (16):     max frame error {float(good.frame.max()):.1e}, max slip {float(good.slip.max()):.1e}")
print(f"printed (20): max frame error {float(bad.frame.max()):.1e}, max slip {float(bad.slip.max()):.1e}")

fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
ax = axes[0]
rim = jax.vmap(disk.moving.point)(jnp.linspace(0, 2 * np.pi * R, 60))
path = jax.vmap(disk.fixed.point)(jnp.linspace(0, 6.0, 100))
ax.plot(path[:, 0], path[:, 1], "k-", lw=2, label="L: the curve on the plane (k = 0.5)")
for e, color, name in ((good, "tab:blue", "eq. (16)"), (bad, "tab:red", "printed (20)")):
    for i in range(0, 301, 50):
        pts = rim @ np.asarray(e.rotation[i]).T + np.asarray(e.translation[i])
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=1, alpha=0.8, label=name if i == 0 else None)
ax.set_aspect("equal"); ax.set_xlabel("x"); ax.set_ylabel("y")
ax.set_title("Top view: the disk (rim) every 1 time unit")
ax.legend(fontsize=8, loc="lower left")
ax = axes[1]
ax.semilogy(good.time, good.slip + 1e-18, color="tab:blue", label="eq. (16)")
ax.semilogy(bad.time, bad.slip, color="tab:red", label="printed (20)")
ax.set_xlabel("time t"); ax.set_ylabel("slip speed at the contact / sigma"); ax.legend()
ax.set_title("Slip of the integrated motion")
fig.tight_layout(); fig.savefig("figures/01_disk_slip.png", dpi=100)
"""),
    ("md", r"""
The classical coordinates of (22) say the same thing, once corrected. With the heading θ of
the disk, e1 = cos θ i + sin θ j, e2 = −sin θ i + cos θ j and k = dθ/ds, the substitution (23)
into the corrected (20) gives ω = (dφ/dt)(−sin θ i + cos θ j) + (dθ/dt) k: the disk turns about its
axle e2, not about e1 as printed in (22), and it spins at +dθ/dt.

## V-B. A paraboloid rolling on a cylinder along Viviani's curve

A is a cylinder of radius R and L is Viviani's curve (25), where the cylinder meets a sphere
of radius 2R. B is the paraboloid z = (x² + y²)/2 and L' = (u, v0, (u² + v0²)/2), eq. (30), with
the paper's normals (28) and (33). The state is (θ, u).
"""),
    ("code", r"""
Rc, v0 = 1.0, 0.5
viviani = examples.viviani_paraboloid(Rc, v0)
theta = jnp.linspace(0.0, 4 * np.pi, 9)
u = jnp.linspace(-2.0, 2.0, 9)
inv_a = jax.vmap(lambda t: rolljax.invariants(viviani.fixed, t))(theta)
inv_b = jax.vmap(lambda t: rolljax.invariants(viviani.moving, t))(u)
cf = jax.vmap(lambda a, b: examples.viviani_paraboloid_closed_form(Rc, v0, a, b))(theta, u)
rel = lambda a, b: float(jnp.max(jnp.abs(a - b) / jnp.maximum(jnp.abs(b), 1.0)))
print("L on A:  max rel. difference autodiff vs (29):",
      rel(jnp.stack(inv_a[1:]), jnp.stack([cf.kg, cf.kn, cf.tau_g])))
print("L' on B: max rel. difference autodiff vs (34):",
      rel(jnp.stack(inv_b[1:]), jnp.stack([cf.kg_moving, cf.kn_moving, cf.tau_g_moving])))
print("ds/dtheta: autodiff vs R sqrt(1 + cos^2(theta/2)):", rel(inv_a.speed, cf.speed_fixed))
print("ds/dtheta: autodiff vs printed (26) R sqrt(1 + cos^2 theta):", rel(inv_a.speed, cf.speed_fixed_printed), " <- ERRATUM")
"""),
    ("code", r"""
th = jnp.linspace(0.0, 4 * np.pi, 400)
ia = jax.vmap(lambda t: rolljax.invariants(viviani.fixed, t))(th)
cfs = jax.vmap(lambda t: examples.viviani_paraboloid_closed_form(Rc, v0, t, 0.0))(th)
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
ax = axes[0]
ax.plot(th, ia.speed, "k-", lw=3, alpha=0.4, label="autodiff |dL/dθ|")
ax.plot(th, cfs.speed_fixed, "b--", label="R√(1+cos²(θ/2))  (corrected (26))")
ax.plot(th, cfs.speed_fixed_printed, "r:", label="R√(1+cos²θ)  (printed (26))")
ax.set_xlabel("θ"); ax.set_ylabel("ds/dθ"); ax.legend(fontsize=8); ax.set_title("The erratum in (26)")
ax = axes[1]
for name, a, b, c in (("kg", ia.kg, cfs.kg, "tab:red"), ("kn", ia.kn, cfs.kn, "tab:green"), ("τg", ia.tau_g, cfs.tau_g, "tab:blue")):
    ax.plot(th, a, color=c, lw=3, alpha=0.4, label=f"{name} autodiff")
    ax.plot(th, b, "k--", lw=0.8)
ax.set_xlabel("θ"); ax.set_ylabel("per unit arc length"); ax.legend(fontsize=8)
ax.set_title("Viviani's curve: autodiff (thick), (29) (dashed)")
fig.tight_layout(); fig.savefig("figures/01_viviani_invariants.png", dpi=100)
"""),
    ("md", r"""
Section V-B calls L' "a meridian". It is one only for v0 = 0: for v0 ≠ 0 the curve (30) is a
parabola in the plane y = v0, which does not contain the axis. A meridian of a surface of
revolution is a geodesic (kg = 0) and a line of curvature (τg = 0); (30) is neither:
"""),
    ("code", r"""
uu = jnp.linspace(-2, 2, 5)
for v in (0.0, 0.5):
    inv = jax.vmap(lambda t: rolljax.invariants(examples.viviani_paraboloid(Rc, v).moving, t))(uu)
    print(f"v0 = {v}: kg' = {np.asarray(inv.kg)}, tau_g' = {np.asarray(inv.tau_g)}")
"""),
    ("md", r"""
Now roll: σ = 1 + 0.3 sin t for t ∈ [0, 3] from (θ, u) = (0.3, 0.2). omega from autodiff matches
(35); integrating B from omega keeps the frames together and the contact from slipping.
"""),
    ("code", r"""
sigma = lambda t: 1.0 + 0.3 * jnp.sin(t)
traj = rolljax.roll(viviani, jnp.array([0.3, 0.2]), sigma, duration=3.0, steps=300)
w_frame = jax.vmap(lambda x: rolljax.angular_velocity_frame(viviani, x, 1.0))(traj.state)
cf = jax.vmap(lambda x: examples.viviani_paraboloid_closed_form(Rc, v0, x[0], x[1]))(traj.state)
print("omega/sigma vs (35), max rel. difference:", rel(w_frame, cf.omega_frame))
err = rolljax.rolling_errors(viviani, jnp.array([0.3, 0.2]), sigma, duration=3.0, steps=300)
print(f"rigid-body integration: max frame error {float(err.frame.max()):.1e}, "
      f"max gap {float(err.gap.max()):.1e}, max slip {float(err.slip.max()):.1e}")

fig, ax = plt.subplots(figsize=(6, 3.5))
for i, (name, c) in enumerate((("ω_x (roll about e1)", "tab:red"), ("ω_y (roll about e2)", "tab:green"), ("ω_z (spin about e3)", "tab:blue"))):
    ax.plot(traj.time, traj.sigma * w_frame[:, i], color=c, label=name)
ax.set_xlabel("time t"); ax.set_ylabel("rad / time"); ax.legend(fontsize=8)
ax.set_title("Example B: omega in the contact frame")
fig.tight_layout(); fig.savefig("figures/01_viviani_omega.png", dpi=100)
"""),
    ("md", r"""
The two bodies at three instants. With the paper's normal (33), B is the region *below* its
paraboloid, and in the pose that makes the frames coincide the patch of B passes through the
cylinder away from the contact point: the example is kinematic (the curves touch with coinciding
frames at the contact, but the bodies overlap elsewhere). The frames are drawn as red (e1),
green (e2), blue (e3) arrows.
"""),
    ("code", r"""
fig = plt.figure(figsize=(7, 6))
ax = fig.add_subplot(projection="3d")
plot.surface_patch(ax, surfaces.cylinder(Rc), (0, 2 * np.pi), (-0.5, 2.5), color="tab:gray")
plot.curve_with_frames(ax, viviani.fixed, jnp.linspace(traj.state[0, 0], traj.state[-1, 0], 80), n_frames=4, scale=0.4, color="tab:orange", label="L on A")
for i, color in zip((0, 150, 300), ("tab:blue", "tab:purple", "tab:red")):
    pose = (traj.rotation[i], traj.translation[i])
    ub = float(traj.state[i, 1])
    plot.surface_patch(ax, surfaces.paraboloid(1.0, 1.0), (ub - 0.5, ub + 0.5), (v0 - 0.5, v0 + 0.5), n=12, pose=pose, color=color, alpha=0.3)
    plot.curve_with_frames(ax, viviani.moving, jnp.linspace(ub - 0.5, ub + 0.5, 20), pose=pose, color=color, label=f"L' at t = {float(traj.time[i]):.1f}")
plot.set_equal_aspect(ax); ax.legend(fontsize=8, loc="upper left")
ax.set_title("Example B: B's patch near the contact, posed by rolljax.roll")
fig.tight_layout(); fig.savefig("figures/01_viviani_bodies.png", dpi=100)
"""),
]


NB02 = [
    ("md", r"""
# 02 · Darboux frames on the surface catalogue

A curve on a surface carries the Darboux frame: e1 the unit tangent (red), e3 the unit surface
normal (blue), e2 = e3 × e1 (green). rolljax computes it, and the invariants kg, kn, τg, by
forward-mode autodiff of the curve and the normal; nothing is derived by hand. Every surface of
`rolljax.surfaces` is a plain JAX function `surface(uv) -> (3,)`, every path `path(t) -> (2,)`.
"""),
    ("code", r"""
import jax, jax.numpy as jnp, numpy as np
import matplotlib.pyplot as plt
jax.config.update("jax_enable_x64", True)
import rolljax
from rolljax import surfaces, paths, plot
np.set_printoptions(precision=3, suppress=True)
"""),
    ("code", r"""
catalogue = {
    "sphere": (surfaces.sphere(1.0), (0.3, 2.8), (0, 2 * np.pi), paths.circle([1.5, 1.0], 0.6, rate=2 * np.pi)),
    "cylinder": (surfaces.cylinder(1.0), (0, 2 * np.pi), (-1, 1), paths.line([0.0, -0.8], [2.5, 1.0])),
    "cone": (surfaces.cone(0.5), (0, 2 * np.pi), (0.2, 2.0), paths.line([0.0, 0.4], [3.0, 0.9])),
    "torus": (surfaces.torus(2.0, 0.7), (0, 2 * np.pi), (0, 2 * np.pi), paths.line([0.0, 0.0], [2.0, 3.0])),
    "ellipsoid": (surfaces.ellipsoid(1.5, 1.0, 0.7), (0.3, 2.8), (0, 2 * np.pi), paths.line([0.5, 0.0], [1.5, 2.5])),
    "saddle": (surfaces.paraboloid(0.8, -1.3), (-1, 1), (-1, 1), paths.circle([0.0, 0.0], 0.7, rate=2 * np.pi)),
    "revolution": (surfaces.surface_of_revolution(lambda v: jnp.stack([1.2 + 0.4 * jnp.sin(2 * v), v])), (0, 2 * np.pi), (-1.5, 1.5), paths.line([0.0, -1.2], [2.0, 2.4])),
    "graph": (surfaces.graph(lambda x, y: 0.4 * jnp.sin(2 * x) * jnp.cos(2 * y)), (-1, 1), (-1, 1), paths.bezier(jnp.array([[-0.9, -0.8], [-0.2, 1.2], [0.4, -1.0], [0.9, 0.7]]))),
    "bezier patch": (surfaces.bezier_patch(jnp.array([[[0, 0, 0], [0, 1, 0.5], [0, 2, 0]], [[1, 0, 0.6], [1, 1, -0.6], [1, 2, 0.6]], [[2, 0, 0], [2, 1, 0.5], [2, 2, 0]]], float)), (0, 1), (0, 1), paths.line([0.1, 0.1], [0.8, 0.8])),
}
fig = plt.figure(figsize=(13, 12))
for k, (name, (surf, ur, vr, path)) in enumerate(catalogue.items()):
    ax = fig.add_subplot(3, 3, k + 1, projection="3d")
    plot.surface_patch(ax, surf, ur, vr, n=30, color="tab:gray", alpha=0.25)
    curve = rolljax.curve_on_surface(surf, path)
    plot.curve_with_frames(ax, curve, jnp.linspace(0, 1, 100), n_frames=5, scale=0.35, color="k")
    plot.set_equal_aspect(ax); ax.set_title(name)
fig.suptitle("Darboux frames: e1 red (tangent), e2 green, e3 blue (normal S_u x S_v)")
fig.tight_layout(); fig.savefig("figures/02_catalogue_frames.png", dpi=80)
"""),
    ("md", r"""
## kg, kn and τg against arc length

A toroidal spiral on the torus (R = 2, r = 0.7), outward normal. Arc length by
`rolljax.arc_length` (Gauss-Legendre quadrature of |dM/dt|).
"""),
    ("code", r"""
torus = surfaces.torus(2.0, 0.7)
spiral = rolljax.curve_on_surface(torus, paths.line([0.0, 0.0], [1.0, 4.0]))
ts = jnp.linspace(0.0, 2 * np.pi, 400)
inv = jax.jit(jax.vmap(lambda t: rolljax.invariants(spiral, t)))(ts)
s = jax.jit(jax.vmap(lambda t: rolljax.arc_length(spiral, 0.0, t)))(ts)
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.plot(s, inv.kg, "tab:red", label="kg (geodesic curvature)")
ax.plot(s, inv.kn, "tab:green", label="kn (normal curvature)")
ax.plot(s, inv.tau_g, "tab:blue", label="τg (geodesic torsion)")
ax.set_xlabel("arc length s"); ax.set_ylabel("1 / length"); ax.legend(fontsize=8)
ax.set_title("Invariants along a toroidal spiral (u = t, v = 4t)")
fig.tight_layout(); fig.savefig("figures/02_spiral_invariants.png", dpi=100)
"""),
    ("md", r"""
## The identities, checked on screen

For every curve above: the frame is orthonormal and right-handed; the Frenet curvature
κ = |M' × M''| / |M'|³ equals √(kg² + kn²); Euler's formula kn = k1 cos²φ + k2 sin²φ and
τg = (k2 − k1) sin φ cos φ hold with the principal curvatures and directions of
`rolljax.surface_curvatures` (φ the angle from d1 to e1); and the Darboux equations (1),
d e_i/ds = C e, hold for the frame's derivative taken by autodiff.
"""),
    ("code", r"""
def identity_errors(surf, path, t):
    # the largest violation of each identity at the parameters t (jitted: one program per surface)
    curve = rolljax.curve_on_surface(surf, path)
    frame = jax.vmap(lambda x: rolljax.darboux_frame(curve, x))(t)
    inv = jax.vmap(lambda x: rolljax.invariants(curve, x))(t)
    F = frame.matrix()
    ortho = jnp.max(jnp.abs(jnp.einsum("nji,njk->nik", F, F) - jnp.eye(3)))
    d1 = jax.vmap(jax.jacfwd(curve.point))(t); d2 = jax.vmap(jax.jacfwd(jax.jacfwd(curve.point)))(t)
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
for name, (surf, ur, vr, path) in catalogue.items():
    errors = jax.jit(lambda t: identity_errors(surf, path, t))(t)
    rows.append((name, *map(float, errors)))
print(f"{'surface':14s} {'orthonorm.':>11s} {'Frenet':>11s} {'Euler kn':>11s} {'Euler τg':>11s} {'Darboux e1':>11s}")
for r in rows:
    print(f"{r[0]:14s} " + " ".join(f"{x:11.1e}" for x in r[1:]))
"""),
]

NB03 = [
    ("md", r"""
# 03 · Rolling motion: B rolling on A

`rolljax.roll` integrates the contact state (the no-slip pairing s = s' of the two curves) and
poses B so that the Darboux frames coincide; omega is eq. (16). Here a ball of radius 0.4 rolls,
spinning, on the outside of a torus (R = 2, r = 0.7): the contact curve on the torus is a spiral,
the one on the ball a wavy line around its equator, so their geodesic curvatures differ and the
ball spins about the common normal.
"""),
    ("code", r"""
import jax, jax.numpy as jnp, numpy as np
import matplotlib.pyplot as plt
jax.config.update("jax_enable_x64", True)
import rolljax
from rolljax import examples, surfaces, plot

contact = examples.sphere_on_torus()
traj = rolljax.roll(contact, jnp.array([0.0, 0.0]), 1.0, duration=3.0, steps=300)
err = rolljax.rolling_errors(contact, jnp.array([0.0, 0.0]), 1.0, duration=3.0, steps=300)
print(f"B integrated from omega: max frame error {float(err.frame.max()):.1e}, max slip {float(err.slip.max()):.1e}")
"""),
    ("code", r"""
torus, ball = surfaces.torus(2.0, 0.7), surfaces.sphere(0.4)
fig = plt.figure(figsize=(12, 4.2))
for k, i in enumerate((0, 100, 200, 300)):
    ax = fig.add_subplot(1, 4, k + 1, projection="3d")
    plot.bodies(ax, torus, ((-0.3, 1.6), (-0.5, 2.6)), ball, ((0.05, np.pi - 0.05), (0, 2 * np.pi)),
                (traj.rotation[i], traj.translation[i]), n=20)
    plot.curve_with_frames(ax, contact.fixed, traj.state[: i + 1, 0] if i else traj.state[:2, 0], color="tab:orange")
    plot.curve_with_frames(ax, contact.moving, jnp.linspace(0, 2 * np.pi / 0.8, 120), pose=(traj.rotation[i], traj.translation[i]), color="tab:purple", linewidth=1)
    ax.set_xlim(0.5, 2.9); ax.set_ylim(-0.4, 2.0); ax.set_zlim(-0.5, 1.9); ax.set_box_aspect((1, 1, 1))
    ax.set_title(f"t = {float(traj.time[i]):.1f}"); ax.set_xlabel("x"); ax.set_ylabel("y"); ax.set_zlabel("z")
fig.suptitle("Ball (blue) spin-rolling on a torus (grey): contact path on A (orange), curve L' on B (purple)")
fig.tight_layout(); fig.savefig("figures/03_sphere_on_torus_frames.png", dpi=80)
"""),
    ("code", r"""
plot.animate("figures/03_sphere_on_torus.gif", traj, torus, ((-0.3, 1.6), (-0.5, 2.6)), ball,
             ((0.05, np.pi - 0.05), (0, 2 * np.pi)), contact=contact, every=10, fps=10, figsize=(4.5, 4.5),
             limits=[(0.5, 2.9), (-0.4, 2.0), (-0.5, 1.9)], title="ball on torus,")
"""),
    ("md", r"""
## omega, its roll and its spin

`rolljax.angular_velocity_frame` gives omega's components along (e1, e2, e3) of the contact frame;
`rolljax.roll_and_spin` splits omega into the tangential (roll) and normal (spin) parts.
"""),
    ("code", r"""
w = jax.vmap(lambda s: rolljax.angular_velocity_frame(contact, s, 1.0))(traj.state)
roll, spin = jax.vmap(lambda s: rolljax.roll_and_spin(contact, s, 1.0))(traj.state)
fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
for i, (name, c) in enumerate((("ω_x (about e1)", "tab:red"), ("ω_y (about e2)", "tab:green"), ("ω_z (spin, e3)", "tab:blue"))):
    axes[0].plot(traj.time, w[:, i], color=c, label=name)
axes[0].set_xlabel("time t"); axes[0].set_ylabel("rad / time"); axes[0].legend(fontsize=8); axes[0].set_title("omega in the contact frame")
axes[1].plot(traj.time, jnp.linalg.norm(roll, axis=-1), label="|roll| (tangential part)")
axes[1].plot(traj.time, jnp.linalg.norm(spin, axis=-1), label="|spin| (normal part)")
axes[1].plot(traj.time, jnp.linalg.norm(traj.omega, axis=-1), "k--", lw=0.8, label="|omega|")
axes[1].set_xlabel("time t"); axes[1].legend(fontsize=8); axes[1].set_title("roll and spin")
fig.tight_layout(); fig.savefig("figures/03_omega_parts.png", dpi=100)
"""),
    ("md", r"""
The same for the paper's example B (Sec. V-B) with σ = 1 + 0.3 sin t: the rolling speed varies,
and omega scales with it.
"""),
    ("code", r"""
viviani = examples.viviani_paraboloid(1.0, 0.5)
tb = rolljax.roll(viviani, jnp.array([0.3, 0.2]), lambda t: 1 + 0.3 * jnp.sin(t), duration=3.0, steps=300)
wb = jax.vmap(lambda s, g: rolljax.angular_velocity_frame(viviani, s, g))(tb.state, tb.sigma)
fig, ax = plt.subplots(figsize=(6, 3.3))
for i, c in enumerate(("tab:red", "tab:green", "tab:blue")):
    ax.plot(tb.time, wb[:, i], color=c, label=["ω_x", "ω_y", "ω_z (spin)"][i])
ax.plot(tb.time, tb.sigma, "k:", label="σ")
ax.set_xlabel("time t"); ax.legend(fontsize=8); ax.set_title("Example B: omega with σ = 1 + 0.3 sin t")
fig.tight_layout(); fig.savefig("figures/03_viviani_omega.png", dpi=100)
"""),
]

NB06 = [
    ("md", r"""
# 06 · Batching: a million contact states in one call

Every rolljax function takes one contact state; `jax.vmap` makes it a batch and `jax.jit` compiles
the batch into a few loop fusions. Shape parameters batch the same way, by building the contact
inside the mapped function.
"""),
    ("code", r"""
import time
import jax, jax.numpy as jnp, numpy as np
jax.config.update("jax_enable_x64", True)
import rolljax
from rolljax import examples

contact = examples.viviani_paraboloid(1.0, 0.5)
omega = jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(contact, s, 1.0)))
states = jnp.asarray(np.random.default_rng(0).uniform([-6.0, -2.0], [6.0, 2.0], (1_000_000, 2)))
t0 = time.perf_counter(); w = omega(states).block_until_ready(); t1 = time.perf_counter()
w = omega(states).block_until_ready(); t2 = time.perf_counter()
print(f"1,000,000 states: first call (with compilation) {t1 - t0:.2f} s, then {t2 - t1:.3f} s "
      f"({(t2 - t1) / 1e6 * 1e9:.0f} ns per state); result {w.shape}")
"""),
    ("md", r"""
Against the closed form of the paper, (29), (34) and (16), transcribed directly and jitted, on the
same states. (`benchmarks/bench_batch.py` measures against a closed form tuned by hand, with fewer
powers and divisions, and against NumPy, with interleaved repeats: its table is below.)
"""),
    ("code", r"""
def closed_form(s, R=1.0, v0=0.5):
    th, u = s[:, 0], s[:, 1]
    c, sn, ch, sh = jnp.cos(th), jnp.sin(th), jnp.cos(th / 2), jnp.sin(th / 2)
    q = 1 + ch**2
    e1 = jnp.stack([-sn, c, ch]) / jnp.sqrt(q); e3 = jnp.stack([c, sn, 0 * c]); e2 = jnp.cross(e3, e1, axis=0)
    kg, kn, tg = -sh / (2 * R * q**1.5), -1 / (R * q), ch / (R * q)
    w2 = u**2 + v0**2 + 1
    kgb, knb, tgb = -v0 / ((u**2 + 1) ** 1.5 * jnp.sqrt(w2)), -1 / ((u**2 + 1) * jnp.sqrt(w2)), -u * v0 / ((u**2 + 1) * w2)
    return ((tg - tgb) * e1 + (knb - kn) * e2 + (kg - kgb) * e3).T

cf = jax.jit(closed_form)
print("max |autodiff - closed form| =", float(jnp.max(jnp.abs(cf(states) - w))))
ta, tc = [], []
for _ in range(5):
    t0 = time.perf_counter(); omega(states).block_until_ready(); ta.append(time.perf_counter() - t0)
    t0 = time.perf_counter(); cf(states).block_until_ready(); tc.append(time.perf_counter() - t0)
print(f"rolljax / hand-written closed form: {np.median(ta) / np.median(tc):.2f}x")
"""),
    ("code", r"""
import matplotlib.pyplot as plt
sizes = [1_000, 10_000, 100_000, 1_000_000]
per_state = {"rolljax (autodiff)": [], "closed form (jit)": []}
for n in sizes:
    s = states[:n]
    for name, f in (("rolljax (autodiff)", omega), ("closed form (jit)", cf)):
        f(s).block_until_ready()
        ts = []
        for _ in range(5):
            t0 = time.perf_counter(); f(s).block_until_ready(); ts.append(time.perf_counter() - t0)
        per_state[name].append(np.median(ts) / n * 1e9)
fig, ax = plt.subplots(figsize=(5.5, 3.5))
for name, v in per_state.items():
    ax.loglog(sizes, v, "o-", label=name)
ax.set_xlabel("number of contact states N"); ax.set_ylabel("ns per state"); ax.legend()
ax.set_title("omega of example B, float64, one jitted vmap call")
fig.tight_layout(); fig.savefig("figures/06_scaling.png", dpi=100)
"""),
    ("md", r"""
## Several batch axes: contacts with different shapes

A grid of 4 radii × 3 offsets v0, each at 10,000 states, in one jitted call of nested `vmap`s:
"""),
    ("code", r"""
def omega_of(R, v0, s):
    return rolljax.angular_velocity(examples.viviani_paraboloid(R, v0), s, 1.0)

grid = jax.jit(jax.vmap(jax.vmap(jax.vmap(omega_of, (None, None, 0)), (None, 0, None)), (0, None, None)))
out = grid(jnp.linspace(0.8, 1.5, 4), jnp.array([0.0, 0.5, 1.0]), states[:10_000])
print(out.shape, "max |omega| per (R, v0):\n", np.asarray(jnp.max(jnp.linalg.norm(out, axis=-1), axis=-1)).round(3))
"""),
    ("md", r"""
## A thousand contacts rolled at once

`rolljax.roll` is a `lax.scan`; `vmap` over contacts rolls all of them in one compiled loop.
"""),
    ("code", r"""
rng = np.random.default_rng(1)
R, v0, s0 = (jnp.asarray(x) for x in (rng.uniform(0.8, 1.5, 1000), rng.uniform(0, 1, 1000), rng.uniform([0, -1], [1, 1], (1000, 2))))
roll_all = jax.jit(jax.vmap(lambda r, v, s: rolljax.roll(examples.viviani_paraboloid(r, v), s, lambda t: 1 + 0.3 * jnp.sin(t), 3.0, 1000).state))
roll_all(R, v0, s0).block_until_ready()
t0 = time.perf_counter(); final = roll_all(R, v0, s0).block_until_ready(); dt = time.perf_counter() - t0
print(f"1,000 contacts x 1,000 RK4 steps: {dt:.3f} s ({dt / 1e6 * 1e9:.0f} ns per contact-step)")
"""),
    ("md", r"""
## The benchmark table

From `benchmarks/README.md` (measured by `benchmarks/bench_batch.py`; ratios are what matters on a
shared machine). On several devices the same calls run sharded over a 1-D mesh: see
`docs/batching.md`.
"""),
    ("code", r"""
import pathlib
from IPython.display import Markdown
# the repository's benchmarks/README.md, next to the rolljax package of a source checkout
text = (pathlib.Path(rolljax.__file__).resolve().parents[1] / "benchmarks" / "README.md").read_text()
start = text.index("## Batched evaluation")
end = text.find("\n## ", start + 5)
Markdown(text[start:end if end > 0 else None])
"""),
]


NB05 = [
    ("md", r"""
# 05 · Contact-path design with optax

A loss is a pure JAX function of a parameter pytree; `jax.grad` goes through the Darboux invariants,
the arc-length pairing and the rolling motion, and `rolljax.fit` minimises it (by default L-BFGS with
a backtracking line search, optax's algorithm in a loop that compiles the loss once; any optax
optimizer can be passed instead).

## 1. Recover the shape from omega

Sample B's angular velocity (16) at 50 stations of equal arc length s ∈ [0, 3] along the paper's
example B, made with (R, v0) = (1.3, 0.7), and fit (R, v0) from (1.0, 0.2).
"""),
    ("code", r"""
import time
import jax, jax.numpy as jnp, numpy as np
import matplotlib.pyplot as plt
jax.config.update("jax_enable_x64", True)
import rolljax
from rolljax import examples, losses, paths, surfaces

s = jnp.linspace(0.0, 3.0, 50)
start = jnp.array([0.3, 0.2])

def kinematics(p):
    contact = examples.viviani_paraboloid(p[0], p[1])
    return losses.kinematics_at(contact, rolljax.paired_states(contact, start, s))

target = kinematics(jnp.array([1.3, 0.7])).omega
history = []
t0 = time.perf_counter()
res = rolljax.fit(lambda p: losses.omega_tracking(kinematics(p), target), jnp.array([1.0, 0.2]), tol=1e-12,
                  callback=lambda k, loss, p: history.append((k, np.asarray(p))), chunk=1)
print(f"{res.steps} steps, {time.perf_counter() - t0:.1f} s, converged: {res.converged}")
print("fitted (R, v0) =", np.asarray(res.params), " relative error", np.abs(np.asarray(res.params) / [1.3, 0.7] - 1))
"""),
    ("code", r"""
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
axes[0].semilogy(res.losses, "o-")
axes[0].set_xlabel("L-BFGS step"); axes[0].set_ylabel("mean |omega - target|^2"); axes[0].set_title("loss")
ps = np.array([np.asarray([1.0, 0.2])] + [p for _, p in history])
axes[1].plot(ps[:, 0], ps[:, 1], "o-", label="iterates")
axes[1].plot([1.3], [0.7], "r*", ms=14, label="true (1.3, 0.7)")
axes[1].set_xlabel("R"); axes[1].set_ylabel("v0"); axes[1].legend(); axes[1].set_title("parameters")
fig.tight_layout(); fig.savefig("figures/05_recovery.png", dpi=100)
"""),
    ("md", r"""
## 2. Reorient a ball by rolling it without spin (the plate-ball problem)

A ball of radius 1 rolls without slipping and without spin on a plane. Find a closed loop on the
plane (start = end = the origin) after which the ball is turned by 90° about the vertical.
Only the plane path is a parameter (a degree-7 Bezier loop, 6 free control points); the ball's path is
*constructed* by `rolljax.roll_along(..., spin=0.0)` (kg' = kg, Corollary 1). By Gauss-Bonnet the turn
equals the area the ball's contact loop encloses on the unit sphere, so a circle of area π/2 is the
initial guess.
"""),
    ("code", r"""
from math import comb
plane, ball = surfaces.plane(), surfaces.sphere(1.0)
uv_ball0, angle0 = jnp.array([1.3, 0.0]), jnp.pi / 2     # start the ball's contact away from its chart's poles
c, sn = np.cos(np.pi / 2), np.sin(np.pi / 2)
R_target = jnp.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])

def loop(interior):
    zero = jnp.zeros(2)
    return paths.bezier(paths.with_ends(zero, interior, zero))

def loss(interior):
    traj = rolljax.roll_along(plane, loop(interior), ball, uv_ball0, angle0, 1.0, 100)
    return losses.net_rotation(traj, R_target)

# initial guess: least-squares Bezier fit of the clockwise circle of area pi/2 through the origin
t = np.linspace(0, 1, 64); rho = np.sqrt(0.5)
circle = np.stack([rho * np.sin(2 * np.pi * t), rho * (np.cos(2 * np.pi * t) - 1)], -1)
basis = np.stack([comb(7, i) * t**i * (1 - t) ** (7 - i) for i in range(8)], -1)
interior0 = jnp.asarray(np.linalg.lstsq(basis[:, 1:-1], circle, rcond=None)[0])

t0 = time.perf_counter()
fitted = rolljax.fit(loss, interior0, tol=1e-12)
print(f"{fitted.steps} steps, {time.perf_counter() - t0:.1f} s; orientation error "
      f"{np.sqrt(float(fitted.losses[0])):.3f} rad -> {np.sqrt(float(fitted.losses[-1])):.1e} rad")
"""),
    ("md", r"""
### Check it independently

Build the contact from the fitted plane loop and the ball's partner path (`rolljax.partner_curve`, a
quintic Hermite curve with accurate curvature), roll it with `rolljax.roll` (eq. 16 along the
Darboux frames), and measure the spin, the closure and the final orientation.
"""),
    ("code", r"""
path = loop(fitted.params)
along = rolljax.roll_along(plane, path, ball, uv_ball0, angle0, 1.0, 400, substeps=2)
partner = rolljax.partner_curve(plane, path, ball, along)
fixed = rolljax.curve_on_surface(plane, path)
contact = rolljax.Contact(fixed, partner)
speed = lambda t: rolljax.invariants(fixed, t).speed          # roll at the plane path's own speed: state = (t, t)
traj = rolljax.roll(contact, jnp.zeros(2), speed, 1.0, 1600)
w = jax.vmap(lambda st, g: rolljax.angular_velocity_frame(contact, st, g))(traj.state, traj.sigma)
spin_ratio = jnp.abs(w[:, 2]) / jnp.linalg.norm(w, axis=1)
print(f"max |spin| / |omega| = {float(spin_ratio.max()):.1e}")
print(f"orientation error    = {float(jnp.sqrt(losses.net_rotation(traj, R_target))):.1e} rad")
pa = jax.vmap(fixed.point)(traj.state[:, 0]); pb = jax.vmap(partner.point)(traj.state[:, 1])
print(f"closure on the plane = {float(jnp.linalg.norm(pa[-1] - pa[0])):.1e}, on the ball = {float(jnp.linalg.norm(pb[-1] - pb[0])):.1e}")
"""),
    ("code", r"""
fig = plt.figure(figsize=(11, 4.8))
ax = fig.add_subplot(1, 2, 1)
ts = jnp.linspace(0, 1, 300)
for params, style, label in ((interior0, dict(color="gray", ls="--"), "initial guess"), (fitted.params, dict(color="tab:orange", lw=2), "fitted loop")):
    xy = jax.vmap(loop(params))(ts); ax.plot(xy[:, 0], xy[:, 1], label=label, **style)
ax.plot([0], [0], "ks", label="start = end"); ax.set_aspect("equal"); ax.set_xlabel("x"); ax.set_ylabel("y")
ax.legend(fontsize=8); ax.set_title("A: the contact loop on the plane")
ax = fig.add_subplot(1, 2, 2, projection="3d")
from rolljax import plot
plot.surface_patch(ax, ball, (0.0, np.pi), (0.0, 2 * np.pi), n=30, color="tab:gray", alpha=0.2)
ax.plot(pb[:, 0], pb[:, 1], pb[:, 2], color="tab:blue", lw=2, label="partner path on the ball (spin-free)")
plot.set_equal_aspect(ax); ax.legend(fontsize=8); ax.set_title("B: the ball, its contact loop")
ax.view_init(elev=10, azim=-40)
fig.tight_layout(); fig.savefig("figures/05_plate_ball.png", dpi=100)

fig, ax = plt.subplots(figsize=(5, 3.3))
ax.semilogy(np.sqrt(np.asarray(fitted.losses)), "o-"); ax.set_xlabel("L-BFGS step"); ax.set_ylabel("orientation error [rad]")
ax.set_title("plate-ball fit"); fig.tight_layout(); fig.savefig("figures/05_plate_ball_loss.png", dpi=100)
"""),
]


NB04 = [
    ("md", r"""
# 04 · Higher-order kinematics: derivatives of omega and of B's motion to any order

The paper's selling point is that (16) "can be differentiated to any order". In rolljax that is
one call: `rolljax.motion_derivatives(contact, state, sigma, order)` returns the value and the first
`order` time derivatives, at t = 0, of the contact state, of omega, and of B's rotation and
translation, along the rolling motion (the no-slip state ODE, with sigma a function of time);
`rolljax.point_derivatives` gives those of a point fixed in B: velocity, acceleration, jerk, ...

The default method is Taylor mode (a Taylor-mode engine in rolljax whose compile time does not
grow with the order); `method="jacfwd"` is nested forward mode, the reference.
"""),
    ("code", r"""
import time
import jax, jax.numpy as jnp, numpy as np
import matplotlib.pyplot as plt
jax.config.update("jax_enable_x64", True)
import rolljax
from rolljax import examples

contact = examples.sphere_on_torus()
state0 = jnp.array([0.0, 0.0])
sigma = lambda t: 1.0 + 0.3 * jnp.sin(t)
d = rolljax.motion_derivatives(contact, state0, sigma, order=12)
np.set_printoptions(precision=4, suppress=False, linewidth=110)
print("d^k omega / dt^k at t = 0, k = 0..12 (A's coordinates):")
print(np.asarray(d.omega))
"""),
    ("md", r"""
## The Taylor polynomial against the true motion

The order-n Taylor polynomial of B's rotation, evaluated at a small time h, is compared with the
rotation that `rolljax.roll` reaches at h. Its error falls like h^(n+1): each extra derivative buys one
order.
"""),
    ("code", r"""
hs = np.array([0.4, 0.2, 0.1, 0.05])
true = []
for h in hs:
    true.append(np.asarray(rolljax.roll(contact, state0, sigma, float(h), 20, substeps=20).rotation[-1]))
true = np.array(true)
fact = np.array([float(np.prod(np.arange(1, k + 1))) for k in range(13)])
fig, ax = plt.subplots(figsize=(6, 4))
for n in (1, 2, 4, 6, 8):
    poly = np.array([np.tensordot((h ** np.arange(n + 1)) / fact[: n + 1], np.asarray(d.rotation[: n + 1]), axes=1) for h in hs])
    err = np.max(np.abs(poly - true), axis=(1, 2))
    slope = np.polyfit(np.log(hs), np.log(err), 1)[0]
    ax.loglog(hs, err, "o-", label=f"order {n}: slope {slope:.1f}")
ax.set_xlabel("h"); ax.set_ylabel("max |R_Taylor(h) - R_roll(h)|"); ax.legend(fontsize=8)
ax.set_title("Taylor polynomial of B's rotation vs the rolled motion")
fig.tight_layout(); fig.savefig("figures/04_taylor_convergence.png", dpi=100)
"""),
    ("md", r"""
## A point of B: velocity, acceleration, jerk, ...

For the ball's centre (B's origin): derivative 1 is its velocity ω × (x − M) by (12) and (14),
derivative 2 its acceleration, and so on.
"""),
    ("code", r"""
x = rolljax.point_derivatives(contact, state0, sigma, jnp.zeros(3), order=5)
for k, name in enumerate(["position", "velocity", "acceleration", "jerk", "snap", "crackle"]):
    print(f"{name:12s} {np.asarray(x[k])}")
v12 = rolljax.point_velocity(contact, state0, sigma(0.0), jnp.zeros(3))
print("velocity by eq. (12):", np.asarray(v12))
"""),
    ("md", r"""
## Cost per order: Taylor mode against nested jacfwd

Compile time and run time of one evaluation, jitted, per order. Nested jacfwd is shown only at low
orders: its compile time roughly triples per order (see `benchmarks/README.md` for the full table,
with 10,000-state batches).
"""),
    ("code", r"""
def cost(method, order):
    f = jax.jit(lambda s: rolljax.motion_derivatives(contact, s, sigma, order, method=method))
    t0 = time.perf_counter(); jax.block_until_ready(f(state0)); compile_s = time.perf_counter() - t0
    runs = []
    for _ in range(20):
        t0 = time.perf_counter(); jax.block_until_ready(f(state0)); runs.append(time.perf_counter() - t0)
    return compile_s, np.median(runs) * 1e6

orders = [1, 4, 10, 20]
taylor = np.array([cost("taylor", n) for n in orders])
jac_orders = [1, 2]
jacfwd = np.array([cost("jacfwd", n) for n in jac_orders])
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
axes[0].plot(orders, taylor[:, 0], "o-", label="taylor"); axes[0].plot(jac_orders, jacfwd[:, 0], "s-", label="nested jacfwd")
axes[0].set_xlabel("order"); axes[0].set_ylabel("compile time [s]"); axes[0].legend(); axes[0].set_title("compile")
axes[1].plot(orders, taylor[:, 1], "o-", label="taylor"); axes[1].plot(jac_orders, jacfwd[:, 1], "s-", label="nested jacfwd")
axes[1].set_xlabel("order"); axes[1].set_ylabel("one evaluation [µs]"); axes[1].legend(); axes[1].set_title("run (after compilation)")
fig.tight_layout(); fig.savefig("figures/04_cost_per_order.png", dpi=100)
print("taylor, order 20 vs order 1: compile", round(taylor[-1, 0] / taylor[0, 0], 2), "x, run", round(taylor[-1, 1] / taylor[0, 1], 2), "x")
"""),
]

NOTEBOOKS = {"01_paper_examples": NB01, "02_darboux_frames": NB02, "03_rolling_motion": NB03, "04_higher_order": NB04, "05_path_design": NB05, "06_batching": NB06}
