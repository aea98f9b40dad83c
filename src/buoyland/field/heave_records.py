"""Heave records from CSV files and flight logs, and the heave estimator run over them.

Reading a measured heave record and running the heave estimator over it (the
``buoyland heave`` commands).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Atmosphere
from ..estimation.core import innovation_tests
from ..estimation.deck.bank import run_record
from ..estimation.deck.heave import HeaveSettings, narrow_band_sea
from ..estimation.spectrum import amplitude_spectrum, spectral_peak
from ..io.logs import LENGTH_UNITS, LogInputError, log_format, read_series, resample_uniform

__all__ = [
    "HeaveInputError", "HeaveRecord", "read_heave_record", "read_heave_csv",
    "estimate_record", "write_example", "pressure_height", "PRESSURE_UNITS", "PRESSURE_FIELDS",
]  # fmt: skip

#: pascals per unit of a pressure column
PRESSURE_UNITS = {"Pa": 1.0, "hPa": 100.0}
#: logged pressures, by the field's last name, and their unit: MAVLink SCALED_PRESSURE*
#: ``press_abs`` (hPa), DataFlash ``BARO.Press``, ULog ``vehicle_air_data.baro_pressure_pa``
#: (Pa), and ULog ``sensor_baro.pressure``, which older PX4 releases logged in mbar and newer
#: ones in Pa: told apart by size (``auto``: a median under 2000 is hPa)
PRESSURE_FIELDS = {"press_abs": "hPa", "Press": "Pa", "baro_pressure_pa": "Pa",
                   "pressure": "auto"}  # fmt: skip
#: the ISA sea-level pressure (hPa): the default reference of a pressure record's heights
ISA_PRESSURE_HPA = 1013.25


ISA = Atmosphere()


def pressure_height(p_pa: np.ndarray, reference_pa: float, atm: Atmosphere = ISA) -> np.ndarray:
    """The ISA troposphere's height (m) of pressure ``p_pa`` above the level where the
    pressure is ``reference_pa``: T0 / lambda (( p / p_ref) ^ (-lambda R / g0) - 1), the
    pressure form of Eq. 3-51's atmosphere (T0 288.15 K, lambda -0.0065 K/m, R 287.05,
    g0 9.80665): 44 331 m (1 - (p / p_ref)^0.190263)."""
    lam = atm.lapse_rate
    return atm.isa_temperature / lam * ((p_pa / reference_pa) ** (-lam * atm.gas_constant
                                                                  / atm.g0) - 1.0)  # fmt: skip


#: the limits a heave record must keep: platform heights (m) and sample steps (s)
MAX_HEAVE_M = 1000.0
MIN_STEP_S, MAX_STEP_S = 1e-4, 10.0
#: the largest record: rows (a million take about 10 s) and file size, checked before reading
MAX_ROWS, MAX_BYTES = 10_000_000, 1 << 30


class HeaveInputError(ValueError):
    """A heave record broke a rule; the message names the file, the row and the problem."""


@dataclass
class HeaveRecord:
    """A heave record ready for the estimator: uniform times (s) and heights (m, up), with
    where they came from and what resampling did (:class:`~buoyland.io.logs.ResampleReport`)."""

    t: np.ndarray
    z: np.ndarray
    source: str
    field: str
    format: str
    report: Any
    #: how the heights were made when the log held pressures (None: logged as heights)
    heights_from: str | None = None
    #: the clock of the times (:attr:`~buoyland.io.logs.Series.clock`)
    clock: str = "column"


def read_heave_record(
    path: str | Path,
    field: str | None = None,
    fmt: str = "auto",
    time_col: str = "t_s",
    z_col: str = "z_m",
    time_unit: str = "s",
    z_unit: str = "m",
    z_down: bool = False,
    max_gap: float = 2.0,
    reference_hpa: float = ISA_PRESSURE_HPA,
) -> HeaveRecord:
    """Read a platform-height record from a CSV or a flight log and put it on a uniform
    time grid.

    Parameters
    ----------
    path : str or Path
        CSV (``t_s,z_m`` unless named otherwise), PX4 ULog, ArduPilot DataFlash or a MAVLink
        telemetry log.
    field : str, optional
        ``MESSAGE.FIELD`` of a log; default :data:`~buoyland.io.logs.DEFAULT_FIELDS`.
    fmt : str
        ``auto``, ``csv``, ``ulog``, ``dataflash`` or ``tlog``.
    time_col, z_col, time_unit : str
        CSV only: the time and height columns and the time unit (``s``, ``ms``, ``us``,
        ``ns``).
    z_unit : str
        Unit of the heights: ``m``, ``cm``, ``mm`` or ``ft``; or of pressures, ``Pa`` or
        ``hPa``, turned into heights by :func:`pressure_height`. A logged pressure
        (:data:`PRESSURE_FIELDS`) is known for one without it.
    z_down : bool
        The values grow downward (a NED ``z``, a depth); they are negated.
    max_gap : float
        The longest gap (s) filled by interpolation; a longer one is refused.
    reference_hpa : float
        The pressure (hPa) of the heights' zero when the record holds pressures: the ISA
        sea level by default, the local QNH for heights above the sea.

    Raises
    ------
    HeaveInputError
        Missing columns or fields, a non-number or NaN, non-increasing time, a gap longer
        than ``max_gap``, implausible units, too short.
    """
    p = Path(path)
    if p.exists() and not p.is_file():
        raise HeaveInputError(f"{p}: not a regular file")
    with contextlib.suppress(OSError):
        if p.stat().st_size > MAX_BYTES:
            raise HeaveInputError(
                f"{p}: {p.stat().st_size / 2**20:.0f} MiB; records up to {MAX_BYTES >> 20} MiB "
                f"({MAX_ROWS:,} rows) are read: decimate or split the record"
            )
    if z_unit not in LENGTH_UNITS and z_unit not in PRESSURE_UNITS:
        raise HeaveInputError(f"z unit {z_unit!r}: must be one of "
                              f"{', '.join([*LENGTH_UNITS, *PRESSURE_UNITS])}")  # fmt: skip
    if not (math.isfinite(reference_hpa) and 100.0 <= reference_hpa <= 1100.0):
        raise HeaveInputError(f"reference pressure {reference_hpa!r} hPa: must be 100..1100")
    if not (math.isfinite(max_gap) and max_gap > 0):
        raise HeaveInputError(f"max gap {max_gap!r}: must be a finite number > 0 (s)")
    try:
        kind = log_format(p) if fmt == "auto" and p.is_file() else fmt
        name = z_col if kind == "csv" else field
        series = read_series(p, name, kind, time_col=time_col, time_unit=time_unit)
    except LogInputError as exc:
        raise HeaveInputError(str(exc)) from None
    t = series.t
    leaf = series.field.rpartition(".")[2]
    if z_unit == "m" and kind != "csv" and leaf in PRESSURE_FIELDS:
        z_unit = PRESSURE_FIELDS[leaf]
        if z_unit == "auto":
            z_unit = "hPa" if float(np.nanmedian(series.values)) < 2000.0 else "Pa"
    heights_from = None
    if z_unit in PRESSURE_UNITS:
        pa = series.values * PRESSURE_UNITS[z_unit]
        if np.any(pa[np.isfinite(pa)] <= 0):
            raise HeaveInputError(f"{p}: {series.field} holds a pressure <= 0 {z_unit}")
        z = pressure_height(pa, reference_hpa * 100.0) * (-1.0 if z_down else 1.0)
        heights_from = (f"heights from {series.field} ({z_unit}) by the ISA troposphere, zero at "
                        f"{reference_hpa:g} hPa")  # fmt: skip
    else:
        z = series.values * LENGTH_UNITS[z_unit] * (-1.0 if z_down else 1.0)
    if len(t) > MAX_ROWS:
        raise HeaveInputError(
            f"{p}: {len(t):,} rows; at most {MAX_ROWS:,} are read: decimate or split the record"
        )
    bad = ~(np.isfinite(t) & np.isfinite(z))
    if bad.any():
        raise HeaveInputError(f"{p}: row {int(np.argmax(bad)) + 2}: NaN or infinite value")
    back = np.diff(t) <= 0
    if back.any():
        i = int(np.argmax(back)) + 1
        raise HeaveInputError(f"{p}: row {i + 2}: time does not increase ({t[i]} after {t[i - 1]})")
    if len(t) < 64:
        raise HeaveInputError(f"{p}: {len(t)} rows; at least 64 are needed")
    if np.abs(z).max() > MAX_HEAVE_M:
        raise HeaveInputError(
            f"{p}: {series.field} reaches {np.abs(z).max():.3g} m: a platform height must stay "
            f"within +-{MAX_HEAVE_M:g} m (is the unit right? --z-unit)"
        )
    if np.ptp(z) == 0.0:
        raise HeaveInputError(f"{p}: {series.field} is constant: there is no heave to estimate")
    step = float(np.median(np.diff(t)))
    if not MIN_STEP_S <= step <= MAX_STEP_S:
        col = time_col if series.format == "csv" else "time"
        if step > MAX_STEP_S:
            why = ("longer than 10 s: the column looks like milliseconds or microseconds; say "
                   "its unit with --time-unit")  # fmt: skip
        else:
            why = ("shorter than 0.1 ms (faster than 10 kHz): decimate the record, or say the "
                   "column's unit with --time-unit")  # fmt: skip
        raise HeaveInputError(f"{p}: {col} has a median step of {step:.6g} s, {why}")
    try:
        t, z, report = resample_uniform(t, z, max_gap, name=str(p))
    except LogInputError as exc:
        raise HeaveInputError(str(exc)) from None
    return HeaveRecord(t, z, series.source, series.field, series.format, report, heights_from,
                       series.clock)  # fmt: skip


def read_heave_csv(path: str | Path, **options: Any) -> tuple[np.ndarray, np.ndarray]:
    """Times and heights of a ``t_s,z_m`` record, uniform (resampled if need be):
    :func:`read_heave_record` without the report.

    Raises
    ------
    HeaveInputError
        As :func:`read_heave_record`.
    """
    rec = read_heave_record(path, fmt="csv", **options)
    return rec.t, rec.z


def estimate_record(
    t: np.ndarray, z: np.ndarray, settings: HeaveSettings | None = None
) -> dict[str, Any]:
    """Run the heave estimator over a record; returns the time histories and statistics.

    Parameters
    ----------
    t, z : arrays
        Uniformly sampled time (s) and measured platform height (m).
    settings : HeaveSettings, optional
        Estimator tuning.
    """
    dt = float(np.median(np.diff(t)))
    settings = settings or HeaveSettings()
    if (t[-1] - t[0]) < settings.init_window * 1.5:
        raise HeaveInputError(
            f"the record lasts {t[-1] - t[0]:.1f} s; the estimator buffers "
            f"{settings.init_window:g} s first and needs at least {1.5 * settings.init_window:g} s"
        )
    rec = run_record(z, dt, settings)  # compiled; equal to HeaveEstimator.step per sample
    x = rec["x"]
    om = np.maximum(x[:, 2], 1e-12)
    period = 2 * np.pi / np.sqrt(om)
    hist = {
        "z": x[:, 0], "z_dot": x[:, 1], "period": period,
        "period_std": period / (2 * om) * np.sqrt(np.maximum(rec["p_diag"][:, 2], 0.0)),
        "innovation": rec["innovation"], "s": rec["s"], "converged": rec["converged"],
        "offset": x[:, 3] + rec["offset0"], "t": t[rec["start"] :],
    }  # fmt: skip
    settle = hist["t"] >= hist["t"][0] + min(60.0, 0.3 * (hist["t"][-1] - hist["t"][0]))
    stats = innovation_tests(hist["innovation"][settle], hist["s"][settle])
    spec = amplitude_spectrum(z, dt, pad=True)
    return {
        "dt": dt,
        "initial_peak_hz": rec["initial_peak_hz"],
        "spectral_peak_hz": spectral_peak(z, dt, pad=True),
        "spectrum": spec,
        "history": hist,
        "innovation_statistics": stats,
        "final_period_s": float(hist["period"][-1]),
        "converged_at_s": float(hist["t"][np.argmax(hist["converged"])])
        if hist["converged"].any()
        else None,
        "settings": settings,
    }


def write_example(
    path: str | Path,
    peak_period: float = 20.0,
    duration: float = 300.0,
    dt: float = 0.1,
    noise: float = 0.05,
    seed: int = 0,
) -> Path:
    """Write a ``t_s,z_m`` record of the narrow-band sea of Fig. 6-2 with white noise.

    Parameters
    ----------
    path : str or Path
        CSV to write.
    peak_period, duration, dt : float
        Sea peak period, record length and step (s).
    noise : float
        Measurement noise standard deviation (m).
    seed : int
        Noise seed.
    """
    t = np.arange(0.0, duration, dt)
    z = narrow_band_sea(peak_period, t) + np.random.default_rng(seed).normal(0, noise, t.size)
    p = Path(path)
    np.savetxt(p, np.column_stack([t, z]), delimiter=",", header="t_s,z_m", comments="", fmt="%.5f")
    return p
