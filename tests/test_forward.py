"""The forward problem (rolljax.roll_forward, rolljax.roll_along): from omega to the contact paths.

The references are exact to about 1e-12: a contact built from two curves is
rolled with ``rolljax.roll`` at the speed of its fixed curve, so that the fixed
curve's parameter is the time itself, on a grid twice as fine as the forward
solver's, with 4 RK4 substeps.  The forward solver's RK4 evaluates omega only at
its nodes ``t_i``, ``t_i + h/2`` and ``t_i + h``, all points of that grid, so
omega(t) is looked up there exactly (no interpolation error).  What remains is
the forward solver's own O(h^4) error, which the tolerance 1e-8 bounds.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import assert_rel
from scipy.spatial.transform import Rotation

import rolljax
from rolljax import examples, paths, surfaces
from rolljax._geometry.so3 import hat

TOL = 1e-8  # contact paths and pose after the round trip
EXACT = 1e-10  # identities that hold at every sample up to rounding


def _lookup(values, dt):
    """A function of time that returns ``values[i]`` at ``t = i * dt`` (nearest grid point)."""

    def fn(t):
        i = jnp.clip(jnp.round(t / dt).astype(jnp.int32), 0, values.shape[0] - 1)
        return values[i]

    return fn


class Case(NamedTuple):
    name: str
    fixed_surface: Callable
    moving_surface: Callable
    fixed_orientation: int
    moving_orientation: int
    fixed_path: Callable
    moving_path: Callable
    state0: tuple
    duration: float
    steps: int


def _viviani():
    """The paper's example B with v0 = 0.5: paraboloid (33) on a cylinder along Viviani's curve (25)."""
    pa = lambda th: jnp.stack([th, 2.0 * jnp.sin(0.5 * th)])  # noqa: E731  (25) on cylinder(1)
    pb = lambda u: jnp.stack([u, 0.5 + 0.0 * u])  # noqa: E731  (30) on the paraboloid
    return Case("viviani", surfaces.cylinder(1.0), surfaces.paraboloid(1.0, 1.0), 1, -1, pa, pb, (0.3, 0.2), 2.0, 150)


def _sphere_on_torus():
    contact = examples.sphere_on_torus()
    return Case("sphere_on_torus", contact.fixed.surface, contact.moving.surface, 1, -1, contact.fixed.path,
                contact.moving.path, (0.0, 0.0), 3.0, 400)


def _ellipsoid_on_plane():
    """Both charts non-orthogonal: a skewed plane, and the ellipsoid's (F != 0 for a != b)."""
    plane = surfaces.plane(u_axis=(1.0, 0.0, 0.0), v_axis=(0.6, 1.0, 0.0))
    pa = lambda t: jnp.stack([t, 0.3 * jnp.sin(t)])  # noqa: E731
    pb = lambda t: jnp.stack([0.5 * jnp.pi + 0.4 * jnp.sin(0.7 * t), 0.9 * t])  # noqa: E731
    return Case("ellipsoid_on_plane", plane, surfaces.ellipsoid(1.0, 0.7, 0.5), 1, -1, pa, pb, (0.0, 0.1), 3.0, 300)


CASES = {c.name: c for c in (_viviani(), _sphere_on_torus(), _ellipsoid_on_plane())}


def _contact(case):
    return rolljax.Contact(
        rolljax.curve_on_surface(case.fixed_surface, case.fixed_path, case.fixed_orientation),
        rolljax.curve_on_surface(case.moving_surface, case.moving_path, case.moving_orientation),
    )


def _orient(case):
    return dict(fixed_orientation=case.fixed_orientation, moving_orientation=case.moving_orientation)


class RoundTrip(NamedTuple):
    case: Case
    contact: rolljax.Contact
    reference: rolljax.Trajectory  # on the fine grid
    dt: float  # its spacing
    uv_fixed: np.ndarray  # reference paths at the forward samples
    uv_moving: np.ndarray
    normal: jax.Array  # A's normal on the fine grid
    direction: jax.Array  # the Darboux e1 of A's curve on the fine grid
    contact0: rolljax.ContactPoint
    forward: rolljax.ForwardTrajectory


