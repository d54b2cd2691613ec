"""Every argument error names the argument: a walk over the public API with bad arguments.

For every public function (as enumerated by tests/test_docs.py) there is one valid call, and for every
argument of it a list of bad values: wrong types (a string, None, a list of strings, a dict, a number
where a callable is expected), wrong shapes and wrong values (a bool or a float for an int, a negative
count, an unknown option, NaN where a value check exists). Each bad call must raise ``TypeError`` or
``ValueError`` with a message that names the argument in backticks (for example "`sigma`", or a field of
it such as "`contact0.uv_fixed`") and says what was expected ("must", "expected"). The checks come before
any integrator or expansion is compiled, so the walk is quick. The valid calls that compile nothing long
are run too (so a case fails because of its bad value, not because the rest of the call is wrong), and
every argument of every public function has cases (so a new function or argument cannot be added
without them).
"""

from __future__ import annotations

import inspect
import math
import re

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest
from test_docs import FUNCTIONS

import rolljax
from rolljax import examples, losses, paths, surfaces

NAN = float("nan")

# ----------------------------------------------------------------------------- valid arguments

DISK = examples.disk_on_plane(1.0, 0.5)
CURVE = DISK.fixed
PLANE, BALL = surfaces.plane(), surfaces.sphere(1.0)
LEVEL_PLANE, LEVEL_BALL = surfaces.implicit_plane(), surfaces.implicit_sphere(1.0)
LINE = paths.line([0.0, 0.0], [1.0, 0.0])


def LEVEL_LINE(t):  # a path of points on LEVEL_PLANE
    return jnp.stack([t, 0 * t, 0 * t])


UV_BALL = jnp.array([0.5 * np.pi, 0.0])  # the ball's point (1, 0, 0), away from the chart's poles
CONTACT_POINT = rolljax.ContactPoint(jnp.zeros(2), UV_BALL, 0.5 * np.pi)
AMBIENT = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -1.0]), jnp.eye(3))
OMEGA = jnp.array([0.0, 1.0, 0.0])
KIN = losses.kinematics_at(DISK, jnp.zeros((2, 2)))
_TIME = jnp.linspace(0.0, 1.0, 3)
# a trajectory of the shape roll_along returns, its A-path consistent with LINE: the checks of every
# argument of partner_curve/partner_rates run before anything is integrated or compiled
TRAJ = rolljax.ForwardTrajectory(
    _TIME, jax.vmap(LINE)(_TIME), jnp.tile(UV_BALL, (3, 1)), jnp.zeros(3), jnp.tile(jnp.eye(3), (3, 1, 1)),
    jnp.zeros((3, 3)), jnp.zeros((3, 3)), jnp.zeros((3, 3)), jnp.zeros(3), jnp.zeros((3, 3)), jnp.zeros((3, 2)),
    jnp.zeros((3, 2)), jnp.zeros(3), jnp.ones(3),
)


class _Saved:
    """Stands for TRAJ saved to a file (load's valid path; ``suffix`` changes its suffix), which the ``saved``
    fixture writes when a test runs, not at collection."""

    def __init__(self, suffix: str = ".npz"):
        self.suffix = suffix

    def __repr__(self) -> str:
        return f"saved{self.suffix}"


SAVED = _Saved()


@pytest.fixture(scope="session")
def saved(tmp_path_factory):
    path = tmp_path_factory.mktemp("argument-errors") / "trajectory.npz"
    TRAJ.save(path)  # file I/O: load is not a JAX function
    return path


def _with_file(kwargs, saved):
    return {k: saved.with_suffix(v.suffix) if isinstance(v, _Saved) else v for k, v in kwargs.items()}

# ----------------------------------------------------------------------------- bad values, by kind

