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

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from ..config import Config
from ..control.base import R_ATT, R_ATT_ON, R_POS, R_PSI, R_VFF, R_ZMODE
from ..core.frames import body_to_ned_rows
from ..estimation.deck.attitude import DeckAttitudeBank
from ..estimation.deck.bank import HeaveBank
from ..estimation.deck.heave import HeaveSettings
from ..estimation.deck.kalman import SpectralDeckBank
from ..estimation.deck.predict import ArDeckBank
from ..estimation.perfect import PerfectWithSensors
from ..plant.params import hover_state
from ..sensors.models import CAM_VALID
from .modes import (
    F_COV,
    F_LULL,
    F_MODEL,
    F_SETTLE,
    F_STARTED,
    F_TRUTH,
    F_VALIDITY,
    LAND_INERTIAL,
    LAND_RELATIVE,
    N_FLAGS,
    N_SETTINGS,
    OBSERVATION,
    S_GATE_H,
    SEARCH,
    STAY,
    TRACKING,
    limit_row,
    mission_step,
)
from .search import search_altitude

__all__ = [
    "MODES",
    "MissionSettings",
    "Mission",
    "limited_reference",
]


MODES = ("search", "tracking", "observation", "land_inertial", "land_relative")
#: deck_strategy 'lull': how the final descent was chosen (none: touchdown during the hold)
LULL_KINDS = ("none", "quiescent", "best", "unassessed")
LULL_QUIESCENT, LULL_BEST, LULL_UNASSESSED = 1, 2, 3
#: the hold's height loop (1/s): the sink command corrects the height over the deck at this rate
LULL_HOLD_GAIN = 0.5
#: the gate's height loop (1/s): faster than the hold's, the gate being close to the deck
GATE_GAIN = 1.0
#: the gate decides once the vehicle is within this height (m) above it
GATE_BAND = 0.05
#: deck matching: the attitude band's centre leaves the vehicle's own attitude and moves toward
#: the deck's forecast at most this fast (rad/s), and never beyond MATCH_TILT (rad): a step in
#: the command (the start of the matching, a refit of the filter) overshot to 22 deg in a trial
MATCH_RATE, MATCH_TILT = math.radians(60.0), math.radians(15.0)
#: ... with the band widened by MATCH_WIDEN (rad/m) per metre of horizontal error beyond
#: MATCH_RADIUS (m) up to MATCH_BAND (rad; Section 8-6's limit), so the position comes first
#: off the centre (the deck's radius is 1 m: the tip-overs touched down 0.6 m or more from it);
#: once on, kept up to MATCH_RELEASE times deck_match_height
MATCH_RADIUS, MATCH_WIDEN, MATCH_BAND = 0.2, math.radians(20.0), math.radians(10.0)
MATCH_RELEASE = 1.5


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
    max_observation : float
        Longest observation (s): after it the vehicle lands on the running heave estimate even
        without the convergence indicator (a sea with no dominant component, which a single
        oscillator cannot fit, never gives it), and the run records the landing as forced.
    timeout : float
        End of the run (s).
    reference_speed : (float, float)
        Horizontal and vertical speed limits of the position reference (m/s).
    reference_accel : (float, float)
        Horizontal and vertical acceleration limits of the position reference (m/s^2): the
        reference leaves the current state and reaches each new goal (a waypoint, the target,
        a new height) along a speed- and acceleration-limited path, so no mode switch
        commands a step (docs/design.md).
    settle_time : float
        The navigation warm-up (s): the references hold the estimated position until then,
        while the first GPS and camera fixes move the estimate (a real autopilot waits for
        its filter before it flies a mission).
    reset_threshold : float
        A jump of the position estimate larger than this in one step (m, beyond what its
        velocity explains) is a navigation reset, like the GPS-to-camera handover: the
        references move with it, so that the jump is not a step in the position error.
    deck_measurement : str
        ``arrival``: a camera fix's deck height is the barometer less the fix rotated with the
        attitude estimate, both of the step it arrives at (the thesis's Eq. 6-45 as its
        mission uses it: a climb of v m/s biases it by v times the delay); ``validity``: both
        of the step the image was taken at, and the heave estimate, which is then of that
        time, carried to the current step along the filter's oscillator.
    deck_strategy : str
        ``thesis``: the relative descent follows the Section 6-2 filter, whose convergence is
        the permission to land; ``ar``: an AR model of the deck identified online
        (:class:`~..estimation.deck.predict.ArDeckBank`) once it has 30 s of measurements,
        the filter before that, and the permission is the filter's convergence or the AR
        model's readiness, whichever comes first (a landing is forced only when neither came
        within ``max_observation``); ``components``: the same with the Kalman filter of wave
        components (:class:`~..estimation.deck.kalman.SpectralDeckBank`); ``lull``: the
        component filter, and the vehicle holds at ``relative_height`` over the deck,
        following it, until the filter's forecast keeps the deck's rate under
        ``lull_rate_limit`` and its acceleration under ``lull_accel_limit``, both with
        ``lull_probability``, over the touchdown window (the predicted touchdown
        ``+- lull_window``); after ``lull_wait`` s it takes the best window (the first frame
        whose probability is at least the best seen so far, at most ``lull_wait`` later), and
        the run records which it was; a deck in which the filter finds no wave component (a
        calm sea) lands after ``lull_wait``, recorded as unassessed; ``deck-state``: ``lull``
        on the whole deck state: the deck's roll and pitch, from the buoy's telemetry
        (``sensors.deck_link``) through a component filter each
        (:class:`~..estimation.deck.attitude.DeckAttitudeBank`), must also stay under
        ``tilt_limit_deg`` over the window, and the probability is the product of the two;
        below ``deck_match_height`` over the deck, the vehicle's roll and pitch follow the
        deck's forecast ``deck_match_lead`` s ahead within ``deck_match_band_deg`` (an
        attitude band in the reference row, :data:`~..control.base.R_ATT`), so that it meets
        the deck nearly level with it and still holds its position.
    lull_rate_limit, lull_accel_limit, lull_probability, lull_window, lull_wait : float
        The quiescent period's limits (m/s, m/s^2), its probability, the touchdown window's
        half-width (s) and the longest hold (s).
    deck_tilt_forecast : str
        ``deck-state``'s forecast of the deck's roll and pitch
        (:data:`~..estimation.deck.attitude.TILT_PREDICTORS`).
    tilt_limit_deg, deck_match_height, deck_match_lead, deck_match_band_deg : float
        ``deck-state``'s tilt limit (deg), the height under which the attitude follows the
        deck's (m; 0: never), the lead of that forecast (s) and the band about it the
        velocity loop's roll and pitch are held in (deg).
    deck_gate_height, deck_gate_tilt_deg, deck_gate_probability, deck_gate_window : float
        ``deck-state``'s gate (m over the deck; 0: none): a committed vehicle sinks to it
        and holds there, following the deck, until the forecast keeps both tilt angles
        under ``deck_gate_tilt_deg`` over the last descent's touchdown window (``+-
        deck_gate_window`` s) with ``deck_gate_probability``; the decision is taken at the
        gate, where the forecast spans the last descent alone.
    deck_gate_rate_limit, deck_gate_accel_limit, deck_gate_wait : float
        The deck's heave rate and acceleration the gate's window stays under too (m/s,
        m/s^2; 0: the tilt alone, the rate alone), and the hold at the gate (s, from the
        commit) for such a window, after which the bar falls to 0 over as long again and the
        first window above it is taken (the run records the clearing as forced).
    deck_lead : float
        With the component filter: the relative descent follows the filter's
        forecast of the deck this many seconds after its estimate of the deck now (whole
        camera frames), a lead for the vehicle's own lag; 0 (default): the estimate.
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
    max_observation: float = 120.0
    timeout: float = 300.0
    reference_speed: tuple[float, float] = (2.0, 1.5)
    reference_accel: tuple[float, float] = (1.0, 0.5)
    settle_time: float = 1.0
    reset_threshold: float = 0.05
    deck_measurement: str = "arrival"
    deck_strategy: str = "thesis"
    lull_rate_limit: float = 0.3
    lull_accel_limit: float = 0.5
    lull_probability: float = 0.8
    lull_window: float = 1.0
    lull_wait: float = 30.0
    deck_lead: float = 0.0
    tilt_limit_deg: float = 4.0
    deck_tilt_forecast: str = "direct"
    deck_match_height: float = 0.0
    deck_match_lead: float = 0.2
    deck_match_band_deg: float = 4.0
    deck_gate_height: float = 0.0
    deck_gate_tilt_deg: float = 6.0
    deck_gate_probability: float = 0.8
    deck_gate_window: float = 0.2
    deck_gate_rate_limit: float = 0.4
    deck_gate_accel_limit: float = 0.0
    deck_gate_wait: float = 15.0

    @property
    def heave_model(self) -> str:
        """The deck model of the relative descent: ``oscillator`` (the Section 6-2 filter),
        ``ar`` or ``components``."""
        return {"thesis": "oscillator", "ar": "ar"}.get(self.deck_strategy, "components")

    @property
    def landing_rule(self) -> str:
        """When the final descent starts: ``permission`` (at once) or ``lull``."""
        return "lull" if self.deck_strategy in ("lull", "deck-state") else "permission"

    @classmethod
    def from_config(cls, cfg: Config, **overrides: Any) -> MissionSettings:
        """The thresholds of ``cfg.mission`` (the ``[mission]`` TOML section), with the
        geometry (anchors, drift, start) at its defaults unless given in ``overrides``."""
        m = cfg.mission
        values: dict[str, Any] = {
            f.name: getattr(m, f.name)
            for f in dataclasses.fields(m)
            if not f.name.startswith("reference_")
        }
        values["reference_speed"] = (m.reference_speed_horizontal, m.reference_speed_vertical)
        values["reference_accel"] = (m.reference_accel_horizontal, m.reference_accel_vertical)
        return cls(**{**values, **overrides})


