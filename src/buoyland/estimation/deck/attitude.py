"""The deck's roll and pitch as wave components: filtered, forecast, and judged for a window.

Beyond the thesis, which never estimates the deck's attitude. A buoy that follows the wave
slope tilts with the same wave components as it heaves, each through its own response, so
each tilt angle (about North and about East, from the buoy's telemetry,
:mod:`buoyland.sensors.deck_link`) is modelled as the heave is: an offset plus stochastic
wave components, identified online and filtered by a
:class:`~.kalman.SpectralDeckBank` of its own. Its forecast gives each angle's mean and
standard deviation at any lead, and with them the probability that the deck stays level
enough over a touchdown window (:meth:`DeckAttitudeBank.level_probability`).

The forecast itself is, by default, the direct least-squares regression of
:mod:`.direct`, fitted over the whole record of both angles (and the heave, where the
packets carry it), once it has 30 s of rows: two seconds ahead its error is 0.41-0.47 of
persistence's, where the components' is 0.81-1.06 (docs/results.md, "The deck's
attitude"). Beyond its 6 s horizon (past the hold's touchdown window, at most 5 s ahead at
its height), and before it has its rows, the component filter forecasts: in the mission it
is then identified on demand, not at every packet.

A deck that tilts so little that no component stands out (its angle's spread under 0.1 deg)
is never identified; there the probability is that of the measured record itself, a
stationary normal of its mean and spread.
"""

from __future__ import annotations

import math

import numpy as np

from .direct import DirectForecast
from .kalman import SpectralDeckBank
from .predict import inside_probability, least_in_window, window_slots

__all__ = ["DeckAttitudeBank", "TILT_IDENTIFICATION", "TILT_PREDICTORS"]

#: how the tilt is forecast: "direct" = the regression of :mod:`.direct` where it has its rows
#: (the component filter beyond), "components" = the component filter alone
TILT_PREDICTORS = ("direct", "components")

#: the identification of the tilt angles: block means of 2 packets (5 Hz at a 10 Hz link), an
#: AR order spanning 6 s, periods from 0.8 s. The heave's (2 Hz, periods from 2 s) would miss
#: the tilt's energy: a slope-following buoy's tilt spectrum is the sea's times k^2 = w^4/g^2
#: times the buoy's response, which peaks near its own period (1.5 s by default)
TILT_IDENTIFICATION = {"decimate": 2, "order": 30, "period_range": (0.8, 30.0)}