WRONG_TYPES = ["fast", None, ["a", "b"], {"a": 1}]  # never a number or an array
REAL = WRONG_TYPES + [True, jnp.ones(2), 1j]  # a real scalar
POSITIVE = REAL + [-1.0, 0.0, NAN]  # a positive real scalar (a radius)
ANY_REAL_ARRAY = WRONG_TYPES + [jnp.array([True, False])]
CALLABLE = ["f", None, 3, ["a"], {"a": 1}]
OPTIONAL_CALLABLE = [v for v in CALLABLE if v is not None]
SURFACE = ["plane", None, 3, {"a": 1}]
CURVE_BAD = ["curve", None, 3, lambda t: t]
CONTACT_BAD = ["contact", None, 3, CURVE]
ORIENTATION = [2, 0, True, "1", None, [1], 1.5]
CHOICE = ["nope", None, ["taylor"], 3, {"a": 1}]
KIN_BAD = ["kin", None, 3]
TRAJECTORY_BAD = ["trajectory", None, {"a": 1}]


def array(*wrong_shapes):
    """Bad values of an array argument: wrong types, a bool array, and arrays of ``wrong_shapes``."""
    return WRONG_TYPES + [jnp.zeros(wrong_shapes[0], bool)] + [jnp.zeros(s) for s in wrong_shapes]


VEC2, VEC3, MAT33 = array((3,), (1, 2)), array((2,), (3, 1)), array((3,), (2, 3))
STATE = array((3,), (1, 2), ())


def static_int(minimum=1):
    return [True, 2.0, minimum - 1, minimum - 2, "3", None, NAN]


def time_function(shape):
    """``sigma``, ``omega``, ``spin``, ``slip``: a function of time or a constant of ``shape``."""
    return WRONG_TYPES + [jnp.ones(2), jnp.zeros(shape, bool)]


def FIELD_INPUT(shape):
    """The input of a vector field (``None`` is valid there: the value is read from ``args``)."""
    return [v for v in time_function(shape) if v is not None]


def contact_point():
    """Bad chart contacts: not a ContactPoint at all, and ContactPoints with bad fields."""
    return ["contact", None, {"a": 1}, (jnp.zeros(2), UV_BALL), rolljax.ContactPoint("x", UV_BALL, 0.0),
            rolljax.ContactPoint(jnp.zeros(3), UV_BALL, 0.0), rolljax.ContactPoint(jnp.zeros(2), None, 0.0),
            rolljax.ContactPoint(jnp.zeros(2), UV_BALL, "angle"),
            rolljax.ContactPoint(jnp.zeros(2), UV_BALL, jnp.ones(2))]


AMBIENT_BAD = [rolljax.AmbientContact("x", AMBIENT.point_moving, AMBIENT.rotation),
               rolljax.AmbientContact(jnp.zeros(2), AMBIENT.point_moving, AMBIENT.rotation),
               rolljax.AmbientContact(AMBIENT.point_fixed, None, AMBIENT.rotation),
               rolljax.AmbientContact(AMBIENT.point_fixed, AMBIENT.point_moving, jnp.eye(2)),
               rolljax.AmbientContact(AMBIENT.point_fixed, AMBIENT.point_moving, {"a": 1})]

# ----------------------------------------------------------------------------- the table
# (name, function, valid keyword arguments, {argument: bad values}); a function may have several rows
# (charts and level sets). Every argument of every public function appears in some row.

ORIENTATIONS = {"fixed_orientation": ORIENTATION, "moving_orientation": ORIENTATION}
SURFACES = {"fixed_surface": SURFACE, "moving_surface": SURFACE}
QUADRATURE = {"panels": static_int(), "nodes": static_int()}
CONTACT_STATE = {"contact": CONTACT_BAD, "state": STATE}
CONTACT_STATE_SIGMA = {**CONTACT_STATE, "sigma": REAL}
DISK_STATE = {"contact": DISK, "state": jnp.zeros(2)}
FORWARD = {"fixed_surface": PLANE, "moving_surface": BALL, "contact0": CONTACT_POINT, "omega": OMEGA}
FORWARD_AMBIENT = {"fixed_surface": LEVEL_PLANE, "moving_surface": LEVEL_BALL, "contact0": AMBIENT, "omega": OMEGA}
FORWARD_BAD = {**SURFACES, **ORIENTATIONS, "contact0": contact_point(), "omega": time_function((3,)),
               "slip": [v for v in time_function((3,)) if v is not None], "omega_coordinates": CHOICE}
