"""Linear stability bounds of the explicit schemes on the LLF–DG operator.

Anchors: Cockburn & Shu (2001, J. Sci. Comput. 16, Table 2.2) give the largest a Δt/h of
upwind DG with the (P + 1)-stage, order-(P + 1) Runge–Kutta schemes: 0.333 for P = 1 with
RK2 and 0.209 for P = 2 with RK3; RK3 with P = 1 gives 0.409.  In the code's CFL number
C = λ Δt (2P + 1)/h these are (2P + 1) times larger.
"""

import numpy as np
import pytest

from fem_mooring.stability import (
    Scheme,
    axis_intervals,
    cfl_bound,
    dg_spectrum,
    stability_function,
    stability_polynomial,
    stable_step,
)

SSP = Scheme("ssp", (("ts_ssp_type", "rks3"), ("ts_ssp_nstages", "4")))
RK3 = Scheme("rk", (("ts_rk_type", "3bs"),))
RK2 = Scheme("rk", (("ts_rk_type", "2a"),))


def test_stability_polynomial_of_ssp_rk3_with_four_stages():
    # SSPRK(4,3): R(z) = 1 + z + z²/2 + z³/6 + z⁴/48
    np.testing.assert_allclose(
        stability_polynomial(SSP), [1, 1, 1 / 2, 1 / 6, 1 / 48], rtol=1e-9, atol=1e-12
    )


def test_polynomial_matches_petsc_step():
    z = np.array([-0.7 + 0.3j, 2.0j, -3.0])
    np.testing.assert_allclose(
        np.polynomial.polynomial.polyval(z, stability_polynomial(SSP)),
        stability_function(SSP, z),
        rtol=1e-12,
    )


def test_upwind_spectrum_is_dissipative_and_conservative():
    for p in (1, 3, 6):
        z = dg_spectrum(p, 1.0)
        assert np.max(z.real) < 1e-10  # no growing mode
        assert np.min(np.abs(z)) < 1e-10  # the constant state (θ = 0) is conserved


@pytest.mark.parametrize(
    "scheme, degree, literature",
    [(RK2, 1, 0.333), (RK3, 1, 0.409), (RK3, 2, 0.209)],
)
def test_bound_reproduces_cockburn_shu(scheme, degree, literature):
    assert cfl_bound(scheme, degree) / (2 * degree + 1) == pytest.approx(literature, abs=2e-3)


def test_bound_decreases_with_degree_and_forward_euler_is_never_stable():
    bounds = [cfl_bound(SSP, p) for p in range(1, 9)]
    assert all(a > b for a, b in zip(bounds, bounds[1:]))
    assert cfl_bound(Scheme("euler"), 2) == 0.0


def test_axis_intervals_and_stable_step():
    r_real, r_imag = axis_intervals(SSP)
    # |R(iy)|² = 1 + y⁴ (y⁴ + 16 y² − 96)/2304 for SSPRK(4,3): r_imag² = √160 − 8
    assert r_imag == pytest.approx(np.sqrt(np.sqrt(160.0) - 8.0), rel=1e-3)
    R = np.polynomial.polynomial.polyval(-r_real, stability_polynomial(SSP))
    assert abs(R) == pytest.approx(1.0, abs=1e-4)  # the real interval ends on |R| = 1
    assert stable_step(SSP, np.array([-100.0])) == pytest.approx(r_real / 100.0, rel=1e-12)
    assert stable_step(SSP, np.array([], dtype=complex)) == np.inf


def test_stable_step_fast_path_matches_the_table():
    """Negative reals by the real interval, the rest by the memoised table: the same step
    as the table on all eigenvalues at once (the former single path)."""
    from fem_mooring.stability import Scheme, _table_step, stable_step

    rng = np.random.default_rng(7)
    scheme = Scheme("ssp", (("ts_ssp_type", "rks3"), ("ts_ssp_nstages", "4")))
    for _ in range(50):
        reals = -(10.0 ** rng.uniform(-1, 4, rng.integers(0, 4)))
        cplx = 10.0 ** rng.uniform(-1, 4, rng.integers(0, 3)) * np.exp(
            1j * rng.uniform(0.5 * np.pi, np.pi, 1)
        )
        growing = rng.uniform(0.1, 10.0, rng.integers(0, 2))
        lam = np.concatenate([reals, cplx, growing, [0.0]]).astype(complex)
        nz = lam[np.abs(lam) > 0]
        want = _table_step(scheme, tuple(nz.tolist())) if nz.size else np.inf
        assert stable_step(scheme, lam) == pytest.approx(want, rel=1e-12)
