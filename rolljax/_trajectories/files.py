"""Trajectories in files: ``.npz`` (every field, exactly) and ``.csv`` (time, pose and contact, as text).

The formats, independent of which drive made the trajectory (the trajectory types and the public
``save``/``load`` are in :mod:`rolljax._trajectories.methods`):

* ``.npz`` (NumPy's zip of ``.npy`` arrays, read with ``numpy.load(path)``, no pickles): one array per
  field that is not None, under the field's name, with its dtype and shape as saved (batch axes
  included), plus four entries of text: ``__rolljax_kind__`` (the class name, ``"Trajectory"``,
  ``"ForwardTrajectory"`` or ``"Motion"``), ``__rolljax_fields__`` (every field name, in order),
  ``__rolljax_none__`` (the names of the fields that were None) and ``__rolljax_format__`` (``1``).
* ``.csv`` (comma-separated, one header row naming the columns, then one row per sample, each number
  with 17 significant digits so that it reads back to the same float64): see :data:`CSV_COLUMNS`.
"""

from __future__ import annotations

import os
import pathlib
from typing import Any

import jax
import jax.core  # jax.core.Tracer (jax's namespace does not export the submodule to type checkers)
import numpy as np

FORMAT = 1
SUFFIXES = (".npz", ".csv")
_KIND, _FIELDS, _NONE, _FORMAT = "__rolljax_kind__", "__rolljax_fields__", "__rolljax_none__", "__rolljax_format__"

#: The columns of a ``.csv``, in order: ``(header names, what they hold)``.  A group whose field is None
#: in the trajectory is left out (the header row says which columns there are).
CSV_COLUMNS = (
    (("time",), "time"),
    (("x", "y", "z"), "translation: B's origin in A's coordinates"),
    (("qw", "qx", "qy", "qz"), "quaternion: B's orientation, continuous in sign"),
    (("point_fixed_x", "point_fixed_y", "point_fixed_z"), "the contact point on A, in A's coordinates"),
    (("point_moving_x", "point_moving_y", "point_moving_z"), "the contact point on B, in B's coordinates"),
    (("normal_x", "normal_y", "normal_z"), "the common unit normal (out of A, into B), in A's coordinates"),
)


def check_path(path: Any, *, must_exist: bool) -> pathlib.Path:
    """``path`` as a :class:`pathlib.Path` ending in ``.npz`` or ``.csv``; the messages name ``path``."""
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"`path` must be a str or os.PathLike ending in .npz or .csv, got {type(path).__name__}.")
    p = pathlib.Path(os.fspath(path))
    if p.suffix.lower() not in SUFFIXES:
        raise ValueError(f"`path` must end in .npz (every field) or .csv (a table), got {str(p)!r}.")
    if must_exist and not p.is_file():
        raise FileNotFoundError(f"`path` must name an existing file, got {str(p)!r}.")
    if not must_exist and not p.parent.is_dir():
        raise FileNotFoundError(f"`path` must be in an existing directory, got {str(p)!r} "
                                f"({str(p.parent)!r} is not a directory).")
    return p


def concrete(fields: dict[str, Any]) -> dict[str, np.ndarray | None]:
    """The fields as NumPy arrays (None kept); a traced field is refused by name."""
    out: dict[str, np.ndarray | None] = {}
    for name, value in fields.items():
        if value is None:
            out[name] = None
            continue
        if isinstance(value, jax.core.Tracer):
            raise TypeError(f"`trajectory.{name}` must be a concrete array to be written to a file, got a traced "
                            "value: call save outside jax.jit, jax.vmap and jax.grad.")
        array = np.asarray(value)
        if array.dtype.kind not in "biuf":
            raise TypeError(f"`trajectory.{name}` must be an array of numbers or bools, got dtype {array.dtype}.")
        out[name] = array
    return out


def write_npz(path: pathlib.Path, kind: str, fields: dict[str, np.ndarray | None]) -> None:
    """Write ``fields`` (None allowed) and ``kind`` to ``path`` in the ``.npz`` layout of the module docstring."""
    arrays = {name: value for name, value in fields.items() if value is not None}
    meta = {_KIND: np.array(kind), _FIELDS: np.array(list(fields), dtype=str),
            _NONE: np.array([name for name, value in fields.items() if value is None], dtype=str),
            _FORMAT: np.array(FORMAT)}
    with open(path, "wb") as file:  # a file object: np.savez would add .npz to a name without it
        # (arrays only, named by field: the checker also matches the ** to savez's allow_pickle: bool)
        np.savez(file, **meta, **arrays)  # pyright: ignore[reportArgumentType]


def read_npz(path: pathlib.Path) -> tuple[str, dict[str, np.ndarray | None]]:
    """``(kind, fields)`` from a ``.npz`` written by :func:`write_npz`, every array read into memory."""
    try:
        with np.load(path, allow_pickle=False) as data:
            contents = {name: data[name] for name in data.files}
    except (OSError, ValueError) as error:
        raise ValueError(f"`path` must be a .npz written by rolljax's save, got {str(path)!r}: {error}") from None
    missing = [key for key in (_KIND, _FIELDS, _NONE, _FORMAT) if key not in contents]
    if missing:
        raise ValueError(f"`path` must be a .npz written by rolljax's save, got {str(path)!r}, which has no "
                         f"{', '.join(missing)}.")
    if int(contents[_FORMAT]) != FORMAT:
        raise ValueError(f"`path` must hold format {FORMAT} of rolljax's .npz, got format {int(contents[_FORMAT])} "
                         f"in {str(path)!r}.")
    names, none = [str(n) for n in contents[_FIELDS]], {str(n) for n in contents[_NONE]}
    absent = [n for n in names if n not in none and n not in contents]
    if absent:
        raise ValueError(f"`path` must hold every field it names, got {str(path)!r} without {', '.join(absent)}.")
    return str(contents[_KIND]), {n: None if n in none else contents[n] for n in names}


def write_csv(path: pathlib.Path, columns: list[tuple[tuple[str, ...], np.ndarray]]) -> None:
    """Write ``(names, (n, len(names)) values)`` groups side by side, a header row first."""
    header = ",".join(name for names, _ in columns for name in names)
    table = np.concatenate([np.asarray(values, dtype=np.float64) for _, values in columns], axis=1)
    np.savetxt(path, table, fmt="%.17g", delimiter=",", header=header, comments="")
