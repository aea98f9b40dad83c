"""``buoyland vision``: red-target detection and the synthetic camera."""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import click

from ..core.files import (
    InputFileError,
)
from ._common import (
    MAX_SEED,
    FiniteRange,
    _fail,
    _imwrite,
    _writable_file,
    _writable_folder,
)
from ._main import main


@main.group(short_help="Red-target vision on frames, synthetic camera.")
def vision() -> None:
    """Red-target vision (chapter 5): detection on frames and a synthetic camera."""


#: the largest camera device number taken (Linux numbers /dev/video devices far below it)
MAX_CAMERA_DEVICE = 1023


def _triple(text: str | None, name: str) -> tuple[float, float, float] | None:
    if text is None:
        return None
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"{name}: {text!r} is not three comma-separated numbers") from None
    if len(vals) != 3:
        raise click.BadParameter(f"{name}: {text!r} needs three values")
    if not all(math.isfinite(v) for v in vals):
        raise click.BadParameter(f"{name}: {text!r}: every value must be a finite number")
    return vals  # type: ignore[return-value]


@vision.command("detect", short_help="Detect the red target in images, videos, a camera.")
@click.argument("sources", nargs=-1, type=click.Path(path_type=Path))
@click.option(
    "--target-diameter",
    type=FiniteRange(min=0, min_open=True, max=100.0),
    default=0.10,
    show_default=True,
    help="Diameter of the red circle (m).",
)
@click.option(
    "--near-far", is_flag=True, help="The ring-with-disc target (1.0 m ring, 0.6 m hole, disc)."
)
@click.option(
    "--camera",
    "camera_arg",
    default=None,
    metavar="N|FILE.toml",
    help="A camera device number to read live, or a TOML with width, height, fx, fy, cx, cy "
    "[, distortion] (the intrinsics); default intrinsics: CASPA VL.",
)
@click.option(
    "--intrinsics",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="The intrinsics TOML when --camera is a device number.",
)
@click.option(
    "--attitude",
    default=None,
    metavar="ROLL,PITCH,YAW",
    help="Vehicle attitude (deg) for the NED compensation of Eq. 5-13.",
)
@click.option(
    "--condition",
    type=click.Choice(["ratio", "sum", "distance", "hsv", "chroma"]),
    default="ratio",
    show_default=True,
    help="Red condition: ratio, sum, distance (Section 5-1-2), hsv, or chroma (added: for "
    "glare on lossless frames).",
)
@click.option(
    "--tests",
    "rules",
    type=click.Choice(["best", "thesis"]),
    default="best",
    show_default=True,
    help="best: the red condition plus a hue limit, the ellipse test and the disc measured by "
    "its coverage (found on H.264, MJPG and mp4v video); thesis: Eq. 5-12's roundness and "
    "Eq. 5-9/5-11 from the mask, no hue limit.",
)
@click.option(
    "--expected-range",
    type=FiniteRange(min=0, min_open=True),
    default=None,
    help="Range to expect (m), e.g. the height above the deck: candidates of another size "
    "are rejected. In a sequence the last accepted range is used after the first fix.",
)
@click.option(
    "--fps",
    type=FiniteRange(min=0, min_open=True, max=10000),
    default=None,
    help="Frame rate of a sequence of still images (gives them times) [default: none].",
)
@click.option(
    "--max-frames",
    type=click.IntRange(min=1, max=10**9),
    default=None,
    help="Stop each video or camera after this many frames.",
)
@click.option("--json", "as_json", is_flag=True, help="One JSON line per frame on stdout.")
@click.option(
    "--jsonl",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write one JSON line per frame to this file.",
)
@click.option(
    "--annotate",
    type=click.Path(path_type=Path),
    default=None,
    help="A folder for annotated copies of the frames, or a video file (.mp4, .avi) to write.",
)
@click.option(
    "--mavlink",
    default=None,
    metavar="URL",
    help="Send LANDING_TARGET for each detection, e.g. udpout:127.0.0.1:14550 (needs the "
    "logs extra: pip install 'buoyland[logs]').",
)
@click.option(
    "--mavlink-frame",
    type=click.Choice(["body", "local_ned"]),
    default="body",
    show_default=True,
    help="body: MAV_FRAME_BODY_FRD (ArduPilot); local_ned: MAV_FRAME_LOCAL_NED (PX4, needs "
    "--attitude and --position).",
)
@click.option(
    "--position",
    default=None,
    metavar="NORTH,EAST,DOWN",
    help="Vehicle local position (m) for --mavlink-frame local_ned.",
)
@click.option(
    "--realtime/--no-realtime",
    default=None,
    help="Pace files at their frame times [default: on when --mavlink sends them to a live "
    "link, off otherwise].",
)
@click.option(
    "--log",
    "log_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="A flight log (ULog, DataFlash, tlog) giving each frame's attitude (and local "
    "position for local_ned), instead of --attitude.",
)
@click.option(
    "--log-instance",
    default=None,
    metavar="N|SYS,COMP",
    help="Where the log holds several: the DataFlash EKF core of XKF1, the tlog system (or "
    "system,component), the ULog topic instance.",
)
@click.option(
    "--log-start",
    type=FiniteRange(),
    default=None,
    help="The log time (s) of the first frame [default: the log's first attitude sample].",
)
def vision_detect(
    sources: tuple[Path, ...],
    target_diameter: float,
    near_far: bool,
    camera_arg: str | None,
    intrinsics: Path | None,
    attitude: str | None,
    condition: str,
    rules: str,
    expected_range: float | None,
    fps: float | None,
    max_frames: int | None,
    as_json: bool,
    jsonl: Path | None,
    annotate: Path | None,
    mavlink: str | None,
    mavlink_frame: str,
    position: str | None,
    realtime: bool | None,
    log_path: Path | None,
    log_start: float | None,
    log_instance: str | None,
) -> None:
    """Detect the red target in each frame of SOURCES (image files, folders of images, video
    files) or of a live camera (--camera N): centre and diameter (px), range and body-axis
    position (m), integrity flags (Section 5-3, with the speed check and target-lost decision
    over a timed sequence). A bad image is reported and the others are processed; the exit
    status is 2 if any failed.

    Frames are handled in RGB order: OpenCV's BGR frames of files, videos and cameras are
    converted as they are read."""
    from ..field.stream import detect_stream

    device = None
    camera_path = intrinsics
    if camera_arg is not None:
        if re.fullmatch(r"\s*[-+]\d+\s*", camera_arg):  # -1: not a file, not a device
            _fail(f"--camera {camera_arg}: a camera device number is 0..{MAX_CAMERA_DEVICE}")
        if camera_arg.strip().isdigit():
            device = int(camera_arg)
            if device > MAX_CAMERA_DEVICE:  # OpenCV takes a C int: a huge one overflowed
                _fail(f"--camera {camera_arg}: a camera device number is 0..{MAX_CAMERA_DEVICE}")
        elif intrinsics is not None:
            _fail("--camera: give a device number with --intrinsics, or the intrinsics alone")
        else:
            camera_path = Path(camera_arg)
    if not sources and device is None:
        _fail("give SOURCES (images, folders, videos) or --camera N")
    att = _triple(attitude, "--attitude")
    pos = _triple(position, "--position")
    if log_path is not None and (att is not None or pos is not None):
        _fail("--log gives the attitude and position of each frame: leave out --attitude and "
              "--position")  # fmt: skip
    unplaced = log_path is None and (att is None or pos is None)
    if mavlink_frame == "local_ned" and mavlink and unplaced:
        _fail("--mavlink-frame local_ned: needs --attitude and --position, or --log (PX4 "
              "takes the target as a point of its local frame)")  # fmt: skip
    if annotate:
        if annotate.suffix.lower() in (".mp4", ".avi", ".mkv", ".mov"):
            _writable_file(annotate, "--annotate")
        else:
            _writable_folder(annotate, "--annotate")
    if jsonl:
        _writable_file(jsonl, "--jsonl")
    try:
        failed = detect_stream(
            [*sources, *([device] if device is not None else [])],
            camera_path=camera_path, near_far=near_far, target_diameter=target_diameter,
            attitude_deg=att, condition=condition, rules=rules, expected_range=expected_range,
            fps=fps, max_frames=max_frames, as_json=as_json, jsonl=jsonl, annotate=annotate,
            mavlink=mavlink, mavlink_frame=mavlink_frame, position=pos, realtime=realtime,
            log=log_path, log_start=log_start, log_instance=log_instance, echo=click.echo,
        )  # fmt: skip
    except (InputFileError, ValueError) as exc:  # VisionInputError, LogInputError included
        _fail(str(exc))
    except KeyboardInterrupt:  # what was done is written; the status says it was stopped
        sys.exit(130)
    if failed:
        sys.exit(2)


