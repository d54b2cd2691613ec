"""The ``rolljax`` console command.

``rolljax paper`` (the default) reproduces Section V of Cui and Dai (2010): it
prints the invariants and omega from autodiff next to the paper's closed forms
(corrected, and as printed where the paper is wrong, marked ERRATUM), rolls B
along the contact, and reports the largest frame, gap and slip errors of that
motion.  With matplotlib installed it also writes a figure.

``rolljax design`` solves the plate-ball problem of issue 6 by gradient descent: a
ball of radius 1 rolls without spin around a closed loop on a plane and must come
back turned by 90 degrees about the vertical.  It fits the loop (a Bezier path,
with :func:`rolljax.fit` through :func:`rolljax.roll_along`), checks the result with
:func:`rolljax.roll` along the ball's constructed partner path
(:func:`rolljax.partner_curve`), and with matplotlib writes a figure of both paths.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from math import comb
from typing import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from . import __version__, examples, losses, paths, surfaces
from ._arclength import speed as _curve_speed
from ._contact import Contact, kinematics_unchecked
from ._curve import curve_on_surface, surface_normal
from ._fit import fit
from ._forward import roll_along
from ._motion import roll, rolling_errors
from ._partner import partner_curve


def _row(cells: Sequence[str], widths: Sequence[int]) -> str:
    return "  ".join(str(c).rjust(w) for c, w in zip(cells, widths))


def _vec(v) -> str:
    return "(" + ", ".join(f"{float(x):+.6f}" for x in np.asarray(v)) + ")"


def _rel(a, b) -> float:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0)))


def _example_a(out, radius: float = 1.0, k: float = 0.5, duration: float = 3.0) -> dict:
    contact = examples.disk_on_plane(radius, k)
    print(
        f"\n== V-A. Disk of radius R = {radius} rolling upright on a plane circle of curvature k = {k}, sigma = 1 ==",
        file=out,
    )
    print("omega in the Darboux frame (omega_x, omega_y, omega_z) at arc length s:", file=out)
    w = [8, 34, 34, 38]
    print(
        _row(["s", "autodiff, eq. (16)", "sigma (e2/R + k e3)  [corrected]", "sigma (e2/R - k e3)  [(20) ERRATUM]"], w),
        file=out,
    )
    ss = jnp.linspace(0.0, duration, 4)
    frames = jax.vmap(lambda s: kinematics_unchecked(contact, jnp.stack([s, s]), 1.0))(ss)
    cf = examples.disk_on_plane_closed_form(radius, k, ss, 1.0)
    F = frames.frame_fixed.matrix()
    corrected = jnp.einsum("nji,jn->ni", F, cf.omega)
    printed = jnp.einsum("nji,jn->ni", F, cf.omega_printed)
    for i in range(len(ss)):
        print(
            _row([f"{float(ss[i]):.2f}", _vec(frames.omega_frame[i]), _vec(corrected[i]), _vec(printed[i])], w),
            file=out,
        )
    err = {
        "A omega vs corrected": _rel(frames.omega_frame, corrected),
        "A omega vs printed (20)": _rel(frames.omega_frame, printed),
    }

    def printed_omega(s, g):
        f = kinematics_unchecked(contact, s, g).frame_fixed
        return g * (f.e2 / radius - k * f.e3)

    good = rolling_errors(contact, [0.0, 0.0], 1.0, duration, 300)
    bad = rolling_errors(contact, [0.0, 0.0], 1.0, duration, 300, omega=printed_omega)
    print(
        f"B integrated as a rigid body from its starting pose with omega, t in [0, {duration}] (300 RK4 steps x 4):",
        file=out,
    )
    w2 = [34, 14, 14, 14]
    print(_row(["omega used", "max frame err", "max gap", "max slip"], w2), file=out)
    for name, e in (("eq. (16): sigma (e2/R + k e3)", good), ("(20) as printed [ERRATUM]", bad)):
        print(
            _row([name, f"{float(e.frame.max()):.2e}", f"{float(e.gap.max()):.2e}", f"{float(e.slip.max()):.2e}"], w2),
            file=out,
        )
    print(
        "The printed spin sign turns the disk away from its path: it slips. (22) is wrong the same way: the"
        " disk rolls about e2 = -sin(theta) i + cos(theta) j (its axle), with spin +dtheta/dt k.",
        file=out,
    )
    err.update({"A slip (16)": float(good.slip.max()), "A slip (20)": float(bad.slip.max())})
    return err


def _example_b(out, radius: float = 1.0, v0: float = 0.5, duration: float = 3.0) -> tuple[dict, object]:
    contact = examples.viviani_paraboloid(radius, v0)
    sigma = lambda t: 1.0 + 0.3 * jnp.sin(t)  # noqa: E731
    state0 = jnp.array([0.3, 0.2])
    print(
        f"\n== V-B. Paraboloid z = (x^2+y^2)/2 rolling on a cylinder of radius R = {radius} along Viviani's curve,"
        f" v0 = {v0}, sigma = 1 + 0.3 sin t ==",
        file=out,
    )
    traj = roll(contact, state0, sigma, duration, 300, substeps=4)
    idx = np.linspace(0, 300, 6).round().astype(int)
    states = traj.state[idx]
    kin = jax.vmap(lambda s: kinematics_unchecked(contact, s, 1.0))(states)
    cf = jax.vmap(lambda s: examples.viviani_paraboloid_closed_form(radius, v0, s[0], s[1]))(states)
    w = [6, 8, 8, 11, 11, 13]
    print("Arc length rate of L, ds/dtheta:", file=out)
    print(_row(["t", "theta", "u", "autodiff", "corrected", "(26) ERRATUM"], w), file=out)
    for i, j in enumerate(idx):
        print(
            _row(
                [
                    f"{float(traj.time[j]):.1f}",
                    f"{float(states[i, 0]):.4f}",
                    f"{float(states[i, 1]):.4f}",
                    f"{float(kin.invariants_fixed.speed[i]):.8f}",
                    f"{float(cf.speed_fixed[i]):.8f}",
                    f"{float(cf.speed_fixed_printed[i]):.8f}",
                ],
                w,
            ),
            file=out,
        )
    print("  corrected: R sqrt(1 + cos^2(theta/2)); printed (26): R sqrt(1 + cos^2 theta).", file=out)
    w = [6, 26, 26, 26]
    for title, ours, theirs in (
        ("Invariants (kg, kn, tau_g) of L on A, eq. (29):", kin.invariants_fixed, (cf.kg, cf.kn, cf.tau_g)),
        (
            "Invariants (kg', kn', tau_g') of L' on B, eq. (34):",
            kin.invariants_moving,
            (cf.kg_moving, cf.kn_moving, cf.tau_g_moving),
        ),
    ):
        print(title, file=out)
        print(_row(["t", "autodiff", "closed form", "max rel diff"], w), file=out)
        a = jnp.stack([ours.kg, ours.kn, ours.tau_g], -1)
        b = jnp.stack(theirs, -1)
        for i, j in enumerate(idx):
            print(_row([f"{float(traj.time[j]):.1f}", _vec(a[i]), _vec(b[i]), f"{_rel(a[i], b[i]):.1e}"], w), file=out)
    print("omega / sigma in the Darboux frame, eq. (35):", file=out)
    print(_row(["t", "autodiff (16)", "(35)", "max rel diff"], w), file=out)
    for i, j in enumerate(idx):
        print(
            _row(
                [
                    f"{float(traj.time[j]):.1f}",
                    _vec(kin.omega_frame[i]),
                    _vec(cf.omega_frame[i]),
                    f"{_rel(kin.omega_frame[i], cf.omega_frame[i]):.1e}",
                ],
                w,
            ),
            file=out,
        )
    print("Note: (30) is a meridian only for v0 = 0; for v0 != 0 it is a parabola in the plane y = v0.", file=out)
    print(
        "Note: with the paper's normal (33) B is the region below its paraboloid; in the coinciding pose the"
        " two bodies overlap away from the contact (the example is kinematic, see the figure).",
        file=out,
    )
    e = rolling_errors(contact, state0, sigma, duration, 300)
    print(
        f"B integrated as a rigid body with omega (16), t in [0, {duration}] (300 RK4 steps x 4): max frame error "
        f"{float(e.frame.max()):.2e}, max gap {float(e.gap.max()):.2e}, max slip {float(e.slip.max()):.2e}",
        file=out,
    )
    err = {
        "B speed": _rel(kin.invariants_fixed.speed, cf.speed_fixed),
        "B speed vs printed (26)": _rel(kin.invariants_fixed.speed, cf.speed_fixed_printed),
        "B invariants L": _rel(
            jnp.stack([kin.invariants_fixed.kg, kin.invariants_fixed.kn, kin.invariants_fixed.tau_g]),
            jnp.stack([cf.kg, cf.kn, cf.tau_g]),
        ),
        "B invariants L'": _rel(
            jnp.stack([kin.invariants_moving.kg, kin.invariants_moving.kn, kin.invariants_moving.tau_g]),
            jnp.stack([cf.kg_moving, cf.kn_moving, cf.tau_g_moving]),
        ),
        "B omega": _rel(kin.omega_frame, cf.omega_frame),
        "B slip (16)": float(e.slip.max()),
        "B frame (16)": float(e.frame.max()),
    }
    return err, traj


def _figure(traj, path: str, radius: float = 1.0, v0: float = 0.5) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plot, surfaces

    contact = examples.viviani_paraboloid(radius, v0)
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    plot.surface_patch(ax, surfaces.cylinder(radius), (0, 2 * np.pi), (-2.2 * radius, 2.2 * radius), color="tab:gray")
    ths = jnp.linspace(0, 4 * np.pi, 200)
    plot.curve_with_frames(ax, contact.fixed, ths, color="k", linewidth=1.0)
    plot.curve_with_frames(
        ax,
        contact.fixed,
        jnp.linspace(traj.state[0, 0], traj.state[-1, 0], 60),
        n_frames=5,
        scale=0.4,
        color="tab:orange",
        label="L (contact path on A)",
    )
    ax.set_title("A: cylinder, Viviani curve L and Darboux frames")
    plot.set_equal_aspect(ax)
    ax.legend(loc="upper left", fontsize=8)
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    plot.surface_patch(ax, surfaces.cylinder(radius), (0, 2 * np.pi), (-0.5, 2.5), color="tab:gray")
    plot.curve_with_frames(ax, contact.fixed, jnp.linspace(traj.state[0, 0], traj.state[-1, 0], 60), color="tab:orange")
    for k, color in zip((0, 150, 300), ("tab:blue", "tab:purple", "tab:red")):
        pose = (traj.rotation[k], traj.translation[k])
        u = float(traj.state[k, 1])
        plot.surface_patch(
            ax,
            surfaces.paraboloid(1.0, 1.0),
            (u - 0.6, u + 0.6),
            (v0 - 0.6, v0 + 0.6),
            n=15,
            pose=pose,
            color=color,
            alpha=0.3,
        )
        plot.curve_with_frames(
            ax,
            contact.moving,
            jnp.linspace(u - 0.6, u + 0.6, 30),
            pose=pose,
            color=color,
            linewidth=1.5,
            label=f"L' on B at t = {float(traj.time[k]):.1f}",
        )
    ax.set_title("B (paraboloid patch near the contact) at three times")
    plot.set_equal_aspect(ax)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _write_figure(out, directory: str, name: str, draw: Callable[[str], None]) -> str | None:
    """``draw(path)`` into ``directory/name`` when matplotlib is installed; the path, or None."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("matplotlib is not installed: no figure (pip install 'rolljax[plot]').", file=out)
        return None
    os.makedirs(directory, exist_ok=True)
    path = os.path.join(directory, name)
    draw(path)
    print(f"Figure written to {path}", file=out)
    return path