@pytest.fixture(scope="module", params=list(CASES))
def round_trip(request):
    case = CASES[request.param]
    contact = _contact(case)
    t_a0 = case.state0[0]

    def sigma(t):  # the speed of the fixed curve, so that t_fixed(t) = t_a0 + t
        return jnp.linalg.norm(jax.jacfwd(contact.fixed.point)(t_a0 + t))

    fine = 2 * case.steps
    ref = rolljax.roll(contact, jnp.array(case.state0), sigma, case.duration, fine, substeps=4)
    dt = case.duration / fine

    @jax.jit
    def reference_geometry(states):
        uv_a = jax.vmap(case.fixed_path)(states[:, 0])
        uv_b = jax.vmap(case.moving_path)(states[:, 1])
        normal = jax.vmap(lambda uv: rolljax.surface_normal(case.fixed_surface, uv, case.fixed_orientation))(uv_a)
        e1 = jax.vmap(lambda s: rolljax.darboux_frame(contact.fixed, s).e1)(states[:, 0])
        return uv_a, uv_b, normal, e1

    uv_a, uv_b, normal, e1 = reference_geometry(ref.state)
    angle0 = rolljax.contact_angle(case.fixed_surface, case.moving_surface, uv_a[0], uv_b[0], ref.rotation[0],
                                   **_orient(case))
    c0 = rolljax.ContactPoint(uv_a[0], uv_b[0], angle0)
    forward = rolljax.roll_forward(case.fixed_surface, case.moving_surface, c0, _lookup(ref.omega, dt),
                                   case.duration, case.steps, **_orient(case))
    return RoundTrip(case, contact, ref, dt, np.asarray(uv_a[::2]), np.asarray(uv_b[::2]), normal, e1, c0, forward)


def test_round_trip_recovers_both_paths_and_the_pose(round_trip):
    """omega(t) from eq. (16) along `roll`, fed to `roll_forward`: both contact paths and B's pose come back."""
    rt, ref, fw = round_trip, round_trip.reference, round_trip.forward
    assert np.max(np.abs(np.asarray(ref.state[:, 0] - ref.time - rt.case.state0[0]))) < 1e-12  # t_fixed is exact
    assert float(jnp.min(fw.rcond)) > 1e-2  # well away from singular relative curvature
    np.testing.assert_allclose(fw.time, ref.time[::2], atol=1e-14)
    np.testing.assert_allclose(fw.uv_fixed, rt.uv_fixed, rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.uv_moving, rt.uv_moving, rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.rotation, ref.rotation[::2], rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.translation, ref.translation[::2], rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.omega, ref.omega[::2], rtol=0, atol=1e-13)  # the input, echoed
    # rolling speed and direction: sigma and the Darboux e1 of the reference
    np.testing.assert_allclose(fw.speed, ref.sigma[::2], rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.direction, rt.direction[::2], rtol=0, atol=TOL)


@pytest.mark.parametrize("round_trip", ["sphere_on_torus"], indirect=True)
def test_round_trip_with_omega_in_the_contact_frame(round_trip):
    """The same omega given by its components along A's contact frame (S_u/|S_u|, n x S_u/|S_u|, n),
    on the curved fixed surfaces (on a plane that frame is A's coordinate frame)."""
    rt = round_trip
    case = rt.case

    @jax.jit
    def components(states, omega, normal):
        su = jax.vmap(lambda s: jax.jacfwd(case.fixed_surface)(case.fixed_path(s))[:, 0])(states[:, 0])
        t1 = su / jnp.linalg.norm(su, axis=-1, keepdims=True)
        t2 = jnp.cross(normal, t1)
        return jnp.stack([jnp.sum(omega * t1, -1), jnp.sum(omega * t2, -1), jnp.sum(omega * normal, -1)], -1)

    comps = components(rt.reference.state, rt.reference.omega, rt.normal)
    fw = rolljax.roll_forward(case.fixed_surface, case.moving_surface, rt.contact0, _lookup(comps, rt.dt),
                              case.duration, case.steps, omega_coordinates="contact", **_orient(case))
    np.testing.assert_allclose(fw.uv_fixed, rt.uv_fixed, rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.uv_moving, rt.uv_moving, rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.rotation, rt.reference.rotation[::2], rtol=0, atol=TOL)
    np.testing.assert_allclose(fw.omega, rt.forward.omega, rtol=0, atol=TOL)


