"""A labelled corpus of frames through real video encoders, for the detector's tests.

What a camera or an encoder hands the detector is not what the renderer makes: nearly every
codec stores chroma at half resolution in both directions (4:2:0) and quantises it, which
leaves a jagged, smeared edge on a red disc. This corpus renders labelled frames
(:mod:`.render`), writes them as video through real encoders and reads them back through
OpenCV, as ``buoyland vision detect`` does:

* ``h264_hi``, ``h264_lo``: H.264 (libx264, yuv420p) at CRF 18 and CRF 30, through PyAV
  (the ``video`` extra);
* ``mjpg``: Motion-JPEG in AVI, OpenCV's own encoder (what USB webcams send);
* ``mp4v``: MPEG-4 Part 2, OpenCV's FFmpeg writer;
* ``png``: the frames as rendered, for reference.

Cases with the target: ``plain`` (a sharp-edged disc on a sea-green deck, the worst case
for 4:2:0), ``chop`` (short-crested sea texture and sun glints), ``motion`` (4-8 px of
motion blur), ``low_light`` (25-40 % light) and ``beside`` (an orange, pink or brown disc
next to it). Cases without it: ``orange`` (RGB 250, 130, 20), ``pink`` (255, 105, 180),
``brown`` (140, 70, 20), ``square`` (the target's red, 8-15 cm, turned 0-45 deg), ``glare``
(veiling glare and glints) and ``empty``. Heights 0.8-3.5
m (the disc 13-60 px across), attitudes within 6 deg of level, any yaw; the range to expect
is the height within 15 %, as a barometer over the deck gives it. Every frame comes from
its own seed, so the corpus is the same on every machine and needs no files.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .detector import Detector, TargetDesign
from .labelled import LabelledFrame, _in_view, _pixel, draw_view
from .pipeline import CASPA_VL
from .render import Scene, render, true_relative_position

__all__ = ["CODECS", "TARGET_CASES", "EMPTY_CASES", "LOOK_ALIKES", "corpus_frames", "encode",
           "decode", "score_corpus"]  # fmt: skip

CODECS = ("png", "h264_hi", "h264_lo", "mjpg", "mp4v")
TARGET_CASES = ("plain", "chop", "motion", "low_light", "beside")
EMPTY_CASES = ("orange", "pink", "brown", "square", "glare", "empty")
#: the near-red colours a detector must not take for the target (RGB)
LOOK_ALIKES = {"orange": (250, 130, 20), "pink": (255, 105, 180), "brown": (140, 70, 20)}
SEA_GREEN = (46, 139, 87)
_SUFFIX = {"h264_hi": ".mp4", "h264_lo": ".mp4", "mjpg": ".avi", "mp4v": ".mp4"}


@dataclass(frozen=True)
class CorpusFrame:
    """A rendered frame before encoding, with its case and truth."""

    case: str
    image: np.ndarray
    truth_body: np.ndarray
    target_in_view: bool
    expected_range: float


def corpus_frames(per_case: int = 8, seed: int = 0) -> list[CorpusFrame]:
    """``per_case`` rendered frames of every case (module docstring), in case order."""
    cam = CASPA_VL
    out = []
    for ci, case in enumerate((*TARGET_CASES, *EMPTY_CASES)):
        rng = np.random.default_rng(np.random.SeedSequence([seed, 1000 + ci]))
        made = 0
        while made < per_case:
            h, att, n, e, kw = draw_view(rng, 3.5)
            near = 0.12 * h + 0.15
            ang = rng.uniform(0, 2 * math.pi)
            spot = (n + near * math.cos(ang), e + near * math.sin(ang))  # beside the view centre
            target = TargetDesign()
            if case == "plain":
                kw.update(deck=SEA_GREEN, blur=0.0, noise=1.0)
            elif case == "chop":
                kw.update(deck_radius=0.4, chop=12.0, glints=int(rng.integers(4, 10)))
            elif case == "motion":
                kw.update(motion=(float(rng.uniform(4, 8)), float(rng.uniform(0, 180))))
            elif case == "low_light":
                kw.update(light=float(rng.uniform(0.25, 0.40)))
            elif case == "beside":
                name = ("orange", "pink", "brown")[made % 3]
                kw.update(painted=((*_beside(rng, h), 0.10, LOOK_ALIKES[name]),))
            elif case in LOOK_ALIKES:
                target = TargetDesign(disc=0.0)
                kw.update(painted=((*spot, float(rng.uniform(0.08, 0.2)), LOOK_ALIKES[case]),))
            elif case == "square":  # the red of the target, the wrong shape
                target = TargetDesign(disc=0.0)
                kw.update(squares=((*spot, float(rng.uniform(0.08, 0.15)),
                                    float(rng.uniform(0, 45))),))  # fmt: skip
            elif case == "glare":
                target = TargetDesign(disc=0.0)
                kw.update(glare=float(rng.uniform(0.3, 0.45)), glints=int(rng.integers(6, 13)))
            else:
                target = TargetDesign(disc=0.0)
            truth = true_relative_position(n, e, h, att)
            in_view = target.disc > 0 and _in_view(truth, 0.05, cam, margin=4.0)
            if case in TARGET_CASES and not in_view:
                continue
            if case == "beside" and not _in_view(
                true_relative_position(n - kw["painted"][0][0], e - kw["painted"][0][1], h, att),
                0.05, cam, margin=2.0,
            ):  # fmt: skip
                continue
            img = render(n, e, h, att, Scene(target=target, **kw), cam)
            out.append(CorpusFrame(case, img, truth, in_view,
                                   h * float(rng.uniform(0.85, 1.15))))  # fmt: skip
            made += 1
    return out


def _beside(rng: np.random.Generator, h: float) -> tuple[float, float]:
    """A spot 2.5-4 disc diameters from the target's centre, on the deck."""
    d, a = float(rng.uniform(0.25, 0.4)), float(rng.uniform(0, 2 * math.pi))
    return d * math.cos(a), d * math.sin(a)


