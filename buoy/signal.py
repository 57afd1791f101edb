"""Time derivatives of sampled signals, for the inverse model (:mod:`buoy.identify`).

Two documented methods (errors measured in ``tests/unit/test_identify.py``, numbers in
docs/buoy.md, "The inverse model"):

* ``"savgol"``: Savitzky-Golay differentiation, the derivative of the least-squares
  polynomial of degree ``order`` through ``window`` samples centred on each sample
  (``scipy.signal.savgol_filter(..., deriv=1)``; at the ends of the record the polynomial
  of the first/last window). For a smooth signal the error falls as ``dt^order`` at a fixed
  number of samples; it smooths white noise (the variance of the derivative falls as
  ``window^-3``). Works on any record; apply it to the whole record and cut the window out
  afterwards so that no end of the polynomial fit lies inside the window.
* ``"spectral"``: the derivative of the trigonometric interpolant (FFT, ``i omega Y``, the
  Nyquist mode dropped). Exact to round-off for a band-limited signal sampled over whole
  periods; wrong (Gibbs) for anything else, so only for windows of whole periods of a
  periodic response.
"""

from __future__ import annotations

import numpy as np

METHODS = ("savgol", "spectral")


def uniform_step(time: np.ndarray, rtol: float = 1e-3) -> float:
    """The sampling step of a uniform time series [s].

    Raises:
        ValueError: fewer than two samples, non-increasing or non-uniform times.
    """
    t = np.asarray(time, float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("time must hold at least two samples")
    d = np.diff(t)
    dt = float(np.median(d))
    if not dt > 0 or np.max(np.abs(d - dt)) > rtol * dt:
        raise ValueError(
            f"time must be uniformly sampled (steps {d.min():.6g}..{d.max():.6g} s); "
            "resample the record first"
        )
    return dt


def differentiate(
    time: np.ndarray, y: np.ndarray, method: str = "savgol", window: int = 11, order: int = 4
) -> np.ndarray:
    """dy/dt along axis 0 of uniformly sampled ``y`` (units of y per second).

    Args:
        time: (n,) uniform sample times [s]. y: (n, ...) samples.
        method: ``"savgol"`` or ``"spectral"`` (module docstring).
        window: Savitzky-Golay window length in samples (odd, > order).
        order: Savitzky-Golay polynomial degree.
    """
    from scipy.signal import savgol_filter

    dt = uniform_step(time)
    y = np.asarray(y, float)
    if method == "savgol":
        if window % 2 == 0 or window <= order or window > len(y):
            raise ValueError(
                f"savgol window must be odd, > order = {order} and <= {len(y)} samples, "
                f"got {window}"
            )
        return savgol_filter(y, window, order, deriv=1, delta=dt, axis=0, mode="interp")
    if method == "spectral":
        n = len(y)
        spec = np.fft.rfft(y, axis=0)
        omega = 2.0 * np.pi * np.fft.rfftfreq(n, dt)
        shape = (-1,) + (1,) * (y.ndim - 1)
        spec = spec * (1j * omega).reshape(shape)
        if n % 2 == 0:
            spec[-1] = 0.0
        return np.fft.irfft(spec, n, axis=0)
    raise ValueError(f"differentiation method must be one of {METHODS}, got {method!r}")
