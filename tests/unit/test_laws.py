"""Constitutive laws (paper Table 1, shared reference)."""

import numpy as np
import pytest

from fem_mooring.laws import make_law
from tests.helpers import POLYESTER


def test_polynomial_law_reproduces_table1_linearised_stiffness():
    # reference: dT/dε = 4.75 MN at ε = 1.05 %, where T = 54.9 kN (the net buoyancy)
    law = make_law("polynomial", coefficients=POLYESTER, damping=2.38e3)
    assert law.elastic(0.0105) == pytest.approx(54.9e3, rel=2e-3)
    assert law.tangent(0.0105) == pytest.approx(4.75e6, rel=2e-3)


def test_polynomial_law_monotonic_and_tangent_matches_difference():
    law = make_law("polynomial", coefficients=POLYESTER)
    eps = np.linspace(1e-4, 0.1, 400)
    k = law.tangent(eps)
    assert np.all(k > 4.3e6)
    h = 1e-7
    fd = (law.elastic(eps + h) - law.elastic(eps - h)) / (2 * h)
    np.testing.assert_allclose(k, fd, rtol=1e-6)


@pytest.mark.parametrize(
    "name,kw",
    [
        ("linear", {"EA": 1e6}),
        ("viscoelastic", {"EA": 1e6, "damping": 10.0}),
        ("polynomial", {"coefficients": POLYESTER}),
    ],
)
def test_every_law_is_zero_in_compression_and_never_negative(name, kw):
    law = make_law(name, **kw)
    assert law.tension_np(-0.01) == 0.0
    assert law.tension_np(0.0) == 0.0
    assert law.tension_np(0.01) > 0.0
    if law.viscous:  # a large negative strain rate cannot make a taut rope push
        assert law.tension_np(1e-4, -1e6) == 0.0


def test_viscoelastic_rate_term():
    law = make_law("viscoelastic", EA=2e6, damping=5e3)
    assert law.tension_np(0.01, 0.2) == pytest.approx(2e6 * 0.01 + 5e3 * 0.2)


def test_unknown_law_name():
    with pytest.raises(ValueError, match="unknown name 'hooke'"):
        make_law("hooke", EA=1.0)
