"""rolljax.plot writes the files it promises (matplotlib, Agg backend)."""

import jax.numpy as jnp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import rolljax  # noqa: E402
from rolljax import examples, plot, surfaces  # noqa: E402


def test_static_figure(tmp_path):
    contact = examples.sphere_on_torus()
    traj = rolljax.roll(contact, [0.0, 0.0], 1.0, 1.0, 10)
    fig, ax = plot.figure_3d()
    plot.surface_patch(ax, surfaces.torus(2.0, 0.7), (0, 1.0), (0, 1.0))
    line = plot.curve_with_frames(ax, contact.fixed, jnp.linspace(0, 1, 20), n_frames=3, scale=0.2)
    a, b = plot.bodies(ax, surfaces.torus(2.0, 0.7), ((0, 1.0), (0, 1.0)), surfaces.sphere(0.4), ((0.5, 2.5), (-1, 1)),
                       (traj.rotation[-1], traj.translation[-1]))
    plot.set_equal_aspect(ax)
    assert len(line.get_xdata()) == 20 and a is not None and b is not None
    out = tmp_path / "fig.png"
    fig.savefig(out)
    plt.close(fig)
    assert out.stat().st_size > 5_000 and out.read_bytes()[:4] == b"\x89PNG"


def test_animation_gif(tmp_path):
    contact = examples.sphere_on_torus()
    traj = rolljax.roll(contact, [0.0, 0.0], 1.0, 1.0, 6)
    path = plot.animate(str(tmp_path / "roll.gif"), traj, surfaces.torus(2.0, 0.7), ((0, 1.0), (0, 1.0)),
                        surfaces.sphere(0.4), ((0.3, 2.8), (-3, 3)), contact=contact, every=2, figsize=(3, 3))
    data = (tmp_path / "roll.gif").read_bytes()
    assert path.endswith("roll.gif") and data[:6] in (b"GIF89a", b"GIF87a") and len(data) > 5_000


def test_readme_figure_script(tmp_path):
    import importlib.util
    import pathlib

    script = pathlib.Path(__file__).resolve().parents[1] / "docs" / "make_figure.py"
    spec = importlib.util.spec_from_file_location("make_figure", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = module.main(str(tmp_path / "figure.png"))
    assert (tmp_path / "figure.png").stat().st_size > 20_000 and out.endswith("figure.png")
    assert (script.parent / "rolljax.png").exists()  # the committed copy the README shows
