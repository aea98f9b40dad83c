"""buoyland: vision-based automatic landing of a quadrotor on a floating platform.

The one flow (see ``docs/architecture.md``): plant -> sensors -> estimators -> mission ->
controller -> control allocation -> plant, stepped for a batch of vehicles at once.
"""

from .core.jitcache import configure_cache
from .core.version import __version__

configure_cache()  # before any kernel is compiled

from .sim.api import BatchResult, SimulationResult, simulate, simulate_batch  # noqa: E402

__all__ = ["simulate", "simulate_batch", "SimulationResult", "BatchResult", "__version__"]
