"""The Jacobian of the coupled cables and bodies (paper §2.2 Eqs. 16–17, §3).

J = ∂F/∂X + a ∂F/∂X_t of :class:`fem_mooring.coupling.CoupledSystem`, X = [cable dofs |
body states]: the cable block from the cable system's backend (on the compiled backend
written straight into this matrix's CSR values; otherwise assembled into a cable matrix
and copied), the body-state columns and the body rows against the attached end nodes by
the chain rule through the end data and the end forces.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from petsc4py import PETSc

from buoy import linear

if TYPE_CHECKING:
    from .coupling import Attachment


class _BodyPlan:
    """Index arrays of one body's rows and columns in the coupled Jacobian (built once).

    Attributes:
        rows: the body's 13 rows (and columns).  atts: indices of its attachments.
        cols: the sorted cable columns of the end nodes of its attachments (9 per node).
        colpos: per attachment, per end node, the offset of the node's 9 columns in ``cols``.
        erows: the sorted union of the end rows of its attachments.
        rowpos: per attachment, the positions of its end rows in ``erows``.
    """

    def __init__(self, system, ib: int):
        self.rows = np.arange(system.nc + 13 * ib, system.nc + 13 * (ib + 1), dtype=PETSc.IntType)
        self.atts = [i for i, at in enumerate(system.attachments) if at.body == ib]
        ends = [system._end_rows(system.attachments[i]) for i in self.atts]
        self.cols = np.unique(np.concatenate(ends)) if ends else np.zeros(0, np.int64)
        self.colpos = [np.searchsorted(self.cols, r[::9]) for r in ends]
        self.erows = self.cols  # an end node's 9 rows are its 9 columns
        self.rowpos = [np.searchsorted(self.erows, r) for r in ends]
        self.cols = self.cols.astype(PETSc.IntType)
        self.erows = self.erows.astype(PETSc.IntType)
        #: (matrix, CSR positions of the three blocks) once a CSR matrix was seen
        self.pos: tuple | None = None


class CoupledJacobian:
    """The implicit Jacobian of :class:`fem_mooring.coupling.CoupledSystem` (a base class:
    it uses the system's cable, bodies, attachments, end data and end forces)."""

    def _plans(self) -> list[_BodyPlan]:
        plans = self.__dict__.get("_body_plans")
        if plans is None:
            plans = self._body_plans = [_BodyPlan(self, i) for i in range(len(self.bodies))]
        return plans

    def _force_sensitivity(self, i: int, x, xdot, plain: bool = False):
        """The end force of attachment ``i`` [N] and its derivatives (chain-rule factors).

        The force is a function of the end trace (r, v, q), of the trace of q_t (when the
        law damps) and of the end velocity v_b (:meth:`CableSystem.trace_force`); its
        derivatives by differences of that function (central in q; forward in v, q_t and
        v_b, which enter linearly): in one compiled call for the polynomial law
        (:meth:`LineDiagnostics.force_sensitivity
        <fem_mooring.diagnostics.LineDiagnostics.force_sensitivity>`, the same
        differences), here in Python for another law or with ``plain``.

        Returns:
            ``(F (3,), dF/d trace (3, 9), dF/dq_t (3, 3) (zeros without damping),
            dF/dv_b (3, 3))``: the q_t columns enter J times the shift a.
        """
        at, cable = self.attachments[i], self.cable
        k, which = at.line, at.which
        vb = cable.lines[k].ends[which].velocity.value
        if not plain:
            fast = cable.diagnostics.force_sensitivity(k, which, x[: self.nc], xdot[: self.nc], vb)
            if fast is not None:
                return fast
        nodes = cable.line_nodes[k][0 if which == 0 else -1]
        w = cable.lines[k].end_weights[which]
        val = w @ cable.nodal(x[: self.nc])[nodes]
        xi = cable.end_damping(k, which)
        qd = w @ xdot[: self.nc].reshape(-1, 9)[nodes, 6:9] if xi else None
        vb = np.array(vb, dtype=float)
        f0 = cable.trace_force(k, which, val, qd, xi, vb)
        dtr, dqt, dvb = np.zeros((3, 9)), np.zeros((3, 3)), np.empty((3, 3))
        for c in range(3, 9):  # r does not enter the force
            vp, vm = val.copy(), val.copy()
            vp[c] += 1e-6 * max(1.0, abs(val[c]))
            if c < 6:
                fm = f0
            else:  # central in q: the tension is stiff in |q|, quadratic in q across the line
                vm[c] -= vp[c] - val[c]
                fm = cable.trace_force(k, which, vm, qd, xi, vb)
            dtr[:, c] = (cable.trace_force(k, which, vp, qd, xi, vb) - fm) / (vp[c] - vm[c])
        for c in range(3):
            if qd is not None:
                qp = qd.copy()
                qp[c] += 1e-7 * max(1.0, abs(qd[c]))
                df = cable.trace_force(k, which, val, qp, xi, vb) - f0
                dqt[:, c] = df / (qp[c] - qd[c])
            bp = vb.copy()
            bp[c] += 1e-7 * max(1.0, abs(vb[c]))
            dvb[:, c] = (cable.trace_force(k, which, val, qd, xi, bp) - f0) / (bp[c] - vb[c])
        return f0, dtr, dqt, dvb

    def _end_rows(self, at: Attachment) -> np.ndarray:
        """The cable rows of the end element of an attachment (its end data enter them
        only, through the boundary integral of that end)."""
        cache = self.__dict__.setdefault("_end_rows_cache", {})
        if at not in cache:
            nodes = self.cable.line_nodes[at.line][0 if at.which == 0 else -1]
            cache[at] = (9 * np.asarray(nodes)[:, None] + np.arange(9)).ravel()
        return cache[at]

    def _end_groups(self) -> list[list[int]]:
        """Attachments whose end rows are disjoint, in groups (greedy colouring, once)."""
        groups = self.__dict__.get("_end_groups_cache")
        if groups is None:
            rows = [set(self._end_rows(at).tolist()) for at in self.attachments]
            groups = []
            for i, r in enumerate(rows):
                for g in groups:
                    if all(not (r & rows[k]) for k in g):
                        g.append(i)
                        break
                else:
                    groups.append([i])
            self._end_groups_cache = groups
        return groups

    def _end_data_components(self) -> list[int]:
        """The components of (r_b, v_b) the cable residual depends on: those whose constants
        appear in its UFL form (the dynamic flux of a motion end reads v_b only, the
        position r_b enters the statics), read once."""
        comps = self.__dict__.get("_end_comps")
        if comps is None:
            used = {id(c) for c in self.cable.ufl_implicit.constants()}
            ends = [self.cable.lines[at.line].ends[at.which] for at in self.attachments]
            comps = []
            for c, name in ((0, "position"), (3, "velocity")):
                if any(id(getattr(e, name)) in used for e in ends):
                    comps += [c, c + 1, c + 2]
            self._end_comps = comps
        return comps

    def _end_data_sensitivity(self, t, x, xdot) -> list[np.ndarray]:
        """∂F_cable/∂(r_b, v_b) on the end rows of every attachment, (rows, 6) each.

        The end data of attachments whose end rows are disjoint are perturbed together
        (one cable residual per component the form reads and group: 3 for the leg), then
        restored.
        """
        nc, cab = self.nc, self.cable
        rows = [self._end_rows(at) for at in self.attachments]
        base, fp = np.empty(nc), np.empty(nc)
        cab.ifunction(t, x[:nc], xdot[:nc], base)
        ends = [cab.lines[at.line].ends[at.which] for at in self.attachments]
        out = [np.zeros((r.size, 6)) for r in rows]
        comps = self._end_data_components()
        for g in self._end_groups():
            for c in comps:
                saved = {}
                for i in g:
                    v = (ends[i].position if c < 3 else ends[i].velocity).value
                    saved[i] = float(v[c % 3])
                    v[c % 3] = saved[i] + 1e-7 * max(1.0, abs(saved[i]))
                cab.ifunction(t, x[:nc], xdot[:nc], fp)
                for i in g:
                    v = (ends[i].position if c < 3 else ends[i].velocity).value
                    h = float(v[c % 3]) - saved[i]
                    v[c % 3] = saved[i]
                    out[i][:, c] = (fp[rows[i]] - base[rows[i]]) / h
        return out

    def _body_parts(self, t, x, xdot) -> list[tuple]:
        """Every body's rows and columns by the chain rule (paper Eqs. 9, 16–17), as the
        two parts of J = A + a B.

        A body state U acts on the lines only through the positions and velocities d of
        its attachment points, and on its own rows through U and the end forces T (which
        read the end velocity); a cable value acts on a body only through T, a function of
        the end trace Σ_i w_i u_i.  With F_b = U_t − rhs(U, T):

        * body × body: a I − ∂rhs/∂U − Σ ∂rhs/∂T · ∂T/∂v_b · ∂v_b/∂U;
        * cable end rows × body: ∂F_cable/∂d · ∂d/∂U (:meth:`_end_data_sensitivity`);
        * body × end node i: −∂rhs/∂T · (∂T/∂trace + a ∂T/∂q_t) w_i.

        Each factor is small: the body's derivatives from :mod:`buoy.linear`, the force's
        from :meth:`_force_sensitivity`; no coupled residual per column.

        Returns:
            per body ``(plan, bb, br, br_b, eb)``: the body × body block's A part (its B
            part is I), the body × end-node block's A and B parts, the end-rows × body
            block (A only).
        """
        dFc = self._end_data_sensitivity(t, x, xdot) if self.attachments else []
        out = []
        for ib, (b, plan) in enumerate(zip(self.bodies, self._plans(), strict=True)):
            U = self.body_state(x, ib)
            sens = [self._force_sensitivity(i, x, xdot) for i in plan.atts]
            forces = np.zeros((b.n_attachments, 3))
            for i, sn in zip(plan.atts, sens, strict=True):
                forces[self.attachments[i].point] += sn[0]
            _, dR, dT = linear.rhs_jacobian(b, t, U, forces)
            _, _, D = linear.attachment_jacobian(b, U)
            bb = -dR
            br = np.zeros((self.STATE, plan.cols.size))
            br_b = np.zeros_like(br)
            eb = np.zeros((plan.erows.size, self.STATE))
            for k, i in enumerate(plan.atts):
                at = self.attachments[i]
                _, dtr, dqt, dvb = sens[k]
                RT = dT[:, at.point, :]
                bb -= RT @ (dvb @ D[at.point, 3:, :])
                blk, blk_b = -RT @ dtr, -RT @ dqt
                w = self.cable.lines[at.line].end_weights[at.which]
                for wn, off in zip(w, plan.colpos[k], strict=True):
                    br[:, off : off + 9] += wn * blk
                    br_b[:, off + 6 : off + 9] += wn * blk_b
                eb[plan.rowpos[k]] += dFc[i] @ D[at.point]
            out.append((plan, bb, br, br_b, eb))
        return out

    def _body_block(self, t, x, xdot, a: float, P) -> None:
        """Every body's rows and columns for the shift ``a`` into ``P``
        (:meth:`_body_parts`, by ``setValues``)."""
        ins = PETSc.InsertMode.INSERT_VALUES
        for plan, bb, br, br_b, eb in self._body_parts(t, x, xdot):
            P.setValues(plan.rows, plan.rows, bb + a * np.eye(self.STATE), addv=ins)
            if plan.cols.size:
                P.setValues(plan.rows, plan.cols, br + a * br_b, addv=ins)
                P.setValues(plan.erows, plan.rows, eb, addv=ins)

    def _body_into_parts(self, t, x, xdot, A, B, P) -> None:
        """Every body's rows and columns into the CSR parts ``A``, ``B`` of ``P``."""
        be = self.cable.implicit_backend
        for plan, bb, br, br_b, eb in self._body_parts(t, x, xdot):
            if plan.pos is None or plan.pos[0] is not P:
                plan.pos = (
                    P,
                    be.positions(P, plan.rows, plan.rows),
                    be.positions(P, plan.rows, plan.cols),
                    be.positions(P, plan.erows, plan.rows),
                )
            _, pbb, pbr, peb = plan.pos
            A[pbb], B[pbb] = bb, np.eye(self.STATE)
            A[pbr], B[pbr] = br, br_b
            A[peb], B[peb] = eb, 0.0

    def _coupling_columns(self) -> list[int]:
        cols = list(range(self.nc, self.size))
        for a in self.attachments:
            nodes = self.cable.line_nodes[a.line][0 if a.which == 0 else -1]
            for n in nodes:
                cols.extend(range(9 * n, 9 * n + 9))
        return sorted(set(cols))

    def _coupling_pattern(self) -> np.ndarray:
        """(row, column) pairs of the body columns and rows: every body's 13 columns on its
        own rows and on the end rows of its attachments, its rows on the end nodes of its
        attachments (:meth:`_body_block`)."""
        pairs = []
        for ib in range(len(self.bodies)):
            brows = np.arange(self.nc + self.STATE * ib, self.nc + self.STATE * (ib + 1))
            rows = [brows]
            cols = [brows]
            for at in self.attachments:
                if at.body == ib:
                    rows.append(self._end_rows(at))
                    cols.append(self._end_rows(at))
            r, c = np.concatenate(rows), np.concatenate(cols)
            pairs.append(np.stack(np.meshgrid(r, brows, indexing="ij"), -1).reshape(-1, 2))
            pairs.append(np.stack(np.meshgrid(brows, c, indexing="ij"), -1).reshape(-1, 2))
        return np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)

    def create_jacobian(self) -> PETSc.Mat:
        """AIJ matrix: the cable block's sparsity plus the coupling rows and columns.

        On a backend that writes the Jacobian into the matrix's CSR values
        (``writes_csr``), the cable block is assembled straight into this matrix;
        otherwise into a cable matrix of its own and copied (:meth:`ijacobian`).
        """
        backend = self.cable.implicit_backend
        if backend.writes_csr:
            self._Jc = None
            return backend.create_matrix(self.size, self._coupling_pattern())
        # a cable row couples at most its element and the two neighbours: 27 (P + 1) entries
        extra = len(self._coupling_columns())
        per_row = 27 * (self.degree + 1) + extra
        nnz_full = np.concatenate(
            [np.full(self.nc, per_row), np.full(self.size - self.nc, extra + 13)]
        )
        nnz_full = np.minimum(nnz_full, self.size).astype(PETSc.IntType)
        J = PETSc.Mat().createAIJ((self.size, self.size), nnz=nnz_full, comm=PETSc.COMM_SELF)
        J.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, False)
        J.setUp()
        self._Jc = self.cable.create_jacobian()
        return J

    def ijacobian(self, t, x, xdot, a, P) -> None:
        """Cable block from UFL; the body rows and columns by the chain rule
        (:meth:`_body_parts`). On a backend writing P's CSR values the two parts of
        J = A + a B are kept for :meth:`reshift`."""
        nc = self.nc
        be = self.cable.implicit_backend
        if self._Jc is None:
            be.forget(P)
        P.zeroEntries()
        if not np.all(np.isfinite(x[nc:])):  # the residual is NaN (ifunction): no solve
            P.assemble()
            return
        self.set_end_data(x)
        if self._Jc is None:  # the cable block straight into P's CSR values
            self.cable.update_time(t)
            A, B = be.jacobian_parts(x[:nc], xdot[:nc], P)
            self._body_into_parts(t, x, xdot, A, B, P)
            be.combine(P, A, B, a, keep=True)
            return
        self.cable.ijacobian(t, x[:nc], xdot[:nc], a, self._Jc)
        ia, ja, va = self._Jc.getValuesCSR()  # the cable rows in one call (no body rows)
        ia = np.concatenate([ia, np.full(self.size - nc, ia[-1], dtype=ia.dtype)])
        P.setValuesCSR(ia, ja, va, addv=PETSc.InsertMode.INSERT_VALUES)
        self._body_block(t, x, xdot, a, P)
        P.assemble()

    def reshift(self, a: float, P) -> bool:
        """The last Jacobian for another shift, J = A + a B from its kept parts, into
        ``P`` (assembled); False when the parts are not kept (a copied cable block)."""
        return self._Jc is None and self.cable.implicit_backend.reshift(a, P)
