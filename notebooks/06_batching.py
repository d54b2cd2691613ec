# %% [markdown]
# # 06 · Batching: a million contact states in one call
#
# Every rolljax function takes one contact state; `jax.vmap` makes it a batch and `jax.jit` compiles
# the batch into a few loop fusions. Shape parameters batch the same way, by building the contact
# inside the mapped function.

# %%
import pathlib
import time

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown

jax.config.update("jax_enable_x64", True)
import rolljax  # noqa: E402 (after the x64 switch)
from rolljax import examples  # noqa: E402

contact = examples.viviani_paraboloid(1.0, 0.5)
omega = jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(contact, s, 1.0)))
states = jnp.asarray(np.random.default_rng(0).uniform([-6.0, -2.0], [6.0, 2.0], (1_000_000, 2)))
t0 = time.perf_counter()
w = omega(states).block_until_ready()
t1 = time.perf_counter()
w = omega(states).block_until_ready()
t2 = time.perf_counter()
print(f"1,000,000 states: first call (with compilation) {t1 - t0:.2f} s, then {t2 - t1:.3f} s "
      f"({(t2 - t1) / 1e6 * 1e9:.0f} ns per state); result {w.shape}")


# %% [markdown]
# Against the closed form of the paper, (29), (34) and (16), transcribed directly and jitted, on the
# same states. (`benchmarks/bench_batch.py` measures against a closed form tuned by hand, with fewer
# powers and divisions, and against NumPy, with interleaved repeats: its table is below.)

# %%
def closed_form(s, R=1.0, v0=0.5):
    th, u = s[:, 0], s[:, 1]
    c, sn, ch, sh = jnp.cos(th), jnp.sin(th), jnp.cos(th / 2), jnp.sin(th / 2)
    q = 1 + ch**2
    e1 = jnp.stack([-sn, c, ch]) / jnp.sqrt(q)
    e3 = jnp.stack([c, sn, 0 * c])
    e2 = jnp.cross(e3, e1, axis=0)
    kg, kn, tg = -sh / (2 * R * q**1.5), -1 / (R * q), ch / (R * q)
    w2 = u**2 + v0**2 + 1
    kgb, knb = -v0 / ((u**2 + 1) ** 1.5 * jnp.sqrt(w2)), -1 / ((u**2 + 1) * jnp.sqrt(w2))
    tgb = -u * v0 / ((u**2 + 1) * w2)
    return ((tg - tgb) * e1 + (knb - kn) * e2 + (kg - kgb) * e3).T

cf = jax.jit(closed_form)
print("max |autodiff - closed form| =", float(jnp.max(jnp.abs(cf(states) - w))))
ta, tc = [], []
for _ in range(5):
    t0 = time.perf_counter()
    omega(states).block_until_ready()
    ta.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    cf(states).block_until_ready()
    tc.append(time.perf_counter() - t0)
print(f"rolljax / hand-written closed form: {np.median(ta) / np.median(tc):.2f}x")

# %%
sizes = [1_000, 10_000, 100_000, 1_000_000]
per_state = {"rolljax (autodiff)": [], "closed form (jit)": []}
for n in sizes:
    s = states[:n]
    for name, f in (("rolljax (autodiff)", omega), ("closed form (jit)", cf)):
        f(s).block_until_ready()
        ts = []
        for _ in range(5):
            t0 = time.perf_counter()
            f(s).block_until_ready()
            ts.append(time.perf_counter() - t0)
        per_state[name].append(np.median(ts) / n * 1e9)
fig, ax = plt.subplots(figsize=(5.5, 3.5))
for name, v in per_state.items():
    ax.loglog(sizes, v, "o-", label=name)
ax.set(xlabel="number of contact states N", ylabel="ns per state",
       title="omega of example B, float64, one jitted vmap call")
ax.legend()
fig.tight_layout()
fig.savefig("figures/06_scaling.png", dpi=100)


# %% [markdown]
# ## Several batch axes: contacts with different shapes
#
# A grid of 4 radii × 3 offsets v0, each at 10,000 states, in one jitted call of nested `vmap`s:

# %%
def omega_of(R, v0, s):
    return rolljax.angular_velocity(examples.viviani_paraboloid(R, v0), s, 1.0)

grid = jax.jit(jax.vmap(jax.vmap(jax.vmap(omega_of, (None, None, 0)), (None, 0, None)), (0, None, None)))
out = grid(jnp.linspace(0.8, 1.5, 4), jnp.array([0.0, 0.5, 1.0]), states[:10_000])
print(out.shape, "max |omega| per (R, v0):\n", np.asarray(jnp.max(jnp.linalg.norm(out, axis=-1), axis=-1)).round(3))

# %% [markdown]
# ## A thousand contacts rolled at once
#
# `rolljax.roll` is a `lax.scan`; `vmap` over contacts rolls all of them in one compiled loop.

# %%
rng = np.random.default_rng(1)
R, v0, s0 = (jnp.asarray(x) for x in (rng.uniform(0.8, 1.5, 1000), rng.uniform(0, 1, 1000),
                                       rng.uniform([0, -1], [1, 1], (1000, 2))))
roll_all = jax.jit(jax.vmap(lambda r, v, s: rolljax.roll(examples.viviani_paraboloid(r, v), s,
                                                         lambda t: 1 + 0.3 * jnp.sin(t), 3.0, 1000).state))
roll_all(R, v0, s0).block_until_ready()
t0 = time.perf_counter()
final = roll_all(R, v0, s0).block_until_ready()
dt = time.perf_counter() - t0
print(f"1,000 contacts x 1,000 RK4 steps: {dt:.3f} s ({dt / 1e6 * 1e9:.0f} ns per contact-step)")

# %% [markdown]
# ## The benchmark table
#
# From `benchmarks/README.md` (measured by `benchmarks/bench_batch.py`; ratios are what matters on a
# shared machine). On several devices the same calls run sharded over a 1-D mesh: see
# `docs/batching.md`.

# %%
# the repository's benchmarks/README.md, next to the rolljax package of a source checkout
text = (pathlib.Path(rolljax.__file__).resolve().parents[1] / "benchmarks" / "README.md").read_text()
start = text.index("## Batched evaluation")
end = text.find("\n## ", start + 5)
Markdown(text[start:end if end > 0 else None])
