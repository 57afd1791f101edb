"""Every DOLFINx-version-specific call of the project, in one place.

The project runs on DOLFINx 0.5.2 (Debian 12), 0.9.0 (Debian 13) and 0.11.0 (Debian
unstable), with petsc4py 3.18, 3.22 and 3.25 (``docs/theory.md`` §8).  Code elsewhere calls
only the functions here for element creation, mesh creation, mesh tags, forms (one
quadrature rule per integration domain), PETSc vectors and assembly, PETSc option names
and the exceptions of PETSc callbacks.

Known FFCx 0.5 trap: compiling the Jacobian of some 1D facet integrals fails with
``AttributeError: 'LiteralFloat' object has no attribute 'args'`` (raised in
``ffcx.codegeneration.C.cnodes.float_product``).  The facet terms of this code (LLF fluxes
with ``max_value`` wave speeds, their Jacobians for implicit TS types and statics) compile
on FFCx 0.5.0; every Jacobian the code uses is compiled by the test suite, so a form that
triggers the trap shows up as a failing test (see ``docs/theory.md`` §7).
"""

from __future__ import annotations

import contextlib

import dolfinx
import dolfinx.fem.petsc  # noqa: F401  (registers fem.petsc)
import numpy as np
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc

from .jit_cache import compile_jit

VERSION = tuple(int(p) for p in dolfinx.__version__.split(".")[:2])
PETSC_VERSION = tuple(PETSc.Sys.getVersion())
"""(major, minor, subminor) of the PETSc that petsc4py runs on."""
LEGACY = VERSION < (0, 8)
"""True on DOLFINx < 0.8 (the 0.5.x API: VectorFunctionSpace, Function.vector)."""


def dg_vector_space(domain, degree: int, dim: int):
    """Discontinuous Lagrange space of ``dim``-vectors with nodes at Gauss–Legendre points.

    Nodes at the ``degree + 1`` Gauss points make the mass matrix exactly diagonal under the
    ``degree + 1``-point Gauss rule (exact for polynomials of degree ``2 degree + 1``).
    """
    import basix

    variant = basix.LagrangeVariant.gl_warped
    if LEGACY:
        import basix.ufl_wrapper as bw

        scalar = bw.create_element(
            "P", "interval", degree, lagrange_variant=variant, discontinuous=True
        )
        return fem.FunctionSpace(domain, bw.VectorElement(scalar, dim))
    import basix.ufl

    el = basix.ufl.element(
        "P", "interval", degree, lagrange_variant=variant, discontinuous=True, shape=(dim,)
    )
    return fem.functionspace(domain, el)


def dg0_space(domain):
    """Piecewise-constant scalar space (one value per cell)."""
    if LEGACY:
        return fem.FunctionSpace(domain, ("DG", 0))
    return fem.functionspace(domain, ("DG", 0))


def interval_mesh(points: np.ndarray, cells: np.ndarray):
    """A 1D mesh (gdim 1) from vertex coordinates ``points`` (n,) and ``cells`` (m, 2)."""
    x = np.asarray(points, dtype=np.float64).reshape(-1, 1)
    cells = np.asarray(cells, dtype=np.int64)
    if LEGACY:
        coord = ufl.Mesh(ufl.VectorElement("Lagrange", "interval", 1))
        return dmesh.create_mesh(MPI.COMM_SELF, cells, x, coord)
    import basix.ufl

    coord = ufl.Mesh(basix.ufl.element("Lagrange", "interval", 1, shape=(1,)))
    # 0.9: create_mesh(comm, cells, x, e); 0.11: create_mesh(comm, cells, e, x)
    return dmesh.create_mesh(MPI.COMM_SELF, cells=cells, x=x, e=coord)


def facet_tags(domain, entities: np.ndarray, values: np.ndarray):
    """Mesh tags on facets (vertices of a 1D mesh)."""
    order = np.argsort(entities)
    ents = np.asarray(entities, dtype=np.int32)[order]
    vals = np.asarray(values, dtype=np.int32)[order]
    if LEGACY:
        return dmesh.meshtags(domain, 0, ents, vals)
    return dmesh.meshtags(domain, 0, ents, vals)


def cell_tags(domain, entities: np.ndarray, values: np.ndarray):
    """Mesh tags on cells."""
    order = np.argsort(entities)
    return dmesh.meshtags(
        domain,
        1,
        np.asarray(entities, dtype=np.int32)[order],
        np.asarray(values, dtype=np.int32)[order],
    )