AMBIENT_ONLY = {"contact0": AMBIENT_BAD, "omega": time_function((3,)), "slip": ["slip", jnp.ones(2)]}
ALONG = {"fixed_surface": PLANE, "fixed_path": LINE, "moving_surface": BALL}
ALONG_BAD = {**SURFACES, **ORIENTATIONS, "fixed_path": CALLABLE, "spin": time_function(())}
SURFACE_GEOMETRY = {"fixed_surface": PLANE, "moving_surface": BALL}
STATIONS = {"disk_stations": static_int(), "viviani_stations": static_int()}
# integration to a tolerance: rtol/atol, and max_steps (bad alone, without a tolerance, and as an int)
TOL_BAD = [v for v in REAL if v is not None] + [-1.0, NAN]
TOLERANCE = {"rtol": TOL_BAD, "max_steps": [10]}
TOLERANCE_GIVEN = {"atol": TOL_BAD, "max_steps": [v for v in static_int() if v is not None]}
ROLL = {"contact": DISK, "state0": jnp.zeros(2), "sigma": 1.0, "duration": 1.0, "steps": 2}
LEVEL_ALONG = {"fixed_surface": LEVEL_PLANE, "fixed_path": LEVEL_LINE, "moving_surface": LEVEL_BALL,
               "uv_moving0": AMBIENT.point_moving, "angle0": jnp.eye(3), "duration": 1.0, "steps": 2}
CHART_ALONG = {**ALONG, "uv_moving0": UV_BALL, "angle0": 0.5 * np.pi, "duration": 1.0, "steps": 2}

