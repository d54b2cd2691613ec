"""Trajectories for the rest of the ecosystem: quaternions, jaxlie, MuJoCo, files (docs/interop.md).

Three drives compile once each (module fixtures), batched by ``jax.vmap`` where a batch is needed:
``roll_forward`` on charts (a ball of radius 0.5 on the plane, two starts), the chart-free drive (a ball of
radius 0.5 on a fixed ball of radius 2, two angular velocities) and ``roll`` (the paper's disk on a plane
path of curvature 0.5). Every angular velocity turns B several times, so the quaternion's ``w`` crosses 0.
Independent references: scipy's matrix exponential, fourth-order finite differences, jaxlie's SO3/SE3,
MuJoCo's collision detector and kinematics, NumPy's and Python's CSV readers. docs/interop.md's python blocks
run too (one more compiled ``roll_forward``: the page's own surfaces), and their results are checked.
"""

from __future__ import annotations

import contextlib
import csv
import importlib.util
import io
import pathlib
import re

import jax
import jax.numpy as jnp
import jaxlie
import mujoco
import numpy as np
import pytest
import scipy.linalg

import rolljax
from rolljax import examples, surfaces
from rolljax._geometry import so3 as _so3

ROOT = pathlib.Path(__file__).resolve().parents[1]
STEPS, DURATION = 400, 20.0
RADIUS, BIG = 0.5, 2.0
OMEGA_PLANE = np.array([0.0, 1.0, 0.3])  # rolling about y with spin about the normal, in A's coordinates
OMEGAS_BALL = np.array([[1.0, 0.5, 0.2], [0.2, -1.0, 0.4]])


def _member(batched, i):
    return jax.tree.map(lambda x: x[i], batched)


def _hat(w):
    """[w]_x in NumPy, (..., 3) -> (..., 3, 3)."""
    z = np.zeros_like(w[..., 0])
    return np.stack([np.stack([z, -w[..., 2], w[..., 1]], -1), np.stack([w[..., 2], z, -w[..., 0]], -1),
                     np.stack([-w[..., 1], w[..., 0], z], -1)], -2)


def _samples(value, trajectory):
    """A field's samples, batch axes folded into one: (m, ...)."""
    value = np.asarray(value)
    return value.reshape((-1,) + value.shape[trajectory.time.ndim:])


_from_quaternion = jax.jit(_so3.from_quaternion)
_to_quaternion = jax.jit(_so3.to_quaternion)


@pytest.fixture(scope="module")
def forward():
    """ForwardTrajectory, batch of 2: a ball on the plane from two contacts, the same constant omega."""
    c0 = rolljax.ContactPoint(jnp.zeros(2), jnp.array([0.5 * np.pi, 0.0]), 0.5 * np.pi)
    starts = jax.tree.map(lambda x: jnp.stack([x, x + 0.3]), c0)
    run = jax.vmap(lambda c: rolljax.roll_forward(surfaces.plane(), surfaces.sphere(RADIUS), c,
                                                  jnp.asarray(OMEGA_PLANE), DURATION, STEPS))
    return jax.tree.map(np.asarray, run(starts))  # NumPy from here: no eager JAX operation to compile


@pytest.fixture(scope="module")
def motion():
    """Motion (chart-free), batch of 2: a ball on a fixed ball, two constant omegas, B turned at the start."""
    turned = scipy.linalg.expm(_hat(np.array([0.7, 0.0, 0.0])))  # B's point -radius R0^T e_z touches A's top
    c0 = rolljax.AmbientContact(jnp.array([0.0, 0.0, BIG]), jnp.asarray(-RADIUS * turned[2]), jnp.asarray(turned))
    starts = jax.tree.map(lambda x: jnp.stack([x, x]), c0)
    run = jax.vmap(lambda c, w: rolljax.roll_forward(surfaces.implicit_sphere(BIG), surfaces.implicit_sphere(RADIUS),
                                                     c, w, DURATION, STEPS))
    return jax.tree.map(np.asarray, run(starts, jnp.asarray(OMEGAS_BALL)))


@pytest.fixture(scope="module")
def rolled():
    """Trajectory (``roll``): the disk of radius 1 on a plane path of curvature 0.5, omega not constant.

    Its fields stay JAX arrays (the other two are NumPy arrays): every method takes either."""
    return rolljax.roll(examples.disk_on_plane(1.0, 0.5), [0.0, 0.0], 1.0, DURATION, STEPS)


