"""Compile time as a measured cost: the first and second call of every call the documentation shows.

    python benchmarks/bench_compile.py [--quick] [--classic] [--repeat 1] [--only TEXT,...] [--markdown FILE]
    python benchmarks/bench_compile.py --programs

For each call shown in README.md's python blocks ("A ten-line example", "Batching and differentiation",
"Higher-order derivatives", "Contact-path design") and in the python blocks of docs/*.md, and for
``motion_derivatives`` at orders 1 to 4 and ``roll``, ``roll_forward`` (chart form and chart-free form) and
``rolling_errors`` at steps = 10, 100 and 1000, a fresh Python process

  1. runs the block's imports and enables float64 the way README.md's blocks do (their line
     ``jax.config.update("jax_enable_x64", True)`` after the imports; the docs/*.md blocks, which do not set it,
     and the extra calls get the same line at the same place),
  2. runs the block's setup (imports, contacts, arrays, and the functions passed as ``sigma``/``omega``/``loss``,
     bound to names so that the second call can pass the same objects: a new ``lambda`` compiles anew, as
     README.md says) and, for a call the user writes as ``jax.jit(...)(x)``, binds the jitted function to a
     name the same way,
  3. times the call once (first call: wall time to the results being ready), and then again with new array
     values of the same shapes (second call),
  4. runs the block's own check, if it has one (``assert ...``), on the first call's result.

During each call, listeners registered with ``jax.monitoring.register_event_duration_secs_listener``
collect JAX's compile events: ``/jax/core/compile/jaxpr_trace_duration`` (tracing to a jaxpr),
``/jax/core/compile/jaxpr_to_mlir_module_duration`` (lowering to StableHLO) and
``/jax/core/compile/backend_compile_duration`` (XLA compilation), with the name of the program.  Each
event is an interval ending when the listener is called; the columns are the measure of the union of
the intervals of each kind, each second of wall time counted once, innermost kind first (XLA, then
lowering, then tracing), so that trace + lower + XLA <= total; the rest ("other") is Python, eager
dispatch and the run itself.  "2nd compiles" counts XLA compilations (and traces) during the second call.

The two console commands, ``rolljax paper`` and ``rolljax design``, run as subprocesses through the
console entry point ``rolljax.cli.main`` (the same listeners registered first), twice each in fresh
processes, in a temporary directory (figures are written there, as the command does by default), with
``JAX_COMPILATION_CACHE_DIR`` set to a new empty directory for each command: the first process fills the CLI's
persistent compilation cache, the second reads it.  Their "first call total" is the whole process's wall time
(interpreter start and imports included), the second column that of the second process, whose persistent-cache
hits are counted too.  The CLI chooses its own XLA flags (classic emitters, unless ``XLA_FLAGS`` chooses), and keeps
``rolljax paper``'s traced program in the same directory (``rolljax/_export_cache.py``), so its second process traces
nothing and compiles one program, a persistent-cache hit.

XLA's default flags are used unless ``--classic`` adds ``--xla_cpu_use_fusion_emitters=false`` to
``XLA_FLAGS`` (README.md, "Compile time on CPU").  The goals (issue 16, 2 cores): every README call's first
call under 3 s except a ``fit`` (under 8 s); ``motion_derivatives`` at orders 1 to 4 under 3 s; ``roll``,
``roll_forward`` and ``rolling_errors`` under 3 s for any steps; second calls compile nothing; ``rolljax paper``
under 15 s with an empty cache and under 5 s the second time.  The goals for the docs/*.md calls are taken to
be those of the README's.  The machine is shared: the load average
is printed at the start and the end; single runs are noisy (``--repeat N`` takes medians of N processes).
With a persistent compilation cache configured (``JAX_COMPILATION_CACHE_DIR``) a cache hit is still counted as
a compilation (the event times the lookup too).

``--programs`` prints instead the size (jaxpr equations, optimised HLO instructions and fusions) and the trace,
lowering and XLA time of the main programs behind the slowest calls, with XLA's default and classic emitters.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from typing import NamedTuple

import numpy as np

FLAG = "--xla_cpu_use_fusion_emitters=false"
MARK = "BENCH_COMPILE_JSON "

CHILD = r"""
import json, os, sys, time
t_process = time.perf_counter()
spec = json.loads(sys.argv[1])
import jax
from jax import monitoring
KINDS = {"/jax/core/compile/jaxpr_trace_duration": "trace",
         "/jax/core/compile/jaxpr_to_mlir_module_duration": "lower",
         "/jax/core/compile/backend_compile_duration": "xla"}
log = []

