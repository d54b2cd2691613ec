"""Any-order derivatives of the rolling motion (issue 3): Taylor mode against nested jacfwd.

    python benchmarks/bench_taylor.py [--quick] [--contact torus|B] [--write]
    python benchmarks/bench_taylor.py --ratio-only   # orders 1 and 10 only: compile and run-time ratios

For orders 1 .. 10, 15 and 20, on a generic contact (``rolljax.examples.sphere_on_torus()``
by default; ``--contact B`` for the paper's example B), float64, sigma = 1 + 0.3 sin t, prints
for ``rolljax.motion_derivatives`` with ``method="taylor"`` and with the reference
``method="jacfwd"``:

* the compile time (trace + lower + XLA compile, wall and CPU seconds) of one jitted call
  and of the jitted ``vmap`` over states;
* the run time after compilation of one call and of a batch of 10,000 random states
  (medians of repeats);
* the largest relative difference between the two methods where both ran.

The reference's compile time grows exponentially with the order; it is skipped from the
first order whose predicted compile time (3x the previous one) exceeds ``--budget`` seconds.
``jax.experimental.jet`` on the same recursion (:func:`motion_jet`, not a method of the library) is
timed at the lowest orders only, to show why the library has its own Taylor engine.  ``--write``
replaces the section "## Higher-order derivatives (issue 3)" of ``benchmarks/README.md`` with the
table (other sections are left alone).  The machine is
shared and noisy: read ratios, not seconds.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import rolljax  # noqa: E402

HEADING = "## Higher-order derivatives (issue 3)"
README = os.path.join(os.path.dirname(os.path.abspath(__file__)), "README.md")
BATCH = 10_000


def sigma(t):
    return 1.0 + 0.3 * jnp.sin(t)


def contact_and_states(name, n, seed=0):
    rng = np.random.default_rng(seed)
    if name == "torus":
        c = rolljax.examples.sphere_on_torus()
        states = rng.uniform([-0.5, -0.5], [0.5, 0.5], (n, 2))
    else:
        c = rolljax.examples.viviani_paraboloid(1.0, 0.5)
        states = rng.uniform([-1.0, -1.0], [1.0, 1.0], (n, 2))
    return c, jnp.asarray(states)


def compile_timed(fn, *args):
    """(compiled, wall seconds, CPU seconds) for trace + lower + compile."""
    w, c = time.perf_counter(), time.process_time()
    compiled = jax.jit(fn).lower(*args).compile()
    return compiled, time.perf_counter() - w, time.process_time() - c


def run_timed(compiled, args, repeats):
    jax.block_until_ready(compiled(*args))
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def motion_jet(contact, state, sigma_fn, order):
    """``motion_derivatives`` by ``jax.experimental.jet``: the state's recursion as one jet of the full
    order per new coefficient inside a ``fori_loop``, then one jet of the pose along the state's series.

    jet unrolls each rule into ``O(order**2)`` scalar operations, and has no rules for ``atan``,
    ``asin``, ``acos``, ``tan``, ``cbrt`` and others, nor for ``custom_jvp`` functions.
    """
    from jax import lax
    from jax.experimental import jet

    from rolljax._derivatives.along_curves import _pose, _rates

    dtype = state.dtype
    t0 = jnp.zeros((), dtype)
    t_terms = [jnp.ones((), dtype)] + [jnp.zeros((), dtype)] * (order - 1)
    rates = _rates(contact, sigma_fn)

    def one_more(k, terms):  # terms[i] = y^(i+1), unknown ones zero
        f0, fs = jet.jet(rates, (t0, state), (t_terms, list(terms)))
        return terms.at[k].set(jnp.stack([f0] + list(fs[:-1]))[k])

    terms = lax.fori_loop(0, order, one_more, jnp.zeros((order, 2), dtype))
    primal, series = jet.jet(_pose(contact, sigma_fn), (t0, state), (t_terms, list(terms)))
    stacked = [jnp.stack([p] + list(s)) for p, s in zip(primal, series)]
    return rolljax.MotionDerivatives(jnp.concatenate([state[None], terms]), *stacked)


def rel_diff(a, b):
    """Largest difference between two MotionDerivatives, relative to each derivative's size."""
    worst = 0.0
    for x, y in zip(a, b):
        x, y = np.asarray(x), np.asarray(y)
        for k in range(x.shape[0]):
            scale = max(float(np.max(np.abs(y[k]))), 1e-4 * float(np.max(np.abs(y))), 1e-300)
            worst = max(worst, float(np.max(np.abs(x[k] - y[k]))) / scale)
    return worst


