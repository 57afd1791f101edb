"""Static equilibrium of the lines: a Newton (SNES) solve of the spatial residual with v = 0.

Unknowns are r and q of every line (v is constrained to zero).  The equations are the
equilibrium of the same tension flux and forces as in dynamics, plus the compatibility
q = ∂r/∂s in local-DG form with the end positions as boundary traces:

    ∫ q·φ + ∫ r·φ' − Σ_F {r}·[[φ]] − Σ_ends r_b·φ n = 0,
    −∫ T q/|q|·φ' + Σ_F {T q/|q|}·[[φ]] − Σ_F η [[r]]·[[φ]] + Σ_ends F_end·φ + ∫ f·φ = 0,

with the interior penalty η = K (P + 1)²/h that makes the local-DG system definite (it
vanishes on the exact solution).  Convergence from a straight or piecewise-straight initial
guess is obtained by continuation: the compression stiffness κ (T = κ C_1 ε for ε < 0) is
lowered from 1 to 0 and the net weight ramped up, with step halving on failure.
"""

from __future__ import annotations

import numpy as np
import ufl
from petsc4py import PETSc

from . import compat
from .errors import NumericalFailure
from .mesh import END, START


def static_residual(system, ptc=None, r_prev=None):
    """UFL static residual of every line (with the pseudo-transient term if ``ptc``)."""
    phi = ufl.TestFunction(system.V)
    dx, dxm, dS, ds = system._measures()
    n = compat.facet_normal(system.mesh)[0]
    npl = n("+")
    F = None
    for line in system.lines:
        k = line.index
        st = system.state(line, system.u, system.udot)
        pr, pv, pq = (ufl.as_vector([phi[a + i] for i in range(3)]) for a in (0, 3, 6))
        # η = C_1 (P + 1)²/h, with 1/h a constant so a new mesh size does not recompile
        line.inv_h = getattr(line, "inv_h", None) or compat.constant(system.mesh, 1.0 / line.h)
        eta = line.law_constants[0] * (system.degree + 1) ** 2 * line.inv_h
        Tvec = line.tension.flux(st)
        r, q = st.r, st.q
        f = ufl.inner(st.v, pv) * dxm(k)
        f += ufl.inner(q, pq) * dx(k) + ufl.inner(r, pq.dx(0)) * dx(k)
        f -= ufl.inner(ufl.avg(r) * npl, pq("+") - pq("-")) * dS(k)
        f -= ufl.inner(Tvec, pr.dx(0)) * dx(k)
        f += ufl.inner(ufl.avg(Tvec) * npl, pr("+") - pr("-")) * dS(k)
        f -= eta * ufl.inner(r("+") - r("-"), pr("+") - pr("-")) * dS(k)
        for end, tag in zip(line.ends, (START + k, END + k), strict=True):
            f -= ufl.inner(end.static_position(st) * n, pq) * ds(tag)
            f += ufl.inner(end.static_force(st, n, Tvec, eta), pr) * ds(tag)
        for term in line.terms:
            f += term.residual(st, pr, dx(k))
        if line.spec.source is not None:
            f += ufl.inner(line.spec.source(system, line), pr) * dx(k)
        if ptc is not None:
            rp = ufl.as_vector([r_prev[i] for i in range(3)])
            f -= ptc * ufl.inner(r - rp, pr) * dxm(k)
        F = f if F is None else F + f
    return F


def initial_guess(system, x: np.ndarray | None = None) -> np.ndarray:
    """Straight line between the ends if the line is taut, else a shape of length L.

    A slack line whose start lies on the seabed is laid on the seabed and then straight to
    its other end (the catenary's touchdown shape); otherwise it sags in a parabola.
    """
    x = np.zeros(system.size) if x is None else x
    X = x.reshape(-1, 9)
    for k, line in enumerate(system.lines):
        spec = line.spec
        A, B = (_end_position(line, e) for e in (spec.start, spec.end))
        L = spec.length
        nodes = system.line_nodes[k].ravel()
        s = line.s_nodes.ravel()
        span = B - A
        dist = np.linalg.norm(span)
        # a slightly stretched shape keeps every point in tension (T > 0, a definite
        # Jacobian) at the start of Newton
        w = spec.gamma0 * system.env_data.g
        eps_g = min(max(1e-4, w * L / spec.law.reference_stiffness), 0.01)
        r, q = _shape(
            A,
            B,
            L * (1.0 + eps_g),
            s * (1.0 + eps_g),
            system.env_data.depth,
            "seabed" in spec.terms,
        )
        q = q * (1.0 + eps_g)
        if dist >= L:
            r = A + np.outer(s / L, span)
            q = np.tile(span / L, (len(s), 1))
        X[nodes, 0:3], X[nodes, 3:6], X[nodes, 6:9] = r, 0.0, q
    return x


def _end_position(line, which_spec) -> np.ndarray:
    """Current position of an end: its constant (bodies and motions update it) or the spec."""
    end = line.ends[0 if which_spec is line.spec.start else 1]
    value = getattr(getattr(end, "position", None), "value", None)
    if value is not None and np.shape(value) == (3,):
        return np.array(value, dtype=float)
    return np.asarray(which_spec.position, float)


