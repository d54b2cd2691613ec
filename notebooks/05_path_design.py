# %% [markdown]
# # 05 · Contact-path design with optax
#
# A loss is a pure JAX function of a parameter pytree; `jax.grad` goes through the Darboux invariants,
# the arc-length pairing and the rolling motion, and `rolljax.fit` minimises it (by default L-BFGS with
# a backtracking line search, optax's algorithm in a loop that compiles the loss once; any optax
# optimizer can be passed instead).
#
# ## 1. Recover the shape from omega
#
# Sample B's angular velocity (16) at 50 stations of equal arc length s ∈ [0, 3] along the paper's
# example B, made with (R, v0) = (1.3, 0.7), and fit (R, v0) from (1.0, 0.2).

# %%
import time

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

jax.config.update("jax_enable_x64", True)
import rolljax  # noqa: E402 (after the x64 switch)
from rolljax import examples, losses, plot, surfaces  # noqa: E402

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

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
axes[0].semilogy(res.losses, "o-")
axes[0].set(xlabel="L-BFGS step", ylabel="mean |omega - target|^2", title="loss")
ps = np.array([np.asarray([1.0, 0.2])] + [p for _, p in history])
axes[1].plot(ps[:, 0], ps[:, 1], "o-", label="iterates")
axes[1].plot([1.3], [0.7], "r*", ms=14, label="true (1.3, 0.7)")
axes[1].set(xlabel="R", ylabel="v0", title="parameters")
axes[1].legend()
fig.tight_layout()
fig.savefig("figures/05_recovery.png", dpi=100)

# %% [markdown]
# ## 2. Reorient a ball by rolling it without spin (the plate-ball problem)
#
# A ball of radius 1 rolls without slipping and without spin on a plane. Find a closed loop on the
# plane (start = end = the origin) after which the ball is turned by 90° about the vertical.
# Only the plane path is a parameter (a degree-7 Bezier loop, 6 free control points); the ball's path is
# *constructed* by `rolljax.roll_along(..., spin=0.0)` (kg' = kg, Corollary 1). By Gauss-Bonnet the turn
# equals the area the ball's contact loop encloses on the unit sphere, so a circle of area π/2 is the
# initial guess. `rolljax.examples.plate_ball` states the problem: its loss (the squared angle between
# the ball's net rotation and the target), that initial guess, the loop of a parameter vector, and an
# independent check.

# %%
problem = examples.plate_ball(turn=np.pi / 2, radius=1.0)
t0 = time.perf_counter()
fitted = rolljax.fit(problem.loss, problem.start, tol=1e-12)
print(f"{fitted.steps} steps, {time.perf_counter() - t0:.1f} s; orientation error "
      f"{np.sqrt(float(fitted.losses[0])):.3f} rad -> {np.sqrt(float(fitted.losses[-1])):.1e} rad")

# %% [markdown]
# ### Check it independently
#
# `problem.check` builds the contact from the fitted plane loop and the ball's partner path
# (`rolljax.partner_curve`, a quintic Hermite curve with accurate curvature), rolls it with
# `rolljax.roll` (eq. 16 along the Darboux frames), and measures the spin, the closure, the final
# orientation and the area the ball's contact loop encloses (Green's theorem in the sphere's chart):
# by Gauss-Bonnet the ball turns by that area over r².

# %%
check = problem.check(fitted.params)
print(f"max |spin| / |omega| = {check.max_spin_ratio:.1e}")
print(f"orientation error    = {check.orientation_error:.1e} rad")
print(f"closure on the plane = {check.closure_error_plane:.1e}, on the ball = {check.closure_error_ball:.1e}")
tilt = np.arctan2(np.linalg.norm(check.net_axis[:2]), check.net_axis[2])
print(f"net rotation         = {check.net_angle:.9f} rad (pi/2 = {np.pi / 2:.9f}) about an axis {tilt:.1e} rad from +z")
print(f"enclosed area / r^2  = {check.area / problem.radius**2:.9f} (on the ball; Gauss-Bonnet: the turn)")

# %%
fig = plt.figure(figsize=(11, 4.8))
ax = fig.add_subplot(1, 2, 1)
ts = jnp.linspace(0, 1, 300)
for params, style, label in ((problem.start, dict(color="gray", ls="--"), "initial guess"),
                             (fitted.params, dict(color="tab:orange", lw=2), "fitted loop")):
    xy = jax.vmap(problem.loop(params))(ts)
    ax.plot(xy[:, 0], xy[:, 1], label=label, **style)
ax.plot([0], [0], "ks", label="start = end")
ax.set_aspect("equal")
ax.set(xlabel="x", ylabel="y", title="A: the contact loop on the plane")
ax.legend(fontsize=8)
ax = fig.add_subplot(1, 2, 2, projection="3d")
pb = check.ball_points
plot.surface_patch(ax, surfaces.sphere(problem.radius), (0.0, np.pi), (0.0, 2 * np.pi), n=30, color="tab:gray",
                   alpha=0.2)
ax.plot(pb[:, 0], pb[:, 1], pb[:, 2], color="tab:blue", lw=2, label="partner path on the ball (spin-free)")
plot.set_equal_aspect(ax)
ax.legend(fontsize=8)
ax.set_title("B: the ball, its contact loop")
ax.view_init(elev=10, azim=-40)
fig.tight_layout()
fig.savefig("figures/05_plate_ball.png", dpi=100)

fig, ax = plt.subplots(figsize=(5, 3.3))
ax.semilogy(np.sqrt(np.asarray(fitted.losses)), "o-")
ax.set(xlabel="L-BFGS step", ylabel="orientation error [rad]", title="plate-ball fit")
fig.tight_layout()
fig.savefig("figures/05_plate_ball_loss.png", dpi=100)
