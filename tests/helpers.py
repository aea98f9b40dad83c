"""Shared helpers for the tests (imported as ``helpers``; pytest puts tests/ on sys.path)."""

from __future__ import annotations

import math

import numpy as np

from buoyland.config import Config
from buoyland.plant.dynamics import FLYING, step_batch
from buoyland.plant.environment import density_at
from buoyland.plant.layout import NX, P_CMQ, P_ETA_R3_JT, P_KM, P_R, P_TAU
from buoyland.plant.params import pack_plant_params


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
    """A minimal PX4 ULog of one float field: :func:`write_ulog_topics` with one topic."""
    write_ulog_topics(path, {topic: ([field], t_s, np.asarray(values)[:, None])})


def write_ulog_topics(path, topics: dict) -> None:
    """A minimal PX4 ULog (file format version 1, PX4 "ULog File Format"): the header, the
    flag bits, one format and one subscription per topic, and one data message per sample,
    in time order. ``topics`` maps a topic to ``(fields, t_s, values)``: float fields (a name
    ``q[4]`` declares an array), times (s) and a ``(samples, floats)`` array."""
    import struct

    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))

    def msg(kind: str, payload: bytes) -> None:
        out.extend(struct.pack("<HB", len(payload), ord(kind)) + payload)

    msg("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    for topic, (fields, _, _) in topics.items():
        decl = "".join(
            f"float[{f.split('[')[1]} {f.split('[')[0]};" if "[" in f else f"float {f};"
            for f in fields
        )
        msg("F", f"{topic}:uint64_t timestamp;{decl}".encode())
    for i, topic in enumerate(topics):
        msg("A", struct.pack("<BH", 0, i) + topic.encode())
    items = []
    for i, (_, t_s, values) in enumerate(topics.values()):
        for t, row in zip(t_s, np.asarray(values, dtype=float), strict=True):
            us = int(round(t * 1e6))
            items.append((us, i, struct.pack(f"<HQ{len(row)}f", i, us, *row)))
    for _, _, payload in sorted(items, key=lambda x: (x[0], x[1])):
        msg("D", payload)
    with open(path, "wb") as fh:
        fh.write(bytes(out))


def write_dataflash(path, name: str, field: str, t_s, values) -> None:
    """A minimal ArduPilot DataFlash .bin of one float field: :func:`write_dataflash_messages`
    with one message."""
    write_dataflash_messages(path, {name: ([field], t_s, np.asarray(values)[:, None])})


def write_dataflash_messages(path, messages: dict) -> None:
    """A minimal ArduPilot DataFlash .bin: the FMT of FMT, one FMT per message (``TimeUS``
    uint64 in us, then float fields, or the struct codes given) and the samples in time order
    (rows at one time in the order given). ``messages`` maps a message name to ``(fields,
    t_s, values)`` or ``(fields, t_s, values, codes)``, ``codes`` the DataFlash format
    letters of the fields (``B`` uint8, ``f`` float), e.g. ``"Bff"`` for ``I, Alt, Press``."""
    import struct

    def fmt(typ: int, length: int, nm: str, form: str, cols: str) -> bytes:
        return b"\xa3\x95\x80" + struct.pack(
            "<BB4s16s64s", typ, length, nm.encode(), form.encode(), cols.encode()
        )

    out = bytearray(fmt(128, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns"))
    items = []
    for k, (name, spec) in enumerate(messages.items()):
        fields, t_s, values = spec[:3]
        codes = spec[3] if len(spec) > 3 else "f" * len(fields)
        typ = 10 + k
        out += fmt(typ, 3 + struct.calcsize("<Q" + codes), name, "Q" + codes,
                   ",".join(["TimeUS", *fields]))  # fmt: skip
        for t, row in zip(t_s, np.asarray(values, dtype=float), strict=True):
            us = int(round(t * 1e6))
            cells = [int(v) if c == "B" else float(v) for c, v in zip(codes, row, strict=True)]
            body = struct.pack("<Q" + codes, us, *cells)
            items.append((us, k, b"\xa3\x95" + bytes([typ]) + body))
    for _, _, payload in sorted(items, key=lambda x: (x[0], x[1])):
        out += payload
    with open(path, "wb") as fh:
        fh.write(bytes(out))


def write_tlog_messages(path, stamped) -> None:
    """A MAVLink telemetry log of messages from any senders, written by pymavlink's own
    encoder: ``stamped`` is ``(receive time s since the epoch, system, component, message)``
    in the order written."""
    import os
    import struct

    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import common as mav

    links = {}
    with open(path, "wb") as fh:
        for t, system, component, msg in stamped:
            link = links.setdefault((system, component), mav.MAVLink(
                None, srcSystem=system, srcComponent=component))  # fmt: skip
            fh.write(struct.pack(">Q", int(round(t * 1e6))) + msg.pack(link))


def write_tlog(path, t_epoch_s, altitudes) -> None:
    """A MAVLink telemetry log (what QGroundControl and MAVProxy record): each packet behind
    its 8-byte big-endian time in us since the epoch; VFR_HUD messages with ``alt``."""
    import os
    import struct

    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import common as mav

    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    with open(path, "wb") as fh:
        for t, alt in zip(t_epoch_s, altitudes, strict=True):
            packet = mav.MAVLink_vfr_hud_message(0.0, 0.0, 0, 0, float(alt), 0.0).pack(link)
            fh.write(struct.pack(">Q", int(round(t * 1e6))) + packet)


def step_estimator(est, t, x, u_m, params, work):
    """One step of the loop's sensing stage and then the estimator, as the engine runs them
    (``sim/engine.run_batch``), for an estimator driven outside the engine."""
    est.sensors.measure(x, u_m, params, t, est.step_index, work)
    return est.estimate(t, x, u_m, params, work)