def listener(event, duration, **kw):
    if event in KINDS:
        log.append((KINDS[event], time.perf_counter(), float(duration), str(kw.get("fun_name", "?"))))

monitoring.register_event_duration_secs_listener(listener)
hits = []
monitoring.register_event_listener(lambda event, **kw: hits.append(event) if event.endswith("/cache_hits") else None)

def measure(intervals):
    total, end = 0.0, -1e300
    for a, b in sorted(intervals):
        if b > end:
            total += b - max(a, end)
            end = b
    return total

def summary(events, wall):
    iv = {k: [(t - d, t) for kind, t, d, _ in events if kind == k] for k in ("trace", "lower", "xla")}
    x = measure(iv["xla"])
    lx = measure(iv["lower"] + iv["xla"])
    tlx = measure(iv["trace"] + iv["lower"] + iv["xla"])
    programs = {}
    for kind, _, d, name in events:
        p = programs.setdefault(name, {"trace": 0.0, "lower": 0.0, "xla": 0.0, "n": 0})
        p[kind] += d
        p["n"] += kind == "xla"
    ranked = sorted(programs.items(), key=lambda kv: -(kv[1]["xla"] + kv[1]["trace"] + kv[1]["lower"]))
    rest = [p for n, p in ranked if n != max(programs, key=lambda n: programs[n]["xla"], default=None)]
    return {"total": wall, "trace": tlx - lx, "lower": lx - x, "xla": x, "other": wall - tlx,
            "compiles": sum(k == "xla" for k, *_ in events), "traces": sum(k == "trace" for k, *_ in events),
            "top": [[n, round(p["trace"], 3), round(p["lower"], 3), round(p["xla"], 3), p["n"]] for n, p in ranked[:4]],
            "rest": [sum(p["n"] for p in rest), round(sum(p["lower"] + p["xla"] for p in rest), 3)]}

def ready(tree):
    for leaf in jax.tree_util.tree_leaves(tree):
        if hasattr(leaf, "block_until_ready"):
            leaf.block_until_ready()

ns = {}
exec(spec["setup"], ns)
result = {"setup": time.perf_counter() - t_process}
for key in ("first", "second"):
    if spec.get(key) is None:
        continue
    code = compile(spec[key], "<" + key + " call>", "exec")
    del log[:], hits[:]
    t0 = time.perf_counter()
    exec(code, ns)
    ready(ns.get("out"))
    wall = time.perf_counter() - t0
    result[key] = dict(summary(list(log), wall), cache_hits=len(hits))
    ns["out_" + key] = ns.pop("out", None)
result["rolljax"] = getattr(sys.modules.get("rolljax"), "__file__", "")
if spec.get("check"):
    try:
        exec(spec["check"], ns)
        result["check"] = "ok"
    except Exception as error:
        result["check"] = "FAILED: " + type(error).__name__ + ": " + str(error)[:200]
print(MARK + json.dumps(result))
""".replace("MARK", repr(MARK))


class Case(NamedTuple):
    name: str  # the call, as the table shows it
    where: str  # the block it comes from
    setup: str
    first: str | None  # statements that set ``out``
    second: str | None
    goal: float | None  # seconds for the first call; None: reported only
    check: str | None = None  # run on ``out_first`` after both calls
    quick: bool = False
    cli: str | None = None  # "paper" / "design": a console command, run twice in fresh processes
    goal_second: float | None = None  # a console command: seconds for the second process (cache filled)


TEN = """
import jax, jax.numpy as jnp
import rolljax
from rolljax import surfaces, paths
jax.config.update("jax_enable_x64", True)  # float64 (JAX defaults to float32); set it before any computation

fixed = rolljax.curve_on_surface(surfaces.torus(2.0, 0.7), paths.line([0.2, 0.3], [0.35, 0.6]))
moving = rolljax.curve_on_surface(surfaces.sphere(0.4), lambda t: jnp.stack([1.5 + 0.3 * jnp.sin(t), 0.8 * t]),
                                  orientation=-1)
contact = rolljax.Contact(fixed, moving)
sigma = lambda t: 1.0 + 0.3 * jnp.sin(t)
"""

BATCH = """
import jax, jax.numpy as jnp
import rolljax
jax.config.update("jax_enable_x64", True)  # float64 (JAX defaults to float32); set it before any computation

def omega(v0, state):
    return rolljax.angular_velocity(rolljax.examples.viviani_paraboloid(1.0, v0), state, 1.0)

