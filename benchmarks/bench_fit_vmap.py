"""A batch of fits under ``jax.vmap`` against one fit: multi-start design on the plate-ball problem.

    python benchmarks/bench_fit_vmap.py [--quick] [--starts 64] [--eager 4]

The plate-ball loss (``rolljax.examples.plate_ball``, or the CLI's ``_reorientation_loss`` and
``_initial_loop`` where that does not exist), float64, ``fit(loss, p0, steps=100, tol=1e-12)``.
The start loop's 12 control-point coordinates are perturbed by N(0, 0.05^2) each, one perturbation
per start (seed 0).  After compilation, interleaved repeats, medians:

  (a) one fit, ``jax.jit(lambda p0: fit(loss, p0))``, on each of the first 8 starts in turn;
  (b) ``jax.jit(jax.vmap(lambda p0: fit(loss, p0)))`` over all the starts;

and the ratio b / a (the goal: at most 3) and b / (starts x a), the same for the loss's
``value_and_grad`` alone (what each iteration of the loop evaluates), and the compile times.
Then every lane of (b) is checked against (a) on its start (same steps and status, parameters and
losses), and the first ``--eager`` lanes against an eager ``rolljax.fit`` (which compiles its loop
on each call, about as long as (a)'s compile, hence only a few).  Ratios, not seconds, are the
result: the machine is shared.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import rolljax  # noqa: E402

STEPS, TOL, SIGMA = 100, 1e-12, 0.05


def problem():
    """``(loss, start, source)``: the plate-ball loss of the loop's interior control points, and its start."""
    plate_ball = getattr(rolljax.examples, "plate_ball", None)
    if plate_ball is not None:
        pb = plate_ball()
        return pb.loss, jnp.asarray(pb.start), "rolljax.examples.plate_ball()"
    from rolljax import cli

    return cli._reorientation_loss, jnp.asarray(cli._initial_loop()), "rolljax.cli._reorientation_loss"


def timed(fn, *args):
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="8 starts, 2 repeats, 1 eager check (a smoke run)")
    parser.add_argument("--starts", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--eager", type=int, default=4, help="lanes checked against an eager rolljax.fit")
    args = parser.parse_args()
    if args.quick:
        args.starts, args.repeats, args.eager = 8, 2, 1
    loss, start, source = problem()
    rng = np.random.default_rng(0)
    starts = start + SIGMA * jnp.asarray(rng.standard_normal((args.starts,) + start.shape))
    print(f"jax {jax.__version__}, {platform.machine()}, {os.cpu_count()} cores, "
          f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}")
    print(f"loss: {source}; {args.starts} starts (start + N(0, {SIGMA}^2)); fit(steps={STEPS}, tol={TOL:g})")

    def fit(p0):
        return rolljax.fit(loss, p0, steps=STEPS, tol=TOL)

    one, many = jax.jit(fit), jax.jit(jax.vmap(fit))
    vg_one, vg_many = jax.jit(jax.value_and_grad(loss)), jax.jit(jax.vmap(jax.value_and_grad(loss)))
    compile_one, compile_many = timed(one, starts[0]), timed(many, starts)
    timed(vg_one, starts[0]), timed(vg_many, starts)
    print(f"compile + first run: one fit {compile_one:.1f} s, vmapped fits {compile_many:.1f} s")

    singles = min(8, args.starts)
    t_one, t_many, t_vg_one, t_vg_many = [], [], [], []
    for _ in range(args.repeats):  # interleaved: one fit on start k, the batch, value_and_grad one and batched
        for k in range(singles):
            t_one.append(timed(one, starts[k]))
            t_vg_one.append(timed(vg_one, starts[k]))
        t_many.append(timed(many, starts))
        t_vg_many.append(timed(vg_many, starts))
    a, b = float(np.median(t_one)), float(np.median(t_many))
    va, vb = float(np.median(t_vg_one)), float(np.median(t_vg_many))
    n = args.starts
    print(f"\n| | one | {n} vmapped | vmapped / one | vmapped / ({n} x one) |")
    print("|---|---:|---:|---:|---:|")
    print(f"| fit (run, after compilation) | {1e3 * a:.1f} ms | {1e3 * b:.1f} ms | {b / a:.1f}x | {b / (n * a):.2f} |")
    print(f"| value_and_grad(loss) | {1e3 * va:.2f} ms | {1e3 * vb:.1f} ms | {vb / va:.1f}x | {vb / (n * va):.2f} |")

    batch = many(starts)
    steps = np.asarray(batch.steps)
    print(f"\nsteps per lane: min {steps.min()}, median {np.median(steps):g}, max {steps.max()}; "
          f"converged {int(np.sum(np.asarray(batch.converged)))} / {n}")
    worst_p = worst_l = 0.0
    for k in range(n):
        ref = one(starts[k])
        assert int(ref.steps) == int(batch.steps[k]) and int(ref.status) == int(batch.status[k]), k
        worst_p = max(worst_p, float(jnp.max(jnp.abs(batch.params[k] - ref.params))))
        m = int(ref.steps) + 1
        worst_l = max(worst_l, float(jnp.max(jnp.abs(batch.losses[k, :m] - ref.losses[:m])) / ref.losses[0]))
    print(f"each lane against (a) on its start: same steps and status; max |params difference| {worst_p:.1e}, "
          f"max |losses difference| / first loss {worst_l:.1e}")
    worst_e = 0.0
    for k in range(min(args.eager, n)):
        eager = rolljax.fit(loss, starts[k], steps=STEPS, tol=TOL)
        assert eager.steps == int(batch.steps[k]) and eager.status == int(batch.status[k]), k
        worst_e = max(worst_e, float(jnp.max(jnp.abs(batch.params[k] - eager.params))))
    print(f"the first {min(args.eager, n)} lanes against an eager rolljax.fit: same steps and status; "
          f"max |params difference| {worst_e:.1e}")


if __name__ == "__main__":
    main()
