"""Morison drag models: quad (Eqs. 11-13), ind (Eqs. 19-20), xyz (Eqs. 21-22), none."""

import math

import numpy as np
import pytest
from scipy import integrate

from buoy import (
    D0,
    D2,
    HYDRO_MODELS,
    IndependentDrag,
    QuadDrag,
    gauss_lobatto_legendre,
    make_hydro_model,
)

RHO = 1025.0
K1 = 0.5 * RHO * D0.diameter * D0.c_d1  # 1/2 rho D C_D1 [kg/m^2]

#: Combined case for D0: surge v = 1 m/s (fluid at rest) and pitch rate 1 rad/s. The
#: section velocity s(z) = -v - omega z changes sign at z = -1 m, inside the cylinder,
#: so no quadrature is exact. Reference values by scipy.integrate.quad of the exact
#: integrand (split at the sign change): M_j = K1 int z |s| s dz, F_i = K1 int |s| s dz.
COMBINED_V, COMBINED_W = 1.0, 1.0
REF_MOMENT = -1462.99936427  # [N m]
REF_FORCE = -2213.07104703  # [N]
#: |relative error| bounds of the quad moment for increasing GLL points.
CONVERGENCE = {7: 1e-3, 17: 1e-4, 33: 1e-5, 65: 1e-6, 129: 1e-7}


def test_gll_rule():
    x, w = gauss_lobatto_legendre(5)
    np.testing.assert_allclose(x, [-1, -math.sqrt(3 / 7), 0, math.sqrt(3 / 7), 1], atol=1e-14)
    np.testing.assert_allclose(w, [1 / 10, 49 / 90, 32 / 45, 49 / 90, 1 / 10], rtol=1e-13)
    x, w = gauss_lobatto_legendre(7)
    for deg in range(12):  # exact up to degree 2 n - 3 = 11
        assert w @ x**deg == pytest.approx((1 + (-1) ** deg) / (deg + 1), abs=1e-13)
    assert abs(w @ x**12 - 2 / 13) > 1e-4
    x, w = gauss_lobatto_legendre(2)
    np.testing.assert_array_equal(x, [-1.0, 1.0])
    np.testing.assert_allclose(w, [1.0, 1.0])