def measure(c, states, order, method, repeats, batch_repeats):
    one = states[0]
    single = lambda s: rolljax.motion_derivatives(c, s, sigma, order, method)  # noqa: E731
    f1, w1, c1 = compile_timed(single, one)
    fb, wb, cb = compile_timed(jax.vmap(single), states)
    return {
        "compile": w1, "compile_cpu": c1, "compile_batch": wb, "compile_batch_cpu": cb,
        "single": run_timed(f1, (one,), repeats), "batch": run_timed(fb, (states,), batch_repeats),
        "value": f1(one), "compiled": (f1, fb),
    }


def interleaved_ratios(low, high, one, states, rounds=15):
    """Median over rounds of time(high) / time(low), one state and batch, the two timed back to
    back in each round (a noisy machine slows both alike); each single time is a median of 20 calls."""
    ratios = {"single": [], "batch": []}
    for _ in range(rounds):
        for kind, (index, args, calls) in {"single": (0, (one,), 20), "batch": (1, (states,), 1)}.items():
            times = [run_timed(f["compiled"][index], args, calls) for f in (low, high)]
            ratios[kind].append(times[1] / times[0])
    return {k: (float(np.median(v)), float(np.min(v)), float(np.max(v))) for k, v in ratios.items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="orders 1, 2, 10, 20; batch of 1,000")
    parser.add_argument("--contact", default="torus", choices=["torus", "B"])
    parser.add_argument("--budget", type=float, default=60.0, help="max predicted reference compile, s")
    parser.add_argument("--write", action="store_true", help="write the table into benchmarks/README.md")
    parser.add_argument("--ratio-only", action="store_true",
                        help="only orders 1 and 10 of taylor: compile times and the back-to-back run-time ratios")
    args = parser.parse_args()
    if args.ratio_only:
        c, states = contact_and_states(args.contact, BATCH)
        low, high = (measure(c, states, order, "taylor", 20, 3) for order in (1, 10))
        r = interleaved_ratios(low, high, states[0], states)
        print(f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}: compile order 1 {low['compile']:.2f} s, order 10 "
              f"{high['compile']:.2f} s; order 10 / order 1 back to back in 15 rounds: one state median "
              f"x{r['single'][0]:.1f} ({r['single'][1]:.1f} to {r['single'][2]:.1f}), {BATCH:,} states median "
              f"x{r['batch'][0]:.1f} ({r['batch'][1]:.1f} to {r['batch'][2]:.1f})")
        return

    orders = [1, 2, 10, 20] if args.quick else list(range(1, 11)) + [15, 20]
    n = 1_000 if args.quick else BATCH
    c, states = contact_and_states(args.contact, n)
    rows, notes = [], []
    ref_compile = jet_compile = 0.0
    ref_order = jet_order = None
    for order in orders:
        row = {"order": order, "taylor": measure(c, states, order, "taylor", 50, 5)}
        print(f"order {order:2d} taylor: compile {row['taylor']['compile']:.2f} s, "
              f"single {row['taylor']['single'] * 1e6:.0f} us, batch {row['taylor']['batch'] * 1e3:.1f} ms", flush=True)
        if ref_order is None or ref_compile * 3.0 ** (order - ref_order) <= args.budget:
            row["jacfwd"] = measure(c, states, order, "jacfwd", 50, 3)
            ref_compile, ref_order = row["jacfwd"]["compile"], order
            row["diff"] = rel_diff(row["taylor"]["value"], row["jacfwd"]["value"])
            print(f"          jacfwd: compile {ref_compile:.2f} s, single {row['jacfwd']['single'] * 1e6:.0f} us, "
                  f"batch {row['jacfwd']['batch'] * 1e3:.1f} ms, max rel diff {row['diff']:.1e}", flush=True)
        if jet_order is None or jet_compile * 3.0 ** (order - jet_order) <= args.budget / 2:
            one = states[0]
            compiled, jet_compile, _ = compile_timed(lambda s, order=order: motion_jet(c, s, sigma, order), one)
            row["jet_compile"], jet_order = jet_compile, order
            row["jet_diff"] = rel_diff(row["taylor"]["value"], compiled(one))
            print(f"          jet: compile {jet_compile:.2f} s, max rel diff to taylor {row['jet_diff']:.1e}",
                  flush=True)
        rows.append(row)
    skipped = [r["order"] for r in rows if "jacfwd" not in r]
    if skipped:
        notes.append(f"jacfwd skipped from order {skipped[0]} on: its compile time roughly triples per order, "
                     f"and the next one was predicted above {args.budget:.0f} s.")
    jet_rows = [r for r in rows if "jet_diff" in r]
    if jet_rows:
        worst = max(r["jet_diff"] for r in jet_rows)
        notes.append(f"jax.experimental.jet (motion_jet) agrees with taylor to {worst:.0e} (largest relative "
                     f"difference, orders {jet_rows[0]['order']} to {jet_rows[-1]['order']}).")
    skipped = [r["order"] for r in rows if "jet_compile" not in r]
    if skipped:
        notes.append(f"jet timed up to order {skipped[0] - 1 if skipped[0] > 1 else 0} only (compile only; "
                     f"the next was predicted above {args.budget / 2:.0f} s).")

    base = rows[0]["taylor"]
    at10 = next((r["taylor"] for r in rows if r["order"] == 10), None)
    table = [f"| order | taylor compile s (cpu) | taylor 1 state us | taylor {n:,} states ms | "
             f"jacfwd compile s | jacfwd 1 state us | jacfwd {n:,} states ms | jet compile s | max rel diff |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        t, j = r["taylor"], r.get("jacfwd")
        cells = [str(r["order"]), f"{t['compile']:.2f} ({t['compile_cpu']:.2f})", f"{t['single'] * 1e6:.0f}",
                 f"{t['batch'] * 1e3:.1f}"]
        cells += ([f"{j['compile']:.1f}", f"{j['single'] * 1e6:.0f}", f"{j['batch'] * 1e3:.1f}"] if j else ["-"] * 3)
        cells += [f"{r['jet_compile']:.1f}" if "jet_compile" in r else "-", f"{r['diff']:.0e}" if "diff" in r else "-"]
        table.append("| " + " | ".join(cells) + " |")
    summary = []
    if at10:
        summary.append(f"taylor, order 10 vs order 1, from the table: run time x{at10['single'] / base['single']:.1f} "
                       f"(one state), x{at10['batch'] / base['batch']:.1f} ({n:,} states).")
        r = interleaved_ratios(base, at10, states[0], states)
        summary.append(f"taylor, order 10 vs order 1, timed back to back in 15 rounds: median x{r['single'][0]:.1f} "
                       f"(rounds {r['single'][1]:.1f} to {r['single'][2]:.1f}) for one state, x{r['batch'][0]:.1f} "
                       f"({r['batch'][1]:.1f} to {r['batch'][2]:.1f}) for {n:,} states.")
    worst = max(r["taylor"]["compile"] for r in rows)
    summary.append(f"taylor compile (wall, one state): {min(r['taylor']['compile'] for r in rows):.2f} to "
                   f"{worst:.2f} s over orders {orders[0]} to {orders[-1]}; "
                   f"batched: up to {max(r['taylor']['compile_batch'] for r in rows):.2f} s.")
    header = (f"`python benchmarks/bench_taylor.py --contact {args.contact}`: "
              f"{'sphere_on_torus()' if args.contact == 'torus' else 'example B'}, float64, "
              f"sigma = 1 + 0.3 sin t, {platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}, "
              f"{time.strftime('%Y-%m-%d')}.")
    text = "\n".join([header, "", *table, "", *("- " + s for s in summary + notes), "", NOTES.rstrip()])
    print()
    print(text)
    if args.write:
        write_section(text)


NOTES = """\
What is measured: `rolljax.motion_derivatives(contact, state, sigma, order, method)` jitted (one
state) and jitted over `jax.vmap` (a batch), compile = trace + lower + XLA compile of a fresh
function (wall seconds; CPU seconds in brackets: XLA compiles with 2 threads), run = median after
compilation. "max rel diff" is the largest difference between the two methods over all fields and
orders, relative to each derivative's size.

- `method="taylor"` is Taylor mode implemented in `rolljax/_taylor_engine/`, not `jax.experimental.jet`.
  From order 3 on: the traced function is evaluated once for the primal values, then one
  `fori_loop` over the coefficient index k computes coefficient k of every intermediate value of
  the state ODE and of the pose (each rule is "inputs' coefficient k times primal values, plus a
  convolution over coefficients 1 .. k-1"; the convolutions of all operations are one fused sum
  per k, a `switch` on k between sums written out, reading only the rows they need). The state's
  recursion y_{k+1} = f_k / (k + 1) closes in the same iteration. Hence a compile time independent
  of the order, and a run time about linear in it (plus the convolutions, quadratic). omega is
  read off R' R^T, so the pose is expanded to order + 1. Under `vmap` the loop runs on chunks of
  states whose coefficient history is about 4 MB (`rolljax/_taylor_engine/chunked.py`, a `custom_vmap` with a
  `custom_jvp` so that both modes of differentiation still work): for 10,000 states at order 10
  the history is about 0.5 GB, and each iteration streamed it from memory (the chunks measured
  about 2x faster on this machine, 2026-12-17).
  Up to order 2 the same rules run as straight-line code (no loop, no history buffer; at k = 1
  the sweep is a jvp) and omega is expanded from (16): 2-7x faster there, where the loop's fixed
  costs dominate, at the same compile time.
- `jax.experimental.jet` (`motion_jet` in this script, the same recursion) unrolls each product into O(order^2)
  scalar operations, and XLA's compile time explodes with them: the jet column above, and, measured
  while building this, 131 s for a jet of order 5 of the kinematics and 16 s for a jet of order 12
  of the torus curve's normal alone. A first vectorised-jet design (one array rule and one while loop
  per primitive) compiled the same contact in 4.4 s; the single-loop design brought it to ~3 s.
- Design choices inside the engine (`rolljax/_taylor_engine/`), as measured when each was made
  (sphere_on_torus, 2 cores): optimization barriers on values that several rules read (XLA's CPU
  fusion otherwise recomputes them in every consumer) cut compile and run time of the loop by 30%,
  and the unrolled program without them ran 5x slower at n1 = 3 for a batch; the middle sums as one
  `switch` on k between sums written out, against a loop over the terms that re-reads and re-writes
  the accumulator (13% slower overall at order 10 for 10,000 states) or a masked sum over all rows
  (slower still); the straight-line program up to order 2 compiled in 10 s at order 3, where the
  loop compiled in ~3 s; omega read off R' R^T from order 3 on ran 1.6x faster at order 10 than
  omega expanded from (16); and the nested-jvp reference written as `jax.jvp` per level, where
  `jax.jacfwd`'s vmap over a one-element basis took 30-50% more compile time (orders 3 and 4,
  example B).
- The reference (`method="jacfwd"`, nested forward mode) compiles about 3x slower per order and
  runs slower from order 2 on; at order 1, where both are a single jvp of the kinematics, the two
  run at about the same speed.
- Goals of the issue: compile at order 10 under 5 s and at order 20 under 15 s; run time at order
  10 at most 15x that at order 1, for one state and for the batch. See the summary lines above.
"""


def write_section(body):
    old = open(README).read() if os.path.exists(README) else "# Benchmarks\n"
    section = f"{HEADING}\n\n{body}\n"
    pattern = re.compile(re.escape(HEADING) + r".*?(?=^## |\Z)", re.S | re.M)
    new = pattern.sub(lambda _: section + "\n", old) if pattern.search(old) else old.rstrip("\n") + "\n\n" + section
    with open(README, "w") as f:
        f.write(new.rstrip("\n") + "\n")


if __name__ == "__main__":
    main()
