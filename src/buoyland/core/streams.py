"""Counter-based normal variates: one stream per (seed, vehicle, stream), read at any step.

Counter-based normal variates: one stream per (seed, vehicle, stream number), read at any
counter in any order, so a result does not depend on how a campaign is split into batches,
threads or processes.

Stream numbers in use: 0-16 the sensors (:data:`buoyland.sensors.models.STREAMS`, GPS errors
14-16), 20-37 the sensor faults (bias walks, scale factors, misalignments), 40-45 the
turbulence filters (:mod:`buoyland.plant.turbulence`), 50-63 the navigation filters' drawn
initial errors (:data:`buoyland.estimation.navigation.INITIAL_STREAM`), 70-73 the deck's
telemetry link (:data:`buoyland.sensors.deck_link.LINK_STREAM`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

__all__ = ["normal", "normal_at", "stream_key"]


@njit(cache=True)
def _splitmix(z: np.uint64) -> np.uint64:
    z = (z + uint64(0x9E3779B97F4A7C15)) & uint64(0xFFFFFFFFFFFFFFFF)
    z = ((z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)) & uint64(0xFFFFFFFFFFFFFFFF)
    z = ((z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)) & uint64(0xFFFFFFFFFFFFFFFF)
    return z ^ (z >> uint64(31))


@njit(cache=True)
def stream_key(seed: int, vehicle: int, stream: int) -> np.uint64:
    """The key of the stream (seed, vehicle, stream): the part of :func:`normal` that does not
    depend on the counter, for a caller that draws from one stream many times
    (:func:`normal_at`)."""
    key = _splitmix(uint64(seed))
    key = _splitmix(key ^ uint64(vehicle) * uint64(0xD1B54A32D192ED03))
    return _splitmix(key ^ uint64(stream) * uint64(0x8CB92BA72F3D8DD7))


@njit(cache=True)
def normal_at(key: np.uint64, counter: int) -> float:
    """The standard normal variate at ``counter`` of the stream whose :func:`stream_key` is
    ``key``: Box-Muller of two splitmix64 draws."""
    a = _splitmix(key ^ uint64(2 * counter))
    b = _splitmix(key ^ uint64(2 * counter + 1))
    u1 = (float(a >> uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)
    u2 = float(b >> uint64(11)) * (1.0 / 9007199254740992.0)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def normal(seed: int, vehicle: int, stream: int, counter: int) -> float:
    """A standard normal variate for (seed, vehicle, stream, counter): splitmix64 hashing of
    the key and Box-Muller. Deterministic and independent of evaluation order."""
    return normal_at(stream_key(seed, vehicle, stream), counter)
