"""Shared helpers for the tests (imported as ``helpers``; pytest puts tests/ on sys.path)."""

from __future__ import annotations

import math

import numpy as np

from buoyland.config import Config
from buoyland.plant.dynamics import FLYING, step_batch
from buoyland.plant.environment import density_at
from buoyland.plant.layout import NX, P_CMQ, P_ETA_R3_JT, P_KM, P_R, P_TAU, pack_plant_params


def steady_motor_input(p: np.ndarray, omega: float, altitude: float) -> float:
    """Eq. 7-111 for the *true* plant row ``p`` at ``altitude`` (rotor drag at local density)."""
    d = p[P_CMQ] * density_at(altitude, p) * math.pi * p[P_R] ** 5
    return p[P_KM] * (omega + d * p[P_TAU] / p[P_ETA_R3_JT] * omega * omega)


class OpenLoop:
    """Step a single plant with fixed motor inputs (no controller)."""

    def __init__(self, cfg: Config, x0: np.ndarray, u_m: np.ndarray, nsub: int = 2):
        self.params = pack_plant_params(cfg, 1)
        self.x = np.array(x0, dtype=float).reshape(1, NX).copy()
        self.u = np.array(u_m, dtype=float).reshape(1, 4)
        self.status = np.zeros(1, dtype=np.int64)
        self.event_t = np.full(1, np.nan)
        self.event_x = np.full((1, NX), np.nan)
        self.work = np.zeros((1, 6, NX))
        self.nsub = nsub
        self.t = 0.0

    def run(self, duration: float, dt: float = 0.01) -> np.ndarray:
        for _ in range(int(round(duration / dt))):
            step_batch(
                self.x,
                self.u,
                self.params,
                self.t,
                dt,
                self.nsub,
                self.status,
                self.event_t,
                self.event_x,
                self.work,
            )
            self.t += dt
            if (self.status != FLYING).all():
                break
        return self.x[0]


def write_ulog(path, topic: str, field: str, t_s, values) -> None:
    """A minimal PX4 ULog (file format version 1, PX4 "ULog File Format"): the header, the
    flag bits, one format, one subscription and one data message per sample
    (``uint64_t timestamp`` in us, ``float field``)."""
    import struct

    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))

    def msg(kind: str, payload: bytes) -> None:
        out.extend(struct.pack("<HB", len(payload), ord(kind)) + payload)

    msg("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    msg("F", f"{topic}:uint64_t timestamp;float {field};".encode())
    msg("A", struct.pack("<BH", 0, 0) + topic.encode())
    for t, v in zip(t_s, values, strict=True):
        msg("D", struct.pack("<HQf", 0, int(round(t * 1e6)), v))
    with open(path, "wb") as fh:
        fh.write(bytes(out))


def write_dataflash(path, name: str, field: str, t_s, values) -> None:
    """A minimal ArduPilot DataFlash .bin: the FMT of FMT, the FMT of ``name`` (``TimeUS``
    uint64 in us, ``field`` float) and one message per sample."""
    import struct

    def fmt(typ: int, length: int, nm: str, form: str, cols: str) -> bytes:
        return b"\xa3\x95\x80" + struct.pack(
            "<BB4s16s64s", typ, length, nm.encode(), form.encode(), cols.encode()
        )

    out = bytearray(fmt(128, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns"))
    out += fmt(10, 3 + 12, name, "Qf", f"TimeUS,{field}")
    for t, v in zip(t_s, values, strict=True):
        out += b"\xa3\x95\x0a" + struct.pack("<Qf", int(round(t * 1e6)), v)
    with open(path, "wb") as fh:
        fh.write(bytes(out))
