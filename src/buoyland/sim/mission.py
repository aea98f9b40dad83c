"""The autoland mission (chapter 2, Fig. 2-1): search, tracking, observation, land.

Modes, per vehicle:

* **search**: GPS navigation to the nearest anchor at the search altitude of Eq. 2-1/2-2,
  then a square-spiral coverage pattern around it while the platform is not in view; leaves
  when the camera has seen the target in ``acquire_frames`` consecutive frames and the vision
  filter has converged (horizontal standard deviation under ``converged_std``);
* **tracking**: align with the target and descend to the observation height above the deck;
  the target is lost after ``lost_frames`` consecutive frames without it (back to search);
* **observation**: hold, and run the heave estimator (Section 6-2) on ``z_plat = barometric
  altitude - camera relative height``; permission to land once it has converged; the lost-target
  check stays active;
* **land**: inertial descent at the design sink rate (K_z = 0, Eq. 7-104/7-105) while far, then
  relative descent below ``relative_height`` with ``sink + z_plat_dot`` (Eq. 7-106/7-107); no
  lost-target abort (the thesis's choice);
* touchdown ends the run (the plant's event).

Simplification (stated in the docs): the plant models one platform, the one whose anchor is
nearest the start, displaced from its anchor by its drift; the other anchors take part in the
choice only. The vehicle navigates to the *anchor*; the camera fixes are referred to the anchor
too (the vision filter works relative to the platform), so a drifted platform is tracked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Config
from ..control.linear import R_POS, R_PSI, R_VFF, R_ZMODE
from ..estimation.heave import HeaveEstimator, HeaveSettings
from ..frames import t_nb
from ..mission.search import search_altitude
from ..plant.dynamics import ideal_imu_batch
from ..plant.layout import hover_state
from ..sensors.models import CAM_VALID, SensorSuite

__all__ = ["MODES", "MissionSettings", "Mission", "PerfectWithSensors", "draw_conditions"]


def draw_conditions(cfg: Config, seed: int) -> Config:
    """A sea, wind and MSL temperature drawn from the uniform distributions of Section 8-1:
    three heave components (amplitude 0..1 m, period 5..15 s, phase 0..360 deg), wind 0..8 m/s
    at 100 m from 0..360 deg, temperature 0..30 C. The platform's waves of ``cfg`` are kept if
    it has any.

    Parameters
    ----------
    cfg : Config
        Parameter set.
    seed : int
        Seed of the draw.
    """
    import dataclasses

    from ..config import Wave

    rng = np.random.default_rng(np.random.SeedSequence([seed, 8_1]))
    env = cfg.environment
    waves = env.platform.waves or tuple(
        Wave(amplitude=float(rng.uniform(0, 1)), period=float(rng.uniform(5, 15)),
             phase_deg=float(rng.uniform(0, 360)))
        for _ in range(3)
    )  # fmt: skip
    wind = dataclasses.replace(env.wind, speed_ref=float(rng.uniform(0, 8)),
                               direction_deg=float(rng.uniform(0, 360)))  # fmt: skip
    atm = dataclasses.replace(env.atmosphere, msl_temperature_c=float(rng.uniform(0, 30)))
    plat = dataclasses.replace(env.platform, waves=waves)
    return dataclasses.replace(
        cfg, environment=dataclasses.replace(env, platform=plat, wind=wind, atmosphere=atm)
    )


MODES = ("search", "tracking", "observation", "land_inertial", "land_relative")
SEARCH, TRACKING, OBSERVATION, LAND_INERTIAL, LAND_RELATIVE = range(5)


@dataclass(frozen=True)
class MissionSettings:
    """Mission thresholds (chosen here; justified in docs/design.md).

    Parameters
    ----------
    anchors : tuple of (float, float)
        Anchor positions (North, East) of the platforms (m).
    drift : (float, float)
        The platform's displacement from its anchor (m), within ``drift_radius``.
    drift_radius : float
        Radius around the anchor within which the platform may be (R_p - deck radius, m).
    start : (float, float, float)
        Start North, East (m) and altitude above MSL (m).
    gps_error_window : float
        P_e of Eq. 2-2 (m).
    observation_height : float
        Height above the mean deck for observation (m).
    relative_height : float
        Height above the deck below which the descent is relative (m).
    sink_rate : float
        Design touchdown sink rate (m/s).
    acquire_frames, lost_frames : int
        Consecutive camera frames to acquire and to lose the target.
    converged_std : float
        Horizontal standard deviation of the vision filter that counts as converged (m).
    align_tolerance : float
        Horizontal and vertical alignment for the observation to start (m).
    timeout : float
        End of the run (s).
    """

    anchors: tuple[tuple[float, float], ...] = ((0.0, 0.0), (40.0, 25.0), (-35.0, 30.0))
    drift: tuple[float, float] = (0.0, 0.0)
    drift_radius: float = 3.0
    start: tuple[float, float, float] = (-12.0, 9.0, 20.0)
    gps_error_window: float = 4.0
    observation_height: float = 5.0
    relative_height: float = 2.0
    sink_rate: float = 0.5
    acquire_frames: int = 5
    lost_frames: int = 10
    converged_std: float = 0.3
    align_tolerance: float = 0.3
    timeout: float = 300.0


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
    """

    def __init__(self, cfg: Config, n: int, seeds: np.ndarray) -> None:
        self.sensors = SensorSuite(cfg, n, seeds)
        self._imu = np.zeros((n, 6))
        self.step_index = 0

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sample the sensors; return the true state and the ideal IMU."""
        self.sensors.measure(truth, u_m, params, t, self.step_index, work)
        ideal_imu_batch(truth, u_m, params, t, self._imu, work)
        self.step_index += 1
        return truth[:, :12], self._imu


@dataclass
class _Vehicle:
    mode: int = SEARCH
    seen: int = 0
    missing: int = 0
    waypoint: int = 0
    switches: list[tuple[float, str]] = field(default_factory=list)
    heave: HeaveEstimator | None = None
    deck_samples: list[float] = field(default_factory=list)
    heave_last: dict[str, float] | None = None
    ever_seen: bool = False


class Mission:
    """The autoland mission as a scenario of the batched engine (module docstring).

    Parameters
    ----------
    cfg : Config
        Parameter set (the platform's waves and radius, the camera).
    settings : MissionSettings
        Thresholds and geometry.
    """

    name = "mission"

    def __init__(self, cfg: Config, settings: MissionSettings = MissionSettings()) -> None:
        self.cfg = cfg
        self.s = settings
        self.t_end = settings.timeout
        sx, sy, _ = settings.start
        d2 = [(a[0] - sx) ** 2 + (a[1] - sy) ** 2 for a in settings.anchors]
        self.anchor = settings.anchors[int(np.argmin(d2))]
        fov = min(cfg.sensors.camera_fov_x_deg, cfg.sensors.camera_fov_y_deg)
        h, dh = search_altitude(settings.drift_radius + cfg.environment.platform.radius,
                                settings.gps_error_window, fov)  # fmt: skip
        self.search_height = h + dh  # above the mean deck
        self.estimator: Any = None
        self.vehicles: list[_Vehicle] = []
        self.dt = 1.0 / cfg.simulation.control_rate_hz
        self.step = 0
        # z_plat = baro - camera height: barometer and camera noise, and the attitude error at
        # the observation height (0.2 deg, the complementary filter's bias, docs/results.md)
        sn = cfg.sensors
        self.heave_std = max(
            0.01,
            math.sqrt(
                sn.barometer.noise_std**2
                + sn.camera.noise_std**2
                + (settings.observation_height * math.radians(0.2)) ** 2
            ),
        )

    def platform_config(self) -> Config:
        """The config with the platform at the chosen anchor plus its drift."""
        import dataclasses

        env = self.cfg.environment
        plat = dataclasses.replace(env.platform, north=self.anchor[0] + self.s.drift[0],
                                   east=self.anchor[1] + self.s.drift[1])  # fmt: skip
        return dataclasses.replace(self.cfg, environment=dataclasses.replace(env, platform=plat))

    def initial_states(self, cfg: Config, n: int) -> np.ndarray:
        sx, sy, sh = self.s.start
        return np.tile(hover_state(cfg, sx, sy, sh), (n, 1))

    def bind(self, estimator: Any, n: int) -> None:
        """Attach the estimator whose sensors the mission reads (and whose GPS it switches)."""
        self.estimator = estimator
        self.vehicles = [_Vehicle() for _ in range(n)]
        for v in self.vehicles:
            v.switches.append((0.0, "search"))
        if hasattr(estimator, "set_target"):
            estimator.set_target(np.full(n, self.anchor[0]), np.full(n, self.anchor[1]))
            estimator.set_gps(np.ones(n, dtype=bool))

    def _switch(self, k: int, v: _Vehicle, mode: int, t: float) -> None:
        v.mode = mode
        v.switches.append((t, MODES[mode]))
        if hasattr(self.estimator, "set_gps"):
            flags = np.array([w.mode == SEARCH for w in self.vehicles])
            self.estimator.set_gps(flags)
        if mode == SEARCH:
            v.seen = 0
            v.heave = None
            v.deck_samples.clear()

    def _filter_std(self, k: int) -> float:
        cov = getattr(self.estimator, "covariance", None)
        if cov is None:
            return 0.0
        p = cov()[k]
        return float(math.sqrt(max(p[0, 0], p[1, 1])))

    def references(self, t: float, xh: np.ndarray, out: np.ndarray) -> np.ndarray:
        s = self.s
        sen = self.estimator.sensors
        frame = sen.camera_valid_step >= 0
        an, ae = self.anchor
        out[:, R_PSI] = 0.0
        for k, v in enumerate(self.vehicles):
            x = xh[k]
            visible = frame and sen.camera[k, CAM_VALID] > 0.5
            deck_meas = None
            if frame:
                if visible:
                    v.seen += 1
                    v.missing = 0
                    v.ever_seen = True
                    r_n = t_nb(x[6], x[7], x[8]).T @ sen.camera[k, :3]
                    deck_meas = float(sen.baro[k] - r_n[2])  # Eq. 6-45's measurement
                    v.deck_samples.append(deck_meas)
                    if len(v.deck_samples) > 50:
                        v.deck_samples.pop(0)
                else:
                    v.seen = 0
                    v.missing += 1
            deck = float(np.mean(v.deck_samples)) if v.deck_samples else 0.0
            if v.heave is not None and frame:
                v.heave_last = v.heave.step(deck_meas)
            target = (an, ae)
            if self.estimator.__class__.__name__ == "PerfectWithSensors" and visible:
                # perfect knowledge: the relative position places the platform itself
                r_n = t_nb(x[6], x[7], x[8]).T @ sen.camera[k, :3]
                target = (x[0] + r_n[0], x[1] + r_n[1])
            if v.mode == SEARCH:
                wp = self._waypoint(v, x, t)
                out[k, R_POS : R_POS + 3] = (wp[0], wp[1], -(deck + self.search_height))
                out[k, R_VFF : R_VFF + 3] = 0.0
                out[k, R_ZMODE] = 1.0
                if v.seen >= s.acquire_frames and self._filter_std(k) < s.converged_std:
                    self._switch(k, v, TRACKING, t)
            elif v.mode in (TRACKING, OBSERVATION):
                h_ref = deck + s.observation_height
                out[k, R_POS : R_POS + 3] = (target[0], target[1], -h_ref)
                out[k, R_VFF : R_VFF + 3] = 0.0
                out[k, R_ZMODE] = 1.0
                if v.missing >= s.lost_frames:
                    self._switch(k, v, SEARCH, t)
                elif v.mode == TRACKING:
                    herr = math.hypot(x[0] - target[0], x[1] - target[1])
                    if herr < s.align_tolerance and abs(-x[2] - h_ref) < s.align_tolerance:
                        v.heave = HeaveEstimator(0.1, HeaveSettings(measurement_std=self.heave_std))
                        self._switch(k, v, OBSERVATION, t)
                elif v.heave is not None and v.heave.converged:
                    self._switch(k, v, LAND_INERTIAL, t)
            else:
                est = v.heave_last or {"z": 0.0, "z_dot": 0.0, "offset": deck}
                deck_now = est["z"] + est["offset"]
                height = -x[2] - deck_now
                out[k, R_POS : R_POS + 3] = (target[0], target[1], x[2])
                out[k, R_ZMODE] = 0.0
                out[k, R_VFF : R_VFF + 2] = 0.0
                if v.mode == LAND_INERTIAL:
                    out[k, R_VFF + 2] = s.sink_rate  # Eq. 7-105
                    if height < s.relative_height:
                        self._switch(k, v, LAND_RELATIVE, t)
                else:
                    out[k, R_VFF + 2] = s.sink_rate - est["z_dot"]  # Eq. 7-107 (NED down)
        self.step += 1
        return out

    def _waypoint(self, v: _Vehicle, x: np.ndarray, t: float) -> tuple[float, float]:
        """The anchor, then a square spiral around it (coverage) while nothing is in view."""
        an, ae = self.anchor
        spacing = 0.8 * self.search_height * math.tan(math.radians(30.0))
        pts = [(0.0, 0.0)]
        leg = 1
        dirs = ((1, 0), (0, 1), (-1, 0), (0, -1))
        px, py = 0.0, 0.0
        i = 0
        while len(pts) < 24:
            for _ in range(2):
                dx, dy = dirs[i % 4]
                px, py = px + dx * leg * spacing, py + dy * leg * spacing
                pts.append((px, py))
                i += 1
            leg += 1
        wp = pts[min(v.waypoint, len(pts) - 1)]
        if math.hypot(x[0] - an - wp[0], x[1] - ae - wp[1]) < 1.0 and v.seen == 0:
            v.waypoint += 1
        return an + wp[0], ae + wp[1]

    def summarize(self, ts: dict[str, np.ndarray], event: dict[str, Any]) -> dict[str, Any]:
        """Touchdown criteria, mode switch times and the outcome against Section 8-6's limits."""
        v = self.vehicles[0]
        out: dict[str, Any] = dict(event)
        out["mode_switches"] = [{"t_s": t, "mode": m} for t, m in v.switches]
        out["final_mode"] = MODES[v.mode]
        out["target_seen"] = v.ever_seen
        return out
