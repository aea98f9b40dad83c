"""A direct multi-step least-squares forecast of the deck's tilt, fitted over the whole record.

Beyond the thesis, which never forecasts the deck's attitude. The component filter
(:mod:`.kalman`) identifies a few damped oscillators on one minute of 5 Hz block means and
forecasts by propagating them: its error two seconds ahead is near persistence's. A sea is
a linear process, so the best linear forecast of a packet ``h`` slots ahead is a regression on
the recent packets; fitted by least squares for each lead at once (the "direct" forecast of
time-series analysis, one coefficient vector per lead, no model iterated), it needs no
spectrum to be identified and no stationarity beyond the record's.

**Regression.** The regressors of slot ``s`` are the last ``lags`` packets of every channel,
``decimate`` slots apart (6 s at 0.2 s by default), and a constant; the targets, the first
``targets`` channels ``1..horizon`` slots after ``s``. The normal equations are summed as
packets come (``X^T X``, ``X^T Y`` and ``Y^T Y`` per vehicle, one row a slot, the newest
target one slot old so that a lost packet is filled first: the mean of its neighbours, or the
last one held when two in a row are lost; the rows enter the sums a block at a time), so the
fit spans the whole record at a fixed cost a slot; it is solved, with a small ridge on the
lags (each by its own scale), when a forecast is asked for and at most once every ``refit``
slots after.

**Spread.** Each lead's residual variance over the record, ``(Y^T Y - 2 b^T X^T Y +
b^T X^T X b) / (n - p)``, times ``1 + p / n`` for the coefficients' own error: the forecast
is a normal of that mean and spread (its calibration is measured in
``benchmarks/deck_attitude.py``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["DirectForecast"]

#: rows summed at once (one batched matrix product per block of a vehicle's rows)
BLOCK = 20


class DirectForecast:
    """Direct least-squares forecasts of ``targets`` channels, one regression per lead.

    Parameters
    ----------
    n : int
        Vehicles.
    channels : int
        Channels of a packet (the first ``targets`` of them are forecast).
    targets : int
        Channels forecast.
    lags : int
        Packets of each channel in the regression.
    decimate : int
        Slots between two of them.
    horizon : int
        Longest lead (slots).
    ridge : float
        The ridge on each lag, as a share of its own sum of squares.
    min_rows : int
        Rows (slots) before the fit is used.
    refit : int
        Slots between two solves of one vehicle's fit.
    """

    def __init__(self, n: int, channels: int, targets: int, lags: int = 30, decimate: int = 2,
                 horizon: int = 60, ridge: float = 1e-3, min_rows: int = 300,
                 refit: int = 10) -> None:  # fmt: skip
        if not 0 < targets <= channels:
            raise ValueError(f"targets: must be 1..{channels}, got {targets}")
        self.channels, self.targets, self.lags, self.decimate = channels, targets, lags, decimate
        self.horizon, self.ridge, self.min_rows, self.refit = horizon, ridge, min_rows, refit
        self.span = (lags - 1) * decimate  # the oldest lag, in slots before the row's
        self.size = self.span + horizon + 2
        p = channels * lags + 1
        self.p = p
        self.ring = np.zeros((n, self.size, channels))
        self.got = np.zeros((n, self.size), dtype=bool)
        self.count = np.zeros(n, dtype=np.int64)  # slots seen
        self.last = np.full(n, -1, dtype=np.int64)  # the slot of the latest packet
        self.xtx = np.zeros((n, p, p))
        self.xty = np.zeros((n, p, horizon * targets))
        self.yty = np.zeros((n, horizon * targets))
        self.rows = np.zeros(n, dtype=np.int64)
        # rows wait in a block and enter the sums BLOCK at a time, one matrix product each:
        # a rank-one update of every vehicle's sums at each slot cost 14 ms a slot for 250
        self._xb = np.zeros((n, BLOCK, p))
        self._yb = np.zeros((n, BLOCK, horizon * targets))
        self._nb = np.zeros(n, dtype=np.int64)
        self._fit: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # each held fit's b, std
        self._fit_rows = np.full(n, -(10**9), dtype=np.int64)  # and the rows it was made on
        # each vehicle's forecast means from its latest packet (asked again at every control
        # step between two packets), with that packet's slot and the fit's rows
        self.means = np.zeros((n, horizon, targets))
        self._means_last = np.full(n, -1, dtype=np.int64)
        self._means_rows = np.full(n, -1, dtype=np.int64)
        self._offsets = decimate * np.arange(lags)

    @property
    def ready(self) -> np.ndarray:
        """Whether each vehicle's fit has its ``min_rows`` and a packet to start from."""
        return (self.rows >= self.min_rows) & (self.last >= self.count - self.size + self.span)

    def ready_one(self, k: int) -> bool:
        """:attr:`ready` of vehicle ``k`` alone."""
        return bool(self.rows[k] >= self.min_rows
                    and self.last[k] >= self.count[k] - self.size + self.span)  # fmt: skip

    def reset(self, which: np.ndarray) -> None:
        """Forget the vehicles ``which``."""
        self.count[which] = 0
        self.last[which] = -1
        self.got[which] = False
        self.xtx[which] = 0.0
        self.xty[which] = 0.0
        self.yty[which] = 0.0
        self.rows[which] = 0
        self._nb[which] = 0
        self._fit_rows[which] = -(10**9)
        self._means_last[which] = -1
        for k in np.flatnonzero(which):
            self._fit.pop(int(k), None)

    def _regressors(self, v: np.ndarray, end: np.ndarray) -> np.ndarray:
        idx = (end[:, None] - self._offsets) % self.size
        x = np.ones((v.size, self.p))
        x[:, :-1] = self.ring[v[:, None], idx].reshape(v.size, -1)
        return x

    def frame(self, active: np.ndarray, arrived: np.ndarray, y: np.ndarray) -> None:
        """One packet slot of the ``active`` vehicles: ``y`` (n, channels) where ``arrived``."""
        act = np.flatnonzero(active)
        if act.size == 0:
            return
        c = self.count[act]
        slot, prev = c % self.size, (c - 1) % self.size
        arr = arrived[act]
        self.ring[act, slot] = np.where(arr[:, None], y[act], self.ring[act, prev])
        fill = arr & ~self.got[act, prev] & (c >= 2)  # a lost packet between two: their mean
        if fill.any():
            f = act[fill]
            self.ring[f, prev[fill]] = 0.5 * (self.ring[f, (c[fill] - 2) % self.size] + y[f])
        self.got[act, slot] = arr
        self.last[act[arr]] = c[arr]
        self.count[act] = c + 1
        base = c - 1 - self.horizon  # the row whose last target is the slot just filled
        use = base >= self.span
        if not use.any():
            return
        v, base = act[use], base[use]
        nb = self._nb[v]
        self._xb[v, nb] = self._regressors(v, base)
        idx = (base[:, None] + 1 + np.arange(self.horizon)) % self.size
        self._yb[v, nb] = self.ring[v[:, None], idx, : self.targets].reshape(v.size, -1)
        self._nb[v] = nb + 1
        self.rows[v] += 1
        full = v[nb + 1 == BLOCK]
        if full.size:
            self._flush(full, BLOCK)

    def _flush(self, v: np.ndarray, rows: int) -> None:
        """Add the vehicles ``v``'s first ``rows`` waiting rows to their sums."""
        x, y = self._xb[v, :rows], self._yb[v, :rows]
        xt = x.transpose(0, 2, 1)
        self.xtx[v] += xt @ x
        self.xty[v] += xt @ y
        self.yty[v] += np.sum(y * y, axis=1)
        self._nb[v] = 0

    def _solve(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        held = self._fit.get(k)
        rows = int(self.rows[k])
        if held is not None and rows - self._fit_rows[k] < self.refit:
            return held
        if self._nb[k]:
            self._flush(np.array([k]), int(self._nb[k]))
        a = self.xtx[k]
        lags = np.arange(self.p - 1)
        reg = a.copy()
        reg[lags, lags] *= 1.0 + self.ridge  # each lag's own scale: channels of other units
        b = np.linalg.solve(reg, self.xty[k])
        # the fit's own residuals (the ridge's normal equations are not the data's)
        rss = self.yty[k] - 2.0 * np.einsum("ij,ij->j", b, self.xty[k]) + np.einsum(
            "ij,ij->j", b, a @ b)  # (a three-operand einsum here took 0.5 ms a solve)
        rss = np.maximum(rss, 0.0)
        var = rss / max(rows - self.p, 1) * (1.0 + self.p / max(rows, 1))
        std = np.sqrt(var).reshape(self.horizon, self.targets)
        std.flags.writeable = False
        self._fit[k] = (b, std)
        self._fit_rows[k] = rows
        return b, std

    def forecast(self, k: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle ``k``'s forecast ``1..steps`` slots after its latest packet (``steps`` at
        most ``horizon``): means and standard deviations, (steps, targets) each (until the
        next packet or refit every call is served from the same numbers: the means are kept in
        :attr:`means`)."""
        if not 0 < steps <= self.horizon:
            raise ValueError(f"steps: must be 1..{self.horizon}, got {steps}")
        b, std = self._solve(k)
        rows, last = self._fit_rows[k], int(self.last[k])
        if self._means_last[k] != last or self._means_rows[k] != rows:
            x = self._regressors(np.array([k]), np.array([last]))[0]
            self.means[k] = (x @ b).reshape(self.horizon, self.targets)
            self._means_last[k], self._means_rows[k] = last, rows
        return self.means[k, :steps].copy(), std[:steps]

    def bands(self, vehicles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`forecast` over the whole horizon of each of the ``vehicles`` (int array,
        each :attr:`ready`): means and standard deviations, (len, horizon, targets) each, the
        same numbers."""
        self.refresh(vehicles)  # the means, and so the fits, to the latest packet
        std = np.empty((vehicles.size, self.horizon, self.targets))
        for i, k in enumerate(vehicles):
            std[i] = self._fit[int(k)][1]
        return self.means[vehicles], std

    def refresh(self, vehicles: np.ndarray) -> None:
        """Bring the :attr:`means` of the ``vehicles`` (each :attr:`ready`) to their latest
        packet and fit, as :meth:`forecast` would."""
        refit = self.rows[vehicles] - self._fit_rows[vehicles] >= self.refit
        v = vehicles[(self._means_last[vehicles] != self.last[vehicles]) | refit]
        if v.size == 0:
            return
        for k in vehicles[refit]:
            self._solve(int(k))
        last = self.last[v]
        x = self._regressors(v, last)  # the regressors of them all, then each one's product
        for i, k in enumerate(v):
            self.means[k] = (x[i] @ self._fit[int(k)][0]).reshape(self.horizon, self.targets)
        self._means_last[v], self._means_rows[v] = last, self._fit_rows[v]
