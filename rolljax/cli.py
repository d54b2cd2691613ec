"""The ``rolljax`` console command: it parses arguments and prints; the numbers come from :mod:`rolljax.examples`.

``rolljax paper`` (the default) prints :func:`rolljax.examples.paper_examples` (Section V of Cui and Dai, 2010,
errata marked ERRATUM) and writes rolljax_paper.png; ``rolljax design`` fits :func:`rolljax.examples.plate_ball`
(reorient a ball by rolling it without spin around a closed loop), prints its check and writes rolljax_design.png.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any, Callable, Sequence

import jax
import numpy as np

from . import __version__, examples, plot
from ._export_cache import cached_call
from ._fit import fit
from ._progress import progress as _progress

_PAPER: dict[str, Any] = dict(disk_radius=1.0, curvature=0.5, cylinder_radius=1.0, v0=0.5, duration=3.0, steps=300,
                              substeps=4)
_TRACED: dict[str, str | None] = {"dir": None}  # where _own_process keeps traced programs (jax.export)
_CHECK_STEPS = 400  # roll_along steps (2 substeps each) of the design check's partner curve
_DESIGN = """A ball of radius 1 rolls without spin (kg' = kg) around a closed loop on the plane z = 0 and must come
back turned by 90 degrees about the vertical. The loop is a degree-7 Bezier path from the origin back to it (6 free
control points); the ball's path is constructed by rolljax.roll_along (spin 0), and the loss, the squared angle of the
net rotation from the target, is minimised by rolljax.fit (L-BFGS). Initial guess: the circle of area pi/2
(Gauss-Bonnet: the turn equals the area enclosed on the ball)."""


def _vec(v) -> str:
    return "(" + ", ".join(f"{float(x):+.6f}" for x in np.asarray(v)) + ")"


def _table(out, title: str, header: Sequence[str], rows, widths: Sequence[int]) -> None:
    for line in [title, *("  ".join(str(c).rjust(w) for c, w in zip(cells, widths)) for cells in [header, *rows])]:
        print(line, file=out)


def _paper(args, out) -> examples.PaperExamples:
    p, maxima = _PAPER, lambda e: [f"{np.max(x):.2e}" for x in (e.frame, e.gap, e.slip)]
    print(f"rolljax {__version__}: Section V of Cui and Dai, IEEE T-RO 26(2), 2010, recomputed by autodiff (float64)",
          file=out)

    def program():  # one program, the examples and the figure's arrays: one trace (kept by _own_process's cache)
        ex, radius = examples.paper_examples(**p), p["cylinder_radius"]
        return ex, None if args.no_figure else plot._paper_geometry(ex.viviani.trajectory, radius, p["v0"])

    ex, geometry = jax.device_get(cached_call(program, _TRACED["dir"], "paper", p, args.no_figure))  # NumPy now
    (a, b), fixed, moving = ex, ex.viviani.kinematics.invariants_fixed, ex.viviani.kinematics.invariants_moving
    kin, cf, ts = b.kinematics, b.closed_form, [f"{float(t):.1f}" for t in b.time]
    motion = f"t in [0, {p['duration']}] ({p['steps']} RK4 steps x {p['substeps']})"
    print(f"\n== V-A. Disk of radius R = {p['disk_radius']} rolling upright on a plane circle of curvature "
          f"k = {p['curvature']}, sigma = 1 ==", file=out)
    _table(out, "omega in the contact frame (omega_x, omega_y, omega_z) at arc length s:",
           ["s", "autodiff, eq. (16)", "sigma (e2/R + k e3)  [corrected]", "sigma (e2/R - k e3)  [(20) ERRATUM]"],
           [[f"{float(s):.2f}", *map(_vec, w)] for s, *w in zip(a.s, a.omega, a.omega_closed_form, a.omega_printed)],
           [8, 34, 34, 38])
    _table(out, f"B integrated as a rigid body from its starting pose with omega, {motion}:",
           ["omega used", "max frame err", "max gap", "max slip"],
           [["eq. (16): sigma (e2/R + k e3)", *maxima(a.rolling)],
            ["(20) as printed [ERRATUM]", *maxima(a.rolling_printed)]], [34, 14, 14, 14])
    print("The printed spin sign turns the disk away from its path: it slips. (22) is wrong the same way: the disk "
          "rolls about e2 = -sin(theta) i + cos(theta) j (its axle), with spin +dtheta/dt k.", file=out)
    print(f"\n== V-B. Paraboloid z = (x^2+y^2)/2 rolling on a cylinder of radius R = {p['cylinder_radius']} along "
          f"Viviani's curve, v0 = {p['v0']}, sigma = 1 + 0.3 sin t ==", file=out)
    _table(out, "Arc length rate of L, ds/dtheta:", ["t", "theta", "u", "autodiff", "corrected", "(26) ERRATUM"],
           [[t, f"{float(st[0]):.4f}", f"{float(st[1]):.4f}", *(f"{float(x):.8f}" for x in xs)] for t, st, *xs
            in zip(ts, b.state, kin.invariants_fixed.speed, cf.speed_fixed, cf.speed_fixed_printed)],
           [6, 8, 8, 11, 11, 13])
    print("  corrected: R sqrt(1 + cos^2(theta/2)); printed (26): R sqrt(1 + cos^2 theta).", file=out)
    for title, ref, ours, theirs in (
            ("Invariants (kg, kn, tau_g) of L on A, eq. (29):", "closed form", (fixed.kg, fixed.kn, fixed.tau_g),
             (cf.kg, cf.kn, cf.tau_g)),
            ("Invariants (kg', kn', tau_g') of L' on B, eq. (34):", "closed form",
             (moving.kg, moving.kn, moving.tau_g), (cf.kg_moving, cf.kn_moving, cf.tau_g_moving)),
            ("omega / sigma in the contact frame, eq. (35):", "(35)", kin.omega_contact.T, cf.omega_contact.T)):
        rel = np.abs(np.subtract(ours, theirs)) / np.maximum(np.abs(theirs), 1.0)  # (3, stations)
        _table(out, title, ["t", "autodiff" + " (16)" * (ref == "(35)"), ref, "max rel diff"],
               [[t, _vec(x), _vec(y), f"{r:.1e}"] for t, x, y, r in zip(ts, np.transpose(ours), np.transpose(theirs),
                                                                         rel.max(axis=0))], [6, 26, 26, 26])
    print("Note: (30) is a meridian only for v0 = 0; for v0 != 0 it is a parabola in the plane y = v0.\nNote: with "
          "the paper's normal (33) B is the region below its paraboloid; in the coinciding pose the two bodies overlap"
          " away from the contact (the example is kinematic, see the figure).", file=out)
    frame, gap, slip = maxima(b.rolling)
    print(f"B integrated as a rigid body with omega (16), {motion}: max frame error {frame}, max gap {gap}, "
          f"max slip {slip}\n\nSummary (max relative difference, or max error of the motion):", file=out)
    for key, value in ex.summary().items():
        print(f"  {key:28s} {value:.2e}", file=out)
    if not args.no_figure:
        _write_figure(out, args.out, "rolljax_paper.png", lambda path: plot._draw_paper_figure(path, geometry))
    return ex


def _write_figure(out, directory: str, name: str, draw: Callable[[str], object]) -> str | None:
    """``draw(path)`` into ``directory/name`` with matplotlib's Agg backend; the path (None without matplotlib)."""
    try:
        import matplotlib
    except ImportError:
        print("matplotlib is not installed: no figure (pip install 'rolljax[plot]').", file=out)
        return None
    matplotlib.use("Agg")
    os.makedirs(directory, exist_ok=True)
    draw(path := os.path.join(directory, name))
    print(f"Figure written to {path}", file=out)
    return path


def _design(args, out) -> dict:
    """The check's fields, steps, converged, fit_seconds, seconds (wall), control_points (6, 2), figure (a path)."""
    start = time.perf_counter()
    print(f"rolljax {__version__}: reorientation by rolling (the plate-ball problem)\n{_DESIGN}", file=out)
    problem = examples.plate_ball(0.5 * np.pi, check_steps=_CHECK_STEPS)
    res = fit(problem.loss, problem.start, steps=args.max_steps, tol=1e-12, callback=_progress(out), chunk=1)
    fit_seconds, status = time.perf_counter() - start, "converged" if res.converged else "not converged"
    print(("\n" if out.isatty() else "") + f"fit: {res.steps} steps, {status} (gradient norm {res.grad_norm:.1e}), "
          f"{fit_seconds:.1f} s (compilation included); initial orientation error "
          f"{np.sqrt(float(res.losses[0])):.3f} rad", file=out)
    check = problem.check(res.params)
    print(f"check: the ball's path from roll_along ({_CHECK_STEPS} steps x 2) as a quintic Hermite curve "
          f"(rolljax.partner_curve), rolled with rolljax.roll ({4 * _CHECK_STEPS} steps):", file=out)
    for name, value in (
            ("final orientation error", f"{check.orientation_error:.2e} rad"),
            ("net rotation", f"{np.degrees(check.net_angle):.6f} deg about {_vec(check.net_axis)}"),
            ("max spin ratio", f"{check.max_spin_ratio:.2e} (max |omega_z|/|omega|, {4 * _CHECK_STEPS + 1} samples)"),
            ("closure error (plane)", f"{check.closure_error_plane:.2e} (contact point back at the start of L)"),
            ("closure error (ball)", f"{check.closure_error_ball:.2e} (B's material contact point back at L''s start)"),
            ("arc-length pairing", f"{check.pairing_error:.2e} (max |state - (t, t)|, s = s')"),
            ("area enclosed on the ball", f"{check.area:.8f} (pi/2 = {np.pi / 2:.8f})")):
        print(f"  {name:27s} {value}", file=out)
    figure = None if args.no_figure else _write_figure(
        out, args.out, "rolljax_design.png", lambda path: plot.plate_ball_figure(path, problem, res.params, check))
    return dict(check._asdict(), steps=res.steps, converged=res.converged, fit_seconds=fit_seconds,
                seconds=time.perf_counter() - start, control_points=np.asarray(res.params), figure=figure)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rolljax", description="Rolling contact after Cui and Dai (2010), in JAX.",
                                     epilog="rolljax <command> --help for the options of a command. Compilations are "
                                     "kept in $JAX_COMPILATION_CACHE_DIR, else ~/.cache/rolljax/jax (off: --no-cache).")
    parser.add_argument("--version", action="version", version=__version__)
    commands = parser.add_subparsers(title="commands", metavar="{paper,design}")
    for name, run_command, text in (
            ("paper", _paper, "reproduce Section V of the paper (the default command)"),
            ("design", _design, "reorient a ball by rolling it without spin around a fitted loop (plate-ball)")):
        sub = commands.add_parser(name, help=text, description=text)
        sub.add_argument("--out", default=".", help="directory for the figure (default: current directory)")
        sub.add_argument("--no-figure", action="store_true", help="do not write the figure")
        sub.add_argument("--no-cache", action="store_true", help="no persistent compilation cache (see rolljax -h)")
        if name == "design":
            sub.add_argument("--max-steps", type=int, default=100, help="most optimizer steps (default 100)")
        sub.set_defaults(run=run_command)
    return parser


