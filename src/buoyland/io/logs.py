"""One field of a flight log as a time series: ULog, DataFlash, MAVLink telemetry and CSV.

One field of a flight log as a time series: PX4 ULog (pyulog), ArduPilot DataFlash
``.bin`` and MAVLink telemetry ``.tlog`` (pymavlink), and CSV with named columns and units.

The readers return the samples as logged (times in seconds, values in SI units);
:func:`resample_uniform` puts them on a uniform grid and reports what it filled, so that an
irregular log is used rather than refused. pyulog and pymavlink come with the ``logs``
extra (``pip install 'buoyland[logs]'``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv

from ..core.files import InputFileError, check_input_file, read_csv_rows

__all__ = [
    "LogInputError",
    "Series",
    "ResampleReport",
    "TIME_UNITS",
    "LENGTH_UNITS",
    "FORMATS",
    "DEFAULT_FIELDS",
    "log_format",
    "read_series",
    "read_fields",
    "read_trajectory",
    "euler_from_quaternion",
    "Trajectory",
    "ATTITUDE_FIELDS",
    "POSITION_FIELDS",
    "resample_uniform",
]

#: seconds per unit of a time column
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: metres per unit of a length column
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "ft": 0.3048}
FORMATS = ("auto", "csv", "ulog", "dataflash", "tlog")
#: the field read when none is named: the barometric altitude of a logger riding the deck
DEFAULT_FIELDS = {
    "ulog": "vehicle_air_data.baro_alt_meter",
    "dataflash": "BARO.Alt",
    "tlog": "VFR_HUD.alt",
    "csv": "z_m",
}
ULOG_MAGIC = b"ULog\x01\x12\x35"
DATAFLASH_MAGIC = b"\xa3\x95"


class LogInputError(ValueError):
    """A log that cannot be read as asked; the message names the file and the rule."""


@dataclass
class ResampleReport:
    """What :func:`resample_uniform` did: the grid step, the largest deviation of the
    logged steps from it, the gaps (longer than 1.5 steps) it filled by linear
    interpolation, and how many grid samples fell in them."""

    rows: int
    step_s: float
    jitter: float
    resampled: bool
    gaps: int = 0
    longest_gap_s: float = 0.0
    filled: int = 0
    gap_times_s: list[float] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {
            "rows": self.rows, "step_s": self.step_s, "jitter": self.jitter,
            "resampled": self.resampled, "gaps": self.gaps, "longest_gap_s": self.longest_gap_s,
            "filled": self.filled, "gap_times_s": self.gap_times_s[:20],
        }  # fmt: skip

    def describe(self) -> str:
        if not self.resampled:
            return f"uniform steps of {self.step_s:g} s (within 1 %), used as logged"
        text = (
            f"resampled onto a uniform {self.step_s:.4g} s grid (logged steps deviate up to "
            f"{100 * self.jitter:.0f} %), linear interpolation"
        )
        if self.gaps:
            text += (
                f"; {self.gaps} gap(s) filled, longest {self.longest_gap_s:.3g} s, "
                f"{self.filled} samples ({100 * self.filled / max(self.rows, 1):.2f} %)"
            )
        return text


@dataclass
class Series:
    """One logged field: times (s), values, and where they came from."""

    t: np.ndarray
    values: np.ndarray
    source: str
    field: str
    format: str


def log_format(path: Path) -> str:
    """The format of ``path`` from its first bytes (ULog, DataFlash) or its suffix (.tlog),
    else CSV."""
    with path.open("rb") as fh:
        head = fh.read(8)
    if head.startswith(ULOG_MAGIC):
        return "ulog"
    if head.startswith(DATAFLASH_MAGIC):
        return "dataflash"
    if path.suffix.lower() == ".tlog":
        return "tlog"
    return "csv"


def _split(field_name: str, path: Path) -> tuple[str, str]:
    topic, dot, name = field_name.rpartition(".")
    if not dot or not topic or not name:
        raise LogInputError(f"{path}: field {field_name!r}: give it as MESSAGE.FIELD")
    return topic, name


def _need(module: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise LogInputError(
            f"reading this log needs {module.split('.')[0]}: pip install 'buoyland[logs]'"
        ) from None


def _read_ulog(path: Path, names: list[str]) -> list[tuple[np.ndarray, np.ndarray]]:
    """The fields ``topic.field`` (``topic[1].field`` for another instance) of a ULog, read
    in one pass."""
    pyulog = _need("pyulog")
    wanted = []
    for field_name in names:
        topic, name = _split(field_name, path)
        multi = 0
        if topic.endswith("]") and "[" in topic:  # topic[1].field: another instance
            topic, _, idx = topic[:-1].partition("[")
            multi = int(idx)
        wanted.append((topic, multi, name))
    try:
        ulog = pyulog.ULog(str(path), message_name_filter_list=sorted({w[0] for w in wanted}))
    except Exception as exc:  # noqa: BLE001 - pyulog raises many kinds on a damaged file
        raise LogInputError(f"{path}: not a ULog file pyulog can read ({exc})") from None
    out = []
    for topic, multi, name in wanted:
        match = [d for d in ulog.data_list if d.name == topic and d.multi_id == multi]
        if not match:
            everything = pyulog.ULog(str(path))
            topics = sorted({d.name for d in everything.data_list})
            raise LogInputError(
                f"{path}: no topic {topic!r} (instance {multi}) in the log; it has: "
                f"{', '.join(topics)}"
            )
        d = match[0]
        if name not in d.data:
            fields = ", ".join(k for k in d.data if k != "timestamp")
            raise LogInputError(f"{path}: topic {topic} has no field {name!r} ({fields})")
        out.append((d.data["timestamp"] * 1e-6, np.asarray(d.data[name], dtype=float)))
    return out


def _read_mavlink(path: Path, names: list[str], fmt: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """The fields ``MESSAGE.field`` of a DataFlash or telemetry log, read in one pass; times
    from ``TimeUS`` (DataFlash, us since boot) or the telemetry log's own stamps (s)."""
    mavutil = _need("pymavlink.mavutil")
    wanted = [_split(n, path) for n in names]
    types = {w[0] for w in wanted}
    try:
        conn = mavutil.mavlink_connection(str(path), notimestamps=False, dialect="ardupilotmega")
    except Exception as exc:  # noqa: BLE001 - pymavlink raises many kinds on a damaged file
        raise LogInputError(f"{path}: not a {fmt} log pymavlink can read ({exc})") from None
    rows: dict[str, list[tuple[float, dict[str, Any]]]] = {k: [] for k in types}
    seen: set[str] = set()
    while True:
        try:
            msg = conn.recv_match(blocking=False)
        except Exception as exc:  # noqa: BLE001
            raise LogInputError(
                f"{path}: damaged after {len(seen)} kinds of message ({exc})"
            ) from None
        if msg is None:
            break
        kind = msg.get_type()
        seen.add(kind)
        if kind in types:
            d = msg.to_dict()
            stamp = float(msg._timestamp)
            rows[kind].append((d["TimeUS"] * 1e-6 if fmt == "dataflash" and "TimeUS" in d
                               else stamp, d))  # fmt: skip
    out = []
    for msg_type, name in wanted:
        got = rows[msg_type]
        if not got:
            kinds = ", ".join(sorted(seen - {"FMT", "FMTU", "BAD_DATA"})) or "none"
            raise LogInputError(f"{path}: no {msg_type} message in the log; it has: {kinds}")
        if name not in got[0][1]:
            fields = [k for k in got[0][1] if k != "mavpackettype"]
            raise LogInputError(f"{path}: {msg_type} has no field {name!r} ({', '.join(fields)})")
        out.append((np.array([r[0] for r in got]), np.array([float(r[1][name]) for r in got])))
    return out


