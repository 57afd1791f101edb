"""The coupled implicit residual of lines and bodies in one compiled call.

:meth:`fem_mooring.coupling.CoupledSystem.ifunction` evaluates, in Python, each body's
attachment kinematics into the ends' ``fem.Constant`` values, the cable residual
F(t, u, u_t) = M(u) u_t − R(u) over the implicit forms' kernels
(:class:`fem_mooring.backend.compiled_implicit.CompiledImplicit`), the end forces by the
trace formula (``CableSystem.end_force``) and each body's rows U_t − rhs(U, forces).
:class:`FusedCoupledIFunction` does all of that in one call of
:func:`fem_mooring.backend.coupled_loops.coupled_ifunction`, with the same functions: the
implicit forms' FFCx kernels, :mod:`fem_mooring.coupling_kernels` and :mod:`buoy.kernels`.
The end forces come from the boundary fluxes of F's exterior-facet integrals at the
attached ends (the facet terms of −R; the trace formula gives the same force to round-off,
1e-13 on the seed leg), so a term or law added to the UFL forms, the slack ramp included,
reaches them with no other edit.

Constants as in :mod:`fem_mooring.backend.fused`: packed from the ``fem.Constant``
objects at the first call of every step (:meth:`refresh`, from
``CoupledSystem.prepare_step``, marks them), per call only t, the prescribed ends' data
(:class:`~fem_mooring.backend.fused.TimedSlots`) and the attached ends' positions and
velocities (in the compiled call). The Jacobian
(:mod:`fem_mooring.coupling_jacobian`) sets the ``fem.Constant`` values it reads itself.

What the call cannot evaluate keeps the Python residual, decided once
(:func:`make_fused_implicit`, the reason in ``CoupledSystem.fused_implicit_note``); a call
whose body state cannot give end data (a zero quaternion) falls back to it for that call,
which names the cause.
"""

from __future__ import annotations

import numpy as np

from .. import coupling_kernels as ck
from ..mesh import END, START
from .fused import LazyPack, TimedSlots, body_reason, body_tables


def make_fused_implicit(coupled) -> tuple[FusedCoupledIFunction | None, str | None]:
    """The fused implicit residual of ``coupled``, or None and the reason it is not used."""
    if not coupled.bodies:
        return None, "no bodies"
    be = getattr(coupled.cable, "implicit_backend", None)
    if be is None or be.name != "compiled":
        return None, "the implicit backend is not the compiled one"
    reason = body_reason(coupled)
    if reason:
        return None, reason
    be._sync()
    if len(be.fparts) > 2:
        return None, f"the implicit residual has {len(be.fparts)} quadrature parts (at most 2)"
    for a in coupled.attachments:
        tag = (START if a.which == 0 else END) + a.line
        if not any(tag in p.facet_row for p in be.fparts):
            return None, f"line {a.line} end {a.which}: no boundary integral at the body end"
    return FusedCoupledIFunction(coupled), None


class FusedCoupledIFunction(LazyPack):
    """``ifunction(t, x, xdot, out)`` of a :class:`fem_mooring.coupling.CoupledSystem` in
    one call.

    Args:
        coupled: the coupled system; its cable system on the compiled implicit backend and
            its bodies compiled :class:`buoy.RigidBody` objects in still water or a current.
    """

    def __init__(self, coupled):
        from .cache import coupled_loops

        self.coupled = coupled
        self.cable = coupled.cable
        self.backend = coupled.cable.implicit_backend
        self.loops = coupled_loops()
        self._source = None
        self._x = np.zeros(coupled.size)
        self._xd = np.zeros(coupled.size)
        self.bint, self.bflt, rows = body_tables(coupled.bodies)
        self.pos, self.vel, self.forces = (np.zeros((rows, 3)) for _ in range(3))
        self.end_force = np.zeros((len(coupled.attachments), 3))
        self._bal_src, self._bal = False, np.zeros(self.cable.size)
        self._sync()

    def _sync(self) -> None:
        """The attachment tables, the timed constants and the call's arguments (again when
        the cable's implicit forms were rebuilt)."""
        be = self.backend
        be._sync()
        if self._source is be._source:
            return
        self._source = be._source
        parts = be.fparts
        p0, p1 = parts[0], parts[-1]
        two = len(parts) > 1
        self.att0, self.att1 = self.coupled.att.copy(), self.coupled.att.copy()
        for j, a in enumerate(self.coupled.attachments):
            end = self.cable.lines[a.line].ends[a.which]
            tag = (START if a.which == 0 else END) + a.line
            self.att0[j, ck.A_POS_A :] = (
                p0.slot(end.position), p0.slot(end.velocity),
                p1.slot(end.position) if two else -1, p1.slot(end.velocity) if two else -1,
                p0.facet_row.get(tag, -1),
            )  # fmt: skip
            self.att1[j, ck.A_FLUX] = p1.facet_row.get(tag, -1) if two else -1
        self.timed = TimedSlots(self.cable, self.coupled.attachments, parts)
        self._parts = (p0.fsum, p1.fsum, *p0.data, p0.consts, *p1.data, p1.consts, len(parts))
        self.refresh()

    def _balance(self) -> np.ndarray:
        """The cable system's static balance as one vector added to F (zeros: none)."""
        bal = self.cable.balance
        if bal is not self._bal_src:
            self._bal[:] = 0.0
            if bal is not None:
                self._bal += bal[0] + (bal[1] if self.cable.viscous else 0.0)
            self._bal_src = bal
        return self._bal

    def ifunction(self, t: float, x: np.ndarray, xdot: np.ndarray, out: np.ndarray) -> bool:
        """The coupled residual into ``out``; False when the call could not evaluate it (a
        body state or quaternion not usable; the caller evaluates it the plain way)."""
        self._sync()
        self._pack()
        self.timed.write(t)
        be = self.backend
        st, n = be.store, be.n
        for off, arr in st.extra:
            st.W[off : off + arr.size] = arr
        be._u[:] = x[:n]  # what the end-force code reads (as on the Python path)
        be._udot[:] = xdot[:n]
        np.copyto(self._x, x)  # writable copies: one compiled specialisation
        np.copyto(self._xd, xdot)
        status = self.loops.coupled_ifunction(
            self._x, self._xd, out, n, st.W, *self._parts, *be.shared, self._balance(),
            self.att0, self.att1, self.bint, self.bflt, self.pos, self.vel, self.end_force,
            self.forces,
        )  # fmt: skip
        return status == self.loops.OK