def paper(argv: Sequence[str] | None = None, out=None) -> dict:
    """Run ``rolljax paper``; returns the error summary (used by the tests)."""
    parser = argparse.ArgumentParser(prog="rolljax paper", description=__doc__)
    parser.add_argument("--out", default=".", help="directory for the figure (default: current directory)")
    parser.add_argument("--no-figure", action="store_true", help="do not write the figure")
    args = parser.parse_args(argv)
    out = out or sys.stdout
    if not jax.config.jax_enable_x64:
        print("note: float64 is off (jax_enable_x64); the agreement shown is float32's.", file=out)
    start = time.perf_counter()
    print(
        f"rolljax {__version__}: Section V of Cui and Dai, IEEE T-RO 26(2), 2010, recomputed by autodiff (float64)",
        file=out,
    )
    err = _example_a(out)
    err_b, traj = _example_b(out)
    err.update(err_b)
    print("\nSummary (max relative difference, or max error of the motion):", file=out)
    for key, value in err.items():
        print(f"  {key:28s} {value:.2e}", file=out)
    if not args.no_figure:
        _write_figure(out, args.out, "rolljax_paper.png", lambda path: _figure(traj, path))
    print(f"Done in {time.perf_counter() - start:.1f} s.", file=out)
    return err


# ----------------------------------------------------------------------------- rolljax design

