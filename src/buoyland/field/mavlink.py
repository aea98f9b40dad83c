"""LANDING_TARGET messages for an autopilot's precision landing, over a pymavlink link.

Over any link pymavlink opens (``udpout:HOST:PORT``, ``tcp:HOST:PORT``, a serial device),
with a heartbeat each second on its own timer and TIMESYNC requests answered.

What the two open autopilots read (MAVLink developer guide, "Landing Target Protocol"):

* **ArduPilot** (``PLND_ENABLED = 1``, ``PLND_TYPE = 1``, MAVLink companion): the position in
  ``MAV_FRAME_BODY_FRD`` with ``position_valid = 1`` and ``distance`` filled, or, with
  ``position_valid = 0``, the angles. Frame ``body`` sends both.
* **PX4** (``mavlink_receiver.cpp``): a ``position_valid`` target in ``MAV_FRAME_LOCAL_NED``
  goes straight to ``landing_target_pose`` as an absolute point of the local frame, its
  ``time_usec`` mapped through TIMESYNC (no ``LTEST_*`` estimator in that path); any other
  frame with ``position_valid`` is refused. Frame ``local_ned`` sends the vehicle's local
  position (which the caller gives) plus the target's NED offset (Eq. 5-13, which needs the
  attitude).

Fields sent: ``time_usec`` (the frame's time on :func:`clock_us`), ``angle_x`` / ``angle_y``
(rad, the ray to the target centre against the image's x axis, columns, and y axis, rows,
lens distortion removed), ``distance`` (m, slant range), ``size_x`` / ``size_y`` (rad, the
target's angular size), ``x, y, z`` (m, in the frame), ``q`` = identity, ``type`` = vision
(other), ``position_valid`` = 1. MAVLink 2 is used: the position fields are its extensions.
"""

from __future__ import annotations

import math
import os
import threading
import time
from typing import Any

import numpy as np

from ..vision.detector import Detection
from ..vision.pipeline import CASPA_VL, PinholeCamera

__all__ = [
    "FRAMES",
    "MAX_TARGET_M",
    "detection_problem",
    "landing_target_fields",
    "landing_target_problem",
    "LandingTargetSender",
    "clock_us",
]

#: MAV_FRAME numbers: body forward-right-down (ArduPilot), local north-east-down (PX4)
FRAMES = {"body": 12, "local_ned": 1}
LANDING_TARGET_TYPE_VISION_OTHER = 3
MAV_COMP_ID_ONBOARD_COMPUTER = 191


#: the farthest a target position may be (m): a landing target beyond it is no detection a
#: precision landing can use (a 0.1 m circle 10 km away is a hundredth of a pixel)
MAX_TARGET_M = 1.0e4


def _bad_numbers(name: str, values: Any, limit: float) -> str | None:
    vals = np.asarray(values, dtype=float).ravel()
    if not np.all(np.isfinite(vals)):
        return f"{name} is not finite ({', '.join(f'{v:g}' for v in vals)})"
    if np.any(np.abs(vals) > limit):
        return f"{name} is beyond {limit:g} ({', '.join(f'{v:g}' for v in vals)})"
    return None


def detection_problem(
    det: Detection,
    attitude: Any = None,
    position: Any = None,
) -> str | None:
    """Why a detection may not be used (sent to an autopilot, or marked accepted): a
    non-finite or out-of-range value in it, in the frame's ``attitude`` (rad) or the
    vehicle's ``position`` (m) it was computed with (a log whose roll is NaN); None if it
    may be."""
    if not det.detected:
        return None
    checks = [("the frame's attitude", attitude, 2 * math.pi),
              ("the vehicle's position", position, MAX_TARGET_M),
              ("the target's image position", det.center_px, 1e6),
              ("the target's diameter", det.diameter_px, 1e6),
              ("the target's range", det.range_m, MAX_TARGET_M),
              ("the target's body position", det.body_m, MAX_TARGET_M),
              ("the target's NED offset", det.ned_m, MAX_TARGET_M)]  # fmt: skip
    for name, values, limit in checks:
        if values is not None:
            problem = _bad_numbers(name, values, limit)
            if problem is not None:
                return problem
    return None


def landing_target_problem(fields: dict[str, Any]) -> str | None:
    """Why a LANDING_TARGET may not be sent: a non-finite or out-of-range field; None if it
    may."""
    for key, limit in (("angle_x", math.pi), ("angle_y", math.pi), ("distance", MAX_TARGET_M),
                       ("size_x", math.pi), ("size_y", math.pi), ("x", MAX_TARGET_M),
                       ("y", MAX_TARGET_M), ("z", MAX_TARGET_M)):  # fmt: skip
        problem = _bad_numbers(key, fields[key], limit)
        if problem is not None:
            return problem
    return None


