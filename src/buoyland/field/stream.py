"""The detector over a stream of frames: integrity monitor, log attitude, MAVLink output.

``buoyland vision detect``: the detector over a stream of frames, with the integrity
monitor, JSON lines, an annotated video or folder, and LANDING_TARGET messages.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..core.files import read_toml, strict_json, temporary_beside
from ..io.logs import read_trajectory
from ..vision.detector import Detection, Detector, IntegrityMonitor, TargetDesign
from ..vision.pipeline import (
    CASPA_VL,
    MAX_PIXELS,
    PinholeCamera,
    RedCondition,
    VisionInputError,
    write_image,
)
from ..vision.video import VideoSink, frames
from .mavlink import LandingTargetSender, clock_us, detection_problem

__all__ = ["read_camera", "annotate_frame", "detect_stream"]

#: a sequence reuses its last accepted range as the expected range for this long (s)
EXPECT_FOR_S = 1.0


#: the keys of a camera file, and the type each must be
CAMERA_KEYS = {"width": int, "height": int, "fx": float, "fy": float, "cx": float, "cy": float,
               "distortion": list}  # fmt: skip


def read_camera(path: Path) -> PinholeCamera:
    """Camera intrinsics from a TOML file (width, height, fx, fy, cx, cy [, distortion]),
    checked like a config: every key known, width and height integers, the others finite
    numbers (a string "470" or a boolean true is refused, not converted)."""
    d = read_toml(path)

    def bad(key: str, rule: str) -> VisionInputError:
        return VisionInputError(f"{path}: {key}: {rule}, got {d[key]!r}")

    unknown = sorted(set(d) - set(CAMERA_KEYS))
    if unknown:
        raise VisionInputError(f"{path}: unknown key {unknown[0]!r}: a camera file has "
                               f"{', '.join(CAMERA_KEYS)}")  # fmt: skip
    missing = [k for k in CAMERA_KEYS if k != "distortion" and k not in d]
    if missing:
        raise VisionInputError(f"{path}: not a camera file: {missing[0]} is missing (width, "
                               "height, fx, fy, cx, cy)")  # fmt: skip
    for key, kind in CAMERA_KEYS.items():
        if key not in d:
            continue
        v = d[key]
        if kind is int and (isinstance(v, bool) or not isinstance(v, int)):
            raise bad(key, "must be a whole number of pixels")
        if kind is float and (isinstance(v, bool) or not isinstance(v, int | float)
                              or not math.isfinite(v)):  # fmt: skip
            raise bad(key, "must be a finite number")
        if kind is list and (not isinstance(v, list) or any(
                isinstance(c, bool) or not isinstance(c, int | float) or not math.isfinite(c)
                for c in v)):  # fmt: skip
            raise bad(key, "must be a list of finite numbers")
    try:
        return PinholeCamera(
            d["width"], d["height"], float(d["fx"]), float(d["fy"]), float(d["cx"]),
            float(d["cy"]), tuple(float(c) for c in d.get("distortion", ())),
        )  # fmt: skip
    except VisionInputError as exc:
        raise VisionInputError(f"{path}: {exc}") from None


def annotate_frame(rgb: np.ndarray, det: Detection, accepted: bool | None = None) -> np.ndarray:
    """A copy of the frame with the detection drawn: green when accepted, orange when the
    integrity monitor rejected it."""
    out = rgb.copy()
    if det.detected and det.center_px is not None:
        colour = (0, 220, 0) if accepted in (None, True) else (255, 140, 0)
        c = (int(round(det.center_px[0])), int(round(det.center_px[1])))
        cv2.circle(out, c, max(1, int(round((det.diameter_px or 2) / 2))), colour, 2)
        cv2.drawMarker(out, c, colour, cv2.MARKER_CROSS, 12, 2)
        cv2.putText(out, f"{det.range_m:.2f} m", (c[0] + 8, c[1] - 8), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5, colour, 1, cv2.LINE_AA)  # fmt: skip
    return out


def detect_stream(
    sources: Sequence[Path | int],
    *,
    camera_path: Path | None = None,
    near_far: bool = False,
    target_diameter: float = 0.10,
    attitude_deg: tuple[float, float, float] | None = None,
    condition: str = "ratio",
    rules: str = "best",
    expected_range: float | None = None,
    fps: float | None = None,
    max_frames: int | None = None,
    as_json: bool = False,
    jsonl: Path | None = None,
    annotate: Path | None = None,
    mavlink: str | None = None,
    mavlink_frame: str = "body",
    position: tuple[float, float, float] | None = None,
    realtime: bool | None = None,
    log: Path | None = None,
    log_start: float | None = None,
    log_instance: str | None = None,
    echo: Callable[..., Any] = print,
) -> int:
    """Run the detector over ``sources``; returns the number of frames that could not be
    read. Outputs are written through temporary names and renamed at the end (also when
    the stream is stopped with Ctrl-C: the frames done are kept, and KeyboardInterrupt is
    raised again after).

    ``realtime`` None: files are paced at their frame times when they go to a live
    ``mavlink`` link (an autopilot takes a burst of targets as a jump), and read as fast as
    they can be otherwise. LANDING_TARGET's ``time_usec`` is the frame's time on the sender's
    clock (:func:`~.mavlink.clock_us`): a camera's capture instant, a file's first frame at
    the moment it was read plus the frame's own time."""
    cam = CASPA_VL if camera_path is None else read_camera(camera_path)
    target = TargetDesign.near_far() if near_far else TargetDesign(disc=target_diameter)
    threshold = {"ratio": 1.8, "sum": 0.9, "distance": 150.0, "hsv": 0.0, "chroma": 30.0}
    red = RedCondition(kind=condition, threshold=threshold[condition])
    if rules == "thesis":
        det = Detector.thesis(target=target, camera=cam, condition=red)
    else:
        det = Detector(target=target, camera=cam, condition=red)
    att = tuple(math.radians(a) for a in attitude_deg) if attitude_deg else None
    traj = None
    if log is not None:  # the attitude (and local position) of each frame from a flight log
        traj = read_trajectory(log, position=mavlink_frame == "local_ned" and bool(mavlink),
                               instance=log_instance)  # fmt: skip
        log_start = float(traj.t[0]) if log_start is None else log_start
        echo(f"{log}: attitude over {traj.t[0]:.2f}..{traj.t[-1]:.2f} s of the log; "
             f"frame 0 at {log_start:.2f} s", err=True)  # fmt: skip
    if realtime is None:
        realtime = bool(mavlink) and any(not isinstance(s_, int) for s_ in sources)
        if realtime:
            echo("pacing the files at their frame times for the MAVLink link (--no-realtime to "
                 "send them as fast as they are read)", err=True)  # fmt: skip
    sender = None
    if mavlink:
        try:
            sender = LandingTargetSender(mavlink, cam, mavlink_frame)
        except ImportError:
            raise VisionInputError(
                "--mavlink needs pymavlink: pip install 'buoyland[logs]'"
            ) from None
    video_out = annotate is not None and annotate.suffix.lower() in (".mp4", ".avi", ".mkv", ".mov")
    folder_out = annotate if annotate is not None and not video_out else None
    if folder_out is not None:
        folder_out.mkdir(parents=True, exist_ok=True)
    sink: VideoSink | None = None
    monitor = IntegrityMonitor()
    failed = 0
    ok = interrupted = False
    done = 0
    out = None
    if jsonl is not None:  # written as it goes under a name of its own, renamed at the end
        fd, out_tmp = temporary_beside(jsonl, ".partial")
        out = os.fdopen(fd, "w", encoding="utf-8")
    written: set[str] = set()  # annotated file names of this run: two inputs named alike
    first_t: float | None = None
    first_us: int | None = None  # the sender's clock at the first timed frame
    try:
        for fr in frames(sources, fps=fps, max_frames=max_frames,
                         max_pixels=max(MAX_PIXELS, 64 * cam.width * cam.height)):  # fmt: skip
            if fr.error is not None:
                failed += 1
                echo(f"buoyland: error: {fr.error}", err=True)
                continue
            assert fr.image is not None
            if sender is not None:
                sender.activate()
            if fr.t is not None and first_t is None:  # the file's time on the sender's clock
                first_t, first_us = fr.t, clock_us()
            if realtime and fr.t is not None:
                wait = (fr.t - first_t) - (clock_us() - first_us) / 1e6  # type: ignore[operator]
                if wait > 0:
                    time.sleep(wait)
            expect = expected_range
            last = monitor.last
            if fr.t is not None and last is not None and fr.t - last[0] <= EXPECT_FOR_S:
                expect = float(last[1][2])  # the last accepted range
            frame_att, frame_pos = att, position
            if traj is not None:
                lt = (log_start or 0.0) + (fr.t or 0.0)
                frame_att = traj.attitude_at(lt)  # type: ignore[assignment]
                frame_pos = traj.position_at(lt) if traj.position is not None else None
            res = det.detect(fr.image, frame_att, expected_range=expect)  # type: ignore[arg-type]
            used_pos = frame_pos if mavlink_frame == "local_ned" else None
            problem = detection_problem(res, frame_att, used_pos)
            if problem is not None:  # never accepted, never sent (nor fed to the monitor)
                accepted: bool | None = False
            else:
                accepted = monitor.update(fr.t, res) if fr.t is not None else None
            rec = {"source": fr.source, "frame": fr.index, "t_s": fr.t, **res.as_dict(),
                   "accepted": accepted}  # fmt: skip
            if problem is not None:
                rec["refused"] = problem
            if traj is not None:
                rec["attitude_rad"] = frame_att
                rec["position_m"] = frame_pos
            line = strict_json(rec, indent=None)
            done += 1
            if out is not None:
                out.write(line + "\n")
                out.flush()
            if as_json:
                echo(line)
            elif res.detected:
                x, y, _ = res.body_m  # type: ignore[misc]
                where = fr.source
                if fr.t is not None:
                    where += f" frame {fr.index} ({fr.t:.2f} s)"
                echo(
                    f"{where}: {res.feature} at ({res.center_px[0]:.1f}, "  # type: ignore[index]
                    f"{res.center_px[1]:.1f}) px, diameter {res.diameter_px:.1f} px, range "  # type: ignore[index]
                    f"{res.range_m:.3f} m, body x {x:+.3f} y {y:+.3f} m"
                    + ("" if res.flags.get("shape_resolved", True) else " (too small to tell "
                       "a circle from a square)")
                    + ("" if accepted in (None, True) else f" (refused: {problem})" if problem
                       else " (rejected by the integrity monitor)")
                )  # fmt: skip
            else:
                echo(f"{fr.source}" + (f" frame {fr.index}" if fr.t is not None else "")
                     + f": no target ({res.flags})")  # fmt: skip
            ready = mavlink_frame == "body" or (res.ned_m is not None and frame_pos is not None)
            if sender is not None and accepted in (None, True) and ready:
                if fr.system_time_us is not None:  # a camera: stamped on clock_us at capture
                    t_us = fr.system_time_us
                elif fr.t is not None:  # a file: its first frame when it was read, then its times
                    t_us = first_us + int(round((fr.t - first_t) * 1e6))  # type: ignore[operator]
                else:  # a still image: when it was read
                    t_us = clock_us()
                sender.send(res, t_us, frame_pos)
            if annotate is not None:
                img = annotate_frame(fr.image, res, accepted)
                if folder_out is not None:
                    stem = Path(fr.source).stem + (f"_{fr.index:05d}" if fr.t is not None else "")
                    base, n_ = stem, 1
                    while stem in written:  # a.png from two folders: a_annotated, a_2_...
                        n_ += 1
                        stem = f"{base}_{n_}"
                    written.add(stem)
                    write_image(folder_out / f"{stem}_annotated.png",
                                cv2.cvtColor(img, cv2.COLOR_RGB2BGR))  # fmt: skip
                else:
                    if sink is None:
                        sink = VideoSink(annotate, fps or fr.fps or 10.0)
                    sink.write(img)
        ok = True
    except KeyboardInterrupt:
        echo(f"stopped after {done} frames; keeping what was done", err=True)
        ok = interrupted = True
    finally:
        if sink is not None:
            sink.close(keep=ok)
        if sender is not None:
            sender.close()
        if out is not None:
            out.close()
            if ok and done > 0:  # a run whose every input failed writes nothing
                os.replace(out_tmp, jsonl)  # type: ignore[arg-type]
            else:
                out_tmp.unlink(missing_ok=True)
    if sink is not None and sink.resized:
        echo(f"{sink.resized} frames of another size than the first were resized to "
             f"{sink.size[0]} x {sink.size[1]} in {annotate}", err=True)  # type: ignore[index]
    if sender is not None:
        echo(f"sent {sender.sent} LANDING_TARGET messages to {mavlink}", err=True)
    if interrupted:  # the work is kept; the caller still learns it was stopped
        raise KeyboardInterrupt
    return failed
