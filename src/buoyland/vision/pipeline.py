"""Red-target detection on camera frames (chapter 5), with OpenCV.

Steps (Section 5-1-2): red-pixel search with one of the thesis's three conditions or an HSV
condition, the binary image, blobs with their properties (area, perimeter, bounding box,
centroid; connected components and contours from OpenCV, no pixel loops), then the range and
horizontal position from the known target size (Section 5-1-3, 5-2) with a pinhole camera.

Frames: an image is ``(H, W, 3)`` uint8 in RGB order (files are read with OpenCV and converted).
Camera frame C: x along image columns (right), y along image rows (down), z along the optical
axis. The camera looks down, image top toward the nose, so body x = -y_C, body y = x_C, body
z = z_C; an extra mounting rotation R^CB can be given (Eq. 5-13).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

__all__ = [
    "write_image",
    "VisionInputError",
    "RedCondition",
    "Blob",
    "PinholeCamera",
    "CASPA_VL",
    "check_image",
    "MAX_PIXELS",
    "image_size",
    "read_image",
    "red_mask",
    "find_blobs",
    "count_blobs",
    "relative_position",
    "RelativePosition",
    "BODY_FROM_CAMERA",
]


class VisionInputError(ValueError):
    """An image that the pipeline does not accept; the message says why."""


@dataclass(frozen=True)
class RedCondition:
    """Which red test and its threshold (Section 5-1-2).

    ``distance``: ``sqrt((R-255)^2 + G^2 + B^2) < threshold`` (condition 1);
    ``ratio``: ``R > threshold G and R > threshold B`` (condition 2);
    ``sum``: ``R > threshold (G + B)`` (condition 3);
    ``hsv``: hue within ``hue_width`` deg of red, saturation and value above their minima;
    ``chroma``: the redness ``R - max(G, B)`` at least ``threshold`` finds the candidates, and
    each is cut at ``fraction`` of its own 90th-percentile redness (half its height: the
    blurred edge where red and background mix half and half). A white haze (veiling glare)
    scales the redness without shifting it, so the cut follows it (not in the thesis; added
    for glare, ``docs/commands/vision.md``).
    """

    kind: str = "ratio"
    threshold: float = 1.8
    min_red: int = 60
    hue_width: float = 12.0
    min_saturation: int = 100
    min_value: int = 60
    fraction: float = 0.5
    #: the largest median hue (deg from pure red) a candidate blob may have, on top of
    #: ``kind``'s test of each pixel (not in the thesis; :func:`blob_hue`): orange (RGB 250,
    #: 130, 20) and brown (140, 70, 20) pass the ratio test and have median hues of 24-30 deg
    #: through every codec of the corpus, the target's red 1.4-9.8 deg (a dark frame through
    #: H.264 at CRF 30 the most). None: no hue test (the thesis's conditions alone).
    max_hue: float | None = 15.0

    def __post_init__(self) -> None:
        if self.kind not in ("distance", "ratio", "sum", "hsv", "chroma"):
            raise ValueError(f"unknown red condition {self.kind!r}")
        if self.max_hue is not None and not (math.isfinite(self.max_hue)
                                             and 0 < self.max_hue < 60):  # fmt: skip
            raise ValueError(f"max_hue {self.max_hue!r}: must be a number of degrees in 0..60")


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera: focal lengths and principal point in pixels (Eq. 5-2), image size,
    optional radial-tangential distortion (OpenCV's k1, k2, p1, p2, k3)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 2:
                raise VisionInputError(f"camera {name}: must be an integer >= 2, got {v!r}")
        for name in ("fx", "fy"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise VisionInputError(f"camera {name}: must be a finite number > 0, got {v!r}")
        for name in ("cx", "cy"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v)):
                raise VisionInputError(f"camera {name}: must be a finite number, got {v!r}")
        d = self.distortion
        if len(d) not in (0, 4, 5, 8, 12, 14) or not all(
            isinstance(c, int | float) and math.isfinite(c) for c in d
        ):
            raise VisionInputError(
                "camera distortion: must be 4, 5, 8, 12 or 14 finite coefficients (OpenCV's "
                f"k1, k2, p1, p2[, k3...]), got {d!r}"
            )

    @classmethod
    def from_sensor(
        cls, width: int, height: int, focal_mm: float, pixel_um: float
    ) -> PinholeCamera:
        """From the lens focal length and pixel pitch, principal point at the centre."""
        f = focal_mm * 1e-3 / (pixel_um * 1e-6)
        return cls(width, height, f, f, (width - 1) / 2, (height - 1) / 2)

    @classmethod
    def from_matrix(
        cls, k: np.ndarray, width: int, height: int, distortion: tuple[float, ...] = ()
    ) -> PinholeCamera:
        """From a 3x3 calibration matrix K."""
        return cls(
            width,
            height,
            float(k[0, 0]),
            float(k[1, 1]),
            float(k[0, 2]),
            float(k[1, 2]),
            distortion,
        )

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    @property
    def fov_deg(self) -> tuple[float, float]:
        """Full field of view across the columns and across the rows (deg)."""
        return (
            math.degrees(2 * math.atan(self.width / (2 * self.fx))),
            math.degrees(2 * math.atan(self.height / (2 * self.fy))),
        )

    def undistort_points(self, pts: np.ndarray) -> np.ndarray:
        """Pixel coordinates with the lens distortion removed."""
        if not self.distortion:
            return pts
        out = cv2.undistortPoints(pts.reshape(-1, 1, 2).astype(np.float64), self.matrix,
                                  np.array(self.distortion), P=self.matrix)  # fmt: skip
        return out.reshape(-1, 2)


#: the CASPA VL of Section 5-5: 752 x 480 active pixels, 6.0 um, 3.6 mm lens
CASPA_VL = PinholeCamera.from_sensor(752, 480, 3.6, 6.0)
#: body axes from camera axes for the downward camera, image top toward the nose
BODY_FROM_CAMERA = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Blob:
    """One blob's properties (pixels): area, outer perimeter, bounding box, centroid, and the
    derived diameter (Eq. 5-9 from the area, Eq. 5-10 from the extent), centre (Eq. 5-11) and
    roundness score (Eq. 5-12, and normalised by the radius).

    ``shape_rms`` (pixels) is the RMS distance of the outer contour from the ellipse fitted
    to it (OpenCV's ``fitEllipse``) and ``ellipse_radius`` that ellipse's mean semi-axis: a
    circle seen at an angle is an ellipse, and stays near 0.3 px at any size; a square's
    corners put it at about 0.11 of the radius. Eq. 5-12 alone accepts a square turned 45 deg
    (extent diameter side x 1.41, perimeter 4 x side: a relative score of 0.10)."""

    area: float
    perimeter: float
    x: int
    y: int
    w: int
    h: int
    centroid: tuple[float, float]
    touches_edge: bool = False
    filled: float = 1.0
    shape_rms: float = 0.0
    ellipse_radius: float = 0.0
    corner_amp: float = 0.0

    @property
    def diameter_area(self) -> float:
        return 2.0 * math.sqrt(self.area / math.pi)  # Eq. 5-9

    @property
    def diameter_extent(self) -> float:
        return float(max(self.w, self.h))  # Eq. 5-10

    @property
    def center(self) -> tuple[float, float]:
        return (self.x + (self.w - 1) / 2.0, self.y + (self.h - 1) / 2.0)  # Eq. 5-11

    @property
    def roundness(self) -> float:
        """Eq. 5-12: |perimeter / 2 pi - diameter / 2| (pixels), extent diameter."""
        return abs(self.perimeter / (2 * math.pi) - self.diameter_extent / 2)

    @property
    def roundness_rel(self) -> float:
        """Eq. 5-12 divided by the radius: scale-free (0 for a perfect circle)."""
        return self.roundness / max(self.diameter_extent / 2, 1e-9)


def check_image(img: object) -> np.ndarray:
    """The image as a contiguous ``(H, W, 3)`` uint8 array, or a :class:`VisionInputError`.

    Accepted: uint8 arrays ``(H, W, 3)`` or ``(H, W, 4)`` (alpha dropped), at least 2x2.
    Rejected with a reason: not an array, grayscale, 16-bit or float, empty, other shapes.
    """
    if not isinstance(img, np.ndarray):
        raise VisionInputError(f"not an image array ({type(img).__name__})")
    if img.size == 0 or img.ndim < 2 or min(img.shape[:2]) < 2:
        raise VisionInputError(f"empty or degenerate image of shape {img.shape}")
    if img.ndim == 2 or (img.ndim == 3 and img.shape[2] == 1):
        raise VisionInputError("grayscale image: red detection needs colour (RGB)")
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        raise VisionInputError(f"unsupported image shape {img.shape} (need H x W x 3)")
    if img.dtype != np.uint8:
        raise VisionInputError(
            f"unsupported pixel type {img.dtype} "
            "(need 8-bit; 16-bit or float images are not accepted)"
        )
    return np.ascontiguousarray(img[:, :, :3])


#: the largest image read (pixels) unless the caller says otherwise: 40 MP, an 8K frame
MAX_PIXELS = 40_000_000


def image_size(path: str | Path) -> tuple[int, int] | None:
    """Width and height from the file's header, without decoding the pixels (Pillow opens
    lazily); None for a format Pillow does not know."""
    import warnings

    from PIL import Image

    bomb = Image.MAX_IMAGE_PIXELS
    try:
        Image.MAX_IMAGE_PIXELS = None  # only the header is read: no size is a danger here
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as im:
                return int(im.size[0]), int(im.size[1])
    except Exception:  # noqa: BLE001 - any unknown or damaged header: leave it to OpenCV
        return None
    finally:
        Image.MAX_IMAGE_PIXELS = bomb


def read_image(path: str | Path, max_pixels: int = MAX_PIXELS) -> np.ndarray:
    """Read an image file as RGB uint8; :class:`VisionInputError` naming the file otherwise.

    Parameters
    ----------
    path : str or Path
        The image file (any format OpenCV reads).
    max_pixels : int
        Larger images are refused from their header, before decoding (a 20000 x 20000 PNG
        would need 1.2 GB decoded, several GB in OpenCV).
    """
    p = Path(path)
    if not p.is_file():
        what = "not a regular file" if p.exists() else "no such file"  # /dev/zero, a fifo
        raise VisionInputError(f"{p}: {what}")
    size = image_size(p)
    if size is not None and size[0] * size[1] > max_pixels:
        raise VisionInputError(
            f"{p}: {size[0]} x {size[1]} pixels; at most {max_pixels:,} pixels are read "
            "(resize the image to the camera's size)"
        )
    data = np.fromfile(str(p), dtype=np.uint8)
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        raise VisionInputError(f"{p}: not an image file OpenCV can read")
    try:
        img = check_image(img)
    except VisionInputError as exc:
        raise VisionInputError(f"{p}: {exc}") from None
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def write_image(path: str | Path, bgr: np.ndarray) -> None:
    """Write a BGR image to ``path`` (its format from the suffix) through a temporary file
    and a rename: a link at ``path`` is replaced, never written through, and a failed write
    leaves nothing. :class:`VisionInputError` for a suffix OpenCV cannot encode."""
    from ..core.files import replacing

    p = Path(path)
    try:
        ok, buf = cv2.imencode(p.suffix, bgr)
    except cv2.error:
        ok = False
    if not ok:
        raise VisionInputError(f"{p}: not an image file name OpenCV can write (use .png or .jpg)")
    with replacing(p) as tmp:
        tmp.write_bytes(buf.tobytes())


def red_mask(img: np.ndarray, cond: RedCondition = RedCondition()) -> np.ndarray:
    """The binary image (uint8 0/1) of the pixels that satisfy ``cond`` (Section 5-1-2); the
    hue limit is a candidate's, not a pixel's (:func:`blob_hue`)."""
    rgb = check_image(img)
    if cond.kind == "hsv":
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)  # OpenCV hue in 0..179 (2 deg units)
        hw = int(round(cond.hue_width / 2))
        lo1 = cv2.inRange(hsv, (0, cond.min_saturation, cond.min_value), (hw, 255, 255))
        lo2 = cv2.inRange(hsv, (180 - hw, cond.min_saturation, cond.min_value), (179, 255, 255))
        return ((lo1 | lo2) > 0).astype(np.uint8)
    r, g, b = cv2.split(rgb)
    if cond.kind == "chroma":
        return _chroma_mask(r, g, b, cond)
    if cond.kind == "distance":
        ri, gi, bi = (c.astype(np.int32) for c in (r, g, b))
        m = (ri - 255) ** 2 + gi * gi + bi * bi < cond.threshold**2
        return m.astype(np.uint8)
    # saturating uint8 arithmetic: where threshold x G saturates at 255, R > it is false, as it
    # should be (R <= 255 < threshold x G)
    # (convertScaleAbs is cv2.multiply by a scalar, saturated and rounded alike, 4x faster)
    if cond.kind == "ratio":
        m = cv2.compare(r, cv2.convertScaleAbs(g, alpha=cond.threshold), cv2.CMP_GT)
        m &= cv2.compare(r, cv2.convertScaleAbs(b, alpha=cond.threshold), cv2.CMP_GT)
    else:
        m = cv2.compare(r, cv2.convertScaleAbs(cv2.add(g, b), alpha=cond.threshold), cv2.CMP_GT)
        m &= cv2.compare(cv2.add(g, b), 255, cv2.CMP_LT)  # G + B saturated: cannot be red
    m &= cv2.compare(r, cond.min_red, cv2.CMP_GE)
    return cv2.threshold(m, 0, 1, cv2.THRESH_BINARY)[1]


def _chroma_mask(r: np.ndarray, g: np.ndarray, b: np.ndarray, cond: RedCondition) -> np.ndarray:
    """The ``chroma`` condition of :class:`RedCondition`: candidates by redness, each cut at a
    fraction of its own redness within a margin around it."""
    chroma = cv2.subtract(r, cv2.max(g, b))
    low = max(1, int(cond.threshold))
    cand = cv2.compare(chroma, low, cv2.CMP_GE)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(cand, connectivity=8)
    out = np.zeros(chroma.shape, np.uint8)
    hgt, wid = chroma.shape
    for i in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[i])
        if area < 4:
            continue
        pad = max(2, int(0.3 * max(w, h)))
        x0, y0 = max(0, x - pad), max(0, y - pad)
        x1, y1 = min(wid, x + w + pad), min(hgt, y + h + pad)
        sub = chroma[y0:y1, x0:x1]
        peak = float(np.percentile(sub[labels[y0:y1, x0:x1] == i], 90))
        cut = max(cond.fraction * peak, 0.5 * low)
        out[y0:y1, x0:x1] |= (sub >= cut).astype(np.uint8)
    return out


def count_blobs(mask: np.ndarray) -> int:
    """The number of blobs (8-connected) of a binary image."""
    return int(cv2.connectedComponents(mask, connectivity=8)[0]) - 1


#: the harmonics of the outline's distance from its ellipse that a regular polygon of 5 to 12
#: sides puts its corners in (a square's, 4, the RMS test already sees)
CORNER_HARMONICS = np.arange(5, 13)


def _ellipse_fit(contour: np.ndarray | None) -> tuple[float, float, float]:
    """RMS distance (pixels) of the contour points from the ellipse fitted to them, the
    ellipse's mean semi-axis, and the largest amplitude (pixels) of that distance's
    :data:`CORNER_HARMONICS` around the ellipse (the corners of a regular polygon: a
    hexagon's 6th is 0.06 of its radius, a circle's through a codec under 0.5 px);
    (inf, 0, inf) for a contour too short or too thin to fit."""
    if contour is None or len(contour) < 5:
        return math.inf, 0.0, math.inf
    (ex, ey), (ax1, ax2), angle = cv2.fitEllipse(contour)
    a, b = 0.5 * ax1, 0.5 * ax2
    if not (a > 0.5 and b > 0.5 and math.isfinite(a) and math.isfinite(b)):
        return math.inf, 0.0, math.inf
    pts = contour.reshape(-1, 2).astype(float)
    th = math.radians(angle)
    dx, dy = pts[:, 0] - ex, pts[:, 1] - ey
    xr = math.cos(th) * dx + math.sin(th) * dy
    yr = -math.sin(th) * dx + math.cos(th) * dy
    r = np.sqrt((xr / a) ** 2 + (yr / b) ** 2)  # 1 on the ellipse
    radius = 0.5 * (a + b)
    err = (r - 1.0) * radius
    # the harmonics over the ellipse's own angle, each point weighted by its arc length
    seg = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
    w = seg / max(float(seg.sum()), 1e-12)
    phi = np.arctan2(yr / b, xr / a)
    corner = 2.0 * np.abs(np.exp(-1j * np.outer(CORNER_HARMONICS, phi)) @ (w * err))
    return float(np.sqrt(np.mean(err**2))), radius, float(corner.max())


def find_blobs(mask: np.ndarray, min_area: float = 4.0) -> list[Blob]:
    """Blobs of at least ``min_area`` pixels of a binary image, largest first, with their
    properties (OpenCV connected components for area, box and centroid; the outer contour for
    the perimeter)."""
    hgt, wid = mask.shape
    # labelled within the box of the mask's pixels only: a frame's red is a few small blobs,
    # and OpenCV's labelling of the whole 752 x 480 frame took 1.3-2.8 ms of a 3 ms budget
    bx, by, bw, bh = cv2.boundingRect(mask)
    if bw == 0 or bh == 0:
        return []
    n, labels, stats, cents = cv2.connectedComponentsWithStats(
        mask[by : by + bh, bx : bx + bw], connectivity=8
    )
    stats[:, 0] += bx
    stats[:, 1] += by
    cents = cents + (bx, by)
    blobs = []
    for i in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[i])
        if area < min_area:
            continue
        sub = (labels[y - by : y - by + h, x - bx : x - bx + w] == i).astype(np.uint8)
        contours, _ = cv2.findContours(sub, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        outer = max(contours, key=cv2.contourArea) if contours else None
        perim = float(cv2.arcLength(outer, True)) if outer is not None else 0.0
        hull_area = float(cv2.contourArea(outer)) if outer is not None else float(area)
        edge = x == 0 or y == 0 or x + w == wid or y + h == hgt
        rms, radius, corner = _ellipse_fit(outer)
        blobs.append(Blob(float(area), perim, x, y, w, h, (float(cents[i][0]), float(cents[i][1])),
                          edge, float(area) / max(hull_area, 1.0), rms, radius,
                          corner))  # fmt: skip
    return sorted(blobs, key=lambda b: -b.area)


#: the least colour contrast (grey levels, RGB distance) between a disc and its surround for
#: the coverage measure; below it the mask's own area is used
MIN_CONTRAST = 12.0


@dataclass(frozen=True)
class Coverage:
    """A disc measured by its coverage (:func:`coverage_measure`): diameter and centre (px),
    and its half-coverage outline's RMS distance from the fitted ellipse and that ellipse's
    mean semi-axis (px), as :class:`Blob` has them for the mask's outline."""

    diameter: float
    centre: tuple[float, float]
    shape_rms: float
    ellipse_radius: float
    corner_amp: float = 0.0


