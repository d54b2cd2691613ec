"""Compile and run time of rolljax's programs with XLA's CPU fusion emitters on and off.

    python benchmarks/bench_compile_flags.py [--rounds 3]

XLA (jax 0.10) generates CPU code for fusions with its newer MLIR "fusion emitters" by
default; ``XLA_FLAGS=--xla_cpu_use_fusion_emitters=false`` selects the classic emitters.
This script runs the same programs in fresh subprocesses under both settings, alternating
(default, classic, default, ...) for ``--rounds`` rounds, and prints the medians of:

* the compile time (trace + lower + XLA compile, wall seconds) of
  ``jax.jit(jax.vmap(rolljax.angular_velocity))`` on example B (issue 4), and of
  ``jax.jit(rolljax.motion_derivatives)`` on ``sphere_on_torus`` at orders 1, 10 and 20
  (issue 3; one state);
* the run time after compilation of the first for 100,000 states, of ``rolljax.roll`` of
  1,000 contacts for 1,000 steps (vmapped, as in bench_batch.py), and of the order-10
  call for one state and for a batch of 10,000 states;
* the largest difference of the results between the two settings.

The library sets no XLA flags; the test suite sets this one (tests/conftest.py) because it
is bound by compile time.  The machine is shared and noisy: read the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

import numpy as np

FLAG = "--xla_cpu_use_fusion_emitters=false"

CHILD = r"""
import json, os, sys
sys.path.insert(0, os.environ["BENCH_DIR"])
import jax
import jax.numpy as jnp
import numpy as np
import rolljax
from bench_batch import roll_batched
from bench_taylor import compile_timed, run_timed, sigma
from rolljax import examples

def compiled(fn, *args):
    c, wall, _ = compile_timed(fn, *args)
    return c, wall

out, values = {}, {}
rng = np.random.default_rng(0)
b = examples.viviani_paraboloid(1.0, 0.5)
states_b = jnp.asarray(rng.uniform(-1.0, 1.0, (100_000, 2)))
c, out["compile omega (B, vmap)"] = compiled(jax.vmap(lambda s: rolljax.angular_velocity(b, s, 1.0)), states_b)
out["run omega, 1e5 states, ms"] = 1e3 * run_timed(c, (states_b,), 20)
values["omega"] = np.asarray(c(states_b))[:1000].tolist()

radii, v0 = jnp.asarray(rng.uniform(0.8, 1.5, 1000)), jnp.asarray(rng.uniform(0.0, 1.0, 1000))
starts = jnp.asarray(rng.uniform(-1.0, 1.0, (1000, 2)))
c, out["compile roll (B, vmap)"] = compiled(roll_batched(3.0, 1000), radii, v0, starts)
out["run roll, 1,000 contacts x 1,000 steps, ms"] = 1e3 * run_timed(c, (radii, v0, starts), 10)
values["roll"] = np.asarray(c(radii, v0, starts))[::100].tolist()

torus = examples.sphere_on_torus()
states = jnp.asarray(rng.uniform(-0.5, 0.5, (10_000, 2)))
for order in (1, 10, 20):
    c, out[f"compile order {order} (one state)"] = compiled(
        lambda s: rolljax.motion_derivatives(torus, s, sigma, order), states[0])
    if order == 10:
        out["run order 10, one state, us"] = 1e6 * run_timed(c, (states[0],), 200)
        values["order 10"] = np.asarray(c(states[0]).omega).tolist()
cb, out["compile order 10 (vmap)"] = compiled(
    jax.vmap(lambda s: rolljax.motion_derivatives(torus, s, sigma, 10)), states)
out["run order 10, 10,000 states, ms"] = 1e3 * run_timed(cb, (states,), 10)
print(json.dumps({"times": out, "values": values}))
"""


def child(flags: str) -> dict:
    env = dict(os.environ, XLA_FLAGS=flags, JAX_PLATFORMS="cpu", BENCH_DIR=os.path.dirname(os.path.abspath(__file__)))
    res = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, env=env, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    base = os.environ.get("XLA_FLAGS", "").replace(FLAG, "").strip()
    runs = {"default": [], "classic": []}
    for _ in range(args.rounds):
        runs["default"].append(child(base))
        runs["classic"].append(child((base + " " + FLAG).strip()))
    keys = list(runs["default"][0]["times"])
    print("| | fusion emitters (default) | classic emitters (`" + FLAG + "`) | classic / default |")
    print("|---|---:|---:|---:|")
    for k in keys:
        a = float(np.median([r["times"][k] for r in runs["default"]]))
        b = float(np.median([r["times"][k] for r in runs["classic"]]))
        unit = "" if (" ms" in k or " us" in k) else " s"
        print(f"| {k} | {a:.2f}{unit} | {b:.2f}{unit} | {b / a:.2f} |")
    diff = 0.0
    for name in runs["default"][0]["values"]:
        x = np.asarray(runs["default"][0]["values"][name])
        y = np.asarray(runs["classic"][0]["values"][name])
        diff = max(diff, float(np.max(np.abs(x - y)) / np.max(np.abs(x))))
    print(f"\nlargest difference of the results between the two settings, relative to their size: {diff:.1e}")
    print(f"medians of {args.rounds} fresh processes per setting, alternating")


if __name__ == "__main__":
    main()
