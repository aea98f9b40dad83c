"""The closed-loop engine: one code path for one vehicle and for a batch of thousands.

Each control step, for the whole batch at once::

    sensors.measure(truth, u_m, params, t, k, work)                   # IMU, baro, GPS, camera
    estimate, imu = estimator.estimate(t, truth, u_m, params, work)  # or (t, truth) alone
    reference = scenario.references(t, estimate, out)                 # mission / scenario logic
    fm        = controller.command(estimate, ref, dt, out, imu, u_m)  # forces and moments
    u_m       = allocation.motor_inputs(fm, out)                      # held over the step
    gusts     = turbulence.step(truth, params)         # Dryden filters, when configured
    truth     = plant.step(truth, u_m)                 # nsub RK4 steps, touchdown in-step

The stage contracts below are the calls the loop makes: the sensors are sampled by the loop
itself, on the true state and the motor inputs held over the last step, and an estimator that
reads them (:class:`SensingEstimator`) returns the estimate and the IMU the controller uses;
one that sees the truth alone (:class:`Estimator`) gets the ideal IMU computed for it when
the controller ``needs_imu``. Gate counts (:class:`GatedEstimator`) and
navigation logs (:class:`LoggingEstimator`) are kept when the estimator offers them.

Every stage is a compiled or vectorised kernel over the batch axis; the only Python-level
work is this loop over time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from threadpoolctl import threadpool_limits

from ..control.base import NR
from ..core.threads import ThreadGovernor
from ..plant.dynamics import CONTACT, FLYING, ideal_imu_batch, step_batch, track_peak_tilt
from ..plant.environment import platform_height
from ..plant.layout import NX, P_TURB
from ..plant.turbulence import NT, gust_step

__all__ = [
    "Estimator",
    "SensingEstimator",
    "GatedEstimator",
    "LoggingEstimator",
    "Controller",
    "Allocation",
    "Scenario",
    "PerfectState",
    "BatchLog",
    "run_batch",
]


@runtime_checkable
class Estimator(Protocol):
    """What the controller sees, from the truth alone; ``PerfectState`` passes the truth."""

    def estimate(self, t: float, truth: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class SensingEstimator(Protocol):
    """An estimator that reads the ``sensors`` the loop samples each step before it (the
    navigation filters, ``PerfectWithSensors``): given the motor inputs held over the last
    step, the plant rows, the engine's work array and the vehicles still flying (``active``;
    the others need not be filtered), it returns the estimate ``(N, >=12)`` and the IMU
    ``(N, 6)`` the controller uses."""

    sensors: Any

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray,
        active: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]: ...  # fmt: skip


@runtime_checkable
class GatedEstimator(Protocol):
    """An estimator with an innovation gate: counts of rejected and recovered measurements
    per vehicle and gated sensor, ``(N, 3)`` each."""

    def rejections(self) -> np.ndarray: ...

    def recoveries(self) -> np.ndarray: ...


@runtime_checkable
class LoggingEstimator(Protocol):
    """An estimator that logs a row per vehicle each step ``(N, 6)``: innovations and their
    predicted standard deviations."""

    def log_row(self) -> np.ndarray: ...


class Controller(Protocol):
    """Forces and moments from estimates and references, into ``out``; ``imu`` is the
    specific force and rates (for the incremental controllers, ``needs_imu``), ``u_prev`` the
    motor inputs held over the last step, ``active`` the vehicles still flying (the others'
    rows need not be computed)."""

    name: str
    needs_imu: bool

    def command(
        self,
        xh: np.ndarray,
        ref: np.ndarray,
        dt: float,
        out: np.ndarray,
        imu: np.ndarray | None = None,
        u_prev: np.ndarray | None = None,
        active: np.ndarray | None = None,
    ) -> np.ndarray: ...


class Allocation(Protocol):
    def motor_inputs(self, fm: np.ndarray, out: np.ndarray) -> np.ndarray: ...


class Scenario(Protocol):
    """References each step; the initial states and the summary of a run for the API."""

    name: str
    t_end: float

    def initial_states(self, cfg: Any, n: int) -> np.ndarray: ...

    def references(self, t: float, xh: np.ndarray, out: np.ndarray) -> np.ndarray: ...

    def summarize(self, ts: dict[str, np.ndarray], event: dict[str, Any]) -> dict[str, Any]: ...


@runtime_checkable
class EndingScenario(Scenario, Protocol):
    """A scenario told which vehicles have ended (touched down, flipped, diverged), so that
    the work it does for each vehicle beside its references (the mission's deck filters)
    stops with it."""

    def vehicles_ended(self, which: np.ndarray) -> None: ...


class PerfectState:
    """Perfect state knowledge: the estimate is the true state, through the same interface."""

    def estimate(self, t: float, truth: np.ndarray) -> np.ndarray:
        return truth


#: the most memory the time histories of one batch may take (bytes), checked before they are
#: allocated
MAX_LOG_BYTES = 8 * 2**30


@dataclass
class BatchLog:
    """What a batch run leaves: final status per vehicle and, if logged, the time histories.

    Arrays with a time axis have shape ``(n_log, N, ...)``.
    """

    t: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    force_moment: np.ndarray
    motor_input: np.ndarray
    platform: np.ndarray
    status: np.ndarray
    event_time: np.ndarray
    event_state: np.ndarray
    final_state: np.ndarray
    params: np.ndarray
    steps: int
    estimate: np.ndarray | None = None
    navigation: np.ndarray | None = None
    peak_tilt: np.ndarray | None = None  # (N,) largest tilt (rad)
    peak_tilt_time: np.ndarray | None = None  # (N,) when it was reached (s)
    # (N, 6) the estimator's gate counts (rejections, recoveries per gated sensor) when each
    # vehicle ended: a landed vehicle's filter keeps running on a frozen plant afterwards
    gate_counts: np.ndarray | None = None


def run_batch(
    params: np.ndarray,
    x0: np.ndarray,
    controller: Controller,
    allocation: Allocation,
    scenario: Scenario,
    dt: float,
    nsub: int,
    t_end: float | None = None,
    estimator: Estimator | SensingEstimator | None = None,
    log_every: int = 1,
    on_end: Callable[[int], None] | None = None,
) -> BatchLog:
    """Fly ``N`` vehicles in closed loop until ``t_end`` or until none is still flying.

    Parameters
    ----------
    params : (N, NP) array
        True plant parameter rows.
    x0 : (N, NX) array
        Initial plant states (copied).
    controller, allocation, scenario, estimator
        The stages of the loop; ``estimator`` defaults to :class:`PerfectState`.
    dt : float
        Control step (s).
    nsub : int
        RK4 plant steps per control step.
    t_end : float, optional
        Final time (s); defaults to ``scenario.t_end``.
    log_every : int
        Keep every ``log_every``-th control step in the log; 0 keeps no time history.
    on_end : callable, optional
        Called with the number of vehicles no longer flying whenever it grows (progress).
    """
    n = x0.shape[0]
    if params.shape[0] != n:
        raise ValueError("params and x0 must have one row per vehicle")
    turbulent = bool(np.any(params[:, P_TURB] != 0.0))
    # the gust and contact columns and the deck's carried angles change during the run: the
    # caller's rows stay as given
    params = np.array(params, dtype=float, copy=True)
    turb_state = np.zeros((n, NT))
    estimator = estimator or PerfectState()
    t_end = scenario.t_end if t_end is None else t_end
    steps = int(round(t_end / dt))
    x = np.array(x0, dtype=float, copy=True)
    status = np.zeros(n, dtype=np.int64)
    event_t = np.full(n, np.nan)
    event_x = np.full((n, NX), np.nan)
    work = np.zeros((n, 6, NX))
    ref = np.zeros((n, NR))
    fm = np.zeros((n, 4))
    u_m = np.zeros((n, 4))
    needs_imu = controller.needs_imu
    imu = np.zeros((n, 6))
    peak = np.zeros(n)
    peak_t = np.zeros(n)
    gated = isinstance(estimator, GatedEstimator)
    ending = isinstance(scenario, EndingScenario)
    gate = np.zeros((n, 6)) if gated else None
    ended = np.zeros(n, dtype=bool)
    alive = np.ones(n, dtype=bool)  # the vehicles the stages still compute for

    def snapshot(which: np.ndarray) -> None:
        assert isinstance(estimator, GatedEstimator) and gate is not None
        gate[which, :3] = estimator.rejections()[which]
        gate[which, 3:] = estimator.recoveries()[which]

    logs = log_every > 0
    n_cap = steps // log_every + 2 if logs else 0
    need = n_cap * n * 8 * (NX + NR + 4 + 4 + 12 + 6)  # bytes of the time histories
    if need > MAX_LOG_BYTES:
        raise ValueError(
            f"logging {n} vehicles over {steps} steps needs {need / 2**30:.1f} GiB; at most "
            f"{MAX_LOG_BYTES / 2**30:.0f} GiB are allocated: shorten the run, log every few "
            "steps, or fly fewer vehicles at a time"
        )
    lt = np.zeros(n_cap)
    lx = np.zeros((n_cap, n, NX))
    lr = np.zeros((n_cap, n, NR))
    lf = np.zeros((n_cap, n, 4))
    lu = np.zeros((n_cap, n, 4))
    used = 0

    def record(t: float) -> None:
        nonlocal used
        lt[used], lx[used], lr[used], lf[used], lu[used] = t, x, ref, fm, u_m
        used += 1

    sensing = isinstance(estimator, SensingEstimator)  # it reads the sensors the loop samples
    logging = isinstance(estimator, LoggingEstimator)
    nav_log = np.full((n_cap, n, 6), np.nan) if logs and logging else None
    est_log = np.zeros((n_cap, n, 12)) if logs else None

    k = 0
    reported = 0
    governor = ThreadGovernor()  # fewer threads while other processes hold cores
    # the deck filters' small BLAS calls (solves of 91 unknowns, 20-row products) on one
    # thread: BLAS's own threads, spinning beside numba's, made a sea-world chunk flown in
    # this process 2.4-2.7x slower (campaign workers have one already)
    blas = threadpool_limits(limits=1, user_api="blas")
    try:
        while k < steps:
            governor.check()
            t = k * dt
            if sensing:  # ended vehicles are neither sensed nor filtered
                est_s: Any = estimator
                est_s.sensors.measure(x, u_m, params, t, k, work, alive)
                xh, imu = est_s.estimate(t, x, u_m, params, work, alive)
            else:
                xh = estimator.estimate(t, x)
                if needs_imu:
                    ideal_imu_batch(x, u_m, params, t, imu, work)
            if logs:
                est_log[used] = xh[:, :12]  # type: ignore[index]
                if nav_log is not None:
                    nav_log[used] = estimator.log_row()  # type: ignore[union-attr]
            scenario.references(t, xh, ref)
            controller.command(xh, ref, dt, fm, imu, u_m, alive)
            allocation.motor_inputs(fm, u_m)
            if logs and k % log_every == 0:
                record(t)
            if turbulent:
                gust_step(x, params, turb_state, k, dt)
            step_batch(x, u_m, params, t, dt, nsub, status, event_t, event_x, work)
            track_peak_tilt(x, (k + 1) * dt, peak, peak_t)
            k += 1
            flying = (status == FLYING) | (status == CONTACT)  # a vehicle on its feet goes on
            if ending and (alive & ~flying).any():
                scenario.vehicles_ended(alive & ~flying)  # type: ignore[attr-defined]
            alive = flying
            if gated and (~flying & ~ended).any():
                snapshot(~flying & ~ended)
                ended |= ~flying
            if on_end is not None:
                n_ended = n - int(np.count_nonzero(flying))
                if n_ended > reported:
                    reported = n_ended
                    on_end(n_ended)
            if not flying.any():
                break
    finally:
        governor.close()
        blas.restore_original_limits()
    if gated and not ended.all():
        snapshot(~ended)
    if logs:
        if est_log is not None:
            est_log[used] = est_log[used - 1] if used else 0.0
        record(k * dt)  # the final state (commands of the last step)
    lt, lx, lr, lf, lu = lt[:used], lx[:used], lr[:used], lf[:used], lu[:used]
    if est_log is not None:
        est_log = est_log[:used]
    if nav_log is not None:
        nav_log = nav_log[:used]
    plat = platform_height(lt, params)
    return BatchLog(
        t=lt,
        state=lx,
        reference=lr,
        force_moment=lf,
        motor_input=lu,
        platform=plat,
        status=status,
        event_time=event_t,
        event_state=event_x,
        final_state=x,
        params=params,
        steps=k,
        estimate=est_log,
        navigation=nav_log,
        peak_tilt=peak,
        peak_tilt_time=peak_t,
        gate_counts=gate,
    )
