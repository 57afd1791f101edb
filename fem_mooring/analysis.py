"""Signal analysis of the paper's §4.4: Fourier amplitudes, phase, tension ranges, spectra."""

from __future__ import annotations

import numpy as np


def window(t: np.ndarray, period: float, cycles: int) -> np.ndarray:
    """Mask of the last ``cycles`` full periods of the record."""
    t = np.asarray(t)
    return t >= t[-1] - cycles * period - 1e-9 * period


def fourier(t: np.ndarray, y: np.ndarray, period: float) -> tuple[float, float]:
    """First-order Fourier amplitude and phase of y over a whole number of periods.

    a = (2/τ) ∫ y e^{−iωt} dt over the window τ (trapezoid rule on the samples); returns
    (|a|, arg a).  On a window of whole periods this is the motion amplitude at the
    excitation frequency (paper §4.4).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    w = 2.0 * np.pi / period
    tau = t[-1] - t[0]
    f = (y - y.mean()) * np.exp(-1j * w * t)
    a = 2.0 / tau * (np.diff(t) * (f[1:] + f[:-1]) / 2.0).sum()  # np.trapz's own formula
    return float(abs(a)), float(np.angle(a))


def phase_x(xb: np.ndarray, xc: np.ndarray) -> float:
    """φ̂_x = arccos(η_B·η_C / (|η_B||η_C|)) of the x-motions of B and C (Eq. 27) [rad]."""
    b = np.asarray(xb, float) - np.mean(xb)
    c = np.asarray(xc, float) - np.mean(xc)
    nb, nc = np.linalg.norm(b), np.linalg.norm(c)
    if nb == 0 or nc == 0:
        return float("nan")
    return float(np.arccos(np.clip(b @ c / (nb * nc), -1.0, 1.0)))


def tension_range(T: np.ndarray) -> float:
    """τ̂ = max τ − min τ (Eqs. 28–29); independent of T0 [N]."""
    return float(np.max(T) - np.min(T))


def pitch_angle(quaternions: np.ndarray, direction=(1.0, 0.0, 0.0)) -> np.ndarray:
    """Pitch θ [rad]: tilt of the body axis k̂ towards the horizontal ``direction``.

    For the paper's leg in the x–z plane (direction x̂) this is the rotation about +y.
    """
    from buoy.quaternion import rotation_matrix

    from .timeseries import atan2

    e = np.asarray(direction, float)
    k = np.array([rotation_matrix(b)[2] for b in quaternions])  # R^T z = third row of R
    return atan2(k[:, 0] * e[0] + k[:, 1] * e[1] + k[:, 2] * e[2], k[:, 2])


def _uniform(t: np.ndarray, y: np.ndarray, t0: float, t1: float):
    """y on [t0, t1] resampled at its median step, mean removed: (times, values, step)."""
    t = np.asarray(t, float)
    sel = (t >= t0) & (t <= t1)
    ts, ys = t[sel], np.asarray(y, float)[sel]
    dt = np.median(np.diff(ts))
    tu = np.arange(ts[0], ts[-1], dt)
    yu = np.interp(tu, ts, ys)
    return tu, yu - yu.mean(), dt


def spectrum(t: np.ndarray, y: np.ndarray, t0: float, t1: float):
    """One-sided amplitude spectrum of y on [t0, t1]: (periods [s], amplitudes)."""
    _, yu, dt = _uniform(t, y, t0, t1)
    yu = yu * np.hanning(len(yu))
    amp = 2.0 * np.abs(np.fft.rfft(yu)) / np.sum(np.hanning(len(yu)))
    f = np.fft.rfftfreq(len(yu), dt)
    return 1.0 / f[1:], amp[1:]


def peak_periods(
    periods: np.ndarray, amp: np.ndarray, n: int = 2, lo: float = 0.5, hi: float = 20.0
) -> list[float]:
    """Periods of the n highest local maxima of a spectrum in [lo, hi] s, longest first."""
    sel = (periods >= lo) & (periods <= hi)
    p, a = periods[sel], amp[sel]
    idx = [i for i in range(1, len(a) - 1) if a[i] >= a[i - 1] and a[i] >= a[i + 1]]
    idx = sorted(idx, key=lambda i: -a[i])[:n]
    return sorted((float(p[i]) for i in idx), reverse=True)


def _dtft_amplitude(ts: np.ndarray, ys: np.ndarray, win: np.ndarray, f: float) -> float:
    """|Σ w y e^{−2πi f t}| normalised like :func:`spectrum` (continuous in f)."""
    return float(2.0 * abs(np.sum(win * ys * np.exp(-2j * np.pi * f * ts))) / np.sum(win))


def _refine(ts, ys, win, f0: float, df: float) -> float:
    """Frequency of the local maximum of the windowed DTFT within one bin of f0 (golden section)."""
    a, b = f0 - df, f0 + df
    g = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = _dtft_amplitude(ts, ys, win, c), _dtft_amplitude(ts, ys, win, d)
    while b - a > 1e-9 * f0:
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = _dtft_amplitude(ts, ys, win, c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = _dtft_amplitude(ts, ys, win, d)
    return 0.5 * (a + b)


def _damped_fit(
    ts: np.ndarray, ys: np.ndarray, freqs: list[float]
) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares fit of c + Σ A_k e^{−ζ_k t} cos(2π f_k t) + B_k e^{−ζ_k t} sin(2π f_k t).

    Returns the fitted frequencies [Hz] and their standard errors from the Jacobian.
    """
    from scipy.optimize import least_squares

    tt = ts - ts[0]

    def model(x):
        y = np.full_like(tt, x[0])
        for k in range(len(freqs)):
            a, b, z, f = x[1 + 4 * k : 5 + 4 * k]
            e = np.exp(-z * tt)
            y += e * (a * np.cos(2 * np.pi * f * tt) + b * np.sin(2 * np.pi * f * tt))
        return y

    x0 = [0.0]
    for f in freqs:  # linear amplitudes at the given frequency, no decay, as a start
        c, s_ = np.cos(2 * np.pi * f * tt), np.sin(2 * np.pi * f * tt)
        a, b = np.linalg.lstsq(np.column_stack((c, s_)), ys, rcond=None)[0]
        x0 += [a, b, 0.0, f]
    sol = least_squares(lambda x: model(x) - ys, x0, x_scale="jac")
    dof = max(len(ys) - len(x0), 1)
    cov = np.linalg.pinv(sol.jac.T @ sol.jac) * (2.0 * sol.cost / dof)
    idx = [4 + 4 * k for k in range(len(freqs))]
    return sol.x[idx], np.sqrt(np.abs(np.diag(cov)[idx]))


