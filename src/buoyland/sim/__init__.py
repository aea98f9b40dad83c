"""The closed-loop engine, scenarios and results."""

from .api import CONTROLLERS, SimulationResult, simulate
from .engine import BatchLog, PerfectState, run_batch
from .scenarios import SCENARIOS, Preliminary, get_scenario

__all__ = [
    "CONTROLLERS", "SimulationResult", "simulate", "BatchLog", "PerfectState", "run_batch",
    "SCENARIOS", "Preliminary", "get_scenario",
]  # fmt: skip