@pytest.mark.parametrize("n_points", [2, 3, 7, 12])
@pytest.mark.parametrize("v_rel", [(0.7, 0.0, 0.0), (-0.3, 1.2, 0.0), (0.0, -2.0, 0.0)])
def test_pure_translation_quad_equals_ind(n_points, v_rel):
    quad = make_hydro_model("quad", D0, n_points=n_points)
    ind = make_hydro_model("ind", D0)
    u = np.array(v_rel)
    expected = K1 * D0.height * np.linalg.norm(u) * u  # 1/2 rho C_D1 D h |v| v
    for model in (quad, ind):
        force, moment = model.loads(u, (0.0, 0.0, 0.0))
        np.testing.assert_allclose(force, expected, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(moment, 0.0, atol=1e-9)


def test_axial_and_yaw_terms():
    d, h = D0.diameter, D0.height
    k_axial = 0.5 * RHO * (D0.c_d2 * math.pi * d**2 / 4 + D0.c_d3 * d * h)
    k_yaw = 0.5 * RHO * D0.c_d3 * d * h * d**3 / 8
    for name in ("quad", "ind", "xyz"):
        model = make_hydro_model(name, D0)
        force, _ = model.loads((0.0, 0.0, -0.8), (0.0, 0.0, 0.0))
        np.testing.assert_allclose(force, [0, 0, -k_axial * 0.64], rtol=1e-13, atol=1e-12)
    for name in ("quad", "ind"):
        _, moment = make_hydro_model(name, D0).loads((0, 0, 0), (0.0, 0.0, 0.5))
        np.testing.assert_allclose(moment, [0, 0, -k_yaw * 0.25], rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("omega", [(0.0, 0.6, 0.0), (-0.4, 0.3, 0.0)])
def test_pure_rotation_moment(omega):
    """int z |v*| (k x v*) dz = -|w| w int |z|^3 dz = -|w| w h^4 / 32 (v* = -w x z k)."""
    w = np.array(omega)
    exact = -K1 * np.linalg.norm(w) * w * D0.height**4 / 32
    _, m_ind = make_hydro_model("ind", D0).loads((0, 0, 0), w)
    np.testing.assert_allclose(m_ind, exact, rtol=1e-13, atol=1e-12)
    errors = []
    for n in (7, 15, 31, 61):
        force, moment = make_hydro_model("quad", D0, n_points=n).loads((0, 0, 0), w)
        np.testing.assert_allclose(force, 0.0, atol=1e-9)
        errors.append(np.linalg.norm(moment - exact) / np.linalg.norm(exact))
    # |z|^3 has a kink at z = 0: 7 GLL points are within 0.3 %, and the error decreases.
    assert errors[0] < 3e-3
    assert all(a > b for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 1e-5


def test_combined_reference_values():
    h, v, w = D0.height, COMBINED_V, COMBINED_W

    def s(z):
        return -v - w * z

    opts = {"points": [-v / w], "epsabs": 0.0, "epsrel": 1e-13}
    moment, _ = integrate.quad(lambda z: z * abs(s(z)) * s(z), -h / 2, h / 2, **opts)
    force, _ = integrate.quad(lambda z: abs(s(z)) * s(z), -h / 2, h / 2, **opts)
    assert K1 * moment == pytest.approx(REF_MOMENT, rel=1e-9)
    assert K1 * force == pytest.approx(REF_FORCE, rel=1e-9)


def test_combined_convergence():
    for n, tol in CONVERGENCE.items():
        force, moment = QuadDrag.from_cylinder(D0, n_points=n).loads(
            (-COMBINED_V, 0, 0), (0, COMBINED_W, 0)
        )
        assert abs(moment[1] / REF_MOMENT - 1) < tol, n
        assert abs(force[0] / REF_FORCE - 1) < 10 * tol, n
        assert abs(force[1]) < 1e-9 and abs(moment[0]) < 1e-9


def test_offset_moves_the_loads():
    """With the geometric centre at delta k, a uniform flow gives M = delta k x F."""
    delta = 0.4
    u = np.array([0.5, -0.2, 0.1])
    for name in ("quad", "ind"):
        force, moment = make_hydro_model(name, D2, offset=delta).loads(u, (0, 0, 0))
        np.testing.assert_allclose(moment, np.cross([0, 0, delta], force), rtol=1e-12)
        base, _ = make_hydro_model(name, D2).loads(u, (0, 0, 0))
        np.testing.assert_allclose(force, base, rtol=1e-13)
    # Pure pitch about the centre of mass: the strips span [delta - h/2, delta + h/2].
    w, h = 0.05, D2.height
    k1 = 0.5 * RHO * D2.diameter * D2.c_d1
    lo, hi = delta - h / 2, delta + h / 2
    f_ref, _ = integrate.quad(lambda z: -abs(w * z) * w * z, lo, hi, points=[0.0])
    m_ref, _ = integrate.quad(lambda z: -z * abs(w * z) * w * z, lo, hi, points=[0.0])
    f_q, m_q = make_hydro_model("quad", D2, offset=delta, n_points=401).loads((0, 0, 0), (0, w, 0))
    assert f_q[0] == pytest.approx(k1 * f_ref, rel=1e-6) and f_q[0] < 0.0
    assert m_q[1] == pytest.approx(k1 * m_ref, rel=1e-6)


def test_xyz_and_none():
    xyz = make_hydro_model("xyz", D0)
    assert xyz.translation_only
    f_x, m_x = xyz.loads((0.3, 0.4, 0.1), (0.5, 0.5, 0.5))
    f_i, _ = make_hydro_model("ind", D0).loads((0.3, 0.4, 0.1), (0.0, 0.0, 0.0))
    np.testing.assert_allclose(f_x, f_i, rtol=1e-14)
    np.testing.assert_array_equal(m_x, 0.0)
    none = make_hydro_model("none")
    assert not none.added_mass and not none.translation_only
    f, m = none.loads((1.0, 2.0, 3.0), (1.0, 1.0, 1.0))
    np.testing.assert_array_equal(np.concatenate((f, m)), 0.0)
    assert set(HYDRO_MODELS) == {"quad", "ind", "xyz", "none"}


def test_unknown_model():
    with pytest.raises(ValueError, match=r"hydro model name.*'quad', 'ind', 'xyz', 'none'.*'cfd'"):
        make_hydro_model("cfd", D0)


@pytest.mark.parametrize("n_points", [-3, 0, 1, 2.5, "7"])
def test_bad_quadrature_points(n_points):
    with pytest.raises(ValueError, match="n_points must be an integer >= 2"):
        make_hydro_model("quad", D0, n_points=n_points)
    with pytest.raises(ValueError, match="n_points"):
        make_hydro_model("ind", D0, n_points=n_points)


@pytest.mark.parametrize(
    "kw, param",
    [({"diameter": 0.0}, "diameter"), ({"rho": -1.0}, "rho"), ({"height": float("inf")}, "height")],
)
def test_bad_model_parameters(kw, param):
    args = {"diameter": 2.1, "height": 2.4, "c_d1": 0.5, "c_d2": 0.9} | kw
    with pytest.raises(ValueError, match=param):
        IndependentDrag(**args)
