"""The Python entry point: ``buoyland.simulate(...)``, the same run as ``buoyland simulate``."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from ..config import (
    UNCERTAINTY_FIELDS,
    Config,
    ConfigError,
    load_config,
    resolve_preset,
    with_overrides,
)
from ..control.registry import CONTROLLERS
from ..estimation.core import innovation_tests
from ..estimation.navigation import GATED, NAV_LOG
from ..estimation.registry import ESTIMATORS
from ..mission.autoland import Mission
from ..mission.conditions import draw_sea_world, drawn_conditions, refuse_unused_in_mission
from ..plant.contact import deck_tilt
from ..plant.dynamics import (
    BOUNCED,
    LANDED,
    ON_DECK,
    SEA,
    SLID,
    STATUS_NAMES,
    TIPPED,
    logged_rotor_thrusts,
)
from ..plant.environment import deck_slope_p, platform_rate, platform_rate_p
from ..plant.layout import (
    P_DECK_TILT,
    P_PLAT_E,
    P_PLAT_N,
    STATE_NAMES,
)
from .assembly import assemble
from .engine import BatchLog
from .scenarios import get_scenario

__all__ = [
    "CONTROLLERS",
    "ESTIMATORS",
    "SimulationResult",
    "BatchResult",
    "simulate",
    "simulate_batch",
    "ned_velocity",
    "touchdown_criteria",
    "estimation_statistics",
    "column_unit",
]


def ned_velocity(state: np.ndarray) -> np.ndarray:
    """NED velocity ``(..., 3)`` from plant states ``(..., NX)`` (Eq. 3-32)."""
    phi, theta, psi = state[..., 6], state[..., 7], state[..., 8]
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    u, v, w = state[..., 3], state[..., 4], state[..., 5]
    vn = cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * st * cf + sp * sf) * w
    ve = sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * st * cf - cp * sf) * w
    vd = -st * u + ct * sf * v + ct * cf * w
    return np.stack([vn, ve, vd], axis=-1)


#: the unit of each time-series column (an ``_est`` column has its state's); the motor
#: input ``u_m`` is the thesis's (Eq. 3-39), the mode flag ``z_mode`` a number
_UNITS = {
    "t": "s", "x": "m", "y": "m", "z": "m", "u": "m/s", "v": "m/s", "w": "m/s",
    "phi": "rad", "theta": "rad", "psi": "rad", "p": "rad/s", "q": "rad/s", "r": "rad/s",
    "vn": "m/s", "ve": "m/s", "vd": "m/s", "altitude": "m", "x_ref": "m", "y_ref": "m",
    "z_ref": "m", "vn_ff": "m/s", "ve_ff": "m/s", "vd_ff": "m/s", "z_mode": "1",
    "psi_ref": "rad", "Mx_cmd": "N m", "My_cmd": "N m", "Mz_cmd": "N m", "Fz_cmd": "N",
    "platform_height": "m", "nu_cam_x": "m", "nu_cam_y": "m", "nu_baro": "m",
    "s_cam_x": "m^2", "s_cam_y": "m^2", "s_baro": "m^2",
}  # fmt: skip
_UNITS.update({f"omega{j}": "rad/s" for j in range(1, 5)})
_UNITS.update({f"F{j}": "N" for j in range(1, 5)})
_UNITS.update({f"u_m{j}": "u_m (Eq. 3-39)" for j in range(1, 5)})


def column_unit(name: str) -> str:
    """The unit of a time-series column (``""`` for one this table does not know)."""
    return _UNITS.get(name.removesuffix("_est"), "")


def _deprecated(old: str, new: str) -> None:
    import warnings

    warnings.warn(f"{old} is now {new}", DeprecationWarning, stacklevel=3)


@dataclass
class SimulationResult:
    """One simulated flight: ``summary`` (JSON-ready dict) and ``timeseries`` (column -> array).

    Tables: :meth:`timeseries_pandas` (one row per logged step), :meth:`summary_pandas` (one
    row: the flight's scalars), :meth:`to_arrow` (the time series with units)."""

    summary: dict[str, Any]
    timeseries: dict[str, np.ndarray]
    config: Config
    log: BatchLog = field(repr=False)

    def to_arrow(self) -> pa.Table:
        """The time series as a :class:`pyarrow.Table` (what ``timeseries.parquet`` holds),
        each column's unit in its field's metadata (``b"unit"``)."""
        fields = [pa.field(k, pa.from_numpy_dtype(np.asarray(v).dtype),
                           metadata={"unit": column_unit(k)})
                  for k, v in self.timeseries.items()]  # fmt: skip
        return pa.table({k: pa.array(v) for k, v in self.timeseries.items()},
                        schema=pa.schema(fields))  # fmt: skip

    def timeseries_pandas(self) -> Any:
        """The time series as a :class:`pandas.DataFrame`, the units in ``df.attrs["units"]``
        (needs pandas: ``pip install 'buoyland[pandas]'``)."""
        df = _pandas().DataFrame(self.timeseries)
        df.attrs["units"] = {k: column_unit(k) for k in self.timeseries}
        return df

    def summary_pandas(self) -> Any:
        """The flight's scalars as one row (as :meth:`BatchResult.summary_pandas` has them)."""
        return _summary_frame([self])

    def to_pandas(self) -> Any:
        """Deprecated: :meth:`timeseries_pandas`."""
        _deprecated("SimulationResult.to_pandas()", "timeseries_pandas()")
        return self.timeseries_pandas()

    def plot(self) -> Any:
        """The flight figure (Figs. 7-2, 8-2) as a matplotlib Figure, for a notebook."""
        from ..report.figures import flight_figure

        s = self.summary
        return flight_figure(self.timeseries, None, f"{s['scenario']}, {s['controller']}",
                             s["figures"].get("mode_switches"))  # fmt: skip

    def __repr__(self) -> str:
        s = self.summary
        when = s.get("event_time_s")
        at = f" at {when:.1f} s" if when is not None else ""
        fig = s.get("figures", {})
        zd = fig.get("ZDTD_mps")
        td = f", ZDTD {zd:.3f} m/s" if isinstance(zd, float) else ""
        return (
            f"<SimulationResult {s['scenario']} {s['controller']} seed {s['seed']}: "
            f"{s['outcome']}{at}{td}; {len(self.timeseries['t'])} samples>"
        )


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        raise ImportError("to_pandas needs pandas: pip install 'buoyland[pandas]'") from None
    return pandas


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested summary entries as one level (``figures.ZDTD_mps``); lists are left out."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif not isinstance(v, list | tuple):
            out[f"{prefix}{k}"] = v
    return out


def _summary_frame(runs: list[SimulationResult]) -> Any:
    """One row per run: every scalar of the summary, gains left out, each column typed: a
    number missing for some runs (``event_time_s`` of a vehicle still flying) is NaN in a
    float column, not None in an object one."""
    pd = _pandas()
    rows = []
    for r in runs:
        s = {k: v for k, v in r.summary.items() if k not in ("gains", "uncertainty")}
        rows.append(_flat(s))
    df = pd.DataFrame(rows)
    for col in df.columns:
        if df[col].dtype != object:
            continue
        vals = [v for v in df[col] if v is not None]
        if vals and all(isinstance(v, int | float | np.number) and not isinstance(v, bool)
                        for v in vals):  # fmt: skip
            df[col] = df[col].astype(float)
        elif vals and all(isinstance(v, str) for v in vals):
            df[col] = df[col].astype("string")
    return df


class BatchResult(list):  # type: ignore[type-arg]
    """The runs of :func:`simulate_batch`: a list of :class:`SimulationResult`, one per
    seed, with the same tables as one run has (:meth:`summary_pandas`,
    :meth:`timeseries_pandas`) and :meth:`plot`."""

    def summaries(self) -> list[dict[str, Any]]:
        return [r.summary for r in self]

    def summary_pandas(self) -> Any:
        """One row per vehicle: seed, outcome, times and every scalar of the summary
        (``figures.ZDTD_mps``, ``drawn_conditions.wind_mps``...), gains left out; typed
        columns (floats with NaN where a run has none, strings)."""
        return _summary_frame(list(self))

    def to_pandas(self) -> Any:
        """Deprecated: :meth:`summary_pandas`."""
        _deprecated("BatchResult.to_pandas()", "summary_pandas()")
        return self.summary_pandas()

    def timeseries_pandas(self) -> Any:
        """Every vehicle's time series in one long table, with a ``seed`` column; units in
        ``df.attrs["units"]``."""
        pd = _pandas()
        df = pd.concat(
            [pd.DataFrame(r.timeseries).assign(seed=r.summary["seed"]) for r in self],
            ignore_index=True,
        )
        df.attrs["units"] = {k: column_unit(k) for k in df.columns if k != "seed"}
        return df

    def plot(self) -> Any:
        """The batch's flights overlaid (position, altitude, sink rate, attitude against
        time), one colour per vehicle, as a matplotlib Figure."""
        from ..report.figures import overlay_figure

        if not self:
            raise ValueError("an empty batch has nothing to plot")
        s = self[0].summary
        runs = {f"seed {r.summary['seed']}": r.timeseries for r in self}
        return overlay_figure(runs, None, f"{s['scenario']}, {s['controller']}: {len(self)} "
                                          "vehicles")  # fmt: skip

    def __repr__(self) -> str:
        from collections import Counter

        if not self:
            return "<BatchResult: empty>"
        s = self[0].summary
        counts = Counter(r.summary["outcome"] for r in self)
        outcomes = ", ".join(f"{n} {o}" for o, n in counts.items())
        return f"<BatchResult {s['scenario']} {s['controller']}, {len(self)} vehicles: {outcomes}>"


#: Section 8-6 limits
RISK_LIMITS = {"PHITD_deg": 10.0, "TTATD_deg": 10.0, "XTD_m": 0.52, "YTD_m": 0.52, "ZDTD_mps": 2.0}


def mission_outcome(status: int, figures: dict[str, Any]) -> str:
    """landed, outside the landing area, tipped, too fast, sea, crashed or timed out/lost;
    with landing-gear contact also bounced, tipped over and slid off (what the contact phase
    ended in, before the Section 8-6 limits are applied). On a rolling and pitching deck the
    attitude limit holds for the attitude relative to the deck (``PHITD_rel_deg``,
    ``TTATD_rel_deg``): a vehicle level with a deck tilted 12 deg has not tipped."""
    if status in (BOUNCED, TIPPED, SLID):
        return STATUS_NAMES[status]
    if status == LANDED:
        rel = "_rel" if "PHITD_rel_deg" in figures else ""
        if abs(figures[f"PHITD{rel}_deg"]) > 10 or abs(figures[f"TTATD{rel}_deg"]) > 10:
            return "tipped"
        if abs(figures["XTD_m"]) > 0.52 or abs(figures["YTD_m"]) > 0.52:
            return "outside the landing area"
        if figures["ZDTD_mps"] > 2.0:
            return "too fast"
        return "landed"
    if status == SEA:
        return "sea"
    if status in (3, 4):
        return "crashed"
    return (
        "lost"
        if figures.get("final_mode") == "search" and figures.get("target_seen")
        else "timed out"
    )


def touchdown_criteria(log: BatchLog, vehicle: int = 0) -> dict[str, Any]:
    """Section 8-2 criteria at the touchdown instant: PHITD, TTATD (deg), XTD, YTD (m, platform
    frame: from the deck centre, North and East axes since the deck does not rotate) and ZDTD
    (relative sink rate, m/s, positive when closing). Empty when there was no touchdown."""
    if int(log.status[vehicle]) not in (*ON_DECK, SEA):
        return {}
    xe = log.event_state[vehicle]
    te = float(log.event_time[vehicle])
    p = log.params[vehicle]
    vd = float(ned_velocity(xe)[2])
    plat_rate = float(platform_rate(te, log.params[vehicle : vehicle + 1])[0])
    out = {
        "PHITD_deg": float(np.degrees(xe[6])),
        "TTATD_deg": float(np.degrees(xe[7])),
        "XTD_m": float(xe[0] - p[P_PLAT_N]),
        "YTD_m": float(xe[1] - p[P_PLAT_E]),
        "ZDTD_mps": vd + plat_rate,
        "touchdown_time_s": te,
    }
    if p[P_DECK_TILT] != 0.0:  # relative to the moving deck, beside the thesis's
        out.update(deck_relative_criteria(xe, te, p))
    return out


def deck_relative_criteria(xe: np.ndarray, te: float, p: np.ndarray) -> dict[str, float]:
    """Touchdown relative to a rolling and pitching deck: the vehicle's roll and pitch less
    the deck's in the vehicle's heading frame, its tilt from the deck's normal (deg), and the
    sink rate relative to the deck point below the centre of mass (m/s, closing positive:
    heave plus the tilt rates times the offset)."""
    roll_d, pitch_d, tilt = deck_tilt(xe, te, p)
    _, _, gn_dot, ge_dot = deck_slope_p(te, p)
    up = platform_rate_p(te, p) + gn_dot * (xe[0] - p[P_PLAT_N]) + ge_dot * (xe[1] - p[P_PLAT_E])
    return {
        "PHITD_rel_deg": float(np.degrees(xe[6] - roll_d)),
        "TTATD_rel_deg": float(np.degrees(xe[7] - pitch_d)),
        "tilt_from_deck_deg": float(np.degrees(tilt)),
        "deck_roll_deg": float(np.degrees(roll_d)),
        "deck_pitch_deg": float(np.degrees(pitch_d)),
        "ZDTD_rel_mps": float(ned_velocity(xe)[2] + up),
    }


def _timeseries(log: BatchLog, vehicle: int = 0) -> dict[str, np.ndarray]:
    s = log.state[:, vehicle]
    ts: dict[str, np.ndarray] = {"t": log.t.copy()}
    for j, name in enumerate(STATE_NAMES):
        ts[name] = s[:, j].copy()
    vel = ned_velocity(s)
    ts["vn"], ts["ve"], ts["vd"] = vel[:, 0], vel[:, 1], vel[:, 2]
    ts["altitude"] = -s[:, 2]
    ref = log.reference[:, vehicle]
    for j, name in enumerate(
        ("x_ref", "y_ref", "z_ref", "vn_ff", "ve_ff", "vd_ff", "z_mode", "psi_ref")
    ):
        ts[name] = ref[:, j].copy()
    fm = log.force_moment[:, vehicle]
    for j, name in enumerate(("Mx_cmd", "My_cmd", "Mz_cmd", "Fz_cmd")):
        ts[name] = fm[:, j].copy()
    for j in range(4):
        ts[f"u_m{j + 1}"] = log.motor_input[:, vehicle, j].copy()
    # true rotor thrusts (Eq. 3-20 at the local density, times ground effect Eq. 3-28 at the
    # rotor plane's height over the surface below, as the plant computes it)
    p = log.params[vehicle]
    plat = log.platform[:, vehicle]
    ts["platform_height"] = plat.copy()
    thrust = logged_rotor_thrusts(
        np.ascontiguousarray(log.t, dtype=float), np.ascontiguousarray(s), p
    )
    for j in range(4):
        ts[f"F{j + 1}"] = thrust[:, j]
    if log.estimate is not None:
        for j, name in enumerate(STATE_NAMES[:12]):
            ts[f"{name}_est"] = log.estimate[:, vehicle, j].copy()
    if log.navigation is not None:
        for j, name in enumerate(NAV_LOG):
            ts[name] = log.navigation[:, vehicle, j].copy()
    return ts




def estimation_statistics(log: BatchLog, vehicle: int = 0, settle: float = 5.0) -> dict[str, Any]:
    """Errors of the estimates against the truth (mean and std per state, as Table 6-2) after
    ``settle`` seconds, and the reliability tests of the camera and barometer innovations."""
    out: dict[str, Any] = {}
    if log.estimate is None:
        return out
    sel = log.t >= settle
    if not sel.any():  # a run shorter than the settling time: no statistics, not NaN
        return out
    truth = log.state[sel, vehicle, :12]
    est = log.estimate[sel, vehicle]
    err = est - truth
    err[:, 6:9] = (err[:, 6:9] + np.pi) % (2 * np.pi) - np.pi
    names = ("x", "y", "z", "u", "v", "w", "phi", "theta", "psi")
    out["errors"] = {
        nm: {"mean": float(err[:, i].mean()), "std": float(err[:, i].std())}
        for i, nm in enumerate(names)
    }
    if log.navigation is not None:
        nav = log.navigation[sel, vehicle]
        tests = {}
        for j, label in enumerate(("camera_x", "camera_y", "barometer")):
            ok = np.isfinite(nav[:, j])
            if ok.sum() > 30:
                tests[label] = innovation_tests(nav[ok, j], nav[ok, 3 + j])
                tests[label]["count"] = int(ok.sum())
        out["innovations"] = tests
    return out


def _config_argument(config: Any) -> Config:
    """``config`` of the Python API: a Config, a path to a TOML file, or None (defaults)."""
    import os

    if config is None:
        return Config()
    if isinstance(config, Config):
        return config
    if isinstance(config, str | os.PathLike):
        return load_config(config)
    raise TypeError(
        f"config: must be a Config, a path to a TOML file or None, got {type(config).__name__}"
    )


def simulate(
    scenario: str = "mission",
    controller: str | None = None,
    config: Config | str | Path | None = None,
    seed: int = 0,
    uncertainty: dict[str, float] | None = None,
    estimator: str | None = None,
    world: str = "thesis",
    sea_state: int = 4,
) -> SimulationResult:
    """Fly one vehicle through a scenario in closed loop, with the defaults of ``buoyland
    simulate``: the autoland mission with incremental backstepping and the estimators.

    Parameters
    ----------
    scenario : str
        Scenario name: ``"mission"`` (the autoland mission of chapter 2: search, tracking,
        observation, landing, on a sea and wind drawn from Section 8-1 by ``seed``),
        ``"preliminary"`` (Section 7-6, 16 s) or ``"descent"`` (Section 8-5-1).
    controller : str, optional
        ``"lin"`` (linear cascaded, Section 7-3), ``"bks"`` (backstepping, Eq. 7-72),
        ``"ibks"`` (incremental backstepping, Section 7-2) or ``"hover"`` (the real-time hover
        loop, Section 9-6); default ``"ibks"`` for the mission, ``"lin"`` otherwise.
    config : Config or path, optional
        Parameter set, or the path of a TOML parameter file; defaults to the reference
        values.
    seed : int
        Seed of the run's random streams (recorded; the preliminary scenario draws none).
    uncertainty : dict, optional
        Uncertainty multipliers by name (``mass``, ``inertia``, ``motor_torque_constant``,
        ``motor_time_constant``, ``gyro``), applied to the plant only.
    estimator : str, optional
        ``"perfect"`` (perfect state knowledge) or ``"ekf"``: Appendix A sensors, the attitude
        complementary filter and the position/velocity EKF in the loop (Section 6-3); default
        ``"ekf"`` for the mission, ``"perfect"`` otherwise.
    world : str
        The mission's world: ``"thesis"`` (Section 8-1's sea and wind, the thesis's rules) or
        ``"sea"`` (the Beaufort level's wind, turbulence, spectral sea and rolling deck, and
        the sea preset's landing logic, :mod:`buoyland.config.presets`).
    sea_state : int
        The Beaufort level of the ``sea`` world (0..6).

    Returns
    -------
    SimulationResult
        ``result.summary`` and ``result.timeseries`` (e.g. ``result.timeseries["altitude"]``).

    Examples
    --------
    >>> import buoyland
    >>> r = buoyland.simulate("preliminary", "lin")
    >>> round(r.summary["figures"]["sink_rate_mean_mps"], 2)
    0.5
    """
    return _run(scenario, controller, config, [seed], uncertainty, estimator, world,
                sea_state)[0]


def simulate_batch(
    scenario: str = "mission",
    controller: str | None = None,
    seeds: Any = range(10),
    config: Config | str | Path | None = None,
    uncertainty: dict[str, float] | None = None,
    estimator: str | None = None,
    world: str = "thesis",
    sea_state: int = 4,
) -> BatchResult:
    """Fly one vehicle per seed, all at once in one batch of the engine: the same runs as
    :func:`simulate` with each seed (the same streams, the same outcome), in about the time
    of the longest.

    Parameters
    ----------
    scenario, controller, config, uncertainty, estimator, world, sea_state
        As :func:`simulate`.
    seeds : iterable of int
        One vehicle per seed; with the mission, each seed draws its own sea, wind and
        temperature (Section 8-1).

    Returns
    -------
    BatchResult
        A list of :class:`SimulationResult`, with ``summary_pandas()`` (one row per vehicle),
        ``timeseries_pandas()`` (all time series, long form) and ``plot()``.

    Examples
    --------
    >>> import buoyland
    >>> runs = buoyland.simulate_batch("preliminary", "lin", seeds=[0, 1])
    >>> len(runs)
    2
    """
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds: give at least one")
    return BatchResult(_run(scenario, controller, config, seeds, uncertainty, estimator, world,
                            sea_state))


def _run(
    scenario: str,
    controller: str | None,
    config: Any,
    seeds: list[Any],
    uncertainty: dict[str, float] | None,
    estimator: str | None,
    world: str = "thesis",
    sea_state: int = 4,
) -> list[SimulationResult]:
    """The runs of :func:`simulate` and :func:`simulate_batch`: one vehicle per seed, one
    batch. Each vehicle's noise streams are keyed by its seed alone (vehicle number 0), so a
    vehicle of a batch flies as the same seed flown alone."""
    from .scenarios import SCENARIOS

    if scenario != "mission" and scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; known: mission, {', '.join(SCENARIOS)}")
    controller = controller or ("ibks" if scenario == "mission" else "lin")
    estimator = estimator or ("ekf" if scenario == "mission" else "perfect")
    if world not in ("thesis", "sea"):
        raise ValueError(f"world: must be 'thesis' or 'sea', got {world!r}")
    if world == "sea" and scenario != "mission":
        raise ValueError(f"world 'sea' is a world of the mission, not of {scenario!r}")
    base = resolve_preset(_config_argument(config), world)
    for seed in seeds:
        ok = isinstance(seed, int | np.integer) and not isinstance(seed, bool)
        if not ok or not 0 <= seed < 2**32:
            raise TypeError(f"seed: must be an integer in 0..4294967295, got {seed!r}")
    seeds = [int(s) for s in seeds]
    n = len(seeds)
    if uncertainty:
        unknown = set(uncertainty) - set(UNCERTAINTY_FIELDS)
        if unknown:
            raise ConfigError(
                f"uncertainty.{sorted(unknown)[0]}",
                f"unknown uncertainty (known: {', '.join(UNCERTAINTY_FIELDS)})",
            )
        base = with_overrides(base, {f"uncertainty.{k}": v for k, v in uncertainty.items()})
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; known: {', '.join(CONTROLLERS)}")
    if estimator not in ESTIMATORS:
        raise ValueError(f"unknown estimator {estimator!r}; known: {', '.join(ESTIMATORS)}")
    mission = None
    drawn: list[dict[str, Any]] = [{} for _ in seeds]
    if scenario == "mission":
        refuse_unused_in_mission(base)
        missions = []
        for k, seed in enumerate(seeds):
            if world == "sea":
                c, drawn[k] = draw_sea_world(base, seed, sea_state)
            else:
                c, drawn[k] = drawn_conditions(base, seed)
            missions.append(Mission(c))
        cfgs = [m.platform_config() for m in missions]
        mission = missions[0]  # the batch's mode logic; its settings are every vehicle's
        scen: Any = mission
    else:
        scen = get_scenario(scenario)
        cfgs = [base] * n
    cfg = cfgs[0]
    # each vehicle's own trim: the rotor speed of hover depends on the drawn temperature
    x0 = np.vstack([scen.initial_states(c, 1) for c in cfgs])
    seed_arr, ids = np.array(seeds, dtype=np.int64), np.zeros(n, dtype=np.int64)
    loop = assemble(cfgs, cfg, scen, controller, estimator, x0, seed_arr, ids)
    ctrl, dt = loop.controller, loop.dt
    wall = time.perf_counter()
    log = loop.run()
    wall = time.perf_counter() - wall
    results = []
    for k, seed in enumerate(seeds):
        ts = _timeseries(log, k)
        if n > 1 and np.isfinite(log.event_time[k]):  # the batch ran on after this one ended
            keep = ts["t"] < log.event_time[k] + dt * (1 - 1e-9)  # up to the step it ended in
            ts = {name: col[keep] for name, col in ts.items()}
        outcome = STATUS_NAMES[int(log.status[k])]
        if mission is not None:
            figures = mission.summarize(ts, touchdown_criteria(log, k), k)
            outcome = mission_outcome(int(log.status[k]), figures)
        else:
            figures = scen.summarize(ts, touchdown_criteria(log, k))
        summary = {
            "scenario": scen.name,
            "controller": controller,
            "seed": seed,
            "outcome": outcome,
            "event_time_s": None if np.isnan(log.event_time[k]) else float(log.event_time[k]),
            "simulated_time_s": float(ts["t"][-1]),
            "control_step_s": dt,
            "plant_step_s": dt / cfg.simulation.plant_substeps,
            "wall_time_s": wall,
            "uncertainty": {u: getattr(cfg.uncertainty, u) for u in UNCERTAINTY_FIELDS},
            "gains": ctrl.design.as_dict() if hasattr(ctrl, "design") else dict(ctrl.gains),
            "estimator": estimator,
            "figures": figures,
        }
        if scenario == "mission":
            summary["drawn_conditions"] = drawn[k]  # what the seed drew (the config the rest)
        if estimator != "perfect":
            summary["estimation"] = estimation_statistics(log, k)
            g = log.gate_counts[k]  # type: ignore[index]
            summary["estimation"]["gate"] = {
                "rejected": {s: int(v) for s, v in zip(GATED, g[:3], strict=True)},
                "recovered": {s: int(v) for s, v in zip(GATED, g[3:], strict=True)},
            }
        summary["peak_tilt_deg"] = float(np.degrees(log.peak_tilt[k]))  # type: ignore[index]
        results.append(SimulationResult(summary=summary, timeseries=ts, config=cfgs[k], log=log))
    return results
