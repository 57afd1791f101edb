"""The per-step reductions over the lines' nodes that the guards need, fused into few
compiled calls.

The explicit step control (:meth:`CableSystem.stable_dt
<fem_mooring.system.CableSystem.stable_dt>`, :meth:`~fem_mooring.system.CableSystem.
source_eigenvalues`) runs before every step, the energy balance
(:class:`fem_mooring.energy.EnergyBalance`) after every step.  Their formulas stay where
they are documented; the loops over the nodes behind them (the largest tangent
stiffness, speed and seabed penetration of each line and the step limits they give, the
power of the ends and of the static balance, the end work, the energies) are the kernels
of :mod:`fem_mooring.line_kernels`, compiled by numba when it is installed (machine code
in numba's on-disk cache next to that file, or ``$NUMBA_CACHE_DIR``) and run as the same
plain Python functions otherwise.  After a step, one call
(:meth:`LineDiagnostics.advance_work`) gives the powers, the end work and the next
step's limits.  See docs/stability.md, "What the guards cost".
"""

from __future__ import annotations

import numpy as np

from . import line_kernels as K
from .ends import Force, Motion

#: The kernels a :class:`LineDiagnostics` calls, by name.
_CALLED = (
    "line_maxima",
    "balance_powers",
    "end_powers",
    "line_energies",
    "line_powers",
    "step_limits",
    "limits",
    "all_finite",
    "trapezoid",
    "worst_front",
    "energy_check",
    "post_step",
    "end_tensions",
    "end_forces",
    "end_force_sensitivity",
)


class Kernels:
    """The kernels of :data:`_CALLED` as attributes, compiled or plain (``compiled``)."""

    def __init__(self, funcs: dict, compiled: bool):
        self.__dict__.update(funcs)
        self.compiled = compiled


def _compile() -> Kernels:
    """The loop kernels compiled by numba, or the plain functions when numba is missing."""
    try:
        import numba
        from numba.extending import register_jitable
    except ImportError:  # pragma: no cover - numba is a dependency
        return _PLAIN
    for func in K.KERNELS:
        register_jitable(func)
    jit = numba.njit(cache=True)
    return Kernels({name: jit(getattr(K, name)) for name in _CALLED}, True)


_PLAIN = Kernels({name: getattr(K, name) for name in _CALLED}, False)


_KERNELS: Kernels | None = None