# The plate-ball problem (issue 6, item 3).  Accuracies and times measured on 2 busy CPU cores.
_LOOP_DEGREE = 7  # the plane loop: Bezier of degree 7, start = end = origin, 6 free control points
_FIT_RK4_STEPS = 100  # roll_along steps inside the loss: the fitted orientation is then right to ~6e-7 rad
_CHECK_STEPS, _CHECK_SUBSTEPS = 400, 2  # roll_along for the check's partner curve: spin ratio ~7e-8 (6e-5 at 100x1)
_BALL_U0 = 1.3  # the ball's start colatitude: its loop then stays >= 42 degrees from the chart's poles


def _rot_z(angle) -> jax.Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    z, o = jnp.zeros_like(c), jnp.ones_like(c)
    return jnp.stack([jnp.stack([c, -s, z]), jnp.stack([s, c, z]), jnp.stack([z, z, o])])


def _loop(interior: jax.Array):
    """The closed plane path: Bezier with start = end = the origin and the given interior control points."""
    zero = jnp.zeros(2, jnp.asarray(interior).dtype)
    return paths.bezier(paths.with_ends(zero, interior, zero))


def _ball_start(u0: float = _BALL_U0) -> tuple[jax.Array, jax.Array]:
    """The ball's contact at the start: ``uv = (u0, 0)`` on ``surfaces.sphere(1.0)``, angle ``pi/2``
    (the plane's ``+x`` then runs along the ball's parallel, towards increasing longitude).  The loop
    on the plane does not depend on it (for a ball, omega depends on the plane path only), but the
    accuracy of the check does: the ball's path should keep away from its chart's poles."""
    return jnp.array([u0, 0.0]), jnp.asarray(0.5 * np.pi)