def limited_reference(
    pos: np.ndarray,
    vel: np.ndarray,
    goal: np.ndarray,
    vmax: float,
    amax: float,
    dt: float,
) -> None:
    """Advance speed- and acceleration-limited references toward ``goal``, in place.

    ``pos``, ``vel`` and ``goal`` are (N, D): D = 2 moves in the horizontal plane along the
    straight line to the goal, D = 1 along one axis. The desired velocity points at the goal
    with the speed ``min(vmax, sqrt(2 amax d))`` at distance ``d`` (the fastest approach that
    can still brake at ``amax``); the velocity moves toward it by at most ``amax dt`` a step.

    Parameters
    ----------
    pos, vel : (N, D) arrays
        Reference positions (m) and velocities (m/s), updated.
    goal : (N, D) array
        Goals (m).
    vmax, amax : float
        Speed (m/s) and acceleration (m/s^2) limits.
    dt : float
        Step (s).
    """
    _limited_reference(pos, vel, goal, vmax, amax, dt)


@njit(cache=True)
def _match_band(vehicles: np.ndarray, angles: np.ndarray, xh: np.ndarray, cmd: np.ndarray,
                step: float) -> None:  # fmt: skip
    """The deck matching's band centres ``cmd`` (roll, pitch) of the ``vehicles``, each
    moved at most ``step`` toward its deck's ``angles`` (about North and East, rad) in its
    heading frame (at most MATCH_TILT); a band not yet started (NaN) starts from the
    vehicle's own attitude."""
    for i in range(vehicles.size):
        k = vehicles[i]
        gn, ge = math.tan(angles[i, 0]), math.tan(angles[i, 1])
        c, s = math.cos(xh[k, 8]), math.sin(xh[k, 8])
        gx, gy = c * gn + s * ge, -s * gn + c * ge  # the slopes in the heading frame
        if math.isnan(cmd[k, 0]):
            cmd[k, 0], cmd[k, 1] = xh[k, 6], xh[k, 7]
        for j in range(2):
            goal = -math.atan(gy) if j == 0 else math.atan(gx)
            goal = min(max(goal, -MATCH_TILT), MATCH_TILT)
            cmd[k, j] += min(max(goal - cmd[k, j], -step), step)