TABLE = [
    # rolljax: curves, arc length, contacts
    ("arc_length", rolljax.arc_length, {"curve": CURVE, "t0": 0.0, "t1": 1.0},
     {"curve": CURVE_BAD, "t0": REAL, "t1": REAL, **QUADRATURE}),
    ("arc_length_inverse", rolljax.arc_length_inverse, {"curve": CURVE, "t0": 0.0, "s": 0.5},
     {"curve": CURVE_BAD, "t0": REAL, "s": REAL, "iterations": static_int(), **QUADRATURE}),
    ("paired_states", rolljax.paired_states, {"contact": DISK, "state0": jnp.zeros(2), "s": 0.5},
     {"contact": CONTACT_BAD, "state0": STATE, "s": ANY_REAL_ARRAY + [jnp.ones((2, 2))], "iterations": static_int(),
      **QUADRATURE}),
    ("angular_velocity", rolljax.angular_velocity, DISK_STATE, CONTACT_STATE_SIGMA),
    ("angular_velocity_contact", rolljax.angular_velocity_contact, DISK_STATE, CONTACT_STATE_SIGMA),
    ("angular_velocity_parts", rolljax.angular_velocity_parts, DISK_STATE, CONTACT_STATE_SIGMA),
    ("contact_rates", rolljax.contact_rates, DISK_STATE, CONTACT_STATE_SIGMA),
    ("kinematics", rolljax.kinematics, DISK_STATE, CONTACT_STATE_SIGMA),
    ("induced_invariants", rolljax.induced_invariants, DISK_STATE, CONTACT_STATE),
    ("moving_pose", rolljax.moving_pose, DISK_STATE, CONTACT_STATE),
    ("point_velocity", rolljax.point_velocity, {**DISK_STATE, "sigma": 1.0, "point": jnp.zeros(3)},
     {**CONTACT_STATE_SIGMA, "point": VEC3}),
    ("darboux_frame", rolljax.darboux_frame, {"curve": CURVE, "t": 0.1}, {"curve": CURVE_BAD, "t": REAL}),
    ("invariants", rolljax.invariants, {"curve": CURVE, "t": 0.1}, {"curve": CURVE_BAD, "t": REAL}),
    ("curve_on_implicit", rolljax.curve_on_implicit, {"f": LEVEL_BALL.f, "point": CURVE.point},
     {"f": CALLABLE, "point": CALLABLE}),
    ("curve_on_surface", rolljax.curve_on_surface, {"surface": BALL, "path": LINE},
     {"surface": CALLABLE, "path": CALLABLE, "orientation": ORIENTATION}),
    ("surface_normal", rolljax.surface_normal, {"surface": BALL, "uv": UV_BALL},
     {"surface": SURFACE, "uv": VEC2, "orientation": ORIENTATION}),
    ("surface_normal", rolljax.surface_normal, {"surface": LEVEL_BALL, "uv": jnp.array([1.0, 0.0, 0.0])},
     {"uv": VEC3, "orientation": ORIENTATION}),
    ("surface_curvatures", rolljax.surface_curvatures, {"surface": BALL, "uv": UV_BALL},
     {"surface": SURFACE, "uv": VEC2, "orientation": ORIENTATION}),
    ("surface_curvatures", rolljax.surface_curvatures, {"surface": LEVEL_BALL, "uv": jnp.array([1.0, 0.0, 0.0])},
     {"uv": VEC3, "orientation": ORIENTATION}),
    # contact of two surfaces
    ("contact_angle", rolljax.contact_angle,
     {**SURFACE_GEOMETRY, "uv_fixed": jnp.zeros(2), "uv_moving": UV_BALL, "rotation": jnp.eye(3)},
     {**SURFACES, **ORIENTATIONS, "uv_fixed": VEC2, "uv_moving": VEC2, "rotation": MAT33}),
    ("contact_pose", rolljax.contact_pose, {**SURFACE_GEOMETRY, "contact_point": CONTACT_POINT},
     {**SURFACES, **ORIENTATIONS, "contact_point": contact_point()}),
    ("contact_pose", rolljax.contact_pose, {"fixed_surface": LEVEL_PLANE, "moving_surface": LEVEL_BALL,
                                             "contact_point": AMBIENT}, {**ORIENTATIONS, "contact_point": AMBIENT_BAD}),
    ("relative_curvature", rolljax.relative_curvature, {**SURFACE_GEOMETRY, "contact_point": CONTACT_POINT},
     {**SURFACES, **ORIENTATIONS, "contact_point": contact_point()}),
    ("relative_curvature", rolljax.relative_curvature, {"fixed_surface": LEVEL_PLANE,
                                                         "moving_surface": LEVEL_BALL, "contact_point": AMBIENT},
     {**ORIENTATIONS, "contact_point": AMBIENT_BAD}),
    # drives
    ("roll", rolljax.roll, {"contact": DISK, "state0": jnp.zeros(2), "sigma": 1.0, "duration": 1.0, "steps": 2},
     {"contact": CONTACT_BAD, "state0": STATE, "sigma": time_function(()), "duration": REAL, "steps": static_int(),
      "substeps": static_int()}),
    ("rolling_errors", rolljax.rolling_errors,
     {"contact": DISK, "state0": jnp.zeros(2), "sigma": 1.0, "duration": 1.0, "steps": 2},
     {"contact": CONTACT_BAD, "state0": STATE, "sigma": time_function(()), "duration": REAL, "steps": static_int(),
      "omega": OPTIONAL_CALLABLE, "substeps": static_int()}),
    ("roll_forward", rolljax.roll_forward, {**FORWARD, "duration": 1.0, "steps": 2},
     {**FORWARD_BAD, "duration": REAL, "steps": static_int(), "substeps": static_int()}),
    ("roll_forward", rolljax.roll_forward, {**FORWARD_AMBIENT, "duration": 1.0, "steps": 2},
     {**AMBIENT_ONLY, "duration": REAL, "steps": static_int(), "substeps": static_int(),
      "omega_coordinates": CHOICE}),
    ("roll_along", rolljax.roll_along, {**ALONG, "uv_moving0": UV_BALL, "angle0": 0.5 * np.pi, "duration": 1.0,
                                         "steps": 2},
     {**ALONG_BAD, "uv_moving0": VEC2, "angle0": REAL, "duration": REAL, "steps": static_int(),
      "substeps": static_int()}),
    ("roll_along", rolljax.roll_along, {"fixed_surface": LEVEL_PLANE, "fixed_path": LEVEL_LINE,
                                         "moving_surface": LEVEL_BALL, "uv_moving0": AMBIENT.point_moving,
                                         "angle0": jnp.eye(3), "duration": 1.0, "steps": 2},
     {**ALONG_BAD, "uv_moving0": VEC3, "angle0": REAL, "duration": REAL, "steps": static_int(),
      "substeps": static_int()}),
    ("roll", rolljax.roll, ROLL, TOLERANCE),
    ("roll", rolljax.roll, {**ROLL, "rtol": 1e-6}, TOLERANCE_GIVEN),
    ("rolling_errors", rolljax.rolling_errors, ROLL, TOLERANCE),
    ("rolling_errors", rolljax.rolling_errors, {**ROLL, "rtol": 1e-6}, TOLERANCE_GIVEN),
    ("roll_forward", rolljax.roll_forward, {**FORWARD, "duration": 1.0, "steps": 2}, TOLERANCE),
    ("roll_forward", rolljax.roll_forward, {**FORWARD, "duration": 1.0, "steps": 2, "rtol": 1e-6}, TOLERANCE_GIVEN),
    ("roll_forward", rolljax.roll_forward, {**FORWARD_AMBIENT, "duration": 1.0, "steps": 2}, TOLERANCE),
    ("roll_forward", rolljax.roll_forward, {**FORWARD_AMBIENT, "duration": 1.0, "steps": 2, "rtol": 1e-6},
     TOLERANCE_GIVEN),
    ("roll_along", rolljax.roll_along, CHART_ALONG, TOLERANCE),
    ("roll_along", rolljax.roll_along, {**CHART_ALONG, "rtol": 1e-6}, TOLERANCE_GIVEN),
    ("roll_along", rolljax.roll_along, LEVEL_ALONG, TOLERANCE),
    ("roll_along", rolljax.roll_along, {**LEVEL_ALONG, "rtol": 1e-6}, TOLERANCE_GIVEN),
    ("roll_vector_field", rolljax.roll_vector_field, {"contact": DISK},
     {"contact": CONTACT_BAD, "sigma": FIELD_INPUT(())}),
    ("roll_forward_vector_field", rolljax.roll_forward_vector_field, SURFACE_GEOMETRY,
     {**SURFACES, **ORIENTATIONS, "omega": FIELD_INPUT((3,)), "slip": FIELD_INPUT((3,)), "omega_coordinates": CHOICE,
      "stabilization": REAL + [-1.0, NAN]}),
    ("roll_along_vector_field", rolljax.roll_along_vector_field, ALONG,
     {**ALONG_BAD, "spin": FIELD_INPUT(()), "stabilization": REAL + [-1.0, NAN]}),
    ("partner_rates", rolljax.partner_rates, {**ALONG, "trajectory": TRAJ},
     {**ALONG_BAD, "trajectory": TRAJECTORY_BAD}),
    ("partner_curve", rolljax.partner_curve, {**ALONG, "trajectory": TRAJ},
     {**ALONG_BAD, "trajectory": TRAJECTORY_BAD}),
    ("contact_curves", rolljax.contact_curves, {"fixed": PLANE, "moving": BALL, "trajectory": TRAJ},
     {"fixed": SURFACE, "moving": SURFACE, **ORIENTATIONS,
      "trajectory": TRAJECTORY_BAD + [TRAJ._replace(time=jnp.array([0.0, 0.1, 0.5])), TRAJ[:2]]}),
    # trajectories: MuJoCo's coordinates and files
    ("qpos", rolljax.qpos, {"trajectory": TRAJ},
     {"trajectory": TRAJECTORY_BAD + [(TRAJ.rotation, TRAJ.translation), TRAJ._replace(rotation="x"),
                                      TRAJ._replace(rotation=jnp.eye(3)), TRAJ._replace(translation=jnp.zeros(3))]}),
    ("load", rolljax.load, {"path": SAVED},
     {"path": WRONG_TYPES + [3, True, b"trajectory.npz", "trajectory.txt", _Saved(".npy")]}),
    ("paths.hermite", paths.hermite, {"times": [0.0, 1.0], "values": jnp.zeros((2, 2)),
                                       "rates": jnp.zeros((2, 2))},
     {"times": array((2, 1)) + [[0.0], [1.0, 0.0], [0.0, NAN]], "values": array((3, 2), (2,)),
      "rates": array((3, 2), (2, 3)), "accelerations": [v for v in array((3, 2), (2, 3)) if v is not None]}),
    # derivatives
    ("motion_derivatives", rolljax.motion_derivatives, {**DISK_STATE, "sigma": 1.0, "order": 1},
     {**CONTACT_STATE, "sigma": time_function(()), "order": static_int(0), "method": CHOICE}),
    ("point_derivatives", rolljax.point_derivatives, {**DISK_STATE, "sigma": 1.0, "point": jnp.zeros(3), "order": 1},
     {**CONTACT_STATE, "sigma": time_function(()), "point": VEC3, "order": static_int(0), "method": CHOICE}),
    ("forward_derivatives", rolljax.forward_derivatives, {**FORWARD, "order": 1},
     {**FORWARD_BAD, "order": static_int(0), "method": CHOICE}),
    ("forward_derivatives", rolljax.forward_derivatives, {**FORWARD_AMBIENT, "order": 1},
     {**AMBIENT_ONLY, "order": static_int(0), "method": CHOICE}),
    ("forward_point_derivatives", rolljax.forward_point_derivatives, {**FORWARD, "point": jnp.zeros(3), "order": 1},
     {**FORWARD_BAD, "point": VEC3, "order": static_int(0), "method": CHOICE}),
    # design
    ("fit", rolljax.fit, {"loss": lambda p: jnp.sum(p**2), "params": jnp.ones(2), "steps": 2},
     {"loss": CALLABLE, "params": ["x", None, ["a", "b"], {"a": "b"}, jnp.array([1, 2]), jnp.array([True])],
      "optimizer": ["adam", 3, {"a": 1}, lambda p: p, optax], "steps": static_int(),
      "tol": ["x", None, [1e-3], True, jnp.ones(2), -1.0, NAN, math.inf], "callback": OPTIONAL_CALLABLE,
      "chunk": static_int()}),
    # surfaces
    ("surfaces.plane", surfaces.plane, {}, {"origin": VEC3, "u_axis": VEC3, "v_axis": VEC3}),
    ("surfaces.sphere", surfaces.sphere, {}, {"radius": POSITIVE, "center": VEC3}),
    ("surfaces.cylinder", surfaces.cylinder, {}, {"radius": POSITIVE}),
    ("surfaces.cone", surfaces.cone, {}, {"half_angle": POSITIVE}),
    ("surfaces.torus", surfaces.torus, {}, {"major_radius": POSITIVE, "minor_radius": POSITIVE}),
    ("surfaces.ellipsoid", surfaces.ellipsoid, {}, {"a": POSITIVE, "b": POSITIVE, "c": POSITIVE}),
    ("surfaces.paraboloid", surfaces.paraboloid, {}, {"a": REAL, "b": REAL}),
    ("surfaces.surface_of_revolution", surfaces.surface_of_revolution, {"profile": lambda v: jnp.stack([1.0, v])},
     {"profile": CALLABLE}),
    ("surfaces.graph", surfaces.graph, {"f": lambda u, v: u * v}, {"f": CALLABLE}),
    ("surfaces.bezier_patch", surfaces.bezier_patch, {"control_points": jnp.zeros((2, 2, 3))},
     {"control_points": array((3, 3), (1, 2, 3), (2, 2, 2))}),
    ("surfaces.implicit_plane", surfaces.implicit_plane, {},
     {"origin": VEC3, "normal": VEC3 + [jnp.zeros(3), jnp.array([NAN, 0.0, 0.0])]}),
    ("surfaces.implicit_sphere", surfaces.implicit_sphere, {}, {"radius": POSITIVE, "center": VEC3}),
    ("surfaces.implicit_ellipsoid", surfaces.implicit_ellipsoid, {}, {"a": POSITIVE, "b": POSITIVE, "c": POSITIVE}),
    ("surfaces.implicit_torus", surfaces.implicit_torus, {}, {"major_radius": POSITIVE, "minor_radius": POSITIVE}),
    ("surfaces.implicit_cylinder", surfaces.implicit_cylinder, {}, {"radius": POSITIVE}),
    # paths
    ("paths.with_breaks", paths.with_breaks, {"path": LINE, "breaks": (0.5,)},
     {"path": CALLABLE, "breaks": [None, 3, "ab", [0.5, "x"], [NAN], [jnp.array(0.5)]]}),
    ("paths.line", paths.line, {"start": [0.0, 0.0], "direction": [1.0, 0.0]},
     {"start": VEC2, "direction": VEC2 + [[0.0, 0.0]]}),
    ("paths.circle", paths.circle, {"center": [0.0, 0.0], "radius": 1.0},
     {"center": VEC2, "radius": POSITIVE, "rate": REAL, "phase": REAL}),
    ("paths.bezier", paths.bezier, {"control_points": jnp.zeros((3, 2))},
     {"control_points": array((3, 3), (1, 2), (4,))}),
    ("paths.with_ends", paths.with_ends, {"start": [0.0, 0.0], "interior": jnp.zeros((2, 2)), "end": [1.0, 0.0]},
     {"start": VEC2, "interior": array((2, 3), (2,)), "end": VEC2}),
    ("paths.bspline", paths.bspline, {"control_points": jnp.zeros((5, 2))},
     {"control_points": array((3, 2), (5, 3)), "degree": static_int()}),
    # losses
    ("losses.kinematics_at", losses.kinematics_at, {"contact": DISK, "states": jnp.zeros((2, 2))},
     {"contact": CONTACT_BAD, "states": array((2,), (2, 3)), "sigma": REAL}),
    ("losses.omega_tracking", losses.omega_tracking, {"kin": KIN, "target": jnp.zeros((2, 3))},
     {"kin": KIN_BAD, "target": array((3, 3), (2,)), "part": CHOICE, "omega_coordinates": CHOICE}),
    ("losses.spin", losses.spin, {"kin": KIN}, {"kin": KIN_BAD}),
    ("losses.arc_length_mismatch", losses.arc_length_mismatch,
     {"fixed": CURVE, "moving": DISK.moving, "fixed_span": [0.0, 1.0], "moving_span": [0.0, 1.0]},
     {"fixed": CURVE_BAD, "moving": CURVE_BAD, "fixed_span": VEC2, "moving_span": VEC2}),
    ("losses.orientation_error", losses.orientation_error, {"rotation": jnp.eye(3), "target": jnp.eye(3)},
     {"rotation": MAT33, "target": MAT33}),
    ("losses.position_error", losses.position_error, {"point": jnp.zeros(3), "target": jnp.ones(3)},
     {"point": ANY_REAL_ARRAY + [jnp.zeros(2)], "target": ANY_REAL_ARRAY + [jnp.zeros(2), jnp.zeros((1, 3))]}),
    ("losses.smoothness", losses.smoothness, {"control_points": jnp.zeros((3, 2))},
     {"control_points": array((2, 2), (4,))}),
    ("losses.net_rotation", losses.net_rotation, {"trajectory": TRAJ, "target": jnp.eye(3)},
     {"trajectory": TRAJECTORY_BAD, "target": MAT33}),
    # examples
    ("examples.disk_on_plane", examples.disk_on_plane, {}, {"radius": POSITIVE, "curvature": REAL}),
    ("examples.disk_on_plane_closed_form", examples.disk_on_plane_closed_form,
     {"radius": 1.0, "curvature": 0.5, "s": 0.3},
     {"radius": POSITIVE, "curvature": REAL, "s": ANY_REAL_ARRAY, "sigma": REAL}),
    ("examples.viviani_paraboloid", examples.viviani_paraboloid, {}, {"radius": POSITIVE, "v0": REAL}),
    ("examples.viviani_paraboloid_closed_form", examples.viviani_paraboloid_closed_form,
     {"radius": 1.0, "v0": 0.5, "theta": 0.3, "u": 0.2},
     {"radius": POSITIVE, "v0": REAL, "theta": ANY_REAL_ARRAY, "u": ANY_REAL_ARRAY}),
    ("examples.sphere_on_torus", examples.sphere_on_torus, {},
     {"major_radius": POSITIVE, "minor_radius": POSITIVE, "radius": POSITIVE}),
    ("examples.paper_examples", examples.paper_examples, {"steps": 2},
     {"disk_radius": POSITIVE, "curvature": REAL, "cylinder_radius": POSITIVE, "v0": REAL, "duration": REAL,
      "steps": static_int(), "substeps": static_int(), **STATIONS}),
    ("examples.plate_ball", examples.plate_ball, {"steps": 2, "check_steps": 2},
     {"turn": REAL + [0.0, NAN], "radius": POSITIVE, "steps": static_int(), "degree": static_int(3),
      "ball_colatitude": REAL, "check_steps": static_int()}),
]

