"""The ``rolljax`` console command.

``rolljax paper`` (the default) reproduces Section V of Cui and Dai (2010): it
prints the invariants and omega from autodiff next to the paper's closed forms
(corrected, and as printed where the paper is wrong, marked ERRATUM), rolls B
along the contact, and reports the largest frame, gap and slip errors of that
motion.  With matplotlib installed it also writes a figure.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from . import __version__, examples
from ._contact import kinematics_unchecked
from ._motion import roll, rolling_errors


def _row(cells: Sequence[str], widths: Sequence[int]) -> str:
    return "  ".join(str(c).rjust(w) for c, w in zip(cells, widths))


def _vec(v) -> str:
    return "(" + ", ".join(f"{float(x):+.6f}" for x in np.asarray(v)) + ")"


def _rel(a, b) -> float:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0)))


def _example_a(out, radius: float = 1.0, k: float = 0.5, duration: float = 3.0) -> dict:
    contact = examples.disk_on_plane(radius, k)
    print(f"\n== V-A. Disk of radius R = {radius} rolling upright on a plane circle of curvature k = {k}, sigma = 1 ==", file=out)
    print("omega in the Darboux frame (omega_x, omega_y, omega_z) at arc length s:", file=out)
    w = [8, 34, 34, 38]
    print(_row(["s", "autodiff, eq. (16)", "sigma (e2/R + k e3)  [corrected]", "sigma (e2/R - k e3)  [(20) ERRATUM]"], w), file=out)
    ss = jnp.linspace(0.0, duration, 4)
    frames = jax.vmap(lambda s: kinematics_unchecked(contact, jnp.stack([s, s]), 1.0))(ss)
    cf = examples.disk_on_plane_closed_form(radius, k, ss, 1.0)
    F = frames.frame_fixed.matrix()
    corrected = jnp.einsum("nji,jn->ni", F, cf.omega)
    printed = jnp.einsum("nji,jn->ni", F, cf.omega_printed)
    for i in range(len(ss)):
        print(_row([f"{float(ss[i]):.2f}", _vec(frames.omega_frame[i]), _vec(corrected[i]), _vec(printed[i])], w), file=out)
    err = {"A omega vs corrected": _rel(frames.omega_frame, corrected), "A omega vs printed (20)": _rel(frames.omega_frame, printed)}

    def printed_omega(s, g):
        f = kinematics_unchecked(contact, s, g).frame_fixed
        return g * (f.e2 / radius - k * f.e3)

    good = rolling_errors(contact, [0.0, 0.0], 1.0, duration, 300)
    bad = rolling_errors(contact, [0.0, 0.0], 1.0, duration, 300, omega=printed_omega)
    print(f"B integrated as a rigid body from its starting pose with omega, t in [0, {duration}] (300 RK4 steps x 4):", file=out)
    w2 = [34, 14, 14, 14]
    print(_row(["omega used", "max frame err", "max gap", "max slip"], w2), file=out)
    for name, e in (("eq. (16): sigma (e2/R + k e3)", good), ("(20) as printed [ERRATUM]", bad)):
        print(_row([name, f"{float(e.frame.max()):.2e}", f"{float(e.gap.max()):.2e}", f"{float(e.slip.max()):.2e}"], w2), file=out)
    print("The printed spin sign turns the disk away from its path: it slips. (22) is wrong the same way: the"
          " disk rolls about e2 = -sin(theta) i + cos(theta) j (its axle), with spin +dtheta/dt k.", file=out)
    err.update({"A slip (16)": float(good.slip.max()), "A slip (20)": float(bad.slip.max())})
    return err


def _example_b(out, radius: float = 1.0, v0: float = 0.5, duration: float = 3.0) -> tuple[dict, object]:
    contact = examples.viviani_paraboloid(radius, v0)
    sigma = lambda t: 1.0 + 0.3 * jnp.sin(t)  # noqa: E731
    state0 = jnp.array([0.3, 0.2])
    print(f"\n== V-B. Paraboloid z = (x^2+y^2)/2 rolling on a cylinder of radius R = {radius} along Viviani's curve,"
          f" v0 = {v0}, sigma = 1 + 0.3 sin t ==", file=out)
    traj = roll(contact, state0, sigma, duration, 300, substeps=4)
    idx = np.linspace(0, 300, 6).round().astype(int)
    states = traj.state[idx]
    kin = jax.vmap(lambda s: kinematics_unchecked(contact, s, 1.0))(states)
    cf = jax.vmap(lambda s: examples.viviani_paraboloid_closed_form(radius, v0, s[0], s[1]))(states)
    w = [6, 8, 8, 11, 11, 13]
    print("Arc length rate of L, ds/dtheta:", file=out)
    print(_row(["t", "theta", "u", "autodiff", "corrected", "(26) ERRATUM"], w), file=out)
    for i, j in enumerate(idx):
        print(_row([f"{float(traj.time[j]):.1f}", f"{float(states[i, 0]):.4f}", f"{float(states[i, 1]):.4f}",
                    f"{float(kin.invariants_fixed.speed[i]):.8f}", f"{float(cf.speed_fixed[i]):.8f}",
                    f"{float(cf.speed_fixed_printed[i]):.8f}"], w), file=out)
    print("  corrected: R sqrt(1 + cos^2(theta/2)); printed (26): R sqrt(1 + cos^2 theta).", file=out)
    w = [6, 26, 26, 26]
    for title, ours, theirs in (
        ("Invariants (kg, kn, tau_g) of L on A, eq. (29):", kin.invariants_fixed, (cf.kg, cf.kn, cf.tau_g)),
        ("Invariants (kg', kn', tau_g') of L' on B, eq. (34):", kin.invariants_moving, (cf.kg_moving, cf.kn_moving, cf.tau_g_moving)),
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
        print(_row([f"{float(traj.time[j]):.1f}", _vec(kin.omega_frame[i]), _vec(cf.omega_frame[i]),
                    f"{_rel(kin.omega_frame[i], cf.omega_frame[i]):.1e}"], w), file=out)
    print("Note: (30) is a meridian only for v0 = 0; for v0 != 0 it is a parabola in the plane y = v0.", file=out)
    print("Note: with the paper's normal (33) B is the region below its paraboloid; in the coinciding pose the"
          " two bodies overlap away from the contact (the example is kinematic, see the figure).", file=out)
    e = rolling_errors(contact, state0, sigma, duration, 300)
    print(f"B integrated as a rigid body with omega (16), t in [0, {duration}] (300 RK4 steps x 4): max frame error "
          f"{float(e.frame.max()):.2e}, max gap {float(e.gap.max()):.2e}, max slip {float(e.slip.max()):.2e}", file=out)
    err = {
        "B speed": _rel(kin.invariants_fixed.speed, cf.speed_fixed),
        "B speed vs printed (26)": _rel(kin.invariants_fixed.speed, cf.speed_fixed_printed),
        "B invariants L": _rel(jnp.stack([kin.invariants_fixed.kg, kin.invariants_fixed.kn, kin.invariants_fixed.tau_g]), jnp.stack([cf.kg, cf.kn, cf.tau_g])),
        "B invariants L'": _rel(jnp.stack([kin.invariants_moving.kg, kin.invariants_moving.kn, kin.invariants_moving.tau_g]), jnp.stack([cf.kg_moving, cf.kn_moving, cf.tau_g_moving])),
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
    plot.curve_with_frames(ax, contact.fixed, jnp.linspace(traj.state[0, 0], traj.state[-1, 0], 60), n_frames=5,
                           scale=0.4, color="tab:orange", label="L (contact path on A)")
    ax.set_title("A: cylinder, Viviani curve L and Darboux frames")
    plot.set_equal_aspect(ax)
    ax.legend(loc="upper left", fontsize=8)
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    plot.surface_patch(ax, surfaces.cylinder(radius), (0, 2 * np.pi), (-0.5, 2.5), color="tab:gray")
    plot.curve_with_frames(ax, contact.fixed, jnp.linspace(traj.state[0, 0], traj.state[-1, 0], 60), color="tab:orange")
    for k, color in zip((0, 150, 300), ("tab:blue", "tab:purple", "tab:red")):
        pose = (traj.rotation[k], traj.translation[k])
        u = float(traj.state[k, 1])
        plot.surface_patch(ax, surfaces.paraboloid(1.0, 1.0), (u - 0.6, u + 0.6), (v0 - 0.6, v0 + 0.6), n=15, pose=pose, color=color, alpha=0.3)
        plot.curve_with_frames(ax, contact.moving, jnp.linspace(u - 0.6, u + 0.6, 30), pose=pose, color=color,
                               linewidth=1.5, label=f"L' on B at t = {float(traj.time[k]):.1f}")
    ax.set_title("B (paraboloid patch near the contact) at three times")
    plot.set_equal_aspect(ax)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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
    print(f"rolljax {__version__}: Section V of Cui and Dai, IEEE T-RO 26(2), 2010, recomputed by autodiff (float64)", file=out)
    err = _example_a(out)
    err_b, traj = _example_b(out)
    err.update(err_b)
    print("\nSummary (max relative difference, or max error of the motion):", file=out)
    for key, value in err.items():
        print(f"  {key:28s} {value:.2e}", file=out)
    if not args.no_figure:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("matplotlib is not installed: no figure (pip install 'rolljax[plot]').", file=out)
        else:
            os.makedirs(args.out, exist_ok=True)
            path = os.path.join(args.out, "rolljax_paper.png")
            _figure(traj, path)
            print(f"Figure written to {path}", file=out)
    print(f"Done in {time.perf_counter() - start:.1f} s.", file=out)
    return err


def main(argv: Sequence[str] | None = None) -> int:
    """The console entry point.  As a program (not a library call) it switches float64 on."""
    jax.config.update("jax_enable_x64", True)
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"paper": paper}
    if argv and argv[0] in ("-h", "--help"):
        print("usage: rolljax [paper] [options]\n\n  paper   reproduce Section V of the paper (default)\n\n"
              "rolljax <command> --help for the options of a command.")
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