def _own(mask: np.ndarray, blob: Blob, pad: int) -> tuple[int, int, np.ndarray] | None:
    """The window of ``blob`` grown by ``pad`` px (its corner) and the blob's own pixels in
    it (the component that fills most of its box); None if the window is cut by the image's
    edge."""
    hgt, wid = mask.shape
    x0, y0, x1, y1 = blob.x - pad, blob.y - pad, blob.x + blob.w + pad, blob.y + blob.h + pad
    if x0 < 0 or y0 < 0 or x1 > wid or y1 > hgt:
        return None
    n, labels = cv2.connectedComponents(mask[y0:y1, x0:x1], connectivity=8)
    counts = np.bincount(labels[pad : pad + blob.h, pad : pad + blob.w].ravel(), minlength=n)
    counts[0] = 0
    return x0, y0, (labels == int(np.argmax(counts))).astype(np.uint8)


def blob_hue(rgb: np.ndarray, mask: np.ndarray, blob: Blob) -> float:
    """The median hue (deg from pure red, either way) of the blob's pixels one pixel in from
    its edge (all of them for a blob too thin to have an inside): the edge's pixels mix with
    the background, and a codec's chroma scatters single pixels' hue by 10 deg and more."""
    got = _own(mask, blob, 1)
    if got is None:
        x0, y0 = blob.x, blob.y
        own = (mask[y0 : y0 + blob.h, x0 : x0 + blob.w] > 0).astype(np.uint8)
    else:
        x0, y0, own = got
    core = cv2.erode(own, np.ones((3, 3), np.uint8)) > 0
    pick = core if core.any() else own > 0
    step = max(1, int(math.sqrt(np.count_nonzero(pick) / 1024)))  # about 1024 pixels
    win = rgb[y0 : y0 + own.shape[0] : step, x0 : x0 + own.shape[1] : step]
    hue = cv2.cvtColor(np.ascontiguousarray(win), cv2.COLOR_RGB2HSV_FULL)[:, :, 0]
    hue = hue[pick[::step, ::step]].astype(np.int32)
    turn = np.minimum(hue, 256 - hue)  # 0..128 steps of 360/256 deg
    return float(np.median(turn)) * 360.0 / 256.0 if turn.size else 180.0