def _reorientation_loss(interior: jax.Array, turn: float = 0.5 * np.pi, steps: int = _FIT_RK4_STEPS) -> jax.Array:
    r"""The design loss: :math:`\theta^2` of the ball's net rotation against ``turn`` (rad) about ``+z``.

    ``interior``: ``(m, 2)``, the free control points of the plane loop (``m = 6`` in the command).
    The ball's path is not a parameter: ``roll_along`` constructs it (spin 0, so ``kg' = kg``),
    with ``steps`` RK4 steps.
    """
    uv0, angle0 = _ball_start()
    traj = roll_along(surfaces.plane(), _loop(interior), surfaces.sphere(1.0), uv0, angle0, 1.0, steps)
    return losses.net_rotation(traj, _rot_z(turn))


def _initial_loop(area: float = 0.5 * np.pi, degree: int = _LOOP_DEGREE, samples: int = 64) -> np.ndarray:
    """The least-squares Bezier fit (degree ``degree``, ends at the origin) of a circle of ``area``:
    its interior control points, ``(degree - 1, 2)``.

    Gauss-Bonnet: rolled without spin around a closed loop, the ball turns about the
    vertical by the area its contact loop encloses on the unit sphere.  For a small
    loop the ball's loop is nearly congruent to the plane's, so a plane loop of area
    pi/2 is a sensible guess for 90 degrees: the circle of radius 1/sqrt(2) through
    the origin, clockwise from heading ``+x`` (clockwise on the plane turns the ball
    counterclockwise about ``+z``).  For 90 degrees the guess is off by 0.84 rad.
    """
    t = np.linspace(0.0, 1.0, samples)
    rho = np.sqrt(area / np.pi)
    circle = np.stack([rho * np.sin(2 * np.pi * t), rho * (np.cos(2 * np.pi * t) - 1.0)], -1)
    n = degree
    basis = np.stack([comb(n, i) * t**i * (1 - t) ** (n - i) for i in range(n + 1)], -1)
    return np.linalg.lstsq(basis[:, 1:-1], circle, rcond=None)[0]  # the fixed ends are at the origin


