"""Phase-compensated comparison of two time series (paper §6.3, Eqs. 37-38, Table 4).

Over a window of whole periods T_p at the end of both records (the other record is
linearly interpolated onto the reference's samples when the grids differ), with ``r`` the
reference signal and ``x`` the other, both taken relative to the reference's window mean:

* Ψ [deg]: the lag of the maximum of the circular cross-correlation
  ``c(tau) = sum_t x(t - tau) r(t)`` (each signal's own mean removed), searched over
  ``|tau| <= T_p / 2``, first on the samples and then refined below one sample by
  maximising the trigonometric interpolant of c (band-limited, exact for a shift of a
  periodic band-limited signal; Newton's method on c' = 0); ``Psi = 360 tau / T_p``.
  Ψ > 0: x leads the reference.
* ε (Eq. 37): ``sum |y - r| / sum |r|`` with ``y(t) = x(t - Psi T_p / 360)`` (Eq. 38), y
  obtained by the same trigonometric interpolation (the window holds whole periods of a periodic
  signal; the shift is exact for band-limited x).
"""

from __future__ import annotations

import math

import numpy as np

from buoy.signal import uniform_step


def _correlation(x: np.ndarray, r: np.ndarray):
    """c(tau), c'(tau), c''(tau) for a lag tau in samples (continuous), from the FFTs."""
    n = len(x)
    prod = np.fft.fft(x) * np.conj(np.fft.fft(r)) / n
    k = np.fft.fftfreq(n) * n
    if n % 2 == 0:
        prod[n // 2] = prod[n // 2].real  # the Nyquist term as a cosine
    wk = -2j * np.pi * k / n

    def c(tau: float, d: int = 0) -> float:
        return float(np.real(np.sum(prod * wk**d * np.exp(wk * tau))))

    return c


def shift(x: np.ndarray, tau: float) -> np.ndarray:
    """``x(t - tau dt)`` of a periodic sampled signal: ``np.roll`` for an integer tau, else
    trigonometric interpolation."""
    if tau == round(tau):
        return np.roll(np.asarray(x, float), int(round(tau)))
    n = len(x)
    k = np.fft.fftfreq(n) * n
    spec = np.fft.fft(x) * np.exp(-2j * np.pi * k * tau / n)
    if n % 2 == 0:
        spec[n // 2] = spec[n // 2].real * math.cos(math.pi * tau)
    return np.real(np.fft.ifft(spec))


def lag(x: np.ndarray, r: np.ndarray, samples_per_period: float, refine: bool = True) -> float:
    """The lag tau [samples] that maximises ``sum x(t - tau) r(t)`` (module docstring).

    The best integer lag over ``|tau| <= T_p / 2`` is refined by Newton's method on c'(tau)
    = 0 within one sample of it; a refined lag within 1e-9 samples of an integer, or one that
    raises c by no more than 1e-12 relative, is that integer (``refine=False``: the integer
    lag, i.e. to one sample).
    """
    x = np.asarray(x, float) - np.mean(x)
    r = np.asarray(r, float) - np.mean(r)
    c = _correlation(x, r)
    half = int(math.floor(samples_per_period / 2))
    taus = np.arange(-half, half + 1)
    m0 = float(taus[int(np.argmax([c(float(m)) for m in taus]))])
    if not refine:
        return m0
    tau = m0
    for _ in range(30):
        d2 = c(tau, 2)
        if not d2 < 0:  # not at a maximum: bisect towards the larger neighbour
            tau = m0 + 0.5 * np.sign(c(m0 + 0.5) - c(m0 - 0.5))
            continue
        step = -c(tau, 1) / d2
        tau = min(max(tau + step, m0 - 1.0), m0 + 1.0)
        if abs(step) < 1e-12:
            break
    if abs(tau - round(tau)) < 1e-9:
        return float(round(tau))
    # A refinement that raises the correlation by no more than its round-off is no lag:
    # the autocorrelation of a slowly varying signal is flat enough near its maximum for
    # Newton to wander off it by round-off alone.
    c0 = c(m0)
    if c(float(tau)) <= c0 + 1e-12 * abs(c0):
        return m0
    return float(tau)


def compare_signals(x: np.ndarray, r: np.ndarray, dt: float, period: float) -> dict:
    """ε and Ψ of x against the reference r on a window of whole periods.

    Returns:
        ``{"epsilon": ε [-], "psi_deg": Ψ [deg], "lag_s": the lag [s]}``.
    """
    spp = period / dt
    if np.array_equal(x, r):  # a record against itself: exactly no lag and no error
        return {"epsilon": 0.0, "psi_deg": 0.0, "lag_s": 0.0}
    tau = lag(x, r, spp)
    mean = float(np.mean(r))
    y = shift(np.asarray(x, float) - mean, tau)
    ref = np.asarray(r, float) - mean
    den = float(np.sum(np.abs(ref)))
    eps = float(np.sum(np.abs(y - ref)) / den) if den > 0 else math.nan
    return {"epsilon": eps, "psi_deg": 360.0 * tau / spp, "lag_s": tau * dt}


def common_window(t_ref: np.ndarray, t_other: np.ndarray, period: float, cycles: int):
    """Mask of the reference's samples in the last ``cycles`` whole periods that both
    records cover, as a half-open window ``[t1 - cycles T_p, t1)`` (whole periods).

    Raises:
        ValueError: the records share less than ``cycles`` periods, or bad sampling.
    """
    dt = uniform_step(t_ref)
    t1 = min(float(t_ref[-1]), float(t_other[-1]))
    t0 = t1 - cycles * period
    if t0 < max(float(t_ref[0]), float(t_other[0])) - 1e-6 * dt:
        raise ValueError(
            f"the records share {t1 - max(t_ref[0], t_other[0]):.4g} s, less than "
            f"{cycles} cycle(s) of T_p = {period:g} s"
        )
    n = int(round(cycles * period / dt))
    i1 = int(np.searchsorted(t_ref, t1 - 1e-6 * dt, side="left"))  # samples before t1
    mask = np.zeros(len(t_ref), bool)
    mask[max(i1 - n, 0) : i1] = True
    return mask


def compare(
    t_ref, ref: dict, t_other, other: dict, quantities, period: float, cycles: int = 5
) -> dict:
    """Table 4's row: ε and Ψ per quantity, and the mean ε (Ē).

    Args:
        t_ref, ref: the reference's times [s] and signals (name -> array).
        t_other, other: the other record. quantities: names to compare.
        period: T_p [s]. cycles: the number of final periods compared.
    """
    mask = common_window(np.asarray(t_ref), np.asarray(t_other), period, cycles)
    ts = np.asarray(t_ref)[mask]
    dt = uniform_step(ts)
    out = {}
    for q in quantities:
        for name, rec in (("reference", ref), ("other", other)):
            if q not in rec:
                raise ValueError(
                    f"quantity {q!r} is not in the {name} record (it has {sorted(rec)})"
                )
        x = np.interp(ts, t_other, other[q])
        out[q] = compare_signals(x, np.asarray(ref[q])[mask], dt, period)
    out["mean_epsilon"] = float(np.mean([out[q]["epsilon"] for q in quantities]))
    out["window"] = [float(ts[0]), float(ts[-1] + dt)]
    return out