@pytest.fixture(scope="module")
def docs():
    """docs/interop.md's python blocks, run in order in one namespace (each uses the names of the ones before), as a
    reader runs them: JAX's default rank promotion (the page's jaxlie calls broadcast over the samples)."""
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "interop.md").read_text(), flags=re.S)
    assert len(blocks) == 3
    space = {"__name__": "interop_md"}
    with jax.numpy_rank_promotion("allow"), contextlib.redirect_stdout(io.StringIO()) as out:
        for i, block in enumerate(blocks):
            exec(compile(block, f"docs/interop.md block {i}", "exec"), space)
    space["printed"] = out.getvalue()
    return space


def test_docs_blocks_do_what_their_comments_say(docs, forward):
    """jaxlie's views of the page's ball (the forward fixture's first member), MuJoCo's contact at every sample (the
    block asserts it), and the files read back."""
    traj = docs["traj"]
    for name in ("time", "rotation", "translation", "point_fixed", "point_moving"):
        np.testing.assert_allclose(np.asarray(getattr(traj, name)), getattr(forward, name)[0], rtol=0, atol=1e-13)
    rotation = np.asarray(traj.rotation)
    assert np.abs(np.asarray(docs["so3"].as_matrix()) - rotation).max() < 1e-14
    assert np.abs(np.asarray(docs["contact_on_a"]) - np.asarray(traj.point_fixed)).max() < 1e-12
    q, wxyz = np.asarray(traj.quaternion), np.asarray(docs["wxyz"])
    assert np.abs(np.sign(np.sum(wxyz * q, -1, keepdims=True)) * wxyz - q).max() < 1e-14
    assert np.abs(np.asarray(docs["rotation"]) - rotation).max() < 1e-14
    np.testing.assert_array_equal(np.asarray(docs["translation"]), np.asarray(traj.translation))
    assert docs["k"] == STEPS  # the MuJoCo loop checked every sample
    back = docs["back"]
    assert type(back) is rolljax.ForwardTrajectory
    for name in traj._fields:
        x, y = getattr(traj, name), getattr(back, name)
        assert (x is None and y is None) or np.asarray(x).tobytes() == np.asarray(y).tobytes(), name
    np.testing.assert_array_equal(docs["table"]["qw"], q[:, 0])
    assert docs["printed"].strip()


@pytest.fixture(scope="module", params=["forward", "motion", "rolled"])
def trajectory(request):
    return request.getfixturevalue(request.param)


# ----------------------------------------------------------------------------- quaternions


def test_quaternion_is_unit_and_is_the_rotation(trajectory):
    q = np.asarray(trajectory.quaternion)
    assert q.shape == trajectory.time.shape + (4,)
    assert np.abs(np.linalg.norm(q, axis=-1) - 1.0).max() < 1e-14
    assert np.abs(np.asarray(_from_quaternion(q)) - np.asarray(trajectory.rotation)).max() < 1e-14
    # and by the textbook formula, written out here
    w, x, y, z = np.moveaxis(q, -1, 0)
    matrix = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)
    assert np.abs(matrix - np.asarray(trajectory.rotation)).max() < 1e-14


def test_quaternion_is_continuous_where_w_crosses_zero(trajectory):
    q = np.asarray(trajectory.quaternion)
    assert q[..., 0].min() < -0.5 and q[..., 0].max() > 0.5  # B turned past half a turn: w changed sign
    assert np.all(q[..., 0, 0] >= 0.0)
    dots = np.sum(q[..., 1:, :] * q[..., :-1, :], axis=-1)
    # consecutive samples a small rotation apart: q_k . q_k+1 = cos(angle / 2) close to 1
    step = np.max(np.linalg.norm(np.asarray(trajectory.omega), axis=-1)) * DURATION / STEPS
    assert dots.min() >= np.cos(0.6 * step)
    # without the sign choice (w >= 0 at every sample) the sequence jumps where w crosses 0
    raw = np.asarray(_to_quaternion(trajectory.rotation))
    assert np.sum(raw[..., 1:, :] * raw[..., :-1, :], axis=-1).min() < -0.9


def test_batched_quaternion_is_each_members(forward, motion):
    for batched in (forward, motion):
        q = np.asarray(batched.quaternion)
        assert q.shape == (2, STEPS + 1, 4)
        for i in range(2):
            np.testing.assert_array_equal(q[i], np.asarray(_member(batched, i).quaternion))
        np.testing.assert_array_equal(q, np.asarray(jax.vmap(lambda t: t.quaternion)(batched)))


