"""Compiled assembly loops over the FFCx kernels of a form (numba, ``cache=True``).

This module holds no physics and nothing specific to a form: the kernels are reached
through their addresses (``addr``), the cells and facets they integrate over through
flat entity lists, and the coefficients through the gather table ``coef`` (one row per
coefficient of the form: offset of its values in ``W``, block size, dofs per cell and
offset of its cell dofmap in ``dm``), all taken from DOLFINx by
:mod:`fem_mooring.backend.compiled`.  Calling a kernel by its address from compiled code
costs what a C call costs; a cffi function object passed into a numba function instead
is re-typed on every call (≈ 90 µs).

:mod:`fem_mooring.backend.cache` copies this file into the on-disk cache directory and
imports it from there, so that numba's own cache (next to the copy) keeps the machine
code between runs.

Integral types in ``itype``: 0 cell, 1 exterior facet, 2 interior facet (UFCx order).
"""

import llvmlite.ir as lir
import numpy as np
from numba import njit, types
from numba.extending import intrinsic


def _kernel_intrinsic(custom_data: bool):
    """An intrinsic calling the kernel at an address with the arrays' data pointers:
    ``void kernel(double*, const double*, const double*, const double*, const int*,
    const uint8_t*)``, with ``void* custom_data`` (a null pointer) as a seventh argument
    when ``custom_data``."""

    def call(typingctx, addr, A, w, c, x, ent, perm):
        sig = types.void(addr, A, w, c, x, ent, perm)

        def codegen(context, builder, signature, args):
            ptrs = []
            for ty, val in zip(signature.args[1:], args[1:]):
                ptrs.append(context.make_array(ty)(context, builder, val).data)
            if custom_data:
                ptrs.append(lir.Constant(lir.IntType(8).as_pointer(), None))
            fnty = lir.FunctionType(lir.VoidType(), [p.type for p in ptrs])
            fn = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(fn, ptrs)
            return context.get_dummy_value()

        return sig, codegen

    call.__name__ = "_call_kernel_data" if custom_data else "_call_kernel"
    return intrinsic(call)


_call_kernel = _kernel_intrinsic(False)
_call_kernel_data = _kernel_intrinsic(True)


@njit(cache=True)
def _kernel(custom, addr, A, w, c, x, ent, perm):
    """Call one kernel, with the null ``custom_data`` argument when ``custom``."""
    if custom:
        _call_kernel_data(addr, A, w, c, x, ent, perm)
    else:
        _call_kernel(addr, A, w, c, x, ent, perm)


@njit(cache=True)
def _gather(wbuf, base, cell, coef, dm, W, stride):
    """Coefficient values of ``cell`` into ``wbuf`` (at ``base`` + k-th block)."""
    for k in range(coef.shape[0]):
        off, bs, nd, dmo, wo = coef[k, 0], coef[k, 1], coef[k, 2], coef[k, 3], coef[k, 4]
        for i in range(nd):
            d = dm[dmo + cell * nd + i]
            for b in range(bs):
                wbuf[stride * wo + base + i * bs + b] = W[off + d * bs + b]


@njit(cache=True)
def _geometry(xbuf, base, cell, gdm, gx):
    for i in range(gdm.shape[1]):
        v = gdm[cell, i]
        for j in range(3):
            xbuf[base + 3 * i + j] = gx[v, j]


@njit(cache=True)
def _tabulate(
    A, nz, t, e, ents, kaddr, coef, consts, W, dm, gdm, gx, fperm, cd, wbuf, xbuf, ent, perm
):
    """The element tensor of entity ``e`` (offset in ``ents``) of an integral of type ``t``
    into ``A`` (its first ``nz`` entries zeroed first: the kernels add); returns its cell
    and, for an interior facet, the second cell (−1 otherwise)."""
    A[:nz] = 0.0
    if t == 2:
        c0, c1 = ents[e], ents[e + 2]
        ent[0], ent[1] = ents[e + 1], ents[e + 3]
        perm[0], perm[1] = fperm[2 * c0 + ent[0]], fperm[2 * c1 + ent[1]]
        _gather(wbuf, 0, c0, coef, dm, W, 2)
        _gather_second(wbuf, c1, coef, dm, W)
        _geometry(xbuf, 0, c0, gdm, gx)
        _geometry(xbuf, 3 * gdm.shape[1], c1, gdm, gx)
        _kernel(cd, kaddr, A, wbuf, consts, xbuf, ent, perm)
        return c0, c1
    c0 = ents[e]
    ent[0] = ents[e + 1] if t == 1 else 0
    perm[0] = fperm[2 * c0 + ent[0]] if t == 1 else 0
    _gather(wbuf, 0, c0, coef, dm, W, 1)
    _geometry(xbuf, 0, c0, gdm, gx)
    _kernel(cd, kaddr, A, wbuf, consts, xbuf, ent, perm)
    return c0, -1


