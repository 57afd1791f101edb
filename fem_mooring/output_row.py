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

:func:`record_row` is the whole output of a coupled system in one call, written into one
row of the recorder's :class:`~fem_mooring.record_table.RecordTable`: the bodies' states,
their attachment kinematics (:func:`fem_mooring.coupling_kernels.attachment_states`, the
body physics of :mod:`buoy.kernels`) as the holders' velocities, :func:`output_row`, and
the attachment forces summed per body point
(:func:`~fem_mooring.coupling_kernels.sum_end_forces`). Nothing is computed here that the
separate read-outs do not compute the same way.
"""

from __future__ import annotations

import math

import numpy as np

# absolute imports: the compiled path imports a copy of this file from the on-disk cache
# (:func:`fem_mooring.backend.cache.output_row`)
from fem_mooring import coupling_kernels as ck
from fem_mooring import line_kernels as K

#: Entries of the layout ``lay`` of :func:`record_row`: the first column in the row of the
#: tensions T (2L), tension vectors (2L × 3), positions R (n × 3), velocities V (n × 3),
#: strains E (n), body states (13 per body) and attachment-point forces (points × 3).
L_T, L_TV, L_R, L_V, L_E, L_BODY, L_FORCE = range(7)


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


def record_row(
    x, row, lay, nc, Xd, cells, weights, end_line, normal, xi, coef, ncoef, kref, gamma0,
    ramp, vb, kind, nodes, work, F, att_end, att_row, bint, bflt, pos, vel, usable,
) -> bool:  # fmt: skip
    """One output of the state ``x`` (cable dofs first, ``nc`` of them, then 13 per body)
    into ``row`` at the columns of ``lay`` (``L_*``): :func:`output_row`, the body states
    and, where ``usable``, the attachment forces per point (NaN where not). ``bint``,
    ``bflt``: the body tables of :mod:`fem_mooring.coupling_kernels` (no rows: ``pos``,
    ``vel`` hold the attachment kinematics already); the holder velocity of the end of
    attachment j (``att_end[j]``) is ``vel[att_row[j]]``. Returns whether the attachment
    forces were computed (False where a body's state or quaternion is not usable)."""
    n_ends, n_nodes = kind.shape[0], nodes.shape[0]
    nb, npts = (x.shape[0] - nc) // 13, pos.shape[0]
    for i in range(13 * nb):
        row[lay[L_BODY] + i] = x[nc + i]
    if usable and bint.shape[0] > 0:
        usable = ck.attachment_states(x, nc, bint, bflt, pos, vel) < 0
    if usable:
        for j in range(att_end.shape[0]):
            for c in range(3):
                vb[att_end[j], c] = vel[att_row[j], c]
    T = row[lay[L_T] : lay[L_T] + n_ends]
    tv = row[lay[L_TV] : lay[L_TV] + 3 * n_ends].reshape((n_ends, 3))
    R = row[lay[L_R] : lay[L_R] + 3 * n_nodes].reshape((n_nodes, 3))
    V = row[lay[L_V] : lay[L_V] + 3 * n_nodes].reshape((n_nodes, 3))
    E = row[lay[L_E] : lay[L_E] + n_nodes]
    T[:] = 0.0
    tv[:, :] = 0.0
    F[:, :] = 0.0
    X = x[:nc].reshape((-1, 9))
    output_row(
        X, Xd, cells, weights, end_line, normal, xi, coef, ncoef, kref, gamma0, ramp, vb,
        kind, nodes, work, T, tv, F, R, V, E,
    )  # fmt: skip
    P = row[lay[L_FORCE] : lay[L_FORCE] + 3 * npts].reshape((npts, 3))
    if usable:
        P[:, :] = 0.0
        for j in range(att_end.shape[0]):
            for c in range(3):
                P[att_row[j], c] += F[att_end[j], c]
    else:
        P[:, :] = np.nan
    return usable


_COMPILED: tuple | None = None


def _compiled() -> tuple:
    """:func:`output_row` and :func:`record_row` compiled by numba, from the cached copy
    of this file (:func:`fem_mooring.backend.cache.output_row`: numba checks only the
    time stamp of the caller's file, the copy's name hashes its callees' files), the loop,
    coupling and body kernels registered first; built once."""
    global _COMPILED
    if _COMPILED is None:
        import numba
        from numba.extending import register_jitable

        import buoy.compiled  # noqa: F401  (registers buoy.kernels with numba)
        from fem_mooring.backend.cache import output_row as cached
        from fem_mooring.diagnostics import kernels

        kernels()  # registers the loop kernels with numba
        for func in ck.KERNELS:
            register_jitable(func)
        mod = cached()
        register_jitable(mod.output_row)
        jit = numba.njit(cache=True)
        _COMPILED = (jit(mod.output_row), jit(mod.record_row))
    return _COMPILED


class OutputReadout:
    """The read-out of one output of a cable system (``diagnostics``: its
    :class:`~fem_mooring.diagnostics.LineDiagnostics`) and, with ``coupled`` (a
    :class:`~fem_mooring.coupling.CoupledSystem` of that cable system), of its bodies.

    Calling it with a cable state x returns ``(T, tv, F, R, V, E)``: the tension (2L,) [N],
    tension vector (2L, 3) [N] and holder force (2L, 3) [N] of every end, in the order of
    :meth:`LineDiagnostics.end_tensions`, and the position (n, 3) [m], velocity (n, 3) [m/s]
    and strain (n,) [-] of every line's nodes ordered by s, line after line (the order of
    ``LineDiagnostics.nodes``). The holder forces take the ends' velocities as set (the
    caller sets the bodies' end data first) and the rate terms the system's u_t.
    :meth:`record` writes a whole output of the coupled state into a row (:func:`record_row`).
    """

    def __init__(self, diagnostics, plain: bool = False, coupled=None):
        self.d = diagnostics
        compiled = not plain and diagnostics.compiled
        self.func = _compiled()[0] if compiled else output_row
        n_ends, n_nodes = len(diagnostics.end_list), diagnostics.nodes.size
        self._motion = [
            (e, end)
            for e, (_, _, end) in enumerate(diagnostics.end_list)
            if diagnostics.kind[e] == K.MOTION
        ]
        self._vb = np.zeros((n_ends, 3))
        self._work = np.zeros((3, 9))
        self._n = (n_ends, n_nodes)
        self._F = np.zeros((n_ends, 3))
        self.coupled = coupled
        self._bodies(coupled, compiled)

    def _bodies(self, coupled, compiled: bool) -> None:
        """The attachment tables of :func:`record_row`; the body tables where the bodies'
        kinematics compile (else they are evaluated in Python before the call)."""
        from fem_mooring.backend.fused import body_reason, body_tables

        bodies = coupled.bodies if coupled is not None else []
        self._att_end = coupled.attachment_ends if bodies else np.zeros(0, np.int64)
        self._att_row = coupled.att[:, ck.A_ROW].copy() if bodies else np.zeros(0, np.int64)
        n_points = int(sum(b.n_attachments for b in bodies))
        self._pos, self._vel = np.zeros((n_points, 3)), np.zeros((n_points, 3))
        self._bint, self._bflt = np.zeros((0, ck.N_BINT), np.int64), np.zeros(1)
        if bodies and compiled and body_reason(coupled) is None:
            self._bint, self._bflt, _ = body_tables(bodies)
        self.record_func = _compiled()[1] if compiled else record_row
        self.n_bodies = len(bodies)
        #: the bodies' kinematics evaluated in Python before the call (not compiled, or a
        #: line's law the loops do not evaluate reads the ends' constants)
        self.python_bodies = bool(bodies) and (bool(self.d.generic) or not self._bint.shape[0])
        self.nc = self.d.system.size
        self._Xd = self.d.system.udot.x.array.reshape(-1, 9)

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

    def record(self, x: np.ndarray, row: np.ndarray, lay: np.ndarray) -> None:
        """One output of the coupled state ``x`` into ``row`` at the columns ``lay``
        (``L_*``): every end's tension and tension vector, every node's r, v, ε, every
        body's state and the forces on its attachment points (NaN while a body's state is
        not usable), with the bodies' attachment velocities as the holders' velocities."""
        d, s, nc = self.d, self.d.system, self.nc
        d.refresh_damping()
        usable = True  # compiled bodies: record_row checks their states itself
        if self.python_bodies:
            usable = ck.finite(x[nc:]) and self._python_kinematics(x)
        usable = self.record_func(
            x, row, lay, nc, self._Xd, d.cells, d.weights, d.end_line, d.normal, d.xi,
            d.coef, d.ncoef, d.kref, d.gamma0, float(s.slack_ramp), self._vb, d.kind,
            d.nodes, self._work, self._F, self._att_end, self._att_row, self._bint,
            self._bflt, self._pos, self._vel, usable,
        )  # fmt: skip
        if d.generic:
            self._generic(x, row, lay, usable)

    def _python_kinematics(self, x: np.ndarray) -> bool:
        """The bodies' attachment kinematics in Python into the point arrays and the ends'
        constants (the generic laws' forces read them); False where a body refuses its
        state (a zero quaternion)."""
        c = self.coupled
        try:
            c.set_end_data(x)
            for i, b in enumerate(c.bodies):
                pos, vel = b.attachment_state(c.body_state(x, i))
                r0 = c.point_rows[i]
                self._pos[r0 : r0 + b.n_attachments] = pos
                self._vel[r0 : r0 + b.n_attachments] = vel
        except ValueError:
            return False
        return True

    def _generic(self, x: np.ndarray, row: np.ndarray, lay: np.ndarray, usable: bool) -> None:
        """The lines whose law the loops do not evaluate, into the row (:meth:`record`)."""
        d = self.d
        n_ends, n_nodes = self._n
        T = row[lay[L_T] : lay[L_T] + n_ends]
        tv = row[lay[L_TV] : lay[L_TV] + 3 * n_ends].reshape(n_ends, 3)
        d.generic_tensions(x, T, tv)
        if not usable:
            return
        d.generic_forces(x, self._F)
        P = row[lay[L_FORCE] : lay[L_FORCE] + self._pos.size].reshape(-1, 3)
        P[:] = 0.0
        np.add.at(P, self._att_row, self._F[self._att_end])