states = jnp.stack([jnp.linspace(0.0, 3.0, 1000), jnp.linspace(-1.0, 1.0, 1000)], -1)
states2 = states * 0.9 + 0.05
state0, state0b = states[0], states2[0]
v0s, v0s2 = jnp.array([0.0, 0.5, 1.0]), jnp.array([0.1, 0.6, 0.9])
jit_vmap = jax.jit(jax.vmap(omega, in_axes=(None, 0)))
grid = jax.jit(jax.vmap(jax.vmap(omega, in_axes=(None, 0)), in_axes=(0, None)))
jac = jax.jit(jax.jacfwd(omega))
"""

HIGHER = """
import jax, jax.numpy as jnp
import rolljax
from rolljax import examples
jax.config.update("jax_enable_x64", True)  # float64 (JAX defaults to float32); set it before any computation

contact = examples.viviani_paraboloid(1.0, 0.5)
sigma = lambda t: 1.0 + 0.3 * jnp.sin(t)
"""

DESIGN = """
import jax, jax.numpy as jnp
import rolljax
from rolljax import examples, losses
jax.config.update("jax_enable_x64", True)  # float64 (JAX defaults to float32); set it before any computation

s = jnp.linspace(0.0, 3.0, 50)
start = jnp.array([0.3, 0.2])

@jax.jit
def kinematics(p):
    contact = examples.viviani_paraboloid(p[0], p[1])
    return losses.kinematics_at(contact, rolljax.paired_states(contact, start, s))
"""

FIT = DESIGN + """
target = kinematics(jnp.array([1.3, 0.7])).omega
loss = lambda p: losses.omega_tracking(kinematics(p), target)
"""

DOCS_BATCH = """
import jax, jax.numpy as jnp
import rolljax
from rolljax import examples
jax.config.update("jax_enable_x64", True)  # float64 (JAX defaults to float32); set it before any computation

contact = examples.viviani_paraboloid(1.0, 0.5)
states = jnp.stack([jnp.linspace(0, 3, 10_000), jnp.linspace(-1, 1, 10_000)], -1)
sigmas = jnp.linspace(0.5, 2.0, 10_000)
states2, sigmas2 = states * 0.9 + 0.05, sigmas * 1.1

def omega_of(R, v0, s):
    return rolljax.angular_velocity(examples.viviani_paraboloid(R, v0), s, 1.0)

radii, offsets = jnp.linspace(0.8, 1.5, 4), jnp.array([0.0, 0.5, 1.0])
radii2, offsets2 = radii + 0.05, offsets + 0.05
R, v0 = jnp.linspace(0.8, 1.5, 100), jnp.linspace(0.0, 1.0, 100)
s0 = jnp.zeros((100, 2))
R2, v02, s02 = R + 0.05, v0 * 0.9, s0 + 0.1
f_omega = jax.jit(jax.vmap(lambda s, g: rolljax.angular_velocity(contact, s, g)))
f_grid = jax.jit(jax.vmap(jax.vmap(jax.vmap(omega_of, (None, None, 0)), (None, 0, None)), (0, None, None)))
f_kin = jax.jit(jax.vmap(lambda s: rolljax.kinematics(contact, s, 1.0)))
f_roll = jax.jit(jax.vmap(lambda r, v, s: rolljax.roll(examples.viviani_paraboloid(r, v), s, 1.0, 3.0, 300)))
"""

DOCS_SHARD = DOCS_BATCH + """
from jax.sharding import NamedSharding, PartitionSpec as P

mesh = jax.make_mesh((jax.device_count(),), ("batch",), axis_types=(jax.sharding.AxisType.Auto,))
states = jax.device_put(states, NamedSharding(mesh, P("batch")))
states2 = jax.device_put(states2, NamedSharding(mesh, P("batch")))
f_sharded = jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(contact, s, 1.0)))
"""

FORWARD = """
import jax.numpy as jnp, rolljax
from rolljax import surfaces, paths
import jax
jax.config.update("jax_enable_x64", True)  # float64 (JAX defaults to float32); set it before any computation

plane, ball = surfaces.plane(), surfaces.sphere(1.0)
c0 = rolljax.ContactPoint(uv_fixed=jnp.zeros(2), uv_moving=jnp.array([jnp.pi / 2, 0.0]), angle=jnp.pi / 2)
c1 = rolljax.ContactPoint(uv_fixed=jnp.array([0.1, -0.1]), uv_moving=jnp.array([jnp.pi / 2 - 0.1, 0.2]),
                          angle=jnp.pi / 2 + 0.1)
omega = lambda t: jnp.array([0.0, 1.0, 0.0])
circle = paths.circle([0.0, 0.0], 2.0, rate=0.5)
"""

AMBIENT = """
import jax.numpy as jnp, rolljax
import jax
jax.config.update("jax_enable_x64", True)  # float64 (JAX defaults to float32); set it before any computation

