"""A labelled set of rendered frames with distractors, for the detector's tests.

A labelled set of rendered frames with distractors, for the detector's tests and
``benchmarks/bench_vision.py``.

Each case is a family of frames drawn from its own seed, so the set is the same on every
machine and needs no image files in the repository:

* ``nominal``: the 10 cm circle alone, noise and blur;
* ``square``: a red square of 8-15 cm beside it, turned 0-45 deg on the deck;
* ``blobs``: two more red blobs, a disc of 25 cm and a 30 x 6 cm bar;
* ``clipped``: the circle cut by the image edge (no detection is correct: its size and
  centre are wrong);
* ``square_only``: a red square and no target (no detection is correct);
* ``glare``: a veiling haze of 30-45 % white;
* ``low_light``: 25-40 % of the nominal light;
* ``glints``: 6-12 sun-glint spots on the sea.

Heights are 0.8-4 m (the circle 15-75 px across), attitudes within 6 deg of level, any yaw.
The detector is told the range to expect as a barometer would give it: the true height with
a 10 % error.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..core.frames import t_nb
from .detector import Detection, Detector, TargetDesign
from .pipeline import BODY_FROM_CAMERA, CASPA_VL, PinholeCamera
from .render import Scene, render, true_relative_position

__all__ = [
    "CASES", "NO_TARGET", "LabelledFrame", "labelled_frames", "on_target", "correct", "score",
]  # fmt: skip

CASES = (
    "nominal", "square", "blobs", "clipped", "square_only", "glare", "low_light", "glints",
)  # fmt: skip
#: cases whose correct answer is "no target"
NO_TARGET = ("clipped", "square_only")


@dataclass(frozen=True)
class LabelledFrame:
    """One frame (RGB) with its truth: the target in body axes (m), whether it is wholly in
    view, and the range the detector is told to expect."""

    case: str
    index: int
    image: np.ndarray
    truth_body: np.ndarray
    target_in_view: bool
    expected_range: float


def _pixel(body: np.ndarray, camera: PinholeCamera) -> tuple[float, float, float]:
    cam = BODY_FROM_CAMERA.T @ body
    return camera.fx * cam[0] / cam[2] + camera.cx, camera.fy * cam[1] / cam[2] + camera.cy, cam[2]


def _in_view(body: np.ndarray, radius_m: float, camera: PinholeCamera, margin: float) -> bool:
    u, v, z = _pixel(body, camera)
    r = camera.fx * radius_m / z
    return bool(
        margin + r <= u <= camera.width - 1 - margin - r
        and margin + r <= v <= camera.height - 1 - margin - r
    )


def draw_view(rng: np.random.Generator, highest: float) -> tuple[float, tuple, float, float, dict]:
    """A camera over the deck as both sets draw it: height 0.8..``highest`` m, roll and
    pitch within 5.7 deg, any yaw, north and east within a quarter of the height, and the
    scene's seed: ``(h, attitude, north, east, scene keywords)``."""
    h = float(rng.uniform(0.8, highest))
    att = (float(rng.uniform(-0.1, 0.1)), float(rng.uniform(-0.1, 0.1)),
           float(rng.uniform(-math.pi, math.pi)))  # fmt: skip
    n, e = (float(v) for v in rng.uniform(-0.25, 0.25, 2) * h)
    return h, att, n, e, {"seed": int(rng.integers(1 << 30)), "deck_radius": 3.0}


