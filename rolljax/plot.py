"""Small matplotlib helpers for the notebooks and the CLI (optional: ``pip install rolljax[plot]``).

Not a plotting framework: a surface patch, a curve with its Darboux frames, and
the two bodies of a contact at a pose.  matplotlib is imported lazily, so
``import rolljax`` never needs it.  All functions take an existing 3-D axes
(``fig.add_subplot(projection="3d")``) and return what they drew.

Colours used throughout: ``e1`` red, ``e2`` green, ``e3`` blue.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from ._curve import Curve
from ._frame import frame_and_invariants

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


def surface_patch(ax, surface: Callable, u_range: Sequence[float], v_range: Sequence[float], n: int = 30,
                  pose: tuple[Any, Any] | None = None, **kwargs):
    """Draw ``surface`` over ``u_range x v_range`` (each ``(lo, hi)``), optionally moved by
    ``pose = (rotation, translation)`` (``x_A = R x_B + T``).  ``kwargs`` go to ``plot_surface``."""
    u = jnp.linspace(u_range[0], u_range[1], n)
    v = jnp.linspace(v_range[0], v_range[1], n)
    uu, vv = jnp.meshgrid(u, v, indexing="ij")
    pts = np.asarray(jax.vmap(jax.vmap(lambda a, b: surface(jnp.stack([a, b]))))(uu, vv))
    pts = _apply(pose, pts.reshape(-1, 3)).reshape(n, n, 3)
    style = {"alpha": 0.35, "linewidth": 0, "antialiased": True} | kwargs
    return ax.plot_surface(pts[..., 0], pts[..., 1], pts[..., 2], **style)


def curve_with_frames(ax, curve: Curve, ts: Sequence[float] | jax.Array, n_frames: int = 0, scale: float = 0.3,
                      pose: tuple[Any, Any] | None = None, **kwargs):
    """Draw ``curve`` at parameters ``ts`` and its Darboux frames at ``n_frames`` of them.

    ``e1`` red, ``e2`` green, ``e3`` blue, each of length ``scale``.  With ``pose``
    the curve (and its frames) are moved to A's coordinates.  Returns the line.
    """
    ts = jnp.asarray(ts)
    frame, _ = jax.jit(jax.vmap(lambda t: frame_and_invariants(curve, t)))(ts)
    pts = _apply(pose, np.asarray(frame.point))
    style = {"color": "k", "linewidth": 2.0} | kwargs
    (line,) = ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], **style)
    if n_frames:
        idx = np.linspace(0, len(ts) - 1, n_frames).round().astype(int)
        R = np.eye(3) if pose is None else np.asarray(pose[0])
        for vecs, color in zip((frame.e1, frame.e2, frame.e3), FRAME_COLORS):
            d = np.asarray(vecs)[idx] @ R.T * scale
            ax.quiver(pts[idx, 0], pts[idx, 1], pts[idx, 2], d[:, 0], d[:, 1], d[:, 2], color=color, linewidth=1.5)
    return line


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
    states = None if contact is None else np.asarray(trajectory.state)
    trace = None
    if contact is not None:
        fixed_point = jax.jit(jax.vmap(lambda t: frame_and_invariants(contact.fixed, t)[0].point))
        trace = np.asarray(fixed_point(jnp.asarray(states[:, 0])))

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
