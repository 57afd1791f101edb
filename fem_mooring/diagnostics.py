"""The per-step reductions over the lines' nodes that the step control and the energy
guard need, in one compiled call each.

The explicit step control (:meth:`CableSystem.stable_dt
<fem_mooring.system.CableSystem.stable_dt>`, :meth:`~fem_mooring.system.CableSystem.
source_eigenvalues`) and the energy balance (:class:`fem_mooring.energy.EnergyBalance`) run
after every step.  Their formulas stay where they are documented; the loops over the nodes
behind them (the largest tangent stiffness, speed and seabed penetration of each line, the
power of the ends and of the static balance) are the kernels of
:mod:`fem_mooring.line_kernels`, compiled by numba when it is installed (machine code in
numba's on-disk cache next to that file, or ``$NUMBA_CACHE_DIR``) and run as the same plain
Python functions otherwise.  See docs/stability.md, "What the guards cost".
"""

from __future__ import annotations

import numpy as np

from . import line_kernels as K
from .ends import Force, Motion
from .laws import Law


def _compile():
    """The loop kernels compiled by numba, or the plain functions when numba is missing."""
    try:
        import numba
        from numba.extending import register_jitable
    except ImportError:  # pragma: no cover - numba is a dependency
        return _PLAIN
    for func in K.KERNELS:
        register_jitable(func)
    jit = numba.njit(cache=True)
    return tuple(jit(f) for f in _PLAIN[:-1]) + (True,)


_PLAIN = (K.line_maxima, K.balance_powers, K.end_powers, K.line_energies, False)


_KERNELS = None


def kernels():
    """(line_maxima, balance_powers, end_powers, line_energies, compiled) of this process,
    built once."""
    global _KERNELS
    if _KERNELS is None:
        _KERNELS = _compile()
    return _KERNELS


