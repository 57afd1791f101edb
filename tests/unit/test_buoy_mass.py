"""Effective mass matrix (Eqs. 10, 15, App. A) and its closed-form inverse."""

import numpy as np
import pytest
from scipy import integrate

from buoy import D0, D1, D2, added_mass_matrix, effective_mass_inverse, effective_mass_matrix
from buoy.mass import inertia_matrix, rigid_body_mass_matrix

RHO = 1025.0


def strip_theory_added_mass(cyl, delta):
    """Added mass from the fluid kinetic energy of strip theory, integrated numerically.

    Section at body height z in [delta - h/2, delta + h/2] has transverse velocity
    (v + omega x z k)_perp and added mass rho C_M1 V / h per metre; axial added mass
    rho V C_M2 acts on v_k. M_ij = sum over sections of e_i-velocity . e_j-velocity.
    """

    def section_velocity(e, z):
        v, w = e[:3], e[3:]
        return (v + np.cross(w, [0.0, 0.0, z]))[:2]

    h = cyl.height
    per_length = RHO * cyl.c_m1 * cyl.volume / h
    out = np.zeros((6, 6))
    eye = np.eye(6)
    for i in range(6):
        for j in range(6):
            val, _ = integrate.quad(
                lambda z: section_velocity(eye[i], z) @ section_velocity(eye[j], z),
                delta - h / 2,
                delta + h / 2,
            )
            out[i, j] = per_length * val
    out[2, 2] += RHO * cyl.volume * cyl.c_m2
    return out


@pytest.mark.parametrize("delta", [0.0, 0.3, -0.7])
def test_added_mass_matches_strip_theory(delta):
    ma = added_mass_matrix(D0.volume, D0.height, D0.c_m1, D0.c_m2, RHO, delta)
    np.testing.assert_allclose(ma, strip_theory_added_mass(D0, delta), rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("cyl", [D0, D1, D2])
@pytest.mark.parametrize("delta", [0.0, 0.25, -1.0])
def test_symmetric_positive_definite(cyl, delta):
    ma = added_mass_matrix(cyl.volume, cyl.height, cyl.c_m1, cyl.c_m2, RHO, delta)
    assert np.array_equal(ma, ma.T)
    # No added yaw inertia for a circular cylinder: positive definite on the other 5 DOF.
    assert np.all(ma[5] == 0.0)
    assert np.linalg.eigvalsh(ma[:5, :5]).min() > 0.0
    me = effective_mass_matrix(cyl, RHO, delta)
    assert np.array_equal(me, me.T)
    assert np.linalg.eigvalsh(me).min() > 0.0


def test_diagonal_at_zero_offset_eq15_corrected():
    me = effective_mass_matrix(D0, RHO, 0.0)
    assert np.count_nonzero(me - np.diag(np.diag(me))) == 0
    m, v, h = D0.mass, D0.volume, D0.height
    expected = [
        m + RHO * v * D0.c_m1,
        m + RHO * v * D0.c_m1,
        m + RHO * v * D0.c_m2,  # the paper prints m + 2 V rho C_M2 / h
        D0.inertia_transverse + RHO * v * D0.c_m1 * h * h / 12,
        D0.inertia_transverse + RHO * v * D0.c_m1 * h * h / 12,
        D0.mass * D0.diameter**2 / 8,
    ]
    np.testing.assert_allclose(np.diag(me), expected, rtol=1e-14)
    ma = added_mass_matrix(v, h, D0.c_m1, D0.c_m2, RHO, 0.4)
    assert np.count_nonzero(ma - np.diag(np.diag(ma))) == 4  # only surge-pitch, sway-roll


@pytest.mark.parametrize("cyl", [D0, D1, D2])
@pytest.mark.parametrize("delta", [0.0, 0.2, -0.9, 2.0])
def test_closed_form_inverse(cyl, delta):
    me = effective_mass_matrix(cyl, RHO, delta)
    inv = effective_mass_inverse(cyl, RHO, delta)
    np.testing.assert_allclose(inv, np.linalg.inv(me), rtol=1e-12, atol=1e-16)


def test_inverse_without_added_mass():
    me = effective_mass_matrix(D0, RHO, 0.5, added_mass=False)
    np.testing.assert_allclose(
        effective_mass_inverse(D0, RHO, 0.5, added_mass=False), np.linalg.inv(me), rtol=1e-13
    )


@pytest.mark.parametrize(
    "args, param",
    [
        ((0.0, [1, 2, 3]), "mass"),
        ((1.0, [1, -2, 3]), "inertia must be positive definite"),
        ((1.0, [1, 0, 3]), "inertia must be positive definite"),
        ((1.0, [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "symmetric"),
        ((1.0, [1, 2]), "inertia must be finite with shape"),
    ],
)
def test_bad_mass_properties(args, param):
    with pytest.raises(ValueError, match=param):
        rigid_body_mass_matrix(*args)


def test_bad_added_mass_inputs():
    with pytest.raises(ValueError, match="volume"):
        added_mass_matrix(-1.0, 2.0, 0.6, 0.5, RHO)
    with pytest.raises(ValueError, match="height"):
        added_mass_matrix(8.4, 0.0, 0.6, 0.5, RHO)
    with pytest.raises(ValueError, match="rho"):
        added_mass_matrix(8.4, 2.0, 0.6, 0.5, 0.0)
    np.testing.assert_array_equal(inertia_matrix([1.0, 2.0, 3.0]), np.diag([1.0, 2.0, 3.0]))
