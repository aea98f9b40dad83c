"""Flight logs read as time series: PX4 ULog, ArduPilot DataFlash, MAVLink telemetry, CSV."""

from .logs import (
    ATTITUDE_FIELDS,
    DEFAULT_FIELDS,
    FORMATS,
    LENGTH_UNITS,
    POSITION_FIELDS,
    TIME_UNITS,
    LogInputError,
    ResampleReport,
    Series,
    Trajectory,
    euler_from_quaternion,
    log_format,
    read_fields,
    read_series,
    read_trajectory,
    resample_uniform,
)

__all__ = [
    "DEFAULT_FIELDS", "FORMATS", "LENGTH_UNITS", "TIME_UNITS", "LogInputError",
    "ResampleReport", "Series", "log_format", "read_series", "resample_uniform",
    "ATTITUDE_FIELDS", "POSITION_FIELDS", "Trajectory", "euler_from_quaternion", "read_fields",
    "read_trajectory",
]  # fmt: skip