fixed_surface, moving_surface = rolljax.surfaces.implicit_plane(), rolljax.surfaces.implicit_sphere(0.5)
a0 = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0., 0., -0.5]), jnp.eye(3))
a1 = rolljax.AmbientContact(jnp.array([0.1, -0.1, 0.0]), jnp.array([0., 0., -0.5]), jnp.eye(3))
omega = lambda t: jnp.array([0.0, 1.0, 0.0])
"""


def cases() -> list[Case]:
    readme = "README, ten-line example"
    out = [
        Case("angular_velocity", readme, TEN, "out = rolljax.angular_velocity(contact, jnp.array([0.0, 0.0]), 1.0)",
             "out = rolljax.angular_velocity(contact, jnp.array([0.05, 0.1]), 1.2)", 3.0, quick=True),
        Case("angular_velocity_contact", readme, TEN,
             "out = rolljax.angular_velocity_contact(contact, jnp.array([0.0, 0.0]), 1.0)",
             "out = rolljax.angular_velocity_contact(contact, jnp.array([0.05, 0.1]), 1.2)", 3.0),
        Case("roll(steps=300), sigma(t)", readme, TEN,
             "out = rolljax.roll(contact, jnp.array([0.0, 0.0]), sigma, duration=3.0, steps=300)",
             "out = rolljax.roll(contact, jnp.array([0.05, 0.1]), sigma, duration=2.5, steps=300)", 3.0),
        Case("rolling_errors(steps=300)", readme, TEN,
             "out = rolljax.rolling_errors(contact, jnp.array([0.0, 0.0]), 1.0, duration=3.0, steps=300)",
             "out = rolljax.rolling_errors(contact, jnp.array([0.05, 0.1]), 1.2, duration=2.5, steps=300)", 3.0,
             check="assert float(out_first.slip.max()) < 1e-9"),
    ]
    where = "README, batching and differentiation"
    out += [
        Case("jit(vmap(omega)), 1000 states", where, BATCH, "out = jit_vmap(0.5, states)",
             "out = jit_vmap(0.6, states2)", 3.0, check="assert out_first.shape == (1000, 3)", quick=True),
        Case("jit(vmap(vmap(omega))), (3, 1000)", where, BATCH, "out = grid(v0s, states)",
             "out = grid(v0s2, states2)", 3.0, check="assert out_first.shape == (3, 1000, 3)"),
        Case("jit(jacfwd(omega))", where, BATCH, "out = jac(0.5, state0)", "out = jac(0.6, state0b)", 3.0,
             check="assert out_first.shape == (3,)"),
    ]
    where = "README, higher-order derivatives"
    out += [
        Case("motion_derivatives(order=6), sigma(t)", where, HIGHER,
             "out = rolljax.motion_derivatives(contact, jnp.array([0.3, 0.2]), sigma, order=6)",
             "out = rolljax.motion_derivatives(contact, jnp.array([0.25, 0.1]), sigma, order=6)", 3.0,
             check="assert out_first.omega.shape == (7, 3) and out_first.rotation.shape == (7, 3, 3)"),
        Case("point_derivatives(order=3)", where, HIGHER,
             "out = rolljax.point_derivatives(contact, jnp.array([0.3, 0.2]), 1.0, jnp.zeros(3), order=3)",
             "out = rolljax.point_derivatives(contact, jnp.array([0.25, 0.1]), 1.1, jnp.ones(3), order=3)", 3.0),
        Case("point_velocity", where, HIGHER,
             "out = rolljax.point_velocity(contact, jnp.array([0.3, 0.2]), 1.0, jnp.zeros(3))",
             "out = rolljax.point_velocity(contact, jnp.array([0.25, 0.1]), 1.1, jnp.ones(3))", 3.0),
    ]
    where = "README, contact-path design"
    out += [
        Case("jit(kinematics_at(paired_states))", where, DESIGN, "out = kinematics(jnp.array([1.3, 0.7])).omega",
             "out = kinematics(jnp.array([1.25, 0.65])).omega", 3.0),
        Case("fit (L-BFGS), recover (R, v0)", where, FIT, "out = rolljax.fit(loss, jnp.array([1.0, 0.2]))",
             "out = rolljax.fit(loss, jnp.array([1.1, 0.3]))", 8.0,
             check="assert out_first.converged and jnp.allclose(out_first.params, jnp.array([1.3, 0.7]), rtol=1e-6)"),
    ]
    where = "docs/batching.md"
    out += [
        Case("jit(vmap(angular_velocity)), 1e4 states", where, DOCS_BATCH, "out = f_omega(states, sigmas)",
             "out = f_omega(states2, sigmas2)", 3.0),
        Case("jit(vmap^3(omega_of)), (4, 3, 1e4)", where, DOCS_BATCH, "out = f_grid(radii, offsets, states)",
             "out = f_grid(radii2, offsets2, states2)", 3.0, check="assert out_first.shape == (4, 3, 10_000, 3)"),
        Case("jit(vmap(kinematics)), 1e4 states", where, DOCS_BATCH, "out = f_kin(states)", "out = f_kin(states2)",
             3.0),
        Case("jit(vmap(roll)), 100 contacts x 300", where, DOCS_BATCH, "out = f_roll(R, v0, s0)",
             "out = f_roll(R2, v02, s02)", 3.0),
        Case("jit(vmap(angular_velocity)), sharded", where, DOCS_SHARD, "out = f_sharded(states)",
             "out = f_sharded(states2)", 3.0),
    ]
    where = "docs/forward.md"
    out += [
        Case("roll_forward, plane-ball (steps=100)", where, FORWARD,
             "out = rolljax.roll_forward(plane, ball, c0, omega=omega, duration=1.0, steps=100)",
             "out = rolljax.roll_forward(plane, ball, c1, omega=omega, duration=0.9, steps=100)", 3.0),
        Case("roll_along, plane-ball (steps=800)", where, FORWARD,
             "out = rolljax.roll_along(plane, circle, ball, uv_moving0=jnp.array([jnp.pi / 2, 0.0]), "
             "angle0=jnp.pi / 2, duration=4 * jnp.pi, steps=800)",
             "out = rolljax.roll_along(plane, circle, ball, uv_moving0=jnp.array([jnp.pi / 2 - 0.1, 0.2]), "
             "angle0=jnp.pi / 2 + 0.1, duration=3 * jnp.pi, steps=800)", 3.0),
    ]
    where = "motion_derivatives by order (README's contact and sigma(t))"
    for order in (1, 2, 3, 4):
        out.append(Case(f"motion_derivatives(order={order})", where, HIGHER,
                        f"out = rolljax.motion_derivatives(contact, jnp.array([0.3, 0.2]), sigma, order={order})",
                        f"out = rolljax.motion_derivatives(contact, jnp.array([0.25, 0.1]), sigma, order={order})",
                        3.0, quick=order == 2))
    where = "by steps"
    for steps in (10, 100, 1000):
        out += [
            Case(f"roll(steps={steps}), ten-line contact, sigma(t)", where, TEN,
                 f"out = rolljax.roll(contact, jnp.array([0.0, 0.0]), sigma, duration=3.0, steps={steps})",
                 f"out = rolljax.roll(contact, jnp.array([0.05, 0.1]), sigma, duration=2.5, steps={steps})", 3.0,
                 quick=steps == 10),
            Case(f"rolling_errors(steps={steps}), ten-line contact", where, TEN,
                 f"out = rolljax.rolling_errors(contact, jnp.array([0.0, 0.0]), 1.0, duration=3.0, steps={steps})",
                 f"out = rolljax.rolling_errors(contact, jnp.array([0.05, 0.1]), 1.2, duration=2.5, steps={steps})",
                 3.0),
            Case(f"roll_forward(steps={steps}), charts plane-ball", where, FORWARD,
                 f"out = rolljax.roll_forward(plane, ball, c0, omega=omega, duration=1.0, steps={steps})",
                 f"out = rolljax.roll_forward(plane, ball, c1, omega=omega, duration=0.9, steps={steps})", 3.0),
            Case(f"roll_forward(steps={steps}), chart-free plane-ball", where, AMBIENT,
                 f"out = rolljax.roll_forward(fixed_surface, moving_surface, a0, omega, 1.0, {steps})",
                 f"out = rolljax.roll_forward(fixed_surface, moving_surface, a1, omega, 0.9, {steps})", 3.0,
                 quick=steps == 10),
        ]
    for command, goals in (("paper", (15.0, 5.0)), ("design", (None, None))):
        out.append(Case(f"`rolljax {command}` (process)", "README, console commands", "", None, None, goals[0],
                        cli=command, goal_second=goals[1]))
    return out


def child_env(classic: bool) -> dict:
    flags = os.environ.get("XLA_FLAGS", "").replace(FLAG, "").strip()
    if classic:
        flags = (flags + " " + FLAG).strip()
    return dict(os.environ, XLA_FLAGS=flags, JAX_PLATFORMS="cpu")


def run_child(spec: dict, env: dict, cwd: str, timeout: float = 900.0) -> dict:
    """One fresh process; its JSON result, the process's wall time added as ``process``."""
    t0 = time.perf_counter()
    try:
        res = subprocess.run([sys.executable, "-c", CHILD, json.dumps(spec)], capture_output=True, text=True,
                             env=env, cwd=cwd, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:.0f} s"}
    wall = time.perf_counter() - t0
    lines = [line for line in res.stdout.splitlines() if line.startswith(MARK)]
    if res.returncode != 0 or not lines:
        lines = res.stderr.strip().splitlines() or ["no output"]
        raised = [line for line in lines if re.match(r"[A-Za-z_][\w.]*(Error|Exception|Interrupt)\b", line)]
        return {"error": f"exit {res.returncode}: {(raised or lines)[-1][:200]}"}
    return dict(json.loads(lines[-1][len(MARK):]), process=wall)