def _shape(A, B, L, s, depth, seabed):
    span = B - A
    h = np.linalg.norm(span)
    if h < 1e-12:
        raise NumericalFailure("static guess: the line's ends coincide")
    on_bed = seabed and abs(A[2] + depth) < 1e-6 * max(depth, 1.0)
    horiz = np.array([span[0], span[1], 0.0])
    hl = np.linalg.norm(horiz)
    if on_bed and hl > 0 and L > h:
        e = horiz / hl
        dz = span[2]
        lb = (L**2 - hl**2 - dz**2) / (2.0 * (L - hl))  # length lying on the seabed
        lb = min(max(lb, 0.0), hl)
        up = B - (A + lb * e)
        lu = L - lb
        r = np.where(
            (s < lb)[:, None], A + np.outer(s, e), A + lb * e + np.outer((s - lb) / lu, up)
        )
        q = np.where((s < lb)[:, None], e, up / lu)
        return r, q
    # parabolic sag downwards in the vertical plane through the ends, arc length ≈ L
    u = span / h
    down = np.array([0.0, 0.0, -1.0]) - u * (-u[2])
    nd = np.linalg.norm(down)
    down = down / nd if nd > 1e-9 else np.array([1.0, 0.0, 0.0])
    sag = np.sqrt(max(3.0 * h * (L - h) / 8.0, 0.0))
    xi = s / L
    r = A + np.outer(xi, span) + np.outer(4.0 * sag * xi * (1.0 - xi), down)
    q = np.outer(np.ones_like(xi), span / L) + np.outer(4.0 * sag * (1.0 - 2.0 * xi) / L, down)
    return r, q


class StaticSolver:
    """Newton solve of the static residual, globalised by pseudo-transient continuation.

    Each continuation step solves F(x) − β (r − r_k) = 0 from the previous iterate r_k,
    with the regularisation β [N/m²] lowered tenfold after every converged step and raised
    after a failed one; the last solve has β = 0 (the true static residual).  PETSc options
    of the SNES take the prefix ``static_`` (``-static_snes_monitor``).
    """

    def __init__(self, system, prefix: str = "static_"):
        from dolfinx import fem

        self.system = system
        du = ufl.TrialFunction(system.V)
        self.ptc = compat.constant(system.mesh, 0.0)
        self.r_prev = fem.Function(system.V)
        F = static_residual(system, self.ptc, self.r_prev)
        self.F = compat.compile_form(F)
        self.J = compat.compile_form(ufl.derivative(F, system.u, du))
        self.A = compat.create_matrix(self.J)
        self.b = compat.create_vector(self.F)
        snes = PETSc.SNES().create(PETSc.COMM_SELF)
        snes.setOptionsPrefix(prefix)
        opts = PETSc.Options(prefix)
        # the residual's round-off floor scales with the stiffest line's penalty η
        kmax = max(ln.spec.law.reference_stiffness for ln in system.lines)
        atol = 1e-12 * kmax * (system.degree + 1) ** 2
        defaults = {
            "snes_linesearch_type": "bt",
            "snes_max_it": 40,
            "ksp_type": "preonly",
            "pc_type": "lu",
            "snes_rtol": 1e-10,
            "snes_atol": atol,
            "snes_stol": 0.0,
        }
        ins = []
        for k, v in defaults.items():
            if not opts.hasName(k):
                opts.setValue(k, v)
                ins.append(k)
        snes.setFunction(self._f, system.new_vector())
        snes.setJacobian(self._j, self.A)
        snes.setFromOptions()
        for k in ins:
            opts.delValue(k)
        self.snes = snes
        self.iterations = 0
        self.continuation_steps = 0
        lines = [ln.spec for ln in system.lines]
        g = system.env_data.g
        self.beta0 = max(sp.gamma0 * g + sp.law.reference_stiffness / sp.length**2 for sp in lines)

    def _f(self, snes, X, F):
        self.system.u.x.array[:] = X.getArray(readonly=True)
        compat.assemble_vector(self.b, self.F)
        F.getArray()[:] = self.b.getArray()

    def _j(self, snes, X, J, P):
        self.system.u.x.array[:] = X.getArray(readonly=True)
        compat.assemble_matrix(P, self.J)

    def _solve(self, x: np.ndarray) -> bool:
        X = self.system.new_vector()
        X.getArray()[:] = x
        with compat.petsc_callbacks():
            self.snes.solve(None, X)
        self.iterations += self.snes.getIterationNumber()
        ok = self.snes.getConvergedReason() > 0 and np.all(np.isfinite(X.getArray()))
        if ok:
            x[:] = X.getArray()
        return ok

    def solve(
        self, x0: np.ndarray | None = None, t: float = 0.0, max_steps: int = 200
    ) -> np.ndarray:
        """Static equilibrium at time t from ``x0`` (default :func:`initial_guess`).

        Raises:
            NumericalFailure: when the continuation does not converge.
        """
        s = self.system
        s.update_time(t)
        s.udot.x.array[:] = 0.0
        for line in s.lines:
            line.kappa.value = 0.0
        x = initial_guess(s) if x0 is None else np.array(x0, dtype=float)
        x.reshape(-1, 9)[:, 3:6] = 0.0
        beta = self.beta0
        self.ptc.value = 0.0
        if not self._solve(x):
            for _ in range(max_steps):
                self.ptc.value = beta
                self.r_prev.x.array[:] = x
                trial = x.copy()
                if self._solve(trial):
                    x = trial
                    self.continuation_steps += 1
                    beta *= 0.1
                    if beta < 1e-6 * self.beta0:
                        self.ptc.value = 0.0
                        trial = x.copy()
                        if self._solve(trial):
                            x = trial
                            break
                        beta = 1e-3 * self.beta0
                else:
                    beta *= 10.0
            else:
                raise NumericalFailure(
                    "static solve: no convergence after pseudo-transient continuation "
                    f"({max_steps} steps); check that the line can span its ends"
                )
        self.ptc.value = 0.0
        x.reshape(-1, 9)[:, 3:6] = 0.0
        return x
