"""Accuracy of float32 against float64 on the catalogue, within the bound documented in docs/batching.md.

float32 runs in a fresh process with JAX's defaults (x64 off), as a float32 user would;
the same inputs are evaluated here in float64.  The error measure is
|f32 - f64| / max(|f64|, 1) over invariants (kg, kn, tau_g, in units of the surfaces'
size ~1) and omega (per unit sigma).
"""

import json
import pathlib
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np

import rolljax

HERE = pathlib.Path(__file__).resolve().parent
BOUND = 2e-5  # documented in docs/batching.md

CODE = textwrap.dedent(
    """
    import json, sys
    sys.path.insert(0, {here!r})
    import jax, jax.numpy as jnp, numpy as np
    import rolljax
    from catalogue import SURFACES
    from rolljax import paths, examples

    ts = jnp.linspace(0.05, 0.95, 32)
    out = {{}}
    for name, (make, bu, bv) in sorted(SURFACES.items()):
        lo = np.array([bu[0], bv[0]]); hi = np.array([bu[1], bv[1]])
        control = jnp.asarray(lo + (hi - lo) * np.array([[0.2, 0.3], [0.4, 0.8], [0.7, 0.2], [0.8, 0.7]]), jnp.float32)
        curve = rolljax.curve_on_surface(make(), paths.bezier(control))
        inv = jax.jit(jax.vmap(lambda t: rolljax.invariants(curve, t)))(ts)
        out[name] = np.stack([np.asarray(x, np.float64) for x in inv[1:]]).tolist()
    contacts = {{"viviani": (examples.viviani_paraboloid(1.0, 0.5), 3.0), "sphere_on_torus": (examples.sphere_on_torus(), 2.0),
                 "disk": (examples.disk_on_plane(1.0, 0.5), 3.0)}}
    for name, (c, span) in contacts.items():
        st = jnp.stack([span * ts, span * ts[::-1] - 1.0], -1).astype(jnp.float32)
        w = jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(c, s, 1.0)))(st)
        assert w.dtype == jnp.float32
        out["omega_" + name] = np.asarray(w, np.float64).tolist()
    print(json.dumps(out))
    """
)


def _float64_reference():
    from catalogue import SURFACES

    from rolljax import examples, paths

    ts = jnp.linspace(0.05, 0.95, 32)
    out = {}
    for name, (make, bu, bv) in sorted(SURFACES.items()):
        lo, hi = np.array([bu[0], bv[0]]), np.array([bu[1], bv[1]])
        control = jnp.asarray(lo + (hi - lo) * np.array([[0.2, 0.3], [0.4, 0.8], [0.7, 0.2], [0.8, 0.7]]), jnp.float32)
        curve = rolljax.curve_on_surface(make(), paths.bezier(control.astype(jnp.float64)))
        inv = jax.jit(jax.vmap(lambda t: rolljax.invariants(curve, t)))(ts.astype(jnp.float32).astype(jnp.float64))
        out[name] = np.stack([np.asarray(x) for x in inv[1:]])
    contacts = {"viviani": (examples.viviani_paraboloid(1.0, 0.5), 3.0), "sphere_on_torus": (examples.sphere_on_torus(), 2.0),
                "disk": (examples.disk_on_plane(1.0, 0.5), 3.0)}
    for name, (c, span) in contacts.items():
        ts32 = jnp.asarray(ts, jnp.float32)
        st = jnp.stack([span * ts32, span * ts32[::-1] - 1.0], -1).astype(jnp.float64)
        out["omega_" + name] = np.asarray(jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(c, s, 1.0)))(st))
    return out


def test_float32_accuracy_within_documented_bound():
    res = subprocess.run([sys.executable, "-c", CODE.format(here=str(HERE))], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    f32 = {k: np.array(v) for k, v in json.loads(res.stdout.strip().splitlines()[-1]).items()}
    f64 = _float64_reference()
    worst = {}
    for key in f64:
        err = np.abs(f32[key] - f64[key]) / np.maximum(np.abs(f64[key]), 1.0)
        worst[key] = float(np.max(err))
    print("float32 relative errors:", {k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst.values()) <= BOUND, worst
    assert min(worst.values()) > 0  # really computed in float32
