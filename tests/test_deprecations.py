"""Renamed names keep working for one release: each old spelling warns with rolljax.DeprecatedNameWarning
(naming the new one, at the caller's line) and gives what the new one gives; no document shows an old one.

The renames are listed in CHANGELOG.md; this file checks each of them, and that README.md, docs/ and the
notebooks use only the new names.
"""

from __future__ import annotations

import inspect
import pathlib
import re
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rolljax
from rolljax import examples, losses, paths, surfaces

ROOT = pathlib.Path(__file__).resolve().parents[1]
DISK = examples.disk_on_plane(2.0, 0.5)
STATE = jnp.array([0.3, 0.3])
PLANE, BALL = surfaces.plane(), surfaces.sphere(2.0)
POINT = rolljax.ContactPoint(jnp.zeros(2), jnp.array([0.5 * np.pi, 0.0]), 0.3)

# (module, old attribute, new object's spelling in the message, the new object)
RENAMED_FUNCTIONS = [
    (rolljax, "angular_velocity_frame", "rolljax.angular_velocity_contact", rolljax.angular_velocity_contact),
    (rolljax, "roll_and_spin", "rolljax.angular_velocity_parts", rolljax.angular_velocity_parts),
    (rolljax, "hermite_path", "rolljax.paths.hermite", paths.hermite),
    (losses, "length", "rolljax.arc_length", rolljax.arc_length),
]


def _warns(new: str):
    return pytest.warns(rolljax.DeprecatedNameWarning, match=re.escape(new))


def test_the_warning_is_a_deprecation_warning():
    assert issubclass(rolljax.DeprecatedNameWarning, DeprecationWarning)
    assert "DeprecatedNameWarning" in (ROOT / "CHANGELOG.md").read_text()


@pytest.mark.parametrize("module, old, new, obj", RENAMED_FUNCTIONS, ids=[r[1] for r in RENAMED_FUNCTIONS])
def test_old_function_name_warns_and_is_the_new_function(module, old, new, obj):
    with _warns(new) as record:
        got = getattr(module, old)
    assert inspect.unwrap(got) is inspect.unwrap(obj)  # (rolljax's names carry the float32 check)
    assert record[0].filename == __file__  # the warning points at the line that used the old name
    assert old not in dir(module) and old not in vars(module)  # not part of the namespace
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018


def test_old_functions_give_the_new_values():
    """The aliases are the new functions; checked here on values against independent expressions."""
    with _warns("angular_velocity_contact"):
        old_frame = rolljax.angular_velocity_frame
    with _warns("angular_velocity_parts"):
        old_parts = rolljax.roll_and_spin
    kin = rolljax.kinematics(DISK, STATE)
    w = old_frame(DISK, STATE)
    # components along the contact frame: omega projected on e1, e2, e3 of A's frame
    f = kin.frame_fixed
    np.testing.assert_allclose(w, [jnp.dot(kin.omega, e) for e in (f.e1, f.e2, f.e3)], atol=1e-14)
    roll, spin = old_parts(DISK, STATE)
    np.testing.assert_allclose(roll + spin, kin.omega, atol=1e-14)
    np.testing.assert_allclose(spin, jnp.dot(kin.omega, f.e3) * f.e3, atol=1e-14)
    with _warns("rolljax.paths.hermite"):
        old_hermite = rolljax.hermite_path
    t = jnp.linspace(0.0, 1.0, 3)
    cubic = jnp.stack([t**3, t], -1)
    rates = jnp.stack([3 * t**2, jnp.ones_like(t)], -1)
    np.testing.assert_allclose(old_hermite(t, cubic, rates)(0.3), [0.3**3, 0.3], atol=1e-14)  # cubics are exact


def test_old_field_names_warn_and_read_the_new_fields():
    kin = rolljax.kinematics(DISK, STATE)
    with _warns("rolljax.Kinematics.omega_contact") as record:
        old = kin.omega_frame
    assert record[0].filename == __file__
    np.testing.assert_array_equal(old, kin.omega_contact)
    cf = examples.viviani_paraboloid_closed_form(1.5, 0.3, 1.0, 0.5)
    with _warns("rolljax.examples.VivianiClosedForm.omega_contact"):
        np.testing.assert_array_equal(cf.omega_frame, cf.omega_contact)


@pytest.mark.parametrize("fn", [rolljax.relative_curvature, rolljax.contact_pose], ids=lambda f: f.__name__)
def test_old_contact_keyword_warns_and_gives_the_same(fn):
    new = fn(PLANE, BALL, contact_point=POINT)
    with _warns(f"{fn.__name__}(contact_point=...)") as record:
        old = fn(PLANE, BALL, contact=POINT)
    assert record[0].filename == __file__
    for a, b in zip(old, new):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(TypeError, match="both `contact_point` and its old name `contact`"):
        fn(PLANE, BALL, contact_point=POINT, contact=POINT)


def test_omega_tracking_old_keyword_and_value():
    # a batch of two states from the eager kinematics (compiled once for both), as kinematics_at gives
    kin = jax.tree.map(lambda *x: jnp.stack(x), rolljax.kinematics(DISK, jnp.zeros(2)), rolljax.kinematics(DISK, STATE))
    target = jnp.array([[0.1, 0.2, 0.3], [0.0, -0.1, 0.2]])
    new = losses.omega_tracking(kin, target, "roll", omega_coordinates="contact")
    # independent: the roll part compares the first two contact-frame components only
    np.testing.assert_allclose(new, jnp.mean(jnp.sum((kin.omega_contact[:, :2] - target[:, :2]) ** 2, -1)),
                               rtol=1e-14)
    with _warns('omega_tracking(omega_coordinates="contact")'):
        assert losses.omega_tracking(kin, target, "roll", "darboux") == new
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        assert losses.omega_tracking(kin, target, "roll", frame="darboux") == new
    assert {type(w.message) for w in record} == {rolljax.DeprecatedNameWarning} and len(record) == 2
    assert all(w.filename == __file__ for w in record)


# ----------------------------------------------------------------------------- no document shows an old name

OLD_SPELLINGS = [
    r"\bangular_velocity_frame\b", r"\broll_and_spin\b", r"\bhermite_path\b", r"\blosses\.length\b",
    r"\bomega_frame\b", r"""["']darboux["']""", r"\bomega_tracking\([^)]*\bframe\s*=",
    r"\b(relative_curvature|contact_pose)\([^)]*\bcontact\s*=",
]
DOCUMENTS = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "docs").glob("*.py"),
                    *(ROOT / "notebooks").glob("[0-9][0-9]_*.py"), *(ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"),
                    *(ROOT / "benchmarks").glob("*.py")])


@pytest.mark.parametrize("path", DOCUMENTS, ids=[p.name for p in DOCUMENTS])
def test_documents_use_the_new_names(path):
    text = path.read_text()
    found = [m.group(0) for pattern in OLD_SPELLINGS for m in re.finditer(pattern, text)]
    assert not found, f"{path.name} shows deprecated names {found} (CHANGELOG.md lists their new names)"


def test_the_document_check_can_fail():
    text = "w = rolljax.angular_velocity_frame(c, s)\nlosses.omega_tracking(kin, t, frame='darboux')"
    assert sum(len(re.findall(p, text)) for p in OLD_SPELLINGS) == 3
