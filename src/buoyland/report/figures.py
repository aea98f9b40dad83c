"""Figures of one flight, in the manner of Fig. 7-2 (references dashed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["flight_figure"]


def flight_figure(ts: dict[str, np.ndarray], path: Path, title: str = "") -> Path:
    """Position, velocity, attitude, rates and rotor thrusts against time; references dashed.

    Parameters
    ----------
    ts : dict
        A time series as produced by :func:`buoyland.simulate` (columns ``t``, ``x``...).
    path : Path
        PNG file to write.
    title : str
        Figure title.
    """
    t = ts["t"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    ax = axes[0, 0]
    for name, ref, col in (("x", "x_ref", "C0"), ("y", "y_ref", "C1")):
        ax.plot(t, ts[name], col, label=name)
        ax.plot(t, ts[ref], col + "--", lw=1)
    ax.set_ylabel("position (m, NED)")
    ax.legend(loc="best")
    ax = axes[0, 1]
    ax.plot(t, ts["altitude"], "C2", label="altitude h = -z")
    href = np.where(ts["z_mode"] > 0.5, -ts["z_ref"], np.nan)
    ax.plot(t, href, "C2--", lw=1, label="h reference")
    ax.plot(t, ts["platform_height"], "k:", lw=1, label="platform deck")
    ax.set_ylabel("height above MSL (m)")
    ax.legend(loc="best")
    ax = axes[1, 0]
    for name, col in (("vn", "C0"), ("ve", "C1"), ("vd", "C2")):
        ax.plot(t, ts[name], col, label=name)
    vd_cmd = np.where(ts["z_mode"] < 0.5, ts["vd_ff"], np.nan)
    ax.plot(t, vd_cmd, "C2--", lw=1, label="vd command")
    ax.set_ylabel("NED velocity (m/s)")
    ax.legend(loc="best")
    ax = axes[1, 1]
    for name, col in (("phi", "C0"), ("theta", "C1"), ("psi", "C2")):
        ax.plot(t, np.degrees(ts[name]), col, label=name)
    ax.set_ylabel("attitude (deg)")
    ax.legend(loc="best")
    ax = axes[2, 0]
    for name, col in (("p", "C0"), ("q", "C1"), ("r", "C2")):
        ax.plot(t, np.degrees(ts[name]), col, label=name)
    ax.set_ylabel("body rates (deg/s)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="best")
    ax = axes[2, 1]
    for j in range(4):
        ax.plot(t, ts[f"F{j + 1}"], label=f"F{j + 1}")
    ax.set_ylabel("rotor thrust (N)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="best", ncol=2)
    for a in axes.ravel():
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