def _derivative(values, dt):
    """Fourth-order central differences along axis 0, at samples 2 .. n-3."""
    return (values[:-4] - 8 * values[1:-3] + 8 * values[3:-1] - values[4:]) / (12 * dt)


def test_omega_is_the_spatial_rate(trajectory):
    """d rotation/dt = [omega]_x rotation (left), not rotation [omega]_x (right, the body rate)."""
    flat_members = [trajectory] if trajectory.time.ndim == 1 else [_member(trajectory, i) for i in range(2)]
    for traj in flat_members:
        rotation, omega = np.asarray(traj.rotation), np.asarray(traj.omega)
        time = np.asarray(traj.time)
        dt = time[1] - time[0]
        rate = _derivative(rotation, dt)
        spatial = _hat(omega[2:-2]) @ rotation[2:-2]
        body = rotation[2:-2] @ _hat(omega[2:-2])
        assert np.abs(rate - spatial).max() < 1e-6 * np.abs(omega).max()
        assert np.abs(rate - body).max() > 0.1  # the other convention is far off


def test_constant_spatial_omega_is_a_matrix_exponential(forward, motion):
    """R(t + dt) = exp(dt [omega]) R(t), for omega constant in A's coordinates: R(t) = expm(t [omega]) R(0)."""
    for batched, omegas in ((forward, [OMEGA_PLANE] * 2), (motion, OMEGAS_BALL)):
        for i, omega in enumerate(omegas):
            traj = _member(batched, i)
            rotation = np.asarray(traj.rotation)
            for k in (1, STEPS // 3, STEPS):
                turn = scipy.linalg.expm(float(traj.time[k]) * _hat(omega))
                assert np.abs(rotation[k] - turn @ rotation[0]).max() < 2e-5  # RK4's global error
                if k == STEPS:
                    assert np.abs(rotation[k] - rotation[0] @ turn).max() > 0.1  # not the body rate
            step = scipy.linalg.expm(float(traj.time[1]) * _hat(omega))
            assert np.abs(rotation[1:] - step @ rotation[:-1]).max() < 5e-8  # RK4's error in one step


# ----------------------------------------------------------------------------- jaxlie


@jax.jit
def _jaxlie_views(q, translation, point_moving, point_fixed, rotation):
    """jaxlie's views of one sample (vmapped below): its SO3/SE3 from rolljax's quaternion and back."""
    so3 = jaxlie.SO3(wxyz=q)
    pose = jaxlie.SE3.from_rotation_and_translation(so3, translation)
    return dict(matrix=so3.as_matrix(), carried=pose @ point_moving, back=pose.inverse() @ point_fixed,
                wxyz=jaxlie.SO3.from_matrix(rotation).wxyz, homogeneous=pose.as_matrix(), wxyz_xyz=pose.wxyz_xyz)


def test_jaxlie_so3_and_se3(forward, motion, rolled):
    kinds = (forward, motion, rolled)  # every sample of the three, in one vmapped call

    def flat(name):
        return np.concatenate([_samples(getattr(t, name), t) for t in kinds])

    q, rotation, translation = flat("quaternion"), flat("rotation"), flat("translation")
    point_fixed, point_moving = flat("point_fixed"), flat("point_moving")
    views = jax.tree.map(np.asarray, jax.vmap(_jaxlie_views)(q, translation, point_moving, point_fixed, rotation))
    assert np.abs(views["matrix"] - rotation).max() < 1e-14  # jaxlie.SO3(wxyz=quaternion) is the rotation
    # B's contact point in B's coordinates, carried into A by the SE3, is A's contact point, and back
    assert np.abs(views["carried"] - point_fixed).max() < 1e-12
    assert np.abs(views["back"] - point_moving).max() < 1e-12
    # back: the rotation matrix to jaxlie gives the same quaternion up to sign
    sign = np.sign(np.sum(views["wxyz"] * q, axis=-1, keepdims=True))
    assert np.abs(sign * views["wxyz"] - q).max() < 1e-14
    assert np.abs(views["homogeneous"][:, :3, :3] - rotation).max() < 1e-14
    np.testing.assert_array_equal(views["homogeneous"][:, :3, 3], translation)
    # jaxlie's SE3 parameters are MuJoCo's qpos with the two halves swapped
    qpos = np.concatenate([_samples(rolljax.qpos(t), t) for t in kinds])
    np.testing.assert_array_equal(views["wxyz_xyz"], np.concatenate([qpos[:, 3:], qpos[:, :3]], -1))


# ----------------------------------------------------------------------------- qpos under JAX


def test_qpos_is_translation_and_quaternion(trajectory):
    qpos = np.asarray(rolljax.qpos(trajectory))
    assert qpos.shape == trajectory.time.shape + (7,)
    np.testing.assert_array_equal(qpos[..., :3], np.asarray(trajectory.translation))
    np.testing.assert_array_equal(qpos[..., 3:], np.asarray(trajectory.quaternion))


def test_qpos_jit_vmap_grad(forward):
    expected = np.asarray(rolljax.qpos(forward))
    np.testing.assert_allclose(np.asarray(jax.jit(jax.vmap(rolljax.qpos))(forward)), expected, rtol=0, atol=1e-15)
    traj = jax.tree.map(lambda x: x[0, ::40], forward)  # 11 samples of the first
    axis, shift = jnp.array([0.3, -0.5, 0.8]), jnp.array([[1.0, 2.0, -1.0]])

    @jax.jit
    def moved(a):  # B turned by a about a fixed axis of A and shifted by a * shift
        turn = jnp.broadcast_to(_so3.exp(a * axis), traj.rotation.shape)
        return rolljax.qpos(traj._replace(rotation=turn @ traj.rotation, translation=traj.translation + a * shift))

    a, h = 0.2, 1e-5
    jac = np.asarray(jax.jit(jax.jacfwd(moved))(a))
    fd = (np.asarray(moved(a + h)) - np.asarray(moved(a - h))) / (2 * h)
    assert np.all(np.isfinite(jac)) and np.abs(jac).max() > 0.1
    assert np.abs(jac - fd).max() < 1e-8
    weights = jnp.linspace(-1.0, 1.0, 7)[None, :]
    grad = jax.jit(jax.grad(lambda a: jnp.sum(moved(a) * weights)))(a)
    assert abs(float(grad) - float(np.sum(jac * np.asarray(weights)))) < 1e-11


# ----------------------------------------------------------------------------- MuJoCo

_PLANE_XML = f"""<mujoco>
  <worldbody>
    <geom name="A" type="plane" size="0 0 1" margin="1e-6"/>
    <body name="B"><freejoint/><geom name="B" type="sphere" size="{RADIUS}" margin="1e-6"/></body>
  </worldbody>
</mujoco>"""
_BALL_XML = f"""<mujoco>
  <worldbody>
    <geom name="A" type="sphere" size="{BIG}" margin="1e-6"/>
    <body name="B"><freejoint/><geom name="B" type="sphere" size="{RADIUS}" margin="1e-6"/></body>
  </worldbody>
</mujoco>"""


def _mujoco_contacts(xml, traj):
    """MuJoCo's contact at each sample of ``traj`` (its qpos and the qvel of the docs), and B's velocity."""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    geom_a, geom_b = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("A", "B"))
    body_b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "B")
    qpos = np.asarray(rolljax.qpos(traj))
    rotation, omega = np.asarray(traj.rotation), np.asarray(traj.omega)
    origin_velocity = np.cross(omega, np.asarray(traj.translation) - np.asarray(traj.point_fixed))  # no slip
    out = {"pos": [], "normal": [], "dist": [], "omega": [], "contact_velocity": []}
    velocity = np.zeros(6)
    for k in range(qpos.shape[0]):
        data.qpos[:] = qpos[k]
        data.qvel[:] = np.concatenate([origin_velocity[k], rotation[k].T @ omega[k]])
        mujoco.mj_forward(model, data)
        assert data.ncon == 1
        contact = data.contact[0]
        assert tuple(contact.geom) == (geom_a, geom_b)  # MuJoCo's normal points from geom1 (A) to geom2 (B)
        out["pos"].append(contact.pos.copy())
        out["normal"].append(contact.frame[:3].copy())  # the contact frame's first row
        out["dist"].append(contact.dist)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body_b, velocity, 0)  # world frame
        out["omega"].append(velocity[:3].copy())
        out["contact_velocity"].append(velocity[3:] + np.cross(velocity[:3], contact.pos - data.xpos[body_b]))
    return {name: np.array(values) for name, values in out.items()}


