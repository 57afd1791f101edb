"""Every DOLFINx-version-specific call of the project, in one place.

The project runs on DOLFINx 0.5.2 (Debian 12) and on 0.9/0.10 (Debian 13).  Code
elsewhere calls only the functions here for element creation, mesh creation, mesh
tags, forms, PETSc vectors and assembly.

Known FFCx 0.5 trap: compiling the Jacobian of some 1D facet integrals fails with
``AttributeError: 'LiteralFloat' object has no attribute 'args'`` (raised in
``ffcx.codegeneration.C.cnodes.float_product``).  The facet terms of this code (LLF fluxes
with ``max_value`` wave speeds, their Jacobians for implicit TS types and statics) compile
on FFCx 0.5.0; every Jacobian the code uses is compiled by the test suite, so a form that
triggers the trap shows up as a failing test (see ``docs/theory.md`` §7).
"""

from __future__ import annotations

import dolfinx
import dolfinx.fem.petsc  # noqa: F401  (registers fem.petsc)
import numpy as np
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc

VERSION = tuple(int(p) for p in dolfinx.__version__.split(".")[:2])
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
    return dmesh.create_mesh(MPI.COMM_SELF, cells, x, coord)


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


def compile_form(form):
    """Compile a UFL form once (JIT-cached on disk by FFCx)."""
    return fem.form(form)


def petsc_vector(f) -> PETSc.Vec:
    """The PETSc vector that shares memory with a ``fem.Function``."""
    return f.vector if LEGACY else f.x.petsc_vec


def create_vector(form) -> PETSc.Vec:
    """A PETSc vector laid out for the test space of a compiled linear form."""
    return fem.petsc.create_vector(form)


def assemble_vector(b: PETSc.Vec, form) -> PETSc.Vec:
    """Assemble ``form`` into ``b``, overwriting it (DOLFINx *adds* into its vector)."""
    with b.localForm() as loc:
        loc.set(0.0)
    fem.petsc.assemble_vector(b, form)
    return b


def create_matrix(form) -> PETSc.Mat:
    """A PETSc matrix with the sparsity of a compiled bilinear form."""
    return fem.petsc.create_matrix(form)


def assemble_matrix(A: PETSc.Mat, form) -> PETSc.Mat:
    """Assemble ``form`` into ``A`` (zeroed first)."""
    A.zeroEntries()
    fem.petsc.assemble_matrix(A, form)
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
    f.interpolate(fem.Expression(expr, pts))


# ------------------------------------------------------- compiled-backend gather maps
def form_layout(compiled, ufl_form) -> dict:
    """What the compiled backend needs of a compiled linear form (DOLFINx 0.5).

    Returns a dict with ``integrals``: (type, kernel address, flat entity list) per
    integral, type 0 cell, 1 exterior facet, 2 interior facet, the entities as DOLFINx
    gives them to its own assembler; ``ids``: the subdomain id of each integral;
    ``coefficients``: the ``fem.Function`` objects in the kernels' order; ``constants``:
    the ``fem.Constant`` objects in packing order; ``facet_permutations``: whether a
    kernel needs them.

    Raises:
        NotImplementedError: on a DOLFINx this layout is not written for (the message
            names the version).
    """
    if not LEGACY:
        raise NotImplementedError(
            f"the compiled backend reads DOLFINx 0.5 form data; this is DOLFINx "
            f"{dolfinx.__version__}"
        )
    import cffi

    ffi = cffi.FFI()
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
            addr = int(ffi.cast("intptr_t", integ.tabulate_tensor_float64))
            integrals.append((t, addr, ents.ravel().copy()))
            ids.append(int(uf.integral_ids(t)[i]))
    original = ufl_form.coefficients()
    coefficients = [
        original[uf.original_coefficient_position[i]] for i in range(uf.num_coefficients)
    ]
    vertex = uf.num_integrals(3) if hasattr(uf, "num_integrals") else 0
    return {
        "integrals": integrals,
        "ids": ids,
        "coefficients": coefficients,
        "constants": list(ufl_form.constants()),
        "facet_permutations": perms,
        "vertex_integrals": vertex,
    }


def facet_permutations(domain) -> np.ndarray:
    """DOLFINx's facet permutation codes, one per (cell, local facet), flat (uint8)."""
    domain.topology.create_entity_permutations()
    return np.asarray(domain.topology.get_facet_permutations(), dtype=np.uint8).ravel().copy()


def dofmap_array(V) -> tuple[np.ndarray, int]:
    """Cell dofmap of a space as a (cells, nodes per cell) int32 array, and its block size."""
    dm = V.dofmap
    nd = dm.dof_layout.num_dofs
    return np.asarray(dm.list.array, dtype=np.int32).reshape(-1, nd).copy(), dm.index_map_bs


def needs_dof_transformations(V) -> bool:
    """Whether the element of V needs dof transformations (none for DG on intervals)."""
    return bool(V.element.needs_dof_transformations)


def geometry_arrays(domain) -> tuple[np.ndarray, np.ndarray]:
    """Geometry dofmap (cells, dofs per cell) and coordinates (points, 3) of a mesh."""
    g = domain.geometry
    if LEGACY:
        gdm = np.asarray(g.dofmap.array, dtype=np.int32).reshape(num_cells(domain), -1)
    else:
        gdm = np.asarray(g.dofmap, dtype=np.int32)
    return gdm.copy(), np.asarray(g.x, dtype=np.float64)
