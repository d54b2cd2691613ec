"""Strict test configuration: float64 everywhere, rank promotion is an error.

The library never sets global configuration; only the tests do.
"""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")

from hypothesis import settings  # noqa: E402

# Compilation makes the first example of a test slow; no deadline, few examples.
settings.register_profile("rolljax", deadline=None, max_examples=25, derandomize=True)
settings.load_profile("rolljax")
