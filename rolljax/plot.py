"""Small matplotlib helpers for the notebooks and the CLI (optional: ``pip install rolljax[plot]``).

Not a plotting framework: a surface patch, a curve with its Darboux frames, and
the two bodies of a contact at a pose, each drawn on an existing 3-D axes
(``fig.add_subplot(projection="3d")``) and returning what it drew; an animation of
a roll; and the figures of the ``rolljax paper`` and ``rolljax design`` commands
(:func:`paper_figure`, :func:`plate_ball_figure`), written to a file.  matplotlib is
imported lazily, so ``import rolljax`` never needs it.

Colours used throughout: ``e1`` red, ``e2`` green, ``e3`` blue.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from . import _checks, surfaces
from ._geometry.curve import Curve
from ._geometry.frame import Frame, frame_and_invariants
from ._trajectories.types import Trajectory
from .examples import PlateBall, PlateBallCheck, viviani_paraboloid

FRAME_COLORS = ("tab:red", "tab:green", "tab:blue")


def _mpl():
    try:
        import matplotlib
        import matplotlib.pyplot as plt
    except ImportError as err:  # pragma: no cover - exercised only without the extra
        raise ImportError("rolljax.plot needs matplotlib: pip install 'rolljax[plot]'") from err
    return matplotlib, plt


def _apply(pose: tuple[Any, Any] | None, pts: np.ndarray) -> np.ndarray:
    if pose is None:
        return pts
    R, T = (np.asarray(x) for x in pose)
    return pts @ R.T + T


def figure_3d(figsize: tuple[float, float] = (6.0, 5.0)):
    """A new figure with one 3-D axes; returns ``(fig, ax)``."""
    _, plt = _mpl()
    fig = plt.figure(figsize=figsize)
    ax = fig.add_subplot(projection="3d")
    return fig, ax


def _patch_points(surface: Callable, box: jax.Array, n: int) -> jax.Array:
    """``(n, n, 3)``: ``surface`` on an ``n x n`` grid of ``box = (u0, u1, v0, v1)``; traceable."""
    u = jnp.linspace(box[0], box[1], n)
    v = jnp.linspace(box[2], box[3], n)
    uu, vv = jnp.meshgrid(u, v, indexing="ij")
    return jax.vmap(jax.vmap(lambda a, b: surface(jnp.stack([a, b]))))(uu, vv)


# compiled once per (surface, n): a new box (the same surface elsewhere) reuses the program
_patch_points_jit = jax.jit(_patch_points, static_argnums=(0, 2))


def _draw_patch(ax, pts: np.ndarray, pose: tuple[Any, Any] | None, **kwargs):
    """Draw the grid ``pts`` ``(n, m, 3)``, moved by ``pose``, with ``plot_surface``."""
    shape = pts.shape
    pts = _apply(pose, np.asarray(pts).reshape(-1, 3)).reshape(shape)
    style = {"alpha": 0.35, "linewidth": 0, "antialiased": True} | kwargs
    return ax.plot_surface(pts[..., 0], pts[..., 1], pts[..., 2], **style)


def surface_patch(ax, surface: Callable, u_range: Sequence[float], v_range: Sequence[float], n: int = 30,
                  pose: tuple[Any, Any] | None = None, **kwargs):
    """Draw ``surface`` over ``u_range x v_range`` (each ``(lo, hi)``), optionally moved by
    ``pose = (rotation, translation)`` (``x_A = R x_B + T``).  ``kwargs`` go to ``plot_surface``."""
    box = np.array([u_range[0], u_range[1], v_range[0], v_range[1]], dtype=float)
    pts = np.asarray(_checks.call_cached(_patch_points_jit, (0, 2), surface, box, int(n)))
    return _draw_patch(ax, pts, pose, **kwargs)


def _curve_frames(curve: Curve, ts: jax.Array) -> Frame:
    """The Darboux frames of ``curve`` at the parameters ``ts`` ``(n,)``, stacked; traceable."""
    return jax.vmap(lambda t: frame_and_invariants(curve, t)[0])(ts)


_curve_frames_jit = jax.jit(_curve_frames, static_argnums=0)  # once per (curve, number of parameters)


def _draw_curve(ax, frame: Frame, n_frames: int, scale: float, pose: tuple[Any, Any] | None, **kwargs):
    """Draw the points of ``frame`` (stacked, NumPy) and ``n_frames`` of its frames, moved by ``pose``."""
    pts = _apply(pose, np.asarray(frame.point))
    style = {"color": "k", "linewidth": 2.0} | kwargs
    (line,) = ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], **style)
    if n_frames:
        idx = np.linspace(0, len(pts) - 1, n_frames).round().astype(int)
        R = np.eye(3) if pose is None else np.asarray(pose[0])
        for vecs, color in zip((frame.e1, frame.e2, frame.e3), FRAME_COLORS):
            d = np.asarray(vecs)[idx] @ R.T * scale
            ax.quiver(pts[idx, 0], pts[idx, 1], pts[idx, 2], d[:, 0], d[:, 1], d[:, 2], color=color, linewidth=1.5)
    return line


def curve_with_frames(ax, curve: Curve, ts: Sequence[float] | jax.Array, n_frames: int = 0, scale: float = 0.3,
                      pose: tuple[Any, Any] | None = None, **kwargs):
    """Draw ``curve`` at parameters ``ts`` and its Darboux frames at ``n_frames`` of them.

    ``e1`` red, ``e2`` green, ``e3`` blue, each of length ``scale``.  With ``pose``
    the curve (and its frames) are moved to A's coordinates.  Returns the line.  The frames are
    computed by one program per (curve, number of parameters), compiled at the first call.
    """
    values = ts if isinstance(ts, jax.Array) else np.asarray(ts, dtype=float)
    frame = jax.device_get(_checks.call_cached(_curve_frames_jit, (0,), curve, values))
    return _draw_curve(ax, frame, n_frames, scale, pose, **kwargs)


def set_equal_aspect(ax) -> None:
    """Make the 3-D axes' scale equal in x, y and z and label them."""
    limits = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    center = limits.mean(axis=1)
    radius = 0.5 * np.max(limits[:, 1] - limits[:, 0])
    ax.set_xlim3d(center[0] - radius, center[0] + radius)
    ax.set_ylim3d(center[1] - radius, center[1] + radius)
    ax.set_zlim3d(center[2] - radius, center[2] + radius)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def bodies(ax, fixed_surface: Callable, fixed_range: tuple[Sequence[float], Sequence[float]], moving_surface: Callable,
           moving_range: tuple[Sequence[float], Sequence[float]], pose: tuple[Any, Any], n: int = 24,
           fixed_color: str = "tab:gray", moving_color: str = "tab:blue", alpha: float = 0.35):
    """Draw body A's surface patch and body B's patch moved by ``pose`` (``x_A = R x_B + T``).

    ``*_range`` are ``(u_range, v_range)`` parameter boxes.  Returns the two artists.
    """
    a = surface_patch(ax, fixed_surface, *fixed_range, n=n, color=fixed_color, alpha=alpha)
    b = surface_patch(ax, moving_surface, *moving_range, n=n, pose=pose, color=moving_color, alpha=alpha)
    return a, b


