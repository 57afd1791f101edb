"""The coupling of lines and bodies per right-hand side, written once (paper Eqs. 9, 16–17).

Every function here works on floats and NumPy arrays, in the subset of Python that numba
compiles, and calls the body physics of :mod:`buoy.kernels` (not a copy of it).  The plain
caller, :class:`fem_mooring.coupling.CoupledSystem` (``set_end_data``, ``end_forces``),
runs them as Python; the fused coupled right-hand side
(:mod:`fem_mooring.backend.coupled_loops`) runs the same functions compiled by numba, in
one call with the cable's kernels.  All of them live in this one file, part of the key of
the on-disk cache of the fused loops (:mod:`fem_mooring.backend.cache`).

Layouts (built by :class:`fem_mooring.backend.fused.FusedCoupledRHS`):

* ``att``: one row per attachment (int64), columns ``A_*``: its body, its row in the
  attachment-point arrays (``pos``, ``vel``, ``forces``: all bodies' points one after the
  other), the offsets of the end's position and velocity constants in the packed
  constants of form a and form b (−1: the form does not read it) and the row of the end's
  boundary integral in the boundary-flux table of the form holding the momentum equation.
* ``bint``: one row per body (int64), columns ``B_*``: model, inertia form and fluid ids
  of :mod:`buoy.kernels`, the translation-only flag, the number of quadrature points and
  of attachment points, the body's first row in the point arrays, and the offsets in
  ``bflt`` of its constants in :func:`buoy.kernels.body_rhs` order, then its flow.
* ``bflt``: all bodies' constants (float64), flat.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from buoy import kernels as bk
from fem_mooring.line_kernels import OVERFLOW

KERNELS: list[Callable] = []

#: Columns of ``att``.
A_BODY, A_ROW, A_POS_A, A_VEL_A, A_POS_B, A_VEL_B, A_FLUX = range(7)
N_ATT = 7
#: Columns of ``bint``: ids, sizes, then the offsets of p, hp, quad, om, M_e^-1,
#: M_e[:3, :3]^-1, I, M_a, fluid inertia and the flow in ``bflt``.
B_MODEL, B_FORM, B_FLUID, B_TRANSLATION, B_NQ, B_NPTS, B_ROW = range(7)
B_P, B_HP, B_QUAD, B_OM, B_MINV, B_MINV3, B_INERTIA, B_MA, B_FI, B_FLOW = range(7, 17)
N_BINT = 17


def kernel(func: Callable) -> Callable:
    """Register ``func`` as a kernel (compiled callers get its compiled form)."""
    KERNELS.append(func)
    return func


@kernel
def finite(a) -> bool:
    """Whether every entry of the 1-D array ``a`` is finite and below
    :data:`~fem_mooring.line_kernels.OVERFLOW` in magnitude."""
    for i in range(a.shape[0]):
        if not abs(a[i]) < OVERFLOW:
            return False
    return True


@kernel
def finite_rows(a) -> bool:
    """Whether every entry of the 2-D array ``a`` is finite."""
    for i in range(a.shape[0]):
        if not finite(a[i]):
            return False
    return True


@kernel
def write_end_data(att, pos, vel, ca, cb) -> None:
    """Every attachment's position [m] and velocity [m/s] (rows of ``pos``, ``vel``) into
    the packed constants ``ca`` (form a) and ``cb`` (form b) where the forms read them."""
    for j in range(att.shape[0]):
        r = att[j, A_ROW]
        for c in range(3):
            if att[j, A_POS_A] >= 0:
                ca[att[j, A_POS_A] + c] = pos[r, c]
            if att[j, A_VEL_A] >= 0:
                ca[att[j, A_VEL_A] + c] = vel[r, c]
            if att[j, A_POS_B] >= 0:
                cb[att[j, A_POS_B] + c] = pos[r, c]
            if att[j, A_VEL_B] >= 0:
                cb[att[j, A_VEL_B] + c] = vel[r, c]


@kernel
def sum_end_forces(att, end_force, forces) -> None:
    """``forces`` (rows of the attachment points) = the sum of the forces [N] the lines
    exert on each point, ``end_force[j]`` that of attachment j."""
    forces[:, :] = 0.0
    for j in range(att.shape[0]):
        r = att[j, A_ROW]
        for c in range(3):
            forces[r, c] += end_force[j, c]


@kernel
def flux_end_force(fsum, row, out) -> None:
    """The force [N] a line exerts on the holder of an end into ``out`` (3): minus the
    momentum components (3–5) of the end's boundary flux, row ``row`` of ``fsum``."""
    for c in range(3):
        out[c] = -fsum[row, 3 + c]


