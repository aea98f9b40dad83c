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
    grid: int = 0  # samples on the uniform grid

    def as_dict(self) -> dict[str, Any]:
        return {
            "rows": self.rows, "step_s": self.step_s, "jitter": self.jitter,
            "resampled": self.resampled, "gaps": self.gaps, "longest_gap_s": self.longest_gap_s,
            "filled": self.filled, "grid": self.grid, "gap_times_s": self.gap_times_s[:20],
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
                f"{self.filled} of {self.grid} samples ({100 * self.filled / max(self.grid, 1):.2f}"
                " %)"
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
    #: what the times are: ``TimeUS``, ``time_boot_ms``, ``time_usec`` (the vehicle's),
    #: ``received`` (a telemetry log's receive stamps), ``timestamp`` (ULog), ``column``
    clock: str = "column"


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
        topic, key = _instance(topic, path, "ulog")  # topic[1].field: another instance
        wanted.append((topic, None if key is None else key[0], name))
    try:
        ulog = pyulog.ULog(str(path), message_name_filter_list=sorted({w[0] for w in wanted}))
    except Exception as exc:  # noqa: BLE001 - pyulog raises many kinds on a damaged file
        raise LogInputError(f"{path}: not a ULog file pyulog can read ({exc})") from None
    out = []
    for topic, multi, name in wanted:
        ids = sorted({d.multi_id for d in ulog.data_list if d.name == topic})
        if multi is None and len(ids) > 1:
            raise LogInputError(
                f"{path}: topic {topic} has {len(ids)} instances ({', '.join(map(str, ids))}): "
                f"name one, e.g. {topic}[{ids[0]}].{name}"
            )
        multi = ids[0] if multi is None and ids else multi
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


#: the fields that say which instance of a DataFlash message a row is: a sensor's ``I``,
#: an EKF core's ``C``
DATAFLASH_INSTANCE_FIELDS = ("I", "C")
#: a telemetry message's own clock fields (the vehicle's), preferred over receive times
VEHICLE_CLOCKS = (("time_boot_ms", 1e-3), ("time_usec", 1e-6))


def _instance(topic: str, path: Path, fmt: str) -> tuple[str, tuple[int, ...] | None]:
    """``BARO[1]`` -> ("BARO", (1,)); a tlog's ``VFR_HUD[1,191]`` -> system 1, component 191."""
    if not (topic.endswith("]") and "[" in topic):
        return topic, None
    name, _, inside = topic[:-1].partition("[")
    try:
        key = tuple(int(x) for x in inside.split(","))
    except ValueError:
        key = ()
    most = 2 if fmt == "tlog" else 1
    if not key or len(key) > most or not name:
        what = "[SYSTEM] or [SYSTEM,COMPONENT]" if fmt == "tlog" else "[INSTANCE]"
        raise LogInputError(f"{path}: {topic!r}: an instance is named as MESSAGE{what}")
    return name, key


def _pick(path: Path, fmt: str, msg_type: str, name: str, key: tuple[int, ...] | None,
          got: list[tuple[float, dict[str, Any], tuple[int, int]]]) -> list[int]:
    """The rows of one instance (DataFlash ``I``/``C``; tlog system and component), or a
    refusal when instances would be mixed or the one named is not there."""
    if fmt == "tlog":
        senders = sorted({r[2] for r in got})
        if key is None:
            if len(senders) == 1:
                return list(range(len(got)))
            listing = ", ".join(f"{a},{b}" for a, b in senders)
            raise LogInputError(
                f"{path}: {msg_type} comes from {len(senders)} senders (system,component "
                f"{listing}): name one, e.g. {msg_type}[{senders[0][0]}].{name} or "
                f"{msg_type}[{senders[0][0]},{senders[0][1]}].{name}"
            )
        rows = [i for i, r in enumerate(got) if r[2][: len(key)] == key]
        chosen = sorted({got[i][2] for i in rows})
        if not rows:
            listing = ", ".join(f"{a},{b}" for a, b in senders)
            raise LogInputError(f"{path}: no {msg_type} from system,component "
                                f"{','.join(map(str, key))}; it comes from {listing}")  # fmt: skip
        if len(chosen) > 1:
            raise LogInputError(
                f"{path}: {msg_type} from system {key[0]} comes from components "
                f"{', '.join(str(c[1]) for c in chosen)}: name one, e.g. "
                f"{msg_type}[{key[0]},{chosen[0][1]}].{name}"
            )
        return rows
    field_ = next((f for f in DATAFLASH_INSTANCE_FIELDS if f in got[0][1]), None)
    if field_ is None:
        if key is not None:
            raise LogInputError(f"{path}: {msg_type} has one instance (no field "
                                f"{' or '.join(DATAFLASH_INSTANCE_FIELDS)}): give "
                                f"{msg_type}.{name}")  # fmt: skip
        return list(range(len(got)))
    values = sorted({int(r[1][field_]) for r in got})
    if key is None:
        if len(values) == 1:
            return list(range(len(got)))
        raise LogInputError(
            f"{path}: {msg_type} holds {len(values)} instances ({field_} = "
            f"{', '.join(map(str, values))}): name one, e.g. {msg_type}[{values[0]}].{name}"
        )
    rows = [i for i, r in enumerate(got) if int(r[1][field_]) == key[0]]
    if not rows:
        raise LogInputError(f"{path}: no {msg_type} instance {key[0]} ({field_} = "
                            f"{', '.join(map(str, values))} in the log)")  # fmt: skip
    return rows


def _read_mavlink(
    path: Path, names: list[str], fmt: str
) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """The fields ``MESSAGE.field`` (``MESSAGE[i].field``: one instance) of a DataFlash or
    telemetry log, read in one pass, with the clock each came on: DataFlash ``TimeUS`` (us
    since boot); a telemetry message's own ``time_boot_ms`` or ``time_usec`` when it has one
    (the vehicle's clock), else the log's receive stamps."""
    mavutil = _need("pymavlink.mavutil")
    wanted = []
    for n in names:
        topic, name = _split(n, path)
        wanted.append((*_instance(topic, path, fmt), name))
    types = {w[0] for w in wanted}
    try:
        conn = mavutil.mavlink_connection(str(path), notimestamps=False, dialect="ardupilotmega")
    except Exception as exc:  # noqa: BLE001 - pymavlink raises many kinds on a damaged file
        raise LogInputError(f"{path}: not a {fmt} log pymavlink can read ({exc})") from None
    rows: dict[str, list[tuple[float, dict[str, Any], tuple[int, int]]]] = {k: [] for k in types}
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
            sender = (msg.get_srcSystem(), msg.get_srcComponent()) if fmt == "tlog" else (0, 0)
            rows[kind].append((float(msg._timestamp), d, sender))
    out = []
    for msg_type, key, name in wanted:
        got = rows[msg_type]
        if not got:
            kinds = ", ".join(sorted(seen - {"FMT", "FMTU", "BAD_DATA"})) or "none"
            raise LogInputError(f"{path}: no {msg_type} message in the log; it has: {kinds}")
        if name not in got[0][1]:
            fields = [k for k in got[0][1] if k != "mavpackettype"]
            raise LogInputError(f"{path}: {msg_type} has no field {name!r} ({', '.join(fields)})")
        take = [got[i] for i in _pick(path, fmt, msg_type, name, key, got)]
        if fmt == "dataflash" and "TimeUS" in take[0][1]:
            clock, scale = "TimeUS", 1e-6
        else:
            clock, scale = next(((c, f) for c, f in VEHICLE_CLOCKS if c in take[0][1]),
                                ("received", 1.0))  # fmt: skip
        t = np.array([r[0] if clock == "received" else r[1][clock] * scale for r in take],
                     dtype=float)  # fmt: skip
        out.append((t, np.array([float(r[1][name]) for r in take]), clock))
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
        got = [(t, v, "timestamp") for t, v in _read_ulog(p, names)]
    elif kind in ("dataflash", "tlog"):
        got = _read_mavlink(p, names, kind)
    else:
        raise LogInputError(f"{p}: not a ULog, DataFlash or telemetry log")
    return [Series(t, v, str(p), n, kind, c) for (t, v, c), n in zip(got, names, strict=True)]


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


def _with_instance(name: str, instance: str | None) -> str:
    topic, _, fld = name.rpartition(".")
    return name if instance is None else f"{topic}[{instance}].{fld}"


def read_trajectory(
    path: str | Path, fmt: str = "auto", position: bool = False, instance: str | None = None
) -> Trajectory:
    """The vehicle's attitude (and local position) from a flight log, with the fields of
    :data:`ATTITUDE_FIELDS` and :data:`POSITION_FIELDS`.

    ``instance`` names the one to read where a log holds several: a DataFlash log's EKF core
    (``XKF1[instance]``: ``ATT`` is the primary core's already), a telemetry log's system
    (``"2"``) or system and component (``"1,1"``), a ULog's topic instance."""
    p = Path(path)
    try:
        check_input_file(p)
    except InputFileError as exc:
        raise LogInputError(str(exc)) from None
    kind = log_format(p) if fmt == "auto" else fmt
    if kind not in ATTITUDE_FIELDS:
        raise LogInputError(f"{p}: not a ULog, DataFlash or telemetry log (attitude needed)")
    att_names = list(ATTITUDE_FIELDS[kind])
    pos_names = list(POSITION_FIELDS[kind]) if position else []
    if kind != "dataflash":
        att_names = [_with_instance(n, instance) for n in att_names]
    pos_names = [_with_instance(n, instance) for n in pos_names]
    names = att_names + pos_names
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
        ``MESSAGE.FIELD`` for logs, the column name for CSV; default :data:`DEFAULT_FIELDS`.
        An instance is named in brackets: a ULog ``topic[1].field``, a DataFlash
        ``BARO[1].Alt`` or ``XKF1[0].PN`` (its ``I`` or ``C`` field), a telemetry log's
        ``VFR_HUD[2].alt`` (system 2) or ``VFR_HUD[1,191].alt`` (system, component). A
        message that holds several instances is refused unless one is named.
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


#: the largest share of a record's span that interpolation may fill
MAX_FILLED_SHARE = 0.25
#: the most samples a uniform grid may have (checked before it is made)
MAX_GRID = 20_000_000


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
    a heave period is no measurement), as are gaps that make up more than
    :data:`MAX_FILLED_SHARE` of the span: stamps that come in bursts (a telemetry log's
    receive times) are not sample times, and a record that is mostly straight lines is not a
    record.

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
    span = float(t[-1] - t[0])
    in_gaps = float(dt[gap].sum())
    if in_gaps > MAX_FILLED_SHARE * span:
        median = float(np.median(dt))
        why = (f"the times come in bursts (median step {median:.3g} s, mean "
               f"{span / dt.size:.3g} s): they are receive times, not sample times; read a "
               "message with the vehicle's own clock (time_boot_ms or time_usec)"
               if median < span / dt.size / 3 else "cut the record to its dense part")  # fmt: skip
        raise LogInputError(
            f"{name}: {100 * in_gaps / span:.0f} % of the record's {span:.3g} s lies in "
            f"{int(gap.sum())} gaps (steps over 1.5 x {median:.3g} s); at most "
            f"{100 * MAX_FILLED_SHARE:.0f} % is filled: {why}"
        )
    n = int(math.floor(span / step + 1e-9)) + 1
    if n > MAX_GRID:
        raise LogInputError(f"{name}: {span:.3g} s at {step:.3g} s steps is {n:,} samples; at "
                            f"most {MAX_GRID:,} are made: cut or decimate the record")  # fmt: skip
    grid = t[0] + step * np.arange(n)
    zu = np.interp(grid, t, z)
    filled = 0
    for i in np.flatnonzero(gap):
        filled += int(np.count_nonzero((grid > t[i] + 0.5 * step) & (grid < t[i + 1] - 0.5 * step)))
    report = ResampleReport(len(t), step, jitter, True, int(gap.sum()), longest, filled,
                            [float(t[i]) for i in np.flatnonzero(gap)], n)  # fmt: skip
    return grid, zu, report
