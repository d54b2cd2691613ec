"""The drives' vector fields in diffrax's form ``f(t, y, args)``, solved with the real diffrax.

Each drive is checked against something independent: ``roll`` (fixed-step RK4 with many substeps),
the closed form of a torus rolling over its tube on a plane (contact path, event times), and
``roll_forward``'s chart-free drive (which projects after every step).  Every solve is compiled once
per module (module-scoped fixtures, traced ``args``) and shared by the tests that read it.
"""

from __future__ import annotations

import contextlib
import io
import pathlib
import re

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from helpers import assert_rel

import rolljax
from rolljax import examples, paths, surfaces

ROOT = pathlib.Path(__file__).resolve().parents[1]
TOL = 1e-10  # rtol = atol of the PID controller
# measured: the global error of these solves is 1 to 6 times TOL, so "to the tolerance" is 20 TOL here
GLOBAL = 20 * TOL
CONTROLLER = diffrax.PIDController(rtol=TOL, atol=TOL)
X64 = 'jax.config.update("jax_enable_x64", True)'


@pytest.fixture(scope="module")
def docs():
    """docs/diffrax.md's python blocks, run once each in a namespace of its own; the tests read what they computed.

    Each block is also what a reader pastes into a fresh interpreter: it imports what it uses and sets float64
    on the line after its imports (checked here; the suite's own float64 cannot stand in for it).
    """
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "diffrax.md").read_text(), flags=re.S)
    assert len(blocks) == 3
    spaces = []
    for i, block in enumerate(blocks):
        lines = block.splitlines()
        last_import = max(k for k, line in enumerate(lines) if line.startswith(("import ", "from ")))
        assert lines[last_import + 1].startswith(X64), f"block {i} does not set float64 after its imports"
        space = {"__name__": f"diffrax_md_{i}"}
        with contextlib.redirect_stdout(io.StringIO()) as out:
            exec(compile(block, f"docs/diffrax.md block {i}", "exec"), space)
        space["printed"] = out.getvalue()
        spaces.append(space)
    return spaces


# ----------------------------------------------------------------------------- roll: a Viviani contact


VIVIANI = examples.viviani_paraboloid(1.0, 0.5)
T1 = 3.0
TS = jnp.linspace(0.0, T1, 7)  # the saved times, k / 2
INTERIOR = TS[:-1] + 0.25  # dense output between them


def _sigma(t, a):
    return a * (1.0 + 0.3 * jnp.sin(t))


ROLL_FIELD = rolljax.roll_vector_field(VIVIANI, _sigma)


@jax.jit
def _solve_roll(a):
    return diffrax.diffeqsolve(diffrax.ODETerm(ROLL_FIELD), diffrax.Tsit5(), 0.0, T1, 0.05, jnp.zeros(2), args=a,
                               saveat=diffrax.SaveAt(ts=TS, dense=True), stepsize_controller=CONTROLLER)


@pytest.fixture(scope="module")
def roll_solved():
    sol = _solve_roll(jnp.asarray(1.0))
    # the reference: roll's RK4 (h = 1/200, error ~1e-13), sampled every 1/4: at TS and at INTERIOR
    reference = rolljax.roll(VIVIANI, jnp.zeros(2), lambda t: _sigma(t, 1.0), T1, 12, substeps=50)
    return sol, jax.tree_util.tree_map(lambda x: x[0::2], reference), reference.state[1::2]


@pytest.mark.slow
def test_roll_solve_is_roll(roll_solved):
    sol, reference, _ = roll_solved
    assert_rel(sol.ys, reference.state, GLOBAL)
    traj = ROLL_FIELD.trajectory(sol.ts, sol.ys, 1.0)
    assert type(traj) is rolljax.Trajectory
    for name in ("time", "rotation", "translation", "omega", "sigma", "point_fixed", "point_moving", "normal"):
        assert_rel(getattr(traj, name), getattr(reference, name), GLOBAL, err_msg=name)
    assert bool(traj.regular.all())


def test_roll_dense_output_at_interior_times(roll_solved):
    sol, _, interior = roll_solved
    assert_rel(jax.vmap(sol.evaluate)(INTERIOR), interior, GLOBAL)
    assert_rel(jax.vmap(sol.evaluate)(TS), sol.ys, 1e-13)


# ----------------------------------------------------------------------------- the recipes of docs/diffrax.md