def read_fields(path: str | Path, names: list[str], fmt: str = "auto") -> list[Series]:
    """Several fields of one log (ULog, DataFlash, telemetry), read in one pass, each with
    its own times.

    Parameters
    ----------
    path : str or Path
        The log.
    names : list of str
        ``MESSAGE.FIELD`` each.
    fmt : str
        ``auto``, ``ulog``, ``dataflash`` or ``tlog``.
    """

    p = Path(path)
    try:
        check_input_file(p)
    except InputFileError as exc:
        raise LogInputError(str(exc)) from None
    kind = log_format(p) if fmt == "auto" else fmt
    if kind == "ulog":
        got = _read_ulog(p, names)
    elif kind in ("dataflash", "tlog"):
        got = _read_mavlink(p, names, kind)
    else:
        raise LogInputError(f"{p}: not a ULog, DataFlash or telemetry log")
    return [Series(t, v, str(p), n, kind) for (t, v), n in zip(got, names, strict=True)]


#: attitude fields by log format: a quaternion (w, x, y, z) body to NED (PX4), or Euler
#: angles in degrees (DataFlash ATT) or radians (MAVLink ATTITUDE)
ATTITUDE_FIELDS = {
    "ulog": ("vehicle_attitude.q[0]", "vehicle_attitude.q[1]", "vehicle_attitude.q[2]",
             "vehicle_attitude.q[3]"),
    "dataflash": ("ATT.Roll", "ATT.Pitch", "ATT.Yaw"),
    "tlog": ("ATTITUDE.roll", "ATTITUDE.pitch", "ATTITUDE.yaw"),
}  # fmt: skip
#: local position fields (m, north-east-down) by log format
POSITION_FIELDS = {
    "ulog": ("vehicle_local_position.x", "vehicle_local_position.y", "vehicle_local_position.z"),
    "dataflash": ("XKF1.PN", "XKF1.PE", "XKF1.PD"),
    "tlog": ("LOCAL_POSITION_NED.x", "LOCAL_POSITION_NED.y", "LOCAL_POSITION_NED.z"),
}


