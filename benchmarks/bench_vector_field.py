"""The vector fields under diffrax (docs/diffrax.md): accuracy against tolerance, and the chart-free drift.

    python benchmarks/bench_vector_field.py          (needs diffrax; a few minutes on 2 cores)

1. ``roll_vector_field`` of ``examples.viviani_paraboloid(1.0, 0.5)``, sigma = 1 + 0.3 sin t, over 3 time units
   with Tsit5 and ``PIDController(rtol=tol, atol=tol)``: the global error of the state at 7 saved times against
   ``roll``'s RK4 (600 steps, error about 1e-13), in units of tol, and the number of steps.
2. The chart-free drive of docs/diffrax.md's third block (a ball of radius 0.4 on an ellipsoid): the drift off the
   constraint set (max over 9 saved times of |f_A|, |f_B|, |R^T R - I|) of the raw field and of
   ``stabilization = 1``, after 8 and 40 time units at tol 1e-8 and after 4 at tol 1e-10.
"""

from __future__ import annotations

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

import rolljax
from rolljax import examples, surfaces

jax.config.update("jax_enable_x64", True)


def accuracy() -> None:
    contact = examples.viviani_paraboloid(1.0, 0.5)
    field = rolljax.roll_vector_field(contact, lambda t, a: a * (1.0 + 0.3 * jnp.sin(t)))
    ts = jnp.linspace(0.0, 3.0, 7)
    reference = rolljax.roll(contact, jnp.zeros(2), lambda t: 1.0 + 0.3 * jnp.sin(t), 3.0, 6, substeps=100)
    print("| tol | max state error / tol | steps |\n|---:|---:|---:|")
    for tol in (1e-10, 1e-11, 1e-12, 1e-13):
        sol = diffrax.diffeqsolve(diffrax.ODETerm(field), diffrax.Tsit5(), 0.0, 3.0, 0.05, jnp.zeros(2),
                                  args=jnp.asarray(1.0), saveat=diffrax.SaveAt(ts=ts),
                                  stepsize_controller=diffrax.PIDController(rtol=tol, atol=tol))
        err = float(jnp.abs(sol.ys - reference.state).max())
        print(f"| {tol:.0e} | {err / tol:.1f} | {int(sol.stats['num_steps'])} |")


def drift() -> None:
    a, b = surfaces.implicit_ellipsoid(1.5, 1.0, 0.7), surfaces.implicit_sphere(0.4)
    c0 = rolljax.AmbientContact(jnp.array([0.0, 0.0, 0.7]), jnp.array([0.0, 0.0, -0.4]), jnp.eye(3))

    def omega(t, args):
        return jnp.array([0.3 * jnp.cos(t), 1.0, 0.2])

    def off(ys):
        return float(max(jnp.abs(jax.vmap(a.f)(ys.point_fixed)).max(), jnp.abs(jax.vmap(b.f)(ys.point_moving)).max(),
                         jnp.abs(jnp.einsum("nji,njk->nik", ys.rotation, ys.rotation) - jnp.eye(3)[None]).max()))

    print("| time units | tol | drift, raw (steps) | drift, stabilization = 1 (steps) |\n|---:|---:|---:|---:|")
    for t1, tol in ((4.0, 1e-10), (8.0, 1e-8), (40.0, 1e-8)):
        row = []
        for lam in (0.0, 1.0):
            field = rolljax.roll_forward_vector_field(a, b, omega, stabilization=lam)
            sol = diffrax.diffeqsolve(diffrax.ODETerm(field), diffrax.Tsit5(), 0.0, t1, 0.05, c0,
                                      saveat=diffrax.SaveAt(ts=jnp.linspace(0.0, t1, 9)),
                                      stepsize_controller=diffrax.PIDController(rtol=tol, atol=tol),
                                      max_steps=100_000)
            row.append(f"{off(sol.ys):.2g} ({int(sol.stats['num_steps'])})")
        print(f"| {t1:g} | {tol:.0e} | {row[0]} | {row[1]} |")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    accuracy()
    drift()
