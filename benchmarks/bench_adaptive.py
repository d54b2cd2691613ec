"""Integration to a tolerance on the paper's example B, batched: accuracy vs run time vs compile time.

Example B (Viviani's curve on a cylinder against a parabola on a paraboloid), N contacts with random radius,
v0 and start (as benchmarks/bench_batch.py), sigma(t) = 1 + 0.3 sin t, t in [0, 3], 31 samples. Compared:

* rolljax's fixed RK4 (``roll(..., steps=30, substeps=k)``, 30 k steps);
* rolljax's Dormand-Prince 5(4) (``roll(..., steps=30, rtol=r, atol=r)``), with ``max_steps`` first at 400
  and then at the largest attempt count of the batch (the two should cost the same: a batch stops at its
  slowest member);
* diffrax's Tsit5 with its PID controller at the same rtol/atol, on the same vector field (rolljax's state
  rates), its samples by its dense output (``SaveAt(ts=...)``).

Each is ``jax.jit(jax.vmap(...))`` of the states only.  The error is the largest over contacts and samples
against the closed form (arc lengths by elliptic integrals, inverted by Newton's method).  Compile time is
the first call less one run; run time the median of interleaved repeats.  ``--quick``: 100 contacts.

``--cost``: instead, the cost of a batch of 64 contacts with the default ``max_steps`` (1000) against the
same with ``max_steps`` at the batch's need and the slowest member alone, and the compile split (trace,
lowering, XLA; ``jax.jit(f).trace(...).lower().compile()``) of one contact, fixed RK4 against the pair, for
the states alone and for the whole trajectory; times are process CPU time (robust to other processes'
load, as it counts this process's threads only).
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.special import ellipeinc

jax.config.update("jax_enable_x64", True)

import rolljax  # noqa: E402
from rolljax import examples  # noqa: E402
from rolljax._drives.along_curves import state_rates  # noqa: E402

DURATION, SAMPLES = 3.0, 30


def sigma_fn(t):
    return 1.0 + 0.3 * jnp.sin(t)


def contacts(n, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.8, 1.5, n), rng.uniform(0.0, 1.0, n), rng.uniform([0.0, -1.0], [1.0, 1.0], (n, 2))


def closed_form(radius, start, times):
    """(N, n, 2): the state by arc length, S(t) = t + 0.3 (1 - cos t) on both curves, Newton on each."""
    s = times + 0.3 * (1.0 - np.cos(times))
    arc_a = lambda th, r: 2 * np.sqrt(2) * r * ellipeinc(th / 2, 0.5)  # noqa: E731
    arc_b = lambda u: 0.5 * (u * np.sqrt(1 + u * u) + np.arcsinh(u))  # noqa: E731
    r = radius[:, None]
    th, u = start[:, :1] + s / r, start[:, 1:] + s
    target_a, target_b = arc_a(start[:, :1], r) + s, arc_b(start[:, 1:]) + s
    for _ in range(30):
        th = th - (arc_a(th, r) - target_a) / (r * np.sqrt(1 + np.cos(th / 2) ** 2))
        u = u - (arc_b(u) - target_b) / np.sqrt(1 + u * u)
    return np.stack([th, u], -1)


def fixed(substeps):
    return jax.jit(jax.vmap(lambda r, v, s: rolljax.roll(examples.viviani_paraboloid(r, v), s, sigma_fn, DURATION,
                                                         SAMPLES, substeps).state))


def adaptive(rtol, max_steps, batched=True):
    def run(r, v, s):
        traj = rolljax.roll(examples.viviani_paraboloid(r, v), s, sigma_fn, DURATION, SAMPLES, rtol=rtol, atol=rtol,
                            max_steps=max_steps)
        return traj.state, traj.steps_accepted[-1] + traj.steps_rejected[-1]

    return jax.jit(jax.vmap(run) if batched else run)


def with_diffrax(rtol):
    import diffrax

    ts = jnp.linspace(0.0, DURATION, SAMPLES + 1)

    def run(r, v, s):
        contact = examples.viviani_paraboloid(r, v)
        term = diffrax.ODETerm(lambda t, y, args: state_rates(contact, sigma_fn, t, y))
        sol = diffrax.diffeqsolve(term, diffrax.Tsit5(), 0.0, DURATION, None, s,
                                  stepsize_controller=diffrax.PIDController(rtol=rtol, atol=rtol),
                                  saveat=diffrax.SaveAt(ts=ts), max_steps=4096)
        return sol.ys, sol.stats["num_steps"]

    return jax.jit(jax.vmap(run))


def measure(fn, args, repeats):
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    first = time.perf_counter() - t0
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        runs.append(time.perf_counter() - t0)
    run = float(np.median(runs))
    return out, max(first - run, 0.0), run


def cpu_time(fn, args, repeats):
    """(output, median process CPU time of a call after the first)."""
    out = jax.block_until_ready(fn(*args))
    runs = []
    for _ in range(repeats):
        t0 = time.process_time()
        jax.block_until_ready(fn(*args))
        runs.append(time.process_time() - t0)
    return out, float(np.median(runs))


def cost(repeats):
    """Batch of 64 with max_steps 1000 vs at the need vs the slowest member alone; the compile split."""
    inputs = tuple(jnp.asarray(x) for x in contacts(64))
    print("| rtol | attempts (min-max) | batch 64, max_steps 1000 (ms) | batch 64, max_steps at need (ms) | ratio "
          "| slowest member alone, max_steps 1000 (ms) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for rtol in (1e-6, 1e-8, 1e-10, 1e-12):
        out, t_default = cpu_time(adaptive(rtol, None), inputs, repeats)
        need = int(np.max(out[1]))
        _, t_need = cpu_time(adaptive(rtol, need), inputs, repeats)
        slowest = int(np.argmax(out[1]))
        _, t_one = cpu_time(adaptive(rtol, None, batched=False), tuple(x[slowest] for x in inputs), repeats)
        print(f"| {rtol:.0e} | {int(np.min(out[1]))}-{need} | {t_default * 1e3:.2f} | {t_need * 1e3:.2f} | "
              f"{t_default / t_need:.2f} | {t_one * 1e3:.2f} |", flush=True)
    one = tuple(x[0] for x in inputs)
    programs = {
        "fixed RK4 (120 steps), states": lambda r, v, s: rolljax.roll(
            examples.viviani_paraboloid(r, v), s, sigma_fn, DURATION, SAMPLES, 4).state,
        "DP5 rtol 1e-8, states": lambda r, v, s: rolljax.roll(
            examples.viviani_paraboloid(r, v), s, sigma_fn, DURATION, SAMPLES, rtol=1e-8).state,
        "fixed RK4 (120 steps), trajectory": lambda r, v, s: rolljax.roll(
            examples.viviani_paraboloid(r, v), s, sigma_fn, DURATION, SAMPLES, 4),
        "DP5 rtol 1e-8, trajectory": lambda r, v, s: rolljax.roll(
            examples.viviani_paraboloid(r, v), s, sigma_fn, DURATION, SAMPLES, rtol=1e-8),
    }
    print()
    print("| one contact, CPU s | trace | lower | XLA | optimized HLO lines |")
    print("| --- | --- | --- | --- | --- |")
    for name, fn in programs.items():
        t0 = time.process_time()
        traced = jax.jit(fn).trace(*one)
        t1 = time.process_time()
        lowered = traced.lower()
        t2 = time.process_time()
        compiled = lowered.compile()
        t3 = time.process_time()
        print(f"| {name} | {t1 - t0:.2f} | {t2 - t1:.2f} | {t3 - t2:.2f} | {len(compiled.as_text().splitlines())} |",
              flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 contacts instead of 1000")
    parser.add_argument("--cost", action="store_true", help="batch cost against max_steps, and the compile split")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if args.cost:
        cost(max(args.repeats, 15))
        return
    n = 100 if args.quick else 1000
    radius, v0, start = contacts(n)
    inputs = tuple(jnp.asarray(x) for x in (radius, v0, start))
    exact = closed_form(radius, start, np.linspace(0.0, DURATION, SAMPLES + 1))
    rows = []

    def add(name, steps, fn, extract):
        out, compile_s, run_s = measure(fn, inputs, args.repeats)
        states, count = extract(out)
        err = float(np.max(np.abs(np.asarray(states) - exact)))
        rows.append((name, steps if count is None else int(np.max(count)), err, run_s, compile_s))
        print(f"{name:38s} steps {rows[-1][1]:5d}  error {err:8.1e}  run {run_s * 1e3:8.1f} ms  "
              f"compile {compile_s:5.2f} s", flush=True)
        return count

    for substeps in (2, 4, 7, 34):
        add(f"fixed RK4, {SAMPLES * substeps} steps", SAMPLES * substeps, fixed(substeps), lambda o: (o, None))
    for rtol in (1e-6, 1e-8, 1e-10, 1e-12):
        count = add(f"rolljax DP5, rtol {rtol:.0e}, max_steps 400", 0, adaptive(rtol, 400), lambda o: o)
        bound = int(np.max(count))
        add(f"rolljax DP5, rtol {rtol:.0e}, max_steps {bound}", 0, adaptive(rtol, bound), lambda o: o)
        add(f"diffrax Tsit5+PID, rtol {rtol:.0e}", 0, with_diffrax(rtol), lambda o: o)
    print()
    print(f"| integrator ({n} contacts) | steps (max) | max error | run (ms) | compile (s) |")
    print("| --- | --- | --- | --- | --- |")
    for name, steps, err, run_s, compile_s in rows:
        print(f"| {name} | {steps} | {err:.1e} | {run_s * 1e3:.1f} | {compile_s:.2f} |")


if __name__ == "__main__":
    main()