def test_roll_along_recovers_the_partner_path(round_trip):
    """`roll_along` with A's path and the spin omega . n of the reference gives back B's path and pose."""
    rt, ref, case = round_trip, round_trip.reference, round_trip.case
    spin = _lookup(jnp.sum(ref.omega * rt.normal, axis=-1), rt.dt)
    along = rolljax.roll_along(case.fixed_surface, lambda t: case.fixed_path(case.state0[0] + t), case.moving_surface,
                               rt.contact0.uv_moving, rt.contact0.angle, case.duration, case.steps, spin=spin,
                               **_orient(case))
    np.testing.assert_allclose(along.uv_fixed, rt.uv_fixed, rtol=0, atol=1e-12)
    np.testing.assert_allclose(along.uv_moving, rt.uv_moving, rtol=0, atol=TOL)
    np.testing.assert_allclose(along.rotation, ref.rotation[::2], rtol=0, atol=TOL)
    np.testing.assert_allclose(along.translation, ref.translation[::2], rtol=0, atol=TOL)
    np.testing.assert_allclose(along.omega, ref.omega[::2], rtol=0, atol=TOL)  # eq. (16) from the paths


def _slip_and_frames(case, traj):
    """At each sample: the velocity of B's material contact point, Rdot R^T - [omega]_x, R n_B - n_A,
    and R S_B + T - S_A.  Rdot and Tdot by forward-mode autodiff of the pose along the state's rates."""

    def pose(uv_a, uv_b, angle):
        return rolljax.contact_pose(case.fixed_surface, case.moving_surface, rolljax.ContactPoint(uv_a, uv_b, angle),
                                    **_orient(case))

    def one(uv_a, uv_b, angle, d_a, d_b, d_angle, omega):
        (rot, trans), (d_rot, d_trans) = jax.jvp(pose, (uv_a, uv_b, angle), (d_a, d_b, d_angle))
        x_b = case.moving_surface(uv_b)  # B's material point at the contact, in B's coordinates
        n_a = rolljax.surface_normal(case.fixed_surface, uv_a, case.fixed_orientation)
        n_b = rolljax.surface_normal(case.moving_surface, uv_b, case.moving_orientation)
        return (d_rot @ x_b + d_trans, d_rot @ rot.T - hat(omega), rot @ n_b - n_a,
                rot @ x_b + trans - case.fixed_surface(uv_a))

    return jax.jit(jax.vmap(one))(traj.uv_fixed, traj.uv_moving, traj.angle, traj.uv_fixed_rate,
                                  traj.uv_moving_rate, traj.angle_rate, traj.omega)


def test_no_slip_and_coincident_frames_along_the_forward_motion(round_trip):
    """Foundation checks on the forward motion: the material contact point of B is at rest, B turns with
    the commanded omega, and the contact points and normals coincide (R n_B = n_A)."""
    slip, spin_error, normals, points = _slip_and_frames(round_trip.case, round_trip.forward)
    for name, value in (("slip", slip), ("omega", spin_error), ("normals", normals), ("points", points)):
        worst = float(jnp.max(jnp.abs(value)))
        assert worst < EXACT, f"{name}: {worst:.2e}"