def _median_colour(win: np.ndarray, where: np.ndarray, most: int = 1024) -> np.ndarray:
    """The per-channel median of the pixels of ``win`` where ``where`` holds, on a grid
    strided so that about ``most`` of them are taken (a 100 px disc has 7000)."""
    step = max(1, int(math.sqrt(np.count_nonzero(where) / most)))
    pick = where[::step, ::step]
    if not pick.any():
        pick, step = where, 1
    return np.median(win[::step, ::step][pick].astype(np.float32), axis=0)


def coverage_measure(rgb: np.ndarray, mask: np.ndarray, blob: Blob) -> Coverage | None:
    """A disc's diameter (Eq. 5-9, from an area), centre and outline measured from how much
    of each pixel it covers, not from the pixels its mask holds.

    A pixel's colour is linear in how much of it the disc covers: part disc, part deck is
    the mix of the two. A blur, a lens or a codec's 4:2:0 chroma (averaged over 2 x 2
    pixels, then spread back) move colour about but keep its sum. The coverage of a pixel
    is its colour's step from the surround's (the median over a ring outside the blob)
    toward the disc's (the median inside it, one pixel in from the mask's edge), projected
    on that step in RGB, so that luma, which a codec keeps at full resolution, carries as
    much as chroma. The area is the coverage summed over the blob grown by three pixels, the
    centre its centroid, and the outline where the coverage, smoothed by a Gaussian of
    0.7 px, is one half. Measured on the corpus (:mod:`.corpus`, 12 frames a case): range
    errors at most 2.6 % through H.264 (CRF 18 and 28), MJPG and mp4v, against 3.5 % from
    the mask's area; centres within 0.45 px against 1.1 px from its box (Eq. 5-11); a dark
    disc through H.264, whose ratio-test mask is ragged (0.12 of the radius from an
    ellipse), has a half-coverage outline within 0.073. None where the contrast is under
    :data:`MIN_CONTRAST` or the window is cut by the image's edge.
    """
    got = _own(mask, blob, max(6, int(0.3 * max(blob.w, blob.h))))
    if got is None:
        return None
    x0, y0, own = got
    grown = cv2.dilate(own, np.ones((7, 7), np.uint8))
    ring = cv2.dilate(grown, np.ones((5, 5), np.uint8)) > grown
    core = cv2.erode(own, np.ones((3, 3), np.uint8)) > 0
    if not ring.any():
        return None
    win = rgb[y0 : y0 + own.shape[0], x0 : x0 + own.shape[1]]
    surround = _median_colour(win, ring)
    step = _median_colour(win, core if core.any() else own > 0) - surround
    contrast = float(np.linalg.norm(step))  # the disc's colour against its surround
    if contrast < MIN_CONTRAST:
        return None
    v = step / contrast**2
    along = np.array([[v[0], v[1], v[2], -float(v @ surround)]], np.float32)
    cover = cv2.transform(win.astype(np.float32), along)  # (colour - surround) . v per pixel
    cover = np.clip(cover, 0.0, 1.0) * grown
    mom = cv2.moments(cover)
    area = float(mom["m00"])
    if not area > 0:
        return None
    centre = (x0 + mom["m10"] / area, y0 + mom["m01"] / area)
    half = (cv2.GaussianBlur(cover, (0, 0), 0.7) >= 0.5).astype(np.uint8)
    outlines, _ = cv2.findContours(half, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    rms, radius, corner = _ellipse_fit(max(outlines, key=cv2.contourArea) if outlines else None)
    return Coverage(2.0 * math.sqrt(area / math.pi), centre, rms, radius, corner)


@dataclass(frozen=True)
class RelativePosition:
    """Target relative to the camera: camera axes and body axes (m), range z (m)."""

    camera: np.ndarray
    body: np.ndarray
    range: float
    diameter_px: float


def relative_position(
    center_px: tuple[float, float],
    diameter_px: float,
    target_diameter: float,
    camera: PinholeCamera = CASPA_VL,
    mount: np.ndarray | None = None,
) -> RelativePosition:
    """Range (Eq. 5-7) and horizontal position (Eq. 5-8) of a target of known diameter.

    Parameters
    ----------
    center_px : (float, float)
        Target centre in pixels (column, row).
    diameter_px : float
        Its diameter in pixels.
    target_diameter : float
        Its real diameter (m).
    camera : PinholeCamera
        The camera.
    mount : (3, 3) array, optional
        Extra rotation R^CB of the camera on the body (Eq. 5-13); default aligned.
    """
    if not diameter_px > 0:
        raise ValueError("diameter_px must be > 0")
    ((u, v),) = camera.undistort_points(np.array([center_px], dtype=float))
    f = 0.5 * (camera.fx + camera.fy)
    z = f * target_diameter / diameter_px  # Eq. 5-7
    cam = np.array([z * (u - camera.cx) / camera.fx, z * (v - camera.cy) / camera.fy, z])  # Eq. 5-8
    r_bc = BODY_FROM_CAMERA if mount is None else BODY_FROM_CAMERA @ mount.T
    return RelativePosition(cam, r_bc @ cam, float(z), float(diameter_px))
