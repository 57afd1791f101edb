"""Each distributed term's force against its formula, at a uniform state."""

import math

import numpy as np
import pytest

from fem_mooring.fluid import Fluid
from fem_mooring.terms import Drag, FroudeKrylov, Gravity, Seabed
from tests.helpers import integrate_force, uniform_system

RHO = 1025.0


def test_gravity_is_net_weight():
    s = uniform_system({"gravity": {}})
    f = integrate_force(s, Gravity())
    assert f[2] == pytest.approx(-2.0 * 9.81 * (1 - RHO / 2000.0), rel=1e-12)
    assert f[0] == f[1] == 0.0


def test_drag_normal_and_tangential():
    # line along x; fluid at rest; cable moves with v = (0.3, 0, 0.4): tangential 0.3, normal 0.4
    s = uniform_system({}, v=(0.3, 0.0, 0.4))
    f = integrate_force(s, Drag(cdn=1.2, cdt=0.2))
    k = 0.5 * RHO * 0.1
    assert f[2] == pytest.approx(-k * 1.2 * 0.4 * 0.4, rel=1e-9)
    assert f[0] == pytest.approx(-k * math.pi * 0.2 * 0.3 * 0.3, rel=1e-9)


def test_drag_uses_velocity_relative_to_current():
    s = uniform_system({}, v=(0.0, 0.0, 0.5), fluid=Fluid(RHO, current=(0.0, 0.0, 0.5)))
    f = integrate_force(s, Drag(cdn=1.0, cdt=0.1))
    np.testing.assert_allclose(f, 0.0, atol=1e-9)


def test_froude_krylov_normal_and_tangential_parts():
    fl = Fluid(RHO, oscillation=(0.2, 0.0, 0.3), frequency=2.0)
    s = uniform_system({}, fluid=fl)
    s.t.value = 0.0  # a_f = A ω cos(0) = (0.4, 0, 0.6)
    f = integrate_force(s, FroudeKrylov(cmn=1.0))
    area = math.pi * 0.1**2 / 4
    assert f[0] == pytest.approx(RHO * area * 0.4, rel=1e-9)  # tangential: ρA a
    assert f[2] == pytest.approx(RHO * area * 2.0 * 0.6, rel=1e-9)  # normal: ρA(1+C_Mn) a


def test_froude_krylov_vanishes_in_still_water():
    s = uniform_system({})
    np.testing.assert_allclose(integrate_force(s, FroudeKrylov(cmn=1.0)), 0.0)


def test_seabed_spring_damper_and_friction():
    # 1 cm below a seabed at z = -20, sinking at 0.1 m/s and sliding at 2 m/s in x
    s = uniform_system({}, z=-20.01, v=(2.0, 0.0, -0.1), depth=20.0)
    sb = Seabed(stiffness=1e5, damping=1e3, friction=0.5, velocity_scale=0.01)
    f = integrate_force(s, sb)
    normal = 1e5 * 0.1 * 0.01 + 1e3 * 0.1 * 0.1
    assert f[2] == pytest.approx(normal, rel=1e-9)
    assert f[0] == pytest.approx(-0.5 * 1e5 * 0.1 * 0.01 * 2.0 / math.hypot(2.0, 0.01), rel=1e-9)


def test_seabed_inactive_above_the_bed():
    s = uniform_system({}, z=-19.0, depth=20.0)
    f = integrate_force(s, Seabed(1e5, 1e3, 0.5, 0.01))
    np.testing.assert_allclose(f, 0.0)


def test_register_term_builds_by_name(monkeypatch):
    """A registered Term subclass is built by make_term; a taken name is refused."""
    from fem_mooring import terms

    class Constant(terms.Term):
        name = "constant_push"

        def __init__(self, f):
            self.f = f

    monkeypatch.setattr(terms, "_CLASSES", dict(terms._CLASSES))
    assert terms.register_term(Constant) is Constant
    assert terms.register_term(Constant) is Constant  # the same class again
    assert isinstance(terms.make_term("constant_push", f=1.0), Constant)
    for taken in ("drag", "tension", "source"):
        other = type("Other", (terms.Term,), {"name": taken})
        with pytest.raises(ValueError, match="taken"):
            terms.register_term(other)
    assert terms.TERMS == ("tension", *terms.TERM_PARAMS)  # scene names unchanged
