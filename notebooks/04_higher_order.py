# %% [markdown]
# # 04 · Higher-order kinematics: derivatives of omega and of B's motion to any order
#
# The paper's selling point is that (16) "can be differentiated to any order". In rolljax that is
# one call: `rolljax.motion_derivatives(contact, state, sigma, order)` returns the value and the first
# `order` time derivatives, at t = 0, of the contact state, of omega, and of B's rotation and
# translation, along the rolling motion (the no-slip state ODE, with sigma a function of time);
# `rolljax.point_derivatives` gives those of a point fixed in B: velocity, acceleration, jerk, ...
#
# The default method is Taylor mode (a Taylor-mode engine in rolljax whose compile time does not
# grow with the order); `method="jacfwd"` is nested forward mode, the reference.

# %%
import time

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

jax.config.update("jax_enable_x64", True)
import rolljax  # noqa: E402 (after the x64 switch)
from rolljax import examples  # noqa: E402

contact = examples.sphere_on_torus()
state0 = jnp.array([0.0, 0.0])


def sigma(t):
    return 1.0 + 0.3 * jnp.sin(t)


d = rolljax.motion_derivatives(contact, state0, sigma, order=12)
np.set_printoptions(precision=4, suppress=False, linewidth=110)
print("d^k omega / dt^k at t = 0, k = 0..12 (A's coordinates):")
print(np.asarray(d.omega))

# %% [markdown]
# ## The Taylor polynomial against the true motion
#
# The order-n Taylor polynomial of B's rotation, evaluated at a small time h, is compared with the
# rotation that `rolljax.roll` reaches at h. Its error falls like h^(n+1): each extra derivative buys one
# order.

# %%
hs = np.array([0.4, 0.2, 0.1, 0.05])
true = []
for h in hs:
    true.append(np.asarray(rolljax.roll(contact, state0, sigma, float(h), 20, substeps=20).rotation[-1]))
true = np.array(true)
fact = np.array([float(np.prod(np.arange(1, k + 1))) for k in range(13)])
fig, ax = plt.subplots(figsize=(6, 4))
for n in (1, 2, 4, 6, 8):
    poly = np.array([np.tensordot((h ** np.arange(n + 1)) / fact[: n + 1], np.asarray(d.rotation[: n + 1]), axes=1)
                     for h in hs])
    err = np.max(np.abs(poly - true), axis=(1, 2))
    slope = np.polyfit(np.log(hs), np.log(err), 1)[0]
    ax.loglog(hs, err, "o-", label=f"order {n}: slope {slope:.1f}")
ax.set(xlabel="h", ylabel="max |R_Taylor(h) - R_roll(h)|",
       title="Taylor polynomial of B's rotation vs the rolled motion")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig("figures/04_taylor_convergence.png", dpi=100)

# %% [markdown]
# ## A point of B: velocity, acceleration, jerk, ...
#
# For the ball's centre (B's origin): derivative 1 is its velocity ω × (x − M) by (12) and (14),
# derivative 2 its acceleration, and so on.

# %%
x = rolljax.point_derivatives(contact, state0, sigma, jnp.zeros(3), order=5)
for k, name in enumerate(["position", "velocity", "acceleration", "jerk", "snap", "crackle"]):
    print(f"{name:12s} {np.asarray(x[k])}")
v12 = rolljax.point_velocity(contact, state0, sigma(0.0), jnp.zeros(3))
print("velocity by eq. (12):", np.asarray(v12))


# %% [markdown]
# ## Cost per order: Taylor mode against nested jacfwd
#
# Compile time and run time of one evaluation, jitted, per order. Nested jacfwd is shown only at low
# orders: its compile time roughly triples per order (see `benchmarks/README.md` for the full table,
# with 10,000-state batches).

# %%
def cost(method, order):
    f = jax.jit(lambda s: rolljax.motion_derivatives(contact, s, sigma, order, method=method))
    t0 = time.perf_counter()
    jax.block_until_ready(f(state0))
    compile_s = time.perf_counter() - t0
    runs = []
    for _ in range(20):
        t0 = time.perf_counter()
        jax.block_until_ready(f(state0))
        runs.append(time.perf_counter() - t0)
    return compile_s, np.median(runs) * 1e6

orders = [1, 4, 10, 20]
taylor = np.array([cost("taylor", n) for n in orders])
jac_orders = [1, 2]
jacfwd = np.array([cost("jacfwd", n) for n in jac_orders])
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
axes[0].plot(orders, taylor[:, 0], "o-", label="taylor")
axes[0].plot(jac_orders, jacfwd[:, 0], "s-", label="nested jacfwd")
axes[0].set(xlabel="order", ylabel="compile time [s]", title="compile")
axes[0].legend()
axes[1].plot(orders, taylor[:, 1], "o-", label="taylor")
axes[1].plot(jac_orders, jacfwd[:, 1], "s-", label="nested jacfwd")
axes[1].set(xlabel="order", ylabel="one evaluation [µs]", title="run (after compilation)")
axes[1].legend()
fig.tight_layout()
fig.savefig("figures/04_cost_per_order.png", dpi=100)
print("taylor, order 20 vs order 1: compile", round(taylor[-1, 0] / taylor[0, 0], 2), "x, run",
      round(taylor[-1, 1] / taylor[0, 1], 2), "x")
