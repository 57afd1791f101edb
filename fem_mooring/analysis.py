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

    e = np.asarray(direction, float)
    k = np.array([rotation_matrix(b).T @ np.array([0.0, 0.0, 1.0]) for b in quaternions])
    return np.arctan2(k @ e, k[:, 2])


def spectrum(t: np.ndarray, y: np.ndarray, t0: float, t1: float):
    """One-sided amplitude spectrum of y on [t0, t1]: (periods [s], amplitudes)."""
    t = np.asarray(t, float)
    sel = (t >= t0) & (t <= t1)
    ts, ys = t[sel], np.asarray(y, float)[sel]
    dt = np.median(np.diff(ts))
    tu = np.arange(ts[0], ts[-1], dt)
    yu = np.interp(tu, ts, ys)
    yu = (yu - yu.mean()) * np.hanning(len(yu))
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