@njit(cache=True)
def _buffers(coef, gdm):
    """Scratch arrays of the kernel calls: packed coefficients (two cells), coordinates,
    local facet indices and permutations."""
    ncoef = 0
    for k in range(coef.shape[0]):
        ncoef = max(ncoef, coef[k, 4] + coef[k, 1] * coef[k, 2])
    wbuf = np.zeros(2 * ncoef)
    xbuf = np.zeros(6 * gdm.shape[1])
    return wbuf, xbuf, np.zeros(2, dtype=np.int32), np.zeros(2, dtype=np.uint8)


@njit(cache=True)
def assemble(out, fsum, addr, itype, eoff, ents, coef, consts, W, dm, gdm, gx, vdm, bs, fperm, cd):
    """Add the form's vector into ``out`` (length bs × number of test-space nodes).

    ``fsum[i]`` gets, for an exterior-facet integral i, the sum of its element vector over
    the nodes per component: the boundary flux itself (the nodal basis sums to one).

    Args:
        addr: kernel addresses, one per integral.  itype: its integral type.
        eoff: entity-list offsets (integral i uses ents[eoff[i]:eoff[i + 1]]: cells;
            (cell, local facet) pairs; or (cell0, facet0, cell1, facet1) quadruples).
        coef: (n_coefficients, 5) gather table; column 4 is the running offset in units
            of a cell's packed size (the kernels' coefficient offsets).
        consts: the packed constants.  W: all coefficient values.  dm: flat dofmaps.
        gdm, gx: geometry dofmap (cells, 2) and coordinates (vertices, 3).
        vdm: test-space dofmap (cells, nodes per cell).  bs: test-space block size.
        fperm: facet permutation codes per (cell, local facet), 2 facets per cell.
        cd: whether the kernels take the ``custom_data`` argument.
    """
    nd = vdm.shape[1]
    wbuf, xbuf, ent, perm = _buffers(coef, gdm)
    A = np.zeros(2 * nd * bs)
    fsum[:, :] = 0.0
    for i in range(addr.shape[0]):
        t = itype[i]
        step = 1 if t == 0 else (2 if t == 1 else 4)
        for e in range(eoff[i], eoff[i + 1], step):
            c0, c1 = _tabulate(
                A,
                (2 if t == 2 else 1) * nd * bs,
                t,
                e,
                ents,
                addr[i],
                coef,
                consts,
                W,
                dm,
                gdm,
                gx,
                fperm,
                cd,
                wbuf,
                xbuf,
                ent,
                perm,
            )
            _scatter(out, A, 0, c0, vdm, bs)
            if t == 2:
                _scatter(out, A, nd * bs, c1, vdm, bs)
            elif t == 1:
                for j in range(nd):
                    for b in range(bs):
                        fsum[i, b] += A[j * bs + b]


