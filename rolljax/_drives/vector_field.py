r"""Every drive's state ODE as a vector field in diffrax's form ``f(t, y, args)``.

:func:`rolljax.roll`, :func:`rolljax.roll_forward` and :func:`rolljax.roll_along` integrate their
state with fixed-step RK4, or to a tolerance with a Dormand-Prince pair (``rtol``/``atol``).  The
same right-hand sides are public here, so that any ODE solver that takes ``f(t, y, args)``
(diffrax's ``ODETerm``) runs the motion with its other solvers, dense output, events and adjoints;
``docs/diffrax.md`` gives the recipe.

Each constructor returns a :class:`VectorField` ``(rates, trajectory, project)``:

* ``rates(t, y, args)`` (also the field itself, ``field(t, y, args)``) is ``dy/dt``, a pytree of
  the same structure as ``y``;
* ``trajectory(ts, ys, args)`` turns states sampled at times ``ts`` (leading axis, as diffrax's
  ``sol.ts``, ``sol.ys``) into the drive's trajectory type with every field (B's pose, omega,
  both contact points, the normal, ...);
* ``project(t, y, args)`` is one projection step towards the constraint set, the drive's after each
  step (the identity where there is no constraint): the distance to the set is squared, not zeroed.

**States.**  ``roll``: ``y = [t_fixed, t_moving]`` ``(2,)``.  ``roll_forward`` and ``roll_along`` on
two charts: ``y`` is a :class:`~rolljax.ContactPoint` ``(uv_fixed, uv_moving, angle)``; chart-free
(an :class:`~rolljax.ImplicitSurface`, or a rotation instead of an angle): ``y`` is an
:class:`~rolljax.AmbientContact` ``(point_fixed, point_moving, rotation)``.  The field dispatches on
the type of ``y``, so a state is a contact that :func:`rolljax.relative_curvature` and
:func:`rolljax.contact_pose` take as it is (in an event's condition, for example).  In
``roll_along`` the path fixes A's contact; ``uv_fixed`` (``point_fixed``) is integrated from the
path's rate, so it equals ``fixed_path(t)`` to the solver's tolerance, and the rates read A's
geometry at ``fixed_path(t)`` itself.

**Inputs and ``args``.**  The drive's input (``sigma``, ``omega``, ``spin``) is a constant, a
function ``fn(t, args)``, or ``None``: then ``args`` is its (constant) value.  The slip is a
constant or a function; ``None`` is no slip, as in :func:`rolljax.roll_forward`.  Values
that change between solves go in ``args``, so one compiled solve serves them all.

**The chart-free drive is a DAE.**  Its state must stay on the constraint set: both points on
their surfaces, ``R`` a rotation with ``R n_B = n_A``.  The exact flow keeps it there, a solver
only to its tolerance; :func:`rolljax.roll_forward` projects after every step.  ``project`` is that
projection step: three Newton steps put each point on its surface, three Newton-Schulz steps
``R <- R (3 I - R^T R) / 2`` take ``R`` to SO(3) (each squares the distance), and the smallest rotation
turns ``R n_B`` onto ``n_A`` (left out when they are more than 120 degrees apart: that is not a
drift).  A drift of ``R`` off SO(3) of up to about 1e-2 is left at rounding.  ``trajectory``
applies it to every sample, and ``stabilization = lambda > 0`` adds ``lambda (project(y) - y)``
to the rates (zero on the constraint set, so the motion is unchanged there; off it a small
departure decays like ``exp(-lambda t)``).  ``lambda`` is a concrete number, fixed when the field is built.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Callable, Generic, TypeVar, cast

import jax
import jax.numpy as jnp

from .. import _checks
from .._contact.curve_pair import Contact, as_contact, kinematics_unchecked
from .._contact.point import AmbientContact, ContactPoint, Surface, _check_surfaces
from .._geometry.surface import LocalGeometry, coordinate_size, is_implicit
from .._trajectories.types import ForwardTrajectory, Motion
from .along_curves import Trajectory, state_rates
from .ambient import _motion, _Out, _projector, along_evaluate, along_put_back, ambient_evaluate, path_on_fixed
from .common import OMEGA_COORDINATES, continuity
from .forward import _along_problem, _Rates, _trajectory, forward_evaluate

Array = jax.Array
PyTree = Any

_ARGS = "args"  # marks an input read from ``args``

_tree = jax.tree_util


_T = TypeVar("_T", bound="Trajectory | ForwardTrajectory | Motion")  # what the field's trajectory gives


@dataclasses.dataclass(frozen=True)
class VectorField(Generic[_T]):
    """A drive's state ODE, ``dy/dt = rates(t, y, args)``, with the way back to its trajectory.

    Calling the field is calling ``rates``: ``diffrax.ODETerm(field)`` takes it as it is, and so do
    ``jax.jit``, ``jax.vmap`` and ``jax.grad``.  Not a pytree: under ``jit`` (diffrax's
    ``filter_jit`` included) it is static, hashed by its three functions, so one field object
    keys one compilation; what changes between solves goes in ``args``.

    Attributes:
        rates: ``rates(t, y, args) -> dy/dt``, a pytree of the structure of ``y``; jitted,
            vmapped and differentiated like any JAX function.
        trajectory: ``trajectory(ts, ys, args=None)``: the drive's trajectory (``Trajectory``,
            ``ForwardTrajectory`` or ``Motion``) at times ``ts`` ``(n,)`` from states ``ys`` with a
            leading axis ``n`` (diffrax's ``sol.ts``, ``sol.ys``).  Chart-free states are projected
            first.  ``regular`` compares consecutive samples only (no solver stages are seen), and
            the integrator's fields (``steps_accepted``, ``steps_rejected``, ``error_estimate``) are None.
        project: ``project(t, y, args=None)``: one projection step of ``y`` towards its constraint
            set, the drive's after each step (Newton steps of the points onto their surfaces,
            three Newton-Schulz steps of ``R`` onto SO(3), each squaring the distance, then
            ``R n_B`` turned onto ``n_A``); apply it again for a drift larger than about 1e-2;
            the identity for ``roll`` and for chart states.
    """

    rates: Callable[[Array, PyTree, PyTree], PyTree]
    trajectory: Callable[..., _T]
    project: Callable[..., PyTree]

    def __call__(self, t: Array, y: PyTree, args: PyTree = None) -> PyTree:
        return self.rates(t, y, args)


# ----------------------------------------------------------------------------- inputs


def _input(value: Any, name: str, shape: tuple[int, ...], none: str = "read from args") -> tuple[Any, Array]:
    """``(spec, constant)``: ``spec`` is ``_ARGS`` (``value`` is None), the callable, or None (a constant).

    ``none`` says what None means; anything but ``"read from args"`` makes None the constant zero (the
    slip: None is no slip, as in :func:`rolljax.roll_forward`).
    """
    if value is None:
        return (_ARGS if none == "read from args" else None), jnp.zeros(shape)
    if callable(value):
        return value, jnp.zeros(shape)
    expected = f"None ({none}), a function fn(t, args) or " + (
        "a real number" if shape == () else f"an array of shape {shape}")
    arr = _checks.as_real_array(value, name, expected)
    if arr.shape != shape:
        raise ValueError(f"`{name}` must be {expected}, got shape {arr.shape}.")
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        arr = arr.astype(jnp.result_type(float))
    return None, arr


def _value(spec: Any, constant: Array, t: Array, args: PyTree, name: str, shape: tuple[int, ...],
           dtype: Any) -> Array:
    """The input's value at time ``t`` (messages name ``args`` or ``name(t, args)``)."""
    if spec is None:
        return constant.astype(dtype)
    if spec == _ARGS:
        what = "a real number" if shape == () else f"an array of shape {shape}"
        arr = _checks.as_real_array(args, "args", f"{what}, the value of `{name}` (given as None)")
        if arr.shape != shape:
            raise ValueError(f"`args` must be {what}, the value of `{name}` (given as None), got shape {arr.shape}.")
        return arr.astype(dtype)
    return _checks.check_output_shape(spec(t, args), shape, f"{name}(t, args)").astype(dtype)