def constant(domain, value):
    """A ``fem.Constant`` of PETSc's scalar type."""
    return fem.Constant(
        domain,
        PETSc.ScalarType(value)
        if np.isscalar(value)
        else np.asarray(value, dtype=PETSc.ScalarType),
    )


class FormSum:
    """A form compiled as several forms, each with one quadrature rule (see :func:`compile_form`).

    Assembly adds the parts into one vector or matrix; the first part is the one whose
    integration domains cover those of every other part (its layout and sparsity hold all).
    """

    def __init__(self, parts, ufl_parts=None):
        self.parts = parts
        #: the UFL form of each part (what the compiled backend reads its coefficients from)
        self.ufl_parts = ufl_parts


def _rule(integral) -> str:
    return repr(sorted(integral.metadata().items()))


def _split(form) -> list | None:
    """The parts of a form with several quadrature rules on one domain, in the order
    :func:`compile_form` compiles them (the part covering every domain first); None for
    a form with one rule."""
    groups: dict[str, list] = {}
    for itg in form.integrals():
        groups.setdefault(_rule(itg), []).append(itg)
    if len(groups) <= 1:
        return None
    from ufl.algorithms import expand_derivatives

    parts = []
    for integrals in groups.values():
        part = expand_derivatives(ufl.Form(integrals))
        if part.integrals():  # a derivative may vanish on one rule's integrals
            parts.append(part)
    if len(parts) == 1:
        return parts
    domains = [{(i.integral_type(), i.subdomain_id()) for i in p.integrals()} for p in parts]
    order = sorted(range(len(parts)), key=lambda i: -len(domains[i]))
    if any(not domains[i] <= domains[order[0]] for i in order[1:]):
        raise ValueError(
            "compile_form: no rule's integrals cover the domains of the others; "
            "give every rule its own form"
        )
    return [parts[i] for i in order]


def compile_form(form):
    """Compile a UFL form once (JIT-cached on disk by FFCx), one quadrature rule per domain.

    A form whose integrals carry different quadrature rules (``metadata``) on the same
    integration domain gets more than one kernel per subdomain id, and DOLFINx 0.9.0 hands
    such kernels the wrong cells (one line's integrals counted twice, another's dropped, no
    error; ``python3 -m verification.quadrature_rules`` shows it).
    So a form with several rules is compiled as one form per rule (a :class:`FormSum`) and
    assembled part by part: every kernel of every compiled form has a subdomain id of its
    own on every DOLFINx version.  A form with one rule compiles to a plain ``fem.Form``.
    Every compilation goes through :func:`fem_mooring.jit_cache.compile_jit` (an
    interrupted compilation does not leave FFCx's cache locked).
    """
    parts = _split(form)
    if parts is None:
        return compile_jit(fem.form, form)
    if len(parts) == 1:
        return compile_jit(fem.form, parts[0])
    return FormSum([compile_jit(fem.form, p) for p in parts], parts)


def form_parts(compiled, ufl_form) -> list[tuple]:
    """(compiled form, its UFL form) of every part of a form :func:`compile_form` compiled
    from ``ufl_form``: one pair for a plain form, one per quadrature rule for a
    :class:`FormSum` (the UFL part gives the coefficient order of its kernels)."""
    if isinstance(compiled, FormSum) and compiled.ufl_parts is not None:
        return list(zip(compiled.parts, compiled.ufl_parts, strict=True))
    if len({_rule(i) for i in ufl_form.integrals()}) <= 1:
        return [(compiled, ufl_form)]
    split = _split(ufl_form)  # several rules, one of them left: the expanded part
    if isinstance(compiled, FormSum) or len(split) != 1:
        raise ValueError("form_parts: the compiled form was not compiled from this UFL form")
    return [(compiled, split[0])]


def _parts(form) -> list:
    return form.parts if isinstance(form, FormSum) else [form]


def petsc_vector(f) -> PETSc.Vec:
    """The PETSc vector that shares memory with a ``fem.Function``."""
    return f.vector if LEGACY else f.x.petsc_vec


def create_vector(form) -> PETSc.Vec:
    """A PETSc vector laid out for the test space of a compiled linear form."""
    form = _parts(form)[0]
    if VERSION >= (0, 11):  # 0.11 lays a vector out by its function space, not a form
        return fem.petsc.create_vector(form.function_spaces[0])
    return fem.petsc.create_vector(form)


def assemble_vector(b: PETSc.Vec, form) -> PETSc.Vec:
    """Assemble ``form`` into ``b``, overwriting it (DOLFINx *adds* into its vector)."""
    with b.localForm() as loc:
        loc.set(0.0)
    for part in _parts(form):
        fem.petsc.assemble_vector(b, part)
    return b


