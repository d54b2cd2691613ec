"""Batched evaluation against hand-written closed forms (issue 4), on the paper's example B.

    python benchmarks/bench_batch.py [--quick]

Prints, for N random contact states (float64, after compilation, medians of
interleaved repeats):

  (a) rolljax.angular_velocity, jitted and vmapped (autodiff of the curves);
  (b) the closed form (29), (34), (16) hand-written in vectorised NumPy;
  (c) the same closed form in jitted JAX;

the ratios a/b and a/c, the compile time of (a), and the peak memory of (a) at the
largest N (XLA's buffer sizes, and the process's peak RSS in a fresh subprocess).
Then rolljax.roll of 1,000 contacts (random R, v0 and start) for 1,000 steps,
batched, against a loop of scipy.integrate.solve_ivp over the same contacts at
matching accuracy.  Ratios, not seconds, are the result: the machine is shared.
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import subprocess
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import rolljax  # noqa: E402
from rolljax import examples  # noqa: E402

R_, V0 = 1.0, 0.5


def omega_closed_form(xp, theta, u, R=R_, v0=V0):
    """Eqs. (27)-(29), (32)-(34) and (16) by hand, for the array module ``xp``; returns (N, 3).

    With ``xp = numpy`` this is (b), vectorised NumPy; with ``xp = jax.numpy`` under
    ``jax.jit`` it is (c).
    """
    c, s = xp.cos(theta), xp.sin(theta)
    ch, sh = xp.cos(0.5 * theta), xp.sin(0.5 * theta)
    q = 1.0 + ch * ch
    sq = xp.sqrt(q)
    e1 = xp.stack([-s, c, ch]) / sq
    e3 = xp.stack([c, s, xp.zeros_like(c)])
    e2 = xp.stack([e3[1] * e1[2] - e3[2] * e1[1], e3[2] * e1[0] - e3[0] * e1[2], e3[0] * e1[1] - e3[1] * e1[0]])
    kg = -sh / (2 * R * q * sq)
    kn = -1.0 / (R * q)
    tg = ch / (R * q)
    u2 = u * u + 1.0
    w = u2 + v0 * v0
    sw = xp.sqrt(w)
    kgb = -v0 / (u2 * xp.sqrt(u2) * sw)
    knb = -1.0 / (u2 * sw)
    tgb = -u * v0 / (u2 * w)
    wx, wy, wz = -(tgb - tg), knb - kn, -(kgb - kg)
    return (wx * e1 + wy * e2 + wz * e3).T


def omega_numpy(theta, u):
    """(b)."""
    return omega_closed_form(np, theta, u)


CONTACT = examples.viviani_paraboloid(R_, V0)


def make_a():
    return jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(CONTACT, s, 1.0)))


def make_c():
    return jax.jit(lambda s: omega_closed_form(jnp, s[:, 0], s[:, 1]))


def states(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform([-6.0, -2.0], [6.0, 2.0], (n, 2))


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        jax.block_until_ready(out)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def mean_time(fn, calls):
    """Seconds per call over ``calls`` back-to-back calls (one sample of the interleaved repeats)."""
    jax.block_until_ready(fn())
    t0 = time.perf_counter()
    for _ in range(calls):
        out = fn()
    jax.block_until_ready(out)
    return (time.perf_counter() - t0) / calls


def peak_rss_subprocess(n):
    """Peak RSS (MB) of a fresh process that evaluates (a) at N = n, minus its RSS before."""
    code = f"""
