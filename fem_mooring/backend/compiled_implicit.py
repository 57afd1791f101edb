"""The compiled backend of the implicit path: F(t, u, u_t) and its Jacobian from FFCx kernels.

Data flow: the UFL forms of :meth:`fem_mooring.system.CableSystem.implicit_forms` (the
implicit residual F = M(u) u_t − R(u) and J = ∂F/∂u + a ∂F/∂u_t, a the TS shift held in
``system.shift``) → DOLFINx/FFCx compile them (one compiled form per quadrature rule,
:func:`fem_mooring.compat.form_parts`) → :func:`fem_mooring.compat.form_layout` reads the
kernels, entity lists, coefficient and constant order → the loops of
:mod:`fem_mooring.backend.loops`: :func:`~fem_mooring.backend.loops.assemble` for F,
:func:`~fem_mooring.backend.loops.assemble_matrix` for J.

The Jacobian goes straight into the CSR value array of a PETSc AIJ matrix that shares
that array (:func:`fem_mooring.compat.aij_with_arrays`): :meth:`CompiledImplicit.create_matrix`
builds the sparsity from the entities of J's integrals (plus any extra entries, e.g. the
rows and columns of coupled bodies) and, once, the CSR index of every (entity, local row,
local column); each Jacobian is then one pass ``vals[pos] += A_local`` over the kernels
and one ``assemble()``, which advances the matrix's state so that the LU factors are
recomputed (numerically: the sparsity never changes, so PETSc factors symbolically once).
Nothing here knows a term: a new term in ``terms.py`` changes the kernels, not this code.
"""

from __future__ import annotations

import numpy as np
from petsc4py import PETSc

from .. import compat
from ..errors import SceneError
from .cache import loops
from .compiled import _FormData, _refuse, _Store

#: (scale, spread) of the random states at which the sparsity of J is probed: every
#: coefficient value w becomes w (scale + ½ n₁) + spread n₂ (n₁, n₂ standard normal).
#: Spreads from 1 mm to 10 km put every node on both sides of every switch of the terms
#: (slack and taut, in and above a seabed down to kilometres, speeds below and above the
#: friction's velocity scale); the scaled ones keep the current state's order.
PROBES = (
    *((1.0, 10.0**k) for k in range(-3, 5)),
    (0.3, 0.05),
    (2.0, 0.05),
)

_ATTR = "fem_mooring_csr"
"""Name under which a matrix of :meth:`CompiledImplicit.create_matrix` keeps its layout."""


class _Layout:
    """The CSR arrays a matrix shares with PETSc and the scatter positions into them."""

    def __init__(self, size: int, keys: np.ndarray):
        self.size = size
        self.keys = keys  # sorted row * size + column of every stored entry
        rows = keys // size
        self.indptr = np.zeros(size + 1, dtype=PETSc.IntType)
        np.cumsum(np.bincount(rows, minlength=size), out=self.indptr[1:])
        self.indices = (keys % size).astype(PETSc.IntType)
        self.vals = np.zeros(keys.size, dtype=PETSc.ScalarType)
        self.source = None
        self.pos: list[np.ndarray] = []
        #: the parts (A, B) of the last J = A + a B written, for another shift
        self.parts: tuple[np.ndarray, np.ndarray] | None = None

    def locate(self, part_keys: list[np.ndarray], source, needed: np.ndarray) -> None:
        """The CSR index of every element-matrix entry of each part of J, −1 for an entry
        not stored (zero for every state); ``needed``: the keys that must be stored."""
        self.pos = []
        for k in part_keys:
            p = np.minimum(np.searchsorted(self.keys, k), self.keys.size - 1)
            p[self.keys[p] != k] = -1
            self.pos.append(p.astype(np.int64))
        q = np.minimum(np.searchsorted(self.keys, needed), self.keys.size - 1)
        if needed.size and np.any(self.keys[q] != needed):
            raise RuntimeError("the Jacobian's sparsity changed: create the matrix again")
        self.source = source


