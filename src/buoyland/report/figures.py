"""Figures of one flight, in the manner of Fig. 7-2 (references dashed)."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

if "ipykernel" not in sys.modules:  # files from the CLI; a notebook keeps its inline backend
    matplotlib.use("Agg")
from typing import Any  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.files import save_figure  # noqa: E402

__all__ = [
    "flight_figure",
    "overlay_figure",
    "bode_figure",
    "inertia_fit_figures",
    "inertia_vs_d_figure",
]


def min_span(ax: plt.Axes, span: float) -> None:
    """Widen the y axis of ``ax`` to at least ``span`` about its centre: a state held at a
    constant must read as a flat line, not as 1e-15 noise autoscaled into an oscillation."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def _mode_marks(axes: np.ndarray, switches: list[dict] | None) -> None:
    """A vertical line and the mode's name at each mission mode switch."""
    for m in (switches or [])[1:]:
        for ax in axes.ravel():
            ax.axvline(m["t_s"], color="0.5", lw=0.7, ls="-.")
        axes[0, 0].annotate(m["mode"], (m["t_s"], 1.0), xycoords=("data", "axes fraction"),
                            rotation=90, va="top", ha="right", fontsize=8, color="0.3")  # fmt: skip


def flight_figure(
    ts: dict[str, np.ndarray],
    path: Path | None,
    title: str = "",
    switches: list[dict] | None = None,
) -> Any:
    """Position, velocity, attitude, rates and rotor thrusts against time; references dashed,
    mission mode switches marked; with the estimators in the loop, a panel of the estimation
    errors (estimate minus truth) of position and velocity.

    Parameters
    ----------
    ts : dict
        A time series as produced by :func:`buoyland.simulate` (columns ``t``, ``x``...).
    path : Path or None
        PNG file to write (and the path is returned); None returns the Figure.
    title : str
        Figure title.
    switches : list of dict, optional
        The mission's mode switches (``{"t_s", "mode"}``, as in the summary's figures).
    """
    t = ts["t"]
    estimated = "x_est" in ts and np.any(np.abs(ts["x_est"] - ts["x"]) > 0)
    rows = 4 if estimated else 3
    fig, axes = plt.subplots(rows, 2, figsize=(11, 3 * rows), sharex=True)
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
    if estimated:
        ax = axes[3, 0]
        for name, col in (("x", "C0"), ("y", "C1"), ("z", "C2")):
            ax.plot(t, ts[f"{name}_est"] - ts[name], col, lw=0.8, label=f"{name} error")
        ax.set_ylabel("position estimate - truth (m)")
        ax.legend(loc="best")
        ax = axes[3, 1]
        for name, col in (("u", "C0"), ("v", "C1"), ("w", "C2")):
            ax.plot(t, ts[f"{name}_est"] - ts[name], col, lw=0.8, label=f"{name} error")
        ax.set_ylabel("body velocity estimate - truth (m/s)")
        ax.legend(loc="best")
        for a in axes[3]:
            a.set_xlabel("time (s)")
    spans = (0.2, 0.2, 0.2, 2.0, 2.0, 0.2, 0.05, 0.05)
    for a, span in zip(axes.ravel(), spans, strict=False):
        min_span(a, span)
        a.grid(True, alpha=0.3)
    _mode_marks(axes, switches)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is None:
        return fig
    save_figure(fig, path)
    return path