def landing_target_fields(
    det: Detection,
    time_usec: int,
    camera: PinholeCamera = CASPA_VL,
    frame: str = "body",
    vehicle_ned: tuple[float, float, float] | None = None,
) -> dict[str, Any]:
    """The LANDING_TARGET fields for one detection (module docstring), by name.

    Parameters
    ----------
    det : Detection
        A detection (``det.detected`` true); ``det.ned_m`` is needed for ``local_ned``.
    time_usec : int
        The frame's time (us).
    camera : PinholeCamera
        The camera the detection came from (for the angles).
    frame : {"body", "local_ned"}
        The frame of x, y, z.
    vehicle_ned : (north, east, down), optional
        The vehicle's local position (m), for ``local_ned``.
    """
    if not det.detected or det.body_m is None or det.center_px is None:
        raise ValueError("a LANDING_TARGET needs a detection")
    if frame not in FRAMES:
        raise ValueError(f"frame {frame!r}: must be one of {', '.join(FRAMES)}")
    ((u, v),) = camera.undistort_points(np.array([det.center_px], dtype=float))
    f = 0.5 * (camera.fx + camera.fy)
    size = 2.0 * math.atan(0.5 * float(det.diameter_px) / f)  # type: ignore[arg-type]
    body = np.array(det.body_m, dtype=float)
    if frame == "body":
        xyz = body
    else:
        if det.ned_m is None or vehicle_ned is None:
            raise ValueError("local_ned needs the attitude (NED offset) and the vehicle position")
        xyz = np.array(vehicle_ned, dtype=float) + np.array(det.ned_m, dtype=float)
    return {
        "time_usec": int(time_usec),
        "target_num": 0,
        "frame": FRAMES[frame],
        "angle_x": math.atan((u - camera.cx) / camera.fx),
        "angle_y": math.atan((v - camera.cy) / camera.fy),
        "distance": float(np.linalg.norm(body)),
        "size_x": size,
        "size_y": size,
        "x": float(xyz[0]),
        "y": float(xyz[1]),
        "z": float(xyz[2]),
        "q": [1.0, 0.0, 0.0, 0.0],
        "type": LANDING_TARGET_TYPE_VISION_OTHER,
        "position_valid": 1,
    }


#: MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID: what the heartbeat says this is
MAV_TYPE_ONBOARD_CONTROLLER = 18
MAV_AUTOPILOT_INVALID = 8
#: MAV_STATE values the heartbeat carries: before the first frame, while frames flow, at close
MAV_STATE_STANDBY, MAV_STATE_ACTIVE, MAV_STATE_POWEROFF = 3, 4, 8
#: the heartbeat's period (s): the MAVLink microservices expect one a second
HEARTBEAT_S = 1.0


def clock_us() -> int:
    """The sender's clock (us, monotonic): the time base of ``time_usec`` in LANDING_TARGET and
    of the answers to TIMESYNC, so that an autopilot that synchronises (PX4's
    ``sync_stamp``) maps the frame times onto its own."""
    return time.monotonic_ns() // 1000


#: the network forms of a pymavlink connection string
NETWORK_LINKS = ("udpout", "udpin", "udp", "udpbcast", "tcp", "tcpin")


def check_link(url: str) -> None:
    """A pymavlink connection string that can work, or a ValueError saying why:
    ``udpout:HOST:PORT`` and the other network forms need a host that resolves and a port
    1..65535 (pymavlink took ``udpout:999.1.1.1:1`` and dropped every message, and met
    ``nonsense://x`` with "invalid literal for int()"); anything else must be a device or
    file path that exists (a serial port)."""
    import socket

    kind, colon, rest = url.partition(":")
    if colon and kind in NETWORK_LINKS:
        host, colon, port = rest.rpartition(":")
        if not colon or not port.isdigit() or not 1 <= int(port) <= 65535:
            raise ValueError(f"--mavlink {url}: give {kind}:HOST:PORT with a port 1..65535")
        if host not in ("", "0.0.0.0"):
            try:
                socket.getaddrinfo(host, int(port), type=socket.SOCK_DGRAM)
            except (OSError, UnicodeError):
                raise ValueError(f"--mavlink {url}: the host {host!r} does not resolve") from None
        return
    device = url.split(",")[0]  # a serial device may carry ",BAUD"
    if not os.path.exists(device):
        raise ValueError(
            f"--mavlink {url}: not a link: give one of {', '.join(NETWORK_LINKS)} as "
            "KIND:HOST:PORT (udpout:127.0.0.1:14550) or a serial device that exists"
        )


