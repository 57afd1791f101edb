"""Shared set-up and post-processing of the analytic checks (tests/verification/test_analytic.py).

* :func:`straight_string`: a single pretensioned straight line along x with no distributed
  terms, its initial state at uniform strain ε0 and rest.
* :func:`zero_crossings`: interpolated zero crossings of a finely sampled signal.
* :func:`discrete_energy` and :func:`flux_dissipation`: the energy of the DG state and the
  rate at which the local Lax–Friedrichs flux removes it, for the linear law T = EA ε.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fem_mooring.laws import make_law
from fem_mooring.line import EndSpec, LineSpec
from fem_mooring.system import CableSystem, Environment

LENGTH = 10.0  # unstretched length L [m]
GAMMA0 = 1.0  # mass per unstretched length γ0 [kg/m]
EA = 100.0  # axial stiffness [N]: axial wave speed c = sqrt(EA/γ0) = 10 m/s


@dataclass
class String:
    """A straight pretensioned line and its initial state.

    Attributes:
        system: the :class:`CableSystem` (one line, index 0).
        x0: initial state vector (r = (1 + ε0) s e_x, v = 0, q = (1 + ε0) e_x).
        nodes: node indices of the line, shape (N (P + 1),), ordered by s.
        s: unstretched coordinate of each node [m], same order.
        strain: prestrain ε0 [-].
        tension: pretension T0 = EA ε0 [N].
    """

    system: CableSystem
    x0: np.ndarray
    nodes: np.ndarray
    s: np.ndarray
    strain: float
    tension: float

    def nodal(self, x: np.ndarray) -> np.ndarray:
        """Nodal (r, v, q) of the line, shape (N (P + 1), 9), ordered by s."""
        return x.reshape(-1, 9)[self.nodes]

    @property
    def weights(self) -> np.ndarray:
        """∫ φ_i ds of every node [m] (the Gauss weights of the diagonal mass)."""
        return self.system.node_weight[self.nodes]


def straight_string(
    degree: int,
    elements: int,
    strain: float,
    *,
    start_motion: Callable | None = None,
) -> String:
    """A line of length :data:`LENGTH` fixed between (0, 0, 0) and (L (1 + ε0), 0, 0).

    Args:
        degree: polynomial degree P.
        elements: number of elements N.
        strain: prestrain ε0 > 0 [-].
        start_motion: optional callable t -> (position [m], velocity [m/s]) of the end at
            s = 0 (an ``EndSpec("motion")``); the end stays fixed when omitted.
    """
    a = np.zeros(3)
    b = np.array([LENGTH * (1.0 + strain), 0.0, 0.0])
    start = (
        EndSpec("fixed", position=a)
        if start_motion is None
        else EndSpec("motion", position=a, motion=start_motion)
    )
    spec = LineSpec(
        name="string",
        length=LENGTH,
        elements=elements,
        law=make_law("linear", EA=EA),
        gamma0=GAMMA0,
        diameter=0.01,
        density=1000.0,
        terms={},
        start=start,
        end=EndSpec("fixed", position=b),
    )
    system = CableSystem([spec], degree=degree, env=Environment(depth=1000.0))
    nodes = system.line_nodes[0].ravel()
    s = system.lines[0].s_nodes.ravel()
    x0 = np.zeros(system.size)
    X = x0.reshape(-1, 9)
    X[nodes, 0] = (1.0 + strain) * s
    X[nodes, 6] = 1.0 + strain
    return String(system, x0, nodes, s, strain, EA * strain)


def zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times where ``y`` changes sign, from a cubic through the four nearest samples [s].

    Args:
        t: sample times, increasing [s].
        y: signal values at ``t``.
    """
    idx = np.flatnonzero((y[:-1] > 0.0) != (y[1:] > 0.0))
    out = []
    for j in idx:
        lo = max(j - 1, 0)
        hi = min(lo + 4, len(t))
        lo = hi - 4
        tau = t[lo:hi] - t[j]
        roots = np.roots(np.polyfit(tau, y[lo:hi], 3))
        roots = roots[np.abs(roots.imag) < 1e-12].real
        span = t[j + 1] - t[j]
        roots = roots[(roots >= -1e-9 * span) & (roots <= span * (1.0 + 1e-9))]
        # fall back on the secant when the cubic has no root in the interval
        out.append(t[j] + (roots[0] if roots.size else -y[j] * span / (y[j + 1] - y[j])))
    return np.array(out)


def tension_vector(q: np.ndarray) -> np.ndarray:
    """T(ε) q/|q| [N] of the linear law with the slack rule, for q of shape (..., 3)."""
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return EA * np.maximum(n - 1.0, 0.0) * q / n


def discrete_energy(string: String, x: np.ndarray) -> float:
    """E = Σ_i w_i (½ γ0 |v_i|² + W(ε_i)) [J], W = ½ EA ε² for ε > 0 (0 otherwise).

    With w_i = ∫ φ_i ds this is the Gauss-rule value of ∫ ½ γ0 |v|² + W(ε) ds, the energy
    of the diagonal mass.
    """
    X = string.nodal(x)
    eps = np.linalg.norm(X[:, 6:9], axis=1) - 1.0
    density = 0.5 * GAMMA0 * np.sum(X[:, 3:6] ** 2, axis=1) + 0.5 * EA * np.maximum(eps, 0.0) ** 2
    return float(np.sum(string.weights * density))


def flux_dissipation(string: String, x: np.ndarray) -> float:
    """Energy removed per unit time by the numerical flux, D ≥ 0 [W].

    For the local Lax–Friedrichs flux with λ = sqrt(EA/γ0) and fixed ends,

        D = Σ_faces ½ λ (γ0 |[v]|² + [q]·[T q/|q|]) + Σ_ends λ γ0 |v_end|²,

    with the jumps of the element traces and T q/|q| interpolated from its nodal values.
    In the semi-discrete scheme dE/dt = −D up to the aliasing of the nonlinear tension
    vector between the nodes and the quadrature points.
    """
    sysm = string.system
    w0, w1 = sysm.lines[0].end_weights
    vals = sysm.line_values(0, x)  # (N, P + 1, 9)
    tv = tension_vector(vals[..., 6:9])
    left, right = np.einsum("j,ejk->ek", w0, vals), np.einsum("j,ejk->ek", w1, vals)
    t_left, t_right = np.einsum("j,ejk->ek", w0, tv), np.einsum("j,ejk->ek", w1, tv)
    lam = np.sqrt(EA / GAMMA0)
    dv = left[1:, 3:6] - right[:-1, 3:6]
    dq = left[1:, 6:9] - right[:-1, 6:9]
    dt = t_left[1:] - t_right[:-1]
    faces = 0.5 * lam * np.sum(GAMMA0 * np.sum(dv**2, axis=1) + np.sum(dq * dt, axis=1))
    ends = lam * GAMMA0 * (np.sum(left[0, 3:6] ** 2) + np.sum(right[-1, 3:6] ** 2))
    return float(faces + ends)