def overlay_figure(
    runs: dict[str, dict[str, np.ndarray]], path: Path | None, title: str = ""
) -> Any:
    """Several flights on the same axes: controllers of one scenario (Section 7-6, Fig. 7-2),
    or the vehicles of a batch.

    Parameters
    ----------
    runs : dict
        Name -> time series (as from :func:`buoyland.simulate`); the first one's references
        are drawn dashed.
    path : Path or None
        PNG file to write (returned); None returns the Figure (a notebook's).
    title : str
        Figure title.
    """
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    panels = (
        ("x", "North x (m)", 1.0),
        ("y", "East y (m)", 1.0),
        ("altitude", "altitude (m)", 1.0),
        ("vd", "down speed vd (m/s)", 1.0),
        ("theta", "pitch (deg)", 180 / np.pi),
        ("phi", "roll (deg)", 180 / np.pi),
    )
    spans = (0.2, 0.2, 0.2, 0.2, 2.0, 2.0)  # m, m, m, m/s, deg, deg
    for ax, (col, label, k), span in zip(axes.ravel(), panels, spans, strict=True):
        many = len(runs) > 10  # a batch: thin lines, no legend entry each
        for j, (name, ts) in enumerate(runs.items()):
            ax.plot(ts["t"], ts[col] * k, color=f"C{j % 10}", lw=0.7 if many else 1.3,
                    alpha=0.6 if many else 1.0, label=None if many else name)  # fmt: skip
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        min_span(ax, span)
    first = next(iter(runs.values()))
    axes[0, 0].plot(first["t"], first["x_ref"], "k--", lw=0.8, label="reference")
    axes[0, 1].plot(first["t"], first["y_ref"], "k--", lw=0.8)
    href = np.where(first["z_mode"] > 0.5, -first["z_ref"], np.nan)
    axes[1, 0].plot(first["t"], href, "k--", lw=0.8)
    vcmd = np.where(first["z_mode"] < 0.5, first["vd_ff"], np.nan)
    axes[1, 1].plot(first["t"], vcmd, "k--", lw=0.8)
    axes[0, 0].legend(loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is None:
        return fig
    save_figure(fig, path)
    return path


def bode_figure(loops: dict[str, object], path: Path, title: str = "") -> Path:
    """Bode magnitude and phase of loop transfer functions, crossovers marked (Fig. 9-16).

    Parameters
    ----------
    loops : dict
        Label -> python-control LTI loop transfer function.
    path : Path
        PNG file to write.
    title : str
        Figure title.
    """
    import control as ct

    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    omega = np.logspace(-2, 3, 800)
    for j, (label, loop) in enumerate(loops.items()):
        resp = ct.frequency_response(loop, omega)
        mag = 20 * np.log10(np.abs(resp.complex).ravel())
        phase = np.degrees(np.unwrap(np.angle(resp.complex).ravel()))
        if phase[0] > 0:
            phase -= 360.0
        am.semilogx(omega, mag, color=f"C{j}", label=label)
        ap.semilogx(omega, phase, color=f"C{j}")
        _gm, _pm, _sm, _wpc, wgc, _ = ct.stability_margins(loop)
        if np.isfinite(wgc):  # marked on the unwrapped curve (the returned margin wraps)
            am.axvline(wgc, color=f"C{j}", ls=":", lw=0.8)
            ap.plot([wgc], [np.interp(np.log(wgc), np.log(omega), phase)], "o", color=f"C{j}")
    am.axhline(0.0, color="k", lw=0.8)
    ap.axhline(-180.0, color="k", lw=0.8)
    am.set_ylabel("magnitude (dB)")
    ap.set_ylabel("phase (deg)")
    ap.set_xlabel("frequency (rad/s)")
    am.legend(loc="best", fontsize=8)
    for a in (am, ap):
        a.grid(True, which="both", alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)
    return path


def inertia_fit_figures(fits: list[dict], folder: Path, seconds: float = 5.0) -> list[Path]:
    """Raw against fitted torque (and force) for the first moving vehicle run of each axis, in
    the manner of Figs. 4-9..4-11; ``fits`` as in :class:`buoyland.inertia.ExperimentResult`.

    Parameters
    ----------
    fits : list of dict
        Fitted runs.
    folder : Path
        Folder for ``fit_AXIS.png``.
    seconds : float
        Length of the excerpt shown (s).
    """
    written = []
    seen = set()
    for f in fits:
        spec = f["spec"]
        if not spec.vehicle or spec.axis in seen:
            continue
        seen.add(spec.axis)
        t = f["t"]
        sel = t <= t[0] + seconds
        rows = 2 if f["force"] is not None else 1
        fig, axes = plt.subplots(rows, 1, figsize=(9, 3.2 * rows), sharex=True, squeeze=False)
        ax = axes[0, 0]
        ax.plot(t[sel], f["torque"][sel] * 1e3, color="0.6", lw=0.6, label="measured")
        ax.plot(
            t[sel],
            f["torque_fit"](t[sel], spec.frequency_hz) * 1e3,
            "C3",
            lw=1.5,
            label="fitted (Eq. 4-22)",
        )
        ax.set_ylabel(f"T{spec.axis} (N mm)")
        ax.legend(loc="upper right")
        if f["force"] is not None:
            ax = axes[1, 0]
            ax.plot(t[sel], f["force"][sel], color="0.6", lw=0.6, label="measured")
            ax.plot(t[sel], f["force_fit"](t[sel], spec.frequency_hz), "C0", lw=1.5, label="fitted")
            ax.set_ylabel("force (N)")
        axes[-1, 0].set_xlabel("time (s)")
        for a in axes.ravel():
            a.grid(True, alpha=0.3)
        fig.suptitle(
            f"{spec.axis}-axis run {spec.file}: "
            f"{spec.amplitude_deg:g} deg, {spec.frequency_hz:g} Hz"
        )
        fig.tight_layout()
        path = folder / f"fit_{spec.axis}.png"
        save_figure(fig, path)
        written.append(path)
    return written


def inertia_vs_d_figure(table: dict[str, dict[str, list[float]]], path: Path) -> Path:
    """Table 4-2 as a figure: the x and y inertia of each run against the trial d.

    Parameters
    ----------
    table : dict
        Axis -> {d (str, m) -> inertia per run}.
    path : Path
        PNG file to write.
    """
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for j, (axis, rows) in enumerate(table.items()):
        d = np.array([float(k) for k in rows]) * 1e3
        vals = np.array(list(rows.values()))
        for r in range(vals.shape[1]):
            ax.plot(
                d,
                vals[:, r],
                color=f"C{j}",
                ls=("-", "--", ":")[r % 3],
                marker="o",
                ms=3,
                label=f"I_{axis}{axis}, run {r + 1}",
            )
    ax.set_xlabel("trial d (mm)")
    ax.set_ylabel("estimated inertia (kg m^2)")
    ax.set_title("Table 4-2: the runs agree at the right d")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path)
    return path