@pytest.mark.slow
def test_docs_roll_event_on_a_curve(docs):
    """Block 0: the disk on a circle stops where the contact reaches x = 1 (s = pi/3; the block checks the time);
    its trajectory is the closed form of Sec. V-A there."""
    space = docs[0]
    sigma = 2.0
    s = np.pi / 3
    assert_rel(space["sol"].ts[-1], s / sigma, 1e-10)
    traj = space["traj"]
    assert type(traj) is rolljax.Trajectory
    closed = examples.disk_on_plane_closed_form(1.0, 0.5, s, sigma)
    point = jnp.array([np.sin(0.5 * s) / 0.5, (1.0 - np.cos(0.5 * s)) / 0.5, 0.0])
    assert_rel(traj.state[-1], [s, s], GLOBAL)
    assert_rel(traj.omega[-1], closed.omega, GLOBAL)
    assert_rel(traj.point_fixed[-1], point, GLOBAL)
    assert_rel(traj.translation[-1], point + jnp.array([0.0, 0.0, 1.0]), GLOBAL)
    assert_rel(traj.normal[-1], closed.e3, GLOBAL)
    assert_rel(traj.sigma, sigma + 0 * traj.time, 1e-15)


# B = torus(R, r) touches the plane at its outer equator and rolls over its tube: omega = e_y, the contact moves on
# A along +x at speed r and on B along the tube's meridian, v = t; the angle stays. The relative curvature is B's,
# eigenvalues 1/r and cos v / (R + r cos v): rcond = r cos v / (R + r cos v).
R_MAJOR, R_MINOR, RCOND = 2.0, 0.7, 0.01
V_STAR = float(np.arccos(RCOND * R_MAJOR / (R_MINOR * (1.0 - RCOND))))
PLANE, TORUS = surfaces.plane(), surfaces.torus(R_MAJOR, R_MINOR)
C0 = rolljax.ContactPoint(jnp.zeros(2), jnp.zeros(2), jnp.asarray(0.5 * np.pi))
FORWARD_FIELD = rolljax.roll_forward_vector_field(PLANE, TORUS, lambda t, a: a * jnp.array([0.0, 1.0, 0.0]))
AMBIENT_FIELD = rolljax.roll_forward_vector_field(surfaces.implicit_plane(), surfaces.implicit_sphere(0.4))


@pytest.mark.slow
def test_docs_forward_event_before_the_singular_relative_curvature(docs):
    """Block 1 stops on the first step that ends past rcond = 0.01; the state there is the closed form."""
    space = docs[1]
    t_end = float(space["sol"].ts[-1])
    assert V_STAR <= t_end <= V_STAR + 0.01
    end = space["end"]
    assert_rel(end.uv_fixed, [R_MINOR * t_end, 0.0], GLOBAL)
    assert_rel(end.uv_moving, [0.0, t_end], GLOBAL)
    assert_rel(end.angle, 0.5 * np.pi, GLOBAL)
    assert_rel(space["rcond"], R_MINOR * np.cos(t_end) / (R_MAJOR + R_MINOR * np.cos(t_end)), 1e-9)


@pytest.mark.slow
def test_docs_chart_free_drift_and_projection(docs):
    """Block 2: 8 time units of the chart-free drive without its projection. The raw states drift off the
    constraint set (measured 2.3e-8 at the tolerance 1e-8) and the projection puts them back (the block checks
    1e-13); the projected motion is roll_forward's (which projects after every step)."""
    space = docs[2]
    raw = space["drift"](space["sol"].ys)
    assert 1e-9 < raw < 1e-6, raw
    motion = space["motion"]
    assert type(motion) is rolljax.Motion
    # sampled every time unit (the normal turns by more than a right angle in 5), 40 RK4 steps each: measured
    # 5.5e-8 from the solve (1.5e-8 with 80 steps each or to rtol = 1e-11: the solve's own error at 1e-8)
    reference = rolljax.roll_forward(space["a"], space["b"], space["c0"], lambda t: space["omega"](t, None), 8.0,
                                     8, substeps=40)
    for name in ("rotation", "translation", "omega", "point_fixed", "point_moving", "normal", "velocity"):
        assert_rel(getattr(motion, name), getattr(reference, name), 2e-7, err_msg=name)


LAM = 3.0
STABLE_FIELD = rolljax.roll_forward_vector_field(surfaces.implicit_plane(), surfaces.implicit_sphere(0.4),
                                                 stabilization=LAM)