def encode(images: Sequence[np.ndarray], path: Path, codec: str, fps: float = 10.0) -> None:
    """Write RGB ``images`` as a video through ``codec`` (:data:`CODECS` but ``png``)."""
    hgt, wid = images[0].shape[:2]
    if codec in ("mjpg", "mp4v"):
        four = cv2.VideoWriter_fourcc(*("MJPG" if codec == "mjpg" else "mp4v"))
        writer = cv2.VideoWriter(str(path), four, fps, (wid, hgt))
        if not writer.isOpened():
            raise RuntimeError(f"OpenCV cannot write {codec} to {path}")
        for im in images:
            writer.write(cv2.cvtColor(im, cv2.COLOR_RGB2BGR))
        writer.release()
        return
    try:
        import av
    except ImportError:
        raise ImportError("H.264 needs PyAV: pip install 'buoyland[video]'") from None
    crf = {"h264_hi": "18", "h264_lo": "28"}[codec]
    with av.open(str(path), "w") as box:
        stream = box.add_stream("libx264", rate=int(round(fps)))
        stream.width, stream.height, stream.pix_fmt = wid, hgt, "yuv420p"
        stream.options = {"crf": crf, "preset": "fast"}
        for im in images:
            for packet in stream.encode(av.VideoFrame.from_ndarray(im, format="rgb24")):
                box.mux(packet)
        for packet in stream.encode():
            box.mux(packet)


def decode(path: Path) -> list[np.ndarray]:
    """The frames of a video as OpenCV reads them (``buoyland vision detect``), in RGB."""
    cap = cv2.VideoCapture(str(path))
    out = []
    try:
        while True:
            ok, bgr = cap.read()
            if not ok:
                break
            out.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    finally:
        cap.release()
    return out


def through(codec: str, frames: Sequence[CorpusFrame]) -> list[LabelledFrame]:
    """The frames after ``codec``: encoded, decoded, labelled as they were."""
    images = [f.image for f in frames]
    if codec != "png":
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"corpus{_SUFFIX[codec]}"
            encode(images, path, codec)
            images = decode(path)
        if len(images) != len(frames):
            raise RuntimeError(f"{codec}: {len(images)} frames decoded of {len(frames)}")
    return [LabelledFrame(f.case, i, im, f.truth_body, f.target_in_view, f.expected_range)
            for i, (f, im) in enumerate(zip(frames, images, strict=True))]  # fmt: skip


def score_corpus(
    detector: Detector | None = None,
    codecs: Sequence[str] = CODECS,
    per_case: int = 8,
    seed: int = 0,
    expected_range: bool = True,
) -> dict:
    """Per codec: target frames found (the detection's ray within the disc's radius of the
    truth), false detections (anything else detected, on any frame), the largest centre
    error (px, against the projected centre) and range error of the found, per case too."""
    det = detector or Detector()
    frames = corpus_frames(per_case, seed)
    cam = det.camera
    out: dict = {}
    for codec in codecs:
        rows: dict = {}
        for f in through(codec, frames):
            d = det.detect(f.image, expected_range=f.expected_range if expected_range else None)
            row = rows.setdefault(f.case, {"frames": 0, "with_target": 0, "found": 0,
                                           "false": 0, "centre_px": [], "range": []})  # fmt: skip
            row["frames"] += 1
            row["with_target"] += int(f.target_in_view)
            hit = False
            if d.detected and f.target_in_view and d.body_m is not None:
                b, t = np.array(d.body_m), f.truth_body
                hit = float(np.hypot(*(b[:2] / b[2] - t[:2] / t[2])) * t[2]) <= 0.05
            if hit:
                u, v, _ = _pixel(f.truth_body, cam)
                row["found"] += 1
                row["centre_px"].append(math.hypot(d.center_px[0] - u, d.center_px[1] - v))  # type: ignore[index]
                row["range"].append(abs(float(d.body_m[2]) / float(f.truth_body[2]) - 1))  # type: ignore[index]
            elif d.detected:
                row["false"] += 1
        total = {k: sum(r[k] for r in rows.values()) for k in ("frames", "with_target", "found",
                                                               "false")}  # fmt: skip
        total["centre_px"] = [c for r in rows.values() for c in r["centre_px"]]
        total["range"] = [c for r in rows.values() for c in r["range"]]
        rows["all"] = total
        for r in rows.values():
            r["found_rate"] = r["found"] / r["with_target"] if r["with_target"] else None
            r["centre_px_max"] = max(r.pop("centre_px"), default=None)
            r["range_error_max"] = max(r.pop("range"), default=None)
        out[codec] = rows
    return out
