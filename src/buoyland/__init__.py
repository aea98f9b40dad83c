"""buoyland: vision-based automatic landing of a quadrotor on a floating platform.

The one flow (see ``docs/architecture.md``): plant -> sensors -> estimators -> mission ->
controller -> control allocation -> plant, stepped for a batch of vehicles at once.
"""

from .core.threads import numba_environment_problem

if (_problem := numba_environment_problem()) is not None:  # before numba reads them
    import sys as _sys

    _cli = ("-m", "buoyland", "/buoyland", "buoyland/__main__.py")  # the command, or -m
    if _sys.argv and _sys.argv[0].endswith(_cli):
        _sys.stderr.write(f"buoyland: error: {_problem}\n")  # the command: exit 2, no trace
        raise SystemExit(2)
    raise ImportError(_problem)

from .core.jitcache import configure_cache  # noqa: E402
from .core.version import __version__  # noqa: E402

configure_cache()  # before any kernel is compiled

from .sim.api import BatchResult, SimulationResult, simulate, simulate_batch  # noqa: E402

__all__ = ["simulate", "simulate_batch", "SimulationResult", "BatchResult", "__version__"]
