"""Inverse model of the buoy (buoy/identify.py, paper §6.3 Eqs. 30-36, corrected).

Synthetic histories without cables (verification/identify_study.py): D0 with C_M1 x 1.2,
C_D1 x 0.7, C_D2 x 3, Kirchhoff's equations, quad drag, driven at B by a spring-damper and a
periodic pull at T_p = 5 and 7 s. Print the numbers with ``-s``.
"""

from __future__ import annotations

import numpy as np
import pytest

import buoy
from buoy.identify import (
    COEFFICIENTS,
    IdentificationError,
    InverseModel,
    force_noise_std,
    identify,
    solve,
    window_mask,
)
from buoy.signal import differentiate
from verification.identify_study import (
    SCALES,
    add_force_noise,
    relative_errors,
    synthetic_history,
    true_coefficients,
)

CYL = buoy.named_buoy("D0", **SCALES)
TRUTH = true_coefficients(CYL)
CYCLES = 3  # fitted: the last 3 of 4 periods after a one-period ramp


@pytest.fixture(scope="module", params=[5.0, 7.0], ids=["Tp5", "Tp7"])
def history(request):
    series, desc = synthetic_history(CYL, request.param)
    return request.param, series, desc


def _acc(series):
    return differentiate(series.time, np.hstack((series.velocity, series.omega)))


# ------------------------------------------------------------------ differentiation ---
def _signal(t, w):
    y = np.column_stack([np.sin(w * t) + 0.3 * np.sin(3 * w * t + 1.0), np.cos(2 * w * t)])
    dy = np.column_stack(
        [w * np.cos(w * t) + 0.9 * w * np.cos(3 * w * t + 1.0), -2 * w * np.sin(2 * w * t)]
    )
    return y, dy


def test_savgol_error_falls_as_dt_to_the_order():
    """Savitzky-Golay (11 samples, degree 4) on a known signal with harmonics 1-3 of
    T = 5 s: the error falls as dt^4 (observed order 3.9-4.1)."""
    w = 2 * np.pi / 5.0
    errs = []
    for dt in (0.04, 0.02, 0.01):
        t = np.arange(0.0, 15.0, dt)
        y, dy = _signal(t, w)
        e = np.abs(differentiate(t, y, "savgol") - dy)[10:-10].max() / np.abs(dy).max()
        errs.append(e)
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    print(f"savgol relative errors {errs}, orders {orders}")
    assert np.all((orders > 3.7) & (orders < 4.3))
    assert errs[1] < 1e-4  # dt = 0.02 s (results.h5's output_dt): 2.3e-5


def test_spectral_exact_on_whole_periods_and_refuses_a_transient(history):
    w = 2 * np.pi / 5.0
    t = np.arange(0.0, 15.0, 0.02)
    y, dy = _signal(t, w)
    e = np.abs(differentiate(t, y, "spectral") - dy).max() / np.abs(dy).max()
    print(f"spectral relative error {e:.2e}")
    assert e < 1e-11
    tp, series, desc = history
    with pytest.raises(IdentificationError, match="periodic window"):
        identify(series, desc, tp, cycles=CYCLES, method="spectral")


def test_uneven_sampling_is_refused():
    t = np.array([0.0, 0.1, 0.2, 0.35, 0.4])
    with pytest.raises(ValueError, match="uniformly sampled"):
        differentiate(t, np.zeros_like(t))


# ------------------------------------------------------------------------ solver ------
def test_solve_recovers_an_exact_system_and_reports():
    rng = np.random.default_rng(1)
    A = rng.standard_normal((60, 4)) * np.array([1e4, 1e2, 10.0, 1.0])
    c = np.array([0.7, 0.5, 0.4, 2.7])
    res = solve(A, A @ c)
    assert np.allclose(list(res["coefficients"].values()), c, rtol=1e-10)
    assert res["relative_residual"] < 1e-12
    assert res["condition_number"] < 10 < res["condition_number_raw"]


def test_collinear_columns_name_the_coefficients():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((60, 4))
    A[:, 3] = 2.0 * A[:, 2] + 1e-9 * rng.standard_normal(60)
    with pytest.raises(IdentificationError, match=r"C_D\d separately from C_D\d.*condition"):
        solve(A, A @ np.ones(4))


# ------------------------------------------------------------------- recovery (a) -----
def test_quad_recovers_scaled_coefficients(history):
    """(a) within 2 % (added mass) and 5 % (drag); measured: below 1e-4."""
    tp, series, desc = history
    fit = identify(series, desc, tp, cycles=CYCLES)
    err = relative_errors(fit, TRUTH)
    print(f"T_p = {tp}: {fit.coefficients} errors {err} cond {fit.condition_number:.2f}")
    assert abs(err["C_M1"]) < 0.02 and abs(err["C_M2"]) < 0.02
    assert abs(err["C_D1"]) < 0.05 and abs(err["C_D2"]) < 0.05


