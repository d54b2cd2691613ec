"""Float64 that cannot be missed: with x64 off rolljax warns once per process, naming the line that
turns it on; the standard warnings filter silences it; with x64 on nothing is said. Each case runs in
a fresh interpreter, as a user's program would (the suite itself runs with x64 on)."""

import os
import subprocess
import sys

PROGRAM = """
import warnings, jax, jax.numpy as jnp
{setup}
import rolljax
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    {filter}
    for a in (0.3, 0.4, 0.5):
        n = rolljax.surface_normal(rolljax.surfaces.sphere(1.0), jnp.array([a, 0.1]))
        rolljax.invariants(rolljax.curve_on_surface(rolljax.surfaces.plane(), lambda t: jnp.stack([t, t * t])), a)
print(repr([(w.category.__name__, str(w.message)) for w in caught]), repr(str(n.dtype)))
"""


def _run(setup="", filter=""):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("XLA_", "JAX_"))}
    code = PROGRAM.format(setup=setup, filter=filter)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    warned, dtype = res.stdout.strip().rsplit(" ", 1)
    return eval(warned), eval(dtype)  # noqa: S307 (our own repr)


def test_float32_warns_once_with_the_fix_and_can_be_silenced():
    warned, dtype = _run()
    assert dtype == "float32"
    assert len(warned) == 1 and warned[0][0] == "Float32Warning"
    assert 'jax.config.update("jax_enable_x64", True)' in warned[0][1]
    assert "rolljax.Float32Warning" in warned[0][1]  # and how to silence it
    warned, dtype = _run(filter='warnings.filterwarnings("ignore", category=rolljax.Float32Warning)')
    assert warned == [] and dtype == "float32"


def test_float64_says_nothing():
    warned, dtype = _run(setup='jax.config.update("jax_enable_x64", True)')
    assert warned == [] and dtype == "float64"
