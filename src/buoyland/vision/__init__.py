"""Vision (chapter 5): red-target detection, relative position, integrity, synthetic camera.

Vision (chapter 5): red-target detection on camera frames, relative position, integrity
monitor, a near/far target and a synthetic downward camera.
"""

from .detector import Detection, Detector, IntegrityMonitor, TargetDesign
from .pipeline import (
    CASPA_VL,
    MAX_PIXELS,
    Blob,
    PinholeCamera,
    RedCondition,
    VisionInputError,
    check_image,
    find_blobs,
    image_size,
    read_image,
    red_mask,
    relative_position,
)
from .render import Scene, render, true_relative_position

__all__ = [
    "Detection", "Detector", "IntegrityMonitor", "TargetDesign", "CASPA_VL", "Blob",
    "PinholeCamera", "RedCondition", "VisionInputError", "check_image", "find_blobs",
    "read_image", "image_size", "MAX_PIXELS", "red_mask", "relative_position", "Scene",
    "render", "true_relative_position",
]  # fmt: skip
