"""Per-line integrals of a two-line system against their analytic values.

Two lines of different length, element count and mass share one mesh and one compiled form;
the implicit form mixes the nodal rule (degree 2P + 1, the added mass) with the volume rule
(2P + 2).  An assembly that hands a kernel the cells of another line (DOLFINx 0.9.0 with two
rules on one cell tag: one line's integrals counted twice, the other's dropped) fails here,
on every platform, in seconds (the system is from ``verification.quadrature_rules``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fem_mooring.system import CableSystem
from verification.quadrature_rules import DIAMETER, LINES, RHO, G, two_line_system


def _state(s: CableSystem) -> np.ndarray:
    """Vertical, unstretched lines (q = ẑ, T = 0) moving sideways: v = x̂."""
    x = np.zeros(s.size)
    X = x.reshape(-1, 9)
    for k, line in enumerate(s.lines):
        nodes = s.line_nodes[k].ravel()
        X[nodes, 2] = -80.0 + line.s_nodes.ravel()
        X[nodes, 3] = 1.0
        X[nodes, 8] = 1.0
    return x


def _end_weights(degree: int) -> np.ndarray:
    """φ_i(ξ = 1) of the Lagrange basis on the Gauss–Legendre nodes of [0, 1]."""
    xi = (np.polynomial.legendre.leggauss(degree + 1)[0] + 1.0) / 2.0
    return np.array(
        [
            np.prod([(1.0 - xj) / (xi[i] - xj) for j, xj in enumerate(xi) if j != i])
            for i in range(degree + 1)
        ]
    )


@pytest.fixture(scope="module", params=[2])
def system(request):
    return two_line_system(request.param)


def test_rules_differ(system):
    """The case this test exists for: two cell rules in one residual."""
    assert system.qdeg != 2 * system.degree + 1


def test_residual_line_integrals(system):
    """∫ v·φ_r = L x̂, ∫ w + F_end (weight and end force) and the end trace of F_end, per line."""
    s = system
    x = _state(s)
    R = np.zeros(s.size)
    s.update_time(0.0)
    s.u.x.array[:] = x
    from fem_mooring import compat

    form = s.form_rv if s.viscous else s.form_all
    R = compat.assemble_vector(compat.create_vector(form), form).getArray().reshape(-1, 9)
    phi_end = _end_weights(s.degree)
    for k, (_, L, _, g0, rho_c, _, force) in enumerate(LINES):
        nodes = s.line_nodes[k]
        w = g0 * G * (1.0 - RHO / rho_c)
        np.testing.assert_allclose(R[nodes, 0].sum(), L, rtol=1e-12)
        np.testing.assert_allclose(R[nodes, 5].sum(), -w * L + force[2], rtol=1e-12)
        # y: only the end force acts, through the trace of the last element at s = L
        want = np.zeros(nodes.shape)
        want[-1] = force[1] * phi_end
        np.testing.assert_allclose(R[nodes, 4], want, rtol=1e-12, atol=1e-12 * abs(force[1]))


def test_mass_line_integrals(system):
    """The implicit form's mass per line: ∫ (γ0 + m_a) for v_t = x̂ normal to t = ẑ, ∫ 1 for r_t."""
    s = system
    x = _state(s)
    F0, F1, F2 = (np.zeros(s.size) for _ in range(3))
    s.ifunction(0.0, x, np.zeros(s.size), F0)
    xdot = np.zeros(s.size)
    xdot.reshape(-1, 9)[:, 3] = 1.0
    s.ifunction(0.0, x, xdot, F1)
    xdot = np.zeros(s.size)
    xdot.reshape(-1, 9)[:, 0] = 1.0
    s.ifunction(0.0, x, xdot, F2)
    M = (F1 - F0).reshape(-1, 9)
    Mr = (F2 - F0).reshape(-1, 9)
    for k, (_, L, _, g0, _, cmn, _) in enumerate(LINES):
        nodes = s.line_nodes[k]
        ma = 0.0 if cmn is None else cmn * RHO * math.pi * DIAMETER**2 / 4.0
        np.testing.assert_allclose(M[nodes, 3].sum(), (g0 + ma) * L, rtol=1e-12)
        np.testing.assert_allclose(Mr[nodes, 0].sum(), L, rtol=1e-12)
