"""Bad input gets an error that names the argument and what was expected."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rolljax
from rolljax import examples, paths, surfaces


def _good_point(t):
    return jnp.stack([jnp.cos(t), jnp.sin(t), 0 * t])


def _up(t):
    return jnp.array([0.0, 0.0, 1.0])


def test_point_wrong_shape():
    bad = rolljax.Curve(lambda t: jnp.stack([t, t]), _up)
    with pytest.raises(ValueError, match=r"`point` must return an array of shape \(3,\), got shape \(2,\)"):
        rolljax.invariants(bad, 0.1)
    with pytest.raises(ValueError, match=r"`point` must return an array of shape \(3,\)"):
        jax.jit(lambda t: rolljax.invariants(bad, t))(0.1)


def test_normal_wrong_shape():
    bad = rolljax.Curve(_good_point, lambda t: jnp.zeros(2))
    with pytest.raises(ValueError, match=r"`normal` must return an array of shape \(3,\), got shape \(2,\)"):
        rolljax.darboux_frame(bad, 0.1)


def test_path_wrong_shape():
    curve = rolljax.curve_on_surface(surfaces.sphere(1.0), lambda t: jnp.stack([t, t, t]))
    with pytest.raises(ValueError, match=r"`path` must return an array of shape \(2,\), got shape \(3,\)"):
        rolljax.invariants(curve, 0.5)
    with pytest.raises(ValueError, match=r"`path` must return"):
        jax.jit(jax.vmap(lambda t: rolljax.invariants(curve, t)))(jnp.ones(3))


def test_surface_wrong_shape_and_not_callable():
    with pytest.raises(TypeError, match=r"`surface` must be callable, got float"):
        rolljax.curve_on_surface(1.0, paths.line([0, 0], [1, 0]))
    with pytest.raises(TypeError, match=r"`path` must be callable"):
        rolljax.curve_on_surface(surfaces.plane(), [0, 1])
    with pytest.raises(TypeError, match=r"`point` must be callable"):
        rolljax.Curve(3, _up)
    with pytest.raises(TypeError, match=r"`f` must be callable"):
        rolljax.curve_on_implicit(None, _good_point)
    curve = rolljax.curve_on_surface(lambda uv: uv, paths.line([0, 0], [1, 0]))
    with pytest.raises(ValueError, match=r"`surface` must return an array of shape \(3,\), got shape \(2,\)"):
        rolljax.invariants(curve, 0.0)
    with pytest.raises(TypeError, match=r"`fixed` must be a rolljax.Curve, got function"):
        rolljax.Contact(_good_point, rolljax.Curve(_good_point, _up))
    with pytest.raises(TypeError, match=r"`contact` must be a rolljax.Contact"):
        rolljax.angular_velocity("contact", [0.0, 0.0], 1.0)
    with pytest.raises(TypeError, match=r"`curve` must be a rolljax.Curve"):
        rolljax.invariants(_good_point, 0.0)


def test_state_wrong_shape():
    contact = examples.disk_on_plane(1.0, 0.5)
    for bad in ([0.0], [0.0, 0.0, 0.0], [[0.0, 0.0]]):
        with pytest.raises(ValueError, match=r"`state` must have shape \(2,\)"):
            rolljax.angular_velocity(contact, bad, 1.0)
    with pytest.raises(ValueError, match=r"`state0` must have shape \(2,\)"):
        rolljax.roll(contact, [0.0], 1.0, 1.0, 10)
    with pytest.raises(ValueError, match=r"`sigma` must be a scalar"):
        rolljax.angular_velocity(contact, [0.0, 0.0], jnp.ones(2))
    with pytest.raises(ValueError, match=r"`t` must be a scalar"):
        rolljax.invariants(contact.fixed, jnp.ones(3))
    with pytest.raises(ValueError, match=r"`point` must have shape \(3,\)"):
        rolljax.point_velocity(contact, [0.0, 0.0], 1.0, jnp.ones(2))
    with pytest.raises(ValueError, match=r"`steps` must be a Python int >= 1"):
        rolljax.roll(contact, [0.0, 0.0], 1.0, 1.0, 0)
    with pytest.raises(ValueError, match=r"`sigma\(t\)` must return a scalar"):
        rolljax.roll(contact, [0.0, 0.0], lambda t: jnp.ones(2), 1.0, 3)


def test_static_integer_arguments():
    """Every static int argument refuses bools, floats and values below its minimum, by name."""
    contact = examples.disk_on_plane(1.0, 0.5)
    calls = {
        "steps": lambda v: rolljax.roll(contact, [0.0, 0.0], 1.0, 1.0, v),
        "substeps": lambda v: rolljax.roll(contact, [0.0, 0.0], 1.0, 1.0, 4, substeps=v),
        "panels": lambda v: rolljax.arc_length(contact.fixed, 0.0, 1.0, panels=v),
        "iterations": lambda v: rolljax.arc_length_inverse(contact.fixed, 0.0, 0.5, iterations=v),
        "degree": lambda v: paths.bspline(jnp.zeros((5, 2)), degree=v),
        "chunk": lambda v: rolljax.fit(lambda p: jnp.sum(p**2), jnp.ones(2), steps=2, chunk=v),
    }
    for name, call in calls.items():
        for bad in (True, 2.0, 0, np.bool_(True)):
            with pytest.raises(ValueError, match=rf"`{name}` must be a Python int >= 1 \(it is static\)"):
                call(bad)
    assert rolljax.arc_length(contact.fixed, 0.0, 1.0, panels=np.int64(4)).shape == ()  # numpy ints pass
    with pytest.raises(ValueError, match=r"`order` must be a Python int >= 0 \(it is static\), got False"):
        rolljax.motion_derivatives(contact, [0.0, 0.0], 1.0, False)


def test_bad_parameters():
    with pytest.raises(ValueError, match=r"`radius` must be a positive number, got -1.0"):
        surfaces.sphere(-1.0)
    with pytest.raises(ValueError, match=r"`radius` must be a positive number"):
        examples.disk_on_plane(-2.0, 0.1)
    with pytest.raises(ValueError, match=r"`minor_radius` must be a positive number, got 0"):
        surfaces.torus(1.0, 0)
    with pytest.raises(ValueError, match=r"`orientation` must be \+1 or -1, got 2"):
        rolljax.curve_on_surface(surfaces.plane(), paths.line([0, 0], [1, 0]), orientation=2)
    with pytest.raises(ValueError, match=r"`direction` must be nonzero"):
        paths.line([0, 0], [0, 0])
    with pytest.raises(ValueError, match=r"`control_points` must have shape \(n \+ 1, m \+ 1, 3\)"):
        surfaces.bezier_patch(jnp.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"`control_points` must have shape \(n \+ 1, 2\)"):
        paths.bezier(jnp.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"`center` must have shape \(3,\)"):
        surfaces.sphere(1.0, center=(0.0, 0.0))
    # a traced radius is not checked (documented), and still differentiates
    assert np.isfinite(jax.grad(lambda r: rolljax.invariants(rolljax.curve_on_surface(surfaces.sphere(r), paths.line([1.0, 0.0], [0.0, 1.0])), 0.0).kn)(2.0))


def test_pole_of_the_sphere_chart():
    """At the pole u = 0 of the latitude-longitude chart S_v vanishes: the normal is degenerate.

    Eager calls raise a ValueError that says so; under jit the result is NaN (documented),
    and a batch with a pole in it has finite values (and gradients) everywhere else.
    """
    ball = surfaces.sphere(1.0)
    through_pole = rolljax.curve_on_surface(ball, paths.line([0.0, 0.0], [1.0, 0.5]))
    with pytest.raises(ValueError, match=r"`curve.normal` is degenerate at t=0.0"):
        rolljax.invariants(through_pole, 0.0)
    ts = jnp.array([0.0, 0.3, 0.6])
    inv = jax.jit(jax.vmap(lambda t: rolljax.invariants(through_pole, t)))(ts)
    assert np.all(np.isnan(np.asarray(inv.kn)[0]))
    np.testing.assert_allclose(inv.kn[1:], -1.0, rtol=1e-12)  # outward normal on the unit sphere
    g = jax.grad(lambda r: jnp.sum(jax.vmap(lambda t: rolljax.invariants(rolljax.curve_on_surface(surfaces.sphere(r), paths.line([0.0, 0.0], [1.0, 0.5])), t).kn)(ts[1:])))(1.0)
    assert np.isfinite(g)
    contact = rolljax.Contact(through_pole, examples.disk_on_plane(1.0, 0.0).moving)
    with pytest.raises(ValueError, match=r"`contact.fixed.normal` is degenerate"):
        rolljax.angular_velocity(contact, [0.0, 0.0], 1.0)


def test_zero_speed():
    stalled = rolljax.Curve(lambda t: jnp.stack([t**2, t**3, 0 * t]), _up)
    with pytest.raises(ValueError, match=r"`curve` has zero speed at t=0.0"):
        rolljax.darboux_frame(stalled, 0.0)
    assert np.isfinite(np.asarray(rolljax.invariants(stalled, 0.5).kg))
    # under jit: NaN at the stalled point only
    kg = jax.jit(jax.vmap(lambda t: rolljax.invariants(stalled, t).kg))(jnp.array([0.0, 0.5]))
    assert np.isnan(kg[0]) and np.isfinite(kg[1])
    # roll stops with an error naming the sample, instead of returning NaN
    contact = rolljax.Contact(stalled, examples.disk_on_plane(1.0).moving)
    with pytest.raises(ValueError, match=r"the motion is not finite from sample 0 \(t = 0.0"):
        rolljax.roll(contact, [0.0, 0.0], 1.0, 1.0, 10)


def test_normal_not_perpendicular():
    bad = rolljax.Curve(_good_point, lambda t: jnp.stack([jnp.cos(t), jnp.sin(t) + 1.0, 1.0 + 0 * t]))
    with pytest.raises(ValueError, match=r"`curve.normal` is not perpendicular to the tangent"):
        rolljax.invariants(bad, 0.3)


def test_implicit_degenerate_gradient():
    cone = rolljax.curve_on_implicit(lambda x: x[0] ** 2 + x[1] ** 2 - x[2] ** 2, lambda t: jnp.stack([t, 0 * t, t]))
    with pytest.raises(ValueError, match=r"degenerate at t=0.0"):
        rolljax.invariants(cone, 0.0)
    with pytest.raises(ValueError, match=r"`f` must return a scalar"):
        rolljax.invariants(rolljax.curve_on_implicit(lambda x: x, _good_point), 0.0)