def run(argv: Sequence[str], out=None):
    """``rolljax <command> [options]`` printing to ``out`` (default stdout); returns what ``_paper``/``_design`` do."""
    out, start = out or sys.stdout, time.perf_counter()
    args = _parser().parse_args(argv)
    if not jax.config.jax_enable_x64:  # pyright: ignore[reportAttributeAccessIssue]  # set at run time
        print("note: float64 is off (jax_enable_x64): the agreement and accuracy shown are float32's.", file=out)
    result = args.run(args, out)
    print(f"Done in {time.perf_counter() - start:.1f} s.", file=out)
    return result


def _own_process(no_cache: bool) -> None:
    """Before ``main``'s first computation: float64; XLA's classic CPU emitters unless ``XLA_FLAGS`` chooses (they
    compile rolljax's programs about twice as fast, same results); JAX's persistent cache (see the epilog), which
    also keeps ``rolljax paper``'s traced program (:mod:`rolljax._export_cache`)."""
    if "xla_cpu_use_fusion_emitters" not in (flags := os.environ.get("XLA_FLAGS", "")):
        os.environ["XLA_FLAGS"] = f"{flags} --xla_cpu_use_fusion_emitters=false".strip()
    cache = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "rolljax", "jax")
    given = jax.config.jax_compilation_cache_dir  # pyright: ignore[reportAttributeAccessIssue]  # set at run time
    for key, value in dict(enable_x64=True, enable_compilation_cache=not no_cache, compilation_cache_dir=given or cache,
                           persistent_cache_min_compile_time_secs=0.0).items():
        jax.config.update("jax_" + key, value)
    _TRACED["dir"] = None if no_cache else given or cache


def main(argv: Sequence[str] | None = None) -> int:
    """The console entry point (``paper`` when no command is given); it sets up its own process (``_own_process``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version")):
        argv.insert(0, "paper")
    try:
        _own_process(_parser().parse_args(argv).no_cache)
        run(argv)
    except SystemExit as exit_:  # --help, --version, or an argument error (argparse printed it)
        return exit_.code if isinstance(exit_.code, int) else 0
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
