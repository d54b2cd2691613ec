"""The main job (``rolljax paper``) and the README's example code."""

import io
import pathlib
import re
import subprocess
import sys

import numpy as np

from rolljax import cli

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_paper_command(tmp_path):
    out = io.StringIO()
    err = cli.paper(["--out", str(tmp_path)], out=out)
    text = out.getvalue()
    # autodiff agrees with the corrected closed forms, not with the printed ones
    for key in ("A omega vs corrected", "B speed", "B invariants L", "B invariants L'", "B omega"):
        assert err[key] < 1e-13, (key, err[key])
    assert err["A omega vs printed (20)"] > 0.5
    assert err["B speed vs printed (26)"] > 0.1
    # the motion: rolling without slip with (16), slipping with the printed (20)
    assert err["A slip (16)"] < 1e-9 and err["B slip (16)"] < 1e-9 and err["B frame (16)"] < 1e-9
    assert err["A slip (20)"] > 0.5
    assert text.count("ERRATUM") >= 3
    figure = tmp_path / "rolljax_paper.png"
    assert figure.exists() and figure.stat().st_size > 10_000
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_console_script_help_and_unknown_command():
    exe = pathlib.Path(sys.executable).with_name("rolljax")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "rolljax.cli"]
    res = subprocess.run(cmd + ["--help"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "paper" in res.stdout
    res = subprocess.run(cmd + ["nonsense"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "unknown command 'nonsense'" in res.stderr


def _python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_python_blocks_run():
    blocks = _python_blocks((ROOT / "README.md").read_text())
    assert len(blocks) >= 4
    spaces = []
    for block in blocks:
        namespace = {}
        exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
        spaces.append(namespace)
    # the blocks assert their own checks (no slip, recovered parameters); make sure they ran to the end
    assert float(spaces[0]["errors"].slip.max()) < 1e-9
    assert np.asarray(spaces[1]["w_grid"]).shape == (3, 1000, 3)
    assert spaces[2]["d"].omega.shape == (7, 3) and spaces[2]["x"].shape == (4, 3)
    assert spaces[3]["result"].converged


def test_readme_commands():
    text = (ROOT / "README.md").read_text()
    bash = re.findall(r"```bash\n(.*?)```", text, flags=re.S)
    assert bash[0].strip() == 'python -m pip install -e ".[plot]" && rolljax paper'
    assert bash[1].strip() == 'python -m pip install -e ".[test]" && python -m pytest'
    assert bash[1].strip() in (ROOT / ".ci" / "run").read_text()