CASES = [(name, fn, valid, arg, bad) for name, fn, valid, spec in TABLE for arg, values in spec.items()
         for bad in values]


def _id(value):
    """A test id that is the same in every process (xdist workers must collect the same ids)."""
    text = repr(value) if not isinstance(value, jax.Array) else f"array{value.shape}{value.dtype}"
    text = re.sub(r" at 0x[0-9a-f]+", "", text)  # default reprs carry a memory address
    return re.sub(r"\s+", "", text)[:30]


def _assert_names(message, arg):
    assert re.search(rf"`{arg}(\.\w+)*`", message), f"the message does not name `{arg}`: {message}"
    assert re.search(r"\b(must|expected)\b", message), f"the message does not say what was expected: {message}"


@pytest.mark.parametrize("name, fn, valid, arg, bad", CASES,
                         ids=[f"{name}-{arg}-{i}-{_id(bad)}" for i, (name, _, _, arg, bad) in enumerate(CASES)])
def test_bad_argument_is_named(name, fn, valid, arg, bad, saved):
    with pytest.raises((TypeError, ValueError)) as info:
        fn(**_with_file({**valid, arg: bad}, saved))
    _assert_names(str(info.value), arg)


# Rows whose valid call integrates, expands or fits (it would compile a drive: their own tests run them);
# partner_*'s TRAJ is only consistent enough for the argument checks.
COMPILES = {"arc_length_inverse", "paired_states", "roll", "rolling_errors", "roll_forward", "roll_along",
            "partner_rates", "partner_curve", "motion_derivatives", "point_derivatives", "forward_derivatives",
            "forward_point_derivatives", "fit", "examples.paper_examples"}
