"""Search-mode geometry (Section 2-3): the altitude at which the platform is in view."""

from __future__ import annotations

import math

__all__ = ["search_altitude"]


def search_altitude(
    platform_radius: float, position_error: float, min_fov_deg: float
) -> tuple[float, float]:
    """Eq. 2-1 and 2-2: ``h_search = R_p / tan(min FOV / 2)`` and the increment for the GPS error
    ``dh = P_e / (2 tan(min FOV / 2))``; returns ``(h_search, dh)`` in metres.

    Parameters
    ----------
    platform_radius : float
        R_p, the radius around the anchor within which the platform can be (m).
    position_error : float
        P_e, the width of the window of GPS position error (m).
    min_fov_deg : float
        The smaller of the camera's two fields of view (deg), in (0, 180).
    """
    if not 0 < min_fov_deg < 180:
        raise ValueError("min_fov_deg must lie in (0, 180)")
    if platform_radius < 0 or position_error < 0:
        raise ValueError("platform_radius and position_error must be >= 0")
    t = math.tan(math.radians(min_fov_deg) / 2)
    return platform_radius / t, position_error / (2 * t)
