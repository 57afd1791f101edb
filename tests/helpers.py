"""Small builders shared by the tests."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"


def run_cmd(scene: str, *args: str) -> list[str]:
    """``python -m fem_mooring run cases/<scene> <args>`` with this interpreter."""
    return [sys.executable, "-m", "fem_mooring", "run", str(CASES / scene), *args]


def cli_env(**extra: str) -> dict[str, str]:
    """The environment of a spawned command: this one (HOME and all: Open MPI 5's MPI_Init
    aborts without HOME) with ``PYTHONPATH`` set to the checkout under test."""
    return {**os.environ, "PYTHONPATH": str(ROOT), **extra}


def scene_paths(d, prefix=()) -> list[tuple]:
    """Every (container, key) address in a nested scene dictionary (for the fuzz tests)."""
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        out.append(prefix + (k,))
        if isinstance(v, dict | list):
            out.extend(scene_paths(v, prefix + (k,)))
    return out


POLYESTER = [5.8238e6, -66.701e6, 1006.6e6, -1294.2e6, 13367e6]


def uniform_system(
    terms: dict, q=(1.01, 0.0, 0.0), v=(0.0, 0.0, 0.0), z=-20.0, fluid=None, degree=1, depth=90.0
):
    """A one-element line with a uniform state (r = (q_x s, 0, z), v, q)."""
    from fem_mooring.laws import make_law
    from fem_mooring.line import EndSpec, LineSpec
    from fem_mooring.system import CableSystem, Environment

    spec = LineSpec(
        "l",
        1.0,
        1,
        make_law("linear", EA=1e6),
        2.0,
        0.1,
        2000.0,
        terms,
        EndSpec("fixed", np.zeros(3)),
        EndSpec("fixed", np.array([1.0, 0, 0])),
    )
    s = CableSystem([spec], degree=degree, env=Environment(depth=depth), fluid=fluid)
    X = s.u.x.array.reshape(-1, 9)
    nodes = s.line_nodes[0].ravel()
    X[nodes, 0] = s.lines[0].s_nodes.ravel() * q[0]
    X[nodes, 2] = z
    X[nodes, 3:6] = v
    X[nodes, 6:9] = q
    return s


def integrate_force(s, term) -> np.ndarray:
    """∫ f ds of a term over the (unit-length) line at the system's current state."""
    import ufl
    from dolfinx import fem

    from fem_mooring import compat

    st = s.state(s.lines[0], s.u, s.udot)
    f = term.force(st)
    dx = ufl.dx(domain=s.mesh, metadata={"quadrature_degree": 4})
    return np.array([fem.assemble_scalar(compat.compile_form(f[i] * dx)) for i in range(3)])