import resource, jax
jax.config.update("jax_enable_x64", True)
import numpy as np, jax.numpy as jnp, rolljax
c = rolljax.examples.viviani_paraboloid({R_}, {V0})
f = jax.jit(jax.vmap(lambda s: rolljax.angular_velocity(c, s, 1.0)))
s = jnp.asarray(np.random.default_rng(0).uniform([-6, -2], [6, 2], (1000, 2)))
jax.block_until_ready(f(s))
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
s = jnp.asarray(np.random.default_rng(0).uniform([-6, -2], [6, 2], ({n}, 2)))
jax.block_until_ready(f(s))
print(before, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after = map(int, out.stdout.split())
    return after / 1024, (after - before) / 1024


def bench_omega(sizes, repeats):
    f_a, f_c = make_a(), make_c()
    s0 = jnp.asarray(states(sizes[0]))
    t0 = time.perf_counter()
    f_a.lower(s0).compile()
    compile_a = time.perf_counter() - t0
    rows = []
    for n in sizes:
        s_np = states(n)
        s = jnp.asarray(s_np)
        wa, wc, wb = f_a(s), f_c(s), omega_numpy(s_np[:, 0], s_np[:, 1])
        err = max(float(jnp.max(jnp.abs(wa - wc))), float(np.max(np.abs(np.asarray(wa) - wb))))
        assert err < 1e-12, err
        ta, tb, tc = [], [], []
        calls = max(1, 100_000 // n)  # each sample times a run of calls of about 10 ms or more
        for _ in range(repeats):  # interleaved
            ta.append(mean_time(lambda: f_a(s), calls))  # noqa: B023 (called at once)
            tb.append(mean_time(lambda: omega_numpy(s_np[:, 0], s_np[:, 1]), calls))  # noqa: B023
            tc.append(mean_time(lambda: f_c(s), calls))  # noqa: B023
        ta, tb, tc = (float(np.median(x)) for x in (ta, tb, tc))
        rows.append((n, ta / n * 1e9, tb / n * 1e9, tc / n * 1e9, ta / tb, ta / tc, err))
    mem = f_a.lower(jnp.asarray(states(sizes[-1]))).compile().memory_analysis()
    return compile_a, rows, mem


# --- roll: 1,000 contacts, 1,000 steps ------------------------------------------------

def contacts(n, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.8, 1.5, n), rng.uniform(0.0, 1.0, n), rng.uniform([0.0, -1.0], [1.0, 1.0], (n, 2))


def sigma_fn(t):
    return 1.0 + 0.3 * jnp.sin(t)


def roll_batched(duration, steps):
    @jax.jit
    def run(R, v0, s0):
        return jax.vmap(
            lambda r, v, s: rolljax.roll(examples.viviani_paraboloid(r, v), s, sigma_fn, duration, steps).state
        )(R, v0, s0)

    return run


def closed_form_rates(xp, t, a, b, r):
    """The state ODE of example B by hand, with the speeds (26) ``r sqrt(1 + cos^2(a/2))`` and
    ``sqrt(1 + b^2)``; ``xp`` is numpy (for scipy) or jax.numpy."""
    g = 1.0 + 0.3 * xp.sin(t)
    return g / (r * xp.sqrt(1.0 + xp.cos(0.5 * a) ** 2)), g / xp.sqrt(1.0 + b**2)


def scipy_loop(R, v0, s0, duration, steps, rtol, method="RK45"):
    from scipy.integrate import solve_ivp

    t_eval = np.linspace(0.0, duration, steps + 1)
    out = np.empty((len(R), steps + 1, 2))
    for i in range(len(R)):
        r = R[i]

        def rhs(t, y):
            return closed_form_rates(np, t, y[0], y[1], r)

        sol = solve_ivp(rhs, (0.0, duration), s0[i], method=method, t_eval=t_eval, rtol=rtol, atol=rtol * 1e-2)
        out[i] = sol.y.T
    return out


def closed_form_roll(duration, steps, batch_major):
    """The same RK4 on the state ODE written by hand with :func:`closed_form_rates`.

    ``batch_major=False``: one contact's scan, vmapped (what ``roll`` under vmap compiles to);
    ``True``: one scan whose carry holds all contacts as ``(N,)`` arrays.
    """
    h = duration / steps
    f = functools.partial(closed_form_rates, jnp)

    def solve(r, s0):
        def step(carry, _):
            t, a, b = carry
            k1 = f(t, a, b, r)
            k2 = f(t + h / 2, a + h / 2 * k1[0], b + h / 2 * k1[1], r)
            k3 = f(t + h / 2, a + h / 2 * k2[0], b + h / 2 * k2[1], r)
            k4 = f(t + h, a + h * k3[0], b + h * k3[1], r)
            a = a + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            b = b + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            return (t + h, a, b), jnp.stack([a, b], -1)

        _, ys = jax.lax.scan(step, (jnp.zeros((), s0.dtype), s0[..., 0], s0[..., 1]), None, length=steps)
        return jnp.concatenate([s0[None], ys])

    if batch_major:
        return jax.jit(lambda R, v0, s0: solve(R, s0).transpose(1, 0, 2))
    return jax.jit(jax.vmap(lambda r, v, s: solve(r, s)))


def bench_roll(n_contacts, steps, duration=3.0):
    R, v0, s0 = contacts(n_contacts)
    run = roll_batched(duration, steps)
    args = (jnp.asarray(R), jnp.asarray(v0), jnp.asarray(s0))
    t0 = time.perf_counter()
    jax.block_until_ready(run(*args))
    compile_time = time.perf_counter() - t0
    ours = np.asarray(run(*args))
    ref = np.asarray(jax.jit(jax.vmap(
        lambda r, v, s: rolljax.roll(examples.viviani_paraboloid(r, v), s, sigma_fn, duration, steps, substeps=8).state
    ))(*args))
    err_ours = float(np.max(np.abs(ours - ref)))
    # scipy, for each of RK45 and DOP853, at the loosest tolerance that is at least as
    # accurate as rolljax on a sample of the contacts; the faster of the two is reported.
    sub = slice(0, 20)
    best = None
    for method in ("RK45", "DOP853"):
        for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13):
            err_sp = float(np.max(np.abs(scipy_loop(R[sub], v0[sub], s0[sub], duration, steps, rtol, method) - ref[sub])))
            if err_sp <= err_ours:
                break
        t0 = time.perf_counter()
        scipy_loop(R[sub], v0[sub], s0[sub], duration, steps, rtol, method)
        t_sub = time.perf_counter() - t0
        if best is None or t_sub < best[2]:
            best = (method, rtol, t_sub)
    method, rtol, _ = best
    hand = {k: closed_form_roll(duration, steps, k) for k in (False, True)}
    for fn in hand.values():
        np.testing.assert_allclose(np.asarray(fn(*args)), ours, rtol=0, atol=1e-12)
    times = {"ours": [], False: [], True: []}
    for _ in range(7):  # interleaved
        times["ours"].append(median_time(lambda: run(*args), 1))
        for k, fn in hand.items():
            times[k].append(median_time(lambda fn=fn: fn(*args), 1))
    t_ours, t_hand, t_hand_bm = (float(np.median(times[k])) for k in ("ours", False, True))
    t0 = time.perf_counter()
    sp = scipy_loop(R, v0, s0, duration, steps, rtol, method)
    t_sp = time.perf_counter() - t0
    err_sp = float(np.max(np.abs(sp - ref)))
    return dict(compile=compile_time, ours=t_ours, scipy=t_sp, rtol=rtol, method=method, err_ours=err_ours,
                err_scipy=err_sp, hand=t_hand, hand_batch_major=t_hand_bm)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke run")
    args = parser.parse_args(argv)
    sizes = [100, 1000, 10_000] if args.quick else [100, 1000, 10_000, 100_000, 1_000_000]
    repeats = 5 if args.quick else 15
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}, float64")
    compile_a, rows, mem = bench_omega(sizes, repeats)
    print(f"compile time of (a): {compile_a:.2f} s")
    print("| N | (a) rolljax ns/pt | (b) NumPy ns/pt | (c) JAX closed form ns/pt | a/b | a/c |")
    print("|---:|---:|---:|---:|---:|---:|")
    for n, a, b, c, ab, ac, _ in rows:
        print(f"| {n:,} | {a:.1f} | {b:.1f} | {c:.1f} | {ab:.2f} | {ac:.2f} |")
    n = sizes[-1]
    total = mem.argument_size_in_bytes + mem.output_size_in_bytes + mem.temp_size_in_bytes
    print(f"XLA buffers of (a) at N = {n:,}: arguments {mem.argument_size_in_bytes / 2**20:.1f} MB, output "
          f"{mem.output_size_in_bytes / 2**20:.1f} MB, temporaries {mem.temp_size_in_bytes / 2**20:.1f} MB, "
          f"total {total / 2**20:.1f} MB")
    rss, delta = peak_rss_subprocess(n)
    print(f"peak RSS of a fresh process evaluating (a) at N = {n:,}: {rss:.0f} MB (+{delta:.0f} MB for the call)")
    r = bench_roll(100 if args.quick else 1000, 1000)
    print(f"roll, {100 if args.quick else 1000} contacts x 1,000 steps: rolljax batched {r['ours']:.3f} s "
          f"(compile {r['compile']:.1f} s, max state error {r['err_ours']:.1e}); scipy solve_ivp loop ({r['method']}, "
          f"rtol {r['rtol']:.0e}) {r['scipy']:.2f} s (max error {r['err_scipy']:.1e}); ratio {r['scipy'] / r['ours']:.0f}x")
    print(f"the same RK4 written by hand with the closed-form speeds, jitted JAX: vmapped {r['hand']:.3f} s "
          f"(scipy / it {r['scipy'] / r['hand']:.0f}x, rolljax / it {r['ours'] / r['hand']:.2f}); batch-major "
          f"{r['hand_batch_major']:.3f} s (scipy / it {r['scipy'] / r['hand_batch_major']:.0f}x, rolljax / it "
          f"{r['ours'] / r['hand_batch_major']:.2f}); medians of 7 interleaved rounds")


if __name__ == "__main__":
    main()
