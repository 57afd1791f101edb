"""What the recorder reads out at one output time, in one compiled call.

At every output :class:`fem_mooring.output.Recorder` records every end's tension and
tension vector, the force of every motion end on its holder (the bodies' attachment
forces), and every node's position, velocity and strain. :func:`output_row` does all of it
in one call of the same loop kernels the separate read-outs call
(:func:`fem_mooring.line_kernels.end_tensions`, :func:`~fem_mooring.line_kernels.end_forces`,
the strain ε = |q| − 1 of :meth:`CableSystem.strain
<fem_mooring.system_queries.CableQueries.strain>`), so the numbers are theirs to the bit;
:class:`OutputReadout` holds the arrays it needs and adds the lines whose law the loops do
not evaluate the way :class:`fem_mooring.diagnostics.LineDiagnostics` does.
"""

from __future__ import annotations

import math

import numpy as np

from . import line_kernels as K


def output_row(
    X, Xd, cells, weights, end_line, normal, xi, coef, ncoef, kref, gamma0, ramp, vb, kind,
    nodes, work, T, tv, F, R, V, E,
) -> None:  # fmt: skip
    """Per end e: ``T[e]``, ``tv[e]`` (:func:`~fem_mooring.line_kernels.end_tensions`) and
    ``F[e]`` (:func:`~fem_mooring.line_kernels.end_forces`, 0 where ``kind[e]`` is not a
    motion end); per recorded node i (``nodes[i]``): position ``R[i]`` [m], velocity
    ``V[i]`` [m/s] and strain ``E[i]`` = |q| − 1 [-]. ``work``: scratch of shape (3, 9)."""
    K.end_tensions(X, Xd, cells, weights, end_line, xi, coef, ncoef, ramp, work, T, tv)
    K.end_forces(
        X, Xd, cells, weights, end_line, normal, xi, coef, ncoef, kref, gamma0, ramp, vb, work, F
    )
    for e in range(len(kind)):
        if kind[e] != K.MOTION:
            F[e, 0], F[e, 1], F[e, 2] = 0.0, 0.0, 0.0
    for i in range(len(nodes)):
        m = nodes[i]
        for a in range(3):
            R[i, a] = X[m, a]
            V[i, a] = X[m, 3 + a]
        qx, qy, qz = X[m, 6], X[m, 7], X[m, 8]
        E[i] = math.sqrt(qx * qx + qy * qy + qz * qz) - 1.0


_COMPILED = None


def _compiled():
    """:func:`output_row` compiled by numba (the loop kernels registered first), built once;
    the plain function where numba is missing."""
    global _COMPILED
    if _COMPILED is None:
        from .diagnostics import kernels

        if kernels().compiled:  # registers the loop kernels with numba
            import numba

            _COMPILED = numba.njit(cache=True)(output_row)
        else:  # pragma: no cover - numba is a dependency
            _COMPILED = output_row
    return _COMPILED


class OutputReadout:
    """The read-out of one output of a cable system (``diagnostics``: its
    :class:`~fem_mooring.diagnostics.LineDiagnostics`).

    Calling it with a cable state x returns ``(T, tv, F, R, V, E)``: the tension (2L,) [N],
    tension vector (2L, 3) [N] and holder force (2L, 3) [N] of every end, in the order of
    :meth:`LineDiagnostics.end_tensions`, and the position (n, 3) [m], velocity (n, 3) [m/s]
    and strain (n,) [-] of every line's nodes ordered by s, line after line (the order of
    ``LineDiagnostics.nodes``). The holder forces take the ends' velocities as set (the
    caller sets the bodies' end data first) and the rate terms the system's u_t.
    """

    def __init__(self, diagnostics, plain: bool = False):
        self.d = diagnostics
        self.func = output_row if plain or not diagnostics.compiled else _compiled()
        n_ends, n_nodes = len(diagnostics.end_list), diagnostics.nodes.size
        self._motion = [
            (e, end)
            for e, (_, _, end) in enumerate(diagnostics.end_list)
            if diagnostics.kind[e] == K.MOTION
        ]
        self._vb = np.zeros((n_ends, 3))
        self._work = np.zeros((3, 9))
        self._n = (n_ends, n_nodes)

    def __call__(self, x: np.ndarray) -> tuple:
        d, s = self.d, self.d.system
        d.refresh_damping()
        n_ends, n_nodes = self._n
        T, tv, F = np.zeros(n_ends), np.zeros((n_ends, 3)), np.zeros((n_ends, 3))
        R, V, E = np.empty((n_nodes, 3)), np.empty((n_nodes, 3)), np.empty(n_nodes)
        for e, end in self._motion:
            self._vb[e] = end.velocity.value
        self.func(
            s.nodal(x), s.udot.x.array.reshape(-1, 9), d.cells, d.weights, d.end_line,
            d.normal, d.xi, d.coef, d.ncoef, d.kref, d.gamma0, float(s.slack_ramp), self._vb,
            d.kind, d.nodes, self._work, T, tv, F, R, V, E,
        )  # fmt: skip
        if d.generic:
            d.generic_tensions(x, T, tv)
            d.generic_forces(x, F)
        return T, tv, F, R, V, E