def aij_with_arrays(n: int, indptr: np.ndarray, indices: np.ndarray, vals: np.ndarray) -> PETSc.Mat:
    """An n × n sequential AIJ matrix on the caller's CSR arrays (no copy: PETSc reads and
    writes ``vals`` itself).  ``indptr`` and ``indices`` must be of ``PETSc.IntType``,
    ``vals`` of ``PETSc.ScalarType``, all C-contiguous, and the caller keeps them alive
    for the matrix's life.  Values written into ``vals`` directly reach PETSc only after
    ``assemble()``: it advances the matrix's state, without which a preconditioner keeps
    its old factors (petsc4py 3.18 and 3.22 have the same call)."""
    for a, dt in ((indptr, PETSc.IntType), (indices, PETSc.IntType), (vals, PETSc.ScalarType)):
        if a.dtype != np.dtype(dt) or not a.flags.c_contiguous:
            raise TypeError(f"aij_with_arrays: arrays of {np.dtype(dt)}, C-contiguous")
    A = PETSc.Mat().createAIJWithArrays((n, n), (indptr, indices, vals), comm=PETSc.COMM_SELF)
    A.assemble()
    return A


def create_matrix(form) -> PETSc.Mat:
    """A PETSc matrix with the sparsity of a compiled bilinear form."""
    return fem.petsc.create_matrix(_parts(form)[0])


def assemble_matrix(A: PETSc.Mat, form) -> PETSc.Mat:
    """Assemble ``form`` into ``A`` (zeroed first)."""
    A.zeroEntries()
    for part in _parts(form):
        fem.petsc.assemble_matrix(A, part)
    A.assemble()
    return A


def dof_coordinates(V) -> np.ndarray:
    """Coordinates (first component) of the nodes of a blocked space, one per block."""
    return V.tabulate_dof_coordinates()[:, 0].copy()


def cell_dofs(V, cell: int) -> np.ndarray:
    """Block (node) indices of one cell."""
    return np.asarray(V.dofmap.cell_dofs(cell))


def cell_vertex_coordinates(domain, cell: int) -> np.ndarray:
    """Coordinates (first component) of the two vertices of an interval cell."""
    if LEGACY:
        gdofs = domain.geometry.dofmap.links(cell)
    elif VERSION >= (0, 11):  # one geometry dofmap per cell type; ``dofmap`` is deprecated
        gdofs = domain.geometry.dofmaps[0][cell]
    else:
        gdofs = domain.geometry.dofmap[cell]
    return domain.geometry.x[gdofs, 0].copy()


def num_cells(domain) -> int:
    """Number of local cells."""
    return domain.topology.index_map(1).size_local


def original_cell_index(domain) -> np.ndarray:
    """For each local cell, its index in the cell array given at mesh creation."""
    return np.asarray(domain.topology.original_cell_index)


def facet_normal(domain):
    """The outward unit normal of a 1D mesh, as a UFL expression of length 1."""
    return ufl.FacetNormal(domain)


def interpolate_expression(f, expr) -> None:
    """Interpolate a UFL expression into the function ``f`` at its element's nodes."""
    pts = f.function_space.element.interpolation_points
    pts = pts() if callable(pts) else pts
    f.interpolate(compile_jit(fem.Expression, expr, pts))


# ------------------------------------------------------- compiled-backend gather maps
COMPILED_VERSIONS = ((0, 9), (0, 11))
"""DOLFINx versions after 0.5 whose form data :func:`form_layout` reads (0.10 is not checked)."""