def test_relative_curvature_gives_the_induced_invariants():
    """<(S_B - S_A) e1, e1> = kn* and <(S_B - S_A) e1, e2> = tau_g* (eq. 11), on non-orthogonal charts;
    the eigenvalues of S_A are rolljax.surface_curvatures' principal curvatures (Euler's formula)."""
    case = CASES["ellipsoid_on_plane"]._replace(
        fixed_surface=surfaces.torus(2.0, 0.7), fixed_path=lambda t: jnp.stack([0.2 + 0.3 * t, 0.4 - 0.5 * t]))
    contact = _contact(case)

    @jax.jit
    def quantities(state):
        kin = rolljax.kinematics(contact, state)
        uv_a, uv_b = case.fixed_path(state[0]), case.moving_path(state[1])
        angle = rolljax.contact_angle(case.fixed_surface, case.moving_surface, uv_a, uv_b, kin.rotation)
        rel = rolljax.relative_curvature(case.fixed_surface, case.moving_surface,
                                         rolljax.ContactPoint(uv_a, uv_b, angle))
        su = jax.jacfwd(case.fixed_surface)(uv_a)[:, 0]
        t1 = su / jnp.linalg.norm(su)
        t2 = jnp.cross(kin.frame_fixed.e3, t1)
        e1 = jnp.array([kin.frame_fixed.e1 @ t1, kin.frame_fixed.e1 @ t2])
        e2 = jnp.array([-e1[1], e1[0]])
        rotation, translation = rolljax.contact_pose(case.fixed_surface, case.moving_surface,
                                                     rolljax.ContactPoint(uv_a, uv_b, angle))
        return kin, rel, e1, e2, rolljax.surface_curvatures(case.fixed_surface, uv_a), rotation, translation

    for state in ([0.3, 0.5], [1.2, -0.7]):
        kin, rel, e1, e2, curv, rotation, translation = quantities(jnp.array(state))
        assert_rel(e1 @ rel.matrix @ e1, kin.induced.kn, 1e-12)
        assert_rel(e1 @ rel.matrix @ e2, kin.induced.tau_g, 1e-12)
        assert_rel(e1 @ rel.fixed @ e1, kin.invariants_fixed.kn, 1e-12)
        assert_rel(np.linalg.eigvalsh(np.asarray(rel.fixed)), [curv.k2, curv.k1], 1e-12)
        assert_rel(rotation, kin.rotation, 1e-12)
        assert_rel(translation, kin.translation, 1e-12)


def test_round_trip_matches_the_paper_example():
    """The contact of the Viviani round trip is the paper's example B (`examples.viviani_paraboloid`)."""
    contact, paper = _contact(CASES["viviani"]), examples.viviani_paraboloid(1.0, 0.5)
    states = jnp.array([[0.3, 0.2], [1.5, 1.1], [2.3, 2.0]])
    both = jax.jit(jax.vmap(lambda s: jnp.stack([rolljax.angular_velocity(c, s, 1.3) for c in (contact, paper)])))
    omegas = both(states)
    assert_rel(omegas[:, 0], omegas[:, 1], 1e-13)


# ----------------------------------------------------------------------------- classical results


def test_sphere_rolling_straight_without_spin_traces_a_great_circle():
    """A ball of radius r rolled without spin about a fixed horizontal axis w moves straight, with
    v = r w x n, and its contact points lie on the great circle perpendicular to R^T w; after a distance
    2 pi r the ball is back in its initial orientation.  (omega given in the contact frame.)"""
    r = 0.7
    w = jnp.array([0.4, 1.1, 0.0])  # components along the plane's frame (x, y, z): no spin
    # B's rolling direction at 45 degrees from its meridian: the great circle is inclined by 45 degrees
    c0 = rolljax.ContactPoint(jnp.array([0.2, -0.1]), jnp.array([0.5 * jnp.pi, 0.3]), 0.25 * jnp.pi - 0.349)
    duration = 2 * jnp.pi / float(jnp.linalg.norm(w))
    # 800 steps: the great circle comes within 45 degrees of the chart's poles (error 2e-10)
    traj = rolljax.roll_forward(surfaces.plane(), surfaces.sphere(r), c0, w, duration, 800,
                                omega_coordinates="contact")
    v = r * jnp.array([w[1], -w[0]])  # r (w x n)
    np.testing.assert_allclose(traj.uv_fixed, c0.uv_fixed[None] + traj.time[:, None] * v[None], atol=1e-12)
    axis_b = jnp.einsum("nji,j->ni", traj.rotation, w / jnp.linalg.norm(w))  # R^T w, constant
    np.testing.assert_allclose(axis_b, jnp.broadcast_to(axis_b[0], axis_b.shape), atol=1e-9)
    points_b = jax.vmap(surfaces.sphere(r))(traj.uv_moving)
    np.testing.assert_allclose(points_b @ axis_b[0], 0.0, atol=1e-9)  # a great circle
    assert float(jnp.max(jnp.abs(points_b[:, 2]))) > 0.6 * r  # inclined: not the equator
    np.testing.assert_allclose(traj.rotation[-1], traj.rotation[0], atol=1e-9)
    np.testing.assert_allclose(points_b[-1], points_b[0], atol=1e-9)  # the longitude gained 2 pi


