"""Shared test helpers: tolerances keyed on dtype, relative comparisons."""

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
