"""The console command (``rolljax paper``, the main job; ``rolljax design``'s progress bar) and the README's code."""

import ast
import io
import os
import pathlib
import re
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
import pytest

from rolljax import cli, examples

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out, figures = io.StringIO(), tmp_path_factory.mktemp("paper")
    return cli.run(["paper", "--out", str(figures)], out=out), out.getvalue(), figures


def _rel(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0)))


def test_paper_numbers_against_the_closed_forms(paper_run):
    """What `rolljax paper` prints, `examples.paper_examples`, against the hand-derived closed forms of
    `rolljax.examples`, recomputed here at the stations it returns: autodiff agrees with the corrected
    forms, not with the printed (20) and (26); B rolls without slip with (16), slips with the printed (20)."""
    ex = paper_run[0]
    p, a, b = cli._PAPER, ex.disk, ex.viviani
    np.testing.assert_allclose(a.s, np.linspace(0.0, p["duration"], 4), rtol=0, atol=1e-15)
    cf = examples.disk_on_plane_closed_form(p["disk_radius"], p["curvature"], a.s, 1.0)
    frame = np.stack([cf.e1, cf.e2, cf.e3])  # (e_i, component, station)
    in_a = np.einsum("ni,ijn->jn", a.omega, frame)  # autodiff's frame components on the closed-form frame
    assert _rel(in_a, cf.omega) < 1e-13 and _rel(in_a, cf.omega_printed) > 0.5
    sigma_k = np.array([0.0, 1.0 / p["disk_radius"], p["curvature"]])  # (0, 1/R, k) along (e1, e2, e3)
    assert _rel(a.omega, np.broadcast_to(sigma_k, a.omega.shape)) < 1e-13
    np.testing.assert_allclose(a.omega_closed_form, np.broadcast_to(sigma_k, a.omega.shape), atol=1e-15)
    np.testing.assert_allclose(a.omega_printed, np.broadcast_to(sigma_k * [1, 1, -1], a.omega.shape), atol=1e-15)
    assert float(a.rolling.slip.max()) < 1e-9 and float(a.rolling_printed.slip.max()) > 0.5
    # V-B: the stations are evenly spaced samples of the roll it returns
    idx = np.linspace(0, p["steps"], 6).round().astype(int)
    np.testing.assert_array_equal(b.state, b.trajectory.state[idx])
    np.testing.assert_allclose(b.time, np.linspace(0.0, p["duration"], 6), atol=1e-12)
    vcf = examples.viviani_paraboloid_closed_form(p["cylinder_radius"], p["v0"], b.state[:, 0], b.state[:, 1])
    fixed, moving = b.kinematics.invariants_fixed, b.kinematics.invariants_moving
    assert _rel(fixed.speed, vcf.speed_fixed) < 1e-13 and _rel(fixed.speed, vcf.speed_fixed_printed) > 0.1
    assert _rel([fixed.kg, fixed.kn, fixed.tau_g], [vcf.kg, vcf.kn, vcf.tau_g]) < 1e-13
    assert _rel([moving.kg, moving.kn, moving.tau_g], [vcf.kg_moving, vcf.kn_moving, vcf.tau_g_moving]) < 1e-13
    assert _rel(b.kinematics.omega_contact, vcf.omega_contact.T) < 1e-13
    for field, value in zip(vcf._fields, vcf):  # the closed forms it returns are those
        np.testing.assert_allclose(np.asarray(getattr(b.closed_form, field)).T, value, rtol=1e-15, err_msg=field)
    assert float(b.rolling.slip.max()) < 1e-9 and float(b.rolling.frame.max()) < 1e-9