def _dtype(y: PyTree) -> Any:
    return jnp.result_type(*_tree.tree_leaves(y))


def _stabilize(rates: PyTree, y: PyTree, projected: PyTree, stabilization: Array) -> PyTree:
    return _tree.tree_map(lambda r, a, b: r + stabilization * (b - a), rates, y, projected)


def _check_samples(ts: Any, ys: PyTree, name: str = "ys") -> Array:
    ts = _checks.check_array_shape(ts, "ts", (None,))
    for leaf in _tree.tree_leaves(ys):
        if jnp.ndim(leaf) == 0 or jnp.shape(leaf)[0] != ts.shape[0]:
            raise ValueError(f"`{name}` must have a leading axis of len(ts) = {ts.shape[0]} on every leaf (the "
                             f"samples, as diffrax's sol.ys), got a leaf of shape {jnp.shape(leaf)}.")
    return ts


# ----------------------------------------------------------------------------- roll


@functools.partial(jax.jit, static_argnums=(0, 1))
def _roll_rates(contact: Contact, sigma: Any, t: Array, y: Array, args: PyTree, constant: Array) -> Array:
    g = _value(sigma, constant, t, args, "sigma", (), y.dtype)
    return state_rates(contact, lambda _: g, t, y)


@functools.partial(jax.jit, static_argnums=(0, 1))
def _roll_trajectory(contact: Contact, sigma: Any, ts: Array, ys: Array, args: PyTree,
                     constant: Array) -> Trajectory:
    ts = ts.astype(ys.dtype)
    sigmas = jax.vmap(lambda t: _value(sigma, constant, t, args, "sigma", (), ys.dtype))(ts)
    kin = jax.vmap(lambda s, g: kinematics_unchecked(contact, s, g))(ys, sigmas)
    fa, fb = kin.frame_fixed, kin.frame_moving
    ones = jnp.ones(ts.shape, bool)
    regular = continuity(fa.e3, ones) & continuity(fb.e3, ones)
    return Trajectory(time=ts, state=ys, rotation=kin.rotation, translation=kin.translation, omega=kin.omega,
                      sigma=sigmas, point_fixed=fa.point, point_moving=fb.point, normal=fa.e3, regular=regular,
                      direction=fa.e1)