def test_ball_rolled_around_a_circle_returns_with_the_known_net_rotation():
    r"""Holonomy of the rolling ball (Johnson, "The nonholonomy of the rolling sphere", Amer. Math.
    Monthly 114(6), 500-508, 2007).

    A ball of radius r rolls without spin (no slip, no twist) once around the circle of radius rho about
    the origin of the plane, counterclockwise from (rho, 0, 0).  Without spin omega = n x v / r =
    -(sigma / r) e_rho.  In the frame turning with the contact, at rate sigma / rho about z, the ball
    turns with the constant w = -(sigma/r) x - (sigma/rho) z, about the line from the circle's centre
    through the ball's centre.  After one lap (T = 2 pi rho / sigma) the turning frame is back, so
    R(T) R(0)^T = exp(T [w]): a rotation by 2 pi sqrt(1 + rho^2/r^2) about -(rho, 0, r)/sqrt(rho^2 + r^2).
    The contact path on the ball is the small circle about R(0)^T of that axis, of angular radius theta
    with tan(theta) = rho / r: its geodesic curvature cot(theta) / r = 1 / rho equals the plane circle's,
    as pure rolling requires (eq. 17).

    Gauss-Bonnet: for rho = sqrt(3) r the ball's path closes after two turns of the small circle
    (2 * 2 pi r sin(theta) = 2 pi rho), and the net rotation is about the vertical by the enclosed area
    over r^2, 2 * 2 pi (1 - cos(theta)) = 2 pi: the identity, as exp(T [w]) also says (angle 4 pi).
    Checked with `roll_forward` (omega given) and `roll_along` (the circle given, spin 0).
    """
    r, sigma = 1.0, 1.3

    @jax.jit
    def laps(rho):
        duration = 2 * jnp.pi * rho / sigma
        c0 = rolljax.ContactPoint(jnp.array([rho, 0.0]), jnp.array([0.5 * jnp.pi, 0.0]), 0.5 * jnp.pi)

        def omega(t):
            phi = sigma * t / rho
            return -(sigma / r) * jnp.stack([jnp.cos(phi), jnp.sin(phi), 0.0 * phi])

        # 1600 steps: the ball's path comes within 27 degrees of its chart's pole (error 6e-10)
        forward = rolljax.roll_forward(surfaces.plane(), surfaces.sphere(r), c0, omega, duration, 1600)
        circle = paths.circle([0.0, 0.0], rho, rate=sigma / rho)
        along = rolljax.roll_along(surfaces.plane(), circle, surfaces.sphere(r), c0.uv_moving, c0.angle, duration,
                                   1600)
        return forward, along

    for rho in (2.0, 3.0**0.5 * r):
        for traj in laps(rho):
            phi = sigma * traj.time / rho
            np.testing.assert_allclose(traj.uv_fixed, rho * jnp.stack([jnp.cos(phi), jnp.sin(phi)], -1), atol=1e-9)
            np.testing.assert_allclose(traj.omega @ jnp.array([0.0, 0.0, 1.0]), 0.0, atol=1e-12)  # no spin
            axis = -np.array([rho, 0.0, r]) / np.hypot(rho, r)
            net = np.asarray(traj.rotation[-1] @ traj.rotation[0].T)
            turn = Rotation.from_rotvec(2 * np.pi * np.sqrt(1 + (rho / r) ** 2) * axis).as_matrix()  # scipy's exp
            np.testing.assert_allclose(net, turn, atol=1e-8)
            points_b = jax.vmap(surfaces.sphere(r))(traj.uv_moving) / r
            np.testing.assert_allclose(points_b @ (traj.rotation[0].T @ axis), r / np.hypot(rho, r), atol=1e-8)
            if rho != 2.0:  # the closed case: identity, and the ball's contact point is back
                np.testing.assert_allclose(net, np.eye(3), atol=1e-8)
                np.testing.assert_allclose(points_b[-1], points_b[0], atol=1e-8)


