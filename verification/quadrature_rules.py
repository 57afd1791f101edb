"""Two quadrature rules on one cell tag: per-line integrals of a two-line system.

The system (two lines of different length, element count and mass on one mesh) is the one
of ``tests/unit/test_assembly_lines.py``.  The form Σ_k (∫ γ0 φ on the nodal rule + ∫ φ on
the volume rule) over line k's cells is assembled twice: compiled as one ``fem.form`` (two
rules on each cell tag) and through ``compat.compile_form`` (one form per rule).  Each
prints the per-line sums (Σ ∫ γ0 φ [kg], Σ ∫ φ [m]) beside the exact (γ0 L, L).
See ``docs/theory.md`` §8.

Usage: ``python3 -m verification.quadrature_rules``.
"""

from __future__ import annotations

import numpy as np

G, RHO = 9.81, 1025.0
LINES = [  # name, L [m], N, γ0 [kg/m], ρ_c [kg/m³], C_Mn, end force [N]
    ("a", 30.0, 7, 2.0, 1380.0, 1.0, (0.0, 80.0, 50.0)),
    ("b", 45.0, 5, 5.5, 7850.0, None, (0.0, -30.0, -20.0)),
]
DIAMETER = 0.1


def two_line_system(degree: int = 2):
    """The two lines: fixed at the start, a constant end force, gravity (and added mass on a)."""
    from fem_mooring.laws import make_law
    from fem_mooring.line import EndSpec, LineSpec
    from fem_mooring.system import CableSystem, Environment

    specs = []
    for name, L, N, g0, rho_c, cmn, force in LINES:
        terms = {"gravity": {}}
        if cmn is not None:
            terms["added_mass"] = {"cmn": cmn}
        specs.append(
            LineSpec(
                name,
                L,
                N,
                make_law("linear", EA=1e6),
                g0,
                DIAMETER,
                rho_c,
                terms,
                EndSpec("fixed", np.array([0.0, 0.0, -80.0])),
                EndSpec("force", force=np.array(force)),
            )
        )
    return CableSystem(specs, degree=degree, env=Environment(g=G, rho=RHO, depth=200.0))


def main() -> None:
    import dolfinx
    import ufl
    from dolfinx import fem

    from fem_mooring import compat

    s = two_line_system()
    dx, dxm, _, _ = s._measures()
    phi = ufl.TestFunction(s.V)
    form = sum(
        (ln.props.gamma0 * phi[3] * dxm(ln.index) + phi[4] * dx(ln.index) for ln in s.lines[1:]),
        s.lines[0].props.gamma0 * phi[3] * dxm(0) + phi[4] * dx(0),
    )
    exact = [(ln.spec.gamma0 * ln.spec.length, ln.spec.length) for ln in s.lines]
    print(f"DOLFINx {dolfinx.__version__}, P = {s.degree}, rules {2 * s.degree + 1} and {s.qdeg}")
    print(f"  exact (γ0 L, L) per line:     {exact}")
    for name, c in (
        ("one fem.form", fem.form(form)),
        ("compat.compile_form", compat.compile_form(form)),
    ):
        b = compat.assemble_vector(compat.create_vector(c), c).getArray().reshape(-1, 9)
        got = [
            (round(float(b[n, 3].sum()), 9), round(float(b[n, 4].sum()), 9)) for n in s.line_nodes
        ]
        print(f"  {name + ':':<30}{got}")


if __name__ == "__main__":
    main()
