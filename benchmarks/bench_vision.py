"""The detector on rendered frames (CASPA VL, 752 x 480). Run on demand:

    python benchmarks/bench_vision.py [--frames 200] [--per-case 25] [--video-frames 300]
        [--corpus-per-case 12]

Prints:

* the labelled distractor set (buoyland.vision.labelled): per case, the detection rate, the
  false positives, the detections with the range off by over 15 % and the largest range
  error, for the detector and for the thesis's tests alone (Eq. 5-12 roundness and area, the
  largest passing blob, no expected range: the detector before issue 16, up to the order of
  its candidates);
* a 30 s descent at 10 fps as PNG frames and as an MP4 (mp4v, as OpenCV writes it), and the
  PNG frames with only 4:2:0 chroma subsampling applied: detection rate and range errors;
* the codec corpus (buoyland.vision.corpus: H.264 at CRF 18 and 28, MJPG, mp4v and the
  lossless frames; target cases and near-red look-alikes): per codec, target frames found,
  false detections, the largest centre (px) and range errors, for the default tests and for
  the thesis's (``--tests thesis``), and the time per frame on the decoded corpus;
* the median and 95th-percentile time of Detector.detect at 0.5, 1 and 3 m and for the
  near/far target at 30 m, and the time of one rendered frame.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from buoyland.vision import Detector, Scene, TargetDesign, render, true_relative_position
from buoyland.vision.labelled import CASES, score


def labelled(per_case: int) -> None:
    from buoyland.vision import RedCondition

    thesis = Detector.thesis(max_shape_rms=1e9, shape_floor_px=1e9)  # no ellipse test
    chroma = Detector(condition=RedCondition(kind="chroma", threshold=30.0))
    print(f"labelled distractor set, {per_case} frames a case; per column: found, false "
          "positives, range off > 15 %, largest range error of the found")  # fmt: skip
    names = ("detector (ratio)", "detector (chroma)", "thesis tests alone")
    print(f"  {'case':12}" + "".join(f" {n:>29}" for n in names))
    t0 = time.perf_counter()
    runs = [score(per_case=per_case)]
    wall = time.perf_counter() - t0
    runs += [score(chroma, per_case=per_case), _score_without_range(thesis, per_case)]
    for case in (*CASES, "all"):
        cells = []
        for run in runs:
            r = run[case]
            found = f"{r['found']}/{r['with_target']}" if r["with_target"] else "-"
            err = f"{100 * r['range_error_max']:.1f} %" if r["range_error_max"] is not None else "-"
            cells.append(f"{found:>7} {r['false_positive']:>5} {r['range_off']:>5} {err:>8}")
        print(f"  {case:12}" + "".join(f" {c:>29}" for c in cells))
    print(f"  ({wall:.1f} s for one pass, rendering included)")


def _score_without_range(det: Detector, per_case: int) -> dict:
    """score() with the expected range withheld, as the thesis's detector had none."""
    import buoyland.vision.labelled as lab

    class NoRange:
        def detect(self, img, attitude=None, *, order="rgb", expected_range=None):  # noqa: ANN001
            return det.detect(img, attitude, order=order)

    return lab.score(NoRange(), per_case=per_case)  # type: ignore[arg-type]


def video(n: int, fps: float = 10.0) -> None:
    import math
    import tempfile
    from pathlib import Path

    import cv2

    from buoyland.vision import RedCondition

    chroma = Detector(condition=RedCondition(kind="chroma", threshold=30.0))
    dets = (("ratio", Detector()), ("chroma", chroma))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "descent.mp4"
        w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (752, 480))
        frames, truth = [], []
        for i in range(n):
            t = i / fps
            h = 4.0 - 3.4 * t / (n / fps)
            ne = (0.15 * math.sin(0.3 * t) * h, 0.1 * math.cos(0.2 * t) * h)
            att = (0.05 * math.sin(0.7 * t), 0.04 * math.cos(0.5 * t), 0.3)
            img = render(*ne, h, att, Scene(seed=i))
            frames.append(img)
            truth.append(true_relative_position(*ne, h, att)[2])
            w.write(cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        w.release()
        cap = cv2.VideoCapture(str(path))
        decoded = []
        while True:
            ok, bgr = cap.read()
            if not ok:
                break
            decoded.append(bgr)
        cap.release()

    def chroma420(rgb: np.ndarray) -> np.ndarray:
        y = cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb)
        small = cv2.resize(y[:, :, 1:], (376, 240), interpolation=cv2.INTER_AREA)
        y[:, :, 1:] = cv2.resize(small, (752, 480), interpolation=cv2.INTER_LINEAR)
        return cv2.cvtColor(y, cv2.COLOR_YCrCb2RGB)

    print(f"descent 4 -> 0.6 m, {n} frames at {fps:g} fps")
    z = np.array(truth)
    for name, imgs, order in (("PNG (lossless)", frames, "rgb"),
                              ("4:2:0 chroma only", [chroma420(f) for f in frames], "rgb"),
                              ("MP4 (mp4v)", decoded, "bgr")):  # fmt: skip
        for cname, det in dets:
            rng = np.array([d.range_m if d.detected else np.nan
                            for d in (det.detect(f, order=order) for f in imgs)])  # fmt: skip
            rel = np.abs(rng / z[: len(rng)] - 1)
            print(f"  {name:18} {cname:7} detected {np.isfinite(rng).sum()}/{len(imgs)}, "
                  f"range error mean {100 * np.nanmean(rel):.2f} %, "
                  f"max {100 * np.nanmax(rel):.2f} %")  # fmt: skip


