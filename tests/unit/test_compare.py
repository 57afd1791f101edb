"""Phase-compensated comparison ε, Ψ (fem_mooring/comparison.py, paper Eqs. 37-38)."""

from __future__ import annotations

import numpy as np
import pytest

from fem_mooring.comparison import compare, compare_signals, lag

T, DT = 5.0, 0.02
W = 2 * np.pi / T


def _x(t):
    return 3.0 + np.sin(W * t) + 0.4 * np.sin(2 * W * t + 0.7) + 0.1 * np.cos(5 * W * t)


def _records(shift_s=0.0, scale=1.0, dt_other=DT):
    t = np.arange(0.0, 6 * T + DT / 2, DT)
    to = np.arange(0.0, 6 * T + dt_other / 2, dt_other)
    ref = {"eta_x": _x(t), "tau_B": 1e3 * _x(t + 0.3)}
    oth = {"eta_x": 3.0 + scale * (_x(to + shift_s) - 3.0), "tau_B": 1e3 * _x(to + 0.3 + shift_s)}
    return t, ref, to, oth


def test_a_run_against_itself_is_zero():
    t, ref, _, _ = _records()
    res = compare(t, ref, t, ref, ["eta_x", "tau_B"], T, cycles=3)
    for q in ("eta_x", "tau_B"):
        assert res[q]["epsilon"] == 0.0
        assert res[q]["psi_deg"] == 0.0
    assert res["window"] == pytest.approx([3 * T, 6 * T])


@pytest.mark.parametrize("samples", [17, -40, 3])
def test_shifted_copy_gives_the_shift_to_one_sample(samples):
    """x(t) = ref(t + s): Ψ = 360 s / T_p (x leads), ε = 0 after the compensation."""
    s = samples * DT
    t, ref, to, oth = _records(shift_s=s)
    res = compare(t, ref, to, oth, ["eta_x", "tau_B"], T, cycles=3)
    for q in ("eta_x", "tau_B"):
        assert abs(res[q]["lag_s"] - s) <= DT
        assert res[q]["lag_s"] == pytest.approx(s, abs=1e-6)  # refined: far below a sample
        assert res[q]["psi_deg"] == pytest.approx(360 * s / T, abs=1e-4)
        assert res[q]["epsilon"] < 1e-9


def test_sub_sample_shift_and_unshifted_lag():
    t = np.arange(0.0, 3 * T, DT)
    r = _x(t)
    x = _x(t + 0.37 * DT)
    assert lag(x, r, T / DT) == pytest.approx(0.37, abs=1e-4)
    assert lag(x, r, T / DT, refine=False) == 0.0  # to one sample without the refinement


def test_epsilon_of_a_scaled_copy_is_the_scale_error():
    """y - r = (a - 1) r about the reference mean, so ε = |a - 1| (Eq. 37)."""
    t, ref, to, oth = _records(scale=1.1)
    res = compare(t, ref, to, oth, ["eta_x"], T, cycles=3)
    assert res["eta_x"]["epsilon"] == pytest.approx(0.1, rel=1e-9)
    assert res["eta_x"]["psi_deg"] == pytest.approx(0.0, abs=1e-6)


def test_other_sampling_is_interpolated():
    t, ref, to, oth = _records(shift_s=0.25, dt_other=0.01)
    res = compare(t, ref, to, oth, ["eta_x"], T, cycles=3)
    assert res["eta_x"]["lag_s"] == pytest.approx(0.25, abs=1e-4)
    assert res["eta_x"]["epsilon"] < 1e-3  # linear interpolation, dt = 0.01 s


def test_too_short_and_unknown_quantity():
    t, ref, to, oth = _records()
    with pytest.raises(ValueError, match="less than 7 cycle"):
        compare(t, ref, to, oth, ["eta_x"], T, cycles=7)
    with pytest.raises(ValueError, match="theta"):
        compare(t, ref, to, oth, ["theta"], T, cycles=3)


def test_compare_signals_units():
    r = _x(np.arange(0.0, T, DT))
    res = compare_signals(np.roll(r, 5), r, DT, T)  # np.roll by +5: x(t) = r(t - 5 dt)
    assert res["psi_deg"] == pytest.approx(-360 * 5 * DT / T, abs=1e-6)
