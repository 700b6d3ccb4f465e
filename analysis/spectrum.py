"""One-sided amplitude spectrum, dominant peaks, mean frequency / mean period.

The mean period is the one Rosenstein et al. (1993) use for the temporal-neighbour exclusion:
the reciprocal of the power-weighted mean frequency of the (detrended) series.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from ._util import AnalysisInputError, as_array, jsonable, time_step_of


@dataclass(frozen=True)
class Spectrum:
    """A one-sided amplitude spectrum.

    Attributes
    ----------
    frequency : ndarray
        Frequencies [Hz] (cycles per unit time when ``dt`` is not in seconds).
    amplitude : ndarray
        Amplitude, scaled so that a sinusoid ``A sin(2 pi f t)`` at a bin frequency peaks at ``A``.
    window : str
    dt : float
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    window: str
    dt: float

    def peaks(self, n: int = 5, min_rel_height: float = 0.05):
        """The ``n`` largest peaks, see :func:`dominant_peaks`."""
        return dominant_peaks(self.frequency, self.amplitude, n=n, min_rel_height=min_rel_height,
                              interpolate_amplitude=self.window != "flattop")

    def to_dict(self) -> dict:
        return jsonable({"frequency": self.frequency, "amplitude": self.amplitude,
                         "window": self.window, "dt": self.dt})


def amplitude_spectrum(x, dt: float | None = None, *, window: str = "hann", detrend: bool = True,
                       channel: str | None = None) -> Spectrum:
    """One-sided amplitude spectrum of a uniformly sampled series.

    Parameters
    ----------
    x : array_like or xarray.Dataset
        The series (1-D); for a Dataset give ``channel``.
    dt : float
        Sampling interval [s]; taken from the ``time`` coordinate of a Dataset if omitted.
    window : str
        Any window name :func:`scipy.signal.get_window` knows ("hann", "boxcar", "flattop", ...).
        The amplitude is divided by the window's coherent gain.
    detrend : bool
        Remove the mean before the transform.
    """
    arr = as_array(x, channel)
    dt = time_step_of(x, dt)
    if dt is None:
        raise AnalysisInputError("amplitude_spectrum needs dt")
    if arr.ndim != 1:
        raise AnalysisInputError("amplitude_spectrum takes one channel (a 1-D series)")
    n = arr.size
    if n < 4:
        raise AnalysisInputError(f"amplitude_spectrum needs at least 4 points, got {n}")
    if detrend:
        arr = arr - arr.mean()
    from scipy import signal as _signal      # lazily: 1-1.5 s of imports the analysis CLI does without
    w = _signal.get_window(window, n, fftbins=True)
    spec = np.fft.rfft(arr * w)
    amp = np.abs(spec) / w.sum()
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] /= 2.0
    return Spectrum(np.fft.rfftfreq(n, dt), amp, window, dt)


def dominant_peaks(freq, amp, *, n: int = 5, min_rel_height: float = 0.05, interpolate_amplitude: bool = True):
    """The ``n`` largest local maxima of an amplitude spectrum, frequencies interpolated.

    The frequency and height of each peak are refined by a parabola through the log-amplitude at
    the peak bin and its two neighbours (exact for a Gaussian-shaped peak; for a Hann window the
    frequency error is a few percent of a bin and the height within ~3 %; use the flat-top
    window for amplitudes).

    With ``interpolate_amplitude=False`` the bin's own amplitude is returned (the right choice
    for a flat-top window, whose bin value is already within 0.02 % of the true amplitude).

    Returns
    -------
    list of (frequency, amplitude) tuples, largest first.
    """
    freq = np.asarray(freq, float)
    amp = np.asarray(amp, float)
    if amp.size < 3 or not np.any(amp > 0):
        return []
    from scipy import signal as _signal
    idx, _ = _signal.find_peaks(amp, height=min_rel_height * amp.max())
    idx = idx[np.argsort(amp[idx])[::-1]][:n]
    df = freq[1] - freq[0]
    out = []
    for i in idx:
        a, b, c = np.log(np.maximum(amp[i - 1:i + 2], 1e-300))
        den = a - 2 * b + c
        p = 0.5 * (a - c) / den if den < 0 else 0.0
        height = np.exp(b - 0.25 * (a - c) * p) if interpolate_amplitude else np.exp(b)
        out.append((float(freq[i] + p * df), float(height)))
    return out


def _channel_power(arr: np.ndarray, window: np.ndarray | None = None) -> np.ndarray:
    """The power spectrum of an (N, channels) array, every channel standardised (zero mean, unit
    variance where it varies) and optionally windowed, summed over channels; DC set to zero."""
    arr = arr - arr.mean(axis=0)
    sd = arr.std(axis=0)
    arr = arr / np.where(sd > 0, sd, 1.0)
    if window is not None:
        arr = arr * window[:, None]
    power = (np.abs(np.fft.rfft(arr, axis=0)) ** 2).sum(axis=1)
    power[0] = 0.0
    return power


def mean_frequency(x, dt: float = 1.0) -> float:
    """Power-weighted mean frequency ``sum f |X(f)|^2 / sum |X(f)|^2`` (DC excluded).

    For a 2-D ``(N, channels)`` array the channels' power spectra are summed (each channel
    standardised first)."""
    arr = as_array(x)
    power = _channel_power(arr[:, None] if arr.ndim == 1 else arr)
    f = np.fft.rfftfreq(arr.shape[0], dt)
    total = power.sum()
    if not total > 0:
        raise AnalysisInputError("the series is constant: no mean frequency")
    return float((f * power).sum() / total)


def frequency_drift(x, dt: float = 1.0) -> dict:
    """How far the spectrum moves between the two halves of a record: the power-weighted mean
    frequencies of the halves (Hann window, each channel standardised, channels' power summed)
    and their difference in units of the spectral width (the power-weighted standard deviation of
    frequency, root mean square of the halves'). A stationary record's halves have nearly the same
    mean frequency (within 0.3 widths on every record of the accuracy benchmark, chaotic,
    stochastic or noisy); a chirp's or a transient's do not (a sine swept by 5 % across the record:
    1.05 widths, by 10 %: 2.0). A half with no power (constant) gives an infinite drift."""
    arr = as_array(x)
    arr = arr[:, None] if arr.ndim == 1 else arr
    h = arr.shape[0] // 2
    moments = []
    for part in (arr[:h], arr[h:2 * h]):
        power = _channel_power(part, np.hanning(h))
        total = power.sum()
        if not total > 0:
            moments.append((float("nan"), 0.0))
            continue
        f = np.fft.rfftfreq(h, dt)
        m = float((f * power).sum() / total)
        moments.append((m, float(np.sqrt(((f - m) ** 2 * power).sum() / total))))
    (m1, s1), (m2, s2) = moments
    width = math.sqrt(0.5 * (s1 ** 2 + s2 ** 2))
    if not (np.isfinite(m1) and np.isfinite(m2)):
        drift = float("inf")
    else:
        drift = abs(m1 - m2) / width if width > 0 else (0.0 if m1 == m2 else float("inf"))
    return {"drift": float(drift), "mean_frequency_first_half": m1, "mean_frequency_second_half": m2,
            "spectral_width": float(width)}


def mean_period(x, dt: float = 1.0) -> float:
    """Reciprocal of :func:`mean_frequency` (in units of ``dt``; samples when dt = 1)."""
    return 1.0 / mean_frequency(x, dt)