def run_case(case: Case, env: dict, cwd: str) -> dict:
    if case.cli is None:
        return run_child(dict(setup=case.setup, first=case.first, second=case.second, check=case.check), env, cwd)
    spec = dict(setup="", first=f"import rolljax.cli\nrolljax.cli.main([{case.cli!r}])\nout = None", second=None)
    env = dict(env, JAX_COMPILATION_CACHE_DIR=tempfile.mkdtemp(prefix="cache_", dir=cwd))  # empty, then filled
    runs = [run_child(spec, env, cwd) for _ in range(2)]
    bad = [r for r in runs if "error" in r]
    if bad:
        return bad[0]
    first = dict(runs[0]["first"], total=runs[0]["process"])  # the whole process: start, imports, command
    second = dict(runs[1]["first"], total=runs[1]["process"])
    return {"first": first, "second": second, "setup": runs[0]["setup"]}


def median_result(results: list[dict]) -> dict:
    ok = [r for r in results if "error" not in r]
    if not ok:
        return results[0]
    if len(ok) == 1:
        return ok[0]
    out = dict(ok[0])
    for key in ("first", "second"):
        if key in out:
            out[key] = dict(ok[0][key])
            for field in ("total", "trace", "lower", "xla", "other"):
                out[key][field] = float(np.median([r[key][field] for r in ok]))
            out[key]["compiles"] = max(r[key]["compiles"] for r in ok)
            out[key]["traces"] = max(r[key]["traces"] for r in ok)
    return out