def refined_peak_periods(
    t: np.ndarray,
    y: np.ndarray,
    t0: float,
    t1: float,
    n: int = 2,
    lo: float = 0.5,
    hi: float = 20.0,
) -> list[tuple[float, float]]:
    """Spectral peak periods of y on [t0, t1] finer than the FFT bin, with an uncertainty.

    The bins of :func:`spectrum` are 1/(t1 − t0) apart in frequency (over [25, 100] s the bins
    near 5 s are 0.33 s apart in period). Each of the n highest FFT peaks in [lo, hi] s is
    refined in two independent ways: (a) the maximum of the Hann-windowed discrete-time
    Fourier transform (the limit of infinite zero padding), by golden-section search within
    one bin; (b) a least-squares fit of n damped sinusoids plus a constant, started from (a).
    The period reported is (b); its uncertainty is the larger of the fit's standard error and
    the difference between (a) and (b) — (a) is biased by the leakage of the other peaks and by
    the decay, (b) by what the signal has beyond n damped modes (nonlinearity).

    Returns:
        ``[(period [s], uncertainty [s]), ...]``, longest period first.
    """
    tu, yu, dt = _uniform(t, y, t0, t1)
    df = 1.0 / (len(tu) * dt)
    periods, amp = spectrum(t, y, t0, t1)
    f_dtft = [
        _refine(tu, yu, np.hanning(len(tu)), 1.0 / p, df)
        for p in peak_periods(periods, amp, n=n, lo=lo, hi=hi)
    ]
    if not f_dtft:
        return []
    f_fit, f_err = _damped_fit(tu, yu, f_dtft)
    out = []
    for fa, fb, eb in zip(f_dtft, f_fit, f_err, strict=True):
        pb = 1.0 / fb
        out.append((float(pb), float(max(abs(1.0 / fa - pb), eb / fb**2))))
    return sorted(out, reverse=True)