TURN = jnp.asarray(scipy.linalg.expm(np.array([[0.0, -0.3, 0.5], [0.3, 0.0, -0.2], [-0.5, 0.2, 0.0]])))
# on the constraint set: R (-p_B / 0.4) = e_z, B's normal into B carried onto A's
ON = rolljax.AmbientContact(jnp.array([0.3, -0.2, 0.0]), -0.4 * TURN[2], TURN)
W = jnp.array([0.2, 1.0, -0.4])  # omega, the fields' args


def test_stabilized_rates_pull_back_and_vanish_on_the_constraint_set():
    for got, want in zip(STABLE_FIELD(0.3, ON, W), AMBIENT_FIELD(0.3, ON, W)):
        assert_rel(got, want, 1e-13)
    off = ON._replace(point_fixed=ON.point_fixed + 1e-4 * jnp.array([0.0, 0.0, 1.0]))
    pulled = jax.tree_util.tree_map(lambda u, v: u - v, STABLE_FIELD(0.3, off, W), AMBIENT_FIELD(0.3, off, W))
    for got, x, p in zip(pulled, off, AMBIENT_FIELD.project(0.3, off)):
        assert_rel(got, LAM * (p - x), 1e-12)
    assert float(jnp.abs(pulled.point_fixed).max()) > 1e-5


def _off_so3(y):
    return float(jnp.abs(y.rotation.T @ y.rotation - jnp.eye(3)).max())


def test_one_projection_puts_r_back_on_so3():
    """R off SO(3) by 1e-4: one projection (three Newton-Schulz steps, each squaring the distance) leaves
    rounding; R off by 1e-1 is left about 1e-1 ** 8 off, a second projection takes it to rounding."""
    off = ON._replace(rotation=ON.rotation @ (jnp.eye(3) + 0.5e-4 * jnp.array([[1.0, 0.3, 0.0], [0.3, -0.5, 0.2],
                                                                                [0.0, 0.2, 0.8]])))
    once = AMBIENT_FIELD.project(0.0, off)
    twice = AMBIENT_FIELD.project(0.0, once)
    assert 5e-5 < _off_so3(off) < 2e-4
    assert _off_so3(once) < 1e-14
    assert _off_so3(twice) < 1e-14
    far = ON._replace(rotation=ON.rotation @ (jnp.eye(3) + 0.5e-1 * jnp.array([[1.0, 0.3, 0.0], [0.3, -0.5, 0.2],
                                                                                [0.0, 0.2, 0.8]])))
    far_once = AMBIENT_FIELD.project(0.0, far)
    assert 5e-2 < _off_so3(far) < 2e-1
    assert 1e-13 < _off_so3(far_once) < 1e-6  # three squarings of about 1e-1
    assert _off_so3(AMBIENT_FIELD.project(0.0, far_once)) < 1e-14
    assert_rel(once.rotation @ (-once.point_moving / 0.4), [0.0, 0.0, 1.0], 1e-7)  # R n_B = n_A, to |R^T R - I|


def test_stabilized_departure_decays_like_exp_minus_lambda_t():
    """Off the plane by z0, the stabilized contact on A has dz/dt = -lam z exactly (the raw rate is tangent, the
    projection onto a plane exact): classical RK4 (h = 1/20) of the field gives z0 exp(-lam t); without the
    stabilization z stays. B's point off its sphere and R off SO(3) decay at the same rate (to first order)."""
    y = ON._replace(point_fixed=ON.point_fixed + jnp.array([0.0, 0.0, 1e-4]),
                    point_moving=ON.point_moving * (1.0 + 1e-4),
                    rotation=ON.rotation @ (jnp.eye(3) + 1e-4 * jnp.diag(jnp.array([1.0, -0.5, 0.3]))))
    y_raw, h, steps = y, 0.05, 20

    def step(field, t, y):
        def add(y, k, c):
            return jax.tree_util.tree_map(lambda a, b: a + c * b, y, k)
        k1 = field(t, y, W)
        k2 = field(t + h / 2, add(y, k1, h / 2), W)
        k3 = field(t + h / 2, add(y, k2, h / 2), W)
        k4 = field(t + h, add(y, k3, h), W)
        return jax.tree_util.tree_map(lambda a, b, c, d, e: a + h / 6 * (b + 2 * c + 2 * d + e), y, k1, k2, k3, k4)

    start = (1e-4, float(jnp.linalg.norm(y.point_moving)) - 0.4, _off_so3(y))
    for i in range(steps):
        y = step(STABLE_FIELD, i * h, y)
        y_raw = step(AMBIENT_FIELD, i * h, y_raw)
    decay = np.exp(-LAM * h * steps)
    assert_rel(y.point_fixed[2], 1e-4 * decay, 1e-5)  # RK4's error in exp(-3 t): (lam h)^4 / 120 per step
    assert_rel(float(jnp.linalg.norm(y.point_moving)) - 0.4, start[1] * decay, 1e-2)
    assert_rel(_off_so3(y), start[2] * decay, 1e-2)
    assert_rel(y_raw.point_fixed[2], 1e-4, 1e-12)  # the raw field keeps the departure