@njit(cache=True)
def _limited_reference(
    pos: np.ndarray, vel: np.ndarray, goal: np.ndarray, vmax: float, amax: float, dt: float
) -> None:
    """:func:`limited_reference`, compiled: the same operations in the same order per vehicle
    (a NumPy form of it cost about 27 us a call at 100 vehicles, two calls a control step)."""
    n, dims = pos.shape
    e = np.empty(dims)
    dv = np.empty(dims)
    for i in range(n):
        limit_row(pos[i], vel[i], goal[i], vmax, amax, dt, e, dv)


def _spiral(spacing: float, n: int = 24) -> np.ndarray:
    """Offsets (n, 2) of a square spiral with legs growing by ``spacing``: the coverage
    pattern of the search mode."""
    pts = [(0.0, 0.0)]
    leg, i, px, py = 1, 0, 0.0, 0.0
    dirs = ((1, 0), (0, 1), (-1, 0), (0, -1))
    while len(pts) < n:
        for _ in range(2):
            dx, dy = dirs[i % 4]
            px, py = px + dx * leg * spacing, py + dy * leg * spacing
            pts.append((px, py))
            i += 1
        leg += 1
    return np.array(pts[:n])


class Mission:
    """The autoland mission as a scenario of the batched engine (module docstring).

    The mode logic runs on arrays over the batch (one NumPy expression per rule), and the heave
    estimators of the vehicles in observation are one :class:`~..estimation.heave_bank.HeaveBank`.
    Per vehicle: ``mode``, ``ever_seen`` and ``switches`` (the list of ``(time, mode name)``).

    Parameters
    ----------
    cfg : Config
        Parameter set (the platform's waves and radius, the camera).
    settings : MissionSettings, optional
        Thresholds and geometry; by default the thresholds of ``cfg.mission`` (the
        ``[mission]`` section of a TOML config) and the default geometry.
    """

    name = "mission"
    deck_window = 50  # camera frames averaged for the deck height before the heave filter runs

    def __init__(self, cfg: Config, settings: MissionSettings | None = None) -> None:
        settings = settings or MissionSettings.from_config(cfg)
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
        self.spiral = _spiral(0.8 * self.search_height * math.tan(math.radians(30.0)))
        self.estimator: Any = None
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
        self.bind(None, 0)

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

    def bind(self, estimator: Any, n: int, sensors: Any = None) -> None:
        """Attach the estimator (whose GPS fusion the mission switches) and the sensors the
        mission reads (default the estimator's)."""
        self.estimator = estimator
        self.sensors = getattr(estimator, "sensors", None) if sensors is None else sensors
        self.n = n
        self.mode = np.full(n, SEARCH, dtype=np.int64)
        self.seen = np.zeros(n, dtype=np.int64)
        self.missing = np.zeros(n, dtype=np.int64)
        self.waypoint = np.zeros(n, dtype=np.int64)
        self.ever_seen = np.zeros(n, dtype=bool)
        self.forced = np.zeros(n, dtype=bool)  # landed after max_observation, unconverged
        self.t_observe = np.zeros(n)
        # deck_strategy 'lull': the hold at relative_height, its start, the decision taken
        # (0 none yet, LULL_QUIESCENT, LULL_BEST), its probability and the best seen
        self.committed = np.zeros(n, dtype=bool)
        self.t_hold = np.full(n, np.nan)
        self.lull_kind = np.zeros(n, dtype=np.int64)
        self.lull_p = np.full(n, np.nan)
        self.lull_best = np.zeros(n)
        self.t_commit = np.full(n, np.nan)
        # deck_gate_height: the hold at the gate, from the commit until the deck's tilt clears
        self.cleared = np.zeros(n, dtype=bool)
        self.t_clear = np.full(n, np.nan)
        self.gate_p = np.full(n, np.nan)
        self.gate_forced = np.zeros(n, dtype=bool)
        self.switches: list[list[tuple[float, str]]] = [[(0.0, "search")] for _ in range(n)]
        self.deck_buf = np.zeros((n, self.deck_window))
        self.deck_n = np.zeros(n, dtype=np.int64)
        self.target = np.tile(np.asarray(self.anchor, dtype=float), (n, 1))
        if isinstance(estimator, PerfectWithSensors):
            # perfect knowledge includes the platform's position: its anchor plus its drift
            self.target += np.asarray(self.s.drift, dtype=float)
        self.heave = HeaveBank(n, 0.1, HeaveSettings(measurement_std=self.heave_std))
        # the deck model of the relative descent beside the thesis's filter (deck_strategy)
        self.ar: ArDeckBank | SpectralDeckBank | None = None
        if self.s.heave_model == "ar":
            self.ar = ArDeckBank(n, 0.1, order=40)
        elif self.s.heave_model == "components":
            # its white measurement noise: the barometer's and the camera's; the attitude
            # error is slow, a bias the offset takes (the Section 6-2 filter lumps it in)
            sn = self.cfg.sensors
            white = math.hypot(sn.barometer.noise_std, sn.camera.noise_std)
            self.ar = SpectralDeckBank(n, 0.1, noise_std=max(white, 0.005),
                                       lead=self.s.deck_lead)  # fmt: skip
        # deck_strategy 'deck-state': the deck's roll and pitch from the buoy's telemetry
        self.tilt: DeckAttitudeBank | None = None
        link = getattr(self.sensors, "deck_link", None)
        if self.s.deck_strategy == "deck-state" and link is not None:
            direct = self.s.deck_tilt_forecast == "direct"
            self.tilt = DeckAttitudeBank(n, link.interval, link.noise,
                                         predictor=self.s.deck_tilt_forecast,
                                         heave=link.has_heave,
                                         components_on_demand=direct)  # fmt: skip
        self.lull_level_p = np.full(n, np.nan)  # the tilt's share of lull_p
        self.match_cmd = np.full((n, 2), np.nan)  # the deck matching's band (roll, pitch)
        self._running = np.ones(n, dtype=bool)  # the vehicles not yet ended (vehicles_ended)
        self.heave_valid = np.zeros(n, dtype=bool)
        self.heave_last = np.zeros((n, 3))  # z, z_dot, total offset of the latest frame
        self.heave_taken = np.zeros(n, dtype=np.int64)  # its image's step ('validity')
        self.heave_omega2 = np.ones(n)  # and the filter's squared frequency then
        # the rate- and acceleration-limited position references (NED) and their velocities
        self.ref_h = np.zeros((n, 2))
        self.ref_vh = np.zeros((n, 2))
        self.ref_z = np.zeros((n, 1))
        self.ref_vz = np.zeros((n, 1))
        self.ref_started = False
        self.goal = np.zeros((n, 3))  # where the references are going (NED, m)
        self.prev_pos = np.zeros((n, 3))  # last step's position estimate and NED velocity
        self.prev_vel = np.zeros((n, 3))
        # deck_measurement = 'validity': each recent step's barometer (column 0) and attitude
        # estimate (columns 6..8, as the plant layout), kept for the camera's delay
        self.recent: np.ndarray | None = None
        # the compiled step's inputs and outputs (mission.modes.mission_step)
        st = self.s
        self._settings = np.array([st.observation_height, self.search_height, st.sink_rate,
                                   st.relative_height, st.reset_threshold, self.dt,
                                   st.reference_speed[0], st.reference_accel[0],
                                   st.reference_speed[1], st.reference_accel[1],
                                   st.acquire_frames, st.converged_std, st.lost_frames,
                                   st.align_tolerance, st.max_observation, LULL_HOLD_GAIN,
                                   st.deck_gate_height if self.tilt is not None else 0.0,
                                   GATE_GAIN],
                                  dtype=float)  # fmt: skip
        assert self._settings.size == N_SETTINGS
        self._flags = np.zeros(N_FLAGS, dtype=np.int64)
        self._flags[F_VALIDITY] = st.deck_measurement == "validity"
        self._flags[F_MODEL] = self.ar is not None
        self._flags[F_LULL] = st.landing_rule == "lull"
        self._cols = np.array([R_POS, R_PSI, R_VFF, R_ZMODE], dtype=np.int64)
        self._anchor = np.asarray(self.anchor, dtype=float)
        self._zeros = (np.zeros(n, dtype=bool), np.zeros(n))
        self._no_cov = np.zeros((n, 2, 2))[:, :, :1]  # strided, as an EKF's covariance view
        self._request = np.full(n, STAY, dtype=np.int64)
        self._height = np.zeros(n)
        self._holding = np.zeros(n, dtype=bool)
        self.deck = np.zeros(n)  # the mean of the recent deck measurements (Eq. 6-45)
        self._deck_stale = True
        if estimator is not None and hasattr(estimator, "set_target"):
            estimator.set_target(np.full(n, self.anchor[0]), np.full(n, self.anchor[1]))
            estimator.set_gps(np.ones(n, dtype=bool))

    def _switch(self, which: np.ndarray, mode: int, t: float) -> None:
        idx = np.flatnonzero(which)
        if idx.size == 0:
            return
        self.mode[idx] = mode
        for k in idx:
            self.switches[k].append((t, MODES[mode]))
        if mode == SEARCH:
            self.seen[idx] = 0
            self.heave.stop(which)
            if self.ar is not None:
                self.ar.reset(which)
            if self.tilt is not None:
                self.tilt.reset(which)
            self.heave_valid[idx] = False
            self.deck_n[idx] = 0
            self.deck_buf[idx] = 0.0  # slots beyond deck_n must read zero (the mean below)
            self._deck_stale = True
        if hasattr(self.estimator, "set_gps"):
            self.estimator.set_gps(self.mode == SEARCH)

    def vehicles_ended(self, which: np.ndarray) -> None:
        """The vehicles ``which`` have ended: their deck filters stop (their records of the
        mission are kept as they were)."""
        self._running &= ~which

    def heave_estimate(self, k: int) -> dict[str, float] | None:
        """The latest heave estimate of vehicle ``k`` (None before its filter runs)."""
        if not self.heave_valid[k]:
            return None
        z, z_dot, off = self.heave_last[k]
        return {"z": float(z), "z_dot": float(z_dot), "offset": float(off)}

    def references(self, t: float, xh: np.ndarray, out: np.ndarray) -> np.ndarray:
        s = self.s
        sen = self.sensors
        if s.deck_measurement == "validity":  # this step's barometer and attitude estimate
            if self.recent is None:
                depth = int(getattr(sen, "delays", np.zeros(1, dtype=np.int64)).max()) + 1
                self.recent = np.zeros((depth, self.n, 9))
            row = self.recent[self.step % self.recent.shape[0]]
            row[:, 0] = sen.baro
            row[:, 6:9] = xh[:, 6:9]
        frame = sen.camera_valid_step >= 0
        out[:, R_PSI] = 0.0
        if frame:
            visible = sen.camera[:, CAM_VALID] > 0.5
            self.seen = np.where(visible, self.seen + 1, 0)
            self.missing = np.where(visible, 0, self.missing + 1)
            self.ever_seen |= visible
            if s.deck_measurement == "validity":  # the barometer and attitude of the image
                taken = sen.camera_valid_steps % self.recent.shape[0]
                then = self.recent[taken, np.arange(self.n)]
                r_n = body_to_ned_rows(then, sen.camera)
                deck_meas = then[:, 0] - r_n[:, 2]
            else:
                r_n = body_to_ned_rows(xh, sen.camera)
                deck_meas = sen.baro - r_n[:, 2]  # Eq. 6-45's measurement
            vis = np.flatnonzero(visible)
            self.deck_buf[vis, self.deck_n[vis] % self.deck_window] = deck_meas[vis]
            self.deck_n[vis] += 1
            if self.ar is not None:
                self.ar.frame(self.heave.active & self._running, visible, deck_meas)
            if self.heave.active.any():
                self.heave.frame(visible, deck_meas)
                est = self.heave.estimate()
                run = self.heave.active
                self.heave_valid = run & self.heave.started
                self.heave_last[run, 0] = est["z"][run]
                self.heave_last[run, 1] = est["z_dot"][run]
                self.heave_last[run, 2] = est["offset"][run]
                if s.deck_measurement == "validity":  # the estimate's time and frequency
                    self.heave_taken[run] = sen.camera_valid_steps[run]
                    self.heave_omega2[run] = est["omega"][run]
        link = getattr(sen, "deck_link", None)
        if self.tilt is not None and link is not None and link.fresh:
            # from the start: the telemetry does not need the camera, and its record is kept
            # through a new observation (a return to search resets it, in _switch)
            self.tilt.frame(self._running, link.arrived, link.angles, link.taken_step,
                            link.heave if link.has_heave else None)  # fmt: skip
        if frame or self._deck_stale:  # the measurements' mean changes at a frame or a reset
            n_deck = np.minimum(self.deck_n, self.deck_window)
            self.deck = np.where(n_deck > 0, self.deck_buf.sum(axis=1) / np.maximum(n_deck, 1),
                                 0.0)  # fmt: skip
            self._deck_stale = False
        ar, flags = self.ar, self._flags
        truth = getattr(self.estimator, "deck_truth", None)
        cov = getattr(self.estimator, "covariance", None)
        flags[F_TRUTH] = truth is not None
        flags[F_COV] = cov is not None
        flags[F_STARTED] = self.ref_started
        flags[F_SETTLE] = not self.ref_started or t < s.settle_time
        self.ref_started = True
        zeros = self._zeros
        mission_step(
            t, xh, self.mode, self.seen, self.missing, self.waypoint, self.spiral,
            self._anchor, self.target, self.deck, self.heave_valid, self.heave_last,
            self.step, self.heave_taken, self.heave_omega2,
            zeros[0] if ar is None else ar.ready, zeros[1] if ar is None else ar.z_ahead,
            zeros[1] if ar is None else ar.z_dot_ahead, zeros[1] if truth is None else truth[0],
            zeros[1] if truth is None else truth[1], self.committed, self.cleared,
            self._no_cov if cov is None else cov(), self.heave.converged, self.heave.started,
            self.t_observe, self.forced, self.prev_pos, self.prev_vel, self.ref_h, self.ref_vh,
            self.ref_z, self.ref_vz, self.goal, self._settings, flags, self._cols, out,
            self._request, self._height, self._holding, self._running,
        )  # fmt: skip
        if s.landing_rule == "lull" and frame and self._holding.any():
            self._decide_lull(self._holding, self._height, t)
        if self._settings[S_GATE_H] > 0.0 and frame:
            self._decide_gate(t)
        if self.tilt is not None and s.deck_match_height > 0.0:
            self._match_deck(xh, out)
        request = self._request
        if (request != STAY).any():  # a few steps in a thousand: the switches, in Python
            self._switch(request == TRACKING, TRACKING, t)
            self._switch(request == SEARCH, SEARCH, t)
            aligned = request == OBSERVATION
            if aligned.any():
                self.heave.reset(aligned)
                if self.ar is not None:
                    self.ar.reset(aligned)
                self.heave_valid[aligned] = False
                self.t_observe[aligned] = t
                self._switch(aligned, OBSERVATION, t)
            self._switch(request == LAND_INERTIAL, LAND_INERTIAL, t)
            self._switch(request == LAND_RELATIVE, LAND_RELATIVE, t)
        self.step += 1
        return out

    def _decide_lull(self, holding: np.ndarray, height: np.ndarray, t: float) -> None:
        """The quiescent-period decision for the vehicles ``holding`` (deck_strategy 'lull')."""
        s, bank = self.s, self.ar
        assert isinstance(bank, SpectralDeckBank)
        self.t_hold = np.where(holding & np.isnan(self.t_hold), t, self.t_hold)
        ks = np.flatnonzero(holding & bank.ready)
        if ks.size:  # the probabilities of them all at once (a vehicle at a time took a
            # sixth of a sea-world mission's time)
            t_td = np.maximum(height[ks], 0.0) / s.sink_rate
            p = bank.quiescent_probabilities(ks, t_td - s.lull_window, t_td + s.lull_window,
                                             s.lull_rate_limit, s.lull_accel_limit)  # fmt: skip
            if self.tilt is not None:  # the deck level enough too (deck_strategy 'deck-state')
                level = self.level_probabilities(ks, height[ks])
                self.lull_level_p[ks] = level
                p = p * level
            self.lull_best[ks] = np.where(p > self.lull_best[ks], p, self.lull_best[ks])
            waited = t - self.t_hold[ks]
            quiescent = p >= s.lull_probability
            # no quiescent period came: the best window seen recurs
            recurs = (p >= self.lull_best[ks]) | (waited >= 2 * s.lull_wait)
            best = (waited >= s.lull_wait) & recurs
            go = quiescent | best
            kc = ks[go]
            self.committed[kc] = True
            self.lull_kind[kc] = np.where(quiescent[go], LULL_QUIESCENT, LULL_BEST)
            self.lull_p[kc], self.t_commit[kc] = p[go], t
        # a deck the filter finds no wave component in (a calm sea) never makes it ready:
        # after lull_wait such a vehicle lands without a forecast, recorded as 'unassessed'
        blind = holding & ~bank.ready & (t - self.t_hold >= s.lull_wait)
        self.committed |= blind
        self.lull_kind[blind] = LULL_UNASSESSED
        self.t_commit[blind] = t

    def _decide_gate(self, t: float) -> None:
        """Clear the committed vehicles at the gate whose deck stays under
        ``deck_gate_tilt_deg`` (and, with ``deck_gate_rate_limit``, whose heave rate stays
        under it) over their last descent's touchdown window with ``deck_gate_probability``;
        after ``deck_gate_wait`` with none, the first frame over a bar that falls from
        ``deck_gate_probability`` to 0 over another ``deck_gate_wait`` (recorded as forced);
        never in a frame without the target (a vehicle that lost it goes back up to
        ``relative_height``, in :func:`~.modes.mission_step`, until it sees it again)."""
        s, bank = self.s, self.ar
        assert self.tilt is not None
        # the decision at the gate, not above it: from there the forecast spans the last
        # descent alone (a trial that decided from the commit's height cleared at once)
        near = self._height <= s.deck_gate_height + GATE_BAND
        waiting = (self.mode == LAND_RELATIVE) & self.committed & ~self.cleared & near
        waiting &= self._running  # an ended vehicle's height is no longer kept
        heave = s.deck_gate_rate_limit > 0.0 and isinstance(bank, SpectralDeckBank)
        accel = s.deck_gate_accel_limit if s.deck_gate_accel_limit > 0.0 else math.inf
        # never down from the gate without the target in this frame; the probabilities of
        # them all at once
        ks = np.flatnonzero(waiting & (self.missing <= 0))
        if ks.size == 0:
            return
        h = self._height[ks]
        p = self.level_probabilities(ks, h, s.deck_gate_window, s.deck_gate_tilt_deg)
        if heave:  # the heave rate, with deck_gate_rate_limit
            r = bank.ready[ks]
            if r.any():
                t_td = np.maximum(h[r], 0.0) / s.sink_rate
                p[r] = p[r] * bank.quiescent_probabilities(
                    ks[r], t_td - s.deck_gate_window, t_td + s.deck_gate_window,
                    s.deck_gate_rate_limit, accel)  # fmt: skip
        # after the wait the bar falls from deck_gate_probability to 0 at twice the wait
        # (a bar held at the best seen, as the lull's, is left behind by one early peak)
        late = (t - self.t_commit[ks] - s.deck_gate_wait) / s.deck_gate_wait
        unforced = p >= s.deck_gate_probability
        forced = ~unforced & (late >= 0.0) & (p >= s.deck_gate_probability * (1.0 - late))
        go = unforced | forced
        kc = ks[go]
        self.cleared[kc] = True
        self.t_clear[kc], self.gate_p[kc], self.gate_forced[kc] = t, p[go], forced[go]

    def _match_deck(self, xh: np.ndarray, out: np.ndarray) -> None:
        """The attitude band of the vehicles in relative descent below
        ``deck_match_height``: its centre the deck's roll and pitch in each one's heading
        frame, forecast ``deck_match_lead`` s ahead, its half-width ``deck_match_band_deg``
        (widened off the deck's centre); the others: no band. Inside the band the velocity
        loop holds the position: an override that replaced its commands let a vehicle drift
        0.8 m and tip over the deck's edge in a trial, and an offset on its command was
        cancelled by the loop."""
        tilt = self.tilt
        assert tilt is not None
        # committed or not (a deck that heaves up into the hold is met level with it too),
        # once a packet came (an angle not identified: its last packet's); kept up to
        # MATCH_RELEASE times the height (it goes up and down by a few cm at each frame)
        h = self._height
        low = (h < self.s.deck_match_height) & (tilt.taken >= 0)
        if self._settings[S_GATE_H] > 0.0:  # with a gate, in the last descent alone: a deck
            # heaving up into the hold, matched with the band, drove vehicles 1 m sideways
            low &= self.cleared
        kept = ~np.isnan(self.match_cmd[:, 0]) & (h < MATCH_RELEASE * self.s.deck_match_height)
        last = (self.mode == LAND_RELATIVE) & (low | kept) & self._running
        herr = np.hypot(xh[:, 0] - self.target[:, 0], xh[:, 1] - self.target[:, 1])
        band = math.radians(self.s.deck_match_band_deg) + MATCH_WIDEN * np.maximum(
            herr - MATCH_RADIUS, 0.0)
        band = np.minimum(band, max(MATCH_BAND, math.radians(self.s.deck_match_band_deg)))
        self.match_cmd[~last] = np.nan
        ks = np.flatnonzero(last)
        if ks.size:
            age = np.maximum(self.step - tilt.taken[ks], 0) * self.dt
            angles = tilt.angles_ahead_many(ks, age + self.s.deck_match_lead)
            _match_band(ks, angles, xh, self.match_cmd, MATCH_RATE * self.dt)
        out[:, R_ATT : R_ATT + 2] = np.where(last[:, None], self.match_cmd, 0.0)
        out[:, R_ATT_ON] = np.where(last, band, 0.0)

    def level_probabilities(self, ks: np.ndarray, height: np.ndarray,
                            window: float | None = None, limit_deg: float | None = None
                            ) -> np.ndarray:  # fmt: skip
        """Each of the vehicles ``ks``'s (int array) probability that the deck's roll and
        pitch stay under ``limit_deg`` (default ``tilt_limit_deg``) over its touchdown
        window, the touchdown ``height / sink_rate`` after now ``+- window`` (default
        ``lull_window``), counted from its last telemetry packet
        (:meth:`~..estimation.deck.attitude.DeckAttitudeBank.level_probabilities`)."""
        s = self.s
        assert self.tilt is not None
        window = s.lull_window if window is None else window
        limit = math.radians(s.tilt_limit_deg if limit_deg is None else limit_deg)
        t_td = np.maximum(height, 0.0) / s.sink_rate
        age = np.maximum(self.step - self.tilt.taken[ks], 0) * self.dt
        return self.tilt.level_probabilities(ks, t_td - window + age, t_td + window + age,
                                             limit)  # fmt: skip

    def lull_hold(self, k: int, touchdown: float = math.inf) -> float | None:
        """How long vehicle ``k`` held for its lull (s; None if it never held): until its
        commit, or its ``touchdown`` where that came first."""
        if np.isnan(self.t_hold[k]):
            return None
        end = min(self.t_commit[k], touchdown) if not np.isnan(self.t_commit[k]) else touchdown
        return None if math.isinf(end) else float(end - self.t_hold[k])

    def gate_hold(self, k: int, touchdown: float = math.inf) -> float | None:
        """How long vehicle ``k`` held at the gate (s; None if it never did): from its commit
        until it was cleared, or its ``touchdown`` where that came first."""
        if self._settings[S_GATE_H] <= 0.0 or not self.t_commit[k] <= touchdown:
            return None
        end = min(self.t_clear[k], touchdown) if not np.isnan(self.t_clear[k]) else touchdown
        return None if math.isinf(end) else float(end - self.t_commit[k])

    def window(self, k: int, touchdown: float = math.inf) -> tuple[str, float]:
        """How vehicle ``k``'s final descent was chosen (:data:`LULL_KINDS`) and the window's
        probability: ``none`` (nan) where its ``touchdown`` came before a commit, the deck
        heaving up into the hold (the mission goes on deciding for a vehicle on its feet)."""
        if not self.t_commit[k] <= touchdown:  # never committed, or after the touchdown
            return "none", math.nan
        return LULL_KINDS[int(self.lull_kind[k])], float(self.lull_p[k])

    def summarize(
        self, ts: dict[str, np.ndarray], event: dict[str, Any], vehicle: int = 0
    ) -> dict[str, Any]:
        """Touchdown criteria, mode switch times and the outcome against Section 8-6's limits,
        of ``vehicle``."""
        k = vehicle
        out: dict[str, Any] = dict(event)
        out["mode_switches"] = [{"t_s": t, "mode": m} for t, m in self.switches[k]]
        out["final_mode"] = MODES[int(self.mode[k])]
        out["target_seen"] = bool(self.ever_seen[k])
        out["landing_forced"] = bool(self.forced[k])
        if self.s.landing_rule == "lull":
            td = event.get("touchdown_time_s")
            td = math.inf if td is None or not math.isfinite(td) else float(td)
            kind, p = self.window(k, td)
            out["landing_window"] = kind
            out["lull_probability"] = None if math.isnan(p) else p
            out["lull_hold_s"] = self.lull_hold(k, td)
            if self._settings[S_GATE_H] > 0.0:
                out["gate_hold_s"] = self.gate_hold(k, td)
                out["gate_forced"] = bool(self.gate_forced[k])
                p = float(self.gate_p[k])
                out["gate_probability"] = None if math.isnan(p) else p
        return out
