"""What every trajectory type offers beyond its fields: quaternions, MuJoCo's coordinates, files.

:class:`~rolljax.Trajectory` (``roll``), :class:`~rolljax.ForwardTrajectory` (``roll_forward`` and
``roll_along`` on charts) and :class:`~rolljax.Motion` (the chart-free drive) are NamedTuples of
arrays whose leading axis (after any batch axes) is the sample.  Each is declared as a NamedTuple
of its fields and a subclass that adds :class:`TrajectoryMethods`, so the methods are written once;
they read the fields by name (``_asdict()``), and a field may be None.

Orientation convention, the same in every trajectory: ``rotation`` maps B's coordinates to A's,
``x_A = rotation @ x_B + translation``, and ``omega`` is the spatial (left) angular velocity in A's
coordinates, ``d rotation / dt = [omega]_x rotation``, so that over a short step
``rotation(t + dt) = exp(dt [omega]_x) rotation(t)`` (B's body rate is ``rotation.T @ omega``).

Other libraries (``docs/interop.md``):

* jaxlie: ``jaxlie.SO3(wxyz=trajectory.quaternion)`` is ``rotation`` and
  ``jaxlie.SE3.from_rotation_and_translation(that, translation)`` is B's pose; back,
  ``jaxlie.SO3.from_matrix(rotation).wxyz`` is ``+-quaternion``.
* MuJoCo: :func:`qpos` is B's free-joint coordinates, ``[x, y, z, qw, qx, qy, qz]``, for A the world
  (a fixed body at the origin) and B's body frame the frame of B's surface.
* Files: :meth:`TrajectoryMethods.save` writes ``.npz`` (every field, exactly; :func:`load` reads it
  back) or ``.csv`` (time, pose and contact, for spreadsheets and other languages; columns in
  :data:`rolljax._trajectories.files.CSV_COLUMNS`).
"""

from __future__ import annotations

import functools
import os
from typing import TYPE_CHECKING, Any, Union

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._geometry.so3 import quaternion_continuous, to_quaternion
from . import files as _io

if TYPE_CHECKING:  # (types.py imports this module)
    from .types import ForwardTrajectory, Motion, Trajectory

Array = jax.Array
PathLike = Union[str, "os.PathLike[str]"]

#: Every trajectory type, by class name (filled by :class:`TrajectoryMethods` subclasses).
KINDS: dict[str, type] = {}


