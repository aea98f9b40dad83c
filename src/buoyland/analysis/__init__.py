"""Linear analysis: hover model, closed-loop poles, margins and delay margin (python-control)."""

from .linear import (
    CHAINS,
    Margins,
    axis_chain,
    axis_loop,
    closed_loop_poles,
    hover_model,
    margins,
    section_9_8_loop,
    velocity_loop,
)

__all__ = [
    "CHAINS", "Margins", "axis_chain", "axis_loop", "closed_loop_poles", "hover_model",
    "margins", "section_9_8_loop", "velocity_loop",
]  # fmt: skip