def form_layout(compiled, ufl_form) -> dict:
    """What the compiled backend needs of a compiled linear form (DOLFINx 0.5, 0.9, 0.11).

    Returns a dict with ``integrals``: (type, kernel address, flat entity list) per
    integral, type 0 cell, 1 exterior facet, 2 interior facet, the entities as DOLFINx
    gives them to its own assembler; ``ids``: the subdomain id of each integral;
    ``coefficients``: the ``fem.Function`` objects in the kernels' order; ``constants``:
    the ``fem.Constant`` objects in packing order; ``facet_permutations``: whether a
    kernel needs them; ``vertex_integrals``: how many vertex integrals the form has;
    ``custom_data``: whether a kernel takes a seventh argument (``void* custom_data``,
    FFCx 0.10 on; passed as a null pointer, as DOLFINx does).

    Raises:
        NotImplementedError: on a DOLFINx this layout is not written for (the message
            names the version), or a form with two kernels on one subdomain id.
    """
    if LEGACY:
        uf = compiled.ufcx_form
        integrals, ids, perms, vertex = _integrals_05(compiled)
        positions = uf.original_coefficient_position
    elif VERSION in COMPILED_VERSIONS:
        uf = _ufcx_form(compiled)
        integrals, ids, perms, vertex = _integrals_ufcx(compiled, uf)
        positions = uf.original_coefficient_positions
    else:
        raise NotImplementedError(
            f"the compiled backend reads the form data of DOLFINx 0.5, 0.9 and 0.11; "
            f"this is DOLFINx {dolfinx.__version__}"
        )
    original = ufl_form.coefficients()
    return {
        "integrals": integrals,
        "ids": ids,
        "coefficients": [original[positions[i]] for i in range(uf.num_coefficients)],
        "constants": list(ufl_form.constants()),
        "facet_permutations": perms,
        "vertex_integrals": vertex,
        "custom_data": VERSION >= (0, 11),
    }


def _kernel_address(integral) -> int:
    import cffi

    return int(cffi.FFI().cast("intptr_t", integral.tabulate_tensor_float64))


def _integrals_05(compiled) -> tuple[list, list, bool, int]:
    """(integrals, ids, facet permutations needed, vertex integrals) on DOLFINx 0.5: the
    ``fem.Form`` is the C++ form; ``ufcx_form.integrals(type)`` and ``integral_ids(type)``
    per type, entities from ``domains(type, id)``."""
    uf = compiled.ufcx_form
    types = {
        0: dolfinx.cpp.fem.IntegralType.cell,
        1: dolfinx.cpp.fem.IntegralType.exterior_facet,
        2: dolfinx.cpp.fem.IntegralType.interior_facet,
    }
    integrals, ids, perms = [], [], False
    for t, itype in types.items():
        for i in range(uf.num_integrals(t)):
            integ = uf.integrals(t)[i]
            perms = perms or bool(integ.needs_facet_permutations)
            ents = np.asarray(compiled.domains(itype, uf.integral_ids(t)[i]), dtype=np.int32)
            integrals.append((t, _kernel_address(integ), ents.ravel().copy()))
            ids.append(int(uf.integral_ids(t)[i]))
    vertex = uf.num_integrals(3) if hasattr(uf, "num_integrals") else 0
    return integrals, ids, perms, vertex


def _ufcx_form(compiled):
    """The UFCx form of a compiled form (0.11 holds one per cell type: the mesh has one)."""
    uf = compiled.ufcx_form
    return uf[0] if isinstance(uf, list | tuple) else uf


def _integrals_ufcx(compiled, uf) -> tuple[list, list, bool, int]:
    """(integrals, ids, facet permutations needed, vertex integrals) on DOLFINx 0.9 and 0.11.

    The UFCx form lists every kernel in ``form_integrals``, type after type (cell, exterior
    facet, interior facet; 0.11 adds vertex and ridge), each type's from
    ``form_integral_offsets[t]`` on, sorted by subdomain id (``form_integral_ids``).  The
    C++ form (``compiled._cpp_object``) gives the entities: ``domains(type, id)`` on 0.9,
    ``domains(type, i)`` with i the kernel's index within its type on 0.11.
    """
    it = fem.IntegralType
    types = (it.cell, it.exterior_facet, it.interior_facet)
    off = uf.form_integral_offsets
    cpp = compiled._cpp_object
    integrals, ids, perms = [], [], False
    for t, itype in enumerate(types):
        type_ids = [int(uf.form_integral_ids[k]) for k in range(off[t], off[t + 1])]
        if len(set(type_ids)) < len(type_ids):
            raise NotImplementedError(f"two kernels on one subdomain id ({type_ids})")
        for i, sid in enumerate(type_ids):
            integ = uf.form_integrals[off[t] + i]
            perms = perms or bool(integ.needs_facet_permutations)
            try:
                ents = cpp.domains(itype, i if VERSION >= (0, 11) else sid)
            except RuntimeError:  # a subdomain id no entity carries: nothing to integrate
                ents = np.zeros(0, dtype=np.int32)
            ents = np.asarray(ents, dtype=np.int32).ravel().copy()
            integrals.append((t, _kernel_address(integ), ents))
            ids.append(sid)
    vertex = int(off[4] - off[3]) if VERSION >= (0, 11) else 0
    return integrals, ids, perms, vertex