def heave_figures(t: np.ndarray, z: np.ndarray, result: dict, folder: Path) -> list[Path]:
    """Figures like Figs. 6-1..6-4: record and spectrum, measured against estimated height,
    period estimate with its bounds, innovations with their predicted standard deviation.

    Parameters
    ----------
    t, z : arrays
        The measured record.
    result : dict
        As from :func:`buoyland.field.heave_records.estimate_record`.
    folder : Path
        Output folder.
    """
    h = result["history"]
    spec = result["spectrum"]
    st = result["settings"]
    out = []
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5))
    sel = t <= t[0] + 60
    a1.plot(t[sel], z[sel], lw=0.8)
    a1.set_xlabel("time (s)")
    a1.set_ylabel("platform height (m)")
    a1.set_title("60-second sample of the record")
    keep = spec.frequency <= 1.0
    a2.plot(spec.frequency[keep], spec.amplitude[keep])
    a2.axvline(
        result["spectral_peak_hz"],
        color="C3",
        ls=":",
        label=f"peak {result['spectral_peak_hz']:.4f} Hz",
    )
    a2.set_xlabel("frequency (Hz)")
    a2.set_ylabel("amplitude (m)")
    a2.legend()
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    out.append(folder / "spectrum.png")
    save_figure(fig, out[-1])

    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    axes[0].plot(t, z, color="0.6", lw=0.6, label="measured")
    axes[0].plot(h["t"], h["z"] + h["offset"], "C3", lw=1.2, label="estimated")
    axes[0].set_ylabel("height (m)")
    axes[0].legend(loc="upper right")
    axes[1].plot(h["t"], h["period"], "C0", label="estimated period")
    axes[1].fill_between(
        h["t"], h["period"] - h["period_std"], h["period"] + h["period_std"], color="C0",
        alpha=0.2, label="+-1 sigma",
    )  # fmt: skip
    axes[1].axhline(st.min_period, color="C3", lw=0.8,
                    label=f"expected periods {st.min_period:g}..{st.max_period:g} s")  # fmt: skip
    axes[1].axhline(st.max_period, color="C3", lw=0.8)
    axes[1].set_ylabel("period (s)")
    conv = result["converged_at_s"]
    if conv is not None:
        axes[1].axvline(conv, color="k", ls=":", label="converged")
    axes[1].legend(loc="upper right")
    sd = np.sqrt(h["s"])
    axes[2].plot(h["t"], h["innovation"], lw=0.6, label="innovation")
    axes[2].plot(h["t"], sd, "C3", lw=0.8, label="+-1 sigma, predicted (sqrt S)")
    axes[2].plot(h["t"], -sd, "C3", lw=0.8)
    axes[2].legend(loc="upper right")
    stats = result["innovation_statistics"]
    axes[2].set_title(f"innovations: mean {stats['mean'][0]:.2e} m, std {stats['std'][0]:.4f} m")
    axes[2].set_ylabel("innovation (m)")
    axes[2].set_xlabel("time (s)")
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    out.append(folder / "heave_estimate.png")
    save_figure(fig, out[-1])
    return out


