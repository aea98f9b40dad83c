"""Reading a measured heave record and running the heave estimator over it (the
``buoyland heave`` commands)."""

from __future__ import annotations

import contextlib
import csv
from pathlib import Path
from typing import Any

import numpy as np

from .core import innovation_tests
from .heave import HeaveSettings, narrow_band_sea
from .heave_bank import run_record
from .spectrum import amplitude_spectrum, spectral_peak

__all__ = ["HeaveInputError", "read_heave_csv", "estimate_record", "write_example"]


#: the limits a heave record must keep: platform heights (m) and sample steps (s)
MAX_HEAVE_M = 1000.0
MIN_STEP_S, MAX_STEP_S = 1e-3, 10.0
#: the largest record: rows (a million take about 10 s) and file size, checked before reading
MAX_ROWS, MAX_BYTES = 10_000_000, 1 << 30


class HeaveInputError(ValueError):
    """A heave record broke a rule; the message names the file, the row and the problem."""


def _read_columns(p: Path) -> tuple[np.ndarray, np.ndarray]:
    """The ``t_s`` and ``z_m`` columns: parsed by pyarrow (a million rows in a fraction of a
    second); a file it refuses is read again row by row to name the row and the rule."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    try:
        table = pacsv.read_csv(p, convert_options=pacsv.ConvertOptions(
            include_columns=["t_s", "z_m"], column_types={"t_s": pa.float64(), "z_m": pa.float64()}
        ))  # fmt: skip
        if table.column("t_s").null_count == 0 and table.column("z_m").null_count == 0:
            return table.column("t_s").to_numpy(), table.column("z_m").to_numpy()
    except (pa.ArrowException, OSError, KeyError, ValueError):
        pass
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            rows = list(reader)
    except OSError as exc:
        raise HeaveInputError(f"{p}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise HeaveInputError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    for col in ("t_s", "z_m"):
        if col not in header:
            raise HeaveInputError(
                f"{p}: missing column {col!r} (expected t_s,z_m; got {','.join(header)})"
            )
    it, iz = header.index("t_s"), header.index("z_m")
    t = np.empty(len(rows))
    z = np.empty(len(rows))
    for i, row in enumerate(rows):
        try:
            t[i], z[i] = float(row[it]), float(row[iz])
        except (ValueError, IndexError):
            raise HeaveInputError(f"{p}: row {i + 2}: not a number") from None
    return t, z


def read_heave_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a ``t_s,z_m`` record. Time must increase with a uniform step (within 1 %).

    Raises
    ------
    HeaveInputError
        Missing columns, a non-number or NaN, non-increasing or non-uniform time, too short.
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
    t, z = _read_columns(p)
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
            f"{p}: z_m reaches {np.abs(z).max():.3g}: a platform height must stay within "
            f"+-{MAX_HEAVE_M:g} m (is the column in metres?)"
        )
    if np.ptp(z) == 0.0:
        raise HeaveInputError(f"{p}: z_m is constant: there is no heave to estimate")
    step = float(np.median(np.diff(t)))
    if not MIN_STEP_S <= step <= MAX_STEP_S:
        unit = "milliseconds or microseconds" if step > MAX_STEP_S else "an unknown unit"
        raise HeaveInputError(
            f"{p}: t_s has a median step of {step:g}: it must be seconds, with a step of "
            f"{MIN_STEP_S:g}..{MAX_STEP_S:g} s (the column looks like {unit})"
        )
    dt = np.diff(t)
    if np.abs(dt / np.median(dt) - 1).max() > 0.01:
        i = int(np.argmax(np.abs(dt / np.median(dt) - 1)))
        raise HeaveInputError(
            f"{p}: row {i + 3}: the time step is not uniform (resample the record)"
        )
    return t, z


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
