"""Target detection with the integrity monitor (Section 5-3), for a near and far target.

Target detection with the integrity monitor (Section 5-3) and a target for near and far
(Section 2-3).

The default target is the thesis's single red circle (10 cm). :class:`TargetDesign` also
describes the ring-with-inner-disc target Section 2-3 suggests: a red ring (outer diameter
``ring_outer``, hole ``ring_inner``) around a small red disc. The detector uses the feature
whose size suits the view: the ring while it lies wholly inside the image (far, the larger
feature is the more accurate), the disc when the ring is cut by the image edges or too large
(near), and the disc alone if the ring is not seen.

Per frame (Fig. 5-2): candidates are the red blobs larger than ``min_area``; a candidate passes
if its roundness score (Eq. 5-12, divided by the radius to be scale-free) is below
``max_roundness``. The thesis tests the largest blob only; here the largest blob that passes is
taken, so that a larger red object beside the target does not hide it. Over a sequence,
:class:`IntegrityMonitor` adds the maximum-speed check between consecutive measurements and the
target-lost decision after N consecutive frames without a measurement (Section 2-3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from ..core.frames import t_nb
from .pipeline import (
    CASPA_VL,
    Blob,
    Coverage,
    PinholeCamera,
    RedCondition,
    VisionInputError,
    blob_hue,
    check_image,
    coverage_measure,
    find_blobs,
    red_mask,
    relative_position,
)

__all__ = ["TargetDesign", "Detection", "Detector", "IntegrityMonitor", "ORDERS", "as_rgb"]


def _camera_for(cam: PinholeCamera, width: int, height: int) -> PinholeCamera | None:
    """The camera of a ``width`` x ``height`` frame: ``cam`` itself at its own size; the same
    camera with its intrinsics scaled by the resolution for a resized frame of the same
    aspect (within 1 %); None for a frame of another aspect, whose positions would be wrong
    (a 2x-scaled frame read with the unscaled camera gave half the range)."""
    if (width, height) == (cam.width, cam.height):
        return cam
    sx, sy = width / cam.width, height / cam.height
    if abs(sx / sy - 1.0) > 0.01:
        return None
    return PinholeCamera(width, height, cam.fx * sx, cam.fy * sy, (cam.cx + 0.5) * sx - 0.5,
                         (cam.cy + 0.5) * sy - 0.5, cam.distortion)  # fmt: skip


@dataclass(frozen=True)
class TargetDesign:
    """The target: a red disc of ``disc`` m, and optionally a red ring around it.

    Parameters
    ----------
    disc : float
        Diameter of the central disc (m); the thesis's circle is 0.10 m; 0 for a rendered
        scene without the target (a :class:`Detector` needs a disc).
    ring_outer, ring_inner : float
        Outer and inner diameter of the ring (m); ``ring_outer = 0`` means no ring.
    """

    disc: float = 0.10
    ring_outer: float = 0.0
    ring_inner: float = 0.0

    def __post_init__(self) -> None:
        for name in ("disc", "ring_outer", "ring_inner"):
            v = getattr(self, name)
            ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            if not ok or v < 0:
                raise VisionInputError(
                    f"target {name}: must be a finite number >= 0 (m), got {v!r}"
                )
        if self.ring_outer and not self.disc < self.ring_inner < self.ring_outer:
            raise VisionInputError(
                f"target ring: needs disc < ring_inner < ring_outer, got {self.disc:g}, "
                f"{self.ring_inner:g}, {self.ring_outer:g} m"
            )

    @classmethod
    def near_far(cls) -> TargetDesign:
        """The near/far target: a 10 cm disc inside a 1.0 m ring with a 0.6 m hole."""
        return cls(disc=0.10, ring_outer=1.0, ring_inner=0.6)


@dataclass
class Detection:
    """One frame's result (JSON-ready through :meth:`as_dict`)."""

    detected: bool
    feature: str = ""
    center_px: tuple[float, float] | None = None
    diameter_px: float | None = None
    range_m: float | None = None
    body_m: tuple[float, float, float] | None = None
    ned_m: tuple[float, float, float] | None = None
    flags: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        body = self.body_m if self.body_m is not None else (None, None, None)
        return {
            "detected": self.detected,
            "feature": self.feature,
            "center_px": self.center_px,
            "diameter_px": self.diameter_px,
            "range_m": self.range_m,
            "x_body_m": body[0],
            "y_body_m": body[1],
            "z_body_m": body[2],
            "ned_m": self.ned_m,
            "integrity": self.flags,
        }


