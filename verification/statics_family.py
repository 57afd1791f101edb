"""The catenary families of the static solver's tests, and their table.

Two families of one line between fixed ends, P = 3 (``tests/verification/test_catenary.py``,
``docs/theory.md`` §6.2):

* suspended: rope γ0 = 90 kg/m, d = 0.3 m, EA = 3e8 N, from (0, 0, −90) to (150, 0, −20) m,
  no seabed, L/chord 1.0 … 2.0;
* grounded: chain γ0 = 126 kg/m, d = 0.144 m, EA = 1e8 N, from an anchor on its resting
  level on the seabed (depth 90 m, the penalty contact's static penetration w/(k_b d)
  below it) to (100, 0, 0) m, L/chord 1.0 … 1.38 (a tensioned grounded equilibrium needs
  L/chord < 1.41).

``python -m verification.statics_family`` prints, per family and mesh, the Newton
iterations of all stages (stiffness and pseudo-transient continuation steps in brackets)
and the error of the end tensions' horizontal and vertical parts (from the static flux)
against the closed-form elastic catenary, relative to the largest end tension.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from fem_mooring.laws import make_law
from fem_mooring.line import EndSpec, LineSpec
from fem_mooring.statics import StaticSolver, catenary_of, static_end_tension
from fem_mooring.system import CableSystem, Environment

ROPE = {"gamma0": 90.0, "diameter": 0.3, "ea": 3e8}
CHAIN = {"gamma0": 126.0, "diameter": 0.144, "ea": 1e8}
KB = 3e6  # seabed stiffness k_b [Pa/m] (the default)
DEPTH = 90.0


def weight(m) -> float:
    """Submerged weight w [N/m] of a material whose volume is π d²/4 per metre."""
    return 9.81 * (m["gamma0"] - 1025.0 * math.pi * m["diameter"] ** 2 / 4.0)


def ends(grounded: bool):
    """(A, B) [m] of a family."""
    if grounded:
        sink = weight(CHAIN) / (KB * CHAIN["diameter"])
        return np.array([0.0, 0.0, -DEPTH - sink]), np.array([100.0, 0.0, 0.0])
    return np.array([0.0, 0.0, -90.0]), np.array([150.0, 0.0, -20.0])


def static_line(ratio: float, elements: int, grounded: bool, degree: int = 3):
    """Solve the statics of one member of a family: (system, solver, state, catenary)."""
    m = CHAIN if grounded else ROPE
    A, B = ends(grounded)
    terms = {"gravity": {}}
    if grounded:
        terms["seabed"] = {"stiffness": KB, "damping": 3e5, "friction": 0.0, "velocity_scale": 0.01}
    d, g0 = m["diameter"], m["gamma0"]
    spec = LineSpec(
        "line",
        ratio * float(np.linalg.norm(B - A)),
        elements,
        make_law("linear", EA=m["ea"]),
        g0,
        d,
        g0 / (math.pi * d**2 / 4.0),
        terms,
        EndSpec("fixed", A),
        EndSpec("fixed", B),
    )
    env = Environment(g=9.81, rho=1025.0, depth=DEPTH if grounded else 200.0)
    system = CableSystem([spec], degree=degree, env=env)
    solver = StaticSolver(system)
    x = solver.solve()
    return system, solver, x, catenary_of(system, system.lines[0])


def tension_error(system, x, placed) -> float:
    """Largest error of (H, V) at both ends over the largest end tension [-]."""
    L = system.lines[0].spec.length
    ref = placed.tension_vector(np.array([0.0, L]))
    err = [np.abs(static_end_tension(system, 0, w, x) - ref[w])[[0, 2]].max() for w in (0, 1)]
    return max(err) / float(np.linalg.norm(ref, axis=1).max())


FAMILIES = {
    "suspended": (False, (1.0, 1.25, 1.5, 1.75, 2.0)),
    "grounded": (True, (1.0, 1.1, 1.2, 1.3, 1.33, 1.35, 1.38)),
}


def table(name: str, meshes=(12, 24, 48)) -> list[str]:
    """Markdown rows of one family: iterations (steps) and error per mesh and L/chord."""
    grounded, ratios = FAMILIES[name]
    rows = [
        f"| {name} | N | " + " | ".join(f"{r:g}" for r in ratios) + " |",
        "|---|---|" + "---|" * len(ratios),
    ]
    for n in meshes:
        its, errs = [], []
        for ratio in ratios:
            system, solver, x, placed = static_line(ratio, n, grounded)
            steps = [solver.stiffness_steps, solver.continuation_steps]
            note = f" ({', '.join(map(str, steps))})" if any(steps) else ""
            its.append(f"{solver.iterations}{note}")
            errs.append(f"{tension_error(system, x, placed):.1e}")
        rows.append(f"| iterations | {n} | " + " | ".join(its) + " |")
        rows.append(f"| error | {n} | " + " | ".join(errs) + " |")
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the tables of the families (``--family`` one of them)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--family", choices=sorted(FAMILIES), action="append")
    ap.add_argument("--meshes", default="12,24,48", help="element counts, e.g. 12,24")
    args = ap.parse_args(argv)
    meshes = tuple(int(m) for m in args.meshes.split(","))
    for name in args.family or list(FAMILIES):
        print("\n".join(table(name, meshes)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
