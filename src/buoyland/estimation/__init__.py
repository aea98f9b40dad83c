"""State estimation (chapter 6): Kalman core, spectrum, platform heave, linear filter."""

from .core import (
    ExtendedKalmanFilter,
    IteratedExtendedKalmanFilter,
    KalmanFilter,
    chi2_bounds,
    discretize,
    innovation_tests,
    is_psd,
    nees,
    nis,
    qd_trapezoid,
)
from .deck.heave import (
    HeaveEstimator,
    HeaveSettings,
    LinearPositionFilter,
    heave_observability,
    narrow_band_sea,
)
from .spectrum import amplitude_spectrum, eq_6_52, spectral_peak

__all__ = [
    "ExtendedKalmanFilter", "IteratedExtendedKalmanFilter", "KalmanFilter", "chi2_bounds",
    "discretize", "innovation_tests", "is_psd", "nees", "nis", "qd_trapezoid", "HeaveEstimator",
    "HeaveSettings", "LinearPositionFilter", "heave_observability", "narrow_band_sea",
    "amplitude_spectrum", "eq_6_52", "spectral_peak",
]  # fmt: skip
