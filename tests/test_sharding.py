"""With several devices, the batched call runs sharded over a 1-D mesh and gives identical results.

Run in a subprocess with two CPU devices (XLA_FLAGS=--xla_force_host_platform_device_count=2),
because the device count is fixed when JAX starts.
"""

import os
import subprocess
import sys
import textwrap

CODE = textwrap.dedent(
    """
    import jax
    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp, numpy as np
    from jax.sharding import NamedSharding, PartitionSpec as P
    import rolljax
    from rolljax import examples

    assert jax.device_count() == 2, jax.devices()
    # Auto (GSPMD) axes: XLA partitions the vmapped computation. (jax 0.10's default,
    # Explicit axes, rejects jnp.stack of a sharded value with the unsharded symbolic-zero
    # tangent of a jnp.zeros_like inside a user's curve; see docs/batching.md.)
    mesh = jax.make_mesh((jax.device_count(),), ("batch",), axis_types=(jax.sharding.AxisType.Auto,))
    batch = NamedSharding(mesh, P("batch"))

    contact = examples.viviani_paraboloid(1.0, 0.5)
    states = jnp.asarray(np.random.default_rng(0).uniform([-3, -2], [3, 2], (1000, 2)))
    f = jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(contact, s, 1.0)))
    single = f(states)
    sharded_states = jax.device_put(states, batch)
    sharded = f(sharded_states)
    assert len(sharded.sharding.device_set) == 2, sharded.sharding
    assert sharded.sharding.is_equivalent_to(batch, 2), sharded.sharding
    np.testing.assert_array_equal(np.asarray(sharded), np.asarray(single))

    # a batch of contacts with different shape parameters, rolled, sharded
    R = jnp.linspace(0.8, 1.5, 8)
    v0 = jnp.linspace(0.0, 1.0, 8)
    s0 = jnp.stack([jnp.linspace(0, 1, 8), jnp.linspace(-1, 1, 8)], -1)
    roll = jax.jit(jax.vmap(lambda r, v, s: rolljax.roll(examples.viviani_paraboloid(r, v), s, 1.0, 2.0, 50).rotation[-1]))
    ref = roll(R, v0, s0)
    out = roll(*(jax.device_put(x, batch) for x in (R, v0, s0)))
    assert len(out.sharding.device_set) == 2
    np.testing.assert_array_equal(np.asarray(out), np.asarray(ref))
    print("ok")
    """
)


def test_sharded_batch_matches_single_device():
    flags = (os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=2").strip()
    env = dict(os.environ, XLA_FLAGS=flags, JAX_PLATFORMS="cpu")
    res = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.strip().endswith("ok")
