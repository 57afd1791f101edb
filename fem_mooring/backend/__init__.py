"""How the system's forms are evaluated: assembly strategies behind one interface.

:mod:`fem_mooring.system` says *what* is assembled (the UFL forms of ``terms.py``); a
backend says *how*.  Each backend has ``rhs(x, out)``: the explicit right-hand side
u_t = M(u)⁻¹ R(u) of the cable system into ``out``, with the time already set.

* ``dolfinx`` (:mod:`.dolfinx_assembly`): DOLFINx's assembler (``fem.petsc``).
* ``compiled`` (:mod:`.compiled`): the same FFCx kernels in numba loops with the mass
  inverse, one call per right-hand side; the loops are cached on disk (:mod:`.cache`).

The implicit residual and Jacobian use DOLFINx's assembler on both backends.
"""

from __future__ import annotations

BACKENDS = ("dolfinx", "compiled")
DEFAULT = "dolfinx"
"""The backend of a scene that does not set ``time.backend``."""


def resolve(name: str | None) -> str:
    """A scene's backend: ``name``, or :data:`DEFAULT` when unset."""
    return DEFAULT if name is None else name


def make_rhs(name: str, system):
    """The explicit right-hand side of ``system`` on backend ``name``."""
    if name == "compiled":
        from .compiled import CompiledRHS

        return CompiledRHS(system)
    if name == "dolfinx":
        from .dolfinx_assembly import DolfinxRHS

        return DolfinxRHS(system)
    raise ValueError(f"backend {name!r}; allowed: {', '.join(BACKENDS)}")