class LineDiagnostics:
    """Index arrays of a cable system's lines and the compiled reductions over them.

    Args:
        system: the :class:`fem_mooring.system.CableSystem` (its lines, node layout, ends
            and laws are fixed after it is built).
        plain: run the plain Python kernels (the reference of the tests) even where numba
            is installed.
    """

    def __init__(self, system, plain: bool = False):
        self.system = system
        lines = system.lines
        for line in lines:
            law = line.spec.law
            if type(law).elastic is not Law.elastic or type(law).tangent is not Law.tangent:
                raise TypeError(
                    f"line {line.spec.name!r}: the step control reads the law's polynomial "
                    f"coefficients, and {type(law).__name__} overrides its tension"
                )
        flat = [system.line_nodes[k].ravel() for k in range(len(lines))]
        self.nodes = np.concatenate(flat).astype(np.int64)
        self.start = np.cumsum([0] + [f.size for f in flat]).astype(np.int64)
        nc = max(len(ln.spec.law.coefficients) for ln in lines)
        self.coef = np.zeros((len(lines), nc))
        self.ncoef = np.zeros(len(lines), dtype=np.int64)
        for k, ln in enumerate(lines):
            c = ln.spec.law.coefficients
            self.coef[k, : len(c)] = c
            self.ncoef[k] = len(c)
        self.kref = np.array([ln.spec.law.reference_stiffness for ln in lines])
        self.gamma0 = np.array([ln.spec.gamma0 for ln in lines])
        self.depth = float(system.env_data.depth)
        self._ends(lines)
        self._maxima = np.zeros((len(lines), 3))
        self._power = np.zeros(len(lines))
        self._bal_src, self._Rs = None, None
        env = system.env_data
        self.wg = np.array(
            [
                ln.spec.gamma0 * env.g * (1.0 - env.rho / ln.spec.density)
                if "gravity" in ln.spec.terms
                else 0.0
                for ln in lines
            ]
        )
        self._energies = np.zeros((len(lines), 3))
        (
            self.maxima_kernel,
            self.balance_kernel,
            self.ends_kernel,
            self.energy_kernel,
            self.compiled,
        ) = _PLAIN if plain else kernels()

    def _ends(self, lines) -> None:
        """The end layout of :func:`fem_mooring.line_kernels.end_powers`."""
        ends = [(k, w) for k in range(len(lines)) for w in (0, 1)]
        self.end_list = [(k, w, lines[k].ends[w]) for k, w in ends]
        self.cells = np.array(
            [self.system.line_nodes[k][0 if w == 0 else -1] for k, w in ends], dtype=np.int64
        )
        self.weights = np.array([lines[k].end_weights[w] for k, w in ends])
        self.end_line = np.array([k for k, _ in ends], dtype=np.int64)
        self.normal = np.array([-1.0 if w == 0 else 1.0 for _, w in ends])
        self.kind = np.array(
            [
                K.MOTION if isinstance(e, Motion) else K.FORCE if isinstance(e, Force) else K.FREE
                for _, _, e in self.end_list
            ],
            dtype=np.int64,
        )
        self.vec = np.zeros((len(ends), 3))
        # the ends whose data change: moving motion ends (a fixed one feeds no power) and
        # force ends; the tension damping of every end (recomputed with shock capturing)
        self._motion_ends = [
            (e, end)
            for e, (_, _, end) in enumerate(self.end_list)
            if self.kind[e] == K.MOTION and not getattr(end.motion, "constant", False)
        ]
        self._force_ends = [
            (e, end) for e, (_, _, end) in enumerate(self.end_list) if self.kind[e] == K.FORCE
        ]
        self.xi = np.array([self.system.end_damping(k, w) for k, w, _ in self.end_list])

    def maxima(self, x: np.ndarray | None = None) -> np.ndarray:
        """Per line (rows): the largest tangent stiffness at max(ε, 0) over its nodes [N]
        (0 if none is larger), the largest node speed [m/s] and the largest seabed
        penetration [m] (negative: clear of the bed), at the cable state ``x``."""
        X = self.system.nodal(x)
        self.maxima_kernel(
            X, self.nodes, self.start, self.coef, self.ncoef, self.depth, self._maxima
        )
        return self._maxima

    def energies(self, x: np.ndarray | None = None) -> np.ndarray:
        """Per line (rows): kinetic, strain and gravity energy [J] at the cable state ``x``
        (:func:`fem_mooring.line_kernels.line_energies`)."""
        s = self.system
        self.energy_kernel(
            s.nodal(x), self.nodes, self.start, s.node_weight, self.gamma0,
            s.node_added_mass, self.coef, self.ncoef, self.wg, self._energies,
        )  # fmt: skip
        return self._energies

    def powers(self, x: np.ndarray | None = None) -> np.ndarray:
        """Power [W] fed into every line by its ends and by the static balance at the cable
        state ``x`` (ends' data as set), :func:`fem_mooring.energy.line_end_power` +
        :func:`fem_mooring.energy.balance_power`."""
        s = self.system
        X = s.nodal(x)
        for e, end in self._motion_ends:
            self.vec[e] = end.velocity.value
        for e, end in self._force_ends:
            self.vec[e] = end.force.value
        if s.shock is not None:  # the artificial damping of the end element changes
            for e, (k, w, _) in enumerate(self.end_list):
                self.xi[e] = s.end_damping(k, w)
        out = self._power
        out[:] = 0.0
        Rs = self._balance_rows()
        if Rs is not None:
            self.balance_kernel(X, Rs, self.nodes, self.start, self.coef, self.ncoef, out)
        Xd = s.udot.x.array.reshape(-1, 9)
        self.ends_kernel(
            X, Xd, self.cells, self.weights, self.end_line, self.kind, self.normal, self.vec,
            self.xi, self.coef, self.ncoef, self.kref, self.gamma0, out,
        )  # fmt: skip
        return out

    def _balance_rows(self) -> np.ndarray | None:
        """Σ R_s over the balance's parts as nodal rows (nodes, 9), None without one."""
        bal = getattr(self.system, "balance", None)
        if bal is None:
            return None
        if self._bal_src is not bal:
            self._bal_src, self._Rs = bal, np.ascontiguousarray(sum(bal).reshape(-1, 9))
        return self._Rs


__all__ = ["LineDiagnostics", "kernels"]
