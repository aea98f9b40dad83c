"""LANDING_TARGET messages for an autopilot's precision landing, over a pymavlink link.

LANDING_TARGET messages for an autopilot's precision landing, over any link pymavlink opens
(``udpout:HOST:PORT``, ``tcp:HOST:PORT``, a serial device).

What the two open autopilots read (MAVLink developer guide, "Landing Target Protocol"):

* **ArduPilot** (``PLND_ENABLED = 1``, ``PLND_TYPE = 1``, MAVLink companion): the position in
  ``MAV_FRAME_BODY_FRD`` with ``position_valid = 1`` and ``distance`` filled, or, with
  ``position_valid = 0``, the angles. Frame ``body`` sends both.
* **PX4** (``PLD_*`` precision-land and ``LTEST_*`` landing-target-estimator parameters, the
  ``landing_target_estimator`` module running): the position in ``MAV_FRAME_LOCAL_NED``
  only, as a point in the vehicle's local frame; the image-relative fields are ignored.
  Frame ``local_ned`` sends the vehicle's local position (which the caller gives) plus the
  target's NED offset (Eq. 5-13, which needs the attitude).

Fields sent: ``time_usec`` (the frame's time), ``angle_x`` / ``angle_y`` (rad, the ray to the
target centre against the image's x axis, columns, and y axis, rows, lens distortion
removed), ``distance`` (m, slant range), ``size_x`` / ``size_y`` (rad, the target's angular
size), ``x, y, z`` (m, in the frame), ``q`` = identity, ``type`` = vision (other),
``position_valid`` = 1. MAVLink 2 is used: the position fields are its extensions.
"""

from __future__ import annotations

import math
import os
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


class LandingTargetSender:
    """Sends LANDING_TARGET messages on a MAVLink link (and a HEARTBEAT each second, so that
    ground stations and routers see the component).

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

        mavutil.set_dialect("common")
        self.conn = mavutil.mavlink_connection(
            url, source_system=system, source_component=component, dialect="common"
        )
        self.camera = camera
        self.frame = frame
        self.sent = 0
        self.refused = 0  # detections with a non-finite or out-of-range field, never sent
        self._heartbeat_us = -(10**12)

    def send(
        self,
        det: Detection,
        time_usec: int,
        vehicle_ned: tuple[float, float, float] | None = None,
    ) -> bool:
        """Send the detection (nothing for a frame without one, or one with a non-finite or
        out-of-range field: :func:`landing_target_problem`); returns whether it sent."""
        if not det.detected:
            return False
        f = landing_target_fields(det, time_usec, self.camera, self.frame, vehicle_ned)
        if landing_target_problem(f) is not None:
            self.refused += 1
            return False
        if time_usec - self._heartbeat_us >= 1_000_000:
            self.conn.mav.heartbeat_send(18, 8, 0, 0, 0)  # onboard controller, autopilot invalid
            self._heartbeat_us = time_usec
        self.conn.mav.landing_target_send(
            f["time_usec"], f["target_num"], f["frame"], f["angle_x"], f["angle_y"],
            f["distance"], f["size_x"], f["size_y"], f["x"], f["y"], f["z"], f["q"], f["type"],
            f["position_valid"],
        )  # fmt: skip
        self.sent += 1
        return True

    def close(self) -> None:
        self.conn.close()