def test_paper_form_is_inconsistent_with_kirchhoff_histories(history):
    """Eq. 31 as printed on a Kirchhoff history misses C_M2 by more than 10 %: the added
    mass's gyroscopic terms matter, so the inverse model must match the forward one."""
    tp, series, desc = history
    fit = identify(series, desc, tp, cycles=CYCLES, inertia_form="paper")
    err = relative_errors(fit, TRUTH)
    print(f"T_p = {tp}, paper form: errors {err}")
    assert abs(err["C_M2"]) > 0.10


def test_paper_form_recovers_a_paper_form_history():
    series, desc = synthetic_history(CYL, 5.0, inertia_form="paper")
    fit = identify(series, desc, 5.0, cycles=CYCLES, inertia_form="paper")
    err = relative_errors(fit, TRUTH)
    assert max(abs(e) for e in err.values()) < 0.02


# ---------------------------------------------------------------- ind of quad (b) -----
def test_ind_fit_of_quad_history_raises_cd1_as_fig11_predicts(history):
    """(b) Fig. 11: at the same motion the quad drag exceeds the ind drag (the surge force
    grows with the pitch rate, the pitch moment with the surge velocity), so the ind fit
    needs a larger C_D1. Predicted ratio: the least-squares factor between the two models'
    C_D1 columns over the window; the added masses and C_D2 barely move."""
    tp, series, desc = history
    fit = identify(series, desc, tp, cycles=CYCLES, model="ind")
    mask = window_mask(series.time, fit.window, tp)
    win, acc = series.select(mask), _acc(series)[mask]
    aq, _ = InverseModel(desc, "quad").system(win, acc)
    ai, _ = InverseModel(desc, "ind").system(win, acc)
    k = float(ai[:, 2] @ aq[:, 2] / (ai[:, 2] @ ai[:, 2]))
    ratio = fit.coefficients["C_D1"] / TRUTH["C_D1"]
    err = relative_errors(fit, TRUTH)
    print(f"T_p = {tp}: ind fit {fit.coefficients}, C_D1 ratio {ratio:.5f}, predicted {k:.5f}")
    assert ratio > 1.0 and k > 1.0
    assert abs(ratio - k) < 0.1 * (k - 1.0)
    assert abs(err["C_M1"]) < 0.01 and abs(err["C_D2"]) < 0.01


# ------------------------------------------------------------------------ noise (c) ---
def test_force_noise_shifts_cm1_less_than_the_propagated_bound(history):
    """(c) White noise of 1 % of each force component's rms: the shift of C_M1 stays below
    4 sigma, sigma from linear propagation through Eq. 36 (force_noise_std); sigma itself
    is below 0.2 % of C_M1."""
    tp, series, desc = history
    clean = identify(series, desc, tp, cycles=CYCLES)
    noisy = identify(add_force_noise(series, 0.01, seed=0), desc, tp, cycles=CYCLES)
    mask = window_mask(series.time, clean.window, tp)
    inv = InverseModel(desc, "quad")
    win = series.select(mask)
    A, _ = inv.system(win, _acc(series)[mask])
    rms = np.sqrt(np.mean(series.forces**2, axis=0))
    sigma = force_noise_std(inv, win, A, 0.01 * rms)
    shift = noisy.coefficients["C_M1"] - clean.coefficients["C_M1"]
    print(f"T_p = {tp}: C_M1 shift {shift:.2e}, sigma {sigma}")
    assert abs(shift) < 4.0 * sigma["C_M1"]
    assert sigma["C_M1"] < 2e-3 * TRUTH["C_M1"]


# ---------------------------------------------------------------------- bad input -----
def test_no_heave_names_cm2_and_cd2(history):
    tp, series, desc = history
    flat = series.select(np.ones(len(series.time), bool))
    flat.velocity = flat.velocity.copy()
    flat.velocity[:, 2] = 0.0
    with pytest.raises(IdentificationError, match=r"cannot identify C_M2, C_D2 .*no heave"):
        identify(flat, desc, tp, cycles=CYCLES)


def test_too_few_samples_per_period(history):
    tp, series, desc = history
    coarse = series.select(np.arange(len(series.time)) % 20 == 0)
    with pytest.raises(IdentificationError, match="too few samples per period"):
        identify(coarse, desc, tp, cycles=CYCLES)


def test_window_without_a_full_cycle(history):
    tp, series, desc = history
    t1 = float(series.time[-1])
    with pytest.raises(IdentificationError, match="less than one full cycle"):
        identify(series, desc, tp, window=(t1 - 0.6 * tp, t1))


def test_coefficient_names():
    assert COEFFICIENTS == ("C_M1", "C_M2", "C_D1", "C_D2")


def test_non_finite_samples_in_the_window(history):
    tp, series, desc = history
    bad = series.select(np.ones(len(series.time), bool))
    bad.forces = bad.forces.copy()
    bad.forces[-5, 0, 2] = np.nan
    with pytest.raises(IdentificationError, match="non-finite state or force"):
        identify(bad, desc, tp, cycles=CYCLES)
