"""Controllers and control allocation (chapter 7)."""

from .allocation import NominalActuator, NonlinearAllocation, allocate_nonlinear_batch
from .linear import LinearController, LinearDesign, linear_control_batch

__all__ = [
    "NominalActuator", "NonlinearAllocation", "allocate_nonlinear_batch",
    "LinearController", "LinearDesign", "linear_control_batch",
]  # fmt: skip
