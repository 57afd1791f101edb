"""Equivalent-cylinder geometry against the paper's Table 2 (Eqs. 23-26)."""

import math

import pytest

from buoy import CONE_SLOPE, D0, D1, D2, Cylinder, named_buoy

# Paper Table 2: D [m], I_jj [kg m^2], h_eff [m], h/D [-], z_B [m].
TABLE2 = {
    "D0": (2.1, 2220.0, 2.425, 1.155, -1.837),
    "D1": (1.8, 3221.0, 3.301, 1.834, -2.190),
    "D2": (1.4, 7551.0, 5.457, 3.898, -3.145),
}
BUOYS = {"D0": D0, "D1": D1, "D2": D2}
#: z_B of D1 from Eq. 26 is -2.186 m against the printed -2.190 m (shared reference).
Z_B_D1_TOL = 0.005


@pytest.mark.parametrize("name", sorted(TABLE2))
def test_table2_digits(name):
    diameter, inertia, h_eff, slender, z_b = TABLE2[name]
    cyl = BUOYS[name]
    assert cyl.diameter == diameter
    assert round(cyl.height, 3) == h_eff
    assert round(cyl.slenderness, 3) == slender
    # Table 2 truncates D0 (2220.7 -> 2220) and rounds D1 (3220.6 -> 3221): within 1 unit.
    assert abs(cyl.inertia_transverse - inertia) < 1.0
    if name == "D1":
        assert abs(cyl.z_b_formula - z_b) < Z_B_D1_TOL
    else:
        assert round(cyl.z_b_formula, 3) == z_b
    assert cyl.z_b == z_b  # scenes use the printed value


def test_formulas_independently():
    """h_eff, z_B and inertia recomputed here from Eqs. 23-26 with the cone's 1/3."""
    for cyl in BUOYS.values():
        area = math.pi * cyl.diameter**2 / 4
        k = 0.937 / 2.1
        v_cone = area * k * cyl.diameter / 3
        h_tot = (8.4 - 2 * v_cone) / area + 2 * k * cyl.diameter
        assert cyl.height == pytest.approx(8.4 / area, rel=1e-14)
        assert cyl.z_b_formula == pytest.approx(-h_tot / 2, rel=1e-14)
        r = cyl.diameter / 2
        assert cyl.inertia_transverse == pytest.approx(2900 * (3 * r * r + cyl.height**2) / 12)
        assert cyl.inertia_axial == pytest.approx(2900 * r * r / 2)
    assert CONE_SLOPE == pytest.approx(0.937 / 2.1)


def test_cone_volume_needs_one_third():
    """Eq. 25 as printed (no 1/3) misses Table 2's z_B of D0 by centimetres."""
    area = math.pi * 2.1**2 / 4
    k = 0.937 / 2.1
    v_cone_printed = area * k * 2.1
    z_b_printed = -0.5 * ((8.4 - 2 * v_cone_printed) / area + 2 * k * 2.1)
    assert abs(z_b_printed - (-1.837)) > 0.1
    assert D0.cone_volume == pytest.approx(v_cone_printed / 3)


def test_coefficients_and_scaling():
    assert (D0.c_m1, D0.c_m2, D0.c_d1, D0.c_d2, D0.c_d3) == (0.61, 0.50, 0.57, 0.90, 0.1)
    assert (D2.c_m1, D2.c_m2, D2.c_d1, D2.c_d2, D2.c_d3) == (0.86, 0.16, 0.61, 0.87, 0.1)
    assert (D1.c_m1, D1.c_m2, D1.c_d1, D1.c_d2) == (0.70, 0.33, 0.58, 0.89)
    s = named_buoy("D0", scale_cm1=0.75, scale_cm2=1.25, scale_cd1=0.75, scale_cd2=1.25)
    assert s.c_m1 == pytest.approx(0.75 * 0.61)
    assert s.c_m2 == pytest.approx(1.25 * 0.50)
    assert s.c_d1 == pytest.approx(0.75 * 0.57)
    assert s.c_d2 == pytest.approx(1.25 * 0.90)
    assert s.c_d3 == D0.c_d3 and s.height == D0.height and D0.c_m1 == 0.61


def test_named_buoy_unknown():
    with pytest.raises(ValueError, match="name must be one of 'D0', 'D1', 'D2'"):
        named_buoy("D3")


@pytest.mark.parametrize(
    "kw, param",
    [
        ({"diameter": 0.0}, "diameter"),
        ({"diameter": -1.0}, "diameter"),
        ({"volume": 0.0}, "volume"),
        ({"volume": float("nan")}, "volume"),
        ({"mass": -2900.0}, "mass"),
        ({"c_d1": -0.1}, "c_d1"),
        ({"cone_slope": 5.0}, "volume must exceed"),
    ],
)
def test_bad_cylinder(kw, param):
    args = {"diameter": 2.1, "volume": 8.4, "mass": 2900.0} | kw
    with pytest.raises(ValueError, match=param):
        Cylinder(**args)


def test_bad_scale_factor():
    with pytest.raises(ValueError, match="scale factor for c_m1"):
        D0.scaled(c_m1=-1.0)
