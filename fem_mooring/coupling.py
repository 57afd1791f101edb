"""Cables and rigid bodies in one state: the coupled system (paper §2.2 Eqs. 16–17, §3).

The TS state is X = [cable dofs | U_1 | U_2 | ...] with a 13-component state U per body.
Coupling follows MoorDyn's contract: a body gives the positions and velocities of its
attachment points (Eqs. 16–17), which become the boundary data of the attached line
ends; the lines give back the forces at those ends, taken from the same numerical flux
that the cable uses there (:meth:`fem_mooring.system.CableSystem.end_force`), so momentum
is conserved across the joint.

* Explicit TS types: the RHS is [M⁻¹R(u; ends from U) | body.rhs(U, end forces)].
* Implicit TS types: F = [cable F(u, u_t; ends from U) | U_t − body.rhs(U, end forces)],
  and the Jacobian is the assembled UFL cable block (on the compiled backend written
  straight into the coupled matrix's CSR values) plus the body columns and rows by the
  chain rule (13 per body plus 9(P + 1) per attached end), in
  :mod:`fem_mooring.coupling_jacobian`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from buoy.quaternion import rotation_matrix

from . import coupling_kernels as ck
from .coupling_jacobian import CoupledJacobian
from .errors import NumericalFailure
from .guards import bounded


@dataclass(frozen=True)
class Attachment:
    """Line ``line`` has its end ``which`` (0: s = 0, 1: s = L) at point ``point`` of body
    ``body``."""

    line: int
    which: int
    body: int
    point: int


class CoupledSystem(CoupledJacobian):
    """Cable system plus rigid bodies, one monolithic state.

    Args:
        cable: the :class:`fem_mooring.system.CableSystem`; attached ends must be motion ends
            (their position and velocity constants are overwritten from the bodies).
        bodies: objects with ``rhs(t, U, forces)``, ``attachment_state(U)`` and
            ``n_attachments`` (:class:`buoy.RigidBody`).
        attachments: the :class:`Attachment` list.
        fused: evaluate the explicit right-hand side and the implicit residual each in
            one compiled call (:mod:`fem_mooring.backend.fused`,
            :mod:`fem_mooring.backend.fused_implicit`) where it can; False keeps the Python
            ones.

    Attributes:
        fused: the :class:`fem_mooring.backend.fused.FusedCoupledRHS`, or None.
        fused_note: why the fused right-hand side is not used (None: it is, or it was
            not asked for).
        fused_implicit_note: why the fused implicit residual is not used (None: it is, or
            no implicit residual was evaluated yet).
    """

    STATE = 13

    def __init__(self, cable, bodies, attachments: list[Attachment], fused: bool = True):
        self.cable = cable
        self.bodies = list(bodies)
        self.attachments = list(attachments)
        self.nc = cable.size
        self.size = self.nc + self.STATE * len(self.bodies)
        for a in self.attachments:
            end = cable.lines[a.line].ends[a.which]
            if getattr(end, "kind", "") != "motion" or end.motion is not None:
                raise ValueError(
                    f"line {a.line} end {a.which}: a body end must be a plain motion end"
                )
        self.lines = cable.lines
        self.degree = cable.degree
        #: first row of each body's points in the point arrays; the attachment table
        #: (columns of :mod:`fem_mooring.coupling_kernels`; the constants' slots −1 here)
        self.point_rows = np.cumsum([0] + [b.n_attachments for b in self.bodies])[:-1]
        self.n_points = int(sum(b.n_attachments for b in self.bodies))
        self.att = np.full((len(self.attachments), ck.N_ATT), -1, dtype=np.int64)
        for j, a in enumerate(self.attachments):
            self.att[j, ck.A_BODY], self.att[j, ck.A_ROW] = (
                a.body,
                self.point_rows[a.body] + a.point,
            )
        self.last_forces = [np.zeros((b.n_attachments, 3)) for b in self.bodies]
        self._J = None
        self.fused, self.fused_note = None, None
        self._want_fused, self._fused_implicit, self.fused_implicit_note = fused, None, None
        if fused:
            from .backend.fused import make_fused

            self.fused, self.fused_note = make_fused(self)

    # ---------------------------------------------------------------- helpers ---------
    def body_state(self, x: np.ndarray, i: int) -> np.ndarray:
        """U of body i (a view of x)."""
        o = self.nc + self.STATE * i
        return x[o : o + self.STATE]

    def set_end_data(self, x: np.ndarray) -> None:
        """Write every attachment's position and velocity into its line end."""
        kin = [b.attachment_state(self.body_state(x, i)) for i, b in enumerate(self.bodies)]
        for a in self.attachments:
            end = self.cable.lines[a.line].ends[a.which]
            pos, vel = kin[a.body]
            end.position.value[:] = pos[a.point]
            end.velocity.value[:] = vel[a.point]

    def end_forces(self, xc: np.ndarray, source=None) -> list[np.ndarray]:
        """Forces [N] (inertial) the lines exert on every attachment point of every body;
        ``source``: what gives them (default the cable system; the explicit right-hand
        side's backend after a :meth:`rhs` evaluation, ``end_force(k, which, x)``)."""
        source = source or self.cable
        rows = np.array([source.end_force(a.line, a.which, xc) for a in self.attachments])
        return self.point_forces(rows.reshape(-1, 3))

    def point_forces(self, rows: np.ndarray) -> list[np.ndarray]:
        """Per body, the forces [N] on its attachment points, (n_att, 3), from ``rows``
        (n_attachments, 3): the force of each attachment's line end on its holder."""
        forces = np.zeros((self.n_points, 3))
        for j, r in enumerate(self.att[:, ck.A_ROW].tolist()):  # ck.sum_end_forces, in NumPy
            forces[r] += rows[j]
        return [
            forces[s : s + b.n_attachments].copy() for s, b in zip(self.point_rows, self.bodies)
        ]

    @property
    def attachment_ends(self) -> np.ndarray:
        """Each attachment's end in the order of the end tables of
        :class:`fem_mooring.diagnostics.LineDiagnostics` (2 × line + which)."""
        return np.array([2 * a.line + a.which for a in self.attachments], dtype=np.int64)

    # -------------------------------------------------------------- explicit ----------
    def rhs(self, t: float, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Right-hand side of the coupled system into ``out``: in one compiled call
        (:attr:`fused`) where it can, else :meth:`rhs_python`."""
        if self.fused is not None and self.fused.rhs(t, x, out):
            self.last_forces = self.fused.body_forces
            return out
        return self.rhs_python(t, x, out)

    def rhs_python(self, t: float, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Right-hand side of the coupled system into ``out``, body by body in Python."""
        nc = self.nc
        if bounded(x[nc:]):
            self.set_end_data(x)
        self.cable.rhs(t, x[:nc], out[:nc])
        forces = self.end_forces(x[:nc], self.cable.rhs_backend)
        self.last_forces = forces
        for i, b in enumerate(self.bodies):
            o = nc + self.STATE * i
            U = self.body_state(x, i)
            if not bounded(U) or not np.all(np.isfinite(forces[i])):
                out[o : o + self.STATE] = np.nan  # the integrator's post-step check diagnoses it
                continue
            out[o : o + self.STATE] = b.rhs(t, U, forces[i])
        return out

    # -------------------------------------------------------------- implicit ----------
    def ifunction(self, t, x, xdot, out) -> None:
        """F = [cable F | U_t − rhs_body]: in one compiled call (:attr:`fused_implicit`,
        built at the first call) where it can, else :meth:`ifunction_python`."""
        if self._fused_implicit is None:
            self._fused_implicit, self.fused_implicit_note = False, "not requested"
            if self._want_fused:
                from .backend.fused_implicit import make_fused_implicit

                f, self.fused_implicit_note = make_fused_implicit(self)
                self._fused_implicit = f or False
        if self._fused_implicit and self._fused_implicit.ifunction(t, x, xdot, out):
            return
        self.ifunction_python(t, x, xdot, out)

    @property
    def fused_implicit(self):
        """The :class:`fem_mooring.backend.fused_implicit.FusedCoupledIFunction` in use
        (None: the Python residual, or no implicit residual evaluated yet)."""
        return self._fused_implicit or None

    def ifunction_python(self, t, x, xdot, out) -> None:
        """F = [cable F | U_t − rhs_body], body by body in Python; NaN where a body state
        is not finite (the integrator diagnoses it)."""
        nc = self.nc
        if not bounded(x[nc:]):
            out[:] = np.nan
            return
        self.set_end_data(x)
        self.cable.ifunction(t, x[:nc], xdot[:nc], out[:nc])
        forces = self.end_forces(x[:nc])
        for i, b in enumerate(self.bodies):
            o = nc + self.STATE * i
            out[o : o + self.STATE] = xdot[o : o + self.STATE] - b.rhs(
                t, self.body_state(x, i), forces[i]
            )

    # ------------------------------------------------------------ delegation ----------
    def stable_dt(self, cfl: float, x=None) -> float:
        return self.cable.stable_dt(cfl, None if x is None else x[: self.nc])

    def prepare_step(self, x) -> None:
        """Before a time step: the cable's (shock capturing) and the fused right-hand
        side's constants packed afresh."""
        self.cable.prepare_step(x[: self.nc])
        if self.fused is not None:
            self.fused.refresh()
        if self._fused_implicit:
            self._fused_implicit.refresh()

    def source_eigenvalues(self, x=None):
        return self.cable.source_eigenvalues(None if x is None else x[: self.nc])

    def strain(self, k: int, x=None):
        return self.cable.strain(k, None if x is None else x[: self.nc])

    def locate_node(self, node: int):
        return self.cable.locate_node(node)

    @property
    def cable_size(self) -> int:
        return self.nc

    def body_names(self) -> list[str]:
        return [getattr(b, "name", f"body{i + 1}") for i, b in enumerate(self.bodies)]

    def new_vector(self) -> PETSc.Vec:
        return PETSc.Vec().createSeq(self.size, comm=PETSc.COMM_SELF)


class CoupledStatics:
    """Static equilibrium of lines and bodies together.

    An outer Newton iteration on each body's pose (centre of mass O and the tilt of its
    axis, a rotation vector (θ_x, θ_y, 0)) drives the body's net force and the horizontal
    components of its moment to zero; each residual evaluation solves the lines' statics
    (:class:`fem_mooring.statics.StaticSolver`, warm-started) with the attachment points
    where the pose puts them.  The rotation about the body axis is left as given (no
    restoring moment acts on it for attachments on the axis).
    """

    def __init__(self, coupled: CoupledSystem, static_solver):
        self.c = coupled
        self.solver = static_solver
        self.iterations = 0

    def _pose_state(self, U0, p):
        U = U0.copy()
        U[0:3] = p[0:3]
        th = np.array([p[3], p[4], 0.0])
        ang = float(np.linalg.norm(th))
        if ang > 0:
            axis = th / ang
            U[3] = np.cos(ang / 2)
            U[4:7] = np.sin(ang / 2) * axis
        else:
            U[3:7] = (1.0, 0.0, 0.0, 0.0)
        U[7:13] = 0.0
        return U

    def _residual(self, x, poses, U0s):
        c = self.c
        for i, p in enumerate(poses):
            x[c.nc + 13 * i : c.nc + 13 * (i + 1)] = self._pose_state(U0s[i], p)
        c.set_end_data(x)
        xc = self.solver.solve(x0=x[: c.nc] if self._warm else None)
        self._warm = True
        x[: c.nc] = xc
        res = []
        for i, b in enumerate(c.bodies):
            U = c.body_state(x, i)
            forces = np.zeros((b.n_attachments, 3))
            for a in c.attachments:
                if a.body == i:
                    forces[a.point] += self.static_end_force(a, xc)
            pos, _ = b.attachment_state(U)
            net_b = (b.rho * b.volume - b.mass) * b.gravity
            F = forces.sum(axis=0) + np.array([0.0, 0.0, net_b])
            M = np.cross(pos - U[0:3], forces).sum(axis=0)
            ob = rotation_matrix(U[3:7]).T @ np.asarray(b.centre_of_buoyancy, float)
            M = M + np.cross(ob, np.array([0.0, 0.0, b.rho * b.volume * b.gravity]))
            res.append(np.concatenate([F, M[0:2]]))
        return np.concatenate(res)

    def static_end_force(self, a: Attachment, xc) -> np.ndarray:
        """Static force [N] of a line on its attachment: minus T q/|q| n at the end."""
        cab = self.c.cable
        line = cab.lines[a.line]
        val = cab.end_values(a.line, a.which, xc)
        q = val[6:9]
        stretch = float(np.sqrt(q @ q))
        T = float(line.spec.law.tension_np(stretch - 1.0))
        n = -1.0 if a.which == 0 else 1.0
        return -(T / stretch) * q * n

    def solve(self, x: np.ndarray, tol: float = 1e-6, max_it: int = 30) -> np.ndarray:
        """Equilibrium from the body poses in ``x``; returns the full static state."""
        c = self.c
        self._warm = False
        U0s = [c.body_state(x, i).copy() for i in range(len(c.bodies))]
        poses = []
        for U in U0s:
            poses.append(np.array([*U[0:3], 0.0, 0.0]))
        p = np.concatenate(poses)
        scale = max(abs((b.rho * b.volume - b.mass) * b.gravity) for b in c.bodies) + 1.0
        r = self._residual(x, p.reshape(-1, 5), U0s)
        for it in range(max_it):
            self.iterations = it
            if np.max(np.abs(r)) < tol * scale:
                return x
            J = np.empty((p.size, p.size))
            for j in range(p.size):
                h = 1e-4 if j % 5 < 3 else 1e-5
                pp = p.copy()
                pp[j] += h
                J[:, j] = (self._residual(x, pp.reshape(-1, 5), U0s) - r) / h
            dp = np.linalg.lstsq(J, -r, rcond=None)[0]
            step = 1.0
            while step > 1e-3:
                pn = p + step * dp
                rn = self._residual(x, pn.reshape(-1, 5), U0s)
                if np.linalg.norm(rn) < np.linalg.norm(r):
                    p, r = pn, rn
                    break
                step *= 0.5
            else:
                break
        if np.max(np.abs(r)) < tol * scale:
            return x
        raise NumericalFailure(
            f"coupled statics: body equilibrium not reached (residual {np.max(np.abs(r)):.3g} N)"
        )