def facet_permutations(domain) -> np.ndarray:
    """DOLFINx's facet permutation codes, one per (cell, local facet), flat (uint8)."""
    domain.topology.create_entity_permutations()
    return np.asarray(domain.topology.get_facet_permutations(), dtype=np.uint8).ravel().copy()


def dofmap_array(V) -> tuple[np.ndarray, int]:
    """Cell dofmap of a space as a (cells, nodes per cell) int32 array, and its block size."""
    dm = V.dofmap
    nd = dm.dof_layout.num_dofs
    lst = dm.list.array if LEGACY else dm.list  # an AdjacencyList on 0.5, an array after
    return np.asarray(lst, dtype=np.int32).reshape(-1, nd).copy(), dm.index_map_bs


def needs_dof_transformations(V) -> bool:
    """Whether the element of V needs dof transformations (none for DG on intervals)."""
    return bool(V.element.needs_dof_transformations)


def geometry_arrays(domain) -> tuple[np.ndarray, np.ndarray]:
    """Geometry dofmap (cells, dofs per cell) and coordinates (points, 3) of a mesh."""
    g = domain.geometry
    if LEGACY:
        gdm = np.asarray(g.dofmap.array, dtype=np.int32).reshape(num_cells(domain), -1)
    elif VERSION >= (0, 11):  # one geometry dofmap per cell type; ``dofmap`` is deprecated
        gdm = np.asarray(g.dofmaps[0], dtype=np.int32)
    else:
        gdm = np.asarray(g.dofmap, dtype=np.int32)
    return gdm.copy(), np.asarray(g.x, dtype=np.float64)


def callback_exception(exc: BaseException) -> BaseException | None:
    """The Python exception raised inside a PETSc callback that the solve's ``exc`` carries.

    petsc4py 3.18 lets an exception raised in a TS/SNES callback (a guard's
    ``NumericalFailure``, ``KeyboardInterrupt`` from SIGINT/SIGTERM) pass through
    ``solve`` unchanged; petsc4py 3.22 raises ``PETSc.Error`` with the original as
    ``__cause__``.  None if ``exc`` is a PETSc error of PETSc's own.
    """
    seen = set()
    while isinstance(exc, PETSc.Error) and id(exc) not in seen:
        seen.add(id(exc))
        exc = exc.__cause__
    return exc


@contextlib.contextmanager
def petsc_callbacks():
    """Around a PETSc ``solve``: an exception raised in a callback leaves as itself."""
    try:
        yield
    except PETSc.Error as exc:
        orig = callback_exception(exc)
        if orig is None:
            raise
        raise orig from None


RENAMED_OPTIONS = {"ts_ssp_nstages": "ts_ssp_num_stages", "ts_dt": "ts_time_step"}
"""PETSc options the project names as PETSc 3.18–3.22 do, with their newer names (PETSc
3.25 ignores ``-ts_ssp_nstages``: SSP would run its default 9 stages instead of 4)."""


def options_renamed() -> bool:
    """Whether this PETSc reads the options of :data:`RENAMED_OPTIONS` by their new names."""
    return PETSC_VERSION[:2] > (3, 22)


def alias_petsc_options(opts: PETSc.Options, inserted: list) -> None:
    """After 3.22, set each renamed option in ``opts`` under its new name as well.

    The old name stays set, so a PETSc that still reads it sees the same value; each new
    name set here is appended to ``inserted`` (deleted by the caller after set-up).  PETSc's
    deprecation notice for the old name is silenced (a process-wide flag, set once): the
    project's bookkeeping (:func:`user_option_name`, ``petsc_options.used``) speaks of the
    name the user wrote, and the project's documentation uses it.
    """
    if not options_renamed():
        return
    aliased = False
    every = PETSc.Options().getAll()  # hasName and getString would mark the old name read
    pre = opts.prefix or ""
    for old, new in RENAMED_OPTIONS.items():
        if pre + old in every and pre + new not in every:
            opts.setValue(new, every[pre + old])
            inserted.append(new)
            aliased = True
    quiet = "options_suppress_deprecated_warnings"
    if aliased and quiet not in every:
        PETSc.Options().setValue(quiet, "true")
        PETSc.Options().getBool(quiet)  # read: not an unused option at PETSc's exit


def user_option_name(key: str, inserted) -> str:
    """The option name the user wrote for ``key``: the old name of a renamed option that
    :func:`alias_petsc_options` set (listed in ``inserted``) under its new name."""
    for old, new in RENAMED_OPTIONS.items():
        if key == new and new in inserted:
            return old
    return key