def _enclosed_area(path, times: np.ndarray, nodes: int = 8) -> float:
    r"""Area enclosed on the unit sphere by the closed chart path ``path(t) = (u, v)`` (colatitude, longitude).

    Green's theorem in the chart, :math:`\iint \sin u\,du\,dv = \pm\oint \cos u\,dv`, for a loop
    that does not go round a pole; Gauss-Legendre with ``nodes`` points on each interval of ``times``.
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    lo, hi = times[:-1, None], times[1:, None]
    ts = (0.5 * (lo + hi) + 0.5 * (hi - lo) * x[None]).reshape(-1)
    ws = (0.5 * (hi - lo) * w[None]).reshape(-1)

    def integrand(t):
        uv, duv = jax.jvp(path, (t,), (jnp.ones_like(t),))
        return jnp.cos(uv[0]) * duv[1]

    return abs(float(jnp.sum(jnp.asarray(ws) * jax.jit(jax.vmap(integrand))(jnp.asarray(ts)))))


def _check_reorientation(
    interior: jax.Array, turn: float = 0.5 * np.pi, ball_u0: float = _BALL_U0, steps: int = _CHECK_STEPS
) -> dict:
    """Check a fitted loop independently of the loss: construct the ball's path as a smooth curve
    (:func:`rolljax.partner_curve`, from ``roll_along`` with ``steps`` steps of 2 substeps), roll the
    contact with :func:`rolljax.roll` (4 samples per step), and measure (the orientation error against
    ``turn`` rad about ``+z``)."""
    plane, ball = surfaces.plane(), surfaces.sphere(1.0)
    path = _loop(interior)
    uv0, angle0 = _ball_start(ball_u0)
    along = roll_along(plane, path, ball, uv0, angle0, 1.0, steps, substeps=_CHECK_SUBSTEPS)
    partner = partner_curve(plane, path, ball, along)
    fixed = curve_on_surface(plane, path)
    contact = Contact(fixed, partner)
    # rolled at the speed of the plane path, both curve parameters equal the time (s = s')
    traj = roll(contact, jnp.zeros(2), lambda t: _curve_speed(fixed, t), 1.0, 4 * steps)

    @jax.jit
    def sample(states):  # the contact points on A and B, and A's normal e3 (first derivatives only)
        return (
            jax.vmap(fixed.point)(states[:, 0]),
            jax.vmap(partner.point)(states[:, 1]),
            jax.vmap(lambda t: surface_normal(plane, path(t)))(states[:, 0]),
        )

    pa, pb, e3 = (np.asarray(x) for x in sample(traj.state))
    w = np.asarray(traj.omega)  # eq. (16) along the roll; its spin is omega_z = omega . e3 (eq. 15)
    spin_ratio = np.abs(np.sum(w * e3, axis=1)) / np.linalg.norm(w, axis=1)
    net = np.asarray(traj.rotation[-1] @ traj.rotation[0].T)  # B's net rotation, A's coordinates
    vee = np.array([net[2, 1] - net[1, 2], net[0, 2] - net[2, 0], net[1, 0] - net[0, 1]])
    angle = float(np.arctan2(0.5 * np.linalg.norm(vee), 0.5 * (np.trace(net) - 1.0)))
    axis = np.linalg.svd(net - np.eye(3))[2][-1]  # the fixed direction, well defined up to 180 degrees
    axis = -axis if axis @ vee < 0 else axis
    return {
        "orientation_error": float(np.sqrt(losses.net_rotation(traj, _rot_z(turn)))),
        "max_spin_ratio": float(spin_ratio.max()),
        "closure_error_plane": float(np.linalg.norm(pa[-1] - pa[0])),
        "closure_error_ball": float(np.linalg.norm(pb[-1] - pb[0])),
        "pairing_error": float(np.max(np.abs(np.asarray(traj.state) - np.asarray(traj.time)[:, None]))),
        "area": _enclosed_area(partner.path, np.asarray(along.time)),
        "net_angle": angle,
        "net_axis": axis,
        "plane_points": pa,
        "ball_points": pb,
        "contact": contact,
    }


def _progress(out, goal: float = 1e-6, width: int = 30):
    """A one-line text progress bar for ``fit``'s callback: the orientation error on a log scale,
    from its first value to ``goal`` rad."""
    first = []

    def callback(step: int, loss: float, params) -> None:
        error = float(np.sqrt(max(loss, 0.0)))
        if not first:
            first.append(max(error, goal * 10))
        frac = np.log(first[0] / max(error, 1e-300)) / np.log(first[0] / goal)
        filled = int(round(width * min(max(frac, 0.0), 1.0)))
        print(
            f"\r  fit [{'#' * filled}{'.' * (width - filled)}] step {step:3d}  orientation error {error:.2e} rad",
            end="",
            file=out,
            flush=True,
        )

    return callback


def _design_figure(path: str, interior: np.ndarray, interior0: np.ndarray, check: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plot

    ts = jnp.linspace(0.0, 1.0, 400)
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1)
    for params, style, label in (
        (interior0, dict(color="tab:gray", ls="--"), "initial guess (circle of area pi/2)"),
        (interior, dict(color="tab:orange", lw=2), "fitted loop"),
    ):
        xy = np.asarray(jax.vmap(_loop(jnp.asarray(params)))(ts))
        ax.plot(xy[:, 0], xy[:, 1], label=label, **style)
    cp = np.concatenate([np.zeros((1, 2)), interior, np.zeros((1, 2))])
    ax.plot(cp[:, 0], cp[:, 1], "o:", color="tab:orange", ms=4, lw=0.8, alpha=0.6, label="control points")
    ax.plot([0.0], [0.0], "ks", label="start = end")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title("A: the plane, contact path L (closed)")
    ax.legend(loc="lower center", fontsize=7, framealpha=0.8)
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    plot.surface_patch(ax, surfaces.sphere(1.0), (0.0, np.pi), (0.0, 2 * np.pi), n=30, color="tab:gray", alpha=0.2)
    pb = check["ball_points"]
    ax.plot(pb[:, 0], pb[:, 1], pb[:, 2], color="tab:blue", lw=2, label="contact path L' on the ball")
    ax.scatter([pb[0, 0]], [pb[0, 1]], [pb[0, 2]], color="k", marker="s", label="start = end")
    ax.set_title(f"B: the ball (radius 1), enclosed area {check['area']:.5f} (pi/2 = {np.pi / 2:.5f})")
    plot.set_equal_aspect(ax)
    c = pb.mean(axis=0)  # look at the loop from outside the ball, a little from above and aside
    ax.view_init(
        elev=float(np.degrees(np.arcsin(c[2] / np.linalg.norm(c)))) + 15.0,
        azim=float(np.degrees(np.arctan2(c[1], c[0]))) - 25.0,
    )
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_ticklabels([])
    ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(
        f"Pure rolling around the loop turns the ball by {np.degrees(check['net_angle']):.4f} degrees "
        "about the vertical"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def design(argv: Sequence[str] | None = None, out=None) -> dict:
    """Run ``rolljax design``: the plate-ball problem; returns the numbers it prints (used by the tests).

    The returned dict has ``steps``, ``converged``, ``fit_seconds``, ``seconds`` (wall
    time, compilation included), ``orientation_error`` (rad), ``max_spin_ratio``,
    ``closure_error_plane``, ``closure_error_ball``, ``pairing_error``, ``area``,
    ``net_angle``, ``net_axis``, ``control_points`` (the fitted interior, ``(6, 2)``),
    ``contact`` (the checked :class:`~rolljax.Contact`: the plane loop and the ball's
    partner curve, both parameterized by time in ``[0, 1]``) and ``figure`` (the path
    written, or None).
    """
    parser = argparse.ArgumentParser(
        prog="rolljax design",
        description=(
            "Reorient a ball by rolling: fit a closed loop on a plane along which a ball of radius 1, rolling "
            "without spin, comes back turned by 90 degrees about the vertical (the plate-ball problem)."
        ),
    )
    parser.add_argument("--out", default=".", help="directory for the figure (default: current directory)")
    parser.add_argument("--no-figure", action="store_true", help="do not write the figure")
    parser.add_argument("--max-steps", type=int, default=100, help="most optimizer steps (default 100)")
    args = parser.parse_args(argv)
    out = out or sys.stdout
    if not jax.config.jax_enable_x64:
        print("note: float64 is off (jax_enable_x64); the fit cannot reach float64 accuracy.", file=out)
    start = time.perf_counter()
    print(f"rolljax {__version__}: reorientation by rolling (the plate-ball problem)", file=out)
    print(
        "A ball of radius 1 rolls without spin (kg' = kg) around a closed loop on the plane z = 0 and must come\n"
        "back turned by 90 degrees about the vertical. The loop is a Bezier path of degree 7 from the origin back\n"
        "to it (6 free control points); the ball's path is constructed by rolljax.roll_along (spin 0), and the\n"
        "loss, the squared angle of the net rotation from the target, is minimised by rolljax.fit (L-BFGS).\n"
        "Initial guess: the circle of area pi/2 (Gauss-Bonnet: the turn equals the area enclosed on the ball).",
        file=out,
    )
    interior0 = _initial_loop()
    res = fit(
        _reorientation_loss, jnp.asarray(interior0), steps=args.max_steps, tol=1e-12, callback=_progress(out), chunk=1
    )
    fit_seconds = time.perf_counter() - start
    print(file=out)
    status = "converged" if res.converged else "not converged"
    print(
        f"fit: {res.steps} steps, {status} (gradient norm {res.grad_norm:.1e}), {fit_seconds:.1f} s "
        f"(compilation included); initial orientation error {np.sqrt(float(res.losses[0])):.3f} rad",
        file=out,
    )
    interior = np.asarray(res.params)
    check = _check_reorientation(res.params)
    print(
        f"check: the ball's path from roll_along ({_CHECK_STEPS} steps x {_CHECK_SUBSTEPS}) as a quintic Hermite "
        f"curve (rolljax.partner_curve), rolled with rolljax.roll ({4 * _CHECK_STEPS} steps):",
        file=out,
    )
    rows = [
        ("final orientation error", f"{check['orientation_error']:.2e} rad"),
        ("net rotation", f"{np.degrees(check['net_angle']):.6f} deg about {_vec(check['net_axis'])}"),
        ("max spin ratio", f"{check['max_spin_ratio']:.2e} (max |omega_z|/|omega|, {4 * _CHECK_STEPS + 1} samples)"),
        ("closure error (plane)", f"{check['closure_error_plane']:.2e} (contact point back at the start of L)"),
        ("closure error (ball)", f"{check['closure_error_ball']:.2e} (material contact point back at the start of L')"),
        ("arc-length pairing", f"{check['pairing_error']:.2e} (max |state - (t, t)|, s = s')"),
        ("area enclosed on the ball", f"{check['area']:.8f} (pi/2 = {np.pi / 2:.8f})"),
    ]
    for name, value in rows:
        print(f"  {name:27s} {value}", file=out)
    figure = None
    if not args.no_figure:
        figure = _write_figure(out, args.out, "rolljax_design.png",
                               lambda path: _design_figure(path, interior, interior0, check))
    seconds = time.perf_counter() - start
    print(f"Done in {seconds:.1f} s.", file=out)
    result = {k: v for k, v in check.items() if k not in ("plane_points", "ball_points")}
    result.update(
        steps=res.steps,
        converged=res.converged,
        fit_seconds=fit_seconds,
        seconds=seconds,
        control_points=interior,
        figure=figure,
    )
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """The console entry point.  As a program (not a library call) it switches float64 on."""
    jax.config.update("jax_enable_x64", True)
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"paper": paper, "design": design}
    if argv and argv[0] in ("-h", "--help"):
        print(
            "usage: rolljax [paper | design] [options]\n\n  paper   reproduce Section V of the paper (default)\n"
            "  design  reorient a ball by rolling it without spin around a fitted loop (the plate-ball problem)\n\n"
            "rolljax <command> --help for the options of a command."
        )
        return 0
    if argv and argv[0] == "--version":
        print(__version__)
        return 0
    name = argv.pop(0) if argv and not argv[0].startswith("-") else "paper"
    if name not in commands:
        print(f"rolljax: unknown command {name!r}; known: {', '.join(commands)}", file=sys.stderr)
        return 2
    commands[name](argv)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
