"""Shock capturing: the smoothness indicator, the activation, the viscous stress."""

import math

import numpy as np
import pytest

from fem_mooring.errors import SceneError
from fem_mooring.laws import make_law
from fem_mooring.line import EndSpec, LineSpec
from fem_mooring.scene import load
from fem_mooring.system import CableSystem
from fem_mooring.viscosity import ViscositySpec, legendre_vandermonde, ramp, smoothness
from tests.helpers import CASES

EA, GAMMA0, LENGTH, N = 1.0e6, 2.0, 10.0, 4


def system(degree: int, viscosity: ViscositySpec | None, qdeg: int | None = None) -> CableSystem:
    spec = LineSpec(
        "l",
        LENGTH,
        N,
        make_law("linear", EA=EA),
        GAMMA0,
        0.1,
        2000.0,
        {},
        EndSpec("fixed", np.zeros(3)),
        EndSpec("fixed", np.array([LENGTH, 0.0, 0.0])),
    )
    return CableSystem([spec], degree=degree, viscosity=viscosity, quadrature_degree=qdeg)


def set_state(s: CableSystem, q_of_s, v_of_s) -> np.ndarray:
    """Nodal state with q(s), v(s) given as functions of the line coordinate."""
    x = np.zeros(s.size)
    X = x.reshape(-1, 9)
    nodes = s.line_nodes[0].ravel()
    sn = s.lines[0].s_nodes.ravel()
    X[nodes, 0] = sn
    X[nodes, 3:6] = v_of_s(sn)
    X[nodes, 6:9] = q_of_s(sn)
    return x


def test_polynomial_below_degree_p_has_no_top_mode():
    p = 4
    xi = np.polynomial.legendre.leggauss(p + 1)[0] * 0.5 + 0.5
    vinv = np.linalg.inv(legendre_vandermonde(xi))
    vals = np.stack([1.01 + 0.3 * xi - 0.2 * xi**3, 0.1 * xi**2, 0 * xi], axis=-1)[None]
    assert smoothness(vals, vinv)[0] < -25  # round-off only
    vals[0, :, 1] += 1e-3 * xi**4  # a degree-P part appears in the top mode
    assert -12 < smoothness(vals, vinv)[0] < -4


def test_ramp_is_monotone_between_zero_and_one():
    s = np.linspace(-10, 0, 101)
    r = ramp(s, -5.0, 1.0)
    assert r[0] == 0.0 and r[-1] == 1.0 and np.all(np.diff(r) >= 0.0)
    assert ramp(-5.0, -5.0, 1.0) == pytest.approx(0.5)


def test_smooth_state_is_left_untouched():
    """q polynomial of degree P − 1 in s: ν = 0, and the right-hand side equals the one of
    the system without shock capturing."""
    p = 3
    sv = system(p, ViscositySpec())
    s0 = system(p, None, 2 * p + 1)  # the nodal rule that shock capturing selects
    x = set_state(
        sv,
        lambda s: np.stack([1.01 + 1e-3 * (s / LENGTH) ** 2, 0 * s, 0 * s], -1),
        lambda s: np.stack([0 * s, np.sin(s / LENGTH), 0 * s], -1),
    )
    sv.prepare_step(x)
    assert np.all(sv.shock.nu.x.array == 0.0)
    a, b = np.zeros_like(x), np.zeros_like(x)
    sv.rhs(0.0, x, a)
    s0.rhs(0.0, x, b)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)


def test_jump_activates_full_viscosity_in_its_element_only():
    p = 3
    spec = ViscositySpec(coefficient=0.5, threshold=-6.0, width=1.0)
    sv = system(p, spec)
    jump = 0.37 * LENGTH  # inside element 1 of 4
    x = set_state(
        sv,
        lambda s: np.stack([np.where(s < jump, 0.98, 1.02), 0 * s, 0 * s], -1),
        lambda s: np.zeros((len(s), 3)),
    )
    sv.prepare_step(x)
    nu = sv.shock.viscosity(0, x)
    h = LENGTH / N
    full = 0.5 * math.sqrt(EA / GAMMA0) * h / p
    assert nu[1] == pytest.approx(full, rel=1e-12)
    assert np.all(nu[[0, 2, 3]] == 0.0)  # constant elements: no top mode


def test_viscous_stress_dissipates_energy():
    """Energy rate Σ w (γ0 v·v_t + T q/|q|·q_t) is lower with the artificial stress on.

    q is a cubic in s (exact in DG(3), continuous: no jump penalty in the strain equation,
    so the local-DG strain rate is the gradient of v and the damping power is −∫ ν γ0 ε̇²)."""
    p = 3
    spec = ViscositySpec(coefficient=1.0, threshold=-16.0, width=0.05)  # on everywhere
    sv, s0 = system(p, spec), system(p, None, 2 * p + 1)
    x = set_state(
        sv,
        lambda s: np.stack([1.01 + 0.01 * (s / LENGTH) ** 3, 0.02 * (s / LENGTH) ** 2, 0 * s], -1),
        lambda s: np.stack([0.3 * np.sin(3 * s), 0.2 * np.cos(4 * s), 0 * s], -1),
    )

    def rate(sy):
        sy.prepare_step(x)
        xd = np.zeros_like(x)
        sy.rhs(0.0, x, xd)
        X, D = x.reshape(-1, 9), xd.reshape(-1, 9)
        q = X[:, 6:9]
        st = np.linalg.norm(q, axis=1)
        tvec = (EA * np.maximum(st - 1, 0) / st)[:, None] * q
        w = sy.node_weight
        return float(w @ (GAMMA0 * np.sum(X[:, 3:6] * D[:, 3:6], 1) + np.sum(tvec * D[:, 6:9], 1)))

    assert np.max(sv.shock.viscosity(0, x)) > 0.0
    assert rate(sv) < rate(s0)


def test_shock_capturing_selects_the_nodal_rule():
    assert system(3, None).qdeg == 8
    assert system(3, ViscositySpec()).qdeg == 7
    assert system(3, ViscositySpec(), 10).qdeg == 10  # an explicit choice wins


def test_scene_limiter_validation():
    sc = load(CASES / "line2_cyclic.toml", ['discretisation.limiter="viscosity"'])
    assert sc.viscosity == ViscositySpec()
    assert load(CASES / "line2_cyclic.toml").viscosity is None  # off by default
    with pytest.raises(SceneError, match="discretisation.limiter"):
        load(CASES / "line2_cyclic.toml", ['discretisation.limiter="minmod"'])
    with pytest.raises(SceneError, match="discretisation.viscosity"):
        load(CASES / "line2_cyclic.toml", ["discretisation.viscosity.width=1.0"])
    with pytest.raises(SceneError, match="discretisation.viscosity.coefficient"):
        load(
            CASES / "line2_cyclic.toml",
            ['discretisation.limiter="viscosity"', "discretisation.viscosity.coefficient=0"],
        )
