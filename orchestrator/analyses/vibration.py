"""Residual vibration of a signal after a move: its spectral peaks, for paper B's ``T_o*`` sweep (Figure 8)."""
import numpy as np

PADDING = 32     # zero-padding factor of the spectrum: peak frequencies to a fraction of 1/T


def spectral_peaks(time: np.ndarray, signal: np.ndarray, start: float, band: tuple[float, float] = (1.0, 20.0),
                   count: int = 2) -> list[tuple[float, float]]:
    """The strongest oscillations of ``signal`` from ``start`` on.

    The signal after ``start`` less its mean, Hann-windowed and zero-padded; a peak is a local maximum
    of the spectrum's magnitude within ``band``.

    Parameters
    ----------
    time, signal : numpy.ndarray
        Equally spaced samples (s) and values.
    start : float
        When the move ends (s).
    band : (float, float)
        Frequencies searched (Hz).
    count : int
        Peaks returned.

    Returns
    -------
    list of (float, float)
        ``(frequency Hz, amplitude)``, strongest first; the amplitude is that of a sinusoid with the
        peak's magnitude over the window, in the signal's unit.
    """
    after = time >= start
    window = np.hanning(int(after.sum()))
    values = (signal[after] - signal[after].mean()) * window
    n = PADDING * len(values)
    magnitude = np.abs(np.fft.rfft(values, n))
    frequency = np.fft.rfftfreq(n, time[1] - time[0])
    inner = magnitude[1:-1]
    peaks = np.flatnonzero((inner > magnitude[:-2]) & (inner > magnitude[2:])) + 1
    peaks = peaks[(frequency[peaks] >= band[0]) & (frequency[peaks] <= band[1])]
    strongest = peaks[np.argsort(magnitude[peaks])[::-1][:count]]
    return [(float(frequency[k]), float(2.0 * magnitude[k] / window.sum())) for k in strongest]
