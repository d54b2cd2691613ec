r"""What every drive shares: its time-function inputs, step options and chart flags.

A drive prescribes the motion (a pair of contact curves with a speed, B's angular velocity,
a path on A with a spin, a slip) and supplies its state's rates and B's pose; the
integrator is :func:`rolljax._integrator.fixed_step.integrate`.  This module holds the argument handling
they have in common and the flag that marks a chart singularity along a motion.
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._contact.point import _chart_message
from .._geometry.surface import LocalGeometry, is_implicit, local_geometry
from .._geometry.vector import dot

Array = jax.Array

OMEGA_COORDINATES = ("fixed", "contact")


def continuity(normals: Array, regular: Array) -> Array:
    """``(n,)`` bool: True while every sample so far is regular and no normal reversed between samples."""
    turned = jnp.concatenate([jnp.zeros((1,), bool), dot(normals[1:], normals[:-1]) <= 0])
    bad = ~regular | turned
    return jnp.cumsum(bad) == 0


def chart_ok(g: LocalGeometry) -> Array:
    """A sample's chart is usable: regular, and ``sigma_min / sigma_max`` of ``[S_u, S_v]`` above ``sqrt(eps)``.

    Coordinate rates are the frame components amplified by up to ``1 / conditioning``, so below
    ``sqrt(eps)`` (1.5e-8 in float64) they keep less than half the digits: a contact at or next
    to a pole (where a chart's state can also stall, the rates there being undefined).
    """
    # a NaN conditioning (a non-finite state) is left to the non-finite checks
    return g.regular & ~(g.conditioning <= np.sqrt(_checks.machine_eps(g.conditioning.dtype)))


def _on_chart(g: LocalGeometry) -> bool:
    """Whether ``g`` is a chart's geometry (``uv`` coordinates) rather than a level set's (the point)."""
    return g.jac.shape[-1] == 2


def stage_ok(first: tuple[LocalGeometry, LocalGeometry], stage: tuple[LocalGeometry, LocalGeometry]) -> Array:
    """For the integrator's ``stage_ok``: both charts usable at an RK4 stage, neither chart's normal reversed
    since the step's first stage (a stage that steps over a pole, which the samples alone may not show).

    A level set has no pole: its normal is ``grad f / |grad f|`` of the point, so only a vanishing gradient
    makes it unusable; its normal may turn by any angle between stages of a long step.
    """
    ok = jnp.ones((), bool)
    for g0, g in zip(first, stage):
        ok = ok & chart_ok(g)
        if _on_chart(g):
            ok = ok & ~(dot(g0.frame[:, 2], g.frame[:, 2]) <= 0)
    return ok


def regular_samples(ga: LocalGeometry, gb: LocalGeometry, steps_ok: Array | None = None) -> Array:
    """Both charts usable and both normals continuous, from the first sample on (see ForwardTrajectory).

    ``steps_ok`` (from the integrator, :func:`stage_ok`) marks the samples after a step whose stages
    went wrong.
    """
    ok = jnp.ones(ga.regular.shape, bool)
    for g in (ga, gb):
        # a reversed normal between samples is a chart stepping over a pole; a level set's may turn freely
        ok = ok & (continuity(g.frame[..., 2], chart_ok(g)) if _on_chart(g) else jnp.cumsum(~chart_ok(g)) == 0)
    if steps_ok is None:
        return ok
    after_bad_step = jnp.concatenate([jnp.zeros((1,), bool), ~steps_ok[:-1]])
    return ok & (jnp.cumsum(after_bad_step) == 0)


def check_steps(steps: int, substeps: int) -> None:
    _checks.static_int(steps, "steps")
    _checks.static_int(substeps, "substeps")


def time_function(value: object, name: str, shape: tuple[int, ...]) -> Callable[[Array], Array]:
    """A callable of time checked to return ``shape`` (messages name ``name(t)``), or a constant made into one."""
    if callable(value):
        what = f"{name}(t)"

        def fn(t: Array) -> Array:
            return _checks.check_output_shape(value(t), shape, what).astype(t.dtype)

        return fn
    _, arr = _checks.split_time_function(value, name, shape, jnp.result_type(float))
    return lambda t: arr.astype(t.dtype) + jnp.zeros(shape, t.dtype)


def raise_if_chart_singular(time: Array, regular: Array | np.ndarray, normal: Array, rotation: Array, fixed: Array,
                            moving: Array, surfaces: tuple, orientations: tuple[int, int]) -> None:
    """Eager: raise naming the chart (A's or B's) that became singular at the first irregular sample.

    The culprit is the surface whose chart is not usable there (:func:`chart_ok`) or whose
    normal reversed since the previous sample (B's normal in B's coordinates is ``R^T n``).
    """
    regular = np.asarray(regular)
    if regular.all():
        return
    i = int(np.argmax(~regular))
    n_a = np.asarray(normal)
    n_b = np.einsum("nji,nj->ni", np.asarray(rotation), n_a)
    culprits = []  # (clearly singular at sample i, conditioning there, name, coordinates)
    for k, (which, coordinates, n) in enumerate((("fixed_surface", fixed, n_a), ("moving_surface", moving, n_b))):
        if is_implicit(surfaces[k]):
            continue
        g = local_geometry(surfaces[k], jnp.asarray(coordinates[i]), orientations[k], which)
        reversed_ = i > 0 and float(np.dot(n[i], n[i - 1])) <= 0
        clear = not bool(chart_ok(g)) or not np.all(np.isfinite(n[i])) or reversed_
        culprits.append((not clear, float(np.nan_to_num(g.conditioning, nan=0.0)), which, coordinates))
    if not culprits:  # two level sets: regular is False only where a gradient vanished
        raise ValueError(
            f"the gradient of `fixed_surface.f` or `moving_surface.f` vanished at sample {i}, t = {float(time[i])!r} "
            "(a singular point of the level set, where it has no normal): roll away from it, or use a function "
            "whose gradient does not vanish on its zero set."
        )
    # the chart seen to fail at the sample, else (it failed at a stage between samples) the worse conditioned
    _, _, name, uv = min(culprits, key=lambda c: c[:2])
    where = (f" (reached at sample {i}, t = {float(time[i])!r}: the chart's Jacobian lost rank or its normal "
             "reversed there)")
    raise ValueError(_chart_message(name, np.asarray(uv[i]), where))