def labelled_frames(per_case: int = 12, seed: int = 0) -> Iterator[LabelledFrame]:
    """``per_case`` frames of every case of :data:`CASES`."""
    cam = CASPA_VL
    disc = TargetDesign().disc
    for ci, case in enumerate(CASES):
        rng = np.random.default_rng(np.random.SeedSequence([seed, ci]))
        made = 0
        while made < per_case:
            h, att, n, e, kw = draw_view(rng, 4.0)
            target = TargetDesign()
            near = 0.12 * h + 0.15  # distractors within a few target sizes, on the deck

            def spot(rng: np.random.Generator = rng, near: float = near) -> tuple[float, float]:
                ang = rng.uniform(0, 2 * math.pi)
                return near * math.cos(ang), near * math.sin(ang)

            if case in ("square", "square_only"):
                sn, se = spot()
                kw["squares"] = ((sn, se, float(rng.uniform(0.08, 0.15)),
                                  float(rng.uniform(0, 45))),)  # fmt: skip
                if case == "square_only":
                    target = TargetDesign(disc=0.0)
            elif case == "blobs":
                (an, ae), (bn, be) = spot(), spot()
                kw["discs"] = ((an, ae, 0.25),)
                kw["bars"] = ((bn, be, 0.30, 0.06, float(rng.uniform(0, 180))),)
            elif case == "glare":
                kw["glare"] = float(rng.uniform(0.30, 0.45))
            elif case == "low_light":
                kw["light"] = float(rng.uniform(0.25, 0.40))
            elif case == "glints":
                kw["glints"] = int(rng.integers(6, 13))
            truth = true_relative_position(n, e, h, att)
            if case == "clipped":
                # move the camera so that the circle's centre lies on an image edge
                u, v, _ = _pixel(truth, cam)
                edge_u = float(rng.choice([0.0, cam.width - 1.0]))
                ray = np.array([(edge_u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0])
                ned = t_nb(*att).T @ (BODY_FROM_CAMERA @ ray)
                ned *= h / ned[2]  # the ray's point on the deck plane
                n, e = -float(ned[0]), -float(ned[1])
                truth = true_relative_position(n, e, h, att)
                in_view = False
            else:
                in_view = _in_view(truth, disc / 2, cam, margin=2.0)
                if not in_view and case not in NO_TARGET:
                    continue  # draw again: these cases need the whole circle in view
            img = render(n, e, h, att, Scene(target=target, **kw), cam)
            expected = h * float(1.0 + 0.1 * rng.standard_normal())
            yield LabelledFrame(case, made, img, truth, in_view and target.disc > 0, expected)
            made += 1


def on_target(frame: LabelledFrame, d: Detection) -> bool:
    """The detection is of the target: the ray to its centre passes within the target's
    radius of the true centre (a wrong range scales x and y, not the ray). Anything else
    detected is a false positive."""
    if not d.detected or d.body_m is None or not frame.target_in_view:
        return False
    b, t = np.array(d.body_m), frame.truth_body
    lateral = float(np.hypot(*(b[:2] / b[2] - t[:2] / t[2])) * t[2])
    return lateral <= TargetDesign().disc / 2


def correct(frame: LabelledFrame, d: Detection) -> bool:
    """The target, found with its range within 15 % of the truth. (Veiling glare eats the
    circle's blurred rim: the range comes out long.)"""
    if not on_target(frame, d):
        return False
    return abs(float(d.body_m[2]) / float(frame.truth_body[2]) - 1.0) <= 0.15  # type: ignore[index]


def score(detector: Detector | None = None, per_case: int = 12, seed: int = 0) -> dict:
    """Per case and in all: detection rate (frames with the target in view where it is found
    with its range within 15 %), false positives (detections that are not the target),
    detections of the target with the range off by more than 15 %, and the largest relative
    range error of the correct detections."""
    det = detector or Detector()
    out: dict = {}
    for f in labelled_frames(per_case, seed):
        d = det.detect(f.image, expected_range=f.expected_range)
        row = out.setdefault(f.case, {"frames": 0, "with_target": 0, "found": 0,
                                      "false_positive": 0, "range_off": 0,
                                      "range_error": []})  # fmt: skip
        row["frames"] += 1
        ok = correct(f, d)
        if f.target_in_view:
            row["with_target"] += 1
            row["found"] += int(ok)
            if ok:
                row["range_error"].append(float(d.body_m[2]) / float(f.truth_body[2]) - 1.0)
        if d.detected and not on_target(f, d):
            row["false_positive"] += 1
        elif d.detected and not ok:
            row["range_off"] += 1
    keys = ("frames", "with_target", "found", "false_positive", "range_off")
    total: dict = {k: sum(r[k] for r in out.values()) for k in keys}
    total["range_error"] = [e for r in out.values() for e in r["range_error"]]
    out["all"] = total
    for r in out.values():
        r["detection_rate"] = r["found"] / r["with_target"] if r["with_target"] else None
        errs = np.abs(r.pop("range_error"))
        r["range_error_max"] = float(errs.max()) if errs.size else None
    return out