def roll_vector_field(contact: Contact, sigma: Any = None) -> VectorField[Trajectory]:
    r"""The state ODE of :func:`rolljax.roll` as a vector field ``f(t, y, args)`` (diffrax's form).

    .. math:: \frac{dy}{dt} = \sigma(t)\,\big[1/|L_t(t_A)|,\ 1/|L'_t(t_B)|\big],\qquad y = [t_A, t_B],

    the no-slip pairing ``s = s'`` (the equation of :func:`rolljax.roll`).  ``field.trajectory``
    gives B's pose and omega (16) at the solver's samples, the same :class:`~rolljax.Trajectory`
    as :func:`rolljax.roll`.  Recipe: ``docs/diffrax.md``.

    Args:
        contact: a :class:`~rolljax.Contact`.
        sigma: the rolling speed ``ds/dt``: ``None`` (default: ``args`` is sigma, a number, so one
            compiled solve serves every speed), a number, or a function ``sigma(t, args) -> ()``.

    Returns:
        A :class:`VectorField`; ``y`` is the state ``(2,)``, ``rates`` its derivative ``(2,)``.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> field = rolljax.roll_vector_field(rolljax.examples.disk_on_plane(1.0, 0.5))
        >>> [round(float(x), 6) for x in field(0.0, jnp.array([0.3, 0.3]), 2.0)]  # arc-length curves: sigma
        [2.0, 2.0]
        >>> traj = field.trajectory(jnp.array([0.0]), jnp.zeros((1, 2)), 2.0)
        >>> [round(float(x), 6) + 0.0 for x in traj.translation[0]]  # the disk's centre 1 above the origin
        [0.0, 0.0, 1.0]
    """
    as_contact(contact)
    spec, constant = _input(sigma, "sigma", ())

    def rates(t: Array, y: Array, args: PyTree = None) -> Array:
        y = _checks.as_state(y, "y")
        return _checks.call_cached(_roll_rates, (0, 1), contact, spec, jnp.asarray(t, y.dtype), y, args,
                                   constant)

    def trajectory(ts: Array, ys: Array, args: PyTree = None) -> Trajectory:
        ts = _check_samples(ts, ys)
        ys = _checks.check_array_shape(ys, "ys", (ts.shape[0], 2))
        return _checks.call_cached(_roll_trajectory, (0, 1), contact, spec, ts, ys, args, constant)

    def project_state(t: Array, y: Array, args: PyTree = None) -> Array:
        return _checks.as_state(y, "y")

    return VectorField(rates, trajectory, project_state)


# ----------------------------------------------------------------------------- roll_forward


def _chart_state(y: ContactPoint) -> Array:
    return jnp.concatenate([y.uv_fixed, y.uv_moving, jnp.reshape(y.angle, (1,))])


