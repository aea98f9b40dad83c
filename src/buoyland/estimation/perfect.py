"""Perfect state knowledge: the truth passed through the estimator's interface.

The sensors still run (the mission reads the camera and the barometer); the controller gets
the true state and an ideal IMU. Two variants replace a part of the truth to test readings
of the thesis's undefined "perfect state knowledge" (docs/results.md).
"""

from __future__ import annotations

import numpy as np

from ..config import Config
from ..core.frames import body_to_ned_rows
from ..plant.dynamics import ideal_imu_batch
from ..plant.environment import platform_height, platform_rate
from ..plant.layout import P_PLAT_E, P_PLAT_N
from ..sensors.models import CAM_VALID, SensorSuite

__all__ = ["PerfectWithSensors", "PerfectWithDeck", "PerfectWithCamera"]


class PerfectWithSensors:
    """Perfect state knowledge for the controller (with an ideal IMU), while the sensors still
    run for the mission's camera and barometer.

    Parameters
    ----------
    cfg : Config
        Parameter set.
    n : int
        Batch size.
    seeds : array of int
        Seeds per vehicle.
    ids : array of int, optional
        Vehicle numbers of the sensor-noise key (:class:`~..sensors.models.SensorSuite`).
    sensors : SensorSuite, optional
        The sensors the loop samples; default a suite of its own.
    """

    def __init__(
        self, cfg: Config, n: int, seeds: np.ndarray, ids: np.ndarray | None = None,
        sensors: SensorSuite | None = None,
    ) -> None:  # fmt: skip
        self.sensors = SensorSuite(cfg, n, seeds, ids) if sensors is None else sensors
        self._imu = np.zeros((n, 6))
        self.step_index = 0

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray,
        active: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The true state and the ideal IMU (the loop has sampled the sensors)."""
        ideal_imu_batch(truth, u_m, params, t, self._imu, work)
        self.step_index += 1
        return truth[:, :12], self._imu


class PerfectWithDeck(PerfectWithSensors):
    """Perfect state knowledge that includes the deck: the relative descent (Eq. 7-107)
    follows the true deck height and rate instead of the heave estimator's (which still runs
    and still gives the permission to land). A reading of the thesis's "perfect state
    knowledge", kept to test what drives its touchdown scatter (docs/results.md)."""

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray,
        active: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The truth, and the true deck for the mission."""
        self.deck_truth = (platform_height(t, params), platform_rate(t, params))
        return super().estimate(t, truth, u_m, params, work, active)


class PerfectWithCamera(PerfectWithSensors):
    """Perfect state knowledge except the horizontal position, which comes from the camera as
    it would without a filter: the platform's position minus the latest valid fix rotated to
    NED, held between fixes (delayed ``camera_delay``, every ``camera_every`` steps). Before
    the first fix (search) the position is the truth. This is a reading of the thesis's
    "perfect state knowledge" (which it does not define), kept to test what drives its
    touchdown scatter (docs/results.md).

    Parameters
    ----------
    cfg, n, seeds, ids
        As :class:`PerfectWithSensors`.
    attitude : str
        ``valid``: the fix is rotated with the attitude of its time of validity (an exact
        camera gives the true position of that time); ``current``: with the attitude of the
        step it arrives at, as the mission forms its deck measurement.
    sensors : SensorSuite, optional
        The sensors the loop samples; default a suite of its own.
    """

    def __init__(
        self,
        cfg: Config,
        n: int,
        seeds: np.ndarray,
        ids: np.ndarray | None = None,
        attitude: str = "valid",
        sensors: SensorSuite | None = None,
    ) -> None:
        if attitude not in ("valid", "current"):
            raise ValueError(f"attitude: must be 'valid' or 'current', got {attitude!r}")
        super().__init__(cfg, n, seeds, ids, sensors)
        self.attitude = attitude
        self._est = np.zeros((n, 12))
        self._pos = np.full((n, 2), np.nan)  # position from the latest fix (NED, m)
        self._ring = np.zeros((int(self.sensors.delays.max()) + 1, n, 9))  # recent states

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray,
        active: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The truth with the camera's horizontal position."""
        step = self.step_index
        xh, imu = super().estimate(t, truth, u_m, params, work, active)
        sen = self.sensors
        ring = self._ring
        ring[step % len(ring)] = truth[:, :9]
        self._est[:] = xh
        if sen.camera_valid_step >= 0:
            fix = sen.camera[:, CAM_VALID] > 0.5
            if fix.any():
                taken = sen.camera_valid_steps % len(ring)
                rows = np.arange(truth.shape[0])
                pose = ring[taken, rows] if self.attitude == "valid" else truth
                r_n = body_to_ned_rows(pose, sen.camera)
                plat = params[:, [P_PLAT_N, P_PLAT_E]]
                self._pos[fix] = plat[fix] - r_n[fix, :2]
        held = ~np.isnan(self._pos[:, 0])
        self._est[held, 0:2] = self._pos[held]
        return self._est, imu