@dataclass
class Trajectory:
    """Attitude (roll, pitch, yaw, rad) and optionally local position (m, NED) against time
    (s, the log's clock), interpolated linearly (angles unwrapped first)."""

    t: np.ndarray
    attitude: np.ndarray
    pos_t: np.ndarray | None = None
    position: np.ndarray | None = None

    def attitude_at(self, t: float) -> tuple[float, float, float] | None:
        """The attitude at ``t``; None outside the logged span; NaN next to a sample the log
        holds as NaN (never guessed across it)."""
        if not self.t[0] <= t <= self.t[-1]:
            return None
        a = [float(np.interp(t, self.t, self.attitude[:, j])) for j in range(3)]
        return (a[0], a[1], (a[2] + math.pi) % (2 * math.pi) - math.pi)

    def position_at(self, t: float) -> tuple[float, float, float] | None:
        """The local position at ``t``; None outside the logged span or without one."""
        pt, pos = self.pos_t, self.position
        if pt is None or pos is None or not pt[0] <= t <= pt[-1]:
            return None
        n, e, d = (float(np.interp(t, pt, pos[:, j])) for j in range(3))
        return n, e, d


def euler_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (ZYX, rad) of unit quaternions ``(..., 4)`` (w, x, y, z) rotating
    body axes to NED: the angles of :func:`buoyland.core.frames.t_nb`."""
    w, x, y, z = (q[..., i] for i in range(4))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


def read_trajectory(path: str | Path, fmt: str = "auto", position: bool = False) -> Trajectory:
    """The vehicle's attitude (and local position) from a flight log, with the fields of
    :data:`ATTITUDE_FIELDS` and :data:`POSITION_FIELDS`."""
    p = Path(path)
    kind = log_format(p) if fmt == "auto" and p.is_file() else fmt
    if kind not in ATTITUDE_FIELDS:
        raise LogInputError(f"{p}: not a ULog, DataFlash or telemetry log (attitude needed)")
    names = list(ATTITUDE_FIELDS[kind]) + (list(POSITION_FIELDS[kind]) if position else [])
    got = read_fields(p, names, kind)
    n_att = len(ATTITUDE_FIELDS[kind])
    t = got[0].t
    cols = np.column_stack([g.values for g in got[:n_att]])
    if kind == "ulog":
        att = euler_from_quaternion(cols)
    else:
        att = np.radians(cols) if kind == "dataflash" else cols
    att = (att + math.pi) % (2 * math.pi) - math.pi  # ArduPilot logs yaw as 0..360 deg
    for j in (0, 2):  # unwrapped over the finite samples: a NaN stretch (a log's dropout)
        ok = np.isfinite(att[:, j])  # poisoned every later sample through np.unwrap
        att[ok, j] = np.unwrap(att[ok, j])
    if np.any(np.diff(t) <= 0):
        raise LogInputError(f"{p}: attitude times do not increase")
    traj = Trajectory(t, att)
    if position:
        traj.pos_t = got[n_att].t
        traj.position = np.column_stack([g.values for g in got[n_att:]])
    return traj


def read_columns(p: Path, t_col: str = "t_s", z_col: str = "z_m") -> tuple[np.ndarray, np.ndarray]:
    """Two numeric columns of a CSV by name: parsed by pyarrow (a million rows in a fraction
    of a second); a file it refuses is read again row by row to name the row and the rule."""
    if t_col == z_col:
        raise LogInputError(f"{p}: the time and height columns are both {t_col!r}")
    try:
        table = pacsv.read_csv(p, convert_options=pacsv.ConvertOptions(
            include_columns=[t_col, z_col], column_types={t_col: pa.float64(), z_col: pa.float64()}
        ))  # fmt: skip
        if table.column(t_col).null_count == 0 and table.column(z_col).null_count == 0:
            return table.column(t_col).to_numpy(), table.column(z_col).to_numpy()
    except (pa.ArrowException, OSError, KeyError, ValueError):
        pass
    try:
        header, rows = read_csv_rows(p)
    except InputFileError as exc:
        raise LogInputError(str(exc)) from None
    for col in (t_col, z_col):
        if col not in header:
            raise LogInputError(
                f"{p}: missing column {col!r} (expected {t_col},{z_col}; got {','.join(header)}"
                "; name others with --time-col and --z-col)"
            )
    it, iz = header.index(t_col), header.index(z_col)
    t = np.empty(len(rows))
    z = np.empty(len(rows))
    for i, row in enumerate(rows):
        try:
            t[i], z[i] = float(row[it]), float(row[iz])
        except (ValueError, IndexError):
            raise LogInputError(f"{p}: row {i + 2}: not a number") from None
    return t, z


def read_series(
    path: str | Path,
    field_name: str | None = None,
    fmt: str = "auto",
    time_col: str = "t_s",
    time_unit: str = "s",
) -> Series:
    """Read one field of a log.

    Parameters
    ----------
    path : str or Path
        The log.
    field_name : str, optional
        ``MESSAGE.FIELD`` for logs (a ULog topic takes ``topic[1].field`` for its second
        instance), the column name for CSV; default :data:`DEFAULT_FIELDS`.
    fmt : str
        One of :data:`FORMATS`; ``auto`` looks at the file's first bytes.
    time_col, time_unit : str
        CSV only: the time column and its unit (:data:`TIME_UNITS`); logs carry their own
        (microseconds since boot, converted to seconds).
    """

    p = Path(path)
    try:
        check_input_file(p)
    except InputFileError as exc:
        raise LogInputError(str(exc)) from None
    if fmt not in FORMATS:
        raise LogInputError(f"format {fmt!r}: must be one of {', '.join(FORMATS)}")
    if time_unit not in TIME_UNITS:
        raise LogInputError(f"time unit {time_unit!r}: must be one of {', '.join(TIME_UNITS)}")
    kind = log_format(p) if fmt == "auto" else fmt
    name = field_name or DEFAULT_FIELDS[kind]
    if kind != "csv":
        return read_fields(p, [name], kind)[0]
    t, v = read_columns(p, time_col, name)
    return Series(np.asarray(t, float) * TIME_UNITS[time_unit], np.asarray(v, float), str(p),
                  name, kind)  # fmt: skip


def resample_uniform(
    t: np.ndarray, z: np.ndarray, max_gap: float = 2.0, name: str = "the record"
) -> tuple[np.ndarray, np.ndarray, ResampleReport]:
    """``(t, z)`` on a uniform grid at the median step, with a report.

    A record whose steps all lie within 1 % of the median is returned as it is. Otherwise
    the grid runs from the first time by the mean of the regular steps (a step longer than
    1.5 median steps is a gap; the median of jittered steps is biased) and each grid time
    takes the
    linear interpolation of its neighbours; a step longer than 1.5 median steps is a gap,
    and a gap longer than ``max_gap`` seconds is refused (a straight line across a quarter of
    a heave period is no measurement).

    Parameters
    ----------
    t, z : arrays
        Increasing times (s) and values.
    max_gap : float
        The longest gap (s) filled.
    name : str
        The record's name for messages.
    """
    dt = np.diff(t)
    step = float(np.median(dt))
    jitter = float(np.abs(dt / step - 1).max()) if dt.size else 0.0
    if jitter <= 0.01:
        return t, z, ResampleReport(len(t), step, jitter, False)
    gap = dt > 1.5 * step
    step = float(dt[~gap].mean())  # the mean of the regular steps: a jittered median is off
    longest = float(dt[gap].max()) if gap.any() else 0.0
    if longest > max_gap:
        i = int(np.flatnonzero(gap & (dt == longest))[0])
        raise LogInputError(
            f"{name}: a gap of {longest:.3g} s after t = {t[i]:.3f} s; gaps up to {max_gap:g} s "
            "are filled (raise the limit or cut the record there)"
        )
    n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    grid = t[0] + step * np.arange(n)
    zu = np.interp(grid, t, z)
    filled = 0
    for i in np.flatnonzero(gap):
        filled += int(np.count_nonzero((grid > t[i] + 0.5 * step) & (grid < t[i + 1] - 0.5 * step)))
    report = ResampleReport(len(t), step, jitter, True, int(gap.sum()), longest, filled,
                            [float(t[i]) for i in np.flatnonzero(gap)])  # fmt: skip
    return grid, zu, report
