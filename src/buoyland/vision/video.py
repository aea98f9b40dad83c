"""Frames from files, folders, videos and cameras, in RGB order, with their times.

OpenCV decodes images and videos to BGR; every frame leaving this module is RGB, the order
:meth:`~.detector.Detector.detect` takes by default. Times: a video's frame ``i`` is at
``i / fps`` of the file; a camera's frame at the monotonic clock when it was read; a still
image at ``i / fps`` when the caller gives ``fps``, else None.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .detector import as_rgb
from .pipeline import MAX_PIXELS, VisionInputError, read_image

__all__ = ["Frame", "VIDEO_SUFFIXES", "IMAGE_SUFFIXES", "frames", "VideoSink"]

VIDEO_SUFFIXES = frozenset({".mp4", ".avi", ".mkv", ".mov", ".m4v", ".webm", ".mpg", ".mpeg"})
IMAGE_SUFFIXES = frozenset({".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm"})


@dataclass
class Frame:
    """One frame: where it came from, its index in that source, its time (s, or None), the
    RGB image, the error that kept it from being read (then ``image`` is None), a camera
    frame's clock (us) and a video's frame rate."""

    source: str
    index: int
    t: float | None
    image: np.ndarray | None
    error: str | None = None
    system_time_us: int | None = None
    fps: float | None = None  # a video's frame rate, from its file


def _video(path: Path, max_frames: int | None) -> Iterator[Frame]:
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise VisionInputError(f"{path}: not a video OpenCV can read")
        fps = float(cap.get(cv2.CAP_PROP_FPS))
        i = 0
        while max_frames is None or i < max_frames:
            ok, bgr = cap.read()
            if not ok:
                break
            t = i / fps if fps > 0 else float(cap.get(cv2.CAP_PROP_POS_MSEC)) / 1e3
            yield Frame(str(path), i, t, as_rgb(bgr, "bgr"), fps=fps if fps > 0 else None)
            i += 1
        if i == 0:
            raise VisionInputError(f"{path}: a video without a frame OpenCV can decode")
    finally:
        cap.release()


def _device(index: int, max_frames: int | None) -> Iterator[Frame]:
    cap = cv2.VideoCapture(index)
    try:
        if not cap.isOpened():
            raise VisionInputError(f"camera {index}: cannot be opened")
        t0 = time.monotonic()
        i = 0
        while max_frames is None or i < max_frames:
            ok, bgr = cap.read()
            now = time.monotonic()
            if not ok:
                break
            yield Frame(f"camera {index}", i, now - t0, as_rgb(bgr, "bgr"),
                        system_time_us=int(now * 1e6))  # fmt: skip
            i += 1
    finally:
        cap.release()


def frames(
    sources: Sequence[str | Path | int],
    fps: float | None = None,
    max_frames: int | None = None,
    max_pixels: int = MAX_PIXELS,
) -> Iterator[Frame]:
    """The frames of ``sources`` in order: image files, folders of images (in natural name
    order: ``frame2`` before ``frame10``), video files (by suffix, :data:`VIDEO_SUFFIXES`)
    and camera device numbers.

    A still image that cannot be read is yielded with its ``error`` (the others go on); a
    video or a camera that cannot be opened raises :class:`VisionInputError`.

    Parameters
    ----------
    sources : sequence
        Paths and device numbers.
    fps : float, optional
        Frame rate of still-image sequences, for their times.
    max_frames : int, optional
        Stop each video or camera after this many frames.
    max_pixels : int
        Larger still images are refused from their header.
    """
    still = 0
    for src in sources:
        if isinstance(src, int):
            yield from _device(src, max_frames)
            continue
        p = Path(src)
        if p.is_dir():
            files = sorted((f for f in p.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES),
                           key=natural_key)  # fmt: skip
            if not files:
                raise VisionInputError(
                    f"{p}: a folder without images ({', '.join(sorted(IMAGE_SUFFIXES))})"
                )
        elif p.suffix.lower() in VIDEO_SUFFIXES:
            if not p.is_file():
                raise VisionInputError(f"{p}: no such file")
            yield from _video(p, max_frames)
            continue
        else:
            files = [p]
        for f in files:
            t = still / fps if fps else None
            try:
                yield Frame(str(f), still, t, read_image(f, max_pixels=max_pixels))
            except VisionInputError as exc:
                yield Frame(str(f), still, t, None, str(exc))
            still += 1


def natural_key(path: Path) -> tuple:
    """A file name's sort key with its runs of digits as numbers: ``frame2.png`` before
    ``frame10.png`` (a camera's numbering without leading zeros)."""
    import re

    return tuple(int(part) if part.isdigit() else part.lower()
                 for part in re.split(r"(\d+)", path.name))  # fmt: skip


class VideoSink:
    """An annotated video written frame by frame (MPEG-4, OpenCV's ``mp4v``), to a temporary
    name of its own beside ``path`` (two runs into one file do not share it) that replaces it
    when :meth:`close` is called without error. A frame of another size than the first is
    resized to it (a video has one size) and counted in :attr:`resized`.

    Parameters
    ----------
    path : Path
        The video to write (.mp4, .avi, .mkv or .mov).
    fps : float
        Its frame rate.
    """

    def __init__(self, path: Path, fps: float) -> None:
        import os

        from ..core.files import temporary_beside

        self.path = Path(path)
        self.fps = fps
        fd, self.tmp = temporary_beside(self.path, f".partial{self.path.suffix}")
        os.close(fd)
        self.writer: cv2.VideoWriter | None = None
        self.size: tuple[int, int] | None = None
        self.resized = 0

    def write(self, rgb: np.ndarray) -> None:
        if self.writer is None:
            h, w = rgb.shape[:2]
            self.size = (w, h)
            fourcc = cv2.VideoWriter_fourcc(*("MJPG" if self.path.suffix == ".avi" else "mp4v"))
            self.writer = cv2.VideoWriter(str(self.tmp), fourcc, self.fps, (w, h))
            if not self.writer.isOpened():
                raise OSError(0, "OpenCV cannot write a video there", str(self.path))
        if (rgb.shape[1], rgb.shape[0]) != self.size:
            rgb = cv2.resize(rgb, self.size, interpolation=cv2.INTER_AREA)
            self.resized += 1
        self.writer.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))

    def close(self, keep: bool = True) -> None:
        """Finish the file; ``keep`` False removes it."""
        import os

        if self.writer is not None:
            self.writer.release()
        if self.tmp.exists():
            if keep:
                os.replace(self.tmp, self.path)
            else:
                self.tmp.unlink()
