"""The estimators by name: the one list the API, the campaign and the CLI accept."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..config import Config
from ..sensors.models import SensorSuite
from .navigation import Navigator
from .perfect import PerfectWithCamera, PerfectWithDeck, PerfectWithSensors

__all__ = ["ESTIMATORS", "make_estimator"]

#: name -> what it is; ``perfect`` passes the truth, ``ekf`` flies the sensors, the
#: complementary filter and the navigation EKF, ``camera`` and ``deck`` are two readings of the
#: thesis's undefined "perfect state knowledge" (docs/results.md)
ESTIMATORS = {
    "perfect": "the true state and an ideal IMU; the sensors run for the mission",
    "ekf": "sensors, complementary attitude filter and position/velocity EKF (chapter 6)",
    "camera": "the truth, with the horizontal position from the delayed camera fixes",
    "deck": "the truth, with the true deck height and rate for the relative descent",
}


def make_estimator(
    name: str,
    cfg: Config,
    n: int,
    seeds: np.ndarray,
    x0: np.ndarray,
    ids: np.ndarray,
    sensors: SensorSuite | None = None,
) -> Any:
    """The estimator ``name`` for a batch of ``n`` vehicles.

    Parameters
    ----------
    name : str
        A key of :data:`ESTIMATORS`.
    cfg : Config
        The parameter set its sensors and filters take (shared by the batch).
    n : int
        Batch size.
    seeds, ids : arrays of int
        Each vehicle's noise key (:class:`~..sensors.models.SensorSuite`).
    x0 : array (n, NX)
        Initial true states (the navigation filter starts from them).
    sensors : SensorSuite, optional
        The sensors the loop samples, which the estimator reads.
    """
    if name == "ekf":
        return Navigator(cfg, n, seeds, x0, ids=ids, sensors=sensors)
    if name == "camera":
        return PerfectWithCamera(cfg, n, seeds, ids=ids, sensors=sensors)
    if name == "deck":
        return PerfectWithDeck(cfg, n, seeds, ids=ids, sensors=sensors)
    if name == "perfect":
        return PerfectWithSensors(cfg, n, seeds, ids=ids, sensors=sensors)
    raise ValueError(f"unknown estimator {name!r}; known: {', '.join(ESTIMATORS)}")