def animate(path: str, trajectory, fixed_surface: Callable, fixed_range, moving_surface: Callable, moving_range,
            contact=None, every: int = 1, fps: int = 15, figsize: tuple[float, float] = (6.0, 5.0),
            limits: Sequence[Sequence[float]] | None = None, title: str = "") -> str:
    """Write an animation (GIF via Pillow, or MP4 if ``path`` ends in ``.mp4`` and ffmpeg exists)
    of B rolling on A along ``trajectory`` (a :class:`~rolljax.Trajectory` or anything with
    ``rotation``, ``translation`` and ``time`` fields).

    Args:
        path: output file.
        trajectory: the motion; frames are taken every ``every`` samples.
        fixed_surface, fixed_range: A and its ``(u_range, v_range)`` patch.
        moving_surface, moving_range: B (in B's coordinates) and its patch.
        contact: optional :class:`~rolljax.Contact`; its fixed curve (traced so far)
            is drawn with the contact point.
        limits: optional ``[(xmin, xmax), (ymin, ymax), (zmin, zmax)]``.

    Returns:
        ``path``.
    """
    matplotlib, plt = _mpl()
    from matplotlib import animation

    idx = np.arange(0, len(np.asarray(trajectory.time)), every)
    fig, ax = figure_3d(figsize)
    trace = None
    if contact is not None:
        fixed_point = jax.jit(jax.vmap(lambda t: frame_and_invariants(contact.fixed, t)[0].point))
        trace = np.asarray(fixed_point(jnp.asarray(np.asarray(trajectory.state)[:, 0])))

    def draw(k):
        ax.cla()
        i = idx[k]
        pose = (trajectory.rotation[i], trajectory.translation[i])
        bodies(ax, fixed_surface, fixed_range, moving_surface, moving_range, pose, n=16)
        if trace is not None:
            ax.plot(trace[: i + 1, 0], trace[: i + 1, 1], trace[: i + 1, 2], color="tab:orange", lw=2)
            ax.scatter(*trace[i], color="k", s=12)
        if limits is not None:
            ax.set_xlim3d(*limits[0])
            ax.set_ylim3d(*limits[1])
            ax.set_zlim3d(*limits[2])
            ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_zlabel("z")
        ax.set_title(f"{title} t = {float(np.asarray(trajectory.time)[i]):.2f}")
        return []

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), blit=False)
    if path.endswith(".mp4"):
        anim.save(path, writer=animation.FFMpegWriter(fps=fps))
    else:
        anim.save(path, writer=animation.PillowWriter(fps=fps))
    plt.close(fig)
    return path