#: the colour orders a frame can come in: ``"rgb"`` (buoyland's images, Pillow, matplotlib)
#: or ``"bgr"`` (OpenCV's ``imread`` and ``VideoCapture``)
ORDERS = ("rgb", "bgr")
#: a square's outline RMS distance from its fitted ellipse, relative to the radius (measured
#: on rendered frames, 0.11-0.12 at 8-70 px across and 0-45 deg of turn)
SQUARE_SHAPE_RMS = 0.11
#: a regular polygon of 5-12 sides (:data:`~.pipeline.CORNER_HARMONICS`) is refused where its
#: corners' harmonic is over CORNER_FLOOR_PX (px) and CORNER_REL of the radius, and over
#: CORNER_COHERENCE of the outline's whole error (as the amplitude sqrt(2) x RMS of one
#: harmonic). Measured on red polygons drawn at 4x, reduced, and through every corpus codec
#: (10-80 px across): pentagons and hexagons over 10 px in radius at 0.68 and more, octagons
#: over 20 px over 0.6; the corpus's 327 target discs (12 frames a case) at most 0.55. A
#: decagon passes half the time, a 12-gon always: to this camera they are discs. Under
#: CORNER_MIN_RADIUS_PX (px) the pixels' own steps are the corners: a 7.6 px disc (the target
#: at 8 m) was refused
CORNER_FLOOR_PX, CORNER_REL, CORNER_COHERENCE = 0.3, 0.02, 0.6
CORNER_MIN_RADIUS_PX = 8.0


def as_rgb(img: np.ndarray, order: str) -> np.ndarray:
    """``img`` in RGB order, from a frame in ``order`` (:data:`ORDERS`); checked like any
    frame (:func:`~.pipeline.check_image`)."""
    if order not in ORDERS:
        raise VisionInputError(
            f"colour order {order!r}: must be 'rgb' or 'bgr' (OpenCV's imread and "
            "VideoCapture give 'bgr')"
        )
    frame = check_image(img)
    return np.ascontiguousarray(frame[:, :, ::-1]) if order == "bgr" else frame


