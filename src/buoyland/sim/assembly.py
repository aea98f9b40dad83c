"""The closed loop assembled for one batch: the one place the API and the campaign build it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import Config
from ..control.registry import make_allocation, make_controller
from ..estimation.registry import make_estimator
from ..plant.layout import P_NOISE_ID, P_NOISE_SEED
from ..plant.params import pack_plant_params
from ..sensors.models import SensorSuite
from .engine import BatchLog, run_batch

__all__ = ["Loop", "assemble"]


@dataclass
class Loop:
    """Every stage of one batch, ready for :func:`~.engine.run_batch`.

    ``params`` and ``x0`` hold one row per vehicle (its true plant and initial state);
    ``scenario`` gives the references (a :class:`~..mission.autoland.Mission` or a fixed
    scenario); ``estimator`` is ``None`` where the controller reads the truth itself; the
    sensors the loop samples each step are ``estimator.sensors``, shared with the mission.
    """

    params: np.ndarray
    x0: np.ndarray
    controller: Any
    allocation: Any
    scenario: Any
    estimator: Any
    dt: float
    nsub: int
    t_end: float

    def run(self, **options: Any) -> BatchLog:
        """Fly the batch (``options`` go to :func:`~.engine.run_batch`)."""
        return run_batch(
            self.params, self.x0, self.controller, self.allocation, self.scenario, self.dt,
            self.nsub, t_end=self.t_end, estimator=self.estimator, **options,
        )  # fmt: skip


def assemble(
    cfgs: Sequence[Config],
    shared: Config,
    scenario: Any,
    controller: str,
    estimator: str,
    x0: np.ndarray,
    seeds: np.ndarray,
    ids: np.ndarray,
) -> Loop:
    """Build the loop of a batch.

    Parameters
    ----------
    cfgs : sequence of Config
        One per vehicle: its true plant (uncertainty, sea, wind, temperature).
    shared : Config
        What the batch shares: the controller's nominal model, the allocation, the sensors
        and the filters, the rates.
    scenario : object
        The references; one with a ``bind`` method (the mission) reads the sensors, so it
        always gets an estimator that runs them.
    controller, estimator : str
        Names from :data:`~..control.registry.CONTROLLERS` and
        :data:`~..estimation.registry.ESTIMATORS`.
    x0 : array (n, NX)
        Initial true states.
    seeds, ids : arrays of int
        Each vehicle's noise key: the sensors' and the turbulence's.
    """
    n = len(cfgs)
    params = np.vstack([pack_plant_params(c) for c in cfgs])
    params[:, P_NOISE_SEED] = seeds  # the turbulence's noise key: the sensors' one
    params[:, P_NOISE_ID] = ids
    binds = hasattr(scenario, "bind")
    est = sensors = None
    if estimator != "perfect" or binds:  # the stages that read the sensors
        sensors = SensorSuite(shared, n, seeds, ids)
        est = make_estimator(estimator, shared, n, seeds, x0, ids, sensors)
    if binds:
        scenario.bind(est, n, sensors)
    return Loop(
        params=params,
        x0=x0,
        controller=make_controller(controller, shared, n),
        allocation=make_allocation(shared, n, controller),
        scenario=scenario,
        estimator=est,
        dt=1.0 / shared.simulation.control_rate_hz,
        nsub=shared.simulation.plant_substeps,
        t_end=min(scenario.t_end, shared.simulation.max_time),  # max_time: the hard stop
    )
