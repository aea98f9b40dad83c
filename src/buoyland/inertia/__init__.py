"""Inertia determination (chapter 4): analytic methods, the turn-table experiment, test signals.

Inertia determination (chapter 4): analytic methods, the turn-table experiment, its
processing and test-signal design, and a virtual turn-table.
"""

from .analytic import (
    Component,
    InertiaInputError,
    MassProperties,
    appendix_a2,
    component_inertia,
    load_components,
    mass_properties,
    point_masses,
)
from .experiment import fit_sine, process_experiment, read_log, read_runs
from .turntable import TurntableSetup, simulate_experiment

__all__ = [
    "Component", "InertiaInputError", "MassProperties", "appendix_a2", "component_inertia",
    "load_components", "mass_properties", "point_masses", "fit_sine", "process_experiment",
    "read_log", "read_runs", "TurntableSetup", "simulate_experiment",
]  # fmt: skip
