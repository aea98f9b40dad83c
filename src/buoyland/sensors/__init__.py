"""Sensor models (Section 3-9): IMU, magnetometer, barometer, GPS and the camera."""

from .models import CAM_VALID, SensorSuite, measure_batch, normal, sensor_row

__all__ = ["CAM_VALID", "SensorSuite", "measure_batch", "normal", "sensor_row"]