@pytest.mark.parametrize("xml, which", [(_PLANE_XML, "forward"), (_BALL_XML, "motion")], ids=["plane", "ball"])
def test_mujoco_contact_is_rolljax_contact(xml, which, request):
    batched = request.getfixturevalue(which)
    for i in range(2):
        traj = _member(batched, i)
        found = _mujoco_contacts(xml, traj)
        point_fixed, normal = np.asarray(traj.point_fixed), np.asarray(traj.normal)
        carried = np.einsum("nij,nj->ni", np.asarray(traj.rotation), np.asarray(traj.point_moving))
        assert np.abs(found["dist"]).max() < 1e-9  # no penetration, no gap
        assert np.abs(found["pos"] - point_fixed).max() < 1e-9  # midway between the surfaces: the contact point
        assert np.abs(found["pos"] - (carried + np.asarray(traj.translation))).max() < 1e-9
        assert np.abs(found["normal"] - normal).max() < 1e-9
        # qvel = [origin velocity, rotation.T @ omega]: MuJoCo's world angular velocity is omega, and B's
        # material point at the contact is at rest (rolling without slip)
        assert np.abs(found["omega"] - np.asarray(traj.omega)).max() < 1e-12
        assert np.abs(found["contact_velocity"]).max() < 1e-9
    # the origin velocity used above is the derivative of the translation
    traj = _member(batched, 0)
    dt = float(traj.time[1] - traj.time[0])
    velocity = np.cross(np.asarray(traj.omega), np.asarray(traj.translation) - np.asarray(traj.point_fixed))
    assert np.abs(_derivative(np.asarray(traj.translation), dt) - velocity[2:-2]).max() < 1e-6