@dataclass(frozen=True)
class Detector:
    """Red-target detection and relative position, frame by frame.

    A candidate blob is the target when it passes the thesis's tests (area, Eq. 5-12
    roundness, not cut by the image edge) and two more: its outline is an ellipse (a circle
    seen at an angle; ``shape_rms`` within ``max_shape_rms`` of the radius, or
    ``shape_floor_px`` for small blobs), and, when the caller knows the range to expect (the
    height above the deck), the range its size gives is within ``range_tolerance`` of it. Of
    the candidates that pass, the most circle-like is taken (the ring before the disc for the
    near/far target).

    Parameters
    ----------
    target : TargetDesign
        The target.
    camera : PinholeCamera
        The camera model.
    condition : RedCondition
        The red test.
    min_area : float
        Area threshold th_A (pixels).
    max_roundness : float
        Roundness threshold th_R, relative to the radius.
    mount : (3, 3) array, optional
        Camera mounting rotation R^CB (Eq. 5-13).
    max_shape_rms : float
        Largest RMS distance of the outline from its fitted ellipse, relative to the radius.
        Measured on the corpus (:mod:`.corpus`) from the half-coverage outline: 0.007-0.044
        for the disc through every codec but a dark frame through H.264 at CRF 30 (up to
        0.073), 0.088-0.110 for a square at any size and turn; the mask's outline on
        rendered frames (:meth:`thesis`, limit 0.05): 0.01-0.04 and 0.11-0.12.
    shape_floor_px : float
        The same limit in pixels for small blobs, where pixelisation dominates (0.2-0.3 px
        for the circle). Below about 5.5 px radius (11 px across) a square cannot be told from
        a circle; such detections carry ``shape_resolved = False``.
    range_tolerance : float
        Relative tolerance of the range check against ``expected_range``.
    shape : {"ellipse", "thesis"}
        ``thesis``: Eq. 5-12's roundness (the outline's perimeter against the extent) within
        ``max_roundness``, then the ellipse test, and the disc measured from its mask (Eq.
        5-9 diameter, Eq. 5-11 centre). ``ellipse``: the ellipse test alone, and the disc
        measured by its coverage (:func:`~.pipeline.coverage_measure`). A codec's 4:2:0
        chroma leaves a jagged edge on the red mask: a 120 px disc's perimeter reads 435 px
        against 396 px, so Eq. 5-12 gives 0.12-0.16 and fails, while the ellipse's residual,
        an average over the outline, stays at 0.007-0.036 of the radius (measured,
        ``docs/commands/vision.md``).
    """

    target: TargetDesign = TargetDesign()
    camera: PinholeCamera = CASPA_VL
    condition: RedCondition = RedCondition()
    min_area: float = 12.0
    max_roundness: float = 0.12
    mount: np.ndarray | None = None
    max_shape_rms: float = 0.08
    shape_floor_px: float = 0.6
    range_tolerance: float = 0.35
    shape: str = "ellipse"

    @classmethod
    def thesis(cls, **kwargs: Any) -> Detector:
        """The thesis's tests (Section 5-1): the red condition without the hue limit, Eq.
        5-12's roundness, the disc measured from its mask; the ellipse test stays (it
        rejects squares, which Eq. 5-12 passes)."""
        import dataclasses

        cond = kwargs.pop("condition", RedCondition())
        kwargs.setdefault("max_shape_rms", 0.05)
        return cls(condition=dataclasses.replace(cond, max_hue=None), shape="thesis", **kwargs)

    def __post_init__(self) -> None:
        if self.shape not in ("ellipse", "thesis"):
            raise VisionInputError(f"detector shape {self.shape!r}: must be 'ellipse' or "
                                   "'thesis'")  # fmt: skip
        if not self.target.disc > 0:
            raise VisionInputError("target disc: a detector needs a disc diameter > 0 (m)")
        for name in ("max_shape_rms", "shape_floor_px", "range_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise VisionInputError(f"detector {name}: must be a finite number > 0, got {v!r}")

    def _round(self, b: Blob) -> bool:
        if b.touches_edge:
            return False
        return self.shape == "ellipse" or b.roundness_rel <= self.max_roundness

    def _shape_ok(self, b: Blob | Coverage) -> bool:
        if b.shape_rms > max(self.shape_floor_px, self.max_shape_rms * b.ellipse_radius):
            return False
        # a regular polygon's corners: one harmonic of the outline's error, large and
        # carrying most of it (CORNER_COHERENCE), where a disc's error is spread
        corner = b.corner_amp
        return not (b.ellipse_radius >= CORNER_MIN_RADIUS_PX
                    and corner > max(CORNER_FLOOR_PX, CORNER_REL * b.ellipse_radius)
                    and corner > CORNER_COHERENCE * math.sqrt(2.0) * b.shape_rms)

    def _condition(self, rgb: np.ndarray) -> RedCondition:
        """The red test for this frame: in a dark frame (low light, a closed iris) the
        minimum red level follows the frame's brightness, since the ratio tests do not
        depend on it (red at 25 % light is 51 grey levels, under the nominal 60)."""
        import dataclasses

        c = self.condition
        if c.kind == "hsv":
            return c
        small = cv2.resize(rgb, (max(1, rgb.shape[1] // 4), max(1, rgb.shape[0] // 4)),
                           interpolation=cv2.INTER_NEAREST)  # fmt: skip
        r, g, b = cv2.split(small)
        bright = cv2.max(cv2.max(r, g), b).ravel()  # every 16th pixel's brightest channel
        cum = np.cumsum(np.bincount(bright, minlength=256))
        p99 = float(np.searchsorted(cum, 0.995 * cum[-1]))  # its 99.5th percentile
        floor = 0.45 * p99
        return dataclasses.replace(c, min_red=int(floor)) if floor < c.min_red else c

    def detect(
        self,
        img: np.ndarray,
        attitude: tuple[float, float, float] | None = None,
        *,
        order: str = "rgb",
        expected_range: float | None = None,
    ) -> Detection:
        """Detect the target in one frame.

        Parameters
        ----------
        img : (H, W, 3) uint8 array
            The frame.
        attitude : (roll, pitch, yaw), optional
            Vehicle attitude (rad); adds the NED relative position of Eq. 5-13.
        order : {"rgb", "bgr"}
            The frame's colour order. Frames from OpenCV (``cv2.imread``,
            ``cv2.VideoCapture``) are ``"bgr"``; read as RGB, the red target is blue and
            the sea's blue passes the red test.
        expected_range : float, optional
            The range (m) to expect, for example the height above the deck; candidates
            whose size gives a range off by more than ``range_tolerance`` are rejected.
        """
        rgb = as_rgb(img, order)
        camera = _camera_for(self.camera, rgb.shape[1], rgb.shape[0])
        if camera is None:  # another camera's frame: no position can be right
            return Detection(False, flags={"blobs": 0, "area_ok": False, "round_ok": False,
                                           "rejected": 0, "image_size": False})  # fmt: skip
        if expected_range is not None and not (math.isfinite(expected_range)
                                               and expected_range > 0):  # fmt: skip
            raise VisionInputError(f"expected_range: must be > 0 (m), got {expected_range!r}")
        cond = self._condition(rgb)
        mask = red_mask(rgb, cond)
        big = find_blobs(mask, min_area=self.min_area)
        flags: dict[str, Any] = {
            "blobs": len(big), "area_ok": bool(big), "round_ok": False, "shape_ok": False,
            "range_ok": None, "rejected": 0,
        }  # fmt: skip
        if cond.min_red != self.condition.min_red:
            flags["min_red"] = cond.min_red
        t = self.target
        f = 0.5 * (camera.fx + camera.fy)

        measured: dict[int, Coverage] = {}

        def passing(blobs: list[Blob], size: float, ring: bool) -> list[Blob]:
            out = []
            for b in blobs:
                if not self._round(b):
                    continue
                flags["round_ok"] = True
                if cond.max_hue is not None and cond.kind != "hsv":
                    if blob_hue(rgb, mask, b) > cond.max_hue:
                        continue
                    flags["hue_ok"] = True
                m = None
                if not ring and self.shape == "ellipse":
                    m = coverage_measure(rgb, mask, b)
                    if m is not None:
                        measured[id(b)] = m
                if not self._shape_ok(b if m is None else m):
                    continue
                flags["shape_ok"] = True
                if expected_range is not None:
                    d = b.diameter_extent if ring else (b.diameter_area if m is None
                                                        else m.diameter)  # fmt: skip
                    ok = abs(math.log(f * size / d / expected_range)) <= math.log1p(
                        self.range_tolerance
                    )
                    flags["range_ok"] = bool(ok or flags["range_ok"])
                    if not ok:
                        continue
                out.append(b)
            def score(b: Blob) -> float:
                m = measured.get(id(b), b)
                return m.shape_rms / max(m.ellipse_radius, 1e-9)

            return sorted(out, key=score)

        chosen, feature, size = None, "", 0.0
        if t.ring_outer > 0:
            rings = passing([b for b in big if b.filled < 0.85], t.ring_outer, True)
            if rings:
                chosen, feature, size = rings[0], "ring", t.ring_outer
        if chosen is None:
            discs = passing([b for b in big if b.filled >= 0.85], t.disc, False)
            if discs:
                chosen, feature, size = discs[0], "disc" if t.ring_outer > 0 else "circle", t.disc
        flags["rejected"] = len(big) - (1 if chosen else 0)
        if chosen is None:
            return Detection(False, flags=flags)
        flags["round_ok"] = flags["shape_ok"] = True
        flags["roundness"] = chosen.roundness_rel
        outline = measured.get(id(chosen), chosen)
        flags["shape_rms_rel"] = outline.shape_rms / max(outline.ellipse_radius, 1e-9)
        # would a square of this size have failed the shape test?
        flags["shape_resolved"] = SQUARE_SHAPE_RMS * outline.ellipse_radius > self.shape_floor_px
        diameter = chosen.diameter_extent if feature == "ring" else chosen.diameter_area
        centre = chosen.center
        if feature != "ring" and self.shape == "ellipse":
            flags["coverage"] = id(chosen) in measured
            if id(chosen) in measured:
                diameter, centre = measured[id(chosen)].diameter, measured[id(chosen)].centre
        rel = relative_position(centre, diameter, size, camera, self.mount)
        ned = None
        if attitude is not None:
            ned = tuple(float(v) for v in t_nb(*attitude).T @ rel.body)
        return Detection(True, feature, centre, float(diameter), rel.range,
                         tuple(float(v) for v in rel.body), ned, flags)  # fmt: skip


@dataclass
class IntegrityMonitor:
    """Sequence checks of Section 5-3 and Section 2-3: maximum speed between consecutive
    measurements and the target-lost decision after ``lost_after`` frames without one.

    Parameters
    ----------
    max_speed : float
        Largest speed (m/s) the airframe can fly; a faster apparent motion is rejected.
    lost_after : int
        Consecutive frames without a measurement after which the target is lost.
    """

    max_speed: float = 8.0
    lost_after: int = 10
    missing: int = field(default=0, init=False)
    last: tuple[float, np.ndarray] | None = field(default=None, init=False)

    @property
    def lost(self) -> bool:
        return self.missing >= self.lost_after

    def update(self, t: float, detection: Detection) -> bool:
        """Accept or reject one frame's detection at time ``t`` (s); returns acceptance."""
        ok = detection.detected and detection.body_m is not None
        if ok and self.last is not None:
            t0, p0 = self.last
            dt = t - t0
            speed = (
                float(np.linalg.norm(np.array(detection.body_m) - p0) / dt) if dt > 0 else math.inf
            )
            detection.flags["speed_mps"] = speed
            if speed > self.max_speed:
                ok = False
                detection.flags["speed_ok"] = False
        if ok:
            self.last = (t, np.array(detection.body_m))
            self.missing = 0
            detection.flags["speed_ok"] = True
        else:
            self.missing += 1
        detection.flags["lost"] = self.lost
        return ok