def verdict(case: Case, res: dict) -> str:
    if "error" in res:
        return "error"
    if case.goal is None:
        return "-"
    first_ok = res["first"]["total"] < case.goal
    if case.cli:  # a second process compiles again (its compilations are persistent-cache hits): timed instead
        second_ok = case.goal_second is None or res["second"]["total"] < case.goal_second
    else:
        second_ok = res["second"]["compiles"] == 0
    if first_ok and second_ok:
        return "yes"
    late = "2nd process" if case.cli else "2nd compiles"
    return "no (" + ", ".join(["first call"] * (not first_ok) + [late] * (not second_ok)) + ")"


def rows(selected: list[Case], results: list[dict]) -> list[list[str]]:
    table = []
    for case, res in zip(selected, results):
        if "error" in res:
            table.append([case.name, res["error"], "", "", "", "", "", "", "error"])
            continue
        f, s = res["first"], res["second"]
        goal = "-" if case.goal is None else f"< {case.goal:.0f} s, 2nd: 0 compiles"
        if case.cli and case.goal is not None:
            goal = f"< {case.goal:.0f} s, 2nd: < {case.goal_second:.0f} s"
        second = f"{s['total']:.2f} s" if case.cli else f"{s['total'] * 1e3:.1f} ms"
        check = res.get("check")
        name = case.name + ("" if check in (None, "ok") else f" [check {check}]")
        table.append([name, f"{f['total']:.2f} s", f"{f['trace']:.2f}", f"{f['lower']:.2f}", f"{f['xla']:.2f}",
                      f"{f['other']:.2f}", second, f"{s['compiles']} / {s['traces']}"
                      + (f" ({s.get('cache_hits', 0)} cache hits)" if case.cli else ""), goal, verdict(case, res)])
    return table


HEADER = ["call", "first call", "trace", "lower", "XLA", "other", "second call", "2nd compiles / traces", "goal",
          "met?"]


def print_plain(table: list[list[str]]) -> None:
    widths = [max(len(str(r[i])) for r in [HEADER, *table] if i < len(r)) for i in range(len(HEADER))]
    for r in [HEADER, *table]:
        print("  ".join(str(c).ljust(w) if i == 0 else str(c).rjust(w) for i, (c, w) in enumerate(zip(r, widths))))