class TrajectoryMethods:
    """Methods shared by the trajectory types (a mixin of NamedTuples: no fields, no state).

    :attr:`quaternion` (B's orientation, ``(..., n, 4)``) and :meth:`save` (to ``.npz`` or ``.csv``); the
    functions :func:`rolljax.qpos` (MuJoCo's free-joint coordinates) and :func:`rolljax.load` (a saved
    ``.npz`` back) take any trajectory.
    """

    __slots__ = ()

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        KINDS[cls.__name__] = cls

    @property
    def quaternion(self) -> Array:
        """``(..., n, 4)``: B's orientation as unit quaternions ``(w, x, y, z)``, continuous in sign.

        The quaternion of ``rotation`` (Shepperd's method, :func:`rolljax._geometry.so3.to_quaternion`), with
        the sign of each sample chosen so that consecutive samples have a non-negative dot product
        (``q`` and ``-q`` are the same rotation): the sequence is continuous along the motion and
        starts with ``w >= 0``.  Scalar first, as MuJoCo and ``jaxlie.SO3(wxyz=...)`` expect.
        """
        return _quaternion(jnp.asarray(self.rotation))  # type: ignore[attr-defined]

    def save(self, path: PathLike) -> None:
        """Write the trajectory to ``path``: ``.npz`` (every field, exactly) or ``.csv`` (a table).

        ``.npz``: every field as saved (dtypes, shapes and batch axes kept, None fields recorded as
        None) and the trajectory type; :func:`rolljax.load` gives back an equal trajectory, bit for
        bit.  The layout (plain ``numpy.load``, no pickles) is in :mod:`rolljax._trajectories.files`.

        ``.csv``: one header row naming the columns, then one row per sample, numbers with 17
        significant digits (float64 read back exactly): ``time``; ``x, y, z``, B's origin in A's
        coordinates (``translation``); ``qw, qx, qy, qz``, B's orientation (:attr:`quaternion`,
        continuous in sign); ``point_fixed_x, _y, _z``, the contact point on A in A's coordinates;
        ``point_moving_x, _y, _z``, the contact point on B in B's coordinates; ``normal_x, _y, _z``,
        the common normal (out of A, into B) in A's coordinates.  A group whose field is None is
        left out.  A ``.csv`` holds one trajectory: a batched one (``time`` of more than one axis)
        goes to ``.npz`` whole, or to ``.csv`` one member at a time.

        Not a JAX function: file I/O of concrete arrays, outside ``jax.jit``/``vmap``/``grad``.

        Args:
            path: a ``str`` or ``os.PathLike`` ending in ``.npz`` or ``.csv``, in an existing
                directory (an existing file is replaced).

        Example:
            >>> import pathlib, tempfile, rolljax
            >>> traj = rolljax.roll(rolljax.examples.disk_on_plane(1.0, 0.0), [0.0, 0.0], 1.0, 2.0, 20)
            >>> with tempfile.TemporaryDirectory() as directory:
            ...     path = pathlib.Path(directory) / "disk.csv"
            ...     traj.save(path)
            ...     lines = path.read_text().splitlines()
            >>> len(lines), lines[0].split(",")[:8]  # a header row and 21 samples
            (22, ['time', 'x', 'y', 'z', 'qw', 'qx', 'qy', 'qz'])
        """
        p = _io.check_path(path, must_exist=False)
        fields = _io.concrete(self._asdict())  # type: ignore[attr-defined]
        if p.suffix.lower() == ".npz":
            _io.write_npz(p, type(self).__name__, fields)
            return
        time = fields.get("time")
        if time is None or time.ndim != 1:
            raise ValueError(f"`path` ends in .csv, which holds one unbatched trajectory (`time` of shape (n,)), "
                             f"but this trajectory's `time` has shape {None if time is None else time.shape}: save "
                             "it to a .npz path whole, or each member, jax.tree.map(lambda x: x[i], trajectory), "
                             "to its own .csv.")
        rotation = fields["rotation"]
        quaternion = np.asarray(_quaternion(jnp.asarray(rotation)), dtype=np.float64)
        groups = [time[:, None], fields["translation"], quaternion,
                  fields.get("point_fixed"), fields.get("point_moving"), fields.get("normal")]
        _io.write_csv(p, [(names, values) for (names, _), values in zip(_io.CSV_COLUMNS, groups) if values is not None])


def _check_trajectory(trajectory: Any) -> None:
    if not isinstance(trajectory, TrajectoryMethods):
        raise TypeError("`trajectory` must be a rolljax trajectory (a Trajectory, ForwardTrajectory or Motion), "
                        f"got {_checks.describe(trajectory)}.")
    rotation = _checks.as_real_array(trajectory.rotation, "trajectory.rotation")  # type: ignore[attr-defined]
    translation = _checks.as_real_array(trajectory.translation, "trajectory.translation")  # type: ignore[attr-defined]
    if rotation.ndim < 3 or rotation.shape[-2:] != (3, 3) or translation.shape != rotation.shape[:-1]:
        raise ValueError("`trajectory.rotation` and `trajectory.translation` must have shapes (..., n, 3, 3) and "
                         f"(..., n, 3) (a sample axis n), got {rotation.shape} and {translation.shape}.")


@functools.partial(jax.jit, inline=True)
def _quaternion(rotation: Array) -> Array:
    # one program, not one per operation, for eager calls
    return quaternion_continuous(to_quaternion(rotation))


@functools.partial(jax.jit, inline=True)
def _qpos(rotation: Array, translation: Array) -> Array:
    return jnp.concatenate([translation, _quaternion(rotation)], axis=-1)