def test_paper_command(paper_run):
    """`rolljax paper` prints the summary of the numbers it returns and marks the errata; it writes the figure."""
    ex, text, figures = paper_run
    summary = ex.summary()
    for key in ("A omega vs corrected", "B speed", "B invariants L", "B invariants L'", "B omega"):
        assert summary[key] < 1e-13, (key, summary[key])
    assert summary["A omega vs printed (20)"] > 0.5 and summary["B speed vs printed (26)"] > 0.1
    assert summary["A slip (16)"] < 1e-9 and summary["B slip (16)"] < 1e-9 and summary["B frame (16)"] < 1e-9
    assert summary["A slip (20)"] > 0.5
    printed = dict(re.findall(r"^  (\S.*?)\s+([-+0-9.]+e[-+]\d+)$", text.split("Summary")[1], flags=re.M))
    assert printed.keys() == summary.keys()
    for key, value in summary.items():
        assert abs(float(printed[key]) - value) <= 5e-3 * value, (key, printed[key], value)
    assert text.count("ERRATUM") >= 3 and re.search(r"Done in \d+\.\d s\.", text)
    figure = figures / "rolljax_paper.png"
    assert f"Figure written to {figure}" in text and figure.stat().st_size > 10_000
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_console_script_help_and_unknown_command():
    exe = pathlib.Path(sys.executable).with_name("rolljax")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "rolljax.cli"]
    res = subprocess.run(cmd + ["--help"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "paper" in res.stdout and "design" in res.stdout and "--no-cache" in res.stdout
    res = subprocess.run(cmd + ["design", "--help"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "--max-steps" in res.stdout and "--no-figure" in res.stdout
    assert "--no-cache" in res.stdout
    res = subprocess.run(cmd + ["nonsense"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "invalid choice: 'nonsense'" in res.stderr


_SMALL_COMMAND = r"""
import sys
import jax, jax.numpy as jnp
from jax import monitoring
from rolljax import cli
events = []
monitoring.register_event_listener(lambda event, **kw: events.append(event))

def run(argv, out=None):  # in place of the command: one small program
    x = jax.jit(lambda x: jnp.sin(x) * 2.0)(jnp.arange(3.0))
    print(repr((str(x.dtype), events.count("/jax/compilation_cache/cache_hits"), jax.config.jax_compilation_cache_dir)))

cli.run = run
raise SystemExit(cli.main(sys.argv[1:]))
"""


def test_console_process_setup(tmp_path):
    """`rolljax` sets up its own process before its first computation: float64, XLA's classic CPU emitters (read
    back from XLA's dump of the options it compiled with) and JAX's persistent compilation cache in
    $XDG_CACHE_HOME/rolljax/jax, which a second process reads (cache hits); $JAX_COMPILATION_CACHE_DIR comes first,
    and `--no-cache` turns the cache off. `cli.main` runs with one small program in place of the command's."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("XLA_", "JAX_"))}
    xdg, own, dump = tmp_path / "xdg", tmp_path / "own", tmp_path / "dump"

    def start(*args, **extra):
        return subprocess.Popen([sys.executable, "-c", _SMALL_COMMAND, "paper", *args], env=dict(env, **extra),
                                text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def result(proc):
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err[-3000:]
        return ast.literal_eval(out.strip().splitlines()[-1])

    first = start(XDG_CACHE_HOME=str(xdg))
    no_cache = start("--no-cache", JAX_COMPILATION_CACHE_DIR=str(own), XLA_FLAGS=f"--xla_dump_to={dump}")
    assert result(first) == ("float64", 0, str(xdg / "rolljax" / "jax"))
    second = start(XDG_CACHE_HOME=str(xdg))
    assert result(no_cache) == ("float64", 0, str(own)) and not own.exists()
    options = [path.read_text() for path in dump.glob("*.debug_options")]
    assert options and all("xla_cpu_use_fusion_emitters: false" in text for text in options)
    dtype, hits, directory = result(second)
    assert hits >= 1 and directory == str(xdg / "rolljax" / "jax") and any((xdg / "rolljax" / "jax").iterdir())


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_design_progress_redraws_in_place_only_on_a_terminal():
    """`rolljax design`'s progress bar: `\\r` redraws on a terminal; a redirected log gets one line per step,
    each step once (fit reports its last step again when it stops)."""
    calls = [(1, 0.36), (2, 1e-4), (3, 1e-14), (3, 1e-14)]  # (step, loss = error^2)
    log, terminal = io.StringIO(), _Terminal()
    for out in (log, terminal):
        callback = cli._progress(out, goal=1e-6, width=30)
        for step, loss in calls:
            callback(step, loss, None)
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and len(lines) == 3
    assert [int(re.search(r"step +(\d+) ", line).group(1)) for line in lines] == [1, 2, 3]
    errors = [float(re.search(r"error (\S+) rad", line).group(1)) for line in lines]
    np.testing.assert_allclose(errors, [0.6, 1e-2, 1e-7], rtol=1e-2)
    # log scale from the first error, 0.6, to the goal: 30 log(0.6 / 0.01) / log(0.6 / 1e-6) = 9.2; full below
    assert [line.count("#") for line in lines] == [0, 9, 30]
    drawn = terminal.getvalue()
    assert "\n" not in drawn and drawn.split("\r") == ["", *lines, lines[-1]]


def test_plate_ball_argument_errors():
    with pytest.raises(ValueError, match="`turn` must be a nonzero finite scalar"):
        examples.plate_ball(turn=0.0)
    with pytest.raises(ValueError, match="`radius` must be a positive number"):
        examples.plate_ball(radius=-1.0)
    with pytest.raises(ValueError, match=r"`degree` must be a Python int >= 3"):
        examples.plate_ball(degree=2)
    with pytest.raises(ValueError, match=r"`interior` must have shape \(6, 2\), got shape \(5, 2\)"):
        examples.plate_ball().loss(np.zeros((5, 2)))


def _python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


# What each block must have computed, printed by an epilogue appended to the block (the blocks also
# assert their own checks: no slip, recovered parameters).
_EPILOGUES = [
    "print(repr((float(errors.slip.max()), str(errors.slip.dtype))))",
    "print(repr((tuple(w_grid.shape), str(w_grid.dtype))))",
    "print(repr((tuple(d.omega.shape), tuple(x.shape), str(d.omega.dtype))))",
    "print(repr((bool(result.converged), str(result.params.dtype))))",
    "jax.jit(lambda x: 2.0 * x)(1.0).block_until_ready()\n"
    "print(repr(len(os.listdir(jax.config.jax_compilation_cache_dir)) > 0))",
]


def test_readme_python_blocks_run_in_a_fresh_interpreter(tmp_path):
    """Each README block as a reader pastes it: a fresh `python`, none of the suite's configuration
    (no conftest, no x64, no XLA flags), run side by side on the two cores."""
    blocks = _python_blocks((ROOT / "README.md").read_text())
    assert len(blocks) == len(_EPILOGUES)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("XLA_", "JAX_"))}
    env["MPLBACKEND"] = "Agg"
    home = dict(env, HOME=str(tmp_path))  # the persistent cache's block writes to ~/.cache/jax
    procs = [subprocess.Popen([sys.executable, "-c", block + "\n" + epilogue], cwd=tmp_path, text=True,
                              env=home if "compilation_cache_dir" in block else env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE)
             for block, epilogue in zip(blocks, _EPILOGUES)]
    results = []
    for i, proc in enumerate(procs):
        out, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, f"README block {i} failed:\n{err[-3000:]}"
        assert "Float32Warning" not in err, f"README block {i} ran in float32:\n{err[-2000:]}"
        results.append(ast.literal_eval(out.strip().splitlines()[-1]))
    slip, dtype = results[0]
    assert slip < 1e-9 and dtype == "float64"
    assert results[1] == ((3, 1000, 3), "float64")
    assert results[2] == ((7, 3), (4, 3), "float64")
    assert results[3] == (True, "float64")
    assert results[4] is True and (tmp_path / ".cache" / "jax").is_dir()


def test_readme_commands():
    text = (ROOT / "README.md").read_text()
    bash = re.findall(r"```bash\n(.*?)```", text, flags=re.S)
    assert bash[0].strip() == 'python -m pip install -e ".[plot]" && rolljax paper'
    assert bash[1].strip() == 'python -m pip install -e ".[test]" && python -m pytest'
    assert bash[1].strip() in (ROOT / ".ci" / "run").read_text()


def test_traced_program_kept_between_processes(tmp_path):
    """The console commands' cache of traced programs (`rolljax._export_cache.cached_call`): the first call traces
    and keeps the program in a file; a later call with the same key runs the kept program without tracing (the
    function is not called); other options are another file; an unreadable file is traced and written again."""
    from rolljax import _export_cache

    calls = []

    def program():  # a new function per call, as in a new process (jax.jit keeps a trace per function)
        def fn():
            calls.append(1)
            x = jnp.linspace(0.0, 1.0, 5)
            return {"sin": jnp.sin(x), "pair": (jnp.sum(x), None)}

        return fn

    expected = np.sin(np.linspace(0.0, 1.0, 5))
    first = _export_cache.cached_call(program(), str(tmp_path), "small", 1)
    kept = list(tmp_path.glob("small-*.jax_exported"))
    assert calls == [1] and len(kept) == 1
    again = _export_cache.cached_call(program(), str(tmp_path), "small", 1)
    assert calls == [1]  # read back, not traced
    for result in (first, again):
        np.testing.assert_allclose(result["sin"], expected, rtol=1e-15)
        assert float(result["pair"][0]) == 2.5 and result["pair"][1] is None
    _export_cache.cached_call(program(), str(tmp_path), "small", 2)
    assert calls == [1, 1] and len(list(tmp_path.glob("small-*.jax_exported"))) == 2
    kept[0].write_bytes(b"not a program")
    np.testing.assert_allclose(_export_cache.cached_call(program(), str(tmp_path), "small", 1)["sin"], expected,
                               rtol=1e-15)
    assert calls == [1, 1, 1] and kept[0].stat().st_size > 100  # traced and written again
    assert _export_cache.cached_call(program(), None, "small", 1)["pair"][1] is None and calls == [1, 1, 1, 1]
