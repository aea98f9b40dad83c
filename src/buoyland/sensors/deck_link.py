"""The buoy's attitude over a telemetry link: the deck's roll, pitch and heave, late and lossy.

Not in the reference, whose vehicle never learns the deck's attitude. The buoy carries its
own attitude unit and sends the deck's tilt about the North and East axes (``atan`` of the
deck's slopes dh/dN and dh/dE, :func:`buoyland.plant.environment.deck_slope_p`) every
``1 / rate_hz`` s, and with ``heave`` its height (as a heave-pitch-roll wave buoy does, from
its accelerometer); each carries white noise, each packet arrives ``delay`` s after it was
measured, and a packet is lost with probability ``dropout``
(:class:`buoyland.config.DeckLink`). The noise and the losses are counter-based draws keyed
by (seed, vehicle, stream, packet), streams :data:`LINK_STREAM` .. +3 (the angles', the
losses', the heave's), so a vehicle's packets do not depend on its batch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..config import Config
from ..core.streams import normal
from ..plant.environment import deck_plane_now, deck_slope_p

__all__ = ["DeckLinkSensor", "deck_angles", "deck_state", "LINK_STREAM"]

#: the link's streams: noise of the North and East angles, the packet losses, the heave's noise
LINK_STREAM = 70


@njit(cache=True, parallel=True)
def deck_angles(params: np.ndarray, t: float, out: np.ndarray) -> None:
    """The deck's true tilt angles about North and East (rad), ``atan`` of its slopes, of
    each vehicle's plant row at time ``t``, into ``out`` (n, 2)."""
    for k in prange(params.shape[0]):
        gn, ge, _, _ = deck_slope_p(t, params[k])
        out[k, 0] = math.atan(gn)
        out[k, 1] = math.atan(ge)


@njit(cache=True, parallel=True)
def deck_state(params: np.ndarray, t: float, out: np.ndarray) -> None:
    """:func:`deck_angles` into ``out[:, :2]`` and the deck's heave (m, up) into
    ``out[:, 2]``: from the deck's plane, whose slopes are :func:`deck_slope_p`'s, with the
    angles the plant carried to ``t`` where it did (:func:`deck_plane_now`)."""
    for k in prange(params.shape[0]):
        height, gn, ge = deck_plane_now(t, params[k])
        out[k, 0] = math.atan(gn)
        out[k, 1] = math.atan(ge)
        out[k, 2] = height


@njit(cache=True)
def _packets(truth: np.ndarray, seeds: np.ndarray, ids: np.ndarray, packet: int,
             noise: float, heave_noise: float, dropout: float, out: np.ndarray,
             ok: np.ndarray) -> None:  # fmt: skip
    """Packet ``packet`` of every vehicle: the angles and heave with noise, and whether it
    arrives."""
    for k in range(truth.shape[0]):
        s, v = int(seeds[k]), int(ids[k])
        out[k, 0] = truth[k, 0] + noise * normal(s, v, LINK_STREAM, packet)
        out[k, 1] = truth[k, 1] + noise * normal(s, v, LINK_STREAM + 1, packet)
        z = normal(s, v, LINK_STREAM + 2, packet)
        ok[k] = 0.5 * math.erfc(-z / math.sqrt(2.0)) >= dropout
        out[k, 2] = truth[k, 2] + heave_noise * normal(s, v, LINK_STREAM + 3, packet)


class DeckLinkSensor:
    """The deck's attitude packets of a batch (module docstring).

    After :meth:`measure` at a step, :attr:`fresh` says whether a packet is due to arrive at
    it; then :attr:`angles` (n, 2, rad) holds it, :attr:`heave` (n,) its heave (m) where
    :attr:`has_heave`, :attr:`arrived` (n,) whether each vehicle's came through, and
    :attr:`taken_step` the step it was measured at.

    Parameters
    ----------
    cfg : Config
        Parameter set (``sensors.deck_link``, the control rate).
    n : int
        Batch size.
    seeds, ids : arrays of int
        Each vehicle's seed and number in the noise key (as :class:`~.models.SensorSuite`).
    """

    def __init__(self, cfg: Config, n: int, seeds: np.ndarray, ids: np.ndarray) -> None:
        link = cfg.sensors.deck_link
        dt = 1.0 / cfg.simulation.control_rate_hz
        self.dt = dt
        self.every = max(1, int(round(1.0 / (link.rate_hz * dt))))
        self.delay = int(round(link.delay / dt))
        self.interval = self.every * dt  # s between packets
        self.noise = math.radians(link.noise_deg)
        self.dropout = float(link.dropout)
        self.has_heave = bool(link.heave)
        self.heave_noise = float(link.heave_noise_m)
        self.seeds = np.asarray(seeds, dtype=np.int64)
        self.ids = np.asarray(ids, dtype=np.int64)
        self._truth = np.zeros((n, 3))
        depth = self.delay // self.every + 1
        self._ring = np.zeros((depth, n, 3))
        self._ring_ok = np.zeros((depth, n), dtype=bool)
        self.angles = np.zeros((n, 2))
        self.heave = np.zeros(n)
        self.arrived = np.zeros(n, dtype=bool)
        self.fresh = False
        self.taken_step = -1

    def measure(self, params: np.ndarray, t: float, step: int) -> None:
        """Sample the deck at ``step`` (time ``t``) if a packet is measured then, and deliver
        the packet due now."""
        depth = self._ring.shape[0]
        if step % self.every == 0:
            packet = step // self.every
            deck_state(params, t, self._truth)
            _packets(self._truth, self.seeds, self.ids, packet, self.noise, self.heave_noise,
                     self.dropout, self._ring[packet % depth],
                     self._ring_ok[packet % depth])  # fmt: skip
        taken = step - self.delay
        self.fresh = taken >= 0 and taken % self.every == 0
        if not self.fresh:
            return
        slot = (taken // self.every) % depth
        self.angles[:] = self._ring[slot, :, :2]
        self.heave[:] = self._ring[slot, :, 2]
        self.arrived[:] = self._ring_ok[slot]
        self.taken_step = taken
