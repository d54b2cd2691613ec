"""Shared test helpers: tolerances keyed on dtype, relative comparisons, NumPy references for SO(3)."""

import numpy as np

RTOL = {np.float64: 1e-12, np.float32: 1e-5}


def assert_rel(actual, expected, rtol, atol_scale=1.0, err_msg=""):
    """|actual - expected| <= rtol * max(|expected|, atol_scale), elementwise."""
    actual = np.asarray(actual, dtype=np.float64)
    expected = np.asarray(expected, dtype=np.float64)
    scale = np.maximum(np.abs(expected), atol_scale)
    err = np.abs(actual - expected) / scale
    worst = float(np.max(err)) if err.size else 0.0
    assert worst <= rtol, f"relative error {worst:.3e} > {rtol:.1e} {err_msg}"
    return worst


def hat(w):
    """``[w]_x`` in NumPy, the matrix with ``[w]_x v = w x v``: a reference independent of rolljax."""
    w = np.asarray(w, dtype=np.float64)
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rot_z(angle):
    """The rotation by ``angle`` about e_z in NumPy."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