def test_replay_model_has_free_joint_coordinates(forward):
    """docs/make_mujoco_figure.py's ball on three slides and a ball joint takes qpos as a free joint does."""
    spec = importlib.util.spec_from_file_location("make_mujoco_figure", ROOT / "docs" / "make_mujoco_figure.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)  # defines the model and the replay; runs nothing
    model = mujoco.MjModel.from_xml_string(script.model_xml(0.02))
    data = mujoco.MjData(model)
    assert (model.nq, model.nv, model.nu) == (7, 6, 4)
    assert [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[i, 0]) for i in range(4)] == \
        ["x", "x", "y", "y"]  # ctrl = [x, x velocity, y, y velocity]
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "B")
    traj = _member(forward, 0)
    qpos = np.asarray(rolljax.qpos(traj))
    for k in (0, STEPS // 2, STEPS):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        assert np.abs(data.xpos[body] - traj.translation[k]).max() < 1e-15
        assert np.abs(data.xmat[body].reshape(3, 3) - traj.rotation[k]).max() < 1e-14


# ----------------------------------------------------------------------------- files


def _assert_identical(a, b):
    assert type(a) is type(b)
    assert a._fields == b._fields
    for name in a._fields:
        x, y = getattr(a, name), getattr(b, name)
        if x is None or y is None:
            assert x is None and y is None, name
            continue
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name  # bit for bit, NaNs included


def test_npz_round_trip_is_exact(trajectory, tmp_path):
    path = tmp_path / "trajectory.npz"
    trajectory.save(path)
    back = rolljax.load(path)
    _assert_identical(trajectory, back)
    assert back.regular.dtype == np.bool_ and back.time.dtype == np.float64
    np.testing.assert_array_equal(np.asarray(back.quaternion), np.asarray(trajectory.quaternion))
    back.save(str(tmp_path / "again.npz"))  # NumPy fields save the same way, to the same bytes of data
    _assert_identical(back, rolljax.load(str(tmp_path / "again.npz")))


def test_npz_keeps_none_fields_odd_dtypes_and_nan(rolled, tmp_path):
    n = 5
    sparse = rolljax.Trajectory(*(np.asarray(v)[:n] for v in rolled[:6]))  # the six-field form: the rest None
    assert sparse.point_fixed is None
    odd = np.array([[1.0, np.nan, -0.0], [np.inf, 2.0, -np.inf], [0.0] * 3, [0.0] * 3, [0.0] * 3])
    sparse = sparse._replace(time=np.arange(n, dtype=np.float32), omega=odd,
                             regular=np.array([True, True, False, False, False]))
    sparse.save(tmp_path / "sparse.npz")
    back = rolljax.load(tmp_path / "sparse.npz")
    _assert_identical(sparse, back)
    assert back.time.dtype == np.float32 and np.signbit(back.omega[0, 2]) and np.isnan(back.omega[0, 1])
    with np.load(tmp_path / "sparse.npz", allow_pickle=False) as data:  # plain NumPy reads it, no pickles
        assert str(data["__rolljax_kind__"]) == "Trajectory"
        assert "point_fixed" in list(data["__rolljax_none__"]) and "point_fixed" not in data.files


def _read_csv(path):
    with open(path, newline="") as file:
        rows = list(csv.reader(file))
    return rows[0], np.array(rows[1:], dtype=np.float64)


CSV_HEADER = ["time", "x", "y", "z", "qw", "qx", "qy", "qz", "point_fixed_x", "point_fixed_y", "point_fixed_z",
              "point_moving_x", "point_moving_y", "point_moving_z", "normal_x", "normal_y", "normal_z"]


def test_csv_columns(forward, rolled, tmp_path):
    for traj in (_member(forward, 1), rolled):
        path = tmp_path / "trajectory.csv"
        traj.save(path)
        header, table = _read_csv(path)
        assert header == CSV_HEADER
        expected = np.concatenate([np.asarray(traj.time)[:, None], np.asarray(rolljax.qpos(traj)),
                                   np.asarray(traj.point_fixed), np.asarray(traj.point_moving),
                                   np.asarray(traj.normal)], axis=1)
        np.testing.assert_array_equal(table, expected)  # 17 significant digits: float64 read back exactly
        named = np.genfromtxt(path, delimiter=",", names=True)
        np.testing.assert_array_equal(named["qw"], np.asarray(traj.quaternion)[:, 0])
    # a field that is None leaves its columns out
    sparse = rolljax.Trajectory(*rolled[:6])
    sparse.save(tmp_path / "sparse.csv")
    header, table = _read_csv(tmp_path / "sparse.csv")
    assert header == CSV_HEADER[:8] and table.shape == (STEPS + 1, 8)


def test_file_errors_name_the_argument(forward, rolled, tmp_path):
    with pytest.raises(ValueError, match=r"`path` ends in \.csv.*shape \(2, 401\).*\.npz"):
        forward.save(tmp_path / "batched.csv")
    forward.save(tmp_path / "batched.npz")  # whole, batch axis included
    assert rolljax.load(tmp_path / "batched.npz").time.shape == (2, STEPS + 1)
    for bad in (3, None, True, ["a.npz"], b"a.npz"):
        with pytest.raises(TypeError, match=r"`path` must be a str or os\.PathLike"):
            rolled.save(bad)
        with pytest.raises(TypeError, match=r"`path` must be a str or os\.PathLike"):
            rolljax.load(bad)
    for bad in ("trajectory", "trajectory.txt", "trajectory.npy", tmp_path / "t.json"):
        with pytest.raises(ValueError, match=r"`path` must end in \.npz .* or \.csv"):
            rolled.save(bad)
    with pytest.raises(FileNotFoundError, match=r"`path` must be in an existing directory"):
        rolled.save(tmp_path / "no" / "such" / "dir.npz")
    with pytest.raises(FileNotFoundError, match=r"`path` must name an existing file"):
        rolljax.load(tmp_path / "missing.npz")
    rolled.save(tmp_path / "table.csv")
    with pytest.raises(ValueError, match=r"`path` must be a \.npz .*genfromtxt"):
        rolljax.load(tmp_path / "table.csv")
    np.savez(tmp_path / "other.npz", time=np.zeros(3))
    with pytest.raises(ValueError, match=r"`path` must be a \.npz written by rolljax's save.*__rolljax_kind__"):
        rolljax.load(tmp_path / "other.npz")
    (tmp_path / "broken.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"`path` must be a \.npz written by rolljax's save"):
        rolljax.load(tmp_path / "broken.npz")
    fields = dict(np.load(tmp_path / "batched.npz"))
    np.savez(tmp_path / "alien.npz", **{**fields, "__rolljax_kind__": np.array("Spline")})
    with pytest.raises(ValueError, match=r"`path` must hold a trajectory of a known type .*'Spline'"):
        rolljax.load(tmp_path / "alien.npz")
    with pytest.raises(TypeError, match=r"`trajectory\.time` must be a concrete array"):
        jax.jit(lambda t: rolled._replace(time=t).save(tmp_path / "traced.npz"))(rolled.time)
    with pytest.raises(TypeError, match=r"`trajectory` must be a rolljax trajectory"):
        rolljax.qpos((rolled.rotation, rolled.translation))
    with pytest.raises(ValueError, match=r"`trajectory\.rotation` and `trajectory\.translation` must have shapes"):
        rolljax.qpos(rolled._replace(rotation=rolled.rotation[0], translation=rolled.translation[0]))
