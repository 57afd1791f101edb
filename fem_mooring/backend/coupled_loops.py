"""The coupled explicit right-hand side in one compiled call (numba, ``cache=True``).

One call of :func:`coupled_rhs` does what :meth:`fem_mooring.coupling.CoupledSystem.rhs`
does on the compiled backend: the attachment kinematics of every body into the packed
constants the cable's kernels read (:func:`fem_mooring.coupling_kernels.attachment_states`,
:func:`~fem_mooring.coupling_kernels.write_end_data`), the cable right-hand side over the
FFCx kernels (:func:`fem_mooring.backend.loops.cable_rhs`), the end forces from the
boundary fluxes it keeps and the body equations (:func:`buoy.kernels.body_rhs` through
:func:`~fem_mooring.coupling_kernels.body_rates`).  No physics is written here: the
functions are those of :mod:`buoy.kernels` and :mod:`fem_mooring.coupling_kernels`, made
callable from compiled code by ``register_jitable`` (as :mod:`buoy.compiled` does), and
the cable loops of the cached :mod:`~fem_mooring.backend.loops` module.
:func:`coupled_ifunction` does the same for the implicit residual of
:meth:`~fem_mooring.coupling.CoupledSystem.ifunction` (the cable part from the implicit
forms' kernels, the end forces from their boundary fluxes).

Every argument is an array or a scalar; the tuples of the cable loops are built inside
the compiled call.  :mod:`fem_mooring.backend.cache` copies
this file into the on-disk cache under a key that hashes it together with
``loops.py``, :mod:`fem_mooring.coupling_kernels` and :mod:`buoy.kernels` (numba's own
cache checks only the time stamp of the caller's file).
"""

from numba import njit
from numba.extending import register_jitable

import buoy.compiled  # noqa: F401  (registers buoy.kernels with numba)
from fem_mooring import coupling_kernels as ck
from fem_mooring.backend.cache import loops

for _func in ck.KERNELS:
    register_jitable(_func)

_L = loops()
_cable_rhs = _L.cable_rhs
_assemble = _L.assemble

#: Status of :func:`coupled_rhs`: evaluated; a body's state (or quaternion) not usable for
#: the end data; a body's quaternion zero in its equations.
OK, BAD_END_DATA, BAD_BODY = 0, 1, 2


@njit(cache=True)
def coupled_rhs(
    x, out, nc, W, R, R2, F, F2,
    addr_a, itype_a, eoff_a, ents_a, coef_a, ca,
    addr_b, itype_b, eoff_b, ents_b, coef_b, cb,
    dm, gdm, gx, vdm, bs, fperm, cd, viscous, iw, gam, added, has_a, bal,
    att, bint, bflt, pos, vel, end_force, forces,
):  # fmt: skip
    """The coupled right-hand side [cable u_t | dU/dt of every body] into ``out``.

    Args:
        x, out: coupled state and its rate (cable dofs first, ``nc`` of them).
        W ... bal: the arguments of :func:`fem_mooring.backend.loops.cable_rhs`, its
            tuples spread out (form a: ``addr_a`` ... ``coef_a`` and its packed constants
            ``ca``; form b likewise; the shared maps; the mass inverse; the balance).
        att, bint, bflt: the attachment and body tables of
            :mod:`fem_mooring.coupling_kernels`.
        pos, vel, end_force, forces: scratch (points or attachments, 3).

    Returns:
        :data:`OK`, or :data:`BAD_END_DATA` (nothing evaluated) / :data:`BAD_BODY` (the
        cable part evaluated, a body's equations not): the caller then evaluates the
        right-hand side the plain way, which names the cause.
    """
    if ck.attachment_states(x, nc, bint, bflt, pos, vel) >= 0:
        return BAD_END_DATA
    ck.write_end_data(att, pos, vel, ca, cb)
    _cable_rhs(
        x[:nc], out[:nc], W, nc, R, R2, F, F2,
        (addr_a, itype_a, eoff_a, ents_a, coef_a), ca,
        (addr_b, itype_b, eoff_b, ents_b, coef_b), cb,
        (dm, gdm, gx, vdm, bs, fperm, cd), viscous, iw, gam, added, has_a, bal,
    )  # fmt: skip
    ck.flux_end_forces(att, F2, end_force)
    ck.sum_end_forces(att, end_force, forces)
    if ck.body_rates(x, out, nc, forces, bint, bflt) >= 0:
        return BAD_BODY
    return OK


@njit(cache=True)
def coupled_ifunction(
    x, xdot, out, nc, W, F0, F1,
    addr0, itype0, eoff0, ents0, coef0, c0,
    addr1, itype1, eoff1, ents1, coef1, c1, nparts,
    dm, gdm, gx, vdm, bs, fperm, cd, bal,
    att0, att1, bint, bflt, pos, vel, end_force, forces,
):  # fmt: skip
    """The coupled implicit residual [cable F(t, u, u_t) | U_t − dU/dt of every body] into
    ``out``.

    Args:
        x, xdot, out: coupled state, its rate and the residual (cable dofs first, ``nc``).
        W: the gather array of the implicit forms (u, u_t, then any further coefficient,
            already in place). F0, F1: the boundary-flux tables of the residual's parts.
        addr0 ... c0, addr1 ... c1: the parts of F (one per quadrature rule,
            :func:`fem_mooring.compat.form_parts`) and their packed constants; ``nparts``
            1 or 2 (with 1, part 1 repeats part 0 and is not assembled).
        dm ... cd: the shared maps of :func:`fem_mooring.backend.loops.assemble`.
        bal: the static balance added to the cable residual (zeros: none).
        att0, att1: the attachment table with the end-data slots of part 0 (columns
            ``A_*_A``) and part 1 (``A_*_B``) and the flux rows of part 0 (att0) and 1
            (att1). bint, bflt: the body tables. pos ... forces: scratch.

    Returns:
        :data:`OK`, or :data:`BAD_END_DATA` / :data:`BAD_BODY` as :func:`coupled_rhs`.
    """
    if ck.attachment_states(x, nc, bint, bflt, pos, vel) >= 0:
        return BAD_END_DATA
    ck.write_end_data(att0, pos, vel, c0, c1)
    W[:nc] = x[:nc]
    W[nc : 2 * nc] = xdot[:nc]
    r = out[:nc]
    r[:] = 0.0
    _assemble(r, F0, addr0, itype0, eoff0, ents0, coef0, c0, W, dm, gdm, gx, vdm, bs, fperm, cd)
    if nparts > 1:
        _assemble(
            r, F1, addr1, itype1, eoff1, ents1, coef1, c1, W, dm, gdm, gx, vdm, bs, fperm, cd
        )  # fmt: skip
    r += bal
    end_force[:, :] = 0.0
    ck.add_flux_forces(att0, F0, end_force)
    if nparts > 1:
        ck.add_flux_forces(att1, F1, end_force)
    ck.sum_end_forces(att0, end_force, forces)
    if ck.body_rates(x, out, nc, forces, bint, bflt) >= 0:
        return BAD_BODY
    for i in range(nc, x.shape[0]):
        out[i] = xdot[i] - out[i]
    return OK