@kernel
def flux_end_forces(att, fsum, end_force) -> None:
    """:func:`flux_end_force` of every attachment (row ``att[j, A_FLUX]`` of ``fsum``)
    into the rows of ``end_force``."""
    for j in range(att.shape[0]):
        flux_end_force(fsum, att[j, A_FLUX], end_force[j])


@kernel
def add_flux_forces(att, fsum, end_force) -> None:
    """Add to ``end_force[j]`` the momentum components (3–5) of row ``att[j, A_FLUX]`` of
    ``fsum`` (none where the row is −1): the force [N] a line exerts on the holder of an
    end from the boundary flux of its implicit residual F = M u_t − R, whose facet terms
    are those of −R (:func:`flux_end_force`); summed over the residual's parts."""
    for j in range(att.shape[0]):
        row = att[j, A_FLUX]
        if row >= 0:
            for c in range(3):
                end_force[j, c] += fsum[row, 3 + c]


@kernel
def attachment_states(x, nc, bint, bflt, pos, vel) -> int:
    """Attachment positions and velocities of every body (Eqs. 16–17,
    :func:`buoy.kernels.attachment_kinematics`) into ``pos``, ``vel``; returns the first
    body whose state is not finite or whose quaternion is zero (−1: none; then nothing
    is written for it or the bodies after it)."""
    for i in range(bint.shape[0]):
        u = x[nc + 13 * i : nc + 13 * (i + 1)]
        if not finite(u):
            return i
        r0, n = bint[i, B_ROW], bint[i, B_NPTS]
        om = _mat(bflt, bint, i, B_OM, n, 3)
        n2 = bk.attachment_kinematics(
            pos[r0 : r0 + n], vel[r0 : r0 + n], u, om, bint[i, B_TRANSLATION]
        )
        if not 0.0 < n2 < math.inf:
            return i
    return -1


@kernel
def body_rates(x, out, nc, forces, bint, bflt) -> int:
    """dU/dt of every body (:func:`buoy.kernels.body_rhs`) into ``out`` after the cable
    dofs; a body whose state or forces are not finite gets NaN (the integrator's check
    diagnoses it).  Returns the first body whose quaternion is zero (−1: none)."""
    for i in range(bint.shape[0]):
        o = nc + 13 * i
        u = x[o : o + 13]
        r0, n, nq = bint[i, B_ROW], bint[i, B_NPTS], bint[i, B_NQ]
        f = forces[r0 : r0 + n]
        if not finite(u) or not finite_rows(f):
            out[o : o + 13] = np.nan
            continue
        n2 = bk.body_rhs(
            out[o : o + 13], u, f, _vec(bflt, bint, i, B_FLOW, 6),
            bint[i, B_MODEL], bint[i, B_FORM], bint[i, B_FLUID],
            _vec(bflt, bint, i, B_P, bk.N_BODY), _vec(bflt, bint, i, B_HP, bk.N_HYDRO),
            _mat(bflt, bint, i, B_QUAD, 3, nq), _mat(bflt, bint, i, B_OM, n, 3),
            _mat(bflt, bint, i, B_MINV, 6, 6), _mat(bflt, bint, i, B_MINV3, 3, 3),
            _mat(bflt, bint, i, B_INERTIA, 3, 3), _mat(bflt, bint, i, B_MA, 6, 6),
            _mat(bflt, bint, i, B_FI, 6, 3),
        )  # fmt: skip
        if not 0.0 < n2 < math.inf:
            return i
    return -1


@kernel
def _vec(bflt, bint, i, col, n):
    """Constant ``col`` of body i: the ``n`` entries of ``bflt`` from its offset."""
    o = bint[i, col]
    return bflt[o : o + n]


@kernel
def _mat(bflt, bint, i, col, rows, cols):
    """Constant ``col`` of body i: ``bflt`` from its offset as a (rows, cols) array."""
    o = bint[i, col]
    return bflt[o : o + rows * cols].reshape((rows, cols))