def _check_state(y: Any, fixed_surface: Surface, moving_surface: Surface) -> ContactPoint | AmbientContact:
    """``y`` as a ContactPoint (two charts) or an AmbientContact, with float leaves of the right shapes."""
    if isinstance(y, AmbientContact):
        a = _checks.check_array_shape(y.point_fixed, "y.point_fixed", (coordinate_size(fixed_surface),))
        b = _checks.check_array_shape(y.point_moving, "y.point_moving", (coordinate_size(moving_surface),))
        r = _checks.check_array_shape(y.rotation, "y.rotation", (3, 3))
        return AmbientContact(a, b, r)
    if isinstance(y, ContactPoint):
        for surface, name in ((fixed_surface, "fixed_surface"), (moving_surface, "moving_surface")):
            if is_implicit(surface):
                raise TypeError(f"`y` must be a rolljax.AmbientContact when `{name}` is a rolljax.ImplicitSurface "
                                "(a ContactPoint's angle is measured from a chart's S_u), got a ContactPoint.")
        a = _checks.check_array_shape(y.uv_fixed, "y.uv_fixed", (2,))
        b = _checks.check_array_shape(y.uv_moving, "y.uv_moving", (2,))
        return ContactPoint(a, b, _checks.as_float_scalar(y.angle, "y.angle"))
    raise TypeError(f"`y` must be a rolljax.ContactPoint (two charts) or a rolljax.AmbientContact (chart-free), "
                    f"got {_checks.describe(y)}.")


def _forward_evaluate(fixed_surface, moving_surface, omega, slip, oa, ob, in_fixed, t, y, args, constants):
    """``(rates as a pytree like y, the drive's per-sample outputs)`` of the forward drive at ``(t, y)``."""
    dtype = _dtype(y)
    w = _value(omega, constants[0], t, args, "omega", (3,), dtype)
    s = _value(slip, constants[1], t, args, "slip", (3,), dtype)
    if isinstance(y, ContactPoint):
        r, ga, gb = forward_evaluate(fixed_surface, moving_surface, oa, ob, in_fixed, y.uv_fixed, y.uv_moving,
                                     y.angle, w, s)
        return ContactPoint(r.d_uv_fixed, r.d_uv_moving, r.d_angle), (r, ga, gb)
    out = ambient_evaluate(fixed_surface, moving_surface, oa, ob, in_fixed, tuple(y), w, s)
    return AmbientContact(*out.rates), out


def _forward_project(fixed_surface, moving_surface, oa, ob, y):
    if isinstance(y, ContactPoint):
        return y
    return AmbientContact(*_projector(fixed_surface, moving_surface, oa, ob)(None, tuple(y)))


_forward_project_jit = jax.jit(_forward_project, static_argnums=(0, 1, 2, 3))


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5, 6))
def _forward_rates_jit(fixed_surface, moving_surface, omega, slip, oa, ob, in_fixed, t, y, args, constants,
                       stabilization):
    rates, _ = _forward_evaluate(fixed_surface, moving_surface, omega, slip, oa, ob, in_fixed, t, y, args,
                                 constants)
    if isinstance(y, AmbientContact) and stabilization is not None:
        rates = _stabilize(rates, y, _forward_project(fixed_surface, moving_surface, oa, ob, y), stabilization)
    return rates


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5, 6))
def _forward_trajectory(fixed_surface, moving_surface, omega, slip, oa, ob, in_fixed, ts, ys, args, constants):
    ts = ts.astype(_dtype(ys))
    ys = jax.vmap(lambda y: _forward_project(fixed_surface, moving_surface, oa, ob, y))(ys)
    _, out = jax.vmap(lambda t, y: _forward_evaluate(fixed_surface, moving_surface, omega, slip, oa, ob, in_fixed,
                                                     t, y, args, constants))(ts, ys)
    if isinstance(ys, ContactPoint):  # then out is forward_evaluate's, else ambient_evaluate's
        rates, ga, gb = cast("tuple[_Rates, LocalGeometry, LocalGeometry]", out)
        return _trajectory(ts, jax.vmap(_chart_state)(ys), ga, gb, rates, None)
    return _motion(ts, ys.rotation, cast(_Out, out), None, ys.point_fixed, ys.point_moving)


