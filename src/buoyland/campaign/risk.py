"""The risk analysis of Section 8-6: exceedance probabilities and the landing radius.

The risk analysis of Section 8-6: exceedance probabilities from fitted normals and
empirically, and the landing-area radius against risk (Fig. 8-27).

The thesis's Table 8-13 is the probability that a criterion fitted by a normal distribution
exceeds its threshold, two-sided for the angles and positions (``|PHITD| > 10 deg``), one-sided
for the sink rate (``ZDTD > 2 m/s``): ``tests/campaign/test_campaign.py`` reproduces Table 8-13 from
the means and standard deviations of Table 8-7. The landing-area radius of Fig. 8-27 is the
radius ``R`` where the worst horizontal axis of the worst controller has ``P(|XTD| > R)`` or
``P(|YTD| > R)`` equal to the accepted risk: 0.52 m at 1e-6 in the thesis, which is IBKS's
YTD of Table 8-7.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq
from scipy.stats import norm

__all__ = ["LIMITS", "exceedance", "axis_risk", "radius_at_risk", "empirical_radius_risk"]

#: Section 8-6 thresholds
LIMITS = {"PHITD_deg": 10.0, "TTATD_deg": 10.0, "XTD_m": 0.52, "YTD_m": 0.52, "ZDTD_mps": 2.0,
          # relative to a moving deck: the same limits
          "PHITD_rel_deg": 10.0, "TTATD_rel_deg": 10.0, "ZDTD_rel_mps": 2.0}  # fmt: skip
ONE_SIDED = {"ZDTD_mps", "ZDTD_rel_mps"}


def exceedance(key: str, mean: float, std: float, limit: float | None = None) -> float:
    """P(criterion beyond its limit) under a normal fit (Table 8-13)."""
    lim = LIMITS[key] if limit is None else limit
    if std <= 0:
        return float(mean > lim) if key in ONE_SIDED else float(abs(mean) > lim)
    if key in ONE_SIDED:
        return float(norm.sf(lim, mean, std))
    return float(norm.sf(lim, mean, std) + norm.cdf(-lim, mean, std))


def axis_risk(radius: np.ndarray | float, fits: list[tuple[float, float]]) -> np.ndarray:
    """Fig. 8-27: the largest of ``P(|axis| > radius)`` over the normal fits ``(mean, std)`` of
    the horizontal touchdown positions (both axes of every controller: the worst case)."""
    r = np.atleast_1d(np.asarray(radius, dtype=float))
    out = np.zeros_like(r)
    for mu, sd in fits:
        out = np.maximum(out, norm.sf(r, mu, sd) + norm.cdf(-r, mu, sd))
    return out


def radius_at_risk(fits: list[tuple[float, float]], risk: float = 1e-6) -> float:
    """The landing-area radius whose worst-case risk (:func:`axis_risk`) equals ``risk``."""
    if not fits:
        return math.nan
    hi = max(abs(mu) + 40 * sd for mu, sd in fits) + 1e-9
    return float(brentq(lambda r: math.log(axis_risk(r, fits)[0] + 1e-300) - math.log(risk),
                        0.0, hi))  # fmt: skip


def empirical_radius_risk(x: np.ndarray, y: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """The observed fraction of touchdowns with ``max(|XTD|, |YTD|) > radius``."""
    m = np.maximum(np.abs(x), np.abs(y))
    return np.array([np.mean(m > r) for r in np.atleast_1d(radius)])