VALID = [(name, fn, valid) for name, fn, valid, _ in TABLE if name not in COMPILES]


@pytest.mark.parametrize("name, fn, valid", VALID, ids=[f"{name}-{i}" for i, (name, _, _) in enumerate(VALID)])
def test_valid_call_passes(name, fn, valid, saved):
    """The rest of each bad call is valid: a case fails because of its bad value alone."""
    fn(**_with_file(valid, saved))


def test_every_argument_of_every_public_function_is_walked():
    walked = {(name, arg) for name, _, _, spec in TABLE for arg in spec}
    missing = [f"{qualified}({param})" for qualified, fn in FUNCTIONS for param in inspect.signature(fn).parameters
               if (qualified.removeprefix("rolljax."), param) not in walked]
    assert not missing, f"arguments without bad-value cases: {missing}"


def test_named_under_jit():
    """Type and shape errors are raised at trace time, so they name the argument under jit too."""
    with pytest.raises(TypeError) as info:
        jax.jit(lambda s: rolljax.angular_velocity(DISK, s, "fast"))(jnp.zeros(2))
    _assert_names(str(info.value), "sigma")
    with pytest.raises(ValueError) as info:
        jax.jit(lambda w: rolljax.roll_forward(PLANE, BALL, CONTACT_POINT, w, 1.0, 2))(jnp.zeros(2))
    _assert_names(str(info.value), "omega")
    with pytest.raises(TypeError) as info:
        jax.jit(lambda s: rolljax.angular_velocity(DISK, s > 0, 1.0))(jnp.zeros(2))  # a bool state
    _assert_names(str(info.value), "state")
