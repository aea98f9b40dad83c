"""Detection time per 752 x 480 frame (CASPA VL), on rendered frames. Run on demand:

    python benchmarks/bench_vision.py [--frames 200]

Prints the median and 95th-percentile time of Detector.detect for the circle target at 0.5, 1
and 3 m, and for the near/far target at 30 m, and the time of one rendered frame.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from buoyland.vision import Detector, Scene, TargetDesign, render


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--frames", type=int, default=200)
    args = ap.parse_args()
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