def markdown(selected: list[Case], table: list[list[str]]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|---|" + "---:|" * 7 + "---|---|"]
    where = None
    for case, r in zip(selected, table):
        if case.where != where:
            where = case.where
            lines.append(f"| *{where}* |" + " |" * (len(HEADER) - 1))
        lines.append("| " + " | ".join([f"`{r[0]}`" if not r[0].startswith("`") else r[0], *r[1:]]) + " |")
    return "\n".join(lines)


PROGRAM_CHILD = r"""
import json, re, sys, time
import jax, jax.numpy as jnp
jax.config.update("jax_enable_x64", True)
import rolljax
from rolljax import examples, paths, surfaces
from rolljax._contact.curve_pair import kinematics_unchecked
from rolljax._geometry.frame import frame_components

fixed = rolljax.curve_on_surface(surfaces.torus(2.0, 0.7), paths.line([0.2, 0.3], [0.35, 0.6]))
moving = rolljax.curve_on_surface(surfaces.sphere(0.4), lambda t: jnp.stack([1.5 + 0.3 * jnp.sin(t), 0.8 * t]),
                                  orientation=-1)
ten, viv = rolljax.Contact(fixed, moving), examples.viviani_paraboloid(1.0, 0.5)
sigma = lambda t: 1.0 + 0.3 * jnp.sin(t)
s0, batch = jnp.array([0.1, 0.2]), jnp.zeros((10_000, 2)) + jnp.array([0.1, 0.2])
PROGRAMS = {
    "kinematics, ten-line contact": (lambda s: kinematics_unchecked(ten, s, 1.0), s0),
    "kinematics(...).omega only, ten-line contact": (lambda s: kinematics_unchecked(ten, s, 1.0).omega, s0),
    "frame and invariants of A's curve (torus), ten-line": (lambda t: frame_components(fixed, t), s0[0]),
    "frame and invariants of B's curve (sphere), ten-line": (lambda t: frame_components(moving, t), s0[0]),
    "kinematics, example B": (lambda s: kinematics_unchecked(viv, s, 1.0), s0),
    "kinematics(...).omega only, example B": (lambda s: kinematics_unchecked(viv, s, 1.0).omega, s0),
    "vmap(kinematics), example B, 1e4 states": (jax.vmap(lambda s: kinematics_unchecked(viv, s, 1.0)), batch),
    "vmap(kinematics(...).omega), example B, 1e4": (jax.vmap(lambda s: kinematics_unchecked(viv, s, 1.0).omega),
                                                    batch),
    "motion_derivatives order 1, example B, sigma(t)": (lambda s: rolljax.motion_derivatives(viv, s, sigma, 1), s0),
    "motion_derivatives order 2, example B, sigma(t)": (lambda s: rolljax.motion_derivatives(viv, s, sigma, 2), s0),
    "motion_derivatives order 3, example B, sigma(t)": (lambda s: rolljax.motion_derivatives(viv, s, sigma, 3), s0),
    "roll, ten-line contact, sigma(t), 10 steps": (lambda s: rolljax.roll(ten, s, sigma, 3.0, 10), s0),
    "rolling_errors, ten-line contact, 10 steps": (lambda s: rolljax.rolling_errors(ten, s, 1.0, 3.0, 10), s0),
}
if sys.argv[1] == "list":
    print("JSON " + json.dumps(list(PROGRAMS)))
    raise SystemExit
fn, x = PROGRAMS[sys.argv[1]]

def count(jaxpr):
    n = 0
    for eqn in jaxpr.eqns:
        n += 1
        for param in eqn.params.values():
            for sub in param if isinstance(param, (list, tuple)) else [param]:
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    n += count(inner)
    return n

t0 = time.perf_counter(); traced = jax.jit(fn).trace(x)
t1 = time.perf_counter(); lowered = traced.lower()
t2 = time.perf_counter(); compiled = lowered.compile()
t3 = time.perf_counter()
hlo = compiled.as_text()
print("JSON " + json.dumps(dict(trace=t1 - t0, lower=t2 - t1, xla=t3 - t2, eqns=count(traced.jaxpr),
                                instructions=sum(" = " in line for line in hlo.splitlines()),
                                fusions=len(re.findall(r"^\s*(?:ROOT )?\S+ = \S+ fusion\(", hlo, re.M)))))
"""


def program_sizes() -> None:
    """``--programs``: the main programs behind the slow calls, traced, lowered and compiled by hand
    (``jax.jit(f).trace(x).lower().compile()``, a fresh process per program and setting), with their size:
    jaxpr equations (nested ones included), instructions and fusions of the optimised HLO.  Under
    ``jax.jit`` of the user's, as here, the library's eager checks and caches are traced through."""

    def child(arg: str, flags: str) -> dict:
        env = dict(child_env(False), XLA_FLAGS=flags)
        res = subprocess.run([sys.executable, "-c", PROGRAM_CHILD, arg], capture_output=True, text=True, env=env)
        lines = [line for line in res.stdout.splitlines() if line.startswith("JSON ")]
        if not lines:
            raise RuntimeError(f"{arg}: {(res.stderr.strip().splitlines() or ['no output'])[-1]}")
        return json.loads(lines[-1][5:])

    base = child_env(False)["XLA_FLAGS"]
    print("| program | jaxpr eqns | HLO instructions | fusions | trace | lower | XLA (default) | XLA (classic) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in child("list", base):
        a, b = child(name, base), child(name, (base + " " + FLAG).strip())
        print(f"| {name} | {a['eqns']} | {a['instructions']} | {a['fusions']} | {a['trace']:.2f} | {a['lower']:.2f} | "
              f"{a['xla']:.2f} | {b['xla']:.2f} |", flush=True)
    load = os.getloadavg()
    print(f"\nload average at end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a subset (one call per kind, no console commands)")
    parser.add_argument("--classic", action="store_true", help=f"XLA_FLAGS={FLAG} (XLA's classic CPU emitters)")
    parser.add_argument("--repeat", type=int, default=1, help="fresh processes per call, medians (default 1)")
    parser.add_argument("--only", default="", help="run only the calls whose name contains one of these "
                                                   "comma-separated texts")
    parser.add_argument("--markdown", default="", help="also write the markdown table to this file")
    parser.add_argument("--json", default="", help="also write every result (with the top programs) to this file")
    parser.add_argument("--programs", action="store_true", help="instead: the sizes and compile times of the main "
                                                                    "programs, default and classic emitters")
    args = parser.parse_args()
    if args.programs:
        program_sizes()
        return
    only = [text for text in args.only.split(",") if text] or [""]
    selected = [c for c in cases() if (c.quick or not args.quick) and any(text in c.name for text in only)]
    env = child_env(args.classic)
    load0, start = os.getloadavg(), time.perf_counter()
    import jax  # noqa: PLC0415  (only for the version string; the measurements run in subprocesses)

    emitters = f"classic emitters ({FLAG})" if args.classic else "XLA's default flags"
    print(f"bench_compile: {len(selected)} calls, {emitters}, jax {jax.__version__}, {platform.machine()}, "
          f"{os.cpu_count()} cores, {datetime.datetime.now():%Y-%m-%d %H:%M}, load average at start "
          f"{load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}", flush=True)
    results = []
    with tempfile.TemporaryDirectory(prefix="bench_compile_") as cwd:
        for case in selected:
            res = median_result([run_case(case, env, cwd) for _ in range(args.repeat)])
            results.append(res)
            if "error" in res:
                print(f"  {case.name}: {res['error']}", flush=True)
                continue
            f, s = res["first"], res["second"]
            top = "; ".join(f"{n} (trace {t:.2f}, XLA {x:.2f}, {k} compiles)" for n, t, _, x, k in f.get("top", [])[:2])
            top += "; the other programs: {} compiles, lower + XLA {:.2f} s".format(*f.get("rest", (0, 0.0)))
            print(f"  {case.name}: first {f['total']:.2f} s (trace {f['trace']:.2f}, lower {f['lower']:.2f}, "
                  f"XLA {f['xla']:.2f}, {f['compiles']} compiles), second {s['total']:.3f} s ({s['compiles']} "
                  f"compiles, {s.get('cache_hits', 0)} persistent-cache hits; trace {s['trace']:.2f}, lower "
                  f"{s['lower']:.2f}, XLA {s['xla']:.2f}){'; check ' + res['check'] if res.get('check') else ''}; "
                  f"top: {top}", flush=True)
    load1 = os.getloadavg()
    where = sorted({os.path.dirname(r["rolljax"]) for r in results if r.get("rolljax")})
    print("rolljax measured: " + ", ".join(where))
    table = rows(selected, results)
    print()
    print_plain(table)
    md = markdown(selected, table)
    print("\n" + md)
    imports = [r["setup"] for r, c in zip(results, selected) if "setup" in r and c.cli is None]
    print(f"\nsetup of each process (start, import jax and rolljax, the block's setup), median: "
          f"{np.median(imports) if imports else float('nan'):.2f} s (not in the first call)")
    print(f"load average at end {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}; run time "
          f"{time.perf_counter() - start:.0f} s (a shared machine: single runs are noisy)")
    if args.markdown:
        with open(args.markdown, "w") as fh:
            fh.write(md + "\n")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump([dict(name=c.name, where=c.where, goal=c.goal, **r) for c, r in zip(selected, results)], fh,
                      indent=1)


if __name__ == "__main__":
    main()
