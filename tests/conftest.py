"""Strict test configuration: float64 everywhere, rank promotion is an error.

The library never sets global configuration; only the tests do.
"""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

# The suite is bound by XLA compile time. On CPU, XLA's newer fusion emitters compile about
# twice as slowly as the classic ones for rolljax's programs, with no difference in the results
# (the values are the same IEEE operations; run times within noise; see the README's
# "Compile time on CPU"). The flag goes into the environment, so the notebooks' kernels and the
# subprocesses started by the tests compile the same way. The library itself sets no flags.
_FAST_COMPILE = "--xla_cpu_use_fusion_emitters=false"
if _FAST_COMPILE.split("=")[0] not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " " + _FAST_COMPILE).strip()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")

from hypothesis import settings  # noqa: E402

# Compilation makes the first example of a test slow; no deadline, few examples.
settings.register_profile("rolljax", deadline=None, max_examples=25, derandomize=True)
settings.load_profile("rolljax")


# ROLLJAX_TEST_PROFILE=DIR: per test (setup, call and teardown together), the wall seconds spent
# tracing, lowering and compiling (XLA) in this process, the persistent cache's hits and misses, and
# the CPU seconds of this process and of the subprocesses it waited for (notebook kernels, fresh
# interpreters), written to DIR/profile-<worker>.json every minute and at the end (a measurement aid).
_PROFILE = os.environ.get("ROLLJAX_TEST_PROFILE")
if _PROFILE:
    import json
    import resource
    import time

    from jax import monitoring

    _EVENTS = {"/jax/core/compile/jaxpr_trace_duration": "trace",
               "/jax/core/compile/jaxpr_to_mlir_module_duration": "lower",
               "/jax/core/compile/backend_compile_duration": "compile"}
    _current = ["<collection>"]
    _intervals = {}  # test -> kind -> [(start, end)]; nested traces overlap, so their union is taken
    _counts = {}  # test -> event -> count

    def _on_duration(event, duration, **_):
        kind = _EVENTS.get(event)
        if kind is not None:
            end = time.perf_counter()
            _intervals.setdefault(_current[0], {}).setdefault(kind, []).append((end - duration, end))

    def _on_event(event, **_):
        if event.startswith("/jax/compilation_cache/"):
            counts = _counts.setdefault(_current[0], {})
            counts[event.rsplit("/", 1)[1]] = counts.get(event.rsplit("/", 1)[1], 0) + 1

    monitoring.register_event_duration_secs_listener(_on_duration)
    monitoring.register_event_listener(_on_event)

    def _union(spans):
        total, reach = 0.0, float("-inf")
        for start, end in sorted(spans):
            if end > reach:
                total += end - max(start, reach)
                reach = end
        return total

    _clock = {}  # finished test -> [cpu seconds of this process, of its finished subprocesses, wall seconds]
    _start = {}  # running test -> the same clocks at its start

    def _now():
        child = resource.getrusage(resource.RUSAGE_CHILDREN)
        return [time.process_time(), child.ru_utime + child.ru_stime, time.perf_counter()]

    def pytest_runtest_logstart(nodeid, location):
        _current[0] = nodeid
        _start[nodeid] = _now()

    _written = [time.perf_counter()]

    def pytest_runtest_logfinish(nodeid, location):
        _clock[nodeid] = [b - a for a, b in zip(_start.pop(nodeid), _now())]
        _current[0] = "<between tests>"
        if time.perf_counter() - _written[0] > 60:  # also every minute, so that a stopped run leaves its profile
            _write()

    def _write():
        worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        tests = set(_intervals) | set(_counts) | set(_clock)
        out = {t: {**{k: round(_union(v), 3) for k, v in _intervals.get(t, {}).items()}, **_counts.get(t, {}),
                   **dict(zip(("cpu", "child_cpu", "wall"), (round(x, 3) for x in _clock.get(t, ())))),
                   "worker": worker}
               for t in tests}
        os.makedirs(_PROFILE, exist_ok=True)
        with open(os.path.join(_PROFILE, f"profile-{worker}.json"), "w") as f:
            json.dump(out, f, indent=0, sort_keys=True)
        _written[0] = time.perf_counter()

    def pytest_sessionfinish(session):
        _write()