# ----------------------------------------------------------------------------- singular cases and errors


SINGULAR = {
    "cylinder on a plane": (surfaces.plane(), surfaces.cylinder(1.0), [0.0, 0.5]),
    "cone on a plane": (surfaces.plane(), surfaces.cone(0.5), [0.3, 1.0]),
    "ball in a cup of its radius": (surfaces.sphere(1.0), surfaces.sphere(1.0), [1.2, 0.4]),
}


@pytest.mark.parametrize("name", list(SINGULAR))
def test_singular_relative_curvature_raises(name):
    fixed, moving, uv_b = SINGULAR[name]
    orient = dict(fixed_orientation=-1) if "cup" in name else {}
    c0 = rolljax.ContactPoint(jnp.array([1.0, 0.3]), jnp.array(uv_b), 0.4)
    assert float(rolljax.relative_curvature(fixed, moving, c0, **orient).rcond) <= 1e-10
    with pytest.raises(ValueError, match="relative curvature S_B - S_A is singular at the initial contact"):
        rolljax.roll_forward(fixed, moving, c0, jnp.array([0.3, 1.0, 0.1]), 1.0, 4, **orient)


def test_singular_relative_curvature_under_jit_is_nan_and_reported():
    """Under jit nothing can raise: the state is NaN from the first step and rcond says why."""
    fixed, moving, uv_b = SINGULAR["cylinder on a plane"]
    c0 = rolljax.ContactPoint(jnp.array([1.0, 0.3]), jnp.array(uv_b), 0.4)
    traj = jax.jit(lambda c: rolljax.roll_forward(fixed, moving, c, jnp.array([0.3, 1.0, 0.1]), 1.0, 4))(c0)
    assert float(traj.rcond[0]) <= 1e-10
    assert np.all(np.isnan(np.asarray(traj.uv_fixed[1:]))) and np.all(np.isnan(np.asarray(traj.rotation[1:])))


def test_roll_along_handles_singular_relative_curvature():
    """A cylinder rolled straight across its axis on a plane, by `roll_along` (no inversion needed):
    it turns about its axis at speed / radius, and its contact advances round it by distance / radius."""
    r = 0.5
    c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([0.0, 0.2]), 0.5 * jnp.pi)  # cylinder's u-line along y
    traj = rolljax.roll_along(surfaces.plane(), paths.line([0.0, 0.0], [0.0, 1.0]), surfaces.cylinder(r),
                              c0.uv_moving, c0.angle, 1.0, 20)
    np.testing.assert_allclose(traj.omega, jnp.broadcast_to(jnp.array([-1.0 / r, 0.0, 0.0]), traj.omega.shape),
                               atol=1e-12)
    np.testing.assert_allclose(traj.uv_moving[:, 0], c0.uv_moving[0] + traj.time / r, atol=1e-12)
    assert float(jnp.max(traj.rcond)) <= 1e-10


