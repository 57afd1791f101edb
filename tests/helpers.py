"""Small builders shared by the tests."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fem_mooring.laws import ConstitutiveLaw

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


@dataclass(frozen=True)
class Bilinear(ConstitutiveLaw):
    """A user law with a kink: T = EA1 ε up to the knee ε_k, EA1 ε_k + EA2 (ε − ε_k)
    beyond [N]; its strain energy in closed form."""

    ea1: float
    ea2: float
    knee: float
    damping: float = 0.0
    name: str = "bilinear"

    def stress(self, ns, eps):
        below = ns.lt(eps, self.knee)
        return ns.select(below, self.ea1 * eps, self.ea1 * self.knee + self.ea2 * (eps - self.knee))

    def stiffness(self, ns, eps):
        return ns.select(ns.lt(eps, self.knee), self.ea1, self.ea2)

    def strain_energy(self, eps):
        e = np.asarray(eps, dtype=float)
        k, u = self.knee, np.maximum(e - self.knee, 0.0)
        low = 0.5 * self.ea1 * np.minimum(e, k) ** 2
        return low + np.where(e > k, self.ea1 * k * u + 0.5 * self.ea2 * u * u, 0.0)


@dataclass(frozen=True)
class Exponential(ConstitutiveLaw):
    """A smooth stiffening user law T = EA ε0 (exp(ε/ε0) − 1) [N] (default strain
    energy: the Gauss quadrature of the interface)."""

    ea: float
    eps0: float
    damping: float = 0.0
    name: str = "exponential"

    def stress(self, ns, eps):
        return self.ea * self.eps0 * (ns.exp(eps / self.eps0) - 1.0)

    def stiffness(self, ns, eps):
        return self.ea * ns.exp(eps / self.eps0)


@dataclass(frozen=True)
class HornerLaw(ConstitutiveLaw):
    """The polynomial Σ C_i ε^i written as a user law: the generic path of the built-in
    law, to compare with its compiled fast path."""

    c: tuple[float, ...]
    damping: float = 0.0
    name: str = "horner"

    def stress(self, ns, eps):
        acc = 0.0 * eps
        for c in reversed(self.c):
            acc = (acc + c) * eps
        return acc

    def stiffness(self, ns, eps):
        acc = 0.0 * eps
        for i in range(len(self.c), 0, -1):
            acc = acc * eps + i * self.c[i - 1]
        return acc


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


def cfd_like_loads(tmp_path: Path, model: str, c, start: float = 10.0):
    """A pitching, surging D0 run written as ``tmp_path/results.h5`` and the loads of the
    Morison ``model`` with coefficients ``c`` = (C_M1, C_M2, C_D1, C_D2) on it, as
    OpenFOAM's forces object writes them: inertial, the moment about the body's position
    at ``start`` (the mesh origin), time from ``start``. Returns the loads."""
    import h5py

    from buoy.geometry import D0
    from buoy.identify import InverseModel
    from buoy.quaternion import rotation_matrix
    from buoy.records import BuoyDescription
    from buoy.signal import differentiate
    from fem_mooring.cfd import results

    buoy = BuoyDescription.from_cylinder(D0)
    t = np.arange(0.0, 30.0 + 1e-9, 0.02)
    w = 2 * np.pi / 5.0
    states = np.zeros((len(t), 13))
    states[:, 0] = 20 + 1.4 * np.sin(w * t)
    states[:, 2] = -33 + 0.5 * np.sin(w * t + 0.4)
    theta = 0.2 + 0.4 * np.sin(w * t + 1.0)
    states[:, 3], states[:, 5] = np.cos(theta / 2), np.sin(theta / 2)  # pitch about j
    states[:, 7] = 1.4 * w * np.cos(w * t)
    states[:, 9] = 0.5 * w * np.cos(w * t + 0.4)
    states[:, 11] = 0.4 * w * np.cos(w * t + 1.0)
    with h5py.File(tmp_path / "results.h5", "w") as f:
        f["time"] = t
        g = f.create_group("bodies/buoy")
        g["state"] = states
        for k, v in buoy.as_attrs().items():
            g.attrs[k] = v
    inv = InverseModel(buoy, model, "kirchhoff", dofs=range(6))
    acc = differentiate(t, states[:, 7:13], "savgol")
    origin = states[np.argmin(np.abs(t - start)), :3]
    force, moment = np.zeros((len(t), 3)), np.zeros((len(t), 3))
    for n in range(len(t)):
        a6, d3 = inv.hydro_columns(states[n], acc[n])
        load = a6 @ np.asarray(c, float) + d3
        rt = rotation_matrix(states[n, 3:7]).T
        force[n] = rt @ load[:3]
        moment[n] = rt @ load[3:] + np.cross(states[n, :3] - origin, force[n])
    keep = t >= start
    return results.Loads(t[keep] - start, force[keep], moment[keep], force[keep], 0 * force[keep])
