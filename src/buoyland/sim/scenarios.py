"""Fixed scenarios: initial conditions, references and the figures that judge the flight.

Scenarios: initial conditions, the reference the vehicle follows, and the figures that
judge the flight.

``preliminary`` (Section 7-6, Fig. 7-2): start in hover with a horizontal offset, regulate x
and y to zero while climbing to a reference altitude, hover, then descend at a constant rate
(vertical velocity mode, Eq. 7-104).

``descent`` (Section 8-5-1): hover, then a long descent at the design sink rate 0.5 m/s onto
the deck, so that a steady sink-rate error and the touchdown criteria can be read.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import Config
from ..control.base import R_POS, R_PSI, R_VFF, R_ZMODE
from ..plant.params import hover_state

__all__ = ["Preliminary", "Descent", "SCENARIOS", "get_scenario"]


@dataclass(frozen=True)
class Preliminary:
    """The preliminary controller test of Section 7-6.

    Parameters
    ----------
    start_north, start_east : float
        Initial horizontal offset from the set-point (m).
    start_altitude : float
        Initial altitude above MSL (m); the vehicle starts at rest with rotors at hover.
    altitude_ref : float
        Reference altitude (m) to climb to and hold.
    hover_until : float
        Time (s) at which the constant-rate descent starts.
    sink_rate : float
        Commanded descent rate (m/s, positive down).
    t_end : float
        End of the run (s).
    settle : float
        Time (s) allowed after each change of reference before figures are read.
    name : str
        Scenario name, as used by the command line.
    """

    start_north: float = 2.0
    start_east: float = -1.5
    start_altitude: float = 5.0
    altitude_ref: float = 10.0
    hover_until: float = 25.0
    sink_rate: float = 0.5
    t_end: float = 40.0
    settle: float = 10.0
    name: str = "preliminary"

    def initial_states(self, cfg: Config, n: int) -> np.ndarray:
        x = hover_state(cfg, self.start_north, self.start_east, self.start_altitude)
        return np.tile(x, (n, 1))

    def references(self, t: float, xh: np.ndarray, out: np.ndarray) -> np.ndarray:
        out[:, R_POS : R_POS + 3] = (0.0, 0.0, -self.altitude_ref)
        out[:, R_PSI] = 0.0
        if t < self.hover_until:
            out[:, R_VFF : R_VFF + 3] = 0.0
            out[:, R_ZMODE] = 1.0
        else:
            out[:, R_VFF : R_VFF + 3] = (0.0, 0.0, self.sink_rate)
            out[:, R_ZMODE] = 0.0
        return out

    def summarize(self, ts: dict[str, np.ndarray], event: dict[str, Any]) -> dict[str, Any]:
        """Figures of one vehicle's flight from its time series ``ts``.

        * horizontal and altitude errors: the largest over the last ``settle`` seconds of
          the hover (from ``hover_until - settle`` to ``hover_until``);
        * sink rate: the mean down speed from ``hover_until + 3`` s to the end (3 s lets the
          vertical loop, time constant 0.2 s, and the velocity limit transient settle);
        * transient figures for convergence checks: overshoots past the set-point and the
          state at fixed times.
        """
        t, vd = ts["t"], ts["vd"]
        x, y, h = ts["x"], ts["y"], ts["altitude"]
        hold = (t >= self.hover_until - self.settle) & (t <= self.hover_until)
        desc = t >= self.hover_until + 3.0
        horiz = np.hypot(x, y)
        sink = float(np.mean(vd[desc])) if desc.any() else float("nan")

        def at(time: float, arr: np.ndarray) -> float:
            return float(np.interp(time, t, arr)) if t[-1] >= time else float("nan")

        def peak(arr: np.ndarray, mask: np.ndarray) -> float:
            """Largest value where ``mask`` holds; NaN when the flight ended before."""
            return float(arr[mask].max()) if mask.any() else float("nan")

        early = t < self.hover_until

        return {
            "horizontal_error_max_m": peak(horiz, hold),
            "altitude_error_max_m": peak(np.abs(h - self.altitude_ref), hold),
            "sink_rate_mean_mps": sink,
            "sink_rate_commanded_mps": self.sink_rate,
            "sink_rate_error_rel": abs(sink - self.sink_rate) / self.sink_rate,
            "overshoot_north_m": max(0.0, peak(-x if self.start_north > 0 else x, early)),
            "overshoot_east_m": max(0.0, peak(y if self.start_east < 0 else -y, early)),
            "overshoot_altitude_m": max(0.0, peak(h - self.altitude_ref, early)),
            "north_at_2s_m": at(2.0, x),
            "altitude_at_3s_m": at(3.0, h),
            "final_altitude_m": float(h[-1]),
            "max_speed_mps": float(np.sqrt(ts["u"] ** 2 + ts["v"] ** 2 + ts["w"] ** 2).max()),
        }


@dataclass(frozen=True)
class Descent:
    """Hover at altitude, then a long descent at the design sink rate onto the deck.

    The steady sink-rate error of Section 8-5-1 (a heavier or weaker plant than the model,
    without integral action) is read from the mean sink rate over the descent and from the
    touchdown criteria (Section 8-2).

    Parameters
    ----------
    start_altitude : float
        Hover altitude above MSL (m); the vehicle starts at rest above the deck centre.
    hover_until : float
        Time (s) at which the descent starts.
    sink_rate : float
        Commanded inertial descent rate (m/s, positive down).
    t_end : float
        Time-out (s).
    name : str
        Scenario name.
    """

    start_altitude: float = 20.0
    hover_until: float = 10.0
    sink_rate: float = 0.5
    t_end: float = 80.0
    name: str = "descent"

    def initial_states(self, cfg: Config, n: int) -> np.ndarray:
        p = cfg.environment.platform
        return np.tile(hover_state(cfg, p.north, p.east, self.start_altitude), (n, 1))

    def references(self, t: float, xh: np.ndarray, out: np.ndarray) -> np.ndarray:
        out[:, R_POS : R_POS + 3] = (0.0, 0.0, -self.start_altitude)
        out[:, R_PSI] = 0.0
        out[:, R_VFF : R_VFF + 2] = 0.0
        if t < self.hover_until:
            out[:, R_VFF + 2] = 0.0
            out[:, R_ZMODE] = 1.0
        else:
            out[:, R_VFF + 2] = self.sink_rate
            out[:, R_ZMODE] = 0.0
        return out

    def summarize(self, ts: dict[str, np.ndarray], event: dict[str, Any]) -> dict[str, Any]:
        """Mean sink rate from 5 s after the descent starts until 2 m above the deck, and the
        touchdown criteria PHITD, TTATD (deg), XTD, YTD (m), ZDTD (relative sink rate, m/s)."""
        t, vd = ts["t"], ts["vd"]
        above = ts["altitude"] - ts["platform_height"]
        win = (t >= self.hover_until + 5.0) & (above > 2.0)
        sink = float(np.mean(vd[win])) if win.any() else float("nan")
        out = {
            "sink_rate_mean_mps": sink,
            "sink_rate_commanded_mps": self.sink_rate,
            "sink_rate_error_rel": abs(sink - self.sink_rate) / self.sink_rate,
            "max_abs_roll_deg": float(np.degrees(np.abs(ts["phi"])).max()),
            "max_abs_pitch_deg": float(np.degrees(np.abs(ts["theta"])).max()),
        }
        out.update(event)
        return out


SCENARIOS: dict[str, type] = {"preliminary": Preliminary, "descent": Descent}


def get_scenario(name: str) -> Any:
    """The scenario called ``name`` with its default settings."""
    try:
        return SCENARIOS[name]()
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