def test_bad_arguments_get_clear_errors():
    plane, ball = surfaces.plane(), surfaces.sphere(1.0)
    c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([1.0, 0.0]), 0.0)
    w = jnp.array([0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match=r"`omega\(t\)` must return an array of shape \(3,\)"):
        rolljax.roll_forward(plane, ball, c0, lambda t: jnp.zeros(2), 1.0, 4)
    with pytest.raises(ValueError, match="`omega` must be a function of time or an array of shape"):
        rolljax.roll_forward(plane, ball, c0, jnp.zeros(2), 1.0, 4)
    with pytest.raises(ValueError, match="`omega_coordinates` must be one of"):
        rolljax.roll_forward(plane, ball, c0, w, 1.0, 4, omega_coordinates="darboux")
    with pytest.raises(ValueError, match="`moving_orientation` must be"):
        rolljax.roll_forward(plane, ball, c0, w, 1.0, 4, moving_orientation=0)
    with pytest.raises(ValueError, match="`steps` must be a Python int"):
        rolljax.roll_forward(plane, ball, c0, w, 1.0, 0)
    with pytest.raises(ValueError, match=r"`contact0.uv_moving` must have shape \(2,\)"):
        rolljax.roll_forward(plane, ball, c0._replace(uv_moving=jnp.zeros(3)), w, 1.0, 4)
    with pytest.raises(TypeError, match="`contact0` must be a rolljax.ContactPoint"):
        rolljax.roll_forward(plane, ball, jnp.zeros(5), w, 1.0, 4)
    with pytest.raises(ValueError, match=r"`moving_surface` is singular at uv = \[0. 0.\]"):
        rolljax.roll_forward(plane, ball, c0._replace(uv_moving=jnp.zeros(2)), w, 1.0, 4)  # the pole
    with pytest.raises(ValueError, match=r"`spin\(t\)` must return an array of shape \(\)"):
        rolljax.roll_along(plane, paths.line([0.0, 0.0], [1.0, 0.0]), ball, jnp.array([1.0, 0.0]), 0.0, 1.0, 4,
                           spin=lambda t: jnp.zeros(3))


def test_a_motion_that_becomes_non_finite_is_reported():
    c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([1.0, 0.0]), 0.0)

    def omega(t):
        return jnp.where(t > 0.5, jnp.nan, 1.0) * jnp.array([0.0, 1.0, 0.0])

    with pytest.raises(ValueError, match=r"the motion is not finite from sample 3 \(t = 0.75\); at the last finite"):
        rolljax.roll_forward(surfaces.plane(), surfaces.sphere(1.0), c0, omega, 1.0, 4)


# ----------------------------------------------------------------------------- transformations


RADIUS = 1.3


def _final_pose(p, c0):
    """A ball of radius 1.3 rolled on the torus (R, r) = (2, 0.7) under an omega (in the contact frame)
    with a parameter p."""

    def omega(t):
        return jnp.stack([0.4 + p * jnp.sin(t), 0.6 - 0.3 * t, 0.5 * p])

    return rolljax.roll_forward(surfaces.torus(2.0, 0.7), surfaces.sphere(RADIUS), c0, omega, 1.0, 40,
                                omega_coordinates="contact")


def _loss(traj):
    return jnp.sum(traj.translation[-1] * jnp.array([1.0, -2.0, 0.5])) + jnp.sum(traj.uv_moving[-1]) + traj.angle[-1]


# Compiled once and shared by the tests below (each compilation takes seconds).
_batched_poses = jax.jit(jax.vmap(_final_pose, in_axes=(None, 0)))
_batched_grads = jax.jit(jax.vmap(jax.grad(lambda p, c: _loss(_final_pose(p, c)), argnums=(0, 1)), in_axes=(None, 0)))
_jacfwd = jax.jit(jax.jacfwd(lambda p, c: _loss(_final_pose(p, c))))

# Three initial contacts; the second is singular: the ball of radius 1.3 on the torus's inner equator
# (v = pi), whose circle has the same radius R - r = 1.3, touches it along a line.
CONTACTS = rolljax.ContactPoint(jnp.array([[0.2, 0.3], [1.0, jnp.pi], [2.0, -0.4]]),
                                jnp.array([[1.5, 0.0], [1.2, 0.7], [2.0, -1.0]]), jnp.array([0.0, 0.7, -2.0]))


def test_jit_and_vmap_over_initial_contacts():
    """vmap over initial contacts equals the jitted single calls; the singular member is NaN (documented)."""
    batch = _batched_poses(0.3, CONTACTS)
    assert batch.rotation.shape == (3, 41, 3, 3) and batch.uv_moving.shape == (3, 41, 2)
    single = jax.jit(_final_pose)
    for i in (0, 2):
        one = single(0.3, jax.tree_util.tree_map(lambda x: x[i], CONTACTS))  # noqa: B023
        for a, b in zip(one, batch):
            np.testing.assert_allclose(b[i], a, rtol=1e-12, atol=1e-12)
        assert float(jnp.min(batch.rcond[i])) > 0.1 and bool(jnp.all(jnp.isfinite(batch.rotation[i])))
    assert float(batch.rcond[1, 0]) <= 1e-10 and bool(jnp.all(jnp.isnan(batch.uv_moving[1, 1:])))


