"""The coupled explicit right-hand side of lines and bodies in one compiled call.

:meth:`fem_mooring.coupling.CoupledSystem.rhs` on the compiled backend evaluates, in
Python, each body's attachment kinematics, writes them into the ends' ``fem.Constant``
values, packs the forms' constants, runs the cable loops, reads the end forces and calls
each body's right-hand side.  :class:`FusedCoupledRHS` does all of that in one call of
:func:`fem_mooring.backend.coupled_loops.coupled_rhs`, with the same functions
(:mod:`buoy.kernels`, :mod:`fem_mooring.coupling_kernels`, the cable's FFCx kernels).

Constants.  The forms' packed constants (``_FormData.consts``) are filled from the
``fem.Constant`` objects at the first call after it is built and after every step's start
(:meth:`FusedCoupledRHS.refresh` from :meth:`CoupledSystem.prepare_step` marks them; a
run that never calls it packs nothing); a constant another object writes
between two steps is seen at the next step (nothing in a run does: the statics restores
the law constants it scales, before the first step).  Per call only what changes within
a step is written, straight into the packed arrays: the time t, the data of the ends
with a prescribed motion or force (evaluated here in Python, once per call) and, in the
compiled call, the attached ends' positions and velocities.  The ``fem.Constant``
objects of t, of the prescribed motions and of the attached ends are not written per
call; every other reader sets them itself first (the energy guard and the output call
``set_end_data`` and ``Motion.update``; the implicit path and the statics
``update_time``).  Those of prescribed forces are (``Force.update``): the energy guard
reads them without updating them.

What the fused call cannot evaluate keeps the Python right-hand side, decided once when
the coupled system is built (:func:`make_fused`, the reason in ``fused_note``).
"""

from __future__ import annotations

import numpy as np

from buoy import RigidBody
from buoy.body import COMPILED_FLUIDS

from .. import coupling_kernels as ck
from ..ends import Force, Motion
from ..mesh import END, START


def body_reason(coupled) -> str | None:
    """Why the bodies of ``coupled`` cannot be evaluated in a fused call (None: they can)."""
    if not coupled.bodies:
        return "no bodies"
    for i, b in enumerate(coupled.bodies):
        name = getattr(b, "name", f"body{i + 1}")
        if not isinstance(b, RigidBody):
            return f"body {name!r} is not a buoy.RigidBody"
        if type(b.fluid) not in COMPILED_FLUIDS:
            return (
                f"body {name!r}: its fluid ({type(b.fluid).__name__}, e.g. waves) has no "
                "compiled form"
            )
        if not b.compiled:
            return f"body {name!r} is evaluated in plain Python (compiled=False)"
    return None


def make_fused(coupled) -> tuple[FusedCoupledRHS | None, str | None]:
    """The fused right-hand side of ``coupled``, or None and the reason it is not used."""
    if not coupled.bodies:
        return None, "no bodies"
    if coupled.cable.rhs_backend.name != "compiled":
        return None, f"the cable system's backend is {coupled.cable.rhs_backend.name!r}"
    reason = body_reason(coupled)
    return (None, reason) if reason else (FusedCoupledRHS(coupled), None)


def body_tables(bodies) -> tuple[np.ndarray, np.ndarray, int]:
    """The body tables ``bint``, ``bflt`` (:mod:`fem_mooring.coupling_kernels`) and the
    number of attachment points of all bodies."""
    bint = np.zeros((len(bodies), ck.N_BINT), dtype=np.int64)
    parts, off, row = [], 0, 0
    for i, b in enumerate(bodies):
        (model, form, fluid), consts, flow = b.kernel_arguments
        n, nq = b.n_attachments, np.shape(consts[2])[1]
        bint[i, : ck.B_P] = (model, form, fluid, int(b.translation_only), nq, n, row)
        for col, a in zip(range(ck.B_P, ck.N_BINT), (*consts, flow), strict=True):
            a = np.ascontiguousarray(a, dtype=float).ravel()
            bint[i, col] = off
            parts.append(a)
            off += a.size
        row += n
    return bint, (np.concatenate(parts) if parts else np.zeros(1)), row


class TimedSlots:
    """The packed constants a fused call writes per call: the time t and the data of the
    ends with a prescribed motion or force (not attached to a body), in every form of
    ``forms`` (:class:`fem_mooring.backend.compiled._FormData`) that reads them; the ends
    held by a constant motion are written once, by :meth:`refresh`."""

    def __init__(self, cable, attachments, forms):
        attached = {(a.line, a.which) for a in attachments}
        self.forms = forms
        self.t_slots = [(f.consts, f.slot(cable.t)) for f in forms]
        self.t_slots = [(c, s) for c, s in self.t_slots if s >= 0]
        self.motions, self.held, self.end_forces = [], [], []
        for k, line in enumerate(cable.lines):
            for w, end in enumerate(line.ends):
                if (k, w) in attached:
                    continue
                if isinstance(end, Motion) and end.motion is not None:
                    if getattr(end.motion, "constant", False):
                        self.held.append(end)
                        continue
                    slots = [(f.consts, f.slot(end.position), f.slot(end.velocity)) for f in forms]
                    self.motions.append((end.motion, slots))
                elif isinstance(end, Force) and end.update_fn is not None:
                    slots = [(f.consts, f.slot(end.force)) for f in forms]
                    self.end_forces.append((end, [(c, s) for c, s in slots if s >= 0]))

    def refresh(self) -> None:
        """Pack every constant of the forms from its ``fem.Constant`` (a constant end's
        data written first)."""
        for end in self.held:
            end.update(0.0)  # a constant motion: written once
        for f in self.forms:
            f.pack_constants()

    def write(self, t: float) -> None:
        """t and the prescribed ends' data at t into the packed constants."""
        for c, s in self.t_slots:
            c[s] = t
        for motion, slots in self.motions:
            p, v = motion(t)
            for c, sp, sv in slots:
                if sp >= 0:
                    c[sp : sp + 3] = p
                if sv >= 0:
                    c[sv : sv + 3] = v
        for end, slots in self.end_forces:
            end.update(t)  # its fem.Constant too: the energy guard reads it, not updating it
            f = end.force.value
            for c, s in slots:
                c[s : s + 3] = f


