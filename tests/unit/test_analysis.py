"""Signal analysis: sub-bin spectral peaks of a decay record (fem_mooring.analysis)."""

import numpy as np
import pytest

from fem_mooring.analysis import peak_periods, refined_peak_periods, spectrum


def decay_record(p1: float, p2: float, dt: float = 0.02, t_end: float = 100.0):
    """Two damped sinusoids, like τ_B of a decay test (the periods fall between FFT bins)."""
    t = np.arange(0.0, t_end, dt)
    y = 3e3 * np.exp(-0.01 * t) * np.sin(2 * np.pi * t / p1 + 0.3)
    y += 2e3 * np.exp(-0.03 * t) * np.sin(2 * np.pi * t / p2 + 1.1)
    return t, y


@pytest.mark.parametrize("p1, p2", [(4.85, 2.2), (5.12, 2.31), (4.69, 2.05)])
def test_refined_peaks_resolve_below_the_bin(p1, p2):
    t, y = decay_record(p1, p2)
    coarse = peak_periods(*spectrum(t, y, 25.0, 100.0), n=2)
    fine = refined_peak_periods(t, y, 25.0, 100.0, n=2)
    periods = [p for p, _ in fine]
    # The FFT bins near 5 s are 0.33 s apart: the bin estimate is off by up to half a bin.
    bin_err = max(abs(coarse[0] - p1), abs(coarse[1] - p2))
    err = max(abs(periods[0] - p1), abs(periods[1] - p2))
    print(f"\nbin error {bin_err:.3f} s, refined error {err:.2e} s, stated {fine[0][1]:.1e} s")
    assert err < 1e-6 and bin_err > 0.01
    for (p, u), exact in zip(fine, (p1, p2), strict=True):
        assert abs(p - exact) <= u + 1e-9  # the stated uncertainty covers the error


@pytest.mark.parametrize("p2", [4.2, 4.4])
def test_refined_peak_uncertainty_covers_merged_peaks(p2):
    """Two peaks closer than the resolution merge into one: the stated uncertainty covers it."""
    t, y = decay_record(4.85, p2)
    (p, u), *_ = refined_peak_periods(t, y, 25.0, 100.0)
    far = refined_peak_periods(*decay_record(4.85, 2.2), 25.0, 100.0)[0][1]
    assert min(abs(p - 4.85), abs(p - p2)) <= u
    assert u > 100 * far  # the merge shows in the uncertainty


def test_pitch_has_the_same_bits_whatever_the_memory_layout():
    """A signal read twice must compare equal to itself (``compare`` of a run with itself
    gives ε = 0): the pitch may not depend on where its arrays sit in memory, as NumPy's
    vectorised arctan2 does in the last bit."""
    from fem_mooring.analysis import pitch_angle
    from fem_mooring.timeseries import atan2, pitch

    rng = np.random.default_rng(5)
    q = rng.standard_normal((3000, 4))
    ref = pitch(q)
    ref2 = pitch_angle(q)
    for off in range(1, 8):
        buf = np.empty(q.size + 8)
        qq = buf[off : off + q.size].reshape(q.shape)
        qq[:] = q
        assert np.array_equal(pitch(qq), ref)
        assert np.array_equal(pitch_angle(qq), ref2)
    n = 5000
    rng = np.random.default_rng(0)  # NumPy's arctan2 differs on 1566 of these, strided
    y, x = rng.standard_normal(n), rng.standard_normal(n)
    base = atan2(y, x)
    K = np.empty((n, 3))
    K[:, 0], K[:, 2] = y, x
    assert np.array_equal(atan2(K[:, 0], K[:, 2]), base)
    for off in range(1, 9):
        yy = np.empty(n + 16)[off : off + n]
        xx = np.empty(n + 16)[(3 * off) % 8 : (3 * off) % 8 + n]
        yy[:], xx[:] = y, x
        assert np.array_equal(atan2(yy, xx), base), off
    assert np.allclose(base, np.arctan2(y, x), rtol=1e-15, atol=0)
