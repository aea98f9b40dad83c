"""The named navigation filters: which error states and integration rules the EKF carries.

A user picks a filter by name (``estimation.filter``); its parts are fixed together, so the
filter a campaign flies is one of a few that are tested and documented, not one of the 2^7
combinations of independent switches. A part can still be set alone in code
(``Navigator(..., model=FilterModel(attitude_states=True))``), for the tests that hold each
part's physics.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FilterModel", "FILTERS"]


@dataclass(frozen=True)
class FilterModel:
    """The parts of the navigation EKF beyond Eq. 6-56.

    Attributes
    ----------
    attitude_states : bool
        The complementary filter's roll and pitch error as two states, driven by its known
        correction and the gyro noise, entering the accelerations and the camera fixes
        (otherwise white noise: ``attitude_error_deg``, ``camera_attitude_error_deg``).
    gps_states : bool
        The GPS's constant error as two states (North, East); needs ``attitude_states``.
    heading_state : bool
        The complementary filter's heading error as a state, measured by the magnetometer;
        needs ``gps_states``.
    level_fix : bool
        The camera fix's sensitivity to the attitude-error states linearised at level
        attitude instead of the estimate; needs ``attitude_states``.
    accel_trapezoid : bool
        The velocity over a step corrected at the next accelerometer sample to the mean of
        the two (otherwise the sample of the step's start held, Eq. 6-56).
    rate_trapezoid : bool
        The complementary filter's Euler rates by Heun's rule, corrected at the next sample
        (otherwise two-step Adams-Bashforth).
    gyro_velocity_noise : bool
        The gyro noise's share of the body velocity's rate (``-omega x v``) in the process
        noise (otherwise the accelerometer's alone).
    """

    attitude_states: bool = False
    gps_states: bool = False
    heading_state: bool = False
    level_fix: bool = False
    accel_trapezoid: bool = False
    rate_trapezoid: bool = False
    gyro_velocity_noise: bool = False

    def __post_init__(self) -> None:
        needs = (
            ("gps_states", "attitude_states", "the GPS's error states follow the attitude pair"),
            ("level_fix", "attitude_states", "it linearises the fix in the attitude states"),
            ("heading_state", "gps_states", "the heading state follows the GPS's error pair"),
        )
        for part, needed, why in needs:
            if getattr(self, part) and not getattr(self, needed):
                raise ValueError(f"FilterModel: {part} needs {needed} ({why})")

    @property
    def n_states(self) -> int:
        """The EKF's state count: 9, 11 (attitude pair), 13 (GPS pair), 14 (heading)."""
        if self.heading_state:
            return 14
        if self.gps_states:
            return 13
        return 11 if self.attitude_states else 9


#: ``estimation.filter`` -> its parts. ``thesis``: the nine-state EKF of Section 6-3.
#: ``error-state``: every part whose absence the consistency runs measured (docs/design.md,
#: "Consistency of the filters"), the filter of ``docs/configs/consistent-ekf.toml``.
FILTERS = {
    "thesis": FilterModel(),
    "error-state": FilterModel(
        attitude_states=True, gps_states=True, heading_state=True, accel_trapezoid=True,
        rate_trapezoid=True, gyro_velocity_noise=True,
    ),  # fmt: skip
}