def kernels() -> Kernels:
    """The :class:`Kernels` of this process (compiled when numba is installed), built
    once."""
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
        flat = [system.line_nodes[k].ravel() for k in range(len(lines))]
        self.nodes = np.concatenate(flat).astype(np.int64)
        self.start = np.cumsum([0] + [f.size for f in flat]).astype(np.int64)
        # lines whose law the compiled loops do not evaluate (ncoef = 0): NumPy adds it
        self.generic = [k for k, ln in enumerate(lines) if not ln.spec.law.compiled]
        nc = max(1, max(len(ln.spec.law.coefficients) for ln in lines))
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
        self.k = _PLAIN if plain else kernels()
        self.compiled = self.k.compiled
        self.maxima_kernel, self.energy_kernel = self.k.line_maxima, self.k.line_energies
        self._limits: tuple | None = None  # the step control's constants (first use)
        self._views: list | None = None  # the end data's constant arrays (first use)
        self._udot, self._Xd = None, None
        self._packed: tuple | None = None  # the layout packed for post_step (first use)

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
        # the motion ends of a law the loops do not evaluate: their power is added here
        self._generic_motion = [
            e for e in range(len(ends)) if self.kind[e] == K.MOTION and ends[e][0] in self.generic
        ]
        self._kernel_kind = self.kind.copy()
        self._kernel_kind[self._generic_motion] = K.FREE

    def maxima(self, x: np.ndarray | None = None) -> np.ndarray:
        """Per line (rows): the largest tangent stiffness at max(ε, 0) over its nodes [N]
        (0 if none is larger), the largest node speed [m/s] and the largest seabed
        penetration [m] (negative: clear of the bed), at the cable state ``x``."""
        X = self.system.nodal(x)
        self.maxima_kernel(
            X, self.nodes, self.start, self.coef, self.ncoef, self.depth, self._maxima
        )
        for k in self.generic:
            _, eps, _ = self._strains(X, k)
            law = self.system.lines[k].spec.law
            self._maxima[k, 0] = max(float(np.max(law.tangent(np.maximum(eps, 0.0)))), 0.0)
        return self._maxima

    def _strains(self, X: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The nodes of line k, their strains ε and stretches |q| (as the loops compute
        them)."""
        nodes = self.nodes[self.start[k] : self.start[k + 1]]
        q = X[nodes, 6:9]
        stretch = np.sqrt(q[:, 0] * q[:, 0] + q[:, 1] * q[:, 1] + q[:, 2] * q[:, 2])
        return nodes, stretch - 1.0, stretch

    def energies(self, x: np.ndarray | None = None) -> np.ndarray:
        """Per line (rows): kinetic, strain and gravity energy [J] at the cable state ``x``
        (:func:`fem_mooring.line_kernels.line_energies`)."""
        s = self.system
        self.energy_kernel(
            s.nodal(x), self.nodes, self.start, s.node_weight, self.gamma0,
            s.node_added_mass, self.coef, self.ncoef, self.wg, self._energies,
        )  # fmt: skip
        for k in self.generic:
            nodes, eps, _ = self._strains(s.nodal(x), k)
            W = s.lines[k].spec.law.strain_energy(np.maximum(eps, 0.0))
            self._energies[k, 1] = float(np.sum(s.node_weight[nodes] * W))
        return self._energies

    def powers(self, x: np.ndarray | None = None) -> np.ndarray:
        """Power [W] fed into every line by its ends and by the static balance at the cable
        state ``x`` (ends' data as set), :func:`fem_mooring.energy.line_end_power` +
        :func:`fem_mooring.energy.balance_power`: one compiled call
        (:func:`fem_mooring.line_kernels.line_powers`)."""
        s = self.system
        X = s.nodal(x)
        if self._views is None:  # the constants' own arrays: read without a property
            self._views = [(e, end.velocity.value) for e, end in self._motion_ends] + [
                (e, end.force.value) for e, end in self._force_ends
            ]
        vec = self.vec
        for e, value in self._views:
            vec[e] = value
        if s.shock is not None:  # the artificial damping of the end element changes
            for e, (k, w, _) in enumerate(self.end_list):
                self.xi[e] = s.end_damping(k, w)
        out = self._power
        Rs = self._balance_rows()
        Xd = s.udot.x.array.reshape(-1, 9)
        self.k.line_powers(
            X, Xd, X if Rs is None else Rs, Rs is not None, self.nodes, self.start, self.cells,
            self.weights, self.end_line, self._kernel_kind, self.normal, vec, self.xi,
            self.coef, self.ncoef, self.kref, self.gamma0, out,
        )  # fmt: skip
        if self.generic:
            self._generic_powers(X, Xd, Rs, out)
        return out

    def advance_work(
        self,
        x: np.ndarray | None,
        work: np.ndarray,
        power: np.ndarray,
        h: float,
        theta: float,
        cfl: float | None = None,
    ) -> tuple[float, float] | None:
        """The powers P_{n+1} of :meth:`powers` at the cable state ``x``, then, in place,
        W ← W + h ((1 − θ) P_n + θ P_{n+1}) and P_n ← P_{n+1} (``work``, ``power``).

        Where every law is the polynomial and there is no shock capturing, one compiled
        call (:func:`fem_mooring.line_kernels.post_step`) that also returns
        :meth:`step_limits` of ``x`` for the CFL number ``cfl`` (when given); None
        otherwise."""
        s = self.system
        if self._packed is None:
            if self.generic or x is None or s.shock is not None or self._views is None:
                self.k.trapezoid(work, power, self.powers(x), h, theta)
                return None
            self._packed = self._pack()
        vec = self.vec
        for e, value in self._views:
            vec[e] = value
        Rs = self._balance_rows()
        X = x.reshape(-1, 9)
        if self._udot is not s.udot:  # the rates' array, a view of the field (kept)
            self._udot, self._Xd = s.udot, s.udot.x.array.reshape(-1, 9)
        I, F, n, cells, weights, coef, maxima, out = self._packed
        dt, rate = self.k.post_step(
            X, self._Xd, X if Rs is None else Rs, vec, I, F, cells, weights, coef, n, out,
            work, power, maxima, h, theta, 0.0 if cfl is None else cfl, Rs is not None,
            cfl is not None,
        )  # fmt: skip
        return None if cfl is None else (dt, rate)

    def _pack(self) -> tuple:
        """The layout of :func:`fem_mooring.line_kernels.post_step`: (I, F, n, cells,
        weights, coef, maxima, powers); built at the first call, as the fused path needs
        (every law the polynomial, no shock capturing: the end damping is constant)."""
        if self._limits is None:
            self._limits = self._limit_constants()
        kref, g0, h, p2, fric, drag, flow = self._limits
        I = np.concatenate([self.nodes, self.start, self.end_line, self._kernel_kind, self.ncoef])
        F = np.concatenate([self.normal, self.xi, kref, g0, h, fric, drag, [self.depth, p2, flow]])
        n = np.array([len(self.start) - 1, len(self.end_line), len(self.nodes)], dtype=np.int64)
        return (
            I.astype(np.int64), F.astype(float), n, self.cells, self.weights, self.coef,
            self._maxima, self._power,
        )  # fmt: skip

    def end_tensions(self, x: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Tension magnitude (2L,) [N] and vector (2L, 3) [N] at both ends of every line, in
        the order (line 0, s = 0), (line 0, s = L), (line 1, s = 0), ...: the read-outs of
        :meth:`CableQueries.end_tension <fem_mooring.system_queries.CableQueries.end_tension>`
        and :func:`fem_mooring.output.end_tension_vector` (rate term from the system's
        u_t) in one compiled call (:func:`fem_mooring.line_kernels.end_tensions`); a line
        whose law the loops do not evaluate is read out by those functions."""
        s = self.system
        self.refresh_damping()
        n = len(self.end_list)
        T, tv = np.zeros(n), np.zeros((n, 3))
        X = s.nodal(x)
        Xd = s.udot.x.array.reshape(-1, 9)
        self.k.end_tensions(
            X, Xd, self.cells, self.weights, self.end_line, self.xi, self.coef, self.ncoef,
            float(s.slack_ramp), np.zeros((2, 9)), T, tv,
        )  # fmt: skip
        self.generic_tensions(x, T, tv)
        return T, tv

    def refresh_damping(self) -> None:
        """With shock capturing, the tension damping of every end afresh (the artificial
        damping of the end element changes)."""
        s = self.system
        if s.shock is not None:
            for e, (k, w, _) in enumerate(self.end_list):
                self.xi[e] = s.end_damping(k, w)

    def generic_tensions(self, x, T: np.ndarray, tv: np.ndarray) -> None:
        """The end tensions of the lines whose law the loops do not evaluate, into T, tv."""
        s = self.system
        for k in self.generic:
            from .output import end_tension_vector

            pair = [s.end_tension(k, 0, x), s.end_tension(k, 1, x)]
            T[2 * k : 2 * k + 2] = pair
            tv[2 * k : 2 * k + 2] = end_tension_vector(s, k, x, pair)

    def generic_forces(self, x, F: np.ndarray) -> None:
        """The holder forces of the motion ends of the lines whose law the loops do not
        evaluate, into F."""
        for k in self.generic:
            for w in (0, 1):
                if self.kind[2 * k + w] == K.MOTION:
                    F[2 * k + w] = self.system.end_force(k, w, x)

    def end_forces(self, x: np.ndarray | None = None) -> np.ndarray:
        """Force (2L, 3) [N] each line exerts on what holds each of its motion ends (0 at
        a free or force end), in the order of :meth:`end_tensions`, with the ends'
        velocities as set: :meth:`CableQueries.
        end_force <fem_mooring.system_queries.CableQueries.end_force>` of every end in one
        compiled call (:func:`fem_mooring.line_kernels.end_forces`); a line whose law the
        loops do not evaluate by that method."""
        s = self.system
        self.refresh_damping()
        n = len(self.end_list)
        vb, F = np.zeros((n, 3)), np.zeros((n, 3))
        for e, (_, _, end) in enumerate(self.end_list):
            if self.kind[e] == K.MOTION:
                vb[e] = end.velocity.value
        self.k.end_forces(
            s.nodal(x), s.udot.x.array.reshape(-1, 9), self.cells, self.weights,
            self.end_line, self.normal, self.xi, self.coef, self.ncoef, self.kref,
            self.gamma0, float(s.slack_ramp), vb, np.zeros((3, 9)), F,
        )  # fmt: skip
        F[self.kind != K.MOTION] = 0.0  # a free or force end: no holder
        self.generic_forces(x, F)
        return F

    def force_sensitivity(self, k: int, which: int, x: np.ndarray, xdot: np.ndarray, vb):
        """The force of end ``which`` of line k on its holder and its derivatives in the
        end trace, the trace of q_t and the end velocity ``vb`` [m/s], in one compiled
        call (:func:`fem_mooring.line_kernels.end_force_sensitivity`); None for a line
        whose law the loops do not evaluate.

        Returns:
            ``(F (3,), dF/d trace (3, 9), dF/dq_t (3, 3), dF/dv_b (3, 3))``.
        """
        if self.ncoef[k] == 0:
            return None
        s, e = self.system, 2 * k + which
        xi = s.end_damping(k, which) if s.shock is not None else self.xi[e]
        f0, dtr, dqt, dvb = np.empty(3), np.empty((3, 9)), np.empty((3, 3)), np.empty((3, 3))
        self.k.end_force_sensitivity(
            s.nodal(x), np.asarray(xdot).reshape(-1, 9), self.cells, self.weights, e,
            self.normal[e], float(xi), self.coef[k, : self.ncoef[k]], self.kref[k],
            self.gamma0[k], float(s.slack_ramp), np.array(vb, dtype=float), np.zeros((6, 9)),
            f0, dtr, dqt, dvb,
        )  # fmt: skip
        return f0, dtr, dqt, dvb

    def all_finite(self, x: np.ndarray) -> bool:
        """Whether every entry of the flat array ``x`` is finite, in one compiled loop."""
        return bool(self.k.all_finite(x))

    def step_limits(self, x: np.ndarray | None, cfl: float) -> tuple[float, float]:
        """(CFL step [s], local-force rate [1/s]) of the step control at the cable state
        ``x``, from one compiled call (:func:`fem_mooring.line_kernels.step_limits`; a line
        whose law the loops do not evaluate gets its tangent stiffness from NumPy first).

        The step is the wave limit of :meth:`CableSystem.stable_dt
        <fem_mooring.system.CableSystem.stable_dt>` with its parabolic limits (ξ, shock
        capturing; :meth:`parabolic_step`) left to the caller; the rate is the largest
        |λ| of the state-dependent eigenvalues of :meth:`~fem_mooring.system.CableSystem.
        source_eigenvalues` (friction, drag; negative reals), 0 when there are none."""
        if self._limits is None:
            self._limits = self._limit_constants()
        kref, g0, h, p2, fric, drag, flow = self._limits
        if self.generic:
            m = self.maxima(x)
            return self.k.limits(m, kref, g0, h, p2, cfl, fric, drag, flow)
        X = (self.system.u.x.array if x is None else x).reshape(-1, 9)
        return self.k.step_limits(
            X, self.nodes, self.start, self.coef, self.ncoef, self.depth, self._maxima, kref,
            g0, h, p2, cfl, fric, drag, flow,
        )  # fmt: skip

    def parabolic_step(self, cfl: float) -> float:
        """The parabolic limits of :meth:`CableSystem.stable_dt
        <fem_mooring.system.CableSystem.stable_dt>` [s]: the visco-elastic law's
        (ξ/γ0) Δt (2P + 1)²/h² ≤ CFL and, with shock capturing, the same on the line's
        largest artificial viscosity (its current value)."""
        s = self.system
        dt = np.inf
        p2 = 2 * s.degree + 1
        for k, line in enumerate(s.lines):
            law = line.spec.law
            if law.viscous:
                dt = min(dt, cfl * line.h**2 * line.spec.gamma0 / (law.damping * p2**2))
            if s.shock is not None and s.shock.line_max[k] > 0.0:
                dt = min(dt, cfl * line.h**2 / (s.shock.line_max[k] * p2**2))
        return float(dt)

    def _limit_constants(self) -> tuple:
        """The state-independent inputs of :func:`fem_mooring.line_kernels.limits`."""
        s = self.system
        consts = s._source_constants()
        fric = np.array([c[1] if c[0] is not None else -1.0 for c in consts])
        drag = np.array([c[2] if c[2] is not None else -1.0 for c in consts])
        if s.__dict__.get("_flow_bound") is None:
            s._flow_bound = s.fluid.speed_bound
        h = np.array([float(line.h) for line in s.lines])
        p2 = float(2 * s.degree + 1)
        return self.kref, self.gamma0, h, p2, fric, drag, float(s._flow_bound)

    def constant_eigenvalues(self) -> np.ndarray:
        """The state-independent eigenvalues of :meth:`CableSystem.source_eigenvalues
        <fem_mooring.system.CableSystem.source_eigenvalues>` (the seabed's damped spring of
        every seabed line)."""
        eig = [lam for pair, _, _ in self.system._source_constants() if pair for lam in pair]
        eig = np.asarray(eig, dtype=complex)
        return eig[np.abs(eig) > 0.0]

    def _generic_powers(self, X, Xd, Rs, out) -> None:
        """The tension's part of :meth:`powers` on the lines whose law the loops do not
        evaluate: the balance's −Σ T_e(ε) q/|q|·R_s,q and the motion ends' −F·v_b, with
        the law's NumPy evaluation (the formulas of the kernels)."""
        lines = self.system.lines
        if Rs is not None:
            for k in self.generic:
                nodes, eps, stretch = self._strains(X, k)
                taut = eps > 0.0
                t = lines[k].spec.law.elastic(np.maximum(eps, 0.0)) / np.maximum(stretch, 1e-300)
                qR = np.sum(X[nodes, 6:9] * Rs[nodes, 6:9], axis=1)
                out[k] -= float(np.sum(np.where(taut, t * qR, 0.0)))
        f = np.empty(3)
        for e in self._generic_motion:
            b = self.vec[e]
            if not b.any():
                continue
            k, w, cells = self.end_line[e], self.weights[e], self.cells[e]
            lines[k].spec.law.trace_force(
                (w @ X[cells]).tolist(), (w @ Xd[cells, 6:9]).tolist(), float(self.xi[e]),
                float(self.normal[e]), float(self.gamma0[k]), b.tolist(), f,
            )  # fmt: skip
            out[k] -= float(f @ b)

    def _balance_rows(self) -> np.ndarray | None:
        """Σ R_s over the balance's parts as nodal rows (nodes, 9), None without one."""
        bal = getattr(self.system, "balance", None)
        if bal is None:
            return None
        if self._bal_src is not bal:
            self._bal_src, self._Rs = bal, np.ascontiguousarray(sum(bal).reshape(-1, 9))
        return self._Rs


__all__ = ["LineDiagnostics", "kernels"]