def _check_stabilization(stabilization: Any) -> Array | None:
    """The rate as an array, or None for 0 (no projection is traced then).

    Concrete only: the field's functions close over it, so a value traced by an enclosing ``jit``
    would leak out of that trace with the field.
    """
    value = _checks.as_float_scalar(stabilization, "stabilization")
    if not _checks.is_concrete(value):
        raise TypeError("`stabilization` must be a concrete number (the field keeps it), got a traced value: build "
                        "the field outside jax.jit, and put what changes between solves in `args`.")
    if not float(value) >= 0:
        raise ValueError(f"`stabilization` must be a rate >= 0 (1 / time), got {float(value)!r}.")
    if float(value) == 0:
        return None
    return value


def roll_forward_vector_field(fixed_surface: Surface, moving_surface: Surface, omega: Any = None, *,
                              slip: Any = (0.0, 0.0, 0.0), fixed_orientation: int = 1, moving_orientation: int = -1,
                              omega_coordinates: str = "fixed",
                              stabilization: float = 0.0) -> VectorField[ForwardTrajectory | Motion]:
    r"""The contact equations of :func:`rolljax.roll_forward` as a vector field ``f(t, y, args)``.

    On two charts, ``y`` is a :class:`~rolljax.ContactPoint` and

    .. math::
        v = (S_B - S_A)^{-1}(\omega\times n + S_B\,s),\quad
        J_A\,\dot{uv}_A = v,\quad J_B\,\dot{uv}_B = R^\top (v - s),\quad
        \dot\psi = \omega_z + \kappa_B - \kappa_A;

    chart-free, ``y`` is an :class:`~rolljax.AmbientContact` and
    :math:`\dot p_A = v,\ \dot p_B = R^\top (v - s),\ \dot R = [\omega]_\times R` (``docs/forward.md``).
    The field dispatches on the type of ``y``.  Where the relative curvature is singular
    (``rcond <= 1e-10`` in float64) the rates are NaN; an event on
    :func:`rolljax.relative_curvature` of ``y`` stops a solve before it (``docs/diffrax.md``).

    Args:
        fixed_surface: A, a chart ``surface(uv) -> (3,)`` or an :class:`~rolljax.ImplicitSurface`.
        moving_surface: B, likewise.
        omega: B's angular velocity relative to A: ``None`` (default: ``args`` is omega ``(3,)``), a
            constant ``(3,)``, or a function ``omega(t, args) -> (3,)``.
        slip: the slip velocity (A's coordinates): a constant ``(3,)`` (default 0: no slip), a function
            ``slip(t, args) -> (3,)`` (to read it from ``args``: ``lambda t, args: args[...]``), or ``None``,
            no slip, as in :func:`rolljax.roll_forward`.
        fixed_orientation, moving_orientation: the normals' signs, as in :func:`rolljax.roll_forward`.
        omega_coordinates: ``"fixed"`` or ``"contact"``, as in :func:`rolljax.roll_forward`.
        stabilization: ``lambda >= 0`` (1 / time), a concrete number: for chart-free states, adds
            ``lambda (project(y) - y)`` to the rates, which pulls a drifting state back to the
            constraint set (a small departure decays like ``exp(-lambda t)``) and is zero on it.
            Default 0.

    Returns:
        A :class:`VectorField`; ``trajectory`` gives a :class:`~rolljax.ForwardTrajectory` (chart
        states) or a :class:`~rolljax.Motion` (chart-free states).

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces
        >>> field = rolljax.roll_forward_vector_field(surfaces.plane(), surfaces.sphere(1.0))
        >>> c = rolljax.ContactPoint(jnp.zeros(2), jnp.array([jnp.pi / 2, 0.0]), jnp.pi / 2)
        >>> d = field(0.0, c, jnp.array([0.0, 1.0, 0.0]))  # rolling about +y moves the contact along +x
        >>> [round(float(x), 6) + 0.0 for x in d.uv_fixed]
        [1.0, 0.0]
    """
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    if omega_coordinates not in OMEGA_COORDINATES:
        raise ValueError(f"`omega_coordinates` must be one of {OMEGA_COORDINATES}, got {omega_coordinates!r}.")
    in_fixed = omega_coordinates == "fixed"
    omega_spec, omega_c = _input(omega, "omega", (3,))
    slip_spec, slip_c = _input(slip, "slip", (3,), none="no slip")
    lam = _check_stabilization(stabilization)
    static = (fixed_surface, moving_surface, omega_spec, slip_spec, oa, ob, in_fixed)

    def rates(t: Array, y: Any, args: PyTree = None) -> Any:
        y = _check_state(y, fixed_surface, moving_surface)
        dtype = _dtype(y)
        return _checks.call_cached(_forward_rates_jit, tuple(range(7)), *static, jnp.asarray(t, dtype), y, args,
                                   (omega_c, slip_c), None if lam is None else lam.astype(dtype))

    def trajectory(ts: Array, ys: Any, args: PyTree = None) -> ForwardTrajectory | Motion:
        ts = _check_samples(ts, ys)
        jax.eval_shape(lambda y: _check_state(y, fixed_surface, moving_surface), _tree.tree_map(lambda a: a[0], ys))
        return _checks.call_cached(_forward_trajectory, tuple(range(7)), *static, ts, ys, args, (omega_c, slip_c))

    def project_state(t: Array, y: Any, args: PyTree = None) -> Any:
        y = _check_state(y, fixed_surface, moving_surface)
        if isinstance(y, ContactPoint):
            return y
        return _checks.call_cached(_forward_project_jit, (0, 1, 2, 3), fixed_surface, moving_surface, oa, ob, y)

    return VectorField(rates, trajectory, project_state)


