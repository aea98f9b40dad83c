"""Seas drawn from a wave spectrum (Pierson-Moskowitz, JONSWAP) as heave components.

Seas drawn from a wave spectrum, for the deck's heave (an addition to the reference, whose
Eq. 3-55 sums three sinusoids).

Spectra (one-sided, m^2 s/rad, DNV-RP-C205 (2010) Section 3.5.5, with ``w_p = 2 pi / T_p``)::

    S_PM(w) = 5/16 H_s^2 w_p^4 w^-5 exp(-5/4 (w / w_p)^-4)              Pierson-Moskowitz
    S_J(w)  = (1 - 0.287 ln gamma) S_PM(w) gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2))
              sigma = 0.07 for w <= w_p, 0.09 above                     JONSWAP

A realisation is a sum of ``components`` sinusoids over 0.5..3 w_p (which holds 98-99 % of
the variance of either spectrum): the band is cut into equal bins, each component's
frequency is drawn uniformly inside its bin (so the record does not repeat), its amplitude
is ``sqrt(2 m_k)`` with ``m_k`` the spectrum's variance in the bin, and its phase uniform.
The deck follows the sea surface: a small buoy's heave response is about one at wave periods
well above its own heave period (about 1 s for a discus of 1 m radius).

For a fully developed sea in a wind ``U`` at 19.5 m, :func:`pm_sea` gives the
Pierson-Moskowitz relations ``H_s = 0.21 U^2 / g`` and ``w_p = 0.877 g / U`` (Pierson and
Moskowitz 1964, as in DNV-RP-C205 Section 3.5.5.4): Beaufort 4 (5.5-7.9 m/s at 10 m,
5.9-8.4 m/s at 19.5 m through the 0.10 power law) gives H_s 0.74-1.53 m and T_p 4.3-6.2 s;
WMO gives a probable wave height of 1 m and a maximum of 1.5 m there.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Sea

__all__ = ["spectrum", "sea_components", "pm_sea", "significant_height", "BAND"]

#: the band of the realisation, in multiples of the peak frequency
BAND = (0.5, 3.0)
G = 9.80665


def spectrum(omega: np.ndarray, hs: float, tp: float, kind: str = "jonswap",
             gamma: float = 3.3) -> np.ndarray:  # fmt: skip
    """The one-sided wave spectrum (m^2 s/rad) at ``omega`` (rad/s) (module docstring)."""
    om = np.asarray(omega, dtype=float)
    wp = 2.0 * math.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = 5.0 / 16.0 * hs**2 * wp**4 * om**-5.0 * np.exp(-1.25 * (om / wp) ** -4.0)
    s = np.where(om > 0, s, 0.0)
    if kind == "pm":
        return s
    if kind != "jonswap":
        raise ValueError(f"spectrum: must be 'pm' or 'jonswap', got {kind!r}")
    sig = np.where(om <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-((om - wp) ** 2) / (2.0 * sig**2 * wp**2))
    return (1.0 - 0.287 * math.log(gamma)) * s * peak


def sea_components(sea: Sea) -> list[tuple[float, float, float]]:
    """``(amplitude m, angular frequency rad/s, phase rad)`` of each component of the
    realisation of a :class:`~buoyland.config.Sea` (module docstring)."""
    n = int(sea.components)
    wp = 2.0 * math.pi / sea.peak_period
    lo, hi = BAND[0] * wp, BAND[1] * wp
    dw = (hi - lo) / n
    rng = np.random.default_rng(np.random.SeedSequence([int(sea.seed), 14]))
    om = lo + dw * (np.arange(n) + rng.uniform(size=n))
    phase = rng.uniform(0.0, 2.0 * math.pi, size=n)
    # each bin's variance, integrated (Simpson, 16 panels): the realisation keeps the spectrum's
    # variance in every bin wherever its frequency falls
    grid = lo + dw * (np.arange(n)[:, None] + np.linspace(0.0, 1.0, 17)[None, :])
    s = spectrum(grid, sea.significant_height, sea.peak_period, sea.spectrum, sea.gamma)
    weights = np.array([1.0] + [4.0, 2.0] * 7 + [4.0, 1.0]) / 48.0
    amp = np.sqrt(2.0 * dw * (s @ weights))
    return [(float(a), float(w), float(p)) for a, w, p in zip(amp, om, phase, strict=True)]


def pm_sea(wind_19_5: float) -> tuple[float, float]:
    """``(H_s m, T_p s)`` of a fully developed Pierson-Moskowitz sea in the wind ``wind_19_5``
    (m/s) at 19.5 m; a calm gives (0, 1) (no sea)."""
    if wind_19_5 <= 0.0:
        return 0.0, 1.0
    return 0.21 * wind_19_5**2 / G, 2.0 * math.pi * wind_19_5 / (0.877 * G)


def significant_height(z: np.ndarray) -> float:
    """``H_m0 = 4 sqrt(m0)``: four times the standard deviation of an elevation record (m)."""
    return 4.0 * float(np.std(np.asarray(z, dtype=float)))