class DeckAttitudeBank:
    """One component filter per tilt angle (about North, about East) and vehicle.

    Parameters
    ----------
    n : int
        Vehicles.
    dt : float
        Packet interval (s).
    noise_std : float
        Each angle's measurement noise (rad).
    predictor : str
        One of :data:`TILT_PREDICTORS`.
    heave : bool
        Whether the packets carry the deck's heave too (a regressor of the direct forecast).
    components_on_demand : bool
        With the direct predictor: the component filters only as its fallback, each
        identified when a forecast asks for it (:meth:`.SpectralDeckBank.identify_now`), not
        filtered at every packet (their :attr:`ready`, NIS and estimates are then those of the
        last such call). The mission's choice: where the direct forecast has its rows and the
        lead is inside its horizon (a sea-world landing's case), the numbers are the same
        either way.
    identification
        Overrides of :data:`TILT_IDENTIFICATION` (``decimate``, ``order``, ``period_range``).
    """

    def __init__(self, n: int, dt: float, noise_std: float, predictor: str = "direct",
                 heave: bool = False, components_on_demand: bool = False,
                 **identification: object) -> None:  # fmt: skip
        if predictor not in TILT_PREDICTORS:
            raise ValueError(f"predictor: must be one of {', '.join(TILT_PREDICTORS)}, "
                             f"got {predictor!r}")  # fmt: skip
        if components_on_demand and predictor != "direct":
            raise ValueError("components_on_demand: only beside the direct predictor (the "
                             "component filters are the forecast otherwise)")  # fmt: skip
        self.on_demand = components_on_demand
        self.dt = dt
        self.heave = heave
        self.direct = DirectForecast(n, 3 if heave else 2, 2) if predictor == "direct" else None
        noise = max(noise_std, math.radians(0.02))
        options = {**TILT_IDENTIFICATION, **identification}
        self.axes = tuple(SpectralDeckBank(n, dt, noise_std=noise, on_demand=self.on_demand,
                                           **options)  # type: ignore[arg-type]
                          for _ in range(2))  # fmt: skip
        self.last = np.zeros((n, 2))  # the latest packet's angles (persistence)
        self.taken = np.full(n, -1, dtype=np.int64)  # its step

    @property
    def ready(self) -> np.ndarray:
        """Whether both angles' filters are identified, per vehicle."""
        return self.axes[0].ready & self.axes[1].ready

    def _components(self, k: int) -> None:
        """Vehicle ``k``'s component filters brought to its latest packet, where they are
        identified on demand."""
        if self.on_demand:
            for bank in self.axes:
                bank.identify_now(k)

    def reset(self, which: np.ndarray) -> None:
        """Forget the vehicles ``which`` (the mission's return to search)."""
        for bank in self.axes:
            bank.reset(which)
        if self.direct is not None:
            self.direct.reset(which)
        self.taken[which] = -1

    def frame(self, active: np.ndarray, arrived: np.ndarray, angles: np.ndarray,
              taken_step: int, heave: np.ndarray | None = None) -> None:  # fmt: skip
        """One packet slot for the ``active`` vehicles: ``angles`` (n, 2, rad) where
        ``arrived``, measured at ``taken_step``, and the deck's ``heave`` (n,; m) for a bank
        made with ``heave``."""
        if self.heave and heave is None:
            raise ValueError("heave: this bank forecasts from the heave too, and got none")
        for j, bank in enumerate(self.axes):
            bank.frame(active, arrived, np.ascontiguousarray(angles[:, j]))
        if self.direct is not None:
            both = np.column_stack((angles, heave)) if self.heave else angles
            self.direct.frame(active, arrived, both)
        got = active & arrived
        self.last[got] = angles[got]
        self.taken[got] = taken_step

    def forecast(self, k: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle ``k``'s forecast of both angles ``1..steps`` packets after its last one:
        means and standard deviations (rad), (steps, 2) each: the direct regression's up to
        its horizon where it has its rows, the component filter's beyond."""
        direct = self.direct
        near = 0
        if direct is not None and direct.ready_one(k):
            near = min(steps, direct.horizon)
            if near == steps:
                return direct.forecast(k, steps)
        self._components(k)
        mean = np.empty((steps, 2))
        std = np.empty((steps, 2))
        for j, bank in enumerate(self.axes):
            m, s = bank.forecast(k, steps)
            mean[:, j], std[:, j] = m[:, 0], s[:, 0]
        if near:
            mean[:near], std[:near] = direct.forecast(k, near)  # type: ignore[union-attr]
        return mean, std

    def angles_ahead(self, k: int, seconds: float) -> tuple[float, float]:
        """Vehicle ``k``'s forecast of both angles ``seconds`` after its last packet (rad;
        the mean, linear between packets); an angle whose filter is not identified (a deck
        level about that axis, or a record too short) is its last packet's (persistence)."""
        steps = seconds / self.dt
        lo = int(math.floor(steps))
        frac = steps - lo
        direct = self.direct
        if direct is not None and direct.ready_one(k) and lo + 1 <= direct.horizon:
            mean, _ = direct.forecast(k, lo + 1)  # packets 1..lo+1 after the last
            a = self.last[k] if lo == 0 else mean[lo - 1]
            both = a + frac * (mean[lo] - a)
            return float(both[0]), float(both[1])
        self._components(k)
        out = []
        for j, bank in enumerate(self.axes):
            if not bank.ready[k]:
                out.append(float(self.last[k, j]))
                continue
            mean, _ = bank.forecast(k, lo + 1)  # packets 1..lo+1 after the last
            a = float(bank.rows[k, 0] @ bank.x[k]) if lo == 0 else float(mean[lo - 1, 0])
            b = float(mean[lo, 0])
            out.append(a + frac * (b - a))
        return out[0], out[1]

    def angles_ahead_many(self, vehicles: np.ndarray, seconds: np.ndarray) -> np.ndarray:
        """:meth:`angles_ahead` of each of the ``vehicles`` (int array) at its ``seconds``:
        (len, 2) rad, the same numbers, those within the direct forecast's horizon at once."""
        out = np.empty((vehicles.size, 2))
        steps = seconds / self.dt
        lo = np.floor(steps).astype(np.int64)
        frac = steps - lo
        direct = self.direct
        fast = np.zeros(vehicles.size, dtype=bool)
        if direct is not None:
            fast = direct.ready[vehicles] & (lo + 1 <= direct.horizon)
            v = vehicles[fast]
            direct.refresh(v)
            mean = direct.means[v]
            at = np.arange(v.size)
            lf = lo[fast]
            a = np.where((lf == 0)[:, None], self.last[v], mean[at, np.maximum(lf - 1, 0)])
            out[fast] = a + frac[fast, None] * (mean[at, lf] - a)
        for i in np.flatnonzero(~fast):
            out[i] = self.angles_ahead(int(vehicles[i]), float(seconds[i]))
        return out

    def _record(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle ``k``'s measured angles' mean and spread (2,), noise included."""
        mean, std = np.zeros(2), np.zeros(2)
        for j, bank in enumerate(self.axes):
            length = min(int(bank.count[k]), bank.size)
            y, ok = bank._ordered(k, length)
            if ok.any():
                mean[j], std[j] = float(np.mean(y[ok])), float(np.std(y[ok]))
            else:
                std[j] = math.inf
        return mean, std

    def level_probabilities(self, vehicles: np.ndarray, start: np.ndarray, end: np.ndarray,
                            limit: float) -> np.ndarray:  # fmt: skip
        """:meth:`level_probability` of each of the ``vehicles`` (int array) over its own
        window ``start..end`` (arrays): the same numbers, those within the direct forecast's
        horizon from its bands at once, the others a vehicle at a time."""
        first, last = window_slots(start, end, self.dt)
        out = np.empty(vehicles.size)
        direct = self.direct
        fast = np.zeros(vehicles.size, dtype=bool)
        if direct is not None:
            fast = direct.ready[vehicles] & (last <= direct.horizon)
            if fast.any():
                mean, std = direct.bands(vehicles[fast])
                p = inside_probability(mean, std, limit)
                out[fast] = least_in_window(p[:, :, 0] * p[:, :, 1], first[fast], last[fast])
        for i in np.flatnonzero(~fast):
            out[i] = self.level_probability(int(vehicles[i]), float(start[i]), float(end[i]),
                                            limit)  # fmt: skip
        return out

    def level_probability(self, k: int, start: float, end: float, limit: float) -> float:
        """The probability that vehicle ``k``'s deck keeps both tilt angles under ``limit``
        (rad) from ``start`` to ``end`` s after its last packet: at each forecast packet the
        product of the two normal probabilities, the least over the window (the record's own
        statistics for a deck too level to identify, module docstring)."""
        first = max(1, int(math.floor(start / self.dt)))
        last = max(first, int(math.ceil(end / self.dt)))
        direct = self.direct
        near = direct is not None and direct.ready_one(k) and last <= direct.horizon
        if not near:
            self._components(k)
        if not (near or (self.axes[0].ready[k] and self.axes[1].ready[k])):
            mean, std = self._record(k)
            return float(np.prod(inside_probability(mean, std, limit)))
        mean, std = self.forecast(k, last)
        win = slice(first - 1, last)
        p = inside_probability(mean[win], std[win], limit)
        return float(np.min(p[:, 0] * p[:, 1]))