# ----------------------------------------------------------------------------- roll_along


def _along_evaluate(fixed_surface, fixed_path, moving_surface, spin, oa, ob, t, y, args, constant):
    dtype = _dtype(y)
    t = jnp.asarray(t, dtype)

    def spin_at(s: Array) -> Array:
        return _value(spin, constant, s, args, "spin", (), dtype)

    if isinstance(y, ContactPoint):
        _, _, _, evaluate = _along_problem(fixed_surface, fixed_path, moving_surface, spin_at, oa, ob)
        r, ga, gb = evaluate(t, jnp.concatenate([y.uv_moving, jnp.reshape(y.angle, (1,))]))
        return ContactPoint(r.d_uv_fixed, r.d_uv_moving, r.d_angle), (r, ga, gb)
    on_a = path_on_fixed(fixed_surface, fixed_path)
    out, dxa = along_evaluate(fixed_surface, on_a, moving_surface, oa, ob, t, (y.point_moving, y.rotation),
                              spin_at(t))
    return AmbientContact(dxa, *out.rates), out


def _along_project(fixed_surface, fixed_path, moving_surface, oa, ob, t, y):
    if isinstance(y, ContactPoint):
        return y
    on_a = path_on_fixed(fixed_surface, fixed_path)
    t = jnp.asarray(t, _dtype(y))
    xb, rotation = along_put_back(fixed_surface, on_a, moving_surface, oa, ob, t, (y.point_moving, y.rotation))
    return AmbientContact(on_a(t), xb, rotation)


_along_project_jit = jax.jit(_along_project, static_argnums=(0, 1, 2, 3, 4))


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5))
def _along_rates_jit(fixed_surface, fixed_path, moving_surface, spin, oa, ob, t, y, args, constant, stabilization):
    rates, _ = _along_evaluate(fixed_surface, fixed_path, moving_surface, spin, oa, ob, t, y, args, constant)
    if isinstance(y, AmbientContact) and stabilization is not None:
        projected = _along_project(fixed_surface, fixed_path, moving_surface, oa, ob, t, y)
        rates = _stabilize(rates, y, projected, stabilization)
    return rates


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3, 4, 5))
def _along_trajectory(fixed_surface, fixed_path, moving_surface, spin, oa, ob, ts, ys, args, constant):
    ts = ts.astype(_dtype(ys))
    ys = jax.vmap(lambda t, y: _along_project(fixed_surface, fixed_path, moving_surface, oa, ob, t, y))(ts, ys)
    _, out = jax.vmap(lambda t, y: _along_evaluate(fixed_surface, fixed_path, moving_surface, spin, oa, ob, t, y,
                                                   args, constant))(ts, ys)
    if isinstance(ys, ContactPoint):  # then out is _along_problem's, else along_evaluate's
        rates, ga, gb = cast("tuple[_Rates, LocalGeometry, LocalGeometry]", out)
        uv_fixed = jax.vmap(path_on_fixed(fixed_surface, fixed_path))(ts)
        full = jnp.concatenate([uv_fixed, ys.uv_moving, ys.angle[:, None]], axis=1)
        return _trajectory(ts, full, ga, gb, rates, None)
    return _motion(ts, ys.rotation, cast(_Out, out), None, ys.point_fixed, ys.point_moving)