def corpus(per_case: int) -> None:
    from buoyland.vision.corpus import corpus_frames, score_corpus, through

    print(f"codec corpus, {per_case} frames a case; per codec: found/with target, false "
          "detections, largest centre error (px), largest range error")  # fmt: skip
    for name, det in (("best (default)", Detector()), ("thesis", Detector.thesis())):
        t0 = time.perf_counter()
        got = score_corpus(det, per_case=per_case)
        print(f"  {name} ({time.perf_counter() - t0:.1f} s with encoding)")
        for codec, rows in got.items():
            a = rows["all"]
            centre = "-" if a["centre_px_max"] is None else f"{a['centre_px_max']:.2f} px"
            rng = "-" if a["range_error_max"] is None else f"{100 * a['range_error_max']:.2f} %"
            print(f"    {codec:8} {a['found']:>4}/{a['with_target']:<4} false {a['false']:>3}  "
                  f"centre {centre:>8}  range {rng:>7}")  # fmt: skip
    frames = through("mjpg", corpus_frames(per_case))
    for name, det in (("best (default)", Detector()), ("thesis", Detector.thesis())):
        wall, cpu = [], []
        for f in frames:
            w0, c0 = time.perf_counter(), time.process_time()
            det.detect(f.image, expected_range=f.expected_range)
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        w, c = np.array(wall) * 1e3, np.array(cpu) * 1e3
        print(f"  time per decoded 752 x 480 frame, {name}: wall median {np.median(w):.2f} ms, "
              f"p95 {np.percentile(w, 95):.2f} ms; CPU median {np.median(c):.2f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--per-case", type=int, default=25)
    ap.add_argument("--video-frames", type=int, default=300)
    ap.add_argument("--corpus-per-case", type=int, default=12)
    args = ap.parse_args()
    labelled(args.per_case)
    video(args.video_frames)
    corpus(args.corpus_per_case)
    cases = [
        ("circle, 0.5 m", Detector(), render(0.02, -0.01, 0.5, scene=Scene(seed=1))),
        ("circle, 1 m, glints + distractor", Detector(),
         render(0.05, 0.02, 1.0, scene=Scene(seed=2, glints=6, distractor=(0.4, 0.3, 0.12)))),
        ("circle, 3 m", Detector(), render(0.1, 0.1, 3.0, scene=Scene(seed=3))),
        ("near/far ring, 30 m", Detector(target=TargetDesign.near_far()),
         render(1.0, -0.5, 30.0, scene=Scene(target=TargetDesign.near_far(), seed=4))),
    ]  # fmt: skip
    print(f"detection time per 752 x 480 frame ({args.frames} frames each)")
    for name, det, img in cases:
        det.detect(img)
        times = []
        for _ in range(args.frames):
            t0 = time.perf_counter()
            det.detect(img)
            times.append(time.perf_counter() - t0)
        t = np.array(times) * 1e3
        print(f"  {name:34} median {np.median(t):.3f} ms, p95 {np.percentile(t, 95):.3f} ms")
    t0 = time.perf_counter()
    for _ in range(10):
        render(0.0, 0.0, 1.0, scene=Scene())
    print(f"render: {(time.perf_counter() - t0) / 10 * 1e3:.1f} ms per frame")


if __name__ == "__main__":
    main()
