"""A virtual turn-table: the force/torque logs of an inertia experiment from known truth.

For each run the table turns about one body axis as ``theta = theta_max sin(2 pi f t + theta_0)``
(Eq. 4-16) and the sensor reads (Eq. 4-2..4-4, sign conventions of Eq. 4-3)::

    about z:      T_z = I_zz theta_ddot
    about x, y:   T = I theta_ddot + d W_T sin(theta),    F = W_T sin(theta)

plus, as in the thesis's logs: a constant bias per channel with a slow linear drift, white
noise at the Table 4-1 levels, motion-induced vibration and aeroelastic harmonics (sinusoids
well above the table frequency), quantisation at the sensor resolution (1/32 N mm, 1/160 N),
and a small misalignment that leaks a fraction of the torque into the other horizontal axis.
Static runs record the biases and noise only. Logs are written in the format
:func:`buoyland.inertia.experiment.read_log` reads, with a ``runs.toml``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.files import write_text_atomic

__all__ = ["TurntableSetup", "THESIS_RUNS", "simulate_experiment"]

G0 = 9.80665

#: the test signals of Section 4-4-4: (axis, theta_max deg, f Hz)
THESIS_RUNS = (
    ("z", 45.0, 0.6), ("z", 45.0, 0.5), ("z", 30.0, 0.6),
    ("y", 30.0, 0.6), ("y", 15.0, 0.9),
    ("x", 30.0, 0.6), ("x", 15.0, 0.9),
)  # fmt: skip


@dataclass(frozen=True)
class TurntableSetup:
    """Truth and sensor properties of a virtual experiment.

    Defaults: the vehicle of Appendix A-2 (0.589 kg) with the Table 4-3 experimental inertia and
    d = 0.023 m (Section 4-5-3); a 45 g, 2 mm plate; the Table 4-1 biases (N mm and N) and noise.
    """

    inertia: tuple[float, float, float] = (0.0050, 0.0052, 0.0096)
    d: float = 0.023
    vehicle_mass: float = 0.589
    plate_mass: float = 0.045
    plate_thickness: float = 0.002
    plate_inertia: tuple[float, float, float] = (3.0e-6, 3.0e-6, 6.0e-6)
    bias_torque_nmm: tuple[float, float, float] = (-17.9243, 23.1063, 4.4001)
    bias_force_n: tuple[float, float, float] = (-2.1093, -1.0748, -5.3857)
    drift_torque_nmm_per_s: tuple[float, float, float] = (-2e-4, 6e-4, 6e-4)
    noise_torque_nmm: tuple[float, float, float] = (0.0033, 0.0035, 0.0008)
    noise_force_n: tuple[float, float, float] = (6.0e-5, 2.4e-5, 8.9e-5)
    vibration: tuple[tuple[float, float], ...] = ((23.0, 0.04), (51.0, 0.015))
    misalignment_deg: float = 0.3
    resolution_torque_nmm: float = 1 / 32
    resolution_force_n: float = 1 / 160
    sample_rate_hz: float = 1000.0
    duration_s: float = 10.0
    runs: tuple[tuple[str, float, float], ...] = field(default=THESIS_RUNS)
    static_duration_s: float = 5.0


def _log(path: Path, t: np.ndarray, f: np.ndarray, tq_nmm: np.ndarray) -> None:
    data = np.column_stack([t, f, tq_nmm])
    header = "t_s,Fx_N,Fy_N,Fz_N,Tx_Nmm,Ty_Nmm,Tz_Nmm"
    write_text_atomic(path, writer=lambda tmp: np.savetxt(tmp, data, delimiter=",",
                                                         header=header, comments="",
                                                         fmt="%.6f"))  # fmt: skip


def simulate_experiment(
    out: str | Path, setup: TurntableSetup | None = None, seed: int = 0
) -> Path:
    """Write the logs and ``runs.toml`` of a virtual experiment into ``out``; returns ``out``.

    Runs: one static run at the start and one at the end, every run of ``setup.runs`` with the
    vehicle, and the same runs with the plate alone (about z and y).

    Parameters
    ----------
    out : str or Path
        Folder to write (created).
    setup : TurntableSetup, optional
        Truth and sensor properties.
    seed : int
        Seed of the noise, phases and vibration phases.
    """
    s = setup or TurntableSetup()
    rng = np.random.default_rng(seed)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    specs: list[str] = [
        f"plate_mass = {s.plate_mass}",
        f"plate_thickness = {s.plate_thickness}",
        "",
    ]
    clock = [0.0]  # experiment time, for the bias drift

    def sensor(
        t: np.ndarray, force: np.ndarray, torque_nm: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        tq = torque_nm * 1e3
        tabs = clock[0] + t
        for k in range(3):
            tq[:, k] += s.bias_torque_nmm[k] + s.drift_torque_nmm_per_s[k] * tabs
            tq[:, k] += rng.normal(0.0, s.noise_torque_nmm[k], len(t))
            force[:, k] += s.bias_force_n[k] + rng.normal(0.0, s.noise_force_n[k], len(t))
        tq = np.round(tq / s.resolution_torque_nmm) * s.resolution_torque_nmm
        force = np.round(force / s.resolution_force_n) * s.resolution_force_n
        clock[0] += t[-1] + 30.0  # half a minute between runs
        return force, tq

    def add_run(name: str, axis: str, amp: float, freq: float, vehicle: bool, motion: str) -> None:
        specs.extend([
            "[[run]]", f'file = "{name}"', f'axis = "{axis}"', f"amplitude_deg = {amp}",
            f"frequency_hz = {freq}", f"vehicle = {'true' if vehicle else 'false'}",
            f'motion = "{motion}"', "",
        ])  # fmt: skip

    def static(name: str) -> None:
        t = np.arange(0.0, s.static_duration_s, 1.0 / s.sample_rate_hz)
        f = np.zeros((len(t), 3))
        f[:, 2] = -(s.vehicle_mass + s.plate_mass) * G0
        f, tq = sensor(t, f, np.zeros((len(t), 3)))
        _log(out / name, t, f, tq)
        add_run(name, "z", 0.0, 0.0, True, "static")

    static("static_begin.csv")
    for with_vehicle in (True, False):
        for i, (axis, amp, freq) in enumerate(s.runs):
            if not with_vehicle and axis == "x":
                continue  # the circular plate: I_xx = I_yy (Section 4-4-3)
            k = "xyz".index(axis)
            t = np.arange(0.0, s.duration_s, 1.0 / s.sample_rate_hz)
            th0 = rng.uniform(-math.pi, math.pi)
            w = 2 * math.pi * freq
            th = math.radians(amp) * np.sin(w * t + th0)  # Eq. 4-16
            thdd = -math.radians(amp) * w**2 * np.sin(w * t + th0)  # Eq. 4-18
            inertia = (s.inertia[k] + s.plate_inertia[k]) if with_vehicle else s.plate_inertia[k]
            mass = (s.vehicle_mass + s.plate_mass) if with_vehicle else s.plate_mass
            d = s.d if with_vehicle else s.plate_thickness / 2
            w_t = mass * G0
            torque = np.zeros((len(t), 3))
            force = np.zeros((len(t), 3))
            torque[:, k] = inertia * thdd
            if axis != "z":
                other = 1 - k  # x <-> y
                force[:, other] = w_t * np.sin(th)  # Eq. 4-3: F = W_T sin(theta)
                force[:, 2] = -w_t * np.cos(th)
                torque[:, k] += d * force[:, other]  # Eq. 4-4
                leak = math.sin(math.radians(s.misalignment_deg))
                torque[:, other] += leak * torque[:, k]
            else:
                force[:, 2] = -w_t
            scale = np.abs(torque[:, k]).max()
            for fv, rel in s.vibration:  # motion-induced vibration and aeroelastic modes
                env = 0.5 * (1 + np.abs(np.cos(w * t + th0)))
                torque[:, k] += (
                    rel * scale * env * np.sin(2 * math.pi * fv * t + rng.uniform(0, 2 * math.pi))
                )
            force, tq = sensor(t, force, torque)
            tag = "vehicle" if with_vehicle else "plate"
            name = f"{tag}_{axis}_run{i + 1}.csv"
            _log(out / name, t, force, tq)
            add_run(name, axis, amp, freq, with_vehicle, "moving")
    static("static_end.csv")
    write_text_atomic(out / "runs.toml", "\n".join(specs) + "\n")
    return out