@njit(cache=True)
def assemble_matrix(
    vals, pos, poff, addr, itype, eoff, ents, coef, consts, W, dm, gdm, gx, vdm, bs, fperm, cd
):
    """Add the bilinear form's matrix into the CSR value array ``vals``.

    Each element matrix (row-major; an interior facet's is the 2 × 2 block matrix of its
    two cells) goes entry by entry to ``vals[pos[p]]``, p running from ``poff[i]`` over the
    entities of integral i: ``pos`` is the CSR index of every (entity, local row, local
    column), built once from the sparsity (:mod:`fem_mooring.backend.compiled_implicit`);
    −1 where the sparsity leaves the entry out (zero for every state). The other arguments
    are those of :func:`assemble` (test and trial space are one).
    """
    m1 = vdm.shape[1] * bs
    wbuf, xbuf, ent, perm = _buffers(coef, gdm)
    A = np.zeros(4 * m1 * m1)
    for i in range(addr.shape[0]):
        t = itype[i]
        step = 1 if t == 0 else (2 if t == 1 else 4)
        mm = 4 * m1 * m1 if t == 2 else m1 * m1
        p = poff[i]
        for e in range(eoff[i], eoff[i + 1], step):
            _tabulate(
                A,
                mm,
                t,
                e,
                ents,
                addr[i],
                coef,
                consts,
                W,
                dm,
                gdm,
                gx,
                fperm,
                cd,
                wbuf,
                xbuf,
                ent,
                perm,
            )
            for k in range(mm):
                q = pos[p + k]
                if q >= 0:  # −1: an entry that is zero for every state (not stored)
                    vals[q] += A[k]
            p += mm


@njit(cache=True)
def _gather_second(wbuf, cell, coef, dm, W):
    """Interior facets: the second cell's block of coefficient k follows the first's."""
    for k in range(coef.shape[0]):
        off, bs, nd, dmo, wo = coef[k, 0], coef[k, 1], coef[k, 2], coef[k, 3], coef[k, 4]
        base = 2 * wo + nd * bs
        for i in range(nd):
            d = dm[dmo + cell * nd + i]
            for b in range(bs):
                wbuf[base + i * bs + b] = W[off + d * bs + b]


@njit(cache=True)
def _scatter(out, A, base, cell, vdm, bs):
    for i in range(vdm.shape[1]):
        d = vdm[cell, i]
        for b in range(bs):
            out[d * bs + b] += A[base + i * bs + b]


@njit(cache=True)
def mass_inverse(R, x, out, inv_w, gamma, added, has_added):
    """u_t = M(u)⁻¹ R for the nodal (diagonal) mass: r_t, q_t = R/w; v_t with the added
    mass acting normal to the tangent t = q/|q| (``CableSystem.rhs``)."""
    n = inv_w.shape[0]
    for i in range(n):
        iw = inv_w[i]
        o = 9 * i
        for c in range(3):
            out[o + c] = R[o + c] * iw
            out[o + 6 + c] = R[o + 6 + c] * iw
        if has_added:
            qq = 0.0
            for c in range(3):
                qq += x[o + 6 + c] * x[o + 6 + c]
            qn = np.sqrt(qq)
            tr = 0.0
            for c in range(3):
                tr += x[o + 6 + c] / qn * R[o + 3 + c] * iw
            for c in range(3):
                tc = x[o + 6 + c] / qn
                rv = R[o + 3 + c] * iw
                out[o + 3 + c] = (rv - tr * tc) / (gamma[i] + added[i]) + tr * tc / gamma[i]
        else:
            for c in range(3):
                out[o + 3 + c] = R[o + 3 + c] * iw / gamma[i]


@njit(cache=True)
def cable_rhs(
    x, out, W, n, R, R2, F, F2, fa, ca, fb, cb, shared, viscous, iw, gam, added, has_a, bal
):
    """The whole cable right-hand side: W[:n] = x, the residual of form a minus the static
    balance bal[0] (and, for a visco-elastic law, q_t into W[n:2n] and then form b minus
    bal[1]), then M⁻¹R into ``out``; the boundary fluxes of the exterior-facet integrals into
    F (form a) and F2 (form b)."""
    dm, gdm, gx, vdm, bs, fperm, cd = shared
    W[:n] = x
    R[:] = 0.0
    assemble(R, F, fa[0], fa[1], fa[2], fa[3], fa[4], ca, W, dm, gdm, gx, vdm, bs, fperm, cd)
    R -= bal[0]
    if viscous:
        for i in range(iw.shape[0]):
            for c in range(6, 9):
                W[n + 9 * i + c] = R[9 * i + c] * iw[i]
        R2[:] = 0.0
        assemble(R2, F2, fb[0], fb[1], fb[2], fb[3], fb[4], cb, W, dm, gdm, gx, vdm, bs, fperm, cd)
        R2 -= bal[1]
        R += R2
    mass_inverse(R, x, out, iw, gam, added, has_a)
