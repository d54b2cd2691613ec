"""A text progress bar for a fit: one line per step in a log, one line redrawn in place on a terminal."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np


def progress(out, goal: float = 1e-6, width: int = 30) -> Callable:
    """``fit``'s callback: the orientation error after each step as a bar (log scale, down to ``goal`` rad),
    redrawn in place on a terminal (``out.isatty()``), else one line per step, each step once."""
    seen: dict[str, Any] = dict(step=-1, first=None)  # the last step shown; the first error (the bar's 0)

    def callback(step: int, loss: float, params) -> None:
        error = float(np.sqrt(max(loss, 0.0)))
        first = seen["first"] = seen["first"] or max(error, 10 * goal)
        filled = int(round(width * np.clip(np.log(first / max(error, 1e-300)) / np.log(first / goal), 0.0, 1.0)))
        line = f"  fit [{'#' * filled}{'.' * (width - filled)}] step {step:3d}  orientation error {error:.2e} rad"
        tty = out.isatty()  # a terminal: redraw the line in place; a log: one line per step
        if tty or step > seen["step"]:  # fit reports its last step again when it stops
            print(("\r" if tty else "") + line, end="" if tty else "\n", file=out, flush=True)
        seen["step"] = step

    return callback