class LazyPack:
    """The forms' constants packed at the first call after :meth:`refresh` (a base of the
    fused calls; it uses their ``timed`` :class:`TimedSlots`)."""

    def refresh(self) -> None:
        """Pack every constant of the forms from its ``fem.Constant`` at the next call (a
        run that never calls this object, e.g. an implicit one for the explicit call, does
        not pack them at every step)."""
        self._stale = True

    def _pack(self) -> None:
        if self._stale:
            self.timed.refresh()
            self._stale = False


class FusedCoupledRHS(LazyPack):
    """``rhs(t, x, out)`` of a :class:`fem_mooring.coupling.CoupledSystem` in one call.

    Args:
        coupled: the coupled system; its cable system on the compiled backend and its
            bodies compiled :class:`buoy.RigidBody` objects in still water or a current.
    """

    def __init__(self, coupled):
        from .cache import coupled_loops

        self.coupled = coupled
        self.cable = coupled.cable
        self.backend = coupled.cable.rhs_backend
        self.loops = coupled_loops()
        self._source = None
        self._x = np.zeros(coupled.size)
        self._bodies()
        self._sync()  # numba compiles (or loads from its cache) at the first call

    # ------------------------------------------------------------------ tables ---------
    def _bodies(self) -> None:
        """The body tables ``bint``, ``bflt`` (:mod:`fem_mooring.coupling_kernels`)."""
        bodies = self.coupled.bodies
        self.bint, self.bflt, rows = body_tables(bodies)
        self.pos, self.vel, self.forces = (np.zeros((rows, 3)) for _ in range(3))
        starts = self.bint[:, ck.B_ROW]
        self.body_forces = [self.forces[s : s + b.n_attachments] for s, b in zip(starts, bodies)]

    def _sync(self) -> None:
        """The attachment table, the time-dependent constants and the call's arguments
        (again when the cable's forms were rebuilt)."""
        be = self.backend
        be._sync()
        if self._source is be._source:
            return
        self._source = be._source
        fa, fb = be.forms[0], be.forms[-1]
        self.ca = fa.consts
        self.cb = fb.consts if be.viscous else fa.consts
        self.forms = [fa, fb] if be.viscous else [fa]
        self.att = self.coupled.att.copy()  # body, point row; the slots and flux rows here
        for j, a in enumerate(self.coupled.attachments):
            end = self.cable.lines[a.line].ends[a.which]
            tag = (START if a.which == 0 else END) + a.line
            self.att[j, ck.A_POS_A :] = (
                fa.slot(end.position), fa.slot(end.velocity),
                fb.slot(end.position), fb.slot(end.velocity), fb.facet_row[tag],
            )  # fmt: skip
        self.end_force = np.zeros((len(self.coupled.attachments), 3))
        self.timed = TimedSlots(self.cable, self.coupled.attachments, self.forms)
        self._bal = None
        self._arguments()
        self.refresh()

    def _arguments(self) -> None:
        """The arguments of ``coupled_rhs`` after (x, out), in its order."""
        be = self.backend
        fa, fb = be.forms[0], be.forms[-1]
        self._bal = be._balance()
        self._args = (
            self.cable.size, be.store.W, be.R, be.R2, fa.fsum, fb.fsum,
            *fa.data, self.ca, *fb.data, self.cb, *be.shared, be.viscous, *be.mass,
            self._bal, self.att, self.bint, self.bflt, self.pos, self.vel, self.end_force,
            self.forces,
        )  # fmt: skip

    # ------------------------------------------------------------------- call ----------
    def rhs(self, t: float, x: np.ndarray, out: np.ndarray) -> bool:
        """The coupled right-hand side into ``out``; False when the fused call could not
        evaluate it (a body state or quaternion not usable; nothing is then kept and the
        caller evaluates it the plain way, which names the cause)."""
        self._sync()
        self._pack()
        self.timed.write(t)
        be = self.backend
        be.stage()
        if be._balance() is not self._bal:
            self._arguments()
        # a writable copy: one compiled specialisation (the TS hands a read-only state)
        np.copyto(self._x, x)
        status = self.loops.coupled_rhs(self._x, out, *self._args)
        if status != self.loops.OK:
            return False
        be.keep(x[: self.cable.size])
        return True
