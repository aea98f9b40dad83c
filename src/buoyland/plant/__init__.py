"""The quadrotor-at-sea plant (chapter 3): rigid body, rotors, motors, environment, platform.

The quadrotor-at-sea plant: rigid body, rotors, motors, ground effect, drag, gyro effect,
atmosphere, wind and a heaving platform (chapter 3).
"""

from .dynamics import (
    DIVERGED,
    FLIPPED,
    FLYING,
    LANDED,
    SEA,
    STATUS_NAMES,
    clearance,
    derivative,
    rk4,
    specific_force,
    step_batch,
)
from .environment import gravity, isa_density, platform_height, platform_rate, wind_ned
from .layout import NP, NX, STATE_NAMES
from .params import hover_state, pack_plant_params
from .rotors import ROTOR_X, ROTOR_Y, SPIN, allocation_matrix, ground_effect_ratio

__all__ = [
    "DIVERGED", "FLIPPED", "FLYING", "LANDED", "SEA", "STATUS_NAMES",
    "clearance", "derivative", "rk4", "specific_force", "step_batch",
    "gravity", "isa_density", "platform_height", "platform_rate", "wind_ned",
    "NP", "NX", "STATE_NAMES", "hover_state", "pack_plant_params",
    "ROTOR_X", "ROTOR_Y", "SPIN", "allocation_matrix", "ground_effect_ratio",
]  # fmt: skip