@vision.command("render", short_help="Write a synthetic downward-camera frame.")
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("buoyland-out/frame.png"),
    show_default=True,
    help="Image file to write (.png or .jpg).",
)
@click.option(
    "--height",
    type=FiniteRange(min=0.05, max=200),
    default=1.0,
    show_default=True,
    help="Camera height above the deck (m).",
)
@click.option(
    "--offset",
    default="0,0",
    show_default=True,
    metavar="NORTH,EAST",
    help="Camera position relative to the target (m).",
)
@click.option(
    "--attitude",
    default="0,0,0",
    show_default=True,
    metavar="ROLL,PITCH,YAW",
    help="Vehicle attitude (deg).",
)
@click.option("--near-far", is_flag=True, help="Render the ring-with-disc target.")
@click.option("--glints", type=click.IntRange(min=0, max=50), default=0, help="Sun-glint spots.")
@click.option(
    "--distractor", default=None, metavar="NORTH,EAST,SIDE", help="A red square on the deck (m)."
)
@click.option("--seed", type=click.IntRange(min=0, max=MAX_SEED), default=0, show_default=True)
def vision_render(
    out: Path,
    height: float,
    offset: str,
    attitude: str,
    near_far: bool,
    glints: int,
    distractor: str | None,
    seed: int,
) -> None:
    """Write a synthetic downward-camera frame (752 x 480, CASPA VL) and print its truth."""

    import cv2

    from ..vision import Scene, TargetDesign, render, true_relative_position

    if not cv2.haveImageWriter(str(out)):
        _fail(f"--out {out}: not an image file name OpenCV can write (use .png or .jpg)")
    _writable_file(out)
    try:
        n, e = (float(v) for v in offset.split(","))
    except ValueError:
        raise click.BadParameter(f"--offset: {offset!r} is not NORTH,EAST") from None
    if not (math.isfinite(n) and math.isfinite(e)):
        raise click.BadParameter(f"--offset: {offset!r}: both values must be finite numbers")
    att = tuple(math.radians(a) for a in _triple(attitude, "--attitude"))  # type: ignore[union-attr]
    dist = _triple(distractor, "--distractor") or (0.0, 0.0, 0.0)
    target = TargetDesign.near_far() if near_far else TargetDesign()
    img = render(n, e, height, att, Scene(target=target, glints=glints, distractor=dist, seed=seed))  # type: ignore[arg-type]
    out.parent.mkdir(parents=True, exist_ok=True)
    _imwrite(out, cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    truth = true_relative_position(n, e, height, att)  # type: ignore[arg-type]
    click.echo(
        f"wrote {out}; truth (body axes): x {truth[0]:+.4f} y {truth[1]:+.4f} z {truth[2]:+.4f} m"
    )