class CompiledImplicit:
    """F(t, u, u_t) and its Jacobian of a cable system from their FFCx kernels.

    Args:
        system: the :class:`fem_mooring.system.CableSystem` (its implicit forms, shift
            constant and fields).

    Raises:
        SceneError: numba missing, or a form the loops cannot evaluate (naming it and
            ``time.backend = "dolfinx"``).
    """

    name = "compiled"
    writes_csr = True
    """The Jacobian is written into the matrix's own CSR values (no copy)."""

    def __init__(self, system):
        try:
            self.loops = loops()
        except ImportError as exc:  # numba missing
            raise SceneError(
                "time.backend", f"'compiled' needs numba ({exc}); set time.backend = \"dolfinx\""
            ) from None
        self.system = system
        self._source = None
        self._sync()

    def _sync(self) -> None:
        """Read the system's implicit forms (again when they were rebuilt)."""
        s = self.system
        forms = s.implicit_forms()
        if self._source is forms:
            return
        F, J = forms
        try:
            self.store = _Store(s)
            self.fparts = [
                _FormData(c, f, self.store) for c, f in compat.form_parts(F, s.ufl_implicit)
            ]
            self.jparts = [
                _FormData(c, f, self.store) for c, f in compat.form_parts(J, s.ufl_jacobian)
            ]
        except NotImplementedError as exc:
            raise _refuse(f"the implicit forms on this DOLFINx ({exc})") from None
        self.store.allocate()
        vdm, bs = compat.dofmap_array(s.V)
        gdm, gx = compat.geometry_arrays(s.mesh)
        perms = compat.facet_permutations(s.mesh)
        cd = self.fparts[0].custom_data
        self.shared = (self.store.dm, gdm, gx, vdm, np.int64(bs), perms, cd)
        self._rows = [_entity_rows(p, vdm, bs) for p in self.jparts]
        self.n = s.size
        self._u, self._udot = s.u.x.array, s.udot.x.array
        self._source = forms

    def _load(self, x: np.ndarray, xdot: np.ndarray) -> None:
        """The state, its rate and every further coefficient into the gather array W."""
        st, n = self.store, self.n
        st.W[:n] = x
        st.W[n : 2 * n] = xdot
        for off, arr in st.extra:
            st.W[off : off + arr.size] = arr
        self._u[:] = x  # what the end-force code reads (as on the DOLFINx path)
        self._udot[:] = xdot

    def ifunction(self, x: np.ndarray, xdot: np.ndarray, out: np.ndarray) -> None:
        """F(t, u, u_t) into ``out`` (the system's time is already set; no static balance)."""
        self._sync()
        self._load(x, xdot)
        out[:] = 0.0
        W = self.store.W
        for part in self.fparts:
            self.loops.assemble(out, part.fsum, *part.data, part.pack_constants(), W, *self.shared)

    # ------------------------------------------------------------------ Jacobian ------
    def create_matrix(self, size: int | None = None, extra: np.ndarray | None = None) -> PETSc.Mat:
        """An AIJ matrix on CSR arrays this backend writes the Jacobian into.

        Args:
            size: the matrix's size (default the cable system's; larger for a coupled
                system, whose cable block is the leading one).
            extra: (k, 2) (row, column) pairs stored besides the cable block's sparsity.
        """
        self._sync()
        N = self.n if size is None else int(size)
        keys = self._part_keys(N)
        needed = self._stored_keys(N, keys)
        more = [] if extra is None else [_pair_keys(np.asarray(extra), N)]
        lay = _Layout(N, np.unique(np.concatenate([needed, *more])))
        lay.locate(keys, self._source, needed)
        mat = compat.aij_with_arrays(N, lay.indptr, lay.indices, lay.vals)
        mat.setAttr(_ATTR, lay)
        return mat

    def _part_keys(self, N: int) -> list[np.ndarray]:
        """row * N + column of every element-matrix entry, row-major per entity, per part."""
        out = []
        for rows in self._rows:
            ks = [(r[:, :, None] * N + r[:, None, :]).ravel() for r in rows]
            out.append(np.concatenate(ks) if ks else np.zeros(0, dtype=np.int64))
        return out

    def _layout(self, P: PETSc.Mat) -> _Layout:
        lay = P.getAttr(_ATTR)
        if lay is None:
            raise ValueError("the compiled Jacobian needs a matrix of its create_matrix()")
        if lay.source is not self._source:  # the forms were rebuilt
            keys = self._part_keys(lay.size)
            lay.locate(keys, self._source, self._stored_keys(lay.size, keys))
        return lay

    def _stored_keys(self, N: int, keys: list[np.ndarray]) -> np.ndarray:
        """The entries of J's element matrices the matrix stores: those some state makes
        nonzero (``system.jacobian_sparsity = "probed"``, :meth:`_nonzero_keys`) or every
        entry of the entities' dense blocks (``"blocks"``)."""
        if self.system.jacobian_sparsity == "probed":
            return self._nonzero_keys(N, keys)
        return np.unique(np.concatenate(keys)) if keys else np.zeros(0, np.int64)

    def _nonzero_keys(self, N: int, keys: list[np.ndarray]) -> np.ndarray:
        """The entries of J's element matrices (``keys``, :meth:`_part_keys`) that are
        nonzero for some state: J's two parts (shift 0 and 1) over the whole sparsity of
        the integrals' entities, at :data:`PROBES` random perturbations of every
        coefficient and constant the kernels read (the state, its rate, the fields, the
        ends' data, the time; both sides of the slack–taut kink), an entry kept where
        any of them is nonzero (or not finite). The rest — most of the entities' dense
        blocks: each of the 9 fields couples to a few others only — is zero whatever
        the state, and leaving it out of the matrix halves the LU's cost
        (docs/performance.md, "The Jacobian's true sparsity")."""
        full = np.unique(np.concatenate(keys)) if keys else np.zeros(0, np.int64)
        lay = _Layout(N, full)
        lay.locate(keys, self._source, np.zeros(0, np.int64))
        W, rng = self.store.W, np.random.default_rng(20261217)
        saved = W.copy()
        consts = [part.pack_constants().copy() for part in self.jparts]
        shift = [part.slot(self.system.shift) for part in self.jparts]
        nz = np.zeros(full.size, dtype=bool)
        try:
            for scale, spread in PROBES:
                W[:] = saved * (scale + 0.5 * rng.standard_normal(W.size))
                W += spread * rng.standard_normal(W.size)
                for a in (0.0, 1.0):
                    lay.vals[:] = 0.0
                    for part, c, sh, pos, poff in zip(
                        self.jparts, consts, shift, lay.pos, self._offsets(), strict=True
                    ):
                        c = c * (1.0 + 0.5 * rng.standard_normal(c.size))
                        c += rng.standard_normal(c.size)
                        if sh >= 0:
                            c[sh] = a
                        self.loops.assemble_matrix(
                            lay.vals, pos, poff, *part.data, c, W, *self.shared
                        )
                    nz |= lay.vals != 0.0
        finally:
            W[:] = saved
        return full[nz]

    def add_jacobian(self, x: np.ndarray, xdot: np.ndarray, a: float, P: PETSc.Mat) -> None:
        """Add ∂F/∂u + a ∂F/∂u_t into the CSR values of ``P`` (no ``assemble()``)."""
        self._sync()
        lay = self._layout(P)
        self.system.shift.value = a
        self._load(x, xdot)
        W = self.store.W
        for part, pos, poff in zip(self.jparts, lay.pos, self._offsets(), strict=True):
            self.loops.assemble_matrix(
                lay.vals, pos, poff, *part.data, part.pack_constants(), W, *self.shared
            )

    def _offsets(self) -> list[np.ndarray]:
        """Per part, the offset in its positions of each integral's first entry."""
        if getattr(self, "_poff_src", None) is not self._source:
            self._poff = []
            for rows in self._rows:
                sizes = [r.shape[0] * r.shape[1] ** 2 for r in rows]
                self._poff.append(np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64))
            self._poff_src = self._source
        return self._poff

    def ijacobian(self, x: np.ndarray, xdot: np.ndarray, a: float, P: PETSc.Mat) -> None:
        """∂F/∂u + a ∂F/∂u_t into ``P`` (a matrix of :meth:`create_matrix`), assembled;
        its parts kept for :meth:`reshift`."""
        A, B = self.jacobian_parts(x, xdot, P)
        self.combine(P, A, B, a, keep=True)

    # ------------------------------------------------- the two parts of J in the shift ---
    def jacobian_parts(
        self, x: np.ndarray, xdot: np.ndarray, P: PETSc.Mat
    ) -> tuple[np.ndarray, np.ndarray]:
        """The parts A = ∂F/∂u and B = ∂F/∂u_t of J = A + a B, in ``P``'s CSR layout.

        The kernels evaluate J for a given shift; J is affine in a, so A = J(0) and
        B = J(1) − J(0) (B to round-off relative to A). ``P``'s values are left
        undefined; :meth:`combine` writes a J from the parts.
        """
        lay = self._layout(P)
        lay.vals[:] = 0.0
        self.add_jacobian(x, xdot, 0.0, P)
        A = lay.vals.copy()
        lay.vals[:] = 0.0
        self.add_jacobian(x, xdot, 1.0, P)
        return A, lay.vals - A

    @staticmethod
    def combine(P: PETSc.Mat, A: np.ndarray, B: np.ndarray, a: float, keep: bool) -> None:
        """Write J = A + a B into ``P``'s CSR values and assemble it (the LU refactors);
        ``keep``: the parts are kept with the matrix for :meth:`reshift`."""
        lay = P.getAttr(_ATTR)
        np.multiply(B, a, out=lay.vals)
        lay.vals += A
        lay.parts = (A, B) if keep else None
        P.assemble()  # advances the state: the preconditioner refactors

    @staticmethod
    def reshift(a: float, P: PETSc.Mat) -> bool:
        """The last Jacobian written into ``P`` for the shift ``a``, from its kept parts:
        J = A + a B at the state it was built for (False: no parts kept)."""
        lay = P.getAttr(_ATTR)
        if lay is None or lay.parts is None:
            return False
        CompiledImplicit.combine(P, *lay.parts, a, keep=True)
        return True

    @staticmethod
    def forget(P: PETSc.Mat) -> None:
        """Drop the parts kept with ``P`` (its values were written otherwise)."""
        lay = P.getAttr(_ATTR)
        if lay is not None:
            lay.parts = None

    @staticmethod
    def positions(P: PETSc.Mat, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """The CSR index of every entry (rows[i], cols[j]) of ``P`` (stored entries only),
        (rows, cols)."""
        lay = P.getAttr(_ATTR)
        keys = np.asarray(rows, np.int64)[:, None] * lay.size + np.asarray(cols, np.int64)
        pos = np.searchsorted(lay.keys, keys)
        if pos.size and (pos.max() >= lay.keys.size or np.any(lay.keys[pos] != keys)):
            raise RuntimeError("an entry outside the matrix's sparsity")
        return pos


def _entity_rows(part: _FormData, vdm: np.ndarray, bs: int) -> list[np.ndarray]:
    """Per integral of a bilinear form, the global rows of each entity's element matrix,
    (entities, local rows): one cell's dofs, or an interior facet's two cells' in turn."""
    cell_rows = (vdm.astype(np.int64)[:, :, None] * bs + np.arange(bs)).reshape(vdm.shape[0], -1)
    out = []
    for i, t in enumerate(part.itype):
        ents = part.ents[part.eoff[i] : part.eoff[i + 1]]
        if t == 0:
            out.append(cell_rows[ents])
        elif t == 1:
            out.append(cell_rows[ents[0::2]])
        else:
            out.append(np.concatenate([cell_rows[ents[0::4]], cell_rows[ents[2::4]]], axis=1))
    return out


def _pair_keys(pairs: np.ndarray, N: int) -> np.ndarray:
    pairs = pairs.reshape(-1, 2).astype(np.int64)
    return pairs[:, 0] * N + pairs[:, 1]