def test_gradients_forward_reverse_and_finite_differences():
    """d loss / d p (a parameter of omega) and d loss / d angle0: reverse mode = forward mode = central
    differences; and in the same batch the singular member's NaN does not reach the others' gradients."""
    p, eps = 0.3, 1e-5
    grad_p, grad_c0 = _batched_grads(p, CONTACTS)
    forward = _jacfwd(p, jax.tree_util.tree_map(lambda x: x[0], CONTACTS))
    losses = lambda p, c: np.asarray(jax.vmap(_loss)(_batched_poses(p, c)))  # noqa: E731
    central_p = (losses(p + eps, CONTACTS) - losses(p - eps, CONTACTS)) / (2 * eps)
    shift = lambda d: CONTACTS._replace(angle=CONTACTS.angle + d)  # noqa: E731
    central_angle = (losses(p, shift(eps)) - losses(p, shift(-eps))) / (2 * eps)
    assert_rel(forward, grad_p[0], 1e-11)
    for i in (0, 2):
        assert_rel(grad_p[i], central_p[i], 1e-7)
        assert_rel(grad_c0.angle[i], central_angle[i], 1e-7)
        for leaf in jax.tree_util.tree_leaves(grad_c0):
            assert np.all(np.isfinite(np.asarray(leaf[i])))
    assert np.isnan(float(grad_p[1]))


def test_eager_calls_reuse_one_compilation():
    """roll_forward, roll_along and partner_rates compile once per set of functions and static
    options: new starts, durations and constant omegas or spins are traced (each call used to
    compile anew); an unhashable callable is compared by identity."""
    from rolljax._drives import forward as _forward
    from rolljax._trajectories import partner as _partner

    plane, ball = surfaces.plane(), surfaces.sphere(1.3)
    line = paths.line([0.0, 0.0], [1.0, 0.3])

    class Spin:  # unhashable (defines __eq__ without __hash__)
        def __eq__(self, other):
            return self is other

        def __call__(self, t):
            return 0.2 * jnp.sin(t)

    spin = Spin()
    calls = [
        (_forward._roll_forward, lambda k: rolljax.roll_forward(
            plane, ball, rolljax.ContactPoint(jnp.zeros(2), jnp.array([1.2 + 0.1 * k, 0.1]), 0.3 * k),
            jnp.array([0.1 * k, 1.0, 0.2]), duration=1.0 + k, steps=7)),
        (_forward._roll_along, lambda k: rolljax.roll_along(
            plane, line, ball, jnp.array([1.1, 0.1 * k]), 0.2 * k, 1.0 + k, 7, spin=0.1 * k)),
        (_forward._roll_along, lambda k: rolljax.roll_along(
            plane, line, ball, jnp.array([1.1, 0.1 * k]), 0.2 * k, 1.0 + k, 5, spin=spin)),
    ]
    for jitted, call in calls:
        call(0)
        size = jitted._cache_size()
        for k in (1, 2):
            call(k)
        assert jitted._cache_size() == size
    traj = rolljax.roll_along(plane, line, ball, jnp.array([1.1, 0.0]), 0.0, 1.0, 7, spin=0.3)
    with pytest.raises(TypeError, match="`fixed_surface` must be callable"):  # checked before anything else
        rolljax.partner_rates(np.zeros(3), line, ball, traj, spin=jnp.zeros(2))
    rolljax.partner_rates(plane, line, ball, traj, spin=0.3)
    size = _partner._rates_jit._cache_size()
    rolljax.partner_rates(plane, line, ball, traj, spin=0.5)  # a new constant spin: no recompile
    assert _partner._rates_jit._cache_size() == size