def landing_figure(
    ts: dict[str, np.ndarray], touchdown_time: float, path: Path, seconds: float = 15.0
) -> Path:
    """The last seconds before touchdown (Figs. 8-3, 8-16): vehicle and deck heights, and the
    relative sink rate commanded (the sink rate plus the platform rate, Eq. 7-107) and actual.

    Parameters
    ----------
    ts : dict
        Time series of a mission run.
    touchdown_time : float
        Touchdown instant (s).
    path : Path
        PNG file to write.
    seconds : float
        Length of the window before touchdown (s).
    """
    t = ts["t"]
    sel = t >= touchdown_time - seconds
    h = ts["altitude"]
    deck = ts["platform_height"]
    rel_sink = -np.gradient(h - deck, t)
    plat_rate = np.gradient(deck, t)
    commanded_rel = ts["vd_ff"] + plat_rate  # inertial down-speed command minus the deck's
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    a1.plot(t[sel], h[sel], "C0", label="vehicle (centre of mass)")
    a1.plot(t[sel], deck[sel], "k", label="platform deck")
    a1.axvline(touchdown_time, color="C3", ls=":", label="touchdown")
    a1.set_ylabel("height above MSL (m)")
    a1.legend(loc="best")
    land = sel & (ts["z_mode"] < 0.5)
    a2.plot(t[sel], rel_sink[sel], "C0", label="relative sink rate")
    a2.plot(t[land], commanded_rel[land], "C1--", label="commanded (relative)")
    a2.axhline(0.5, color="k", lw=0.8, ls=":", label="0.5 m/s: design sink rate (Section 8-3)")
    a2.axvline(touchdown_time, color="C3", ls=":")
    a2.set_ylabel("sink rate relative to the deck (m/s)")
    a2.set_xlabel("time (s)")
    a2.legend(loc="best")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
    return path


def deck_prediction_figure(
    t: np.ndarray,
    z: np.ndarray,
    rolling: dict[str, Any],
    ahead: float,
    final: Any,
    windows: list[tuple[float, float]],
    path: Path,
) -> Path:
    """``heave predict``'s figure: the record's last two minutes with the predictions made
    ``ahead`` s earlier and their 95 % bands (top), and the forecast from the record's end,
    height and rate with their bands and the quiescent windows shaded (bottom).

    Parameters
    ----------
    t, z : arrays
        The record (s, m).
    rolling : dict
        :func:`buoyland.estimation.deck.predict.rolling_forecasts` or
        :func:`buoyland.estimation.deck.kalman.record_forecasts` (``index`` into ``t``).
    ahead : float
        Its prediction lead (s).
    final : DeckForecast
        The forecast from the end of the record.
    windows : list of (start, end)
        The quiescent windows of ``final`` (s after the end).
    path : Path
        The PNG to write.
    """
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 7))
    tk = t[rolling["index"]] + ahead
    a1.plot(t, z, lw=0.6, color="0.5", label="record")
    a1.plot(tk, rolling["z"], lw=0.9, color="C0", label=f"predicted {ahead:g} s earlier")
    band = 1.96 * rolling["z_std"]
    a1.fill_between(tk, rolling["z"] - band, rolling["z"] + band, color="C0", alpha=0.2, lw=0,
                    label="95 % band")  # fmt: skip
    a1.set_xlim(max(t[0], t[-1] - 120.0), t[-1])  # the last two minutes
    a1.set_xlabel("time (s)")
    a1.set_ylabel("deck height (m)")
    a1.legend(loc="upper right", fontsize=8)
    tf = t[-1] + final.t
    a2.plot(tf, final.z, color="C0", label="height (m)")
    a2.fill_between(tf, final.z - 1.96 * final.z_std, final.z + 1.96 * final.z_std,
                    color="C0", alpha=0.2, lw=0)  # fmt: skip
    a2.plot(tf, final.z_dot, color="C1", label="rate (m/s)")
    band = 1.96 * final.z_dot_std
    a2.fill_between(tf, final.z_dot - band, final.z_dot + band, color="C1", alpha=0.2, lw=0)
    for k, (s0, s1) in enumerate(windows):
        a2.axvspan(t[-1] + s0, t[-1] + s1, color="C2", alpha=0.2,
                   label="quiescent" if k == 0 else None)  # fmt: skip
    a2.axhline(0.0, color="0.7", lw=0.5)
    a2.set_xlabel("time (s)")
    a2.set_title("forecast from the end of the record")
    a2.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return path
