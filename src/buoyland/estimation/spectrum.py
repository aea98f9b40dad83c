"""Spectral peak of a buffered record (Section 6-2-4, Eq. 6-47..6-51), with numpy's FFT.

The single-sided amplitude spectrum of the mean-removed record is computed with ``rfft``. With
``pad=True`` (the default, what the thesis's example does) the record is zero-padded to the next
power of two, which puts the Eq. 6-52 example's peak at 0.1953 Hz (60 s at 100 Hz: 6000 samples
padded to 8192, bins of 100/8192 = 0.01221 Hz); without padding the 60 s record has 1/60 Hz bins
and the peak lies at exactly 0.2 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Spectrum", "amplitude_spectrum", "spectral_peak", "eq_6_52"]


@dataclass(frozen=True)
class Spectrum:
    """Frequencies (Hz) and single-sided amplitudes of a record."""

    frequency: np.ndarray
    amplitude: np.ndarray

    @property
    def peak_hz(self) -> float:
        """Frequency of the largest amplitude (the zero-frequency bin excluded)."""
        return float(self.frequency[1 + int(np.argmax(self.amplitude[1:]))])


def amplitude_spectrum(x: np.ndarray, dt: float, pad: bool = True) -> Spectrum:
    """Single-sided amplitude spectrum of ``x`` sampled every ``dt`` seconds.

    Parameters
    ----------
    x : array
        The record (its mean is removed first).
    dt : float
        Sampling step (s).
    pad : bool
        Zero-pad to the next power of two.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 4:
        raise ValueError("the record needs at least 4 samples")
    n = x.size
    nfft = 1 << (n - 1).bit_length() if pad else n
    spec = np.fft.rfft(x - x.mean(), nfft)
    amp = 2.0 * np.abs(spec) / n
    return Spectrum(np.fft.rfftfreq(nfft, dt), amp)


def spectral_peak(x: np.ndarray, dt: float, pad: bool = True, refine: bool = False) -> float:
    """The peak frequency (Hz) of :func:`amplitude_spectrum`.

    Parameters
    ----------
    x : array
        The record.
    dt : float
        Sampling step (s).
    pad : bool
        Zero-pad to the next power of two (the thesis's procedure).
    refine : bool
        An addition to the reference: pad four times further and fit a parabola through the
        largest bin and its neighbours (log amplitudes), which places an isolated peak to a
        small fraction of the bin width 1/(N dt).
    """
    if not refine:
        return amplitude_spectrum(x, dt, pad).peak_hz
    x = np.asarray(x, dtype=float)
    nfft = 4 << (x.size - 1).bit_length()
    amp = np.abs(np.fft.rfft(x - x.mean(), nfft))
    freq = np.fft.rfftfreq(nfft, dt)
    k = 1 + int(np.argmax(amp[1:]))
    if 1 <= k < amp.size - 1:
        a, b, c = np.log(amp[k - 1 : k + 2] + 1e-300)
        shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
        return float(freq[k] + shift * (freq[1] - freq[0]))
    return float(freq[k])


def eq_6_52(t: np.ndarray) -> np.ndarray:
    """The five-sinusoid platform height of Eq. 6-52 (m) at times ``t`` (s)."""
    return (
        0.4 * np.sin(2 * np.pi / 5 * t)
        + 0.25 * np.sin(2 * np.pi / 5.4 * t + 1)
        + 0.25 * np.sin(2 * np.pi / 4.6 * t - 0.2)
        + 0.1 * np.sin(2 * np.pi / 5.8 * t - 2.5)
        + 0.1 * np.sin(2 * np.pi / 3.8 * t + 1.5)
    )