def qpos(trajectory: Trajectory | ForwardTrajectory | Motion) -> Array:
    """B's free-joint coordinates in MuJoCo's order, ``[x, y, z, qw, qx, qy, qz]`` at every sample.

    MuJoCo's free joint holds a body's position in the world and its orientation as a unit
    quaternion, scalar first: the same pose as rolljax's ``x_A = rotation @ x_B + translation``
    when A is the world (or a fixed body at the origin with the world's axes) and B's body frame
    is the frame of B's surface (the coordinates ``moving_surface`` or ``point_moving`` are given
    in).  Then ``[x, y, z]`` is ``translation`` (B's origin in A's coordinates) and ``[qw, qx, qy,
    qz]`` is :attr:`~rolljax._trajectories.methods.TrajectoryMethods.quaternion` (continuous in sign).  A
    geom of B placed off B's body origin, or an A that is not the world, needs its own transform.

    MuJoCo's free-joint velocity ``qvel`` is ``[d translation/dt, rotation.T @ omega]``: the
    origin's velocity in the world and the angular velocity in B's body frame (rolljax's ``omega``
    is the spatial rate, in A's coordinates).

    Args:
        trajectory: a :class:`~rolljax.Trajectory`, :class:`~rolljax.ForwardTrajectory` or
            :class:`~rolljax.Motion`, with ``rotation`` ``(..., n, 3, 3)`` and ``translation``
            ``(..., n, 3)`` (batch axes allowed; the sample axis is the one before the last).

    Returns:
        ``(..., n, 7)``, ``concatenate([translation, quaternion], -1)``.  Works under ``jax.jit``,
        ``jax.vmap`` and ``jax.grad`` (the quaternion's signs are constants of the data).

    Example:
        >>> import rolljax
        >>> traj = rolljax.roll(rolljax.examples.disk_on_plane(1.0, 0.0), [0.0, 0.0], 1.0, 2.0, 20)
        >>> q = rolljax.qpos(traj)  # the disk rolled 2 along x: its centre at (2, 0, 1)
        >>> q.shape, [round(float(x), 5) + 0.0 for x in q[-1, :3]]
        ((21, 7), [2.0, 0.0, 1.0])
    """
    _check_trajectory(trajectory)
    return _qpos(jnp.asarray(trajectory.rotation), jnp.asarray(trajectory.translation))


def load(path: PathLike) -> Trajectory | ForwardTrajectory | Motion:
    """Read a trajectory written by :meth:`~rolljax._trajectories.methods.TrajectoryMethods.save` to a ``.npz``.

    Gives back the saved type (:class:`~rolljax.Trajectory`, :class:`~rolljax.ForwardTrajectory` or
    :class:`~rolljax.Motion`) with every field as saved: NumPy arrays of the saved dtypes and shapes
    (batch axes included), bit for bit, and None where the field was None.  NumPy arrays go into
    every rolljax and JAX function as they are (``jax.numpy.asarray`` makes JAX arrays of them).
    A ``.csv`` is for other programs and is not read back (``numpy.genfromtxt(path, delimiter=",",
    names=True)`` reads its columns by name).

    Not a JAX function: file I/O, outside ``jax.jit``/``vmap``/``grad``.

    Args:
        path: a ``str`` or ``os.PathLike`` naming an existing ``.npz`` written by ``save``.

    Returns:
        The trajectory.

    Example:
        >>> import pathlib, tempfile, numpy as np, rolljax
        >>> traj = rolljax.roll(rolljax.examples.disk_on_plane(1.0, 0.0), [0.0, 0.0], 1.0, 2.0, 20)
        >>> with tempfile.TemporaryDirectory() as directory:
        ...     path = pathlib.Path(directory) / "disk.npz"
        ...     traj.save(path)
        ...     back = rolljax.load(path)
        >>> type(back).__name__, bool(np.array_equal(back.rotation, traj.rotation)), back.regular.dtype
        ('Trajectory', True, dtype('bool'))
    """
    p = _io.check_path(path, must_exist=True)
    if p.suffix.lower() != ".npz":
        raise ValueError(f"`path` must be a .npz (a .csv is not read back: numpy.genfromtxt(path, delimiter=',', "
                         f"names=True) reads its columns), got {str(p)!r}.")
    kind, fields = _io.read_npz(p)
    cls = KINDS.get(kind)
    if cls is None:
        raise ValueError(f"`path` must hold a trajectory of a known type ({', '.join(sorted(KINDS))}), got {kind!r} "
                         f"in {str(p)!r}.")
    unknown = [name for name in fields if name not in cls._fields]  # type: ignore[attr-defined]
    if unknown:
        raise ValueError(f"`path` must hold fields of {kind} ({', '.join(cls._fields)}), got also "  # type: ignore[attr-defined]
                         f"{', '.join(unknown)} in {str(p)!r}.")
    try:
        return cls(**fields)
    except TypeError as error:  # a field the type needs is not in the file
        raise ValueError(f"`path` must hold every field of {kind} without a default, got {str(p)!r}: {error}") from None