def _paper_geometry(trajectory: Trajectory, cylinder_radius: float | jax.Array, v0: float | jax.Array) -> dict:
    """Everything :func:`paper_figure` draws, as arrays (traceable: the CLI computes it in its one program)."""
    traj, contact = trajectory, viviani_paraboloid(cylinder_radius, v0)
    cylinder, paraboloid = surfaces.cylinder(cylinder_radius), surfaces.paraboloid(1.0, 1.0)
    r = jnp.asarray(cylinder_radius, traj.time.dtype)
    two_pi = 2 * jnp.pi * jnp.ones_like(r)
    rolled = jnp.linspace(traj.state[0, 0], traj.state[-1, 0], 60)
    samples = (0, len(traj.time) // 2, len(traj.time) - 1)
    u = traj.state[jnp.array(samples), 1]
    b_patches = jax.vmap(lambda c: _patch_points(paraboloid, jnp.stack([c - 0.6, c + 0.6, v0 - 0.6, v0 + 0.6]), 15))(u)
    b_curves = jax.vmap(lambda c: _curve_frames(contact.moving, jnp.linspace(c - 0.6, c + 0.6, 30)))(u)
    return dict(
        a_patch=_patch_points(cylinder, jnp.stack([0.0 * r, two_pi, -2.2 * r, 2.2 * r]), 30),
        a_patch_near=_patch_points(cylinder, jnp.stack([0.0 * r, two_pi, -0.5 + 0.0 * r, 2.5 + 0.0 * r]), 30),
        viviani=_curve_frames(contact.fixed, jnp.linspace(0.0, 4 * jnp.pi, 200)),
        rolled=_curve_frames(contact.fixed, rolled), b_patches=b_patches, b_curves=b_curves,
        times=traj.time[jnp.array(samples)], rotations=traj.rotation[jnp.array(samples)],
        translations=traj.translation[jnp.array(samples)],
    )


_paper_geometry_jit = jax.jit(_paper_geometry)


def paper_figure(path: str, trajectory: Trajectory, cylinder_radius: float = 1.0, v0: float = 0.5) -> str:
    """``rolljax paper``'s figure of Sec. V-B: A with L and its Darboux frames, and B at three times of the roll.

    Args:
        path: the output file (its extension picks the format, e.g. ``.png``).
        trajectory: the :class:`~rolljax.Trajectory` of
            ``rolljax.examples.viviani_paraboloid(cylinder_radius, v0)`` rolled from some state
            (``rolljax.examples.paper_examples(...).viviani.trajectory``).
        cylinder_radius, v0: the contact's parameters, as given to ``viviani_paraboloid``.

    Returns:
        ``path``.
    """
    return _draw_paper_figure(path, jax.device_get(_paper_geometry_jit(trajectory, cylinder_radius, v0)))


def _draw_paper_figure(path: str, g: dict) -> str:
    """:func:`paper_figure` from :func:`_paper_geometry`'s arrays (NumPy): no computation left but drawing."""
    _, plt = _mpl()
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    fig = plt.figure(figsize=(12, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    _draw_patch(ax, g["a_patch"], None, color="tab:gray")
    _draw_curve(ax, g["viviani"], 0, 0.3, None, color="k", linewidth=1.0, label="Viviani's curve")
    _draw_curve(ax, g["rolled"], 5, 0.4, None, color="tab:orange", label="L (contact path on A)")
    arrows = [Line2D([], [], color=c, lw=2, label=name) for c, name in zip(FRAME_COLORS, (
        "e1: tangent of L", "e2 = e3 x e1", "e3: normal of A"))]
    ax.legend(handles=ax.get_legend_handles_labels()[0] + arrows, loc="upper left", fontsize=8)
    ax.set_title("A: cylinder, Viviani curve L and Darboux frames")
    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    _draw_patch(ax2, g["a_patch_near"], None, color="tab:gray")
    _draw_curve(ax2, g["rolled"], 0, 0.3, None, color="tab:orange", label="L (contact path on A)")
    for k, color in enumerate(("tab:blue", "tab:purple", "tab:red")):
        pose = (g["rotations"][k], g["translations"][k])
        _draw_patch(ax2, g["b_patches"][k], pose, color=color, alpha=0.3)
        curve = Frame(*(x[k] for x in g["b_curves"]))
        _draw_curve(ax2, curve, 0, 0.3, pose, color=color, linewidth=1.5,
                    label=f"L' on B at t = {float(g['times'][k]):.1f}")
    ax2.set_title("B (paraboloid patch near the contact) at three times")
    ax2.legend(loc="upper left", fontsize=8)
    for axes in (ax, ax2):
        set_equal_aspect(axes)
        for axis in (axes.xaxis, axes.yaxis, axes.zaxis):
            axis.set_major_locator(MaxNLocator(4, steps=[1, 2, 5, 10]))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plate_ball_figure(path: str, problem: PlateBall, interior: jax.Array, check: PlateBallCheck) -> str:
    """``rolljax design``'s figure: the initial and fitted loops on the plane, and the ball's contact loop.

    Args:
        path: the output file (its extension picks the format, e.g. ``.png``).
        problem: the :class:`~rolljax.examples.PlateBall` of ``rolljax.examples.plate_ball(...)``.
        interior: ``(degree - 1, 2)``, the fitted free control points (``rolljax.fit(problem.loss, ...).params``).
        check: ``problem.check(interior)``, the :class:`~rolljax.examples.PlateBallCheck` of that loop.

    Returns:
        ``path``.
    """
    _, plt = _mpl()
    from matplotlib.ticker import MaxNLocator

    ts = jnp.linspace(0.0, 1.0, 400)
    fig = plt.figure(figsize=(12, 5.5))
    ax = fig.add_subplot(1, 2, 1)
    guess = f"initial guess (circle of area {abs(float(problem.turn)) * float(problem.radius) ** 2:.4f})"
    for params, style, label in ((problem.start, dict(color="tab:gray", ls="--"), guess),
                                 (interior, dict(color="tab:orange", lw=2), "fitted loop")):
        xy = np.asarray(jax.vmap(problem.loop(jnp.asarray(params)))(ts))
        ax.plot(xy[:, 0], xy[:, 1], label=label, **style)
    cp = np.concatenate([np.zeros((1, 2)), np.asarray(interior), np.zeros((1, 2))])
    ax.plot(cp[:, 0], cp[:, 1], "o:", color="tab:orange", ms=4, lw=0.8, alpha=0.6, label="control points")
    ax.plot([0.0], [0.0], "ks", label="start = end")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title("A: the plane, contact path L (closed)")
    ax.legend(loc="lower center", fontsize=7, framealpha=0.8)
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    r, turn = float(problem.radius), float(problem.turn)
    surface_patch(ax, surfaces.sphere(r), (0.0, np.pi), (0.0, 2 * np.pi), n=30, color="tab:gray", alpha=0.2)
    pb = check.ball_points
    ax.plot(pb[:, 0], pb[:, 1], pb[:, 2], color="tab:blue", lw=2, label="contact path L' on the ball")
    ax.scatter([pb[0, 0]], [pb[0, 1]], [pb[0, 2]], color="k", marker="s", label="start = end")
    ax.set_title(f"B: the ball (radius {r:g}) in its own axes x, y, z\n"
                 f"enclosed area {check.area:.5f} (|turn| r^2 = {abs(turn) * r**2:.5f})")
    set_equal_aspect(ax)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # no tick labels: seen end-on, the x axis's would crowd
        axis.set_major_locator(MaxNLocator(3, steps=[1, 2, 5, 10]))
        axis.set_ticklabels([])
    c = pb.mean(axis=0)  # look at the loop from outside the ball, a little from above and aside
    ax.view_init(elev=float(np.degrees(np.arcsin(c[2] / np.linalg.norm(c)))) + 15.0,
                 azim=float(np.degrees(np.arctan2(c[1], c[0]))) - 25.0)
    ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"Pure rolling around the loop turns the ball by {np.degrees(check.net_angle):.4f} degrees "
                 "about the vertical")
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
