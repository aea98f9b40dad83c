"""Sensor models (Section 3-9, values of Appendix A-1), batched over vehicles.

* accelerometers, Eq. 3-41..3-45: specific force at the IMU (lever arm D from the centre of
  mass: ``omega x (omega x D) + omega_dot x D``), plus a constant bias and white noise;
* gyroscopes, Eq. 3-46/3-47: body rates plus bias and white noise;
* magnetometer, Eq. 3-48: yaw plus white noise;
* barometric altimeter, Eq. 3-49: height above MSL plus white noise (and an optional bias);
* GPS: NED position with a constant per-vehicle error (metre level) plus white noise;
* camera, Eq. 3-50: the target's position relative to the camera in body axes, only while the
  target is inside the field of view (``fov_x`` about body x, ``fov_y`` about body y, full
  angles), every ``camera_every`` control steps (10 Hz), delivered ``camera_delay`` steps
  later (0.1 s), with optional bias and noise;
* the deck's attitude over the buoy's telemetry link, when declared (:mod:`.deck_link`).

Faults beyond Appendix A-1 (:class:`buoyland.config.SensorFaults`, all off by default): random
walks of the IMU biases, per-vehicle scale-factor errors and misalignments of each triad
(``(I + diag(sf) + [m]x)``), a barometer that reads low near the surface (the rotor downwash's
pressure in ground effect) and in an airflow (a static-pressure error proportional to the
dynamic pressure, as ArduPilot's ``BARO1_WCF_*`` compensation models it), and a heading error
near the deck's steel.

Randomness: every draw is a counter-based normal variate keyed by (seed, vehicle, stream,
step), so each sensor of each vehicle has its own stream and the result does not depend on how
a campaign is split into batches or threads (:func:`normal`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..config import Config
from ..core.streams import normal, normal_at, stream_key
from ..plant.dynamics import specific_force_on
from ..plant.environment import (
    NO_PLANE,
    deck_plane_now,
    density_at,
    ned_velocity_p,
    over_deck_p,
    platform_height_p,
    surface_from,
    wind_ned,
)
from ..plant.layout import (
    P_G0,
    P_GUST,
    P_MASS,
    P_PLAT_E,
    P_PLAT_N,
    P_R,
    P_ROTOR_H,
    P_TURB,
)
from ..plant.rotors import ground_effect_ratio
from .deck_link import DeckLinkSensor

__all__ = [
    "normal",
    "SensorSuite",
    "sensor_row",
    "measure_batch",
    "NS",
    "CAM_VALID",
    "STREAMS",
]

# sensor parameter row
SP_ACC_B, SP_ACC_S, SP_GYR_B, SP_GYR_S, SP_MAG_S, SP_BARO_B, SP_BARO_S = 0, 3, 4, 7, 8, 9, 10
SP_CAM_B, SP_CAM_S, SP_LEVER, SP_FOVX, SP_FOVY, SP_GPS_B, SP_GPS_S = 11, 14, 15, 18, 19, 20, 23
# the faults of SensorFaults: a flag, the bias walks, the step (s), the per-vehicle scale
# factors and misalignments (accelerometers then gyros: 3 + 3 each), the barometer's
# ground-effect and wind coefficients, the magnetometer's disturbance at the deck
SP_FAULTS, SP_ACC_RW, SP_GYR_RW, SP_DT = 24, 25, 26, 27
SP_SF, SP_MIS = 28, 34
SP_BARO_GE, SP_BARO_WIND, SP_MAG_DIST = 40, 41, 42
NS = 43
#: the fault streams: bias walks (6), then the per-vehicle scale factors and misalignments (12)
WALK_STREAM, DRAW_STREAM = 20, 26
DELAY_STREAM = 38  # the drawn camera delay
#: stream numbers of each sensor channel
STREAMS = {"acc": 0, "gyro": 3, "mag": 6, "baro": 7, "cam": 8, "gps": 11}
CAM_VALID = 3  # column of the camera output holding the validity flag


def sensor_row(cfg: Config) -> np.ndarray:
    """The sensor parameter row of ``cfg`` (Appendix A-1 defaults)."""
    s = cfg.sensors
    row = np.zeros(NS)
    row[SP_ACC_B : SP_ACC_B + 3] = s.accelerometer.bias
    row[SP_ACC_S] = s.accelerometer.noise_std
    row[SP_GYR_B : SP_GYR_B + 3] = s.gyroscope.bias
    row[SP_GYR_S] = s.gyroscope.noise_std
    row[SP_MAG_S] = s.magnetometer.noise_std
    row[SP_BARO_B] = s.barometer.bias
    row[SP_BARO_S] = s.barometer.noise_std
    row[SP_CAM_B : SP_CAM_B + 3] = s.camera.bias
    row[SP_CAM_S] = s.camera.noise_std
    row[SP_LEVER : SP_LEVER + 3] = (s.imu_lever_x, s.imu_lever_y, s.imu_lever_z)
    row[SP_FOVX] = math.radians(s.camera_fov_x_deg) / 2
    row[SP_FOVY] = math.radians(s.camera_fov_y_deg) / 2
    row[SP_GPS_S] = s.gps_noise_std
    f = s.faults
    row[SP_ACC_RW] = f.accelerometer_bias_walk
    row[SP_GYR_RW] = f.gyroscope_bias_walk
    row[SP_DT] = 1.0 / cfg.simulation.control_rate_hz
    row[SP_BARO_GE] = f.baro_ground_effect
    row[SP_BARO_WIND] = f.baro_wind_coefficient
    row[SP_MAG_DIST] = f.magnetometer_disturbance
    on = (f.accelerometer_bias_walk, f.gyroscope_bias_walk, f.scale_factor_std,
          f.misalignment_std, f.baro_ground_effect, f.baro_wind_coefficient,
          f.magnetometer_disturbance)  # fmt: skip
    row[SP_FAULTS] = 1.0 if any(v != 0.0 for v in on) else 0.0
    return row


@njit(cache=True)
def _faulty_imu(
    s: np.ndarray, c: np.ndarray, p: np.ndarray, t: float, imu: np.ndarray, walk: np.ndarray,
    seed: int, vid: int, step: int,
) -> None:  # fmt: skip
    """The IMU's scale factors and misalignment (``(I + diag(sf) + [m]x)`` on the specific
    force in ``imu[:3]`` and on the body rates, written to ``imu[3:]``), plus the biases'
    random walks, advanced one step."""
    for k in range(2):
        if k == 0:
            f0, f1, f2 = imu[0], imu[1], imu[2]
        else:
            f0, f1, f2 = s[9], s[10], s[11]
        sf = c[SP_SF + 3 * k : SP_SF + 3 * k + 3]
        m = c[SP_MIS + 3 * k : SP_MIS + 3 * k + 3]
        # (I + [m]x) f = f + m x f
        imu[3 * k] = (1.0 + sf[0]) * f0 + m[1] * f2 - m[2] * f1
        imu[3 * k + 1] = (1.0 + sf[1]) * f1 + m[2] * f0 - m[0] * f2
        imu[3 * k + 2] = (1.0 + sf[2]) * f2 + m[0] * f1 - m[1] * f0
    root_dt = math.sqrt(c[SP_DT])
    for i in range(6):
        sigma = c[SP_ACC_RW] if i < 3 else c[SP_GYR_RW]
        if sigma != 0.0:
            walk[i] += sigma * root_dt * normal(seed, vid, WALK_STREAM + i, step)
        imu[i] += walk[i]


@njit(cache=True)
def _mag_baro_errors(
    s: np.ndarray, c: np.ndarray, p: np.ndarray, t: float, plane: tuple[float, float, float]
) -> tuple[float, float]:
    """The heading error near the deck (rad) and the barometer's error (m): the pressure rise
    of the rotor downwash in ground effect and the airflow's dynamic pressure, both reading
    the height low (:class:`buoyland.config.SensorFaults`). ``plane``: the deck's of time
    ``t`` (:func:`buoyland.plant.environment.deck_plane_now`), or NO_PLANE away from it."""
    h = -s[2]
    surface, over_deck = surface_from(t, s[0], s[1], p, plane)
    above = max(h - surface, 0.0)
    d_mag = c[SP_MAG_DIST] * math.exp(-above / 2.0) if over_deck else 0.0
    d_baro = 0.0
    g = p[P_G0]
    if c[SP_BARO_GE] != 0.0:
        rho = density_at(h, p)
        radius = p[P_R]
        vh2 = p[P_MASS] * g / (8.0 * rho * math.pi * radius * radius)  # (T / 2 rho A), T = mg/4
        ge = ground_effect_ratio(above + p[P_ROTOR_H], radius)
        d_baro -= c[SP_BARO_GE] * (ge - 1.0) * vh2 / (2.0 * g)
    if c[SP_BARO_WIND] != 0.0:
        vn, ve, vd = ned_velocity_p(s)
        wn, we = wind_ned(h, p)
        if p[P_TURB] != 0.0:
            wn, we = wn + p[P_GUST], we + p[P_GUST + 1]
            vd -= p[P_GUST + 2]
        d_baro -= c[SP_BARO_WIND] * ((vn - wn) ** 2 + (ve - we) ** 2 + vd * vd) / (2.0 * g)
    return d_mag, d_baro


#: the sensor streams whose keys :func:`sensor_keys` holds (:data:`STREAMS`, 0..13)
NKEYS = 14


@njit(cache=True)
def sensor_keys(seeds: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """The keys of each vehicle's sensor streams 0..13 (:func:`buoyland.core.streams.stream_key`),
    ``(N, NKEYS)``: hashed once, not at every draw; the draws are those of
    :func:`buoyland.core.streams.normal` to the bit."""
    keys = np.empty((seeds.shape[0], NKEYS), dtype=np.uint64)
    for n in range(seeds.shape[0]):
        for j in range(NKEYS):
            keys[n, j] = stream_key(seeds[n], ids[n], j)
    return keys


@njit(parallel=True, cache=True)
def measure_batch(
    x: np.ndarray,
    u_m: np.ndarray,
    params: np.ndarray,
    sp: np.ndarray,
    seeds: np.ndarray,
    ids: np.ndarray,
    keys: np.ndarray,
    t: float,
    step: int,
    cam_mask: np.ndarray,
    gps_due: bool,
    imu: np.ndarray,
    mag: np.ndarray,
    baro: np.ndarray,
    gps: np.ndarray,
    cam: np.ndarray,
    work: np.ndarray,
    walk: np.ndarray,
    active: np.ndarray,
) -> None:
    """Every sensor of every vehicle where ``active`` at control step ``step`` (time ``t``);
    the others' outputs are left as they are (an ended vehicle costs nothing).

    Writes ``imu`` (N, 6) [A_x, A_y, A_z, p, q, r], ``mag`` (N,) yaw, ``baro`` (N,) height,
    ``gps`` (N, 3) NED position and, for the vehicles where ``cam_mask`` (the camera samples
    this step), ``cam`` (N, 4) [x, y, z, valid]: the target relative to the camera in body
    axes, valid only inside the field of view.
    ``work`` is (N, 6, NX) scratch; ``walk`` (N, 6) the IMU biases' random walks, advanced
    when the faults are on (:func:`_faulty_imu`). ``keys`` (N, NKEYS) are the vehicles'
    sensor streams' keys (:func:`sensor_keys`); the GPS is sampled only where ``gps_due``
    (its own rate), ``gps`` holding the last fix between.
    """
    for n in prange(x.shape[0]):
        if not active[n]:
            continue
        s = x[n]
        c = sp[n]
        seed = seeds[n]
        vid = ids[n]
        key = keys[n]
        base = step * 16
        xd = work[n, 0]
        # over the deck, its plane at t once for the specific force, the faults and the camera
        # (from the angles the plant carried to t)
        near = over_deck_p(s[0], s[1], params[n])
        plane = deck_plane_now(t, params[n]) if near else NO_PLANE
        specific_force_on(s, u_m[n], params[n], t, xd, imu[n, :3], plane)
        # lever arm, Eq. 3-41/3-42: omega x (omega x D) + omega_dot x D
        dx, dy, dz = c[SP_LEVER], c[SP_LEVER + 1], c[SP_LEVER + 2]
        if dx != 0.0 or dy != 0.0 or dz != 0.0:
            p, q, r = s[9], s[10], s[11]
            pd, qd, rd = xd[9], xd[10], xd[11]
            imu[n, 0] += q * (p * dy - q * dx) - r * (r * dx - p * dz) + qd * dz - rd * dy
            imu[n, 1] += r * (q * dz - r * dy) - p * (p * dy - q * dx) + rd * dx - pd * dz
            imu[n, 2] += p * (r * dx - p * dz) - q * (q * dz - r * dy) + pd * dy - qd * dx
        if c[SP_FAULTS] != 0.0:
            _faulty_imu(s, c, params[n], t, imu[n], walk[n], seed, vid, step)
        for i in range(3):  # Eq. 3-44, 3-46
            imu[n, i] += c[SP_ACC_B + i] + c[SP_ACC_S] * normal_at(key[0 + i], base + i)
            rate = s[9 + i] if c[SP_FAULTS] == 0.0 else imu[n, 3 + i]
            imu[n, 3 + i] = rate + c[SP_GYR_B + i] + c[SP_GYR_S] * normal_at(key[3 + i], base + i)
        mag[n] = s[8] + c[SP_MAG_S] * normal_at(key[6], base)  # Eq. 3-48
        baro[n] = -s[2] + c[SP_BARO_B] + c[SP_BARO_S] * normal_at(key[7], base)  # Eq. 3-49
        if c[SP_FAULTS] != 0.0:
            dm, db = _mag_baro_errors(s, c, params[n], t, plane)
            mag[n] += dm
            baro[n] += db
        if gps_due:
            for i in range(3):
                bias = c[SP_GPS_B + i] if c[SP_GPS_B + i] != 0.0 else 0.0
                gps[n, i] = s[i] + bias + c[SP_GPS_S] * normal_at(key[11 + i], base)
        if cam_mask[n]:
            # target: the deck centre; relative position in NED, then body axes (Eq. 3-50)
            pr = params[n]
            rn = pr[P_PLAT_N] - s[0]
            re = pr[P_PLAT_E] - s[1]
            rd_ = -(plane[0] if near else platform_height_p(t, pr)) - s[2]
            cf, sf = math.cos(s[6]), math.sin(s[6])
            ct, st = math.cos(s[7]), math.sin(s[7])
            cp, spsi = math.cos(s[8]), math.sin(s[8])
            bx = cp * ct * rn + spsi * ct * re - st * rd_
            by = (cp * st * sf - spsi * cf) * rn + (spsi * st * sf + cp * cf) * re + ct * sf * rd_
            bz = (cp * st * cf + spsi * sf) * rn + (spsi * st * cf - cp * sf) * re + ct * cf * rd_
            visible = (
                bz > 0.0
                and abs(math.atan2(bx, bz)) <= c[SP_FOVX]
                and abs(math.atan2(by, bz)) <= c[SP_FOVY]
            )
            if visible:
                cam[n, 0] = bx + c[SP_CAM_B] + c[SP_CAM_S] * normal_at(key[8], base)
                cam[n, 1] = by + c[SP_CAM_B + 1] + c[SP_CAM_S] * normal_at(key[9], base)
                cam[n, 2] = bz + c[SP_CAM_B + 2] + c[SP_CAM_S] * normal_at(key[10], base)
                cam[n, CAM_VALID] = 1.0
            else:
                cam[n, CAM_VALID] = 0.0


def _deck_height(params_row: np.ndarray, t: float) -> float:
    return float(platform_height_p(t, params_row))


class SensorSuite:
    """All sensors of a batch, with the camera's rate and delay line.

    Parameters
    ----------
    cfg : Config
        Parameter set (``[sensors]``).
    n : int
        Batch size.
    seeds : array of int
        One seed per vehicle (usually the campaign seed combined with the sample index).
    ids : array of int, optional
        The vehicle's number in the noise key (default: its batch position). A campaign passes
        the sample index, so a sample's noise does not depend on the chunk it runs in.
    """

    def __init__(
        self, cfg: Config, n: int, seeds: np.ndarray, ids: np.ndarray | None = None
    ) -> None:
        dt = 1.0 / cfg.simulation.control_rate_hz
        self.params = np.tile(sensor_row(cfg), (n, 1))
        self.seeds = np.asarray(seeds, dtype=np.int64)
        self.ids = np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, np.int64)
        self.keys = sensor_keys(self.seeds, self.ids)
        #: the GPS fixes (5 Hz) come every ``gps_every`` control steps; ``gps_fresh`` says
        #: whether the last :meth:`measure` took one (``gps`` holds it until the next)
        self.gps_every = max(1, int(round(0.2 / dt)))
        self.gps_fresh = False
        # a constant GPS error per vehicle (metre level), from its own stream
        faults = cfg.sensors.faults
        for k in range(n):
            for i in range(3):
                self.params[k, SP_GPS_B + i] = cfg.sensors.gps_bias_std * normal(
                    int(self.seeds[k]), int(self.ids[k]), 14 + i, 0
                )
            for j in range(6):  # the IMU's scale factors and misalignments, per vehicle
                key = (int(self.seeds[k]), int(self.ids[k]))
                self.params[k, SP_SF + j] = faults.scale_factor_std * normal(
                    *key, DRAW_STREAM + j, 0
                )
                self.params[k, SP_MIS + j] = faults.misalignment_std * normal(
                    *key, DRAW_STREAM + 6 + j, 0
                )
        self.walk = np.zeros((n, 6))  # the IMU biases' random walks
        self.camera_every = max(1, int(round(1.0 / (cfg.sensors.camera.rate_hz * dt))))
        self.camera_delay = int(round(cfg.sensors.camera_delay / dt))
        # each vehicle's delay (steps): fixed, or drawn uniformly up to camera_delay_max
        self.delays = np.full(n, self.camera_delay, dtype=np.int64)
        longest = cfg.sensors.camera_delay_max
        self.drawn_delays = longest > cfg.sensors.camera_delay
        if self.drawn_delays:
            if cfg.sensors.camera_model == "image":
                raise ValueError(
                    "sensors.camera_delay_max: drawn delays need camera_model = 'model' "
                    "(the image camera renders only on the batch's frame steps)"
                )
            for k in range(n):
                z = normal(int(self.seeds[k]), int(self.ids[k]), DELAY_STREAM, 0)
                u = 0.5 * math.erfc(-z / math.sqrt(2.0))
                lo, hi = cfg.sensors.camera_delay, longest
                self.delays[k] = int(round((lo + u * (hi - lo)) / dt))
        depth = int(self.delays.max()) + 1
        self._ring = np.zeros((depth, n, 4))  # drawn delays: the camera samples of each step
        self.camera_valid_steps = np.full(n, -1, dtype=np.int64)  # per vehicle
        self.imu = np.zeros((n, 6))
        self.mag = np.zeros(n)
        self.baro = np.zeros(n)
        self._all = np.ones(n, dtype=bool)  # every vehicle measured (no mask given)
        self._none = np.zeros(n, dtype=bool)  # no camera sample at this step
        self.gps = np.zeros((n, 3))
        self._cam_now = np.zeros((n, 4))
        self._line = np.zeros((max(1, self.camera_delay), n, 4))
        self._line_step = np.full(max(1, self.camera_delay), -1, dtype=np.int64)
        self.camera = np.zeros((n, 4))  # the measurement delivered at this step
        self.camera_valid_step = -1
        #: the buoy's attitude over its telemetry link, when the config declares one
        self.deck_link: DeckLinkSensor | None = None
        if cfg.sensors.deck_link.model == "telemetry":
            self.deck_link = DeckLinkSensor(cfg, n, self.seeds, self.ids)
        self.image_camera = None
        if cfg.sensors.camera_model == "image":
            from ..vision import Detector, Scene, TargetDesign

            target = TargetDesign.near_far()
            self.image_camera = (
                Detector(target=target),
                Scene(target=target, deck_radius=cfg.environment.platform.radius),
            )

    def measure(
        self,
        x: np.ndarray,
        u_m: np.ndarray,
        params: np.ndarray,
        t: float,
        step: int,
        work: np.ndarray,
        active: np.ndarray | None = None,
    ) -> None:
        """Sample every sensor at ``step`` of the vehicles where ``active`` (default: all);
        the camera output is the one due now (delayed).

        ``camera_valid_step`` is the step the frames delivered now were taken at (-1: none
        arrive), ``camera_valid_steps`` the same per vehicle: with drawn delays every
        vehicle's frames arrive on the batch's frame steps, each taken its own delay
        earlier (the camera is sampled on the steps whose frames will be delivered, kept
        ``max delay`` steps)."""
        active = self._all if active is None else active
        self.gps_fresh = step % self.gps_every == 0
        if self.deck_link is not None:
            self.deck_link.measure(params, t, step)
        if self.drawn_delays:
            self._measure_drawn(x, u_m, params, t, step, work, active)
            return
        sample = step % self.camera_every == 0
        self._cam_now[:, CAM_VALID] = 0.0
        measure_batch(x, u_m, params, self.params, self.seeds, self.ids, self.keys, t, step,
                      self._all if sample else self._none, self.gps_fresh,
                      self.imu, self.mag, self.baro, self.gps, self._cam_now, work, self.walk,
                      active)  # fmt: skip
        if sample and self.image_camera is not None:
            self._image_measurements(x, params, t, step)
        self._fixed_delay(step, sample)
        self.camera_valid_steps[:] = self.camera_valid_step

    def _measure_drawn(
        self, x: np.ndarray, u_m: np.ndarray, params: np.ndarray, t: float, step: int,
        work: np.ndarray, active: np.ndarray,
    ) -> None:  # fmt: skip
        self._cam_now[:, CAM_VALID] = 0.0
        # a vehicle's sample of this step is delivered, its delay later, only if that step
        # is a frame step: the camera is measured for those vehicles alone (the noise is
        # counter-based, so the samples taken are the same)
        due = step + self.delays - self.camera_delay
        wanted = (due >= 0) & (due % self.camera_every == 0)
        measure_batch(x, u_m, params, self.params, self.seeds, self.ids, self.keys, t, step,
                      wanted, self.gps_fresh, self.imu, self.mag, self.baro,
                      self.gps, self._cam_now, work, self.walk, active)  # fmt: skip
        depth = self._ring.shape[0]
        self._ring[step % depth] = self._cam_now
        arrive = step >= self.camera_delay and (step - self.camera_delay) % self.camera_every == 0
        if not arrive:
            self.camera[:] = 0.0
            self.camera_valid_step = -1
            self.camera_valid_steps[:] = -1
            return
        taken = step - self.delays
        ok = taken >= 0
        rows = np.arange(self.camera.shape[0])
        self.camera[:] = self._ring[np.maximum(taken, 0) % depth, rows]
        self.camera[~ok] = 0.0
        self.camera_valid_steps[:] = np.where(ok, taken, -1)
        self.camera_valid_step = int(taken[ok].min()) if ok.any() else -1

    def _fixed_delay(self, step: int, sample: bool) -> None:
        if self.camera_delay == 0:
            self.camera[:] = self._cam_now if sample else 0.0
            self.camera_valid_step = step if sample else -1
            return
        slot = step % self.camera_delay
        due_step = self._line_step[slot]
        if due_step >= 0:
            self.camera[:] = self._line[slot]
            self.camera_valid_step = int(due_step)
        else:
            self.camera[:] = 0.0
            self.camera_valid_step = -1
        if sample:
            self._line[slot] = self._cam_now
            self._line_step[slot] = step
        else:
            self._line_step[slot] = -1

    def _image_measurements(self, x: np.ndarray, params: np.ndarray, t: float, step: int) -> None:
        """Image-in-the-loop: render each vehicle's frame from its true pose and detect the
        target in it; the detection replaces the measurement model's output."""
        from ..vision import Scene, render

        det, scene = self.image_camera  # type: ignore[misc]
        for k in range(x.shape[0]):
            s, pr = x[k], params[k]
            height = -s[2] - _deck_height(pr, t)
            if height <= 0.05:
                self._cam_now[k, CAM_VALID] = 0.0
                continue
            att = (float(s[6]), float(s[7]), float(s[8]))
            frame_scene = Scene(
                target=scene.target, deck_radius=scene.deck_radius, seed=int(step) + 7919 * k
            )
            img = render(s[0] - pr[P_PLAT_N], s[1] - pr[P_PLAT_E], height, att, frame_scene)
            d = det.detect(img)
            if d.detected:
                self._cam_now[k, :3] = d.body_m
                self._cam_now[k, CAM_VALID] = 1.0
            else:
                self._cam_now[k, CAM_VALID] = 0.0
