"""Data in and out of buoyland: flight logs (PX4 ULog, ArduPilot DataFlash, MAVLink
telemetry, CSV) as time series, and the LANDING_TARGET messages an autopilot's precision
landing reads."""

from .logs import (
    DEFAULT_FIELDS,
    FORMATS,
    LENGTH_UNITS,
    TIME_UNITS,
    LogInputError,
    ResampleReport,
    Series,
    log_format,
    read_series,
    resample_uniform,
)

__all__ = [
    "DEFAULT_FIELDS", "FORMATS", "LENGTH_UNITS", "TIME_UNITS", "LogInputError",
    "ResampleReport", "Series", "log_format", "read_series", "resample_uniform",
]  # fmt: skip