def roll_along_vector_field(fixed_surface: Surface, fixed_path: Callable[[Array], Array], moving_surface: Surface,
                            *, spin: Any = 0.0, fixed_orientation: int = 1, moving_orientation: int = -1,
                            stabilization: float = 0.0) -> VectorField[ForwardTrajectory | Motion]:
    r"""The state ODE of :func:`rolljax.roll_along` as a vector field ``f(t, y, args)``.

    The contact moves on A along ``fixed_path(t)``; B's contact moves with :math:`R^\top v` and the
    spin fixes the angle, :math:`\dot\psi = \omega_z + \kappa_B - \kappa_A` (on two charts, ``y`` a
    :class:`~rolljax.ContactPoint`), or :math:`\dot R = [\omega]_\times R` with
    :math:`\omega = n\times((S_B - S_A)v) + \omega_z n` (chart-free, ``y`` an
    :class:`~rolljax.AmbientContact`).  A's part of ``y`` is integrated from the path's rate (it
    equals ``fixed_path(t)`` to the solver's tolerance); the rates use ``fixed_path(t)`` itself.

    Args:
        fixed_surface: A, a chart or an :class:`~rolljax.ImplicitSurface`.
        fixed_path: ``path(t) -> (2,)`` (``(3,)`` points on an implicit A, put back on it), as in
            :func:`rolljax.roll_along`.
        moving_surface: B, a chart or an :class:`~rolljax.ImplicitSurface`.
        spin: :math:`\omega_z`: a number (default 0, pure rolling), a function ``spin(t, args) -> ()``,
            or ``None`` (``args`` is the spin).
        fixed_orientation, moving_orientation: the normals' signs, as in :func:`rolljax.roll_along`.
        stabilization: as in :func:`rolljax.roll_forward_vector_field` (chart-free states).

    Returns:
        A :class:`VectorField`; ``trajectory`` gives a :class:`~rolljax.ForwardTrajectory` (chart
        states, ``uv_fixed`` sampled from the path) or a :class:`~rolljax.Motion`.

    Example:
        >>> import jax.numpy as jnp, rolljax
        >>> from rolljax import surfaces, paths
        >>> field = rolljax.roll_along_vector_field(surfaces.plane(), paths.line([0.0, 0.0], [1.0, 0.0]),
        ...                                         surfaces.sphere(1.0))
        >>> ys = rolljax.ContactPoint(jnp.zeros((1, 2)), jnp.array([[jnp.pi / 2, 0.0]]), jnp.array([jnp.pi / 2]))
        >>> traj = field.trajectory(jnp.array([0.0]), ys)  # one sample
        >>> [round(float(x), 6) + 0.0 for x in traj.omega[0]]  # pure rolling along +x: omega = +y / r
        [0.0, 1.0, 0.0]
    """
    oa, ob = _check_surfaces(fixed_surface, moving_surface, fixed_orientation, moving_orientation)
    _checks.check_callable(fixed_path, "fixed_path")
    spin_spec, spin_c = _input(spin, "spin", ())
    lam = _check_stabilization(stabilization)
    static = (fixed_surface, fixed_path, moving_surface, spin_spec, oa, ob)

    def rates(t: Array, y: Any, args: PyTree = None) -> Any:
        y = _check_state(y, fixed_surface, moving_surface)
        dtype = _dtype(y)
        return _checks.call_cached(_along_rates_jit, tuple(range(6)), *static, jnp.asarray(t, dtype), y, args,
                                   spin_c, None if lam is None else lam.astype(dtype))

    def trajectory(ts: Array, ys: Any, args: PyTree = None) -> ForwardTrajectory | Motion:
        ts = _check_samples(ts, ys)
        jax.eval_shape(lambda y: _check_state(y, fixed_surface, moving_surface), _tree.tree_map(lambda a: a[0], ys))
        return _checks.call_cached(_along_trajectory, tuple(range(6)), *static, ts, ys, args, spin_c)

    def project_state(t: Array, y: Any, args: PyTree = None) -> Any:
        y = _check_state(y, fixed_surface, moving_surface)
        if isinstance(y, ContactPoint):
            return y
        t = _checks.as_float_scalar(t, "t")
        return _checks.call_cached(_along_project_jit, (0, 1, 2, 3, 4), fixed_surface, fixed_path, moving_surface, oa,
                                   ob, t, y)

    return VectorField(rates, trajectory, project_state)
