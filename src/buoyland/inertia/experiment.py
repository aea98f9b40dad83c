"""Processing the turn-table inertia experiment (Sections 4-2-1, 4-4, 4-5).

Inputs: a folder with one CSV per run (columns ``t_s,Fx_N,Fy_N,Fz_N,Tx_Nmm,Ty_Nmm,Tz_Nmm``)
and ``runs.toml`` describing each run::

    plate_mass = 0.045        # kg, top mounting plate (optional)
    plate_thickness = 0.002   # m, h_plate: z_CM = d - h_plate (Section 4-5-3)

    [[run]]
    file = "z_run1.csv"
    axis = "z"               # x, y or z: the body axis about which the table turns
    amplitude_deg = 45.0     # theta_max of Eq. 4-16
    frequency_hz = 0.6       # f
    vehicle = true           # false: the plate alone
    motion = "moving"        # or "static" (sensor biases and noise, Table 4-1)

Processing:

1. Static runs give the biases (means) and noise (standard deviations) of every channel
   (Table 4-1). At least one static run is required.
2. Every channel of a moving run is fitted with ``A sin(2 pi f t + beta) + mu`` at the known
   frequency (Eq. 4-22), by bounded nonlinear least squares (Eq. 4-23/4-24, SciPy
   ``least_squares``, trust-region reflective), started from the linear sin/cos regression.
   The residual holds the vibrations and noise that the fit filters out.
3. z axis, Eq. 4-5: ``I = A_T / (theta_max (2 pi f)^2)``.
4. x and y axes, Eq. 4-4/4-6: ``T = I theta_ddot + d F``. With the table phase taken from the
   measured force (``F = W_T sin(theta)`` is in phase with ``theta``), the torque component in
   phase with the force obeys ``T_par = -I theta_max (2 pi f)^2 + d A_F`` for every run. Runs at
   different (theta_max, f) are solved jointly for I and d by linear least squares: *d is
   estimated directly* (welcome beyond the reference's table look-up). Table 4-2 (I for a set of
   trial d, per run) is produced as well: the right d makes the runs agree.
5. The plate alone (``vehicle = false``) is processed the same way, with its own d taken as
   half its thickness, and its inertia is subtracted (Section 4-4-3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from ..core.files import InputFileError, read_csv_rows, read_toml
from .analytic import InertiaInputError

__all__ = [
    "COLUMNS",
    "RunSpec",
    "SineFit",
    "read_log",
    "read_runs",
    "fit_sine",
    "sensor_statistics",
    "process_experiment",
    "ExperimentResult",
    "MIN_SAMPLES",
]

COLUMNS = ("t_s", "Fx_N", "Fy_N", "Fz_N", "Tx_Nmm", "Ty_Nmm", "Tz_Nmm")
MIN_SAMPLES = 200
AXIS_INDEX = {"x": 0, "y": 1, "z": 2}
# the force component that carries W_T sin(theta) for a rotation about each horizontal axis
FORCE_FOR_AXIS = {"x": "Fy_N", "y": "Fx_N"}


@dataclass(frozen=True)
class RunSpec:
    """One run as described in ``runs.toml``."""

    file: str
    axis: str
    amplitude_deg: float
    frequency_hz: float
    vehicle: bool
    motion: str


@dataclass(frozen=True)
class SineFit:
    """Fitted ``A sin(2 pi f t + beta) + mu`` (Eq. 4-22) and its residual RMS."""

    amplitude: float
    phase: float
    bias: float
    rms_residual: float

    def __call__(self, t: np.ndarray, frequency: float) -> np.ndarray:
        return self.amplitude * np.sin(2 * math.pi * frequency * t + self.phase) + self.bias


def read_log(path: str | Path) -> dict[str, np.ndarray]:
    """Read one run's CSV log. Torques are converted to N m.

    Raises
    ------
    InertiaInputError
        A missing column, a wrong unit in the header, non-numeric or NaN values, too few
        samples or a non-increasing time, naming the file (and the row).
    """
    p = Path(path)
    try:
        header, rows = read_csv_rows(p)
    except InputFileError as exc:
        raise InertiaInputError(str(exc)) from None
    for col in COLUMNS:
        if col not in header:
            base = col.rsplit("_", 1)[0]
            other = [h for h in header if h.rsplit("_", 1)[0] == base]
            if other:
                raise InertiaInputError(
                    f"{p}: column {other[0]!r} has the wrong unit: expected {col!r} "
                    f"(forces in N, torques in N mm, time in s)"
                )
            raise InertiaInputError(f"{p}: missing column {col!r} (expected {','.join(COLUMNS)})")
    idx = [header.index(c) for c in COLUMNS]
    data = np.empty((len(rows), len(COLUMNS)))
    for i, row in enumerate(rows):
        try:
            data[i] = [float(row[j]) for j in idx]
        except (ValueError, IndexError):
            raise InertiaInputError(f"{p}: row {i + 2}: not a number in every column") from None
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise InertiaInputError(f"{p}: row {r + 2}: {COLUMNS[c]} is NaN or infinite")
    if len(data) < MIN_SAMPLES:
        raise InertiaInputError(f"{p}: {len(data)} samples; at least {MIN_SAMPLES} are needed")
    dt = np.diff(data[:, 0])
    if (dt <= 0).any():
        r = int(np.argmax(dt <= 0))
        raise InertiaInputError(f"{p}: row {r + 3}: time does not increase")
    out = {c: data[:, k] for k, c in enumerate(COLUMNS)}
    for c in ("Tx_Nmm", "Ty_Nmm", "Tz_Nmm"):
        out[c[:2] + "_Nm"] = out[c] * 1e-3
    return out


#: the highest oscillation frequency a run may state (Hz); the turn-table tests run at 0.5-3 Hz
MAX_FREQUENCY_HZ = 50.0
RUN_KEYS = {"file", "axis", "amplitude_deg", "frequency_hz", "vehicle", "motion"}


def _typed(r: dict[str, Any], key: str, kind: type, default: Any, where: str) -> Any:
    """``r[key]`` if it is of ``kind`` (TOML's own type: ``vehicle = "false"`` is a string,
    not a boolean), ``default`` if absent (KeyError if there is none)."""
    if key not in r:
        if default is None:
            raise KeyError(key)
        return default
    v = r[key]
    if not isinstance(v, kind) or (kind is not bool and isinstance(v, bool)):
        raise InertiaInputError(
            f"{where}.{key}: must be a TOML {kind.__name__}"
            f"{' (true or false, unquoted)' if kind is bool else ''}, got {v!r}"
        )
    return v


def _number(r: dict[str, Any], key: str, where: str) -> float:
    """A finite number (0 when absent)."""
    v = r.get(key, 0.0)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InertiaInputError(f"{where}.{key}: must be a finite number, got {v!r}")
    return float(v)


def read_runs(folder: str | Path) -> tuple[list[RunSpec], dict[str, float]]:
    """Read ``runs.toml`` of an experiment folder; returns the runs and the plate settings."""
    folder = Path(folder)
    path = folder / "runs.toml"
    if not path.exists():
        raise InertiaInputError(f"{path}: missing (it describes each run; see the docs)")
    try:
        data = read_toml(path)
    except InputFileError as exc:
        raise InertiaInputError(str(exc)) from None
    plate = {"plate_mass": 0.0, "plate_thickness": 0.002}
    for key in list(data):
        if key in plate:
            v = data.pop(key)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v < math.inf:
                raise InertiaInputError(f"{path}: {key}: must be a finite number >= 0")
            plate[key] = float(v)
    unknown = set(data) - {"run"}
    if unknown:
        raise InertiaInputError(f"{path}: unknown key {sorted(unknown)[0]!r}")
    runs = []
    runs_in = data.get("run", [])
    if not isinstance(runs_in, list) or not all(isinstance(r, dict) for r in runs_in):
        raise InertiaInputError(f"{path}: run: must be [[run]] tables")
    for i, r in enumerate(runs_in):
        where = f"{path}: run[{i}]"
        extra = set(r) - RUN_KEYS
        if extra:
            raise InertiaInputError(
                f"{where}: unknown key {sorted(extra)[0]!r} (known: {', '.join(sorted(RUN_KEYS))})"
            )
        try:
            spec = RunSpec(
                file=_typed(r, "file", str, None, where),
                axis=_typed(r, "axis", str, None, where),
                amplitude_deg=_number(r, "amplitude_deg", where),
                frequency_hz=_number(r, "frequency_hz", where),
                vehicle=_typed(r, "vehicle", bool, True, where),
                motion=_typed(r, "motion", str, "moving", where),
            )
        except KeyError as exc:
            raise InertiaInputError(f"{where}: missing {exc.args[0]!r}") from None
        if spec.axis not in AXIS_INDEX:
            raise InertiaInputError(f"{where}.axis: must be x, y or z, got {spec.axis!r}")
        if spec.motion not in ("moving", "static"):
            raise InertiaInputError(f"{where}.motion: must be 'moving' or 'static'")
        if spec.motion == "moving" and not (
            0 < spec.amplitude_deg < 90 and 0 < spec.frequency_hz <= MAX_FREQUENCY_HZ
        ):
            raise InertiaInputError(
                f"{where}: a moving run needs 0 < amplitude_deg < 90 and 0 < frequency_hz <= "
                f"{MAX_FREQUENCY_HZ:g} (a turn-table oscillates at a few hertz)"
            )
        if not (folder / spec.file).exists():
            raise InertiaInputError(f"{where}.file: {folder / spec.file} does not exist")
        runs.append(spec)
    if not runs:
        raise InertiaInputError(f"{path}: no [[run]] tables")
    if not any(r.motion == "static" for r in runs):
        raise InertiaInputError(
            f"{path}: no static run: the sensor biases and noise cannot be estimated (Table 4-1)"
        )
    return runs, plate


def fit_sine(t: np.ndarray, y: np.ndarray, frequency: float) -> SineFit:
    """Fit ``A sin(2 pi f t + beta) + mu`` with known ``f`` (Eq. 4-22..4-24).

    Bounded nonlinear least squares (A >= 0, -pi <= beta <= pi), started from the exact
    linear regression on sin, cos and 1.

    Parameters
    ----------
    t, y : array
        Time (s) and signal.
    frequency : float
        The known frequency (Hz).
    """
    w = 2 * math.pi * frequency
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    (a, b, mu), *_ = np.linalg.lstsq(basis, y, rcond=None)
    a0, beta0 = math.hypot(a, b), math.atan2(b, a)

    def resid(p: np.ndarray) -> np.ndarray:
        return p[0] * np.sin(w * t + p[1]) + p[2] - y

    scale = max(float(np.std(y)), 1e-12)
    sol = least_squares(
        resid,
        x0=[a0, min(max(beta0, -math.pi), math.pi), mu],
        bounds=([0.0, -math.pi, -np.inf], [np.inf, math.pi, np.inf]),
        method="trf",
        x_scale=[scale, 1.0, scale],
    )
    amp, beta, bias = sol.x
    return SineFit(float(amp), float(beta), float(bias), float(np.sqrt(np.mean(sol.fun**2))))


def sensor_statistics(logs: list[dict[str, np.ndarray]]) -> dict[str, dict[str, float]]:
    """Mean (bias) and standard deviation of each channel over static logs (Table 4-1);
    torques in N mm, forces in N."""
    out: dict[str, dict[str, float]] = {}
    for c in COLUMNS[1:]:
        x = np.concatenate([lg[c] for lg in logs])
        out[c] = {"mean": float(x.mean()), "std": float(x.std(ddof=1))}
    return out


@dataclass
class ExperimentResult:
    """Everything the processing found; ``summary()`` is JSON-ready."""

    statistics: dict[str, dict[str, float]]
    runs: list[dict[str, Any]]
    plate_inertia: dict[str, float]
    d_estimate: dict[str, float]
    inertia: dict[str, float]
    inertia_per_run: dict[str, list[float]]
    table_4_2: dict[str, Any]
    z_cm: float | None
    fits: list[dict[str, Any]] = field(default_factory=list, repr=False)

    def summary(self) -> dict[str, Any]:
        return {
            "sensor_statistics": self.statistics,
            "runs": self.runs,
            "plate_inertia_kgm2": self.plate_inertia,
            "d_estimate_m": self.d_estimate,
            "z_cm_m": self.z_cm,
            "inertia_kgm2": self.inertia,
            "inertia_per_run_kgm2": self.inertia_per_run,
            "table_4_2": self.table_4_2,
        }


def _phasor(fit: SineFit) -> complex:
    return fit.amplitude * complex(math.cos(fit.phase), math.sin(fit.phase))


def process_experiment(folder: str | Path, trial_d: np.ndarray | None = None) -> ExperimentResult:
    """Process an experiment folder (module docstring); see :class:`ExperimentResult`.

    Parameters
    ----------
    folder : str or Path
        Folder with ``runs.toml`` and the CSV logs.
    trial_d : array, optional
        Values of d (m) for the Table 4-2 sweep; default 0.019..0.027 m in 1 mm steps.
    """
    folder = Path(folder)
    specs, plate = read_runs(folder)
    logs = {s.file: read_log(folder / s.file) for s in specs}
    stats = sensor_statistics([logs[s.file] for s in specs if s.motion == "static"])
    if trial_d is None:
        trial_d = np.round(np.arange(0.019, 0.0275, 0.001), 4)

    # fit every moving run
    moving = []
    fits = []
    for s in specs:
        if s.motion != "moving":
            continue
        lg = logs[s.file]
        t = lg["t_s"]
        tcol = "T" + s.axis + "_Nm"
        tfit = fit_sine(t, lg[tcol], s.frequency_hz)
        ffit = fit_sine(t, lg[FORCE_FOR_AXIS[s.axis]], s.frequency_hz) if s.axis != "z" else None
        acc = math.radians(s.amplitude_deg) * (2 * math.pi * s.frequency_hz) ** 2  # Eq. 4-18
        row = {
            "file": s.file, "axis": s.axis, "vehicle": s.vehicle,
            "amplitude_deg": s.amplitude_deg, "frequency_hz": s.frequency_hz,
            "accel_amplitude_rad_s2": acc,
            "torque_amplitude_Nm": tfit.amplitude, "torque_rms_residual_Nm": tfit.rms_residual,
        }  # fmt: skip
        if ffit is not None:
            # torque component in phase with the force (the table angle)
            t_par = (_phasor(tfit) * _phasor(ffit).conjugate()).real / ffit.amplitude
            row.update(force_amplitude_N=ffit.amplitude, torque_in_phase_Nm=t_par)
        moving.append(row)
        force = lg[FORCE_FOR_AXIS[s.axis]] if ffit else None
        fits.append(
            {
                "spec": s,
                "t": t,
                "torque": lg[tcol],
                "torque_fit": tfit,
                "force": force,
                "force_fit": ffit,
            }
        )

    def inertia_z(rows: list[dict[str, Any]]) -> list[float]:
        return [r["torque_amplitude_Nm"] / r["accel_amplitude_rad_s2"] for r in rows]  # Eq. 4-5

    def inertia_xy(rows: list[dict[str, Any]], d: float) -> list[float]:
        # Eq. 4-6 on the in-phase components: T_par = -I acc + d A_F
        return [
            (d * r["force_amplitude_N"] - r["torque_in_phase_Nm"]) / r["accel_amplitude_rad_s2"]
            for r in rows
        ]

    def joint(rows: list[dict[str, Any]]) -> tuple[float, float]:
        a = np.array([[-r["accel_amplitude_rad_s2"], r["force_amplitude_N"]] for r in rows])
        y = np.array([r["torque_in_phase_Nm"] for r in rows])
        (i_est, d_est), *_ = np.linalg.lstsq(a, y, rcond=None)
        return float(i_est), float(d_est)

    plate_inertia: dict[str, float] = {}
    for axis in ("x", "y", "z"):
        rows = [r for r in moving if r["axis"] == axis and not r["vehicle"]]
        if not rows:
            continue
        vals = inertia_z(rows) if axis == "z" else inertia_xy(rows, plate["plate_thickness"] / 2)
        plate_inertia[axis] = float(np.mean(vals))
    for a, b in (("x", "y"), ("y", "x")):  # the circular plate: I_xx = I_yy (Section 4-4-3)
        if a not in plate_inertia and b in plate_inertia:
            plate_inertia[a] = plate_inertia[b]

    inertia, per_run, d_est, table = {}, {}, {}, {}
    for axis in ("x", "y", "z"):
        rows = [r for r in moving if r["axis"] == axis and r["vehicle"]]
        if not rows:
            continue
        plate_i = plate_inertia.get(axis, 0.0)
        if axis == "z":
            vals = inertia_z(rows)
        else:
            if len({(r["amplitude_deg"], r["frequency_hz"]) for r in rows}) >= 2:
                _, d_est[axis] = joint(rows)
            else:
                d_est[axis] = math.nan
            d_use = d_est[axis]
            vals = inertia_xy(rows, d_use) if math.isfinite(d_use) else [math.nan] * len(rows)
            table[axis] = {
                f"{d:.4f}": [v - plate_i for v in inertia_xy(rows, float(d))] for d in trial_d
            }
        per_run[axis] = [v - plate_i for v in vals]
        inertia[axis] = float(np.mean(per_run[axis]))
        for r, v in zip(rows, per_run[axis], strict=True):
            r["inertia_kgm2"] = v
    ds = [v for v in d_est.values() if math.isfinite(v)]
    z_cm = float(np.mean(ds)) - plate["plate_thickness"] if ds else None
    return ExperimentResult(
        statistics=stats,
        runs=moving,
        plate_inertia=plate_inertia,
        d_estimate=d_est,
        inertia=inertia,
        inertia_per_run=per_run,
        table_4_2=table,
        z_cm=z_cm,
        fits=fits,
    )