# ----------------------------------------------------------------------------- roll_along: rates and trajectory


def test_along_field_is_roll_alongs_rates_and_trajectory():
    path = paths.circle([0.2, 0.1], 0.5)
    ball = surfaces.sphere(0.6)
    reference = rolljax.roll_along(PLANE, path, ball, jnp.array([1.3, 0.2]), 0.4, 1.0, 4, spin=0.3)
    field = rolljax.roll_along_vector_field(PLANE, path, ball, spin=lambda t, a: a + 0 * t)
    ys = rolljax.ContactPoint(reference.uv_fixed, reference.uv_moving, reference.angle)
    traj = field.trajectory(reference.time, ys, 0.3)  # its rates are the field's, evaluated at the samples
    rates = field(reference.time[2], jax.tree_util.tree_map(lambda x: x[2], ys), 0.3)
    assert_rel(jnp.concatenate([rates.uv_fixed, rates.uv_moving, rates.angle[None]]),
               jnp.concatenate([reference.uv_fixed_rate[2], reference.uv_moving_rate[2], reference.angle_rate[2:3]]),
               1e-12)
    for name in ("rotation", "translation", "omega", "velocity", "point_fixed", "point_moving", "normal",
                 "uv_fixed_rate", "uv_moving_rate", "angle_rate"):
        assert_rel(getattr(traj, name), getattr(reference, name), 1e-12, err_msg=name)


def test_chart_free_along_field_is_roll_alongs_motion():
    """On level sets: the field's Motion at roll_along's samples is roll_along's (rates: omega and velocity)."""
    ground, ball = surfaces.implicit_plane(), surfaces.implicit_sphere(0.5)

    def path(t):
        return jnp.stack([t, 0.3 * t**2, 0 * t])

    start = jnp.array([0.0, 0.0, -0.5])
    # substeps: RK4's error, not the projection (which leaves R on SO(3) to rounding), sets the tolerance
    reference = rolljax.roll_along(ground, path, ball, start, jnp.eye(3), 1.0, 4, spin=0.4, substeps=10)
    field = rolljax.roll_along_vector_field(ground, path, ball, spin=0.4)
    ys = rolljax.AmbientContact(reference.coordinates_fixed, reference.coordinates_moving, reference.rotation)
    traj = field.trajectory(reference.time, ys)
    for name in ("rotation", "translation", "omega", "velocity", "point_fixed", "point_moving", "normal"):
        assert_rel(getattr(traj, name), getattr(reference, name), 1e-12, err_msg=name)
    rates = field(0.5, jax.tree_util.tree_map(lambda x: x[2], ys))
    w = reference.omega[2]
    hat = jnp.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    assert_rel(rates.rotation, hat @ reference.rotation[2], 1e-12)  # d rotation/dt = [omega]_x rotation
    assert_rel(rates.point_fixed, [1.0, 0.6 * 0.5, 0.0], 1e-12)  # the path's velocity


# ----------------------------------------------------------------------------- transformations