class LandingTargetSender:
    """Sends LANDING_TARGET messages on a MAVLink link, with a HEARTBEAT each second on its
    own timer (``system_status`` STANDBY until :meth:`activate`, ACTIVE while frames flow,
    POWEROFF at :meth:`close`), and answers TIMESYNC requests on :func:`clock_us`.

    Parameters
    ----------
    url : str
        A pymavlink connection string, e.g. ``udpout:127.0.0.1:14550``.
    camera : PinholeCamera
        The camera, for the angles.
    frame : {"body", "local_ned"}
        The frame of the position fields.
    system, component : int
        MAVLink ids of the sender; by default the vehicle's system 1 and the onboard
        computer component (191).
    """

    def __init__(
        self,
        url: str,
        camera: PinholeCamera = CASPA_VL,
        frame: str = "body",
        system: int = 1,
        component: int = MAV_COMP_ID_ONBOARD_COMPUTER,
    ) -> None:
        if frame not in FRAMES:
            raise ValueError(f"frame {frame!r}: must be one of {', '.join(FRAMES)}")
        os.environ["MAVLINK20"] = "1"  # read by pymavlink when it loads a dialect
        from pymavlink import mavutil

        check_link(url)
        mavutil.set_dialect("common")
        try:
            self.conn = mavutil.mavlink_connection(
                url, source_system=system, source_component=component, dialect="common"
            )
        except (ValueError, OSError) as exc:
            raise ValueError(f"--mavlink {url}: pymavlink cannot open it ({exc})") from None
        self.camera = camera
        self.frame = frame
        self.sent = 0
        self.refused = 0  # detections with a non-finite or out-of-range field, never sent
        self.heartbeats = 0
        self.timesyncs = 0  # TIMESYNC requests answered
        self.state = MAV_STATE_STANDBY
        self._lock = threading.Lock()  # one sender at a time on the link (sequence numbers)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._service, name="mavlink-heartbeat",
                                        daemon=True)  # fmt: skip
        self._thread.start()

    def _heartbeat(self) -> None:
        with self._lock:
            self.conn.mav.heartbeat_send(MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID,
                                         0, 0, self.state)  # fmt: skip
        self.heartbeats += 1

    def _answer(self, msg: Any) -> None:
        """A TIMESYNC request (``tc1 = 0``) is answered with ``tc1`` our time (ns) and
        ``ts1`` the request's: the sender of the request then knows our clock's offset."""
        if msg.get_type() != "TIMESYNC" or msg.tc1 != 0:
            return
        extra = {}
        if hasattr(msg, "target_system"):  # MAVLink 2's extensions: address the requester
            extra = {"target_system": msg.get_srcSystem(),
                     "target_component": msg.get_srcComponent()}  # fmt: skip
        with self._lock:
            self.conn.mav.timesync_send(clock_us() * 1000, msg.ts1, **extra)
        self.timesyncs += 1

    def _service(self) -> None:
        """The link's own thread: a heartbeat every second, and the messages that come back
        read between (TIMESYNC answered, the rest dropped)."""
        due = time.monotonic()
        while not self._stop.is_set():
            if time.monotonic() >= due:
                self._heartbeat()
                due += HEARTBEAT_S
            try:
                msg = self.conn.recv_match(blocking=True, timeout=max(0.0, min(
                    0.1, due - time.monotonic())))  # fmt: skip
            except OSError:  # nobody listening yet (connection refused on UDP): try later
                msg = None
                self._stop.wait(0.05)
            if msg is not None:
                self._answer(msg)

    def activate(self) -> None:
        """Frames are flowing: the heartbeat says ACTIVE."""
        self.state = MAV_STATE_ACTIVE

    def send(
        self,
        det: Detection,
        time_usec: int,
        vehicle_ned: tuple[float, float, float] | None = None,
    ) -> bool:
        """Send the detection (nothing for a frame without one, or one with a non-finite or
        out-of-range field: :func:`landing_target_problem`); returns whether it sent.
        ``time_usec`` is the frame's time on :func:`clock_us`."""
        if not det.detected:
            return False
        f = landing_target_fields(det, time_usec, self.camera, self.frame, vehicle_ned)
        if landing_target_problem(f) is not None:
            self.refused += 1
            return False
        with self._lock:
            self.conn.mav.landing_target_send(
                f["time_usec"], f["target_num"], f["frame"], f["angle_x"], f["angle_y"],
                f["distance"], f["size_x"], f["size_y"], f["x"], f["y"], f["z"], f["q"],
                f["type"], f["position_valid"],
            )  # fmt: skip
        self.sent += 1
        return True

    def close(self) -> None:
        """Stop the timer, say POWEROFF in a last heartbeat, close the link."""
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.state = MAV_STATE_POWEROFF
        try:
            self._heartbeat()
        except OSError:
            pass
        self.conn.close()