def test_field_under_jit_vmap_grad_jacfwd():
    """The field inside one jitted program, under vmap, jacrev and jacfwd, with central differences: against its
    eager calls and contact_rates (one compilation for all the transformations)."""
    y = jnp.array([0.4, -0.2])
    ys = jnp.stack([y, y + 0.1, y - 0.2])
    h, psi = 1e-6, 1.1

    def rate(angle):  # a chart state: B's parameter rates as the angle turns (the rolling direction on B turns)
        return FORWARD_FIELD(0.2, C0._replace(angle=angle), 1.0).uv_moving

    @jax.jit
    def transformed(y, ys):
        dy = jnp.array([h, 0.0])
        return dict(value=ROLL_FIELD(0.3, y, 1.2), batched=jax.vmap(ROLL_FIELD, in_axes=(None, 0, None))(0.3, ys, 1.2),
                    rev=jax.jacrev(ROLL_FIELD, argnums=1)(0.3, y, 1.2),
                    fwd=jax.jacfwd(ROLL_FIELD, argnums=1)(0.3, y, 1.2),
                    fd=(ROLL_FIELD(0.3, y + dy, 1.2) - ROLL_FIELD(0.3, y - dy, 1.2)) / (2 * h),
                    chart=jax.jacfwd(rate)(psi), chart_fd=(rate(psi + h) - rate(psi - h)) / (2 * h))

    out = transformed(y, ys)
    assert_rel(out["value"], ROLL_FIELD(0.3, y, 1.2), 1e-15)
    assert_rel(out["value"], rolljax.contact_rates(VIVIANI, y, _sigma(0.3, 1.2)), 1e-13)
    assert_rel(out["batched"][1], ROLL_FIELD(0.3, ys[1], 1.2), 1e-15)
    assert_rel(out["rev"], out["fwd"], 1e-12)
    assert_rel(out["fwd"][:, 0], out["fd"], 1e-7)
    assert_rel(out["chart"], out["chart_fd"], 1e-7)
    assert float(jnp.abs(out["chart"]).max()) > 0.1  # the rates do turn with the angle


@pytest.mark.slow
def test_solve_under_grad_and_jacfwd():
    """d state(T) / d a through diffeqsolve, reverse (diffrax's default adjoint) and forward (ForwardMode), against
    the disk's closed form: both curves by arc length, so state(T) = [s, s] with s = a (T + 0.3 (1 - cos T))."""
    field = rolljax.roll_vector_field(examples.disk_on_plane(1.0, 0.5), _sigma)

    def end(a, adjoint):
        return diffrax.diffeqsolve(diffrax.ODETerm(field), diffrax.Tsit5(), 0.0, 2.0, 0.05, jnp.zeros(2), args=a,
                                   stepsize_controller=CONTROLLER, adjoint=adjoint).ys[-1, 0]

    expected = 2.0 + 0.3 * (1.0 - np.cos(2.0))
    reverse = jax.jit(jax.grad(lambda a: end(a, diffrax.RecursiveCheckpointAdjoint())))(1.5)
    forward = jax.jit(jax.jacfwd(lambda a: end(a, diffrax.ForwardMode())))(1.5)
    assert_rel(reverse, expected, GLOBAL)
    assert_rel(forward, expected, GLOBAL)


# ----------------------------------------------------------------------------- argument checks, docs


def test_bad_states_and_args_are_named():
    with pytest.raises(TypeError, match="`y` must be a rolljax.ContactPoint"):
        FORWARD_FIELD(0.0, jnp.zeros(5), 1.0)
    with pytest.raises(TypeError, match="`y` must be a rolljax.AmbientContact"):
        AMBIENT_FIELD(0.0, C0, 1.0)
    with pytest.raises(ValueError, match="`args` must be an array of shape \\(3,\\)"):
        rolljax.roll_forward_vector_field(PLANE, TORUS)(0.0, C0, 1.0)
    with pytest.raises(ValueError, match="`sigma\\(t, args\\)` must return"):
        rolljax.roll_vector_field(VIVIANI, lambda t, a: jnp.ones(2))(0.0, jnp.zeros(2), None)
    with pytest.raises(ValueError, match="`ys` must have a leading axis"):
        ROLL_FIELD.trajectory(TS, jnp.zeros((3, 2)), 1.0)
    with pytest.raises(TypeError, match="`stabilization` must be a concrete number"):  # it would leak from the trace
        jax.jit(lambda lam: rolljax.roll_forward_vector_field(PLANE, TORUS, stabilization=lam) is None)(1.0)


def test_slip_none_is_no_slip_as_in_roll_forward():
    """slip=None means what it means in roll_forward (no slip), never 'read from args'."""
    plane, ball = surfaces.plane(), surfaces.sphere(1.0)
    omega = jnp.array([0.2, 1.0, 0.3])
    y = rolljax.ContactPoint(jnp.zeros(2), jnp.array([1.5, 0.3]), 0.0)
    none = rolljax.roll_forward_vector_field(plane, ball, omega, slip=None)(0.0, y, jnp.array([5.0, 0.0, 0.0]))
    zero = rolljax.roll_forward_vector_field(plane, ball, omega, slip=jnp.zeros(3))(0.0, y, None)
    for a, b in zip(none, zero):
        np.testing.assert_array_equal(a, b)
    assert float(jnp.max(jnp.abs(zero.uv_fixed))) > 0.1  # it rolls
